//! Ray packets: [`LANES`] rays in structure-of-arrays form, in SIMD registers ([`crate::simd`]),
//! intersected with the analytic shapes on every lane at once (the camera and shadow rays of neighbouring
//! pixels are coherent, so the lanes mostly agree; Wald, Slusallek, Benthin & Wagner 2001, "Interactive
//! Rendering with Coherent Ray Tracing").
//!
//! Each lane computes exactly what the scalar `intersect` of the same shape computes, operation for
//! operation, so a packet and the scalar path give bit-identical distances (the tests check it). Shapes
//! without a packet form (triangles, meshes, transformed objects) are handled by the caller one lane at a
//! time.

use super::{Disk, Plane, Quad, Ray, Sphere};
use crate::simd::{F32s, Mask, Vec3s, select};
pub use crate::simd::{LANES, Lanes};
use glam::Vec3;

/// [`LANES`] rays, component by component, in registers.
#[derive(Clone, Copy, Debug, Default)]
pub struct Rays {
    /// Origins.
    pub origin: Vec3s,
    /// Unit directions.
    pub dir: Vec3s,
}

impl Rays {
    /// Lane `i` becomes `ray`.
    #[inline]
    pub fn set(&mut self, i: usize, ray: &Ray) {
        self.origin.set_lane(i, ray.origin);
        self.dir.set_lane(i, ray.dir);
    }

    /// Lane `i`.
    #[inline]
    pub fn get(&self, i: usize) -> Ray {
        Ray { origin: self.origin.lane(i), dir: self.dir.lane(i) }
    }
}

/// `x` if it is positive, else 0 (NaN included): `f32::max(x, 0.0)` as a compare and a select, which
/// LLVM vectorises where it keeps `max` scalar (its NaN rules).
#[inline(always)]
pub(super) fn positive_part(x: f32) -> f32 {
    if x > 0.0 { x } else { 0.0 }
}

const INFINITY: F32s = F32s::splat(f32::INFINITY);

/// For each lane, the distance to `sphere` when it is in `(0, t)`, else `f32::INFINITY`
/// ([`Sphere::intersect`], lane by lane).
#[inline(always)]
pub fn intersect_sphere(sphere: &Sphere, rays: &Rays, t: F32s) -> F32s {
    let r2 = F32s::splat(sphere.radius * sphere.radius);
    let zero = F32s::ZERO;
    let (f, d) = (rays.origin - Vec3s::splat(sphere.center), rays.dir);
    let b = -f.dot(d);
    let p = f + d * b;
    let discriminant = r2 - p.dot(p);
    let cc = f.dot(f) - r2;
    // sqrt(max(discriminant, 0)) is never negative, so its copysign is an OR of b's sign bit.
    let root = select(discriminant.simd_gt(zero), discriminant, zero).sqrt();
    let q = b + (root | (b & F32s::splat(-0.0)));
    let q_zero = q.simd_eq(zero);
    let (t0, t1) = (select(q_zero, zero, cc / q), select(q_zero, zero, q));
    let in_order = t0.simd_le(t1);
    let (near, far) = (select(in_order, t0, t1), select(in_order, t1, t0));
    let near_ok = near.simd_gt(zero) & near.simd_lt(t);
    let far_ok = far.simd_gt(zero) & far.simd_lt(t);
    let hit = select(near_ok, near, select(far_ok, far, INFINITY));
    select(discriminant.simd_lt(zero), INFINITY, hit)
}

/// The distance along each lane to the plane through `point` with normal `n` if it lies in `(0, t)`,
/// else `f32::INFINITY` (rays parallel to the plane miss): the first step of every flat shape. The flat
/// shapes then test the point at that distance, which on a missing lane is not finite and fails their
/// test, or else keeps the miss's infinity: so a miss needs no mask of its own.
#[inline(always)]
fn plane_distance(point: Vec3, n: Vec3, rays: &Rays, t: F32s) -> F32s {
    let denom = rays.dir.dot1(n);
    let d = (Vec3s::splat(point) - rays.origin).dot1(n);
    let s = d / denom;
    let ok = denom.simd_ne(F32s::ZERO) & s.simd_gt(F32s::ZERO) & s.simd_lt(t);
    select(ok, s, INFINITY)
}

/// [`Plane::intersect`], lane by lane (`f32::INFINITY` for a miss).
#[inline(always)]
pub fn intersect_plane(plane: &Plane, rays: &Rays, t: F32s) -> F32s {
    plane_distance(plane.point, plane.normal, rays, t)
}

/// `a` and `b`'s cross product as glam's `cross` computes it, `b` one vector.
#[inline(always)]
fn cross1(a: Vec3s, b: Vec3) -> Vec3s {
    Vec3s {
        x: a.y * b.z - F32s::splat(b.y) * a.z,
        y: a.z * b.x - F32s::splat(b.z) * a.x,
        z: a.x * b.y - F32s::splat(b.x) * a.y,
    }
}

