//! Description → runtime scene: every value is validated once here, with an error that names it.

use super::desc::*;
use super::error::{BuildError, FieldPath, closest};
use super::import::{self, Imported};
use super::textures::{Bounds, Origin, TextureContext, TextureLoader};
use super::{GeometryStats, Object, Scene, TopLevel};
use crate::bsdf::fresnel::{METALS, metal};
use crate::bsdf::{Bsdf, Fresnel, Geometry, Lambert, SpecularForm};
use crate::camera::Camera;
use crate::color::Rgb;
use crate::film::Display;
use crate::geometry::{Disk, Mesh, Plane, Quad, Shape, Sphere, Transform, Triangle, cylinder};
use crate::io::{InputError, Inputs};
use crate::light::{
    AreaLight, DirectionalLight, EnvironmentImage, EnvironmentLight, EnvironmentMap, Light, PointLight, SpotLight,
};
use crate::material::{FresnelTemplate, Material, Template};
use crate::pixel_filter::PixelFilter;
use crate::sampling::SamplerKind;
use crate::settings::{Integrator, PathSettings, RenderSettings, Strategy};
use crate::texture::Texture;
use glam::{Affine3A, Mat4, Vec3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// The largest image side accepted, in pixels.
pub const MAX_SIDE: u32 = 65_536;
/// The largest image accepted, in pixels (8192², about 2.4 GB of film).
pub const MAX_PIXELS: u64 = 1 << 26;
/// The largest sample count per pixel accepted.
pub const MAX_SPP: u32 = 1 << 20;
/// The largest number of samples per shading point of an area light.
pub const MAX_LIGHT_SAMPLES: u32 = 4096;

type Result<T> = std::result::Result<T, BuildError>;

/// Validates `desc` and builds the scene it describes and its render settings; files it names
/// (meshes, environment maps) are looked for relative to the current directory.
pub fn build(desc: &SceneDesc) -> Result<(Scene, RenderSettings)> {
    build_in(desc, Path::new("."))
}

/// Validates `desc` and builds the scene it describes and its render settings; files it names are
/// looked for relative to `base_dir` (the scene file's folder), and must lie inside it.
pub fn build_in(desc: &SceneDesc, base_dir: &Path) -> Result<(Scene, RenderSettings)> {
    build_with(desc, base_dir, &Inputs::new(base_dir), &mut Assets::default())
}

/// A mesh or scene file imported by an earlier build, kept for the next one while its bytes stay the same.
struct LoadedFile {
    /// The hash of its bytes when it was imported.
    bytes_hash: u64,
    imported: Arc<Imported>,
    /// The files the import read besides it (an OBJ's MTL files): the inputs of every build that
    /// reuses it, though that build does not read them.
    also_read: Vec<crate::io::FileId>,
}

/// What builds read from files, kept from one build to the next so that rebuilding an edited
/// description ([`super::params`]) reuses every mesh, texture and environment image whose bytes have not
/// changed: each file is still read (its bytes are part of the scene's content hash, and a file edited on
/// disk is noticed), but not parsed, decoded or given a BVH again.
#[derive(Default)]
pub struct Assets {
    /// Imported mesh files by canonical path, with the hash of their bytes.
    meshes: HashMap<PathBuf, LoadedFile>,
    /// Decoded texture images.
    textures: TextureLoader,
    /// Environment images by path, with the hash of their bytes.
    environments: EnvironmentCache,
    /// What the last build folded into the content hash from files, for [`super::params`]'s in-place
    /// updates (which read no file): the mesh files' and the textures' hashes.
    pub(super) last_file_hashes: Option<(u64, u64)>,
}

impl std::fmt::Debug for Assets {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.debug_struct("Assets")
            .field("meshes", &self.meshes.len())
            .field("environments", &self.environments.len())
            .finish_non_exhaustive()
    }
}

/// The 64-bit FNV-1a hash of `bytes`.
fn bytes_hash(bytes: &[u8]) -> u64 {
    let mut h = super::ContentHasher::default();
    h.write(bytes);
    h.finish()
}

/// As [`build_in`], every file read through `inputs` ([`crate::io`]: inside the scene's folder unless
/// allowed outside, regular files only, counted in the memory budget, remembered), reusing (and adding
/// to) the files already read into `assets`. One stage after the other: the render settings and the
/// camera, the materials, the objects (and the files they name), the lights (emitting objects, then the
/// light list), and last the top level, the statistics and the content hash.
pub fn build_with(
    desc: &SceneDesc,
    base_dir: &Path,
    inputs: &Inputs,
    assets: &mut Assets,
) -> Result<(Scene, RenderSettings)> {
    let settings = render_settings(&desc.render)?;
    let camera = camera(&desc.camera, &settings)?;
    let background = colour(&FieldPath::key("render").at("background"), desc.render.background, None)?;
    assets.last_file_hashes = None;
    let Assets { meshes, textures, environments, last_file_hashes } = assets;
    textures.start_build();
    let mut b = Builder::new(desc, base_dir, inputs, camera, textures, meshes, environments);
    b.materials()?;
    b.objects(&settings)?;
    b.emitting_objects()?;
    b.lights()?;
    let (mut scene, file_hashes) = b.finish(background);
    *last_file_hashes = Some(file_hashes);
    scene.warnings.extend(super::advice::warnings(&scene, &settings));
    Ok((scene, settings))
}

/// The state a scene is built in, stage by stage ([`build_with`]).
struct Builder<'a> {
    desc: &'a SceneDesc,
    base_dir: &'a Path,
    inputs: &'a Inputs,
    camera: Camera,
    textures: &'a mut TextureLoader,
    environments: &'a mut EnvironmentCache,
    materials: Vec<Material>,
    /// The scene's materials by name.
    by_name: HashMap<&'a str, u32>,
    /// The emission (and two-sidedness) of each of the scene's materials, by index (the materials of mesh
    /// files emit nothing).
    material_emission: Vec<(Option<Rgb>, Option<bool>)>,
    /// The material of meshes that name none, added when first needed.
    default_material: Option<u32>,
    files: Files<'a>,
    objects: Vec<Object>,
    /// The runtime objects each description object became (one shape, or the meshes of a file).
    made: Vec<std::ops::Range<usize>>,
    /// The lights of mesh files that asked for theirs, each with the place that asked.
    file_lights: Vec<(FieldPath, LightDesc)>,
    lights: Vec<Light>,
    environment: Option<u32>,
    warnings: Vec<String>,
    started: Instant,
}

impl<'a> Builder<'a> {
    fn new(
        desc: &'a SceneDesc,
        base_dir: &'a Path,
        inputs: &'a Inputs,
        camera: Camera,
        textures: &'a mut TextureLoader,
        meshes: &'a mut HashMap<PathBuf, LoadedFile>,
        environments: &'a mut EnvironmentCache,
    ) -> Self {
        Builder {
            desc,
            base_dir,
            inputs,
            camera,
            textures,
            environments,
            materials: Vec::with_capacity(desc.materials.len()),
            by_name: HashMap::new(),
            material_emission: Vec::with_capacity(desc.materials.len()),
            default_material: None,
            files: Files {
                loaded: meshes,
                this_build: HashMap::new(),
                derived: HashMap::new(),
                warnings: Vec::new(),
                stats: GeometryStats::default(),
                content: super::ContentHasher::default(),
            },
            objects: Vec::with_capacity(desc.objects.len()),
            made: Vec::with_capacity(desc.objects.len()),
            file_lights: Vec::new(),
            lights: Vec::with_capacity(desc.lights.len()),
            environment: None,
            warnings: Vec::new(),
            started: Instant::now(),
        }
    }

    /// The scene's `[materials]`, with their textures read.
    fn materials(&mut self) -> Result<()> {
        for (name, m) in &self.desc.materials {
            let path = FieldPath::key("materials").at(name);
            self.by_name.insert(name.as_str(), self.materials.len() as u32);
            let mut context = TextureContext::new(self.textures, Origin::scene(self.base_dir, self.inputs));
            let mut material = scene_material(name.clone(), &path, &m.model, &mut context)?;
            if m.sides == SidesDesc::Front {
                if material.bsdf.transmits() {
                    return Err(BuildError::new(
                        path.at("sides"),
                        format!("material `{name}` transmits light, so both its sides matter"),
                        "remove sides = \"front\": glass tells inside from outside by the shape's normal",
                    ));
                }
                material.front_only = true;
            }
            self.materials.push(material);
            if m.emission.is_none() && m.two_sided.is_some() {
                return Err(not_emitting(path.at("two_sided"), &format!("material `{name}`")));
            }
            let emission = m.emission.map(|e| colour(&path.at("emission"), e, None)).transpose()?;
            self.material_emission.push((emission, m.two_sided));
        }
        Ok(())
    }

