//! Description → runtime scene: every value is validated once here, with an error that names it.

use super::desc::*;
use super::error::{BuildError, FieldPath, closest};
use super::{Object, RenderSettings, Scene};
use crate::bsdf::fresnel::{METALS, metal};
use crate::bsdf::microfacet::Ggx;
use crate::bsdf::{
    Bsdf, Conductor, CookTorrance, Eon, Fresnel, Fujii, Geometry, Lambert, MetalRough, OrenNayar, Plastic,
    RoughPlastic, SpecularForm,
};
use crate::camera::Camera;
use crate::color::Rgb;
use crate::film::Display;
use crate::geometry::{Disk, Plane, Quad, Shape, Sphere, Triangle};
use crate::integrator::Integrator;
use crate::light::{
    AreaLight, DirectionalLight, EnvironmentImage, EnvironmentLight, EnvironmentMap, Light, PointLight, SpotLight,
};
use crate::material::Material;
use crate::sampling::SamplerKind;
use glam::Vec3;
use std::collections::HashMap;
use std::path::Path;

/// The largest image side accepted, in pixels.
pub const MAX_SIDE: u32 = 65_536;
/// The largest image accepted, in pixels (8192², about 2.4 GB of film).
pub const MAX_PIXELS: u64 = 1 << 26;
/// The largest sample count per pixel accepted.
pub const MAX_SPP: u32 = 1 << 20;
/// The largest number of samples per shading point of an area light.
pub const MAX_LIGHT_SAMPLES: u32 = 4096;

type Result<T> = std::result::Result<T, BuildError>;