/// `a` and `b`'s cross product as glam's `cross` computes it, `a` one vector.
#[inline(always)]
fn cross2(a: Vec3, b: Vec3s) -> Vec3s {
    Vec3s {
        x: F32s::splat(a.y) * b.z - b.y * a.z,
        y: F32s::splat(a.z) * b.x - b.z * a.x,
        z: F32s::splat(a.x) * b.y - b.x * a.y,
    }
}

/// Whether each lane of `x` is in [0, 1].
#[inline(always)]
fn in_unit_interval(x: F32s) -> Mask {
    x.simd_ge(F32s::ZERO) & x.simd_le(F32s::ONE)
}

/// [`Quad::intersect`], lane by lane (`f32::INFINITY` for a miss).
#[inline(always)]
pub fn intersect_quad(quad: &Quad, rays: &Rays, t: F32s) -> F32s {
    let (corner, eu, ev, w) = (quad.corner(), quad.edge_u(), quad.edge_v(), quad.coordinate_axis());
    let s = plane_distance(corner, quad.normal(), rays, t);
    let q = (rays.origin + rays.dir * s) - Vec3s::splat(corner);
    let a = cross1(q, ev).dot1(w);
    let b = cross2(eu, q).dot1(w);
    select(in_unit_interval(a) & in_unit_interval(b), s, INFINITY)
}

/// [`Disk::intersect`], lane by lane (`f32::INFINITY` for a miss).
#[inline(always)]
pub fn intersect_disk(disk: &Disk, rays: &Rays, t: F32s) -> F32s {
    let s = plane_distance(disk.center, disk.normal, rays, t);
    let q = (rays.origin + rays.dir * s) - Vec3s::splat(disk.center);
    select(q.dot(q).simd_le(F32s::splat(disk.radius * disk.radius)), s, INFINITY)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Shape;
    use crate::sampling::SampleStream;

    /// Rays from random origins toward random points near the shape: many hits, many misses, grazing
    /// ones among them.
    fn random_rays(seed: u64, target: Vec3, spread: f32) -> Vec<(Ray, f32)> {
        let mut s = SampleStream::new(seed, 0, 0);
        let mut v = |scale: f32| Vec3::new(s.next_1d() - 0.5, s.next_1d() - 0.5, s.next_1d() - 0.5) * scale;
        (0..LANES * 200)
            .map(|k| {
                let origin = target + v(12.0);
                let aim = target + v(spread);
                // Some lanes are limited in distance, some not.
                let t_max = if k % 3 == 0 { (aim - origin).length() } else { f32::INFINITY };
                (Ray::new(origin, aim - origin), t_max)
            })
            .collect()
    }

    /// Every lane of the packet form equals the scalar `Shape::intersect`, bit for bit.
    fn check(shape: Shape, packet: impl Fn(&Rays, F32s) -> F32s, target: Vec3, spread: f32) {
        let rays = random_rays(7, target, spread);
        let mut hits = 0;
        for chunk in rays.chunks(LANES) {
            let mut p = Rays::default();
            let mut t = [0.0; LANES];
            for (i, (r, tm)) in chunk.iter().enumerate() {
                p.set(i, r);
                t[i] = *tm;
            }
            let got = packet(&p, F32s::new(t)).to_array();
            for (i, (r, tm)) in chunk.iter().enumerate() {
                let want = shape.intersect(r, *tm).map_or(f32::INFINITY, |h| h.t);
                assert_eq!(got[i].to_bits(), want.to_bits(), "lane {i} of {r:?}: {} vs {want}", got[i]);
                hits += usize::from(want.is_finite());
            }
        }
        assert!(hits > rays.len() / 20 && hits < rays.len() * 99 / 100, "{hits} hits of {}", rays.len());
    }

    #[test]
    fn sphere_lanes_equal_the_scalar_test() {
        let s = Sphere { center: Vec3::new(0.5, -1.0, 3.0), radius: 1.5 };
        check(Shape::Sphere(s), |p, t| intersect_sphere(&s, p, t), s.center, 4.0);
        // Rays starting inside.
        let big = Sphere { center: Vec3::new(0.5, -1.0, 3.0), radius: 9.0 };
        check(Shape::Sphere(big), |p, t| intersect_sphere(&big, p, t), big.center, 40.0);
    }

    #[test]
    fn plane_lanes_equal_the_scalar_test() {
        let s = Plane { point: Vec3::new(0.0, -2.0, 0.0), normal: Vec3::new(0.0, 0.8, 0.6) };
        check(Shape::Plane(s), |p, t| intersect_plane(&s, p, t), s.point, 4.0);
    }

    #[test]
    fn quad_lanes_equal_the_scalar_test() {
        let q = Quad::new(Vec3::new(-1.0, 0.5, 2.0), Vec3::new(2.0, 0.3, 0.0), Vec3::new(0.5, 0.0, 1.8));
        check(Shape::Quad(q), |p, t| intersect_quad(&q, p, t), q.point(0.5, 0.5), 5.0);
    }

    #[test]
    fn disk_lanes_equal_the_scalar_test() {
        let d = Disk { center: Vec3::new(1.0, 0.0, 2.0), normal: Vec3::new(0.6, 0.0, 0.8), radius: 1.2 };
        check(Shape::Disk(d), |p, t| intersect_disk(&d, p, t), d.center, 4.0);
    }
}
