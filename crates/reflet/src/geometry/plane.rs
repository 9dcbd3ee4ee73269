//! Infinite plane: `(p − point) · normal = 0`.

use super::Ray;
use crate::real::{Real, Vector};
use glam::Vec3;

/// An infinite plane through `point` with unit `normal`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// A point on the plane.
    pub point: Vec3,
    /// Unit normal.
    pub normal: Vec3,
}

impl Plane {
    /// Distance to the plane along the ray, if in `(0, t_max)`; rays parallel to the plane miss.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<f32> {
        let t = plane_distance(self.point, self.normal, ray.origin, ray.dir, t_max);
        (t != f32::INFINITY).then_some(t)
    }
}

/// The distance along the ray `origin + t dir` to the plane through `point` with normal `n` if it lies
/// in `(0, t_max)`, else `f32::INFINITY` (rays parallel to the plane miss), at either width: the first
/// step of every flat shape. The flat shapes then test the point at that distance, which on a missing
/// lane is not finite and fails their test, or else keeps the miss's infinity: a miss needs no mask of
/// its own.
#[inline(always)]
pub fn plane_distance<V: Vector>(point: V, n: V, origin: V, dir: V, t_max: V::R) -> V::R {
    let zero = V::R::splat(0.0);
    let denom = dir.dot(n);
    let t = (point - origin).dot(n) / denom;
    V::R::select(denom.ne(zero) & t.gt(zero) & t.lt(t_max), t, V::R::splat(f32::INFINITY))
}

#[cfg(test)]
mod tests {
    use super::super::{Shape, test_util::hit};
    use super::*;

    #[test]
    fn hits_from_both_sides_misses_parallel_and_away() {
        let p = Shape::Plane(Plane { point: Vec3::new(0.0, -2.0, 0.0), normal: Vec3::Y });
        let t = hit(&p, Vec3::ZERO, Vec3::new(0.0, -1.0, 1.0)).unwrap();
        assert!((t - 2.0 * 2f32.sqrt()).abs() < 1e-5);
        assert!(hit(&p, Vec3::new(0.0, -3.0, 0.0), Vec3::Y).is_some()); // from below
        assert!(hit(&p, Vec3::ZERO, Vec3::Z).is_none()); // parallel
        assert!(hit(&p, Vec3::ZERO, Vec3::Y).is_none()); // away
        // Grazing: almost parallel still hits, far away.
        let t = hit(&p, Vec3::ZERO, Vec3::new(0.0, -1e-3, 1.0)).unwrap();
        assert!((t - 2000.0).abs() < 1.0);
    }
}
