//! Auxiliary outputs (AOVs): per-pixel images beside the rendered one, for denoisers and for debugging.
//!
//! Each is taken with the camera rays of the image's own samples (the same pixel positions, so the same
//! box filter) and averaged like it:
//!
//! * **albedo**: the base colour ([`crate::bsdf::Bsdf::base_colour`]) of the first surface that is not a
//!   delta one; through mirrors and glass the path is followed (up to [`MAX_DELTA_BOUNCES`]), each
//!   multiplying in its reflectance or transmittance, as Open Image Denoise asks of its albedo input.
//!   Glass chooses reflection or refraction with its Fresnel probability, from random numbers of its own
//!   (a hash of the pixel, the sample and the bounce), so the image's samples are not disturbed. A ray
//!   that leaves the scene gives 0.
//! * **normal**: the world-space shading normal of the first surface, turned toward the camera, in
//!   [−1, 1]; 0 where the ray leaves the scene (Open Image Denoise's convention for "no surface").
//! * **depth**: the distance along the camera ray to the first surface (not the z coordinate), in scene
//!   units; 0 where the ray leaves the scene, so a pixel partly covered holds its coverage times the mean
//!   distance.

use crate::bsdf::random_triple;
use crate::color::Rgb;
use crate::geometry::Ray;
use crate::math::{Frame, offset_ray_origin};
use crate::scene::Scene;
use glam::{Vec2, Vec3};

/// The longest chain of mirrors and glass the albedo follows before giving up (and giving 0).
pub const MAX_DELTA_BOUNCES: u32 = 16;

/// One auxiliary output.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Aov {
    /// Base colour of the first non-delta surface.
    Albedo,
    /// Shading normal of the first surface.
    Normal,
    /// Distance to the first surface along the camera ray.
    Depth,
}

impl Aov {
    /// Every AOV, in the order they are documented.
    pub const ALL: [Aov; 3] = [Aov::Albedo, Aov::Normal, Aov::Depth];

    /// The AOV's name, as `--aov` takes it and as its file is named (`out.albedo.exr`).
    pub fn name(self) -> &'static str {
        match self {
            Aov::Albedo => "albedo",
            Aov::Normal => "normal",
            Aov::Depth => "depth",
        }
    }

    /// The AOV of that name.
    pub fn from_name(name: &str) -> Option<Aov> {
        Aov::ALL.into_iter().find(|a| a.name() == name)
    }
}

/// The AOV values of one camera sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AovSample {
    /// Base colour of the first non-delta surface (through delta ones).
    pub albedo: Rgb,
    /// Shading normal of the first surface, toward the camera.
    pub normal: Vec3,
    /// Distance along the ray to the first surface.
    pub depth: f32,
}

impl AovSample {
    /// The value of `aov`, as three channels (depth repeated).
    #[inline]
    pub fn get(&self, aov: Aov) -> Vec3 {
        match aov {
            Aov::Albedo => self.albedo,
            Aov::Normal => self.normal,
            Aov::Depth => Vec3::splat(self.depth),
        }
    }
}

/// The AOVs seen along camera ray `ray`, sample `sample` of the pixel whose key is `key` (the key
/// seeds glass's choices).
pub fn sample(scene: &Scene, ray: &Ray, key: u64, sample: u32) -> AovSample {
    let Some(first) = scene.intersect(ray, f32::INFINITY) else { return AovSample::default() };
    let toward_camera = -ray.dir;
    // The shading normal as the BSDF sees it (a normal map's, where there is one).
    let first_normal = scene.shading(&first).normal;
    let normal = if first_normal.dot(toward_camera) < 0.0 { -first_normal } else { first_normal };
    let mut albedo = Rgb::ZERO;
    let mut through = Rgb::ONE;
    let (mut hit, mut ray) = (first, *ray);
    for bounce in 0..MAX_DELTA_BOUNCES {
        let shading = scene.shading(&hit);
        let bsdf = shading.bsdf;
        if !bsdf.is_delta() {
            albedo = through * bsdf.base_colour();
            break;
        }
        // The path tracer's frame: glass keeps the shape's normal, other surfaces face the viewer.
        let wo_world = -ray.dir;
        let ns = if bsdf.transmits() || hit.normal.dot(wo_world) >= 0.0 { shading.normal } else { -shading.normal };
        let frame = Frame::from_normal(ns);
        let (uc, _) = random_triple(key ^ 0xa0f5_3c1d_9e27_b468, u64::from(sample) << 8 | u64::from(bounce));
        let Some(s) = bsdf.sample(frame.to_local(wo_world), uc, Vec2::ZERO) else { break };
        through *= bsdf.base_colour();
        let wi = frame.to_world(s.wi).normalize();
        let side = if hit.normal.dot(wi) >= 0.0 { hit.normal } else { -hit.normal };
        ray = Ray { origin: offset_ray_origin(hit.point, side), dir: wi };
        match scene.intersect(&ray, f32::INFINITY) {
            Some(next) => hit = next,
            None => break,
        }
    }
    AovSample { albedo, normal, depth: first.t }
}
