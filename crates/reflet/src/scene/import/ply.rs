//! Stanford PLY, ASCII and binary (either byte order): the `vertex` element's `x y z`, optional
//! `nx ny nz` and `u v` (or `s t`, `texture_u texture_v`), and the `face` element's `vertex_indices`
//! (or `vertex_index`) lists, polygons triangulated as fans. Other elements and properties are read
//! past and ignored.
//!
//! reflet reads PLY itself rather than through a crate: it needs only two elements, and it wants
//! every error to say where the file went wrong (the header line, the body line of an ASCII file, the
//! byte offset of a binary one, the element and its index), a truncated file included; the `ply-rs`
//! crate also asks for a newer Rust than the project's minimum (1.87 against 1.85).

use super::{ImportError, Imported, ImportedMesh, MAX_FACE_CORNERS, make_mesh, read};
use crate::geometry::MeshData;
use crate::io::Inputs;
use crate::scene::ContentHasher;
use glam::{Affine3A, Vec2, Vec3};
use std::path::Path;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Encoding {
    Ascii,
    LittleEndian,
    BigEndian,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
}

#[derive(Clone, Debug)]
enum Property {
    Scalar(String, Scalar),
    List(String, Scalar, Scalar),
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
}

/// Reads `path`.
pub fn import(path: &Path) -> Result<Imported, ImportError> {
    import_in(path, &Inputs::new(crate::io::folder_of(path)))
}

/// Reads `path` through `inputs`.
pub fn import_in(path: &Path, inputs: &Inputs) -> Result<Imported, ImportError> {
    let mut hash = ContentHasher::default();
    let bytes = read(path, inputs, &mut hash)?;
    let data = parse(&bytes).map_err(|(place, message)| ImportError::new(path, Some(place), message))?;
    let mesh = make_mesh(path, None, data, inputs)?;
    let name = path.file_stem().map_or("ply".into(), |s| s.to_string_lossy().into_owned());
    Ok(Imported {
        meshes: vec![ImportedMesh { name, mesh, transform: Affine3A::IDENTITY, material: None }],
        content_hash: hash.finish(),
        ..Default::default()
    })
}

type Failure = (String, String);

