//! What the integrators' lane-wise kernels share: the scene's objects as those kernels see them
//! ([`ObjectLanes`]), gathered into the lanes of a packet ([`LaneObjects`]), and the hit points and
//! normals those objects give ([`LaneSurfaces`]).
//!
//! An object is shaded lane-wise when it is an untransformed sphere or flat shape (plane, quad, disk)
//! that emits nothing, with a constant two-sided Lambert BSDF (the lanes `lambert`), a constant two-sided
//! BSDF that [`BsdfLanes`] evaluates (the lanes `lane_bsdf`; for the path tracer only those it also samples,
//! `lane_sampled`) or, for the path tracer, a constant
//! single-scattering isotropic conductor with the exact Fresnel equations ("metal"); the integrators take the
//! other hits one lane at a time through their scalar code. The AOVs are taken lane-wise on every
//! untransformed sphere and flat shape of a constant two-sided BSDF that is not a mirror or glass.

use crate::bsdf::Bsdf;
use crate::bsdf::lanes::{BsdfLanes, BsdfParams, ConductorLanes, ConductorParams};
use crate::color::Rgb;
use crate::geometry::packet::Rays;
use crate::geometry::{Shape, sphere};
use crate::scene::{Object, Scene};
use crate::simd::{F32s, LANES, Mask, U32s, Vec3s, from_bools, select, splat_mask, to_bools};
use glam::Vec3;

/// What the lane-wise shading needs of an object.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct LaneObject {
    /// Whether its hits are shaded lane-wise as Lambert surfaces.
    lambert: bool,
    /// Whether they are shaded lane-wise as conductors ([`ObjectLanes::conductors`]; the path tracer
    /// only).
    metal: bool,
    /// Whether they are shaded lane-wise through [`BsdfLanes`] (`bsdf`) by the direct integrator.
    lane_bsdf: bool,
    /// Whether the path tracer shades them so too.
    lane_sampled: bool,
    /// Whether its AOVs are taken lane-wise, the albedo being `albedo`.
    albedo_known: bool,
    /// A sphere (else a flat shape).
    sphere: bool,
    /// The sphere's centre, or the flat shape's normal.
    center_or_normal: Vec3,
    /// The sphere's radius.
    radius: f32,
    /// The Lambert BSDF's constant value.
    f: Rgb,
    /// The BSDF's base colour, the albedo AOV's value.
    albedo: Rgb,
    /// The conductor's parameters.
    conductor: ConductorParams,
    /// The parameters of the BSDF of the lanes `lane_bsdf`.
    bsdf: BsdfParams,
}

impl LaneObject {
    fn new(scene: &Scene, object: &Object) -> Self {
        let material = &scene.materials[object.material as usize];
        // Front-only materials depend on the side they are seen from: the scalar code shades them.
        if object.transform.is_some() || material.is_textured() || material.front_only {
            return LaneObject::default();
        }
        let (sphere, center_or_normal, radius) = match &object.shape {
            Shape::Sphere(s) => (true, s.center, s.radius),
            Shape::Plane(s) => (false, s.normal, 0.0),
            Shape::Quad(s) => (false, s.normal(), 0.0),
            Shape::Disk(s) => (false, s.normal, 0.0),
            Shape::Triangle(_) | Shape::Mesh(_) => return LaneObject::default(),
        };
        let bsdf = &material.bsdf;
        let albedo = bsdf.base_colour();
        let shape = LaneObject {
            albedo_known: !bsdf.is_delta(),
            sphere,
            center_or_normal,
            radius,
            albedo,
            ..Default::default()
        };
        if object.light.is_some() {
            return shape;
        }
        match bsdf {
            // Lambert's value does not depend on the directions (its callers check that both are above
            // the surface).
            Bsdf::Lambert(l) => LaneObject { lambert: true, f: l.eval(Vec3::Z, Vec3::Z), ..shape },
            // An anisotropic conductor's frame follows ∂p/∂u, which only the scalar code computes.
            bsdf => match (ConductorParams::of(bsdf).filter(|_| !bsdf.is_anisotropic()), BsdfParams::of(bsdf)) {
                (Some(conductor), _) => LaneObject { metal: true, conductor, ..shape },
                (None, Some(p)) => {
                    LaneObject { lane_bsdf: true, lane_sampled: p.samples_lane_wise(), bsdf: p, ..shape }
                }
                (None, None) => shape,
            },
        }
    }
}

