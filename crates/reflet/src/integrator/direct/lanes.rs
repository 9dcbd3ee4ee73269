//! The direct integrator lane by lane, for scenes lit by delta lights only (point, spot, directional):
//! [`li`] takes the camera rays of [`LANES`] pixels through hit points, normals, light samples, shadow
//! rays and sums in lane vectors ([`crate::simd`]), kept in registers from the camera rays to the sums.
//!
//! With delta lights only, a camera sample draws no random numbers past its pixel position, so no
//! sampler is needed. Lanes that hit an untransformed sphere or flat shape (plane, quad, disk) with a
//! constant Lambert BSDF, or one that [`crate::bsdf::lanes::BsdfLanes`] evaluates (Oren-Nayar, Phong,
//! Cook-Torrance), are shaded lane-wise; the other hits (meshes, transformed objects, textures,
//! other BSDFs, emitters) take the scalar [`LitPoint`] one lane at a time, and share the packets of
//! shadow rays and the lane-wise sums. Each lane computes exactly the operations of the scalar
//! [`super::li`], in the same order, so the values are equal bit for bit (the tests check it).

use super::LitPoint;
use crate::bsdf::lanes::BsdfLanes;
use crate::geometry::packet::Rays;
use crate::integrator::SHADOW_EPSILON;
use crate::integrator::aov::{self, AovLanes, Seeds};
use crate::integrator::lanes::{LaneObjects, LaneSurfaces, ObjectLanes};
use crate::light::{DeltaSamples, Light};
use crate::math::{Frame, face_toward, offset_ray_origin};
use crate::scene::Scene;
use crate::simd::{F32s, LANES, Mask, U32s, Vec3s, first_lanes, from_bools, select, select_u32, to_bools};
use glam::Vec2;

/// A scene's objects as the lane-wise shading sees them, for a scene lit by delta lights only; built
/// once per render.
#[derive(Clone, Debug, PartialEq)]
pub struct DeltaLanes {
    objects: ObjectLanes,
}

impl DeltaLanes {
    /// The lane-wise form of `scene`, `None` unless every light is a delta light (the others draw random
    /// numbers per sample, and an environment is seen by rays that escape).
    pub fn new(scene: &Scene) -> Option<Self> {
        if !scene.lights.iter().all(Light::is_delta) || scene.environment.is_some() {
            return None;
        }
        Some(DeltaLanes { objects: ObjectLanes::new(scene) })
    }
}

/// The hit points of a packet, lane-wise (meaningful on the lanes shaded lane-wise).
struct Surfaces {
    point: Vec3s,
    /// Geometric normal turned toward the viewer (the shading normal too: these shapes have no other).
    normal: Vec3s,
    /// Origin of shadow rays.
    origin: Vec3s,
    /// cos θo: the direction to the viewer's z in the shading frame.
    wo_z: F32s,
    /// The lanes shaded lane-wise as Lambert surfaces, of value `f`.
    lambert: Mask,
    f: Vec3s,
    f_nonzero: Mask,
    /// The lanes shaded lane-wise through [`BsdfLanes`].
    lane_bsdf: Mask,
    /// The direction to the viewer.
    wo: Vec3s,
}

/// One light's samples for a packet: the terms if visible and the shadow rays that decide them.
struct LightTerms {
    term: Vec3s,
    shadow: Rays,
    /// Shadow-ray lengths (0 where none is traced).
    length: F32s,
    traced: Mask,
}

/// What [`li`] measured, lane-wise.
#[derive(Clone, Copy, Debug)]
pub struct LaneRadiance {
    /// The radiance estimates.
    pub value: Vec3s,
    /// Rays traced for each.
    pub rays: U32s,
}

#[cfg(test)]
impl LaneRadiance {
    /// Lane `i`.
    pub fn get(&self, i: usize) -> crate::integrator::Radiance {
        crate::integrator::Radiance { value: self.value.lane(i), rays: self.rays.as_array()[i] }
    }
}

