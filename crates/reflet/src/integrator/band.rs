//! What every integrator's band loop shares: the task it is given ([`BandTask`]: rows, samples, where the
//! sums go), what it reports ([`BandReport`]), where each camera sample starts ([`Context`]), and the
//! per-pixel sums of radiance and AOVs, one pixel or a packet's lanes at a time.
//!
//! Sums are `f64`, each pixel's samples added in sample order starting from +0, then added to the film's
//! sum (`base`): so a band's sums depend neither on how its pixels were grouped into packets nor on the
//! order the packets finished in.

use super::Radiance;
use super::aov::{AovLanes, AovSample};
use crate::camera::Camera;
use crate::film::Aov;
use crate::geometry::Ray;
use crate::geometry::packet::Rays;
use crate::pixel_filter::PixelFilter;
use crate::sampling::{PixelStrata, SampleStream, SamplerKind, SobolPixels, first_2d, pixel_key};
use crate::scene::Scene;
use crate::settings::RenderSettings;
use crate::simd::{F32s, LANES, Lanes, U32s, Vec3s, first_lanes, select_u32, to_bools};
use glam::Vec2;
use std::ops::Range;

/// One band's work: samples `samples` of every pixel of the rows from `y0` (as many as `image` or `aovs`
/// holds pixels, whole rows of the image's width).
pub struct BandTask<'a> {
    /// The band's first row.
    pub y0: u32,
    /// The sample indices taken in every pixel.
    pub samples: Range<u32>,
    /// The image's sums; `None` to take the AOVs only (a resumed render whose AOVs are behind its film).
    pub image: Option<ImageSums<'a>>,
    /// The AOVs asked for, if any.
    pub aovs: Option<AovSums<'a>>,
}

impl BandTask<'_> {
    /// Pixels in the band.
    pub fn pixels(&self) -> usize {
        match (&self.image, &self.aovs) {
            (Some(image), _) => image.totals.len(),
            (None, Some(aovs)) => aovs.sums.len() / aovs.kinds.len().max(1),
            (None, None) => 0,
        }
    }
}

/// A band's image sums: pixel `i`'s film sum is `base[i]`, and `totals[i]` becomes `base[i]` plus the
/// sum of the band's new samples of pixel `i`.
pub struct ImageSums<'a> {
    /// The film's sums, row-major.
    pub base: &'a [[f64; 3]],
    /// Where the totals go.
    pub totals: &'a mut [[f64; 3]],
}

/// A band's AOV sums: the AOVs asked for, the AOV film's sums and where their totals go, pixel-major (pixel
/// `i`'s sum of `kinds[j]` at `base[i * kinds.len() + j]`), as [`ImageSums`]: the totals are the film's sums
/// plus the band's new samples, so the film takes them by a swap rather than a pass over its sums.
pub struct AovSums<'a> {
    /// The AOVs, in the film's order.
    pub kinds: &'a [Aov],
    /// The AOV film's sums.
    pub base: &'a [[f64; 3]],
    /// Where the totals go.
    pub sums: &'a mut [[f64; 3]],
}

impl AovSums<'_> {
    /// Pixel `i`'s totals become its film sums plus `acc`'s.
    #[inline]
    pub fn set(&mut self, i: usize, acc: &AovAccumulator) {
        let k = self.kinds.len();
        for ((sum, base), acc) in self.sums[i * k..(i + 1) * k].iter_mut().zip(&self.base[i * k..]).zip(&acc.0) {
            *sum = total(base, acc);
        }
    }
}

/// The sums of one pixel's AOV samples, in the order of [`AovSums::kinds`].
#[derive(Clone, Copy, Debug, Default)]
pub struct AovAccumulator([[f64; 3]; Aov::ALL.len()]);

impl AovAccumulator {
    /// Adds one sample's AOVs `kinds`.
    #[inline]
    pub fn add(&mut self, kinds: &[Aov], sample: &AovSample) {
        for (acc, &kind) in self.0.iter_mut().zip(kinds) {
            let v = sample.get(kind);
            acc[0] += f64::from(v.x);
            acc[1] += f64::from(v.y);
            acc[2] += f64::from(v.z);
        }
    }
}

