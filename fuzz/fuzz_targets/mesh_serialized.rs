//! A Mitsuba serialized mesh, read by reflet's importer (see `mesh_common.rs`).
#![no_main]

#[path = "mesh_common.rs"]
mod mesh_common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| mesh_common::import_bytes(data, "serialized"));
