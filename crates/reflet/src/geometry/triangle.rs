//! A single triangle, and the watertight ray-triangle test every triangle and mesh uses.

use super::Ray;
use glam::{Vec2, Vec3};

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

    /// Distance to the triangle, by the watertight test ([`WatertightRay::intersect`]).
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<f32> {
        let [a, b, c] = self.vertices;
        WatertightRay::new(ray).intersect(a, b, c, t_max).map(|h| h.t)
    }
}

/// A triangle hit: the distance and the barycentric weights of vertices 1 and 2 (vertex 0's is
/// `1 − b1 − b2`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    /// Distance along the ray.
    pub t: f32,
    /// Barycentric coordinates `(b1, b2)`.
    pub barycentric: Vec2,
}

/// A ray prepared for the watertight ray-triangle test of Woop, Benthin & Wald 2013, "Watertight
/// Ray/Triangle Intersection", JCGT 2(1).
///
/// The ray is made the +z axis of a sheared space (its dominant axis `kz`, the other two permuted to
/// keep the winding); there the test reduces to the signs of three 2-D edge functions of the projected
/// vertices. Two triangles sharing an edge compute that edge's function from the same numbers in
/// opposite order, so they get exactly opposite values, and no ray slips between them. An edge
/// function that rounds to zero is recomputed in double precision, as the paper does.
#[derive(Clone, Copy, Debug)]
pub struct WatertightRay {
    origin: Vec3,
    k: [usize; 3],
    shear: Vec3,
}

impl WatertightRay {
    /// Precomputes the permutation and shear for `ray` (its direction need not be unit).
    #[inline]
    pub fn new(ray: &Ray) -> Self {
        Self::from_parts(ray.origin, ray.dir)
    }

    /// As [`WatertightRay::new`], from an origin and a direction.
    #[inline]
    pub fn from_parts(origin: Vec3, dir: Vec3) -> Self {
        let a = dir.abs();
        let kz = if a.x >= a.y && a.x >= a.z {
            0
        } else if a.y >= a.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        if dir[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let sz = 1.0 / dir[kz];
        WatertightRay { origin, k: [kx, ky, kz], shear: Vec3::new(dir[kx] * sz, dir[ky] * sz, sz) }
    }

    /// The hit with triangle `(p0, p1, p2)` in `(0, t_max)`, from either side; edges and vertices
    /// count as inside. Degenerate (zero-area) triangles are never hit.
    #[inline(always)]
    pub fn intersect(&self, p0: Vec3, p1: Vec3, p2: Vec3, t_max: f32) -> Option<TriangleHit> {
        let [kx, ky, kz] = self.k;
        let (a, b, c) = (p0 - self.origin, p1 - self.origin, p2 - self.origin);
        let (sx, sy, sz) = (self.shear.x, self.shear.y, self.shear.z);
        let ax = a[kx] - sx * a[kz];
        let ay = a[ky] - sy * a[kz];
        let bx = b[kx] - sx * b[kz];
        let by = b[ky] - sy * b[kz];
        let cx = c[kx] - sx * c[kz];
        let cy = c[ky] - sy * c[kz];
        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        if u == 0.0 || v == 0.0 || w == 0.0 {
            let e = |px: f32, py: f32, qx: f32, qy: f32| {
                (f64::from(px) * f64::from(qy) - f64::from(py) * f64::from(qx)) as f32
            };
            u = e(cx, cy, bx, by);
            v = e(ax, ay, cx, cy);
            w = e(bx, by, ax, ay);
        }
        // One branch for all the tests (non-short-circuit `&`), which incoherent rays cannot predict:
        // the three edge functions share a sign, det ≠ 0, and 0 < t < t_max.
        let all_non_negative = (u >= 0.0) & (v >= 0.0) & (w >= 0.0);
        let all_non_positive = (u <= 0.0) & (v <= 0.0) & (w <= 0.0);
        let det = u + v + w;
        let t_scaled = u * (sz * a[kz]) + v * (sz * b[kz]) + w * (sz * c[kz]);
        let inv_det = 1.0 / det;
        let t = t_scaled * inv_det;
        if !((all_non_negative | all_non_positive) & (det != 0.0) & (t > 0.0) & (t < t_max)) {
            return None;
        }
        Some(TriangleHit { t, barycentric: Vec2::new(v * inv_det, w * inv_det) })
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
        assert!(hit(&s, Vec3::new(0.0, 0.0, 4.0), -Vec3::Z).is_some()); // back face
        assert!((tri.normal() - Vec3::Z).length() < 1e-6);
        assert!((tri.area() - 2.0).abs() < 1e-6);
    }

    #[test]
    fn barycentrics_reconstruct_the_hit_point() {
        let [p0, p1, p2] = [Vec3::new(-1.0, -1.0, 3.0), Vec3::new(2.0, -1.0, 4.0), Vec3::new(0.0, 2.0, 3.5)];
        for (i, dir) in
            [Vec3::new(0.1, 0.2, 1.0), Vec3::new(-0.05, -0.1, 1.0), Vec3::new(0.3, 0.0, 1.0)].iter().enumerate()
        {
            let ray = Ray::new(Vec3::new(0.0, 0.0, 0.0), *dir);
            let h = WatertightRay::new(&ray).intersect(p0, p1, p2, f32::INFINITY).unwrap_or_else(|| panic!("ray {i}"));
            let b = h.barycentric;
            let p = (1.0 - b.x - b.y) * p0 + b.x * p1 + b.y * p2;
            assert!((p - ray.at(h.t)).length() < 1e-5, "ray {i}: {p} vs {}", ray.at(h.t));
        }
    }

    #[test]
    fn t_max_and_degenerate_triangles() {
        let ray = Ray::new(Vec3::ZERO, Vec3::Z);
        let w = WatertightRay::new(&ray);
        let (a, b, c) = (Vec3::new(-1.0, -1.0, 2.0), Vec3::new(1.0, -1.0, 2.0), Vec3::new(0.0, 1.0, 2.0));
        assert!(w.intersect(a, b, c, 1.5).is_none());
        assert!(w.intersect(a, b, c, 2.5).is_some());
        // Collinear vertices (the ray passes through the segment): no hit.
        assert!(
            w.intersect(Vec3::new(-1.0, 0.0, 2.0), Vec3::new(1.0, 0.0, 2.0), Vec3::new(0.5, 0.0, 2.0), 9.0).is_none()
        );
    }

    #[test]
    fn a_ray_through_a_shared_edge_hits_one_of_the_two_triangles() {
        // Two triangles sharing the diagonal of a square; rays aimed exactly at points of the diagonal
        // from many origins must hit at least one of them.
        let (a, b, c, d) =
            (Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(1.0, 1.0, 0.0), Vec3::new(0.0, 1.0, 0.0));
        for i in 0..1000 {
            let s = (i as f32 + 0.5) / 1000.0;
            let target = a + s * (c - a);
            let origin = Vec3::new(0.37 * (i % 7) as f32 - 1.0, 0.21 * (i % 11) as f32 - 1.0, 3.0 + (i % 5) as f32);
            let w = WatertightRay::from_parts(origin, target - origin);
            let h1 = w.intersect(a, b, c, f32::INFINITY);
            let h2 = w.intersect(a, c, d, f32::INFINITY);
            assert!(h1.is_some() || h2.is_some(), "ray {i} slipped through the shared edge");
        }
    }
}
