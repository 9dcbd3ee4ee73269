//! `reflet brdf fit`: a model's parameters fitted to a target — a measured material or another model —
//! by [`reflet::fit::fit`]; the fitted material as a TOML line, the metrics, overlay plots and `--json`.

use super::chart::{self, Figure};
use super::lobe::{self, Quantity};
use super::slice::{self, Axis};
use super::{Channel, LabMaterial, inline_label, lab_material};
use crate::{Failure, interrupt, say};
use clap::Args;
use plotters::coord::Shift;
use plotters::prelude::*;
use reflet::fit::{self, FitOutcome, FitSettings, Loss};
use reflet::scene::load;
use serde_json::json;
use std::path::{Path, PathBuf};

/// Arguments of `reflet brdf fit`.
#[derive(Args)]
pub struct FitArgs {
    /// The target: a material (the body of a TOML inline table, e.g. 'type = "measured", file =
    /// "gold-metallic-paint.binary"' or 'type = "plastic", shininess = 64'), or a MERL .binary file's path.
    #[arg(long, value_name = "MATERIAL")]
    target: String,
    /// The model: a type (conductor, cook-torrance, …) or a material whose settings are kept and whose
    /// values are the start, e.g. 'type = "conductor", roughness_u = 0.3, roughness_v = 0.3'.
    #[arg(long, value_name = "MODEL")]
    model: String,
    /// Keep a parameter at a value, e.g. --fix metalness=1 or --fix 'base_color=[1, 0.8, 0.5]'. Repeat.
    #[arg(long = "fix", value_name = "NAME=VALUE")]
    fix: Vec<String>,
    /// The residual: ln(1 + f cos θi) (log) or f cos θi (linear, Ngan et al.'s).
    #[arg(long, value_enum, default_value_t = LossArg::Log)]
    loss: LossArg,
    /// The direction pairs' stratification: cells along √θh, θd and φd.
    #[arg(long, value_name = "NH,ND,NP", default_value = "48,32,32")]
    grid: String,
    /// Leave out directions farther than this from the normal, degrees.
    #[arg(long, default_value_t = 80.0)]
    max_theta: f32,
    /// The evaluation budget (the Jacobian costs two per free variable).
    #[arg(long, default_value_t = 3000, value_parser = clap::value_parser!(u32).range(1..))]
    max_evaluations: u32,
    /// The seed of the pairs' jitter.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The overlay plots' names: PREFIX-lobes.png, PREFIX-spheres.png, PREFIX-slices.png.
    #[arg(short, long, value_name = "PREFIX", default_value = "fit")]
    output: PathBuf,
    /// Write no plots.
    #[arg(long)]
    no_plots: bool,
    /// Write the result as JSON, to FILE or (without one, or with -) to stdout.
    #[arg(long, value_name = "FILE", num_args = 0..=1, default_missing_value = "-")]
    json: Option<PathBuf>,
}

/// `--loss`.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum LossArg {
    /// ln(1 + f cos θi).
    Log,
    /// f cos θi.
    Linear,
}

pub fn run(args: FitArgs) -> Result<(), Failure> {
    let grid = parse_grid(&args.grid)?;
    let max_theta = super::angle_in("--max-theta", args.max_theta, 10.0, 89.0)?;
    let json_to_stdout = args.json.as_deref() == Some(Path::new("-"));
    let plots = (!args.no_plots).then(|| plot_paths(&args.output));
    for p in plots.iter().flatten() {
        crate::check_folder(p)?;
    }
    if let Some(j) = args.json.as_deref().filter(|p| *p != Path::new("-")) {
        crate::check_folder(j)?;
    }
    let (target_body, target) = target(&args.target)?;
    let (model_body, fixed) = model_body(&args.model, &args.fix)?;
    let (model_desc, _) = load::inline_material("--model", &model_body)?;
    let settings = FitSettings {
        loss: match args.loss {
            LossArg::Log => Loss::Log,
            LossArg::Linear => Loss::Linear,
        },
        grid,
        max_theta_deg: max_theta,
        seed: args.seed,
        max_evaluations: args.max_evaluations as usize,
        ..FitSettings::default()
    };
    interrupt::listen(false);
    let outcome = fit::fit(&target.bsdf, &model_desc, &fixed, &settings, &|_| {}, interrupt::flag())
        .map_err(|e| Failure::Input(format!("--model: {e}")))?;
    let line = fit::toml_line(&outcome.desc);
    if !json_to_stdout {
        report(&target, &outcome, &line, &settings);
    }
    if let Some(j) = &args.json {
        let text = serde_json::to_string_pretty(&to_json(&target_body, &model_body, &outcome, &line, &settings))
            .map_err(|e| Failure::Runtime(format!("JSON: {e}")))?
            + "\n";
        if json_to_stdout {
            say(text.trim_end());
        } else {
            super::write_atomically(j, text.as_bytes())?;
        }
    }
    if let Some([lobes, spheres, slices]) = &plots {
        let fitted = lab_material(format!("fit: {}", outcome.bsdf.name()), outcome.desc.clone(), outcome.bsdf.clone())?;
        let pair = [target.clone(), fitted];
        write_plots(&pair, lobes, spheres, slices)?;
        if !json_to_stdout {
            say(&format!("wrote {}, {}, {}", lobes.display(), spheres.display(), slices.display()));
        }
    }
    if let Some(signal) = interrupt::received() {
        return Err(Failure::Signalled(interrupt::exit_code(signal)));
    }
    if outcome.converged {
        Ok(())
    } else {
        Err(Failure::Runtime(format!("the fit {} (the best parameters found are printed above)", outcome.stopped)))
    }
}

