//! EON, the energy-preserving Oren-Nayar model (OpenPBR's diffuse).
//!
//! Portsmouth, Kutz & Hill 2024, "EON: A practical energy-preserving rough diffuse BRDF", JCGT 14(1)
//! (arXiv 2410.18026). f = f_ss + f_ms with
//!
//! * f_ss = ρ/π · A (1 + r s/t), Fujii's Oren-Nayar ([`super::oren_nayar::fon_factor`]);
//! * f_ms = ρ_ms/π · (1 − E_F(μo)) (1 − E_F(μi)) / (1 − Ē_F), the multiple-scattering lobe, with
//!   E_F(μ) = A + (B/π) G(μ) the exact directional albedo of f_ss at ρ = 1 (B = r A),
//!   G(μ) = sin θ (θ − sin θ cos θ) + (2/3) (sin θ / cos θ) (1 − sin³θ) − (2/3) sin θ,
//!   Ē_F = A (1 + (2/3 − 28/(15π)) r) its hemispherical average, and
//!   ρ_ms = ρ² Ē_F / (1 − ρ (1 − Ē_F)).
//!
//! With ρ = 1 the albedo is E_F + (1 − E_F) = 1 at every angle: energy-preserving; reciprocal. Sampling
//! follows the paper (§5): with probability P_u(μo, r) the uniform hemisphere, otherwise a clipped
//! linearly transformed cosine (CLTC) fitted to f_ss; the pdf is the mixture of the two.
//!
//! ```toml
//! [materials.matte]
//! type = "oren-nayar"
//! model = "eon"
//! reflectance = [0.8, 0.8, 0.8]
//! roughness = 0.5
//! ```

use super::Lobe;
use super::oren_nayar::{FON_C1, fon_factor};
use crate::color::Rgb;
use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_1_PI, PI};

/// (2/3 − 28/(15π)), the constant of Ē_F.
pub const FON_C2: f32 = 2.0 / 3.0 - 28.0 / (15.0 * PI);

/// The EON model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Eon {
    /// Single-scattering albedo ρ.
    pub reflectance: Rgb,
    /// Roughness r ∈ [0, 1].
    pub roughness: f32,
}

/// E_F(μ) = A + (B/π) G(μ): the directional albedo of Fujii's model at ρ = 1 (EON paper, eq. 9).
pub fn fon_albedo(mu: f32, r: f32) -> f32 {
    let a = 1.0 / (1.0 + FON_C1 * r);
    let b = r * a;
    let mu = mu.clamp(1e-6, 1.0);
    let s = (1.0 - mu * mu).max(0.0).sqrt();
    let g = s * (mu.acos() - s * mu) + (2.0 / 3.0) * ((s / mu) * (1.0 - s * s * s) - s);
    a + b * FRAC_1_PI * g
}

/// Ē_F = A (1 + (2/3 − 28/(15π)) r) = 2 ∫ E_F(μ) μ dμ.
#[inline]
pub fn fon_albedo_avg(r: f32) -> f32 {
    (1.0 + FON_C2 * r) / (1.0 + FON_C1 * r)
}

impl Eon {
    /// ρ_ms = ρ² Ē_F / (1 − ρ (1 − Ē_F)).
    #[inline]
    fn rho_ms(&self) -> Rgb {
        let avg = fon_albedo_avg(self.roughness);
        self.reflectance * self.reflectance * avg / (Rgb::ONE - self.reflectance * (1.0 - avg))
    }

