//! `reflet-bvh-bench`: the Rust side of `bench/peers/bvh.py`.
//!
//! * `prepare MESH OUT_DIR [RAYS]` writes `mesh.bin` (the triangles), `primary.bin` (camera rays over a
//!   square image framing the mesh) and `random.bin` (origins uniform in the mesh's box grown by 10 %,
//!   directions uniform on the sphere). `MESH` is an `.obj`/`.ply`/`.gltf` file or `bumpy:N`, a
//!   displaced cube-sphere of 12 N² triangles.
//! * `run DIR [REPEATS] [reflet|obvhs|both]` builds reflet's BVH or obvhs' CWBVH (or both, one after the
//!   other) over `mesh.bin`, traces both ray files on one thread, checks they agree, writes reflet's hits (`reflet-primary.bin`,
//!   `reflet-random.bin`) for the Python side to compare with Embree's, and prints one JSON object.
//!
//! Formats (little-endian): `mesh.bin` = u32 vertex count, u32 triangle count, f32 xyz per vertex, u32
//! ×3 per triangle; rays = u64 count, then f32 ox oy oz dx dy dz; hits = per ray f32 t (∞ for a miss)
//! and u32 triangle (u32::MAX for a miss).

use glam::Vec3;
use reflet::geometry::triangle::WatertightRay;
use reflet::geometry::{Mesh, MeshData, Ray};
use reflet::simd::{F32s, LANES, Vec3s};
use std::path::Path;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let result = match args.get(1).map(String::as_str) {
        Some("prepare") if args.len() >= 4 => prepare(
            &args[2],
            Path::new(&args[3]),
            args.get(4).map_or(1_000_000, |n| n.parse().expect("RAYS is a number")),
        ),
        Some("trace") if args.len() >= 4 => trace(Path::new(&args[2]), &args[3]),
        Some("run") if args.len() >= 3 => run(
            Path::new(&args[2]),
            args.get(3).map_or(3, |n| n.parse().expect("a repeat count")),
            args.get(4).map_or("both", String::as_str),
        ),
        _ => Err("usage: reflet-bvh-bench prepare MESH OUT_DIR [RAYS] | run DIR [REPEATS] [reflet|obvhs|both]".into()),
    };
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
}

type Result<T> = std::result::Result<T, String>;

