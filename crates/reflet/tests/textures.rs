//! Textures end to end: images on quads, OBJ and glTF files rendered against closed forms and against
//! each other (the orientation of (u, v) through every importer), normal maps, the scene hash and the
//! memory estimate. Every image is written here, by the `image` crate, into a temporary folder.

use glam::{Vec2, Vec3};
use reflet::Film;
use reflet::bsdf::{Bsdf, MetalRough};
use reflet::geometry::Tangents;
use reflet::render::render;
use reflet::resources::MemoryEstimate;
use reflet::scene::{Hit, Overrides, SceneFormat, load_str_in};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("reflet-textures-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// IEC 61966-2-1's decoding of an 8-bit value, in f64.
fn srgb(byte: u8) -> f64 {
    let c = f64::from(byte) / 255.0;
    if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
}

/// The four colours of the test texture, by quadrant as seen in the image: top-left, top-right,
/// bottom-left, bottom-right.
const QUADRANTS: [[u8; 3]; 4] = [[230, 30, 30], [30, 230, 30], [30, 30, 230], [200, 200, 200]];

/// A `2n × 2n` PNG whose four `n × n` blocks have the colours of [`QUADRANTS`].
fn blocks(n: u32) -> Vec<u8> {
    let img = image::RgbImage::from_fn(2 * n, 2 * n, |x, y| image::Rgb(QUADRANTS[(2 * (y / n) + x / n) as usize]));
    encode(image::DynamicImage::ImageRgb8(img), image::ImageFormat::Png)
}

fn encode(img: image::DynamicImage, format: image::ImageFormat) -> Vec<u8> {
    let mut bytes = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut bytes), format).unwrap();
    bytes
}

/// A one-texel RGB PNG.
fn texel_png(rgb: [u8; 3]) -> Vec<u8> {
    encode(image::DynamicImage::ImageRgb8(image::RgbImage::from_pixel(1, 1, image::Rgb(rgb))), image::ImageFormat::Png)
}

/// Half the side of the square the camera sees on the quad [−1, 1]² (it stays inside the quad).
const VIEW: f64 = 0.92;

/// An 8 × 8 image looking at the quad z = 0, [−1, 1]², from z = −2, lit by a directional light
/// travelling along `light` with irradiance 2. The quad's corner (1, −1) — the image's bottom left,
/// since looking along +z the image's right is −x — is (u, v) = (0, 0), so the image shows the texture
/// upright and unmirrored. `objects` adds `[[objects]]` and `[materials]` tables.
fn quad_scene(materials_and_objects: &str, light: [f32; 3]) -> String {
    let fov = 2.0 * (VIEW / 2.0).atan().to_degrees();
    format!(
        "[render]\nwidth = 8\nheight = 8\nspp = 4\nsampler = \"independent\"\n\
         [camera]\nposition = [0, 0, -2]\nlook_at = [0, 0, 0]\nfov_y = {fov}\n\
         [[lights]]\ntype = \"directional\"\ndirection = [{}, {}, {}]\nirradiance = 2\n{materials_and_objects}",
        light[0], light[1], light[2]
    )
}

const QUAD: &str = "shape = { type = \"quad\", corner = [1, -1, 0], edge_u = [-2, 0, 0], edge_v = [0, 2, 0] }";

fn load(text: &str, dir: &Path) -> (reflet::Scene, reflet::RenderSettings) {
    load_str_in("test.toml", text, SceneFormat::Toml, &Overrides::default(), dir).unwrap_or_else(|e| panic!("{e}"))
}

fn build(text: &str, dir: &Path) -> reflet::Scene {
    load(text, dir).0
}

fn render_scene(text: &str, dir: &Path) -> Film {
    let (scene, settings) = load(text, dir);
    let mut film = Film::new(8, 8);
    render(&scene, &settings, &mut film, &|_| {}, &AtomicBool::new(false));
    film
}

