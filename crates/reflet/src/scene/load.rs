//! Reading scene files (TOML, or JSON with the same schema) into a [`SceneDesc`], and locating errors.

use super::desc::{MaterialDesc, SceneDesc};
use super::error::{BuildError, FieldPath, PathSegment, SceneError, did_you_mean, line_column};
use super::import::mitsuba;
use super::{Scene, build};
use crate::bsdf::Bsdf;
use crate::io::{FileId, InputError, Inputs};
use crate::resources::MemoryBudget;
use crate::settings::RenderSettings;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use toml::de::DeTable;

/// The syntaxes a scene file can be written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SceneFormat {
    /// TOML (`.toml`).
    Toml,
    /// JSON (`.json`), the same schema as TOML.
    Json,
}

impl SceneFormat {
    /// The format for a file name: JSON for `.json`, TOML otherwise.
    pub fn from_path(path: &Path) -> Self {
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("json") => SceneFormat::Json,
            _ => SceneFormat::Toml,
        }
    }
}

/// Settings given on the command line that take precedence over the file's `[render]` table.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Overrides {
    /// `--width`.
    pub width: Option<u32>,
    /// `--height`.
    pub height: Option<u32>,
    /// `--spp`.
    pub spp: Option<u32>,
    /// `--seed`.
    pub seed: Option<u64>,
}

impl Overrides {
    /// Writes the overrides into `desc`.
    pub fn apply(&self, desc: &mut SceneDesc) {
        let r = &mut desc.render;
        r.width = self.width.unwrap_or(r.width);
        r.height = self.height.unwrap_or(r.height);
        r.spp = self.spp.unwrap_or(r.spp);
        r.seed = self.seed.unwrap_or(r.seed);
    }

    /// The command-line flag that set the value at `path`, if one did.
    fn flag_for(&self, path: &FieldPath) -> Option<&'static str> {
        let [PathSegment::Key(table), PathSegment::Key(key), ..] = path.0.as_slice() else { return None };
        if table != "render" {
            return None;
        }
        match key.as_str() {
            "width" if self.width.is_some() => Some("--width"),
            "height" if self.height.is_some() => Some("--height"),
            "spp" if self.spp.is_some() => Some("--spp"),
            "seed" if self.seed.is_some() => Some("--seed"),
            _ => None,
        }
    }
}

/// How a scene file is loaded: the command line's overrides, whether its files may lie outside its
/// folder, how much memory loading may take, and the flag that cancels it.
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// `--width`, `--height`, `--spp`, `--seed`.
    pub overrides: Overrides,
    /// Whether the files the scene names may lie outside its folder (`--allow-outside`).
    pub allow_outside: bool,
    /// The most memory loading may take, in bytes, and where the figure comes from ("--max-memory");
    /// `None`: no limit.
    pub memory_limit: Option<(u64, String)>,
    /// Raised to stop loading (a signal); checked before every file is read.
    pub cancel: Option<Arc<AtomicBool>>,
}

impl LoadOptions {
    /// The default options with `overrides`.
    pub fn with_overrides(overrides: Overrides) -> Self {
        LoadOptions { overrides, ..Default::default() }
    }

    /// The [`Inputs`] of a scene in the folder `dir` under these options.
    pub fn inputs(&self, dir: &Path) -> Inputs {
        let budget = match &self.memory_limit {
            Some((limit, source)) => MemoryBudget::new(*limit, source.clone()),
            None => MemoryBudget::unlimited(),
        };
        let inputs = Inputs::new(dir).allow_outside(self.allow_outside).with_budget(budget);
        match &self.cancel {
            Some(flag) => inputs.with_cancel(flag.clone()),
            None => inputs,
        }
    }
}

/// Bytes of memory that parsing and building a scene take per byte of its text, at most, by format:
/// reserved in the memory budget before parsing, so that a huge scene file is refused with the figure
/// rather than exhausting memory. Measured on scenes of 20 000 and 100 000 spheres (docs/reliability.md):
/// the `toml` crate tokenises the whole text and builds a document tree before deserialising it, a
/// peak of about 51 bytes a byte; JSON is read as it is parsed, about 12 bytes a byte (the scene
/// built).
pub fn parse_bytes_per_byte(format: SceneFormat) -> u64 {
    match format {
        SceneFormat::Toml => 64,
        SceneFormat::Json => 16,
    }
}