fn prepare(mesh: &str, out: &Path, rays: usize) -> Result<()> {
    std::fs::create_dir_all(out).map_err(|e| e.to_string())?;
    let data = if let Some(n) = mesh.strip_prefix("bumpy:") {
        bumpy_sphere(n.parse().map_err(|_| "bumpy:N takes a number")?)
    } else {
        let imported = reflet::scene::import::import(Path::new(mesh)).map_err(|e| e.to_string())?;
        // Every mesh of the file, placed, as one triangle list.
        let mut data = MeshData::default();
        for m in &imported.meshes {
            let base = data.positions.len() as u32;
            let mut seen = std::collections::HashMap::new();
            for i in 0..m.mesh.triangle_count() {
                let tri = m.mesh.triangle(i);
                let mut idx = [0u32; 3];
                for (k, p) in tri.iter().enumerate() {
                    let p = m.transform.transform_point3(*p);
                    let key = p.to_array().map(f32::to_bits);
                    idx[k] = *seen.entry(key).or_insert_with(|| {
                        data.positions.push(p);
                        data.positions.len() as u32 - 1
                    });
                }
                let _ = base;
                data.indices.push(idx);
            }
        }
        data
    };
    let mut b = Vec::new();
    b.extend((data.positions.len() as u32).to_le_bytes());
    b.extend((data.indices.len() as u32).to_le_bytes());
    data.positions.iter().for_each(|p| p.to_array().iter().for_each(|x| b.extend(x.to_le_bytes())));
    data.indices.iter().flatten().for_each(|i| b.extend(i.to_le_bytes()));
    std::fs::write(out.join("mesh.bin"), b).map_err(|e| e.to_string())?;

    let (lo, hi) =
        data.positions.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
    let center = 0.5 * (lo + hi);
    let radius = 0.5 * (hi - lo).length();
    // Primary rays: a pinhole camera on a diagonal, 40° field of view, framing the bounding sphere.
    let side = (rays as f64).sqrt().ceil() as usize;
    let fov = 40f32.to_radians();
    let eye = center + Vec3::new(0.35, 0.45, 1.0).normalize() * (radius / (0.5 * fov).sin());
    let forward = (center - eye).normalize();
    let right = forward.cross(Vec3::Y).normalize();
    let up = right.cross(forward);
    let h = (0.5 * fov).tan();
    let mut primary = Vec::with_capacity(rays);
    'outer: for y in 0..side {
        for x in 0..side {
            if primary.len() == rays {
                break 'outer;
            }
            let u = (2.0 * (x as f32 + 0.5) / side as f32 - 1.0) * h;
            let v = (1.0 - 2.0 * (y as f32 + 0.5) / side as f32) * h;
            primary.push(Ray::new(eye, forward + u * right + v * up));
        }
    }
    write_rays(&out.join("primary.bin"), &primary)?;
    let mut rng = 0x1234_5678_9abc_def0u64;
    let mut next = move || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 40) as f32 / (1u64 << 24) as f32
    };
    let grown = 0.1 * (hi - lo);
    let random: Vec<Ray> = (0..rays)
        .map(|_| {
            let o = lo - grown + Vec3::new(next(), next(), next()) * (hi - lo + 2.0 * grown);
            let z = 1.0 - 2.0 * next();
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = 2.0 * std::f32::consts::PI * next();
            Ray::new(o, Vec3::new(r * phi.cos(), r * phi.sin(), z))
        })
        .collect();
    write_rays(&out.join("random.bin"), &random)?;
    println!("{{\"vertices\": {}, \"triangles\": {}, \"rays\": {rays}}}", data.positions.len(), data.indices.len());
    Ok(())
}

/// A cube-sphere of 6 n² quads (12 n² triangles), displaced by a product of sines.
fn bumpy_sphere(n: u32) -> MeshData {
    let mut data = MeshData::default();
    let faces = [
        (Vec3::X, Vec3::Y, Vec3::Z),
        (-Vec3::X, Vec3::Z, Vec3::Y),
        (Vec3::Y, Vec3::Z, Vec3::X),
        (-Vec3::Y, Vec3::X, Vec3::Z),
        (Vec3::Z, Vec3::X, Vec3::Y),
        (-Vec3::Z, Vec3::Y, Vec3::X),
    ];
    let side = n + 1;
    for (normal, a, b) in faces {
        let base = data.positions.len() as u32;
        for j in 0..side {
            for i in 0..side {
                let (s, t) = (2.0 * i as f32 / n as f32 - 1.0, 2.0 * j as f32 / n as f32 - 1.0);
                let d = (normal + s * a + t * b).normalize();
                let r = 1.0 + 0.05 * (17.0 * d.x).sin() * (13.0 * d.y).sin() * (11.0 * d.z).sin();
                data.positions.push(r * d);
            }
        }
        for j in 0..n {
            for i in 0..n {
                let k = base + j * side + i;
                data.indices.push([k, k + 1, k + side + 1]);
                data.indices.push([k, k + side + 1, k + side]);
            }
        }
    }
    data
}

fn write_rays(path: &Path, rays: &[Ray]) -> Result<()> {
    let mut b = Vec::with_capacity(8 + rays.len() * 24);
    b.extend((rays.len() as u64).to_le_bytes());
    for r in rays {
        for x in r.origin.to_array().into_iter().chain(r.dir.to_array()) {
            b.extend(x.to_le_bytes());
        }
    }
    std::fs::write(path, b).map_err(|e| format!("{}: {e}", path.display()))
}

fn f32s(b: &[u8]) -> impl Iterator<Item = f32> + '_ {
    b.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
}

