//! reflet's description written as a Mitsuba 3 scene file, for every feature both renderers have; what
//! Mitsuba cannot express is written as its nearest equivalent and reported (`Exported::notes`).
//!
//! The conventions are the reader's, inverted (`docs/mitsuba.md`): reflet's surfaces reflect on both
//! sides, so every BSDF but glass is wrapped in `twosided`; reflet's `max_depth` counts bounces, Mitsuba's
//! the camera segment too; quads become rectangles whose (u, v) are reflet's, and meshes keep their
//! file's (u, v) (`flip_tex_coords = false`), so textures are laid out by one rule; an infinite plane
//! becomes rectangles out to 10⁸; reflet's environment map is Mitsuba's turned half a turn about y.

use crate::scene::desc::*;
use glam::{DMat3, DMat4, DVec3};
use std::fmt::Write;

/// A scene in Mitsuba's format.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Exported {
    /// The scene file.
    pub xml: String,
    /// Files the scene file names that must be written beside it (single triangles, as OBJ meshes), by
    /// name relative to the scene file's folder.
    pub files: Vec<(String, Vec<u8>)>,
    /// What Mitsuba renders differently, or not at all.
    pub notes: Vec<String>,
}

/// Writes `desc` as Mitsuba XML; `stem` names the extra files (`STEM.triangle-3.obj`). File names in
/// `desc` are written as they are (relative to the output's folder: relocate them first).
pub fn to_xml(desc: &SceneDesc, stem: &str) -> Exported {
    let mut w = Writer { out: String::new(), depth: 0, notes: Vec::new(), files: Vec::new(), stem: stem.to_owned() };
    w.scene(desc);
    Exported { xml: w.out, files: w.files, notes: w.notes }
}

struct Writer {
    out: String,
    depth: usize,
    notes: Vec<String>,
    files: Vec<(String, Vec<u8>)>,
    stem: String,
}

/// `&`, `<`, `>` and quotes escaped for an attribute value.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn num(x: f64) -> String {
    let s = format!("{x}");
    if s == "-0" { "0".into() } else { s }
}

fn triple(v: [f32; 3]) -> String {
    format!("{}, {}, {}", num(f64::from(v[0])), num(f64::from(v[1])), num(f64::from(v[2])))
}

fn dvec(v: [f32; 3]) -> DVec3 {
    DVec3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2]))
}

impl Writer {
    fn line(&mut self, text: &str) {
        let _ = writeln!(self.out, "{}{text}", "    ".repeat(self.depth));
    }

    fn open(&mut self, text: &str) {
        self.line(text);
        self.depth += 1;
    }

    fn close(&mut self, tag: &str) {
        self.depth -= 1;
        self.line(&format!("</{tag}>"));
    }

    fn note(&mut self, text: String) {
        self.notes.push(text);
    }

    fn float(&mut self, name: &str, x: f64) {
        self.line(&format!("<float name=\"{name}\" value=\"{}\"/>", num(x)));
    }

    fn integer(&mut self, name: &str, x: i64) {
        self.line(&format!("<integer name=\"{name}\" value=\"{x}\"/>"));
    }

    fn string(&mut self, name: &str, s: &str) {
        self.line(&format!("<string name=\"{name}\" value=\"{}\"/>", escape(s)));
    }

    fn boolean(&mut self, name: &str, b: bool) {
        self.line(&format!("<boolean name=\"{name}\" value=\"{b}\"/>"));
    }

    fn rgb(&mut self, name: &str, c: [f32; 3]) {
        self.line(&format!("<rgb name=\"{name}\" value=\"{}\"/>", triple(c)));
    }

    fn matrix(&mut self, name: &str, m: &DMat4) {
        let t = m.transpose().to_cols_array();
        let values: Vec<String> = t.iter().map(|&x| num(x)).collect();
        self.open(&format!("<transform name=\"{name}\">"));
        self.line(&format!("<matrix value=\"{}\"/>", values.join(" ")));
        self.close("transform");
    }

    fn scene(&mut self, desc: &SceneDesc) {
        self.open("<scene version=\"3.0.0\">");
        self.integrator(&desc.render);
        self.sensor(desc);
        for (name, m) in &desc.materials {
            self.material(name, &m.model, m.sides);
        }
        if let Some(n) = desc.materials.iter().find(|(_, m)| m.two_sided == Some(true)).map(|(n, _)| n.clone()) {
            self.note(format!(
                "material `{n}` emits from both sides: Mitsuba's area emitters emit on the side of the normal only"
            ));
        }
        for (i, o) in desc.objects.iter().enumerate() {
            self.object(desc, i, o);
        }
        for (i, l) in desc.lights.iter().enumerate() {
            self.light(i, l);
        }
        self.close("scene");
    }

