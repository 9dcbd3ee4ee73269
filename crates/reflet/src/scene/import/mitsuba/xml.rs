//! The grammar of Mitsuba 3's scene files, read into a tree of plugin nodes with their typed
//! properties, every one located in its file (Mitsuba 3's `src/core/parser.cpp` is the reference).
//!
//! What this layer does, in Mitsuba's order: `$name` substitution in every attribute (from `--define`,
//! then `<default>`; `\$` stays a dollar), `<include>` (a scene's children merged into the including
//! element), `<path>` (folders searched for files), `<alias>`, ids and `<ref>` (resolved after the whole
//! file is read, so a reference may come before its object), transforms composed in file order (each
//! operation applied after the ones before it), and the upgrade of files older than version 2 (camelCase
//! property names become snake_case; `uoffset`/`uscale` become `to_uv`). What the plugins mean is
//! [`super::plugins`]' business.

use super::super::read_checked as read;
use crate::io::FileId;
use crate::scene::SceneError;
use crate::scene::error::line_column;
use glam::{DMat4, DVec3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The deepest chain of `<include>`s followed (Mitsuba's limit too).
const MAX_INCLUDE_DEPTH: usize = 15;
/// The most XML nodes read from one file (about 60 bytes each in memory).
const MAX_XML_NODES: u32 = 4_000_000;

/// A place in one of the files read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Loc {
    /// Index into [`Document::files`].
    pub file: usize,
    /// Byte offset in it.
    pub offset: usize,
}

/// One file read: its name for messages, its folder, its text.
#[derive(Clone, Debug)]
pub struct Source {
    /// As the user named it (the scene) or as found (an include).
    pub name: String,
    /// Its folder.
    pub dir: PathBuf,
    /// Its text.
    pub text: Arc<str>,
    /// Its `version` is older than 2.0 (properties were upgraded).
    pub old: bool,
}

/// A spectrum as written: one value for every wavelength, or wavelength:value pairs.
#[derive(Clone, Debug, PartialEq)]
pub enum Spectrum {
    /// `value="0.5"`.
    Uniform(f64),
    /// `value="400:0.1, 500:0.2"`, wavelengths in nm, increasing.
    Pairs(Vec<(f64, f64)>),
}

/// A property's value.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// `<float>`.
    Float(f64),
    /// `<integer>`.
    Integer(i64),
    /// `<boolean>`.
    Bool(bool),
    /// `<string>`.
    String(String),
    /// `<rgb>`.
    Rgb([f64; 3]),
    /// `<spectrum>` without a plugin.
    Spectrum(Spectrum),
    /// `<point>` or `<vector>`.
    Vector(DVec3),
    /// `<transform>`, object to world (column vectors).
    Transform(DMat4),
    /// A nested object or a resolved `<ref>`: index into [`Document::nodes`].
    Object(usize),
}

impl Value {
    /// The kind of value, for messages.
    pub fn kind(&self) -> &'static str {
        match self {
            Value::Float(_) => "a float",
            Value::Integer(_) => "an integer",
            Value::Bool(_) => "a boolean",
            Value::String(_) => "a string",
            Value::Rgb(_) => "an rgb colour",
            Value::Spectrum(_) => "a spectrum",
            Value::Vector(_) => "a point or vector",
            Value::Transform(_) => "a transform",
            Value::Object(_) => "an object",
        }
    }
}

/// A named property of a node.
#[derive(Clone, Debug)]
pub struct Prop {
    /// `name`, or `_arg_N` for unnamed nested objects and references.
    pub name: String,
    /// Its value.
    pub value: Value,
    /// Where it is written.
    pub loc: Loc,
}

/// One plugin instance: `<bsdf type="diffuse" id="white">` and what it holds.
#[derive(Clone, Debug)]
pub struct Node {
    /// The element: `scene`, `shape`, `bsdf`, `emitter`, `sensor`, `film`, `sampler`, `rfilter`,
    /// `integrator`, `texture`, `medium`, `phase`, `volume`, `spectrum`.
    pub tag: String,
    /// The plugin (`type`); `scene` for the root.
    pub plugin: String,
    /// Its `id`, if any.
    pub id: Option<String>,
    /// Where its element starts.
    pub loc: Loc,
    /// Properties in file order.
    pub props: Vec<Prop>,
}

impl Node {
    /// The property `name`, if given.
    pub fn get(&self, name: &str) -> Option<&Prop> {
        self.props.iter().find(|p| p.name == name)
    }

    /// The nested objects (and references), in file order.
    pub fn children(&self) -> impl Iterator<Item = (&Prop, usize)> {
        self.props.iter().filter_map(|p| match p.value {
            Value::Object(i) => Some((p, i)),
            _ => None,
        })
    }
}

