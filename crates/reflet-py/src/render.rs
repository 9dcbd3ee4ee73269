//! `Scene.render`: the library's render driver on a worker thread, the GIL released, while the calling
//! thread wakes every 20 ms to run Python's signal handlers (Ctrl-C raises `KeyboardInterrupt`, which
//! raises the library's cancellation flag: the pass under way is dropped, the passes done are kept) and
//! to report progress to a Python callable.

use crate::scene::Scene;
use numpy::{PyArray, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use reflet::Film;
use reflet::film::AovFilm;
use reflet::integrator::aov::Aov;
use reflet::render::{RenderReport, pass_size, render_with_aovs};
use reflet::scene::RenderSettings;
use std::collections::HashMap;
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

/// How often the calling thread looks at signals and progress while the render runs.
const POLL: Duration = Duration::from_millis(20);

/// What to render.
pub struct Job {
    pub settings: RenderSettings,
    pub threads: Option<usize>,
    pub time_limit: Option<f64>,
    pub progress: Option<Py<PyAny>>,
    pub aovs: Vec<String>,
}

/// A rayon pool of `n` threads, made once per size.
fn pool(n: usize) -> Result<Arc<rayon::ThreadPool>, String> {
    static POOLS: OnceLock<Mutex<HashMap<usize, Arc<rayon::ThreadPool>>>> = OnceLock::new();
    let mut pools = POOLS.get_or_init(Default::default).lock().map_err(|e| e.to_string())?;
    if let Some(p) = pools.get(&n) {
        return Ok(p.clone());
    }
    let p = Arc::new(rayon::ThreadPoolBuilder::new().num_threads(n).build().map_err(|e| e.to_string())?);
    pools.insert(n, p.clone());
    Ok(p)
}

/// The pool of `threads` worker threads (None: rayon's global pool, one thread per core).
pub fn thread_pool(threads: Option<usize>) -> PyResult<Option<Arc<rayon::ThreadPool>>> {
    if threads == Some(0) || threads.is_some_and(|n| n > 1024) {
        return Err(PyValueError::new_err("threads: give between 1 and 1024 worker threads (None: one per core)"));
    }
    threads.map(pool).transpose().map_err(PyValueError::new_err)
}

/// The AOVs named, each once.
fn aovs(names: &[String]) -> PyResult<Vec<Aov>> {
    let mut out = Vec::new();
    for name in names {
        let Some(a) = Aov::from_name(name) else {
            let all: Vec<&str> = Aov::ALL.iter().map(|a| a.name()).collect();
            let near = reflet::scene::error::closest(name, all.iter().copied())
                .map_or(String::new(), |n| format!("did you mean {n:?}? "));
            return Err(PyValueError::new_err(format!("unknown AOV {name:?}: {near}the AOVs are {}", all.join(", "))));
        };
        if !out.contains(&a) {
            out.push(a);
        }
    }
    Ok(out)
}

/// How the render ended, besides its report.
enum Ending {
    /// Finished, stopped at the time limit, or stopped by the progress callable's exception.
    Done,
    /// Python raised an exception (a signal's `KeyboardInterrupt`, or the progress callable's).
    Raised(PyErr),
}

/// Renders `scene` with `job`; returns `(image, {aov: array}, report)`.
pub fn render<'py>(py: Python<'py>, scene: &Scene, job: Job) -> PyResult<Bound<'py, PyAny>> {
    if let Some(t) = job.time_limit
        && !(t.is_finite() && t >= 0.0)
    {
        return Err(PyValueError::new_err(format!("time_limit={t}: give the limit in seconds, ≥ 0")));
    }
    let pool = thread_pool(job.threads)?;
    let kinds = aovs(&job.aovs)?;
    // The call's settings beside the scene (which is not copied).
    let target = scene.inner.scene();
    let s = job.settings;
    let mut film = Film::new(s.width, s.height);
    let mut aov_film = (!kinds.is_empty()).then(|| AovFilm::new(s.width, s.height, &kinds));
    let cancel = AtomicBool::new(false);
    let passes_done = AtomicU32::new(0);
    let total_passes = s.spp.div_ceil(pass_size(s.spp));
    let limit = job.time_limit.map(Duration::from_secs_f64);
    let start = Instant::now();

    let (report, ending) = py.detach(|| {
        let caller = std::thread::current();
        std::thread::scope(|threads| {
            let worker = threads.spawn(|| {
                let mut run = || {
                    render_with_aovs(target, &s, &mut film, aov_film.as_mut(), &|_| {}, &cancel, &mut |_, report| {
                        passes_done.store(report.passes, Ordering::Relaxed);
                        match limit {
                            Some(l) if start.elapsed() >= l => ControlFlow::Break(()),
                            _ => ControlFlow::Continue(()),
                        }
                    })
                };
                let report = match &pool {
                    Some(p) => p.install(run),
                    None => run(),
                };
                // Wakes the caller now rather than at its next poll.
                caller.unpark();
                report
            });
            let mut ending = Ending::Done;
            let mut reported = u32::MAX;
            while !worker.is_finished() {
                std::thread::park_timeout(POLL);
                if matches!(ending, Ending::Raised(_)) {
                    continue;
                }
                let done = passes_done.load(Ordering::Relaxed);
                let raised = Python::attach(|py| -> PyResult<()> {
                    py.check_signals()?;
                    if let Some(callback) = &job.progress
                        && done != reported
                    {
                        reported = done;
                        callback.call1(py, (done, total_passes))?;
                    }
                    Ok(())
                });
                if let Err(e) = raised {
                    cancel.store(true, Ordering::SeqCst);
                    ending = Ending::Raised(e);
                }
            }
            let report: RenderReport = worker.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic));
            (report, ending)
        })
    });

    let seconds = start.elapsed().as_secs_f64();
    let image = (film.samples_per_pixel() > 0).then(|| image_of(py, &film)).transpose()?;
    let stored = image.as_ref().map(|i| i.clone().into_any().unbind());
    if let Ok(mut last) = scene.last_image.lock() {
        *last = stored;
    }
    let aov_arrays = PyDict::new(py);
    if let Some(a) = aov_film.as_ref().filter(|a| a.samples_per_pixel() > 0) {
        for &kind in a.aovs() {
            let pixels = a.pixels(kind).expect("the film holds its AOVs");
            let array = PyArray::<f32, _>::zeros(py, [s.height as usize, s.width as usize, 3], false);
            {
                let mut rw = array.readwrite();
                let out = rw.as_slice_mut().expect("a new array is contiguous");
                for (o, p) in out.chunks_exact_mut(3).zip(&pixels) {
                    o.copy_from_slice(p);
                }
            }
            aov_arrays.set_item(kind.name(), array)?;
        }
    }
    let summary = PyDict::new(py);
    summary.set_item("samples_per_pixel", report.samples_per_pixel)?;
    summary.set_item("spp", s.spp)?;
    summary.set_item("passes", report.passes)?;
    summary.set_item("rays", report.rays)?;
    summary.set_item("seconds", seconds)?;
    summary.set_item("invalid_samples", report.invalid_samples)?;
    summary.set_item("first_invalid_pixel", report.first_invalid_pixel)?;
    summary.set_item("stopped", report.stopped)?;
    summary.set_item("cancelled", report.cancelled)?;
    if let Ending::Raised(e) = ending {
        let value = e.value(py);
        // The passes done go with the exception (reflet.RenderInterrupted is a KeyboardInterrupt).
        let _ = value.setattr("image", image.as_ref().map(|i| i.clone().into_any()));
        let _ = value.setattr("aovs", &aov_arrays);
        let _ = value.setattr("report", &summary);
        return Err(e);
    }
    let image = image.expect("a render that was not interrupted holds every pass").into_any();
    Ok((image, aov_arrays, summary).into_pyobject(py)?.into_any())
}

/// The film's linear image as a new float32 (H, W, 3) array, developed straight into numpy's buffer.
fn image_of<'py>(py: Python<'py>, film: &Film) -> PyResult<Bound<'py, PyArray<f32, numpy::Ix3>>> {
    let array = PyArray::<f32, _>::zeros(py, [film.height() as usize, film.width() as usize, 3], false);
    {
        let mut rw = array.readwrite();
        let out = rw.as_slice_mut().expect("a new array is contiguous");
        py.detach(|| film.develop_linear(out));
    }
    Ok(array)
}
