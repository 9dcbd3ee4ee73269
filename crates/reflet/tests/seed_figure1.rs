//! The seed's Figure 1 against its closed form: a Lambert sphere of reflectance 0.5 under a point light
//! of intensity 60 W/sr has radiance L = 0.5/π · 60 · cos θ / d², computed here with the test's own
//! camera and ray-sphere arithmetic (in f64), independently of the renderer's.

use reflet::Film;
use reflet::render::render;
use reflet::scene::{Overrides, SceneFormat, load_str};
use std::f64::consts::PI;
use std::sync::atomic::AtomicBool;

const FIGURE_1: &str = include_str!("../../../scenes/seed/fig1-lambert.toml");

fn render_figure_1(width: u32, height: u32, spp: u32) -> Film {
    let overrides = Overrides { width: Some(width), height: Some(height), spp: Some(spp), seed: None };
    let (scene, settings) = load_str("fig1-lambert.toml", FIGURE_1, SceneFormat::Toml, &overrides).unwrap();
    let mut film = Film::new(width, height);
    let report = render(&scene, &settings, &mut film, &|_| {}, &AtomicBool::new(false));
    assert_eq!(report.samples_per_pixel, spp);
    film
}

type V = [f64; 3];
fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn scale(a: V, s: f64) -> V {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// Radiance seen through image point (x, y) (pixels, y down) of a `w × h` image, if the ray meets the
/// sphere at a point where cos θ_view ≥ `min_view_cos` (well inside the silhouette).
fn closed_form(x: f64, y: f64, w: f64, h: f64, min_view_cos: f64) -> Option<f64> {
    let t = (30f64).to_radians().tan();
    // Camera at the origin looking along +z, up +y: the image's right is −x.
    let d = [-(2.0 * x / w - 1.0) * t * w / h, (1.0 - 2.0 * y / h) * t, 1.0];
    let d = scale(d, 1.0 / dot(d, d).sqrt());
    let (c, r) = ([0.0, 0.0, 3.0], 1.0);
    let b = dot(d, c);
    let disc = b * b - (dot(c, c) - r * r);
    if disc < 0.0 {
        return None;
    }
    let p = scale(d, b - disc.sqrt());
    let n = sub(p, c);
    if -dot(n, d) < min_view_cos {
        return None;
    }
    let to_light = sub([0.0, 0.0, -2.0], p);
    let d2 = dot(to_light, to_light);
    let cos = dot(n, to_light) / d2.sqrt();
    Some(0.5 / PI * 60.0 * cos.max(0.0) / d2)
}

#[test]
fn sphere_pixels_match_the_closed_form() {
    let (w, h) = (120u32, 80u32);
    let film = render_figure_1(w, h, 256);
    let mut checked = 0;
    for py in 0..h {
        for px in 0..w {
            // The pixel's exact mean by a 12 × 12 midpoint rule, only for pixels wholly inside.
            let n = 12;
            let mut sum = 0.0;
            let mut inside = true;
            for j in 0..n {
                for i in 0..n {
                    let (x, y) = (px as f64 + (i as f64 + 0.5) / n as f64, py as f64 + (j as f64 + 0.5) / n as f64);
                    match closed_form(x, y, w as f64, h as f64, 0.2) {
                        Some(l) => sum += l,
                        None => inside = false,
                    }
                }
            }
            if !inside {
                continue;
            }
            let expected = sum / (n * n) as f64;
            let got = film.pixel(px, py);
            for channel in [got.x, got.y, got.z] {
                let rel = (channel as f64 - expected).abs() / expected;
                assert!(rel < 1e-3, "pixel ({px}, {py}): {channel} vs {expected} (relative error {rel:.2e})");
            }
            checked += 1;
        }
    }
    assert!(checked > 1500, "only {checked} pixels checked");
}

#[test]
fn centre_pixel_of_the_full_figure_is_0_597() {
    let film = render_figure_1(600, 400, 32);
    let centre = film.pixel(300, 200);
    // 0.5/π · 60/16 = 0.59683 at the sphere point nearest the camera.
    assert!((centre.x - 0.597).abs() < 0.002, "{centre}");
    let bytes = film.to_rgb8(reflet::film::Display::Linear);
    let i = (200 * 600 + 300) * 3;
    assert_eq!(&bytes[i..i + 3], &[152, 152, 152]);
    // The background is 0.5 grey in the top corners, untouched by any light.
    assert_eq!(film.pixel(0, 0), reflet::color::Rgb::splat(0.5));
}