/// A whole scene: its nodes, the root first, and the files read.
#[derive(Clone, Debug)]
pub struct Document {
    /// Every node; `nodes[0]` is the root.
    pub nodes: Vec<Node>,
    /// Every file read, the scene first.
    pub files: Vec<Source>,
    /// Folders named by `<path>`, searched (last named first) before the scene's folder.
    pub search: Vec<PathBuf>,
    /// Warnings of the grammar (unused `--define`s).
    pub warnings: Vec<String>,
    /// The identity of every included file read (the scene's own text is given to [`parse`]).
    pub inputs: Vec<FileId>,
}

/// How files are found and which may be read.
#[derive(Clone, Debug)]
pub struct Access {
    /// Files (includes, meshes, images) must resolve inside this folder; `None`: anywhere.
    pub root: Option<PathBuf>,
}

impl Document {
    /// A located error.
    pub fn error(&self, loc: Loc, message: impl Into<String>, help: impl Into<String>) -> SceneError {
        let source = &self.files[loc.file];
        SceneError {
            file: source.name.clone(),
            location: Some(line_column(&source.text, loc.offset)),
            message: message.into(),
            help: Some(help.into()),
        }
    }

    /// `file:line:column` of `loc`, for warnings.
    pub fn place(&self, loc: Loc) -> String {
        let source = &self.files[loc.file];
        let (line, column) = line_column(&source.text, loc.offset);
        format!("{}:{line}:{column}", source.name)
    }

    /// The file a plugin names: searched in the `<path>` folders, then the scene's folder; refused
    /// outside the allowed root.
    pub fn resolve(&self, loc: Loc, name: &str, access: &Access) -> Result<PathBuf, SceneError> {
        let given = Path::new(name);
        let candidates: Vec<PathBuf> = if given.is_absolute() {
            vec![given.to_path_buf()]
        } else {
            self.search.iter().rev().chain(std::iter::once(&self.files[0].dir)).map(|d| d.join(given)).collect()
        };
        let Some(found) = candidates.iter().find(|p| p.exists()) else {
            let looked: Vec<String> = candidates.iter().map(|p| p.display().to_string()).collect();
            return Err(self.error(
                loc,
                format!("the file `{name}` does not exist (looked for {})", looked.join(", ")),
                "check the name, or add a <path value=\"FOLDER\"/> to the scene naming the folder it is in",
            ));
        };
        inside(found, access).map_err(|why| self.error(loc, format!("`{name}`: {why}"), outside_help()))?;
        Ok(found.clone())
    }
}

fn outside_help() -> &'static str {
    "reflet reads only files inside the scene's folder; move the file there, or pass --allow-outside if you trust the scene"
}

/// Refuses `path` when it resolves (symbolic links followed) outside the allowed root.
fn inside(path: &Path, access: &Access) -> Result<(), String> {
    let Some(root) = &access.root else { return Ok(()) };
    let real = path.canonicalize().map_err(|e| format!("cannot resolve {}: {e}", path.display()))?;
    if real.starts_with(root) {
        Ok(())
    } else {
        Err(format!("{} is outside the scene's folder {}", real.display(), root.display()))
    }
}

/// Substitution parameters, longest names first (so that `$ab` is replaced before `$a`).
#[derive(Clone, Debug, Default)]
struct Params {
    /// `(name, value, from the command line, used)`.
    list: Vec<(String, String, bool, bool)>,
}

impl Params {
    fn add(&mut self, name: &str, value: &str, command_line: bool) {
        if self.list.iter().any(|p| p.0 == name) {
            return;
        }
        self.list.push((name.to_owned(), value.to_owned(), command_line, !command_line));
        self.list.sort_by_key(|p| std::cmp::Reverse(p.0.len()));
    }

    /// `value` with every `$name` replaced; the first undefined name is the error.
    fn substitute(&mut self, value: &str) -> Result<String, String> {
        if !value.contains('$') {
            return Ok(value.to_owned());
        }
        let mut out = String::with_capacity(value.len());
        let mut rest = value;
        while let Some(i) = rest.find('$') {
            let escaped = rest[..i].ends_with('\\');
            out.push_str(&rest[..if escaped { i - 1 } else { i }]);
            let after = &rest[i + 1..];
            if escaped {
                out.push('$');
                rest = after;
                continue;
            }
            match self.list.iter_mut().find(|p| after.starts_with(p.0.as_str()) && !p.0.is_empty()) {
                Some(p) => {
                    out.push_str(&p.1);
                    p.3 = true;
                    rest = &after[p.0.len()..];
                }
                None => {
                    let name: String = after.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
                    return Err(name);
                }
            }
        }
        out.push_str(rest);
        Ok(out)
    }
}

/// The state of one read.
struct Reader<'a> {
    doc: Document,
    params: Params,
    ids: HashMap<String, usize>,
    /// `(node, property index, id)` of references to resolve at the end.
    refs: Vec<(usize, usize, String)>,
    access: &'a Access,
}

