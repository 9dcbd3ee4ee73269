//! `reflet brdf sphere`: each material on a unit sphere under a directional light, rendered by the
//! library's own renderer — a tiny [`Scene`] per material (the sphere, one directional light, a camera
//! 1000 radii away with a narrow field of view, which is orthographic to within 0.06°) through
//! [`reflet::render::render`] and the direct-lighting integrator, so each pixel is f · E · cos θi.
//!
//! The view frame: x to the right, y up, z toward the viewer. The light comes from the direction
//! (sin θ cos φ, sin θ sin φ, cos θ): θ from the view axis, φ = 0 from the right, φ = 90° from above.

use super::{Csv, DataArgs, LabMaterial, MaterialArgs, angle_in, check_image_path, direction, rgb_fields, rgb_json};
use crate::brdf::chart::{self, text};
use crate::{Failure, say};
use clap::Args;
use glam::Vec3;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use reflet::color::Rgb;
use reflet::film::{Display, Film};
use serde_json::json;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use reflet::lab::{self, SPHERE_HALF_VIEW as HALF_VIEW};

/// Height of the label strip under the spheres, in pixels (PNG only), and of each further line of the
/// caption when it wraps.
const STRIP: u32 = 44;
const CAPTION_LINE: u32 = 15;

/// Arguments of `reflet brdf sphere`.
#[derive(Args)]
pub struct SphereArgs {
    #[command(flatten)]
    materials: MaterialArgs,
    /// Angle of the light from the view axis, degrees in [0, 180] (beyond 90° it lights from behind).
    #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
    light_theta: f32,
    /// Azimuth of the light about the view axis, degrees: 0 from the right, 90 from above.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    light_phi: f32,
    /// Irradiance E on a surface facing the light, W/m² (π: a white Lambert sphere peaks at radiance 1).
    #[arg(long, default_value_t = std::f32::consts::PI)]
    irradiance: f32,
    /// Side of each sphere's image in pixels.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(16..=4096))]
    size: u32,
    /// Samples per pixel (the antialiasing of the silhouette and terminator).
    #[arg(long, default_value_t = 16, value_parser = clap::value_parser!(u32).range(1..=4096))]
    spp: u32,
    /// How a PNG encodes radiance: the sRGB curve, or linear clamped to [0, 1].
    #[arg(long, value_enum, default_value_t = DisplayArg::Srgb)]
    display: DisplayArg,
    /// Output image: .png (8-bit, with labels) or .exr (linear float radiance). Default sphere.png,
    /// unless the numbers go to stdout or a file.
    #[arg(short, long)]
    output: Option<PathBuf>,
    #[command(flatten)]
    data: DataArgs,
}

/// `--display`.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum DisplayArg {
    /// The sRGB transfer curve.
    Srgb,
    /// Linear, clamped to [0, 1].
    Linear,
}

/// One pixel of the row through the sphere's centre.
struct ProfilePoint {
    x: f32,
    y: f32,
    normal: Vec3,
    radiance: Rgb,
}

