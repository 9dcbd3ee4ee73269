//! Acceleration structures: bounding boxes and the bounding volume hierarchy that every mesh and the
//! scene's top level use (see `docs/benchmarks.md`, "History of the speed work", for why this one).

mod aabb;
pub mod bvh;
pub mod huge;
pub mod packet;

pub use aabb::Aabb;
pub use bvh::{Bvh, BvhStats, TraversalRay};
pub use huge::HugeVec;
pub use packet::PacketTraversal;
