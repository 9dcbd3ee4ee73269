//! Lights, each able to say how much light arrives at a point from a direction it picks.
//!
//! [`Light::sample_li`] returns the direction to the light, the distance to test for shadows and the
//! *contribution* Li / pdf (for delta lights, the incident radiance's integral: I / d² or E), so the
//! integrator's estimate is simply f · contribution · cos θi.

mod directional;
mod point;
mod quad;
mod spot;

pub use directional::DirectionalLight;
pub use point::PointLight;
pub use quad::QuadLight;
pub use spot::SpotLight;

use crate::color::Rgb;
use glam::{Vec2, Vec3};

/// Light arriving at a point from one sampled direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSample {
    /// Unit direction from the point toward the light.
    pub wi: Vec3,
    /// Distance to the sampled point on the light (∞ for a directional light).
    pub distance: f32,
    /// Incident radiance divided by the sample's pdf (solid angle), or the delta light's irradiance
    /// term.
    pub contribution: Rgb,
}

/// The closed set of lights.
#[derive(Clone, Debug, PartialEq)]
pub enum Light {
    /// Isotropic point light.
    Point(PointLight),
    /// Spot light with a smooth cone.
    Spot(SpotLight),
    /// Parallel light from a direction.
    Directional(DirectionalLight),
    /// One-sided emitting parallelogram.
    Quad(QuadLight),
}

impl Light {
    /// A sample of the light as seen from `p`; `u` is used by area lights only. `None` when no light
    /// reaches `p` from the sample (behind a one-sided emitter, outside a spot's cone).
    #[inline]
    pub fn sample_li(&self, p: Vec3, u: Vec2) -> Option<LightSample> {
        match self {
            Light::Point(l) => l.sample_li(p),
            Light::Spot(l) => l.sample_li(p),
            Light::Directional(l) => Some(l.sample_li()),
            Light::Quad(l) => l.sample_li(p, u),
        }
    }

    /// How many samples the direct integrator takes of this light per shading point.
    #[inline]
    pub fn sample_count(&self) -> u32 {
        match self {
            Light::Quad(l) => l.samples,
            _ => 1,
        }
    }

    /// Whether one sample is exact (a delta light): no random numbers needed.
    #[inline]
    pub fn is_delta(&self) -> bool {
        !matches!(self, Light::Quad(_))
    }
}
