//! The scene format's editable fields as data: for each material and light type, and for `[camera]` and
//! `[render]`, every field with its kind, valid range, default and one line of documentation. Editors
//! build their controls from it (`reflet serve`'s page: a slider per number, a colour picker per colour,
//! a selector per choice); the builder stays the judge of what is valid, and the tests below hold the
//! schema to the builder (each range's ends build, values past them are refused at the field's path, each
//! default is the one serde fills in).

use super::build::{MAX_LIGHT_SAMPLES, MAX_SIDE, MAX_SPP};
use crate::bsdf::fresnel::METALS;
use serde::Serialize;

/// What a field holds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Kind {
    /// A reflectance: `[r, g, b]` (or one number for grey) in [0, 1] per channel; the file may give a
    /// texture instead.
    Albedo,
    /// A colour ≥ 0 per channel without an upper bound (an intensity, a radiance, a complex index);
    /// `slider_max` is a sensible top for a control.
    Rgb {
        /// The top of a slider for the colour's scale.
        slider_max: f32,
    },
    /// One number in `[min, max]` (`min` excluded when `min_exclusive`; no bound where one is `None`,
    /// and then `slider_min`/`slider_max` are a sensible range for a control).
    Number {
        /// The smallest value, if any.
        min: Option<f32>,
        /// Whether `min` itself is refused.
        min_exclusive: bool,
        /// The largest value, if any.
        max: Option<f32>,
        /// Whether `max` itself is refused.
        max_exclusive: bool,
        /// The bottom of a slider.
        slider_min: f32,
        /// The top of a slider.
        slider_max: f32,
        /// Whether the value is a whole number.
        integer: bool,
    },
    /// One of a few names.
    Choice {
        /// The names, the default first where there is one.
        options: &'static [&'static str],
    },
    /// `true` or `false`.
    Bool,
    /// A point `[x, y, z]`.
    Point,
    /// A direction `[x, y, z]` (any length but zero).
    Direction,
}

/// A field's default value, as the file would write it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Preset {
    /// A number.
    Number(f32),
    /// A colour or a point.
    Triple([f32; 3]),
    /// A name.
    Name(&'static str),
    /// A switch.
    Bool(bool),
}

/// One field of a table.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Field {
    /// The key in the file.
    pub key: &'static str,
    /// What it holds.
    #[serde(flatten)]
    pub kind: Kind,
    /// The value when the file does not give one; `None` for a required field or one whose absence has
    /// its own meaning (told in `doc`).
    pub default: Option<Preset>,
    /// Whether the file must give it.
    pub required: bool,
    /// The field applies only when the field `.0` has one of the values `.1` (Oren-Nayar's `sigma` for
    /// `model = "qualitative"`).
    pub when: Option<(&'static str, &'static [&'static str])>,
    /// What it means, with its unit.
    pub doc: &'static str,
}

/// A table type: a material model, a light, `[camera]` or `[render]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Table {
    /// The `type` (`"cook-torrance"`), or the table's name for `camera` and `render`.
    pub name: &'static str,
    /// One line on what it is.
    pub doc: &'static str,
    /// Its fields, in the order an editor shows them.
    pub fields: &'static [Field],
}

/// The whole schema, for an editor.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Schema {
    /// The material models.
    pub materials: &'static [Table],
    /// The fields every material table takes beside its model's (emission).
    pub material_common: &'static [Field],
    /// The light types.
    pub lights: &'static [Table],
    /// `[camera]`.
    pub camera: Table,
    /// `[render]`.
    pub render: Table,
    /// The named metals of `type = "conductor"`'s `metal`.
    pub metals: &'static [&'static str],
}

/// The scene format's schema.
pub fn schema() -> Schema {
    Schema {
        materials: MATERIALS,
        material_common: MATERIAL_COMMON,
        lights: LIGHTS,
        camera: CAMERA,
        render: RENDER,
        metals: METAL_NAMES,
    }
}

/// The material model called `name`.
pub fn material(name: &str) -> Option<&'static Table> {
    MATERIALS.iter().find(|t| t.name == name)
}

/// The light type called `name`.
pub fn light(name: &str) -> Option<&'static Table> {
    LIGHTS.iter().find(|t| t.name == name)
}

const fn field(key: &'static str, kind: Kind, default: Option<Preset>, doc: &'static str) -> Field {
    Field { key, kind, default, required: false, when: None, doc }
}

const fn required(key: &'static str, kind: Kind, doc: &'static str) -> Field {
    Field { key, kind, default: None, required: true, when: None, doc }
}

