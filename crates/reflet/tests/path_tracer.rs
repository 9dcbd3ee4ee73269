//! The path tracer against answers known in closed form (furnaces) and against itself (its three
//! sampling strategies, and the direct integrator at one bounce), compared per pixel with the noise
//! measured from independent renders.

use reflet::Film;
use reflet::render::render;
use reflet::scene::{Overrides, SceneFormat};
use std::sync::atomic::AtomicBool;

fn render_scene(text: &str, overrides: Overrides) -> Film {
    // The tests' own scenes: the files they name may be anywhere (an environment image in a temporary
    // folder, by its absolute path).
    let here = std::path::Path::new(".");
    let inputs = reflet::io::Inputs::new(here).allow_outside(true);
    let (scene, settings) =
        reflet::scene::load::load_str_with("test.toml", text, SceneFormat::Toml, &overrides, here, &inputs)
            .unwrap_or_else(|e| panic!("{e}"));
    let mut film = Film::new(settings.width, settings.height);
    render(&scene, &settings, &mut film, &|_| {}, &AtomicBool::new(false));
    film
}

/// A unit sphere of `material` seen from outside, in a constant environment of radiance 1.
fn furnace(material: &str) -> String {
    format!(
        r#"
[render]
width = 12
height = 12
spp = 4096
integrator = {{ type = "path", max_depth = 64, rr_depth = 64 }}
[camera]
position = [0, 0, -3]
look_at = [0, 0, 0]
fov_y = 30
[materials.m]
{material}
[[objects]]
shape = {{ type = "sphere", center = [0, 0, 0], radius = 1 }}
material = "m"
[[lights]]
type = "environment"
radiance = 1
"#
    )
}

/// An energy-preserving white material in a white furnace is invisible: every pixel it covers is 1.
#[test]
fn white_furnace_energy_preserving_materials_vanish() {
    for material in [
        "type = \"lambert\"\nreflectance = 1",
        "type = \"oren-nayar\"\nmodel = \"eon\"\nreflectance = 1\nroughness = 1",
        "type = \"oren-nayar\"\nmodel = \"eon\"\nreflectance = 1\nroughness = 0.4",
        "type = \"conductor\"\nbase_color = 1\nspecular_color = 1\nroughness = 0.7",
        "type = \"conductor\"\nbase_color = 1\nspecular_color = 1\nroughness = 0.2",
        "type = \"glass\"\nior = 1.5",
    ] {
        let film = render_scene(&furnace(material), Overrides::default());
        let pixels = film.linear_pixels();
        let mean = pixels.iter().map(|p| f64::from(p.x + p.y + p.z) / 3.0).sum::<f64>() / pixels.len() as f64;
        let worst = pixels.iter().map(|p| (*p - glam::Vec3::ONE).abs().max_element()).fold(0.0f32, f32::max);
        assert!((mean - 1.0).abs() < 0.001, "{material}: the mean is {mean}");
        assert!(worst < 0.005, "{material}: a pixel is {worst} away from 1 (mean {mean})");
    }
}

/// A closed box whose walls all emit Le = 0.5 and reflect ρ = 0.5 (Lambert) holds radiance
/// Le / (1 − ρ) = 1 everywhere (pbrt-v4's analytic integrator test, with a box for the sphere).
#[test]
fn closed_emitting_box_holds_le_over_one_minus_rho() {
    let mut text = String::from(
        "[render]\nwidth = 16\nheight = 16\nspp = 64\nintegrator = { type = \"path\", max_depth = 200, rr_depth = 5 }\n\
         [camera]\nposition = [0.1, 0.2, 0.3]\nlook_at = [1, 0.5, 0]\nfov_y = 90\n\
         [materials.wall]\ntype = \"lambert\"\nreflectance = 0.5\n",
    );
    // Six walls of side 2 around the origin, each emitting inward: normal = edge_u × edge_v.
    let walls = [
        ([-1, -1, -1], [2, 0, 0], [0, 2, 0]), // z = −1, normal +z
        ([-1, -1, 1], [0, 2, 0], [2, 0, 0]),  // z = +1, normal −z
        ([-1, -1, -1], [0, 2, 0], [0, 0, 2]), // x = −1, normal +x
        ([1, -1, -1], [0, 0, 2], [0, 2, 0]),  // x = +1, normal −x
        ([-1, -1, -1], [0, 0, 2], [2, 0, 0]), // y = −1, normal +y
        ([-1, 1, -1], [2, 0, 0], [0, 0, 2]),  // y = +1, normal −y
    ];
    for (c, u, v) in walls {
        text.push_str(&format!(
            "[[objects]]\nshape = {{ type = \"quad\", corner = {c:?}, edge_u = {u:?}, edge_v = {v:?} }}\nmaterial = \"wall\"\nemission = 0.5\n"
        ));
    }
    let film = render_scene(&text, Overrides::default());
    let pixels = film.linear_pixels();
    let mean = pixels.iter().map(|p| f64::from(p.x)).sum::<f64>() / pixels.len() as f64;
    assert!((mean - 1.0).abs() < 0.01, "mean radiance {mean}");
    for p in &pixels {
        assert!((p.x - 1.0).abs() < 0.1, "{p}");
    }
}

