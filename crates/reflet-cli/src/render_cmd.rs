//! `reflet render`: one scene to one image.

use crate::{Failure, denoise, interrupt, seed};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use reflet::checkpoint::{self, Header};
use reflet::film::{AovFilm, ImageFormat, aov_path};
use reflet::integrator::aov::Aov;
use reflet::io::FileId;
use reflet::render::{RenderReport, render, render_with_aovs};
use reflet::resources::{MemoryBudget, MemoryEstimate};
use reflet::scene::build::{MAX_SIDE, MAX_SPP};
use reflet::scene::{LoadOptions, Overrides, SceneFormat, load_str};
use reflet::{Film, RenderSettings, Scene};
use std::io::IsTerminal;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

/// Arguments of `reflet render`.
#[derive(Args)]
pub struct RenderArgs {
    /// The scene file (.toml, .json, or Mitsuba 3 .xml); without one, the seed's Figure 1.
    scene: Option<PathBuf>,
    #[command(flatten)]
    mitsuba: crate::scene_args::MitsubaArgs,
    /// Output image: .png (8-bit) or .exr (linear float). Default: the scene's name with .png.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Samples per pixel, 1 … 2²⁰ (overrides the scene's).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=i64::from(MAX_SPP)))]
    spp: Option<u32>,
    /// Image width in pixels (overrides the scene's).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=i64::from(MAX_SIDE)))]
    width: Option<u32>,
    /// Image height in pixels (overrides the scene's).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=i64::from(MAX_SIDE)))]
    height: Option<u32>,
    /// Seed of the random numbers (overrides the scene's).
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads (default: one per core). The image does not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    threads: Option<u32>,
    /// Stop after the pass that ends past this time (e.g. 30s, 10m, 1h30m) and write the image so far.
    #[arg(long, value_name = "DURATION", allow_hyphen_values = true)]
    time_limit: Option<String>,
    /// Save the film to this file, so that the render can be resumed with --resume.
    #[arg(long, value_name = "FILE")]
    checkpoint: Option<PathBuf>,
    /// How often to save the checkpoint (after the pass that ends past this interval). Default: 60s.
    #[arg(long, value_name = "DURATION", allow_hyphen_values = true)]
    checkpoint_every: Option<String>,
    /// Continue the render saved in this checkpoint (and keep saving into it unless --checkpoint says
    /// otherwise). Size, spp and seed are the checkpoint's.
    #[arg(long, value_name = "FILE")]
    resume: Option<PathBuf>,
    /// Refuse a render that needs more memory than this (e.g. 2GiB), besides the machine's available.
    #[arg(long, value_name = "SIZE", allow_hyphen_values = true)]
    max_memory: Option<String>,
    /// Also write auxiliary images beside the output, as linear EXR: a comma-separated list of
    /// `albedo`, `normal`, `depth` (`-o out.png --aov albedo,normal` writes out.albedo.exr and
    /// out.normal.exr). They are taken with the image's own samples and survive --resume.
    #[arg(long, value_name = "LIST")]
    aov: Option<String>,
    /// Also write the image denoised by Intel Open Image Denoise, as OUT-STEM.denoised.EXT beside the raw
    /// OUT, guided by albedo and normal AOVs (taken with the image's samples; written only if --aov asks).
    /// Needs a build with OIDN: see docs/denoising.md.
    #[arg(long)]
    denoise: bool,
    /// Print nothing but errors.
    #[arg(short, long)]
    quiet: bool,
    /// Print geometry and ray statistics: triangles, BVH nodes, build time, memory, rays, Mrays/s.
    #[arg(long)]
    stats: bool,
}

/// How often checkpoints are saved when `--checkpoint-every` is not given.
const DEFAULT_CHECKPOINT_EVERY: Duration = Duration::from_secs(60);

