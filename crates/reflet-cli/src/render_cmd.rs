//! `reflet render`: one scene to one image.

use crate::{Failure, seed};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use reflet::film::ImageFormat;
use reflet::render::{RenderReport, render};
use reflet::scene::{Overrides, SceneFormat, load_file, load_str};
use reflet::{Film, Scene};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

/// Arguments of `reflet render`.
#[derive(Args)]
pub struct RenderArgs {
    /// The scene file (.toml or .json); without one, the seed's Figure 1.
    scene: Option<PathBuf>,
    /// Output image: .png (8-bit) or .exr (linear float). Default: the scene's name with .png.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Samples per pixel (overrides the scene's).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    spp: Option<u32>,
    /// Image width in pixels (overrides the scene's).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    width: Option<u32>,
    /// Image height in pixels (overrides the scene's).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    height: Option<u32>,
    /// Seed of the random numbers (overrides the scene's).
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads (default: one per core). The image does not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    threads: Option<u32>,
    /// Print nothing but errors.
    #[arg(short, long)]
    quiet: bool,
    /// Print geometry and ray statistics: triangles, BVH nodes, build time, memory, rays, Mrays/s.
    #[arg(long)]
    stats: bool,
}

pub fn run(args: RenderArgs) -> Result<(), Failure> {
    // Before loading: building a large mesh's BVH already uses the thread pool.
    set_threads(args.threads)?;
    let overrides = Overrides { width: args.width, height: args.height, spp: args.spp, seed: args.seed };
    let (scene, default_name) = match &args.scene {
        Some(path) => (
            load_file(path, &overrides)?,
            path.file_stem().map_or("render".into(), |s| s.to_string_lossy().into_owned()),
        ),
        None => {
            let (name, text) = seed::SEED_SCENES[0];
            (load_str(&format!("<built-in {name}>"), text, SceneFormat::Toml, &overrides)?, name.to_owned())
        }
    };
    for w in &scene.warnings {
        eprintln!("warning: {w}");
    }
    let output = args.output.unwrap_or_else(|| PathBuf::from(format!("{default_name}.png")));
    check_output(&output)?;
    let (film, report, elapsed) = render_with_progress(&scene, !args.quiet && std::io::stderr().is_terminal());
    film.write(&output, scene.settings.display).map_err(|e| Failure::Runtime(e.to_string()))?;
    if !args.quiet {
        crate::say(&summary(&output, &scene, &report, elapsed));
    }
    if args.stats {
        println!("{}", stats(&scene, &report, elapsed));
    }
    Ok(())
}

/// `--stats`: the scene's geometry and the render's ray throughput.
pub fn stats(scene: &Scene, report: &RenderReport, elapsed: Duration) -> String {
    let g = scene.geometry_stats;
    let secs = elapsed.as_secs_f64().max(1e-9);
    format!(
        "stats: {} objects, {} meshes, {} triangles ({} with instances), {} BVH nodes, built in {:.3} s, \
         {:.1} MiB of geometry; {} rays traced in {:.3} s, {:.2} Mrays/s",
        scene.objects.len(),
        g.meshes,
        g.triangles,
        g.instanced_triangles,
        g.bvh_nodes,
        g.build_seconds,
        g.bytes as f64 / (1024.0 * 1024.0),
        report.rays,
        secs,
        report.rays as f64 / 1e6 / secs
    )
}

/// Refuses an output path reflet cannot write, before any rendering.
pub fn check_output(path: &Path) -> Result<(), Failure> {
    ImageFormat::from_path(path).map_err(|e| Failure::Input(e.to_string()))?;
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !dir.is_dir() {
        return Err(Failure::Input(format!(
            "{}: the folder {} does not exist; create it first",
            path.display(),
            dir.display()
        )));
    }
    Ok(())
}

/// Sizes rayon's global pool once per process.
pub fn set_threads(threads: Option<u32>) -> Result<(), Failure> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        builder = builder.num_threads(n as usize);
    }
    builder.build_global().map_err(|e| Failure::Runtime(format!("cannot start the worker threads: {e}")))
}

/// Renders the whole scene, with a progress bar on stderr when `show_progress`.
pub fn render_with_progress(scene: &Scene, show_progress: bool) -> (Film, RenderReport, Duration) {
    let mut film = Film::new(scene.settings.width, scene.settings.height);
    let bar = if show_progress {
        let bar = ProgressBar::new(1000);
        bar.set_style(
            ProgressStyle::with_template("{spinner} [{elapsed_precise}] {wide_bar} {percent:>3}% eta {eta}").unwrap(),
        );
        bar
    } else {
        ProgressBar::hidden()
    };
    let cancel = AtomicBool::new(false);
    let start = Instant::now();
    let report = render(scene, &mut film, &|p| bar.set_position((p.fraction * 1000.0) as u64), &cancel);
    let elapsed = start.elapsed();
    bar.finish_and_clear();
    (film, report, elapsed)
}

/// The closing line: what was written, how long it took, how fast.
pub fn summary(output: &Path, scene: &Scene, report: &RenderReport, elapsed: Duration) -> String {
    let s = scene.settings;
    let secs = elapsed.as_secs_f64();
    let mut line = format!(
        "{}: {}×{}, {} spp, {:.3} s, {:.1} M rays ({:.1} M rays/s)",
        output.display(),
        s.width,
        s.height,
        report.samples_per_pixel,
        secs,
        report.rays as f64 / 1e6,
        report.rays as f64 / 1e6 / secs.max(1e-9)
    );
    if report.invalid_samples > 0 {
        let (x, y) = report.first_invalid_pixel.unwrap_or_default();
        line.push_str(&format!(
            "; {} NaN/infinite samples dropped, the first at pixel ({x}, {y})",
            report.invalid_samples
        ));
    }
    line
}
