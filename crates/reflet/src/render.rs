//! The render driver: samples are taken in passes over the whole image, each pass split into bands of
//! rows rendered in parallel on rayon's pool.
//!
//! A pass is either completed and added to the film, or — when the cancellation flag is raised — dropped
//! whole, so the film always holds a uniformly converged image of whole passes. Pass boundaries depend
//! only on the sample count, and each sample's random numbers only on (seed, pixel, sample, dimension),
//! so the image is the same bit for bit whatever the number of threads, and a render continued from a
//! film of whole passes ends exactly where an uninterrupted one would.
//!
//! The flag is checked before every sample, so a raised flag stops the workers within one camera
//! sample's work. After every completed pass the caller's `after_pass` hook sees the film, and may stop the
//! render there (a time limit) or save it (a checkpoint).

use crate::accel::HugeVec;
use crate::film::{AovFilm, Film};
use crate::geometry::packet::{LANES, Lanes, Rays};
use crate::integrator::aov::Aov;
use crate::integrator::direct::lanes::LaneRadiance;
use crate::integrator::{Integrator, PathSettings, Radiance, direct, path};
use crate::sampling::{PixelStrata, SampleStream, SamplerKind, first_2d, pixel_key};
use crate::scene::Scene;
use crate::simd::{F32s, U32s, Vec3s, first_lanes, select_u32, to_bools};
use glam::Vec2;
use rayon::prelude::*;
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// Rows per parallel task.
const BAND_ROWS: u32 = 8;

/// Where a render is, reported after every band.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// Samples per pixel completed in earlier passes.
    pub samples_done: u32,
    /// Samples per pixel asked for.
    pub samples_total: u32,
    /// Fraction of the whole render done, in [0, 1].
    pub fraction: f64,
}

/// What a render did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RenderReport {
    /// Samples per pixel now in the film.
    pub samples_per_pixel: u32,
    /// Passes completed by this call.
    pub passes: u32,
    /// Rays traced by this call (camera and shadow rays).
    pub rays: u64,
    /// Samples whose value was NaN or infinite, dropped (counted as black) rather than written.
    pub invalid_samples: u64,
    /// The first pixel `(x, y)` where an invalid sample was met.
    pub first_invalid_pixel: Option<(u32, u32)>,
    /// Whether the render stopped early because the flag was raised (the pass under way was dropped).
    pub cancelled: bool,
    /// Whether the render stopped early at a pass boundary because `after_pass` asked it to.
    pub stopped: bool,
}

/// Samples per pixel in each pass for a render of `spp` samples: small enough that the first image
/// comes soon, large enough that the per-pass work stays negligible.
pub fn pass_size(spp: u32) -> u32 {
    (spp / 8).clamp(1, 16)
}

/// Renders `scene` into `film` until it holds the scene's sample count, or `cancel` is raised.
/// `progress` is called from worker threads.
pub fn render(
    scene: &Scene,
    film: &mut Film,
    progress: &(dyn Fn(Progress) + Sync),
    cancel: &AtomicBool,
) -> RenderReport {
    render_with(scene, film, progress, cancel, &mut |_, _| ControlFlow::Continue(()))
}

/// [`render`], with `after_pass` called after every completed pass but the last, with the film and the
/// report so far (its counts are this call's); returning `ControlFlow::Break` stops the render there,
/// the film holding every pass done ([`RenderReport::stopped`]).
pub fn render_with(
    scene: &Scene,
    film: &mut Film,
    progress: &(dyn Fn(Progress) + Sync),
    cancel: &AtomicBool,
    after_pass: &mut dyn FnMut(&Film, &RenderReport) -> ControlFlow<()>,
) -> RenderReport {
    render_with_aovs(scene, film, None, progress, cancel, after_pass)
}

