//! The BRDF laboratory's materials, shared by `reflet brdf` and the Python bindings: one material with
//! constant parameters, its furnace twin (white parameters), and the validation battery run on both,
//! so that every front end gives the same numbers for the same material.

use crate::bsdf::Bsdf;
use crate::bsdf::validate::{self, Case, Config, Report, Verdict};
use crate::scene::desc::{ColourDesc, MaterialDesc, ScalarDesc};
use crate::scene::error::FieldPath;
use crate::scene::{SceneError, build, load};

/// A material ready for the laboratory.
#[derive(Clone, Debug, PartialEq)]
pub struct LabMaterial {
    /// Its name in tables and numbers (and in the battery's random numbers, which depend on it).
    pub label: String,
    /// The description it was built from.
    pub desc: MaterialDesc,
    /// The model, as given.
    pub bsdf: Bsdf,
    /// The same model with white parameters (reflectances and F = 1), for the furnace test.
    pub white: Bsdf,
}

impl LabMaterial {
    /// The material `desc` (already built as `bsdf`), with its furnace twin.
    pub fn new(label: String, desc: MaterialDesc, bsdf: Bsdf) -> Result<Self, String> {
        let white = build::material(&FieldPath::key("material"), &white_parameters(&desc))
            .map_err(|e| format!("{label}: the white-parameter model does not build: {}", e.message))?;
        Ok(LabMaterial { label, desc, bsdf, white })
    }

    /// A material given as the body of a TOML inline table ([`load::inline_material`]), labelled by
    /// [`inline_label`]; `name` stands for the file in errors.
    pub fn inline(name: &str, body: &str) -> Result<Self, SceneError> {
        let (desc, bsdf) = load::inline_material(name, body)?;
        Self::new(inline_label(body), desc, bsdf).map_err(|message| SceneError {
            file: name.to_owned(),
            location: None,
            message,
            help: None,
        })
    }

    /// A material from its description, validated as a scene file's `[materials.NAME]` with constant
    /// parameters; errors name `material.KEY`.
    pub fn from_desc(name: &str, label: String, desc: MaterialDesc) -> Result<Self, SceneError> {
        let bsdf = build::material(&FieldPath::key("material"), &desc).map_err(|e| SceneError {
            file: name.to_owned(),
            location: None,
            message: format!("{}: {}", e.path, e.message),
            help: Some(e.help),
        })?;
        Self::new(label, desc, bsdf).map_err(|message| SceneError {
            file: name.to_owned(),
            location: None,
            message,
            help: None,
        })
    }

    /// Why the statistical checks are skipped for this material, if they are ([`near_mirror`]).
    pub fn near_mirror(&self) -> Option<&'static str> {
        near_mirror(&self.desc)
    }
}

/// The furnace's version of a material: every reflectance and F0 set to 1, conductors given F = 1;
/// Phong plastic keeps its diffuse-to-specular ratio with kd + ks = 1 (its white is not kd = ks = 1,
/// which reflects up to twice what it receives by construction). Roughness and the other parameters
/// stay.
pub fn white_parameters(desc: &MaterialDesc) -> MaterialDesc {
    let one = ColourDesc::constant([1.0; 3]);
    let mut w = desc.clone();
    match &mut w {
        MaterialDesc::Lambert { reflectance, .. } | MaterialDesc::OrenNayar { reflectance, .. } => *reflectance = one,
        MaterialDesc::Plastic { diffuse, specular, .. } => {
            // Constant parameters only here (the laboratory refuses textured materials).
            let mean = |c: &ColourDesc| c.as_constant().map_or(0.5, |c| c.0.iter().sum::<f32>() / 3.0);
            let (kd, ks) = (mean(diffuse), mean(specular));
            let (kd, ks) = if kd + ks > 0.0 { (kd / (kd + ks), ks / (kd + ks)) } else { (1.0, 0.0) };
            *diffuse = ColourDesc::constant([kd; 3]);
            *specular = ColourDesc::constant([ks; 3]);
        }
        MaterialDesc::CookTorrance { diffuse, specular, .. } => {
            *diffuse = one.clone();
            *specular = one;
        }
        MaterialDesc::Conductor { metal, eta, k, base_color, specular_color, .. } => {
            *metal = None;
            *eta = None;
            *k = None;
            *base_color = Some(one);
            *specular_color = None;
        }
        MaterialDesc::MetalRough { base_color, .. } => *base_color = one,
        MaterialDesc::RoughPlastic { diffuse, .. } => *diffuse = one,
        MaterialDesc::Mirror { reflectance, .. } => *reflectance = one,
        MaterialDesc::Glass { transmittance, .. } => *transmittance = one,
    }
    w
}

