//! Indexed triangle meshes with optional per-vertex normals and texture coordinates, each with its own
//! BVH.
//!
//! A mesh is held in an `Arc` by every object that shows it, so one mesh under several transforms
//! (instancing) is stored once. Shading normals are interpolated from the vertex normals; the
//! geometric normal (from the triangle's edges) is kept beside them for ray offsets and light-leak
//! tests.

use super::triangle::{TrianglePacket, WatertightRay, WatertightRays};
use super::{PrimHit, Ray, SurfacePoint};
use crate::accel::packet::lanes_mask;
use crate::accel::{Aabb, Bvh, BvhStats, HugeVec, PacketTraversal, TraversalRay};
use crate::simd::{F32s, U32s, Vec3s};
use glam::{Vec2, Vec3};
use std::fmt;

/// A mesh as a file gives it: shared vertices and triangles of indices into them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshData {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Per-vertex normals: empty, or one per position.
    pub normals: Vec<Vec3>,
    /// Per-vertex texture coordinates: empty, or one per position.
    pub uvs: Vec<Vec2>,
    /// Triangles, counter-clockwise seen from the front.
    pub indices: Vec<[u32; 3]>,
}

/// What is wrong with a [`MeshData`].
#[derive(Clone, Debug, PartialEq)]
pub struct MeshError {
    /// A sentence naming the vertex or triangle.
    pub message: String,
}

impl fmt::Display for MeshError {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl MeshData {
    /// Checks what [`Mesh::new`] needs: finite positions, indices in range, attribute counts.
    pub fn validate(&self) -> Result<(), MeshError> {
        let err = |message: String| Err(MeshError { message });
        if self.indices.is_empty() {
            return err("the mesh has no triangles".into());
        }
        if self.indices.len() > crate::accel::bvh::MAX_PRIMITIVES {
            return err(format!("{} triangles are more than one mesh can hold", self.indices.len()));
        }
        if let Some(i) = self.positions.iter().position(|p| !p.is_finite()) {
            return err(format!("vertex {i} has a non-finite position {}", self.positions[i]));
        }
        if !self.normals.is_empty() && self.normals.len() != self.positions.len() {
            return err(format!("{} normals for {} vertices", self.normals.len(), self.positions.len()));
        }
        if !self.uvs.is_empty() && self.uvs.len() != self.positions.len() {
            return err(format!("{} texture coordinates for {} vertices", self.uvs.len(), self.positions.len()));
        }
        let n = self.positions.len();
        for (t, tri) in self.indices.iter().enumerate() {
            if let Some(&i) = tri.iter().find(|&&i| i as usize >= n) {
                return err(format!("triangle {t} uses vertex {i}, but there are only {n} vertices"));
            }
        }
        Ok(())
    }
}

/// The most triangles a packet's footprint may cover for [`Mesh::intersect_packet`] to trace it as a
/// packet ([`Mesh::packet_pays`]): the Stanford bunny's packets cover about 15–30, a million-triangle
/// sphere's about 180.
const PACKET_TRIANGLES: f32 = 64.0;

/// Most triangles in one BVH leaf: two packets.
const LEAF_TRIANGLES: usize = 8;

/// A triangle mesh ready for ray queries: triangles in BVH order, their vertices copied beside them.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    /// Each triangle's three vertices, in BVH leaf order.
    triangles: Vec<[Vec3; 3]>,
    /// The same vertices in packets of four (the hot data of the intersection test): each leaf's
    /// triangles fill ⌈n / 4⌉ packets of their own, and the BVH's leaves name packet ranges.
    packets: HugeVec<TrianglePacket>,
    /// The position in `triangles` of each packet's lane 0 (its other lanes follow).
    packet_first: Vec<u32>,
    /// Each triangle's vertex indices, in the same order.
    indices: Vec<[u32; 3]>,
    normals: Vec<Vec3>,
    uvs: Vec<Vec2>,
    bvh: Bvh,
    area: f32,
    vertex_count: usize,
}

