//! One formula, two widths: [`Real`] is a number of one lane (`f32`) or of a packet's [`LANES`] lanes
//! ([`F32s`]), and [`Vector`] a 3-vector of either (glam's `Vec3`, or [`Vec3s`]). A kernel written once
//! over them (a shape test, GGX's D, a warp) serves the scalar code and the lane code, so the two cannot
//! drift apart.
//!
//! Only what both widths compute alike is here: the IEEE operations `+ − × ÷ √` (no fused multiply-add,
//! which the lane type lacks), comparisons giving a mask (`bool` for one lane), `select` instead of `if`,
//! and `min`/`max`/`clamp` defined as compares and selects (`if a > b { a } else { b }`), so that NaN and
//! signed zeros take the same side in both. An instantiation for `f32` therefore gives, lane by lane,
//! the bits the `F32s` one gives (the tests of each kernel check it). Branches are selects: a scalar
//! caller that can return early does so around the kernel, not inside it.
//!
//! [`LANES`]: crate::simd::LANES

use crate::simd::{F32s, Mask, U32s, Vec3s};
use glam::{BVec4A, Vec3, Vec4};
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// A number of one or many lanes: `f32` or [`F32s`].
pub trait Real:
    Copy
    + std::fmt::Debug
    + Default
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f32, Output = Self>
    + Sub<f32, Output = Self>
    + Mul<f32, Output = Self>
    + Div<f32, Output = Self>
{
    /// A lane-wise truth value: `bool`, or a [`Mask`].
    type Mask: Copy
        + std::fmt::Debug
        + Default
        + PartialEq
        + BitAnd<Output = Self::Mask>
        + BitOr<Output = Self::Mask>
        + Not<Output = Self::Mask>;

    /// Every lane `x`.
    fn splat(x: f32) -> Self;
    /// `self < o`, lane by lane.
    fn lt(self, o: Self) -> Self::Mask;
    /// `self ≤ o`.
    fn le(self, o: Self) -> Self::Mask;
    /// `self > o`.
    fn gt(self, o: Self) -> Self::Mask;
    /// `self ≥ o`.
    fn ge(self, o: Self) -> Self::Mask;
    /// `self == o`.
    fn eq(self, o: Self) -> Self::Mask;
    /// `self != o`.
    fn ne(self, o: Self) -> Self::Mask;
    /// `if_true` where `mask` holds, else `if_false`.
    fn select(mask: Self::Mask, if_true: Self, if_false: Self) -> Self;
    /// The square root.
    fn sqrt(self) -> Self;
    /// The absolute value.
    fn abs(self) -> Self;
    /// Rounded toward zero.
    fn trunc(self) -> Self;
    /// Whether each lane is finite.
    fn is_finite(self) -> Self::Mask;
    /// The magnitude of `self` with the sign bit of `sign` (of −0 and NaN too), as `f32::copysign`.
    fn copysign(self, sign: Self) -> Self;
    /// `self` with its bits moved by the integer `steps` (a whole number of magnitude ≤ 2²², as a
    /// float): `f32::from_bits(self.to_bits() + steps)`, wrapping. [`crate::math::offset_ray_origin`]'s
    /// step in ulps.
    fn add_to_bits(self, steps: Self) -> Self;
    /// `f32::powf` lane by lane: the C library's `powf`, called once per lane at the packet's width (no
    /// vector form gives its bits), so the two widths agree.
    fn powf(self, e: Self) -> Self;

    /// `if self > o { self } else { o }`: `f32::max` where `o` is not NaN and the two are not zeros of
    /// opposite signs.
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        Self::select(self.gt(o), self, o)
    }

    /// `if self < o { self } else { o }`.
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        Self::select(self.lt(o), self, o)
    }

    /// `f32::clamp`: `lo` below it, `hi` above, NaN kept.
    #[inline(always)]
    fn clamp(self, lo: f32, hi: f32) -> Self {
        let x = Self::select(self.lt(Self::splat(lo)), Self::splat(lo), self);
        Self::select(x.gt(Self::splat(hi)), Self::splat(hi), x)
    }
}

impl Real for f32 {
    type Mask = bool;