/// A scene's objects as the lane-wise shading sees them; built once per render.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectLanes {
    /// One per object, and a last one (shaded by no lane kernel) for the lanes that miss.
    objects: Vec<LaneObject>,
}

/// Up to this many objects, [`ObjectLanes::gather`] selects rather than loads.
const SELECTED_OBJECTS: usize = 8;

impl ObjectLanes {
    /// The lane-wise view of `scene`'s objects.
    pub fn new(scene: &Scene) -> Self {
        let mut objects: Vec<LaneObject> = scene.objects.iter().map(|o| LaneObject::new(scene, o)).collect();
        objects.push(LaneObject::default());
        ObjectLanes { objects }
    }

    /// The objects of the lanes (`u32::MAX` for a miss), field by field.
    #[inline(always)]
    pub fn gather(&self, object: U32s) -> LaneObjects {
        let miss = self.objects.len() - 1;
        if miss > SELECTED_OBJECTS {
            let object = object.to_array();
            return LaneObjects::from_lanes(|i| &self.objects[(object[i] as usize).min(miss)]);
        }
        // Few objects: each one's fields are selected into the lanes that hit it.
        let mut g = LaneObjects::splat(&self.objects[miss]);
        for (k, o) in self.objects[..miss].iter().enumerate() {
            g.select(F32s::from_bits(object.simd_eq(U32s::splat(k as u32))), o);
        }
        g
    }

    /// The BSDFs of the lanes `lanes` (lanes `lane_bsdf` of [`ObjectLanes::gather`]), whose objects are
    /// `object`; the other lanes get no model.
    #[inline(never)]
    pub fn bsdfs(&self, object: U32s, lanes: Mask) -> BsdfLanes {
        let miss = self.objects.len() - 1;
        if miss > SELECTED_OBJECTS {
            let (object, lanes) = (object.to_array(), to_bools(lanes));
            return BsdfLanes::from_lanes(|i| &self.objects[if lanes[i] { object[i] as usize } else { miss }].bsdf);
        }
        let mut b = BsdfLanes::default();
        for (k, o) in self.objects[..miss].iter().enumerate().filter(|(_, o)| o.lane_bsdf) {
            let this = F32s::from_bits(object.simd_eq(U32s::splat(k as u32))) & lanes;
            b = BsdfLanes::select(this, &BsdfLanes::splat(&o.bsdf), &b);
        }
        b
    }

    /// The conductors of the lanes `metal`, whose objects are `object`.
    #[inline(never)]
    pub fn conductors(&self, object: U32s, metal: Mask) -> ConductorLanes {
        let (object, metal) = (object.to_array(), to_bools(metal));
        ConductorLanes::from_lanes(|i| {
            if metal[i] { self.objects[object[i] as usize].conductor } else { Default::default() }
        })
    }
}

/// [`ObjectLanes`]' objects in the lanes of a packet.
pub struct LaneObjects {
    /// The lanes shaded lane-wise as Lambert surfaces.
    pub lambert: Mask,
    /// The lanes shaded lane-wise as conductors.
    pub metal: Mask,
    /// The lanes shaded lane-wise through `bsdfs` by the direct integrator.
    pub lane_bsdf: Mask,
    /// The lanes the path tracer shades so.
    pub lane_sampled: Mask,
    /// The lanes whose AOVs are taken lane-wise.
    pub albedo_known: Mask,
    sphere: Mask,
    center_or_normal: Vec3s,
    radius: F32s,
    /// The Lambert BSDF's constant value (meaningful on the `lambert` lanes).
    pub f: Vec3s,
    /// The albedo AOV's value (meaningful on the lanes `albedo_known`).
    pub albedo: Vec3s,
}

