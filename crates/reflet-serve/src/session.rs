//! The editing session: the scene file as a [`Document`], the scene built from it, undo and redo, saving,
//! and the pinned material of compare mode. Every change goes through [`rebuild`]: a change the scene
//! file's parser or builder refuses is refused with its message and changes nothing, and a change the
//! library can make in place (a material, the camera, the render settings) rebuilds only that.

use crate::document::{Document, Key, Segment};
use crate::files;
use reflet::RenderSettings;
use reflet::io::Inputs;
use reflet::scene::desc::{SceneDesc, SceneMaterialDesc};
use reflet::scene::params::{EditableScene, Rebuilt};
use reflet::scene::schema::{self, Kind, Table};
use reflet::scene::{LoadOptions, Overrides, Scene, SceneError, SceneFormat, load};
use serde_json::{Value as Json, json};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Undo steps kept.
const MAX_UNDO: usize = 500;

/// The one place where an edited scene file's text becomes the scene: parsed by the scene file's own
/// parser, then handed to the library's [`EditableScene`], which rebuilds only what differs (a material
/// without textures, the camera, the render settings in place; anything else from the description,
/// reusing the meshes, BVHs and textures already read). On an error nothing changes.
///
/// A refused change gets the message `reflet render` gives for the file as edited: the builder's
/// message located at the line and column of the text (the in-place path names the key only, so the
/// message of a refused change is taken from a build of the text, which refuses it the same way).
pub fn rebuild(scene: &mut EditableScene, text: &str, format: SceneFormat) -> Result<Rebuilt, SceneError> {
    let desc = load::parse(scene.name(), text, format)?;
    scene.replace_desc(desc).map_err(|e| {
        let inputs = Inputs::new(scene.base_dir()).allow_outside(scene.outside_allowed());
        load::load_str_with(scene.name(), text, format, &Overrides::default(), scene.base_dir(), &inputs)
            .err()
            .unwrap_or(e)
    })
}

/// A scene built, with the settings it is rendered with: what the render thread gets.
#[derive(Debug)]
pub struct Built {
    /// The scene.
    pub scene: Scene,
    /// How its file asks to render it.
    pub settings: RenderSettings,
}

impl Built {
    /// A copy of `editable`'s scene and settings (meshes and textures are shared, not copied).
    fn of(editable: &EditableScene) -> Arc<Built> {
        Arc::new(Built { scene: editable.scene().clone(), settings: *editable.settings() })
    }
}

/// A material held for comparison: its description when it was pinned, and the scene with it in place
/// of the current one.
#[derive(Debug)]
pub struct Pinned {
    /// The material's name in the scene.
    pub material: String,
    /// Its description when pinned.
    pub desc: SceneMaterialDesc,
    /// The current scene with this material in place of the current one (`None` when it does not build,
    /// e.g. the material was removed from the file).
    pub scene: Option<Arc<Built>>,
    /// The scene `scene` is a copy of, rebuilt by the library as the rest of the scene changes.
    built: Option<EditableScene>,
}

/// The editing session.
pub struct Session {
    /// The name in messages: the file's name, or the built-in scene's.
    name: String,
    /// Where Save writes (`None` for a built-in scene: Save as only).
    file: Option<PathBuf>,
    /// The scene's folder: files are read and written only in it.
    folder: PathBuf,
    doc: Document,
    /// The description and scene, rebuilt by the library from each edit.
    editable: EditableScene,
    /// A copy of `editable`'s scene for the render thread, made again only when an edit changed it.
    scene: Arc<Built>,
    /// The file's text as last read or written.
    on_disk: Option<String>,
    undo: Vec<Document>,
    redo: Vec<Document>,
    /// The gesture (a slider's drag) and key of the last edit: edits of one gesture are one undo step.
    gesture: Option<(u64, Key)>,
    pinned: Option<Pinned>,
    /// Bumped by every change of the scene.
    version: u64,
    /// Whether the scene's files may lie outside its folder (`--allow-outside`), for every build.
    allow_outside: bool,
}

