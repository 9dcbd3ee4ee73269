//! glTF 2.0 (`.gltf` with external or embedded buffers, and `.glb`) through the `gltf` crate: the
//! default scene's node hierarchy, its triangle meshes (positions, normals, first texture
//! coordinates), metallic-roughness materials, perspective cameras and KHR_lights_punctual lights.
//!
//! Buffers are read here rather than by the crate's importer, so that a missing or short buffer is an
//! error naming it, and every accessor is bounds-checked against its buffer before it is read.
//!
//! Materials: see [`material`], the one place that maps glTF's model to a reflet material, textures
//! included. Images stored in the file (buffer views, data URIs) are handed to the builder by name
//! (`FILE#imageN`); external ones are files relative to the glTF file. Texture coordinates are turned
//! to reflet's convention (v up) as they are read: v = 1 − v_glTF.
//! Lights: glTF's photometric intensities (candela, lux) are taken as reflet's radiometric ones
//! (W/sr, W/m²) times the light's colour, without a luminous-efficacy factor.

use super::{ImportError, Imported, ImportedMesh, input_error, make_mesh, read};
use crate::geometry::{Mesh, MeshData};
use crate::io::Inputs;
use crate::scene::ContentHasher;
use crate::scene::desc::{
    CameraDesc, ChannelDesc, ColourDesc, EncodingDesc, FilterDesc, LightDesc, MaterialDesc, NormalMapDesc, RgbDesc,
    ScalarDesc, TextureDesc, UvScaleDesc, WrapDesc, WrapModeDesc,
};
use glam::{Affine3A, Mat4, Vec2, Vec3};
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

/// Reads `path` (`.gltf` or `.glb`) and the buffers it refers to.
pub fn import(path: &Path) -> Result<Imported, ImportError> {
    import_in(path, &Inputs::new(crate::io::folder_of(path)))
}

/// Reads `path` (`.gltf` or `.glb`) and the buffers it refers to through `inputs`: a buffer URI is
/// percent-decoded, resolved from the file's folder and must lie inside the scene's folder.
pub fn import_in(path: &Path, inputs: &Inputs) -> Result<Imported, ImportError> {
    let mut hash = ContentHasher::default();
    let bytes = read(path, inputs, &mut hash)?;
    import_bytes(&bytes, path, inputs, hash)
}

