//! Vectors, orthonormal frames and the warps that turn uniform numbers into directions.

use crate::simd::{F32s, U32s, Vec3s, select, select_u32};
pub use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// An orthonormal basis `(s, t, n)`; `n` is the shading normal and becomes `z` in local coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// First tangent.
    pub s: Vec3,
    /// Second tangent, `n × s`.
    pub t: Vec3,
    /// Normal.
    pub n: Vec3,
}

impl Frame {
    /// A frame around the unit vector `n`, continuous everywhere but on a measure-zero seam.
    ///
    /// Duff, Burgess, Christensen, Hery, Kensler, Liani, Villemin 2017, "Building an Orthonormal Basis,
    /// Revisited", JCGT 6(1).
    pub fn from_normal(n: Vec3) -> Self {
        let sign = 1.0f32.copysign(n.z);
        let a = -1.0 / (sign + n.z);
        let b = n.x * n.y * a;
        let s = Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
        let t = Vec3::new(b, sign + n.y * n.y * a, -n.y);
        Frame { s, t, n }
    }

    /// A frame with normal `n` and first tangent along the projection of `tangent` (need not be unit).
    pub fn from_normal_tangent(n: Vec3, tangent: Vec3) -> Self {
        let s = (tangent - n * n.dot(tangent)).normalize();
        Frame { s, t: n.cross(s), n }
    }

    /// World → local: `z` along the normal.
    #[inline]
    pub fn to_local(&self, v: Vec3) -> Vec3 {
        Vec3::new(v.dot(self.s), v.dot(self.t), v.dot(self.n))
    }

    /// Local → world.
    #[inline]
    pub fn to_world(&self, v: Vec3) -> Vec3 {
        self.s * v.x + self.t * v.y + self.n * v.z
    }
}

/// [`Frame`]s lane-wise, for the lane kernels.
#[derive(Clone, Copy, Debug)]
pub struct Frames {
    /// First tangents.
    pub s: Vec3s,
    /// Second tangents.
    pub t: Vec3s,
    /// Normals.
    pub n: Vec3s,
}

impl Frames {
    /// [`Frame::from_normal`] lane by lane, the same values bit for bit.
    #[inline(always)]
    pub fn from_normal(n: Vec3s) -> Self {
        let sign = n.z.signum_of_bits();
        let a = F32s::splat(-1.0) / (sign + n.z);
        let b = n.x * n.y * a;
        let s = Vec3s { x: F32s::ONE + sign * n.x * n.x * a, y: sign * b, z: -sign * n.x };
        let t = Vec3s { x: b, y: sign + n.y * n.y * a, z: -n.y };
        Frames { s, t, n }
    }

    /// [`Frame::to_local`] lane by lane.
    #[inline(always)]
    pub fn to_local(&self, v: Vec3s) -> Vec3s {
        Vec3s { x: v.dot(self.s), y: v.dot(self.t), z: v.dot(self.n) }
    }

    /// [`Frame::to_world`] lane by lane.
    #[inline(always)]
    pub fn to_world(&self, v: Vec3s) -> Vec3s {
        self.s * v.x + self.t * v.y + self.n * v.z
    }
}

/// Mirror reflection of `w` about the unit normal `n` (both pointing away from the surface).
#[inline]
pub fn reflect(w: Vec3, n: Vec3) -> Vec3 {
    2.0 * w.dot(n) * n - w
}

/// Concentric map of the unit square onto the unit disk (Shirley & Chiu 1997, "A Low Distortion Map
/// Between Disk and Square").
///
/// The angle is π/4 · (y / x) in the two octant pairs around the x axis and π/2 − π/4 · (x / y) in the
/// others; the second pair takes the cosine and sine of π/4 · (x / y) swapped, so that both need them
/// only on [−π/4, π/4], where [`cos_sin_quarter`] is a short polynomial.
pub fn square_to_concentric_disk(u: Vec2) -> Vec2 {
    let p = 2.0 * u - Vec2::ONE;
    if p.x == 0.0 && p.y == 0.0 {
        return Vec2::ZERO;
    }
    if p.x.abs() > p.y.abs() {
        let (cos, sin) = cos_sin_quarter(FRAC_PI_4 * (p.y / p.x));
        p.x * Vec2::new(cos, sin)
    } else {
        let (cos, sin) = cos_sin_quarter(FRAC_PI_4 * (p.x / p.y));
        p.y * Vec2::new(sin, cos)
    }
}

