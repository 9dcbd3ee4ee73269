//! The path tracer [`LANES`] paths at a time: one packet of rays per segment, the paths' state in lane
//! vectors ([`crate::simd`]).
//!
//! The lanes take camera samples from one queue: when a lane's path ends, the lane starts the next
//! sample at once (path regeneration), so that the packets stay full while paths of different lengths
//! end at different depths. Every segment, the packet is intersected at once
//! ([`Scene::nearest_packet`]); the vertices on untransformed spheres and flat shapes that emit nothing,
//! with a constant Lambert BSDF, a single-scattering exact-Fresnel conductor (all of a Cornell box's) or
//! a model [`crate::bsdf::lanes::BsdfLanes`] samples (the Oren-Nayar models but EON, the plastics), are
//! shaded lane-wise — the light sample, the BSDF value and densities, the MIS weight, the BSDF
//! sample, Russian roulette — and the other vertices (escapes, emitters, other BSDFs, meshes, textures)
//! one lane at a time by the scalar [`PathState::escape`] and [`PathState::scatter`]. The shadow rays of
//! both go out in one packet ([`Scene::occluded_packet`]).
//!
//! Each lane performs exactly the operations of the scalar [`super::li`], in the same order and with
//! the same random numbers, so each path's estimate is the same bit for bit (the tests check it).

use super::{BsdfVertex, PathSettings, PathState, Renderer, Strategy, power_heuristic};
use crate::bsdf::lambert;
use crate::bsdf::lanes::{BsdfLanes, ConductorLanes};
use crate::geometry::Ray;
use crate::geometry::packet::Rays;
use crate::integrator::aov::{self, AovSample, Seeds};
use crate::integrator::band::CameraSample;
use crate::integrator::lanes::{LaneSurfaces, ObjectLanes};
use crate::integrator::{Radiance, SHADOW_EPSILON};
use crate::light::Light;
use crate::light::{LaneLightSamples, QuadEmitter};
use crate::math::{Frame, face_toward, offset_ray_origin};
use crate::sampling::SampleStream;
use crate::scene::{PacketHits, Scene};
use crate::simd::{F32s, LANES, Mask, U32s, Vec3s, select, select_u32, splat_mask, to_bools};
use glam::Vec2;
use std::sync::atomic::{AtomicBool, Ordering};

/// What the lane-wise path tracer needs of a scene; built once per render.
#[derive(Clone, Debug, PartialEq)]
pub struct PathLanes {
    objects: ObjectLanes,
    /// The scene's only light, when it is an untransformed quad (sampled lane-wise).
    quad_light: Option<QuadEmitter>,
}

impl PathLanes {
    /// The lane-wise view of `scene`.
    pub fn new(scene: &Scene) -> Self {
        let quad_light = match scene.lights.as_slice() {
            [Light::Area(a)] => a.quad_emitter(),
            _ => None,
        };
        PathLanes { objects: ObjectLanes::new(scene), quad_light }
    }
}

/// The paths under way, lane by lane.
#[derive(Clone, Copy, Default)]
struct Paths {
    /// The lanes with a path under way.
    active: Mask,
    /// Each path's current ray.
    ray: Rays,
    /// The index of that ray's segment (0 for the camera ray).
    depth: F32s,
    value: Vec3s,
    throughput: Vec3s,
    rays: U32s,
    /// [`PathState::previous`]: whether there is one, and its fields.
    has_previous: Mask,
    previous_point: Vec3s,
    previous_pdf: F32s,
    previous_delta: Mask,
}

impl Paths {
    /// Lane `i`'s path as the scalar code holds it.
    fn state(&self, i: usize) -> PathState {
        let bit = |m: Mask| m.to_bitmask() & (1 << i) != 0;
        PathState {
            value: self.value.lane(i),
            throughput: self.throughput.lane(i),
            rays: self.rays.as_array()[i],
            previous: bit(self.has_previous).then(|| BsdfVertex {
                point: self.previous_point.lane(i),
                pdf: self.previous_pdf.as_array()[i],
                delta: bit(self.previous_delta),
            }),
        }
    }