/// [`super::li`] for the first `lanes` rays of `rays` in a scene `delta` was built for, the same values
/// bit for bit (the other lanes see the background), and the AOVs of the camera samples `aovs` names if
/// it names them ([`aov::lane_wise`], the other lanes from the shading computed for them).
#[inline(always)]
pub(crate) fn li_and_aovs(
    scene: &Scene,
    delta: &DeltaLanes,
    rays: &Rays,
    lanes: usize,
    aovs: Option<&Seeds>,
) -> (LaneRadiance, Option<AovLanes>) {
    let t_max = select(first_lanes(lanes), F32s::splat(f32::INFINITY), F32s::ZERO);
    let hits = scene.nearest_packet(rays, t_max);
    let hit = hits.hit();
    let objects = delta.objects.gather(hits.object);
    let bsdfs = objects.lane_bsdf.any().then(|| delta.objects.bsdfs(hits.object, objects.lane_bsdf));
    let surfaces = surfaces(rays, hits.t, &objects);
    let mut aovs = aovs.map(|seeds| {
        let (a, others) = aov::lane_wise(&objects, rays, &hits, first_lanes(lanes), surfaces.normal);
        (a, others, seeds)
    });
    let mut value = Vec3s::default();
    let mut count = U32s::splat(1);
    // The other hits, one lane at a time (none, mostly: then no `LitPoint` is built or moved); their AOVs
    // from the shading they compute.
    let slow_lanes = hit & !(objects.lambert | objects.lane_bsdf);
    let slow: Option<[Option<LitPoint>; LANES]> = slow_lanes.any().then(|| {
        let slow = to_bools(slow_lanes);
        let aov_lanes = aovs.as_ref().map_or([false; LANES], |(_, others, _)| to_bools(*others));
        std::array::from_fn(|i| {
            let (object, h) = hits.get(i).filter(|_| slow[i])?;
            let ray = rays.get(i);
            let hit = scene.hit_record(&ray, object, &h);
            let shading = scene.shading(&hit, -ray.dir);
            if let Some((a, _, seeds)) = aovs.as_mut().filter(|_| aov_lanes[i]) {
                a.set(i, &aov::at_hit(scene, &ray, &hit, &shading, seeds.keys[i], seeds.samples[i]));
            }
            Some(LitPoint::from_shading(scene, &ray, &hit, shading))
        })
    });
    let aovs = aovs.map(|(mut a, others, seeds)| {
        // The lanes left that were not shaded one at a time (BSDFs shaded lane-wise without a known albedo).
        aov::at_hits(scene, rays, &hits, others & !slow_lanes, seeds, &mut a);
        a
    });
    let slow = slow.as_ref().map_or(&[][..], |s| &s[..]);
    for (i, s) in slow.iter().enumerate() {
        if let Some(s) = s {
            value.set_lane(i, s.emitted);
        }
    }
    for light in &scene.lights {
        let p = surfaces.point;
        let samples = match light {
            Light::Point(l) => l.delta_sample(p),
            Light::Spot(l) => DeltaSamples::from_lanes(|i| l.delta_sample(p.lane(i))),
            Light::Directional(l) => DeltaSamples::splat(l.delta_sample()),
            Light::Area(_) | Light::Environment(_) => unreachable!("DeltaLanes is built for delta lights only"),
        };
        let mut terms = light_terms(&surfaces, bsdfs.as_ref(), &samples);
        if !slow.is_empty() {
            slow_light_terms(slow, light, &mut terms);
        }
        let blocked = scene.occluded_packet(&terms.shadow, terms.length);
        // The scalar sum adds a zero for a shadowed or untraced sample, which is not always a no-op (−0).
        let visible = terms.traced & !blocked;
        value = value + Vec3s::select(visible, terms.term, Vec3s::default());
        count += terms.traced.to_bits() & U32s::splat(1);
    }
    // A miss sees what `Scene::escaped` returns without an environment, for one ray.
    let radiance = LaneRadiance {
        value: Vec3s::select(hit, value, Vec3s::splat(scene.background)),
        rays: select_u32(hit, count, U32s::splat(1)),
    };
    (radiance, aovs)
}