    fn integrator(&mut self, r: &RenderDesc) {
        match r.integrator {
            IntegratorDesc::Direct => {
                self.line("<integrator type=\"direct\"/>");
                self.note(
                    "reflet's direct integrator renders mirrors and glass black; Mitsuba's reflects emitters in them"
                        .into(),
                );
            }
            IntegratorDesc::Path { max_depth, rr_depth, strategy, clamp_biased } => {
                self.open("<integrator type=\"path\">");
                // Mitsuba counts the camera segment too.
                self.integer("max_depth", i64::from(max_depth) + 1);
                self.integer("rr_depth", i64::from(rr_depth));
                self.close("integrator");
                if strategy != StrategyDesc::Mis {
                    self.note(format!("strategy = \"{strategy:?}\": Mitsuba's path tracer always combines both strategies (the same image, other noise)").to_lowercase());
                }
                if clamp_biased.is_some() {
                    self.note("clamp_biased: Mitsuba's path tracer does not clamp (its image has the energy reflet's clamp removes)".into());
                }
            }
        }
    }

    fn sensor(&mut self, desc: &SceneDesc) {
        let (r, c) = (&desc.render, &desc.camera);
        self.open("<sensor type=\"perspective\">");
        self.string("fov_axis", "y");
        self.float("fov", f64::from(c.fov_y));
        self.float("near_clip", 1e-3);
        self.float("far_clip", 1e9);
        self.open("<transform name=\"to_world\">");
        self.line(&format!(
            "<lookat origin=\"{}\" target=\"{}\" up=\"{}\"/>",
            triple(c.position),
            triple(c.look_at),
            triple(c.up)
        ));
        self.close("transform");
        self.open("<sampler type=\"independent\">");
        self.integer("sample_count", i64::from(r.spp));
        self.integer("seed", r.seed as i64);
        self.close("sampler");
        if r.sampler != SamplerDesc::Independent {
            self.note(
                format!(
                    "sampler {:?}: written as Mitsuba's independent sampler (the same image, other noise)",
                    r.sampler
                )
                .to_lowercase(),
            );
        }
        self.open("<film type=\"hdrfilm\">");
        self.integer("width", i64::from(r.width));
        self.integer("height", i64::from(r.height));
        let background = r.background.0 != [0.0; 3];
        self.string("pixel_format", if background { "rgba" } else { "rgb" });
        self.string("component_format", "float32");
        match r.filter {
            PixelFilterDesc::Box => self.line("<rfilter type=\"box\"/>"),
            PixelFilterDesc::Tent { radius } => {
                self.open("<rfilter type=\"tent\">");
                self.float("radius", f64::from(radius));
                self.close("rfilter");
            }
            PixelFilterDesc::Gaussian { stddev } => {
                self.open("<rfilter type=\"gaussian\">");
                self.float("stddev", f64::from(stddev));
                self.close("rfilter");
            }
        }
        self.close("film");
        self.close("sensor");
        if background && !desc.lights.iter().any(|l| matches!(l, LightDesc::Environment { .. })) {
            self.note(format!(
                "background [{}]: Mitsuba has no background that lights nothing; the film has an alpha channel: composite it over that colour",
                triple(r.background.0)
            ));
        }
    }

    // ------------------------------------------------------------------------------------------
    // Materials

    /// A colour parameter, constant or textured (laid out for shapes whose (u, v) are reflet's).
    fn colour(&mut self, name: &str, c: &ColourDesc, what: &str) {
        match c {
            ColourDesc::Constant(c) => self.rgb(name, c.0),
            ColourDesc::Texture(t) => self.texture(name, t, |v: &RgbDesc| v.0, what),
        }
    }

    fn scalar(&mut self, name: &str, x: &ScalarDesc, what: &str) {
        match x {
            ScalarDesc::Constant(x) => self.float(name, f64::from(*x)),
            ScalarDesc::Texture(t) => self.texture(name, t, |v: &f32| [*v; 3], what),
        }
    }

