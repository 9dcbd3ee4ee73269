//! The render driver: samples are taken in passes over the whole image, each pass split into bands of
//! rows rendered in parallel on rayon's pool by the integrator ([`Renderer::render_band`]).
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
//!
//! [`render_passes`] renders any range of passes, into a film holding the passes before it or into an
//! empty one: a render split into ranges of passes, continued film by film or added film by film
//! ([`Film::add`]), is the one render.

use crate::accel::HugeVec;
use crate::film::{AovFilm, Film};
use crate::integrator::{AovSums, BandReport, BandTask, ImageSums, Renderer};
use crate::scene::Scene;
use crate::settings::RenderSettings;
use rayon::prelude::*;
use std::ops::{ControlFlow, Range};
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

/// How many passes a render of `spp` samples per pixel takes (the last may be shorter).
pub fn pass_count(spp: u32) -> u32 {
    spp.div_ceil(pass_size(spp))
}

/// The sample indices of pass `pass` of a render of `spp` samples per pixel.
pub fn pass_samples(spp: u32, pass: u32) -> Range<u32> {
    let step = pass_size(spp);
    (pass * step).min(spp)..((pass + 1) * step).min(spp)
}

/// Renders `scene` into `film` until it holds the sample count of `settings`, or `cancel` is raised.
/// `progress` is called from worker threads.
pub fn render(
    scene: &Scene,
    settings: &RenderSettings,
    film: &mut Film,
    progress: &(dyn Fn(Progress) + Sync),
    cancel: &AtomicBool,
) -> RenderReport {
    render_with(scene, settings, film, progress, cancel, &mut |_, _| ControlFlow::Continue(()))
}

/// [`render`], with `after_pass` called after every completed pass but the last, with the film and the
/// report so far (its counts are this call's); returning `ControlFlow::Break` stops the render there,
/// the film holding every pass done ([`RenderReport::stopped`]).
pub fn render_with(
    scene: &Scene,
    settings: &RenderSettings,
    film: &mut Film,
    progress: &(dyn Fn(Progress) + Sync),
    cancel: &AtomicBool,
    after_pass: &mut dyn FnMut(&Film, &RenderReport) -> ControlFlow<()>,
) -> RenderReport {
    render_with_aovs(scene, settings, film, None, progress, cancel, after_pass)
}

/// [`render_with`], also taking the auxiliary images of `aovs` with the same samples, pass for pass.
///
/// When `film` already holds passes that `aovs` does not (a render resumed from a checkpoint, which keeps
/// the image only), their AOV samples are taken first, pass by pass as they were, so the AOVs end as an
/// uninterrupted render's, bit for bit. If the render is cancelled during that, it stops there with the
/// film untouched and the AOVs behind it ([`AovFilm::samples_per_pixel`] tells).
pub fn render_with_aovs(
    scene: &Scene,
    settings: &RenderSettings,
    film: &mut Film,
    mut aovs: Option<&mut AovFilm>,
    progress: &(dyn Fn(Progress) + Sync),
    cancel: &AtomicBool,
    after_pass: &mut dyn FnMut(&Film, &RenderReport) -> ControlFlow<()>,
) -> RenderReport {
    assert_eq!(film.samples().start, 0, "a render continues a film of its first passes");
    let mut driver = Driver::new(scene, settings, film, aovs.as_deref().map(AovFilm::aovs), progress, cancel);
    let mut report = RenderReport { samples_per_pixel: film.samples_per_pixel(), ..Default::default() };
    // AOVs behind the film (a resumed render): catch up, pass by pass.
    if let Some(a) = aovs.as_deref_mut() {
        while a.samples_per_pixel() < film.samples_per_pixel() {
            let first = a.samples_per_pixel();
            let samples = first..(first + pass_size(settings.spp)).min(film.samples_per_pixel());
            if !driver.aov_pass(samples.clone(), film, a) {
                report.cancelled = true;
                return report;
            }
        }
    }
    let first_pass = film.samples_per_pixel().div_ceil(pass_size(settings.spp));
    driver.passes(film, aovs, first_pass..pass_count(settings.spp), &mut report, after_pass);
    report
}

