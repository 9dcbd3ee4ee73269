//! Spot light: a point light whose intensity falls off smoothly from `inner_angle` to zero at
//! `outer_angle` off its axis (the smoothstep falloff of pbrt-v4, Pharr, Jakob & Humphreys 2023, §12.1).

use super::{DeltaSample, LightSample};
use crate::color::Rgb;
use glam::Vec3;

/// A spot light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpotLight {
    /// Position.
    pub position: Vec3,
    /// Unit axis, the direction the light shines.
    pub direction: Vec3,
    /// Intensity on the axis, W/sr.
    pub intensity: Rgb,
    /// cos of the half-angle inside which the intensity is full.
    pub cos_inner: f32,
    /// cos of the half-angle outside which there is no light.
    pub cos_outer: f32,
}

impl SpotLight {
    /// Intensity scale at angle θ off the axis, given cos θ: 1 inside the inner cone, 0 outside the outer
    /// one, smoothstep in cos θ between.
    #[inline(always)]
    pub fn falloff(&self, cos_theta: f32) -> f32 {
        if self.cos_inner <= self.cos_outer {
            return if cos_theta >= self.cos_outer { 1.0 } else { 0.0 };
        }
        let x = ((cos_theta - self.cos_outer) / (self.cos_inner - self.cos_outer)).clamp(0.0, 1.0);
        x * x * (3.0 - 2.0 * x)
    }

    /// The single exact sample.
    #[inline]
    pub fn sample_li(&self, p: Vec3) -> Option<LightSample> {
        self.delta_sample(p).into_sample()
    }

    /// [`SpotLight::sample_li`] without a branch, for lane loops: none at the light's position or outside
    /// the cone.
    #[inline(always)]
    pub fn delta_sample(&self, p: Vec3) -> DeltaSample {
        let to_light = self.position - p;
        let d2 = to_light.length_squared();
        let distance = d2.sqrt();
        let wi = to_light / distance;
        let scale = self.falloff((-wi).dot(self.direction));
        DeltaSample { wi, distance, radiance: self.intensity * (scale / d2), exists: (d2 != 0.0) & (scale > 0.0) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_inside_zero_outside_smooth_between() {
        let l = SpotLight {
            position: Vec3::ZERO,
            direction: -Vec3::Y,
            intensity: Rgb::splat(10.0),
            cos_inner: 20f32.to_radians().cos(),
            cos_outer: 30f32.to_radians().cos(),
        };
        let on_axis = l.sample_li(Vec3::new(0.0, -2.0, 0.0)).unwrap();
        assert!((on_axis.contribution().x - 2.5).abs() < 1e-6);
        let at = |deg: f32| Vec3::new(deg.to_radians().tan() * 2.0, -2.0, 0.0);
        assert!(l.sample_li(at(35.0)).is_none());
        let mid = l.sample_li(at(25.0)).unwrap().contribution().x * at(25.0).length_squared() / 10.0;
        assert!(mid > 0.0 && mid < 1.0, "{mid}");
        assert!((l.sample_li(at(15.0)).unwrap().contribution().x * at(15.0).length_squared() - 10.0).abs() < 1e-4);
    }
}
