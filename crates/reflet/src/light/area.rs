//! Area lights: a shape of uniform radiance L that emits on the side of its normal (one-sided).
//!
//! Quads, disks and triangles are sampled uniformly over their area; a point q drawn with density 1/A
//! has solid-angle density d² / (A cos θl) at the shaded point. Spheres are sampled uniformly within
//! the cone they subtend (Shirley, Wang & Zimmerman 1996, "Monte Carlo Techniques for Direct Lighting
//! Calculations", ACM ToG 15(1)), density 1 / (2π (1 − cos θmax)), which wastes no sample on the far
//! side. The power of a one-sided Lambertian emitter is Φ = π A L.

use super::LightSample;
use crate::color::Rgb;
use crate::geometry::Shape;
use crate::math::{Frame, square_to_concentric_disk, square_to_uniform_sphere};
use glam::{Vec2, Vec3};
use std::f32::consts::{PI, TAU};

/// A shape that emits.
#[derive(Clone, Debug, PartialEq)]
pub struct AreaLight {
    /// The emitting surface: a quad, disk, triangle or sphere.
    pub shape: Shape,
    /// Emitted radiance, W/(m² sr).
    pub radiance: Rgb,
    /// Samples per shading point for the direct integrator.
    pub samples: u32,
}

impl AreaLight {
    /// Radiance for a given total power Φ: L = Φ / (π A).
    pub fn radiance_from_power(power: Rgb, area: f32) -> Rgb {
        power / (PI * area)
    }

    /// Whether reflet can sample `shape` as a light (an infinite plane cannot be).
    pub fn can_emit(shape: &Shape) -> bool {
        !matches!(shape, Shape::Plane(_))
    }

    /// Total emitted power, W per channel.
    pub fn power(&self) -> Rgb {
        self.radiance * (PI * self.shape.area())
    }

    /// A point of the light as seen from `p`, drawn with `u`.
    #[inline]
    pub fn sample_li(&self, p: Vec3, u: Vec2) -> Option<LightSample> {
        if let Shape::Sphere(s) = &self.shape {
            let to_centre = s.center - p;
            let d2 = to_centre.length_squared();
            if d2 > s.radius * s.radius * 1.0001 {
                return self.sample_sphere_cone(p, s.center, s.radius, d2, u);
            }
        }
        let (q, n) = sample_area(&self.shape, u);
        let to_light = q - p;
        let d2 = to_light.length_squared();
        if d2 == 0.0 {
            return None;
        }
        let distance = d2.sqrt();
        let wi = to_light / distance;
        let cos_light = -wi.dot(n);
        (cos_light > 0.0).then(|| LightSample {
            wi,
            distance,
            radiance: self.radiance,
            pdf: d2 / (self.shape.area() * cos_light),
        })
    }

    /// Solid-angle density with which [`AreaLight::sample_li`] picks the point `q` (normal `n`) from `p`.
    #[inline]
    pub fn pdf_li(&self, p: Vec3, q: Vec3, n: Vec3) -> f32 {
        if let Shape::Sphere(s) = &self.shape {
            let d2 = (s.center - p).length_squared();
            if d2 > s.radius * s.radius * 1.0001 {
                let sin2_max = s.radius * s.radius / d2;
                return 1.0 / (TAU * one_minus_cos_max(sin2_max));
            }
        }
        let to_light = q - p;
        let d2 = to_light.length_squared();
        let cos_light = -to_light.normalize().dot(n);
        if cos_light <= 0.0 { 0.0 } else { d2 / (self.shape.area() * cos_light) }
    }

    /// Radiance leaving the light toward `w_out` (unit, from the light) at a point of normal `n`.
    #[inline]
    pub fn emitted(&self, n: Vec3, w_out: Vec3) -> Rgb {
        if w_out.dot(n) > 0.0 { self.radiance } else { Rgb::ZERO }
    }

    fn sample_sphere_cone(&self, p: Vec3, c: Vec3, r: f32, d2: f32, u: Vec2) -> Option<LightSample> {
        let sin2_max = r * r / d2;
        let cos_max = (1.0 - sin2_max).max(0.0).sqrt();
        let omc_max = one_minus_cos_max(sin2_max);
        // Uniform in the cone: cos θ uniform in [cos θmax, 1]; for tiny cones through sin² θ to keep
        // precision (pbrt-v4 §6.2.4).
        let (sin2, cos) = if sin2_max < 0.000_685 {
            let sin2 = sin2_max * u.x;
            (sin2, (1.0 - sin2).sqrt())
        } else {
            let cos = 1.0 - u.x * (1.0 - cos_max);
            (1.0 - cos * cos, cos)
        };
        // The angle α at the centre between the direction to p and the sampled point.
        let cos_alpha = sin2 / sin2_max.sqrt() + cos * (1.0 - sin2 / sin2_max).max(0.0).sqrt();
        let sin_alpha = (1.0 - cos_alpha * cos_alpha).max(0.0).sqrt();
        let phi = TAU * u.y;
        let frame = Frame::from_normal((c - p) / d2.sqrt());
        let n = frame.to_world(-Vec3::new(sin_alpha * phi.cos(), sin_alpha * phi.sin(), cos_alpha));
        let q = c + r * n;
        let to_light = q - p;
        let distance = to_light.length();
        Some(LightSample { wi: to_light / distance, distance, radiance: self.radiance, pdf: 1.0 / (TAU * omc_max) })
    }
}

/// 1 − cos θmax from sin² θmax, accurate for small cones.
fn one_minus_cos_max(sin2_max: f32) -> f32 {
    if sin2_max < 0.000_685 { 0.5 * sin2_max } else { 1.0 - (1.0 - sin2_max).max(0.0).sqrt() }
}