impl Session {
    /// Opens the scene file at `path`, its files read only inside its folder.
    pub fn open(path: &Path) -> Result<Session, String> {
        Self::open_with(path, false)
    }

    /// Opens the scene file at `path`; with `allow_outside`, its files may lie outside its folder
    /// (`reflet serve --allow-outside`), in every rebuild too.
    pub fn open_with(path: &Path, allow_outside: bool) -> Result<Session, String> {
        let text = files::read_scene(path)?;
        let folder = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new(".")).to_owned();
        let name = path.display().to_string();
        let mut s = Session::from_text_with(name, &text, SceneFormat::from_path(path), folder, allow_outside)?;
        s.file = Some(path.to_owned());
        s.on_disk = Some(text);
        Ok(s)
    }

    /// A session on a scene given as text (a built-in one), saved only with Save as into `folder`.
    pub fn from_text(name: String, text: &str, format: SceneFormat, folder: PathBuf) -> Result<Session, String> {
        Self::from_text_with(name, text, format, folder, false)
    }

    /// [`Session::from_text`], its files outside `folder` read only with `allow_outside`.
    pub fn from_text_with(
        name: String,
        text: &str,
        format: SceneFormat,
        folder: PathBuf,
        allow_outside: bool,
    ) -> Result<Session, String> {
        let options = LoadOptions { allow_outside, ..LoadOptions::default() };
        let editable =
            EditableScene::from_text_with(&name, text, format, &options, &folder).map_err(|e| e.to_string())?;
        let doc = Document::parse(text, format == SceneFormat::Json)?;
        Ok(Session {
            name,
            file: None,
            folder,
            doc,
            scene: Built::of(&editable),
            editable,
            on_disk: None,
            undo: Vec::new(),
            redo: Vec::new(),
            gesture: None,
            pinned: None,
            version: 1,
            allow_outside,
        })
    }

    /// How the scene's files are read: outside its folder only with `--allow-outside`.
    fn load_options(&self) -> LoadOptions {
        LoadOptions { allow_outside: self.allow_outside, ..LoadOptions::default() }
    }

    /// The scene as built now.
    pub fn scene(&self) -> Arc<Built> {
        self.scene.clone()
    }

    /// The description as parsed now.
    pub fn desc(&self) -> &SceneDesc {
        self.editable.desc()
    }

    /// The pinned material, if any.
    pub fn pinned(&self) -> Option<&Pinned> {
        self.pinned.as_ref()
    }

    /// The scene's folder.
    pub fn folder(&self) -> &Path {
        &self.folder
    }

    /// The version, bumped by every change.
    pub fn version(&self) -> u64 {
        self.version
    }

    fn format(&self) -> SceneFormat {
        if self.doc.is_json() { SceneFormat::Json } else { SceneFormat::Toml }
    }

    /// Sets the value at `key` (`null` removes it). Edits sharing `gesture` with the previous edit of
    /// the same key make one undo step. Changing a material's `type` keeps the fields the new model also
    /// has; a choice that no longer applies a field (Oren-Nayar's `model` and `sigma`) removes it.
    pub fn edit(&mut self, key: &Key, value: &Json, gesture: Option<u64>) -> Result<(), String> {
        self.check_value(key, value)?;
        let mut doc = self.doc.clone();
        let table = key.parent();
        if key.last_name() == Some("type") && is_material(&table) {
            let new = value.as_str().and_then(schema::material).ok_or("unknown material type")?;
            let kept: Vec<String> = doc.keys(&table);
            for k in &kept {
                if k != "type" && field(new, schema::schema().material_common, k).is_none() {
                    doc.set(&child(&table, k), &Json::Null)?;
                }
            }
            // A conductor needs its Fresnel: gold, unless one of its descriptions is kept.
            let fresnel = ["metal", "eta", "k", "base_color"];
            if new.name == "conductor" && !kept.iter().any(|k| fresnel.contains(&k.as_str())) {
                doc.set(&child(&table, "metal"), &json!("gold"))?;
            }
        }
        doc.set(key, value)?;
        prune(&mut doc, &table);
        let same_gesture = gesture.is_some() && self.gesture.as_ref() == gesture.map(|g| (g, key.clone())).as_ref();
        self.commit(doc, !same_gesture)?;
        self.gesture = gesture.map(|g| (g, key.clone()));
        Ok(())
    }

    /// The editor changes numbers, colours, switches and the names of choices: a string must be one of
    /// its field's options (so an edit never makes the scene read a file the file did not name).
    fn check_value(&mut self, key: &Key, value: &Json) -> Result<(), String> {
        let numbers = |a: &[Json]| a.len() <= 4 && a.iter().all(Json::is_number);
        match value {
            Json::Null | Json::Bool(_) | Json::Number(_) => Ok(()),
            Json::Array(a) if numbers(a) => Ok(()),
            Json::String(s) => {
                let options = self.options(key);
                if options.iter().any(|o| o == s) {
                    Ok(())
                } else if options.is_empty() {
                    Err(format!(
                        "{key}: this editor sets numbers, colours and choices; edit names and files in the file itself"
                    ))
                } else {
                    Err(format!("{key}: `{s}` is not one of {}", options.join(", ")))
                }
            }
            _ => Err(format!("{key}: give a number, a colour [r, g, b], true or false, or one of the field's choices")),
        }
    }

    /// The names a string at `key` may take: a material's types, or a choice field's options.
    fn options(&mut self, key: &Key) -> Vec<&'static str> {
        let table = key.parent();
        let Some(name) = key.last_name() else { return Vec::new() };
        let s = schema::schema();
        if name == "type" && is_material(&table) {
            return s.materials.iter().map(|t| t.name).collect();
        }
        let kind = match table.0.as_slice() {
            [Segment::Key(t)] if t == "camera" => field(&s.camera, &[], name),
            [Segment::Key(t)] if t == "render" => field(&s.render, &[], name),
            _ if is_material(&table) => {
                self.type_of(&table).and_then(schema::material).and_then(|t| field(t, s.material_common, name))
            }
            [Segment::Key(t), Segment::Index(_)] if t == "lights" => {
                self.type_of(&table).and_then(schema::light).and_then(|t| field(t, &[], name))
            }
            _ => None,
        };
        match kind.map(|f| f.kind) {
            Some(Kind::Choice { options }) => options.to_vec(),
            _ => Vec::new(),
        }
    }

    fn type_of(&mut self, table: &Key) -> Option<&'static str> {
        let t = self.doc.get_scalar(&child(table, "type"))?;
        let t = t.as_str()?;
        schema::material(t).or_else(|| schema::light(t)).map(|t| t.name)
    }

    /// Rebuilds from `doc` and, if it builds, makes it the session's (an undo step if `step`).
    fn commit(&mut self, doc: Document, step: bool) -> Result<(), String> {
        let format = self.format();
        let rebuilt = rebuild(&mut self.editable, &doc.text(), format).map_err(|e| e.to_string())?;
        let old = std::mem::replace(&mut self.doc, doc);
        if step {
            self.undo.push(old);
            if self.undo.len() > MAX_UNDO {
                self.undo.remove(0);
            }
        }
        self.redo.clear();
        self.install(&rebuilt);
        Ok(())
    }

    /// Takes the rebuilt scene: the render thread gets a new copy only if the scene changed (an edit
    /// that changes nothing rendered, such as `[info]`, lets the render go on).
    fn install(&mut self, rebuilt: &Rebuilt) {
        if !rebuilt.parts().is_empty() {
            self.scene = Built::of(&self.editable);
        }
        self.version += 1;
        self.refresh_pinned();
    }

    /// Goes back one step; `false` when there is none.
    pub fn undo(&mut self) -> Result<bool, String> {
        self.step_history(true)
    }

    /// Goes forward one step; `false` when there is none.
    pub fn redo(&mut self) -> Result<bool, String> {
        self.step_history(false)
    }

    fn step_history(&mut self, back: bool) -> Result<bool, String> {
        let format = self.format();
        let (from, to) = if back { (&mut self.undo, &mut self.redo) } else { (&mut self.redo, &mut self.undo) };
        let Some(doc) = from.pop() else { return Ok(false) };
        match rebuild(&mut self.editable, &doc.text(), format) {
            Ok(rebuilt) => {
                to.push(std::mem::replace(&mut self.doc, doc));
                self.gesture = None;
                self.install(&rebuilt);
                Ok(true)
            }
            Err(e) => {
                from.push(doc);
                Err(e.to_string())
            }
        }
    }

    /// Writes the document to its file, atomically, unless the file changed on disk since it was read
    /// or written here (then Save as, or reload, is the way).
    pub fn save(&mut self) -> Result<PathBuf, String> {
        let Some(path) = self.file.clone() else {
            return Err("the built-in scene has no file: use Save as to write it into the current folder".into());
        };
        let disk = files::read_scene(&path).ok();
        if disk != self.on_disk {
            return Err(format!(
                "{}: the file changed on disk since it was opened; Save as another name to keep both",
                path.display()
            ));
        }
        let text = self.doc.text();
        files::write_scene(&path, &text)?;
        self.on_disk = Some(text);
        Ok(path)
    }

    /// Writes the document as `name` inside the scene's folder (TOML or JSON by its extension) and makes
    /// it the session's file. An existing file is replaced only with `overwrite`.
    pub fn save_as(&mut self, name: &str, overwrite: bool) -> Result<PathBuf, String> {
        let path = files::scene_path_in(&self.folder, name)?;
        if path.exists() && !overwrite {
            return Err(format!("`{name}` exists; confirm to replace it, or choose another name"));
        }
        let format = SceneFormat::from_path(&path);
        let doc = if (format == SceneFormat::Json) == self.doc.is_json() {
            self.doc.clone()
        } else {
            // Another syntax: written from the description (a TOML file's comments do not survive).
            let value = serde_json::to_value(self.desc()).map_err(|e| e.to_string())?;
            let text = match format {
                SceneFormat::Json => serde_json::to_string_pretty(&value).map_err(|e| e.to_string())?,
                SceneFormat::Toml => toml::to_string(self.desc()).map_err(|e| e.to_string())?,
            };
            Document::parse(&text, format == SceneFormat::Json)?
        };
        let text = doc.text();
        let name = path.display().to_string();
        // Messages name the new file from now on; the scene is the same, so the render goes on.
        let editable = EditableScene::from_desc_with(&name, self.desc().clone(), &self.folder, &self.load_options())
            .map_err(|e| e.to_string())?;
        files::write_scene(&path, &text)?;
        self.editable = editable;
        self.doc = doc;
        self.name = name;
        self.file = Some(path.clone());
        self.on_disk = Some(text);
        self.version += 1;
        Ok(path)
    }

    /// Pins material `name` as it is now, for compare mode.
    pub fn pin(&mut self, name: &str) -> Result<(), String> {
        let desc = self.desc().materials.get(name).ok_or_else(|| format!("no material `{name}`"))?.clone();
        self.pinned = Some(Pinned { material: name.to_owned(), desc, scene: None, built: None });
        self.version += 1;
        self.refresh_pinned();
        Ok(())
    }

    /// Ends compare mode.
    pub fn unpin(&mut self) {
        if self.pinned.take().is_some() {
            self.version += 1;
        }
    }

    /// Rebuilds the pinned scene for the current description (the library rebuilds what differs),
    /// keeping the old one when nothing it shows changed (so that its render goes on).
    fn refresh_pinned(&mut self) {
        let load_options = self.load_options();
        let Some(p) = &mut self.pinned else { return };
        let mut desc = self.editable.desc().clone();
        if !desc.materials.contains_key(&p.material) {
            p.scene = None;
            return;
        }
        desc.materials.insert(p.material.clone(), p.desc.clone());
        let changed = match &mut p.built {
            Some(built) => built.replace_desc(desc).map(|r| !r.parts().is_empty()),
            None => EditableScene::from_desc_with(&self.name, desc, &self.folder, &load_options).map(|built| {
                p.built = Some(built);
                true
            }),
        };
        match changed {
            Ok(false) if p.scene.is_some() => {}
            Ok(_) => p.scene = p.built.as_ref().map(Built::of),
            Err(_) => p.scene = None,
        }
    }

    /// What the page shows of the session.
    pub fn state(&self) -> Json {
        json!({
            "type": "state",
            "version": self.version,
            "name": self.name,
            "file": self.file.as_ref().and_then(|f| f.file_name()).map(|f| f.to_string_lossy()),
            "format": if self.doc.is_json() { "json" } else { "toml" },
            "dirty": self.on_disk.as_deref() != Some(self.doc.text().as_str()),
            "can_undo": !self.undo.is_empty(),
            "can_redo": !self.redo.is_empty(),
            "desc": serde_json::to_value(self.desc()).unwrap_or(Json::Null),
            "text": self.doc.text(),
            "pinned": self.pinned.as_ref().map(|p| json!({
                "material": p.material,
                "desc": serde_json::to_value(&p.desc).unwrap_or(Json::Null),
                "renders": p.scene.is_some(),
            })),
            "warnings": self.scene.scene.warnings,
        })
    }
}

