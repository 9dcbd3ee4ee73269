//! Texture descriptions → runtime textures, for the scene builder.
//!
//! Every image file is resolved (relative to the scene file, or to the mesh file whose materials name
//! it; glTF's embedded images by name), read and decoded once, and converted once per way it is used
//! (three colour channels or one value, sRGB or linear), so textures that share a file share its
//! texels. The bytes read are folded into the scene's content hash. Every value a texture can take is
//! checked against its parameter's range here, once, so the renderer never meets an invalid BSDF.

use super::ContentHasher;
use super::build::{colour_value, number_value};
use super::desc::{
    ChannelDesc, ColourDesc, EncodingDesc, FilterDesc, NormalMapDesc, RgbDesc, ScalarDesc, TextureDesc, UvScaleDesc,
    WrapDesc, WrapModeDesc,
};
use super::error::{BuildError, FieldPath};
use crate::color::Rgb;
use crate::io::{InputError, Inputs};
use crate::texture::decode::{Channel, Decoded, Encoding};
use crate::texture::{Checkerboard, Filter, Image, ImageTexture, NormalMap, Texel, Texture, UvTransform, Wrap};
use glam::Vec2;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

type Result<T> = std::result::Result<T, BuildError>;

/// Images stored in a mesh file: the file, and the images by the names its materials give them.
pub(crate) type Embedded<'a> = (&'a Path, &'a [(String, Vec<u8>)]);

/// Where the file names of one set of materials are resolved.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Origin<'a> {
    /// The folder relative paths start from.
    pub dir: &'a Path,
    /// What that folder is, for messages ("the scene file's folder", "Bunny.obj's folder").
    pub dir_name: &'a str,
    /// Images stored inside the mesh file the materials come from (glTF buffer views and data URIs),
    /// by the names its materials give them; and that file, to tell them apart from another file's.
    pub embedded: Option<Embedded<'a>>,
    /// Whether the materials come from a mesh file rather than the scene file: a problem the user
    /// cannot fix in the scene (a height map where a normal map should be) is then a warning.
    pub imported: bool,
    /// How files are found and read (inside the scene's folder, regular files, the memory budget).
    pub inputs: &'a Inputs,
}

impl<'a> Origin<'a> {
    /// The scene file's own materials, whose files are relative to `dir`.
    pub fn scene(dir: &'a Path, inputs: &'a Inputs) -> Origin<'a> {
        Origin { dir, dir_name: "the scene file's folder", embedded: None, imported: false, inputs }
    }
}

/// The inputs of a context that takes no texture: a material given on the command line, whose measured
/// file (the one file it may name) the user named there, anywhere.
static NO_FILES: std::sync::LazyLock<Inputs> =
    std::sync::LazyLock::new(|| Inputs::new(Path::new(".")).allow_outside(true));

/// An image source: a file, or an image embedded in a mesh file under a name.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
struct Source {
    file: PathBuf,
    embedded: Option<String>,
}

/// Reads, decodes and converts the images of a scene's textures, each once; kept between builds
/// ([`super::build::Assets`]), an image whose bytes have not changed is not decoded again.
#[derive(Default)]
pub(crate) struct TextureLoader {
    /// Decoded images, with the hash of the bytes they were decoded from.
    decoded: HashMap<Source, (u64, Arc<Decoded>)>,
    /// The sources read by the build under way.
    this_build: std::collections::HashSet<Source>,
    rgb: HashMap<(Source, Encoding), Arc<Image<Rgb>>>,
    channels: HashMap<(Source, Channel, Encoding), Arc<Image<f32>>>,
    /// The bytes of every image file read, in the order first read.
    pub content: ContentHasher,
    /// Problems that did not stop the build.
    pub warnings: Vec<String>,
    /// Measured materials' tables by their file.
    measured: HashMap<PathBuf, crate::bsdf::Measured>,
}

/// The textures of the material being built: the loader with the origin of its file names, or
/// nothing, where only constants are accepted.
pub(crate) struct TextureContext<'a, 'b> {
    loader: Option<&'a mut TextureLoader>,
    origin: Origin<'b>,
}

