//! Scenes: the file format ([`desc`]), reading it ([`load`]), building the runtime scene ([`build`]),
//! and the runtime [`Scene`] the renderer reads.

pub mod build;
pub mod desc;
pub mod error;
pub mod export;
pub mod import;
pub mod load;
mod measured_file;
pub mod params;
pub mod schema;
mod texture_desc;
mod textures;

pub use error::SceneError;
pub use load::{LoadOptions, Overrides, SceneFormat, load_file, load_file_with, load_str, load_str_in};

use crate::accel::{Aabb, Bvh, BvhStats, TraversalRay};
use crate::camera::Camera;
use crate::color::Rgb;
use crate::distribution::Distribution1D;
use crate::film::Display;
use crate::geometry::packet::{self, LANES, Lanes, Rays};
use crate::geometry::shape_lanes::{BLOCK_SHAPES, ShapeBlock};
use crate::geometry::{PrimHit, Ray, Shape, SurfacePoint, Tangents, Transform};
use crate::integrator::Integrator;
use crate::light::Light;
use crate::material::{Material, Shading};
use crate::simd::{F32s, Mask, U32s, from_bools, select, select_u32, to_bools};
use glam::{Vec2, Vec3};

/// Image size, sampling and output settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Samples per pixel.
    pub spp: u32,
    /// Seed of every random number.
    pub seed: u64,
    /// The sequence the random numbers come from.
    pub sampler: crate::sampling::SamplerKind,
    /// PNG encoding.
    pub display: Display,
}

/// A shape with its material, placed by an optional transform, and the light it is when it emits.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// Geometry, in object space.
    pub shape: Shape,
    /// Object to world; `None` is the identity (the shape is given in world space).
    pub transform: Option<Transform>,
    /// Index into [`Scene::materials`].
    pub material: u32,
    /// Index into [`Scene::lights`] when the object is an area light's surface.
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
    /// Texture coordinates (v up; zero unless [`Scene::needs_uv`]).
    pub uv: Vec2,
    /// Index into [`Scene::objects`].
    pub object: u32,
    /// The triangle of a mesh (0 for other shapes).
    pub prim: u32,
}

/// What [`Scene::nearest_packet`] finds along each lane of a packet, lane-wise.
#[derive(Clone, Copy, Debug)]
pub struct PacketHits {
    /// Distance to the nearest hit (the lane's `t_max` when there is none).
    pub t: F32s,
    /// Index into [`Scene::objects`] of the object hit, `u32::MAX` for none.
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

/// Up to this many untransformed spheres, quads and disks are tested in blocks of [`LANES`]
/// ([`ShapeBlock`]) rather than through the BVH: a Cornell box is two blocks, cheaper than the traversal
/// that would reach most of its walls anyway. Four blocks of each kind still cost less than a traversal.
const MAX_BLOCKED: usize = 4 * BLOCK_SHAPES;

/// The scene's top level: blocks of simple shapes, a BVH over the other bounded objects, and the
/// unbounded ones (planes) beside them.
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

/// Sizes of the scene's geometry, for `--stats`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GeometryStats {
    /// Distinct meshes (an instanced mesh counts once).
    pub meshes: usize,
    /// Triangles stored (instanced meshes once).
    pub triangles: usize,
    /// Triangles seen (instanced meshes once per instance).
    pub instanced_triangles: usize,
    /// BVH nodes, the meshes' and the top level's.
    pub bvh_nodes: usize,
    /// SIMD blocks of spheres, quads and disks tested beside the top level's BVH.
    pub shape_blocks: usize,
    /// Bytes of meshes and BVHs.
    pub bytes: usize,
    /// Time spent loading mesh files and building BVHs, seconds.
    pub build_seconds: f64,
    /// Triangles of the meshes left out of their BVHs as repeats of another (the same corners).
    pub duplicate_triangles: usize,
    /// Triangles left out of their BVHs for having no area.
    pub degenerate_triangles: usize,
}

