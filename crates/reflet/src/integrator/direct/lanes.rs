//! The direct integrator lane by lane, for scenes lit by delta lights only (point, spot, directional):
//! [`li`] takes the camera rays of [`LANES`] pixels through hit points, normals, light samples, shadow
//! rays and sums in structure-of-arrays loops that the compiler turns into SIMD instructions.
//!
//! With delta lights only, a camera sample draws no random numbers past its pixel position, so no
//! sampler is needed. Lanes that hit an untransformed sphere or flat shape (plane, quad, disk) with a
//! constant Lambert BSDF are shaded lane-wise; the other hits (meshes, transformed objects, textures,
//! other BSDFs, emitters) take the scalar [`Shading`] one lane at a time, and share the packets of
//! shadow rays and the lane-wise sums. Each lane computes exactly the operations of the scalar
//! [`super::li`], in the same order, so the values are equal bit for bit (the tests check it).

use super::{SHADOW_EPSILON, Shading};
use crate::bsdf::Bsdf;
use crate::color::Rgb;
use crate::geometry::packet::{LANES, Lanes, RayPacket};
use crate::geometry::{Shape, Sphere};
use crate::integrator::Radiance;
use crate::light::{DeltaSample, Light};
use crate::math::offset_ray_origin;
use crate::scene::Scene;
use glam::{Vec2, Vec3};

/// What the lane-wise shading needs of an object.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct LaneObject {
    /// Whether its hits are shaded lane-wise (else by the scalar [`Shading`]).
    fast: bool,
    /// A sphere (else a flat shape).
    sphere: bool,
    /// The sphere's centre, or the flat shape's normal.
    a: Vec3,
    /// The sphere's radius.
    radius: f32,
    /// The Lambert BSDF's constant value.
    f: Rgb,
}

impl LaneObject {
    fn new(scene: &Scene, object: &crate::scene::Object) -> Self {
        let material = &scene.materials[object.material as usize];
        let f = match material.bsdf {
            // Lambert's value does not depend on the directions (its callers check that both are above
            // the surface).
            Bsdf::Lambert(l) if !material.is_textured() => l.eval(Vec3::Z, Vec3::Z),
            _ => return LaneObject::default(),
        };
        let (sphere, a, radius) = match &object.shape {
            Shape::Sphere(s) => (true, s.center, s.radius),
            Shape::Plane(s) => (false, s.normal, 0.0),
            Shape::Quad(s) => (false, s.normal(), 0.0),
            Shape::Disk(s) => (false, s.normal, 0.0),
            Shape::Triangle(_) | Shape::Mesh(_) => return LaneObject::default(),
        };
        let fast = object.transform.is_none() && object.light.is_none();
        LaneObject { fast, sphere, a, radius, f }
    }
}

/// A scene's objects as the lane-wise shading sees them; built once per render.
#[derive(Clone, Debug, PartialEq)]
pub struct DeltaLanes {
    /// One per object, and a last one (not fast) for the lanes that miss.
    objects: Vec<LaneObject>,
}

impl DeltaLanes {
    /// The lane-wise form of `scene`, `None` unless every light is a delta light (the others draw random
    /// numbers per sample, and an environment is seen by rays that escape).
    pub fn new(scene: &Scene) -> Option<Self> {
        if !scene.lights.iter().all(Light::is_delta) || scene.environment.is_some() {
            return None;
        }
        let mut objects: Vec<LaneObject> = scene.objects.iter().map(|o| LaneObject::new(scene, o)).collect();
        objects.push(LaneObject::default());
        Some(DeltaLanes { objects })
    }

    /// The objects of the lanes (`u32::MAX` for a miss), field by field.
    #[inline]
    #[allow(clippy::needless_range_loop)] // A lane loop, in the form LLVM vectorises.
    fn gather(&self, object: &[u32; LANES]) -> LaneObjects {
        let mut g = LaneObjects::default();
        let miss = self.objects.len() - 1;
        if miss > SELECTED_OBJECTS {
            for (i, &k) in object.iter().enumerate() {
                g.set(i, true, &self.objects[(k as usize).min(miss)]);
            }
            return g;
        }
        // Few objects: each one's fields are selected into the lanes that hit it, in vector loops, rather
        // than stored lane by lane and read back as vectors (which stalls on the stores).
        for (k, o) in self.objects[..miss].iter().enumerate() {
            for i in 0..LANES {
                g.set(i, object[i] == k as u32, o);
            }
        }
        g
    }
}