    fn texture<V>(&mut self, name: &str, t: &TextureDesc<V>, colour: impl Fn(&V) -> [f32; 3], what: &str) {
        match t {
            TextureDesc::Image { file, wrap, filter, scale, offset, encoding, channel, factor } => {
                self.open(&format!("<texture type=\"bitmap\" name=\"{name}\">"));
                self.string("filename", file);
                let srgb = match encoding {
                    Some(EncodingDesc::Srgb) => true,
                    Some(EncodingDesc::Linear) => false,
                    // reflet's default: sRGB for colours of 8- and 16-bit images, linear otherwise.
                    None => std::mem::size_of::<V>() != std::mem::size_of::<f32>() && !is_float_image(file),
                };
                if !srgb {
                    self.boolean("raw", true);
                }
                self.string("filter_type", if *filter == FilterDesc::Nearest { "nearest" } else { "bilinear" });
                let mode = |m: WrapModeDesc| match m {
                    WrapModeDesc::Repeat => "repeat",
                    WrapModeDesc::Clamp => "clamp",
                    WrapModeDesc::Mirror => "mirror",
                };
                self.string("wrap_mode", mode(wrap.0[0]));
                if wrap.0[0] != wrap.0[1] {
                    self.note(format!("{what}: wrap modes differ in u and v; Mitsuba takes one (u's)"));
                }
                // Mitsuba reads the image's row to_uv(u, v).v from the top; reflet 1 − (v·s + o).
                let [su, sv] = scale.0;
                self.uv_transform(su, -sv, offset[0], 1.0 - offset[1]);
                self.close("texture");
                if channel.is_some_and(|c| c != ChannelDesc::Luminance) {
                    self.note(
                        format!("{what}: channel {channel:?}: Mitsuba reads a number texture's luminance")
                            .to_lowercase(),
                    );
                }
                if factor.is_some() {
                    self.note(format!("{what}: the texture's factor is not written (Mitsuba's bitmaps have none)"));
                }
            }
            TextureDesc::Checkerboard { even, odd, scale, offset } => {
                self.open(&format!("<texture type=\"checkerboard\" name=\"{name}\">"));
                self.rgb("color0", colour(even));
                self.rgb("color1", colour(odd));
                self.uv_transform(scale.0[0], scale.0[1], offset[0], offset[1]);
                self.close("texture");
            }
        }
    }

    fn uv_transform(&mut self, su: f32, sv: f32, ou: f32, ov: f32) {
        if (su, sv, ou, ov) == (1.0, 1.0, 0.0, 0.0) {
            return;
        }
        self.open("<transform name=\"to_uv\">");
        self.line(&format!("<scale x=\"{}\" y=\"{}\"/>", num(f64::from(su)), num(f64::from(sv))));
        self.line(&format!("<translate x=\"{}\" y=\"{}\"/>", num(f64::from(ou)), num(f64::from(ov))));
        self.close("transform");
    }

    fn material(&mut self, name: &str, m: &MaterialDesc, sides: SidesDesc) {
        let id = escape(name);
        let what = format!("material `{name}`");
        // Mitsuba's BSDFs reflect on the front only; reflet's on both sides unless `sides = "front"`.
        // Glass is two-sided in both.
        let two_sided = !matches!(m, MaterialDesc::Glass { .. }) && sides == SidesDesc::Both;
        let normal_map = m.normal_map().cloned();
        let outer_id = format!(" id=\"{id}\"");
        if two_sided {
            self.open(&format!("<bsdf type=\"twosided\"{outer_id}>"));
        }
        let inner_id = if two_sided { String::new() } else { outer_id };
        if let Some(n) = &normal_map {
            self.open(&format!("<bsdf type=\"normalmap\"{inner_id}>"));
            self.open("<texture name=\"normalmap\" type=\"bitmap\">");
            self.string("filename", &n.file);
            self.boolean("raw", true);
            self.uv_transform(n.scale.0[0], -n.scale.0[1], n.offset[0], 1.0 - n.offset[1]);
            self.close("texture");
            if n.strength != 1.0 {
                self.note(format!("{what}: normal map strength {}: Mitsuba's normal maps have none", n.strength));
            }
        }
        let id = if normal_map.is_some() { String::new() } else { inner_id };
        self.model(&id, m, &what);
        if normal_map.is_some() {
            self.close("bsdf");
        }
        if two_sided {
            self.close("bsdf");
        }
    }

