//! The PLY header: the input up to its first 0xFF byte is the header's lines (after `ply`, before
//! `end_header`), the rest the body, parsed from memory. Element counts and list lengths of any size
//! must give a one-line error or mesh data at once: counts are bounded by the body's size.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let split = data.iter().position(|&b| b == 0xff).unwrap_or(data.len());
    let (header, body) = data.split_at(split);
    let body = body.get(1..).unwrap_or(&[]);
    let mut file = b"ply\n".to_vec();
    file.extend_from_slice(header);
    file.extend_from_slice(b"\nend_header\n");
    file.extend_from_slice(body);
    match reflet::scene::import::ply::parse(&file) {
        Ok(mesh) => {
            let n = mesh.positions.len();
            assert!(mesh.indices.iter().flatten().all(|&i| (i as usize) < n), "an index past the vertices");
            // No more data than the body could describe.
            assert!(mesh.positions.len() <= body.len() + header.len(), "{} vertices from {} bytes", n, body.len());
        }
        Err((place, message)) => assert!(!message.contains('\n') && !place.contains('\n'), "{place}: {message}"),
    }
});
