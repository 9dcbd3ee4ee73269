//! The seed's "Cook-Torrance" material: a mix of Oren-Nayar diffuse and a GGX microfacet lobe.
//!
//! f = (1 − metalness) · f_OrenNayar + metalness · D F G / (4 cos θo cos θi)
//!
//! with D the GGX distribution at α = σ² (σ = `roughness`), F Schlick's Fresnel with F0 = `specular`
//! at h · wo, and G either the height-correlated Smith G2 (Heitz 2014; `geometry = "smith"`, default) or
//! the report's Schlick-GGX with k = (σ + 1)²/8 (`geometry = "schlick-ggx"`). Cook & Torrance 1982, "A
//! Reflectance Model for Computer Graphics", ACM ToG 1(1); Walter et al. 2007 for GGX. Reciprocal.
//!
//! The single-scattering lobe loses the energy of multiple scattering between facets at high roughness.
//! `multiscatter = true` adds Kulla & Conty's compensation lobe to the specular part
//! ([`super::kulla_conty`]), coloured by F_ms = F̄² Ē/(1 − F̄(1 − Ē)) with F̄ = F0 + (1 − F0)/21; it needs
//! `geometry = "smith"` (the tables are for the height-correlated G2). The scene file's default is
//! `multiscatter = true` with Smith, but the seed's figure-4 scenes say `multiscatter = false`, the
//! report's model.
//!
//! Sampling: the diffuse lobe (cosine hemisphere, also used for the compensation lobe) or the GGX
//! visible normals, chosen by the lobes' albedo estimates (1 − metalness) ρ and metalness · E_F(μo).
//!
//! ```toml
//! [materials.gold]
//! type = "cook-torrance"
//! diffuse = [1.0, 0.85, 0.57]
//! specular = [1.0, 0.85, 0.57]
//! roughness = 0.3
//! metalness = 1.0
//! ```

use super::microfacet::Ggx;
use super::{Lobe, fresnel, kulla_conty, microfacet, oren_nayar, oren_nayar::OrenNayar, weight_of};
use crate::color::Rgb;
use crate::real::{Real, Vector};
use glam::{Vec2, Vec3};

/// Which masking-shadowing term to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Geometry {
    /// Height-correlated Smith G2 for GGX.
    Smith,
    /// The report's separable Schlick-GGX, k = (σ + 1)²/8.
    SchlickGgx,
}

/// The seed's metalness mix.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CookTorrance {
    diffuse: OrenNayar,
    specular: Rgb,
    roughness: f32,
    alpha: f32,
    metalness: f32,
    geometry: Geometry,
    /// Kulla-Conty colour F_ms, or zero without compensation.
    ms_colour: Rgb,
}

impl CookTorrance {
    /// The material with diffuse colour `diffuse` (Oren-Nayar of slope deviation `diffuse_sigma`
    /// radians), F0 `specular`, roughness σ, metalness in [0, 1].
    pub fn new(
        diffuse: Rgb,
        diffuse_sigma: f32,
        specular: Rgb,
        roughness: f32,
        metalness: f32,
        geometry: Geometry,
    ) -> Self {
        CookTorrance {
            diffuse: OrenNayar::new(diffuse, diffuse_sigma),
            specular,
            roughness,
            alpha: microfacet::alpha_from_roughness(roughness),
            metalness,
            geometry,
            ms_colour: Rgb::ZERO,
        }
    }

    /// The same material with Kulla-Conty's multiple-scattering compensation on or off (off after
    /// [`CookTorrance::new`]). Meaningful with [`Geometry::Smith`] only.
    pub fn with_multiscatter(mut self, on: bool) -> Self {
        self.ms_colour =
            if on { kulla_conty::ms_fresnel(fresnel::schlick_average(self.specular), self.alpha) } else { Rgb::ZERO };
        self
    }

    /// The metalness mix in [0, 1].
    pub fn metalness(&self) -> f32 {
        self.metalness
    }

    /// Whether the compensation lobe is on.
    pub fn multiscatter(&self) -> bool {
        self.ms_colour != Rgb::ZERO
    }

    /// The base colour: the diffuse albedo and F0 mixed by metalness, (1 − m) ρ + m F0.
    pub fn base_colour(&self) -> Rgb {
        self.diffuse.reflectance * (1.0 - self.metalness) + self.specular * self.metalness
    }

