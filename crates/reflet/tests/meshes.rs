//! Meshes and the BVH against brute force, watertightness of closed meshes, transforms, instancing and
//! mesh files in scene files.

use glam::{Vec2, Vec3};
use reflet::geometry::mesh::generate;
use reflet::geometry::triangle::WatertightRay;
use reflet::geometry::{Mesh, MeshData, Ray, Shape};
use reflet::scene::{Overrides, SceneFormat, load_str_in};
use std::sync::Arc;

/// SplitMix64: a small, seeded generator so every run tests the same rays.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn f(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f()
    }
    fn vec(&mut self, lo: f32, hi: f32) -> Vec3 {
        Vec3::new(self.range(lo, hi), self.range(lo, hi), self.range(lo, hi))
    }
    fn dir(&mut self) -> Vec3 {
        let z = 1.0 - 2.0 * self.f();
        let r = (1.0 - z * z).max(0.0).sqrt();
        let phi = 2.0 * std::f32::consts::PI * self.f();
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    }
}

/// A soup of `n` random triangles of random sizes in [-1, 1]³.
fn soup(rng: &mut Rng, n: usize) -> MeshData {
    let mut positions = Vec::new();
    let mut indices = Vec::new();
    for i in 0..n {
        let c = rng.vec(-1.0, 1.0);
        let size = 0.01 + 0.3 * rng.f() * rng.f();
        for _ in 0..3 {
            positions.push(c + size * rng.vec(-1.0, 1.0));
        }
        let k = 3 * i as u32;
        indices.push([k, k + 1, k + 2]);
    }
    MeshData { positions, indices, ..Default::default() }
}

/// The nearest hit by testing every triangle: `(t, triangle)`.
fn brute_force(mesh: &Mesh, ray: &Ray, t_max: f32) -> Option<(f32, usize)> {
    let w = WatertightRay::new(ray);
    let mut best = None;
    let mut t_max = t_max;
    for i in 0..mesh.triangle_count() {
        let [a, b, c] = mesh.triangle(i);
        if let Some(h) = w.intersect(a, b, c, t_max) {
            t_max = h.t;
            best = Some((h.t, i));
        }
    }
    best
}

#[test]
fn bvh_finds_exactly_the_brute_force_hits_on_100_000_rays() {
    let mut rng = Rng(7);
    let mut meshes = Vec::new();
    for n in [1, 2, 7, 100, 1000, 5000] {
        meshes.push(Mesh::new(soup(&mut rng, n)).unwrap());
    }
    meshes.push(Mesh::new(generate::icosphere(3)).unwrap());
    meshes.push(Mesh::new(generate::grid(20)).unwrap());
    let rays_per_mesh = 100_000 / meshes.len() + 1;
    let (mut hits, mut total) = (0, 0);
    for (k, mesh) in meshes.iter().enumerate() {
        for r in 0..rays_per_mesh {
            // Origins around and inside the meshes, random directions, sometimes a finite t_max.
            let origin = rng.vec(-2.0, 2.0);
            let target = rng.vec(-1.0, 1.0);
            let dir = if r % 3 == 0 { rng.dir() } else { (target - origin).normalize() };
            let ray = Ray { origin, dir };
            let t_max = if r % 5 == 0 { rng.range(0.1, 3.0) } else { f32::INFINITY };
            let expected = brute_force(mesh, &ray, t_max);
            let got = mesh.intersect(&ray, t_max);
            match (expected, got) {
                (None, None) => {}
                (Some((t, i)), Some(h)) => {
                    assert_eq!(t.to_bits(), h.t.to_bits(), "mesh {k} ray {r}: distance {t} vs {}", h.t);
                    if h.prim as usize != i {
                        // A tie: the BVH's triangle must be hit at the very same distance.
                        let [a, b, c] = mesh.triangle(h.prim as usize);
                        let again = WatertightRay::new(&ray).intersect(a, b, c, f32::INFINITY).unwrap();
                        assert_eq!(again.t.to_bits(), t.to_bits(), "mesh {k} ray {r}");
                    }
                    hits += 1;
                }
                (e, g) => panic!("mesh {k} ray {r}: brute force {e:?}, BVH {g:?}"),
            }
            assert_eq!(mesh.occluded(&ray, t_max), expected.is_some(), "mesh {k} ray {r}: any-hit disagrees");
            total += 1;
        }
    }
    assert!(total >= 100_000);
    // The test means something only if both hits and misses happened in numbers.
    assert!(hits > total / 5 && hits < total * 9 / 10, "{hits} hits of {total}");
}