/// The quadrant of the texture that pixel (x, y) of the 8 × 8 image shows (an index into QUADRANTS).
fn quadrant(x: u32, y: u32) -> usize {
    2 * (y / 4) as usize + (x / 4) as usize
}

/// Lambert under irradiance 2 at normal incidence: L = ρ/π · E.
fn lambert(rgb: [u8; 3]) -> [f64; 3] {
    rgb.map(|b| srgb(b) / PI * 2.0)
}

fn assert_pixel(film: &Film, x: u32, y: u32, want: [f64; 3], tolerance: f64, what: &str) {
    let got = film.pixel(x, y);
    for (g, w) in [got.x, got.y, got.z].into_iter().zip(want) {
        assert!(
            (f64::from(g) - w).abs() <= tolerance * w.max(1e-3),
            "{what}: pixel ({x}, {y}) is {got}, want {want:?}"
        );
    }
}

#[test]
fn a_two_by_two_image_on_a_lambert_quad_gives_rho_over_pi_e_in_each_quadrant() {
    let dir = temp_dir("quad");
    std::fs::write(dir.join("checker.png"), blocks(1)).unwrap();
    let text = quad_scene(
        &format!(
            "[materials.m]\ntype = \"lambert\"\nreflectance = {{ type = \"image\", file = \"checker.png\", filter = \"nearest\" }}\n\
             [[objects]]\n{QUAD}\nmaterial = \"m\"\n"
        ),
        [0.0, 0.0, 1.0],
    );
    let film = render_scene(&text, &dir);
    for y in 0..8 {
        for x in 0..8 {
            assert_pixel(&film, x, y, lambert(QUADRANTS[quadrant(x, y)]), 1e-5, "2 × 2 image");
        }
    }
}

/// Pixels whose footprint stays a texel away from the blocks' boundary and the wrap seam, where
/// bilinear filtering of the 16 × 16 block image is constant.
fn inner_pixels() -> impl Iterator<Item = (u32, u32)> {
    let safe = [0u32, 1, 2, 5, 6, 7];
    safe.into_iter().flat_map(move |y| safe.into_iter().map(move |x| (x, y)))
}

/// The glTF quad of the scene file's, its texture coordinates in glTF's convention (v down), with a
/// metal-rough material whose base colour is image 0 (`image_source`: the JSON of its source) and a
/// sampler of `wrap` (a glTF wrap mode number). `bin` is the buffer (positions, texture coordinates,
/// indices) and an optional image appended after them.
fn gltf_quad(image_source: &str, wrap: u32, buffer_uri: Option<&str>, extra_bin: &[u8]) -> (String, Vec<u8>) {
    let positions: [[f32; 3]; 4] = [[1.0, -1.0, 0.0], [-1.0, -1.0, 0.0], [-1.0, 1.0, 0.0], [1.0, 1.0, 0.0]];
    // reflet's (u, v) of the corners are (0, 0), (1, 0), (1, 1), (0, 1); glTF's v is 1 − v.
    let uvs: [[f32; 2]; 4] = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
    let indices: [u32; 6] = [0, 1, 2, 0, 2, 3];
    let mut bin = Vec::new();
    positions.iter().flatten().for_each(|x| bin.extend(x.to_le_bytes()));
    uvs.iter().flatten().for_each(|x| bin.extend(x.to_le_bytes()));
    indices.iter().for_each(|i| bin.extend(i.to_le_bytes()));
    let image_offset = bin.len();
    bin.extend(extra_bin);
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let uri = buffer_uri.map_or(String::new(), |u| format!(r#""uri": "{u}", "#));
    let image_view = if extra_bin.is_empty() {
        String::new()
    } else {
        format!(r#", {{"buffer": 0, "byteOffset": {image_offset}, "byteLength": {}}}"#, extra_bin.len())
    };
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
 "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "TEXCOORD_0": 1}}, "indices": 2, "material": 0}}]}}],
 "materials": [{{"name": "painted", "pbrMetallicRoughness": {{"baseColorTexture": {{"index": 0}}, "metallicFactor": 0, "roughnessFactor": 1}}}}],
 "textures": [{{"source": 0, "sampler": 0}}],
 "samplers": [{{"wrapS": {wrap}, "wrapT": {wrap}}}],
 "images": [{image_source}],
 "buffers": [{{{uri}"byteLength": {}}}],
 "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 48}}, {{"buffer": 0, "byteOffset": 48, "byteLength": 32}},
                 {{"buffer": 0, "byteOffset": 80, "byteLength": 24}}{image_view}],
 "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0]}},
               {{"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"}},
               {{"bufferView": 2, "componentType": 5125, "count": 6, "type": "SCALAR"}}]}}"#,
        bin.len()
    );
    (json, bin)
}

