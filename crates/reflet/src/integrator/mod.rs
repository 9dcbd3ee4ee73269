//! Integrators: the radiance arriving along camera rays, rendered band by band.
//!
//! Each integrator owns its sample loop: [`Renderer::render_band`] takes a band of rows and a range of
//! sample indices and leaves each pixel's sums of radiance (and of the AOVs asked for) in the task's
//! buffers; whether it traces one ray or a packet at a time is its own affair. The render driver
//! ([`crate::render`]) keeps the passes, the bands, cancellation and the film.

pub mod aov;
mod band;
pub mod direct;
pub(crate) mod lanes;
pub mod path;

pub use crate::settings::{Integrator, PathSettings, Strategy};
pub use band::{AovAccumulator, AovSums, BandReport, BandTask, CameraSample, Context, ImageSums, PacketPixels};

use crate::color::Rgb;
use crate::scene::Scene;
use crate::settings::RenderSettings;
use std::sync::atomic::AtomicBool;

/// Shadow rays stop this fraction short of the light, so that they never hit the light's own surface.
pub(crate) const SHADOW_EPSILON: f32 = 1e-4;

/// What one camera sample measured.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Radiance {
    /// The radiance estimate.
    pub value: Rgb,
    /// Rays traced for it (camera, bounce and shadow rays).
    pub rays: u32,
}

/// An integrator ready to render one scene with one set of settings: the integrator the settings name,
/// with its kernels' views of the scene built once.
#[derive(Clone, Debug)]
pub struct Renderer<'a> {
    context: Context<'a>,
    integrator: Prepared,
}

/// The integrator of a [`Renderer`].
#[derive(Clone, Debug)]
enum Prepared {
    Direct(direct::Renderer),
    Path(path::Renderer),
}

impl<'a> Renderer<'a> {
    /// The integrator `settings` name, for `scene`.
    pub fn new(scene: &'a Scene, settings: &'a RenderSettings) -> Self {
        let integrator = match settings.integrator {
            Integrator::Direct => Prepared::Direct(direct::Renderer::new(scene)),
            Integrator::Path(path) => Prepared::Path(path::Renderer::new(scene, path)),
        };
        Renderer { context: Context::new(scene, settings), integrator }
    }

    /// Renders `task`: the samples `task.samples` of every pixel of its rows, into its sums, until
    /// `cancel` is raised (checked before every camera sample or path segment: the report says so, and
    /// the sums are then incomplete).
    pub fn render_band(&self, task: BandTask, cancel: &AtomicBool) -> BandReport {
        let cx = &self.context;
        match &self.integrator {
            _ if task.image.is_none() => aov::render_band(cx, task, cancel),
            Prepared::Direct(direct) => direct.render_band(cx, task, cancel),
            Prepared::Path(path) => path.render_band(cx, task, cancel),
        }
    }
}
