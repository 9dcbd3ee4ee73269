//! `reflet brdf plot`: the lobe in the plane of incidence.
//!
//! The light is fixed at θi on the left of the normal, wi = (−sin θi, 0, cos θi) turned by φ about the
//! normal; the viewer sweeps the plane, wo = (sin θo, 0, cos θo) turned by φ, θo from −90° (the light's
//! side) to 90° (the mirror direction is θo = θi). The polar plot's radius is f(wo, wi)·cos θo by
//! default — the power reflected per unit solid angle about wo per unit incident power, whose integral
//! over the hemisphere is the directional albedo for reciprocal models — or f with `--quantity f`.

use super::chart::{self, Figure, err, text};
use super::{Channel, Csv, DataArgs, LabMaterial, MaterialArgs, angle_in, check_image_path, rgb_fields};
use crate::{Failure, say};
use clap::Args;
use glam::Vec3;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde_json::json;
use std::path::PathBuf;

/// Arguments of `reflet brdf plot`.
#[derive(Args)]
pub struct PlotArgs {
    #[command(flatten)]
    materials: MaterialArgs,
    /// Angle of the incident light from the normal, degrees in [0, 90).
    #[arg(long, default_value_t = 45.0, allow_negative_numbers = true)]
    theta_i: f32,
    /// Azimuth of the plane of incidence, degrees (matters for anisotropic models only).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    phi: f32,
    /// What the radius shows: f·cos θo (the reflected power per solid angle) or f alone.
    #[arg(long, value_enum, default_value_t = Quantity::FCos)]
    quantity: Quantity,
    /// The colour channel plotted (the numbers always have all three).
    #[arg(long, value_enum, default_value_t = Channel::Luminance)]
    channel: Channel,
    /// A logarithmic radius (over --decades decades below the largest value).
    #[arg(long)]
    log: bool,
    /// Decades shown by --log.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=12))]
    decades: u32,
    /// Angular resolution: the number of θo steps over [−90°, 90°].
    #[arg(long, default_value_t = 360, value_parser = clap::value_parser!(u32).range(2..=100_000))]
    steps: u32,
    /// Output image, .png or .svg (default lobe.png, unless the numbers go to stdout or a file).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Image width in pixels.
    #[arg(long, default_value_t = 900)]
    width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 560)]
    height: u32,
    #[command(flatten)]
    data: DataArgs,
}

/// The radius of the polar plot.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// f(wo, wi)·cos θo, sr⁻¹.
    FCos,
    /// f(wo, wi), sr⁻¹.
    F,
}

impl Quantity {
    fn symbol(self) -> &'static str {
        match self {
            Quantity::FCos => "f·cos θo",
            Quantity::F => "f",
        }
    }
}

/// One material's lobe: f at each θo.
struct Curve {
    label: String,
    legend: String,
    model: &'static str,
    f: Vec<Vec3>,
}

pub struct Lobe {
    theta_i: f32,
    phi: f32,
    theta_o: Vec<f32>,
    curves: Vec<Curve>,
    quantity: Quantity,
    channel: Channel,
    log: Option<u32>,
    /// What the picture cannot show, said on it and on stdout: delta lobes, flattened lobes.
    notes: Vec<String>,
}

impl Lobe {
    fn value(&self, f: Vec3, theta_o: f32) -> Vec3 {
        quantity_value(self.quantity, f, theta_o)
    }
}

/// The plotted quantity of f at θo.
fn quantity_value(quantity: Quantity, f: Vec3, theta_o: f32) -> Vec3 {
    match quantity {
        Quantity::FCos => f * theta_o.to_radians().cos().max(0.0),
        Quantity::F => f,
    }
}

pub fn run(args: PlotArgs) -> Result<(), Failure> {
    let theta_i = angle_in("--theta-i", args.theta_i, 0.0, 89.99)?;
    let phi = angle_in("--phi", args.phi, -360.0, 360.0)?;
    let size = chart::check_size(args.width, args.height, (400, 300))?;
    let output = super::image_output(&args.output, &args.data, "lobe.png");
    if let Some(o) = &output {
        check_image_path(o, &["png", "svg"])?;
    }
    args.data.check()?;
    let materials = args.materials.load()?;
    let lobe =
        compute(&materials, theta_i, phi, args.steps, args.quantity, args.channel, args.log.then_some(args.decades));
    args.data.write(|| to_json(&lobe), || to_csv(&lobe))?;
    if !args.data.to_stdout() {
        for n in &lobe.notes {
            say(&format!("note: {n}"));
        }
    }
    if let Some(o) = &output {
        chart::write_figure(&lobe, o, size)?;
        if !args.data.to_stdout() {
            say(&format!(
                "{}: the lobe of {} at θi = {theta_i}°, {} ({})",
                o.display(),
                names(&materials),
                lobe.quantity.symbol(),
                if lobe.log.is_some() { "log scale" } else { "linear scale" }
            ));
        }
    }
    Ok(())
}