    /// The `[[objects]]`: shapes, and the meshes (and cameras and lights, if asked) of the files named.
    fn objects(&mut self, settings: &RenderSettings) -> Result<()> {
        self.started = Instant::now();
        for (i, o) in self.desc.objects.iter().enumerate() {
            self.made.push(self.objects.len()..self.objects.len());
            let path = FieldPath::key("objects").index(i);
            let placed = match &o.transform {
                Some(t) => Some(transform(&path.at("transform"), t)?),
                None => None,
            };
            let named = match &o.material {
                Some(name) => Some(material_by_name(self.desc, &self.by_name, &path, i, name)?),
                None => None,
            };
            match &o.shape {
                ShapeDesc::Mesh { file, index, normals, flip_normals } => {
                    let options = MeshOptions { index: *index, normals: *normals, flip: *flip_normals };
                    self.file(&path, file, placed, named, false, None, options)?
                }
                ShapeDesc::GltfScene { file, lights, camera } => {
                    self.file(&path, file, placed, named, *lights, camera.then_some(settings), MeshOptions::default())?
                }
                other => {
                    let shape = shape(&path.at("shape"), other)?;
                    let Some(material) = named else {
                        return Err(BuildError::new(
                            path.clone(),
                            format!("object {i} has no material"),
                            "add material = \"NAME\" naming a [materials.NAME] table",
                        ));
                    };
                    let transform = placed.map(|m| checked_transform(&path.at("transform"), m)).transpose()?.flatten();
                    self.objects.push(Object { shape, transform, material, light: None });
                }
            }
            self.made[i].end = self.objects.len();
        }
        Ok(())
    }

    /// The meshes of the mesh file `file` of the object at `path`, placed by `placed`, of material
    /// `named` (else the file's own), as `options` ask; its lights when `lights`, its camera when
    /// `camera` gives the settings to frame it for.
    #[allow(clippy::too_many_arguments)]
    fn file(
        &mut self,
        path: &FieldPath,
        file: &str,
        placed: Option<Affine3A>,
        named: Option<u32>,
        lights: bool,
        camera: Option<&RenderSettings>,
        options: MeshOptions,
    ) -> Result<()> {
        let file_path = path.at("shape").at("file");
        let (mut imported, offset) =
            self.files.load(&file_path, self.base_dir, self.inputs, file, &mut self.materials, self.textures)?;
        if options != MeshOptions::default() {
            imported = self.files.with_options(&path.at("shape"), &imported, file, options)?;
        }
        let object_matrix = placed.unwrap_or(Affine3A::IDENTITY);
        for m in &imported.meshes {
            let material = match (named, m.material) {
                (Some(n), _) => n,
                (None, Some(k)) => offset + k as u32,
                (None, None) => *self.default_material.get_or_insert_with(|| {
                    self.materials
                        .push(Material::new("<default grey>", Bsdf::Lambert(Lambert { reflectance: Rgb::splat(0.5) })));
                    self.materials.len() as u32 - 1
                }),
            };
            // Without texture coordinates, a texture would be spread over each triangle by its
            // barycentrics: certainly not what the file or the scene meant.
            let m_name = &self.materials[material as usize].name;
            if self.materials[material as usize].textures.is_some() && !m.mesh.has_uvs() {
                let (at, whose) = match named {
                    Some(_) => (path.at("material"), format!("material `{m_name}`")),
                    None => (file_path.clone(), format!("its material `{m_name}`")),
                };
                return Err(BuildError::new(
                    at,
                    format!(
                        "{file}: mesh `{}` has no texture coordinates, so {whose} has nowhere to put its textures",
                        m.name
                    ),
                    "export the mesh with texture coordinates (UVs), or give this object a material without textures",
                ));
            }
            let transform = checked_transform(&path.at("transform"), object_matrix * m.transform)?;
            self.objects.push(Object { shape: Shape::Mesh(m.mesh.clone()), transform, material, light: None });
        }
        if lights {
            for l in &imported.lights {
                self.file_lights.push((file_path.clone(), moved_light(l, &object_matrix)));
            }
        }
        if let Some(settings) = camera {
            let Some(c) = imported.cameras.first() else {
                return Err(BuildError::new(
                    path.at("shape").at("camera"),
                    format!("{file} has no perspective camera"),
                    "set camera = false and use the scene's [camera]",
                ));
            };
            let moved = CameraDesc {
                position: object_matrix.transform_point3(Vec3::from(c.position)).to_array(),
                look_at: object_matrix.transform_point3(Vec3::from(c.look_at)).to_array(),
                up: object_matrix.transform_vector3(Vec3::from(c.up)).to_array(),
                fov_y: c.fov_y,
            };
            self.camera =
                self::camera(&moved, settings).map_err(|e| BuildError::new(file_path.clone(), e.message, e.help))?;
        }
        Ok(())
    }

    /// Emitting objects become area lights whose surface is the object itself: the object's own
    /// emission, or else its material's.
    fn emitting_objects(&mut self) -> Result<()> {
        for (i, o) in self.desc.objects.iter().enumerate() {
            let path = FieldPath::key("objects").index(i);
            let named = o.material.as_deref().and_then(|n| self.by_name.get(n).copied());
            let from_material = named.and_then(|m| {
                let (emission, two_sided) = self.material_emission[m as usize];
                emission.map(|e| (e, two_sided))
            });
            let (radiance, material_two_sided, key) = match (o.emission, from_material) {
                (Some(e), m) => (colour(&path.at("emission"), e, None)?, m.and_then(|m| m.1), "emission"),
                (None, Some((radiance, two_sided))) => (radiance, two_sided, "material"),
                (None, None) => {
                    if o.two_sided.is_some() {
                        return Err(not_emitting(path.at("two_sided"), &format!("object {i}")));
                    }
                    continue;
                }
            };
            let two_sided = o.two_sided.or(material_two_sided).unwrap_or(false);
            if radiance == Rgb::ZERO {
                continue;
            }
            for k in self.made[i].clone() {
                let object = &self.objects[k];
                let Some(area) = AreaLight::new(object.shape.clone(), object.transform, radiance, 1, two_sided) else {
                    let why = if key == "material" {
                        format!(
                            "object {i} is an infinite plane, and its material `{}` emits",
                            o.material.as_deref().unwrap_or("")
                        )
                    } else {
                        format!("object {i} is an infinite plane, which cannot emit")
                    };
                    return Err(BuildError::new(
                        path.at(key),
                        why,
                        "an infinite plane cannot be sampled as a light: use a quad or disk of the size needed (or a material without emission)",
                    ));
                };
                self.objects[k].light = Some(self.lights.len() as u32);
                self.lights.push(Light::Area(area));
            }
        }
        Ok(())
    }

    /// The `[[lights]]` (an area light is also a surface camera rays see), then the mesh files' lights.
    fn lights(&mut self) -> Result<()> {
        for (i, l) in self.desc.lights.iter().enumerate() {
            let path = FieldPath::key("lights").index(i);
            let light = light(&path, l, self.base_dir, self.inputs, self.environments)?;
            match &light {
                Light::Area(a) => {
                    // The emitter is also a surface that camera rays can see; it reflects nothing.
                    let black = self.materials.len() as u32;
                    self.materials
                        .push(Material::new(format!("<light {i}>"), Bsdf::Lambert(Lambert { reflectance: Rgb::ZERO })));
                    self.objects.push(Object {
                        shape: a.shape.clone(),
                        transform: None,
                        material: black,
                        light: Some(self.lights.len() as u32),
                    });
                }
                Light::Environment(_) if self.environment.is_some() => {
                    return Err(BuildError::new(
                        path.at("type"),
                        "a scene has at most one environment light",
                        "merge the environments into one map",
                    ));
                }
                Light::Environment(_) => self.environment = Some(self.lights.len() as u32),
                _ => {}
            }
            self.lights.push(light);
        }
        for (path, l) in &self.file_lights {
            match light(path, l, self.base_dir, self.inputs, self.environments) {
                Ok(light) => self.lights.push(light),
                Err(e) => self.warnings.push(format!("{path}: a light of the file is skipped: {}", e.message)),
            }
        }
        Ok(())
    }

    /// The scene, with `background` for the rays that leave it: its top level, geometry statistics,
    /// content hash and light selection; and what the files read added to the hash ([`scene_hash`]).
    fn finish(self, background: Rgb) -> (Scene, (u64, u64)) {
        let top_level = TopLevel::build(&self.objects);
        let mut geometry_stats = self.files.stats;
        geometry_stats.instanced_triangles =
            self.objects.iter().map(|o| if let Shape::Mesh(m) = &o.shape { m.triangle_count() } else { 0 }).sum();
        let top = top_level.bvh_stats();
        geometry_stats.bvh_nodes += top.nodes;
        geometry_stats.shape_blocks = top_level.block_count();
        geometry_stats.bytes += top.bytes;
        geometry_stats.build_seconds = self.started.elapsed().as_secs_f64();

        let file_hashes = (self.files.content.finish(), self.textures.content.finish());
        let content_hash = scene_hash(self.desc, file_hashes, &self.lights);

        let mut warnings = self.files.warnings;
        warnings.append(&mut self.textures.warnings);
        warnings.extend(self.warnings);
        let needs_uv = self.materials.iter().any(Material::is_textured);
        let scene = Scene {
            camera: self.camera,
            background,
            objects: self.objects,
            materials: self.materials,
            lights: self.lights,
            environment: self.environment,
            light_selection: None,
            info: self.desc.info.clone(),
            top_level,
            warnings,
            geometry_stats,
            needs_uv,
            content_hash,
            inputs: Vec::new(),
        };
        (scene.with_light_selection(), file_hashes)
    }
}

