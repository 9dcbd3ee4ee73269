//! Asset importers: OBJ (+ MTL), PLY, glTF 2.0 and Mitsuba's serialized files turned into meshes, materials, lights and
//! cameras for the scene builder.
//!
//! An importer never panics on a bad file: it returns an [`ImportError`] naming the file and the place
//! in it (a line, a byte offset, a glTF accessor) and saying what is wrong. Problems that do not stop
//! the import (an absent MTL file, a feature reflet ignores) come back as warnings.

pub mod gltf;
pub mod mitsuba;
pub mod obj;
pub mod ply;
pub mod serialized;

use super::ContentHasher;
use super::desc::{CameraDesc, LightDesc, MaterialDesc};
use crate::geometry::{Mesh, MeshData};
use crate::io::{InputError, Inputs};
use glam::Affine3A;
use std::fmt;
use std::path::Path;
use std::sync::Arc;

/// What a file holds, ready for the builder.
#[derive(Clone, Debug, Default)]
pub struct Imported {
    /// Meshes with the node transform that places each (the identity for OBJ and PLY) and the index
    /// of their material in `materials`.
    pub meshes: Vec<ImportedMesh>,
    /// Materials, as scene-file descriptions so the builder validates them like any other.
    pub materials: Vec<(String, MaterialDesc)>,
    /// Lights, in the file's world space (glTF only).
    pub lights: Vec<LightDesc>,
    /// Cameras, in the file's world space (glTF only), with the aspect they ask for, if any.
    pub cameras: Vec<CameraDesc>,
    /// Images stored inside the file (glTF buffer views and data URIs), by the name its materials'
    /// textures give as their `file`; other texture files are relative to the file's folder.
    pub images: Vec<(String, Vec<u8>)>,
    /// Problems that did not stop the import.
    pub warnings: Vec<String>,
    /// A hash of the bytes of every file read (the file itself, its MTL files, its buffers), for the
    /// scene's content hash.
    pub content_hash: u64,
}

/// One mesh of an imported file.
#[derive(Clone, Debug)]
pub struct ImportedMesh {
    /// A name for messages (the OBJ object, the glTF mesh).
    pub name: String,
    /// The geometry, shared by every placement of it.
    pub mesh: Arc<Mesh>,
    /// Object to file-world transform.
    pub transform: Affine3A,
    /// Index into [`Imported::materials`].
    pub material: Option<usize>,
}

/// A file that could not be imported.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportError {
    /// The file.
    pub file: String,
    /// Where in it, e.g. "line 12", "byte 1040", "accessor 3".
    pub place: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for ImportError {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        // One line whatever the file holds: names and URIs read from it may contain control characters.
        use crate::scene::error::one_line;
        write!(f, "{}", one_line(&self.file))?;
        if let Some(p) = &self.place {
            write!(f, ", {}", one_line(p))?;
        }
        write!(f, ": {}", one_line(&self.message))
    }
}

impl ImportError {
    pub(crate) fn new(file: &Path, place: Option<String>, message: impl Into<String>) -> Self {
        ImportError { file: file.display().to_string(), place, message: message.into() }
    }
}

/// The most corners of one polygon: faces are triangulated as fans, and a fan of n corners is n − 2
/// slivers whose boxes all overlap at its first corner, which no BVH can separate (a ray near it
/// would test about n / 2 of them). Larger faces are refused, with the advice to triangulate.
pub const MAX_FACE_CORNERS: usize = 4096;

/// The formats reflet reads, by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AssetFormat {
    /// Wavefront OBJ.
    Obj,
    /// Stanford PLY.
    Ply,
    /// glTF 2.0, JSON or binary.
    Gltf,
    /// Mitsuba's serialized meshes (several meshes per file).
    Serialized,
}

impl AssetFormat {
    /// The format of `path`, from its extension.
    pub fn from_path(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "obj" => Some(AssetFormat::Obj),
            "ply" => Some(AssetFormat::Ply),
            "gltf" | "glb" => Some(AssetFormat::Gltf),
            "serialized" => Some(AssetFormat::Serialized),
            _ => None,
        }
    }
}

/// Reads the mesh file at `path`, whatever its format; the files it names must lie in its folder.
pub fn import(path: &Path) -> Result<Imported, ImportError> {
    import_in(path, &Inputs::new(crate::io::folder_of(path)))
}

/// Reads the mesh file at `path`, whatever its format, and the files it names, through `inputs`
/// (inside the scene's folder unless allowed outside, regular files, within the memory budget).
pub fn import_in(path: &Path, inputs: &Inputs) -> Result<Imported, ImportError> {
    match AssetFormat::from_path(path) {
        Some(AssetFormat::Obj) => obj::import_in(path, inputs),
        Some(AssetFormat::Ply) => ply::import_in(path, inputs),
        Some(AssetFormat::Gltf) => gltf::import_in(path, inputs),
        Some(AssetFormat::Serialized) => serialized::import_in(path, inputs),
        None => Err(ImportError::new(
            path,
            None,
            "unknown mesh format: reflet reads .obj, .ply, .gltf, .glb and .serialized",
        )),
    }
}