/// [`render_with`], also taking the auxiliary images of `aovs` with the same samples, pass for pass.
///
/// When `film` already holds passes that `aovs` does not (a render resumed from a checkpoint, which keeps
/// the image only), their AOV samples are taken first, pass by pass as they were, so the AOVs end as an
/// uninterrupted render's, bit for bit. If the render is cancelled during that, it stops there with the
/// film untouched and the AOVs behind it ([`AovFilm::samples_per_pixel`] tells).
pub fn render_with_aovs(
    scene: &Scene,
    film: &mut Film,
    mut aovs: Option<&mut AovFilm>,
    progress: &(dyn Fn(Progress) + Sync),
    cancel: &AtomicBool,
    after_pass: &mut dyn FnMut(&Film, &RenderReport) -> ControlFlow<()>,
) -> RenderReport {
    let (width, height) = (film.width(), film.height());
    assert_eq!((width, height), (scene.settings.width, scene.settings.height), "film and scene sizes differ");
    let spp = scene.settings.spp;
    let step = pass_size(spp);
    let strata = PixelStrata::new(spp);
    let pixels = width as usize * height as usize;
    let mut pass = HugeVec::<[f64; 3]>::zeroed(pixels);
    let kinds: Vec<Aov> = aovs.as_ref().map_or(Vec::new(), |a| a.aovs().to_vec());
    let mut aov_pass = vec![[0.0f64; 3]; pixels * kinds.len()];
    let mut report = RenderReport { samples_per_pixel: film.samples_per_pixel(), ..Default::default() };
    let total_pixel_samples = u64::from(spp) * u64::from(width) * u64::from(height);
    let done = AtomicU64::new(u64::from(film.samples_per_pixel()) * u64::from(width) * u64::from(height));
    let band_pixels = (width * BAND_ROWS) as usize;
    let tables = LaneTables::new(scene);

    // One pass of samples `first..first + count` over the whole image into the pass buffers, the image's
    // only if `radiance` and added to the film's sums `base`; `None` if cancelled.
    let run_pass = |first: u32,
                    count: u32,
                    radiance: bool,
                    pass: &mut [[f64; 3]],
                    base: &[[f64; 3]],
                    aov_pass: &mut Vec<[f64; 3]>| {
        let aov_bands: Vec<Option<&mut [[f64; 3]]>> = if kinds.is_empty() {
            (0..pass.len().div_ceil(band_pixels)).map(|_| None).collect()
        } else {
            aov_pass.chunks_mut(band_pixels * kinds.len()).map(Some).collect()
        };
        let bands: Vec<BandResult> = pass
            .par_chunks_mut(band_pixels)
            .zip(base.par_chunks(band_pixels))
            .zip(aov_bands.into_par_iter())
            .enumerate()
            .map(|(band, ((sums, base), aov_sums))| {
                let aov = aov_sums.map(|s| (kinds.as_slice(), s));
                let job = Band { y0: band as u32 * BAND_ROWS, samples: first..first + count, radiance };
                let band_samples = u64::from(count) * sums.len() as u64;
                let result = render_band(scene, &strata, &tables, &job, (sums, base), aov, cancel);
                if result.cancelled || !radiance {
                    return result;
                }
                let now = done.fetch_add(band_samples, Ordering::Relaxed);
                progress(Progress {
                    samples_done: first,
                    samples_total: spp,
                    fraction: (now + band_samples) as f64 / total_pixel_samples as f64,
                });
                result
            })
            .collect();
        (!bands.iter().any(|b| b.cancelled)).then_some(bands)
    };

    // AOVs behind the film (a resumed render): catch up, pass by pass.
    if let Some(a) = aovs.as_deref_mut() {
        while a.samples_per_pixel() < film.samples_per_pixel() {
            let first = a.samples_per_pixel();
            let count = step.min(film.samples_per_pixel() - first);
            let base = film.sums();
            if cancel.load(Ordering::Relaxed) || run_pass(first, count, false, &mut pass, base, &mut aov_pass).is_none()
            {
                report.cancelled = true;
                return report;
            }
            a.add_pass(&aov_pass, count);
        }
    }

    while film.samples_per_pixel() < spp {
        if cancel.load(Ordering::Relaxed) {
            report.cancelled = true;
            break;
        }
        let first = film.samples_per_pixel();
        let count = step.min(spp - first);
        let Some(bands) = run_pass(first, count, true, &mut pass, film.sums(), &mut aov_pass) else {
            report.cancelled = true;
            break;
        };
        for b in &bands {
            report.rays += b.rays;
            report.invalid_samples += b.invalid;
            if report.first_invalid_pixel.is_none() {
                report.first_invalid_pixel = b.first_invalid;
            }
        }
        film.swap_in_totals(&mut pass, count);
        if let Some(a) = aovs.as_deref_mut() {
            a.add_pass(&aov_pass, count);
        }
        report.passes += 1;
        report.samples_per_pixel = film.samples_per_pixel();
        if film.samples_per_pixel() < spp && after_pass(film, &report).is_break() {
            report.stopped = true;
            break;
        }
    }
    report.samples_per_pixel = film.samples_per_pixel();
    report
}