/// Validates `desc` and builds the scene it describes; files it names are found relative to `base_dir`.
pub fn build(desc: &SceneDesc, base_dir: &Path) -> Result<Scene> {
    let settings = render_settings(&desc.render)?;
    let camera = camera(&desc.camera, &settings)?;
    let background = colour(&FieldPath::key("render").at("background"), desc.render.background, None)?;

    let mut materials = Vec::with_capacity(desc.materials.len());
    let mut by_name = HashMap::new();
    for (name, m) in &desc.materials {
        by_name.insert(name.as_str(), materials.len() as u32);
        materials.push(Material { name: name.clone(), bsdf: material(&FieldPath::key("materials").at(name), m)? });
    }

    let mut objects = Vec::with_capacity(desc.objects.len());
    for (i, o) in desc.objects.iter().enumerate() {
        let path = FieldPath::key("objects").index(i);
        let shape = shape(&path.at("shape"), &o.shape)?;
        let Some(&material) = by_name.get(o.material.as_str()) else {
            let help = match closest(&o.material, desc.materials.keys().map(String::as_str)) {
                Some(near) => format!("did you mean `{near}`?"),
                None if desc.materials.is_empty() => "add a [materials.NAME] table".to_owned(),
                None => format!(
                    "define [materials.{}] or use one of: {}",
                    o.material,
                    desc.materials.keys().cloned().collect::<Vec<_>>().join(", ")
                ),
            };
            return Err(BuildError::new(
                path.at("material"),
                format!("object {i} uses material `{}`, which the scene does not define", o.material),
                help,
            ));
        };
        objects.push(Object { shape, material, light: None });
    }

    let mut lights = Vec::with_capacity(desc.lights.len());
    // Emissive objects are area lights whose surface is the object itself.
    for (i, o) in desc.objects.iter().enumerate() {
        let Some(emission) = o.emission else { continue };
        let path = FieldPath::key("objects").index(i).at("emission");
        let radiance = colour(&path, emission, None)?;
        if !AreaLight::can_emit(&objects[i].shape) {
            return Err(BuildError::new(
                path,
                "an infinite plane cannot emit",
                "use a quad or a disk for an emitting floor or wall",
            ));
        }
        objects[i].light = Some(lights.len() as u32);
        lights.push(Light::Area(AreaLight { shape: objects[i].shape.clone(), radiance, samples: 1 }));
    }
    let mut environment = None;
    for (i, l) in desc.lights.iter().enumerate() {
        let path = FieldPath::key("lights").index(i);
        let light = light(&path, l, base_dir)?;
        match &light {
            Light::Area(a) => {
                // The emitter is also a surface that camera rays can see; it reflects nothing.
                let black = materials.len() as u32;
                materials.push(Material {
                    name: format!("<light {i}>"),
                    bsdf: Bsdf::Lambert(Lambert { reflectance: Rgb::ZERO }),
                });
                objects.push(Object { shape: a.shape.clone(), material: black, light: Some(lights.len() as u32) });
            }
            Light::Environment(_) if environment.is_some() => {
                return Err(BuildError::new(
                    path.at("type"),
                    "a scene has at most one environment light",
                    "merge the environments into one map",
                ));
            }
            Light::Environment(_) => environment = Some(lights.len() as u32),
            _ => {}
        }
        lights.push(light);
    }

    Ok(Scene {
        settings,
        camera,
        integrator: Integrator::Direct,
        background,
        objects,
        materials,
        lights,
        environment,
        info: desc.info.clone(),
    })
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
    Ok(RenderSettings { width: r.width, height: r.height, spp: r.spp, seed: r.seed, sampler, display })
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

/// Validates one material description and builds its reflectance model; errors name fields under `path`
/// (a scene's `materials.NAME`, or `material` for one given inline).
pub fn material(path: &FieldPath, m: &MaterialDesc) -> Result<Bsdf> {
    Ok(match *m {
        MaterialDesc::Lambert { reflectance } => {
            Bsdf::Lambert(Lambert { reflectance: albedo(&path.at("reflectance"), reflectance)? })
        }
        MaterialDesc::OrenNayar { reflectance, model, sigma, roughness } => {
            let reflectance = albedo(&path.at("reflectance"), reflectance)?;
            match model {
                OrenNayarModelDesc::Qualitative => {
                    if roughness.is_some() {
                        return Err(BuildError::new(
                            path.at("roughness"),
                            "the qualitative Oren-Nayar model takes `sigma`, not `roughness`",
                            "give sigma (the slope deviation in radians, e.g. 0.3), or set model = \"fujii\" or \"eon\", which take roughness in [0, 1]",
                        ));
                    }
                    let sigma = non_negative(
                        &path.at("sigma"),
                        sigma.unwrap_or(0.0),
                        "sigma is the slope deviation in radians, e.g. 0.3",
                    )?;
                    Bsdf::OrenNayar(OrenNayar::new(reflectance, sigma))
                }
                OrenNayarModelDesc::Fujii | OrenNayarModelDesc::Eon => {
                    let name = if model == OrenNayarModelDesc::Fujii { "fujii" } else { "eon" };
                    if sigma.is_some() {
                        return Err(BuildError::new(
                            path.at("sigma"),
                            format!("the {name} Oren-Nayar model takes `roughness`, not `sigma`"),
                            "give roughness in [0, 1] (OpenPBR's diffuse roughness), or set model = \"qualitative\" to use sigma in radians",
                        ));
                    }
                    let roughness =
                        unit_interval(&path.at("roughness"), roughness.unwrap_or(0.0), "roughness lies in [0, 1]")?;
                    if model == OrenNayarModelDesc::Fujii {
                        Bsdf::Fujii(Fujii { reflectance, roughness })
                    } else {
                        Bsdf::Eon(Eon { reflectance, roughness })
                    }
                }
            }
        }
        MaterialDesc::Plastic { diffuse, specular, shininess, specular_form } => Bsdf::Plastic(Plastic {
            diffuse: albedo(&path.at("diffuse"), diffuse)?,
            specular: albedo(&path.at("specular"), specular)?,
            shininess: non_negative(&path.at("shininess"), shininess, "the Phong exponent is ≥ 0; 8 to 256 are usual")?,
            form: match specular_form {
                SpecularFormDesc::Classic => SpecularForm::Classic,
                SpecularFormDesc::Normalized => SpecularForm::Normalized,
            },
        }),
        MaterialDesc::CookTorrance {
            diffuse,
            specular,
            roughness,
            metalness,
            geometry,
            diffuse_sigma,
            multiscatter,
        } => {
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
            )
            .with_multiscatter(match (geometry, multiscatter) {
                (GeometryDesc::SchlickGgx, Some(true)) => {
                    return Err(BuildError::new(
                        path.at("multiscatter"),
                        "multiscatter = true needs geometry = \"smith\"",
                        "the energy-compensation tables are computed for the height-correlated Smith G2; use geometry = \"smith\" or multiscatter = false",
                    ));
                }
                (GeometryDesc::SchlickGgx, _) => false,
                (GeometryDesc::Smith, m) => m.unwrap_or(true),
            }))
        }
        MaterialDesc::Conductor {
            ref metal,
            eta,
            k,
            base_color,
            specular_color,
            roughness,
            roughness_u,
            roughness_v,
            multiscatter,
        } => Bsdf::Conductor(Conductor::new(
            conductor_ggx(path, roughness, roughness_u, roughness_v)?,
            conductor_fresnel(path, metal.as_deref(), eta, k, base_color, specular_color)?,
            multiscatter,
        )),
        MaterialDesc::MetalRough { base_color, metallic, roughness, multiscatter } => {
            Bsdf::MetalRough(MetalRough::new(
                albedo(&path.at("base_color"), base_color)?,
                unit_interval(&path.at("metallic"), metallic, "metallic lies in [0, 1]")?,
                unit_interval(&path.at("roughness"), roughness, "roughness lies in [0, 1] (α = r²)")?,
                multiscatter,
            ))
        }
        MaterialDesc::RoughPlastic { diffuse, roughness, ior } => {
            if !(ior.is_finite() && ior >= 1.0) {
                return Err(BuildError::new(
                    path.at("ior"),
                    format!("ior = {ior} is not a dielectric's index of refraction"),
                    "give an index ≥ 1, e.g. 1.5 for plastic",
                ));
            }
            Bsdf::RoughPlastic(RoughPlastic::new(
                albedo(&path.at("diffuse"), diffuse)?,
                unit_interval(&path.at("roughness"), roughness, "roughness lies in [0, 1] (α = r²)")?,
                ior,
            ))
        }
    })
}

