//! The direct-lighting integrator of the seed: the first surface a camera ray meets, lit by every light
//! through one shadow ray per light sample; rays that leave the scene see the background colour, which
//! lights nothing.
//!
//! L = Le + Σ_lights (1/N) Σ_samples f(wo, wi) · (Li / pdf) · cos θi · V
//!
//! Three forms compute the same numbers: [`li`], one camera ray at a time; [`li_packet`], which traces
//! the camera rays of [`LANES`] neighbouring pixels together and then their shadow rays together
//! ([`Scene::intersect_packet`], [`Scene::occluded_packet`]), the shading between the two one lane at a
//! time; and, for scenes lit by delta lights only, [`lanes::li_and_aovs`], which shades the packet lane-wise
//! too. [`Renderer::render_band`] renders with the packet forms.

pub(crate) mod lanes;

use super::aov::{self, AovLanes, AovSample, Seeds};
use super::band::{BandReport, BandTask, Context, ImageSums, LaneAovSums, LaneSums, total};
use super::{Radiance, SHADOW_EPSILON};
use crate::bsdf::Bsdf;
use crate::color::Rgb;
use crate::geometry::Ray;
use crate::geometry::packet::Rays;
use crate::light::Light;
use crate::material::Shading;
use crate::math::{Frame, face_toward_both, offset_ray_origin};
use crate::sampling::SampleStream;
use crate::scene::{Hit, Scene};
use crate::simd::{F32s, LANES, Lanes, to_bools};
use glam::{Vec2, Vec3};
use std::sync::atomic::{AtomicBool, Ordering};

/// What the lights' samples at a hit need: its frame, BSDF and ray origin.
#[derive(Clone, Debug)]
struct LitPoint {
    /// Light the surface emits toward the camera.
    emitted: Rgb,
    /// Geometric normal, turned toward the viewer.
    ng: Vec3,
    point: Vec3,
    /// Origin of shadow rays, off the surface on the viewer's side.
    origin: Vec3,
    frame: Frame,
    wo: Vec3,
    bsdf: Bsdf,
}

impl LitPoint {
    fn new(scene: &Scene, ray: &Ray, hit: &Hit) -> Self {
        LitPoint::from_shading(scene, ray, hit, scene.shading(hit, -ray.dir))
    }

    /// [`LitPoint::new`] given the material's `shading` at the hit (toward `-ray.dir`).
    fn from_shading(scene: &Scene, ray: &Ray, hit: &Hit, shading: Shading) -> Self {
        let object = &scene.objects[hit.object as usize];
        let wo_world = -ray.dir;
        // Two-sided surfaces: the normals are turned toward the viewer, together, so the shading normal
        // stays on the geometric normal's side.
        let (ng, ns) = face_toward_both(hit.normal, shading.normal, wo_world);
        let emitted = object.light.map_or(Rgb::ZERO, |light| scene.emitted(light, hit.normal, wo_world));
        // The BSDF works in the shading frame; offsets and leak tests use the geometric normal.
        let frame = shading.frame(ns);
        LitPoint {
            emitted,
            ng,
            point: hit.point,
            origin: offset_ray_origin(hit.point, ng),
            wo: frame.to_local(wo_world),
            frame,
            bsdf: shading.bsdf,
        }
    }

    /// One light sample: `f · (Li / pdf) · cos θi` if the light is visible, and the shadow ray (with its
    /// length) that decides whether it is; `None` when the sample contributes nothing whatever the
    /// visibility.
    #[inline]
    fn light_sample(&self, light: &Light, u: Vec2) -> Option<(Rgb, Ray, f32)> {
        let sample = light.sample_li(self.point, u)?;
        // A light below the geometric surface would leak through it, whatever the shading normal says.
        if sample.wi.dot(self.ng) <= 0.0 {
            return None;
        }
        let wi = self.frame.to_local(sample.wi);
        let cos_i = wi.z;
        if cos_i <= 0.0 {
            return None;
        }
        let f = self.bsdf.eval(self.wo, wi);
        if f == Rgb::ZERO {
            return None;
        }
        let shadow = Ray { origin: self.origin, dir: sample.wi };
        Some((f * sample.contribution() * cos_i, shadow, sample.distance * (1.0 - SHADOW_EPSILON)))
    }
}