#[derive(Default)]
struct BandResult {
    rays: u64,
    invalid: u64,
    first_invalid: Option<(u32, u32)>,
    cancelled: bool,
}

/// The random numbers of sample `s` of pixel `(x, y)` and its position relative to the pixel's corner
/// (outside the pixel where the pixel filter reaches beyond it).
#[inline]
fn pixel_sample(scene: &Scene, strata: &PixelStrata, key: u64, s: u32) -> (SampleStream, Vec2) {
    let (stream, u) = match scene.settings.sampler {
        SamplerKind::Sobol => {
            let mut stream = SampleStream::sobol(key, s);
            let offset = stream.next_2d();
            (stream, offset)
        }
        SamplerKind::Stratified => {
            let mut stream = SampleStream::for_pixel(key, s);
            let offset = strata.position(s, (key >> 40) as u32, stream.next_2d());
            (stream, offset)
        }
        SamplerKind::Independent => {
            let mut stream = SampleStream::for_pixel(key, s);
            let offset = stream.next_2d();
            (stream, offset)
        }
    };
    (stream, scene.settings.filter.offset(u))
}

impl BandResult {
    /// Adds one sample's radiance to a pixel's sum; NaN and infinite values are counted, not added.
    #[inline]
    fn add(&mut self, acc: &mut [f64; 3], radiance: Radiance, x: u32, y: u32) {
        self.rays += u64::from(radiance.rays);
        let v = radiance.value;
        if v.is_finite() {
            acc[0] += f64::from(v.x);
            acc[1] += f64::from(v.y);
            acc[2] += f64::from(v.z);
        } else {
            self.invalid += 1;
            self.first_invalid.get_or_insert((x, y));
        }
    }
}

/// The lane-wise kernels' views of the scene, built once per render: the direct integrator's for
/// scenes lit by delta lights only, the path tracer's.
struct LaneTables {
    delta: Option<direct::lanes::DeltaLanes>,
    path: Option<path::lanes::PathLanes>,
}

impl LaneTables {
    fn new(scene: &Scene) -> Self {
        let direct = scene.integrator == Integrator::Direct;
        LaneTables {
            delta: direct.then(|| direct::lanes::DeltaLanes::new(scene)).flatten(),
            path: matches!(scene.integrator, Integrator::Path(_)).then(|| path::lanes::PathLanes::new(scene)),
        }
    }
}

/// What a band task renders: its first row, the samples, and whether the image's radiance (or only AOVs).
struct Band {
    y0: u32,
    samples: std::ops::Range<u32>,
    radiance: bool,
}