    /// f(wo, wi), both above the surface.
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        let r = self.roughness;
        let f_ss = self.reflectance * (FRAC_1_PI * fon_factor(r, wo, wi));
        const EPS: f32 = 1e-7;
        let avg = fon_albedo_avg(r);
        let ms = (1.0 - fon_albedo(wo.z, r)).max(EPS) * (1.0 - fon_albedo(wi.z, r)).max(EPS) / (1.0 - avg).max(EPS);
        f_ss + self.rho_ms() * (FRAC_1_PI * ms)
    }

    /// The directional albedo in closed form: ρ E_F(μo) + ρ_ms (1 − E_F(μo)) (EON paper, eq. 12).
    pub fn albedo(&self, mu_o: f32) -> Rgb {
        let ef = fon_albedo(mu_o, self.roughness);
        self.reflectance * ef + self.rho_ms() * (1.0 - ef)
    }

    /// The density of [`Eon::sample_wi`].
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        let pu = uniform_probability(wo.z, self.roughness);
        pu / (2.0 * PI) + (1.0 - pu) * cltc_pdf(wo, wi, self.roughness)
    }

    /// Draws wi: the uniform hemisphere with probability P_u (chosen by `uc`), else the CLTC.
    #[inline]
    pub fn sample_wi(&self, wo: Vec3, uc: f32, u: Vec2) -> (Vec3, Lobe) {
        let pu = uniform_probability(wo.z, self.roughness);
        let wi = if uc < pu {
            let z = 1.0 - u.x;
            let s = (1.0 - z * z).max(0.0).sqrt();
            let phi = 2.0 * PI * u.y;
            Vec3::new(s * phi.cos(), s * phi.sin(), z)
        } else {
            cltc_sample(wo, self.roughness, u)
        };
        (wi, Lobe::DIFFUSE_REFLECTION)
    }
}

/// P_u(μ, r) = r^0.1 (0.162925 + μ(−0.372058 + (0.538233 − 0.290822 μ) μ)), the paper's fit for the
/// probability of the uniform lobe.
#[inline]
fn uniform_probability(mu: f32, r: f32) -> f32 {
    if r <= 0.0 {
        return 0.0;
    }
    (r.powf(0.1) * (0.162925 + mu * (-0.372058 + (0.538233 - 0.290822 * mu) * mu))).clamp(0.0, 1.0)
}

/// The CLTC matrix M = [[a, 0, b], [0, c, 0], [d, 0, 1]] fitted to f_ss at (μ, r) (the paper's §5.1).
#[inline]
fn ltc_coefficients(mu: f32, r: f32) -> (f32, f32, f32, f32) {
    let a = 1.0 + r * (0.303392 + (-0.518982 + 0.111709 * mu) * mu + (-0.276266 + 0.335918 * mu) * r);
    let b = r * (-1.16407 + 1.15859 * mu + (0.150815 - 0.150105 * mu) * r) / (mu * mu * mu - 1.43545);
    let c = 1.0 + (0.20013 + (-0.506373 + 0.261777 * mu) * mu) * r;
    let d = ((0.540852 + (-1.01625 + 0.475392 * mu) * mu) * r) / (-1.0743 + mu * (0.0725628 + mu));
    (a, b, c, d)
}

/// The frame of the LTC: x along wo's projection on the tangent plane.
#[inline]
fn ltc_frame(wo: Vec3) -> (Vec3, Vec3) {
    let len2 = wo.x * wo.x + wo.y * wo.y;
    let x = if len2 > 0.0 { Vec3::new(wo.x, wo.y, 0.0) / len2.sqrt() } else { Vec3::X };
    (x, Vec3::new(-x.y, x.x, 0.0))
}

/// A direction from the clipped LTC: a point of the clipped disk, lifted to the hemisphere, transformed
/// by M.
fn cltc_sample(wo: Vec3, r: f32, u: Vec2) -> Vec3 {
    let (a, b, c, d) = ltc_coefficients(wo.z, r);
    let radius = u.x.sqrt();
    let phi = 2.0 * PI * u.y;
    let (mut x, y) = (radius * phi.cos(), radius * phi.sin());
    let vz = 1.0 / (d * d + 1.0).sqrt();
    let s = 0.5 * (1.0 + vz);
    x = -((1.0 - y * y).max(0.0).sqrt() * (1.0 - s) + x * s);
    let wh = Vec3::new(x, y, (1.0 - (x * x + y * y)).max(0.0).sqrt());
    let w = Vec3::new(a * wh.x + b * wh.z, c * wh.y, d * wh.x + wh.z);
    let (fx, fy) = ltc_frame(wo);
    (fx * w.x + fy * w.y + Vec3::Z * w.z).normalize()
}