fn parse_grid(s: &str) -> Result<[usize; 3], Failure> {
    let bad = || Failure::Input(format!("--grid {s}: give three cell counts NH,ND,NP, each 2 to 512, e.g. 48,32,32"));
    let v: Vec<usize> = s.split(',').map(|x| x.trim().parse().map_err(|_| bad())).collect::<Result<_, _>>()?;
    match v.as_slice() {
        &[a, b, c] if [a, b, c].iter().all(|x| (2..=512).contains(x)) => Ok([a, b, c]),
        _ => Err(bad()),
    }
}

fn plot_paths(prefix: &Path) -> [PathBuf; 3] {
    let name = prefix.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "fit".into());
    ["lobes", "spheres", "slices"].map(|k| prefix.with_file_name(format!("{name}-{k}.png")))
}

/// The target: a material body, or a `.binary` file's path.
fn target(arg: &str) -> Result<(String, LabMaterial), Failure> {
    let body = if arg.trim_end().to_ascii_lowercase().ends_with(".binary") && !arg.contains('=') {
        format!("type = \"measured\", file = {}", toml_string(arg.trim()))
    } else {
        arg.to_owned()
    };
    let (desc, bsdf) = load::inline_material("--target", &body)?;
    let label = match &bsdf {
        reflet::bsdf::Bsdf::Measured(m) => format!("target: {}", m.name()),
        _ => format!("target: {}", inline_label(&body)),
    };
    Ok((body.clone(), lab_material(label, desc, bsdf)?))
}

/// A TOML basic string of `s`.
fn toml_string(s: &str) -> String {
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}

/// The model's body with the fixed values added, and the fixed names.
fn model_body(model: &str, fixes: &[String]) -> Result<(String, Vec<String>), Failure> {
    let trimmed = model.trim();
    let mut body = if trimmed.contains('=') {
        trimmed.trim_start_matches('{').trim_end_matches('}').trim().to_owned()
    } else {
        format!("type = {}", toml_string(trimmed))
    };
    // A conductor needs a Fresnel description; without one the fit takes F82-tint's colours.
    let keys: Vec<String> = reflet::lab::split_top_level(&body)
        .into_iter()
        .filter_map(|p| p.split('=').next().map(|k| k.trim().to_owned()))
        .collect();
    let is_conductor = reflet::lab::split_top_level(&body).iter().any(|p| {
        p.split_once('=').is_some_and(|(k, v)| k.trim() == "type" && v.trim().trim_matches(['"', '\'']) == "conductor")
    });
    if is_conductor && !["metal", "eta", "k", "base_color"].iter().any(|k| keys.iter().any(|x| x == k)) {
        body += ", base_color = 0.5";
    }
    let mut names = Vec::new();
    for f in fixes {
        let Some((name, value)) = f.split_once('=') else {
            return Err(Failure::Input(format!("--fix {f}: give NAME=VALUE, e.g. --fix roughness=0.3")));
        };
        let name = name.trim();
        // A fixed value replaces the model's own.
        let kept: Vec<&str> = reflet::lab::split_top_level(&body)
            .into_iter()
            .filter(|p| p.split('=').next().map(str::trim) != Some(name))
            .collect();
        body = kept.join(",");
        body = format!("{body}, {name} = {}", value.trim());
        names.push(name.to_owned());
    }
    Ok((body, names))
}