/// The sums of a packet's AOV samples, lane by lane: [`AovAccumulator`]s of [`LANES`] pixels, added
/// lane-wise (the same additions in the same order, so the same sums bit for bit).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct LaneAovSums([[[f64; LANES]; 3]; Aov::ALL.len()]);

impl LaneAovSums {
    /// Adds one sample's AOVs `kinds` in every lane. The depth's three channels are one value: it is
    /// summed once, into the first ([`LaneAovSums::lane`] copies it).
    #[inline(always)]
    pub fn add(&mut self, kinds: &[Aov], sample: &AovLanes) {
        // One whole-vector addition per AOV (a value chosen by the AOV's kind inside the loop over the
        // lanes made the compiler add lane by lane).
        for (sums, &kind) in self.0.iter_mut().zip(kinds) {
            match kind {
                Aov::Albedo => add_lanes(sums, &sample.albedo.store()),
                Aov::Normal => add_lanes(sums, &sample.normal.store()),
                Aov::Depth => add_lanes(&mut sums[..1], &[sample.depth.to_array()]),
            }
        }
    }

    /// Lane `i`'s sums of the AOVs `kinds` (those [`LaneAovSums::add`] was given).
    #[inline]
    pub fn lane(&self, kinds: &[Aov], i: usize) -> AovAccumulator {
        let mut acc = AovAccumulator(self.0.map(|sums| sums.map(|channel| channel[i])));
        for (acc, &kind) in acc.0.iter_mut().zip(kinds) {
            if kind == Aov::Depth {
                *acc = [acc[0]; 3];
            }
        }
        acc
    }
}

/// `sums[c][i] += v[c][i]`, in `f64`, for every channel `c` and lane `i`.
#[inline(always)]
fn add_lanes(sums: &mut [[f64; LANES]], v: &[[f32; LANES]]) {
    for (sum, v) in sums.iter_mut().zip(v) {
        for i in 0..LANES {
            sum[i] += f64::from(v[i]);
        }
    }
}

/// What a band's render did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BandReport {
    /// Rays traced for the image.
    pub rays: u64,
    /// Samples whose value was NaN or infinite, dropped (counted as black).
    pub invalid: u64,
    /// The first pixel where one was met.
    pub first_invalid: Option<(u32, u32)>,
    /// Whether the cancellation flag stopped the band (its sums are then incomplete).
    pub cancelled: bool,
}

impl BandReport {
    /// Adds one sample's radiance to a pixel's sum; NaN and infinite values are counted, not added.
    #[inline]
    pub fn add(&mut self, acc: &mut [f64; 3], radiance: Radiance, x: u32, y: u32) {
        self.rays += u64::from(radiance.rays);
        let v = radiance.value;
        if v.is_finite() {
            acc[0] += f64::from(v.x);
            acc[1] += f64::from(v.y);
            acc[2] += f64::from(v.z);
        } else {
            self.invalid_at(x, y);
        }
    }

    /// An invalid sample was met at pixel `(x, y)`.
    #[inline]
    fn invalid_at(&mut self, x: u32, y: u32) {
        self.invalid += 1;
        self.first_invalid.get_or_insert((x, y));
    }
}

/// `base + acc`, component by component: a pixel's film sum after its new samples.
#[inline]
pub fn total(base: &[f64; 3], acc: &[f64; 3]) -> [f64; 3] {
    [base[0] + acc[0], base[1] + acc[1], base[2] + acc[2]]
}

/// A packet's pixel sums, lane by lane.
#[derive(Default)]
pub struct LaneSums {
    /// The sums, channel by channel.
    pub sum: [[f64; LANES]; 3],
    /// Rays traced, lane-wise ([`LaneSums::add_lanes`] counts here, to be added to the report once).
    rays: U32s,
}

