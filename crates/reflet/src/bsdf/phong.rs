//! "Plastic": a Lambert diffuse lobe plus a Phong specular lobe about the mirror direction.
//!
//! With cos α = max(0, r · wo), r the mirror reflection of wi about the normal:
//!
//! * `specular_form = "classic"`, the seed report's form (Phong 1975, "Illumination for Computer
//!   Generated Pictures", CACM 18(6)): f = kd/π + ks cosˢα / cos θi. Dividing by cos θi makes the
//!   rendered specular term ks cosˢα · E, classic Phong shading; it is neither reciprocal nor
//!   energy-conserving.
//! * `specular_form = "normalized"` (default), the modified Phong BRDF normalised so that ks is the
//!   lobe's albedo at normal incidence (Lafortune & Willems 1994, "Using the Modified Phong Reflectance
//!   Model for Physically Based Rendering", tech. report CW197): f = kd/π + ks (s + 2)/(2π) cosˢα.
//!   Reciprocal; energy-conserving when kd + ks ≤ 1.
//!
//! Sampling (both forms): with probability proportional to the lobes' albedo estimates (kd for the
//! diffuse lobe, ks for the normalised lobe, ks · 2π/(s + 1) for the classic one), either the cosine
//! hemisphere or the Phong lobe about the mirror direction r of wo: cos α = u₁^(1/(s+1)), φ = 2π u₂,
//! density (s + 1)/(2π) cosˢα (Lafortune & Willems 1994, §4). The pdf is the mixture's.
//!
//! ```toml
//! [materials.plastic]
//! type = "plastic"
//! diffuse = [0.35, 0.35, 0.35]
//! specular = [0.15, 0.15, 0.15]
//! shininess = 32
//! specular_form = "normalized"
//! ```

use super::{Lobe, lambert, lobe_probabilities, two_lobes, weight_of};
use crate::color::Rgb;
use crate::math::{Frame, square_to_cosine_hemisphere};
use crate::real::{Real, Vector};
use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_1_PI, PI};

/// Which Phong specular lobe to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpecularForm {
    /// The report's ks cosˢα / cos θi.
    Classic,
    /// Lafortune & Willems' ks (s + 2)/(2π) cosˢα.
    Normalized,
}

/// Lambert plus Phong.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plastic {
    /// Diffuse albedo kd.
    pub diffuse: Rgb,
    /// Specular colour ks.
    pub specular: Rgb,
    /// Phong exponent s ≥ 0.
    pub shininess: f32,
    /// The lobe's form.
    pub form: SpecularForm,
}

impl Plastic {
    /// f(wo, wi), both above the surface.
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        eval(self.diffuse, self.specular, self.specular_factor(wo, wi))
    }

    /// The scalar that multiplies ks.
    #[inline]
    pub fn specular_factor(&self, wo: Vec3, wi: Vec3) -> f32 {
        match self.form {
            SpecularForm::Classic => classic_factor(self.shininess, wo, wi),
            SpecularForm::Normalized => normalized_factor(self.shininess, wo, wi),
        }
    }

    /// Lobe-selection weights (diffuse, specular): the lobes' albedo estimates.
    #[inline]
    fn weights(&self) -> [f32; 2] {
        let spec = match self.form {
            SpecularForm::Classic => 2.0 * PI / (self.shininess + 1.0),
            SpecularForm::Normalized => 1.0,
        };
        [weight_of(self.diffuse), weight_of(self.specular) * spec]
    }

    /// The probabilities of the diffuse and the Phong lobe in [`Plastic::sample_wi`] (zeros for a black
    /// material, which draws nothing).
    #[inline]
    pub fn probabilities(&self) -> [f32; 2] {
        lobe_probabilities(self.weights())
    }

    /// The density of [`Plastic::sample_wi`].
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        pdf(self.probabilities(), self.shininess, wo, wi)
    }

    /// Draws wi from the diffuse or the Phong lobe.
    #[inline]
    pub fn sample_wi(&self, wo: Vec3, uc: f32, u: Vec2) -> Option<(Vec3, Lobe)> {
        let (drawn, diffuse) = two_lobes(uc, self.probabilities());
        if !drawn {
            return None;
        }
        Some(if diffuse {
            (square_to_cosine_hemisphere(u), Lobe::DIFFUSE_REFLECTION)
        } else {
            (sample_phong_lobe(self.shininess, wo, u), Lobe::GLOSSY_REFLECTION)
        })
    }
}