fn read_rays(path: &Path) -> Result<Vec<Ray>> {
    let b = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let v: Vec<f32> = f32s(&b[8..]).collect();
    Ok(v.chunks_exact(6)
        .map(|c| Ray { origin: Vec3::new(c[0], c[1], c[2]), dir: Vec3::new(c[3], c[4], c[5]) })
        .collect())
}

fn read_mesh(path: &Path) -> Result<MeshData> {
    let b = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let nv = u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize;
    let nt = u32::from_le_bytes([b[4], b[5], b[6], b[7]]) as usize;
    let p: Vec<f32> = f32s(&b[8..8 + nv * 12]).collect();
    let i: Vec<u32> = b[8 + nv * 12..8 + nv * 12 + nt * 12]
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    Ok(MeshData {
        positions: p.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect(),
        indices: i.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
        ..Default::default()
    })
}

/// CPU time of the calling thread in seconds, so that timings on a machine shared with other work count
/// only this thread's running time.
fn thread_seconds() -> f64 {
    // clock_gettime(CLOCK_THREAD_CPUTIME_ID), to the nanosecond; /proc/thread-self/schedstat, read
    // before, only moves at scheduler ticks (4 ms here, 5–8 % of a run).
    cpu_time::ThreadTime::now().as_duration().as_secs_f64()
}

/// Seconds of the fastest of `repeats` runs of `f`, and its last result. With `cpu`, the calling
/// thread's CPU time (for single-threaded work); otherwise wall-clock time (for parallel builds).
fn best_of<T>(repeats: usize, cpu: bool, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..repeats.max(1) {
        let (start, wall) = (thread_seconds(), Instant::now());
        let r = f();
        let elapsed = if cpu { thread_seconds() - start } else { wall.elapsed().as_secs_f64() };
        best = best.min(elapsed);
        out = Some(r);
    }
    (best, out.unwrap())
}

/// Traces one ray file with reflet only (for profilers).
fn trace(dir: &Path, set: &str) -> Result<()> {
    let mesh = Mesh::new(read_mesh(&dir.join("mesh.bin"))?).map_err(|e| e.message)?;
    let st = mesh.bvh_stats();
    let slots = st.nodes + st.leaves - 1;
    println!("{} nodes, {} leaves, {:.2} children per node", st.nodes, st.leaves, slots as f64 / st.nodes as f64);
    let mut rays = read_rays(&dir.join(format!("{set}.bin")))?;
    if std::env::var_os("SORT_OCTANT").is_some() {
        rays.sort_by_key(|r| (r.dir.x < 0.0) as u8 | ((r.dir.y < 0.0) as u8) << 1 | ((r.dir.z < 0.0) as u8) << 2);
    }
    if std::env::var_os("AWAY").is_some() {
        // Every ray leaves from far away, pointing away: only the per-ray setup and the root test.
        for r in rays.iter_mut() {
            r.origin = Vec3::splat(100.0) + r.dir.abs();
            r.dir = r.dir.abs().normalize();
        }
    }
    let (s, hits) = best_of(3, true, || rays.iter().filter(|r| mesh.intersect(r, f32::INFINITY).is_some()).count());
    println!("{set}: {hits} hits, {:.3} Mrays/s", rays.len() as f64 / s / 1e6);
    Ok(())
}

/// `run DIR REPEATS WHICH`: `reflet` or `obvhs` (each in its own process, as Embree is in Python's:
/// a library built and traced after the other in one process ran up to 25 % slower, from the memory
/// the first left behind), or `both` in one process.
fn run(dir: &Path, repeats: usize, which: &str) -> Result<()> {
    let data = read_mesh(&dir.join("mesh.bin"))?;
    let mut report = vec![
        format!("\"triangles\": {}", data.indices.len()),
        format!("\"build_threads\": {}", rayon::current_num_threads()),
    ];
    match which {
        "reflet" => run_reflet(dir, &data, repeats, &mut report)?,
        "obvhs" => run_obvhs(dir, &data, repeats, &mut report)?,
        "both" => {
            run_reflet(dir, &data, repeats, &mut report)?;
            run_obvhs(dir, &data, repeats, &mut report)?;
        }
        _ => return Err(format!("run takes reflet, obvhs or both, not {which}")),
    }
    println!("{{{}}}", report.join(", "));
    Ok(())
}