/// cos φ and sin φ for φ ∈ [−π/4, π/4]: their Taylor polynomials to φ⁸ and φ⁹ (the first terms left
/// out are below 2.5 · 10⁻⁸ there, under half an ulp of the results), in Horner form. Plain multiplies
/// and adds, no fused ones, so that [`cos_sin_quarters`] gives the same bits lane by lane.
#[inline(always)]
fn cos_sin_quarter(phi: f32) -> (f32, f32) {
    let p2 = phi * phi;
    let cos = 1.0 + p2 * (-1.0 / 2.0 + p2 * (1.0 / 24.0 + p2 * (-1.0 / 720.0 + p2 * (1.0 / 40320.0))));
    let sin = phi * (1.0 + p2 * (-1.0 / 6.0 + p2 * (1.0 / 120.0 + p2 * (-1.0 / 5040.0 + p2 * (1.0 / 362_880.0)))));
    (cos, sin)
}

/// cos 2πu and sin 2πu for u ∈ [0, 1]: 2πu is k quarter turns (k the nearest integer to 4u) and an
/// angle ψ ∈ [−π/4, π/4], whose cosine and sine [`cos_sin_quarter`] gives and the quarter turns swap
/// and negate exactly.
#[inline(always)]
pub fn cos_sin_turn(u: f32) -> (f32, f32) {
    let k = (4.0 * u + 0.5).trunc();
    let (c, s) = cos_sin_quarter((4.0 * u - k) * FRAC_PI_2);
    match k as u32 % 4 {
        0 => (c, s),
        1 => (-s, c),
        2 => (-c, -s),
        _ => (s, -c),
    }
}

/// [`cos_sin_turn`] lane by lane, the same values bit for bit.
#[inline(always)]
pub fn cos_sin_turns(u: F32s) -> (F32s, F32s) {
    let k = (F32s::splat(4.0) * u + 0.5).trunc();
    let (c, s) = cos_sin_quarters((F32s::splat(4.0) * u - k) * FRAC_PI_2);
    let (k1, k2, k3) = (k.simd_eq(F32s::splat(1.0)), k.simd_eq(F32s::splat(2.0)), k.simd_eq(F32s::splat(3.0)));
    let cos = select(k1, -s, select(k2, -c, select(k3, s, c)));
    let sin = select(k1, c, select(k2, -s, select(k3, -c, s)));
    (cos, sin)
}

/// [`cos_sin_quarter`] lane by lane.
#[inline(always)]
fn cos_sin_quarters(phi: F32s) -> (F32s, F32s) {
    let c = F32s::splat;
    let p2 = phi * phi;
    let cos = c(1.0) + p2 * (c(-1.0 / 2.0) + p2 * (c(1.0 / 24.0) + p2 * (c(-1.0 / 720.0) + p2 * c(1.0 / 40320.0))));
    let sin = phi
        * (c(1.0) + p2 * (c(-1.0 / 6.0) + p2 * (c(1.0 / 120.0) + p2 * (c(-1.0 / 5040.0) + p2 * c(1.0 / 362_880.0)))));
    (cos, sin)
}

/// Cosine-weighted direction on the upper hemisphere (Malley's method); pdf = cos θ / π.
pub fn square_to_cosine_hemisphere(u: Vec2) -> Vec3 {
    let d = square_to_concentric_disk(u);
    let z = (1.0 - d.length_squared()).max(0.0).sqrt();
    Vec3::new(d.x, d.y, z)
}

