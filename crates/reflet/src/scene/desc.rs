//! The scene description: plain data, exactly what a scene file says, with its defaults.
//!
//! Every type rejects unknown fields and can be written back (`Serialize`), so a scene read and written
//! again says the same thing. `docs/scene-format.md` documents each field, unit and default.

use super::texture_desc::normal_map_from_file_or_table;
pub use super::texture_desc::{
    ChannelDesc, ColourDesc, EncodingDesc, FilterDesc, NormalMapDesc, ScalarDesc, TextureDesc, UvScaleDesc, WrapDesc,
    WrapModeDesc,
};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::collections::BTreeMap;

/// A point or vector `[x, y, z]`.
pub type Vec3Desc = [f32; 3];

/// A whole scene file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDesc {
    /// Free metadata: a title and caption (used by `reflet figures`).
    #[serde(default, skip_serializing_if = "InfoDesc::is_empty")]
    pub info: InfoDesc,
    /// Image size, sampling and output.
    #[serde(default)]
    pub render: RenderDesc,
    /// The camera.
    pub camera: CameraDesc,
    /// Materials by name.
    #[serde(default)]
    pub materials: BTreeMap<String, SceneMaterialDesc>,
    /// Shapes, each with a material name.
    #[serde(default)]
    pub objects: Vec<ObjectDesc>,
    /// Lights.
    #[serde(default)]
    pub lights: Vec<LightDesc>,
}

/// Metadata that does not change the image.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InfoDesc {
    /// A short title.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub title: Option<String>,
    /// Which figure of a series this scene is (`reflet figures` groups by it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub figure: Option<String>,
    /// A sentence saying what the image shows.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub caption: Option<String>,
}

impl InfoDesc {
    fn is_empty(&self) -> bool {
        self.title.is_none() && self.figure.is_none() && self.caption.is_none()
    }
}

/// `[render]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RenderDesc {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Samples per pixel.
    pub spp: u32,
    /// Seed of the random numbers.
    pub seed: u64,
    /// The sequence of random numbers.
    pub sampler: SamplerDesc,
    /// The integrator.
    #[serde(deserialize_with = "integrator_from_name_or_table")]
    pub integrator: IntegratorDesc,
    /// Radiance of rays that leave the scene (lights nothing).
    pub background: RgbDesc,
    /// How the PNG encodes linear values.
    pub display: DisplayDesc,
    /// The pixel filter: `{ type = "box" }` (the default), `{ type = "tent", radius = 1 }` or
    /// `{ type = "gaussian", stddev = 0.5 }` (Mitsuba's default), in pixels.
    #[serde(skip_serializing_if = "PixelFilterDesc::is_box")]
    pub filter: PixelFilterDesc,
    /// Also write the image denoised by Intel Open Image Denoise (`reflet render --denoise`), from the
    /// albedo and normal AOVs; the raw image is written too.
    #[serde(skip_serializing_if = "is_false")]
    pub denoise: bool,
}

/// `filter` of `[render]`: where around its pixel's centre each sample is placed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum PixelFilterDesc {
    /// Uniform over the pixel.
    #[default]
    Box,
    /// Linear falloff to 0 at `radius` pixels from the centre.
    Tent {
        /// In pixels (default 1).
        #[serde(default = "one")]
        radius: f32,
    },
    /// A Gaussian of standard deviation `stddev` pixels, cut at 4 of them (Mitsuba's).
    Gaussian {
        /// In pixels (default 0.5).
        #[serde(default = "half")]
        stddev: f32,
    },
}

impl PixelFilterDesc {
    fn is_box(&self) -> bool {
        *self == PixelFilterDesc::Box
    }
}

fn half() -> f32 {
    0.5
}

fn is_false(b: &bool) -> bool {
    !*b
}

impl Default for RenderDesc {
    fn default() -> Self {
        RenderDesc {
            width: 600,
            height: 400,
            spp: 32,
            seed: 0,
            sampler: SamplerDesc::Sobol,
            integrator: IntegratorDesc::Direct,
            background: RgbDesc([0.0; 3]),
            display: DisplayDesc::Srgb,
            filter: PixelFilterDesc::Box,
            denoise: false,
        }
    }
}

