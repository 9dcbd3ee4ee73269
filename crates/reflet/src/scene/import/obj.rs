//! Wavefront OBJ with its MTL materials, read by `tobj` (polygons triangulated as fans, one index per
//! vertex), each OBJ object becoming one mesh.
//!
//! MTL → reflet (the mapping `docs/meshes.md` documents):
//! * no specular (`Ks` absent or black): `lambert` with `reflectance = Kd`;
//! * otherwise `plastic` (Lambert + normalised Phong): `diffuse = Kd`, `specular = Ks`,
//!   `shininess = Ns`, `specular_form = "normalized"`; where a channel's `Kd + Ks` exceeds 1 both are
//!   scaled down so the material reflects no more than it receives;
//! * `Kd` absent: 0.5 grey; colours are clamped to [0, 1];
//! * `map_Kd` becomes an image texture of the diffuse colour (sRGB), multiplied by `Kd` as the MTL
//!   format says (by 1 when `Kd` is absent); its `-s` and `-o` options become the texture's `scale`
//!   and `offset`, `-clamp on` its `wrap = "clamp"`;
//! * `norm`, `map_Bump` and `bump` become a tangent-space normal map (OpenGL convention, what
//!   Blender writes there), `-bm` its strength; a grey image there is a height map, which reflet does
//!   not read: the builder skips it with a warning;
//! * `d` (dissolve) below 1 and `Tr` above 0 are ignored with a warning (no transparency yet), as are
//!   the other maps (`map_Ks`, `map_Ns`, `map_d`, `map_Ka`) and the map options reflet does not use.
//!
//! Texture files are relative to the MTL file's folder, which is the OBJ file's unless `mtllib`
//! names a path. An MTL file that cannot be found is a warning, not an error: the meshes get the
//! default material.

use super::{ImportError, Imported, ImportedMesh, MAX_FACE_CORNERS, input_error, make_mesh, read};
use crate::geometry::MeshData;
use crate::io::{InputError, Inputs};
use crate::scene::ContentHasher;
use crate::scene::desc::{
    ColourDesc, MaterialDesc, NormalMapDesc, RgbDesc, SpecularFormDesc, TextureDesc, UvScaleDesc, WrapDesc,
    WrapModeDesc,
};
use glam::{Affine3A, Vec2, Vec3};
use std::io::BufReader;
use std::path::Path;

/// Reads `path` and the MTL files it names.
pub fn import(path: &Path) -> Result<Imported, ImportError> {
    import_in(path, &Inputs::new(crate::io::folder_of(path)))
}

/// Reads `path` and the MTL files it names through `inputs`: an MTL file outside the scene's folder
/// (or not a regular file) is an error, an absent one a warning.
pub fn import_in(path: &Path, inputs: &Inputs) -> Result<Imported, ImportError> {
    let mut hash = ContentHasher::default();
    let bytes = read(path, inputs, &mut hash)?;
    // Out-of-range face indices are refused here, with their line, before tobj sees them: tobj 4 resolves
    // a relative index past the start with an overflowing multiplication (found by fuzzing).
    if let Some((place, message)) = locate_error(&bytes) {
        return Err(ImportError::new(path, place, message));
    }
    let options = tobj::LoadOptions { triangulate: true, single_index: true, ignore_points: true, ignore_lines: true };
    let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let mut warnings = Vec::new();
    let missing_mtl = std::cell::RefCell::new(Vec::new());
    // The folder (relative to the OBJ's) of each MTL file read, with its number of materials: tobj
    // appends each file's materials in order, and their textures are relative to their own file.
    let mtl_dirs = std::cell::RefCell::new(Vec::new());
    let refused = std::cell::RefCell::new(None);
    let hash = std::cell::RefCell::new(hash);
    let result = tobj::load_obj_buf(&mut BufReader::new(bytes.as_slice()), &options, |mtl| {
        let full = dir.join(mtl);
        match inputs.resolve(&dir, mtl).and_then(|full| inputs.read(&full)) {
            Ok(b) => {
                hash.borrow_mut().write(&b);
                let loaded = tobj::load_mtl_buf(&mut BufReader::new(b.as_slice()));
                if let Ok((materials, _)) = &loaded {
                    let folder = mtl.parent().map(|p| p.to_string_lossy().replace('\\', "/")).unwrap_or_default();
                    mtl_dirs.borrow_mut().push((folder, materials.len()));
                }
                loaded
            }
            Err(InputError::NotFound { .. }) => {
                missing_mtl.borrow_mut().push(full.display().to_string());
                Err(tobj::LoadError::OpenFileFailed)
            }
            Err(e) => {
                refused
                    .borrow_mut()
                    .get_or_insert_with(|| format!("its material file {}: {}", full.display(), input_error(&e)));
                Err(tobj::LoadError::OpenFileFailed)
            }
        }
    });
    if let Some(message) = refused.into_inner() {
        return Err(ImportError::new(path, None, message));
    }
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
    let mut out = Imported { warnings, content_hash: hash.into_inner().finish(), ..Default::default() };
    let folders: Vec<String> = mtl_dirs.into_inner().into_iter().flat_map(|(d, n)| std::iter::repeat_n(d, n)).collect();
    for (k, m) in materials.iter().enumerate() {
        let folder = folders.get(k).map_or("", String::as_str);
        out.materials.push((m.name.clone(), mtl_material(m, folder, path, &mut out.warnings)));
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
            mesh: make_mesh(path, place, data, inputs)?,
            transform: Affine3A::IDENTITY,
            material,
        });
    }
    if out.meshes.is_empty() {
        return Err(ImportError::new(path, None, "the file holds no triangles"));
    }
    Ok(out)
}

