//! Checkpoints: a film's sums saved to disk, so that a render can stop and later resume exactly where
//! it was.
//!
//! The format (version 2), every number little-endian:
//!
//! | offset | bytes | what |
//! | --- | --- | --- |
//! | 0 | 8 | magic `REFLETCK` |
//! | 8 | 4 | format version, `u32` (2) |
//! | 12 | 4 | width, `u32` |
//! | 16 | 4 | height, `u32` |
//! | 20 | 4 | samples per pixel held, `u32` |
//! | 24 | 4 | samples per pixel of the whole render, `u32` |
//! | 28 | 8 | seed, `u64` |
//! | 36 | 8 | scene hash, `u64` ([`crate::scene::content_hash`], its encoding's version 2) |
//! | 44 | 8 | NaN/infinite samples dropped so far, `u64` |
//! | 52 | 8 | first pixel where one was dropped, `u32` x then y; `u32::MAX` twice for none |
//! | 60 | 24·w·h | per-pixel sums, row-major, r g b as `f64` |
//! | end − 4 | 4 | CRC-32 (IEEE 802.3) of every byte before it, `u32` |
//!
//! Files are written with [`crate::film::write_atomically`] (temporary file, `fsync`, rename, `fsync` of
//! the folder), so a checkpoint on disk is always a whole one, the previous or the new. Reading checks,
//! in this order, the magic, the version, the length, the checksum, and then that the content is
//! consistent (samples held ≤ total, on a pass boundary, finite sums); [`Checkpoint::check_scene`]
//! compares it with the render being resumed.

use crate::film::{Film, write_atomically};
use crate::render::pass_size;
use crate::scene::Scene;
use crate::scene::build::{MAX_PIXELS, MAX_SIDE, MAX_SPP};
use crate::settings::RenderSettings;
use std::fs::File;
use std::io::{self, BufReader, Read, Write};
use std::path::{Path, PathBuf};

/// The first eight bytes of every checkpoint.
pub const MAGIC: [u8; 8] = *b"REFLETCK";
/// The format version this code writes and reads. Version 1 had the same layout, with the scene hash
/// of an earlier encoding.
pub const VERSION: u32 = 2;
/// Bytes before the sums.
pub const HEADER_LEN: u64 = 60;
/// Bytes after the sums (the CRC-32).
pub const TRAILER_LEN: u64 = 4;

/// What a checkpoint says about the render it belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Header {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Samples per pixel in the saved film.
    pub samples: u32,
    /// Samples per pixel of the whole render.
    pub spp: u32,
    /// The render's seed.
    pub seed: u64,
    /// [`Scene::content_hash`] of the scene rendered.
    pub scene_hash: u64,
    /// NaN or infinite samples dropped before the checkpoint.
    pub invalid_samples: u64,
    /// The first pixel where one was dropped.
    pub first_invalid_pixel: Option<(u32, u32)>,
}

impl Header {
    /// The header of a checkpoint of `film`, a render of `scene` with `settings`.
    pub fn new(
        scene: &Scene,
        settings: &RenderSettings,
        film: &Film,
        invalid_samples: u64,
        first_invalid_pixel: Option<(u32, u32)>,
    ) -> Self {
        Header {
            width: film.width(),
            height: film.height(),
            samples: film.samples_per_pixel(),
            spp: settings.spp,
            seed: settings.seed,
            scene_hash: scene.content_hash,
            invalid_samples,
            first_invalid_pixel,
        }
    }

    fn to_bytes(self) -> [u8; HEADER_LEN as usize] {
        let mut b = [0u8; HEADER_LEN as usize];
        b[0..8].copy_from_slice(&MAGIC);
        b[8..12].copy_from_slice(&VERSION.to_le_bytes());
        b[12..16].copy_from_slice(&self.width.to_le_bytes());
        b[16..20].copy_from_slice(&self.height.to_le_bytes());
        b[20..24].copy_from_slice(&self.samples.to_le_bytes());
        b[24..28].copy_from_slice(&self.spp.to_le_bytes());
        b[28..36].copy_from_slice(&self.seed.to_le_bytes());
        b[36..44].copy_from_slice(&self.scene_hash.to_le_bytes());
        b[44..52].copy_from_slice(&self.invalid_samples.to_le_bytes());
        let (x, y) = self.first_invalid_pixel.unwrap_or((u32::MAX, u32::MAX));
        b[52..56].copy_from_slice(&x.to_le_bytes());
        b[56..60].copy_from_slice(&y.to_le_bytes());
        b
    }

