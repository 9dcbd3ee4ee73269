//! A glTF file, read by reflet's importer (see `mesh_common.rs`): JSON when the input starts like JSON,
//! binary (.glb) otherwise.
#![no_main]

#[path = "mesh_common.rs"]
mod mesh_common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let ext = if data.first() == Some(&b'{') { "gltf" } else { "glb" };
    mesh_common::import_bytes(data, ext)
});
