//! Importance sampling of a tabulated BRDF: half vectors drawn from distributions tabulated once per
//! outgoing angle, mixed with the cosine hemisphere.
//!
//! For each of [`NODES`] angles θo (0° to 89°) a piecewise-constant density over the half vector's
//! (u, φ) — u = √(θh/(π/2)), MERL's own non-linear θh axis, which puts [`U_CELLS`] cells where narrow
//! highlights need them, and φ the half vector's azimuth from wo's plane, [`PHI_CELLS`] cells over
//! [0, π] mirrored to [−π, 0] (an isotropic BRDF is symmetric about the plane of wo; a measured one almost
//! is, and the density need not be exact, only known) — is proportional to
//!
//! Y(f(wo, wi)) cos θi · |∂ωi/∂(u, φ)|,  |∂ωi/∂ωh| = 4 (wo·h),  |∂ωh/∂(u, φ)| = sin θh · π u,
//!
//! the luminance of f cos θi carried into (u, φ), averaged over 2 × 2 points per cell. The half vector
//! is drawn from it and wi = reflect(wo, h) (Pharr, Jakob & Humphreys 2023, §9.6: the half-vector
//! change of variables). For a θo between two nodes, one of them is chosen at random with the linear
//! interpolation's weights (so the density is continuous in θo); with probability [`DEFENSIVE`] wi is
//! drawn from the cosine hemisphere instead, so that the density is positive wherever f is (where a cell
//! averaged to nothing, or at angles the nodes miss). The density of wi is the mixture's, exactly:
//!
//! pdf(wi) = c cos θi / π + (1 − c) [(1 − t) q_k(u, φ) + t q_k+1(u, φ)] / (2π · π u sin θh · 4 wo·h).

use super::table::{HalfDiff, HalfDiffTable};
use crate::color::luminance;
use crate::distribution::Distribution2D;
use crate::math::{cosine_hemisphere_pdf, square_to_cosine_hemisphere};
use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_PI_2, PI};

/// Outgoing angles tabulated, θo = 0°, …, 89° evenly.
pub const NODES: usize = 32;
/// Cells along u = √(θh/(π/2)).
pub const U_CELLS: usize = 90;
/// Cells along the half vector's azimuth from wo's plane, over [0, π].
pub const PHI_CELLS: usize = 32;
/// The probability of drawing wi from the cosine hemisphere.
pub const DEFENSIVE: f32 = 0.1;
/// The largest θo tabulated (at 90° the viewer sees nothing).
const LAST_THETA: f32 = 89.0 * PI / 180.0;

/// The sampling tables of one tabulated BRDF.
#[derive(Clone, Debug, PartialEq)]
pub struct HalfVectorSampler {
    /// One (φ/π, u) distribution per node (rows: u, columns: φ/π).
    nodes: Vec<Distribution2D>,
}

/// wo's azimuthal frame: the tangents (cos φo, sin φo, 0) and (−sin φo, cos φo, 0).
#[inline]
fn azimuth_frame(wo: Vec3) -> (Vec3, Vec3) {
    let s = (wo.x * wo.x + wo.y * wo.y).sqrt();
    let (c, s) = if s > 1e-7 { (wo.x / s, wo.y / s) } else { (1.0, 0.0) };
    (Vec3::new(c, s, 0.0), Vec3::new(-s, c, 0.0))
}

/// The node below θo and the weight t of the one above.
#[inline]
fn node_of(cos_theta_o: f32) -> (usize, f32) {
    let theta = cos_theta_o.clamp(-1.0, 1.0).acos().min(LAST_THETA);
    let x = theta / LAST_THETA * (NODES - 1) as f32;
    let k = (x as usize).min(NODES - 2);
    (k, (x - k as f32).clamp(0.0, 1.0))
}

/// ∂ωh/∂(u, φ) = π u sin θh at u, and θh.
#[inline]
fn half_jacobian(u: f32) -> (f32, f32) {
    let theta_h = u * u * FRAC_PI_2;
    (PI * u * theta_h.sin(), theta_h)
}