/// The content hash of a scene built from `desc` ([`super::content_hash`]'s records): the description,
/// then what the files it names hold — the mesh files' records and the texture images' bytes
/// (`file_hashes`, as [`Builder::finish`] hashed them while reading), the environment images' texels.
pub(super) fn scene_hash(desc: &SceneDesc, file_hashes: (u64, u64), lights: &[Light]) -> u64 {
    let (files, images) = file_hashes;
    let mut hash = super::content_hasher(desc);
    hash.record("files", &[&files.to_le_bytes()]);
    hash.record("images", &[&images.to_le_bytes()]);
    for light in lights {
        if let Light::Environment(EnvironmentLight { map: EnvironmentMap::Image(image), .. }) = light {
            let (w, h) = image.size();
            let texels: Vec<u8> = image.texels().iter().flat_map(|t| t.to_array()).flat_map(f32::to_le_bytes).collect();
            hash.record("environment", &[&(w as u64).to_le_bytes(), &(h as u64).to_le_bytes(), &texels]);
        }
    }
    hash.finish()
}

/// What `[render]` builds: the settings (with the integrator) and the background.
pub(super) struct RenderParts {
    pub settings: RenderSettings,
    pub background: Rgb,
}

/// Validates `[render]` as [`build_in`] does.
pub(super) fn render_parts(r: &RenderDesc) -> Result<RenderParts> {
    Ok(RenderParts {
        settings: render_settings(r)?,
        background: colour(&FieldPath::key("render").at("background"), r.background, None)?,
    })
}

/// Validates `[camera]` as [`build_in`] does.
pub(super) fn camera_of(c: &CameraDesc, s: &RenderSettings) -> Result<Camera> {
    camera(c, s)
}

/// A scene's material without textures or normal map, as [`build_in`] builds it.
pub(super) fn constant_material(name: &str, path: &FieldPath, m: &MaterialDesc) -> Result<Material> {
    scene_material(name.to_owned(), path, m, &mut TextureContext::constants_only())
}

fn integrator(i: &IntegratorDesc) -> Result<Integrator> {
    let path = FieldPath::key("render").at("integrator");
    Ok(match *i {
        IntegratorDesc::Direct => Integrator::Direct,
        IntegratorDesc::Path { max_depth, rr_depth, strategy, clamp_biased } => {
            if max_depth == 0 || max_depth > 1024 {
                return Err(BuildError::new(
                    path.at("max_depth"),
                    format!("max_depth = {max_depth} is out of range"),
                    "give the longest path in segments, 1 … 1024 (1 is direct lighting)",
                ));
            }
            if let Some(c) = clamp_biased
                && !(c.is_finite() && c > 0.0)
            {
                return Err(BuildError::new(
                    path.at("clamp_biased"),
                    format!("clamp_biased = {c} must be positive"),
                    "remove it (the default, unbiased) or give the largest contribution a path may make",
                ));
            }
            Integrator::Path(PathSettings {
                max_depth,
                rr_depth,
                strategy: match strategy {
                    StrategyDesc::Mis => Strategy::Mis,
                    StrategyDesc::Light => Strategy::LightOnly,
                    StrategyDesc::Bsdf => Strategy::BsdfOnly,
                },
                clamp: clamp_biased,
            })
        }
    })
}

fn material_by_name(
    desc: &SceneDesc,
    by_name: &HashMap<&str, u32>,
    path: &FieldPath,
    i: usize,
    name: &str,
) -> Result<u32> {
    if let Some(&m) = by_name.get(name) {
        return Ok(m);
    }
    let help = match closest(name, desc.materials.keys().map(String::as_str)) {
        Some(near) => format!("did you mean `{near}`?"),
        None if desc.materials.is_empty() => "add a [materials.NAME] table".to_owned(),
        None => format!(
            "define [materials.{}] or use one of: {}",
            name,
            desc.materials.keys().cloned().collect::<Vec<_>>().join(", ")
        ),
    };
    Err(BuildError::new(
        path.at("material"),
        format!("object {i} uses material `{name}`, which the scene does not define"),
        help,
    ))
}

/// What a `type = "mesh"` object asks of its file's meshes beyond reading them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
struct MeshOptions {
    index: Option<u32>,
    normals: MeshNormalsDesc,
    flip: bool,
}

/// Mesh files read by one build, each once: the same file named twice is instanced, not copied.
struct Files<'a> {
    /// Every file imported by this build or an earlier one, with the hash of its bytes.
    loaded: &'a mut HashMap<PathBuf, LoadedFile>,
    /// The files of this build, with the index of their first material.
    this_build: HashMap<PathBuf, (Arc<Imported>, u32)>,
    /// Meshes derived from a file's by [`MeshOptions`], by the file's imported meshes and the options.
    derived: HashMap<(usize, MeshOptions), Arc<Imported>>,
    warnings: Vec<String>,
    stats: GeometryStats,
    /// The bytes of every mesh file read, in the order first read, for the scene's content hash.
    content: super::ContentHasher,
}

impl Files<'_> {
    /// The file's meshes as `options` ask: one of them, with other normals or turned around.
    fn with_options(
        &mut self,
        path: &FieldPath,
        imported: &Arc<Imported>,
        file: &str,
        options: MeshOptions,
    ) -> Result<Arc<Imported>> {
        let key = (Arc::as_ptr(imported) as usize, options);
        if let Some(d) = self.derived.get(&key) {
            return Ok(d.clone());
        }
        let mut meshes = imported.meshes.clone();
        if let Some(i) = options.index {
            let count = meshes.len();
            if i as usize >= count {
                return Err(BuildError::new(
                    path.at("index"),
                    format!("{file} holds {count} mesh(es), so there is no mesh {i}"),
                    format!("give an index from 0 to {}", count.saturating_sub(1)),
                ));
            }
            meshes = vec![meshes.swap_remove(i as usize)];
        }
        if options.normals != MeshNormalsDesc::File || options.flip {
            for m in &mut meshes {
                let mut data = m.mesh.to_data();
                match options.normals {
                    MeshNormalsDesc::File => {}
                    MeshNormalsDesc::Flat => crate::geometry::mesh_normals::flatten(&mut data),
                    MeshNormalsDesc::Smooth => crate::geometry::mesh_normals::smooth(&mut data),
                }
                if options.flip {
                    crate::geometry::mesh_normals::flip(&mut data);
                }
                let mesh = crate::geometry::Mesh::new(data)
                    .map_err(|e| BuildError::new(path.at("file"), format!("{file}: {}", e.message), "fix the file"))?;
                m.mesh = Arc::new(mesh);
            }
        }
        let derived = Arc::new(Imported { meshes, ..(**imported).clone() });
        self.derived.insert(key, derived.clone());
        Ok(derived)
    }

    /// The file's contents and the index of its first material in `materials` (added on first load).
    fn load(
        &mut self,
        path: &FieldPath,
        base_dir: &Path,
        inputs: &Inputs,
        file: &str,
        materials: &mut Vec<Material>,
        textures: &mut TextureLoader,
    ) -> Result<(Arc<Imported>, u32)> {
        let full = match inputs.resolve(base_dir, Path::new(file)) {
            Ok(full) => full,
            // Reported by the importer below, with the help for a missing file.
            Err(InputError::NotFound { path }) => path,
            Err(e) => return Err(BuildError::new(path.clone(), e.to_string(), e.help())),
        };
        let key = full.canonicalize().unwrap_or_else(|_| full.clone());
        if let Some((imported, offset)) = self.this_build.get(&key) {
            return Ok((imported.clone(), *offset));
        }
        // A file imported by an earlier build is reused if its bytes have not changed (the files it
        // names, an OBJ's MTL say, are not compared: edit the mesh file, or load the scene again).
        let bytes = inputs.read(&full).ok();
        let bytes_now = bytes.as_deref().map(bytes_hash);
        let imported = match self.loaded.get(&key) {
            Some(loaded) if Some(loaded.bytes_hash) == bytes_now => {
                // What the import read is still this scene's input: no output may replace it.
                for id in &loaded.also_read {
                    inputs.remember(id.clone());
                }
                loaded.imported.clone()
            }
            _ => {
                let read_before = inputs.files_read().len();
                let imported = Arc::new(import::import_in(&full, inputs).map_err(|e| {
                    let help = if e.message.contains("does not exist") && e.place.is_none() {
                        format!(
                            "put the file at {}, or change `file` (a path relative to the scene file's folder, {})",
                            full.display(),
                            base_dir.display()
                        )
                    } else {
                        "fix or re-export the file".to_owned()
                    };
                    BuildError::new(path.clone(), e.to_string(), help)
                })?);
                if let Some(h) = bytes_now {
                    let also_read = inputs.files_read().split_off(read_before);
                    self.loaded
                        .insert(key.clone(), LoadedFile { bytes_hash: h, imported: imported.clone(), also_read });
                }
                imported
            }
        };
        // The file is part of the scene: resuming a checkpoint against an edited mesh is refused. Its bytes,
        // and the values read from it, which cover what it names (an MTL file, glTF buffers).
        if let Some(bytes) = &bytes {
            self.content.record("file", &[&(file.len() as u64).to_le_bytes(), file.as_bytes(), bytes]);
        }
        for m in &imported.meshes {
            let mut values = Vec::new();
            m.mesh.write_content(&mut values);
            self.content.record("mesh", &[&values]);
        }
        for (name, bytes) in &imported.images {
            self.content.record("embedded image", &[&(name.len() as u64).to_le_bytes(), name.as_bytes(), bytes]);
        }
        for (name, m) in &imported.materials {
            let json = serde_json::to_vec(m).expect("a description always serialises");
            self.content.record("material", &[&(name.len() as u64).to_le_bytes(), name.as_bytes(), &json]);
        }
        let offset = materials.len() as u32;
        // The file's materials name their textures relative to the file's own folder.
        let file_dir = full.parent().unwrap_or(Path::new("."));
        let dir_name = format!("{file}'s folder");
        let origin = Origin {
            dir: file_dir,
            dir_name: &dir_name,
            embedded: Some((&key, &imported.images)),
            imported: true,
            inputs,
        };
        for (k, (name, m)) in imported.materials.iter().enumerate() {
            let mut context = TextureContext::new(textures, origin);
            let material = scene_material(format!("{file}#{name}"), &path.index(k), m, &mut context).map_err(|e| {
                // The field inside the material, if the error names one (`reflectance`, `normal_map`).
                let field = FieldPath(e.path.0.iter().skip(path.0.len() + 1).cloned().collect());
                let field = if field.0.is_empty() { String::new() } else { format!("{field}: ") };
                BuildError::new(path.clone(), format!("{file}: material `{name}`: {field}{}", e.message), e.help)
            })?;
            materials.push(material);
        }
        self.warnings.extend(imported.warnings.iter().cloned());
        let mut seen = std::collections::HashSet::new();
        for m in &imported.meshes {
            if seen.insert(Arc::as_ptr(&m.mesh)) {
                self.stats.meshes += 1;
                self.stats.triangles += m.mesh.triangle_count();
                let bvh = m.mesh.bvh_stats();
                self.stats.bvh_nodes += bvh.nodes;
                self.stats.duplicate_triangles += bvh.duplicates;
                self.stats.degenerate_triangles += bvh.degenerate;
                self.stats.bytes += m.mesh.bytes();
            }
        }
        self.this_build.insert(key, (imported.clone(), offset));
        Ok((imported, offset))
    }
}