/// Reads, parses and builds the scene file at `path`: the scene, and how the file asks to render it. Its
/// files must lie in its folder.
pub fn load_file(path: &Path, overrides: &Overrides) -> Result<(Scene, RenderSettings), SceneError> {
    load_file_with(path, &LoadOptions::with_overrides(*overrides))
}

/// Reads, parses and builds the scene file at `path` under `options`. The scene file must be a
/// regular file (not a FIFO or a device), and so must every file it names; these are looked for
/// relative to the scene file's folder, and must lie inside it unless `options.allow_outside`. The
/// scene's [`Scene::inputs`] lists every file read.
pub fn load_file_with(path: &Path, options: &LoadOptions) -> Result<(Scene, RenderSettings), SceneError> {
    let inputs = options.inputs(folder_of(path));
    let parsed = read_file_with(path, &inputs)?;
    let (_, scene, settings) = parsed.build_with(&options.overrides, &inputs, &mut build::Assets::default())?;
    Ok((scene, settings))
}

/// The folder a scene file's files are looked for in.
fn folder_of(path: &Path) -> &Path {
    path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."))
}

/// What [`Parsed::build`] gives: the description built (overrides applied), the scene, its settings.
pub type Built = (SceneDesc, Scene, RenderSettings);

/// A scene file read and parsed, not yet built: its description, and its text for locating the
/// builder's errors.
#[derive(Clone, Debug)]
pub struct Parsed {
    /// The file's name in messages.
    pub name: String,
    /// The description.
    pub desc: SceneDesc,
    /// The file's text.
    pub text: String,
    /// Its syntax.
    pub format: SceneFormat,
    /// The folder its files are looked for in.
    pub base_dir: std::path::PathBuf,
    /// The scene file itself, when it was read from one, and the files it includes (a Mitsuba scene's
    /// `<include>`s), so that no output replaces them.
    pub files: Vec<FileId>,
    /// For a Mitsuba 3 scene (`.xml`, then `text` is empty): its reader's warnings, put first among the
    /// built scene's; the builder's errors then name fields of the converted description.
    pub mitsuba_warnings: Option<Vec<String>>,
}

impl Parsed {
    /// Builds the description with `overrides` applied, files read through `assets` from inside the
    /// scene's folder; returns the description built, the scene and its render settings. Errors are
    /// located in the file's text.
    pub fn build(&self, overrides: &Overrides, assets: &mut build::Assets) -> Result<Built, SceneError> {
        self.build_with(overrides, &Inputs::new(&self.base_dir), assets)
    }

    /// As [`Parsed::build`], every file read through `inputs`; the scene's [`Scene::inputs`] lists the
    /// scene file and every file read.
    pub fn build_with(
        &self,
        overrides: &Overrides,
        inputs: &Inputs,
        assets: &mut build::Assets,
    ) -> Result<Built, SceneError> {
        for id in &self.files {
            inputs.remember(id.clone());
        }
        let mut desc = self.desc.clone();
        overrides.apply(&mut desc);
        let (mut scene, settings) = build::build_with(&desc, &self.base_dir, inputs, assets).map_err(|e| match self
            .mitsuba_warnings
        {
            Some(_) => SceneError {
                file: self.name.clone(),
                location: None,
                message: format!("{}: {} (in the scene as converted; `reflet convert` shows it)", e.path, e.message),
                help: Some(e.help),
            },
            None => locate(&self.name, &self.text, self.format, overrides, e),
        })?;
        scene.inputs = inputs.files_read();
        if let Some(warnings) = &self.mitsuba_warnings {
            scene.warnings.splice(0..0, warnings.iter().cloned());
        }
        Ok((desc, scene, settings))
    }
}

/// Reads and parses the scene file at `path` (every format reflet reads), without building it.
pub fn read_file(path: &Path) -> Result<Parsed, SceneError> {
    read_file_with(path, &Inputs::new(folder_of(path)))
}

