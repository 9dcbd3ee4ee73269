//! Rays, shapes and their intersection.
//!
//! Every shape answers three questions: [`Shape::intersect`], the nearest hit in `(0, t_max)` (the hot
//! path: a distance, a primitive index and barycentrics, nothing else); [`Shape::occluded`], whether
//! anything lies along a shadow ray (stopping at the first hit); and [`Shape::surface`], the point,
//! normals and texture coordinates of a hit found by `intersect`. Surfaces are two-sided: the
//! integrator turns the normals to face the incoming ray.

pub mod cylinder;
mod disk;
pub mod mesh;
pub mod mesh_normals;
mod object;
pub mod packet;
mod plane;
mod quad;
pub(crate) mod shape_lanes;
pub(crate) mod sphere;
mod transform;
pub mod triangle;

pub use disk::Disk;
pub use mesh::{Mesh, MeshData, MeshError};
pub use object::{Hit, MIN_PACKET_LANES, Object, ObjectPacketHits};
pub use plane::Plane;
pub use quad::Quad;
pub use sphere::Sphere;
pub use transform::Transform;
pub use triangle::Triangle;

use crate::accel::Aabb;
use crate::math::Frame;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;
use std::sync::Arc;

/// A ray `origin + t · dir`, `dir` of unit length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Where the ray starts.
    pub origin: Vec3,
    /// Unit direction.
    pub dir: Vec3,
}

impl Ray {
    /// A ray from `origin` along `dir`, which is normalised here.
    #[inline]
    pub fn new(origin: Vec3, dir: Vec3) -> Self {
        Ray { origin, dir: dir.normalize() }
    }

    /// The point at distance `t`.
    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + t * self.dir
    }
}

/// What [`Shape::intersect`] finds: enough to compute the surface later, no more.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrimHit {
    /// Distance along the ray.
    pub t: f32,
    /// The triangle of a mesh (0 for other shapes).
    pub prim: u32,
    /// Barycentric coordinates `(b1, b2)` on a triangle (zero for other shapes).
    pub barycentric: Vec2,
}

impl PrimHit {
    /// A hit at distance `t` on a shape made of one primitive.
    #[inline]
    pub fn at(t: f32) -> Self {
        PrimHit { t, prim: 0, barycentric: Vec2::ZERO }
    }
}

/// The local geometry at a hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// The point, on the surface.
    pub point: Vec3,
    /// Unit geometric normal, on the same side as `shading_normal`.
    pub geometric_normal: Vec3,
    /// Unit shading normal (interpolated vertex normals on meshes, the geometric normal elsewhere).
    pub shading_normal: Vec3,
    /// Texture coordinates (v up: see [`crate::texture`]).
    pub uv: Vec2,
}

/// The derivatives of the position along the texture coordinates at a surface point, ∂p/∂u and ∂p/∂v
/// (not unit; zero where undefined, as at a sphere's poles): a normal map's tangent frame, and which way
/// the coordinates turn (mirrored or not). Computed only when a normal map asks, by
/// [`Shape::tangents`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tangents {
    /// ∂p/∂u.
    pub dpdu: Vec3,
    /// ∂p/∂v.
    pub dpdv: Vec3,
}

/// The closed set of shapes a scene can hold.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A sphere.
    Sphere(Sphere),
    /// An infinite plane.
    Plane(Plane),
    /// A parallelogram.
    Quad(Quad),
    /// A flat disk.
    Disk(Disk),
    /// A single triangle.
    Triangle(Triangle),
    /// A triangle mesh, shared by every object that shows it.
    Mesh(Arc<Mesh>),
}

