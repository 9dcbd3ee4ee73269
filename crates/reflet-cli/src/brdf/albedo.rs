//! `reflet brdf albedo`: the directional albedo ρ(θo) = ∫ f(wo, wi) cos θi dωi against θo, estimated by
//! [`Bsdf::albedo`] (importance-sampled Monte Carlo with its standard error), for each material and for
//! its furnace twin — the same model with white parameters — whose albedo is 1 for an energy-preserving
//! model and at most 1 for an energy-conserving one.

use super::chart::{self, Figure, err, text};
use super::{Channel, Csv, DataArgs, LabMaterial, MaterialArgs, check_image_path, rgb_fields, rgb_json};
use crate::{Failure, say};
use clap::Args;
use plotters::coord::Shift;
use plotters::prelude::*;
use rayon::prelude::*;
use reflet::bsdf::validate::{EnergyClaim, Verdict, albedo_sigmas, energy_claim, estimate_albedo, judge_energy};
use reflet::bsdf::{AlbedoEstimate, Bsdf};
use reflet::lab::{self, energy_name};
use serde_json::json;
use std::path::PathBuf;

/// Arguments of `reflet brdf albedo`.
#[derive(Args)]
pub struct AlbedoArgs {
    #[command(flatten)]
    materials: MaterialArgs,
    /// Monte Carlo samples per angle and material.
    #[arg(long, default_value_t = 100_000, value_parser = clap::value_parser!(u32).range(2..=100_000_000))]
    samples: u32,
    /// Spacing of the θo grid in degrees: 0, step, 2·step, … below 90°, then 89.5° (90° itself sees nothing).
    #[arg(long, default_value_t = 5.0)]
    step: f32,
    /// Seed of the random numbers (the same seed gives the same numbers).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The colour channel plotted (the numbers always have all three).
    #[arg(long, value_enum, default_value_t = Channel::Luminance)]
    channel: Channel,
    /// Output image, .png or .svg (default albedo.png, unless the numbers go to stdout or a file).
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

struct Series {
    label: String,
    legend: String,
    model: &'static str,
    claim: EnergyClaim,
    albedo: Vec<AlbedoEstimate>,
    furnace: Vec<AlbedoEstimate>,
    /// The radiance throughput, for a model that transmits (`albedo` is then the energy).
    throughput: Option<Vec<AlbedoEstimate>>,
}

struct AlbedoPlot {
    theta_o: Vec<f32>,
    series: Vec<Series>,
    channel: Channel,
    samples: u32,
}

pub fn run(args: AlbedoArgs) -> Result<(), Failure> {
    if !(args.step.is_finite() && args.step >= 0.1 && args.step <= 45.0) {
        return Err(Failure::Input(format!("--step {}: give a spacing in [0.1, 45] degrees", args.step)));
    }
    let size = chart::check_size(args.width, args.height, (400, 300))?;
    let output = super::image_output(&args.output, &args.data, "albedo.png");
    if let Some(o) = &output {
        check_image_path(o, &["png", "svg"])?;
    }
    args.data.check()?;
    let materials = args.materials.load()?;
    let theta_o = lab::albedo_grid(args.step);
    let series = measure(&materials, &theta_o, args.samples, args.seed);
    let plot = AlbedoPlot { theta_o, series, channel: args.channel, samples: args.samples };
    let k = albedo_sigmas(plot.series.len() * plot.theta_o.len(), 0.01);
    args.data.write(|| to_json(&plot, args.seed, k), || to_csv(&plot))?;
    if !args.data.to_stdout() {
        for s in &plot.series {
            say(&summary(s, &plot.theta_o, args.channel, k));
        }
    }
    if let Some(o) = &output {
        chart::write_figure(&plot, o, size)?;
        if !args.data.to_stdout() {
            say(&format!("{}: the directional albedo of {}", o.display(), super::lobe::names(&materials)));
        }
    }
    Ok(())
}

fn measure(materials: &[LabMaterial], theta_o: &[f32], samples: u32, seed: u64) -> Vec<Series> {
    // Energy (transmitted radiance × η²): what the claims are about, and what a plot of glass should
    // show (its radiance throughput, F + (1 − F)/η², is kept in the numbers).
    let estimate = |b: &Bsdf| -> Vec<(AlbedoEstimate, AlbedoEstimate)> {
        theta_o
            .par_iter()
            .map(|&t| estimate_albedo(b, lab::direction(t, 0.0), samples, seed))
            .map(|a| (a.energy, a.throughput))
            .collect()
    };
    materials
        .iter()
        .map(|m| {
            let given = estimate(&m.bsdf);
            Series {
                label: m.label.clone(),
                legend: m.legend.clone(),
                model: m.bsdf.name(),
                claim: energy_claim(&m.bsdf),
                albedo: given.iter().map(|a| a.0).collect(),
                furnace: estimate(&m.white).into_iter().map(|a| a.0).collect(),
                throughput: m.bsdf.transmits().then(|| given.iter().map(|a| a.1).collect()),
            }
        })
        .collect()
}

/// The furnace's verdict against the model's claim ([`judge_energy`], as `reflet brdf check` judges):
/// the worst over θo, and where.
fn furnace_verdict(s: &Series, theta_o: &[f32], k: f64) -> (Verdict, String) {
    let rank = |v: Verdict| match v {
        Verdict::Fail => 2,
        Verdict::Reported => 1,
        Verdict::Pass => 0,
    };
    let judged = theta_o.iter().zip(&s.furnace).map(|(&t, a)| (t, judge_energy(s.claim, true, a, k)));
    let (t, (verdict, _, _)) = judged
        .max_by(|a, b| rank(a.1.0).cmp(&rank(b.1.0)).then(b.0.total_cmp(&a.0)))
        .expect("the θo grid is not empty");
    let text = match verdict {
        Verdict::Pass => "pass".to_owned(),
        Verdict::Fail => format!("FAIL at θo = {t}°"),
        Verdict::Reported => "reported".to_owned(),
    };
    (verdict, text)
}

fn summary(s: &Series, theta_o: &[f32], channel: Channel, k: f64) -> String {
    let range = |v: &[AlbedoEstimate]| {
        let vals: Vec<f32> = v.iter().map(|a| channel.of(a.mean)).collect();
        let (lo, hi) = vals.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
        let se = v.iter().map(|a| channel.of(a.std_error)).fold(0.0f32, f32::max);
        format!("{lo:.4} … {hi:.4} (standard error ≤ {se:.4})")
    };
    let transmits = if s.throughput.is_some() { " (energy: transmitted radiance × η²)" } else { "" };
    format!(
        "{}: albedo ({}){transmits} {} over θo = 0 … {}°; furnace {}; {}: {}",
        s.label,
        channel.name(),
        range(&s.albedo),
        theta_o.last().copied().unwrap_or(0.0),
        range(&s.furnace),
        s.claim.describe(),
        furnace_verdict(s, theta_o, k).1
    )
}

fn to_json(plot: &AlbedoPlot, seed: u64, k: f64) -> serde_json::Value {
    let est = |a: &AlbedoEstimate| json!({"mean": rgb_json(a.mean), "std_error": rgb_json(a.std_error)});
    json!({
        "samples": plot.samples,
        "seed": seed,
        "theta_o_deg": plot.theta_o,
        "definition": "directional albedo ∫ f(wo, wi) |cos θi| dωi at wo = (sin θo, 0, cos θo), as energy (transmitted radiance × η²), randomised quasi-Monte Carlo mean and standard error per channel; furnace: the same model with white parameters, judged against the model's claim as `reflet brdf check` judges it",
        "materials": plot.series.iter().map(|s| {
            let mut m = json!({
                "label": s.label,
                "model": s.model,
                "energy": energy_name(s.claim.energy),
                "claim": s.claim.describe(),
                "claim_tolerance": s.claim.tolerance,
                "furnace_verdict": furnace_verdict(s, &plot.theta_o, k).1,
                "albedo": s.albedo.iter().map(est).collect::<Vec<_>>(),
                "furnace": s.furnace.iter().map(est).collect::<Vec<_>>(),
            });
            if let Some(t) = &s.throughput {
                m["radiance_throughput"] = t.iter().map(est).collect();
            }
            m
        }).collect::<Vec<_>>(),
    })
}

fn to_csv(plot: &AlbedoPlot) -> Csv {
    let mut csv = Csv::new(&[
        "label",
        "theta_o_deg",
        "albedo_r",
        "albedo_g",
        "albedo_b",
        "std_error_r",
        "std_error_g",
        "std_error_b",
        "furnace_r",
        "furnace_g",
        "furnace_b",
        "furnace_std_error_r",
        "furnace_std_error_g",
        "furnace_std_error_b",
    ]);
    for s in &plot.series {
        for (i, t) in plot.theta_o.iter().enumerate() {
            let mut row = vec![s.label.clone(), t.to_string()];
            row.extend(rgb_fields(s.albedo[i].mean));
            row.extend(rgb_fields(s.albedo[i].std_error));
            row.extend(rgb_fields(s.furnace[i].mean));
            row.extend(rgb_fields(s.furnace[i].std_error));
            csv.row(row);
        }
    }
    csv
}

impl Figure for AlbedoPlot {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let ch = self.channel;
        let top = self
            .series
            .iter()
            .flat_map(|s| s.albedo.iter().chain(&s.furnace))
            .map(|a| ch.of(a.mean) + 3.0 * ch.of(a.std_error))
            .filter(|v| v.is_finite())
            .fold(1.0f32, f32::max);
        // Room above the curves for the legend (two rows per material, about 20 px each), so that it
        // never covers them: the axis goes up by the legend's share of the plot's height.
        let plot_px = (root.dim_in_pixel().1 as f32 - 30.0 - 28.0 - 48.0).max(100.0);
        let legend_px = 20.0 * (2 * self.series.len()) as f32 + 16.0;
        let share = (legend_px / plot_px).min(0.6);
        let top = ((top * 1.04 / (1.0 - share)) * 10.0).ceil() / 10.0;
        let caption = format!(
            "Directional albedo{} — solid: as given, dashed: furnace (white parameters)",
            if ch != Channel::Luminance { format!(" ({} channel)", ch.name()) } else { String::new() }
        );
        let mut chart = ChartBuilder::on(root)
            .caption(caption, text(19.0))
            .margin(14)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(0f32..90f32, 0f32..top)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("θo, viewer's angle from the normal (°)")
            .y_desc(format!("albedo ∫ f cos θi dωi ({}, unitless)", ch.name()))
            .axis_desc_style(text(15.0))
            .label_style(text(13.0))
            .x_labels(10)
            .x_label_formatter(&|t| format!("{t:.0}"))
            .y_label_formatter(&|a| format!("{a:.1}"))
            .max_light_lines(1)
            .light_line_style(RGBColor(240, 240, 240))
            .bold_line_style(RGBColor(210, 210, 210))
            .draw()
            .map_err(err)?;
        chart
            .draw_series(LineSeries::new([(0.0, 1.0), (90.0, 1.0)], ShapeStyle::from(&BLACK).stroke_width(1)))
            .map_err(err)?;
        for (i, s) in self.series.iter().enumerate() {
            let colour = chart::colour(i);
            for (estimates, furnace) in [(&s.albedo, false), (&s.furnace, true)] {
                // A band of ±3 standard errors.
                let upper =
                    self.theta_o.iter().zip(estimates).map(|(&t, a)| (t, ch.of(a.mean) + 3.0 * ch.of(a.std_error)));
                let lower =
                    self.theta_o.iter().zip(estimates).map(|(&t, a)| (t, ch.of(a.mean) - 3.0 * ch.of(a.std_error)));
                let band: Vec<(f32, f32)> = upper.chain(lower.rev()).collect();
                chart.draw_series(std::iter::once(Polygon::new(band, colour.mix(0.25).filled()))).map_err(err)?;
                let points: Vec<(f32, f32)> =
                    self.theta_o.iter().zip(estimates).map(|(&t, a)| (t, ch.of(a.mean))).collect();
                let style = ShapeStyle::from(&colour).stroke_width(2);
                if furnace {
                    chart
                        .draw_series(DashedLineSeries::new(points, 7, 5, style))
                        .map_err(err)?
                        .label(format!("{} — furnace ({})", s.legend, energy_name(s.claim.energy)))
                        .legend(move |(x, y)| {
                            plotters::element::DashedPathElement::new(vec![(x, y), (x + 22, y)], 5, 3, style)
                        });
                } else {
                    chart
                        .draw_series(LineSeries::new(points.clone(), style))
                        .map_err(err)?
                        .label(s.legend.clone())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], style));
                    chart.draw_series(points.iter().map(|&p| Circle::new(p, 2, colour.filled()))).map_err(err)?;
                }
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font(text(14.0))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .draw()
            .map_err(err)?;
        let note = format!("bands: ±3 standard errors, {} samples per point", self.samples);
        root.draw(&Text::new(note, (root.dim_in_pixel().0 as i32 - 330, 40), text(12.0).color(&RGBColor(90, 90, 90))))
            .map_err(err)?;
        Ok(())
    }
}
