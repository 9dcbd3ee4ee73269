//! Disk: the points of a plane within `radius` of `center`.

use super::Ray;
use super::plane::plane_distance;
use crate::real::{Real, Vector};
use glam::Vec3;

/// A flat disk.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disk {
    /// Centre.
    pub center: Vec3,
    /// Unit normal.
    pub normal: Vec3,
    /// Radius, > 0.
    pub radius: f32,
}

impl Disk {
    /// Plane hit within the radius.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<f32> {
        let t = disk_distance(self.center, self.normal, self.radius * self.radius, ray.origin, ray.dir, t_max);
        (t != f32::INFINITY).then_some(t)
    }
}

/// The distance along the ray `origin + t dir` to the disk of `center`, unit normal `n` and radius²
/// `r2` if in `(0, t_max)`, else `f32::INFINITY`, at either width.
#[inline(always)]
pub fn disk_distance<V: Vector>(center: V, n: V, r2: V::R, origin: V, dir: V, t_max: V::R) -> V::R {
    let t = plane_distance(center, n, origin, dir, t_max);
    let q = (origin + dir * t) - center;
    V::R::select(q.dot(q).le(r2), t, V::R::splat(f32::INFINITY))
}

#[cfg(test)]
mod tests {
    use super::super::{Shape, test_util::hit};
    use super::*;

    #[test]
    fn hits_within_radius_only() {
        let d = Shape::Disk(Disk { center: Vec3::new(0.0, 0.0, 4.0), normal: -Vec3::Z, radius: 1.0 });
        assert!((hit(&d, Vec3::ZERO, Vec3::Z).unwrap() - 4.0).abs() < 1e-6);
        assert!(hit(&d, Vec3::ZERO, Vec3::new(0.99, 0.0, 4.0)).is_some());
        assert!(hit(&d, Vec3::ZERO, Vec3::new(0.71, 0.71, 4.0)).is_none());
        assert!(hit(&d, Vec3::new(0.0, 0.0, 8.0), -Vec3::Z).is_some()); // from behind
    }
}