    fn model(&mut self, id: &str, m: &MaterialDesc, what: &str) {
        match m {
            MaterialDesc::Lambert { reflectance, .. } => self.diffuse(id, reflectance, what),
            MaterialDesc::OrenNayar { reflectance, sigma, roughness, .. } => {
                let rough = [sigma, roughness].iter().any(|x| x.as_ref().is_some_and(|x| x.as_constant() != Some(0.0)));
                if rough {
                    self.note(format!("{what}: Mitsuba 3 has no Oren-Nayar BSDF: written as Lambert (rough surfaces look flatter and brighter at the edges)"));
                }
                self.diffuse(id, reflectance, what)
            }
            MaterialDesc::Plastic { diffuse, .. } => {
                self.note(format!(
                    "{what}: Mitsuba 3 has no Phong lobe: written as its diffuse part alone (no highlight)"
                ));
                self.diffuse(id, diffuse, what)
            }
            MaterialDesc::CookTorrance {
                diffuse,
                specular,
                roughness,
                metalness,
                geometry,
                diffuse_sigma,
                multiscatter,
                ..
            } => {
                let m = metalness.as_constant();
                if *geometry == GeometryDesc::SchlickGgx {
                    self.note(format!("{what}: the Schlick-GGX masking term becomes Mitsuba's separable Smith G"));
                }
                if multiscatter.unwrap_or(*geometry == GeometryDesc::Smith) && m != Some(0.0) {
                    self.note(format!(
                        "{what}: Mitsuba has no multiple-scattering compensation (darker at high roughness)"
                    ));
                }
                let sigma = diffuse_sigma.as_ref().unwrap_or(roughness);
                if m != Some(1.0) && sigma.as_constant() != Some(0.0) {
                    self.note(format!(
                        "{what}: Mitsuba 3 has no Oren-Nayar BSDF: the diffuse part is written as Lambert"
                    ));
                }
                match m {
                    Some(0.0) => self.diffuse(id, diffuse, what),
                    Some(1.0) => self.metal(id, specular, roughness, what),
                    _ => {
                        self.open(&format!("<bsdf type=\"blendbsdf\"{id}>"));
                        self.scalar("weight", metalness, what);
                        self.diffuse("", diffuse, what);
                        self.metal("", specular, roughness, what);
                        self.close("bsdf");
                    }
                }
            }
            MaterialDesc::Conductor {
                metal,
                eta,
                k,
                base_color,
                specular_color,
                roughness,
                roughness_u,
                roughness_v,
                multiscatter,
                ..
            } => {
                if *multiscatter {
                    self.note(format!("{what}: Mitsuba has no multiple-scattering compensation (darker at high roughness; write multiscatter = false to compare)"));
                }
                if let Some(b) = base_color {
                    if specular_color.as_ref().is_some_and(|s| s.as_constant() != Some(RgbDesc([1.0; 3]))) {
                        self.note(format!(
                            "{what}: the F82 tint is not written: Mitsuba's principled metal is Schlick's"
                        ));
                    }
                    let r = roughness.clone().unwrap_or(ScalarDesc::Constant(0.3));
                    return self.metal(id, b, &r, what);
                }
                self.open(&format!("<bsdf type=\"roughconductor\"{id}>"));
                self.string("distribution", "ggx");
                match (roughness_u, roughness_v) {
                    (Some(u), Some(v)) => {
                        self.alpha("alpha_u", u, what);
                        self.alpha("alpha_v", v, what);
                    }
                    _ => self.alpha("alpha", roughness.as_ref().unwrap_or(&ScalarDesc::Constant(0.3)), what),
                }
                let (eta, k) = match metal.as_deref().and_then(crate::bsdf::fresnel::metal) {
                    Some(m) => (m.eta.to_array(), m.k.to_array()),
                    None => (eta.map_or([0.0; 3], |e| e.0), k.map_or([1.0; 3], |k| k.0)),
                };
                self.rgb("eta", eta);
                self.rgb("k", k);
                self.close("bsdf");
            }
            MaterialDesc::MetalRough { base_color, metallic, roughness, multiscatter, .. } => {
                self.note(format!("{what}: metal-rough becomes Mitsuba's principled BSDF (Disney's retro-reflective diffuse, separable Smith G)"));
                if *multiscatter {
                    self.note(format!("{what}: Mitsuba has no multiple-scattering compensation"));
                }
                self.open(&format!("<bsdf type=\"principled\"{id}>"));
                self.colour("base_color", base_color, what);
                self.scalar("metallic", metallic, what);
                self.scalar("roughness", roughness, what);
                self.close("bsdf");
            }
            MaterialDesc::RoughPlastic { diffuse, roughness, ior, .. } => {
                self.note(format!(
                    "{what}: rough-plastic becomes Mitsuba's roughplastic (exact Fresnel, its own diffuse coupling)"
                ));
                self.open(&format!("<bsdf type=\"roughplastic\"{id}>"));
                self.string("distribution", "ggx");
                self.alpha("alpha", roughness, what);
                self.float("int_ior", f64::from(*ior));
                self.float("ext_ior", 1.0);
                self.colour("diffuse_reflectance", diffuse, what);
                self.close("bsdf");
            }
            MaterialDesc::Mirror { reflectance, .. } => {
                self.open(&format!("<bsdf type=\"conductor\"{id}>"));
                self.colour("specular_reflectance", reflectance, what);
                self.close("bsdf");
            }
            MaterialDesc::Measured { file, .. } => {
                self.note(format!(
                    "{what}: Mitsuba 3 reads no MERL tables ({file}): written as a grey diffuse BSDF (fit a model with `reflet brdf fit` and convert that instead)"
                ));
                self.diffuse(id, &ColourDesc::constant([0.5; 3]), what)
            }
            MaterialDesc::Glass { ior, transmittance, .. } => {
                self.open(&format!("<bsdf type=\"dielectric\"{id}>"));
                self.float("int_ior", f64::from(*ior));
                self.float("ext_ior", 1.0);
                self.colour("specular_transmittance", transmittance, what);
                self.close("bsdf");
            }
        }
    }

