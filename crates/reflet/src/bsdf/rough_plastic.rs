//! A rough plastic: a GGX dielectric coat over a diffuse base, energy-coupled.
//!
//! f = F(h·wo) D G2 / (4 cos θo cos θi) + ρ/π · (1 − E_F(μo)) (1 − E_F(μi)) / (1 − Ē_F)
//!
//! with F Schlick's Fresnel of F0 = ((η − 1)/(η + 1))² (η = `ior`), D and G2 isotropic GGX with the
//! height-correlated Smith term, E_F(μ) = F0 E(μ) + (1 − F0) E₅(μ) the coat's directional albedo and Ē_F
//! its hemispherical average ([`super::kulla_conty`]'s tables). The base sees the light the coat did not
//! reflect, on the way in and on the way out, normalised so that a white base (ρ = 1) gives albedo
//! E_F(μo) + (1 − E_F(μo)) = 1: energy-preserving, and reciprocal. The coupling is Kelemen &
//! Szirmay-Kalos 2001, "A Microfacet Based Coupled Specular-Matte BRDF Model with Importance Sampling",
//! Eurographics short presentations, with Kulla & Conty's tabulated albedos. Schlick's Fresnel (rather
//! than the exact dielectric one) makes E_F exact from two tables; internal reflections in the coat
//! are not modelled (the base is not darkened or saturated by them).
//!
//! Sampling: the visible normals or the cosine hemisphere, chosen by E_F(μo) and ρ (1 − E_F(μo)).
//!
//! ```toml
//! [materials.red_plastic]
//! type = "rough-plastic"
//! diffuse = [0.8, 0.1, 0.1]
//! roughness = 0.3
//! ior = 1.5
//! ```

use super::microfacet::{self, Ggx};
use super::{Lobe, fresnel, kulla_conty, weight_of};
use crate::color::Rgb;
use glam::{Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;

/// GGX coat over a diffuse base.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoughPlastic {
    /// Base albedo ρ.
    pub diffuse: Rgb,
    alpha: f32,
    f0: f32,
    /// 1 / (1 − Ē_F), or 0 when the coat reflects everything.
    base_norm: f32,
}

impl RoughPlastic {
    /// The plastic of base albedo `diffuse`, coat roughness `roughness` (α = r²) and index `ior`.
    pub fn new(diffuse: Rgb, roughness: f32, ior: f32) -> Self {
        let alpha = super::microfacet::alpha_from_roughness(roughness);
        let f0 = fresnel::f0_from_ior(ior);
        let avg = f0 * kulla_conty::e_avg(alpha) + (1.0 - f0) * kulla_conty::e5_avg(alpha);
        let base_norm = if avg < 1.0 - 1e-6 { 1.0 / (1.0 - avg) } else { 0.0 };
        RoughPlastic { diffuse, alpha, f0, base_norm }
    }

    fn ggx(&self) -> Ggx {
        Ggx { ax: self.alpha, ay: self.alpha }
    }

    /// E_F(μ), the coat's directional albedo.
    #[inline]
    pub fn coat_albedo(&self, mu: f32) -> f32 {
        self.f0 * kulla_conty::e(mu, self.alpha) + (1.0 - self.f0) * kulla_conty::e5(mu, self.alpha)
    }

    /// f(wo, wi), both above the surface.
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        let h = (wo + wi).normalize_or_zero();
        if h == Vec3::ZERO {
            return Rgb::ZERO;
        }
        let g = self.ggx();
        let f = self.f0 + (1.0 - self.f0) * fresnel::schlick_weight(h.dot(wo));
        let coat = f * g.d(h) * g.g2(wo, wi) / (4.0 * wo.z * wi.z);
        let base = (1.0 - self.coat_albedo(wo.z)).max(0.0) * (1.0 - self.coat_albedo(wi.z)).max(0.0) * self.base_norm;
        Rgb::splat(coat) + self.diffuse * (FRAC_1_PI * base)
    }

    #[inline]
    fn weights(&self, wo: Vec3) -> [f32; 3] {
        let e = self.coat_albedo(wo.z);
        [weight_of(self.diffuse) * (1.0 - e).max(0.0), 0.0, e.max(1e-4)]
    }

    /// The density of [`RoughPlastic::sample_wi`].
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        microfacet::mixture_pdf(self.weights(wo), &self.ggx(), self.alpha, wo, wi)
    }

    /// Draws wi from the base (cosine) or the coat (visible normals).
    #[inline]
    pub fn sample_wi(&self, wo: Vec3, uc: f32, u: Vec2) -> Option<(Vec3, Lobe)> {
        microfacet::sample_mixture(self.weights(wo), &self.ggx(), self.alpha, wo, uc, u)
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::dir;
    use super::*;

    #[test]
    fn base_term_by_hand() {
        // Far from the highlight the coat term vanishes; the base is ρ/π (1 − E_F(μo))(1 − E_F(μi))/(1 − Ē_F).
        let p = RoughPlastic::new(Rgb::splat(0.5), 0.1, 1.5);
        let (wo, wi) = (dir(10.0, 0.0), dir(60.0, 0.0));
        let alpha = 0.01f32;
        let ef = |mu: f32| 0.04 * kulla_conty::e(mu, alpha) + 0.96 * kulla_conty::e5(mu, alpha);
        let avg = 0.04 * kulla_conty::e_avg(alpha) + 0.96 * kulla_conty::e5_avg(alpha);
        let expected = 0.5 / std::f32::consts::PI * (1.0 - ef(wo.z)) * (1.0 - ef(wi.z)) / (1.0 - avg);
        let f = p.eval(wo, wi).x;
        assert!((f - expected).abs() < 5e-4 * expected, "{f} vs {expected}");
        // A smooth coat at normal incidence reflects F0 = 0.04, so the base gets nearly 0.96.
        assert!((ef(1.0) - 0.04).abs() < 2e-3);
    }
}
