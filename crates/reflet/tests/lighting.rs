//! Shadows, offsets and determinism on the seed's scene.

use glam::Vec3;
use reflet::Film;
use reflet::geometry::Ray;
use reflet::integrator::direct;
use reflet::math::offset_ray_origin;
use reflet::render::render;
use reflet::sampling::SampleStream;
use reflet::scene::{Overrides, SceneFormat, load_str};
use std::sync::atomic::AtomicBool;

const FIGURE_1: &str = include_str!("../../../scenes/seed/fig1-lambert.toml");
const FIGURE_3A: &str = include_str!("../../../scenes/seed/fig3a-plastic-s8.toml");

fn scene(text: &str, overrides: Overrides) -> (reflet::Scene, reflet::RenderSettings) {
    load_str("test.toml", text, SceneFormat::Toml, &overrides).unwrap()
}

#[test]
fn plane_in_the_spheres_shadow_receives_nothing_and_outside_it_the_closed_form() {
    let s = scene(FIGURE_1, Overrides::default());
    let mut sampler = SampleStream::new(0, 0, 0);
    // (0, −2, 14): the segment to the light at (0, 0, −2) passes 0.625 from the sphere's centre at z = 3.
    let down = Ray::new(Vec3::new(0.0, 5.0, 14.0), -Vec3::Y);
    assert_eq!(direct::li(&s.0, &down, &mut sampler).value, Vec3::ZERO);
    // (0, −2, 5) is lit: 1/π · 60 · cos θ / d² with d² = 53, cos θ = 2/√53, red plane.
    let down = Ray::new(Vec3::new(0.0, 5.0, 5.0), -Vec3::Y);
    let l = direct::li(&s.0, &down, &mut sampler).value;
    let expected = 60.0 / std::f32::consts::PI * (2.0 / 53f32.sqrt()) / 53.0;
    assert!((l.x - expected).abs() < 1e-5 * expected, "{l} vs {expected}");
    assert_eq!((l.y, l.z), (0.0, 0.0));
}

const CONTACT: &str = r#"
[camera]
position = [0, 2, -6]
look_at = [0, 0, 0]
[materials.white]
type = "lambert"
reflectance = 1
[[objects]]
shape = { type = "sphere", center = [0, 1, 0], radius = 1 }
material = "white"
[[objects]]
shape = { type = "plane", point = [0, 0, 0], normal = [0, 1, 0] }
material = "white"
[[lights]]
type = "point"
position = [0, 6, 0]
intensity = 10
"#;

#[test]
fn no_shadow_acne_on_lit_surfaces() {
    let s = scene(CONTACT, Overrides::default());
    let light = Vec3::new(0.0, 6.0, 0.0);
    let mut acne = 0;
    for i in 0..2000 {
        // Points on the sphere that the light sees (n · (light − p) > 0 ⇔ n_y > 1/5 for a light 5 above
        // the centre), and on the plane far from the sphere's shadow.
        let a = i as f32 * 0.618_034 * std::f32::consts::TAU;
        let z = 0.21 + 0.79 * (i as f32 / 2000.0);
        let n = Vec3::new((1.0 - z * z).sqrt() * a.cos(), z, (1.0 - z * z).sqrt() * a.sin());
        for (p, n) in
            [(Vec3::new(0.0, 1.0, 0.0) + n, n), (Vec3::new(3.0 + a.cos() * 20.0, 0.0, a.sin() * 20.0), Vec3::Y)]
        {
            let to = light - p;
            let ray = Ray::new(offset_ray_origin(p, n), to);
            if s.0.occluded(&ray, to.length() * (1.0 - 1e-4)) {
                acne += 1;
            }
        }
    }
    assert_eq!(acne, 0, "{acne} lit points found themselves in shadow");
}