#[test]
fn rays_at_shared_edges_and_vertices_of_a_closed_mesh_never_slip_through() {
    // Rays that enter the solid exactly at an edge or a vertex: from directions facing every triangle
    // around that edge or vertex (a ray grazing a silhouette edge touches the solid in one point, and
    // may rightly miss when the aimed point rounds to outside).
    let mut rng = Rng(11);
    let mut rays = 0;
    for data in [generate::icosphere(2), generate::cube()] {
        let mesh = Mesh::new(data.clone()).unwrap();
        let p = |i: u32| data.positions[i as usize];
        let normal = |t: &[u32; 3]| (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0])).normalize();
        let mut targets: Vec<(Vec3, Vec<Vec3>)> = Vec::new();
        for t in &data.indices {
            for e in 0..3 {
                let (ia, ib) = (t[e], t[(e + 1) % 3]);
                let around_a: Vec<Vec3> = data.indices.iter().filter(|u| u.contains(&ia)).map(normal).collect();
                let around_edge: Vec<Vec3> =
                    data.indices.iter().filter(|u| u.contains(&ia) && u.contains(&ib)).map(normal).collect();
                assert_eq!(around_edge.len(), 2, "the mesh is not closed");
                targets.push((p(ia), around_a));
                for s in [0.5, 0.25, 0.1, 1e-3] {
                    targets.push((p(ia) + s * (p(ib) - p(ia)), around_edge.clone()));
                }
            }
        }
        for (i, (target, normals)) in targets.iter().enumerate() {
            for _ in 0..4 {
                let Some(d) = (0..10_000).map(|_| rng.dir()).find(|d| normals.iter().all(|n| d.dot(*n) < -0.05)) else {
                    panic!("no entering direction at target {i}");
                };
                let origin = *target - 5.0 * d;
                let ray = Ray::new(origin, *target - origin);
                assert!(
                    mesh.intersect(&ray, f32::INFINITY).is_some(),
                    "target {i} = {target} from {origin}: slipped through"
                );
                assert!(mesh.occluded(&ray, f32::INFINITY));
                rays += 1;
            }
        }
    }
    assert!(rays > 5000);
}

#[test]
fn rays_from_inside_a_closed_mesh_always_hit() {
    let mut rng = Rng(13);
    for (data, inner) in [(generate::icosphere(3), 0.9f32), (generate::cube(), 0.999)] {
        let mesh = Mesh::new(data).unwrap();
        for i in 0..20_000 {
            let origin = inner * rng.vec(-1.0, 1.0).clamp_length_max(1.0) * if i % 2 == 0 { 1.0 } else { 0.01 };
            let ray = Ray { origin, dir: rng.dir() };
            assert!(mesh.intersect(&ray, f32::INFINITY).is_some(), "ray {i} from {origin} along {} escaped", ray.dir);
        }
        // Axis-aligned directions, the slab test's special case.
        for dir in [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z] {
            assert!(mesh.intersect(&Ray { origin: Vec3::ZERO, dir }, f32::INFINITY).is_some(), "{dir}");
        }
    }
}

/// Builds a scene from TOML text with mesh files under `dir`.
fn scene(toml: &str, dir: &std::path::Path) -> Result<reflet::Scene, reflet::SceneError> {
    load_str_in("test.toml", toml, SceneFormat::Toml, &Overrides::default(), dir).map(|(scene, _)| scene)
}