    #[inline(always)]
    fn splat(x: f32) -> Self {
        x
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn le(self, o: Self) -> bool {
        self <= o
    }
    #[inline(always)]
    fn gt(self, o: Self) -> bool {
        self > o
    }
    #[inline(always)]
    fn ge(self, o: Self) -> bool {
        self >= o
    }
    #[inline(always)]
    fn eq(self, o: Self) -> bool {
        self == o
    }
    #[inline(always)]
    fn ne(self, o: Self) -> bool {
        self != o
    }
    #[inline(always)]
    fn select(mask: bool, if_true: Self, if_false: Self) -> Self {
        if mask { if_true } else { if_false }
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f32::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f32::abs(self)
    }
    #[inline(always)]
    fn trunc(self) -> Self {
        f32::trunc(self)
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        f32::copysign(self, sign)
    }
    #[inline(always)]
    fn add_to_bits(self, steps: Self) -> Self {
        // 1.5 · 2²³: adding it to an integer of magnitude ≤ 2²² leaves that integer in the low mantissa
        // bits; exact float arithmetic, which vectorises where a saturating `as i32` does not.
        const MAGIC: f32 = (3 << 22) as f32;
        let steps = (steps + MAGIC).to_bits().wrapping_sub(MAGIC.to_bits());
        f32::from_bits(self.to_bits().wrapping_add(steps))
    }
    #[inline(always)]
    fn powf(self, e: Self) -> Self {
        f32::powf(self, e)
    }
}

impl Real for F32s {
    type Mask = Mask;

