//! Vectors, orthonormal frames and the warps that turn uniform numbers into directions, each written once
//! for one lane and for a packet's lanes ([`crate::real`]).

use crate::real::{Real, Vector};
pub use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// An orthonormal basis `(s, t, n)`; `n` is the shading normal and becomes `z` in local coordinates.
/// `Frame<Vec3s>` holds a packet's frames, lane by lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame<V = Vec3> {
    /// First tangent.
    pub s: V,
    /// Second tangent, `n × s`.
    pub t: V,
    /// Normal.
    pub n: V,
}

impl<V: Vector> Frame<V> {
    /// A frame around the unit vector `n`, continuous everywhere but on a measure-zero seam.
    ///
    /// Duff, Burgess, Christensen, Hery, Kensler, Liani, Villemin 2017, "Building an Orthonormal Basis,
    /// Revisited", JCGT 6(1).
    #[inline(always)]
    pub fn from_normal(n: V) -> Self {
        let one = V::R::splat(1.0);
        let (x, y, z) = (n.x(), n.y(), n.z());
        let sign = one.copysign(z);
        let a = V::R::splat(-1.0) / (sign + z);
        let b = x * y * a;
        let s = V::new(one + sign * x * x * a, sign * b, -sign * x);
        let t = V::new(b, sign + y * y * a, -y);
        Frame { s, t, n }
    }

    /// A frame with normal `n` and first tangent along the projection of `tangent` (need not be unit).
    pub fn from_normal_tangent(n: V, tangent: V) -> Self {
        let s = (tangent - n * n.dot(tangent)).normalize();
        Frame { s, t: n.cross(s), n }
    }

    /// World → local: `z` along the normal.
    #[inline(always)]
    pub fn to_local(&self, v: V) -> V {
        V::new(v.dot(self.s), v.dot(self.t), v.dot(self.n))
    }

    /// Local → world.
    #[inline(always)]
    pub fn to_world(&self, v: V) -> V {
        self.s * v.x() + self.t * v.y() + self.n * v.z()
    }
}

/// `n` turned to the side of `w`: `n` if `n · w ≥ 0`, else `−n`. The one rule by which two-sided
/// surfaces face the viewer and new rays' origins are offset to the side they leave on.
#[inline(always)]
pub fn face_toward<V: Vector>(n: V, w: V) -> V {
    face_toward_both(n, n, w).0
}

/// The geometric normal `ng` and the shading normal `ns` turned together to the side of `w` by
/// [`face_toward`]'s rule on `ng`, so the shading normal stays on the geometric normal's side.
#[inline(always)]
pub fn face_toward_both<V: Vector>(ng: V, ns: V, w: V) -> (V, V) {
    let keep = ng.dot(w).ge(V::R::splat(0.0));
    (V::select(keep, ng, -ng), V::select(keep, ns, -ns))
}

/// Mirror reflection of `w` about the unit normal `n` (both pointing away from the surface).
#[inline]
pub fn reflect(w: Vec3, n: Vec3) -> Vec3 {
    2.0 * w.dot(n) * n - w
}

/// Concentric map of the unit square onto the unit disk (Shirley & Chiu 1997, "A Low Distortion Map
/// Between Disk and Square").
pub fn square_to_concentric_disk(u: Vec2) -> Vec2 {
    let (x, y) = concentric_disk(u.x, u.y);
    Vec2::new(x, y)
}

/// [`square_to_concentric_disk`] of `(ux, uy)`, at either width.
///
/// The angle is π/4 · (y / x) in the two octant pairs around the x axis and π/2 − π/4 · (x / y) in the
/// others; the second pair takes the cosine and sine of π/4 · (x / y) swapped, so that both need them
/// only on [−π/4, π/4], where [`cos_sin_quarter`] is a short polynomial.
#[inline(always)]
pub fn concentric_disk<T: Real>(ux: T, uy: T) -> (T, T) {
    let zero = T::splat(0.0);
    let px = T::splat(2.0) * ux - 1.0;
    let py = T::splat(2.0) * uy - 1.0;
    let x_major = px.abs().gt(py.abs());
    let r = T::select(x_major, px, py);
    let (cos, sin) = cos_sin_quarter(T::splat(FRAC_PI_4) * (T::select(x_major, py, px) / r));
    let centre = px.eq(zero) & py.eq(zero);
    let x = T::select(centre, zero, r * T::select(x_major, cos, sin));
    let y = T::select(centre, zero, r * T::select(x_major, sin, cos));
    (x, y)
}

/// cos φ and sin φ for φ ∈ [−π/4, π/4]: their Taylor polynomials to φ⁸ and φ⁹ (the first terms left
/// out are below 2.5 · 10⁻⁸ there, under half an ulp of the results), in Horner form, plain multiplies
/// and adds (no fused ones, which the lane type lacks).
#[inline(always)]
fn cos_sin_quarter<T: Real>(phi: T) -> (T, T) {
    let c = T::splat;
    let p2 = phi * phi;
    let cos = c(1.0) + p2 * (c(-1.0 / 2.0) + p2 * (c(1.0 / 24.0) + p2 * (c(-1.0 / 720.0) + p2 * c(1.0 / 40320.0))));
    let sin = phi
        * (c(1.0) + p2 * (c(-1.0 / 6.0) + p2 * (c(1.0 / 120.0) + p2 * (c(-1.0 / 5040.0) + p2 * c(1.0 / 362_880.0)))));
    (cos, sin)
}

