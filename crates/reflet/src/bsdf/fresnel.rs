//! Fresnel reflectance: Schlick's approximation, the exact dielectric and conductor equations, the
//! F82-tint model, and a table of measured metals.
//!
//! All functions take cos θ = h · wo, the cosine between the direction and the (micro)surface normal,
//! and return the unpolarised reflectance.

use crate::color::Rgb;
use crate::real::{Real, Vector};

/// Schlick's approximation F = F0 + (1 − F0)(1 − cos θ)⁵, cos θ = h · wo (Schlick 1994, "An Inexpensive
/// BRDF Model for Physically-based Rendering", Computer Graphics Forum 13(3)), at either width.
#[inline(always)]
pub fn schlick<V: Vector>(f0: V, cos_theta: V::R) -> V {
    f0 + (V::splat(Rgb::ONE) - f0) * schlick_weight(cos_theta)
}

/// (1 − cos θ)⁵, the weight of (1 − F0) in [`schlick`].
#[inline]
pub fn schlick_weight<T: Real>(cos_theta: T) -> T {
    let m = (T::splat(1.0) - cos_theta).clamp(0.0, 1.0);
    let m2 = m * m;
    m2 * m2 * m
}

/// The hemispherical average 2 ∫ F(μ) μ dμ of Schlick's Fresnel: F0 + (1 − F0)/21 (since
/// 2 ∫ (1 − μ)⁵ μ dμ = 2 B(2, 6) = 1/21).
#[inline]
pub fn schlick_average(f0: Rgb) -> Rgb {
    f0 + (Rgb::ONE - f0) / 21.0
}

/// F0 = ((η − 1)/(η + 1))² of a dielectric of relative index η at normal incidence.
#[inline]
pub fn f0_from_ior(eta: f32) -> f32 {
    let r = (eta - 1.0) / (eta + 1.0);
    r * r
}

/// The exact Fresnel reflectance of a dielectric interface with relative index η = n_t / n_i, light
/// arriving from the n_i side at cos θi ∈ [0, 1]; 1 under total internal reflection.
///
/// F = (r_s² + r_p²)/2, r_s = (cos θi − η cos θt)/(cos θi + η cos θt), r_p = (η cos θi − cos θt)/(η cos θi
/// + cos θt), with Snell's law sin θt = sin θi / η (Born & Wolf, "Principles of Optics", §1.5.2).
pub fn dielectric(cos_i: f32, eta: f32) -> f32 {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    let rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    0.5 * (rs * rs + rp * rp)
}

/// The exact Fresnel reflectance of a conductor of complex index η + iκ (relative to the outside
/// medium), at cos θ ∈ [0, 1], for one wavelength.
///
/// With a² + b² = √((η² − κ² − sin²θ)² + 4η²κ²) and a = √((a² + b² + η² − κ² − sin²θ)/2):
/// R_s = (a² + b² − 2a cos θ + cos²θ)/(a² + b² + 2a cos θ + cos²θ),
/// R_p = R_s (cos²θ (a² + b²) − 2a cos θ sin²θ + sin⁴θ)/(cos²θ (a² + b²) + 2a cos θ sin²θ + sin⁴θ),
/// F = (R_s + R_p)/2 (Born & Wolf §14.2; the arrangement of Pharr, Jakob & Humphreys 2016, "Physically
/// Based Rendering", 3rd ed., §8.2.1). With κ = 0 it equals [`dielectric`]. At either width.
pub fn conductor_channel<T: Real>(cos_theta: T, eta: T, k: T) -> T {
    let c = T::splat;
    let cos = cos_theta.clamp(0.0, 1.0);
    let cos2 = cos * cos;
    let sin2 = c(1.0) - cos2;
    let t0 = eta * eta - k * k - sin2;
    let a2b2 = (t0 * t0 + c(4.0) * eta * eta * k * k).sqrt();
    let t1 = a2b2 + cos2;
    let a = (c(0.5) * (a2b2 + t0)).max(c(0.0)).sqrt();
    let t2 = c(2.0) * cos * a;
    let rs = (t1 - t2) / (t1 + t2);
    let t3 = cos2 * a2b2 + sin2 * sin2;
    let t4 = t2 * sin2;
    let rp = rs * (t3 - t4) / (t3 + t4);
    let f = c(0.5) * (rs + rp);
    T::select(f.is_finite(), f.clamp(0.0, 1.0), c(1.0))
}

