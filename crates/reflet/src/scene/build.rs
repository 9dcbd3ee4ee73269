//! Description → runtime scene: every value is validated once here, with an error that names it.

use super::desc::*;
use super::error::{BuildError, FieldPath, closest};
use super::import::{self, Imported};
use super::{GeometryStats, Object, RenderSettings, Scene, TopLevel};
use crate::bsdf::{Bsdf, CookTorrance, Geometry, Lambert, OrenNayar, Plastic, SpecularForm};
use crate::camera::Camera;
use crate::color::Rgb;
use crate::film::Display;
use crate::geometry::{Disk, Plane, Quad, Shape, Sphere, Transform, Triangle};
use crate::integrator::Integrator;
use crate::light::{DirectionalLight, Light, PointLight, QuadLight, SpotLight};
use crate::material::Material;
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

/// Validates `desc` and builds the scene it describes; mesh files are looked for relative to the
/// current directory.
pub fn build(desc: &SceneDesc) -> Result<Scene> {
    build_in(desc, Path::new("."))
}

/// Validates `desc` and builds the scene it describes; mesh files are looked for relative to
/// `base_dir` (the scene file's folder).
pub fn build_in(desc: &SceneDesc, base_dir: &Path) -> Result<Scene> {
    let settings = render_settings(&desc.render)?;
    let mut camera = camera(&desc.camera, &settings)?;
    let background = colour(&FieldPath::key("render").at("background"), desc.render.background, None)?;

    let mut materials = Vec::with_capacity(desc.materials.len());
    let mut by_name = HashMap::new();
    for (name, m) in &desc.materials {
        by_name.insert(name.as_str(), materials.len() as u32);
        materials.push(Material { name: name.clone(), bsdf: material(&FieldPath::key("materials").at(name), m)? });
    }

    let started = Instant::now();
    let mut files = Files::default();
    let mut objects = Vec::with_capacity(desc.objects.len());
    let mut extra_lights = Vec::new();
    let mut default_material = None;
    for (i, o) in desc.objects.iter().enumerate() {
        let path = FieldPath::key("objects").index(i);
        let placed = match &o.transform {
            Some(t) => Some(transform(&path.at("transform"), t)?),
            None => None,
        };
        let named = match &o.material {
            Some(name) => Some(material_by_name(desc, &by_name, &path, i, name)?),
            None => None,
        };
        let (file, scene_lights, use_camera) = match &o.shape {
            ShapeDesc::Mesh { file } => (file, false, false),
            ShapeDesc::GltfScene { file, lights, camera } => (file, *lights, *camera),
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
                objects.push(Object { shape, transform, material, light: None });
                continue;
            }
        };
        let file_path = path.at("shape").at("file");
        let (imported, offset) = files.load(&file_path, base_dir, file, &mut materials)?;
        let object_matrix = placed.unwrap_or(Affine3A::IDENTITY);
        for m in &imported.meshes {
            let material = match (named, m.material) {
                (Some(n), _) => n,
                (None, Some(k)) => offset + k as u32,
                (None, None) => *default_material.get_or_insert_with(|| {
                    materials.push(Material {
                        name: "<default grey>".into(),
                        bsdf: Bsdf::Lambert(Lambert { reflectance: Rgb::splat(0.5) }),
                    });
                    materials.len() as u32 - 1
                }),
            };
            let transform = checked_transform(&path.at("transform"), object_matrix * m.transform)?;
            objects.push(Object { shape: Shape::Mesh(m.mesh.clone()), transform, material, light: None });
        }
        if scene_lights {
            for l in &imported.lights {
                extra_lights.push((file_path.clone(), moved_light(l, &object_matrix)));
            }
        }
        if use_camera {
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
            camera =
                self::camera(&moved, &settings).map_err(|e| BuildError::new(file_path.clone(), e.message, e.help))?;
        }
    }
    let mut warnings = files.warnings;

    let mut lights = Vec::with_capacity(desc.lights.len());
    for (i, l) in desc.lights.iter().enumerate() {
        let light = light(&FieldPath::key("lights").index(i), l)?;
        if let Light::Quad(q) = &light {
            // The emitter is also a surface that camera rays can see; it reflects nothing.
            let black = materials.len() as u32;
            materials.push(Material {
                name: format!("<light {i}>"),
                bsdf: Bsdf::Lambert(Lambert { reflectance: Rgb::ZERO }),
            });
            objects.push(Object {
                shape: Shape::Quad(q.quad),
                transform: None,
                material: black,
                light: Some(lights.len() as u32),
            });
        }
        lights.push(light);
    }
    for (path, l) in &extra_lights {
        match light(path, l) {
            Ok(light) => lights.push(light),
            Err(e) => warnings.push(format!("{path}: a light of the file is skipped: {}", e.message)),
        }
    }

    let top_level = TopLevel::build(&objects);
    let mut geometry_stats = files.stats;
    geometry_stats.instanced_triangles =
        objects.iter().map(|o| if let Shape::Mesh(m) = &o.shape { m.triangle_count() } else { 0 }).sum();
    let top = top_level.bvh_stats();
    geometry_stats.bvh_nodes += top.nodes;
    geometry_stats.bytes += top.bytes;
    geometry_stats.build_seconds = started.elapsed().as_secs_f64();

    Ok(Scene {
        settings,
        camera,
        integrator: Integrator::Direct,
        background,
        objects,
        materials,
        lights,
        info: desc.info.clone(),
        top_level,
        warnings,
        geometry_stats,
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

/// Mesh files read so far, each once: the same file named twice is instanced, not copied.
#[derive(Default)]
struct Files {
    loaded: HashMap<PathBuf, (Arc<Imported>, u32)>,
    warnings: Vec<String>,
    stats: GeometryStats,
}

impl Files {
    /// The file's contents and the index of its first material in `materials` (added on first load).
    fn load(
        &mut self,
        path: &FieldPath,
        base_dir: &Path,
        file: &str,
        materials: &mut Vec<Material>,
    ) -> Result<(Arc<Imported>, u32)> {
        let full = base_dir.join(file);
        let key = full.canonicalize().unwrap_or_else(|_| full.clone());
        if let Some((imported, offset)) = self.loaded.get(&key) {
            return Ok((imported.clone(), *offset));
        }
        let imported = import::import(&full).map_err(|e| {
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
        })?;
        let offset = materials.len() as u32;
        for (k, (name, m)) in imported.materials.iter().enumerate() {
            let bsdf = material(&path.index(k), m).map_err(|e| {
                BuildError::new(path.clone(), format!("{file}: material `{name}`: {}", e.message), e.help)
            })?;
            materials.push(Material { name: format!("{file}#{name}"), bsdf });
        }
        self.warnings.extend(imported.warnings.iter().cloned());
        let mut seen = std::collections::HashSet::new();
        for m in &imported.meshes {
            if seen.insert(Arc::as_ptr(&m.mesh)) {
                self.stats.meshes += 1;
                self.stats.triangles += m.mesh.triangle_count();
                self.stats.bvh_nodes += m.mesh.bvh_stats().nodes;
                self.stats.bytes += m.mesh.bytes();
            }
        }
        let imported = Arc::new(imported);
        self.loaded.insert(key, (imported.clone(), offset));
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
    Ok(RenderSettings { width: r.width, height: r.height, spp: r.spp, seed: r.seed, display })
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

fn material(path: &FieldPath, m: &MaterialDesc) -> Result<Bsdf> {
    Ok(match *m {
        MaterialDesc::Lambert { reflectance } => {
            Bsdf::Lambert(Lambert { reflectance: albedo(&path.at("reflectance"), reflectance)? })
        }
        MaterialDesc::OrenNayar { reflectance, sigma } => Bsdf::OrenNayar(OrenNayar::new(
            albedo(&path.at("reflectance"), reflectance)?,
            non_negative(&path.at("sigma"), sigma, "sigma is the slope deviation in radians, e.g. 0.3")?,
        )),
        MaterialDesc::Plastic { diffuse, specular, shininess, specular_form } => Bsdf::Plastic(Plastic {
            diffuse: albedo(&path.at("diffuse"), diffuse)?,
            specular: albedo(&path.at("specular"), specular)?,
            shininess: non_negative(&path.at("shininess"), shininess, "the Phong exponent is ≥ 0; 8 to 256 are usual")?,
            form: match specular_form {
                SpecularFormDesc::Classic => SpecularForm::Classic,
                SpecularFormDesc::Normalized => SpecularForm::Normalized,
            },
        }),
        MaterialDesc::CookTorrance { diffuse, specular, roughness, metalness, geometry, diffuse_sigma } => {
            let roughness = unit_interval(&path.at("roughness"), roughness, "roughness σ lies in [0, 1] (α = σ²)")?;
            let diffuse_sigma = match diffuse_sigma {
                Some(s) => non_negative(&path.at("diffuse_sigma"), s, "the Oren-Nayar σ is in radians, e.g. 0.3")?,
                None => roughness,
            };
            Bsdf::CookTorrance(CookTorrance::new(
                albedo(&path.at("diffuse"), diffuse)?,
                diffuse_sigma,
                albedo(&path.at("specular"), specular)?,
                roughness,
                unit_interval(&path.at("metalness"), metalness, "metalness lies in [0, 1]")?,
                match geometry {
                    GeometryDesc::Smith => Geometry::Smith,
                    GeometryDesc::SchlickGgx => Geometry::SchlickGgx,
                },
            ))
        }
    })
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

fn light(path: &FieldPath, l: &LightDesc) -> Result<Light> {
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
            let quad = parallelogram(path, corner, edge_u, edge_v)?;
            let radiance = match (radiance, power) {
                (Some(r), None) => colour(&path.at("radiance"), r, None)?,
                (None, Some(p)) => QuadLight::radiance_from_power(colour(&path.at("power"), p, None)?, quad.area()),
                _ => {
                    return Err(BuildError::new(
                        path.clone(),
                        "a quad light needs exactly one of `radiance` and `power`",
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
            Light::Quad(QuadLight { quad, radiance, samples })
        }
    })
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

fn albedo(path: &FieldPath, c: RgbDesc) -> Result<Rgb> {
    colour(path, c, Some(1.0))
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
