//! The seed's Figure 4 against its closed form: the report's Cook-Torrance, f = (1 − m) f_OrenNayar +
//! m D F G / (4 cos θo cos θi) with GGX D at α = σ², Schlick's F and the report's Schlick-GGX G
//! (G1(x) = x / (x (1 − k) + k), k = (σ + 1)²/8), under a point light of 60 W/sr: L = f · 60 · cos θi /
//! d². Computed here in f64 with the test's own camera, ray-sphere and BRDF arithmetic, independently
//! of the renderer's; the same pixels with the height-correlated Smith G2 differ by far more than the
//! tolerance, so the test tells which shadowing term the figure's files use.

use reflet::Film;
use reflet::render::render;
use reflet::scene::{Overrides, SceneFormat, load_str};
use std::f64::consts::PI;
use std::sync::atomic::AtomicBool;

const FIGURES: [(&str, &str, f64); 3] = [
    ("fig4a-cook-torrance-metal0.toml", include_str!("../../../scenes/seed/fig4a-cook-torrance-metal0.toml"), 0.0),
    ("fig4b-cook-torrance-metal0.5.toml", include_str!("../../../scenes/seed/fig4b-cook-torrance-metal0.5.toml"), 0.5),
    ("fig4c-cook-torrance-metal1.toml", include_str!("../../../scenes/seed/fig4c-cook-torrance-metal1.toml"), 1.0),
];

