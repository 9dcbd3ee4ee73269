//! An isotropic BRDF tabulated in Rusinkiewicz's half/difference angles, on the grid of the MERL
//! database, and its trilinear interpolation.
//!
//! Rusinkiewicz 1998, "A New Change of Variables for Efficient BRDF Representation": the half vector
//! h = (wi + wo)/|wi + wo| has angles (θh, φh); the difference vector d is wi seen from a frame in which h
//! is the pole, d = R_y(−θh) R_z(−φh) wi, with angles (θd, φd). An isotropic BRDF does not depend on φh.
//! Swapping wi and wo keeps h and θd and turns φd into φd + π, so a reciprocal BRDF is a function of φd
//! modulo π: the table covers φd ∈ [0, π).
//!
//! The grid is MERL's (Matusik et al. 2003, "A Data-Driven Reflectance Model", and the database's
//! reference reader `BRDFRead.cpp`): 90 θh × 90 θd × 180 φd entries, entry (i, j, k) at
//! θh = (i/90)² · 90°, θd = j · 1°, φd = k · 1°. The θh axis is non-linear, dense near θh = 0 where
//! highlights are narrow. The reference reader rounds a direction down to the entry below it; here the
//! entries are the nodes of a trilinear interpolation in the index coordinates
//! (90 √(θh/(π/2)), θd/1°, φd/1°), clamped at θh, θd ≥ 89 entries' worth and periodic in φd (φd = π is
//! φd = 0). Entries without data (MERL's negative values, configurations its gonioreflectometer could not
//! reach) are left out of the interpolation, the weights of the others renormalised; a point all of whose
//! neighbours lack data evaluates to 0.

use crate::color::Rgb;
use glam::Vec3;
use std::f32::consts::{FRAC_PI_2, PI};

/// Entries along θh.
pub const THETA_H: usize = 90;
/// Entries along θd.
pub const THETA_D: usize = 90;
/// Entries along φd ∈ [0, π).
pub const PHI_D: usize = 180;
/// Entries in one channel.
pub const ENTRIES: usize = THETA_H * THETA_D * PHI_D;

/// The half/difference angles (θh, θd, φd) of a pair of directions, radians; φd ∈ (−π, π].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HalfDiff {
    /// The half vector's angle from the normal, [0, π/2] for directions above the surface.
    pub theta_h: f32,
    /// The angle between wi (or wo) and the half vector, [0, π/2].
    pub theta_d: f32,
    /// The azimuth of the difference vector about the half vector.
    pub phi_d: f32,
}

impl HalfDiff {
    /// The angles of (wo, wi), computed from whichever of the two comes first in a fixed order (so that
    /// `of(a, b)` and `of(b, a)` give the same angles bit for bit: the table's reciprocity is exact).
    /// `None` when wo = −wi (no half vector).
    #[inline]
    pub fn of(wo: Vec3, wi: Vec3) -> Option<HalfDiff> {
        let sum = wo + wi;
        let len2 = sum.length_squared();
        if len2.is_nan() || len2 <= 1e-12 {
            return None;
        }
        let h = sum / len2.sqrt();
        let w = if (wi.z, wi.x, wi.y) >= (wo.z, wo.x, wo.y) { wi } else { wo };
        // θh by atan2, accurate near the pole where acos(h.z) loses the highlight's detail in f32.
        let sin_h = (h.x * h.x + h.y * h.y).sqrt();
        let theta_h = sin_h.atan2(h.z);
        let (cos_ph, sin_ph) = if sin_h > 1e-7 { (h.x / sin_h, h.y / sin_h) } else { (1.0, 0.0) };
        // R_z(−φh) w, then R_y(−θh).
        let a = w.x * cos_ph + w.y * sin_ph;
        let b = -w.x * sin_ph + w.y * cos_ph;
        let dx = a * h.z - w.z * sin_h;
        let dz = a * sin_h + w.z * h.z;
        let theta_d = (dx * dx + b * b).sqrt().atan2(dz);
        Some(HalfDiff { theta_h, theta_d, phi_d: b.atan2(dx) })
    }

    /// The directions (wo, wi) of the angles, with the half vector at azimuth `phi_h`: the inverse of
    /// [`HalfDiff::of`] (up to which of the pair was used there).
    pub fn directions(&self, phi_h: f32) -> (Vec3, Vec3) {
        let (st, ct) = self.theta_h.sin_cos();
        let (sp, cp) = phi_h.sin_cos();
        let (sd, cd) = self.theta_d.sin_cos();
        let (spd, cpd) = self.phi_d.sin_cos();
        let d = Vec3::new(sd * cpd, sd * spd, cd);
        // R_z(φh) R_y(θh) d.
        let x = d.x * ct + d.z * st;
        let z = -d.x * st + d.z * ct;
        let wi = Vec3::new(x * cp - d.y * sp, x * sp + d.y * cp, z);
        let h = Vec3::new(st * cp, st * sp, ct);
        let wo = 2.0 * wi.dot(h) * h - wi;
        (wo, wi)
    }
}

