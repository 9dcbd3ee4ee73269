//! The glTF node graph: the input is read as a graph of up to 64 nodes (each node's children, which of
//! them hold the mesh, a transform), and the scene's root nodes, written as a glTF file around one
//! embedded triangle and imported from memory. Cycles, nodes listed twice, shared subtrees and long
//! chains must give a one-line error or a scene that visits each node once, quickly.
#![no_main]

use reflet::io::Inputs;
use reflet::scene::ContentHasher;
use reflet::scene::import::gltf::import_bytes;
use std::fmt::Write;
use std::path::Path;

/// One triangle: three VEC3 float positions, base64.
const TRIANGLE: &str = "AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA";

fn gltf_of(data: &[u8]) -> Option<(String, usize)> {
    let mut bytes = data.iter().copied();
    let n = usize::from(bytes.next()? % 64) + 1;
    let mut nodes = Vec::with_capacity(n);
    for _ in 0..n {
        let b = bytes.next().unwrap_or(0);
        let children: Vec<usize> = (0..b & 7).map(|_| usize::from(bytes.next().unwrap_or(0)) % n).collect();
        let mut node = String::from("{");
        if b & 8 != 0 {
            node += "\"mesh\": 0, ";
        }
        if b & 16 != 0 {
            node += "\"translation\": [1, 2, 3], ";
        }
        if b & 32 != 0 {
            node += "\"scale\": [2, 2, 2], ";
        }
        let list: Vec<String> = children.iter().map(|c| c.to_string()).collect();
        if !children.is_empty() {
            write!(node, "\"children\": [{}]", list.join(", ")).ok()?;
        } else {
            node += "\"name\": \"leaf\"";
        }
        node += "}";
        nodes.push(node);
    }
    let roots_byte = bytes.next().unwrap_or(1);
    let roots: Vec<String> =
        (0..(roots_byte & 7).max(1)).map(|_| (usize::from(bytes.next().unwrap_or(0)) % n).to_string()).collect();
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [{}]}}], "nodes": [{}],
 "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}}}]}}],
 "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "max": [1, 1, 0], "min": [0, 0, 0]}}],
 "bufferViews": [{{"buffer": 0, "byteLength": 36}}],
 "buffers": [{{"byteLength": 36, "uri": "data:application/octet-stream;base64,{TRIANGLE}"}}]}}"#,
        roots.join(", "),
        nodes.join(", ")
    );
    Some((json, n))
}

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Some((json, nodes)) = gltf_of(data) else { return };
    let inputs = Inputs::new(Path::new("."));
    match import_bytes(json.as_bytes(), Path::new("graph.gltf"), &inputs, ContentHasher::default()) {
        // Each node is visited once at most: no more mesh placements than nodes.
        Ok(imported) => assert!(imported.meshes.len() <= nodes, "{} placements of {nodes} nodes", imported.meshes.len()),
        Err(e) => assert!(!e.to_string().contains('\n'), "a two-line error: {e}"),
    }
    assert!(inputs.files_read().is_empty(), "a file was read");
});
