//! What `reflet.distributed` is made of: a task's work (the films of single passes, rendered by the
//! library's [`render_passes`]), the development of merged sums into the image, and checkpoints in the
//! CLI's format.
//!
//! A task returns one film of sums per pass rather than the sum of its passes: the render adds each pass
//! to its film (`film + pass`, pixel by pixel), so the client, adding the passes in pass order, makes the
//! local render's film bit for bit; a film of several passes would round otherwise.

use crate::scene::Scene;
use crate::scene_error;
use numpy::{PyArray, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use reflet::Film;
use reflet::checkpoint::{self, Header};
use reflet::render::{pass_count, pass_samples, render_passes};
use reflet::settings::RenderSettings;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

/// The settings of a render of `scene` with `spp` and `seed` (None: the scene's).
fn settings(py: Python<'_>, scene: &Scene, spp: Option<u32>, seed: Option<u64>) -> PyResult<RenderSettings> {
    scene.inner.settings_with(spp, seed).map_err(|e| scene_error(py, &e))
}

/// `(passes, pass_size)`: the passes of a render of `spp` samples per pixel and the samples in each
/// (the last may hold fewer).
#[pyfunction]
pub fn pass_layout(spp: u32) -> (u32, u32) {
    (pass_count(spp), pass_samples(spp, 0).len() as u32)
}

/// The sample indices `(start, end)` of pass `pass` of a render of `spp` samples per pixel.
#[pyfunction]
pub fn pass_range(spp: u32, pass: u32) -> (u32, u32) {
    let r = pass_samples(spp, pass);
    (r.start, r.end)
}

/// Renders passes `first..end` of the render (`spp`, `seed`) of `scene`, each into a film of its own:
/// returns `(sums, invalid_samples, first_invalid_pixel, rays)`, `sums` a float64 array of shape
/// (passes, H, W, 3). The GIL is released while rendering.
#[pyfunction]
#[pyo3(signature = (scene, first, end, spp=None, seed=None, threads=None))]
#[allow(clippy::type_complexity)]
pub fn render_pass_films<'py>(
    py: Python<'py>,
    scene: &Scene,
    first: u32,
    end: u32,
    spp: Option<u32>,
    seed: Option<u64>,
    threads: Option<usize>,
) -> PyResult<(Bound<'py, PyArray<f64, numpy::Ix4>>, u64, Option<(u32, u32)>, u64)> {
    let s = settings(py, scene, spp, seed)?;
    let passes = pass_count(s.spp);
    if first >= end || end > passes {
        return Err(PyValueError::new_err(format!(
            "passes {first}..{end}: a render of {} spp has passes 0..{passes}; give first < end ≤ {passes}",
            s.spp
        )));
    }
    let pool = crate::render::thread_pool(threads)?;
    let (w, h) = (s.width as usize, s.height as usize);
    let out = PyArray::<f64, _>::zeros(py, [(end - first) as usize, h, w, 3], false);
    let mut rw = out.readwrite();
    let buffer = rw.as_slice_mut().expect("a new array is contiguous");
    let target = scene.inner.scene();
    let cancel = AtomicBool::new(false);
    let (invalid, first_invalid, rays) = py.detach(|| {
        let mut run = || {
            let (mut invalid, mut first_invalid, mut rays) = (0u64, None, 0u64);
            for (pass, slot) in (first..end).zip(buffer.chunks_exact_mut(3 * w * h)) {
                let mut film = Film::new(s.width, s.height);
                let report = render_passes(target, &s, &mut film, pass..pass + 1, &|_| {}, &cancel);
                invalid += report.invalid_samples;
                first_invalid = first_invalid.or(report.first_invalid_pixel);
                rays += report.rays;
                for (o, sum) in slot.chunks_exact_mut(3).zip(film.sums()) {
                    o.copy_from_slice(sum);
                }
            }
            (invalid, first_invalid, rays)
        };
        match &pool {
            Some(p) => p.install(run),
            None => run(),
        }
    });
    drop(rw);
    Ok((out, invalid, first_invalid, rays))
}

