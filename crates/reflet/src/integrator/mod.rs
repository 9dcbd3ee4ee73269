//! Integrators: the radiance arriving along a camera ray.

pub mod aov;
pub mod direct;
pub mod lanes;
pub mod path;

pub use path::{PathSettings, Strategy};

use crate::color::Rgb;
use crate::geometry::Ray;
use crate::sampling::SampleStream;
use crate::scene::Scene;

/// Which integrator renders the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integrator {
    /// The seed's: first hit, every light sampled with a shadow ray, no bounces.
    Direct,
    /// Path tracing with next-event estimation and multiple importance sampling.
    Path(PathSettings),
}

/// What one camera sample measured.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Radiance {
    /// The radiance estimate.
    pub value: Rgb,
    /// Rays traced for it (camera, bounce and shadow rays).
    pub rays: u32,
}

impl Integrator {
    /// The radiance along `ray`, with the sample's random numbers from `sampler`.
    #[inline]
    pub fn li(&self, scene: &Scene, ray: &Ray, sampler: &mut SampleStream) -> Radiance {
        match self {
            Integrator::Direct => direct::li(scene, ray, sampler),
            Integrator::Path(settings) => path::li(scene, ray, sampler, settings),
        }
    }
}