/// `integrator = "direct"`, `integrator = "path"`, or a table `{ type = "path", max_depth = 8, … }`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum IntegratorDesc {
    /// First hit, shadow rays to every light.
    Direct,
    /// Unidirectional path tracing with next-event estimation and MIS.
    Path {
        /// The longest path, in segments (1: direct lighting only).
        #[serde(default = "default_max_depth")]
        max_depth: u32,
        /// Russian roulette starts after this many segments.
        #[serde(default = "default_rr_depth")]
        rr_depth: u32,
        /// How emitters are reached: `"mis"`, `"light"` (next-event estimation only) or `"bsdf"` (BSDF
        /// sampling only). The three converge to the same image; `"mis"` fastest.
        #[serde(default)]
        strategy: StrategyDesc,
        /// BIASED: clamp each path's contribution to this value, trading energy for fewer fireflies.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        clamp_biased: Option<f32>,
    },
}

/// `strategy` of the path integrator.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StrategyDesc {
    /// Light and BSDF sampling weighted by the power heuristic.
    #[default]
    Mis,
    /// Light sampling only (emitters hit by BSDF samples count only after delta lobes).
    Light,
    /// BSDF sampling only.
    Bsdf,
}

fn default_max_depth() -> u32 {
    8
}
fn default_rr_depth() -> u32 {
    5
}

/// Accepts the integrator's name alone (`"path"`, with its defaults) or its table.
fn integrator_from_name_or_table<'de, D: Deserializer<'de>>(d: D) -> Result<IntegratorDesc, D::Error> {
    struct Visitor;
    impl<'de> serde::de::Visitor<'de> for Visitor {
        type Value = IntegratorDesc;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("an integrator: \"direct\", \"path\", or a table { type = \"path\", max_depth = 8 }")
        }
        fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<IntegratorDesc, E> {
            match v {
                "direct" => Ok(IntegratorDesc::Direct),
                "path" => Ok(IntegratorDesc::Path {
                    max_depth: default_max_depth(),
                    rr_depth: default_rr_depth(),
                    strategy: StrategyDesc::Mis,
                    clamp_biased: None,
                }),
                other => Err(E::unknown_variant(other, &["direct", "path"])),
            }
        }
        fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<IntegratorDesc, A::Error> {
            IntegratorDesc::deserialize(serde::de::value::MapAccessDeserializer::new(map))
        }
    }
    d.deserialize_any(Visitor)
}

/// `sampler = "sobol" | "stratified" | "independent"`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SamplerDesc {
    /// Owen-scrambled Sobol.
    Sobol,
    /// Independent numbers, pixel positions jittered in strata.
    Stratified,
    /// Independent numbers.
    Independent,
}

/// `display = "srgb" | "linear"`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DisplayDesc {
    /// sRGB transfer curve.
    Srgb,
    /// Linear, clamped to [0, 1].
    Linear,
}

/// `[camera]`: a perspective pinhole camera.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraDesc {
    /// Eye position.
    pub position: Vec3Desc,
    /// A point the camera looks at.
    pub look_at: Vec3Desc,
    /// The world's up direction.
    #[serde(default = "default_up")]
    pub up: Vec3Desc,
    /// Vertical field of view in degrees.
    #[serde(default = "default_fov")]
    pub fov_y: f32,
}

fn default_up() -> Vec3Desc {
    [0.0, 1.0, 0.0]
}
fn default_fov() -> f32 {
    60.0
}

/// A colour: `[r, g, b]` or one number for grey.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RgbDesc(pub [f32; 3]);

