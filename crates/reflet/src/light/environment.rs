//! Environment lights: radiance arriving from infinitely far away in every direction, either a constant
//! colour or an equirectangular (latitude-longitude) image.
//!
//! Mapping (y up): a direction d has θ = acos(d_y) ∈ [0, π] from the zenith and
//! φ = atan2(d_x, −d_z) ∈ (−π, π]; its texel is at u = ½ + φ/(2π), v = θ/π, so the image's centre is
//! the horizon toward −z and its top row the zenith. `rotation` turns the environment about the y axis.
//!
//! Images are importance-sampled by a piecewise-constant 2D distribution over luminance × sin θ, so
//! that bright regions (the sun) get samples in proportion to their contribution: a point drawn with
//! density p(u, v) has solid-angle density p(u, v) / (2π² sin θ) (Pharr, Jakob & Humphreys 2023, §12.5).
//! Radiance is looked up per texel (nearest), the same piecewise-constant function the distribution
//! was built from, so Li / pdf stays bounded.

use super::LightSample;
use crate::color::{Rgb, luminance};
use crate::distribution::Distribution2D;
use crate::math::square_to_uniform_sphere;
use glam::{Mat3, Vec2, Vec3};
use std::f32::consts::{FRAC_1_PI, PI, TAU};

/// An equirectangular radiance image.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvironmentImage {
    width: usize,
    height: usize,
    texels: Vec<Rgb>,
    distribution: Distribution2D,
}

impl EnvironmentImage {
    /// `(width, height)` in texels.
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// The texels, row-major from the zenith down.
    pub fn texels(&self) -> &[Rgb] {
        &self.texels
    }

    /// An image of `width × height` linear radiance texels, row-major from the zenith down.
    pub fn new(width: usize, height: usize, texels: Vec<Rgb>) -> Self {
        assert_eq!(texels.len(), width * height, "texels and size differ");
        let weights: Vec<f32> = texels
            .iter()
            .enumerate()
            .map(|(i, &c)| {
                let theta = ((i / width) as f32 + 0.5) / height as f32 * PI;
                luminance(c).max(0.0) * theta.sin()
            })
            .collect();
        EnvironmentImage { width, height, distribution: Distribution2D::new(&weights, width, height), texels }
    }

    fn texel(&self, uv: Vec2) -> Rgb {
        let x = ((uv.x * self.width as f32) as usize).min(self.width - 1);
        let y = ((uv.y * self.height as f32) as usize).min(self.height - 1);
        self.texels[y * self.width + x]
    }
}

/// What the environment shows.
#[derive(Clone, Debug, PartialEq)]
pub enum EnvironmentMap {
    /// The same radiance from every direction.
    Constant(Rgb),
    /// An equirectangular image.
    Image(Box<EnvironmentImage>),
}

/// An environment light.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvironmentLight {
    /// The radiance.
    pub map: EnvironmentMap,
    /// Multiplies the map's radiance.
    pub scale: f32,
    /// Turn about +y, radians.
    pub rotation: f32,
    /// A further rotation of the map, after `rotation` (map frame to world), if any.
    pub frame: Option<Mat3>,
}

impl EnvironmentLight {
    /// Radiance arriving from direction `w` (unit, pointing away from the scene).
    #[inline]
    pub fn radiance(&self, w: Vec3) -> Rgb {
        match &self.map {
            EnvironmentMap::Constant(c) => *c * self.scale,
            EnvironmentMap::Image(img) => img.texel(self.direction_to_uv(w)) * self.scale,
        }
    }

    /// A direction toward the environment, drawn with `u`.
    #[inline]
    pub fn sample_li(&self, u: Vec2) -> Option<LightSample> {
        match &self.map {
            EnvironmentMap::Constant(c) => Some(LightSample {
                wi: square_to_uniform_sphere(u),
                distance: f32::INFINITY,
                radiance: *c * self.scale,
                pdf: 0.25 * FRAC_1_PI,
            }),
            EnvironmentMap::Image(img) => {
                let (uv, pdf_uv) = img.distribution.sample(u);
                let sin_theta = (uv.y * PI).sin();
                if pdf_uv == 0.0 || sin_theta <= 0.0 {
                    return None;
                }
                Some(LightSample {
                    wi: self.uv_to_direction(uv),
                    distance: f32::INFINITY,
                    radiance: img.texel(uv) * self.scale,
                    pdf: pdf_uv / (2.0 * PI * PI * sin_theta),
                })
            }
        }
    }

