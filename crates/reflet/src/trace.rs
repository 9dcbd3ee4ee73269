//! Ray queries against a scene's objects: its top level (blocks of simple shapes, a BVH over the other
//! bounded objects, planes beside them), searched for the nearest hit or for any hit, for one ray or for
//! a packet of [`LANES`] rays at once.
//!
//! A packet search tests the analytic shapes on every lane at once ([`crate::geometry::packet`]) and
//! keeps the results lane-wise, so that its callers can shade lane-wise too; it gives each lane the hit
//! the one-ray search gives, bit for bit (the tests compare them).

use crate::accel::packet::lanes_mask;
use crate::accel::{Aabb, Bvh, BvhStats, PacketTraversal, TraversalRay};
use crate::geometry::packet::{self, Rays};
use crate::geometry::shape_lanes::{BLOCK_SHAPES, ShapeBlock};
use crate::geometry::{MIN_PACKET_LANES, Object, PrimHit, Ray, Shape};
use crate::simd::{F32s, LANES, Mask, U32s, from_bools, select, select_u32, to_bools};

/// What [`TopLevel::nearest_packet`] finds along each lane of a packet, lane-wise.
#[derive(Clone, Copy, Debug)]
pub struct PacketHits {
    /// Distance to the nearest hit (the lane's `t_max` when there is none).
    pub t: F32s,
    /// Index of the object hit, `u32::MAX` for none.
    pub object: U32s,
    /// The hits found by scalar tests, if any (the analytic shapes' hits are `PrimHit::at(t)`): kept
    /// apart, so that packets of analytic shapes only keep theirs in registers.
    scalar: Option<ScalarHits>,
}

/// The lanes of a [`PacketHits`] whose hit a scalar test found, with their records.
#[derive(Clone, Copy, Debug)]
struct ScalarHits {
    /// The lanes, as bits.
    lanes: u32,
    prim: [PrimHit; LANES],
}

impl PacketHits {
    /// Lane `lane`'s hit: the object and what its intersection test returned.
    #[inline]
    pub fn get(&self, lane: usize) -> Option<(u32, PrimHit)> {
        let t = self.t.as_array()[lane];
        let prim = match &self.scalar {
            Some(s) if s.lanes & (1 << lane) != 0 => s.prim[lane],
            _ => PrimHit::at(t),
        };
        let object = self.object.as_array()[lane];
        (object != u32::MAX).then_some((object, prim))
    }

    /// The lanes that hit something.
    #[inline(always)]
    pub fn hit(&self) -> Mask {
        F32s::from_bits(self.object.simd_ne(U32s::splat(u32::MAX)))
    }

    /// Lane `lane` as in `from`.
    #[inline]
    fn copy_lane(&mut self, from: &PacketHits, lane: usize) {
        self.t.as_mut_array()[lane] = from.t.as_array()[lane];
        self.object.as_mut_array()[lane] = from.object.as_array()[lane];
        let from_scalar = from.scalar.filter(|s| s.lanes & (1 << lane) != 0);
        match (from_scalar, &mut self.scalar) {
            (Some(f), _) => {
                let s = self.scalar.get_or_insert(ScalarHits { lanes: 0, prim: [PrimHit::at(0.0); LANES] });
                s.lanes |= 1 << lane;
                s.prim[lane] = f.prim[lane];
            }
            (None, Some(s)) => s.lanes &= !(1 << lane),
            (None, None) => {}
        }
    }

    /// Lane `lane` hit `object` as the scalar test found it.
    #[inline]
    fn set(&mut self, lane: usize, object: u32, hit: PrimHit) {
        self.t.as_mut_array()[lane] = hit.t;
        self.object.as_mut_array()[lane] = object;
        let s = self.scalar.get_or_insert(ScalarHits { lanes: 0, prim: [PrimHit::at(0.0); LANES] });
        s.lanes |= 1 << lane;
        s.prim[lane] = hit;
    }
}