    fn ggx(&self) -> Ggx {
        Ggx { ax: self.alpha, ay: self.alpha }
    }

    /// Lobe-selection weights: diffuse (cosine), compensation, GGX visible normals.
    #[inline]
    fn weights(&self, wo: Vec3) -> [f32; 3] {
        let diffuse = (1.0 - self.metalness) * weight_of(self.diffuse.reflectance);
        let ms = self.metalness * weight_of(self.ms_colour) * kulla_conty::ms_albedo(self.alpha, wo.z);
        let spec = self.metalness * weight_of(kulla_conty::schlick_albedo(self.specular, wo.z, self.alpha)).max(1e-4);
        [diffuse, ms, spec]
    }

    /// The density of [`CookTorrance::sample_wi`].
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        microfacet::mixture_pdf(self.weights(wo), &self.ggx(), self.alpha, wo, wi)
    }

    /// Draws wi from the cosine hemisphere, the compensation lobe or the visible normals.
    #[inline]
    pub fn sample_wi(&self, wo: Vec3, uc: f32, u: Vec2) -> Option<(Vec3, Lobe)> {
        microfacet::sample_mixture(self.weights(wo), &self.ggx(), self.alpha, wo, uc, u)
    }

    /// f(wo, wi), both above the surface.
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        let terms = self.terms();
        let mut spec = terms.specular_lobe(wo, wi);
        if self.ms_colour != Rgb::ZERO {
            spec += self.ms_colour * kulla_conty::ms_lobe(self.alpha, wo.z, wi.z);
        }
        terms.mix(terms.diffuse(wo, wi), spec)
    }

    /// D F G / (4 cos θo cos θi).
    #[inline]
    pub fn specular_lobe(&self, wo: Vec3, wi: Vec3) -> Rgb {
        self.terms().specular_lobe(wo, wi)
    }

    /// The parameters of its single-scattering terms.
    #[inline]
    pub fn terms(&self) -> Terms<Vec3> {
        let (a, b) = self.diffuse.coefficients();
        Terms {
            rho: self.diffuse.reflectance,
            a,
            b,
            f0: self.specular,
            roughness: self.roughness,
            alpha: self.alpha,
            metalness: self.metalness,
            smith: self.geometry == Geometry::Smith,
        }
    }
}

/// The parameters of the metalness mix without compensation, at either width (`Terms<Vec3>` for one
/// lane, `Terms<Vec3s>` for a packet).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Terms<V: Vector> {
    /// The diffuse albedo ρ.
    pub rho: V,
    /// Oren & Nayar's A of the diffuse lobe.
    pub a: V::R,
    /// Oren & Nayar's B.
    pub b: V::R,
    /// Schlick's F0.
    pub f0: V,
    /// The roughness σ (Schlick-GGX's k).
    pub roughness: V::R,
    /// GGX's α = σ².
    pub alpha: V::R,
    /// The metalness m.
    pub metalness: V::R,
    /// Smith's height-correlated G2 (else Schlick-GGX).
    pub smith: <V::R as Real>::Mask,
}

impl<V: Vector> Terms<V> {
    /// The Oren-Nayar lobe f_ON (wo, wi above the surface).
    #[inline(always)]
    pub fn diffuse(&self, wo: V, wi: V) -> V {
        oren_nayar::qualitative_eval(self.rho, self.a, self.b, wo, wi)
    }

    /// D F G / (4 cos θo cos θi) (wo, wi above the surface).
    #[inline(always)]
    pub fn specular_lobe(&self, wo: V, wi: V) -> V {
        let zero = V::default();
        let h = (wo + wi).normalize_or(zero);
        // D from the half vector's components (not from h.z alone, which loses the lobe's shape to
        // rounding when α is small).
        let d = Ggx { ax: self.alpha, ay: self.alpha }.d(h);
        let g = V::R::select(
            self.smith,
            microfacet::smith_g2_height_correlated(self.alpha, wo, wi),
            microfacet::schlick_ggx_g2(self.roughness, wo.z(), wi.z()),
        );
        let f = fresnel::schlick(self.f0, h.dot(wo));
        let lobe = f * (d * g / (V::R::splat(4.0) * wo.z() * wi.z()));
        V::select(h.ne(zero), lobe, zero)
    }