/// f = kd/π + ks · `specular_factor`, at either width.
#[inline(always)]
pub fn eval<V: Vector>(kd: V, ks: V, specular_factor: V::R) -> V {
    kd * V::R::splat(FRAC_1_PI) + ks * specular_factor
}

/// cosˢα, cos α = max(0, r · wo) with r the mirror of wi about the normal, at either width.
#[inline(always)]
fn phong_lobe<V: Vector>(s: V::R, wo: V, wi: V) -> V::R {
    let mirror = V::new(-wi.x(), -wi.y(), wi.z());
    mirror.dot(wo).clamp(0.0, 1.0).powf(s)
}

/// The classic form's ks factor cosˢα / cos θi, at either width.
#[inline(always)]
pub fn classic_factor<V: Vector>(s: V::R, wo: V, wi: V) -> V::R {
    phong_lobe(s, wo, wi) / wi.z()
}

/// The normalised form's ks factor (s + 2)/(2π) cosˢα, at either width.
#[inline(always)]
pub fn normalized_factor<V: Vector>(s: V::R, wo: V, wi: V) -> V::R {
    phong_lobe(s, wo, wi) * (s + 2.0) / (2.0 * PI)
}

/// The density of the mixture with lobe probabilities `p` = (diffuse, Phong), at either width.
#[inline(always)]
pub fn pdf<V: Vector>(p: [V::R; 2], s: V::R, wo: V, wi: V) -> V::R {
    p[0] * lambert::pdf(wi) + p[1] * phong_lobe_pdf(s, wo, wi)
}

/// The mirror direction of wo about the normal, at either width.
#[inline(always)]
fn mirror<V: Vector>(wo: V) -> V {
    V::new(-wo.x(), -wo.y(), wo.z())
}

/// A direction about the mirror direction r of wo with density (s + 1)/(2π) cosˢα, cos α = r · wi:
/// cos α = u₁^(1/(s+1)), φ = 2π u₂. May fall below the surface.
#[inline]
pub fn sample_phong_lobe(s: f32, wo: Vec3, u: Vec2) -> Vec3 {
    let cos_a = u.x.powf(1.0 / (s + 1.0));
    let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    Frame::from_normal(mirror(wo)).to_world(Vec3::new(sin_a * phi.cos(), sin_a * phi.sin(), cos_a))
}

/// The density of [`sample_phong_lobe`]: (s + 1)/(2π) cosˢα for cos α > 0, else 0; at either width.
#[inline(always)]
pub fn phong_lobe_pdf<V: Vector>(s: V::R, wo: V, wi: V) -> V::R {
    let zero = V::R::splat(0.0);
    let cos_a = mirror(wo).dot(wi);
    V::R::select(cos_a.le(zero), zero, (s + 1.0) / (2.0 * PI) * cos_a.min(V::R::splat(1.0)).powf(s))
}

#[cfg(test)]
mod tests {
    use super::super::test_util::dir;
    use super::*;

    fn plastic(form: SpecularForm, s: f32) -> Plastic {
        Plastic { diffuse: Rgb::splat(0.35), specular: Rgb::splat(0.15), shininess: s, form }
    }

