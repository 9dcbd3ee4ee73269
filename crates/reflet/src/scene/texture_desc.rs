//! Scene-file descriptions of textured parameters: a material colour or number given as a constant,
//! an image file name, or a texture table; and normal maps.
//!
//! ```toml
//! reflectance = [0.8, 0.2, 0.1]                       # a constant, as before
//! reflectance = "wood.png"                            # an image, every option at its default
//! reflectance = { type = "image", file = "wood.png", wrap = "clamp", scale = [4, 4] }
//! reflectance = { type = "checkerboard", even = 0.8, odd = [0.1, 0.1, 0.4], scale = 8 }
//! roughness = { type = "image", file = "orm.png", channel = "g" }
//! normal_map = "bricks-normal.png"                    # or { file = "…", strength = 0.5 }
//! ```
//!
//! The types are re-exported by [`super::desc`]; `docs/scene-format.md` documents every field.

use super::desc::RgbDesc;
use serde::de::value::{MapAccessDeserializer, SeqAccessDeserializer};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::marker::PhantomData;

/// A colour parameter: `[r, g, b]`, a number (grey), an image file name or a texture table.
#[derive(Clone, Debug, PartialEq)]
pub enum ColourDesc {
    /// The same colour everywhere.
    Constant(RgbDesc),
    /// A texture.
    Texture(TextureDesc<RgbDesc>),
}

/// A number parameter (a roughness, a metalness): a number, an image file name or a texture table.
#[derive(Clone, Debug, PartialEq)]
pub enum ScalarDesc {
    /// The same value everywhere.
    Constant(f32),
    /// A texture.
    Texture(TextureDesc<f32>),
}

impl ColourDesc {
    /// A constant colour.
    pub fn constant(c: [f32; 3]) -> Self {
        ColourDesc::Constant(RgbDesc(c))
    }

    /// The colour, if constant.
    pub fn as_constant(&self) -> Option<RgbDesc> {
        match self {
            ColourDesc::Constant(c) => Some(*c),
            ColourDesc::Texture(_) => None,
        }
    }
}

impl ScalarDesc {
    /// The value, if constant.
    pub fn as_constant(&self) -> Option<f32> {
        match self {
            ScalarDesc::Constant(x) => Some(*x),
            ScalarDesc::Texture(_) => None,
        }
    }
}

impl From<RgbDesc> for ColourDesc {
    fn from(c: RgbDesc) -> Self {
        ColourDesc::Constant(c)
    }
}

impl From<f32> for ScalarDesc {
    fn from(x: f32) -> Self {
        ScalarDesc::Constant(x)
    }
}

/// A texture table, chosen by `type`; `V` is the parameter's value type (a colour or a number).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
#[serde(bound(serialize = "V: Serialize", deserialize = "V: Deserialize<'de>"))]
pub enum TextureDesc<V> {
    /// `type = "image"`: an image file.
    Image {
        /// The file (PNG, JPEG, OpenEXR, Radiance HDR), relative to the scene file's folder.
        file: String,
        /// Beyond the image's edges: `"repeat"` (default), `"clamp"`, `"mirror"`, or one for u and one
        /// for v.
        #[serde(default, skip_serializing_if = "WrapDesc::is_default")]
        wrap: WrapDesc,
        /// `"bilinear"` (default) or `"nearest"`.
        #[serde(default, skip_serializing_if = "FilterDesc::is_default")]
        filter: FilterDesc,
        /// Multiplies (u, v): a number or `[su, sv]` (default 1).
        #[serde(default, skip_serializing_if = "UvScaleDesc::is_default")]
        scale: UvScaleDesc,
        /// Added to (u, v) after scaling (default `[0, 0]`).
        #[serde(default, skip_serializing_if = "is_zero_offset")]
        offset: [f32; 2],
        /// `"srgb"` or `"linear"`; default sRGB for colours read from 8- or 16-bit images, linear for
        /// numbers and float images.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        encoding: Option<EncodingDesc>,
        /// Number parameters only: `"r"`, `"g"`, `"b"`, `"a"` or `"luminance"` (default).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        channel: Option<ChannelDesc>,
        /// Multiplies the texels (default 1).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        factor: Option<V>,
    },
    /// `type = "checkerboard"`: two values in alternating squares, 2 × 2 per unit of the scaled (u, v).
    Checkerboard {
        /// The value of the square at the origin and of those an even number of steps from it.
        even: V,
        /// The value of the other squares.
        odd: V,
        /// Multiplies (u, v) (default 1).
        #[serde(default, skip_serializing_if = "UvScaleDesc::is_default")]
        scale: UvScaleDesc,
        /// Added to (u, v) after scaling (default `[0, 0]`).
        #[serde(default, skip_serializing_if = "is_zero_offset")]
        offset: [f32; 2],
    },
}

