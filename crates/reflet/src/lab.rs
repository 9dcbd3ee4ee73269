//! The BRDF laboratory, shared by `reflet brdf`, `reflet serve` and the Python bindings: one material
//! with constant parameters, its furnace twin (white parameters), and the validation battery run on both,
//! so that every front end gives the same numbers for the same material; and its measurements — the
//! lobe in the plane of incidence and over the hemisphere, the directional albedo, the lit sphere's
//! scene. Only numbers here; drawing them is the caller's business.
//!
//! Angles are in degrees. The light is at θi on the left of the normal, wi = (−sin θi, 0, cos θi) turned
//! by φ about the normal; the viewer sweeps the plane, wo = (sin θo, 0, cos θo) turned by φ, θo from −90°
//! (the light's side) to 90° (the mirror direction is θo = θi).

use crate::bsdf::validate::{self, Case, Config, Report, Verdict};
use crate::bsdf::{AlbedoEstimate, Bsdf, Energy};
use crate::color::Rgb;
use crate::material::Material;
use crate::scene::desc::{ColourDesc, MaterialDesc, ScalarDesc};
use crate::scene::error::FieldPath;
use crate::scene::{Scene, SceneError, SceneFormat, build, load};
use crate::settings::RenderSettings;
use glam::Vec3;
use rayon::prelude::*;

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
/// stay; a measured material stays as it is.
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
        // Data, not parameters: the same table.
        MaterialDesc::Measured { .. } => {}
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
pub fn split_top_level(s: &str) -> Vec<&str> {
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
        cases.push(mark(Case::new(m.label.clone(), m.bsdf.clone())));
        if m.white != m.bsdf {
            cases.push(mark(Case::new(format!("{} [white]", m.label), m.white.clone()).white()));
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

/// A unit direction from θ (from the normal) and φ (azimuth), in degrees.
pub fn direction(theta_deg: f32, phi_deg: f32) -> Vec3 {
    let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
    Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
}

/// The lowercase name of an [`Energy`] class, as tables and JSON write it.
pub fn energy_name(e: Energy) -> &'static str {
    match e {
        Energy::Preserving => "preserving",
        Energy::Conserving => "conserving",
        Energy::NotConserving => "not conserving",
    }
}

/// A lobe in the plane of incidence: f(wo, wi) at each θo.
#[derive(Clone, Debug, PartialEq)]
pub struct PlaneLobe {
    /// θo, degrees, from −90° to 90°.
    pub theta_o: Vec<f32>,
    /// f(wo, wi), sr⁻¹, without the cosine, at each θo.
    pub f: Vec<Rgb>,
}

impl PlaneLobe {
    /// f·cos θo at each θo: the power reflected per unit solid angle about wo per unit incident power.
    pub fn f_cos(&self) -> Vec<Rgb> {
        self.f.iter().zip(&self.theta_o).map(|(&f, &t)| f * t.to_radians().cos().max(0.0)).collect()
    }
}

/// The lobe of `bsdf` in the plane of incidence at azimuth `phi`, light at `theta_i`, over `steps + 1`
/// equally spaced θo from −90° to 90°.
pub fn plane_lobe(bsdf: &Bsdf, theta_i: f32, phi: f32, steps: u32) -> PlaneLobe {
    let steps = steps.max(1);
    let theta_o: Vec<f32> = (0..=steps).map(|k| -90.0 + 180.0 * k as f32 / steps as f32).collect();
    let wi = direction(-theta_i, phi);
    let f = theta_o.iter().map(|&t| bsdf.eval(direction(t, phi), wi)).collect();
    PlaneLobe { theta_o, f }
}

/// The lobe over the whole hemisphere: f(wo, wi)·cos θo for the light at (`theta_i`, 180°) — on the
/// left, as in [`plane_lobe`] at φ = 0 — at wo = [`direction`](θo, φo) on a grid of `n_theta + 1` polar
/// angles θo = 90°·j/n_theta (j = 0 … n_theta) by `n_phi` azimuths φo = 360°·k/n_phi, row by row of θo.
pub fn hemisphere_lobe(bsdf: &Bsdf, theta_i: f32, n_theta: u32, n_phi: u32) -> Vec<Rgb> {
    let wi = direction(theta_i, 180.0);
    let (n_theta, n_phi) = (n_theta.max(1), n_phi.max(1));
    (0..=n_theta)
        .flat_map(|j| (0..n_phi).map(move |k| (90.0 * j as f32 / n_theta as f32, 360.0 * k as f32 / n_phi as f32)))
        .map(|(t, p)| bsdf.eval(direction(t, p), wi) * t.to_radians().cos().max(0.0))
        .collect()
}

/// The θo grid of an albedo curve: multiples of `step` degrees below 90°, then 89.5° (90° itself sees
/// nothing).
pub fn albedo_grid(step: f32) -> Vec<f32> {
    let step = if step.is_finite() && step > 0.0 { step } else { 5.0 };
    let mut t: Vec<f32> = (0..).map(|k| k as f32 * step).take_while(|&t| t < 89.5 - 1e-3).collect();
    t.push(89.5);
    t
}

/// The directional albedo of `bsdf` at each θo of `theta_o` (wo = [`direction`](θo, 0)), each from
/// `samples` draws fixed by `seed` ([`Bsdf::albedo`]), the angles in parallel.
pub fn albedo_curve(bsdf: &Bsdf, theta_o: &[f32], samples: u32, seed: u64) -> Vec<AlbedoEstimate> {
    theta_o.par_iter().map(|&t| bsdf.albedo(direction(t, 0.0), samples, seed)).collect()
}

/// The lit sphere's geometry: the camera's distance in sphere radii.
pub const SPHERE_DISTANCE: f32 = 1000.0;
/// Half the height of the lit sphere's view at the sphere, in radii.
pub const SPHERE_HALF_VIEW: f32 = 1.05;
/// Radiance of the lit sphere's background (lights nothing).
pub const SPHERE_BACKGROUND: f32 = 0.03;

/// The lit sphere's scene and its settings: a unit sphere at the origin made of `bsdf`, one directional light coming from
/// the direction `to_light` with irradiance `irradiance` (W/m²), a camera [`SPHERE_DISTANCE`] radii away
/// on +z with a narrow field of view (orthographic to within 0.06°), `size`² pixels at `spp` samples.
/// Built through the scene builder like any scene file, then given the BSDF; the direct integrator makes
/// each pixel f · E · cos θi.
///
/// The view frame: x to the right, y up, z toward the viewer.
pub fn sphere_scene(
    bsdf: Bsdf,
    label: &str,
    to_light: Vec3,
    irradiance: f32,
    size: u32,
    spp: u32,
) -> Result<(Scene, RenderSettings), SceneError> {
    let fov_y = 2.0 * (SPHERE_HALF_VIEW / SPHERE_DISTANCE).atan().to_degrees();
    let d = -to_light;
    let text = format!(
        "[render]\nwidth = {size}\nheight = {size}\nspp = {spp}\nbackground = {SPHERE_BACKGROUND}\n\
         [camera]\nposition = [0, 0, {SPHERE_DISTANCE}]\nlook_at = [0, 0, 0]\nfov_y = {fov_y}\n\
         [materials.m]\ntype = \"lambert\"\n\
         [[objects]]\nshape = {{ type = \"sphere\", center = [0, 0, 0], radius = 1 }}\nmaterial = \"m\"\n\
         [[lights]]\ntype = \"directional\"\ndirection = [{}, {}, {}]\nirradiance = {irradiance}\n",
        d.x, d.y, d.z
    );
    let (mut scene, settings) = load::load_str("<lit sphere>", &text, SceneFormat::Toml, &Default::default())?;
    scene.materials[0] = Material::new(label, bsdf);
    Ok((scene, settings))
}

/// The centre of pixel (px, py) of a `size`² lit-sphere image, in the sphere's units.
pub fn sphere_pixel_centre(px: u32, py: u32, size: u32) -> (f32, f32) {
    let s = size as f32;
    ((2.0 * (px as f32 + 0.5) / s - 1.0) * SPHERE_HALF_VIEW, (1.0 - 2.0 * (py as f32 + 0.5) / s) * SPHERE_HALF_VIEW)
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

    fn lab(body: &str) -> LabMaterial {
        LabMaterial::inline("m", body).unwrap()
    }

    /// A Lambert lobe is ρ/π everywhere in the plane, and ρ/π · cos θo over the hemisphere.
    #[test]
    fn lambert_lobes_are_constant() {
        let s = lab(r#"type = "lambert", reflectance = 0.6"#);
        let lobe = plane_lobe(&s.bsdf, 30.0, 0.0, 18);
        assert_eq!(lobe.theta_o.len(), 19);
        assert_eq!((lobe.theta_o[0], lobe.theta_o[9], lobe.theta_o[18]), (-90.0, 0.0, 90.0));
        let rho_pi = 0.6 / std::f32::consts::PI;
        // Above the horizon (at ±90° the viewer is on it: no reflection).
        assert!(lobe.f[1..18].iter().all(|f| (f.x - rho_pi).abs() < 1e-6));
        let hemi = hemisphere_lobe(&s.bsdf, 30.0, 6, 8);
        assert_eq!(hemi.len(), 7 * 8);
        for (j, row) in hemi.chunks(8).enumerate() {
            let want = rho_pi * (15.0 * j as f32).to_radians().cos();
            assert!(row.iter().all(|v| (v.x - want).abs() < 1e-5), "row {j}");
        }
    }

    /// The hemisphere lobe's φo = 0 and 180° columns are the plane lobe's θo > 0 and θo < 0 halves.
    #[test]
    fn hemisphere_lobe_contains_the_plane_lobe() {
        let s = lab(r#"type = "conductor", metal = "gold", roughness = 0.3"#);
        let plane = plane_lobe(&s.bsdf, 40.0, 0.0, 12);
        let f_cos = plane.f_cos();
        let hemi = hemisphere_lobe(&s.bsdf, 40.0, 6, 4);
        for j in 0..=6 {
            let forward = hemi[j * 4];
            let back = hemi[j * 4 + 2];
            assert!((forward - f_cos[6 + j]).abs().max_element() < 1e-5 * (1.0 + forward.max_element()), "{j}");
            assert!((back - f_cos[6 - j]).abs().max_element() < 1e-5 * (1.0 + back.max_element()), "{j}");
        }
    }

    #[test]
    fn albedo_grid_ends_at_grazing() {
        let g = albedo_grid(5.0);
        assert_eq!(g.len(), 19);
        assert_eq!((g[0], g[17], g[18]), (0.0, 85.0, 89.5));
        assert_eq!(*albedo_grid(30.0).last().unwrap(), 89.5);
    }

    /// A white Lambert's albedo is 1 at every angle, and the curve is its single estimates.
    #[test]
    fn albedo_curve_of_white_lambert_is_one() {
        let s = lab(r#"type = "lambert", reflectance = 0.5"#);
        let curve = albedo_curve(&s.white, &albedo_grid(30.0), 1000, 3);
        assert_eq!(curve.len(), 4);
        assert!(curve.iter().all(|a| (a.mean.x - 1.0).abs() < 1e-5));
        assert_eq!(curve[1], s.white.albedo(direction(30.0, 0.0), 1000, 3));
    }

    /// The lit sphere's centre pixel of a white Lambert sphere lit head-on is E/π (f · E · cos 0).
    #[test]
    fn lit_sphere_centre_is_e_over_pi() {
        let s = lab(r#"type = "lambert", reflectance = 1"#);
        let (scene, settings) = sphere_scene(s.bsdf.clone(), "w", Vec3::Z, 2.0, 33, 4).unwrap();
        let mut film = crate::Film::new(33, 33);
        crate::render::render(&scene, &settings, &mut film, &|_| {}, &std::sync::atomic::AtomicBool::new(false));
        let c = film.pixel(16, 16);
        assert!((c.x - 2.0 / std::f32::consts::PI).abs() < 1e-3, "{c}");
        let (x, y) = sphere_pixel_centre(16, 16, 33);
        assert!(x.abs() < 1e-6 && y.abs() < 1e-6);
        assert!(sphere_scene(s.bsdf.clone(), "w", Vec3::Z, 2.0, 0, 4).is_err());
    }
}
