//! Wavefront OBJ with its MTL materials, read by `tobj` (polygons triangulated as fans, one index per
//! vertex), each OBJ object becoming one mesh.
//!
//! MTL → reflet (the mapping `docs/meshes.md` documents):
//! * no specular (`Ks` absent or black): `lambert` with `reflectance = Kd`;
//! * otherwise `plastic` (Lambert + normalised Phong): `diffuse = Kd`, `specular = Ks`,
//!   `shininess = Ns`, `specular_form = "normalized"`; where a channel's `Kd + Ks` exceeds 1 both are
//!   scaled down so the material reflects no more than it receives;
//! * `Kd` absent: 0.5 grey; colours are clamped to [0, 1];
//! * `d` (dissolve) below 1 and `Tr` above 0 are ignored with a warning (no transparency yet), as are
//!   texture maps.
//!
//! An MTL file that cannot be found is a warning, not an error: the meshes get the default material.

use super::{ImportError, Imported, ImportedMesh, make_mesh, read};
use crate::geometry::MeshData;
use crate::scene::desc::{MaterialDesc, RgbDesc, SpecularFormDesc};
use glam::{Affine3A, Vec2, Vec3};
use std::io::BufReader;
use std::path::Path;

/// Reads `path` and the MTL files it names.
pub fn import(path: &Path) -> Result<Imported, ImportError> {
    let bytes = read(path)?;
    // Out-of-range face indices are refused here, with their line, before tobj sees them: tobj 4 resolves
    // a relative index past the start with an overflowing multiplication (found by fuzzing).
    if let Some((place, message)) = locate_error(&bytes) {
        return Err(ImportError::new(path, place, message));
    }
    let options = tobj::LoadOptions { triangulate: true, single_index: true, ignore_points: true, ignore_lines: true };
    let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let mut warnings = Vec::new();
    let missing_mtl = std::cell::RefCell::new(Vec::new());
    let result = tobj::load_obj_buf(&mut BufReader::new(bytes.as_slice()), &options, |mtl| {
        let full = dir.join(mtl);
        match std::fs::read(&full) {
            Ok(b) => tobj::load_mtl_buf(&mut BufReader::new(b.as_slice())),
            Err(_) => {
                missing_mtl.borrow_mut().push(full.display().to_string());
                Err(tobj::LoadError::OpenFileFailed)
            }
        }
    });
    let (models, materials) = match result {
        Ok(r) => r,
        Err(e) => {
            let (place, message) = locate_error(&bytes).unwrap_or((None, format!("cannot parse the OBJ file: {e}")));
            return Err(ImportError::new(path, place, message));
        }
    };
    let materials = match materials {
        Ok(m) => m,
        Err(e) => {
            let missing_mtl = missing_mtl.into_inner();
            if missing_mtl.is_empty() {
                warnings.push(format!(
                    "{}: cannot read its MTL materials ({e}); using the default material",
                    path.display()
                ));
            } else {
                for m in &missing_mtl {
                    warnings.push(format!(
                        "{}: its material file {m} is absent; using the default material",
                        path.display()
                    ));
                }
            }
            Vec::new()
        }
    };
    let mut out = Imported { warnings, ..Default::default() };
    for m in &materials {
        out.materials.push((m.name.clone(), mtl_material(m, path, &mut out.warnings)));
    }
    for model in models {
        let mesh = model.mesh;
        if mesh.indices.is_empty() {
            continue;
        }
        let positions: Vec<Vec3> = mesh.positions.chunks_exact(3).map(|p| Vec3::new(p[0], p[1], p[2])).collect();
        if positions.iter().any(|p| !p.is_finite()) {
            let (place, message) = locate_error(&bytes).unwrap_or((None, "a vertex position is not finite".into()));
            return Err(ImportError::new(path, place, message));
        }
        let normals = mesh.normals.chunks_exact(3).map(|n| Vec3::new(n[0], n[1], n[2])).collect();
        let uvs = mesh.texcoords.chunks_exact(2).map(|t| Vec2::new(t[0], t[1])).collect();
        let indices = mesh.indices.chunks_exact(3).map(|i| [i[0], i[1], i[2]]).collect();
        let data = MeshData { positions, normals, uvs, indices };
        let place = Some(format!("object `{}`", model.name));
        let material = mesh.material_id.filter(|&i| i < out.materials.len());
        out.meshes.push(ImportedMesh {
            name: model.name,
            mesh: make_mesh(path, place, data)?,
            transform: Affine3A::IDENTITY,
            material,
        });
    }
    if out.meshes.is_empty() {
        return Err(ImportError::new(path, None, "the file holds no triangles"));
    }
    Ok(out)
}