pub fn run(args: SphereArgs) -> Result<(), Failure> {
    let theta = angle_in("--light-theta", args.light_theta, 0.0, 180.0)?;
    let phi = angle_in("--light-phi", args.light_phi, -360.0, 360.0)?;
    if !(args.irradiance.is_finite() && args.irradiance >= 0.0) {
        return Err(Failure::Input(format!("--irradiance {}: give an irradiance ≥ 0 in W/m²", args.irradiance)));
    }
    let output = super::image_output(&args.output, &args.data, "sphere.png");
    if let Some(o) = &output {
        check_image_path(o, &["png", "exr"])?;
    }
    args.data.check()?;
    let materials = args.materials.load()?;
    let to_light = direction(theta, phi);
    let size = args.size;
    let films: Vec<Film> =
        materials.iter().map(|m| render_one(m, to_light, args.irradiance, size, args.spp)).collect::<Result<_, _>>()?;
    let profiles: Vec<Vec<ProfilePoint>> = films.iter().map(|f| profile(f, size)).collect();
    // A delta surface under a lone directional light: nothing to see but the background it shows.
    let notes: Vec<String> = materials
        .iter()
        .filter(|m| m.bsdf.is_delta())
        .map(|m| {
            format!(
                "{} is black here: a {} reflects the directional light toward the viewer at a single point, smaller than a pixel, and the sphere has nothing else to show (`reflet brdf plot` gives its reflectance; a scene with `integrator = \"path\"` and surroundings shows it)",
                m.legend,
                if m.bsdf.transmits() { "smooth glass" } else { "perfect mirror" }
            )
        })
        .collect();

    args.data.write(
        || {
            json!({
                "light": {
                    "theta_deg": theta,
                    "phi_deg": phi,
                    "to_light": rgb_json(to_light),
                    "irradiance": args.irradiance,
                },
                "view": "orthographic along -z; x to the right, y up, z toward the viewer; unit sphere at the origin",
                "size": size,
                "spp": args.spp,
                "profile": "the pixel row through the centre, pixels wholly on the sphere; radiance in W/(m² sr), the pixel's mean",
                "notes": notes,
                "materials": materials.iter().zip(&profiles).map(|(m, p)| json!({
                    "label": m.label,
                    "model": m.bsdf.name(),
                    "profile": p.iter().map(|q| json!({
                        "x": q.x,
                        "y": q.y,
                        "normal": rgb_json(q.normal),
                        "cos_theta_i": q.normal.dot(to_light),
                        "cos_theta_o": q.normal.z,
                        "radiance": rgb_json(q.radiance),
                    })).collect::<Vec<_>>(),
                })).collect::<Vec<_>>(),
            })
        },
        || {
            let mut csv =
                Csv::new(&["label", "x", "y", "nx", "ny", "nz", "cos_theta_i", "cos_theta_o", "radiance_r", "radiance_g", "radiance_b"]);
            for (m, p) in materials.iter().zip(&profiles) {
                for q in p {
                    let mut row = vec![m.label.clone(), q.x.to_string(), q.y.to_string()];
                    row.extend(rgb_fields(q.normal));
                    row.extend([q.normal.dot(to_light).to_string(), q.normal.z.to_string()]);
                    row.extend(rgb_fields(q.radiance));
                    csv.row(row);
                }
            }
            csv
        },
    )?;

    if let Some(o) = &output {
        let display = match args.display {
            DisplayArg::Srgb => Display::Srgb,
            DisplayArg::Linear => Display::Linear,
        };
        let composite = side_by_side(&films, size);
        if o.extension().is_some_and(|e| e.eq_ignore_ascii_case("exr")) {
            super::refuse_inputs(o)?;
            composite.write(o, display).map_err(|e| Failure::Runtime(e.to_string()))?;
        } else {
            let caption = format!("light θ = {theta}°, φ = {phi}°, E = {:.3} W/m²", args.irradiance);
            let png = labelled_png(&composite, display, &materials, size, &caption)?;
            super::write_atomically(o, &png)?;
        }
        if !args.data.to_stdout() {
            for n in &notes {
                say(&format!("note: {n}"));
            }
            say(&format!(
                "{}: {} lit from θ = {theta}°, φ = {phi}° ({}×{} per sphere, {} spp)",
                o.display(),
                super::lobe::names(&materials),
                size,
                size,
                args.spp
            ));
        }
    }
    Ok(())
}

/// The labelled PNG of `materials` side by side under the light `to_light` (for `reflet brdf fit`'s
/// overlay).
pub fn spheres_png(materials: &[LabMaterial], to_light: Vec3, size: u32, spp: u32) -> Result<Vec<u8>, Failure> {
    let irradiance = std::f32::consts::PI;
    let films: Vec<Film> =
        materials.iter().map(|m| render_one(m, to_light, irradiance, size, spp)).collect::<Result<_, _>>()?;
    let caption = format!("light {:.0}° from the view axis, E = π W/m²", to_light.z.acos().to_degrees());
    labelled_png(&side_by_side(&films, size), Display::Srgb, materials, size, &caption)
}

fn render_one(m: &LabMaterial, to_light: Vec3, irradiance: f32, size: u32, spp: u32) -> Result<Film, Failure> {
    let (scene, settings) = lab::sphere_scene(m.bsdf.clone(), &m.label, to_light, irradiance, size, spp)?;
    let mut film = Film::new(size, size);
    reflet::render::render(&scene, &settings, &mut film, &|_| {}, &AtomicBool::new(false));
    Ok(film)
}

