//! `reflet brdf`: the BRDF laboratory. Materials come inline (`--material 'type = "lambert"'`, the body
//! of a TOML inline table, read by the scene file's own parser and builder) or by name from a scene file;
//! each subcommand plots, measures or checks them, and writes its numbers as CSV or JSON on request.
//!
//! * `plot`: the lobe in the plane of incidence, a polar plot ([`lobe`]);
//! * `albedo`: directional albedo against θo, with the furnace result ([`albedo`]);
//! * `sphere`: the lit sphere under a directional light, rendered by the library ([`sphere`]);
//! * `check`: the validation battery and its verdicts ([`check`]);
//! * `slice`: the θh × θd image at one φd ([`slice`]);
//! * `fit`: a model's parameters fitted to a target ([`fit`]).

mod albedo;
mod chart;
mod check;
mod fit;
mod lobe;
mod slice;
mod sphere;

use crate::Failure;
use clap::{Args, Subcommand};
use reflet::bsdf::Bsdf;
use reflet::lab::{inline_label, white_parameters};
use reflet::scene::desc::MaterialDesc;
use reflet::scene::error::{FieldPath, closest};
use reflet::scene::{SceneFormat, build, load};
use std::path::{Path, PathBuf};

/// The subcommands of `reflet brdf`.
#[derive(Subcommand)]
pub enum BrdfCommand {
    /// The lobe in the plane of incidence: f·cos θo (or f) against θo, a polar plot (PNG or SVG).
    Plot(lobe::PlotArgs),
    /// Directional albedo against θo, with each model's furnace (white-parameter) albedo.
    Albedo(albedo::AlbedoArgs),
    /// The lit sphere: each material on a unit sphere under a directional light, side by side.
    Sphere(sphere::SphereArgs),
    /// The validation battery (χ², sampling, reciprocity, albedo, finiteness) and a verdict table.
    Check(check::CheckArgs),
    /// The θh × θd image at one φd (BRDF Explorer's slice), of models or measured data.
    Slice(slice::SliceArgs),
    /// Fit a model's parameters to a target (measured data or another model), with metrics and overlays.
    Fit(fit::FitArgs),
}

pub fn run(command: BrdfCommand) -> Result<(), Failure> {
    match command {
        BrdfCommand::Plot(args) => lobe::run(args),
        BrdfCommand::Albedo(args) => albedo::run(args),
        BrdfCommand::Sphere(args) => sphere::run(args),
        BrdfCommand::Check(args) => check::run(args),
        BrdfCommand::Slice(args) => slice::run(args),
        BrdfCommand::Fit(args) => fit::run(args),
    }
}

/// Where the materials come from (shared by every subcommand).
#[derive(Args, Clone, Debug, Default)]
pub struct MaterialArgs {
    /// A material: the body of a TOML inline table, as in a scene's [materials.NAME], e.g.
    /// 'type = "cook-torrance", roughness = 0.3, metalness = 1'. Repeat to compare several.
    #[arg(short, long = "material", value_name = "TOML")]
    pub materials: Vec<String>,
    /// A scene file (.toml or .json) to take materials from: those named by --name, or all of them.
    #[arg(long, value_name = "FILE")]
    pub scene: Option<PathBuf>,
    /// A material of --scene, by its name in [materials.NAME]. Repeat for several.
    #[arg(long = "name", value_name = "NAME", requires = "scene")]
    pub names: Vec<String>,
    /// The legend label of each material in turn: the --material ones first, then the scene's.
    /// Default: the type and parameters of an inline material, the name of a scene's.
    #[arg(long = "label", value_name = "TEXT")]
    pub labels: Vec<String>,
}

/// A material ready for the laboratory.
#[derive(Clone, Debug)]
pub struct LabMaterial {
    /// The label in the numbers and tables.
    pub label: String,
    /// The label in pictures: `label`, with the model added to a default label that does not name it.
    pub legend: String,
    /// The model, as given.
    pub bsdf: Bsdf,
    /// The same model with white parameters (reflectances and F = 1), for the furnace test.
    pub white: Bsdf,
    /// The description it was built from.
    pub desc: MaterialDesc,
}

impl MaterialArgs {
    /// Reads, validates and labels every material given; at least one is required.
    pub fn load(&self) -> Result<Vec<LabMaterial>, Failure> {
        let mut out = Vec::new();
        let several = self.materials.len() > 1;
        for (i, body) in self.materials.iter().enumerate() {
            let name = if several { format!("--material #{}", i + 1) } else { "--material".to_owned() };
            let (desc, bsdf) = load::inline_material(&name, body)?;
            out.push(lab_material(inline_label(body), desc, bsdf)?);
        }
        if let Some(path) = &self.scene {
            out.extend(scene_materials(path, &self.names)?);
        }
        if out.is_empty() {
            return Err(Failure::Input(
                "no material given: add --material 'type = \"lambert\", reflectance = 0.5' or --scene FILE [--name NAME] (docs/scene-format.md lists the types)".into(),
            ));
        }
        if self.labels.len() > out.len() {
            return Err(Failure::Input(format!(
                "{} labels for {} materials: give at most one --label per material",
                self.labels.len(),
                out.len()
            )));
        }
        for (i, m) in out.iter_mut().enumerate() {
            match self.labels.get(i) {
                Some(label) => (m.label, m.legend) = (label.clone(), label.clone()),
                None => m.legend = legend_label(&m.label, m.bsdf.name()),
            }
        }
        Ok(out)
    }
}