/// `transform = { .. }` as an affine matrix: scale, then rotate, then translate; or the matrix.
fn transform(path: &FieldPath, t: &TransformDesc) -> Result<Affine3A> {
    if let Some(m) = t.matrix {
        if t.translate.is_some() || t.rotate.is_some() || t.scale.is_some() {
            return Err(BuildError::new(
                path.at("matrix"),
                "a transform takes either a matrix or translate/rotate/scale, not both",
                "fold the other parts into the matrix, or drop the matrix",
            ));
        }
        if !m.iter().flatten().all(|x| x.is_finite()) {
            return Err(BuildError::new(path.at("matrix"), "the matrix is not finite", "use finite numbers"));
        }
        if m[3] != [0.0, 0.0, 0.0, 1.0] {
            return Err(BuildError::new(
                path.at("matrix"),
                format!("the last row {:?} is not [0, 0, 0, 1], so the matrix is not affine", m[3]),
                "give an affine matrix row by row, the translation in the last column",
            ));
        }
        return Ok(Affine3A::from_mat4(Mat4::from_cols_array_2d(&m).transpose()));
    }
    let mut out = Affine3A::IDENTITY;
    if let Some(ScaleDesc(s)) = t.scale {
        let s = Vec3::from(s);
        if !s.is_finite() || s.min_element().abs() == 0.0 || s.x * s.y * s.z == 0.0 {
            return Err(BuildError::new(
                path.at("scale"),
                format!("scale [{}, {}, {}] is zero or not finite", s.x, s.y, s.z),
                "give non-zero, finite factors (negative ones mirror)",
            ));
        }
        out = Affine3A::from_scale(s);
    }
    if let Some(r) = &t.rotate {
        let axis = direction(&path.at("rotate").at("axis"), r.axis)?;
        if !r.degrees.is_finite() {
            return Err(BuildError::new(
                path.at("rotate").at("degrees"),
                "the angle is not finite",
                "give degrees, e.g. 30",
            ));
        }
        out = Affine3A::from_axis_angle(axis, r.degrees.to_radians()) * out;
    }
    if let Some(tr) = t.translate {
        out = Affine3A::from_translation(point(&path.at("translate"), tr)?) * out;
    }
    Ok(out)
}

/// The runtime transform of `m`, `None` for the identity.
fn checked_transform(path: &FieldPath, m: Affine3A) -> Result<Option<Transform>> {
    if m == Affine3A::IDENTITY {
        return Ok(None);
    }
    Transform::new(m).map(Some).ok_or_else(|| {
        BuildError::new(path.clone(), "the transform is singular (it flattens the shape)", "use non-zero scale factors")
    })
}

/// A light of an imported file, moved by the object's transform.
fn moved_light(l: &LightDesc, m: &Affine3A) -> LightDesc {
    let p = |v: Vec3Desc| m.transform_point3(Vec3::from(v)).to_array();
    let d = |v: Vec3Desc| m.transform_vector3(Vec3::from(v)).to_array();
    match l.clone() {
        LightDesc::Point { position, intensity } => LightDesc::Point { position: p(position), intensity },
        LightDesc::Spot { position, direction, intensity, inner_angle, outer_angle } => {
            LightDesc::Spot { position: p(position), direction: d(direction), intensity, inner_angle, outer_angle }
        }
        LightDesc::Directional { direction, irradiance } => {
            LightDesc::Directional { direction: d(direction), irradiance }
        }
        other => other,
    }
}

fn render_settings(r: &RenderDesc) -> Result<RenderSettings> {
    let path = FieldPath::key("render");
    for (key, v) in [("width", r.width), ("height", r.height)] {
        if v == 0 || v > MAX_SIDE {
            return Err(BuildError::new(
                path.at(key),
                format!("{key} = {v} is out of range"),
                format!("give a {key} between 1 and {MAX_SIDE} pixels"),
            ));
        }
    }
    let pixels = u64::from(r.width) * u64::from(r.height);
    if pixels > MAX_PIXELS {
        return Err(BuildError::new(
            path.at("width"),
            format!(
                "{} × {} = {pixels} pixels is more than the {MAX_PIXELS} reflet renders in one image",
                r.width, r.height
            ),
            "render a smaller image",
        ));
    }
    if r.spp == 0 || r.spp > MAX_SPP {
        return Err(BuildError::new(
            path.at("spp"),
            format!("spp = {} is out of range", r.spp),
            format!("give between 1 and {MAX_SPP} samples per pixel"),
        ));
    }
    let display = match r.display {
        DisplayDesc::Srgb => Display::Srgb,
        DisplayDesc::Linear => Display::Linear,
    };
    let sampler = match r.sampler {
        SamplerDesc::Sobol => SamplerKind::Sobol,
        SamplerDesc::Stratified => SamplerKind::Stratified,
        SamplerDesc::Independent => SamplerKind::Independent,
    };
    let integrator = integrator(&r.integrator)?;
    let filter = pixel_filter(&path.at("filter"), r.filter)?;
    Ok(RenderSettings {
        width: r.width,
        height: r.height,
        spp: r.spp,
        seed: r.seed,
        sampler,
        display,
        denoise: r.denoise,
        integrator,
        filter,
    })
}

/// The widest pixel filter reflet takes, in pixels from the centre: wider blurs the image.
const MAX_FILTER_RADIUS: f32 = 8.0;

fn pixel_filter(path: &FieldPath, f: PixelFilterDesc) -> Result<PixelFilter> {
    let (filter, key, value) = match f {
        PixelFilterDesc::Box => return Ok(PixelFilter::Box),
        PixelFilterDesc::Tent { radius } => (PixelFilter::Tent { radius }, "radius", radius),
        PixelFilterDesc::Gaussian { stddev } => (PixelFilter::Gaussian { stddev }, "stddev", stddev),
    };
    let radius = filter.radius();
    if !(value > 0.0 && radius <= MAX_FILTER_RADIUS) {
        return Err(BuildError::new(
            path.at(key),
            format!("{key} = {value} is out of range"),
            format!("give a {key} above 0 that keeps the filter within {MAX_FILTER_RADIUS} pixels of the centre"),
        ));
    }
    Ok(filter)
}

