//! `reflet`: render scenes, reproduce the seed report's figures, validate scene files, study BRDFs, and
//! edit materials live in the browser.

mod brdf;
mod convert_cmd;
mod denoise;
mod figures;
mod interrupt;
mod render_cmd;
mod scene_args;
mod serve_cmd;
mod sky_cmd;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

mod seed {
    include!(concat!(env!("OUT_DIR"), "/seed_scenes.rs"));
}

/// A physically based renderer and BRDF laboratory.
#[derive(Parser)]
#[command(name = "reflet", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene file to a PNG or EXR image (no scene: the seed's Figure 1).
    Render(render_cmd::RenderArgs),
    /// Render every figure of the seed report into a folder, with an index.html.
    Figures(figures::FiguresArgs),
    /// Validate a scene file without rendering it.
    Check {
        /// The scene file (.toml, .json, or Mitsuba 3 .xml).
        scene: PathBuf,
        #[command(flatten)]
        mitsuba: scene_args::MitsubaArgs,
    },
    /// Convert a scene between reflet's TOML or JSON and Mitsuba 3's XML, both ways.
    Convert(convert_cmd::ConvertArgs),
    /// Write a procedural daylight sky (Preetham et al. 1999, with the sun) as an equirectangular EXR.
    Sky(sky_cmd::SkyArgs),
    /// The BRDF laboratory: plot a lobe, measure albedo, light a sphere, run the validation battery.
    Brdf {
        #[command(subcommand)]
        command: brdf::BrdfCommand,
    },
    /// A live material editor and BRDF explorer in the browser (no scene: the seed's Figure 4).
    Serve(serve_cmd::ServeArgs),
}

/// Refuses an output path whose folder does not exist, or that names a FIFO, a device, a link or a
/// folder (reflet writes only regular files or new paths), before any work.
pub fn check_folder(path: &std::path::Path) -> Result<(), Failure> {
    let dir = reflet::io::folder_of(path);
    if !dir.is_dir() {
        return Err(Failure::Input(format!(
            "{}: the folder {} does not exist; create it first",
            path.display(),
            dir.display()
        )));
    }
    reflet::io::check_output(path, "the output", &[]).map_err(|e| Failure::Input(e.to_string()))
}

/// A failure, with the exit code it maps to.
pub enum Failure {
    /// Bad input (a scene, an argument, an output path): exit code 2.
    Input(String),
    /// The work could not be completed (writing failed): exit code 1.
    Runtime(String),
    /// A signal stopped the work, after what was done was saved: exit code 128 + the signal's number
    /// (130 for SIGINT, 143 for SIGTERM), as shells report a process killed by it.
    Signalled(u8),
}

impl From<reflet::SceneError> for Failure {
    fn from(e: reflet::SceneError) -> Self {
        Failure::Input(e.to_string())
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => render_cmd::run(args),
        Command::Figures(args) => figures::run(args),
        Command::Check { scene, mitsuba } => check(&scene, &mitsuba),
        Command::Convert(args) => convert_cmd::run(args),
        Command::Sky(args) => sky_cmd::run(args),
        Command::Brdf { command } => brdf::run(command),
        Command::Serve(args) => serve_cmd::run(args),
    };
    // Output lost (a full disk behind `> file`) is a failure, not a success.
    let result = result.and_then(|()| stdout_status());
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(message)) => {
            report_error(&message);
            ExitCode::from(2)
        }
        Err(Failure::Runtime(message)) => {
            report_error(&message);
            ExitCode::from(1)
        }
        Err(Failure::Signalled(code)) => ExitCode::from(code),
    }
}

/// The first error writing to stdout, other than a closed pipe.
static STDOUT_ERROR: std::sync::Mutex<Option<String>> = std::sync::Mutex::new(None);

/// Prints a line to stdout. A closed pipe (`reflet … | head`) is not an error worth dying for; any
/// other failure (a full disk behind `> file`) is remembered, and makes the exit code 1.
pub fn say(line: &str) {
    let _ = write_stdout(format!("{line}\n").as_bytes());
}

/// Writes `bytes` to stdout and flushes; a failure other than a closed pipe is returned (and
/// remembered for the exit code).
pub fn write_stdout(bytes: &[u8]) -> Result<(), Failure> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(bytes).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            let message = format!("cannot write to the standard output: {e}");
            STDOUT_ERROR.lock().unwrap_or_else(|p| p.into_inner()).get_or_insert_with(|| message.clone());
            Err(Failure::Runtime(message))
        }
        _ => Ok(()),
    }
}

/// Whether everything written to stdout reached it.
fn stdout_status() -> Result<(), Failure> {
    use std::io::Write;
    let _ = write_stdout(b"");
    let _ = std::io::stdout().flush();
    match STDOUT_ERROR.lock().unwrap_or_else(|p| p.into_inner()).take() {
        Some(message) => Err(Failure::Runtime(message)),
        None => Ok(()),
    }
}

/// Every error is one line (control characters from file names or scene text are escaped).
fn report_error(message: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "error: {}", reflet::scene::error::one_line(message));
}

fn check(path: &std::path::Path, mitsuba: &scene_args::MitsubaArgs) -> Result<(), Failure> {
    let (scene, s, _) = scene_args::load(path, &Default::default(), mitsuba)?;
    for w in &scene.warnings {
        eprintln!("warning: {}", reflet::scene::error::one_line(w));
    }
    let count = |n: usize, what: &str| format!("{n} {what}{}", if n == 1 { "" } else { "s" });
    say(&format!(
        "ok: {} — {}×{}, {} spp, {}, {}, {}",
        path.display(),
        s.width,
        s.height,
        s.spp,
        count(scene.objects.len(), "object"),
        count(scene.lights.len(), "light"),
        count(scene.materials.len(), "material")
    ));
    Ok(())
}
