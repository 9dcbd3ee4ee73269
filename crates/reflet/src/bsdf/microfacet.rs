//! The GGX (Trowbridge-Reitz) microfacet distribution and its masking-shadowing functions.
//!
//! Walter, Marschner, Li & Torrance 2007, "Microfacet Models for Refraction through Rough Surfaces",
//! EGSR; Heitz 2014, "Understanding the Masking-Shadowing Function in Microfacet-Based BRDFs", JCGT 3(2).
//! Directions are in the local frame (z = normal).

use glam::Vec3;
use std::f32::consts::PI;

/// The smallest α used: below it the lobe is narrower than `f32` can integrate reliably. A roughness of
/// 0 therefore renders as a very sharp, but finite, highlight.
pub const MIN_ALPHA: f32 = 1e-3;

/// GGX α from a perceptual roughness r: α = r², clamped to [`MIN_ALPHA`]. The one place where this
/// mapping is defined.
#[inline]
pub fn alpha_from_roughness(roughness: f32) -> f32 {
    (roughness * roughness).max(MIN_ALPHA)
}

/// The isotropic GGX normal distribution D(m) = α² / (π ((m·n)² (α² − 1) + 1)²), in sr⁻¹.
#[inline]
pub fn ggx_d(alpha: f32, cos_theta_m: f32) -> f32 {
    if cos_theta_m <= 0.0 {
        return 0.0;
    }
    let a2 = alpha * alpha;
    let d = cos_theta_m * cos_theta_m * (a2 - 1.0) + 1.0;
    a2 / (PI * d * d)
}

/// Smith's Λ for GGX: (−1 + √(1 + α² tan²θ)) / 2 (Heitz 2014, eq. 86).
#[inline]
pub fn ggx_lambda(alpha: f32, w: Vec3) -> f32 {
    let cos2 = w.z * w.z;
    if cos2 >= 1.0 {
        return 0.0;
    }
    let tan2 = (1.0 - cos2) / cos2;
    0.5 * (-1.0 + (1.0 + alpha * alpha * tan2).sqrt())
}

/// Smith masking G1 = 1 / (1 + Λ).
#[inline]
pub fn smith_g1(alpha: f32, w: Vec3) -> f32 {
    1.0 / (1.0 + ggx_lambda(alpha, w))
}

/// The height-correlated Smith masking-shadowing G2 = 1 / (1 + Λ(wo) + Λ(wi)) (Heitz 2014, eq. 99).
#[inline]
pub fn smith_g2_height_correlated(alpha: f32, wo: Vec3, wi: Vec3) -> f32 {
    1.0 / (1.0 + ggx_lambda(alpha, wo) + ggx_lambda(alpha, wi))
}

/// The seed report's separable Schlick-GGX G = G1(cos θo) G1(cos θi), G1(x) = x / (x (1 − k) + k), with
/// k = (σ + 1)²/8 from the roughness σ (Karis 2013, "Real Shading in Unreal Engine 4").
#[inline]
pub fn schlick_ggx_g2(roughness: f32, cos_o: f32, cos_i: f32) -> f32 {
    let k = (roughness + 1.0) * (roughness + 1.0) / 8.0;
    let g1 = |x: f32| x / (x * (1.0 - k) + k);
    g1(cos_o) * g1(cos_i)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫ D(m) cos θm dω = 1: the projected microfacet area equals the macro-surface area.
    #[test]
    fn ggx_d_is_normalised() {
        for alpha in [0.05f64, 0.2, 0.5, 1.0] {
            // Substituting x = tan²θ / α² gives a smooth integrand; plain midpoint rule in θ is enough
            // for α ≥ 0.05 with many steps.
            let n = 200_000;
            let mut sum = 0.0f64;
            for i in 0..n {
                let theta = (i as f64 + 0.5) / n as f64 * std::f64::consts::FRAC_PI_2;
                let d = ggx_d(alpha as f32, theta.cos() as f32) as f64;
                sum += d * theta.cos() * theta.sin();
            }
            sum *= 2.0 * std::f64::consts::PI * std::f64::consts::FRAC_PI_2 / n as f64;
            assert!((sum - 1.0).abs() < 2e-3, "α={alpha}: {sum}");
        }
    }

    #[test]
    fn hand_values() {
        // At m = n, D = 1/(π α²).
        assert!((ggx_d(0.09, 1.0) - 1.0 / (PI * 0.0081)).abs() < 1e-2);
        // Λ at θ = 60°, α = 0.5: tan² = 3, √(1 + 0.75) = 1.3229, Λ = 0.16144.
        let w = Vec3::new(60f32.to_radians().sin(), 0.0, 0.5);
        assert!((ggx_lambda(0.5, w) - 0.161_438).abs() < 1e-5);
        assert_eq!(ggx_lambda(0.5, Vec3::Z), 0.0);
        // Schlick-GGX with σ = 0.3: k = 1.69/8 = 0.21125; G1(1) = 1, G1(0.5) = 0.5/(0.5·0.78875 + 0.21125).
        let g1 = 0.5 / (0.5 * 0.788_75 + 0.211_25);
        assert!((schlick_ggx_g2(0.3, 1.0, 0.5) - g1).abs() < 1e-6);
    }

    #[test]
    fn g2_bounds() {
        let a = Vec3::new(0.6, 0.0, 0.8);
        let b = Vec3::new(-0.3, 0.4, (1.0f32 - 0.25).sqrt());
        for alpha in [MIN_ALPHA, 0.1, 0.5, 1.0] {
            let g2 = smith_g2_height_correlated(alpha, a, b);
            assert!(g2 > 0.0 && g2 <= 1.0);
            // Height correlation never shadows more than the separable product does.
            assert!(g2 >= smith_g1(alpha, a) * smith_g1(alpha, b) - 1e-6);
        }
    }
}
