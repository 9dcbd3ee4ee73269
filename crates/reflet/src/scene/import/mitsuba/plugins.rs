//! Mitsuba's plugins mapped to reflet's description: the sensor, film and sampler to `[render]` and
//! `[camera]`, the integrator, shapes to objects, BSDFs and textures to materials, emitters to lights or
//! objects' emission. Each plugin reads the parameters it knows; any other parameter, and any plugin
//! reflet cannot render, is refused with its place in the file (or, lenient, warned about with what the
//! image lacks). The defaults are Mitsuba 3's, from its plugins' sources.

use super::spectrum::{pairs_to_srgb, xyz_to_srgb};
use super::xml::{Access, Document, Loc, Node, Prop, Spectrum, Value};
use super::{Imported, Options};
use crate::scene::SceneError;
use crate::scene::desc::*;
use glam::{DMat4, DVec3, DVec4};
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

type Result<T> = std::result::Result<T, SceneError>;

/// Which way a shape's texture coordinates run against an image, seen from reflet (whose v runs up the
/// image) and Mitsuba (whose v runs down it).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Uv {
    /// reflet's v is 1 − Mitsuba's (Mitsuba's OBJ reader flips v; so reflet and Mitsuba show an OBJ's
    /// image the same way).
    Flipped,
    /// The same (u, v) in both: PLY and serialized meshes, rectangles.
    Same,
}

/// A shape as the description gives it: the shape, its object transform, its texture convention.
type ShapeParts = (ShapeDesc, Option<TransformDesc>, Uv);

/// Named indices of refraction (Mitsuba's `ior.h`: physical constants at 589 nm).
const IORS: &[(&str, f64)] = &[
    ("vacuum", 1.0),
    ("helium", 1.000036),
    ("hydrogen", 1.000132),
    ("air", 1.000277),
    ("carbon dioxide", 1.00045),
    ("water", 1.3330),
    ("acetone", 1.36),
    ("ethanol", 1.361),
    ("carbon tetrachloride", 1.461),
    ("glycerol", 1.4729),
    ("benzene", 1.501),
    ("silicone oil", 1.52045),
    ("bromine", 1.661),
    ("water ice", 1.31),
    ("fused quartz", 1.458),
    ("pyrex", 1.470),
    ("acrylic glass", 1.49),
    ("polypropylene", 1.49),
    ("bk7", 1.5046),
    ("sodium chloride", 1.544),
    ("amber", 1.55),
    ("pet", 1.5750),
    ("diamond", 2.419),
];

/// Maps a parsed document.
pub fn map(doc: &Document, dir: &Path, access: &Access, options: &Options) -> Result<Imported> {
    let mut m = Mapper {
        doc,
        access,
        options,
        dir: dir.to_path_buf(),
        desc: SceneDesc {
            info: InfoDesc::default(),
            render: RenderDesc::default(),
            camera: CameraDesc { position: [0.0; 3], look_at: [0.0, 0.0, 1.0], up: [0.0, 1.0, 0.0], fov_y: 60.0 },
            materials: Default::default(),
            objects: Vec::new(),
            lights: Vec::new(),
        },
        warnings: doc.warnings.clone(),
        aovs: Vec::new(),
        materials: HashMap::new(),
        default_material: None,
    };
    m.scene()?;
    Ok(Imported { desc: m.desc, warnings: m.warnings, aovs: m.aovs, inputs: doc.inputs.clone() })
}

struct Mapper<'a> {
    doc: &'a Document,
    access: &'a Access,
    options: &'a Options,
    dir: PathBuf,
    desc: SceneDesc,
    warnings: Vec<String>,
    aovs: Vec<String>,
    /// Materials made so far, by BSDF node and texture-coordinate convention.
    materials: HashMap<(usize, Uv), String>,
    default_material: Option<String>,
}

/// A node's parameters, each read at most once; [`Params::finish`] refuses the ones nobody read.
struct Params<'n> {
    node: &'n Node,
    read: HashSet<&'n str>,
}

impl<'n> Params<'n> {
    fn new(node: &'n Node) -> Self {
        Params { node, read: HashSet::new() }
    }

    fn get(&mut self, name: &str) -> Option<&'n Prop> {
        let p = self.node.props.iter().rev().find(|p| p.name == name)?;
        self.read.insert(p.name.as_str());
        Some(p)
    }

    /// Marks parameters that change nothing reflet renders as read.
    fn ignore(&mut self, names: &[&str]) {
        for n in names {
            self.get(n);
        }
    }
}