/// Renders samples `job.samples` of every pixel of the band starting at row `job.y0` into `sums`, each
/// pixel's sum added to its sum in `base` (radiance, when `job.radiance`), and into `aov` (the AOVs asked
/// for, pixel-major), unless `cancel` is raised (checked before each sample). Images without AOVs are
/// taken in packets: the direct integrator's by [`render_band_packets`] (lane-wise when the scene has
/// [`direct::lanes::DeltaLanes`]), the path tracer's by [`render_band_paths`].
fn render_band(
    scene: &Scene,
    strata: &PixelStrata,
    tables: &LaneTables,
    job: &Band,
    (sums, base): (&mut [[f64; 3]], &[[f64; 3]]),
    mut aov: Option<(&[Aov], &mut [[f64; 3]])>,
    cancel: &AtomicBool,
) -> BandResult {
    if aov.is_none() && job.radiance {
        match (&scene.integrator, &tables.path) {
            (Integrator::Direct, _) => {
                let delta = tables.delta.as_ref();
                return render_band_packets(scene, strata, delta, job.y0, (sums, base), job.samples.clone(), cancel);
            }
            (Integrator::Path(settings), Some(table)) => {
                let job = (job.y0, job.samples.clone());
                return render_band_paths(scene, strata, (table, settings), job, (sums, base), cancel);
            }
            _ => {}
        }
    }
    let width = scene.settings.width;
    let seed = scene.settings.seed;
    let mut result = BandResult::default();
    for (i, (sum, base)) in sums.iter_mut().zip(base).enumerate() {
        let (x, y) = (i as u32 % width, job.y0 + i as u32 / width);
        let pixel = u64::from(y) * u64::from(width) + u64::from(x);
        let key = pixel_key(seed, pixel);
        let mut acc = [0.0f64; 3];
        let mut aov_acc = [[0.0f64; 3]; Aov::ALL.len()];
        for s in job.samples.clone() {
            if cancel.load(Ordering::Relaxed) {
                result.cancelled = true;
                return result;
            }
            let (mut sampler, offset) = pixel_sample(scene, strata, key, s);
            let ray = scene.camera.generate_ray(Vec2::new(x as f32, y as f32) + offset);
            if let Some((kinds, _)) = &aov {
                let a = crate::integrator::aov::sample(scene, &ray, key, s);
                for (j, &kind) in kinds.iter().enumerate() {
                    let v = a.get(kind);
                    aov_acc[j][0] += f64::from(v.x);
                    aov_acc[j][1] += f64::from(v.y);
                    aov_acc[j][2] += f64::from(v.z);
                }
            }
            if !job.radiance {
                continue;
            }
            let radiance = scene.integrator.li(scene, &ray, &mut sampler);
            result.add(&mut acc, radiance, x, y);
        }
        *sum = [base[0] + acc[0], base[1] + acc[1], base[2] + acc[2]];
        if let Some((kinds, out)) = aov.as_mut() {
            let k = kinds.len();
            out[i * k..(i + 1) * k].copy_from_slice(&aov_acc[..k]);
        }
    }
    result
}