    fn diffuse(&mut self, id: &str, reflectance: &ColourDesc, what: &str) {
        self.open(&format!("<bsdf type=\"diffuse\"{id}>"));
        self.colour("reflectance", reflectance, what);
        self.close("bsdf");
    }

    /// A Schlick metal of F0 `f0`: Mitsuba's principled BSDF with metallic 1 is exactly that lobe (GGX,
    /// α = roughness², F Schlick with F0 = base_color), with the separable G.
    fn metal(&mut self, id: &str, f0: &ColourDesc, roughness: &ScalarDesc, what: &str) {
        self.open(&format!("<bsdf type=\"principled\"{id}>"));
        self.colour("base_color", f0, what);
        self.float("metallic", 1.0);
        self.scalar("roughness", roughness, what);
        self.close("bsdf");
    }

    /// α = r² of a constant roughness (textured ones cannot be squared in Mitsuba: their mean is used).
    fn alpha(&mut self, name: &str, r: &ScalarDesc, what: &str) {
        match r.as_constant() {
            Some(r) => self.float(name, f64::from(r * r)),
            None => {
                self.note(format!("{what}: a textured roughness: Mitsuba's α textures hold r², which reflet cannot write; written as α = 0.09"));
                self.float(name, 0.09);
            }
        }
    }

    // ------------------------------------------------------------------------------------------
    // Shapes

