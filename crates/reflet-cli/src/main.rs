//! `reflet`: render scenes, reproduce the seed report's figures, validate scene files, and study BRDFs.

mod brdf;
mod denoise;
mod figures;
mod interrupt;
mod render_cmd;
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
        /// The scene file (.toml or .json).
        scene: PathBuf,
    },
    /// Write a procedural daylight sky (Preetham et al. 1999, with the sun) as an equirectangular EXR.
    Sky(sky_cmd::SkyArgs),
    /// The BRDF laboratory: plot a lobe, measure albedo, light a sphere, run the validation battery.
    Brdf {
        #[command(subcommand)]
        command: brdf::BrdfCommand,
    },
}

/// Refuses an output path whose folder does not exist, before any work.
pub fn check_folder(path: &std::path::Path) -> Result<(), Failure> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
    if !dir.is_dir() {
        return Err(Failure::Input(format!(
            "{}: the folder {} does not exist; create it first",
            path.display(),
            dir.display()
        )));
    }
    Ok(())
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
        Command::Check { scene } => check(&scene),
        Command::Sky(args) => sky_cmd::run(args),
        Command::Brdf { command } => brdf::run(command),
    };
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

/// Prints to stdout; a closed pipe (`reflet … | head`) is not an error worth dying for.
pub fn say(line: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stdout(), "{line}");
}

/// Every error is one line (control characters from file names or scene text are escaped).
fn report_error(message: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "error: {}", reflet::scene::error::one_line(message));
}

fn check(path: &std::path::Path) -> Result<(), Failure> {
    let scene = reflet::scene::load_file(path, &Default::default())?;
    for w in &scene.warnings {
        eprintln!("warning: {w}");
    }
    let s = scene.settings;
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
