//! The film: per-pixel sums of radiance samples, developed into images and written atomically.
//!
//! Samples are accumulated in `f64` so that long renders do not lose precision; the box filter keeps
//! each sample in its own pixel, so a pixel's value is the mean of its samples.

use crate::accel::HugeVec;
use crate::color::{Rgb, srgb_encode};
use rayon::prelude::*;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// How linear radiance becomes an 8-bit value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Display {
    /// The sRGB transfer curve (IEC 61966-2-1), then 8 bits.
    Srgb,
    /// The linear value clamped to [0, 1], times 255, rounded: what the seed's figures did.
    Linear,
}

/// One auxiliary output (AOV), an image taken beside the rendered one (see [`crate::integrator::aov`]).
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

/// Accumulated samples of a `width × height` image: the per-pixel sums of samples
/// `first_sample .. first_sample + samples_per_pixel` of every pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    width: u32,
    height: u32,
    sums: HugeVec<[f64; 3]>,
    first_sample: u32,
    samples: u32,
}

/// Why two films cannot be added.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct AddError(String);

impl Film {
    /// An empty film.
    pub fn new(width: u32, height: u32) -> Self {
        Film { width, height, sums: HugeVec::zeroed(width as usize * height as usize), first_sample: 0, samples: 0 }
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }
    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }
    /// Samples per pixel accumulated so far.
    pub fn samples_per_pixel(&self) -> u32 {
        self.samples
    }

    /// The sample indices the film holds, the same for every pixel: `0..samples_per_pixel()` for a
    /// render from the start, a later range for the film of a later range of passes
    /// ([`crate::render::render_passes`]).
    pub fn samples(&self) -> std::ops::Range<u32> {
        self.first_sample..self.first_sample + self.samples
    }

    /// An empty film starts at sample `first` (a film of a later range of passes).
    pub(crate) fn start_at(&mut self, first: u32) {
        assert_eq!(self.samples, 0, "only an empty film can start elsewhere");
        self.first_sample = first;
    }

    /// Adds `other`, the film of the samples that follow this film's (`other.samples().start ==
    /// self.samples().end`): its sums to these, pixel by pixel.
    ///
    /// A render adds each pass to its film this way, so the films of single passes added one by one in
    /// pass order make the render's film bit for bit. The film of several passes holds their sum, which
    /// added to another film rounds otherwise than adding them one by one: within an `f64` rounding per
    /// pixel of the render, not bit for bit (see [`crate::render::render_passes`]).
    pub fn add(&mut self, other: &Film) -> Result<(), AddError> {
        if (other.width, other.height) != (self.width, self.height) {
            return Err(AddError(format!(
                "a {}×{} film cannot be added to a {}×{} one",
                other.width, other.height, self.width, self.height
            )));
        }
        if self.samples > 0 && other.samples().start != self.samples().end {
            return Err(AddError(format!(
                "the film of samples {:?} does not follow the film of samples {:?}: add films in sample order",
                other.samples(),
                self.samples()
            )));
        }
        if self.samples == 0 {
            self.first_sample = other.first_sample;
        }
        self.add_pass(&other.sums, other.samples);
        Ok(())
    }

    /// A film holding `samples` samples per pixel whose per-pixel sums (row-major) are `sums`, as a
    /// checkpoint stores them.
    pub fn from_sums(width: u32, height: u32, sums: Vec<[f64; 3]>, samples: u32) -> Self {
        assert_eq!(sums.len(), width as usize * height as usize, "sums and film sizes differ");
        Film { width, height, sums: HugeVec::new(sums), first_sample: 0, samples }
    }

    /// The per-pixel sums of samples, row-major.
    pub fn sums(&self) -> &[[f64; 3]] {
        &self.sums
    }

    /// Adds a pass of `spp` samples per pixel, given as per-pixel sums (row-major).
    pub fn add_pass(&mut self, sums: &[[f64; 3]], spp: u32) {
        assert_eq!(sums.len(), self.sums.len(), "pass and film sizes differ");
        for (acc, s) in self.sums.iter_mut().zip(sums) {
            acc[0] += s[0];
            acc[1] += s[1];
            acc[2] += s[2];
        }
        self.samples += spp;
    }

    /// Takes `totals` as the film's sums after a pass of `spp` samples per pixel, each already added to
    /// the film's sum (`sums()[i] + pass[i]`, as [`Film::add_pass`] adds them), and gives back the old sums
    /// in `totals` for the next pass to fill: the renderer adds each pass where it computes it, in
    /// parallel, and the film changes only once the pass is whole.
    pub fn swap_in_totals(&mut self, totals: &mut HugeVec<[f64; 3]>, spp: u32) {
        assert_eq!(totals.len(), self.sums.len(), "pass and film sizes differ");
        std::mem::swap(&mut self.sums, totals);
        self.samples += spp;
    }

    /// The mean radiance of pixel `(x, y)`.
    pub fn pixel(&self, x: u32, y: u32) -> Rgb {
        self.mean(&self.sums[(y * self.width + x) as usize])
    }

    /// The mean radiance of a pixel whose sum is `s`.
    #[inline]
    fn mean(&self, s: &[f64; 3]) -> Rgb {
        let n = f64::from(self.samples.max(1));
        Rgb::new((s[0] / n) as f32, (s[1] / n) as f32, (s[2] / n) as f32)
    }

    /// The developed linear image, row-major.
    pub fn linear_pixels(&self) -> Vec<Rgb> {
        self.sums.iter().map(|s| self.mean(s)).collect()
    }

    /// The developed linear image written into `out`, row-major, three `f32` per pixel (the values an
    /// EXR of the film holds): for a caller that owns the buffer, such as a numpy array.
    pub fn develop_linear(&self, out: &mut [f32]) {
        assert_eq!(out.len(), 3 * self.sums.len(), "buffer and film sizes differ");
        for (o, s) in out.chunks_exact_mut(3).zip(self.sums.iter()) {
            o.copy_from_slice(&self.mean(s).to_array());
        }
    }

    /// The 8-bit RGB bytes of the image for `display`.
    pub fn to_rgb8(&self, display: Display) -> Vec<u8> {
        let mut bytes = Vec::with_capacity(self.sums.len() * 3);
        for s in self.sums.iter() {
            let c = self.mean(s);
            bytes.extend_from_slice(&[encode_byte(c.x, display), encode_byte(c.y, display), encode_byte(c.z, display)]);
        }
        bytes
    }

    /// Writes the image to `path`: PNG (8-bit, `display`) or OpenEXR (linear 32-bit float) by extension,
    /// atomically (see [`write_atomically`]), so that a failure never leaves a half-written image.
    pub fn write(&self, path: &Path, display: Display) -> Result<(), WriteError> {
        match ImageFormat::from_path(path)? {
            ImageFormat::Png => encode_atomically(path, |out| {
                image::write_buffer_with_format(
                    out,
                    &self.to_rgb8(display),
                    self.width,
                    self.height,
                    image::ColorType::Rgb8,
                    image::ImageFormat::Png,
                )
            }),
            ImageFormat::Exr => encode_exr(path, self.width, self.height, |i| {
                let m = self.mean(&self.sums[i]);
                (m.x, m.y, m.z)
            }),
        }
    }
}