/// What a number parameter may hold: [0, `max`], or [0, ∞) without a maximum.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Bounds<'h> {
    /// The largest value allowed (1 for reflectances, roughness, metalness).
    pub max: Option<f32>,
    /// What to tell the user when a value is out of range.
    pub help: &'h str,
}

impl<'a, 'b> TextureContext<'a, 'b> {
    /// A context that refuses textures (a measured material's file is read relative to the current folder).
    pub fn constants_only() -> TextureContext<'static, 'static> {
        TextureContext { loader: None, origin: Origin::scene(Path::new("."), &NO_FILES) }
    }

    /// Textures read by `loader`, their files resolved from `origin`.
    pub fn new(loader: &'a mut TextureLoader, origin: Origin<'b>) -> Self {
        TextureContext { loader: Some(loader), origin }
    }

    /// A colour parameter; its values must lie in [0, `max`] per channel (`max = None`: any ≥ 0).
    pub fn colour(&mut self, path: &FieldPath, desc: &ColourDesc, max: Option<f32>) -> Result<Texture<Rgb>> {
        let t = match desc {
            ColourDesc::Constant(c) => return Ok(Texture::Constant(colour_value(path, *c, max)?)),
            ColourDesc::Texture(t) => t,
        };
        let origin = self.origin;
        let loader = need_loader(&mut self.loader, path)?;
        match t {
            TextureDesc::Checkerboard { even, odd, scale, offset } => Ok(Texture::Checkerboard(Checkerboard {
                even: colour_value(&path.at("even"), *even, max)?,
                odd: colour_value(&path.at("odd"), *odd, max)?,
                uv: uv_transform(path, *scale, *offset)?,
            })),
            TextureDesc::Image { file, wrap, filter, scale, offset, encoding, channel, factor } => {
                if channel.is_some() {
                    return Err(BuildError::new(
                        path.at("channel"),
                        "`channel` picks one value of each texel for a number parameter; a colour takes red, green and blue",
                        "remove `channel` (or read the image into a number parameter such as roughness)",
                    ));
                }
                let factor = colour_value(&path.at("factor"), factor.unwrap_or(RgbDesc([1.0; 3])), None)?;
                let (source, name) = resolve(&origin, path, file)?;
                let decoded = loader.decode(path, &origin, &source, &name)?;
                let encoding = match encoding {
                    Some(e) => encoding_of(*e),
                    None if decoded.is_float() => Encoding::Linear,
                    None => Encoding::Srgb,
                };
                let image = loader.rgb_image(path, &origin, source, &name, &decoded, encoding)?;
                check_texels(path, &name, &image, factor, max)?;
                Ok(Texture::Image(ImageTexture {
                    image,
                    wrap: wrap_of(*wrap),
                    filter: filter_of(*filter),
                    uv: uv_transform(path, *scale, *offset)?,
                    factor,
                }))
            }
        }
    }

    /// A number parameter within `bounds`.
    pub fn number(&mut self, path: &FieldPath, desc: &ScalarDesc, bounds: Bounds) -> Result<Texture<f32>> {
        let t = match desc {
            ScalarDesc::Constant(x) => return Ok(Texture::Constant(number_value(path, *x, bounds)?)),
            ScalarDesc::Texture(t) => t,
        };
        let origin = self.origin;
        let loader = need_loader(&mut self.loader, path)?;
        match t {
            TextureDesc::Checkerboard { even, odd, scale, offset } => Ok(Texture::Checkerboard(Checkerboard {
                even: number_value(&path.at("even"), *even, bounds)?,
                odd: number_value(&path.at("odd"), *odd, bounds)?,
                uv: uv_transform(path, *scale, *offset)?,
            })),
            TextureDesc::Image { file, wrap, filter, scale, offset, encoding, channel, factor } => {
                let any = Bounds { max: None, help: "a factor is finite and ≥ 0" };
                let factor = number_value(&path.at("factor"), factor.unwrap_or(1.0), any)?;
                let (source, name) = resolve(&origin, path, file)?;
                let decoded = loader.decode(path, &origin, &source, &name)?;
                // Numbers are data: linear unless the user says otherwise.
                let encoding = encoding.map_or(Encoding::Linear, encoding_of);
                let channel = match channel.unwrap_or(ChannelDesc::Luminance) {
                    ChannelDesc::R => Channel::R,
                    ChannelDesc::G => Channel::G,
                    ChannelDesc::B => Channel::B,
                    ChannelDesc::A => Channel::A,
                    ChannelDesc::Luminance => Channel::Luminance,
                };
                let key = (source, channel, encoding);
                let image = match loader.channels.get(&key) {
                    Some(image) => image.clone(),
                    None => {
                        reserve_texels(path, &origin, &name, &decoded, 4)?;
                        let image = Arc::new(decoded.channel(channel, encoding));
                        loader.channels.insert(key, image.clone());
                        image
                    }
                };
                check_texels(path, &name, &image, factor, bounds.max)?;
                Ok(Texture::Image(ImageTexture {
                    image,
                    wrap: wrap_of(*wrap),
                    filter: filter_of(*filter),
                    uv: uv_transform(path, *scale, *offset)?,
                    factor,
                }))
            }
        }
    }