    fn object(&mut self, desc: &SceneDesc, i: usize, o: &ObjectDesc) {
        let placed = o.transform.as_ref().map_or(DMat4::IDENTITY, transform);
        let emission =
            o.emission.or_else(|| o.material.as_ref().and_then(|m| desc.materials.get(m)).and_then(|m| m.emission));
        if o.two_sided == Some(true) {
            self.note(format!(
                "object {i} emits from both sides: Mitsuba's area emitters emit on the side of the normal only"
            ));
        }
        let material = o.material.clone();
        let body = |w: &mut Writer| {
            if let Some(m) = &material {
                w.line(&format!("<ref id=\"{}\"/>", escape(m)));
            }
            if let Some(e) = emission {
                w.open("<emitter type=\"area\">");
                w.rgb("radiance", e.0);
                w.close("emitter");
            }
        };
        match &o.shape {
            ShapeDesc::Sphere { center, radius } => {
                self.open("<shape type=\"sphere\">");
                if o.transform.is_some() {
                    self.matrix(
                        "to_world",
                        &(placed
                            * DMat4::from_translation(dvec(*center))
                            * DMat4::from_scale(DVec3::splat(f64::from(*radius)))),
                    );
                    if !is_similarity(&placed) {
                        self.note(format!("object {i}: an ellipsoid (a sphere under a non-uniform scale): Mitsuba's spheres stay round"));
                    }
                } else {
                    self.line(&format!("<point name=\"center\" value=\"{}\"/>", triple(*center)));
                    self.float("radius", f64::from(*radius));
                }
                body(self);
                self.close("shape");
                if self.textured(desc, &o.material) {
                    self.note(format!("object {i}: a textured sphere: Mitsuba's sphere has other texture coordinates"));
                }
            }
            ShapeDesc::Quad { corner, edge_u, edge_v } => {
                let m = placed * rectangle(dvec(*corner), dvec(*edge_u), dvec(*edge_v));
                self.rectangle(&m, &body);
            }
            ShapeDesc::Disk { center, normal, radius } => {
                let n = dvec(*normal).normalize();
                let frame = DMat3::from_cols(n.any_orthonormal_pair().0, n.any_orthonormal_pair().1, n);
                let frame =
                    if frame.determinant() < 0.0 { DMat3::from_cols(frame.y_axis, frame.x_axis, n) } else { frame };
                let m = placed
                    * DMat4::from_translation(dvec(*center))
                    * DMat4::from_mat3(frame)
                    * DMat4::from_scale(DVec3::splat(f64::from(*radius)));
                self.open("<shape type=\"disk\">");
                self.matrix("to_world", &m);
                body(self);
                self.close("shape");
                if self.textured(desc, &o.material) {
                    self.note(format!("object {i}: a textured disk: Mitsuba's disk has other texture coordinates"));
                }
            }
            ShapeDesc::Plane { point, normal } => {
                self.note(format!(
                    "object {i}: an infinite plane is written as rectangles out to 10⁸ around the camera"
                ));
                let n = dvec(*normal).normalize();
                let (u, v) = n.any_orthonormal_pair();
                let p = dvec(*point);
                // Centred under the camera, so that the near tile is where the camera looks.
                let eye = dvec(desc.camera.position);
                let c = eye - n * (eye - p).dot(n);
                let (near, far) = (1e4, 1e8);
                for (x0, x1, y0, y1) in [
                    (-near, near, -near, near),
                    (-far, -near, -far, far),
                    (near, far, -far, far),
                    (-near, near, -far, -near),
                    (-near, near, near, far),
                ] {
                    let corner = c + u * x0 + v * y0;
                    let m = placed * rectangle(corner, u * (x1 - x0), v * (y1 - y0));
                    let m =
                        if (u.cross(v)).dot(n) < 0.0 { m * DMat4::from_scale(DVec3::new(1.0, 1.0, -1.0)) } else { m };
                    self.rectangle(&m, &body);
                }
            }
            ShapeDesc::Cylinder { p0, p1, radius, flip_normals } => {
                // Mitsuba's own cylinder: the same parameters, the same texture coordinates.
                self.open("<shape type=\"cylinder\">");
                self.line(&format!("<point name=\"p0\" value=\"{}\"/>", triple(*p0)));
                self.line(&format!("<point name=\"p1\" value=\"{}\"/>", triple(*p1)));
                self.float("radius", f64::from(*radius));
                if *flip_normals {
                    self.boolean("flip_normals", true);
                }
                if o.transform.is_some() {
                    self.matrix("to_world", &placed);
                }
                body(self);
                self.close("shape");
            }
            ShapeDesc::Triangle { vertices } => {
                let name = format!("{}.triangle-{i}.obj", self.stem);
                let mut obj = String::new();
                for v in vertices {
                    let _ = writeln!(obj, "v {} {} {}", v[0], v[1], v[2]);
                }
                obj.push_str("f 1 2 3\n");
                self.files.push((name.clone(), obj.into_bytes()));
                self.open("<shape type=\"obj\">");
                self.string("filename", &name);
                self.boolean("face_normals", true);
                if o.transform.is_some() {
                    self.matrix("to_world", &placed);
                }
                body(self);
                self.close("shape");
            }
            ShapeDesc::Mesh { file, index, normals, flip_normals } => {
                let ext =
                    std::path::Path::new(file).extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
                let plugin = match ext.as_str() {
                    "obj" => "obj",
                    "ply" => "ply",
                    "serialized" => "serialized",
                    _ => {
                        self.note(format!("object {i}: Mitsuba cannot read {file} (glTF): the mesh is left out"));
                        return;
                    }
                };
                self.open(&format!("<shape type=\"{plugin}\">"));
                self.string("filename", file);
                if let Some(k) = index {
                    if plugin == "serialized" {
                        self.integer("shape_index", i64::from(*k));
                    } else {
                        self.note(format!("object {i}: mesh {k} of {file}: Mitsuba loads the whole file"));
                    }
                }
                if *normals == MeshNormalsDesc::Flat {
                    self.boolean("face_normals", true);
                }
                if *flip_normals {
                    self.boolean("flip_normals", true);
                }
                if plugin == "obj" {
                    // The file's (u, v), as reflet reads them.
                    self.boolean("flip_tex_coords", false);
                }
                if o.transform.is_some() {
                    self.matrix("to_world", &placed);
                }
                body(self);
                self.close("shape");
                if o.material.is_none() {
                    self.note(format!("object {i}: the mesh's own materials (from its file) are not written: Mitsuba gives it a grey diffuse"));
                }
                if *normals == MeshNormalsDesc::File {
                    self.note(format!("object {i}: if {file} has no vertex normals, Mitsuba computes smooth ones where reflet shades it flat (normals = \"smooth\" matches Mitsuba)"));
                }
            }
            ShapeDesc::GltfScene { file, .. } => {
                self.note(format!("object {i}: Mitsuba cannot read the glTF scene {file}: it is left out"));
            }
        }
    }