/// One linear value as the 8-bit value a PNG of `display` stores.
#[inline]
fn encode_byte(v: f32, display: Display) -> u8 {
    unit_to_byte(match display {
        Display::Srgb => srgb_encode(v),
        Display::Linear => v.clamp(0.0, 1.0),
    })
}

/// Writes `width × height` linear RGB pixels (row-major, three `f32` each) to `path`, atomically: PNG
/// (8-bit, encoded for `display`) or OpenEXR (linear 32-bit float) by extension, the bytes a film of
/// these values gives ([`Film::write`]).
pub fn write_pixels(path: &Path, width: u32, height: u32, rgb: &[f32], display: Display) -> Result<(), WriteError> {
    assert_eq!(rgb.len(), 3 * width as usize * height as usize, "pixels and size differ");
    match ImageFormat::from_path(path)? {
        ImageFormat::Exr => write_exr(path, width, height, rgb),
        ImageFormat::Png => {
            let bytes: Vec<u8> = rgb.iter().map(|&v| encode_byte(v, display)).collect();
            let mut encode_error = None;
            let result = write_atomically(path, |out| {
                image::write_buffer_with_format(
                    out,
                    &bytes,
                    width,
                    height,
                    image::ColorType::Rgb8,
                    image::ImageFormat::Png,
                )
                .map_err(|e| {
                    encode_error = Some(e.to_string());
                    io::Error::other("encoding failed")
                })
            });
            match (result, encode_error) {
                (Ok(()), _) => Ok(()),
                (Err(_), Some(message)) => Err(WriteError::Encode { path: path.to_owned(), message }),
                (Err(source), None) => Err(WriteError::Io { path: path.to_owned(), source }),
            }
        }
    }
}

