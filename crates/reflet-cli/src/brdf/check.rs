//! `reflet brdf check`: the validation battery ([`reflet::bsdf::validate`]) on the given materials and
//! on their furnace twins (white parameters), a verdict per check, and a non-zero exit when one fails.

use super::{Csv, DataArgs, MaterialArgs};
use crate::{Failure, say};
use clap::Args;
use reflet::bsdf::validate::{self, Config, Verdict};
use reflet::lab;
use std::path::PathBuf;

/// Arguments of `reflet brdf check`.
#[derive(Args)]
pub struct CheckArgs {
    #[command(flatten)]
    materials: MaterialArgs,
    /// Samples per χ² test and per albedo estimate.
    #[arg(long, default_value_t = 100_000, value_parser = clap::value_parser!(u32).range(1000..=100_000_000))]
    samples: u32,
    /// Seed of every random number (the same seed, the same verdicts).
    #[arg(long, default_value_t = 7)]
    seed: u64,
    /// A folder to write the χ² tables of failed tests into.
    #[arg(long, value_name = "DIR")]
    dump: Option<PathBuf>,
    /// Print every check at every outgoing direction, not one line per case and check.
    #[arg(short, long)]
    verbose: bool,
    #[command(flatten)]
    data: DataArgs,
}

/// One line per case and check: the worst verdict over the outgoing directions, and the result that
/// decided it (a failure, else a reported value, else the smallest χ² p-value or the largest value).
fn verdict_table(report: &validate::Report) -> String {
    let rank = |v: Verdict| match v {
        Verdict::Fail => 2,
        Verdict::Reported => 1,
        Verdict::Pass => 0,
    };
    let mut keys: Vec<(&str, validate::Check)> = Vec::new();
    for r in &report.results {
        if !keys.contains(&(r.case.as_str(), r.check)) {
            keys.push((r.case.as_str(), r.check));
        }
    }
    let width = keys.iter().map(|k| k.0.chars().count()).max().unwrap_or(4).max(4);
    let mut out = format!("{:<width$}  {:<12} {:<8} {:>5}  {}\n", "case", "check", "verdict", "θo", "detail");
    for (case, check) in keys {
        let group: Vec<_> = report.results.iter().filter(|r| r.case == case && r.check == check).collect();
        let worst = group
            .iter()
            .max_by(|a, b| {
                let by_value = if check == validate::Check::Chi2 {
                    b.value.total_cmp(&a.value)
                } else {
                    a.value.total_cmp(&b.value)
                };
                rank(a.verdict).cmp(&rank(b.verdict)).then(by_value)
            })
            .expect("a group has a result");
        let verdict = match worst.verdict {
            Verdict::Pass => "pass",
            Verdict::Fail => "FAIL",
            Verdict::Reported => "reported",
        };
        let same = group.iter().all(|r| r.verdict == worst.verdict && r.value == worst.value);
        let theta = match worst.theta_o {
            None => "-".into(),
            Some(_) if same && group.len() > 1 => "all".into(),
            Some(t) => format!("{t:.0}°"),
        };
        let check = serde_json::to_value(check).ok().and_then(|v| v.as_str().map(str::to_owned)).unwrap_or_default();
        out += &format!("{case:<width$}  {check:<12} {verdict:<8} {theta:>5}  {}\n", worst.detail);
    }
    out.trim_end().to_owned()
}

pub fn run(args: CheckArgs) -> Result<(), Failure> {
    args.data.check()?;
    if let Some(dir) = &args.dump {
        std::fs::create_dir_all(dir)
            .map_err(|e| Failure::Input(format!("{}: cannot create the folder: {e}", dir.display())))?;
    }
    let materials = args.materials.load()?;
    let lab: Vec<lab::LabMaterial> = materials
        .iter()
        .map(|m| lab::LabMaterial {
            label: m.label.clone(),
            desc: m.desc.clone(),
            bsdf: m.bsdf.clone(),
            white: m.white.clone(),
        })
        .collect();
    let (cases, notes) = lab::check_cases(&lab);
    let config = Config { dump_dir: args.dump.clone(), ..lab::check_config(args.samples, args.seed) };
    let report = validate::run(&cases, &config);
    let count = |v: Verdict| report.results.iter().filter(|r| r.verdict == v).count();
    let (pass, fail, reported) = (count(Verdict::Pass), count(Verdict::Fail), count(Verdict::Reported));
    args.data.write(
        || lab::report_json(&report),
        || {
            let mut csv = Csv::new(&["case", "check", "theta_o_deg", "verdict", "value", "threshold", "detail"]);
            for r in &report.results {
                let json = serde_json::to_value(r).unwrap_or_default();
                let field = |k: &str| json[k].as_str().unwrap_or_default().to_owned();
                csv.row(vec![
                    r.case.clone(),
                    field("check"),
                    r.theta_o.map(|t| t.to_string()).unwrap_or_default(),
                    field("verdict"),
                    r.value.to_string(),
                    r.threshold.to_string(),
                    r.detail.clone(),
                ]);
            }
            csv
        },
    )?;
    if !args.data.to_stdout() {
        for n in &notes {
            say(&format!("note: {n}"));
        }
        if args.verbose {
            say(report.table().trim_end());
        } else {
            say(&verdict_table(&report));
        }
        say(&format!(
            "{} checks on {} cases: {pass} pass, {fail} fail, {reported} reported (properties the model does not claim)",
            report.results.len(),
            cases.len()
        ));
    }
    if fail > 0 {
        let first = report.failures().next().map(|r| format!("{} {:?}: {}", r.case, r.check, r.detail));
        return Err(Failure::Runtime(format!("{fail} checks failed, the first: {}", first.unwrap_or_default())));
    }
    Ok(())
}