/// [`square_to_cosine_hemisphere`] lane by lane, the same values bit for bit.
#[inline(always)]
pub fn square_to_cosine_hemispheres(ux: F32s, uy: F32s) -> Vec3s {
    // square_to_concentric_disk's steps, both octant pairs computed and one selected.
    let px = F32s::splat(2.0) * ux - 1.0;
    let py = F32s::splat(2.0) * uy - 1.0;
    let x_major = px.abs().simd_gt(py.abs());
    let (r, phi) = (select(x_major, px, py), F32s::splat(FRAC_PI_4) * select(x_major, py / px, px / py));
    let (cos, sin) = cos_sin_quarters(phi);
    let centre = px.simd_eq(F32s::ZERO) & py.simd_eq(F32s::ZERO);
    let dx = select(centre, F32s::ZERO, r * select(x_major, cos, sin));
    let dy = select(centre, F32s::ZERO, r * select(x_major, sin, cos));
    let z = (F32s::ONE - (dx * dx + dy * dy)).max(F32s::ZERO).sqrt();
    Vec3s { x: dx, y: dy, z }
}

/// Density of [`square_to_cosine_hemisphere`] in solid angle.
#[inline]
pub fn cosine_hemisphere_pdf(cos_theta: f32) -> f32 {
    cos_theta.max(0.0) / PI
}