/// The auxiliary images of a render ([`Aov`]): per-pixel sums of each one's samples, taken with the
/// image's own camera rays and passes, so each pixel's value is the mean over the same samples.
#[derive(Clone, Debug, PartialEq)]
pub struct AovFilm {
    width: u32,
    height: u32,
    aovs: Vec<Aov>,
    /// Pixel-major: pixel i's sums of AOV j at `i * aovs.len() + j` (on huge pages, as the film's).
    sums: HugeVec<[f64; 3]>,
    samples: u32,
}

impl AovFilm {
    /// An empty film of the AOVs `aovs` (in that order, each once).
    pub fn new(width: u32, height: u32, aovs: &[Aov]) -> Self {
        let mut unique: Vec<Aov> = Vec::new();
        for a in aovs {
            if !unique.contains(a) {
                unique.push(*a);
            }
        }
        let n = width as usize * height as usize * unique.len();
        AovFilm { width, height, aovs: unique, sums: HugeVec::zeroed(n), samples: 0 }
    }

    /// The AOVs held, in order.
    pub fn aovs(&self) -> &[Aov] {
        &self.aovs
    }

    /// Samples per pixel accumulated so far.
    pub fn samples_per_pixel(&self) -> u32 {
        self.samples
    }

    /// Adds a pass of `spp` samples per pixel, given as sums laid out as the film's (pixel-major).
    pub fn add_pass(&mut self, sums: &[[f64; 3]], spp: u32) {
        assert_eq!(sums.len(), self.sums.len(), "pass and film sizes differ");
        // In parallel: the sums of three AOVs of a large image are tens of megabytes per pass.
        self.sums.par_chunks_mut(1 << 14).zip(sums.par_chunks(1 << 14)).for_each(|(acc, sums)| {
            for (acc, s) in acc.iter_mut().zip(sums) {
                acc[0] += s[0];
                acc[1] += s[1];
                acc[2] += s[2];
            }
        });
        self.samples += spp;
    }

    /// The sums, pixel-major (pixel i's sums of AOV j at `i * aovs().len() + j`).
    pub fn sums(&self) -> &[[f64; 3]] {
        &self.sums
    }

    /// Takes `totals` as the film's sums after a pass of `spp` samples per pixel, each already added to
    /// the film's sum (as [`AovFilm::add_pass`] adds them), and gives back the old sums in `totals` for the
    /// next pass to fill ([`Film::swap_in_totals`]).
    pub fn swap_in_totals(&mut self, totals: &mut HugeVec<[f64; 3]>, spp: u32) {
        assert_eq!(totals.len(), self.sums.len(), "pass and film sizes differ");
        std::mem::swap(&mut self.sums, totals);
        self.samples += spp;
    }

    /// The mean of `aov` per pixel, row-major, three channels each (`None` if the film does not hold it).
    pub fn pixels(&self, aov: Aov) -> Option<Vec<[f32; 3]>> {
        let j = self.aovs.iter().position(|&a| a == aov)?;
        let k = self.aovs.len();
        let n = f64::from(self.samples.max(1));
        Some(
            self.sums
                .iter()
                .skip(j)
                .step_by(k)
                .map(|s| [(s[0] / n) as f32, (s[1] / n) as f32, (s[2] / n) as f32])
                .collect(),
        )
    }

    /// Writes `aov` to `path` as a linear float OpenEXR file, atomically: the values of
    /// [`AovFilm::pixels`], encoded straight from the sums (no copy of the image).
    pub fn write(&self, aov: Aov, path: &Path) -> Result<(), WriteError> {
        let j = self.aovs.iter().position(|&a| a == aov).expect("the film holds this AOV");
        let k = self.aovs.len();
        let n = f64::from(self.samples.max(1));
        encode_exr(path, self.width, self.height, |i| {
            let s = &self.sums[i * k + j];
            ((s[0] / n) as f32, (s[1] / n) as f32, (s[2] / n) as f32)
        })
    }
}

/// The file an AOV of the image `output` is written to: beside it, `NAME.AOV.exr` (`out.png` →
/// `out.albedo.exr`, `out.normal.exr`, `out.depth.exr`); the name is kept as the system gives it,
/// UTF-8 or not.
pub fn aov_path(output: &Path, aov: Aov) -> PathBuf {
    let mut name = output.file_stem().map_or_else(|| "render".into(), std::ffi::OsStr::to_os_string);
    name.push(format!(".{}.exr", aov.name()));
    output.with_file_name(name)
}