/// Builds reflet's BVH, traces both ray sets (closest hit and any hit, which must agree) and writes the
/// hits to `reflet-SET.bin`.
fn run_reflet(dir: &Path, data: &MeshData, repeats: usize, report: &mut Vec<String>) -> Result<()> {
    let (reflet_build, mesh) = best_of(repeats, false, || Mesh::new(data.clone()).expect("valid mesh"));
    let stats = mesh.bvh_stats();
    report.push(format!("\"reflet_build_s\": {reflet_build:.6}"));
    report.push(format!("\"reflet_nodes\": {}", stats.nodes));
    report.push(format!("\"reflet_leaves\": {}", stats.leaves));
    report.push(format!("\"reflet_bytes\": {}", stats.bytes));
    for set in ["primary", "random"] {
        let rays = read_rays(&dir.join(format!("{set}.bin")))?;
        // Hits name triangles in the mesh's leaf order, which is what the renderer shades with; the
        // input's numbering, for the comparison with Embree, is looked up after the timing.
        let (t_reflet, hits) = best_of(repeats, true, || {
            rays.iter()
                .map(|r| mesh.intersect(r, f32::INFINITY).map_or((f32::INFINITY, u32::MAX), |h| (h.t, h.prim)))
                .collect::<Vec<_>>()
        });
        let hits: Vec<(f32, u32)> = hits
            .into_iter()
            .map(|(t, p)| (t, if p == u32::MAX { p } else { mesh.source_triangle(p as usize) }))
            .collect();
        // Packets of 16 consecutive rays (neighbouring pixels for the primary set), as the renderer
        // traces them: a packet traversal where they are coherent, one ray at a time where not.
        let (t_packet, packet_hits) = best_of(repeats, true, || {
            let mut out = Vec::with_capacity(rays.len());
            for chunk in rays.chunks(LANES) {
                let (mut origin, mut dir) = (Vec3s::default(), Vec3s::default());
                for (i, r) in chunk.iter().enumerate() {
                    origin.set_lane(i, r.origin);
                    dir.set_lane(i, r.dir);
                }
                let active = (1u32 << chunk.len()) - 1;
                let packet = mesh.intersect_packet(&origin, &dir, F32s::splat(f32::INFINITY), active);
                for (i, r) in chunk.iter().enumerate() {
                    let h = match &packet {
                        Some(p) if p.tied & (1 << i) == 0 => p.get(i),
                        _ => mesh.intersect(r, f32::INFINITY),
                    };
                    out.push(h.map_or((f32::INFINITY, u32::MAX), |h| (h.t, h.prim)));
                }
            }
            out
        });
        let one_ray: Vec<(f32, u32)> = hits.iter().map(|&(t, p)| (t, p)).collect();
        let packet_hits: Vec<(f32, u32)> = packet_hits
            .into_iter()
            .map(|(t, p)| (t, if p == u32::MAX { p } else { mesh.source_triangle(p as usize) }))
            .collect();
        if packet_hits.iter().zip(&one_ray).any(|(a, b)| a.0.to_bits() != b.0.to_bits() || a.1 != b.1) {
            return Err(format!("{set}: the packet traversal's hits differ from the one-ray traversal's"));
        }
        let (t_shadow, occluded) =
            best_of(repeats, true, || rays.iter().filter(|r| mesh.occluded(r, f32::INFINITY)).count());
        let hit_count = hits.iter().filter(|h| h.0.is_finite()).count();
        if occluded != hit_count {
            return Err(format!("{set}: any-hit found {occluded} occluded rays, closest-hit {hit_count} hits"));
        }
        let mut b = Vec::with_capacity(hits.len() * 8);
        for (t, p) in &hits {
            b.extend(t.to_le_bytes());
            b.extend(p.to_le_bytes());
        }
        let out = dir.join(format!("reflet-{set}.bin"));
        std::fs::write(&out, b).map_err(|e| e.to_string())?;
        let n = rays.len() as f64;
        report.push(format!("\"{set}_rays\": {}", rays.len()));
        report.push(format!("\"{set}_hits\": {hit_count}"));
        report.push(format!("\"{set}_reflet_mrays\": {:.3}", n / t_reflet / 1e6));
        report.push(format!("\"{set}_reflet_shadow_mrays\": {:.3}", n / t_shadow / 1e6));
        report.push(format!("\"{set}_reflet_packet_mrays\": {:.3}", n / t_packet / 1e6));
    }
    Ok(())
}

