//! Objects: a shape placed in the world by an optional transform, with the indices of its material and
//! of the light it is; and [`Hit`], the world-space record of where a ray meets one.

use super::mesh::MeshPacketHits;
use super::packet::Rays;
use super::{PrimHit, Ray, Shape, SurfacePoint, Tangents, Transform};
use crate::accel::Aabb;
use crate::simd::F32s;
use glam::{Vec2, Vec3};

/// A shape with its material, placed by an optional transform, and the light it is when it emits.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// Geometry, in object space.
    pub shape: Shape,
    /// Object to world; `None` is the identity (the shape is given in world space).
    pub transform: Option<Transform>,
    /// Index into the scene's materials ([`crate::scene::Scene::materials`]).
    pub material: u32,
    /// Index into the scene's lights ([`crate::scene::Scene::lights`]) when the object is an area light's
    /// surface.
    pub light: Option<u32>,
}

impl Object {
    /// An untransformed object.
    pub fn new(shape: Shape, material: u32) -> Self {
        Object { shape, transform: None, material, light: None }
    }

    /// The nearest hit in `(0, t_max)`, the distance in world units.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<PrimHit> {
        match &self.transform {
            None => self.shape.intersect(ray, t_max),
            Some(tr) => {
                let (local, scale) = tr.ray_to_object(ray);
                let h = self.shape.intersect(&local, t_max * scale)?;
                let t = h.t / scale;
                (t < t_max).then_some(PrimHit { t, ..h })
            }
        }
    }

    /// Whether the object lies along `ray` in `(0, t_max)`.
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        match &self.transform {
            None => self.shape.occluded(ray, t_max),
            Some(tr) => {
                let (local, scale) = tr.ray_to_object(ray);
                self.shape.occluded(&local, t_max * scale)
            }
        }
    }

    /// For a mesh object, [`Object::intersect`] on the lanes of `active` (bits) of a coherent packet
    /// ([`Mesh::intersect_packet`]), each lane's search reaching `search` (≥ `bound`) and its hits kept
    /// in [`ObjectPacketHits::hits`] when nearer than `bound`, as [`Object::intersect`] with `t_max =
    /// bound` keeps them, bit for bit; the lanes whose hit reached `search` only are
    /// [`ObjectPacketHits::beyond`], those the mesh could not decide alone `hits.tied`. `None` for other
    /// shapes, packets of fewer than [`MIN_PACKET_LANES`] lanes and incoherent ones.
    #[inline]
    pub fn intersect_mesh_packet(
        &self,
        rays: &Rays,
        bound: F32s,
        search: F32s,
        active: u32,
    ) -> Option<ObjectPacketHits> {
        let Shape::Mesh(mesh) = &self.shape else { return None };
        if active.count_ones() < MIN_PACKET_LANES {
            return None;
        }
        let (mut hits, accepted) = match &self.transform {
            None => {
                let h = mesh.intersect_packet(&rays.origin, &rays.dir, search, active)?;
                (h, h.t.simd_lt(bound))
            }
            Some(tr) => {
                let (origin, dir, scale) = tr.rays_to_object(&rays.origin, &rays.dir);
                let mut h = mesh.intersect_packet(&origin, &dir, search * scale, active)?;
                // As `Object::intersect`: inside the local bound, and nearer than `bound` once scaled back.
                let t = h.t / scale;
                let accepted = h.t.simd_lt(bound * scale) & t.simd_lt(bound);
                h.t = t;
                (h, accepted)
            }
        };
        let accepted = accepted.to_bitmask() & hits.found;
        let beyond = hits.found & !accepted;
        hits.found = accepted;
        Some(ObjectPacketHits { hits, beyond })
    }

    /// For a mesh object, [`Object::occluded`] on the lanes of `active` (bits) of a coherent packet, as
    /// bits; `None` as for [`Object::intersect_mesh_packet`].
    #[inline]
    pub fn occluded_mesh_packet(&self, rays: &Rays, t_max: F32s, active: u32) -> Option<u32> {
        let Shape::Mesh(mesh) = &self.shape else { return None };
        if active.count_ones() < MIN_PACKET_LANES {
            return None;
        }
        match &self.transform {
            None => mesh.occluded_packet(&rays.origin, &rays.dir, t_max, active),
            Some(tr) => {
                let (origin, dir, scale) = tr.rays_to_object(&rays.origin, &rays.dir);
                mesh.occluded_packet(&origin, &dir, t_max * scale, active)
            }
        }
    }

    /// The world-space surface at a hit found by [`Object::intersect`], with texture coordinates when
    /// `with_uv` ([`Shape::surface`]).
    pub fn surface(&self, ray: &Ray, hit: &PrimHit, with_uv: bool) -> SurfacePoint {
        match &self.transform {
            None => self.shape.surface(ray, hit, with_uv),
            Some(tr) => {
                let (local, scale) = tr.ray_to_object(ray);
                let s = self.shape.surface(&local, &PrimHit { t: hit.t * scale, ..*hit }, with_uv);
                SurfacePoint {
                    point: tr.point_to_world(s.point),
                    geometric_normal: tr.normal_to_world(s.geometric_normal),
                    shading_normal: tr.normal_to_world(s.shading_normal),
                    uv: s.uv,
                }
            }
        }
    }

    /// ∂p/∂u and ∂p/∂v in world space at `point` (world space) of primitive `prim`.
    pub fn tangents(&self, prim: u32, point: Vec3) -> Tangents {
        match &self.transform {
            None => self.shape.tangents(prim, point),
            Some(tr) => {
                let t = self.shape.tangents(prim, tr.point_to_object(point));
                Tangents { dpdu: tr.vector_to_world(t.dpdu), dpdv: tr.vector_to_world(t.dpdv) }
            }
        }
    }

    /// The world box (`None` when unbounded).
    pub fn bounds(&self) -> Option<Aabb> {
        let b = self.shape.bounds()?;
        Some(match &self.transform {
            None => b,
            Some(tr) => tr.bounds_to_world(&b),
        })
    }
}

/// Packets with fewer live lanes than this are traced one ray at a time: a packet's walk of a tree
/// costs about what a few rays' walks do.
pub const MIN_PACKET_LANES: u32 = 4;

/// What [`Object::intersect_mesh_packet`] finds.
#[derive(Clone, Copy, Debug)]
pub struct ObjectPacketHits {
    /// The hits, distances in world units; `found` the lanes hit nearer than the bound.
    pub hits: MeshPacketHits,
    /// The lanes hit between the bound and the search's reach.
    pub beyond: u32,
}

/// The nearest intersection along a ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance along the ray.
    pub t: f32,
    /// The point, on the surface.
    pub point: Vec3,
    /// Unit geometric normal (not turned toward the ray): for offsets and light-leak tests.
    pub normal: Vec3,
    /// Unit shading normal, on the same side as `normal`: the BSDF's frame.
    pub shading_normal: Vec3,
    /// Texture coordinates (v up; zero unless the scene reads them, [`crate::scene::Scene::needs_uv`]).
    pub uv: Vec2,
    /// Index into the scene's objects ([`crate::scene::Scene::objects`]).
    pub object: u32,
    /// The triangle of a mesh (0 for other shapes).
    pub prim: u32,
}
