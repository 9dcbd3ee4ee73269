//! Image textures: a grid of linear texels, looked up with bilinear or nearest filtering and wrapped
//! at the edges.
//!
//! Texel (i, j) (column i, row j from the top) of a `w × h` image has its centre at
//! (u, v) = ((i + ½)/w, 1 − (j + ½)/h). Bilinear filtering blends the four texels around a point with
//! weights from its continuous texel coordinates x = u·w − ½, y = (1 − v)·h − ½: with i = ⌊x⌋,
//! s = x − i (and j, t likewise),
//!
//! value = (1 − s)(1 − t) T[i, j] + s (1 − t) T[i+1, j] + (1 − s) t T[i, j+1] + s t T[i+1, j+1],
//!
//! where indices outside the image are wrapped: `repeat` takes them modulo the size, `clamp` to the
//! nearest edge texel, `mirror` reflects the image at every edge (period 2w). Nearest filtering takes
//! the texel whose cell holds the point, T[⌊u·w⌋, ⌊(1 − v)·h⌋], wrapped the same way.

use super::{Texel, UvTransform};
use glam::Vec2;
use std::fmt;
use std::sync::Arc;

/// A `width × height` grid of texels, row 0 at the top of the picture. Shared (`Arc`) by every
/// texture that reads the same file in the same way.
#[derive(Clone, PartialEq)]
pub struct Image<T> {
    width: u32,
    height: u32,
    texels: Vec<T>,
}

/// The size only: the texels of a large image would flood any message (and the scene's hash takes the
/// file's bytes instead).
impl<T> fmt::Debug for Image<T> {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "Image({} × {})", self.width, self.height)
    }
}

impl<T: Texel> Image<T> {
    /// An image from its texels, row by row from the top; `None` if a side is zero or the count is
    /// not `width × height`.
    pub fn new(width: u32, height: u32, texels: Vec<T>) -> Option<Self> {
        (width > 0 && height > 0 && texels.len() as u64 == u64::from(width) * u64::from(height)).then_some(Image {
            width,
            height,
            texels,
        })
    }

    /// Width in texels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Every texel, row by row from the top.
    pub fn texels(&self) -> &[T] {
        &self.texels
    }

    /// Bytes held by the texels.
    pub fn bytes(&self) -> usize {
        std::mem::size_of_val(self.texels.as_slice())
    }

    /// Texel (i, j), column i, row j from the top (both in range).
    #[inline]
    pub fn texel(&self, i: u32, j: u32) -> T {
        self.texels[j as usize * self.width as usize + i as usize]
    }

    /// The mean texel.
    pub fn mean(&self) -> T {
        // The mean of the rows' means: short f32 sums, so a large image's mean does not drift.
        let rows: Vec<T> = self
            .texels
            .chunks(self.width as usize)
            .map(|row| row.iter().fold(T::ZERO, |a, &t| a + t) * (1.0 / self.width as f32))
            .collect();
        rows.iter().fold(T::ZERO, |a, &t| a + t) * (1.0 / self.height as f32)
    }
}

/// What happens beyond an image's edges.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Wrap {
    /// The image tiles the plane.
    #[default]
    Repeat,
    /// The edge texels extend outward.
    Clamp,
    /// The image is reflected at each edge, so neighbouring tiles meet without a seam.
    Mirror,
}

impl Wrap {
    /// Index `i` of a row or column of `n` texels brought into `0..n`.
    #[inline]
    pub fn index(self, i: i64, n: u32) -> u32 {
        let n = i64::from(n);
        (match self {
            Wrap::Repeat => i.rem_euclid(n),
            Wrap::Clamp => i.clamp(0, n - 1),
            Wrap::Mirror => {
                let m = i.rem_euclid(2 * n);
                if m < n { m } else { 2 * n - 1 - m }
            }
        }) as u32
    }
}

/// How texels are blended.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Filter {
    /// The four nearest texels, weighted by distance.
    #[default]
    Bilinear,
    /// The one texel under the point.
    Nearest,
}

/// An image looked up at a surface's texture coordinates, times a constant factor.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageTexture<T: Texel> {
    /// The texels.
    pub image: Arc<Image<T>>,
    /// Wrapping along u and along v.
    pub wrap: [Wrap; 2],
    /// Bilinear or nearest.
    pub filter: Filter,
    /// (u, v) → the image's coordinates.
    pub uv: UvTransform,
    /// Multiplies every texel (glTF's `baseColorFactor`, MTL's `Kd` under `map_Kd`).
    pub factor: T,
}

