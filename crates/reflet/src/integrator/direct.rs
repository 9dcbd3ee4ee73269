//! The direct-lighting integrator of the seed: the first surface a camera ray meets, lit by every light
//! through one shadow ray per light sample; rays that leave the scene see the background colour, which
//! lights nothing.
//!
//! L = Le + Σ_lights (1/N) Σ_samples f(wo, wi) · (Li / pdf) · cos θi · V

use super::Radiance;
use crate::color::Rgb;
use crate::geometry::Ray;
use crate::math::{Frame, offset_ray_origin};
use crate::sampling::SampleStream;
use crate::scene::Scene;
use glam::Vec2;

/// Shadow rays stop this fraction short of the light, so that they never hit the light's own surface.
const SHADOW_EPSILON: f32 = 1e-4;

/// Radiance along a camera ray.
pub fn li(scene: &Scene, ray: &Ray, sampler: &mut SampleStream) -> Radiance {
    let mut rays = 1;
    let Some(hit) = scene.intersect(ray, f32::INFINITY) else {
        return Radiance { value: scene.escaped(ray.dir), rays };
    };
    let object = &scene.objects[hit.object as usize];
    let wo_world = -ray.dir;
    // Two-sided surfaces: the normals are turned toward the viewer, together, so the shading normal
    // stays on the geometric normal's side.
    let shading = scene.shading(&hit);
    let (ng, ns) =
        if hit.normal.dot(wo_world) < 0.0 { (-hit.normal, -shading.normal) } else { (hit.normal, shading.normal) };
    let mut value = Rgb::ZERO;
    if let Some(light) = object.light {
        value += scene.emitted(light, hit.normal, wo_world);
    }
    // The BSDF works in the shading frame; offsets and leak tests use the geometric normal.
    let frame = Frame::from_normal(ns);
    let wo = frame.to_local(wo_world);
    let bsdf = shading.bsdf;
    let origin = offset_ray_origin(hit.point, ng);
    // f · (Li / pdf) · cos θi for one light sample, if the light is visible.
    let mut light_sample = |light: &crate::light::Light, u: Vec2| -> Rgb {
        let Some(sample) = light.sample_li(hit.point, u) else { return Rgb::ZERO };
        // A light below the geometric surface would leak through it, whatever the shading normal says.
        if sample.wi.dot(ng) <= 0.0 {
            return Rgb::ZERO;
        }
        let wi = frame.to_local(sample.wi);
        let cos_i = wi.z;
        if cos_i <= 0.0 {
            return Rgb::ZERO;
        }
        let f = bsdf.eval(wo, wi);
        if f == Rgb::ZERO {
            return Rgb::ZERO;
        }
        rays += 1;
        let shadow = Ray { origin, dir: sample.wi };
        if scene.occluded(&shadow, sample.distance * (1.0 - SHADOW_EPSILON)) {
            return Rgb::ZERO;
        }
        f * sample.contribution() * cos_i
    };
    for light in &scene.lights {
        if light.is_delta() {
            value += light_sample(light, Vec2::ZERO);
        } else {
            let count = light.sample_count();
            let sum: Rgb = (0..count).map(|_| light_sample(light, sampler.next_2d())).sum();
            value += sum / count as f32;
        }
    }
    Radiance { value, rays }
}