/// Up to this many bounded objects are tested one by one rather than through the BVH: for the seed's
/// scenes (a sphere and a plane) a traversal costs more than the tests it would skip.
const LINEAR_TOP_LEVEL: usize = 4;

/// Up to this many untransformed spheres, quads and disks are tested in blocks of [`BLOCK_SHAPES`]
/// ([`ShapeBlock`]) rather than through the BVH: a Cornell box is two blocks, cheaper than the traversal
/// that would reach most of its walls anyway. Four blocks of each kind still cost less than a traversal.
const MAX_BLOCKED: usize = 4 * BLOCK_SHAPES;

/// The scene's top level: blocks of simple shapes, a BVH over the other bounded objects, and the
/// unbounded ones (planes) beside them. Its queries take the objects it was built over.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TopLevel {
    /// Empty when there are at most [`LINEAR_TOP_LEVEL`] bounded objects, or when the blocks hold them
    /// all.
    bvh: Bvh,
    /// Object indices in the BVH's leaf order; with no BVH, the bounded objects tested one by one.
    bounded: Vec<u32>,
    /// Objects without a box, tested one by one.
    unbounded: Vec<u32>,
    /// Blocks of spheres, quads and disks, with the object of each lane (`u32::MAX` when unused).
    blocks: Vec<(ShapeBlock, [u32; BLOCK_SHAPES])>,
    /// The blocks' objects, block by block and lane by lane: the packet searches test them one by one
    /// against all their rays at once, in the order that keeps the blocks' choice among equal distances.
    blocked: Vec<u32>,
}

impl TopLevel {
    /// Builds the top level over `objects`.
    pub fn build(objects: &[Object]) -> Self {
        let mut boxes = Vec::new();
        let mut ids = Vec::new();
        let mut unbounded = Vec::new();
        for (i, o) in objects.iter().enumerate() {
            match o.bounds().filter(Aabb::is_finite) {
                Some(b) => {
                    boxes.push(b);
                    ids.push(i as u32);
                }
                None => unbounded.push(i as u32),
            }
        }
        if boxes.len() <= LINEAR_TOP_LEVEL {
            return TopLevel { bvh: Bvh::default(), bounded: ids, unbounded, blocks: Vec::new(), blocked: Vec::new() };
        }
        let blockable = |i: u32| {
            let o = &objects[i as usize];
            o.transform.is_none() && ShapeBlock::kind_of(&o.shape).is_some()
        };
        let blocks = if ids.iter().filter(|&&i| blockable(i)).count() <= MAX_BLOCKED {
            Self::blocks(objects, ids.iter().copied().filter(|&i| blockable(i)))
        } else {
            Vec::new()
        };
        let blocked = blocks.iter().flat_map(|(_, lanes)| lanes.iter().copied().filter(|&i| i != u32::MAX)).collect();
        let (boxes, ids): (Vec<Aabb>, Vec<u32>) =
            boxes.into_iter().zip(ids).filter(|&(_, i)| blocks.is_empty() || !blockable(i)).unzip();
        if ids.is_empty() {
            return TopLevel { bvh: Bvh::default(), bounded: ids, unbounded, blocks, blocked };
        }
        let bvh = Bvh::build_with_leaf_size(&boxes, 1);
        let bounded = bvh.primitive_order().iter().map(|&k| ids[k as usize]).collect();
        TopLevel { bvh, bounded, unbounded, blocks, blocked }
    }

    /// The objects `ids` in blocks of one kind each, in increasing object order within a block.
    fn blocks(objects: &[Object], ids: impl Iterator<Item = u32>) -> Vec<(ShapeBlock, [u32; BLOCK_SHAPES])> {
        let kind = |i: &u32| ShapeBlock::kind_of(&objects[*i as usize].shape);
        let mut ids: Vec<u32> = ids.collect();
        ids.sort_by_key(|i| (kind(i), *i));
        let mut blocks = Vec::new();
        for run in ids.chunk_by(|a, b| kind(a) == kind(b)) {
            for chunk in run.chunks(BLOCK_SHAPES) {
                let first = &objects[chunk[0] as usize].shape;
                let mut block = ShapeBlock::for_shape(first).expect("a blockable shape");
                let mut lanes = [u32::MAX; BLOCK_SHAPES];
                for (lane, &i) in chunk.iter().enumerate() {
                    block.set(lane, &objects[i as usize].shape);
                    lanes[lane] = i;
                }
                blocks.push((block, lanes));
            }
        }
        blocks
    }