    /// A measured material's table, `file` relative to the origin's folder; a file named twice is read
    /// once.
    pub fn measured(&mut self, path: &FieldPath, file: &str) -> Result<crate::bsdf::Measured> {
        if file.is_empty() {
            return Err(BuildError::new(path.at("file"), "the file name is empty", "give a MERL .binary file's path"));
        }
        let origin = self.origin;
        let full = origin.dir.join(file);
        let Some(loader) = &mut self.loader else {
            return super::measured_file::read(path, &full, file, origin.dir_name, origin.inputs);
        };
        let key = full.canonicalize().unwrap_or_else(|_| full.clone());
        if let Some(m) = loader.measured.get(&key) {
            return Ok(m.clone());
        }
        let m = super::measured_file::read(path, &full, file, origin.dir_name, origin.inputs)?;
        loader.measured.insert(key, m.clone());
        Ok(m)
    }

    /// A normal map; `None` when a mesh file's map has to be skipped (with a warning).
    pub fn normal_map(&mut self, path: &FieldPath, desc: &NormalMapDesc) -> Result<Option<NormalMap>> {
        let origin = self.origin;
        let loader = need_loader(&mut self.loader, path)?;
        if !desc.strength.is_finite() {
            return Err(BuildError::new(
                path.at("strength"),
                format!("strength = {} is not finite", desc.strength),
                "give the factor of the map's tilt, e.g. 1 (as stored) or 0.5",
            ));
        }
        let (source, name) = resolve(&origin, path, &desc.file)?;
        let decoded = loader.decode(path, &origin, &source, &name)?;
        if !decoded.has_colour() {
            let message = format!(
                "normal map {name} is a grey image: a height (bump) map, which reflet does not read, rather than a normal map"
            );
            if origin.imported {
                loader.warnings.push(format!("{path}: {message}; it is ignored"));
                return Ok(None);
            }
            return Err(BuildError::new(
                path.clone(),
                message,
                "give an RGB tangent-space normal map (flat is the colour (128, 128, 255)), or remove normal_map",
            ));
        }
        let image = loader.rgb_image(path, &origin, source, &name, &decoded, Encoding::Linear)?;
        Ok(Some(NormalMap {
            texture: ImageTexture {
                image,
                wrap: wrap_of(desc.wrap),
                filter: filter_of(desc.filter),
                uv: uv_transform(path, desc.scale, desc.offset)?,
                factor: Rgb::ONE,
            },
            strength: desc.strength,
        }))
    }
}

/// The loader, or the refusal of a context that takes constants only.
fn need_loader<'l>(loader: &'l mut Option<&mut TextureLoader>, path: &FieldPath) -> Result<&'l mut TextureLoader> {
    loader.as_deref_mut().ok_or_else(|| {
        BuildError::new(
            path.clone(),
            "a texture is not accepted here",
            "give a constant: the BRDF laboratory evaluates one BSDF with constant parameters",
        )
    })
}

