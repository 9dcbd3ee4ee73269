//! Unidirectional path tracing with next-event estimation and multiple importance sampling.
//!
//! At every vertex the path gathers light twice: once by sampling a light (next-event estimation,
//! NEE) and once by sampling the BSDF and seeing whether the new ray hits an emitter. Both estimate the
//! same integral; the power heuristic w_a = p_a² / (p_a² + p_b²) weighs each by how well its density
//! matches the integrand, so that the sum is unbiased and rarely worse than the better of the two (Veach
//! & Guibas 1995, "Optimally Combining Sampling Techniques for Monte Carlo Rendering", SIGGRAPH '95;
//! Veach 1997, ch. 9). Delta lights can only be reached by NEE and delta lobes only by BSDF sampling,
//! so each takes weight 1. Paths longer than `rr_depth` segments survive with probability
//! min(1, max throughput) and are reweighted (Russian roulette, Arvo & Kirk 1990), which keeps the
//! estimate unbiased. Nothing is clamped unless the labelled, biased `clamp` is set.

pub(crate) mod lanes;

pub use crate::settings::{PathSettings, Strategy};

use super::aov::AovSample;
use super::band::{AovAccumulator, BandReport, BandTask, CameraSample, Context, ImageSums, total};
use super::{Radiance, SHADOW_EPSILON};
use crate::bsdf::Lobe;
use crate::color::Rgb;
use crate::geometry::Ray;
use crate::material::Shading;
use crate::math::{face_toward, face_toward_both, offset_ray_origin};
use crate::real::Real;
use crate::sampling::SampleStream;
use crate::scene::{Hit, Scene};
use glam::Vec3;
use std::sync::atomic::AtomicBool;

/// The path tracer, ready to render a scene: its settings and its lane-wise view of the scene.
#[derive(Clone, Debug)]
pub struct Renderer {
    settings: PathSettings,
    lanes: lanes::PathLanes,
}

impl Renderer {
    /// The path tracer of `settings` for `scene`.
    pub fn new(scene: &Scene, settings: PathSettings) -> Self {
        Renderer { settings, lanes: lanes::PathLanes::new(scene) }
    }

    /// Renders `task` ([`BandTask`]) a row at a time: [`lanes::render`] over the row's samples (every
    /// pixel's samples of the task), each pixel's estimates added in the order of its samples, so the sums
    /// are those of [`li`] one sample at a time. The AOVs are taken at the camera rays' first hits. Stops
    /// when `cancel` is raised (checked before every segment).
    pub fn render_band(&self, cx: &Context, task: BandTask, cancel: &AtomicBool) -> BandReport {
        let width = cx.settings.width as usize;
        let BandTask { y0, samples, image, mut aovs } = task;
        let ImageSums { base, totals } = image.expect("the path tracer renders the image");
        let per_pixel = samples.len();
        let mut report = BandReport::default();
        let mut estimates = vec![(Radiance::default(), AovSample::default()); width * per_pixel];
        for (row, (row_totals, row_base)) in totals.chunks_mut(width).zip(base.chunks(width)).enumerate() {
            let y = y0 + row as u32;
            // Sample k of the row is sample samples.start + k / width of pixel k % width.
            let start = |k: usize| -> CameraSample {
                let x = (k % width) as u32;
                cx.camera_sample(cx.key(x, y), x, y, samples.start + (k / width) as u32)
            };
            let finish = |k: usize, r: Radiance, a: AovSample| estimates[k] = (r, a);
            if !lanes::render(cx.scene, self, aovs.is_some(), width * per_pixel, start, finish, cancel) {
                report.cancelled = true;
                return report;
            }
            for (x, (total_x, base)) in row_totals.iter_mut().zip(row_base).enumerate() {
                let mut acc = [0.0f64; 3];
                let mut aov_acc = AovAccumulator::default();
                for s in 0..per_pixel {
                    let (radiance, aov) = &estimates[s * width + x];
                    report.add(&mut acc, *radiance, x as u32, y);
                    if let Some(aovs) = &aovs {
                        aov_acc.add(aovs.kinds, aov);
                    }
                }
                *total_x = total(base, &acc);
                if let Some(aovs) = &mut aovs {
                    aovs.set(row * width + x, &aov_acc);
                }
            }
        }
        report
    }
}

/// The power heuristic (β = 2) weight a² / (a² + b²) of a sample drawn with density `a` against a
/// technique of density `b` (Veach & Guibas 1995, "Optimally Combining Sampling Techniques for Monte
/// Carlo Rendering"), at either width; 0 where `a` is 0 or `b` infinite.
#[inline(always)]
pub fn power_heuristic<T: Real>(a: T, b: T) -> T {
    let (a2, b2) = (a * a, b * b);
    T::select(a2.eq(T::splat(0.0)) | b2.eq(T::splat(f32::INFINITY)), T::splat(0.0), a2 / (a2 + b2))
}