fn is_material(table: &Key) -> bool {
    matches!(table.0.as_slice(), [Segment::Key(m), Segment::Key(_)] if m == "materials")
}

fn child(table: &Key, name: &str) -> Key {
    let mut k = table.0.clone();
    k.push(Segment::Key(name.to_owned()));
    Key(k)
}

/// The field `key` of `table`, or of the fields every such table takes.
fn field(table: &Table, common: &'static [schema::Field], key: &str) -> Option<&'static schema::Field> {
    let fields: &'static [schema::Field] = table.fields;
    fields.iter().chain(common).find(|f| f.key == key)
}

/// Removes from the material or light table `table` the fields whose condition no longer holds
/// (`sigma` once `model` is `"eon"`, `specular_color` without `base_color`).
fn prune(doc: &mut Document, table: &Key) {
    let Some(Json::String(kind)) = doc.get_scalar(&child(table, "type")) else { return };
    let Some(t) = schema::material(&kind).or_else(|| schema::light(&kind)) else { return };
    for f in t.fields.iter().chain(schema::schema().material_common) {
        let Some((on, values)) = f.when else { continue };
        let given = doc.get_scalar(&child(table, on)).or_else(|| {
            let default = t.fields.iter().find(|g| g.key == on)?.default?;
            serde_json::to_value(default).ok()
        });
        let applies = match values {
            [] => doc.keys(table).iter().any(|k| k == on),
            values => given.as_ref().and_then(Json::as_str).is_some_and(|v| values.contains(&v)),
        };
        if !applies {
            let _ = doc.set(&child(table, f.key), &Json::Null);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCENE: &str = include_str!("../../../scenes/seed/fig4c-cook-torrance-metal1.toml");

    fn session() -> Session {
        Session::from_text("fig4c.toml".into(), SCENE, SceneFormat::Toml, PathBuf::from(".")).unwrap()
    }

    fn key(k: &str) -> Key {
        Key::parse(k).unwrap()
    }

    #[test]
    fn edits_rebuild_and_undo() {
        let mut s = session();
        let v0 = s.version();
        s.edit(&key("materials.sphere.roughness"), &json!(0.6), None).unwrap();
        assert!(s.version() > v0);
        assert!(s.state()["text"].as_str().unwrap().contains("roughness = 0.6               # sigma"));
        let e = s.edit(&key("materials.sphere.roughness"), &json!(1.5), None).unwrap_err();
        assert!(e.starts_with("fig4c.toml:30:"), "the builder's message, located in the edited text: {e}");
        assert!(e.contains("materials.sphere.roughness") && e.contains("help:"), "{e}");
        assert!(s.undo().unwrap());
        assert!(s.state()["text"].as_str().unwrap().contains("roughness = 0.3"));
        assert!(!s.undo().unwrap());
        assert!(s.redo().unwrap());
        assert!(s.state()["text"].as_str().unwrap().contains("roughness = 0.6"));
    }

    /// The edits of one drag are one undo step.
    #[test]
    fn gestures_are_one_step() {
        let mut s = session();
        for r in [0.4, 0.5, 0.6] {
            s.edit(&key("materials.sphere.roughness"), &json!(r), Some(7)).unwrap();
        }
        s.undo().unwrap();
        assert!(s.state()["text"].as_str().unwrap().contains("roughness = 0.3"));
        assert!(!s.state()["can_undo"].as_bool().unwrap());
    }

    #[test]
    fn types_and_models_keep_what_applies() {
        let mut s = session();
        s.edit(&key("materials.sphere.type"), &json!("conductor"), None).unwrap();
        assert!(s.state()["text"].as_str().unwrap().contains("metal = \"gold\""));
        s.undo().unwrap();
        s.edit(&key("materials.red.type"), &json!("oren-nayar"), None).unwrap();
        s.edit(&key("materials.red.sigma"), &json!(0.4), None).unwrap();
        s.edit(&key("materials.red.model"), &json!("eon"), None).unwrap();
        let text = s.state()["text"].as_str().unwrap().to_owned();
        assert!(text.contains("model = \"eon\"") && !text.contains("sigma ="), "{text}");
        assert!(text.contains("reflectance = [1, 0, 0]"), "{text}");
        s.edit(&key("materials.sphere.type"), &json!("metal-rough"), None).unwrap();
        let d = &s.desc().materials["sphere"].model;
        assert!(matches!(d, reflet::scene::desc::MaterialDesc::MetalRough { .. }), "{d:?}");
    }

    #[test]
    fn strings_are_choices_only() {
        let mut s = session();
        assert!(s.edit(&key("materials.sphere.geometry"), &json!("schlick-ggx"), None).is_ok());
        assert!(
            s.edit(&key("materials.sphere.geometry"), &json!("beckmann"), None).unwrap_err().contains("not one of")
        );
        assert!(s.edit(&key("materials.sphere.diffuse"), &json!("/etc/passwd"), None).unwrap_err().contains("numbers"));
        assert!(s.edit(&key("objects[0].shape"), &json!({"type": "mesh", "file": "x.obj"}), None).is_err());
        assert!(s.edit(&key("render.display"), &json!("srgb"), None).is_ok());
    }

    /// A scene whose mesh lies outside its folder is refused unless the session allows it
    /// (`reflet serve --allow-outside`); allowed, every later build reads it too: a light's edit
    /// (a rebuild that checks the mesh's bytes), a pinned material's scene, Save as.
    #[test]
    fn files_outside_the_folder_need_allow_outside_in_every_rebuild() {
        let root = std::env::temp_dir().join(format!("reflet-serve-outside-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(root.join("scene")).unwrap();
        std::fs::write(root.join("tri.obj"), "v -1 -1 3\nv 1 -1 3\nv 0 1 3\nf 1 2 3\n").unwrap();
        let text = SCENE.replace(
            "shape = { type = \"sphere\", center = [0, 0, 3], radius = 1 }",
            "shape = { type = \"mesh\", file = \"../tri.obj\" }",
        );
        let path = root.join("scene/s.toml");
        std::fs::write(&path, &text).unwrap();
        let refused = Session::open(&path).err().expect("a mesh outside the folder is refused");
        assert!(refused.contains("outside the scene's folder") && refused.contains("--allow-outside"), "{refused}");
        let mut s = Session::open_with(&path, true).unwrap_or_else(|e| panic!("{e}"));
        assert!(matches!(s.scene().scene.objects[0].shape, reflet::geometry::Shape::Mesh(_)));
        s.edit(&key("lights[0].intensity"), &json!([30, 30, 30]), None).unwrap();
        s.pin("sphere").unwrap();
        s.edit(&key("materials.sphere.roughness"), &json!(0.7), None).unwrap();
        assert!(s.pinned().unwrap().scene.is_some(), "the pinned scene builds");
        s.save_as("copy.toml", false).unwrap();
        assert!(s.scene().scene.inputs.iter().any(|id| id.path.ends_with("tri.obj")), "the mesh is an input");
        std::fs::remove_dir_all(&root).unwrap();
    }

    /// A material or camera edit is made in place: the mesh is neither read again (its file may be gone)
    /// nor copied, and the scene is the one a fresh load of the edited file gives.
    #[test]
    fn edits_rebuild_only_what_changed() {
        let folder = std::env::temp_dir().join(format!("reflet-serve-session-{}", std::process::id()));
        std::fs::create_dir_all(&folder).unwrap();
        std::fs::write(folder.join("tri.obj"), "v -1 -1 3\nv 1 -1 3\nv 0 1 3\nf 1 2 3\n").unwrap();
        let text = SCENE.replace(
            "shape = { type = \"sphere\", center = [0, 0, 3], radius = 1 }",
            "shape = { type = \"mesh\", file = \"tri.obj\" }",
        );
        let path = folder.join("scene.toml");
        std::fs::write(&path, &text).unwrap();
        let mut s = Session::open(&path).unwrap();
        let mesh = |s: &Session| match &s.scene().scene.objects[0].shape {
            reflet::geometry::Shape::Mesh(m) => m.clone(),
            other => panic!("{other:?}"),
        };
        let before = mesh(&s);
        std::fs::remove_file(folder.join("tri.obj")).unwrap();
        s.edit(&key("materials.sphere.roughness"), &json!(0.7), None).unwrap();
        s.edit(&key("camera.fov_y"), &json!(45), None).unwrap();
        assert!(Arc::ptr_eq(&before, &mesh(&s)), "the mesh was built again");
        std::fs::write(folder.join("tri.obj"), "v -1 -1 3\nv 1 -1 3\nv 0 1 3\nf 1 2 3\n").unwrap();
        let (fresh, _) =
            load::load_str_in("scene.toml", &s.doc.text(), SceneFormat::Toml, &Overrides::default(), &folder).unwrap();
        assert_eq!(format!("{:?}", s.scene().scene.materials), format!("{:?}", fresh.materials));
        assert_eq!(format!("{:?}", s.scene().scene.camera), format!("{:?}", fresh.camera));
        // An edit that changes nothing (the value it already has) keeps the scene, and its render.
        let scene = s.scene();
        s.edit(&key("materials.sphere.roughness"), &json!(0.7), None).unwrap();
        assert!(Arc::ptr_eq(&scene, &s.scene()));
        std::fs::remove_dir_all(&folder).unwrap();
    }

    #[test]
    fn pinned_scenes_follow_the_rest() {
        let mut s = session();
        s.pin("sphere").unwrap();
        let first = s.pinned().unwrap().scene.clone().unwrap();
        s.edit(&key("materials.sphere.roughness"), &json!(0.8), None).unwrap();
        assert!(Arc::ptr_eq(&first, s.pinned().unwrap().scene.as_ref().unwrap()), "the pinned scene did not change");
        s.edit(&key("lights[0].intensity"), &json!([30, 30, 30]), None).unwrap();
        assert!(!Arc::ptr_eq(&first, s.pinned().unwrap().scene.as_ref().unwrap()));
        assert!(s.pin("nothing").is_err());
    }
}