/// Uniform direction on the unit sphere; pdf = 1 / (4π).
pub fn square_to_uniform_sphere(u: Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// The hit point nudged off the surface along the geometric normal, by a few ULPs of its magnitude, so
/// that a ray leaving it does not hit the surface again, yet contact points do not leak light.
///
/// Wächter & Binder 2019, "A Fast and Robust Method for Avoiding Self-Intersection", Ray Tracing Gems,
/// chapter 6. `n` must point to the side the new ray leaves on.
#[inline(always)]
pub fn offset_ray_origin(p: Vec3, n: Vec3) -> Vec3 {
    Vec3::new(nudge(p.x, n.x), nudge(p.y, n.y), nudge(p.z, n.z))
}

/// One coordinate of [`offset_ray_origin`]: both candidates computed and one selected, without a branch,
/// so that lane loops over it vectorise.
#[inline(always)]
fn nudge(p: f32, n: f32) -> f32 {
    const ORIGIN: f32 = 1.0 / 32.0;
    const FLOAT_SCALE: f32 = 1.0 / 65536.0;
    const INT_SCALE: f32 = 256.0;
    let of_i = small_float_to_int(INT_SCALE * n);
    let bits = p.to_bits() as i32;
    let moved = f32::from_bits((if p < 0.0 { bits.wrapping_sub(of_i) } else { bits.wrapping_add(of_i) }) as u32);
    if p.abs() < ORIGIN { p + FLOAT_SCALE * n } else { moved }
}

/// [`offset_ray_origin`] for a packet's points, the same values bit for bit.
#[inline(always)]
pub fn offset_ray_origins(p: Vec3s, n: Vec3s) -> Vec3s {
    Vec3s { x: nudge_lanes(p.x, n.x), y: nudge_lanes(p.y, n.y), z: nudge_lanes(p.z, n.z) }
}

/// [`nudge`] lane-wise.
#[inline(always)]
fn nudge_lanes(p: F32s, n: F32s) -> F32s {
    const ORIGIN: f32 = 1.0 / 32.0;
    const FLOAT_SCALE: f32 = 1.0 / 65536.0;
    const INT_SCALE: f32 = 256.0;
    const LIMIT: f32 = (1 << 22) as f32;
    const MAGIC: f32 = (3 << 22) as f32;
    // small_float_to_int(INT_SCALE · n), as integer bits.
    let t = (n * INT_SCALE).trunc();
    let t = select(t.abs().simd_le(F32s::splat(LIMIT)), t, F32s::ZERO);
    let of_i = (t + MAGIC).to_bits() - U32s::splat(MAGIC.to_bits());
    let bits = p.to_bits();
    let moved = F32s::from_bits(select_u32(p.simd_lt(F32s::ZERO), bits - of_i, bits + of_i));
    select(p.abs().simd_lt(F32s::splat(ORIGIN)), p + n * FLOAT_SCALE, moved)
}

/// `x as i32` (rounded toward zero, NaN to 0) for |x| ≤ 2²², and 0 beyond (where `as` saturates): exact
/// float arithmetic and a select, which vectorise, where LLVM does a saturating `as` one lane at a time.
/// [`nudge`]'s argument is 256 times a unit normal's coordinate, within ±256.
#[inline(always)]
fn small_float_to_int(x: f32) -> i32 {
    const LIMIT: f32 = (1 << 22) as f32;
    // 1.5 · 2²³: adding it to an integer of magnitude ≤ 2²² leaves that integer in the low mantissa bits.
    const MAGIC: f32 = (3 << 22) as f32;
    let t = x.trunc();
    let t = if t.abs() <= LIMIT { t } else { 0.0 };
    ((t + MAGIC).to_bits() as i32).wrapping_sub(MAGIC.to_bits() as i32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::SampleStream;
    use crate::simd::LANES;

    #[test]
    fn quarter_cosines_and_sines_are_within_an_ulp_of_double_precision() {
        let (mut worst_cos, mut worst_sin) = (0.0f64, 0.0f64);
        for k in -100_000..=100_000 {
            let phi = FRAC_PI_4 * k as f32 / 100_000.0;
            let (c, s) = cos_sin_quarter(phi);
            let x = f64::from(phi);
            worst_cos = worst_cos.max((f64::from(c) - x.cos()).abs());
            worst_sin = worst_sin.max((f64::from(s) - x.sin()).abs());
        }
        // An ulp of numbers in [0.5, 1) is 6e-8.
        assert!(worst_cos < 9e-8 && worst_sin < 9e-8, "cos {worst_cos:e}, sin {worst_sin:e}");
    }

    #[test]
    fn turns_are_within_an_ulp_of_double_precision_and_lanes_equal_them() {
        let n = 400_000;
        let mut worst = 0.0f64;
        for i in 0..=n {
            let u = i as f32 / n as f32;
            let (c, s) = cos_sin_turn(u);
            let x = std::f64::consts::TAU * f64::from(u);
            worst = worst.max((f64::from(c) - x.cos()).abs()).max((f64::from(s) - x.sin()).abs());
        }
        assert!(worst < 1.5e-7, "{worst:e}");
        let mut rng = SampleStream::new(3, 0, 0);
        for round in 0..1000 {
            let u: [f32; LANES] = std::array::from_fn(|i| match (round, i) {
                (0, i) => i as f32 / 15.0,
                _ => rng.next_1d(),
            });
            let (c, s) = cos_sin_turns(F32s::new(u));
            for (i, &u) in u.iter().enumerate() {
                let want = cos_sin_turn(u);
                assert_eq!(
                    (c.as_array()[i].to_bits(), s.as_array()[i].to_bits()),
                    (want.0.to_bits(), want.1.to_bits()),
                    "{u}"
                );
            }
        }
    }

    #[test]
    fn concentric_map_matches_its_trigonometric_form() {
        let mut s = SampleStream::new(5, 0, 0);
        for _ in 0..100_000 {
            let u = s.next_2d();
            let p = 2.0 * u.as_dvec2() - glam::DVec2::ONE;
            let (r, theta) = if p.x.abs() > p.y.abs() {
                (p.x, std::f64::consts::FRAC_PI_4 * (p.y / p.x))
            } else {
                (p.y, std::f64::consts::FRAC_PI_2 - std::f64::consts::FRAC_PI_4 * (p.x / p.y))
            };
            let want = r * glam::DVec2::new(theta.cos(), theta.sin());
            let got = square_to_concentric_disk(u).as_dvec2();
            assert!((got - want).length() < 3e-7, "{u}: {got} vs {want}");
        }
    }

    #[test]
    fn cosine_hemisphere_lanes_equal_the_scalar_map_bit_for_bit() {
        let mut s = SampleStream::new(9, 0, 0);
        for round in 0..2000 {
            let u: [Vec2; LANES] = std::array::from_fn(|i| match (round, i) {
                // The centre, the diagonals and the edges.
                (0, 0) => Vec2::splat(0.5),
                (0, 1) => Vec2::new(0.75, 0.75),
                (0, 2) => Vec2::new(0.25, 0.75),
                (0, 3) => Vec2::new(0.0, 0.5),
                (0, 4) => Vec2::new(0.5, 0.0),
                _ => s.next_2d(),
            });
            let got = square_to_cosine_hemispheres(F32s::new(u.map(|u| u.x)), F32s::new(u.map(|u| u.y)));
            for (i, u) in u.iter().enumerate() {
                let want = square_to_cosine_hemisphere(*u);
                assert_eq!(got.lane(i).to_array().map(f32::to_bits), want.to_array().map(f32::to_bits), "{u}");
            }
        }
    }
    use approx::assert_abs_diff_eq;

    #[test]
    fn small_floats_convert_as_as_does() {
        let mut s = crate::sampling::SampleStream::new(3, 0, 0);
        let specials = [0.0, -0.0, 0.5, -0.5, 0.999_999_9, -1.0, 255.9, -256.0, 4_194_304.0, -4_194_303.5, f32::NAN];
        let random = (0..10_000).map(|_| (s.next_1d() - 0.5) * 600.0);
        for x in specials.into_iter().chain(random) {
            assert_eq!(small_float_to_int(x), x as i32, "{x}");
        }
        assert_eq!(small_float_to_int(1e9), 0);
    }

    #[test]
    fn frames_are_orthonormal_and_invert() {
        for n in [
            Vec3::Z,
            -Vec3::Z,
            Vec3::X,
            Vec3::new(0.3, -0.5, 0.81).normalize(),
            Vec3::new(0.0, -1e-7, -1.0).normalize(),
        ] {
            let f = Frame::from_normal(n);
            assert_abs_diff_eq!(f.s.length(), 1.0, epsilon = 1e-5);
            assert_abs_diff_eq!(f.t.length(), 1.0, epsilon = 1e-5);
            assert_abs_diff_eq!(f.s.dot(f.t), 0.0, epsilon = 1e-5);
            assert_abs_diff_eq!(f.s.dot(f.n), 0.0, epsilon = 1e-5);
            assert_abs_diff_eq!(f.s.cross(f.t).dot(f.n), 1.0, epsilon = 1e-5);
            let v = Vec3::new(0.2, 0.7, -0.4);
            assert!((f.to_world(f.to_local(v)) - v).length() < 1e-5);
            assert_abs_diff_eq!(f.to_local(n).z, 1.0, epsilon = 1e-5);
        }
    }

    #[test]
    fn reflect_mirrors_about_normal() {
        let w = Vec3::new(0.6, 0.0, 0.8);
        assert!((reflect(w, Vec3::Z) - Vec3::new(-0.6, 0.0, 0.8)).length() < 1e-6);
    }

    #[test]
    fn warps_land_where_they_should() {
        for i in 0..64 {
            let u = Vec2::new((i % 8) as f32 / 7.0, (i / 8) as f32 / 7.0);
            assert!(square_to_concentric_disk(u).length() <= 1.0 + 1e-6);
            let w = square_to_cosine_hemisphere(u);
            assert_abs_diff_eq!(w.length(), 1.0, epsilon = 1e-5);
            assert!(w.z >= 0.0);
            assert_abs_diff_eq!(square_to_uniform_sphere(u).length(), 1.0, epsilon = 1e-5);
        }
    }

    #[test]
    fn offset_moves_to_the_normal_side() {
        for p in [Vec3::new(0.0, -2.0, 10.0), Vec3::new(1e-3, 0.0, 0.0), Vec3::new(-1e4, 3.0, 5.0)] {
            let n = Vec3::new(0.0, 1.0, 0.0);
            let q = offset_ray_origin(p, n);
            assert!(q.y > p.y, "{p} -> {q}");
            assert!((q - p).length() < 1e-2 * (1.0 + p.abs().max_element()));
        }
    }
}
