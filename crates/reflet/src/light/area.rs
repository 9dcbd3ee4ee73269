//! Area lights: a shape of uniform radiance L that emits on the side of its normal (one-sided), or on
//! both sides (`two_sided`).
//!
//! Any shape but the infinite plane can emit, placed by any invertible affine transform. A point is drawn
//! uniformly over the shape's area *in object space* and carried to the world by the transform M; there its
//! area density is 1 / (A_object J), with J = |det M| / |Mᵀ n| the transform's area scale at the point of
//! world normal n (Nanson's formula). J is the same at every point of a flat shape and of any shape under a
//! similarity, so those are sampled uniformly over their world area; a sphere under a non-uniform scale (an
//! ellipsoid) is sampled with a varying J, which the density accounts for exactly. A point q drawn with
//! area density p_A has solid-angle density p_A d² / |cos θl| at the shaded point.
//!
//! Meshes choose a triangle in proportion to its world area (a [`Distribution1D`] over the transformed
//! triangles), then a point uniformly on it: the density is 1 / A_world over the whole mesh. Its emitting
//! side is the one its geometric normal gives at a hit: the winding's (counter-clockwise is the front),
//! turned toward the vertex normals when the mesh has them.
//!
//! Spheres seen from outside, untransformed or under a similarity, are sampled uniformly within the cone
//! they subtend instead (Shirley, Wang & Zimmerman 1996, "Monte Carlo Techniques for Direct Lighting
//! Calculations", ACM ToG 15(1)), density 1 / (2π (1 − cos θmax)), which wastes no sample on the far
//! side. The power of a one-sided Lambertian emitter is Φ = π A L (twice that when two-sided).

use super::LightSample;
use crate::color::Rgb;
use crate::distribution::Distribution1D;
use crate::geometry::{PrimHit, Shape, Transform};
use crate::math::{Frame, square_to_concentric_disk, square_to_uniform_sphere};
use crate::simd::{F32s, Mask, Vec3s, splat_mask};
use glam::{Vec2, Vec3};
use std::f32::consts::{PI, TAU};

/// A shape that emits.
#[derive(Clone, Debug, PartialEq)]
pub struct AreaLight {
    /// The emitting surface, in object space: any shape but a plane.
    pub shape: Shape,
    /// Object to world; `None` is the identity.
    pub transform: Option<Transform>,
    /// Emitted radiance, W/(m² sr).
    pub radiance: Rgb,
    /// Samples per shading point for the direct integrator.
    pub samples: u32,
    /// Whether both sides emit (otherwise only the side of the normal).
    pub two_sided: bool,
    /// World-space area (for an ellipsoid, a quadrature estimate used only for the power).
    area: f32,
    /// The world sphere sampled by its cone: an untransformed sphere, or one under a similarity.
    cone: Option<(Vec3, f32)>,
    /// A mesh's triangles by world area, in the mesh's internal order.
    triangles: Option<Distribution1D>,
}

impl AreaLight {
    /// The light of `shape` placed by `transform`, or `None` when the shape cannot be sampled (a plane).
    pub fn new(
        shape: Shape,
        transform: Option<Transform>,
        radiance: Rgb,
        samples: u32,
        two_sided: bool,
    ) -> Option<Self> {
        if !Self::can_emit(&shape) {
            return None;
        }
        let mut triangles = None;
        let mut cone = None;
        let area = match (&shape, &transform) {
            (Shape::Mesh(mesh), t) => {
                let areas: Vec<f32> = (0..mesh.triangle_count())
                    .map(|i| {
                        let [a, b, c] = mesh.triangle(i).map(|p| t.map_or(p, |t| t.point_to_world(p)));
                        0.5 * (b - a).cross(c - a).length()
                    })
                    .collect();
                let total = areas.iter().map(|&a| f64::from(a)).sum::<f64>() as f32;
                triangles = Some(Distribution1D::new(&areas));
                total
            }
            (Shape::Sphere(s), None) => {
                cone = Some((s.center, s.radius));
                shape.area()
            }
            (Shape::Sphere(s), Some(t)) => match t.uniform_scale() {
                Some(k) => {
                    cone = Some((t.point_to_world(s.center), k * s.radius));
                    shape.area() * k * k
                }
                None => ellipsoid_area(s.radius, t),
            },
            (_, None) => shape.area(),
            // Flat shapes: the area scale is the same everywhere; take it at any sample.
            (_, Some(t)) => {
                let (_, n) = sample_area(&shape, Vec2::splat(0.5))?;
                shape.area() * t.area_scale(t.normal_to_world(n))
            }
        };
        Some(AreaLight { shape, transform, radiance, samples, two_sided, area, cone, triangles })
    }

