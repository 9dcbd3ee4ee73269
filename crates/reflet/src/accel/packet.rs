//! A BVH traversed by a packet of [`LANES`] coherent rays at once (Wald, Slusallek, Benthin & Wagner
//! 2001, "Interactive Rendering with Coherent Ray Tracing"): one walk of the tree for the whole packet,
//! each node's sixteen child boxes first culled for all the rays together by interval arithmetic (the
//! packet's origins and reciprocal directions as intervals: Wald, Boulos & Shirley 2007, "Ray Tracing
//! Deformable Scenes Using Dynamic Bounding Volume Hierarchies"), then the children left tested lane by
//! lane; a child is entered while one of its lanes is, and the leaf hands the caller those lanes.
//!
//! Only packets whose rays share their direction signs are taken ([`PacketTraversal::new`]; camera
//! rays and shadow rays to one light nearly always do), so that every lane enters a box by the same
//! three planes. The interval test bounds every lane's own slab test from outside (rounding is
//! monotone), and the lane test is [`Bvh::traverse`]'s, so a lane is offered every leaf its one-ray
//! traversal would enter; the order differs, which the callers account for.

use super::bvh::{Bvh, LEAF_BIT, ROBUST_FAR, SlotLanes, TraversalRay, WideNode, leaf_range};
use crate::simd::{F32s, LANES, U32s, Vec3s};

/// A packet of rays prepared for [`Bvh::traverse_packet`]: each lane's origin and reciprocal
/// direction, and their intervals over the packet's lanes.
#[derive(Clone, Copy, Debug)]
pub struct PacketTraversal {
    origin: [F32s; 3],
    inv_dir: [F32s; 3],
    /// Per axis, the smallest and largest origin and reciprocal direction, splatted across the child
    /// slots of a node.
    origin_range: [(SlotLanes, SlotLanes); 3],
    inv_range: [(SlotLanes, SlotLanes); 3],
    octant: usize,
    /// The lanes traced, as bits.
    active: u32,
}

impl PacketTraversal {
    /// The rays `origin + t · dir` of the lanes of `active` (bits; not empty), if their directions lie
    /// in one octant (else they are not coherent enough for a packet, and `None`). Other lanes take the
    /// first active lane's ray and are never reported.
    #[inline]
    pub fn new(origin: &Vec3s, dir: &Vec3s, active: u32) -> Option<Self> {
        if active == 0 {
            return None;
        }
        let first = active.trailing_zeros() as usize;
        let (mut o, mut inv) = ([[0.0f32; LANES]; 3], [[0.0f32; LANES]; 3]);
        let octant_of =
            |v: glam::Vec3| usize::from(v.x < 0.0) | usize::from(v.y < 0.0) << 1 | usize::from(v.z < 0.0) << 2;
        let lead = TraversalRay::inverse_direction(dir.lane(first));
        let octant = octant_of(lead);
        let mut range = [(f32::INFINITY, f32::NEG_INFINITY); 6];
        for i in 0..LANES {
            let lane = if active & (1 << i) != 0 { i } else { first };
            let (p, d) = (origin.lane(lane), TraversalRay::inverse_direction(dir.lane(lane)));
            if octant_of(d) != octant {
                return None;
            }
            for axis in 0..3 {
                o[axis][i] = p[axis];
                inv[axis][i] = d[axis];
                for (k, x) in [(axis, p[axis]), (3 + axis, d[axis])] {
                    range[k] = (range[k].0.min(x), range[k].1.max(x));
                }
            }
        }
        let splat = |(lo, hi): (f32, f32)| (SlotLanes::splat(lo), SlotLanes::splat(hi));
        Some(PacketTraversal {
            origin: o.map(F32s::new),
            inv_dir: inv.map(F32s::new),
            origin_range: [splat(range[0]), splat(range[1]), splat(range[2])],
            inv_range: [splat(range[3]), splat(range[4]), splat(range[5])],
            octant,
            active,
        })
    }

    /// The lanes traced, as bits.
    #[inline]
    pub fn active(&self) -> u32 {
        self.active
    }
}

/// The largest lane of `x`.
#[inline(always)]
fn max_lane(x: F32s) -> f32 {
    x.as_array().iter().fold(f32::NEG_INFINITY, |m, &v| if v > m { v } else { m })
}

/// Bounds of `(plane − o) · inv` over `o` and `inv` in their intervals, as `(lower, upper)`: the
/// product is bilinear, so its extremes are at the corners.
#[inline(always)]
fn slab_range(plane: SlotLanes, o: (SlotLanes, SlotLanes), inv: (SlotLanes, SlotLanes)) -> (SlotLanes, SlotLanes) {
    let (d_lo, d_hi) = (plane - o.1, plane - o.0);
    let (a, b, c, d) = (d_lo * inv.0, d_lo * inv.1, d_hi * inv.0, d_hi * inv.1);
    (a.fast_min(b).fast_min(c.fast_min(d)), a.fast_max(b).fast_max(c.fast_max(d)))
}

