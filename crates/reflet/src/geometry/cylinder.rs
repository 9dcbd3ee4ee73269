//! An open cylinder (a tube without caps) as a triangle mesh, built once when the scene is read.
//!
//! reflet has no analytic cylinder: a tube is a ruled surface, exact along its axis with one row of
//! quads, so a fine polygon around it is all the mesh needs, and it then shares the mesh's BVH,
//! sampling and packet code instead of adding a third intersector. The shape is Mitsuba 3's
//! `cylinder` (`src/shapes/cylinder.cpp`):
//!
//! - its axis runs from `p0` to `p1`; its local frame is (s, t, n) with n = (p1 − p0)/|p1 − p0| and
//!   s, t the orthonormal basis of Duff et al. 2017 ("Building an orthonormal basis, revisited",
//!   JCGT 6(1)), the one Mitsuba's `Frame3f` builds;
//! - a point p0 + r (cos φ s + sin φ t) + z n has texture coordinates (φ / 2π, z / |p1 − p0|);
//! - its normal points away from the axis (towards it with `flip`).
//!
//! Vertex normals are the analytic ones. Interpolated across a facet they give exactly the direction
//! from the axis to the hit point (the facet's points and its normals are the same blends of the two
//! columns' unit vectors), so the shading is that of the true cylinder; only the silhouette is a
//! polygon, at most r (1 − cos(π/N)) inside the circle.

use super::MeshData;
use glam::{DVec3, Vec2};

/// Segments around the axis: the polygon's chords fall at most r (1 − cos(π/256)) = 7.5 · 10⁻⁵ r inside
/// the circle (below the 10⁻⁴ r the silhouette is held to).
pub const SEGMENTS: u32 = 256;

/// The largest distance from the tessellated tube to the true one, as a fraction of the radius.
pub fn relative_error(segments: u32) -> f64 {
    1.0 - (std::f64::consts::PI / f64::from(segments)).cos()
}

/// The orthonormal basis (s, t) of the unit vector `n` (Duff et al. 2017, listing 3), so that
/// (s, t, n) is right-handed; Mitsuba's `coordinate_system`.
pub fn basis(n: DVec3) -> (DVec3, DVec3) {
    let sign = 1f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x), DVec3::new(b, sign + n.y * n.y * a, -n.y))
}