/// [`render_band`] for the direct integrator: the same samples, taken for [`LANES`] pixels of a row at
/// once ([`direct::lanes::li`] with `delta`, else [`direct::li_packet`]), and added to each pixel in the
/// same order, so the sums are the same.
fn render_band_packets(
    scene: &Scene,
    strata: &PixelStrata,
    delta: Option<&direct::lanes::DeltaLanes>,
    y0: u32,
    (sums, base): (&mut [[f64; 3]], &[[f64; 3]]),
    samples: std::ops::Range<u32>,
    cancel: &AtomicBool,
) -> BandResult {
    let width = scene.settings.width as usize;
    let seed = scene.settings.seed;
    let mut result = BandResult::default();
    let mut scratch = direct::PacketScratch::default();
    for (row, (row_sums, row_base)) in sums.chunks_mut(width).zip(base.chunks(width)).enumerate() {
        let y = y0 + row as u32;
        for (chunk, (chunk_sums, chunk_base)) in row_sums.chunks_mut(LANES).zip(row_base.chunks(LANES)).enumerate() {
            let x0 = (chunk * LANES) as u32;
            let lanes = chunk_sums.len();
            let keys: [u64; LANES] =
                std::array::from_fn(|i| pixel_key(seed, u64::from(y) * width as u64 + u64::from(x0) + i as u64));
            let mut acc = Accumulator::default();
            let mut radiance = [Radiance::default(); LANES];
            for s in samples.clone() {
                if cancel.load(Ordering::Relaxed) {
                    result.cancelled = true;
                    return result;
                }
                match delta {
                    Some(delta) => {
                        let rays = camera_packet(scene, strata, &keys, s, x0, y);
                        let radiance = direct::lanes::li(scene, delta, &rays, lanes);
                        acc.add_lanes(&radiance, lanes, &mut result, x0, y);
                        continue;
                    }
                    None => {
                        let mut rays = Rays::default();
                        let mut samplers: [SampleStream; LANES] = std::array::from_fn(|i| {
                            if i >= lanes {
                                // Past the row's end: an unused lane, never read.
                                return SampleStream::for_pixel(0, 0);
                            }
                            let (sampler, offset) = pixel_sample(scene, strata, keys[i], s);
                            let film = Vec2::new((x0 + i as u32) as f32, y as f32) + offset;
                            rays.set(i, &scene.camera.generate_ray(film));
                            sampler
                        });
                        direct::li_packet(scene, &rays, lanes, &mut samplers, &mut scratch, &mut radiance);
                    }
                }
                acc.add(&radiance, lanes, &mut result, x0, y);
            }
            result.rays += acc.rays.to_array().iter().map(|&r| u64::from(r)).sum::<u64>();
            for (i, (sum, base)) in chunk_sums.iter_mut().zip(chunk_base).enumerate() {
                *sum = [base[0] + acc.sum[0][i], base[1] + acc.sum[1][i], base[2] + acc.sum[2][i]];
            }
        }
    }
    result
}

/// [`render_band`] for the path tracer: the samples `samples` of the band from row `y0`, a row at a time
/// ([`path::lanes::render`] over the row's samples), each pixel's estimates added in the order of its
/// samples, so the sums are the same.
fn render_band_paths(
    scene: &Scene,
    strata: &PixelStrata,
    tracer: (&path::lanes::PathLanes, &PathSettings),
    (y0, samples): (u32, std::ops::Range<u32>),
    (sums, base): (&mut [[f64; 3]], &[[f64; 3]]),
    cancel: &AtomicBool,
) -> BandResult {
    let width = scene.settings.width as usize;
    let seed = scene.settings.seed;
    let per_pixel = samples.len();
    let mut result = BandResult::default();
    let mut estimates = vec![Radiance::default(); width * per_pixel];
    for (row, (row_sums, row_base)) in sums.chunks_mut(width).zip(base.chunks(width)).enumerate() {
        let y = y0 + row as u32;
        let first_pixel = u64::from(y) * width as u64;
        // Sample k of the row is sample samples.start + k / width of pixel k % width.
        let start = |k: usize| {
            let x = (k % width) as u32;
            let (sampler, offset) = pixel_sample(
                scene,
                strata,
                pixel_key(seed, first_pixel + u64::from(x)),
                samples.start + (k / width) as u32,
            );
            (sampler, scene.camera.generate_ray(Vec2::new(x as f32, y as f32) + offset))
        };
        let finish = |k: usize, r: Radiance| estimates[k] = r;
        if !path::lanes::render(scene, tracer, width * per_pixel, start, finish, cancel) {
            result.cancelled = true;
            return result;
        }
        for (x, (sum, base)) in row_sums.iter_mut().zip(row_base).enumerate() {
            let mut acc = [0.0f64; 3];
            for s in 0..per_pixel {
                result.add(&mut acc, estimates[s * width + x], x as u32, y);
            }
            *sum = [base[0] + acc[0], base[1] + acc[1], base[2] + acc[2]];
        }
    }
    result
}

