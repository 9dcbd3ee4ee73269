//! A bounding volume hierarchy: built as a binary tree with the binned surface area heuristic, then
//! collapsed into a flat array of 16-wide nodes whose sixteen child boxes are tested at once with SIMD.
//!
//! * Build: binned SAH (Wald 2007, "On fast Construction of SAH-based Bounding Volume Hierarchies",
//!   IEEE Symposium on Interactive Ray Tracing), 16 bins on each of the three axes, the two halves of
//!   large nodes built in parallel (rayon). Primitives are never split. A leaf of primitives tested a
//!   block at a time (a mesh's triangle packets) costs the SAH its number of blocks.
//! * Layout: the binary tree is collapsed into 16-wide nodes by the SAH-optimal dynamic programme of
//!   Ylitie, Karras & Laine 2017 (which binary nodes become slots of which wide node); the nodes sit
//!   depth first in one `Vec`, and a node's sixteen boxes are stored as structure-of-arrays lanes, one
//!   `f32x16` (the `wide` crate: one AVX-512 register) per plane. Sixteen children rather than eight
//!   make the tree about one level shallower, and on incoherent rays a level is a cache miss: random
//!   rays over a million triangles ran 13–20 % faster, coherent ones no slower.
//! * Traversal: nearest child first, children farther than the closest hit so far are skipped when
//!   popped; shadow rays stop at the first hit. The slab test takes the far distance times
//!   `1 + 2γ₃` so no hit is lost to rounding (Ize 2013, "Robust BVH Ray Traversal", JCGT 2(2)).
//!
//! The hierarchy knows nothing of the primitives: it hands the caller ranges `first..first + count`
//! of [`Bvh::primitive_order`], and the caller stores its primitives in that order.

use super::{Aabb, HugeVec};
use glam::Vec3;
use wide::f32x16;

/// One lane per child slot: one AVX-512 register (two AVX ones, four SSE ones).
pub(super) type SlotLanes = f32x16;

/// Bins per axis of the SAH sweep.
const BINS: usize = 16;
/// The most primitives one leaf holds (the leaf reference's 4-bit count).
pub const MAX_LEAF: usize = 16;
/// The leaf size of [`Bvh::build`].
pub const DEFAULT_LEAF: usize = 4;
/// Children per node.
pub const WIDTH: usize = 16;
/// Cost of one node visit relative to one primitive intersection, for the SAH of leaves of single
/// primitives.
const TRAVERSAL_COST: f32 = 1.5;
/// Cost of one node visit relative to one block test, for the SAH of leaves of blocks
/// ([`Bvh::build_blocked`]).
const BLOCK_TRAVERSAL_COST: f32 = 1.0;
/// Below this many primitives a subtree is built on the calling thread.
const PARALLEL_THRESHOLD: usize = 16 * 1024;
/// Past this depth, nodes are split at the median (a bounded depth whatever the input).
const SAH_DEPTH: u32 = 48;
/// The largest number of primitives a hierarchy can index.
pub const MAX_PRIMITIVES: usize = (1 << 27) - 1;

pub(super) const LEAF_BIT: u32 = 1 << 31;
const EMPTY_CHILD: u32 = u32::MAX;
/// 1 + 2γ₃ with γₙ = n ε / (1 − n ε), ε = 2⁻²⁴ (Ize 2013).
pub(super) const ROBUST_FAR: f32 = 1.0 + 2.0 * (3.0 * f32::EPSILON * 0.5) / (1.0 - 3.0 * f32::EPSILON * 0.5);

/// Sixteen child boxes and their references.
///
/// `bounds[k]` holds plane `k` of `[min x, max x, min y, max y, min z, max z]`, one lane per child. A child reference is a node index, or `LEAF_BIT | count − 1 << 27
/// | first` for a leaf of at most 16 primitives, or `EMPTY_CHILD`, whose box is empty (min +∞, max −∞)
/// and so never hit. 448 bytes, seven cache lines, aligned to start one.
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C, align(64))]
pub struct WideNode {
    pub(super) bounds: [[f32; WIDTH]; 6],
    pub(super) children: [u32; WIDTH],
}

/// A bounding volume hierarchy over primitives known only by their boxes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Bvh {
    pub(super) nodes: HugeVec<WideNode>,
    order: Vec<u32>,
    bounds: Aabb,
    /// Primitives left out by [`Bvh::build_blocked_unique`]: duplicates, and empty boxes.
    left_out: (usize, usize),
}

/// A ray prepared for traversal: its origin and reciprocal direction in SIMD lanes.
#[derive(Clone, Copy, Debug)]
pub struct TraversalRay {
    origin: [SlotLanes; 3],
    inv_dir: [SlotLanes; 3],
    octant: usize,
}