/// As [`read_file`], the file's memory counted in `inputs`' budget: it must be a regular file of UTF-8
/// text.
pub fn read_file_with(path: &Path, inputs: &Inputs) -> Result<Parsed, SceneError> {
    if mitsuba::is_mitsuba(path) {
        return read_mitsuba(path, inputs);
    }
    let name = path.display().to_string();
    let cannot_read = |message: String, help: String| SceneError {
        file: name.clone(),
        location: None,
        message: format!("cannot read the scene file: {message}"),
        help: Some(help),
    };
    let (bytes, id) = crate::io::read_regular(path, inputs.budget()).map_err(|e| match &e {
        InputError::NotFound { .. } => cannot_read(
            "the file does not exist".into(),
            "check the path; run `reflet render` without a scene for the built-in one".into(),
        ),
        InputError::NotRegular { kind, .. } => {
            cannot_read(format!("it is {kind}, not a regular file"), "give the path of a .toml or .json file".into())
        }
        other => cannot_read(other.to_string(), other.help()),
    })?;
    let text = scene_text(&bytes).map_err(|m| cannot_read(m, "save the file as UTF-8 text".into()))?;
    let format = SceneFormat::from_path(path);
    let desc = parse_within(&name, text, format, inputs)?;
    Ok(Parsed {
        name,
        desc,
        text: text.to_owned(),
        format,
        base_dir: folder_of(path).to_owned(),
        files: vec![id],
        mitsuba_warnings: None,
    })
}

/// A Mitsuba 3 scene file read as the library reads it by default: strictly (what reflet cannot render
/// is an error; the CLI's `--lenient` and `--define` go through [`mitsuba::read_file`]), files outside
/// the scene's folder only where `inputs` allow them.
fn read_mitsuba(path: &Path, inputs: &Inputs) -> Result<Parsed, SceneError> {
    let options = mitsuba::Options { allow_outside: inputs.outside_allowed(), ..mitsuba::Options::default() };
    let imported = mitsuba::read_file(path, &options)?;
    Ok(Parsed {
        name: path.display().to_string(),
        desc: imported.desc,
        text: String::new(),
        format: SceneFormat::Toml,
        base_dir: folder_of(path).to_owned(),
        files: imported.inputs,
        mitsuba_warnings: Some(imported.warnings),
    })
}

/// The text of a scene file's bytes: UTF-8, a leading byte-order mark dropped (TOML and JSON alike).
pub fn scene_text(bytes: &[u8]) -> Result<&str, String> {
    let bytes = bytes.strip_prefix("\u{feff}".as_bytes()).unwrap_or(bytes);
    std::str::from_utf8(bytes).map_err(|e| {
        let (line, column) = line_column(&String::from_utf8_lossy(&bytes[..e.valid_up_to()]), e.valid_up_to());
        format!("it is not UTF-8 text (an invalid byte at line {line}, column {column})")
    })
}

/// Parses and builds a scene from its text; `name` is used in error messages, and mesh files are looked
/// for relative to the current directory.
pub fn load_str(
    name: &str,
    text: &str,
    format: SceneFormat,
    overrides: &Overrides,
) -> Result<(Scene, RenderSettings), SceneError> {
    load_str_in(name, text, format, overrides, Path::new("."))
}

/// As [`load_str`], with mesh files looked for relative to `base_dir` (and kept inside it).
pub fn load_str_in(
    name: &str,
    text: &str,
    format: SceneFormat,
    overrides: &Overrides,
    base_dir: &Path,
) -> Result<(Scene, RenderSettings), SceneError> {
    load_str_with(name, text, format, overrides, base_dir, &Inputs::new(base_dir))
}

/// As [`load_str_in`], the files it names read through `inputs`.
pub fn load_str_with(
    name: &str,
    text: &str,
    format: SceneFormat,
    overrides: &Overrides,
    base_dir: &Path,
    inputs: &Inputs,
) -> Result<(Scene, RenderSettings), SceneError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let parsed = Parsed {
        name: name.to_owned(),
        desc: parse_within(name, text, format, inputs)?,
        text: text.to_owned(),
        format,
        base_dir: base_dir.to_owned(),
        files: Vec::new(),
        mitsuba_warnings: None,
    };
    let (_, scene, settings) = parsed.build_with(overrides, inputs, &mut build::Assets::default())?;
    Ok((scene, settings))
}

/// [`parse`], its memory reserved first in `inputs`' budget.
fn parse_within(name: &str, text: &str, format: SceneFormat, inputs: &Inputs) -> Result<SceneDesc, SceneError> {
    let parsing = text.len() as u64 * parse_bytes_per_byte(format);
    inputs.budget().reserve("parsing the scene", parsing).map_err(|e| SceneError {
        file: name.to_owned(),
        location: None,
        message: format!("the scene file is too large: {e}"),
        help: Some("split it, or raise --max-memory".into()),
    })?;
    parse(name, text, format)
}

