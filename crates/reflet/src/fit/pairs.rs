//! The direction pairs a fit compares the model and the target at: stratified in MERL's own index space.
//!
//! One jittered point per cell of an n_h × n_d × n_φ grid over (u = √(θh/(π/2)), θd, φd ∈ [0, 2π)), the
//! half vector's azimuth φh drawn at random (it matters only to anisotropic models), turned into (wo, wi)
//! by [`HalfDiff::directions`]; pairs with either direction beyond `max_theta` from the normal are left
//! out. The points are as dense as a MERL table's entries, where they are (most near the highlight): the
//! loss weighs the configurations as a fit to the table's entries does (Ngan et al. 2005). The jitter is
//! a hash of the seed and the cell, so the set is the same on every run and any number of threads.

use crate::bsdf::measured::HalfDiff;
use crate::sampling::{mix64, u32_to_unit_f32};
use glam::Vec3;
use std::f32::consts::{FRAC_PI_2, PI, TAU};

/// A pair of directions in the shading frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pair {
    /// Toward the viewer.
    pub wo: Vec3,
    /// Toward the light.
    pub wi: Vec3,
}

/// The stratified pairs of an `n_h × n_d × n_phi` grid, both directions within `max_theta` (radians) of
/// the normal.
pub fn stratified(n_h: usize, n_d: usize, n_phi: usize, max_theta: f32, seed: u64) -> Vec<Pair> {
    let min_cos = max_theta.cos();
    let mut pairs = Vec::with_capacity(n_h * n_d * n_phi / 2);
    let mut cell = 0u64;
    for a in 0..n_h {
        for b in 0..n_d {
            for c in 0..n_phi {
                let k = mix64(mix64(seed) ^ cell);
                cell += 1;
                let r = |i: u64| u32_to_unit_f32((mix64(k ^ i.wrapping_mul(0x9e37_79b9_7f4a_7c15)) >> 32) as u32);
                let u = (a as f32 + r(1)) / n_h as f32;
                let angles = HalfDiff {
                    theta_h: u * u * FRAC_PI_2,
                    theta_d: (b as f32 + r(2)) / n_d as f32 * FRAC_PI_2,
                    phi_d: (c as f32 + r(3)) / n_phi as f32 * TAU - PI,
                };
                let (wo, wi) = angles.directions(r(4) * TAU);
                if wo.z >= min_cos && wi.z >= min_cos {
                    pairs.push(Pair { wo: wo.normalize(), wi: wi.normalize() });
                }
            }
        }
    }
    pairs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_are_within_the_angle_and_the_same_every_time() {
        let p = stratified(8, 8, 8, 80f32.to_radians(), 3);
        assert!(p.len() > 100 && p.len() < 512, "{}", p.len());
        assert!(p.iter().all(|q| q.wo.z >= 80f32.to_radians().cos() - 1e-6 && q.wi.z >= 0.17));
        assert_eq!(p, stratified(8, 8, 8, 80f32.to_radians(), 3));
        assert_ne!(p, stratified(8, 8, 8, 80f32.to_radians(), 4));
    }
}