/// Reads the scene file `text` (named `name` in messages, in folder `dir`) and every file it includes.
pub fn parse(
    name: &str,
    text: &str,
    dir: &Path,
    defines: &[(String, String)],
    access: &Access,
) -> Result<Document, SceneError> {
    let mut reader = Reader {
        doc: Document {
            nodes: Vec::new(),
            files: Vec::new(),
            search: Vec::new(),
            warnings: Vec::new(),
            inputs: Vec::new(),
        },
        params: Params::default(),
        ids: HashMap::new(),
        refs: Vec::new(),
        access,
    };
    for (k, v) in defines {
        reader.params.add(k, v, true);
    }
    reader.file(name.to_owned(), dir.to_path_buf(), Arc::from(text), None, 0)?;
    reader.resolve()?;
    upgrade(&mut reader.doc);
    for (k, v, command_line, used) in &reader.params.list {
        if *command_line && !used {
            reader.doc.warnings.push(format!("--define {k}={v}: the scene has no ${k}, so it changes nothing"));
        }
    }
    Ok(reader.doc)
}

impl Reader<'_> {
    fn error(&self, loc: Loc, message: impl Into<String>, help: impl Into<String>) -> SceneError {
        self.doc.error(loc, message, help)
    }

    /// Reads one file; its root's children go into `parent` (an `<include>`), or it becomes the root.
    fn file(
        &mut self,
        name: String,
        dir: PathBuf,
        text: Arc<str>,
        parent: Option<(usize, Loc)>,
        depth: usize,
    ) -> Result<(), SceneError> {
        let file = self.doc.files.len();
        self.doc.files.push(Source { name: name.clone(), dir, text: text.clone(), old: false });
        let options = roxmltree::ParsingOptions { allow_dtd: false, nodes_limit: MAX_XML_NODES };
        let xml = roxmltree::Document::parse_with_options(&text, options).map_err(|e| {
            let pos = e.pos();
            SceneError {
                file: name.clone(),
                location: Some((pos.row as usize, pos.col as usize)),
                message: format!("not well-formed XML: {e}"),
                help: Some("fix the XML syntax (an unclosed element, a stray character, an unquoted attribute)".into()),
            }
        })?;
        let root = xml.root_element();
        let loc = Loc { file, offset: root.range().start };
        let Some(version) = root.attribute("version") else {
            return Err(self.error(
                loc,
                format!("the root element <{}> has no `version`", root.tag_name().name()),
                "Mitsuba scenes start with <scene version=\"3.0.0\">",
            ));
        };
        let major = parse_version(version).ok_or_else(|| {
            self.error(loc, format!("`{version}` is not a version number"), "write version=\"3.0.0\" (or 2.0.0)")
        })?;
        self.doc.files[file].old = major < 2;
        match parent {
            None => {
                if root.tag_name().name() != "scene" {
                    return Err(self.error(
                        loc,
                        format!("the root element is <{}>, not <scene>", root.tag_name().name()),
                        "a scene file's root is <scene version=\"3.0.0\">",
                    ));
                }
                self.element(root, None, file, depth)?;
            }
            Some((into, _)) => {
                if root.tag_name().name() == "scene" {
                    check_attributes(self, root, file, &["version"], &["type", "id", "name"])?;
                    let mut counter = self.doc.nodes[into].props.len();
                    for child in root.children().filter(|c| c.is_element()) {
                        self.child(child, into, file, &mut counter, depth)?;
                    }
                } else {
                    let mut counter = self.doc.nodes[into].props.len();
                    self.child(root, into, file, &mut counter, depth)?;
                }
            }
        }
        Ok(())
    }

    /// An object element: a new node (the root when `parent` is `None`), its children read into it.
    fn element(
        &mut self,
        e: roxmltree::Node,
        parent: Option<(usize, String)>,
        file: usize,
        depth: usize,
    ) -> Result<usize, SceneError> {
        let loc = Loc { file, offset: e.range().start };
        let tag = e.tag_name().name().to_owned();
        let is_root = parent.is_none();
        if is_root {
            check_attributes(self, e, file, &["version"], &["type", "id", "name"])?;
        } else {
            check_attributes(self, e, file, &["type"], &["id", "name"])?;
        }
        let plugin = match e.attribute("type") {
            Some(t) => self.substituted(e, "type", t, file)?,
            None => "scene".to_owned(),
        };
        let id = match e.attribute("id") {
            Some(id) => Some(self.substituted(e, "id", id, file)?),
            None => None,
        };
        let index = self.doc.nodes.len();
        if let Some(id) = &id {
            if let Some(&previous) = self.ids.get(id) {
                let at = self.doc.place(self.doc.nodes[previous].loc);
                return Err(self.error(
                    loc,
                    format!("the id `{id}` is used twice (first at {at})"),
                    "give each object its own id",
                ));
            }
            self.ids.insert(id.clone(), index);
        }
        self.doc.nodes.push(Node { tag, plugin, id, loc, props: Vec::new() });
        if let Some((parent, name)) = parent {
            self.doc.nodes[parent].props.push(Prop { name, value: Value::Object(index), loc });
        }
        let mut counter = 0;
        for child in e.children().filter(|c| c.is_element()) {
            self.child(child, index, file, &mut counter, depth)?;
        }
        Ok(index)
    }

    fn substituted(&mut self, e: roxmltree::Node, attr: &str, value: &str, file: usize) -> Result<String, SceneError> {
        self.params.substitute(value).map_err(|name| {
            let offset = e.attributes().find(|a| a.name() == attr).map_or(e.range().start, |a| a.range_value().start);
            self.error(
                Loc { file, offset },
                format!("`${name}` is not defined"),
                format!(
                    "define it with --define {name}=VALUE, or add <default name=\"{name}\" value=\"…\"/> to the scene"
                ),
            )
        })
    }

    /// An attribute after substitution, required.
    fn attr(&mut self, e: roxmltree::Node, name: &str, file: usize) -> Result<String, SceneError> {
        match e.attribute(name) {
            Some(v) => self.substituted(e, name, v, file),
            None => Err(self.error(
                Loc { file, offset: e.range().start },
                format!("<{}> needs the attribute `{name}`", e.tag_name().name()),
                "add it; see Mitsuba 3's documentation of the scene format",
            )),
        }
    }

    fn opt_attr(&mut self, e: roxmltree::Node, name: &str, file: usize) -> Result<Option<String>, SceneError> {
        match e.attribute(name) {
            Some(v) => self.substituted(e, name, v, file).map(Some),
            None => Ok(None),
        }
    }

    /// One child element of node `parent`.
    fn child(
        &mut self,
        e: roxmltree::Node,
        parent: usize,
        file: usize,
        counter: &mut usize,
        depth: usize,
    ) -> Result<(), SceneError> {
        let loc = Loc { file, offset: e.range().start };
        let tag = e.tag_name().name();
        let old = self.doc.files[file].old;
        let name = |s: &mut Self| -> Result<String, SceneError> {
            let n = s.attr(e, "name", file)?;
            Ok(if old { camel_to_snake(&n) } else { n })
        };
        let value = match tag {
            "bsdf" | "emitter" | "film" | "integrator" | "medium" | "phase" | "rfilter" | "sampler" | "sensor"
            | "shape" | "texture" | "volume" | "scene" => {
                let name = match e.attribute("name") {
                    Some(_) => name(self)?,
                    None => next_arg(counter),
                };
                self.element(e, Some((parent, name)), file, depth)?;
                return Ok(());
            }
            "spectrum" if e.attribute("type").is_some() => {
                let name = match e.attribute("name") {
                    Some(_) => name(self)?,
                    None => next_arg(counter),
                };
                self.element(e, Some((parent, name)), file, depth)?;
                return Ok(());
            }
            "float" | "integer" | "boolean" | "string" | "rgb" | "spectrum" | "point" | "vector" | "transform" => {
                let n = name(self)?;
                let value = self.value(e, file)?;
                (n, value)
            }
            "ref" => {
                check_attributes(self, e, file, &["id"], &["name"])?;
                let id = self.attr(e, "id", file)?;
                let n = match e.attribute("name") {
                    Some(_) => name(self)?,
                    None => next_arg(counter),
                };
                let prop = self.doc.nodes[parent].props.len();
                self.refs.push((parent, prop, id));
                (n, Value::Object(usize::MAX))
            }
            "include" => {
                check_attributes(self, e, file, &["filename"], &["name"])?;
                if depth + 1 >= MAX_INCLUDE_DEPTH {
                    return Err(self.error(
                        loc,
                        format!("more than {MAX_INCLUDE_DEPTH} nested <include>s"),
                        "an included file probably includes itself; break the cycle",
                    ));
                }
                let name = self.attr(e, "filename", file)?;
                let path = self.include_path(loc, &name, file)?;
                let (bytes, id) =
                    read(&path).map_err(|err| self.error(loc, format!("<include>: {err}"), "check the file"))?;
                self.doc.inputs.extend(id);
                let text = String::from_utf8(bytes).map_err(|err| {
                    self.error(
                        loc,
                        format!("<include>: {} is not UTF-8 text ({err})", path.display()),
                        "save it as UTF-8",
                    )
                })?;
                let dir = path.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf);
                self.file(path.display().to_string(), dir, Arc::from(text), Some((parent, loc)), depth + 1)?;
                *counter = self.doc.nodes[parent].props.len();
                return Ok(());
            }
            "alias" => {
                check_attributes(self, e, file, &["id", "as"], &[])?;
                let (id, alias) = (self.attr(e, "id", file)?, self.attr(e, "as", file)?);
                let Some(&target) = self.ids.get(&id) else {
                    return Err(self.error(
                        loc,
                        format!("<alias>: there is no object with id `{id}` before it"),
                        "define the object first",
                    ));
                };
                if self.ids.contains_key(&alias) {
                    return Err(self.error(
                        loc,
                        format!("<alias>: the id `{alias}` already exists"),
                        "choose another name",
                    ));
                }
                self.ids.insert(alias, target);
                return Ok(());
            }
            "default" => {
                check_attributes(self, e, file, &["name", "value"], &[])?;
                let (n, v) = (self.attr(e, "name", file)?, self.attr(e, "value", file)?);
                if n.is_empty() {
                    return Err(self.error(loc, "<default> with an empty name", "give the parameter a name"));
                }
                self.params.add(&n, &v, false);
                return Ok(());
            }
            "path" => {
                check_attributes(self, e, file, &["value"], &[])?;
                if parent != 0 {
                    return Err(self.error(
                        loc,
                        "<path> may only appear directly in the scene",
                        "move it to the top level",
                    ));
                }
                let v = self.attr(e, "value", file)?;
                // As Mitsuba: relative to the file that names it, else to the folders searched so far
                // (the scene's, then earlier <path>s).
                let own = self.doc.files[file].dir.join(&v);
                let dir = if own.is_dir() {
                    own
                } else {
                    std::iter::once(&self.doc.files[0].dir)
                        .chain(self.doc.search.iter().rev())
                        .map(|d| d.join(&v))
                        .find(|d| d.is_dir())
                        .unwrap_or(own)
                };
                if !dir.is_dir() {
                    return Err(self.error(
                        loc,
                        format!("<path>: the folder {} does not exist", dir.display()),
                        "check the path",
                    ));
                }
                inside(&dir, self.access).map_err(|why| self.error(loc, format!("<path>: {why}"), outside_help()))?;
                self.doc.search.push(dir);
                return Ok(());
            }
            "translate" | "rotate" | "scale" | "lookat" | "matrix" => {
                return Err(self.error(
                    loc,
                    format!("<{tag}> may only appear inside a <transform>"),
                    "wrap it in <transform name=\"to_world\">…</transform>",
                ));
            }
            other => {
                return Err(self.error(
                    loc,
                    format!("<{other}> is not an element of Mitsuba's scene format"),
                    "check the spelling; the elements are the plugins (shape, bsdf, emitter, …) and the properties (float, rgb, transform, …)",
                ));
            }
        };
        let (name, value) = value;
        let props = &mut self.doc.nodes[parent].props;
        // A property given twice keeps the last value, as in Mitsuba.
        props.retain(|p| p.name != name || matches!(p.value, Value::Object(_)));
        props.push(Prop { name, value, loc });
        Ok(())
    }

    fn include_path(&self, loc: Loc, name: &str, file: usize) -> Result<PathBuf, SceneError> {
        let own = self.doc.files[file].dir.join(name);
        let path = if own.exists() { own } else { self.doc.resolve(loc, name, &Access { root: None })? };
        inside(&path, self.access).map_err(|why| self.error(loc, format!("<include>: {why}"), outside_help()))?;
        Ok(path)
    }

    /// A property element's value.
    fn value(&mut self, e: roxmltree::Node, file: usize) -> Result<Value, SceneError> {
        let loc = Loc { file, offset: e.range().start };
        let tag = e.tag_name().name();
        if tag != "transform"
            && let Some(child) = e.children().find(|c| c.is_element())
        {
            return Err(self.error(
                Loc { file, offset: child.range().start },
                format!("<{}> cannot be inside the property <{tag}>", child.tag_name().name()),
                "move it out",
            ));
        }
        let bad = |s: &Self, what: &str, v: &str| {
            s.error(loc, format!("<{tag}>: `{v}` is not {what}"), format!("write {what}"))
        };
        Ok(match tag {
            "float" => {
                check_attributes(self, e, file, &["name", "value"], &[])?;
                let v = self.attr(e, "value", file)?;
                Value::Float(number(&v).ok_or_else(|| bad(self, "a number", &v))?)
            }
            "integer" => {
                check_attributes(self, e, file, &["name", "value"], &[])?;
                let v = self.attr(e, "value", file)?;
                Value::Integer(v.trim().parse().map_err(|_| bad(self, "an integer", &v))?)
            }
            "boolean" => {
                check_attributes(self, e, file, &["name", "value"], &[])?;
                let v = self.attr(e, "value", file)?;
                match v.to_ascii_lowercase().as_str() {
                    "true" => Value::Bool(true),
                    "false" => Value::Bool(false),
                    _ => return Err(bad(self, "`true` or `false`", &v)),
                }
            }
            "string" => {
                check_attributes(self, e, file, &["name", "value"], &[])?;
                Value::String(self.attr(e, "value", file)?)
            }
            "rgb" => {
                check_attributes(self, e, file, &["name", "value"], &[])?;
                let v = self.attr(e, "value", file)?;
                let n = numbers(&v).ok_or_else(|| bad(self, "one or three numbers", &v))?;
                match n.as_slice() {
                    [x] => Value::Rgb([*x; 3]),
                    [r, g, b] => Value::Rgb([*r, *g, *b]),
                    _ => return Err(bad(self, "one or three numbers", &v)),
                }
            }
            "spectrum" => {
                check_attributes(self, e, file, &["name"], &["value", "filename"])?;
                if e.attribute("filename").is_some() {
                    return Err(self.error(
                        loc,
                        "<spectrum filename=…>: spectra read from files are not supported",
                        "give the wavelength:value pairs in `value`, or an <rgb>",
                    ));
                }
                let v = self.attr(e, "value", file)?;
                Value::Spectrum(spectrum(&v).ok_or_else(|| {
                    bad(self, "a number or increasing wavelength:value pairs (\"400:0.1, 500:0.2\")", &v)
                })?)
            }
            "point" | "vector" => {
                check_attributes(self, e, file, &["name"], &["value", "x", "y", "z"])?;
                Value::Vector(self.xyz(e, file, 0.0, true)?)
            }
            "transform" => {
                check_attributes(self, e, file, &["name"], &[])?;
                let mut m = DMat4::IDENTITY;
                for op in e.children().filter(|c| c.is_element()) {
                    m = self.transform_op(op, file)? * m;
                }
                Value::Transform(m)
            }
            _ => unreachable!("property tags are listed by the caller"),
        })
    }

    /// `x`, `y`, `z` attributes, or `value="x y z"` (one number: all three).
    fn xyz(&mut self, e: roxmltree::Node, file: usize, default: f64, required: bool) -> Result<DVec3, SceneError> {
        let loc = Loc { file, offset: e.range().start };
        let tag = e.tag_name().name().to_owned();
        if let Some(v) = self.opt_attr(e, "value", file)? {
            if e.attribute("x").is_some() || e.attribute("y").is_some() || e.attribute("z").is_some() {
                return Err(self.error(
                    loc,
                    format!("<{tag}> mixes `value` with `x`, `y`, `z`"),
                    "use one or the other",
                ));
            }
            return match numbers(&v).as_deref() {
                Some([x]) => Ok(DVec3::splat(*x)),
                Some([x, y, z]) => Ok(DVec3::new(*x, *y, *z)),
                _ => Err(self.error(
                    loc,
                    format!("<{tag}>: `{v}` is not one or three numbers"),
                    "write value=\"x, y, z\"",
                )),
            };
        }
        let mut out = [default; 3];
        for (k, axis) in ["x", "y", "z"].into_iter().enumerate() {
            match self.opt_attr(e, axis, file)? {
                Some(v) => {
                    out[k] = number(&v).ok_or_else(|| {
                        self.error(loc, format!("<{tag}>: {axis} = `{v}` is not a number"), "write a number")
                    })?
                }
                None if required => {
                    return Err(self.error(loc, format!("<{tag}> needs `{axis}` (or `value`)"), "give x, y and z"));
                }
                None => {}
            }
        }
        Ok(DVec3::from(out))
    }

    /// One operation inside `<transform>`.
    fn transform_op(&mut self, op: roxmltree::Node, file: usize) -> Result<DMat4, SceneError> {
        let loc = Loc { file, offset: op.range().start };
        let tag = op.tag_name().name();
        Ok(match tag {
            "translate" => {
                check_attributes(self, op, file, &[], &["x", "y", "z", "value"])?;
                DMat4::from_translation(self.xyz(op, file, 0.0, false)?)
            }
            "scale" => {
                check_attributes(self, op, file, &[], &["x", "y", "z", "value"])?;
                DMat4::from_scale(self.xyz(op, file, 1.0, false)?)
            }
            "rotate" => {
                check_attributes(self, op, file, &["angle"], &["x", "y", "z", "value"])?;
                let axis = self.xyz(op, file, 0.0, false)?;
                let a = self.attr(op, "angle", file)?;
                let angle = number(&a)
                    .ok_or_else(|| self.error(loc, format!("<rotate>: angle `{a}` is not a number"), "give degrees"))?;
                if axis == DVec3::ZERO {
                    return Err(self.error(loc, "<rotate> about a zero axis", "give the axis, e.g. y=\"1\""));
                }
                rotation_as_given(axis, angle.to_radians())
            }
            "lookat" => {
                check_attributes(self, op, file, &["origin", "target"], &["up"])?;
                let vector = |s: &mut Self, name: &str| -> Result<Option<DVec3>, SceneError> {
                    let Some(v) = s.opt_attr(op, name, file)? else { return Ok(None) };
                    match numbers(&v).as_deref() {
                        Some([x, y, z]) => Ok(Some(DVec3::new(*x, *y, *z))),
                        _ => Err(s.error(loc, format!("<lookat>: {name} `{v}` is not three numbers"), "write x, y, z")),
                    }
                };
                let origin = vector(self, "origin")?.unwrap_or_default();
                let target = vector(self, "target")?.unwrap_or_default();
                let up = vector(self, "up")?.unwrap_or_default();
                look_at(origin, target, up).ok_or_else(|| {
                    self.error(
                        loc,
                        "<lookat>: the target is the origin, or up is along the view",
                        "move the target, or give another up",
                    )
                })?
            }
            "matrix" => {
                check_attributes(self, op, file, &["value"], &[])?;
                let v = self.attr(op, "value", file)?;
                let n = numbers(&v).unwrap_or_default();
                let mut m = [[0.0f64; 4]; 4];
                match n.len() {
                    16 => (0..16).for_each(|k| m[k / 4][k % 4] = n[k]),
                    9 => {
                        (0..9).for_each(|k| m[k / 3][k % 3] = n[k]);
                        m[3][3] = 1.0;
                    }
                    count => {
                        return Err(self.error(
                            loc,
                            format!("<matrix> has {count} numbers, not 16 or 9"),
                            "write the 4 × 4 matrix row by row (16 numbers) or its 3 × 3 part (9)",
                        ));
                    }
                }
                DMat4::from_cols_array_2d(&m).transpose()
            }
            other => {
                return Err(self.error(
                    loc,
                    format!("<{other}> is not a transform operation"),
                    "a <transform> holds translate, rotate, scale, lookat and matrix",
                ));
            }
        })
    }

    /// Resolves every `<ref>` and refuses cycles.
    fn resolve(&mut self) -> Result<(), SceneError> {
        for (node, prop, id) in std::mem::take(&mut self.refs) {
            let loc = self.doc.nodes[node].props[prop].loc;
            let Some(&target) = self.ids.get(&id) else {
                let known: Vec<&str> = self.ids.keys().map(String::as_str).collect();
                let help = match crate::scene::error::closest(&id, known.iter().copied()) {
                    Some(near) => format!("did you mean `{near}`?"),
                    None => "define an object with this id (<bsdf id=\"…\">, …)".to_owned(),
                };
                return Err(self.error(loc, format!("<ref>: there is no object with id `{id}`"), help));
            };
            self.doc.nodes[node].props[prop].value = Value::Object(target);
        }
        // Cycles: depth-first search over object properties.
        let n = self.doc.nodes.len();
        let mut state = vec![0u8; n]; // 0 new, 1 on the path, 2 done
        let mut stack: Vec<(usize, usize)> = vec![(0, 0)];
        state[0] = 1;
        while let Some(&mut (node, ref mut next)) = stack.last_mut() {
            let children: Vec<(usize, Loc)> = self.doc.nodes[node]
                .props
                .iter()
                .filter_map(|p| match p.value {
                    Value::Object(i) => Some((i, p.loc)),
                    _ => None,
                })
                .collect();
            if *next < children.len() {
                let (child, loc) = children[*next];
                *next += 1;
                match state[child] {
                    0 => {
                        state[child] = 1;
                        stack.push((child, 0));
                    }
                    1 => {
                        return Err(self.error(
                            loc,
                            "this reference makes a cycle (an object that contains itself)",
                            "remove the reference",
                        ));
                    }
                    _ => {}
                }
            } else {
                state[node] = 2;
                stack.pop();
            }
        }
        Ok(())
    }
}

