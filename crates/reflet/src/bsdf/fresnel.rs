//! Fresnel reflectance.

use crate::color::Rgb;

/// Schlick's approximation F = F0 + (1 − F0)(1 − cos θ)⁵, cos θ = h · wo (Schlick 1994, "An Inexpensive
/// BRDF Model for Physically-based Rendering", Computer Graphics Forum 13(3)).
#[inline]
pub fn schlick(f0: Rgb, cos_theta: f32) -> Rgb {
    let m = (1.0 - cos_theta).clamp(0.0, 1.0);
    let m2 = m * m;
    f0 + (Rgb::ONE - f0) * (m2 * m2 * m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_and_a_hand_value() {
        let f0 = Rgb::new(0.04, 0.5, 1.0);
        assert!((schlick(f0, 1.0) - f0).abs().max_element() < 1e-7);
        assert!((schlick(f0, 0.0) - Rgb::ONE).abs().max_element() < 1e-7);
        // cos θ = 0.5: (1 − 0.5)⁵ = 1/32.
        assert!((schlick(Rgb::splat(0.04), 0.5).x - (0.04 + 0.96 / 32.0)).abs() < 1e-7);
    }
}