    #[inline(always)]
    fn splat(x: f32) -> Self {
        F32s::splat(x)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> Mask {
        self.simd_lt(o)
    }
    #[inline(always)]
    fn le(self, o: Self) -> Mask {
        self.simd_le(o)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> Mask {
        self.simd_gt(o)
    }
    #[inline(always)]
    fn ge(self, o: Self) -> Mask {
        self.simd_ge(o)
    }
    #[inline(always)]
    fn eq(self, o: Self) -> Mask {
        self.simd_eq(o)
    }
    #[inline(always)]
    fn ne(self, o: Self) -> Mask {
        self.simd_ne(o)
    }
    #[inline(always)]
    fn select(mask: Mask, if_true: Self, if_false: Self) -> Self {
        mask.select(if_true, if_false)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F32s::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        F32s::abs(self)
    }
    #[inline(always)]
    fn trunc(self) -> Self {
        F32s::trunc(self)
    }
    #[inline(always)]
    fn is_finite(self) -> Mask {
        F32s::is_finite(self)
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        let bit = F32s::splat(-0.0);
        (self & !bit) | (sign & bit)
    }
    #[inline(always)]
    fn add_to_bits(self, steps: Self) -> Self {
        const MAGIC: f32 = (3 << 22) as f32;
        let steps = (steps + MAGIC).to_bits() - U32s::splat(MAGIC.to_bits());
        F32s::from_bits(self.to_bits() + steps)
    }
    #[inline(always)]
    fn powf(self, e: Self) -> Self {
        let (x, e) = (self.as_array(), e.as_array());
        F32s::new(std::array::from_fn(|i| x[i].powf(e[i])))
    }
}

/// Four lanes in one SSE register (glam's `Vec4`): the width of a mesh's triangle packets, so that the
/// one-ray test of four triangles ([`crate::geometry::triangle`]) runs the same kernel as the others.
impl Real for Vec4 {
    type Mask = BVec4A;

    #[inline(always)]
    fn splat(x: f32) -> Self {
        Vec4::splat(x)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> BVec4A {
        self.cmplt(o)
    }
    #[inline(always)]
    fn le(self, o: Self) -> BVec4A {
        self.cmple(o)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> BVec4A {
        self.cmpgt(o)
    }
    #[inline(always)]
    fn ge(self, o: Self) -> BVec4A {
        self.cmpge(o)
    }
    #[inline(always)]
    fn eq(self, o: Self) -> BVec4A {
        self.cmpeq(o)
    }
    #[inline(always)]
    fn ne(self, o: Self) -> BVec4A {
        self.cmpne(o)
    }
    #[inline(always)]
    fn select(mask: BVec4A, if_true: Self, if_false: Self) -> Self {
        Vec4::select(mask, if_true, if_false)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Vec4::from_array(self.to_array().map(f32::sqrt))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Vec4::abs(self)
    }
    #[inline(always)]
    fn trunc(self) -> Self {
        Vec4::trunc(self)
    }
    #[inline(always)]
    fn is_finite(self) -> BVec4A {
        self.is_finite_mask()
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        Vec4::copysign(self, sign)
    }
    #[inline(always)]
    fn add_to_bits(self, steps: Self) -> Self {
        let (x, s) = (self.to_array(), steps.to_array());
        Vec4::from_array(std::array::from_fn(|i| x[i].add_to_bits(s[i])))
    }
    #[inline(always)]
    fn powf(self, e: Self) -> Self {
        let (x, e) = (self.to_array(), e.to_array());
        Vec4::from_array(std::array::from_fn(|i| x[i].powf(e[i])))
    }
}

/// A 3-vector of [`Real`]s: glam's `Vec3` (one lane) or [`Vec3s`] (a packet). Its operations are
/// glam's, in glam's order (`dot` is `(x·x + y·y) + z·z`, `normalize` multiplies by `1 / length`).
pub trait Vector:
    Copy
    + std::fmt::Debug
    + Default
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Neg<Output = Self>
    + Mul<Output = Self>
    + Mul<<Self as Vector>::R, Output = Self>
    + Div<<Self as Vector>::R, Output = Self>
{
    /// The components' type.
    type R: Real;

    /// The vector `(x, y, z)`.
    fn new(x: Self::R, y: Self::R, z: Self::R) -> Self;
    /// `v` in every lane.
    fn splat(v: Vec3) -> Self;
    /// The x components.
    fn x(self) -> Self::R;
    /// The y components.
    fn y(self) -> Self::R;
    /// The z components.
    fn z(self) -> Self::R;

    /// `a` where `mask` holds, else `b`.
    #[inline(always)]
    fn select(mask: <Self::R as Real>::Mask, a: Self, b: Self) -> Self {
        let s = <Self::R as Real>::select;
        Self::new(s(mask, a.x(), b.x()), s(mask, a.y(), b.y()), s(mask, a.z(), b.z()))
    }

    /// `(x·o.x + y·o.y) + z·o.z`, as `Vec3::dot`.
    #[inline(always)]
    fn dot(self, o: Self) -> Self::R {
        (self.x() * o.x()) + (self.y() * o.y()) + (self.z() * o.z())
    }

    /// `Vec3::cross`, in its order.
    #[inline(always)]
    fn cross(self, o: Self) -> Self {
        Self::new(
            self.y() * o.z() - o.y() * self.z(),
            self.z() * o.x() - o.z() * self.x(),
            self.x() * o.y() - o.x() * self.y(),
        )
    }

    /// `Vec3::length`.
    #[inline(always)]
    fn length(self) -> Self::R {
        self.dot(self).sqrt()
    }

    /// `Vec3::normalize`: times `1 / length`.
    #[inline(always)]
    fn normalize(self) -> Self {
        self * (Self::R::splat(1.0) / self.length())
    }

    /// `Vec3::normalize_or`: normalised if `1 / length` is finite and positive, else `fallback`.
    #[inline(always)]
    fn normalize_or(self, fallback: Self) -> Self {
        let rcp = Self::R::splat(1.0) / self.length();
        Self::select(rcp.is_finite() & rcp.gt(Self::R::splat(0.0)), self * rcp, fallback)
    }

    /// Whether any component differs from `o`'s (`Vec3 != Vec3`).
    #[inline(always)]
    fn ne(self, o: Self) -> <Self::R as Real>::Mask {
        self.x().ne(o.x()) | self.y().ne(o.y()) | self.z().ne(o.z())
    }
}

impl Vector for Vec3 {
    type R = f32;

    #[inline(always)]
    fn new(x: f32, y: f32, z: f32) -> Self {
        Vec3::new(x, y, z)
    }
    #[inline(always)]
    fn splat(v: Vec3) -> Self {
        v
    }
    #[inline(always)]
    fn x(self) -> f32 {
        self.x
    }
    #[inline(always)]
    fn y(self) -> f32 {
        self.y
    }
    #[inline(always)]
    fn z(self) -> f32 {
        self.z
    }
}

impl Vector for Vec3s {
    type R = F32s;

    #[inline(always)]
    fn new(x: F32s, y: F32s, z: F32s) -> Self {
        Vec3s { x, y, z }
    }
    #[inline(always)]
    fn splat(v: Vec3) -> Self {
        Vec3s::splat(v)
    }
    #[inline(always)]
    fn x(self) -> F32s {
        self.x
    }
    #[inline(always)]
    fn y(self) -> F32s {
        self.y
    }
    #[inline(always)]
    fn z(self) -> F32s {
        self.z
    }
}

/// Test helpers: random lanes, and the check that a kernel's two instantiations agree bit for bit.
#[cfg(test)]
pub(crate) mod test_util {
    use super::*;
    use crate::sampling::SampleStream;
    use crate::simd::LANES;

    /// `f(v)` of each lane of `v` as a lane-wise vector.
    pub fn vec3s(v: &[Vec3; LANES]) -> Vec3s {
        let mut out = Vec3s::default();
        for (i, &x) in v.iter().enumerate() {
            out.set_lane(i, x);
        }
        out
    }

    /// The bits of a vector's components.
    pub fn bits(v: Vec3) -> [u32; 3] {
        v.to_array().map(f32::to_bits)
    }

    /// Random numbers in `[lo, hi)`, with some lanes at the ends, at zero, at ±0 and infinity.
    pub fn reals(s: &mut SampleStream, lo: f32, hi: f32) -> [f32; LANES] {
        std::array::from_fn(|i| match i {
            0 => lo,
            1 if lo <= 0.0 && hi >= 0.0 => 0.0,
            2 if lo < 0.0 => -0.0,
            _ => lo + (hi - lo) * s.next_1d(),
        })
    }

    /// Random directions (unit vectors), a few on the axes and below the horizon.
    pub fn directions(s: &mut SampleStream) -> [Vec3; LANES] {
        std::array::from_fn(|i| match i {
            0 => Vec3::Z,
            1 => Vec3::X,
            2 => -Vec3::Z,
            _ => Vec3::new(s.next_1d() - 0.5, s.next_1d() - 0.5, s.next_1d() - 0.3).normalize(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::test_util::*;
    use super::*;
    use crate::sampling::SampleStream;
    use crate::simd::LANES;

    #[test]
    fn the_two_widths_agree_bit_for_bit() {
        let mut s = SampleStream::new(3, 0, 0);
        for _ in 0..200 {
            let (a, b) = (reals(&mut s, -4.0, 4.0), reals(&mut s, -4.0, 4.0));
            let (la, lb) = (F32s::new(a), F32s::new(b));
            type Scalar = fn(f32, f32) -> f32;
            let ops: [(F32s, Scalar); 8] = [
                (Real::max(la, lb), |a, b| Real::max(a, b)),
                (Real::min(la, lb), |a, b| Real::min(a, b)),
                (Real::copysign(la, lb), |a, b| Real::copysign(a, b)),
                (Real::clamp(la, -1.0, 1.0), |a, _| Real::clamp(a, -1.0, 1.0)),
                (Real::sqrt(Real::abs(la)), |a, _| a.abs().sqrt()),
                (la.add_to_bits(Real::trunc(lb * 100.0)), |a, b| a.add_to_bits((b * 100.0).trunc())),
                (<F32s as Real>::select(la.simd_lt(lb), la, lb), |a, b| if a < b { a } else { b }),
                (Real::powf(Real::abs(la), lb), |a, b| a.abs().powf(b)),
            ];
            for (k, (lanes, scalar)) in ops.iter().enumerate() {
                for i in 0..LANES {
                    assert_eq!(lanes.as_array()[i].to_bits(), scalar(a[i], b[i]).to_bits(), "op {k}, {}", a[i]);
                }
            }
        }
    }

    #[test]
    fn add_to_bits_steps_in_ulps() {
        assert_eq!(1.0f32.add_to_bits(1.0), f32::from_bits(1f32.to_bits() + 1));
        assert_eq!(1.0f32.add_to_bits(-3.0), f32::from_bits(1f32.to_bits() - 3));
        assert_eq!(2.5f32.add_to_bits(0.0), 2.5);
    }

    #[test]
    fn vectors_agree_with_glam() {
        let mut s = SampleStream::new(5, 0, 0);
        for _ in 0..100 {
            let (a, b) = (directions(&mut s).map(|d| d * 3.0), directions(&mut s));
            let (la, lb) = (vec3s(&a), vec3s(&b));
            for i in 0..LANES {
                assert_eq!(bits(Vector::cross(la, lb).lane(i)), bits(a[i].cross(b[i])));
                assert_eq!(bits(Vector::normalize_or(la, lb).lane(i)), bits(a[i].normalize_or(b[i])));
                assert_eq!(bits(Vector::cross(a[i], b[i])), bits(a[i].cross(b[i])));
                assert_eq!(Vector::dot(a[i], b[i]).to_bits(), a[i].dot(b[i]).to_bits());
            }
        }
    }
}