/// Mitsuba's upgrade of nodes written for versions before 2.0 (names are already snake_case): the
/// diffuse BSDF's `diffuse_reflectance` is its `reflectance`, and textures' `uoffset`, `voffset`,
/// `uscale`, `vscale` make their `to_uv`.
fn upgrade(doc: &mut Document) {
    for node in &mut doc.nodes {
        if !doc.files[node.loc.file].old {
            continue;
        }
        if node.plugin == "diffuse" {
            for p in &mut node.props {
                if p.name == "diffuse_reflectance" {
                    p.name = "reflectance".into();
                }
            }
        }
        let scalar = |node: &Node, name: &str| match node.get(name).map(|p| &p.value) {
            Some(Value::Float(x)) => Some(*x),
            Some(Value::Integer(i)) => Some(*i as f64),
            _ => None,
        };
        let (uo, vo, us, vs) =
            (scalar(node, "uoffset"), scalar(node, "voffset"), scalar(node, "uscale"), scalar(node, "vscale"));
        if uo.is_some() || vo.is_some() || us.is_some() || vs.is_some() {
            let loc = node
                .props
                .iter()
                .find(|p| ["uoffset", "voffset", "uscale", "vscale"].contains(&p.name.as_str()))
                .unwrap()
                .loc;
            let m = DMat4::from_scale(DVec3::new(us.unwrap_or(1.0), vs.unwrap_or(1.0), 1.0))
                * DMat4::from_translation(DVec3::new(uo.unwrap_or(0.0), vo.unwrap_or(0.0), 0.0));
            node.props.retain(|p| !["uoffset", "voffset", "uscale", "vscale"].contains(&p.name.as_str()));
            node.props.push(Prop { name: "to_uv".into(), value: Value::Transform(m), loc });
        }
    }
}