impl TraversalRay {
    /// Prepares `origin + t · dir` (`dir` need not be unit; zero components are allowed).
    #[inline]
    pub fn new(origin: Vec3, dir: Vec3) -> Self {
        let inv_dir = Self::inverse_direction(dir);
        let octant =
            usize::from(inv_dir.x < 0.0) | usize::from(inv_dir.y < 0.0) << 1 | usize::from(inv_dir.z < 0.0) << 2;
        TraversalRay {
            origin: [SlotLanes::splat(origin.x), SlotLanes::splat(origin.y), SlotLanes::splat(origin.z)],
            inv_dir: [SlotLanes::splat(inv_dir.x), SlotLanes::splat(inv_dir.y), SlotLanes::splat(inv_dir.z)],
            octant,
        }
    }

    /// The reciprocal direction the slab tests use.
    #[inline(always)]
    pub(super) fn inverse_direction(dir: Vec3) -> Vec3 {
        // A tiny finite reciprocal keeps 0 · ∞ = NaN out of the slab test (one division for all three
        // axes, and no branch).
        let tiny = dir.abs().cmplt(Vec3::splat(1e-30));
        Vec3::select(tiny, Vec3::splat(1e30).copysign(dir), Vec3::ONE / dir)
    }
}

/// Build statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BvhStats {
    /// Wide nodes.
    pub nodes: usize,
    /// Leaves.
    pub leaves: usize,
    /// Bytes of nodes and primitive order.
    pub bytes: usize,
    /// Primitives left out as duplicates of another ([`Bvh::build_blocked_unique`]).
    pub duplicates: usize,
    /// Primitives left out for their empty box (degenerate ones, [`Bvh::build_blocked_unique`]).
    pub degenerate: usize,
}

impl Bvh {
    /// Whether the tree has no node (built over no box).
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Builds the hierarchy over primitives with boxes `bounds`, leaves of at most [`DEFAULT_LEAF`].
    /// Empty boxes are allowed (they are never hit); non-finite boxes must be filtered out by the
    /// caller.
    ///
    /// # Panics
    /// If there are more than [`MAX_PRIMITIVES`] primitives.
    pub fn build(bounds: &[Aabb]) -> Bvh {
        Self::build_with_leaf_size(bounds, DEFAULT_LEAF)
    }

    /// [`Bvh::build`] with leaves of at most `max_leaf` primitives (1 … [`MAX_LEAF`]). The scene's top
    /// level takes 1: its primitives are objects, each test of which costs more than a box test (a
    /// mesh's is a whole traversal), and the walls of a room overlap in boxes so much that the SAH
    /// would otherwise keep them together in a leaf every ray has to test one by one.
    pub fn build_with_leaf_size(bounds: &[Aabb], max_leaf: usize) -> Bvh {
        Self::build_impl(bounds, max_leaf, 1, TRAVERSAL_COST)
    }

    /// [`Bvh::build_with_leaf_size`] for primitives tested `block` at a time (a mesh's SIMD triangle
    /// packets): the SAH counts a leaf of `n` primitives as ⌈n / block⌉ tests, so leaves fill their
    /// blocks.
    pub fn build_blocked(bounds: &[Aabb], max_leaf: usize, block: usize) -> Bvh {
        assert!(block >= 1, "block size out of range");
        Self::build_impl(bounds, max_leaf, block, if block == 1 { TRAVERSAL_COST } else { BLOCK_TRAVERSAL_COST })
    }

    /// [`Bvh::build_blocked`] over the primitives that can be hit, each once: a primitive with an
    /// empty box (the caller's mark for a degenerate one, which no ray hits) is left out, and so is
    /// every primitive whose `key` equals an earlier one's (a duplicate, which can never be nearer
    /// than the one kept). The kept primitives' positions make [`Bvh::primitive_order`], which is then
    /// shorter than `bounds`; [`Bvh::stats`] counts those left out.
    ///
    /// Without this, a million copies of one triangle are a million primitives with the same box:
    /// the build can only cut them in halves until the leaves are small, and every ray that meets the
    /// box visits every leaf (about 2 ms a ray).
    pub fn build_blocked_unique<K: Ord + Send>(
        bounds: &[Aabb],
        max_leaf: usize,
        block: usize,
        key: impl Fn(usize) -> K + Sync,
    ) -> Bvh {
        use rayon::prelude::*;
        assert!(block >= 1, "block size out of range");
        let mut keyed: Vec<(K, u32)> =
            (0..bounds.len()).into_par_iter().filter(|&i| !bounds[i].is_empty()).map(|i| (key(i), i as u32)).collect();
        let degenerate = bounds.len() - keyed.len();
        // By key, then by position: the first of equal keys is the one kept.
        keyed.par_sort_unstable();
        keyed.dedup_by(|b, a| a.0 == b.0);
        let duplicates = bounds.len() - degenerate - keyed.len();
        let mut kept: Vec<u32> = keyed.into_iter().map(|(_, i)| i).collect();
        kept.par_sort_unstable();
        let cost = if block == 1 { TRAVERSAL_COST } else { BLOCK_TRAVERSAL_COST };
        let mut bvh = Self::build_over(bounds, kept, max_leaf, block, cost);
        bvh.left_out = (duplicates, degenerate);
        bvh
    }