impl<T: Texel> ImageTexture<T> {
    /// The image with repeat wrapping, bilinear filtering, no transform and a factor of one.
    pub fn new(image: Arc<Image<T>>, one: T) -> Self {
        ImageTexture {
            image,
            wrap: [Wrap::Repeat; 2],
            filter: Filter::Bilinear,
            uv: UvTransform::IDENTITY,
            factor: one,
        }
    }

    /// The filtered value at surface coordinates `uv`, times the factor.
    #[inline]
    pub fn eval(&self, uv: Vec2) -> T {
        self.lookup(self.uv.apply(uv)).modulate(self.factor)
    }

    /// The filtered texel value at image coordinates `st` (no transform, no factor).
    #[inline]
    pub fn lookup(&self, st: Vec2) -> T {
        let img = &*self.image;
        let (w, h) = (img.width as f32, img.height as f32);
        let [wrap_u, wrap_v] = self.wrap;
        // Continuous texel coordinates: texel centres at integers, row 0 at the top (v up).
        let x = st.x * w;
        let y = (1.0 - st.y) * h;
        match self.filter {
            Filter::Nearest => img.texel(wrap_u.index(floor(x), img.width), wrap_v.index(floor(y), img.height)),
            Filter::Bilinear => {
                let (x, y) = (x - 0.5, y - 0.5);
                let (i, j) = (floor(x), floor(y));
                let (s, t) = (x - i as f32, y - j as f32);
                let (i0, i1) = (wrap_u.index(i, img.width), wrap_u.index(i.saturating_add(1), img.width));
                let (j0, j1) = (wrap_v.index(j, img.height), wrap_v.index(j.saturating_add(1), img.height));
                let top = img.texel(i0, j0) * (1.0 - s) + img.texel(i1, j0) * s;
                let bottom = img.texel(i0, j1) * (1.0 - s) + img.texel(i1, j1) * s;
                top * (1.0 - t) + bottom * t
            }
        }
    }
}