impl<'a> Mapper<'a> {
    fn node(&self, i: usize) -> &'a Node {
        &self.doc.nodes[i]
    }

    fn error(&self, loc: Loc, message: impl Into<String>, help: impl Into<String>) -> SceneError {
        self.doc.error(loc, message, help)
    }

    /// A construct reflet cannot render: an error, or with `--lenient` a warning saying what the image
    /// lacks (`fallback`).
    fn refuse(&mut self, loc: Loc, message: String, fallback: &str) -> Result<()> {
        if self.options.lenient {
            self.warnings.push(format!("{}: {message}; {fallback}", self.doc.place(loc)));
            Ok(())
        } else {
            Err(self.error(loc, message, format!("remove it, or pass --lenient to render the rest ({fallback})")))
        }
    }

    /// An approximation: always a warning.
    fn approximate(&mut self, loc: Loc, message: String) {
        self.warnings.push(format!("{}: {message}", self.doc.place(loc)));
    }

    /// Refuses the parameters of `p` that were not read.
    fn finish(&mut self, p: Params) -> Result<()> {
        let node = p.node;
        for prop in &node.props {
            if p.read.contains(prop.name.as_str()) || prop.name.starts_with("_arg_") {
                continue;
            }
            let message =
                format!("<{} type=\"{}\">: the parameter `{}` is not supported", node.tag, node.plugin, prop.name);
            self.refuse(prop.loc, message, "it is ignored")?;
        }
        Ok(())
    }

    // ------------------------------------------------------------------------------------------
    // Values

    fn float(&self, p: &Prop) -> Result<f64> {
        match p.value {
            Value::Float(x) => Ok(x),
            Value::Integer(i) => Ok(i as f64),
            _ => Err(self.error(p.loc, format!("`{}` is {}, not a number", p.name, p.value.kind()), "give a <float>")),
        }
    }

    fn float_or(&self, params: &mut Params, name: &str, default: f64) -> Result<f64> {
        params.get(name).map_or(Ok(default), |p| self.float(p))
    }

    fn integer_or(&self, params: &mut Params, name: &str, default: i64) -> Result<i64> {
        match params.get(name) {
            None => Ok(default),
            Some(Prop { value: Value::Integer(i), .. }) => Ok(*i),
            Some(p) => {
                Err(self.error(p.loc, format!("`{name}` is {}, not an integer", p.value.kind()), "give an <integer>"))
            }
        }
    }

    fn bool_or(&self, params: &mut Params, name: &str, default: bool) -> Result<bool> {
        match params.get(name) {
            None => Ok(default),
            Some(Prop { value: Value::Bool(b), .. }) => Ok(*b),
            Some(p) => {
                Err(self.error(p.loc, format!("`{name}` is {}, not a boolean", p.value.kind()), "give a <boolean>"))
            }
        }
    }

    fn string_or(&self, params: &mut Params, name: &str, default: &str) -> Result<String> {
        match params.get(name) {
            None => Ok(default.to_owned()),
            Some(Prop { value: Value::String(s), .. }) => Ok(s.clone()),
            Some(p) => {
                Err(self.error(p.loc, format!("`{name}` is {}, not a string", p.value.kind()), "give a <string>"))
            }
        }
    }

    fn transform_or_identity(&self, params: &mut Params, name: &str) -> Result<DMat4> {
        match params.get(name) {
            None => Ok(DMat4::IDENTITY),
            Some(Prop { value: Value::Transform(m), .. }) => Ok(*m),
            Some(p) => {
                Err(self.error(p.loc, format!("`{name}` is {}, not a transform", p.value.kind()), "give a <transform>"))
            }
        }
    }

    fn vector(&self, p: &Prop) -> Result<DVec3> {
        match p.value {
            Value::Vector(v) => Ok(v),
            _ => Err(self.error(p.loc, format!("`{}` is {}, not a point", p.name, p.value.kind()), "give a <point>")),
        }
    }

    /// A constant colour: a number, `<rgb>` or `<spectrum>` (reduced to RGB as Mitsuba's RGB variants
    /// do; emitted radiance without the D65 illuminant, unclamped above).
    fn constant_colour(&self, p: &Prop, emitted: bool) -> Result<[f32; 3]> {
        let c = match &p.value {
            Value::Float(x) => [*x; 3],
            Value::Integer(i) => [*i as f64; 3],
            Value::Rgb(c) => *c,
            // A uniform spectrum is not grey in sRGB when emitted (it is not D65): Mitsuba's RGB variants
            // use the sRGB of XYZ (1, 1, 1), and so does reflet.
            Value::Spectrum(Spectrum::Uniform(x)) if emitted => xyz_to_srgb([1.0; 3]).map(|c| c * x),
            Value::Spectrum(Spectrum::Uniform(x)) => [*x; 3],
            Value::Spectrum(Spectrum::Pairs(pairs)) => pairs_to_srgb(pairs, emitted),
            Value::Object(i) => {
                let n = self.node(*i);
                return Err(self.error(
                    p.loc,
                    format!(
                        "`{}` is a <{} type=\"{}\">, where reflet takes a constant colour",
                        p.name, n.tag, n.plugin
                    ),
                    "give an <rgb> or a <spectrum>",
                ));
            }
            other => {
                return Err(self.error(
                    p.loc,
                    format!("`{}` is {}, not a colour", p.name, other.kind()),
                    "give an <rgb>",
                ));
            }
        };
        Ok(c.map(|x| x as f32))
    }

    fn constant_colour_or(&self, params: &mut Params, name: &str, default: f64, emitted: bool) -> Result<[f32; 3]> {
        params.get(name).map_or(Ok([default as f32; 3]), |p| self.constant_colour(p, emitted))
    }

    /// A colour parameter that may be a texture.
    fn colour(&mut self, p: &Prop, uv: Uv) -> Result<ColourDesc> {
        if let Value::Object(i) = p.value {
            let n = self.node(i);
            if n.tag == "texture" || n.tag == "spectrum" {
                return self.texture(i, uv, p);
            }
        }
        Ok(ColourDesc::constant(self.constant_colour(p, false)?))
    }

    fn colour_or(&mut self, params: &mut Params, name: &str, default: f64, uv: Uv) -> Result<ColourDesc> {
        match params.get(name) {
            Some(p) => self.colour(p, uv),
            None => Ok(ColourDesc::constant([default as f32; 3])),
        }
    }

    /// A number parameter that may be a texture (read as one channel).
    fn scalar(&mut self, p: &Prop, uv: Uv) -> Result<ScalarDesc> {
        match p.value {
            Value::Object(_) => match self.colour(p, uv)? {
                ColourDesc::Texture(TextureDesc::Image { file, wrap, filter, scale, offset, encoding, .. }) => {
                    Ok(ScalarDesc::Texture(TextureDesc::Image {
                        file,
                        wrap,
                        filter,
                        scale,
                        offset,
                        encoding,
                        channel: None,
                        factor: None,
                    }))
                }
                ColourDesc::Texture(TextureDesc::Checkerboard { even, odd, scale, offset }) => {
                    Ok(ScalarDesc::Texture(TextureDesc::Checkerboard { even: even.0[0], odd: odd.0[0], scale, offset }))
                }
                ColourDesc::Constant(c) => Ok(ScalarDesc::Constant(c.0[0])),
            },
            _ => Ok(ScalarDesc::Constant(self.float(p)? as f32)),
        }
    }

    fn scalar_or(&mut self, params: &mut Params, name: &str, default: f64, uv: Uv) -> Result<ScalarDesc> {
        match params.get(name) {
            Some(p) => self.scalar(p, uv),
            None => Ok(ScalarDesc::Constant(default as f32)),
        }
    }

    /// `int_ior`/`ext_ior`: a number or a named material.
    fn ior(&self, params: &mut Params, name: &str, default: &str) -> Result<f64> {
        let p = params.get(name);
        let named = match p.map(|p| &p.value) {
            None => default.to_owned(),
            Some(Value::String(s)) => s.to_ascii_lowercase(),
            Some(_) => return self.float(p.unwrap()),
        };
        IORS.iter().find(|(n, _)| *n == named).map(|&(_, v)| v).ok_or_else(|| {
            let names: Vec<&str> = IORS.iter().map(|(n, _)| *n).collect();
            self.error(
                p.map_or(Loc { file: 0, offset: 0 }, |p| p.loc),
                format!("`{named}` is not a material with a known index of refraction"),
                format!("give a number, or one of: {}", names.join(", ")),
            )
        })
    }

    /// A file a plugin names, relative to the scene's folder for the description.
    fn file(&self, p: &Prop) -> Result<String> {
        let Value::String(name) = &p.value else {
            return Err(self.error(
                p.loc,
                format!("`{}` is {}, not a file name", p.name, p.value.kind()),
                "give a <string>",
            ));
        };
        let found = self.doc.resolve(p.loc, name, self.access)?;
        Ok(super::super::relative_path(&found, &self.dir))
    }

    // ------------------------------------------------------------------------------------------
    // The scene

    fn scene(&mut self) -> Result<()> {
        let root = self.node(0);
        let name = self.doc.files[0].name.clone();
        self.desc.info.title = Path::new(&name).file_stem().map(|s| s.to_string_lossy().into_owned());
        // Mitsuba's defaults when the scene has no sensor or integrator: a perspective camera with a
        // 50 mm lens at the origin looking along +z, a 768 × 576 film, 4 independent samples per pixel,
        // and the path tracer.
        self.desc.render.spp = 4;
        self.desc.render.sampler = SamplerDesc::Independent;
        self.desc.render.integrator =
            IntegratorDesc::Path { max_depth: 1024, rr_depth: 5, strategy: StrategyDesc::Mis, clamp_biased: None };
        let mut sensor = false;
        for (prop, child) in root.children() {
            let node = self.node(child);
            match node.tag.as_str() {
                "shape" => self.shape(child, DMat4::IDENTITY)?,
                "emitter" => self.light(child)?,
                "sensor" if sensor => {
                    self.refuse(node.loc, "a second <sensor>: reflet renders one camera".into(), "it is ignored")?
                }
                "sensor" => {
                    self.sensor(child)?;
                    sensor = true;
                }
                "integrator" => self.integrator(child)?,
                // Materials and textures at the top level are used through references, and so are
                // samplers, films and filters with an id (a medium's use is refused where it is used).
                "bsdf" | "texture" | "spectrum" => {}
                "sampler" | "film" | "rfilter" | "medium" | "phase" | "volume" if node.id.is_some() => {}
                _ => {
                    let why = if matches!(node.tag.as_str(), "medium" | "phase" | "volume") {
                        "reflet renders no participating media"
                    } else {
                        "it belongs inside another element"
                    };
                    let message =
                        format!("<{} type=\"{}\"> is not supported at the top level ({why})", node.tag, node.plugin);
                    self.refuse(prop.loc, message, "it is ignored")?
                }
            }
        }
        if !sensor {
            self.default_sensor()?;
        }
        Ok(())
    }

    // ------------------------------------------------------------------------------------------
    // Sensor, film, sampler

    fn default_sensor(&mut self) -> Result<()> {
        let (w, h) = (768u32, 576u32);
        self.desc.render.width = w;
        self.desc.render.height = h;
        let fov_x = fov_x(None, "x", Some(50.0), w as f64 / h as f64).unwrap_or(39.6);
        self.desc.camera.fov_y = fov_y_of(fov_x, w as f64 / h as f64) as f32;
        self.approximate(self.node(0).loc, "the scene has no <sensor>: Mitsuba's default camera (50 mm lens at the origin, looking along +z) and film (768 × 576, Gaussian filter) are used".into());
        self.desc.render.filter = PixelFilterDesc::Gaussian { stddev: 0.5 };
        Ok(())
    }

    fn sensor(&mut self, i: usize) -> Result<()> {
        let node = self.node(i);
        let mut p = Params::new(node);
        match node.plugin.as_str() {
            "perspective" => {}
            "thinlens" => {
                p.ignore(&["aperture_radius", "focus_distance"]);
                self.refuse(
                    node.loc,
                    "the thin-lens camera (<sensor type=\"thinlens\">) is not supported: reflet has a pinhole camera"
                        .into(),
                    "rendered with a pinhole camera, the image lacks the depth of field",
                )?;
            }
            other => {
                return Err(self.error(
                    node.loc,
                    format!("<sensor type=\"{other}\"> is not supported: reflet has a perspective camera"),
                    "use a perspective sensor",
                ));
            }
        }
        // The film first: the field of view depends on its aspect.
        let mut film = None;
        for (prop, child) in node.children() {
            p.read.insert(prop.name.as_str());
            match self.node(child).tag.as_str() {
                "film" => film = Some(child),
                "sampler" => self.sampler(child)?,
                _ => {
                    let c = self.node(child);
                    self.refuse(
                        prop.loc,
                        format!("<{} type=\"{}\"> inside a sensor is not supported", c.tag, c.plugin),
                        "it is ignored",
                    )?;
                }
            }
        }
        let (w, h) = match film {
            Some(f) => self.film(f)?,
            None => {
                self.approximate(node.loc, "the sensor has no <film>: Mitsuba's default 768 × 576 is used".into());
                (768, 576)
            }
        };
        self.desc.render.width = w;
        self.desc.render.height = h;
        let aspect = w as f64 / h as f64;
        let fov = p.get("fov").map(|q| self.float(q)).transpose()?;
        let axis = self.string_or(&mut p, "fov_axis", "x")?.to_ascii_lowercase();
        let focal = match p.get("focal_length") {
            None => None,
            Some(q) => {
                let Value::String(s) = &q.value else {
                    return Err(self.error(
                        q.loc,
                        "`focal_length` is not a string such as \"50mm\"",
                        "write value=\"50mm\"",
                    ));
                };
                Some(s.trim().trim_end_matches("mm").trim().parse::<f64>().map_err(|_| {
                    self.error(q.loc, format!("`{s}` is not a focal length"), "write it in millimetres, e.g. \"35mm\"")
                })?)
            }
        };
        if fov.is_some() && focal.is_some() {
            return Err(self.error(node.loc, "the sensor gives both `fov` and `focal_length`", "keep one of them"));
        }
        let x = fov_x(fov, &axis, if fov.is_none() { Some(focal.unwrap_or(50.0)) } else { None }, aspect).ok_or_else(
            || {
                self.error(
                    node.loc,
                    format!("fov_axis `{axis}` is not x, y, diagonal, smaller or larger"),
                    "choose one of them",
                )
            },
        )?;
        if !(x > 0.0 && x < 180.0) {
            return Err(self.error(
                node.loc,
                format!("a horizontal field of view of {x:.3}° is not in (0°, 180°)"),
                "give a narrower field of view",
            ));
        }
        self.desc.camera.fov_y = fov_y_of(x, aspect) as f32;
        let m = self.transform_or_identity(&mut p, "to_world")?;
        let (position, forward, up) =
            (m.transform_point3(DVec3::ZERO), m.transform_vector3(DVec3::Z), m.transform_vector3(DVec3::Y));
        if m.determinant() < 0.0 {
            let loc = node.get("to_world").map_or(node.loc, |q| q.loc);
            return Err(self.error(
                loc,
                "the camera's to_world mirrors the image (its determinant is negative), which reflet's camera cannot",
                "remove the mirroring scale (e.g. <scale x=\"-1\"/>) from the sensor's transform",
            ));
        }
        self.desc.camera.position = to_f32(position);
        self.desc.camera.look_at = to_f32(position + forward.normalize());
        self.desc.camera.up = to_f32(up.normalize());
        for name in ["principal_point_offset_x", "principal_point_offset_y"] {
            if let Some(q) = p.get(name)
                && self.float(q)? != 0.0
            {
                self.refuse(
                    q.loc,
                    format!("`{name}`: reflet's camera has its principal point at the image's centre"),
                    "the image is not shifted",
                )?;
            }
        }
        let near = self.float_or(&mut p, "near_clip", 1e-2)?;
        let far = self.float_or(&mut p, "far_clip", 1e4)?;
        p.ignore(&["focus_distance", "shutter_open", "shutter_close", "aperture_radius"]);
        if near > 0.1 || far < 1e4 {
            self.approximate(
                node.loc,
                format!("the clipping planes (near {near}, far {far}) are ignored: reflet's camera sees everything"),
            );
        }
        self.finish(p)
    }

    fn film(&mut self, i: usize) -> Result<(u32, u32)> {
        let node = self.node(i);
        if node.plugin != "hdrfilm" {
            self.refuse(node.loc, format!("<film type=\"{}\"> is not supported", node.plugin), "read as an hdrfilm")?;
        }
        let mut p = Params::new(node);
        let mut size = [0u32; 2];
        for (k, (name, default)) in [("width", 768), ("height", 576)].into_iter().enumerate() {
            let v = self.integer_or(&mut p, name, default)?;
            if v <= 0 || v > i64::from(crate::scene::build::MAX_SIDE) {
                let loc = node.get(name).map_or(node.loc, |q| q.loc);
                return Err(self.error(
                    loc,
                    format!("{name} = {v} is out of range"),
                    format!("give 1 … {}", crate::scene::build::MAX_SIDE),
                ));
            }
            size[k] = v as u32;
        }
        let mut filter = None;
        for (prop, child) in node.children() {
            p.read.insert(prop.name.as_str());
            if self.node(child).tag == "rfilter" {
                filter = Some(child);
            }
        }
        // Mitsuba's default reconstruction filter is a Gaussian of σ = 0.5 pixel.
        self.desc.render.filter = PixelFilterDesc::Gaussian { stddev: 0.5 };
        if let Some(f) = filter {
            let rfilter = self.node(f);
            let mut fp = Params::new(rfilter);
            self.desc.render.filter = match rfilter.plugin.as_str() {
                "box" => PixelFilterDesc::Box,
                "tent" => PixelFilterDesc::Tent { radius: self.float_or(&mut fp, "radius", 1.0)? as f32 },
                "gaussian" => PixelFilterDesc::Gaussian { stddev: self.float_or(&mut fp, "stddev", 0.5)? as f32 },
                other => {
                    // Mitchell, Catmull-Rom and Lanczos have negative lobes, which filter importance
                    // sampling cannot give.
                    fp.ignore(&["radius", "b", "c", "lobes"]);
                    self.approximate(
                        rfilter.loc,
                        format!("the {other} pixel filter becomes a Gaussian of σ = 0.5 pixel: reflet's filters are never negative, so edges are a little softer"),
                    );
                    PixelFilterDesc::Gaussian { stddev: 0.5 }
                }
            };
            self.finish(fp)?;
        }
        for name in ["crop_offset_x", "crop_offset_y", "crop_width", "crop_height"] {
            if let Some(q) = p.get(name) {
                self.refuse(q.loc, format!("`{name}`: reflet renders the whole image"), "the whole image is rendered")?;
            }
        }
        p.ignore(&[
            "pixel_format",
            "component_format",
            "file_format",
            "banner",
            "sample_border",
            "compensate",
            "high_quality_edges",
        ]);
        self.finish(p)?;
        Ok((size[0], size[1]))
    }

    fn sampler(&mut self, i: usize) -> Result<()> {
        let node = self.node(i);
        let mut p = Params::new(node);
        self.desc.render.sampler = match node.plugin.as_str() {
            "independent" => SamplerDesc::Independent,
            "stratified" | "multijitter" | "orthogonal" => SamplerDesc::Stratified,
            "ldsampler" => SamplerDesc::Sobol,
            other => {
                self.approximate(
                    node.loc,
                    format!("<sampler type=\"{other}\"> is unknown: reflet's Sobol sampler is used"),
                );
                SamplerDesc::Sobol
            }
        };
        let spp = self.integer_or(&mut p, "sample_count", 4)?;
        if spp <= 0 || spp > i64::from(crate::scene::build::MAX_SPP) {
            let loc = node.get("sample_count").map_or(node.loc, |q| q.loc);
            return Err(self.error(
                loc,
                format!("sample_count = {spp} is out of range"),
                "give a positive sample count",
            ));
        }
        self.desc.render.spp = spp as u32;
        self.desc.render.seed = self.integer_or(&mut p, "seed", 0)?.max(0) as u64;
        p.ignore(&["jitter", "strength", "scramble_seed"]);
        self.finish(p)
    }

    // ------------------------------------------------------------------------------------------
    // Integrator

    fn integrator(&mut self, i: usize) -> Result<()> {
        let node = self.node(i);
        let mut p = Params::new(node);
        match node.plugin.as_str() {
            "path" => {
                let depth = self.integer_or(&mut p, "max_depth", -1)?;
                let rr = self.integer_or(&mut p, "rr_depth", 5)?;
                let loc = node.get("max_depth").map_or(node.loc, |q| q.loc);
                // Mitsuba counts path segments from the camera (1: emitters seen directly), reflet counts
                // bounces (1: direct lighting): reflet's max_depth is Mitsuba's − 1.
                let max_depth = match depth {
                    -1 => 1024,
                    d if d >= 2 => (d - 1).min(1024) as u32,
                    d => {
                        return Err(self.error(
                            loc,
                            format!("max_depth = {d} renders only what the camera sees of the emitters (or nothing), which reflet's path tracer cannot"),
                            "give max_depth ≥ 2 (2 is direct lighting)",
                        ));
                    }
                };
                if self.bool_or(&mut p, "hide_emitters", false)? {
                    let loc = node.get("hide_emitters").unwrap().loc;
                    self.refuse(
                        loc,
                        "hide_emitters: reflet's camera always sees emitters".into(),
                        "emitters stay visible",
                    )?;
                }
                self.desc.render.integrator = IntegratorDesc::Path {
                    max_depth,
                    rr_depth: rr.clamp(1, 1024) as u32,
                    strategy: StrategyDesc::Mis,
                    clamp_biased: None,
                };
            }
            "direct" => {
                let emitter = self.integer_or(&mut p, "emitter_samples", 1)?;
                let bsdf = self.integer_or(&mut p, "bsdf_samples", 1)?;
                let shading = p.get("shading_samples").map(|q| (q.loc, self.float(q)));
                if let Some((loc, _)) = shading {
                    self.approximate(
                        loc,
                        "shading_samples: reflet takes one light and one BSDF sample per pixel sample".into(),
                    );
                }
                let strategy = match (emitter > 0, bsdf > 0) {
                    (true, true) => StrategyDesc::Mis,
                    (true, false) => StrategyDesc::Light,
                    (false, true) => StrategyDesc::Bsdf,
                    (false, false) => {
                        return Err(self.error(
                            node.loc,
                            "a direct integrator without emitter or BSDF samples renders black",
                            "give emitter_samples or bsdf_samples > 0",
                        ));
                    }
                };
                if emitter > 1 || bsdf > 1 {
                    self.approximate(node.loc, format!("{emitter} emitter and {bsdf} BSDF samples per pixel sample become one of each (the same image, with more noise)"));
                }
                if emitter > 1 {
                    // Mitsuba 3's src/integrators/direct.cpp weights a delta emitter's sample by 1, not by
                    // 1 / emitter_samples, so its image of such lights is emitter_samples times too bright.
                    self.approximate(node.loc, format!("Mitsuba's direct integrator adds each of its {emitter} emitter samples of a point, spot or directional light at full weight, so its image of those lights is {emitter} times brighter than the physical one reflet renders"));
                }
                if self.bool_or(&mut p, "hide_emitters", false)? {
                    let loc = node.get("hide_emitters").unwrap().loc;
                    self.refuse(
                        loc,
                        "hide_emitters: reflet's camera always sees emitters".into(),
                        "emitters stay visible",
                    )?;
                }
                // Mitsuba's direct integrator is one bounce with MIS: reflet's path tracer of depth 1.
                self.desc.render.integrator =
                    IntegratorDesc::Path { max_depth: 1, rr_depth: 5, strategy, clamp_biased: None };
            }
            "aov" => {
                let list = self.string_or(&mut p, "aovs", "")?;
                let loc = node.get("aovs").map_or(node.loc, |q| q.loc);
                for entry in list.split(',').map(str::trim).filter(|e| !e.is_empty()) {
                    let kind = entry.rsplit(':').next().unwrap_or(entry);
                    match kind {
                        "albedo" => self.aovs.push("albedo".into()),
                        "sh_normal" => self.aovs.push("normal".into()),
                        "depth" => self.aovs.push("depth".into()),
                        other => self.refuse(
                            loc,
                            format!("the AOV `{other}` is not one reflet writes (albedo, sh_normal, depth)"),
                            "it is not written",
                        )?,
                    }
                }
                let inner: Vec<usize> = node
                    .children()
                    .map(|(q, c)| {
                        p.read.insert(q.name.as_str());
                        c
                    })
                    .collect();
                match inner.first() {
                    Some(&c) => self.integrator(c)?,
                    None => self.approximate(
                        node.loc,
                        "the aov integrator has no inner integrator: the image is path traced".into(),
                    ),
                }
            }
            "moment" => {
                // Mitsuba's moment integrator renders its first nested integrator's image and adds
                // second-moment AOVs (its statistical tests read them): the image is the first one's.
                let inner: Vec<usize> = node
                    .children()
                    .map(|(q, c)| {
                        p.read.insert(q.name.as_str());
                        c
                    })
                    .collect();
                match inner.first() {
                    Some(&c) => self.integrator(c)?,
                    None => {
                        return Err(self.error(
                            node.loc,
                            "the moment integrator has no nested integrator",
                            "nest one, e.g. <integrator type=\"path\"/>",
                        ));
                    }
                }
                let dropped = if inner.len() > 1 { " and the images of its other nested integrators" } else { "" };
                self.approximate(
                    node.loc,
                    format!("the moment integrator renders its first nested integrator's image; its second-moment AOVs{dropped} are not written"),
                );
            }
            other => {
                let message = format!(
                    "<integrator type=\"{other}\"> is not supported: reflet has the path and direct integrators"
                );
                self.refuse(node.loc, message, "rendered by the path tracer")?;
                return Ok(());
            }
        }
        self.finish(p)
    }

    // ------------------------------------------------------------------------------------------
    // Shapes

    /// Shape `i` placed by `parent` (an instance's transform).
    fn shape(&mut self, i: usize, parent: DMat4) -> Result<()> {
        let node = self.node(i);
        let mut p = Params::new(node);
        let to_world = parent * self.transform_or_identity(&mut p, "to_world")?;
        let flip = self.bool_or(&mut p, "flip_normals", false)?;
        // The shape's BSDF and emitter, nested or referenced.
        let (mut bsdf, mut emitter) = (None, None);
        for (prop, child) in node.children() {
            let c = self.node(child);
            match c.tag.as_str() {
                "bsdf" => {
                    p.read.insert(prop.name.as_str());
                    bsdf = Some(child);
                }
                "emitter" => {
                    p.read.insert(prop.name.as_str());
                    emitter = Some(child);
                }
                "medium" => {
                    p.read.insert(prop.name.as_str());
                    self.refuse(
                        prop.loc,
                        format!("the medium `{}`: reflet renders no participating media", prop.name),
                        "the shape is rendered without it",
                    )?;
                }
                _ => {}
            }
        }
        if let Some(b) = bsdf
            && self.node(b).plugin == "null"
        {
            // An invisible surface (a medium's boundary): nothing to render.
            return self.finish(p);
        }
        let emission = match emitter {
            Some(e) => self.area_emitter(e)?,
            None => None,
        };
        let (shape, transform, uv) = match node.plugin.as_str() {
            "obj" | "ply" | "serialized" => {
                let file = match p.get("filename") {
                    Some(q) => self.file(q)?,
                    None => {
                        return Err(self.error(
                            node.loc,
                            format!("<shape type=\"{}\"> needs a `filename`", node.plugin),
                            "add <string name=\"filename\" value=\"…\"/>",
                        ));
                    }
                };
                let index = if node.plugin == "serialized" {
                    let k = self.integer_or(&mut p, "shape_index", 0)?;
                    if k < 0 {
                        let loc = node.get("shape_index").unwrap().loc;
                        return Err(self.error(
                            loc,
                            "shape_index must be ≥ 0",
                            "give the index of the mesh in the file",
                        ));
                    }
                    Some(k as u32)
                } else {
                    None
                };
                let flip_uv = self.bool_or(&mut p, "flip_tex_coords", node.plugin == "obj")?;
                let normals = if self.bool_or(&mut p, "face_normals", false)? {
                    MeshNormalsDesc::Flat
                } else {
                    MeshNormalsDesc::Smooth
                };
                let uv = if flip_uv { Uv::Flipped } else { Uv::Same };
                (ShapeDesc::Mesh { file, index, normals, flip_normals: flip }, matrix(&to_world), uv)
            }
            "sphere" => {
                let center = p.get("center").map(|q| self.vector(q)).transpose()?.unwrap_or(DVec3::ZERO);
                let radius = self.float_or(&mut p, "radius", 1.0)?;
                if flip && (emission.is_some() || bsdf.is_some_and(|b| self.node(b).plugin.contains("dielectric"))) {
                    self.refuse(
                        node.loc,
                        "flip_normals on a sphere that emits or refracts: reflet's spheres face outward".into(),
                        "it faces outward",
                    )?;
                }
                match similarity(&to_world) {
                    Some(s) => {
                        let c = to_world.transform_point3(center);
                        (ShapeDesc::Sphere { center: to_f32(c), radius: (radius * s) as f32 }, None, Uv::Same)
                    }
                    None => (
                        ShapeDesc::Sphere { center: to_f32(center), radius: radius as f32 },
                        matrix(&to_world),
                        Uv::Same,
                    ),
                }
            }
            "rectangle" => {
                let corner = to_world.transform_point3(DVec3::new(-1.0, -1.0, 0.0));
                let (eu, ev) = (
                    to_world.transform_vector3(DVec3::new(2.0, 0.0, 0.0)),
                    to_world.transform_vector3(DVec3::new(0.0, 2.0, 0.0)),
                );
                // reflet's quad faces edge_u × edge_v; Mitsuba's rectangle faces its transformed normal.
                let turned = flip ^ (to_world.determinant() < 0.0);
                let (eu, ev) = if turned { (ev, eu) } else { (eu, ev) };
                (ShapeDesc::Quad { corner: to_f32(corner), edge_u: to_f32(eu), edge_v: to_f32(ev) }, None, Uv::Same)
            }
            "disk" => {
                let normal = (to_world.inverse().transpose().transform_vector3(DVec3::Z)
                    * if flip { -1.0 } else { 1.0 })
                .normalize();
                match similarity(&to_world) {
                    Some(s) => (
                        ShapeDesc::Disk {
                            center: to_f32(to_world.transform_point3(DVec3::ZERO)),
                            normal: to_f32(normal),
                            radius: s as f32,
                        },
                        None,
                        Uv::Same,
                    ),
                    None => (
                        ShapeDesc::Disk {
                            center: [0.0; 3],
                            normal: [0.0, 0.0, if flip { -1.0 } else { 1.0 }],
                            radius: 1.0,
                        },
                        matrix(&to_world),
                        Uv::Same,
                    ),
                }
            }
            "cylinder" => self.cylinder(node, &mut p, to_world, flip)?,
            "cube" => {
                let material = self.shape_material(bsdf, Uv::Same, node.loc)?;
                let data = crate::geometry::mesh::generate::cube();
                let turned = flip ^ (to_world.determinant() < 0.0);
                for t in &data.indices {
                    let mut v = t.map(|k| to_f32(to_world.transform_point3(data.positions[k as usize].as_dvec3())));
                    if turned {
                        v.swap(1, 2);
                    }
                    self.desc.objects.push(ObjectDesc {
                        shape: ShapeDesc::Triangle { vertices: v },
                        material: Some(material.clone()),
                        transform: None,
                        emission: emission.map(RgbDesc),
                        two_sided: None,
                    });
                }
                return self.finish(p);
            }
            "shapegroup" => {
                // Drawn only through instances.
                for (prop, _) in node.children() {
                    p.read.insert(prop.name.as_str());
                }
                return self.finish(p);
            }
            "instance" => {
                let group = node.children().find(|(_, c)| self.node(*c).plugin == "shapegroup");
                let Some((prop, g)) = group else {
                    return Err(self.error(
                        node.loc,
                        "an instance needs a <ref> to a shapegroup",
                        "add <ref id=\"GROUP\"/>",
                    ));
                };
                p.read.insert(prop.name.as_str());
                let members: Vec<usize> =
                    self.node(g).children().filter(|(_, c)| self.node(*c).tag == "shape").map(|(_, c)| c).collect();
                for member in members {
                    self.shape(member, to_world)?;
                }
                return self.finish(p);
            }
            "merge" => {
                let members: Vec<usize> = node
                    .children()
                    .filter(|(_, c)| self.node(*c).tag == "shape")
                    .map(|(q, c)| {
                        p.read.insert(q.name.as_str());
                        c
                    })
                    .collect();
                for member in members {
                    self.shape(member, to_world)?;
                }
                return self.finish(p);
            }
            other => {
                let message = format!(
                    "<shape type=\"{other}\"> is not supported (reflet has meshes, spheres, rectangles, disks, cubes and cylinders)"
                );
                for (q, _) in node.children() {
                    p.read.insert(q.name.as_str());
                }
                return self.refuse(node.loc, message, "the shape is left out of the image");
            }
        };
        if matches!(shape, ShapeDesc::Quad { .. } | ShapeDesc::Disk { .. })
            && flip
            && matches!(shape, ShapeDesc::Disk { .. })
        {
            // (the disk's flip is in its normal)
        }
        let material = self.shape_material(bsdf, uv, node.loc)?;
        if matches!(node.plugin.as_str(), "sphere" | "disk")
            && self.desc.materials.get(&material).is_some_and(|m| is_textured(&m.model))
        {
            self.refuse(
                node.loc,
                format!("a textured <shape type=\"{}\">: its texture coordinates differ from reflet's", node.plugin),
                "the texture is laid out differently",
            )?;
        }
        self.desc.objects.push(ObjectDesc {
            shape,
            material: Some(material),
            transform,
            emission: emission.map(RgbDesc),
            two_sided: None,
        });
        self.finish(p)
    }

    /// Mitsuba's `cylinder`: p0, p1 and radius in its object space, placed by `to_world`, as reflet's
    /// own cylinder under the same transform (so the texture's seam stays where Mitsuba puts it).
    fn cylinder(&mut self, node: &Node, p: &mut Params<'_>, to_world: DMat4, flip: bool) -> Result<ShapeParts> {
        let p0 = p.get("p0").map(|q| self.vector(q)).transpose()?.unwrap_or(DVec3::ZERO);
        let p1 = p.get("p1").map(|q| self.vector(q)).transpose()?.unwrap_or(DVec3::Z);
        let radius = self.float_or(p, "radius", 1.0)?;
        let at = |name: &str| node.get(name).map_or(node.loc, |q| q.loc);
        if !(radius > 0.0 && radius.is_finite()) {
            return Err(self.error(
                at("radius"),
                format!("the cylinder's radius is {radius}"),
                "give a radius > 0 (Mitsuba turns a negative one into flip_normals: write that instead)",
            ));
        }
        let axis = p1 - p0;
        if !axis.is_finite() || axis.length() <= 1e-6 * p0.abs().max(p1.abs()).max_element().max(radius) {
            return Err(self.error(
                at("p1"),
                format!("the cylinder's ends p0 and p1 are the same point ({}, {}, {})", p1.x, p1.y, p1.z),
                "give the two ends of its axis (Mitsuba's defaults are p0 = (0, 0, 0), p1 = (0, 0, 1))",
            ));
        }
        // Mitsuba keeps only the rotation and translation of to_world · translate(p0) · frame · scale(r,
        // r, length) and reads the radius and length off its scale (warning when that is not a scale
        // along the local axes): reflet applies the whole matrix, the same shape where Mitsuba's holds.
        let (s, t) = crate::geometry::cylinder::basis(axis.normalize());
        let linear = glam::DMat3::from_mat4(to_world);
        let [x, y, z] = [linear * s, linear * t, linear * axis.normalize()];
        let scale = x.length().max(y.length()).max(z.length());
        let tol = 1e-6 * scale * scale;
        if (x.length_squared() - y.length_squared()).abs() > tol
            || x.dot(y).abs() > tol
            || x.dot(z).abs() > tol
            || y.dot(z).abs() > tol
        {
            self.approximate(
                at("to_world"),
                "the cylinder's to_world shears it or scales it unevenly across its axis: reflet draws the \
                 elliptic tube that transform makes, Mitsuba a round one (it warns: \"'to_world' transform \
                 shouldn't contain any shearing\")"
                    .into(),
            );
        }
        let shape = ShapeDesc::Cylinder { p0: to_f32(p0), p1: to_f32(p1), radius: radius as f32, flip_normals: flip };
        Ok((shape, matrix(&to_world), Uv::Same))
    }

    /// The radiance of an area emitter attached to a shape.
    fn area_emitter(&mut self, i: usize) -> Result<Option<[f32; 3]>> {
        let node = self.node(i);
        if node.plugin != "area" {
            let message =
                format!("<emitter type=\"{}\"> inside a shape: only area emitters belong to shapes", node.plugin);
            self.refuse(node.loc, message, "the shape does not emit")?;
            return Ok(None);
        }
        let mut p = Params::new(node);
        let radiance = match p.get("radiance") {
            Some(q) if matches!(q.value, Value::Object(_)) => {
                self.refuse(
                    q.loc,
                    "a textured area emitter: reflet's emission is one colour".into(),
                    "it emits white",
                )?;
                [1.0; 3]
            }
            Some(q) => self.constant_colour(q, true)?,
            None => [1.0; 3],
        };
        self.finish(p)?;
        Ok(Some(radiance))
    }

    fn shape_material(&mut self, bsdf: Option<usize>, uv: Uv, loc: Loc) -> Result<String> {
        match bsdf {
            Some(b) => self.material(b, uv),
            None => {
                let _ = loc;
                if let Some(name) = &self.default_material {
                    return Ok(name.clone());
                }
                // Mitsuba's default BSDF: a diffuse of reflectance 0.5.
                let name = self.unique_name("default-diffuse");
                // One-sided, as every Mitsuba BSDF outside a twosided.
                let model = MaterialDesc::Lambert { reflectance: ColourDesc::constant([0.5; 3]), normal_map: None };
                self.desc.materials.insert(name.clone(), SceneMaterialDesc { sides: SidesDesc::Front, ..model.into() });
                self.default_material = Some(name.clone());
                Ok(name)
            }
        }
    }

    fn unique_name(&self, base: &str) -> String {
        let mut name = base.to_owned();
        let mut k = 2;
        while self.desc.materials.contains_key(&name) {
            name = format!("{base}-{k}");
            k += 1;
        }
        name
    }

    // ------------------------------------------------------------------------------------------
    // BSDFs

    /// The material of BSDF node `i` for shapes of texture convention `uv`.
    fn material(&mut self, i: usize, uv: Uv) -> Result<String> {
        if let Some(name) = self.materials.get(&(i, uv)) {
            return Ok(name.clone());
        }
        let model = self.bsdf(i, uv)?;
        // A material without textures is the same under either convention.
        let other = (i, if uv == Uv::Same { Uv::Flipped } else { Uv::Same });
        if !is_textured(&model)
            && let Some(name) = self.materials.get(&other)
        {
            let name = name.clone();
            self.materials.insert((i, uv), name.clone());
            return Ok(name);
        }
        let node = self.node(i);
        let base = node.id.clone().unwrap_or_else(|| format!("{}-{i}", node.plugin));
        let base = if self.materials.contains_key(&other) { format!("{base}-v-flipped") } else { base };
        let name = self.unique_name(&base);
        let sides = if matches!(model, MaterialDesc::Glass { .. }) { SidesDesc::Both } else { self.sides(i) };
        self.desc.materials.insert(name.clone(), SceneMaterialDesc { sides, ..model.into() });
        self.materials.insert((i, uv), name.clone());
        Ok(name)
    }

    /// Which sides BSDF node `i` reflects on: Mitsuba's BSDFs reflect on the side of the shading normal
    /// only (their `eval` and `sample` return 0 when cos θi ≤ 0), unless wrapped in `twosided`; its
    /// dielectrics have two sides by nature. Wrappers (normal and bump maps, masks, blends) take their
    /// first nested BSDF's sides.
    fn sides(&self, i: usize) -> SidesDesc {
        let node = self.node(i);
        match node.plugin.as_str() {
            "twosided" => SidesDesc::Both,
            "dielectric" | "roughdielectric" | "thindielectric" => SidesDesc::Both,
            "normalmap" | "bumpmap" | "mask" | "blendbsdf" => {
                match node.children().find(|(_, c)| self.node(*c).tag == "bsdf") {
                    Some((_, c)) => self.sides(c),
                    None => SidesDesc::Front,
                }
            }
            _ => SidesDesc::Front,
        }
    }

    fn bsdf(&mut self, i: usize, uv: Uv) -> Result<MaterialDesc> {
        let node = self.node(i);
        let mut p = Params::new(node);
        let model = match node.plugin.as_str() {
            "diffuse" => {
                MaterialDesc::Lambert { reflectance: self.colour_or(&mut p, "reflectance", 0.5, uv)?, normal_map: None }
            }
            "twosided" => {
                // Both sides reflect alike: the material's `sides` (see `sides`) is reflet's default.
                let inner: Vec<(&Prop, usize)> = node.children().filter(|(_, c)| self.node(*c).tag == "bsdf").collect();
                for (q, _) in &inner {
                    p.read.insert(q.name.as_str());
                }
                if inner.len() > 1 {
                    self.refuse(
                        inner[1].0.loc,
                        "a twosided BSDF with a different BSDF on each side: reflet's surfaces have one".into(),
                        "both sides use the first",
                    )?;
                }
                let Some(&(_, c)) = inner.first() else {
                    return Err(self.error(node.loc, "a twosided BSDF needs a BSDF inside", "nest one"));
                };
                let m = self.bsdf(c, uv)?;
                self.finish(p)?;
                return Ok(m);
            }
            "conductor" | "roughconductor" => self.conductor(node, &mut p, uv)?,
            "dielectric" | "roughdielectric" | "thindielectric" => {
                let int = self.ior(&mut p, "int_ior", "bk7")?;
                let ext = self.ior(&mut p, "ext_ior", "air")?;
                let transmittance = self.colour_or(&mut p, "specular_transmittance", 1.0, uv)?;
                if let Some(q) = p.get("specular_reflectance")
                    && self.constant_colour(q, false).ok() != Some([1.0; 3])
                {
                    self.refuse(
                        q.loc,
                        "specular_reflectance ≠ 1 on a dielectric: reflet's glass reflects by the Fresnel term alone"
                            .into(),
                        "it reflects as if it were 1",
                    )?;
                }
                let ior = if node.plugin == "thindielectric" {
                    self.refuse(
                        node.loc,
                        "the thin dielectric (thindielectric) is not supported: reflet has no thin sheet of glass"
                            .into(),
                        "rendered as a clear pane of index 1 that neither reflects nor bends light",
                    )?;
                    1.0
                } else {
                    if node.plugin == "roughdielectric" {
                        p.ignore(&["distribution", "alpha", "alpha_u", "alpha_v", "sample_visible"]);
                        self.refuse(
                            node.loc,
                            "the rough dielectric (roughdielectric) is not supported: reflet's glass is smooth".into(),
                            "rendered as smooth glass, the image lacks the blur of its reflections and refractions",
                        )?;
                    }
                    int / ext
                };
                MaterialDesc::Glass { ior: ior as f32, transmittance, normal_map: None }
            }
            "plastic" | "roughplastic" => {
                let int = self.ior(&mut p, "int_ior", "polypropylene")?;
                let ext = self.ior(&mut p, "ext_ior", "air")?;
                let diffuse = self.colour_or(&mut p, "diffuse_reflectance", 0.5, uv)?;
                if let Some(q) = p.get("specular_reflectance")
                    && self.constant_colour(q, false).ok() != Some([1.0; 3])
                {
                    self.refuse(
                        q.loc,
                        "specular_reflectance ≠ 1: reflet's plastic coat reflects by the Fresnel term alone".into(),
                        "it reflects as if it were 1",
                    )?;
                }
                let nonlinear = self.bool_or(&mut p, "nonlinear", false)?;
                let roughness = if node.plugin == "roughplastic" {
                    let (alpha, _) = self.microfacet(node, &mut p)?;
                    alpha.sqrt()
                } else {
                    0.0
                };
                self.approximate(
                    node.loc,
                    format!(
                        "{} becomes reflet's rough-plastic (GGX coat{}, Kelemen's energy coupling of the diffuse base{}): the base is lit a little differently",
                        node.plugin,
                        if node.plugin == "plastic" { " of roughness 0" } else { "" },
                        if nonlinear { ", without Mitsuba's nonlinear internal scattering" } else { "" }
                    ),
                );
                MaterialDesc::RoughPlastic {
                    diffuse,
                    roughness: ScalarDesc::Constant(roughness as f32),
                    ior: (int / ext) as f32,
                    normal_map: None,
                }
            }
            "principled" => {
                let base_color = self.colour_or(&mut p, "base_color", 0.5, uv)?;
                let roughness = self.scalar_or(&mut p, "roughness", 0.5, uv)?;
                let metallic = self.scalar_or(&mut p, "metallic", 0.0, uv)?;
                for (name, default) in [("specular", 0.5)] {
                    if let Some(q) = p.get(name)
                        && self.float(q).ok() != Some(default)
                    {
                        self.approximate(
                            q.loc,
                            format!(
                                "`{name}` ≠ {default}: reflet's metal-rough dielectric has F0 = 0.04 (specular 0.5)"
                            ),
                        );
                    }
                }
                for name in [
                    "anisotropic",
                    "sheen",
                    "clearcoat",
                    "spec_trans",
                    "flatness",
                    "spec_tint",
                    "sheen_tint",
                    "clearcoat_gloss",
                ] {
                    if let Some(q) = p.get(name)
                        && self.float(q).ok() != Some(0.0)
                    {
                        self.refuse(
                            q.loc,
                            format!("the principled BSDF's `{name}` is not supported by reflet's metal-rough model"),
                            "the lobe is left out",
                        )?;
                    }
                }
                p.ignore(&[
                    "eta",
                    "main_specular_sampling_rate",
                    "clearcoat_sampling_rate",
                    "diffuse_reflectance_sampling_rate",
                ]);
                self.approximate(node.loc, "principled becomes reflet's metal-rough (glTF's BRDF: Lambert diffuse instead of Disney's retro-reflective one, height-correlated Smith G)".into());
                MaterialDesc::MetalRough { base_color, metallic, roughness, multiscatter: false, normal_map: None }
            }
            "normalmap" => {
                let map = match p.get("normalmap") {
                    Some(q) => self.colour(q, uv)?,
                    None => {
                        return Err(self.error(
                            node.loc,
                            "a normalmap BSDF needs its `normalmap` texture",
                            "add <texture name=\"normalmap\" type=\"bitmap\">",
                        ));
                    }
                };
                let ColourDesc::Texture(TextureDesc::Image { file, wrap, filter, scale, offset, .. }) = map else {
                    return Err(self.error(
                        node.loc,
                        "the normal map must be a bitmap texture",
                        "give a <texture type=\"bitmap\">",
                    ));
                };
                let inner = node.children().find(|(_, c)| self.node(*c).tag == "bsdf");
                let Some((q, c)) = inner else {
                    return Err(self.error(node.loc, "a normalmap BSDF needs a BSDF inside", "nest one"));
                };
                p.read.insert(q.name.as_str());
                let mut m = self.bsdf(c, uv)?;
                set_normal_map(&mut m, NormalMapDesc { file, strength: 1.0, wrap, filter, scale, offset });
                m
            }
            "bumpmap" | "mask" => {
                let inner = node.children().find(|(_, c)| self.node(*c).tag == "bsdf");
                for (q, _) in node.children() {
                    p.read.insert(q.name.as_str());
                }
                p.ignore(&["scale", "opacity"]);
                let what = if node.plugin == "bumpmap" {
                    ("bump maps (bumpmap) are not supported: reflet reads normal maps", "rendered without the bumps")
                } else {
                    ("opacity masks (mask) are not supported", "rendered opaque")
                };
                self.refuse(node.loc, what.0.into(), what.1)?;
                let Some((_, c)) = inner else {
                    return Err(self.error(
                        node.loc,
                        format!("a {} BSDF needs a BSDF inside", node.plugin),
                        "nest one",
                    ));
                };
                self.bsdf(c, uv)?
            }
            "blendbsdf" => {
                let inner: Vec<usize> = node
                    .children()
                    .filter(|(_, c)| self.node(*c).tag == "bsdf")
                    .map(|(q, c)| {
                        p.read.insert(q.name.as_str());
                        c
                    })
                    .collect();
                let weight = match p.get("weight") {
                    Some(q) if !matches!(q.value, Value::Object(_)) => self.float(q)?,
                    _ => 0.5,
                };
                self.refuse(
                    node.loc,
                    "blends of BSDFs (blendbsdf) are not supported: reflet's materials are single models".into(),
                    "the BSDF with the larger weight is used",
                )?;
                let Some(&c) = inner.get(usize::from(weight > 0.5)) else {
                    return Err(self.error(node.loc, "a blendbsdf needs two BSDFs inside", "nest two"));
                };
                self.bsdf(c, uv)?
            }
            other => {
                let message = format!("<bsdf type=\"{other}\"> is not supported by reflet");
                for (q, _) in node.children() {
                    p.read.insert(q.name.as_str());
                }
                p.read.extend(node.props.iter().map(|q| q.name.as_str()));
                self.refuse(node.loc, message, "rendered as a grey diffuse surface")?;
                MaterialDesc::Lambert { reflectance: ColourDesc::constant([0.5; 3]), normal_map: None }
            }
        };
        self.finish(p)?;
        Ok(model)
    }

    /// A microfacet distribution's α (isotropic, or the two anisotropic ones).
    fn microfacet(&mut self, node: &Node, p: &mut Params) -> Result<(f64, Option<(f64, f64)>)> {
        let distribution = self.string_or(p, "distribution", "beckmann")?.to_ascii_lowercase();
        match distribution.as_str() {
            "ggx" => {}
            "beckmann" => self.approximate(
                node.get("distribution").map_or(node.loc, |q| q.loc),
                format!(
                    "{}: Mitsuba's default Beckmann distribution becomes GGX of the same α (GGX has longer tails)",
                    node.plugin
                ),
            ),
            other => {
                let loc = node.get("distribution").unwrap().loc;
                return Err(self.error(
                    loc,
                    format!("`{other}` is not a microfacet distribution"),
                    "use ggx or beckmann",
                ));
            }
        }
        p.ignore(&["sample_visible"]);
        let alpha = |s: &Self, q: &Prop| -> Result<f64> {
            if matches!(q.value, Value::Object(_)) {
                return Err(s.error(
                    q.loc,
                    format!("a textured `{}`: reflet's roughness textures hold r = √α, not α", q.name),
                    "give a constant α",
                ));
            }
            let a = s.float(q)?;
            if !(0.0..=1.0).contains(&a) {
                return Err(s.error(
                    q.loc,
                    format!("{} = {a}: reflet's roughness covers α in [0, 1]", q.name),
                    "give α in [0, 1]",
                ));
            }
            Ok(a)
        };
        let (u, v) = (p.get("alpha_u"), p.get("alpha_v"));
        match (u, v) {
            (Some(u), Some(v)) => Ok((0.0, Some((alpha(self, u)?, alpha(self, v)?)))),
            (None, None) => Ok((p.get("alpha").map(|q| alpha(self, q)).transpose()?.unwrap_or(0.1), None)),
            _ => Err(self.error(node.loc, "give both alpha_u and alpha_v, or alpha", "add the missing one")),
        }
    }

    fn conductor(&mut self, node: &Node, p: &mut Params, _uv: Uv) -> Result<MaterialDesc> {
        let material = self.string_or(p, "material", "none")?;
        let (eta, k) = match (p.get("eta"), p.get("k")) {
            (None, None) => {
                let loc = node.get("material").map_or(node.loc, |q| q.loc);
                super::conductor(&material).ok_or_else(|| {
                    let names: Vec<&str> = super::CONDUCTORS.iter().map(|c| c.0).collect();
                    let help = match crate::scene::error::closest(&material, names.iter().copied()) {
                        Some(near) => format!("did you mean `{near}`?"),
                        None => format!("the materials are: {}", names.join(", ")),
                    };
                    self.error(loc, format!("`{material}` is not one of Mitsuba's conductors"), help)
                })?
            }
            (e, k) => {
                if material != "none" {
                    return Err(self.error(
                        node.loc,
                        "a conductor takes either (eta, k) or a material, not both",
                        "keep one",
                    ));
                }
                let eta = e.map(|q| self.constant_colour(q, true)).transpose()?.unwrap_or([0.0; 3]);
                let k = k.map(|q| self.constant_colour(q, true)).transpose()?.unwrap_or([1.0; 3]);
                (eta, k)
            }
        };
        if let Some(q) = p.get("specular_reflectance")
            && self.constant_colour(q, false).ok() != Some([1.0; 3])
        {
            if node.plugin == "conductor" && eta == [0.0; 3] && k == [1.0; 3] {
                let c = self.colour(q, _uv)?;
                return Ok(MaterialDesc::Mirror { reflectance: c, normal_map: None });
            }
            self.refuse(
                q.loc,
                "specular_reflectance ≠ 1 on a conductor with a Fresnel term: reflet's conductors have no tint".into(),
                "it is left out",
            )?;
        }
        let (roughness, anisotropic) = if node.plugin == "roughconductor" {
            let (alpha, aniso) = self.microfacet(node, p)?;
            (alpha.sqrt(), aniso.map(|(u, v)| (u.sqrt(), v.sqrt())))
        } else {
            if eta == [0.0; 3] && k == [1.0; 3] {
                return Ok(MaterialDesc::Mirror { reflectance: ColourDesc::constant([1.0; 3]), normal_map: None });
            }
            self.approximate(node.loc, "a smooth conductor becomes a GGX conductor of roughness 0 (α = 10⁻³)".into());
            (0.0, None)
        };
        let scalar = |x: f64| Some(ScalarDesc::Constant(x as f32));
        Ok(MaterialDesc::Conductor {
            metal: None,
            eta: Some(RgbDesc(eta)),
            k: Some(RgbDesc(k)),
            base_color: None,
            specular_color: None,
            roughness: if anisotropic.is_none() { scalar(roughness) } else { None },
            roughness_u: anisotropic.and_then(|(u, _)| scalar(u)),
            roughness_v: anisotropic.and_then(|(_, v)| scalar(v)),
            multiscatter: false,
            normal_map: None,
        })
    }

    // ------------------------------------------------------------------------------------------
    // Textures

    /// A texture node used for a colour, laid out for shapes of convention `uv`.
    fn texture(&mut self, i: usize, uv: Uv, used: &Prop) -> Result<ColourDesc> {
        let node = self.node(i);
        let mut p = Params::new(node);
        let to_uv = self.transform_or_identity(&mut p, "to_uv")?;
        let (s, o) = (DVec3::new(to_uv.x_axis.x, to_uv.y_axis.y, 1.0), to_uv.w_axis);
        if to_uv.y_axis.x != 0.0 || to_uv.x_axis.y != 0.0 {
            let loc = node.get("to_uv").unwrap().loc;
            return Err(self.error(
                loc,
                "to_uv rotates or shears the texture; reflet's textures take a scale and an offset",
                "keep only scale and translate in to_uv",
            ));
        }
        let (sx, sy, ox, oy) = (s.x as f32, s.y as f32, o.x as f32, o.y as f32);
        let desc = match node.plugin.as_str() {
            "bitmap" => {
                let file = match p.get("filename") {
                    Some(q) => self.file(q)?,
                    None => {
                        return Err(self.error(
                            node.loc,
                            "a bitmap needs a `filename`",
                            "add <string name=\"filename\" value=\"…\"/>",
                        ));
                    }
                };
                let raw = self.bool_or(&mut p, "raw", false)?;
                let filter = match self.string_or(&mut p, "filter_type", "bilinear")?.as_str() {
                    "nearest" => FilterDesc::Nearest,
                    "bilinear" => FilterDesc::Bilinear,
                    other => {
                        return Err(self.error(
                            node.loc,
                            format!("filter_type `{other}` is not nearest or bilinear"),
                            "choose one",
                        ));
                    }
                };
                let wrap = match self.string_or(&mut p, "wrap_mode", "repeat")?.as_str() {
                    "repeat" => WrapModeDesc::Repeat,
                    "mirror" => WrapModeDesc::Mirror,
                    "clamp" => WrapModeDesc::Clamp,
                    other => {
                        return Err(self.error(
                            node.loc,
                            format!("wrap_mode `{other}` is not repeat, mirror or clamp"),
                            "choose one",
                        ));
                    }
                };
                p.ignore(&["format", "accel"]);
                let float_image = [".exr", ".hdr", ".pfm"].iter().any(|e| file.to_ascii_lowercase().ends_with(e));
                // The image row from the top that reflet reads is 1 − its v; Mitsuba reads v (after to_uv).
                let (scale, offset) = match uv {
                    Uv::Same => ([sx, -sy], [ox, 1.0 - oy]),
                    Uv::Flipped => ([sx, sy], [ox, 1.0 - sy - oy]),
                };
                TextureDesc::Image {
                    file,
                    wrap: WrapDesc([wrap; 2]),
                    filter,
                    scale: UvScaleDesc(scale),
                    offset,
                    // Mitsuba linearises 8-bit images unless `raw`, whatever they are used for.
                    encoding: Some(if raw || float_image { EncodingDesc::Linear } else { EncodingDesc::Srgb }),
                    channel: None,
                    factor: None,
                }
            }
            "checkerboard" => {
                let even = self.constant_colour_or(&mut p, "color0", 0.4, false)?;
                let odd = self.constant_colour_or(&mut p, "color1", 0.2, false)?;
                // Mitsuba: color0 where frac(u) and frac(v) fall on the same side of ½, reflet's `even`.
                let (scale, offset) = match uv {
                    Uv::Same => ([sx, sy], [ox, oy]),
                    Uv::Flipped => ([sx, -sy], [ox, sy + oy]),
                };
                TextureDesc::Checkerboard { even: RgbDesc(even), odd: RgbDesc(odd), scale: UvScaleDesc(scale), offset }
            }
            other => {
                for q in &node.props {
                    p.read.insert(q.name.as_str());
                }
                self.refuse(
                    used.loc,
                    format!(
                        "<texture type=\"{other}\"> is not supported (reflet has bitmap and checkerboard textures)"
                    ),
                    "its mean is replaced by grey 0.5",
                )?;
                return Ok(ColourDesc::constant([0.5; 3]));
            }
        };
        self.finish(p)?;
        Ok(ColourDesc::Texture(desc))
    }

    // ------------------------------------------------------------------------------------------
    // Emitters

    fn light(&mut self, i: usize) -> Result<()> {
        let node = self.node(i);
        let mut p = Params::new(node);
        let to_world = self.transform_or_identity(&mut p, "to_world")?;
        let light = match node.plugin.as_str() {
            // Attached to shapes through references; one at the top level lights nothing.
            "area" => {
                p.read.extend(node.props.iter().map(|q| q.name.as_str()));
                return Ok(());
            }
            "point" => {
                let position = match p.get("position") {
                    Some(q) => self.vector(q)?,
                    None => to_world.transform_point3(DVec3::ZERO),
                };
                LightDesc::Point {
                    position: to_f32(position),
                    intensity: RgbDesc(self.constant_colour_or(&mut p, "intensity", 1.0, true)?),
                }
            }
            "spot" => {
                let cutoff = self.float_or(&mut p, "cutoff_angle", 20.0)?;
                let beam = self.float_or(&mut p, "beam_width", cutoff * 0.75)?;
                if let Some(q) = p.get("texture") {
                    self.refuse(q.loc, "a textured spot light is not supported".into(), "it shines uniformly")?;
                }
                self.approximate(node.loc, "the spot light's falloff from beam_width to cutoff_angle is linear in angle in Mitsuba and a smoothstep in reflet".into());
                LightDesc::Spot {
                    position: to_f32(to_world.transform_point3(DVec3::ZERO)),
                    direction: to_f32(to_world.transform_vector3(DVec3::Z)),
                    intensity: RgbDesc(self.constant_colour_or(&mut p, "intensity", 1.0, true)?),
                    inner_angle: beam.min(cutoff) as f32,
                    outer_angle: cutoff as f32,
                }
            }
            "directional" => {
                let direction = match p.get("direction") {
                    Some(q) => self.vector(q)?,
                    None => to_world.transform_vector3(DVec3::Z),
                };
                LightDesc::Directional {
                    direction: to_f32(direction),
                    irradiance: RgbDesc(self.constant_colour_or(&mut p, "irradiance", 1.0, true)?),
                }
            }
            "constant" => LightDesc::Environment {
                radiance: Some(RgbDesc(self.constant_colour_or(&mut p, "radiance", 1.0, true)?)),
                file: None,
                scale: 1.0,
                rotation: 0.0,
                transform: None,
            },
            "envmap" => {
                let file = match p.get("filename") {
                    Some(q) => self.file(q)?,
                    None => {
                        return Err(self.error(
                            node.loc,
                            "an envmap needs a `filename`",
                            "add <string name=\"filename\" value=\"…\"/>",
                        ));
                    }
                };
                let scale = self.float_or(&mut p, "scale", 1.0)?;
                p.ignore(&["filter_type", "mis_compensation"]);
                // Mitsuba's u = atan2(x, −z)/2π is reflet's − ½ (its centre looks along +z, reflet's along
                // −z): reflet's map is Mitsuba's turned half a turn about y, then placed by to_world.
                let turned = to_world * DMat4::from_rotation_y(std::f64::consts::PI);
                let rotation = DMat4::from_mat3(glam::DMat3::from_mat4(turned));
                let linear = glam::DMat3::from_mat4(turned);
                let orthonormal = (linear.transpose() * linear - glam::DMat3::IDENTITY)
                    .to_cols_array()
                    .iter()
                    .all(|x| x.abs() < 1e-3);
                if !orthonormal || linear.determinant() < 0.0 {
                    let loc = node.get("to_world").map_or(node.loc, |q| q.loc);
                    return Err(self.error(
                        loc,
                        "the envmap's to_world scales, shears or mirrors it; reflet takes a rotation",
                        "keep only rotations in the transform",
                    ));
                }
                self.approximate(node.loc, "the environment map is looked up per texel (Mitsuba interpolates bilinearly): the visible background is a little blockier".into());
                LightDesc::Environment {
                    radiance: None,
                    file: Some(file),
                    scale: scale as f32,
                    rotation: 0.0,
                    transform: Some(TransformDesc { matrix: Some(rows(&rotation)), ..Default::default() }),
                }
            }
            other => {
                p.read.extend(node.props.iter().map(|q| q.name.as_str()));
                let message = format!(
                    "<emitter type=\"{other}\"> is not supported (reflet has point, spot, directional, area, constant and envmap emitters)"
                );
                return self.refuse(node.loc, message, "the scene is rendered without it");
            }
        };
        self.desc.lights.push(light);
        self.finish(p)
    }
}