/// The estimate `Le + Σ_lights (1/N) Σ_samples …`, each light sample's term given by `term(light, u)`
/// (`u` zero for a delta light, else the next two dimensions from `next_2d`), in the order of the lights
/// and of their samples.
#[inline]
fn sum_light_terms(
    emitted: Rgb,
    scene: &Scene,
    mut next_2d: impl FnMut() -> Vec2,
    mut term: impl FnMut(&Light, Vec2) -> Rgb,
) -> Rgb {
    let mut value = emitted;
    for light in &scene.lights {
        if light.is_delta() {
            value += term(light, Vec2::ZERO);
        } else {
            let count = light.sample_count();
            let sum: Rgb = (0..count).map(|_| term(light, next_2d())).sum();
            value += sum / count as f32;
        }
    }
    value
}

/// Radiance along a camera ray.
pub fn li(scene: &Scene, ray: &Ray, sampler: &mut SampleStream) -> Radiance {
    let Some(hit) = scene.intersect(ray, f32::INFINITY) else {
        return Radiance { value: scene.escaped(ray.dir), rays: 1 };
    };
    let shading = LitPoint::new(scene, ray, &hit);
    let mut rays = 1;
    let value = sum_light_terms(
        shading.emitted,
        scene,
        || sampler.next_2d(),
        |light, u| match shading.light_sample(light, u) {
            Some((c, shadow, length)) => {
                rays += 1;
                if scene.occluded(&shadow, length) { Rgb::ZERO } else { c }
            }
            None => Rgb::ZERO,
        },
    );
    Radiance { value, rays }
}

/// A light sample of a lane of [`li_packet`]: its term if visible, and the shadow ray that decides it.
#[derive(Clone, Copy, Debug)]
struct PendingSample {
    contribution: Rgb,
    /// Whether a shadow ray is traced (a zero term needs none).
    traced: bool,
    visible: bool,
}

/// Reusable buffers of [`li_packet`], so that packets allocate nothing once warm; and the AOVs it takes,
/// if asked, at the hits it shades.
#[derive(Debug)]
pub struct PacketScratch {
    hits: [Option<Hit>; LANES],
    samples: Vec<PendingSample>,
    shadows: Vec<(Ray, f32, u32)>,
    /// The camera samples whose AOVs [`li_packet`] takes, if any.
    aov_seeds: Option<Seeds>,
    /// Their AOVs (meaningful on the packet's lanes).
    aovs: AovLanes,
}

impl Default for PacketScratch {
    fn default() -> Self {
        PacketScratch {
            hits: [None; LANES],
            samples: Vec::new(),
            shadows: Vec::new(),
            aov_seeds: None,
            aovs: AovLanes::default(),
        }
    }
}

/// The direct integrator, ready to render a scene: its lane-wise form when the scene is lit by delta
/// lights only.
#[derive(Clone, Debug)]
pub struct Renderer {
    delta: Option<lanes::DeltaLanes>,
}

impl Renderer {
    /// The integrator for `scene`.
    pub fn new(scene: &Scene) -> Self {
        Renderer { delta: lanes::DeltaLanes::new(scene) }
    }

