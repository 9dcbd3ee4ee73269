//! A scene's parameters by name, and edits that rebuild only what they change.
//!
//! Every value of a scene file has a stable key that names the file's own fields, written as TOML
//! would: `materials.gold.roughness`, `lights[0].intensity`, `camera.position`, `render.spp`,
//! `objects[2].shape.center` (a name that is not a bare TOML key is quoted: `materials."my gold".roughness`).
//! [`parameters`] lists them with their values as JSON values ([`Value`]), the schema of a JSON scene
//! file; [`EditableScene::update`] sets some of them and rebuilds the scene.
//!
//! An edit is read and validated by the same code as the file: the description is deserialised again
//! (so a value of the wrong type, or a key the format does not have, gets serde's message and the
//! loader's hint) and built by the same builder, with the same errors, each naming the key. An update is
//! all or nothing: on an error the scene is as before.
//!
//! What is rebuilt: the render settings, the camera, the integrator and the untextured materials whose
//! emission does not change are rebuilt in place (nothing else is touched, no file is read); any other
//! edit rebuilds the scene from its description, reusing every mesh, texture and environment image
//! already read ([`Assets`]). Either way the scene is the one a fresh load of the edited file gives.

use super::Scene;
use super::build::{self, Assets};
use super::desc::{SceneDesc, SceneMaterialDesc, ShapeDesc};
use super::error::{BuildError, FieldPath, PathSegment, SceneError, closest};
use super::load::{self, LoadOptions, Overrides, SceneFormat};
use crate::io::Inputs;
use crate::settings::RenderSettings;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A parameter's value: a number, string, boolean, array or table, as a JSON scene file writes it.
pub type Value = serde_json::Value;

/// The description as a [`Value`], numbers written as the file's `f32`s print (`0.3`, not
/// `0.30000001192092896`).
pub fn to_value(desc: &SceneDesc) -> Value {
    let text = serde_json::to_string(desc).expect("a description always serialises");
    serde_json::from_str(&text).expect("serde_json reads what it writes")
}

/// Reads a description from a [`Value`] with a scene file's schema; errors name the key (`name` stands
/// for the file).
pub fn from_value(name: &str, value: &Value) -> Result<SceneDesc, SceneError> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner().to_string();
        let help = load::help_for_parse(&inner);
        let message = if path.is_empty() || path == "." { inner } else { format!("{path}: {inner}") };
        SceneError { file: name.to_owned(), location: None, help, message }
    })
}

/// The loader's hint for a serde message about a value (`did you mean …`, what the format takes).
pub fn help_for(message: &str) -> Option<String> {
    let inner = message.rsplit_once(": ").map_or(message, |(_, m)| m);
    load::help_for_parse(inner).or_else(|| load::help_for_parse(message))
}

/// `true` for a key TOML writes without quotes.
fn is_bare(key: &str) -> bool {
    !key.is_empty() && key.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
}

/// The key of `path`: `materials.gold.roughness`, `lights[0].intensity`.
pub fn key_of(path: &FieldPath) -> String {
    let mut out = String::new();
    for (i, seg) in path.0.iter().enumerate() {
        match seg {
            PathSegment::Key(k) => {
                if i > 0 {
                    out.push('.');
                }
                if is_bare(k) {
                    out.push_str(k);
                } else {
                    out.push('"');
                    for c in k.chars() {
                        match c {
                            '"' => out.push_str("\\\""),
                            '\\' => out.push_str("\\\\"),
                            c if c.is_control() => {
                                let _ = write!(out, "\\u{:04x}", c as u32);
                            }
                            c => out.push(c),
                        }
                    }
                    out.push('"');
                }
            }
            PathSegment::Index(n) => {
                let _ = write!(out, "[{n}]");
            }
        }
    }
    out
}

