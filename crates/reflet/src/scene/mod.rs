//! Scenes: the file format ([`desc`]), reading it ([`load`]), building the runtime scene ([`build`]),
//! and the runtime [`Scene`] the renderer reads. How it is rendered comes beside it, in
//! [`RenderSettings`](crate::settings::RenderSettings).

pub mod advice;
pub mod build;
mod content_hash;
pub mod desc;
pub mod error;
pub mod export;
pub mod import;
pub mod load;
mod measured_file;
pub mod params;
pub mod schema;
mod texture_desc;
mod textures;

pub use content_hash::{ContentHasher, content_hash, content_hasher};
pub use error::SceneError;
pub use load::{LoadOptions, Overrides, SceneFormat, load_file, load_file_with, load_str, load_str_in};

pub use crate::geometry::{Hit, Object};
pub use crate::settings::RenderSettings;
pub use crate::trace::{PacketHits, TopLevel};

use crate::camera::Camera;
use crate::color::Rgb;
use crate::distribution::Distribution1D;
use crate::geometry::packet::Rays;
use crate::geometry::{PrimHit, Ray};
use crate::light::Light;
use crate::material::{Material, Shading};
use crate::simd::{F32s, LANES, Lanes, Mask};
use glam::Vec3;

/// Sizes of the scene's geometry, for `--stats`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GeometryStats {
    /// Distinct meshes (an instanced mesh counts once).
    pub meshes: usize,
    /// Triangles stored (instanced meshes once).
    pub triangles: usize,
    /// Triangles seen (instanced meshes once per instance).
    pub instanced_triangles: usize,
    /// BVH nodes, the meshes' and the top level's.
    pub bvh_nodes: usize,
    /// SIMD blocks of spheres, quads and disks tested beside the top level's BVH.
    pub shape_blocks: usize,
    /// Bytes of meshes and BVHs.
    pub bytes: usize,
    /// Time spent loading mesh files and building BVHs, seconds.
    pub build_seconds: f64,
    /// Triangles of the meshes left out of their BVHs as repeats of another (the same corners).
    pub duplicate_triangles: usize,
    /// Triangles left out of their BVHs for having no area.
    pub degenerate_triangles: usize,
}

/// The runtime scene: validated, ready to render, read-only.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The camera.
    pub camera: Camera,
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
    /// The acceleration structure over `objects`; rebuild it with [`Scene::rebuild_accel`] after
    /// changing them.
    pub top_level: TopLevel,
    /// Things worth telling the user that did not stop the build (an absent MTL file, say).
    pub warnings: Vec<String>,
    /// Geometry sizes and build time.
    pub geometry_stats: GeometryStats,
    /// Whether a material reads texture coordinates: hits compute them only then.
    pub needs_uv: bool,
    /// A hash of everything in the description and the files it names that changes the film's samples,
    /// the render settings included, except the sample count and the seed (see [`content_hash`]): a
    /// checkpoint stores it, and resuming against a scene with another hash is refused.
    pub content_hash: u64,
    /// Every file read to build the scene (the scene file, meshes, textures, …): no output may replace
    /// one of them ([`crate::io::check_output`]).
    pub inputs: Vec<crate::io::FileId>,
}

impl Scene {
    /// Rebuilds the top level after `objects` changed.
    pub fn rebuild_accel(&mut self) {
        self.top_level = TopLevel::build(&self.objects);
    }

    /// The full hit record of object `i`'s hit `h`.
    #[inline]
    pub fn hit_record(&self, ray: &Ray, i: u32, h: &PrimHit) -> Hit {
        let s = self.objects[i as usize].surface(ray, h, self.needs_uv);
        Hit {
            t: h.t,
            point: s.point,
            normal: s.geometric_normal,
            shading_normal: s.shading_normal,
            uv: s.uv,
            object: i,
            prim: h.prim,
        }
    }

    /// The nearest surface along `ray` closer than `t_max`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<Hit> {
        let (i, h) = self.top_level.nearest(&self.objects, ray, t_max)?;
        Some(self.hit_record(ray, i, &h))
    }

    /// Whether any surface lies along `ray` closer than `t_max`.
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        self.top_level.occluded(&self.objects, ray, t_max)
    }

    /// The nearest object along each lane of `rays` closer than its `t_max` (0 for an unused lane),
    /// lane-wise ([`TopLevel::nearest_packet`]).
    #[inline(always)]
    pub fn nearest_packet(&self, rays: &Rays, t_max: F32s) -> PacketHits {
        self.top_level.nearest_packet(&self.objects, rays, t_max)
    }

    /// [`Scene::intersect`] for each lane of `rays` closer than its `t_max` (0 for an unused lane), into
    /// `hits`: the same hits, bit for bit, with the analytic shapes tested on every lane at once.
    pub fn intersect_packet(&self, rays: &Rays, t_max: &Lanes, hits: &mut [Option<Hit>; LANES]) {
        let nearest = self.nearest_packet(rays, F32s::new(*t_max));
        for (lane, hit) in hits.iter_mut().enumerate() {
            *hit = nearest.get(lane).map(|(i, h)| self.hit_record(&rays.get(lane), i, &h));
        }
    }

    /// [`Scene::occluded`] for each lane of `rays` with its `t_max` (0 for an unused lane, which is
    /// reported unoccluded), as a mask ([`TopLevel::occluded_packet`]).
    #[inline(always)]
    pub fn occluded_packet(&self, rays: &Rays, t_max: F32s) -> Mask {
        self.top_level.occluded_packet(&self.objects, rays, t_max)
    }

    /// The BSDF and shading normal at a hit seen from `wo` (toward the viewer): its material's, the
    /// tangents computed only if a normal map needs them; black behind a front-only material.
    #[inline]
    pub fn shading(&self, hit: &Hit, wo: Vec3) -> Shading {
        let object = &self.objects[hit.object as usize];
        self.materials[object.material as usize].shading(hit, wo, || object.tangents(hit.prim, hit.point))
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
        for b in self.objects.iter().filter_map(Object::bounds) {
            lo = lo.min(b.min);
            hi = hi.max(b.max);
        }
        (0.5 * (lo + hi), (0.5 * (hi - lo).length()).max(1e-3))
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
