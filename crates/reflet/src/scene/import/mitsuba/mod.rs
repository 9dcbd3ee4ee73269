//! Mitsuba 3 scene files (`.xml`) read into the same [`SceneDesc`] a TOML scene file gives.
//!
//! Two layers: [`xml`] reads the grammar (substitution, includes, references, transforms, the upgrade
//! of old files) into plugin nodes, every one located in its file; [`plugins`] maps each plugin to
//! reflet's model, or refuses it with an error naming the file, line and column, the plugin or
//! parameter, and what to do. With [`Options::lenient`] a refusal becomes one warning per construct,
//! saying what the image lacks, and the rest is read. Approximations (a model reflet has in a slightly
//! different form) are always reported as warnings. `docs/mitsuba.md` is the mapping table.
//!
//! Mesh, image and included files are looked for as Mitsuba does (`<path>` folders, then the scene's
//! folder), must lie inside the scene's folder unless [`Options::allow_outside`], and are named in the
//! description relative to the scene's folder.

mod conductors;
mod plugins;
pub mod spectrum;
pub mod xml;

pub use conductors::{CONDUCTORS, conductor};

use crate::scene::SceneError;
use crate::scene::desc::SceneDesc;
use std::path::Path;

/// How a Mitsuba scene is read.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Options {
    /// `$name` values (`--define name=value`), before the file's `<default>`s.
    pub defines: Vec<(String, String)>,
    /// Constructs reflet cannot render become warnings instead of errors.
    pub lenient: bool,
    /// Files may be read outside the scene's folder.
    pub allow_outside: bool,
}

/// A Mitsuba scene read into reflet's description.
#[derive(Clone, Debug, PartialEq)]
pub struct Imported {
    /// The scene, its file names relative to the scene file's folder.
    pub desc: SceneDesc,
    /// Everything the user should know: approximations, and with `lenient` what was dropped.
    pub warnings: Vec<String>,
    /// Auxiliary images the scene's `aov` integrator asks for (`albedo`, `normal`, `depth`).
    pub aovs: Vec<String>,
    /// The files read: the scene file (when read from one) and every file it includes. Meshes and images
    /// are read when the description is built, and recorded then (`Scene::inputs`).
    pub inputs: Vec<crate::io::FileId>,
}

/// Whether a scene file is Mitsuba XML, by its extension.
pub fn is_mitsuba(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("xml"))
}

/// Reads the Mitsuba scene file at `path` (through the same bounded opener as mesh files).
pub fn read_file(path: &Path, options: &Options) -> Result<Imported, SceneError> {
    let name = path.display().to_string();
    let (bytes, id) = super::read_checked(path).map_err(|e| SceneError {
        file: name.clone(),
        location: None,
        message: format!("cannot read the scene file: {}", e.message),
        help: Some("check the path and the file's permissions".into()),
    })?;
    let text = String::from_utf8(bytes).map_err(|e| SceneError {
        file: name.clone(),
        location: None,
        message: format!("the scene file is not UTF-8 text ({e})"),
        help: Some("save it as UTF-8".into()),
    })?;
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let mut imported = read_str(&name, &text, dir, options)?;
    imported.inputs.splice(0..0, id);
    Ok(imported)
}

/// Reads a Mitsuba scene from its text; `name` is used in messages, `dir` is the scene's folder.
pub fn read_str(name: &str, text: &str, dir: &Path, options: &Options) -> Result<Imported, SceneError> {
    let root = if options.allow_outside {
        None
    } else {
        Some(dir.canonicalize().map_err(|e| SceneError {
            file: name.to_owned(),
            location: None,
            message: format!("cannot resolve the scene's folder {}: {e}", dir.display()),
            help: None,
        })?)
    };
    let access = xml::Access { root };
    let doc = xml::parse(name, text, dir, &options.defines, &access)?;
    plugins::map(&doc, dir, &access, options)
}

/// Reads a Mitsuba scene file, applies `overrides` and builds it: the scene, with the import's warnings
/// first among its own, its render settings, and the AOVs its integrator asks for.
pub fn load_file(
    path: &Path,
    overrides: &crate::scene::Overrides,
    options: &Options,
) -> Result<(crate::scene::Scene, crate::settings::RenderSettings, Vec<String>), SceneError> {
    let mut imported = read_file(path, options)?;
    overrides.apply(&mut imported.desc);
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let inputs = crate::io::Inputs::new(dir).allow_outside(options.allow_outside);
    // The scene file and its includes are inputs too: no output may replace them.
    for id in imported.inputs.drain(..) {
        inputs.remember(id);
    }
    let mut assets = crate::scene::build::Assets::default();
    let (mut scene, settings) =
        crate::scene::build::build_with(&imported.desc, dir, &inputs, &mut assets).map_err(|e| SceneError {
            file: path.display().to_string(),
            location: None,
            message: format!("{}: {} (in the scene as converted; `reflet convert` shows it)", e.path, e.message),
            help: Some(e.help),
        })?;
    scene.inputs = inputs.files_read();
    imported.warnings.append(&mut scene.warnings);
    scene.warnings = imported.warnings;
    Ok((scene, settings, imported.aovs))
}