/// Renders passes `passes` of the render `settings` describe (pass `k` holds the samples
/// [`pass_samples`]`(spp, k)`) into `film`, which holds the passes before them, or is empty (then it
/// becomes the film of these passes alone), until `cancel` is raised: a pass under way then is dropped
/// ([`RenderReport::cancelled`]). Panics if `film` holds other samples, or is not of the settings' size.
///
/// A render is the same film whichever way its passes are split into ranges: rendering the ranges in
/// order into the same film gives it bit for bit, and so does adding the films of single passes in pass
/// order ([`Film::add`]), since the render adds each pass's sums to the film exactly so. A film of
/// several passes holds their sum, which added to another rounds otherwise: within an `f64` rounding per
/// pixel, not bit for bit.
pub fn render_passes(
    scene: &Scene,
    settings: &RenderSettings,
    film: &mut Film,
    passes: Range<u32>,
    progress: &(dyn Fn(Progress) + Sync),
    cancel: &AtomicBool,
) -> RenderReport {
    let first = pass_samples(settings.spp, passes.start).start;
    if film.samples_per_pixel() == 0 {
        film.start_at(first);
    }
    assert_eq!(film.samples().end, first, "the film must hold the samples before the passes");
    let mut report = RenderReport { samples_per_pixel: film.samples_per_pixel(), ..Default::default() };
    let mut driver = Driver::new(scene, settings, film, None, progress, cancel);
    let passes = passes.start..passes.end.min(pass_count(settings.spp));
    driver.passes(film, None, passes, &mut report, &mut |_, _| ControlFlow::Continue(()));
    report
}

/// One render's passes: the integrator, the buffers a pass is rendered into, the progress so far.
struct Driver<'a> {
    settings: &'a RenderSettings,
    renderer: Renderer<'a>,
    progress: &'a (dyn Fn(Progress) + Sync),
    cancel: &'a AtomicBool,
    /// The film's sums after the pass under way (swapped with the film's when it is whole).
    totals: HugeVec<[f64; 3]>,
    /// The AOVs asked for, and their film's sums after the pass under way (swapped as `totals` is).
    aov_kinds: Vec<crate::film::Aov>,
    aov_totals: HugeVec<[f64; 3]>,
    /// Pixel samples done, for the progress.
    done: AtomicU64,
}

impl<'a> Driver<'a> {
    fn new(
        scene: &'a Scene,
        settings: &'a RenderSettings,
        film: &Film,
        aovs: Option<&[crate::film::Aov]>,
        progress: &'a (dyn Fn(Progress) + Sync),
        cancel: &'a AtomicBool,
    ) -> Self {
        assert_eq!((film.width(), film.height()), (settings.width, settings.height), "film and render sizes differ");
        let pixels = film.width() as usize * film.height() as usize;
        let aov_kinds = aovs.map_or_else(Vec::new, <[_]>::to_vec);
        Driver {
            settings,
            renderer: Renderer::new(scene, settings),
            progress,
            cancel,
            totals: HugeVec::zeroed(pixels),
            aov_totals: HugeVec::zeroed(pixels * aov_kinds.len()),
            aov_kinds,
            done: AtomicU64::new(u64::from(film.samples().end) * pixels as u64),
        }
    }

