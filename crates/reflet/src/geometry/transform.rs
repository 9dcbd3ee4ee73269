//! Affine object-to-world transforms.
//!
//! A transformed shape is intersected in its own space: the ray is carried there by the inverse
//! transform, which handles every shape and every affine map in one place (a scaled sphere is an
//! ellipsoid, a sheared disk an ellipse). The object-space direction is renormalised, since shapes
//! assume unit directions, and distances are converted back: `t_world = t_object / |M⁻¹ d|`. Normals
//! go back by the inverse transpose.

use super::Ray;
use crate::accel::Aabb;
use crate::simd::{F32s, Vec3s};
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

    /// [`Transform::ray_to_object`] for a packet's rays `(origin, dir)`, lane by lane in the same
    /// operations (glam's order, no fused multiply-add), so each lane gets the one-ray bits.
    #[inline]
    pub fn rays_to_object(&self, origin: &Vec3s, dir: &Vec3s) -> (Vec3s, Vec3s, F32s) {
        let m = &self.to_object;
        let column = |v: glam::Vec3A| Vec3s::splat(Vec3::from(v));
        let (cx, cy, cz) = (column(m.matrix3.x_axis), column(m.matrix3.y_axis), column(m.matrix3.z_axis));
        let linear = |v: &Vec3s| cx * v.x + cy * v.y + cz * v.z;
        let origin = linear(origin) + column(m.translation);
        let dir = linear(dir);
        let scale = dir.length();
        (origin, dir / scale, scale)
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

    /// A world normal back to object space, unit length: n_object ∝ Mᵀ n_world.
    #[inline]
    pub fn normal_to_object(&self, n: Vec3) -> Vec3 {
        (self.to_world.matrix3.transpose() * n).normalize_or_zero()
    }

    /// The factor by which the transform scales areas at a surface point of world normal `n_world`:
    /// dA_world = J dA_object with J = |det M| / |Mᵀ n_world| (Nanson's formula; `n_world` unit). It is
    /// the same at every point of a flat shape, and |det M|^(2/3) everywhere for a similarity.
    #[inline]
    pub fn area_scale(&self, n_world: Vec3) -> f32 {
        self.to_world.matrix3.determinant().abs() / (self.to_world.matrix3.transpose() * n_world).length()
    }

    /// `Some(s)` when the transform is a similarity (a rotation or reflection, a uniform scale s and a
    /// translation), to a relative tolerance of 10⁻⁵: it maps spheres to spheres of s times the radius.
    pub fn uniform_scale(&self) -> Option<f32> {
        let m = self.to_world.matrix3;
        let (a, b, c) = (Vec3::from(m.x_axis), Vec3::from(m.y_axis), Vec3::from(m.z_axis));
        let s2 = (a.length_squared() + b.length_squared() + c.length_squared()) / 3.0;
        let tolerance = 1e-5 * s2;
        let lengths_equal = [a, b, c].iter().all(|v| (v.length_squared() - s2).abs() <= tolerance);
        let orthogonal = a.dot(b).abs() <= tolerance && a.dot(c).abs() <= tolerance && b.dot(c).abs() <= tolerance;
        (lengths_equal && orthogonal).then(|| s2.sqrt())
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
    fn packets_of_rays_go_to_object_space_as_single_rays_do() {
        let m = Affine3A::from_scale_rotation_translation(
            Vec3::new(0.65, 1.3, 0.4),
            Quat::from_rotation_y(0.35) * Quat::from_rotation_x(-1.1),
            Vec3::new(0.15, -1.2038, 3.0),
        );
        let t = Transform::new(m).unwrap();
        let mut s = crate::sampling::SampleStream::new(5, 0, 0);
        let mut v = || Vec3::new(s.next_1d(), s.next_1d(), s.next_1d()) * 8.0 - 4.0;
        for _ in 0..200 {
            let (mut origin, mut dir) = (Vec3s::default(), Vec3s::default());
            let rays: Vec<Ray> = (0..crate::simd::LANES).map(|_| Ray::new(v(), v())).collect();
            for (i, r) in rays.iter().enumerate() {
                origin.set_lane(i, r.origin);
                dir.set_lane(i, r.dir);
            }
            let (o, d, scale) = t.rays_to_object(&origin, &dir);
            for (i, r) in rays.iter().enumerate() {
                let (local, k) = t.ray_to_object(r);
                let bits = |v: Vec3| v.to_array().map(f32::to_bits);
                assert_eq!((bits(o.lane(i)), bits(d.lane(i))), (bits(local.origin), bits(local.dir)));
                assert_eq!(scale.as_array()[i].to_bits(), k.to_bits());
            }
        }
    }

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

    /// J = |det M| / |Mᵀ n| against the area of a transformed parallelogram measured directly.
    #[test]
    fn area_scale_is_the_ratio_of_areas() {
        let m = Affine3A::from_scale_rotation_translation(
            Vec3::new(2.0, 0.5, -3.0),
            Quat::from_axis_angle(Vec3::new(1.0, 2.0, 0.5).normalize(), 1.1),
            Vec3::new(1.0, -2.0, 3.0),
        ) * Affine3A::from_cols_array(&[1.0, 0.3, 0.0, 0.0, 1.0, 0.2, 0.1, 0.0, 1.0, 0.0, 0.0, 0.0]);
        let t = Transform::new(m).unwrap();
        for (u, v) in [(Vec3::X, Vec3::Y), (Vec3::new(1.0, 2.0, 0.3), Vec3::new(-0.4, 0.1, 1.0))] {
            let object_area = u.cross(v).length();
            let world_area = m.transform_vector3(u).cross(m.transform_vector3(v)).length();
            let n_world = t.normal_to_world(u.cross(v));
            let j = t.area_scale(n_world);
            assert!((j * object_area - world_area).abs() < 1e-4 * world_area, "{j} {object_area} {world_area}");
            assert!((t.normal_to_object(n_world) - u.cross(v).normalize()).length() < 1e-5);
        }
        assert!(t.uniform_scale().is_none());
        let similar = Affine3A::from_scale_rotation_translation(
            Vec3::new(-2.0, 2.0, 2.0),
            Quat::from_axis_angle(Vec3::Y, 0.4),
            Vec3::ONE,
        );
        let s = Transform::new(similar).unwrap();
        assert!((s.uniform_scale().unwrap() - 2.0).abs() < 1e-6);
        assert!((s.area_scale(s.normal_to_world(Vec3::new(0.3, 0.4, 0.5).normalize())) - 4.0).abs() < 1e-5);
    }
}
