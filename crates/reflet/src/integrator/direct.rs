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

/// Shadow rays stop this fraction short of the light, so that they never hit the light's own surface.
const SHADOW_EPSILON: f32 = 1e-4;

/// Radiance along a camera ray.
pub fn li(scene: &Scene, ray: &Ray, sampler: &mut SampleStream) -> Radiance {
    let mut rays = 1;
    let Some(hit) = scene.intersect(ray, f32::INFINITY) else {
        return Radiance { value: scene.background, rays };
    };
    let object = &scene.objects[hit.object as usize];
    let wo_world = -ray.dir;
    // Two-sided surfaces: the normals are turned toward the viewer, together, so the shading normal
    // stays on the geometric normal's side.
    let (ng, ns) = if hit.normal.dot(wo_world) < 0.0 {
        (-hit.normal, -hit.shading_normal)
    } else {
        (hit.normal, hit.shading_normal)
    };
    let mut value = Rgb::ZERO;
    if let Some(light) = object.light {
        value += scene.emitted(light, wo_world);
    }
    // The BSDF works in the shading frame; offsets and leak tests use the geometric normal.
    let frame = Frame::from_normal(ns);
    let wo = frame.to_local(wo_world);
    let bsdf = scene.materials[object.material as usize].bsdf_at();
    let origin = offset_ray_origin(hit.point, ng);
    for light in &scene.lights {
        let count = light.sample_count();
        let mut sum = Rgb::ZERO;
        for _ in 0..count {
            let u = if light.is_delta() { glam::Vec2::ZERO } else { sampler.next_2d() };
            let Some(sample) = light.sample_li(hit.point, u) else { continue };
            // A light below the geometric surface would leak through it, whatever the shading normal says.
            if sample.wi.dot(ng) <= 0.0 {
                continue;
            }
            let wi = frame.to_local(sample.wi);
            let cos_i = wi.z;
            if cos_i <= 0.0 {
                continue;
            }
            let f = bsdf.eval(wo, wi);
            if f == Rgb::ZERO {
                continue;
            }
            rays += 1;
            let shadow = Ray { origin, dir: sample.wi };
            if !scene.occluded(&shadow, sample.distance * (1.0 - SHADOW_EPSILON)) {
                sum += f * sample.contribution * cos_i;
            }
        }
        value += sum / count as f32;
    }
    Radiance { value, rays }
}