impl Serialize for RgbDesc {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

impl<'de> Deserialize<'de> for RgbDesc {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = RgbDesc;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a colour: an array [r, g, b] or a single number for grey")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<RgbDesc, E> {
                Ok(RgbDesc([v as f32; 3]))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<RgbDesc, E> {
                Ok(RgbDesc([v as f32; 3]))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<RgbDesc, E> {
                Ok(RgbDesc([v as f32; 3]))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<RgbDesc, A::Error> {
                let mut c = [0.0f32; 3];
                for (i, v) in c.iter_mut().enumerate() {
                    *v = seq.next_element()?.ok_or_else(|| serde::de::Error::invalid_length(i, &self))?;
                }
                if seq.next_element::<f32>()?.is_some() {
                    return Err(serde::de::Error::invalid_length(4, &self));
                }
                Ok(RgbDesc(c))
            }
        }
        d.deserialize_any(Visitor)
    }
}

/// `[materials.NAME]`: a reflectance model, chosen by `type`, and the light the surface emits, if any.
///
/// The model's fields and `emission`/`two_sided` sit side by side in the one table; the model rejects
/// fields it does not know, so typos are still caught.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneMaterialDesc {
    /// The reflectance model and its parameters.
    #[serde(flatten)]
    pub model: MaterialDesc,
    /// Radiance emitted by every surface made of this material, W/(m² sr), on the side of its normal
    /// (both sides with `two_sided`): each such object becomes an area light. An object's own
    /// `emission` takes precedence.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub emission: Option<RgbDesc>,
    /// Whether the emission leaves both sides (default false). Needs `emission`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub two_sided: Option<bool>,
    /// Which sides reflect light (default both); the emission's sides are `two_sided`'s.
    #[serde(default, skip_serializing_if = "SidesDesc::is_default")]
    pub sides: SidesDesc,
}

impl From<MaterialDesc> for SceneMaterialDesc {
    fn from(model: MaterialDesc) -> Self {
        SceneMaterialDesc { model, emission: None, two_sided: None, sides: SidesDesc::Both }
    }
}

/// `sides` of a material: which sides of its surfaces reflect.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SidesDesc {
    /// Both sides reflect alike (reflet's surfaces, Mitsuba's `twosided`).
    #[default]
    Both,
    /// Only the side the shading normal faces: seen from behind, the surface is black (it still
    /// blocks light, and still emits as `two_sided` says), as Mitsuba's BSDFs without `twosided`.
    Front,
}

impl SidesDesc {
    /// Whether this is the default, `Both` (which the writers leave out).
    pub fn is_default(&self) -> bool {
        *self == SidesDesc::Both
    }
}

