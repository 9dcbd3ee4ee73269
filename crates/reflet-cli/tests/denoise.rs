//! `reflet render --denoise`: Intel Open Image Denoise, guided by the albedo and normal AOVs. On a noisy
//! (2 spp, 192 × 192) render of the diffuse Cornell box it must come at least three times closer to a
//! 512-spp reference, rendered by the test, than the raw render does (RMSE over every pixel and channel;
//! measured 4.4×, and 3.5× at 4 spp, where OIDN's own error starts to dominate); on the
//! box holding a glass sphere (caustics and fireflies at 8 spp, which OIDN keeps: docs/denoising.md) it
//! must still come closer. Both images are written. These tests need a build with the `denoise` feature
//! (tests/all.sh makes one: tests/oidn.sh fetches OIDN); without it they say so and check that
//! `--denoise` is refused with the way to get it.

mod common;

use common::{reflet, repo_root, temp_dir};
use std::path::{Path, PathBuf};

/// The Cornell box at `size` × `size`, its gold sphere made of `sphere` (a material of the file, or
/// "glass": ior 1.5).
fn cornell_box(dir: &Path, name: &str, size: u32, sphere: &str) -> PathBuf {
    let text = std::fs::read_to_string(repo_root().join("scenes/cornell.toml")).unwrap();
    let text = text
        .replace("width = 400", &format!("width = {size}"))
        .replace("height = 400", &format!("height = {size}"))
        .replace("material = \"gold\"", &format!("material = \"{sphere}\""))
        + "\n[materials.glass]\ntype = \"glass\"\nior = 1.5\n";
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// The Cornell box with its gold sphere made of glass, at 64 × 64.
fn glass_box(dir: &Path) -> PathBuf {
    cornell_box(dir, "glass-box", 64, "glass")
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

/// Renders `scene` at `spp` with `--denoise` and at `reference_spp`, and returns the RMSE of the raw and
/// of the denoised image against the reference, and the denoiser's time as reflet reports it.
fn raw_and_denoised_rmse(dir: &Path, scene: &Path, spp: u32, reference_spp: u32) -> (f64, f64, String) {
    let scene = scene.to_str().unwrap();
    let reference_spp = reference_spp.to_string();
    let out = reflet(&["render", scene, "--spp", &reference_spp, "-o", "reference.exr", "--quiet"], dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let spp = spp.to_string();
    let out = reflet(&["render", scene, "--spp", &spp, "--seed", "3", "-o", "noisy.exr", "--denoise"], dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let said = stdout.lines().find(|l| l.starts_with("denoised: noisy.denoised.exr (Open Image Denoise, "));
    let said = said.unwrap_or_else(|| panic!("no denoiser line in: {stdout}")).to_owned();
    // The guides were rendered but not asked for: not written.
    assert!(!dir.join("noisy.albedo.exr").exists() && !dir.join("noisy.normal.exr").exists());
    let reference = exr(&dir.join("reference.exr"));
    let raw = rmse(&exr(&dir.join("noisy.exr")), &reference);
    let clean = rmse(&exr(&dir.join("noisy.denoised.exr")), &reference);
    (raw, clean, said)
}

#[test]
fn denoising_brings_a_noisy_diffuse_box_three_times_closer_to_the_reference() {
    if !cfg!(feature = "denoise") {
        eprintln!(
            "skipped: this build has no Open Image Denoise (the `denoise` feature); bash tests/all.sh fetches it"
        );
        return;
    }
    let dir = temp_dir("diffuse");
    // The white Lambert sphere in place of the gold one: every surface diffuse. (The reference's own
    // noise, 1/16 of the raw image's, is well below the denoised image's error.)
    let scene = cornell_box(&dir, "diffuse-box", 192, "white");
    let (raw, clean, said) = raw_and_denoised_rmse(&dir, &scene, 2, 512);
    eprintln!(
        "diffuse box, 2 spp, RMSE against 512 spp: raw {raw:.4}, denoised {clean:.4}, ratio {:.2}; {said}",
        raw / clean
    );
    assert!(raw >= 3.0 * clean, "raw RMSE {raw} vs denoised {clean}: only {:.2}× better", raw / clean);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn denoising_brings_a_noisy_glass_box_closer_to_the_reference() {
    if !cfg!(feature = "denoise") {
        eprintln!(
            "skipped: this build has no Open Image Denoise (the `denoise` feature); bash tests/all.sh fetches it"
        );
        return;
    }
    let dir = temp_dir("glass");
    let (raw, clean, said) = raw_and_denoised_rmse(&dir, &glass_box(&dir), 8, 1024);
    eprintln!(
        "glass box, 8 spp, RMSE against 1024 spp: raw {raw:.4}, denoised {clean:.4}, ratio {:.2}; {said}",
        raw / clean
    );
    assert!(raw > clean, "raw RMSE {raw} vs denoised {clean}: the denoiser made it worse");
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
