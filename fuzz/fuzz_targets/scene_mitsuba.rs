//! A Mitsuba 3 XML scene, read and mapped: any input must give a description or a located one-line
//! error, never a panic; a description that builds is rendered at 4 × 3 pixels, 1 sample. Files it
//! names are looked for in an empty temporary folder (so includes and meshes fail cleanly).
#![no_main]

use libfuzzer_sys::fuzz_target;
use reflet::scene::import::mitsuba::{Options, read_str};
use std::sync::atomic::AtomicBool;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let dir = std::env::temp_dir().join("reflet-fuzz-mitsuba");
    let _ = std::fs::create_dir_all(&dir);
    for lenient in [false, true] {
        match read_str("fuzz.xml", text, &dir, &Options { lenient, ..Default::default() }) {
            Err(e) => assert!(!e.to_string().contains('\n')),
            Ok(mut imported) => {
                let r = &mut imported.desc.render;
                (r.width, r.height, r.spp) = (4, 3, 1);
                if let Ok((scene, settings)) = reflet::scene::build::build_in(&imported.desc, &dir) {
                    let mut film = reflet::Film::new(4, 3);
                    reflet::render::render(&scene, &settings, &mut film, &|_| {}, &AtomicBool::new(false));
                    assert!(film.sums().iter().flatten().all(|v| v.is_finite()));
                }
            }
        }
    }
});