pub fn lab_material(label: String, desc: MaterialDesc, bsdf: Bsdf) -> Result<LabMaterial, Failure> {
    // A measured table has no parameters to whiten: its furnace twin is itself (not read again).
    let white = match desc {
        MaterialDesc::Measured { .. } => bsdf.clone(),
        _ => build::material(&FieldPath::key("material"), &white_parameters(&desc)).map_err(|e| {
            Failure::Runtime(format!("{label}: the white-parameter model does not build: {}", e.message))
        })?,
    };
    Ok(LabMaterial { legend: label.clone(), label, bsdf, white, desc })
}

/// The named materials of a scene file (all of them when `names` is empty), the whole scene validated
/// first so that its errors are the scene loader's.
fn scene_materials(path: &Path, names: &[String]) -> Result<Vec<LabMaterial>, Failure> {
    let (scene, _) = load::load_file(path, &Default::default())?;
    SCENE_FILES.lock().unwrap_or_else(|p| p.into_inner()).extend(scene.inputs.iter().cloned());
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| Failure::Input(format!("{shown}: cannot read: {e}")))?;
    let desc = load::parse(&shown, &text, SceneFormat::from_path(path))?;
    let wanted: Vec<&str> = if names.is_empty() {
        desc.materials.keys().map(String::as_str).collect()
    } else {
        names.iter().map(String::as_str).collect()
    };
    if wanted.is_empty() {
        return Err(Failure::Input(format!("{shown}: the scene defines no material")));
    }
    let mut out = Vec::new();
    for name in wanted {
        let Some(m) = desc.materials.get(name) else {
            let defined: Vec<&str> = desc.materials.keys().map(String::as_str).collect();
            let help = match closest(name, defined.iter().copied()) {
                Some(near) => format!("did you mean `{near}`?"),
                None => format!("the scene defines: {}", defined.join(", ")),
            };
            return Err(Failure::Input(format!("{shown}: no material `{name}` (help: {help})")));
        };
        let built =
            scene.materials.iter().find(|s| s.name == name).ok_or_else(|| {
                Failure::Runtime(format!("{shown}: material `{name}` is described but was not built"))
            })?;
        if built.textures.is_some() {
            return Err(Failure::Input(format!(
                "{shown}: material `{name}` has textures or a normal map (help: the laboratory evaluates one BSDF with constant parameters; give --material with the constants to study)"
            )));
        }
        let bsdf = built.bsdf.clone();
        out.push(lab_material(name.to_owned(), m.model.clone(), bsdf)?);
    }
    Ok(out)
}

/// A legend entry: the label, and the model when the label does not name it.
pub fn legend_label(label: &str, model: &str) -> String {
    let kind = model.split(' ').next().unwrap_or(model);
    if label.contains(kind) { label.to_owned() } else { format!("{label} ({model})") }
}

/// `--json [FILE]` and `--csv [FILE]`: the numbers, to stdout or to a file.
#[derive(Args, Clone, Debug, Default)]
pub struct DataArgs {
    /// Write the numbers as JSON, to FILE or (without one, or with -) to stdout.
    #[arg(long, value_name = "FILE", num_args = 0..=1, default_missing_value = "-", conflicts_with = "csv")]
    pub json: Option<PathBuf>,
    /// Write the numbers as CSV, to FILE or (without one, or with -) to stdout.
    #[arg(long, value_name = "FILE", num_args = 0..=1, default_missing_value = "-")]
    pub csv: Option<PathBuf>,
}

/// A table of numbers written as JSON or CSV.
pub enum DataFormat {
    Json,
    Csv,
}

impl DataArgs {
    fn target(&self) -> Option<(DataFormat, &Path)> {
        match (&self.json, &self.csv) {
            (Some(p), _) => Some((DataFormat::Json, p)),
            (_, Some(p)) => Some((DataFormat::Csv, p)),
            _ => None,
        }
    }

    /// Whether the numbers go to stdout (then nothing else may).
    pub fn to_stdout(&self) -> bool {
        self.target().is_some_and(|(_, p)| p == Path::new("-"))
    }

    /// Whether any numbers were asked for.
    pub fn wanted(&self) -> bool {
        self.target().is_some()
    }

    /// Refuses a data file in a folder that does not exist, before any work.
    pub fn check(&self) -> Result<(), Failure> {
        match self.target() {
            Some((_, p)) if p != Path::new("-") => crate::check_folder(p),
            _ => Ok(()),
        }
    }