/// A reflectance model, chosen by `type`. Colours ([`ColourDesc`]) and numbers in [0, 1] such as
/// roughness ([`ScalarDesc`]) take a constant or a texture; every model takes an optional `normal_map`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum MaterialDesc {
    /// `type = "lambert"`.
    Lambert {
        /// Albedo ρ.
        #[serde(default = "grey")]
        reflectance: ColourDesc,
        /// A tangent-space normal map.
        #[serde(default, deserialize_with = "normal_map_from_file_or_table", skip_serializing_if = "Option::is_none")]
        normal_map: Option<NormalMapDesc>,
    },
    /// `type = "oren-nayar"`: rough diffuse, `model = "qualitative"` (default), `"fujii"` or `"eon"`.
    OrenNayar {
        /// Facet albedo ρ.
        #[serde(default = "grey")]
        reflectance: ColourDesc,
        /// Which Oren-Nayar model.
        #[serde(default, skip_serializing_if = "OrenNayarModelDesc::is_default")]
        model: OrenNayarModelDesc,
        /// Slope deviation σ, radians (qualitative only; default 0).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        sigma: Option<ScalarDesc>,
        /// Roughness in [0, 1] (fujii and eon only; default 0).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        roughness: Option<ScalarDesc>,
        /// A tangent-space normal map.
        #[serde(default, deserialize_with = "normal_map_from_file_or_table", skip_serializing_if = "Option::is_none")]
        normal_map: Option<NormalMapDesc>,
    },
    /// `type = "plastic"`: Lambert + Phong.
    Plastic {
        /// Diffuse albedo kd.
        #[serde(default = "grey")]
        diffuse: ColourDesc,
        /// Specular colour ks.
        #[serde(default = "dielectric_f0")]
        specular: ColourDesc,
        /// Phong exponent s.
        #[serde(default = "default_shininess")]
        shininess: f32,
        /// `"classic"` or `"normalized"`.
        #[serde(default = "default_specular_form")]
        specular_form: SpecularFormDesc,
        /// A tangent-space normal map.
        #[serde(default, deserialize_with = "normal_map_from_file_or_table", skip_serializing_if = "Option::is_none")]
        normal_map: Option<NormalMapDesc>,
    },
    /// `type = "cook-torrance"`: the seed's Oren-Nayar + GGX metalness mix.
    CookTorrance {
        /// Diffuse colour (Oren-Nayar).
        #[serde(default = "grey")]
        diffuse: ColourDesc,
        /// Specular colour F0.
        #[serde(default = "dielectric_f0")]
        specular: ColourDesc,
        /// Roughness σ, α = σ².
        #[serde(default = "default_roughness")]
        roughness: ScalarDesc,
        /// Mix between diffuse (0) and specular (1).
        #[serde(default = "zero")]
        metalness: ScalarDesc,
        /// `"smith"` or `"schlick-ggx"`.
        #[serde(default = "default_geometry")]
        geometry: GeometryDesc,
        /// σ of the Oren-Nayar diffuse part in radians; defaults to `roughness`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        diffuse_sigma: Option<ScalarDesc>,
        /// Kulla-Conty energy compensation of the specular lobe; default true with `geometry = "smith"`,
        /// false with `"schlick-ggx"` (which refuses true).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        multiscatter: Option<bool>,
        /// A tangent-space normal map.
        #[serde(default, deserialize_with = "normal_map_from_file_or_table", skip_serializing_if = "Option::is_none")]
        normal_map: Option<NormalMapDesc>,
    },
    /// `type = "conductor"`: a rough metal (GGX, isotropic or anisotropic).
    Conductor {
        /// A named metal of the built-in table (exact Fresnel with its complex index).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        metal: Option<String>,
        /// Real part of the complex index of refraction, per channel (with `k`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        eta: Option<RgbDesc>,
        /// Extinction coefficient, per channel (with `eta`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        k: Option<RgbDesc>,
        /// F0 of the F82-tint model (OpenPBR's metal).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        base_color: Option<ColourDesc>,
        /// The F82-tint model's tint at 82° (default white, which is Schlick).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        specular_color: Option<ColourDesc>,
        /// Isotropic roughness r, α = r² (default 0.3).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        roughness: Option<ScalarDesc>,
        /// Roughness along the first tangent (with `roughness_v`, instead of `roughness`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        roughness_u: Option<ScalarDesc>,
        /// Roughness along the second tangent.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        roughness_v: Option<ScalarDesc>,
        /// Kulla-Conty energy compensation (default true).
        #[serde(default = "yes")]
        multiscatter: bool,
        /// A tangent-space normal map.
        #[serde(default, deserialize_with = "normal_map_from_file_or_table", skip_serializing_if = "Option::is_none")]
        normal_map: Option<NormalMapDesc>,
    },
    /// `type = "metal-rough"`: glTF 2.0's metallic-roughness BRDF (defaults as glTF's).
    MetalRough {
        /// Base colour (default white).
        #[serde(default = "white")]
        base_color: ColourDesc,
        /// Metalness in [0, 1] (default 1).
        #[serde(default = "one_param")]
        metallic: ScalarDesc,
        /// Roughness in [0, 1], α = r² (default 1).
        #[serde(default = "one_param")]
        roughness: ScalarDesc,
        /// Kulla-Conty energy compensation (default true).
        #[serde(default = "yes")]
        multiscatter: bool,
        /// A tangent-space normal map.
        #[serde(default, deserialize_with = "normal_map_from_file_or_table", skip_serializing_if = "Option::is_none")]
        normal_map: Option<NormalMapDesc>,
    },
    /// `type = "rough-plastic"`: a GGX dielectric coat over a diffuse base.
    RoughPlastic {
        /// Base albedo (default 0.5 grey).
        #[serde(default = "grey")]
        diffuse: ColourDesc,
        /// Coat roughness in [0, 1], α = r² (default 0.3).
        #[serde(default = "default_coat_roughness")]
        roughness: ScalarDesc,
        /// Coat index of refraction (default 1.5).
        #[serde(default = "default_ior")]
        ior: f32,
        /// A tangent-space normal map.
        #[serde(default, deserialize_with = "normal_map_from_file_or_table", skip_serializing_if = "Option::is_none")]
        normal_map: Option<NormalMapDesc>,
    },
    /// `type = "mirror"`: a perfect mirror.
    Mirror {
        /// Reflectance (default 1).
        #[serde(default = "white")]
        reflectance: ColourDesc,
        /// A tangent-space normal map.
        #[serde(default, deserialize_with = "normal_map_from_file_or_table", skip_serializing_if = "Option::is_none")]
        normal_map: Option<NormalMapDesc>,
    },
    /// `type = "measured"`: a measured isotropic BRDF, a MERL `.binary` file.
    Measured {
        /// The file, relative to the scene file's folder.
        file: String,
        /// A tangent-space normal map.
        #[serde(default, deserialize_with = "normal_map_from_file_or_table", skip_serializing_if = "Option::is_none")]
        normal_map: Option<NormalMapDesc>,
    },
    /// `type = "glass"`: a smooth dielectric, reflecting and refracting.
    Glass {
        /// Index of refraction (default 1.5).
        #[serde(default = "default_ior")]
        ior: f32,
        /// Colour of the transmitted light (default 1, clear).
        #[serde(default = "white")]
        transmittance: ColourDesc,
        /// A tangent-space normal map.
        #[serde(default, deserialize_with = "normal_map_from_file_or_table", skip_serializing_if = "Option::is_none")]
        normal_map: Option<NormalMapDesc>,
    },
}

