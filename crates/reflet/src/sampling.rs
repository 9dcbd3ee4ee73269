//! Deterministic random numbers: a sample's numbers depend only on (seed, pixel, sample index,
//! dimension), never on the thread or the order in which pixels are rendered.
//!
//! Two sequences: independent numbers (a hash of the four), or an Owen-scrambled Sobol sequence per
//! pixel (Burley 2020, "Practical Hash-based Owen Scrambling", JCGT 9(4), through the `sobol_burley`
//! crate), whose every power-of-two prefix is stratified in each pair of dimensions, so that estimates
//! converge faster than with independent numbers.

use crate::simd::{LANES, Lanes};
use glam::Vec2;
use wide::{f32x8, u32x8, u32x16};

/// The 64-bit finaliser of SplitMix64 (Steele, Lea & Flood 2014, "Fast Splittable Pseudorandom Number
/// Generators"): a bijective mix whose output bits all depend on all input bits.
#[inline(always)]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A `u32` in [0, 2³²) → an `f32` in [0, 1), using the top 24 bits so that 1.0 is never returned.
#[inline(always)]
pub fn u32_to_unit_f32(x: u32) -> f32 {
    (x >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
}

/// The key of pixel `pixel` (row-major index) under the render seed `seed`, from which all its samples'
/// random numbers derive.
#[inline]
pub fn pixel_key(seed: u64, pixel: u64) -> u64 {
    mix64(mix64(seed) ^ pixel)
}

/// The key of the independent stream of sample `sample` of the pixel whose [`pixel_key`] is `key`.
#[inline(always)]
fn stream_key(key: u64, sample: u32) -> u64 {
    mix64(key ^ u64::from(sample))
}

/// Dimensions `2p` and `2p + 1` of the independent stream whose key is `stream`, as the high and low 32
/// bits of one hash. The first pair is the key's own bits: the key is a `mix64` output already (of the
/// pixel's key and the sample), so the pixel position, which every sample draws, costs one hash.
#[inline(always)]
fn hashed_pair(stream: u64, p: u32) -> u64 {
    if p == 0 { stream } else { mix64(stream ^ u64::from(p).wrapping_mul(0x9e37_79b9_7f4a_7c15)) }
}

/// Dimension `d`'s 32 random bits of the independent stream whose key is `stream`.
#[inline(always)]
fn hashed_u32(stream: u64, d: u32) -> u32 {
    let pair = hashed_pair(stream, d >> 1);
    if d & 1 == 0 { (pair >> 32) as u32 } else { pair as u32 }
}

/// The two numbers of a [`hashed_pair`].
#[inline(always)]
fn pair_to_unit_f32(pair: u64) -> Vec2 {
    Vec2::new(u32_to_unit_f32((pair >> 32) as u32), u32_to_unit_f32(pair as u32))
}

/// The first two numbers of the independent stream `SampleStream::for_pixel(key, sample)`, as
/// [`SampleStream::next_2d`] draws them.
#[inline(always)]
pub fn first_2d(key: u64, sample: u32) -> Vec2 {
    pair_to_unit_f32(hashed_pair(stream_key(key, sample), 0))
}

/// Which sequence a render draws its numbers from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SamplerKind {
    /// Owen-scrambled Sobol, scrambled per pixel.
    Sobol,
    /// Independent numbers, with the pixel position jittered in strata ([`PixelStrata`]).
    Stratified,
    /// Independent numbers everywhere, including the pixel position.
    Independent,
}

/// The random numbers of one pixel sample, drawn dimension after dimension.
///
/// A Sobol stream gives exactly the values of `sobol_burley::sample(index, dimension, seed)`, computed
/// faster: the shuffled index is found once per stream, each dimension's Sobol value is the XOR of four
/// table entries, one per nibble of that index ([`SobolTables`]), instead of a loop over its bits, and
/// the dimensions are scrambled [`SOBOL_BLOCK`] at a time in SIMD lanes, then handed out one by one.
#[derive(Clone, Debug)]
pub struct SampleStream {
    /// The sample's own key, hashed with the dimension for independent numbers.
    key: u64,
    dimension: u32,
    /// `Some(index)` for a Sobol stream: the sample's index in the sequence.
    sobol_index: Option<u32>,
    /// For a Sobol stream: the top 16 bits of the shuffled, bit-reversed index (the only ones the
    /// sequence reads), and the seed's part of every dimension's scramble.
    shuffled: u16,
    seed_scramble: u32,
    /// For a Sobol stream: the numbers of the block of dimensions that ends below `block_end` (0 when
    /// none has been made).
    block: [f32; SOBOL_BLOCK],
    block_end: u32,
}

/// Dimensions of a Sobol stream made at once: eight `u32` lanes fill an AVX register. A path takes six
/// or seven dimensions per bounce, so a block serves about one bounce.
const SOBOL_BLOCK: usize = 8;

/// `sobol_burley::sample`'s per-dimension constants, indexed by the dimension's two low bits.
const DIMENSION_SCRAMBLES: [u32; 4] = [0x912f_69ba, 0x174f_18ab, 0x691e_72ca, 0xb40c_c1b8];

