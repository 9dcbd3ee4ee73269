//! What the three mesh targets share: the bytes go through a file because the importers read files
//! (and, for OBJ and glTF, the files those name beside them); any input must give meshes or a one-line
//! error naming the file, never a panic.

/// Writes `data` to a file ending in `.{ext}` and imports it.
pub fn import_bytes(data: &[u8], ext: &str) {
    let dir = std::env::temp_dir().join(format!("reflet-fuzz-{ext}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("mesh.{ext}"));
    std::fs::write(&path, data).unwrap();
    if let Err(e) = reflet::scene::import::import(&path) {
        assert!(!e.to_string().contains('\n'), "a two-line error: {e}");
    }
}
