//! Parameters by key and edited scenes (`scene::params`): every edit gives the scene a fresh load of
//! the edited file gives, rebuilds in place what it can, reuses the files already read otherwise, and
//! refuses bad values with the file's own messages, changing nothing.

use reflet::Scene;
use reflet::scene::build::build_in;
use reflet::scene::params::{self, EditableScene, Rebuilt, Value};
use reflet::scene::{Overrides, SceneFormat, load, load_str_in};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::sync::Arc;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("reflet-params-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The scene a fresh build of `like`'s description gives, with `like`'s build time (the one field that
/// differs between two builds of one description) and list of files read; the fresh build's render
/// settings must be `like`'s.
fn fresh(like: &EditableScene, base_dir: &Path) -> Scene {
    let (mut s, settings) = build_in(like.desc(), base_dir).unwrap();
    assert_eq!(&settings, like.settings(), "the render settings differ from a fresh build's");
    s.geometry_stats.build_seconds = like.scene().geometry_stats.build_seconds;
    // Which files were read (the scene file itself, when `like` was loaded from one) is provenance, not
    // content: the builder alone does not read the scene file.
    s.inputs = like.scene().inputs.clone();
    s
}

/// Whether two scenes are the same, field by field as `Debug` writes them (so that the NaN a BVH or a
/// mesh may hold for an empty slot compares equal to itself); on a difference, where it is.
fn assert_same(a: &Scene, b: &Scene, what: &str) {
    let (a, b) = (format!("{a:?}"), format!("{b:?}"));
    if a != b {
        let at = a.bytes().zip(b.bytes()).position(|(x, y)| x != y).unwrap_or(a.len().min(b.len()));
        let from = at.saturating_sub(200);
        panic!(
            "{what}: the scenes differ at byte {at}:\n{}\n---\n{}",
            &a[from..(at + 200).min(a.len())],
            &b[from..(at + 200).min(b.len())]
        );
    }
}

fn changes(pairs: &[(&str, Value)]) -> Vec<(String, Value)> {
    pairs.iter().map(|(k, v)| (k.to_string(), v.clone())).collect()
}

fn cornell() -> EditableScene {
    EditableScene::load_file(&repo().join("scenes/cornell.toml"), &Overrides::default()).unwrap()
}

#[test]
fn keys_name_the_files_fields() {
    let scene = cornell();
    let keys: Vec<String> = scene.parameters().into_iter().map(|(k, _)| k).collect();
    for key in [
        "render.spp",
        "render.integrator.max_depth",
        "camera.position",
        "camera.fov_y",
        "materials.gold.roughness",
        "materials.gold.metal",
        "materials.red.reflectance",
        "objects[5].shape.center",
        "lights[0].corner",
    ] {
        assert!(keys.iter().any(|k| k == key), "{key} not in {keys:?}");
    }
    assert_eq!(scene.get("materials.gold.metal").unwrap(), json!("gold"));
    assert_eq!(scene.get("camera.fov_y").unwrap(), json!(40.0));
    // Values are the file's numbers as written, not their f32's longer f64 spelling.
    let radius = scene.get("objects[5].shape.radius").unwrap();
    assert_eq!(radius, json!(0.4), "{radius}");
}

#[test]
fn keys_round_trip_and_quote_names_toml_would_quote() {
    for key in ["materials.gold.roughness", "lights[0].intensity", "objects[12].transform.matrix", "render.spp"] {
        assert_eq!(params::key_of(&params::parse_key(key).unwrap()), key);
    }
    let path = params::parse_key(r#"materials."my gold.2".roughness"#).unwrap();
    assert_eq!(path.to_string(), "materials.my gold.2.roughness");
    assert_eq!(params::key_of(&path), r#"materials."my gold.2".roughness"#);
    for bad in ["", "materials.", ".x", "a..b", "a[x]", "[0].a", "a b", r#"materials."open"#] {
        assert!(params::parse_key(bad).is_err(), "{bad}");
    }
}

/// Each in-place edit rebuilds what it says, and the scene is then the fresh load's, content hash
/// included.
#[test]
fn in_place_edits_equal_a_fresh_build() {
    let base = repo().join("scenes");
    for (edit, parts) in [
        (vec![("materials.gold.roughness", json!(0.05))], vec!["materials.gold"]),
        (vec![("materials.red.reflectance", json!([0.5, 0.1, 0.1]))], vec!["materials.red"]),
        (vec![("materials.gold", json!({"type": "lambert", "reflectance": 0.3}))], vec!["materials.gold"]),
        (vec![("camera.position", json!([0, 1, 3.5])), ("camera.fov_y", json!(45))], vec!["camera"]),
        (vec![("render.spp", json!(4)), ("render.seed", json!(9))], vec!["settings"]),
        (vec![("render.width", json!(64)), ("render.height", json!(48))], vec!["settings", "camera"]),
        (vec![("render.integrator.max_depth", json!(3))], vec!["integrator"]),
        (vec![("render.integrator", json!("direct"))], vec!["integrator"]),
        (vec![("render.background", json!(0.2))], vec!["settings"]),
    ] {
        let mut scene = cornell();
        let rebuilt = scene.update(&changes(&edit)).unwrap_or_else(|e| panic!("{edit:?}: {e}"));
        assert_eq!(rebuilt.parts(), parts, "{edit:?}");
        assert!(!rebuilt.scene, "{edit:?}");
        let expected = fresh(&scene, &base);
        assert_same(scene.scene(), &expected, &format!("{edit:?}"));
    }
}

/// Edits of objects and lights rebuild the scene, and a setting equal to the current value rebuilds
/// nothing.
#[test]
fn other_edits_rebuild_the_scene_as_a_fresh_build() {
    let base = repo().join("scenes");
    for edit in [
        vec![("lights[0].radiance", json!([10, 10, 10]))],
        vec![("objects[5].shape.radius", json!(0.3))],
        vec![("objects[0].material", json!("red"))],
        vec![("materials.white.emission", json!([1, 1, 1]))],
    ] {
        let mut scene = cornell();
        let rebuilt = scene.update(&changes(&edit)).unwrap_or_else(|e| panic!("{edit:?}: {e}"));
        assert_eq!(rebuilt, Rebuilt { scene: true, ..Rebuilt::default() }, "{edit:?}");
        assert_same(scene.scene(), &fresh(&scene, &base), &format!("{edit:?}"));
    }
    let mut scene = cornell();
    let same = scene.get("materials.gold.roughness").unwrap();
    assert_eq!(scene.update(&changes(&[("materials.gold.roughness", same)])).unwrap(), Rebuilt::default());
}

/// A bad value gets the message the same value gets in the file (without its line), and the scene is
/// left as it was.
#[test]
fn refusals_are_the_files_and_change_nothing() {
    let text = std::fs::read_to_string(repo().join("scenes/cornell.toml")).unwrap();
    for (key, value, file_edit, needle) in [
        (
            "materials.gold.roughness",
            json!(1.5),
            ("roughness = 0.4", "roughness = 1.5"),
            "materials.gold.roughness: 1.5 is not in [0, 1]",
        ),
        (
            "camera.fov_y",
            json!(200),
            ("fov_y = 40", "fov_y = 200"),
            "camera.fov_y: fov_y = 200 degrees is not in (0, 180)",
        ),
        ("render.spp", json!(0), ("spp = 64", "spp = 0"), "render.spp: spp = 0 is out of range"),
    ] {
        assert!(text.contains(file_edit.0), "{key}: the test's file edit no longer applies");
        let from_file = load_str_in(
            "f.toml",
            &text.replace(file_edit.0, file_edit.1),
            SceneFormat::Toml,
            &Overrides::default(),
            &repo().join("scenes"),
        )
        .unwrap_err();
        let mut scene = cornell();
        let before_hash = scene.scene().content_hash;
        let e = scene.update(&changes(&[("render.seed", json!(5)), (key, value)])).unwrap_err();
        assert!(e.message.contains(needle), "{key}: {e}");
        assert_eq!(e.message, from_file.message, "{key}");
        assert_eq!(e.help, from_file.help, "{key}");
        assert_eq!(e.file, scene.name());
        assert_eq!(scene.get("render.seed").unwrap(), json!(0), "{key}: a failed update changed the description");
        assert_eq!(scene.scene().content_hash, before_hash);
        assert!(!e.to_string().contains('\n'));
    }
    let mut scene = cornell();
    for (key, value, needle, help) in [
        ("materials.gold.rougness", json!(0.1), "unknown field `rougness`", Some("did you mean `roughness`?")),
        ("materials.gold.roughness", json!("x"), "materials.gold.roughness: texture x: the file does not exist", None),
        ("render.spp", json!("many"), "render.spp: invalid type: string \"many\", expected u32", None),
        (
            "materials.golden.roughness",
            json!(0.1),
            "materials.golden.roughness: no such parameter",
            Some("did you mean `materials.gold`?"),
        ),
        ("lights[3].radiance", json!(1), "no such parameter", Some("lights has one entry, [0]")),
        ("camera..position", json!(1), "is not a parameter key", None),
    ] {
        let e = scene.update(&changes(&[(key, value)])).unwrap_err();
        assert!(e.message.contains(needle), "{key}: {e}");
        if let Some(help) = help {
            assert!(e.help.as_deref().is_some_and(|h| h.contains(help)), "{key}: {e}");
        }
    }
}

/// A rebuild reuses the meshes, textures and environment images already read (the same allocations),
/// and reads them again when their files change.
#[test]
fn rebuilds_reuse_loaded_files() {
    let dir = temp_dir("reuse");
    let obj = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n";
    std::fs::write(dir.join("quad.obj"), obj).unwrap();
    let png = |rgb: [u8; 3]| {
        let mut bytes = Vec::new();
        image::RgbImage::from_pixel(2, 2, image::Rgb(rgb))
            .write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)
            .unwrap();
        bytes
    };
    std::fs::write(dir.join("albedo.png"), png([200, 100, 50])).unwrap();
    let text = "[render]\nwidth = 16\nheight = 16\nspp = 1\n[camera]\nposition = [0, 0, 3]\nlook_at = [0, 0, 0]\n\
                [materials.m]\ntype = \"lambert\"\nreflectance = \"albedo.png\"\n\
                [materials.plain]\ntype = \"lambert\"\n\
                [[objects]]\nshape = { type = \"mesh\", file = \"quad.obj\" }\nmaterial = \"m\"\n\
                [[lights]]\ntype = \"point\"\nposition = [0, 0, 2]\nintensity = 1\n";
    std::fs::write(dir.join("scene.toml"), text).unwrap();
    let mut scene = EditableScene::load_file(&dir.join("scene.toml"), &Overrides::default()).unwrap();
    let mesh = |s: &EditableScene| match &s.scene().objects[0].shape {
        reflet::geometry::Shape::Mesh(m) => m.clone(),
        other => panic!("{other:?}"),
    };
    let image = |s: &EditableScene| s.scene().materials[0].images()[0];
    let (mesh0, image0) = (mesh(&scene), image(&scene));
    // A light edit rebuilds the scene from files already read.
    let rebuilt = scene.update(&changes(&[("lights[0].intensity", json!(2))])).unwrap();
    assert!(rebuilt.scene);
    assert!(Arc::ptr_eq(&mesh0, &mesh(&scene)), "the mesh was read again");
    assert_eq!(image0, image(&scene), "the texture was decoded again");
    assert_same(scene.scene(), &fresh(&scene, &dir), "rebuilt");
    // A textured material's edit goes through the builder, which reuses the image.
    let rebuilt = scene
        .update(&changes(&[("materials.m.reflectance", json!({"type": "image", "file": "albedo.png", "factor": 0.5}))]))
        .unwrap();
    assert!(rebuilt.scene);
    assert_same(scene.scene(), &fresh(&scene, &dir), "rebuilt");
    // Files edited on disk are read again, and the scene is the fresh load's.
    std::fs::write(dir.join("quad.obj"), obj.replace("v 1 1 0", "v 1 1.5 0")).unwrap();
    std::fs::write(dir.join("albedo.png"), png([10, 20, 30])).unwrap();
    scene.update(&changes(&[("lights[0].intensity", json!(3))])).unwrap();
    assert!(!Arc::ptr_eq(&mesh0, &mesh(&scene)), "an edited mesh file was not read again");
    assert_same(scene.scene(), &fresh(&scene, &dir), "rebuilt");
    let hash = load::load_file(&dir.join("scene.toml"), &Overrides::default()).unwrap().0.content_hash;
    assert_ne!(hash, scene.scene().content_hash, "the scene file still says intensity 1");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The files an import reads besides the mesh file (an OBJ's MTL) stay the scene's inputs when a rebuild
/// reuses the import without reading them: no output may replace them after an edit either.
#[test]
fn a_reused_import_keeps_its_mtl_among_the_inputs() {
    let dir = temp_dir("mtl-inputs");
    std::fs::write(dir.join("quad.mtl"), "newmtl red\nKd 0.8 0.1 0.1\n").unwrap();
    let obj = "mtllib quad.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nusemtl red\nf 1 2 3\n";
    std::fs::write(dir.join("quad.obj"), obj).unwrap();
    let text = "[render]\nwidth = 8\nheight = 8\nspp = 1\n[camera]\nposition = [0, 0, 3]\nlook_at = [0, 0, 0]\n\
                [[objects]]\nshape = { type = \"mesh\", file = \"quad.obj\" }\n\
                [[lights]]\ntype = \"point\"\nposition = [0, 0, 2]\nintensity = 1\n";
    std::fs::write(dir.join("scene.toml"), text).unwrap();
    let mtl = dir.join("quad.mtl");
    let names_mtl = |s: &EditableScene| s.scene().inputs.iter().any(|id| id.path.ends_with("quad.mtl"));
    let mut scene = EditableScene::load_file(&dir.join("scene.toml"), &Overrides::default()).unwrap();
    assert!(names_mtl(&scene), "a fresh load reads the MTL: {:?}", scene.scene().inputs);
    for intensity in [2, 3] {
        let rebuilt = scene.update(&changes(&[("lights[0].intensity", json!(intensity))])).unwrap();
        assert!(rebuilt.scene, "a light edit rebuilds the scene");
        assert!(names_mtl(&scene), "rebuild {intensity}: the MTL left the inputs: {:?}", scene.scene().inputs);
        let refused = reflet::io::check_output(&mtl, "the image", &scene.scene().inputs);
        assert!(refused.is_err(), "rebuild {intensity}: an output may replace the MTL");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A description and its parameters round-trip through values: reading the listed parameters back into
/// a description gives the same description, and `from_value` names the key of a bad value.
#[test]
fn descriptions_round_trip_through_values() {
    for file in ["cornell.toml", "checker.toml", "seed/fig4c-cook-torrance-metal1.toml", "bunny.toml"] {
        let parsed = load::read_file(&repo().join("scenes").join(file)).unwrap();
        let value = params::to_value(&parsed.desc);
        assert_eq!(params::from_value("v", &value).unwrap(), parsed.desc, "{file}");
        let pairs = params::parameters(&parsed.desc);
        let set = params::apply("v", &parsed.desc, &pairs).unwrap();
        assert_eq!(set, parsed.desc, "{file}");
    }
    let mut value = params::to_value(&load::read_file(&repo().join("scenes/cornell.toml")).unwrap().desc);
    value["render"]["spp"] = json!("many");
    let e = params::from_value("<dict>", &value).unwrap_err();
    assert!(e.message.starts_with("render.spp: invalid type: string \"many\""), "{e}");
}