/// Each dimension's Sobol values (`sobol_burley::parts::sobol_rev`) of the 16 indices whose only set bits
/// lie in one nibble of the top 16 bits of the bit-reversed index: the sequence is linear over GF(2), so
/// the value of any index is the XOR of its four nibbles' entries. Row `16 · place + value` (the top
/// nibble's place 0), indexed by dimension, so that a block of dimensions is one load per nibble:
/// 4 × 16 × 256 `u32`, 64 KiB, made once. Tables by byte (two loads, 512 KiB) missed the L1 and L2
/// caches: the rows a path reads, about 60 dimensions of each, are 16 KiB by nibble and 128 KiB by byte,
/// and their loads took half of `make_sobol_block`'s time (docs/benchmarks.md).
struct SobolTables(Vec<[u32; DIMENSIONS]>);

/// The nibbles of the 16 bits of the index the sequence reads.
const NIBBLES: usize = 4;

impl SobolTables {
    /// The Sobol values, bits reversed, of the index whose top 16 bits are `index`, in the dimensions
    /// `first..first + 8`.
    #[inline(always)]
    fn entries(&self, index: u16, first: usize) -> u32x8 {
        (0..NIBBLES).fold(u32x8::splat(0), |sobol, place| {
            let value = usize::from(index >> (12 - 4 * place)) & 15;
            let row = &self.0[16 * place + value];
            sobol ^ u32x8::new(row[first..first + 8].try_into().expect("a block of dimensions"))
        })
    }
}

/// The dimensions of the Sobol sequence.
const DIMENSIONS: usize = sobol_burley::NUM_DIMENSIONS as usize;

fn sobol_tables() -> &'static SobolTables {
    static TABLES: std::sync::OnceLock<SobolTables> = std::sync::OnceLock::new();
    TABLES.get_or_init(|| {
        let row = |place: u32, value: u32| {
            std::array::from_fn(|d| sobol_burley::parts::sobol_rev(value << (28 - 4 * place), d as u32))
        };
        SobolTables((0..NIBBLES as u32).flat_map(|place| (0..16).map(move |value| row(place, value))).collect())
    })
}

impl SampleStream {
    /// The stream of sample `sample` of pixel `pixel` (row-major index) for the render seed `seed`.
    pub fn new(seed: u64, pixel: u64, sample: u32) -> Self {
        Self::for_pixel(pixel_key(seed, pixel), sample)
    }

    /// The stream of sample `sample` of the pixel whose [`pixel_key`] is `key`: the same numbers as
    /// [`SampleStream::new`], with the per-pixel part of the hashing done once.
    #[inline]
    pub fn for_pixel(key: u64, sample: u32) -> Self {
        SampleStream {
            key: stream_key(key, sample),
            dimension: 0,
            sobol_index: None,
            shuffled: 0,
            seed_scramble: 0,
            block: [0.0; SOBOL_BLOCK],
            block_end: 0,
        }
    }

    /// The Sobol stream of sample `sample` of the pixel whose [`pixel_key`] is `key`: one Owen-scrambled
    /// Sobol sequence per pixel, seeded by the key (`sobol_burley` shuffles the sample order with a
    /// nested uniform scramble of the index and scrambles every dimension with its own hash of the
    /// seed). Samples past 2¹⁶ per pixel, and dimensions past the sequence's table, fall back to the
    /// independent numbers of [`SampleStream::for_pixel`].
    #[inline]
    pub fn sobol(key: u64, sample: u32) -> Self {
        let mut s = Self::for_pixel(key, sample);
        if sample < (1 << 16) {
            // What sobol_burley::sample does first for every dimension, done once.
            use sobol_burley::parts::{hash, owen_scramble_rev};
            let seed = (key ^ (key >> 32)) as u32;
            let index = owen_scramble_rev(sample.reverse_bits(), hash(seed ^ 0x79c6_8e4a));
            s.sobol_index = Some(sample);
            s.shuffled = (index >> 16) as u16;
            s.seed_scramble = seed.wrapping_mul(0x9c8f_2d3b);
        }
        s
    }

