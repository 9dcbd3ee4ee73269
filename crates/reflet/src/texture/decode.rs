//! Image files to linear texels: decoding (PNG, JPEG, OpenEXR, Radiance HDR, through the `image`
//! crate) and the transfer curve.
//!
//! Integer images (8 or 16 bits a channel) are read as value / (2ⁿ − 1); float images (EXR, HDR) as
//! they are. An `Encoding::Srgb` image is then decoded channel by channel with the sRGB transfer
//! function of IEC 61966-2-1 ([`crate::color::srgb_decode`]); alpha is never decoded. Which encoding a
//! texture has by default is the scene builder's choice: sRGB for colours read from integer images,
//! linear for numbers, normal maps and float images.

use super::Image;
use crate::color::{Rgb, luminance, srgb_decode};
use crate::resources::MemoryBudget;

/// How an image's values relate to linear light.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Encoding {
    /// Stored through the sRGB transfer curve (photographs, painted colour maps).
    Srgb,
    /// Stored as linear values (data: roughness, metallic, normal maps; float images).
    Linear,
}

/// Which value of a texel a number texture reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Channel {
    /// Red.
    R,
    /// Green (glTF's roughness).
    G,
    /// Blue (glTF's metallic).
    B,
    /// Alpha (1 where the image has none).
    A,
    /// The Rec.709 luminance of the (decoded) red, green and blue; the grey value of a grey image.
    Luminance,
}

/// A decoded image file, before its values are chosen and converted.
#[derive(Clone, Debug)]
pub struct Decoded {
    image: image::DynamicImage,
}

impl Decoded {
    /// Decodes an image file's bytes, its format guessed from their first bytes, without a memory
    /// budget (the `image` crate's default limit of 512 MiB allocated while decoding applies).
    pub fn from_bytes(bytes: &[u8]) -> Result<Decoded, String> {
        Self::from_bytes_within(bytes, &MemoryBudget::unlimited())
    }

    /// Decodes an image file's bytes, its format guessed from their first bytes, after reserving the
    /// decoded texels in `budget` from the dimensions in the file's header: a small file announcing
    /// a huge image (a decompression bomb) is refused before anything is decoded.
    pub fn from_bytes_within(bytes: &[u8], budget: &MemoryBudget) -> Result<Decoded, String> {
        Ok(Decoded { image: decode_within(bytes, budget, 0)? })
    }
    /// Width and height in texels.
    pub fn size(&self) -> (u32, u32) {
        (self.image.width(), self.image.height())
    }

    /// Whether the file stores floats (linear by nature), not integers.
    pub fn is_float(&self) -> bool {
        matches!(self.image.color(), image::ColorType::Rgb32F | image::ColorType::Rgba32F)
    }

    /// Whether the image has colour channels, not only grey (and alpha).
    pub fn has_colour(&self) -> bool {
        self.image.color().has_color()
    }

    /// The red, green and blue of every texel, linear.
    pub fn rgb(&self, encoding: Encoding) -> Image<Rgb> {
        let (w, h) = self.size();
        let mut texels = Vec::with_capacity(w as usize * h as usize);
        self.for_each_texel(encoding, |c, _| texels.push(c));
        Image::new(w, h, texels).expect("a decoded image has texels")
    }

    /// One value of every texel, linear.
    pub fn channel(&self, channel: Channel, encoding: Encoding) -> Image<f32> {
        let (w, h) = self.size();
        let mut texels = Vec::with_capacity(w as usize * h as usize);
        self.for_each_texel(encoding, |c, alpha| {
            texels.push(match channel {
                Channel::R => c.x,
                Channel::G => c.y,
                Channel::B => c.z,
                Channel::A => alpha,
                Channel::Luminance => luminance(c),
            })
        });
        Image::new(w, h, texels).expect("a decoded image has texels")
    }

    /// Calls `f` with the decoded colour and the alpha of every texel, row by row from the top. 8-bit
    /// images go through a table of their 256 values (no float copy of the image is made); others through
    /// `image`'s conversion to floats.
    fn for_each_texel(&self, encoding: Encoding, mut f: impl FnMut(Rgb, f32)) {
        use image::DynamicImage as D;
        let table: [f32; 256] = std::array::from_fn(|b| {
            let x = b as f32 / 255.0;
            if encoding == Encoding::Srgb { srgb_decode(x) } else { x }
        });
        let unit = |b: u8| f32::from(b) / 255.0;
        match &self.image {
            D::ImageLuma8(img) => img.pixels().for_each(|p| f(Rgb::splat(table[p[0] as usize]), 1.0)),
            D::ImageLumaA8(img) => img.pixels().for_each(|p| f(Rgb::splat(table[p[0] as usize]), unit(p[1]))),
            D::ImageRgb8(img) => img.pixels().for_each(|p| f(Rgb::from(p.0.map(|b| table[b as usize])), 1.0)),
            D::ImageRgba8(img) => img.pixels().for_each(|p| {
                let [r, g, b, a] = p.0;
                f(Rgb::new(table[r as usize], table[g as usize], table[b as usize]), unit(a))
            }),
            other => other.to_rgba32f().pixels().for_each(|p| f(decode_rgb(p.0, encoding), p.0[3])),
        }
    }
}

