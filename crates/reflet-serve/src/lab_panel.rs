//! The BRDF panel's numbers for a material of the scene: the lobe in the plane of incidence, the lobe
//! over the hemisphere, the directional albedo beside its furnace twin, the lit sphere, and the
//! validation battery's verdicts — all from [`reflet::lab`], the code behind `reflet brdf`.

use crate::frame::{Frame, View};
use reflet::bsdf::AlbedoEstimate;
use reflet::lab::{self, LabMaterial};
use reflet::scene::build;
use reflet::scene::desc::MaterialDesc;
use reflet::scene::error::FieldPath;
use serde::Deserialize;
use serde_json::{Value as Json, json};
use std::sync::atomic::AtomicBool;

/// What the panel asks for.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LabRequest {
    /// The material's name in the scene.
    pub material: String,
    /// The light's angle from the normal, degrees.
    #[serde(default = "default_theta_i")]
    pub theta_i: f32,
    /// The plane of incidence's azimuth, degrees.
    #[serde(default)]
    pub phi: f32,
    /// Samples per albedo estimate.
    #[serde(default = "default_samples")]
    pub samples: u32,
    /// The lit sphere's side in pixels (0: none).
    #[serde(default = "default_sphere_size")]
    pub sphere_size: u32,
    /// The lit sphere's light: angle from the view axis, degrees.
    #[serde(default = "default_light_theta")]
    pub light_theta: f32,
    /// The lit sphere's light: azimuth about the view axis, degrees.
    #[serde(default)]
    pub light_phi: f32,
}

fn default_theta_i() -> f32 {
    45.0
}
fn default_samples() -> u32 {
    8192
}
fn default_sphere_size() -> u32 {
    160
}
fn default_light_theta() -> f32 {
    30.0
}

/// Polar and azimuthal steps of the hemisphere lobe.
const HEMISPHERE: (u32, u32) = (24, 48);
/// θo steps of the plane lobe.
const PLANE_STEPS: u32 = 360;
/// The albedo curve's spacing, degrees.
const ALBEDO_STEP: f32 = 5.0;
/// Samples per pixel of the lit sphere.
const SPHERE_SPP: u32 = 8;

impl LabRequest {
    /// Refuses values out of range, with what to give instead.
    pub fn check(&self) -> Result<(), String> {
        let angle = |name: &str, v: f32, lo: f32, hi: f32| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(format!("{name} = {v}: give an angle in [{lo}, {hi}] degrees"))
            }
        };
        angle("theta_i", self.theta_i, 0.0, 89.9)?;
        angle("phi", self.phi, -360.0, 360.0)?;
        angle("light_theta", self.light_theta, 0.0, 180.0)?;
        angle("light_phi", self.light_phi, -360.0, 360.0)?;
        if !(16..=1_000_000).contains(&self.samples) {
            return Err(format!("samples = {}: give between 16 and 1000000", self.samples));
        }
        if self.sphere_size > 512 {
            return Err(format!("sphere_size = {}: give at most 512 pixels", self.sphere_size));
        }
        Ok(())
    }
}

/// The laboratory's material `name` of the scene: one BSDF with constant parameters (a textured
/// material is refused, with the builder's words and the field's path in the scene).
pub fn lab_material(name: &str, desc: &MaterialDesc) -> Result<LabMaterial, String> {
    let bsdf = build::material(&FieldPath::key("materials").at(name), desc)
        .map_err(|e| format!("{}: {} (help: {})", e.path, e.message, e.help))?;
    LabMaterial::new(name.to_owned(), desc.clone(), bsdf)
}

