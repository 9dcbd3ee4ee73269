//! The auxiliary images (albedo, normal, depth) against closed forms, and their determinism: the same
//! whatever the thread count, the image unchanged by taking them, a resumed render's equal to an
//! uninterrupted one's.

use glam::{Vec2, Vec3};
use reflet::RenderSettings;
use reflet::film::{AovFilm, Film};
use reflet::integrator::aov::Aov;
use reflet::render::render_with_aovs;
use reflet::scene::{Overrides, SceneFormat, load_str};
use std::ops::ControlFlow;
use std::sync::atomic::AtomicBool;

fn scene(text: &str) -> (reflet::Scene, RenderSettings) {
    load_str("aov.toml", text, SceneFormat::Toml, &Overrides::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// Renders `scene` with every AOV.
fn render((scene, settings): &(reflet::Scene, RenderSettings)) -> (Film, AovFilm) {
    let (w, h) = (settings.width, settings.height);
    let mut film = Film::new(w, h);
    let mut aovs = AovFilm::new(w, h, &Aov::ALL);
    render_with_aovs(scene, settings, &mut film, Some(&mut aovs), &|_| {}, &AtomicBool::new(false), &mut |_, _| {
        ControlFlow::Continue(())
    });
    (film, aovs)
}

/// A Lambert sphere of reflectance 0.3 and radius 1 at the origin, seen from z = −4, on a black
/// background, lit by a point light.
const SPHERE: &str = r#"
[render]
width = 32
height = 24
spp = 256
integrator = "path"
[camera]
position = [0, 0, -4]
look_at = [0, 0, 0]
fov_y = 40
[materials.m]
type = "lambert"
reflectance = [0.3, 0.3, 0.3]
[[objects]]
shape = { type = "sphere", center = [0, 0, 0], radius = 1 }
material = "m"
[[lights]]
type = "point"
position = [0, 0, -3]
intensity = 5
"#;

/// Where the camera ray through the centre of pixel (x, y) meets the sphere of SPHERE, if it does, and
/// whether the whole pixel sees the sphere (its four corners do).
fn sphere_hit(scene: &(reflet::Scene, RenderSettings), x: u32, y: u32) -> Option<(Vec3, f32, bool)> {
    let hit = |p: Vec2| {
        let ray = scene.0.camera.generate_ray(p);
        // |o + t d|² = 1.
        let b = ray.origin.dot(ray.dir);
        let disc = b * b - (ray.origin.length_squared() - 1.0);
        (disc >= 0.0).then(|| {
            let t = -b - disc.sqrt();
            (ray.at(t), t)
        })
    };
    let (px, py) = (x as f32, y as f32);
    let inside = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]
        .iter()
        .all(|&(dx, dy)| hit(Vec2::new(px + dx, py + dy)).is_some());
    hit(Vec2::new(px + 0.5, py + 0.5)).map(|(p, t)| (p, t, inside))
}

#[test]
fn albedo_normal_and_depth_of_a_sphere_match_the_closed_forms() {
    let scene = scene(SPHERE);
    let (_, aovs) = render(&scene);
    let (albedo, normal, depth) =
        (aovs.pixels(Aov::Albedo).unwrap(), aovs.pixels(Aov::Normal).unwrap(), aovs.pixels(Aov::Depth).unwrap());
    let (mut inside, mut facing) = (0, 0);
    for y in 0..24 {
        for x in 0..32 {
            let i = (y * 32 + x) as usize;
            match sphere_hit(&scene, x, y) {
                Some((p, t, true)) => {
                    inside += 1;
                    // Every sample hits the sphere: exactly its reflectance.
                    assert!(albedo[i].iter().all(|&c| (c - 0.3).abs() < 1e-6), "({x}, {y}): {:?}", albedo[i]);
                    // The mean normal over the pixel is the normal at its centre to second order (the
                    // position on the unit sphere), where the sphere does not turn away too fast: away
                    // from its silhouette.
                    let n = Vec3::from(normal[i]);
                    assert!(depth[i][0] == depth[i][2] && n.dot(p) > 0.99, "({x}, {y}): {n} vs {p}");
                    if p.dot((Vec3::new(0.0, 0.0, -4.0) - p).normalize()) > 0.7 {
                        assert!((n - p).length() < 2e-3, "({x}, {y}): {n} vs {p}");
                        assert!((depth[i][0] - t).abs() < 1e-3 * t, "({x}, {y}): {:?} vs {t}", depth[i]);
                        facing += 1;
                    }
                }
                // Partly covered pixels blend with the miss value 0.
                Some((_, _, false)) => {
                    assert!(albedo[i][0] > 0.0 && albedo[i][0] <= 0.3 + 1e-6, "({x}, {y}) {:?}", albedo[i]);
                }
                None if sphere_hit_any_corner(&scene, x, y) => {}
                None => {
                    assert_eq!((albedo[i], normal[i], depth[i]), ([0.0; 3], [0.0; 3], [0.0; 3]), "({x}, {y})");
                }
            }
        }
    }
    assert!(inside > 100 && facing > 60, "only {inside} pixels inside the sphere, {facing} facing the camera");
}

/// Whether any corner of pixel (x, y) sees the sphere.
fn sphere_hit_any_corner(scene: &(reflet::Scene, RenderSettings), x: u32, y: u32) -> bool {
    [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)].iter().any(|&(dx, dy)| {
        let ray = scene.0.camera.generate_ray(Vec2::new(x as f32 + dx, y as f32 + dy));
        let b = ray.origin.dot(ray.dir);
        b * b - (ray.origin.length_squared() - 1.0) >= 0.0
    })
}