    /// Lane `i`'s path becomes `p`.
    fn set_state(&mut self, i: usize, p: &PathState) {
        self.value.set_lane(i, p.value);
        self.throughput.set_lane(i, p.throughput);
        self.rays.as_mut_array()[i] = p.rays;
        set_bit(&mut self.has_previous, i, p.previous.is_some());
        if let Some(v) = p.previous {
            self.previous_point.set_lane(i, v.point);
            self.previous_pdf.as_mut_array()[i] = v.pdf;
            set_bit(&mut self.previous_delta, i, v.delta);
        }
    }

    /// Lane `i` starts a path along the camera ray `ray`.
    fn start(&mut self, i: usize, ray: &Ray) {
        self.ray.set(i, ray);
        self.depth.as_mut_array()[i] = 0.0;
        set_bit(&mut self.active, i, true);
        self.set_state(i, &PathState::START);
    }
}

/// Lane `i` of `mask` becomes `on`.
fn set_bit(mask: &mut Mask, i: usize, on: bool) {
    mask.as_mut_array()[i] = f32::from_bits(if on { u32::MAX } else { 0 });
}

/// What one segment's vertices send out: shadow rays and their contributions, and the continuing rays.
#[derive(Default)]
struct Segment {
    shadow: Rays,
    /// Shadow-ray lengths, 0 where none is traced.
    shadow_length: F32s,
    contribution: Vec3s,
    /// The lanes with a shadow ray.
    traced: Mask,
    /// The lanes whose path goes on along `next`.
    continues: Mask,
    next: Rays,
}

/// Traces the paths of `count` camera samples with the path tracer `tracer`, [`LANES`] at a time:
/// `start(k)` gives sample `k`'s random numbers and camera ray, `finish(k, radiance, aovs)` takes its
/// estimate and, when `with_aovs`, its AOVs (else zeros). A lane whose path ends starts the next sample not
/// yet started, so the lanes stay busy until the last paths. Each estimate is [`super::li`]'s, bit for
/// bit, the AOVs [`aov::sample`]'s; samples finish out of order. Returns `false` if `cancel` was raised
/// (checked before every segment), leaving some samples unfinished.
pub fn render(
    scene: &Scene,
    tracer: &Renderer,
    with_aovs: bool,
    count: usize,
    mut start: impl FnMut(usize) -> CameraSample,
    mut finish: impl FnMut(usize, Radiance, AovSample),
    cancel: &AtomicBool,
) -> bool {
    let (table, settings) = (&tracer.lanes, &tracer.settings);
    let mut paths = Paths::default();
    let mut samplers: [SampleStream; LANES] = std::array::from_fn(|_| SampleStream::for_pixel(0, 0));
    // The sample each lane traces, and the next one to start.
    let mut sample_of = [0usize; LANES];
    let mut first_hits = with_aovs.then(FirstHits::default);
    let mut next = 0;
    // Lane `i` starts the next sample, if any is left.
    let mut begin = |paths: &mut Paths,
                     samplers: &mut [SampleStream; LANES],
                     sample_of: &mut [usize],
                     first: Option<&mut FirstHits>,
                     i| {
        if next < count {
            let c = start(next);
            samplers[i] = c.stream;
            paths.start(i, &c.ray);
            sample_of[i] = next;
            if let Some(f) = first {
                (f.seeds.keys[i], f.seeds.samples[i]) = (c.key, c.index);
            }
            next += 1;
        }
    };
    for i in 0..LANES {
        begin(&mut paths, &mut samplers, &mut sample_of, first_hits.as_mut(), i);
    }
    while paths.active.any() {
        if cancel.load(Ordering::Relaxed) {
            return false;
        }
        let ended = segment(scene, table, settings, &mut paths, &mut samplers, first_hits.as_mut());
        if ended.any() {
            for (i, _) in to_bools(ended).iter().enumerate().filter(|(_, e)| **e) {
                let aovs = first_hits.as_ref().map_or_else(AovSample::default, |f| f.aovs[i]);
                finish(sample_of[i], paths.state(i).finish(settings), aovs);
                set_bit(&mut paths.active, i, false);
                begin(&mut paths, &mut samplers, &mut sample_of, first_hits.as_mut(), i);
            }
        }
    }
    true
}