impl<V> TextureDesc<V> {
    /// An image with every option at its default.
    pub fn image(file: impl Into<String>) -> Self {
        TextureDesc::Image {
            file: file.into(),
            wrap: WrapDesc::default(),
            filter: FilterDesc::default(),
            scale: UvScaleDesc::default(),
            offset: [0.0; 2],
            encoding: None,
            channel: None,
            factor: None,
        }
    }
}

fn is_zero_offset(o: &[f32; 2]) -> bool {
    *o == [0.0; 2]
}

/// One wrap mode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WrapModeDesc {
    /// Tile the plane.
    #[default]
    Repeat,
    /// Extend the edge texels.
    Clamp,
    /// Tile with every other copy reflected.
    Mirror,
}

/// `wrap = "repeat"` (both axes) or `wrap = ["clamp", "repeat"]` (u, then v).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WrapDesc(pub [WrapModeDesc; 2]);

impl WrapDesc {
    fn is_default(&self) -> bool {
        *self == WrapDesc::default()
    }
}

impl Serialize for WrapDesc {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let [u, v] = self.0;
        if u == v { u.serialize(s) } else { self.0.serialize(s) }
    }
}

impl<'de> Deserialize<'de> for WrapDesc {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = WrapDesc;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a wrap mode (\"repeat\", \"clamp\" or \"mirror\"), or two of them [u, v]")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<WrapDesc, E> {
                let mode = WrapModeDesc::deserialize(serde::de::value::StrDeserializer::<E>::new(v))?;
                Ok(WrapDesc([mode; 2]))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, seq: A) -> Result<WrapDesc, A::Error> {
                <[WrapModeDesc; 2]>::deserialize(SeqAccessDeserializer::new(seq)).map(WrapDesc)
            }
        }
        d.deserialize_any(Visitor)
    }
}

/// `filter = "bilinear" | "nearest"`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FilterDesc {
    /// Blend the four nearest texels.
    #[default]
    Bilinear,
    /// The texel under the point.
    Nearest,
}

impl FilterDesc {
    fn is_default(&self) -> bool {
        *self == FilterDesc::Bilinear
    }
}

/// `encoding = "srgb" | "linear"`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EncodingDesc {
    /// The sRGB transfer curve (IEC 61966-2-1).
    Srgb,
    /// Linear values.
    Linear,
}

/// `channel = "r" | "g" | "b" | "a" | "luminance"`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ChannelDesc {
    /// Red.
    R,
    /// Green.
    G,
    /// Blue.
    B,
    /// Alpha.
    A,
    /// Rec.709 luminance of red, green and blue.
    Luminance,
}

/// A scale of texture coordinates: `[su, sv]`, or one number for both.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvScaleDesc(pub [f32; 2]);

impl Default for UvScaleDesc {
    fn default() -> Self {
        UvScaleDesc([1.0; 2])
    }
}

impl UvScaleDesc {
    fn is_default(&self) -> bool {
        *self == UvScaleDesc::default()
    }
}

impl Serialize for UvScaleDesc {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

impl<'de> Deserialize<'de> for UvScaleDesc {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = UvScaleDesc;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a scale: a number, or [su, sv]")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<UvScaleDesc, E> {
                Ok(UvScaleDesc([v as f32; 2]))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<UvScaleDesc, E> {
                Ok(UvScaleDesc([v as f32; 2]))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<UvScaleDesc, E> {
                Ok(UvScaleDesc([v as f32; 2]))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, seq: A) -> Result<UvScaleDesc, A::Error> {
                <[f32; 2]>::deserialize(SeqAccessDeserializer::new(seq)).map(UvScaleDesc)
            }
        }
        d.deserialize_any(Visitor)
    }
}

/// `normal_map = "file.png"` or `normal_map = { file = "file.png", strength = 1, … }`: a tangent-space
/// normal map (OpenGL convention, +y toward the top of the image, as glTF's), read as linear values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NormalMapDesc {
    /// The image, relative to the scene file's folder.
    pub file: String,
    /// Multiplies the tilt (the map's x and y) before normalising (default 1; glTF's `scale`).
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub strength: f32,
    /// As for image textures.
    #[serde(default, skip_serializing_if = "WrapDesc::is_default")]
    pub wrap: WrapDesc,
    /// As for image textures.
    #[serde(default, skip_serializing_if = "FilterDesc::is_default")]
    pub filter: FilterDesc,
    /// As for image textures.
    #[serde(default, skip_serializing_if = "UvScaleDesc::is_default")]
    pub scale: UvScaleDesc,
    /// As for image textures.
    #[serde(default, skip_serializing_if = "is_zero_offset")]
    pub offset: [f32; 2],
}

