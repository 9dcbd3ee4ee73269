//! Tangent-space normal maps: the shading normal turned by a normal read from an image.
//!
//! A texel (r, g, b) of linear values in [0, 1] encodes the normal m = (2r − 1, 2g − 1, 2b − 1) in the
//! surface's tangent frame (T, B, N): T along ∂p/∂u, B = ±N × T toward ∂p/∂v, N the shading normal.
//! This is the OpenGL convention that glTF 2.0 uses (its §3.9.3: "+X is right and +Y is up", up being
//! toward the top of the image, which is +v here): a flat map is (½, ½, 1), or the bytes (128, 128, 255).
//! `strength` scales the tilt as glTF's `normalTexture.scale` does: m' = normalize(s·m_x, s·m_y, m_z).
//! The new normal is normalize(m'_x T + m'_y B + m'_z N).
//!
//! Where ∂p/∂u is zero or along N (a sphere's pole, degenerate texture coordinates), T and B come from
//! [`Frame::from_normal`] instead, so the map still applies, with an arbitrary rotation about N.

use super::ImageTexture;
use crate::color::Rgb;
use crate::math::Frame;
use glam::{Vec2, Vec3};

/// A normal map and its strength.
#[derive(Clone, Debug, PartialEq)]
pub struct NormalMap {
    /// The encoded normals, linear in [0, 1].
    pub texture: ImageTexture<Rgb>,
    /// Multiplies the tangential part of the decoded normal (1: as stored; 0: flat).
    pub strength: f32,
}

impl NormalMap {
    /// The shading normal at `uv` of a surface with unit shading normal `n` and derivatives `dpdu`,
    /// `dpdv` of its position (which need not be unit nor orthogonal to `n`).
    #[inline]
    pub fn perturb(&self, uv: Vec2, n: Vec3, dpdu: Vec3, dpdv: Vec3) -> Vec3 {
        let m = self.texture.eval(uv) * 2.0 - Vec3::ONE;
        let m = Vec3::new(self.strength * m.x, self.strength * m.y, m.z);
        let (t, b) = tangents(n, dpdu, dpdv);
        let turned = (m.x * t + m.y * b + m.z * n).normalize_or_zero();
        // A texel of (½, ½, ½) decodes to the zero vector: keep the normal rather than invent one.
        if turned == Vec3::ZERO { n } else { turned }
    }
}

/// The unit tangents (T, B) of the normal-map frame: T along `dpdu` made orthogonal to `n`, B = N × T
/// turned to the side of `dpdv` (so mirrored texture coordinates mirror the map too).
#[inline]
pub fn tangents(n: Vec3, dpdu: Vec3, dpdv: Vec3) -> (Vec3, Vec3) {
    let along = dpdu - n * n.dot(dpdu);
    if along.length_squared() > 1e-12 * dpdu.length_squared() && dpdu != Vec3::ZERO {
        let t = along.normalize();
        let b = n.cross(t);
        (t, if b.dot(dpdv) < 0.0 { -b } else { b })
    } else {
        let f = Frame::from_normal(n);
        (f.s, f.t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::{Filter, Image};
    use std::sync::Arc;

    fn constant_map(texel: Rgb, strength: f32) -> NormalMap {
        let image = Arc::new(Image::new(1, 1, vec![texel]).unwrap());
        NormalMap { texture: ImageTexture { filter: Filter::Nearest, ..ImageTexture::new(image, Rgb::ONE) }, strength }
    }

    #[test]
    fn a_flat_map_keeps_the_normal_and_a_tilted_one_tilts_toward_u_and_v() {
        let (n, dpdu, dpdv) = (Vec3::Y, Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, 0.0, -3.0));
        let flat = constant_map(Rgb::new(0.5, 0.5, 1.0), 1.0);
        assert!((flat.perturb(Vec2::ZERO, n, dpdu, dpdv) - n).length() < 1e-6);
        // m = (0.6, 0, 0.8): 0.6 of T = +x, 0.8 of N.
        let tilted = constant_map(Rgb::new(0.8, 0.5, 0.9), 1.0);
        let got = tilted.perturb(Vec2::ZERO, n, dpdu, dpdv);
        assert!((got - Vec3::new(0.6, 0.8, 0.0)).length() < 1e-6, "{got}");
        // m = (0, 0.6, 0.8): toward ∂p/∂v = −z (B = N × T = y × x = −z already points there).
        let got = constant_map(Rgb::new(0.5, 0.8, 0.9), 1.0).perturb(Vec2::ZERO, n, dpdu, dpdv);
        assert!((got - Vec3::new(0.0, 0.8, -0.6)).length() < 1e-6, "{got}");
        // Mirrored coordinates (∂p/∂v reversed) mirror the tilt along B.
        let got = constant_map(Rgb::new(0.5, 0.8, 0.9), 1.0).perturb(Vec2::ZERO, n, dpdu, -dpdv);
        assert!((got - Vec3::new(0.0, 0.8, 0.6)).length() < 1e-6, "{got}");
        // Strength 0.5 halves the tangential part before normalising: (0.3, 0, 0.8)/|…|.
        let got = constant_map(Rgb::new(0.8, 0.5, 0.9), 0.5).perturb(Vec2::ZERO, n, dpdu, dpdv);
        let expected = Vec3::new(0.3, 0.8, 0.0).normalize();
        assert!((got - expected).length() < 1e-6, "{got}");
    }

    #[test]
    fn degenerate_tangents_fall_back_to_a_frame_around_the_normal() {
        let n = Vec3::new(0.0, 0.6, 0.8);
        for dpdu in [Vec3::ZERO, n * 3.0] {
            let (t, b) = tangents(n, dpdu, Vec3::ZERO);
            assert!(t.dot(n).abs() < 1e-6 && b.dot(n).abs() < 1e-6 && t.dot(b).abs() < 1e-6);
            assert!((t.length() - 1.0).abs() < 1e-6 && (b.length() - 1.0).abs() < 1e-6);
        }
        // A (½, ½, ½) texel decodes to zero: the normal stays.
        let grey = constant_map(Rgb::splat(0.5), 1.0);
        assert_eq!(grey.perturb(Vec2::ZERO, n, Vec3::X, Vec3::Y), n);
    }
}