/// Parses a scene description without building it.
pub fn parse(name: &str, text: &str, format: SceneFormat) -> Result<SceneDesc, SceneError> {
    match format {
        SceneFormat::Toml => toml::from_str(text).map_err(|e| {
            let message = e.message().trim_end().replace('\n', "; ");
            let offset = e.span().map(|span| nested_offset::<SceneDesc>(text, span, &message));
            SceneError {
                file: name.to_owned(),
                location: offset.map(|o| line_column(text, o)),
                help: help_for_parse(&message),
                message,
            }
        }),
        SceneFormat::Json if !text.trim_start().starts_with('{') && !text.trim().is_empty() => {
            let at = text.len() - text.trim_start().len();
            let what = match text.trim_start().chars().next() {
                Some('[') => "an array",
                Some('"') => "a string",
                Some('t' | 'f') => "a boolean",
                Some('n') => "null",
                _ => "a number or not JSON",
            };
            Err(SceneError {
                file: name.to_owned(),
                location: Some(line_column(text, at)),
                message: format!("the scene is {what}; a scene file is one JSON object"),
                help: Some(
                    "write the scene as { \"render\": {…}, \"camera\": {…}, … }, see docs/scene-format.md".into(),
                ),
            })
        }
        SceneFormat::Json => serde_json::from_str(text).map_err(|e| {
            let full = e.to_string();
            let message = full.rsplit_once(" at line ").map_or(full.as_str(), |(m, _)| m).to_owned();
            SceneError {
                file: name.to_owned(),
                location: Some((e.line(), e.column())),
                help: help_for_parse(&message),
                message,
            }
        }),
    }
}

/// What an inline material is parsed inside: `material = { BODY }`.
const INLINE_PREFIX: &str = "material = { ";

/// One material given as the body of a TOML inline table, e.g. `type = "cook-torrance", roughness = 0.3`
/// (braces around it are accepted too), read and built by the same code as a scene file's
/// `[materials.NAME]` table, so it meets the same checks and the same messages. `name` (e.g.
/// `--material`) stands in for the file name in errors, whose line and column are inside `body`.
pub fn inline_material(name: &str, body: &str) -> Result<(MaterialDesc, Bsdf), SceneError> {
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Inline {
        material: MaterialDesc,
    }
    let trimmed = body.trim();
    let (inner, inner_start) = match trimmed.strip_prefix('{').and_then(|t| t.strip_suffix('}')) {
        Some(inner) => (inner, body.find('{').map_or(0, |i| i + 1)),
        None => (body, 0),
    };
    let text = format!("{INLINE_PREFIX}{inner} }}\n");
    let in_body = |offset: usize| {
        let o = offset.saturating_sub(INLINE_PREFIX.len()).min(inner.len());
        line_column(body, inner_start + o)
    };
    let desc = toml::from_str::<Inline>(&text)
        .map_err(|e| {
            let message = e.message().trim_end().replace('\n', "; ");
            let offset = e.span().map(|span| nested_offset::<Inline>(&text, span, &message));
            SceneError { file: name.to_owned(), location: offset.map(in_body), help: help_for_parse(&message), message }
        })?
        .material;
    let bsdf = build::material(&FieldPath::key("material"), &desc).map_err(|e| {
        let location = toml_span(&text, &e.path).map(in_body);
        let field = FieldPath(e.path.0.iter().skip(1).cloned().collect());
        let message = if field.0.is_empty() { e.message } else { format!("{field}: {}", e.message) };
        SceneError { file: name.to_owned(), location, message, help: Some(e.help) }
    })?;
    Ok((desc, bsdf))
}

/// serde reports an error inside a tagged enum (a material, a shape, a light: serde buffers their
/// fields) at the start of its table. A better place to point at, found in that table: the unknown
/// field's key, the unknown variant's value, or the value of the wrong type; else the table.
fn nested_offset<T: serde::de::DeserializeOwned>(text: &str, span: std::ops::Range<usize>, message: &str) -> usize {
    unknown_key_offset(text, span.clone(), message)
        .or_else(|| unknown_variant_offset(text, span.clone(), message))
        .or_else(|| wrong_type_offset::<T>(text, span.clone(), message))
        .unwrap_or(span.start)
}