/// The camera rays of sample `s` of the [`LANES`] pixels from `(x0, y)` whose keys are `keys` (some may lie
/// past the row's end): those of [`pixel_sample`] and [`Camera::generate_ray`](crate::camera::Camera),
/// lane-wise where the sampler allows.
#[inline]
fn camera_packet(scene: &Scene, strata: &PixelStrata, keys: &[u64; LANES], s: u32, x0: u32, y: u32) -> Rays {
    let offsets = match scene.settings.sampler {
        SamplerKind::Stratified => strata.positions(s, keys),
        SamplerKind::Independent => {
            let u: [Vec2; LANES] = std::array::from_fn(|i| first_2d(keys[i], s));
            Some([u.map(|u| u.x), u.map(|u| u.y)])
        }
        SamplerKind::Sobol => None,
    };
    let [ux, uy] = offsets.unwrap_or_else(|| {
        let offsets: [Vec2; LANES] = std::array::from_fn(|i| pixel_sample(scene, strata, keys[i], s).1);
        [offsets.map(|o| o.x), offsets.map(|o| o.y)]
    });
    let x: Lanes = std::array::from_fn(|i| (x0 + i as u32) as f32 + ux[i]);
    let y: Lanes = std::array::from_fn(|i| y as f32 + uy[i]);
    scene.camera.generate_rays(F32s::new(x), F32s::new(y))
}

/// A packet's pixel sums, lane-wise.
#[derive(Default)]
struct Accumulator {
    sum: [[f64; LANES]; 3],
    /// Rays traced, lane-wise ([`Accumulator::add_lanes`] counts here).
    rays: U32s,
}

impl Accumulator {
    /// [`Accumulator::add`] for lane-wise radiance, its rays counted lane-wise (in `rays`).
    #[inline(always)]
    fn add_lanes(&mut self, radiance: &LaneRadiance, lanes: usize, result: &mut BandResult, x0: u32, y: u32) {
        let v = radiance.value;
        let finite = v.x.is_finite() & v.y.is_finite() & v.z.is_finite();
        // The sums start at +0 and so never become −0: adding +0 leaves them as they are. The lanes past
        // `lanes` add the background to sums nobody reads.
        let v = Vec3s::select(finite, v, Vec3s::default());
        for (sum, v) in self.sum.iter_mut().zip(v.store()) {
            for i in 0..LANES {
                sum[i] += f64::from(v[i]);
            }
        }
        let used = first_lanes(lanes);
        self.rays += select_u32(used, radiance.rays, U32s::splat(0));
        let invalid = used & !finite;
        if invalid.any() {
            for (i, _) in to_bools(invalid).iter().enumerate().filter(|(_, invalid)| **invalid) {
                result.invalid += 1;
                result.first_invalid.get_or_insert((x0 + i as u32, y));
            }
        }
    }