pub fn run(args: RenderArgs) -> Result<(), Failure> {
    // From the start: a signal while the scene loads exits at once (there is nothing to save yet).
    interrupt::listen(args.quiet);
    // Before loading: building a large mesh's BVH already uses the thread pool.
    set_threads(args.threads)?;
    let time_limit = args.time_limit.as_deref().map(|t| duration("--time-limit", t)).transpose()?;
    let checkpoint_every = args.checkpoint_every.as_deref().map(|t| duration("--checkpoint-every", t)).transpose()?;
    let max_memory = args.max_memory.as_deref().map(|m| size("--max-memory", m)).transpose()?;
    let mut aovs = args.aov.as_deref().map(parse_aovs).transpose()?.unwrap_or_default();
    let checkpoint_path = args.checkpoint.clone().or_else(|| args.resume.clone());
    if checkpoint_every.is_some() && checkpoint_path.is_none() {
        return Err(Failure::Input(
            "--checkpoint-every: there is no checkpoint to save (help: add --checkpoint FILE)".into(),
        ));
    }

    // A resumed render takes its size, sample count and seed from the checkpoint unless told otherwise
    // (and is refused if told otherwise).
    let resume_header = args.resume.as_deref().map(checkpoint::read_header).transpose().map_err(input)?;
    let overrides = Overrides {
        width: args.width.or(resume_header.map(|h| h.width)),
        height: args.height.or(resume_header.map(|h| h.height)),
        spp: args.spp.or(resume_header.map(|h| h.spp)),
        seed: args.seed.or(resume_header.map(|h| h.seed)),
    };
    // One budget for everything: what loading reads and decodes, then the film and its buffers.
    let budget = MemoryBudget::for_process(max_memory);
    let options = LoadOptions {
        overrides,
        allow_outside: args.mitsuba.allow_outside,
        memory_limit: budget.limit().map(|(m, s)| (m, s.to_owned())),
        cancel: Some(interrupt::shared_flag()),
    };
    let ((scene, settings), default_name, scene_name) = match &args.scene {
        Some(path) => {
            let (scene, settings, scene_aovs) = crate::scene_args::load(path, &options, &args.mitsuba)?;
            // The AOVs a Mitsuba scene's `aov` integrator names, unless --aov says which.
            if args.aov.is_none() && !scene_aovs.is_empty() {
                aovs = parse_aovs(&scene_aovs.join(","))?;
            }
            (
                (scene, settings),
                path.file_stem().map_or_else(|| "render".into(), |s| s.to_os_string()),
                path.display().to_string(),
            )
        }
        None => {
            let (name, text) = seed::SEED_SCENES[0];
            let scene_name = format!("<built-in {name}>");
            (load_str(&scene_name, text, SceneFormat::Toml, &overrides)?, name.into(), scene_name)
        }
    };
    for w in &scene.warnings {
        eprintln!("warning: {}", reflet::scene::error::one_line(w));
    }
    // The default image: the scene's name (as the system spells it, UTF-8 or not) with .png.
    let output = args.output.unwrap_or_else(|| {
        let mut name = default_name;
        name.push(".png");
        PathBuf::from(name)
    });
    check_output(&output)?;
    let denoised = (args.denoise || settings.denoise).then(|| denoised_path(&output));
    if denoised.is_some() && !denoise::AVAILABLE {
        return Err(Failure::Input(denoise::HOW_TO_GET.to_owned()));
    }
    // The denoiser's guides are rendered whether or not their files are asked for.
    let mut rendered_aovs = aovs.clone();
    if denoised.is_some() {
        for guide in [Aov::Albedo, Aov::Normal] {
            if !rendered_aovs.contains(&guide) {
                rendered_aovs.push(guide);
            }
        }
    }
    let aov_outputs: Vec<(Aov, PathBuf)> = aovs.iter().map(|&a| (a, aov_path(&output, a))).collect();
    check_outputs(
        &scene,
        &output,
        &aov_outputs,
        denoised.as_deref(),
        checkpoint_path.as_deref(),
        args.resume.as_deref(),
    )?;
    check_memory(&scene_name, &scene, &settings, rendered_aovs.len(), budget.limit())?;

    let mut previous_invalid = (0, None);
    let mut film = match &args.resume {
        Some(path) => {
            let saved = checkpoint::read(path).map_err(input)?;
            saved.check_scene(path, &scene, &settings).map_err(input)?;
            previous_invalid = (saved.header.invalid_samples, saved.header.first_invalid_pixel);
            saved.film
        }
        None => Film::new(settings.width, settings.height),
    };
    let resumed_from = film.samples_per_pixel();

    let existed = output.exists();
    interrupt::rendering();
    let mut aov_film =
        (!rendered_aovs.is_empty()).then(|| AovFilm::new(settings.width, settings.height, &rendered_aovs));
    let mut saver = checkpoint_path.as_deref().map(|path| Saver {
        path,
        every: checkpoint_every.unwrap_or(DEFAULT_CHECKPOINT_EVERY),
        last: Instant::now(),
        previous_invalid,
        failures: 0,
        last_error: None,
        quiet: args.quiet,
    });
    let bar = progress_bar(!args.quiet && std::io::stderr().is_terminal());
    let start = Instant::now();
    let mut report = render_with_aovs(
        &scene,
        &settings,
        &mut film,
        aov_film.as_mut(),
        &|p| bar.set_position((p.fraction * 1000.0) as u64),
        interrupt::flag(),
        &mut |film, report| {
            if let Some(saver) = saver.as_mut()
                && saver.last.elapsed() >= saver.every
            {
                // A checkpoint that cannot be written is a warning: the render goes on.
                saver.save(&scene, &settings, film, report);
            }
            match time_limit {
                Some(limit) if start.elapsed() >= limit => ControlFlow::Break(()),
                _ => ControlFlow::Continue(()),
            }
        },
    );
    let elapsed = start.elapsed();
    bar.finish_and_clear();
    if film.samples_per_pixel() == 0 {
        // Stopped before the first pass ended: nothing to save, and nothing is overwritten.
        let signal = interrupt::received().unwrap_or(2);
        if !args.quiet {
            crate::say(&format!(
                "interrupted by {} before the first pass ended: nothing written",
                interrupt::name(signal)
            ));
        }
        return Err(Failure::Signalled(interrupt::exit_code(signal)));
    }
    // The checkpoint first: it is what lets the work go on. If it cannot be saved, the image still is.
    if let Some(saver) = saver.as_mut() {
        saver.save(&scene, &settings, &film, &report);
    }
    report.invalid_samples += previous_invalid.0;
    report.first_invalid_pixel = previous_invalid.1.or(report.first_invalid_pixel);
    // The AOVs hold the image's passes, unless a signal stopped them catching up with a resumed film.
    let aovs_complete = aov_film.as_ref().is_some_and(|a| a.samples_per_pixel() == film.samples_per_pixel());
    // The image and its AOVs are encoded side by side (an EXR's compression is as long as a quick render).
    let (image, aovs) = rayon::join(
        || film.write(&output, settings.display),
        || match aov_film.as_ref().filter(|_| aovs_complete) {
            Some(a) => aov_outputs.par_iter().try_for_each(|(aov, path)| a.write(*aov, path)),
            None => Ok(()),
        },
    );
    image.and(aovs).map_err(|e| Failure::Runtime(e.to_string()))?;
    let denoise_seconds = match (&denoised, aov_film.as_ref().filter(|_| aovs_complete)) {
        (Some(path), Some(a)) => Some(write_denoised(&film, a, path, settings.display)?),
        _ => None,
    };
    if let Some(saver) = saver.as_ref().filter(|s| s.last_error.is_some()) {
        eprintln!(
            "warning: {}: the last checkpoint could not be saved ({} of the saves failed); the image {} holds {} of {} samples per pixel",
            saver.path.display(),
            saver.failures,
            output.display(),
            report.samples_per_pixel,
            settings.spp
        );
    }
    let signal = interrupt::received();
    if !args.quiet {
        let mut line = summary(&output, &settings, &report, elapsed);
        if resumed_from > 0 {
            line.push_str(&format!("; resumed from {resumed_from} spp"));
        }
        crate::say(&line);
        match (&denoised, denoise_seconds) {
            (Some(path), Some(s)) => {
                crate::say(&format!("denoised: {} (Open Image Denoise, {s:.3} s)", path.display()));
            }
            (Some(path), None) => crate::say(&format!(
                "not denoised ({}): interrupted while the albedo and normal caught up with the resumed film",
                path.display()
            )),
            _ => {}
        }
        if !aov_outputs.is_empty() {
            let names: Vec<String> = aov_outputs.iter().map(|(_, p)| p.display().to_string()).collect();
            crate::say(&if aovs_complete {
                format!("AOVs: {}", names.join(", "))
            } else {
                format!(
                    "AOVs not written ({}): interrupted while they caught up with the resumed film",
                    names.join(", ")
                )
            });
        }
        if report.samples_per_pixel < settings.spp {
            let why = match signal {
                Some(name) => format!("interrupted by {}", interrupt::name(name)),
                None if report.stopped => "stopped at the time limit".to_owned(),
                None => "stopped".to_owned(),
            };
            let how = match &checkpoint_path {
                Some(ck) => format!("resume with --resume {}", ck.display()),
                None => "add --checkpoint FILE to be able to resume".to_owned(),
            };
            let replaced =
                if existed { format!(" (it replaced the previous {})", output.display()) } else { String::new() };
            crate::say(&format!(
                "{why}: the image holds {} of {} samples per pixel{replaced}; {how}",
                report.samples_per_pixel, settings.spp
            ));
        }
    }
    if args.stats {
        crate::say(&stats(&scene, &report, elapsed));
    }
    match signal {
        Some(signal) => Err(Failure::Signalled(interrupt::exit_code(signal))),
        None => Ok(()),
    }
}