    /// The next dimension's 32 random bits.
    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        let d = self.dimension;
        self.dimension += 1;
        hashed_u32(self.key, d)
    }

    /// The next dimension as a number in [0, 1).
    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        let d = self.dimension;
        if d < self.block_end {
            self.dimension += 1;
            return self.block[d as usize % SOBOL_BLOCK];
        }
        self.next_1d_unbuffered()
    }

    /// The next `N` dimensions, as `N` calls of [`SampleStream::next_1d`] draw them: copied at once when
    /// the block made last holds them all (a path vertex takes its six numbers so).
    #[inline(always)]
    pub fn next_n<const N: usize>(&mut self) -> [f32; N] {
        let d = self.dimension;
        // The block holds dimensions block_end − SOBOL_BLOCK .. block_end, and d is never below them.
        if d + N as u32 <= self.block_end {
            self.dimension += N as u32;
            let start = d as usize % SOBOL_BLOCK;
            return self.block[start..start + N].try_into().expect("N numbers of one block");
        }
        std::array::from_fn(|_| self.next_1d())
    }

    /// [`SampleStream::next_1d`] past the block made last: the next block of a Sobol stream, or an
    /// independent number.
    #[inline]
    fn next_1d_unbuffered(&mut self) -> f32 {
        match self.sobol_index {
            Some(_) if self.dimension < sobol_burley::NUM_DIMENSIONS => {
                self.make_sobol_block();
                self.next_1d()
            }
            _ => u32_to_unit_f32(self.next_u32()),
        }
    }

    /// The numbers of the [`SOBOL_BLOCK`] dimensions from the current one rounded down, lane by lane as
    /// `sobol_burley::sample` computes them one at a time: the Sobol value from the tables, Owen
    /// scrambled with a hash of the dimension and the seed, bits reversed, to a float. Out of line: once a
    /// bounce, it would only crowd its callers.
    #[inline(never)]
    fn make_sobol_block(&mut self) {
        let first = self.dimension as usize / SOBOL_BLOCK * SOBOL_BLOCK;
        let sobol = sobol_tables().entries(self.shuffled, first);
        let dimensions = u32x8::new(std::array::from_fn(|i| (first + i) as u32));
        let per_dimension = u32x8::new(std::array::from_fn(|i| DIMENSION_SCRAMBLES[(first + i) % 4]));
        let scramble = (dimensions >> 2) ^ u32x8::splat(self.seed_scramble) ^ per_dimension;
        self.block = scrambled_to_unit(sobol, scramble).to_array();
        self.block_end = (first + SOBOL_BLOCK) as u32;
    }

    /// The next two dimensions (from one hash when they are a pair of the independent stream).
    #[inline]
    pub fn next_2d(&mut self) -> Vec2 {
        if self.sobol_index.is_none() && self.dimension % 2 == 0 {
            let pair = hashed_pair(self.key, self.dimension / 2);
            self.dimension += 2;
            return pair_to_unit_f32(pair);
        }
        Vec2::new(self.next_1d(), self.next_1d())
    }
}

/// The Sobol streams of [`LANES`] pixels, for their first two numbers (the pixel position), computed
/// for all the pixels at once: a camera sample that needs no other number (the direct integrator under
/// delta lights) then makes no stream, and no block of eight dimensions for its two. What depends on the
/// pixels alone (the hashes of their seeds) is made once for all their samples.
#[derive(Clone, Copy, Debug)]
pub struct SobolPixels {
    /// The scramble of each pixel's sample index (`SampleStream::sobol`'s).
    index_scramble: u32x16,
    /// The hashed scrambles of dimensions 0 and 1 (`make_sobol_block`'s).
    dimension_scrambles: [u32x16; 2],
}

impl SobolPixels {
    /// The pixels whose [`pixel_key`]s are `keys`.
    #[inline]
    pub fn new(keys: &[u64; LANES]) -> Self {
        let seed = u32x16::new(std::array::from_fn(|i| (keys[i] ^ (keys[i] >> 32)) as u32));
        let seed_scramble = seed * u32x16::splat(0x9c8f_2d3b);
        SobolPixels {
            index_scramble: hash(seed ^ u32x16::splat(0x79c6_8e4a)),
            dimension_scrambles: std::array::from_fn(|d| hash(seed_scramble ^ u32x16::splat(DIMENSION_SCRAMBLES[d]))),
        }
    }

    /// The first two numbers of the streams `SampleStream::sobol(keys[i], sample)`, as
    /// [`SampleStream::next_2d`] draws them, bit for bit; `None` past 2¹⁶ samples, where the streams
    /// fall back to independent numbers.
    #[inline]
    pub fn first_2d(&self, sample: u32) -> Option<[Lanes; 2]> {
        if sample >= 1 << 16 {
            return None;
        }
        let index = owen_scramble_rev(u32x16::splat(sample.reverse_bits()), self.index_scramble);
        let sobol = first_dimensions_rev(index);
        let mut out = [[0.0; LANES]; 2];
        for (d, out) in out.iter_mut().enumerate() {
            let scrambled = reverse_bits(owen_scramble_rev(sobol[d], self.dimension_scrambles[d]));
            // u32_to_f32_norm, as in scrambled_to_unit.
            let bits: u32x16 = (scrambled >> 9u32) | u32x16::splat(0x3f80_0000);
            *out = bits.to_array().map(|b| f32::from_bits(b) - 1.0);
        }
        Some(out)
    }
}

/// `sobol_burley::parts::sobol_rev` of dimensions 0 and 1 for the shuffled, bit-reversed indices
/// `index`, without the tables: the XOR of the direction numbers v_k over the index's set bits, bit k
/// counted from the top. Dimension 0's v_k is 2ᵏ, so its value is those bits reversed, `y`; dimension
/// 1's v_k has bit j set where the binomial C(k, j) is odd, that is (Lucas's theorem) where j's bits are
/// a subset of k's, so bit j of its value is the XOR of y's bits at the supersets of j: four steps of a
/// subset-sum transform over the bit positions.
#[inline(always)]
fn first_dimensions_rev(index: u32x16) -> [u32x16; 2] {
    let y = reverse_bits(index) & u32x16::splat(0xffff);
    let mut pascal = y;
    for (shift, mask) in [(1u32, 0x5555), (2, 0x3333), (4, 0x0f0f), (8, 0x00ff)] {
        pascal = pascal ^ ((pascal >> shift) & u32x16::splat(mask));
    }
    [y, pascal]
}