    /// Radiance for a given total power Φ: L = Φ / (π A).
    pub fn radiance_from_power(power: Rgb, area: f32) -> Rgb {
        power / (PI * area)
    }

    /// Whether reflet can sample `shape` as a light (an infinite plane cannot be).
    pub fn can_emit(shape: &Shape) -> bool {
        !matches!(shape, Shape::Plane(_))
    }

    /// The emitting area in world space, m².
    pub fn area(&self) -> f32 {
        self.area
    }

    /// Total emitted power, W per channel: π A L per emitting side.
    pub fn power(&self) -> Rgb {
        let sides = if self.two_sided { 2.0 } else { 1.0 };
        self.radiance * (sides * PI * self.area)
    }

    /// The light as [`QuadEmitter::sample_li_lanes`] samples it, when it is an untransformed quad.
    pub fn quad_emitter(&self) -> Option<QuadEmitter> {
        match (&self.shape, &self.transform) {
            (Shape::Quad(q), None) => Some(QuadEmitter {
                corner: q.corner(),
                edge_u: q.edge_u(),
                edge_v: q.edge_v(),
                normal: q.normal(),
                pdf_area: self.pdf_area(q.normal()),
                radiance: self.radiance,
                two_sided: self.two_sided,
            }),
            _ => None,
        }
    }

    /// A point of the light as seen from `p`, drawn with `u`.
    #[inline]
    pub fn sample_li(&self, p: Vec3, u: Vec2) -> Option<LightSample> {
        if let Some((c, r)) = self.cone {
            let d2 = (c - p).length_squared();
            if d2 > r * r * 1.0001 {
                return self.sample_sphere_cone(p, c, r, d2, u);
            }
        }
        let (q, n, pdf_area) = self.sample_point(u)?;
        let to_light = q - p;
        let d2 = to_light.length_squared();
        if d2 == 0.0 || pdf_area <= 0.0 {
            return None;
        }
        let distance = d2.sqrt();
        let wi = to_light / distance;
        let cos_light = self.facing(-wi.dot(n));
        (cos_light > 0.0).then(|| LightSample { wi, distance, radiance: self.radiance, pdf: pdf_area * d2 / cos_light })
    }

    /// Solid-angle density with which [`AreaLight::sample_li`] picks the point `q` (world normal `n`, as a
    /// hit reports it) from `p`.
    #[inline]
    pub fn pdf_li(&self, p: Vec3, q: Vec3, n: Vec3) -> f32 {
        if let Some((c, r)) = self.cone {
            let d2 = (c - p).length_squared();
            if d2 > r * r * 1.0001 {
                let sin2_max = r * r / d2;
                return 1.0 / (TAU * one_minus_cos_max(sin2_max));
            }
        }
        let to_light = q - p;
        let d2 = to_light.length_squared();
        let cos_light = self.facing(-to_light.normalize().dot(n));
        if cos_light <= 0.0 { 0.0 } else { self.pdf_area(n) * d2 / cos_light }
    }

