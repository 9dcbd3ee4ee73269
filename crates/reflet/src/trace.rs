//! Ray queries against a scene's objects: its top level (blocks of simple shapes, a BVH over the other
//! bounded objects, planes beside them), searched for the nearest hit or for any hit, for one ray or for
//! a packet of [`LANES`] rays at once.
//!
//! A packet search tests the analytic shapes on every lane at once ([`crate::geometry::packet`]) and
//! keeps the results lane-wise, so that its callers can shade lane-wise too; it gives each lane the hit
//! the one-ray search gives, bit for bit (the tests compare them).

use crate::accel::{Aabb, Bvh, BvhStats, TraversalRay};
use crate::geometry::packet::{self, Rays};
use crate::geometry::shape_lanes::{BLOCK_SHAPES, ShapeBlock};
use crate::geometry::{Object, PrimHit, Ray, Shape};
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

    /// [`TopLevel::nearest_packet`]'s test of object `i`, which has no packet form, one lane at a time.
    #[inline(never)]
    fn nearest_one_by_one(objects: &[Object], i: u32, rays: &Rays, t_max: F32s, mut hits: PacketHits) -> PacketHits {
        let o = &objects[i as usize];
        for lane in (0..LANES).filter(|&l| t_max.as_array()[l] > 0.0) {
            let ray = rays.get(lane);
            if let Some(h) = o.intersect(&ray, hits.t.as_array()[lane]) {
                hits.set(lane, i, h);
            }
        }
        hits
    }

    /// [`TopLevel::nearest_packet`]'s search of the BVH, one lane at a time.
    #[inline(never)]
    fn nearest_in_bvh_one_by_one(
        &self,
        objects: &[Object],
        rays: &Rays,
        t_max: F32s,
        mut hits: PacketHits,
    ) -> PacketHits {
        for lane in (0..LANES).filter(|&l| t_max.as_array()[l] > 0.0) {
            let ray = rays.get(lane);
            let mut found = hits.get(lane);
            let mut t = hits.t.as_array()[lane];
            self.nearest_in_bvh(objects, &ray, &mut t, &mut found);
            if let Some((i, h)) = found {
                hits.set(lane, i, h);
            }
        }
        hits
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

    /// [`TopLevel::occluded_packet`]'s test of object `o` (which has no packet form), or with `None` of
    /// the BVH, one lane at a time on the lanes not yet `blocked`.
    #[inline(never)]
    fn occluded_one_by_one(
        &self,
        objects: &[Object],
        o: Option<&Object>,
        rays: &Rays,
        t_max: F32s,
        blocked: Mask,
    ) -> Mask {
        let mut out = to_bools(blocked);
        for (lane, blocked) in out.iter_mut().enumerate() {
            let t_max = t_max.as_array()[lane];
            if t_max > 0.0 && !*blocked {
                let ray = rays.get(lane);
                *blocked = match o {
                    Some(o) => o.occluded(&ray, t_max),
                    None => self.occluded_in_bvh(objects, &ray, t_max),
                };
            }
        }
        from_bools(&out)
    }
}
