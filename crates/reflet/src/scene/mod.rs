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
    /// A hash of everything in the description that changes the film's samples, except the sample count
    /// and the seed (see [`content_hash`]): a checkpoint stores it, and resuming against a scene with
    /// another hash is refused.
    pub content_hash: u64,
}

/// The hash a [`Scene`] built from `desc` carries: 64-bit FNV-1a over the canonical JSON of the
/// description with the fields that do not change the samples of pixel `(x, y)`'s sample `i` cleared:
/// `[info]` (metadata), `render.display` (how the film is developed, not what it holds), and
/// `render.spp` and `render.seed` (a checkpoint stores those apart, so that a mismatch gets its own
/// message). Being a hash of the parsed description, it does not change when a file is reformatted,
/// commented, reordered, converted between TOML and JSON, or when a default is written out.
///
/// Assets read from other files (meshes, textures) must be folded in by the builder with
/// [`ContentHasher::write`], since the description only names them.
pub fn content_hash(desc: &desc::SceneDesc) -> u64 {
    content_hasher(desc).finish()
}

/// The hasher behind [`content_hash`], for the builder to fold in the assets it reads.
pub fn content_hasher(desc: &desc::SceneDesc) -> ContentHasher {
    let mut canonical = desc.clone();
    canonical.info = Default::default();
    canonical.render.display = desc::DisplayDesc::Srgb;
    canonical.render.spp = 0;
    canonical.render.seed = 0;
    let mut hasher = ContentHasher::default();
    hasher.write(&serde_json::to_vec(&canonical).expect("a description always serialises"));
    hasher
}

/// 64-bit FNV-1a (Fowler, Noll & Vo): not cryptographic, but every input byte changes the result, which
/// is all a check against an accidentally changed scene needs.
#[derive(Clone, Copy, Debug)]
pub struct ContentHasher(u64);

impl Default for ContentHasher {
    fn default() -> Self {
        ContentHasher(0xcbf2_9ce4_8422_2325)
    }
}

impl ContentHasher {
    /// Folds `bytes` in.
    pub fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    /// The hash so far.
    pub fn finish(&self) -> u64 {
        self.0
    }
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