/// Reversed-bit Sobol values `sobol` Owen scrambled by the hashes of `scramble`, bits reversed, to
/// floats in [0, 1) as `sobol_burley::parts::u32_to_f32_norm` makes them (the top 23 bits as the
/// mantissa of a number in [1, 2), minus 1).
#[inline(always)]
fn scrambled_to_unit(sobol: u32x8, scramble: u32x8) -> f32x8 {
    let scrambled = reverse_bits(owen_scramble_rev(sobol, hash(scramble)));
    let in_one_two: f32x8 = wide::bytemuck::cast((scrambled >> 9) | u32x8::splat(0x3f80_0000));
    in_one_two - f32x8::ONE
}

/// The `u32` lane vectors the Sobol stream's bit operations run on: eight dimensions of a block, or a
/// packet's sixteen pixels.
trait Bits:
    Copy
    + std::ops::BitXor<Output = Self>
    + std::ops::BitAnd<Output = Self>
    + std::ops::BitOr<Output = Self>
    + std::ops::Add<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::Shr<u32, Output = Self>
    + std::ops::Shl<u32, Output = Self>
{
    /// Every lane `x`.
    fn splat(x: u32) -> Self;
}

impl Bits for u32x8 {
    #[inline(always)]
    fn splat(x: u32) -> Self {
        u32x8::splat(x)
    }
}

impl Bits for u32x16 {
    #[inline(always)]
    fn splat(x: u32) -> Self {
        u32x16::splat(x)
    }
}

/// `sobol_burley::parts::hash`, lane by lane.
#[inline(always)]
fn hash<V: Bits>(mut n: V) -> V {
    n = n ^ V::splat(0xe6fe_3beb);
    n = n ^ (n >> 16);
    n = n * V::splat(0x7feb_352d);
    n = n ^ (n >> 15);
    n = n * V::splat(0x846c_a68b);
    n ^ (n >> 16)
}

/// `sobol_burley::parts::owen_scramble_rev`, lane by lane (`wide`'s products wrap, as its
/// `wrapping_mul`s do).
#[inline(always)]
fn owen_scramble_rev<V: Bits>(mut n: V, scramble: V) -> V {
    n = n ^ (n * V::splat(0x3d20_adea));
    n = n + scramble;
    n = n * ((scramble >> 16) | V::splat(1));
    n = n ^ (n * V::splat(0x0552_6c56));
    n ^ (n * V::splat(0x53a2_2864))
}

/// `u32::reverse_bits`, lane by lane: neighbouring bits, pairs, nibbles, bytes and halves swapped.
#[inline(always)]
fn reverse_bits<V: Bits>(mut x: V) -> V {
    for (shift, mask) in [(1, 0x5555_5555), (2, 0x3333_3333), (4, 0x0f0f_0f0f), (8, 0x00ff_00ff)] {
        let mask = V::splat(mask);
        x = ((x >> shift) & mask) | ((x & mask) << shift);
    }
    (x >> 16) | (x << 16)
}

/// Stratification of a pixel's `spp` samples into `nx × ny` cells, `nx · ny = spp`, as square as the
/// factors of `spp` allow (a prime count falls back to jitter in one direction).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PixelStrata {
    nx: u32,
    ny: u32,
    /// `log2(nx)` when both counts are powers of two: cells are then found with shifts and masks, and
    /// shuffled by an XOR, which is a permutation of [0, 2ᵏ) as well.
    shift: Option<u32>,
}

impl PixelStrata {
    /// The strata for `spp` samples per pixel.
    pub fn new(spp: u32) -> Self {
        let spp = spp.max(1);
        let mut ny = (spp as f64).sqrt() as u32;
        while ny > 1 && spp % ny != 0 {
            ny -= 1;
        }
        let (nx, ny) = (spp / ny.max(1), ny.max(1));
        let shift = (nx.is_power_of_two() && ny.is_power_of_two()).then(|| nx.trailing_zeros());
        PixelStrata { nx, ny, shift }
    }

    /// The position in the pixel, in [0, 1)², of sample `index`, jittered by `u` inside its stratum. The
    /// strata are visited in an order shuffled per pixel (by `pixel_key`), so that the first samples of a
    /// progressive render already spread over the pixel.
    pub fn position(&self, index: u32, pixel_key: u32, u: Vec2) -> Vec2 {
        let count = self.nx * self.ny;
        let (cx, cy) = match self.shift {
            Some(shift) => self.power_of_two_cell(shift, index, pixel_key),
            None => {
                let cell = permute(index % count, count, pixel_key);
                (cell % self.nx, cell / self.nx)
            }
        };
        self.in_cell(cx, cy, u)
    }