impl Mesh {
    /// Validates `data` and builds the mesh's BVH.
    pub fn new(data: MeshData) -> Result<Mesh, MeshError> {
        data.validate()?;
        let MeshData { positions, normals, uvs, indices } = data;
        let corners = |t: &[u32; 3]| [positions[t[0] as usize], positions[t[1] as usize], positions[t[2] as usize]];
        // A triangle of no area is never hit: an empty box leaves it out of the BVH; so does a repeat
        // of a triangle (the same corners in the same turn), which could never be the nearest hit.
        let bounds: Vec<Aabb> = indices
            .iter()
            .map(|t| {
                let [a, b, c] = corners(t);
                if (b - a).cross(c - a) == Vec3::ZERO { Aabb::EMPTY } else { Aabb::from_points([a, b, c]) }
            })
            .collect();
        let turn = |i: usize| {
            let bits = corners(&indices[i]).map(|p| p.to_array().map(f32::to_bits));
            let first = (0..3).min_by_key(|&k| bits[k]).unwrap_or(0);
            [bits[first], bits[(first + 1) % 3], bits[(first + 2) % 3]]
        };
        let mut bvh = Bvh::build_blocked_unique(&bounds, LEAF_TRIANGLES, TrianglePacket::LANES, turn);
        let order = bvh.primitive_order();
        let indices: Vec<[u32; 3]> = order.iter().map(|&i| indices[i as usize]).collect();
        let triangles: Vec<[Vec3; 3]> = indices.iter().map(corners).collect();
        // Packets in the order of the leaves' positions, so the memory follows the tree.
        let mut leaves: Vec<(usize, usize)> = bvh.leaves().collect();
        leaves.sort_unstable();
        let mut packets = Vec::with_capacity(triangles.len().div_ceil(TrianglePacket::LANES) + leaves.len());
        let mut packet_first = Vec::with_capacity(packets.capacity());
        let mut leaf_packets = vec![0u32; triangles.len()];
        for &(first, count) in &leaves {
            leaf_packets[first] = packets.len() as u32;
            for start in (first..first + count).step_by(TrianglePacket::LANES) {
                let end = (start + TrianglePacket::LANES).min(first + count);
                packets.push(TrianglePacket::new(&triangles[start..end]));
                packet_first.push(start as u32);
            }
        }
        bvh.relabel_leaves(|first, count| (leaf_packets[first] as usize, count.div_ceil(TrianglePacket::LANES)));
        let area = triangles.iter().map(|[a, b, c]| 0.5 * (*b - *a).cross(*c - *a).length()).sum();
        // Normals that cannot be normalised are dropped, so the interpolation never meets a NaN.
        let normals = if normals.iter().all(|n| n.is_finite()) { normals } else { Vec::new() };
        let uvs = if uvs.iter().all(|n| n.is_finite()) { uvs } else { Vec::new() };
        Ok(Mesh {
            triangles,
            packets: HugeVec::new(packets),
            packet_first,
            indices,
            normals,
            uvs,
            bvh,
            area,
            vertex_count: positions.len(),
        })
    }

    /// The mesh's values as little-endian bytes, appended to `out`, for the scene's content hash: each
    /// triangle's vertices and vertex indices (in the mesh's order, which the input alone decides), the
    /// normals and the texture coordinates.
    pub fn write_content(&self, out: &mut Vec<u8>) {
        let floats = self.triangles.iter().flatten().flat_map(|v| v.to_array());
        let floats = floats.chain(self.normals.iter().flat_map(|n| n.to_array()));
        out.extend(floats.chain(self.uvs.iter().flat_map(|uv| uv.to_array())).flat_map(f32::to_le_bytes));
        out.extend(self.indices.iter().flatten().flat_map(|i| i.to_le_bytes()));
    }

    /// The mesh as data again (triangles in BVH order), to derive another mesh from it.
    pub fn to_data(&self) -> MeshData {
        let mut positions = vec![Vec3::ZERO; self.vertex_count];
        for (t, corners) in self.indices.iter().zip(&self.triangles) {
            for (&i, &p) in t.iter().zip(corners) {
                positions[i as usize] = p;
            }
        }
        MeshData { positions, normals: self.normals.clone(), uvs: self.uvs.clone(), indices: self.indices.clone() }
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.vertex_count
    }

    /// Whether the mesh carries per-vertex texture coordinates.
    pub fn has_uvs(&self) -> bool {
        !self.uvs.is_empty()
    }

    /// Whether the mesh carries per-vertex normals.
    pub fn has_normals(&self) -> bool {
        !self.normals.is_empty()
    }

    /// Total area.
    pub fn area(&self) -> f32 {
        self.area
    }

