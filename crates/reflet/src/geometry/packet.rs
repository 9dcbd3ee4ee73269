//! Ray packets: [`LANES`] rays in structure-of-arrays form, intersected with the analytic shapes lane by
//! lane in loops the compiler turns into SIMD instructions (the camera and shadow rays of neighbouring
//! pixels are coherent, so the lanes mostly agree; Wald, Slusallek, Benthin & Wagner 2001, "Interactive
//! Rendering with Coherent Ray Tracing").
//!
//! Each lane computes exactly what the scalar `intersect` of the same shape computes, operation for
//! operation, so a packet and the scalar path give bit-identical distances (the tests check it). Shapes
//! without a packet form (triangles, meshes, transformed objects) are handled by the caller one lane at a
//! time.

use super::{Disk, Plane, Quad, Ray, Sphere};

/// Rays per packet: eight `f32`s fill an AVX register, two SSE ones.
pub const LANES: usize = 8;

/// A lane-wise `f32`.
pub type Lanes = [f32; LANES];

/// [`LANES`] rays, component by component.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RayPacket {
    /// Origins, x, y and z.
    pub origin: [Lanes; 3],
    /// Unit directions, x, y and z.
    pub dir: [Lanes; 3],
}

impl RayPacket {
    /// Lane `i` is `ray`.
    #[inline]
    pub fn set(&mut self, i: usize, ray: &Ray) {
        for (axis, (o, d)) in self.origin.iter_mut().zip(&mut self.dir).enumerate() {
            o[i] = ray.origin[axis];
            d[i] = ray.dir[axis];
        }
    }

    /// Lane `i`'s direction.
    #[inline]
    pub fn dir_of(&self, i: usize) -> glam::Vec3 {
        glam::Vec3::new(self.dir[0][i], self.dir[1][i], self.dir[2][i])
    }

    /// Lane `i`.
    #[inline]
    pub fn get(&self, i: usize) -> Ray {
        Ray {
            origin: glam::Vec3::new(self.origin[0][i], self.origin[1][i], self.origin[2][i]),
            dir: glam::Vec3::new(self.dir[0][i], self.dir[1][i], self.dir[2][i]),
        }
    }
}

/// `x` if it is positive, else 0 (NaN included): `f32::max(x, 0.0)` as a compare and a select, which
/// LLVM vectorises where it keeps `max` scalar (its NaN rules).
#[inline(always)]
pub(super) fn positive_part(x: f32) -> f32 {
    if x > 0.0 { x } else { 0.0 }
}

/// For each lane, the distance to `sphere` when it is in `(0, t[i])`, else `f32::INFINITY`
/// ([`Sphere::intersect`], lane by lane).
#[inline(always)]
pub fn intersect_sphere(sphere: &Sphere, rays: &RayPacket, t: &Lanes) -> Lanes {
    let c = sphere.center;
    let r2 = sphere.radius * sphere.radius;
    let [ox, oy, oz] = &rays.origin;
    let [dx, dy, dz] = &rays.dir;
    let mut out = [f32::INFINITY; LANES];
    for i in 0..LANES {
        let (fx, fy, fz) = (ox[i] - c.x, oy[i] - c.y, oz[i] - c.z);
        let b = -((fx * dx[i]) + (fy * dy[i]) + (fz * dz[i]));
        let (px, py, pz) = (fx + b * dx[i], fy + b * dy[i], fz + b * dz[i]);
        let discriminant = r2 - ((px * px) + (py * py) + (pz * pz));
        let cc = ((fx * fx) + (fy * fy) + (fz * fz)) - r2;
        let q = b + positive_part(discriminant).sqrt().copysign(b);
        let (t0, t1) = if q == 0.0 { (0.0, 0.0) } else { (cc / q, q) };
        let (near, far) = if t0 <= t1 { (t0, t1) } else { (t1, t0) };
        let near_ok = near > 0.0 && near < t[i];
        let far_ok = far > 0.0 && far < t[i];
        let hit = if near_ok {
            near
        } else if far_ok {
            far
        } else {
            f32::INFINITY
        };
        out[i] = if discriminant < 0.0 { f32::INFINITY } else { hit };
    }
    out
}