/// A wall facing the camera 5 units away fills the image: its depth is 5 / cos of the angle off the
/// axis at each pixel centre, its normal the wall's; seen in a mirror, the albedo is the wall's times
/// the mirror's reflectance, the normal and depth the mirror's.
#[test]
fn depth_of_a_plane_and_albedo_through_a_mirror() {
    let wall = r#"
[render]
width = 40
height = 20
spp = 64
[camera]
position = [0, 0, 0]
look_at = [0, 0, 1]
fov_y = 50
[materials.wall]
type = "lambert"
reflectance = [0.5, 0.25, 0.1]
[materials.mirror]
type = "mirror"
reflectance = [0.9, 0.8, 0.7]
[[objects]]
shape = { type = "quad", corner = [-20, -20, 5], edge_u = [40, 0, 0], edge_v = [0, 40, 0] }
material = "wall"
"#;
    let s = scene(wall);
    let (_, aovs) = render(&s);
    let (depth, normal, albedo) =
        (aovs.pixels(Aov::Depth).unwrap(), aovs.pixels(Aov::Normal).unwrap(), aovs.pixels(Aov::Albedo).unwrap());
    for y in 0..20 {
        for x in 0..40 {
            let i = (y * 40 + x) as usize;
            let ray = s.0.camera.generate_ray(Vec2::new(x as f32 + 0.5, y as f32 + 0.5));
            let expected = 5.0 / ray.dir.z;
            assert!((depth[i][0] - expected).abs() < 1e-3 * expected, "({x}, {y}): {} vs {expected}", depth[i][0]);
            assert!((Vec3::from(normal[i]) + Vec3::Z).length() < 1e-6, "{:?}", normal[i]);
            assert!((Vec3::from(albedo[i]) - Vec3::new(0.5, 0.25, 0.1)).length() < 1e-6);
        }
    }
    // A mirror at z = 2 facing the camera, with the wall moved behind the camera: the camera sees the
    // wall in the mirror.
    let mirrored = wall.replace("corner = [-20, -20, 5]", "corner = [-20, -20, -5]")
        + "[[objects]]\nshape = { type = \"quad\", corner = [-20, -20, 2], edge_u = [0, 40, 0], edge_v = [40, 0, 0] }\nmaterial = \"mirror\"\n";
    let s = scene(&mirrored);
    let (_, aovs) = render(&s);
    let (depth, albedo) = (aovs.pixels(Aov::Depth).unwrap(), aovs.pixels(Aov::Albedo).unwrap());
    let ray = s.0.camera.generate_ray(Vec2::new(20.5, 10.5));
    assert!((depth[10 * 40 + 20][0] - 2.0 / ray.dir.z).abs() < 1e-3);
    for a in &albedo {
        assert!((Vec3::from(*a) - Vec3::new(0.45, 0.2, 0.07)).length() < 1e-5, "{a:?}");
    }
}

/// Taking AOVs changes nothing in the image; the AOVs are the same bit for bit on 1 and 3 threads; and
/// a render stopped after one pass, then continued with fresh AOVs (as after --resume, the checkpoint
/// holding the image only), ends with the AOVs of an uninterrupted render, bit for bit. Glass makes the
/// albedo random, which is what makes this worth testing.
#[test]
fn aovs_are_deterministic_leave_the_image_alone_and_survive_resume() {
    let text = SPHERE.replace("type = \"lambert\"\nreflectance = [0.3, 0.3, 0.3]", "type = \"glass\"\nior = 1.5")
        + "[materials.floor]\ntype = \"lambert\"\nreflectance = [0.2, 0.6, 0.4]\n\
           [[objects]]\nshape = { type = \"plane\", point = [0, -1, 0], normal = [0, 1, 0] }\nmaterial = \"floor\"\n\
           [[objects]]\nshape = { type = \"quad\", corner = [-5, -1, 3], edge_u = [10, 0, 0], edge_v = [0, 10, 0] }\nmaterial = \"floor\"\n";
    let s = scene(&text.replace("spp = 256", "spp = 32"));
    let on =
        |threads: usize| rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| render(&s));
    let (film1, aovs1) = on(1);
    let (film3, aovs3) = on(3);
    assert_eq!(aovs1, aovs3);
    assert_eq!(film1, film3);
    let mut plain = Film::new(32, 24);
    reflet::render::render(&s.0, &s.1, &mut plain, &|_| {}, &AtomicBool::new(false));
    assert_eq!(plain, film1, "taking AOVs changed the image");
    // Through the glass, some samples see the floor's colour, some the quad's: not all the same.
    let albedo = aovs1.pixels(Aov::Albedo).unwrap();
    assert!(albedo.iter().any(|a| a[1] > 0.0 && a[1] < 0.6 - 1e-3));

    let mut film = Film::new(32, 24);
    let report = reflet::render::render_with(&s.0, &s.1, &mut film, &|_| {}, &AtomicBool::new(false), &mut |_, _| {
        ControlFlow::Break(())
    });
    assert!(report.stopped && film.samples_per_pixel() < 32);
    let mut fresh = AovFilm::new(32, 24, &Aov::ALL);
    render_with_aovs(&s.0, &s.1, &mut film, Some(&mut fresh), &|_| {}, &AtomicBool::new(false), &mut |_, _| {
        ControlFlow::Continue(())
    });
    assert_eq!(film, film1);
    assert_eq!(fresh, aovs1, "the resumed AOVs differ");
}