/// A point uniformly distributed over the shape's area, with the unit normal there.
pub fn sample_area(shape: &Shape, u: Vec2) -> (Vec3, Vec3) {
    match shape {
        Shape::Quad(q) => (q.point(u.x, u.y), q.normal()),
        Shape::Disk(d) => {
            let f = Frame::from_normal(d.normal);
            let p = square_to_concentric_disk(u) * d.radius;
            (d.center + f.s * p.x + f.t * p.y, d.normal)
        }
        Shape::Triangle(t) => {
            // Uniform barycentrics by the square-root warp (Osada et al. 2002).
            let su = u.x.sqrt();
            let (b0, b1) = (1.0 - su, u.y * su);
            let [a, b, c] = t.vertices;
            (a * b0 + b * b1 + c * (1.0 - b0 - b1), t.normal())
        }
        Shape::Sphere(s) => {
            let n = square_to_uniform_sphere(u);
            (s.center + s.radius * n, n)
        }
        Shape::Plane(p) => (p.point, p.normal),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Disk, Quad, Sphere, Triangle};
    use crate::sampling::SampleStream;

    fn square_light() -> AreaLight {
        AreaLight {
            shape: Shape::Quad(Quad::new(
                Vec3::new(-1.0, 1.0, -1.0),
                Vec3::new(2.0, 0.0, 0.0),
                Vec3::new(0.0, 0.0, 2.0),
            )),
            radiance: Rgb::ONE,
            samples: 1,
        }
    }

    /// Irradiance at the centre below a square light of side 2 at height 1, against the closed form for
    /// a rectangle seen from a point on its axis (the form factor of Howell's catalogue, B-3).
    #[test]
    fn quad_irradiance_matches_the_closed_form() {
        let light = square_light();
        assert!(light.shape.normal_at(Vec3::ZERO).y < 0.0, "the light faces down");
        let n = 256;
        let mut sum = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                let u = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                let s = light.sample_li(Vec3::ZERO, u).unwrap();
                sum += f64::from(s.radiance.x / s.pdf * s.wi.y);
            }
        }
        let estimate = sum / f64::from(n * n);
        let a = 1.0f64;
        let quarter = 2.0 * a / (2.0 * a * a).sqrt() * (a / (2.0 * a * a).sqrt()).atan() / 2.0;
        let exact = 4.0 * quarter;
        assert!((estimate - exact).abs() < 1e-3 * exact, "{estimate} vs {exact}");
    }

    #[test]
    fn dark_behind() {
        let light = square_light();
        assert!(light.sample_li(Vec3::new(0.0, 2.0, 0.0), Vec2::splat(0.5)).is_none());
        assert_eq!(light.emitted(-Vec3::Y, Vec3::Y), Rgb::ZERO);
        assert_eq!(light.emitted(-Vec3::Y, -Vec3::Y), Rgb::ONE);
    }

    /// A sphere light of radiance L seen from distance d gives irradiance π L sin² θmax facing it.
    #[test]
    fn sphere_cone_sampling_gives_the_exact_irradiance() {
        for (r, d) in [(1.0f32, 3.0f32), (0.01, 10.0), (2.0, 2.1)] {
            let light = AreaLight {
                shape: Shape::Sphere(Sphere { center: Vec3::new(0.0, d, 0.0), radius: r }),
                radiance: Rgb::ONE,
                samples: 1,
            };
            let mut s = SampleStream::new(9, 9, 9);
            let n = 100_000;
            let mut sum = 0.0f64;
            for _ in 0..n {
                let ls = light.sample_li(Vec3::ZERO, s.next_2d()).unwrap();
                assert!((ls.pdf - light.pdf_li(Vec3::ZERO, Vec3::ZERO, Vec3::ZERO)).abs() < 1e-3 * ls.pdf);
                // The sampled point lies on the sphere, on the near side.
                let q = ls.wi * ls.distance;
                assert!(((q - Vec3::new(0.0, d, 0.0)).length() - r).abs() < 1e-3 * d);
                sum += f64::from(ls.radiance.x * ls.wi.y / ls.pdf);
            }
            let exact = std::f64::consts::PI * f64::from(r * r / (d * d));
            let est = sum / f64::from(n);
            assert!((est - exact).abs() < 5e-3 * exact, "r={r} d={d}: {est} vs {exact}");
        }
    }

    #[test]
    fn area_samples_are_uniform_and_on_the_shape() {
        let shapes = [
            Shape::Disk(Disk { center: Vec3::new(1.0, 2.0, 3.0), normal: Vec3::Y, radius: 2.0 }),
            Shape::Triangle(Triangle { vertices: [Vec3::ZERO, Vec3::X * 2.0, Vec3::Z * 3.0] }),
            Shape::Quad(Quad::new(Vec3::ZERO, Vec3::X, Vec3::Z)),
        ];
        for shape in shapes {
            let mut s = SampleStream::new(1, 1, 1);
            let mut mean = Vec3::ZERO;
            let n = 20_000;
            for _ in 0..n {
                let (p, normal) = sample_area(&shape, s.next_2d());
                // Every sample lies on the surface: a ray toward it along −normal hits it.
                let ray = crate::geometry::Ray::new(p + normal, -normal);
                assert!(shape.intersect(&ray, 1.5).is_some(), "{p} off {shape:?}");
                mean += p / n as f32;
            }
            // The mean of uniform samples is the centroid.
            let centroid = match &shape {
                Shape::Disk(d) => d.center,
                Shape::Triangle(t) => (t.vertices[0] + t.vertices[1] + t.vertices[2]) / 3.0,
                Shape::Quad(q) => q.point(0.5, 0.5),
                _ => unreachable!(),
            };
            assert!((mean - centroid).length() < 0.03, "{mean} vs {centroid}");
        }
    }
}