pub fn names(materials: &[LabMaterial]) -> String {
    materials.iter().map(|m| m.label.as_str()).collect::<Vec<_>>().join(", ")
}

pub fn compute(
    materials: &[LabMaterial],
    theta_i: f32,
    phi: f32,
    steps: u32,
    quantity: Quantity,
    channel: Channel,
    log: Option<u32>,
) -> Lobe {
    let mut theta_o = Vec::new();
    let curves = materials
        .iter()
        .map(|m| {
            let lobe = reflet::lab::plane_lobe(&m.bsdf, theta_i, phi, steps);
            theta_o = lobe.theta_o;
            Curve { label: m.label.clone(), legend: m.legend.clone(), model: m.bsdf.name(), f: lobe.f }
        })
        .collect::<Vec<Curve>>();
    let mut notes = Vec::new();
    for m in materials.iter().filter(|m| m.bsdf.is_delta()) {
        // The delta lobe's weight toward the viewer at the mirror angle (and through glass, the rest).
        let wo = reflet::lab::direction(theta_i, phi);
        let r = m
            .bsdf
            .sample(wo, 0.0, glam::Vec2::ZERO)
            .filter(|s| s.wi.z > 0.0)
            .map_or(0.0, |s| channel.of(s.weight * s.pdf));
        let what = if m.bsdf.transmits() { "reflects and refracts" } else { "reflects" };
        notes.push(format!(
            "{} {what} in one direction only (a delta lobe, which f cannot draw): toward the viewer at θo = {theta_i}°, with reflectance {r:.3} there",
            m.legend
        ));
    }
    if log.is_none() {
        let peak = |c: &Curve| {
            c.f.iter().zip(&theta_o).map(|(&f, &t)| channel.of(quantity_value(quantity, f, t))).fold(0.0f32, f32::max)
        };
        let peaks: Vec<f32> = curves.iter().map(peak).filter(|p| *p > 0.0).collect();
        let (lo, hi) = peaks.iter().fold((f32::INFINITY, 0.0f32), |(a, b), &p| (a.min(p), b.max(p)));
        if peaks.len() > 1 && hi > 10.0 * lo {
            notes.push(format!(
                "the peaks differ {:.0}-fold: on this linear scale the weaker lobes look flat (--log shows them all)",
                hi / lo
            ));
        }
    }
    Lobe { theta_i, phi, theta_o, curves, quantity, channel, log, notes }
}

fn to_json(lobe: &Lobe) -> serde_json::Value {
    let materials: Vec<_> = lobe
        .curves
        .iter()
        .map(|c| {
            json!({
                "label": c.label,
                "model": c.model,
                "f": c.f.iter().map(|&f| super::rgb_json(f)).collect::<Vec<_>>(),
                "f_cos": c.f.iter().zip(&lobe.theta_o).map(|(&f, &t)| super::rgb_json(f * t.to_radians().cos().max(0.0))).collect::<Vec<_>>(),
            })
        })
        .collect();
    json!({
        "theta_i_deg": lobe.theta_i,
        "phi_deg": lobe.phi,
        "convention": "wi = (-sin θi, 0, cos θi) and wo = (sin θo, 0, cos θo), both turned by φ about the normal; f in sr^-1 without the cosine, f_cos = f·cos θo",
        "theta_o_deg": lobe.theta_o,
        "materials": materials,
        "notes": lobe.notes,
    })
}

fn to_csv(lobe: &Lobe) -> Csv {
    let mut csv =
        Csv::new(&["label", "theta_i_deg", "theta_o_deg", "f_r", "f_g", "f_b", "f_cos_r", "f_cos_g", "f_cos_b"]);
    for c in &lobe.curves {
        for (&f, &t) in c.f.iter().zip(&lobe.theta_o) {
            let mut row = vec![c.label.clone(), lobe.theta_i.to_string(), t.to_string()];
            row.extend(rgb_fields(f));
            row.extend(rgb_fields(f * t.to_radians().cos().max(0.0)));
            csv.row(row);
        }
    }
    csv
}

/// 1, 2 or 5 × 10ᵏ: a step that divides `range` into about `n` parts.
fn nice_step(range: f32, n: f32) -> f32 {
    let raw = (range / n).max(f32::MIN_POSITIVE);
    let p = 10f32.powf(raw.log10().floor());
    let m = raw / p;
    p * if m <= 1.0 {
        1.0
    } else if m <= 2.0 {
        2.0
    } else if m <= 5.0 {
        5.0
    } else {
        10.0
    }
}