    fn build_impl(bounds: &[Aabb], max_leaf: usize, block: usize, traversal_cost: f32) -> Bvh {
        Self::build_over(bounds, (0..bounds.len() as u32).collect(), max_leaf, block, traversal_cost)
    }

    /// The hierarchy over the primitives `order` names (of boxes `bounds`).
    fn build_over(bounds: &[Aabb], mut order: Vec<u32>, max_leaf: usize, block: usize, traversal_cost: f32) -> Bvh {
        assert!((1..=MAX_LEAF).contains(&max_leaf), "leaf size out of range");
        assert!(bounds.len() <= MAX_PRIMITIVES, "too many primitives for one BVH");
        if order.is_empty() {
            return Bvh { nodes: HugeVec::default(), order, bounds: Aabb::EMPTY, left_out: (0, 0) };
        }
        let centroids: Vec<Vec3> = bounds.iter().map(|b| if b.is_empty() { Vec3::ZERO } else { b.center() }).collect();
        let prims = Prims { bounds, centroids: &centroids, max_leaf, block: block as u32, traversal_cost };
        let mut tree = Vec::with_capacity(2 * bounds.len() / 2 + 1);
        build_binary(&prims, &mut order, 0, 0, &mut tree);
        let root_bounds = tree[0].bounds;
        let mut nodes = Vec::with_capacity(tree.len() / 4 + 1);
        Collapse::plan(&tree, &prims).write(0, &mut nodes);
        Bvh { nodes: HugeVec::new(nodes), order, bounds: root_bounds, left_out: (0, 0) }
    }

    /// The box of everything.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// `primitive_order()[i]` is the primitive that position `i` of the leaves' ranges stands for.
    pub fn primitive_order(&self) -> &[u32] {
        &self.order
    }

    /// Every leaf's range `(first, count)`, in no particular order.
    pub fn leaves(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.nodes.iter().flat_map(|n| n.children).filter(|&c| is_leaf_code(c)).map(leaf_range)
    }

    /// Replaces every leaf's range `(first, count)` by `f(first, count)`, so that the leaf callback of
    /// [`Bvh::traverse`] receives the new pair: a caller that stores its primitives in blocks hands out
    /// block ranges. The new `count` must be 1 … [`MAX_LEAF`] and `first` below [`MAX_PRIMITIVES`].
    pub fn relabel_leaves(&mut self, mut f: impl FnMut(usize, usize) -> (usize, usize)) {
        for node in self.nodes.iter_mut() {
            for c in &mut node.children {
                if is_leaf_code(*c) {
                    let (first, count) = leaf_range(*c);
                    let (first, count) = f(first, count);
                    assert!((1..=MAX_LEAF).contains(&count) && first < MAX_PRIMITIVES, "leaf range out of range");
                    *c = leaf_code(first as u32, count as u32);
                }
            }
        }
    }

    /// Node count, leaf count and memory.
    pub fn stats(&self) -> BvhStats {
        BvhStats {
            nodes: self.nodes.len(),
            leaves: self.leaves().count(),
            bytes: self.nodes.len() * std::mem::size_of::<WideNode>() + self.order.len() * 4,
            duplicates: self.left_out.0,
            degenerate: self.left_out.1,
        }
    }

