//! Reflectance models.
//!
//! Conventions, the same for every model:
//! * directions are in the local shading frame: `z` is the shading normal, so cos θ = `w.z`;
//! * `wo` points toward the viewer and `wi` toward the light, both unit length, away from the surface;
//! * `eval(wo, wi)` returns the BRDF value f in sr⁻¹, *without* the cosine factor;
//! * `sample(wo, uc, u)` draws `wi` from the random numbers it is given (`uc` picks a lobe, `u` the
//!   direction; no random number generator lives in a BSDF) and returns f, the solid-angle pdf and the
//!   weight f·|cos θi|/pdf; `pdf(wo, wi)` is the density `sample` draws from, exactly;
//! * these models reflect only: f = 0 and pdf = 0 when `wo` or `wi` is below the surface.
//!
//! Each model's mathematics lives in its own file as small pure functions; [`Bsdf`] is the closed set
//! that a material hands to the integrator, dispatched with one `match` per method. [`validate`] is the
//! battery of checks every model passes.

pub mod conductor;
pub mod cook_torrance;
pub mod eon;
pub mod fresnel;
pub mod kulla_conty;
#[rustfmt::skip]
mod kulla_conty_table;
pub mod lambert;
pub(crate) mod lanes;
pub mod measured;
pub mod metal_rough;
pub mod microfacet;
pub mod oren_nayar;
pub mod phong;
pub mod rough_plastic;
pub mod specular;
pub mod validate;

pub use conductor::Conductor;
pub use cook_torrance::{CookTorrance, Geometry};
pub use eon::Eon;
pub use fresnel::Fresnel;
pub use lambert::Lambert;
pub use measured::Measured;
pub use metal_rough::MetalRough;
pub use oren_nayar::{Fujii, OrenNayar};
pub use phong::{Plastic, SpecularForm};
pub use rough_plastic::RoughPlastic;
pub use specular::{Dielectric, Mirror};

use crate::color::{Rgb, luminance};
use crate::real::Real;
use crate::sampling::{mix64, u32_to_unit_f32};
use glam::{Vec2, Vec3};

/// Which kind of lobe a sample came from (a small set of flags).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Lobe(u8);

impl Lobe {
    /// Reflection (every lobe of these models).
    pub const REFLECTION: Lobe = Lobe(1);
    /// A diffuse lobe (broad, cosine-like).
    pub const DIFFUSE: Lobe = Lobe(2);
    /// A glossy lobe (a microfacet or Phong highlight).
    pub const GLOSSY: Lobe = Lobe(4);
    /// Diffuse reflection.
    pub const DIFFUSE_REFLECTION: Lobe = Lobe(1 | 2);
    /// Glossy reflection.
    pub const GLOSSY_REFLECTION: Lobe = Lobe(1 | 4);
    /// A delta lobe: one direction only (a mirror, smooth glass).
    pub const SPECULAR: Lobe = Lobe(8);
    /// Transmission through the surface.
    pub const TRANSMISSION: Lobe = Lobe(16);
    /// Mirror reflection.
    pub const SPECULAR_REFLECTION: Lobe = Lobe(1 | 8);
    /// Refraction through a smooth interface.
    pub const SPECULAR_TRANSMISSION: Lobe = Lobe(8 | 16);

    /// Whether all of `other`'s flags are set.
    #[inline]
    pub fn contains(self, other: Lobe) -> bool {
        self.0 & other.0 == other.0
    }
}

/// A direction drawn by [`Bsdf::sample`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BsdfSample {
    /// The incident direction, toward the light.
    pub wi: Vec3,
    /// f(wo, wi), sr⁻¹.
    pub f: Rgb,
    /// Solid-angle density of `wi`, sr⁻¹ (the whole mixture's, not only the chosen lobe's).
    pub pdf: f32,
    /// f · |cos θi| / pdf.
    pub weight: Rgb,
    /// The lobe that was chosen.
    pub lobe: Lobe,
}