impl LaneObjects {
    /// Lane `i` is `object(i)`.
    #[inline(always)]
    fn from_lanes<'a>(object: impl Fn(usize) -> &'a LaneObject) -> Self {
        let objects: [&LaneObject; LANES] = std::array::from_fn(object);
        let (mut center_or_normal, mut f, mut albedo) = (Vec3s::default(), Vec3s::default(), Vec3s::default());
        for (i, o) in objects.iter().enumerate() {
            center_or_normal.set_lane(i, o.center_or_normal);
            f.set_lane(i, o.f);
            albedo.set_lane(i, o.albedo);
        }
        LaneObjects {
            lambert: from_bools(&objects.map(|o| o.lambert)),
            metal: from_bools(&objects.map(|o| o.metal)),
            lane_bsdf: from_bools(&objects.map(|o| o.lane_bsdf)),
            lane_sampled: from_bools(&objects.map(|o| o.lane_sampled)),
            albedo_known: from_bools(&objects.map(|o| o.albedo_known)),
            sphere: from_bools(&objects.map(|o| o.sphere)),
            center_or_normal,
            radius: F32s::new(objects.map(|o| o.radius)),
            f,
            albedo,
        }
    }

    /// Every lane `o`.
    #[inline(always)]
    fn splat(o: &LaneObject) -> Self {
        LaneObjects {
            lambert: splat_mask(o.lambert),
            metal: splat_mask(o.metal),
            lane_bsdf: splat_mask(o.lane_bsdf),
            lane_sampled: splat_mask(o.lane_sampled),
            albedo_known: splat_mask(o.albedo_known),
            sphere: splat_mask(o.sphere),
            center_or_normal: Vec3s::splat(o.center_or_normal),
            radius: F32s::splat(o.radius),
            f: Vec3s::splat(o.f),
            albedo: Vec3s::splat(o.albedo),
        }
    }

    /// The lanes of `this` become `o`.
    #[inline(always)]
    fn select(&mut self, this: Mask, o: &LaneObject) {
        let o = LaneObjects::splat(o);
        self.lambert = select(this, o.lambert, self.lambert);
        self.metal = select(this, o.metal, self.metal);
        self.lane_bsdf = select(this, o.lane_bsdf, self.lane_bsdf);
        self.lane_sampled = select(this, o.lane_sampled, self.lane_sampled);
        self.albedo_known = select(this, o.albedo_known, self.albedo_known);
        self.sphere = select(this, o.sphere, self.sphere);
        self.center_or_normal = Vec3s::select(this, o.center_or_normal, self.center_or_normal);
        self.radius = select(this, o.radius, self.radius);
        self.f = Vec3s::select(this, o.f, self.f);
        self.albedo = Vec3s::select(this, o.albedo, self.albedo);
    }

    /// The points at distance `t` along `rays` on these objects and their geometric normals, as
    /// [`Shape::surface`] computes them (meaningful on the lanes shaded lane-wise).
    #[inline(always)]
    pub fn surfaces(&self, rays: &Rays, t: F32s) -> LaneSurfaces {
        let at = rays.origin + rays.dir * t;
        // Sphere::project, then Sphere::normal_at.
        let center = self.center_or_normal;
        let on_sphere = sphere::project(center, self.radius, at);
        let sphere_normal = (on_sphere - center).normalize();
        LaneSurfaces {
            point: Vec3s::select(self.sphere, on_sphere, at),
            normal: Vec3s::select(self.sphere, sphere_normal, self.center_or_normal),
        }
    }
}

/// Hit points lane-wise.
pub struct LaneSurfaces {
    /// The points, on the surfaces.
    pub point: Vec3s,
    /// The unit geometric normals, as the shapes orient them (not turned toward the rays).
    pub normal: Vec3s,
}
