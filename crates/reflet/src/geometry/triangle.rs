//! A single triangle, and the watertight ray-triangle test every triangle and mesh uses.

use super::Ray;
use glam::{Vec2, Vec3, Vec4};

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
        // The dominant axis kz (x on ties, then y), kx and ky the next two in cyclic order, swapped
        // for a negative direction. Without branches and with array indices: random directions
        // would mispredict a branch per choice.
        let a = dir.abs();
        let x_max = (a.x >= a.y) & (a.x >= a.z);
        let y_max = a.y >= a.z;
        let kz = usize::from(!x_max) * (1 + usize::from(!y_max));
        let d = dir.to_array();
        let (next, after) = ([1, 2, 0][kz], [2, 0, 1][kz]);
        let negative = d[kz] < 0.0;
        let (kx, ky) = if negative { (after, next) } else { (next, after) };
        let sz = 1.0 / d[kz];
        WatertightRay { origin, k: [kx, ky, kz], shear: Vec3::new(d[kx] * sz, d[ky] * sz, sz) }
    }

    /// This ray for testing four triangles at once.
    #[inline]
    pub fn packet(&self) -> PacketRay {
        let [kx, ky, kz] = self.k;
        let o = self.origin.to_array();
        PacketRay {
            origin: [Vec4::splat(o[kx]), Vec4::splat(o[ky]), Vec4::splat(o[kz])],
            shear: [Vec4::splat(self.shear.x), Vec4::splat(self.shear.y), Vec4::splat(self.shear.z)],
            k: self.k,
        }
    }

    /// The hit with triangle `(p0, p1, p2)` in `(0, t_max)`, from either side; edges and vertices
    /// count as inside. Degenerate (zero-area) triangles are never hit.
    #[inline(always)]
    pub fn intersect(&self, p0: Vec3, p1: Vec3, p2: Vec3, t_max: f32) -> Option<TriangleHit> {
        let [kx, ky, kz] = self.k.map(|k| k.min(2));
        let (a, b, c) = ((p0 - self.origin).to_array(), (p1 - self.origin).to_array(), (p2 - self.origin).to_array());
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

/// Up to four triangles side by side for [`PacketRay::intersect`]: `vertices[k][axis]` holds the
/// coordinate along `axis` of vertex `k` of each lane's triangle. Lanes without a triangle hold NaN
/// vertices, which fail every comparison and so are never hit.
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
pub struct TrianglePacket {
    vertices: [[Vec4; 3]; 3],
}

impl TrianglePacket {
    /// Lanes per packet.
    pub const LANES: usize = 4;

    /// The packet of `triangles` (1 … 4 of them), in lane order.
    pub fn new(triangles: &[[Vec3; 3]]) -> Self {
        assert!((1..=Self::LANES).contains(&triangles.len()), "a packet holds 1 to 4 triangles");
        let mut vertices = [[Vec4::NAN; 3]; 3];
        for (lane, tri) in triangles.iter().enumerate() {
            for (k, p) in tri.iter().enumerate() {
                for axis in 0..3 {
                    vertices[k][axis][lane] = p[axis];
                }
            }
        }
        TrianglePacket { vertices }
    }

    /// The triangle in `lane` (NaN vertices for an empty lane).
    pub fn lane(&self, lane: usize) -> [Vec3; 3] {
        self.vertices.map(|[x, y, z]| Vec3::new(x[lane], y[lane], z[lane]))
    }
}

/// A [`WatertightRay`] with its origin and shear splatted across four lanes, for testing a
/// [`TrianglePacket`] at once. Every lane computes exactly the operations of
/// [`WatertightRay::intersect`] in the same order (IEEE single precision, no fused multiply-add), and
/// a lane whose edge function is exactly zero is recomputed in double precision the same way, so a
/// packet gives bit for bit the hits of the scalar test.
#[derive(Clone, Copy, Debug)]
pub struct PacketRay {
    /// Origin along kx, ky, kz.
    origin: [Vec4; 3],
    /// Shear x, y, z.
    shear: [Vec4; 3],
    k: [usize; 3],
}

impl PacketRay {
    /// The nearest hit among the packet's triangles in `(0, t_max)`: the lane and the hit, as the
    /// scalar test of each lane in lane order would give it (the lowest lane among equal distances).
    #[inline(always)]
    pub fn intersect(&self, packet: &TrianglePacket, t_max: f32) -> Option<(usize, TriangleHit)> {
        let (mask, t, v, w, inv_det) = self.test(packet, t_max);
        if mask == 0 {
            return None;
        }
        let t = t.to_array();
        let mut best = mask.trailing_zeros() as usize;
        let mut rest = mask & (mask - 1);
        while rest != 0 {
            let i = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            if t[i] < t[best] {
                best = i;
            }
        }
        let (v, w, inv_det) = (v.to_array(), w.to_array(), inv_det.to_array());
        Some((
            best,
            TriangleHit { t: t[best], barycentric: Vec2::new(v[best] * inv_det[best], w[best] * inv_det[best]) },
        ))
    }

    /// Whether any of the packet's triangles lies along the ray in `(0, t_max)`.
    #[inline(always)]
    pub fn hits_any(&self, packet: &TrianglePacket, t_max: f32) -> bool {
        self.test(packet, t_max).0 != 0
    }

    /// The lanes hit (a bit mask) and each lane's t, v, w and 1 / det.
    #[inline(always)]
    fn test(&self, packet: &TrianglePacket, t_max: f32) -> (u32, Vec4, Vec4, Vec4, Vec4) {
        // `min(2)` lets the compiler drop the bounds checks.
        let [kx, ky, kz] = self.k.map(|k| k.min(2));
        let [p0, p1, p2] = &packet.vertices;
        let [ox, oy, oz] = self.origin;
        let [sx, sy, sz] = self.shear;
        let (az, bz, cz) = (p0[kz] - oz, p1[kz] - oz, p2[kz] - oz);
        let ax = (p0[kx] - ox) - sx * az;
        let ay = (p0[ky] - oy) - sy * az;
        let bx = (p1[kx] - ox) - sx * bz;
        let by = (p1[ky] - oy) - sy * bz;
        let cx = (p2[kx] - ox) - sx * cz;
        let cy = (p2[ky] - oy) - sy * cz;
        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        let zero = (u.cmpeq(Vec4::ZERO) | v.cmpeq(Vec4::ZERO) | w.cmpeq(Vec4::ZERO)).bitmask();
        if zero != 0 {
            let e = |px: f32, py: f32, qx: f32, qy: f32| {
                (f64::from(px) * f64::from(qy) - f64::from(py) * f64::from(qx)) as f32
            };
            let [ax, ay, bx, by, cx, cy] = [ax, ay, bx, by, cx, cy].map(|x| x.to_array());
            let (mut ua, mut va, mut wa) = (u.to_array(), v.to_array(), w.to_array());
            for i in 0..4 {
                if zero & (1 << i) != 0 {
                    ua[i] = e(cx[i], cy[i], bx[i], by[i]);
                    va[i] = e(ax[i], ay[i], cx[i], cy[i]);
                    wa[i] = e(bx[i], by[i], ax[i], ay[i]);
                }
            }
            (u, v, w) = (Vec4::from_array(ua), Vec4::from_array(va), Vec4::from_array(wa));
        }
        let all_non_negative = u.cmpge(Vec4::ZERO) & v.cmpge(Vec4::ZERO) & w.cmpge(Vec4::ZERO);
        let all_non_positive = u.cmple(Vec4::ZERO) & v.cmple(Vec4::ZERO) & w.cmple(Vec4::ZERO);
        let det = u + v + w;
        let t_scaled = u * (sz * az) + v * (sz * bz) + w * (sz * cz);
        let inv_det = Vec4::ONE / det;
        let t = t_scaled * inv_det;
        let valid = (all_non_negative | all_non_positive)
            & det.cmpne(Vec4::ZERO)
            & t.cmpgt(Vec4::ZERO)
            & t.cmplt(Vec4::splat(t_max));
        (valid.bitmask(), t, v, w, inv_det)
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

    /// The nearest hit of the scalar test over the lanes in order, as `(lane, hit)`.
    fn scalar_nearest(w: &WatertightRay, tris: &[[Vec3; 3]], t_max: f32) -> Option<(usize, TriangleHit)> {
        let mut best = None;
        let mut t_max = t_max;
        for (lane, [a, b, c]) in tris.iter().enumerate() {
            if let Some(h) = w.intersect(*a, *b, *c, t_max) {
                t_max = h.t;
                best = Some((lane, h));
            }
        }
        best
    }

    fn bits(h: Option<(usize, TriangleHit)>) -> Option<(usize, u32, u32, u32)> {
        h.map(|(l, h)| (l, h.t.to_bits(), h.barycentric.x.to_bits(), h.barycentric.y.to_bits()))
    }

    #[test]
    fn packets_give_the_scalar_hits_bit_for_bit() {
        let mut stream = crate::sampling::SampleStream::for_pixel(0x9E37_79B9_7F4A_7C15, 0);
        let mut f = move || stream.next_1d();
        // Integer coordinates on a small lattice make exactly zero edge functions (rays through
        // vertices and along edges, axis-aligned and degenerate triangles) common; the rest are
        // random.
        let mut checked = [0usize; 3];
        for case in 0..200_000 {
            let lattice = case % 2 == 0;
            let mut p = |scale: f32| {
                let v = Vec3::new(f(), f(), f()) * 2.0 - 1.0;
                if lattice { (v * 2.0).round() } else { v * scale }
            };
            let n = 1 + case % 4;
            let tris: Vec<[Vec3; 3]> = (0..n).map(|_| [p(1.0), p(1.0), p(1.0)]).collect();
            let origin = p(3.0);
            let target = p(1.0);
            let dir = if lattice || case % 3 == 0 { target - origin } else { Vec3::new(f(), f(), f()) - 0.5 };
            if dir == Vec3::ZERO {
                continue;
            }
            let t_max = if case % 5 == 0 { 0.5 + 2.0 * f() } else { f32::INFINITY };
            let w = WatertightRay::from_parts(origin, dir);
            let packet = TrianglePacket::new(&tris);
            let expected = scalar_nearest(&w, &tris, t_max);
            let got = w.packet().intersect(&packet, t_max);
            assert_eq!(bits(got), bits(expected), "case {case}: {tris:?} {origin} {dir} {t_max}");
            assert_eq!(w.packet().hits_any(&packet, t_max), expected.is_some(), "case {case}");
            checked[usize::from(expected.is_some()) + usize::from(lattice) * usize::from(expected.is_some())] += 1;
        }
        // Misses, hits, and hits on the lattice (where the double-precision path runs) all happened.
        assert!(checked.iter().all(|&c| c > 5_000), "{checked:?}");
    }

    #[test]
    fn the_double_precision_path_of_a_packet_matches_the_scalar_one() {
        // A ray straight through the shared vertex (0, 0, 2) of triangles in every lane: edge
        // functions are exactly zero.
        let tris = [
            [Vec3::new(0.0, 0.0, 2.0), Vec3::new(1.0, 0.0, 2.0), Vec3::new(0.0, 1.0, 2.0)],
            [Vec3::new(0.0, 0.0, 2.0), Vec3::new(0.0, 1.0, 2.0), Vec3::new(-1.0, 0.0, 2.0)],
            [Vec3::new(0.0, 0.0, 2.0), Vec3::new(-1.0, 0.0, 2.0), Vec3::new(0.0, -1.0, 2.0)],
        ];
        for dir in [Vec3::Z, Vec3::new(1e-7, 0.0, 1.0), Vec3::new(0.0, -3e-8, 1.0)] {
            let w = WatertightRay::from_parts(Vec3::ZERO, dir);
            let expected = scalar_nearest(&w, &tris, f32::INFINITY);
            assert!(expected.is_some());
            assert_eq!(bits(w.packet().intersect(&TrianglePacket::new(&tris), f32::INFINITY)), bits(expected));
        }
        // An empty lane is never hit, even by a ray through NaN-free space everywhere.
        let one = TrianglePacket::new(&tris[..1]);
        let w = WatertightRay::from_parts(Vec3::new(-0.5, -0.5, 0.0), Vec3::Z);
        assert!(w.packet().intersect(&one, f32::INFINITY).is_none());
    }
}
