//! Multiple-scattering energy compensation for GGX (Kulla & Conty 2017, "Revisiting Physically Based
//! Shading at Imageworks", SIGGRAPH course "Physically Based Shading in Theory and Practice").
//!
//! A single-scattering microfacet lobe with F = 1 reflects only E(μo, α) = ∫ f_ss cos θi dωi < 1: the
//! light that bounces between facets more than once is lost. Kulla & Conty add the lobe
//!
//! f_ms(μo, μi) = (1 − E(μo)) (1 − E(μi)) / (π (1 − Ē)),   Ē(α) = 2 ∫₀¹ E(μ) μ dμ,
//!
//! whose albedo is exactly 1 − E(μo), so that f_ss + f_ms is energy-preserving at F = 1, and scale it
//! for a coloured Fresnel by F_ms = F̄² Ē / (1 − F̄ (1 − Ē)) (F̄ the hemispherical average of F): the
//! light that leaves after k bounces has been tinted k times.
//!
//! E and the Schlick-weighted E₅(μ, α) = ∫ f_ss(F = (1 − h·wo)⁵) cos θi dωi are tabulated for the
//! height-correlated Smith G2 by [`generate`], whose output is the committed `kulla_conty_table.rs`;
//! a test checks it against an independent integral. E₅ makes the albedo of a Schlick lobe exact:
//! E_F(μ) = F0 E(μ) + (1 − F0) E₅(μ).
//!
//! The compensated lobe's furnace is E_true(μo) + 1 − E_table(μo), so the table's interpolation error is
//! the furnace's error. E changes fastest at grazing angles, over a range of μ that shrinks with α (the
//! masking of wo depends on a = cot θo / α), and a table uniform in μ misses it: 2.4 % off at 89.5°. In
//! the masking coordinate x = (2/π) atan √a ([`masking_coordinate`]) that range fills the first half of
//! every row whatever the roughness, but x squeezes the rest of μ into a few columns at small α, where
//! E₅ ≈ (1 − μ)⁵ E still changes. The columns (NX of them) are therefore uniform in
//! y = (x + μ)/2 ([`column_of`]): spaced at most 2/(NX − 1) in x near grazing and in μ elsewhere. The
//! rows (NY) are uniform in [`row_of`], like ln α at small α and like r = √α at large α. Bilinear
//! interpolation in (y, ρ) holds the furnace of the
//! compensated conductor and of the rough plastic within ±0.1 % for every θo ≤ 89.5° and roughness
//! 0.01 … 1 (`furnace_is_one_to_a_thousandth`, `rough_plastic_furnace_is_one_to_a_thousandth`).
//!
//! The compensation lobe lives near the horizon at small α (1 − E(μi) is nonzero only where masking
//! bites), where cosine sampling rarely goes: [`sample_ms`] draws μi from a coordinate that spreads it.
//!
//! Regenerate with `cargo test --release -p reflet --lib kulla_conty::tests::generate_table -- --ignored`.