impl MaterialDesc {
    /// The material's normal map, if it has one.
    pub fn normal_map(&self) -> Option<&NormalMapDesc> {
        match self {
            MaterialDesc::Lambert { normal_map, .. }
            | MaterialDesc::OrenNayar { normal_map, .. }
            | MaterialDesc::Plastic { normal_map, .. }
            | MaterialDesc::CookTorrance { normal_map, .. }
            | MaterialDesc::Conductor { normal_map, .. }
            | MaterialDesc::MetalRough { normal_map, .. }
            | MaterialDesc::RoughPlastic { normal_map, .. }
            | MaterialDesc::Mirror { normal_map, .. }
            | MaterialDesc::Measured { normal_map, .. }
            | MaterialDesc::Glass { normal_map, .. } => normal_map.as_ref(),
        }
    }
}

/// `model` of `oren-nayar`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OrenNayarModelDesc {
    /// Oren & Nayar 1994's qualitative model (the seed's), parameter `sigma`.
    #[default]
    Qualitative,
    /// Fujii's improved model, parameter `roughness`.
    Fujii,
    /// Portsmouth, Kutz & Hill 2024's energy-preserving model, parameter `roughness`.
    Eon,
}

impl OrenNayarModelDesc {
    fn is_default(&self) -> bool {
        *self == OrenNayarModelDesc::Qualitative
    }
}

fn yes() -> bool {
    true
}
fn one() -> f32 {
    1.0
}
fn one_param() -> ScalarDesc {
    ScalarDesc::Constant(1.0)
}
fn zero() -> ScalarDesc {
    ScalarDesc::Constant(0.0)
}
fn white() -> ColourDesc {
    ColourDesc::constant([1.0; 3])
}
fn default_coat_roughness() -> ScalarDesc {
    ScalarDesc::Constant(0.3)
}
fn default_ior() -> f32 {
    1.5
}

fn grey() -> ColourDesc {
    ColourDesc::constant([0.5; 3])
}
fn dielectric_f0() -> ColourDesc {
    ColourDesc::constant([0.04; 3])
}
fn default_shininess() -> f32 {
    32.0
}
fn default_roughness() -> ScalarDesc {
    ScalarDesc::Constant(0.5)
}
fn default_specular_form() -> SpecularFormDesc {
    SpecularFormDesc::Normalized
}
fn default_geometry() -> GeometryDesc {
    GeometryDesc::Smith
}

/// `specular_form`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SpecularFormDesc {
    /// The report's ks cosˢα / cos θi.
    Classic,
    /// Lafortune & Willems' ks (s + 2)/(2π) cosˢα.
    Normalized,
}

/// `geometry`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GeometryDesc {
    /// Height-correlated Smith G2.
    Smith,
    /// The report's Schlick-GGX.
    SchlickGgx,
}