/// The nearest object along `ray` and its distance, by testing every object in turn (ties to the first).
fn nearest_by_loop(s: &reflet::Scene, ray: &Ray) -> Option<(f32, usize)> {
    let mut best: Option<(f32, usize)> = None;
    for (k, o) in s.objects.iter().enumerate() {
        if let Some(h) = o.intersect(ray, best.map_or(f32::INFINITY, |b| b.0)) {
            best = Some((h.t, k));
        }
    }
    best
}

const HEAD: &str = "[render]\nwidth = 16\nheight = 16\nspp = 1\n[camera]\nposition = [0, 0, -5]\nlook_at = [0, 0, 0]\n[materials.grey]\ntype = \"lambert\"\n";

#[test]
fn thousands_of_spheres_behind_the_top_level_bvh_match_a_linear_loop() {
    let mut rng = Rng(17);
    let mut toml = HEAD.to_owned();
    for _ in 0..3000 {
        let c = rng.vec(-10.0, 10.0);
        toml += &format!(
            "[[objects]]\nshape = {{ type = \"sphere\", center = [{}, {}, {}], radius = {} }}\nmaterial = \"grey\"\n",
            c.x,
            c.y,
            c.z,
            rng.range(0.05, 0.5)
        );
    }
    toml += "[[objects]]\nshape = { type = \"plane\", point = [0, -12, 0], normal = [0, 1, 0] }\nmaterial = \"grey\"\n";
    let s = scene(&toml, std::path::Path::new(".")).unwrap();
    assert!(s.top_level.bvh_stats().leaves > 100);
    for i in 0..5000 {
        let ray = Ray { origin: rng.vec(-12.0, 12.0), dir: rng.dir() };
        let best = nearest_by_loop(&s, &ray);
        let got = s.intersect(&ray, f32::INFINITY);
        assert_eq!(got.map(|h| (h.t, h.object as usize)), best, "ray {i}");
        assert_eq!(s.occluded(&ray, 3.0), best.is_some_and(|b| b.0 < 3.0), "ray {i}");
    }
}

/// A small scene's spheres, quads and disks are tested in blocks, its other bounded objects (a
/// transformed sphere, triangles, a mesh) through the BVH, and its plane alone: together they find exactly
/// the hits and occlusions of a loop over the objects.
#[test]
fn blocks_of_shapes_beside_the_top_level_bvh_match_a_linear_loop() {
    let dir = temp_dir("blocks");
    std::fs::write(dir.join("ico.ply"), reflet::scene::import::ply::write(&generate::icosphere(2), true)).unwrap();
    let mut rng = Rng(23);
    let mut toml = HEAD.to_owned();
    let mut object = |shape: String, transform: &str| {
        toml += &format!("[[objects]]\nshape = {shape}\nmaterial = \"grey\"\n{transform}");
    };
    let v = |rng: &mut Rng, lo: f32, hi: f32| {
        let c = rng.vec(lo, hi);
        format!("[{}, {}, {}]", c.x, c.y, c.z)
    };
    for k in 0..21 {
        let (a, b, c) = (v(&mut rng, -4.0, 4.0), v(&mut rng, -1.5, 1.5), v(&mut rng, -1.5, 1.5));
        let r = rng.range(0.2, 1.0);
        object(
            match k % 3 {
                0 => format!("{{ type = \"sphere\", center = {a}, radius = {r} }}"),
                1 => format!("{{ type = \"quad\", corner = {a}, edge_u = {b}, edge_v = {c} }}"),
                _ => format!("{{ type = \"disk\", center = {a}, normal = {b}, radius = {r} }}"),
            },
            "",
        );
    }
    let (a, b, c) = (v(&mut rng, -4.0, 4.0), v(&mut rng, -4.0, 4.0), v(&mut rng, -4.0, 4.0));
    object(format!("{{ type = \"triangle\", vertices = [{a}, {b}, {c}] }}"), "");
    object(
        "{ type = \"sphere\", center = [0, 0, 0], radius = 1 }".into(),
        "transform = { scale = [2, 1, 1], translate = [1, 2, 0] }\n",
    );
    object("{ type = \"mesh\", file = \"ico.ply\" }".into(), "transform = { translate = [-2, -1, 1] }\n");
    object("{ type = \"plane\", point = [0, -5, 0], normal = [0, 1, 0] }".into(), "");
    let s = scene(&toml, &dir).unwrap();
    assert_eq!(s.top_level.block_count(), 3, "7 spheres, 7 quads and 7 disks, a block each");
    assert!(s.top_level.bvh_stats().leaves >= 3, "the other bounded objects sit in the BVH");
    let mut hits = 0;
    for i in 0..20_000 {
        let ray = Ray { origin: rng.vec(-6.0, 6.0), dir: rng.dir() };
        let best = nearest_by_loop(&s, &ray);
        let got = s.intersect(&ray, f32::INFINITY);
        assert_eq!(got.map(|h| (h.t, h.object as usize)), best, "ray {i}");
        assert_eq!(s.occluded(&ray, 2.0), best.is_some_and(|b| b.0 < 2.0), "ray {i}");
        hits += usize::from(best.is_some_and(|b| !matches!(s.objects[b.1].shape, Shape::Plane(_))));
    }
    assert!(hits > 1000, "{hits} rays hit a bounded object");
}