const fn range(min: f32, max: f32) -> Kind {
    Kind::Number {
        min: Some(min),
        min_exclusive: false,
        max: Some(max),
        max_exclusive: false,
        slider_min: min,
        slider_max: max,
        integer: false,
    }
}

const fn unit() -> Kind {
    range(0.0, 1.0)
}

const fn at_least(min: f32, slider_max: f32) -> Kind {
    Kind::Number {
        min: Some(min),
        min_exclusive: false,
        max: None,
        max_exclusive: false,
        slider_min: min,
        slider_max,
        integer: false,
    }
}

const fn positive(slider_max: f32) -> Kind {
    Kind::Number {
        min: Some(0.0),
        min_exclusive: true,
        max: None,
        max_exclusive: false,
        slider_min: 0.0,
        slider_max,
        integer: false,
    }
}

const fn count(min: f32, max: f32, slider_max: f32) -> Kind {
    Kind::Number {
        min: Some(min),
        min_exclusive: false,
        max: Some(max),
        max_exclusive: false,
        slider_min: min,
        slider_max,
        integer: true,
    }
}

const fn grey(v: f32) -> Option<Preset> {
    Some(Preset::Triple([v; 3]))
}

const fn number(v: f32) -> Option<Preset> {
    Some(Preset::Number(v))
}

const METAL_NAMES: &[&str] = &{
    let mut names = [""; METALS.len()];
    let mut i = 0;
    while i < METALS.len() {
        names[i] = METALS[i].name;
        i += 1;
    }
    names
};

const ALBEDO: Kind = Kind::Albedo;
/// A half-angle in (0, 180] degrees; a field of view in (0, 180).
const DEGREES_HALF: Kind = Kind::Number {
    min: Some(0.0),
    min_exclusive: true,
    max: Some(180.0),
    max_exclusive: false,
    slider_min: 0.0,
    slider_max: 180.0,
    integer: false,
};
const FIELD_OF_VIEW: Kind = Kind::Number {
    min: Some(0.0),
    min_exclusive: true,
    max: Some(180.0),
    max_exclusive: true,
    slider_min: 5.0,
    slider_max: 150.0,
    integer: false,
};
const SIDE: Kind = count(1.0, MAX_SIDE as f32, 1920.0);