type V = [f64; 3];
fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn add(a: V, b: V) -> V {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn scale(a: V, s: f64) -> V {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn unit(a: V) -> V {
    scale(a, 1.0 / dot(a, a).sqrt())
}

#[derive(Clone, Copy, PartialEq)]
enum Shadowing {
    SchlickGgx,
    Smith,
}

/// The report's BRDF (gold: ρ = F0 = (1, 0.85, 0.57), σ = 0.3 for both lobes) for unit vectors.
fn brdf(n: V, wo: V, wi: V, metalness: f64, g: Shadowing) -> V {
    let gold = [1.0, 0.85, 0.57];
    let sigma = 0.3f64;
    let (co, ci) = (dot(n, wo), dot(n, wi));
    // Oren-Nayar 1994, eq. 30: A + B max(0, cos Δφ) sin α tan β.
    let s2 = sigma * sigma;
    let (a, b) = (1.0 - 0.5 * s2 / (s2 + 0.33), 0.45 * s2 / (s2 + 0.09));
    let (to, ti) = (co.acos(), ci.acos());
    let po = unit(sub(wo, scale(n, co)));
    let pi = unit(sub(wi, scale(n, ci)));
    let cos_dphi = if (1.0 - co * co) > 1e-12 && (1.0 - ci * ci) > 1e-12 { dot(po, pi) } else { 0.0 };
    let on = (a + b * cos_dphi.max(0.0) * to.max(ti).sin() * to.min(ti).tan()) / PI;
    // GGX at α = σ², Schlick's Fresnel at h·wo.
    let alpha = s2;
    let h = unit(add(wo, wi));
    let ch = dot(n, h);
    let d = alpha * alpha / (PI * (ch * ch * (alpha * alpha - 1.0) + 1.0).powi(2));
    let geometry = match g {
        Shadowing::SchlickGgx => {
            let k = (sigma + 1.0) * (sigma + 1.0) / 8.0;
            let g1 = |x: f64| x / (x * (1.0 - k) + k);
            g1(co) * g1(ci)
        }
        Shadowing::Smith => {
            let lambda = |c: f64| 0.5 * (-1.0 + (1.0 + alpha * alpha * (1.0 - c * c) / (c * c)).sqrt());
            1.0 / (1.0 + lambda(co) + lambda(ci))
        }
    };
    let w = (1.0 - dot(h, wo)).powi(5);
    let spec = |f0: f64| (f0 + (1.0 - f0) * w) * d * geometry / (4.0 * co * ci);
    [0, 1, 2].map(|k| (1.0 - metalness) * gold[k] * on + metalness * spec(gold[k]))
}

/// Radiance through image point (x, y) (pixels, y down) of a `w × h` image, where the ray meets the
/// sphere with cos θ_view ≥ 0.2.
fn closed_form(x: f64, y: f64, w: f64, h: f64, metalness: f64, g: Shadowing) -> Option<V> {
    let t = (30f64).to_radians().tan();
    let d = unit([-(2.0 * x / w - 1.0) * t * w / h, (1.0 - 2.0 * y / h) * t, 1.0]);
    let c = [0.0, 0.0, 3.0];
    let b = dot(d, c);
    let disc = b * b - (dot(c, c) - 1.0);
    if disc < 0.0 {
        return None;
    }
    let p = scale(d, b - disc.sqrt());
    let n = sub(p, c);
    let wo = scale(d, -1.0);
    if dot(n, wo) < 0.2 {
        return None;
    }
    let to_light = sub([0.0, 0.0, -2.0], p);
    let d2 = dot(to_light, to_light);
    let wi = scale(to_light, 1.0 / d2.sqrt());
    let cos = dot(n, wi);
    if cos <= 0.0 {
        return Some([0.0; 3]);
    }
    Some(brdf(n, wo, wi, metalness, g).map(|f| f * 60.0 * cos / d2))
}

/// The pixel's exact mean by a 12 × 12 midpoint rule, for pixels wholly inside the sphere.
fn pixel_mean(px: u32, py: u32, w: u32, h: u32, metalness: f64, g: Shadowing) -> Option<V> {
    let n = 12;
    let mut sum = [0.0; 3];
    for j in 0..n {
        for i in 0..n {
            let (x, y) = (px as f64 + (i as f64 + 0.5) / n as f64, py as f64 + (j as f64 + 0.5) / n as f64);
            sum = add(sum, closed_form(x, y, w as f64, h as f64, metalness, g)?);
        }
    }
    Some(scale(sum, 1.0 / (n * n) as f64))
}

#[test]
fn figure_4_is_the_reports_cook_torrance_with_schlick_ggx_shadowing() {
    let (w, h, spp) = (90u32, 60u32, 256u32);
    for (name, text, metalness) in FIGURES {
        let overrides = Overrides { width: Some(w), height: Some(h), spp: Some(spp), seed: None };
        let (scene, settings) = load_str(name, text, SceneFormat::Toml, &overrides).unwrap();
        let mut film = Film::new(w, h);
        render(&scene, &settings, &mut film, &|_| {}, &AtomicBool::new(false));
        let (mut checked, mut told_apart) = (0, 0);
        for py in 0..h {
            for px in 0..w {
                let Some(expected) = pixel_mean(px, py, w, h, metalness, Shadowing::SchlickGgx) else { continue };
                let got = film.pixel(px, py);
                for (k, g) in [got.x, got.y, got.z].into_iter().enumerate() {
                    let e = expected[k];
                    let rel = (f64::from(g) - e).abs() / e.max(1e-3);
                    assert!(rel < 5e-3, "{name} pixel ({px}, {py}) channel {k}: {g} vs {e} (relative error {rel:.2e})");
                }
                // Would the height-correlated Smith G2 fail this test's tolerance here?
                let smith = pixel_mean(px, py, w, h, metalness, Shadowing::Smith).unwrap();
                if (smith[0] - expected[0]).abs() > 2.0 * 5e-3 * expected[0].max(1e-3) {
                    told_apart += 1;
                }
                checked += 1;
            }
        }
        assert!(checked > 800, "{name}: only {checked} pixels checked");
        // Where the specular lobe dominates (the gold of Figure 4c), Smith's G2 would fail the tolerance
        // twice over on some pixels. (At metalness 0.5 the diffuse half hides the difference at this
        // size: the closed forms are told apart on no pixel, so the check says nothing there.)
        if metalness >= 1.0 {
            assert!(told_apart >= 10, "{name}: Smith and Schlick-GGX differ on only {told_apart} pixels");
        }
    }
}

#[test]
fn centre_pixels_are_the_hand_values() {
    // The sphere point nearest the camera, (0, 0, 2), faces both camera and light (d = 4): wo = wi = n,
    // so h = n, D = 1/(π α²), G = 1, F = F0, Oren-Nayar's B term vanishes: f = (1 − m) ρ A/π +
    // m F0/(4π α²), L = f · 60/16. At α = 0.09 the specular part saturates a linear display.
    for (name, text, m) in FIGURES {
        // An odd size puts the point at the centre pixel's centre; pixels of 0.003 rad keep the
        // highlight's fall-off inside the pixel below 10⁻³.
        let (w, h) = (601, 401);
        let overrides = Overrides { width: Some(w), height: Some(h), spp: Some(8), seed: None };
        let (scene, settings) = load_str(name, text, SceneFormat::Toml, &overrides).unwrap();
        let mut film = Film::new(w, h);
        render(&scene, &settings, &mut film, &|_| {}, &AtomicBool::new(false));
        let a = 1.0 - 0.5 * 0.09 / (0.09 + 0.33);
        let alpha2 = 0.09f64 * 0.09;
        let expected = |rho: f64| ((1.0 - m) * rho * a / PI + m * rho / (4.0 * PI * alpha2)) * 60.0 / 16.0;
        let centre = film.pixel(300, 200);
        for (k, rho) in [1.0, 0.85, 0.57].into_iter().enumerate() {
            let e = expected(rho);
            let got = f64::from(centre[k]);
            assert!((got - e).abs() < 5e-3 * e, "{name} channel {k}: {got} vs {e}");
        }
    }
}