/// The AOVs of the lanes' camera samples, taken at their first hits, and what seeds them.
#[derive(Clone, Copy, Debug)]
struct FirstHits {
    seeds: Seeds,
    aovs: [AovSample; LANES],
}

impl Default for FirstHits {
    fn default() -> Self {
        FirstHits { seeds: Seeds { keys: [0; LANES], samples: [0; LANES] }, aovs: [AovSample::default(); LANES] }
    }
}

/// Takes every active path one segment further: intersects its ray, gathers what the vertex or the
/// escape gives, traces the light samples' shadow rays; returns the lanes whose path ended. The camera
/// rays' AOVs go into `first_hits` when it is given.
#[inline(always)]
fn segment(
    scene: &Scene,
    table: &PathLanes,
    settings: &PathSettings,
    paths: &mut Paths,
    samplers: &mut [SampleStream; LANES],
    mut first_hits: Option<&mut FirstHits>,
) -> Mask {
    let active = paths.active;
    let t_max = select(active, F32s::splat(f32::INFINITY), F32s::ZERO);
    let hits = scene.nearest_packet(&paths.ray, t_max);
    paths.rays += select_u32(active, U32s::splat(1), U32s::splat(0));
    let hit = hits.hit() & active;
    let objects = table.objects.gather(hits.object);
    let last = paths.depth.simd_eq(F32s::splat(settings.max_depth as f32));
    let lane_wise = hit & (objects.lambert | objects.metal | objects.lane_sampled) & !last;
    let slow = hit & !lane_wise;
    let mut out = Segment::default();
    // The camera rays' AOVs, where asked for: the surfaces are computed once for them and the shading;
    // the lanes shaded one at a time take theirs from their shading (`aovs_left`).
    let camera = first_hits.as_ref().map(|_| active & paths.depth.simd_eq(F32s::ZERO)).filter(|c| c.any());
    let surfaces = (lane_wise.any() || camera.is_some()).then(|| objects.surfaces(&paths.ray, hits.t));
    let mut aovs_left = F32s::ZERO;
    if let (Some(f), Some(camera), Some(s)) = (first_hits.as_deref_mut(), camera, &surfaces) {
        let (aovs, others) = aov::lane_wise(&objects, &paths.ray, &hits, camera, s.normal);
        for (i, _) in to_bools(camera).iter().enumerate().filter(|(_, c)| **c) {
            f.aovs[i] = aovs.get(i);
        }
        aovs_left = others;
    }

    if let Some(surfaces) = surfaces.as_ref().filter(|_| lane_wise.any()) {
        let metal = lane_wise & objects.metal;
        let sampled = lane_wise & objects.lane_sampled;
        let bsdfs = LaneBsdfs {
            lambert: objects.f,
            metal,
            conductors: metal.any().then(|| table.objects.conductors(hits.object, metal)),
            sampled,
            others: sampled.any().then(|| table.objects.bsdfs(hits.object, sampled)),
        };
        scatter_lane_wise(scene, table, settings, paths, surfaces, &bsdfs, lane_wise, samplers, &mut out);
    }
    let one_by_one = (active & !hit) | slow;
    if one_by_one.any() {
        let aovs = first_hits.as_deref_mut().map(|f| (f, &mut aovs_left));
        scatter_one_by_one(scene, settings, paths, &hits, one_by_one, samplers, &mut out, aovs);
    }
    if let Some(f) = first_hits.filter(|_| aovs_left.any()) {
        // Camera lanes whose shading was not computed (shaded lane-wise, or a last segment).
        let mut aovs = aov::AovLanes::default();
        aov::at_hits(scene, &paths.ray, &hits, aovs_left, &f.seeds, &mut aovs);
        for (i, _) in to_bools(aovs_left).iter().enumerate().filter(|(_, l)| **l) {
            f.aovs[i] = aovs.get(i);
        }
    }

    let blocked = scene.occluded_packet(&out.shadow, out.shadow_length);
    let visible = out.traced & !blocked;
    // Added only where visible: adding a zero is not always a no-op (−0).
    paths.value = Vec3s::select(visible, paths.value + out.contribution, paths.value);
    paths.ray.origin = Vec3s::select(out.continues, out.next.origin, paths.ray.origin);
    paths.ray.dir = Vec3s::select(out.continues, out.next.dir, paths.ray.dir);
    paths.depth = select(out.continues, paths.depth + 1.0, paths.depth);
    active & !out.continues
}

