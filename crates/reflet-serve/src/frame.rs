//! Images sent to the page: binary WebSocket messages of linear radiance, so that the page applies
//! exposure and the display curve itself (instantly, without rendering again).
//!
//! A message is a 32-byte header of little-endian `u32`s — the magic `RFL1`, the view, the session
//! version the image belongs to (low 32 bits), width, height, samples per pixel in the image, samples
//! asked for, flags (bit 0: the render is complete) — then width × height × 3 `f32` (little-endian),
//! row by row from the top, red, green, blue.

use axum::body::Bytes;
use reflet::Film;
use reflet::film::Display;

/// The header's first four bytes.
pub const MAGIC: &[u8; 4] = b"RFL1";
/// The header's length.
pub const HEADER: usize = 32;

/// Which image a frame is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// The scene being edited.
    Main = 0,
    /// The scene with the pinned material (compare mode).
    Pinned = 1,
    /// The BRDF panel's lit sphere of the selected material.
    Sphere = 2,
    /// The lit sphere of the pinned material.
    PinnedSphere = 3,
}

/// An image ready to send.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Which image.
    pub view: View,
    /// The session version it belongs to.
    pub version: u64,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Samples per pixel in it.
    pub spp: u32,
    /// The encoded message.
    pub message: Bytes,
}

impl Frame {
    /// The film's image as a message, of a render asked to take `total` samples per pixel.
    pub fn of(film: &Film, view: View, version: u64, total: u32) -> Frame {
        let (width, height, spp) = (film.width(), film.height(), film.samples_per_pixel());
        let done = spp >= total;
        let pixels = film.linear_pixels();
        let mut message = Vec::with_capacity(HEADER + pixels.len() * 12);
        message.extend_from_slice(MAGIC);
        for v in [view as u32, version as u32, width, height, spp, total, u32::from(done)] {
            message.extend_from_slice(&v.to_le_bytes());
        }
        for p in &pixels {
            for c in [p.x, p.y, p.z] {
                message.extend_from_slice(&c.to_le_bytes());
            }
        }
        Frame { view, version, width, height, spp, message: message.into() }
    }

    /// The linear pixels, multiplied by `scale` (the exposure).
    pub fn pixels(&self, scale: f32) -> Vec<f32> {
        self.message[HEADER..].chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]) * scale).collect()
    }

    /// The image as a PNG: exposure `scale`, then the library's development for `display`.
    pub fn png(&self, scale: f32, display: Display) -> Result<Vec<u8>, String> {
        let sums =
            self.pixels(scale).chunks_exact(3).map(|c| [f64::from(c[0]), f64::from(c[1]), f64::from(c[2])]).collect();
        let rgb = Film::from_sums(self.width, self.height, sums, 1).to_rgb8(display);
        let mut out = std::io::Cursor::new(Vec::new());
        image::RgbImage::from_raw(self.width, self.height, rgb)
            .ok_or("the image's size does not match its pixels")?
            .write_to(&mut out, image::ImageFormat::Png)
            .map_err(|e| e.to_string())?;
        Ok(out.into_inner())
    }

    /// The image as an OpenEXR file of linear 32-bit floats, exposure `scale` applied.
    pub fn exr(&self, scale: f32) -> Result<Vec<u8>, String> {
        let mut out = std::io::Cursor::new(Vec::new());
        image::Rgb32FImage::from_raw(self.width, self.height, self.pixels(scale))
            .ok_or("the image's size does not match its pixels")?
            .write_to(&mut out, image::ImageFormat::OpenExr)
            .map_err(|e| e.to_string())?;
        Ok(out.into_inner())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_hold_the_films_means() {
        let mut film = Film::new(2, 1);
        film.add_pass(&[[2.0, 4.0, 6.0], [0.5, 0.0, 1.0]], 2);
        let f = Frame::of(&film, View::Pinned, 7, 2);
        assert_eq!(&f.message[..4], MAGIC);
        let word = |i: usize| u32::from_le_bytes(f.message[i..i + 4].try_into().unwrap());
        assert_eq!([word(4), word(8), word(12), word(16), word(20), word(24), word(28)], [1, 7, 2, 1, 2, 2, 1]);
        assert_eq!(f.pixels(1.0), [1.0, 2.0, 3.0, 0.25, 0.0, 0.5]);
        assert_eq!(f.pixels(2.0)[1], 4.0);
        // PNG and EXR decode to the same values.
        let png = image::load_from_memory(&f.png(1.0, Display::Linear).unwrap()).unwrap().to_rgb8();
        assert_eq!(png.as_raw(), &film.to_rgb8(Display::Linear));
        let exr = image::load_from_memory(&f.exr(1.0).unwrap()).unwrap().to_rgb32f();
        assert_eq!(exr.as_raw(), &f.pixels(1.0));
    }
}
