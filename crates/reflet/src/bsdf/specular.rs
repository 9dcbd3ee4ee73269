//! Smooth surfaces with delta lobes: a perfect mirror and a smooth dielectric (glass).
//!
//! Their BSDFs are Dirac distributions, so `eval` and `pdf` are 0 for every pair of directions and only
//! `sample` returns light: the one mirror direction (and, for glass, the one refracted direction),
//! with the lobe flagged [`Lobe::SPECULAR`]. By the usual convention the sample's f is F / |cos θi| and
//! its pdf the probability of the lobe chosen, so that weight = f |cos θi| / pdf holds as for every
//! other model.
//!
//! ```toml
//! [materials.glass]
//! type = "glass"
//! ior = 1.5
//! ```

use super::{BsdfSample, Lobe, fresnel};
use crate::color::Rgb;
use glam::Vec3;

/// A perfect mirror of reflectance R: wi = the mirror image of wo, weight R.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mirror {
    /// Reflectance per channel.
    pub reflectance: Rgb,
}

impl Mirror {
    /// The mirror direction, with weight R.
    #[inline]
    pub fn sample(&self, wo: Vec3) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let wi = Vec3::new(-wo.x, -wo.y, wo.z);
        Some(BsdfSample {
            wi,
            f: self.reflectance / wi.z,
            pdf: 1.0,
            weight: self.reflectance,
            lobe: Lobe::SPECULAR_REFLECTION,
        })
    }
}

/// A smooth interface between the outside (the side of the normal, index 1) and a dielectric of index
/// `ior`, seen from either side.
///
/// Reflection is chosen with probability F (the exact dielectric Fresnel term), refraction with 1 − F,
/// so the weight is 1 for reflection and T / η² for refraction, where η = η_t / η_i is the relative
/// index across the interface in the direction light travels: radiance is compressed into the smaller
/// solid angle of the denser medium (Veach 1997, "Robust Monte Carlo Methods for Light Transport
/// Simulation", §5.2). Total internal reflection reflects everything.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dielectric {
    /// Index of refraction of the inside relative to the outside.
    pub ior: f32,
    /// Colour of the transmitted light (1: clear glass).
    pub transmittance: Rgb,
}

impl Dielectric {
    /// Reflection or refraction, chosen by `uc` in proportion to the Fresnel term.
    #[inline]
    pub fn sample(&self, wo: Vec3, uc: f32) -> Option<BsdfSample> {
        if wo.z == 0.0 {
            return None;
        }
        // η across the interface, from wo's side to the other.
        let (eta, cos_o) = if wo.z > 0.0 { (self.ior, wo.z) } else { (1.0 / self.ior, -wo.z) };
        let f = fresnel::dielectric(cos_o, eta);
        if uc < f {
            let wi = Vec3::new(-wo.x, -wo.y, wo.z);
            return Some(BsdfSample {
                wi,
                f: Rgb::splat(f / wi.z.abs()),
                pdf: f,
                weight: Rgb::ONE,
                lobe: Lobe::SPECULAR_REFLECTION,
            });
        }
        let wi = refract(wo, eta)?;
        let t = 1.0 - f;
        // Radiance transport: divide by η² (pbrt-v4 §9.5.2).
        let value = self.transmittance * (t / (eta * eta));
        Some(BsdfSample { wi, f: value / wi.z.abs(), pdf: t, weight: value / t, lobe: Lobe::SPECULAR_TRANSMISSION })
    }
}

/// The refraction of `wo` (local frame, either side) through the interface of relative index `eta`
/// from wo's side; `None` under total internal reflection.
#[inline]
pub fn refract(wo: Vec3, eta: f32) -> Option<Vec3> {
    let cos_o = wo.z.abs();
    let sin2_t = (1.0 - cos_o * cos_o) / (eta * eta);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let side = if wo.z > 0.0 { -1.0 } else { 1.0 };
    Some(Vec3::new(-wo.x / eta, -wo.y / eta, side * cos_t).normalize())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bsdf::test_util::dir;

    #[test]
    fn mirror_reflects_about_the_normal() {
        let m = Mirror { reflectance: Rgb::new(0.9, 0.5, 0.1) };
        let s = m.sample(dir(40.0, 30.0)).unwrap();
        assert!((s.wi - dir(40.0, 210.0)).length() < 1e-6);
        assert_eq!(s.weight, Rgb::new(0.9, 0.5, 0.1));
        assert!(m.sample(dir(100.0, 0.0)).is_none());
    }

    #[test]
    fn refraction_obeys_snell() {
        for (theta, eta) in [(30.0f32, 1.5f32), (60.0, 1.33), (10.0, 2.4)] {
            let wo = dir(theta, 45.0);
            let wi = refract(wo, eta).unwrap();
            assert!(wi.z < 0.0);
            let sin_o = theta.to_radians().sin();
            let sin_t = (wi.x * wi.x + wi.y * wi.y).sqrt();
            assert!((sin_o - eta * sin_t).abs() < 1e-5, "θ={theta}: {sin_o} vs {}", eta * sin_t);
            // The refracted direction lies in the plane of incidence, on the other side.
            assert!((wi.x.atan2(wi.y) - (-wo.x).atan2(-wo.y)).abs() < 1e-5);
            // Refracting back comes back.
            let back = refract(wi, 1.0 / eta).unwrap();
            assert!((back - wo).length() < 1e-5);
        }
        // Total internal reflection from inside glass beyond the critical angle (41.8° for 1.5).
        assert!(refract(-dir(45.0, 0.0), 1.0 / 1.5).is_none());
        assert!(refract(-dir(40.0, 0.0), 1.0 / 1.5).is_some());
    }

    /// The fraction of samples that reflect is F; with uc uniform the mean weight of reflection plus
    /// η²-corrected transmission is exactly 1 (energy is conserved, only redistributed).
    #[test]
    fn glass_splits_by_fresnel_and_conserves_energy() {
        let glass = Dielectric { ior: 1.5, transmittance: Rgb::ONE };
        for theta in [0.0f32, 30.0, 60.0, 85.0] {
            let wo = dir(theta, 0.0);
            let f = fresnel::dielectric(wo.z, 1.5);
            let n = 10_000;
            let (mut reflected, mut energy) = (0, 0.0f64);
            for i in 0..n {
                let s = glass.sample(wo, (i as f32 + 0.5) / n as f32).unwrap();
                if s.lobe.contains(Lobe::REFLECTION) {
                    reflected += 1;
                    energy += f64::from(s.weight.x);
                } else {
                    energy += f64::from(s.weight.x * 1.5 * 1.5);
                }
            }
            assert!((reflected as f32 / n as f32 - f).abs() < 2.0 / n as f32, "θ={theta}");
            assert!((energy / f64::from(n) - 1.0).abs() < 1e-4);
        }
        // From inside past the critical angle: always reflected.
        let s = glass.sample(-dir(60.0, 0.0), 0.99).unwrap();
        assert!(s.lobe.contains(Lobe::REFLECTION) && s.wi.z < 0.0);
    }
}