/// [`conductor_channel`] per RGB channel, at either width.
#[inline]
pub fn conductor<V: Vector>(cos_theta: V::R, eta: V, k: V) -> V {
    V::new(
        conductor_channel(cos_theta, eta.x(), k.x()),
        conductor_channel(cos_theta, eta.y(), k.y()),
        conductor_channel(cos_theta, eta.z(), k.z()),
    )
}

/// cos θ̄ = 1/7, the angle (≈ 82°) at which the F82-tint model pins the reflectance.
pub const F82_COS: f32 = 1.0 / 7.0;

/// The coefficient b of the F82-tint model for F0 = `f0` and tint t = `tint`:
/// b = F_Schlick(μ̄)(1 − t) / (μ̄ (1 − μ̄)⁶), μ̄ = 1/7, so that F(μ̄) = t · F_Schlick(μ̄).
pub fn f82_coefficient(f0: Rgb, tint: Rgb) -> Rgb {
    let mu = F82_COS;
    let denom = mu * (1.0 - mu).powi(6);
    schlick(f0, mu) * (Rgb::ONE - tint) / denom
}

/// The F82-tint Fresnel F(μ) = F_Schlick(μ) − b μ (1 − μ)⁶, b from [`f82_coefficient`] (Kutz, Hasan &
/// Edmondson 2021, "Novel aspects of the Adobe Standard Material", tech. report; the OpenPBR Surface
/// specification's metal, 2024). Clamped to [0, 1].
#[inline]
pub fn f82_tint(f0: Rgb, b: Rgb, cos_theta: f32) -> Rgb {
    let mu = cos_theta.clamp(0.0, 1.0);
    let m = 1.0 - mu;
    let m2 = m * m;
    (schlick(f0, mu) - b * (mu * m2 * m2 * m2)).clamp(Rgb::ZERO, Rgb::ONE)
}

/// A measured metal's complex index of refraction n + iκ, sampled at the single wavelengths 650 nm (R),
/// 550 nm (G) and 450 nm (B): not a spectral average weighted by the colour-matching functions or the
/// sRGB primaries.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Metal {
    /// The name a scene file uses (`metal = "gold"`).
    pub name: &'static str,
    /// Real part η per channel.
    pub eta: Rgb,
    /// Extinction coefficient κ per channel.
    pub k: Rgb,
}

/// The named metals: n and κ at 650 / 550 / 450 nm, read from the tabulated (λ, n, k) datasets of the
/// refractiveindex.info database (M. N. Polyanskiy, "Refractiveindex.info database of optical
/// constants", Scientific Data 11, 94, 2024; files `database/data-nk/main/<element>/<dataset>.yml` of
/// github.com/polyanskiy/refractiveindex.info-database). Where a dataset has no row at the wavelength,
/// the value is interpolated linearly in wavelength between its two neighbouring rows; rounded to four
/// decimals. The rows used are repeated in the test `metal_table_matches_its_datasets`.
///
/// * gold — Yakubovsky, Arsenin, Stebunov, Fedyanin & Volkov 2017, "Optical constants and structural
///   properties of thin gold films", Opt. Express 25, 25574 (117 nm film): `Au/Yakubovsky-117nm.yml`,
///   rows at 0.45, 0.55, 0.65 µm.
/// * silver, copper — Johnson & Christy 1972, "Optical Constants of the Noble Metals", Phys. Rev. B 6,
///   4370: `Ag/Johnson.yml`, `Cu/Johnson.yml`, rows 0.4305–0.6595 µm.
/// * aluminium — Rakić 1995, "Algorithm for the determination of intrinsic optical constants of metal
///   films: application to aluminum", Appl. Opt. 34, 4755: `Al/Rakic.yml`, rows 0.44280–0.65225 µm.
/// * iron, chromium, titanium — Johnson & Christy 1974, "Optical constants of transition metals: Ti, V,
///   Cr, Mn, Fe, Co, Ni, and Pd", Phys. Rev. B 9, 5056: `Fe/Johnson.yml`, `Cr/Johnson.yml`,
///   `Ti/Johnson.yml`, rows 0.431–0.659 µm.
///
/// Checked against those files (`docs/materials.md`, "Named metals").
pub const METALS: [Metal; 7] = [
    Metal { name: "gold", eta: Rgb::new(0.1433, 0.3382, 1.4918), k: Rgb::new(3.7030, 2.5490, 1.9084) },
    Metal { name: "silver", eta: Rgb::new(0.0522, 0.0596, 0.0400), k: Rgb::new(4.4094, 3.5974, 2.6484) },
    Metal { name: "copper", eta: Rgb::new(0.2378, 1.0066, 1.2404), k: Rgb::new(3.6264, 2.5823, 2.3929) },
    Metal { name: "aluminium", eta: Rgb::new(1.5580, 1.0152, 0.6332), k: Rgb::new(7.7124, 6.6273, 5.4544) },
    Metal { name: "iron", eta: Rgb::new(2.9114, 2.9497, 2.5845), k: Rgb::new(3.0893, 2.9318, 2.7670) },
    Metal { name: "chromium", eta: Rgb::new(3.1071, 3.1812, 2.3230), k: Rgb::new(3.3314, 3.3291, 3.1350) },
    Metal { name: "titanium", eta: Rgb::new(2.7407, 2.5418, 2.2670), k: Rgb::new(3.8143, 3.4345, 3.0385) },
];