/// Memory that building a mesh takes, at most, per triangle and per vertex: its triangles, packets,
/// indices and BVH, and the build's own arrays (boxes, centroids, keys, the binary tree and its
/// collapse plan), about 240 bytes a triangle; normals and texture coordinates per vertex.
const MESH_BYTES_PER_TRIANGLE: u64 = 256;
const MESH_BYTES_PER_VERTEX: u64 = 32;

/// A mesh from validated data, or the error naming the file; its memory is reserved in the budget of
/// `inputs` before it is built.
pub(crate) fn make_mesh(
    path: &Path,
    place: Option<String>,
    data: MeshData,
    inputs: &Inputs,
) -> Result<Arc<Mesh>, ImportError> {
    let (triangles, vertices) = (data.indices.len() as u64, data.positions.len() as u64);
    let what = format!("building a mesh of {triangles} triangles");
    let bytes = triangles * MESH_BYTES_PER_TRIANGLE + vertices * MESH_BYTES_PER_VERTEX;
    inputs.budget().reserve(&what, bytes).map_err(|e| ImportError::new(path, place.clone(), e.to_string()))?;
    inputs.check_cancelled().map_err(|e| ImportError::new(path, place.clone(), e.to_string()))?;
    Mesh::new(data).map(Arc::new).map_err(|e| ImportError::new(path, place, e.message))
}

/// Reads a whole file through `inputs`, with an error that says why it could not be, and folds its
/// bytes into `hash`.
pub(crate) fn read(path: &Path, inputs: &Inputs, hash: &mut ContentHasher) -> Result<Vec<u8>, ImportError> {
    let bytes = inputs.read(path).map_err(|e| ImportError::new(path, None, input_error(&e)))?;
    hash.write(&bytes);
    Ok(bytes)
}

/// Reads a whole file whose place the caller has checked (a Mitsuba scene's own files, resolved as
/// Mitsuba does): a regular file, not through a link planted since, bounded. Returns its bytes and its
/// identity (so that no output replaces it).
pub(crate) fn read_checked(path: &Path) -> Result<(Vec<u8>, Option<crate::io::FileId>), ImportError> {
    let inputs = Inputs::new(crate::io::folder_of(path)).allow_outside(true);
    let bytes = read(path, &inputs, &mut ContentHasher::default())?;
    Ok((bytes, inputs.files_read().pop()))
}

/// What an [`InputError`] says, for an import error naming the file already.
pub(crate) fn input_error(e: &InputError) -> String {
    match e {
        InputError::NotFound { .. } => "the file does not exist".to_owned(),
        InputError::NotRegular { kind, .. } => format!("it is {kind}, not a regular file"),
        other => format!("{other} (help: {})", other.help()),
    }
}

/// Rewrites every file name of `desc` (meshes, images, environment maps), given relative to folder
/// `from`, relative to folder `to` instead: what a converted scene written elsewhere needs.
pub fn relocate_files(desc: &mut super::desc::SceneDesc, from: &Path, to: &Path) {
    fn walk(v: &mut serde_json::Value, f: &dyn Fn(&str) -> String) {
        match v {
            serde_json::Value::Object(map) => {
                for (k, x) in map.iter_mut() {
                    match x {
                        serde_json::Value::String(s) if k == "file" => *s = f(s),
                        _ => walk(x, f),
                    }
                }
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(|x| walk(x, f)),
            _ => {}
        }
    }
    let Ok(mut value) = serde_json::to_value(&*desc) else { return };
    walk(&mut value, &|file| {
        if Path::new(file).is_absolute() { file.to_owned() } else { relative_path(&from.join(file), to) }
    });
    if let Ok(d) = serde_json::from_value(value) {
        *desc = d;
    }
}

/// `path` relative to folder `dir` (both resolved), with `..` where it lies outside; absolute when they
/// share no ancestor or cannot be resolved.
pub fn relative_path(path: &Path, dir: &Path) -> String {
    let (Ok(p), Ok(d)) = (path.canonicalize(), dir.canonicalize()) else { return path.display().to_string() };
    let (pc, dc): (Vec<_>, Vec<_>) = (p.components().collect(), d.components().collect());
    let common = pc.iter().zip(&dc).take_while(|(a, b)| a == b).count();
    if common <= 1 {
        return p.display().to_string();
    }
    let mut out = std::path::PathBuf::new();
    for _ in common..dc.len() {
        out.push("..");
    }
    for c in &pc[common..] {
        out.push(c);
    }
    out.to_string_lossy().replace('\\', "/")
}

/// A file of the project's shared data folder (`../shared/data/` beside the repository, or the folder
/// `REFLET_SHARED_DATA` names), if it is there; for tests and benchmarks that skip without it.
pub fn shared_data(name: &str) -> Option<std::path::PathBuf> {
    let mut dirs = Vec::new();
    if let Some(d) = std::env::var_os("REFLET_SHARED_DATA") {
        dirs.push(std::path::PathBuf::from(d));
    }
    dirs.push(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data"));
    dirs.into_iter().map(|d| d.join(name)).find(|p| p.is_file())
}
