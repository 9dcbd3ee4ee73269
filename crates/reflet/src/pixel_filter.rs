//! Pixel reconstruction filters, by filter importance sampling (Ernst, Stamminger & Greiner 2006,
//! "Filter Importance Sampling"; pbrt-v4 §8.8): a sample's position around its pixel's centre is drawn in
//! proportion to the filter, and the sample counts with weight 1 in its own pixel only. For a filter that
//! is never negative (box, tent, Gaussian) a pixel's expected value is then the filter-weighted image,
//! what splatting each sample into its neighbours with normalised weights (Mitsuba's film) converges to,
//! without weights or neighbours: the film stays a plain per-pixel mean, the same for any thread count.
//!
//! The filters are separable, `f(x, y) = f(x) f(y)`, and are Mitsuba 3's: a tent `max(0, 1 − |x|/r)`, and
//! a Gaussian of standard deviation σ cut at r = 4σ and shifted to reach 0 there,
//! `max(0, exp(−x²/2σ²) − exp(−r²/2σ²))` (`src/rfilters/{tent,gaussian}.cpp`).

use crate::distribution::Distribution1D;
use glam::Vec2;
use std::sync::OnceLock;

/// A pixel filter: where around its pixel's centre a sample is placed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum PixelFilter {
    /// Uniform over the pixel: the filter reflet always had.
    #[default]
    Box,
    /// Linear falloff to zero at `radius` pixels from the centre (Mitsuba's default radius: 1).
    Tent {
        /// Where it reaches 0, in pixels (> 0).
        radius: f32,
    },
    /// A Gaussian cut at 4 standard deviations (Mitsuba's default filter, σ = 0.5 pixel).
    Gaussian {
        /// Standard deviation, in pixels (> 0).
        stddev: f32,
    },
}

/// Where Mitsuba cuts its Gaussian, in standard deviations.
const GAUSSIAN_CUT: f32 = 4.0;

/// Bins of the tabulated Gaussian: the sampled density is the profile averaged over bins of 8σ/BINS
/// (1/128 pixel for σ = 0.5), far below what a pixel's mean can show.
const BINS: usize = 1024;

impl PixelFilter {
    /// How far from the pixel's centre the filter reaches, in pixels.
    pub fn radius(self) -> f32 {
        match self {
            PixelFilter::Box => 0.5,
            PixelFilter::Tent { radius } => radius,
            PixelFilter::Gaussian { stddev } => GAUSSIAN_CUT * stddev,
        }
    }

    /// The one-dimensional profile at `x` pixels from the centre, unnormalised.
    pub fn profile(self, x: f32) -> f32 {
        match self {
            PixelFilter::Box => f32::from(u8::from(x.abs() <= 0.5)),
            PixelFilter::Tent { radius } => (1.0 - x.abs() / radius).max(0.0),
            PixelFilter::Gaussian { stddev } => gaussian(x / stddev),
        }
    }

    /// The position of a sample relative to its pixel's corner, from two uniform numbers in [0, 1)²:
    /// `u` itself for the box, else distributed as the filter around (0.5, 0.5), one axis per number.
    #[inline]
    pub fn offset(self, u: Vec2) -> Vec2 {
        let warp = |t: f32| match self {
            PixelFilter::Box => t,
            // The tent's inverse distribution function, in closed form.
            PixelFilter::Tent { radius } => {
                0.5 + radius * if t < 0.5 { (2.0 * t).sqrt() - 1.0 } else { 1.0 - (2.0 * (1.0 - t)).sqrt() }
            }
            // The Gaussian's shape does not depend on σ: one table in units of σ serves every filter.
            PixelFilter::Gaussian { stddev } => {
                0.5 + stddev * GAUSSIAN_CUT * (2.0 * unit_gaussian().sample_continuous(t).0 - 1.0)
            }
        };
        Vec2::new(warp(u.x), warp(u.y))
    }
}

/// Mitsuba's Gaussian in units of σ: exp(−t²/2) − exp(−8), 0 beyond t = ±4.
fn gaussian(t: f32) -> f32 {
    let cut = GAUSSIAN_CUT * GAUSSIAN_CUT;
    ((-0.5 * t * t).exp() - (-0.5 * cut).exp()).max(0.0)
}

