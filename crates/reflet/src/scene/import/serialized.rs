//! Mitsuba's `.serialized` meshes, format versions 3 and 4 (what Mitsuba 0.5–3 write).
//!
//! A file is a sequence of shapes followed by a dictionary: each shape is the 16-bit magic `0x041C`, the
//! 16-bit version, then one zlib stream holding a 32-bit flag word (`0x1` vertex normals, `0x2` texture
//! coordinates, `0x8` vertex colours, `0x1000` single, `0x2000` double precision), in version 4 the
//! shape's name (UTF-8, NUL-terminated), the vertex and triangle counts (64 bits each), then the
//! positions, normals, texture coordinates and colours as arrays of 3, 3, 2 and 3 numbers per vertex,
//! and the triangles as three 32-bit indices each. The dictionary is the byte offset of every shape
//! (32 bits in version 3, 64 in version 4) and the shape count (32 bits). Everything is little-endian
//! (Mitsuba 3's `src/shapes/serialized.cpp`, which documents the layout).
//!
//! Every error names the shape and the byte where the file goes wrong. Decompression is bounded twice:
//! a stream may not promise more bytes than its compressed size can hold (deflate's largest ratio is
//! 1032:1), and it is inflated exactly to the size its header promises, so neither a forged count nor a
//! decompression bomb allocates more than the file could hold.

use super::{ImportError, Imported, ImportedMesh, make_mesh, read};
use crate::geometry::MeshData;
use crate::io::Inputs;
use crate::scene::ContentHasher;
use glam::{Affine3A, Vec2, Vec3};
use miniz_oxide::inflate::{TINFLStatus, decompress_to_vec_zlib_with_limit};
use std::path::Path;

/// The magic number at the start of every shape.
const MAGIC: u16 = 0x041C;
/// The most output one byte of a deflate stream can produce (RFC 1951: a 258-byte match per 2 bits).
const DEFLATE_MAX_RATIO: usize = 1032;
/// Bytes inflated first, to read a shape's header.
const HEADER_PREFIX: usize = 1024;

const HAS_NORMALS: u32 = 0x0001;
const HAS_TEXCOORDS: u32 = 0x0002;
const HAS_COLORS: u32 = 0x0008;
const DOUBLE_PRECISION: u32 = 0x2000;

/// Reads every shape of `path`, in file order (a scene's `shape_index` picks one).
pub fn import(path: &Path) -> Result<Imported, ImportError> {
    import_in(path, &Inputs::new(crate::io::folder_of(path)))
}

/// As [`import`], the file read through `inputs`.
pub fn import_in(path: &Path, inputs: &Inputs) -> Result<Imported, ImportError> {
    let mut hash = ContentHasher::default();
    let bytes = read(path, inputs, &mut hash)?;
    let shapes = parse(&bytes).map_err(|(place, message)| ImportError::new(path, Some(place), message))?;
    let mut meshes = Vec::with_capacity(shapes.len());
    for (i, (name, data)) in shapes.into_iter().enumerate() {
        let mesh = make_mesh(path, Some(format!("shape {i}")), data, inputs)?;
        let name = if name.is_empty() { format!("shape {i}") } else { name };
        meshes.push(ImportedMesh { name, mesh, transform: Affine3A::IDENTITY, material: None });
    }
    Ok(Imported { meshes, content_hash: hash.finish(), ..Default::default() })
}

type Failure = (String, String);

/// The shapes of a whole file, each with its name (empty in version 3); errors are `(place, message)`.
pub fn parse(bytes: &[u8]) -> Result<Vec<(String, MeshData)>, Failure> {
    let at = |offset: usize| format!("byte {offset}");
    if bytes.len() < 4 {
        return Err((at(0), format!("{} bytes are too few for a serialized mesh (truncated?)", bytes.len())));
    }
    let (magic, version) = (u16::from_le_bytes([bytes[0], bytes[1]]), u16::from_le_bytes([bytes[2], bytes[3]]));
    if magic != MAGIC {
        return Err((at(0), format!("not a Mitsuba serialized mesh (magic 0x{magic:04X}, expected 0x041C)")));
    }
    if version != 3 && version != 4 {
        return Err((
            at(2),
            format!(
                "format version {version} is not supported (reflet reads versions 3 and 4, what Mitsuba 0.5 to 3.x write)"
            ),
        ));
    }
    let offsets = dictionary(bytes, version)?;
    let mut shapes = Vec::with_capacity(offsets.len());
    for (i, &start) in offsets.iter().enumerate() {
        let end = offsets.get(i + 1).copied().unwrap_or(bytes.len() - dictionary_len(offsets.len(), version));
        let place = |what: String| (format!("shape {i} (at byte {start})"), what);
        if bytes.get(start..start + 4) != Some(&bytes[..4]) {
            return Err(place("the shape does not start with the file's magic number and version".into()));
        }
        shapes.push(shape(&bytes[start + 4..end], version).map_err(place)?);
    }
    Ok(shapes)
}