    /// Visits, nearest first, every leaf whose box the ray enters before `*t_max`; `leaf(first, count,
    /// t_max)` intersects positions `first..first + count` and lowers `*t_max` when it finds a closer
    /// hit, returning whether it found one. With `ANY_HIT`, stops at the first leaf that returns true.
    /// Returns whether any leaf did.
    #[inline]
    pub fn traverse<const ANY_HIT: bool>(
        &self,
        ray: &TraversalRay,
        t_max: &mut f32,
        leaf: impl FnMut(usize, usize, &mut f32) -> bool,
    ) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        self.traverse_impl::<ANY_HIT>(ray, t_max, leaf)
    }

    /// The traversal proper. The near plane of each axis is the min lane for a positive direction and
    /// the max lane for a negative one (`octant`'s bits), so empty child slots (min +∞, max −∞) are
    /// never entered, and no min/max per axis is needed.
    #[inline(always)]
    fn traverse_impl<const ANY_HIT: bool>(
        &self,
        ray: &TraversalRay,
        t_max: &mut f32,
        mut leaf: impl FnMut(usize, usize, &mut f32) -> bool,
    ) -> bool {
        const STACK: usize = 32;
        let mut stack = [(0u32, 0.0f32); STACK];
        let mut sp = 0usize;
        // Deeper than STACK entries only for pathological trees; kept correct, never fast. (32 entries,
        // not 64: the array is zeroed for every ray, and the smaller one made random rays 3–7 %
        // faster.)
        let mut spill: Vec<(u32, f32)> = Vec::new();
        macro_rules! push {
            ($e:expr) => {
                if sp < STACK {
                    stack[sp] = $e;
                    sp += 1;
                } else {
                    spill.push($e);
                }
            };
        }
        let mut found = false;
        let nodes: &[WideNode] = &self.nodes;
        let [ox, oy, oz] = ray.origin;
        let [ix, iy, iz] = ray.inv_dir;
        // Plane indices known to be in 0..6, so the bounds checks fold away.
        let (nx, ny, nz) = (ray.octant & 1, 2 + ((ray.octant >> 1) & 1), 4 + ((ray.octant >> 2) & 1));
        let (fx, fy, fz) = (nx ^ 1, ny ^ 1, nz ^ 1);
        let mut current = 0u32;
        loop {
            if current & LEAF_BIT == 0 {
                let node = &nodes[current as usize];
                let b = &node.bounds;
                let plane = |k: usize| SlotLanes::from(b[k]);
                let t_near = ((plane(nx) - ox) * ix)
                    .fast_max((plane(ny) - oy) * iy)
                    .fast_max((plane(nz) - oz) * iz)
                    .fast_max(SlotLanes::splat(0.0));
                let t_far = ((plane(fx) - ox) * ix)
                    .fast_min((plane(fy) - oy) * iy)
                    .fast_min((plane(fz) - oz) * iz)
                    .fast_min(SlotLanes::splat(*t_max))
                    * SlotLanes::splat(ROBUST_FAR);
                let mut mask = t_near.simd_le(t_far).to_bitmask();
                if mask != 0 {
                    let t_near = t_near.to_array();
                    let i = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    let first = (node.children[i], t_near[i]);
                    if mask == 0 {
                        current = first.0;
                        continue;
                    }
                    let j = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    let second = (node.children[j], t_near[j]);
                    if mask == 0 {
                        // Two children: the nearer now, the other on the stack.
                        let (near, far) = if second.1 < first.1 { (second, first) } else { (first, second) };
                        push!(far);
                        current = near.0;
                        continue;
                    }
                    let mut hits = [(0u32, 0.0f32); WIDTH];
                    hits[0] = first;
                    hits[1] = second;
                    let mut n = 2;
                    while mask != 0 {
                        let k = mask.trailing_zeros() as usize;
                        mask &= mask - 1;
                        hits[n] = (node.children[k], t_near[k]);
                        n += 1;
                    }
                    // Farthest first, so the nearest is taken now and the others popped in order.
                    for i in 1..n {
                        let mut j = i;
                        while j > 0 && hits[j - 1].1 < hits[j].1 {
                            hits.swap(j - 1, j);
                            j -= 1;
                        }
                    }
                    for &h in &hits[..n - 1] {
                        push!(h);
                    }
                    current = hits[n - 1].0;
                    continue;
                }
            } else {
                let (first, count) = leaf_range(current);
                if leaf(first, count, t_max) {
                    found = true;
                    if ANY_HIT {
                        return true;
                    }
                }
            }
            // Pop the next entry still nearer than the closest hit.
            loop {
                let (code, t) = if let Some(e) = spill.pop() {
                    e
                } else if sp > 0 {
                    sp -= 1;
                    stack[sp]
                } else {
                    return found;
                };
                if t <= *t_max {
                    current = code;
                    break;
                }
            }
        }
    }
}

struct Prims<'a> {
    bounds: &'a [Aabb],
    centroids: &'a [Vec3],
    max_leaf: usize,
    /// Primitives tested at once: a leaf of `n` costs ⌈n / block⌉.
    block: u32,
    /// Cost of a node visit, in tests.
    traversal_cost: f32,
}

impl Prims<'_> {
    #[inline]
    fn blocks(&self, n: u32) -> f32 {
        n.div_ceil(self.block) as f32
    }
}

/// A node of the binary tree built first: a leaf holds `b` primitives from position `a`; an inner node
/// has children at indices `a` and `b & !LEAF_BIT` (the top bit of `b` marks it inner).
#[derive(Clone, Copy, Debug)]
struct BinaryNode {
    bounds: Aabb,
    /// Leaf: first primitive position. Inner: left child index.
    a: u32,
    /// Leaf: primitive count. Inner: right child index, with the top bit set.
    b: u32,
}

impl BinaryNode {
    fn is_leaf(&self) -> bool {
        self.b & LEAF_BIT == 0
    }
}

#[derive(Clone, Copy)]
struct Bin {
    bounds: Aabb,
    count: u32,
}