/// The hit points, viewer-facing normals, shadow-ray origins and cos θo of every lane at distance `t`,
/// as [`Shape::surface`](crate::geometry::Shape::surface) and [`LitPoint::new`] compute them for the
/// lanes' `objects`.
#[inline(always)]
fn surfaces(rays: &Rays, t: F32s, o: &LaneObjects) -> Surfaces {
    let LaneSurfaces { point, normal: n } = o.surfaces(rays, t);
    let wo = -rays.dir;
    let n = face_toward(n, wo);
    Surfaces {
        point,
        normal: n,
        origin: offset_ray_origin(point, n),
        wo_z: wo.dot(n),
        lambert: o.lambert,
        f: o.f,
        f_nonzero: o.f.ne(Vec3s::default()),
        lane_bsdf: o.lane_bsdf,
        wo,
    }
}

/// One delta light's `samples` at every lane shaded lane-wise: the steps of [`LitPoint::light_sample`]
/// for a surface whose shading normal is its geometric one.
#[inline(always)]
fn light_terms(s: &Surfaces, bsdfs: Option<&BsdfLanes>, samples: &DeltaSamples) -> LightTerms {
    let zero = F32s::ZERO;
    // The leak test's cosine and cos θi are one dot product here (the shading frame's z is the normal).
    let cos_i = samples.wi.dot(s.normal);
    let (f, nonzero) = match bsdfs {
        Some(bsdfs) => {
            let f = Vec3s::select(s.lane_bsdf, lane_bsdf_values(bsdfs, s, samples.wi, cos_i), s.f);
            (f, f.ne(Vec3s::default()))
        }
        None => (s.f, s.f_nonzero),
    };
    let traced = (s.lambert | s.lane_bsdf) & samples.exists & cos_i.simd_gt(zero) & s.wo_z.simd_gt(zero) & nonzero;
    // A delta light's density is 1: its contribution is its radiance.
    LightTerms {
        term: f * samples.radiance * cos_i,
        shadow: Rays { origin: s.origin, dir: samples.wi },
        length: select(traced, samples.distance * (1.0 - SHADOW_EPSILON), zero),
        traced,
    }
}

/// f(wo, wi) of `bsdfs` at `s` for the light's direction `wi_world`, whose cosine is `cos_i`, in
/// [`LitPoint`]'s shading frame (these shapes' shading normal is their geometric one). Not inlined: the
/// models' kernels would swell the packet loop of the scenes that have none of them.
#[inline(never)]
fn lane_bsdf_values(bsdfs: &BsdfLanes, s: &Surfaces, wi_world: Vec3s, cos_i: F32s) -> Vec3s {
    let frame = Frame::from_normal(s.normal);
    let wo = Vec3s { z: s.wo_z, ..frame.to_local(s.wo) };
    bsdfs.eval(wo, Vec3s { z: cos_i, ..frame.to_local(wi_world) })
}

/// The light terms of the lanes with a scalar `LitPoint`, into `terms`.
#[inline(never)]
fn slow_light_terms(slow: &[Option<LitPoint>], light: &Light, terms: &mut LightTerms) {
    let mut traced = to_bools(terms.traced);
    for (i, s) in slow.iter().enumerate() {
        let Some(s) = s else { continue };
        let sample = s.light_sample(light, Vec2::ZERO);
        traced[i] = sample.is_some();
        terms.length.as_mut_array()[i] = 0.0;
        if let Some((c, shadow, length)) = sample {
            terms.term.set_lane(i, c);
            terms.shadow.origin.set_lane(i, shadow.origin);
            terms.shadow.dir.set_lane(i, shadow.dir);
            terms.length.as_mut_array()[i] = length;
        }
    }
    terms.traced = from_bools(&traced);
}

#[cfg(test)]
impl DeltaLanes {
    /// How many of the first `lanes` lanes of `rays` [`li`] shades lane-wise (the tests' coverage).
    pub(super) fn lane_wise(&self, scene: &Scene, rays: &Rays, lanes: usize) -> usize {
        let t_max = select(first_lanes(lanes), F32s::splat(f32::INFINITY), F32s::ZERO);
        let objects = self.objects.gather(scene.nearest_packet(rays, t_max).object);
        to_bools(objects.lambert | objects.lane_bsdf).iter().filter(|&&lane_wise| lane_wise).count()
    }
}