/// Saves checkpoints every `every`; a save that fails is a warning (said once, and again when saving
/// works again), never the end of the render.
struct Saver<'a> {
    path: &'a Path,
    every: Duration,
    last: Instant,
    /// Invalid samples counted before this run (from the resumed checkpoint).
    previous_invalid: (u64, Option<(u32, u32)>),
    /// Saves that failed.
    failures: u32,
    /// The error of the last save, if it failed.
    last_error: Option<checkpoint::CheckpointError>,
    quiet: bool,
}

impl Saver<'_> {
    /// Saves `film`; `report` is this run's so far.
    fn save(&mut self, scene: &Scene, settings: &RenderSettings, film: &Film, report: &RenderReport) {
        let header = Header::new(
            scene,
            settings,
            film,
            self.previous_invalid.0 + report.invalid_samples,
            self.previous_invalid.1.or(report.first_invalid_pixel),
        );
        match checkpoint::write(self.path, &header, film) {
            Err(e) => {
                if self.last_error.is_none() {
                    eprintln!("warning: {e}; the render goes on without it");
                }
                self.failures += 1;
                self.last_error = Some(e);
            }
            Ok(()) => {
                if self.last_error.take().is_some() && !self.quiet {
                    eprintln!("note: {}: the checkpoint is saved again", self.path.display());
                }
            }
        }
        self.last = Instant::now();
    }
}

