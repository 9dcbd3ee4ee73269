//! Shading normals of a mesh other than its file's: faceted, computed, or turned around.

use super::MeshData;
use glam::Vec3;

/// Drops the vertex normals: the triangles' geometric normals shade them (faceted).
pub fn flatten(data: &mut MeshData) {
    data.normals.clear();
}

/// Gives a mesh without vertex normals angle-weighted ones: each triangle adds its unit normal to its
/// corners' vertices, weighted by the corner's interior angle (Thürmer & Wüthrich 1998, "Computing Vertex
/// Normals from Polygonal Facets", JGT 3(1); what Mitsuba 3 computes for meshes without normals). A
/// vertex of degenerate triangles only gets `+x`, as in Mitsuba. A mesh with normals is left alone.
pub fn smooth(data: &mut MeshData) {
    if !data.normals.is_empty() {
        return;
    }
    let mut sum = vec![Vec3::ZERO; data.positions.len()];
    for t in &data.indices {
        let p = t.map(|i| data.positions[i as usize]);
        let n = (p[1] - p[0]).cross(p[2] - p[0]);
        if n.length_squared() == 0.0 || !n.is_finite() {
            continue;
        }
        let n = n.normalize();
        for k in 0..3 {
            let a = (p[(k + 1) % 3] - p[k]).normalize_or_zero();
            let b = (p[(k + 2) % 3] - p[k]).normalize_or_zero();
            sum[t[k] as usize] += n * a.angle_between(b);
        }
    }
    data.normals = sum.into_iter().map(|n| if n.length_squared() > 0.0 { n.normalize() } else { Vec3::X }).collect();
}

/// Turns every triangle around (reverses its winding) and every vertex normal.
pub fn flip(data: &mut MeshData) {
    for t in &mut data.indices {
        t.swap(0, 2);
    }
    for n in &mut data.normals {
        *n = -*n;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    /// A unit cube's corner shared by three faces at right angles: the angle-weighted normal is the
    /// diagonal (1, 1, 1)/√3, whatever the triangulation of the faces (an area weighting would not be).
    #[test]
    fn a_cube_corner_gets_the_diagonal() {
        let mut data = crate::geometry::mesh::generate::cube();
        // Share positions: merge equal positions so that faces meet at vertices.
        let mut unique: Vec<Vec3> = Vec::new();
        let remap: Vec<u32> = data
            .positions
            .iter()
            .map(|p| match unique.iter().position(|q| (*q - *p).length() < 1e-6) {
                Some(i) => i as u32,
                None => {
                    unique.push(*p);
                    unique.len() as u32 - 1
                }
            })
            .collect();
        data.indices = data.indices.iter().map(|t| t.map(|i| remap[i as usize])).collect();
        data.positions = unique;
        data.normals.clear();
        data.uvs.clear();
        smooth(&mut data);
        for (p, n) in data.positions.iter().zip(&data.normals) {
            let expected = (*p - data.positions.iter().copied().sum::<Vec3>() / 8.0).normalize();
            assert!((*n - expected).length() < 1e-5, "{p}: {n} against {expected}");
        }
    }

    #[test]
    fn flipping_reverses_winding_and_normals_and_flat_drops_them() {
        let mut data = MeshData {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
            normals: vec![Vec3::Z; 3],
            uvs: vec![Vec2::ZERO; 3],
            indices: vec![[0, 1, 2]],
        };
        flip(&mut data);
        assert_eq!(data.indices, vec![[2, 1, 0]]);
        assert_eq!(data.normals[1], -Vec3::Z);
        flatten(&mut data);
        assert!(data.normals.is_empty());
        // Already with normals: smooth keeps the file's.
        data.normals = vec![Vec3::Y; 3];
        smooth(&mut data);
        assert_eq!(data.normals, vec![Vec3::Y; 3]);
    }
}
