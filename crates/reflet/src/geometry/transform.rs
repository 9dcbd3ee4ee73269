//! Affine object-to-world transforms.
//!
//! A transformed shape is intersected in its own space: the ray is carried there by the inverse
//! transform, which handles every shape and every affine map in one place (a scaled sphere is an
//! ellipsoid, a sheared disk an ellipse). The object-space direction is renormalised, since shapes
//! assume unit directions, and distances are converted back: `t_world = t_object / |M⁻¹ d|`. Normals
//! go back by the inverse transpose.

use super::Ray;
use crate::accel::Aabb;
use glam::{Affine3A, Mat3, Vec3};

/// An invertible affine transform with its inverse and normal matrix precomputed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    to_world: Affine3A,
    to_object: Affine3A,
    normal: Mat3,
}

impl Transform {
    /// The transform `m` (object to world), or `None` if it is singular or not finite.
    pub fn new(m: Affine3A) -> Option<Self> {
        let det = m.matrix3.determinant();
        if !m.is_finite() || !det.is_finite() || det.abs() < 1e-12 {
            return None;
        }
        let to_object = m.inverse();
        if !to_object.is_finite() {
            return None;
        }
        Some(Transform { to_world: m, to_object, normal: Mat3::from(to_object.matrix3).transpose() })
    }

    /// The object-to-world map.
    pub fn matrix(&self) -> Affine3A {
        self.to_world
    }

    /// `ray` in object space with a unit direction, and the factor `|M⁻¹ d|` by which distances along
    /// it exceed the world's.
    #[inline]
    pub fn ray_to_object(&self, ray: &Ray) -> (Ray, f32) {
        let origin = self.to_object.transform_point3(ray.origin);
        let dir = self.to_object.transform_vector3(ray.dir);
        let scale = dir.length();
        (Ray { origin, dir: dir / scale }, scale)
    }

    /// A point to world space.
    #[inline]
    pub fn point_to_world(&self, p: Vec3) -> Vec3 {
        self.to_world.transform_point3(p)
    }

    /// A point to object space.
    #[inline]
    pub fn point_to_object(&self, p: Vec3) -> Vec3 {
        self.to_object.transform_point3(p)
    }

    /// A vector (a tangent, a derivative of position) to world space.
    #[inline]
    pub fn vector_to_world(&self, v: Vec3) -> Vec3 {
        self.to_world.transform_vector3(v)
    }

    /// A normal to world space, unit length.
    #[inline]
    pub fn normal_to_world(&self, n: Vec3) -> Vec3 {
        (self.normal * n).normalize_or_zero()
    }

    /// The world box of an object-space box.
    pub fn bounds_to_world(&self, b: &Aabb) -> Aabb {
        b.transformed(|p| self.point_to_world(p))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    #[test]
    fn rays_and_normals_round_trip() {
        let m = Affine3A::from_scale_rotation_translation(
            Vec3::new(2.0, 0.5, 1.0),
            Quat::from_axis_angle(Vec3::new(1.0, 1.0, 0.0).normalize(), 0.7),
            Vec3::new(1.0, -2.0, 3.0),
        );
        let t = Transform::new(m).unwrap();
        let ray = Ray::new(Vec3::new(0.5, 0.1, -4.0), Vec3::new(0.1, 0.2, 1.0));
        let (r, scale) = t.ray_to_object(&ray);
        assert!((r.dir.length() - 1.0).abs() < 1e-6);
        // A point at world distance 3 is at object distance 3·scale.
        let p_world = ray.at(3.0);
        assert!((t.point_to_world(r.at(3.0 * scale)) - p_world).length() < 1e-4);
        // A normal stays perpendicular to a transformed tangent.
        let (n, tangent) = (Vec3::new(0.0, 0.0, 1.0), Vec3::new(1.0, 1.0, 0.0));
        let tw = m.transform_vector3(tangent);
        assert!(t.normal_to_world(n).dot(tw).abs() < 1e-5);
        assert!(Transform::new(Affine3A::from_scale(Vec3::new(1.0, 0.0, 1.0))).is_none());
    }
}