impl LaneSums {
    /// Adds the first `lanes` lanes' radiance `value` (rays `rays`, lane-wise), the pixels from `(x0,
    /// y)`; NaN and infinite values are counted in `report`, not added.
    #[inline(always)]
    pub fn add_lanes(&mut self, value: Vec3s, rays: U32s, lanes: usize, report: &mut BandReport, x0: u32, y: u32) {
        let finite = value.x.is_finite() & value.y.is_finite() & value.z.is_finite();
        // The sums start at +0 and so never become −0: adding +0 leaves them as they are. The lanes past
        // `lanes` add the background to sums nobody reads.
        let v = Vec3s::select(finite, value, Vec3s::default());
        for (sum, v) in self.sum.iter_mut().zip(v.store()) {
            for i in 0..LANES {
                sum[i] += f64::from(v[i]);
            }
        }
        let used = first_lanes(lanes);
        self.rays += select_u32(used, rays, U32s::splat(0));
        let invalid = used & !finite;
        if invalid.any() {
            for (i, _) in to_bools(invalid).iter().enumerate().filter(|(_, invalid)| **invalid) {
                report.invalid_at(x0 + i as u32, y);
            }
        }
    }

    /// [`BandReport::add`] for the first `lanes` lanes of `radiance`, the pixels from `(x0, y)`.
    #[inline]
    pub fn add(&mut self, radiance: &[Radiance; LANES], lanes: usize, report: &mut BandReport, x0: u32, y: u32) {
        let mut all_finite = true;
        for (i, r) in radiance.iter().enumerate().take(lanes) {
            let finite = r.value.is_finite();
            all_finite &= finite;
            for c in 0..3 {
                // The sums start at +0 and so never become −0: adding +0 leaves them as they are.
                self.sum[c][i] += if finite { f64::from(r.value[c]) } else { 0.0 };
            }
            report.rays += u64::from(r.rays);
        }
        if !all_finite {
            for (i, r) in radiance.iter().enumerate().take(lanes) {
                if !r.value.is_finite() {
                    report.invalid_at(x0 + i as u32, y);
                }
            }
        }
    }

    /// Lane `i`'s sum.
    #[inline]
    pub fn lane(&self, i: usize) -> [f64; 3] {
        [self.sum[0][i], self.sum[1][i], self.sum[2][i]]
    }

    /// The rays counted lane-wise, into `report`.
    #[inline]
    pub fn count_rays(&self, report: &mut BandReport) {
        report.rays += self.rays.to_array().iter().map(|&r| u64::from(r)).sum::<u64>();
    }
}

/// Where a camera sample starts: its random numbers and its camera ray; and its pixel's key and sample
/// index, which seed the AOVs' own random numbers.
#[derive(Clone, Debug)]
pub struct CameraSample {
    /// The sample's random numbers, past the pixel position.
    pub stream: SampleStream,
    /// The camera ray through the sample's position in the pixel.
    pub ray: Ray,
    /// The pixel's key ([`pixel_key`]).
    pub key: u64,
    /// The sample's index in the pixel.
    pub index: u32,
}

/// The [`LANES`] pixels of a packet of camera rays: their keys, and what their Sobol streams' pixel
/// positions share from sample to sample ([`Context::packet_pixels`]).
#[derive(Clone, Copy, Debug)]
pub struct PacketPixels {
    /// The pixels' keys ([`pixel_key`]).
    pub keys: [u64; LANES],
    sobol: Option<SobolPixels>,
}

/// What every integrator reads of a render: the scene, the settings, and the pixel strata of its sample
/// count; it places each camera sample.
#[derive(Clone, Debug)]
pub struct Context<'a> {
    /// The scene rendered.
    pub scene: &'a Scene,
    /// How.
    pub settings: &'a RenderSettings,
    strata: PixelStrata,
}

impl<'a> Context<'a> {
    /// The context of rendering `scene` with `settings`.
    pub fn new(scene: &'a Scene, settings: &'a RenderSettings) -> Self {
        Context { scene, settings, strata: PixelStrata::new(settings.spp) }
    }