/// The metal called `name`, if the table has it (`aluminum` is accepted for `aluminium`).
pub fn metal(name: &str) -> Option<Metal> {
    let name = if name == "aluminum" { "aluminium" } else { name };
    METALS.iter().copied().find(|m| m.name == name)
}

/// A Fresnel term chosen by a material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fresnel {
    /// Schlick's approximation with this F0.
    Schlick(Rgb),
    /// The exact conductor equations with complex index η + iκ.
    Conductor {
        /// η per channel.
        eta: Rgb,
        /// κ per channel.
        k: Rgb,
    },
    /// F82-tint with this F0 and precomputed coefficient b ([`f82_coefficient`]).
    F82Tint {
        /// Reflectance at normal incidence.
        f0: Rgb,
        /// The coefficient b.
        b: Rgb,
    },
}

impl Fresnel {
    /// F82-tint from the base colour F0 and the tint at 82°.
    pub fn f82_tint(f0: Rgb, tint: Rgb) -> Self {
        Fresnel::F82Tint { f0, b: f82_coefficient(f0, tint) }
    }

    /// F(cos θ).
    #[inline]
    pub fn eval(&self, cos_theta: f32) -> Rgb {
        match *self {
            Fresnel::Schlick(f0) => schlick(f0, cos_theta),
            Fresnel::Conductor { eta, k } => conductor(cos_theta, eta, k),
            Fresnel::F82Tint { f0, b } => f82_tint(f0, b, cos_theta),
        }
    }

    /// The hemispherical average F̄ = 2 ∫₀¹ F(μ) μ dμ (closed form for Schlick, 64-point Gauss-Legendre
    /// otherwise), as Kulla-Conty's compensation needs it.
    pub fn average(&self) -> Rgb {
        if let Fresnel::Schlick(f0) = *self {
            return schlick_average(f0);
        }
        let mut sum = Rgb::ZERO;
        for (x, w) in gauss_legendre_unit(64) {
            sum += self.eval(x as f32) * (2.0 * x * w) as f32;
        }
        sum
    }
}