/// Decodes an image file's bytes (PNG, JPEG, OpenEXR, Radiance HDR, guessed from their first bytes),
/// reserving in `budget`, before decoding, the decoded image's bytes plus `then_per_texel` bytes per
/// texel for what the caller makes of it. The `image` crate is given the budget's remainder as its
/// allocation limit (its default of 512 MiB without a budget).
pub fn decode_within(bytes: &[u8], budget: &MemoryBudget, then_per_texel: u64) -> Result<image::DynamicImage, String> {
    let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| format!("cannot read it: {e}"))?;
    if reader.format().is_none() {
        return Err("it is not an image reflet reads (PNG, JPEG, OpenEXR or Radiance HDR)".into());
    }
    let mut limits = image::Limits::default();
    if let Some((limit, _)) = budget.limit() {
        limits.max_alloc = Some(limit.saturating_sub(budget.used()));
    }
    reader.limits(limits);
    let decoder = reader.into_decoder().map_err(|e| format!("cannot decode it: {e}"))?;
    let (w, h) = image::ImageDecoder::dimensions(&decoder);
    if w == 0 || h == 0 {
        return Err(format!("it has no pixels ({w} × {h})"));
    }
    let texels = u64::from(w) * u64::from(h);
    let bytes = image::ImageDecoder::total_bytes(&decoder).saturating_add(texels.saturating_mul(then_per_texel));
    budget.reserve(&format!("decoding its {w} × {h} texels"), bytes).map_err(|e| e.to_string())?;
    image::DynamicImage::from_decoder(decoder).map_err(|e| format!("cannot decode it: {e}"))
}