    /// Renders `task` ([`BandTask`]) for [`LANES`] pixels of a row at once: [`lanes::li_and_aovs`] when the scene
    /// is lit by delta lights only, else [`li_packet`], each lane's samples added in sample order, so the
    /// sums are those of [`li`] one sample at a time. The AOVs are taken at the same first hits. Stops
    /// when `cancel` is raised (checked before every packet).
    pub fn render_band(&self, cx: &Context, task: BandTask, cancel: &AtomicBool) -> BandReport {
        let scene = cx.scene;
        let width = cx.settings.width as usize;
        let mut report = BandReport::default();
        let mut scratch = PacketScratch::default();
        let BandTask { y0, samples, image, mut aovs } = task;
        let ImageSums { base, totals } = image.expect("the direct integrator renders the image");
        for (row, (row_totals, row_base)) in totals.chunks_mut(width).zip(base.chunks(width)).enumerate() {
            let y = y0 + row as u32;
            for (chunk, (totals, base)) in row_totals.chunks_mut(LANES).zip(row_base.chunks(LANES)).enumerate() {
                let x0 = (chunk * LANES) as u32;
                let lanes = totals.len();
                let keys: [u64; LANES] = std::array::from_fn(|i| cx.key(x0 + i as u32, y));
                let pixels = cx.packet_pixels(keys);
                let mut sums = LaneSums::default();
                let mut aov_sums = LaneAovSums::default();
                let mut radiance = [Radiance::default(); LANES];
                for s in samples.clone() {
                    if cancel.load(Ordering::Relaxed) {
                        report.cancelled = true;
                        return report;
                    }
                    let seeds = aovs.as_ref().map(|_| Seeds { keys, samples: [s; LANES] });
                    let samples_aovs = match &self.delta {
                        Some(delta) => {
                            let rays = cx.camera_rays(&pixels, s, x0, y);
                            let (r, a) = lanes::li_and_aovs(scene, delta, &rays, lanes, seeds.as_ref());
                            sums.add_lanes(r.value, r.rays, lanes, &mut report, x0, y);
                            a
                        }
                        None => {
                            let mut rays = Rays::default();
                            let mut streams: [SampleStream; LANES] = std::array::from_fn(|i| {
                                if i >= lanes {
                                    // Past the row's end: an unused lane, never read.
                                    return SampleStream::for_pixel(0, 0);
                                }
                                let c = cx.camera_sample(keys[i], x0 + i as u32, y, s);
                                rays.set(i, &c.ray);
                                c.stream
                            });
                            scratch.aov_seeds = seeds;
                            li_packet(scene, &rays, lanes, &mut streams, &mut scratch, &mut radiance);
                            sums.add(&radiance, lanes, &mut report, x0, y);
                            seeds.map(|_| scratch.aovs)
                        }
                    };
                    if let (Some(aovs), Some(a)) = (&aovs, samples_aovs) {
                        aov_sums.add(aovs.kinds, &a);
                    }
                }
                sums.count_rays(&mut report);
                for (i, (total_i, base)) in totals.iter_mut().zip(base).enumerate() {
                    *total_i = total(base, &sums.lane(i));
                }
                if let Some(aovs) = &mut aovs {
                    for i in 0..lanes {
                        aovs.set(row * width + x0 as usize + i, &aov_sums.lane(aovs.kinds, i));
                    }
                }
            }
        }
        report
    }
}

