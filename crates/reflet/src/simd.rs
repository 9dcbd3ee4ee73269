//! A packet's lanes in registers: [`F32s`] and [`U32s`] (sixteen lanes as one AVX-512 register of the
//! `wide` crate, or two AVX ones on CPUs without AVX-512) and [`Vec3s`], [`LANES`] `Vec3`s component by component, for the lane-wise kernels (ray
//! packets, delta-light shading).
//!
//! Each operation is the one glam's scalar `Vec3` does, in the same order (`dot` is `(x·x + y·y) + z·z`,
//! `normalize` multiplies by `1 / length`), and `wide` rounds like scalar `f32` code (no fused
//! multiply-add), so a lane gives bit for bit what the scalar code gives for it. Written with explicit
//! vectors rather than loops over arrays: LLVM's vectoriser turned those into shuffles and mask moves.
//!
//! One AVX-512 register where the build targets a CPU that has them (`target-cpu=native` on such a
//! machine): on this project's AVX-512 host the path tracer renders the Cornell box 11–15 % faster so
//! than with two AVX halves, and Figure 1 as fast (docs/benchmarks.md, "Samplers"). Two halves had been
//! chosen on an AVX2 machine, where they overlap each other's latency; they are what CPUs without
//! AVX-512 get, from the same code.

use glam::Vec3;
use std::ops::{Add, AddAssign, BitAnd, BitOr, BitOrAssign, Div, Mul, Neg, Not, Sub};
use wide::bytemuck;

/// The registers a lane vector is made of: one AVX-512 register where the CPU has them, else two AVX
/// ones (see the module's documentation for the measurements).
#[cfg(target_feature = "avx512f")]
mod parts {
    pub use wide::{f32x16 as F, u32x16 as U};
    /// Registers per lane vector.
    pub const N: usize = 1;
}
#[cfg(not(target_feature = "avx512f"))]
mod parts {
    pub use wide::{f32x8 as F, u32x8 as U};
    /// Registers per lane vector.
    pub const N: usize = 2;
}
use parts::{F, N, U};
/// Lanes per register.
const PART: usize = LANES / N;

/// Lanes per packet: sixteen `f32`s fill an AVX-512 register, or two AVX ones. A lane's work is a chain
/// of divisions and square roots (the camera ray, the hit, the normal, the light, the shadow ray) whose
/// latency eight lanes cannot hide: sixteen do twice the work per instruction and, without AVX-512, give
/// the processor two independent halves to overlap. Figure 1 renders 1.5 times faster than with eight.
pub const LANES: usize = 16;

/// A lane-wise `f32`, as an array.
pub type Lanes = [f32; LANES];

/// Sixteen `f32` lanes, as one AVX-512 register or two AVX ones.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct F32s([F; N]);

/// Sixteen `u32` lanes, as one AVX-512 register or two AVX ones.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct U32s([U; N]);

/// Every register through `f`.
macro_rules! each {
    ($t:ident, $a:expr, |$h:ident| $e:expr) => {{
        let a = $a.0;
        $t(std::array::from_fn(|k| {
            let $h = a[k];
            $e
        }))
    }};
}

/// Lane-wise binary operators, half by half.
macro_rules! binary {
    ($t:ident, $tr:ident, $f:ident) => {
        impl $tr for $t {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                $t(std::array::from_fn(|k| self.0[k].$f(o.0[k])))
            }
        }
    };
    ($t:ident, $tr:ident, $f:ident, $scalar:ty) => {
        binary!($t, $tr, $f);
        impl $tr<$scalar> for $t {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: $scalar) -> Self {
                $t(std::array::from_fn(|k| self.0[k].$f(o)))
            }
        }
    };
}

binary!(F32s, Add, add, f32);
binary!(F32s, Sub, sub, f32);
binary!(F32s, Mul, mul, f32);
binary!(F32s, Div, div, f32);
binary!(F32s, BitAnd, bitand);
binary!(F32s, BitOr, bitor);
binary!(U32s, Add, add);
binary!(U32s, Sub, sub);
binary!(U32s, BitAnd, bitand);
binary!(U32s, BitOr, bitor);