fn input(e: impl std::fmt::Display) -> Failure {
    Failure::Input(e.to_string())
}

/// A duration such as `30s`, `10m`, `1h30m`, `500ms`.
fn duration(flag: &str, text: &str) -> Result<Duration, Failure> {
    humantime::parse_duration(text).map_err(|e| {
        Failure::Input(format!("{flag} {text}: not a duration ({e}) (help: write it like 30s, 10m, 1h30m or 500ms)"))
    })
}

/// A size such as `2GiB` or `800MB`.
fn size(flag: &str, text: &str) -> Result<u64, Failure> {
    reflet::resources::parse_bytes(text)
        .ok_or_else(|| Failure::Input(format!("{flag} {text}: not a size (help: write it like 512MiB, 2GiB or 800MB)")))
}

/// Refuses, before rendering, outputs that would replace a file the render reads (the scene, a mesh,
/// a texture, compared by device and inode), a FIFO, a device or a link, or each other: the image, its
/// AOVs and the checkpoint (which may be the resumed one, and only that may be read and written).
fn check_outputs(
    scene: &Scene,
    output: &Path,
    aovs: &[(Aov, PathBuf)],
    denoised: Option<&Path>,
    checkpoint: Option<&Path>,
    resume: Option<&Path>,
) -> Result<(), Failure> {
    let refuse = |e: reflet::io::OutputError| Failure::Input(e.to_string());
    let mut inputs = scene.inputs.clone();
    inputs.extend(resume.and_then(FileId::of_path));
    reflet::io::check_output(output, "the image", &inputs).map_err(refuse)?;
    for (aov, path) in aovs {
        reflet::io::check_output(path, &format!("the {} AOV", aov.name()), &inputs).map_err(refuse)?;
    }
    if let Some(d) = denoised {
        reflet::io::check_output(d, "the denoised image", &inputs).map_err(refuse)?;
    }
    if let Some(ck) = checkpoint {
        reflet::io::check_output(ck, "the checkpoint", &scene.inputs).map_err(refuse)?;
    }
    // Two outputs of one path: the same folder and name (neither need exist yet).
    let place = |p: &Path| (reflet::io::folder_of(p).canonicalize().ok(), p.file_name().map(|n| n.to_owned()));
    let named: Vec<(&Path, String)> = std::iter::once((output, "the image".to_owned()))
        .chain(aovs.iter().map(|(a, p)| (p.as_path(), format!("the {} AOV", a.name()))))
        .chain(denoised.map(|d| (d, "the denoised image".to_owned())))
        .chain(checkpoint.map(|c| (c, "the checkpoint".to_owned())))
        .collect();
    for (i, (a, what_a)) in named.iter().enumerate() {
        if let Some((_, what_b)) = named[..i].iter().find(|(b, _)| place(a) == place(b)) {
            let help =
                if what_a == "the checkpoint" { "name the checkpoint e.g. render.ck" } else { "name another output" };
            return Err(Failure::Input(format!(
                "{}: {what_a} and {what_b} cannot be the same file (help: {help})",
                a.display()
            )));
        }
    }
    Ok(())
}

