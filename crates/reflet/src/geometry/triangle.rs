//! A single triangle, and the watertight ray-triangle test every triangle and mesh uses.

use super::Ray;
use crate::real::Real;
use crate::simd::{F32s, LANES, Vec3s};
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
        let h = watertight([a[kx], a[ky], a[kz]], [b[kx], b[ky], b[kz]], [c[kx], c[ky], c[kz]], self.shear.to_array());
        // One branch for all the tests (non-short-circuit `&`), which incoherent rays cannot predict.
        if !h.hit(t_max) {
            return None;
        }
        let (b1, b2) = h.barycentric();
        Some(TriangleHit { t: h.t, barycentric: Vec2::new(b1, b2) })
    }

    /// The permutation of the axes (kx, ky, kz).
    #[inline(always)]
    pub fn axes(&self) -> [usize; 3] {
        self.k
    }
}

/// What the watertight test finds for one triangle and one ray per lane, at any width ([`watertight`]).
#[derive(Clone, Copy, Debug)]
pub struct Watertight<R: Real> {
    /// The lanes whose ray meets the triangle (edges and vertices included) at a positive distance,
    /// whatever its `t_max`.
    pub inside: R::Mask,
    /// The distance (meaningful where `inside`).
    pub t: R,
    v: R,
    w: R,
    inv_det: R,
}

impl<R: Real> Watertight<R> {
    /// The lanes that hit in `(0, t_max)`.
    #[inline(always)]
    pub fn hit(&self, t_max: R) -> R::Mask {
        self.inside & self.t.lt(t_max)
    }

    /// The barycentric weights `(b1, b2)` of vertices 1 and 2.
    #[inline(always)]
    pub fn barycentric(&self) -> (R, R) {
        (self.v * self.inv_det, self.w * self.inv_det)
    }
}

/// A [`Real`] the watertight test runs on: `f32` (one ray, one triangle), glam's `Vec4` (one ray, four
/// triangles) or [`F32s`] (a packet's rays, one triangle). What it adds is the recomputation in double
/// precision of the lanes whose edge function rounded to exactly zero.
pub trait TriangleReal: Real {
    /// `[u, v, w]` with every lane where one of them is zero recomputed in `f64` from the projected
    /// vertices `[ax, ay, bx, by, cx, cy]`.
    fn refine_edges(uvw: [Self; 3], xy: [Self; 6]) -> [Self; 3];
}

/// The edge function `px · qy − py · qx` in double precision, rounded once.
#[inline(always)]
fn edge_f64(px: f32, py: f32, qx: f32, qy: f32) -> f32 {
    (f64::from(px) * f64::from(qy) - f64::from(py) * f64::from(qx)) as f32
}

/// [`TriangleReal::refine_edges`] on the lanes of `zero` (a bit mask), as arrays.
#[inline(never)]
fn refine_lanes<const N: usize>(zero: u32, uvw: [[f32; N]; 3], xy: [[f32; N]; 6]) -> [[f32; N]; 3] {
    let [mut u, mut v, mut w] = uvw;
    let [ax, ay, bx, by, cx, cy] = xy;
    for i in 0..N {
        if zero & (1 << i) != 0 {
            u[i] = edge_f64(cx[i], cy[i], bx[i], by[i]);
            v[i] = edge_f64(ax[i], ay[i], cx[i], cy[i]);
            w[i] = edge_f64(bx[i], by[i], ax[i], ay[i]);
        }
    }
    [u, v, w]
}

impl TriangleReal for f32 {
    #[inline(always)]
    fn refine_edges([u, v, w]: [f32; 3], [ax, ay, bx, by, cx, cy]: [f32; 6]) -> [f32; 3] {
        if u == 0.0 || v == 0.0 || w == 0.0 {
            [edge_f64(cx, cy, bx, by), edge_f64(ax, ay, cx, cy), edge_f64(bx, by, ax, ay)]
        } else {
            [u, v, w]
        }
    }
}

impl TriangleReal for Vec4 {
    #[inline(always)]
    fn refine_edges(uvw: [Vec4; 3], xy: [Vec4; 6]) -> [Vec4; 3] {
        let [u, v, w] = uvw;
        let zero = (u.cmpeq(Vec4::ZERO) | v.cmpeq(Vec4::ZERO) | w.cmpeq(Vec4::ZERO)).bitmask();
        if zero == 0 {
            return uvw;
        }
        refine_lanes(zero, uvw.map(|x| x.to_array()), xy.map(|x| x.to_array())).map(Vec4::from_array)
    }
}