/// Lane-wise comparisons, half by half, returning masks.
macro_rules! comparisons {
    ($t:ident: $($f:ident),*) => {
        impl $t {
            $(
                #[doc = concat!("The lanes where `", stringify!($f), "` holds, as a mask.")]
                #[inline(always)]
                pub fn $f(self, o: Self) -> Self {
                    $t(std::array::from_fn(|k| self.0[k].$f(o.0[k])))
                }
            )*
        }
    };
}

comparisons!(F32s: simd_lt, simd_le, simd_gt, simd_ge, simd_eq, simd_ne);
comparisons!(U32s: simd_eq, simd_ne);

impl Neg for F32s {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        each!(F32s, self, |h| -h)
    }
}

impl Not for F32s {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        each!(F32s, self, |h| !h)
    }
}

impl BitOrAssign for F32s {
    #[inline(always)]
    fn bitor_assign(&mut self, o: Self) {
        *self = *self | o;
    }
}

impl AddAssign for U32s {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl F32s {
    /// Every lane 0.
    pub const ZERO: F32s = F32s::splat(0.0);
    /// Every lane 1.
    pub const ONE: F32s = F32s::splat(1.0);

    /// Every lane `x`.
    #[inline(always)]
    pub const fn splat(x: f32) -> Self {
        F32s([F::splat(x); N])
    }

    /// From an array, lane by lane.
    #[inline(always)]
    pub fn new(a: Lanes) -> Self {
        F32s(bytemuck::cast(a))
    }

    /// To an array, lane by lane.
    #[inline(always)]
    pub fn to_array(self) -> Lanes {
        bytemuck::cast(self.0)
    }

    /// The lanes as an array.
    #[inline(always)]
    pub fn as_array(&self) -> &Lanes {
        bytemuck::cast_ref(&self.0)
    }

    /// The lanes as a mutable array.
    #[inline(always)]
    pub fn as_mut_array(&mut self) -> &mut Lanes {
        bytemuck::cast_mut(&mut self.0)
    }

    /// The square roots.
    #[inline(always)]
    pub fn sqrt(self) -> Self {
        each!(F32s, self, |h| h.sqrt())
    }

    /// The absolute values.
    #[inline(always)]
    pub fn abs(self) -> Self {
        each!(F32s, self, |h| h.abs())
    }

    /// `if self > o { self } else { o }`, lane by lane: glam's maximum, and `f32::max` where `o` is not
    /// NaN and the two are not zeros of opposite signs.
    #[inline(always)]
    pub fn max(self, o: Self) -> Self {
        self.simd_gt(o).select(self, o)
    }

    /// `if self < o { self } else { o }`, lane by lane: `f32::min` where `o` is not NaN and the two are
    /// not zeros of opposite signs.
    #[inline(always)]
    pub fn min(self, o: Self) -> Self {
        self.simd_lt(o).select(self, o)
    }

    /// Rounded toward zero.
    #[inline(always)]
    pub fn trunc(self) -> Self {
        each!(F32s, self, |h| h.trunc())
    }

    /// The finite lanes, as a mask.
    #[inline(always)]
    pub fn is_finite(self) -> Self {
        each!(F32s, self, |h| h.is_finite())
    }

    /// `if_true` in the lanes of this mask, else `if_false`.
    #[inline(always)]
    pub fn select(self, if_true: Self, if_false: Self) -> Self {
        F32s(std::array::from_fn(|k| self.0[k].select(if_true.0[k], if_false.0[k])))
    }

    /// One bit per lane of this mask, lane 0 the lowest.
    #[inline(always)]
    pub fn to_bitmask(self) -> u32 {
        self.0.iter().enumerate().fold(0, |bits, (k, part)| bits | (part.to_bitmask() << (k * PART)))
    }

    /// Whether any lane of this mask holds.
    #[inline(always)]
    pub fn any(self) -> bool {
        self.0.iter().fold(F::splat(0.0), |any, &part| any | part).any()
    }

    /// The lanes' bits, as integers.
    #[inline(always)]
    pub fn to_bits(self) -> U32s {
        U32s(bytemuck::cast(self.0))
    }

    /// Floats with the lanes' bits (an integer comparison's result as a [`Mask`]).
    #[inline(always)]
    pub fn from_bits(bits: U32s) -> Self {
        F32s(bytemuck::cast(bits.0))
    }
}

impl U32s {
    /// Every lane `x`.
    #[inline(always)]
    pub const fn splat(x: u32) -> Self {
        U32s([U::splat(x); N])
    }

