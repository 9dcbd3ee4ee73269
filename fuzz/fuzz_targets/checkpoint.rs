//! A checkpoint file, read and checked: any input must give a checkpoint or an error, never a panic.
//! Each input is read twice: as it is, and with its last four bytes replaced by the right CRC-32, so that
//! the checks behind the checksum (sizes, sample counts, finite sums) are fuzzed too.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fn read(data: &[u8]) {
    match reflet::checkpoint::read_bytes(Path::new("fuzz.ck"), data) {
        Ok(c) => {
            assert_eq!(c.film.sums().len(), c.header.width as usize * c.header.height as usize);
            assert!(c.header.samples <= c.header.spp);
        }
        Err(e) => assert!(!e.to_string().contains('\n')),
    }
}

fuzz_target!(|data: &[u8]| {
    read(data);
    if data.len() >= 4 {
        let mut fixed = data.to_vec();
        let body = fixed.len() - 4;
        let crc = crc32fast::hash(&fixed[..body]);
        fixed[body..].copy_from_slice(&crc.to_le_bytes());
        read(&fixed);
    }
});
