//! The `reflet` binary as a user meets it: the default render, the figures, `check`, and the corpus of
//! bad inputs in `tests/bad/`, each of which must fail with exit code 2, a one-line located message,
//! and no output file.

mod common;

use common::{reflet, repo_root, temp_dir};
use std::path::{Path, PathBuf};

#[test]
fn default_render_writes_figure_1() {
    let dir = temp_dir("default");
    let out = reflet(&["render", "--width", "60", "--height", "40", "--spp", "4"], &dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("fig1-lambert.png: 60×40, 4 spp") && stdout.contains("M rays/s"), "{stdout}");
    let img = image::open(dir.join("fig1-lambert.png")).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (60, 40));
    // The centre of the sphere: 0.597 in linear display is 152.
    let c = img.get_pixel(30, 20).0;
    assert!((c[0] as i32 - 152).abs() <= 1, "{c:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn stats_count_the_cornell_box_as_two_shape_blocks() {
    // Five walls and the light (quads) and two spheres, untransformed: one block of quads and one of
    // spheres, no BVH.
    let dir = temp_dir("stats");
    let scene = repo_root().join("scenes/cornell.toml");
    let args = ["render", scene.to_str().unwrap(), "--width", "20", "--height", "20", "--spp", "1", "--stats"];
    let out = reflet(&[&args[..], &["-o", "c.png"]].concat(), &dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("stats: 8 objects, 0 meshes,") && stdout.contains("0 BVH nodes, 2 shape blocks,"),
        "{stdout}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn quiet_prints_nothing_and_exr_is_linear_float() {
    let dir = temp_dir("quiet");
    let out = reflet(&["render", "--width", "30", "--height", "20", "--spp", "2", "-o", "a.exr", "--quiet"], &dir);
    assert!(out.status.success());
    assert!(out.stdout.is_empty() && out.stderr.is_empty());
    let img = image::open(dir.join("a.exr")).unwrap().to_rgb32f();
    assert_eq!(img.get_pixel(0, 0).0, [0.5, 0.5, 0.5]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn figures_renders_every_seed_figure_and_an_index() {
    let dir = temp_dir("figures");
    let out = reflet(&["figures", "--out", "figs", "--spp", "1", "--quiet"], &dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let mut pngs: Vec<String> = std::fs::read_dir(dir.join("figs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".png"))
        .collect();
    pngs.sort();
    assert_eq!(pngs.len(), 12, "{pngs:?}");
    assert_eq!(pngs[0], "fig1-lambert.png");
    let index = std::fs::read_to_string(dir.join("figs/index.html")).unwrap();
    for png in &pngs {
        assert!(index.contains(png.as_str()), "index.html lacks {png}");
    }
    // The report's order: figure 1 before 2, 3, 4.
    let pos = |s: &str| index.find(s).unwrap();
    assert!(
        pos("Figure 1") < pos("Figure 2") && pos("Figure 2") < pos("Figure 3") && pos("Figure 3") < pos("Figure 4")
    );
    let img = image::open(dir.join("figs/fig2d-oren-nayar-sigma0.6.png")).unwrap();
    assert_eq!((img.width(), img.height()), (600, 400));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn check_validates_without_rendering() {
    let root = repo_root();
    let out = reflet(&["check", "scenes/seed/fig4b-cook-torrance-metal0.5.toml"], &root);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("ok: scenes/seed/fig4b"));
    let out = reflet(&["check", "tests/bad/negative-radius.toml"], &root);
    assert_eq!(out.status.code(), Some(2));
}

/// A missing scene, an unknown output format, a missing output folder: exit 2, nothing written.
#[test]
fn bad_paths_are_refused_before_rendering() {
    let dir = temp_dir("paths");
    let scene = repo_root().join("scenes/seed/fig1-lambert.toml");
    let scene = scene.to_str().unwrap();
    for (args, expect) in [
        (vec!["render", "no-such-scene.toml"], "no-such-scene.toml: cannot read the scene file"),
        (vec!["render", scene, "-o", "out.jpg"], "unknown image format"),
        (vec!["render", scene, "-o", "missing/out.png"], "does not exist"),
        (vec!["render", "--spp", "0"], "invalid value '0'"),
        (vec!["render", "--width", "-3"], "unexpected argument"),
    ] {
        let out = reflet(&args, &dir);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(expect), "{args:?}: {stderr}");
    }
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0, "something was written");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A case's header lines (from the file itself, or from the `.expect` sidecar of a JSON case):
///
/// * `# expect: TEXT` — the message must contain TEXT;
/// * `# at: L:C | none` — the message starts `error: CASE:L:C: ` (or `error: CASE: `);
/// * `# prefix: TEXT` — instead, the message starts `error: TEXT` (for errors about a flag or another file);
/// * `# args: ARGS` — more arguments after `render CASE -o OUT`;
/// * `# make-checkpoint: ARGS` — first run `reflet ARGS --checkpoint {checkpoint}`, which must succeed;
/// * `# spoil: HOW` — then spoil that checkpoint (see [`spoil`]).
///
/// In ARGS and TEXT, `{case}` is the case's path, `{checkpoint}` a checkpoint path in a scratch folder,
/// `{tmp}` that folder, and `{out}` the output image.
struct Case {
    expect: String,
    at: Option<String>,
    prefix: Option<String>,
    args: Vec<String>,
    make_checkpoint: Option<Vec<String>>,
    spoil: Option<String>,
}

fn case_header(case: &Path, substitute: &dyn Fn(&str) -> String) -> Case {
    let header = match case.extension().and_then(|e| e.to_str()) {
        Some("json") => std::fs::read(case.with_extension("expect")).unwrap(),
        _ => std::fs::read(case).unwrap(),
    };
    let header = String::from_utf8_lossy(&header);
    let field = |name: &str| header.lines().find_map(|l| l.strip_prefix(name)).map(|v| substitute(v.trim()));
    let words = |v: String| v.split_whitespace().map(str::to_owned).collect::<Vec<_>>();
    Case {
        expect: field("# expect:").unwrap_or_else(|| panic!("{} has no `# expect:` line", case.display())),
        at: field("# at:").filter(|a| a != "none"),
        prefix: field("# prefix:"),
        args: field("# args:").map(words).unwrap_or_default(),
        make_checkpoint: field("# make-checkpoint:").map(words),
        spoil: field("# spoil:"),
    }
}

/// Spoils the checkpoint at `path`: `truncate` (drop its last 100 bytes), `flip` (flip a bit of a sum),
/// `version` (say format version 2), `magic` (another magic), `trailing` (append bytes), and, keeping a
/// valid checksum, `nan` (a NaN sum), `off-pass` (1 sample held where a pass is 2 or more) and
/// `too-many` (more samples held than the render's total).
fn spoil(path: &Path, how: &str) {
    use reflet::checkpoint::{self, HEADER_LEN};
    let mut bytes = std::fs::read(path).unwrap();
    let valid = checkpoint::read(path).unwrap();
    let (w, h) = (valid.header.width, valid.header.height);
    let resave = |sums: Vec<[f64; 3]>, samples: u32| {
        let film = reflet::Film::from_sums(w, h, sums, samples);
        checkpoint::write(path, &checkpoint::Header { samples, ..valid.header }, &film).unwrap();
    };
    match how {
        "truncate" => bytes.truncate(bytes.len() - 100),
        "flip" => bytes[HEADER_LEN as usize + 50] ^= 0x04,
        "version" => bytes[8..12].copy_from_slice(&(checkpoint::VERSION + 1).to_le_bytes()),
        "magic" => bytes[0..8].copy_from_slice(b"NOTACKPT"),
        "trailing" => bytes.extend_from_slice(b"and more"),
        "nan" => {
            let mut sums = valid.film.sums().to_vec();
            sums[w as usize + 2][1] = f64::NAN;
            return resave(sums, valid.header.samples);
        }
        "off-pass" => return resave(valid.film.sums().to_vec(), 1),
        "too-many" => return resave(valid.film.sums().to_vec(), valid.header.spp + 1),
        _ => panic!("unknown spoil {how}"),
    }
    std::fs::write(path, bytes).unwrap();
}

#[test]
fn every_bad_input_fails_cleanly() {
    let root = repo_root();
    let mut cases: Vec<PathBuf> = std::fs::read_dir(root.join("tests/bad"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml" || e == "json"))
        .collect();
    cases.sort();
    assert!(cases.len() >= 40, "only {} cases", cases.len());
    let out_dir = temp_dir("bad");
    let scratch = temp_dir("bad-scratch");
    let output = out_dir.join("out.png");
    let checkpoint = scratch.join("render.ck");
    let mut failures = vec![];
    for case in &cases {
        let rel = case.strip_prefix(&root).unwrap().to_str().unwrap().to_owned();
        let substitute = |text: &str| {
            text.replace("{case}", &rel)
                .replace("{checkpoint}", checkpoint.to_str().unwrap())
                .replace("{tmp}", scratch.to_str().unwrap())
                .replace("{out}", output.to_str().unwrap())
        };
        let c = case_header(case, &substitute);
        let _ = std::fs::remove_file(&checkpoint);
        if let Some(make) = &c.make_checkpoint {
            let made = scratch.join("made.png");
            let mut args: Vec<&str> = make.iter().map(String::as_str).collect();
            args.extend(["--checkpoint", checkpoint.to_str().unwrap(), "-o", made.to_str().unwrap(), "--quiet"]);
            let out = reflet(&args, &root);
            assert!(
                out.status.success(),
                "{rel}: making the checkpoint failed: {}",
                String::from_utf8_lossy(&out.stderr)
            );
            if let Some(how) = &c.spoil {
                spoil(&checkpoint, how);
            }
        }
        let mut args = vec!["render", &rel, "-o", output.to_str().unwrap()];
        args.extend(c.args.iter().map(String::as_str));
        let out = reflet(&args, &root);
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        let prefix = match (&c.prefix, &c.at) {
            (Some(prefix), _) => format!("error: {prefix}"),
            (None, Some(at)) => format!("error: {rel}:{at}: "),
            (None, None) => format!("error: {rel}: "),
        };
        let problems: Vec<&str> = [
            (out.status.code() != Some(2), "exit code is not 2"),
            (!stderr.starts_with(&prefix), "wrong file/location prefix"),
            (!stderr.contains(&c.expect), "message lacks the expected text"),
            (stderr.trim_end().lines().count() != 1, "not one line"),
            (stderr.contains("panicked"), "panicked"),
            (std::fs::read_dir(&out_dir).unwrap().count() != 0, "left a file behind"),
        ]
        .into_iter()
        .filter_map(|(bad, why)| bad.then_some(why))
        .collect();
        if !problems.is_empty() {
            failures.push(format!(
                "{rel}: {problems:?}\n  expected prefix {prefix:?} and {:?}\n  got {stderr:?}",
                c.expect
            ));
        }
        for e in std::fs::read_dir(&out_dir).unwrap() {
            let _ = std::fs::remove_file(e.unwrap().path());
        }
    }
    assert!(failures.is_empty(), "{} of {} cases failed:\n{}", failures.len(), cases.len(), failures.join("\n"));
    std::fs::remove_dir_all(&out_dir).unwrap();
    std::fs::remove_dir_all(&scratch).unwrap();
}

/// A valid scene whose light is so strong that near it I/d² overflows `f32`.
const OVERFLOW: &str = r#"
[render]
width = 32
height = 24
spp = 64
display = "linear"
[camera]
position = [0, 0, 0]
look_at = [0, 0, 1]
[materials.grey]
type = "lambert"
[[objects]]
shape = { type = "sphere", center = [0, 0, 3], radius = 1 }
material = "grey"
[[lights]]
type = "point"
position = [0, 0, 1.5]
intensity = 3e38
"#;

/// `(count, "(x, y)")` from "…; N NaN/infinite samples dropped, the first at pixel (x, y)".
fn dropped(stdout: &str) -> (u64, String) {
    let at = stdout.find(" NaN/infinite samples dropped, the first at pixel (").unwrap_or_else(|| panic!("{stdout}"));
    let count = stdout[..at].rsplit(' ').next().unwrap().parse().unwrap();
    let pixel = stdout[at..].split("pixel ").nth(1).unwrap().split(')').next().unwrap().to_owned() + ")";
    (count, pixel)
}

/// The infinite samples are dropped, and the closing line says how many and where the first was; a
/// resumed render counts those of the passes before the checkpoint too.
#[test]
fn infinite_samples_are_reported_with_their_first_pixel_and_survive_resume() {
    let dir = temp_dir("overflow");
    std::fs::write(dir.join("overflow.toml"), OVERFLOW).unwrap();
    let out = reflet(&["render", "overflow.toml", "-o", "o.exr"], &dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let whole = dropped(&String::from_utf8_lossy(&out.stdout));
    assert!(whole.0 > 0 && whole.0 < 32 * 24 * 64, "{whole:?}");
    let img = image::open(dir.join("o.exr")).unwrap().to_rgb32f();
    assert!(img.pixels().all(|p| p.0.iter().all(|v| v.is_finite())));
    // One pass, saved; then resumed to the end: the same count and first pixel.
    let args = ["render", "overflow.toml", "-o", "p.exr", "--checkpoint", "o.ck", "--time-limit", "0s"];
    let part = reflet(&args, &dir);
    assert!(part.status.success());
    let first = dropped(&String::from_utf8_lossy(&part.stdout));
    assert!(first.0 < whole.0 && first.1 == whole.1, "{first:?} vs {whole:?}");
    let resumed = reflet(&["render", "overflow.toml", "-o", "r.exr", "--resume", "o.ck"], &dir);
    assert_eq!(dropped(&String::from_utf8_lossy(&resumed.stdout)), whole);
    assert_eq!(std::fs::read(dir.join("o.exr")).unwrap(), std::fs::read(dir.join("r.exr")).unwrap());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `reflet sky` writes an EXR of the asked width (height half of it) with the zenith on top and the sun
/// where asked; bad values are refused with exit 2, on one line, naming the flag, writing nothing.
#[test]
fn sky_writes_an_equirectangular_exr_and_refuses_bad_values() {
    let dir = temp_dir("sky");
    let out =
        reflet(&["sky", "--out", "s.exr", "--width", "128", "--sun-elevation", "45", "--sun-azimuth", "-90"], &dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("s.exr: 128×64 sky"));
    let img = image::open(dir.join("s.exr")).unwrap().to_rgb32f();
    assert_eq!(img.dimensions(), (128, 64));
    // The brightest texel is the sun: azimuth −90° is −x, at u = ½ − ¼; elevation 45° at v = ¼.
    let (mut best, mut at) = (0.0f32, (0, 0));
    for (x, y, p) in img.enumerate_pixels() {
        if p.0[1] > best {
            (best, at) = (p.0[1], (x, y));
        }
    }
    assert!((at.0 as i32 - 32).abs() <= 1 && (at.1 as i32 - 16).abs() <= 1, "sun at {at:?}");
    for (args, expect) in [
        (vec!["sky", "--out", "a.exr", "--turbidity", "20"], "--turbidity 20: out of range"),
        (vec!["sky", "--out", "a.exr", "--sun-elevation", "-5"], "--sun-elevation -5: out of range"),
        (vec!["sky", "--out", "a.exr", "--width", "33"], "--width 33: out of range"),
        (vec!["sky", "--out", "a.png"], "written as OpenEXR"),
        (vec!["sky", "--out", "missing/a.exr"], "does not exist"),
    ] {
        let out = reflet(&args, &dir);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.starts_with("error: ") && stderr.contains(expect) && stderr.lines().count() == 1,
            "{args:?}: {stderr}"
        );
    }
    assert!(!dir.join("a.exr").exists() && !dir.join("a.png").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `--aov albedo,normal,depth` writes three linear EXRs beside the image, named after it; after an
/// interrupted render resumed from its checkpoint (which holds the image only) they are the same bytes
/// as an uninterrupted render's.
#[test]
fn aovs_are_written_beside_the_image_and_survive_resume() {
    let dir = temp_dir("aov");
    let scene = repo_root().join("scenes/cornell.toml");
    let scene = scene.to_str().unwrap();
    let small = ["--width", "24", "--height", "20", "--spp", "16"];
    let mut args = vec!["render", scene, "-o", "out.png", "--aov", "albedo,normal,depth"];
    args.extend(small);
    let out = reflet(&args, &dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("AOVs: out.albedo.exr, out.normal.exr, out.depth.exr"), "{stdout}");
    for name in ["albedo", "normal", "depth"] {
        let bytes = std::fs::read(dir.join(format!("out.{name}.exr"))).unwrap();
        assert_eq!(&bytes[..4], &[0x76, 0x2f, 0x31, 0x01], "out.{name}.exr is not OpenEXR");
        let img = image::open(dir.join(format!("out.{name}.exr"))).unwrap().to_rgb32f();
        assert_eq!(img.dimensions(), (24, 20));
    }
    // The centre sees the back wall (white, 0.73), 1 + 3.4 away, facing the camera.
    let albedo = image::open(dir.join("out.albedo.exr")).unwrap().to_rgb32f();
    let depth = image::open(dir.join("out.depth.exr")).unwrap().to_rgb32f();
    let normal = image::open(dir.join("out.normal.exr")).unwrap().to_rgb32f();
    assert!((albedo.get_pixel(12, 6).0[0] - 0.73).abs() < 1e-5, "{:?}", albedo.get_pixel(12, 6));
    assert!((depth.get_pixel(12, 7).0[0] - 4.4).abs() < 0.05, "{:?}", depth.get_pixel(12, 7));
    assert!((normal.get_pixel(12, 6).0[2] - 1.0).abs() < 1e-5, "{:?}", normal.get_pixel(12, 6));

    let mut part = vec!["render", scene, "-o", "p.png", "--checkpoint", "r.ck", "--time-limit", "0s"];
    part.extend(small);
    assert!(reflet(&part, &dir).status.success());
    let resumed = reflet(&["render", scene, "-o", "r.png", "--resume", "r.ck", "--aov", "depth,albedo,normal"], &dir);
    assert!(resumed.status.success(), "{}", String::from_utf8_lossy(&resumed.stderr));
    assert_eq!(std::fs::read(dir.join("out.png")).unwrap(), std::fs::read(dir.join("r.png")).unwrap());
    for name in ["albedo", "normal", "depth"] {
        assert_eq!(
            std::fs::read(dir.join(format!("out.{name}.exr"))).unwrap(),
            std::fs::read(dir.join(format!("r.{name}.exr"))).unwrap(),
            "{name} after resume"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