    fn from_bytes(b: &[u8; HEADER_LEN as usize]) -> Self {
        let u32_at = |i: usize| u32::from_le_bytes(b[i..i + 4].try_into().unwrap());
        let u64_at = |i: usize| u64::from_le_bytes(b[i..i + 8].try_into().unwrap());
        let (x, y) = (u32_at(52), u32_at(56));
        Header {
            width: u32_at(12),
            height: u32_at(16),
            samples: u32_at(20),
            spp: u32_at(24),
            seed: u64_at(28),
            scene_hash: u64_at(36),
            invalid_samples: u64_at(44),
            first_invalid_pixel: (x != u32::MAX || y != u32::MAX).then_some((x, y)),
        }
    }

    /// The length of the whole file this header announces.
    pub fn file_len(&self) -> u64 {
        HEADER_LEN + 24 * u64::from(self.width) * u64::from(self.height) + TRAILER_LEN
    }
}

/// A checkpoint read back: its header and the film it holds.
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    /// What the checkpoint says about its render.
    pub header: Header,
    /// The saved film.
    pub film: Film,
}

/// A checkpoint that cannot be written, read, or used, ready to print on one line.
#[derive(Debug, thiserror::Error)]
#[error("{}: {message}{}", path.display(), help.as_ref().map(|h| format!(" (help: {h})")).unwrap_or_default())]
pub struct CheckpointError {
    /// The checkpoint file.
    pub path: PathBuf,
    /// What is wrong.
    pub message: String,
    /// What to do.
    pub help: Option<String>,
}

impl CheckpointError {
    fn new(path: &Path, message: impl Into<String>, help: impl Into<String>) -> Self {
        CheckpointError { path: path.to_owned(), message: message.into(), help: Some(help.into()) }
    }
}

/// Saves `film` with `header` to `path`, atomically.
pub fn write(path: &Path, header: &Header, film: &Film) -> Result<(), CheckpointError> {
    assert_eq!((header.width, header.height, header.samples), (film.width(), film.height(), film.samples_per_pixel()));
    write_atomically(path, |out| {
        let mut crc = crc32fast::Hasher::new();
        let head = header.to_bytes();
        crc.update(&head);
        out.write_all(&head)?;
        let mut chunk = Vec::with_capacity(24 * 4096);
        for pixels in film.sums().chunks(4096) {
            chunk.clear();
            chunk.extend(pixels.iter().flatten().flat_map(|v| v.to_le_bytes()));
            crc.update(&chunk);
            out.write_all(&chunk)?;
        }
        out.write_all(&crc.finalize().to_le_bytes())
    })
    .map_err(|e| {
        CheckpointError::new(path, format!("could not write the checkpoint: {e}"), "check the folder and free space")
    })
}

/// Reads only the header of the checkpoint at `path`, checking its magic, version and length (not
/// its checksum: [`read`] does).
pub fn read_header(path: &Path) -> Result<Header, CheckpointError> {
    let (header, _) = open(path)?;
    Ok(header)
}

/// Opens the checkpoint through [`crate::io::open_regular`]: a FIFO or a device (`/dev/zero`) is
/// refused rather than read forever, and no more than the file's size is read.
fn open(path: &Path) -> Result<(Header, BufReader<std::io::Take<File>>), CheckpointError> {
    let (file, len, _) = crate::io::open_regular(path, true).map_err(|e| {
        let why = match &e {
            crate::io::InputError::NotRegular { kind, .. } => format!("it is {kind}, not a regular file"),
            crate::io::InputError::NotFound { .. } => "the file does not exist".to_owned(),
            other => other.to_string(),
        };
        CheckpointError::new(
            path,
            format!("cannot read the checkpoint: {why}"),
            "give the file that `--checkpoint` wrote",
        )
    })?;
    read_header_from(path, len, BufReader::with_capacity(1 << 20, file.take(len)))
}