/// Reserves, in the memory budget, `bytes_per_texel` for every texel of `decoded`: before the texels
/// are converted.
fn reserve_texels(
    path: &FieldPath,
    origin: &Origin,
    name: &str,
    decoded: &Decoded,
    bytes_per_texel: u64,
) -> Result<()> {
    let (w, h) = decoded.size();
    let what = format!("converting its {w} × {h} texels");
    origin.inputs.budget().reserve(&what, u64::from(w) * u64::from(h) * bytes_per_texel).map_err(|e| {
        BuildError::new(
            path.clone(),
            format!("texture {name}: {e}"),
            "use a smaller image, free memory or raise --max-memory",
        )
    })
}

impl TextureLoader {
    /// The colour texels of `source` in `encoding`, converted once (their memory reserved first).
    fn rgb_image(
        &mut self,
        path: &FieldPath,
        origin: &Origin,
        source: Source,
        name: &str,
        decoded: &Decoded,
        encoding: Encoding,
    ) -> Result<Arc<Image<Rgb>>> {
        let key = (source, encoding);
        if let Some(image) = self.rgb.get(&key) {
            return Ok(image.clone());
        }
        reserve_texels(path, origin, name, decoded, 12)?;
        let image = Arc::new(decoded.rgb(encoding));
        self.rgb.insert(key, image.clone());
        Ok(image)
    }

    /// Starts a build: its content hash and warnings start empty, and each image is read again (once).
    pub fn start_build(&mut self) {
        self.this_build.clear();
        self.content = ContentHasher::default();
        self.warnings.clear();
    }

    /// The decoded image of `source`, read on its first use in a build, decoded unless its bytes are
    /// those decoded before.
    fn decode(&mut self, path: &FieldPath, origin: &Origin, source: &Source, name: &str) -> Result<Arc<Decoded>> {
        if self.this_build.contains(source)
            && let Some((_, d)) = self.decoded.get(source)
        {
            return Ok(d.clone());
        }
        let bytes = match &source.embedded {
            Some(key) => {
                let (_, images) = origin.embedded.expect("embedded sources come from an origin that has them");
                images.iter().find(|(k, _)| k == key).map(|(_, b)| b.clone()).expect("resolved to an embedded image")
            }
            None => {
                // Only regular files inside the scene's folder (a device or a pipe could be read
                // forever), within the memory budget.
                // Read by the path as the scene names it (for messages), which leads to `source.file`.
                let shown = origin.inputs.resolve(origin.dir, Path::new(name)).unwrap_or_else(|_| source.file.clone());
                let bytes = origin.inputs.read(&shown).map_err(|e| {
                    let (why, help) = match &e {
                        InputError::NotFound { .. } => (
                            "the file does not exist".to_owned(),
                            format!(
                                "{}put the image at {}, or change the path (relative to {}, {})",
                                // `reflectance = "red"`: a colour written as a word.
                                if Path::new(name).extension().is_none() {
                                    "a string names an image file, a colour is [r, g, b] or one number; "
                                } else {
                                    ""
                                },
                                origin.dir.join(name).display(),
                                origin.dir_name,
                                origin.dir.display()
                            ),
                        ),
                        InputError::NotRegular { kind, .. } => {
                            (format!("it is {kind}, not a regular file"), "give the path of an image file".to_owned())
                        }
                        other => (other.to_string(), other.help()),
                    };
                    BuildError::new(path.clone(), format!("texture {name}: {why}"), help)
                })?;
                // The image is part of the scene: a checkpoint is refused against an edited texture.
                self.content.record("image", &[&(name.len() as u64).to_le_bytes(), name.as_bytes(), &bytes]);
                bytes
            }
        };
        self.this_build.insert(source.clone());
        let mut hasher = ContentHasher::default();
        hasher.write(&bytes);
        let hash = hasher.finish();
        if let Some((h, d)) = self.decoded.get(source)
            && *h == hash
        {
            return Ok(d.clone());
        }
        // New bytes: the conversions of the old ones are stale.
        self.rgb.retain(|(s, _), _| s != source);
        self.channels.retain(|(s, _, _), _| s != source);
        let decoded = Decoded::from_bytes_within(&bytes, origin.inputs.budget()).map_err(|why| {
            BuildError::new(
                path.clone(),
                format!("texture {name}: {why}"),
                if why.contains(" needs about ") {
                    "use a smaller image, free memory or raise --max-memory"
                } else {
                    "give a PNG, JPEG, OpenEXR (.exr) or Radiance HDR (.hdr) image with at least one pixel"
                },
            )
        })?;
        let decoded = Arc::new(decoded);
        self.decoded.insert(source.clone(), (hash, decoded.clone()));
        Ok(decoded)
    }
}