fn is_textured(m: &MaterialDesc) -> bool {
    let json = serde_json::to_string(m).unwrap_or_default();
    json.contains("\"type\":\"image\"") || json.contains("\"type\":\"checkerboard\"") || m.normal_map().is_some()
}

fn set_normal_map(m: &mut MaterialDesc, map: NormalMapDesc) {
    match m {
        MaterialDesc::Lambert { normal_map, .. }
        | MaterialDesc::OrenNayar { normal_map, .. }
        | MaterialDesc::Plastic { normal_map, .. }
        | MaterialDesc::CookTorrance { normal_map, .. }
        | MaterialDesc::Conductor { normal_map, .. }
        | MaterialDesc::MetalRough { normal_map, .. }
        | MaterialDesc::RoughPlastic { normal_map, .. }
        | MaterialDesc::Mirror { normal_map, .. }
        | MaterialDesc::Measured { normal_map, .. }
        | MaterialDesc::Glass { normal_map, .. } => *normal_map = Some(map),
    }
}

/// Mitsuba's `parse_fov`: the horizontal field of view in degrees from `fov` along `axis`, or from a
/// 35 mm `focal_length` (along the diagonal); `None` for an unknown axis.
fn fov_x(fov: Option<f64>, axis: &str, focal: Option<f64>, aspect: f64) -> Option<f64> {
    let (fov, axis) = match (fov, focal) {
        (Some(f), _) => (f, axis),
        (None, Some(mm)) => {
            (2.0 * ((36.0f64 * 36.0 + 24.0 * 24.0).sqrt() / (2.0 * mm)).atan().to_degrees(), "diagonal")
        }
        (None, None) => return None,
    };
    let axis = match axis {
        "smaller" if aspect > 1.0 => "y",
        "smaller" => "x",
        "larger" if aspect > 1.0 => "x",
        "larger" => "y",
        a => a,
    };
    let half = (0.5 * fov.to_radians()).tan();
    Some(match axis {
        "x" => fov,
        "y" => 2.0 * (half * aspect).atan().to_degrees(),
        "diagonal" => {
            let width = 2.0 * half / (1.0 + 1.0 / (aspect * aspect)).sqrt();
            2.0 * (width * 0.5).atan().to_degrees()
        }
        _ => return None,
    })
}