/// The MTL → reflet mapping of the module documentation; `folder` is the MTL file's folder relative to
/// the OBJ file's (empty when they are the same), which its texture files are relative to.
pub fn mtl_material(m: &tobj::Material, folder: &str, file: &Path, warnings: &mut Vec<String>) -> MaterialDesc {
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
    let map = |statement: &str, text: &str, warnings: &mut Vec<String>| {
        let parsed = MapStatement::parse(text, folder);
        for option in &parsed.ignored {
            ignored(&format!("the option {option} of {statement}"), warnings);
        }
        parsed
    };
    let diffuse_map = m.diffuse_texture.as_deref().map(|t| map("map_Kd", t, warnings));
    let normal_map = m
        .unknown_param
        .get("norm")
        .map(|t| ("norm", t.as_str()))
        .or(m.normal_texture.as_deref().map(|t| ("map_Bump", t)))
        .map(|(statement, t)| map(statement, t, warnings))
        .map(|s| NormalMapDesc { strength: s.bump, ..s.normal_map() });
    let others = [
        ("map_Ks", m.specular_texture.is_some()),
        ("map_Ns", m.shininess_texture.is_some()),
        ("map_d", m.dissolve_texture.is_some()),
        ("map_Ka", m.ambient_texture.is_some()),
    ];
    for (statement, _) in others.iter().filter(|(_, present)| *present) {
        ignored(&format!("its {statement} texture"), warnings);
    }
    // The diffuse colour is Kd, or map_Kd's texels (≤ 1) times Kd, or times 1 without Kd: at most this.
    let kd_max = if diffuse_map.is_some() && m.diffuse.is_none() { [1.0; 3] } else { kd };
    let diffuse = |factor: [f32; 3]| match &diffuse_map {
        Some(s) => ColourDesc::Texture(s.texture(factor)),
        None => ColourDesc::constant(factor),
    };
    if ks.iter().all(|&x| x <= 1e-4) {
        return MaterialDesc::Lambert { reflectance: diffuse(kd_max), normal_map };
    }
    let (mut kd_scaled, mut specular) = (kd_max, ks);
    for c in 0..3 {
        let sum = kd_max[c] + ks[c];
        if sum > 1.0 {
            kd_scaled[c] /= sum;
            specular[c] /= sum;
        }
    }
    let diffuse = diffuse(kd_scaled);
    let shininess = m.shininess.filter(|s| s.is_finite() && *s >= 0.0).unwrap_or(0.0);
    MaterialDesc::Plastic {
        diffuse,
        specular: ColourDesc::constant(specular),
        shininess,
        specular_form: SpecularFormDesc::Normalized,
        normal_map,
    }
}