/// The path a key names; the error says what is wrong with it.
pub fn parse_key(key: &str) -> Result<FieldPath, String> {
    let mut segments = Vec::new();
    let mut chars = key.chars().peekable();
    let mut expect_key = true;
    while let Some(&c) = chars.peek() {
        match c {
            '[' => {
                chars.next();
                let digits: String = std::iter::from_fn(|| chars.next_if(char::is_ascii_digit)).collect();
                if chars.next() != Some(']') || digits.is_empty() {
                    return Err("an index is written [N], N a number from 0".into());
                }
                let index = digits.parse().map_err(|_| "the index is too large".to_owned())?;
                segments.push(PathSegment::Index(index));
                expect_key = false;
            }
            '.' if !expect_key => {
                chars.next();
                expect_key = true;
            }
            '"' if expect_key => {
                chars.next();
                let mut k = String::new();
                loop {
                    match chars.next() {
                        Some('"') => break,
                        Some('\\') => match chars.next() {
                            Some('u') => {
                                let hex: String = (0..4).filter_map(|_| chars.next()).collect();
                                let c = u32::from_str_radix(&hex, 16).ok().and_then(char::from_u32);
                                k.push(c.ok_or_else(|| "a \\u escape takes four hex digits".to_owned())?);
                            }
                            Some(c) => k.push(c),
                            None => return Err("the quoted name is not closed".into()),
                        },
                        Some(c) => k.push(c),
                        None => return Err("the quoted name is not closed".into()),
                    }
                }
                segments.push(PathSegment::Key(k));
                expect_key = false;
            }
            _ if expect_key => {
                let k: String =
                    std::iter::from_fn(|| chars.next_if(|c| c.is_ascii_alphanumeric() || *c == '_' || *c == '-'))
                        .collect();
                if k.is_empty() {
                    return Err(format!("unexpected `{c}`: names are letters, digits, _ and -, or quoted"));
                }
                segments.push(PathSegment::Key(k));
                expect_key = false;
            }
            _ => return Err(format!("unexpected `{c}` after a name: names are joined by `.`")),
        }
    }
    if segments.is_empty() || expect_key {
        return Err("the key is empty or ends with `.`".into());
    }
    if !matches!(segments[0], PathSegment::Key(_)) {
        return Err("a key starts with a table's name (render, camera, materials, objects, lights, info)".into());
    }
    Ok(FieldPath(segments))
}

/// Whether a value is a leaf parameter: a scalar, or an array of numbers (a vector, a colour) or of
/// arrays of numbers (a matrix, a triangle's vertices).
fn is_leaf(v: &Value) -> bool {
    match v {
        Value::Object(_) => false,
        Value::Array(a) => a.iter().all(|x| !x.is_object() && (!x.is_array() || is_leaf(x))),
        _ => true,
    }
}

/// Every parameter of `desc`, in the order of the description, with its value.
pub fn parameters(desc: &SceneDesc) -> Vec<(String, Value)> {
    fn walk(path: &mut Vec<PathSegment>, v: &Value, out: &mut Vec<(String, Value)>) {
        if is_leaf(v) {
            out.push((key_of(&FieldPath(path.clone())), v.clone()));
            return;
        }
        match v {
            Value::Object(map) => {
                for (k, x) in map {
                    path.push(PathSegment::Key(k.clone()));
                    walk(path, x, out);
                    path.pop();
                }
            }
            Value::Array(items) => {
                for (i, x) in items.iter().enumerate() {
                    path.push(PathSegment::Index(i));
                    walk(path, x, out);
                    path.pop();
                }
            }
            _ => unreachable!("scalars are leaves"),
        }
    }
    let mut out = Vec::new();
    walk(&mut Vec::new(), &to_value(desc), &mut out);
    out
}

/// The value at `path` in `root`.
fn value_at<'v>(root: &'v Value, path: &FieldPath) -> Option<&'v Value> {
    path.0.iter().try_fold(root, |v, seg| match seg {
        PathSegment::Key(k) => v.get(k.as_str()),
        PathSegment::Index(i) => v.get(*i),
    })
}