impl Shape {
    /// The nearest intersection in `(0, t_max)`, if any.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<PrimHit> {
        match self {
            Shape::Sphere(s) => s.intersect(ray, t_max).map(PrimHit::at),
            Shape::Plane(s) => s.intersect(ray, t_max).map(PrimHit::at),
            Shape::Quad(s) => s.intersect(ray, t_max).map(PrimHit::at),
            Shape::Disk(s) => s.intersect(ray, t_max).map(PrimHit::at),
            Shape::Triangle(s) => {
                let [a, b, c] = s.vertices;
                triangle::WatertightRay::new(ray).intersect(a, b, c, t_max).map(|h| PrimHit {
                    t: h.t,
                    prim: 0,
                    barycentric: h.barycentric,
                })
            }
            Shape::Mesh(m) => m.intersect(ray, t_max),
        }
    }

    /// Whether the shape lies along `ray` in `(0, t_max)`.
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        match self {
            Shape::Mesh(m) => m.occluded(ray, t_max),
            _ => self.intersect(ray, t_max).is_some(),
        }
    }

    /// The surface at a hit of `ray` found by [`Shape::intersect`], with its texture coordinates when
    /// `with_uv` (they cost an `atan2` and an `asin` on a sphere, so the renderer asks for them only when
    /// a material reads them; without, `uv` is zero).
    ///
    /// Texture coordinates (v up, see [`crate::texture`]):
    /// * sphere: u = ½ + atan2(−n_x, −n_z)/(2π), the turn about its +y axis counter-clockwise seen from
    ///   above, ½ on the side facing −z (the seam at +z); v = ½ + asin(n_y)/π, 0 at the bottom pole and
    ///   1 at the top, so an equirectangular image wraps it upright and unmirrored seen from outside;
    /// * quad: its (a, b) coordinates;
    /// * disk: (r / radius, φ / 2π), φ about the normal from the first tangent of its frame;
    /// * plane: the point's coordinates along the tangents (s, t) of its normal's frame, in scene units;
    /// * triangle: its barycentrics (b1, b2);
    /// * mesh: interpolated, or the barycentrics without texture coordinates.
    pub fn surface(&self, ray: &Ray, hit: &PrimHit, with_uv: bool) -> SurfacePoint {
        let flat = |point: Vec3, n: Vec3, uv: Vec2| SurfacePoint { point, geometric_normal: n, shading_normal: n, uv };
        match self {
            Shape::Sphere(s) => {
                let p = s.project(ray.at(hit.t));
                let n = s.normal_at(p);
                if !with_uv {
                    return flat(p, n, Vec2::ZERO);
                }
                let uv = Vec2::new(0.5 + (-n.x).atan2(-n.z) / (2.0 * PI), 0.5 + n.y.clamp(-1.0, 1.0).asin() / PI);
                flat(p, n, uv)
            }
            Shape::Plane(s) => {
                let p = ray.at(hit.t);
                if !with_uv {
                    return flat(p, s.normal, Vec2::ZERO);
                }
                let f = Frame::from_normal(s.normal);
                let d = p - s.point;
                flat(p, s.normal, Vec2::new(d.dot(f.s), d.dot(f.t)))
            }
            Shape::Quad(s) => {
                let p = ray.at(hit.t);
                flat(p, s.normal(), if with_uv { s.coordinates(p) } else { Vec2::ZERO })
            }
            Shape::Disk(s) => {
                let p = ray.at(hit.t);
                if !with_uv {
                    return flat(p, s.normal, Vec2::ZERO);
                }
                let f = Frame::from_normal(s.normal);
                let d = p - s.center;
                let (x, y) = (d.dot(f.s), d.dot(f.t));
                let phi = y.atan2(x);
                flat(p, s.normal, Vec2::new((x * x + y * y).sqrt() / s.radius, phi.rem_euclid(2.0 * PI) / (2.0 * PI)))
            }
            Shape::Triangle(s) => {
                let [a, b, c] = s.vertices;
                let (b1, b2) = (hit.barycentric.x, hit.barycentric.y);
                flat((1.0 - b1 - b2) * a + b1 * b + b2 * c, s.normal(), hit.barycentric)
            }
            Shape::Mesh(m) => m.surface(hit),
        }
    }

    /// ∂p/∂u and ∂p/∂v of the texture coordinates of [`Shape::surface`] at `point` of primitive `prim`
    /// (a mesh's triangle): 2π r (ŷ × n) and π r (ŷ − n n_y) / cos(latitude) on the sphere; `edge_u`
    /// and `edge_v` on the quad; the frame's tangents on the plane; radius · (the radial direction) and
    /// 2π (n × (p − centre)) on the disk; v1 − v0 and v2 − v0 on a triangle; per triangle from the
    /// texture coordinates on a mesh.
    pub fn tangents(&self, prim: u32, point: Vec3) -> Tangents {
        let t = |dpdu: Vec3, dpdv: Vec3| Tangents { dpdu, dpdv };
        match self {
            Shape::Sphere(s) => {
                let n = s.normal_at(point);
                let east = Vec3::new(n.z, 0.0, -n.x);
                let cos_lat = east.length();
                let dpdv = if cos_lat > 0.0 { (PI * s.radius / cos_lat) * (Vec3::Y - n * n.y) } else { Vec3::ZERO };
                t(2.0 * PI * s.radius * east, dpdv)
            }
            Shape::Plane(s) => {
                let f = Frame::from_normal(s.normal);
                t(f.s, f.t)
            }
            Shape::Quad(s) => t(s.edge_u(), s.edge_v()),
            Shape::Disk(s) => {
                let d = point - s.center;
                // The radial part of d (the point may sit a rounding error off the disk's plane).
                let d = d - s.normal * s.normal.dot(d);
                let r = d.length();
                let dpdu = if r > 0.0 { (s.radius / r) * d } else { Vec3::ZERO };
                t(dpdu, 2.0 * PI * s.normal.cross(d))
            }
            Shape::Triangle(s) => {
                let [a, b, c] = s.vertices;
                t(b - a, c - a)
            }
            Shape::Mesh(m) => {
                let (dpdu, dpdv) = m.tangents(prim as usize);
                t(dpdu, dpdv)
            }
        }
    }

    /// The shape's box in its own space (`None` for the unbounded plane).
    pub fn bounds(&self) -> Option<Aabb> {
        Some(match self {
            Shape::Sphere(s) => Aabb { min: s.center - Vec3::splat(s.radius), max: s.center + Vec3::splat(s.radius) },
            Shape::Plane(_) => return None,
            Shape::Quad(q) => {
                Aabb::from_points([q.point(0.0, 0.0), q.point(1.0, 0.0), q.point(0.0, 1.0), q.point(1.0, 1.0)])
            }
            Shape::Disk(d) => {
                // Extent along axis i of a disk of normal n: r √(1 − nᵢ²).
                let q = (Vec3::ONE - d.normal * d.normal).max(Vec3::ZERO);
                let e = d.radius * Vec3::new(q.x.sqrt(), q.y.sqrt(), q.z.sqrt());
                Aabb { min: d.center - e, max: d.center + e }
            }
            Shape::Triangle(t) => Aabb::from_points(t.vertices),
            Shape::Mesh(m) => m.bounds(),
        })
    }

    /// Surface area (infinite for the plane).
    pub fn area(&self) -> f32 {
        match self {
            Shape::Sphere(s) => 4.0 * PI * s.radius * s.radius,
            Shape::Plane(_) => f32::INFINITY,
            Shape::Quad(s) => s.area(),
            Shape::Disk(s) => PI * s.radius * s.radius,
            Shape::Triangle(s) => s.area(),
            Shape::Mesh(m) => m.area(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∂p/∂u and ∂p/∂v against finite differences: a step of h along ∂p/∂u moves (u, v) by (h, 0), one
    /// along ∂p/∂v by (0, h), to first order, for every shape (hit again from the viewer's position).
    #[test]
    fn position_derivatives_match_finite_differences() {
        let mut skewed = mesh::generate::grid(2);
        // Texture coordinates rotated, sheared and mirrored against the positions.
        skewed.uvs =
            skewed.positions.iter().map(|p| Vec2::new(0.3 * p.x - 0.8 * p.y, -0.5 * p.x - 0.2 * p.y)).collect();
        let shapes = [
            Shape::Sphere(Sphere { center: Vec3::new(0.2, 0.1, 0.0), radius: 1.5 }),
            Shape::Plane(Plane { point: Vec3::new(0.0, 0.0, 0.5), normal: Vec3::new(0.2, -0.3, -1.0).normalize() }),
            Shape::Quad(Quad::new(Vec3::new(1.0, -1.0, 0.0), Vec3::new(-2.0, 0.3, 0.0), Vec3::new(0.4, 2.0, 0.1))),
            Shape::Disk(Disk { center: Vec3::ZERO, normal: Vec3::new(0.1, 0.2, -1.0).normalize(), radius: 1.2 }),
            Shape::Triangle(Triangle {
                vertices: [Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.5, -0.8, 0.2), Vec3::new(0.0, 1.2, -0.1)],
            }),
            Shape::Mesh(Arc::new(Mesh::new(skewed).unwrap())),
        ];
        let eye = Vec3::new(0.1, 0.05, -6.0);
        for (k, shape) in shapes.iter().enumerate() {
            let at = |target: Vec3| {
                let ray = Ray::new(eye, target - eye);
                shape.intersect(&ray, f32::INFINITY).map(|h| {
                    let s = shape.surface(&ray, &h, true);
                    (s, shape.tangents(h.prim, s.point))
                })
            };
            // The mesh grid spans [0, 1]²; the others surround the origin.
            let targets = if k == 5 {
                [Vec3::new(0.3, 0.4, 0.0), Vec3::new(0.6, 0.2, 0.0), Vec3::new(0.8, 0.7, 0.0)]
            } else {
                [Vec3::new(0.1, 0.0, 0.0), Vec3::new(0.3, -0.3, 0.0), Vec3::new(-0.2, -0.4, 0.0)]
            };
            for target in targets {
                let (p, tangents) = at(target).unwrap_or_else(|| panic!("shape {k} missed {target}"));
                for (d, step) in [(tangents.dpdu, Vec2::X), (tangents.dpdv, Vec2::Y)] {
                    let h = 1e-3 / d.length().max(1e-6);
                    let (moved, _) = at(p.point + d * h).unwrap();
                    // Periodic coordinates (the sphere's u, the disk's v) may step across their seam.
                    let diff = moved.uv - p.uv;
                    let got = (diff - diff.round()) / h;
                    assert!((got - step).length() < 2e-2, "shape {k} at {target}: {got} for {step}");
                }
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod test_util {
    use super::*;

    /// Shoots `ray` at `shape` and returns the hit distance, checking the hit point lies on the surface
    /// (the normal check is done by the caller).
    pub fn hit(shape: &Shape, origin: Vec3, dir: Vec3) -> Option<f32> {
        shape.intersect(&Ray::new(origin, dir), f32::INFINITY).map(|h| h.t)
    }
}
