//! Hostile inputs against the real binary (issue 15): each case runs `reflet` in a fresh folder
//! holding a minimal scene (`s.toml`, 32 × 24 pixels, 4 spp) and the files the case plants, and
//! checks the exit code, the message, and — hashing every file of the folder before and after — that
//! nothing but the intended output changed. Every run has a deadline: a hang fails the test rather
//! than stalling the suite. Cases that need root (`mknod`, `mount`) say so and skip without it.

mod common;

use common::{assert_only_changed, snapshot, temp_dir};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const SCENE: &str = r#"[render]
width = 32
height = 24
spp = 4
[camera]
position = [0, 0, -3]
look_at = [0, 0, 0]
[materials.grey]
type = "lambert"
reflectance = 0.5
[[objects]]
shape = { type = "sphere", center = [0, 0, 0], radius = 1 }
material = "grey"
[[lights]]
type = "point"
position = [0, 2, -3]
intensity = [10, 10, 10]
"#;

/// A scene whose object is `shape` (a TOML inline table) and whose grey material reads `reflectance`.
fn scene_with(shape: &str, reflectance: &str) -> String {
    SCENE
        .replace(r#"{ type = "sphere", center = [0, 0, 0], radius = 1 }"#, shape)
        .replace("reflectance = 0.5", &format!("reflectance = {reflectance}"))
}

/// A fresh folder holding `s.toml`.
fn folder(name: &str) -> PathBuf {
    let dir = temp_dir(name);
    std::fs::write(dir.join("s.toml"), SCENE).unwrap();
    dir
}

/// The result of one run.
struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
    seconds: f64,
}

/// Runs `reflet args` in `dir` (through `sh -c PREFIX exec …` when `shell` is given, for `ulimit` and
/// `trap`), killing it past `deadline`.
fn run_with(dir: &Path, args: &[&str], shell: Option<&str>, deadline: Duration) -> Run {
    let bin = env!("CARGO_BIN_EXE_reflet");
    let mut cmd = match shell {
        None => {
            let mut c = Command::new(bin);
            c.args(args);
            c
        }
        Some(prefix) => {
            let quoted: Vec<String> = args.iter().map(|a| format!("'{}'", a.replace('\'', r"'\''"))).collect();
            let mut c = Command::new("bash");
            c.arg("-c").arg(format!("{prefix} exec '{bin}' {}", quoted.join(" ")));
            c
        }
    };
    let start = Instant::now();
    let mut child = cmd.current_dir(dir).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let mut out = child.stdout.take().unwrap();
    let mut err = child.stderr.take().unwrap();
    let read_out = std::thread::spawn(move || std::io::read_to_string(&mut out).unwrap_or_default());
    let read_err = std::thread::spawn(move || std::io::read_to_string(&mut err).unwrap_or_default());
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("reflet {args:?} in {} still ran after {deadline:?}: a hang", dir.display());
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    Run {
        code: status.code(),
        stdout: read_out.join().unwrap(),
        stderr: read_err.join().unwrap(),
        seconds: start.elapsed().as_secs_f64(),
    }
}

fn run(dir: &Path, args: &[&str]) -> Run {
    run_with(dir, args, None, Duration::from_secs(60))
}

/// Runs `args` in `dir` and checks the exit code, that stderr holds `message` (on one line), and that
/// nothing changed in the folder but the paths `changed` (written, replaced or removed).
fn expect(dir: &Path, args: &[&str], code: i32, message: &str, changed: &[&str]) -> Run {
    expect_with(dir, args, None, code, message, changed)
}

fn expect_with(dir: &Path, args: &[&str], shell: Option<&str>, code: i32, message: &str, changed: &[&str]) -> Run {
    let before = snapshot(dir);
    let r = run_with(dir, args, shell, Duration::from_secs(60));
    let after = snapshot(dir);
    assert_eq!(r.code, Some(code), "reflet {args:?}: exit {:?}\nstdout: {}\nstderr: {}", r.code, r.stdout, r.stderr);
    assert!(
        r.stderr.contains(message) || r.stdout.contains(message),
        "reflet {args:?}: expected {message:?}\nstdout: {}\nstderr: {}",
        r.stdout,
        r.stderr
    );
    if code != 0 {
        let errors: Vec<&str> = r.stderr.lines().filter(|l| l.starts_with("error: ")).collect();
        assert_eq!(errors.len(), 1, "reflet {args:?}: one error line expected: {}", r.stderr);
    }
    assert_only_changed(&before, &after, changed, &format!("reflet {args:?} (stderr: {})", r.stderr));
    r
}

fn mkfifo(path: &Path) {
    assert!(Command::new("mkfifo").arg(path).status().unwrap().success());
}

fn is_root() -> bool {
    std::fs::read_to_string("/proc/self/status")
        .map(|s| s.lines().any(|l| l.starts_with("Uid:") && l.split_whitespace().nth(1) == Some("0")))
        .unwrap_or(false)
}

fn symlink(target: impl AsRef<Path>, link: impl AsRef<Path>) {
    std::os::unix::fs::symlink(target, link).unwrap();
}

fn write_png(path: &Path, w: u32, h: u32) {
    let img = image::GrayImage::from_pixel(w, h, image::Luma([128]));
    let file = std::fs::File::create(path).unwrap();
    let encoder = image::codecs::png::PngEncoder::new_with_quality(
        std::io::BufWriter::new(file),
        image::codecs::png::CompressionType::Fast,
        image::codecs::png::FilterType::NoFilter,
    );
    image::ImageEncoder::write_image(encoder, img.as_raw(), w, h, image::ExtendedColorType::L8).unwrap();
}

// 1. Temporary files: unpredictable names, never through a planted link, names within NAME_MAX.