fn next_arg(counter: &mut usize) -> String {
    let name = format!("_arg_{counter}");
    *counter += 1;
    name
}

/// Refuses attributes not in `required` or `optional`, and missing required ones.
fn check_attributes(
    r: &Reader,
    e: roxmltree::Node,
    file: usize,
    required: &[&str],
    optional: &[&str],
) -> Result<(), SceneError> {
    for a in e.attributes() {
        if !required.contains(&a.name()) && !optional.contains(&a.name()) {
            let allowed: Vec<String> = required.iter().chain(optional).map(|s| format!("`{s}`")).collect();
            return Err(r.error(
                Loc { file, offset: a.range().start },
                format!("<{}> has no attribute `{}`", e.tag_name().name(), a.name()),
                format!("its attributes are {}", allowed.join(", ")),
            ));
        }
    }
    for name in required {
        if e.attribute(*name).is_none() {
            return Err(r.error(
                Loc { file, offset: e.range().start },
                format!("<{}> needs the attribute `{name}`", e.tag_name().name()),
                "add it",
            ));
        }
    }
    Ok(())
}

/// The major version of `"3.0.0"`, `"0.5"`, ….
fn parse_version(v: &str) -> Option<u32> {
    let parts: Vec<&str> = v.trim().split('.').collect();
    if parts.is_empty() || parts.len() > 3 || parts.iter().any(|p| p.parse::<u32>().is_err()) {
        return None;
    }
    parts[0].parse().ok()
}

