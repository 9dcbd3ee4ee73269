//! `reflet brdf` through the real binary: each subcommand's numbers against closed forms (a Lambert
//! surface: f = ρ/π, albedo = ρ exactly, radiance ρ/π · E · cos θi), its images (valid PNG and SVG of
//! the asked size, with text drawn), materials from a scene file, and refusals of bad input.

mod common;

use common::{f, json, ok, reflet, repo_root, temp_dir};
use serde_json::Value;
use std::f64::consts::PI;
use std::path::Path;

const LAMBERT: &str = r#"type = "lambert", reflectance = [0.8, 0.5, 0.2]"#;
const RHO: [f64; 3] = [0.8, 0.5, 0.2];

#[test]
fn plot_json_of_a_lambert_lobe_is_rho_over_pi() {
    let dir = temp_dir("plot-json");
    let v = json(&reflet(&["brdf", "plot", "-m", LAMBERT, "--theta-i", "30", "--steps", "36", "--json"], &dir));
    assert_eq!(f(&v["theta_i_deg"]), 30.0);
    let theta: Vec<f64> = v["theta_o_deg"].as_array().unwrap().iter().map(f).collect();
    assert_eq!((theta.len(), theta[0], theta[36]), (37, -90.0, 90.0));
    let m = &v["materials"][0];
    assert_eq!(m["model"], "lambert");
    assert_eq!(m["label"], "lambert (reflectance=[0.8, 0.5, 0.2])");
    for (i, &t) in theta.iter().enumerate().filter(|(_, t)| t.abs() < 89.0) {
        for c in 0..3 {
            let expect = RHO[c] / PI;
            assert!((f(&m["f"][i][c]) - expect).abs() < 1e-6, "f at θo = {t}");
            assert!((f(&m["f_cos"][i][c]) - expect * t.to_radians().cos()).abs() < 1e-6, "f·cos at θo = {t}");
        }
    }
    // Nothing but the JSON on stdout, and no image written.
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn albedo_json_of_lambert_is_rho_exactly_and_its_furnace_is_one() {
    let dir = temp_dir("albedo-json");
    let out = reflet(&["brdf", "albedo", "-m", LAMBERT, "--samples", "2000", "--step", "30", "--json"], &dir);
    let v = json(&out);
    let theta: Vec<f64> = v["theta_o_deg"].as_array().unwrap().iter().map(f).collect();
    assert_eq!(theta, [0.0, 30.0, 60.0, 89.5]);
    let m = &v["materials"][0];
    assert_eq!(m["energy"], "preserving");
    for i in 0..theta.len() {
        for c in 0..3 {
            assert!((f(&m["albedo"][i]["mean"][c]) - RHO[c]).abs() < 1e-6, "{}", m["albedo"][i]);
            assert!(f(&m["albedo"][i]["std_error"][c]) < 1e-6);
            assert!((f(&m["furnace"][i]["mean"][c]) - 1.0).abs() < 1e-6, "{}", m["furnace"][i]);
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The lit Lambert sphere: each pixel of the centre row is ρ/π · E · max(0, n·l) (the pixel's mean
/// over its footprint, so within a small tolerance).
#[test]
fn sphere_json_of_lambert_follows_the_cosine_law() {
    let dir = temp_dir("sphere-json");
    for (theta, phi) in [(0.0f64, 0.0f64), (60.0, 0.0), (60.0, 180.0)] {
        let (t, p) = (theta.to_string(), phi.to_string());
        let args = ["brdf", "sphere", "-m", LAMBERT, "--light-theta", &t, "--light-phi", &p, "--size", "64"];
        let v = json(&reflet(&[&args[..], &["--spp", "4", "--irradiance", "2", "--json"]].concat(), &dir));
        let l = [theta.to_radians().sin() * phi.to_radians().cos(), 0.0, theta.to_radians().cos()];
        let profile = v["materials"][0]["profile"].as_array().unwrap();
        assert!(profile.len() > 50, "{} pixels", profile.len());
        for q in profile {
            let n: Vec<f64> = (0..3).map(|k| f(&q["normal"][k])).collect();
            let cos_i = (n[0] * l[0] + n[2] * l[2]).max(0.0);
            for c in 0..3 {
                let expect = RHO[c] / PI * 2.0 * cos_i;
                let got = f(&q["radiance"][c]);
                assert!((got - expect).abs() < 0.01 * RHO[c] + 0.02 * expect, "θ = {theta}: {q} vs {expect}");
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn check_json_passes_for_lambert_and_its_white_twin() {
    let dir = temp_dir("check-json");
    let v = json(&reflet(&["brdf", "check", "-m", LAMBERT, "--samples", "5000", "--json"], &dir));
    assert_eq!(v["passed"], true);
    assert_eq!(f(&v["fail"]), 0.0);
    let results = v["results"].as_array().unwrap();
    let cases: std::collections::BTreeSet<&str> = results.iter().map(|r| r["case"].as_str().unwrap()).collect();
    assert_eq!(cases.len(), 2, "{cases:?}");
    assert!(cases.iter().any(|c| c.ends_with("[white]")));
    for check in ["chi2", "sample", "pdf-covers-f", "reciprocity", "albedo", "finite"] {
        assert!(results.iter().any(|r| r["check"] == check && r["verdict"] == "pass"), "no passing {check}");
    }
    // The table, for a person: one line per case and check, and the counts.
    let table = ok(&reflet(&["brdf", "check", "-m", LAMBERT, "--samples", "5000"], &dir));
    assert!(table.lines().any(|l| l.contains("reciprocity") && l.contains("pass")), "{table}");
    assert!(table.trim_end().ends_with("0 fail, 0 reported (properties the model does not claim)"), "{table}");
    // The seed's classic Phong is reported, not failed: exit 0.
    let phong = ok(&reflet(
        &["brdf", "check", "-m", r#"type = "plastic", specular_form = "classic""#, "--samples", "5000"],
        &dir,
    ));
    assert!(phong.lines().any(|l| l.contains("reciprocity") && l.contains("reported")), "{phong}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A PNG of the asked size with dark (text) pixels in its title band.
fn assert_png_with_text(path: &Path, size: (u32, u32), title_rows: u32) {
    let img = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgb8();
    assert_eq!(img.dimensions(), size, "{}", path.display());
    let dark = (0..title_rows)
        .flat_map(|y| (0..img.width()).map(move |x| (x, y)))
        .filter(|&(x, y)| img.get_pixel(x, y).0.iter().all(|&c| c < 100))
        .count();
    assert!(dark > 50, "{}: no text in the top {title_rows} rows", path.display());
}

#[test]
fn plots_are_png_and_svg_of_the_asked_size() {
    let dir = temp_dir("plots");
    let two = ["-m", LAMBERT, "-m", r#"type = "conductor", metal = "gold", roughness = 0.3"#, "--label", "matte"];
    let out = reflet(&[&["brdf", "plot"], &two[..], &["--log", "-o", "lobe.png"]].concat(), &dir);
    assert!(ok(&out).starts_with("lobe.png: the lobe of matte, conductor (metal=gold, roughness=0.3) at θi = 45°"));
    assert_png_with_text(&dir.join("lobe.png"), (900, 560), 35);
    ok(&reflet(
        &[&["brdf", "plot"], &two[..], &["-o", "lobe.svg", "--width", "600", "--height", "400"]].concat(),
        &dir,
    ));
    let svg = std::fs::read_to_string(dir.join("lobe.svg")).unwrap();
    assert!(svg.starts_with("<svg width=\"600\" height=\"400\""), "{}", &svg[..80]);
    assert!(svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains("matte") && svg.contains("f·cos θo (sr⁻¹)") && svg.contains("<polyline"));

    ok(&reflet(
        &[&["brdf", "albedo"], &two[..], &["--samples", "2000", "--step", "15", "-o", "albedo.png"]].concat(),
        &dir,
    ));
    assert_png_with_text(&dir.join("albedo.png"), (900, 560), 35);
    ok(&reflet(
        &[&["brdf", "albedo"], &two[..], &["--samples", "2000", "--step", "15", "-o", "albedo.svg"]].concat(),
        &dir,
    ));
    let svg = std::fs::read_to_string(dir.join("albedo.svg")).unwrap();
    assert!(svg.contains("furnace") && svg.contains("θo, viewer&apos;s angle from the normal (°)"));

    let out = reflet(&[&["brdf", "sphere"], &two[..], &["--size", "48", "--spp", "2", "-o", "s.png"]].concat(), &dir);
    assert!(ok(&out).starts_with("s.png: matte, conductor"));
    let img = image::open(dir.join("s.png")).unwrap().to_rgb8();
    // The strip under the spheres: 44 px, and 15 more per line when the caption wraps at this width.
    let (w, h) = img.dimensions();
    assert!(w == 96 && h >= 48 + 44 && (h - 48 - 44) % 15 == 0, "{w}×{h}");
    ok(&reflet(&[&["brdf", "sphere"], &two[..], &["--size", "48", "--spp", "2", "-o", "s.exr"]].concat(), &dir));
    let exr = image::open(dir.join("s.exr")).unwrap().to_rgb32f();
    assert_eq!(exr.dimensions(), (96, 48));
    // No temporary files left behind.
    let mut names: Vec<String> =
        std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    assert_eq!(names, ["albedo.png", "albedo.svg", "lobe.png", "lobe.svg", "s.exr", "s.png"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn csv_goes_to_a_file_or_stdout() {
    let dir = temp_dir("csv");
    let out = ok(&reflet(&["brdf", "plot", "-m", LAMBERT, "--steps", "4", "--csv", "lobe.csv"], &dir));
    assert!(out.is_empty(), "{out}");
    let csv = std::fs::read_to_string(dir.join("lobe.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "label,theta_i_deg,theta_o_deg,f_r,f_g,f_b,f_cos_r,f_cos_g,f_cos_b");
    assert_eq!(lines.len(), 6);
    assert!(lines[3].starts_with("\"lambert (reflectance=[0.8, 0.5, 0.2])\",45,0,0.2546"), "{}", lines[3]);
    let stdout = ok(&reflet(&["brdf", "albedo", "-m", LAMBERT, "--samples", "100", "--step", "45", "--csv"], &dir));
    assert!(stdout.starts_with("label,theta_o_deg,albedo_r"));
    assert_eq!(stdout.lines().count(), 1 + 3);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn materials_by_name_from_a_scene_file() {
    let root = repo_root();
    let scene = "scenes/seed/fig4c-cook-torrance-metal1.toml";
    let v = json(&reflet(&["brdf", "plot", "--scene", scene, "--name", "sphere", "--steps", "2", "--json"], &root));
    let m = v["materials"].as_array().unwrap();
    assert_eq!(m.len(), 1);
    assert_eq!((m[0]["label"].as_str(), m[0]["model"].as_str()), (Some("sphere"), Some("cook-torrance")));
    // Without --name: every material of the scene, in name order, after the inline ones.
    let v = json(&reflet(&["brdf", "plot", "-m", LAMBERT, "--scene", scene, "--steps", "2", "--json"], &root));
    let labels: Vec<&str> = v["materials"].as_array().unwrap().iter().map(|m| m["label"].as_str().unwrap()).collect();
    assert_eq!(labels, ["lambert (reflectance=[0.8, 0.5, 0.2])", "red", "sphere"]);

    let out = reflet(&["brdf", "plot", "--scene", scene, "--name", "shpere", "--json"], &root);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr.contains("no material `shpere`") && stderr.contains("did you mean `sphere`?"), "{stderr}");
    // A broken scene is refused with the scene loader's located message.
    let out = reflet(&["brdf", "check", "--scene", "tests/bad/negative-radius.toml"], &root);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).starts_with("error: tests/bad/negative-radius.toml:"));
    // Textured materials vary over a surface: the laboratory, which studies one BSDF, refuses them,
    // from a scene as inline.
    let out = reflet(&["brdf", "albedo", "--scene", "scenes/checker.toml", "--name", "floor"], &root);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("material `floor` has textures"), "{out:?}");
    let out = reflet(&["brdf", "albedo", "-m", r#"type = "lambert", reflectance = "wood.png""#], &root);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("a texture is not accepted here"), "{out:?}");
}

/// Bad inline materials and bad arguments: exit 2, one line that points into the string, nothing written.
#[test]
fn bad_input_is_refused_with_a_located_line() {
    let dir = temp_dir("bad");
    for (args, expect) in [
        (
            vec!["brdf", "plot", "-m", r#"type = "cook-torrance", roughness = 1.5"#],
            "error: --material:1:37: roughness: 1.5 is not in [0, 1] (help: roughness σ lies in [0, 1]",
        ),
        (vec!["brdf", "albedo", "-m", r#"type = "lamber""#], "error: --material:1:8: unknown variant `lamber`"),
        (
            vec!["brdf", "sphere", "-m", "type = \"lambert\"", "-m", r#"type = "lambert", colour = 1"#],
            "error: --material #2:1:19: unknown field `colour`",
        ),
        (vec!["brdf", "check", "-m", r#"type = "conductor", metal = "gild""#], "did you mean `gold`?"),
        (vec!["brdf", "plot", "-m", "type = ", "-o", "x.png"], "error: --material:1:"),
        (vec!["brdf", "plot"], "no material given"),
        (vec!["brdf", "plot", "-m", LAMBERT, "-o", "lobe.jpg"], "unknown image format; use .png or .svg"),
        (vec!["brdf", "sphere", "-m", LAMBERT, "-o", "missing/s.png"], "does not exist"),
        (vec!["brdf", "plot", "-m", LAMBERT, "--theta-i", "95"], "--theta-i 95: the angle must lie in"),
        (vec!["brdf", "plot", "-m", LAMBERT, "--label", "a", "--label", "b"], "2 labels for 1 materials"),
        (vec!["brdf", "plot", "-m", LAMBERT, "--json", "--csv"], "cannot be used with"),
    ] {
        let out = reflet(&args, &dir);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(expect), "{args:?}: {stderr}");
        if !expect.contains("cannot be used") {
            assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
        }
        assert!(!stderr.contains("panicked"));
    }
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0, "something was written");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn check_passes_mirror_and_glass_with_delta_and_transmission_aware_verdicts() {
    let dir = temp_dir("check-delta");
    for material in [r#"type = "mirror""#, r#"type = "glass", ior = 1.5"#, r#"type = "glass", ior = 1.33"#] {
        let v = json(&reflet(&["brdf", "check", "-m", material, "--samples", "5000", "--json"], &dir));
        assert_eq!(v["passed"], true, "{material}: {v}");
        let results = v["results"].as_array().unwrap();
        // Every check ran and passed: χ² over the delta directions, the energy (transmitted radiance × η²).
        for check in ["chi2", "sample", "pdf-covers-f", "reciprocity", "albedo", "finite"] {
            assert!(
                results.iter().filter(|r| r["check"] == check).all(|r| r["verdict"] == "pass"),
                "{material} {check}"
            );
        }
        if material.contains("glass") {
            // From inside too, and the radiance throughput at normal incidence is F + (1 − F)/η²: for
            // η = 1.5, F = 0.04, so 0.04 + 0.96/2.25 = 0.4667 (the energy, 1, is what is judged).
            assert!(results.iter().any(|r| r["theta_o"].as_f64().is_some_and(|t| t > 90.0)), "{material}");
            if material.contains("1.5") {
                let normal = results.iter().find(|r| r["check"] == "albedo" && r["theta_o"] == 0.0).unwrap();
                let detail = normal["detail"].as_str().unwrap();
                let t: f64 =
                    detail.split("radiance throughput [").nth(1).unwrap().split(',').next().unwrap().parse().unwrap();
                assert!((t - 0.46667).abs() < 2e-3, "{detail}");
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn check_verdicts_do_not_depend_on_how_the_material_is_spelt() {
    // The default ior written out, a label, the keys reordered: the same model, the same random numbers.
    let dir = temp_dir("check-spelling");
    let numbers = |args: &[&str]| -> Vec<(String, f64)> {
        let v = json(&reflet(&[&["brdf", "check", "--samples", "5000", "--json"], args].concat(), &dir));
        v["results"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| (r["check"].as_str().unwrap().to_owned(), f(&r["value"])))
            .collect()
    };
    let plain = numbers(&["-m", r#"type = "glass""#]);
    assert_eq!(plain, numbers(&["-m", r#"type = "glass", ior = 1.5"#, "--label", "my glass"]));
    let gold = numbers(&["-m", r#"type = "conductor", metal = "gold", roughness = 0.3"#]);
    assert_eq!(gold, numbers(&["-m", r#"roughness = 0.3, metal = "gold", type = "conductor""#, "--label", "au"]));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn check_and_albedo_make_the_same_energy_claim() {
    // The anisotropic compensated conductor claims nothing (its compensation reads isotropic tables):
    // both commands report it; an isotropic compensated one claims ±0.1 % and both pass it.
    let dir = temp_dir("claims");
    let aniso = r#"type = "conductor", metal = "gold", roughness_u = 0.2, roughness_v = 0.7"#;
    let check = ok(&reflet(&["brdf", "check", "-m", aniso, "--samples", "5000"], &dir));
    assert!(check.lines().any(|l| l.contains("[white]") && l.contains("albedo") && l.contains("reported")), "{check}");
    let albedo = ok(&reflet(&["brdf", "albedo", "-m", aniso, "--samples", "5000", "--step", "30", "--json"], &dir));
    let v: Value = serde_json::from_str(&albedo).unwrap();
    assert_eq!(v["materials"][0]["furnace_verdict"], "reported");
    let iso = r#"type = "conductor", metal = "gold", roughness = 0.5"#;
    let check = ok(&reflet(&["brdf", "check", "-m", iso, "--samples", "20000"], &dir));
    assert!(check.lines().any(|l| l.contains("[white]") && l.contains("albedo") && l.contains("pass")), "{check}");
    let albedo = ok(&reflet(&["brdf", "albedo", "-m", iso, "--samples", "20000", "--step", "15", "--json"], &dir));
    let v: Value = serde_json::from_str(&albedo).unwrap();
    assert_eq!(v["materials"][0]["claim"], "energy-preserving within ±0.1 % (claimed)");
    assert_eq!(v["materials"][0]["furnace_verdict"], "pass");
    std::fs::remove_dir_all(&dir).unwrap();
}