fn dictionary_len(count: usize, version: u16) -> usize {
    4 + count * if version == 4 { 8 } else { 4 }
}

/// The byte offset of every shape, from the dictionary at the end of the file.
fn dictionary(bytes: &[u8], version: u16) -> Result<Vec<usize>, Failure> {
    let n = bytes.len();
    let truncated = || (format!("byte {n}"), "the file ends without its shape dictionary (truncated?)".to_owned());
    let count = u32::from_le_bytes(bytes[n.checked_sub(4).ok_or_else(truncated)?..].try_into().unwrap()) as usize;
    let table =
        count.checked_mul(if version == 4 { 8 } else { 4 }).and_then(|t| t.checked_add(4)).filter(|&t| t + 4 <= n);
    let Some(table) = table else {
        return Err((
            format!("byte {}", n - 4),
            format!("the dictionary claims {count} shapes, more than a file of {n} bytes holds (truncated?)"),
        ));
    };
    if count == 0 {
        return Err((format!("byte {}", n - 4), "the file holds no shapes".into()));
    }
    let first = n - table;
    let mut offsets = Vec::with_capacity(count);
    for i in 0..count {
        let offset = if version == 4 {
            let o = first + 8 * i;
            u64::from_le_bytes(bytes[o..o + 8].try_into().unwrap())
        } else {
            let o = first + 4 * i;
            u64::from(u32::from_le_bytes(bytes[o..o + 4].try_into().unwrap()))
        };
        let previous = offsets.last().map_or(0, |&p| p + 4);
        if offset as usize >= first || (offset as usize) < previous || (i == 0 && offset != 0) {
            return Err((
                format!("byte {}", first + i * if version == 4 { 8 } else { 4 }),
                format!(
                    "the dictionary's offset of shape {i}, {offset}, is not after the previous shape and before the dictionary (byte {first}): the file is corrupt or truncated"
                ),
            ));
        }
        offsets.push(offset as usize);
    }
    Ok(offsets)
}

/// Inflates at most `limit` bytes; the output and whether the stream ended within it.
fn inflate(compressed: &[u8], limit: usize) -> Result<(Vec<u8>, bool), String> {
    match decompress_to_vec_zlib_with_limit(compressed, limit) {
        Ok(out) => Ok((out, true)),
        Err(e) if e.status == TINFLStatus::HasMoreOutput => Ok((e.output, false)),
        Err(e) => Err(match e.status {
            TINFLStatus::FailedCannotMakeProgress => {
                format!("its zlib stream ends after {} bytes of output (truncated?)", e.output.len())
            }
            status => format!("its zlib stream is corrupt ({status:?}, after {} bytes of output)", e.output.len()),
        }),
    }
}