    /// Radiance leaving the light toward `w_out` (unit, from the light) at a point of normal `n`.
    #[inline]
    pub fn emitted(&self, n: Vec3, w_out: Vec3) -> Rgb {
        if self.facing(w_out.dot(n)) > 0.0 { self.radiance } else { Rgb::ZERO }
    }

    /// The cosine between the emitting side and a direction leaving the light, ≤ 0 when that side does
    /// not face it.
    #[inline]
    fn facing(&self, cos: f32) -> f32 {
        if self.two_sided { cos.abs() } else { cos }
    }

    /// A world point of the light, its world normal and its area density, drawn with `u`.
    #[inline]
    fn sample_point(&self, u: Vec2) -> Option<(Vec3, Vec3, f32)> {
        let (q, n) = match (&self.shape, &self.triangles) {
            (Shape::Mesh(mesh), Some(triangles)) => {
                let (i, _, ux) = triangles.sample_discrete(u.x);
                let (b1, b2) = uniform_barycentrics(Vec2::new(ux, u.y));
                let s = mesh.surface(&PrimHit { t: 0.0, prim: i as u32, barycentric: Vec2::new(b1, b2) });
                (s.point, s.geometric_normal)
            }
            (shape, _) => sample_area(shape, u)?,
        };
        Some(match &self.transform {
            None => (q, n, self.pdf_area(n)),
            Some(t) => {
                let n = t.normal_to_world(n);
                (t.point_to_world(q), n, self.pdf_area(n))
            }
        })
    }