/// The text of the table starting at `span` (up to the next table header).
fn table_region(text: &str, span: std::ops::Range<usize>) -> Option<&str> {
    let rest = text.get(span.start..)?;
    let first_line_end = rest.find('\n').unwrap_or(rest.len());
    let end =
        rest[first_line_end..].find("\n[").map_or(rest.len(), |i| first_line_end + i).max(span.len().min(rest.len()));
    Some(&rest[..end])
}

/// For "unknown variant `x`", where the string `"x"` is written in the table.
fn unknown_variant_offset(text: &str, span: std::ops::Range<usize>, message: &str) -> Option<usize> {
    let value = message.strip_prefix("unknown variant `")?.split('`').next()?;
    let region = table_region(text, span.clone())?;
    [format!("\"{value}\""), format!("'{value}'")]
        .iter()
        .filter_map(|q| region.find(q.as_str()))
        .min()
        .map(|i| span.start + i)
}

/// For "invalid type: K, expected …", the value of kind K in the table that causes it: the first whose
/// replacement by `0` makes the error go away (or turn into one of another kind).
fn wrong_type_offset<T: serde::de::DeserializeOwned>(
    text: &str,
    span: std::ops::Range<usize>,
    message: &str,
) -> Option<usize> {
    let kind = message.strip_prefix("invalid type: ")?;
    let end = span.start + table_region(text, span.clone())?.len();
    let root = DeTable::parse(text).ok()?;
    let mut values = Vec::new();
    for (_, v) in root.get_ref().iter() {
        collect_values(v, &mut values);
    }
    // Values of key = value pairs inside the table (not the table itself, nor tables opened by a header).
    let assigned = |at: usize| text[..at].rsplit('\n').next().is_some_and(|line| line.contains('='));
    let inside = |r: &std::ops::Range<usize>| r.start > span.start && r.end <= end && assigned(r.start);
    values.into_iter().filter(|(r, k)| inside(r) && kind.starts_with(k)).find_map(|(r, _)| {
        let replaced = format!("{}0{}", &text[..r.start], &text[r.end..]);
        let still = match toml::from_str::<T>(&replaced) {
            Ok(_) => false,
            Err(e) => e.message().starts_with("invalid type: ") && e.message().trim_end() == message,
        };
        (!still).then_some(r.start)
    })
}