/// What the previous vertex knew when it sampled the BSDF: where it was and with which density, to
/// weigh an emitter the new ray hits.
#[derive(Clone, Copy, Debug, PartialEq)]
struct BsdfVertex {
    point: Vec3,
    pdf: f32,
    delta: bool,
}

/// A path under way: what it has gathered, what it carries, and how it got here.
#[derive(Clone, Copy, Debug, PartialEq)]
struct PathState {
    value: Rgb,
    throughput: Rgb,
    /// Rays traced so far.
    rays: u32,
    /// The vertex the current ray left by BSDF sampling (`None` for the camera ray).
    previous: Option<BsdfVertex>,
}

/// A shadow ray, and what reaches the path if nothing lies along it.
#[derive(Clone, Copy, Debug)]
struct ShadowTest {
    ray: Ray,
    t_max: f32,
    contribution: Rgb,
}

/// What a vertex did: the shadow ray of its light sample, if any, and the ray the path continues
/// along, if it does.
struct Scattered {
    shadow: Option<ShadowTest>,
    next: Option<Ray>,
}

impl PathState {
    const START: PathState = PathState { value: Rgb::ZERO, throughput: Rgb::ONE, rays: 0, previous: None };

    /// The current `ray`, the path's `depth`-th segment, left the scene.
    fn escape(&mut self, scene: &Scene, settings: &PathSettings, ray: &Ray, depth: u32) {
        match scene.environment {
            Some(env) => {
                let le = scene.escaped(ray.dir);
                let w = emitter_weight(settings, self.previous, || {
                    scene.light_probability(env) * scene.lights[env as usize].pdf_li_at_infinity(ray.dir)
                });
                self.value += self.throughput * le * w;
            }
            // Camera rays that leave see the background; it lights nothing.
            None if depth == 0 => self.value += scene.background,
            None => {}
        }
    }

    /// The vertex where the path's `depth`-th segment `ray` found `hit`: its emission, then (below the
    /// last segment) a light sample and the BSDF sample that continues the path.
    fn scatter(
        &mut self,
        scene: &Scene,
        settings: &PathSettings,
        ray: &Ray,
        hit: &Hit,
        depth: u32,
        sampler: &mut SampleStream,
    ) -> Scattered {
        self.scatter_seen(scene, settings, ray, hit, depth, sampler, |_| {})
    }

    /// [`PathState::scatter`], showing `seen` the material's shading at the hit (toward `-ray.dir`) when
    /// it is computed (below the last segment): the AOVs are taken from it.
    #[allow(clippy::too_many_arguments)]
    fn scatter_seen(
        &mut self,
        scene: &Scene,
        settings: &PathSettings,
        ray: &Ray,
        hit: &Hit,
        depth: u32,
        sampler: &mut SampleStream,
        seen: impl FnOnce(&Shading),
    ) -> Scattered {
        let mut shadow = None;
        let object = &scene.objects[hit.object as usize];
        let wo_world = -ray.dir;
        if let Some(light) = object.light {
            let le = scene.emitted(light, hit.normal, wo_world);
            if le != Rgb::ZERO {
                let w = emitter_weight(settings, self.previous, || {
                    let p = self.previous.map_or(ray.origin, |v| v.point);
                    scene.light_probability(light) * scene.lights[light as usize].pdf_li_at(p, hit.point, hit.normal)
                });
                self.value += self.throughput * le * w;
            }
        }

        // The last segment only looks for emitters; it scatters no further.
        if depth == settings.max_depth {
            return Scattered { shadow, next: None };
        }
        let shading = scene.shading(hit, wo_world);
        seen(&shading);
        let bsdf = &shading.bsdf;
        // Two-sided opaque surfaces turn both normals to the viewer; glass keeps the shape's, whose
        // side tells inside from outside. The BSDF works in the shading frame; offsets and leak tests use
        // the geometric normal.
        let (ng, ns) = if bsdf.transmits() {
            (hit.normal, shading.normal)
        } else {
            face_toward_both(hit.normal, shading.normal, wo_world)
        };
        let frame = shading.frame(ns);
        let wo = frame.to_local(wo_world);

        // Next-event estimation: one light, chosen by power.
        let use_nee = settings.strategy != Strategy::BsdfOnly;
        if use_nee
            && !bsdf.is_delta()
            && let Some(selection) = &scene.light_selection
        {
            // The 2D light sample first, so that it takes an aligned pair of the sequence's dimensions.
            let u = sampler.next_2d();
            let (index, pick, _) = selection.sample_discrete(sampler.next_1d());
            let light = &scene.lights[index];
            // A light below the geometric surface would leak through it, whatever the shading normal says.
            if let Some(ls) = light.sample_li(hit.point, u)
                && ls.pdf > 0.0
                && ls.wi.dot(ng) > 0.0
            {
                let wi = frame.to_local(ls.wi);
                let (f, bsdf_pdf) = bsdf.eval_pdf(wo, wi);
                if f != Rgb::ZERO {
                    let light_pdf = ls.pdf * pick;
                    let w = match (light.is_delta(), settings.strategy) {
                        (true, _) | (false, Strategy::LightOnly) => 1.0,
                        _ => power_heuristic(light_pdf, bsdf_pdf),
                    };
                    self.rays += 1;
                    shadow = Some(ShadowTest {
                        ray: Ray { origin: offset_ray_origin(hit.point, face_toward(hit.normal, ls.wi)), dir: ls.wi },
                        t_max: ls.distance * (1.0 - SHADOW_EPSILON),
                        contribution: self.throughput * f * ls.radiance * (wi.z.abs() * w / light_pdf),
                    });
                }
            }
        } else if use_nee {
            // Keep the dimensions in step whether or not NEE ran, so paths stay comparable.
            sampler.next_1d();
            sampler.next_2d();
        }

        // Continue the path by sampling the BSDF.
        let uc = sampler.next_1d();
        let u = sampler.next_2d();
        let Some(s) = bsdf.sample(wo, uc, u) else { return Scattered { shadow, next: None } };
        let wi_world = frame.to_world(s.wi);
        self.throughput *= s.weight;
        self.previous = Some(BsdfVertex { point: hit.point, pdf: s.pdf, delta: s.lobe.contains(Lobe::SPECULAR) });
        if self.throughput == Rgb::ZERO {
            return Scattered { shadow, next: None };
        }
        if depth + 1 >= settings.rr_depth {
            let survive = self.throughput.max_element().min(1.0);
            if sampler.next_1d() >= survive {
                return Scattered { shadow, next: None };
            }
            self.throughput /= survive;
        }
        let next =
            Ray { origin: offset_ray_origin(hit.point, face_toward(hit.normal, wi_world)), dir: wi_world.normalize() };
        Scattered { shadow, next: Some(next) }
    }