/// An MTL texture statement: options, then the file (`map_Kd -s 2 2 1 -clamp on wood.png`).
#[derive(Clone, Debug, PartialEq)]
struct MapStatement {
    /// The file, relative to the OBJ file's folder.
    file: String,
    /// `-s u v`: multiplies the texture coordinates.
    scale: [f32; 2],
    /// `-o u v`: added to them.
    offset: [f32; 2],
    /// `-clamp on`.
    clamp: bool,
    /// `-bm`: the bump multiplier, used as a normal map's strength.
    bump: f32,
    /// The options given that reflet does not use.
    ignored: Vec<String>,
}

impl MapStatement {
    /// Reads the text after the statement's keyword; `folder` is prefixed to the file.
    fn parse(text: &str, folder: &str) -> Self {
        let mut out = MapStatement {
            file: String::new(),
            scale: [1.0; 2],
            offset: [0.0; 2],
            clamp: false,
            bump: 1.0,
            ignored: vec![],
        };
        let words: Vec<&str> = text.split_whitespace().collect();
        let mut i = 0;
        // The numbers (up to `most`) following option `i`.
        let numbers = |i: usize, most: usize| -> Vec<f32> {
            words[i + 1..].iter().take(most).map_while(|w| w.parse::<f32>().ok().filter(|x| x.is_finite())).collect()
        };
        while i < words.len() && words[i].starts_with('-') && words.len() - i > 1 {
            let option = words[i];
            let taken = match option {
                "-s" | "-o" => {
                    let n = numbers(i, 3);
                    if let [u, rest @ ..] = n.as_slice() {
                        let v = rest.first().copied().unwrap_or(if option == "-s" { *u } else { 0.0 });
                        if option == "-s" { out.scale = [*u, v] } else { out.offset = [*u, v] }
                    }
                    n.len()
                }
                "-t" => {
                    out.ignored.push(option.to_owned());
                    numbers(i, 3).len()
                }
                "-mm" => {
                    out.ignored.push(option.to_owned());
                    numbers(i, 2).len()
                }
                "-bm" => {
                    let n = numbers(i, 1);
                    out.bump = n.first().copied().unwrap_or(1.0);
                    n.len()
                }
                "-clamp" => {
                    out.clamp = words[i + 1].eq_ignore_ascii_case("on");
                    1
                }
                "-blendu" | "-blendv" | "-boost" | "-texres" | "-imfchan" | "-type" | "-cc" => {
                    out.ignored.push(option.to_owned());
                    1
                }
                // Not an option: the file name starts here.
                _ => break,
            };
            i += 1 + taken;
        }
        let name = words[i.min(words.len())..].join(" ").replace('\\', "/");
        out.file = if folder.is_empty() { name } else { format!("{folder}/{name}") };
        out
    }

    /// A colour texture of the file with these options, its texels times `factor`.
    fn texture(&self, factor: [f32; 3]) -> TextureDesc<RgbDesc> {
        let TextureDesc::Image { file, filter, encoding, channel, .. } = TextureDesc::<RgbDesc>::image(&self.file)
        else {
            unreachable!("an image")
        };
        TextureDesc::Image {
            file,
            wrap: self.wrap(),
            filter,
            scale: UvScaleDesc(self.scale),
            offset: self.offset,
            encoding,
            channel,
            factor: (factor != [1.0; 3]).then_some(RgbDesc(factor)),
        }
    }

    /// A normal map of the file with these options.
    fn normal_map(&self) -> NormalMapDesc {
        NormalMapDesc {
            wrap: self.wrap(),
            scale: UvScaleDesc(self.scale),
            offset: self.offset,
            ..NormalMapDesc::new(&self.file)
        }
    }