/// Tick labels: few significant digits, no trailing zeros.
fn tick_label(v: f32) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e4).contains(&a) {
        return format!("{v:.0e}");
    }
    let s = format!("{v:.4}");
    s.trim_end_matches('0').trim_end_matches('.').to_owned()
}

/// The radial scale: value → fraction of the outer radius, and the rings to draw.
struct Scale {
    rings: Vec<(f32, String)>,
    top: f32,
    log: Option<(f32, u32)>,
}

impl Scale {
    fn new(max: f32, log: Option<u32>) -> Scale {
        match log {
            Some(decades) => {
                let top = if max > 0.0 { 10f32.powf(max.log10().ceil()) } else { 1.0 };
                let rings = (0..decades).map(|k| {
                    let v = top / 10f32.powi(k as i32);
                    (v, tick_label(v))
                });
                Scale { rings: rings.collect(), top, log: Some((top / 10f32.powi(decades as i32), decades)) }
            }
            None => {
                let max = if max > 0.0 { max } else { 1.0 };
                let step = nice_step(max, 4.0);
                let n = (max / step - 1e-4).ceil().max(1.0) as u32;
                let rings = (1..=n).map(|k| (k as f32 * step, tick_label(k as f32 * step))).collect();
                Scale { rings, top: n as f32 * step, log: None }
            }
        }
    }

    fn fraction(&self, v: f32) -> f32 {
        match self.log {
            Some((bottom, decades)) if v > bottom => ((v / bottom).log10() / decades as f32).min(1.0),
            Some(_) => 0.0,
            None => (v / self.top).clamp(0.0, 1.0),
        }
    }
}

/// A dashed polyline in pixels.
fn dashed<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    a: (f32, f32),
    b: (f32, f32),
    style: ShapeStyle,
) -> Result<(), String> {
    let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
    let n = (len / 8.0).ceil().max(1.0) as usize;
    for k in (0..n).step_by(2) {
        let t0 = k as f32 / n as f32;
        let t1 = ((k + 1) as f32 / n as f32).min(1.0);
        let p = |t: f32| ((a.0 + (b.0 - a.0) * t) as i32, (a.1 + (b.1 - a.1) * t) as i32);
        root.draw(&PathElement::new(vec![p(t0), p(t1)], style)).map_err(err)?;
    }
    Ok(())
}

impl Figure for Lobe {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (w, h) = root.dim_in_pixel();
        let (w, h) = (w as f32, h as f32);
        let values: Vec<Vec<f32>> = self
            .curves
            .iter()
            .map(|c| c.f.iter().zip(&self.theta_o).map(|(&f, &t)| self.channel.of(self.value(f, t))).collect())
            .collect();
        let max = values.iter().flatten().fold(0.0f32, |a, &b| if b.is_finite() { a.max(b) } else { a });
        let scale = Scale::new(max, self.log);

        // Layout: the half-disc on a baseline, a title above, labels under the baseline.
        let title_h = 36.0;
        let below = 58.0;
        let radius = (w / 2.0 - 50.0).min(h - title_h - below - 30.0).max(20.0);
        let (cx, cy) = (w / 2.0, title_h + 30.0 + radius);
        let at = |frac: f32, theta_deg: f32| {
            let t = theta_deg.to_radians();
            (cx + frac * radius * t.sin(), cy - frac * radius * t.cos())
        };
        let px = |p: (f32, f32)| (p.0.round() as i32, p.1.round() as i32);
        let grid = ShapeStyle::from(&RGBColor(200, 200, 200)).stroke_width(1);

        let title = format!(
            "{} in the plane of incidence, θi = {}°{}{} — {}",
            self.quantity.symbol(),
            self.theta_i,
            if self.phi != 0.0 { format!(", φ = {}°", self.phi) } else { String::new() },
            if self.channel != Channel::Luminance {
                format!(", {} channel", self.channel.name())
            } else {
                String::new()
            },
            if self.log.is_some() { "log scale" } else { "linear scale" }
        );
        root.draw(&Text::new(title, (px((cx, 10.0)).0, 10), text(19.0).pos(Pos::new(HPos::Center, VPos::Top))))
            .map_err(err)?;

