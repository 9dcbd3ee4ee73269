//! Measured materials end to end: MERL files written by an independent writer (tests/support/merl.rs)
//! from analytic models, read through scene files, compared with their models, refused when damaged,
//! and rendered.

mod support;

use glam::Vec3;
use reflet::Film;
use reflet::bsdf::Bsdf;
use reflet::render::render;
use reflet::scene::{Overrides, SceneFormat, load_file, load_str, load_str_in};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use support::merl::merl_bytes;

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("reflet-measured-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// An analytic material built by the scene parser.
fn analytic(body: &str) -> Bsdf {
    reflet::scene::load::inline_material("m", body).unwrap().1
}

/// Writes the MERL file of `model` at `path`.
fn write_merl(path: &Path, model: &Bsdf) {
    let f = |wo: [f64; 3], wi: [f64; 3]| {
        let v = |a: [f64; 3]| Vec3::new(a[0] as f32, a[1] as f32, a[2] as f32).normalize();
        let c = model.eval(v(wo), v(wi));
        [c.x as f64, c.y as f64, c.z as f64]
    };
    std::fs::write(path, merl_bytes(f)).unwrap();
}

fn scene_with(material: &str) -> String {
    format!(
        "[camera]\nposition = [0, 0, -3]\nlook_at = [0, 0, 0]\n[materials.m]\n{material}\n\
         [[objects]]\nshape = {{ type = \"sphere\", center = [0, 0, 0], radius = 1 }}\nmaterial = \"m\"\n\
         [[lights]]\ntype = \"point\"\nposition = [0, 3, -3]\nintensity = 10\n"
    )
}

/// The reader, through a scene file, gives the model's values within the interpolation error that
/// docs/measured.md states: 1e-5 of the peak for a diffuse model, 2 % of the lobe's peak for GGX r = 0.5.
#[test]
fn a_merl_file_in_a_scene_reproduces_its_model() {
    let dir = temp_dir("roundtrip");
    for (name, body, tolerance) in [
        ("lambert", r#"type = "lambert", reflectance = [0.8, 0.5, 0.2]"#, 1e-5f32),
        ("gold", r#"type = "conductor", metal = "gold", roughness = 0.5"#, 0.02),
    ] {
        let model = analytic(body);
        write_merl(&dir.join(format!("{name}.binary")), &model);
        let text = scene_with(&format!("type = \"measured\"\nfile = \"{name}.binary\""));
        let (scene, _) = load_str_in("t.toml", &text, SceneFormat::Toml, &Overrides::default(), &dir).unwrap();
        let Bsdf::Measured(m) = &scene.materials[0].bsdf else { panic!("not measured: {:?}", scene.materials[0].bsdf) };
        assert_eq!(m.name(), format!("{name}.binary"));
        let mut worst = 0.0f32;
        for (to, po, ti, pi) in [
            (10.0f32, 0.0f32, 20.0f32, 180.0f32),
            (45.0, 30.0, 45.0, 210.0),
            (60.0, 0.0, 30.0, 90.0),
            (5.0, 0.0, 70.0, 300.0),
            (75.0, 10.0, 70.0, 185.0),
        ] {
            let d = |t: f32, p: f32| {
                Vec3::new(
                    t.to_radians().sin() * p.to_radians().cos(),
                    t.to_radians().sin() * p.to_radians().sin(),
                    t.to_radians().cos(),
                )
            };
            let (wo, wi) = (d(to, po), d(ti, pi));
            let peak = model.eval(wo, Vec3::new(-wo.x, -wo.y, wo.z)).max_element();
            worst = worst.max((m.eval(wo, wi) - model.eval(wo, wi)).abs().max_element() / peak);
        }
        assert!(worst < tolerance, "{name}: {worst} of the peak");
    }
}

/// Damaged files are refused with the scene file's line and column, the file and what is wrong.
#[test]
fn damaged_files_are_refused_with_the_reason() {
    let dir = temp_dir("damaged");
    let good = merl_bytes(|_, _| [0.1, 0.1, 0.1]);
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("truncated", good[..good.len() - 1000].to_vec(), "34991012 bytes, where a MERL file has exactly 34992012"),
        (
            "dims",
            {
                let mut b = good.clone();
                b[4..8].copy_from_slice(&45i32.to_le_bytes());
                b
            },
            "dimensions [90, 45, 180]",
        ),
        (
            "nan",
            {
                let mut b = good.clone();
                let at = 12 + 8 * 777;
                b[at..at + 8].copy_from_slice(&f64::NAN.to_le_bytes());
                b
            },
            "byte 6228: the red value of entry (θh 0, θd 4, φd 57)",
        ),
    ];
    for (name, bytes, expect) in cases {
        std::fs::write(dir.join(format!("{name}.binary")), bytes).unwrap();
        let scene = dir.join(format!("{name}.toml"));
        std::fs::write(&scene, scene_with(&format!("type = \"measured\"\nfile = \"{name}.binary\""))).unwrap();
        let e = load_file(&scene, &Overrides::default()).unwrap_err().to_string();
        assert!(e.contains(expect) && e.contains(&format!("{name}.binary")), "{name}: {e}");
        assert!(e.contains(".toml:6:8: materials.m.file: "), "{name}: the error points at the `file` value: {e}");
    }
    let e = load_str_in(
        "t.toml",
        &scene_with("type = \"measured\"\nfile = \"absent.binary\""),
        SceneFormat::Toml,
        &Overrides::default(),
        &dir,
    )
    .unwrap_err();
    assert!(e.to_string().contains("absent.binary: the file does not exist"), "{e}");
    let e =
        load_str("t.toml", &scene_with("type = \"measured\""), SceneFormat::Toml, &Overrides::default()).unwrap_err();
    assert!(e.to_string().contains("missing field `file`"), "{e}");
}

/// A measured white EON (energy-preserving, tabulated) in a white furnace nearly vanishes: the path
/// tracer's sampling of the table and its weights are right, the table loses at most its
/// interpolation's error.
#[test]
fn a_measured_white_material_nearly_vanishes_in_the_furnace() {
    let dir = temp_dir("furnace");
    write_merl(
        &dir.join("eon.binary"),
        &analytic(r#"type = "oren-nayar", model = "eon", reflectance = 1, roughness = 1"#),
    );
    let text = r#"
[render]
width = 10
height = 10
spp = 1024
integrator = { type = "path", max_depth = 64, rr_depth = 64 }
[camera]
position = [0, 0, -3]
look_at = [0, 0, 0]
fov_y = 30
[materials.m]
type = "measured"
file = "eon.binary"
[[objects]]
shape = { type = "sphere", center = [0, 0, 0], radius = 1 }
material = "m"
[[lights]]
type = "environment"
radiance = 1
"#;
    let (scene, settings) = load_str_in("f.toml", text, SceneFormat::Toml, &Overrides::default(), &dir).unwrap();
    let mut film = Film::new(settings.width, settings.height);
    render(&scene, &settings, &mut film, &|_| {}, &AtomicBool::new(false));
    let pixels = film.linear_pixels();
    let mean = pixels.iter().map(|p| f64::from(p.x + p.y + p.z) / 3.0).sum::<f64>() / pixels.len() as f64;
    assert!((mean - 1.0).abs() < 0.01, "the mean is {mean}");
}
