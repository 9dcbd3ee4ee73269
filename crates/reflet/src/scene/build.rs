//! Description → runtime scene: every value is validated once here, with an error that names it.

use super::desc::*;
use super::error::{BuildError, FieldPath, closest};
use super::{Object, RenderSettings, Scene};
use crate::bsdf::{Bsdf, CookTorrance, Geometry, Lambert, OrenNayar, Plastic, SpecularForm};
use crate::camera::Camera;
use crate::color::Rgb;
use crate::film::Display;
use crate::geometry::{Disk, Plane, Quad, Shape, Sphere, Triangle};
use crate::integrator::Integrator;
use crate::light::{DirectionalLight, Light, PointLight, QuadLight, SpotLight};
use crate::material::Material;
use glam::Vec3;
use std::collections::HashMap;

/// The largest image side accepted, in pixels.
pub const MAX_SIDE: u32 = 65_536;
/// The largest image accepted, in pixels (8192², about 2.4 GB of film).
pub const MAX_PIXELS: u64 = 1 << 26;
/// The largest sample count per pixel accepted.
pub const MAX_SPP: u32 = 1 << 20;
/// The largest number of samples per shading point of an area light.
pub const MAX_LIGHT_SAMPLES: u32 = 4096;

type Result<T> = std::result::Result<T, BuildError>;

/// Validates `desc` and builds the scene it describes.
pub fn build(desc: &SceneDesc) -> Result<Scene> {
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
    for (i, l) in desc.lights.iter().enumerate() {
        let light = light(&FieldPath::key("lights").index(i), l)?;
        if let Light::Quad(q) = &light {
            // The emitter is also a surface that camera rays can see; it reflects nothing.
            let black = materials.len() as u32;
            materials.push(Material {
                name: format!("<light {i}>"),
                bsdf: Bsdf::Lambert(Lambert { reflectance: Rgb::ZERO }),
            });
            objects.push(Object { shape: Shape::Quad(q.quad), material: black, light: Some(lights.len() as u32) });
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
        info: desc.info.clone(),
        content_hash: super::content_hash(desc),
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