fn camera(c: &CameraDesc, s: &RenderSettings) -> Result<Camera> {
    let path = FieldPath::key("camera");
    let position = point(&path.at("position"), c.position)?;
    let look_at = point(&path.at("look_at"), c.look_at)?;
    let up = direction(&path.at("up"), c.up)?;
    let forward = look_at - position;
    if forward.length() <= 1e-6 * position.length().max(1.0) {
        return Err(BuildError::new(
            path.at("look_at"),
            "look_at is the camera's position, so the camera looks nowhere",
            "move look_at to the point the camera should face",
        ));
    }
    if forward.normalize().cross(up).length() < 1e-4 {
        return Err(BuildError::new(
            path.at("up"),
            "up is parallel to the view direction, so the image's orientation is undefined",
            "choose an up vector not along look_at − position, e.g. [0, 1, 0] or [0, 0, 1]",
        ));
    }
    if !(c.fov_y > 0.0 && c.fov_y < 180.0) {
        return Err(BuildError::new(
            path.at("fov_y"),
            format!("fov_y = {} degrees is not in (0, 180)", c.fov_y),
            "give the vertical field of view in degrees, e.g. 60",
        ));
    }
    Ok(Camera::new(position, look_at, up, c.fov_y, s.width, s.height))
}

/// Validates one material description with constant parameters and builds its reflectance model;
/// errors name fields under `path` (a scene's `materials.NAME`, or `material` for one given inline).
/// Textures and normal maps are refused: they need a scene to be read from (see [`build_in`]); a
/// measured material's file is read relative to the current folder.
pub fn material(path: &FieldPath, m: &MaterialDesc) -> Result<Bsdf> {
    let mut constants = TextureContext::constants_only();
    if m.normal_map().is_some() {
        return Err(BuildError::new(
            path.at("normal_map"),
            "a normal map is not accepted here",
            "remove it: the BRDF laboratory evaluates one BSDF with constant parameters",
        ));
    }
    Ok(template(path, m, &mut constants)?.constant_bsdf().expect("a context of constants makes constant templates"))
}

/// A material of the scene: its template (textures read through `textures`) and its normal map.
fn scene_material(name: String, path: &FieldPath, m: &MaterialDesc, textures: &mut TextureContext) -> Result<Material> {
    let template = template(path, m, textures)?;
    let normal_map = match m.normal_map() {
        Some(n) => textures.normal_map(&path.at("normal_map"), n)?,
        None => None,
    };
    Ok(Material::from_template(name, template, normal_map))
}

/// Validates one material description and builds its template, every parameter a texture.
fn template(path: &FieldPath, m: &MaterialDesc, tex: &mut TextureContext) -> Result<Template> {
    let albedo = |tex: &mut TextureContext, key: &str, c: &ColourDesc| tex.colour(&path.at(key), c, Some(1.0));
    let unit = |tex: &mut TextureContext, key: &str, x: &ScalarDesc, help: &str| {
        tex.number(&path.at(key), x, Bounds { max: Some(1.0), help })
    };
    let radians = |tex: &mut TextureContext, key: &str, x: &ScalarDesc, help: &str| {
        tex.number(&path.at(key), x, Bounds { max: None, help })
    };
    Ok(match m {
        MaterialDesc::Lambert { reflectance, .. } => {
            Template::Lambert { reflectance: albedo(tex, "reflectance", reflectance)? }
        }
        MaterialDesc::OrenNayar { reflectance, model, sigma, roughness, .. } => {
            let reflectance = albedo(tex, "reflectance", reflectance)?;
            match model {
                OrenNayarModelDesc::Qualitative => {
                    if roughness.is_some() {
                        return Err(BuildError::new(
                            path.at("roughness"),
                            "the qualitative Oren-Nayar model takes `sigma`, not `roughness`",
                            "give sigma (the slope deviation in radians, e.g. 0.3), or set model = \"fujii\" or \"eon\", which take roughness in [0, 1]",
                        ));
                    }
                    let sigma = sigma.clone().unwrap_or(ScalarDesc::Constant(0.0));
                    let sigma = radians(tex, "sigma", &sigma, "sigma is the slope deviation in radians, e.g. 0.3")?;
                    Template::OrenNayar { reflectance, sigma }
                }
                OrenNayarModelDesc::Fujii | OrenNayarModelDesc::Eon => {
                    let name = if *model == OrenNayarModelDesc::Fujii { "fujii" } else { "eon" };
                    if sigma.is_some() {
                        return Err(BuildError::new(
                            path.at("sigma"),
                            format!("the {name} Oren-Nayar model takes `roughness`, not `sigma`"),
                            "give roughness in [0, 1] (OpenPBR's diffuse roughness), or set model = \"qualitative\" to use sigma in radians",
                        ));
                    }
                    let roughness = roughness.clone().unwrap_or(ScalarDesc::Constant(0.0));
                    let roughness = unit(tex, "roughness", &roughness, "roughness lies in [0, 1]")?;
                    if *model == OrenNayarModelDesc::Fujii {
                        Template::Fujii { reflectance, roughness }
                    } else {
                        Template::Eon { reflectance, roughness }
                    }
                }
            }
        }
        MaterialDesc::Plastic { diffuse, specular, shininess, specular_form, .. } => Template::Plastic {
            diffuse: albedo(tex, "diffuse", diffuse)?,
            specular: albedo(tex, "specular", specular)?,
            shininess: non_negative(
                &path.at("shininess"),
                *shininess,
                "the Phong exponent is ≥ 0; 8 to 256 are usual",
            )?,
            form: match specular_form {
                SpecularFormDesc::Classic => SpecularForm::Classic,
                SpecularFormDesc::Normalized => SpecularForm::Normalized,
            },
        },
        MaterialDesc::CookTorrance {
            diffuse,
            specular,
            roughness,
            metalness,
            geometry,
            diffuse_sigma,
            multiscatter,
            ..
        } => {
            let roughness = unit(tex, "roughness", roughness, "roughness σ lies in [0, 1] (α = σ²)")?;
            let diffuse_sigma = match diffuse_sigma {
                Some(s) => Some(radians(tex, "diffuse_sigma", s, "the Oren-Nayar σ is in radians, e.g. 0.3")?),
                None => None,
            };
            let multiscatter = match (geometry, multiscatter) {
                (GeometryDesc::SchlickGgx, Some(true)) => {
                    return Err(BuildError::new(
                        path.at("multiscatter"),
                        "multiscatter = true needs geometry = \"smith\"",
                        "the energy-compensation tables are computed for the height-correlated Smith G2; use geometry = \"smith\" or multiscatter = false",
                    ));
                }
                (GeometryDesc::SchlickGgx, _) => false,
                (GeometryDesc::Smith, m) => m.unwrap_or(true),
            };
            Template::CookTorrance {
                diffuse: albedo(tex, "diffuse", diffuse)?,
                specular: albedo(tex, "specular", specular)?,
                roughness,
                metalness: unit(tex, "metalness", metalness, "metalness lies in [0, 1]")?,
                diffuse_sigma,
                geometry: match geometry {
                    GeometryDesc::Smith => Geometry::Smith,
                    GeometryDesc::SchlickGgx => Geometry::SchlickGgx,
                },
                multiscatter,
            }
        }
        MaterialDesc::Conductor {
            metal,
            eta,
            k,
            base_color,
            specular_color,
            roughness,
            roughness_u,
            roughness_v,
            multiscatter,
            ..
        } => {
            let (roughness_u, roughness_v) = conductor_roughness(path, tex, roughness, roughness_u, roughness_v)?;
            Template::Conductor {
                roughness_u,
                roughness_v,
                fresnel: conductor_fresnel(path, tex, metal.as_deref(), *eta, *k, base_color, specular_color)?,
                multiscatter: *multiscatter,
            }
        }
        MaterialDesc::MetalRough { base_color, metallic, roughness, multiscatter, .. } => Template::MetalRough {
            base_color: albedo(tex, "base_color", base_color)?,
            metallic: unit(tex, "metallic", metallic, "metallic lies in [0, 1]")?,
            roughness: unit(tex, "roughness", roughness, "roughness lies in [0, 1] (α = r²)")?,
            multiscatter: *multiscatter,
        },
        MaterialDesc::RoughPlastic { diffuse, roughness, ior, .. } => {
            if !(ior.is_finite() && *ior >= 1.0) {
                return Err(BuildError::new(
                    path.at("ior"),
                    format!("ior = {ior} is not a dielectric's index of refraction"),
                    "give an index ≥ 1, e.g. 1.5 for plastic",
                ));
            }
            Template::RoughPlastic {
                diffuse: albedo(tex, "diffuse", diffuse)?,
                roughness: unit(tex, "roughness", roughness, "roughness lies in [0, 1] (α = r²)")?,
                ior: *ior,
            }
        }
        MaterialDesc::Mirror { reflectance, .. } => {
            Template::Mirror { reflectance: albedo(tex, "reflectance", reflectance)? }
        }
        MaterialDesc::Measured { file, .. } => Template::Measured(tex.measured(path, file)?),
        MaterialDesc::Glass { ior, transmittance, .. } => {
            if !(ior.is_finite() && *ior > 0.0 && *ior <= 10.0) {
                return Err(BuildError::new(
                    path.at("ior"),
                    format!("ior = {ior} is not an index of refraction"),
                    "give the glass's index, e.g. 1.5 (window glass) or 1.33 (water)",
                ));
            }
            Template::Glass { ior: *ior, transmittance: albedo(tex, "transmittance", transmittance)? }
        }
    })
}