/// Gauss-Legendre nodes and weights on [0, 1], computed by Newton's method on Pₙ (f64).
pub fn gauss_legendre_unit(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0f64, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-15 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        out.push((0.5 * (x + 1.0), 0.5 * w));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The conductor's equations and Schlick's weight: the lane instantiations equal the scalar ones
    /// bit for bit (cosines outside [0, 1] included, which both clamp).
    #[test]
    fn lanes_equal_the_scalar_kernels_bit_for_bit() {
        use crate::real::test_util::reals;
        use crate::sampling::SampleStream;
        use crate::simd::{F32s, LANES};
        let mut s = SampleStream::new(19, 0, 0);
        for _ in 0..2000 {
            let (cos, eta, k) = (reals(&mut s, -0.2, 1.2), reals(&mut s, 0.05, 4.0), reals(&mut s, 0.0, 8.0));
            let f = conductor_channel(F32s::new(cos), F32s::new(eta), F32s::new(k));
            let w = schlick_weight(F32s::new(cos));
            for i in 0..LANES {
                assert_eq!(f.as_array()[i].to_bits(), conductor_channel(cos[i], eta[i], k[i]).to_bits(), "{}", cos[i]);
                assert_eq!(w.as_array()[i].to_bits(), schlick_weight(cos[i]).to_bits(), "{}", cos[i]);
            }
        }
    }

    #[test]
    fn endpoints_and_a_hand_value() {
        let f0 = Rgb::new(0.04, 0.5, 1.0);
        assert!((schlick(f0, 1.0) - f0).abs().max_element() < 1e-7);
        assert!((schlick(f0, 0.0) - Rgb::ONE).abs().max_element() < 1e-7);
        // cos θ = 0.5: (1 − 0.5)⁵ = 1/32.
        assert!((schlick(Rgb::splat(0.04), 0.5).x - (0.04 + 0.96 / 32.0)).abs() < 1e-7);
    }

    /// 2∫F μ dμ by a fine midpoint rule, independent of the closed forms and of Gauss-Legendre.
    fn average_midpoint(f: impl Fn(f32) -> Rgb) -> Rgb {
        let n = 20_000;
        let mut s = Rgb::ZERO;
        for i in 0..n {
            let mu = (i as f32 + 0.5) / n as f32;
            s += f(mu) * (2.0 * mu / n as f32);
        }
        s
    }

    #[test]
    fn schlick_average_matches_the_integral() {
        let f0 = Rgb::new(0.04, 0.5, 0.9);
        let num = average_midpoint(|mu| schlick(f0, mu));
        assert!((num - schlick_average(f0)).abs().max_element() < 1e-4, "{num}");
        let conductor = Fresnel::Conductor { eta: Rgb::new(0.2, 0.4, 1.4), k: Rgb::new(3.4, 2.3, 1.8) };
        let num = average_midpoint(|mu| conductor.eval(mu));
        assert!((num - conductor.average()).abs().max_element() < 1e-4, "{num} vs {}", conductor.average());
    }

    #[test]
    fn dielectric_known_values() {
        // Normal incidence: ((1.5 − 1)/(1.5 + 1))² = 0.04.
        assert!((dielectric(1.0, 1.5) - 0.04).abs() < 1e-6);
        assert!((f0_from_ior(1.5) - 0.04).abs() < 1e-7);
        // Brewster's angle tan θB = η: r_p = 0, so F = r_s²/2. At η = 1.5, θB = 56.31°, cos θt = sin θB:
        // r_s = (cos θB − η sin θB)/(cos θB + η sin θB) with... hand value F = 0.0739.
        let tb = 1.5f32.atan();
        let (c, s) = (tb.cos(), tb.sin());
        let rs = (c - 1.5 * s) / (c + 1.5 * s);
        assert!((dielectric(c, 1.5) - 0.5 * rs * rs).abs() < 1e-6);
        assert!((0.5 * rs * rs - 0.0739).abs() < 1e-3);
        // Grazing: 1. Total internal reflection from the dense side beyond the critical angle.
        assert!((dielectric(0.0, 1.5) - 1.0).abs() < 1e-6);
        assert_eq!(dielectric(0.5, 1.0 / 1.5), 1.0);
    }

    #[test]
    fn conductor_known_values() {
        // Normal incidence: ((η − 1)² + κ²)/((η + 1)² + κ²).
        let (eta, k) = (0.27f32, 3.6f32);
        let expected = ((eta - 1.0).powi(2) + k * k) / ((eta + 1.0).powi(2) + k * k);
        assert!((conductor_channel(1.0, eta, k) - expected).abs() < 1e-6);
        // κ = 0 is a dielectric, at every angle.
        for i in 0..=20 {
            let c = i as f32 / 20.0;
            assert!((conductor_channel(c, 1.5, 0.0) - dielectric(c, 1.5)).abs() < 1e-5, "cos {c}");
        }
        assert!((conductor_channel(0.0, eta, k) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn f82_tint_pins_its_two_angles() {
        let f0 = Rgb::new(0.9, 0.6, 0.3);
        let tint = Rgb::new(1.0, 0.8, 0.5);
        let b = f82_coefficient(f0, tint);
        assert!((f82_tint(f0, b, 1.0) - f0).abs().max_element() < 1e-6);
        assert!((f82_tint(f0, b, 0.0) - Rgb::ONE).abs().max_element() < 1e-6);
        let at82 = f82_tint(f0, b, F82_COS);
        assert!((at82 - tint * schlick(f0, F82_COS)).abs().max_element() < 1e-5);
        // White tint is Schlick.
        let b1 = f82_coefficient(f0, Rgb::ONE);
        assert!((f82_tint(f0, b1, 0.3) - schlick(f0, 0.3)).abs().max_element() < 1e-6);
    }

    /// A tabulated row (λ in µm, n, κ) of a refractiveindex.info dataset, copied verbatim from the file.
    type Row = (f64, f64, f64);

    /// For one metal: per channel R (650 nm), G (550 nm), B (450 nm), the two rows of a dataset that
    /// bracket the wavelength (the row at the wavelength itself and the next one where the dataset has
    /// it).
    type Brackets = [(Row, Row); 3];

    const CHANNEL_UM: [f64; 3] = [0.65, 0.55, 0.45];

    /// n + iκ at `lambda` µm, linear in wavelength between the bracketing rows.
    fn interpolate((lo, hi): (Row, Row), lambda: f64) -> (f64, f64) {
        assert!(lo.0 <= lambda && lambda <= hi.0, "{lambda} µm is not between {} and {}", lo.0, hi.0);
        let t = (lambda - lo.0) / (hi.0 - lo.0);
        (lo.1 + t * (hi.1 - lo.1), lo.2 + t * (hi.2 - lo.2))
    }

    /// Normal-incidence reflectance R = ((n − 1)² + κ²)/((n + 1)² + κ²).
    fn reflectance(n: f64, k: f64) -> f64 {
        ((n - 1.0).powi(2) + k * k) / ((n + 1.0).powi(2) + k * k)
    }

    /// The rows of each metal's source dataset (the files named in the comment on [`METALS`]).
    #[allow(clippy::approx_constant)] // measured indices such as 3.14 are data, not π
    const SOURCE_ROWS: [(&str, Brackets); 7] = [
        // Au/Yakubovsky-117nm.yml
        (
            "gold",
            [
                ((0.65, 0.143298342, 3.70301121), (0.66, 0.135219233, 3.80305792)),
                ((0.55, 0.338188089, 2.54904171), (0.56, 0.298954611, 2.682082)),
                ((0.45, 1.49178732, 1.90835917), (0.46, 1.43095801, 1.87257882)),
            ],
        ),
        // Ag/Johnson.yml
        (
            "silver",
            [
                ((0.6168, 0.06, 4.152), (0.6595, 0.05, 4.483)),
                ((0.5486, 0.06, 3.586), (0.5821, 0.05, 3.858)),
                ((0.4305, 0.04, 2.462), (0.4509, 0.04, 2.657)),
            ],
        ),
        // Cu/Johnson.yml
        (
            "copper",
            [
                ((0.6168, 0.30, 3.205), (0.6595, 0.22, 3.747)),
                ((0.5486, 1.02, 2.577), (0.5821, 0.70, 2.704)),
                ((0.4305, 1.25, 2.305), (0.4509, 1.24, 2.397)),
            ],
        ),
        // Al/Rakic.yml
        (
            "aluminium",
            [
                ((6.1993e-01, 1.3660e+00, 7.4052e+00), (6.5225e-01, 1.5724e+00, 7.7354e+00)),
                ((5.1660e-01, 8.7340e-01, 6.2418e+00), (5.6357e-01, 1.0728e+00, 6.7839e+00)),
                ((4.4280e-01, 6.0790e-01, 5.3676e+00), (4.7687e-01, 7.2780e-01, 5.7781e+00)),
            ],
        ),
        // Fe/Johnson.yml
        (
            "iron",
            [
                ((0.617, 2.88, 3.05), (0.659, 2.92, 3.10)),
                ((0.549, 2.95, 2.93), (0.582, 2.94, 2.99)),
                ((0.431, 2.48, 2.71), (0.451, 2.59, 2.77)),
            ],
        ),
        // Cr/Johnson.yml
        (
            "chromium",
            [
                ((0.617, 3.17, 3.30), (0.659, 3.09, 3.34)),
                ((0.549, 3.18, 3.33), (0.582, 3.22, 3.30)),
                ((0.431, 2.19, 3.04), (0.451, 2.33, 3.14)),
            ],
        ),
        // Ti/Johnson.yml
        (
            "titanium",
            [
                ((0.617, 2.67, 3.72), (0.659, 2.76, 3.84)),
                ((0.549, 2.54, 3.43), (0.582, 2.60, 3.58)),
                ((0.431, 2.21, 3.01), (0.451, 2.27, 3.04)),
            ],
        ),
    ];

    #[test]
    fn metal_table_matches_its_datasets() {
        // The table is the datasets' rows interpolated and rounded to four decimals: a mistyped digit in
        // the table (or here) fails.
        assert_eq!(SOURCE_ROWS.len(), METALS.len());
        for (name, brackets) in SOURCE_ROWS {
            let m = metal(name).unwrap_or_else(|| panic!("{name} is not in the table"));
            for (c, (&lambda, &bracket)) in CHANNEL_UM.iter().zip(brackets.iter()).enumerate() {
                let (n, k) = interpolate(bracket, lambda);
                let (eta_c, k_c) = (m.eta[c] as f64, m.k[c] as f64);
                assert!((eta_c - n).abs() < 6e-5, "{name} n at {lambda} µm: table {eta_c}, dataset {n:.5}");
                assert!((k_c - k).abs() < 6e-5, "{name} κ at {lambda} µm: table {k_c}, dataset {k:.5}");
            }
        }
    }

    #[test]
    fn metal_reflectance_agrees_with_independent_datasets() {
        // R at normal incidence of the table against R from a second, independently measured dataset
        // (refractiveindex.info, `database/data-nk/main/...`). The tolerance is a little above the
        // largest disagreement of the two datasets (film preparation; 550 nm sits on the interband edge
        // of gold and copper), so an error of a few hundredths in R, e.g. a swapped channel, fails.
        let independent: [(&str, f64, Brackets); 7] = [
            // Au/Johnson.yml: Johnson & Christy 1972. Largest |ΔR| 0.045 (G).
            (
                "gold",
                0.06,
                [
                    ((0.6168, 0.21, 3.272), (0.6595, 0.14, 3.697)),
                    ((0.5486, 0.43, 2.455), (0.5821, 0.29, 2.863)),
                    ((0.4305, 1.45, 1.948), (0.4509, 1.38, 1.914)),
                ],
            ),
            // Ag/McPeak.yml: McPeak et al. 2015, ACS Photonics 2, 326. Largest |ΔR| 0.005.
            (
                "silver",
                0.01,
                [
                    ((0.65, 0.05091337, 4.460223332), (0.66, 0.053388535, 4.543110205)),
                    ((0.55, 0.043817181, 3.610113564), (0.56, 0.044507429, 3.69702325)),
                    ((0.45, 0.040932342, 2.675756988), (0.46, 0.040956736, 2.776954709)),
                ],
            ),
            // Cu/McPeak.yml. Largest |ΔR| 0.051 (G).
            (
                "copper",
                0.07,
                [
                    ((0.65, 0.104232496, 3.775693898), (0.66, 0.102539467, 3.879628119)),
                    ((0.55, 0.79745994, 2.56420404), (0.56, 0.649913539, 2.566649101)),
                    ((0.45, 1.048210496, 2.413637347), (0.46, 1.044058354, 2.464134299)),
                ],
            ),
            // Al/McPeak.yml. Largest |ΔR| 0.002.
            (
                "aluminium",
                0.01,
                [
                    ((0.65, 1.246364405, 6.852329839), (0.655, 1.275302761, 6.898361917)),
                    ((0.55, 0.789405353, 5.851936501), (0.555, 0.808351698, 5.905288517)),
                    ((0.45, 0.489220122, 4.778319404), (0.455, 0.501228231, 4.832828338)),
                ],
            ),
            // Fe/Querry.yml: Querry 1985, CRDC-CR-85034. Largest |ΔR| 0.068 (B).
            (
                "iron",
                0.09,
                [
                    ((0.6500, 2.427, 3.361), (0.6600, 2.448, 3.383)),
                    ((0.5500, 2.189, 3.171), (0.5600, 2.219, 3.190)),
                    ((0.4500, 1.736, 2.906), (0.4600, 1.790, 2.949)),
                ],
            ),
            // Cr/Rakic-BB.yml: Rakić et al. 1998, Appl. Opt. 37, 5271 (Brendel-Bormann fit). Largest
            // |ΔR| 0.108 (B): Johnson & Christy's chromium is darker than this fit.
            (
                "chromium",
                0.13,
                [
                    ((6.3693e-01, 3.3541e+00, 4.2739e+00), (6.5485e-01, 3.4522e+00, 4.2727e+00)),
                    ((5.3926e-01, 2.7109e+00, 4.1766e+00), (5.5443e-01, 2.8213e+00, 4.2063e+00)),
                    ((4.4406e-01, 1.9786e+00, 3.8289e+00), (4.5656e-01, 2.0753e+00, 3.8913e+00)),
                ],
            ),
            // Ti/Rakic-BB.yml. Largest |ΔR| 0.075 (B).
            (
                "titanium",
                0.09,
                [
                    ((6.3878e-01, 2.0656e+00, 3.1537e+00), (6.5446e-01, 2.0989e+00, 3.1878e+00)),
                    ((5.3900e-01, 1.8445e+00, 3.0134e+00), (5.5224e-01, 1.8802e+00, 3.0214e+00)),
                    ((4.4390e-01, 1.3622e+00, 2.9928e+00), (4.5481e-01, 1.4448e+00, 3.0028e+00)),
                ],
            ),
        ];
        for (name, tol, brackets) in independent {
            let m = metal(name).unwrap();
            let f0 = conductor(1.0, m.eta, m.k);
            for (c, (&lambda, &bracket)) in CHANNEL_UM.iter().zip(brackets.iter()).enumerate() {
                let r_table = reflectance(m.eta[c] as f64, m.k[c] as f64);
                assert!((f0[c] as f64 - r_table).abs() < 1e-5, "{name}: conductor() is not R at normal incidence");
                let (n, k) = interpolate(bracket, lambda);
                let r_other = reflectance(n, k);
                assert!(
                    (r_table - r_other).abs() < tol,
                    "{name} R at {lambda} µm: table {r_table:.4}, independent dataset {r_other:.4}"
                );
            }
        }
    }

    #[test]
    fn metal_table_is_plausible() {
        // Reflectance at normal incidence from the table: gold is yellow, silver and aluminium are bright
        // and nearly neutral, copper is red, iron / chromium / titanium are grey and darker.
        let f0 = |name: &str| {
            let m = metal(name).unwrap();
            conductor(1.0, m.eta, m.k)
        };
        let gold = f0("gold");
        assert!(gold.x > gold.y && gold.y > gold.z && gold.x > 0.9 && gold.z < 0.5, "{gold}");
        let silver = f0("silver");
        assert!(silver.min_element() > 0.95, "{silver}");
        let al = f0("aluminium");
        assert!(al.min_element() > 0.88 && al.max_element() < 0.94, "{al}");
        assert!(al.max_element() - al.min_element() < 0.03, "{al}");
        assert_eq!(metal("aluminum"), metal("aluminium"));
        let cu = f0("copper");
        assert!(cu.x > cu.y && cu.y > cu.z && cu.x > 0.9, "{cu}");
        for name in ["iron", "chromium", "titanium"] {
            let c = f0(name);
            assert!(c.max_element() < 0.7 && c.min_element() > 0.45, "{name}: {c}");
            assert!(c.max_element() - c.min_element() < 0.08, "{name}: {c}");
        }
        assert!(metal("unobtainium").is_none());
    }

    #[test]
    fn gauss_legendre_integrates_polynomials() {
        let q = gauss_legendre_unit(8);
        let s: f64 = q.iter().map(|&(x, w)| w * x.powi(15)).sum();
        assert!((s - 1.0 / 16.0).abs() < 1e-12);
    }
}