const MATERIALS: &[Table] = &[
    Table {
        name: "lambert",
        doc: "ideal diffuse reflection",
        fields: &[field("reflectance", ALBEDO, grey(0.5), "albedo ρ")],
    },
    Table {
        name: "oren-nayar",
        doc: "rough diffuse reflection: the qualitative model (the seed's), Fujii's, or the energy-preserving EON",
        fields: &[
            field("reflectance", ALBEDO, grey(0.5), "facet albedo ρ"),
            field(
                "model",
                Kind::Choice { options: &["qualitative", "fujii", "eon"] },
                Some(Preset::Name("qualitative")),
                "which Oren-Nayar model",
            ),
            Field {
                when: Some(("model", &["qualitative"])),
                ..field("sigma", at_least(0.0, 1.0), number(0.0), "slope deviation σ, radians")
            },
            Field {
                when: Some(("model", &["fujii", "eon"])),
                ..field("roughness", unit(), number(0.0), "roughness in [0, 1]")
            },
        ],
    },
    Table {
        name: "plastic",
        doc: "Lambert diffuse plus a Phong lobe",
        fields: &[
            field("diffuse", ALBEDO, grey(0.5), "diffuse albedo kd"),
            field("specular", ALBEDO, grey(0.04), "specular colour ks"),
            field("shininess", at_least(0.0, 256.0), number(32.0), "Phong exponent s"),
            field(
                "specular_form",
                Kind::Choice { options: &["normalized", "classic"] },
                Some(Preset::Name("normalized")),
                "classic: the report's ks cosˢα / cos θi; normalized: ks (s + 2)/(2π) cosˢα",
            ),
        ],
    },
    Table {
        name: "cook-torrance",
        doc: "the seed's Oren-Nayar + GGX metalness mix",
        fields: &[
            field("diffuse", ALBEDO, grey(0.5), "diffuse colour (Oren-Nayar)"),
            field("specular", ALBEDO, grey(0.04), "specular colour F0"),
            field("roughness", unit(), number(0.5), "roughness σ, α = σ²"),
            field("metalness", unit(), number(0.0), "mix between diffuse (0) and specular (1)"),
            field(
                "geometry",
                Kind::Choice { options: &["smith", "schlick-ggx"] },
                Some(Preset::Name("smith")),
                "the masking-shadowing term: height-correlated Smith, or the report's Schlick-GGX",
            ),
            field(
                "diffuse_sigma",
                at_least(0.0, 1.0),
                None,
                "σ of the Oren-Nayar diffuse part, radians; absent: the roughness",
            ),
            field(
                "multiscatter",
                Kind::Bool,
                None,
                "Kulla-Conty energy compensation; absent: on with smith, off with schlick-ggx",
            ),
        ],
    },
    Table {
        name: "conductor",
        doc: "a rough metal (GGX): a named metal, a complex index (eta, k), or F82-tint (base_color)",
        fields: &[
            field(
                "metal",
                Kind::Choice { options: METAL_NAMES },
                None,
                "a named metal (exact Fresnel with its complex index)",
            ),
            field(
                "eta",
                Kind::Rgb { slider_max: 4.0 },
                None,
                "real part of the complex index of refraction, per channel (with k)",
            ),
            field("k", Kind::Rgb { slider_max: 8.0 }, None, "extinction coefficient, per channel (with eta)"),
            field("base_color", ALBEDO, None, "F0 of the F82-tint model"),
            Field {
                when: Some(("base_color", &[])),
                ..field("specular_color", ALBEDO, grey(1.0), "the F82-tint model's tint at 82°")
            },
            field("roughness", unit(), number(0.3), "isotropic roughness r, α = r²"),
            field(
                "roughness_u",
                unit(),
                None,
                "roughness along the first tangent (with roughness_v, instead of roughness)",
            ),
            field("roughness_v", unit(), None, "roughness along the second tangent"),
            field("multiscatter", Kind::Bool, Some(Preset::Bool(true)), "Kulla-Conty energy compensation"),
        ],
    },
    Table {
        name: "metal-rough",
        doc: "glTF 2.0's metallic-roughness BRDF",
        fields: &[
            field("base_color", ALBEDO, grey(1.0), "base colour"),
            field("metallic", unit(), number(1.0), "metalness"),
            field("roughness", unit(), number(1.0), "roughness r, α = r²"),
            field("multiscatter", Kind::Bool, Some(Preset::Bool(true)), "Kulla-Conty energy compensation"),
        ],
    },
    Table {
        name: "rough-plastic",
        doc: "a GGX dielectric coat over a diffuse base",
        fields: &[
            field("diffuse", ALBEDO, grey(0.5), "base albedo"),
            field("roughness", unit(), number(0.3), "coat roughness r, α = r²"),
            field("ior", at_least(1.0, 3.0), number(1.5), "coat index of refraction"),
        ],
    },
    Table {
        name: "mirror",
        doc: "a perfect mirror",
        fields: &[field("reflectance", ALBEDO, grey(1.0), "reflectance")],
    },
    Table {
        name: "glass",
        doc: "a smooth dielectric, reflecting and refracting",
        fields: &[
            field(
                "ior",
                Kind::Number {
                    min: Some(0.0),
                    min_exclusive: true,
                    max: Some(10.0),
                    max_exclusive: false,
                    slider_min: 1.0,
                    slider_max: 3.0,
                    integer: false,
                },
                number(1.5),
                "index of refraction",
            ),
            field("transmittance", ALBEDO, grey(1.0), "colour of the transmitted light"),
        ],
    },
];

const MATERIAL_COMMON: &[Field] = &[
    field(
        "emission",
        Kind::Rgb { slider_max: 50.0 },
        None,
        "radiance emitted by every surface of this material, W/(m² sr): each becomes an area light",
    ),
    Field {
        when: Some(("emission", &[])),
        ..field("two_sided", Kind::Bool, Some(Preset::Bool(false)), "whether the emission leaves both sides")
    },
];

const INTENSITY: Kind = Kind::Rgb { slider_max: 200.0 };
const RADIANCE: Kind = Kind::Rgb { slider_max: 50.0 };