/// `[[objects]]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectDesc {
    /// The geometry.
    pub shape: ShapeDesc,
    /// The name of a `[materials.NAME]` table. Required, except for meshes read from a file, which
    /// take the file's own materials without it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<String>,
    /// Where the shape is placed: object space to world space.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transform: Option<TransformDesc>,
    /// Radiance the surface emits on the side of its normal, W/(m² sr): the object becomes an area
    /// light (every mesh of a mesh file does). Takes precedence over the material's `emission`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub emission: Option<RgbDesc>,
    /// Whether the emission leaves both sides (default: the material's, else false).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub two_sided: Option<bool>,
}

/// `transform = { translate = [..], rotate = { axis = [..], degrees = .. }, scale = .. }` applied as
/// scale, then rotation, then translation; or `transform = { matrix = [[..], [..], [..], [..]] }`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransformDesc {
    /// Translation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub translate: Option<Vec3Desc>,
    /// Rotation about an axis through the origin (right-handed: counter-clockwise seen from the tip).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotate: Option<RotateDesc>,
    /// Scale: one factor, or one per axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<ScaleDesc>,
    /// A 4×4 affine matrix, row by row (the last row `[0, 0, 0, 1]`), acting on column vectors.
    /// Exclusive with the three above.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub matrix: Option<[[f32; 4]; 4]>,
}

/// `rotate = { axis = [x, y, z], degrees = a }`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotateDesc {
    /// The axis (any non-zero length).
    pub axis: Vec3Desc,
    /// The angle in degrees.
    pub degrees: f32,
}

/// A scale: `[x, y, z]`, or one number for all three axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScaleDesc(pub [f32; 3]);

impl Serialize for ScaleDesc {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

impl<'de> Deserialize<'de> for ScaleDesc {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        // The same forms as a colour: a number or three.
        let RgbDesc(v) = RgbDesc::deserialize(d)?;
        Ok(ScaleDesc(v))
    }
}

/// A shape, chosen by `type`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ShapeDesc {
    /// `type = "sphere"`.
    Sphere {
        /// Centre.
        center: Vec3Desc,
        /// Radius (> 0).
        radius: f32,
    },
    /// `type = "plane"`: infinite.
    Plane {
        /// A point on the plane.
        point: Vec3Desc,
        /// Normal (any length but zero).
        normal: Vec3Desc,
    },
    /// `type = "quad"`: the parallelogram corner + a·edge_u + b·edge_v.
    Quad {
        /// A corner.
        corner: Vec3Desc,
        /// First edge.
        edge_u: Vec3Desc,
        /// Second edge.
        edge_v: Vec3Desc,
    },
    /// `type = "disk"`.
    Disk {
        /// Centre.
        center: Vec3Desc,
        /// Normal.
        normal: Vec3Desc,
        /// Radius (> 0).
        radius: f32,
    },
    /// `type = "cylinder"`: an open tube (no caps) of `radius` around the segment `p0`–`p1`, Mitsuba 3's
    /// `cylinder`, made a triangle mesh when the scene is built ([`crate::geometry::cylinder`]).
    Cylinder {
        /// One end of the axis.
        p0: Vec3Desc,
        /// The other end (≠ `p0`).
        p1: Vec3Desc,
        /// Radius (> 0).
        radius: f32,
        /// Normals towards the axis instead of away from it (which side emits, and which side is a
        /// dielectric's outside).
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        flip_normals: bool,
    },
    /// `type = "triangle"`.
    Triangle {
        /// The three corners, counter-clockwise seen from the front.
        vertices: [Vec3Desc; 3],
    },
    /// `type = "mesh"`: the triangles of a file, `.obj` (with its `.mtl`), `.ply`, `.gltf` or `.glb`
    /// (every mesh of the glTF's default scene, placed by its node hierarchy). The same file named by
    /// several objects is read once and instanced.
    Mesh {
        /// The file, relative to the scene file's folder.
        file: String,
        /// Only this mesh of the file, counted from 0 in file order (a `.serialized` file's shapes; for
        /// Mitsuba's `shape_index`). Default: every mesh.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        index: Option<u32>,
        /// Shading normals: `"file"` (default: the file's vertex normals, else the triangles' own),
        /// `"flat"` (the triangles' own, ignoring the file's), `"smooth"` (the file's, else vertex normals
        /// computed from the triangles, weighted by their angles, as Mitsuba does).
        #[serde(default, skip_serializing_if = "MeshNormalsDesc::is_default")]
        normals: MeshNormalsDesc,
        /// Turn every triangle and normal around (which side emits, and which side is a dielectric's
        /// outside).
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        flip_normals: bool,
    },
    /// `type = "gltf-scene"`: a whole glTF 2.0 scene, its meshes and materials, and optionally its
    /// KHR_lights_punctual lights and first camera.
    GltfScene {
        /// The `.gltf` or `.glb` file, relative to the scene file's folder.
        file: String,
        /// Add the file's punctual lights to the scene's.
        #[serde(default = "yes")]
        lights: bool,
        /// Use the file's first camera instead of `[camera]` (whose settings then do not matter).
        #[serde(default)]
        camera: bool,
    },
}