    /// To an array, lane by lane.
    #[inline(always)]
    pub fn to_array(self) -> [u32; LANES] {
        bytemuck::cast(self.0)
    }

    /// The lanes as an array.
    #[inline(always)]
    pub fn as_array(&self) -> &[u32; LANES] {
        bytemuck::cast_ref(&self.0)
    }

    /// The lanes as a mutable array.
    #[inline(always)]
    pub fn as_mut_array(&mut self) -> &mut [u32; LANES] {
        bytemuck::cast_mut(&mut self.0)
    }

    /// `if_true` in the lanes of this mask, else `if_false`.
    #[inline(always)]
    pub fn select(self, if_true: Self, if_false: Self) -> Self {
        U32s(std::array::from_fn(|k| self.0[k].select(if_true.0[k], if_false.0[k])))
    }
}

/// A lane mask: all bits set in the lanes where it holds, as the comparisons return it.
pub type Mask = F32s;

/// `if_true` in the lanes of `mask`, else `if_false`.
#[inline(always)]
pub fn select(mask: Mask, if_true: F32s, if_false: F32s) -> F32s {
    mask.select(if_true, if_false)
}

/// `if_true` in the lanes of `mask`, else `if_false`, for integers.
#[inline(always)]
pub fn select_u32(mask: Mask, if_true: U32s, if_false: U32s) -> U32s {
    mask.to_bits().select(if_true, if_false)
}

/// The lane indices 0, 1, … as floats.
#[inline(always)]
pub fn lane_indices() -> F32s {
    F32s::new(std::array::from_fn::<f32, LANES, _>(|i| i as f32))
}

/// The lanes below `lanes`.
#[inline(always)]
pub fn first_lanes(lanes: usize) -> Mask {
    lane_indices().simd_lt(F32s::splat(lanes as f32))
}

/// The lanes of `mask` as booleans.
#[inline(always)]
pub fn to_bools(mask: Mask) -> [bool; LANES] {
    let bits = mask.to_bitmask();
    std::array::from_fn(|i| bits & (1 << i) != 0)
}

/// Every lane `b`, as a mask.
#[inline(always)]
pub fn splat_mask(b: bool) -> Mask {
    F32s::from_bits(U32s::splat(if b { u32::MAX } else { 0 }))
}

/// A mask from booleans.
#[inline(always)]
pub fn from_bools(b: &[bool; LANES]) -> Mask {
    F32s::new(b.map(|b| if b { 1.0f32 } else { 0.0 })).simd_ne(F32s::ZERO)
}

/// [`LANES`] `Vec3`s, component by component.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vec3s {
    /// The x components.
    pub x: F32s,
    /// The y components.
    pub y: F32s,
    /// The z components.
    pub z: F32s,
}

impl Vec3s {
    /// Every lane `v`.
    #[inline(always)]
    pub fn splat(v: Vec3) -> Self {
        Vec3s { x: F32s::splat(v.x), y: F32s::splat(v.y), z: F32s::splat(v.z) }
    }

    /// To structure-of-arrays lanes.
    #[inline(always)]
    pub fn store(self) -> [Lanes; 3] {
        [self.x.to_array(), self.y.to_array(), self.z.to_array()]
    }

    /// Lane `i`.
    #[inline(always)]
    pub fn lane(&self, i: usize) -> Vec3 {
        Vec3::new(self.x.as_array()[i], self.y.as_array()[i], self.z.as_array()[i])
    }

    /// Lane `i` becomes `v`.
    #[inline(always)]
    pub fn set_lane(&mut self, i: usize, v: Vec3) {
        self.x.as_mut_array()[i] = v.x;
        self.y.as_mut_array()[i] = v.y;
        self.z.as_mut_array()[i] = v.z;
    }

    /// `(x·x + y·y) + z·z` against `o`, as [`Vec3::dot`].
    #[inline(always)]
    pub fn dot(self, o: Self) -> F32s {
        (self.x * o.x) + (self.y * o.y) + (self.z * o.z)
    }

    /// The dot product with one vector.
    #[inline(always)]
    pub fn dot1(self, o: Vec3) -> F32s {
        (self.x * o.x) + (self.y * o.y) + (self.z * o.z)
    }

    /// [`Vec3::length`].
    #[inline(always)]
    pub fn length(self) -> F32s {
        self.dot(self).sqrt()
    }