/// The distance along each lane to the plane through `point` with normal `n` if it lies in `(0, t[i])`,
/// else `f32::INFINITY` (rays parallel to the plane miss): the first step of every flat shape. The flat
/// shapes then test the point at that distance, which on a missing lane is not finite and fails their
/// test, or else keeps the miss's infinity: so a miss needs no mask of its own.
#[inline(always)]
fn plane_distance(point: glam::Vec3, n: glam::Vec3, rays: &RayPacket, t: &Lanes) -> Lanes {
    let [ox, oy, oz] = &rays.origin;
    let [dx, dy, dz] = &rays.dir;
    let mut dist = [0.0; LANES];
    for i in 0..LANES {
        let denom = (dx[i] * n.x) + (dy[i] * n.y) + (dz[i] * n.z);
        let d = ((point.x - ox[i]) * n.x) + ((point.y - oy[i]) * n.y) + ((point.z - oz[i]) * n.z);
        let s = d / denom;
        dist[i] = if (denom != 0.0) & (s > 0.0) & (s < t[i]) { s } else { f32::INFINITY };
    }
    dist
}

/// [`Plane::intersect`], lane by lane (`f32::INFINITY` for a miss).
#[inline(always)]
pub fn intersect_plane(plane: &Plane, rays: &RayPacket, t: &Lanes) -> Lanes {
    plane_distance(plane.point, plane.normal, rays, t)
}

/// [`Quad::intersect`], lane by lane (`f32::INFINITY` for a miss).
#[inline(always)]
pub fn intersect_quad(quad: &Quad, rays: &RayPacket, t: &Lanes) -> Lanes {
    let (corner, eu, ev, w) = (quad.corner(), quad.edge_u(), quad.edge_v(), quad.coordinate_axis());
    let dist = plane_distance(corner, quad.normal(), rays, t);
    let [ox, oy, oz] = &rays.origin;
    let [dx, dy, dz] = &rays.dir;
    let mut out = [f32::INFINITY; LANES];
    for i in 0..LANES {
        let s = dist[i];
        let (qx, qy, qz) =
            ((ox[i] + s * dx[i]) - corner.x, (oy[i] + s * dy[i]) - corner.y, (oz[i] + s * dz[i]) - corner.z);
        // q × edge_v and edge_u × q, as glam's `cross` computes them.
        let (ax, ay, az) = (qy * ev.z - ev.y * qz, qz * ev.x - ev.z * qx, qx * ev.y - ev.x * qy);
        let (bx, by, bz) = (eu.y * qz - qy * eu.z, eu.z * qx - qz * eu.x, eu.x * qy - qx * eu.y);
        let a = (w.x * ax) + (w.y * ay) + (w.z * az);
        let b = (w.x * bx) + (w.y * by) + (w.z * bz);
        let inside = (0.0..=1.0).contains(&a) && (0.0..=1.0).contains(&b);
        out[i] = if inside { s } else { f32::INFINITY };
    }
    out
}

/// [`Disk::intersect`], lane by lane (`f32::INFINITY` for a miss).
#[inline(always)]
pub fn intersect_disk(disk: &Disk, rays: &RayPacket, t: &Lanes) -> Lanes {
    let c = disk.center;
    let r2 = disk.radius * disk.radius;
    let dist = plane_distance(c, disk.normal, rays, t);
    let [ox, oy, oz] = &rays.origin;
    let [dx, dy, dz] = &rays.dir;
    let mut out = [f32::INFINITY; LANES];
    for i in 0..LANES {
        let s = dist[i];
        let (qx, qy, qz) = ((ox[i] + s * dx[i]) - c.x, (oy[i] + s * dy[i]) - c.y, (oz[i] + s * dz[i]) - c.z);
        let inside = ((qx * qx) + (qy * qy) + (qz * qz)) <= r2;
        out[i] = if inside { s } else { f32::INFINITY };
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Shape;
    use crate::sampling::SampleStream;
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
    fn check(shape: Shape, packet: impl Fn(&RayPacket, &Lanes) -> Lanes, target: Vec3, spread: f32) {
        let rays = random_rays(7, target, spread);
        let mut hits = 0;
        for chunk in rays.chunks(LANES) {
            let mut p = RayPacket::default();
            let mut t = [0.0; LANES];
            for (i, (r, tm)) in chunk.iter().enumerate() {
                p.set(i, r);
                t[i] = *tm;
            }
            let got = packet(&p, &t);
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
