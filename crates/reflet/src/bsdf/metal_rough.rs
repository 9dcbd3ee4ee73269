//! glTF 2.0's metallic-roughness BRDF (Khronos 2021, "glTF 2.0 Specification", Appendix B).
//!
//! metal = F_c(h·wo) S,  dielectric = (1 − F_d(h·wo)) c/π + F_d(h·wo) S,  f = mix(dielectric, metal, m),
//!
//! with c = `base_color`, m = `metallic`, S = D G2 / (4 cos θo cos θi) the isotropic GGX lobe with the
//! height-correlated Smith G2 and α = r², F_c = Schlick with F0 = c, F_d = Schlick with F0 = 0.04 (an
//! index of 1.5). Since both Fresnel terms are Schlick's, f = (1 − m)(1 − F_d) c/π + F_{f0} S with
//! f0 = mix(0.04, c, m). `multiscatter = true` (default) adds Kulla & Conty's lobe for the specular
//! part, coloured by F_ms of f0; without it the metal loses energy at high roughness, with it a white
//! metal (c = 1, m = 1) has albedo 1. Reciprocal (F depends on h·wo = h·wi).
//!
//! Sampling: the cosine hemisphere (diffuse), the compensation lobe's own sampler
//! ([`kulla_conty::sample_ms`]) or the GGX visible normals, chosen by the albedo estimates
//! (1 − m) c (1 − F̄_d), F_ms (1 − E(μo)) and E_F(μo).
//!
//! ```toml
//! [materials.painted]
//! type = "metal-rough"
//! base_color = [0.8, 0.1, 0.1]
//! metallic = 0.0
//! roughness = 0.4
//! ```

use super::microfacet::{self, Ggx};
use super::{Lobe, fresnel, kulla_conty, weight_of};
use crate::color::Rgb;
use glam::{Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;

/// The dielectric F0 of glTF: an index of refraction of 1.5.
pub const DIELECTRIC_F0: f32 = 0.04;

/// The glTF metallic-roughness BRDF.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MetalRough {
    /// Base colour c.
    pub base_color: Rgb,
    /// Metalness m ∈ [0, 1].
    pub metallic: f32,
    alpha: f32,
    f0: Rgb,
    ms_colour: Rgb,
}

impl MetalRough {
    /// The BRDF of base colour `base_color`, metalness `metallic`, perceptual roughness `roughness`.
    pub fn new(base_color: Rgb, metallic: f32, roughness: f32, multiscatter: bool) -> Self {
        let alpha = super::microfacet::alpha_from_roughness(roughness);
        let f0 = Rgb::splat(DIELECTRIC_F0).lerp(base_color, metallic);
        let ms_colour =
            if multiscatter { kulla_conty::ms_fresnel(fresnel::schlick_average(f0), alpha) } else { Rgb::ZERO };
        MetalRough { base_color, metallic, alpha, f0, ms_colour }
    }

    /// Whether the compensation lobe is on.
    pub fn multiscatter(&self) -> bool {
        self.ms_colour != Rgb::ZERO
    }

    fn ggx(&self) -> Ggx {
        Ggx { ax: self.alpha, ay: self.alpha }
    }

    /// f(wo, wi), both above the surface.
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        let h = (wo + wi).normalize_or_zero();
        if h == Vec3::ZERO {
            return Rgb::ZERO;
        }
        let vh = h.dot(wo);
        let g = self.ggx();
        let s = g.reflection(wo, wi, h);
        let fd = DIELECTRIC_F0 + (1.0 - DIELECTRIC_F0) * fresnel::schlick_weight(vh);
        let mut f =
            self.base_color * ((1.0 - self.metallic) * (1.0 - fd) * FRAC_1_PI) + fresnel::schlick(self.f0, vh) * s;
        if self.ms_colour != Rgb::ZERO {
            f += self.ms_colour * kulla_conty::ms_lobe(self.alpha, wo.z, wi.z);
        }
        f
    }

    #[inline]
    fn weights(&self, wo: Vec3) -> [f32; 3] {
        let f_avg_d = DIELECTRIC_F0 + (1.0 - DIELECTRIC_F0) / 21.0;
        let diffuse = (1.0 - self.metallic) * (1.0 - f_avg_d) * weight_of(self.base_color);
        let ms = weight_of(self.ms_colour) * kulla_conty::ms_albedo(self.alpha, wo.z);
        let spec = weight_of(kulla_conty::schlick_albedo(self.f0, wo.z, self.alpha)).max(1e-4);
        [diffuse, ms, spec]
    }

    /// The density of [`MetalRough::sample_wi`].
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        microfacet::mixture_pdf(self.weights(wo), &self.ggx(), self.alpha, wo, wi)
    }

    /// Draws wi from the cosine hemisphere, the compensation lobe or the visible normals.
    #[inline]
    pub fn sample_wi(&self, wo: Vec3, uc: f32, u: Vec2) -> Option<(Vec3, Lobe)> {
        microfacet::sample_mixture(self.weights(wo), &self.ggx(), self.alpha, wo, uc, u)
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::dir;
    use super::*;

    /// The specification's formulas written out as it states them (mix of the two BRDFs, the
    /// visibility term V = G2 / (4 |N·L| |N·V|) in its closed form).
    fn reference(c: Rgb, m: f32, r: f32, wo: Vec3, wi: Vec3) -> Rgb {
        let a = r * r;
        let a2 = a * a;
        let h = (wo + wi).normalize();
        let (nl, nv, nh, vh) = (wi.z, wo.z, h.z, h.dot(wo));
        let d = a2 / (std::f32::consts::PI * (nh * nh * (a2 - 1.0) + 1.0).powi(2));
        let v = 0.5 / (nl * (nv * nv * (1.0 - a2) + a2).sqrt() + nv * (nl * nl * (1.0 - a2) + a2).sqrt());
        let spec = d * v;
        let fc = c + (Rgb::ONE - c) * (1.0 - vh).powi(5);
        let metal = fc * spec;
        let fd = 0.04 + 0.96 * (1.0 - vh).powi(5);
        let dielectric = c / std::f32::consts::PI * (1.0 - fd) + Rgb::splat(spec * fd);
        dielectric * (1.0 - m) + metal * m
    }

    #[test]
    fn matches_the_specification() {
        let c = Rgb::new(0.9, 0.5, 0.2);
        for m in [0.0, 0.3, 1.0] {
            for r in [0.2, 0.5, 1.0] {
                let b = MetalRough::new(c, m, r, false);
                for (wo, wi) in [(dir(30.0, 0.0), dir(50.0, 170.0)), (dir(70.0, 10.0), dir(20.0, 100.0))] {
                    let (f, e) = (b.eval(wo, wi), reference(c, m, r, wo, wi));
                    assert!((f - e).abs().max_element() < 1e-4 * e.max_element(), "m={m} r={r}: {f} vs {e}");
                }
            }
        }
    }
}
