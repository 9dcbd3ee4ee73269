//! Shape blocks: up to [`BLOCK_SHAPES`] spheres, quads or disks of one kind in structure-of-arrays form, tested
//! against one ray at once — the transpose of [`super::packet`], which tests one shape against many
//! rays. A small scene's objects (a Cornell box: seven quads and two spheres) are two blocks, two lane
//! loops the compiler turns into SIMD instructions, where a BVH over them would cost a traversal and a
//! scalar test per object it reaches (Wald, Benthin & Boulos 2008 make the same trade for wide BVH
//! leaves, "Getting Rid of Packets").
//!
//! Each lane runs its shape's scalar kernel (`sphere_distance`, `quad_distance`, `disk_distance`), so a
//! block and the scalar tests give bit-identical distances (the tests check it).

use super::{Ray, Shape, disk, quad, sphere};
use glam::Vec3;

/// Shapes per block: eight `f32`s fill an AVX register (a block is tested against one ray, so sixteen
/// would leave half the lanes empty in most scenes).
pub const BLOCK_SHAPES: usize = 8;

/// A lane-wise `f32`.
type BlockLanes = [f32; BLOCK_SHAPES];

/// A vector per lane, component by component.
type LaneVec = [BlockLanes; 3];

fn set(v: &mut LaneVec, lane: usize, x: Vec3) {
    v[0][lane] = x.x;
    v[1][lane] = x.y;
    v[2][lane] = x.z;
}

/// Up to [`BLOCK_SHAPES`] spheres; unused lanes have a radius² of −∞, so they never hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphereLanes {
    center: LaneVec,
    r2: BlockLanes,
}

/// Up to [`BLOCK_SHAPES`] parallelograms; unused lanes have a zero normal, so every ray is parallel to them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuadLanes {
    corner: LaneVec,
    normal: LaneVec,
    edge_u: LaneVec,
    edge_v: LaneVec,
    w: LaneVec,
}

/// Up to [`BLOCK_SHAPES`] disks; unused lanes have a zero normal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiskLanes {
    center: LaneVec,
    normal: LaneVec,
    r2: BlockLanes,
}

/// A block of shapes of one kind.
// A scene holds a few blocks at most, inline so that a test reads one contiguous run of memory.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ShapeBlock {
    /// Spheres.
    Spheres(SphereLanes),
    /// Parallelograms.
    Quads(QuadLanes),
    /// Disks.
    Disks(DiskLanes),
}

impl ShapeBlock {
    /// Which kind of block `shape` goes into (0 spheres, 1 quads, 2 disks), if it has a block form.
    pub fn kind_of(shape: &Shape) -> Option<usize> {
        match shape {
            Shape::Sphere(_) => Some(0),
            Shape::Quad(_) => Some(1),
            Shape::Disk(_) => Some(2),
            Shape::Plane(_) | Shape::Triangle(_) | Shape::Mesh(_) => None,
        }
    }

    /// An empty block of the kind of `shape`, if that kind has a block form.
    pub fn for_shape(shape: &Shape) -> Option<ShapeBlock> {
        let zero = [[0.0; BLOCK_SHAPES]; 3];
        Some(match shape {
            Shape::Sphere(_) => {
                ShapeBlock::Spheres(SphereLanes { center: zero, r2: [f32::NEG_INFINITY; BLOCK_SHAPES] })
            }
            Shape::Quad(_) => {
                ShapeBlock::Quads(QuadLanes { corner: zero, normal: zero, edge_u: zero, edge_v: zero, w: zero })
            }
            Shape::Disk(_) => ShapeBlock::Disks(DiskLanes { center: zero, normal: zero, r2: [0.0; BLOCK_SHAPES] }),
            Shape::Plane(_) | Shape::Triangle(_) | Shape::Mesh(_) => return None,
        })
    }