#[test]
fn a_scaled_sphere_is_an_ellipsoid() {
    let toml = format!(
        "{HEAD}[[objects]]\nshape = {{ type = \"sphere\", center = [0, 0, 0], radius = 1 }}\nmaterial = \"grey\"\ntransform = {{ scale = [2, 1, 1], translate = [0, 1, 0] }}\n"
    );
    let s = scene(&toml, std::path::Path::new(".")).unwrap();
    // Along x through the centre (0, 1, 0): the surface is at x = −2, distance 3.
    let h = s.intersect(&Ray::new(Vec3::new(-5.0, 1.0, 0.0), Vec3::X), f32::INFINITY).unwrap();
    assert!((h.t - 3.0).abs() < 1e-5, "{}", h.t);
    assert!((h.normal - -Vec3::X).length() < 1e-5);
    // From above onto (1, 1 + √0.75, 0): the normal ∝ (x/4, y − 1, 0).
    let x = 1.0f32;
    let y = (1.0 - x * x / 4.0).sqrt();
    let h = s.intersect(&Ray::new(Vec3::new(x, 5.0, 0.0), -Vec3::Y), f32::INFINITY).unwrap();
    assert!((h.point - Vec3::new(x, 1.0 + y, 0.0)).length() < 1e-5, "{}", h.point);
    let n = Vec3::new(x / 4.0, y, 0.0).normalize();
    assert!((h.normal - n).length() < 1e-5, "{} vs {n}", h.normal);
    // A rotation and a matrix give the same placement.
    let a = format!(
        "{HEAD}[[objects]]\nshape = {{ type = \"quad\", corner = [0, 0, 0], edge_u = [1, 0, 0], edge_v = [0, 1, 0] }}\nmaterial = \"grey\"\ntransform = {{ rotate = {{ axis = [0, 0, 1], degrees = 90 }}, translate = [0, 0, 2] }}\n"
    );
    let b = format!(
        "{HEAD}[[objects]]\nshape = {{ type = \"quad\", corner = [0, 0, 0], edge_u = [1, 0, 0], edge_v = [0, 1, 0] }}\nmaterial = \"grey\"\ntransform = {{ matrix = [[0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 1, 2], [0, 0, 0, 1]] }}\n"
    );
    let (a, b) = (scene(&a, std::path::Path::new(".")).unwrap(), scene(&b, std::path::Path::new(".")).unwrap());
    for (p, inside) in [(Vec2::new(-0.5, 0.5), true), (Vec2::new(0.5, 0.5), false)] {
        let ray = Ray::new(Vec3::new(p.x, p.y, -1.0), Vec3::Z);
        let (ha, hb) = (a.intersect(&ray, f32::INFINITY), b.intersect(&ray, f32::INFINITY));
        assert_eq!(ha.is_some(), inside);
        assert_eq!(hb.is_some(), inside);
        if let (Some(ha), Some(hb)) = (ha, hb) {
            assert!((ha.t - 3.0).abs() < 1e-6 && (hb.t - 3.0).abs() < 1e-6);
        }
    }
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("reflet-meshes-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn one_mesh_file_under_two_transforms_is_instanced() {
    let dir = temp_dir("instancing");
    std::fs::write(dir.join("ico.ply"), reflet::scene::import::ply::write(&generate::icosphere(2), true)).unwrap();
    let toml = format!(
        "{HEAD}[[objects]]\nshape = {{ type = \"mesh\", file = \"ico.ply\" }}\nmaterial = \"grey\"\ntransform = {{ translate = [-2, 0, 0] }}\n[[objects]]\nshape = {{ type = \"mesh\", file = \"ico.ply\" }}\nmaterial = \"grey\"\ntransform = {{ translate = [2, 0, 0], scale = 0.5 }}\n"
    );
    let s = scene(&toml, &dir).unwrap();
    let (Shape::Mesh(a), Shape::Mesh(b)) = (&s.objects[0].shape, &s.objects[1].shape) else { panic!() };
    assert!(Arc::ptr_eq(a, b), "the mesh was copied");
    assert_eq!(s.geometry_stats.triangles, 320);
    assert_eq!(s.geometry_stats.instanced_triangles, 640);
    let left = s.intersect(&Ray::new(Vec3::new(-2.0, 0.0, -5.0), Vec3::Z), f32::INFINITY).unwrap();
    let right = s.intersect(&Ray::new(Vec3::new(2.0, 0.0, -5.0), Vec3::Z), f32::INFINITY).unwrap();
    assert_eq!((left.object, right.object), (0, 1));
    assert!((left.t - 4.0).abs() < 0.02 && (right.t - 4.5).abs() < 0.01, "{} {}", left.t, right.t);
    // Smooth shading through the transform: the shading normal still points out of the sphere.
    let off = s.intersect(&Ray::new(Vec3::new(2.2, 0.1, -5.0), Vec3::Z), f32::INFINITY).unwrap();
    assert!(off.shading_normal.dot((off.point - Vec3::new(2.0, 0.0, 0.0)).normalize()) > 0.99);
}

#[test]
fn mesh_file_errors_and_warnings_reach_the_scene() {
    let dir = temp_dir("errors");
    let obj = "mtllib gone.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    std::fs::write(dir.join("tri.obj"), obj).unwrap();
    // An absent MTL: the scene builds, with a warning, and the file's mesh takes the default grey.
    let toml = format!("{HEAD}[[objects]]\nshape = {{ type = \"mesh\", file = \"tri.obj\" }}\n");
    let s = scene(&toml, &dir).unwrap();
    // (The scene has no light, which is a warning of its own.)
    let mesh_warnings: Vec<&String> = s.warnings.iter().filter(|w| !w.contains("has no lights")).collect();
    assert_eq!(mesh_warnings.len(), 1, "{:?}", s.warnings);
    assert!(mesh_warnings[0].contains("gone.mtl"));
    // A missing file: the error points at the `file` value in the scene and names the mesh file.
    let toml =
        format!("{HEAD}[[objects]]\nshape = {{ type = \"mesh\", file = \"nowhere.obj\" }}\nmaterial = \"grey\"\n");
    let e = scene(&toml, &dir).unwrap_err();
    assert_eq!(e.location.map(|l| l.0), Some(11), "{e}");
    assert!(e.message.contains("nowhere.obj") && e.message.contains("does not exist"), "{e}");
    // A bad index inside the file: its line is named.
    std::fs::write(dir.join("bad.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n").unwrap();
    let toml = format!("{HEAD}[[objects]]\nshape = {{ type = \"mesh\", file = \"bad.obj\" }}\nmaterial = \"grey\"\n");
    let e = scene(&toml, &dir).unwrap_err();
    assert!(e.message.contains("bad.obj, line 4"), "{e}");
    // A plain shape still needs a material.
    let toml = format!("{HEAD}[[objects]]\nshape = {{ type = \"sphere\", center = [0, 0, 0], radius = 1 }}\n");
    assert!(scene(&toml, &dir).unwrap_err().message.contains("no material"));
    // A singular transform.
    let toml = format!(
        "{HEAD}[[objects]]\nshape = {{ type = \"sphere\", center = [0, 0, 0], radius = 1 }}\nmaterial = \"grey\"\ntransform = {{ scale = [1, 0, 1] }}\n"
    );
    assert!(scene(&toml, &dir).unwrap_err().message.contains("scale"));
}

#[test]
fn a_gltf_scene_brings_its_lights_camera_and_materials() {
    let dir = temp_dir("gltf");
    std::fs::write(dir.join("ico.glb"), reflet::scene::import::gltf::write::glb(&generate::icosphere(1))).unwrap();
    let toml = format!("{HEAD}[[objects]]\nshape = {{ type = \"gltf-scene\", file = \"ico.glb\", camera = true }}\n");
    let s = scene(&toml, &dir).unwrap();
    assert_eq!(s.lights.len(), 1);
    assert!(s.materials.iter().any(|m| m.name == "ico.glb#gold"));
    // The file's camera at (0, 1, 10) looks down −z onto the sphere at (2, 0, 0) of radius 2.
    let h = s.intersect(&Ray::new(Vec3::new(2.0, 0.0, 10.0), -Vec3::Z), f32::INFINITY).unwrap();
    assert!((h.t - 8.0).abs() < 0.1, "{}", h.t);
    let ray = s.camera.generate_ray(Vec2::new(8.0, 8.0));
    assert!((ray.origin - Vec3::new(0.0, 1.0, 10.0)).length() < 1e-5);
}

#[test]
fn the_bunny_scenes_parse_and_build_when_the_shared_data_is_there() {
    let scenes = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let mut found = 0;
    for name in ["bunny", "bunny-oren-nayar", "bunny-plastic", "bunny-cook-torrance"] {
        let path = scenes.join(format!("{name}.toml"));
        let text = std::fs::read_to_string(&path).unwrap();
        // The description parses whether or not the mesh is there.
        reflet::scene::load::parse(name, &text, SceneFormat::Toml).unwrap();
        if !scenes.join("../../shared/data/Bunny.obj").exists() {
            eprintln!("SKIPPED building {}: ../shared/data/Bunny.obj is absent", path.display());
            continue;
        }
        // Outside the scene's folder: refused unless allowed.
        let e = reflet::scene::load_file(&path, &Overrides::default()).unwrap_err();
        assert!(e.to_string().contains("outside the scene's folder"), "{e}");
        let options = reflet::scene::LoadOptions { allow_outside: true, ..Default::default() };
        let (s, _) = reflet::scene::load_file_with(&path, &options).unwrap();
        assert_eq!(s.geometry_stats.triangles, 31_599);
        // The camera's centre ray meets the bunny, not the plane.
        let h = s.intersect(&s.camera.generate_ray(Vec2::new(300.0, 200.0)), f32::INFINITY).unwrap();
        assert!(matches!(s.objects[h.object as usize].shape, Shape::Mesh(_)));
        found += 1;
    }
    eprintln!("built {found} bunny scenes");
}

/// A checkpoint is refused against a changed scene; a mesh file the scene reads is part of the scene.
#[test]
fn the_content_hash_covers_mesh_files() {
    let dir = std::env::temp_dir().join(format!("reflet-hash-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene_text = "[camera]\nposition = [0, 0, -3]\nlook_at = [0, 0, 0]\n[materials.m]\ntype = \"lambert\"\n\
                      [[objects]]\nshape = { type = \"mesh\", file = \"tri.obj\" }\nmaterial = \"m\"\n";
    let hash_with = |obj: &str| {
        std::fs::write(dir.join("tri.obj"), obj).unwrap();
        let opts = reflet::scene::Overrides::default();
        reflet::scene::load::load_str_in("s.toml", scene_text, reflet::scene::SceneFormat::Toml, &opts, &dir)
            .unwrap()
            .0
            .content_hash
    };
    let a = hash_with("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    let b = hash_with("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    let c = hash_with("v 0 0 0\nv 1 0 0\nv 0 2 0\nf 1 2 3\n");
    assert_eq!(a, b);
    assert_ne!(a, c, "an edited mesh file left the scene's hash unchanged");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// On the bunny scenes and the Cornell box with the bunny, whole images' camera packets (4 × 4 pixels)
/// and their shadow packets toward one point give, lane by lane, the one-ray hits bit for bit (the
/// packet traversal of meshes and of the top level, `reflet::trace`).
#[test]
#[allow(clippy::needless_range_loop)] // lanes index several arrays at once
fn the_bunny_scenes_packets_equal_the_one_ray_hits() {
    use reflet::geometry::packet::Rays;
    use reflet::simd::{F32s, LANES, to_bools};
    let scenes = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    if !scenes.join("../../shared/data/Bunny.obj").exists() {
        eprintln!("SKIPPED: ../shared/data/Bunny.obj is absent");
        return;
    }
    for name in ["bunny", "bunny-cook-torrance", "cornell-bunny"] {
        let options = reflet::scene::LoadOptions { allow_outside: true, ..Default::default() };
        let (s, settings) = reflet::scene::load_file_with(&scenes.join(format!("{name}.toml")), &options).unwrap();
        let (w, h) = (settings.width, settings.height);
        let light = s.camera.generate_ray(Vec2::new(w as f32 * 0.3, h as f32 * 0.2)).at(1.0) + Vec3::Y;
        let mut hits = 0;
        for by in (0..h).step_by(4 * 3) {
            for bx in (0..w).step_by(4 * 3) {
                let (mut rays, mut shadow) = (Rays::default(), Rays::default());
                let mut t_max = [f32::INFINITY; LANES];
                let mut length = [0.0f32; LANES];
                for lane in 0..LANES {
                    let p = Vec2::new((bx + lane as u32 % 4) as f32 + 0.5, (by + lane as u32 / 4) as f32 + 0.5);
                    let ray = s.camera.generate_ray(p);
                    rays.set(lane, &ray);
                    let from = s.intersect(&ray, f32::INFINITY).map_or(ray.at(1.0), |h| h.point + h.normal * 1e-3);
                    shadow.set(lane, &Ray::new(from, light - from));
                    length[lane] = (light - from).length() * (1.0 - 1e-4);
                }
                if bx % 5 == 0 {
                    t_max[3] = 0.0; // an unused lane
                }
                let mut packet = [None; LANES];
                s.intersect_packet(&rays, &t_max, &mut packet);
                let blocked = to_bools(s.occluded_packet(&shadow, F32s::new(length)));
                for lane in 0..LANES {
                    let want = (t_max[lane] > 0.0).then(|| s.intersect(&rays.get(lane), t_max[lane])).flatten();
                    let key = |h: &Option<reflet::geometry::Hit>| {
                        h.map(|h| (h.object, h.prim, h.t.to_bits(), h.point.to_array().map(f32::to_bits)))
                    };
                    assert_eq!(key(&packet[lane]), key(&want), "{name}: block ({bx}, {by}) lane {lane}");
                    assert_eq!(
                        blocked[lane],
                        s.occluded(&shadow.get(lane), length[lane]),
                        "{name}: shadow lane {lane}"
                    );
                    hits += usize::from(want.is_some());
                }
            }
        }
        assert!(hits > 100, "{name}: {hits} hits");
    }
}