fn percent(x: f32) -> String {
    format!("{:+.1} %", 100.0 * x)
}

fn report(target: &LabMaterial, o: &FitOutcome, line: &str, s: &FitSettings) {
    say(&format!(
        "{} {} to {} in {:.2} s ({} evaluations, {} direction pairs): {}",
        if o.converged { "fitted" } else { "FIT FAILED: fitting" },
        o.bsdf.name(),
        target.label.trim_start_matches("target: "),
        o.seconds,
        o.evaluations,
        o.pairs,
        o.stopped
    ));
    say(&format!("  {line}"));
    let cell = |v: &[f64]| {
        if v.len() == 1 { format!("{:.4}", v[0]) } else { format!("[{:.4}, {:.4}, {:.4}]", v[0], v[1], v[2]) }
    };
    say(format!("  {:<16} {:<28} {}", "parameter", "start", "fitted").trim_end());
    for p in &o.params {
        say(&format!(
            "  {:<16} {:<28} {}{}",
            p.name,
            cell(&p.start),
            cell(&p.value),
            if p.at_bound { "  (at its bound)" } else { "" }
        ));
    }
    say(&format!(
        "  loss ({}): {:.4e} (start {:.4e}); RMSE of f·cos θi: {:.4e} sr⁻¹",
        match s.loss {
            Loss::Log => "ln(1 + f cos θi)",
            Loss::Linear => "f cos θi",
        },
        o.loss,
        o.loss_start,
        o.rmse_cosine
    ));
    for a in &o.albedo {
        say(&format!(
            "  albedo at θo = {:>2}°: target [{:.4}, {:.4}, {:.4}], fit [{:.4}, {:.4}, {:.4}] ({}, {}, {})",
            a.theta_o_deg,
            a.target[0],
            a.target[1],
            a.target[2],
            a.model[0],
            a.model[1],
            a.model[2],
            percent(a.relative_error[0]),
            percent(a.relative_error[1]),
            percent(a.relative_error[2]),
        ));
    }
}

fn to_json(target: &str, model: &str, o: &FitOutcome, line: &str, s: &FitSettings) -> serde_json::Value {
    json!({
        "target": target,
        "model": model,
        "fitted": line,
        "converged": o.converged,
        "stopped": o.stopped,
        "parameters": o.params,
        "loss": { "kind": s.loss, "start": o.loss_start, "end": o.loss },
        "rmse_f_cos": o.rmse_cosine,
        "albedo": o.albedo,
        "pairs": o.pairs,
        "grid": s.grid,
        "max_theta_deg": s.max_theta_deg,
        "seed": s.seed,
        "evaluations": o.evaluations,
        "seconds": o.seconds,
    })
}

/// Lobes at θi = 0°, 30°, 60°, 75° in four panels.
struct LobePanels(Vec<lobe::Lobe>);

impl Figure for LobePanels {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        for (area, l) in root.split_evenly((2, 2)).iter().zip(&self.0) {
            l.draw(area)?;
        }
        Ok(())
    }
}

fn write_plots(pair: &[LabMaterial], lobes: &Path, spheres: &Path, slices: &Path) -> Result<(), Failure> {
    let panels = [0.0f32, 30.0, 60.0, 75.0]
        .map(|t| lobe::compute(pair, t, 0.0, 360, Quantity::FCos, Channel::Luminance, Some(4)))
        .into_iter()
        .collect();
    chart::write_figure(&LobePanels(panels), lobes, (1600, 1000))?;
    let png = super::sphere::spheres_png(pair, super::direction(30.0, 45.0), 256, 16)?;
    super::write_atomically(spheres, &png)?;
    let s = slice::compute(pair, 90, Axis::Sqrt, 90.0, 4, Channel::Luminance);
    chart::write_figure(&s, slices, s.size())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixes_replace_the_models_values() {
        let (body, names) = model_body("conductor", &["roughness=0.3".into()]).ok().unwrap();
        assert_eq!(body, "type = \"conductor\", base_color = 0.5, roughness = 0.3");
        assert_eq!(names, ["roughness"]);
        let (body, _) =
            model_body(r#"type = "cook-torrance", metalness = 0.2"#, &["metalness = 1".into()]).ok().unwrap();
        assert_eq!(body, r#"type = "cook-torrance", metalness = 1"#);
        assert!(model_body("lambert", &["roughness".into()]).is_err());
        assert_eq!(parse_grid("8, 9,10").ok(), Some([8, 9, 10]));
        assert!(parse_grid("8,9").is_err() && parse_grid("1,9,9").is_err());
    }
}