/// A Monte Carlo estimate of a directional albedo, with its standard error per channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AlbedoEstimate {
    /// ∫ f cos θi dωi estimated.
    pub mean: Rgb,
    /// Standard error of `mean`.
    pub std_error: Rgb,
    /// The number of samples.
    pub samples: u32,
}

/// How a model treats energy.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Energy {
    /// Albedo exactly 1 for white parameters (up to its tables' accuracy).
    Preserving,
    /// Albedo ≤ 1 for white parameters.
    Conserving,
    /// Can reflect more than it receives (the seed's classic Phong, the qualitative Oren-Nayar at grazing
    /// angles, approximate anisotropic compensation): nothing is claimed; reported, never asserted.
    NotConserving,
}

/// The closed set of reflectance models.
///
/// `Clone`, not `Copy`: a measured BRDF holds its table by reference count.
#[derive(Clone, Debug, PartialEq)]
pub enum Bsdf {
    /// Ideal diffuse reflection.
    Lambert(Lambert),
    /// Rough diffuse reflection, Oren & Nayar's qualitative model (the seed's).
    OrenNayar(OrenNayar),
    /// Rough diffuse reflection, Fujii's improved Oren-Nayar.
    Fujii(Fujii),
    /// Energy-preserving Oren-Nayar (EON), OpenPBR's diffuse.
    Eon(Eon),
    /// Lambert diffuse plus a Phong lobe.
    Plastic(Plastic),
    /// The seed's mix of Oren-Nayar and a GGX microfacet specular lobe.
    CookTorrance(CookTorrance),
    /// A rough metal: GGX (anisotropic) with an exact, F82-tint or Schlick Fresnel.
    Conductor(Conductor),
    /// glTF 2.0's metallic-roughness BRDF.
    MetalRough(MetalRough),
    /// A GGX dielectric coat over a diffuse base, energy-coupled.
    RoughPlastic(RoughPlastic),
    /// A perfect mirror (delta lobe).
    Mirror(Mirror),
    /// Smooth glass: delta reflection and refraction.
    Dielectric(Dielectric),
    /// A measured, tabulated isotropic BRDF (a MERL file).
    Measured(Measured),
}

impl Bsdf {
    /// Whether it depends on the azimuth about the normal (an anisotropic conductor), so that its
    /// frame's tangent matters.
    #[inline]
    pub fn is_anisotropic(&self) -> bool {
        matches!(self, Bsdf::Conductor(c) if c.ggx.ax != c.ggx.ay)
    }

