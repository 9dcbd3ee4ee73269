//! The render thread: renders the current scene (and in compare mode the pinned one, pass for pass
//! alternately) through the library's driver, publishing the image after every pass. A new job raises
//! the driver's cancel flag, so a pass in flight stops within one sample and the new scene starts at
//! once; a layer whose scene did not change keeps its film and goes on converging.
//!
//! A new scene's first pass takes several samples per pixel ([`pass_size`]), so before it a one-sample
//! preview is rendered into a film of its own and shown: the first image of an edit comes in about a
//! quarter of the time, and the render's own films (and so its final image) are those of the CLI.

use crate::frame::{Frame, View};
use crate::session::Built;
use reflet::Film;
use reflet::render::{pass_size, render, render_with};
use reflet::settings::RenderSettings;
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, PoisonError};
use std::thread::JoinHandle;
use tokio::sync::watch;

/// What to render: the scene, and the pinned one of compare mode.
#[derive(Clone)]
pub struct Job {
    /// The session's version the scenes belong to (frames carry it).
    pub version: u64,
    /// The scene being edited.
    pub main: Arc<Built>,
    /// The scene with the pinned material, in compare mode.
    pub pinned: Option<Arc<Built>>,
}

/// The latest frame of each view, for every connection to watch.
#[derive(Clone)]
pub struct Frames {
    /// The scene being edited.
    pub main: watch::Receiver<Option<Arc<Frame>>>,
    /// The pinned scene.
    pub pinned: watch::Receiver<Option<Arc<Frame>>>,
}

struct Shared {
    pending: Mutex<Option<Job>>,
    wake: Condvar,
    cancel: AtomicBool,
    quit: AtomicBool,
    main: watch::Sender<Option<Arc<Frame>>>,
    pinned: watch::Sender<Option<Arc<Frame>>>,
}

/// The render thread's handle; dropping it stops the thread.
pub struct Renderer {
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
}

/// One image being rendered.
struct Layer {
    view: View,
    version: u64,
    scene: Arc<Built>,
    film: Film,
    /// Whether the one-sample preview was shown (or is not needed).
    previewed: bool,
    done: bool,
}

impl Layer {
    fn new(view: View, version: u64, scene: Arc<Built>) -> Layer {
        let film = Film::new(scene.settings.width, scene.settings.height);
        let previewed = pass_size(scene.settings.spp) == 1;
        Layer { view, version, scene, film, previewed, done: false }
    }
}

impl Renderer {
    /// Starts the thread, idle until the first [`Renderer::submit`].
    pub fn start() -> Result<(Renderer, Frames), String> {
        let (main, main_rx) = watch::channel(None);
        let (pinned, pinned_rx) = watch::channel(None);
        let shared = Arc::new(Shared {
            pending: Mutex::new(None),
            wake: Condvar::new(),
            cancel: AtomicBool::new(false),
            quit: AtomicBool::new(false),
            main,
            pinned,
        });
        let worker = shared.clone();
        let thread = std::thread::Builder::new()
            .name("reflet-render".into())
            .spawn(move || run(&worker))
            .map_err(|e| format!("cannot start the render thread: {e}"))?;
        Ok((Renderer { shared, thread: Some(thread) }, Frames { main: main_rx, pinned: pinned_rx }))
    }

    /// Renders `job` from now on: a pass in flight is cancelled.
    pub fn submit(&self, job: Job) {
        *self.shared.pending.lock().unwrap_or_else(PoisonError::into_inner) = Some(job);
        self.shared.cancel.store(true, Ordering::Relaxed);
        self.shared.wake.notify_one();
    }
}

impl Drop for Renderer {
    fn drop(&mut self) {
        self.shared.quit.store(true, Ordering::Relaxed);
        self.shared.cancel.store(true, Ordering::Relaxed);
        self.shared.wake.notify_one();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn run(shared: &Shared) {
    let mut layers: Vec<Layer> = Vec::new();
    loop {
        {
            let mut pending = shared.pending.lock().unwrap_or_else(PoisonError::into_inner);
            while pending.is_none() && layers.iter().all(|l| l.done) && !shared.quit.load(Ordering::Relaxed) {
                pending = shared.wake.wait(pending).unwrap_or_else(PoisonError::into_inner);
            }
            if shared.quit.load(Ordering::Relaxed) {
                return;
            }
            if let Some(job) = pending.take() {
                shared.cancel.store(false, Ordering::Relaxed);
                layers = take_job(std::mem::take(&mut layers), job, shared);
            }
        }
        // The layer furthest behind renders next; the main one first on a tie.
        let Some(i) =
            (0..layers.len()).filter(|&i| !layers[i].done).min_by_key(|&i| layers[i].film.samples_per_pixel())
        else {
            continue;
        };
        let others_waiting = layers.iter().enumerate().any(|(j, l)| j != i && !l.done);
        let layer = &mut layers[i];
        let sender = if layer.view == View::Main { &shared.main } else { &shared.pinned };
        let (view, version, total) = (layer.view, layer.version, layer.scene.settings.spp);
        if !layer.previewed {
            let settings = RenderSettings { spp: 1, ..layer.scene.settings };
            let mut preview = Film::new(settings.width, settings.height);
            if render(&layer.scene.scene, &settings, &mut preview, &|_| {}, &shared.cancel).cancelled {
                continue;
            }
            layer.previewed = true;
            sender.send_replace(Some(Arc::new(Frame::of(&preview, view, version, total))));
        }
        let report = render_with(
            &layer.scene.scene,
            &layer.scene.settings,
            &mut layer.film,
            &|_| {},
            &shared.cancel,
            &mut |film, _| {
                sender.send_replace(Some(Arc::new(Frame::of(film, view, version, total))));
                if others_waiting { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
            },
        );
        if report.cancelled {
            continue;
        }
        layer.done = layer.film.samples_per_pixel() >= layer.scene.settings.spp;
        if !report.stopped {
            sender.send_replace(Some(Arc::new(Frame::of(&layer.film, view, version, total))));
        }
    }
}

/// The layers for `job`: a layer whose scene is the same keeps its film, now of the job's version (its
/// image is sent again under it, so that the page knows the image is current).
fn take_job(old: Vec<Layer>, job: Job, shared: &Shared) -> Vec<Layer> {
    let mut old: Vec<Option<Layer>> = old.into_iter().map(Some).collect();
    let mut keep = |view: View, scene: Arc<Built>| {
        let same = old.iter_mut().find(|l| l.as_ref().is_some_and(|l| l.view == view && Arc::ptr_eq(&l.scene, &scene)));
        match same.and_then(Option::take) {
            Some(mut l) => {
                l.version = job.version;
                if l.film.samples_per_pixel() > 0 {
                    let frame = Frame::of(&l.film, view, l.version, l.scene.settings.spp);
                    let sender = if view == View::Main { &shared.main } else { &shared.pinned };
                    sender.send_replace(Some(Arc::new(frame)));
                }
                l
            }
            None => Layer::new(view, job.version, scene),
        }
    };
    let mut layers = vec![keep(View::Main, job.main)];
    match job.pinned {
        Some(p) => layers.push(keep(View::Pinned, p)),
        None => {
            shared.pinned.send_replace(None);
        }
    }
    layers
}