    /// Puts `shape` in `lane`; false (and nothing changed) when it is not of the block's kind.
    pub fn set(&mut self, lane: usize, shape: &Shape) -> bool {
        match (self, shape) {
            (ShapeBlock::Spheres(b), Shape::Sphere(s)) => {
                set(&mut b.center, lane, s.center);
                b.r2[lane] = s.radius * s.radius;
            }
            (ShapeBlock::Quads(b), Shape::Quad(q)) => {
                set(&mut b.corner, lane, q.corner());
                set(&mut b.normal, lane, q.normal());
                set(&mut b.edge_u, lane, q.edge_u());
                set(&mut b.edge_v, lane, q.edge_v());
                set(&mut b.w, lane, q.coordinate_axis());
            }
            (ShapeBlock::Disks(b), Shape::Disk(d)) => {
                set(&mut b.center, lane, d.center);
                set(&mut b.normal, lane, d.normal);
                b.r2[lane] = d.radius * d.radius;
            }
            _ => return false,
        }
        true
    }

    /// The nearest lane's shape along `ray` in `(0, t_max)`: its distance and its lane (the first of
    /// equally near lanes).
    #[inline]
    pub fn nearest(&self, ray: &Ray, t_max: f32) -> Option<(f32, usize)> {
        let t = self.distances(ray, t_max);
        // A tree of minima, not a chain: the lanes' order is unpredictable, so branches per lane would
        // mispredict, and a chain of eight dependent minima waits on each. Distances are never NaN.
        let min = |a: f32, b: f32| if b < a { b } else { a };
        let m4: [f32; 4] = std::array::from_fn(|i| min(t[i], t[i + 4]));
        let m = min(min(m4[0], m4[2]), min(m4[1], m4[3]));
        if m < t_max {
            let lane = t.iter().position(|&x| x == m).expect("the minimum is one of the lanes");
            Some((m, lane))
        } else {
            None
        }
    }

    /// Whether any lane's shape lies along `ray` in `(0, t_max)`.
    #[inline]
    pub fn any_hit(&self, ray: &Ray, t_max: f32) -> bool {
        self.distances(ray, t_max).iter().fold(false, |any, &t| any | (t < f32::INFINITY))
    }

    /// For each lane, the distance along `ray` to its shape when it is in `(0, t_max)`, else
    /// `f32::INFINITY`.
    #[inline(always)]
    pub fn distances(&self, ray: &Ray, t_max: f32) -> BlockLanes {
        match self {
            ShapeBlock::Spheres(b) => b.distances(ray, t_max),
            ShapeBlock::Quads(b) => b.distances(ray, t_max),
            ShapeBlock::Disks(b) => b.distances(ray, t_max),
        }
    }
}

/// Lane `i` of `v`.
#[inline(always)]
fn lane(v: &LaneVec, i: usize) -> Vec3 {
    Vec3::new(v[0][i], v[1][i], v[2][i])
}

// Each block calls its shape's scalar kernel lane by lane: the kernels have no branches, so the
// compiler turns these loops into SIMD instructions over the block's lanes.

impl SphereLanes {
    /// [`sphere::sphere_distance`], lane by lane.
    #[inline(always)]
    fn distances(&self, ray: &Ray, t_max: f32) -> BlockLanes {
        std::array::from_fn(|i| sphere::sphere_distance(lane(&self.center, i), self.r2[i], ray.origin, ray.dir, t_max))
    }
}

impl QuadLanes {
    /// [`quad::quad_distance`], lane by lane.
    #[inline(always)]
    fn distances(&self, ray: &Ray, t_max: f32) -> BlockLanes {
        std::array::from_fn(|i| {
            let [corner, eu, ev, n, w] =
                [&self.corner, &self.edge_u, &self.edge_v, &self.normal, &self.w].map(|v| lane(v, i));
            quad::quad_distance(corner, eu, ev, n, w, ray.origin, ray.dir, t_max)
        })
    }
}