/// ⌊x⌋ as an integer; NaN gives 0 and huge values saturate, so no lookup can go out of bounds.
#[inline]
fn floor(x: f32) -> i64 {
    x.floor() as i64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::Rgb;

    /// A 3 × 2 image of numbers, row 0 on top:
    /// ```text
    ///  1  2  4
    /// 10 20 40
    /// ```
    fn image() -> Arc<Image<f32>> {
        Arc::new(Image::new(3, 2, vec![1.0, 2.0, 4.0, 10.0, 20.0, 40.0]).unwrap())
    }

    fn texture(wrap: Wrap, filter: Filter) -> ImageTexture<f32> {
        ImageTexture { wrap: [wrap; 2], filter, ..ImageTexture::new(image(), 1.0) }
    }

    /// The centre of texel (i, j) of the 3 × 2 image.
    fn centre(i: f32, j: f32) -> Vec2 {
        Vec2::new((i + 0.5) / 3.0, 1.0 - (j + 0.5) / 2.0)
    }

    fn close(a: f32, b: f32) -> bool {
        (a - b).abs() <= 1e-5 * b.abs().max(1.0)
    }

    #[test]
    fn texel_centres_give_the_texels() {
        for wrap in [Wrap::Repeat, Wrap::Clamp, Wrap::Mirror] {
            for filter in [Filter::Bilinear, Filter::Nearest] {
                let t = texture(wrap, filter);
                for (i, j, value) in [(0, 0, 1.0), (1, 0, 2.0), (2, 0, 4.0), (0, 1, 10.0), (1, 1, 20.0), (2, 1, 40.0)] {
                    let got = t.lookup(centre(i as f32, j as f32));
                    assert!(close(got, value), "{wrap:?} {filter:?} texel ({i}, {j}): {got} vs {value}");
                }
            }
        }
    }

    #[test]
    fn bilinear_between_texels_matches_hand_computed_weights() {
        let t = texture(Wrap::Repeat, Filter::Bilinear);
        // Halfway between the centres of (0, 0) and (1, 0): (1 + 2)/2.
        assert!(close(t.lookup(Vec2::new(1.0 / 3.0, 0.75)), 1.5));
        // A quarter of the way from (1, 0) to (2, 0) and halfway down to row 1:
        // s = 0.25, t = 0.5: 0.5 (0.75·2 + 0.25·4) + 0.5 (0.75·20 + 0.25·40) = 0.5·2.5 + 0.5·25 = 13.75.
        let p = Vec2::new((1.5 + 0.25) / 3.0, 0.5);
        assert!(close(t.lookup(p), 13.75), "{}", t.lookup(p));
    }

    #[test]
    fn the_seam_wraps_by_mode() {
        // u = 0, v on row 0's centre: halfway between the last column and the first (repeat), the first
        // texel alone (clamp), and the first texel mirrored onto itself (mirror).
        let edge = Vec2::new(0.0, 0.75);
        assert!(close(texture(Wrap::Repeat, Filter::Bilinear).lookup(edge), (4.0 + 1.0) / 2.0));
        assert!(close(texture(Wrap::Clamp, Filter::Bilinear).lookup(edge), 1.0));
        assert!(close(texture(Wrap::Mirror, Filter::Bilinear).lookup(edge), 1.0));
        // v = 1 (the top edge), u on column 1's centre: between row 1 (wrapped from above) and row 0.
        let top = Vec2::new(0.5, 1.0);
        assert!(close(texture(Wrap::Repeat, Filter::Bilinear).lookup(top), (20.0 + 2.0) / 2.0));
        assert!(close(texture(Wrap::Clamp, Filter::Bilinear).lookup(top), 2.0));
        // Far outside: repeat is periodic, clamp holds the edge, mirror has period 2.
        let t = texture(Wrap::Repeat, Filter::Bilinear);
        let p = centre(2.0, 1.0);
        assert!(close(t.lookup(p + Vec2::new(5.0, -3.0)), 40.0));
        assert!(close(texture(Wrap::Clamp, Filter::Nearest).lookup(Vec2::new(7.0, -4.0)), 40.0));
        assert!(close(texture(Wrap::Mirror, Filter::Nearest).lookup(centre(0.0, 0.0) + Vec2::new(1.0, 0.0)), 4.0));
        assert!(close(texture(Wrap::Mirror, Filter::Nearest).lookup(centre(0.0, 0.0) + Vec2::new(2.0, 0.0)), 1.0));
    }

    #[test]
    fn wrap_indices() {
        assert_eq!([-1, 0, 2, 3, 7].map(|i| Wrap::Repeat.index(i, 3)), [2, 0, 2, 0, 1]);
        assert_eq!([-1, 0, 2, 3, 7].map(|i| Wrap::Clamp.index(i, 3)), [0, 0, 2, 2, 2]);
        assert_eq!([-1, 0, 2, 3, 5, 6].map(|i| Wrap::Mirror.index(i, 3)), [0, 0, 2, 2, 0, 0]);
        // Non-finite coordinates land somewhere valid rather than out of bounds.
        let t = texture(Wrap::Repeat, Filter::Bilinear);
        for p in [Vec2::NAN, Vec2::new(f32::INFINITY, 0.5), Vec2::new(-1e30, 1e30)] {
            let _ = t.lookup(p);
        }
    }

    #[test]
    fn factor_transform_and_colour_texels() {
        let img = Arc::new(Image::new(2, 1, vec![Rgb::new(1.0, 0.5, 0.0), Rgb::new(0.0, 0.5, 1.0)]).unwrap());
        let t = ImageTexture {
            filter: Filter::Nearest,
            uv: UvTransform { scale: Vec2::splat(2.0), offset: Vec2::new(0.5, 0.0) },
            factor: Rgb::new(0.5, 1.0, 2.0),
            ..ImageTexture::new(img, Rgb::ONE)
        };
        // u = 0.1 → 0.7 after the transform: the right texel, times the factor.
        assert_eq!(t.eval(Vec2::new(0.1, 0.3)), Rgb::new(0.0, 0.5, 2.0));
        assert_eq!(t.image.mean(), Rgb::new(0.5, 0.5, 0.5));
        assert_eq!(t.image.bytes(), 24);
        assert!(Image::<f32>::new(0, 1, vec![]).is_none());
        assert!(Image::new(2, 2, vec![0.0f32; 3]).is_none());
    }
}
