//! Textures: material parameters that vary over a surface, looked up at its texture coordinates.
//!
//! A [`Texture<T>`] gives a value of type `T` — a colour ([`Rgb`]) or a number (`f32`) — at a point
//! (u, v): a constant, an [image](ImageTexture) (bilinear or nearest, repeat / clamp / mirror at its
//! edges) or a procedural [checkerboard](Checkerboard). A [`NormalMap`] turns the shading normal by a
//! tangent-space normal read from an image.
//!
//! Conventions, the same for every shape and importer:
//! * (u, v) has **v up**: (0, 0) is the bottom-left corner of an image and (1, 1) its top-right one (the
//!   OpenGL and OBJ convention; glTF's v, which runs down, is flipped by its importer);
//! * texel (i, j) of a `w × h` image, row j = 0 at the top, has its centre at u = (i + ½)/w,
//!   v = 1 − (j + ½)/h;
//! * a texture's own transform maps (u, v) to (u, v) · `scale` + `offset` before the lookup;
//! * images hold linear values (colours decoded from sRGB when they were stored so, see
//!   [`decode`]).

pub mod checker;
pub mod decode;
pub mod image;
pub mod normal_map;

pub use checker::Checkerboard;
pub use image::{Filter, Image, ImageTexture, Wrap};
pub use normal_map::NormalMap;

use crate::color::Rgb;
use glam::Vec2;
use std::fmt::Debug;
use std::ops::{Add, Mul};

/// A value a texture can hold: a colour or a number, blended linearly.
pub trait Texel:
    Copy + Debug + PartialEq + Add<Output = Self> + Mul<f32, Output = Self> + Send + Sync + 'static
{
    /// Zero, to start sums.
    const ZERO: Self;
    /// The product of two values channel by channel (a texel times a factor).
    fn modulate(self, other: Self) -> Self;
    /// The value as a colour (a number as grey), for checks and messages.
    fn to_rgb(self) -> Rgb;
}

impl Texel for f32 {
    const ZERO: f32 = 0.0;
    #[inline]
    fn modulate(self, other: f32) -> f32 {
        self * other
    }
    fn to_rgb(self) -> Rgb {
        Rgb::splat(self)
    }
}

impl Texel for Rgb {
    const ZERO: Rgb = Rgb::ZERO;
    #[inline]
    fn modulate(self, other: Rgb) -> Rgb {
        self * other
    }
    fn to_rgb(self) -> Rgb {
        self
    }
}

/// The map from a surface's (u, v) to a texture's own coordinates: (u, v) · `scale` + `offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvTransform {
    /// Multiplies (u, v): 4 repeats an image four times across a unit square.
    pub scale: Vec2,
    /// Added after scaling.
    pub offset: Vec2,
}

impl UvTransform {
    /// The identity.
    pub const IDENTITY: UvTransform = UvTransform { scale: Vec2::ONE, offset: Vec2::ZERO };

    /// The texture coordinates of surface coordinates `uv`.
    #[inline]
    pub fn apply(&self, uv: Vec2) -> Vec2 {
        uv * self.scale + self.offset
    }
}

impl Default for UvTransform {
    fn default() -> Self {
        UvTransform::IDENTITY
    }
}

/// A material parameter over a surface.
#[derive(Clone, Debug, PartialEq)]
pub enum Texture<T: Texel> {
    /// The same value everywhere.
    Constant(T),
    /// An image, filtered and wrapped.
    Image(ImageTexture<T>),
    /// Two values in alternating squares.
    Checkerboard(Checkerboard<T>),
}

impl<T: Texel> Texture<T> {
    /// The value at surface coordinates `uv`.
    #[inline]
    pub fn eval(&self, uv: Vec2) -> T {
        match self {
            Texture::Constant(v) => *v,
            Texture::Image(t) => t.eval(uv),
            Texture::Checkerboard(c) => c.eval(uv),
        }
    }

    /// The value, if it is the same everywhere.
    pub fn constant(&self) -> Option<T> {
        match self {
            Texture::Constant(v) => Some(*v),
            _ => None,
        }
    }

    /// The mean value over a period of the texture (an image's mean texel times its factor; the mean of
    /// a checkerboard's two values): what a single constant standing for the texture would be.
    pub fn mean(&self) -> T {
        match self {
            Texture::Constant(v) => *v,
            Texture::Image(t) => t.image.mean().modulate(t.factor),
            Texture::Checkerboard(c) => (c.even + c.odd) * 0.5,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constants_are_constant_and_their_own_mean() {
        let t = Texture::Constant(0.25f32);
        assert_eq!(t.eval(Vec2::new(0.3, -7.0)), 0.25);
        assert_eq!(t.constant(), Some(0.25));
        assert_eq!(t.mean(), 0.25);
        let c = Texture::Checkerboard(Checkerboard { even: 0.2f32, odd: 0.6, uv: UvTransform::IDENTITY });
        assert_eq!(c.constant(), None);
        assert!((c.mean() - 0.4).abs() < 1e-7);
    }

    #[test]
    fn the_uv_transform_scales_then_offsets() {
        let t = UvTransform { scale: Vec2::new(2.0, 4.0), offset: Vec2::new(0.5, -1.0) };
        assert_eq!(t.apply(Vec2::new(0.25, 0.5)), Vec2::new(1.0, 1.0));
    }
}