    /// The box of all vertices.
    pub fn bounds(&self) -> Aabb {
        self.bvh.bounds()
    }

    /// The BVH's size.
    pub fn bvh_stats(&self) -> BvhStats {
        self.bvh.stats()
    }

    /// Bytes held by the mesh (triangles, indices, attributes, BVH).
    pub fn bytes(&self) -> usize {
        self.triangles.len() * 36
            + self.packets.len() * (std::mem::size_of::<TrianglePacket>() + 4)
            + self.indices.len() * 12
            + self.normals.len() * 12
            + self.uvs.len() * 8
            + self.bvh.stats().bytes
    }

    /// The index in the source [`MeshData`] of triangle `i` of the internal order.
    pub fn source_triangle(&self, i: usize) -> u32 {
        self.bvh.primitive_order()[i]
    }

    /// Triangle `i`'s vertices (in the mesh's internal order).
    pub fn triangle(&self, i: usize) -> [Vec3; 3] {
        self.triangles[i]
    }

    /// The nearest triangle hit in `(0, t_max)`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<PrimHit> {
        let tri_ray = WatertightRay::new(ray).packet();
        let mut best = None;
        let mut t_max = t_max;
        let packets: &[TrianglePacket] = &self.packets;
        self.bvh.traverse::<false>(&TraversalRay::new(ray.origin, ray.dir), &mut t_max, |first, count, t_max| {
            let mut hit = false;
            for (k, packet) in packets[first..first + count].iter().enumerate() {
                if let Some((lane, h)) = tri_ray.intersect(packet, *t_max) {
                    *t_max = h.t;
                    best = Some((first + k, lane, h));
                    hit = true;
                }
            }
            hit
        });
        best.map(|(packet, lane, h)| PrimHit {
            t: h.t,
            prim: self.packet_first[packet] + lane as u32,
            barycentric: h.barycentric,
        })
    }

    /// Whether any triangle lies along the ray in `(0, t_max)`; stops at the first found.
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        let tri_ray = WatertightRay::new(ray).packet();
        let mut t_max = t_max;
        let packets: &[TrianglePacket] = &self.packets;
        self.bvh.traverse::<true>(&TraversalRay::new(ray.origin, ray.dir), &mut t_max, |first, count, t_max| {
            packets[first..first + count].iter().any(|packet| tri_ray.hits_any(packet, *t_max))
        })
    }

    /// Whether the lanes of `active` are likely to meet few enough triangles together for a packet
    /// traversal to pay: the packet's width where it meets the mesh (the spread of its origins, plus
    /// that of its directions times the distance to the mesh's centre) squared, over the mesh's area
    /// per triangle, is the number of triangles its footprint covers. A packet pays while its rays
    /// share most leaves; past [`PACKET_TRIANGLES`] triangles (a fine mesh, or rays far apart) they
    /// share few, and one ray at a time is faster (a million-triangle sphere's primary rays: 0.68×).
    #[inline]
    fn packet_pays(&self, origin: &Vec3s, dir: &Vec3s, active: u32) -> bool {
        let (mut lo, mut hi) = ([Vec3::INFINITY; 2], [Vec3::NEG_INFINITY; 2]);
        for lane in (0..crate::simd::LANES).filter(|&l| active & (1 << l) != 0) {
            for (k, v) in [origin.lane(lane), dir.lane(lane)].into_iter().enumerate() {
                lo[k] = lo[k].min(v);
                hi[k] = hi[k].max(v);
            }
        }
        let distance = (self.bounds().center() - lo[0]).length();
        let width = (hi[0] - lo[0]).max_element() + (hi[1] - lo[1]).max_element() * distance;
        width * width * self.triangles.len() as f32 <= PACKET_TRIANGLES * self.area
    }

    /// [`Mesh::intersect`] for the lanes of `active` (bits) of a coherent packet of rays, each with its
    /// `t_max`: `None` when the rays are not coherent enough for a packet (their directions in more
    /// than one octant, or along different dominant axes), else each lane's nearest hit as the one-ray
    /// search finds it, bit for bit, except in the lanes of [`MeshPacketHits::tied`].
    #[inline]
    pub fn intersect_packet(&self, origin: &Vec3s, dir: &Vec3s, t_max: F32s, active: u32) -> Option<MeshPacketHits> {
        if !self.packet_pays(origin, dir, active) {
            return None;
        }
        let traversal = PacketTraversal::new(origin, dir, active)?;
        let rays = WatertightRays::new(origin, dir, active)?;
        let mut hits =
            MeshPacketHits { t: t_max, prim: U32s::splat(u32::MAX), barycentric: [F32s::ZERO; 2], found: 0, tied: 0 };
        let mut found = F32s::ZERO;
        let mut tied = F32s::ZERO;
        let packets: &[TrianglePacket] = &self.packets;
        let mut t = t_max;
        self.bvh.traverse_packet::<false>(&traversal, &mut t, |first, count, lanes, t| {
            let lanes = lanes_mask(lanes);
            let mut hit = F32s::ZERO;
            for (k, packet) in packets[first..first + count].iter().enumerate() {
                // The packet's triangles, as vertices (splatted from memory, cheaper than from the
                // packet's lanes).
                let start = self.packet_first[first + k] as usize;
                for (lane, triangle) in self.triangles[start..start + packet.len()].iter().enumerate() {
                    let h = rays.test(triangle);
                    // The one-ray search keeps the first of equal distances in its own order, which
                    // the packet's may not follow: such lanes are left to it.
                    tied |= h.inside & h.t.simd_eq(*t) & (found | hit) & lanes;
                    let closer = h.hit(*t) & lanes;
                    if closer.any() {
                        let (b1, b2) = h.barycentric();
                        *t = closer.select(h.t, *t);
                        hits.barycentric =
                            [closer.select(b1, hits.barycentric[0]), closer.select(b2, hits.barycentric[1])];
                        let prim = U32s::splat((start + lane) as u32);
                        hits.prim = closer.to_bits().select(prim, hits.prim);
                        hit |= closer;
                    }
                }
            }
            found |= hit;
            hit.to_bitmask()
        });
        hits.t = t;
        hits.found = found.to_bitmask();
        hits.tied = tied.to_bitmask();
        Some(hits)
    }

    /// [`Mesh::occluded`] for the lanes of `active` (bits) of a coherent packet of rays, each with its
    /// `t_max`, as bits; `None` when the rays are not coherent ([`Mesh::intersect_packet`]).
    #[inline]
    pub fn occluded_packet(&self, origin: &Vec3s, dir: &Vec3s, t_max: F32s, active: u32) -> Option<u32> {
        if !self.packet_pays(origin, dir, active) {
            return None;
        }
        let traversal = PacketTraversal::new(origin, dir, active)?;
        let rays = WatertightRays::new(origin, dir, active)?;
        let packets: &[TrianglePacket] = &self.packets;
        let mut t = t_max;
        Some(self.bvh.traverse_packet::<true>(&traversal, &mut t, |first, count, lanes, t| {
            let mut hit = 0u32;
            for (k, packet) in packets[first..first + count].iter().enumerate() {
                let start = self.packet_first[first + k] as usize;
                for triangle in &self.triangles[start..start + packet.len()] {
                    hit |= rays.test(triangle).hit(*t).to_bitmask() & lanes;
                    if hit == lanes {
                        return hit;
                    }
                }
            }
            hit
        }))
    }

    /// The surface at a hit found by [`Mesh::intersect`]: the point from the barycentrics, the
    /// geometric normal from the edges, the interpolated shading normal (the geometric one without
    /// vertex normals), and the interpolated texture coordinates (the barycentrics without them).
    pub fn surface(&self, hit: &PrimHit) -> SurfacePoint {
        let i = hit.prim as usize;
        let [p0, p1, p2] = self.triangles[i];
        let (b1, b2) = (hit.barycentric.x, hit.barycentric.y);
        let b0 = 1.0 - b1 - b2;
        let point = b0 * p0 + b1 * p1 + b2 * p2;
        let mut ng = (p1 - p0).cross(p2 - p0).normalize_or_zero();
        let [i0, i1, i2] = self.indices[i].map(|k| k as usize);
        let mut ns = ng;
        if !self.normals.is_empty() {
            let n = (b0 * self.normals[i0] + b1 * self.normals[i1] + b2 * self.normals[i2]).normalize_or_zero();
            if n != Vec3::ZERO {
                ns = n;
                if ng.dot(ns) < 0.0 {
                    ng = -ng;
                }
            }
        }
        let uv = if self.uvs.is_empty() {
            Vec2::new(b1, b2)
        } else {
            b0 * self.uvs[i0] + b1 * self.uvs[i1] + b2 * self.uvs[i2]
        };
        SurfacePoint { point, geometric_normal: ng, shading_normal: ns, uv }
    }

    /// ∂p/∂u and ∂p/∂v on triangle `i` (of the internal order), constant over it: from its texture
    /// coordinates, or its edges v1 − v0 and v2 − v0 without them (where (u, v) are the barycentrics).
    pub fn tangents(&self, i: usize) -> (Vec3, Vec3) {
        let [p0, p1, p2] = self.triangles[i];
        let (e1, e2) = (p1 - p0, p2 - p0);
        if self.uvs.is_empty() {
            return (e1, e2);
        }
        let [t0, t1, t2] = self.indices[i].map(|k| self.uvs[k as usize]);
        position_derivatives(e1, e2, t1 - t0, t2 - t0)
    }
}