/// Parses a whole PLY file's bytes into mesh data; errors are `(place, message)` (for the fuzz
/// targets, which parse in memory).
pub fn parse(bytes: &[u8]) -> Result<MeshData, Failure> {
    let (encoding, elements, body_start, header_lines) = header(bytes)?;
    check_counts(&elements, encoding, bytes.len() - body_start)?;
    let mut reader = match encoding {
        Encoding::Ascii => Reader::Ascii { text: &bytes[body_start..], pos: 0, line: header_lines + 1 },
        _ => Reader::Binary { bytes, pos: body_start, big_endian: encoding == Encoding::BigEndian },
    };
    let mut data = MeshData::default();
    for e in &elements {
        let find = |names: &[&str]| {
            e.properties.iter().position(|p| matches!(p, Property::Scalar(n, _) if names.contains(&n.as_str())))
        };
        let is_vertex = e.name == "vertex";
        let is_face = e.name == "face";
        let xyz = [find(&["x"]), find(&["y"]), find(&["z"])];
        let nxyz = [find(&["nx"]), find(&["ny"]), find(&["nz"])];
        let uv = [find(&["u", "s", "texture_u", "texture_s"]), find(&["v", "t", "texture_v", "texture_t"])];
        if is_vertex && xyz.iter().any(Option::is_none) {
            return Err(("header".into(), "the vertex element lacks an x, y or z property".into()));
        }
        let list = e
            .properties
            .iter()
            .position(|p| matches!(p, Property::List(n, _, _) if n == "vertex_indices" || n == "vertex_index"));
        if is_face && list.is_none() {
            return Err(("header".into(), "the face element has no vertex_indices list".into()));
        }
        let has_normals = nxyz.iter().all(Option::is_some);
        let has_uvs = uv.iter().all(Option::is_some);
        let mut values = vec![0.0f64; e.properties.len()];
        let mut corners: Vec<i64> = Vec::new();
        // Records of no property are empty: nothing to read, however many the header declares.
        let count = if e.properties.is_empty() { 0 } else { e.count };
        for index in 0..count {
            reader.start_record();
            let what = |reader: &Reader| (reader.place(), format!("in {} {index} of {}", e.name, e.count));
            for (k, p) in e.properties.iter().enumerate() {
                match p {
                    Property::Scalar(_, ty) => {
                        values[k] =
                            reader.value(*ty).map_err(|m| (what(&reader).0, format!("{} {m}", what(&reader).1)))?
                    }
                    Property::List(_, count_ty, item_ty) => {
                        let n = reader
                            .value(*count_ty)
                            .map_err(|m| (what(&reader).0, format!("{} {m}", what(&reader).1)))?;
                        if !(0.0..=MAX_FACE_CORNERS as f64).contains(&n) || n.fract() != 0.0 {
                            let why = if n > MAX_FACE_CORNERS as f64 && n.fract() == 0.0 {
                                format!(
                                    " (reflet reads faces of at most {MAX_FACE_CORNERS} corners: triangulate the mesh first)"
                                )
                            } else {
                                String::new()
                            };
                            return Err((what(&reader).0, format!("{}: a list length of {n}{why}", what(&reader).1)));
                        }
                        let keep = is_face && Some(k) == list;
                        if keep {
                            corners.clear();
                        }
                        for _ in 0..n as usize {
                            let v = reader
                                .value(*item_ty)
                                .map_err(|m| (what(&reader).0, format!("{} {m}", what(&reader).1)))?;
                            if keep {
                                corners.push(v as i64);
                            }
                        }
                    }
                }
            }
            reader.end_record().map_err(|m| (reader.place(), format!("after {} {index}: {m}", e.name)))?;
            if is_vertex {
                let get = |i: Option<usize>| values[i.unwrap_or(0)] as f32;
                let p = Vec3::new(get(xyz[0]), get(xyz[1]), get(xyz[2]));
                if !p.is_finite() {
                    return Err((reader.place(), format!("vertex {index} has a non-finite position {p}")));
                }
                data.positions.push(p);
                if has_normals {
                    data.normals.push(Vec3::new(get(nxyz[0]), get(nxyz[1]), get(nxyz[2])));
                }
                if has_uvs {
                    data.uvs.push(Vec2::new(get(uv[0]), get(uv[1])));
                }
            } else if is_face {
                if corners.len() < 3 {
                    return Err((
                        reader.place(),
                        format!("face {index} has {} vertices; a face needs at least 3", corners.len()),
                    ));
                }
                let n = data.positions.len() as i64;
                if let Some(&bad) = corners.iter().find(|&&c| c < 0 || c >= n) {
                    return Err((
                        reader.place(),
                        format!("face {index} uses vertex {bad}, but there are only {n} vertices"),
                    ));
                }
                for j in 1..corners.len() - 1 {
                    data.indices.push([corners[0] as u32, corners[j] as u32, corners[j + 1] as u32]);
                }
            }
        }
    }
    if data.indices.is_empty() {
        return Err(("body".into(), "the file holds no faces".into()));
    }
    Ok(data)
}

/// Refuses element counts the body cannot hold: every record of an element with properties takes at
/// least one byte per value in binary (the list lengths counted, not their items) and two per value
/// in ASCII (a digit and a separator, the last line's end aside), so a header that declares more
/// records than fit in the `body` bytes after it is refused before anything is read or allocated.
fn check_counts(elements: &[Element], encoding: Encoding, body: usize) -> Result<(), Failure> {
    let mut needed: u128 = 0;
    for e in elements {
        let per_record: u128 = e
            .properties
            .iter()
            .map(|p| match (encoding, p) {
                (Encoding::Ascii, _) => 2,
                (_, Property::Scalar(_, ty)) => ty.size() as u128,
                (_, Property::List(_, count_ty, _)) => count_ty.size() as u128,
            })
            .sum();
        needed += per_record * e.count as u128;
        if needed > body as u128 + 1 {
            return Err((
                "header".into(),
                format!(
                    "element `{}` declares {} records of at least {per_record} bytes each, more than the {body} bytes after the header hold (truncated file?)",
                    e.name, e.count
                ),
            ));
        }
    }
    Ok(())
}