/// The Gaussian of unit σ tabulated over [−4, 4]: each bin's weight is its integral (Simpson's rule).
fn unit_gaussian() -> &'static Distribution1D {
    static TABLE: OnceLock<Distribution1D> = OnceLock::new();
    TABLE.get_or_init(|| {
        let weights: Vec<f32> = (0..BINS)
            .map(|i| {
                let t = |f: f32| GAUSSIAN_CUT * (2.0 * (i as f32 + f) / BINS as f32 - 1.0);
                (gaussian(t(0.0)) + 4.0 * gaussian(t(0.5)) + gaussian(t(1.0))) / 6.0
            })
            .collect();
        Distribution1D::new(&weights)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fraction of `n` stratified samples of one axis falling in each of `bins` equal bins of
    /// [0.5 − r, 0.5 + r], beside the profile's own integral over each bin (numerical, fine midpoints).
    fn histogram(kind: PixelFilter, bins: usize, n: usize) -> (Vec<f64>, Vec<f64>) {
        let filter = kind;
        let r = f64::from(kind.radius());
        let mut counts = vec![0.0; bins];
        for i in 0..n {
            let u = (i as f32 + 0.5) / n as f32;
            let x = f64::from(filter.offset(Vec2::new(u, 0.5)).x);
            let bin = (((x - 0.5 + r) / (2.0 * r)) * bins as f64).floor();
            assert!((0.0..bins as f64).contains(&bin), "{kind:?}: offset {x} outside the filter's support");
            counts[bin as usize] += 1.0 / n as f64;
        }
        let fine = 200;
        let mut expected: Vec<f64> = (0..bins)
            .map(|b| {
                (0..fine)
                    .map(|k| {
                        let x = -r + 2.0 * r * (b as f64 + (k as f64 + 0.5) / fine as f64) / bins as f64;
                        f64::from(kind.profile(x as f32))
                    })
                    .sum::<f64>()
            })
            .collect();
        let total: f64 = expected.iter().sum();
        expected.iter_mut().for_each(|e| *e /= total);
        (counts, expected)
    }

    #[test]
    fn samples_follow_each_filter() {
        for kind in [
            PixelFilter::Tent { radius: 1.0 },
            PixelFilter::Tent { radius: 1.5 },
            PixelFilter::Gaussian { stddev: 0.5 },
            PixelFilter::Gaussian { stddev: 0.3 },
        ] {
            let (got, want) = histogram(kind, 32, 1 << 16);
            for (b, (g, w)) in got.iter().zip(&want).enumerate() {
                assert!((g - w).abs() < 2e-3, "{kind:?} bin {b}: {g} against {w}");
            }
        }
    }

    #[test]
    fn offsets_have_the_filters_moments() {
        // A tent of radius r has mean 0 and variance r²/6.
        let moments = |kind: PixelFilter| {
            let filter = kind;
            let n = 1 << 16;
            let xs: Vec<f64> =
                (0..n).map(|i| f64::from(filter.offset(Vec2::splat((i as f32 + 0.5) / n as f32)).x) - 0.5).collect();
            let mean = xs.iter().sum::<f64>() / n as f64;
            (mean, xs.iter().map(|x| x * x).sum::<f64>() / n as f64)
        };
        let (mean, var) = moments(PixelFilter::Tent { radius: 1.2 });
        assert!(mean.abs() < 1e-4 && (var - 1.44 / 6.0).abs() < 1e-3, "tent: {mean} {var}");
        let (mean, var) = moments(PixelFilter::Gaussian { stddev: 0.5 });
        // The shifted profile g − c, g = exp(−x²/2σ²), c = e⁻⁸, on [−4σ, 4σ]: its variance
        // ∫x²(g − c) / ∫(g − c) by the midpoint rule, for σ = 0.5.
        let c = (-8.0f64).exp();
        let (mut num, mut den) = (0.0, 0.0);
        let steps = 100_000;
        for k in 0..steps {
            let x = -2.0 + 4.0 * (k as f64 + 0.5) / steps as f64;
            let g = (-x * x / 0.5).exp() - c;
            num += x * x * g;
            den += g;
        }
        assert!(mean.abs() < 1e-4 && (var - num / den).abs() < 1e-3, "gaussian: {mean} {var} against {}", num / den);
    }

    #[test]
    fn the_box_is_the_pixel() {
        assert_eq!(PixelFilter::default().offset(Vec2::new(0.25, 0.75)), Vec2::new(0.25, 0.75));
        assert_eq!(PixelFilter::Box.radius(), 0.5);
    }
}