    /// How many blocks of simple shapes the top level tests.
    pub fn block_count(&self) -> usize {
        self.blocks.len()
    }

    /// The BVH's size.
    pub fn bvh_stats(&self) -> BvhStats {
        self.bvh.stats()
    }
}

impl TopLevel {
    /// The objects tested one by one: the unbounded ones, and the bounded ones too when there is no BVH.
    #[inline]
    fn linear_objects(&self) -> impl Iterator<Item = u32> + '_ {
        let bounded = if self.bvh.is_empty() { &self.bounded[..] } else { &[] };
        self.unbounded.iter().chain(bounded).copied()
    }

    /// The nearest of `objects` along `ray` closer than `t_max`: its index and what its test returned.
    #[inline]
    pub fn nearest(&self, objects: &[Object], ray: &Ray, t_max: f32) -> Option<(u32, PrimHit)> {
        let mut nearest = t_max;
        let mut found: Option<(u32, PrimHit)> = None;
        for i in self.linear_objects() {
            if let Some(h) = objects[i as usize].intersect(ray, nearest) {
                nearest = h.t;
                found = Some((i, h));
            }
        }
        self.nearest_in_blocks(ray, &mut nearest, &mut found);
        self.nearest_in_bvh(objects, ray, &mut nearest, &mut found);
        found
    }

    /// The nearest hit among the objects of the BVH, if nearer than `*nearest`.
    #[inline]
    fn nearest_in_bvh(&self, objects: &[Object], ray: &Ray, nearest: &mut f32, found: &mut Option<(u32, PrimHit)>) {
        if self.bvh.is_empty() {
            return;
        }
        self.bvh.traverse::<false>(&TraversalRay::new(ray.origin, ray.dir), nearest, |first, count, t_max| {
            let mut hit = false;
            for &i in &self.bounded[first..first + count] {
                if let Some(h) = objects[i as usize].intersect(ray, *t_max) {
                    *t_max = h.t;
                    *found = Some((i, h));
                    hit = true;
                }
            }
            hit
        });
    }

    /// The nearest hit among the blocks of shapes, if nearer than `*nearest` (ties go to the first lane
    /// of the first block).
    #[inline]
    fn nearest_in_blocks(&self, ray: &Ray, nearest: &mut f32, found: &mut Option<(u32, PrimHit)>) {
        for (block, objects) in &self.blocks {
            if let Some((t, lane)) = block.nearest(ray, *nearest) {
                *nearest = t;
                *found = Some((objects[lane], PrimHit::at(t)));
            }
        }
    }

    /// Whether any of `objects` lies along `ray` closer than `t_max`.
    #[inline]
    pub fn occluded(&self, objects: &[Object], ray: &Ray, t_max: f32) -> bool {
        self.linear_objects().any(|i| objects[i as usize].occluded(ray, t_max))
            || self.blocks.iter().any(|(block, _)| block.any_hit(ray, t_max))
            || self.occluded_in_bvh(objects, ray, t_max)
    }

    /// Whether an object of the BVH lies along `ray` closer than `t_max`.
    #[inline]
    fn occluded_in_bvh(&self, objects: &[Object], ray: &Ray, t_max: f32) -> bool {
        if self.bvh.is_empty() {
            return false;
        }
        let mut t = t_max;
        self.bvh.traverse::<true>(&TraversalRay::new(ray.origin, ray.dir), &mut t, |first, count, t_max| {
            self.bounded[first..first + count].iter().any(|&i| objects[i as usize].occluded(ray, *t_max))
        })
    }

    /// The distances to object `o` along the lanes of `rays` (`f32::INFINITY` for a miss, as for lanes
    /// whose `t_max` is 0), if it has a packet form.
    #[inline(always)]
    fn packet_distances(o: &Object, rays: &Rays, t_max: F32s) -> Option<F32s> {
        if o.transform.is_some() {
            return None;
        }
        Some(match &o.shape {
            Shape::Sphere(s) => packet::intersect_sphere(s, rays, t_max),
            Shape::Plane(s) => packet::intersect_plane(s, rays, t_max),
            Shape::Quad(s) => packet::intersect_quad(s, rays, t_max),
            Shape::Disk(s) => packet::intersect_disk(s, rays, t_max),
            Shape::Triangle(_) | Shape::Mesh(_) => return None,
        })
    }

    /// The nearest object along each lane of `rays` closer than its `t_max` (0 for an unused lane):
    /// [`TopLevel::nearest`] on every lane, the analytic shapes tested on every lane at once and the
    /// results kept lane-wise. Inlined, so that a caller's packet stays in registers; the objects without
    /// a packet form are tested out of line.
    #[inline(always)]
    pub fn nearest_packet(&self, objects: &[Object], rays: &Rays, t_max: F32s) -> PacketHits {
        let mut hits = PacketHits { t: t_max, object: U32s::splat(u32::MAX), scalar: None };
        // The blocks' shapes all have a packet form.
        for i in self.linear_objects().chain(self.blocked.iter().copied()) {
            let o = &objects[i as usize];
            match Self::packet_distances(o, rays, hits.t) {
                Some(t) => {
                    let closer = t.simd_lt(hits.t);
                    hits.t = select(closer, t, hits.t);
                    hits.object = select_u32(closer, U32s::splat(i), hits.object);
                    if let Some(s) = &mut hits.scalar {
                        s.lanes &= !closer.to_bitmask();
                    }
                }
                None => hits = Self::nearest_one_by_one(objects, i, rays, t_max, hits),
            }
        }
        if !self.bvh.is_empty() {
            hits = self.nearest_in_bvh_one_by_one(objects, rays, t_max, hits);
        }
        hits
    }

    /// [`TopLevel::nearest_packet`]'s test of object `i`, which has no analytic packet form: a mesh
    /// by a packet traversal when the packet is coherent ([`Object::intersect_mesh_packet`]), anything
    /// else (and the lanes a packet leaves undecided) one lane at a time.
    #[inline(never)]
    fn nearest_one_by_one(objects: &[Object], i: u32, rays: &Rays, t_max: F32s, mut hits: PacketHits) -> PacketHits {
        let o = &objects[i as usize];
        let mut rest = t_max.simd_gt(F32s::ZERO).to_bitmask();
        if let Some(m) = o.intersect_mesh_packet(rays, hits.t, hits.t, rest) {
            for lane in lanes_of(m.hits.found & !m.hits.tied) {
                hits.set(lane, i, m.hits.get(lane).expect("a lane found"));
            }
            rest = m.hits.tied;
        }
        for lane in lanes_of(rest) {
            let ray = rays.get(lane);
            if let Some(h) = o.intersect(&ray, hits.t.as_array()[lane]) {
                hits.set(lane, i, h);
            }
        }
        hits
    }

    /// [`TopLevel::nearest_packet`]'s search of the BVH: by a packet traversal when the packet is
    /// coherent ([`TopLevel::nearest_in_bvh_packet`]), else one lane at a time.
    #[inline(never)]
    fn nearest_in_bvh_one_by_one(&self, objects: &[Object], rays: &Rays, t_max: F32s, hits: PacketHits) -> PacketHits {
        let active = t_max.simd_gt(F32s::ZERO).to_bitmask();
        let (mut hits, rest) = match self.nearest_in_bvh_packet(objects, rays, active, hits) {
            Some((packet, undecided)) => (packet, undecided),
            None => (hits, active),
        };
        let before = hits;
        for lane in lanes_of(rest) {
            let ray = rays.get(lane);
            let mut found = before.get(lane);
            let mut t = before.t.as_array()[lane];
            self.nearest_in_bvh(objects, &ray, &mut t, &mut found);
            if let Some((i, h)) = found {
                hits.set(lane, i, h);
            }
        }
        hits
    }

    /// The packet form of [`TopLevel::nearest_in_bvh`] on the lanes of `active` (bits): `None` when the
    /// packet is not coherent, else the hits and the lanes left undecided (restored to `hits`' state),
    /// which the one-ray search must take.
    ///
    /// The one-ray search visits the objects in its own order and keeps the first of equal distances;
    /// the packet's order differs. So each object is searched a little past the nearest hit so far
    /// ([`loosened`]): a lane where another object's hit comes that close to its nearest one (a tie, or
    /// nearly, where rounding in the transforms could decide) is left undecided, and every other lane
    /// has one nearest object whatever the order.
    fn nearest_in_bvh_packet(
        &self,
        objects: &[Object],
        rays: &Rays,
        active: u32,
        hits: PacketHits,
    ) -> Option<(PacketHits, u32)> {
        if active.count_ones() < MIN_PACKET_LANES {
            return None;
        }
        let traversal = PacketTraversal::new(&rays.origin, &rays.dir, active)?;
        let before = hits;
        let mut hits = hits;
        let mut undecided = 0u32;
        let mut reach = loosened(hits.t);
        self.bvh.traverse_packet::<false>(&traversal, &mut reach, |first, count, lanes, reach| {
            let old = hits.t;
            let mask = lanes_mask(lanes);
            for &i in &self.bounded[first..first + count] {
                let o = &objects[i as usize];
                let bound = hits.t;
                let search = mask.select(loosened(bound), F32s::ZERO);
                if let Some(t) = Self::packet_distances(o, rays, search) {
                    let closer = t.simd_lt(bound) & mask;
                    undecided |= (t.simd_lt(F32s::splat(f32::INFINITY)) & !closer & mask).to_bitmask();
                    hits.t = select(closer, t, hits.t);
                    hits.object = select_u32(closer, U32s::splat(i), hits.object);
                    if let Some(s) = &mut hits.scalar {
                        s.lanes &= !closer.to_bitmask();
                    }
                    continue;
                }
                let mut rest = lanes;
                if let Some(m) = o.intersect_mesh_packet(rays, bound, search, lanes) {
                    undecided |= m.beyond | m.hits.tied;
                    for lane in lanes_of(m.hits.found & !m.hits.tied) {
                        hits.set(lane, i, m.hits.get(lane).expect("a lane found"));
                    }
                    rest = 0;
                }
                for lane in lanes_of(rest) {
                    let ray = rays.get(lane);
                    let b = bound.as_array()[lane];
                    if o.intersect(&ray, search.as_array()[lane]).is_some() {
                        match o.intersect(&ray, b) {
                            Some(h) => hits.set(lane, i, h),
                            None => undecided |= 1 << lane,
                        }
                    }
                }
            }
            let closer = hits.t.simd_lt(old) & mask;
            *reach = closer.select(loosened(hits.t), *reach);
            closer.to_bitmask()
        });
        for lane in lanes_of(undecided) {
            hits.copy_lane(&before, lane);
        }
        Some((hits, undecided))
    }

    /// [`TopLevel::occluded`] for each lane of `rays` with its `t_max` (0 for an unused lane, which is
    /// reported unoccluded), as a mask. Inlined, like [`TopLevel::nearest_packet`].
    #[inline(always)]
    pub fn occluded_packet(&self, objects: &[Object], rays: &Rays, t_max: F32s) -> Mask {
        let mut blocked = Mask::ZERO;
        for i in self.linear_objects().chain(self.blocked.iter().copied()) {
            let o = &objects[i as usize];
            match Self::packet_distances(o, rays, t_max) {
                Some(t) => blocked |= t.simd_lt(F32s::splat(f32::INFINITY)),
                None => blocked = self.occluded_one_by_one(objects, Some(o), rays, t_max, blocked),
            }
        }
        if !self.bvh.is_empty() {
            blocked = self.occluded_one_by_one(objects, None, rays, t_max, blocked);
        }
        blocked
    }

    /// [`TopLevel::occluded_packet`]'s test of object `o` (which has no analytic packet form), or with
    /// `None` of the BVH, on the lanes not yet `blocked`: a mesh or the BVH by a packet traversal when
    /// the packet is coherent, else one lane at a time.
    #[inline(never)]
    fn occluded_one_by_one(
        &self,
        objects: &[Object],
        o: Option<&Object>,
        rays: &Rays,
        t_max: F32s,
        blocked: Mask,
    ) -> Mask {
        let open = t_max.simd_gt(F32s::ZERO).to_bitmask() & !blocked.to_bitmask();
        if open == 0 {
            return blocked;
        }
        let packet = match o {
            Some(o) => o.occluded_mesh_packet(rays, t_max, open),
            None => self.occluded_in_bvh_packet(objects, rays, t_max, open),
        };
        if let Some(hit) = packet {
            return blocked | lanes_mask(hit);
        }
        let mut out = to_bools(blocked);
        for lane in lanes_of(open) {
            let t_max = t_max.as_array()[lane];
            let ray = rays.get(lane);
            out[lane] = match o {
                Some(o) => o.occluded(&ray, t_max),
                None => self.occluded_in_bvh(objects, &ray, t_max),
            };
        }
        from_bools(&out)
    }

    /// The packet form of [`TopLevel::occluded_in_bvh`] on the lanes of `open` (bits), as bits; `None`
    /// when the packet is not coherent. Which object blocks a lane does not matter, so the order does
    /// not either.
    fn occluded_in_bvh_packet(&self, objects: &[Object], rays: &Rays, t_max: F32s, open: u32) -> Option<u32> {
        if open.count_ones() < MIN_PACKET_LANES {
            return None;
        }
        let traversal = PacketTraversal::new(&rays.origin, &rays.dir, open)?;
        let mut t = t_max;
        Some(self.bvh.traverse_packet::<true>(&traversal, &mut t, |first, count, lanes, t| {
            let mut hit = 0u32;
            for &i in &self.bounded[first..first + count] {
                let o = &objects[i as usize];
                let left = lanes & !hit;
                let bound = lanes_mask(left).select(*t, F32s::ZERO);
                hit |= match Self::packet_distances(o, rays, bound) {
                    Some(d) => d.simd_lt(F32s::splat(f32::INFINITY)).to_bitmask() & left,
                    None => match o.occluded_mesh_packet(rays, bound, left) {
                        Some(h) => h & left,
                        None => lanes_of(left)
                            .filter(|&l| o.occluded(&rays.get(l), t.as_array()[l]))
                            .fold(0, |m, l| m | 1 << l),
                    },
                };
                if hit == lanes {
                    break;
                }
            }
            hit
        }))
    }
}