/// The lanes of `lanes` whose ray left the scene or met a vertex not shaded lane-wise, one at a time
/// through the scalar [`PathState::escape`] and [`PathState::scatter`]; and, given `aovs`, the AOVs of the
/// camera lanes it names (`left`) from the shading they compute, into the first hits (those lanes leave
/// `left`).
#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn scatter_one_by_one(
    scene: &Scene,
    settings: &PathSettings,
    paths: &mut Paths,
    hits: &PacketHits,
    lanes: Mask,
    samplers: &mut [SampleStream; LANES],
    out: &mut Segment,
    mut aovs: Option<(&mut FirstHits, &mut Mask)>,
) {
    let aov_lanes = aovs.as_ref().map_or([false; LANES], |(_, left)| to_bools(**left));
    let lanes = to_bools(lanes);
    for i in (0..LANES).filter(|&i| lanes[i]) {
        let ray = paths.ray.get(i);
        let depth = paths.depth.as_array()[i] as u32;
        let mut path = paths.state(i);
        match hits.get(i) {
            None => path.escape(scene, settings, &ray, depth),
            Some((object, h)) => {
                let hit = scene.hit_record(&ray, object, &h);
                let step = match aovs.as_mut().filter(|_| aov_lanes[i]) {
                    None => path.scatter(scene, settings, &ray, &hit, depth, &mut samplers[i]),
                    Some((f, left)) => path.scatter_seen(scene, settings, &ray, &hit, depth, &mut samplers[i], |sh| {
                        f.aovs[i] = aov::at_hit(scene, &ray, &hit, sh, f.seeds.keys[i], f.seeds.samples[i]);
                        set_bit(left, i, false);
                    }),
                };
                if let Some(s) = step.shadow {
                    out.shadow.set(i, &s.ray);
                    out.shadow_length.as_mut_array()[i] = s.t_max;
                    out.contribution.set_lane(i, s.contribution);
                    set_bit(&mut out.traced, i, true);
                }
                if let Some(next) = step.next {
                    out.next.set(i, &next);
                    set_bit(&mut out.continues, i, true);
                }
            }
        }
        paths.set_state(i, &path);
    }
}

/// The BSDFs of the lanes shaded lane-wise: Lambert's constant value, except in the lanes `metal`,
/// which hold `conductors`, and the lanes `sampled`, which hold `others`.
struct LaneBsdfs {
    lambert: Vec3s,
    metal: Mask,
    conductors: Option<ConductorLanes>,
    sampled: Mask,
    others: Option<BsdfLanes>,
}

impl LaneBsdfs {
    /// [`crate::bsdf::Bsdf::eval_pdf`].
    #[inline(always)]
    fn eval_pdf(&self, wo: Vec3s, wi: Vec3s) -> (Vec3s, F32s) {
        let zero = F32s::ZERO;
        // Lambert: f and cos θi / π above the surface, zeros below.
        let above = wo.z.simd_gt(zero) & wi.z.simd_gt(zero);
        let f = Vec3s::select(above, self.lambert, Vec3s::default());
        let pdf = select(above, lambert::pdf(wi), zero);
        let (f, pdf) = match &self.conductors {
            Some(c) => {
                let (fc, pdf_c) = c.eval_pdf(wo, wi);
                (Vec3s::select(self.metal, fc, f), select(self.metal, pdf_c, pdf))
            }
            None => (f, pdf),
        };
        match &self.others {
            Some(b) => {
                let (fb, pdf_b) = b.eval_pdf(wo, wi);
                (Vec3s::select(self.sampled, fb, f), select(self.sampled, pdf_b, pdf))
            }
            None => (f, pdf),
        }
    }