impl TriangleReal for F32s {
    #[inline(always)]
    fn refine_edges(uvw: [F32s; 3], xy: [F32s; 6]) -> [F32s; 3] {
        let [u, v, w] = uvw;
        let zero = (u.simd_eq(F32s::ZERO) | v.simd_eq(F32s::ZERO) | w.simd_eq(F32s::ZERO)).to_bitmask();
        if zero == 0 {
            return uvw;
        }
        refine_lanes(zero, uvw.map(F32s::to_array), xy.map(F32s::to_array)).map(F32s::new)
    }
}

/// The watertight test (Woop, Benthin & Wald 2013), written once for every width: `a`, `b`, `c` are the
/// triangle's vertices minus the ray's origin, along the ray's permuted axes `(kx, ky, kz)`, and
/// `shear` its `(sx, sy, sz)` ([`WatertightRay`]). IEEE single precision, no fused multiply-add, in one
/// order, so every instantiation gives each lane the scalar test's bits.
#[inline(always)]
pub fn watertight<R: TriangleReal>(a: [R; 3], b: [R; 3], c: [R; 3], shear: [R; 3]) -> Watertight<R> {
    let [sx, sy, sz] = shear;
    let (az, bz, cz) = (a[2], b[2], c[2]);
    let ax = a[0] - sx * az;
    let ay = a[1] - sy * az;
    let bx = b[0] - sx * bz;
    let by = b[1] - sy * bz;
    let cx = c[0] - sx * cz;
    let cy = c[1] - sy * cz;
    let uvw = [cx * by - cy * bx, ax * cy - ay * cx, bx * ay - by * ax];
    let [u, v, w] = R::refine_edges(uvw, [ax, ay, bx, by, cx, cy]);
    // The three edge functions share a sign, det ≠ 0, and t > 0.
    let zero = R::splat(0.0);
    let all_non_negative = u.ge(zero) & v.ge(zero) & w.ge(zero);
    let all_non_positive = u.le(zero) & v.le(zero) & w.le(zero);
    let det = u + v + w;
    let t_scaled = u * (sz * az) + v * (sz * bz) + w * (sz * cz);
    let inv_det = R::splat(1.0) / det;
    let t = t_scaled * inv_det;
    let inside = (all_non_negative | all_non_positive) & det.ne(zero) & t.gt(zero);
    Watertight { inside, t, v, w, inv_det }
}

/// A packet's rays prepared for the watertight test against one triangle at a time: each lane's
/// [`WatertightRay`], all of one axis permutation (a coherent packet's; [`WatertightRays::new`] refuses
/// others), origins and shears in lanes.
#[derive(Clone, Copy, Debug)]
pub struct WatertightRays {
    /// Origin along kx, ky, kz.
    origin: [F32s; 3],
    /// Shear x, y, z.
    shear: [F32s; 3],
    k: [usize; 3],
}

impl WatertightRays {
    /// The rays `origin + t · dir` of the lanes of `active` (a bit mask, not empty), if they share their
    /// axis permutation; the other lanes take the first active lane's ray.
    #[inline]
    pub fn new(origin: &Vec3s, dir: &Vec3s, active: u32) -> Option<Self> {
        let first = active.trailing_zeros() as usize;
        let one = |i: usize| WatertightRay::from_parts(origin.lane(i), dir.lane(i));
        let lead = one(first);
        let (mut o, mut s) = ([[0.0f32; LANES]; 3], [[0.0f32; LANES]; 3]);
        for i in 0..LANES {
            let r = if active & (1 << i) != 0 { one(i) } else { lead };
            if r.k != lead.k {
                return None;
            }
            let origin = r.origin.to_array();
            for axis in 0..3 {
                o[axis][i] = origin[r.k[axis]];
            }
            for (axis, value) in r.shear.to_array().into_iter().enumerate() {
                s[axis][i] = value;
            }
        }
        Some(WatertightRays { origin: o.map(F32s::new), shear: s.map(F32s::new), k: lead.k })
    }

