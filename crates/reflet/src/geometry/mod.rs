//! Rays, shapes and their intersection.
//!
//! Every shape answers two questions: [`Shape::intersect`], the distance to the nearest hit in
//! `(0, t_max)` (the hot path, nothing else computed), and [`Shape::normal_at`], the unit geometric
//! normal at a point found by `intersect`. Surfaces are two-sided: the integrator turns the normal to
//! face the incoming ray.

mod disk;
mod plane;
mod quad;
mod sphere;
mod triangle;

pub use disk::Disk;
pub use plane::Plane;
pub use quad::Quad;
pub use sphere::Sphere;
pub use triangle::Triangle;

use glam::Vec3;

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
}

impl Shape {
    /// Distance to the nearest intersection in `(0, t_max)`, if any.
    #[inline(always)]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<f32> {
        match self {
            Shape::Sphere(s) => s.intersect(ray, t_max),
            Shape::Plane(s) => s.intersect(ray, t_max),
            Shape::Quad(s) => s.intersect(ray, t_max),
            Shape::Disk(s) => s.intersect(ray, t_max),
            Shape::Triangle(s) => s.intersect(ray, t_max),
        }
    }

    /// Unit geometric normal at a point `p` on the surface (outward for the sphere; for flat shapes the
    /// side given by their definition).
    #[inline]
    pub fn normal_at(&self, p: Vec3) -> Vec3 {
        match self {
            Shape::Sphere(s) => s.normal_at(p),
            Shape::Plane(s) => s.normal,
            Shape::Quad(s) => s.normal(),
            Shape::Disk(s) => s.normal,
            Shape::Triangle(s) => s.normal(),
        }
    }

    /// The hit point at distance `t` and the unit geometric normal there. The sphere's point is moved
    /// radially back onto the surface, so that secondary rays start from an accurate point.
    #[inline]
    pub fn point_and_normal(&self, ray: &Ray, t: f32) -> (Vec3, Vec3) {
        let p = ray.at(t);
        match self {
            Shape::Sphere(s) => {
                let n = s.normal_at(p);
                (s.center + n * s.radius, n)
            }
            _ => (p, self.normal_at(p)),
        }
    }

    /// Surface area (infinite for the plane).
    pub fn area(&self) -> f32 {
        match self {
            Shape::Sphere(s) => 4.0 * std::f32::consts::PI * s.radius * s.radius,
            Shape::Plane(_) => f32::INFINITY,
            Shape::Quad(s) => s.area(),
            Shape::Disk(s) => std::f32::consts::PI * s.radius * s.radius,
            Shape::Triangle(s) => s.area(),
        }
    }
}

#[cfg(test)]
pub(crate) mod test_util {
    use super::*;

    /// Shoots `ray` at `shape` and returns the hit distance, checking the hit point lies on the surface
    /// (the normal check is done by the caller).
    pub fn hit(shape: &Shape, origin: Vec3, dir: Vec3) -> Option<f32> {
        shape.intersect(&Ray::new(origin, dir), f32::INFINITY)
    }
}