use super::kulla_conty_table as table;
use super::microfacet::MIN_ALPHA;
use crate::color::Rgb;
use crate::math::cos_sin_turn;
use glam::{DVec3, Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;

/// Table columns, uniform in y (see the module's documentation).
pub const NX: usize = 128;
/// Table rows, uniform in [`row_of`].
pub const NY: usize = 64;

/// The masking coordinate x ∈ [0, 1] of μ at α: (2/π) atan √(cot θ / α).
#[inline]
pub fn masking_coordinate(mu: f32, alpha: f32) -> f32 {
    let mu = mu.clamp(0.0, 1.0);
    // (1 − μ)(1 + μ): 1 − μ is exact in f32, 1 − μ² loses it near normal incidence.
    let sin = ((1.0 - mu) * (1.0 + mu)).max(0.0).sqrt();
    // atan √(μ / (α sin θ)), written to stay finite at μ = 1 (sin θ = 0).
    std::f32::consts::FRAC_2_PI * mu.sqrt().atan2((alpha * sin).sqrt())
}

/// The μ of masking coordinate x at α: cot θ = α tan²(π x / 2), μ = cot θ / √(1 + cot² θ).
#[inline]
pub fn mu_of_masking(x: f32, alpha: f32) -> f32 {
    let t = (x.clamp(0.0, 1.0) * std::f32::consts::FRAC_PI_2).tan();
    let cot = alpha * t * t;
    // 1 / √(1 + 1/cot²): finite when tan overflows at x = 1.
    if cot > 1e18 { 1.0 } else { cot / (1.0 + cot * cot).sqrt() }
}

/// The compensation sampler's grazing coordinate s ∈ [0, 1] of μ at α: atan √(μ/α) / atan √(1/α).
/// Near grazing it is the [`masking_coordinate`] (μ/α ≈ cot θ/α), so it spreads the range where masking
/// bites over half of [0, 1] whatever α; unlike x, its density is bounded at normal incidence.
#[inline]
pub fn grazing_coordinate(mu: f32, alpha: f32) -> f32 {
    (mu.clamp(0.0, 1.0) / alpha).sqrt().atan() / alpha.recip().sqrt().atan()
}

/// The μ of grazing coordinate s at α: α tan²(s atan √(1/α)).
#[inline]
pub fn mu_of_grazing(s: f32, alpha: f32) -> f32 {
    let t = (s.clamp(0.0, 1.0) * alpha.recip().sqrt().atan()).tan();
    (alpha * t * t).min(1.0)
}

/// ds/dμ of [`grazing_coordinate`]: √α / (2 √μ (α + μ) atan √(1/α)), infinite (integrably) at μ = 0.
#[inline]
pub fn grazing_density(mu: f32, alpha: f32) -> f32 {
    alpha.sqrt() / (2.0 * mu.sqrt() * (alpha + mu) * alpha.recip().sqrt().atan())
}

/// The column coordinate y ∈ [0, 1] of μ at α: (x + μ)/2, x the [`masking_coordinate`].
#[inline]
pub fn column_of(mu: f32, alpha: f32) -> f32 {
    0.5 * (masking_coordinate(mu, alpha) + mu.clamp(0.0, 1.0))
}

/// The masking coordinate in f64, for the generator's nodes.
fn masking_coordinate64(mu: f64, alpha: f64) -> f64 {
    let sin = (1.0 - mu * mu).max(0.0).sqrt();
    std::f64::consts::FRAC_2_PI * mu.sqrt().atan2((alpha * sin).sqrt())
}

/// The μ of column j at α: y(μ) = j/(NX − 1) solved by bisection in f64 (y is increasing in μ).
pub fn mu_node(j: usize, alpha: f32) -> f64 {
    let target = j as f64 / (NX - 1) as f64;
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    // 2⁻⁴⁰: far below f32's resolution of μ.
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if 0.5 * (masking_coordinate64(mid, f64::from(alpha)) + mid) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The slope ratio of [`row_of`]: its ln r and r terms change equally fast at r = K.
const K: f64 = 0.25;

/// The row coordinate ρ ∈ [0, 1] of α: ∝ r + K ln r (r = √α, from √[`MIN_ALPHA`] to 1), uniform in
/// ln α at small roughness, where E and E₅ at a fixed column change with the ratio of α between rows
/// (rows uniform in r put α = 0.001, 0.004, 0.009 in the first three), and uniform in r at large
/// roughness.
#[inline]
pub fn row_of(alpha: f32) -> f32 {
    row_of64(f64::from(alpha)) as f32
}

fn row_of64(alpha: f64) -> f64 {
    let r_min = f64::from(MIN_ALPHA).sqrt();
    let r = alpha.max(f64::from(MIN_ALPHA)).sqrt().min(1.0);
    (r - r_min + K * (r / r_min).ln()) / (1.0 - r_min + K * (1.0 / r_min).ln())
}

/// The α of row coordinate ρ ∈ [0, 1]: ρ(α) = `rho` solved by bisection in r.
fn alpha_of_row(rho: f64) -> f32 {
    let (mut lo, mut hi) = (f64::from(MIN_ALPHA).sqrt(), 1.0f64);
    for _ in 0..64 {
        let mid = 0.5 * (lo + hi);
        if row_of64(mid * mid) < rho {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let r = 0.5 * (lo + hi);
    ((r * r) as f32).clamp(MIN_ALPHA, 1.0)
}

/// The α of row i: ρ(α) = i/(NY − 1).
pub fn alpha_node(i: usize) -> f32 {
    alpha_of_row(i as f64 / (NY - 1) as f64)
}

/// Bilinear lookup of a table at (μ, α), in (y, ρ), clamped at the edges.
#[inline]
pub fn lookup(t: &[[f32; NX]; NY], mu: f32, alpha: f32) -> f32 {
    let x = column_of(mu, alpha) * (NX - 1) as f32;
    let y = row_of(alpha) * (NY - 1) as f32;
    let (x0, y0) = ((x as usize).min(NX - 2), (y as usize).min(NY - 2));
    let (fx, fy) = (x - x0 as f32, y - y0 as f32);
    let row = |i: usize| t[i][x0] * (1.0 - fx) + t[i][x0 + 1] * fx;
    row(y0) * (1.0 - fy) + row(y0 + 1) * fy
}

/// E(μ, α): the albedo of the single-scattering GGX lobe with F = 1.
#[inline]
pub fn e(mu: f32, alpha: f32) -> f32 {
    lookup(&table::E, mu, alpha)
}

/// E₅(μ, α): the albedo of the single-scattering lobe with F = (1 − h·wo)⁵.
#[inline]
pub fn e5(mu: f32, alpha: f32) -> f32 {
    lookup(&table::E5, mu, alpha)
}

/// Rows of [`averages`]' table, uniform in [`row_of`] like the tables of E.
const AVG_ROWS: usize = 1024;

/// (1 − Ē(α), Ē₅(α)) from a table of 1024 roughnesses computed once, on first use, from the interpolated
/// E and E₅ at each of them (not interpolated between the 64 rows of E, whose own interpolation at a
/// roughness between rows it would not follow: that left the compensation lobe's albedo up to 25 % away
/// from 1 − E(μo) at small α, where 1 − Ē is as small as 10⁻⁵, and the furnace 1.2 % off at 89.5°). The
/// rows are uniform in ρ, that is in ln α at small α, where 1 − Ē changes like a power of α: rows
/// uniform in r put α = 0.001 and 0.00104 side by side there, 3 % apart in 1 − Ē.
#[inline]
fn averages(alpha: f32) -> (f32, f32) {
    static TABLE: std::sync::OnceLock<Box<[(f32, f32); AVG_ROWS]>> = std::sync::OnceLock::new();
    let t = TABLE.get_or_init(|| {
        let mut t = Box::new([(0.0f32, 0.0f32); AVG_ROWS]);
        for (k, v) in t.iter_mut().enumerate() {
            let (one_minus_e, e5) = average_integrals(alpha_of_row(k as f64 / (AVG_ROWS - 1) as f64));
            *v = (one_minus_e as f32, e5 as f32);
        }
        t
    });
    let y = row_of(alpha) * (AVG_ROWS - 1) as f32;
    let y0 = (y as usize).min(AVG_ROWS - 2);
    let fy = y - y0 as f32;
    let (a, b) = (t[y0], t[y0 + 1]);
    (a.0 * (1.0 - fy) + b.0 * fy, a.1 * (1.0 - fy) + b.1 * fy)
}

/// (2 ∫ (1 − E(μ, α)) μ dμ, 2 ∫ E₅(μ, α) μ dμ) of the interpolated tables at α: 4-point Gauss-Legendre
/// on each column's interval of μ at α, where the interpolant is smooth (linear in y), in f64.
fn average_integrals(alpha: f32) -> (f64, f64) {
    // Nodes and weights on [0, 1].
    const GL4: [(f64, f64); 4] = [
        (0.069_431_844_202_973_71, 0.173_927_422_568_726_93),
        (0.330_009_478_207_571_9, 0.326_072_577_431_273_07),
        (0.669_990_521_792_428_1, 0.326_072_577_431_273_07),
        (0.930_568_155_797_026_3, 0.173_927_422_568_726_93),
    ];
    let (mut s, mut s5) = (0.0f64, 0.0f64);
    let mut m0 = 0.0f64;
    for j in 1..NX {
        let m1 = if j + 1 == NX { 1.0 } else { mu_node(j, alpha) };
        for (t, w) in GL4 {
            let mu = m0 + t * (m1 - m0);
            let weight = w * (m1 - m0) * mu;
            // Clamped as in `ms_lobe`: at small α, 1 − Ē ≈ 6 × 10⁻⁶ and E may exceed 1 by 10⁻⁷.
            s += f64::from((1.0 - e(mu as f32, alpha)).max(0.0)) * weight;
            s5 += f64::from(e5(mu as f32, alpha)) * weight;
        }
        m0 = m1;
    }
    (2.0 * s, 2.0 * s5)
}

/// Ē(α) = 2 ∫ E(μ) μ dμ.
#[inline]
pub fn e_avg(alpha: f32) -> f32 {
    1.0 - one_minus_e_avg(alpha)
}

/// 1 − Ē(α), the compensation lobe's normaliser (kept apart from Ē: it is as small as 10⁻⁵).
#[inline]
pub fn one_minus_e_avg(alpha: f32) -> f32 {
    averages(alpha).0
}

/// Ē₅(α) = 2 ∫ E₅(μ) μ dμ.
#[inline]
pub fn e5_avg(alpha: f32) -> f32 {
    averages(alpha).1
}

/// The albedo E_F(μ) = F0 E(μ) + (1 − F0) E₅(μ) of a single-scattering lobe with Schlick's Fresnel.
#[inline]
pub fn schlick_albedo(f0: Rgb, mu: f32, alpha: f32) -> Rgb {
    f0 * e(mu, alpha) + (Rgb::ONE - f0) * e5(mu, alpha)
}

/// The hemispherical average of [`schlick_albedo`]: F0 Ē + (1 − F0) Ē₅.
#[inline]
pub fn schlick_albedo_avg(f0: Rgb, alpha: f32) -> Rgb {
    f0 * e_avg(alpha) + (Rgb::ONE - f0) * e5_avg(alpha)
}

/// The multiple-scattering lobe for F = 1: (1 − E(μo))(1 − E(μi)) / (π (1 − Ē)), in sr⁻¹.
#[inline]
pub fn ms_lobe(alpha: f32, mu_o: f32, mu_i: f32) -> f32 {
    let denom = one_minus_e_avg(alpha);
    if denom < 1e-9 {
        return 0.0;
    }
    (1.0 - e(mu_o, alpha)).max(0.0) * (1.0 - e(mu_i, alpha)).max(0.0) * FRAC_1_PI / denom
}

/// The albedo of [`ms_lobe`] seen from μo: 1 − E(μo).
#[inline]
pub fn ms_albedo(alpha: f32, mu_o: f32) -> f32 {
    if one_minus_e_avg(alpha) < 1e-9 { 0.0 } else { (1.0 - e(mu_o, alpha)).max(0.0) }
}

/// Draws wi for the compensation lobe: φ uniform and μi from the equal mixture of μi uniform in the
/// [`grazing_coordinate`] s (`u.y` < ½) and uniform in μ. The lobe's cosine-weighted density
/// (1 − E(μi)) μi / (π (1 − Ē)) lives where masking bites at small α, where cosine sampling rarely goes:
/// the weight f_ms cos θi / pdf has a second moment below 3 (1 − E(μo))² at every α
/// (`ms_sampling_has_a_bounded_second_moment`), where a cosine hemisphere's grows as 1/α (310 at
/// α = 0.0025, 1900 at α = 0.001: fireflies, and the battery's furnace of the white metal 1.5 % low at
/// 89.5° at 30 000 samples). The density is bounded but at μ = 0, so the χ² test's quadrature can
/// integrate it (a mixture uniform in the masking coordinate x is infinite at μ = 1 too, like
/// (1 − μ)^-¾, which f32 directions cannot resolve).
#[inline]
pub fn sample_ms(alpha: f32, u: Vec2) -> Vec3 {
    let mu = if u.y < 0.5 { mu_of_grazing(2.0 * u.y, alpha) } else { 2.0 * u.y - 1.0 };
    let sin = ((1.0 - mu) * (1.0 + mu)).max(0.0).sqrt();
    let (cos_phi, sin_phi) = cos_sin_turn(u.x);
    Vec3::new(sin * cos_phi, sin * sin_phi, mu)
}

/// The solid-angle density of [`sample_ms`]: (ds/dμ + 1) / (4π) above the surface.
#[inline]
pub fn ms_pdf(alpha: f32, wi: Vec3) -> f32 {
    if wi.z <= 0.0 {
        return 0.0;
    }
    (grazing_density(wi.z.min(1.0), alpha) + 1.0) * (0.25 * FRAC_1_PI)
}

/// Kulla-Conty's colour of the multiply scattered light, F̄² Ē / (1 − F̄ (1 − Ē)).
#[inline]
pub fn ms_fresnel(f_avg: Rgb, alpha: f32) -> Rgb {
    let ea = e_avg(alpha);
    f_avg * f_avg * ea / (Rgb::ONE - f_avg * (1.0 - ea))
}

/// A midpoint node t ∈ (0, 1) moved toward the ends, u = (1 − cos πt)/2, and its Jacobian du/dt: the
/// grazing facets of GGX's long tail, which decide whether wi clears the horizon, sit at the end of the
/// visible normals' height coordinate; a uniform grid there is off by 10⁻³ at n = 256, this one by
/// 10⁻⁵.
fn end_weighted(t: f64) -> (f64, f64) {
    let pi = std::f64::consts::PI;
    (0.5 * (1.0 - (pi * t).cos()), 0.5 * pi * (pi * t).sin())
}

/// Smith's Λ of isotropic GGX in f64.
fn lambda64(alpha: f64, w: DVec3) -> f64 {
    let c2 = w.z * w.z;
    if c2 <= 0.0 {
        return f64::INFINITY;
    }
    0.5 * (-1.0 + (1.0 + alpha * alpha * (w.x * w.x + w.y * w.y) / c2).sqrt())
}

/// E(μ, α) and E₅(μ, α) by quadrature over the visible normals, in f64: with m drawn by the
/// spherical-cap method of Dupuy & Benyoub 2023 ("Sampling Visible GGX Normals with Spherical Caps",
/// HPG) and wi = reflect(wo, m), f_ss cos θi / pdf = G2/G1(wo), so
/// E = ∫∫ [wi.z > 0] G2(wo, wi)/G1(wo) du₁ du₂, on an n × n midpoint grid of the unit square (the cap's
/// height coordinate through [`end_weighted`]). f64 throughout: at grazing angles and small α the
/// visible normals crowd into a sliver that f32 directions resolve only to 10⁻².
pub fn integrate_e(mu: f64, alpha: f64, n: usize) -> (f64, f64) {
    let wo = DVec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
    let wo_std = DVec3::new(wo.x * alpha, wo.y * alpha, wo.z).normalize();
    let lo = lambda64(alpha, wo);
    let (mut e, mut e5) = (0.0f64, 0.0f64);
    for i in 0..n {
        let phi = 2.0 * std::f64::consts::PI * (i as f64 + 0.5) / n as f64;
        for j in 0..n {
            let (height, jacobian) = end_weighted((j as f64 + 0.5) / n as f64);
            let z = (1.0 - height) * (1.0 + wo_std.z) - wo_std.z;
            let sin_theta = (1.0 - z * z).max(0.0).sqrt();
            let m_std = DVec3::new(sin_theta * phi.cos(), sin_theta * phi.sin(), z) + wo_std;
            let m = DVec3::new(m_std.x * alpha, m_std.y * alpha, m_std.z.max(0.0)).normalize();
            let d = wo.dot(m);
            let wi = 2.0 * d * m - wo;
            if wi.z <= 0.0 {
                continue;
            }
            // G2/G1(wo) = (1 + Λo) / (1 + Λo + Λi).
            let w = (1.0 + lo) / (1.0 + lo + lambda64(alpha, wi)) * jacobian;
            e += w;
            e5 += w * (1.0 - d.clamp(0.0, 1.0)).powi(5);
        }
    }
    let cells = (n * n) as f64;
    (e / cells, e5 / cells)
}

/// The tables E and E₅, computed afresh with n × n points per node.
#[allow(clippy::type_complexity)]
pub fn generate(n: usize) -> (Box<[[f32; NX]; NY]>, Box<[[f32; NX]; NY]>) {
    use rayon::prelude::*;
    let rows: Vec<Vec<(f64, f64)>> = (0..NY)
        .into_par_iter()
        .map(|i| {
            let alpha = alpha_node(i);
            // μ = 0 itself sees nothing: its column holds the limit, taken a hair above.
            (0..NX).into_par_iter().map(|j| integrate_e(mu_node(j, alpha).max(1e-6), f64::from(alpha), n)).collect()
        })
        .collect();
    let (mut e, mut e5) = (Box::new([[0.0f32; NX]; NY]), Box::new([[0.0f32; NX]; NY]));
    for (i, row) in rows.iter().enumerate() {
        for (j, &(a, b)) in row.iter().enumerate() {
            e[i][j] = a as f32;
            e5[i][j] = b as f32;
        }
    }
    (e, e5)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An independent E(μ, α): the same integral of G2/G1(wo) over the unit square, but through Heitz's
    /// 2018 map of the square to the visible normals ("Sampling the GGX Distribution of Visible
    /// Normals", JCGT 7(4), listing 1) instead of the spherical caps, in f64 (its radial coordinate,
    /// whose end holds the tail, through [`end_weighted`]).
    fn e_by_heitz_vndf(mu: f64, alpha: f64, n: usize) -> (f64, f64) {
        let wo = DVec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
        let vh = DVec3::new(alpha * wo.x, alpha * wo.y, wo.z).normalize();
        let len2 = vh.x * vh.x + vh.y * vh.y;
        let t1 = if len2 > 0.0 { DVec3::new(-vh.y, vh.x, 0.0) / len2.sqrt() } else { DVec3::X };
        let t2 = vh.cross(t1);
        let lo = lambda64(alpha, wo);
        let (mut e, mut e5) = (0.0f64, 0.0f64);
        for i in 0..n {
            for j in 0..n {
                let (u1, jacobian) = end_weighted((i as f64 + 0.5) / n as f64);
                let u2 = (j as f64 + 0.5) / n as f64;
                let r = u1.sqrt();
                let phi = 2.0 * std::f64::consts::PI * u2;
                let (p1, mut p2) = (r * phi.cos(), r * phi.sin());
                let s = 0.5 * (1.0 + vh.z);
                p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * p2;
                let nh = t1 * p1 + t2 * p2 + vh * (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt();
                let m = DVec3::new(alpha * nh.x, alpha * nh.y, nh.z.max(0.0)).normalize();
                let d = wo.dot(m);
                let wi = 2.0 * d * m - wo;
                if wi.z <= 0.0 {
                    continue;
                }
                let w = (1.0 + lo) / (1.0 + lo + lambda64(alpha, wi)) * jacobian;
                e += w;
                e5 += w * (1.0 - d.clamp(0.0, 1.0)).powi(5);
            }
        }
        let cells = (n * n) as f64;
        (e / cells, e5 / cells)
    }

    #[test]
    fn committed_table_matches_a_fresh_integral() {
        for i in (0..NY).step_by(5) {
            let alpha = alpha_node(i);
            for j in (0..NX).step_by(9) {
                let mu = mu_node(j, alpha).max(1e-6);
                let (e_ref, e5_ref) = e_by_heitz_vndf(mu, f64::from(alpha), 512);
                let (e_t, e5_t) = (f64::from(table::E[i][j]), f64::from(table::E5[i][j]));
                assert!((e_t - e_ref).abs() < 2e-4, "E(μ={mu}, α={alpha}) = {e_t}, integral {e_ref}");
                assert!((e5_t - e5_ref).abs() < 2e-4, "E5(μ={mu}, α={alpha}) = {e5_t}, integral {e5_ref}");
            }
        }
    }

    #[test]
    fn columns_invert() {
        assert_eq!((column_of(0.0, 0.3), column_of(1.0, 0.3)), (0.0, 1.0));
        for alpha in [MIN_ALPHA, 0.01, 0.15, 0.5, 1.0] {
            for j in 0..NX {
                // (μ in f32 cannot resolve the last columns' 1 − μ < 10⁻⁶ at large α: E is flat there.)
                let y = column_of(mu_node(j, alpha) as f32, alpha) * (NX - 1) as f32;
                assert!((y - j as f32).abs() < 2e-2, "α={alpha}, column {j}: {y}");
            }
            // (Not beyond 0.95: at x = 0.99, 1 − μ ≈ 10⁻⁶ is held by f32 to a few per cent.)
            for x in [0.0f32, 0.1, 0.37, 0.5, 0.8, 0.95] {
                let back = masking_coordinate(mu_of_masking(x, alpha), alpha);
                assert!((back - x).abs() < 1e-4, "α={alpha}, x={x}: {back}");
            }
        }
    }

    #[test]
    fn grazing_coordinate_inverts_and_its_density_is_the_derivative() {
        for alpha in [MIN_ALPHA, 0.01, 0.2, 1.0] {
            assert_eq!(grazing_coordinate(0.0, alpha), 0.0);
            assert!(
                (grazing_coordinate(1.0, alpha) - 1.0).abs() < 1e-6 && (mu_of_grazing(1.0, alpha) - 1.0).abs() < 1e-5
            );
            for s in [0.05f32, 0.3, 0.5, 0.77, 0.99] {
                let back = grazing_coordinate(mu_of_grazing(s, alpha), alpha);
                assert!((back - s).abs() < 1e-5, "α={alpha}, s={s}: {back}");
            }
            let a = f64::from(alpha);
            let s64 = |mu: f64| (mu / a).sqrt().atan() / (1.0 / a).sqrt().atan();
            for mu in [0.001f64, 0.01, 0.1, 0.5, 0.9, 0.999] {
                let h = 1e-6 * mu.min(1.0 - mu);
                let numeric = (s64(mu + h) - s64(mu - h)) / (2.0 * h);
                let d = f64::from(grazing_density(mu as f32, alpha));
                assert!((d - numeric).abs() < 1e-4 * numeric, "α={alpha}, μ={mu}: {d} vs {numeric}");
            }
        }
    }

    #[test]
    fn ms_pdf_is_normalised_and_follows_its_sampler() {
        // The sampler's μ histogram against P(μ < m) = (s(m) + m)/2, and the density integrated over the
        // same bins (the density is normalised: the last edge is μ = 1).
        let mass = |m: f32, alpha: f32| 0.5 * f64::from(grazing_coordinate(m, alpha) + m);
        for alpha in [MIN_ALPHA, 0.0025, 0.09, 1.0] {
            let n = 200_000;
            let edges = [0.001f32, 0.01, 0.05, 0.2, 0.5, 0.9, 1.0];
            let mut counts = [0usize; 7];
            for i in 0..n {
                let (_, u) = super::super::random_triple(11, i);
                let w = sample_ms(alpha, u);
                assert!((w.length() - 1.0).abs() < 1e-5 && w.z >= 0.0);
                for (c, &e) in counts.iter_mut().zip(&edges) {
                    *c += usize::from(w.z < e || e == 1.0);
                }
            }
            for (c, &e) in counts.iter().zip(&edges) {
                let p = mass(e, alpha);
                let f = *c as f64 / n as f64;
                assert!((f - p).abs() < 5.0 * (p * (1.0 - p) / n as f64).sqrt() + 1e-5, "α={alpha}, μ<{e}: {f} vs {p}");
            }
            // ∫₀^m 2π pdf dμ = P(μ < m).
            for &e in &edges {
                let k = 100_000;
                let mut s = 0.0f64;
                for q in 0..k {
                    // μ = e t² (dense near 0, where the density is infinite like μ^-1/2).
                    let t = (q as f64 + 0.5) / k as f64;
                    let mu = f64::from(e) * t * t;
                    let w = Vec3::new((1.0 - mu * mu).sqrt() as f32, 0.0, mu as f32);
                    s += 2.0 * std::f64::consts::PI * f64::from(ms_pdf(alpha, w)) * 2.0 * f64::from(e) * t / k as f64;
                }
                let p = mass(e, alpha);
                assert!((s - p).abs() < 1e-3 * p.max(1e-2), "α={alpha}, μ<{e}: ∫ = {s} vs {p}");
            }
        }
    }

    /// The claim of [`sample_ms`]: with g(μi) = 2 (1 − E(μi)) μi / (1 − Ē) the compensation lobe's
    /// cosine-weighted density in μi and q(μi) = (ds/dμ + 1)/2 the sampler's, the weight is
    /// (1 − E(μo)) g/q, whose second moment over (1 − E(μo))² is ∫ g²/q dμ: below 3 at every α
    /// (a cosine hemisphere, q = 2μ, gives 310 at α = 0.0025).
    #[test]
    fn ms_sampling_has_a_bounded_second_moment() {
        for r in [0.0f32, 0.02, 0.035, 0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0] {
            let alpha = (r * r).max(MIN_ALPHA);
            let oma = f64::from(one_minus_e_avg(alpha));
            let (mut m2, mut norm, mut m2_cos) = (0.0f64, 0.0f64, 0.0f64);
            // Midpoints in s, where g changes fastest (s(1) = 1: the whole range of μ).
            let steps = 20_000;
            for k in 0..steps {
                let (m0, m1) = (
                    mu_of_grazing(k as f32 / steps as f32, alpha),
                    mu_of_grazing((k + 1) as f32 / steps as f32, alpha),
                );
                let mu = 0.5 * (m0 + m1);
                let g = 2.0 * f64::from((1.0 - e(mu, alpha)).max(0.0)) * f64::from(mu) / oma;
                let q = 0.5 * f64::from(grazing_density(mu, alpha) + 1.0);
                let dmu = f64::from(m1 - m0);
                m2 += g * g / q * dmu;
                m2_cos += g * g / (2.0 * f64::from(mu)) * dmu;
                norm += g * dmu;
            }
            assert!((norm - 1.0).abs() < 2e-3, "r={r}: ∫ g = {norm}");
            println!("r={r}: second moment {m2:.3}, cosine sampling's {m2_cos:.3}");
            assert!(m2 < 3.0, "r={r}: second moment {m2} (cosine sampling: {m2_cos})");
        }
    }

    #[test]
    fn averages_are_the_integrals_of_the_table() {
        for r in [0.0f32, 0.05, 0.2, 0.47, 1.0] {
            let alpha = (r * r).max(MIN_ALPHA);
            let steps = 200_000;
            let (mut s, mut s5) = (0.0f64, 0.0f64);
            for k in 0..steps {
                let mu = (k as f32 + 0.5) / steps as f32;
                s += f64::from(2.0 * (1.0 - e(mu, alpha)).max(0.0) * mu);
                s5 += f64::from(2.0 * e5(mu, alpha) * mu);
            }
            let (s, s5) = (s / f64::from(steps), s5 / f64::from(steps));
            let oma = f64::from(one_minus_e_avg(alpha));
            assert!((s - oma).abs() < 1e-3 * oma, "r={r}: 1 − Ē = {oma}, integral {s}");
            assert!((s5 - f64::from(e5_avg(alpha))).abs() < 1e-5, "r={r}: Ē5 = {}, integral {s5}", e5_avg(alpha));
        }
    }

    #[test]
    fn known_limits() {
        // A nearly smooth surface reflects everything (E → 1, E₅ → (1 − μ)⁵) but at grazing angles; at
        // α = 1, E(1) = 1 + ln ½ = 0.3069 (by hand: the visible normals are cosine-distributed, wi = 2θm
        // stays up for θm < 45°, and G2 = 2 cos θi / (1 + cos θi)).
        for mu in [0.2f32, 0.5, 0.9] {
            assert!((e(mu, MIN_ALPHA) - 1.0).abs() < 2e-3, "μ={mu}: {}", e(mu, MIN_ALPHA));
            assert!((e5(mu, MIN_ALPHA) - (1.0 - mu).powi(5)).abs() < 5e-3, "μ={mu}");
        }
        let e1 = e(1.0, 1.0);
        assert!((e1 - (1.0 + 0.5f32.ln())).abs() < 2e-4, "{e1}");
        // Monotone in roughness at normal incidence.
        let mut last = 2.0;
        for i in 0..NY {
            let v = table::E[i][NX - 1];
            assert!(v <= last + 1e-4);
            last = v;
        }
    }

    /// The thetas and roughnesses of the furnace tables.
    const THETAS: [f32; 11] = [0.0, 20.0, 45.0, 60.0, 70.0, 80.0, 85.0, 87.0, 88.0, 89.0, 89.5];
    const ROUGHNESSES: [f32; 11] = [0.01, 0.03, 0.05, 0.08, 0.12, 0.2, 0.3, 0.45, 0.6, 0.8, 1.0];

    /// A furnace table (markdown) of `albedo(r, μo)` and its worst deviation from 1.
    fn furnace_table(albedo: impl Fn(f32, f32) -> f64 + Sync) -> (String, (f64, f32, f32)) {
        use rayon::prelude::*;
        let mut table = String::from("| r \\ θo |");
        for t in THETAS {
            table += &format!(" {t}° |");
        }
        table += &format!("\n|---|{}\n", "---:|".repeat(THETAS.len()));
        let rows: Vec<Vec<f64>> = ROUGHNESSES
            .par_iter()
            .map(|&r| THETAS.par_iter().map(|&t| albedo(r, t.to_radians().cos())).collect())
            .collect();
        let mut worst = (0.0f64, 0.0, 0.0);
        for (&r, row) in ROUGHNESSES.iter().zip(&rows) {
            table += &format!("| {r} |");
            for (&t, &a) in THETAS.iter().zip(row) {
                table += &format!(" {a:.5} |");
                if (a - 1.0).abs() > worst.0 {
                    worst = ((a - 1.0).abs(), r, t);
                }
            }
            table += "\n";
        }
        (table, worst)
    }

    /// ∫ g(μi) · 2π μi dμi by the midpoint rule in the masking coordinate, where g changes fastest.
    fn hemisphere_integral(alpha: f32, g: impl Fn(f32) -> f64) -> f64 {
        let steps = 4000;
        let mut s = 0.0f64;
        for k in 0..steps {
            let (m0, m1) =
                (mu_of_masking(k as f32 / steps as f32, alpha), mu_of_masking((k + 1) as f32 / steps as f32, alpha));
            let mid = 0.5 * (m0 + m1);
            s += g(mid) * f64::from(mid) * f64::from(m1 - m0);
        }
        2.0 * std::f64::consts::PI * s
    }

    /// The compensated lobe at F = 1, E_ss(μo) + ∫ f_ms cos θi dωi with E_ss by an independent integral
    /// and the compensation's albedo by a midpoint rule in μi, at θo up to 89.5° and roughness 0.01 … 1.
    /// The table (docs/materials.md) is written to target/kulla-conty-furnace.md.
    #[test]
    fn furnace_is_one_to_a_thousandth() {
        let (table, worst) = furnace_table(|r, mu_o| {
            let alpha = (r * r).max(MIN_ALPHA);
            let (ss, _) = e_by_heitz_vndf(f64::from(mu_o), f64::from(alpha), 256);
            ss + hemisphere_integral(alpha, |mu_i| f64::from(ms_lobe(alpha, mu_o, mu_i)))
        });
        let _ = std::fs::write(concat!(env!("CARGO_MANIFEST_DIR"), "/../../target/kulla-conty-furnace.md"), &table);
        println!("{table}");
        assert!(worst.0 < 1e-3, "furnace off by {:.2e} at r = {}, θo = {}°", worst.0, worst.1, worst.2);
    }

    /// The rough plastic's coupling with a white base, E_F(μo) + (1 − E_F(μo)) ∫ 2 (1 − E_F(μi)) μi dμi /
    /// (1 − Ē_F) (what `RoughPlastic::eval` integrates to; its own test checks the formula), with the
    /// coat's E_F(μo) = F0 E + (1 − F0) E₅ by the independent integral, for η = 1.5 and 2.5.
    #[test]
    fn rough_plastic_furnace_is_one_to_a_thousandth() {
        for f0 in [0.04f32, 0.1836] {
            let (table, worst) = furnace_table(|r, mu_o| {
                let alpha = (r * r).max(MIN_ALPHA);
                let (e_ref, e5_ref) = e_by_heitz_vndf(f64::from(mu_o), f64::from(alpha), 256);
                let coat = f64::from(f0) * e_ref + f64::from(1.0 - f0) * e5_ref;
                let ef = |mu: f32| f0 * e(mu, alpha) + (1.0 - f0) * e5(mu, alpha);
                let avg = f0 * e_avg(alpha) + (1.0 - f0) * e5_avg(alpha);
                let base = hemisphere_integral(alpha, |mu_i| f64::from((1.0 - ef(mu_i)) / (1.0 - avg)))
                    * std::f64::consts::FRAC_1_PI;
                coat + f64::from(1.0 - ef(mu_o)) * base
            });
            let path = format!("{}/../../target/rough-plastic-furnace-f0-{f0}.md", env!("CARGO_MANIFEST_DIR"));
            let _ = std::fs::write(path, &table);
            println!("F0 = {f0}\n{table}");
            assert!(worst.0 < 1e-3, "F0 = {f0}: furnace off by {:.2e} at r = {}, θo = {}°", worst.0, worst.1, worst.2);
        }
    }

    #[test]
    fn compensated_albedo_is_one_in_closed_form() {
        // ∫ f_ms cos θi dωi = 1 − E(μo) by construction; check with a midpoint rule in μi.
        for alpha in [0.0025f32, 0.5] {
            for mu_o in [0.01f32, 0.1, 0.5, 0.9] {
                let s = hemisphere_integral(alpha, |mu_i| f64::from(ms_lobe(alpha, mu_o, mu_i)));
                let expected = f64::from(1.0 - e(mu_o, alpha));
                assert!((s - expected).abs() < 1e-3 * expected + 1e-7, "α={alpha}, μo={mu_o}: {s} vs {expected}");
            }
        }
    }

    /// Writes `kulla_conty_table.rs`. Run with `-- --ignored` after changing the GGX code.
    #[test]
    #[ignore]
    fn generate_table() {
        let (e, e5) = generate(512);
        let mut s = String::new();
        s.push_str("//! Generated by `cargo test --release -p reflet --lib kulla_conty::tests::generate_table -- --ignored`;\n");
        s.push_str(&format!(
            "//! do not edit. Rows ρ = i/{} (kulla_conty::row_of), columns y = j/{} (kulla_conty::column_of).\n\n",
            NY - 1,
            NX - 1,
        ));
        s.push_str("#![allow(clippy::excessive_precision)]\n\n");
        let write = |s: &mut String, name: &str, doc: &str, t: &[[f32; NX]; NY]| {
            s.push_str(&format!("/// {doc}\npub static {name}: [[f32; {NX}]; {NY}] = [\n"));
            for row in t.iter() {
                s.push_str("    [");
                // Shortest round-trip form: 1 − E near normal incidence is 10⁻⁶ at small α.
                s.push_str(&row.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(", "));
                s.push_str("],\n");
            }
            s.push_str("];\n\n");
        };
        write(&mut s, "E", "E(μ, α): single-scattering albedo of GGX with F = 1.", &e);
        write(&mut s, "E5", "E₅(μ, α): single-scattering albedo with F = (1 − h·wo)⁵.", &e5);
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/src/bsdf/kulla_conty_table.rs");
        std::fs::write(path, s.trim_end().to_owned() + "\n").unwrap();
    }
}