#[test]
fn no_light_leaks_at_the_contact_point() {
    let s = scene(CONTACT, Overrides::default());
    let light = Vec3::new(0.0, 6.0, 0.0);
    // Plane points under the sphere, down to 1e-3 from the contact point, stay in its shadow.
    for r in [0.5f32, 0.1, 0.01, 1e-3] {
        for k in 0..16 {
            let a = k as f32 / 16.0 * std::f32::consts::TAU;
            let p = Vec3::new(r * a.cos(), 0.0, r * a.sin());
            let to = light - p;
            let ray = Ray::new(offset_ray_origin(p, Vec3::Y), to);
            assert!(s.0.occluded(&ray, to.length() * (1.0 - 1e-4)), "light leaks at {p}");
        }
    }
}

fn render_with_threads(text: &str, threads: usize) -> Film {
    let s = scene(text, Overrides { width: Some(96), height: Some(64), spp: Some(12), seed: Some(7) });
    let mut film = Film::new(96, 64);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| render(&s.0, &s.1, &mut film, &|_| {}, &AtomicBool::new(false)));
    film
}

#[test]
fn images_do_not_depend_on_the_thread_count() {
    let one = render_with_threads(FIGURE_3A, 1);
    let two = render_with_threads(FIGURE_3A, 2);
    let three = render_with_threads(FIGURE_3A, 3);
    assert_eq!(one, two);
    assert_eq!(one, three);
    // And the seed matters: another seed gives another (noisy) image.
    let s = scene(FIGURE_3A, Overrides { width: Some(96), height: Some(64), spp: Some(12), seed: Some(8) });
    let mut other = Film::new(96, 64);
    render(&s.0, &s.1, &mut other, &|_| {}, &AtomicBool::new(false));
    assert_ne!(one, other);
}

#[test]
fn a_cancelled_render_keeps_whole_passes_only() {
    let s = scene(FIGURE_1, Overrides { width: Some(64), height: Some(32), spp: Some(64), seed: None });
    let mut film = Film::new(64, 32);
    let cancel = AtomicBool::new(false);
    let passes = std::sync::atomic::AtomicU32::new(0);
    // Raise the flag from the progress callback once the first pass is under way.
    let report = render(
        &s.0,
        &s.1,
        &mut film,
        &|p| {
            if p.samples_done > 0 && passes.fetch_add(1, std::sync::atomic::Ordering::Relaxed) == 0 {
                cancel.store(true, std::sync::atomic::Ordering::Relaxed);
            }
        },
        &cancel,
    );
    assert!(report.cancelled);
    let step = reflet::render::pass_size(64);
    assert_eq!(film.samples_per_pixel() % step, 0);
    assert!(film.samples_per_pixel() >= step && film.samples_per_pixel() < 64);
    // Continuing from the partial film gives the image of an uninterrupted render, bit for bit.
    render(&s.0, &s.1, &mut film, &|_| {}, &AtomicBool::new(false));
    let mut whole = Film::new(64, 32);
    render(&s.0, &s.1, &mut whole, &|_| {}, &AtomicBool::new(false));
    assert_eq!(film, whole);
}

/// A camera 0.5 above a Lambert plane, looking straight down (below any light), lit by `light` (a TOML
/// `[[lights]]` table).
fn plane_under(light: &str, spp: u32) -> Film {
    let text = format!(
        "[render]\nwidth = 9\nheight = 9\nspp = {spp}\n[camera]\nposition = [0, 0.5, 0]\nlook_at = [0, 0, 0]\nup = [0, 0, 1]\nfov_y = 2\n\
         [materials.m]\ntype = \"lambert\"\nreflectance = 0.8\n[[objects]]\nshape = {{ type = \"plane\", point = [0, 0, 0], normal = [0, 1, 0] }}\nmaterial = \"m\"\n{light}"
    );
    let s = scene(&text, Overrides::default());
    let mut film = Film::new(9, 9);
    render(&s.0, &s.1, &mut film, &|_| {}, &AtomicBool::new(false));
    film
}