impl NormalMapDesc {
    /// The map in `file` with every option at its default.
    pub fn new(file: impl Into<String>) -> Self {
        NormalMapDesc {
            file: file.into(),
            strength: 1.0,
            wrap: WrapDesc::default(),
            filter: FilterDesc::default(),
            scale: UvScaleDesc::default(),
            offset: [0.0; 2],
        }
    }
}

fn one() -> f32 {
    1.0
}
fn is_one(x: &f32) -> bool {
    *x == 1.0
}

/// Deserialises a material's `normal_map`: a file name or a table.
pub(crate) fn normal_map_from_file_or_table<'de, D: Deserializer<'de>>(
    d: D,
) -> Result<Option<NormalMapDesc>, D::Error> {
    struct Visitor;
    impl<'de> serde::de::Visitor<'de> for Visitor {
        type Value = Option<NormalMapDesc>;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a normal map: an image file name, or a table { file = \"n.png\", strength = 1 }")
        }
        fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Self::Value, E> {
            Ok(Some(NormalMapDesc::new(v)))
        }
        fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
            NormalMapDesc::deserialize(MapAccessDeserializer::new(map)).map(Some)
        }
        fn visit_none<E: serde::de::Error>(self) -> Result<Self::Value, E> {
            Ok(None)
        }
        fn visit_unit<E: serde::de::Error>(self) -> Result<Self::Value, E> {
            Ok(None)
        }
    }
    d.deserialize_any(Visitor)
}

/// What the constant form of a parameter is, for the shared visitor.
trait ConstantForm: Sized {
    const EXPECTING: &'static str;
    fn from_number<E: serde::de::Error>(x: f64) -> Result<Self, E>;
    fn from_seq<'de, A: serde::de::SeqAccess<'de>>(seq: A) -> Result<Self, A::Error>;
}

impl ConstantForm for RgbDesc {
    const EXPECTING: &'static str = "a colour ([r, g, b] or a number for grey), an image file name, or a texture table { type = \"image\" | \"checkerboard\", … }";
    fn from_number<E: serde::de::Error>(x: f64) -> Result<Self, E> {
        Ok(RgbDesc([x as f32; 3]))
    }
    fn from_seq<'de, A: serde::de::SeqAccess<'de>>(seq: A) -> Result<Self, A::Error> {
        RgbDesc::deserialize(SeqAccessDeserializer::new(seq))
    }
}

impl ConstantForm for f32 {
    const EXPECTING: &'static str =
        "a number, an image file name, or a texture table { type = \"image\" | \"checkerboard\", … }";
    fn from_number<E: serde::de::Error>(x: f64) -> Result<Self, E> {
        Ok(x as f32)
    }
    fn from_seq<'de, A: serde::de::SeqAccess<'de>>(_: A) -> Result<Self, A::Error> {
        Err(serde::de::Error::invalid_type(serde::de::Unexpected::Seq, &Self::EXPECTING))
    }
}

/// A parameter read as its constant `C` or a texture of `C`s.
enum Parsed<C> {
    Constant(C),
    Texture(TextureDesc<C>),
}

struct ParamVisitor<C>(PhantomData<C>);

impl<'de, C: ConstantForm + Deserialize<'de>> serde::de::Visitor<'de> for ParamVisitor<C> {
    type Value = Parsed<C>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(C::EXPECTING)
    }
    fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Self::Value, E> {
        C::from_number(v).map(Parsed::Constant)
    }
    fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Self::Value, E> {
        C::from_number(v as f64).map(Parsed::Constant)
    }
    fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Self::Value, E> {
        C::from_number(v as f64).map(Parsed::Constant)
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, seq: A) -> Result<Self::Value, A::Error> {
        C::from_seq(seq).map(Parsed::Constant)
    }
    fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Self::Value, E> {
        Ok(Parsed::Texture(TextureDesc::image(v)))
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
        TextureDesc::deserialize(MapAccessDeserializer::new(map)).map(Parsed::Texture)
    }
}

impl<'de> Deserialize<'de> for ColourDesc {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(match d.deserialize_any(ParamVisitor::<RgbDesc>(PhantomData))? {
            Parsed::Constant(c) => ColourDesc::Constant(c),
            Parsed::Texture(t) => ColourDesc::Texture(t),
        })
    }
}

impl<'de> Deserialize<'de> for ScalarDesc {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(match d.deserialize_any(ParamVisitor::<f32>(PhantomData))? {
            Parsed::Constant(c) => ScalarDesc::Constant(c),
            Parsed::Texture(t) => ScalarDesc::Texture(t),
        })
    }
}

impl Serialize for ColourDesc {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            ColourDesc::Constant(c) => c.serialize(s),
            ColourDesc::Texture(t) => t.serialize(s),
        }
    }
}