/// Where `--denoise` writes: `OUT-STEM.denoised.EXT` beside `OUT`.
pub fn denoised_path(output: &Path) -> PathBuf {
    let stem = output.file_stem().map_or("render".into(), |s| s.to_string_lossy().into_owned());
    let ext = output.extension().map_or("png".into(), |e| e.to_string_lossy().into_owned());
    output.with_file_name(format!("{stem}.denoised.{ext}"))
}

/// Denoises the film with its albedo and normal AOVs and writes the result like the film (same format
/// and display); returns the denoiser's time in seconds.
fn write_denoised(film: &Film, aovs: &AovFilm, path: &Path, display: reflet::film::Display) -> Result<f64, Failure> {
    let (w, h) = (film.width(), film.height());
    let colour: Vec<f32> = film.linear_pixels().iter().flat_map(|p| p.to_array()).collect();
    let guide = |aov: Aov| -> Vec<f32> { aovs.pixels(aov).unwrap_or_default().into_iter().flatten().collect() };
    let start = Instant::now();
    let clean = denoise::denoise(w, h, &colour, &guide(Aov::Albedo), &guide(Aov::Normal)).map_err(Failure::Runtime)?;
    let seconds = start.elapsed().as_secs_f64();
    let sums: Vec<[f64; 3]> =
        clean.chunks_exact(3).map(|p| [f64::from(p[0]), f64::from(p[1]), f64::from(p[2])]).collect();
    Film::from_sums(w, h, sums, 1).write(path, display).map_err(|e| Failure::Runtime(e.to_string()))?;
    Ok(seconds)
}

/// `--stats`: the scene's geometry, its measured materials and the render's ray throughput.
pub fn stats(scene: &Scene, report: &RenderReport, elapsed: Duration) -> String {
    let g = scene.geometry_stats;
    let secs = elapsed.as_secs_f64().max(1e-9);
    let left_out = match (g.duplicate_triangles, g.degenerate_triangles) {
        (0, 0) => String::new(),
        (d, z) => format!(" (left out: {d} duplicate and {z} degenerate triangles)"),
    };
    measured_stats(scene)
        + &format!(
            "stats: {} objects, {} meshes, {} triangles ({} with instances){left_out}, {} BVH nodes, {} shape blocks, \
         built in {:.3} s, {:.1} MiB of geometry; {} rays traced in {:.3} s, {:.2} Mrays/s",
            scene.objects.len(),
            g.meshes,
            g.triangles,
            g.instanced_triangles,
            g.bvh_nodes,
            g.shape_blocks,
            g.build_seconds,
            g.bytes as f64 / (1024.0 * 1024.0),
            report.rays,
            secs,
            report.rays as f64 / 1e6 / secs
        )
}

/// One line per measured material (its table and sampling tables' memory, the tables' build time),
/// each table counted once.
fn measured_stats(scene: &Scene) -> String {
    let mut seen = std::collections::HashSet::new();
    let mut out = String::new();
    for m in &scene.materials {
        if let reflet::bsdf::Bsdf::Measured(b) = &m.bsdf
            && seen.insert(b.id())
        {
            let s = b.stats();
            out += &format!(
                "stats: measured material `{}` ({}): {:.1} MiB (table and sampling tables), {} entries with data, sampling tables built in {:.3} s\n",
                m.name,
                b.name(),
                s.bytes as f64 / (1024.0 * 1024.0),
                s.entries_with_data,
                s.build_seconds
            );
        }
    }
    out
}