/// Up to this many objects, [`DeltaLanes::gather`] selects rather than loads.
const SELECTED_OBJECTS: usize = 8;

/// [`LaneObject`]s lane-wise.
#[derive(Default)]
struct LaneObjects {
    fast: [bool; LANES],
    sphere: [bool; LANES],
    a: Vec3Lanes,
    radius: Lanes,
    f: Vec3Lanes,
}

impl LaneObjects {
    /// Lane `i` becomes `o` if `this`.
    #[inline(always)]
    fn set(&mut self, i: usize, this: bool, o: &LaneObject) {
        self.fast[i] = if this { o.fast } else { self.fast[i] };
        self.sphere[i] = if this { o.sphere } else { self.sphere[i] };
        self.radius[i] = if this { o.radius } else { self.radius[i] };
        for c in 0..3 {
            self.a[c][i] = if this { o.a[c] } else { self.a[c][i] };
            self.f[c][i] = if this { o.f[c] } else { self.f[c][i] };
        }
    }
}

/// A lane-wise `Vec3`.
type Vec3Lanes = [Lanes; 3];

#[inline(always)]
fn get(v: &Vec3Lanes, i: usize) -> Vec3 {
    Vec3::new(v[0][i], v[1][i], v[2][i])
}

#[inline(always)]
fn put(v: &mut Vec3Lanes, i: usize, x: Vec3) {
    (v[0][i], v[1][i], v[2][i]) = (x.x, x.y, x.z);
}

/// The hit points of a packet, lane-wise (meaningful on the lanes shaded lane-wise).
#[derive(Default)]
struct Surfaces {
    point: Vec3Lanes,
    /// Geometric normal turned toward the viewer (the shading normal too: these shapes have no other).
    normal: Vec3Lanes,
    /// Origin of shadow rays.
    origin: Vec3Lanes,
    /// cos θo: the direction to the viewer's z in the shading frame.
    wo_z: Lanes,
    /// The lanes shaded lane-wise.
    fast: [bool; LANES],
    f: Vec3Lanes,
    f_nonzero: [bool; LANES],
}

/// One light's samples for a packet: the terms if visible and the shadow rays that decide them.
#[derive(Default)]
struct LightTerms {
    term: Vec3Lanes,
    shadow: RayPacket,
    /// Shadow-ray lengths (0 where none is traced).
    length: Lanes,
    traced: [bool; LANES],
}

/// [`super::li`] for the first `lanes` rays of `rays` in a scene `delta` was built for, into `out`: the
/// same values bit for bit.
// Lane loops index several arrays by lane: the form LLVM vectorises (iterators here cost time).
#[allow(clippy::needless_range_loop)]
pub fn li(scene: &Scene, delta: &DeltaLanes, rays: &RayPacket, lanes: usize, out: &mut [Radiance; LANES]) {
    let t_max: Lanes = std::array::from_fn(|i| if i < lanes { f32::INFINITY } else { 0.0 });
    let hits = scene.nearest_packet(rays, &t_max);
    let hit: [bool; LANES] = std::array::from_fn(|i| hits.object[i] != u32::MAX);
    let objects = delta.gather(&hits.object);
    let surfaces = surfaces(rays, &hits.t, &objects);
    // The other hits, one lane at a time (none, mostly: then no `Shading` is built or moved).
    let any_slow = (0..LANES).any(|i| hit[i] & !objects.fast[i]);
    let slow: Option<[Option<Shading>; LANES]> = any_slow.then(|| {
        std::array::from_fn(|i| {
            let (object, h) = hits.get(i).filter(|_| !objects.fast[i])?;
            let ray = rays.get(i);
            Some(Shading::new(scene, &ray, &scene.hit_record(&ray, object, &h)))
        })
    });
    let slow = slow.as_ref().map_or(&[][..], |s| &s[..]);
    let mut value = [[0.0; LANES]; 3];
    for (i, s) in slow.iter().enumerate() {
        if let Some(s) = s {
            put(&mut value, i, s.emitted);
        }
    }
    let mut count = [1u32; LANES];
    for light in &scene.lights {
        let mut terms = LightTerms::default();
        match light {
            // The lights are copied into the closures: loads through a reference into the scene might
            // alias the packets' buffers, as far as the compiler knows, and keep the loop scalar.
            &Light::Point(l) => sample_light(&surfaces, &mut terms, move |p| l.delta_sample(p)),
            &Light::Spot(l) => sample_light(&surfaces, &mut terms, move |p| l.delta_sample(p)),
            &Light::Directional(l) => sample_light(&surfaces, &mut terms, move |_| l.delta_sample()),
            Light::Area(_) | Light::Environment(_) => unreachable!("DeltaLanes is built for delta lights only"),
        }
        for (i, s) in slow.iter().enumerate() {
            let Some(s) = s else { continue };
            let sample = s.light_sample(light, Vec2::ZERO);
            terms.traced[i] = sample.is_some();
            terms.length[i] = 0.0;
            if let Some((c, shadow, length)) = sample {
                put(&mut terms.term, i, c);
                terms.shadow.set(i, &shadow);
                terms.length[i] = length;
            }
        }
        let blocked = scene.occluded_packet(&terms.shadow, &terms.length);
        // The scalar sum adds a zero for a shadowed or untraced sample, which is not always a no-op (−0).
        for i in 0..LANES {
            let visible = terms.traced[i] & !blocked[i];
            for c in 0..3 {
                value[c][i] += if visible { terms.term[c][i] } else { 0.0 };
            }
            count[i] += u32::from(terms.traced[i]);
        }
    }
    for i in 0..lanes {
        out[i] = if hit[i] {
            Radiance { value: get(&value, i), rays: count[i] }
        } else {
            // What `Scene::escaped` returns without an environment.
            Radiance { value: scene.background, rays: 1 }
        };
    }
}