#[test]
fn directional_light_gives_rho_over_pi_e_cos() {
    // Light travelling along (1, −1, 0)/√2: cos θ = 1/√2 on the plane.
    let film = plane_under("[[lights]]\ntype = \"directional\"\ndirection = [1, -1, 0]\nirradiance = 3\n", 1);
    let expected = 0.8 / std::f32::consts::PI * 3.0 / 2f32.sqrt();
    for p in film.linear_pixels() {
        assert!((p.x - expected).abs() < 1e-5 * expected, "{p} vs {expected}");
    }
}

#[test]
fn spot_light_inside_and_outside_its_cone() {
    // The spot at height 2 points down; the camera sees a disk of radius ≈ 0.009 around the origin, well
    // inside a 20° cone: E = I / d² there.
    let film = plane_under(
        "[[lights]]\ntype = \"spot\"\nposition = [0, 2, 0]\ndirection = [0, -1, 0]\nintensity = 8\ninner_angle = 20\nouter_angle = 25\n",
        1,
    );
    let centre = film.pixel(4, 4).x;
    let expected = 0.8 / std::f32::consts::PI * 8.0 / 4.0;
    assert!((centre - expected).abs() < 2e-3 * expected, "{centre} vs {expected}");
    // Aimed away (along +x), the plane under the camera gets nothing.
    let film =
        plane_under("[[lights]]\ntype = \"spot\"\nposition = [0, 2, 0]\ndirection = [1, 0, 0]\nintensity = 8\n", 1);
    assert_eq!(film.pixel(4, 4).x, 0.0);
}

#[test]
fn quad_area_light_matches_the_rectangle_form_factor() {
    // A 2 × 2 light facing down at height 1 above the plane's centre: E = 2 L (…) (see light/quad.rs),
    // here with L = 1: E = 2 (2 · (1/√2) atan(1/√2)) = 4/√2 · atan(1/√2) = 1.7408.
    let light = "[[lights]]\ntype = \"quad\"\ncorner = [-1, 1, -1]\nedge_u = [2, 0, 0]\nedge_v = [0, 0, 2]\nradiance = 1\nsamples = 16\n";
    let film = plane_under(light, 64);
    let e = 4.0 / 2f64.sqrt() * (1.0 / 2f64.sqrt()).atan();
    let expected = 0.8 / std::f64::consts::PI * e;
    // The camera sees a disk of radius 0.009 around the centre, where E is within 10⁻⁴ of its value
    // there. The mean of 81 pixels × 64 samples × 16 light samples has a standard error of about
    // 0.2 %; allow 1 %.
    let pixels = film.linear_pixels();
    let mean = pixels.iter().map(|p| f64::from(p.x)).sum::<f64>() / pixels.len() as f64;
    assert!((mean - expected).abs() < 0.01 * expected, "{mean} vs {expected}");
}

#[test]
fn an_area_light_is_visible_to_the_camera_from_the_front_only() {
    let text = "[render]\nwidth = 4\nheight = 4\nspp = 1\n[camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, 1]\nfov_y = 10\n\
        [[lights]]\ntype = \"quad\"\ncorner = [-1, -1, 3]\nedge_u = [0, 2, 0]\nedge_v = [2, 0, 0]\nradiance = [4, 2, 1]\n";
    let s = scene(text, Overrides::default());
    let mut film = Film::new(4, 4);
    render(&s.0, &s.1, &mut film, &|_| {}, &AtomicBool::new(false));
    // edge_u × edge_v = (0, 2, 0) × (2, 0, 0) = (0, 0, −4): it faces the camera.
    assert_eq!(film.pixel(1, 2), glam::Vec3::new(4.0, 2.0, 1.0));
    let flipped = text.replace("edge_u = [0, 2, 0]\nedge_v = [2, 0, 0]", "edge_u = [2, 0, 0]\nedge_v = [0, 2, 0]");
    let s = scene(&flipped, Overrides::default());
    let mut film = Film::new(4, 4);
    render(&s.0, &s.1, &mut film, &|_| {}, &AtomicBool::new(false));
    assert_eq!(film.pixel(1, 2), glam::Vec3::ZERO);
}