const CORNELL: &str = r#"
[render]
width = 20
height = 20
spp = 16
[camera]
position = [0, 1, 3.4]
look_at = [0, 1, 0]
fov_y = 40
[materials.white]
type = "lambert"
reflectance = 0.75
[materials.red]
type = "lambert"
reflectance = [0.65, 0.06, 0.05]
[materials.green]
type = "lambert"
reflectance = [0.12, 0.45, 0.09]
[materials.gold]
type = "conductor"
metal = "gold"
roughness = 0.35
[[objects]]
shape = { type = "quad", corner = [-1, 0, -1], edge_u = [0, 0, 2], edge_v = [2, 0, 0] }
material = "white"
[[objects]]
shape = { type = "quad", corner = [-1, 2, -1], edge_u = [2, 0, 0], edge_v = [0, 0, 2] }
material = "white"
[[objects]]
shape = { type = "quad", corner = [-1, 0, -1], edge_u = [2, 0, 0], edge_v = [0, 2, 0] }
material = "white"
[[objects]]
shape = { type = "quad", corner = [-1, 0, -1], edge_u = [0, 2, 0], edge_v = [0, 0, 2] }
material = "red"
[[objects]]
shape = { type = "quad", corner = [1, 0, -1], edge_u = [0, 0, 2], edge_v = [0, 2, 0] }
material = "green"
[[objects]]
shape = { type = "sphere", center = [-0.45, 0.4, -0.2], radius = 0.4 }
material = "white"
[[objects]]
shape = { type = "sphere", center = [0.45, 0.4, 0.3], radius = 0.4 }
material = "gold"
[[lights]]
type = "quad"
corner = [-0.5, 1.99, -0.5]
edge_u = [1, 0, 0]
edge_v = [0, 0, 1]
radiance = 6
"#;

/// Per-pixel mean and standard error of `runs` independent renders (different seeds).
fn mean_and_error(text: &str, runs: u64) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    mean_and_error_from(text, runs, 1000)
}

/// [`mean_and_error`] over the seeds `first_seed`, `first_seed + 1`, …: an error bar valid for the Sobol
/// sampler too, whose scrambles the seed draws independently (the spread of the samples within one
/// render is no error bar for quasi-Monte Carlo, whose samples are not independent).
fn mean_and_error_from(text: &str, runs: u64, first_seed: u64) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let films: Vec<Vec<glam::Vec3>> = (0..runs)
        .map(|k| render_scene(text, Overrides { seed: Some(first_seed + k), ..Default::default() }).linear_pixels())
        .collect();
    let n = films[0].len();
    let (mut mean, mut err) = (vec![[0.0; 3]; n], vec![[0.0; 3]; n]);
    for i in 0..n {
        for c in 0..3 {
            let xs: Vec<f64> = films.iter().map(|f| f64::from(f[i][c])).collect();
            let m = xs.iter().sum::<f64>() / runs as f64;
            let var = xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (runs - 1) as f64;
            mean[i][c] = m;
            err[i][c] = (var / runs as f64).sqrt();
        }
    }
    (mean, err)
}

/// The z-scores of two estimators' per-pixel difference: their mean square and largest magnitude, over
/// the values with an error bar, and the values that both estimate exactly (black, or a directly seen
/// emitter) but differently.
fn z_scores(a: &(Vec<[f64; 3]>, Vec<[f64; 3]>), b: &(Vec<[f64; 3]>, Vec<[f64; 3]>)) -> (f64, f64, usize, Vec<String>) {
    let (mut sum_z2, mut count, mut worst, mut unequal) = (0.0, 0, 0.0f64, Vec::new());
    for i in 0..a.0.len() {
        for c in 0..3 {
            let se = (a.1[i][c].powi(2) + b.1[i][c].powi(2)).sqrt();
            if se < 1e-6 {
                if (a.0[i][c] - b.0[i][c]).abs() >= 1e-4 {
                    unequal.push(format!("pixel {i} channel {c}: {} vs {}", a.0[i][c], b.0[i][c]));
                }
                continue;
            }
            let z = (a.0[i][c] - b.0[i][c]) / se;
            sum_z2 += z * z;
            worst = worst.max(z.abs());
            count += 1;
        }
    }
    (sum_z2 / count as f64, worst, count, unequal)
}