/// The tube of radius `radius` around the segment `p0`–`p1` as a mesh of `segments` quads (two
/// triangles each) with vertex normals and Mitsuba's texture coordinates; its triangles turn
/// counter-clockwise seen from the side the normals point to (outside, or inside with `flip`).
/// The caller checks that `radius` > 0 and `p0` ≠ `p1`.
pub fn tessellate(p0: DVec3, p1: DVec3, radius: f64, flip: bool, segments: u32) -> MeshData {
    let axis = p1 - p0;
    let (s, t) = basis(axis.normalize());
    let columns = segments + 1; // the seam's column twice: u = 0 and u = 1
    let mut data = MeshData::default();
    for i in 0..columns {
        // The last column is the first again, exactly (not cos(2π) ≈ 1).
        let k = i % segments;
        let phi = std::f64::consts::TAU * f64::from(k) / f64::from(segments);
        let out = phi.cos() * s + phi.sin() * t;
        let u = i as f32 / segments as f32;
        for (z, v) in [(0.0, 0.0), (1.0, 1.0)] {
            data.positions.push((p0 + radius * out + z * axis).as_vec3());
            data.normals.push(if flip { -out } else { out }.as_vec3());
            data.uvs.push(Vec2::new(u, v));
        }
    }
    for i in 0..segments {
        // Column i's bottom and top, then column i + 1's: ∂p/∂φ × ∂p/∂z points outward.
        let (a, e) = (2 * i, 2 * i + 1);
        let (b, c) = (2 * i + 2, 2 * i + 3);
        if flip {
            data.indices.extend([[a, c, b], [a, e, c]]);
        } else {
            data.indices.extend([[a, b, c], [a, c, e]]);
        }
    }
    data
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Mesh, Ray, Shape};
    use glam::Vec3;
    use std::sync::Arc;

    /// Distance of `p` from the line through `p0` along the unit `n`, and its height along it.
    fn cylindrical(p: DVec3, p0: DVec3, n: DVec3) -> (f64, f64) {
        let h = (p - p0).dot(n);
        ((p - p0 - h * n).length(), h)
    }

    #[test]
    fn the_tolerance_holds_at_the_segment_count() {
        // r (1 − cos(π/N)) by hand for N = 256: π/256 = 0.0122718, cos = 0.99992470.
        assert!((relative_error(SEGMENTS) - 7.5298e-5).abs() < 1e-8, "{}", relative_error(SEGMENTS));
        assert!(relative_error(SEGMENTS) < 1e-4);
    }

    #[test]
    fn the_basis_is_duff_et_al_s() {
        // Worked by hand from the listing: n = +z gives (x, y); n = −z gives (x, −y); n = +x gives
        // (0, 0, −1), (0, 1, 0).
        for (n, s, t) in
            [(DVec3::Z, DVec3::X, DVec3::Y), (DVec3::NEG_Z, DVec3::X, DVec3::NEG_Y), (DVec3::X, DVec3::NEG_Z, DVec3::Y)]
        {
            let (bs, bt) = basis(n);
            assert!((bs - s).length() < 1e-12 && (bt - t).length() < 1e-12, "{n}: {bs} {bt}");
        }
        // Orthonormal and right-handed for directions all round.
        for k in 0..50 {
            let n =
                DVec3::new((k as f64 * 0.7).sin(), (k as f64 * 1.3).cos(), (k as f64 * 0.37).sin() - 0.2).normalize();
            let (s, t) = basis(n);
            assert!((s.length() - 1.0).abs() < 1e-12 && (t.length() - 1.0).abs() < 1e-12);
            assert!(s.dot(t).abs() < 1e-12 && (s.cross(t) - n).length() < 1e-12, "{n}");
        }
    }

    #[test]
    fn vertices_lie_on_the_cylinder_with_outward_normals() {
        let (p0, p1, r) = (DVec3::new(1.0, -2.0, 0.5), DVec3::new(-0.5, 1.0, 2.0), 0.7);
        let n = (p1 - p0).normalize();
        let length = (p1 - p0).length();
        for flip in [false, true] {
            let data = tessellate(p0, p1, r, flip, SEGMENTS);
            data.validate().unwrap();
            assert_eq!(data.indices.len(), 2 * SEGMENTS as usize);
            for ((p, normal), uv) in data.positions.iter().zip(&data.normals).zip(&data.uvs) {
                let (d, h) = cylindrical(p.as_dvec3(), p0, n);
                assert!((d - r).abs() < 1e-6 * r, "distance {d} from the axis");
                assert!((h - f64::from(uv.y) * length).abs() < 1e-5, "height {h}, v {}", uv.y);
                // The normal is the unit vector from the axis to the vertex (inward when flipped).
                let radial = (p.as_dvec3() - p0 - h * n) / d;
                let expected = if flip { -radial } else { radial };
                assert!((normal.as_dvec3() - expected).length() < 1e-6, "{normal} against {expected}");
            }
            // Each triangle turns counter-clockwise seen from the side its vertex normals face.
            for tri in &data.indices {
                let [a, b, c] = tri.map(|k| data.positions[k as usize]);
                let ng = (b - a).cross(c - a);
                assert!(ng.dot(data.normals[tri[0] as usize]) > 0.0, "a triangle faces away from its normals");
            }
            // Every facet's midpoint is within the tessellation error inside the tube.
            for tri in &data.indices {
                let m = tri.iter().map(|&k| data.positions[k as usize].as_dvec3()).sum::<DVec3>() / 3.0;
                let (d, _) = cylindrical(m, p0, n);
                assert!(d <= r * (1.0 + 1e-6) && d >= r * (1.0 - relative_error(SEGMENTS) - 1e-6), "{d}");
            }
        }
    }

    #[test]
    fn texture_coordinates_follow_mitsuba() {
        // Axis +z: the frame is (x, y, z), so φ = atan2(y, x) and u = φ/2π; the seam is at +x.
        let data = tessellate(DVec3::ZERO, DVec3::new(0.0, 0.0, 2.0), 1.0, false, 8);
        for (p, uv) in data.positions.iter().zip(&data.uvs) {
            let mut phi = f64::from(p.y).atan2(f64::from(p.x));
            if phi < 0.0 {
                phi += std::f64::consts::TAU;
            }
            let u = phi / std::f64::consts::TAU;
            // The seam's last column is u = 1, at φ = 0.
            let u_ok = (u - f64::from(uv.x)).abs() < 1e-6 || (uv.x == 1.0 && u < 1e-6);
            assert!(u_ok, "u {} at φ = {phi}", uv.x);
            assert!((f64::from(p.z) / 2.0 - f64::from(uv.y)).abs() < 1e-6);
        }
    }

    #[test]
    fn a_hit_matches_mitsuba_s_own() {
        // Mitsuba 3.9.1 (scalar_rgb), `cylinder` with p0 = (1, −2, 0.5), p1 = (−0.5, 1, 2), radius 0.7,
        // a ray from (5, 5, 5) towards (0.25, −0.5, 1.25): si.p, si.uv, si.n as it printed them. Its
        // Frame3f of the axis (0.3, −0.5, 0.8)/|…| has s = (0.949209, 0.084652, −0.303046).
        let (p0, p1) = (DVec3::new(1.0, -2.0, 0.5), DVec3::new(-0.5, 1.0, 2.0));
        let (s, _) = basis(DVec3::new(0.3, -0.5, 0.8).normalize());
        assert!((s - DVec3::new(0.949209, 0.084652, -0.303046)).length() < 1e-6, "{s}");
        let shape = Shape::Mesh(Arc::new(Mesh::new(tessellate(p0, p1, 0.7, false, SEGMENTS)).unwrap()));
        let origin = Vec3::new(5.0, 5.0, 5.0);
        let ray = Ray::new(origin, Vec3::new(0.25, -0.5, 1.25) - origin);
        let hit = shape.intersect(&ray, f32::INFINITY).expect("Mitsuba's ray hits");
        let sp = shape.surface(&ray, &hit, true);
        let (point, uv, normal) =
            (Vec3::new(0.719249, 0.0433415, 1.62046), [0.0216011, 0.609766], Vec3::new(0.905569, 0.305777, 0.294016));
        // The polygon lies within 7.5 · 10⁻⁵ r of the circle; along this ray, a little more.
        assert!((sp.point - point).length() < 2e-4, "{} against {point}", sp.point);
        assert!((sp.uv.x - uv[0]).abs() < 1e-4 && (sp.uv.y - uv[1]).abs() < 1e-4, "{} against {uv:?}", sp.uv);
        assert!((sp.shading_normal - normal).length() < 1e-4, "{} against {normal}", sp.shading_normal);
    }

    #[test]
    fn rays_hit_the_tube_where_the_circle_is_and_shade_with_the_true_normal() {
        // Unit tube along z from 0 to 1. A ray across it at height 0.5, offset b from the axis,
        // enters at x = −√(1 − b²) (the analytic hit, within the tessellation error).
        let mesh = Arc::new(Mesh::new(tessellate(DVec3::ZERO, DVec3::Z, 1.0, false, SEGMENTS)).unwrap());
        let shape = Shape::Mesh(mesh);
        for b in [0.0, 0.3, 0.77, 0.95] {
            let ray = Ray::new(Vec3::new(-3.0, b, 0.5), Vec3::X);
            let hit = shape.intersect(&ray, f32::INFINITY).expect("the ray crosses the tube");
            let expected = 3.0 - (1.0 - f64::from(b) * f64::from(b)).sqrt();
            let tol = relative_error(SEGMENTS) / (1.0 - f64::from(b) * f64::from(b)).sqrt() + 1e-5;
            assert!((f64::from(hit.t) - expected).abs() < tol, "t {} against {expected}", hit.t);
            let sp = shape.surface(&ray, &hit, true);
            // The shading normal is the radial direction through the hit, (x, y, 0)/|(x, y)|.
            let radial = Vec3::new(sp.point.x, sp.point.y, 0.0).normalize();
            assert!((sp.shading_normal - radial).length() < 1e-4, "{} against {radial}", sp.shading_normal);
        }
        // Beyond the ends and beside the tube, nothing.
        assert!(shape.intersect(&Ray::new(Vec3::new(-3.0, 0.0, 1.01), Vec3::X), f32::INFINITY).is_none());
        assert!(shape.intersect(&Ray::new(Vec3::new(-3.0, 1.01, 0.5), Vec3::X), f32::INFINITY).is_none());
        // Along the axis through the open ends, nothing either (no caps).
        assert!(shape.intersect(&Ray::new(Vec3::new(0.2, 0.1, -2.0), Vec3::Z), f32::INFINITY).is_none());
    }
}