/// Why a key names nothing in `root`, with the nearest names of the deepest table it reaches.
fn unknown_key(name: &str, key: &str, root: &Value, path: &FieldPath) -> SceneError {
    let mut at = root;
    let mut reached = FieldPath::default();
    for seg in &path.0 {
        let next = match seg {
            PathSegment::Key(k) => at.get(k.as_str()),
            PathSegment::Index(i) => at.get(*i),
        };
        match next {
            Some(v) => {
                reached.0.push(seg.clone());
                at = v;
            }
            None => {
                let help = match (seg, at) {
                    (PathSegment::Key(k), Value::Object(map)) => match closest(k, map.keys().map(String::as_str)) {
                        Some(near) => format!("did you mean `{}`?", key_of(&reached.at(&near))),
                        None => format!(
                            "{} has: {}",
                            if reached.0.is_empty() { "the scene".to_owned() } else { key_of(&reached) },
                            map.keys().cloned().collect::<Vec<_>>().join(", ")
                        ),
                    },
                    (PathSegment::Index(_), Value::Array(items)) => match items.len() {
                        0 => format!("{} is empty", key_of(&reached)),
                        1 => format!("{} has one entry, [0]", key_of(&reached)),
                        n => format!("{} has {n} entries, [0] to [{}]", key_of(&reached), n - 1),
                    },
                    _ => "scene.parameters() lists every key".to_owned(),
                };
                return SceneError {
                    file: name.to_owned(),
                    location: None,
                    message: format!("{key}: no such parameter"),
                    help: Some(help),
                };
            }
        }
    }
    unreachable!("the whole path was found")
}

/// The value of the parameter `key` of `desc`; `name` stands for the file in errors.
pub fn get(name: &str, desc: &SceneDesc, key: &str) -> Result<Value, SceneError> {
    let path = bad_key(name, key, parse_key(key))?;
    let root = to_value(desc);
    value_at(&root, &path).cloned().ok_or_else(|| unknown_key(name, key, &root, &path))
}

fn bad_key(name: &str, key: &str, parsed: Result<FieldPath, String>) -> Result<FieldPath, SceneError> {
    parsed.map_err(|why| SceneError {
        file: name.to_owned(),
        location: None,
        message: format!("{key:?} is not a parameter key: {why}"),
        help: Some("keys name the file's fields, e.g. materials.gold.roughness, lights[0].intensity".into()),
    })
}

/// `desc` with the parameters `changes` set, each read as the file's value would be (serde's errors,
/// naming the key). A key may name a field the description leaves at its default (`objects[0].transform`,
/// `materials.gold.diffuse_sigma`) as long as the table holding it exists; a whole table may be set too
/// (`materials.gold` to another material, `render.integrator` to `"path"`).
pub fn apply(name: &str, desc: &SceneDesc, changes: &[(String, Value)]) -> Result<SceneDesc, SceneError> {
    let mut root = to_value(desc);
    let mut out = desc.clone();
    for (key, value) in changes {
        let path = bad_key(name, key, parse_key(key))?;
        let (last, parent) = path.0.split_last().expect("keys are not empty");
        let parent_path = FieldPath(parent.to_vec());
        let Some(holder) = value_at(&root, &parent_path) else {
            return Err(unknown_key(name, key, &root, &path));
        };
        let ok = match (last, holder) {
            (PathSegment::Key(_), Value::Object(_)) => true,
            (PathSegment::Index(i), Value::Array(items)) => *i < items.len(),
            _ => false,
        };
        if !ok {
            return Err(unknown_key(name, key, &root, &path));
        }
        let mut edited = root.clone();
        let slot = parent.iter().fold(&mut edited, |v, seg| match seg {
            PathSegment::Key(k) => &mut v[k.as_str()],
            PathSegment::Index(i) => &mut v[*i],
        });
        match last {
            PathSegment::Key(k) => {
                slot.as_object_mut().expect("checked above").insert(k.clone(), value.clone());
            }
            PathSegment::Index(i) => slot[*i] = value.clone(),
        }
        out = from_value(name, &edited).map_err(|mut e| {
            // serde names the table it was reading; the key set is what to fix.
            let inner =
                e.message.split_once(": ").filter(|(p, _)| !p.contains(' ')).map_or(e.message.as_str(), |x| x.1);
            e.message = format!("{key}: {inner}");
            e
        })?;
        root = edited;
    }
    Ok(out)
}