/// Imports a glTF file's bytes, `path` naming it (its folder is where buffer files are looked for);
/// `hash` holds what was read so far.
pub fn import_bytes(
    bytes: &[u8],
    path: &Path,
    inputs: &Inputs,
    mut hash: ContentHasher,
) -> Result<Imported, ImportError> {
    let err = |place: Option<String>, m: String| ImportError::new(path, place, m);
    let invalid = |e: gltf::Error| err(None, format!("not a valid glTF 2.0 file: {e}"));
    let unchecked = gltf::Gltf::from_slice_without_validation(bytes).map_err(invalid)?;
    // gltf-json 1.4's validation indexes a primitive's POSITION accessor without a bounds check (found by
    // fuzzing): check the indices first, then let it validate the rest.
    let root = unchecked.document.into_json();
    check_attribute_accessors(&root).map_err(|m| err(None, m))?;
    let document = gltf::Document::from_json(root).map_err(invalid)?;
    let gltf = gltf::Gltf { document, blob: unchecked.blob };
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut buffers: Vec<Vec<u8>> = Vec::new();
    for b in gltf.buffers() {
        let place = Some(format!("buffer {}", b.index()));
        let data = match b.source() {
            gltf::buffer::Source::Bin => gltf.blob.clone().ok_or_else(|| {
                err(place.clone(), "the buffer is the GLB's binary chunk, which the file lacks".into())
            })?,
            gltf::buffer::Source::Uri(uri) => {
                if let Some(rest) = uri.strip_prefix("data:") {
                    let (_, payload) = rest
                        .split_once(";base64,")
                        .ok_or_else(|| err(place.clone(), "a data URI that is not base64".into()))?;
                    base64_decode(payload)
                        .ok_or_else(|| err(place.clone(), "the data URI's base64 is malformed".into()))?
                } else {
                    let reference = percent_decode(uri);
                    let file = dir.join(&reference);
                    let data =
                        inputs.resolve(dir, Path::new(&reference)).and_then(|f| inputs.read(&f)).map_err(|e| {
                            err(
                                place.clone(),
                                format!("cannot read its data file {}: {}", file.display(), input_error(&e)),
                            )
                        })?;
                    hash.write(&data);
                    data
                }
            }
        };
        if data.len() < b.length() {
            return Err(err(place, format!("the buffer declares {} bytes but holds {}", b.length(), data.len())));
        }
        buffers.push(data);
    }

    let mut out = Imported::default();
    let file_name = path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
    let mut image_names = Vec::new();
    for image in gltf.images() {
        let place = Some(format!("image {}", image.index()));
        let embedded = format!("{file_name}#image{}", image.index());
        let name = match image.source() {
            gltf::image::Source::View { view, .. } => {
                let buffer = &buffers[view.buffer().index()];
                let end = view.offset() + view.length();
                if end > buffer.len() {
                    return Err(err(
                        place,
                        format!(
                            "its buffer view {} ends at byte {end}, past its buffer's {} bytes",
                            view.index(),
                            buffer.len()
                        ),
                    ));
                }
                out.images.push((embedded.clone(), buffer[view.offset()..end].to_vec()));
                embedded
            }
            gltf::image::Source::Uri { uri, .. } => match uri.strip_prefix("data:") {
                Some(rest) => {
                    let (_, payload) = rest
                        .split_once(";base64,")
                        .ok_or_else(|| err(place.clone(), "a data URI that is not base64".into()))?;
                    let bytes = base64_decode(payload)
                        .ok_or_else(|| err(place, "the data URI's base64 is malformed".into()))?;
                    out.images.push((embedded.clone(), bytes));
                    embedded
                }
                None => percent_decode(uri),
            },
        };
        image_names.push(name);
    }
    for m in gltf.materials() {
        let Some(index) = m.index() else { continue };
        let name = m.name().map_or(format!("material {index}"), str::to_owned);
        let desc = material(&m, &image_names, &mut |what| {
            out.warnings.push(format!("{}: material `{name}`: {what}", path.display()));
        });
        out.materials.push((name, desc));
    }
    let default_material = out.materials.len();
    let mut default_used = false;

    let Some(scene) = gltf.default_scene().or_else(|| gltf.scenes().next()) else {
        return Err(err(None, "the file has no scene".into()));
    };
    check_node_trees(&gltf, &scene).map_err(|(place, m)| err(Some(place), m))?;
    let mut cache: HashMap<(usize, usize), Arc<Mesh>> = HashMap::new();
    let mut stack: Vec<(gltf::Node, Mat4)> = scene.nodes().map(|n| (n, Mat4::IDENTITY)).collect();
    while let Some((node, parent)) = stack.pop() {
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        let place = format!("node {}", node.index());
        if !world.is_finite() {
            return Err(err(Some(place), "the node's transform is not finite".into()));
        }
        if let Some(mesh) = node.mesh() {
            for prim in mesh.primitives() {
                if prim.mode() != gltf::mesh::Mode::Triangles {
                    out.warnings.push(format!(
                        "{}: mesh {} primitive {}: only triangle lists are read; this one is skipped",
                        path.display(),
                        mesh.index(),
                        prim.index()
                    ));
                    continue;
                }
                let key = (mesh.index(), prim.index());
                let shared = match cache.get(&key) {
                    Some(m) => m.clone(),
                    None => {
                        let place = Some(format!("mesh {} primitive {}", mesh.index(), prim.index()));
                        let data = primitive_data(&prim, &buffers).map_err(|m| err(place.clone(), m))?;
                        let m = make_mesh(path, place, data, inputs)?;
                        cache.insert(key, m.clone());
                        m
                    }
                };
                let material = match prim.material().index() {
                    Some(i) => Some(i),
                    None => {
                        default_used = true;
                        Some(default_material)
                    }
                };
                out.meshes.push(ImportedMesh {
                    name: mesh.name().map_or(format!("mesh {}", mesh.index()), str::to_owned),
                    mesh: shared,
                    transform: Affine3A::from_mat4(world),
                    material,
                });
            }
        }
        let origin = world.transform_point3(Vec3::ZERO);
        let forward = world.transform_vector3(-Vec3::Z).normalize_or_zero();
        if let Some(light) = node.light() {
            let c = light.color();
            let i = light.intensity();
            let colour = RgbDesc([c[0] * i, c[1] * i, c[2] * i]);
            out.lights.push(match light.kind() {
                gltf::khr_lights_punctual::Kind::Point => {
                    LightDesc::Point { position: origin.to_array(), intensity: colour }
                }
                gltf::khr_lights_punctual::Kind::Directional => {
                    LightDesc::Directional { direction: forward.to_array(), irradiance: colour }
                }
                gltf::khr_lights_punctual::Kind::Spot { inner_cone_angle, outer_cone_angle } => LightDesc::Spot {
                    position: origin.to_array(),
                    direction: forward.to_array(),
                    intensity: colour,
                    inner_angle: inner_cone_angle.to_degrees(),
                    outer_angle: outer_cone_angle.to_degrees(),
                },
            });
        }
        if let Some(camera) = node.camera() {
            match camera.projection() {
                gltf::camera::Projection::Perspective(p) => {
                    let up = world.transform_vector3(Vec3::Y).normalize_or_zero();
                    out.cameras.push(CameraDesc {
                        position: origin.to_array(),
                        look_at: (origin + forward).to_array(),
                        up: up.to_array(),
                        fov_y: p.yfov().to_degrees(),
                    });
                }
                gltf::camera::Projection::Orthographic(_) => out.warnings.push(format!(
                    "{}: camera {} is orthographic, which reflet does not have; it is skipped",
                    path.display(),
                    camera.index()
                )),
            }
        }
        stack.extend(node.children().map(|c| (c, world)));
    }
    if default_used {
        out.materials.push(("glTF default".into(), metallic_roughness([1.0; 3], 1.0, 1.0)));
    }
    if out.meshes.is_empty() {
        return Err(err(None, "the default scene holds no triangle mesh".into()));
    }
    out.content_hash = hash.finish();
    Ok(out)
}

