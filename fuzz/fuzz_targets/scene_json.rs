//! A JSON scene file, parsed and built: any input must give a scene or a located one-line error, never a
//! panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use reflet::scene::{Overrides, SceneFormat, load_str};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Err(e) = load_str("fuzz.json", text, SceneFormat::Json, &Overrides::default()) {
        assert!(!e.to_string().contains('\n'));
    }
});
