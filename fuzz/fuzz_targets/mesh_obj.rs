//! A OBJ mesh file, read by reflet's importer: any input must give meshes or an error naming the file,
//! never a panic. The bytes go through a file because the importers read files (and, for OBJ and glTF,
//! the files those name beside them).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let dir = std::env::temp_dir().join(format!("reflet-fuzz-obj-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // glTF: JSON when the input starts like JSON, binary (.glb) otherwise.
    let ext = match "obj" {
        "gltf" if data.first() != Some(&b'{') => "glb",
        other => other,
    };
    let path = dir.join(format!("mesh.{ext}"));
    std::fs::write(&path, data).unwrap();
    if let Err(e) = reflet::scene::import::import(&path) {
        assert!(!e.to_string().contains('\n'), "a two-line error: {e}");
    }
});
