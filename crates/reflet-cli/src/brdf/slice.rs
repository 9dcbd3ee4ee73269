//! `reflet brdf slice`: the θh × θd image of a BRDF at one φd — the view of Disney's BRDF Explorer and of
//! the MERL data's own parameterisation (Rusinkiewicz 1998).
//!
//! Each pixel is f at the half/difference angles (θh, θd, φd), the half vector at azimuth 0 (isotropic
//! models do not depend on it): θh across (the highlight's width, left), θd up (the Fresnel rise,
//! top), on a logarithmic colour scale over `--decades` decades below the largest value shown. A
//! configuration with a direction below the surface is grey.

use super::chart::{self, Figure, err, text};
use super::{Channel, Csv, DataArgs, LabMaterial, MaterialArgs, angle_in, check_image_path, rgb_fields};
use crate::{Failure, say};
use clap::Args;
use glam::Vec3;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use reflet::bsdf::Bsdf;
use reflet::bsdf::measured::HalfDiff;
use serde_json::json;
use std::path::PathBuf;

/// Arguments of `reflet brdf slice`.
#[derive(Args)]
pub struct SliceArgs {
    #[command(flatten)]
    materials: MaterialArgs,
    /// The difference angle's azimuth φd, degrees (90: BRDF Explorer's default).
    #[arg(long, default_value_t = 90.0, allow_negative_numbers = true)]
    phi_d: f32,
    /// Cells along θh and θd.
    #[arg(long, default_value_t = 90, value_parser = clap::value_parser!(u32).range(8..=512))]
    resolution: u32,
    /// The θh axis: linear in degrees, or MERL's √ axis (finer near the highlight).
    #[arg(long, value_enum, default_value_t = Axis::Linear)]
    theta_h_axis: Axis,
    /// Decades of the colour scale.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=12))]
    decades: u32,
    /// The colour channel shown (the numbers always have all three).
    #[arg(long, value_enum, default_value_t = Channel::Luminance)]
    channel: Channel,
    /// Output image, .png (default slice.png, unless the numbers go to stdout or a file).
    #[arg(short, long)]
    output: Option<PathBuf>,
    #[command(flatten)]
    data: DataArgs,
}

/// How θh is laid out across a slice.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Axis {
    /// Degrees, evenly.
    #[default]
    Linear,
    /// √(θh / 90°), as MERL tables it.
    Sqrt,
}

impl Axis {
    /// θh (radians) at the fraction `x` ∈ [0, 1] of the axis.
    fn theta_h(self, x: f32) -> f32 {
        let x = match self {
            Axis::Linear => x,
            Axis::Sqrt => x * x,
        };
        x * std::f32::consts::FRAC_PI_2
    }
}

/// One material's slice: f per cell (row-major from θd = 0 up, θh from 0 across), `None` below the surface.
pub struct Slice {
    pub label: String,
    pub model: &'static str,
    pub f: Vec<Option<Vec3>>,
}

/// Slices of several materials at one φd.
pub struct Slices {
    pub phi_d: f32,
    pub n: usize,
    pub axis: Axis,
    pub decades: u32,
    pub channel: Channel,
    pub slices: Vec<Slice>,
}

/// The cell centres' (θh, θd) in radians.
fn angles(n: usize, axis: Axis) -> Vec<(f32, f32)> {
    let c = |k: usize| (k as f32 + 0.5) / n as f32;
    (0..n).flat_map(|j| (0..n).map(move |i| (axis.theta_h(c(i)), c(j) * std::f32::consts::FRAC_PI_2))).collect()
}

/// f of `bsdf` at every cell of an `n × n` slice at `phi_d` (radians).
pub fn slice_of(bsdf: &Bsdf, n: usize, axis: Axis, phi_d: f32) -> Vec<Option<Vec3>> {
    angles(n, axis)
        .into_iter()
        .map(|(theta_h, theta_d)| {
            let (wo, wi) = HalfDiff { theta_h, theta_d, phi_d }.directions(0.0);
            (wo.z > 0.0 && wi.z > 0.0).then(|| bsdf.eval(wo.normalize(), wi.normalize()))
        })
        .collect()
}

/// The slices of `materials`.
pub fn compute(
    materials: &[LabMaterial],
    n: usize,
    axis: Axis,
    phi_d_deg: f32,
    decades: u32,
    channel: Channel,
) -> Slices {
    let slices = materials
        .iter()
        .map(|m| Slice {
            label: m.legend.clone(),
            model: m.bsdf.name(),
            f: slice_of(&m.bsdf, n, axis, phi_d_deg.to_radians()),
        })
        .collect();
    Slices { phi_d: phi_d_deg, n, axis, decades, channel, slices }
}