/// Reads the header from `reader`, which holds a file of `len` bytes; `path` names it in errors.
fn read_header_from<R: Read>(path: &Path, len: u64, mut reader: R) -> Result<(Header, R), CheckpointError> {
    let mut head = [0u8; HEADER_LEN as usize];
    let got = read_up_to(&mut reader, &mut head).map_err(|e| io_error(path, e))?;
    if got < 8 || head[0..8] != MAGIC {
        return Err(CheckpointError::new(
            path,
            "this is not a reflet checkpoint (it does not start with REFLETCK)",
            "give the file that `--checkpoint` wrote",
        ));
    }
    if got < 12 {
        return Err(truncated(path, got as u64, None));
    }
    let version = u32::from_le_bytes(head[8..12].try_into().unwrap());
    if version != VERSION {
        return Err(CheckpointError::new(
            path,
            format!("the checkpoint is in format version {version}; this reflet reads version {VERSION} only"),
            "resume it with the reflet that wrote it, or render again",
        ));
    }
    if got < HEADER_LEN as usize {
        return Err(truncated(path, got as u64, None));
    }
    let header = Header::from_bytes(&head);
    let (w, h) = (header.width, header.height);
    if w == 0 || h == 0 || w > MAX_SIDE || h > MAX_SIDE || u64::from(w) * u64::from(h) > MAX_PIXELS {
        return Err(corrupt(path, format!("its image size {w}×{h} is impossible")));
    }
    let expected = header.file_len();
    if len < expected {
        return Err(truncated(path, len, Some(expected)));
    }
    if len > expected {
        return Err(corrupt(path, format!("it has {} bytes after its end", len - expected)));
    }
    Ok((header, reader))
}

/// Reads and checks the checkpoint at `path`.
pub fn read(path: &Path) -> Result<Checkpoint, CheckpointError> {
    let (header, reader) = open(path)?;
    read_body(path, header, reader)
}

/// Reads and checks a checkpoint from its bytes; `name` names it in errors.
pub fn read_bytes(name: &Path, bytes: &[u8]) -> Result<Checkpoint, CheckpointError> {
    let (header, reader) = read_header_from(name, bytes.len() as u64, bytes)?;
    read_body(name, header, reader)
}

fn read_body(path: &Path, header: Header, mut reader: impl Read) -> Result<Checkpoint, CheckpointError> {
    let mut crc = crc32fast::Hasher::new();
    crc.update(&header.to_bytes());
    let pixels = header.width as usize * header.height as usize;
    let mut sums = Vec::with_capacity(pixels);
    let mut chunk = vec![0u8; 24 * 4096];
    while sums.len() < pixels {
        let n = (pixels - sums.len()).min(4096);
        let bytes = &mut chunk[..24 * n];
        reader.read_exact(bytes).map_err(|e| io_error(path, e))?;
        crc.update(bytes);
        sums.extend(bytes.chunks_exact(24).map(|p| {
            let f = |i: usize| f64::from_le_bytes(p[8 * i..8 * i + 8].try_into().unwrap());
            [f(0), f(1), f(2)]
        }));
    }
    let mut stored = [0u8; 4];
    reader.read_exact(&mut stored).map_err(|e| io_error(path, e))?;
    if u32::from_le_bytes(stored) != crc.finalize() {
        return Err(corrupt(path, "its checksum does not match its content".into()));
    }
    let Header { samples, spp, .. } = header;
    if spp == 0 || spp > MAX_SPP || samples > spp {
        return Err(corrupt(path, format!("it holds {samples} of {spp} samples per pixel")));
    }
    if samples % pass_size(spp) != 0 && samples != spp {
        return Err(corrupt(path, format!("{samples} samples per pixel is not a whole number of passes")));
    }
    if let Some(i) = sums.iter().position(|s| !s.iter().all(|v| v.is_finite())) {
        let w = header.width as usize;
        return Err(corrupt(path, format!("pixel ({}, {}) holds a value that is not finite", i % w, i / w)));
    }
    Ok(Checkpoint { film: Film::from_sums(header.width, header.height, sums, samples), header })
}

