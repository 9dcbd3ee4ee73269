//! Deterministic random numbers: a sample's numbers depend only on (seed, pixel, sample index,
//! dimension), never on the thread or the order in which pixels are rendered.
//!
//! Two sequences: independent numbers (a hash of the four), or an Owen-scrambled Sobol sequence per
//! pixel (Burley 2020, "Practical Hash-based Owen Scrambling", JCGT 9(4), through the `sobol_burley`
//! crate), whose every power-of-two prefix is stratified in each pair of dimensions, so that estimates
//! converge faster than with independent numbers.

use glam::Vec2;

/// The 64-bit finaliser of SplitMix64 (Steele, Lea & Flood 2014, "Fast Splittable Pseudorandom Number
/// Generators"): a bijective mix whose output bits all depend on all input bits.
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A `u32` in [0, 2³²) → an `f32` in [0, 1), using the top 24 bits so that 1.0 is never returned.
#[inline]
pub fn u32_to_unit_f32(x: u32) -> f32 {
    (x >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
}

/// The key of pixel `pixel` (row-major index) under the render seed `seed`, from which all its samples'
/// random numbers derive.
#[inline]
pub fn pixel_key(seed: u64, pixel: u64) -> u64 {
    mix64(mix64(seed) ^ pixel)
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
/// A Sobol stream computes its dimensions four at a time (`sobol_burley::sample_4d`, which gives exactly
/// the values of four calls of `sample` in about the time of one) and hands them out one by one.
#[derive(Clone, Debug)]
pub struct SampleStream {
    key: u64,
    dimension: u32,
    /// `Some(index)` for a Sobol stream.
    sobol_index: Option<u32>,
    /// The values of the set of four Sobol dimensions `4 · set.0 … 4 · set.0 + 3`.
    set: (u32, [f32; 4]),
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
        SampleStream { key: mix64(key ^ u64::from(sample)), dimension: 0, sobol_index: None, set: (u32::MAX, [0.0; 4]) }
    }

    /// The Sobol stream of sample `sample` of the pixel whose [`pixel_key`] is `key`. Samples past
    /// 2¹⁶ per pixel, and dimensions past the sequence's table, fall back to independent numbers.
    #[inline]
    pub fn sobol(key: u64, sample: u32) -> Self {
        let mut s = Self::for_pixel(key, sample);
        s.key = key;
        s.sobol_index = (sample < (1 << 16)).then_some(sample);
        if s.sobol_index.is_none() {
            s.key = mix64(key ^ u64::from(sample));
        }
        s
    }

    /// The next dimension's 32 random bits.
    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        let d = u64::from(self.dimension);
        self.dimension += 1;
        (mix64(self.key ^ d.wrapping_mul(0x9e37_79b9_7f4a_7c15)) >> 32) as u32
    }

    /// The next dimension as a number in [0, 1).
    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        match self.sobol_index {
            Some(index) if self.dimension < sobol_burley::NUM_DIMENSIONS => {
                let d = self.dimension;
                self.dimension += 1;
                if self.set.0 != d >> 2 {
                    self.set = (d >> 2, sobol_burley::sample_4d(index, d >> 2, (self.key ^ (self.key >> 32)) as u32));
                }
                self.set.1[(d & 3) as usize]
            }
            _ => u32_to_unit_f32(self.next_u32()),
        }
    }

    /// The next two dimensions.
    #[inline]
    pub fn next_2d(&mut self) -> Vec2 {
        Vec2::new(self.next_1d(), self.next_1d())
    }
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
            Some(shift) => {
                let cell = (index ^ pixel_key) & (count - 1);
                (cell & (self.nx - 1), cell >> shift)
            }
            None => {
                let cell = permute(index % count, count, pixel_key);
                (cell % self.nx, cell / self.nx)
            }
        };
        Vec2::new((cx as f32 + u.x) / self.nx as f32, (cy as f32 + u.y) / self.ny as f32)
            .min(Vec2::splat(1.0 - f32::EPSILON / 2.0))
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

    /// Four dimensions at a time give exactly the values of one at a time, whatever the order of calls.
    #[test]
    fn sobol_sets_of_four_equal_single_dimensions() {
        for sample in [0u32, 1, 7, 1000, 65_535] {
            let key = pixel_key(3, 17);
            let mut s = SampleStream::sobol(key, sample);
            let seed = (s.key ^ (s.key >> 32)) as u32;
            for d in 0..sobol_burley::NUM_DIMENSIONS {
                assert_eq!(s.next_1d(), sobol_burley::sample(sample, d, seed), "sample {sample} dimension {d}");
            }
            // Past the table: independent numbers, as before.
            assert!((0.0..1.0).contains(&s.next_1d()));
        }
        // A dimension skipped with next_u32 does not leave a stale set behind.
        let mut s = SampleStream::sobol(pixel_key(1, 2), 5);
        let seed = (s.key ^ (s.key >> 32)) as u32;
        for _ in 0..5 {
            s.next_u32();
        }
        assert_eq!(s.next_1d(), sobol_burley::sample(5, 5, seed));
    }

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