/// A `.glb` of a JSON document and its binary chunk.
fn glb(json: &str, bin: &[u8]) -> Vec<u8> {
    let mut json = json.as_bytes().to_vec();
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::new();
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    out.extend((json.len() as u32).to_le_bytes());
    out.extend(b"JSON");
    out.extend(json);
    out.extend((bin.len() as u32).to_le_bytes());
    out.extend(b"BIN\0");
    out.extend(bin);
    out
}

fn base64(data: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in data.chunks(3) {
        let v =
            (u32::from(c[0]) << 16) | (u32::from(*c.get(1).unwrap_or(&0)) << 8) | u32::from(*c.get(2).unwrap_or(&0));
        for i in 0..=c.len() {
            s.push(A[(v >> (18 - 6 * i) & 63) as usize] as char);
        }
    }
    while s.len() % 4 != 0 {
        s.push('=');
    }
    s
}

#[test]
fn obj_gltf_and_scene_file_quads_show_the_same_texture_the_same_way_up() {
    let dir = temp_dir("importers");
    let png = blocks(8);
    std::fs::write(dir.join("blocks.png"), &png).unwrap();
    let light = [0.0, 0.0, 1.0];

    // The scene file's quad, Lambert: the closed form on the pixels away from the blocks' edges.
    let lambert_quad = quad_scene(
        &format!(
            "[materials.m]\ntype = \"lambert\"\nreflectance = \"blocks.png\"\n[[objects]]\n{QUAD}\nmaterial = \"m\"\n"
        ),
        light,
    );
    let reference = render_scene(&lambert_quad, &dir);
    for (x, y) in inner_pixels() {
        assert_pixel(&reference, x, y, lambert(QUADRANTS[quadrant(x, y)]), 1e-5, "scene quad");
    }

    // The same quad from an OBJ file with an MTL map_Kd (Kd 1: a Lambert of the map), in a subfolder
    // named by mtllib, whose texture path is relative to the MTL file.
    std::fs::create_dir_all(dir.join("mtl")).unwrap();
    std::fs::write(dir.join("mtl/blocks.png"), &png).unwrap();
    std::fs::write(dir.join("mtl/quad.mtl"), "newmtl blocks\nKd 1 1 1\nmap_Kd blocks.png\n").unwrap();
    std::fs::write(
        dir.join("quad.obj"),
        "mtllib mtl/quad.mtl\nv 1 -1 0\nv -1 -1 0\nv -1 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
         usemtl blocks\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n",
    )
    .unwrap();
    let obj = render_scene(&quad_scene("[[objects]]\nshape = { type = \"mesh\", file = \"quad.obj\" }\n", light), &dir);
    for y in 0..8 {
        for x in 0..8 {
            assert_pixel(&obj, x, y, reference.pixel(x, y).as_dvec3().to_array(), 1e-4, "OBJ vs scene quad");
        }
    }

    // glTF: the image in the GLB's binary chunk, as an external file, and as a data URI, each against
    // the scene file's quad with the material glTF's maps to.
    let metal_rough_quad = quad_scene(
        &format!(
            "[materials.m]\ntype = \"metal-rough\"\nbase_color = {{ type = \"image\", file = \"blocks.png\", encoding = \"srgb\" }}\n\
             metallic = 0\nroughness = 1\n[[objects]]\n{QUAD}\nmaterial = \"m\"\n"
        ),
        light,
    );
    let reference = render_scene(&metal_rough_quad, &dir);
    let (json, bin) = gltf_quad(r#"{"bufferView": 3, "mimeType": "image/png"}"#, 10497, None, &png);
    std::fs::write(dir.join("embedded.glb"), glb(&json, &bin)).unwrap();
    let (json, bin) = gltf_quad(r#"{"uri": "blocks.png"}"#, 10497, Some("quad.bin"), &[]);
    std::fs::write(dir.join("external.gltf"), json).unwrap();
    std::fs::write(dir.join("quad.bin"), bin).unwrap();
    let data_uri = format!(r#"{{"uri": "data:image/png;base64,{}"}}"#, base64(&png));
    let (json, bin) = gltf_quad(&data_uri, 10497, None, &[]);
    std::fs::write(dir.join("data-uri.glb"), glb(&json, &bin)).unwrap();
    for file in ["embedded.glb", "external.gltf", "data-uri.glb"] {
        let text = quad_scene(&format!("[[objects]]\nshape = {{ type = \"mesh\", file = \"{file}\" }}\n"), light);
        let scene = build(&text, &dir);
        assert!(scene.warnings.is_empty(), "{file}: {:?}", scene.warnings);
        let film = render_scene(&text, &dir);
        for y in 0..8 {
            for x in 0..8 {
                assert_pixel(&film, x, y, reference.pixel(x, y).as_dvec3().to_array(), 1e-4, file);
            }
        }
        // And the quadrants are where the Lambert quad put them: the red one brightest in red, etc.
        let (tl, tr, bl) = (film.pixel(1, 1), film.pixel(6, 1), film.pixel(1, 6));
        assert!(tl.x > tl.y && tr.y > tr.x && bl.z > bl.x, "{file}: {tl} {tr} {bl}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn gltf_metallic_roughness_and_normal_textures_map_to_their_parameters() {
    let dir = temp_dir("gltf-mr");
    // Base colour (sRGB 188 → 0.5029), metallic in blue (64/255), roughness in green (128/255).
    let base = texel_png([188, 188, 188]);
    let mr = texel_png([0, 128, 64]);
    let normal = texel_png([128, 128, 255]);
    for (name, bytes) in [("base.png", &base), ("mr.png", &mr), ("n.png", &normal)] {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
    let (json, bin) = gltf_quad(r#"{"uri": "base.png"}"#, 33071, Some("quad.bin"), &[]);
    let json = json
        .replace(
            r#""pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0, "roughnessFactor": 1}"#,
            r#""pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "baseColorFactor": [1, 0.5, 0.25, 1],
               "metallicRoughnessTexture": {"index": 1}, "metallicFactor": 0.8, "roughnessFactor": 0.5},
               "normalTexture": {"index": 2, "scale": 0.7}"#,
        )
        .replace(
            r#""textures": [{"source": 0, "sampler": 0}]"#,
            r#""textures": [{"source": 0, "sampler": 0}, {"source": 1}, {"source": 2}]"#,
        )
        .replace(
            r#""images": [{"uri": "base.png"}]"#,
            r#""images": [{"uri": "base.png"}, {"uri": "mr.png"}, {"uri": "n.png"}]"#,
        );
    std::fs::write(dir.join("mr.gltf"), json).unwrap();
    std::fs::write(dir.join("quad.bin"), bin).unwrap();
    let scene =
        build(&quad_scene("[[objects]]\nshape = { type = \"mesh\", file = \"mr.gltf\" }\n", [0.0, 0.0, 1.0]), &dir);
    let material = scene.materials.iter().find(|m| m.name.ends_with("#painted")).unwrap();
    let textured = material.textures.as_ref().expect("textured");
    assert_eq!(textured.normal_map.as_ref().map(|n| n.strength), Some(0.7));
    let hit = Hit {
        t: 1.0,
        point: Vec3::ZERO,
        normal: -Vec3::Z,
        shading_normal: -Vec3::Z,
        uv: Vec2::new(0.3, 0.6),
        object: 0,
        prim: 0,
    };
    let shading = material.shading(&hit, Vec3::Z, || Tangents { dpdu: -Vec3::X, dpdv: Vec3::Y });
    let c = srgb(188) as f32;
    let want = Bsdf::MetalRough(MetalRough::new(
        Vec3::new(c, 0.5 * c, 0.25 * c),
        0.8 * 64.0 / 255.0,
        0.5 * 128.0 / 255.0,
        true,
    ));
    // A one-texel image filters to its texel, up to rounding: compare the BRDFs' values.
    for (wo, wi) in [(Vec3::Z, Vec3::Z), (Vec3::new(0.6, 0.0, 0.8), Vec3::new(-0.3, 0.4, 0.866).normalize())] {
        let (got, want) = (shading.bsdf.eval(wo, wi), want.eval(wo, wi));
        assert!((got - want).abs().max_element() < 1e-5 * want.max_element(), "{got} vs {want}");
    }
    // The flat normal map (128, 128, 255) leaves the normal within 8-bit quantisation of −z.
    assert!(shading.normal.dot(-Vec3::Z) > 0.9999, "{}", shading.normal);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The Lambert quad (ρ = 0.8) with `normal_map` (a TOML value, or nothing) under a light travelling
/// along `light`.
fn normal_mapped(dir: &Path, normal_map: Option<&str>, light: [f32; 3]) -> Film {
    normal_mapped_object(dir, normal_map, light, QUAD)
}

/// The same quad given in object space, turned into place by a transform: corner (−1, −1), edges
/// (0, 2) and (2, 0), rotated by 90° about +z ((x, y) → (−y, x)).
const TURNED_QUAD: &str = "shape = { type = \"quad\", corner = [-1, -1, 0], edge_u = [0, 2, 0], edge_v = [2, 0, 0] }\n\
                           transform = { rotate = { axis = [0, 0, 1], degrees = 90 } }";

fn normal_mapped_object(dir: &Path, normal_map: Option<&str>, light: [f32; 3], object: &str) -> Film {
    let map = normal_map.map_or(String::new(), |m| format!("normal_map = {m}\n"));
    let text = quad_scene(
        &format!(
            "[materials.m]\ntype = \"lambert\"\nreflectance = 0.8\n{map}[[objects]]\n{object}\nmaterial = \"m\"\n"
        ),
        light,
    );
    render_scene(&text, dir)
}

#[test]
fn a_flat_normal_map_leaves_the_image_as_it_was() {
    let dir = temp_dir("flat-normal");
    std::fs::write(dir.join("flat.png"), texel_png([128, 128, 255])).unwrap();
    for light in [[0.0, 0.0, 1.0], [0.5, 0.3, 0.81]] {
        let plain = normal_mapped(&dir, None, light);
        let mapped = normal_mapped(&dir, Some("\"flat.png\""), light);
        // 128/255 decodes to 1/255 off zero in x and y: the normal moves by at most √2/255, so does the
        // cosine, and the radiance by 0.8/π · 2 · √2/255.
        let bound = 0.8 / std::f32::consts::PI * 2.0 * 2f32.sqrt() / 255.0;
        for (a, b) in plain.linear_pixels().iter().zip(mapped.linear_pixels()) {
            assert!((*a - b).abs().max_element() <= bound, "{a} vs {b} under {light:?}");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_tilted_normal_map_gives_the_cosine_of_the_tilted_normal() {
    let dir = temp_dir("tilted-normal");
    let bytes = [200u8, 100, 220];
    std::fs::write(dir.join("tilted.png"), texel_png(bytes)).unwrap();
    // The quad's tangent frame: T along ∂p/∂u = edge_u (−x), B along ∂p/∂v = edge_v (+y), N = −z.
    let m = bytes.map(|b| 2.0 * f64::from(b) / 255.0 - 1.0);
    let (t, b, n) = (glam::DVec3::NEG_X, glam::DVec3::Y, glam::DVec3::NEG_Z);
    let tilted = (m[0] * t + m[1] * b + m[2] * n).normalize();
    for light in [[0.0, 0.0, 1.0], [0.5, 0.0, 0.866], [0.0, -0.5, 0.866], [-0.3, 0.2, 0.9]] {
        let to_light = -glam::DVec3::from(light.map(f64::from)).normalize();
        let want = 0.8 / PI * 2.0 * tilted.dot(to_light).max(0.0);
        // Also through a transform, which carries ∂p/∂u and ∂p/∂v to world space.
        for object in [QUAD, TURNED_QUAD] {
            let film =
                normal_mapped_object(&dir, Some("{ file = \"tilted.png\", filter = \"nearest\" }"), light, object);
            for p in film.linear_pixels() {
                assert!(
                    (f64::from(p.x) - want).abs() < 1e-5 * want.max(1e-3),
                    "{p} vs {want} under {light:?}: {object}"
                );
            }
        }
    }
    // Strength 0 makes any map flat.
    let flat = normal_mapped(&dir, Some("{ file = \"tilted.png\", strength = 0 }"), [0.0, 0.0, 1.0]);
    let want = (0.8 / PI * 2.0) as f32;
    assert!(flat.linear_pixels().iter().all(|p| (p.x - want).abs() < 1e-5), "{:?}", flat.pixel(0, 0));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_procedural_checkerboard_on_a_quad_alternates_in_closed_form() {
    let dir = temp_dir("checker");
    // scale 2: cells of side 1/4 of (u, v). Pixel x covers u ∈ [0.04 + 0.115 x, 0.04 + 0.115 (x + 1)]
    // (the camera sees the middle 0.92 of the quad); the pixels wholly inside one cell have a closed
    // form.
    let text = quad_scene(
        &format!(
            "[materials.m]\ntype = \"lambert\"\nreflectance = {{ type = \"checkerboard\", even = 0.8, odd = [0.1, 0.2, 0.3], scale = 2 }}\n\
             [[objects]]\n{QUAD}\nmaterial = \"m\"\n"
        ),
        [0.0, 0.0, 1.0],
    );
    let film = render_scene(&text, &dir);
    let mut checked = 0;
    for y in 0..8u32 {
        for x in 0..8u32 {
            // The pixel's range of u and v (v up, so row y = 0 is the top).
            let (lo_u, hi_u) = (0.04 + 0.115 * f64::from(x), 0.04 + 0.115 * f64::from(x + 1));
            let (lo_v, hi_v) = (0.04 + 0.115 * (7.0 - f64::from(y)), 0.04 + 0.115 * (8.0 - f64::from(y)));
            let (cu, cv) = ((4.0 * lo_u).floor() as i32, (4.0 * lo_v).floor() as i32);
            if cu != (4.0 * hi_u).floor() as i32 || cv != (4.0 * hi_v).floor() as i32 {
                continue;
            }
            let rho = if (cu + cv) % 2 == 0 { [0.8; 3] } else { [0.1, 0.2, 0.3] };
            assert_pixel(&film, x, y, rho.map(|r| r / PI * 2.0), 1e-5, "checkerboard");
            checked += 1;
        }
    }
    // Columns and rows 0, 2, 4, 5 and 7 lie inside one cell.
    assert_eq!(checked, 25, "pixels wholly inside one cell");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn texture_files_are_part_of_the_scene_hash_and_its_memory() {
    let dir = temp_dir("hash");
    let text = quad_scene(
        &format!(
            "[materials.a]\ntype = \"lambert\"\nreflectance = \"t.png\"\n\
             [materials.b]\ntype = \"metal-rough\"\nbase_color = \"t.png\"\nroughness = {{ type = \"image\", file = \"t.png\", channel = \"g\" }}\n\
             [[objects]]\n{QUAD}\nmaterial = \"a\"\n"
        ),
        [0.0, 0.0, 1.0],
    );
    let hash_with = |png: Vec<u8>| {
        std::fs::write(dir.join("t.png"), png).unwrap();
        build(&text, &dir).content_hash
    };
    let a = hash_with(blocks(4));
    assert_eq!(a, hash_with(blocks(4)));
    assert_ne!(a, hash_with(texel_png([1, 2, 3])), "an edited texture left the scene's hash unchanged");
    // One colour image shared by both materials (12 bytes a texel) and one channel (4 bytes a texel).
    std::fs::write(dir.join("t.png"), blocks(4)).unwrap();
    let (scene, settings) = load(&text, &dir);
    let estimate = MemoryEstimate::for_render(&scene, &settings);
    let textures = estimate.items.iter().find(|(what, _)| what == "textures").unwrap().1;
    assert_eq!(textures, 8 * 8 * (12 + 4));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn jpeg_and_exr_textures_load_and_data_is_linear() {
    let dir = temp_dir("formats");
    let jpeg = encode(
        image::DynamicImage::ImageRgb8(image::RgbImage::from_pixel(8, 8, image::Rgb([128, 128, 128]))),
        image::ImageFormat::Jpeg,
    );
    std::fs::write(dir.join("c.jpg"), jpeg).unwrap();
    let exr = encode(
        image::DynamicImage::ImageRgb32F(image::Rgb32FImage::from_pixel(2, 2, image::Rgb([0.25, 0.25, 0.25]))),
        image::ImageFormat::OpenExr,
    );
    std::fs::write(dir.join("r.exr"), exr).unwrap();
    let text = quad_scene(
        &format!(
            "[materials.m]\ntype = \"oren-nayar\"\nmodel = \"fujii\"\nreflectance = \"c.jpg\"\nroughness = \"r.exr\"\n\
             [[objects]]\n{QUAD}\nmaterial = \"m\"\n"
        ),
        [0.0, 0.0, 1.0],
    );
    let scene = build(&text, &dir);
    let m = &scene.materials[0];
    let Bsdf::Fujii(f) = m.bsdf else { panic!("{:?}", m.bsdf) };
    // JPEG's 128 (give or take its compression) decoded from sRGB; the EXR's 0.25 as it is.
    assert!((f64::from(f.reflectance.x) - srgb(128)).abs() < 0.01, "{}", f.reflectance);
    assert!((f.roughness - 0.25).abs() < 1e-6, "{}", f.roughness);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Every refusal names the parameter, with its line and column, says what is wrong with which file,
/// and what to do.
#[test]
fn bad_textures_are_located_refusals() {
    let dir = temp_dir("bad");
    std::fs::write(dir.join("ok.png"), texel_png([10, 20, 30])).unwrap();
    std::fs::write(dir.join("junk.png"), b"not a png").unwrap();
    std::fs::write(
        dir.join("grey.png"),
        encode(image::DynamicImage::ImageLuma8(image::GrayImage::new(2, 2)), image::ImageFormat::Png),
    )
    .unwrap();
    let hdr = encode(
        image::DynamicImage::ImageRgb32F(image::Rgb32FImage::from_pixel(2, 1, image::Rgb([0.5, 1.5, 0.5]))),
        image::ImageFormat::OpenExr,
    );
    std::fs::write(dir.join("bright.exr"), hdr).unwrap();
    std::fs::write(dir.join("uvless.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let head = "[camera]\nposition = [0, 0, -2]\nlook_at = [0, 0, 0]\n[materials.m]\ntype = \"lambert\"\n";
    for (body, line, needle) in [
        ("reflectance = \"missing.png\"", 6, "texture missing.png: the file does not exist"),
        ("reflectance = \"junk.png\"", 6, "texture junk.png: it is not an image"),
        ("reflectance = { type = \"image\", file = \"ok.png\", channel = \"r\" }", 6, "`channel` picks one value"),
        ("reflectance = { type = \"image\", file = \"ok.png\", scale = 0 }", 6, "scale [0, 0] is zero"),
        ("reflectance = \"bright.exr\"", 6, "texel (0, 0) gives 1.5"),
        ("reflectance = { type = \"checkerboard\", even = 2, odd = 0 }", 6, "reflects more light than it receives"),
        ("normal_map = \"grey.png\"", 6, "is a grey image"),
        ("normal_map = { file = \"ok.png\", strength = nan }", 6, "strength = NaN is not finite"),
        ("reflectance = \".\"", 6, "texture .: it is a folder, not a regular file"),
    ] {
        let text = format!("{head}{body}\n");
        let e = load_str_in("t.toml", &text, SceneFormat::Toml, &Overrides::default(), &dir).expect_err(body);
        assert!(e.message.contains(needle), "{body}: {e}");
        assert_eq!(e.location.map(|l| l.0), Some(line), "{body}: {e}");
        assert!(e.help.as_deref().is_some_and(|h| !h.is_empty()), "{body}: {e}");
        assert!(!e.to_string().contains('\n'));
    }
    // A texture on a mesh without texture coordinates.
    let text = format!(
        "{head}reflectance = \"ok.png\"\n[[objects]]\nshape = {{ type = \"mesh\", file = \"uvless.obj\" }}\nmaterial = \"m\"\n"
    );
    let e = load_str_in("t.toml", &text, SceneFormat::Toml, &Overrides::default(), &dir).unwrap_err();
    assert!(e.message.contains("has no texture coordinates"), "{e}");
    assert_eq!(e.location.map(|l| l.0), Some(9), "{e}");
    // Only constants where a texture means nothing.
    let e = load_str_in(
        "t.toml",
        "[camera]\nposition = [0, 0, -2]\nlook_at = [0, 0, 0]\n[materials.m]\ntype = \"plastic\"\nshininess = \"ok.png\"\n",
        SceneFormat::Toml,
        &Overrides::default(),
        &dir,
    )
    .unwrap_err();
    assert!(e.message.contains("invalid type: string"), "{e}");
    assert!(e.help.unwrap().contains("constant"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The example scene of procedural textures builds, and its floor alternates between its two
/// reflectances one unit apart.
#[test]
fn the_example_checker_scene_builds_and_its_floor_alternates() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let text = std::fs::read_to_string(root.join("checker.toml")).unwrap();
    let scene = build(&text, &root);
    let hit = |x: f32, z: f32| {
        let ray = reflet::geometry::Ray::new(Vec3::new(x, 3.0, z), -Vec3::Y);
        let h = scene.intersect(&ray, f32::INFINITY).unwrap();
        assert_eq!(scene.materials[scene.objects[h.object as usize].material as usize].name, "floor");
        h
    };
    let reflectance = |h: &Hit| match scene.shading(h, Vec3::Y).bsdf {
        Bsdf::Lambert(l) => l.reflectance.x,
        other => panic!("{other:?}"),
    };
    // Far from the spheres: two points a unit apart along x lie in cells of the two values.
    let (a, b) = (hit(3.25, 2.25), hit(4.25, 2.25));
    let mut pair = [reflectance(&a), reflectance(&b)];
    pair.sort_by(f32::total_cmp);
    assert_eq!(pair, [0.1, 0.8]);
}