/// The MTL → reflet mapping of the module documentation.
pub fn mtl_material(m: &tobj::Material, file: &Path, warnings: &mut Vec<String>) -> MaterialDesc {
    let clamp = |c: [f32; 3]| c.map(|x| if x.is_finite() { x.clamp(0.0, 1.0) } else { 0.0 });
    let kd = clamp(m.diffuse.unwrap_or([0.5; 3]));
    let ks = clamp(m.specular.unwrap_or([0.0; 3]));
    let ignored = |what: &str, warnings: &mut Vec<String>| {
        warnings.push(format!("{}: material `{}`: {what} is ignored", file.display(), m.name));
    };
    if m.dissolve.is_some_and(|d| d < 1.0)
        || m.unknown_param.get("Tr").and_then(|t| t.trim().parse::<f32>().ok()).is_some_and(|t| t > 0.0 && t < 1.0)
    {
        ignored("transparency (d / Tr; reflet has no transparent materials yet)", warnings);
    }
    if m.diffuse_texture.is_some() || m.specular_texture.is_some() || m.normal_texture.is_some() {
        ignored("its texture maps", warnings);
    }
    if ks.iter().all(|&x| x <= 1e-4) {
        return MaterialDesc::Lambert { reflectance: RgbDesc(kd) };
    }
    let mut diffuse = kd;
    let mut specular = ks;
    for c in 0..3 {
        let sum = kd[c] + ks[c];
        if sum > 1.0 {
            diffuse[c] /= sum;
            specular[c] /= sum;
        }
    }
    let shininess = m.shininess.filter(|s| s.is_finite() && *s >= 0.0).unwrap_or(0.0);
    MaterialDesc::Plastic {
        diffuse: RgbDesc(diffuse),
        specular: RgbDesc(specular),
        shininess,
        specular_form: SpecularFormDesc::Normalized,
    }
}

