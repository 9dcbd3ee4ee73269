//! Mitsuba 3 scene files: the grammar, every plugin mapping, located refusals, serialized meshes and
//! one render checked against a closed form; on small files each test writes.

use reflet::scene::desc::*;
use reflet::scene::import::mitsuba::{self, Imported, Options};
use reflet::scene::import::serialized;
use std::path::{Path, PathBuf};

/// A fresh folder for one test.
fn folder(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("reflet-mitsuba-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).unwrap();
    }
    std::fs::write(&path, text).unwrap();
    path
}

/// A scene of `body` inside `<scene version>`.
fn scene(version: &str, body: &str) -> String {
    format!("<scene version=\"{version}\">\n{body}\n</scene>\n")
}

fn read(dir: &Path, name: &str, options: &Options) -> Result<Imported, reflet::SceneError> {
    mitsuba::read_file(&dir.join(name), options)
}

fn read_ok(name: &str, body: &str) -> Imported {
    let dir = folder(name);
    write(&dir, "s.xml", &scene("3.0.0", body));
    read(&dir, "s.xml", &Options::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn read_err(name: &str, body: &str) -> reflet::SceneError {
    let dir = folder(name);
    write(&dir, "s.xml", &scene("3.0.0", body));
    read(&dir, "s.xml", &Options::default()).expect_err("the scene should be refused")
}

fn material(i: &Imported, object: usize) -> &MaterialDesc {
    let name = i.desc.objects[object].material.as_ref().unwrap();
    &i.desc.materials[name].model
}

fn sphere_with(bsdf: &str) -> String {
    format!(r#"<shape type="sphere">{bsdf}</shape>"#)
}

// ----------------------------------------------------------------------------------------------
// Grammar

#[test]
fn defaults_substitution_and_defines() {
    let body = r#"
        <default name="spp" value="16"/>
        <default name="res" value="64"/>
        <sensor type="perspective">
            <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
            <film type="hdrfilm"><integer name="width" value="$res"/><integer name="height" value="$res"/></film>
        </sensor>"#;
    let i = read_ok("defaults", body);
    assert_eq!((i.desc.render.spp, i.desc.render.width, i.desc.render.height), (16, 64, 64));
    // --define takes precedence over <default>, and an unused one is reported.
    let dir = folder("defines");
    write(&dir, "s.xml", &scene("3.0.0", body));
    let options =
        Options { defines: vec![("spp".into(), "3".into()), ("nothing".into(), "1".into())], ..Default::default() };
    let i = read(&dir, "s.xml", &options).unwrap();
    assert_eq!(i.desc.render.spp, 3);
    assert!(i.warnings.iter().any(|w| w.contains("--define nothing=1")), "{:?}", i.warnings);
    // An escaped dollar stays; an undefined parameter is located at its attribute.
    let e = read_err(
        "undefined",
        "<integrator type=\"path\">\n  <integer name=\"max_depth\" value=\"$depth\"/></integrator>",
    );
    assert_eq!(e.location, Some((3, 36)), "{e}");
    assert!(
        e.message.contains("`$depth` is not defined") && e.help.as_deref().unwrap().contains("--define depth="),
        "{e}"
    );
}

#[test]
fn includes_merge_their_scene_and_resolve_relative_to_the_including_file() {
    let dir = folder("includes");
    write(
        &dir,
        "parts/materials.xml",
        &scene("3.0.0", r#"<bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.8"/></bsdf>"#),
    );
    write(&dir, "parts/all.xml", &scene("3.0.0", r#"<include filename="materials.xml"/>"#));
    write(
        &dir,
        "s.xml",
        &scene("3.0.0", r#"<include filename="parts/all.xml"/><shape type="sphere"><ref id="white"/></shape>"#),
    );
    let i = read(&dir, "s.xml", &Options::default()).unwrap();
    assert_eq!(
        material(&i, 0),
        &MaterialDesc::Lambert { reflectance: ColourDesc::constant([0.8; 3]), normal_map: None }
    );
    // An error inside an included file names that file.
    write(
        &dir,
        "parts/bad.xml",
        &scene("3.0.0", "\n  <bsdf type=\"diffuse\"><float name=\"x\" value=\"one\"/></bsdf>"),
    );
    write(&dir, "t.xml", &scene("3.0.0", r#"<include filename="parts/bad.xml"/>"#));
    let e = read(&dir, "t.xml", &Options::default()).unwrap_err();
    assert!(e.file.ends_with("bad.xml") && e.location == Some((3, 24)), "{e}");
}

#[test]
fn references_may_come_first_aliases_and_ids_are_checked() {
    let i = read_ok(
        "refs",
        r#"<shape type="sphere"><ref id="m"/></shape>
           <bsdf type="diffuse" id="red"><rgb name="reflectance" value="0.9, 0.1, 0.1"/></bsdf>
           <alias id="red" as="m"/>"#,
    );
    assert_eq!(
        material(&i, 0),
        &MaterialDesc::Lambert { reflectance: ColourDesc::constant([0.9, 0.1, 0.1]), normal_map: None }
    );
    let e = read_err(
        "missing-ref",
        "<bsdf type=\"diffuse\" id=\"white\"/>\n<shape type=\"sphere\"><ref id=\"whit\"/></shape>",
    );
    assert_eq!(e.location, Some((3, 22)), "{e}");
    assert_eq!(e.help.as_deref(), Some("did you mean `white`?"));
    let e = read_err("duplicate-id", "<bsdf type=\"diffuse\" id=\"a\"/>\n<bsdf type=\"diffuse\" id=\"a\"/>");
    assert!(e.message.contains("used twice") && e.location == Some((3, 1)), "{e}");
}

/// Each operation of a `<transform>` applies after the ones before it: translate then rotate moves the
/// point (1, 0, 0) to (0, 1, 0) rotated, rotate then translate to (1, 1, 0)… checked on a point light.
#[test]
fn transforms_compose_in_file_order() {
    let light = |ops: &str| {
        let body = format!(r#"<emitter type="point"><transform name="to_world">{ops}</transform></emitter>"#);
        let i = read_ok("order", &body);
        match &i.desc.lights[0] {
            LightDesc::Point { position, .. } => *position,
            other => panic!("{other:?}"),
        }
    };
    let close = |a: [f32; 3], b: [f32; 3]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-5);
    let a = light(r#"<translate x="1"/><rotate z="1" angle="90"/>"#);
    assert!(close(a, [0.0, 1.0, 0.0]), "{a:?}");
    let b = light(r#"<rotate z="1" angle="90"/><translate x="1"/>"#);
    assert!(close(b, [1.0, 0.0, 0.0]), "{b:?}");
    let c = light(r#"<translate value="1 2 3"/><scale value="2"/><matrix value="1 0 0 1 0 1 0 0 0 0 1 0 0 0 0 1"/>"#);
    assert!(close(c, [3.0, 4.0, 6.0]), "{c:?}");
    // A rotation about an axis that is not a unit vector is Mitsuba's: Rodrigues' formula with the axis
    // as written, which also scales. Mitsuba's hello.xml rotates its teapot so; the expected points are
    // Mitsuba 3.9.1's own `ScalarTransform4f().rotate([0, 0, 1], -15) @ rotate([0, 1, 1], 15)` applied to
    // (1, 0, 0) and (0, 1, 0).
    let teapot = r#"<rotate x="0" y="1" z="1" angle="15"/><rotate z="1" angle="-15"/>"#;
    let d = light(&format!(r#"<translate x="1"/>{teapot}"#));
    assert!(close(d, [1.0, 0.0, -0.258_819_04]), "{d:?}");
    let e = light(&format!(r#"<translate y="1"/>{teapot}"#));
    assert!(close(e, [0.008_819_044, 1.032_913_1, 0.034_074_187]), "{e:?}");
    // lookat: +z of the camera toward the target.
    let i = read_ok(
        "lookat",
        r#"<sensor type="perspective"><transform name="to_world"><lookat origin="1, 2, 3" target="1, 2, 10" up="0, 1, 0"/></transform></sensor>"#,
    );
    assert_eq!(i.desc.camera.position, [1.0, 2.0, 3.0]);
    assert!(close(i.desc.camera.look_at, [1.0, 2.0, 4.0]) && close(i.desc.camera.up, [0.0, 1.0, 0.0]));
}

/// Files of Mitsuba 0.x (version < 2): camelCase names and the old diffuse parameter are upgraded.
#[test]
fn version_one_files_are_upgraded() {
    let dir = folder("v1");
    write(
        &dir,
        "s.xml",
        &scene(
            "0.5.0",
            r#"<shape type="sphere"><bsdf type="dielectric"><float name="intIOR" value="1.33"/><float name="extIOR" value="1.0"/></bsdf></shape>
               <shape type="sphere"><bsdf type="diffuse"><rgb name="diffuseReflectance" value="0.25"/></bsdf></shape>"#,
        ),
    );
    let i = read(&dir, "s.xml", &Options::default()).unwrap();
    assert!(
        matches!(material(&i, 0), MaterialDesc::Glass { ior, .. } if (*ior - 1.33).abs() < 1e-6),
        "{:?}",
        material(&i, 0)
    );
    assert_eq!(
        material(&i, 1),
        &MaterialDesc::Lambert { reflectance: ColourDesc::constant([0.25; 3]), normal_map: None }
    );
    assert_eq!(mitsuba::xml::camel_to_snake("diffuseReflectance"), "diffuse_reflectance");
    assert_eq!(mitsuba::xml::camel_to_snake("intIOR"), "int_ior");
}

#[test]
fn malformed_files_and_unknown_elements_are_located() {
    let e = read_err("xml-syntax", "<shape type=\"sphere\">\n  <float name=\"radius\" value=\"1\">\n</shape>");
    assert!(e.message.starts_with("not well-formed XML") && e.location.is_some(), "{e}");
    let e = read_err("unknown-element", "<shap type=\"sphere\"/>");
    assert!(e.message.contains("<shap>") && e.location == Some((2, 1)), "{e}");
    let e = read_err("unknown-attribute", "<shape type=\"sphere\" colour=\"red\"/>");
    assert!(e.message.contains("no attribute `colour`") && e.location == Some((2, 22)), "{e}");
    let e = read_err("bad-number", "<shape type=\"sphere\"><float name=\"radius\" value=\"big\"/></shape>");
    assert!(e.message.contains("`big` is not a number") && e.location == Some((2, 22)), "{e}");
    let e = read_err("op-outside", "<translate x=\"1\"/>");
    assert!(e.message.contains("inside a <transform>"), "{e}");
    let dir = folder("no-version");
    write(&dir, "s.xml", "<scene><shape type=\"sphere\"/></scene>");
    let e = read(&dir, "s.xml", &Options::default()).unwrap_err();
    assert!(e.message.contains("no `version`") && e.location == Some((1, 1)), "{e}");
}

#[test]
fn unsupported_constructs_are_refused_or_with_lenient_warned_about() {
    let body = "<shape type=\"sphere\">\n  <bsdf type=\"roughdielectric\"/>\n</shape>\n<shape type=\"bsplinecurve\"/>";
    let e = read_err("refused", body);
    assert_eq!(e.location, Some((3, 3)), "{e}");
    assert!(e.message.contains("roughdielectric") && e.help.as_deref().unwrap().contains("--lenient"), "{e}");
    let dir = folder("lenient");
    write(&dir, "s.xml", &scene("3.0.0", body));
    let i = read(&dir, "s.xml", &Options { lenient: true, ..Default::default() }).unwrap();
    assert_eq!(i.desc.objects.len(), 1, "the curve is left out");
    assert!(matches!(material(&i, 0), MaterialDesc::Glass { .. }));
    let lacks: Vec<&String> =
        i.warnings.iter().filter(|w| w.contains("s.xml:3:3") || w.contains("s.xml:5:1")).collect();
    assert_eq!(lacks.len(), 2, "{:?}", i.warnings);
    assert!(lacks[0].contains("lacks the blur"), "{lacks:?}");
    // An unknown parameter (a typo) is refused too.
    let e = read_err("typo", "<shape type=\"sphere\"><float name=\"raduis\" value=\"2\"/></shape>");
    assert!(e.message.contains("`raduis` is not supported"), "{e}");
}

#[test]
fn files_resolve_inside_the_scene_folder_unless_allowed() {
    let outer = folder("outside");
    let dir = outer.join("scene");
    std::fs::create_dir_all(&dir).unwrap();
    write(&outer, "other.xml", &scene("3.0.0", ""));
    write(&dir, "s.xml", &scene("3.0.0", r#"<include filename="../other.xml"/>"#));
    let e = read(&dir, "s.xml", &Options::default()).unwrap_err();
    assert!(
        e.message.contains("outside the scene's folder") && e.help.as_deref().unwrap().contains("--allow-outside"),
        "{e}"
    );
    read(&dir, "s.xml", &Options { allow_outside: true, ..Default::default() }).unwrap();
    // <path> folders are searched for files, and must be inside too.
    write(&dir, "s.xml", &scene("3.0.0", r#"<path value=".."/>"#));
    assert!(read(&dir, "s.xml", &Options::default()).is_err());
}

// ----------------------------------------------------------------------------------------------
// Sensor, film, sampler, integrator

fn camera(sensor_body: &str, w: u32, h: u32) -> Imported {
    read_ok(
        "camera",
        &format!(
            r#"<sensor type="perspective">{sensor_body}<film type="hdrfilm"><integer name="width" value="{w}"/><integer name="height" value="{h}"/><rfilter type="box"/></film></sensor>"#
        ),
    )
}

#[test]
fn fields_of_view_along_every_axis_become_vertical() {
    let t = |deg: f64| (deg.to_radians() / 2.0).tan();
    let fov_y = |i: &Imported| t(f64::from(i.desc.camera.fov_y));
    // Along x on a 2:1 image: tan(fy/2) = tan(fx/2)/2.
    assert!((fov_y(&camera(r#"<float name="fov" value="60"/>"#, 200, 100)) - t(60.0) / 2.0).abs() < 1e-6);
    assert!(
        (fov_y(&camera(r#"<float name="fov" value="60"/><string name="fov_axis" value="y"/>"#, 200, 100)) - t(60.0))
            .abs()
            < 1e-6
    );
    // `smaller` is y on a landscape image, x on a portrait one.
    assert!(
        (fov_y(&camera(r#"<float name="fov" value="40"/><string name="fov_axis" value="smaller"/>"#, 200, 100))
            - t(40.0))
        .abs()
            < 1e-6
    );
    assert!(
        (fov_y(&camera(r#"<float name="fov" value="40"/><string name="fov_axis" value="smaller"/>"#, 100, 200))
            - 2.0 * t(40.0))
        .abs()
            < 1e-6
    );
    // Diagonal: the half-diagonal's tangent splits as the image's sides.
    let d = fov_y(&camera(r#"<float name="fov" value="50"/><string name="fov_axis" value="diagonal"/>"#, 300, 400));
    assert!((d - t(50.0) * 400.0 / 500.0).abs() < 1e-6, "{d}");
    // A 50 mm lens on 35 mm film: the diagonal of 36 × 24 mm at 50 mm.
    let f = fov_y(&camera(r#"<string name="focal_length" value="50mm"/>"#, 300, 200));
    let half_diagonal = (36.0f64.hypot(24.0)) / 2.0 / 50.0;
    assert!((f - half_diagonal * 200.0 / 300f64.hypot(200.0)).abs() < 1e-6, "{f}");
    let e = read_err(
        "both-fovs",
        r#"<sensor type="perspective"><float name="fov" value="30"/><string name="focal_length" value="35mm"/></sensor>"#,
    );
    assert!(e.message.contains("both"), "{e}");
    let e = read_err(
        "mirrored",
        r#"<sensor type="perspective"><transform name="to_world"><scale x="-1"/></transform></sensor>"#,
    );
    assert!(e.message.contains("mirrors the image"), "{e}");
}

#[test]
fn samplers_films_and_integrators_map() {
    let i = read_ok(
        "render",
        r#"<integrator type="path"><integer name="max_depth" value="6"/><integer name="rr_depth" value="3"/></integrator>
           <sensor type="perspective"><sampler type="ldsampler"><integer name="sample_count" value="64"/><integer name="seed" value="9"/></sampler>
           <film type="hdrfilm"><integer name="width" value="32"/><integer name="height" value="24"/></film></sensor>"#,
    );
    // Mitsuba's max_depth counts the camera segment: 6 is 5 bounces in reflet.
    assert_eq!(
        i.desc.render.integrator,
        IntegratorDesc::Path { max_depth: 5, rr_depth: 3, strategy: StrategyDesc::Mis, clamp_biased: None }
    );
    assert_eq!((i.desc.render.sampler, i.desc.render.spp, i.desc.render.seed), (SamplerDesc::Sobol, 64, 9));
    assert_eq!((i.desc.render.width, i.desc.render.height), (32, 24));
    assert_eq!(i.desc.render.filter, PixelFilterDesc::Gaussian { stddev: 0.5 }, "Mitsuba's default filter");
    // Mitsuba's direct integrator with several emitter samples over-weights delta lights: said, not copied.
    let direct = read_ok(
        "direct",
        r#"<integrator type="direct"><integer name="emitter_samples" value="4"/><integer name="bsdf_samples" value="0"/></integrator>"#,
    );
    assert_eq!(
        direct.desc.render.integrator,
        IntegratorDesc::Path { max_depth: 1, rr_depth: 5, strategy: StrategyDesc::Light, clamp_biased: None }
    );
    assert!(
        direct.warnings.iter().any(|w| w.contains("4 times brighter than the physical one")),
        "{:?}",
        direct.warnings
    );
    let film = |rfilter: &str| {
        read_ok("rfilter", &format!(r#"<sensor type="perspective"><film type="hdrfilm">{rfilter}</film></sensor>"#))
    };
    assert_eq!(film(r#"<rfilter type="box"/>"#).desc.render.filter, PixelFilterDesc::Box);
    assert_eq!(
        film(r#"<rfilter type="tent"><float name="radius" value="1.5"/></rfilter>"#).desc.render.filter,
        PixelFilterDesc::Tent { radius: 1.5 }
    );
    assert_eq!(
        film(r#"<rfilter type="gaussian"><float name="stddev" value="0.3"/></rfilter>"#).desc.render.filter,
        PixelFilterDesc::Gaussian { stddev: 0.3 }
    );
    let mitchell = film(r#"<rfilter type="mitchell"/>"#);
    assert_eq!(mitchell.desc.render.filter, PixelFilterDesc::Gaussian { stddev: 0.5 });
    assert!(
        mitchell.warnings.iter().any(|w| w.contains("mitchell pixel filter becomes a Gaussian")),
        "{:?}",
        mitchell.warnings
    );
    let unbounded = read_ok("infinite", r#"<integrator type="path"/>"#);
    assert!(matches!(unbounded.desc.render.integrator, IntegratorDesc::Path { max_depth: 1024, .. }));
    let direct =
        read_ok("direct", r#"<integrator type="direct"><integer name="bsdf_samples" value="0"/></integrator>"#);
    assert_eq!(
        direct.desc.render.integrator,
        IntegratorDesc::Path { max_depth: 1, rr_depth: 5, strategy: StrategyDesc::Light, clamp_biased: None }
    );
    let aov = read_ok(
        "aov",
        r#"<integrator type="aov"><string name="aovs" value="dd.y:depth,nn:sh_normal,a:albedo"/><integrator type="path"/></integrator>"#,
    );
    assert_eq!(aov.aovs, ["depth", "normal", "albedo"]);
    // Mitsuba's test scenes wrap their integrator in `moment`: the image is the nested one's.
    let moment = read_ok(
        "moment",
        r#"<integrator type="moment"><integrator type="path"><integer name="max_depth" value="3"/></integrator></integrator>"#,
    );
    assert_eq!(
        moment.desc.render.integrator,
        IntegratorDesc::Path { max_depth: 2, rr_depth: 5, strategy: StrategyDesc::Mis, clamp_biased: None }
    );
    assert!(moment.warnings.iter().any(|w| w.contains("second-moment AOVs")), "{:?}", moment.warnings);
    let e = read_err("moment-empty", r#"<integrator type="moment"/>"#);
    assert!(e.message.contains("no nested integrator"), "{e}");
    let e = read_err("depth-one", r#"<integrator type="path"><integer name="max_depth" value="1"/></integrator>"#);
    assert!(e.message.contains("max_depth = 1"), "{e}");
}

// ----------------------------------------------------------------------------------------------
// BSDFs

#[test]
fn bsdfs_map_to_reflet_models() {
    let m = |bsdf: &str| {
        let i = read_ok("bsdf", &sphere_with(bsdf));
        material(&i, 0).clone()
    };
    assert_eq!(
        m(r#"<bsdf type="diffuse"/>"#),
        MaterialDesc::Lambert { reflectance: ColourDesc::constant([0.5; 3]), normal_map: None }
    );
    // twosided is the BSDF itself (reflet's surfaces reflect on both sides).
    assert_eq!(
        m(r#"<bsdf type="twosided"><bsdf type="diffuse"><float name="reflectance" value="0.3"/></bsdf></bsdf>"#),
        MaterialDesc::Lambert { reflectance: ColourDesc::constant([0.3; 3]), normal_map: None }
    );
    // roughconductor: α = r², eta and k as given, single scattering like Mitsuba's.
    match m(
        r#"<bsdf type="roughconductor"><string name="distribution" value="ggx"/><float name="alpha" value="0.09"/><rgb name="eta" value="0.2, 0.9, 1.1"/><rgb name="k" value="3.9, 2.4, 2.1"/></bsdf>"#,
    ) {
        MaterialDesc::Conductor {
            roughness: Some(ScalarDesc::Constant(r)),
            eta: Some(eta),
            k: Some(k),
            multiscatter: false,
            ..
        } => {
            assert!((r - 0.3).abs() < 1e-6);
            assert_eq!((eta.0, k.0), ([0.2, 0.9, 1.1], [3.9, 2.4, 2.1]));
        }
        other => panic!("{other:?}"),
    }
    match m(
        r#"<bsdf type="roughconductor"><string name="distribution" value="ggx"/><float name="alpha_u" value="0.04"/><float name="alpha_v" value="0.25"/></bsdf>"#,
    ) {
        MaterialDesc::Conductor {
            roughness: None,
            roughness_u: Some(ScalarDesc::Constant(u)),
            roughness_v: Some(ScalarDesc::Constant(v)),
            ..
        } => {
            assert!((u - 0.2).abs() < 1e-6 && (v - 0.5).abs() < 1e-6);
        }
        other => panic!("{other:?}"),
    }
    // Named conductors carry Mitsuba's RGB indices; "none" is a mirror.
    match m(r#"<bsdf type="roughconductor"><string name="material" value="Au"/></bsdf>"#) {
        MaterialDesc::Conductor { eta: Some(eta), .. } => assert_eq!(eta.0, mitsuba::conductor("Au").unwrap().0),
        other => panic!("{other:?}"),
    }
    assert_eq!(
        m(r#"<bsdf type="conductor"/>"#),
        MaterialDesc::Mirror { reflectance: ColourDesc::constant([1.0; 3]), normal_map: None }
    );
    assert_eq!(
        m(r#"<bsdf type="conductor"><rgb name="specular_reflectance" value="0.7"/></bsdf>"#),
        MaterialDesc::Mirror { reflectance: ColourDesc::constant([0.7; 3]), normal_map: None }
    );
    // Dielectrics: named indices, the ratio interior / exterior.
    match m(
        r#"<bsdf type="dielectric"><string name="int_ior" value="water"/><string name="ext_ior" value="vacuum"/></bsdf>"#,
    ) {
        MaterialDesc::Glass { ior, .. } => assert!((ior - 1.333).abs() < 1e-6),
        other => panic!("{other:?}"),
    }
    match m(r#"<bsdf type="dielectric"/>"#) {
        MaterialDesc::Glass { ior, .. } => assert!((ior - 1.5046 / 1.000277).abs() < 1e-5, "bk7 in air"),
        other => panic!("{other:?}"),
    }
    // Plastics become rough-plastic.
    match m(
        r#"<bsdf type="roughplastic"><string name="distribution" value="ggx"/><float name="alpha" value="0.16"/><rgb name="diffuse_reflectance" value="0.1, 0.2, 0.3"/></bsdf>"#,
    ) {
        MaterialDesc::RoughPlastic { diffuse, roughness: ScalarDesc::Constant(r), ior, .. } => {
            assert_eq!(diffuse, ColourDesc::constant([0.1, 0.2, 0.3]));
            assert!((r - 0.4).abs() < 1e-6 && (ior - 1.49 / 1.000277).abs() < 1e-5);
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        m(r#"<bsdf type="plastic"/>"#),
        MaterialDesc::RoughPlastic { roughness: ScalarDesc::Constant(0.0), .. }
    ));
    // principled → metal-rough.
    match m(
        r#"<bsdf type="principled"><rgb name="base_color" value="0.8, 0.6, 0.2"/><float name="metallic" value="1"/><float name="roughness" value="0.3"/></bsdf>"#,
    ) {
        MaterialDesc::MetalRough {
            base_color,
            metallic: ScalarDesc::Constant(1.0),
            roughness: ScalarDesc::Constant(r),
            multiscatter: false,
            ..
        } => {
            assert_eq!(base_color, ColourDesc::constant([0.8, 0.6, 0.2]));
            assert!((r - 0.3).abs() < 1e-6);
        }
        other => panic!("{other:?}"),
    }
    let e = read_err("sheen", &sphere_with(r#"<bsdf type="principled"><float name="sheen" value="0.5"/></bsdf>"#));
    assert!(e.message.contains("`sheen`"), "{e}");
    // Spectra: a flat reflectance spectrum is its value (under D65, white stays white).
    match m(r#"<bsdf type="diffuse"><spectrum name="reflectance" value="400:0.5, 700:0.5"/></bsdf>"#) {
        MaterialDesc::Lambert { reflectance: ColourDesc::Constant(c), .. } => {
            assert!(c.0.iter().all(|x| (x - 0.5).abs() < 5e-3), "{c:?}")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn textures_follow_each_shapes_texture_coordinates() {
    let dir = folder("textures");
    write(&dir, "wood.png", "");
    write(&dir, "mesh.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n");
    write(
        &dir,
        "mesh.ply",
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty float u\nproperty float v\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0 0 0\n1 0 0 1 0\n0 1 0 0 1\n3 0 1 2\n",
    );
    let bsdf = r#"<bsdf type="diffuse" id="wood"><texture type="bitmap" name="reflectance"><string name="filename" value="wood.png"/>
        <transform name="to_uv"><scale x="4" y="2"/><translate x="0.5" y="0.25"/></transform></texture></bsdf>"#;
    write(
        &dir,
        "s.xml",
        &scene(
            "3.0.0",
            &format!(
                r#"{bsdf}<shape type="obj"><string name="filename" value="mesh.obj"/><ref id="wood"/></shape>
                <shape type="ply"><string name="filename" value="mesh.ply"/><ref id="wood"/></shape>
                <shape type="rectangle"><ref id="wood"/></shape>"#
            ),
        ),
    );
    let i = read(&dir, "s.xml", &Options::default()).unwrap();
    let texture = |k: usize| match material(&i, k) {
        MaterialDesc::Lambert {
            reflectance: ColourDesc::Texture(TextureDesc::Image { scale, offset, encoding, .. }),
            ..
        } => (scale.0, *offset, *encoding),
        other => panic!("{other:?}"),
    };
    // Mitsuba samples the image's row (from the top) at to_uv(u, v).v; reflet at 1 − its v. The OBJ's v
    // is flipped by Mitsuba's reader: reflet v = 1 − Mitsuba v, so scale 2, offset 1 − 2 − 0.25.
    assert_eq!(texture(0), ([4.0, 2.0], [0.5, -1.25], Some(EncodingDesc::Srgb)));
    // The PLY's and the rectangle's v are Mitsuba's own: scale −2, offset 1 − 0.25.
    assert_eq!(texture(1), ([4.0, -2.0], [0.5, 0.75], Some(EncodingDesc::Srgb)));
    assert_eq!(texture(2), texture(1));
    assert_ne!(i.desc.objects[0].material, i.desc.objects[1].material, "one material per convention");
    assert_eq!(i.desc.objects[1].material, i.desc.objects[2].material);
    // The checkerboard: Mitsuba's color0 where both coordinates fall in the same half, reflet's even.
    let c = read_ok(
        "checker",
        r#"<shape type="rectangle"><bsdf type="diffuse"><texture type="checkerboard" name="reflectance"><rgb name="color0" value="0.2"/><rgb name="color1" value="0.4"/>
           <transform name="to_uv"><scale value="8"/></transform></texture></bsdf></shape>"#,
    );
    match material(&c, 0) {
        MaterialDesc::Lambert {
            reflectance: ColourDesc::Texture(TextureDesc::Checkerboard { even, odd, scale, offset }),
            ..
        } => {
            assert_eq!((even.0, odd.0, scale.0, *offset), ([0.2; 3], [0.4; 3], [8.0, 8.0], [0.0, 0.0]));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn normal_maps_wrap_their_bsdf() {
    let dir = folder("normalmap");
    write(&dir, "n.png", "");
    write(
        &dir,
        "s.xml",
        &scene(
            "3.0.0",
            r#"<shape type="rectangle"><bsdf type="normalmap"><texture name="normalmap" type="bitmap"><boolean name="raw" value="true"/><string name="filename" value="n.png"/></texture>
               <bsdf type="roughconductor"><string name="distribution" value="ggx"/></bsdf></bsdf></shape>"#,
        ),
    );
    let i = read(&dir, "s.xml", &Options::default()).unwrap();
    let map = material(&i, 0).normal_map().expect("a normal map");
    assert_eq!((map.file.as_str(), map.scale.0, map.offset), ("n.png", [1.0, -1.0], [0.0, 1.0]));
}

// ----------------------------------------------------------------------------------------------
// Emitters

#[test]
fn emitters_map_to_lights_and_emission() {
    let i = read_ok(
        "emitters",
        r#"<emitter type="point"><point name="position" x="1" y="2" z="3"/><rgb name="intensity" value="5"/></emitter>
           <emitter type="spot"><transform name="to_world"><lookat origin="0,1,0" target="0,0,0"/></transform><float name="cutoff_angle" value="40"/><rgb name="intensity" value="2"/></emitter>
           <emitter type="directional"><vector name="direction" x="0" y="-1" z="0"/><rgb name="irradiance" value="3"/></emitter>
           <emitter type="constant"><rgb name="radiance" value="0.25"/></emitter>
           <shape type="rectangle"><emitter type="area"><rgb name="radiance" value="10, 9, 8"/></emitter></shape>"#,
    );
    assert_eq!(i.desc.lights[0], LightDesc::Point { position: [1.0, 2.0, 3.0], intensity: RgbDesc([5.0; 3]) });
    match &i.desc.lights[1] {
        LightDesc::Spot { position, direction, inner_angle, outer_angle, .. } => {
            assert_eq!(*position, [0.0, 1.0, 0.0]);
            assert!((direction[1] + 1.0).abs() < 1e-6);
            assert_eq!((*inner_angle, *outer_angle), (30.0, 40.0), "beam_width defaults to 3/4 of the cutoff");
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(i.desc.lights[2], LightDesc::Directional { direction: [0.0, -1.0, 0.0], irradiance: RgbDesc([3.0; 3]) });
    assert!(matches!(&i.desc.lights[3], LightDesc::Environment { radiance: Some(RgbDesc([0.25, 0.25, 0.25])), .. }));
    assert_eq!(i.desc.objects[0].emission, Some(RgbDesc([10.0, 9.0, 8.0])));
    // An emitted flat spectrum is not grey in sRGB: the sRGB of XYZ (1, 1, 1), as in Mitsuba's RGB mode.
    let s = read_ok("flat-light", r#"<emitter type="point"><spectrum name="intensity" value="2"/></emitter>"#);
    match &s.desc.lights[0] {
        LightDesc::Point { intensity, .. } => {
            let expected = mitsuba::spectrum::xyz_to_srgb([2.0; 3]);
            assert!(intensity.0.iter().zip(expected).all(|(a, b)| (f64::from(*a) - b).abs() < 1e-5), "{intensity:?}");
        }
        other => panic!("{other:?}"),
    }
}

/// Mitsuba's environment map looks along +z at its image's centre, reflet's along −z: reflet's map is
/// Mitsuba's turned half a turn about y, then by the emitter's to_world.
#[test]
fn environment_maps_keep_their_orientation() {
    let dir = folder("envmap");
    write(&dir, "sky.exr", "");
    write(
        &dir,
        "s.xml",
        &scene(
            "3.0.0",
            r#"<emitter type="envmap"><string name="filename" value="sky.exr"/><float name="scale" value="3"/><transform name="to_world"><rotate x="1" angle="90"/></transform></emitter>"#,
        ),
    );
    let i = read(&dir, "s.xml", &Options::default()).unwrap();
    let LightDesc::Environment { file: Some(f), scale, transform: Some(t), .. } = &i.desc.lights[0] else {
        panic!("{:?}", i.desc.lights)
    };
    assert_eq!((f.as_str(), *scale), ("sky.exr", 3.0));
    let m = t.matrix.unwrap();
    // Rx(90°) · Ry(180°): x → −x, y → z, z → y (rows of the matrix).
    let expected = [[-1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]];
    for (r, e) in m.iter().zip(expected) {
        assert!(r.iter().zip(e).all(|(a, b)| (a - b).abs() < 1e-6), "{m:?}");
    }
}

// ----------------------------------------------------------------------------------------------
// Shapes

#[test]
fn analytic_shapes_map_to_reflet_shapes() {
    let i = read_ok(
        "shapes",
        r#"<shape type="sphere"><point name="center" x="1" y="0" z="0"/><float name="radius" value="2"/><transform name="to_world"><scale value="3"/><translate z="1"/></transform></shape>
           <shape type="rectangle"><transform name="to_world"><scale x="2" y="3"/><translate z="5"/></transform></shape>
           <shape type="rectangle"><boolean name="flip_normals" value="true"/></shape>
           <shape type="disk"><transform name="to_world"><scale value="0.5"/><rotate x="1" angle="-90"/></transform></shape>
           <shape type="cube"/>"#,
    );
    let o = &i.desc.objects;
    assert_eq!(o[0].shape, ShapeDesc::Sphere { center: [3.0, 0.0, 1.0], radius: 6.0 });
    assert_eq!(
        o[1].shape,
        ShapeDesc::Quad { corner: [-2.0, -3.0, 5.0], edge_u: [4.0, 0.0, 0.0], edge_v: [0.0, 6.0, 0.0] }
    );
    // Flipped: the edges swap, so edge_u × edge_v points along −z.
    assert_eq!(
        o[2].shape,
        ShapeDesc::Quad { corner: [-1.0, -1.0, 0.0], edge_u: [0.0, 2.0, 0.0], edge_v: [2.0, 0.0, 0.0] }
    );
    match &o[3].shape {
        ShapeDesc::Disk { center, normal, radius } => {
            assert_eq!((*center, *radius), ([0.0; 3], 0.5));
            assert!((normal[1] - 1.0).abs() < 1e-6, "{normal:?}");
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(o.len(), 4 + 12, "a cube is twelve triangles");
    // Every cube triangle faces outward: its normal points away from the centre.
    for t in &o[4..] {
        let ShapeDesc::Triangle { vertices: [a, b, c] } = t.shape else { panic!() };
        let (a, b, c) = (glam::Vec3::from(a), glam::Vec3::from(b), glam::Vec3::from(c));
        assert!((b - a).cross(c - a).dot((a + b + c) / 3.0) > 0.0);
    }
}

/// Mitsuba's cylinder keeps its own parameters and its `to_world` (composed after them, as Mitsuba
/// composes to_world · translate(p0) · frame · scale(r, r, length)); defaults are Mitsuba's; a radius
/// ≤ 0 or p0 = p1 is refused where it is written.
#[test]
fn cylinders_map_to_reflet_cylinders() {
    let i = read_ok(
        "cylinder",
        r#"<shape type="cylinder"/>
           <shape type="cylinder"><point name="p0" x="1" y="2" z="3"/><point name="p1" x="1" y="2" z="5"/><float name="radius" value="0.5"/>
             <boolean name="flip_normals" value="true"/><transform name="to_world"><scale value="2"/><translate x="1"/></transform></shape>"#,
    );
    let o = &i.desc.objects;
    assert_eq!(o[0].shape, ShapeDesc::Cylinder { p0: [0.0; 3], p1: [0.0, 0.0, 1.0], radius: 1.0, flip_normals: false });
    assert_eq!(o[0].transform, None);
    assert_eq!(
        o[1].shape,
        ShapeDesc::Cylinder { p0: [1.0, 2.0, 3.0], p1: [1.0, 2.0, 5.0], radius: 0.5, flip_normals: true }
    );
    // The transform is kept as written (scale 2, then translate x by 1), after the parameters.
    let m = o[1].transform.as_ref().and_then(|t| t.matrix).expect("a matrix");
    assert_eq!(m, [[2.0, 0.0, 0.0, 1.0], [0.0, 2.0, 0.0, 0.0], [0.0, 0.0, 2.0, 0.0], [0.0, 0.0, 0.0, 1.0]]);
    for (body, name, at) in [
        ("<shape type=\"cylinder\">\n  <float name=\"radius\" value=\"0\"/>\n</shape>", "radius is 0", (3, 3)),
        ("<shape type=\"cylinder\">\n  <float name=\"radius\" value=\"-1\"/>\n</shape>", "radius is -1", (3, 3)),
        (
            "<shape type=\"cylinder\">\n  <point name=\"p0\" x=\"0\" y=\"0\" z=\"1\"/>\n</shape>",
            "p0 and p1 are the same point",
            (2, 1),
        ),
        (
            "<shape type=\"cylinder\">\n  <point name=\"p1\" x=\"0\" y=\"0\" z=\"0\"/>\n</shape>",
            "p0 and p1 are the same point",
            (3, 3),
        ),
    ] {
        let e = read_err("cylinder-bad", body);
        assert!(e.message.contains(name) && e.help.is_some(), "{e}");
        assert_eq!(e.location, Some(at), "{e}");
    }
    // A shear across the axis is rendered as the transform says, with a warning that Mitsuba differs.
    let i = read_ok(
        "cylinder-shear",
        r#"<shape type="cylinder"><transform name="to_world"><scale x="2" y="1" z="1"/></transform></shape>"#,
    );
    assert!(i.warnings.iter().any(|w| w.contains("unevenly across its axis")), "{:?}", i.warnings);
}

/// A white-ish diffuse tube (reflectance 0.5) under a constant environment of radiance 1, seen from 1000
/// units by a camera of 0.46° (nearly orthographic): the outside of a tube sees no other part of it, so
/// its pixels are 0.5 and the background's 1, and the fraction of the image it covers is its projected
/// area 2 r · length over the image's (8 × 8 units at that distance) — here r = 1, length 4: 1/8 (the
/// perspective adds ~0.1 %). The tube is the default one scaled by 4 and turned upright by to_world, so a
/// wrong order of p0/p1/radius and to_world changes the area.
#[test]
fn a_mitsuba_cylinder_covers_its_projected_area() {
    let dir = folder("cylinder-render");
    let fov = 2.0 * (4.0f64 / 1000.0).atan().to_degrees();
    write(
        &dir,
        "s.xml",
        &scene(
            "3.0.0",
            &format!(
                r#"<integrator type="direct"/>
               <sensor type="perspective"><float name="fov" value="{fov}"/>
                 <transform name="to_world"><lookat origin="0, 0, 0" target="0, 0, 1" up="0, 1, 0"/></transform>
                 <sampler type="independent"><integer name="sample_count" value="64"/></sampler>
                 <film type="hdrfilm"><integer name="width" value="32"/><integer name="height" value="32"/><rfilter type="box"/></film></sensor>
               <shape type="cylinder"><float name="radius" value="0.25"/>
                 <transform name="to_world"><scale value="4"/><rotate x="1" angle="90"/><translate y="2" z="1000"/></transform>
                 <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf></shape>
               <emitter type="constant"><rgb name="radiance" value="1"/></emitter>"#
            ),
        ),
    );
    let (scene, settings, _) =
        mitsuba::load_file(&dir.join("s.xml"), &Default::default(), &Options::default()).unwrap();
    let mut film = reflet::Film::new(settings.width, settings.height);
    reflet::render::render(&scene, &settings, &mut film, &|_| {}, &std::sync::atomic::AtomicBool::new(false));
    let mut mean = 0.0;
    for y in 0..32 {
        for x in 0..32 {
            mean += f64::from(film.pixel(x, y).x) / 1024.0;
        }
    }
    // mean = 1 − f (1 − 0.5).
    let covered = (1.0 - mean) / 0.5;
    assert!((covered - 0.125).abs() < 0.002, "the tube covers {covered} of the image, against 1/8");
    // Its pixels in the middle column are the tube's 0.5 (its outside sees the whole sky), those beside it 1.
    assert!(
        (film.pixel(16, 16).x - 0.5).abs() < 0.05 && (film.pixel(16, 2).x - 1.0).abs() < 1e-3,
        "{:?}",
        film.pixel(16, 16)
    );
}

#[test]
fn instances_place_their_group() {
    let i = read_ok(
        "instances",
        r#"<shape type="shapegroup" id="pair"><shape type="sphere"><point name="center" x="1" y="0" z="0"/></shape><shape type="sphere"/></shape>
           <shape type="instance"><ref id="pair"/><transform name="to_world"><translate y="5"/></transform></shape>
           <shape type="instance"><ref id="pair"/><transform name="to_world"><translate y="-5"/></transform></shape>"#,
    );
    let centres: Vec<[f32; 3]> = i
        .desc
        .objects
        .iter()
        .map(|o| match o.shape {
            ShapeDesc::Sphere { center, .. } => center,
            _ => panic!(),
        })
        .collect();
    assert_eq!(centres, [[1.0, 5.0, 0.0], [0.0, 5.0, 0.0], [1.0, -5.0, 0.0], [0.0, -5.0, 0.0]]);
}

#[test]
fn mesh_files_keep_their_options_and_serialized_meshes_load() {
    let dir = folder("meshes");
    let quad = |z: f32| reflet::geometry::MeshData {
        positions: vec![glam::Vec3::new(0.0, 0.0, z), glam::Vec3::new(1.0, 0.0, z), glam::Vec3::new(1.0, 1.0, z)],
        normals: Vec::new(),
        uvs: Vec::new(),
        indices: vec![[0, 1, 2]],
    };
    std::fs::write(dir.join("m.serialized"), serialized::write(&[("a", &quad(0.0)), ("b", &quad(2.0))], 4)).unwrap();
    write(
        &dir,
        "s.xml",
        &scene(
            "3.0.0",
            r#"<shape type="serialized"><string name="filename" value="m.serialized"/><integer name="shape_index" value="1"/><boolean name="face_normals" value="true"/></shape>
               <shape type="serialized"><string name="filename" value="m.serialized"/><boolean name="flip_normals" value="true"/></shape>"#,
        ),
    );
    let i = read(&dir, "s.xml", &Options::default()).unwrap();
    assert_eq!(
        i.desc.objects[0].shape,
        ShapeDesc::Mesh {
            file: "m.serialized".into(),
            index: Some(1),
            normals: MeshNormalsDesc::Flat,
            flip_normals: false
        }
    );
    assert_eq!(
        i.desc.objects[1].shape,
        ShapeDesc::Mesh {
            file: "m.serialized".into(),
            index: Some(0),
            normals: MeshNormalsDesc::Smooth,
            flip_normals: true
        }
    );
    // It builds: the index picks the mesh (its triangle at z = 2).
    let (built, _, _) = mitsuba::load_file(&dir.join("s.xml"), &Default::default(), &Options::default()).unwrap();
    let bounds = built.objects[0].bounds().unwrap();
    assert_eq!(bounds.min.z, 2.0);
    // A shape index past the file's meshes is refused, with the count.
    write(
        &dir,
        "t.xml",
        &scene(
            "3.0.0",
            r#"<shape type="serialized"><string name="filename" value="m.serialized"/><integer name="shape_index" value="2"/></shape>"#,
        ),
    );
    let e = mitsuba::load_file(&dir.join("t.xml"), &Default::default(), &Options::default()).err().unwrap();
    assert!(e.message.contains("holds 2 mesh(es)"), "{e}");
    // A truncated serialized file names its shape.
    let bytes = serialized::write(&[("a", &quad(0.0))], 4);
    std::fs::write(dir.join("m.serialized"), &bytes[..bytes.len() / 2]).unwrap();
    let e = mitsuba::load_file(&dir.join("s.xml"), &Default::default(), &Options::default()).err().unwrap();
    assert!(e.message.contains("m.serialized"), "{e}");
    let missing = read_err("no-file", r#"<shape type="ply"><string name="filename" value="nothere.ply"/></shape>"#);
    assert!(missing.message.contains("`nothere.ply` does not exist") && missing.location == Some((2, 19)), "{missing}");
}

// ----------------------------------------------------------------------------------------------
// A render

/// A diffuse sphere of reflectance 0.5 and radius 1 at distance 3 in front of a Mitsuba camera, lit by a
/// point light of 60 W/sr 1 behind the camera: the centre pixel is ρ/π · I / d² with d = 3 (the sphere's
/// nearest point faces the light), through Mitsuba's camera conventions (look-at, fov along x) and units.
#[test]
fn a_mitsuba_scene_renders_its_closed_form() {
    let dir = folder("render");
    write(
        &dir,
        "s.xml",
        &scene(
            "3.0.0",
            r#"<integrator type="direct"/>
               <sensor type="perspective"><float name="fov" value="40"/>
                 <transform name="to_world"><lookat origin="0, 0, 0" target="0, 0, 1" up="0, 1, 0"/></transform>
                 <sampler type="independent"><integer name="sample_count" value="4"/></sampler>
                 <film type="hdrfilm"><integer name="width" value="9"/><integer name="height" value="9"/><rfilter type="box"/></film></sensor>
               <shape type="sphere"><point name="center" x="0" y="0" z="3"/><bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf></shape>
               <emitter type="point"><point name="position" x="0" y="0" z="-1"/><rgb name="intensity" value="60"/></emitter>"#,
        ),
    );
    let (scene, settings, _) =
        mitsuba::load_file(&dir.join("s.xml"), &Default::default(), &Options::default()).unwrap();
    let mut film = reflet::Film::new(settings.width, settings.height);
    reflet::render::render(&scene, &settings, &mut film, &|_| {}, &std::sync::atomic::AtomicBool::new(false));
    let centre = film.pixel(4, 4);
    let expected = 0.5 / std::f32::consts::PI * 60.0 / 9.0;
    assert!((centre.x - expected).abs() < 0.01 * expected, "{centre:?} against {expected}");
}

/// Each pixel filter blurs an edge as its profile says: the camera looks at the edge of an emitting
/// half-plane (radiance 1) along a pixel boundary, so a column whose centre lies d pixels from the edge
/// receives the filter's mass beyond d: for a tent of radius 1, (1 − d)²/2 (0.125 at d = 0.5, 0 from
/// d = 1); for Mitsuba's Gaussian its tail integrated numerically; for the box, 0 or 1.
#[test]
fn pixel_filters_blur_an_edge_by_their_profile() {
    let tail = |profile: &dyn Fn(f64) -> f64, r: f64, d: f64| {
        let steps = 20_000;
        let integral = |a: f64, b: f64| {
            (0..steps).map(|k| profile(a + (b - a) * (k as f64 + 0.5) / steps as f64)).sum::<f64>() * (b - a)
                / steps as f64
        };
        if d >= r { 0.0 } else { integral(d, r) / integral(-r, r) }
    };
    let tent = |x: f64| (1.0 - x.abs()).max(0.0);
    let gauss = |x: f64| ((-x * x / (2.0 * 0.25)).exp() - (-8.0f64).exp()).max(0.0);
    let cases: [(&str, [f64; 2]); 3] = [
        (r#"<rfilter type="box"/>"#, [0.0, 0.0]),
        (r#"<rfilter type="tent"/>"#, [tail(&tent, 1.0, 0.5), tail(&tent, 1.0, 1.5)]),
        (r#"<rfilter type="gaussian"/>"#, [tail(&gauss, 2.0, 0.5), tail(&gauss, 2.0, 1.5)]),
    ];
    assert!((cases[1].1[0] - 0.125).abs() < 1e-6, "the tent's tail by hand");
    for (rfilter, [near, far]) in cases {
        let dir = folder("edge");
        write(
            &dir,
            "s.xml",
            &scene(
                "3.0.0",
                &format!(
                    r#"<integrator type="direct"/>
                   <sensor type="perspective"><float name="fov" value="10"/>
                     <transform name="to_world"><lookat origin="0, 0, 0" target="0, 0, 1" up="0, 1, 0"/></transform>
                     <sampler type="ldsampler"><integer name="sample_count" value="4096"/></sampler>
                     <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="2"/>{rfilter}</film></sensor>
                   <shape type="rectangle"><transform name="to_world"><rotate y="1" angle="180"/><scale value="50"/><translate x="50" z="5"/></transform>
                     <emitter type="area"><rgb name="radiance" value="1"/></emitter></shape>"#
                ),
            ),
        );
        let (scene, settings, _) =
            mitsuba::load_file(&dir.join("s.xml"), &Default::default(), &Options::default()).unwrap();
        let mut film = reflet::Film::new(settings.width, settings.height);
        reflet::render::render(&scene, &settings, &mut film, &|_| {}, &std::sync::atomic::AtomicBool::new(false));
        let column = |x: u32| f64::from(film.pixel(x, 0).x + film.pixel(x, 1).x) / 2.0;
        // Which side the half-plane is on (Mitsuba's +x is the image's left).
        let lit = |x: u32| if column(0) > 0.5 { x } else { 7 - x };
        let expected = [(lit(0), 1.0), (lit(2), 1.0 - far), (lit(3), 1.0 - near), (lit(4), near), (lit(5), far)];
        for (x, want) in expected {
            assert!((column(x) - want).abs() < 0.01, "{rfilter}: column {x} is {} against {want}", column(x));
        }
    }
}

/// The library's loaders (`load::read_file`, `load_file`, `EditableScene::load_file`, what Python's
/// `reflet.load` calls) read Mitsuba scenes as the CLI does, strictly, with the reader's warnings first.
#[test]
fn the_library_loaders_read_mitsuba_scenes() {
    let dir = folder("loaders");
    let body = r#"<sensor type="perspective"><film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="8"/></film></sensor>
                  <shape type="sphere"><point name="center" x="0" y="0" z="5"/><bsdf type="plastic"/></shape><emitter type="constant"/>"#;
    let path = write(&dir, "s.xml", &scene("3.0.0", body));
    let parsed = reflet::scene::load::read_file(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(parsed.desc, mitsuba::read_file(&path, &Options::default()).unwrap().desc);
    let editable = reflet::scene::params::EditableScene::load_file(&path, &Default::default()).unwrap();
    assert_eq!((editable.desc().render.width, editable.desc().render.height), (16, 8));
    let (built, _) = reflet::scene::load_file(&path, &Default::default()).unwrap();
    assert!(built.warnings.iter().any(|w| w.contains("plastic becomes")), "{:?}", built.warnings);
    // Strict: what reflet cannot render is refused, located in the XML.
    let refused = write(&dir, "r.xml", &scene("3.0.0", r#"<shape type="sdfgrid"/>"#));
    let e = reflet::scene::load::read_file(&refused).expect_err("an SDF grid is refused");
    assert!(e.to_string().contains("r.xml:2:1") && e.message.contains("sdfgrid"), "{e}");
}

/// Every file a Mitsuba scene reads is among `Scene::inputs`, as a TOML scene's are (so that no output
/// replaces one): the scene, its `<include>`s (nested), its meshes and its textures, through the CLI's
/// loader (`mitsuba::load_file`) and the library's (`load_file`, `EditableScene::load_file`).
#[test]
fn included_files_meshes_and_textures_are_the_scenes_inputs() {
    let dir = folder("inputs");
    let mut png = Vec::new();
    image::ImageEncoder::write_image(
        image::codecs::png::PngEncoder::new(&mut png),
        &[128u8; 4],
        2,
        2,
        image::ExtendedColorType::L8,
    )
    .unwrap();
    std::fs::write(dir.join("wood.png"), png).unwrap();
    write(&dir, "mesh.obj", "v 0 0 5\nv 1 0 5\nv 0 1 5\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n");
    let bsdf = r#"<bsdf type="diffuse" id="wood"><texture type="bitmap" name="reflectance"><string name="filename" value="wood.png"/></texture></bsdf>"#;
    write(&dir, "parts/materials.xml", &scene("3.0.0", bsdf));
    write(&dir, "parts/all.xml", &scene("3.0.0", r#"<include filename="materials.xml"/>"#));
    let body = r#"<sensor type="perspective"><film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="8"/></film></sensor>
                  <include filename="parts/all.xml"/>
                  <shape type="obj"><string name="filename" value="mesh.obj"/><ref id="wood"/></shape><emitter type="constant"/>"#;
    let path = write(&dir, "s.xml", &scene("3.0.0", body));
    let names = |scene: &reflet::Scene| {
        let mut names: Vec<String> = scene
            .inputs
            .iter()
            .map(|id| id.path.strip_prefix(&dir).unwrap_or(&id.path).display().to_string())
            .collect();
        names.sort();
        names
    };
    let want = ["mesh.obj", "parts/all.xml", "parts/materials.xml", "s.xml", "wood.png"];
    let (cli, _, _) = mitsuba::load_file(&path, &Default::default(), &Options::default()).unwrap();
    assert_eq!(names(&cli), want);
    let (library, _) = reflet::scene::load_file(&path, &Default::default()).unwrap();
    assert_eq!(names(&library), want);
    let editable = reflet::scene::params::EditableScene::load_file(&path, &Default::default()).unwrap();
    assert_eq!(names(editable.scene()), want);
    // Each is the file itself (device and inode), whatever name it was read by.
    for id in &cli.inputs {
        assert!(id.same_file(&reflet::io::FileId::of_path(&id.path).unwrap()), "{}", id.path.display());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

// ----------------------------------------------------------------------------------------------
// Writing Mitsuba XML, and reading it back

/// A reflet scene written as Mitsuba XML and read back is the same scene, for the features both
/// renderers have: the Cornell box (quads, spheres, Lambert walls, gold, the quad light, the path
/// tracer), plus a disk, glass, a mirror, a point and a directional light.
#[test]
fn toml_to_xml_to_toml_keeps_the_scene() {
    let dir = folder("round-trip");
    let cornell =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/cornell.toml")).unwrap();
    let extra = r#"
[materials.glass]
type = "glass"
ior = 1.33

[materials.mirror]
type = "mirror"
reflectance = 0.9

[[objects]]
shape = { type = "disk", center = [0, 0.5, 0.5], normal = [0, 1, 1], radius = 0.2 }
material = "glass"

[[objects]]
shape = { type = "sphere", center = [0.5, 1.5, 0], radius = 0.1 }
material = "mirror"

[materials.front]
type = "lambert"
reflectance = 0.4
sides = "front"

[[objects]]
shape = { type = "cylinder", p0 = [0, 0, 0], p1 = [0, 0.5, 0], radius = 0.1, flip_normals = true }
material = "front"
transform = { translate = [0.3, 0, 0.2] }

[[lights]]
type = "point"
position = [0, 1.9, 0]
intensity = [1, 2, 3]

[[lights]]
type = "directional"
direction = [0, -1, 0.5]
irradiance = 0.5
"#;
    let original =
        reflet::scene::load::parse("cornell.toml", &format!("{cornell}{extra}"), reflet::scene::SceneFormat::Toml)
            .unwrap();
    let exported = reflet::scene::export::mitsuba::to_xml(&original, "cornell");
    write(&dir, "cornell.xml", &exported.xml);
    let back = read(&dir, "cornell.xml", &Options::default()).unwrap_or_else(|e| panic!("{e}\n{}", exported.xml)).desc;
    let (a, b) = (&original, &back);
    assert_eq!((b.render.width, b.render.height, b.render.spp), (a.render.width, a.render.height, a.render.spp));
    assert_eq!(b.render.integrator, a.render.integrator);
    assert!((b.camera.fov_y - a.camera.fov_y).abs() < 1e-4);
    let close = |x: [f32; 3], y: [f32; 3]| x.iter().zip(y).all(|(p, q)| (p - q).abs() < 1e-4);
    assert!(close(b.camera.position, a.camera.position));
    // Materials keep their names and models; the gold's metal becomes its η and κ.
    for name in ["white", "red", "green", "glass", "mirror", "front"] {
        assert_eq!(b.materials[name].model, a.materials[name].model, "{name}");
        // Two-sided materials are wrapped in twosided, front-only ones are not, and read back so.
        assert_eq!(b.materials[name].sides, a.materials[name].sides, "{name}");
    }
    assert_eq!(b.materials["front"].sides, SidesDesc::Front);
    assert!(exported.xml.contains("<bsdf type=\"twosided\" id=\"white\">"), "{}", exported.xml);
    match (&a.materials["gold"].model, &b.materials["gold"].model) {
        (
            MaterialDesc::Conductor { roughness: Some(ra), .. },
            MaterialDesc::Conductor { roughness: Some(rb), eta: Some(eta), multiscatter: false, .. },
        ) => {
            assert!((ra.as_constant().unwrap() - rb.as_constant().unwrap()).abs() < 1e-6);
            assert_eq!(eta.0, reflet::bsdf::fresnel::metal("gold").unwrap().eta.to_array());
        }
        other => panic!("{other:?}"),
    }
    // Objects in order, each shape the same; then the quad light as an emitting quad.
    for (k, o) in a.objects.iter().enumerate() {
        let p = &b.objects[k];
        assert_eq!(p.material, o.material, "object {k}");
        match (&o.shape, &p.shape) {
            (
                ShapeDesc::Quad { corner: c0, edge_u: u0, edge_v: v0 },
                ShapeDesc::Quad { corner: c1, edge_u: u1, edge_v: v1 },
            ) => {
                assert!(close(*c0, *c1) && close(*u0, *u1) && close(*v0, *v1), "object {k}: {o:?} against {p:?}");
            }
            (ShapeDesc::Sphere { center: c0, radius: r0 }, ShapeDesc::Sphere { center: c1, radius: r1 }) => {
                assert!(close(*c0, *c1) && (r0 - r1).abs() < 1e-6);
            }
            (
                ShapeDesc::Disk { center: c0, normal: n0, radius: r0 },
                ShapeDesc::Disk { center: c1, normal: n1, radius: r1 },
            ) => {
                let n0 = glam::Vec3::from(*n0).normalize().to_array();
                assert!(close(*c0, *c1) && close(n0, *n1) && (r0 - r1).abs() < 1e-5, "{o:?} against {p:?}");
            }
            (ShapeDesc::Cylinder { .. }, ShapeDesc::Cylinder { .. }) => {
                // Written as Mitsuba's cylinder with the same parameters, placed by the same transform.
                assert_eq!(p.shape, o.shape);
                let m = p.transform.as_ref().and_then(|t| t.matrix).expect("the transform, as a matrix");
                assert_eq!([m[0][3], m[1][3], m[2][3]], [0.3, 0.0, 0.2], "{m:?}");
            }
            other => panic!("object {k}: {other:?}"),
        }
    }
    let LightDesc::Quad { corner, edge_u, edge_v, radiance: Some(radiance), .. } = &a.lights[0] else { panic!() };
    let light = &b.objects[a.objects.len()];
    assert_eq!(light.emission, Some(*radiance));
    let ShapeDesc::Quad { corner: c, edge_u: u, edge_v: v } = light.shape else { panic!("{light:?}") };
    assert!(close(c, *corner) && close(u, *edge_u) && close(v, *edge_v));
    assert_eq!(b.lights[0], a.lights[1]);
    let (
        LightDesc::Directional { direction: d0, irradiance: e0 },
        LightDesc::Directional { direction: d1, irradiance: e1 },
    ) = (&a.lights[2], &b.lights[1])
    else {
        panic!()
    };
    assert!(close(*d0, *d1) && e0 == e1);
    assert!(
        exported.notes.is_empty() || exported.notes.iter().all(|n| !n.contains("left out")),
        "{:?}",
        exported.notes
    );
}

/// The seed's figures use what Mitsuba has no equivalent for (an infinite plane, a background that lights
/// nothing); the writer says so and writes the nearest scene.
#[test]
fn what_mitsuba_cannot_express_is_reported() {
    let fig1 =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/seed/fig1-lambert.toml"))
            .unwrap();
    let desc = reflet::scene::load::parse("fig1.toml", &fig1, reflet::scene::SceneFormat::Toml).unwrap();
    let exported = reflet::scene::export::mitsuba::to_xml(&desc, "fig1");
    let notes = exported.notes.join("\n");
    assert!(notes.contains("infinite plane") && notes.contains("composite"), "{notes}");
    assert!(exported.xml.contains("pixel_format\" value=\"rgba\""));
    let dir = folder("fig1");
    write(&dir, "fig1.xml", &exported.xml);
    let back = read(&dir, "fig1.xml", &Options::default()).unwrap().desc;
    assert_eq!(back.objects.len(), 1 + 5, "the sphere, and the plane as five rectangles");
}
