//! Lights, each able to say how much light arrives at a point from a direction it picks.
//!
//! [`Light::sample_li`] returns the direction to the light, the distance to test for shadows, the
//! incident radiance and the sample's solid-angle density. For delta lights (point, spot, directional)
//! the "radiance" is the incident irradiance term (I / d², or E) and the density is 1: the estimate
//! f · radiance / pdf · cos θi is exact with one sample.

mod area;
mod directional;
mod environment;
mod point;
mod spot;

pub use area::{AreaLight, LaneLightSamples, QuadEmitter, sample_area};
pub use directional::DirectionalLight;
pub use environment::{EnvironmentImage, EnvironmentLight, EnvironmentMap};
pub use point::PointLight;
pub use spot::SpotLight;

use crate::color::Rgb;
use crate::real::{Real, Vector};
use crate::simd::LANES;
use crate::simd::{F32s, Vec3s, from_bools, splat_mask};
use glam::{Vec2, Vec3};

/// Light arriving at a point from one sampled direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSample {
    /// Unit direction from the point toward the light.
    pub wi: Vec3,
    /// Distance to the sampled point on the light (∞ for directional and environment lights).
    pub distance: f32,
    /// Incident radiance (for a delta light, its irradiance term).
    pub radiance: Rgb,
    /// Solid-angle density of the sample (1 for a delta light).
    pub pdf: f32,
}

impl LightSample {
    /// Radiance over density: what one sample contributes before the BSDF and the cosine.
    #[inline(always)]
    pub fn contribution(&self) -> Rgb {
        self.radiance / self.pdf
    }
}

/// A delta light's sample, computed whether or not it exists so that lane loops need no branch:
/// [`DeltaSample::into_sample`] is what [`Light::sample_li`] returns (the density is 1).
/// [`DeltaSamples`] holds a packet's, lane by lane.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DeltaSample<V: Vector = Vec3> {
    /// Unit direction from the point toward the light.
    pub wi: V,
    /// Distance to the light (∞ for a directional light).
    pub distance: V::R,
    /// The irradiance term.
    pub radiance: V,
    /// Whether light arrives at all; the other fields are meaningless when not.
    pub exists: <V::R as Real>::Mask,
}

impl DeltaSample {
    /// The light sample, if it exists.
    #[inline(always)]
    pub fn into_sample(self) -> Option<LightSample> {
        self.exists.then_some(self.sample())
    }

    /// The light sample, whether or not it exists.
    #[inline(always)]
    pub fn sample(self) -> LightSample {
        LightSample { wi: self.wi, distance: self.distance, radiance: self.radiance, pdf: 1.0 }
    }
}

/// [`DeltaSample`]s for a packet's points, lane-wise.
pub type DeltaSamples = DeltaSample<Vec3s>;

impl DeltaSamples {
    /// Lane `i` is `sample(i)`: the lane form of a light that has none of its own.
    #[inline(always)]
    pub fn from_lanes(sample: impl Fn(usize) -> DeltaSample) -> Self {
        let mut out = DeltaSamples::default();
        let mut exists = [false; LANES];
        for (i, e) in exists.iter_mut().enumerate() {
            let s = sample(i);
            out.wi.set_lane(i, s.wi);
            out.distance.as_mut_array()[i] = s.distance;
            out.radiance.set_lane(i, s.radiance);
            *e = s.exists;
        }
        out.exists = from_bools(&exists);
        out
    }

    /// Every lane `s`.
    #[inline(always)]
    pub fn splat(s: DeltaSample) -> Self {
        DeltaSamples {
            wi: Vec3s::splat(s.wi),
            distance: F32s::splat(s.distance),
            radiance: Vec3s::splat(s.radiance),
            exists: splat_mask(s.exists),
        }
    }
}

/// The closed set of lights.
///
/// An area light carries its transform and sampling tables inline, which makes it the largest variant by
/// far; a scene holds few lights, so they are kept unboxed (no pointer to follow per light sample).
#[derive(Clone, Debug, PartialEq)]
#[allow(clippy::large_enum_variant)]
pub enum Light {
    /// Isotropic point light.
    Point(PointLight),
    /// Spot light with a smooth cone.
    Spot(SpotLight),
    /// Parallel light from a direction.
    Directional(DirectionalLight),
    /// An emitting shape.
    Area(AreaLight),
    /// Light from infinitely far away in every direction.
    Environment(EnvironmentLight),
}

impl Light {
    /// A sample of the light as seen from `p`; `u` is used by area and environment lights only. `None`
    /// when no light reaches `p` from the sample (behind a one-sided emitter, outside a spot's cone).
    #[inline]
    pub fn sample_li(&self, p: Vec3, u: Vec2) -> Option<LightSample> {
        match self {
            Light::Point(l) => l.sample_li(p),
            Light::Spot(l) => l.sample_li(p),
            Light::Directional(l) => Some(l.sample_li()),
            Light::Area(l) => l.sample_li(p, u),
            Light::Environment(l) => l.sample_li(u),
        }
    }

    /// How many samples the direct integrator takes of this light per shading point.
    #[inline]
    pub fn sample_count(&self) -> u32 {
        match self {
            Light::Area(l) => l.samples,
            _ => 1,
        }
    }

    /// Whether the light is a delta distribution (one sample is exact; BSDF sampling can never hit it).
    #[inline]
    pub fn is_delta(&self) -> bool {
        matches!(self, Light::Point(_) | Light::Spot(_) | Light::Directional(_))
    }

    /// Solid-angle density with which [`Light::sample_li`] from `p` picks the point `q` of normal `n`
    /// on this light (area lights; 0 for the others).
    #[inline]
    pub fn pdf_li_at(&self, p: Vec3, q: Vec3, n: Vec3) -> f32 {
        match self {
            Light::Area(a) => a.pdf_li(p, q, n),
            _ => 0.0,
        }
    }

    /// Solid-angle density with which [`Light::sample_li`] picks direction `w` of a light at infinity
    /// (the environment; 0 for the others).
    #[inline]
    pub fn pdf_li_at_infinity(&self, w: Vec3) -> f32 {
        match self {
            Light::Environment(e) => e.pdf_li(w),
            _ => 0.0,
        }
    }

    /// An estimate of the light's power, to choose lights in proportion to it: the luminance-weighted
    /// flux for finite lights; for lights without a position, their radiance times π times
    /// `scene_area`, the cross-section of the scene's bounding sphere.
    pub fn power(&self, scene_area: f32) -> f32 {
        use crate::color::luminance;
        use std::f32::consts::PI;
        match self {
            Light::Point(l) => 4.0 * PI * luminance(l.intensity),
            // The cone's solid angle, taking the falloff at its midpoint.
            Light::Spot(l) => 2.0 * PI * (1.0 - 0.5 * (l.cos_inner + l.cos_outer)) * luminance(l.intensity),
            Light::Directional(l) => luminance(l.irradiance) * scene_area,
            Light::Area(l) => luminance(l.power()),
            Light::Environment(l) => PI * luminance(l.mean_radiance()) * scene_area,
        }
    }
}
