//! `reflet render`, `check` and `convert` on Mitsuba 3 scene files, as a user runs them.

mod common;

use common::{reflet, temp_dir};

const SCENE: &str = r#"<scene version="3.0.0">
    <default name="spp" value="4"/>
    <integrator type="path"><integer name="max_depth" value="3"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world"><lookat origin="0, 0, -4" target="0, 0, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="12"/><rfilter type="box"/></film>
    </sensor>
    <bsdf type="diffuse" id="grey"/>
    <shape type="sphere"><ref id="grey"/></shape>
    <shape type="rectangle">
        <transform name="to_world"><rotate x="1" angle="90"/><translate y="2"/></transform>
        <emitter type="area"><rgb name="radiance" value="5"/></emitter>
    </shape>
</scene>
"#;

#[test]
fn mitsuba_scenes_check_render_and_convert() {
    let dir = temp_dir("run");
    std::fs::write(dir.join("s.xml"), SCENE).unwrap();
    let out = reflet(&["check", "s.xml", "-D", "spp=8"], &dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("16×12, 8 spp, 2 objects"),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let out = reflet(&["render", "s.xml", "-o", "s.png", "--quiet"], &dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(image::open(dir.join("s.png")).unwrap().to_rgb8().dimensions(), (16, 12));
    // XML → TOML renders the same scene; TOML → XML reads back.
    let out = reflet(&["convert", "s.xml", "-o", "s.toml"], &dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let out = reflet(&["render", "s.toml", "-o", "t.png", "--quiet"], &dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(std::fs::read(dir.join("s.png")).unwrap(), std::fs::read(dir.join("t.png")).unwrap(), "the same image");
    let out = reflet(&["convert", "s.toml", "-o", "back.xml"], &dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let out = reflet(&["check", "back.xml"], &dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // convert never writes over its input.
    let out = reflet(&["convert", "s.xml", "-o", "s.xml"], &dir);
    assert_eq!(out.status.code(), Some(2));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn refusals_are_located_and_lenient_renders_the_rest() {
    let dir = temp_dir("refuse");
    let scene = SCENE.replace(r#"<bsdf type="diffuse" id="grey"/>"#, r#"<bsdf type="roughdielectric" id="grey"/>"#);
    std::fs::write(dir.join("s.xml"), scene).unwrap();
    let out = reflet(&["render", "s.xml", "-o", "s.png"], &dir);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.starts_with("error: s.xml:10:5: the rough dielectric") && stderr.lines().count() == 1, "{stderr}");
    assert!(!dir.join("s.png").exists());
    let out = reflet(&["render", "s.xml", "-o", "s.png", "--lenient", "--quiet"], &dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("warning: s.xml:10:5:"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
