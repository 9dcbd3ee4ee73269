//! A TOML scene file, parsed and built: any input must give a scene or a located one-line error, never a
//! panic; a scene that builds is then rendered at 4 × 3 pixels, 1 sample, which must not panic either
//! and must leave a finite film (invalid samples are dropped).
#![no_main]

use libfuzzer_sys::fuzz_target;
use reflet::scene::{Overrides, SceneFormat, load_str};
use std::sync::atomic::AtomicBool;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    match load_str("fuzz.toml", text, SceneFormat::Toml, &Overrides::default()) {
        Err(e) => assert!(!e.to_string().contains('\n')),
        Ok(_) => {
            let tiny = Overrides { width: Some(4), height: Some(3), spp: Some(1), seed: None };
            let Ok((scene, settings)) = load_str("fuzz.toml", text, SceneFormat::Toml, &tiny) else { return };
            let mut film = reflet::Film::new(4, 3);
            reflet::render::render(&scene, &settings, &mut film, &|_| {}, &AtomicBool::new(false));
            assert!(film.sums().iter().flatten().all(|v| v.is_finite()));
        }
    }
});