/// Builds obvhs' CWBVH, traces both ray sets with reflet's watertight triangle test, and counts the
/// rays whose distance differs from reflet's (`reflet-SET.bin`, written by [`run_reflet`]).
fn run_obvhs(dir: &Path, data: &MeshData, repeats: usize, report: &mut Vec<String>) -> Result<()> {
    let triangles: Vec<[Vec3; 3]> = data.indices.iter().map(|t| t.map(|i| data.positions[i as usize])).collect();
    use obvhs::BvhBuildParams;
    let otris: Vec<obvhs::triangle::Triangle> = triangles
        .iter()
        .map(|[a, b, c]| obvhs::triangle::Triangle {
            v0: glam34::Vec3A::from_array(a.to_array()),
            v1: glam34::Vec3A::from_array(b.to_array()),
            v2: glam34::Vec3A::from_array(c.to_array()),
        })
        .collect();
    let (obvhs_build, cwbvh) = best_of(repeats, false, || {
        let mut core = std::time::Duration::ZERO;
        obvhs::cwbvh::builder::build_cwbvh_from_tris(&otris, BvhBuildParams::medium_build(), &mut core)
    });
    report.push(format!("\"obvhs_build_s\": {obvhs_build:.6}"));
    for set in ["primary", "random"] {
        let rays = read_rays(&dir.join(format!("{set}.bin")))?;
        let (t_obvhs, ohits) = best_of(repeats, true, || {
            rays.iter()
                .map(|r| {
                    let ray = obvhs::ray::Ray::new_inf(
                        glam34::Vec3A::from_array(r.origin.to_array()),
                        glam34::Vec3A::from_array(r.dir.to_array()),
                    );
                    let w = WatertightRay::new(r);
                    let mut hit = obvhs::ray::RayHit::none();
                    // The same watertight triangle test as reflet's, so only the hierarchies differ.
                    cwbvh.ray_traverse(ray, &mut hit, |ray, id| {
                        let [a, b, c] = triangles[cwbvh.primitive_indices[id] as usize];
                        w.intersect(a, b, c, ray.tmax).map_or(f32::INFINITY, |h| h.t)
                    });
                    if hit.t < f32::INFINITY {
                        (hit.t, cwbvh.primitive_indices[hit.primitive_id as usize])
                    } else {
                        (f32::INFINITY, u32::MAX)
                    }
                })
                .collect::<Vec<_>>()
        });
        let ours = std::fs::read(dir.join(format!("reflet-{set}.bin")))
            .map_err(|e| format!("{e} (run `run DIR N reflet` first)"))?;
        let disagree = ours
            .chunks_exact(8)
            .zip(&ohits)
            .filter(|(a, b)| f32::from_le_bytes([a[0], a[1], a[2], a[3]]).to_bits() != b.0.to_bits())
            .count();
        report.push(format!("\"{set}_obvhs_mrays\": {:.3}", rays.len() as f64 / t_obvhs / 1e6));
        report.push(format!("\"{set}_obvhs_disagreements\": {disagree}"));
    }
    Ok(())
}