fn conductor_ggx(path: &FieldPath, r: Option<f32>, ru: Option<f32>, rv: Option<f32>) -> Result<Ggx> {
    let help = "roughness lies in [0, 1] (α = r²)";
    match (r, ru, rv) {
        (Some(_), Some(_), _) | (Some(_), _, Some(_)) => Err(BuildError::new(
            path.at(if ru.is_some() { "roughness_u" } else { "roughness_v" }),
            "give either `roughness` or `roughness_u` and `roughness_v`, not both",
            "remove `roughness` for an anisotropic surface, or the two anisotropic ones for an isotropic surface",
        )),
        (None, Some(u), Some(v)) => Ok(Ggx::from_roughness_xy(
            unit_interval(&path.at("roughness_u"), u, help)?,
            unit_interval(&path.at("roughness_v"), v, help)?,
        )),
        (None, Some(_), None) | (None, None, Some(_)) => Err(BuildError::new(
            path.at(if ru.is_some() { "roughness_u" } else { "roughness_v" }),
            "an anisotropic conductor needs both `roughness_u` and `roughness_v`",
            "give both, or a single `roughness`",
        )),
        (r, None, None) => Ok(Ggx::from_roughness(unit_interval(&path.at("roughness"), r.unwrap_or(0.3), help)?)),
    }
}

fn conductor_fresnel(
    path: &FieldPath,
    name: Option<&str>,
    eta: Option<RgbDesc>,
    k: Option<RgbDesc>,
    base_color: Option<RgbDesc>,
    specular_color: Option<RgbDesc>,
) -> Result<Fresnel> {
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
            Some(m) => Ok(Fresnel::Conductor { eta: m.eta, k: m.k }),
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
        (Some(e), Some(k), _) => {
            Ok(Fresnel::Conductor { eta: colour(&path.at("eta"), e, None)?, k: colour(&path.at("k"), k, None)? })
        }
        (Some(_), None, _) | (None, Some(_), _) => Err(BuildError::new(
            path.at(if eta.is_some() { "eta" } else { "k" }),
            "a complex index of refraction needs both `eta` and `k`",
            "give both, per channel, e.g. eta = [0.14, 0.34, 1.49], k = [3.70, 2.55, 1.91] for gold",
        )),
        (None, None, Some(b)) => Ok(Fresnel::f82_tint(
            albedo(&path.at("base_color"), b)?,
            albedo(&path.at("specular_color"), specular_color.unwrap_or(RgbDesc([1.0; 3])))?,
        )),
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

fn light(path: &FieldPath, l: &LightDesc, base_dir: &Path) -> Result<Light> {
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
        LightDesc::Environment { radiance, ref file, scale, rotation } => {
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
                (None, Some(f)) => {
                    EnvironmentMap::Image(Box::new(environment_image(&path.at("file"), &base_dir.join(f))?))
                }
                _ => {
                    return Err(BuildError::new(
                        path.clone(),
                        "an environment light needs exactly one of `radiance` and `file`",
                        "give radiance = [r, g, b] in W/(m² sr), or file = \"sky.exr\" (an equirectangular .exr or .hdr)",
                    ));
                }
            };
            Light::Environment(EnvironmentLight { map, scale, rotation: rotation.to_radians() })
        }
    })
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
    Ok(Light::Area(AreaLight { shape, radiance, samples }))
}

/// Reads an equirectangular radiance image (.exr or .hdr, linear).
fn environment_image(path: &FieldPath, file: &Path) -> Result<EnvironmentImage> {
    let img = image::open(file).map_err(|e| {
        BuildError::new(
            path.clone(),
            format!("cannot read the environment image {}: {e}", file.display()),
            "give the path of an .exr or .hdr file, relative to the scene file",
        )
    })?;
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
    Ok(EnvironmentImage::new(w, h, texels))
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

#[cfg(test)]
mod tests {
    use crate::bsdf::Bsdf;
    use crate::scene::{Overrides, SceneError, SceneFormat, load_str};

    fn scene_with(material: &str) -> String {
        format!("[camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, 1]\n\n[materials.m]\n{material}\n")
    }

    fn build(material: &str) -> Result<Bsdf, SceneError> {
        let scene = load_str("test.toml", &scene_with(material), SceneFormat::Toml, &Overrides::default())?;
        Ok(scene.materials[0].bsdf)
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