/// Builds the subtree over `order` (positions `offset..offset + order.len()`) into `tree`, returning
/// its root's index in `tree`.
fn build_binary(prims: &Prims, order: &mut [u32], offset: usize, depth: u32, tree: &mut Vec<BinaryNode>) -> u32 {
    let mut bounds = Aabb::EMPTY;
    let mut centroid_bounds = Aabb::EMPTY;
    for &i in order.iter() {
        bounds = bounds.union(prims.bounds[i as usize]);
        centroid_bounds = centroid_bounds.grow(prims.centroids[i as usize]);
    }
    let index = tree.len() as u32;
    let count = order.len();
    tree.push(BinaryNode { bounds, a: offset as u32, b: count as u32 });
    if count == 1 {
        return index;
    }
    let Some(mid) = split(prims, order, &bounds, &centroid_bounds, depth) else {
        return index;
    };
    let (left_order, right_order) = order.split_at_mut(mid);
    let (left, right) = if count >= PARALLEL_THRESHOLD {
        let (mut left_tree, mut right_tree) = (Vec::new(), Vec::new());
        rayon::join(
            || build_binary(prims, left_order, offset, depth + 1, &mut left_tree),
            || build_binary(prims, right_order, offset + mid, depth + 1, &mut right_tree),
        );
        let left_base = tree.len() as u32;
        append_relocated(tree, &left_tree, left_base);
        let right_base = tree.len() as u32;
        append_relocated(tree, &right_tree, right_base);
        (left_base, right_base)
    } else {
        let left = build_binary(prims, left_order, offset, depth + 1, tree);
        let right = build_binary(prims, right_order, offset + mid, depth + 1, tree);
        (left, right)
    };
    tree[index as usize].a = left;
    tree[index as usize].b = right | LEAF_BIT;
    index
}

/// Appends a subtree built in its own vector (root at 0), shifting its child indices by `base`.
fn append_relocated(tree: &mut Vec<BinaryNode>, sub: &[BinaryNode], base: u32) {
    tree.extend(sub.iter().map(|n| {
        if n.is_leaf() {
            *n
        } else {
            BinaryNode { bounds: n.bounds, a: n.a + base, b: ((n.b & !LEAF_BIT) + base) | LEAF_BIT }
        }
    }));
}

/// Partitions `order` for a split and returns the size of the left part, or `None` to make a leaf.
fn split(prims: &Prims, order: &mut [u32], bounds: &Aabb, centroid_bounds: &Aabb, depth: u32) -> Option<usize> {
    let count = order.len();
    let extent = centroid_bounds.diagonal();
    let axis_of_max = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    if extent[axis_of_max] <= 0.0 {
        // Every centroid at one point: no plane separates them.
        return (count > prims.max_leaf).then_some(count / 2);
    }
    if depth >= SAH_DEPTH {
        let axis = axis_of_max;
        order.select_nth_unstable_by(count / 2, |&a, &b| {
            prims.centroids[a as usize][axis].total_cmp(&prims.centroids[b as usize][axis])
        });
        return Some(count / 2);
    }

    // Bin the centroids on all three axes at once.
    let mut bins = [[Bin { bounds: Aabb::EMPTY, count: 0 }; BINS]; 3];
    let scale = Vec3::select(extent.cmpgt(Vec3::ZERO), Vec3::splat(BINS as f32) / extent, Vec3::ZERO);
    let bin_of = |c: Vec3| -> [usize; 3] {
        let f = (c - centroid_bounds.min) * scale;
        [(f.x as usize).min(BINS - 1), (f.y as usize).min(BINS - 1), (f.z as usize).min(BINS - 1)]
    };
    for &i in order.iter() {
        let b = bin_of(prims.centroids[i as usize]);
        for axis in 0..3 {
            let bin = &mut bins[axis][b[axis]];
            bin.bounds = bin.bounds.union(prims.bounds[i as usize]);
            bin.count += 1;
        }
    }

    // Sweep: cost of splitting after bin k is area(left)·n(left) + area(right)·n(right).
    let mut best = (f32::INFINITY, 0usize, 0usize);
    for (axis, bins) in bins.iter().enumerate() {
        if extent[axis] <= 0.0 {
            continue;
        }
        let mut right_cost = [0.0f32; BINS];
        let (mut acc, mut n) = (Aabb::EMPTY, 0u32);
        for k in (1..BINS).rev() {
            acc = acc.union(bins[k].bounds);
            n += bins[k].count;
            right_cost[k] = acc.half_area() * prims.blocks(n);
        }
        let (mut acc, mut n) = (Aabb::EMPTY, 0u32);
        for k in 0..BINS - 1 {
            acc = acc.union(bins[k].bounds);
            n += bins[k].count;
            if n == 0 || n as usize == count {
                continue;
            }
            let cost = acc.half_area() * prims.blocks(n) + right_cost[k + 1];
            if cost < best.0 {
                best = (cost, axis, k);
            }
        }
    }
    let area = bounds.half_area();
    let leaf_cost = prims.blocks(count as u32);
    let split_cost = prims.traversal_cost + if area > 0.0 { best.0 / area } else { 0.0 };
    if best.0.is_infinite() {
        return (count > prims.max_leaf).then_some(count / 2);
    }
    if count <= prims.max_leaf && leaf_cost <= split_cost {
        return None;
    }
    let (axis, k) = (best.1, best.2);
    let mut mid = 0;
    for j in 0..count {
        if bin_of(prims.centroids[order[j] as usize])[axis] <= k {
            order.swap(mid, j);
            mid += 1;
        }
    }
    Some(mid)
}

