//! `reflet render --denoise`: Intel Open Image Denoise, guided by the albedo and normal AOVs, on a noisy
//! render of the Cornell box holding a glass sphere (caustics and fireflies at 8 spp) must come at least
//! three times closer to a 1024-spp reference than the raw render does (RMSE over every pixel and
//! channel), writing both images. These tests need a build with the `denoise` feature (tests/all.sh
//! makes one: tests/oidn.sh fetches OIDN); without it they say so and check that `--denoise` is refused
//! with the way to get it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

fn reflet(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_reflet")).args(args).current_dir(cwd).output().unwrap()
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("reflet-denoise-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The Cornell box with its gold sphere made of glass, at 64 × 64.
fn glass_box(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(repo_root().join("scenes/cornell.toml")).unwrap();
    let text = text
        .replace("width = 400", "width = 64")
        .replace("height = 400", "height = 64")
        .replace("material = \"gold\"", "material = \"glass\"")
        + "\n[materials.glass]\ntype = \"glass\"\nior = 1.5\n";
    let path = dir.join("glass-box.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn exr(path: &Path) -> Vec<f32> {
    image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgb32f().into_raw()
}

/// RMSE of what a display shows, values clamped to [0, 1]: the light's own pixels and the caustic's
/// rare, unbounded paths (which a 1024-spp reference has not converged either) would otherwise decide it.
fn rmse(a: &[f32], b: &[f32]) -> f64 {
    assert_eq!(a.len(), b.len());
    let d = |x: f32, y: f32| f64::from(x.clamp(0.0, 1.0) - y.clamp(0.0, 1.0)).powi(2);
    (a.iter().zip(b).map(|(&x, &y)| d(x, y)).sum::<f64>() / a.len() as f64).sqrt()
}

#[test]
fn denoising_brings_a_noisy_glass_box_three_times_closer_to_the_reference() {
    if !cfg!(feature = "denoise") {
        eprintln!(
            "skipped: this build has no Open Image Denoise (the `denoise` feature); bash tests/all.sh fetches it"
        );
        return;
    }
    let dir = temp_dir("rmse");
    let scene = glass_box(&dir);
    let scene = scene.to_str().unwrap();
    let out = reflet(&["render", scene, "--spp", "1024", "-o", "reference.exr", "--quiet"], &dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let out = reflet(&["render", scene, "--spp", "8", "--seed", "3", "-o", "noisy.exr", "--denoise"], &dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("denoised: noisy.denoised.exr (Open Image Denoise, "), "{stdout}");
    // The guides were rendered but not asked for: not written.
    assert!(!dir.join("noisy.albedo.exr").exists() && !dir.join("noisy.normal.exr").exists());
    let reference = exr(&dir.join("reference.exr"));
    let (raw, clean) =
        (rmse(&exr(&dir.join("noisy.exr")), &reference), rmse(&exr(&dir.join("noisy.denoised.exr")), &reference));
    eprintln!("RMSE against 1024 spp: raw {raw:.4}, denoised {clean:.4}, ratio {:.2}", raw / clean);
    assert!(raw >= 3.0 * clean, "raw RMSE {raw} vs denoised {clean}: only {:.2}× better", raw / clean);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_scene_file_can_ask_for_denoising_and_png_output_is_denoised_too() {
    let dir = temp_dir("scene");
    let text = std::fs::read_to_string(glass_box(&dir)).unwrap().replace("[render]\n", "[render]\ndenoise = true\n");
    std::fs::write(dir.join("asks.toml"), text).unwrap();
    let out = reflet(&["render", "asks.toml", "--spp", "2", "-o", "asks.png", "--aov", "albedo"], &dir);
    if !cfg!(feature = "denoise") {
        // A build without OIDN refuses before rendering, says how to get it, and writes nothing.
        assert_eq!(out.status.code(), Some(2));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.contains("built without Intel Open Image Denoise") && stderr.contains("tests/oidn.sh"),
            "{stderr}"
        );
        assert!(!dir.join("asks.png").exists());
        eprintln!("skipped the denoised output: this build has no Open Image Denoise");
    } else {
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let raw = image::open(dir.join("asks.png")).unwrap().to_rgb8();
        let clean = image::open(dir.join("asks.denoised.png")).unwrap().to_rgb8();
        assert_eq!(raw.dimensions(), clean.dimensions());
        assert_ne!(raw.as_raw(), clean.as_raw());
        // The AOV asked for is written; the normal, a guide only, is not.
        assert!(dir.join("asks.albedo.exr").exists() && !dir.join("asks.normal.exr").exists());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
