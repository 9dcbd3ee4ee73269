//! The perspective pinhole camera.

use crate::geometry::Ray;
use crate::geometry::packet::Rays;
use crate::simd::{F32s, Vec3s};
use glam::{Vec2, Vec3};

/// A pinhole camera at `position` looking at `look_at`, with vertical field of view `fov_y`.
///
/// Image coordinates: x to the right, y down, in pixels; the right of the image is
/// `forward × up`, so with y up and the camera looking along +z the image's right is −x, as a
/// right-handed world seen from that camera is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    position: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    /// tan(fov_y / 2).
    tan_half_fov: f32,
    width: f32,
    height: f32,
}

impl Camera {
    /// A camera for a `width × height` image; `up` must not be parallel to the view direction, and
    /// `fov_y_degrees` lies in (0, 180). The scene builder checks both.
    pub fn new(position: Vec3, look_at: Vec3, up: Vec3, fov_y_degrees: f32, width: u32, height: u32) -> Self {
        let forward = (look_at - position).normalize();
        let right = forward.cross(up).normalize();
        let up = right.cross(forward);
        Camera {
            position,
            forward,
            right,
            up,
            tan_half_fov: (0.5 * fov_y_degrees.to_radians()).tan(),
            width: width as f32,
            height: height as f32,
        }
    }

    /// The primary ray through image position `film` (in pixels, (0, 0) the top-left corner).
    #[inline]
    pub fn generate_ray(&self, film: Vec2) -> Ray {
        Ray::new(self.position, self.direction(film))
    }

    /// [`Camera::generate_ray`] for a packet of image positions, `(x, y)` lane by lane: the same rays bit
    /// for bit.
    #[inline(always)]
    pub fn generate_rays(&self, x: F32s, y: F32s) -> Rays {
        // Camera::direction's operations, in its order.
        let aspect = self.width / self.height;
        let sx = ((F32s::splat(2.0) * x / self.width - 1.0) * self.tan_half_fov) * aspect;
        let sy = (F32s::ONE - F32s::splat(2.0) * y / self.height) * self.tan_half_fov;
        let dir = (Vec3s::splat(self.forward) + Vec3s::splat(self.right) * sx) + Vec3s::splat(self.up) * sy;
        Rays { origin: Vec3s::splat(self.position), dir: dir.normalize() }
    }

    /// The unnormalised direction through image position `film`.
    #[inline(always)]
    fn direction(&self, film: Vec2) -> Vec3 {
        let aspect = self.width / self.height;
        let x = (2.0 * film.x / self.width - 1.0) * self.tan_half_fov * aspect;
        let y = (1.0 - 2.0 * film.y / self.height) * self.tan_half_fov;
        self.forward + x * self.right + y * self.up
    }

    /// Where the camera is.
    pub fn position(&self) -> Vec3 {
        self.position
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corner_rays_span_the_field_of_view() {
        let cam = Camera::new(Vec3::ZERO, Vec3::Z, Vec3::Y, 60.0, 600, 400);
        let centre = cam.generate_ray(Vec2::new(300.0, 200.0));
        assert!((centre.dir - Vec3::Z).length() < 1e-6);
        // Top edge middle: 30° above the axis.
        let top = cam.generate_ray(Vec2::new(300.0, 0.0));
        assert!((top.dir.dot(Vec3::Z).acos().to_degrees() - 30.0).abs() < 1e-4);
        assert!(top.dir.y > 0.0);
        // Corner: horizontal half-angle atan(tan 30° · 1.5).
        let corner = cam.generate_ray(Vec2::new(600.0, 400.0));
        let t = 30f32.to_radians().tan();
        let expected = Vec3::new(-t * 1.5, -t, 1.0).normalize();
        assert!((corner.dir - expected).length() < 1e-6, "{}", corner.dir);
    }

    #[test]
    fn looks_where_it_is_told() {
        let cam = Camera::new(Vec3::new(1.0, 2.0, 3.0), Vec3::new(1.0, 2.0, -7.0), Vec3::Y, 45.0, 100, 100);
        let r = cam.generate_ray(Vec2::new(50.0, 50.0));
        assert!((r.dir + Vec3::Z).length() < 1e-6);
        assert_eq!(r.origin, Vec3::new(1.0, 2.0, 3.0));
        // Looking along −z with y up, the image's right is +x.
        assert!(cam.generate_ray(Vec2::new(100.0, 50.0)).dir.x > 0.0);
    }
}
