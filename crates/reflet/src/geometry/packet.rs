//! Ray packets: [`LANES`](crate::simd::LANES) rays in structure-of-arrays form, in SIMD registers ([`crate::simd`]),
//! intersected with the analytic shapes on every lane at once (the camera and shadow rays of neighbouring
//! pixels are coherent, so the lanes mostly agree; Wald, Slusallek, Benthin & Wagner 2001, "Interactive
//! Rendering with Coherent Ray Tracing").
//!
//! Each shape's test is its scalar kernel (`sphere_distance`, `plane_distance`, ...) at the packet's
//! width, so a packet and the scalar path give bit-identical distances (the tests check it). Shapes
//! without a packet form (triangles, meshes, transformed objects) are handled by the caller one lane at a
//! time.

use super::{Disk, Plane, Quad, Ray, Sphere, disk, plane, quad, sphere};
use crate::simd::{F32s, Vec3s};

/// [`LANES`](crate::simd::LANES) rays, component by component, in registers.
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

/// For each lane, the distance to `sphere` when it is in `(0, t)`, else `f32::INFINITY`
/// ([`Sphere::intersect`]'s kernel, [`sphere::sphere_distance`], at the packet's width).
#[inline(always)]
pub fn intersect_sphere(sphere: &Sphere, rays: &Rays, t: F32s) -> F32s {
    let r2 = F32s::splat(sphere.radius * sphere.radius);
    sphere::sphere_distance(Vec3s::splat(sphere.center), r2, rays.origin, rays.dir, t)
}

/// [`Plane::intersect`], lane by lane (`f32::INFINITY` for a miss).
#[inline(always)]
pub fn intersect_plane(plane: &Plane, rays: &Rays, t: F32s) -> F32s {
    plane::plane_distance(Vec3s::splat(plane.point), Vec3s::splat(plane.normal), rays.origin, rays.dir, t)
}

/// [`Quad::intersect`], lane by lane (`f32::INFINITY` for a miss).
#[inline(always)]
pub fn intersect_quad(q: &Quad, rays: &Rays, t: F32s) -> F32s {
    let [corner, eu, ev, n, w] =
        [q.corner(), q.edge_u(), q.edge_v(), q.normal(), q.coordinate_axis()].map(Vec3s::splat);
    quad::quad_distance(corner, eu, ev, n, w, rays.origin, rays.dir, t)
}

/// [`Disk::intersect`], lane by lane (`f32::INFINITY` for a miss).
#[inline(always)]
pub fn intersect_disk(disk: &Disk, rays: &Rays, t: F32s) -> F32s {
    let (center, n) = (Vec3s::splat(disk.center), Vec3s::splat(disk.normal));
    disk::disk_distance(center, n, F32s::splat(disk.radius * disk.radius), rays.origin, rays.dir, t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Shape;
    use crate::sampling::SampleStream;
    use crate::simd::LANES;
    use glam::Vec3;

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
