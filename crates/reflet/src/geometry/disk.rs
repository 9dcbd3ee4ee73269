//! Disk: the points of a plane within `radius` of `center`.

use super::Ray;
use glam::Vec3;

/// A flat disk.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disk {
    /// Centre.
    pub center: Vec3,
    /// Unit normal.
    pub normal: Vec3,
    /// Radius, > 0.
    pub radius: f32,
}

impl Disk {
    /// Plane hit within the radius.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<f32> {
        let denom = ray.dir.dot(self.normal);
        if denom == 0.0 {
            return None;
        }
        let t = (self.center - ray.origin).dot(self.normal) / denom;
        if !(t > 0.0 && t < t_max) {
            return None;
        }
        ((ray.at(t) - self.center).length_squared() <= self.radius * self.radius).then_some(t)
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Shape, test_util::hit};
    use super::*;

    #[test]
    fn hits_within_radius_only() {
        let d = Shape::Disk(Disk { center: Vec3::new(0.0, 0.0, 4.0), normal: -Vec3::Z, radius: 1.0 });
        assert!((hit(&d, Vec3::ZERO, Vec3::Z).unwrap() - 4.0).abs() < 1e-6);
        assert!(hit(&d, Vec3::ZERO, Vec3::new(0.99, 0.0, 4.0)).is_some());
        assert!(hit(&d, Vec3::ZERO, Vec3::new(0.71, 0.71, 4.0)).is_none());
        assert!(hit(&d, Vec3::new(0.0, 0.0, 8.0), -Vec3::Z).is_some()); // from behind
    }
}