/// glTF's nodes form disjoint trees (specification 2.0, §3.5.3 "Transformations" and "Scenes"): a
/// node has at most one parent, a scene's nodes are roots, and no node is its own ancestor. A file
/// that breaks this (a node its own child, a node listed twice, a shared subtree) is refused, so the
/// walk down a scene visits each node once: a 40-level chain of nodes each listing the next twice
/// would otherwise be 2⁴⁰ visits, and a cycle endless.
fn check_node_trees(gltf: &gltf::Gltf, scene: &gltf::Scene) -> Result<(), (String, String)> {
    let mut parent: Vec<Option<usize>> = vec![None; gltf.nodes().len()];
    for node in gltf.nodes() {
        for child in node.children() {
            let (p, c) = (node.index(), child.index());
            match parent[c] {
                Some(q) if q == p => {
                    return Err((format!("node {p}"), format!("it lists node {c} twice among its children")));
                }
                Some(q) => {
                    return Err((
                        format!("node {c}"),
                        format!(
                            "it is a child of both node {q} and node {p}; glTF nodes form trees, a node has one parent"
                        ),
                    ));
                }
                None => parent[c] = Some(p),
            }
        }
    }
    let mut is_root = vec![false; parent.len()];
    for root in scene.nodes() {
        let r = root.index();
        if let Some(p) = parent[r] {
            let what = if p == r { "its own child".to_owned() } else { format!("a child of node {p}") };
            return Err((
                format!("scene {}", scene.index()),
                format!("it lists node {r} as a root, but node {r} is {what}"),
            ));
        }
        if std::mem::replace(&mut is_root[r], true) {
            return Err((format!("scene {}", scene.index()), format!("it lists node {r} twice")));
        }
    }
    Ok(())
}

/// Every accessor a mesh primitive names (attributes, indices, morph targets) exists.
fn check_attribute_accessors(root: &gltf::json::Root) -> Result<(), String> {
    let count = root.accessors.len();
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let named = primitive.attributes.values().chain(primitive.indices.iter()).chain(
                primitive
                    .targets
                    .iter()
                    .flatten()
                    .flat_map(|t| t.positions.iter().chain(t.normals.iter()).chain(t.tangents.iter())),
            );
            for accessor in named {
                if accessor.value() >= count {
                    return Err(format!(
                        "mesh {m}, primitive {p}: accessor {} does not exist (the file has {count})",
                        accessor.value()
                    ));
                }
            }
        }
    }
    Ok(())
}

