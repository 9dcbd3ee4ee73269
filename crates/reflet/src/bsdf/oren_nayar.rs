//! Oren-Nayar rough diffuse reflection: the qualitative model (the seed's) and Fujii's improved form.
//!
//! Both are sampled with the cosine-weighted hemisphere (pdf = cos θi / π). The energy-preserving EON
//! is in [`super::eon`].
//!
//! ## Qualitative (`model = "qualitative"`, the default)
//!
//! Oren & Nayar 1994, "Generalization of Lambert's Reflectance Model", SIGGRAPH '94, eq. 30:
//!
//! f = ρ/π · (A + B · max(0, cos(φi − φo)) · sin α · tan β),
//! A = 1 − 0.5 σ²/(σ² + 0.33), B = 0.45 σ²/(σ² + 0.09), α = max(θi, θo), β = min(θi, θo),
//!
//! with σ the standard deviation of the facet slopes in radians. The azimuth difference is measured in
//! the tangent plane, so the value does not change when the scene is rotated. Using
//! cos(φi − φo) · sin θi · sin θo = wi.x wo.x + wi.y wo.y and sin α tan β = sin θi sin θo / max(cos θi,
//! cos θo), the whole term needs no trigonometry. Reciprocal; not energy-preserving (it loses energy at
//! large σ, and its albedo is not bounded by ρ at grazing angles).
//!
//! ```toml
//! [materials.rough]
//! type = "oren-nayar"
//! reflectance = [0.5, 0.5, 0.5]
//! sigma = 0.4
//! ```
//!
//! ## Fujii (`model = "fujii"`)
//!
//! Fujii 2012, "A tiny improvement of Oren-Nayar reflectance model" (technical note), in the form the
//! EON paper calls FON (Portsmouth, Kutz & Hill 2024, eq. 4):
//!
//! f = ρ/π · A (1 + r s/t),  A = 1 / (1 + (1/2 − 2/(3π)) r),
//! s = wi·wo − cos θi cos θo,  t = max(cos θi, cos θo) if s > 0, else 1,
//!
//! with r = `roughness` ∈ [0, 1]. Reciprocal and energy-conserving: its directional albedo is
//! ρ E_F(μo) with E_F in closed form ([`super::eon::fon_albedo`]), below ρ; at r = 1 it loses 1 − A ≈ 22 %
//! at normal incidence, the energy that EON's multiple-scattering lobe gives back.
//!
//! ```toml
//! [materials.rough]
//! type = "oren-nayar"
//! model = "fujii"
//! reflectance = [0.5, 0.5, 0.5]
//! roughness = 0.5
//! ```

use crate::color::Rgb;
use crate::real::{Real, Vector};
use glam::Vec3;
use std::f32::consts::FRAC_1_PI;

/// The qualitative Oren-Nayar model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrenNayar {
    /// Albedo ρ of the facets.
    pub reflectance: Rgb,
    a: f32,
    b: f32,
}

impl OrenNayar {
    /// The model for facet albedo `reflectance` and slope deviation `sigma` (radians, ≥ 0).
    pub fn new(reflectance: Rgb, sigma: f32) -> Self {
        let (a, b) = coefficients(sigma);
        OrenNayar { reflectance, a, b }
    }

    /// f(wo, wi), both above the surface.
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        qualitative_eval(self.reflectance, self.a, self.b, wo, wi)
    }

    /// The scalar `A + B max(0, cos Δφ) sin α tan β`.
    #[inline]
    pub fn factor(&self, wo: Vec3, wi: Vec3) -> f32 {
        qualitative_factor(self.a, self.b, wo, wi)
    }

    /// Oren & Nayar's (A, B).
    pub(crate) fn coefficients(&self) -> (f32, f32) {
        (self.a, self.b)
    }
}