/// A conductor's roughness: `roughness` (isotropic), or `roughness_u` and `roughness_v`.
fn conductor_roughness(
    path: &FieldPath,
    tex: &mut TextureContext,
    r: &Option<ScalarDesc>,
    ru: &Option<ScalarDesc>,
    rv: &Option<ScalarDesc>,
) -> Result<(Texture<f32>, Option<Texture<f32>>)> {
    let bounds = Bounds { max: Some(1.0), help: "roughness lies in [0, 1] (α = r²)" };
    match (r, ru, rv) {
        (Some(_), Some(_), _) | (Some(_), _, Some(_)) => Err(BuildError::new(
            path.at(if ru.is_some() { "roughness_u" } else { "roughness_v" }),
            "give either `roughness` or `roughness_u` and `roughness_v`, not both",
            "remove `roughness` for an anisotropic surface, or the two anisotropic ones for an isotropic surface",
        )),
        (None, Some(u), Some(v)) => {
            Ok((tex.number(&path.at("roughness_u"), u, bounds)?, Some(tex.number(&path.at("roughness_v"), v, bounds)?)))
        }
        (None, Some(_), None) | (None, None, Some(_)) => Err(BuildError::new(
            path.at(if ru.is_some() { "roughness_u" } else { "roughness_v" }),
            "an anisotropic conductor needs both `roughness_u` and `roughness_v`",
            "give both, or a single `roughness`",
        )),
        (r, None, None) => {
            let r = r.clone().unwrap_or(ScalarDesc::Constant(0.3));
            Ok((tex.number(&path.at("roughness"), &r, bounds)?, None))
        }
    }
}

fn conductor_fresnel(
    path: &FieldPath,
    tex: &mut TextureContext,
    name: Option<&str>,
    eta: Option<RgbDesc>,
    k: Option<RgbDesc>,
    base_color: &Option<ColourDesc>,
    specular_color: &Option<ColourDesc>,
) -> Result<FresnelTemplate> {
    let names = || METALS.iter().map(|m| m.name).collect::<Vec<_>>().join(", ");
    let given = [name.is_some(), eta.is_some() || k.is_some(), base_color.is_some()];
    if given.iter().filter(|&&g| g).count() > 1 {
        let key = if base_color.is_some() {
            "base_color"
        } else if eta.is_some() {
            "eta"
        } else {
            "k"
        };
        return Err(BuildError::new(
            path.at(key),
            "a conductor takes one Fresnel description: `metal`, or `eta` and `k`, or `base_color` (F82-tint)",
            "keep one of them",
        ));
    }
    if specular_color.is_some() && base_color.is_none() {
        return Err(BuildError::new(
            path.at("specular_color"),
            "specular_color is the F82-tint model's tint and needs `base_color`",
            "add base_color = [r, g, b], the reflectance at normal incidence",
        ));
    }
    if let Some(n) = name {
        return match metal(n) {
            Some(m) => Ok(FresnelTemplate::Fixed(Fresnel::Conductor { eta: m.eta, k: m.k })),
            None => Err(BuildError::new(
                path.at("metal"),
                format!("`{n}` is not a metal reflet knows"),
                match closest(n, METALS.iter().map(|m| m.name)) {
                    Some(near) => format!("did you mean `{near}`? The metals are: {}", names()),
                    None => format!("the metals are: {}; or give eta and k", names()),
                },
            )),
        };
    }
    match (eta, k, base_color) {
        (Some(e), Some(k), _) => Ok(FresnelTemplate::Fixed(Fresnel::Conductor {
            eta: colour(&path.at("eta"), e, None)?,
            k: colour(&path.at("k"), k, None)?,
        })),
        (Some(_), None, _) | (None, Some(_), _) => Err(BuildError::new(
            path.at(if eta.is_some() { "eta" } else { "k" }),
            "a complex index of refraction needs both `eta` and `k`",
            "give both, per channel, e.g. eta = [0.14, 0.34, 1.49], k = [3.70, 2.55, 1.91] for gold",
        )),
        (None, None, Some(b)) => Ok(FresnelTemplate::F82Tint {
            base_color: tex.colour(&path.at("base_color"), b, Some(1.0))?,
            specular_color: tex.colour(
                &path.at("specular_color"),
                specular_color.as_ref().unwrap_or(&ColourDesc::constant([1.0; 3])),
                Some(1.0),
            )?,
        }),
        (None, None, None) => Err(BuildError::new(
            path.clone(),
            "a conductor needs its Fresnel: a named `metal`, `eta` and `k`, or `base_color`",
            format!("e.g. metal = \"gold\" (one of: {})", names()),
        )),
    }
}

fn shape(path: &FieldPath, s: &ShapeDesc) -> Result<Shape> {
    Ok(match *s {
        ShapeDesc::Sphere { center, radius } => Shape::Sphere(Sphere {
            center: point(&path.at("center"), center)?,
            radius: positive(&path.at("radius"), radius, "give the sphere a radius > 0")?,
        }),
        ShapeDesc::Plane { point: p, normal } => {
            Shape::Plane(Plane { point: point(&path.at("point"), p)?, normal: direction(&path.at("normal"), normal)? })
        }
        ShapeDesc::Quad { corner, edge_u, edge_v } => Shape::Quad(parallelogram(path, corner, edge_u, edge_v)?),
        ShapeDesc::Disk { center, normal, radius } => Shape::Disk(Disk {
            center: point(&path.at("center"), center)?,
            normal: direction(&path.at("normal"), normal)?,
            radius: positive(&path.at("radius"), radius, "give the disk a radius > 0")?,
        }),
        ShapeDesc::Cylinder { p0, p1, radius, flip_normals } => {
            let (a, b) = (point(&path.at("p0"), p0)?, point(&path.at("p1"), p1)?);
            let radius = positive(&path.at("radius"), radius, "give the cylinder a radius > 0")?;
            let scale = a.abs().max(b.abs()).max_element().max(radius);
            if (b - a).length() <= 1e-6 * scale {
                return Err(BuildError::new(
                    path.at("p1"),
                    format!("p1 = [{}, {}, {}] is p0: the cylinder has no axis", b.x, b.y, b.z),
                    "give the two ends of its axis, e.g. p0 = [0, 0, 0], p1 = [0, 0, 1]",
                ));
            }
            let data =
                cylinder::tessellate(a.as_dvec3(), b.as_dvec3(), f64::from(radius), flip_normals, cylinder::SEGMENTS);
            let mesh =
                Mesh::new(data).map_err(|e| BuildError::new(path.clone(), e.message, "check p0, p1 and radius"))?;
            Shape::Mesh(Arc::new(mesh))
        }
        ShapeDesc::Mesh { .. } | ShapeDesc::GltfScene { .. } => unreachable!("mesh files are read by the caller"),
        ShapeDesc::Triangle { vertices } => {
            let v = [
                point(&path.at("vertices").index(0), vertices[0])?,
                point(&path.at("vertices").index(1), vertices[1])?,
                point(&path.at("vertices").index(2), vertices[2])?,
            ];
            let scale = (v[1] - v[0]).length().max((v[2] - v[0]).length());
            if (v[1] - v[0]).cross(v[2] - v[0]).length() <= 1e-7 * scale * scale || scale == 0.0 {
                return Err(BuildError::new(
                    path.at("vertices"),
                    "the triangle's vertices are collinear, so it has no area",
                    "move one vertex off the line through the other two",
                ));
            }
            Shape::Triangle(Triangle { vertices: v })
        }
    })
}

fn parallelogram(path: &FieldPath, corner: Vec3Desc, edge_u: Vec3Desc, edge_v: Vec3Desc) -> Result<Quad> {
    let corner = point(&path.at("corner"), corner)?;
    let u = point(&path.at("edge_u"), edge_u)?;
    let v = point(&path.at("edge_v"), edge_v)?;
    if u.cross(v).length() <= 1e-7 * u.length() * v.length() || u == Vec3::ZERO || v == Vec3::ZERO {
        return Err(BuildError::new(
            path.at("edge_v"),
            "edge_u and edge_v are parallel or zero, so the quad has no area",
            "give two non-parallel, non-zero edges",
        ));
    }
    Ok(Quad::new(corner, u, v))
}

