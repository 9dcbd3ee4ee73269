//! Long renders lose nothing, tested on the real binary: SIGINT and SIGTERM save the passes done and
//! exit 130 / 143 within a second; a second signal exits at once without writing; kill -9 while a
//! checkpoint is being written leaves the previous one valid; an interrupted render resumed from its
//! checkpoint ends byte for byte as an uninterrupted one; --time-limit stops at a pass boundary.
#![cfg(unix)]

mod common;

use common::temp_dir;
use reflet::checkpoint;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn start(args: &[&str], cwd: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_reflet"))
        .args(args)
        .current_dir(cwd)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn signal(child: &Child, name: &str) {
    let status = Command::new("kill").args([&format!("-{name}"), &child.id().to_string()]).status().unwrap();
    assert!(status.success());
}

/// Waits for `path` to exist, polling every millisecond, for at most `limit`.
fn wait_for(path: &Path, limit: Duration) {
    let start = Instant::now();
    while !path.exists() {
        assert!(start.elapsed() < limit, "{} did not appear within {limit:?}", path.display());
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// `(exit code, stdout, stderr, seconds from now to the exit)`.
fn finish(child: Child) -> (Option<i32>, String, String, f64) {
    let t = Instant::now();
    let out = child.wait_with_output().unwrap();
    let s = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
    (out.status.code(), s(&out.stdout), s(&out.stderr), t.elapsed().as_secs_f64())
}

/// "… holds N of M samples per pixel" → N.
fn samples_held(stdout: &str) -> u32 {
    let at = stdout.find("holds ").unwrap_or_else(|| panic!("no sample count in {stdout:?}"));
    stdout[at + 6..].split_whitespace().next().unwrap().parse().unwrap()
}

/// The seed's Figure 1 at 128×96: each pass of 16 spp takes milliseconds, the whole render about a
/// second (at 64×48 it became too short to be interrupted reliably once Figure 1 went lane-wise).
const LONG: &[&str] = &["render", "--width", "128", "--height", "96", "--spp", "4096", "-o", "out.exr"];

fn interrupt_after_first_pass(signal_name: &str, code: i32) {
    let dir = temp_dir(signal_name);
    let mut args = LONG.to_vec();
    args.extend(["--checkpoint", "render.ck", "--checkpoint-every", "0s"]);
    let child = start(&args, &dir);
    // The first checkpoint is saved after the first pass.
    wait_for(&dir.join("render.ck"), Duration::from_secs(60));
    signal(&child, signal_name);
    let (status, stdout, stderr, seconds) = finish(child);
    assert_eq!(status, Some(code), "{stdout}\n{stderr}");
    assert!(seconds < 1.0, "took {seconds:.2} s to stop");
    assert!(stdout.contains(&format!("interrupted by SIG{signal_name}")), "{stdout}");
    let held = samples_held(&stdout);
    assert!((16..4096).contains(&held) && held % 16 == 0, "{held}");
    // The image is the film the checkpoint holds: the samples reported, developed.
    let saved = checkpoint::read(&dir.join("render.ck")).unwrap();
    assert_eq!(saved.film.samples_per_pixel(), held);
    let image = image::open(dir.join("out.exr")).unwrap().to_rgb32f();
    assert_eq!(image.dimensions(), (128, 96));
    let expected: Vec<f32> = saved.film.linear_pixels().iter().flat_map(|c| [c.x, c.y, c.z]).collect();
    assert_eq!(image.as_raw(), &expected);
    assert!(std::fs::read_dir(&dir).unwrap().all(|e| !e.unwrap().file_name().to_string_lossy().ends_with(".tmp")));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sigint_after_the_first_pass_saves_it_and_exits_130_within_a_second() {
    interrupt_after_first_pass("INT", 130);
}

#[test]
fn sigterm_saves_and_exits_143() {
    interrupt_after_first_pass("TERM", 143);
}

/// 1024×1024 of background only: a pass (1 spp) takes little time, a checkpoint is 25 MB to write.
fn big_empty_render(dir: &Path) -> Vec<&'static str> {
    std::fs::write(dir.join("empty.toml"), "[camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, 1]\n").unwrap();
    vec![
        "render",
        "empty.toml",
        "--width",
        "1024",
        "--height",
        "1024",
        "--spp",
        "15",
        "-o",
        "out.png",
        "--checkpoint",
        "render.ck",
        "--checkpoint-every",
        "0s",
    ]
}

/// The temporary file of a save of `name` in `dir` under way (`.NAME.XXXXXXXX.tmp`, its middle
/// random), if there is one.
fn temporary(dir: &Path, name: &str) -> Option<PathBuf> {
    let prefix = format!(".{name}.");
    std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .find(|p| p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with(&prefix) && n.ends_with(".tmp")))
}

/// Spins until a temporary file of `name` appears in `dir`, for at most `limit`; the file, if it did.
fn spin_for(dir: &Path, name: &str, limit: Duration) -> Option<PathBuf> {
    let start = Instant::now();
    loop {
        if let Some(tmp) = temporary(dir, name) {
            return Some(tmp);
        }
        if start.elapsed() > limit {
            return None;
        }
        std::hint::spin_loop();
    }
}

#[test]
fn a_second_sigint_exits_at_once_without_writing() {
    let dir = temp_dir("twice");
    let child = start(&big_empty_render(&dir), &dir);
    wait_for(&dir.join("render.ck"), Duration::from_secs(60));
    signal(&child, "INT");
    // The first signal makes it save; the second, sent while it saves, ends it at once.
    assert!(spin_for(&dir, "render.ck", Duration::from_secs(10)).is_some(), "no save after the first signal");
    signal(&child, "INT");
    let (status, stdout, _, seconds) = finish(child);
    assert_eq!(status, Some(130));
    assert!(seconds < 1.0, "took {seconds:.2} s");
    assert!(stdout.is_empty(), "{stdout}");
    let mut left: Vec<String> =
        std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    left.sort();
    assert_eq!(left, ["empty.toml", "render.ck"], "the image or a temporary file was written");
    checkpoint::read(&dir.join("render.ck")).expect("the checkpoint saved before is still valid");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn kill_9_while_a_checkpoint_is_written_leaves_the_previous_one_valid() {
    let dir = temp_dir("kill9");
    let args = big_empty_render(&dir);
    let mut caught_mid_write = false;
    for _attempt in 0..10 {
        let _ = std::fs::remove_file(dir.join("render.ck"));
        let mut child = start(&args, &dir);
        wait_for(&dir.join("render.ck"), Duration::from_secs(60));
        // The next save: kill as soon as its temporary file appears.
        let tmp = spin_for(&dir, "render.ck", Duration::from_secs(30));
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        let saved = checkpoint::read(&dir.join("render.ck")).expect("the previous checkpoint is valid");
        assert!(saved.film.samples_per_pixel() >= 1);
        // A kill -9 leaves the temporary file behind (documented): nothing can remove it.
        if let Some(tmp) = tmp.filter(|t| t.exists()) {
            caught_mid_write = true;
            std::fs::remove_file(&tmp).unwrap();
            break;
        }
    }
    assert!(caught_mid_write, "never killed the process in the middle of a save");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_interrupted_render_resumed_ends_byte_for_byte_as_an_uninterrupted_one() {
    let dir = temp_dir("resume");
    let base = ["render", "--width", "128", "--height", "96", "--spp", "1024", "--seed", "5"];
    let whole = std::process::Command::new(env!("CARGO_BIN_EXE_reflet"))
        .args(base)
        .args(["-o", "whole.exr", "--quiet"])
        .current_dir(&dir)
        .status()
        .unwrap();
    assert!(whole.success());
    let mut args = base.to_vec();
    args.extend(["-o", "part.exr", "--checkpoint", "render.ck", "--checkpoint-every", "0s"]);
    let child = start(&args, &dir);
    wait_for(&dir.join("render.ck"), Duration::from_secs(60));
    signal(&child, "INT");
    let (status, stdout, stderr, _) = finish(child);
    assert_eq!(status, Some(130), "{stdout}\n{stderr}");
    assert!(samples_held(&stdout) < 1024);
    // Resume without repeating the size, spp or seed: the checkpoint's are taken.
    let out = Command::new(env!("CARGO_BIN_EXE_reflet"))
        .args(["render", "--resume", "render.ck", "-o", "resumed.exr"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("128×96, 1024 spp") && stdout.contains("resumed from"), "{stdout}");
    let a = std::fs::read(dir.join("whole.exr")).unwrap();
    let b = std::fs::read(dir.join("resumed.exr")).unwrap();
    assert!(a == b, "the resumed image differs from the uninterrupted one");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn time_limit_stops_after_the_pass_that_ends_past_it() {
    let dir = temp_dir("time-limit");
    // Four times LONG's pixels: seconds of work, against a limit of 300 ms.
    let mut args: Vec<&str> = LONG
        .iter()
        .map(|&a| match a {
            "128" => "256",
            "96" => "192",
            other => other,
        })
        .collect();
    args.extend(["--time-limit", "300ms"]);
    let t = Instant::now();
    let (status, stdout, stderr, _) = finish(start(&args, &dir));
    assert_eq!(status, Some(0), "{stderr}");
    assert!(t.elapsed() < Duration::from_secs(20));
    assert!(stdout.contains("stopped at the time limit"), "{stdout}");
    let held = samples_held(&stdout);
    assert!(held % 16 == 0 && held > 0 && held < 4096, "{held}");
    assert!(stdout.contains(&format!("256×192, {held} of 4096 spp")), "{stdout}");
    std::fs::remove_dir_all(&dir).unwrap();
}