    /// [`BandResult::add`] for the first `lanes` lanes of `radiance`, the pixels from `(x0, y)`.
    #[inline]
    fn add(&mut self, radiance: &[Radiance; LANES], lanes: usize, result: &mut BandResult, x0: u32, y: u32) {
        let mut all_finite = true;
        for (i, r) in radiance.iter().enumerate().take(lanes) {
            let finite = r.value.is_finite();
            all_finite &= finite;
            for c in 0..3 {
                // The sums start at +0 and so never become −0: adding +0 leaves them as they are.
                self.sum[c][i] += if finite { f64::from(r.value[c]) } else { 0.0 };
            }
            result.rays += u64::from(r.rays);
        }
        if !all_finite {
            for (i, r) in radiance.iter().enumerate().take(lanes) {
                if !r.value.is_finite() {
                    result.invalid += 1;
                    result.first_invalid.get_or_insert((x0 + i as u32, y));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Overrides, SceneFormat, load_str};

    /// The driver's packets give the film the one-ray-at-a-time integrator would: every pixel's sum, bit
    /// for bit, with a width that leaves a partial packet at the end of each row and passes of several
    /// samples; for each sampler (the stratified one with strata of both kinds), through the lane-wise
    /// delta-light form (Figures 1 and 3, a point light) and the other (an area light added).
    #[test]
    fn packet_bands_sum_what_single_rays_sum() {
        let area = "[[lights]]\ntype = \"quad\"\ncorner = [-1, 3, 0]\nedge_u = [2, 0, 0]\nedge_v = [0, 0, 2]\nradiance = [3, 3, 3]\n";
        let cases = [
            ("fig3a-plastic-s8", "stratified", 6, ""),
            ("fig1-lambert", "stratified", 8, ""),
            ("fig1-lambert", "independent", 3, ""),
            ("fig1-lambert", "sobol", 4, ""),
            ("fig1-lambert", "stratified", 4, area),
        ];
        for (file, sampler, spp, extra) in cases {
            let path = format!("{}/../../scenes/seed/{file}.toml", env!("CARGO_MANIFEST_DIR"));
            let toml =
                std::fs::read_to_string(path).unwrap().replace("\"stratified\"", &format!("\"{sampler}\"")) + extra;
            let overrides = Overrides { width: Some(43), height: Some(17), spp: Some(spp), seed: None };
            let scene = load_str("fig.toml", &toml, SceneFormat::Toml, &overrides).unwrap();
            assert_eq!(direct::lanes::DeltaLanes::new(&scene).is_some(), extra.is_empty());
            let mut film = Film::new(43, 17);
            render(&scene, &mut film, &|_| {}, &AtomicBool::new(false));
            let strata = PixelStrata::new(spp);
            for y in 0..17u32 {
                for x in 0..43u32 {
                    let key = pixel_key(scene.settings.seed, u64::from(y) * 43 + u64::from(x));
                    let mut want = [0.0f64; 3];
                    for s in 0..spp {
                        let (mut sampler, offset) = pixel_sample(&scene, &strata, key, s);
                        let ray = scene.camera.generate_ray(Vec2::new(x as f32, y as f32) + offset);
                        let v = direct::li(&scene, &ray, &mut sampler).value;
                        for (w, c) in want.iter_mut().zip(v.to_array()) {
                            *w += f64::from(c);
                        }
                    }
                    assert_eq!(film.sums()[(y * 43 + x) as usize], want, "{file} {sampler}: pixel ({x}, {y})");
                }
            }
        }
    }

    /// The path tracer's packets give the film what one path at a time gives, bit for bit: the Cornell box
    /// with a partial packet at each row's end and passes of several samples, for each sampler.
    #[test]
    fn path_bands_sum_what_single_paths_sum() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/cornell.toml");
        for sampler in ["sobol", "stratified", "independent"] {
            let toml = std::fs::read_to_string(path).unwrap();
            let toml = toml.replacen("[render]\n", &format!("[render]\nsampler = \"{sampler}\"\n"), 1);
            let overrides = Overrides { width: Some(43), height: Some(17), spp: Some(9), seed: None };
            let scene = load_str("cornell.toml", &toml, SceneFormat::Toml, &overrides).unwrap();
            let Integrator::Path(settings) = scene.integrator else { panic!("the Cornell box is path traced") };
            let mut film = Film::new(43, 17);
            let report = render(&scene, &mut film, &|_| {}, &AtomicBool::new(false));
            assert_eq!(report.passes, 9, "passes of one sample each");
            let strata = PixelStrata::new(9);
            let mut rays = 0;
            for y in 0..17u32 {
                for x in 0..43u32 {
                    let key = pixel_key(scene.settings.seed, u64::from(y) * 43 + u64::from(x));
                    let mut want = [0.0f64; 3];
                    for s in 0..9 {
                        let (mut sampler, offset) = pixel_sample(&scene, &strata, key, s);
                        let ray = scene.camera.generate_ray(Vec2::new(x as f32, y as f32) + offset);
                        let r = path::li(&scene, &ray, &mut sampler, &settings);
                        rays += u64::from(r.rays);
                        for (w, c) in want.iter_mut().zip(r.value.to_array()) {
                            *w += f64::from(c);
                        }
                    }
                    assert_eq!(film.sums()[(y * 43 + x) as usize], want, "{sampler}: pixel ({x}, {y})");
                }
            }
            assert_eq!(report.rays, rays, "{sampler}");
        }
    }
}