/// The continuous θh index coordinate 90 √(θh / (π/2)) of MERL's non-linear axis.
#[inline]
pub fn theta_h_coordinate(theta_h: f32) -> f32 {
    THETA_H as f32 * (theta_h.max(0.0) / FRAC_PI_2).sqrt()
}

/// θh of entry coordinate `x` (the inverse of [`theta_h_coordinate`]).
#[inline]
pub fn theta_h_of(x: f32) -> f32 {
    let t = x / THETA_H as f32;
    t * t * FRAC_PI_2
}

/// The index of entry (θh index i, θd index j, φd index k) in a channel.
#[inline]
pub fn index(i: usize, j: usize, k: usize) -> usize {
    (i * THETA_D + j) * PHI_D + k
}

/// A tabulated isotropic BRDF: RGB values in sr⁻¹ on MERL's grid, a negative red value marking an entry
/// without data.
#[derive(Clone, PartialEq)]
pub struct HalfDiffTable {
    /// [r, g, b] per entry, in [`index`] order.
    values: Vec<[f32; 3]>,
}

impl std::fmt::Debug for HalfDiffTable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "HalfDiffTable({THETA_H}×{THETA_D}×{PHI_D})")
    }
}

/// The marker of an entry without data.
const NO_DATA: [f32; 3] = [-1.0; 3];

impl HalfDiffTable {
    /// A table of `values` ([r, g, b] per entry in [`index`] order; any negative channel: no data). Panics
    /// unless there are [`ENTRIES`] values (the MERL reader checks the file first).
    pub fn new(values: Vec<[f32; 3]>) -> Self {
        assert_eq!(values.len(), ENTRIES, "a half/difference table has {ENTRIES} entries");
        let values = values.into_iter().map(|v| if v.iter().any(|&c| c < 0.0) { NO_DATA } else { v }).collect();
        HalfDiffTable { values }
    }

    /// The table of a function of the angles (θh, θd, φd) at every node, e.g. an analytic BRDF.
    pub fn from_fn(f: impl Fn(HalfDiff) -> Rgb + Sync) -> Self {
        use rayon::prelude::*;
        let values = (0..ENTRIES)
            .into_par_iter()
            .map(|n| {
                let (i, j, k) = (n / (THETA_D * PHI_D), (n / PHI_D) % THETA_D, n % PHI_D);
                let angles = HalfDiff {
                    theta_h: theta_h_of(i as f32),
                    theta_d: (j as f32).to_radians(),
                    phi_d: (k as f32).to_radians(),
                };
                let v = f(angles);
                if v.is_finite() && v.min_element() >= 0.0 { [v.x, v.y, v.z] } else { NO_DATA }
            })
            .collect();
        HalfDiffTable { values }
    }

    /// The table of a BSDF's values at the nodes (half vector at φh = 0), entries whose directions fall
    /// below the surface marked as without data, as a gonioreflectometer leaves them.
    pub fn from_bsdf(bsdf: &super::super::Bsdf) -> Self {
        HalfDiffTable::from_fn(|a| {
            let (wo, wi) = a.directions(0.0);
            if wo.z <= 0.0 || wi.z <= 0.0 { -Rgb::ONE } else { bsdf.eval(wo.normalize(), wi.normalize()) }
        })
    }

    /// The entry at indices (i, j, k); `None` where it has no data.
    #[inline]
    pub fn entry(&self, i: usize, j: usize, k: usize) -> Option<Rgb> {
        let v = self.values[index(i, j, k)];
        (v[0] >= 0.0).then(|| Rgb::from_array(v))
    }

    /// The number of entries with data.
    pub fn entries_with_data(&self) -> usize {
        self.values.iter().filter(|v| v[0] >= 0.0).count()
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.values.len() * std::mem::size_of::<[f32; 3]>()
    }

