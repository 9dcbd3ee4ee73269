//! Piecewise-constant distributions: sampling an index or a point in proportion to a tabulated
//! function, with the density of what was drawn (Pharr, Jakob & Humphreys 2023, "Physically Based
//! Rendering", 4th ed., §A.5). They choose a light by its power and a texel of an environment map by its
//! luminance.

use glam::Vec2;

/// A piecewise-constant density on [0, 1) with `n` equal cells, proportional to the given weights.
#[derive(Clone, Debug, PartialEq)]
pub struct Distribution1D {
    weights: Vec<f32>,
    /// cdf[i] = Σ_{j<i} w_j / Σ w, with cdf[0] = 0 and cdf[n] = 1.
    cdf: Vec<f32>,
    total: f32,
}

impl Distribution1D {
    /// The distribution of non-negative, finite `weights`; all-zero weights give the uniform one.
    pub fn new(weights: &[f32]) -> Self {
        assert!(!weights.is_empty(), "a distribution needs at least one cell");
        let clean: Vec<f32> = weights.iter().map(|&w| if w.is_finite() && w > 0.0 { w } else { 0.0 }).collect();
        let mut cdf = Vec::with_capacity(clean.len() + 1);
        cdf.push(0.0f32);
        let mut acc = 0.0f64;
        for &w in &clean {
            acc += f64::from(w);
            cdf.push(acc as f32);
        }
        let total = acc as f32;
        let n = clean.len() as f32;
        if total > 0.0 {
            for c in &mut cdf {
                *c /= total;
            }
        } else {
            for (i, c) in cdf.iter_mut().enumerate() {
                *c = i as f32 / n;
            }
        }
        *cdf.last_mut().unwrap() = 1.0;
        Distribution1D { weights: clean, cdf, total }
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.weights.len()
    }

    /// Whether there are no cells (never: `new` refuses that).
    pub fn is_empty(&self) -> bool {
        self.weights.is_empty()
    }

    /// Sum of the weights.
    pub fn total(&self) -> f32 {
        self.total
    }

    /// Probability of cell `i` when drawing an index.
    #[inline]
    pub fn probability(&self, i: usize) -> f32 {
        self.cdf[i + 1] - self.cdf[i]
    }

    /// Draws a cell index with probability ∝ weight; returns it, its probability, and `u` remapped to
    /// [0, 1) within the cell (so that one number can serve again).
    #[inline]
    pub fn sample_discrete(&self, u: f32) -> (usize, f32, f32) {
        let i = self.find(u);
        let p = self.probability(i);
        let remapped = if p > 0.0 { ((u - self.cdf[i]) / p).clamp(0.0, 1.0 - f32::EPSILON) } else { 0.0 };
        (i, p, remapped)
    }

    /// Draws a point x ∈ [0, 1) with density ∝ the weights; returns x, its density, and its cell.
    #[inline]
    pub fn sample_continuous(&self, u: f32) -> (f32, f32, usize) {
        let (i, p, within) = self.sample_discrete(u);
        let n = self.len() as f32;
        let x = ((i as f32 + within) / n).min(1.0 - f32::EPSILON);
        (x, p * n, i)
    }

    /// Density of the point x ∈ [0, 1).
    #[inline]
    pub fn pdf(&self, x: f32) -> f32 {
        let n = self.len();
        let i = ((x * n as f32) as usize).min(n - 1);
        self.probability(i) * n as f32
    }

    /// The cell i with cdf[i] ≤ u < cdf[i + 1], skipping empty cells.
    fn find(&self, u: f32) -> usize {
        let n = self.len();
        // partition_point over cdf[1..=n]: the first i with cdf[i + 1] > u.
        let i = self.cdf[1..].partition_point(|&c| c <= u);
        let mut i = i.min(n - 1);
        while i > 0 && self.probability(i) == 0.0 && self.cdf[i] >= u {
            i -= 1;
        }
        i
    }
}

/// A piecewise-constant density on [0, 1)², rows × columns cells, drawn as a marginal over rows and a
/// conditional over the chosen row's columns.
#[derive(Clone, Debug, PartialEq)]
pub struct Distribution2D {
    rows: Vec<Distribution1D>,
    marginal: Distribution1D,
}