/// What an [`EditableScene::update`] rebuilt.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Rebuilt {
    /// The whole scene was built again from its description (reusing the files already read).
    pub scene: bool,
    /// In place: the render settings.
    pub settings: bool,
    /// In place: the camera.
    pub camera: bool,
    /// In place: the integrator.
    pub integrator: bool,
    /// In place: these materials, by name.
    pub materials: Vec<String>,
}

impl Rebuilt {
    /// The parts, as short names (`"scene"`, `"settings"`, `"camera"`, `"integrator"`,
    /// `"materials.NAME"`); empty when nothing changed.
    pub fn parts(&self) -> Vec<String> {
        let mut out = Vec::new();
        for (on, part) in [(self.scene, "scene"), (self.settings, "settings"), (self.camera, "camera")] {
            if on {
                out.push(part.to_owned());
            }
        }
        if self.integrator {
            out.push("integrator".to_owned());
        }
        out.extend(self.materials.iter().map(|m| key_of(&FieldPath::key("materials").at(m))));
        out
    }
}

/// A scene with its description, kept together so that parameters can be read and set by key and the
/// scene rebuilt from them (see the module's documentation).
#[derive(Debug)]
pub struct EditableScene {
    name: String,
    base_dir: PathBuf,
    desc: SceneDesc,
    scene: Scene,
    settings: RenderSettings,
    assets: Assets,
    /// Whether its files may lie outside `base_dir` (`--allow-outside`), for every rebuild.
    allow_outside: bool,
    /// The scene file and its includes, when read from files: among every rebuild's `Scene::inputs`.
    files: Vec<crate::io::FileId>,
}

impl EditableScene {
    /// Reads, parses and builds the scene file at `path`, as [`load::load_file`] does.
    pub fn load_file(path: &Path, overrides: &Overrides) -> Result<Self, SceneError> {
        Self::load_file_with(path, &LoadOptions::with_overrides(*overrides))
    }

    /// Reads, parses and builds the scene file at `path`, as [`load::load_file_with`] does; rebuilds
    /// read its files under the same rule (inside its folder unless `options.allow_outside`).
    pub fn load_file_with(path: &Path, options: &LoadOptions) -> Result<Self, SceneError> {
        let inputs = options.inputs(crate::io::folder_of(path));
        let parsed = load::read_file_with(path, &inputs)?;
        let mut assets = Assets::default();
        let (desc, scene, settings) = parsed.build_with(&options.overrides, &inputs, &mut assets)?;
        let (allow_outside, files) = (options.allow_outside, parsed.files);
        let (name, base_dir) = (parsed.name, parsed.base_dir);
        Ok(EditableScene { name, base_dir, desc, scene, settings, assets, allow_outside, files })
    }

    /// Parses and builds a scene from its text, files looked for relative to `base_dir`.
    pub fn from_text(
        name: &str,
        text: &str,
        format: SceneFormat,
        overrides: &Overrides,
        base_dir: &Path,
    ) -> Result<Self, SceneError> {
        Self::from_text_with(name, text, format, &LoadOptions::with_overrides(*overrides), base_dir)
    }

    /// [`EditableScene::from_text`] under `options` (its files outside `base_dir` if they allow it).
    pub fn from_text_with(
        name: &str,
        text: &str,
        format: SceneFormat,
        options: &LoadOptions,
        base_dir: &Path,
    ) -> Result<Self, SceneError> {
        let parsed = load::Parsed {
            mitsuba_warnings: None,
            name: name.to_owned(),
            desc: load::parse(name, text, format)?,
            text: text.to_owned(),
            format,
            base_dir: base_dir.to_owned(),
            files: Vec::new(),
        };
        let mut assets = Assets::default();
        let inputs = options.inputs(base_dir);
        let (desc, scene, settings) = parsed.build_with(&options.overrides, &inputs, &mut assets)?;
        let (name, base_dir, allow_outside) = (name.to_owned(), base_dir.to_owned(), options.allow_outside);
        Ok(EditableScene { name, base_dir, desc, scene, settings, assets, allow_outside, files: Vec::new() })
    }

