//! A single triangle.

use super::Ray;
use glam::Vec3;

/// A triangle; its normal is `normalize((v1 − v0) × (v2 − v0))` (counter-clockwise front).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    /// The three vertices.
    pub vertices: [Vec3; 3],
}

impl Triangle {
    /// Unit normal.
    pub fn normal(&self) -> Vec3 {
        let [a, b, c] = self.vertices;
        (b - a).cross(c - a).normalize()
    }

    /// Area.
    pub fn area(&self) -> f32 {
        let [a, b, c] = self.vertices;
        0.5 * (b - a).cross(c - a).length()
    }

    /// Möller & Trumbore 1997, "Fast, Minimum Storage Ray-Triangle Intersection", JGT 2(1). Edges are
    /// inclusive, so a ray through a vertex or an edge hits.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<f32> {
        let [a, b, c] = self.vertices;
        let e1 = b - a;
        let e2 = c - a;
        let pvec = ray.dir.cross(e2);
        let det = e1.dot(pvec);
        if det == 0.0 {
            return None;
        }
        let inv_det = 1.0 / det;
        let tvec = ray.origin - a;
        let u = tvec.dot(pvec) * inv_det;
        if !(0.0..=1.0).contains(&u) {
            return None;
        }
        let qvec = tvec.cross(e1);
        let v = ray.dir.dot(qvec) * inv_det;
        if v < 0.0 || u + v > 1.0 {
            return None;
        }
        let t = e2.dot(qvec) * inv_det;
        (t > 0.0 && t < t_max).then_some(t)
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Shape, test_util::hit};
    use super::*;

    #[test]
    fn hits_inside_and_on_edges_misses_outside() {
        let tri =
            Triangle { vertices: [Vec3::new(-1.0, -1.0, 2.0), Vec3::new(1.0, -1.0, 2.0), Vec3::new(0.0, 1.0, 2.0)] };
        let s = Shape::Triangle(tri);
        assert!((hit(&s, Vec3::ZERO, Vec3::Z).unwrap() - 2.0).abs() < 1e-6);
        assert!(hit(&s, Vec3::ZERO, Vec3::new(0.0, -1.0, 2.0)).is_some()); // on an edge
        assert!(hit(&s, Vec3::ZERO, Vec3::new(0.9, 0.9, 2.0)).is_none());
        assert!(hit(&s, Vec3::new(0.0, 0.0, 4.0), Vec3::Z).is_none()); // behind
        assert!((tri.normal() - Vec3::Z).length() < 1e-6);
        assert!((tri.area() - 2.0).abs() < 1e-6);
    }
}