impl DiskLanes {
    /// [`disk::disk_distance`], lane by lane.
    #[inline(always)]
    fn distances(&self, ray: &Ray, t_max: f32) -> BlockLanes {
        std::array::from_fn(|i| {
            disk::disk_distance(lane(&self.center, i), lane(&self.normal, i), self.r2[i], ray.origin, ray.dir, t_max)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Disk, Plane, Quad, Sphere};
    use super::*;
    use crate::sampling::SampleStream;

    /// Every lane of a block equals the scalar test of its shape, bit for bit, on random rays (hits,
    /// misses, grazing ones, rays from inside, limited and unlimited), and unused lanes never hit.
    fn check(shapes: &[Shape], target: Vec3, spread: f32) {
        let mut block = ShapeBlock::for_shape(&shapes[0]).unwrap();
        for (lane, s) in shapes.iter().enumerate() {
            assert!(block.set(lane, s));
        }
        let mut stream = SampleStream::new(11, 0, 0);
        let mut v =
            |scale: f32| Vec3::new(stream.next_1d() - 0.5, stream.next_1d() - 0.5, stream.next_1d() - 0.5) * scale;
        let (mut hits, rays) = (0, 4000);
        for k in 0..rays {
            let origin = target + v(12.0);
            let aim = target + v(spread);
            let t_max = if k % 3 == 0 { (aim - origin).length() } else { f32::INFINITY };
            let ray = Ray::new(origin, aim - origin);
            let got = block.distances(&ray, t_max);
            for (lane, got) in got.iter().enumerate() {
                let want = shapes.get(lane).and_then(|s| s.intersect(&ray, t_max)).map_or(f32::INFINITY, |h| h.t);
                assert_eq!(got.to_bits(), want.to_bits(), "lane {lane} of {ray:?}: {got} vs {want}");
                hits += usize::from(want.is_finite());
            }
        }
        assert!(hits > rays / 10, "{hits} hits in {rays} rays");
    }

    #[test]
    fn sphere_lanes_equal_the_scalar_test() {
        let spheres: Vec<Shape> = (0..5)
            .map(|i| {
                let i = i as f32;
                Shape::Sphere(Sphere { center: Vec3::new(i - 2.0, 0.3 * i, 0.5 * i), radius: 0.4 + 0.5 * i })
            })
            .collect();
        check(&spheres, Vec3::ZERO, 6.0);
    }

    #[test]
    fn quad_lanes_equal_the_scalar_test() {
        let quads: Vec<Shape> = (0..BLOCK_SHAPES)
            .map(|i| {
                let i = i as f32;
                Shape::Quad(Quad::new(
                    Vec3::new(i - 4.0, 0.5, 2.0 - i),
                    Vec3::new(2.0, 0.3 * i, 0.0),
                    Vec3::new(0.5, -0.2, 1.8 + 0.1 * i),
                ))
            })
            .collect();
        check(&quads, Vec3::new(0.0, 0.5, 0.0), 8.0);
    }

    #[test]
    fn disk_lanes_equal_the_scalar_test() {
        let disks: Vec<Shape> = (0..3)
            .map(|i| {
                let i = i as f32;
                let normal = Vec3::new(0.6, 0.1 * i, 0.8).normalize();
                Shape::Disk(Disk { center: Vec3::new(i, 0.0, 2.0 - i), normal, radius: 1.2 })
            })
            .collect();
        check(&disks, Vec3::new(1.0, 0.0, 1.0), 5.0);
    }

    #[test]
    fn blocks_take_only_their_kind() {
        let sphere = Shape::Sphere(Sphere { center: Vec3::ZERO, radius: 1.0 });
        let quad = Shape::Quad(Quad::new(Vec3::ZERO, Vec3::X, Vec3::Y));
        let mut block = ShapeBlock::for_shape(&sphere).unwrap();
        assert!(!block.set(0, &quad));
        assert!(ShapeBlock::for_shape(&Shape::Plane(Plane { point: Vec3::ZERO, normal: Vec3::Y })).is_none());
    }
}
