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
//! masking of wo depends on a = cot θo / α), and a table uniform in μ misses it: 2.4 % off at 89.5°.
//! The rows are uniform in roughness r = √α (NY of them), the columns (NX) uniform in
//! x = (2/π) atan √a: near grazing x ∝ √a, so the range where masking bites (a ≲ 1) fills the first
//! half of every row whatever the roughness, and E at a given x hardly changes from row to row; near
//! normal incidence 1 − μ is proportional to (1 − x)⁴/α², so E, smooth in μ, is nearly flat in x there
//! too. Bilinear interpolation in (x, r) then holds the furnace within ±0.1 % for every θo ≤ 89.5° and
//! roughness 0.01 … 1 (`furnace_is_one_to_a_thousandth`), where the 32 × 32 table uniform in μ it
//! replaces was off by 2.4 %.
//!
//! Regenerate with `cargo test --release -p reflet --lib kulla_conty::tests::generate_table -- --ignored`.

use super::kulla_conty_table as table;
use super::microfacet::{Ggx, MIN_ALPHA, reflect};
use crate::color::Rgb;
use glam::{Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;

/// Table columns, uniform in x (see the module's documentation).
pub const NX: usize = 48;
/// Table rows, uniform in roughness.
pub const NY: usize = 32;

/// The column coordinate x ∈ [0, 1] of μ at α: (2/π) atan √(cot θ / α).
#[inline]
pub fn column_of(mu: f32, alpha: f32) -> f32 {
    let mu = mu.clamp(0.0, 1.0);
    let sin = (1.0 - mu * mu).max(0.0).sqrt();
    // atan √(μ / (α sin θ)), written to stay finite at μ = 1 (sin θ = 0).
    std::f32::consts::FRAC_2_PI * mu.sqrt().atan2((alpha * sin).sqrt())
}

/// The μ of column j at α: the inverse of [`column_of`] at x = j/(NX − 1), cot θ = α tan²(π x / 2).
#[inline]
pub fn mu_node(j: usize, alpha: f32) -> f32 {
    let x = j as f64 / (NX - 1) as f64;
    if j + 1 == NX {
        return 1.0;
    }
    let t = (x * std::f64::consts::FRAC_PI_2).tan();
    let cot = f64::from(alpha) * t * t;
    (cot / (1.0 + cot * cot).sqrt()) as f32
}

/// The roughness r = √α of row i: i/(NY − 1), α clamped to [`MIN_ALPHA`].
#[inline]
pub fn roughness_node(i: usize) -> f32 {
    i as f32 / (NY - 1) as f32
}

/// The α of row i.
#[inline]
pub fn alpha_node(i: usize) -> f32 {
    (roughness_node(i) * roughness_node(i)).max(MIN_ALPHA)
}

/// Bilinear lookup of a table at (μ, α), in (x, r), clamped at the edges.
#[inline]
pub fn lookup(t: &[[f32; NX]; NY], mu: f32, alpha: f32) -> f32 {
    let r = alpha.max(MIN_ALPHA).sqrt().min(1.0);
    let x = column_of(mu, alpha) * (NX - 1) as f32;
    let y = r * (NY - 1) as f32;
    let (x0, y0) = ((x as usize).min(NX - 2), (y as usize).min(NY - 2));
    let (fx, fy) = (x - x0 as f32, y - y0 as f32);
    let row = |i: usize| t[i][x0] * (1.0 - fx) + t[i][x0 + 1] * fx;
    row(y0) * (1.0 - fy) + row(y0 + 1) * fy
}

/// Columns of the E₅ table, uniform in μ at (j + ½)/NX5: E₅ ≈ (1 − μ)⁵ E changes over the whole range of
/// μ, not only at grazing angles, so the x columns of E, which put half of a smooth row's μ range into
/// its last columns, would lose it at small α.
pub const NX5: usize = 32;

/// The μ of column j of the E₅ table.
#[inline]
pub fn mu_node5(j: usize) -> f32 {
    (j as f32 + 0.5) / NX5 as f32
}

/// Bilinear lookup of the E₅ table at (μ, α), in (μ, r), clamped at the edges.
#[inline]
pub fn lookup_mu(t: &[[f32; NX5]; NY], mu: f32, alpha: f32) -> f32 {
    let r = alpha.max(MIN_ALPHA).sqrt().min(1.0);
    let x = (mu.clamp(0.0, 1.0) * NX5 as f32 - 0.5).clamp(0.0, (NX5 - 1) as f32);
    let y = r * (NY - 1) as f32;
    let (x0, y0) = ((x as usize).min(NX5 - 2), (y as usize).min(NY - 2));
    let (fx, fy) = (x - x0 as f32, y - y0 as f32);
    let row = |i: usize| t[i][x0] * (1.0 - fx) + t[i][x0 + 1] * fx;
    row(y0) * (1.0 - fy) + row(y0 + 1) * fy
}

/// Linear lookup of a per-roughness table at α.
#[inline]
pub fn lookup_avg(t: &[f32; NY], alpha: f32) -> f32 {
    let r = alpha.max(MIN_ALPHA).sqrt().min(1.0);
    let y = r * (NY - 1) as f32;
    let y0 = (y as usize).min(NY - 2);
    let fy = y - y0 as f32;
    t[y0] * (1.0 - fy) + t[y0 + 1] * fy
}

/// E(μ, α): the albedo of the single-scattering GGX lobe with F = 1.
#[inline]
pub fn e(mu: f32, alpha: f32) -> f32 {
    lookup(&table::E, mu, alpha)
}

/// E₅(μ, α): the albedo of the single-scattering lobe with F = (1 − h·wo)⁵.
#[inline]
pub fn e5(mu: f32, alpha: f32) -> f32 {
    lookup_mu(&table::E5, mu, alpha)
}

/// Ē(α) = 2 ∫ E(μ) μ dμ.
#[inline]
pub fn e_avg(alpha: f32) -> f32 {
    1.0 - one_minus_e_avg(alpha)
}

/// Rows of [`one_minus_e_avg`]'s table, uniform in roughness.
const AVG_ROWS: usize = 1024;

/// 1 − Ē(α), the compensation lobe's normaliser, from a table of 1024 roughnesses computed once from the
/// interpolated E at each of them: 1 − Ē is as small as 10⁻⁵ at small α, where interpolating Ē itself
/// between the 32 rows of E (whose own interpolation at a roughness between rows it does not follow)
/// left the compensation lobe's albedo up to 25 % away from 1 − E(μo), the furnace 1.2 % off at 89.5°.
#[inline]
pub fn one_minus_e_avg(alpha: f32) -> f32 {
    static TABLE: std::sync::OnceLock<Box<[f32; AVG_ROWS]>> = std::sync::OnceLock::new();
    let t = TABLE.get_or_init(|| {
        let mut t = Box::new([0.0f32; AVG_ROWS]);
        for (k, v) in t.iter_mut().enumerate() {
            let r = k as f32 / (AVG_ROWS - 1) as f32;
            *v = one_minus_e_avg_integral((r * r).max(MIN_ALPHA)) as f32;
        }
        t
    });
    let r = alpha.max(MIN_ALPHA).sqrt().min(1.0);
    let y = r * (AVG_ROWS - 1) as f32;
    let y0 = (y as usize).min(AVG_ROWS - 2);
    let fy = y - y0 as f32;
    t[y0] * (1.0 - fy) + t[y0 + 1] * fy
}

/// 2 ∫ (1 − E(μ, α)) μ dμ of the interpolated table at α, by the midpoint rule in the column
/// coordinate x (μ = cot θ / √(1 + cot² θ), cot θ = α tan²(π x / 2)), where the interpolant is linear
/// between columns, in f64.
fn one_minus_e_avg_integral(alpha: f32) -> f64 {
    let steps = 4096;
    let a = f64::from(alpha);
    let half_pi = std::f64::consts::FRAC_PI_2;
    let mu_of = |x: f64| {
        let t = (x * half_pi).tan();
        let cot = a * t * t;
        cot / (1.0 + cot * cot).sqrt()
    };
    let mut s = 0.0f64;
    for k in 0..steps {
        let (x0, x1) = (k as f64 / steps as f64, (k + 1) as f64 / steps as f64);
        let (m0, m1) = (mu_of(x0), if k + 1 == steps { 1.0 } else { mu_of(x1) });
        let mid = 0.5 * (m0 + m1);
        s += (1.0 - f64::from(e(mid as f32, alpha))) * mid * (m1 - m0);
    }
    2.0 * s
}

/// Ē₅(α) = 2 ∫ E₅(μ) μ dμ.
#[inline]
pub fn e5_avg(alpha: f32) -> f32 {
    lookup_avg(&table::E5_AVG, alpha)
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
fn end_weighted(t: f64) -> (f32, f64) {
    let pi = std::f64::consts::PI;
    ((0.5 * (1.0 - (pi * t).cos())) as f32, 0.5 * pi * (pi * t).sin())
}

/// E(μ, α) and E₅(μ, α) by quadrature over the visible normals: with m drawn by
/// [`Ggx::sample_visible_normal`] and wi = reflect(wo, m), f_ss cos θi / pdf = G2/G1(wo), so
/// E = ∫∫ [wi.z > 0] G2(wo, wi)/G1(wo) du₁ du₂, on an n × n midpoint grid of the unit square (the cap's
/// height coordinate through [`end_weighted`]).
pub fn integrate_e(mu: f32, alpha: f32, n: usize) -> (f64, f64) {
    let g = Ggx { ax: alpha, ay: alpha };
    let wo = Vec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
    let g1 = g.g1(wo) as f64;
    let (mut e, mut e5) = (0.0f64, 0.0f64);
    for i in 0..n {
        for j in 0..n {
            let (height, jacobian) = end_weighted((j as f64 + 0.5) / n as f64);
            let u = Vec2::new((i as f32 + 0.5) / n as f32, height);
            let m = g.sample_visible_normal(wo, u);
            let wi = reflect(wo, m);
            if wi.z <= 0.0 {
                continue;
            }
            let w = g.g2(wo, wi) as f64 / g1 * jacobian;
            e += w;
            e5 += w * (1.0 - wo.dot(m).clamp(0.0, 1.0) as f64).powi(5);
        }
    }
    let cells = (n * n) as f64;
    (e / cells, e5 / cells)
}

/// The tables, computed afresh: (E, E₅, Ē, Ē₅). Ē is integrated from the bilinear interpolant itself,
/// so that the compensation lobe's albedo is exactly 1 − E(μo) for the interpolated E.
#[allow(clippy::type_complexity)]
pub fn generate(n: usize) -> (Box<[[f32; NX]; NY]>, Box<[[f32; NX5]; NY]>, [f32; NY], [f32; NY]) {
    use rayon::prelude::*;
    let mut e = Box::new([[0.0f32; NX]; NY]);
    let mut e5 = Box::new([[0.0f32; NX5]; NY]);
    let rows: Vec<(Vec<f64>, Vec<f64>)> = (0..NY)
        .into_par_iter()
        .map(|i| {
            let alpha = alpha_node(i);
            // μ = 0 itself sees nothing: its column holds the limit, taken a hair above.
            let e = (0..NX).map(|j| integrate_e(mu_node(j, alpha).max(1e-6), alpha, n).0).collect();
            let e5 = (0..NX5).map(|j| integrate_e(mu_node5(j), alpha, n).1).collect();
            (e, e5)
        })
        .collect();
    for (i, (row, row5)) in rows.iter().enumerate() {
        for (j, &a) in row.iter().enumerate() {
            e[i][j] = a as f32;
        }
        for (j, &b) in row5.iter().enumerate() {
            e5[i][j] = b as f32;
        }
    }
    let (mut ea, mut e5a) = ([0.0f32; NY], [0.0f32; NY]);
    for i in 0..NY {
        let alpha = alpha_node(i);
        let steps = 16384;
        let (mut s, mut s5) = (0.0f64, 0.0f64);
        for k in 0..steps {
            let mu = (k as f32 + 0.5) / steps as f32;
            s += (lookup(&e, mu, alpha) * mu) as f64;
            s5 += (lookup_mu(&e5, mu, alpha) * mu) as f64;
        }
        ea[i] = (2.0 * s / steps as f64) as f32;
        e5a[i] = (2.0 * s5 / steps as f64) as f32;
    }
    (e, e5, ea, e5a)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An independent E(μ, α): the same integral of G2/G1(wo) over the unit square, but through Heitz's
    /// 2018 map of the square to the visible normals ("Sampling the GGX Distribution of Visible
    /// Normals", JCGT 7(4), listing 1) instead of the spherical caps, with f64 sums (its radial
    /// coordinate, whose end holds the tail, through [`end_weighted`]).
    fn e_by_heitz_vndf(mu: f32, alpha: f32, n: usize) -> (f64, f64) {
        use glam::DVec3;
        // In f64 throughout, with its own Smith Λ: at grazing angles and small α the visible normals
        // crowd into a sliver that f32 directions resolve only to 10⁻².
        let (mu, alpha) = (f64::from(mu), f64::from(alpha));
        let lambda = |w: DVec3| {
            let c2 = w.z * w.z;
            if c2 <= 0.0 {
                f64::INFINITY
            } else {
                0.5 * (-1.0 + (1.0 + alpha * alpha * (w.x * w.x + w.y * w.y) / c2).sqrt())
            }
        };
        let wo = DVec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
        let vh = DVec3::new(alpha * wo.x, alpha * wo.y, wo.z).normalize();
        let len2 = vh.x * vh.x + vh.y * vh.y;
        let t1 = if len2 > 0.0 { DVec3::new(-vh.y, vh.x, 0.0) / len2.sqrt() } else { DVec3::X };
        let t2 = vh.cross(t1);
        let lo = lambda(wo);
        let g1 = 1.0 / (1.0 + lo);
        let (mut e, mut e5) = (0.0f64, 0.0f64);
        for i in 0..n {
            for j in 0..n {
                let (u1, jacobian) = end_weighted((i as f64 + 0.5) / n as f64);
                let u2 = (j as f64 + 0.5) / n as f64;
                let r = f64::from(u1).sqrt();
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
                let w = g1.recip() / (1.0 + lo + lambda(wi)) * jacobian;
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
            for j in (0..NX).step_by(5) {
                let mu = mu_node(j, alpha).max(1e-6);
                let (e_ref, _) = e_by_heitz_vndf(mu, alpha, 512);
                let e_t = table::E[i][j] as f64;
                assert!((e_t - e_ref).abs() < 2e-4, "E(μ={mu}, α={alpha}) = {e_t}, integral {e_ref}");
            }
            // E₅ comes from the previous generator (a uniform grid of the unit square, 512²): 10⁻³.
            for j in (0..NX5).step_by(5) {
                let mu = mu_node5(j);
                let (_, e5_ref) = e_by_heitz_vndf(mu, alpha, 512);
                let e5_t = table::E5[i][j] as f64;
                assert!((e5_t - e5_ref).abs() < 1e-3, "E5(μ={mu}, α={alpha}) = {e5_t}, integral {e5_ref}");
            }
        }
    }

    #[test]
    fn columns_invert() {
        assert_eq!((column_of(0.0, 0.3), column_of(1.0, 0.3)), (0.0, 1.0));
        for alpha in [MIN_ALPHA, 0.01, 0.15, 0.5, 1.0] {
            for j in 0..NX {
                // (μ in f32 cannot resolve the last columns' 1 − μ < 10⁻⁶ at large α: E is flat there.)
                let x = column_of(mu_node(j, alpha), alpha) * (NX - 1) as f32;
                assert!((x - j as f32).abs() < 2e-2, "α={alpha}, column {j}: {x}");
            }
        }
    }

    #[test]
    fn averages_are_the_integrals_of_the_table() {
        for i in [0, 7, 15, NY - 1] {
            let alpha = alpha_node(i);
            let steps = 4000;
            let s: f32 = (0..steps).map(|k| (k as f32 + 0.5) / steps as f32).map(|mu| 2.0 * e(mu, alpha) * mu).sum();
            assert!((s / steps as f32 - e_avg(alpha)).abs() < 1e-4);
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

    /// The compensated lobe at F = 1, E_ss(μo) + ∫ f_ms cos θi dωi with E_ss by an independent integral
    /// and the compensation's albedo by a midpoint rule in μi, at θo up to 89.5° and roughness 0.01 … 1.
    /// The table (docs/materials.md) is written to target/kulla-conty-furnace.md.
    #[test]
    fn furnace_is_one_to_a_thousandth() {
        let thetas = [0.0f32, 20.0, 45.0, 60.0, 70.0, 80.0, 85.0, 87.0, 88.0, 89.0, 89.5];
        let mut worst = (0.0f64, 0.0, 0.0);
        let mut table = String::from("| r \\ θo |");
        for t in thetas {
            table += &format!(" {t}° |");
        }
        table += &format!("\n|---|{}\n", "---:|".repeat(thetas.len()));
        for r in [0.01f32, 0.03, 0.05, 0.08, 0.12, 0.2, 0.3, 0.45, 0.6, 0.8, 1.0] {
            let alpha = (r * r).max(MIN_ALPHA);
            table += &format!("| {r} |");
            for theta in thetas {
                let mu_o = theta.to_radians().cos();
                let (ss, _) = e_by_heitz_vndf(mu_o, alpha, 256);
                let steps = 4000;
                let ms: f64 = (0..steps)
                    .map(|k| (k as f32 + 0.5) / steps as f32)
                    .map(|mu_i| f64::from(ms_lobe(alpha, mu_o, mu_i) * mu_i) * 2.0 * std::f64::consts::PI)
                    .sum::<f64>()
                    / f64::from(steps);
                let dev = (ss + ms - 1.0).abs();
                table += &format!(" {:.5} |", ss + ms);
                if dev > worst.0 {
                    worst = (dev, r, theta);
                }
            }
            table += "\n";
        }
        let _ = std::fs::write(concat!(env!("CARGO_MANIFEST_DIR"), "/../../target/kulla-conty-furnace.md"), &table);
        println!("{table}");
        assert!(worst.0 < 1e-3, "furnace off by {:.2e} at r = {}, θo = {}°", worst.0, worst.1, worst.2);
    }

    #[test]
    fn compensated_albedo_is_one_in_closed_form() {
        // ∫ f_ms cos θi dωi = 1 − E(μo) by construction; check with a midpoint rule in μi.
        let alpha = 0.5;
        for mu_o in [0.1f32, 0.5, 0.9] {
            let steps = 2000;
            let s: f32 = (0..steps)
                .map(|k| (k as f32 + 0.5) / steps as f32)
                .map(|mu_i| ms_lobe(alpha, mu_o, mu_i) * mu_i * 2.0 * std::f32::consts::PI)
                .sum::<f32>()
                / steps as f32;
            assert!((s - (1.0 - e(mu_o, alpha))).abs() < 1e-3, "μo={mu_o}: {s}");
        }
    }

    /// Writes `kulla_conty_table.rs`. Run with `-- --ignored` after changing the GGX code.
    #[test]
    #[ignore]
    fn generate_table() {
        // Ē itself is not written: `one_minus_e_avg` integrates the interpolated E at 1024 roughnesses.
        let (e, e5, _, e5a) = generate(512);
        let mut s = String::new();
        s.push_str("//! Generated by `cargo test --release -p reflet --lib kulla_conty::tests::generate_table -- --ignored`;\n");
        s.push_str(&format!(
            "//! do not edit. E: rows r = i/{} (α = r², clamped), columns x = j/{} (kulla_conty::column_of). E₅: rows\n//! r = i/{0}, columns μ = (j + ½)/{} (kulla_conty::lookup_mu).\n\n",
            NY - 1,
            NX - 1,
            NX5
        ));
        s.push_str("#![allow(clippy::excessive_precision)]\n\n");
        let write2 = |s: &mut String, name: &str, doc: &str, t: &[Vec<f32>]| {
            s.push_str(&format!("/// {doc}\npub const {name}: [[f32; {}]; {NY}] = [\n", t[0].len()));
            for row in t.iter() {
                s.push_str("    [");
                s.push_str(&row.iter().map(|v| format!("{v:.6}")).collect::<Vec<_>>().join(", "));
                s.push_str("],\n");
            }
            s.push_str("];\n\n");
        };
        let write1 = |s: &mut String, name: &str, doc: &str, t: &[f32; NY]| {
            s.push_str(&format!("/// {doc}\npub const {name}: [f32; {NY}] = [\n    "));
            s.push_str(&t.iter().map(|v| format!("{v:.6}")).collect::<Vec<_>>().join(", "));
            s.push_str(",\n];\n\n");
        };
        let e: Vec<Vec<f32>> = e.iter().map(|r| r.to_vec()).collect();
        let e5: Vec<Vec<f32>> = e5.iter().map(|r| r.to_vec()).collect();
        write2(&mut s, "E", "E(μ, α): single-scattering albedo of GGX with F = 1.", &e);
        write2(&mut s, "E5", "E₅(μ, α): single-scattering albedo with F = (1 − h·wo)⁵, on the μ grid.", &e5);
        write1(&mut s, "E5_AVG", "Ē₅(α) = 2 ∫ E₅ μ dμ of the interpolated table.", &e5a);
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/src/bsdf/kulla_conty_table.rs");
        std::fs::write(path, s.trim_end().to_owned() + "\n").unwrap();
    }
}
