//! Scene files: every seed scene parses, writes back to the same description, and reads the same from
//! JSON; errors name the file, line and column.

use reflet::scene::desc::SceneDesc;
use reflet::scene::load::parse;
use reflet::scene::{Overrides, SceneFormat, load_str};

fn seed_scenes() -> Vec<(String, String)> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/seed");
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| (p.display().to_string(), std::fs::read_to_string(&p).unwrap()))
        .collect();
    v.sort();
    v
}

#[test]
fn the_twelve_seed_scenes_build() {
    let scenes = seed_scenes();
    assert_eq!(scenes.len(), 12);
    for (name, text) in &scenes {
        let (s, settings) = load_str(name, text, SceneFormat::Toml, &Overrides::default()).unwrap();
        assert_eq!((settings.width, settings.height, settings.spp), (600, 400, 32), "{name}");
        assert_eq!(s.objects.len(), 2);
        assert_eq!(s.lights.len(), 1);
    }
}

#[test]
fn descriptions_round_trip_through_toml_and_json() {
    for (name, text) in seed_scenes() {
        let desc = parse(&name, &text, SceneFormat::Toml).unwrap();
        let again: SceneDesc = parse(&name, &toml::to_string(&desc).unwrap(), SceneFormat::Toml).unwrap();
        assert_eq!(desc, again, "{name} through TOML");
        let json = serde_json::to_string_pretty(&desc).unwrap();
        let from_json = parse(&name, &json, SceneFormat::Json).unwrap();
        assert_eq!(desc, from_json, "{name} through JSON");
        let a = load_str(&name, &text, SceneFormat::Toml, &Overrides::default()).unwrap();
        let mut b = load_str(&name, &json, SceneFormat::Json, &Overrides::default()).unwrap();
        // Build times differ from run to run; everything else must not.
        b.0.geometry_stats.build_seconds = a.0.geometry_stats.build_seconds;
        assert_eq!(a, b);
    }
}

#[test]
fn defaults_fill_what_a_file_leaves_out() {
    let minimal = "[camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, 1]\n";
    let (s, settings) = load_str("m.toml", minimal, SceneFormat::Toml, &Overrides::default()).unwrap();
    assert_eq!((settings.width, settings.height, settings.spp, settings.seed), (600, 400, 32, 0));
    assert_eq!(settings.display, reflet::film::Display::Srgb);
    assert_eq!(settings.integrator, reflet::integrator::Integrator::Direct);
    assert_eq!(s.background, glam::Vec3::ZERO);
}

fn error(text: &str) -> String {
    load_str("bad.toml", text, SceneFormat::Toml, &Overrides::default()).unwrap_err().to_string()
}

#[test]
fn errors_are_located_and_helpful() {
    let base = "[camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, 1]\n";
    let e = error(&format!("{base}[materials.m]\ntype = \"lambert\"\nreflectanse = 0.5\n"));
    assert!(e.starts_with("bad.toml:"), "{e}");
    assert!(e.contains("unknown field `reflectanse`") && e.contains("did you mean `reflectance`?"), "{e}");

    let e = error(&format!(
        "{base}[[objects]]\nshape = {{ type = \"sphere\", center = [0, 0, 3], radius = -1 }}\nmaterial = \"m\"\n[materials.m]\ntype = \"lambert\"\n"
    ));
    assert!(e.starts_with("bad.toml:5:"), "{e}");
    assert!(e.contains("objects[0].shape.radius"), "{e}");

    let e = error(&format!(
        "{base}[materials.grey]\ntype = \"lambert\"\n[[objects]]\nshape = {{ type = \"plane\", point = [0, 0, 0], normal = [0, 1, 0] }}\nmaterial = \"gray\"\n"
    ));
    assert!(e.starts_with("bad.toml:8:"), "{e}");
    assert!(e.contains("did you mean `grey`?"), "{e}");

    let e = error("[camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, 0]\n");
    assert!(e.starts_with("bad.toml:3:11:"), "{e}");
}

#[test]
fn command_line_overrides_are_named_in_errors() {
    let text = "[camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, 1]\n";
    let o = Overrides { width: Some(65_536), height: Some(65_536), ..Default::default() };
    let e = load_str("s.toml", text, SceneFormat::Toml, &o).unwrap_err();
    assert!(e.location.is_none());
    assert!(e.message.starts_with("--width"), "{e}");
}