impl Serialize for ScalarDesc {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            ScalarDesc::Constant(x) => x.serialize(s),
            ScalarDesc::Texture(t) => t.serialize(s),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq, Deserialize, Serialize)]
    #[serde(deny_unknown_fields)]
    struct Material {
        colour: ColourDesc,
        #[serde(default)]
        number: Option<ScalarDesc>,
        #[serde(default, deserialize_with = "normal_map_from_file_or_table")]
        normal_map: Option<NormalMapDesc>,
    }

    fn parse(text: &str) -> Result<Material, String> {
        toml::from_str(text).map_err(|e| e.message().to_owned())
    }

    #[test]
    fn every_form_parses() {
        let m = parse("colour = 0.5\nnumber = 1").unwrap();
        assert_eq!(m.colour, ColourDesc::constant([0.5; 3]));
        assert_eq!(m.number, Some(ScalarDesc::Constant(1.0)));
        let m = parse("colour = \"wood.png\"\nnumber = \"r.png\"\nnormal_map = \"n.png\"").unwrap();
        assert_eq!(m.colour, ColourDesc::Texture(TextureDesc::image("wood.png")));
        assert_eq!(m.number, Some(ScalarDesc::Texture(TextureDesc::image("r.png"))));
        assert_eq!(m.normal_map, Some(NormalMapDesc::new("n.png")));
        let m = parse(
            "colour = { type = \"image\", file = \"a.exr\", wrap = [\"clamp\", \"mirror\"], filter = \"nearest\", scale = 4, offset = [0.5, 0], encoding = \"linear\", factor = [1, 0.5, 0.25] }\n\
             number = { type = \"checkerboard\", even = 0.1, odd = 0.9, scale = [2, 3] }\n\
             normal_map = { file = \"n.png\", strength = 0.5, wrap = \"clamp\" }",
        )
        .unwrap();
        let ColourDesc::Texture(TextureDesc::Image { wrap, filter, scale, offset, encoding, factor, .. }) = m.colour
        else {
            panic!("{:?}", m.colour)
        };
        assert_eq!(wrap, WrapDesc([WrapModeDesc::Clamp, WrapModeDesc::Mirror]));
        assert_eq!((filter, scale, offset), (FilterDesc::Nearest, UvScaleDesc([4.0; 2]), [0.5, 0.0]));
        assert_eq!((encoding, factor), (Some(EncodingDesc::Linear), Some(RgbDesc([1.0, 0.5, 0.25]))));
        assert_eq!(
            m.number,
            Some(ScalarDesc::Texture(TextureDesc::Checkerboard {
                even: 0.1,
                odd: 0.9,
                scale: UvScaleDesc([2.0, 3.0]),
                offset: [0.0; 2]
            }))
        );
        assert_eq!(
            m.normal_map.as_ref().map(|n| (n.strength, n.wrap)),
            Some((0.5, WrapDesc([WrapModeDesc::Clamp; 2])))
        );
    }

    #[test]
    fn mistakes_name_what_is_wrong() {
        for (text, needle) in [
            ("colour = { type = \"image\", file = \"a.png\", wrp = \"clamp\" }", "unknown field `wrp`"),
            ("colour = { type = \"image\", file = \"a.png\", wrap = \"clmp\" }", "unknown variant `clmp`"),
            ("colour = { type = \"imag\", file = \"a.png\" }", "unknown variant `imag`"),
            ("colour = { type = \"image\" }", "missing field `file`"),
            ("colour = { type = \"checkerboard\", even = 1, odd = 0, wrap = \"clamp\" }", "unknown field `wrap`"),
            ("colour = [1, 2]", "invalid length 2"),
            ("colour = 1\nnumber = [1, 2, 3]", "invalid type: sequence"),
            ("colour = true", "invalid type: boolean"),
            ("colour = 1\nnormal_map = { file = \"n.png\", encoding = \"srgb\" }", "unknown field `encoding`"),
        ] {
            let e = parse(text).expect_err(text);
            assert!(e.contains(needle), "{text}: {e}");
        }
    }

    #[test]
    fn descriptions_round_trip() {
        for text in [
            "colour = [0.5, 0.25, 1.0]",
            "colour = { type = \"image\", file = \"a.png\", wrap = [\"clamp\", \"repeat\"], channel = \"g\", factor = 0.5 }\nnumber = { type = \"image\", file = \"b.png\", scale = [2, 1], factor = 0.5 }",
            "colour = { type = \"checkerboard\", even = [1, 0, 0], odd = 0, offset = [0.25, 0] }\nnormal_map = { file = \"n.png\", strength = 2, filter = \"nearest\" }",
        ] {
            let m = parse(text).unwrap();
            let again = toml::to_string(&m).unwrap();
            assert_eq!(parse(&again).unwrap(), m, "{again}");
        }
    }
}