/// How the binary tree becomes wide nodes: the dynamic programme of Ylitie, Karras & Laine 2017
/// ("Efficient Incoherent Ray Traversal on GPUs Through Compressed Wide BVHs", HPG), which chooses
/// for every binary node the cheapest way (by the SAH) to stand for its subtree with at most `i`
/// child slots, `i` = 1 … [`WIDTH`], so that wide nodes fill their slots where that pays.
struct Collapse<'a> {
    tree: &'a [BinaryNode],
    /// `pick[n][i − 1]` for `i` slots (`i` ≥ 2): 0 to take `n` as one slot, else `j << 8 | k` to give
    /// `k` slots to the left child and `j − k` to the right. `pick[n][0]`: the split `k` of the
    /// [`WIDTH`] slots of the wide node made at `n`.
    pick: Vec<[u16; WIDTH]>,
}

impl<'a> Collapse<'a> {
    fn plan(tree: &'a [BinaryNode], prims: &Prims) -> Self {
        // Children come after their parent in `tree`, so one backward pass sees them first.
        let mut cost = vec![[0.0f32; WIDTH]; tree.len()];
        let mut pick = vec![[0u16; WIDTH]; tree.len()];
        for n in (0..tree.len()).rev() {
            let node = &tree[n];
            let area = node.bounds.half_area();
            if node.is_leaf() {
                cost[n] = [area * prims.blocks(node.b); WIDTH];
                continue;
            }
            let (cl, cr) = (cost[node.a as usize], cost[(node.b & !LEAF_BIT) as usize]);
            // dist[j]: the cheapest split of j slots between the two children.
            let mut dist = [f32::INFINITY; WIDTH + 1];
            let mut split = [1u16; WIDTH + 1];
            for j in 2..=WIDTH {
                for k in 1..j {
                    let c = cl[k - 1] + cr[j - k - 1];
                    if c < dist[j] {
                        dist[j] = c;
                        split[j] = k as u16;
                    }
                }
            }
            let mut best = area * prims.traversal_cost + dist[WIDTH];
            let mut best_pick = 0u16;
            cost[n][0] = best;
            pick[n][0] = split[WIDTH];
            for i in 2..=WIDTH {
                if dist[i] < best {
                    best = dist[i];
                    best_pick = (i as u16) << 8 | split[i];
                }
                cost[n][i - 1] = best;
                pick[n][i - 1] = best_pick;
            }
        }
        Collapse { tree, pick }
    }

    /// The slots that stand for binary node `n` given at most `i` of them.
    fn gather(&self, n: u32, i: usize, slots: &mut [u32; WIDTH], count: &mut usize) {
        let node = &self.tree[n as usize];
        let p = if node.is_leaf() || i == 1 { 0 } else { self.pick[n as usize][i - 1] };
        if p == 0 {
            slots[*count] = n;
            *count += 1;
        } else {
            let (j, k) = ((p >> 8) as usize, (p & 255) as usize);
            self.gather(node.a, k, slots, count);
            self.gather(node.b & !LEAF_BIT, j - k, slots, count);
        }
    }

    /// Writes the wide node for binary node `n` (an inner node, or a root leaf) and its subtree.
    fn write(&self, n: u32, nodes: &mut Vec<WideNode>) -> u32 {
        let tree = self.tree;
        let mut slots = [0u32; WIDTH];
        let mut count = 0;
        let node = &tree[n as usize];
        if node.is_leaf() {
            slots[0] = n;
            count = 1;
        } else {
            let k = self.pick[n as usize][0] as usize;
            self.gather(node.a, k, &mut slots, &mut count);
            self.gather(node.b & !LEAF_BIT, WIDTH - k, &mut slots, &mut count);
        }
        let me = nodes.len() as u32;
        let (lo, hi) = ([f32::INFINITY; WIDTH], [f32::NEG_INFINITY; WIDTH]);
        nodes.push(WideNode { bounds: [lo, hi, lo, hi, lo, hi], children: [EMPTY_CHILD; WIDTH] });
        for (lane, &s) in slots[..count].iter().enumerate() {
            let child = tree[s as usize];
            let code = if child.is_leaf() { leaf_code(child.a, child.b) } else { self.write(s, nodes) };
            let out = &mut nodes[me as usize];
            out.children[lane] = code;
            let b = child.bounds;
            for (axis, (lo, hi)) in [(b.min.x, b.max.x), (b.min.y, b.max.y), (b.min.z, b.max.z)].into_iter().enumerate()
            {
                out.bounds[2 * axis][lane] = lo;
                out.bounds[2 * axis + 1][lane] = hi;
            }
        }
        me
    }
}