    /// Builds a scene from its description; `name` stands for the file in errors.
    pub fn from_desc(name: &str, desc: SceneDesc, base_dir: &Path) -> Result<Self, SceneError> {
        Self::from_desc_with(name, desc, base_dir, &LoadOptions::default())
    }

    /// [`EditableScene::from_desc`] under `options`: their overrides applied, its files outside
    /// `base_dir` read (now and in every rebuild) only if they allow it.
    pub fn from_desc_with(
        name: &str,
        mut desc: SceneDesc,
        base_dir: &Path,
        options: &LoadOptions,
    ) -> Result<Self, SceneError> {
        options.overrides.apply(&mut desc);
        let mut assets = Assets::default();
        let inputs = options.inputs(base_dir);
        let (mut scene, settings) =
            build::build_with(&desc, base_dir, &inputs, &mut assets).map_err(|e| located(name, e))?;
        scene.inputs = inputs.files_read();
        let (name, base_dir, allow_outside) = (name.to_owned(), base_dir.to_owned(), options.allow_outside);
        Ok(EditableScene { name, base_dir, desc, scene, settings, assets, allow_outside, files: Vec::new() })
    }

    /// How a rebuild reads the scene's files.
    fn inputs(&self) -> Inputs {
        Inputs::new(&self.base_dir).allow_outside(self.allow_outside)
    }

    /// Whether its files may lie outside its folder (`--allow-outside`), in this build and every rebuild.
    pub fn outside_allowed(&self) -> bool {
        self.allow_outside
    }

    /// The name errors give for the file.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The folder files are looked for in.
    pub fn base_dir(&self) -> &Path {
        &self.base_dir
    }

    /// The runtime scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// How the description asks to render it (with the integrator).
    pub fn settings(&self) -> &RenderSettings {
        &self.settings
    }

    /// The description it was built from.
    pub fn desc(&self) -> &SceneDesc {
        &self.desc
    }

    /// Every parameter with its value ([`parameters`]).
    pub fn parameters(&self) -> Vec<(String, Value)> {
        parameters(&self.desc)
    }

    /// One parameter's value ([`get`]).
    pub fn get(&self, key: &str) -> Result<Value, SceneError> {
        get(&self.name, &self.desc, key)
    }

    /// The scene's render settings with `spp` and `seed` replaced where given, validated as the file's
    /// (errors name `render.spp`, `render.seed`): for a render that overrides them once, as the command
    /// line's `--spp` and `--seed` do, without editing the scene.
    pub fn settings_with(&self, spp: Option<u32>, seed: Option<u64>) -> Result<RenderSettings, SceneError> {
        let mut render = self.desc.render.clone();
        render.spp = spp.unwrap_or(render.spp);
        render.seed = seed.unwrap_or(render.seed);
        Ok(build::render_parts(&render).map_err(|e| located(&self.name, e))?.settings)
    }

    /// Sets the parameters `changes` and rebuilds what they change; on an error nothing changes.
    pub fn update(&mut self, changes: &[(String, Value)]) -> Result<Rebuilt, SceneError> {
        let desc = apply(&self.name, &self.desc, changes)?;
        self.replace_desc(desc)
    }

    /// Replaces the whole description (a scene edited as a whole, e.g. by a form) and rebuilds what
    /// differs, as [`EditableScene::update`] does.
    pub fn replace_desc(&mut self, desc: SceneDesc) -> Result<Rebuilt, SceneError> {
        if desc == self.desc {
            return Ok(Rebuilt::default());
        }
        let rebuilt = match self.in_place(&desc) {
            Some(result) => result?,
            None => {
                let inputs = self.inputs();
                self.files.iter().for_each(|id| inputs.remember(id.clone()));
                (self.scene, self.settings) = build::build_with(&desc, &self.base_dir, &inputs, &mut self.assets)
                    .map_err(|e| located(&self.name, e))?;
                self.scene.inputs = inputs.files_read();
                Rebuilt { scene: true, ..Rebuilt::default() }
            }
        };
        self.desc = desc;
        Ok(rebuilt)
    }

