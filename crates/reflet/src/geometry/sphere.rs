//! Sphere: `|p − center| = radius`.

use super::Ray;
use crate::real::{Real, Vector};
use glam::Vec3;

/// A sphere given by its centre and radius (> 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    /// Centre.
    pub center: Vec3,
    /// Radius, > 0.
    pub radius: f32,
}

impl Sphere {
    /// Nearest root of `|o + t d − c|² = r²` in `(0, t_max)` ([`sphere_distance`]).
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<f32> {
        let t = sphere_distance(self.center, self.radius * self.radius, ray.origin, ray.dir, t_max);
        (t != f32::INFINITY).then_some(t)
    }

    /// `p` moved radially onto the sphere.
    #[inline]
    pub fn project(&self, p: Vec3) -> Vec3 {
        project(self.center, self.radius, p)
    }

    /// Outward unit normal at `p`.
    #[inline]
    pub fn normal_at(&self, p: Vec3) -> Vec3 {
        (p - self.center).normalize()
    }
}

/// The distance along the ray `origin + t dir` to the sphere of centre `center` and radius² `r2` when
/// it is in `(0, t_max)` (the nearest root, else the far one: rays from inside hit the far side), else
/// `f32::INFINITY`; at either width, so one formula serves single rays, packets of rays against one
/// sphere and one ray against blocks of spheres.
///
/// The discriminant is computed from the distance between the centre and the ray's line rather than
/// as `b² − c`, which cancels catastrophically for small spheres far away (Haines, Günther &
/// Akenine-Möller 2019, "Precision Improvements for Ray/Sphere Intersection", Ray Tracing Gems ch. 7).
/// No branches: the roots are ordered and chosen by selects. A negative or NaN discriminant misses;
/// so does an unused block lane's, whose r² is −∞.
#[inline(always)]
pub fn sphere_distance<V: Vector>(center: V, r2: V::R, origin: V, dir: V, t_max: V::R) -> V::R {
    let (zero, infinity) = (V::R::splat(0.0), V::R::splat(f32::INFINITY));
    let f = origin - center;
    let b = -f.dot(dir);
    let closest = f + dir * b;
    let discriminant = r2 - closest.dot(closest);
    let c = f.dot(f) - r2;
    let q = b + discriminant.max(zero).sqrt().copysign(b);
    // The roots c / q and q, both 0 when q is.
    let q_zero = q.eq(zero);
    let (t0, t1) = (V::R::select(q_zero, zero, c / q), V::R::select(q_zero, zero, q));
    let in_order = t0.le(t1);
    let (near, far) = (V::R::select(in_order, t0, t1), V::R::select(in_order, t1, t0));
    let far_or_miss = V::R::select(far.gt(zero) & far.lt(t_max), far, infinity);
    let hit = V::R::select(near.gt(zero) & near.lt(t_max), near, far_or_miss);
    V::R::select(discriminant.ge(zero), hit, infinity)
}

/// `p` moved radially onto the sphere of centre `center` and `radius`, at either width.
#[inline(always)]
pub fn project<V: Vector>(center: V, radius: V::R, p: V) -> V {
    center + (p - center) * (radius / (p - center).length())
}

#[cfg(test)]
mod tests {
    use super::super::{Shape, test_util::hit};
    use super::*;

    fn unit_sphere() -> Shape {
        Shape::Sphere(Sphere { center: Vec3::new(0.0, 0.0, 3.0), radius: 1.0 })
    }

    #[test]
    fn hits_front_misses_beside_and_behind() {
        let s = unit_sphere();
        assert!((hit(&s, Vec3::ZERO, Vec3::Z).unwrap() - 2.0).abs() < 1e-6);
        assert!(hit(&s, Vec3::ZERO, Vec3::new(0.0, 0.5, 1.0)).is_none()); // passes above
        assert!(hit(&s, Vec3::ZERO, -Vec3::Z).is_none()); // behind the origin
        assert!(hit(&s, Vec3::new(0.0, 1.01, 0.0), Vec3::Z).is_none());
    }