/// One shape's compressed stream (after its 4-byte header).
fn shape(compressed: &[u8], version: u16) -> Result<(String, MeshData), String> {
    let (prefix, _) = inflate(compressed, HEADER_PREFIX)?;
    let mut r = Reader { bytes: &prefix, pos: 0 };
    let flags = r.u32()?;
    let name = if version == 4 { r.cstring()? } else { String::new() };
    let vertices = r.u64()?;
    let triangles = r.u64()?;
    let header = r.pos;
    let real = if flags & DOUBLE_PRECISION != 0 { 8 } else { 4 };
    let per_vertex = 3
        + if flags & HAS_NORMALS != 0 { 3 } else { 0 }
        + if flags & HAS_TEXCOORDS != 0 { 2 } else { 0 }
        + if flags & HAS_COLORS != 0 { 3 } else { 0 };
    let promised = (vertices as u128) * per_vertex as u128 * real as u128 + (triangles as u128) * 12 + header as u128;
    let possible = compressed.len() as u128 * DEFLATE_MAX_RATIO as u128 + 64;
    if vertices > u64::from(u32::MAX) || promised > possible {
        return Err(format!(
            "its header promises {vertices} vertices and {triangles} triangles ({promised} bytes), more than its {} compressed bytes can hold: the file is corrupt",
            compressed.len()
        ));
    }
    let promised = promised as usize;
    let (body, ended) = inflate(compressed, promised)?;
    if body.len() < promised {
        return Err(format!(
            "its stream holds {} bytes, but its header promises {promised} ({vertices} vertices, {triangles} triangles): truncated",
            body.len()
        ));
    }
    if !ended {
        return Err(format!("its stream holds more than the {promised} bytes its header promises: corrupt"));
    }
    let mut r = Reader { bytes: &body, pos: header };
    let n = vertices as usize;
    let read_vectors = |dim: usize, r: &mut Reader| -> Result<Vec<f32>, String> {
        (0..n * dim).map(|_| if real == 8 { r.f64().map(|x| x as f32) } else { r.f32() }).collect()
    };
    let p = read_vectors(3, &mut r)?;
    let positions = p.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect();
    let normals = if flags & HAS_NORMALS != 0 {
        read_vectors(3, &mut r)?.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect()
    } else {
        Vec::new()
    };
    let uvs = if flags & HAS_TEXCOORDS != 0 {
        read_vectors(2, &mut r)?.chunks_exact(2).map(|c| Vec2::new(c[0], c[1])).collect()
    } else {
        Vec::new()
    };
    if flags & HAS_COLORS != 0 {
        read_vectors(3, &mut r)?; // vertex colours: reflet has no use for them
    }
    let mut indices = Vec::with_capacity(triangles as usize);
    for _ in 0..triangles {
        indices.push([r.u32()?, r.u32()?, r.u32()?]);
    }
    Ok((name, MeshData { positions, normals, uvs, indices }))
}

/// Little-endian fields of an inflated stream.
struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> Result<[u8; N], String> {
        let b = self
            .bytes
            .get(self.pos..self.pos + N)
            .ok_or_else(|| format!("its stream ends at byte {} inside a field (truncated)", self.bytes.len()))?;
        self.pos += N;
        Ok(b.try_into().unwrap())
    }
    fn u32(&mut self) -> Result<u32, String> {
        self.take().map(u32::from_le_bytes)
    }
    fn u64(&mut self) -> Result<u64, String> {
        self.take().map(u64::from_le_bytes)
    }
    fn f32(&mut self) -> Result<f32, String> {
        self.take().map(f32::from_le_bytes)
    }
    fn f64(&mut self) -> Result<f64, String> {
        self.take().map(f64::from_le_bytes)
    }
    fn cstring(&mut self) -> Result<String, String> {
        let rest = &self.bytes[self.pos.min(self.bytes.len())..];
        let end = rest.iter().position(|&b| b == 0).ok_or("its shape name is not terminated")?;
        self.pos += end + 1;
        Ok(String::from_utf8_lossy(&rest[..end]).into_owned())
    }
}