    fn wrap(&self) -> WrapDesc {
        WrapDesc([if self.clamp { WrapModeDesc::Clamp } else { WrapModeDesc::Repeat }; 2])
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
                let corners = words.clone().count();
                if corners > MAX_FACE_CORNERS {
                    return Some((
                        at,
                        format!(
                            "a face of {corners} corners, more than the {MAX_FACE_CORNERS} reflet reads: triangulate the mesh first (Blender: Triangulate Faces)"
                        ),
                    ));
                }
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
        let (diffuse, specular) = (diffuse.as_constant().unwrap(), specular.as_constant().unwrap());
        // Red channel: 0.8 + 0.4 > 1, scaled by 1/1.2.
        assert!((diffuse.0[0] - 0.8 / 1.2).abs() < 1e-6 && (specular.0[0] - 0.4 / 1.2).abs() < 1e-6);
        assert_eq!(diffuse.0[1], 0.2);
        assert_eq!(*shininess, 32.0);
        let matte = &imp.materials.iter().find(|(n, _)| n == "matte").unwrap().1;
        assert_eq!(*matte, MaterialDesc::Lambert { reflectance: ColourDesc::constant([0.3; 3]), normal_map: None });
        let used = imp.meshes[0].material.unwrap();
        assert_eq!(imp.materials[used].0, "shiny");
    }

    #[test]
    fn map_statements_read_their_options_and_file() {
        let s = MapStatement::parse("-s 2 3 1 -o 0.5 0.25 -clamp on -blendu off wood grain.png", "mats");
        assert_eq!(s.file, "mats/wood grain.png");
        assert_eq!((s.scale, s.offset, s.clamp, s.bump), ([2.0, 3.0], [0.5, 0.25], true, 1.0));
        assert_eq!(s.ignored, vec!["-blendu".to_owned()]);
        let s = MapStatement::parse("-bm 0.4 n.png", "");
        assert_eq!((s.file.as_str(), s.bump, s.clamp), ("n.png", 0.4, false));
        // One scale factor for both axes; Windows separators.
        let s = MapStatement::parse("-s 4 tex\\x.png", "");
        assert_eq!((s.file.as_str(), s.scale), ("tex/x.png", [4.0, 4.0]));
        // A lone word is the file, even when it starts with a dash.
        assert_eq!(MapStatement::parse("-odd.png", "").file, "-odd.png");
    }

    #[test]
    fn mtl_maps_become_textures_and_normal_maps() {
        let dir = temp_dir("maps");
        std::fs::write(
            dir.join("m.mtl"),
            "newmtl shiny\nKd 0.5 0.5 0.5\nmap_Kd -s 2 2 a.png\nnorm -bm 0.5 n.png\nmap_Ks s.png\n\n\
             newmtl glossy\nKs 0.5 0.5 0.5\nmap_Kd b.png\nmap_Bump h.png\n",
        )
        .unwrap();
        let path = dir.join("cube.obj");
        std::fs::write(&path, to_obj(&generate::cube(), Some("m.mtl"))).unwrap();
        let imp = import(&path).unwrap();
        let get = |name: &str| imp.materials.iter().find(|(n, _)| n == name).unwrap().1.clone();
        // Kd 0.5 and no Ks: Lambert, the map times Kd.
        let MaterialDesc::Lambert { reflectance: ColourDesc::Texture(t), normal_map } = get("shiny") else {
            panic!("{:?}", get("shiny"))
        };
        let TextureDesc::Image { file, scale, factor, .. } = t else { panic!("{t:?}") };
        assert_eq!((file.as_str(), scale, factor), ("a.png", UvScaleDesc([2.0; 2]), Some(RgbDesc([0.5; 3]))));
        assert_eq!(normal_map.map(|n| (n.file, n.strength)), Some(("n.png".to_owned(), 0.5)));
        assert!(imp.warnings.iter().any(|w| w.contains("map_Ks")), "{:?}", imp.warnings);
        // No Kd: the map at most 1, so with Ks 0.5 both scale by 1/1.5.
        let MaterialDesc::Plastic { diffuse: ColourDesc::Texture(t), specular, normal_map, .. } = get("glossy") else {
            panic!("{:?}", get("glossy"))
        };
        let TextureDesc::Image { file, factor, .. } = t else { panic!("{t:?}") };
        assert_eq!(file, "b.png");
        assert!((factor.unwrap().0[0] - 1.0 / 1.5).abs() < 1e-6);
        assert!((specular.as_constant().unwrap().0[0] - 0.5 / 1.5).abs() < 1e-6);
        assert_eq!(normal_map.map(|n| n.file), Some("h.png".to_owned()));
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