/// Writes `width × height` linear RGB pixels (row-major, three `f32` each) to `path` as a 32-bit float
/// OpenEXR file, atomically (see [`write_atomically`]): the image itself, AOVs, procedural skies.
pub fn write_exr(path: &Path, width: u32, height: u32, rgb: &[f32]) -> Result<(), WriteError> {
    assert_eq!(rgb.len(), 3 * width as usize * height as usize, "pixels and size differ");
    encode_exr(path, width, height, |i| (rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2]))
}

/// Writes the `width × height` pixels `rgb(i)` (row-major index `i`) to `path` as a 32-bit float RGB
/// OpenEXR file, atomically: every EXR file reflet writes (images, AOVs, skies), the same bytes for the
/// same values. Uncompressed scan lines, written straight from the values: run-length coding of rendered
/// floats (noise in every mantissa) saved from nothing to four fifths of a file, and it and the image
/// crate's copies of the image were a visible share of a quick render with AOVs (docs/benchmarks.md,
/// "AOVs"); any OpenEXR reader opens an uncompressed file.
fn encode_exr(
    path: &Path,
    width: u32,
    height: u32,
    rgb: impl Fn(usize) -> (f32, f32, f32) + Sync,
) -> Result<(), WriteError> {
    use exr::prelude::{Encoding, Image, Layer, LayerAttributes, SpecificChannels, WritableImage};
    let (width, height) = (width as usize, height as usize);
    let channels = SpecificChannels::rgb(|p: exr::math::Vec2<usize>| rgb(p.y() * width + p.x()));
    let layer = Layer::new((width, height), LayerAttributes::default(), Encoding::UNCOMPRESSED, channels);
    encode_atomically(path, |out| Image::from_layer(layer).write().non_parallel().to_buffered(out))
}

pub use crate::io::write_atomically;

/// Encodes an image into `path` atomically with `encode`, which writes into the writer it is given.
/// An encoder reports a failing writer as its own error ("Format error decoding OpenExr" for a full
/// disk), so the writer keeps the first I/O error, and that is the error reported.
fn encode_atomically<E: std::fmt::Display>(
    path: &Path,
    encode: impl FnOnce(&mut Recording<'_>) -> Result<(), E>,
) -> Result<(), WriteError> {
    let mut encode_error = None;
    let result = write_atomically(path, |out| {
        let mut recording = Recording { inner: out, error: None };
        match encode(&mut recording) {
            Ok(()) => Ok(()),
            Err(e) => Err(recording.error.take().unwrap_or_else(|| {
                encode_error = Some(e.to_string());
                io::Error::other("encoding failed")
            })),
        }
    });
    match (result, encode_error) {
        (Ok(()), _) => Ok(()),
        (Err(_), Some(message)) => Err(WriteError::Encode { path: path.to_owned(), message }),
        (Err(source), None) => Err(WriteError::Io { path: path.to_owned(), source }),
    }
}

/// A writer that keeps the first error of the writer under it.
struct Recording<'a> {
    inner: &'a mut BufWriter<File>,
    error: Option<io::Error>,
}

impl Recording<'_> {
    fn keep<T>(&mut self, r: io::Result<T>) -> io::Result<T> {
        if let Err(e) = &r
            && self.error.is_none()
        {
            self.error = Some(io::Error::new(e.kind(), e.to_string()));
        }
        r
    }
}

impl Write for Recording<'_> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let r = self.inner.write(buf);
        self.keep(r)
    }
    fn flush(&mut self) -> io::Result<()> {
        let r = self.inner.flush();
        self.keep(r)
    }
}

impl io::Seek for Recording<'_> {
    fn seek(&mut self, pos: io::SeekFrom) -> io::Result<u64> {
        let r = self.inner.seek(pos);
        self.keep(r)
    }
}

/// The image formats reflet writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    /// 8-bit PNG.
    Png,
    /// 32-bit float OpenEXR.
    Exr,
}

impl ImageFormat {
    /// The format named by the path's extension.
    pub fn from_path(path: &Path) -> Result<Self, WriteError> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("png") => Ok(ImageFormat::Png),
            Some("exr") => Ok(ImageFormat::Exr),
            _ => Err(WriteError::UnknownFormat { path: path.to_owned() }),
        }
    }
}

/// Why an image could not be written.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// The extension names no format reflet writes.
    #[error("{}: unknown image format; use a file name ending in .png (8-bit sRGB or linear) or .exr (linear float)", path.display())]
    UnknownFormat {
        /// The output path.
        path: PathBuf,
    },
    /// The encoder failed.
    #[error("{}: could not encode the image: {message}", path.display())]
    Encode {
        /// The output path.
        path: PathBuf,
        /// The encoder's message.
        message: String,
    },
    /// The file system refused.
    #[error("{}: could not write the image: {source}", path.display())]
    Io {
        /// The output path.
        path: PathBuf,
        /// The cause.
        source: io::Error,
    },
}