/// Every ```toml snippet in the BSDF modules' documentation is a material table that builds.
#[test]
fn documented_material_snippets_parse() {
    let dir = std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/src/bsdf"));
    // The modules' files, those in sub-folders (`measured/`) too.
    let (mut files, mut folders) = (Vec::new(), vec![dir]);
    while let Some(folder) = folders.pop() {
        for entry in std::fs::read_dir(folder).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                folders.push(path)
            } else if path.extension().is_some_and(|e| e == "rs") {
                files.push(path)
            }
        }
    }
    let mut snippets = 0;
    for path in files {
        let source = std::fs::read_to_string(&path).unwrap();
        let doc: Vec<&str> =
            source.lines().filter_map(|l| l.strip_prefix("//!")).map(|l| l.strip_prefix(' ').unwrap_or(l)).collect();
        let mut lines = doc.iter();
        while lines.by_ref().any(|l| l.trim() == "```toml") {
            let body: Vec<&str> = lines.by_ref().take_while(|l| l.trim() != "```").copied().collect();
            let text = format!("[camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, 1]\n{}\n", body.join("\n"));
            // A measured material names the user's data file, which the repository does not ship: it
            // must parse; building it is the measured tests' job (with a file they write).
            if text.contains("type = \"measured\"") {
                reflet::scene::load::parse(&path.display().to_string(), &text, SceneFormat::Toml)
                    .unwrap_or_else(|e| panic!("snippet in {}: {e}", path.display()));
                snippets += 1;
                continue;
            }
            load_str(&path.display().to_string(), &text, SceneFormat::Toml, &Overrides::default())
                .unwrap_or_else(|e| panic!("snippet in {}: {e}", path.display()));
            snippets += 1;
        }
    }
    assert!(snippets >= 4, "only {snippets} snippets found");
}

/// The scene files of `scenes/` and `scenes/seed/`, `(path, text)`, sorted.
fn every_scene_file() -> Vec<(std::path::PathBuf, String)> {
    let root = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes"));
    let mut v = Vec::new();
    for dir in [root.to_path_buf(), root.join("seed")] {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|e| e == "toml" || e == "json") {
                let text = std::fs::read_to_string(&p).unwrap();
                v.push((p, text));
            }
        }
    }
    v.sort();
    v
}

/// Every scene in `scenes/` builds and renders (at 8 × 6 pixels, 4 samples) to finite pixels, so that no
/// example rots. The sky scene's image is made first, small, in a scratch folder; scenes reading the
/// shared data folder's meshes are rendered when it is there, and otherwise must fail for that reason
/// only.
#[test]
fn every_scene_in_scenes_renders_at_a_tiny_size() {
    use reflet::render::render;
    use std::sync::atomic::AtomicBool;
    let scratch = std::env::temp_dir().join(format!("reflet-scenes-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&scratch);
    std::fs::create_dir_all(&scratch).unwrap();
    let tiny = Overrides { width: Some(8), height: Some(6), spp: Some(4), seed: None };
    let scenes = every_scene_file();
    let names: Vec<String> =
        scenes.iter().map(|(p, _)| p.file_name().unwrap().to_string_lossy().into_owned()).collect();
    for expected in ["cornell.toml", "furnace.toml", "sky.toml", "fig1-lambert.toml"] {
        assert!(names.iter().any(|n| n == expected), "scenes/ lacks {expected}: {names:?}");
    }
    let mut rendered = 0;
    for (path, text) in &scenes {
        let name = path.display().to_string();
        let mut base = path.parent().unwrap().to_path_buf();
        if path.file_name().is_some_and(|n| n == "sky.toml") {
            // Without its image, the sky scene says how to make it.
            let e = reflet::scene::load_str_in(&name, text, SceneFormat::Toml, &tiny, &scratch).unwrap_err();
            assert!(e.to_string().contains("reflet sky --out"), "{e}");
            let sky = reflet::sky::generate(&reflet::sky::SkyParams { width: 64, ..Default::default() }).unwrap();
            sky.write_exr(&scratch.join("sky.exr")).unwrap();
            base = scratch.clone();
        }
        // The bunny scenes read the shared data folder, outside theirs: allowed, as `--allow-outside` does.
        let inputs = reflet::io::Inputs::new(&base).allow_outside(text.contains("shared/data"));
        let (scene, settings) =
            match reflet::scene::load::load_str_with(&name, text, SceneFormat::Toml, &tiny, &base, &inputs) {
                Ok(loaded) => loaded,
                Err(e) if text.contains("shared/data") && e.to_string().contains("does not exist") => continue,
                Err(e) => panic!("{e}"),
            };
        let mut film = reflet::Film::new(8, 6);
        let report = render(&scene, &settings, &mut film, &|_| {}, &AtomicBool::new(false));
        assert_eq!(report.samples_per_pixel, 4, "{name}");
        let pixels = film.linear_pixels();
        assert!(pixels.iter().all(|p| p.is_finite() && p.min_element() >= 0.0), "{name}");
        assert!(pixels.iter().any(|p| p.max_element() > 0.0), "{name} is black");
        if name.ends_with("furnace.toml") {
            let mean = pixels.iter().map(|p| f64::from(p.x + p.y + p.z) / 3.0).sum::<f64>() / pixels.len() as f64;
            assert!((mean - 1.0).abs() < 0.05, "the furnace reads {mean}");
        }
        rendered += 1;
    }
    assert!(rendered >= 15, "only {rendered} scenes rendered");
    std::fs::remove_dir_all(&scratch).unwrap();
}