const LIGHTS: &[Table] = &[
    Table {
        name: "point",
        doc: "a point light",
        fields: &[
            required("position", Kind::Point, "position"),
            required("intensity", INTENSITY, "radiant intensity, W/sr"),
        ],
    },
    Table {
        name: "spot",
        doc: "a spot light",
        fields: &[
            required("position", Kind::Point, "position"),
            required("direction", Kind::Direction, "the direction it shines"),
            required("intensity", INTENSITY, "intensity on the axis, W/sr"),
            field(
                "inner_angle",
                range(0.0, 180.0),
                number(25.0),
                "half-angle of full intensity, degrees (≤ outer_angle)",
            ),
            field("outer_angle", DEGREES_HALF, number(30.0), "half-angle of the cone's edge, degrees"),
        ],
    },
    Table {
        name: "directional",
        doc: "light from one direction (the sun)",
        fields: &[
            required("direction", Kind::Direction, "the direction in which the light travels"),
            required("irradiance", Kind::Rgb { slider_max: 20.0 }, "irradiance on a surface facing the light, W/m²"),
        ],
    },
    Table {
        name: "quad",
        doc: "a one-sided area light, emitting on the side of edge_u × edge_v",
        fields: &[
            required("corner", Kind::Point, "a corner"),
            required("edge_u", Kind::Point, "first edge"),
            required("edge_v", Kind::Point, "second edge"),
            field("radiance", RADIANCE, None, "emitted radiance, W/(m² sr) (or power)"),
            field("power", Kind::Rgb { slider_max: 1000.0 }, None, "emitted power, W (or radiance)"),
            field("samples", count(1.0, MAX_LIGHT_SAMPLES as f32, 16.0), number(1.0), "samples per shading point"),
        ],
    },
    Table {
        name: "sphere",
        doc: "a spherical area light, emitting outward",
        fields: &[
            required("center", Kind::Point, "centre"),
            required("radius", positive(2.0), "radius"),
            field("radiance", RADIANCE, None, "emitted radiance, W/(m² sr) (or power)"),
            field("power", Kind::Rgb { slider_max: 1000.0 }, None, "emitted power, W (or radiance)"),
            field("samples", count(1.0, MAX_LIGHT_SAMPLES as f32, 16.0), number(1.0), "samples per shading point"),
        ],
    },
    Table {
        name: "environment",
        doc: "light from every direction: a colour or an equirectangular image",
        fields: &[
            field("radiance", RADIANCE, None, "constant radiance, W/(m² sr) (or file)"),
            field("scale", at_least(0.0, 4.0), number(1.0), "multiplies the radiance"),
            field(
                "rotation",
                Kind::Number {
                    min: None,
                    min_exclusive: false,
                    max: None,
                    max_exclusive: false,
                    slider_min: -180.0,
                    slider_max: 180.0,
                    integer: false,
                },
                number(0.0),
                "turn about +y, degrees",
            ),
        ],
    },
];

const CAMERA: Table = Table {
    name: "camera",
    doc: "a perspective pinhole camera",
    fields: &[
        required("position", Kind::Point, "eye position"),
        required("look_at", Kind::Point, "a point the camera looks at"),
        field("up", Kind::Direction, Some(Preset::Triple([0.0, 1.0, 0.0])), "the world's up direction"),
        field("fov_y", FIELD_OF_VIEW, number(60.0), "vertical field of view, degrees, in (0, 180)"),
    ],
};