/// glTF's metallic-roughness material as a reflet material: `metal-rough`, the BRDF of the glTF 2.0
/// specification's Appendix B, with Kulla-Conty energy compensation (α = roughness² in both), and its
/// textures (specification §3.9):
/// * `baseColorTexture` → `base_color`, sRGB, times `baseColorFactor` (its alpha is not used);
/// * `metallicRoughnessTexture` → `roughness` from its green channel times `roughnessFactor` and
///   `metallic` from its blue channel times `metallicFactor`, both linear;
/// * `normalTexture` → `normal_map`, its `scale` as the strength.
///
/// Each texture keeps its sampler's wrap modes and, for `NEAREST` magnification, nearest filtering.
/// A texture that reads another set of coordinates than `TEXCOORD_0` is dropped (with a warning
/// through `warn`), leaving the factor alone; so are occlusion and emissive textures.
pub fn material(m: &gltf::Material, images: &[String], warn: &mut dyn FnMut(String)) -> MaterialDesc {
    let pbr = m.pbr_metallic_roughness();
    let c = pbr.base_color_factor();
    let mut desc = metallic_roughness([c[0], c[1], c[2]], pbr.metallic_factor(), pbr.roughness_factor());
    let MaterialDesc::MetalRough { base_color, metallic, roughness, normal_map, .. } = &mut desc else {
        unreachable!("metallic_roughness makes metal-rough materials")
    };
    let mut usable = |what: &str, texture: gltf::Texture, tex_coord: u32| -> Option<(String, WrapDesc, FilterDesc)> {
        if tex_coord != 0 {
            warn(format!("its {what} reads TEXCOORD_{tex_coord}, but reflet reads TEXCOORD_0 only; it is ignored"));
            return None;
        }
        let file = images.get(texture.source().index())?.clone();
        let sampler = texture.sampler();
        let wrap = |w: gltf::texture::WrappingMode| match w {
            gltf::texture::WrappingMode::Repeat => WrapModeDesc::Repeat,
            gltf::texture::WrappingMode::ClampToEdge => WrapModeDesc::Clamp,
            gltf::texture::WrappingMode::MirroredRepeat => WrapModeDesc::Mirror,
        };
        let filter = match sampler.mag_filter() {
            Some(gltf::texture::MagFilter::Nearest) => FilterDesc::Nearest,
            _ => FilterDesc::Bilinear,
        };
        Some((file, WrapDesc([wrap(sampler.wrap_s()), wrap(sampler.wrap_t())]), filter))
    };
    if let Some(info) = pbr.base_color_texture()
        && let Some((file, wrap, filter)) = usable("base colour texture", info.texture(), info.tex_coord())
    {
        let ColourDesc::Constant(factor) = *base_color else { unreachable!("a constant until now") };
        *base_color = ColourDesc::Texture(image(file, wrap, filter, EncodingDesc::Srgb, None, factor));
    }
    if let Some(info) = pbr.metallic_roughness_texture()
        && let Some((file, wrap, filter)) = usable("metallic-roughness texture", info.texture(), info.tex_coord())
    {
        let (ScalarDesc::Constant(r), ScalarDesc::Constant(mf)) = (&*roughness, &*metallic) else {
            unreachable!("constants until now")
        };
        let (r, mf) = (*r, *mf);
        let linear = EncodingDesc::Linear;
        *roughness = ScalarDesc::Texture(image(file.clone(), wrap, filter, linear, Some(ChannelDesc::G), r));
        *metallic = ScalarDesc::Texture(image(file, wrap, filter, linear, Some(ChannelDesc::B), mf));
    }
    if let Some(n) = m.normal_texture()
        && let Some((file, wrap, filter)) = usable("normal texture", n.texture(), n.tex_coord())
    {
        let strength = if n.scale().is_finite() { n.scale() } else { 1.0 };
        *normal_map = Some(NormalMapDesc { strength, wrap, filter, ..NormalMapDesc::new(file) });
    }
    desc
}

/// An image texture of `file` with a sampler's settings, an encoding, a channel and a factor.
fn image<V: PartialEq + Copy>(
    file: String,
    wrap: WrapDesc,
    filter: FilterDesc,
    encoding: EncodingDesc,
    channel: Option<ChannelDesc>,
    factor: V,
) -> TextureDesc<V> {
    TextureDesc::Image {
        file,
        wrap,
        filter,
        scale: UvScaleDesc::default(),
        offset: [0.0; 2],
        encoding: Some(encoding),
        channel,
        factor: Some(factor),
    }
}

/// The constant part of a glTF metallic-roughness material (its factors) as `metal-rough`.
/// Non-finite factors fall back to the specification's defaults' neighbourhood (0.5 grey, 1).
pub fn metallic_roughness(base: [f32; 3], metallic: f32, roughness: f32) -> MaterialDesc {
    let base = base.map(|x| if x.is_finite() { x.clamp(0.0, 1.0) } else { 0.5 });
    let unit = |x: f32| if x.is_finite() { x.clamp(0.0, 1.0) } else { 1.0 };
    MaterialDesc::MetalRough {
        base_color: ColourDesc::Constant(RgbDesc(base)),
        metallic: ScalarDesc::Constant(unit(metallic)),
        roughness: ScalarDesc::Constant(unit(roughness)),
        multiscatter: true,
        normal_map: None,
    }
}