impl Distribution2D {
    /// The distribution of `weights`, `width × height`, row-major (row = v, column = u).
    pub fn new(weights: &[f32], width: usize, height: usize) -> Self {
        assert_eq!(weights.len(), width * height, "weights and size differ");
        let rows: Vec<Distribution1D> = weights.chunks(width).map(Distribution1D::new).collect();
        let marginal = Distribution1D::new(&rows.iter().map(Distribution1D::total).collect::<Vec<_>>());
        Distribution2D { rows, marginal }
    }

    /// Draws a point (u, v) ∈ [0, 1)² and returns it with its density.
    #[inline]
    pub fn sample(&self, u: Vec2) -> (Vec2, f32) {
        let (v, pdf_v, row) = self.marginal.sample_continuous(u.y);
        let (x, pdf_u, _) = self.rows[row].sample_continuous(u.x);
        (Vec2::new(x, v), pdf_u * pdf_v)
    }

    /// Density of the point (u, v).
    #[inline]
    pub fn pdf(&self, p: Vec2) -> f32 {
        let h = self.rows.len();
        let row = ((p.y * h as f32) as usize).min(h - 1);
        self.marginal.pdf(p.y) * self.rows[row].pdf(p.x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::SampleStream;

    #[test]
    fn discrete_probabilities_follow_the_weights() {
        let d = Distribution1D::new(&[1.0, 0.0, 3.0, 4.0]);
        assert_eq!(d.total(), 8.0);
        let p: Vec<f32> = (0..4).map(|i| d.probability(i)).collect();
        assert_eq!(p, vec![0.125, 0.0, 0.375, 0.5]);
        // u just past each boundary lands in the next non-empty cell.
        assert_eq!(d.sample_discrete(0.0).0, 0);
        assert_eq!(d.sample_discrete(0.124).0, 0);
        assert_eq!(d.sample_discrete(0.126).0, 2);
        assert_eq!(d.sample_discrete(0.999).0, 3);
        // An empty cell is never drawn.
        for k in 0..1000 {
            assert_ne!(d.sample_discrete(k as f32 / 1000.0).0, 1);
        }
    }

    #[test]
    fn zero_weights_give_the_uniform_distribution() {
        let d = Distribution1D::new(&[0.0, 0.0]);
        assert_eq!(d.probability(0), 0.5);
        assert_eq!(d.pdf(0.7), 1.0);
    }

    #[test]
    fn continuous_density_integrates_to_one_and_matches_histograms() {
        let w = [0.5, 2.0, 0.0, 1.5, 4.0];
        let d = Distribution1D::new(&w);
        let integral: f32 = (0..1000).map(|i| d.pdf((i as f32 + 0.5) / 1000.0) / 1000.0).sum();
        assert!((integral - 1.0).abs() < 1e-4);
        let mut counts = [0u32; 5];
        let mut s = SampleStream::new(1, 2, 3);
        let n = 200_000;
        for _ in 0..n {
            let (x, pdf, cell) = d.sample_continuous(s.next_1d());
            assert_eq!(cell, (x * 5.0) as usize);
            assert!((pdf - d.pdf(x)).abs() < 1e-5);
            counts[cell] += 1;
        }
        for (i, &c) in counts.iter().enumerate() {
            let expected = f64::from(n) * f64::from(w[i]) / 8.0;
            // 5 standard deviations of a binomial count.
            let sd = (expected * (1.0 - f64::from(w[i]) / 8.0)).sqrt();
            assert!((f64::from(c) - expected).abs() <= 5.0 * sd + 1.0, "cell {i}: {c} vs {expected}");
        }
    }

    #[test]
    fn two_d_density_matches_the_weights_and_sampling() {
        let (w, h) = (4, 3);
        let weights: Vec<f32> = (0..w * h).map(|i| (i % 5) as f32).collect();
        let d = Distribution2D::new(&weights, w, h);
        let total: f32 = weights.iter().sum();
        for j in 0..h {
            for i in 0..w {
                let p = Vec2::new((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32);
                let expected = weights[j * w + i] / total * (w * h) as f32;
                assert!((d.pdf(p) - expected).abs() < 1e-5, "({i}, {j})");
            }
        }
        let mut s = SampleStream::new(4, 5, 6);
        for _ in 0..10_000 {
            let (p, pdf) = d.sample(s.next_2d());
            assert!(pdf > 0.0);
            assert!((pdf - d.pdf(p)).abs() < 1e-4 * pdf.max(1.0));
        }
    }
}