impl Bvh {
    /// [`Bvh::traverse`] for a packet: visits every leaf whose box one of the packet's active lanes
    /// enters before its lane of `*t_max`, roughly nearest first; `leaf(first, count, lanes, t_max)`
    /// tests positions `first..first + count` against the lanes of `lanes` (bits), lowers `t_max` in
    /// the lanes where it finds closer hits, and returns those lanes. With `ANY_HIT`, a lane leaves the
    /// traversal at its first hit, and the traversal ends when every lane has. Returns the lanes any
    /// leaf reported. Lanes outside the packet's active ones keep their `t_max`.
    #[inline]
    pub fn traverse_packet<const ANY_HIT: bool>(
        &self,
        rays: &PacketTraversal,
        t_max: &mut F32s,
        mut leaf: impl FnMut(usize, usize, u32, &mut F32s) -> u32,
    ) -> u32 {
        if self.nodes.is_empty() {
            return 0;
        }
        const STACK: usize = 64;
        let mut stack = [(0u32, F32s::ZERO); STACK];
        let mut sp = 0usize;
        let mut spill: Vec<(u32, F32s)> = Vec::new();
        let nodes: &[WideNode] = &self.nodes;
        let active = rays.active;
        let active_mask = lanes_mask(active);
        // Lanes out of the traversal (inactive, or done with `ANY_HIT`) carry −1: no box is entered
        // before it, and no hit is closer.
        let mut lim = active_mask.select(*t_max, F32s::splat(-1.0));
        let mut lim_max = max_lane(lim);
        let mut found = 0u32;
        let mut done = 0u32;
        let [ox, oy, oz] = rays.origin;
        let [ix, iy, iz] = rays.inv_dir;
        let oct = rays.octant;
        let (nx, ny, nz) = (oct & 1, 2 + ((oct >> 1) & 1), 4 + ((oct >> 2) & 1));
        let (fx, fy, fz) = (nx ^ 1, ny ^ 1, nz ^ 1);
        let [rox, roy, roz] = rays.origin_range;
        let [rix, riy, riz] = rays.inv_range;
        let mut current = 0u32;
        let mut entry = F32s::ZERO;
        'walk: loop {
            if current & LEAF_BIT == 0 {
                let node = &nodes[current as usize];
                let b = &node.bounds;
                let plane = |k: usize| SlotLanes::from(b[k]);
                // All the children against the whole packet at once.
                let near = slab_range(plane(nx), rox, rix)
                    .0
                    .fast_max(slab_range(plane(ny), roy, riy).0)
                    .fast_max(slab_range(plane(nz), roz, riz).0)
                    .fast_max(SlotLanes::splat(0.0));
                let far = slab_range(plane(fx), rox, rix)
                    .1
                    .fast_min(slab_range(plane(fy), roy, riy).1)
                    .fast_min(slab_range(plane(fz), roz, riz).1)
                    .fast_min(SlotLanes::splat(lim_max))
                    * SlotLanes::splat(ROBUST_FAR);
                let mut mask = near.simd_le(far).to_bitmask();
                let keys = near.to_array();
                // The children some lane enters, each with its lanes' entry distances (+∞ for the
                // lanes that miss it), by the packet's nearest entry.
                let mut hits = [(0u32, 0.0f32, F32s::ZERO); 16];
                let mut n = 0;
                while mask != 0 {
                    let k = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    let s = |p: usize| F32s::splat(b[p][k]);
                    let t_near = ((s(nx) - ox) * ix).max((s(ny) - oy) * iy).max((s(nz) - oz) * iz).max(F32s::ZERO);
                    let t_far = ((s(fx) - ox) * ix).min((s(fy) - oy) * iy).min((s(fz) - oz) * iz).min(lim)
                        * F32s::splat(ROBUST_FAR);
                    let enter = t_near.simd_le(t_far);
                    if enter.any() {
                        hits[n] = (node.children[k], keys[k], enter.select(t_near, F32s::splat(f32::INFINITY)));
                        n += 1;
                    }
                }
                if n > 0 {
                    // Farthest first, so the nearest is taken now and the others popped in order.
                    for i in 1..n {
                        let mut j = i;
                        while j > 0 && hits[j - 1].1 < hits[j].1 {
                            hits.swap(j - 1, j);
                            j -= 1;
                        }
                    }
                    for &(code, _, t) in &hits[..n - 1] {
                        if sp < STACK {
                            stack[sp] = (code, t);
                            sp += 1;
                        } else {
                            spill.push((code, t));
                        }
                    }
                    (current, _, entry) = hits[n - 1];
                    continue 'walk;
                }
            } else {
                let (first, count) = leaf_range(current);
                let lanes = entry.simd_le(lim).to_bitmask() & active & !done;
                if lanes != 0 {
                    let hit = leaf(first, count, lanes, &mut lim) & lanes;
                    if hit != 0 {
                        found |= hit;
                        if ANY_HIT {
                            done |= hit;
                            if done == active {
                                break 'walk;
                            }
                            lim = lanes_mask(done).select(F32s::splat(-1.0), lim);
                        }
                        lim_max = max_lane(lim);
                    }
                }
            }
            // Pop the next entry that one lane still enters before its closest hit.
            loop {
                let (code, t) = if let Some(e) = spill.pop() {
                    e
                } else if sp > 0 {
                    sp -= 1;
                    stack[sp]
                } else {
                    break 'walk;
                };
                if t.simd_le(lim).any() {
                    current = code;
                    entry = t;
                    break;
                }
            }
        }
        if !ANY_HIT {
            *t_max = active_mask.select(lim, *t_max);
        }
        found
    }
}

/// The lanes of the bits `bits`, as a mask.
#[inline(always)]
pub fn lanes_mask(bits: u32) -> F32s {
    let mut lane_bits = U32s::splat(0);
    *lane_bits.as_mut_array() = std::array::from_fn(|i| 1u32 << i);
    F32s::from_bits((U32s::splat(bits) & lane_bits).simd_ne(U32s::splat(0)))
}