    /// Solid-angle density with which [`EnvironmentLight::sample_li`] draws `w`.
    #[inline]
    pub fn pdf_li(&self, w: Vec3) -> f32 {
        match &self.map {
            EnvironmentMap::Constant(_) => 0.25 * FRAC_1_PI,
            EnvironmentMap::Image(img) => {
                let uv = self.direction_to_uv(w);
                let sin_theta = (uv.y * PI).sin();
                if sin_theta <= 0.0 { 0.0 } else { img.distribution.pdf(uv) / (2.0 * PI * PI * sin_theta) }
            }
        }
    }

    /// Total power that would cross a disk of unit area facing each direction, averaged: the mean
    /// radiance × π; used to weigh the environment against the other lights.
    pub fn mean_radiance(&self) -> Rgb {
        match &self.map {
            EnvironmentMap::Constant(c) => *c * self.scale,
            EnvironmentMap::Image(img) => {
                let mut sum = Rgb::ZERO;
                let mut weight = 0.0;
                for (i, c) in img.texels.iter().enumerate() {
                    let s = (((i / img.width) as f32 + 0.5) / img.height as f32 * PI).sin();
                    sum += *c * s;
                    weight += s;
                }
                sum / weight * self.scale
            }
        }
    }

    fn direction_to_uv(&self, w: Vec3) -> Vec2 {
        let w = match &self.frame {
            Some(m) => m.transpose() * w,
            None => w,
        };
        let (s, c) = self.rotation.sin_cos();
        // Undo the rotation about y.
        let x = c * w.x - s * w.z;
        let z = s * w.x + c * w.z;
        let phi = x.atan2(-z);
        // θ through atan2, well conditioned near the poles where acos(y) is not.
        let theta = (x * x + z * z).sqrt().atan2(w.y);
        Vec2::new(0.5 + phi / TAU, theta * FRAC_1_PI)
    }