impl Checkpoint {
    /// Refuses to resume rendering `scene` with `settings` from this checkpoint unless it is the same
    /// render: the same size, sample count, seed and scene hash.
    pub fn check_scene(&self, path: &Path, scene: &Scene, settings: &RenderSettings) -> Result<(), CheckpointError> {
        let h = &self.header;
        let s = settings;
        if (h.width, h.height) != (s.width, s.height) {
            return Err(CheckpointError::new(
                path,
                format!(
                    "the checkpoint is of a {}×{} image; this render is {}×{}",
                    h.width, h.height, s.width, s.height
                ),
                "resume without --width and --height: the checkpoint's size is taken",
            ));
        }
        if h.spp != s.spp {
            return Err(CheckpointError::new(
                path,
                format!("the checkpoint is of a {}-spp render; this render asks for {} spp", h.spp, s.spp),
                "resume without --spp (the pixels' sample strata depend on the total, so it cannot change)",
            ));
        }
        if h.seed != s.seed {
            return Err(CheckpointError::new(
                path,
                format!("the checkpoint was rendered with seed {}; this render has seed {}", h.seed, s.seed),
                "resume without --seed: the checkpoint's seed is taken",
            ));
        }
        if h.scene_hash != scene.content_hash {
            return Err(CheckpointError::new(
                path,
                format!(
                    "the checkpoint was made for another scene (scene hash {:016x}; this scene's is {:016x})",
                    h.scene_hash, scene.content_hash
                ),
                "resume with the scene file it was made from, unchanged but for [info] and render.display",
            ));
        }
        Ok(())
    }
}