/// The source of `file` and its name for messages: an image embedded in the origin's mesh file, if
/// it has one by that name, or else a file relative to the origin's folder.
fn resolve(origin: &Origin, path: &FieldPath, file: &str) -> Result<(Source, String)> {
    if file.is_empty() {
        return Err(BuildError::new(path.clone(), "the texture's file name is empty", "give an image file's path"));
    }
    if let Some((mesh_file, images)) = origin.embedded
        && images.iter().any(|(k, _)| k == file)
    {
        return Ok((Source { file: mesh_file.to_path_buf(), embedded: Some(file.to_owned()) }, file.to_owned()));
    }
    let full = match origin.inputs.resolve(origin.dir, Path::new(file)) {
        Ok(full) => full,
        // Said when it is read, with the help for a missing file.
        Err(InputError::NotFound { path }) => path,
        Err(e) => return Err(BuildError::new(path.clone(), format!("texture {file}: {e}"), e.help())),
    };
    let key = full.canonicalize().unwrap_or_else(|_| full.clone());
    Ok((Source { file: key, embedded: None }, file.to_owned()))
}

/// Checks every texel × `factor` is finite and in [0, `max`] per channel.
fn check_texels<T: Texel>(path: &FieldPath, name: &str, image: &Image<T>, factor: T, max: Option<f32>) -> Result<()> {
    let limit = max.unwrap_or(f32::INFINITY);
    for (k, &t) in image.texels().iter().enumerate() {
        let v = t.modulate(factor).to_rgb();
        if !(v.is_finite() && v.min_element() >= 0.0 && v.max_element() <= limit) {
            let bad = if v.is_finite() && v.min_element() >= 0.0 { v.max_element() } else { v.min_element() };
            let bad = [v.x, v.y, v.z].into_iter().find(|x| !x.is_finite()).unwrap_or(bad);
            let (i, j) = (k % image.width() as usize, k / image.width() as usize);
            let range = match max {
                Some(m) => format!("[0, {m}]"),
                None => "[0, ∞)".to_owned(),
            };
            return Err(BuildError::new(
                path.clone(),
                format!("texture {name}: texel ({i}, {j}) gives {bad} (factor included), outside {range}"),
                match max {
                    Some(_) => "scale the image's values (or the `factor`) into the parameter's range",
                    None => "fix the image: its values must be finite and ≥ 0",
                },
            ));
        }
    }
    Ok(())
}

fn uv_transform(path: &FieldPath, scale: UvScaleDesc, offset: [f32; 2]) -> Result<UvTransform> {
    let scale = Vec2::from(scale.0);
    if !(scale.is_finite() && scale.x != 0.0 && scale.y != 0.0) {
        return Err(BuildError::new(
            path.at("scale"),
            format!("scale [{}, {}] is zero or not finite", scale.x, scale.y),
            "give how many times the texture repeats across a unit of (u, v), e.g. 4 or [4, 2]",
        ));
    }
    let offset = Vec2::from(offset);
    if !offset.is_finite() {
        return Err(BuildError::new(path.at("offset"), "the offset is not finite", "give finite numbers [du, dv]"));
    }
    Ok(UvTransform { scale, offset })
}

fn wrap_of(w: WrapDesc) -> [Wrap; 2] {
    w.0.map(|m| match m {
        WrapModeDesc::Repeat => Wrap::Repeat,
        WrapModeDesc::Clamp => Wrap::Clamp,
        WrapModeDesc::Mirror => Wrap::Mirror,
    })
}

fn filter_of(f: FilterDesc) -> Filter {
    match f {
        FilterDesc::Bilinear => Filter::Bilinear,
        FilterDesc::Nearest => Filter::Nearest,
    }
}

fn encoding_of(e: EncodingDesc) -> Encoding {
    match e {
        EncodingDesc::Srgb => Encoding::Srgb,
        EncodingDesc::Linear => Encoding::Linear,
    }
}