    fn uv_to_direction(&self, uv: Vec2) -> Vec3 {
        let phi = (uv.x - 0.5) * TAU;
        let theta = uv.y * PI;
        let (x, z) = (theta.sin() * phi.sin(), -theta.sin() * phi.cos());
        let (s, c) = self.rotation.sin_cos();
        let d = Vec3::new(c * x + s * z, theta.cos(), -s * x + c * z);
        match &self.frame {
            Some(m) => *m * d,
            None => d,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::SampleStream;

    fn sky(rotation: f32) -> EnvironmentLight {
        // 16 × 8 texels: dim everywhere, one bright texel.
        let (w, h) = (16, 8);
        let mut texels = vec![Rgb::splat(0.1); w * h];
        texels[2 * w + 5] = Rgb::new(50.0, 40.0, 30.0);
        EnvironmentLight {
            map: EnvironmentMap::Image(Box::new(EnvironmentImage::new(w, h, texels))),
            scale: 1.0,
            rotation,
            frame: None,
        }
    }

    #[test]
    fn mapping_round_trips_and_follows_the_convention() {
        for rotation in [0.0, 1.0, -2.5] {
            let env = sky(rotation);
            for k in 0..200 {
                let uv = Vec2::new((k % 20) as f32 / 20.0 + 0.02, (k / 20) as f32 / 10.0 + 0.03);
                let w = env.uv_to_direction(uv);
                assert!((w.length() - 1.0).abs() < 1e-5);
                let back = env.direction_to_uv(w);
                assert!((back - uv).length() < 1e-4, "{uv} → {w} → {back}");
            }
        }
        // A frame turns the map: its zenith (+y of the map) along the frame's image of +y, here +z.
        let mut turned = sky(0.3);
        turned.frame = Some(Mat3::from_rotation_x(std::f32::consts::FRAC_PI_2));
        assert!((turned.uv_to_direction(Vec2::new(0.7, 0.0)) - Vec3::Z).length() < 1e-5);
        for k in 0..50 {
            let uv = Vec2::new((k % 10) as f32 / 10.0 + 0.04, (k / 10) as f32 / 5.0 + 0.05);
            let back = turned.direction_to_uv(turned.uv_to_direction(uv));
            assert!((back - uv).length() < 1e-4, "{uv} → {back}");
        }
        let env = sky(0.0);
        assert!((env.uv_to_direction(Vec2::new(0.5, 0.5)) - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-6);
        assert!(env.uv_to_direction(Vec2::new(0.3, 0.0)).y > 0.999);
    }

    /// The pdf integrates to one over the sphere, and sampled directions carry the pdf of `pdf_li`.
    #[test]
    fn importance_sampling_is_consistent() {
        let env = sky(0.7);
        let mut s = SampleStream::new(3, 1, 4);
        let n = 400_000;
        // ∫ pdf dω by uniform sphere sampling: E[pdf · 4π].
        let mut integral = 0.0f64;
        for _ in 0..n {
            let w = square_to_uniform_sphere(s.next_2d());
            integral += f64::from(env.pdf_li(w)) * 4.0 * std::f64::consts::PI / f64::from(n);
        }
        assert!((integral - 1.0).abs() < 0.02, "∫ pdf = {integral}");
        // E[L / pdf] over importance samples is ∫ L dω; compare with uniform sampling of the same integral.
        let (mut is_estimate, mut uniform_estimate) = (0.0f64, 0.0f64);
        for _ in 0..n {
            let ls = env.sample_li(s.next_2d()).unwrap();
            assert!((ls.pdf - env.pdf_li(ls.wi)).abs() < 2e-3 * ls.pdf, "{} vs {}", ls.pdf, env.pdf_li(ls.wi));
            assert_eq!(ls.radiance, env.radiance(ls.wi));
            is_estimate += f64::from(ls.radiance.x / ls.pdf) / f64::from(n);
            let w = square_to_uniform_sphere(s.next_2d());
            uniform_estimate += f64::from(env.radiance(w).x) * 4.0 * std::f64::consts::PI / f64::from(n);
        }
        // The exact integral: Σ L_texel × its solid angle.
        let mut exact = 0.0f64;
        let (w, h) = (16usize, 8usize);
        for y in 0..h {
            let (t0, t1) =
                (y as f64 / h as f64 * std::f64::consts::PI, (y + 1) as f64 / h as f64 * std::f64::consts::PI);
            let solid = (t0.cos() - t1.cos()) * std::f64::consts::TAU / w as f64;
            for x in 0..w {
                exact += solid * if (x, y) == (5, 2) { 50.0 } else { 0.1 };
            }
        }
        assert!((is_estimate - exact).abs() < 0.01 * exact, "IS {is_estimate} vs {exact}");
        assert!((uniform_estimate - exact).abs() < 0.05 * exact, "uniform {uniform_estimate} vs {exact}");
    }

    #[test]
    fn constant_environment() {
        let env =
            EnvironmentLight { map: EnvironmentMap::Constant(Rgb::splat(2.0)), scale: 0.5, rotation: 0.0, frame: None };
        let ls = env.sample_li(Vec2::new(0.3, 0.6)).unwrap();
        assert_eq!(ls.radiance, Rgb::ONE);
        assert!((ls.pdf - 1.0 / (4.0 * PI)).abs() < 1e-7);
        assert_eq!(env.radiance(Vec3::Y), Rgb::ONE);
    }
}

#[cfg(test)]
mod irradiance_tests {
    use super::*;
    use crate::math::square_to_uniform_sphere;
    use crate::sampling::SampleStream;

    /// Irradiance on a surface whose hemisphere does not see the bright region: importance sampling and
    /// uniform sampling must agree although most importance samples fall behind the surface.
    #[test]
    fn irradiance_behind_the_sun_is_unbiased() {
        let (w, h) = (64usize, 32usize);
        let mut texels = vec![Rgb::new(0.3, 0.4, 0.6); w * h];
        for y in 6..10 {
            for x in 16..24 {
                texels[y * w + x] = Rgb::new(20.0, 19.0, 17.0);
            }
        }
        let env = EnvironmentLight {
            map: EnvironmentMap::Image(Box::new(EnvironmentImage::new(w, h, texels))),
            scale: 1.0,
            rotation: 0.0,
            frame: None,
        };
        let n = Vec3::new(1.0, 1.0, -1.0).normalize();
        let mut s = SampleStream::new(5, 6, 7);
        let count = 2_000_000;
        let (mut is_sum, mut uni_sum) = (0.0f64, 0.0f64);
        for _ in 0..count {
            let ls = env.sample_li(s.next_2d()).unwrap();
            is_sum += f64::from(ls.radiance.x * ls.wi.dot(n).max(0.0) / ls.pdf);
            let d = square_to_uniform_sphere(s.next_2d());
            uni_sum += f64::from(env.radiance(d).x * d.dot(n).max(0.0)) * 4.0 * std::f64::consts::PI;
        }
        let (is, uni) = (is_sum / f64::from(count), uni_sum / f64::from(count));
        assert!((is - uni).abs() < 0.01 * uni, "importance {is} vs uniform {uni}");
    }
}