/// Whether a material's lobe is too narrow for the statistical checks (the battery's own edge cases):
/// GGX roughness below 0.05, a Phong exponent above 256; the reason, if so.
pub fn near_mirror(desc: &MaterialDesc) -> Option<&'static str> {
    // The laboratory takes constant parameters only (textured materials are refused before this).
    let value = |x: &ScalarDesc| x.as_constant().unwrap_or(1.0);
    let rough = |r: &[&Option<ScalarDesc>]| r.iter().filter_map(|r| r.as_ref()).any(|r| value(r) < 0.05);
    let narrow = match desc {
        MaterialDesc::CookTorrance { roughness, metalness, .. } => value(metalness) > 0.0 && value(roughness) < 0.05,
        MaterialDesc::Conductor { roughness, roughness_u, roughness_v, .. } => {
            rough(&[roughness, roughness_u, roughness_v])
        }
        MaterialDesc::MetalRough { roughness, .. } | MaterialDesc::RoughPlastic { roughness, .. } => {
            value(roughness) < 0.05
        }
        MaterialDesc::Plastic { shininess, .. } => *shininess > 256.0,
        _ => false,
    };
    narrow.then_some(
        "a near-mirror lobe: χ² and the albedo estimate are skipped (as for the battery's edge cases), the deterministic checks run",
    )
}

/// A label for an inline material: its type, then its other `key=value` pairs in the order given, e.g.
/// `cook-torrance (roughness=0.3, metalness=1)`.
pub fn inline_label(body: &str) -> String {
    let body = body.trim();
    let body = body.strip_prefix('{').and_then(|b| b.strip_suffix('}')).unwrap_or(body);
    let mut kind = None;
    let mut rest = Vec::new();
    for pair in split_top_level(body) {
        let Some((key, value)) = pair.split_once('=') else { continue };
        let (key, value) = (key.trim(), value.split_whitespace().collect::<Vec<_>>().join(" "));
        if key == "type" {
            kind = Some(value.trim_matches(['"', '\'']).to_owned());
        } else {
            rest.push(format!("{key}={}", value.trim_matches(['"', '\''])));
        }
    }
    let kind = kind.unwrap_or_default();
    if rest.is_empty() { kind } else { format!("{kind} ({})", rest.join(", ")) }
}

