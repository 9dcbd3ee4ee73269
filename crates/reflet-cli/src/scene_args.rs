//! How `render`, `check` and `convert` read a scene: TOML, JSON, or Mitsuba 3 XML with its options.

use clap::Args;
use reflet::RenderSettings;
use reflet::scene::import::mitsuba::{self, Options};
use reflet::scene::{LoadOptions, Scene, SceneError};
use std::path::Path;

/// How scene files are read: where their files may lie, and the options of Mitsuba scene files (`.xml`).
#[derive(Args, Clone, Debug, Default)]
pub struct MitsubaArgs {
    /// Mitsuba scenes: give the scene's `$NAME` this value (before its <default>s); repeatable.
    #[arg(long = "define", short = 'D', value_name = "NAME=VALUE", value_parser = parse_define)]
    pub defines: Vec<(String, String)>,
    /// Mitsuba scenes: render what reflet can, with one warning per construct it cannot (saying what the
    /// image lacks), instead of refusing the scene.
    #[arg(long)]
    pub lenient: bool,
    /// Let the scene read files outside its folder (absolute paths, `..` beyond it, links leading out;
    /// a Mitsuba scene's includes too). By default every file a scene names must lie inside the scene
    /// file's folder.
    #[arg(long)]
    pub allow_outside: bool,
}

impl MitsubaArgs {
    /// The library's options.
    pub fn options(&self) -> Options {
        Options { defines: self.defines.clone(), lenient: self.lenient, allow_outside: self.allow_outside }
    }
}

fn parse_define(s: &str) -> Result<(String, String), String> {
    match s.split_once('=') {
        Some((k, v)) if !k.is_empty() && k.chars().all(|c| c.is_alphanumeric() || c == '_') => {
            Ok((k.to_owned(), v.to_owned()))
        }
        _ => Err(format!("`{s}` is not NAME=VALUE (a name of letters, digits and _)")),
    }
}

/// Reads and builds the scene at `path`, whatever its format: the scene, its render settings and the AOVs
/// a Mitsuba scene asks for.
/// (A Mitsuba scene is read with `options`' overrides and `args`; the memory limit and cancellation
/// apply to TOML and JSON scenes.)
pub fn load(
    path: &Path,
    options: &LoadOptions,
    args: &MitsubaArgs,
) -> Result<(Scene, RenderSettings, Vec<String>), SceneError> {
    if mitsuba::is_mitsuba(path) {
        mitsuba::load_file(path, &options.overrides, &args.options())
    } else {
        let options = LoadOptions { allow_outside: options.allow_outside || args.allow_outside, ..options.clone() };
        let (scene, settings) = reflet::scene::load_file_with(path, &options)?;
        Ok((scene, settings, Vec::new()))
    }
}