    #[test]
    fn classic_and_normalized_match_their_formulas() {
        // wo at 30° (φ = 180°), wi at 40° (φ = 0°): the mirror of wi is at 40°, φ = 180°, so α = 10°.
        let (wo, wi) = (dir(30.0, 180.0), dir(40.0, 0.0));
        let cos_a = 10f32.to_radians().cos();
        for s in [8.0, 16.0, 32.0, 64.0] {
            let classic = plastic(SpecularForm::Classic, s).eval(wo, wi).x;
            let expected = 0.35 / PI + 0.15 * cos_a.powf(s) / 40f32.to_radians().cos();
            assert!((classic - expected).abs() < 1e-6 * expected, "s={s}: {classic} vs {expected}");
            let normalized = plastic(SpecularForm::Normalized, s).eval(wo, wi).x;
            let expected = 0.35 / PI + 0.15 * (s + 2.0) / (2.0 * PI) * cos_a.powf(s);
            assert!((normalized - expected).abs() < 1e-6 * expected);
        }
    }

    #[test]
    fn at_the_mirror_direction_the_lobe_peaks() {
        let p = plastic(SpecularForm::Normalized, 32.0);
        let peak = p.specular_factor(dir(45.0, 180.0), dir(45.0, 0.0));
        assert!((peak - 34.0 / (2.0 * PI)).abs() < 1e-4 * peak);
        assert!(p.specular_factor(dir(45.0, 90.0), dir(45.0, 0.0)) < peak);
    }

    #[test]
    fn normalized_is_reciprocal_classic_is_not() {
        let (a, b) = (dir(20.0, 180.0), dir(50.0, 10.0));
        let n = plastic(SpecularForm::Normalized, 16.0);
        assert!((n.eval(a, b) - n.eval(b, a)).abs().max_element() < 1e-6);
        let c = plastic(SpecularForm::Classic, 16.0);
        assert!((c.eval(a, b) - c.eval(b, a)).abs().max_element() > 1e-3);
    }

    #[test]
    fn phong_lobe_pdf_integrates_to_one_about_the_normal() {
        // For wo = n the lobe is about n: ∫ (s+1)/(2π) cosˢθ dω = 1 (midpoint rule in θ).
        for s in [1.0f32, 8.0, 64.0] {
            let n = 20_000;
            let mut sum = 0.0f64;
            for i in 0..n {
                let theta = (i as f64 + 0.5) / n as f64 * std::f64::consts::FRAC_PI_2;
                let wi = Vec3::new(theta.sin() as f32, 0.0, theta.cos() as f32);
                sum += phong_lobe_pdf(s, Vec3::Z, wi) as f64 * theta.sin() * std::f64::consts::FRAC_PI_2 / n as f64
                    * 2.0
                    * std::f64::consts::PI;
            }
            assert!((sum - 1.0).abs() < 1e-3, "s={s}: {sum}");
        }
    }

    #[test]
    fn sampled_lobe_directions_have_the_right_angle() {
        // cos α = u₁^(1/(s+1)) about the mirror direction.
        let wo = dir(40.0, 30.0);
        let w = sample_phong_lobe(16.0, wo, Vec2::new(0.3, 0.7));
        let cos_a = Vec3::new(-wo.x, -wo.y, wo.z).dot(w);
        assert!((cos_a - 0.3f32.powf(1.0 / 17.0)).abs() < 1e-5);
    }

    #[test]
    fn normalized_lobe_albedo_at_normal_incidence_is_ks() {
        // ∫ (s+2)/(2π) cosˢθ cos θ dω over the hemisphere = 1 for wo = n (midpoint rule in θ).
        let p = plastic(SpecularForm::Normalized, 20.0);
        let wo = Vec3::Z;
        let n = 20_000;
        let mut sum = 0.0f64;
        for i in 0..n {
            let theta = (i as f64 + 0.5) / n as f64 * std::f64::consts::FRAC_PI_2;
            let wi = Vec3::new(theta.sin() as f32, 0.0, theta.cos() as f32);
            let f = p.specular_factor(wo, wi) as f64;
            sum += f * theta.cos() * theta.sin() * std::f64::consts::FRAC_PI_2 / n as f64 * 2.0 * std::f64::consts::PI;
        }
        assert!((sum - 1.0).abs() < 1e-3, "albedo {sum}");
    }
}