/// `round(v · 255) as u8` for `v` in [0, 1] (NaN gives 0): rounding half away from zero, as `f32::round`
/// does, from `trunc` and a comparison (exact here), which compile to instructions where `round` is a
/// call into libm, a visible share of writing a PNG.
#[inline]
fn unit_to_byte(v: f32) -> u8 {
    let x = v * 255.0;
    let t = x.trunc();
    (if x - t >= 0.5 { t + 1.0 } else { t }) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bytes_round_as_f32_round_does() {
        let mut s = crate::sampling::SampleStream::new(1, 2, 3);
        let halves = (0..=255).map(|i| (i as f32 + 0.5) / 255.0);
        let specials = [0.0, 1.0, 0.5, 0.499_999_97, f32::NAN, 1.0 - f32::EPSILON];
        for v in specials.into_iter().chain(halves).chain((0..100_000).map(|_| s.next_1d())) {
            assert_eq!(unit_to_byte(v), (v * 255.0).round() as u8, "{v}");
        }
    }

    #[test]
    fn mean_of_passes() {
        let mut film = Film::new(2, 1);
        film.add_pass(&[[1.0, 2.0, 3.0], [0.0; 3]], 1);
        film.add_pass(&[[3.0, 2.0, 1.0], [4.0; 3]], 3);
        assert_eq!(film.samples_per_pixel(), 4);
        assert_eq!(film.pixel(0, 0), Rgb::new(1.0, 1.0, 1.0));
        assert_eq!(film.pixel(1, 0), Rgb::splat(1.0));
    }

    /// Pixels developed into a caller's buffer and written by [`write_pixels`] are the film's own: the
    /// same values, the same PNG and EXR bytes as [`Film::write`].
    #[test]
    fn pixels_written_from_a_buffer_are_the_films_bytes() {
        let dir = std::env::temp_dir().join(format!("reflet-pixels-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut film = Film::new(4, 3);
        let sums: Vec<[f64; 3]> = (0..12).map(|i| [i as f64 * 0.37, 0.1 + i as f64, 2.0 - i as f64 * 0.3]).collect();
        film.add_pass(&sums, 3);
        let mut rgb = vec![0.0f32; 36];
        film.develop_linear(&mut rgb);
        assert_eq!(rgb, film.linear_pixels().iter().flat_map(|c| c.to_array()).collect::<Vec<_>>());
        for (name, display) in [("a.png", Display::Srgb), ("b.png", Display::Linear), ("c.exr", Display::Srgb)] {
            film.write(&dir.join(name), display).unwrap();
            write_pixels(&dir.join(format!("copy-{name}")), 4, 3, &rgb, display).unwrap();
            assert_eq!(
                std::fs::read(dir.join(name)).unwrap(),
                std::fs::read(dir.join(format!("copy-{name}"))).unwrap()
            );
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn display_transfer() {
        let mut film = Film::new(1, 1);
        film.add_pass(&[[0.5, 2.0, -1.0]], 1);
        assert_eq!(film.to_rgb8(Display::Linear), vec![128, 255, 0]);
        assert_eq!(film.to_rgb8(Display::Srgb), vec![188, 255, 0]);
    }

    #[test]
    fn writes_png_and_exr_atomically_and_refuses_unknown_extensions() {
        let dir = std::env::temp_dir().join(format!("reflet-film-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut film = Film::new(3, 2);
        film.add_pass(&[[0.25, 0.5, 0.75]; 6], 1);
        film.write(&dir.join("a.png"), Display::Linear).unwrap();
        film.write(&dir.join("a.exr"), Display::Srgb).unwrap();
        let png = image::open(dir.join("a.png")).unwrap().to_rgb8();
        assert_eq!(png.get_pixel(2, 1).0, [64, 128, 191]);
        let exr = image::open(dir.join("a.exr")).unwrap().to_rgb32f();
        assert_eq!(exr.get_pixel(1, 1).0, [0.25, 0.5, 0.75]);
        assert!(matches!(film.write(&dir.join("a.jpg"), Display::Srgb), Err(WriteError::UnknownFormat { .. })));
        assert!(film.write(&dir.join("missing-dir/a.png"), Display::Srgb).is_err());
        let leftovers: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
            .collect();
        assert!(leftovers.is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