    /// The camera.
    #[inline]
    fn camera(&self) -> &Camera {
        &self.scene.camera
    }

    /// The key of pixel `(x, y)`: every random number of its samples derives from it.
    #[inline]
    pub fn key(&self, x: u32, y: u32) -> u64 {
        pixel_key(self.settings.seed, u64::from(y) * u64::from(self.settings.width) + u64::from(x))
    }

    /// The random numbers of sample `s` of the pixel whose key is `key`, and its position relative to
    /// the pixel's corner (placed by the pixel filter, which may reach beyond the pixel).
    #[inline]
    pub fn pixel_sample(&self, key: u64, s: u32) -> (SampleStream, Vec2) {
        let (stream, u) = self.unfiltered_sample(key, s);
        (stream, self.settings.filter.offset(u))
    }

    /// [`Context::pixel_sample`] before the pixel filter: the position's two numbers in [0, 1)².
    #[inline]
    fn unfiltered_sample(&self, key: u64, s: u32) -> (SampleStream, Vec2) {
        match self.settings.sampler {
            SamplerKind::Sobol => {
                let mut stream = SampleStream::sobol(key, s);
                let offset = stream.next_2d();
                (stream, offset)
            }
            SamplerKind::Stratified => {
                let mut stream = SampleStream::for_pixel(key, s);
                let offset = self.strata.position(s, (key >> 40) as u32, stream.next_2d());
                (stream, offset)
            }
            SamplerKind::Independent => {
                let mut stream = SampleStream::for_pixel(key, s);
                let offset = stream.next_2d();
                (stream, offset)
            }
        }
    }

    /// Sample `s` of pixel `(x, y)`, whose key is `key`.
    #[inline]
    pub fn camera_sample(&self, key: u64, x: u32, y: u32, s: u32) -> CameraSample {
        let (stream, offset) = self.pixel_sample(key, s);
        let ray = self.camera().generate_ray(Vec2::new(x as f32, y as f32) + offset);
        CameraSample { stream, ray, key, index: s }
    }

    /// The [`LANES`] pixels whose keys are `keys`, for [`Context::camera_rays`].
    #[inline]
    pub fn packet_pixels(&self, keys: [u64; LANES]) -> PacketPixels {
        let sobol = (self.settings.sampler == SamplerKind::Sobol).then(|| SobolPixels::new(&keys));
        PacketPixels { keys, sobol }
    }

    /// The camera rays of sample `s` of the [`LANES`] pixels `pixels` from `(x0, y)` (some may lie past
    /// the row's end): those of [`Context::camera_sample`], lane-wise where the sampler allows.
    #[inline]
    pub fn camera_rays(&self, pixels: &PacketPixels, s: u32, x0: u32, y: u32) -> Rays {
        let keys = &pixels.keys;
        let offsets = match self.settings.sampler {
            SamplerKind::Stratified => self.strata.positions(s, keys),
            SamplerKind::Independent => {
                let u: [Vec2; LANES] = std::array::from_fn(|i| first_2d(keys[i], s));
                Some([u.map(|u| u.x), u.map(|u| u.y)])
            }
            SamplerKind::Sobol => pixels.sobol.and_then(|sobol| sobol.first_2d(s)),
        };
        let [mut ux, mut uy] = offsets.unwrap_or_else(|| {
            let offsets: [Vec2; LANES] = std::array::from_fn(|i| self.unfiltered_sample(keys[i], s).1);
            [offsets.map(|o| o.x), offsets.map(|o| o.y)]
        });
        if self.settings.filter != PixelFilter::Box {
            for i in 0..LANES {
                let o = self.settings.filter.offset(Vec2::new(ux[i], uy[i]));
                (ux[i], uy[i]) = (o.x, o.y);
            }
        }
        let x: Lanes = std::array::from_fn(|i| (x0 + i as u32) as f32 + ux[i]);
        let y: Lanes = std::array::from_fn(|i| y as f32 + uy[i]);
        self.camera().generate_rays(F32s::new(x), F32s::new(y))
    }
}