    fn textured(&self, desc: &SceneDesc, material: &Option<String>) -> bool {
        material.as_ref().and_then(|m| desc.materials.get(m)).is_some_and(|m| {
            let json = serde_json::to_string(&m.model).unwrap_or_default();
            json.contains("\"type\":\"image\"") || json.contains("\"type\":\"checkerboard\"")
        })
    }

    fn rectangle(&mut self, m: &DMat4, body: &dyn Fn(&mut Writer)) {
        self.open("<shape type=\"rectangle\">");
        self.matrix("to_world", m);
        body(self);
        self.close("shape");
    }

    // ------------------------------------------------------------------------------------------
    // Lights

    fn light(&mut self, i: usize, l: &LightDesc) {
        match l {
            LightDesc::Point { position, intensity } => {
                self.open("<emitter type=\"point\">");
                self.line(&format!("<point name=\"position\" value=\"{}\"/>", triple(*position)));
                self.rgb("intensity", intensity.0);
                self.close("emitter");
            }
            LightDesc::Spot { position, direction, intensity, inner_angle, outer_angle } => {
                self.note(format!(
                    "light {i}: the spot's falloff is linear in angle in Mitsuba, a smoothstep in reflet"
                ));
                let p = dvec(*position);
                let target = p + dvec(*direction).normalize();
                let up = if dvec(*direction).normalize().cross(DVec3::Y).length() < 1e-3 { DVec3::X } else { DVec3::Y };
                self.open("<emitter type=\"spot\">");
                self.open("<transform name=\"to_world\">");
                self.line(&format!(
                    "<lookat origin=\"{}\" target=\"{}\" up=\"{}\"/>",
                    triple(*position),
                    triple(target.as_vec3().to_array()),
                    triple(up.as_vec3().to_array())
                ));
                self.close("transform");
                self.rgb("intensity", intensity.0);
                self.float("cutoff_angle", f64::from(*outer_angle));
                self.float("beam_width", f64::from(*inner_angle));
                self.close("emitter");
            }
            LightDesc::Directional { direction, irradiance } => {
                self.open("<emitter type=\"directional\">");
                self.line(&format!("<vector name=\"direction\" value=\"{}\"/>", triple(*direction)));
                self.rgb("irradiance", irradiance.0);
                self.close("emitter");
            }
            LightDesc::Quad { corner, edge_u, edge_v, radiance, power, samples } => {
                let (u, v) = (dvec(*edge_u), dvec(*edge_v));
                let area = u.cross(v).length() as f32;
                let radiance = radiance_of(*radiance, *power, area);
                if *samples != 1 {
                    self.note(format!("light {i}: {samples} samples per shading point: Mitsuba takes one"));
                }
                let m = rectangle(dvec(*corner), u, v);
                self.open("<shape type=\"rectangle\">");
                self.matrix("to_world", &m);
                self.light_surface(radiance);
                self.close("shape");
            }
            LightDesc::Sphere { center, radius, radiance, power, samples } => {
                let area = 4.0 * std::f32::consts::PI * radius * radius;
                let radiance = radiance_of(*radiance, *power, area);
                if *samples != 1 {
                    self.note(format!("light {i}: {samples} samples per shading point: Mitsuba takes one"));
                }
                self.open("<shape type=\"sphere\">");
                self.line(&format!("<point name=\"center\" value=\"{}\"/>", triple(*center)));
                self.float("radius", f64::from(*radius));
                self.light_surface(radiance);
                self.close("shape");
            }
            LightDesc::Environment { radiance, file, scale, rotation, transform: t } => {
                match (radiance, file) {
                    (Some(r), _) => {
                        self.open("<emitter type=\"constant\">");
                        self.rgb("radiance", r.0.map(|c| c * scale));
                        self.close("emitter");
                    }
                    (None, Some(f)) => {
                        // reflet's map to world is transform · Ry(rotation); Mitsuba's is that · Ry(π).
                        let frame = t.as_ref().map_or(DMat4::IDENTITY, transform);
                        let frame = DMat4::from_mat3(DMat3::from_mat4(frame));
                        let m = frame
                            * DMat4::from_rotation_y(f64::from(*rotation).to_radians())
                            * DMat4::from_rotation_y(std::f64::consts::PI);
                        self.open("<emitter type=\"envmap\">");
                        self.string("filename", f);
                        self.float("scale", f64::from(*scale));
                        self.matrix("to_world", &m);
                        self.close("emitter");
                        self.note(format!("light {i}: Mitsuba interpolates the environment map bilinearly, reflet looks it up per texel"));
                    }
                    (None, None) => {}
                }
            }
        }
    }