/// What [`Mesh::intersect_packet`] finds along each lane of a packet.
#[derive(Clone, Copy, Debug)]
pub struct MeshPacketHits {
    /// The nearest distance (the lane's `t_max` where nothing was hit).
    pub t: F32s,
    /// The triangle hit, in the mesh's internal order.
    pub prim: U32s,
    /// The barycentric weights `(b1, b2)` of the hit.
    pub barycentric: [F32s; 2],
    /// The lanes that hit, as bits.
    pub found: u32,
    /// The lanes (bits) where two triangles may tie for the nearest: their one-ray search decides.
    pub tied: u32,
}

impl MeshPacketHits {
    /// Lane `lane`'s hit, as [`Mesh::intersect`] returns it.
    #[inline]
    pub fn get(&self, lane: usize) -> Option<PrimHit> {
        (self.found & (1 << lane) != 0).then(|| PrimHit {
            t: self.t.as_array()[lane],
            prim: self.prim.as_array()[lane],
            barycentric: Vec2::new(self.barycentric[0].as_array()[lane], self.barycentric[1].as_array()[lane]),
        })
    }
}

/// ∂p/∂u and ∂p/∂v of a triangle with edges `e1`, `e2` whose texture coordinates change by `d1`, `d2`
/// along them: the solution of e1 = d1.u ∂p/∂u + d1.v ∂p/∂v, e2 = d2.u ∂p/∂u + d2.v ∂p/∂v (as in
/// pbrt's triangle). Zero when the texture coordinates are degenerate (collinear or coincident).
#[inline]
fn position_derivatives(e1: Vec3, e2: Vec3, d1: Vec2, d2: Vec2) -> (Vec3, Vec3) {
    let det = d1.x * d2.y - d1.y * d2.x;
    let scale = d1.abs().max_element().max(d2.abs().max_element());
    if det.abs() <= 1e-9 * scale * scale || !det.is_finite() {
        return (Vec3::ZERO, Vec3::ZERO);
    }
    let inv = 1.0 / det;
    ((d2.y * e1 - d1.y * e2) * inv, (d1.x * e2 - d2.x * e1) * inv)
}