/// The hit points, viewer-facing normals, shadow-ray origins and cos θo of every lane at distance `t`,
/// as [`Shape::surface`] and [`Shading::new`] compute them for the lanes' `objects`.
#[inline]
#[allow(clippy::needless_range_loop)]
fn surfaces(rays: &RayPacket, t: &Lanes, o: &LaneObjects) -> Surfaces {
    let mut s = Surfaces::default();
    for i in 0..LANES {
        let d = get(&rays.dir, i);
        let at = get(&rays.origin, i) + t[i] * d;
        let a = get(&o.a, i);
        let sphere = Sphere { center: a, radius: o.radius[i] };
        let on_sphere = sphere.project(at);
        let (point, n) = if o.sphere[i] { (on_sphere, sphere.normal_at(on_sphere)) } else { (at, a) };
        let wo = -d;
        let n = if n.dot(wo) < 0.0 { -n } else { n };
        put(&mut s.point, i, point);
        put(&mut s.normal, i, n);
        put(&mut s.origin, i, offset_ray_origin(point, n));
        s.wo_z[i] = wo.dot(n);
        let f = get(&o.f, i);
        s.fast[i] = o.fast[i];
        put(&mut s.f, i, f);
        s.f_nonzero[i] = f != Rgb::ZERO;
    }
    s
}

/// One delta light's sample at every lane shaded lane-wise, from `sample(point)`: the steps of
/// [`Shading::light_sample`] for a Lambert surface whose shading normal is its geometric one.
#[inline(always)]
fn sample_light(s: &Surfaces, terms: &mut LightTerms, sample: impl Fn(Vec3) -> DeltaSample) {
    for i in 0..LANES {
        let n = get(&s.normal, i);
        let light = sample(get(&s.point, i));
        // The leak test's cosine and cos θi are one dot product here.
        let cos_i = light.wi.dot(n);
        let traced = s.fast[i] & light.exists & (cos_i > 0.0) & (s.wo_z[i] > 0.0) & s.f_nonzero[i];
        put(&mut terms.term, i, get(&s.f, i) * light.sample().contribution() * cos_i);
        put(&mut terms.shadow.origin, i, get(&s.origin, i));
        put(&mut terms.shadow.dir, i, light.wi);
        terms.length[i] = if traced { light.distance * (1.0 - SHADOW_EPSILON) } else { 0.0 };
        terms.traced[i] = traced;
    }
}

#[cfg(test)]
impl DeltaLanes {
    /// How many of the first `lanes` lanes of `rays` [`li`] shades lane-wise (the tests' coverage).
    pub(super) fn lane_wise(&self, scene: &Scene, rays: &RayPacket, lanes: usize) -> usize {
        let t_max: Lanes = std::array::from_fn(|i| if i < lanes { f32::INFINITY } else { 0.0 });
        let objects = self.gather(&scene.nearest_packet(rays, &t_max).object);
        objects.fast.iter().filter(|&&fast| fast).count()
    }
}