    /// The direction [`crate::bsdf::Bsdf::sample`] draws with `uc` (the lobe, if a model has several)
    /// and `(ux, uy)`.
    #[inline(always)]
    fn sample_wi(&self, wo: Vec3s, uc: F32s, ux: F32s, uy: F32s) -> Vec3s {
        let cosine = lambert::sample_wi(ux, uy);
        let wi = match &self.conductors {
            Some(c) => Vec3s::select(self.metal, c.sample_wi(wo, ux, uy), cosine),
            None => cosine,
        };
        match &self.others {
            Some(b) => Vec3s::select(self.sampled, b.sample_wi(wo, uc, ux, uy), wi),
            None => wi,
        }
    }
}

/// The vertices of the lanes `lane_wise` at `s`, of BSDFs `bsdfs`, shaded lane-wise with
/// [`PathState::scatter`]'s operations.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn scatter_lane_wise(
    scene: &Scene,
    table: &PathLanes,
    settings: &PathSettings,
    paths: &mut Paths,
    s: &LaneSurfaces,
    bsdfs: &LaneBsdfs,
    lane_wise: Mask,
    samplers: &mut [SampleStream; LANES],
    out: &mut Segment,
) {
    let zero = F32s::ZERO;
    let lanes = to_bools(lane_wise);
    #[cfg(test)]
    LANE_VERTICES.with(|n| n.set(n.get() + lanes.iter().filter(|&&l| l).count()));
    let wo_world = -paths.ray.dir;
    // Both normals turned to the viewer (these shapes' shading normal is their geometric one).
    let ng = face_toward(s.normal, wo_world);
    let frame = Frame::from_normal(ng);
    let wo = frame.to_local(wo_world);

    // The vertex's random numbers, lane by lane in the scalar code's order: with NEE, the light sample's
    // pair and the light's choice (or the three numbers the scalar code skips without a light), then the
    // lobe number and the BSDF sample's pair. A stream's numbers depend only on their dimension, so
    // drawing them together changes none of them, and the streams' blocks are made in one loop.
    let use_nee = settings.strategy != Strategy::BsdfOnly;
    let first_bsdf = if use_nee { 3 } else { 0 };
    let mut u = [[0.0f32; LANES]; 6];
    for i in (0..LANES).filter(|&i| lanes[i]) {
        let (six, three): ([f32; 6], [f32; 3]);
        let numbers: &[f32] = if use_nee {
            six = samplers[i].next_n();
            &six
        } else {
            three = samplers[i].next_n();
            &three
        };
        for (row, &x) in u.iter_mut().zip(numbers) {
            row[i] = x;
        }
    }

    // Next-event estimation.
    match &scene.light_selection {
        Some(selection) if use_nee => {
            let [ux, uy, choice, ..] = u;
            let (mut pick, mut light_index) = ([0.0; LANES], [0usize; LANES]);
            for i in (0..LANES).filter(|&i| lanes[i]) {
                let (index, p, _) = selection.sample_discrete(choice[i]);
                (pick[i], light_index[i]) = (p, index);
            }
            let (ls, delta) = match &table.quad_light {
                Some(q) => (q.sample_li_lanes(s.point, F32s::new(ux), F32s::new(uy)), splat_mask(false)),
                None => light_samples_one_by_one(scene, s.point, &lanes, &light_index, &ux, &uy),
            };
            let valid = lane_wise & ls.exists & ls.pdf.simd_gt(zero) & ls.wi.dot(ng).simd_gt(zero);
            let wi = frame.to_local(ls.wi);
            let (f_light, bsdf_pdf) = bsdfs.eval_pdf(wo, wi);
            let traced = valid & f_light.ne(Vec3s::default());
            let light_pdf = ls.pdf * F32s::new(pick);
            let w = if settings.strategy == Strategy::LightOnly {
                F32s::ONE
            } else {
                select(delta, F32s::ONE, power_heuristic(light_pdf, bsdf_pdf))
            };
            paths.rays += select_u32(traced, U32s::splat(1), U32s::splat(0));
            let contribution = paths.throughput * f_light * ls.radiance * (wi.z.abs() * w / light_pdf);
            out.shadow.origin =
                Vec3s::select(traced, offset_ray_origin(s.point, face_toward(s.normal, ls.wi)), out.shadow.origin);
            out.shadow.dir = Vec3s::select(traced, ls.wi, out.shadow.dir);
            out.shadow_length = select(traced, ls.distance * (1.0 - SHADOW_EPSILON), out.shadow_length);
            out.contribution = Vec3s::select(traced, contribution, out.contribution);
            out.traced |= traced;
        }
        _ => {}
    }

    // The BSDF sample (the lobe number chooses a plastic's lobe; the other models have one lobe each).
    let [uc, ux, uy] = [0, 1, 2].map(|k| F32s::new(u[first_bsdf + k]));
    let wi = bsdfs.sample_wi(wo, uc, ux, uy);
    let (f, pdf) = bsdfs.eval_pdf(wo, wi);
    let sampled =
        lane_wise & wo.z.simd_gt(zero) & wi.z.simd_gt(zero) & wi.is_finite() & pdf.simd_gt(zero) & pdf.is_finite();
    let weight = f * (wi.z / pdf);
    let wi_world = frame.to_world(wi);
    let throughput = paths.throughput * weight;
    paths.throughput = Vec3s::select(sampled, throughput, paths.throughput);
    paths.has_previous |= sampled;
    paths.previous_point = Vec3s::select(sampled, s.point, paths.previous_point);
    paths.previous_pdf = select(sampled, pdf, paths.previous_pdf);
    paths.previous_delta = select(sampled, splat_mask(false), paths.previous_delta);
    let mut continues = sampled & throughput.ne(Vec3s::default());

    // Russian roulette.
    let roulette = continues & (paths.depth + 1.0).simd_ge(F32s::splat(settings.rr_depth as f32));
    if roulette.any() {
        let survive = throughput.max_element().min(F32s::ONE);
        let mut u = [0.0; LANES];
        let play = to_bools(roulette);
        for i in (0..LANES).filter(|&i| play[i]) {
            u[i] = samplers[i].next_1d();
        }
        continues = continues & !(roulette & F32s::new(u).simd_ge(survive));
        paths.throughput = Vec3s::select(roulette & continues, paths.throughput / survive, paths.throughput);
    }

    let origin = offset_ray_origin(s.point, face_toward(s.normal, wi_world));
    out.next.origin = Vec3s::select(continues, origin, out.next.origin);
    out.next.dir = Vec3s::select(continues, wi_world.normalize(), out.next.dir);
    out.continues |= continues;
}