/// `--aov albedo,normal`: the AOVs named, each once, in the order given.
fn parse_aovs(list: &str) -> Result<Vec<Aov>, Failure> {
    let names = || Aov::ALL.iter().map(|a| a.name()).collect::<Vec<_>>().join(", ");
    let mut aovs = Vec::new();
    for name in list.split(',').map(str::trim) {
        let Some(aov) = Aov::from_name(name) else {
            let near = reflet::scene::error::closest(name, Aov::ALL.iter().map(|a| a.name()))
                .map_or(String::new(), |n| format!("did you mean `{n}`? "));
            return Err(Failure::Input(format!(
                "--aov {list}: unknown AOV `{name}` (help: {near}give a comma-separated list of {})",
                names()
            )));
        };
        if !aovs.contains(&aov) {
            aovs.push(aov);
        }
    }
    Ok(aovs)
}

/// Refuses a render whose estimated memory (the scene already loaded, and the film and buffers to
/// come) exceeds `limit`, the budget taken before loading: the machine's available memory, the
/// process's limits, or `--max-memory`.
fn check_memory(
    scene_name: &str,
    scene: &Scene,
    settings: &RenderSettings,
    aovs: usize,
    limit: Option<(u64, &str)>,
) -> Result<(), Failure> {
    let mut estimate = MemoryEstimate::for_render(scene, settings);
    if aovs > 0 {
        let pixels = u64::from(settings.width) * u64::from(settings.height);
        // Sums and pass buffer (three f64 each), and the f32 copy written out.
        estimate.add("AOVs", pixels * aovs as u64 * (24 + 24 + 12));
    }
    match limit {
        Some((available, source)) => estimate.check(available, source).map_err(|e| {
            let (w, h) = (settings.width, settings.height);
            Failure::Input(format!("{scene_name}: {w}×{h} pixels: {e} (help: render a smaller image)"))
        }),
        None => Ok(()),
    }
}

fn progress_bar(show: bool) -> ProgressBar {
    if show {
        let bar = ProgressBar::new(1000);
        bar.set_style(
            ProgressStyle::with_template("{spinner} [{elapsed_precise}] {wide_bar} {percent:>3}% eta {steady_eta}")
                .unwrap()
                .with_key("steady_eta", steady_eta),
        );
        bar
    } else {
        ProgressBar::hidden()
    }
}

/// The time left as elapsed × (1 − f)/f: passes cover the whole image, so progress is even and this
/// linear estimate holds still, where indicatif's rate average swings while it fills. Shown once it
/// rests on a second of work and 1 % of the render.
fn steady_eta(state: &indicatif::ProgressState, w: &mut dyn std::fmt::Write) {
    let (f, elapsed) = (f64::from(state.fraction()), state.elapsed().as_secs_f64());
    if f < 0.01 || elapsed < 1.0 {
        let _ = w.write_str("…");
        return;
    }
    let left = (elapsed * (1.0 - f) / f).round() as u64;
    let _ = match left {
        0..60 => write!(w, "{left}s"),
        60..3600 => write!(w, "{}m{:02}s", left / 60, left % 60),
        _ => write!(w, "{}h{:02}m", left / 3600, left % 3600 / 60),
    };
}

/// Refuses an output path reflet cannot write, before any rendering: an unknown format, a missing
/// folder, a FIFO, a device or a link.
pub fn check_output(path: &Path) -> Result<(), Failure> {
    ImageFormat::from_path(path).map_err(|e| Failure::Input(e.to_string()))?;
    crate::check_folder(path)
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
pub fn render_with_progress(
    scene: &Scene,
    settings: &RenderSettings,
    show_progress: bool,
) -> (Film, RenderReport, Duration) {
    let mut film = Film::new(settings.width, settings.height);
    let bar = progress_bar(show_progress);
    let cancel = AtomicBool::new(false);
    let start = Instant::now();
    let report = render(scene, settings, &mut film, &|p| bar.set_position((p.fraction * 1000.0) as u64), &cancel);
    let elapsed = start.elapsed();
    bar.finish_and_clear();
    (film, report, elapsed)
}

/// The closing line: what was written, how long it took, how fast.
pub fn summary(output: &Path, s: &RenderSettings, report: &RenderReport, elapsed: Duration) -> String {
    let secs = elapsed.as_secs_f64();
    let samples = match report.samples_per_pixel {
        n if n == s.spp => format!("{n} spp"),
        n => format!("{n} of {} spp", s.spp),
    };
    let mut line = format!(
        "{}: {}×{}, {samples}, {:.3} s, {:.1} M rays ({:.1} M rays/s)",
        output.display(),
        s.width,
        s.height,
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