/// The panel's numbers for one material, as JSON.
pub fn numbers(s: &LabMaterial, r: &LabRequest) -> Json {
    let plane = lab::plane_lobe(&s.bsdf, r.theta_i, r.phi, PLANE_STEPS);
    let hemi = lab::hemisphere_lobe(&s.bsdf, r.theta_i, HEMISPHERE.0, HEMISPHERE.1);
    let grid = lab::albedo_grid(ALBEDO_STEP);
    let seed = 1;
    let albedo = lab::albedo_curve(&s.bsdf, &grid, r.samples, seed);
    let furnace = lab::albedo_curve(&s.white, &grid, r.samples, seed);
    let est = |a: &AlbedoEstimate| json!({ "mean": a.mean.to_array(), "std_error": a.std_error.to_array() });
    json!({
        "model": s.bsdf.name(),
        "energy": lab::energy_name(s.bsdf.energy()),
        "delta": s.bsdf.is_delta(),
        "lobe": {
            "theta_o": plane.theta_o,
            "f": plane.f.iter().map(|f| f.to_array()).collect::<Vec<_>>(),
        },
        "hemisphere": {
            "n_theta": HEMISPHERE.0,
            "n_phi": HEMISPHERE.1,
            "f_cos": hemi.iter().map(|f| f.to_array()).collect::<Vec<_>>(),
        },
        "albedo": {
            "theta_o": grid,
            "samples": r.samples,
            "albedo": albedo.iter().map(est).collect::<Vec<_>>(),
            "furnace": furnace.iter().map(est).collect::<Vec<_>>(),
        },
    })
}

/// The lit sphere of a material, rendered by the library, as a frame of `view`.
pub fn sphere(s: &LabMaterial, r: &LabRequest, view: View, id: u64) -> Result<Option<Frame>, String> {
    if r.sphere_size == 0 {
        return Ok(None);
    }
    let to_light = lab::direction(r.light_theta, r.light_phi);
    let (scene, settings) =
        lab::sphere_scene(s.bsdf.clone(), "m", to_light, std::f32::consts::PI, r.sphere_size, SPHERE_SPP)
            .map_err(|e| e.to_string())?;
    let mut film = reflet::Film::new(r.sphere_size, r.sphere_size);
    reflet::render::render(&scene, &settings, &mut film, &|_| {}, &AtomicBool::new(false));
    Ok(Some(Frame::of(&film, view, id, SPHERE_SPP)))
}

/// The validation battery on a material and its furnace twin, as `reflet brdf check` runs it (seed 7):
/// the verdicts as JSON.
pub fn battery(m: &LabMaterial, samples: u32) -> Json {
    let report = lab::check(std::slice::from_ref(m), samples, 7);
    let mut out = lab::report_json(&report);
    out["samples"] = Json::from(samples);
    out["note"] = m.near_mirror().map_or(Json::Null, Json::from);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use reflet::scene::load::inline_material;

    fn request() -> LabRequest {
        serde_json::from_value(json!({ "material": "m", "samples": 256, "sphere_size": 24 })).unwrap()
    }

    #[test]
    fn numbers_have_every_curve() {
        let s = lab_material("m", &inline_material("m", r#"type = "lambert", reflectance = 0.5"#).unwrap().0).unwrap();
        let n = numbers(&s, &request());
        assert_eq!(n["lobe"]["theta_o"].as_array().unwrap().len(), 361);
        assert_eq!(n["hemisphere"]["f_cos"].as_array().unwrap().len(), 25 * 48);
        assert_eq!(n["albedo"]["furnace"][0]["mean"][0].as_f64().unwrap(), 1.0);
        let frame = sphere(&s, &request(), View::Sphere, 3).unwrap().unwrap();
        assert_eq!((frame.width, frame.height, frame.version), (24, 24, 3));
    }

    #[test]
    fn textured_materials_are_refused_by_name() {
        let textured: MaterialDesc = toml::from_str::<toml::Table>("type = \"lambert\"\nreflectance = \"wood.png\"")
            .unwrap()
            .try_into()
            .unwrap();
        let e = lab_material("floor", &textured).unwrap_err();
        assert!(e.starts_with("materials.floor.reflectance: "), "{e}");
    }

    #[test]
    fn requests_are_checked() {
        let mut r = request();
        r.theta_i = 95.0;
        assert!(r.check().unwrap_err().contains("theta_i"));
        let mut r = request();
        r.samples = 0;
        assert!(r.check().is_err());
        assert!(request().check().is_ok());
    }

    #[test]
    fn the_battery_passes_lambert() {
        let s = lab_material("m", &inline_material("m", r#"type = "lambert", reflectance = 0.5"#).unwrap().0).unwrap();
        let b = battery(&s, 2000);
        assert_eq!(b["passed"], true, "{b}");
        assert!(b["pass"].as_u64().unwrap() > 0);
    }
}