    /// The area density of [`AreaLight::sample_point`] at a point of world normal `n`: 1 / A_world,
    /// except for an ellipsoid, where it is 1 / (A_object J(n)).
    #[inline]
    fn pdf_area(&self, n: Vec3) -> f32 {
        match (&self.shape, &self.transform) {
            (Shape::Sphere(s), Some(t)) if self.cone.is_none() => {
                1.0 / (4.0 * PI * s.radius * s.radius * t.area_scale(n))
            }
            _ => 1.0 / self.area,
        }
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

/// Uniform barycentrics (b1, b2) on a triangle by the square-root warp (Osada et al. 2002); vertex 0's
/// weight is 1 − b1 − b2.
#[inline]
fn uniform_barycentrics(u: Vec2) -> (f32, f32) {
    let su = u.x.sqrt();
    (u.y * su, su * (1.0 - u.y))
}

/// The area of a sphere of radius `r` under the non-similar transform `t` (an ellipsoid):
/// r² ∫ J(n) dω by the midpoint rule on 256 × 512 cells of equal solid angle (uniform in cos θ and φ),
/// accurate to about 10⁻⁵ for the smooth J. Used only to weigh the light by its power.
fn ellipsoid_area(r: f32, t: &Transform) -> f32 {
    let (nz, nphi) = (256, 512);
    let mut sum = 0.0f64;
    for i in 0..nz {
        let z = 1.0 - 2.0 * (i as f32 + 0.5) / nz as f32;
        let s = (1.0 - z * z).max(0.0).sqrt();
        for j in 0..nphi {
            let phi = TAU * (j as f32 + 0.5) / nphi as f32;
            let n = Vec3::new(s * phi.cos(), s * phi.sin(), z);
            sum += f64::from(t.area_scale(t.normal_to_world(n)));
        }
    }
    (sum / f64::from(nz * nphi) * 4.0 * std::f64::consts::PI) as f32 * r * r
}

/// A point uniformly distributed over the shape's area in its own space, with the unit normal there;
/// `None` for the shapes that are not sampled this way (an infinite plane; meshes, which
/// [`AreaLight`] samples by triangle).
pub fn sample_area(shape: &Shape, u: Vec2) -> Option<(Vec3, Vec3)> {
    Some(match shape {
        Shape::Quad(q) => (q.point(u.x, u.y), q.normal()),
        Shape::Disk(d) => {
            let f = Frame::from_normal(d.normal);
            let p = square_to_concentric_disk(u) * d.radius;
            (d.center + f.s * p.x + f.t * p.y, d.normal)
        }
        Shape::Triangle(t) => {
            let (b1, b2) = uniform_barycentrics(u);
            let [a, b, c] = t.vertices;
            (a * (1.0 - b1 - b2) + b * b1 + c * b2, t.normal())
        }
        Shape::Sphere(s) => {
            let n = square_to_uniform_sphere(u);
            (s.center + s.radius * n, n)
        }
        Shape::Plane(_) | Shape::Mesh(_) => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Disk, Quad, Sphere, Triangle};
    use crate::sampling::SampleStream;

    fn square_light() -> AreaLight {
        AreaLight::new(
            Shape::Quad(Quad::new(Vec3::new(-1.0, 1.0, -1.0), Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 2.0))),
            None,
            Rgb::ONE,
            1,
            false,
        )
        .unwrap()
    }

    /// Irradiance at the centre below a square light of side 2 at height 1, against the closed form for
    /// a rectangle seen from a point on its axis (the form factor of Howell's catalogue, B-3).
    #[test]
    fn quad_irradiance_matches_the_closed_form() {
        let light = square_light();
        assert!(sample_area(&light.shape, Vec2::ZERO).unwrap().1.y < 0.0, "the light faces down");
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
            let light = AreaLight::new(
                Shape::Sphere(Sphere { center: Vec3::new(0.0, d, 0.0), radius: r }),
                None,
                Rgb::ONE,
                1,
                false,
            )
            .unwrap();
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
                let (p, normal) = sample_area(&shape, s.next_2d()).unwrap();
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

    fn transform(scale: Vec3, degrees: f32, translate: Vec3) -> Transform {
        let m = glam::Affine3A::from_scale_rotation_translation(
            scale,
            glam::Quat::from_axis_angle(Vec3::new(1.0, 2.0, 3.0).normalize(), degrees.to_radians()),
            translate,
        );
        Transform::new(m).unwrap()
    }

    /// The solid angle a convex emitter subtends from `p`, two ways: E[1/pdf] over light samples (each
    /// facing point of a convex shape is visible), and the fraction of uniform directions whose rays hit
    /// the shape, times 4π; the densities also match `pdf_li` at every sample.
    fn check_solid_angle(light: &AreaLight, p: Vec3) {
        let mut s = SampleStream::new(11, 12, 13);
        let n = 200_000;
        let (mut sum, mut missed) = (0.0f64, 0);
        for _ in 0..n {
            let Some(ls) = light.sample_li(p, s.next_2d()) else { continue };
            // The sampled point and its normal, found again by a ray.
            let ray = crate::geometry::Ray { origin: p, dir: ls.wi };
            let object = crate::scene::Object {
                shape: light.shape.clone(),
                transform: light.transform,
                material: 0,
                light: None,
            };
            sum += 1.0 / f64::from(ls.pdf);
            // A grazing sample on the silhouette can be missed by its ray through rounding; rarely.
            let Some(hit) = object.intersect(&ray, f32::INFINITY) else {
                missed += 1;
                continue;
            };
            assert!((hit.t - ls.distance).abs() < 1e-3 * ls.distance, "{} vs {}", hit.t, ls.distance);
            let surface = object.surface(&ray, &hit, false);
            let pdf = light.pdf_li(p, surface.point, surface.geometric_normal);
            // Rounding in the hit point moves the normal, which weighs 1/cos: grazing samples
            // (cos < 0.05) are not compared; on a mesh the ray may find the neighbour of the sampled
            // triangle at a shared edge.
            let cos = -ls.wi.dot(surface.geometric_normal);
            assert!(
                (pdf - ls.pdf).abs() < 2e-3 * ls.pdf || cos < 0.05 || matches!(light.shape, Shape::Mesh(_)),
                "{:?} {:?}: pdf_li {pdf} vs sample {}, cos {cos}, t {} vs {}, point {} normal {}",
                light.shape,
                light.transform,
                ls.pdf,
                hit.t,
                ls.distance,
                surface.point,
                surface.geometric_normal
            );
        }
        assert!(missed < n / 2000, "{missed} samples off the shape");
        let by_sampling = sum / f64::from(n);
        let mut hits = 0u32;
        let m = 400_000;
        for _ in 0..m {
            let dir = square_to_uniform_sphere(s.next_2d());
            let object = crate::scene::Object {
                shape: light.shape.clone(),
                transform: light.transform,
                material: 0,
                light: None,
            };
            let ray = crate::geometry::Ray { origin: p, dir };
            // Only the emitting side counts.
            if let Some(hit) = object.intersect(&ray, f32::INFINITY)
                && object.surface(&ray, &hit, false).geometric_normal.dot(dir) < 0.0
            {
                hits += 1;
            }
        }
        let by_rays = f64::from(hits) / f64::from(m) * 4.0 * std::f64::consts::PI;
        // The ray count is binomial: 4 standard deviations.
        let sd = 4.0 * std::f64::consts::PI * (f64::from(hits) * (1.0 - f64::from(hits) / f64::from(m))).sqrt()
            / f64::from(m);
        assert!(
            (by_sampling - by_rays).abs() < 4.0 * sd + 2e-3 * by_rays,
            "{:?}: {by_sampling} vs {by_rays} ± {sd}",
            light.shape
        );
    }

    #[test]
    fn transformed_and_mesh_lights_sample_their_solid_angle() {
        let p = Vec3::new(0.3, -2.0, 0.4);
        let place = transform(Vec3::new(2.0, 0.5, 1.0), 40.0, Vec3::new(0.0, 1.0, 0.0));
        let shapes = [
            Shape::Sphere(Sphere { center: Vec3::new(0.1, 0.0, 0.2), radius: 0.7 }),
            Shape::Disk(Disk { center: Vec3::ZERO, normal: Vec3::new(0.2, -1.0, 0.1).normalize(), radius: 0.8 }),
            Shape::Mesh(std::sync::Arc::new(
                crate::geometry::Mesh::new(crate::geometry::mesh::generate::icosphere(2)).unwrap(),
            )),
        ];
        for shape in shapes {
            for t in [Some(place), None] {
                let light = AreaLight::new(shape.clone(), t, Rgb::ONE, 1, false).unwrap();
                check_solid_angle(&light, p);
            }
        }
        // A similarity keeps cone sampling of the world sphere.
        let similar = transform(Vec3::splat(0.5), 70.0, Vec3::new(0.0, 1.0, 0.0));
        let sphere =
            AreaLight::new(Shape::Sphere(Sphere { center: Vec3::X, radius: 1.0 }), Some(similar), Rgb::ONE, 1, false)
                .unwrap();
        assert!(sphere.cone.is_some());
        assert!((sphere.area() - PI).abs() < 1e-5);
        check_solid_angle(&sphere, p);
    }

    /// A prolate spheroid (semi-axes a, a, c > a) has area 2π a² (1 + c/(a e) asin e), e = √(1 − a²/c²).
    #[test]
    fn ellipsoid_area_matches_the_spheroid_closed_form() {
        let (a, c) = (0.6f64, 1.5f64);
        let t = Transform::new(glam::Affine3A::from_scale(Vec3::new(0.6, 0.6, 1.5))).unwrap();
        let e = (1.0 - a * a / (c * c)).sqrt();
        let exact = 2.0 * std::f64::consts::PI * a * a * (1.0 + c / (a * e) * e.asin());
        let light =
            AreaLight::new(Shape::Sphere(Sphere { center: Vec3::ZERO, radius: 1.0 }), Some(t), Rgb::ONE, 1, false)
                .unwrap();
        assert!(light.cone.is_none());
        assert!((f64::from(light.area()) - exact).abs() < 1e-4 * exact, "{} vs {exact}", light.area());
    }

    /// The power of a mesh emitter is π L A, its area the sum of its transformed triangles'; two-sided
    /// doubles it.
    #[test]
    fn mesh_power_is_pi_radiance_area() {
        let cube = std::sync::Arc::new(crate::geometry::Mesh::new(crate::geometry::mesh::generate::cube()).unwrap());
        let t = Transform::new(glam::Affine3A::from_scale(Vec3::new(2.0, 1.0, 0.5))).unwrap();
        // Box of sides 4, 2, 1: area 2 (4·2 + 4·1 + 2·1) = 28.
        let l = Rgb::new(1.0, 2.0, 3.0);
        let light = AreaLight::new(Shape::Mesh(cube.clone()), Some(t), l, 1, false).unwrap();
        assert!((light.area() - 28.0).abs() < 1e-4);
        assert!((light.power() - l * PI * 28.0).abs().max_element() < 1e-3);
        let two = AreaLight::new(Shape::Mesh(cube), Some(t), l, 1, true).unwrap();
        assert!((two.power() - 2.0 * light.power()).abs().max_element() < 1e-3);
        assert!(
            AreaLight::new(
                Shape::Plane(crate::geometry::Plane { point: Vec3::ZERO, normal: Vec3::Y }),
                None,
                l,
                1,
                false
            )
            .is_none()
        );
    }

    #[test]
    fn two_sided_lights_emit_and_sample_both_ways() {
        let mut light = square_light();
        light.two_sided = true;
        assert_eq!(light.emitted(-Vec3::Y, Vec3::Y), Rgb::ONE);
        let above = light.sample_li(Vec3::new(0.0, 2.0, 0.0), Vec2::splat(0.5)).unwrap();
        let below = light.sample_li(Vec3::ZERO, Vec2::splat(0.5)).unwrap();
        assert!((above.pdf - below.pdf).abs() < 1e-6 * below.pdf);
    }
}

/// An untransformed quad light, for sampling lane-wise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuadEmitter {
    corner: Vec3,
    edge_u: Vec3,
    edge_v: Vec3,
    normal: Vec3,
    pdf_area: f32,
    radiance: Rgb,
    two_sided: bool,
}

/// Light samples lane-wise.
#[derive(Clone, Copy, Debug, Default)]
pub struct LaneLightSamples {
    /// The lanes with a sample ([`AreaLight::sample_li`] returned one).
    pub exists: Mask,
    /// Unit directions toward the light.
    pub wi: Vec3s,
    /// Distances to the sampled points.
    pub distance: F32s,
    /// Radiance arriving from them.
    pub radiance: Vec3s,
    /// Solid-angle densities.
    pub pdf: F32s,
}

impl QuadEmitter {
    /// [`AreaLight::sample_li`] from the points `p` with the numbers `(ux, uy)`, lane by lane: the same
    /// values bit for bit.
    #[inline(always)]
    pub fn sample_li_lanes(&self, p: Vec3s, ux: F32s, uy: F32s) -> LaneLightSamples {
        // Quad::point, then sample_li's steps.
        let q = Vec3s::splat(self.corner) + Vec3s::splat(self.edge_u) * ux + Vec3s::splat(self.edge_v) * uy;
        let to_light = q - p;
        let d2 = to_light.dot(to_light);
        let distance = d2.sqrt();
        let wi = to_light / distance;
        let cos = -wi.dot1(self.normal);
        let cos_light = if self.two_sided { cos.abs() } else { cos };
        let exists = d2.simd_ne(F32s::ZERO) & cos_light.simd_gt(F32s::ZERO) & splat_mask(self.pdf_area > 0.0);
        LaneLightSamples {
            exists,
            wi,
            distance,
            radiance: Vec3s::splat(self.radiance),
            pdf: F32s::splat(self.pdf_area) * d2 / cos_light,
        }
    }
}
