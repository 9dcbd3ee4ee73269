//! A rough conductor: an anisotropic GGX lobe with a conductor Fresnel, optionally energy-compensated.
//!
//! f = F(h·wo) D(h) G2(wo, wi) / (4 cos θo cos θi) [+ F_ms f_ms]
//!
//! with D the anisotropic GGX distribution (αx, αy) = (r_u², r_v²), G2 the height-correlated Smith term
//! (Heitz 2014), F one of [`Fresnel`]: the exact conductor equations with a complex index (a named metal
//! of [`super::fresnel::METALS`] or `eta`, `k` given), the F82-tint model (OpenPBR's metal: `base_color`
//! and `specular_color`), or Schlick. `multiscatter = true` (default) adds Kulla & Conty's lobe
//! ([`super::kulla_conty`]) coloured by F_ms = F̄²Ē/(1 − F̄(1 − Ē)); for an anisotropic surface its tables
//! are read at α = √(αx αy), a rough approximation that restores only part of the energy (measured
//! albedo 0.64–0.77 at F = 1, r = (0.3, 1), see `docs/materials.md`). Reciprocal; energy-preserving at
//! F = 1 with compensation when isotropic, energy-conserving otherwise.
//!
//! Sampling: the visible normals (Dupuy & Benyoub 2023), plus the compensation lobe's own sampler
//! ([`kulla_conty::sample_ms`]), chosen by their albedo estimates.
//!
//! ```toml
//! [materials.gold]
//! type = "conductor"
//! metal = "gold"
//! roughness = 0.3
//! ```

use super::fresnel::Fresnel;
use super::microfacet::{self, Ggx};
use super::{Lobe, kulla_conty, weight_of};
use crate::color::Rgb;
use glam::{Vec2, Vec3};

/// A rough conductor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conductor {
    /// The microfacet distribution.
    pub ggx: Ggx,
    /// The Fresnel term.
    pub fresnel: Fresnel,
    ms_colour: Rgb,
}

impl Conductor {
    /// The conductor with distribution `ggx` and Fresnel `fresnel`, compensated if `multiscatter`.
    pub fn new(ggx: Ggx, fresnel: Fresnel, multiscatter: bool) -> Self {
        let ms_colour =
            if multiscatter { kulla_conty::ms_fresnel(fresnel.average(), ggx.alpha_mean()) } else { Rgb::ZERO };
        Conductor { ggx, fresnel, ms_colour }
    }

    /// Whether the compensation lobe is on.
    pub fn multiscatter(&self) -> bool {
        self.ms_colour != Rgb::ZERO
    }

    /// f(wo, wi), both above the surface.
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        let h = (wo + wi).normalize_or_zero();
        if h == Vec3::ZERO {
            return Rgb::ZERO;
        }
        let single = self.ggx.reflection(wo, wi, h);
        let mut f = self.fresnel.eval(h.dot(wo)) * single;
        if self.ms_colour != Rgb::ZERO {
            f += self.ms_colour * kulla_conty::ms_lobe(self.ggx.alpha_mean(), wo.z, wi.z);
        }
        f
    }

    #[inline]
    fn weights(&self, wo: Vec3) -> [f32; 3] {
        // Without compensation there is one lobe, whatever its weight: skip the Fresnel and E(µ).
        if self.ms_colour == Rgb::ZERO {
            return [0.0, 0.0, 1.0];
        }
        let a = self.ggx.alpha_mean();
        let spec = weight_of(self.fresnel.eval(wo.z)) * kulla_conty::e(wo.z, a);
        [0.0, weight_of(self.ms_colour) * kulla_conty::ms_albedo(a, wo.z), spec.max(1e-4)]
    }

    /// The density of [`Conductor::sample_wi`].
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        microfacet::mixture_pdf(self.weights(wo), &self.ggx, self.ggx.alpha_mean(), wo, wi)
    }

    /// Draws wi from the visible normals or the compensation lobe.
    #[inline]
    pub fn sample_wi(&self, wo: Vec3, uc: f32, u: Vec2) -> Option<(Vec3, Lobe)> {
        microfacet::sample_mixture(self.weights(wo), &self.ggx, self.ggx.alpha_mean(), wo, uc, u)
    }
}

#[cfg(test)]
mod tests {
    use super::super::fresnel::{conductor, metal};
    use super::super::test_util::dir;
    use super::*;
    use std::f32::consts::PI;

    #[test]
    fn hand_value_at_normal_incidence() {
        // wo = wi = n: h = n, D = 1/(π αx αy), G2 = 1: f = F(1)/(4 π αx αy).
        let gold = metal("gold").unwrap();
        let c = Conductor::new(Ggx { ax: 0.2, ay: 0.4 }, Fresnel::Conductor { eta: gold.eta, k: gold.k }, false);
        let expected = conductor(1.0, gold.eta, gold.k) / (4.0 * PI * 0.08);
        let f = c.eval(Vec3::Z, Vec3::Z);
        assert!((f - expected).abs().max_element() < 1e-4 * expected.max_element(), "{f} vs {expected}");
    }

    #[test]
    fn anisotropy_stretches_the_lobe_along_x() {
        // With αx > αy the highlight is wider in the x–z plane: off-specular directions rotated in x
        // keep more of f than the same rotation in y.
        let c = Conductor::new(Ggx { ax: 0.5, ay: 0.05 }, Fresnel::Schlick(Rgb::ONE), false);
        let wo = Vec3::Z;
        let (fx, fy) = (c.eval(wo, dir(20.0, 0.0)).x, c.eval(wo, dir(20.0, 90.0)).x);
        assert!(fx > 10.0 * fy, "{fx} vs {fy}");
    }
}