    /// f(wo, wi) in sr⁻¹, without the cosine; zero unless both directions are above the surface.
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Rgb::ZERO;
        }
        match self {
            Bsdf::Lambert(b) => b.eval(wo, wi),
            Bsdf::OrenNayar(b) => b.eval(wo, wi),
            Bsdf::Fujii(b) => b.eval(wo, wi),
            Bsdf::Eon(b) => b.eval(wo, wi),
            Bsdf::Plastic(b) => b.eval(wo, wi),
            Bsdf::CookTorrance(b) => b.eval(wo, wi),
            Bsdf::Conductor(b) => b.eval(wo, wi),
            Bsdf::MetalRough(b) => b.eval(wo, wi),
            Bsdf::RoughPlastic(b) => b.eval(wo, wi),
            Bsdf::Measured(b) => b.eval(wo, wi),
            Bsdf::Mirror(_) | Bsdf::Dielectric(_) => Rgb::ZERO,
        }
    }

    /// The solid-angle density with which [`Bsdf::sample`] returns `wi`, sr⁻¹.
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        match self {
            Bsdf::Lambert(_) | Bsdf::OrenNayar(_) | Bsdf::Fujii(_) => lambert::pdf(wi),
            Bsdf::Eon(b) => b.pdf(wo, wi),
            Bsdf::Plastic(b) => b.pdf(wo, wi),
            Bsdf::CookTorrance(b) => b.pdf(wo, wi),
            Bsdf::Conductor(b) => b.pdf(wo, wi),
            Bsdf::MetalRough(b) => b.pdf(wo, wi),
            Bsdf::RoughPlastic(b) => b.pdf(wo, wi),
            Bsdf::Measured(b) => b.pdf(wo, wi),
            Bsdf::Mirror(_) | Bsdf::Dielectric(_) => 0.0,
        }
    }

    /// f and pdf together (what a light-sampling integrator needs for its MIS weight).
    #[inline]
    pub fn eval_pdf(&self, wo: Vec3, wi: Vec3) -> (Rgb, f32) {
        (self.eval(wo, wi), self.pdf(wo, wi))
    }

    /// Draws wi given wo: `uc` ∈ [0, 1) chooses a lobe, `u` ∈ [0, 1)² the direction in it. `None` when
    /// wo is below the surface or the drawn direction is (wi below the surface, zero density).
    #[inline]
    pub fn sample(&self, wo: Vec3, uc: f32, u: Vec2) -> Option<BsdfSample> {
        match self {
            Bsdf::Mirror(m) => return m.sample(wo),
            Bsdf::Dielectric(d) => return d.sample(wo, uc),
            _ => {}
        }
        if wo.z <= 0.0 {
            return None;
        }
        let (wi, lobe) = match self {
            Bsdf::Lambert(_) | Bsdf::OrenNayar(_) | Bsdf::Fujii(_) => {
                (lambert::sample_wi(u.x, u.y), Lobe::DIFFUSE_REFLECTION)
            }
            Bsdf::Eon(b) => b.sample_wi(wo, uc, u),
            Bsdf::Plastic(b) => b.sample_wi(wo, uc, u)?,
            Bsdf::CookTorrance(b) => b.sample_wi(wo, uc, u)?,
            Bsdf::Conductor(b) => b.sample_wi(wo, uc, u)?,
            Bsdf::MetalRough(b) => b.sample_wi(wo, uc, u)?,
            Bsdf::RoughPlastic(b) => b.sample_wi(wo, uc, u)?,
            Bsdf::Measured(b) => b.sample_wi(wo, uc, u)?,
            Bsdf::Mirror(_) | Bsdf::Dielectric(_) => unreachable!("delta lobes are sampled above"),
        };
        if wi.z <= 0.0 || !wi.is_finite() {
            return None;
        }
        let (f, pdf) = self.eval_pdf(wo, wi);
        if !(pdf > 0.0 && pdf.is_finite()) {
            return None;
        }
        Some(BsdfSample { wi, f, pdf, weight: f * (wi.z / pdf), lobe })
    }

    /// The directional albedo ∫ f |cos θi| dωi seen from `wo` (the radiance throughput), estimated
    /// with `samples` draws of [`Bsdf::sample`] by [`validate::estimate_albedo`] (randomised
    /// quasi-Monte Carlo, fixed by `seed`: the same call always gives the same estimate).
    pub fn albedo(&self, wo: Vec3, samples: u32, seed: u64) -> AlbedoEstimate {
        validate::estimate_albedo(self, wo, samples, seed).throughput
    }

    /// The model's base colour, in [0, 1] per channel: what the albedo AOV shows (the "albedo" a denoiser
    /// such as Open Image Denoise takes). A measured BRDF's directional albedo at normal incidence; the
    /// diffuse reflectance of the diffuse models (Lambert,
    /// Oren-Nayar, EON; plastic's and rough-plastic's `diffuse`), the base colour of the metalness models
    /// ((1 − m) ρ + m F0 for Cook-Torrance, glTF's `base_color`), a conductor's reflectance at normal
    /// incidence F(1), a mirror's reflectance and glass's transmittance (the integrator follows delta
    /// surfaces, multiplying these, to the first non-delta one).
    pub fn base_colour(&self) -> Rgb {
        match self {
            Bsdf::Lambert(b) => b.reflectance,
            Bsdf::OrenNayar(b) => b.reflectance,
            Bsdf::Fujii(b) => b.reflectance,
            Bsdf::Eon(b) => b.reflectance,
            Bsdf::Plastic(b) => b.diffuse,
            Bsdf::CookTorrance(b) => b.base_colour(),
            Bsdf::Conductor(b) => b.fresnel.eval(1.0),
            Bsdf::MetalRough(b) => b.base_color,
            Bsdf::RoughPlastic(b) => b.diffuse,
            Bsdf::Mirror(b) => b.reflectance,
            Bsdf::Dielectric(b) => b.transmittance,
            Bsdf::Measured(b) => b.base_colour(),
        }
        .clamp(Rgb::ZERO, Rgb::ONE)
    }

    /// A short name of the model, as the scene file spells its type.
    pub fn name(&self) -> &'static str {
        match self {
            Bsdf::Lambert(_) => "lambert",
            Bsdf::OrenNayar(_) => "oren-nayar (qualitative)",
            Bsdf::Fujii(_) => "oren-nayar (fujii)",
            Bsdf::Eon(_) => "oren-nayar (eon)",
            Bsdf::Plastic(p) => match p.form {
                SpecularForm::Classic => "plastic (classic)",
                SpecularForm::Normalized => "plastic (normalized)",
            },
            Bsdf::CookTorrance(_) => "cook-torrance",
            Bsdf::Conductor(_) => "conductor",
            Bsdf::MetalRough(_) => "metal-rough",
            Bsdf::RoughPlastic(_) => "rough-plastic",
            Bsdf::Mirror(_) => "mirror",
            Bsdf::Dielectric(_) => "glass",
            Bsdf::Measured(_) => "measured",
        }
    }

    /// Whether the model has only delta lobes (`eval` and `pdf` are zero; only `sample` gives light).
    #[inline]
    pub fn is_delta(&self) -> bool {
        matches!(self, Bsdf::Mirror(_) | Bsdf::Dielectric(_))
    }

    /// Whether light can pass through the surface: the integrator must then keep the shape's own
    /// normal (which side is inside matters) instead of turning it toward the viewer.
    #[inline]
    pub fn transmits(&self) -> bool {
        matches!(self, Bsdf::Dielectric(_))
    }

    /// Whether f(wo, wi) = f(wi, wo). Only the seed's classic Phong (ks cosˢα / cos θi) is not.
    pub fn is_reciprocal(&self) -> bool {
        !matches!(self, Bsdf::Plastic(Plastic { form: SpecularForm::Classic, .. }))
    }

    /// How the model treats energy (for white parameters: reflectances of 1, F = 1). Measured, not
    /// assumed: see `docs/materials.md` for the albedo tables behind each answer.
    pub fn energy(&self) -> Energy {
        match self {
            Bsdf::Lambert(_) | Bsdf::Eon(_) | Bsdf::RoughPlastic(_) | Bsdf::Dielectric(_) | Bsdf::Mirror(_) => {
                Energy::Preserving
            }
            Bsdf::OrenNayar(_) => Energy::NotConserving,
            // Measurements can exceed 1 at grazing angles (noise, extrapolated entries): reported only.
            Bsdf::Measured(_) => Energy::NotConserving,
            Bsdf::Plastic(p) if p.form == SpecularForm::Classic => Energy::NotConserving,
            // The seed's mix inherits the qualitative Oren-Nayar's excess at grazing angles.
            Bsdf::CookTorrance(c) if c.metalness() < 1.0 => Energy::NotConserving,
            Bsdf::CookTorrance(c) if c.multiscatter() => Energy::Preserving,
            Bsdf::Conductor(c) if c.multiscatter() && c.ggx.ax == c.ggx.ay => Energy::Preserving,
            // Anisotropic compensation reads the isotropic tables at √(αx αy): from 0.64 to 1.05 at
            // F = 1 (docs/materials.md), so nothing is claimed.
            Bsdf::Conductor(c) if c.multiscatter() => Energy::NotConserving,
            // glTF's dielectric, (1 − F(v·h)) c/π + F S, exceeds 1 at grazing angles.
            Bsdf::MetalRough(m) if m.metallic < 1.0 => Energy::NotConserving,
            Bsdf::MetalRough(m) if m.multiscatter() => Energy::Preserving,
            _ => Energy::Conserving,
        }
    }
}