/// Writes `shapes` as a version 4 (with names) or 3 file: what the tests and the fuzzer's seeds read.
pub fn write(shapes: &[(&str, &MeshData)], version: u16) -> Vec<u8> {
    use miniz_oxide::deflate::compress_to_vec_zlib;
    let mut out = Vec::new();
    let mut offsets = Vec::new();
    for (name, data) in shapes {
        offsets.push(out.len() as u64);
        out.extend_from_slice(&MAGIC.to_le_bytes());
        out.extend_from_slice(&version.to_le_bytes());
        let mut s = Vec::new();
        let flags = 0x1000
            | if data.normals.is_empty() { 0 } else { HAS_NORMALS }
            | if data.uvs.is_empty() { 0 } else { HAS_TEXCOORDS };
        s.extend_from_slice(&flags.to_le_bytes());
        if version == 4 {
            s.extend_from_slice(name.as_bytes());
            s.push(0);
        }
        s.extend_from_slice(&(data.positions.len() as u64).to_le_bytes());
        s.extend_from_slice(&(data.indices.len() as u64).to_le_bytes());
        let floats = data
            .positions
            .iter()
            .flat_map(|p| p.to_array())
            .chain(data.normals.iter().flat_map(|n| n.to_array()))
            .chain(data.uvs.iter().flat_map(|t| t.to_array()));
        for x in floats {
            s.extend_from_slice(&x.to_le_bytes());
        }
        for i in data.indices.iter().flatten() {
            s.extend_from_slice(&i.to_le_bytes());
        }
        out.extend_from_slice(&compress_to_vec_zlib(&s, 6));
    }
    for o in &offsets {
        if version == 4 {
            out.extend_from_slice(&o.to_le_bytes());
        } else {
            out.extend_from_slice(&(*o as u32).to_le_bytes());
        }
    }
    out.extend_from_slice(&(offsets.len() as u32).to_le_bytes());
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad(z: f32, with: bool) -> MeshData {
        MeshData {
            positions: vec![
                Vec3::new(0.0, 0.0, z),
                Vec3::new(1.0, 0.0, z),
                Vec3::new(1.0, 1.0, z),
                Vec3::new(0.0, 1.0, z),
            ],
            normals: if with { vec![Vec3::Z; 4] } else { Vec::new() },
            uvs: if with { vec![Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y] } else { Vec::new() },
            indices: vec![[0, 1, 2], [0, 2, 3]],
        }
    }

    #[test]
    fn both_versions_read_back_every_shape() {
        let (a, b) = (quad(0.0, true), quad(2.0, false));
        for version in [3, 4] {
            let file = write(&[("floor", &a), ("wall", &b)], version);
            let shapes = parse(&file).unwrap();
            assert_eq!(shapes.len(), 2);
            assert_eq!(shapes[0].1, a);
            assert_eq!(shapes[1].1, b);
            let names: Vec<&str> = shapes.iter().map(|s| s.0.as_str()).collect();
            assert_eq!(names, if version == 4 { vec!["floor", "wall"] } else { vec!["", ""] });
        }
    }

    /// Mitsuba 0.6 wrote double precision: positions arrive as f64 and are rounded.
    #[test]
    fn double_precision_is_read() {
        let mut s = Vec::new();
        s.extend_from_slice(&(DOUBLE_PRECISION).to_le_bytes());
        s.extend_from_slice(&3u64.to_le_bytes());
        s.extend_from_slice(&1u64.to_le_bytes());
        for x in [0.0f64, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.25] {
            s.extend_from_slice(&x.to_le_bytes());
        }
        for i in [0u32, 1, 2] {
            s.extend_from_slice(&i.to_le_bytes());
        }
        let mut file = vec![0x1C, 0x04, 3, 0];
        file.extend(miniz_oxide::deflate::compress_to_vec_zlib(&s, 6));
        file.extend_from_slice(&0u32.to_le_bytes());
        file.extend_from_slice(&1u32.to_le_bytes());
        let shapes = parse(&file).unwrap();
        assert_eq!(shapes[0].1.positions[2], Vec3::new(0.0, 1.0, 0.25));
    }

    #[test]
    fn truncated_and_corrupt_files_are_located() {
        let file = write(&[("floor", &quad(0.0, true)), ("wall", &quad(1.0, true))], 4);
        let first_end = {
            let shapes_start = u64::from_le_bytes(file[file.len() - 12..file.len() - 4].try_into().unwrap());
            shapes_start as usize
        };
        // Cut inside the dictionary, inside the second stream, and in the first bytes.
        let cases: Vec<(Vec<u8>, &str)> = vec![
            (file[..file.len() - 3].to_vec(), "dictionary"),
            (file[..2].to_vec(), "too few"),
            (
                {
                    let mut f = file.clone();
                    f[0] = 0;
                    f
                },
                "magic",
            ),
            (
                {
                    let mut f = file.clone();
                    f[2] = 9;
                    f
                },
                "version 9",
            ),
            (
                {
                    // The second shape's stream cut short, the dictionary kept.
                    let mut f = file[..first_end + 20].to_vec();
                    f.extend_from_slice(&file[file.len() - 20..]);
                    f
                },
                "shape 1",
            ),
            (
                {
                    let mut f = file.clone();
                    f[10] ^= 0xFF; // inside the first zlib stream
                    f
                },
                "shape 0",
            ),
        ];
        for (bytes, needle) in cases {
            let (place, message) = parse(&bytes).expect_err(needle);
            assert!(format!("{place}: {message}").contains(needle), "{needle}: {place}: {message}");
        }
    }

    /// A header that promises far more than its compressed bytes can hold is refused before allocating.
    #[test]
    fn forged_counts_are_refused_before_allocating() {
        let mut s = Vec::new();
        s.extend_from_slice(&0x1000u32.to_le_bytes());
        s.extend_from_slice(&(1u64 << 31).to_le_bytes());
        s.extend_from_slice(&(1u64 << 40).to_le_bytes());
        let mut file = vec![0x1C, 0x04, 3, 0];
        file.extend(miniz_oxide::deflate::compress_to_vec_zlib(&s, 6));
        file.extend_from_slice(&0u32.to_le_bytes());
        file.extend_from_slice(&1u32.to_le_bytes());
        let (place, message) = parse(&file).unwrap_err();
        assert!(place.starts_with("shape 0"), "{place}");
        assert!(message.contains("more than its"), "{message}");
    }
}