/// The lanes of the bits `bits`, in increasing order.
#[inline]
fn lanes_of(bits: u32) -> impl Iterator<Item = usize> {
    (0..LANES).filter(move |&l| bits & (1 << l) != 0)
}

/// A little past `t`: how far past the nearest hit so far a packet searches for the hits that could
/// tie with it (a few ulps; +∞ and 0 stay).
#[inline(always)]
fn loosened(t: F32s) -> F32s {
    t * F32s::splat(1.0 + 1.0 / (1 << 20) as f32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::mesh::generate;
    use crate::geometry::{Mesh, Plane, Sphere, Transform, Triangle};
    use crate::sampling::SampleStream;
    use glam::{Affine3A, Quat, Vec3};
    use std::sync::Arc;

    fn mesh(data: crate::geometry::MeshData) -> Shape {
        Shape::Mesh(Arc::new(Mesh::new(data).expect("a valid mesh")))
    }

    fn placed(shape: Shape, scale: f32, angle: f32, at: Vec3) -> Object {
        let m = Affine3A::from_scale_rotation_translation(Vec3::splat(scale), Quat::from_rotation_y(angle), at);
        Object { transform: Transform::new(m), ..Object::new(shape, 0) }
    }

    /// A lane's hit as bits: object, distance, triangle, barycentrics.
    fn bits(h: Option<(u32, PrimHit)>) -> Option<(u32, u32, u32, u32, u32)> {
        h.map(|(o, h)| (o, h.t.to_bits(), h.prim, h.barycentric.x.to_bits(), h.barycentric.y.to_bits()))
    }

    /// Packets of rays: camera packets (one origin, directions toward a small patch), shadow packets
    /// (origins spread over a patch, toward one point, bounded short of it), packets through the
    /// vertices of a lattice (ties), and incoherent ones. Each lane has its `t_max`; some lanes unused.
    #[allow(clippy::needless_range_loop)] // lanes index several arrays at once
    fn packets(seed: u64, target: Vec3, size: f32) -> Vec<(Rays, F32s)> {
        let mut s = SampleStream::new(seed, 0, 0);
        let mut f = move || s.next_1d();
        let mut out = Vec::new();
        for k in 0..1200 {
            let kind = k % 4;
            let eye = target + Vec3::new(f() - 0.5, f() * 0.5 + 0.2, -1.0).normalize() * (3.0 + 6.0 * f()) * size;
            let patch = size * if f() < 0.5 { 0.05 } else { 0.6 };
            let centre = target + (Vec3::new(f(), f(), f()) - 0.5) * size;
            let mut rays = Rays::default();
            let mut t_max = [0.0f32; LANES];
            for lane in 0..LANES {
                if k % 7 == 0 && lane % 5 == 1 {
                    continue; // unused lane
                }
                let offset = (Vec3::new(f(), f(), f()) - 0.5) * patch;
                let (origin, dir, t) = match kind {
                    0 => (eye, centre + offset - eye, f32::INFINITY),
                    1 => {
                        let from = centre + offset;
                        let d = eye - from;
                        (from, d, d.length() * (1.0 - 1e-4))
                    }
                    2 => {
                        // Through points of the lattice of spacing size / 8 (vertices and edges of the
                        // grid meshes).
                        let q = ((centre + offset) * 8.0 / size).round() * size / 8.0;
                        (eye.round(), q - eye.round(), f32::INFINITY)
                    }
                    _ => (
                        centre + offset,
                        Vec3::new(f(), f(), f()) - 0.5,
                        if f() < 0.5 { 2.0 * size } else { f32::INFINITY },
                    ),
                };
                if dir.length() == 0.0 {
                    continue;
                }
                rays.set(lane, &Ray::new(origin, dir));
                t_max[lane] = t;
            }
            out.push((rays, F32s::new(t_max)));
        }
        out
    }

    /// Every lane of the packet searches equals the one-ray searches bit for bit, on `objects`.
    #[allow(clippy::needless_range_loop)] // lanes index several arrays at once
    fn check(objects: &[Object], target: Vec3, size: f32) {
        let top = TopLevel::build(objects);
        let (mut hits, mut blocked) = (0usize, 0usize);
        // How many packets took a packet path, and how many lanes it left undecided.
        let (mut packeted, mut undecided) = (0usize, 0u32);
        for (k, (rays, t_max)) in packets(11, target, size).iter().enumerate() {
            let active = t_max.simd_gt(F32s::ZERO).to_bitmask();
            let start = PacketHits { t: *t_max, object: U32s::splat(u32::MAX), scalar: None };
            let packet = if top.bvh.is_empty() {
                objects.iter().find_map(|o| o.intersect_mesh_packet(rays, *t_max, *t_max, active)).map(|m| m.hits.tied)
            } else {
                top.nearest_in_bvh_packet(objects, rays, active, start).map(|(_, u)| u)
            };
            if let Some(u) = packet {
                packeted += 1;
                undecided += u.count_ones();
            }
            let packet = top.nearest_packet(objects, rays, *t_max);
            let occluded = to_bools(top.occluded_packet(objects, rays, *t_max));
            for lane in 0..LANES {
                let t = t_max.as_array()[lane];
                if t <= 0.0 {
                    assert!(packet.get(lane).is_none() && !occluded[lane]);
                    continue;
                }
                let ray = rays.get(lane);
                let want = top.nearest(objects, &ray, t);
                assert_eq!(bits(packet.get(lane)), bits(want), "packet {k} lane {lane}: {ray:?} {t}");
                assert_eq!(packet.t.as_array()[lane].to_bits(), want.map_or(t, |(_, h)| h.t).to_bits());
                assert_eq!(occluded[lane], top.occluded(objects, &ray, t), "packet {k} lane {lane}: {ray:?} {t}");
                hits += usize::from(want.is_some());
                blocked += usize::from(occluded[lane]);
            }
        }
        eprintln!("{hits} hits, {blocked} blocked, {packeted} packets traced as packets, {undecided} lanes undecided");
        assert!(hits > 1000 && blocked > 1000, "{hits} hits, {blocked} blocked");
        assert!(packeted > 300, "{packeted} packets traced as packets");
    }

    #[test]
    fn a_mesh_in_packets_equals_the_one_ray_search() {
        let objects = vec![
            Object::new(mesh(generate::icosphere(4)), 0),
            Object::new(Shape::Plane(Plane { point: Vec3::new(0.0, -1.0, 0.0), normal: Vec3::Y }), 0),
        ];
        check(&objects, Vec3::ZERO, 2.0);
    }

    #[test]
    fn a_transformed_mesh_in_packets_equals_the_one_ray_search() {
        let objects = vec![
            placed(mesh(generate::icosphere(3)), 0.65, 0.35, Vec3::new(0.15, -0.2, 0.5)),
            placed(mesh(generate::grid(8)), 2.0, 0.0, Vec3::new(-1.0, -1.0, 0.0)),
            Object::new(Shape::Plane(Plane { point: Vec3::new(0.0, -1.0, 0.0), normal: Vec3::Y }), 0),
        ];
        check(&objects, Vec3::ZERO, 2.0);
    }

    /// A top-level BVH over mesh instances (two of them in the same place: ties between objects),
    /// transformed spheres, grids on the lattice, a triangle and more spheres than the blocks take.
    #[test]
    fn a_top_level_of_instances_in_packets_equals_the_one_ray_search() {
        let ico = mesh(generate::icosphere(2));
        let grid = mesh(generate::grid(4));
        let mut objects = Vec::new();
        for i in 0..6 {
            let at = Vec3::new(i as f32 - 2.5, 0.0, (i % 2) as f32);
            objects.push(placed(ico.clone(), 0.4 + 0.05 * i as f32, i as f32, at));
        }
        objects.push(placed(ico.clone(), 0.4, 0.0, Vec3::new(-2.5, 0.0, 0.0)));
        objects.push(Object::new(grid.clone(), 0));
        objects.push(placed(grid, 1.0, 0.0, Vec3::ZERO));
        objects.push(placed(
            Shape::Sphere(Sphere { center: Vec3::ZERO, radius: 1.0 }),
            0.3,
            0.5,
            Vec3::new(1.0, 1.0, 0.0),
        ));
        objects.push(Object::new(
            Shape::Triangle(Triangle {
                vertices: [Vec3::new(-3.0, -1.0, 2.0), Vec3::new(3.0, -1.0, 2.0), Vec3::new(0.0, 2.0, 2.0)],
            }),
            0,
        ));
        for i in 0..40 {
            let c = Vec3::new((i % 8) as f32 - 3.5, (i / 8) as f32 * 0.5 - 1.0, 1.5);
            objects.push(Object::new(Shape::Sphere(Sphere { center: c, radius: 0.2 }), 0));
        }
        objects.push(Object::new(Shape::Plane(Plane { point: Vec3::new(0.0, -1.0, 0.0), normal: Vec3::Y }), 0));
        let top = TopLevel::build(&objects);
        assert!(!top.bvh.is_empty());
        check(&objects, Vec3::ZERO, 3.0);
    }
}