    /// The path's estimate, clamped if the settings ask for it.
    fn finish(self, settings: &PathSettings) -> Radiance {
        let mut value = self.value;
        if let Some(c) = settings.clamp {
            let m = value.max_element();
            if m > c {
                value *= c / m;
            }
        }
        Radiance { value, rays: self.rays }
    }
}

/// Radiance along a camera ray.
pub fn li(scene: &Scene, camera_ray: &Ray, sampler: &mut SampleStream, settings: &PathSettings) -> Radiance {
    let mut path = PathState::START;
    let mut ray = *camera_ray;
    for depth in 0..=settings.max_depth {
        path.rays += 1;
        let Some(hit) = scene.intersect(&ray, f32::INFINITY) else {
            path.escape(scene, settings, &ray, depth);
            break;
        };
        let step = path.scatter(scene, settings, &ray, &hit, depth, sampler);
        if let Some(s) = step.shadow
            && !scene.occluded(&s.ray, s.t_max)
        {
            path.value += s.contribution;
        }
        match step.next {
            Some(next) => ray = next,
            None => break,
        }
    }
    path.finish(settings)
}

/// The MIS weight of an emitter reached by the BSDF-sampled ray from `previous`; `light_pdf` is the
/// density with which NEE would have chosen the same point (pick probability included).
#[inline]
fn emitter_weight(settings: &PathSettings, previous: Option<BsdfVertex>, light_pdf: impl FnOnce() -> f32) -> f32 {
    match previous {
        // Seen from the camera, or through a delta lobe: NEE could not have found it.
        None => 1.0,
        Some(v) if v.delta => 1.0,
        Some(v) => match settings.strategy {
            Strategy::Mis => power_heuristic(v.pdf, light_pdf()),
            Strategy::LightOnly => 0.0,
            Strategy::BsdfOnly => 1.0,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn power_heuristic_weights_sum_to_one() {
        for (a, b) in [(1.0f32, 1.0f32), (0.3, 2.0), (5.0, 0.01)] {
            assert!((power_heuristic(a, b) + power_heuristic(b, a) - 1.0).abs() < 1e-6);
        }
        assert_eq!(power_heuristic(1.0, 1.0), 0.5);
        assert_eq!(power_heuristic(0.0, 1.0), 0.0);
        assert_eq!(power_heuristic(2.0, 0.0), 1.0);
        assert_eq!(power_heuristic(1.0, f32::INFINITY), 0.0);
    }

    #[test]
    fn power_heuristic_lanes_equal_the_scalar_weight_bit_for_bit() {
        use crate::real::test_util::reals;
        use crate::simd::{F32s, LANES};
        let mut s = SampleStream::new(23, 0, 0);
        for _ in 0..500 {
            let (mut a, b) = (reals(&mut s, 0.0, 50.0), reals(&mut s, 0.0, 1e20));
            a[5] = f32::INFINITY;
            let w = power_heuristic(F32s::new(a), F32s::new(b));
            for i in 0..LANES {
                assert_eq!(w.as_array()[i].to_bits(), power_heuristic(a[i], b[i]).to_bits(), "{} {}", a[i], b[i]);
            }
        }
    }
}
