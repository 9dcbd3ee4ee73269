//! Parallelogram: `corner + a · edge_u + b · edge_v`, a, b ∈ [0, 1].

use super::Ray;
use super::plane::plane_distance;
use crate::real::{Real, Vector};
use glam::Vec3;

/// A parallelogram given by a corner and two edges; its normal is `normalize(edge_u × edge_v)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quad {
    corner: Vec3,
    edge_u: Vec3,
    edge_v: Vec3,
    normal: Vec3,
    /// `(edge_u × edge_v) / |edge_u × edge_v|²`, to read the (a, b) coordinates of a point.
    w: Vec3,
}

impl Quad {
    /// The quad `corner + a · edge_u + b · edge_v`. The edges must not be parallel.
    pub fn new(corner: Vec3, edge_u: Vec3, edge_v: Vec3) -> Self {
        let c = edge_u.cross(edge_v);
        Quad { corner, edge_u, edge_v, normal: c.normalize(), w: c / c.length_squared() }
    }

    /// The corner.
    pub fn corner(&self) -> Vec3 {
        self.corner
    }
    /// First edge.
    pub fn edge_u(&self) -> Vec3 {
        self.edge_u
    }
    /// Second edge.
    pub fn edge_v(&self) -> Vec3 {
        self.edge_v
    }
    /// Unit normal `normalize(edge_u × edge_v)`.
    pub fn normal(&self) -> Vec3 {
        self.normal
    }
    /// `(edge_u × edge_v) / |edge_u × edge_v|²`: a point's `a` is `w · (q × edge_v)` and its `b` is
    /// `w · (edge_u × q)`, `q` the point less the corner.
    pub fn coordinate_axis(&self) -> Vec3 {
        self.w
    }
    /// Area `|edge_u × edge_v|`.
    pub fn area(&self) -> f32 {
        self.edge_u.cross(self.edge_v).length()
    }
    /// The point of coordinates `(a, b)` ∈ [0, 1]².
    pub fn point(&self, a: f32, b: f32) -> Vec3 {
        self.corner + a * self.edge_u + b * self.edge_v
    }

    /// The (a, b) coordinates of a point of the quad's plane.
    #[inline]
    pub fn coordinates(&self, p: Vec3) -> glam::Vec2 {
        let q = p - self.corner;
        glam::Vec2::new(self.w.dot(q.cross(self.edge_v)), self.w.dot(self.edge_u.cross(q)))
    }

    /// Plane hit, then the point's (a, b) coordinates must fall in [0, 1]².
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<f32> {
        let [corner, eu, ev, n, w] = [self.corner, self.edge_u, self.edge_v, self.normal, self.w];
        let t = quad_distance(corner, eu, ev, n, w, ray.origin, ray.dir, t_max);
        (t != f32::INFINITY).then_some(t)
    }
}

/// The distance along the ray `origin + t dir` to the parallelogram `corner + a edge_u + b edge_v`
/// (a, b ∈ [0, 1]; unit normal `n`, coordinate axis `w` as [`Quad::coordinate_axis`]) if in
/// `(0, t_max)`, else `f32::INFINITY`, at either width.
#[allow(clippy::too_many_arguments)] // the quad's five vectors, which a block holds lane by lane
#[inline(always)]
pub fn quad_distance<V: Vector>(corner: V, eu: V, ev: V, n: V, w: V, origin: V, dir: V, t_max: V::R) -> V::R {
    let t = plane_distance(corner, n, origin, dir, t_max);
    let q = (origin + dir * t) - corner;
    let (a, b) = (w.dot(q.cross(ev)), w.dot(eu.cross(q)));
    let unit = |x: V::R| x.ge(V::R::splat(0.0)) & x.le(V::R::splat(1.0));
    V::R::select(unit(a) & unit(b), t, V::R::splat(f32::INFINITY))
}

#[cfg(test)]
mod tests {
    use super::super::{Shape, test_util::hit};
    use super::*;

    #[test]
    fn hits_inside_misses_outside_and_parallel() {
        // A skewed quad in the plane z = 5.
        let q = Quad::new(Vec3::new(-1.0, -1.0, 5.0), Vec3::new(2.0, 0.0, 0.0), Vec3::new(1.0, 2.0, 0.0));
        let s = Shape::Quad(q);
        assert!(
            (hit(&s, Vec3::ZERO, Vec3::new(0.4, 0.0, 5.0)).unwrap() - Vec3::new(0.4, 0.0, 5.0).length()).abs() < 1e-5
        );
        assert!(hit(&s, Vec3::ZERO, Vec3::new(-0.9, 0.9, 5.0)).is_none()); // outside the skewed edge
        assert!(hit(&s, Vec3::ZERO, Vec3::new(1.9, 0.9, 5.0)).is_some()); // inside thanks to the skew
        assert!(hit(&s, Vec3::new(0.0, 0.0, 5.0), Vec3::X).is_none()); // in the plane
        assert!((q.area() - 4.0).abs() < 1e-6);
        assert!((q.normal() - Vec3::Z).length() < 1e-6);
    }
}