/// Parses the header: the encoding, the elements, where the body starts and how many lines the header
/// took.
fn header(bytes: &[u8]) -> Result<(Encoding, Vec<Element>, usize, usize), Failure> {
    let mut pos = 0;
    let mut line_no = 0;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        let Some(end) = bytes[pos..].iter().position(|&b| b == b'\n') else {
            return Err((
                format!("line {}", line_no + 1),
                "the header has no end_header line (truncated file?)".into(),
            ));
        };
        let line = String::from_utf8_lossy(&bytes[pos..pos + end]).trim_end_matches('\r').to_owned();
        pos += end + 1;
        line_no += 1;
        let at = || format!("line {line_no}");
        let words: Vec<&str> = line.split_whitespace().collect();
        if line_no == 1 {
            if line.trim() != "ply" {
                return Err((at(), "not a PLY file: the first line must be `ply`".into()));
            }
            continue;
        }
        match words.as_slice() {
            ["format", f, _version] => {
                encoding = Some(match *f {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::LittleEndian,
                    "binary_big_endian" => Encoding::BigEndian,
                    _ => return Err((at(), format!("unknown format `{f}`"))),
                })
            }
            ["comment", ..] | ["obj_info", ..] | [] => {}
            ["element", name, count] => {
                let count = count.parse::<usize>().map_err(|_| (at(), format!("`{count}` is not an element count")))?;
                elements.push(Element { name: (*name).to_owned(), count, properties: Vec::new() });
            }
            ["property", "list", count_ty, item_ty, name] => {
                let e = elements.last_mut().ok_or_else(|| (at(), "a property before any element".to_owned()))?;
                let (Some(c), Some(i)) = (Scalar::parse(count_ty), Scalar::parse(item_ty)) else {
                    return Err((at(), format!("unknown list types `{count_ty} {item_ty}`")));
                };
                if !c.is_integer() {
                    return Err((at(), "a list's length type must be an integer".into()));
                }
                e.properties.push(Property::List((*name).to_owned(), c, i));
            }
            ["property", ty, name] => {
                let e = elements.last_mut().ok_or_else(|| (at(), "a property before any element".to_owned()))?;
                let ty = Scalar::parse(ty).ok_or_else(|| (at(), format!("unknown property type `{ty}`")))?;
                e.properties.push(Property::Scalar((*name).to_owned(), ty));
            }
            ["end_header"] => break,
            _ => return Err((at(), format!("cannot read the header line `{line}`"))),
        }
    }
    let encoding = encoding.ok_or_else(|| ("header".to_owned(), "the header has no format line".to_owned()))?;
    Ok((encoding, elements, pos, line_no))
}

enum Reader<'a> {
    Ascii { text: &'a [u8], pos: usize, line: usize },
    Binary { bytes: &'a [u8], pos: usize, big_endian: bool },
}

impl Reader<'_> {
    fn place(&self) -> String {
        match self {
            Reader::Ascii { line, .. } => format!("line {line}"),
            Reader::Binary { pos, .. } => format!("byte {pos}"),
        }
    }

    /// ASCII records are lines: move to the next non-empty one.
    fn start_record(&mut self) {
        if let Reader::Ascii { text, pos, line } = self {
            while *pos < text.len() && text[*pos].is_ascii_whitespace() {
                if text[*pos] == b'\n' {
                    *line += 1;
                }
                *pos += 1;
            }
        }
    }

    /// ASCII: the rest of the line must be blank.
    fn end_record(&mut self) -> Result<(), String> {
        if let Reader::Ascii { text, pos, .. } = self {
            while *pos < text.len() && text[*pos] != b'\n' {
                if !text[*pos].is_ascii_whitespace() {
                    return Err("more values on the line than the header declares".into());
                }
                *pos += 1;
            }
        }
        Ok(())
    }

    fn value(&mut self, ty: Scalar) -> Result<f64, String> {
        match self {
            Reader::Ascii { text, pos, .. } => {
                while *pos < text.len() && (text[*pos] == b' ' || text[*pos] == b'\t' || text[*pos] == b'\r') {
                    *pos += 1;
                }
                let start = *pos;
                while *pos < text.len() && !text[*pos].is_ascii_whitespace() {
                    *pos += 1;
                }
                if start == *pos {
                    return Err(if *pos >= text.len() {
                        "the file ends early (truncated?)".into()
                    } else {
                        "the line has fewer values than the header declares".into()
                    });
                }
                let word = String::from_utf8_lossy(&text[start..*pos]);
                let v = word.parse::<f64>().map_err(|_| format!("`{word}` is not a number"))?;
                if ty.is_integer() && v.fract() != 0.0 {
                    return Err(format!("`{word}` is not an integer"));
                }
                Ok(v)
            }
            Reader::Binary { bytes, pos, big_endian } => {
                let n = ty.size();
                if *pos + n > bytes.len() {
                    return Err(format!("the file ends at byte {} (truncated?)", bytes.len()));
                }
                let mut b = [0u8; 8];
                b[..n].copy_from_slice(&bytes[*pos..*pos + n]);
                if *big_endian {
                    b[..n].reverse();
                }
                *pos += n;
                Ok(match ty {
                    Scalar::I8 => f64::from(b[0] as i8),
                    Scalar::U8 => f64::from(b[0]),
                    Scalar::I16 => f64::from(i16::from_le_bytes([b[0], b[1]])),
                    Scalar::U16 => f64::from(u16::from_le_bytes([b[0], b[1]])),
                    Scalar::I32 => f64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])),
                    Scalar::U32 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
                    Scalar::F32 => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
                    Scalar::F64 => f64::from_le_bytes(b),
                })
            }
        }
    }
}