    /// An area light's surface: it emits and, as in reflet, reflects nothing.
    fn light_surface(&mut self, radiance: [f32; 3]) {
        self.open("<bsdf type=\"diffuse\">");
        self.rgb("reflectance", [0.0; 3]);
        self.close("bsdf");
        self.open("<emitter type=\"area\">");
        self.rgb("radiance", radiance);
        self.close("emitter");
    }
}

/// A light's radiance from `radiance` or `power` (L = Φ / (π A)).
fn radiance_of(radiance: Option<RgbDesc>, power: Option<RgbDesc>, area: f32) -> [f32; 3] {
    match (radiance, power) {
        (Some(r), _) => r.0,
        (None, Some(p)) => p.0.map(|c| c / (std::f32::consts::PI * area)),
        (None, None) => [0.0; 3],
    }
}

fn is_float_image(file: &str) -> bool {
    let f = file.to_ascii_lowercase();
    f.ends_with(".exr") || f.ends_with(".hdr")
}

/// Mitsuba's rectangle ([-1, 1]² in z = 0, facing +z) onto the parallelogram corner + a·u + b·v, facing
/// u × v, its (u, v) reflet's (a, b).
fn rectangle(corner: DVec3, u: DVec3, v: DVec3) -> DMat4 {
    let n = u.cross(v).normalize();
    let centre = corner + 0.5 * (u + v);
    DMat4::from_cols((0.5 * u).extend(0.0), (0.5 * v).extend(0.0), n.extend(0.0), centre.extend(1.0))
}

/// The description's transform as a matrix (scale, then rotate, then translate; or the matrix).
fn transform(t: &TransformDesc) -> DMat4 {
    if let Some(m) = t.matrix {
        let rows: Vec<f64> = m.iter().flatten().map(|&x| f64::from(x)).collect();
        return DMat4::from_cols_slice(&rows).transpose();
    }
    let mut out = DMat4::IDENTITY;
    if let Some(ScaleDesc(s)) = t.scale {
        out = DMat4::from_scale(dvec(s));
    }
    if let Some(r) = &t.rotate {
        out = DMat4::from_axis_angle(dvec(r.axis).normalize(), f64::from(r.degrees).to_radians()) * out;
    }
    if let Some(tr) = t.translate {
        out = DMat4::from_translation(dvec(tr)) * out;
    }
    out
}

fn is_similarity(m: &DMat4) -> bool {
    let l = DMat3::from_mat4(*m);
    let s = l.determinant().abs().cbrt();
    s > 0.0 && ((l.transpose() * l) * (1.0 / (s * s)) - DMat3::IDENTITY).to_cols_array().iter().all(|x| x.abs() < 1e-6)
}