/// The row through the centre, pixels whose whole footprint lies on the sphere.
fn profile(film: &Film, size: u32) -> Vec<ProfilePoint> {
    let py = size / 2;
    let half_diagonal = std::f32::consts::SQRT_2 * HALF_VIEW / size as f32;
    (0..size)
        .filter_map(|px| {
            let (x, y) = lab::sphere_pixel_centre(px, py, size);
            let r = (x * x + y * y).sqrt();
            (r + half_diagonal < 1.0).then(|| ProfilePoint {
                x,
                y,
                normal: Vec3::new(x, y, (1.0 - r * r).max(0.0).sqrt()),
                radiance: film.pixel(px, py),
            })
        })
        .collect()
}

/// The spheres in a row, as one film of linear radiance.
fn side_by_side(films: &[Film], size: u32) -> Film {
    let width = size * films.len() as u32;
    let mut sums = vec![[0.0f64; 3]; (width * size) as usize];
    for (i, f) in films.iter().enumerate() {
        for y in 0..size {
            for x in 0..size {
                let c = f.pixel(x, y);
                sums[(y * width + i as u32 * size + x) as usize] = [f64::from(c.x), f64::from(c.y), f64::from(c.z)];
            }
        }
    }
    let mut out = Film::new(width, size);
    out.add_pass(&sums, 1);
    out
}

/// `s` in lines of about `max` characters, broken after ", " (a part longer than a line stays whole).
fn wrap(s: &str, max: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for part in s.split_inclusive(", ") {
        match lines.last_mut() {
            Some(last) if last.chars().count() + part.trim_end().chars().count() <= max => last.push_str(part),
            _ => lines.push(part.to_owned()),
        }
    }
    lines.iter().map(|l| l.trim_end().trim_end_matches(',').to_owned()).collect()
}

/// Shortens `s` to about `max` characters with an ellipsis.
fn fit(s: &str, max: usize) -> String {
    if s.chars().count() <= max {
        s.to_owned()
    } else {
        s.chars().take(max.saturating_sub(1)).collect::<String>() + "…"
    }
}

/// The developed image with a white strip below: each sphere's label, and the light.
fn labelled_png(
    film: &Film,
    display: Display,
    materials: &[LabMaterial],
    size: u32,
    caption: &str,
) -> Result<Vec<u8>, Failure> {
    chart::register_font()?;
    let font = (size as f64 / 17.0).clamp(10.0, 16.0);
    let chars = (size as f64 / (0.56 * font)) as usize;
    // The caption on as many lines as the width needs, broken after its commas (never cut).
    let lines = wrap(caption, film.width() as usize * 10 / (6 * font as usize).max(1));
    let (width, height) = (film.width(), film.height() + STRIP + CAPTION_LINE * (lines.len() as u32 - 1));
    let mut pixels = film.to_rgb8(display);
    pixels.resize((width * height * 3) as usize, 255);
    {
        let root = BitMapBackend::with_buffer(&mut pixels, (width, height)).into_drawing_area();
        let failed = |e: String| Failure::Runtime(format!("cannot draw the labels: {e}"));
        for (i, m) in materials.iter().enumerate() {
            let x = (i as u32 * size + size / 2) as i32;
            root.draw(&Text::new(
                fit(&m.legend, chars),
                (x, size as i32 + 5),
                text(font).pos(Pos::new(HPos::Center, VPos::Top)),
            ))
            .map_err(chart::err)
            .map_err(failed)?;
        }
        for (k, line) in lines.iter().rev().enumerate() {
            root.draw(&Text::new(
                line.clone(),
                (width as i32 / 2, height as i32 - 4 - (k as u32 * CAPTION_LINE) as i32),
                text(font * 0.85).color(&RGBColor(90, 90, 90)).pos(Pos::new(HPos::Center, VPos::Bottom)),
            ))
            .map_err(chart::err)
            .map_err(failed)?;
        }
        root.present().map_err(chart::err).map_err(failed)?;
    }
    chart::encode_png(width, height, pixels)
}

#[cfg(test)]
mod tests {
    #[test]
    fn captions_wrap_after_commas_and_are_never_cut() {
        let c = "light θ = 30°, φ = 0°, E = 3.142 W/m²";
        assert_eq!(super::wrap(c, 80), [c]);
        assert_eq!(super::wrap(c, 24), ["light θ = 30°, φ = 0°", "E = 3.142 W/m²"]);
        assert_eq!(super::wrap(c, 5).concat(), "light θ = 30°φ = 0°E = 3.142 W/m²");
    }
}