/// cos 2πu and sin 2πu for u ∈ [0, 1]: 2πu is k quarter turns (k the nearest integer to 4u) and an
/// angle ψ ∈ [−π/4, π/4], whose cosine and sine [`cos_sin_quarter`] gives and the quarter turns swap
/// and negate exactly.
#[inline(always)]
pub fn cos_sin_turn<T: Real>(u: T) -> (T, T) {
    let k = (T::splat(4.0) * u + 0.5).trunc();
    let (c, s) = cos_sin_quarter((T::splat(4.0) * u - k) * FRAC_PI_2);
    let (k1, k2, k3) = (k.eq(T::splat(1.0)), k.eq(T::splat(2.0)), k.eq(T::splat(3.0)));
    let cos = T::select(k1, -s, T::select(k2, -c, T::select(k3, s, c)));
    let sin = T::select(k1, c, T::select(k2, -s, T::select(k3, -c, s)));
    (cos, sin)
}

/// Cosine-weighted direction on the upper hemisphere (Malley's method); pdf = cos θ / π.
#[inline]
pub fn square_to_cosine_hemisphere(u: Vec2) -> Vec3 {
    cosine_hemisphere(u.x, u.y)
}

/// [`square_to_cosine_hemisphere`] of `(ux, uy)`, at either width.
#[inline(always)]
pub fn cosine_hemisphere<V: Vector>(ux: V::R, uy: V::R) -> V {
    let (x, y) = concentric_disk(ux, uy);
    let z = (V::R::splat(1.0) - (x * x + y * y)).max(V::R::splat(0.0)).sqrt();
    V::new(x, y, z)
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
/// chapter 6. `n` must point to the side the new ray leaves on ([`face_toward`]).
#[inline(always)]
pub fn offset_ray_origin<V: Vector>(p: V, n: V) -> V {
    V::new(nudge(p.x(), n.x()), nudge(p.y(), n.y()), nudge(p.z(), n.z()))
}

/// One coordinate of [`offset_ray_origin`]: both candidates computed and one selected.
#[inline(always)]
fn nudge<T: Real>(p: T, n: T) -> T {
    const ORIGIN: f32 = 1.0 / 32.0;
    const FLOAT_SCALE: f32 = 1.0 / 65536.0;
    const INT_SCALE: f32 = 256.0;
    // The step in ulps, 256 times a unit normal's coordinate rounded toward zero (within ±256; the
    // limit only keeps `add_to_bits` exact should a caller pass a longer normal).
    const LIMIT: f32 = (1 << 22) as f32;
    let steps = (n * INT_SCALE).trunc();
    let steps = T::select(steps.abs().le(T::splat(LIMIT)), steps, T::splat(0.0));
    let moved = p.add_to_bits(T::select(p.lt(T::splat(0.0)), -steps, steps));
    T::select(p.abs().lt(T::splat(ORIGIN)), p + n * FLOAT_SCALE, moved)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::SampleStream;
    use crate::simd::{F32s, LANES, Vec3s};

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
            let (c, s) = cos_sin_turn(F32s::new(u));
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
            let got: Vec3s = cosine_hemisphere(F32s::new(u.map(|u| u.x)), F32s::new(u.map(|u| u.y)));
            for (i, u) in u.iter().enumerate() {
                let want = square_to_cosine_hemisphere(*u);
                assert_eq!(got.lane(i).to_array().map(f32::to_bits), want.to_array().map(f32::to_bits), "{u}");
            }
        }
    }
    use approx::assert_abs_diff_eq;

    /// Frames, the side rule and the offsets: the lane instantiations equal the scalar ones bit for bit,
    /// on random normals and points (near the origin, where the offset is additive, and far from it).
    #[test]
    fn frames_sides_and_offsets_lanes_equal_the_scalar_ones_bit_for_bit() {
        use crate::real::test_util::{bits, directions, vec3s};
        let mut s = SampleStream::new(13, 0, 0);
        for round in 0..500 {
            let (n, w) = (directions(&mut s), directions(&mut s));
            let scale = if round % 2 == 0 { 0.05 } else { 1e3 };
            let p: [Vec3; LANES] =
                std::array::from_fn(|_| Vec3::new(s.next_1d() - 0.5, s.next_1d() - 0.5, s.next_1d() - 0.5) * scale);
            let (ln, lw, lp) = (vec3s(&n), vec3s(&w), vec3s(&p));
            let frame = Frame::from_normal(ln);
            let (local, world) = (frame.to_local(lw), frame.to_world(lw));
            let (side, offset) = (face_toward(ln, lw), offset_ray_origin(lp, ln));
            for i in 0..LANES {
                let f = Frame::from_normal(n[i]);
                assert_eq!([bits(frame.s.lane(i)), bits(frame.t.lane(i))], [bits(f.s), bits(f.t)], "{}", n[i]);
                assert_eq!(bits(local.lane(i)), bits(f.to_local(w[i])));
                assert_eq!(bits(world.lane(i)), bits(f.to_world(w[i])));
                assert_eq!(bits(side.lane(i)), bits(face_toward(n[i], w[i])));
                assert_eq!(bits(offset.lane(i)), bits(offset_ray_origin(p[i], n[i])), "{} {}", p[i], n[i]);
            }
        }
    }

    #[test]
    fn offsets_step_by_ulps_far_from_the_origin() {
        let p = Vec3::new(100.0, -100.0, 0.01);
        let q = offset_ray_origin(p, Vec3::new(0.6, 0.8, 0.0));
        assert_eq!(q.x.to_bits(), 100f32.to_bits() + 153);
        assert_eq!(q.y.to_bits(), (-100f32).to_bits() - 204);
        assert_eq!(q.z, 0.01);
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
