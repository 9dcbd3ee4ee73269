//! How a scene is rendered: the image's size, the samples, the integrator and how the film is
//! developed. Plain data beside the [`Scene`](crate::scene::Scene), which holds what is rendered: the
//! same scene can be rendered with other settings (another sample count or seed, say) without being
//! rebuilt.

use crate::film::Display;
use crate::sampling::SamplerKind;

/// Image size, sampling, integrator and output settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Samples per pixel.
    pub spp: u32,
    /// Seed of every random number.
    pub seed: u64,
    /// The sequence the random numbers come from.
    pub sampler: SamplerKind,
    /// PNG encoding.
    pub display: Display,
    /// Whether the image is also to be denoised (`[render] denoise`; the command line does it).
    pub denoise: bool,
    /// The integrator.
    pub integrator: Integrator,
    /// Where samples fall around their pixel.
    pub filter: crate::pixel_filter::PixelFilter,
}

/// Which integrator renders the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integrator {
    /// The seed's: first hit, every light sampled with a shadow ray, no bounces.
    Direct,
    /// Path tracing with next-event estimation and multiple importance sampling.
    Path(PathSettings),
}

/// How emitters are reached.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Strategy {
    /// NEE and BSDF sampling with the power heuristic.
    Mis,
    /// NEE only (emitters hit by BSDF sampling count only after delta lobes and from the camera).
    LightOnly,
    /// BSDF sampling only (delta lights are then never reached).
    BsdfOnly,
}

/// The path tracer's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathSettings {
    /// The longest path, in segments: 1 is direct lighting.
    pub max_depth: u32,
    /// Segments before Russian roulette starts.
    pub rr_depth: u32,
    /// How emitters are reached.
    pub strategy: Strategy,
    /// Biased: the largest value one sample may contribute.
    pub clamp: Option<f32>,
}