/// Environment images read so far, by path, with the hash of their file's bytes.
type EnvironmentCache = HashMap<PathBuf, (u64, EnvironmentImage)>;

fn light(
    path: &FieldPath,
    l: &LightDesc,
    base_dir: &Path,
    inputs: &Inputs,
    environments: &mut EnvironmentCache,
) -> Result<Light> {
    Ok(match *l {
        LightDesc::Point { position, intensity } => Light::Point(PointLight {
            position: point(&path.at("position"), position)?,
            intensity: colour(&path.at("intensity"), intensity, None)?,
        }),
        LightDesc::Spot { position, direction: d, intensity, inner_angle, outer_angle } => {
            if !(outer_angle > 0.0 && outer_angle <= 180.0) {
                return Err(BuildError::new(
                    path.at("outer_angle"),
                    format!("outer_angle = {outer_angle} degrees is not in (0, 180]"),
                    "give the cone's half-angle in degrees, e.g. 30",
                ));
            }
            if !(inner_angle >= 0.0 && inner_angle <= outer_angle) {
                return Err(BuildError::new(
                    path.at("inner_angle"),
                    format!("inner_angle = {inner_angle} degrees is not in [0, outer_angle = {outer_angle}]"),
                    "the full-intensity half-angle must not exceed the cone's",
                ));
            }
            Light::Spot(SpotLight {
                position: point(&path.at("position"), position)?,
                direction: direction(&path.at("direction"), d)?,
                intensity: colour(&path.at("intensity"), intensity, None)?,
                cos_inner: inner_angle.to_radians().cos(),
                cos_outer: outer_angle.to_radians().cos(),
            })
        }
        LightDesc::Directional { direction: d, irradiance } => Light::Directional(DirectionalLight {
            direction: direction(&path.at("direction"), d)?,
            irradiance: colour(&path.at("irradiance"), irradiance, None)?,
        }),
        LightDesc::Quad { corner, edge_u, edge_v, radiance, power, samples } => {
            let shape = Shape::Quad(parallelogram(path, corner, edge_u, edge_v)?);
            area_light(path, shape, radiance, power, samples)?
        }
        LightDesc::Sphere { center, radius, radiance, power, samples } => {
            let shape = Shape::Sphere(Sphere {
                center: point(&path.at("center"), center)?,
                radius: positive(&path.at("radius"), radius, "give the light a radius > 0")?,
            });
            area_light(path, shape, radiance, power, samples)?
        }
        LightDesc::Environment { radiance, ref file, scale, rotation, ref transform } => {
            let scale = non_negative(&path.at("scale"), scale, "scale multiplies the radiance; 1 leaves it as it is")?;
            if !rotation.is_finite() {
                return Err(BuildError::new(
                    path.at("rotation"),
                    format!("{rotation} is not finite"),
                    "give the turn about +y in degrees",
                ));
            }
            let map = match (radiance, file) {
                (Some(r), None) => EnvironmentMap::Constant(colour(&path.at("radiance"), r, None)?),
                (None, Some(f)) => EnvironmentMap::Image(Box::new(environment_image(
                    &path.at("file"),
                    base_dir,
                    f,
                    inputs,
                    environments,
                )?)),
                _ => {
                    return Err(BuildError::new(
                        path.clone(),
                        "an environment light needs exactly one of `radiance` and `file`",
                        "give radiance = [r, g, b] in W/(m² sr), or file = \"sky.exr\" (an equirectangular .exr or .hdr)",
                    ));
                }
            };
            let frame = match transform {
                Some(t) => Some(environment_frame(&path.at("transform"), t)?),
                None => None,
            };
            Light::Environment(EnvironmentLight { map, scale, rotation: rotation.to_radians(), frame })
        }
    })
}

/// The rotation of an environment's `transform`, refused unless its 3 × 3 part is a rotation.
fn environment_frame(path: &FieldPath, t: &TransformDesc) -> Result<glam::Mat3> {
    let m = glam::Mat3::from(transform(path, t)?.matrix3);
    let orthonormal = (m.transpose() * m - glam::Mat3::IDENTITY).to_cols_array().iter().all(|x| x.abs() < 1e-3);
    if !orthonormal || m.determinant() < 0.0 {
        return Err(BuildError::new(
            path.clone(),
            "an environment's transform must be a rotation (no scale, shear or mirror)",
            "keep only rotations (and translations, which do not matter) in the transform",
        ));
    }
    Ok(m)
}

fn area_light(
    path: &FieldPath,
    shape: Shape,
    radiance: Option<RgbDesc>,
    power: Option<RgbDesc>,
    samples: u32,
) -> Result<Light> {
    let radiance = match (radiance, power) {
        (Some(r), None) => colour(&path.at("radiance"), r, None)?,
        (None, Some(p)) => AreaLight::radiance_from_power(colour(&path.at("power"), p, None)?, shape.area()),
        _ => {
            return Err(BuildError::new(
                path.clone(),
                "an area light needs exactly one of `radiance` and `power`",
                "give radiance = [r, g, b] in W/(m² sr), or power = [r, g, b] in W",
            ));
        }
    };
    if samples == 0 || samples > MAX_LIGHT_SAMPLES {
        return Err(BuildError::new(
            path.at("samples"),
            format!("samples = {samples} is out of range"),
            format!("give between 1 and {MAX_LIGHT_SAMPLES} samples per shading point"),
        ));
    }
    Ok(Light::Area(AreaLight::new(shape, None, radiance, samples, false).expect("quads and spheres can emit")))
}

/// `two_sided` given where nothing emits.
fn not_emitting(path: FieldPath, what: &str) -> BuildError {
    BuildError::new(
        path,
        format!("{what} sets two_sided, but emits nothing (two_sided says which sides emit)"),
        "add emission = [r, g, b] (radiance, W/(m² sr)), or remove two_sided",
    )
}

/// Reads an equirectangular radiance image (.exr or .hdr, linear), `name` relative to `base_dir`, or
/// the image decoded before from the same bytes.
fn environment_image(
    path: &FieldPath,
    base_dir: &Path,
    name: &str,
    inputs: &Inputs,
    cache: &mut EnvironmentCache,
) -> Result<EnvironmentImage> {
    let file = base_dir.join(name);
    let missing = || {
        BuildError::new(
            path.clone(),
            format!("the environment image {} does not exist", file.display()),
            format!(
                "make a procedural sky there with `reflet sky --out {}` (`cargo run --release -- sky --out {0}` from the repository; the scene file's comments may give its settings), or give the path of an .exr or .hdr image, relative to the scene file",
                file.display()
            ),
        )
    };
    let cannot = |why: String, help: String| {
        BuildError::new(path.clone(), format!("cannot read the environment image {}: {why}", file.display()), help)
    };
    let full = inputs.resolve(base_dir, Path::new(name));
    let bytes = full.clone().and_then(|full| inputs.read(&full)).map_err(|e| match e {
        InputError::NotFound { .. } => missing(),
        e => cannot(e.to_string(), e.help()),
    })?;
    let key = full.unwrap_or_else(|_| file.clone());
    let hash = bytes_hash(&bytes);
    if let Some((cached, image)) = cache.get(&key)
        && *cached == hash
    {
        return Ok(image.clone());
    }
    // A float copy (three f32 a texel), the texels (three more) and their sampling distribution (two).
    let img = crate::texture::decode::decode_within(&bytes, inputs.budget(), 12 + 12 + 8)
        .map_err(|why| cannot(why, "give the path of an .exr or .hdr file, relative to the scene file".into()))?;
    let rgb = img.to_rgb32f();
    let (w, h) = (rgb.width() as usize, rgb.height() as usize);
    let texels: Vec<Rgb> = rgb.pixels().map(|p| Rgb::from(p.0)).collect();
    if let Some(bad) = texels.iter().position(|c| !c.is_finite() || c.min_element() < 0.0) {
        return Err(BuildError::new(
            path.clone(),
            format!("{}: texel ({}, {}) is negative or not finite", file.display(), bad % w, bad / w),
            "fix the image; radiance is finite and ≥ 0",
        ));
    }
    let image = EnvironmentImage::new(w, h, texels);
    cache.insert(key, (hash, image.clone()));
    Ok(image)
}

fn point(path: &FieldPath, v: Vec3Desc) -> Result<Vec3> {
    let v = Vec3::from(v);
    if !v.is_finite() {
        return Err(BuildError::new(
            path.clone(),
            format!("[{}, {}, {}] is not finite", v.x, v.y, v.z),
            "use finite numbers (no nan or inf)",
        ));
    }
    Ok(v)
}

fn direction(path: &FieldPath, v: Vec3Desc) -> Result<Vec3> {
    let v = point(path, v)?;
    if v.length_squared() < 1e-20 {
        return Err(BuildError::new(
            path.clone(),
            "this direction is zero, so it points nowhere",
            "give a non-zero vector (its length does not matter)",
        ));
    }
    Ok(v.normalize())
}