/// The mesh data of one triangle primitive, every accessor checked against its buffer first.
fn primitive_data(prim: &gltf::Primitive, buffers: &[Vec<u8>]) -> Result<MeshData, String> {
    use gltf::Semantic;
    use gltf::accessor::{DataType, Dimensions};
    for (semantic, accessor) in prim.attributes() {
        check_accessor(&accessor, buffers).map_err(|m| format!("attribute {semantic:?}: {m}"))?;
        // The types the specification allows for what reflet reads (§3.7.2.1); the reader assumes them.
        let (dims, ty) = (accessor.dimensions(), accessor.data_type());
        let allowed = match semantic {
            Semantic::Positions | Semantic::Normals => dims == Dimensions::Vec3 && ty == DataType::F32,
            Semantic::TexCoords(0) => {
                dims == Dimensions::Vec2 && matches!(ty, DataType::F32 | DataType::U8 | DataType::U16)
            }
            _ => true,
        };
        if !allowed {
            return Err(format!(
                "attribute {semantic:?}: accessor {} is {dims:?} of {ty:?}, which glTF does not allow there",
                accessor.index()
            ));
        }
    }
    if let Some(a) = prim.indices() {
        check_accessor(&a, buffers).map_err(|m| format!("indices: {m}"))?;
        if a.dimensions() != Dimensions::Scalar
            || !matches!(a.data_type(), DataType::U8 | DataType::U16 | DataType::U32)
        {
            return Err(format!(
                "indices: accessor {} is {:?} of {:?}, not unsigned scalars",
                a.index(),
                a.dimensions(),
                a.data_type()
            ));
        }
    }
    let reader = prim.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
    let positions: Vec<Vec3> =
        reader.read_positions().ok_or("the primitive has no POSITION attribute")?.map(Vec3::from).collect();
    let normals: Vec<Vec3> = reader.read_normals().map(|n| n.map(Vec3::from).collect()).unwrap_or_default();
    // glTF's v runs down the image; reflet's up.
    let uvs: Vec<Vec2> = reader
        .read_tex_coords(0)
        .map(|t| t.into_f32().map(|[u, v]| Vec2::new(u, 1.0 - v)).collect())
        .unwrap_or_default();
    let flat: Vec<u32> = match reader.read_indices() {
        Some(i) => i.into_u32().collect(),
        None => (0..positions.len() as u32).collect(),
    };
    if flat.len() % 3 != 0 {
        return Err(format!("{} indices do not make whole triangles", flat.len()));
    }
    let indices = flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    Ok(MeshData { positions, normals, uvs, indices })
}

/// Whether reading `a` stays inside its buffer view and buffer.
fn check_accessor(a: &gltf::Accessor, buffers: &[Vec<u8>]) -> Result<(), String> {
    if a.sparse().is_some() {
        return Err(format!("accessor {} is sparse, which reflet does not read", a.index()));
    }
    // glTF 2.0 requires count ≥ 1; gltf 1.4's reader computes `count - 1` and would wrap on zero.
    if a.count() == 0 {
        return Err(format!("accessor {} has count 0, where glTF requires at least one element", a.index()));
    }
    let Some(view) = a.view() else {
        return Err(format!("accessor {} has no buffer view", a.index()));
    };
    let buffer = &buffers[view.buffer().index()];
    let view_end = view.offset() + view.length();
    if view_end > buffer.len() {
        return Err(format!(
            "buffer view {} ends at byte {view_end}, past its buffer's {} bytes",
            view.index(),
            buffer.len()
        ));
    }
    let element = a.size();
    let stride = view.stride().unwrap_or(element);
    if stride < element {
        return Err(format!(
            "buffer view {} has a stride of {stride} bytes, less than its elements' {element}",
            view.index()
        ));
    }
    // Checked: a count read from the file may be anything.
    let needed = (a.count() - 1).checked_mul(stride).and_then(|n| n.checked_add(a.offset() + element));
    if needed.is_none_or(|needed| needed > view.length()) {
        return Err(format!(
            "accessor {} reads {} elements {stride} bytes apart from byte {} of buffer view {}, which holds {}",
            a.index(),
            a.count(),
            a.offset(),
            view.index(),
            view.length()
        ));
    }
    Ok(())
}

/// Decodes standard base64 (with or without padding); `None` on a bad character.
fn base64_decode(s: &str) -> Option<Vec<u8>> {
    let value = |c: u8| -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            _ => return None,
        } as u32)
    };
    let s = s.trim_end_matches('=').as_bytes();
    let mut out = Vec::with_capacity(s.len() * 3 / 4);
    for chunk in s.chunks(4) {
        let mut acc = 0u32;
        for (i, &c) in chunk.iter().enumerate() {
            acc |= value(c)? << (18 - 6 * i);
        }
        let bytes = acc.to_be_bytes();
        match chunk.len() {
            4 => out.extend(&bytes[1..4]),
            3 => out.extend(&bytes[1..3]),
            2 => out.push(bytes[1]),
            _ => return None,
        }
    }
    Some(out)
}