/// Writes PLY files, for tests and tools: ASCII or binary little-endian, with normals when present.
pub fn write(data: &MeshData, binary: bool) -> Vec<u8> {
    let normals = !data.normals.is_empty();
    let mut out = format!(
        "ply\nformat {} 1.0\ncomment written by reflet\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\n",
        if binary { "binary_little_endian" } else { "ascii" },
        data.positions.len()
    );
    if normals {
        out += "property float nx\nproperty float ny\nproperty float nz\n";
    }
    out += &format!("element face {}\nproperty list uchar int vertex_indices\nend_header\n", data.indices.len());
    let mut bytes = out.into_bytes();
    for (i, p) in data.positions.iter().enumerate() {
        let mut v = vec![p.x, p.y, p.z];
        if normals {
            v.extend(data.normals[i].to_array());
        }
        if binary {
            v.iter().for_each(|x| bytes.extend(x.to_le_bytes()));
        } else {
            let line: Vec<String> = v.iter().map(|x| x.to_string()).collect();
            bytes.extend(format!("{}\n", line.join(" ")).into_bytes());
        }
    }
    for t in &data.indices {
        if binary {
            bytes.push(3);
            t.iter().for_each(|&i| bytes.extend((i as i32).to_le_bytes()));
        } else {
            bytes.extend(format!("3 {} {} {}\n", t[0], t[1], t[2]).into_bytes());
        }
    }
    bytes
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::mesh::generate;

    #[test]
    fn ascii_and_binary_round_trip() {
        for data in [generate::icosphere(2), generate::cube(), generate::grid(4)] {
            for binary in [false, true] {
                let back = parse(&write(&data, binary)).unwrap();
                assert_eq!(back.indices, data.indices);
                assert_eq!(back.positions.len(), data.positions.len());
                for (a, b) in back.positions.iter().zip(&data.positions) {
                    assert!((*a - *b).length() < 1e-6);
                }
                assert_eq!(back.normals.len(), data.normals.len());
            }
        }
    }

    #[test]
    fn big_endian_quads_and_extra_elements() {
        // A big-endian square as one quad (two triangles), with an extra element to skip.
        let mut b = b"ply\nformat binary_big_endian 1.0\nelement vertex 4\nproperty double x\nproperty double y\nproperty double z\nproperty uchar red\nelement face 1\nproperty list uchar uint vertex_indices\nelement edge 1\nproperty int a\nproperty int b\nend_header\n".to_vec();
        for (x, y) in [(0.0f64, 0.0f64), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
            for v in [x, y, 0.0] {
                b.extend(v.to_be_bytes());
            }
            b.push(255);
        }
        b.push(4);
        for i in 0u32..4 {
            b.extend(i.to_be_bytes());
        }
        b.extend(0i32.to_be_bytes());
        b.extend(1i32.to_be_bytes());
        let m = parse(&b).unwrap();
        assert_eq!(m.indices, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(m.positions[2], Vec3::new(1.0, 1.0, 0.0));
    }

    #[test]
    fn bad_files_say_where() {
        let cube = generate::cube();
        // Truncated binary: cut inside the faces.
        let full = write(&cube, true);
        let e = parse(&full[..full.len() - 7]).unwrap_err();
        assert!(e.0.starts_with("byte ") && e.1.contains("face 11 of 12") && e.1.contains("truncated"), "{e:?}");
        // Cut inside the header.
        let e = parse(&full[..30]).unwrap_err();
        assert!(e.1.contains("end_header"), "{e:?}");
        // Out-of-range index in ASCII, on the right line (header of 10 lines, 8 vertices, face 2).
        let mut bad = cube.clone();
        bad.indices[2][1] = 99;
        let e = parse(&write(&bad, false)).unwrap_err();
        assert_eq!(e.0, "line 21");
        assert!(e.1.contains("face 2 uses vertex 99"), "{e:?}");
        // NaN vertex.
        let mut bad = cube.clone();
        bad.positions[5].x = f32::NAN;
        let e = parse(&write(&bad, true)).unwrap_err();
        assert!(e.1.contains("vertex 5 has a non-finite position"), "{e:?}");
        // Not a PLY at all; a word that is no number.
        assert!(parse(b"solid cube\n").unwrap_err().1.contains("not a PLY"));
        let text = String::from_utf8(write(&cube, false)).unwrap().replacen("-1 -1 -1", "-1 x -1", 1);
        let e = parse(text.as_bytes()).unwrap_err();
        assert!(e.1.contains("`x` is not a number") && e.1.contains("vertex 0"), "{e:?}");
    }

    #[test]
    fn import_names_the_file() {
        let dir = std::env::temp_dir().join(format!("reflet-ply-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("cut.ply");
        let full = write(&generate::icosphere(1), true);
        std::fs::write(&path, &full[..full.len() / 2]).unwrap();
        let e = import(&path).unwrap_err();
        assert!(e.to_string().starts_with(&path.display().to_string()) && e.to_string().contains("truncated"), "{e}");
        std::fs::write(&path, &full).unwrap();
        assert_eq!(import(&path).unwrap().meshes[0].mesh.triangle_count(), 80);
    }

    /// A header that declares more records than its file can hold is refused at once; records of no
    /// property are not looped over, however many.
    #[test]
    fn counts_are_bounded_by_the_file_size() {
        let tetra = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n";
        let mut body = Vec::new();
        for v in [[0f32, 0., 0.], [1., 0., 0.], [0., 1., 0.]] {
            v.iter().for_each(|x| body.extend(x.to_le_bytes()));
        }
        body.push(3);
        [0i32, 1, 2].iter().for_each(|i| body.extend(i.to_le_bytes()));
        let file = |extra: &str| [format!("{tetra}{extra}end_header\n").into_bytes(), body.clone()].concat();
        let start = std::time::Instant::now();
        let m = parse(&file("element junk 4611686018427387904\n")).unwrap();
        assert_eq!(m.indices.len(), 1);
        assert!(start.elapsed().as_secs_f64() < 1.0);
        let e = parse(&file("element junk 4611686018427387904\nproperty uchar a\n")).unwrap_err();
        assert_eq!(e.0, "header");
        assert!(e.1.contains("element `junk` declares 4611686018427387904 records of at least 1 bytes"), "{e:?}");
        // The vertex count itself, beyond the body.
        let e = parse(
            &[tetra.replace("vertex 3", "vertex 3000000").into_bytes(), b"end_header\n".to_vec(), body.clone()]
                .concat(),
        )
        .unwrap_err();
        assert!(e.1.contains("element `vertex` declares 3000000 records of at least 12 bytes"), "{e:?}");
        // A face of more corners than reflet triangulates.
        let text = format!(
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n{} 0 1 2\n",
            MAX_FACE_CORNERS + 1
        );
        let e = parse(text.as_bytes()).unwrap_err();
        assert!(e.1.contains("triangulate the mesh first"), "{e:?}");
    }
}