    /// Renders `passes` into `film` (and `aovs`), adding to `report`, until one is cancelled or
    /// `after_pass` stops the render.
    fn passes(
        &mut self,
        film: &mut Film,
        mut aovs: Option<&mut AovFilm>,
        passes: Range<u32>,
        report: &mut RenderReport,
        after_pass: &mut dyn FnMut(&Film, &RenderReport) -> ControlFlow<()>,
    ) {
        let spp = self.settings.spp;
        for pass in passes.clone() {
            if self.cancel.load(Ordering::Relaxed) {
                report.cancelled = true;
                break;
            }
            let samples = pass_samples(spp, pass);
            let aov_base = aovs.as_deref().map(AovFilm::sums);
            let Some(bands) = self.pass(samples.clone(), film.sums(), true, aov_base) else {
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
            film.swap_in_totals(&mut self.totals, samples.len() as u32);
            if let Some(a) = aovs.as_deref_mut() {
                a.swap_in_totals(&mut self.aov_totals, samples.len() as u32);
            }
            report.passes += 1;
            report.samples_per_pixel = film.samples_per_pixel();
            if pass + 1 < passes.end && after_pass(film, report).is_break() {
                report.stopped = true;
                break;
            }
        }
        report.samples_per_pixel = film.samples_per_pixel();
    }

    /// The AOVs alone of the samples `samples`, added to `aovs`; false if cancelled.
    fn aov_pass(&mut self, samples: Range<u32>, film: &Film, aovs: &mut AovFilm) -> bool {
        if self.cancel.load(Ordering::Relaxed)
            || self.pass(samples.clone(), film.sums(), false, Some(aovs.sums())).is_none()
        {
            return false;
        }
        aovs.swap_in_totals(&mut self.aov_totals, samples.len() as u32);
        true
    }

    /// Samples `samples` of every pixel, band by band in parallel: the image's (when `image`) added to the
    /// film's sums `base` into the totals, and the AOVs' (when `aov_base`, their film's sums) added to
    /// their film's sums into theirs; `None` if cancelled.
    fn pass(
        &mut self,
        samples: Range<u32>,
        base: &[[f64; 3]],
        image: bool,
        aov_base: Option<&[[f64; 3]]>,
    ) -> Option<Vec<BandReport>> {
        let width = self.settings.width as usize;
        let band_pixels = width * BAND_ROWS as usize;
        let kinds = &self.aov_kinds[..];
        let aov_bands: Vec<Option<AovSums>> = match aov_base.filter(|_| !kinds.is_empty()) {
            None => (0..base.len().div_ceil(band_pixels)).map(|_| None).collect(),
            Some(aov_base) => {
                let band = band_pixels * kinds.len();
                let totals = self.aov_totals.chunks_mut(band);
                totals.zip(aov_base.chunks(band)).map(|(sums, base)| Some(AovSums { kinds, base, sums })).collect()
            }
        };
        let (renderer, progress, cancel, done) = (&self.renderer, self.progress, self.cancel, &self.done);
        let total_pixel_samples = u64::from(self.settings.spp) * base.len() as u64;
        let spp = self.settings.spp;
        let bands: Vec<BandReport> = self
            .totals
            .par_chunks_mut(band_pixels)
            .zip(base.par_chunks(band_pixels))
            .zip(aov_bands.into_par_iter())
            .enumerate()
            .map(|(band, ((totals, base), aov_sums))| {
                let band_samples = samples.len() as u64 * base.len() as u64;
                let task = BandTask {
                    y0: band as u32 * BAND_ROWS,
                    samples: samples.clone(),
                    image: image.then_some(ImageSums { base, totals }),
                    aovs: aov_sums,
                };
                let report = renderer.render_band(task, cancel);
                if report.cancelled || !image {
                    return report;
                }
                let now = done.fetch_add(band_samples, Ordering::Relaxed);
                progress(Progress {
                    samples_done: samples.start,
                    samples_total: spp,
                    fraction: (now + band_samples) as f64 / total_pixel_samples as f64,
                });
                report
            })
            .collect();
        (!bands.iter().any(|b| b.cancelled)).then_some(bands)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::film::Aov;
    use crate::integrator::aov::{self, AovSample};
    use crate::integrator::{Context, Integrator, direct, path};
    use crate::scene::{Overrides, SceneFormat, load_str};

    /// Every pixel's sums of its samples `0..spp` taken one camera ray at a time by the integrator's
    /// scalar form, and of its AOVs by [`aov::sample`]; and the rays traced.
    fn single_ray_sums(scene: &Scene, settings: &RenderSettings) -> (Vec<[f64; 3]>, Vec<[f64; 3]>, u64) {
        let cx = Context::new(scene, settings);
        let (mut image, mut aovs, mut rays) = (Vec::new(), Vec::new(), 0);
        for y in 0..settings.height {
            for x in 0..settings.width {
                let key = cx.key(x, y);
                let (mut want, mut want_aovs) = ([0.0f64; 3], [[0.0f64; 3]; 3]);
                for s in 0..settings.spp {
                    let mut c = cx.camera_sample(key, x, y, s);
                    let r = match settings.integrator {
                        Integrator::Direct => direct::li(scene, &c.ray, &mut c.stream),
                        Integrator::Path(p) => path::li(scene, &c.ray, &mut c.stream, &p),
                    };
                    rays += u64::from(r.rays);
                    for (w, v) in want.iter_mut().zip(r.value.to_array()) {
                        *w += f64::from(v);
                    }
                    let a: AovSample = aov::sample(scene, &c.ray, key, s);
                    for (sum, kind) in want_aovs.iter_mut().zip(Aov::ALL) {
                        for (w, v) in sum.iter_mut().zip(a.get(kind).to_array()) {
                            *w += f64::from(v);
                        }
                    }
                }
                image.push(want);
                aovs.extend(want_aovs);
            }
        }
        (image, aovs, rays)
    }

    /// The driver's film and AOVs, through the integrators' packets, equal the sums of one ray at a time,
    /// bit for bit.
    fn check_against_single_rays(scene: &Scene, settings: &RenderSettings, what: &str) -> RenderReport {
        let (w, h) = (settings.width, settings.height);
        let mut film = Film::new(w, h);
        let mut aov_film = AovFilm::new(w, h, &Aov::ALL);
        let cancel = AtomicBool::new(false);
        let report =
            render_with_aovs(scene, settings, &mut film, Some(&mut aov_film), &|_| {}, &cancel, &mut |_, _| {
                ControlFlow::Continue(())
            });
        let (image, aovs, rays) = single_ray_sums(scene, settings);
        assert_eq!(report.rays, rays, "{what}");
        let n = f64::from(settings.spp);
        for (i, want) in image.iter().enumerate() {
            assert_eq!(film.sums()[i], *want, "{what}: pixel ({}, {})", i as u32 % w, i as u32 / w);
            for (j, kind) in Aov::ALL.into_iter().enumerate() {
                let want = aovs[3 * i + j].map(|v| (v / n) as f32);
                let got = aov_film.pixels(kind).unwrap()[i];
                assert_eq!(got, want, "{what}: {kind:?} of pixel ({}, {})", i as u32 % w, i as u32 / w);
            }
        }
        report
    }

    fn load(path: &str, sampler: &str, overrides: Overrides, extra: &str) -> (Scene, RenderSettings) {
        let path = format!("{}/../../scenes/{path}.toml", env!("CARGO_MANIFEST_DIR"));
        let toml = std::fs::read_to_string(path).unwrap() + extra;
        let toml = toml.replace("sampler = \"stratified\"", "").replacen(
            "[render]\n",
            &format!("[render]\nsampler = \"{sampler}\"\n"),
            1,
        );
        load_str("scene.toml", &toml, SceneFormat::Toml, &overrides).unwrap_or_else(|e| panic!("{e}"))
    }

    /// The direct integrator's packets give the film and the AOVs one ray at a time would: every
    /// pixel's sum, bit for bit, with a width that leaves a partial packet at the end of each row and
    /// passes of several samples; for each sampler (the stratified one with strata of both kinds),
    /// through the lane-wise delta-light form (Figures 1 and 3, a point light) and the other (an area
    /// light added).
    #[test]
    fn packet_bands_sum_what_single_rays_sum() {
        let area = "[[lights]]\ntype = \"quad\"\ncorner = [-1, 3, 0]\nedge_u = [2, 0, 0]\nedge_v = [0, 0, 2]\nradiance = [3, 3, 3]\n";
        let cases = [
            ("seed/fig3a-plastic-s8", "stratified", 6, ""),
            ("seed/fig1-lambert", "stratified", 8, ""),
            ("seed/fig1-lambert", "independent", 3, ""),
            ("seed/fig1-lambert", "sobol", 4, ""),
            ("seed/fig1-lambert", "sobol", 11, ""),
            ("seed/fig3a-plastic-s8", "sobol", 5, ""),
            ("seed/fig3a-plastic-s8", "independent", 5, ""),
            ("seed/fig4c-cook-torrance-metal1", "sobol", 3, ""),
            ("seed/fig1-lambert", "stratified", 4, area),
        ];
        for (file, sampler, spp, extra) in cases {
            let overrides = Overrides { width: Some(43), height: Some(17), spp: Some(spp), seed: None };
            let (scene, settings) = load(file, sampler, overrides, extra);
            assert_eq!(direct::lanes::DeltaLanes::new(&scene).is_some(), extra.is_empty());
            check_against_single_rays(&scene, &settings, &format!("{file} {sampler}"));
        }
    }

    /// The path tracer's packets give the film and the AOVs one path at a time gives, bit for bit: the
    /// Cornell box with a partial packet at each row's end and passes of several samples, for each
    /// sampler.
    #[test]
    fn path_bands_sum_what_single_paths_sum() {
        for sampler in ["sobol", "stratified", "independent"] {
            let overrides = Overrides { width: Some(43), height: Some(17), spp: Some(9), seed: None };
            let (scene, settings) = load("cornell", sampler, overrides, "");
            assert!(matches!(settings.integrator, Integrator::Path(_)), "the Cornell box is path traced");
            let report = check_against_single_rays(&scene, &settings, sampler);
            assert_eq!(report.passes, 9, "passes of one sample each");
        }
    }

    /// A render split into ranges of passes is the one render, bit for bit: continued range by range in
    /// one film, or single passes rendered apart and added in order; a film of later passes starts
    /// where they do, and films are refused out of order.
    #[test]
    fn ranges_of_passes_make_the_render() {
        let cancel = AtomicBool::new(false);
        for (file, spp) in [("cornell", 40), ("seed/fig1-lambert", 19)] {
            let overrides = Overrides { width: Some(21), height: Some(13), spp: Some(spp), seed: None };
            let (scene, settings) = load(file, "sobol", overrides, "");
            let passes = pass_count(spp);
            assert!(passes >= 5, "{file}: {passes} passes");
            let mut whole = Film::new(21, 13);
            render(&scene, &settings, &mut whole, &|_| {}, &cancel);
            assert_eq!(whole.samples(), 0..spp);

            let mut continued = Film::new(21, 13);
            for range in [0..1, 1..3, 3..3, 3..passes] {
                render_passes(&scene, &settings, &mut continued, range, &|_| {}, &cancel);
            }
            assert_eq!(continued, whole, "{file}: continued range by range");

            let mut added = Film::new(21, 13);
            let mut later = None;
            for pass in 0..passes {
                let mut one = Film::new(21, 13);
                render_passes(&scene, &settings, &mut one, pass..pass + 1, &|_| {}, &cancel);
                assert_eq!(one.samples(), pass_samples(spp, pass));
                if pass == 2 {
                    later = Some(one.clone());
                }
                added.add(&one).unwrap();
            }
            assert_eq!(added.sums(), whole.sums(), "{file}: single passes added in order");
            assert_eq!(added.samples(), whole.samples());
            assert!(added.add(&later.unwrap()).is_err(), "a film that does not follow is refused");
        }
    }
}