/// The qualitative model's f = ρ/π (A + B max(0, cos Δφ) sin α tan β) for wo, wi above the surface, at
/// either width.
#[inline(always)]
pub fn qualitative_eval<V: Vector>(rho: V, a: V::R, b: V::R, wo: V, wi: V) -> V {
    rho * (qualitative_factor(a, b, wo, wi) * FRAC_1_PI)
}

/// A + B max(0, cos Δφ) sin α tan β, as wi.x wo.x + wi.y wo.y over max(cos θi, cos θo), at either width.
#[inline(always)]
pub fn qualitative_factor<V: Vector>(a: V::R, b: V::R, wo: V, wi: V) -> V::R {
    let projected_dot = wi.x() * wo.x() + wi.y() * wo.y();
    let max_cos = wi.z().max(wo.z());
    a + b * projected_dot.max(V::R::splat(0.0)) / max_cos
}

/// (1/2 − 2/(3π)), the constant of Fujii's A.
pub const FON_C1: f32 = 0.5 - 2.0 / (3.0 * std::f32::consts::PI);

/// Fujii's improved Oren-Nayar (FON).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fujii {
    /// Albedo ρ.
    pub reflectance: Rgb,
    /// Roughness r ∈ [0, 1].
    pub roughness: f32,
}

impl Fujii {
    /// f(wo, wi), both above the surface.
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        fujii_eval(self.reflectance, self.roughness, wo, wi)
    }
}

/// Fujii's f = ρ/π A (1 + r s/t) for wo, wi above the surface, at either width.
#[inline(always)]
pub fn fujii_eval<V: Vector>(rho: V, r: V::R, wo: V, wi: V) -> V {
    rho * (fon_factor(r, wo, wi) * FRAC_1_PI)
}

/// A (1 + r s/t), the scalar of [`Fujii`] (and of EON's single-scattering lobe), at either width.
#[inline(always)]
pub fn fon_factor<V: Vector>(r: V::R, wo: V, wi: V) -> V::R {
    let one = V::R::splat(1.0);
    let s = wi.dot(wo) - wi.z() * wo.z();
    let s_over_t = V::R::select(s.gt(V::R::splat(0.0)), s / wi.z().max(wo.z()), s);
    (one + r * s_over_t) / (one + r * FON_C1)
}

/// Oren & Nayar's A and B for slope deviation σ in radians.
pub fn coefficients(sigma: f32) -> (f32, f32) {
    let s2 = sigma * sigma;
    (1.0 - 0.5 * s2 / (s2 + 0.33), 0.45 * s2 / (s2 + 0.09))
}

#[cfg(test)]
mod tests {
    use super::super::test_util::dir;
    use super::*;
    use crate::math::Frame;

    /// The report's formula written with angles, as an independent reference.
    fn reference(rho: f32, sigma: f32, wo: Vec3, wi: Vec3) -> f32 {
        let s2 = sigma * sigma;
        let a = 1.0 - 0.5 * s2 / (s2 + 0.33);
        let b = 0.45 * s2 / (s2 + 0.09);
        let (ti, to) = (wi.z.acos(), wo.z.acos());
        let (pi, po) = (wi.y.atan2(wi.x), wo.y.atan2(wo.x));
        let (alpha, beta) = (ti.max(to), ti.min(to));
        rho / std::f32::consts::PI * (a + b * (pi - po).cos().max(0.0) * alpha.sin() * beta.tan())
    }

    #[test]
    fn matches_the_angle_form() {
        for sigma in [0.0, 0.2, 0.4, 0.6, 1.2] {
            let on = OrenNayar::new(Rgb::splat(0.5), sigma);
            for (wo, wi) in [
                (dir(30.0, 0.0), dir(60.0, 20.0)),
                (dir(75.0, 10.0), dir(20.0, 170.0)),
                (dir(45.0, 90.0), dir(45.0, 90.0)),
                (dir(80.0, 0.0), dir(10.0, 300.0)),
            ] {
                let f = on.eval(wo, wi).x;
                let r = reference(0.5, sigma, wo, wi);
                assert!((f - r).abs() <= 1e-5 * r.abs().max(1e-3), "σ={sigma}: {f} vs {r}");
            }
        }
    }