/// A float64 (H, W, 3) array of sums as a film of `samples` samples per pixel.
fn film_of(sums: &Bound<'_, PyAny>, samples: u32) -> PyResult<Film> {
    let array = sums
        .cast::<PyArray<f64, numpy::Ix3>>()
        .map_err(|_| PyValueError::new_err("sums: give a float64 array of shape (H, W, 3)"))?;
    let shape = array.shape().to_vec();
    if shape[2] != 3 || shape[0] == 0 || shape[1] == 0 {
        return Err(PyValueError::new_err(format!("sums has shape {shape:?}: give (H, W, 3)")));
    }
    let ro = array.try_readonly().map_err(|e| PyValueError::new_err(format!("sums: {e}")))?;
    let view = ro.as_array();
    let pixels: Vec<[f64; 3]> = view.rows().into_iter().map(|p| [p[0], p[1], p[2]]).collect();
    Ok(Film::from_sums(shape[1] as u32, shape[0] as u32, pixels, samples))
}

/// The linear float32 (H, W, 3) image of sums holding `samples` samples per pixel: the same values as
/// a render's film develops.
#[pyfunction]
pub fn develop<'py>(
    py: Python<'py>,
    sums: &Bound<'py, PyAny>,
    samples: u32,
) -> PyResult<Bound<'py, PyArray<f32, numpy::Ix3>>> {
    let film = film_of(sums, samples)?;
    let image = PyArray::<f32, _>::zeros(py, [film.height() as usize, film.width() as usize, 3], false);
    {
        let mut rw = image.readwrite();
        film.develop_linear(rw.as_slice_mut().expect("a new array is contiguous"));
    }
    Ok(image)
}

/// Writes sums holding `samples` samples per pixel of the render (`spp`, `seed`) of `scene` to the
/// checkpoint `path`, in the CLI's format, atomically.
#[pyfunction]
#[pyo3(signature = (path, scene, sums, samples, spp=None, seed=None, invalid_samples=0, first_invalid_pixel=None))]
#[allow(clippy::too_many_arguments)]
pub fn write_checkpoint(
    py: Python<'_>,
    path: PathBuf,
    scene: &Scene,
    sums: &Bound<'_, PyAny>,
    samples: u32,
    spp: Option<u32>,
    seed: Option<u64>,
    invalid_samples: u64,
    first_invalid_pixel: Option<(u32, u32)>,
) -> PyResult<()> {
    let s = settings(py, scene, spp, seed)?;
    let film = film_of(sums, samples)?;
    let header = Header::new(scene.inner.scene(), &s, &film, invalid_samples, first_invalid_pixel);
    py.detach(|| checkpoint::write(&path, &header, &film)).map_err(|e| PyOSError::new_err(e.to_string()))
}

/// The header of the checkpoint at `path`: `(width, height, samples, spp, seed)`.
#[pyfunction]
pub fn checkpoint_header(path: PathBuf) -> PyResult<(u32, u32, u32, u32, u64)> {
    let h = checkpoint::read_header(&path).map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok((h.width, h.height, h.samples, h.spp, h.seed))
}

/// Reads the checkpoint at `path` and checks it belongs to the render (`spp`, `seed`) of `scene`, with
/// the CLI's messages: returns `(sums, samples, invalid_samples, first_invalid_pixel)`.
#[pyfunction]
#[pyo3(signature = (path, scene, spp=None, seed=None))]
#[allow(clippy::type_complexity)]
pub fn read_checkpoint<'py>(
    py: Python<'py>,
    path: PathBuf,
    scene: &Scene,
    spp: Option<u32>,
    seed: Option<u64>,
) -> PyResult<(Bound<'py, PyArray<f64, numpy::Ix3>>, u32, u64, Option<(u32, u32)>)> {
    let s = settings(py, scene, spp, seed)?;
    let saved = py.detach(|| checkpoint::read(&path)).map_err(|e| PyValueError::new_err(e.to_string()))?;
    saved.check_scene(&path, scene.inner.scene(), &s).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let film = &saved.film;
    let sums = PyArray::<f64, _>::zeros(py, [film.height() as usize, film.width() as usize, 3], false);
    {
        let mut rw = sums.readwrite();
        for (o, s) in rw.as_slice_mut().expect("a new array is contiguous").chunks_exact_mut(3).zip(film.sums()) {
            o.copy_from_slice(s);
        }
    }
    Ok((sums, film.samples_per_pixel(), saved.header.invalid_samples, saved.header.first_invalid_pixel))
}
