//! The files the server reads and writes: only inside the scene's folder, never through a symlink, never
//! half-written.

use std::path::{Component, Path, PathBuf};

/// The largest scene file the server reads or writes.
pub const MAX_SCENE_BYTES: u64 = 4 << 20;

/// The path of `name` inside `folder`, for a scene file to write: a relative path of normal components
/// (no `..`, no root, no drive), ending in `.toml` or `.json`, whose folder exists inside `folder` (its
/// real path, symlinks resolved, under the real `folder`), and which is not itself a symlink.
pub fn scene_path_in(folder: &Path, name: &str) -> Result<PathBuf, String> {
    let refuse = |why: &str| Err(format!("`{name}`: {why}"));
    if name.is_empty() || name.len() > 255 || name.chars().any(char::is_control) {
        return refuse("give a file name such as my-scene.toml");
    }
    let relative = Path::new(name);
    if !relative.components().all(|c| matches!(c, Component::Normal(_))) {
        return refuse("give a file name inside the scene's folder (no `..`, no absolute path)");
    }
    let ext = relative.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("toml" | "json")) {
        return refuse("a scene file ends in .toml or .json");
    }
    let root = folder.canonicalize().map_err(|e| format!("{}: {e}", folder.display()))?;
    let path = root.join(relative);
    let parent = path.parent().unwrap_or(&root);
    let real_parent = parent.canonicalize().map_err(|_| format!("`{name}`: its folder does not exist"))?;
    if !real_parent.starts_with(&root) {
        return refuse("its folder lies outside the scene's folder (through a symlink)");
    }
    let path = real_parent.join(path.file_name().unwrap_or_default());
    if let Ok(meta) = std::fs::symlink_metadata(&path) {
        if meta.file_type().is_symlink() {
            return refuse("it is a symlink; reflet does not write through one");
        }
        if !meta.is_file() {
            return refuse("it exists and is not a file");
        }
    }
    Ok(path)
}

/// Reads a scene file: a regular file (a FIFO or a device is refused at once, not waited on), no larger
/// than [`MAX_SCENE_BYTES`], of UTF-8 text (a leading byte-order mark dropped, as `reflet render` does).
pub fn read_scene(path: &Path) -> Result<String, String> {
    let shown = path.display();
    let budget = reflet::resources::MemoryBudget::new(MAX_SCENE_BYTES, "the largest scene file reflet serve reads");
    let (bytes, _) = reflet::io::read_regular(path, &budget).map_err(|e| e.to_string())?;
    let text = reflet::scene::load::scene_text(&bytes).map_err(|e| format!("{shown}: cannot read: {e}"))?;
    Ok(text.to_owned())
}

/// Writes `text` to `path` atomically (a reader sees the old file or the whole new one).
pub fn write_scene(path: &Path, text: &str) -> Result<(), String> {
    use std::io::Write;
    reflet::film::write_atomically(path, |out| out.write_all(text.as_bytes()))
        .map_err(|e| format!("{}: cannot write: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn folder(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("reflet-serve-files-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        dir
    }

    #[test]
    fn names_stay_inside_the_folder() {
        let dir = folder("names");
        let real = dir.canonicalize().unwrap();
        assert_eq!(scene_path_in(&dir, "a.toml").unwrap(), real.join("a.toml"));
        assert_eq!(scene_path_in(&dir, "sub/b.json").unwrap(), real.join("sub/b.json"));
        for bad in ["../a.toml", "/etc/a.toml", "sub/../../a.toml", "a.png", "", "nosuch/a.toml", "a\n.toml", "."] {
            assert!(scene_path_in(&dir, bad).is_err(), "{bad:?}");
        }
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink("/tmp", dir.join("out")).unwrap();
            assert!(scene_path_in(&dir, "out/a.toml").unwrap_err().contains("outside"));
            std::os::unix::fs::symlink("/tmp/elsewhere.toml", dir.join("link.toml")).unwrap();
            assert!(scene_path_in(&dir, "link.toml").unwrap_err().contains("symlink"));
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn writes_are_whole() {
        let dir = folder("writes");
        let path = dir.join("s.toml");
        write_scene(&path, "a = 1\n").unwrap();
        assert_eq!(read_scene(&path).unwrap(), "a = 1\n");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 2, "no temporary file left");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
