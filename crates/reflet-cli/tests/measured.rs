//! Measured materials in the laboratory and the fit, through the real binary: `-m 'type = "measured"'`
//! with MERL files written by the library's tests' independent writer, `brdf slice`, `brdf fit` and
//! `render --stats`.

mod common;

use common::{f, json, ok, reflet, temp_dir};
#[path = "../../reflet/tests/support/merl.rs"]
mod merl;

use serde_json::Value;
use std::f64::consts::PI;
use std::path::Path;

const RHO: [f64; 3] = [0.8, 0.5, 0.2];

/// A Lambert table, f = ρ/π everywhere above the surface.
fn lambert_file(dir: &Path) -> &'static str {
    std::fs::write(dir.join("lambert.binary"), merl::merl_bytes(|_, _| RHO.map(|r| r / PI))).unwrap();
    r#"type = "measured", file = "lambert.binary""#
}

#[test]
fn lab_commands_accept_measured_materials() {
    let dir = temp_dir("lab");
    let m = lambert_file(&dir);
    let v = json(&reflet(&["brdf", "plot", "-m", m, "--theta-i", "30", "--steps", "18", "--json"], &dir));
    let curve = &v["materials"][0];
    assert_eq!(curve["model"], "measured");
    for (i, t) in v["theta_o_deg"].as_array().unwrap().iter().map(f).enumerate() {
        if t.abs() < 80.0 {
            assert!((f(&curve["f"][i][0]) - RHO[0] / PI).abs() < 1e-5, "θo = {t}: {}", curve["f"][i]);
        }
    }
    let v = json(&reflet(&["brdf", "albedo", "-m", m, "--samples", "20000", "--step", "30", "--json"], &dir));
    let a = &v["materials"][0]["albedo"][0]["mean"];
    assert!((f(&a[1]) - RHO[1]).abs() < 0.01, "{a}");
    let v = json(&reflet(&["brdf", "check", "-m", m, "--samples", "20000", "--json"], &dir));
    assert_eq!(v["passed"], true, "{v}");
    ok(&reflet(&["brdf", "sphere", "-m", m, "--size", "32", "--spp", "1", "-o", "s.png"], &dir));
    assert!(dir.join("s.png").is_file());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn slices_of_a_model_and_of_its_table_agree() {
    let dir = temp_dir("slice");
    let m = lambert_file(&dir);
    let lambert = r#"type = "lambert", reflectance = [0.8, 0.5, 0.2]"#;
    let v =
        json(&reflet(&["brdf", "slice", "-m", lambert, "-m", m, "--resolution", "12", "--phi-d", "0", "--json"], &dir));
    let (a, b) = (v["materials"][0]["f"].as_array().unwrap(), v["materials"][1]["f"].as_array().unwrap());
    assert_eq!((a.len(), v["theta_h_deg"].as_array().unwrap().len()), (144, 12));
    for (x, y) in a.iter().zip(b) {
        match (x.is_null(), y.is_null()) {
            (true, true) => {}
            (false, false) => assert!((f(&x[2]) - f(&y[2])).abs() < 1e-5, "{x} vs {y}"),
            _ => panic!("the horizon differs: {x} vs {y}"),
        }
    }
    assert!(a.iter().any(Value::is_null), "φd = 0 puts wi below the surface where θh + θd > 90°");
    ok(&reflet(&["brdf", "slice", "-m", lambert, "-m", m, "-o", "slice.png"], &dir));
    let img = image::open(dir.join("slice.png")).unwrap();
    assert_eq!((img.width(), img.height()), (56 + 2 * 300 + 24 + 90, 56 + 300 + 56));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn fit_prints_a_material_that_reads_back_and_writes_its_plots() {
    let dir = temp_dir("fit");
    let target = r#"type = "conductor", base_color = [0.9, 0.6, 0.4], roughness = 0.4"#;
    let v = json(&reflet(
        &[
            "brdf",
            "fit",
            "--target",
            target,
            "--model",
            "conductor",
            "--fix",
            "specular_color=[1, 1, 1]",
            "--grid",
            "16,12,12",
            "--json",
            "--no-plots",
        ],
        &dir,
    ));
    assert_eq!(v["converged"], true, "{v}");
    let r = v["parameters"].as_array().unwrap().iter().find(|p| p["name"] == "roughness").unwrap();
    assert!((f(&r["value"][0]) - 0.4).abs() < 0.008, "{r}");
    let line = v["fitted"].as_str().unwrap();
    // The TOML line is a material the laboratory reads.
    ok(&reflet(&["brdf", "plot", "-m", line, "--json"], &dir));
    // The text report and the three overlays.
    let text = ok(&reflet(
        &["brdf", "fit", "--target", target, "--model", "conductor", "--grid", "12,8,8", "-o", "gold"],
        &dir,
    ));
    assert!(text.starts_with("fitted conductor to conductor"), "{text}");
    assert!(text.contains("albedo at θo = 75°"), "{text}");
    for k in ["lobes", "spheres", "slices"] {
        assert!(dir.join(format!("gold-{k}.png")).is_file(), "{k}: {text}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_fit_that_does_not_converge_says_so_and_fails() {
    let dir = temp_dir("fit-fail");
    let out = reflet(
        &[
            "brdf",
            "fit",
            "--target",
            r#"type = "plastic", shininess = 200"#,
            "--model",
            "rough-plastic",
            "--max-evaluations",
            "3",
            "--grid",
            "8,8,8",
            "--no-plots",
        ],
        &dir,
    );
    assert_eq!(out.status.code(), Some(1));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stdout.starts_with("FIT FAILED") && stdout.contains("type = \"rough-plastic\""), "{stdout}");
    assert!(stderr.contains("did not converge: stopped after 3 evaluations"), "{stderr}");
    let bad = reflet(&["brdf", "fit", "--target", "absent.binary", "--model", "conductor"], &dir);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("absent.binary: the file does not exist"));
    let bad = reflet(&["brdf", "fit", "--target", r#"type = "lambert""#, "--model", "mirror"], &dir);
    assert!(String::from_utf8_lossy(&bad.stderr).contains("no parameters to fit"), "{bad:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn render_stats_report_measured_materials() {
    let dir = temp_dir("stats");
    lambert_file(&dir);
    let scene = "[render]\nwidth = 8\nheight = 8\nspp = 1\n[camera]\nposition = [0, 0, -3]\nlook_at = [0, 0, 0]\n\
                 [materials.m]\ntype = \"measured\"\nfile = \"lambert.binary\"\n\
                 [[objects]]\nshape = { type = \"sphere\", center = [0, 0, 0], radius = 1 }\nmaterial = \"m\"\n\
                 [[lights]]\ntype = \"point\"\nposition = [0, 3, -3]\nintensity = 10\n";
    std::fs::write(dir.join("s.toml"), scene).unwrap();
    let out = ok(&reflet(&["render", "s.toml", "-o", "s.png", "--stats", "--quiet"], &dir));
    let line = out
        .lines()
        .find(|l| l.starts_with("stats: measured material `m` (lambert.binary)"))
        .unwrap_or_else(|| panic!("{out}"));
    assert!(line.contains("MiB") && line.contains("built in"), "{line}");
    std::fs::remove_dir_all(&dir).unwrap();
}
