//! `reflet convert IN -o OUT`: a scene from Mitsuba 3 XML to reflet's TOML or JSON, or back.

use crate::scene_args::MitsubaArgs;
use crate::{Failure, say};
use clap::Args;
use reflet::scene::import::mitsuba;
use reflet::scene::{SceneFormat, desc::SceneDesc};
use std::path::{Path, PathBuf};

/// Arguments of `reflet convert`.
#[derive(Args)]
pub struct ConvertArgs {
    /// The scene to convert: Mitsuba 3 .xml, or reflet .toml / .json.
    input: PathBuf,
    /// The converted scene: .toml or .json from Mitsuba XML; .xml from reflet's formats.
    #[arg(short, long)]
    output: PathBuf,
    #[command(flatten)]
    mitsuba: MitsubaArgs,
    /// Print nothing but errors and warnings.
    #[arg(short, long)]
    quiet: bool,
}

pub fn run(args: ConvertArgs) -> Result<(), Failure> {
    crate::check_folder(&args.output)?;
    if same_file(&args.input, &args.output) {
        return Err(Failure::Input(format!(
            "{}: the output is the input; reflet never overwrites a file it reads (help: give another -o)",
            args.output.display()
        )));
    }
    let (text, warnings) = if mitsuba::is_mitsuba(&args.input) {
        if mitsuba::is_mitsuba(&args.output) {
            return Err(Failure::Input(
                "convert: both files are Mitsuba XML (help: -o scene.toml or scene.json)".into(),
            ));
        }
        let imported = mitsuba::read_file(&args.input, &args.mitsuba.options())?;
        let desc = relocated(imported.desc, &args.input, &args.output);
        (serialise(&desc, SceneFormat::from_path(&args.output))?, imported.warnings)
    } else {
        if !mitsuba::is_mitsuba(&args.output) {
            return Err(Failure::Input(format!(
                "convert: {} and {} are both reflet scenes (help: -o scene.xml writes Mitsuba XML)",
                args.input.display(),
                args.output.display()
            )));
        }
        let text = std::fs::read_to_string(&args.input)
            .map_err(|e| Failure::Input(format!("{}: cannot read the scene file: {e}", args.input.display())))?;
        let name = args.input.display().to_string();
        let desc = reflet::scene::load::parse(&name, &text, SceneFormat::from_path(&args.input))?;
        let desc = relocated(desc, &args.input, &args.output);
        let stem = args.output.file_stem().map_or("scene".into(), |s| s.to_string_lossy().into_owned());
        let exported = reflet::scene::export::mitsuba::to_xml(&desc, &stem);
        let dir = args.output.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        for (file, bytes) in &exported.files {
            let path = dir.join(file);
            if path.exists() && std::fs::read(&path).ok().as_deref() != Some(bytes.as_slice()) {
                return Err(Failure::Input(format!(
                    "{}: exists and differs; reflet does not overwrite it (help: remove it, or choose another -o)",
                    path.display()
                )));
            }
            write_new(&path, bytes)?;
        }
        let notes = exported.notes.iter().map(|n| format!("Mitsuba renders this differently: {n}")).collect();
        (exported.xml, notes)
    };
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    write_new(&args.output, text.as_bytes())?;
    if !args.quiet {
        say(&format!("wrote {} ({} warning(s))", args.output.display(), warnings.len()));
    }
    Ok(())
}

/// The description with its file names relative to the output's folder instead of the input's.
fn relocated(mut desc: SceneDesc, input: &Path, output: &Path) -> SceneDesc {
    let from = input.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let to = output.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    reflet::scene::import::relocate_files(&mut desc, from, to);
    desc
}

fn serialise(desc: &SceneDesc, format: SceneFormat) -> Result<String, Failure> {
    match format {
        SceneFormat::Toml => toml::to_string(desc).map_err(|e| Failure::Runtime(format!("cannot write TOML: {e}"))),
        SceneFormat::Json => {
            serde_json::to_string_pretty(desc).map_err(|e| Failure::Runtime(format!("cannot write JSON: {e}")))
        }
    }
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

/// Writes `bytes` to `path` through a temporary file in the same folder, renamed into place.
fn write_new(path: &Path, bytes: &[u8]) -> Result<(), Failure> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().map_or("scene".into(), |n| n.to_string_lossy().into_owned());
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let fail = |e: std::io::Error| Failure::Runtime(format!("{}: cannot write: {e}", path.display()));
    std::fs::write(&tmp, bytes).map_err(fail)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        fail(e)
    })
}