/// Two estimators of one image agree when the per-pixel z-scores look standard normal: the mean of z²
/// near 1 and no pixel beyond 5 standard errors; values both estimate exactly must be equal.
fn assert_agree(name: &str, a: &(Vec<[f64; 3]>, Vec<[f64; 3]>), b: &(Vec<[f64; 3]>, Vec<[f64; 3]>)) {
    let (mean_z2, worst, count, unequal) = z_scores(a, b);
    assert!(unequal.is_empty(), "{name}: exact values differ: {}", unequal.join("; "));
    assert!(mean_z2 < 1.5 && worst < 5.5, "{name}: mean z² = {mean_z2:.2}, worst |z| = {worst:.2} over {count} values");
}

fn with_integrator(integrator: &str) -> String {
    CORNELL.replace("spp = 16\n", &format!("spp = 16\nintegrator = {integrator}\n"))
}

#[test]
fn mis_light_only_and_bsdf_only_agree_on_the_cornell_box() {
    let runs = 10;
    let mis = mean_and_error(&with_integrator("{ type = \"path\", max_depth = 6, strategy = \"mis\" }"), runs);
    // Each side of a comparison on seeds of its own: with the Sobol sampler, two estimates on the same
    // seeds share their pixel positions and light samples, and agree better than their error bars say.
    let light =
        mean_and_error_from(&with_integrator("{ type = \"path\", max_depth = 6, strategy = \"light\" }"), runs, 2000);
    assert_agree("mis vs light", &mis, &light);
    // BSDF sampling alone meets the light through the gold sphere's highlight only rarely, so its
    // error estimate from a few runs is unreliable there; compare it on the all-diffuse box, with more
    // samples.
    let diffuse = |s: String| s.replace("material = \"gold\"", "material = \"white\"").replace("spp = 16", "spp = 64");
    let mis_diffuse =
        mean_and_error(&diffuse(with_integrator("{ type = \"path\", max_depth = 6, strategy = \"mis\" }")), runs);
    let bsdf = mean_and_error_from(
        &diffuse(with_integrator("{ type = \"path\", max_depth = 6, strategy = \"bsdf\" }")),
        runs,
        2000,
    );
    assert_agree("mis vs bsdf (diffuse box)", &mis_diffuse, &bsdf);
    // The test can fail: a light of another radiance is caught by the z-scores themselves, not only by
    // the exactly known pixels that see the light.
    let brighter = mean_and_error_from(
        &with_integrator("{ type = \"path\", max_depth = 6 }").replace("radiance = 6", "radiance = 6.3"),
        runs,
        3000,
    );
    let (mean_z2, worst, count, _) = z_scores(&mis, &brighter);
    assert!(
        mean_z2 >= 1.5 || worst >= 5.5,
        "a 5 % brighter light went unnoticed: mean z² = {mean_z2:.2}, worst |z| = {worst:.2} over {count} values"
    );
}

#[test]
fn path_tracing_at_one_bounce_is_direct_lighting() {
    let runs = 10;
    let direct = mean_and_error(&with_integrator("\"direct\""), runs);
    let path = mean_and_error_from(&with_integrator("{ type = \"path\", max_depth = 1 }"), runs, 2000);
    assert_agree("direct vs path depth 1", &direct, &path);
}