/// The runtime scene: validated, ready to render, read-only.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Image and sampling settings.
    pub settings: RenderSettings,
    /// The camera.
    pub camera: Camera,
    /// The integrator.
    pub integrator: Integrator,
    /// Radiance of rays that leave the scene.
    pub background: Rgb,
    /// Every surface.
    pub objects: Vec<Object>,
    /// Every material, indexed by [`Object::material`].
    pub materials: Vec<Material>,
    /// Every light.
    pub lights: Vec<Light>,
    /// Index into [`Scene::lights`] of the environment light, if there is one.
    pub environment: Option<u32>,
    /// Chooses a light in proportion to its power (`None` without lights).
    pub light_selection: Option<Distribution1D>,
    /// The file's metadata.
    pub info: desc::InfoDesc,
    /// The acceleration structure over `objects`; rebuild it with [`Scene::rebuild_accel`] after
    /// changing them.
    pub top_level: TopLevel,
    /// Things worth telling the user that did not stop the build (an absent MTL file, say).
    pub warnings: Vec<String>,
    /// Geometry sizes and build time.
    pub geometry_stats: GeometryStats,
    /// Whether a material reads texture coordinates: hits compute them only then.
    pub needs_uv: bool,
    /// A hash of everything in the description that changes the film's samples, except the sample count
    /// and the seed (see [`content_hash`]): a checkpoint stores it, and resuming against a scene with
    /// another hash is refused.
    pub content_hash: u64,
    /// Every file read to build the scene (the scene file, meshes, textures, …): no output may replace
    /// one of them ([`crate::io::check_output`]).
    pub inputs: Vec<crate::io::FileId>,
}

/// The hash a [`Scene`] built from `desc` carries: 64-bit FNV-1a over the canonical JSON of the
/// description with the fields that do not change the samples of pixel `(x, y)`'s sample `i` cleared:
/// `[info]` (metadata), `render.display` (how the film is developed, not what it holds), and
/// `render.spp` and `render.seed` (a checkpoint stores those apart, so that a mismatch gets its own
/// message). Being a hash of the parsed description, it does not change when a file is reformatted,
/// commented, reordered, converted between TOML and JSON, or when a default is written out.
///
/// Assets read from other files (meshes, textures) must be folded in by the builder with
/// [`ContentHasher::write`], since the description only names them.
pub fn content_hash(desc: &desc::SceneDesc) -> u64 {
    content_hasher(desc).finish()
}

/// The hasher behind [`content_hash`], for the builder to fold in the assets it reads.
pub fn content_hasher(desc: &desc::SceneDesc) -> ContentHasher {
    let mut canonical = desc.clone();
    canonical.info = Default::default();
    canonical.render.display = desc::DisplayDesc::Srgb;
    canonical.render.spp = 0;
    canonical.render.seed = 0;
    let mut hasher = ContentHasher::default();
    hasher.write(&serde_json::to_vec(&canonical).expect("a description always serialises"));
    hasher
}

/// 64-bit FNV-1a (Fowler, Noll & Vo): not cryptographic, but every input byte changes the result, which
/// is all a check against an accidentally changed scene needs.
#[derive(Clone, Copy, Debug)]
pub struct ContentHasher(u64);

impl Default for ContentHasher {
    fn default() -> Self {
        ContentHasher(0xcbf2_9ce4_8422_2325)
    }
}

impl ContentHasher {
    /// Folds `bytes` in.
    pub fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    /// The hash so far.
    pub fn finish(&self) -> u64 {
        self.0
    }
}

impl Scene {
    /// Rebuilds the top-level BVH after `objects` changed.
    pub fn rebuild_accel(&mut self) {
        self.top_level = TopLevel::build(&self.objects);
    }