/// Test meshes: an icosphere, a cube and a grid, made here so tests need no files.
pub mod generate {
    use super::MeshData;
    use glam::{Vec2, Vec3};
    use std::collections::HashMap;

    /// A unit-radius icosphere around the origin, `subdivisions` times refined (20 · 4ⁿ triangles),
    /// with its outward normals and the sphere's texture coordinates (see [`crate::geometry::Shape::surface`]).
    pub fn icosphere(subdivisions: u32) -> MeshData {
        let t = (1.0 + 5f32.sqrt()) / 2.0;
        let mut positions: Vec<Vec3> = [
            (-1.0, t, 0.0),
            (1.0, t, 0.0),
            (-1.0, -t, 0.0),
            (1.0, -t, 0.0),
            (0.0, -1.0, t),
            (0.0, 1.0, t),
            (0.0, -1.0, -t),
            (0.0, 1.0, -t),
            (t, 0.0, -1.0),
            (t, 0.0, 1.0),
            (-t, 0.0, -1.0),
            (-t, 0.0, 1.0),
        ]
        .iter()
        .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
        .collect();
        let mut indices: Vec<[u32; 3]> = vec![
            [0, 11, 5],
            [0, 5, 1],
            [0, 1, 7],
            [0, 7, 10],
            [0, 10, 11],
            [1, 5, 9],
            [5, 11, 4],
            [11, 10, 2],
            [10, 7, 6],
            [7, 1, 8],
            [3, 9, 4],
            [3, 4, 2],
            [3, 2, 6],
            [3, 6, 8],
            [3, 8, 9],
            [4, 9, 5],
            [2, 4, 11],
            [6, 2, 10],
            [8, 6, 7],
            [9, 8, 1],
        ];
        for _ in 0..subdivisions {
            let mut midpoints: HashMap<(u32, u32), u32> = HashMap::new();
            let mut mid = |a: u32, b: u32, positions: &mut Vec<Vec3>| {
                *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
                    positions.push((positions[a as usize] + positions[b as usize]).normalize());
                    positions.len() as u32 - 1
                })
            };
            let mut next = Vec::with_capacity(indices.len() * 4);
            for [a, b, c] in indices {
                let ab = mid(a, b, &mut positions);
                let bc = mid(b, c, &mut positions);
                let ca = mid(c, a, &mut positions);
                next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
            }
            indices = next;
        }
        let uvs = positions
            .iter()
            .map(|p| {
                Vec2::new(
                    0.5 + (-p.x).atan2(-p.z) / (2.0 * std::f32::consts::PI),
                    0.5 + p.y.clamp(-1.0, 1.0).asin() / std::f32::consts::PI,
                )
            })
            .collect();
        MeshData { normals: positions.clone(), positions, uvs, indices }
    }

    /// The cube `[-1, 1]³` as 12 triangles on 8 shared vertices, outward-facing, without normals.
    pub fn cube() -> MeshData {
        let positions = (0..8)
            .map(|i| {
                Vec3::new(
                    if i & 1 == 0 { -1.0 } else { 1.0 },
                    if i & 2 == 0 { -1.0 } else { 1.0 },
                    if i & 4 == 0 { -1.0 } else { 1.0 },
                )
            })
            .collect();
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let indices = quads.iter().flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]]).collect();
        MeshData { positions, normals: Vec::new(), uvs: Vec::new(), indices }
    }

    /// An `n × n` grid of quads (2 n² triangles) over `[0, 1]²` in the plane z = 0, facing +z, with
    /// texture coordinates equal to (x, y) and normals +z.
    pub fn grid(n: u32) -> MeshData {
        let side = n + 1;
        let mut positions = Vec::new();
        let mut uvs = Vec::new();
        for j in 0..side {
            for i in 0..side {
                let (x, y) = (i as f32 / n as f32, j as f32 / n as f32);
                positions.push(Vec3::new(x, y, 0.0));
                uvs.push(Vec2::new(x, y));
            }
        }
        let mut indices = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let a = j * side + i;
                indices.push([a, a + 1, a + side + 1]);
                indices.push([a, a + side + 1, a + side]);
            }
        }
        MeshData { normals: vec![Vec3::Z; positions.len()], positions, uvs, indices }
    }
}

