//! Lambert's ideal diffuse reflector: f = ρ / π.
//!
//! Lambert 1760, "Photometria". Reciprocal, energy-conserving; its directional albedo is ρ exactly.
//!
//! ```toml
//! [materials.grey]
//! type = "lambert"
//! reflectance = [0.5, 0.5, 0.5]
//! ```

use crate::color::Rgb;
use crate::math::cosine_hemisphere;
use crate::real::{Real, Vector};
use glam::Vec3;
use std::f32::consts::FRAC_1_PI;

/// Lambertian reflection with albedo `reflectance`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lambert {
    /// Directional albedo ρ ∈ [0, 1] per channel.
    pub reflectance: Rgb,
}

impl Lambert {
    /// f = ρ / π.
    #[inline]
    pub fn eval(&self, _wo: Vec3, _wi: Vec3) -> Rgb {
        self.reflectance * FRAC_1_PI
    }
}

/// A cosine-weighted direction drawn with `(ux, uy)` (Malley's method), at either width: Lambert's
/// sampling, which the other diffuse models (Oren-Nayar's, Fujii's) share.
#[inline(always)]
pub fn sample_wi<V: Vector>(ux: V::R, uy: V::R) -> V {
    cosine_hemisphere(ux, uy)
}

/// The density of [`sample_wi`] at `wi`: cos θi / π above the surface, 0 below, at either width.
#[inline(always)]
pub fn pdf<V: Vector>(wi: V) -> V::R {
    wi.z().max(V::R::splat(0.0)) / std::f32::consts::PI
}

#[cfg(test)]
mod tests {
    use super::super::{Bsdf, test_util::dir};
    use super::*;

    #[test]
    fn value_is_rho_over_pi_above_and_zero_below() {
        let b = Bsdf::Lambert(Lambert { reflectance: Rgb::new(0.5, 0.25, 1.0) });
        let f = b.eval(dir(10.0, 0.0), dir(70.0, 123.0));
        assert!((f - Rgb::new(0.5, 0.25, 1.0) / std::f32::consts::PI).abs().max_element() < 1e-7);
        assert_eq!(b.eval(dir(10.0, 0.0), dir(100.0, 0.0)), Rgb::ZERO);
        assert_eq!(b.eval(dir(95.0, 0.0), dir(10.0, 0.0)), Rgb::ZERO);
    }
}