    /// [`Vec3::normalize`]: times `1 / length`.
    #[inline(always)]
    pub fn normalize(self) -> Self {
        self * (F32s::ONE / self.length())
    }

    /// `a` in the lanes of `mask`, else `b`.
    #[inline(always)]
    pub fn select(mask: Mask, a: Self, b: Self) -> Self {
        Vec3s { x: select(mask, a.x, b.x), y: select(mask, a.y, b.y), z: select(mask, a.z, b.z) }
    }

    /// [`Vec3::max_element`]: `x.max(y.max(z))`.
    #[inline(always)]
    pub fn max_element(self) -> F32s {
        self.x.max(self.y.max(self.z))
    }

    /// The lanes whose components are all finite (`Vec3::is_finite`).
    #[inline(always)]
    pub fn is_finite(self) -> Mask {
        self.x.is_finite() & self.y.is_finite() & self.z.is_finite()
    }

    /// The lanes where any component differs from `o`'s (`Vec3 != Vec3`).
    #[inline(always)]
    pub fn ne(self, o: Self) -> Mask {
        self.x.simd_ne(o.x) | self.y.simd_ne(o.y) | self.z.simd_ne(o.z)
    }
}

impl Add for Vec3s {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Vec3s { x: self.x + o.x, y: self.y + o.y, z: self.z + o.z }
    }
}

impl Sub for Vec3s {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Vec3s { x: self.x - o.x, y: self.y - o.y, z: self.z - o.z }
    }
}

/// Each lane divided by its own divisor, as `Vec3 / f32`.
impl Div<F32s> for Vec3s {
    type Output = Self;
    #[inline(always)]
    fn div(self, s: F32s) -> Self {
        Vec3s { x: self.x / s, y: self.y / s, z: self.z / s }
    }
}

impl Neg for Vec3s {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Vec3s { x: -self.x, y: -self.y, z: -self.z }
    }
}

/// Component-wise, as `Vec3 * Vec3`.
impl Mul for Vec3s {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Vec3s { x: self.x * o.x, y: self.y * o.y, z: self.z * o.z }
    }
}

/// Each lane scaled by its own factor, as `Vec3 * f32`.
impl Mul<F32s> for Vec3s {
    type Output = Self;
    #[inline(always)]
    fn mul(self, s: F32s) -> Self {
        Vec3s { x: self.x * s, y: self.y * s, z: self.z * s }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::SampleStream;

    fn random_vec3s(s: &mut SampleStream) -> (Vec3s, [Vec3; LANES]) {
        let v: [Vec3; LANES] =
            std::array::from_fn(|_| Vec3::new(s.next_1d() - 0.5, s.next_1d() * 10.0, -s.next_1d()) * 3.0);
        let mut out = Vec3s::default();
        for (i, &x) in v.iter().enumerate() {
            out.set_lane(i, x);
        }
        (out, v)
    }

    #[test]
    fn lanes_equal_glam_bit_for_bit() {
        let mut s = SampleStream::new(7, 0, 0);
        for _ in 0..200 {
            let (a, va) = random_vec3s(&mut s);
            let (b, vb) = random_vec3s(&mut s);
            let (dot, len, norm, sum, diff) = (a.dot(b), a.length(), a.normalize(), a + b, a - b);
            for i in 0..LANES {
                assert_eq!(dot.as_array()[i].to_bits(), va[i].dot(vb[i]).to_bits());
                assert_eq!(len.as_array()[i].to_bits(), va[i].length().to_bits());
                assert_eq!(norm.lane(i), va[i].normalize());
                assert_eq!(sum.lane(i), va[i] + vb[i]);
                assert_eq!(diff.lane(i), va[i] - vb[i]);
                assert_eq!((a * b).lane(i), va[i] * vb[i]);
                assert_eq!((a / b.y).lane(i), va[i] / vb[i].y);
                assert_eq!((-a).lane(i), -va[i]);
            }
        }
    }

    #[test]
    fn masks_convert_both_ways() {
        let b: [bool; LANES] = std::array::from_fn(|i| (i * 7) % 3 == 0);
        assert_eq!(to_bools(from_bools(&b)), b);
        assert_eq!(to_bools(first_lanes(3)), std::array::from_fn(|i| i < 3));
        let picked = select(from_bools(&b), F32s::ONE, F32s::ZERO).to_array();
        assert_eq!(picked, b.map(|b| f32::from(u8::from(b))));
    }
}