/// A sphere under an environment map: importance-sampling the map (NEE only) and not sampling it at
/// all (BSDF only) agree, with the Sobol and the independent sampler, and the former is less noisy.
///
/// Each error bar is the spread of independent renders (the Sobol sampler's seeds are independent
/// scrambles). The BSDF-only reference needs many samples: on the pixels where the sun is just above
/// the horizon of some of the surface, cosine-weighted BSDF sampling reaches it with a probability of
/// 2·10⁻⁵ … 2·10⁻³ per sample, and a render that never does is short by the sun's whole share while
/// its error bar is zero. With 8 renders of 256 samples that happened on a pixel or two of most seed sets
/// (at one pixel in 3 % of the sets, at another in 72 %), with either sampler; the same gap of 0.025 was
/// 2.6 standard errors of the independent sampler's NEE and 10 to 15 of the Sobol sampler's, which is 5×
/// less noisy. With 16 × 4096 samples a missed sun is worth less than 10⁻³, under the NEE error bars.
/// Over 20 seed sets this test's statistics stayed within mean z² 0.73 … 1.35 and |z| ≤ 4.5, and a 3 %
/// brighter environment gave mean z² ≥ 11 and |z| ≥ 7.6.
#[test]
fn environment_importance_sampling_agrees_with_bsdf_sampling_and_is_less_noisy() {
    let dir = std::env::temp_dir().join(format!("reflet-env-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A dim sky with a bright sun, written as an EXR; the sun is large enough (1/64 of the map) for
    // BSDF sampling alone to find it often, so that both estimates are trustworthy.
    let (w, h) = (64u32, 32u32);
    let mut img = image::Rgb32FImage::new(w, h);
    for (x, y, p) in img.enumerate_pixels_mut() {
        let sun = (16..24).contains(&x) && (6..10).contains(&y);
        *p = if sun { image::Rgb([20.0, 19.0, 17.0]) } else { image::Rgb([0.3, 0.4, 0.6]) };
    }
    img.save(dir.join("sky.exr")).unwrap();
    let scene = |strategy: &str, sampler: &str, spp: u32, scale: f32| {
        format!(
            "[render]\nwidth = 12\nheight = 12\nspp = {spp}\nsampler = \"{sampler}\"\n\
             integrator = {{ type = \"path\", max_depth = 3, strategy = \"{strategy}\" }}\n\
             [camera]\nposition = [0, 0, -3]\nlook_at = [0, 0, 0]\nfov_y = 40\n\
             [materials.m]\ntype = \"lambert\"\nreflectance = 0.8\n\
             [[objects]]\nshape = {{ type = \"sphere\", center = [0, 0, 0], radius = 1 }}\nmaterial = \"m\"\n\
             [[lights]]\ntype = \"environment\"\nfile = \"{}\"\nscale = {scale}\n",
            dir.join("sky.exr").display()
        )
    };
    // Different seeds for each estimate, so that none shares its pixel positions with another.
    let bsdf = mean_and_error_from(&scene("bsdf", "independent", 4096, 1.0), 16, 1000);
    let sobol = mean_and_error_from(&scene("light", "sobol", 128, 1.0), 32, 2000);
    let independent = mean_and_error_from(&scene("light", "independent", 256, 1.0), 16, 3000);
    assert_agree("environment: NEE (Sobol) vs BSDF", &sobol, &bsdf);
    assert_agree("environment: NEE (independent) vs BSDF", &independent, &bsdf);
    // Variance per sample: a render's variance times its sample count (for Sobol, the variance of
    // independent samples that would give the same error).
    let per_sample = |e: &(Vec<[f64; 3]>, Vec<[f64; 3]>), runs: f64, spp: f64| {
        e.1.iter().map(|c| c[0] * c[0]).sum::<f64>() * runs * spp
    };
    let (v_bsdf, v_sobol, v_independent) =
        (per_sample(&bsdf, 16.0, 4096.0), per_sample(&sobol, 32.0, 128.0), per_sample(&independent, 16.0, 256.0));
    assert!(
        v_independent < 0.5 * v_bsdf,
        "importance sampling did not reduce the variance: {v_independent} vs {v_bsdf}"
    );
    assert!(v_sobol < 0.25 * v_independent, "the Sobol sampler did not reduce the error: {v_sobol} vs {v_independent}");
    // The test can fail: an environment 3 % brighter for NEE is caught by the statistics alone (not only
    // by the background, which both estimate exactly).
    let brighter = mean_and_error_from(&scene("light", "sobol", 128, 1.03), 32, 2000);
    let (mean_z2, worst, count, _) = z_scores(&brighter, &bsdf);
    assert!(
        mean_z2 >= 1.5 || worst >= 5.5,
        "a 3 % brighter environment went unnoticed: mean z² = {mean_z2:.2}, worst |z| = {worst:.2} over {count} values"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

// ---------------------------------------------------------------------------------------------
// Emitting meshes, transformed shapes and materials: each against an analytic light of the same shape
// and place, per pixel.

/// A scratch folder for mesh files.
fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("reflet-emitters-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes `mesh` as a Wavefront OBJ file (positions, normals when it has them, triangles).
fn write_obj(path: &std::path::Path, mesh: &reflet::geometry::MeshData) {
    use std::fmt::Write;
    let mut text = String::new();
    for p in &mesh.positions {
        writeln!(text, "v {} {} {}", p.x, p.y, p.z).unwrap();
    }
    for n in &mesh.normals {
        writeln!(text, "vn {} {} {}", n.x, n.y, n.z).unwrap();
    }
    for t in &mesh.indices {
        let [a, b, c] = t.map(|i| i + 1);
        if mesh.normals.is_empty() {
            writeln!(text, "f {a} {b} {c}").unwrap();
        } else {
            writeln!(text, "f {a}//{a} {b}//{b} {c}//{c}").unwrap();
        }
    }
    std::fs::write(path, text).unwrap();
}

/// Writes `name` in `dir`: the icosphere of `subdivisions`, its radius scaled to `radius` and its centre
/// moved to `center`.
fn write_icosphere(dir: &std::path::Path, name: &str, subdivisions: u32, radius: f32, center: glam::Vec3) {
    let mut ico = reflet::geometry::mesh::generate::icosphere(subdivisions);
    for p in &mut ico.positions {
        *p = *p * radius + center;
    }
    write_obj(&dir.join(name), &ico);
}

/// A white floor seen from above at an angle, lit only by the emitter `light` (TOML of objects or lights)
/// hanging above it out of the camera's view.
fn lit_floor(light: &str, integrator: &str) -> String {
    format!(
        r#"
[render]
width = 16
height = 12
spp = 64
integrator = {integrator}
[camera]
position = [0, 0.6, 3]
look_at = [0, 0, 0]
fov_y = 40
[materials.white]
type = "lambert"
reflectance = 0.8
[materials.lamp]
type = "lambert"
reflectance = 0
emission = 4
[materials.black]
type = "lambert"
reflectance = 0
[materials.lamp2]
type = "lambert"
reflectance = 0
emission = 4
two_sided = true
[[objects]]
shape = {{ type = "quad", corner = [-3, 0, -3], edge_u = [0, 0, 6], edge_v = [6, 0, 0] }}
material = "white"
{light}
"#
    )
}

/// Per-pixel mean and standard error of `runs` renders of `text`, mesh files read from `dir`.
fn mean_and_error_in(text: &str, dir: &std::path::Path, runs: u64) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let films: Vec<Vec<glam::Vec3>> = (0..runs)
        .map(|seed| {
            let overrides = Overrides { seed: Some(2000 + seed), ..Default::default() };
            let (scene, settings) = reflet::scene::load_str_in("test.toml", text, SceneFormat::Toml, &overrides, dir)
                .unwrap_or_else(|e| panic!("{e}"));
            let mut film = Film::new(settings.width, settings.height);
            render(&scene, &settings, &mut film, &|_| {}, &AtomicBool::new(false));
            film.linear_pixels()
        })
        .collect();
    let n = films[0].len();
    let (mut mean, mut err) = (vec![[0.0; 3]; n], vec![[0.0; 3]; n]);
    for i in 0..n {
        for c in 0..3 {
            let xs: Vec<f64> = films.iter().map(|f| f64::from(f[i][c])).collect();
            let m = xs.iter().sum::<f64>() / runs as f64;
            let var = xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (runs - 1) as f64;
            mean[i][c] = m;
            err[i][c] = (var / runs as f64).sqrt();
        }
    }
    (mean, err)
}

const PATH: &str = "{ type = \"path\", max_depth = 3 }";

/// The floor under a 1 × 1 square at height 1 facing down: a `[[lights]]` quad, the same quad as an
/// emitting object, as a mesh of two triangles with an emitting material, and as a quad of other edges
/// placed there by a non-uniform scale, a rotation and a translation.
#[test]
fn emitting_meshes_and_transformed_quads_equal_the_quad_light() {
    let dir = scratch("quad");
    let square = reflet::geometry::MeshData {
        positions: vec![
            glam::Vec3::new(-0.5, 1.0, -0.5),
            glam::Vec3::new(0.5, 1.0, -0.5),
            glam::Vec3::new(0.5, 1.0, 0.5),
            glam::Vec3::new(-0.5, 1.0, 0.5),
        ],
        normals: vec![],
        uvs: vec![],
        indices: vec![[0, 1, 2], [0, 2, 3]],
    };
    write_obj(&dir.join("square.obj"), &square);
    let runs = 10;
    let reference = mean_and_error_in(
        &lit_floor(
            "[[lights]]\ntype = \"quad\"\ncorner = [-0.5, 1, -0.5]\nedge_u = [1, 0, 0]\nedge_v = [0, 0, 1]\nradiance = 4\n",
            PATH,
        ),
        &dir,
        runs,
    );
    for (name, light) in [
        (
            "an emitting quad object",
            "[[objects]]\nshape = { type = \"quad\", corner = [-0.5, 1, -0.5], edge_u = [1, 0, 0], edge_v = [0, 0, 1] }\nmaterial = \"black\"\nemission = 4\n",
        ),
        (
            "a mesh of two triangles",
            "[[objects]]\nshape = { type = \"mesh\", file = \"square.obj\" }\nmaterial = \"lamp\"\n",
        ),
        (
            "a transformed quad",
            "[[objects]]\nshape = { type = \"quad\", corner = [-0.25, -0.5, 0], edge_u = [0.5, 0, 0], edge_v = [0, 1, 0] }\n\
             transform = { scale = [2, 1, 1], rotate = { axis = [1, 0, 0], degrees = 90 }, translate = [0, 1, 0] }\n\
             material = \"lamp\"\n",
        ),
    ] {
        let other = mean_and_error_in(&lit_floor(light, PATH), &dir, runs);
        assert_agree(name, &reference, &other);
    }
    // Two-sided: the same light flipped upside down (its normal up) lights the floor only if two-sided.
    let flipped =
        "[[objects]]\nshape = { type = \"quad\", corner = [-0.5, 1, -0.5], edge_u = [0, 0, 1], edge_v = [1, 0, 0] }\n";
    let two_sided = mean_and_error_in(&lit_floor(&format!("{flipped}material = \"lamp2\"\n"), PATH), &dir, runs);
    assert_agree("a two-sided quad facing away", &reference, &two_sided);
    let one_sided = mean_and_error_in(&lit_floor(&format!("{flipped}material = \"lamp\"\n"), PATH), &dir, 2);
    assert!(one_sided.0.iter().all(|p| p.iter().all(|&c| c == 0.0)), "a one-sided light facing away lit the floor");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A sphere light of radius 0.3 at height 1: the analytic sphere (cone sampling), an icosphere mesh
/// (20 480 triangles; inscribed, so it subtends about 0.03 % less), the unit sphere scaled by 0.3 and
/// moved there (a similarity: cone sampling of the world sphere).
#[test]
fn emitting_icospheres_and_transformed_spheres_equal_the_sphere_light() {
    let dir = scratch("sphere");
    write_icosphere(&dir, "ico.obj", 5, 0.3, glam::Vec3::new(0.0, 1.0, 0.0));
    let runs = 10;
    let reference = mean_and_error_in(
        &lit_floor("[[lights]]\ntype = \"sphere\"\ncenter = [0, 1, 0]\nradius = 0.3\nradiance = 4\n", PATH),
        &dir,
        runs,
    );
    for (name, light) in [
        ("an icosphere", "[[objects]]\nshape = { type = \"mesh\", file = \"ico.obj\" }\nmaterial = \"lamp\"\n"),
        (
            "a scaled, moved sphere",
            "[[objects]]\nshape = { type = \"sphere\", center = [0, 0, 0], radius = 1 }\n\
             transform = { scale = 0.3, rotate = { axis = [1, 1, 0], degrees = 33 }, translate = [0, 1, 0] }\n\
             material = \"black\"\nemission = 4\n",
        ),
    ] {
        let other = mean_and_error_in(&lit_floor(light, PATH), &dir, runs);
        assert_agree(name, &reference, &other);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Next-event estimation alone, BSDF sampling alone (which never uses the light's density) and MIS agree
/// with an emitting mesh and with an emitting ellipsoid (a sphere under a non-uniform scale, sampled
/// with its varying area Jacobian), both rotated.
#[test]
fn mis_light_only_and_bsdf_only_agree_with_mesh_and_ellipsoid_lights() {
    let dir = scratch("strategies");
    write_icosphere(&dir, "ico.obj", 2, 0.3, glam::Vec3::ZERO);
    let place =
        "transform = { scale = [2, 0.5, 1], rotate = { axis = [0, 0, 1], degrees = 20 }, translate = [0, 1, 0] }";
    let runs = 10;
    for (name, light) in [
        (
            "mesh",
            format!("[[objects]]\nshape = {{ type = \"mesh\", file = \"ico.obj\" }}\nmaterial = \"lamp\"\n{place}\n"),
        ),
        (
            "ellipsoid",
            format!(
                "[[objects]]\nshape = {{ type = \"sphere\", center = [0, 0, 0], radius = 0.3 }}\nmaterial = \"lamp\"\n{place}\n"
            ),
        ),
    ] {
        let with = |strategy: &str| {
            let integrator = format!("{{ type = \"path\", max_depth = 2, strategy = \"{strategy}\" }}");
            mean_and_error_in(&lit_floor(&light, &integrator).replace("spp = 64", "spp = 256"), &dir, runs)
        };
        let mis = with("mis");
        assert_agree(&format!("{name}: mis vs light"), &mis, &with("light"));
        assert_agree(&format!("{name}: mis vs bsdf"), &mis, &with("bsdf"));
    }
    // And the ellipsoid against the icosphere under the same transform: both are area-sampled, one with
    // a varying Jacobian, the other uniformly over its transformed triangles.
    write_icosphere(&dir, "fine.obj", 4, 0.3, glam::Vec3::ZERO);
    let mesh = mean_and_error_in(
        &lit_floor(
            &format!("[[objects]]\nshape = {{ type = \"mesh\", file = \"fine.obj\" }}\nmaterial = \"lamp\"\n{place}\n"),
            PATH,
        ),
        &dir,
        runs,
    );
    let ellipsoid = mean_and_error_in(
        &lit_floor(
            &format!(
                "[[objects]]\nshape = {{ type = \"sphere\", center = [0, 0, 0], radius = 0.3 }}\nmaterial = \"lamp\"\n{place}\n"
            ),
            PATH,
        ),
        &dir,
        runs,
    );
    assert_agree("ellipsoid vs transformed icosphere", &ellipsoid, &mesh);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Emission in the scene file: located refusals for a plane and for `two_sided` without emission; a
/// mesh file's every mesh emits; the power of a transformed mesh emitter is π L A.
#[test]
fn emitter_descriptions_build_or_are_refused_with_a_location() {
    let dir = scratch("describe");
    write_obj(&dir.join("cube.obj"), &reflet::geometry::mesh::generate::cube());
    let base = lit_floor("", PATH);
    let build = |extra: &str| {
        reflet::scene::load_str_in("s.toml", &format!("{base}{extra}"), SceneFormat::Toml, &Overrides::default(), &dir)
    };
    let e = build(
        "[[objects]]\nshape = { type = \"plane\", point = [0, 2, 0], normal = [0, 1, 0] }\nmaterial = \"lamp\"\n",
    )
    .unwrap_err();
    assert!(e.message.contains("objects[1].material") && e.message.contains("`lamp` emits"), "{e}");
    assert_eq!(e.location.map(|l| l.0), Some(32), "{e}");
    let e = build("[[objects]]\nshape = { type = \"plane\", point = [0, 2, 0], normal = [0, 1, 0] }\nmaterial = \"white\"\nemission = 1\n")
        .unwrap_err();
    assert!(e.message.contains("objects[1].emission") && e.message.contains("infinite plane"), "{e}");
    let e = build("[[objects]]\nshape = { type = \"sphere\", center = [0, 2, 0], radius = 1 }\nmaterial = \"white\"\ntwo_sided = true\n")
        .unwrap_err();
    assert!(e.message.contains("objects[1].two_sided") && e.to_string().contains("add emission"), "{e}");
    let e = reflet::scene::load_str(
        "s.toml",
        &base.replace("emission = 4\ntwo_sided = true", "emision = 4"),
        SceneFormat::Toml,
        &Overrides::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("did you mean `emission`?"), "{e}");

    // A cube of side 2 stretched to 4 × 2 × 2: area 40, power π L 40 (luminance of grey L is L).
    let (scene, _) = build("[[objects]]\nshape = { type = \"mesh\", file = \"cube.obj\" }\nmaterial = \"lamp\"\ntransform = { scale = [2, 1, 1], translate = [0, 3, 0] }\n")
        .unwrap();
    let reflet::light::Light::Area(light) = &scene.lights[0] else { panic!("{:?}", scene.lights[0]) };
    assert!((light.area() - 40.0).abs() < 1e-4, "{}", light.area());
    assert!((light.power() - glam::Vec3::splat(std::f32::consts::PI * 4.0 * 40.0)).abs().max_element() < 1e-3);
    assert_eq!(scene.objects[1].light, Some(0));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `sides = "front"`: a Lambert quad (ρ = 0.5) 2.5 in front of a point light of 10 W/sr at the camera's
/// side is ρ/π · I / d² = 0.5/π · 10/6.25 at its centre when it faces the light, whatever its sides, and
/// when it faces away and reflects on both sides; facing away and front-only, it is black. Through the
/// direct integrator and the path tracer, with the point light (the packet kernels for delta lights) and
/// with an area light behind the camera (the general ones), each of which hands a front-only surface to
/// its scalar code.
#[test]
fn a_front_only_surface_is_black_from_behind() {
    let quad = |facing_camera: bool| {
        if facing_camera {
            "corner = [-1, -1, 3], edge_u = [0, 2, 0], edge_v = [2, 0, 0]"
        } else {
            "corner = [-1, -1, 3], edge_u = [2, 0, 0], edge_v = [0, 2, 0]"
        }
    };
    let point = "[[lights]]\ntype = \"point\"\nposition = [0, 0, 0.5]\nintensity = 10\n";
    let area = "[[lights]]\ntype = \"quad\"\ncorner = [-0.5, -0.5, -0.2]\nedge_u = [1, 0, 0]\nedge_v = [0, 1, 0]\nradiance = 5\n";
    let expected = 0.5 / std::f32::consts::PI * 10.0 / 6.25;
    for integrator in ["\"direct\"", "{ type = \"path\", max_depth = 3 }"] {
        for light in [point, area] {
            let centre = |facing: bool, sides: &str| {
                let text = format!(
                    "[render]\nwidth = 9\nheight = 9\nspp = 16\nintegrator = {integrator}\n\
                     [camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, 1]\nfov_y = 20\n\
                     [materials.m]\ntype = \"lambert\"\nreflectance = 0.5\n{sides}\n\
                     [[objects]]\nshape = {{ type = \"quad\", {} }}\nmaterial = \"m\"\n{light}",
                    quad(facing)
                );
                let film = render_scene(&text, Overrides::default());
                let p = film.linear_pixels();
                (p[4 * 9 + 4].x, p.iter().map(|c| c.x).sum::<f32>())
            };
            let (front, front_sum) = centre(true, "sides = \"front\"");
            let (both_back, both_back_sum) = centre(false, "");
            let (front_back, front_back_sum) = centre(false, "sides = \"front\"");
            let what = format!("{integrator}, {}", if light == point { "point light" } else { "area light" });
            assert_eq!((front_back, front_back_sum), (0.0, 0.0), "{what}: a front-only back face is black");
            assert!(
                front_sum > 0.0 && (both_back_sum - front_sum).abs() < 0.02 * front_sum,
                "{what}: {both_back_sum} vs {front_sum}"
            );
            if light == point {
                assert!((front - expected).abs() < 1e-3 * expected, "{what}: {front} against {expected}");
                assert!((both_back - expected).abs() < 1e-3 * expected, "{what}: {both_back} against {expected}");
            }
        }
    }
}

/// An anisotropic conductor's axes follow the surface's ∂p/∂u: one quad parametrised along y with
/// roughness_u = 0.2, roughness_v = 0.6 is the same surface as the quad parametrised along x with the
/// two swapped, so the renders agree pixel for pixel; the same quad with the roughnesses swapped does
/// not (so the frame matters here). Through the direct integrator and the path tracer.
#[test]
fn anisotropic_roughness_follows_the_texture_tangent() {
    let along_y = "corner = [-1, -1, 3], edge_u = [0, 2, 0], edge_v = [2, 0, 0]";
    let along_x = "corner = [-1, 1, 3], edge_u = [2, 0, 0], edge_v = [0, -2, 0]";
    for integrator in ["\"direct\"", "{ type = \"path\", max_depth = 1 }"] {
        let render = |quad: &str, ru: f32, rv: f32| {
            let text = format!(
                "[render]\nwidth = 16\nheight = 16\nspp = 4\nintegrator = {integrator}\n\
                 [camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, 1]\nfov_y = 40\n\
                 [materials.m]\ntype = \"conductor\"\nmetal = \"gold\"\nroughness_u = {ru}\nroughness_v = {rv}\nmultiscatter = false\n\
                 [[objects]]\nshape = {{ type = \"quad\", {quad} }}\nmaterial = \"m\"\n\
                 [[lights]]\ntype = \"point\"\nposition = [0.6, 0.3, 0]\nintensity = 20\n"
            );
            render_scene(&text, Overrides::default()).linear_pixels()
        };
        let a = render(along_y, 0.2, 0.6);
        let b = render(along_x, 0.6, 0.2);
        let swapped = render(along_y, 0.6, 0.2);
        let total: f32 = a.iter().map(|c| c.x).sum();
        let diff = |p: &[reflet::color::Rgb], q: &[reflet::color::Rgb]| {
            p.iter().zip(q).map(|(x, y)| (x.x - y.x).abs()).sum::<f32>()
        };
        assert!(total > 0.1, "{integrator}: the highlight is in view ({total})");
        assert!(diff(&a, &b) < 1e-3 * total, "{integrator}: {} against {total}", diff(&a, &b));
        assert!(diff(&a, &swapped) > 0.05 * total, "{integrator}: the frame should matter ({})", diff(&a, &swapped));
    }
}

/// A cylinder in the scene file: a radius ≤ 0, ends that coincide and `sides = "front"` on glass are
/// refused at their field, with a line and a help; a good one builds, and an emitting tube's power is
/// π L times the mesh's area, N chords of 2 r sin(π/N) by h, within 2 · 10⁻⁴ of the tube's 2π r h.
#[test]
fn cylinder_descriptions_build_or_are_refused_with_a_location() {
    let base = "[camera]\nposition = [0, 0, -5]\nlook_at = [0, 0, 0]\n[materials.white]\ntype = \"lambert\"\nreflectance = 0.5\n";
    let build = |extra: &str| {
        reflet::scene::load_str("s.toml", &format!("{base}{extra}"), SceneFormat::Toml, &Overrides::default())
    };
    for (shape, field) in [
        ("p0 = [0, 0, 0], p1 = [0, 0, 1], radius = 0", "objects[0].shape.radius"),
        ("p0 = [0, 0, 0], p1 = [0, 0, 1], radius = -2", "objects[0].shape.radius"),
        ("p0 = [1, 2, 3], p1 = [1, 2, 3], radius = 1", "objects[0].shape.p1"),
    ] {
        let e = build(&format!("[[objects]]\nshape = {{ type = \"cylinder\", {shape} }}\nmaterial = \"white\"\n"))
            .unwrap_err();
        assert!(e.message.contains(field) && e.help.is_some() && e.location.is_some(), "{shape}: {e}");
    }
    let e = build("[materials.glass]\ntype = \"glass\"\nsides = \"front\"\n").unwrap_err();
    assert!(e.message.contains("materials.glass.sides") && e.help.is_some(), "{e}");
    let (scene, _) = build(
        "[[objects]]\nshape = { type = \"cylinder\", p0 = [0, -1, 0], p1 = [0, 2, 0], radius = 0.5 }\nmaterial = \"white\"\nemission = 2\n",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let n = 256.0f64;
    let area = n * 2.0 * 0.5 * (std::f64::consts::PI / n).sin() * 3.0;
    let exact = 2.0 * std::f64::consts::PI * 0.5 * 3.0;
    assert!((area - exact).abs() < 2e-4 * exact, "the polygon's area {area} against the tube's {exact}");
    let power = f64::from(scene.lights[0].power(1.0));
    let want = std::f64::consts::PI * 2.0 * area;
    assert!((power - want).abs() < 1e-4 * want, "power {power} against π L A = {want}");
}