        // Rings with their values along the baseline, on both sides.
        for (v, label) in &scale.rings {
            let f = scale.fraction(*v);
            let arc: Vec<(i32, i32)> = (0..=180).map(|k| px(at(f, -90.0 + k as f32))).collect();
            root.draw(&PathElement::new(arc, grid)).map_err(err)?;
            for side in [-1.0, 1.0] {
                let (x, _) = at(f, 90.0 * side);
                root.draw(&Text::new(
                    label.clone(),
                    px((x, cy + 6.0)),
                    text(13.0).pos(Pos::new(HPos::Center, VPos::Top)),
                ))
                .map_err(err)?;
            }
        }
        if let Some((bottom, _)) = scale.log {
            root.draw(&Text::new(
                format!("≤{}", tick_label(bottom)),
                px((cx, cy + 6.0)),
                text(13.0).pos(Pos::new(HPos::Center, VPos::Top)),
            ))
            .map_err(err)?;
        }
        // Spokes every 15°, labelled every 30°.
        for k in 0..=12 {
            let t = -90.0 + 15.0 * k as f32;
            root.draw(&PathElement::new(vec![px((cx, cy)), px(at(1.0, t))], grid)).map_err(err)?;
            if k % 2 == 0 {
                let (x, y) = at(1.0 + 18.0 / radius, t);
                let label = format!("{}°", t.abs() as i32);
                let hpos = if t < -1.0 {
                    HPos::Right
                } else if t > 1.0 {
                    HPos::Left
                } else {
                    HPos::Center
                };
                let vpos = if t.abs() > 80.0 { VPos::Center } else { VPos::Bottom };
                root.draw(&Text::new(label, px((x, y + 6.0)), text(13.0).pos(Pos::new(hpos, vpos)))).map_err(err)?;
            }
        }
        root.draw(&PathElement::new(vec![px(at(1.0, -90.0)), px(at(1.0, 90.0))], ShapeStyle::from(&BLACK)))
            .map_err(err)?;
        // Axis titles.
        let radial =
            format!("{} (sr⁻¹){}", self.quantity.symbol(), if self.log.is_some() { ", log scale" } else { "" });
        root.draw(&Text::new(
            radial,
            px((cx + radius / 2.0, cy + 26.0)),
            text(15.0).pos(Pos::new(HPos::Center, VPos::Top)),
        ))
        .map_err(err)?;
        root.draw(&Text::new(
            "θo: viewer's angle from the normal (°); light on the left",
            px((cx - radius / 2.0, cy + 26.0)),
            text(15.0).pos(Pos::new(HPos::Center, VPos::Top)),
        ))
        .map_err(err)?;

        // The incident direction and the mirror direction.
        let light = ShapeStyle::from(&RGBColor(90, 90, 90)).stroke_width(2);
        dashed(root, (cx, cy), at(1.0, -self.theta_i), light)?;
        let (lx, ly) = at(0.62, -self.theta_i);
        root.draw(&Text::new(
            format!("light, θi = {}°", self.theta_i),
            px((lx + 8.0, ly - 4.0)),
            text(14.0).color(&RGBColor(90, 90, 90)).pos(Pos::new(HPos::Left, VPos::Bottom)),
        ))
        .map_err(err)?;
        dashed(root, (cx, cy), at(1.0, self.theta_i), ShapeStyle::from(&RGBColor(170, 170, 170)).stroke_width(1))?;

        // The lobes.
        for (i, vals) in values.iter().enumerate() {
            let style = ShapeStyle::from(&chart::colour(i)).stroke_width(2);
            let points: Vec<(i32, i32)> = vals
                .iter()
                .zip(&self.theta_o)
                .map(|(&v, &t)| px(at(scale.fraction(if v.is_finite() { v } else { 0.0 }), t)))
                .collect();
            root.draw(&PathElement::new(points, style)).map_err(err)?;
        }

        // The legend, top left.
        let (lx, mut ly) = (16.0, title_h + 8.0);
        for (i, c) in self.curves.iter().enumerate() {
            let style = ShapeStyle::from(&chart::colour(i)).stroke_width(3);
            root.draw(&PathElement::new(vec![px((lx, ly + 8.0)), px((lx + 26.0, ly + 8.0))], style)).map_err(err)?;
            let label = c.legend.clone();
            root.draw(&Text::new(label, px((lx + 34.0, ly + 8.0)), text(14.0).pos(Pos::new(HPos::Left, VPos::Center))))
                .map_err(err)?;
            ly += 20.0;
        }
        // What the picture cannot show, under the legend.
        for n in &self.notes {
            root.draw(&Text::new(
                format!("note: {n}"),
                px((lx, ly + 8.0)),
                text(12.0).color(&RGBColor(150, 40, 40)).pos(Pos::new(HPos::Left, VPos::Center)),
            ))
            .map_err(err)?;
            ly += 16.0;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scales() {
        let s = Scale::new(0.159, None);
        assert!((s.top - 0.2).abs() < 1e-6);
        assert_eq!(s.rings.iter().map(|r| r.1.as_str()).collect::<Vec<_>>(), ["0.05", "0.1", "0.15", "0.2"]);
        let l = Scale::new(3.0, Some(3));
        assert_eq!(l.top, 10.0);
        assert!((l.fraction(10.0) - 1.0).abs() < 1e-6 && (l.fraction(1.0) - 2.0 / 3.0).abs() < 1e-6);
        assert_eq!(l.fraction(0.001), 0.0);
        assert_eq!(tick_label(0.1 + 0.2), "0.3");
    }
}