fn is_leaf_code(c: u32) -> bool {
    c != EMPTY_CHILD && c & LEAF_BIT != 0
}

#[inline(always)]
pub(super) fn leaf_range(c: u32) -> (usize, usize) {
    ((c & ((1 << 27) - 1)) as usize, ((c >> 27) & 0xF) as usize + 1)
}

fn leaf_code(first: u32, count: u32) -> u32 {
    debug_assert!((1..=16).contains(&count) && first < (1 << 27));
    LEAF_BIT | (count - 1) << 27 | first
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Unit boxes at integer positions along x.
    fn row(n: usize) -> Vec<Aabb> {
        (0..n).map(|i| Aabb { min: Vec3::new(i as f32, 0.0, 0.0), max: Vec3::new(i as f32 + 0.5, 1.0, 1.0) }).collect()
    }

    fn nearest(bvh: &Bvh, boxes: &[Aabb], origin: Vec3, dir: Vec3) -> Option<u32> {
        let ray = TraversalRay::new(origin, dir);
        let mut t_max = f32::INFINITY;
        let mut best = None;
        bvh.traverse::<false>(&ray, &mut t_max, |first, count, t_max| {
            let mut hit = false;
            for pos in first..first + count {
                let p = bvh.primitive_order()[pos];
                let b = boxes[p as usize];
                // Entry distance of the box (a box "primitive").
                let inv = dir.recip();
                let t0 = (b.min - origin) * inv;
                let t1 = (b.max - origin) * inv;
                let near = t0.min(t1).max_element().max(0.0);
                let far = t0.max(t1).min_element();
                if near <= far && near < *t_max {
                    *t_max = near;
                    best = Some(p);
                    hit = true;
                }
            }
            hit
        });
        best
    }

    #[test]
    fn every_primitive_sits_in_exactly_one_leaf() {
        for (max_leaf, block) in [(1, 1), (DEFAULT_LEAF, 1), (MAX_LEAF, 1), (8, 4), (MAX_LEAF, 4)] {
            for n in [1, 2, 3, 5, 8, 9, 17, 100, 1000, 40_000] {
                let boxes = row(n);
                let bvh = Bvh::build_blocked(&boxes, max_leaf, block);
                let mut seen = vec![0u32; n];
                for (first, count) in bvh.leaves() {
                    assert!(count <= max_leaf, "a leaf of {count} > {max_leaf}");
                    for pos in first..first + count {
                        seen[bvh.order[pos] as usize] += 1;
                    }
                }
                assert!(seen.iter().all(|&s| s == 1), "n = {n}, leaves of at most {max_leaf}");
                // Every node but the root is referenced exactly once, and no slot of a node is empty
                // before a filled one.
                let mut referenced = vec![0u32; bvh.nodes.len()];
                for node in bvh.nodes.iter() {
                    let filled = node.children.iter().take_while(|&&c| c != EMPTY_CHILD).count();
                    assert!(node.children[filled..].iter().all(|&c| c == EMPTY_CHILD));
                    for &c in &node.children[..filled] {
                        if c & LEAF_BIT == 0 {
                            referenced[c as usize] += 1;
                        }
                    }
                }
                assert_eq!(referenced[0], 0);
                assert!(referenced[1..].iter().all(|&r| r == 1), "n = {n}");
            }
        }
    }

    #[test]
    fn nodes_fill_their_slots() {
        // Opening an inner slot always lowers the SAH cost, so a node holds fewer than WIDTH children only
        // where the binary tree ran out of inner nodes to open: all its children are leaves.
        let boxes = row(1000);
        let bvh = Bvh::build_with_leaf_size(&boxes, 1);
        for node in bvh.nodes.iter() {
            let filled = node.children.iter().filter(|&&c| c != EMPTY_CHILD).count();
            assert!(filled >= 2);
            if filled < WIDTH {
                assert!(node.children[..filled].iter().all(|&c| c & LEAF_BIT != 0), "{node:?}");
            }
        }
    }

    #[test]
    fn relabelled_leaves_reach_the_callback() {
        let boxes = row(100);
        let mut bvh = Bvh::build(&boxes);
        let before: Vec<(usize, usize)> = bvh.leaves().collect();
        bvh.relabel_leaves(|first, count| (first + 1000, count));
        let after: Vec<(usize, usize)> = bvh.leaves().collect();
        assert_eq!(before.iter().map(|&(f, c)| (f + 1000, c)).collect::<Vec<_>>(), after);
        let ray = TraversalRay::new(Vec3::new(-5.0, 0.5, 0.5), Vec3::X);
        let mut t_max = f32::INFINITY;
        let mut firsts = Vec::new();
        bvh.traverse::<false>(&ray, &mut t_max, |first, _, _| {
            firsts.push(first);
            false
        });
        assert!(!firsts.is_empty() && firsts.iter().all(|&f| f >= 1000));
    }

    #[test]
    fn leaves_of_one_find_the_same_nearest_box() {
        let boxes = row(300);
        let bvh = Bvh::build_with_leaf_size(&boxes, 1);
        assert_eq!(nearest(&bvh, &boxes, Vec3::new(-5.0, 0.5, 0.5), Vec3::X), Some(0));
        assert_eq!(nearest(&bvh, &boxes, Vec3::new(500.0, 0.5, 0.5), -Vec3::X), Some(299));
        assert_eq!(nearest(&bvh, &boxes, Vec3::new(123.25, 5.0, 0.5), -Vec3::Y), Some(123));
        assert_eq!(nearest(&bvh, &boxes, Vec3::new(7.75, 5.0, 0.5), -Vec3::Y), None);
    }

    #[test]
    fn ordered_traversal_finds_the_nearest_box() {
        let boxes = row(300);
        let bvh = Bvh::build(&boxes);
        // Along +x from the left the first box is 0, along −x from the right the last.
        assert_eq!(nearest(&bvh, &boxes, Vec3::new(-5.0, 0.5, 0.5), Vec3::X), Some(0));
        assert_eq!(nearest(&bvh, &boxes, Vec3::new(500.0, 0.5, 0.5), -Vec3::X), Some(299));
        // Straight down onto box 123; and a miss above everything.
        assert_eq!(nearest(&bvh, &boxes, Vec3::new(123.25, 5.0, 0.5), -Vec3::Y), Some(123));
        assert_eq!(nearest(&bvh, &boxes, Vec3::new(123.25, 5.0, 0.5), Vec3::Y), None);
        // In the gap between boxes 7 and 8: none.
        assert_eq!(nearest(&bvh, &boxes, Vec3::new(7.75, 5.0, 0.5), -Vec3::Y), None);
    }

    #[test]
    fn identical_boxes_and_empty_input() {
        let same = vec![Aabb { min: Vec3::ZERO, max: Vec3::ONE }; 100];
        let bvh = Bvh::build(&same);
        assert!(nearest(&bvh, &same, Vec3::new(0.5, 0.5, -1.0), Vec3::Z).is_some());
        let empty = Bvh::build(&[]);
        assert_eq!(nearest(&empty, &[], Vec3::ZERO, Vec3::Z), None);
    }

    /// A million copies of one box (and empty boxes) build into one leaf, so a ray tests it once.
    #[test]
    fn duplicates_and_empty_boxes_are_left_out() {
        let one = Aabb { min: Vec3::ZERO, max: Vec3::ONE };
        let mut boxes = vec![one; 1_000_000];
        boxes.extend(row(10));
        boxes.extend([Aabb::EMPTY; 5]);
        // Keys: every copy of the unit box is the same primitive, the row's boxes are distinct.
        let key = |i: usize| if i < 1_000_000 { 0 } else { i };
        let bvh = Bvh::build_blocked_unique(&boxes, 8, 4, key);
        let stats = bvh.stats();
        assert_eq!((stats.duplicates, stats.degenerate), (999_999, 5));
        assert_eq!(bvh.primitive_order().len(), 11);
        // The first copy is the one kept.
        assert!(bvh.primitive_order().contains(&0));
        let mut leaves = 0;
        bvh.traverse::<false>(
            &TraversalRay::new(Vec3::new(0.5, 0.5, -1.0), Vec3::Z),
            &mut f32::INFINITY.clone(),
            |_, _, _| {
                leaves += 1;
                false
            },
        );
        assert_eq!(leaves, 1);
        assert_eq!(nearest(&bvh, &boxes, Vec3::new(0.5, 0.5, -1.0), Vec3::Z), Some(0));
        // Nothing left: an empty hierarchy.
        let none = Bvh::build_blocked_unique(&[Aabb::EMPTY; 3], 8, 4, |i| i);
        assert!(none.is_empty() && none.stats().degenerate == 3);
    }

    #[test]
    fn deep_trees_overflow_the_stack_safely() {
        // Boxes of doubling size nested at one corner make a maximally unbalanced SAH tree.
        let boxes: Vec<Aabb> = (0..200).map(|i| Aabb { min: Vec3::ZERO, max: Vec3::splat(1.1f32.powi(i)) }).collect();
        let bvh = Bvh::build(&boxes);
        assert!(nearest(&bvh, &boxes, Vec3::new(0.5, 0.5, -1.0), Vec3::Z).is_some());
    }
}
