//! Helpers shared by the CLI's integration tests (each test file is its own crate and uses a part of
//! them, hence `dead_code` allowed): running the real binary, fresh folders, reading its output, and
//! hashing a folder to tell what a run changed.

#![allow(dead_code)]

use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository's root (scenes/, tests/bad/).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

/// Runs `reflet args` in `cwd` to its end.
pub fn reflet(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_reflet")).args(args).current_dir(cwd).output().unwrap()
}

/// A fresh, empty folder named after the test file, `name` and the process.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("reflet-{}-{name}-{}", env!("CARGO_CRATE_NAME"), std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The standard output of a run that must have succeeded.
pub fn ok(out: &Output) -> String {
    assert!(out.status.success(), "exit {:?}: {}", out.status.code(), String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout.clone()).unwrap()
}

/// The standard output of a run that must have succeeded, as JSON.
pub fn json(out: &Output) -> Value {
    serde_json::from_str(&ok(out)).expect("stdout is JSON")
}

/// A JSON number.
pub fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{v} is not a number"))
}

/// What is at each path under `dir`: a file's content hash, a link's target, or the kind of a
/// special file; links are not followed.
pub fn snapshot(dir: &Path) -> BTreeMap<PathBuf, String> {
    use std::os::unix::fs::FileTypeExt;
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            let meta = std::fs::symlink_metadata(&path).unwrap();
            let ty = meta.file_type();
            let what = if ty.is_symlink() {
                format!("link → {}", std::fs::read_link(&path).unwrap().display())
            } else if ty.is_dir() {
                stack.push(path.clone());
                "folder".to_owned()
            } else if ty.is_file() {
                format!("file {:016x}", fnv(&std::fs::read(&path).unwrap()))
            } else if ty.is_fifo() {
                "fifo".to_owned()
            } else if ty.is_char_device() {
                "char device".to_owned()
            } else {
                "special".to_owned()
            };
            out.insert(path.strip_prefix(dir).unwrap().to_path_buf(), what);
        }
    }
    out
}

/// Panics naming the first path that differs between two snapshots of a folder and is not in `changed`.
pub fn assert_only_changed(
    before: &BTreeMap<PathBuf, String>,
    after: &BTreeMap<PathBuf, String>,
    changed: &[&str],
    what: &str,
) {
    let allowed: Vec<PathBuf> = changed.iter().map(PathBuf::from).collect();
    for path in before.keys().chain(after.keys()) {
        if before.get(path) != after.get(path) && !allowed.contains(path) {
            panic!("{what} changed {} ({:?} → {:?})", path.display(), before.get(path), after.get(path));
        }
    }
}

/// 64-bit FNV-1a.
pub fn fnv(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3))
}