/// The vertical field of view of a horizontal one, in degrees.
fn fov_y_of(fov_x: f64, aspect: f64) -> f64 {
    2.0 * ((0.5 * fov_x.to_radians()).tan() / aspect).atan().to_degrees()
}

fn to_f32(v: DVec3) -> [f32; 3] {
    v.as_vec3().to_array()
}

/// The matrix row by row, as the description writes it.
fn rows(m: &DMat4) -> [[f32; 4]; 4] {
    let t = m.transpose();
    [t.x_axis, t.y_axis, t.z_axis, t.w_axis].map(|r: DVec4| r.as_vec4().to_array())
}

/// The description's transform of `m`, `None` for the identity.
fn matrix(m: &DMat4) -> Option<TransformDesc> {
    (*m != DMat4::IDENTITY).then(|| TransformDesc { matrix: Some(rows(m)), ..Default::default() })
}

/// The scale factor of `m` when it is a rotation, uniform scale and translation (no mirror).
fn similarity(m: &DMat4) -> Option<f64> {
    let l = glam::DMat3::from_mat4(*m);
    let s = l.determinant().cbrt();
    if s.is_nan() || s <= 0.0 {
        return None;
    }
    let r = l * (1.0 / s);
    (r.transpose() * r - glam::DMat3::IDENTITY).to_cols_array().iter().all(|x| x.abs() < 1e-6).then_some(s)
}