#[cfg(test)]
thread_local! {
    /// Vertices [`scatter_lane_wise`] shaded on this thread, for the tests' coverage.
    static LANE_VERTICES: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// Light samples of the lanes `lanes` by the scalar [`Light::sample_li`], and which are of delta lights.
#[inline(never)]
fn light_samples_one_by_one(
    scene: &Scene,
    p: Vec3s,
    lanes: &[bool; LANES],
    light: &[usize; LANES],
    ux: &[f32; LANES],
    uy: &[f32; LANES],
) -> (LaneLightSamples, Mask) {
    let mut ls = LaneLightSamples::default();
    let mut delta = Mask::ZERO;
    for i in (0..LANES).filter(|&i| lanes[i]) {
        let light = &scene.lights[light[i]];
        set_bit(&mut delta, i, light.is_delta());
        if let Some(s) = light.sample_li(p.lane(i), Vec2::new(ux[i], uy[i])) {
            set_bit(&mut ls.exists, i, true);
            ls.wi.set_lane(i, s.wi);
            ls.distance.as_mut_array()[i] = s.distance;
            ls.radiance.set_lane(i, s.radiance);
            ls.pdf.as_mut_array()[i] = s.pdf;
        }
    }
    (ls, delta)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrator::direct::tests::{QUAD_LIGHT, mixed_scene, textured_mesh_scene};
    use crate::integrator::{Integrator, path};
    use crate::scene::{Overrides, SceneFormat, load_str, load_str_in};

    /// Every path [`render`] traces equals [`path::li`] on the same camera ray and random numbers, bit for
    /// bit, and its AOVs [`aov::sample`]'s: three samples of every pixel, with the Sobol and the
    /// independent streams. Returns how many vertices [`scatter_lane_wise`] shaded (the tests' coverage).
    fn lanes_equal_scalar(toml: &str, overrides: &Overrides) -> usize {
        lanes_equal_scalar_in(toml, overrides, std::path::Path::new("."))
    }

    /// [`lanes_equal_scalar`] for a scene whose files are read from `dir`.
    fn lanes_equal_scalar_in(toml: &str, overrides: &Overrides, dir: &std::path::Path) -> usize {
        let (scene, s) =
            load_str_in("test.toml", toml, SceneFormat::Toml, overrides, dir).unwrap_or_else(|e| panic!("{e}"));
        let Integrator::Path(settings) = s.integrator else { panic!("not a path-traced scene") };
        let tracer = Renderer::new(&scene, settings);
        let (w, h) = (s.width, s.height);
        let spp = 3;
        for sobol in [true, false] {
            // Sample k is sample k % spp of pixel k / spp.
            let stream = |k: usize| {
                let (pixel, s) = ((k / spp) as u32, (k % spp) as u32);
                let key = u64::from(pixel);
                let mut sampler = if sobol { SampleStream::sobol(key, s) } else { SampleStream::for_pixel(key, s) };
                let offset = sampler.next_2d();
                let film = Vec2::new((pixel % w) as f32, (pixel / w) as f32) + offset;
                CameraSample { stream: sampler, ray: scene.camera.generate_ray(film), key, index: s }
            };
            let count = (w * h) as usize * spp;
            let mut got: Vec<Option<(Radiance, AovSample)>> = vec![None; count];
            let finish = |k, r, a| got[k] = Some((r, a));
            assert!(render(&scene, &tracer, true, count, stream, finish, &AtomicBool::new(false)));
            for (k, got) in got.iter().enumerate() {
                let (got, got_aovs) = got.unwrap_or_else(|| panic!("sample {k} not finished"));
                let mut c = stream(k);
                let want = path::li(&scene, &c.ray, &mut c.stream, &settings);
                let at = format!("pixel {} sample {} (sobol {sobol})", k / spp, k % spp);
                assert_eq!(got.rays, want.rays, "{at}");
                assert_eq!(
                    got.value.to_array().map(f32::to_bits),
                    want.value.to_array().map(f32::to_bits),
                    "{at}: {} vs {}",
                    got.value,
                    want.value
                );
                let want_aovs = aov::sample(&scene, &c.ray, c.key, c.index);
                let bits = |a: AovSample| {
                    (a.albedo.to_array().map(f32::to_bits), a.normal.to_array().map(f32::to_bits), a.depth.to_bits())
                };
                assert_eq!(bits(got_aovs), bits(want_aovs), "{at}: AOVs {got_aovs:?} vs {want_aovs:?}");
            }
            assert!(count > 100);
        }
        LANE_VERTICES.with(|n| n.replace(0))
    }

    /// Cancelled before it starts, a render finishes nothing.
    #[test]
    fn a_raised_flag_stops_the_paths() {
        let (scene, s) = load_str("c.toml", &cornell("{ type = \"path\" }"), SceneFormat::Toml, &SMALL).unwrap();
        let Integrator::Path(settings) = s.integrator else { panic!() };
        let start = |_| CameraSample {
            stream: SampleStream::for_pixel(0, 0),
            ray: scene.camera.generate_ray(Vec2::splat(5.0)),
            key: 0,
            index: 0,
        };
        let mut finished = 0;
        let tracer = Renderer::new(&scene, settings);
        let done = render(&scene, &tracer, false, 40, start, |_, _, _| finished += 1, &AtomicBool::new(true));
        assert!(!done);
        assert_eq!(finished, 0);
    }

    fn path_scene(toml: &str, integrator: &str) -> String {
        toml.replacen("[render]\n", &format!("[render]\nintegrator = {integrator}\n"), 1)
    }

    fn cornell(integrator: &str) -> String {
        let toml = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/cornell.toml")).unwrap();
        toml.replace(
            "integrator = { type = \"path\", max_depth = 8, rr_depth = 5 }\n",
            &format!("integrator = {integrator}\n"),
        )
    }

    const SMALL: Overrides = Overrides { width: Some(37), height: Some(11), spp: Some(3), seed: None };

    #[test]
    fn lanes_equal_single_paths_in_the_cornell_box() {
        let n = lanes_equal_scalar(&cornell("{ type = \"path\", max_depth = 8, rr_depth = 5 }"), &SMALL);
        assert!(n > 2000, "{n} vertices shaded lane-wise");
    }

    #[test]
    fn lanes_equal_single_paths_with_every_strategy_depth_and_clamp() {
        for integrator in [
            "{ type = \"path\", max_depth = 1 }",
            "{ type = \"path\", max_depth = 3, rr_depth = 1 }",
            "{ type = \"path\", max_depth = 6, strategy = \"light\" }",
            "{ type = \"path\", max_depth = 6, strategy = \"bsdf\" }",
            "{ type = \"path\", max_depth = 6, clamp_biased = 0.5 }",
        ] {
            assert!(lanes_equal_scalar(&cornell(integrator), &SMALL) > 300, "{integrator}");
        }
    }

    #[test]
    fn lanes_equal_single_paths_with_front_only_materials() {
        // Front-only white surfaces (one of them seen from behind) take the scalar code mid-packet.
        let integrator = "{ type = \"path\", max_depth = 5, rr_depth = 2 }";
        let small = Overrides { width: Some(29), height: Some(21), spp: Some(3), seed: None };
        let both = path_scene(&mixed_scene(QUAD_LIGHT), integrator);
        let front =
            both.replacen("reflectance = [0.8, 0.8, 0.8]\n", "reflectance = [0.8, 0.8, 0.8]\nsides = \"front\"\n", 1);
        assert_ne!(front, both);
        let (n_both, n_front) = (lanes_equal_scalar(&both, &small), lanes_equal_scalar(&front, &small));
        assert!(n_front < n_both, "{n_front} vertices shaded lane-wise, against {n_both} when two-sided");
    }

    #[test]
    fn lanes_equal_single_paths_among_many_shapes_materials_and_lights() {
        let quad = QUAD_LIGHT;
        // An emitting object, both sides: the only light, sampled lane-wise.
        let two_sided = r#"
            [[objects]]
            shape = { type = "quad", corner = [-1, 3, 3], edge_u = [2, 0, 0], edge_v = [0, 0, 2] }
            material = "white"
            emission = [5, 5, 5]
            two_sided = true
        "#;
        let point = "[[lights]]\ntype = \"point\"\nposition = [0, 0, -2]\nintensity = [30, 30, 30]\n";
        let sphere = "[[lights]]\ntype = \"sphere\"\ncenter = [1, 2, 4]\nradius = 0.3\nradiance = [9, 8, 7]\n";
        let sky = "[[lights]]\ntype = \"environment\"\nradiance = [0.3, 0.4, 0.6]\n";
        let glass = r#"
            [materials.glass]
            type = "glass"
            ior = 1.5
            [materials.mirror]
            type = "mirror"
            [[objects]]
            shape = { type = "sphere", center = [0.8, -0.6, 3.5], radius = 0.5 }
            material = "glass"
            [[objects]]
            shape = { type = "quad", corner = [2, -1.5, 3], edge_u = [0, 3, 0], edge_v = [0, 0, 3] }
            material = "mirror"
        "#;
        let integrator = "{ type = \"path\", max_depth = 5, rr_depth = 2 }";
        let small = Overrides { width: Some(29), height: Some(21), spp: Some(3), seed: None };
        for lights in [quad, two_sided, &format!("{quad}{point}"), sphere, &format!("{sky}{glass}")] {
            let n = lanes_equal_scalar(&path_scene(&mixed_scene(lights), integrator), &small);
            assert!(n > 100, "{n} vertices shaded lane-wise with {lights}");
        }
    }

    #[test]
    fn aovs_on_meshes_and_textures_equal_single_paths() {
        // The mesh, the mirror mesh and the textured plane are shaded one lane at a time: their AOVs come
        // from that shading (through the mirror, along the AOVs' own rays).
        let dir = std::env::temp_dir().join(format!("reflet-aov-path-{}", std::process::id()));
        let small = Overrides { width: Some(29), height: Some(21), spp: Some(3), seed: None };
        let scene = textured_mesh_scene(QUAD_LIGHT, &dir);
        for integrator in ["{ type = \"path\", max_depth = 5, rr_depth = 2 }", "{ type = \"path\", max_depth = 1 }"] {
            lanes_equal_scalar_in(&path_scene(&scene, integrator), &small, &dir);
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