impl HalfVectorSampler {
    /// The tables of `table` (luminance of f cos θi over the half vector, per node).
    pub fn new(table: &HalfDiffTable) -> Self {
        use rayon::prelude::*;
        let nodes = (0..NODES)
            .into_par_iter()
            .map(|k| {
                let theta_o = k as f32 / (NODES - 1) as f32 * LAST_THETA;
                let wo = Vec3::new(theta_o.sin(), 0.0, theta_o.cos());
                let mut w = vec![0.0f32; U_CELLS * PHI_CELLS];
                for (row, weights) in w.chunks_mut(PHI_CELLS).enumerate() {
                    for (col, cell) in weights.iter_mut().enumerate() {
                        let mut sum = 0.0;
                        for (a, b) in [(0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)] {
                            let u = (row as f32 + a) / U_CELLS as f32;
                            let phi = (col as f32 + b) / PHI_CELLS as f32 * PI;
                            sum += density_in_u_phi(table, wo, u, phi);
                        }
                        *cell = sum * 0.25;
                    }
                }
                Distribution2D::new(&w, PHI_CELLS, U_CELLS)
            })
            .collect();
        HalfVectorSampler { nodes }
    }

    /// Bytes held (approximately: the distributions' weights and cumulative sums).
    pub fn bytes(&self) -> usize {
        // Per row: PHI_CELLS weights and PHI_CELLS + 1 sums; the marginal likewise over the rows.
        let per_node = U_CELLS * (2 * PHI_CELLS + 1) + 2 * U_CELLS + 1;
        self.nodes.len() * per_node * std::mem::size_of::<f32>()
    }

    /// Draws wi given wo above the surface; `None` when the reflected direction is below it.
    #[inline]
    pub fn sample(&self, wo: Vec3, uc: f32, u: Vec2) -> Option<Vec3> {
        if uc < DEFENSIVE {
            return Some(square_to_cosine_hemisphere(u));
        }
        let uc = (uc - DEFENSIVE) / (1.0 - DEFENSIVE);
        let (k, t) = node_of(wo.z);
        let (node, uc) = if uc < 1.0 - t { (k, uc / (1.0 - t)) } else { (k + 1, (uc - (1.0 - t)) / t) };
        let (p, _) = self.nodes[node].sample(u);
        let phi = if uc < 0.5 { p.x * PI } else { -p.x * PI };
        let (_, theta_h) = half_jacobian(p.y);
        let (st, ct) = theta_h.sin_cos();
        let (sp, cp) = phi.sin_cos();
        let (e1, e2) = azimuth_frame(wo);
        let h = (st * cp) * e1 + (st * sp) * e2 + Vec3::new(0.0, 0.0, ct);
        let wi = 2.0 * wo.dot(h) * h - wo;
        (wi.z > 0.0).then_some(wi)
    }

    /// The solid-angle density of [`HalfVectorSampler::sample`] at wi, both directions above the
    /// surface.
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        let defensive = DEFENSIVE * cosine_hemisphere_pdf(wi.z);
        let sum = wo + wi;
        let len = sum.length();
        if len.is_nan() || len <= 1e-6 {
            return defensive;
        }
        let h = sum / len;
        let (e1, e2) = azimuth_frame(wo);
        let (hx, hy) = (h.dot(e1), h.dot(e2).abs());
        let sin_h = (hx * hx + hy * hy).sqrt();
        let theta_h = sin_h.atan2(h.z);
        let u = (theta_h / FRAC_PI_2).sqrt();
        let jacobian = 2.0 * PI * PI * u * sin_h * 4.0 * wo.dot(h);
        if jacobian.is_nan() || jacobian <= 0.0 {
            return defensive;
        }
        let at = Vec2::new((hy.atan2(hx) / PI).clamp(0.0, 1.0), u.min(1.0));
        let (k, t) = node_of(wo.z);
        let mut q = (1.0 - t) * self.nodes[k].pdf(at);
        if t > 0.0 {
            q += t * self.nodes[k + 1].pdf(at);
        }
        defensive + (1.0 - DEFENSIVE) * q / jacobian
    }
}

/// Y(f) cos θi |∂ωi/∂(u, φ)| at the half vector (u, φ) of wo in the xz-plane (constant factors left out).
fn density_in_u_phi(table: &HalfDiffTable, wo: Vec3, u: f32, phi: f32) -> f32 {
    let (jacobian, theta_h) = half_jacobian(u);
    let (st, ct) = theta_h.sin_cos();
    let (sp, cp) = phi.sin_cos();
    let h = Vec3::new(st * cp, st * sp, ct);
    let wi = 2.0 * wo.dot(h) * h - wo;
    if wi.z <= 0.0 {
        return 0.0;
    }
    let Some(angles) = HalfDiff::of(wo, wi) else { return 0.0 };
    luminance(table.eval(angles)).max(0.0) * wi.z * 4.0 * wo.dot(h) * jacobian
}
