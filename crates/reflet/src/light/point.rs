//! Isotropic point light of radiant intensity I (W/sr): irradiance I / d² on a surface facing it.

use super::{DeltaSample, LightSample};
use crate::color::Rgb;
use glam::Vec3;

/// A point light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointLight {
    /// Position.
    pub position: Vec3,
    /// Radiant intensity, W/sr per channel.
    pub intensity: Rgb,
}

impl PointLight {
    /// The single exact sample: I / d² from the light's direction.
    #[inline]
    pub fn sample_li(&self, p: Vec3) -> Option<LightSample> {
        self.delta_sample(p).into_sample()
    }

    /// [`PointLight::sample_li`] without a branch, for lane loops: none at the light's own position.
    #[inline(always)]
    pub fn delta_sample(&self, p: Vec3) -> DeltaSample {
        let to_light = self.position - p;
        let d2 = to_light.length_squared();
        let distance = d2.sqrt();
        DeltaSample { wi: to_light / distance, distance, radiance: self.intensity / d2, exists: d2 != 0.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_square() {
        let l = PointLight { position: Vec3::new(0.0, 0.0, -2.0), intensity: Rgb::splat(60.0) };
        let s = l.sample_li(Vec3::new(0.0, 0.0, 2.0)).unwrap();
        assert!((s.contribution().x - 60.0 / 16.0).abs() < 1e-6);
        assert!((s.wi + Vec3::Z).length() < 1e-6);
        assert!((s.distance - 4.0).abs() < 1e-6);
    }
}