    /// [`PixelStrata::position`] for [`LANES`] pixels whose samples come from independent streams, the
    /// first two numbers of `SampleStream::for_pixel(keys[i], index)` jittering each (the positions of
    /// [`SamplerKind::Stratified`]'s samples, bit for bit, in a loop that vectorises); `None` unless the
    /// strata are a power of two in each direction (the others' shuffle is a loop per pixel).
    #[inline]
    pub fn positions(&self, index: u32, keys: &[u64; LANES]) -> Option<[Lanes; 2]> {
        let shift = self.shift?;
        let mut out = [[0.0; LANES]; 2];
        for (i, &key) in keys.iter().enumerate() {
            let (cx, cy) = self.power_of_two_cell(shift, index, (key >> 40) as u32);
            let p = self.in_cell(cx, cy, first_2d(key, index));
            (out[0][i], out[1][i]) = (p.x, p.y);
        }
        Some(out)
    }

    /// The stratum `(column, row)` of sample `index` when both counts are powers of two (`shift` the
    /// column count's log2): a per-pixel XOR shuffle.
    #[inline(always)]
    fn power_of_two_cell(&self, shift: u32, index: u32, pixel_key: u32) -> (u32, u32) {
        let cell = (index ^ pixel_key) & (self.nx * self.ny - 1);
        (cell & (self.nx - 1), cell >> shift)
    }

    /// The point `u` of stratum `(cx, cy)`, kept below 1 (compare and select rather than `f32::min`,
    /// which equal each other here and only the first of which vectorises).
    #[inline(always)]
    fn in_cell(&self, cx: u32, cy: u32, u: Vec2) -> Vec2 {
        const BELOW_ONE: f32 = 1.0 - f32::EPSILON / 2.0;
        let below = |x: f32| if x < BELOW_ONE { x } else { BELOW_ONE };
        // Dividing by a power of two is multiplying by its reciprocal, exactly (and faster).
        let scale = |x: f32, n: u32| if self.shift.is_some() { x * (1.0 / n as f32) } else { x / n as f32 };
        Vec2::new(below(scale(cx as f32 + u.x, self.nx)), below(scale(cy as f32 + u.y, self.ny)))
    }
}