#[test]
fn planted_links_at_the_old_temporary_names_are_not_followed() {
    let dir = folder("tmp-links");
    std::fs::write(dir.join("victim.txt"), "precious").unwrap();
    // The next process ids, where the old `.o.png.PID.tmp` names would land.
    let last: u32 = std::fs::read_to_string("/proc/sys/kernel/ns_last_pid")
        .ok()
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or(std::process::id());
    for pid in last + 1..last + 200 {
        symlink(dir.join("victim.txt"), dir.join(format!(".o.png.{pid}.tmp")));
    }
    let r = expect(&dir, &["render", "s.toml", "-o", "o.png"], 0, "o.png: 32×24, 4 spp", &["o.png"]);
    assert!(r.stderr.is_empty(), "{}", r.stderr);
    assert_eq!(std::fs::read_to_string(dir.join("victim.txt")).unwrap(), "precious");
    assert!(image::open(dir.join("o.png")).is_ok());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_output_name_of_255_bytes_is_written_and_no_temporary_is_left() {
    let dir = folder("long-name");
    let name = format!("{}.png", "a".repeat(251));
    assert_eq!(name.len(), 255);
    expect(&dir, &["render", "s.toml", "-o", &name], 0, "32×24, 4 spp", &[&name]);
    assert!(std::fs::metadata(dir.join(&name)).unwrap().len() > 0);
    std::fs::remove_dir_all(&dir).unwrap();
}

// 2. No output replaces an input (compared by device and inode).

#[test]
fn the_scene_is_never_its_own_output() {
    let dir = folder("scene-as-output");
    std::fs::copy(dir.join("s.toml"), dir.join("x.png")).unwrap();
    // The default output of x.png is x.png itself.
    expect(&dir, &["render", "x.png"], 2, "the image would replace x.png, one of the files this run reads", &[]);
    expect(&dir, &["render", "s.toml", "--checkpoint", "s.toml"], 2, "the checkpoint would replace s.toml", &[]);
    // A hard link is the same file under another name.
    std::fs::hard_link(dir.join("s.toml"), dir.join("same.png")).unwrap();
    expect(&dir, &["render", "s.toml", "-o", "same.png"], 2, "one of the files this run reads", &[]);
    // The laboratory's data file over the scene it reads materials from.
    let lab =
        r#"{"camera": {"position": [0, 0, 0], "look_at": [0, 0, 1]}, "materials": {"grey": {"type": "lambert"}}}"#;
    std::fs::write(dir.join("lab.json"), lab).unwrap();
    expect(
        &dir,
        &["brdf", "plot", "--scene", "lab.json", "--json", "lab.json"],
        2,
        "the output would replace lab.json, one of the files this run reads",
        &[],
    );
    // A scene named like the AOV the render would write.
    std::fs::copy(dir.join("s.toml"), dir.join("o.albedo.exr")).unwrap();
    expect(&dir, &["render", "o.albedo.exr", "-o", "o.png", "--aov", "albedo"], 2, "the albedo AOV would replace", &[]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn files_the_scene_reads_are_never_outputs() {
    let dir = folder("inputs-as-outputs");
    write_png(&dir.join("tex.png"), 4, 4);
    let scene = scene_with(
        r#"{ type = "quad", corner = [-1, -1, 0], edge_u = [2, 0, 0], edge_v = [0, 2, 0] }"#,
        r#""tex.png""#,
    );
    std::fs::write(dir.join("t.toml"), scene).unwrap();
    expect(
        &dir,
        &["render", "t.toml", "-o", "tex.png"],
        2,
        "the image would replace tex.png, one of the files this run reads",
        &[],
    );
    expect(
        &dir,
        &["render", "t.toml", "-o", "o.png", "--checkpoint", "tex.png"],
        2,
        "the checkpoint would replace",
        &[],
    );
    // An environment image read by the scene.
    let sky = run(&dir, &["sky", "--out", "sky.exr", "--width", "16", "--quiet"]);
    assert_eq!(sky.code, Some(0), "{}", sky.stderr);
    std::fs::write(dir.join("e.toml"), format!("{SCENE}[[lights]]\ntype = \"environment\"\nfile = \"sky.exr\"\n"))
        .unwrap();
    expect(&dir, &["render", "e.toml", "-o", "sky.exr"], 2, "the image would replace sky.exr", &[]);
    // A mesh file, through its MTL library's texture… and the mesh itself as the checkpoint.
    std::fs::write(dir.join("m.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let mesh = scene_with(r#"{ type = "mesh", file = "m.obj" }"#, "0.5");
    std::fs::write(dir.join("m.toml"), mesh).unwrap();
    expect(
        &dir,
        &["render", "m.toml", "-o", "o.png", "--checkpoint", "m.obj"],
        2,
        "the checkpoint would replace m.obj",
        &[],
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn files_a_mitsuba_scene_reads_are_never_outputs() {
    // The scene includes a file that includes another (the materials, with a texture), and reads a mesh.
    let dir = folder("mitsuba-inputs");
    write_png(&dir.join("wood.png"), 2, 2);
    std::fs::write(dir.join("mesh.obj"), "v -1 -1 3\nv 1 -1 3\nv 0 1 3\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n")
        .unwrap();
    std::fs::create_dir_all(dir.join("parts")).unwrap();
    let wrap = |body: &str| format!("<scene version=\"3.0.0\">\n{body}\n</scene>\n");
    let bsdf = r#"<bsdf type="diffuse" id="wood"><texture type="bitmap" name="reflectance"><string name="filename" value="wood.png"/></texture></bsdf>"#;
    std::fs::write(dir.join("parts/materials.xml"), wrap(bsdf)).unwrap();
    std::fs::write(dir.join("parts/all.xml"), wrap(r#"<include filename="materials.xml"/>"#)).unwrap();
    let scene = r#"<sensor type="perspective"><film type="hdrfilm"><integer name="width" value="32"/><integer name="height" value="24"/></film>
<sampler type="independent"><integer name="sample_count" value="4"/></sampler></sensor>
<include filename="parts/all.xml"/>
<shape type="obj"><string name="filename" value="mesh.obj"/><ref id="wood"/></shape>
<emitter type="constant"/>"#;
    std::fs::write(dir.join("m.xml"), wrap(scene)).unwrap();
    for (args, message) in [
        (
            vec!["-o", "o.png", "--checkpoint", "m.xml"],
            "the checkpoint would replace m.xml, one of the files this run reads",
        ),
        (vec!["-o", "o.png", "--checkpoint", "parts/all.xml"], "parts/all.xml, one of the files this run reads"),
        (
            vec!["-o", "o.png", "--checkpoint", "parts/materials.xml"],
            "parts/materials.xml, one of the files this run reads",
        ),
        (vec!["-o", "o.png", "--checkpoint", "mesh.obj"], "the checkpoint would replace mesh.obj"),
        (vec!["-o", "wood.png"], "the image would replace wood.png, one of the files this run reads"),
    ] {
        let mut all = vec!["render", "m.xml"];
        all.extend(args);
        expect(&dir, &all, 2, message, &[]);
    }
    // The scene renders, and its include's hard link is the same file under another name.
    expect(&dir, &["render", "m.xml", "-o", "o.png"], 0, "o.png: 32×24, 4 spp", &["o.png"]);
    std::fs::hard_link(dir.join("parts/materials.xml"), dir.join("same.png")).unwrap();
    expect(&dir, &["render", "m.xml", "-o", "same.png"], 2, "one of the files this run reads", &[]);
    std::fs::remove_dir_all(&dir).unwrap();
}

// 3. Outputs go only to regular files or new paths.

#[test]
fn fifos_links_and_devices_are_never_replaced() {
    let dir = folder("special-outputs");
    mkfifo(&dir.join("fifo.png"));
    mkfifo(&dir.join("fifo.ck"));
    expect(&dir, &["render", "s.toml", "-o", "fifo.png"], 2, "would replace a FIFO (named pipe)", &[]);
    expect(
        &dir,
        &["render", "s.toml", "-o", "o.png", "--checkpoint", "fifo.ck"],
        2,
        "the checkpoint would replace a FIFO",
        &[],
    );
    std::fs::write(dir.join("victim.txt"), "precious").unwrap();
    symlink("victim.txt", dir.join("link.png"));
    expect(&dir, &["render", "s.toml", "-o", "link.png"], 2, "would replace a symbolic link", &[]);
    mkfifo(&dir.join("sky.exr"));
    expect(&dir, &["sky", "--out", "sky.exr", "--width", "16"], 2, "would replace a FIFO", &[]);
    if is_root() {
        let made = Command::new("mknod").arg(dir.join("mynull")).args(["c", "1", "3"]).status().unwrap();
        assert!(made.success());
        expect(
            &dir,
            &["render", "s.toml", "-o", "o.png", "--checkpoint", "mynull"],
            2,
            "would replace a character device",
            &[],
        );
        symlink("mynull", dir.join("null.png"));
        expect(&dir, &["render", "s.toml", "-o", "null.png"], 2, "would replace a symbolic link", &[]);
    } else {
        eprintln!("SKIPPED the device-node cases: mknod needs root");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

// 4. A checkpoint that cannot be written is a warning; the image is still whole.

#[test]
fn a_failing_checkpoint_does_not_stop_the_render() {
    let dir = folder("checkpoint-fails");
    let first = run(&dir, &["render", "s.toml", "-o", "o.png", "--spp", "64", "--quiet"]);
    assert_eq!(first.code, Some(0), "{}", first.stderr);
    // Files of more than 8 KiB cannot be written (EFBIG; SIGXFSZ ignored): the 18 KB checkpoint fails,
    // the 2 KB image does not.
    let shell = "trap '' XFSZ; ulimit -f 8;";
    let r = expect_with(
        &dir,
        &["render", "s.toml", "-o", "o.png", "--spp", "64", "--checkpoint", "r.ck", "--checkpoint-every", "0s"],
        Some(shell),
        0,
        "the render goes on without it",
        &["o.png"],
    );
    assert!(r.stdout.contains("o.png: 32×24, 64 spp"), "{}", r.stdout);
    assert!(r.stderr.contains("r.ck: the last checkpoint could not be saved"), "{}", r.stderr);
    assert!(!dir.join("r.ck").exists());
    // The warning is said once, not at every pass.
    assert_eq!(r.stderr.matches("the render goes on without it").count(), 1, "{}", r.stderr);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_partial_image_says_it_replaced_the_previous_one() {
    let dir = folder("partial-replaces");
    assert_eq!(run(&dir, &["render", "s.toml", "-o", "o.png", "--quiet"]).code, Some(0));
    let r = expect(
        &dir,
        &["render", "s.toml", "-o", "o.png", "--spp", "1000000", "--time-limit", "1ms"],
        0,
        "(it replaced the previous o.png)",
        &["o.png"],
    );
    assert!(r.stdout.contains("stopped at the time limit"), "{}", r.stdout);
    std::fs::remove_dir_all(&dir).unwrap();
}

// 5. Inputs that are not regular files are refused at once, however they are named.

#[test]
fn special_files_as_inputs_are_refused_at_once() {
    let dir = folder("special-inputs");
    mkfifo(&dir.join("fifo.toml"));
    let r = expect(
        &dir,
        &["render", "fifo.toml"],
        2,
        "cannot read the scene file: it is a FIFO (named pipe), not a regular file",
        &[],
    );
    assert!(r.seconds < 5.0);
    expect(&dir, &["render", "/dev/zero", "-o", "o.png"], 2, "it is a character device, not a regular file", &[]);
    expect(&dir, &["check", "/dev/urandom"], 2, "a character device", &[]);
    // Files the scene names: a mesh, an environment image, a texture, each a FIFO.
    for (name, toml) in [
        ("m.obj", scene_with(r#"{ type = "mesh", file = "m.obj" }"#, "0.5")),
        ("env.exr", format!("{SCENE}[[lights]]\ntype = \"environment\"\nfile = \"env.exr\"\n")),
        (
            "t.png",
            scene_with(
                r#"{ type = "quad", corner = [-1, -1, 0], edge_u = [2, 0, 0], edge_v = [0, 2, 0] }"#,
                r#""t.png""#,
            ),
        ),
    ] {
        mkfifo(&dir.join(name));
        std::fs::write(dir.join("x.toml"), toml).unwrap();
        expect(&dir, &["render", "x.toml", "-o", "o.png"], 2, "is a FIFO (named pipe), not a regular file", &[]);
        std::fs::remove_file(dir.join(name)).unwrap();
    }
    // /dev/zero as a mesh, allowed outside the folder: still not a regular file.
    symlink("/dev/zero", dir.join("zero.ply"));
    std::fs::write(dir.join("z.toml"), scene_with(r#"{ type = "mesh", file = "zero.ply" }"#, "0.5")).unwrap();
    expect(
        &dir,
        &["render", "z.toml", "-o", "o.png", "--allow-outside"],
        2,
        "a character device, not a regular file",
        &[],
    );
    expect(&dir, &["render", "z.toml", "-o", "o.png"], 2, "outside the scene's folder", &[]);
    // An MTL library and a glTF buffer that are FIFOs.
    mkfifo(&dir.join("lib.mtl"));
    std::fs::write(dir.join("mtl.obj"), "mtllib lib.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    std::fs::write(dir.join("o.toml"), scene_with(r#"{ type = "mesh", file = "mtl.obj" }"#, "0.5")).unwrap();
    expect(&dir, &["render", "o.toml", "-o", "o.png"], 2, "its material file", &[]);
    mkfifo(&dir.join("buf.bin"));
    std::fs::write(dir.join("g.gltf"), gltf_with_uri("buf.bin")).unwrap();
    std::fs::write(dir.join("g.toml"), scene_with(r#"{ type = "mesh", file = "g.gltf" }"#, "0.5")).unwrap();
    expect(&dir, &["render", "g.toml", "-o", "o.png"], 2, "buffer 0: cannot read its data file", &[]);
    // A checkpoint to resume that is a FIFO, or /dev/zero.
    mkfifo(&dir.join("r.ck"));
    expect(&dir, &["render", "s.toml", "--resume", "r.ck"], 2, "cannot read the checkpoint: it is a FIFO", &[]);
    expect(
        &dir,
        &["render", "s.toml", "--resume", "/dev/zero"],
        2,
        "cannot read the checkpoint: it is a character device",
        &[],
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A glTF file of one triangle whose buffer is the file `uri`.
fn gltf_with_uri(uri: &str) -> String {
    format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
 "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}}}]}}],
 "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "max": [1, 1, 0], "min": [0, 0, 0]}}],
 "bufferViews": [{{"buffer": 0, "byteLength": 36}}], "buffers": [{{"byteLength": 36, "uri": "{uri}"}}]}}"#
    )
}

/// A glTF file of one embedded triangle with the node graph `nodes` (JSON) and scene roots `roots`.
fn gltf_with_nodes(nodes: &str, roots: &str) -> String {
    gltf_with_uri("data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA").replace(
        r#""scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}]"#,
        &format!(r#""scenes": [{{"nodes": {roots}}}], "nodes": {nodes}"#),
    )
}

// 6. Malformed meshes that would hang.

#[test]
fn glb_node_cycles_and_shared_subtrees_are_refused_at_once() {
    let dir = folder("gltf-graph");
    let mesh_scene = scene_with(r#"{ type = "mesh", file = "g.gltf" }"#, "0.5");
    std::fs::write(dir.join("g.toml"), &mesh_scene).unwrap();
    // A node that is its own child.
    std::fs::write(dir.join("g.gltf"), gltf_with_nodes(r#"[{"mesh": 0, "children": [0]}]"#, "[0]")).unwrap();
    let r = expect(
        &dir,
        &["render", "g.toml", "-o", "o.png"],
        2,
        "g.gltf, scene 0: it lists node 0 as a root, but node 0 is its own child",
        &[],
    );
    assert!(r.seconds < 5.0);
    // A 40-level chain, each node listing the next twice: 2⁴⁰ visits if walked.
    let nodes: Vec<String> = (0..40)
        .map(|i| format!(r#"{{"mesh": 0, "children": [{0}, {0}]}}"#, i + 1))
        .chain([r#"{"mesh": 0}"#.to_owned()])
        .collect();
    std::fs::write(dir.join("g.gltf"), gltf_with_nodes(&format!("[{}]", nodes.join(", ")), "[0]")).unwrap();
    let r = expect(
        &dir,
        &["render", "g.toml", "-o", "o.png"],
        2,
        "g.gltf, node 0: it lists node 1 twice among its children",
        &[],
    );
    assert!(r.seconds < 5.0);
    // A subtree shared by two parents; a root listed twice.
    std::fs::write(
        dir.join("g.gltf"),
        gltf_with_nodes(r#"[{"children": [2]}, {"children": [2]}, {"mesh": 0}]"#, "[0, 1]"),
    )
    .unwrap();
    expect(&dir, &["render", "g.toml", "-o", "o.png"], 2, "node 2: it is a child of both node 0 and node 1", &[]);
    std::fs::write(dir.join("g.gltf"), gltf_with_nodes(r#"[{"mesh": 0}]"#, "[0, 0]")).unwrap();
    expect(&dir, &["render", "g.toml", "-o", "o.png"], 2, "it lists node 0 twice", &[]);
    // A proper tree renders.
    std::fs::write(
        dir.join("g.gltf"),
        gltf_with_nodes(r#"[{"children": [1, 2]}, {"mesh": 0}, {"mesh": 0, "translation": [0, 0, 1]}]"#, "[0]"),
    )
    .unwrap();
    expect(&dir, &["render", "g.toml", "-o", "o.png"], 0, "o.png: 32×24, 4 spp", &["o.png"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn ply_counts_beyond_the_file_are_refused_or_skipped_at_once() {
    let dir = folder("ply-counts");
    let header = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n";
    let mut body = Vec::new();
    for v in [[0f32, 0., 0.], [1., 0., 0.], [0., 1., 0.]] {
        v.iter().for_each(|x| body.extend(x.to_le_bytes()));
    }
    body.push(3);
    [0i32, 1, 2].iter().for_each(|i| body.extend(i.to_le_bytes()));
    let ply = |extra: &str| [format!("{header}{extra}end_header\n").into_bytes(), body.clone()].concat();
    std::fs::write(dir.join("m.toml"), scene_with(r#"{ type = "mesh", file = "m.ply" }"#, "0.5")).unwrap();
    // An element of 2⁶² records of no property: nothing to read, at once.
    std::fs::write(dir.join("m.ply"), ply("element junk 4611686018427387904\n")).unwrap();
    let r = expect(&dir, &["render", "m.toml", "-o", "o.png"], 0, "o.png: 32×24, 4 spp", &["o.png"]);
    assert!(r.seconds < 10.0);
    // With a property, the count cannot fit in the file.
    std::fs::write(dir.join("m.ply"), ply("element junk 4611686018427387904\nproperty uchar a\n")).unwrap();
    expect(&dir, &["render", "m.toml", "-o", "o.png"], 2, "element `junk` declares 4611686018427387904 records", &[]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_million_copies_of_a_triangle_cost_one() {
    let dir = folder("duplicates");
    let mut obj = String::from("v -1 -1 0\nv 1 -1 0\nv 0 1 0\nv 5 5 5\n");
    obj.push_str(&"f 1 2 3\n".repeat(1_000_000));
    // And a degenerate triangle (three collinear corners).
    obj.push_str("v 2 2 2\nv 3 3 3\nf 4 5 6\n");
    std::fs::write(dir.join("d.obj"), obj).unwrap();
    std::fs::write(dir.join("d.toml"), scene_with(r#"{ type = "mesh", file = "d.obj" }"#, "0.5")).unwrap();
    let r = expect(
        &dir,
        &["render", "d.toml", "-o", "o.png", "--stats"],
        0,
        "left out: 999999 duplicate and 1 degenerate triangles",
        &["o.png"],
    );
    // Without the pruning, each ray met a million boxes (about 2 ms a ray, 6 s for this image).
    assert!(r.stdout.contains("stats: 1 objects, 1 meshes, 1 triangles"), "{}", r.stdout);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn faces_of_too_many_corners_are_refused() {
    let dir = folder("big-face");
    let n = 5000;
    let mut obj = String::new();
    for k in 0..n {
        let a = k as f32 / n as f32 * std::f32::consts::TAU;
        obj += &format!("v {} {} 0\n", a.cos(), a.sin());
    }
    obj += "f";
    for k in 1..=n {
        obj += &format!(" {k}");
    }
    obj += "\n";
    std::fs::write(dir.join("f.obj"), obj).unwrap();
    std::fs::write(dir.join("f.toml"), scene_with(r#"{ type = "mesh", file = "f.obj" }"#, "0.5")).unwrap();
    expect(
        &dir,
        &["render", "f.toml", "-o", "o.png"],
        2,
        "f.obj, line 5001: a face of 5000 corners, more than the 4096 reflet reads",
        &[],
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

// 7. References stay inside the scene's folder.

#[test]
fn gltf_buffer_uris_cannot_escape_the_folder() {
    let dir = folder("gltf-escape");
    std::fs::create_dir_all(dir.join("scene")).unwrap();
    std::fs::write(dir.join("outside.bin"), [0u8; 36]).unwrap();
    std::fs::write(dir.join("scene/s.toml"), scene_with(r#"{ type = "mesh", file = "g.gltf" }"#, "0.5")).unwrap();
    let s = dir.join("scene");
    for (uri, message) in [
        ("../../../../../../etc/passwd", "leads to /etc/passwd, outside the scene's folder"),
        ("/etc/passwd", "/etc/passwd is an absolute path"),
        ("%2e%2e/%2e%2e/%2e%2e/%2e%2e/%2e%2e/etc/passwd", "leads to /etc/passwd, outside the scene's folder"),
        ("%2E%2E/outside.bin", "outside.bin, outside the scene's folder"),
        ("link.bin", "outside the scene's folder"),
    ] {
        let _ = std::fs::remove_file(s.join("link.bin"));
        symlink("../outside.bin", s.join("link.bin"));
        std::fs::write(s.join("g.gltf"), gltf_with_uri(uri)).unwrap();
        expect(&s, &["render", "s.toml", "-o", "o.png"], 2, message, &[]);
    }
    // Told otherwise, reflet reads it.
    std::fs::write(s.join("g.gltf"), gltf_with_uri("../outside.bin")).unwrap();
    expect(&s, &["render", "s.toml", "-o", "o.png", "--allow-outside"], 0, "o.png: 32×24", &["o.png"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn meshes_mtl_files_textures_and_environment_images_stay_inside_the_folder() {
    let dir = folder("escape");
    std::fs::create_dir_all(dir.join("scene")).unwrap();
    let s = dir.join("scene");
    std::fs::write(dir.join("m.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    std::fs::write(dir.join("lib.mtl"), "newmtl a\nKd 1 0 0\n").unwrap();
    write_png(&dir.join("t.png"), 2, 2);
    std::fs::write(s.join("s.toml"), scene_with(r#"{ type = "mesh", file = "../m.obj" }"#, "0.5")).unwrap();
    expect(&s, &["render", "s.toml", "-o", "o.png"], 2, "m.obj, outside the scene's folder", &[]);
    std::fs::write(
        s.join("s.toml"),
        scene_with(&format!(r#"{{ type = "mesh", file = "{}" }}"#, dir.join("m.obj").display()), "0.5"),
    )
    .unwrap();
    expect(&s, &["render", "s.toml", "-o", "o.png"], 2, "is an absolute path", &[]);
    std::fs::write(s.join("in.obj"), "mtllib ../lib.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    std::fs::write(s.join("s.toml"), scene_with(r#"{ type = "mesh", file = "in.obj" }"#, "0.5")).unwrap();
    expect(&s, &["render", "s.toml", "-o", "o.png"], 2, "its material file", &[]);
    // A texture named by an MTL library inside the folder, leading out of it.
    std::fs::write(s.join("in.mtl"), "newmtl a\nKd 1 0 0\nmap_Kd ../t.png\n").unwrap();
    std::fs::write(s.join("in.obj"), "mtllib in.mtl\nusemtl a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\n")
        .unwrap();
    expect(&s, &["render", "s.toml", "-o", "o.png"], 2, "outside the scene's folder", &[]);
    let quad = r#"{ type = "quad", corner = [-1, -1, 0], edge_u = [2, 0, 0], edge_v = [0, 2, 0] }"#;
    std::fs::write(s.join("s.toml"), scene_with(quad, r#""../t.png""#)).unwrap();
    expect(&s, &["render", "s.toml", "-o", "o.png"], 2, "texture ../t.png:", &[]);
    std::fs::write(s.join("s.toml"), format!("{SCENE}[[lights]]\ntype = \"environment\"\nfile = \"/etc/hostname\"\n"))
        .unwrap();
    expect(&s, &["render", "s.toml", "-o", "o.png"], 2, "is an absolute path", &[]);
    // --allow-outside: the texture is read.
    std::fs::write(s.join("s.toml"), scene_with(quad, r#""../t.png""#)).unwrap();
    expect(&s, &["render", "s.toml", "-o", "o.png", "--allow-outside"], 0, "o.png: 32×24", &["o.png"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn serve_reads_outside_the_folder_only_with_allow_outside() {
    let dir = folder("serve-outside");
    std::fs::create_dir_all(dir.join("scene")).unwrap();
    let s = dir.join("scene");
    std::fs::write(dir.join("m.obj"), "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    std::fs::write(s.join("s.toml"), scene_with(r#"{ type = "mesh", file = "../m.obj" }"#, "0.5")).unwrap();
    let r = expect(&s, &["serve", "s.toml", "--port", "0"], 2, "m.obj, outside the scene's folder", &[]);
    assert!(r.stderr.contains("--allow-outside"), "{}", r.stderr);
    // A scene file that is a FIFO is refused at once, not waited on.
    mkfifo(&s.join("f.toml"));
    expect(&s, &["serve", "f.toml", "--port", "0"], 2, "f.toml is a FIFO (named pipe), not a regular file", &[]);
    std::fs::remove_file(s.join("f.toml")).unwrap();
    // Allowed, it serves: wait for its URL, then stop it (Ctrl-C).
    let before = snapshot(&dir);
    let mut child = Command::new(env!("CARGO_BIN_EXE_reflet"))
        .args(["serve", "s.toml", "--port", "0", "--allow-outside"])
        .current_dir(&s)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stdout = child.stdout.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        use std::io::BufRead;
        for line in std::io::BufReader::new(stdout).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let line = rx.recv_timeout(Duration::from_secs(30));
    assert!(Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap().success());
    let status = child.wait().unwrap();
    let stderr = std::io::read_to_string(child.stderr.take().unwrap()).unwrap();
    let line = line.unwrap_or_else(|_| panic!("no URL within 30 s (exit {status:?}): {stderr}"));
    assert!(line.starts_with("reflet serve: open http://127.0.0.1:"), "{line}\n{stderr}");
    assert_only_changed(&before, &snapshot(&dir), &[], "reflet serve --allow-outside");
    std::fs::remove_dir_all(&dir).unwrap();
}

// 8. Decompression bombs: refused from the image's header, before decoding.

#[test]
fn decompression_bombs_are_refused_before_decoding() {
    let dir = folder("bombs");
    let quad = r#"{ type = "quad", corner = [-1, -1, 0], edge_u = [2, 0, 0], edge_v = [0, 2, 0] }"#;
    // A header announcing 12000 × 12000 texels over garbage: decoding would say "cannot decode it".
    std::fs::write(dir.join("bomb.png"), png_header(12000, 12000)).unwrap();
    std::fs::write(dir.join("b.toml"), scene_with(quad, r#""bomb.png""#)).unwrap();
    expect(
        &dir,
        &["render", "b.toml", "-o", "o.png", "--max-memory", "100MiB"],
        2,
        "texture bomb.png: decoding its 12000 × 12000 texels needs about 137 MiB",
        &[],
    );
    // Several real images, counted together: the third does not fit.
    let mut materials = String::new();
    let mut objects = String::new();
    for k in 0..4 {
        write_png(&dir.join(format!("t{k}.png")), 2000, 2000);
        materials += &format!("[materials.m{k}]\ntype = \"lambert\"\nreflectance = \"t{k}.png\"\n");
        objects += &format!("[[objects]]\nshape = {quad}\nmaterial = \"m{k}\"\n");
    }
    std::fs::write(dir.join("many.toml"), format!("{}{materials}{objects}", SCENE.split("[materials").next().unwrap()))
        .unwrap();
    expect(
        &dir,
        &["render", "many.toml", "-o", "o.png", "--max-memory", "130MiB"],
        2,
        "texture t2.png: converting its 2000 × 2000 texels needs about",
        &[],
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_address_space_limit_counts_like_the_memory() {
    // Four real 12000 × 12000 grey PNGs (about 150 KB each) under `ulimit -v` of 1.5 GiB: their colour
    // texels alone need 1.6 GiB each; refused from the limit, not aborted by the allocator.
    let dir = folder("ulimit");
    write_png(&dir.join("big0.png"), 12000, 12000);
    let quad = r#"{ type = "quad", corner = [-1, -1, 0], edge_u = [2, 0, 0], edge_v = [0, 2, 0] }"#;
    let mut text = SCENE.split("[materials").next().unwrap().to_owned();
    for k in 0..4 {
        if k > 0 {
            std::fs::copy(dir.join("big0.png"), dir.join(format!("big{k}.png"))).unwrap();
        }
        text += &format!(
            "[materials.m{k}]\ntype = \"lambert\"\nreflectance = \"big{k}.png\"\n[[objects]]\nshape = {quad}\nmaterial = \"m{k}\"\n"
        );
    }
    std::fs::write(dir.join("u.toml"), text).unwrap();
    let r = expect_with(
        &dir,
        &["render", "u.toml", "-o", "o.png", "--threads", "1"],
        Some("ulimit -v 1572864;"),
        2,
        "texture big0.png: converting its 12000 × 12000 texels needs about",
        &[],
    );
    assert!(r.stderr.contains("(the address-space limit (ulimit -v))"), "{}", r.stderr);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The signature and IHDR chunk of a grey 8-bit PNG of `w × h`, and an IDAT chunk of garbage.
fn png_header(w: u32, h: u32) -> Vec<u8> {
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    let chunk = |png: &mut Vec<u8>, kind: &[u8], data: &[u8]| {
        png.extend((data.len() as u32).to_be_bytes());
        let mut body = kind.to_vec();
        body.extend(data);
        png.extend(&body);
        png.extend(crc32(&body).to_be_bytes());
    };
    let mut ihdr = w.to_be_bytes().to_vec();
    ihdr.extend(h.to_be_bytes());
    ihdr.extend([8, 0, 0, 0, 0]);
    chunk(&mut png, b"IHDR", &ihdr);
    chunk(&mut png, b"IDAT", &[0x78, 0x9c, 1, 2, 3, 4]);
    chunk(&mut png, b"IEND", &[]);
    png
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 { (crc >> 1) ^ 0xedb8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

// 9. Signals while loading stop it at once; SIGHUP is SIGTERM.

#[test]
fn a_signal_while_the_scene_loads_exits_at_once() {
    let dir = folder("signal-loading");
    // A binary PLY of 2 million triangles: seconds to load and build.
    let n = 1000u32;
    let mut ply = format!("ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n", n * n, 2 * (n - 1) * (n - 1)).into_bytes();
    for j in 0..n {
        for i in 0..n {
            let (x, y) = (i as f32 / n as f32, j as f32 / n as f32);
            for v in [x, y, (x * 40.0).sin() * (y * 40.0).cos() * 0.1] {
                ply.extend(v.to_le_bytes());
            }
        }
    }
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let k = (j * n + i) as i32;
            for t in [[k, k + 1, k + n as i32], [k + 1, k + n as i32 + 1, k + n as i32]] {
                ply.push(3);
                t.iter().for_each(|v| ply.extend(v.to_le_bytes()));
            }
        }
    }
    std::fs::write(dir.join("big.ply"), ply).unwrap();
    std::fs::write(dir.join("b.toml"), scene_with(r#"{ type = "mesh", file = "big.ply" }"#, "0.5")).unwrap();
    for (signal, code) in [("INT", 130), ("TERM", 143), ("HUP", 129)] {
        let before = snapshot(&dir);
        let mut child = Command::new(env!("CARGO_BIN_EXE_reflet"))
            .args(["render", "b.toml", "-o", "o.png"])
            .current_dir(&dir)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(300));
        let sent = Instant::now();
        assert!(Command::new("kill").arg(format!("-{signal}")).arg(child.id().to_string()).status().unwrap().success());
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s;
            }
            assert!(sent.elapsed() < Duration::from_secs(5), "SIG{signal}: still loading 5 s after the signal");
            std::thread::sleep(Duration::from_millis(5));
        };
        let waited = sent.elapsed();
        let stderr = std::io::read_to_string(child.stderr.take().unwrap()).unwrap();
        assert_eq!(status.code(), Some(code), "SIG{signal}: {stderr}");
        assert!(waited < Duration::from_secs(1), "SIG{signal}: {waited:?} after the signal");
        assert!(
            stderr.contains(&format!("interrupted by SIG{signal} while loading the scene: nothing written")),
            "{stderr}"
        );
        assert_eq!(before, snapshot(&dir), "SIG{signal} wrote something");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sighup_while_rendering_saves_like_sigterm() {
    let dir = folder("sighup");
    let mut child = Command::new(env!("CARGO_BIN_EXE_reflet"))
        .args([
            "render",
            "s.toml",
            "-o",
            "o.png",
            "--spp",
            "1000000",
            "--checkpoint",
            "r.ck",
            "--width",
            "64",
            "--height",
            "48",
        ])
        .current_dir(&dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait for a pass or two to be done.
    std::thread::sleep(Duration::from_millis(1500));
    assert!(Command::new("kill").args(["-HUP", &child.id().to_string()]).status().unwrap().success());
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(start.elapsed() < Duration::from_secs(10), "SIGHUP: still running");
        std::thread::sleep(Duration::from_millis(5));
    };
    let stdout = std::io::read_to_string(child.stdout.take().unwrap()).unwrap();
    assert_eq!(status.code(), Some(129), "{stdout}");
    assert!(stdout.contains("interrupted by SIGHUP"), "{stdout}");
    assert!(dir.join("o.png").exists() && dir.join("r.ck").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

// 10. The smaller ones.

#[test]
fn a_scene_name_that_is_not_utf8_names_its_image_byte_for_byte() {
    use std::os::unix::ffi::OsStrExt;
    let dir = folder("not-utf8-name");
    let name = std::ffi::OsStr::from_bytes(b"s\xff.toml");
    std::fs::copy(dir.join("s.toml"), dir.join(name)).unwrap();
    let before = snapshot(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_reflet")).arg("render").arg(name).current_dir(&dir).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let png = dir.join(std::ffi::OsStr::from_bytes(b"s\xff.png"));
    assert!(png.exists(), "{:?}", std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect::<Vec<_>>());
    let after = snapshot(&dir);
    assert_eq!(after.len(), before.len() + 1);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn output_lost_on_a_full_stdout_is_an_error() {
    let dir = folder("dev-full");
    for args in [
        vec!["brdf", "check", "--material", "type = \"lambert\"", "--samples", "1000", "--json"],
        vec!["render", "s.toml", "-o", "o.png"],
        vec!["check", "s.toml"],
    ] {
        let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
        let out =
            Command::new(env!("CARGO_BIN_EXE_reflet")).args(&args).current_dir(&dir).stdout(full).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(
            stderr.contains("error: cannot write to the standard output: No space left on device"),
            "{args:?}: {stderr}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn invisible_characters_in_messages_are_escaped() {
    let dir = folder("bidi");
    std::fs::write(dir.join("b.toml"), scene_with("{ type = \"mesh\", file = \"evil\u{202e}gnp.obj\" }", "0.5"))
        .unwrap();
    let r = expect(&dir, &["render", "b.toml", "-o", "o.png"], 2, r"evil\u{202e}gnp.obj", &[]);
    assert!(!r.stderr.contains('\u{202e}'), "{}", r.stderr);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn json_and_toml_with_a_byte_order_mark_both_load_and_a_json_array_is_named() {
    let dir = folder("bom");
    std::fs::write(dir.join("b.toml"), format!("\u{feff}{SCENE}")).unwrap();
    expect(&dir, &["render", "b.toml", "-o", "t.png"], 0, "t.png: 32×24", &["t.png"]);
    let json = r#"{"render": {"width": 32, "height": 24, "spp": 4}, "camera": {"position": [0, 0, -3], "look_at": [0, 0, 0]}}"#;
    std::fs::write(dir.join("b.json"), format!("\u{feff}{json}")).unwrap();
    expect(&dir, &["render", "b.json", "-o", "j.png"], 0, "j.png: 32×24", &["j.png"]);
    std::fs::write(dir.join("a.json"), format!("[{json}]")).unwrap();
    expect(
        &dir,
        &["render", "a.json", "-o", "a.png"],
        2,
        "a.json:1:1: the scene is an array; a scene file is one JSON object",
        &[],
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_write_error_while_encoding_exr_says_what_failed() {
    let dir = folder("exr-full");
    // Files of more than 1 KiB cannot be written: the EXR encoder meets EFBIG.
    let r = expect_with(
        &dir,
        &["render", "s.toml", "-o", "o.exr"],
        Some("trap '' XFSZ; ulimit -f 1;"),
        1,
        "o.exr: could not write the image: File too large",
        &[],
    );
    assert!(!r.stderr.contains("Format error"), "{}", r.stderr);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A tmpfs of `kib` KiB mounted at `path`, filled up, unmounted when dropped (`None` where `mount` is
/// refused: it needs root).
struct FullDisk(PathBuf);

impl FullDisk {
    fn mount(path: &Path, kib: u32) -> Option<FullDisk> {
        std::fs::create_dir_all(path).unwrap();
        let mounted = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={kib}k"), "tmpfs"])
            .arg(path)
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        if !mounted {
            return None;
        }
        let disk = FullDisk(path.to_owned());
        let mut filler = std::fs::File::create(path.join("filler")).unwrap();
        while filler.write_all(&[0u8; 1024]).and_then(|()| filler.sync_all()).is_ok() {}
        Some(disk)
    }
}

impl Drop for FullDisk {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_is_reported_and_loses_nothing() {
    // A real ENOSPC (a full tmpfs), for the image and for a checkpoint in another folder.
    let dir = folder("full-disk");
    let Some(disk) = FullDisk::mount(&dir.join("full"), 64) else {
        eprintln!("SKIPPED the full-disk cases: mounting a tmpfs needs root");
        return;
    };
    let r = expect(
        &dir,
        &["render", "s.toml", "-o", "full/o.exr", "--width", "64", "--height", "48"],
        1,
        "full/o.exr: could not write the image: No space left on device",
        &[],
    );
    assert!(!r.stderr.contains("Format error"), "{}", r.stderr);
    assert_eq!(std::fs::read_dir(&disk.0).unwrap().count(), 1, "only the filler: no temporary file left");
    // A complete image, then a render whose checkpoint's folder is full: warned, the image whole.
    assert_eq!(run(&dir, &["render", "s.toml", "-o", "o.png", "--spp", "16", "--quiet"]).code, Some(0));
    let r = expect(
        &dir,
        &["render", "s.toml", "-o", "o.png", "--spp", "16", "--checkpoint", "full/r.ck", "--checkpoint-every", "0s"],
        0,
        "the render goes on without it",
        &["o.png"],
    );
    assert!(r.stderr.contains("r.ck") && r.stderr.contains("No space left on device"), "{}", r.stderr);
    assert!(r.stdout.contains("o.png: 32×24, 16 spp"), "{}", r.stdout);
    assert_eq!(std::fs::read_dir(&disk.0).unwrap().count(), 1, "only the filler: no temporary file left");
    drop(disk);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_scene_too_large_for_the_memory_is_refused_before_parsing() {
    let dir = folder("huge-scene");
    let mut text = SCENE.to_owned();
    let mut f = std::fs::File::create(dir.join("h.toml")).unwrap();
    for k in 0..20_000 {
        text += &format!(
            "[[objects]]\nshape = {{ type = \"sphere\", center = [{k}, 0, 5], radius = 0.4 }}\nmaterial = \"grey\"\n"
        );
    }
    f.write_all(text.as_bytes()).unwrap();
    drop(f);
    // About 1.9 MB of text: 64 bytes a byte (117 MiB) are more than 64 MiB.
    expect(
        &dir,
        &["render", "h.toml", "-o", "o.png", "--max-memory", "64MiB"],
        2,
        "the scene file is too large: parsing the scene needs about 117 MiB",
        &[],
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