    /// Writes the numbers: `json` or `csv`, whichever was asked for.
    pub fn write(&self, json: impl FnOnce() -> serde_json::Value, csv: impl FnOnce() -> Csv) -> Result<(), Failure> {
        let Some((format, path)) = self.target() else { return Ok(()) };
        let text = match format {
            DataFormat::Json => {
                serde_json::to_string_pretty(&json()).map_err(|e| Failure::Runtime(format!("JSON: {e}")))? + "\n"
            }
            DataFormat::Csv => csv().text(),
        };
        if path == Path::new("-") {
            crate::write_stdout(text.as_bytes())
        } else {
            write_atomically(path, text.as_bytes())?;
            Ok(())
        }
    }
}

/// Rows of comma-separated values with a header.
pub struct Csv {
    rows: Vec<Vec<String>>,
}

impl Csv {
    pub fn new(header: &[&str]) -> Self {
        Csv { rows: vec![header.iter().map(|s| s.to_string()).collect()] }
    }

    pub fn row(&mut self, fields: Vec<String>) {
        self.rows.push(fields);
    }

    fn text(&self) -> String {
        let quote = |f: &String| {
            if f.contains([',', '"', '\n']) { format!("\"{}\"", f.replace('"', "\"\"")) } else { f.clone() }
        };
        self.rows.iter().map(|r| r.iter().map(quote).collect::<Vec<_>>().join(",") + "\n").collect()
    }
}

/// Refuses an image path whose extension is not one of `allowed` or whose folder does not exist.
pub fn check_image_path(path: &Path, allowed: &[&str]) -> Result<(), Failure> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if !ext.as_deref().is_some_and(|e| allowed.contains(&e)) {
        return Err(Failure::Input(format!(
            "{}: unknown image format; use {}",
            path.display(),
            allowed.iter().map(|e| format!(".{e}")).collect::<Vec<_>>().join(" or ")
        )));
    }
    crate::check_folder(path)
}

/// The files read for `--scene` (the scene and what it names), which no output may replace.
static SCENE_FILES: std::sync::Mutex<Vec<reflet::io::FileId>> = std::sync::Mutex::new(Vec::new());

/// Refuses to write over a file the laboratory read (`--scene m.json --json m.json`).
pub fn refuse_inputs(path: &Path) -> Result<(), Failure> {
    let read = SCENE_FILES.lock().unwrap_or_else(|p| p.into_inner());
    reflet::io::check_output(path, "the output", &read).map_err(|e| Failure::Input(e.to_string()))
}

/// Writes `bytes` to `path` atomically ([`reflet::io::write_atomically`]), so that a reader never sees
/// half a file, and never over a file read.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), Failure> {
    refuse_inputs(path)?;
    reflet::io::write_bytes_atomically(path, bytes)
        .map_err(|e| Failure::Runtime(format!("{}: cannot write: {e}", path.display())))
}

/// The image to write: `-o`, or `default` when no numbers go to stdout and no data file replaces it.
pub fn image_output(output: &Option<PathBuf>, data: &DataArgs, default: &str) -> Option<PathBuf> {
    match output {
        Some(p) => Some(p.clone()),
        None if data.wanted() => None,
        None => Some(PathBuf::from(default)),
    }
}

/// The channel a plot shows.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Channel {
    /// Rec.709 luminance Y = 0.2126 R + 0.7152 G + 0.0722 B.
    #[default]
    Luminance,
    /// The red channel.
    Red,
    /// The green channel.
    Green,
    /// The blue channel.
    Blue,
}

impl Channel {
    /// The channel's value of a colour (for luminance, a weighted sum; of standard errors, this is an
    /// upper bound on the luminance's standard error).
    pub fn of(self, c: glam::Vec3) -> f32 {
        match self {
            Channel::Luminance => reflet::color::luminance(c),
            Channel::Red => c.x,
            Channel::Green => c.y,
            Channel::Blue => c.z,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Channel::Luminance => "luminance",
            Channel::Red => "red",
            Channel::Green => "green",
            Channel::Blue => "blue",
        }
    }
}

/// `[r, g, b]` for JSON.
pub fn rgb_json(c: glam::Vec3) -> serde_json::Value {
    serde_json::json!([c.x, c.y, c.z])
}

/// The three channels as CSV fields.
pub fn rgb_fields(c: glam::Vec3) -> [String; 3] {
    [c.x.to_string(), c.y.to_string(), c.z.to_string()]
}

/// A unit direction from θ (from the normal) and φ (azimuth), in degrees.
pub fn direction(theta_deg: f32, phi_deg: f32) -> glam::Vec3 {
    let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
    glam::Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
}

/// Refuses an angle outside [lo, hi] degrees.
pub fn angle_in(flag: &str, value: f32, lo: f32, hi: f32) -> Result<f32, Failure> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(value)
    } else {
        Err(Failure::Input(format!("{flag} {value}: the angle must lie in [{lo}, {hi}] degrees")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_quotes_what_needs_quoting() {
        let mut csv = Csv::new(&["a", "b"]);
        csv.row(vec!["x, y".into(), "say \"hi\"".into()]);
        assert_eq!(csv.text(), "a,b\n\"x, y\",\"say \"\"hi\"\"\"\n");
    }
}