fn read_up_to(reader: &mut impl Read, buf: &mut [u8]) -> io::Result<usize> {
    let mut got = 0;
    while got < buf.len() {
        match reader.read(&mut buf[got..]) {
            Ok(0) => break,
            Ok(n) => got += n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(got)
}

fn io_error(path: &Path, e: io::Error) -> CheckpointError {
    if e.kind() == io::ErrorKind::UnexpectedEof {
        return truncated(path, 0, None);
    }
    CheckpointError::new(path, format!("cannot read the checkpoint: {e}"), "check the file's permissions")
}

fn truncated(path: &Path, len: u64, expected: Option<u64>) -> CheckpointError {
    let message = match expected {
        Some(expected) => format!("the checkpoint is truncated ({len} of {expected} bytes)"),
        None => "the checkpoint is truncated".to_owned(),
    };
    CheckpointError::new(path, message, "it was not written by a finished `--checkpoint` save; render again")
}

fn corrupt(path: &Path, why: String) -> CheckpointError {
    CheckpointError::new(path, format!("the checkpoint is corrupt: {why}"), "render again without --resume")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Overrides, SceneFormat, load_str};

    const SCENE: &str =
        "[render]\nwidth = 5\nheight = 3\nspp = 16\n[camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, 1]\n";

    fn temp(name: &str) -> PathBuf {
        std::env::temp_dir().join(format!("reflet-checkpoint-{name}-{}", std::process::id()))
    }

    fn saved(name: &str) -> (PathBuf, (Scene, RenderSettings), Film) {
        let (scene, settings) = load_str("t.toml", SCENE, SceneFormat::Toml, &Overrides::default()).unwrap();
        let mut film = Film::new(5, 3);
        let sums: Vec<[f64; 3]> = (0..15).map(|i| [i as f64 * 0.25, -1.5, 1e300]).collect();
        film.add_pass(&sums, 2);
        let path = temp(name);
        write(&path, &Header::new(&scene, &settings, &film, 3, Some((4, 2))), &film).unwrap();
        (path, (scene, settings), film)
    }

    #[test]
    fn round_trip_is_exact() {
        let (path, (scene, settings), film) = saved("round-trip");
        assert_eq!(std::fs::metadata(&path).unwrap().len(), HEADER_LEN + 24 * 15 + TRAILER_LEN);
        let back = read(&path).unwrap();
        assert_eq!(back.film, film);
        assert_eq!(back.header, Header::new(&scene, &settings, &film, 3, Some((4, 2))));
        back.check_scene(&path, &scene, &settings).unwrap();
        std::fs::remove_file(&path).unwrap();
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig { cases: 64, ..Default::default() })]

        /// Any film of whole passes, with any header values, reads back exactly.
        #[test]
        fn any_film_round_trips(
            w in 1u32..9, h in 1u32..9, spp in 1u32..200, passes in 0u32..40, seed in 0u64..,
            hash in 0u64.., invalid in 0u64.., first in proptest::option::of((0u32..9, 0u32..9)),
            values in proptest::collection::vec(-1e300f64..1e300, 192),
        ) {
            let samples = (passes * pass_size(spp)).min(spp);
            let sums: Vec<[f64; 3]> = (0..(w * h) as usize).map(|i| [values[3 * i], values[3 * i + 1], values[3 * i + 2]]).collect();
            let film = Film::from_sums(w, h, sums, samples);
            let header = Header { width: w, height: h, samples, spp, seed, scene_hash: hash, invalid_samples: invalid, first_invalid_pixel: first };
            let path = temp(&format!("prop-{w}-{h}-{spp}-{passes}"));
            write(&path, &header, &film).unwrap();
            let back = read(&path).unwrap();
            std::fs::remove_file(&path).unwrap();
            proptest::prop_assert_eq!(back, Checkpoint { header, film });
        }
    }

    #[test]
    fn every_spoilt_byte_and_every_truncation_is_refused() {
        let (path, _, _) = saved("spoilt");
        let good = std::fs::read(&path).unwrap();
        for i in 0..good.len() {
            let mut bad = good.clone();
            bad[i] ^= 0x10;
            std::fs::write(&path, &bad).unwrap();
            assert!(read(&path).is_err(), "a flipped bit at byte {i} went unnoticed");
        }
        for len in 0..good.len() {
            std::fs::write(&path, &good[..len]).unwrap();
            let e = read(&path).unwrap_err().to_string();
            assert!(e.contains("truncated") || e.contains("not a reflet checkpoint"), "{len}: {e}");
        }
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn another_scene_seed_or_count_is_refused() {
        let (path, _, _) = saved("mismatch");
        let back = read(&path).unwrap();
        for (overrides, expect) in [
            (Overrides { seed: Some(1), ..Default::default() }, "seed"),
            (Overrides { spp: Some(32), ..Default::default() }, "spp"),
            (Overrides { width: Some(6), ..Default::default() }, "5×3 image"),
        ] {
            let (other, settings) = load_str("t.toml", SCENE, SceneFormat::Toml, &overrides).unwrap();
            let e = back.check_scene(&path, &other, &settings).unwrap_err().to_string();
            assert!(e.contains(expect), "{e}");
        }
        let moved = SCENE.replace("look_at = [0, 0, 1]", "look_at = [0, 0, 2]");
        let (other, settings) = load_str("t.toml", &moved, SceneFormat::Toml, &Overrides::default()).unwrap();
        assert!(back.check_scene(&path, &other, &settings).unwrap_err().to_string().contains("another scene"));
        // Comments, a written-out default, the display and the metadata do not change the scene.
        let same = format!(
            "# a comment\n[info]\ntitle = \"x\"\n{}\nfov_y = 60\n",
            SCENE.replace("spp = 16", "spp = 16\ndisplay = \"linear\"")
        );
        let (same, settings) = load_str("t.toml", &same, SceneFormat::Toml, &Overrides::default()).unwrap();
        back.check_scene(&path, &same, &settings).unwrap();
        std::fs::remove_file(&path).unwrap();
    }
}