    #[test]
    fn inside_hits_far_side_with_outward_normal() {
        let s = unit_sphere();
        let t = hit(&s, Vec3::new(0.0, 0.0, 3.0), Vec3::X).unwrap();
        assert!((t - 1.0).abs() < 1e-6);
        let ray = Ray::new(Vec3::new(0.0, 0.0, 3.0), Vec3::X);
        let surface = s.surface(&ray, &s.intersect(&ray, f32::INFINITY).unwrap(), true);
        assert!((surface.geometric_normal - Vec3::X).length() < 1e-6);
        assert!((surface.point - Vec3::new(1.0, 0.0, 3.0)).length() < 1e-6);
    }

    #[test]
    fn grazing_ray_is_tangent() {
        let s = unit_sphere();
        // A ray at height 1 - 1e-4 still hits; at 1 + 1e-4 it misses.
        assert!(hit(&s, Vec3::new(0.0, 1.0 - 1e-4, 0.0), Vec3::Z).is_some());
        assert!(hit(&s, Vec3::new(0.0, 1.0 + 1e-4, 0.0), Vec3::Z).is_none());
    }

    #[test]
    fn small_far_sphere_is_accurate() {
        // Radius 1e-3 at distance 1e4: the naive b² − c form loses every digit here.
        let s = Shape::Sphere(Sphere { center: Vec3::new(0.0, 0.0, 1e4), radius: 1e-3 });
        let t = hit(&s, Vec3::ZERO, Vec3::Z).unwrap();
        assert!((t - (1e4 - 1e-3)).abs() < 2e-3, "t = {t}");
        assert!(hit(&s, Vec3::ZERO, Vec3::new(0.0, 5e-8, 1.0)).is_some()); // passes 5e-4 from the centre
        assert!(hit(&s, Vec3::ZERO, Vec3::new(0.0, 1.5e-7, 1.0)).is_none()); // passes 1.5e-3 from it
    }

    /// Seen from −z (the image's right is −x), the sphere shows u = ½ in front, u growing to the
    /// right, v growing upward; ∂p/∂u and ∂p/∂v point that way, and ∂p/∂u × ∂p/∂v along the normal.
    #[test]
    fn texture_coordinates_face_a_viewer_on_minus_z_upright_and_unmirrored() {
        let s = Shape::Sphere(Sphere { center: Vec3::ZERO, radius: 2.0 });
        let at = |target: Vec3| {
            let ray = Ray::new(Vec3::new(0.0, 0.0, -10.0), target - Vec3::new(0.0, 0.0, -10.0));
            let p = s.surface(&ray, &s.intersect(&ray, f32::INFINITY).unwrap(), true);
            (p, s.tangents(0, p.point))
        };
        let (front, t) = at(Vec3::ZERO);
        assert!((front.uv - glam::Vec2::new(0.5, 0.5)).length() < 1e-6, "{}", front.uv);
        let (right, _) = at(Vec3::new(-0.5, 0.0, 0.0));
        let (up, _) = at(Vec3::new(0.0, 0.5, 0.0));
        assert!(right.uv.x > 0.5 && (right.uv.y - 0.5).abs() < 1e-6, "{}", right.uv);
        assert!(up.uv.y > 0.5 && (up.uv.x - 0.5).abs() < 1e-6, "{}", up.uv);
        // The derivatives in front: 2πr along −x and πr along +y.
        assert!((t.dpdu - Vec3::new(-4.0 * std::f32::consts::PI, 0.0, 0.0)).length() < 1e-4, "{}", t.dpdu);
        assert!((t.dpdv - Vec3::new(0.0, 2.0 * std::f32::consts::PI, 0.0)).length() < 1e-4, "{}", t.dpdv);
        for target in [Vec3::new(-0.5, 0.0, 0.0), Vec3::new(0.0, 0.5, 0.0), Vec3::new(0.7, -1.1, 0.0)] {
            let (p, t) = at(target);
            assert!(t.dpdu.cross(t.dpdv).normalize().dot(p.geometric_normal) > 0.999);
        }
    }

    #[test]
    fn t_max_bounds_the_search() {
        let s = unit_sphere();
        assert!(s.intersect(&Ray::new(Vec3::ZERO, Vec3::Z), 1.5).is_none());
        assert!(s.intersect(&Ray::new(Vec3::ZERO, Vec3::Z), 2.5).is_some());
    }
}
