//! A checkpoint file, read and checked: any input must give a checkpoint or an error, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    match reflet::checkpoint::read_bytes(Path::new("fuzz.ck"), data) {
        Ok(c) => assert_eq!(c.film.sums().len(), c.header.width as usize * c.header.height as usize),
        Err(e) => {
            let _ = e.to_string();
        }
    }
});