/// [`li`] for the first `lanes` rays of `rays`, each with its own sampler: the same values bit for bit,
/// with camera rays and shadow rays traced [`LANES`] at a time; and, when `scratch` is given seeds for
/// them, their AOVs ([`aov::sample`]'s), into `scratch`, from the shading of their hits.
///
/// Each lane's light samples are drawn and evaluated once, their shadow rays gathered; after the
/// shadow rays are traced in packets, each lane's terms are added up in exactly the order [`li`] adds
/// them.
pub fn li_packet(
    scene: &Scene,
    rays: &Rays,
    lanes: usize,
    samplers: &mut [SampleStream; LANES],
    scratch: &mut PacketScratch,
    out: &mut [Radiance; LANES],
) {
    let t_max: Lanes = std::array::from_fn(|i| if i < lanes { f32::INFINITY } else { 0.0 });
    scene.intersect_packet(rays, &t_max, &mut scratch.hits);
    let PacketScratch { hits, samples, shadows, aov_seeds, aovs } = scratch;
    samples.clear();
    shadows.clear();
    let mut emitted = [Rgb::ZERO; LANES];
    for lane in 0..lanes {
        let Some(hit) = &hits[lane] else {
            aovs.set(lane, &AovSample::default());
            continue;
        };
        let ray = rays.get(lane);
        let shading = scene.shading(hit, -ray.dir);
        if let Some(seeds) = aov_seeds {
            aovs.set(lane, &aov::at_hit(scene, &ray, hit, &shading, seeds.keys[lane], seeds.samples[lane]));
        }
        let shading = LitPoint::from_shading(scene, &ray, hit, shading);
        emitted[lane] = shading.emitted;
        let sampler = &mut samplers[lane];
        sum_light_terms(
            shading.emitted,
            scene,
            || sampler.next_2d(),
            |light, u| {
                let sample = shading.light_sample(light, u);
                if let Some((_, shadow, length)) = sample {
                    shadows.push((shadow, length, samples.len() as u32));
                }
                let contribution = sample.map_or(Rgb::ZERO, |s| s.0);
                samples.push(PendingSample { contribution, traced: sample.is_some(), visible: false });
                Rgb::ZERO
            },
        );
    }
    for chunk in shadows.chunks(LANES) {
        let mut packet = Rays::default();
        let mut length = [0.0; LANES];
        for (i, (ray, len, _)) in chunk.iter().enumerate() {
            packet.set(i, ray);
            length[i] = *len;
        }
        let blocked = to_bools(scene.occluded_packet(&packet, F32s::new(length)));
        for (&(_, _, k), blocked) in chunk.iter().zip(blocked) {
            samples[k as usize].visible = !blocked;
        }
    }
    let mut next = 0;
    for lane in 0..lanes {
        if hits[lane].is_none() {
            out[lane] = Radiance { value: scene.escaped(rays.dir.lane(lane)), rays: 1 };
            continue;
        }
        let first = next;
        let value = sum_light_terms(
            emitted[lane],
            scene,
            || Vec2::ZERO,
            |_, _| {
                let s = samples[next];
                next += 1;
                if s.traced && s.visible { s.contribution } else { Rgb::ZERO }
            },
        );
        let traced = samples[first..next].iter().filter(|s| s.traced).count() as u32;
        out[lane] = Radiance { value, rays: 1 + traced };
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::scene::{Overrides, SceneFormat, load_str_in};

    /// Every lane of `li_packet`, and of `lanes::li_and_aovs` when the scene is lit by delta lights only, equals
    /// `li` on the same ray and sampler, bit for bit, and the AOVs taken at their hits equal
    /// `aov::sample`'s, over a band of pixels with several samples each, including packets with unused
    /// lanes. Returns how many lanes `lanes::li_and_aovs` shaded lane-wise.
    fn packet_equals_scalar(toml: &str) -> usize {
        packet_equals_scalar_in(toml, std::path::Path::new("."))
    }

    /// [`packet_equals_scalar`] for a scene whose files are read from `dir`.
    fn packet_equals_scalar_in(toml: &str, dir: &std::path::Path) -> usize {
        let (scene, settings) = load_str_in("test.toml", toml, SceneFormat::Toml, &Overrides::default(), dir)
            .unwrap_or_else(|e| panic!("{e}"));
        let delta = lanes::DeltaLanes::new(&scene);
        let mut scratch = PacketScratch::default();
        let (w, h) = (settings.width, settings.height);
        let mut compared = 0;
        let mut shaded_lane_wise = 0;
        for y in 0..h {
            for x0 in (0..w).step_by(LANES) {
                let lanes = LANES.min((w - x0) as usize).min(if y % 3 == 0 { 5 } else { LANES });
                for s in 0..3 {
                    let mut packet = Rays::default();
                    let mut samplers: [SampleStream; LANES] =
                        std::array::from_fn(|i| SampleStream::new(1, u64::from(y * w + x0) + i as u64, s));
                    let mut scalar = Vec::new();
                    let keys: [u64; LANES] = std::array::from_fn(|i| u64::from(y * w + x0) + i as u64);
                    for (i, sampler) in samplers.iter_mut().enumerate().take(lanes) {
                        let offset = sampler.next_2d();
                        let ray = scene.camera.generate_ray(Vec2::new((x0 + i as u32) as f32, y as f32) + offset);
                        packet.set(i, &ray);
                        let aovs = aov::sample(&scene, &ray, keys[i], s);
                        scalar.push((li(&scene, &ray, &mut sampler.clone()), aovs));
                    }
                    let seeds = Seeds { keys, samples: [s; LANES] };
                    let mut got = [Radiance::default(); LANES];
                    scratch.aov_seeds = Some(seeds);
                    li_packet(&scene, &packet, lanes, &mut samplers, &mut scratch, &mut got);
                    let mut forms = vec![("li_packet", got, scratch.aovs)];
                    if let Some(delta) = &delta {
                        let (lane_radiance, aovs) = lanes::li_and_aovs(&scene, delta, &packet, lanes, Some(&seeds));
                        forms.push(("lanes::li", std::array::from_fn(|i| lane_radiance.get(i)), aovs.unwrap()));
                        shaded_lane_wise += delta.lane_wise(&scene, &packet, lanes);
                    }
                    for (form, got, got_aovs) in forms {
                        for (i, (want, want_aovs)) in scalar.iter().enumerate() {
                            let bits = |a: &AovSample| {
                                (
                                    a.albedo.to_array().map(f32::to_bits),
                                    a.normal.to_array().map(f32::to_bits),
                                    a.depth.to_bits(),
                                )
                            };
                            assert_eq!(
                                bits(&got_aovs.get(i)),
                                bits(want_aovs),
                                "{form}: AOVs of ({}, {y}) {s}",
                                x0 + i as u32
                            );
                            assert_eq!(got[i].rays, want.rays, "{form}: pixel ({}, {y}) sample {s}", x0 + i as u32);
                            assert_eq!(
                                got[i].value.to_array().map(f32::to_bits),
                                want.value.to_array().map(f32::to_bits),
                                "{form}: pixel ({}, {y}) sample {s}: {} vs {}",
                                x0 + i as u32,
                                got[i].value,
                                want.value
                            );
                            compared += 1;
                        }
                    }
                }
            }
        }
        assert!(compared > 100);
        shaded_lane_wise
    }

    const CAMERA: &str = r#"
        [camera]
        position = [0, 0, 0]
        look_at = [0, 0, 1]
        up = [0, 1, 0]
        fov_y = 60
    "#;

    #[test]
    fn packets_equal_single_rays_on_the_seed_scene() {
        let toml = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenes/seed/fig4c-cook-torrance-metal1.toml"
        ))
        .unwrap();
        let small = toml.replace("width = 600", "width = 37").replace("height = 400", "height = 23");
        assert!(packet_equals_scalar(&small) > 0);
    }

    #[test]
    fn packets_equal_single_rays_on_every_seed_figure() {
        // The spheres' Oren-Nayar, plastic and Cook-Torrance are shaded lane-wise beside the red plane.
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/seed");
        let mut files: Vec<_> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
        files.sort();
        assert_eq!(files.len(), 12);
        for file in files {
            let toml = std::fs::read_to_string(&file).unwrap();
            let small = toml.replace("width = 600", "width = 37").replace("height = 400", "height = 23");
            // Most of these small images' pixels are the sphere's or the plane's, all lane-wise.
            assert!(packet_equals_scalar(&small) > 1000, "{}", file.display());
        }
    }

    /// A scene of many shapes and materials, lit by `lights`: eight spheres put the top level's BVH to
    /// work; a triangle and a transformed sphere take the one-lane fallback; rays over the horizon miss.
    pub(crate) fn mixed_scene(lights: &str) -> String {
        let mut toml = format!(
            r#"
            [render]
            width = 29
            height = 21
            {CAMERA}
            [materials.white]
            type = "lambert"
            reflectance = [0.8, 0.8, 0.8]
            [materials.black]
            type = "lambert"
            reflectance = [0, 0, 0]
            [materials.gold]
            type = "cook-torrance"
            specular = [1, 0.85, 0.57]
            roughness = 0.4
            metalness = 1
            [materials.rough]
            type = "oren-nayar"
            reflectance = [0.5, 0.6, 0.7]
            sigma = 0.3
            [materials.plastic]
            type = "plastic"
            diffuse = [0.35, 0.2, 0.35]
            specular = [0.15, 0.15, 0.15]
            shininess = 16
            [[objects]]
            shape = {{ type = "plane", point = [0, -1.5, 0], normal = [0, 1, 0] }}
            material = "white"
            [[objects]]
            shape = {{ type = "quad", corner = [-2, -1.4, 4], edge_u = [4, 0, 0], edge_v = [0, 0, 3] }}
            material = "gold"
            [[objects]]
            shape = {{ type = "quad", corner = [-3, 1.5, 6], edge_u = [1.5, 0, 0], edge_v = [0, 1, 0.5] }}
            material = "white"
            [[objects]]
            shape = {{ type = "disk", center = [1.5, 0.5, 5], normal = [-0.5, 0, -1], radius = 0.7 }}
            material = "white"
            [[objects]]
            shape = {{ type = "disk", center = [2.5, 1.5, 6], normal = [0, 0, 1], radius = 0.5 }}
            material = "black"
            [[objects]]
            shape = {{ type = "triangle", vertices = [[-2, -1, 5], [-1, 1, 5.5], [-2.5, 1, 4.5]] }}
            material = "gold"
            [[objects]]
            shape = {{ type = "sphere", center = [0, 1.2, 5], radius = 0.4 }}
            material = "white"
            transform = {{ scale = [1.5, 1, 1] }}
            {lights}
            "#
        );
        let materials = ["white", "gold", "rough", "plastic"];
        for k in 0..8 {
            let (x, z) = (-2.0 + 0.6 * k as f32, 3.5 + 0.3 * k as f32);
            toml += &format!(
                "[[objects]]\nshape = {{ type = \"sphere\", center = [{x}, -1.1, {z}], radius = 0.35 }}\nmaterial = \"{}\"\n",
                materials[k % 4]
            );
        }
        toml
    }

    /// [`mixed_scene`] with textures and meshes, whose AOVs the integrators take from the shading they
    /// compute one lane at a time: the plane's reflectance and a mesh's diffuse colour are checkerboards,
    /// the mesh (written into `dir`, with texture coordinates and vertex normals, so its shading normal is
    /// not its geometric one) is there twice, the second time moved and a mirror.
    pub(crate) fn textured_mesh_scene(lights: &str, dir: &std::path::Path) -> String {
        std::fs::create_dir_all(dir).unwrap();
        let obj = "v 0.5 -0.8 3.6\nv 2.0 -0.8 4.2\nv 2.0 0.3 4.0\nv 0.5 0.3 3.5\nv 1.2 -0.2 3.3\n\
                   vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.5\n\
                   vn 0 0 -1\nvn 0.3 0 -1\nvn 0.3 0.3 -1\nvn 0 0.3 -1\nvn 0.1 0.1 -1\n\
                   f 1/1/1 2/2/2 5/5/5\nf 2/2/2 3/3/3 5/5/5\nf 3/3/3 4/4/4 5/5/5\nf 4/4/4 1/1/1 5/5/5\n";
        std::fs::write(dir.join("tiles.obj"), obj).unwrap();
        let extra = r#"
            [materials.checker]
            type = "lambert"
            reflectance = { type = "checkerboard", even = 0.8, odd = 0.1, scale = 0.5 }
            [materials.tiles]
            type = "rough-plastic"
            diffuse = { type = "checkerboard", even = [0.8, 0.15, 0.1], odd = [0.9, 0.85, 0.7], scale = [8, 4] }
            [materials.mirror]
            type = "mirror"
            [[objects]]
            shape = { type = "mesh", file = "tiles.obj" }
            material = "tiles"
            [[objects]]
            shape = { type = "mesh", file = "tiles.obj" }
            material = "mirror"
            transform = { translate = [-2.6, 1.2, 0.5] }
        "#;
        // The plane (the first white object) becomes the checkerboard.
        let toml =
            mixed_scene(&format!("{lights}{extra}")).replacen("material = \"white\"", "material = \"checker\"", 1);
        assert!(toml.contains("material = \"checker\""));
        toml
    }

    #[test]
    fn aovs_on_meshes_and_textures_equal_single_rays() {
        let dir = std::env::temp_dir().join(format!("reflet-aov-direct-{}", std::process::id()));
        // The camera sees both meshes and the checkerboard plane.
        let (scene, settings) =
            load_str_in("t.toml", &textured_mesh_scene("", &dir), SceneFormat::Toml, &Overrides::default(), &dir)
                .unwrap_or_else(|e| panic!("{e}"));
        let mut seen = vec![0; scene.objects.len()];
        for (x, y) in (0..settings.height).flat_map(|y| (0..settings.width).map(move |x| (x, y))) {
            let ray = scene.camera.generate_ray(Vec2::new(x as f32 + 0.5, y as f32 + 0.5));
            if let Some(hit) = scene.intersect(&ray, f32::INFINITY) {
                seen[hit.object as usize] += 1;
            }
        }
        let textured = |i: usize| scene.materials[scene.objects[i].material as usize].is_textured();
        let meshes: Vec<usize> =
            (0..seen.len()).filter(|&i| matches!(scene.objects[i].shape, crate::geometry::Shape::Mesh(_))).collect();
        assert_eq!(meshes.len(), 2);
        assert!(meshes.iter().all(|&i| seen[i] > 10), "mesh pixels {seen:?}");
        assert!((0..seen.len()).filter(|&i| textured(i)).map(|i| seen[i]).sum::<i32>() > 100, "{seen:?}");
        // Delta lights: the lane-wise form, the mesh and textures one lane at a time; then an area light:
        // the packet form.
        assert!(packet_equals_scalar_in(&textured_mesh_scene(DELTA_LIGHTS, &dir), &dir) > 0);
        assert_eq!(packet_equals_scalar_in(&textured_mesh_scene(QUAD_LIGHT, &dir), &dir), 0);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    const DELTA_LIGHTS: &str = r#"
        [[lights]]
        type = "point"
        position = [0, 0, -2]
        intensity = [30, 30, 30]
        [[lights]]
        type = "spot"
        position = [2, 2, 2]
        direction = [-0.3, -1, 0.6]
        intensity = [20, 20, 20]
        outer_angle = 40
        [[lights]]
        type = "directional"
        direction = [0.3, -1, 0.5]
        irradiance = [2, 1.5, 1]
    "#;

    /// A square light above [`mixed_scene`]'s objects, sampled three times per point by this integrator.
    pub(crate) const QUAD_LIGHT: &str = r#"
        [[lights]]
        type = "quad"
        corner = [-1, 3, 3]
        edge_u = [2, 0, 0]
        edge_v = [0, 0, 2]
        radiance = [5, 5, 5]
        samples = 3
    "#;

    #[test]
    fn packets_equal_single_rays_with_area_lights_quads_disks_and_many_spheres() {
        // The quad light's samples draw from the samplers: no lane-wise form.
        assert_eq!(packet_equals_scalar(&mixed_scene(&format!("{QUAD_LIGHT}{DELTA_LIGHTS}"))), 0);
    }

    #[test]
    fn lanes_equal_single_rays_under_point_spot_and_directional_lights() {
        // Lambert spheres, planes, quads and disks are shaded lane-wise; the other materials, the
        // triangle and the transformed sphere one lane at a time, in the same packets.
        let n = packet_equals_scalar(&mixed_scene(DELTA_LIGHTS));
        assert!(n > 500, "{n} lanes shaded lane-wise");
    }

    #[test]
    fn packets_equal_single_rays_with_front_only_materials() {
        // The white plane, quad and disk reflect on their front only (the quad is seen from behind):
        // they leave the lane-wise kernel for the scalar code, with the same values in the packets.
        let both = mixed_scene(DELTA_LIGHTS);
        let front =
            both.replacen("reflectance = [0.8, 0.8, 0.8]\n", "reflectance = [0.8, 0.8, 0.8]\nsides = \"front\"\n", 1);
        assert_ne!(front, both);
        let (n_both, n_front) = (packet_equals_scalar(&both), packet_equals_scalar(&front));
        assert!(n_front < n_both, "{n_front} lanes shaded lane-wise, against {n_both} when two-sided");
    }

    #[test]
    fn lanes_equal_single_rays_with_one_light_of_each_kind_and_none() {
        for light in DELTA_LIGHTS.split("[[lights]]").skip(1) {
            assert!(packet_equals_scalar(&mixed_scene(&format!("[[lights]]{light}"))) > 500);
        }
        assert!(packet_equals_scalar(&mixed_scene("")) > 500);
    }
}
