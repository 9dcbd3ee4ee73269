//! Quad area light: a one-sided parallelogram of uniform radiance L, emitting on the side of its normal
//! `edge_u × edge_v`, sampled uniformly over its area.
//!
//! A point q drawn with density 1/A is converted to solid angle at p by pdf_ω = d² / (A cos θl), so the
//! contribution of one sample is L · A · cos θl / d². The power of such a light is Φ = π A L.

use super::LightSample;
use crate::color::Rgb;
use crate::geometry::Quad;
use glam::{Vec2, Vec3};

/// A quad area light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuadLight {
    /// The emitting surface.
    pub quad: Quad,
    /// Emitted radiance, W/(m² sr).
    pub radiance: Rgb,
    /// Samples per shading point for the direct integrator.
    pub samples: u32,
}

impl QuadLight {
    /// Radiance for a given total power Φ: L = Φ / (π A).
    pub fn radiance_from_power(power: Rgb, area: f32) -> Rgb {
        power / (std::f32::consts::PI * area)
    }

    /// A uniformly chosen point on the quad as seen from `p`.
    #[inline]
    pub fn sample_li(&self, p: Vec3, u: Vec2) -> Option<LightSample> {
        let q = self.quad.point(u.x, u.y);
        let to_light = q - p;
        let d2 = to_light.length_squared();
        if d2 == 0.0 {
            return None;
        }
        let distance = d2.sqrt();
        let wi = to_light / distance;
        let cos_light = -wi.dot(self.quad.normal());
        (cos_light > 0.0).then(|| LightSample {
            wi,
            distance,
            contribution: self.radiance * (self.quad.area() * cos_light / d2),
        })
    }

    /// Radiance leaving the light toward a viewer in direction `w_out` (unit, from the light).
    #[inline]
    pub fn emitted(&self, w_out: Vec3) -> Rgb {
        if w_out.dot(self.quad.normal()) > 0.0 { self.radiance } else { Rgb::ZERO }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Irradiance at the centre below a square light of side 2 at height h, by the closed form for a
    /// rectangle seen from a point on its axis, against the average of many samples.
    #[test]
    fn irradiance_matches_the_closed_form() {
        let h = 1.0f32;
        let light = QuadLight {
            quad: Quad::new(Vec3::new(-1.0, h, -1.0), Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 2.0)),
            radiance: Rgb::ONE,
            samples: 1,
        };
        assert!(light.quad.normal().y < 0.0, "the light faces down");
        let n = 256;
        let mut sum = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                let u = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                let s = light.sample_li(Vec3::ZERO, u).unwrap();
                sum += f64::from(s.contribution.x * s.wi.y);
            }
        }
        let estimate = sum / f64::from(n * n);
        // E = 4 L (a / √(a² + h²) atan(b / √(a² + h²)) + b / √(b² + h²) atan(a / √(b² + h²))) / 2
        // for a quarter rectangle a × b; here a = b = 1, h = 1 (the form factor of a rectangle, e.g.
        // Howell's catalogue, configuration B-3).
        let (a, b, hh) = (1.0f64, 1.0f64, 1.0f64);
        let quarter = (a / (a * a + hh * hh).sqrt() * (b / (a * a + hh * hh).sqrt()).atan()
            + b / (b * b + hh * hh).sqrt() * (a / (b * b + hh * hh).sqrt()).atan())
            / 2.0;
        let exact = 4.0 * quarter;
        assert!((estimate - exact).abs() < 1e-3 * exact, "{estimate} vs {exact}");
    }

    #[test]
    fn dark_behind() {
        let light = QuadLight {
            quad: Quad::new(Vec3::new(-1.0, 1.0, -1.0), Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 2.0)),
            radiance: Rgb::ONE,
            samples: 1,
        };
        assert!(light.sample_li(Vec3::new(0.0, 2.0, 0.0), Vec2::splat(0.5)).is_none());
        assert_eq!(light.emitted(Vec3::Y), Rgb::ZERO);
        assert_eq!(light.emitted(-Vec3::Y), Rgb::ONE);
    }
}