/// Mitsuba 0.x's camelCase names in snake_case (`intIOR` → `int_ior`, `diffuseReflectance` →
/// `diffuse_reflectance`): an underscore before an upper-case letter that follows a lower-case one, and
/// the run of upper-case letters lowered.
pub fn camel_to_snake(name: &str) -> String {
    let c: Vec<char> = name.chars().collect();
    let mut out = String::with_capacity(name.len() + 4);
    let mut i = 0;
    while i < c.len() {
        if i > 0 && c[i - 1].is_lowercase() && c[i].is_uppercase() {
            out.push('_');
            while i < c.len() && c[i].is_uppercase() {
                out.extend(c[i].to_lowercase());
                i += 1;
            }
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

fn number(s: &str) -> Option<f64> {
    s.trim().parse::<f64>().ok().filter(|x| x.is_finite())
}

/// Numbers separated by commas and/or white space.
pub fn numbers(s: &str) -> Option<Vec<f64>> {
    s.split(|c: char| c == ',' || c.is_whitespace()).filter(|t| !t.is_empty()).map(number).collect()
}

/// `"0.5"` or `"400:0.1, 500:0.2"`.
fn spectrum(s: &str) -> Option<Spectrum> {
    if !s.contains(':') {
        return number(s).map(Spectrum::Uniform);
    }
    let mut pairs = Vec::new();
    for token in s.split(|c: char| c == ',' || c.is_whitespace()).filter(|t| !t.is_empty()) {
        let (w, v) = token.split_once(':')?;
        let (w, v) = (number(w)?, number(v)?);
        if pairs.last().is_some_and(|&(last, _)| w <= last) {
            return None;
        }
        pairs.push((w, v));
    }
    (!pairs.is_empty()).then_some(Spectrum::Pairs(pairs))
}

/// Mitsuba's `<rotate>`: Rodrigues' formula cos θ I + (1 − cos θ) a aᵀ + sin θ [a]× with the axis `a` as
/// written, not normalised (Mitsuba 3's `Transform::rotate` does not normalise it), so that a scene whose
/// axis is not a unit vector (Mitsuba's own `hello.xml` rotates about (0, 1, 1)) gets the same, slightly
/// scaling, matrix.
fn rotation_as_given(a: DVec3, theta: f64) -> DMat4 {
    let (sin, cos) = theta.sin_cos();
    // Column k is R e_k = cos θ e_k + (1 − cos θ) a_k a + sin θ (a × e_k).
    let column = |a_k: f64, cross: DVec3, e: DVec3| (a * (a_k * (1.0 - cos)) + cross * sin + e * cos).extend(0.0);
    DMat4::from_cols(
        column(a.x, DVec3::new(0.0, a.z, -a.y), DVec3::X),
        column(a.y, DVec3::new(-a.z, 0.0, a.x), DVec3::Y),
        column(a.z, DVec3::new(a.y, -a.x, 0.0), DVec3::Z),
        glam::DVec4::W,
    )
}

/// Mitsuba's `look_at`: camera to world with +z toward the target, +y up and +x to the left of the
/// image (columns left, up, forward, origin). A zero `up` is chosen perpendicular to the view.
pub fn look_at(origin: DVec3, target: DVec3, up: DVec3) -> Option<DMat4> {
    let dir = (target - origin).try_normalize()?;
    let up = if up == DVec3::ZERO { dir.any_orthonormal_vector() } else { up };
    let left = up.cross(dir).try_normalize()?;
    let new_up = dir.cross(left);
    Some(DMat4::from_cols(left.extend(0.0), new_up.extend(0.0), dir.extend(0.0), origin.extend(1.0)))
}