    /// The objects tested one by one: the unbounded ones, and the bounded ones too when the top level has
    /// no BVH.
    #[inline]
    fn linear_objects(&self) -> impl Iterator<Item = u32> + '_ {
        let top = &self.top_level;
        let bounded = if top.bvh.is_empty() { &top.bounded[..] } else { &[] };
        top.unbounded.iter().chain(bounded).copied()
    }

    /// The nearest hit among the objects of the top level's BVH, if nearer than `*nearest`.
    #[inline]
    fn intersect_bvh(&self, ray: &Ray, nearest: &mut f32, found: &mut Option<(u32, PrimHit)>) {
        let top = &self.top_level;
        if top.bvh.is_empty() {
            return;
        }
        top.bvh.traverse::<false>(&TraversalRay::new(ray.origin, ray.dir), nearest, |first, count, t_max| {
            let mut hit = false;
            for &i in &top.bounded[first..first + count] {
                if let Some(h) = self.objects[i as usize].intersect(ray, *t_max) {
                    *t_max = h.t;
                    *found = Some((i, h));
                    hit = true;
                }
            }
            hit
        });
    }

    /// The nearest hit among the top level's blocks of shapes, if nearer than `*nearest` (ties go to the
    /// first lane of the first block).
    #[inline]
    fn intersect_blocks(&self, ray: &Ray, nearest: &mut f32, found: &mut Option<(u32, PrimHit)>) {
        for (block, objects) in &self.top_level.blocks {
            if let Some((t, lane)) = block.nearest(ray, *nearest) {
                *nearest = t;
                *found = Some((objects[lane], PrimHit::at(t)));
            }
        }
    }

    /// Whether a shape of the top level's blocks lies along `ray` closer than `t_max`.
    #[inline]
    fn occluded_blocks(&self, ray: &Ray, t_max: f32) -> bool {
        self.top_level.blocks.iter().any(|(block, _)| block.any_hit(ray, t_max))
    }

    /// The full hit record of object `i`'s hit `h`.
    #[inline]
    pub fn hit_record(&self, ray: &Ray, i: u32, h: &PrimHit) -> Hit {
        let s = self.objects[i as usize].surface(ray, h, self.needs_uv);
        Hit {
            t: h.t,
            point: s.point,
            normal: s.geometric_normal,
            shading_normal: s.shading_normal,
            uv: s.uv,
            object: i,
            prim: h.prim,
        }
    }

    /// The nearest surface along `ray` closer than `t_max`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<Hit> {
        let mut nearest = t_max;
        let mut found: Option<(u32, PrimHit)> = None;
        for i in self.linear_objects() {
            if let Some(h) = self.objects[i as usize].intersect(ray, nearest) {
                nearest = h.t;
                found = Some((i, h));
            }
        }
        self.intersect_blocks(ray, &mut nearest, &mut found);
        self.intersect_bvh(ray, &mut nearest, &mut found);
        let (i, h) = found?;
        Some(self.hit_record(ray, i, &h))
    }

    /// The BSDF and shading normal at a hit: its material's, the tangents computed only if a normal map
    /// needs them.
    #[inline]
    pub fn shading(&self, hit: &Hit) -> Shading {
        let object = &self.objects[hit.object as usize];
        self.materials[object.material as usize].shading(hit, || object.tangents(hit.prim, hit.point))
    }

    /// Whether any surface lies along `ray` closer than `t_max`.
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        self.linear_objects().any(|i| self.objects[i as usize].occluded(ray, t_max))
            || self.occluded_blocks(ray, t_max)
            || self.occluded_bvh(ray, t_max)
    }

    /// Whether an object of the top level's BVH lies along `ray` closer than `t_max`.
    #[inline]
    fn occluded_bvh(&self, ray: &Ray, t_max: f32) -> bool {
        let top = &self.top_level;
        if top.bvh.is_empty() {
            return false;
        }
        let mut t = t_max;
        top.bvh.traverse::<true>(&TraversalRay::new(ray.origin, ray.dir), &mut t, |first, count, t_max| {
            top.bounded[first..first + count].iter().any(|&i| self.objects[i as usize].occluded(ray, *t_max))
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
    /// [`Scene::intersect`]'s search without the hit records, the analytic shapes tested on every lane at
    /// once and the results kept lane-wise, so that callers can shade lane-wise too. Inlined, so that a
    /// caller's packet stays in registers; the objects without a packet form are tested out of line.
    #[inline(always)]
    pub fn nearest_packet(&self, rays: &Rays, t_max: F32s) -> PacketHits {
        let mut hits = PacketHits { t: t_max, object: U32s::splat(u32::MAX), scalar: None };
        // The blocks' shapes all have a packet form.
        for i in self.linear_objects().chain(self.top_level.blocked.iter().copied()) {
            let o = &self.objects[i as usize];
            match Self::packet_distances(o, rays, hits.t) {
                Some(t) => {
                    let closer = t.simd_lt(hits.t);
                    hits.t = select(closer, t, hits.t);
                    hits.object = select_u32(closer, U32s::splat(i), hits.object);
                    if let Some(s) = &mut hits.scalar {
                        s.lanes &= !closer.to_bitmask();
                    }
                }
                None => hits = self.nearest_one_by_one(i, rays, t_max, hits),
            }
        }
        if !self.top_level.bvh.is_empty() {
            hits = self.nearest_bvh_one_by_one(rays, t_max, hits);
        }
        hits
    }

    /// [`Scene::nearest_packet`]'s test of object `i`, which has no packet form, one lane at a time.
    #[inline(never)]
    fn nearest_one_by_one(&self, i: u32, rays: &Rays, t_max: F32s, mut hits: PacketHits) -> PacketHits {
        let o = &self.objects[i as usize];
        for lane in (0..LANES).filter(|&l| t_max.as_array()[l] > 0.0) {
            let ray = rays.get(lane);
            if let Some(h) = o.intersect(&ray, hits.t.as_array()[lane]) {
                hits.set(lane, i, h);
            }
        }
        hits
    }

    /// [`Scene::nearest_packet`]'s search of the top level's BVH, one lane at a time.
    #[inline(never)]
    fn nearest_bvh_one_by_one(&self, rays: &Rays, t_max: F32s, mut hits: PacketHits) -> PacketHits {
        for lane in (0..LANES).filter(|&l| t_max.as_array()[l] > 0.0) {
            let ray = rays.get(lane);
            let mut found = hits.get(lane);
            let mut t = hits.t.as_array()[lane];
            self.intersect_bvh(&ray, &mut t, &mut found);
            if let Some((i, h)) = found {
                hits.set(lane, i, h);
            }
        }
        hits
    }

    /// [`Scene::intersect`] for each lane of `rays` closer than its `t_max` (0 for an unused lane), into
    /// `hits`: the same hits, bit for bit, with the analytic shapes tested on every lane at once.
    pub fn intersect_packet(&self, rays: &Rays, t_max: &Lanes, hits: &mut [Option<Hit>; LANES]) {
        let nearest = self.nearest_packet(rays, F32s::new(*t_max));
        for (lane, hit) in hits.iter_mut().enumerate() {
            *hit = nearest.get(lane).map(|(i, h)| self.hit_record(&rays.get(lane), i, &h));
        }
    }

    /// [`Scene::occluded`] for each lane of `rays` with its `t_max` (0 for an unused lane, which is
    /// reported unoccluded), as a mask. Inlined, like [`Scene::nearest_packet`].
    #[inline(always)]
    pub fn occluded_packet(&self, rays: &Rays, t_max: F32s) -> Mask {
        let mut blocked = Mask::ZERO;
        for i in self.linear_objects().chain(self.top_level.blocked.iter().copied()) {
            let o = &self.objects[i as usize];
            match Self::packet_distances(o, rays, t_max) {
                Some(t) => blocked |= t.simd_lt(F32s::splat(f32::INFINITY)),
                None => blocked = self.occluded_one_by_one(Some(o), rays, t_max, blocked),
            }
        }
        if !self.top_level.bvh.is_empty() {
            blocked = self.occluded_one_by_one(None, rays, t_max, blocked);
        }
        blocked
    }

    /// [`Scene::occluded_packet`]'s test of object `o` (which has no packet form), or with `None` of the
    /// top level's BVH, one lane at a time on the lanes not yet `blocked`.
    #[inline(never)]
    fn occluded_one_by_one(&self, o: Option<&Object>, rays: &Rays, t_max: F32s, blocked: Mask) -> Mask {
        let mut out = to_bools(blocked);
        for (lane, blocked) in out.iter_mut().enumerate() {
            let t_max = t_max.as_array()[lane];
            if t_max > 0.0 && !*blocked {
                let ray = rays.get(lane);
                *blocked = match o {
                    Some(o) => o.occluded(&ray, t_max),
                    None => self.occluded_bvh(&ray, t_max),
                };
            }
        }
        from_bools(&out)
    }

    /// Radiance emitted by area light `light` toward direction `w_out` at a point of geometric normal
    /// `n` (as the shape defines it).
    #[inline]
    pub fn emitted(&self, light: u32, n: Vec3, w_out: Vec3) -> Rgb {
        match &self.lights[light as usize] {
            Light::Area(a) => a.emitted(n, w_out),
            _ => Rgb::ZERO,
        }
    }

    /// The scene with its light-selection distribution: each light in proportion to its estimated
    /// power (lights at infinity by their radiance over the scene's cross-section).
    pub fn with_light_selection(mut self) -> Self {
        let (_, radius) = self.bounding_sphere();
        let area = std::f32::consts::PI * radius * radius;
        let powers: Vec<f32> = self.lights.iter().map(|l| l.power(area)).collect();
        self.light_selection = (!powers.is_empty()).then(|| Distribution1D::new(&powers));
        self
    }

    /// The probability that next-event estimation picks light `i`.
    #[inline]
    pub fn light_probability(&self, i: u32) -> f32 {
        self.light_selection.as_ref().map_or(0.0, |d| d.probability(i as usize))
    }

    /// A sphere around every bounded surface and the camera.
    pub fn bounding_sphere(&self) -> (Vec3, f32) {
        let mut lo = self.camera.position();
        let mut hi = lo;
        for b in self.objects.iter().filter_map(Object::bounds) {
            lo = lo.min(b.min);
            hi = hi.max(b.max);
        }
        (0.5 * (lo + hi), (0.5 * (hi - lo).length()).max(1e-3))
    }

    /// Radiance of a ray that leaves the scene in direction `dir`: the environment's, or else the
    /// background colour (which lights nothing).
    #[inline]
    pub fn escaped(&self, dir: Vec3) -> Rgb {
        match self.environment.map(|i| &self.lights[i as usize]) {
            Some(Light::Environment(env)) => env.radiance(dir),
            _ => self.background,
        }
    }
}