/// Undoes %XX escapes in a relative URI.
fn percent_decode(uri: &str) -> String {
    let b = uri.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%'
            && i + 2 < b.len()
            && let Some(v) = std::str::from_utf8(&b[i + 1..i + 3]).ok().and_then(|h| u8::from_str_radix(h, 16).ok())
        {
            out.push(v);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Writes glTF files, for tests: one mesh (positions, optional normals, u32 indices) placed by a node
/// with a translation under a parent node scaled by 2, a perspective camera and a point light.
pub mod write {
    use crate::geometry::MeshData;

    /// The buffer: positions, normals, indices.
    fn buffer(data: &MeshData) -> Vec<u8> {
        let mut b = Vec::new();
        data.positions.iter().for_each(|p| p.to_array().iter().for_each(|x| b.extend(x.to_le_bytes())));
        data.normals.iter().for_each(|p| p.to_array().iter().for_each(|x| b.extend(x.to_le_bytes())));
        data.indices.iter().flatten().for_each(|i| b.extend(i.to_le_bytes()));
        b
    }

    /// The JSON document; `uri` is the buffer's URI (`None` for a GLB's binary chunk).
    pub fn json(data: &MeshData, uri: Option<&str>, byte_length: usize) -> String {
        let n = data.positions.len();
        let (lo, hi) = data.positions.iter().fold(([f32::MAX; 3], [f32::MIN; 3]), |(lo, hi), p| {
            ([lo[0].min(p.x), lo[1].min(p.y), lo[2].min(p.z)], [hi[0].max(p.x), hi[1].max(p.y), hi[2].max(p.z)])
        });
        let pos_len = n * 12;
        let nrm_len = data.normals.len() * 12;
        let idx_len = data.indices.len() * 12;
        let uri = uri.map_or(String::new(), |u| format!(r#""uri": "{u}", "#));
        let normal_attr = if nrm_len > 0 { r#", "NORMAL": 1"# } else { "" };
        let index_accessor = if nrm_len > 0 { 2 } else { 1 };
        let mut views = format!(r#"{{"buffer": 0, "byteOffset": 0, "byteLength": {pos_len}}}"#);
        let mut accessors = format!(
            r#"{{"bufferView": 0, "componentType": 5126, "count": {n}, "type": "VEC3", "min": [{}, {}, {}], "max": [{}, {}, {}]}}"#,
            lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]
        );
        if nrm_len > 0 {
            views += &format!(r#", {{"buffer": 0, "byteOffset": {pos_len}, "byteLength": {nrm_len}}}"#);
            accessors += &format!(r#", {{"bufferView": 1, "componentType": 5126, "count": {n}, "type": "VEC3"}}"#);
        }
        views += &format!(r#", {{"buffer": 0, "byteOffset": {}, "byteLength": {idx_len}}}"#, pos_len + nrm_len);
        accessors += &format!(
            r#", {{"bufferView": {index_accessor}, "componentType": 5125, "count": {}, "type": "SCALAR"}}"#,
            data.indices.len() * 3
        );
        format!(
            r#"{{"asset": {{"version": "2.0"}}, "scene": 0,
 "extensionsUsed": ["KHR_lights_punctual"],
 "extensions": {{"KHR_lights_punctual": {{"lights": [{{"type": "point", "color": [1, 0.5, 0.25], "intensity": 40}}]}}}},
 "scenes": [{{"nodes": [0, 2, 3]}}],
 "nodes": [{{"scale": [2, 2, 2], "children": [1]}}, {{"mesh": 0, "translation": [1, 0, 0]}},
           {{"camera": 0, "translation": [0, 1, 10]}},
           {{"translation": [0, 5, 0], "extensions": {{"KHR_lights_punctual": {{"light": 0}}}}}}],
 "cameras": [{{"type": "perspective", "perspective": {{"yfov": 0.5, "znear": 0.1}}}}],
 "materials": [{{"name": "gold", "pbrMetallicRoughness": {{"baseColorFactor": [1, 0.8, 0.4, 1], "metallicFactor": 1, "roughnessFactor": 0.3}}}}],
 "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0{normal_attr}}}, "indices": {index_accessor}, "material": 0}}]}}],
 "buffers": [{{{uri}"byteLength": {byte_length}}}],
 "bufferViews": [{views}],
 "accessors": [{accessors}]}}"#
        )
    }

    /// A `.gltf` with its buffer in a separate `.bin` file: `(json, bin)`.
    pub fn gltf_with_bin(data: &MeshData, bin_name: &str) -> (String, Vec<u8>) {
        let b = buffer(data);
        (json(data, Some(bin_name), b.len()), b)
    }

    /// A `.glb`: header, JSON chunk, BIN chunk.
    pub fn glb(data: &MeshData) -> Vec<u8> {
        let mut bin = buffer(data);
        let mut json = json(data, None, bin.len()).into_bytes();
        while json.len() % 4 != 0 {
            json.push(b' ');
        }
        while bin.len() % 4 != 0 {
            bin.push(0);
        }
        let total = 12 + 8 + json.len() + 8 + bin.len();
        let mut out = Vec::with_capacity(total);
        out.extend(b"glTF");
        out.extend(2u32.to_le_bytes());
        out.extend((total as u32).to_le_bytes());
        out.extend((json.len() as u32).to_le_bytes());
        out.extend(b"JSON");
        out.extend(json);
        out.extend((bin.len() as u32).to_le_bytes());
        out.extend(b"BIN\0");
        out.extend(bin);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::mesh::generate;

    fn temp_dir(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("reflet-gltf-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn check_scene(imp: &Imported, triangles: usize) {
        assert_eq!(imp.meshes.len(), 1);
        let m = &imp.meshes[0];
        assert_eq!(m.mesh.triangle_count(), triangles);
        // Parent scale 2 times child translation (1, 0, 0): the mesh's origin lands at (2, 0, 0).
        let o = m.transform.transform_point3(Vec3::ZERO);
        assert!((o - Vec3::new(2.0, 0.0, 0.0)).length() < 1e-6, "{o}");
        assert!((m.transform.transform_vector3(Vec3::X) - Vec3::new(2.0, 0.0, 0.0)).length() < 1e-6);
        assert_eq!(imp.cameras.len(), 1);
        assert_eq!(imp.cameras[0].position, [0.0, 1.0, 10.0]);
        assert!((imp.cameras[0].fov_y - 0.5f32.to_degrees()).abs() < 1e-4);
        assert_eq!(imp.cameras[0].look_at, [0.0, 1.0, 9.0]);
        assert_eq!(
            imp.lights,
            vec![LightDesc::Point { position: [0.0, 5.0, 0.0], intensity: RgbDesc([40.0, 20.0, 10.0]) }]
        );
        let (name, mat) = &imp.materials[m.material.unwrap()];
        assert_eq!(name, "gold");
        assert_eq!(*mat, metallic_roughness([1.0, 0.8, 0.4], 1.0, 0.3));
    }

    #[test]
    fn gltf_glb_and_embedded_buffers_load_the_same_scene() {
        let dir = temp_dir("ok");
        let data = generate::icosphere(1);
        let (json, bin) = write::gltf_with_bin(&data, "ico.bin");
        std::fs::write(dir.join("ico.gltf"), &json).unwrap();
        std::fs::write(dir.join("ico.bin"), &bin).unwrap();
        check_scene(&import(&dir.join("ico.gltf")).unwrap(), 80);
        std::fs::write(dir.join("ico.glb"), write::glb(&data)).unwrap();
        check_scene(&import(&dir.join("ico.glb")).unwrap(), 80);
        // The same buffer as a base64 data URI.
        let b64 = base64_encode(&bin);
        let embedded =
            json.replace("\"uri\": \"ico.bin\"", &format!("\"uri\": \"data:application/octet-stream;base64,{b64}\""));
        std::fs::write(dir.join("embedded.gltf"), embedded).unwrap();
        let imp = import(&dir.join("embedded.gltf")).unwrap();
        check_scene(&imp, 80);
        assert!(imp.meshes[0].mesh.has_normals());
        // Without normals: the cube.
        std::fs::write(dir.join("cube.glb"), write::glb(&generate::cube())).unwrap();
        assert!(!import(&dir.join("cube.glb")).unwrap().meshes[0].mesh.has_normals());
    }

    #[test]
    fn bad_files_name_the_buffer_or_accessor() {
        let dir = temp_dir("bad");
        let data = generate::cube();
        let (json, bin) = write::gltf_with_bin(&data, "missing.bin");
        std::fs::write(dir.join("missing.gltf"), &json).unwrap();
        let e = import(&dir.join("missing.gltf")).unwrap_err();
        assert_eq!(e.place.as_deref(), Some("buffer 0"));
        assert!(e.message.contains("missing.bin") && e.message.contains("does not exist"), "{e}");
        // A buffer shorter than it says.
        let (json, _) = write::gltf_with_bin(&data, "short.bin");
        std::fs::write(dir.join("short.gltf"), &json).unwrap();
        std::fs::write(dir.join("short.bin"), &bin[..bin.len() - 8]).unwrap();
        let e = import(&dir.join("short.gltf")).unwrap_err();
        assert!(e.message.contains("declares"), "{e}");
        // An index past the vertices.
        let mut bad = data.clone();
        bad.indices[4][2] = 100;
        std::fs::write(dir.join("index.glb"), write::glb(&bad)).unwrap();
        let e = import(&dir.join("index.glb")).unwrap_err();
        assert_eq!(e.place.as_deref(), Some("mesh 0 primitive 0"));
        assert!(e.message.contains("vertex 100"), "{e}");
        // An accessor reading past its view.
        let json = json.replace(r#""count": 8, "type": "VEC3""#, r#""count": 9, "type": "VEC3""#);
        std::fs::write(dir.join("view.gltf"), json.replace("short.bin", "ok.bin")).unwrap();
        std::fs::write(dir.join("ok.bin"), &bin).unwrap();
        let e = import(&dir.join("view.gltf")).unwrap_err();
        assert!(e.message.contains("accessor 0 reads 9 elements 12 bytes apart"), "{e}");
        // No elements at all (glTF requires one), and more than any buffer holds.
        for (count, says) in [("0", "count 0"), ("4611686018427387904", "accessor 0 reads")] {
            let json = json.replace(r#""count": 9, "type": "VEC3""#, &format!(r#""count": {count}, "type": "VEC3""#));
            std::fs::write(dir.join("count.gltf"), json.replace("short.bin", "ok.bin")).unwrap();
            let e = import(&dir.join("count.gltf")).unwrap_err();
            assert!(e.message.contains(says), "count {count}: {e}");
        }
        // Not JSON at all; a truncated GLB.
        std::fs::write(dir.join("junk.gltf"), "{ nope").unwrap();
        assert!(import(&dir.join("junk.gltf")).unwrap_err().message.contains("not a valid glTF"));
        let glb = write::glb(&data);
        std::fs::write(dir.join("cut.glb"), &glb[..glb.len() / 2]).unwrap();
        assert!(import(&dir.join("cut.glb")).is_err());
    }

    #[test]
    fn material_textures_keep_their_samplers_and_other_coordinate_sets_are_dropped() {
        let json = r#"{"asset": {"version": "2.0"},
          "images": [{"uri": "a.png"}, {"uri": "b.png"}],
          "samplers": [{"wrapS": 33071, "wrapT": 33648, "magFilter": 9728}],
          "textures": [{"source": 0, "sampler": 0}, {"source": 1}],
          "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "baseColorFactor": [0.5, 1, 1, 1],
                            "metallicRoughnessTexture": {"index": 1, "texCoord": 1}, "roughnessFactor": 0.25},
                         "normalTexture": {"index": 1, "scale": 2}}]}"#;
        let gltf = gltf::Gltf::from_slice(json.as_bytes()).unwrap();
        let images = ["a.png".to_owned(), "b.png".to_owned()];
        let mut warnings = Vec::new();
        let m = material(&gltf.materials().next().unwrap(), &images, &mut |w| warnings.push(w));
        let MaterialDesc::MetalRough { base_color, metallic, roughness, normal_map, .. } = m else { panic!("{m:?}") };
        assert_eq!(
            base_color,
            ColourDesc::Texture(TextureDesc::Image {
                file: "a.png".into(),
                wrap: WrapDesc([WrapModeDesc::Clamp, WrapModeDesc::Mirror]),
                filter: FilterDesc::Nearest,
                scale: UvScaleDesc::default(),
                offset: [0.0; 2],
                encoding: Some(EncodingDesc::Srgb),
                channel: None,
                factor: Some(RgbDesc([0.5, 1.0, 1.0])),
            })
        );
        // The metallic-roughness texture reads TEXCOORD_1: dropped, the factors stay.
        assert_eq!((metallic, roughness), (ScalarDesc::Constant(1.0), ScalarDesc::Constant(0.25)));
        assert!(warnings.len() == 1 && warnings[0].contains("TEXCOORD_1"), "{warnings:?}");
        let n = normal_map.unwrap();
        assert_eq!((n.file.as_str(), n.strength, n.filter), ("b.png", 2.0, FilterDesc::Bilinear));
    }

    #[test]
    fn base64_round_trips() {
        for n in 0..10 {
            let data: Vec<u8> = (0..n).map(|i| (i * 37 + 11) as u8).collect();
            assert_eq!(base64_decode(&base64_encode(&data)).unwrap(), data);
        }
        assert_eq!(base64_decode("aGVsbG8=").unwrap(), b"hello");
        assert!(base64_decode("a*b=").is_none());
        assert_eq!(percent_decode("my%20file.bin"), "my file.bin");
    }

    fn base64_encode(data: &[u8]) -> String {
        const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let mut s = String::new();
        for c in data.chunks(3) {
            let v = (u32::from(c[0]) << 16)
                | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
                | u32::from(*c.get(2).unwrap_or(&0));
            for i in 0..=c.len() {
                s.push(A[(v >> (18 - 6 * i) & 63) as usize] as char);
            }
        }
        while s.len() % 4 != 0 {
            s.push('=');
        }
        s
    }
}
