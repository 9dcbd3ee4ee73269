//! Long renders lose nothing: invalid samples are dropped and reported, a render stops at a pass
//! boundary when asked, a raised flag stops it within a pixel, and a checkpointed film resumes to the
//! uninterrupted image.

use reflet::Film;
use reflet::checkpoint::{self, Header};
use reflet::render::{pass_size, render, render_with};
use reflet::scene::{Overrides, SceneFormat, load_str};
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};

const FIGURE_1: &str = include_str!("../../../scenes/seed/fig1-lambert.toml");

fn scene(text: &str, overrides: Overrides) -> (reflet::Scene, reflet::RenderSettings) {
    load_str("test.toml", text, SceneFormat::Toml, &overrides).unwrap()
}

/// A valid scene whose light is so strong that near it I/d² overflows `f32`: those samples are
/// infinite, and must be dropped and counted, never written.
const OVERFLOW: &str = r#"
[render]
width = 32
height = 24
spp = 4
[camera]
position = [0, 0, 0]
look_at = [0, 0, 1]
[materials.grey]
type = "lambert"
[[objects]]
shape = { type = "sphere", center = [0, 0, 3], radius = 1 }
material = "grey"
[[lights]]
type = "point"
position = [0, 0, 1.5]
intensity = 3e38
"#;

#[test]
fn infinite_samples_are_dropped_counted_and_located() {
    let s = scene(OVERFLOW, Overrides::default());
    let mut film = Film::new(32, 24);
    let report = render(&s.0, &s.1, &mut film, &|_| {}, &AtomicBool::new(false));
    assert!(report.invalid_samples > 0, "{report:?}");
    let (x, y) = report.first_invalid_pixel.unwrap();
    // The first in raster order of the pixels that see the sphere within 0.94 of the light.
    assert!((8..24).contains(&x) && (4..20).contains(&y), "({x}, {y})");
    assert!(film.sums().iter().flatten().all(|v| v.is_finite()));
    assert!(film.linear_pixels().iter().all(|p| p.is_finite()));
    // Samples not dropped are still there: the sphere's rim, far from the light, is lit.
    assert!(film.linear_pixels().iter().any(|p| p.x > 0.0));
    // And the count does not depend on the threads.
    let mut again = Film::new(32, 24);
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let report1 = one.install(|| render(&s.0, &s.1, &mut again, &|_| {}, &AtomicBool::new(false)));
    assert_eq!((report1.invalid_samples, report1.first_invalid_pixel), (report.invalid_samples, Some((x, y))));
    assert_eq!(again, film);
}

#[test]
fn after_pass_stops_at_a_pass_boundary() {
    let s = scene(FIGURE_1, Overrides { width: Some(40), height: Some(20), spp: Some(64), seed: None });
    let mut film = Film::new(40, 20);
    let calls = AtomicU32::new(0);
    let report = render_with(&s.0, &s.1, &mut film, &|_| {}, &AtomicBool::new(false), &mut |film, report| {
        calls.fetch_add(1, Ordering::Relaxed);
        assert_eq!(film.samples_per_pixel(), report.samples_per_pixel);
        if report.passes == 3 { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
    });
    assert!(report.stopped && !report.cancelled);
    assert_eq!(report.passes, 3);
    assert_eq!(calls.load(Ordering::Relaxed), 3);
    assert_eq!(film.samples_per_pixel(), 3 * pass_size(64));
    // The hook is not called after the last pass.
    let mut whole = Film::new(40, 20);
    let mut calls = 0;
    render_with(&s.0, &s.1, &mut whole, &|_| {}, &AtomicBool::new(false), &mut |_, _| {
        calls += 1;
        ControlFlow::Continue(())
    });
    assert_eq!(calls, 64 / pass_size(64) - 1);
}

#[test]
fn a_raised_flag_stops_inside_a_band() {
    // One band of 8 rows: the flag, raised before the render, stops it before its first pixel.
    let s = scene(FIGURE_1, Overrides { width: Some(16), height: Some(8), spp: Some(4), seed: None });
    let mut film = Film::new(16, 8);
    let report = render(&s.0, &s.1, &mut film, &|_| {}, &AtomicBool::new(true));
    assert!(report.cancelled);
    assert_eq!((report.passes, report.rays, film.samples_per_pixel()), (0, 0, 0));
}

#[test]
fn a_checkpointed_film_resumes_to_the_uninterrupted_image() {
    let s = scene(FIGURE_1, Overrides { width: Some(48), height: Some(32), spp: Some(40), seed: Some(3) });
    let path = std::env::temp_dir().join(format!("reflet-robust-resume-{}.ck", std::process::id()));
    let mut film = Film::new(48, 32);
    render_with(&s.0, &s.1, &mut film, &|_| {}, &AtomicBool::new(false), &mut |film, report| {
        checkpoint::write(&path, &Header::new(&s.0, &s.1, film, 0, None), film).unwrap();
        if report.passes == 2 { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
    });
    let mut resumed = checkpoint::read(&path).unwrap();
    resumed.check_scene(&path, &s.0, &s.1).unwrap();
    assert_eq!(resumed.film.samples_per_pixel(), 2 * pass_size(40));
    render(&s.0, &s.1, &mut resumed.film, &|_| {}, &AtomicBool::new(false));
    let mut whole = Film::new(48, 32);
    render(&s.0, &s.1, &mut whole, &|_| {}, &AtomicBool::new(false));
    assert_eq!(resumed.film, whole);
    std::fs::remove_file(&path).unwrap();
}

/// The scene hash covers the files a scene names: the same scene text with another environment image
/// behind the same file name is another scene.
#[test]
fn the_scene_hash_covers_environment_images() {
    let dir = std::env::temp_dir().join(format!("reflet-robust-env-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene_path = dir.join("sky.toml");
    std::fs::write(
        &scene_path,
        "[camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, 1]\n[[lights]]\ntype = \"environment\"\nfile = \"sky.exr\"\n",
    )
    .unwrap();
    let hash_with = |value: f32| {
        let texels = [value, 0.5, 0.25, 1.0, 1.0, 1.0];
        let bytes: Vec<u8> = texels.iter().flat_map(|v| v.to_ne_bytes()).collect();
        image::save_buffer(dir.join("sky.exr"), &bytes, 2, 1, image::ColorType::Rgb32F).unwrap();
        reflet::scene::load_file(&scene_path, &Overrides::default()).unwrap().0.content_hash
    };
    let (a, b, a_again) = (hash_with(1.0), hash_with(2.0), hash_with(1.0));
    assert_ne!(a, b);
    assert_eq!(a, a_again);
    std::fs::remove_dir_all(&dir).unwrap();
}