    /// The in-place rebuild of `self.scene` into `new`'s, if the edit allows one (`None`: rebuild it
    /// all). Nothing is changed on an error.
    fn in_place(&mut self, new: &SceneDesc) -> Option<Result<Rebuilt, SceneError>> {
        let old = &self.desc;
        if new.objects != old.objects || new.lights != old.lights || !same_keys(&new.materials, &old.materials) {
            return None;
        }
        // A glTF file's camera replaces [camera] (with the image's aspect): leave that to the builder.
        if new.objects.iter().any(|o| matches!(o.shape, ShapeDesc::GltfScene { camera: true, .. })) {
            return None;
        }
        let file_hashes = self.assets.last_file_hashes?;
        let mut changed = Vec::new();
        for (i, (name, m)) in new.materials.iter().enumerate() {
            let before = &old.materials[name];
            if m == before {
                continue;
            }
            if m.emission != before.emission || m.two_sided != before.two_sided || reads_files(m) || reads_files(before)
            {
                return None;
            }
            changed.push((i, name));
        }
        Some(self.rebuild_in_place(new, &changed, file_hashes))
    }

    fn rebuild_in_place(
        &mut self,
        new: &SceneDesc,
        changed: &[(usize, &String)],
        file_hashes: (u64, u64),
    ) -> Result<Rebuilt, SceneError> {
        let err = |e: BuildError| located(&self.name, e);
        let old = &self.desc;
        // Everything is built before anything is replaced, so that an error changes nothing.
        let render = build::render_parts(&new.render).map_err(err)?;
        let size_changed = (new.render.width, new.render.height) != (old.render.width, old.render.height);
        let camera = if new.camera != old.camera || size_changed {
            Some(build::camera_of(&new.camera, &render.settings).map_err(err)?)
        } else {
            None
        };
        let mut materials = Vec::with_capacity(changed.len());
        for &(i, material) in changed {
            let path = FieldPath::key("materials").at(material);
            materials
                .push((i, build::constant_material(material, &path, &new.materials[material].model).map_err(err)?));
        }
        let scene = &mut self.scene;
        let settings = &mut self.settings;
        let rebuilt = Rebuilt {
            scene: false,
            // (The integrator is among the settings, but reported on its own.)
            settings: RenderSettings { integrator: render.settings.integrator, ..*settings } != render.settings
                || scene.background != render.background,
            camera: camera.is_some(),
            integrator: settings.integrator != render.settings.integrator,
            materials: changed.iter().map(|(_, m)| (*m).clone()).collect(),
        };
        *settings = render.settings;
        scene.background = render.background;
        if let Some(c) = camera {
            scene.camera = c;
        }
        for (i, m) in materials {
            scene.materials[i] = m;
        }
        scene.info = new.info.clone();
        scene.content_hash = build::scene_hash(new, file_hashes, &scene.lights);
        Ok(rebuilt)
    }
}

/// Whether a material has a texture or a normal map (which the builder reads from files): any table
/// among its values, or a string other than the names of its model's options.
fn reads_files(m: &SceneMaterialDesc) -> bool {
    const NAMES: [&str; 5] = ["type", "model", "metal", "specular_form", "geometry"];
    fn texture_like(v: &Value) -> bool {
        match v {
            Value::String(_) | Value::Object(_) => true,
            Value::Array(a) => a.iter().any(texture_like),
            _ => false,
        }
    }
    let v = serde_json::to_value(&m.model).expect("a material always serialises");
    v.as_object().is_none_or(|map| map.iter().any(|(k, x)| !NAMES.contains(&k.as_str()) && texture_like(x)))
}

fn same_keys<V>(a: &std::collections::BTreeMap<String, V>, b: &std::collections::BTreeMap<String, V>) -> bool {
    a.len() == b.len() && a.keys().zip(b.keys()).all(|(x, y)| x == y)
}

/// A build error as a scene error of `name`, its path written as a key.
fn located(name: &str, e: BuildError) -> SceneError {
    SceneError {
        file: name.to_owned(),
        location: None,
        message: format!("{}: {}", key_of(&e.path), e.message),
        help: Some(e.help),
    }
}
