//! Auxiliary outputs (AOVs): per-pixel images beside the rendered one, for denoisers and for debugging.
//!
//! Each is taken with the camera rays of the image's own samples (the same pixel positions, so the same
//! box filter), at the first hit the integrator finds, and averaged like the image:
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
//!
//! The integrators take them in their own loops, from the hits and the shading they compute ([`at_hit`],
//! and lane-wise [`lane_wise`]); [`render_band`] takes them alone, one ray at a time, for a resumed render whose AOVs are
//! behind its image. Every form gives [`sample`]'s values bit for bit.

use super::band::{AovAccumulator, BandReport, BandTask, Context};
use super::lanes::LaneObjects;
use crate::bsdf::random_triple;
use crate::color::Rgb;
use crate::geometry::packet::Rays;
use crate::geometry::{Hit, Ray};
use crate::material::Shading;
use crate::math::{face_toward, face_toward_both, offset_ray_origin};
use crate::scene::{PacketHits, Scene};
use crate::simd::{F32s, LANES, Mask, Vec3s, select, to_bools};
use glam::{Vec2, Vec3};
use std::sync::atomic::{AtomicBool, Ordering};

pub use crate::film::Aov;

/// The longest chain of mirrors and glass the albedo follows before giving up (and giving 0).
pub const MAX_DELTA_BOUNCES: u32 = 16;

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
    at_hit(scene, ray, &first, &scene.shading(&first, -ray.dir), key, sample)
}

/// [`sample`] where the camera ray `ray` first meets `first`, whose material gives `shading` (as
/// [`Scene::shading`] gives it toward `-ray.dir`: the integrators pass the shading they compute anyway).
pub fn at_hit(scene: &Scene, ray: &Ray, first: &Hit, shading: &Shading, key: u64, sample: u32) -> AovSample {
    let toward_camera = -ray.dir;
    // The shading normal as the BSDF sees it (a normal map's, where there is one).
    let normal = face_toward(shading.normal, toward_camera);
    if !shading.bsdf.is_delta() {
        // The loop's first bounce, without copying the shading: `Rgb::ONE` times the base colour is it.
        return AovSample { albedo: shading.bsdf.base_colour(), normal, depth: first.t };
    }
    let mut albedo = Rgb::ZERO;
    let mut through = Rgb::ONE;
    let (mut hit, mut ray, mut shading) = (*first, *ray, shading.clone());
    for bounce in 0..MAX_DELTA_BOUNCES {
        let bsdf = &shading.bsdf;
        if !bsdf.is_delta() {
            albedo = through * bsdf.base_colour();
            break;
        }
        // The path tracer's frame: glass keeps the shape's normal, other surfaces face the viewer.
        let wo_world = -ray.dir;
        let ns =
            if bsdf.transmits() { shading.normal } else { face_toward_both(hit.normal, shading.normal, wo_world).1 };
        let frame = shading.frame(ns);
        let (uc, _) = random_triple(key ^ 0xa0f5_3c1d_9e27_b468, u64::from(sample) << 8 | u64::from(bounce));
        let Some(s) = bsdf.sample(frame.to_local(wo_world), uc, Vec2::ZERO) else { break };
        through *= bsdf.base_colour();
        let wi = frame.to_world(s.wi).normalize();
        ray = Ray { origin: offset_ray_origin(hit.point, face_toward(hit.normal, wi)), dir: wi };
        match scene.intersect(&ray, f32::INFINITY) {
            Some(next) => hit = next,
            None => break,
        }
        shading = scene.shading(&hit, -ray.dir);
    }
    AovSample { albedo, normal, depth: first.t }
}

/// The AOV values of a packet's camera samples, lane by lane.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct AovLanes {
    /// [`AovSample::albedo`], lane-wise.
    pub albedo: Vec3s,
    /// [`AovSample::normal`], lane-wise.
    pub normal: Vec3s,
    /// [`AovSample::depth`], lane-wise.
    pub depth: F32s,
}