    #[test]
    fn hand_computed_value() {
        // σ = 0.4: A = 1 − 0.08/0.49 = 0.836735, B = 0.072/0.25 = 0.288.
        // θo = 30°, θi = 60°, same azimuth: sin 60° tan 30° = 0.5, so f = 0.5/π (0.836735 + 0.144).
        let on = OrenNayar::new(Rgb::splat(0.5), 0.4);
        let expected = 0.5 / std::f32::consts::PI * (0.836_735 + 0.288 * 0.5);
        assert!((on.eval(dir(30.0, 0.0), dir(60.0, 0.0)).x - expected).abs() < 1e-6);
    }

    #[test]
    fn sigma_zero_is_lambert() {
        let on = OrenNayar::new(Rgb::splat(0.5), 0.0);
        assert!((on.eval(dir(30.0, 0.0), dir(60.0, 40.0)).x - 0.5 / std::f32::consts::PI).abs() < 1e-7);
    }

    #[test]
    fn invariant_under_rotation_about_the_normal() {
        // The same pair of world directions seen in frames rotated about the normal gives one value.
        let on = OrenNayar::new(Rgb::splat(0.5), 0.5);
        let n = Vec3::new(0.2, 0.9, -0.3).normalize();
        let (wo_w, wi_w) = (Vec3::new(0.5, 0.8, 0.1).normalize(), Vec3::new(-0.3, 0.7, -0.6).normalize());
        let base = Frame::from_normal(n);
        let mut values = vec![];
        for k in 0..8 {
            let angle = k as f32 * 0.7;
            let tangent = base.s * angle.cos() + base.t * angle.sin();
            let f = Frame::from_normal_tangent(n, tangent);
            values.push(on.eval(f.to_local(wo_w), f.to_local(wi_w)).x);
        }
        for v in &values {
            assert!((v - values[0]).abs() < 1e-6, "{values:?}");
        }
    }

    #[test]
    fn fujii_hand_values() {
        // r = 0 is Lambert; r = 1, wo = wi = n: s = 0, f = ρ/π A with A = 1/(1 + 1/2 − 2/(3π)).
        let f = Fujii { reflectance: Rgb::ONE, roughness: 0.0 };
        assert!((f.eval(dir(30.0, 0.0), dir(70.0, 200.0)).x - FRAC_1_PI).abs() < 1e-7);
        let f = Fujii { reflectance: Rgb::ONE, roughness: 1.0 };
        let a = 1.0 / (1.5 - 2.0 / (3.0 * std::f32::consts::PI));
        assert!((f.eval(Vec3::Z, Vec3::Z).x - a * FRAC_1_PI).abs() < 1e-6);
        // θo = 30°, θi = 60°, same azimuth: s = sin 30 sin 60, t = cos 30.
        let s = 0.5f32 * 0.75f32.sqrt();
        let expected = FRAC_1_PI * a * (1.0 + s / 0.75f32.sqrt());
        assert!((f.eval(dir(30.0, 0.0), dir(60.0, 0.0)).x - expected).abs() < 1e-6);
        // Opposite azimuths: s < 0, t = 1.
        let expected = FRAC_1_PI * a * (1.0 - s);
        assert!((f.eval(dir(30.0, 0.0), dir(60.0, 180.0)).x - expected).abs() < 1e-6);
    }

    #[test]
    fn reciprocal() {
        let on = OrenNayar::new(Rgb::splat(0.8), 0.7);
        let (a, b) = (dir(20.0, 10.0), dir(70.0, 50.0));
        assert!((on.eval(a, b) - on.eval(b, a)).abs().max_element() < 1e-7);
    }
}
