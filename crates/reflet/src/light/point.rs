//! Isotropic point light of radiant intensity I (W/sr): irradiance I / d² on a surface facing it.

use super::{DeltaSample, LightSample};
use crate::color::Rgb;
use crate::real::{Real, Vector};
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
    pub fn delta_sample<V: Vector>(&self, p: V) -> DeltaSample<V> {
        let to_light = V::splat(self.position) - p;
        let d2 = to_light.dot(to_light);
        let distance = d2.sqrt();
        // One division, for the direction and the inverse square (divisions are the lane code's
        // bottleneck).
        let inv_distance = V::R::splat(1.0) / distance;
        DeltaSample {
            wi: to_light * inv_distance,
            distance,
            radiance: V::splat(self.intensity) * (inv_distance * inv_distance),
            exists: d2.ne(V::R::splat(0.0)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::Vec3s;

    #[test]
    fn inverse_square() {
        let l = PointLight { position: Vec3::new(0.0, 0.0, -2.0), intensity: Rgb::splat(60.0) };
        let s = l.sample_li(Vec3::new(0.0, 0.0, 2.0)).unwrap();
        assert!((s.contribution().x - 60.0 / 16.0).abs() < 1e-6);
        assert!((s.wi + Vec3::Z).length() < 1e-6);
        assert!((s.distance - 4.0).abs() < 1e-6);
    }

    #[test]
    fn lanes_equal_the_single_sample_bit_for_bit() {
        let l = PointLight { position: Vec3::new(0.5, 1.0, -2.0), intensity: Rgb::new(60.0, 30.0, 7.0) };
        let mut stream = crate::sampling::SampleStream::new(5, 0, 0);
        let points: [Vec3; crate::simd::LANES] = std::array::from_fn(|i| {
            if i == 3 {
                l.position
            } else {
                (Vec3::new(stream.next_1d(), stream.next_1d(), stream.next_1d()) - 0.5) * 9.0
            }
        });
        let mut p = Vec3s::default();
        for (i, &q) in points.iter().enumerate() {
            p.set_lane(i, q);
        }
        let lanes = l.delta_sample(p);
        let exists = crate::simd::to_bools(lanes.exists);
        for (i, &q) in points.iter().enumerate() {
            let one = l.delta_sample(q);
            assert_eq!(exists[i], one.exists);
            if one.exists {
                assert_eq!(lanes.wi.lane(i), one.wi);
                assert_eq!(lanes.distance.as_array()[i], one.distance);
                assert_eq!(lanes.radiance.lane(i), one.radiance);
            }
        }
        assert!(!exists[3]);
    }
}