fn colour(path: &FieldPath, c: RgbDesc, max: Option<f32>) -> Result<Rgb> {
    let v = Rgb::from(c.0);
    if !v.is_finite() || v.min_element() < 0.0 {
        return Err(BuildError::new(
            path.clone(),
            format!("[{}, {}, {}] is not a valid colour", v.x, v.y, v.z),
            "colours are finite and ≥ 0 per channel",
        ));
    }
    if let Some(max) = max
        && v.max_element() > max
    {
        return Err(BuildError::new(
            path.clone(),
            format!("[{}, {}, {}] reflects more light than it receives", v.x, v.y, v.z),
            "reflectances lie in [0, 1] per channel",
        ));
    }
    Ok(v)
}

/// A constant colour, checked against `max` (the builder's `colour` under the name the texture code
/// uses).
pub(super) fn colour_value(path: &FieldPath, c: RgbDesc, max: Option<f32>) -> Result<Rgb> {
    colour(path, c, max)
}

/// A constant number, checked against `bounds`.
pub(super) fn number_value(path: &FieldPath, x: f32, bounds: Bounds) -> Result<f32> {
    match bounds.max {
        Some(1.0) => unit_interval(path, x, bounds.help),
        Some(m) if !(x >= 0.0 && x <= m) => {
            Err(BuildError::new(path.clone(), format!("{x} is not in [0, {m}]"), bounds.help))
        }
        Some(_) => Ok(x),
        None => non_negative(path, x, bounds.help),
    }
}

fn positive(path: &FieldPath, x: f32, help: &str) -> Result<f32> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(BuildError::new(path.clone(), format!("{x} must be positive"), help))
    }
}

fn non_negative(path: &FieldPath, x: f32, help: &str) -> Result<f32> {
    if x.is_finite() && x >= 0.0 {
        Ok(x)
    } else {
        Err(BuildError::new(path.clone(), format!("{x} must be ≥ 0"), help))
    }
}

fn unit_interval(path: &FieldPath, x: f32, help: &str) -> Result<f32> {
    if (0.0..=1.0).contains(&x) {
        Ok(x)
    } else {
        Err(BuildError::new(path.clone(), format!("{x} is not in [0, 1]"), help))
    }
}

#[cfg(test)]
mod tests {
    use crate::bsdf::Bsdf;
    use crate::scene::{Overrides, SceneError, SceneFormat, load_str};

    fn scene_with(material: &str) -> String {
        format!("[camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, 1]\n\n[materials.m]\n{material}\n")
    }

    fn build(material: &str) -> Result<Bsdf, SceneError> {
        let (scene, _) = load_str("test.toml", &scene_with(material), SceneFormat::Toml, &Overrides::default())?;
        Ok(scene.materials[0].bsdf.clone())
    }

    #[test]
    fn every_new_material_builds() {
        for (text, name) in [
            ("type = \"oren-nayar\"\nsigma = 0.3", "oren-nayar (qualitative)"),
            ("type = \"oren-nayar\"\nmodel = \"fujii\"\nroughness = 0.5", "oren-nayar (fujii)"),
            ("type = \"oren-nayar\"\nmodel = \"eon\"\nroughness = 0.5", "oren-nayar (eon)"),
            ("type = \"conductor\"\nmetal = \"gold\"\nroughness = 0.3", "conductor"),
            ("type = \"conductor\"\neta = [0.2, 0.4, 1.4]\nk = [3.4, 2.3, 1.8]", "conductor"),
            ("type = \"conductor\"\nbase_color = [0.9, 0.6, 0.3]\nspecular_color = [1, 0.9, 0.8]", "conductor"),
            ("type = \"conductor\"\nmetal = \"copper\"\nroughness_u = 0.2\nroughness_v = 0.6", "conductor"),
            ("type = \"metal-rough\"\nbase_color = [0.8, 0.1, 0.1]\nmetallic = 0\nroughness = 0.4", "metal-rough"),
            ("type = \"rough-plastic\"\ndiffuse = [0.8, 0.1, 0.1]\nroughness = 0.3\nior = 1.5", "rough-plastic"),
        ] {
            let b = build(text).unwrap_or_else(|e| panic!("{text}: {e}"));
            assert_eq!(b.name(), name);
        }
    }

    /// The albedo AOV's base colours, against the parameters (and, for gold, R₀ = ((n − 1)² + κ²) /
    /// ((n + 1)² + κ²) of docs/materials.md's table).
    #[test]
    fn base_colours() {
        use glam::Vec3;
        for (text, expected) in [
            ("type = \"lambert\"\nreflectance = [0.3, 0.2, 0.1]", Vec3::new(0.3, 0.2, 0.1)),
            ("type = \"oren-nayar\"\nsigma = 0.3\nreflectance = 0.6", Vec3::splat(0.6)),
            ("type = \"plastic\"\ndiffuse = 0.4\nspecular = 0.1", Vec3::splat(0.4)),
            ("type = \"cook-torrance\"\ndiffuse = 0.5\nspecular = 0.9\nmetalness = 0.5", Vec3::splat(0.7)),
            ("type = \"conductor\"\nmetal = \"gold\"", Vec3::new(0.962, 0.837, 0.394)),
            ("type = \"metal-rough\"\nbase_color = [0.8, 0.1, 0.1]\nmetallic = 0.3", Vec3::new(0.8, 0.1, 0.1)),
            ("type = \"rough-plastic\"\ndiffuse = [0.1, 0.5, 0.2]", Vec3::new(0.1, 0.5, 0.2)),
            ("type = \"mirror\"\nreflectance = 0.9", Vec3::splat(0.9)),
            ("type = \"glass\"\ntransmittance = [1, 0.9, 0.8]", Vec3::new(1.0, 0.9, 0.8)),
        ] {
            let c = build(text).unwrap().base_colour();
            assert!((c - expected).abs().max_element() < 1e-3, "{text}: {c} vs {expected}");
        }
    }

    #[test]
    fn multiscatter_defaults() {
        let on = |text: &str| match build(text).unwrap() {
            Bsdf::CookTorrance(c) => c.multiscatter(),
            Bsdf::Conductor(c) => c.multiscatter(),
            Bsdf::MetalRough(m) => m.multiscatter(),
            _ => unreachable!(),
        };
        assert!(on("type = \"cook-torrance\"\nmetalness = 1"));
        assert!(!on("type = \"cook-torrance\"\nmetalness = 1\nmultiscatter = false"));
        assert!(!on("type = \"cook-torrance\"\nmetalness = 1\ngeometry = \"schlick-ggx\""));
        assert!(on("type = \"conductor\"\nmetal = \"silver\""));
        assert!(on("type = \"metal-rough\""));
        assert!(!on("type = \"metal-rough\"\nmultiscatter = false"));
    }

    /// Each refusal names the field, with its line and column, and says what to do.
    #[test]
    fn refusals_are_located_and_helpful() {
        for (text, line, needle) in [
            ("type = \"oren-nayar\"\nroughness = 0.3", 7, "takes `sigma`, not `roughness`"),
            ("type = \"oren-nayar\"\nmodel = \"eon\"\nsigma = 0.3", 8, "takes `roughness`, not `sigma`"),
            ("type = \"oren-nayar\"\nmodel = \"fujii\"\nroughness = 1.5", 8, "not in [0, 1]"),
            (
                "type = \"cook-torrance\"\ngeometry = \"schlick-ggx\"\nmultiscatter = true",
                8,
                "needs geometry = \"smith\"",
            ),
            ("type = \"conductor\"\nmetal = \"gild\"", 7, "not a metal"),
            ("type = \"conductor\"\nmetal = \"gold\"\nbase_color = [1, 1, 1]", 8, "one Fresnel description"),
            ("type = \"conductor\"\neta = [1, 1, 1]", 7, "both `eta` and `k`"),
            ("type = \"conductor\"\nmetal = \"gold\"\nroughness = 0.2\nroughness_u = 0.1", 9, "not both"),
            ("type = \"rough-plastic\"\nior = 0.5", 7, "index of refraction"),
        ] {
            let e = build(text).expect_err(text);
            assert!(e.message.contains(needle), "{text}: {}", e.message);
            assert_eq!(e.location.map(|l| l.0), Some(line), "{text}: {e:?}");
            assert!(e.help.as_deref().is_some_and(|h| !h.is_empty()));
        }
        let e = build("type = \"conductor\"\nmetal = \"gild\"").unwrap_err();
        assert!(e.help.unwrap().contains("did you mean `gold`?"));
    }

    #[test]
    fn new_materials_round_trip() {
        let text = scene_with("type = \"oren-nayar\"\nmodel = \"eon\"\nroughness = 0.5");
        let desc = crate::scene::load::parse("t.toml", &text, SceneFormat::Toml).unwrap();
        let again = toml::to_string(&desc).unwrap();
        assert_eq!(crate::scene::load::parse("t.toml", &again, SceneFormat::Toml).unwrap(), desc);
        assert!(!again.contains("sigma"), "{again}");
    }
}