/// Three uniform numbers in [0, 1) for sample `index` of stream `seed` (SplitMix64-hashed, so the same
/// arguments always give the same numbers).
#[inline]
pub fn random_triple(seed: u64, index: u64) -> (f32, Vec2) {
    let k = mix64(mix64(seed ^ 0x5bd1_e995) ^ index);
    let a = mix64(k);
    let b = mix64(k ^ 0x9e37_79b9_7f4a_7c15);
    (u32_to_unit_f32(a as u32), Vec2::new(u32_to_unit_f32((a >> 32) as u32), u32_to_unit_f32(b as u32)))
}

/// Picks lobe k with probability wₖ / Σw using `uc`; returns its index and the probabilities. All
/// weights zero (a black material) gives `None`.
#[inline]
pub(crate) fn choose_lobe<const K: usize>(uc: f32, weights: [f32; K]) -> Option<(usize, [f32; K])> {
    let total: f32 = weights.iter().sum();
    if !(total > 0.0 && total.is_finite()) {
        return None;
    }
    let p = weights.map(|w| w / total);
    let mut acc = 0.0;
    for (k, pk) in p.iter().enumerate() {
        acc += pk;
        if uc < acc && *pk > 0.0 {
            return Some((k, p));
        }
    }
    // Rounding left uc ≥ Σp: take the last lobe of non-zero probability.
    let k = p.iter().rposition(|&x| x > 0.0)?;
    Some((k, p))
}