#[cfg(test)]
mod tests {
    use super::generate::*;
    use super::*;

    #[test]
    fn validation_names_the_bad_vertex_or_triangle() {
        let mut m = cube();
        m.indices[5][1] = 8;
        assert_eq!(Mesh::new(m).unwrap_err().message, "triangle 5 uses vertex 8, but there are only 8 vertices");
        let mut m = cube();
        m.positions[3].y = f32::NAN;
        assert!(Mesh::new(m).unwrap_err().message.starts_with("vertex 3 has a non-finite position"));
        let mut m = cube();
        m.normals = vec![Vec3::Z; 3];
        assert!(Mesh::new(m).unwrap_err().message.contains("3 normals for 8 vertices"));
        assert!(Mesh::new(MeshData::default()).is_err());
    }

    #[test]
    fn cube_hits_have_the_right_distance_normal_and_area() {
        let m = Mesh::new(cube()).unwrap();
        assert_eq!(m.triangle_count(), 12);
        assert!((m.area() - 24.0).abs() < 1e-5);
        let ray = Ray::new(Vec3::new(0.2, 0.3, -5.0), Vec3::Z);
        let h = m.intersect(&ray, f32::INFINITY).unwrap();
        assert!((h.t - 4.0).abs() < 1e-6);
        let s = m.surface(&h);
        assert!((s.point - Vec3::new(0.2, 0.3, -1.0)).length() < 1e-6);
        assert!(s.geometric_normal.z.abs() > 0.999_999);
        assert_eq!(s.shading_normal, s.geometric_normal);
        assert!(m.occluded(&ray, 4.5));
        assert!(!m.occluded(&ray, 3.5));
        assert!(m.intersect(&Ray::new(Vec3::new(3.0, 0.0, -5.0), Vec3::Z), f32::INFINITY).is_none());
    }