    /// The trilinear interpolation of the table at the angles (see the module's notes).
    #[inline]
    pub fn eval(&self, a: HalfDiff) -> Rgb {
        let last = |n: usize| (n - 1) as f32;
        let x = theta_h_coordinate(a.theta_h).min(last(THETA_H));
        let y = (a.theta_d.max(0.0) * (THETA_D as f32 / FRAC_PI_2)).min(last(THETA_D));
        // φd modulo π (reciprocity), then in entries of 1°.
        let mut phi = a.phi_d;
        if phi < 0.0 {
            phi += PI;
        }
        let z = (phi * (PHI_D as f32 / PI)).clamp(0.0, PHI_D as f32);
        let (i0, j0, k0) = (x as usize, y as usize, (z as usize).min(PHI_D - 1));
        let (tx, ty, tz) = (x - i0 as f32, y - j0 as f32, z - k0 as f32);
        let (i1, j1, k1) = ((i0 + 1).min(THETA_H - 1), (j0 + 1).min(THETA_D - 1), (k0 + 1) % PHI_D);
        let mut sum = Rgb::ZERO;
        let mut weight = 0.0f32;
        for (i, wi) in [(i0, 1.0 - tx), (i1, tx)] {
            for (j, wj) in [(j0, 1.0 - ty), (j1, ty)] {
                let row = (i * THETA_D + j) * PHI_D;
                for (k, wk) in [(k0, 1.0 - tz), (k1, tz)] {
                    let v = self.values[row + k];
                    if v[0] >= 0.0 {
                        let w = wi * wj * wk;
                        sum += w * Rgb::from_array(v);
                        weight += w;
                    }
                }
            }
        }
        if weight > 0.0 { sum / weight } else { Rgb::ZERO }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bsdf::test_util::dir;

    #[test]
    fn half_diff_angles_by_hand() {
        // Light and viewer symmetric about the normal in the plane φ = 0: h = z, θd = θ, and wi seen from
        // h's frame lies at φd = 0 (wi at φ = 0) or π (wo at φ = 180°).
        let a = HalfDiff::of(dir(40.0, 180.0), dir(40.0, 0.0)).unwrap();
        assert!(a.theta_h.abs() < 1e-6 && (a.theta_d.to_degrees() - 40.0).abs() < 1e-4, "{a:?}");
        assert!(a.phi_d.abs() < 1e-5, "{a:?}");
        // Retro-reflection: wi = wo, so h = wi and θd = 0.
        let a = HalfDiff::of(dir(30.0, 70.0), dir(30.0, 70.0)).unwrap();
        assert!((a.theta_h.to_degrees() - 30.0).abs() < 1e-4 && a.theta_d.abs() < 1e-3, "{a:?}");
        // wi at the normal, wo at 60°: h at 30° toward wo, θd = 30°, d in the plane of h (φd = π).
        let a = HalfDiff::of(dir(60.0, 0.0), Vec3::Z).unwrap();
        assert!((a.theta_h.to_degrees() - 30.0).abs() < 1e-4 && (a.theta_d.to_degrees() - 30.0).abs() < 1e-4);
        assert!((a.phi_d.abs() - PI).abs() < 1e-5, "{a:?}");
        assert!(HalfDiff::of(Vec3::Z, -Vec3::Z).is_none());
    }

    #[test]
    fn angles_and_directions_are_inverse() {
        for (th, td, pd, ph) in
            [(10.0f32, 20.0f32, 30.0f32, 40.0f32), (50.0, 35.0, 120.0, -80.0), (1.0, 80.0, 5.0, 0.0)]
        {
            let a = HalfDiff { theta_h: th.to_radians(), theta_d: td.to_radians(), phi_d: pd.to_radians() };
            let (wo, wi) = a.directions(ph.to_radians());
            let b = HalfDiff::of(wo, wi).unwrap();
            // `of` may have used wo: then φd is off by π.
            let dphi = (b.phi_d - a.phi_d).rem_euclid(PI);
            assert!((b.theta_h - a.theta_h).abs() < 1e-5 && (b.theta_d - a.theta_d).abs() < 1e-5, "{a:?} {b:?}");
            assert!(dphi < 1e-4 || PI - dphi < 1e-4, "{a:?} {b:?}");
        }
    }

    #[test]
    fn nodes_are_reproduced_and_between_them_the_interpolation_is_linear() {
        // A function linear in the three index coordinates is interpolated exactly.
        let g = |a: HalfDiff| {
            let x = theta_h_coordinate(a.theta_h);
            Rgb::new(1.0 + x, 2.0 + a.theta_d.to_degrees(), 3.0 + 0.01 * a.phi_d.to_degrees())
        };
        let t = HalfDiffTable::from_fn(g);
        for (x, td, pd) in [(3.25f32, 10.5f32, 20.25f32), (0.0, 0.0, 0.0), (88.5, 88.9, 178.5)] {
            let a = HalfDiff { theta_h: theta_h_of(x), theta_d: td.to_radians(), phi_d: pd.to_radians() };
            let (v, want) = (t.eval(a), g(a));
            assert!((v - want).abs().max_element() < 2e-4, "{v} vs {want} at {a:?}");
        }
        // φd wraps: halfway between 179° and 180° = 0° mixes the last and the first entries.
        let a = HalfDiff { theta_h: 0.1, theta_d: 0.2, phi_d: 179.5f32.to_radians() };
        assert!((t.eval(a).z - (3.0 + 0.01 * 179.0 + 3.0) / 2.0).abs() < 1e-4);
        // Negative φd folds by π.
        let b = HalfDiff { phi_d: -0.5f32.to_radians(), ..a };
        assert!((t.eval(a) - t.eval(b)).abs().max_element() < 1e-4);
    }

    #[test]
    fn entries_without_data_are_left_out() {
        // Data only where θd < 45°: at 44.5° the interpolation takes the 44° entries alone.
        let t = HalfDiffTable::from_fn(|a| if a.theta_d.to_degrees() < 44.5 { Rgb::splat(2.0) } else { -Rgb::ONE });
        assert_eq!(t.entries_with_data(), 90 * 45 * 180);
        let at = |td: f32| t.eval(HalfDiff { theta_h: 0.3, theta_d: td.to_radians(), phi_d: 0.7 });
        assert!((at(44.5) - Rgb::splat(2.0)).abs().max_element() < 1e-6);
        assert_eq!(at(60.0), Rgb::ZERO);
    }
}
