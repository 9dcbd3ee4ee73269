//! Scenes: the file format ([`desc`]), reading it ([`load`]), building the runtime scene ([`build`]),
//! and the runtime [`Scene`] the renderer reads.

pub mod build;
pub mod desc;
pub mod error;
pub mod load;

pub use error::SceneError;
pub use load::{Overrides, SceneFormat, load_file, load_str};

use crate::camera::Camera;
use crate::color::Rgb;
use crate::distribution::Distribution1D;
use crate::film::Display;
use crate::geometry::{Ray, Shape};
use crate::integrator::Integrator;
use crate::light::Light;
use crate::material::Material;
use glam::Vec3;

/// Image size, sampling and output settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Samples per pixel.
    pub spp: u32,
    /// Seed of every random number.
    pub seed: u64,
    /// The sequence the random numbers come from.
    pub sampler: crate::sampling::SamplerKind,
    /// PNG encoding.
    pub display: Display,
}

/// A shape with its material, and the light it is when it emits.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// Geometry.
    pub shape: Shape,
    /// Index into [`Scene::materials`].
    pub material: u32,
    /// Index into [`Scene::lights`] when the object is an area light's surface.
    pub light: Option<u32>,
}

/// The nearest intersection along a ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance along the ray.
    pub t: f32,
    /// The point, on the surface.
    pub point: Vec3,
    /// Unit geometric normal as the shape defines it (not turned toward the ray).
    pub normal: Vec3,
    /// Index into [`Scene::objects`].
    pub object: u32,
}

/// The runtime scene: validated, ready to render, read-only.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Image and sampling settings.
    pub settings: RenderSettings,
    /// The camera.
    pub camera: Camera,
    /// The integrator.
    pub integrator: Integrator,
    /// Radiance of rays that leave the scene.
    pub background: Rgb,
    /// Every surface.
    pub objects: Vec<Object>,
    /// Every material, indexed by [`Object::material`].
    pub materials: Vec<Material>,
    /// Every light.
    pub lights: Vec<Light>,
    /// Index into [`Scene::lights`] of the environment light, if there is one.
    pub environment: Option<u32>,
    /// Chooses a light in proportion to its power (`None` without lights).
    pub light_selection: Option<Distribution1D>,
    /// The file's metadata.
    pub info: desc::InfoDesc,
}

impl Scene {
    /// The nearest surface along `ray` closer than `t_max`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<Hit> {
        let mut nearest = t_max;
        let mut found = None;
        for (i, o) in self.objects.iter().enumerate() {
            if let Some(t) = o.shape.intersect(ray, nearest) {
                nearest = t;
                found = Some(i);
            }
        }
        let i = found?;
        let shape = &self.objects[i].shape;
        let (point, normal) = shape.point_and_normal(ray, nearest);
        Some(Hit { t: nearest, point, normal, object: i as u32 })
    }

    /// Whether any surface lies along `ray` closer than `t_max`.
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        self.objects.iter().any(|o| o.shape.intersect(ray, t_max).is_some())
    }

    /// Radiance emitted by area light `light` toward direction `w_out` at a point of geometric normal
    /// `n` (as the shape defines it).
    #[inline]
    pub fn emitted(&self, light: u32, n: Vec3, w_out: Vec3) -> Rgb {
        match &self.lights[light as usize] {
            Light::Area(a) => a.emitted(n, w_out),
            _ => Rgb::ZERO,
        }
    }

    /// The scene with its light-selection distribution: each light in proportion to its estimated
    /// power (lights at infinity by their radiance over the scene's cross-section).
    pub fn with_light_selection(mut self) -> Self {
        let (_, radius) = self.bounding_sphere();
        let area = std::f32::consts::PI * radius * radius;
        let powers: Vec<f32> = self.lights.iter().map(|l| l.power(area)).collect();
        self.light_selection = (!powers.is_empty()).then(|| Distribution1D::new(&powers));
        self
    }

    /// The probability that next-event estimation picks light `i`.
    #[inline]
    pub fn light_probability(&self, i: u32) -> f32 {
        self.light_selection.as_ref().map_or(0.0, |d| d.probability(i as usize))
    }

    /// A sphere around every bounded surface and the camera.
    pub fn bounding_sphere(&self) -> (Vec3, f32) {
        let mut lo = self.camera.position();
        let mut hi = lo;
        let mut grow = |p: Vec3| {
            lo = lo.min(p);
            hi = hi.max(p);
        };
        for o in &self.objects {
            match &o.shape {
                Shape::Sphere(s) => {
                    grow(s.center - Vec3::splat(s.radius));
                    grow(s.center + Vec3::splat(s.radius));
                }
                Shape::Disk(d) => {
                    grow(d.center - Vec3::splat(d.radius));
                    grow(d.center + Vec3::splat(d.radius));
                }
                Shape::Quad(q) => {
                    for (a, b) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
                        grow(q.point(a, b));
                    }
                }
                Shape::Triangle(t) => t.vertices.iter().for_each(|&v| grow(v)),
                Shape::Plane(p) => grow(p.point),
            }
        }
        let centre = 0.5 * (lo + hi);
        (centre, (0.5 * (hi - lo).length()).max(1e-3))
    }

    /// Radiance of a ray that leaves the scene in direction `dir`: the environment's, or else the
    /// background colour (which lights nothing).
    #[inline]
    pub fn escaped(&self, dir: Vec3) -> Rgb {
        match self.environment.map(|i| &self.lights[i as usize]) {
            Some(Light::Environment(env)) => env.radiance(dir),
            _ => self.background,
        }
    }
}