    #[test]
    fn smooth_normals_are_interpolated_and_geometric_kept() {
        let m = Mesh::new(icosphere(1)).unwrap();
        let dir = Vec3::new(0.1, 0.23, 1.0).normalize();
        let h = m.intersect(&Ray::new(-3.0 * dir, dir), f32::INFINITY).unwrap();
        let s = m.surface(&h);
        // The interpolated normal of a sphere's vertices points nearly along the point itself...
        assert!(s.shading_normal.dot(s.point.normalize()) > 0.99);
        // ...and differs from the flat facet's.
        assert!(s.shading_normal.dot(s.geometric_normal) < 0.999_9);
        assert!(s.shading_normal.dot(s.geometric_normal) > 0.9);
        assert!((s.shading_normal.length() - 1.0).abs() < 1e-5);
    }

    #[test]
    fn grid_texture_coordinates_follow_the_hit() {
        let m = Mesh::new(grid(4)).unwrap();
        let h = m.intersect(&Ray::new(Vec3::new(0.3, 0.7, 1.0), -Vec3::Z), f32::INFINITY).unwrap();
        let s = m.surface(&h);
        assert!((s.uv - Vec2::new(0.3, 0.7)).length() < 1e-6, "{}", s.uv);
        assert_eq!(s.shading_normal, Vec3::Z);
    }

    #[test]
    fn every_triangle_sits_in_exactly_one_packet_lane() {
        for data in [cube(), icosphere(3), grid(37)] {
            let m = Mesh::new(data).unwrap();
            let mut seen = vec![0u32; m.triangle_count()];
            for (p, packet) in m.packets.iter().enumerate() {
                let first = m.packet_first[p] as usize;
                for lane in 0..TrianglePacket::LANES {
                    let tri = packet.lane(lane);
                    if tri.iter().all(|v| v.is_nan()) {
                        continue;
                    }
                    assert_eq!(tri, m.triangles[first + lane], "packet {p} lane {lane}");
                    seen[first + lane] += 1;
                }
            }
            assert!(seen.iter().all(|&s| s == 1), "{seen:?}");
            // Every leaf names its own packets: together they are all the packets, once each.
            let mut packets = vec![0u32; m.packets.len()];
            for (first, count) in m.bvh.leaves() {
                packets[first..first + count].iter_mut().for_each(|c| *c += 1);
            }
            assert!(packets.iter().all(|&c| c == 1));
        }
    }

    #[test]
    fn a_mesh_on_huge_pages_finds_the_brute_force_hits() {
        // 125 000 triangles: their packets are large enough for the huge-page mapping.
        let m = Mesh::new(grid(250)).unwrap();
        assert!(m.packets.is_mapped() || !cfg!(target_os = "linux"));
        let mut stream = crate::sampling::SampleStream::for_pixel(0x2545_F491_4F6C_DD1D, 0);
        let mut f = move || stream.next_1d();
        for i in 0..300 {
            let origin = Vec3::new(f() * 1.4 - 0.2, f() * 1.4 - 0.2, 0.2 + f());
            let dir = Vec3::new(f() - 0.5, f() - 0.5, -f()).normalize();
            let ray = Ray::new(origin, dir);
            let w = WatertightRay::new(&ray);
            let mut expected = None;
            let mut t_max = f32::INFINITY;
            for k in 0..m.triangle_count() {
                let [a, b, c] = m.triangle(k);
                if let Some(h) = w.intersect(a, b, c, t_max) {
                    t_max = h.t;
                    expected = Some(h.t);
                }
            }
            assert_eq!(m.intersect(&ray, f32::INFINITY).map(|h| h.t.to_bits()), expected.map(f32::to_bits), "ray {i}");
            assert_eq!(m.occluded(&ray, f32::INFINITY), expected.is_some(), "ray {i}");
        }
    }
}