impl AovLanes {
    /// Lane `i`.
    #[inline]
    pub fn get(&self, i: usize) -> AovSample {
        AovSample { albedo: self.albedo.lane(i), normal: self.normal.lane(i), depth: self.depth.as_array()[i] }
    }

    /// Lane `i` becomes `s`.
    #[inline]
    pub fn set(&mut self, i: usize, s: &AovSample) {
        self.albedo.set_lane(i, s.albedo);
        self.normal.set_lane(i, s.normal);
        self.depth.as_mut_array()[i] = s.depth;
    }
}

/// [`sample`] for the lanes `wanted` of a packet of camera rays whose nearest hits are `hits`, on
/// `objects` (gathered from them), `normal` being the geometric normals of the lane-wise surfaces
/// ([`LaneObjects::surfaces`], either orientation): lane-wise on the surfaces whose base colour `objects`
/// holds (untextured, untransformed spheres and flat shapes that are not mirrors or glass), zero
/// elsewhere; and the lanes hit that are left for [`at_hit`]. The integrators take those where they shade
/// the lanes one at a time, from the shading they compute anyway; [`at_hits`] takes the rest.
#[inline(always)]
pub(crate) fn lane_wise(
    objects: &LaneObjects,
    rays: &Rays,
    hits: &PacketHits,
    wanted: Mask,
    normal: Vec3s,
) -> (AovLanes, Mask) {
    // These shapes' shading normal is their geometric one, turned toward the camera.
    let normal = Vec3s::select(normal.dot(-rays.dir).simd_lt(F32s::ZERO), -normal, normal);
    let hit = wanted & hits.hit();
    let lane_wise = hit & objects.albedo_known;
    let none = Vec3s::default();
    // The albedo's first bounce computes Rgb::ONE times the base colour: the base colour itself.
    let out = AovLanes {
        albedo: Vec3s::select(lane_wise, objects.albedo, none),
        normal: Vec3s::select(lane_wise, normal, none),
        depth: select(lane_wise, hits.t, F32s::ZERO),
    };
    (out, hit & !objects.albedo_known)
}

/// The AOVs of the lanes `lanes` of a packet ([`lane_wise`]'s leftovers that no integrator shaded), each
/// by [`at_hit`] from its hit record and shading, computed here, into `out`.
#[inline(never)]
pub(crate) fn at_hits(scene: &Scene, rays: &Rays, hits: &PacketHits, lanes: Mask, seeds: &Seeds, out: &mut AovLanes) {
    if !lanes.any() {
        return;
    }
    let lanes = to_bools(lanes);
    for i in (0..LANES).filter(|&i| lanes[i]) {
        if let Some((object, h)) = hits.get(i) {
            let ray = rays.get(i);
            let first = scene.hit_record(&ray, object, &h);
            out.set(i, &at_hit(scene, &ray, &first, &scene.shading(&first, -ray.dir), seeds.keys[i], seeds.samples[i]));
        }
    }
}

/// What seeds a packet's AOVs: the keys of its lanes' pixels and their sample indices.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Seeds {
    /// The pixels' keys.
    pub keys: [u64; LANES],
    /// The samples' indices.
    pub samples: [u32; LANES],
}

/// The AOVs alone of `task` (its `image` is `None`), one camera ray at a time: for a resumed render
/// whose AOVs are behind its image.
pub fn render_band(cx: &Context, task: BandTask, cancel: &AtomicBool) -> BandReport {
    let mut report = BandReport::default();
    let Some(mut aovs) = task.aovs else { return report };
    let width = cx.settings.width;
    for i in 0..aovs.sums.len() / aovs.kinds.len() {
        let (x, y) = (i as u32 % width, task.y0 + i as u32 / width);
        let key = cx.key(x, y);
        let mut acc = AovAccumulator::default();
        for s in task.samples.clone() {
            if cancel.load(Ordering::Relaxed) {
                report.cancelled = true;
                return report;
            }
            let c = cx.camera_sample(key, x, y, s);
            acc.add(aovs.kinds, &sample(cx.scene, &c.ray, key, s));
        }
        aovs.set(i, &acc);
    }
    report
}