/// Red, green and blue of an RGBA texel in [0, 1] (or any float), decoded from `encoding`.
#[inline]
fn decode_rgb([r, g, b, _]: [f32; 4], encoding: Encoding) -> Rgb {
    match encoding {
        Encoding::Linear => Rgb::new(r, g, b),
        Encoding::Srgb => Rgb::new(srgb_decode(r), srgb_decode(g), srgb_decode(b)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// IEC 61966-2-1's decoding written out in f64, independently of `color::srgb_decode`.
    fn srgb_reference(byte: u8) -> f64 {
        let c = f64::from(byte) / 255.0;
        if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
    }

    fn png(img: &image::DynamicImage) -> Vec<u8> {
        let mut bytes = Vec::new();
        img.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png).unwrap();
        bytes
    }

    #[test]
    fn srgb_bytes_decode_to_the_closed_form() {
        let bytes = [0u8, 1, 10, 11, 64, 128, 188, 254, 255];
        let row = image::RgbImage::from_fn(bytes.len() as u32, 1, |x, _| {
            let b = bytes[x as usize];
            image::Rgb([b, 255 - b, b])
        });
        let d = Decoded::from_bytes(&png(&image::DynamicImage::ImageRgb8(row))).unwrap();
        assert!(!d.is_float() && d.has_colour());
        let srgb = d.rgb(Encoding::Srgb);
        let linear = d.rgb(Encoding::Linear);
        for (x, &b) in bytes.iter().enumerate() {
            let got = srgb.texel(x as u32, 0);
            for (value, byte) in [(got.x, b), (got.y, 255 - b), (got.z, b)] {
                let want = srgb_reference(byte);
                assert!((f64::from(value) - want).abs() < 1e-6, "byte {byte}: {value} vs {want}");
            }
            assert!((linear.texel(x as u32, 0).x - f32::from(b) / 255.0).abs() < 1e-7);
        }
        // 128 is the usual check value: 0.2158605.
        assert!((srgb_reference(128) - 0.215_860_5).abs() < 1e-7);
    }

    #[test]
    fn channels_of_an_rgba_image() {
        let img = image::RgbaImage::from_pixel(2, 3, image::Rgba([51, 102, 204, 153]));
        let d = Decoded::from_bytes(&png(&image::DynamicImage::ImageRgba8(img))).unwrap();
        assert_eq!(d.size(), (2, 3));
        let at = |c| d.channel(c, Encoding::Linear).texel(1, 2);
        assert!((at(Channel::R) - 0.2).abs() < 1e-6);
        assert!((at(Channel::G) - 0.4).abs() < 1e-6);
        assert!((at(Channel::B) - 0.8).abs() < 1e-6);
        assert!((at(Channel::A) - 0.6).abs() < 1e-6);
        let y = 0.2126 * 0.2 + 0.7152 * 0.4 + 0.0722 * 0.8;
        assert!((at(Channel::Luminance) - y).abs() < 1e-6);
        // Alpha is data: not decoded even when the colour is.
        assert!((d.channel(Channel::A, Encoding::Srgb).texel(0, 0) - 0.6).abs() < 1e-6);
    }

    #[test]
    fn sixteen_bit_images_take_the_float_path_with_the_same_curve() {
        let img = image::ImageBuffer::<image::Rgb<u16>, _>::from_pixel(1, 1, image::Rgb([0, 32896, 65535]));
        let d = Decoded::from_bytes(&png(&image::DynamicImage::ImageRgb16(img))).unwrap();
        let c = d.rgb(Encoding::Srgb).texel(0, 0);
        // 32896 / 65535 = 128 / 255 exactly.
        assert!(c.x == 0.0 && (f64::from(c.y) - srgb_reference(128)).abs() < 1e-6 && (c.z - 1.0).abs() < 1e-6, "{c}");
    }

    #[test]
    fn grey_float_and_jpeg_images() {
        let grey = image::GrayImage::from_pixel(1, 1, image::Luma([255]));
        let d = Decoded::from_bytes(&png(&image::DynamicImage::ImageLuma8(grey))).unwrap();
        assert!(!d.has_colour());
        assert_eq!(d.rgb(Encoding::Srgb).texel(0, 0), Rgb::ONE);
        // OpenEXR: floats, kept as they are (even above 1).
        let hdr = image::Rgb32FImage::from_pixel(2, 1, image::Rgb([0.25, 1.5, 4.0]));
        let mut exr = Vec::new();
        image::DynamicImage::ImageRgb32F(hdr)
            .write_to(&mut std::io::Cursor::new(&mut exr), image::ImageFormat::OpenExr)
            .unwrap();
        let d = Decoded::from_bytes(&exr).unwrap();
        assert!(d.is_float());
        assert_eq!(d.rgb(Encoding::Linear).texel(1, 0), Rgb::new(0.25, 1.5, 4.0));
        // JPEG: lossy, so only close to what was written.
        let img = image::RgbImage::from_pixel(8, 8, image::Rgb([200, 100, 50]));
        let mut jpeg = Vec::new();
        image::DynamicImage::ImageRgb8(img)
            .write_to(&mut std::io::Cursor::new(&mut jpeg), image::ImageFormat::Jpeg)
            .unwrap();
        let c = Decoded::from_bytes(&jpeg).unwrap().rgb(Encoding::Linear).texel(3, 3);
        assert!((c - Rgb::new(200.0, 100.0, 50.0) / 255.0).abs().max_element() < 4.0 / 255.0, "{c}");
    }

    #[test]
    fn bad_bytes_are_errors() {
        assert!(Decoded::from_bytes(b"not an image at all").unwrap_err().contains("not an image"));
        let bytes = png(&image::DynamicImage::ImageRgb8(image::RgbImage::new(4, 4)));
        let e = Decoded::from_bytes(&bytes[..bytes.len() / 2]).unwrap_err();
        assert!(e.starts_with("cannot decode it"), "{e}");
        assert!(Decoded::from_bytes(&[]).is_err());
    }

    /// A header announcing 12000 × 12000 texels is refused from its dimensions, before decoding (the
    /// image data here is garbage: decoding it would fail with another message).
    #[test]
    fn a_bomb_is_refused_from_its_header() {
        let bomb = png_header(12000, 12000, 0);
        let budget = MemoryBudget::new(100 << 20, "--max-memory");
        let e = Decoded::from_bytes_within(&bomb, &budget).unwrap_err();
        assert!(e.starts_with("decoding its 12000 × 12000 texels needs about 137 MiB, but only 100 MiB"), "{e}");
        assert_eq!(budget.used(), 0);
        // Within budget, the same header reaches the decoder, which finds no image data.
        let e = Decoded::from_bytes_within(&bomb, &MemoryBudget::new(1 << 30, "t")).unwrap_err();
        assert!(e.starts_with("cannot decode it"), "{e}");
    }

    /// The signature and IHDR chunk of a PNG of `w × h` texels (colour type `colour`: 0 grey, 2 RGB)
    /// and an IDAT chunk of garbage: enough for a decoder to read the size.
    pub(crate) fn png_header(w: u32, h: u32, colour: u8) -> Vec<u8> {
        let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
        let chunk = |png: &mut Vec<u8>, kind: &[u8], data: &[u8]| {
            png.extend((data.len() as u32).to_be_bytes());
            let mut body = kind.to_vec();
            body.extend(data);
            png.extend(&body);
            png.extend(crc32fast::hash(&body).to_be_bytes());
        };
        let mut ihdr = w.to_be_bytes().to_vec();
        ihdr.extend(h.to_be_bytes());
        ihdr.extend([8, colour, 0, 0, 0]);
        chunk(&mut png, b"IHDR", &ihdr);
        chunk(&mut png, b"IDAT", &[0x78, 0x9c, 1, 2, 3, 4]);
        chunk(&mut png, b"IEND", &[]);
        png
    }
}