/// [`choose_lobe`] between two lobes of probabilities `p` (from [`lobe_probabilities`]), at either
/// width: whether a lobe is drawn (not for a black material, `p` = 0) and whether it is the first.
#[inline(always)]
pub(crate) fn two_lobes<T: Real>(uc: T, p: [T; 2]) -> (T::Mask, T::Mask) {
    let zero = T::splat(0.0);
    let (first, second) = (p[0].gt(zero), p[1].gt(zero));
    // choose_lobe takes the first where uc < p₀ and, past it, the second unless its probability is 0.
    (first | second, (uc.lt(p[0]) & first) | !second)
}

/// The probabilities of [`choose_lobe`] without choosing.
#[inline]
pub(crate) fn lobe_probabilities<const K: usize>(weights: [f32; K]) -> [f32; K] {
    let total: f32 = weights.iter().sum();
    if !(total > 0.0 && total.is_finite()) {
        return [0.0; K];
    }
    weights.map(|w| w / total)
}

/// Luminance as a lobe-selection weight (never negative).
#[inline]
pub(crate) fn weight_of(c: Rgb) -> f32 {
    luminance(c).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::SampleStream;

    #[test]
    fn two_lobes_chooses_as_choose_lobe() {
        let mut s = SampleStream::new(29, 0, 0);
        let cases = [[0.0, 0.0], [1.0, 0.0], [0.0, 2.0], [0.3, 0.7], [1e-30, 1.0], [f32::INFINITY, 1.0]];
        for round in 0..5000 {
            let w = if round < cases.len() { cases[round] } else { [s.next_1d() * 2.0, s.next_1d()] };
            let uc = if round % 7 == 0 { 1.0 - f32::EPSILON / 2.0 } else { s.next_1d() };
            let (drawn, first) = two_lobes(uc, lobe_probabilities(w));
            let want = choose_lobe(uc, w);
            assert_eq!(drawn, want.is_some(), "{w:?} {uc}");
            if let Some((k, _)) = want {
                assert_eq!(first, k == 0, "{w:?} {uc}");
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod test_util {
    use glam::Vec3;

    /// A unit direction from spherical angles in degrees (θ from the normal, φ in the tangent plane).
    pub fn dir(theta_deg: f32, phi_deg: f32) -> Vec3 {
        let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
        Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
    }
}
