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
        let s = load_str(name, text, SceneFormat::Toml, &Overrides::default()).unwrap();
        assert_eq!((s.settings.width, s.settings.height, s.settings.spp), (600, 400, 32), "{name}");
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
        let b = load_str(&name, &json, SceneFormat::Json, &Overrides::default()).unwrap();
        assert_eq!(a, b);
    }
}

#[test]
fn defaults_fill_what_a_file_leaves_out() {
    let minimal = "[camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, 1]\n";
    let s = load_str("m.toml", minimal, SceneFormat::Toml, &Overrides::default()).unwrap();
    assert_eq!((s.settings.width, s.settings.height, s.settings.spp, s.settings.seed), (600, 400, 32, 0));
    assert_eq!(s.settings.display, reflet::film::Display::Srgb);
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
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/src/bsdf");
    let mut snippets = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let source = std::fs::read_to_string(&path).unwrap();
        let doc: Vec<&str> =
            source.lines().filter_map(|l| l.strip_prefix("//!")).map(|l| l.strip_prefix(' ').unwrap_or(l)).collect();
        let mut lines = doc.iter();
        while lines.by_ref().any(|l| l.trim() == "```toml") {
            let body: Vec<&str> = lines.by_ref().take_while(|l| l.trim() != "```").copied().collect();
            let text = format!("[camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, 1]\n{}\n", body.join("\n"));
            load_str(&path.display().to_string(), &text, SceneFormat::Toml, &Overrides::default())
                .unwrap_or_else(|e| panic!("snippet in {}: {e}", path.display()));
            snippets += 1;
        }
    }
    assert!(snippets >= 4, "only {snippets} snippets found");
}
