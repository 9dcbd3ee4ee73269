//! Every input a fuzz target (`fuzz/`) ever found a crash or a hang with, kept in
//! `tests/fuzz_regressions/TARGET/` and run here as in the target, so that CI runs them: each must give
//! a result or an error, quickly, without panicking.

use reflet::scene::{Overrides, SceneFormat, load_str};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

fn inputs(target: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_regressions").join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
    files.retain(|p| p.file_name().is_some_and(|n| n != ".gitkeep"));
    files.sort();
    files
}

/// Runs `body` on every input of `target` on a thread of its own, failing on a panic or on an input
/// that takes more than a few seconds (a hang).
fn each_input(target: &str, body: fn(&[u8])) {
    for path in inputs(target) {
        let data = std::fs::read(&path).unwrap();
        let start = Instant::now();
        let worker = std::thread::spawn(move || body(&data));
        while !worker.is_finished() {
            assert!(start.elapsed() < Duration::from_secs(5), "{} hangs", path.display());
            std::thread::sleep(Duration::from_millis(1));
        }
        assert!(worker.join().is_ok(), "{} panics", path.display());
    }
}

/// As the scene targets: parse and build; a scene that builds is rendered at 4 × 3, 1 spp.
fn scene(data: &[u8], name: &str, format: SceneFormat) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    match load_str(name, text, format, &Overrides::default()) {
        Err(e) => assert!(!e.to_string().contains('\n'), "a multi-line message: {e}"),
        Ok(_) => {
            let tiny = Overrides { width: Some(4), height: Some(3), spp: Some(1), seed: None };
            let Ok((scene, settings)) = load_str(name, text, format, &tiny) else { return };
            let mut film = reflet::Film::new(4, 3);
            reflet::render::render(&scene, &settings, &mut film, &|_| {}, &AtomicBool::new(false));
            assert!(film.sums().iter().flatten().all(|v| v.is_finite()));
        }
    }
}

#[test]
fn scene_toml() {
    each_input("scene_toml", |d| scene(d, "fuzz.toml", SceneFormat::Toml));
}

#[test]
fn scene_json() {
    each_input("scene_json", |d| scene(d, "fuzz.json", SceneFormat::Json));
}

#[test]
fn checkpoint() {
    each_input("checkpoint", |d| {
        let _ = reflet::checkpoint::read_bytes(Path::new("fuzz.ck"), d).map_err(|e| e.to_string());
    });
}

/// As the mesh targets: the bytes written to a file of the format's extension and imported.
fn mesh(data: &[u8], ext: &str) {
    let dir = std::env::temp_dir().join(format!("reflet-fuzz-regression-{}-{ext}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("mesh.{ext}"));
    std::fs::write(&path, data).unwrap();
    if let Err(e) = reflet::scene::import::import(&path) {
        assert!(!e.to_string().contains('\n'), "a multi-line message: {e}");
    }
}

#[test]
fn mesh_gltf() {
    each_input("mesh_gltf", |d| mesh(d, if d.first() == Some(&b'{') { "gltf" } else { "glb" }));
}

#[test]
fn mesh_obj() {
    each_input("mesh_obj", |d| mesh(d, "obj"));
}