/// The span and serde's name of the kind of every value under `v`, depth first.
fn collect_values(v: &toml::Spanned<toml::de::DeValue>, out: &mut Vec<(std::ops::Range<usize>, &'static str)>) {
    use toml::de::DeValue;
    let kind = match v.get_ref() {
        DeValue::String(_) => "string",
        DeValue::Integer(_) => "integer",
        DeValue::Float(_) => "floating point",
        DeValue::Boolean(_) => "boolean",
        DeValue::Datetime(_) => "datetime",
        DeValue::Array(a) => {
            out.push((v.span(), "sequence"));
            a.iter().for_each(|x| collect_values(x, out));
            return;
        }
        DeValue::Table(t) => {
            out.push((v.span(), "map"));
            t.iter().for_each(|(_, x)| collect_values(x, out));
            return;
        }
    };
    out.push((v.span(), kind));
}

/// For "unknown field `k`", where the key is written in the table.
fn unknown_key_offset(text: &str, span: std::ops::Range<usize>, message: &str) -> Option<usize> {
    let key = message.strip_prefix("unknown field `")?.split('`').next().filter(|k| !k.is_empty())?;
    let region = table_region(text, span.clone())?;
    let mut from = 0;
    while let Some(i) = region[from..].find(key) {
        let at = from + i;
        let before_ok = region[..at].chars().next_back().is_none_or(|c| c.is_whitespace() || c == '{' || c == ',');
        let after = region[at + key.len()..].trim_start_matches([' ', '\t']);
        if before_ok && after.starts_with('=') {
            return Some(span.start + at);
        }
        from = at + key.len();
    }
    None
}

pub(crate) fn help_for_parse(message: &str) -> Option<String> {
    if let Some(s) = did_you_mean(message) {
        return Some(format!("did you mean `{s}`?"));
    }
    // A material table's `emission`, `two_sided` and `sides` sit beside the model's fields, which is what serde
    // lists as expected; a typo of them is still worth naming.
    if let Some(given) = message.strip_prefix("unknown field `").and_then(|m| m.split('`').next())
        && let Some(s) = super::error::closest(given, ["emission", "two_sided", "sides"].into_iter())
    {
        return Some(format!("did you mean `{s}`?"));
    }
    if message.starts_with("unknown field") {
        return Some("remove it or check its spelling; docs/scene-format.md lists every field".into());
    }
    if message.starts_with("missing field") {
        return Some("add it; docs/scene-format.md lists the required fields".into());
    }
    // A texture (a file name or a table) where only a constant is allowed.
    if (message.starts_with("invalid type: string") || message.starts_with("invalid type: map"))
        && !message.contains("image file name")
    {
        return Some(
            "this field takes a constant: textures are accepted for materials' colours and [0, 1] numbers (roughness, metallic), see docs/scene-format.md".into(),
        );
    }
    if message.starts_with("invalid type") {
        return Some("check the value's type against docs/scene-format.md".into());
    }
    None
}

/// Turns a build error's path into a file position (TOML keeps spans; JSON errors name the path only).
fn locate(name: &str, text: &str, format: SceneFormat, overrides: &Overrides, e: BuildError) -> SceneError {
    let flag = overrides.flag_for(&e.path);
    let location = match (flag, format) {
        (None, SceneFormat::Toml) => toml_span(text, &e.path).map(|offset| line_column(text, offset)),
        _ => None,
    };
    let message = match flag {
        Some(flag) => format!("{flag} (render.{}): {}", last_key(&e.path), e.message),
        None => format!("{}: {}", e.path, e.message),
    };
    SceneError { file: name.to_owned(), location, message, help: Some(e.help) }
}

fn last_key(path: &FieldPath) -> String {
    match path.0.last() {
        Some(PathSegment::Key(k)) => k.clone(),
        Some(PathSegment::Index(i)) => i.to_string(),
        None => String::new(),
    }
}

/// Byte offset of the value at `path`, or of its deepest ancestor present in the file.
fn toml_span(text: &str, path: &FieldPath) -> Option<usize> {
    let root = DeTable::parse(text).ok()?;
    let mut segments = path.0.iter();
    let Some(PathSegment::Key(first)) = segments.next() else { return None };
    let (_, mut value) = root.get_ref().iter().find(|(k, _)| k.get_ref().as_ref() == first.as_str())?;
    let mut offset = value.span().start;
    for seg in segments {
        let next = match seg {
            PathSegment::Key(k) => value.get_ref().get(k.as_str()),
            PathSegment::Index(i) => value.get_ref().get(*i),
        };
        match next {
            Some(v) => {
                value = v;
                offset = v.span().start;
            }
            None => break,
        }
    }
    Some(offset)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inline_materials_build_like_scene_tables() {
        let (desc, bsdf) =
            inline_material("--material", r#"type = "cook-torrance", roughness = 0.3, metalness = 1"#).unwrap();
        assert!(matches!(
            desc,
            MaterialDesc::CookTorrance { metalness: crate::scene::desc::ScalarDesc::Constant(1.0), .. }
        ));
        assert_eq!(bsdf.name(), "cook-torrance");
        let (_, braces) = inline_material("--material", r#" { type = "lambert", reflectance = 0.8 } "#).unwrap();
        assert_eq!(braces.name(), "lambert");
    }

    /// Refusals point at the column inside the given string, with the builder's and the parser's words.
    #[test]
    fn inline_refusals_are_located_in_the_string() {
        for (body, column, needle) in [
            (r#"type = "cook-torrance", roughness = 1.5"#, 37, "roughness: "),
            (r#"type = "cook-torrance", rougness = 0.3"#, 25, "unknown field `rougness`"),
            (r#"type = "lamber""#, 8, "unknown variant `lamber`"),
            (r#"type = "conductor", metal = "gild""#, 29, "not a metal"),
            (r#"type = "lambert", reflectance = "#, 33, ""), // the end of the string
            (r#"{ type = "oren-nayar", roughness = 0.3 }"#, 36, "takes `sigma`"),
        ] {
            let e = inline_material("--material", body).expect_err(body);
            assert_eq!(e.location, Some((1, column)), "{body}: {e}");
            assert!(e.message.contains(needle), "{body}: {e}");
            assert!(!e.to_string().contains('\n'), "{e}");
            assert!(e.to_string().starts_with(&format!("--material:1:{column}: ")), "{e}");
        }
        let e = inline_material("--material", r#"type = "lamber""#).unwrap_err();
        assert!(e.help.unwrap().contains("did you mean `lambert`?"));
    }
}