/// `a = 1, b = [1, 2], c = "x, y"` → the three pairs: commas outside brackets and quotes.
fn split_top_level(s: &str) -> Vec<&str> {
    let (mut depth, mut quote, mut start, mut out) = (0i32, None, 0, Vec::new());
    for (i, c) in s.char_indices() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(c),
            (None, '[' | '{') => depth += 1,
            (None, ']' | '}') => depth -= 1,
            (None, ',') if depth == 0 => {
                out.push(&s[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    out.push(&s[start..]);
    out
}

/// The battery's cases for `materials`: each material, and its furnace twin `LABEL [white]` unless it
/// is its own; near-mirror materials get the deterministic checks only. Also the notes that say which
/// were skipped.
pub fn check_cases(materials: &[LabMaterial]) -> (Vec<Case>, Vec<String>) {
    let mut cases = Vec::new();
    let mut notes = Vec::new();
    for m in materials {
        let edge = m.near_mirror();
        if let Some(why) = edge {
            notes.push(format!("{}: {why}", m.label));
        }
        let mark = |c: Case| if edge.is_some() { c.edge() } else { c };
        cases.push(mark(Case::new(m.label.clone(), m.bsdf)));
        if m.white != m.bsdf {
            cases.push(mark(Case::new(format!("{} [white]", m.label), m.white).white()));
        } else if let Some(last) = cases.last_mut() {
            last.white = true;
        }
    }
    (cases, notes)
}

/// The battery's settings for `samples` per test and `seed`, as `reflet brdf check` runs it.
pub fn check_config(samples: u32, seed: u64) -> Config {
    Config { chi2_samples: samples, albedo_samples: samples, seed, ..Config::default() }
}

/// A report as `reflet brdf check --json` writes it: `passed`, the counts of each verdict, `results`.
pub fn report_json(report: &Report) -> serde_json::Value {
    let count = |v: Verdict| report.results.iter().filter(|r| r.verdict == v).count();
    serde_json::json!({
        "passed": report.passed(),
        "pass": count(Verdict::Pass),
        "fail": count(Verdict::Fail),
        "reported": count(Verdict::Reported),
        "results": report.results,
    })
}

/// Runs the battery on `materials` ([`check_cases`], [`check_config`]).
pub fn check(materials: &[LabMaterial], samples: u32, seed: u64) -> Report {
    let (cases, _) = check_cases(materials);
    validate::run(&cases, &check_config(samples, seed))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_keep_the_given_order() {
        assert_eq!(
            inline_label(r#"type = "cook-torrance", roughness = 0.3, metalness = 1"#),
            "cook-torrance (roughness=0.3, metalness=1)"
        );
        assert_eq!(
            inline_label(r#"{ type = "conductor", metal = "gold", base_color = [1, 0.8,  0.5] }"#),
            "conductor (metal=gold, base_color=[1, 0.8, 0.5])"
        );
    }

    #[test]
    fn white_parameters_build_and_are_white() {
        for body in [
            r#"type = "conductor", metal = "gold", roughness = 0.4"#,
            r#"type = "plastic", diffuse = 0.3, specular = 0.1"#,
            r#"type = "cook-torrance", diffuse = [1, 0.8, 0.5], metalness = 0.5"#,
            r#"type = "oren-nayar", model = "eon", roughness = 0.5, reflectance = 0.2"#,
        ] {
            let (desc, _) = load::inline_material("m", body).unwrap();
            build::material(&FieldPath::key("m"), &white_parameters(&desc)).unwrap();
        }
        let (desc, _) = load::inline_material("m", r#"type = "plastic", diffuse = 0.3, specular = 0.1"#).unwrap();
        let MaterialDesc::Plastic { diffuse, specular, .. } = white_parameters(&desc) else { unreachable!() };
        let (diffuse, specular) = (diffuse.as_constant().unwrap(), specular.as_constant().unwrap());
        assert!((diffuse.0[0] - 0.75).abs() < 1e-6 && (specular.0[0] - 0.25).abs() < 1e-6);
    }

    /// A material given as a description and as inline text is the same laboratory material; a white
    /// material is its own furnace twin (one case, marked white).
    #[test]
    fn descriptions_and_text_agree_and_white_materials_are_one_case() {
        let text = LabMaterial::inline("m", r#"type = "lambert", reflectance = 1"#).unwrap();
        let desc = LabMaterial::from_desc("m", text.label.clone(), text.desc.clone()).unwrap();
        assert_eq!(text, desc);
        let (cases, notes) = check_cases(&[text]);
        assert_eq!(cases.len(), 1);
        assert!(cases[0].white && notes.is_empty());
        let mirror = LabMaterial::inline("m", r#"type = "conductor", metal = "gold", roughness = 0.01"#).unwrap();
        let (cases, notes) = check_cases(&[mirror]);
        assert_eq!(cases.len(), 2);
        assert!(cases.iter().all(|c| !c.statistical) && notes.len() == 1);
    }
}