    /// The test of every lane's ray against triangle `(p0, p1, p2)`.
    #[inline(always)]
    pub fn test(&self, [p0, p1, p2]: &[Vec3; 3]) -> Watertight<F32s> {
        let [kx, ky, kz] = self.k.map(|k| k.min(2));
        let [ox, oy, oz] = self.origin;
        let rel = |p: &Vec3| {
            let p = p.to_array();
            [F32s::splat(p[kx]) - ox, F32s::splat(p[ky]) - oy, F32s::splat(p[kz]) - oz]
        };
        watertight(rel(p0), rel(p1), rel(p2), self.shear)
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

    /// How many triangles the packet holds (its first lanes).
    #[inline(always)]
    pub fn len(&self) -> usize {
        let x = self.vertices[0][0];
        x.cmpeq(x).bitmask().trailing_ones() as usize
    }

    /// Whether the packet holds no triangle (never, for a packet [`TrianglePacket::new`] made).
    #[inline(always)]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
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
        let (mask, t, b1, b2) = self.test(packet, t_max);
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
        let (b1, b2) = (b1.to_array(), b2.to_array());
        Some((best, TriangleHit { t: t[best], barycentric: Vec2::new(b1[best], b2[best]) }))
    }

    /// Whether any of the packet's triangles lies along the ray in `(0, t_max)`.
    #[inline(always)]
    pub fn hits_any(&self, packet: &TrianglePacket, t_max: f32) -> bool {
        self.test(packet, t_max).0 != 0
    }

    /// The lanes hit (a bit mask) and each lane's t and barycentric weights.
    #[inline(always)]
    fn test(&self, packet: &TrianglePacket, t_max: f32) -> (u32, Vec4, Vec4, Vec4) {
        // `min(2)` lets the compiler drop the bounds checks.
        let [kx, ky, kz] = self.k.map(|k| k.min(2));
        let [ox, oy, oz] = self.origin;
        let rel = |p: &[Vec4; 3]| [p[kx] - ox, p[ky] - oy, p[kz] - oz];
        let [p0, p1, p2] = &packet.vertices;
        let h = watertight(rel(p0), rel(p1), rel(p2), self.shear);
        let (b1, b2) = h.barycentric();
        (h.hit(Vec4::splat(t_max)).bitmask(), h.t, b1, b2)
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

    /// The packet form (one triangle, a packet's rays) gives each lane the scalar test's bits, on
    /// random triangles and on a lattice (where edge functions are exactly zero).
    #[test]
    fn packets_of_rays_give_the_scalar_hits_bit_for_bit() {
        let mut stream = crate::sampling::SampleStream::for_pixel(0x51A7_0C0D, 0);
        let mut f = move || stream.next_1d();
        let (mut hits, mut packets) = (0usize, 0usize);
        for case in 0..20_000 {
            let lattice = case % 2 == 0;
            let mut p = |scale: f32| {
                let v = Vec3::new(f(), f(), f()) * 2.0 - 1.0;
                if lattice { (v * 2.0).round() } else { v * scale }
            };
            let triangle = [p(1.0), p(1.0), p(1.0)];
            let eye = p(3.0) + Vec3::new(0.0, 0.0, -6.0);
            let (mut origin, mut dir) = (Vec3s::default(), Vec3s::default());
            let mut rays = [WatertightRay::from_parts(eye, Vec3::Z); LANES];
            for (lane, ray) in rays.iter_mut().enumerate() {
                let o = if case % 3 == 0 { eye + p(0.1) } else { eye };
                let d = p(1.0) - o;
                origin.set_lane(lane, o);
                dir.set_lane(lane, d);
                *ray = WatertightRay::from_parts(o, d);
            }
            let active = if case % 5 == 0 { 0xF0F0 } else { 0xFFFF };
            let Some(packet) = WatertightRays::new(&origin, &dir, active) else { continue };
            packets += 1;
            let t_max = if case % 4 == 0 { 6.0 } else { f32::INFINITY };
            let h = packet.test(&triangle);
            let (hit, (b1, b2)) = (h.hit(F32s::splat(t_max)).to_bitmask(), h.barycentric());
            for (lane, ray) in rays.iter().enumerate().filter(|&(l, _)| active & (1 << l) != 0) {
                let [a, b, c] = triangle;
                let want = ray.intersect(a, b, c, t_max);
                let got =
                    (hit & (1 << lane) != 0).then(|| (h.t.as_array()[lane], b1.as_array()[lane], b2.as_array()[lane]));
                let want_bits = want.map(|w| (w.t.to_bits(), w.barycentric.x.to_bits(), w.barycentric.y.to_bits()));
                let got_bits = got.map(|(t, x, y)| (t.to_bits(), x.to_bits(), y.to_bits()));
                assert_eq!(got_bits, want_bits, "case {case} lane {lane}");
                hits += usize::from(want.is_some());
            }
        }
        assert!(packets > 10_000 && hits > 10_000, "{packets} packets, {hits} hits");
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