/// `normals` of a mesh.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MeshNormalsDesc {
    /// The file's vertex normals if it has them, else the triangles' geometric normals.
    #[default]
    File,
    /// The triangles' geometric normals (faceted).
    Flat,
    /// The file's vertex normals, else angle-weighted vertex normals computed from the triangles.
    Smooth,
}

impl MeshNormalsDesc {
    fn is_default(&self) -> bool {
        *self == MeshNormalsDesc::File
    }
}

/// `[[lights]]`, chosen by `type`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum LightDesc {
    /// `type = "point"`.
    Point {
        /// Position.
        position: Vec3Desc,
        /// Radiant intensity, W/sr.
        intensity: RgbDesc,
    },
    /// `type = "spot"`.
    Spot {
        /// Position.
        position: Vec3Desc,
        /// The direction it shines.
        direction: Vec3Desc,
        /// Intensity on the axis, W/sr.
        intensity: RgbDesc,
        /// Half-angle of full intensity, degrees.
        #[serde(default = "default_inner_angle")]
        inner_angle: f32,
        /// Half-angle of the cone's edge, degrees.
        #[serde(default = "default_outer_angle")]
        outer_angle: f32,
    },
    /// `type = "directional"`.
    Directional {
        /// The direction in which the light travels.
        direction: Vec3Desc,
        /// Irradiance on a surface facing the light, W/m².
        irradiance: RgbDesc,
    },
    /// `type = "quad"`: a one-sided area light.
    Quad {
        /// A corner.
        corner: Vec3Desc,
        /// First edge.
        edge_u: Vec3Desc,
        /// Second edge; the light emits on the side of edge_u × edge_v.
        edge_v: Vec3Desc,
        /// Emitted radiance, W/(m² sr). Give this or `power`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        radiance: Option<RgbDesc>,
        /// Emitted power, W. Give this or `radiance`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        power: Option<RgbDesc>,
        /// Samples per shading point.
        #[serde(default = "default_light_samples")]
        samples: u32,
    },
    /// `type = "sphere"`: a spherical area light, emitting outward.
    Sphere {
        /// Centre.
        center: Vec3Desc,
        /// Radius (> 0).
        radius: f32,
        /// Emitted radiance, W/(m² sr). Give this or `power`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        radiance: Option<RgbDesc>,
        /// Emitted power, W. Give this or `radiance`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        power: Option<RgbDesc>,
        /// Samples per shading point.
        #[serde(default = "default_light_samples")]
        samples: u32,
    },
    /// `type = "environment"`: light from every direction, a colour or an equirectangular image.
    Environment {
        /// Constant radiance, W/(m² sr). Give this or `file`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        radiance: Option<RgbDesc>,
        /// An equirectangular `.hdr` or `.exr` image, relative to the scene file.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        file: Option<String>,
        /// Multiplies the radiance.
        #[serde(default = "one")]
        scale: f32,
        /// Turn about +y, degrees.
        #[serde(default)]
        rotation: f32,
        /// A rotation of the map after `rotation` (`rotate` or a `matrix` whose 3 × 3 part is a
        /// rotation; a translation is ignored, the environment being infinitely far).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        transform: Option<TransformDesc>,
    },
}

fn default_inner_angle() -> f32 {
    25.0
}
fn default_outer_angle() -> f32 {
    30.0
}
fn default_light_samples() -> u32 {
    1
}
