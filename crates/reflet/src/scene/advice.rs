//! Warnings about scenes that would render black, or partly black, for a reason the user can fix.
//!
//! reflet keeps the integrator the scene asks for (the default, `direct`, is the seed report's
//! algorithm, and an image should not change its meaning because a mirror was added): instead, the
//! scene's builder adds these to [`Scene::warnings`], which `reflet check` and `reflet render` print,
//! one line each — what, why, and the fix.

use super::Scene;
use crate::settings::{Integrator, RenderSettings};

/// The warnings for `scene`: objects whose material has only delta lobes (a mirror, smooth glass)
/// under the direct integrator, which follows no reflection or refraction; a scene without lights.
pub fn warnings(scene: &Scene, settings: &RenderSettings) -> Vec<String> {
    let mut out = Vec::new();
    if scene.lights.is_empty() {
        out.push(
            "the scene has no lights, so every surface renders black and only the background shows (the background \
             lights nothing) (help: add a [[lights]] entry, an environment light, or a material with `emission`)"
                .to_owned(),
        );
    }
    if settings.integrator == Integrator::Direct {
        for (m, material) in scene.materials.iter().enumerate() {
            if !material.bsdf.is_delta() {
                continue;
            }
            let objects = scene.objects.iter().filter(|o| o.material as usize == m).count();
            if objects == 0 {
                continue;
            }
            let kind = if material.bsdf.transmits() { "smooth glass" } else { "a perfect mirror" };
            out.push(format!(
                "material `{}` ({kind}, on {objects} object{}) renders black with the direct integrator: it follows no \
                 reflection or refraction, and a delta surface reflects none of the light sampled toward the lights \
                 (help: set `integrator = \"path\"` in [render])",
                material.name,
                if objects == 1 { "" } else { "s" }
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use crate::scene::{Overrides, SceneFormat, load_str};

    fn warnings_of(text: &str) -> Vec<String> {
        load_str("test.toml", text, SceneFormat::Toml, &Overrides::default()).expect("the scene builds").0.warnings
    }

    const CAMERA: &str = "[camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, 1]\n";
    const LIGHT: &str = "[[lights]]\ntype = \"point\"\nposition = [0, 0, -2]\nintensity = 60\n";

    fn sphere(material: &str) -> String {
        format!(
            "[[objects]]\nshape = {{ type = \"sphere\", center = [0, 0, 3], radius = 1 }}\nmaterial = \"{material}\"\n"
        )
    }

    #[test]
    fn glass_and_mirrors_under_the_direct_integrator_are_named_with_the_fix() {
        let scene = format!(
            "{CAMERA}{LIGHT}[materials.glass]\ntype = \"glass\"\n[materials.chrome]\ntype = \"mirror\"\n\
             [materials.grey]\ntype = \"lambert\"\n{}{}{}{}",
            sphere("glass"),
            sphere("chrome"),
            sphere("chrome"),
            sphere("grey")
        );
        let w = warnings_of(&scene);
        // Materials in name order: chrome, then glass.
        assert_eq!(
            w,
            [
                "material `chrome` (a perfect mirror, on 2 objects) renders black with the direct integrator: it \
                 follows no reflection or refraction, and a delta surface reflects none of the light sampled toward \
                 the lights (help: set `integrator = \"path\"` in [render])",
                "material `glass` (smooth glass, on 1 object) renders black with the direct integrator: it follows no \
                 reflection or refraction, and a delta surface reflects none of the light sampled toward the lights \
                 (help: set `integrator = \"path\"` in [render])",
            ]
        );
        // The path tracer follows them: no warning; nor for a delta material that no object uses.
        let path = format!("[render]\nintegrator = \"path\"\n{scene}");
        assert!(warnings_of(&path).is_empty());
        let unused = format!(
            "{CAMERA}{LIGHT}[materials.glass]\ntype = \"glass\"\n[materials.grey]\ntype = \"lambert\"\n{}",
            sphere("grey")
        );
        assert!(warnings_of(&unused).is_empty());
    }

    #[test]
    fn a_scene_without_lights_is_told_so() {
        let scene = format!("{CAMERA}[materials.grey]\ntype = \"lambert\"\n{}", sphere("grey"));
        assert_eq!(
            warnings_of(&scene),
            ["the scene has no lights, so every surface renders black and only the background shows (the background \
              lights nothing) (help: add a [[lights]] entry, an environment light, or a material with `emission`)"]
        );
        // An emitting material is a light.
        let lit = format!(
            "{CAMERA}[materials.lamp]\ntype = \"lambert\"\nemission = [1, 1, 1]\n[[objects]]\n\
             shape = {{ type = \"disk\", center = [0, 0, 3], normal = [0, 0, -1], radius = 1 }}\nmaterial = \"lamp\"\n"
        );
        assert!(warnings_of(&lit).is_empty(), "{:?}", warnings_of(&lit));
    }
}