/// The density of [`cltc_sample`]: |M|² / |adj(M) wi|⁴ · max(0, (adj(M) wi)_z) / (π s).
fn cltc_pdf(wo: Vec3, wi: Vec3, r: f32) -> f32 {
    let (fx, fy) = ltc_frame(wo);
    let w = Vec3::new(wi.dot(fx), wi.dot(fy), wi.z);
    let (a, b, c, d) = ltc_coefficients(wo.z, r);
    let det = c * (a - b * d);
    let wh = Vec3::new(c * (w.x - b * w.z), (a - b * d) * w.y, -c * (d * w.x - a * w.z));
    let len2 = wh.length_squared();
    let vz = 1.0 / (d * d + 1.0).sqrt();
    let s = 0.5 * (1.0 + vz);
    let q = det / len2;
    q * q * wh.z.max(0.0) / (PI * s)
}

#[cfg(test)]
mod tests {
    use super::super::test_util::dir;
    use super::*;

    #[test]
    fn closed_form_average_is_the_integral_of_the_albedo() {
        for r in [0.0f32, 0.3, 0.7, 1.0] {
            let n = 20_000;
            let s: f64 =
                (0..n).map(|i| (i as f64 + 0.5) / n as f64).map(|mu| 2.0 * fon_albedo(mu as f32, r) as f64 * mu).sum();
            let s = s / n as f64;
            assert!((s - fon_albedo_avg(r) as f64).abs() < 2e-4, "r={r}: {s} vs {}", fon_albedo_avg(r));
        }
    }

    /// The closed-form E_F against a direct integral of Fujii's f_ss cos θi over the hemisphere.
    #[test]
    fn fon_albedo_matches_a_direct_integral() {
        for r in [0.5f32, 1.0] {
            for theta_o in [0.0f32, 40.0, 75.0] {
                let wo = dir(theta_o, 0.0);
                let (nt, np) = (400, 400);
                let mut sum = 0.0f64;
                for i in 0..nt {
                    let mu = (i as f32 + 0.5) / nt as f32;
                    for j in 0..np {
                        let phi = (j as f32 + 0.5) / np as f32 * 360.0;
                        let wi = dir(mu.acos().to_degrees(), phi);
                        sum += (fon_factor(r, wo, wi) * FRAC_1_PI * wi.z) as f64;
                    }
                }
                let e = sum * 2.0 * std::f64::consts::PI / (nt * np) as f64;
                let closed = fon_albedo(wo.z, r) as f64;
                assert!((e - closed).abs() < 1e-3, "r={r} θo={theta_o}: {e} vs {closed}");
            }
        }
    }

    #[test]
    fn white_albedo_is_one_in_closed_form() {
        let eon = Eon { reflectance: Rgb::ONE, roughness: 0.8 };
        for mu in [0.05f32, 0.3, 0.7, 1.0] {
            assert!((eon.albedo(mu) - Rgb::ONE).abs().max_element() < 1e-5);
        }
    }

    #[test]
    fn zero_roughness_is_lambert() {
        let eon = Eon { reflectance: Rgb::splat(0.6), roughness: 0.0 };
        let f = eon.eval(dir(20.0, 0.0), dir(70.0, 100.0));
        assert!((f - Rgb::splat(0.6 * FRAC_1_PI)).abs().max_element() < 1e-5, "{f}");
    }

    #[test]
    fn cltc_pdf_integrates_to_one() {
        for (r, theta) in [(0.5f32, 10.0f32), (1.0, 60.0), (0.2, 85.0)] {
            let wo = dir(theta, 30.0);
            let (nt, np) = (300, 600);
            let mut sum = 0.0f64;
            for i in 0..nt {
                let mu = (i as f32 + 0.5) / nt as f32;
                for j in 0..np {
                    let wi = dir(mu.acos().to_degrees(), (j as f32 + 0.5) / np as f32 * 360.0);
                    sum += cltc_pdf(wo, wi, r) as f64;
                }
            }
            let total = sum * 2.0 * std::f64::consts::PI / (nt * np) as f64;
            assert!((total - 1.0).abs() < 5e-3, "r={r} θ={theta}: {total}");
        }
    }
}