    /// (1 − m) `diffuse` + m `specular`, each term taken only where its weight is not zero.
    #[inline(always)]
    pub fn mix(&self, diffuse: V, specular: V) -> V {
        let (zero, one, m) = (V::default(), V::R::splat(1.0), self.metalness);
        let f = V::select(m.lt(one), zero + diffuse * (one - m), zero);
        V::select(m.gt(V::R::splat(0.0)), f + specular * m, f)
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::dir;
    use super::*;
    use std::f32::consts::PI;

    const GOLD: Rgb = Rgb::new(1.0, 0.85, 0.57);

    #[test]
    fn hand_computed_at_normal_incidence() {
        // wo = wi = n: h = n, D = 1/(π α²), F = F0, Smith G2 = 1, so f = F0 / (4 π α²).
        let ct = CookTorrance::new(GOLD, 0.3, GOLD, 0.3, 1.0, Geometry::Smith);
        let f = ct.eval(Vec3::Z, Vec3::Z);
        let expected = GOLD / (4.0 * PI * 0.0081);
        assert!((f - expected).abs().max_element() < 1e-4 * expected.max_element());
        // Schlick-GGX G at cos = 1 is also 1.
        let ct = CookTorrance::new(GOLD, 0.3, GOLD, 0.3, 1.0, Geometry::SchlickGgx);
        assert!((ct.eval(Vec3::Z, Vec3::Z) - expected).abs().max_element() < 1e-4 * expected.max_element());
    }

    #[test]
    fn hand_computed_off_specular() {
        // wo at 30°, wi at 30° on the other side (φ = 180°): h = n, so D = 1/(π α²); F = F0 + (1 − F0)(1 −
        // cos 30°)⁵; Λ(30°) = (−1 + √(1 + α² tan² 30°))/2.
        let alpha = 0.09f32;
        let (wo, wi) = (dir(30.0, 0.0), dir(30.0, 180.0));
        let c = 30f32.to_radians().cos();
        let d = 1.0 / (PI * alpha * alpha);
        let lambda = 0.5 * (-1.0 + (1.0 + alpha * alpha * (1.0 / (c * c) - 1.0)).sqrt());
        let g = 1.0 / (1.0 + 2.0 * lambda);
        let f0 = 0.04f32;
        let fr = f0 + (1.0 - f0) * (1.0 - c).powi(5);
        let expected = d * fr * g / (4.0 * c * c);
        let ct = CookTorrance::new(Rgb::ZERO, 0.0, Rgb::splat(f0), 0.3, 1.0, Geometry::Smith);
        let f = ct.eval(wo, wi).x;
        assert!((f - expected).abs() < 1e-4 * expected, "{f} vs {expected}");
    }

    #[test]
    fn metalness_mixes_linearly() {
        let (wo, wi) = (dir(20.0, 0.0), dir(50.0, 160.0));
        let f0 = CookTorrance::new(GOLD, 0.3, GOLD, 0.3, 0.0, Geometry::Smith).eval(wo, wi);
        let f1 = CookTorrance::new(GOLD, 0.3, GOLD, 0.3, 1.0, Geometry::Smith).eval(wo, wi);
        let fh = CookTorrance::new(GOLD, 0.3, GOLD, 0.3, 0.5, Geometry::Smith).eval(wo, wi);
        assert!((fh - 0.5 * (f0 + f1)).abs().max_element() < 1e-5);
        let on = OrenNayar::new(GOLD, 0.3).eval(wo, wi);
        assert!((f0 - on).abs().max_element() < 1e-7);
    }

    #[test]
    fn reciprocal_for_both_geometries() {
        let (a, b) = (dir(25.0, 30.0), dir(65.0, 200.0));
        for g in [Geometry::Smith, Geometry::SchlickGgx] {
            let ct = CookTorrance::new(GOLD, 0.3, GOLD, 0.5, 0.7, g);
            assert!((ct.eval(a, b) - ct.eval(b, a)).abs().max_element() < 1e-5);
        }
    }

    #[test]
    fn finite_at_grazing_and_zero_roughness() {
        let ct = CookTorrance::new(GOLD, 0.3, GOLD, 0.0, 1.0, Geometry::Smith);
        for (wo, wi) in [(dir(89.99, 0.0), dir(89.99, 180.0)), (Vec3::Z, Vec3::Z), (dir(45.0, 0.0), dir(45.0, 0.0))] {
            assert!(ct.eval(wo, wi).is_finite());
        }
    }
}