const RENDER: Table = Table {
    name: "render",
    doc: "image size, sampling and output",
    fields: &[
        field("width", SIDE, number(600.0), "image width, pixels (at most 2²⁶ pixels in all)"),
        field("height", SIDE, number(400.0), "image height, pixels"),
        field("spp", count(1.0, MAX_SPP as f32, 1024.0), number(32.0), "samples per pixel"),
        field(
            "seed",
            Kind::Number {
                min: Some(0.0),
                min_exclusive: false,
                max: None,
                max_exclusive: false,
                slider_min: 0.0,
                slider_max: 1000.0,
                integer: true,
            },
            number(0.0),
            "seed of the random numbers",
        ),
        field(
            "sampler",
            Kind::Choice { options: &["sobol", "stratified", "independent"] },
            Some(Preset::Name("sobol")),
            "the sequence of random numbers",
        ),
        field(
            "background",
            Kind::Rgb { slider_max: 1.0 },
            grey(0.0),
            "radiance of rays that leave the scene (lights nothing)",
        ),
        field(
            "display",
            Kind::Choice { options: &["srgb", "linear"] },
            Some(Preset::Name("srgb")),
            "how the PNG encodes linear values",
        ),
    ],
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Overrides, Scene, SceneFormat, load_str};

    /// Which table of a scene a [`Table`] describes.
    #[derive(Clone, Copy, PartialEq)]
    enum Place {
        Material,
        Light,
        Camera,
        Render,
    }

    fn tables() -> Vec<(&'static Table, Place)> {
        let materials = MATERIALS.iter().map(|t| (t, Place::Material));
        let lights = LIGHTS.iter().map(|t| (t, Place::Light));
        materials.chain(lights).chain([(&CAMERA, Place::Camera), (&RENDER, Place::Render)]).collect()
    }

    /// The lines a table needs for the builder to accept it: its type, its required fields, a
    /// conductor's Fresnel, and what `key` needs beside it (its condition, its companions), without the
    /// lines that would clash with `key`.
    fn base(table: &Table, place: Place, key: Option<&str>) -> Vec<String> {
        let mut lines = match place {
            Place::Material | Place::Light => vec![format!("type = \"{}\"", table.name)],
            Place::Camera => vec!["position = [0, 0, 0]".into(), "look_at = [0, 0, 1]".into()],
            Place::Render => vec![],
        };
        let fresnel = ["metal", "eta", "k", "base_color", "specular_color"];
        if table.name == "conductor" && !key.is_some_and(|k| fresnel.contains(&k)) {
            lines.push("metal = \"gold\"".into());
        }
        if place == Place::Material || place == Place::Light {
            for f in table.fields.iter().filter(|f| f.required) {
                let value = match (f.key, f.kind) {
                    ("edge_u", _) => "[1, 0, 0]",
                    ("edge_v", _) => "[0, 0, 1]",
                    (_, Kind::Direction) => "[0, -1, 1]",
                    (_, Kind::Point) => "[0, 3, 0]",
                    _ => "1",
                };
                lines.push(format!("{} = {value}", f.key));
            }
        }
        let companion = match (table.name, key.unwrap_or("")) {
            ("oren-nayar", "roughness") => "model = \"eon\"",
            ("conductor", "eta") => "k = [3, 2, 1]",
            ("conductor", "k") => "eta = [0.2, 0.3, 1.4]",
            ("conductor", "specular_color") => "base_color = 0.9",
            ("conductor", "roughness_u") => "roughness_v = 0.2",
            ("conductor", "roughness_v") => "roughness_u = 0.2",
            ("spot", "outer_angle") => "inner_angle = 0",
            ("quad" | "sphere", "radiance" | "power") | ("environment", "radiance") => "",
            ("quad" | "sphere" | "environment", _) => "radiance = 1",
            (_, "two_sided") => "emission = 1",
            _ => "",
        };
        if !companion.is_empty() {
            lines.push(companion.into());
        }
        lines.retain(|l| !key.is_some_and(|k| l.starts_with(&format!("{k} ="))));
        lines
    }

    /// Builds a scene whose table of `place` is `table`'s base for `key` with `key = value` (no value:
    /// without the key).
    fn build(
        table: &Table,
        place: Place,
        key: &str,
        value: Option<&str>,
    ) -> Result<(Scene, crate::RenderSettings), crate::SceneError> {
        let mut lines = base(table, place, Some(key));
        if let Some(value) = value {
            lines.push(format!("{key} = {value}"));
        }
        let body = lines.join("\n");
        let (material, light) = ("type = \"lambert\"", "type = \"point\"\nposition = [0, 0, -2]\nintensity = 60");
        let camera = "position = [0, 0, 0]\nlook_at = [0, 0, 1]";
        let (render, camera, material, light) = match place {
            Place::Material => ("", camera, body.as_str(), light),
            Place::Light => ("", camera, material, body.as_str()),
            Place::Camera => ("", body.as_str(), material, light),
            Place::Render => (body.as_str(), camera, material, light),
        };
        let text = format!(
            "[render]\n{render}\n[camera]\n{camera}\n[materials.m]\n{material}\n\
             [[objects]]\nshape = {{ type = \"sphere\", center = [0, 0, 3], radius = 1 }}\nmaterial = \"m\"\n\
             [[lights]]\n{light}\n"
        );
        load_str("schema.toml", &text, SceneFormat::Toml, &Overrides::default())
    }

    fn number_text(x: f32, integer: bool) -> String {
        if integer { format!("{}", x as i64) } else { format!("{x:?}") }
    }

    /// Each number's range is the builder's: its ends build, values just past them are refused with a
    /// message naming the field.
    #[test]
    fn ranges_are_the_builders() {
        for (table, place) in tables() {
            for f in table.fields {
                let Kind::Number { min, min_exclusive, max, max_exclusive, slider_max, integer, .. } = f.kind else {
                    continue;
                };
                let ctx = format!("{}.{}", table.name, f.key);
                let step = if integer { 1.0 } else { 1e-3 };
                let ok = |x: f32| {
                    build(table, place, f.key, Some(&number_text(x, integer)))
                        .unwrap_or_else(|e| panic!("{ctx} = {x}: {e}"));
                };
                let refused = |x: f32| {
                    let e =
                        build(table, place, f.key, Some(&number_text(x, integer))).expect_err(&format!("{ctx} = {x}"));
                    assert!(e.message.contains(f.key), "{ctx} = {x}: {e}");
                };
                if let Some(min) = min {
                    ok(if min_exclusive { min + step } else { min });
                    let below = if min_exclusive { min } else { min - step };
                    // Whole numbers below 0 are not even of the field's type.
                    if !(integer && below < 0.0) {
                        refused(below);
                    }
                }
                // A spot's inner angle is bounded by the outer one (30° by default), an image's width by
                // the pixel count, not only by their own ranges.
                if !["inner_angle", "width", "height"].contains(&f.key) {
                    let top = max.unwrap_or(slider_max);
                    ok(if max_exclusive { top - step } else { top });
                }
                if let Some(max) = max {
                    refused(if max_exclusive { max } else { max + step.max(max * 1e-3) });
                }
            }
        }
    }

    /// Colours: reflectances build at 0 and 1 and are refused above 1; the others build above 1; both
    /// are refused below 0. Choices build with each option; switches with both values.
    #[test]
    fn colours_choices_and_switches_are_the_builders() {
        for (table, place) in tables() {
            for f in table.fields {
                let ctx = format!("{}.{}", table.name, f.key);
                let ok = |v: &str| {
                    build(table, place, f.key, Some(v)).unwrap_or_else(|e| panic!("{ctx} = {v}: {e}"));
                };
                let refused = |v: &str| {
                    let e = build(table, place, f.key, Some(v)).expect_err(&format!("{ctx} = {v}"));
                    assert!(e.message.contains(f.key), "{ctx} = {v}: {e}");
                };
                match f.kind {
                    Kind::Albedo => {
                        ok("[0, 0.5, 1]");
                        refused("[0.5, 1.5, 0.5]");
                        refused("-0.1");
                    }
                    Kind::Rgb { .. } => {
                        ok("[0, 0.5, 100]");
                        refused("[-1, 1, 1]");
                    }
                    Kind::Choice { options } => options.iter().for_each(|o| ok(&format!("\"{o}\""))),
                    Kind::Bool => {
                        ok("false");
                        ok("true");
                    }
                    Kind::Point | Kind::Direction | Kind::Number { .. } => {}
                }
            }
        }
    }

    /// Each default is what the scene is without the field: giving the default changes nothing built.
    #[test]
    fn defaults_are_the_builders() {
        for (table, place) in tables() {
            for f in table.fields.iter().filter(|f| !f.required) {
                let Some(d) = f.default else { continue };
                let ctx = format!("{}.{}", table.name, f.key);
                let value = match d {
                    Preset::Number(x) => number_text(x, matches!(f.kind, Kind::Number { integer: true, .. })),
                    Preset::Triple(v) => format!("[{:?}, {:?}, {:?}]", v[0], v[1], v[2]),
                    Preset::Name(n) => format!("\"{n}\""),
                    Preset::Bool(b) => b.to_string(),
                };
                let (without, without_settings) =
                    build(table, place, f.key, None).unwrap_or_else(|e| panic!("{ctx}: {e}"));
                let (with, with_settings) =
                    build(table, place, f.key, Some(&value)).unwrap_or_else(|e| panic!("{ctx} = {value}: {e}"));
                assert_eq!(with.materials, without.materials, "{ctx}");
                assert_eq!(with.lights, without.lights, "{ctx}");
                assert_eq!(with.camera, without.camera, "{ctx}");
                assert_eq!((with_settings, with.background), (without_settings, without.background), "{ctx}");
            }
        }
    }

    /// Every type of the file format has its table.
    #[test]
    fn every_type_is_described() {
        for name in [
            "lambert",
            "oren-nayar",
            "plastic",
            "cook-torrance",
            "conductor",
            "metal-rough",
            "rough-plastic",
            "mirror",
            "glass",
        ] {
            assert!(material(name).is_some(), "{name}");
        }
        for name in ["point", "spot", "directional", "quad", "sphere", "environment"] {
            assert!(light(name).is_some(), "{name}");
        }
        assert_eq!(METAL_NAMES.len(), METALS.len());
        let json = serde_json::to_value(schema()).unwrap();
        assert_eq!(json["materials"][4]["fields"][0]["options"][0], "gold");
        assert_eq!(json["camera"]["fields"][3]["max"], 180.0);
    }
}