pub fn run(args: SliceArgs) -> Result<(), Failure> {
    let phi_d = angle_in("--phi-d", args.phi_d, -360.0, 360.0)?;
    let output = super::image_output(&args.output, &args.data, "slice.png");
    if let Some(o) = &output {
        check_image_path(o, &["png"])?;
    }
    args.data.check()?;
    let materials = args.materials.load()?;
    let n = args.resolution as usize;
    let slices = compute(&materials, n, args.theta_h_axis, phi_d, args.decades, args.channel);
    args.data.write(|| to_json(&slices), || to_csv(&slices))?;
    if let Some(o) = &output {
        let (w, h) = slices.size();
        chart::write_figure(&slices, o, (w, h))?;
        if !args.data.to_stdout() {
            say(&format!("{}: θh × θd slices of {} at φd = {phi_d}°", o.display(), super::lobe::names(&materials)));
        }
    }
    Ok(())
}

fn to_json(s: &Slices) -> serde_json::Value {
    let a = angles(s.n, s.axis);
    json!({
        "phi_d_deg": s.phi_d,
        "convention": "half/difference angles (Rusinkiewicz 1998), the half vector at azimuth 0; cells row by row from θd = 0, θh from 0; f in sr^-1, null where a direction is below the surface",
        "theta_h_deg": a.iter().take(s.n).map(|p| p.0.to_degrees()).collect::<Vec<_>>(),
        "theta_d_deg": a.iter().step_by(s.n).map(|p| p.1.to_degrees()).collect::<Vec<_>>(),
        "materials": s.slices.iter().map(|m| json!({
            "label": m.label,
            "model": m.model,
            "f": m.f.iter().map(|f| f.map(super::rgb_json)).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    })
}

fn to_csv(s: &Slices) -> Csv {
    let mut csv = Csv::new(&["label", "theta_h_deg", "theta_d_deg", "phi_d_deg", "f_r", "f_g", "f_b"]);
    let a = angles(s.n, s.axis);
    for m in &s.slices {
        for (f, (th, td)) in m.f.iter().zip(&a) {
            let mut row =
                vec![m.label.clone(), th.to_degrees().to_string(), td.to_degrees().to_string(), s.phi_d.to_string()];
            match f {
                Some(f) => row.extend(rgb_fields(*f)),
                None => row.extend(["".to_owned(), "".to_owned(), "".to_owned()]),
            }
            csv.row(row);
        }
    }
    csv
}

/// Viridis at a few stops (van der Walt & Smith 2015), linearly blended: t ∈ [0, 1].
fn viridis(t: f32) -> RGBColor {
    const STOPS: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 144, 141),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let x = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f32;
    let k = (x as usize).min(STOPS.len() - 2);
    let f = x - k as f32;
    let mix = |a: u8, b: u8| (a as f32 + (b as f32 - a as f32) * f).round() as u8;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Panel side and margins, pixels.
const PANEL: u32 = 300;
const LEFT: u32 = 56;
const TOP: u32 = 56;
const BOTTOM: u32 = 56;
const GAP: u32 = 24;
const BAR: u32 = 90;

impl Slices {
    /// The figure's size: the panels side by side and the colour bar.
    pub fn size(&self) -> (u32, u32) {
        let k = self.slices.len().max(1) as u32;
        (LEFT + k * PANEL + (k - 1) * GAP + BAR, TOP + PANEL + BOTTOM)
    }

    /// The top of the colour scale — the decade above the 99.5th percentile of the values shown, so that
    /// the few cells where f grows without bound at grazing angles do not wash the picture out — and its
    /// bottom.
    fn range(&self) -> (f32, f32) {
        let mut v: Vec<f32> = self
            .slices
            .iter()
            .flat_map(|s| s.f.iter().flatten())
            .map(|&f| self.channel.of(f))
            .filter(|v| v.is_finite() && *v > 0.0)
            .collect();
        v.sort_by(f32::total_cmp);
        let high = v.get((v.len() as f32 * 0.995) as usize).or(v.last()).copied().unwrap_or(0.0);
        let top = if high > 0.0 { 10f32.powf(high.log10().ceil()) } else { 1.0 };
        (top, top / 10f32.powi(self.decades as i32))
    }
}

impl Figure for Slices {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (top, bottom) = self.range();
        let frac = |v: f32| if v > bottom { ((v / bottom).log10() / self.decades as f32).min(1.0) } else { 0.0 };
        let cell = PANEL as f32 / self.n as f32;
        let title = format!(
            "f (sr⁻¹{}) at φd = {}°, log scale — θh across{}, θd up",
            if self.channel != Channel::Luminance { format!(", {}", self.channel.name()) } else { String::new() },
            self.phi_d,
            if self.axis == Axis::Sqrt { " (√ axis)" } else { "" }
        );
        root.draw(&Text::new(title, (10, 10), text(17.0))).map_err(err)?;
        for (p, s) in self.slices.iter().enumerate() {
            let x0 = (LEFT + p as u32 * (PANEL + GAP)) as f32;
            let y0 = (TOP + PANEL) as f32;
            for (k, f) in s.f.iter().enumerate() {
                let (i, j) = (k % self.n, k / self.n);
                let colour = match f {
                    Some(f) => viridis(frac(self.channel.of(*f))),
                    None => RGBColor(190, 190, 190),
                };
                let a = ((x0 + i as f32 * cell) as i32, (y0 - (j + 1) as f32 * cell) as i32);
                let b = ((x0 + (i + 1) as f32 * cell).ceil() as i32, (y0 - j as f32 * cell).ceil() as i32);
                root.draw(&Rectangle::new([a, b], colour.filled())).map_err(err)?;
            }
            root.draw(&Text::new(chart_label(&s.label, 40), (x0 as i32, (TOP - 20) as i32), text(14.0)))
                .map_err(err)?;
            // Ticks every 30° (positions of the √ axis where it is one).
            for deg in [0.0f32, 30.0, 60.0, 90.0] {
                let along = match self.axis {
                    Axis::Linear => deg / 90.0,
                    Axis::Sqrt => (deg / 90.0).sqrt(),
                };
                let x = x0 + along * PANEL as f32;
                root.draw(&Text::new(
                    format!("{deg}°"),
                    (x as i32, y0 as i32 + 6),
                    text(12.0).pos(Pos::new(HPos::Center, VPos::Top)),
                ))
                .map_err(err)?;
                if p == 0 {
                    let y = y0 - deg / 90.0 * PANEL as f32;
                    root.draw(&Text::new(
                        format!("{deg}°"),
                        (x0 as i32 - 6, y as i32),
                        text(12.0).pos(Pos::new(HPos::Right, VPos::Center)),
                    ))
                    .map_err(err)?;
                }
            }
            root.draw(&Text::new(
                "θh",
                ((x0 + PANEL as f32 / 2.0) as i32, y0 as i32 + 26),
                text(15.0).pos(Pos::new(HPos::Center, VPos::Top)),
            ))
            .map_err(err)?;
        }
        root.draw(&Text::new("θd", (8, (TOP + PANEL / 2) as i32), text(15.0))).map_err(err)?;
        // The colour bar.
        let bx = (LEFT + self.slices.len() as u32 * (PANEL + GAP)) as i32;
        for k in 0..PANEL {
            let t = k as f32 / PANEL as f32;
            let y = (TOP + PANEL - k) as i32;
            root.draw(&Rectangle::new([(bx, y - 1), (bx + 16, y)], viridis(t).filled())).map_err(err)?;
        }
        for d in 0..=self.decades {
            let y = (TOP + PANEL) as f32 - d as f32 / self.decades as f32 * PANEL as f32;
            let v = bottom * 10f32.powi(d as i32);
            root.draw(&Text::new(
                format!("{v:.0e}"),
                (bx + 20, y as i32),
                text(12.0).pos(Pos::new(HPos::Left, VPos::Center)),
            ))
            .map_err(err)?;
        }
        let _ = top;
        Ok(())
    }
}

fn chart_label(s: &str, max: usize) -> String {
    if s.chars().count() <= max { s.to_owned() } else { s.chars().take(max - 1).collect::<String>() + "…" }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lambert_slice_is_flat_and_the_horizon_is_grey() {
        let b = Bsdf::Lambert(reflet::bsdf::Lambert { reflectance: Vec3::splat(0.5) });
        let rho = 0.5 / std::f32::consts::PI;
        // At φd = 90° both directions stay above the surface (wi turns sideways); at φd = 0 the plane
        // of incidence holds them, and θh + θd > 90° puts wi below.
        let side = slice_of(&b, 16, Axis::Linear, 90f32.to_radians());
        assert!(side.iter().all(|f| f.is_some_and(|f| (f.x - rho).abs() < 1e-6)));
        let plane = slice_of(&b, 16, Axis::Linear, 0.0);
        assert!(plane[0].is_some() && plane[16 * 16 - 1].is_none());
        // θh + θd > 90° in 120 cells, = 90° (on the horizon, either way in rounding) in 16.
        let below = plane.iter().filter(|f| f.is_none()).count();
        assert!((120..=136).contains(&below), "{below}");
        assert!((Axis::Sqrt.theta_h(0.5) - std::f32::consts::FRAC_PI_2 / 4.0).abs() < 1e-6);
    }
}
