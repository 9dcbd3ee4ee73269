//! Fresnel reflectance: Schlick's approximation, the exact dielectric and conductor equations, the
//! F82-tint model, and a table of measured metals.
//!
//! All functions take cos θ = h · wo, the cosine between the direction and the (micro)surface normal,
//! and return the unpolarised reflectance.

use crate::color::Rgb;

/// Schlick's approximation F = F0 + (1 − F0)(1 − cos θ)⁵, cos θ = h · wo (Schlick 1994, "An Inexpensive
/// BRDF Model for Physically-based Rendering", Computer Graphics Forum 13(3)).
#[inline]
pub fn schlick(f0: Rgb, cos_theta: f32) -> Rgb {
    f0 + (Rgb::ONE - f0) * schlick_weight(cos_theta)
}

/// (1 − cos θ)⁵, the weight of (1 − F0) in [`schlick`].
#[inline]
pub fn schlick_weight(cos_theta: f32) -> f32 {
    let m = (1.0 - cos_theta).clamp(0.0, 1.0);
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
/// Based Rendering", 3rd ed., §8.2.1). With κ = 0 it equals [`dielectric`].
pub fn conductor_scalar(cos_theta: f32, eta: f32, k: f32) -> f32 {
    let c = cos_theta.clamp(0.0, 1.0);
    let cos2 = c * c;
    let sin2 = 1.0 - cos2;
    let t0 = eta * eta - k * k - sin2;
    let a2b2 = (t0 * t0 + 4.0 * eta * eta * k * k).sqrt();
    let t1 = a2b2 + cos2;
    let a = (0.5 * (a2b2 + t0)).max(0.0).sqrt();
    let t2 = 2.0 * c * a;
    let rs = (t1 - t2) / (t1 + t2);
    let t3 = cos2 * a2b2 + sin2 * sin2;
    let t4 = t2 * sin2;
    let rp = rs * (t3 - t4) / (t3 + t4);
    let f = 0.5 * (rs + rp);
    if f.is_finite() { f.clamp(0.0, 1.0) } else { 1.0 }
}

/// [`conductor_scalar`] per RGB channel.
#[inline]
pub fn conductor(cos_theta: f32, eta: Rgb, k: Rgb) -> Rgb {
    Rgb::new(
        conductor_scalar(cos_theta, eta.x, k.x),
        conductor_scalar(cos_theta, eta.y, k.y),
        conductor_scalar(cos_theta, eta.z, k.z),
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

/// A measured metal's complex index of refraction at the wavelengths (650, 550, 450) nm taken as R, G,
/// B.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Metal {
    /// The name a scene file uses (`metal = "gold"`).
    pub name: &'static str,
    /// Real part η per channel.
    pub eta: Rgb,
    /// Extinction coefficient κ per channel.
    pub k: Rgb,
}

/// The named metals, with n and k at 650 / 550 / 450 nm from datasets of the refractiveindex.info
/// database (M. N. Polyanskiy, "Refractiveindex.info database of optical constants", Scientific Data 11,
/// 2024): gold — Yakubovsky et al. 2017, "Optical constants and structural properties of thin gold
/// films", Opt. Express 25 (117 nm film; read from the dataset); silver, copper — Johnson & Christy
/// 1972, "Optical Constants of the Noble Metals", Phys. Rev. B 6(12); aluminium — Rakić 1995,
/// "Algorithm for the determination of intrinsic optical constants of metal films", Applied Optics
/// 34(22); iron, chromium, titanium — Johnson & Christy 1974, "Optical constants of transition metals",
/// Phys. Rev. B 9(12). All but gold were transcribed without the dataset at hand and await a check
/// against it (`docs/materials.md`).
pub const METALS: [Metal; 7] = [
    Metal { name: "gold", eta: Rgb::new(0.1433, 0.3382, 1.4918), k: Rgb::new(3.7030, 2.5490, 1.9084) },
    Metal { name: "silver", eta: Rgb::new(0.155, 0.129, 0.145), k: Rgb::new(4.283, 3.357, 2.455) },
    Metal { name: "copper", eta: Rgb::new(0.271, 0.677, 1.316), k: Rgb::new(3.609, 2.625, 2.292) },
    Metal { name: "aluminium", eta: Rgb::new(1.520, 0.966, 0.531), k: Rgb::new(7.664, 6.458, 5.070) },
    Metal { name: "iron", eta: Rgb::new(2.911, 2.950, 2.585), k: Rgb::new(3.089, 2.932, 2.767) },
    Metal { name: "chromium", eta: Rgb::new(3.640, 2.901, 1.991), k: Rgb::new(4.351, 4.231, 3.751) },
    Metal { name: "titanium", eta: Rgb::new(2.741, 2.542, 2.166), k: Rgb::new(3.814, 3.435, 2.984) },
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
        assert!((conductor_scalar(1.0, eta, k) - expected).abs() < 1e-6);
        // κ = 0 is a dielectric, at every angle.
        for i in 0..=20 {
            let c = i as f32 / 20.0;
            assert!((conductor_scalar(c, 1.5, 0.0) - dielectric(c, 1.5)).abs() < 1e-5, "cos {c}");
        }
        assert!((conductor_scalar(0.0, eta, k) - 1.0).abs() < 1e-6);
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
        assert!(silver.min_element() > 0.85, "{silver}");
        let al = f0("aluminium");
        assert!(al.min_element() > 0.85 && al.max_element() - al.min_element() < 0.05, "{al}");
        assert_eq!(metal("aluminum"), metal("aluminium"));
        let cu = f0("copper");
        assert!(cu.x > cu.y && cu.y > cu.z, "{cu}");
        for name in ["iron", "chromium", "titanium"] {
            let c = f0(name);
            assert!(c.max_element() < 0.7 && c.min_element() > 0.4, "{name}: {c}");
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