/// Finds the first statement `tobj` would refuse or that holds a non-finite vertex, for a message
/// naming its line: a number that does not parse, a position that is not finite, a face index that
/// refers to no vertex.
fn locate_error(bytes: &[u8]) -> Option<(Option<String>, String)> {
    let text = String::from_utf8_lossy(bytes);
    let (mut nv, mut nt, mut nn) = (0i64, 0i64, 0i64);
    // As in tobj, a line ends at '\n' only; a lone '\r' is white space within it.
    for (k, line) in text.lines().enumerate() {
        let at = Some(format!("line {}", k + 1));
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                nv += 1;
                let coords: Vec<&str> = words.take(3).collect();
                if coords.len() < 3 {
                    return Some((at, "a vertex needs three coordinates".into()));
                }
                for c in coords {
                    match c.parse::<f32>() {
                        Ok(x) if x.is_finite() => {}
                        Ok(_) => return Some((at, format!("vertex {nv} has a non-finite coordinate `{c}`"))),
                        Err(_) => return Some((at, format!("`{c}` is not a number"))),
                    }
                }
            }
            Some("vt") => nt += 1,
            Some("vn") => nn += 1,
            Some("f") => {
                let limits = [(nv, "vertex"), (nt, "texture coordinate"), (nn, "normal")];
                for corner in words {
                    for (s, &(n, what)) in corner.split('/').zip(limits.iter()) {
                        if s.is_empty() {
                            continue;
                        }
                        let Ok(i) = s.parse::<i64>() else {
                            return Some((at, format!("`{corner}` is not a face corner (v, v/vt, v//vn or v/vt/vn)")));
                        };
                        let ok = if i > 0 { i <= n } else { i < 0 && -i <= n };
                        if !ok {
                            return Some((
                                at,
                                format!(
                                    "face {what} index {i} is out of range: {n} {what}s are defined before this line"
                                ),
                            ));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::mesh::generate;

    /// Writes `data` as OBJ text (1-based indices, `v/vt/vn` corners when present).
    pub fn to_obj(data: &MeshData, mtllib: Option<&str>) -> String {
        let mut s = String::new();
        if let Some(m) = mtllib {
            s += &format!("mtllib {m}\nusemtl shiny\n");
        }
        for p in &data.positions {
            s += &format!("v {} {} {}\n", p.x, p.y, p.z);
        }
        for t in &data.uvs {
            s += &format!("vt {} {}\n", t.x, t.y);
        }
        for n in &data.normals {
            s += &format!("vn {} {} {}\n", n.x, n.y, n.z);
        }
        for tri in &data.indices {
            s += "f";
            for &i in tri {
                let i = i + 1;
                s += &match (data.uvs.is_empty(), data.normals.is_empty()) {
                    (true, true) => format!(" {i}"),
                    (false, true) => format!(" {i}/{i}"),
                    (true, false) => format!(" {i}//{i}"),
                    (false, false) => format!(" {i}/{i}/{i}"),
                };
            }
            s += "\n";
        }
        s
    }

    fn temp_dir(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("reflet-obj-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn icosphere_cube_and_grid_round_trip() {
        let dir = temp_dir("round-trip");
        for (name, data) in [("ico", generate::icosphere(2)), ("cube", generate::cube()), ("grid", generate::grid(5))] {
            let path = dir.join(format!("{name}.obj"));
            std::fs::write(&path, to_obj(&data, None)).unwrap();
            let imp = import(&path).unwrap();
            assert_eq!(imp.meshes.len(), 1, "{name}");
            let m = &imp.meshes[0].mesh;
            assert_eq!(m.triangle_count(), data.indices.len(), "{name}");
            assert_eq!(m.has_normals(), !data.normals.is_empty(), "{name}");
            let area: f32 = crate::geometry::Mesh::new(data).unwrap().area();
            assert!((m.area() - area).abs() < 1e-4 * area, "{name}");
            assert!(imp.warnings.is_empty());
        }
    }

    #[test]
    fn mtl_maps_to_plastic_and_lambert() {
        let dir = temp_dir("mtl");
        std::fs::write(
            dir.join("m.mtl"),
            "newmtl shiny\nKd 0.8 0.2 0.1\nKs 0.4 0.4 0.4\nNs 32\n\nnewmtl matte\nKd 0.3 0.3 0.3\n",
        )
        .unwrap();
        let path = dir.join("cube.obj");
        std::fs::write(&path, to_obj(&generate::cube(), Some("m.mtl"))).unwrap();
        let imp = import(&path).unwrap();
        assert!(imp.warnings.is_empty(), "{:?}", imp.warnings);
        let shiny = &imp.materials.iter().find(|(n, _)| n == "shiny").unwrap().1;
        let MaterialDesc::Plastic { diffuse, specular, shininess, .. } = shiny else { panic!("{shiny:?}") };
        // Red channel: 0.8 + 0.4 > 1, scaled by 1/1.2.
        assert!((diffuse.0[0] - 0.8 / 1.2).abs() < 1e-6 && (specular.0[0] - 0.4 / 1.2).abs() < 1e-6);
        assert_eq!(diffuse.0[1], 0.2);
        assert_eq!(*shininess, 32.0);
        let matte = &imp.materials.iter().find(|(n, _)| n == "matte").unwrap().1;
        assert_eq!(*matte, MaterialDesc::Lambert { reflectance: RgbDesc([0.3; 3]) });
        let used = imp.meshes[0].material.unwrap();
        assert_eq!(imp.materials[used].0, "shiny");
    }

    #[test]
    fn absent_mtl_is_a_warning() {
        let dir = temp_dir("absent-mtl");
        let path = dir.join("cube.obj");
        std::fs::write(&path, to_obj(&generate::cube(), Some("nowhere.mtl"))).unwrap();
        let imp = import(&path).unwrap();
        assert_eq!(imp.meshes.len(), 1);
        assert_eq!(imp.warnings.len(), 1);
        assert!(imp.warnings[0].contains("nowhere.mtl") && imp.warnings[0].contains("absent"), "{}", imp.warnings[0]);
    }

    #[test]
    fn bad_files_name_the_line() {
        let dir = temp_dir("bad");
        let cases = [
            ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", "line 4", "index 4 is out of range"),
            ("v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n", "line 2", "non-finite"),
            ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 -4 3\n", "line 4", "index -4 is out of range"),
            ("v 0 0 0\nv 1 zero 0\nv 0 1 0\nf 1 2 3\n", "line 2", "not a number"),
        ];
        for (i, (text, place, message)) in cases.iter().enumerate() {
            let path = dir.join(format!("bad{i}.obj"));
            std::fs::write(&path, text).unwrap();
            let e = import(&path).unwrap_err();
            assert_eq!(e.place.as_deref(), Some(*place), "case {i}: {e}");
            assert!(e.message.contains(message), "case {i}: {e}");
            assert!(e.to_string().contains(&format!("bad{i}.obj")));
        }
        let e = import(&dir.join("absent.obj")).unwrap_err();
        assert!(e.message.contains("does not exist"), "{e}");
    }

    #[test]
    fn shared_bunny_loads_when_present() {
        let Some(path) = crate::scene::import::shared_data("Bunny.obj") else {
            eprintln!("SKIPPED shared_bunny_loads_when_present: ../shared/data/Bunny.obj is absent");
            return;
        };
        let imp = import(&path).unwrap();
        let tris: usize = imp.meshes.iter().map(|m| m.mesh.triangle_count()).sum();
        assert_eq!(tris, 31_599);
        assert!(imp.meshes[0].mesh.has_normals());
        assert!(!imp.materials.is_empty());
    }
}