/// A pseudo-random permutation of [0, len) chosen by `pattern`, evaluated one element at a time.
///
/// Kensler 2013, "Correlated Multi-Jittered Sampling", Pixar Technical Memo 13-01, listing 3.
pub fn permute(mut i: u32, len: u32, pattern: u32) -> u32 {
    if len <= 1 {
        return 0;
    }
    let p = pattern;
    let mut w = len - 1;
    w |= w >> 1;
    w |= w >> 2;
    w |= w >> 4;
    w |= w >> 8;
    w |= w >> 16;
    loop {
        i ^= p;
        i = i.wrapping_mul(0xe170_893d);
        i ^= p >> 16;
        i ^= (i & w) >> 4;
        i ^= p >> 8;
        i = i.wrapping_mul(0x0929_eb3f);
        i ^= p >> 23;
        i ^= (i & w) >> 1;
        i = i.wrapping_mul(1 | p >> 27);
        i = i.wrapping_mul(0x6935_fa69);
        i ^= (i & w) >> 11;
        i = i.wrapping_mul(0x74dc_b303);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0x9e50_1cc3);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0xc860_a3df);
        i &= w;
        i ^= i >> 5;
        if i < len {
            break;
        }
    }
    (i.wrapping_add(p)) % len
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: Vec<u32> = (0..8)
            .map({
                let mut s = SampleStream::new(7, 12, 3);
                move |_| s.next_u32()
            })
            .collect();
        let b: Vec<u32> = (0..8)
            .map({
                let mut s = SampleStream::new(7, 12, 3);
                move |_| s.next_u32()
            })
            .collect();
        assert_eq!(a, b);
        let mut other = SampleStream::new(7, 12, 4);
        assert_ne!(a[0], other.next_u32());
        let mut other_seed = SampleStream::new(8, 12, 3);
        assert_ne!(a[0], other_seed.next_u32());
    }

    #[test]
    fn pairs_draw_what_single_dimensions_draw() {
        for start in 0..3 {
            let mut pairs = SampleStream::for_pixel(0x1234_5678_9abc, 5);
            let mut singles = pairs.clone();
            for _ in 0..start {
                pairs.next_1d();
                singles.next_1d();
            }
            for _ in 0..4 {
                assert_eq!(pairs.next_2d(), Vec2::new(singles.next_1d(), singles.next_1d()));
            }
        }
        assert_eq!(first_2d(99, 7), SampleStream::for_pixel(99, 7).next_2d());
    }

    /// The first dimensions of many streams, pairwise: uncorrelated (|r| within 5 standard errors of 0),
    /// the two halves of a pair included, and the pixel position's pair uniform over a 16 × 16 grid
    /// (a chi-square test at the 0.1 % level).
    #[test]
    fn independent_dimensions_are_uncorrelated_and_uniform() {
        const DIMS: usize = 6;
        let n = 200_000;
        let mut sums = [0.0f64; DIMS];
        let mut products = [[0.0f64; DIMS]; DIMS];
        let mut cells = [0u32; 256];
        for k in 0..n {
            let mut s = SampleStream::new(3, k / 16, (k % 16) as u32);
            let u: [f64; DIMS] = std::array::from_fn(|_| f64::from(s.next_1d()));
            cells[(u[0] * 16.0) as usize * 16 + (u[1] * 16.0) as usize] += 1;
            for i in 0..DIMS {
                sums[i] += u[i];
                for j in 0..DIMS {
                    products[i][j] += u[i] * u[j];
                }
            }
        }
        let n = n as f64;
        for i in 0..DIMS {
            for j in i + 1..DIMS {
                let cov = products[i][j] / n - sums[i] / n * sums[j] / n;
                let r = cov / (1.0 / 12.0);
                assert!(r.abs() < 5.0 / n.sqrt(), "dimensions {i} and {j}: r = {r}");
            }
        }
        let expected = n / 256.0;
        let chi2: f64 = cells.iter().map(|&c| (f64::from(c) - expected).powi(2) / expected).sum();
        // The chi-square distribution with 255 degrees of freedom exceeds 330.5 with probability 0.001.
        assert!(chi2 < 330.5, "chi-square {chi2}");
    }

    #[test]
    fn uniform_numbers_have_the_right_mean_and_range() {
        let mut s = SampleStream::new(1, 2, 3);
        let n = 100_000;
        let mut sum = 0.0f64;
        for _ in 0..n {
            let x = s.next_1d();
            assert!((0.0..1.0).contains(&x));
            sum += f64::from(x);
        }
        // Mean of U(0,1) is 1/2 with standard error 1/sqrt(12 n) ≈ 0.0009; allow 5 σ.
        assert!((sum / n as f64 - 0.5).abs() < 0.0046);
    }

    /// A Sobol stream's first 2ᵏ samples put exactly one point in each of the 2ᵏ cells of every
    /// elementary grid of dimensions (0, 1), e.g. 4 × 4 and 16 × 1 for k = 4, in every pixel.
    #[test]
    fn sobol_prefixes_are_stratified() {
        for pixel in [0u64, 17, 12345] {
            let key = pixel_key(3, pixel);
            let points: Vec<Vec2> = (0..16).map(|i| SampleStream::sobol(key, i).next_2d()).collect();
            for (nx, ny) in [(4u32, 4u32), (16, 1), (1, 16), (8, 2), (2, 8)] {
                let mut cells = vec![0; 16];
                for p in &points {
                    cells[((p.y * ny as f32) as u32 * nx + (p.x * nx as f32) as u32) as usize] += 1;
                }
                assert!(cells.iter().all(|&c| c == 1), "pixel {pixel}, {nx}×{ny}: {cells:?}");
            }
        }
        // Two pixels get differently scrambled points.
        let a = SampleStream::sobol(pixel_key(3, 1), 0).next_1d();
        let b = SampleStream::sobol(pixel_key(3, 2), 0).next_1d();
        assert_ne!(a, b);
    }

    #[test]
    fn sobol_falls_back_to_independent_numbers_past_its_range() {
        let key = pixel_key(1, 1);
        let mut s = SampleStream::sobol(key, 1 << 16);
        let x = s.next_1d();
        assert!((0.0..1.0).contains(&x));
        let mut deep = SampleStream::sobol(key, 3);
        for _ in 0..sobol_burley::NUM_DIMENSIONS + 5 {
            assert!((0.0..1.0).contains(&deep.next_1d()));
        }
    }

    /// The stream's Sobol numbers are `sobol_burley::sample`'s, dimension by dimension, bit for bit (the
    /// stream computes them from its tables), up to the table's end, and a dimension drawn with
    /// `next_u32` is skipped in the sequence too.
    #[test]
    fn sobol_stream_draws_the_sequence_one_dimension_at_a_time() {
        for (key, sample) in [(pixel_key(3, 17), 0u32), (pixel_key(3, 18), 5), (pixel_key(9, 0), 1000)] {
            let mut s = SampleStream::sobol(key, sample);
            let seed = (key ^ (key >> 32)) as u32;
            for d in 0..sobol_burley::NUM_DIMENSIONS {
                assert_eq!(s.next_1d().to_bits(), sobol_burley::sample(sample, d, seed).to_bits(), "dimension {d}");
            }
        }
        let key = pixel_key(1, 2);
        let mut s = SampleStream::sobol(key, 5);
        for _ in 0..5 {
            s.next_u32();
        }
        assert_eq!(s.next_1d().to_bits(), sobol_burley::sample(5, 5, (key ^ (key >> 32)) as u32).to_bits());
        // Dimensions skipped with `next_u32` inside a block and across a block's end.
        let seed = (key ^ (key >> 32)) as u32;
        let mut s = SampleStream::sobol(key, 7);
        for d in 0..sobol_burley::NUM_DIMENSIONS {
            if d % 5 == 3 || d % 8 == 0 {
                s.next_u32();
            } else {
                assert_eq!(s.next_1d().to_bits(), sobol_burley::sample(7, d, seed).to_bits(), "dimension {d}");
            }
        }
    }

    /// The pixel positions [`SobolPixels::first_2d`] computes for sixteen pixels are each stream's first
    /// `next_2d`, bit for bit, over many pixels and samples; past 2¹⁶ samples it declines.
    #[test]
    fn sobol_first_pairs_lane_wise_equal_the_streams() {
        for sample in [0u32, 1, 2, 7, 31, 255, 4097, (1 << 16) - 1] {
            for first in (0..4096u64).step_by(LANES) {
                let keys: [u64; LANES] = std::array::from_fn(|i| pixel_key(sample.into(), first + i as u64));
                let [x, y] = SobolPixels::new(&keys).first_2d(sample).expect("a sample below 2¹⁶");
                for (i, &key) in keys.iter().enumerate() {
                    let want = SampleStream::sobol(key, sample).next_2d();
                    assert_eq!((x[i].to_bits(), y[i].to_bits()), (want.x.to_bits(), want.y.to_bits()), "{sample} {i}");
                }
            }
        }
        assert_eq!(SobolPixels::new(&[0; LANES]).first_2d(1 << 16), None);
    }

    /// `next_n` draws what as many `next_1d` draw, from any dimension, across blocks, for both kinds of
    /// stream.
    #[test]
    fn runs_of_numbers_draw_what_single_dimensions_draw() {
        for sobol in [true, false] {
            for start in 0..10 {
                let key = pixel_key(4, 9);
                let mut runs = if sobol { SampleStream::sobol(key, 3) } else { SampleStream::for_pixel(key, 3) };
                let mut singles = runs.clone();
                for _ in 0..start {
                    runs.next_1d();
                    singles.next_1d();
                }
                for _ in 0..12 {
                    let six: [f32; 6] = runs.next_n();
                    let three: [f32; 3] = runs.next_n();
                    let want: Vec<u32> = (0..9).map(|_| singles.next_1d().to_bits()).collect();
                    assert_eq!(six.iter().chain(&three).map(|x| x.to_bits()).collect::<Vec<_>>(), want);
                }
            }
        }
    }

    /// The closed forms of dimensions 0 and 1 are the sequence's, for every index the sequence reads
    /// (its top 16 bits), whatever the low bits.
    #[test]
    fn first_two_dimensions_need_no_tables() {
        for first in (0..1u32 << 16).step_by(LANES) {
            let index: [u32; LANES] = std::array::from_fn(|i| ((first + i as u32) << 16) | (i as u32 * 0x1357));
            let [d0, d1] = first_dimensions_rev(u32x16::new(index));
            for (i, &x) in index.iter().enumerate() {
                assert_eq!(d0.to_array()[i], sobol_burley::parts::sobol_rev(x, 0), "index {x:#x}");
                assert_eq!(d1.to_array()[i], sobol_burley::parts::sobol_rev(x, 1), "index {x:#x}");
            }
        }
    }

    #[test]
    fn lane_wise_bit_operations_equal_the_scalar_ones() {
        use sobol_burley::parts;
        let mut s = SampleStream::new(3, 4, 5);
        for _ in 0..1000 {
            let (a, b): ([u32; 8], [u32; 8]) =
                (std::array::from_fn(|_| s.next_u32()), std::array::from_fn(|_| s.next_u32()));
            let (va, vb) = (u32x8::new(a), u32x8::new(b));
            assert_eq!(hash(va).to_array(), a.map(parts::hash));
            assert_eq!(reverse_bits(va).to_array(), a.map(u32::reverse_bits));
            assert_eq!(
                owen_scramble_rev(va, vb).to_array(),
                std::array::from_fn(|i| parts::owen_scramble_rev(a[i], b[i]))
            );
        }
    }

    /// The first `n` numbers of dimensions `dims` of one pixel's Sobol samples.
    fn sobol_points(key: u64, n: u32, dims: &[usize]) -> Vec<Vec<f32>> {
        let last = dims.iter().copied().max().unwrap();
        (0..n)
            .map(|i| {
                let mut s = SampleStream::sobol(key, i);
                let all: Vec<f32> = (0..=last).map(|_| s.next_1d()).collect();
                dims.iter().map(|&d| all[d]).collect()
            })
            .collect()
    }

    /// The smallest t for which 2ᵐ points in [0, 1)² form a (t, m, 2)-net: every elementary box of
    /// area 2ᵗ⁻ᵐ (2ᵏ × 2ᵐ⁻ᵗ⁻ᵏ cells) holds exactly 2ᵗ of them.
    fn net_quality(points: &[Vec<f32>]) -> u32 {
        let m = points.len().trailing_zeros();
        (0..=m)
            .find(|&t| {
                (0..=m - t).all(|kx| {
                    let (nx, ny) = (1u32 << kx, 1u32 << (m - t - kx));
                    let mut cells = vec![0u32; (nx * ny) as usize];
                    for p in points {
                        cells[((p[1] * ny as f32) as u32 * nx + (p[0] * nx as f32) as u32) as usize] += 1;
                    }
                    cells.iter().all(|&c| c == 1 << t)
                })
            })
            .unwrap()
    }

    /// Within one pixel, the dimensions next-event estimation takes at the first vertex (2, 3) are
    /// stratified as (1, m, 2)-nets (16 and 256 samples), and neither is correlated with the pixel
    /// position (0, 1): a pixel whose silhouette makes the position decide whether a light sample
    /// counts still sees its light samples spread evenly over each part of the pixel.
    #[test]
    fn sobol_light_dimensions_are_stratified_and_independent_of_the_pixel_position() {
        let mut worst_correlation = 0.0f64;
        for pixel in 0..50u64 {
            let key = pixel_key(11, pixel);
            for n in [16u32, 256] {
                let t = net_quality(&sobol_points(key, n, &[2, 3]));
                assert!(t <= 1, "pixel {pixel}: {n} points of dimensions (2, 3) form a ({t}, m, 2)-net only");
            }
            let points = sobol_points(key, 256, &[0, 1, 2, 3]);
            for (a, b) in [(0, 2), (0, 3), (1, 2), (1, 3)] {
                // 12 E[(x − ½)(y − ½)] is the correlation of two uniform numbers; over 256 independent
                // pairs its standard deviation is 1/16.
                let c = points.iter().map(|p| (f64::from(p[a]) - 0.5) * (f64::from(p[b]) - 0.5)).sum::<f64>() * 12.0
                    / 256.0;
                worst_correlation = worst_correlation.max(c.abs());
            }
        }
        // Independent numbers reach 0.16 over these 200 pairs of dimensions (and form (4, 4, 2)- and
        // (8, 8, 2)-nets only); Sobol's stay at 0.013.
        assert!(worst_correlation < 0.03, "correlation {worst_correlation} between the pixel and light dimensions");
    }

    /// Randomised QMC is unbiased because each sample, over the random scrambles, is uniform in the
    /// unit cube: sample i of many pixels (each its own scramble) fills 4⁴ cells of the pixel and
    /// light dimensions (0, 1, 2, 3), and of the pixel and first BSDF dimensions (0, 1, 6, 7), evenly
    /// (χ² with 255 degrees of freedom: mean 255, standard deviation 22.6).
    #[test]
    fn sobol_samples_are_uniform_over_the_scrambles() {
        let count = 4096u64;
        for index in [0u32, 1, 77, 255] {
            for dims in [[0usize, 1, 2, 3], [0, 1, 6, 7]] {
                let mut cells = vec![0u32; 256];
                for pixel in 0..count {
                    let mut s = SampleStream::sobol(pixel_key(5, pixel), index);
                    let all: Vec<f32> = (0..8).map(|_| s.next_1d()).collect();
                    let cell = dims.iter().fold(0usize, |acc, &d| acc * 4 + (all[d] * 4.0) as usize);
                    cells[cell] += 1;
                }
                let expected = count as f64 / 256.0;
                let chi2 = cells.iter().map(|&c| (f64::from(c) - expected).powi(2) / expected).sum::<f64>();
                assert!(chi2 < 255.0 + 6.0 * 22.6, "sample {index}, dimensions {dims:?}: χ² = {chi2:.0}");
            }
        }
    }

    /// Past the Sobol table the numbers are independent from sample to sample: one pixel's samples
    /// must not share them (they did, the fallback hashing the pixel's key without the sample index,
    /// so that every sample of a pixel took the same numbers from dimension 256 on — a path's
    /// 37th bounce, or the 128th light of the direct integrator).
    #[test]
    fn sobol_dimensions_past_the_table_differ_between_samples() {
        let key = pixel_key(1, 5);
        let n = 256;
        let deep: Vec<f32> = (0..n)
            .map(|i| {
                let mut s = SampleStream::sobol(key, i);
                for _ in 0..sobol_burley::NUM_DIMENSIONS + 40 {
                    s.next_1d();
                }
                s.next_1d()
            })
            .collect();
        let mut sorted = deep.clone();
        sorted.sort_by(f32::total_cmp);
        sorted.dedup();
        assert!(sorted.len() > n as usize - 4, "{} distinct values of {n}", sorted.len());
        // Mean of U(0,1) over n samples: standard error 1/sqrt(12 n) ≈ 0.018; allow 5 σ.
        let mean = deep.iter().map(|&x| f64::from(x)).sum::<f64>() / f64::from(n);
        assert!((mean - 0.5).abs() < 0.09, "mean {mean}");
    }

    #[test]
    fn permute_is_a_permutation() {
        for len in [1u32, 2, 7, 32, 33, 100] {
            for pattern in [0u32, 1, 0xdead_beef] {
                let mut seen: Vec<u32> = (0..len).map(|i| permute(i, len, pattern)).collect();
                seen.sort_unstable();
                assert_eq!(seen, (0..len).collect::<Vec<_>>());
            }
        }
    }

    #[test]
    fn strata_cover_each_cell_once() {
        for spp in [1u32, 4, 8, 32, 7, 36, 64, 12] {
            let strata = PixelStrata::new(spp);
            assert_eq!(strata.nx * strata.ny, spp);
            let mut cells = vec![0; spp as usize];
            for i in 0..spp {
                let p = strata.position(i, 99, Vec2::splat(0.5));
                let cx = (p.x * strata.nx as f32) as u32;
                let cy = (p.y * strata.ny as f32) as u32;
                cells[(cy * strata.nx + cx) as usize] += 1;
            }
            assert!(cells.iter().all(|&c| c == 1), "spp {spp}: {cells:?}");
        }
        assert_eq!(PixelStrata::new(32), PixelStrata { nx: 8, ny: 4, shift: Some(3) });
    }
}
