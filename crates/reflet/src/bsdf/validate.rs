//! The validation battery: one generic set of checks that every reflectance model passes.
//!
//! For a [`Case`] (a named [`Bsdf`] with its parameters) and each of a few outgoing directions (and,
//! for a model that transmits, two from inside):
//!
//! * **χ²** goodness of fit of [`Bsdf::sample`] against [`Bsdf::pdf`], in the manner of Mitsuba 3's
//!   `chi2.py`: a histogram of samples over cells uniform in (cos θ, φ) (equal solid angle; an odd
//!   resolution so that no cell edge sits on a symmetry plane), expected counts from the pdf integrated
//!   over each cell numerically (adaptive Gauss-Legendre quadrature, refined where the samples
//!   concentrate), one extra cell for failed samples, pooling of cells expecting fewer than 5, the
//!   p-value from the regularised upper incomplete gamma function Q(dof/2, χ²/2), and a Šidák-corrected
//!   threshold 1 − (1 − α)^(1/m) over the m χ² tests of the run. On failure the observed and expected
//!   tables are written to [`Config::dump_dir`]. A model with delta lobes (a mirror, smooth glass) has
//!   no density to integrate: its samples fall on a few directions, each drawn with the probability
//!   `sample` reports (glass: F and 1 − F), and the χ² test compares those discrete counts.
//! * **sample**: f, pdf and weight returned by `sample` equal `eval`, `pdf` and f·|cos θi|/pdf computed
//!   apart, within 1e-4 relative; `eval_pdf` equals `eval` and `pdf`; a reflection stays on wo's side
//!   and a transmission crosses. A delta sample instead has eval = pdf = 0 at its direction (a Dirac
//!   lobe has no value there), its weight f·|cos θi|/pdf, and the mirror direction or Snell's
//!   refraction.
//! * **pdf > 0 where f > 0**, on a grid of directions and at the sampled ones (delta models: eval and
//!   pdf are 0 everywhere).
//! * **reciprocity**: f(a, b) = f(b, a) within 1e-5 relative, for the models that are reciprocal
//!   ([`Bsdf::is_reciprocal`]); the others are reported with their largest difference. Delta lobes:
//!   sampling back from wi returns wo, with the throughput T(wo → wi) η² equal both ways (Veach 1997,
//!   §5.2: radiance through a refraction scales by 1/η²).
//! * **albedo**: the energy leaving per unit arriving, ∫ f |cos θi| dωi with the 1/η² of radiance
//!   undone for transmitted light ([`estimate_albedo`], randomised quasi-Monte Carlo), judged against
//!   the model's [`EnergyClaim`] by [`judge_energy`] — the one definition shared with `reflet brdf
//!   albedo`: ≤ 1 for energy-conserving models, = 1 within the claim's tolerance for energy-preserving
//!   models with white parameters (checked from θo = 0° to 89.5°); models that claim neither are
//!   reported, not hidden. The statistical allowance is k standard errors, k the Šidák-corrected normal
//!   quantile ([`albedo_sigmas`]) so that a correct model does not fail one test in 300 by chance.
//! * **finite**: no NaN, Inf or negative value at grazing angles, wi = wo, the mirror direction, the
//!   normal, and random numbers at the edges of [0, 1).
//!
//! Every random number is fixed by [`Config::seed`] and the model's canonical parameters (the built
//! model, defaults filled in), never by its name or how its parameters were spelt: a run is
//! reproducible, a test built on it never flakes, and `ior = 1.5` written out or left to its default
//! gets the same verdicts.

use super::{AlbedoEstimate, Bsdf, Energy, Lobe, random_triple};
use crate::color::Rgb;
use crate::math::Vec2;
use crate::sampling::mix64;
use glam::Vec3;
use rayon::prelude::*;
use serde::Serialize;
use std::f64::consts::PI;
use std::path::PathBuf;

/// A model with fixed parameters, under a name.
#[derive(Clone, Debug)]
pub struct Case {
    /// A name that says what the parameters are, e.g. `conductor gold r=0.3`.
    pub name: String,
    /// The model.
    pub bsdf: Bsdf,
    /// Whether the parameters are white (reflectances 1, F = 1): then an energy-preserving model must
    /// have albedo 1.
    pub white: bool,
    /// Whether to run the statistical checks (χ², albedo). Off for degenerate parameters (roughness 0),
    /// which get the other checks.
    pub statistical: bool,
}

impl Case {
    /// A case with statistical checks, coloured parameters.
    pub fn new(name: impl Into<String>, bsdf: Bsdf) -> Self {
        Case { name: name.into(), bsdf, white: false, statistical: true }
    }

    /// The same case, marked as white.
    pub fn white(mut self) -> Self {
        self.white = true;
        self
    }

    /// The same case, with only the non-statistical checks.
    pub fn edge(mut self) -> Self {
        self.statistical = false;
        self
    }
}

/// Settings of a run.
#[derive(Clone, Debug)]
pub struct Config {
    /// Samples per χ² test.
    pub chi2_samples: u32,
    /// Cells in cos θ (odd).
    pub chi2_cos_cells: usize,
    /// Cells in φ (odd).
    pub chi2_phi_cells: usize,
    /// The family-wise significance level α of the χ² tests.
    pub significance: f64,
    /// Samples per albedo estimate.
    pub albedo_samples: u32,
    /// Seed of every random number.
    pub seed: u64,
    /// Standard errors allowed in the albedo checks; [`run`] sets it to [`albedo_sigmas`] of the run's
    /// number of albedo tests when left at 0.
    pub albedo_sigmas: f64,
    /// Where to write χ² tables of failed tests (none: not written).
    pub dump_dir: Option<PathBuf>,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            chi2_samples: 100_000,
            chi2_cos_cells: 15,
            chi2_phi_cells: 31,
            significance: 0.01,
            albedo_samples: 100_000,
            seed: 7,
            albedo_sigmas: 0.0,
            dump_dir: None,
        }
    }
}

/// What a check concluded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// The property holds.
    Pass,
    /// The property does not hold.
    Fail,
    /// The model does not claim the property; the value is reported.
    Reported,
}

/// The checks of the battery.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Check {
    /// χ² goodness of fit of sample against pdf.
    Chi2,
    /// sample's f, pdf and weight against eval and pdf.
    Sample,
    /// pdf > 0 wherever f > 0.
    PdfCoversF,
    /// f(a, b) = f(b, a).
    Reciprocity,
    /// Directional albedo bounds.
    Albedo,
    /// No NaN or Inf.
    Finite,
}

/// The outcome of one check on one case (and outgoing direction, where it has one).
#[derive(Clone, Debug, Serialize)]
pub struct CheckResult {
    /// The case's name.
    pub case: String,
    /// Which check.
    pub check: Check,
    /// θo in degrees, for the checks made per outgoing direction.
    pub theta_o: Option<f32>,
    /// The verdict.
    pub verdict: Verdict,
    /// The measured quantity (p-value, relative error, albedo, …).
    pub value: f64,
    /// What it was compared with.
    pub threshold: f64,
    /// A sentence for a person.
    pub detail: String,
}

/// Everything a run found.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Report {
    /// One entry per check, case and direction.
    pub results: Vec<CheckResult>,
}

impl Report {
    /// Whether no check failed.
    pub fn passed(&self) -> bool {
        self.results.iter().all(|r| r.verdict != Verdict::Fail)
    }

    /// The failed checks.
    pub fn failures(&self) -> impl Iterator<Item = &CheckResult> {
        self.results.iter().filter(|r| r.verdict == Verdict::Fail)
    }

    /// A plain-text table, one line per result.
    pub fn table(&self) -> String {
        let mut s = format!(
            "{:<44} {:<12} {:>6} {:<8} {:>12} {:>12}  detail\n",
            "case", "check", "θo", "verdict", "value", "threshold"
        );
        for r in &self.results {
            let theta = r.theta_o.map(|t| format!("{t:.0}")).unwrap_or_else(|| "-".into());
            s += &format!(
                "{:<44} {:<12} {:>6} {:<8} {:>12.6} {:>12.6}  {}\n",
                r.case,
                format!("{:?}", r.check),
                theta,
                format!("{:?}", r.verdict),
                r.value,
                r.threshold,
                r.detail
            );
        }
        s
    }
}

/// The outgoing directions of the battery: θo = 0°, 30°, 60°, 75°, 87° at azimuths that break the
/// symmetries of anisotropic models.
pub fn directions() -> [Vec3; 5] {
    [(0.0, 0.0), (30.0, 17.0), (60.0, 101.0), (75.0, 223.0), (87.0, 310.0)].map(|(t, p)| spherical(t, p))
}

/// The outgoing directions from inside a model that transmits: 30° from the inward normal (light
/// refracts out) and 60° (beyond glass's critical angle of 41.8°: all of it reflects).
pub fn inside_directions() -> [Vec3; 2] {
    [(150.0, 47.0), (120.0, 199.0)].map(|(t, p)| spherical(t, p))
}

/// The furnace's grazing directions, where tabulated energy compensation is least accurate: the
/// albedo check runs there too for white cases, up to θo = 89.5°.
pub fn grazing_directions() -> [Vec3; 5] {
    [(80.0, 41.0), (85.0, 157.0), (88.0, 263.0), (89.0, 13.0), (89.5, 199.0)].map(|(t, p)| spherical(t, p))
}

fn spherical(theta_deg: f32, phi_deg: f32) -> Vec3 {
    let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
    Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
}

fn theta_deg(w: Vec3) -> f32 {
    w.z.clamp(-1.0, 1.0).acos().to_degrees()
}

fn name_hash(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3))
}

/// The key of a model's random numbers: its canonical parameters (the built model, every default
/// filled in), never its name or the spelling of its description.
fn model_key(b: &Bsdf) -> u64 {
    name_hash(&format!("{b:?}"))
}

/// What runs at one outgoing direction.
#[derive(Clone, Copy, PartialEq)]
enum Scope {
    /// Every per-direction check.
    All,
    /// The albedo (furnace) check only.
    Albedo,
}

/// The directions of a case, each with what runs there.
fn case_directions(c: &Case) -> Vec<(Vec3, Scope)> {
    let mut v: Vec<(Vec3, Scope)> = directions().into_iter().map(|d| (d, Scope::All)).collect();
    if c.bsdf.transmits() {
        v.extend(inside_directions().into_iter().map(|d| (d, Scope::All)));
    }
    if c.white && c.statistical {
        v.extend(grazing_directions().into_iter().map(|d| (d, Scope::Albedo)));
    }
    v
}

/// Runs every check on every case.
pub fn run(cases: &[Case], config: &Config) -> Report {
    let jobs: Vec<(usize, usize, Vec3, Scope)> = cases
        .iter()
        .enumerate()
        .flat_map(|(ci, c)| case_directions(c).into_iter().enumerate().map(move |(di, (d, s))| (ci, di, d, s)))
        .collect();
    let statistical = |&&(ci, _, _, _): &&(usize, usize, Vec3, Scope)| cases[ci].statistical;
    let chi2_count = jobs.iter().filter(statistical).filter(|j| j.3 == Scope::All).count();
    let albedo_count = jobs.iter().filter(statistical).count();
    let per_test = 1.0 - (1.0 - config.significance).powf(1.0 / chi2_count.max(1) as f64);
    let mut config = config.clone();
    if config.albedo_sigmas <= 0.0 {
        config.albedo_sigmas = albedo_sigmas(albedo_count, config.significance);
    }
    let config = &config;
    // Rayon's collect keeps the jobs' order: case by case, direction by direction.
    let per_dir: Vec<(usize, Vec<CheckResult>)> = jobs
        .par_iter()
        .map(|&(ci, di, wo, scope)| (ci, check_direction(&cases[ci], wo, di as u64, scope, config, per_test)))
        .collect();
    let mut report = Report::default();
    let mut per_dir = per_dir.into_iter().peekable();
    for (ci, c) in cases.iter().enumerate() {
        while let Some((_, r)) = per_dir.next_if(|(i, _)| *i == ci) {
            report.results.extend(r);
        }
        report.results.push(reciprocity(c, config));
    }
    report
}

fn result(
    c: &Case,
    check: Check,
    wo: Option<Vec3>,
    verdict: Verdict,
    value: f64,
    threshold: f64,
    detail: String,
) -> CheckResult {
    CheckResult { case: c.name.clone(), check, theta_o: wo.map(theta_deg), verdict, value, threshold, detail }
}

fn pass_or_fail(ok: bool) -> Verdict {
    if ok { Verdict::Pass } else { Verdict::Fail }
}

/// The number of standard errors k allowed for one of m albedo tests: 3, or the two-sided normal
/// quantile of the Šidák-corrected level when m tests at family-wise level α need more (so that a
/// correct model fails the run with probability ≤ α).
pub fn albedo_sigmas(m: usize, alpha: f64) -> f64 {
    let per_test = 1.0 - (1.0 - alpha).powf(1.0 / m.max(1) as f64);
    (std::f64::consts::SQRT_2 * statrs::function::erf::erfc_inv(per_test)).max(3.0)
}

fn check_direction(c: &Case, wo: Vec3, di: u64, scope: Scope, config: &Config, per_test: f64) -> Vec<CheckResult> {
    let seed = mix64(config.seed ^ model_key(&c.bsdf)) ^ di.wrapping_mul(0x9e37_79b9);
    let mut out = Vec::new();
    if scope == Scope::All {
        out.extend([sample_consistency(c, wo, seed), pdf_covers_f(c, wo, seed), finite(c, wo)]);
        if c.statistical {
            out.push(chi2(c, wo, seed, config, per_test));
        }
    }
    if c.statistical {
        out.push(albedo(c, wo, seed, config));
    }
    out
}

fn rel_diff(a: Rgb, b: Rgb) -> f32 {
    let scale = a.abs().max_element().max(b.abs().max_element());
    if scale == 0.0 { 0.0 } else { (a - b).abs().max_element() / scale }
}

/// The index of refraction of a transmitting model, inside relative to outside.
fn ior(b: &Bsdf) -> Option<f32> {
    match b {
        Bsdf::Dielectric(d) => Some(d.ior),
        _ => None,
    }
}

/// η = η_t / η_i across the surface for light leaving toward wi from wo's side (1 when nothing
/// transmits).
fn eta_across(b: &Bsdf, wo: Vec3) -> f32 {
    match ior(b) {
        Some(ior) if wo.z > 0.0 => ior,
        Some(ior) => 1.0 / ior,
        None => 1.0,
    }
}

/// How far a delta sample's direction is from the mirror image of wo (reflection) or from Snell's
/// refraction sin θi = sin θo / η, in the plane of incidence on the other side (transmission).
fn delta_direction_error(b: &Bsdf, wo: Vec3, wi: Vec3, lobe: Lobe) -> f32 {
    if lobe.contains(Lobe::TRANSMISSION) {
        let eta = eta_across(b, wo);
        if ior(b).is_none() {
            return f32::INFINITY;
        }
        let tangent = -Vec2::new(wo.x, wo.y) / eta;
        let sin2 = tangent.length_squared();
        if sin2 >= 1.0 {
            return f32::INFINITY;
        }
        let expected = Vec3::new(tangent.x, tangent.y, -wo.z.signum() * (1.0 - sin2).sqrt());
        (wi - expected).length()
    } else {
        (wi - Vec3::new(-wo.x, -wo.y, wo.z)).length()
    }
}

fn sample_consistency(c: &Case, wo: Vec3, seed: u64) -> CheckResult {
    let mut worst = 0.0f32;
    let mut what = String::from("f, pdf and weight agree with eval and pdf");
    let mut deltas = 0usize;
    for i in 0..4096u64 {
        let (uc, u) = random_triple(seed ^ 0x51, i);
        let Some(s) = c.bsdf.sample(wo, uc, u) else { continue };
        let (f, pdf) = (c.bsdf.eval(wo, s.wi), c.bsdf.pdf(wo, s.wi));
        let (f2, pdf2) = c.bsdf.eval_pdf(wo, s.wi);
        let crosses = s.wi.z * wo.z < 0.0;
        let side = if s.lobe.contains(Lobe::TRANSMISSION) {
            if !c.bsdf.transmits() {
                1.0
            } else if crosses {
                0.0
            } else {
                1.0
            }
        } else if s.lobe.contains(Lobe::REFLECTION) && !crosses {
            0.0
        } else {
            1.0
        };
        let side_msg = "a lobe whose flag (reflection, transmission) is not the side wi is on";
        let errs: Vec<(f32, &str)> = if s.lobe.contains(Lobe::SPECULAR) {
            deltas += 1;
            vec![
                (f.max_element().abs() + pdf.abs(), "eval or pdf is not 0 at a delta sample's direction"),
                (rel_diff(s.weight, s.f * (s.wi.z.abs() / s.pdf)), "weight ≠ f·|cos θi|/pdf"),
                (delta_direction_error(&c.bsdf, wo, s.wi, s.lobe), "wi is not the mirror or refracted direction"),
                (side, side_msg),
            ]
        } else {
            let weight = f * (s.wi.z.abs() / pdf);
            vec![
                (rel_diff(s.f, f), "sample's f differs from eval"),
                (rel_diff(Rgb::splat(s.pdf), Rgb::splat(pdf)), "sample's pdf differs from pdf"),
                (rel_diff(s.weight, weight), "weight ≠ f·|cos θi|/pdf"),
                (rel_diff(f2, f).max(rel_diff(Rgb::splat(pdf2), Rgb::splat(pdf))), "eval_pdf differs from eval, pdf"),
                (side, side_msg),
            ]
        };
        for (e, msg) in errs {
            if e.is_nan() || e > worst {
                worst = if e.is_nan() { f32::INFINITY } else { e };
                what = format!("{msg} at wi = {:?}", s.wi);
            }
        }
    }
    if worst <= 1e-4 && deltas > 0 {
        what = "delta samples: eval = pdf = 0 there, weight f·|cos θi|/pdf, mirror or Snell direction".into();
    }
    result(c, Check::Sample, Some(wo), pass_or_fail(worst <= 1e-4), worst as f64, 1e-4, what)
}

fn pdf_covers_f(c: &Case, wo: Vec3, seed: u64) -> CheckResult {
    let delta = c.bsdf.is_delta();
    let mut bad = 0usize;
    let mut example = String::new();
    let mut test = |wi: Vec3| {
        let (f, pdf) = c.bsdf.eval_pdf(wo, wi);
        let wrong = if delta {
            f.max_element() != 0.0 || pdf != 0.0
        } else {
            f.max_element() > 0.0 && (pdf.is_nan() || pdf <= 0.0)
        };
        if wrong {
            if bad == 0 {
                example = format!("f = {f} but pdf = {pdf} at wi = {wi:?}");
            }
            bad += 1;
        }
    };
    let (n_cos, n_phi) = (64, 128);
    for i in 0..n_cos {
        for j in 0..n_phi {
            let z = (i as f32 + 0.5) / n_cos as f32;
            let phi = (j as f32 + 0.5) / n_phi as f32 * std::f32::consts::TAU;
            let r = (1.0 - z * z).sqrt();
            test(Vec3::new(r * phi.cos(), r * phi.sin(), z));
        }
    }
    for i in 0..1024u64 {
        let (_, u) = random_triple(seed ^ 0xc0, i);
        test(crate::math::square_to_cosine_hemisphere(u));
    }
    let detail = match (bad, delta) {
        (0, false) => "pdf > 0 wherever f > 0".into(),
        (0, true) => "delta lobes only: eval = pdf = 0 everywhere".into(),
        (_, false) => format!("{bad} directions; e.g. {example}"),
        (_, true) => format!("{bad} directions where a delta model has eval or pdf ≠ 0; e.g. {example}"),
    };
    result(c, Check::PdfCoversF, Some(wo), pass_or_fail(bad == 0), bad as f64, 0.0, detail)
}

fn finite(c: &Case, wo: Vec3) -> CheckResult {
    let mirror = Vec3::new(-wo.x, -wo.y, wo.z);
    let grazing = |t: f32, p: f32| spherical(t, p).normalize();
    let wis = [wo, mirror, Vec3::Z, grazing(89.9, 0.0), grazing(89.999, 180.0), grazing(89.999, 90.0)];
    let mut wos = vec![wo, grazing(89.99, 45.0), grazing(89.9999, 0.0)];
    if c.bsdf.transmits() {
        wos.extend([grazing(90.01, 45.0), grazing(90.0001, 0.0), -Vec3::Z]);
    }
    let mut problem = None;
    for &o in &wos {
        for &i in &wis {
            let (f, pdf) = c.bsdf.eval_pdf(o, i);
            if !f.is_finite() || f.min_element() < 0.0 || !pdf.is_finite() || pdf < 0.0 {
                problem.get_or_insert(format!("eval/pdf = {f}, {pdf} at wo = {o:?}, wi = {i:?}"));
            }
        }
        for uc in [0.0, 0.5, 0.999_999] {
            for u in [Vec2::ZERO, Vec2::splat(0.5), Vec2::splat(0.999_999), Vec2::new(0.0, 0.999_999)] {
                if let Some(s) = c.bsdf.sample(o, uc, u)
                    && (!s.weight.is_finite() || !s.f.is_finite() || !s.pdf.is_finite() || s.weight.min_element() < 0.0)
                {
                    problem.get_or_insert(format!("sample gives {s:?} at wo = {o:?}, uc = {uc}, u = {u}"));
                }
            }
        }
    }
    let ok = problem.is_none();
    result(
        c,
        Check::Finite,
        Some(wo),
        pass_or_fail(ok),
        if ok { 0.0 } else { 1.0 },
        0.0,
        problem.unwrap_or_else(|| "finite everywhere tried".into()),
    )
}

fn reciprocity(c: &Case, config: &Config) -> CheckResult {
    if c.bsdf.is_delta() {
        return delta_reciprocity(c, config);
    }
    let seed = mix64(config.seed ^ model_key(&c.bsdf) ^ 0x7ec1);
    let mut worst = 0.0f32;
    let mut at = String::new();
    for i in 0..512u64 {
        let (_, u) = random_triple(seed, 2 * i);
        let (_, v) = random_triple(seed, 2 * i + 1);
        let a = crate::math::square_to_cosine_hemisphere(u);
        let b = crate::math::square_to_cosine_hemisphere(v);
        if a.z < 0.02 || b.z < 0.02 {
            continue;
        }
        let e = rel_diff(c.bsdf.eval(a, b), c.bsdf.eval(b, a));
        if e > worst {
            worst = e;
            at = format!("at {a:?}, {b:?}");
        }
    }
    let verdict = if c.bsdf.is_reciprocal() { pass_or_fail(worst <= 1e-5) } else { Verdict::Reported };
    let detail = if c.bsdf.is_reciprocal() {
        format!("largest relative difference {worst:.2e} {at}")
    } else {
        format!("not reciprocal by design: largest relative difference {worst:.2e}")
    };
    result(c, Check::Reciprocity, None, verdict, worst as f64, 1e-5, detail)
}

/// Reciprocity of delta lobes: each lobe sampled from wo, then the same lobe sampled back from its wi,
/// must return wo, with throughputs (weight × lobe probability = f |cos θi|) in the ratio of the
/// squared indices: T(wo → wi) η(wo → wi)² = T(wi → wo) η(wi → wo)², 1 for a reflection.
fn delta_reciprocity(c: &Case, config: &Config) -> CheckResult {
    let seed = mix64(config.seed ^ model_key(&c.bsdf) ^ 0x7ec1);
    let (mut worst, mut at) = (0.0f32, String::new());
    let lobe_of = |wo: Vec3, want: Option<Lobe>| {
        [0.0, 0.999_999]
            .into_iter()
            .filter_map(|uc| c.bsdf.sample(wo, uc, Vec2::splat(0.5)))
            .find(|s| want.is_none_or(|w| s.lobe == w) && s.weight.max_element() > 0.0)
    };
    for i in 0..256u64 {
        let (_, u) = random_triple(seed, i);
        let mut wo = crate::math::square_to_cosine_hemisphere(u);
        if c.bsdf.transmits() && i % 2 == 1 {
            wo = -wo;
        }
        if wo.z.abs() < 0.02 {
            continue;
        }
        for uc in [0.0, 0.999_999] {
            let Some(s) = c.bsdf.sample(wo, uc, u) else { continue };
            if s.weight.max_element() <= 0.0 {
                continue;
            }
            let eta2 = |from: Vec3, lobe: Lobe| {
                if lobe.contains(Lobe::TRANSMISSION) { eta_across(&c.bsdf, from).powi(2) } else { 1.0 }
            };
            let error = match lobe_of(s.wi, Some(s.lobe)) {
                Some(back) => {
                    let forward = s.weight * s.pdf * eta2(wo, s.lobe);
                    let backward = back.weight * back.pdf * eta2(s.wi, back.lobe);
                    (back.wi - wo).length().max(rel_diff(forward, backward))
                }
                None => f32::INFINITY,
            };
            if error.is_nan() || error > worst {
                worst = if error.is_nan() { f32::INFINITY } else { error };
                at = format!("at wo = {wo:?}, wi = {:?}", s.wi);
            }
        }
    }
    // f32 refraction there and back, at η = 2.4 and grazing angles: 10⁻⁵ is not reachable, 10⁻⁴ is.
    let detail = format!("delta lobes sampled back: largest difference {worst:.2e} {at}");
    result(c, Check::Reciprocity, None, pass_or_fail(worst <= 1e-4), worst as f64, 1e-4, detail)
}

/// A directional albedo both ways: the radiance throughput ∫ f |cos θi| dωi that [`Bsdf::albedo`]
/// reports, and the energy, where transmitted samples count η² times more (radiance is squeezed by
/// 1/η² into the denser medium's smaller solid angle, the flux is not; Veach 1997, §5.2). They differ
/// only for transmitting models: glass from outside has throughput F + (1 − F)/η² (0.467 at normal
/// incidence for η = 1.5) and energy F + (1 − F) = 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Albedo {
    /// ∫ f |cos θi| dωi.
    pub throughput: AlbedoEstimate,
    /// The same with the 1/η² of transmitted radiance undone.
    pub energy: AlbedoEstimate,
}

/// The number of independent randomisations of [`estimate_albedo`]: its standard error is the spread
/// of their means.
pub const ALBEDO_REPLICATES: u32 = 32;

/// The albedo seen from `wo` by randomised quasi-Monte Carlo: `samples` draws of [`Bsdf::sample`]
/// split into [`ALBEDO_REPLICATES`] independently Owen-scrambled Sobol sequences (Burley 2020,
/// "Practical Hash-based Owen Scrambling", JCGT 9(4)) of (uc, u) each, the estimate their mean and
/// its standard error their standard deviation / √replicates. Unbiased like plain Monte Carlo, with an
/// error that falls faster than 1/√N for these piecewise smooth integrands. Fixed by `seed`.
pub fn estimate_albedo(b: &Bsdf, wo: Vec3, samples: u32, seed: u64) -> Albedo {
    let reps = ALBEDO_REPLICATES.min(samples.max(2));
    let per = (samples / reps).max(1);
    let eta2 = eta_across(b, wo).powi(2);
    let means: Vec<(glam::DVec3, glam::DVec3)> = (0..reps)
        .map(|r| {
            let scramble = mix64(seed ^ mix64(u64::from(r) + 1)) as u32;
            let (mut t, mut e) = (glam::DVec3::ZERO, glam::DVec3::ZERO);
            for i in 0..per {
                let [uc, u1, u2, _] = sobol_burley::sample_4d(i, 0, scramble);
                if let Some(s) = b.sample(wo, uc, Vec2::new(u1, u2)) {
                    let w = s.weight.as_dvec3();
                    t += w;
                    e += if s.lobe.contains(Lobe::TRANSMISSION) { w * f64::from(eta2) } else { w };
                }
            }
            (t / f64::from(per), e / f64::from(per))
        })
        .collect();
    let summarise = |pick: fn(&(glam::DVec3, glam::DVec3)) -> glam::DVec3| {
        let n = f64::from(reps);
        let mean = means.iter().map(pick).sum::<glam::DVec3>() / n;
        let var = means.iter().map(|m| (pick(m) - mean) * (pick(m) - mean)).sum::<glam::DVec3>() / (n * (n - 1.0));
        AlbedoEstimate {
            mean: mean.as_vec3(),
            std_error: glam::DVec3::new(var.x.sqrt(), var.y.sqrt(), var.z.sqrt()).as_vec3(),
            samples: reps * per,
        }
    };
    Albedo { throughput: summarise(|m| m.0), energy: summarise(|m| m.1) }
}

/// What a model claims about the energy it returns, and how closely: the one definition behind the
/// battery's albedo verdicts and `reflet brdf albedo`'s furnace line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnergyClaim {
    /// Preserving (albedo 1 for white parameters), conserving (≤ 1) or neither (reported only).
    pub energy: Energy,
    /// The largest |albedo − 1| a preserving model claims with white parameters: its tables' accuracy.
    pub tolerance: f64,
}

/// The claim of a model ([`Bsdf::energy`], with the tolerance measured for it in `docs/materials.md`).
pub fn energy_claim(b: &Bsdf) -> EnergyClaim {
    let energy = b.energy();
    let tolerance = match (energy, b) {
        (Energy::Preserving, Bsdf::Lambert(_) | Bsdf::Mirror(_) | Bsdf::Dielectric(_)) => 1e-5,
        // Kulla-Conty compensation and the rough plastic's coupling, from the tables of E and E₅ (within
        // 5 × 10⁻⁴ of 1 by quadrature: kulla_conty's furnace tests); EON from its fit.
        (Energy::Preserving, _) => 1e-3,
        _ => 0.0,
    };
    EnergyClaim { energy, tolerance }
}

impl EnergyClaim {
    /// The claim in words, e.g. "energy-preserving within ±0.1 % (claimed)".
    pub fn describe(&self) -> String {
        match self.energy {
            Energy::Preserving if self.tolerance < 1e-4 => "energy-preserving (claimed, exactly)".into(),
            Energy::Preserving => format!("energy-preserving within ±{} % (claimed)", self.tolerance * 100.0),
            Energy::Conserving => "energy-conserving (claimed)".into(),
            Energy::NotConserving => "not energy-conserving (nothing claimed)".into(),
        }
    }
}

/// Rounding of f32 sums: an estimator of zero variance (Lambert) is still only exact to ~1e-6.
const ALBEDO_FLOOR: f64 = 1e-5;

/// Judges an energy estimate (see [`Albedo::energy`]) against the claim: a preserving model with
/// white parameters must be within tolerance + k standard errors of 1, any conserving or preserving
/// model at most 1 + k standard errors; a model that claims neither is reported. Returns the verdict,
/// the threshold and a sentence.
pub fn judge_energy(claim: EnergyClaim, white: bool, est: &AlbedoEstimate, k: f64) -> (Verdict, f64, String) {
    let (mean, se) = (est.mean.as_dvec3(), est.std_error.as_dvec3());
    let summary =
        format!("albedo = [{:.5}, {:.5}, {:.5}] ± [{:.5}, {:.5}, {:.5}]", mean.x, mean.y, mean.z, se.x, se.y, se.z);
    match claim.energy {
        Energy::NotConserving => (Verdict::Reported, 1.0, format!("no energy claim: {summary}")),
        Energy::Preserving if white => {
            let tol = claim.tolerance.max(ALBEDO_FLOOR);
            let ok = (0..3).all(|i| (mean[i] - 1.0).abs() <= tol + k * se[i]);
            (pass_or_fail(ok), tol, format!("must be 1 ± {tol:.0e} (+ {k:.2} s.e.): {summary}"))
        }
        _ => {
            let ok = (0..3).all(|i| mean[i] <= 1.0 + ALBEDO_FLOOR + k * se[i]);
            (pass_or_fail(ok), 1.0, format!("must be ≤ 1 + {k:.2} s.e.: {summary}"))
        }
    }
}

fn albedo(c: &Case, wo: Vec3, seed: u64, config: &Config) -> CheckResult {
    let a = estimate_albedo(&c.bsdf, wo, config.albedo_samples, seed ^ 0xa1b);
    let (verdict, threshold, mut detail) =
        judge_energy(energy_claim(&c.bsdf), c.white, &a.energy, config.albedo_sigmas.max(3.0));
    if c.bsdf.transmits() {
        let t = a.throughput.mean;
        detail += &format!(" (energy; radiance throughput [{:.5}, {:.5}, {:.5}])", t.x, t.y, t.z);
    }
    result(c, Check::Albedo, Some(wo), verdict, a.energy.mean.max_element() as f64, threshold, detail)
}

/// 4-point Gauss-Legendre nodes and weights on [0, 1].
const GL4: [(f64, f64); 4] = [
    (0.069_431_844_202_973_71, 0.173_927_422_568_726_93),
    (0.330_009_478_207_571_9, 0.326_072_577_431_273_07),
    (0.669_990_521_792_428_1, 0.326_072_577_431_273_07),
    (0.930_568_155_797_026_3, 0.173_927_422_568_726_93),
];

/// A rectangle [z0, z1] × [p0, p1] in (cos θ, φ).
#[derive(Clone, Copy)]
struct Rect {
    z0: f64,
    z1: f64,
    p0: f64,
    p1: f64,
}

impl Rect {
    fn quarters(&self, split_z: bool, split_p: bool) -> Vec<Rect> {
        let zs: Vec<(f64, f64)> = if split_z {
            vec![(self.z0, 0.5 * (self.z0 + self.z1)), (0.5 * (self.z0 + self.z1), self.z1)]
        } else {
            vec![(self.z0, self.z1)]
        };
        let ps: Vec<(f64, f64)> = if split_p {
            vec![(self.p0, 0.5 * (self.p0 + self.p1)), (0.5 * (self.p0 + self.p1), self.p1)]
        } else {
            vec![(self.p0, self.p1)]
        };
        let mut out = Vec::with_capacity(4);
        for &(z0, z1) in &zs {
            for &(p0, p1) in &ps {
                out.push(Rect { z0, z1, p0, p1 });
            }
        }
        out
    }

    fn contains(&self, (z, p): (f64, f64)) -> bool {
        z >= self.z0 && z < self.z1 && p >= self.p0 && p < self.p1
    }
}

/// ∫ pdf over a rectangle of (cos θ, φ) (dω = d cos θ dφ) with 4 × 4 Gauss-Legendre points.
fn gauss(pdf: &dyn Fn(f64, f64) -> f64, r: Rect) -> f64 {
    let (dz, dp) = (r.z1 - r.z0, r.p1 - r.p0);
    let mut s = 0.0;
    for &(x, wx) in &GL4 {
        for &(y, wy) in &GL4 {
            s += wx * wy * pdf(r.z0 + x * dz, r.p0 + y * dp);
        }
    }
    s * dz * dp
}

/// Adaptive integration of the pdf over a cell (the result is in probability; `n` samples were drawn).
///
/// The samples only say where to look, never what the integral is: where they concentrate in one half
/// of the rectangle it zooms in on that half, so that a narrow lobe is not stepped over; a
/// rectangle whose integral disagrees with its sample count by more than 4 standard deviations is split
/// further (down to pieces holding 16 samples); elsewhere it halves the rectangle until 4 × 4 and
/// 4 × (4 × 4) Gauss-Legendre points agree within `tol`.
fn integrate(
    pdf: &dyn Fn(f64, f64) -> f64,
    r: Rect,
    pts: Vec<(f64, f64)>,
    zoom: u32,
    refine: u32,
    tol: f64,
    n: f64,
) -> f64 {
    const MAX_ZOOM: u32 = 48;
    const MAX_REFINE: u32 = 6;
    let children =
        |q: Rect, pts: &[(f64, f64)]| -> Vec<(f64, f64)> { pts.iter().copied().filter(|&x| q.contains(x)).collect() };
    let k = pts.len() as f64;
    if pts.len() > 16 && zoom < MAX_ZOOM {
        // An axis is split when more than three quarters of the samples sit in one half of it (a
        // concentration that a few outliers cannot hide), or when many samples fill the rectangle.
        let (zm, pm) = (0.5 * (r.z0 + r.z1), 0.5 * (r.p0 + r.p1));
        let low_z = pts.iter().filter(|x| x.0 < zm).count() as f64;
        let low_p = pts.iter().filter(|x| x.1 < pm).count() as f64;
        let lopsided = |low: f64| low.max(k - low) > 0.75 * k;
        let (mut split_z, mut split_p) = (lopsided(low_z), lopsided(low_p));
        if !split_z && !split_p && pts.len() > 256 {
            (split_z, split_p) = (true, true);
        }
        if split_z || split_p {
            return r
                .quarters(split_z, split_p)
                .into_iter()
                .map(|q| integrate(pdf, q, children(q, &pts), zoom + 1, refine, tol, n))
                .sum();
        }
    }
    let coarse = gauss(pdf, r);
    let quarters = r.quarters(true, true);
    let fine: f64 = quarters.iter().map(|&q| gauss(pdf, q)).sum();
    let converged = (fine - coarse).abs() <= tol || refine >= MAX_REFINE;
    let consistent = pts.len() <= 16 || zoom >= MAX_ZOOM || (n * fine - k).abs() <= 4.0 * k.max(n * fine).sqrt() + 2.0;
    if converged && consistent {
        return fine;
    }
    let (zoom, refine) = if converged { (zoom + 1, refine) } else { (zoom, refine + 1) };
    quarters.into_iter().map(|q| integrate(pdf, q, children(q, &pts), zoom, refine, 0.5 * tol, n)).sum()
}

/// The observed and expected counts of one χ² test, cell by cell (row-major in cos θ, then φ), and the
/// failed-sample cell.
#[derive(Clone, Debug)]
pub struct Chi2Tables {
    /// Cells in cos θ.
    pub n_cos: usize,
    /// Cells in φ.
    pub n_phi: usize,
    /// Observed counts.
    pub observed: Vec<f64>,
    /// Expected counts.
    pub expected: Vec<f64>,
    /// Failed samples: observed and expected.
    pub failed: (f64, f64),
}

/// The histogram of samples and the integrated pdf of a model for one outgoing direction.
pub fn chi2_tables(bsdf: &Bsdf, wo: Vec3, samples: u32, n_cos: usize, n_phi: usize, seed: u64) -> Chi2Tables {
    chi2_tables_of(|uc, u| bsdf.sample(wo, uc, u).map(|s| s.wi), |wi| bsdf.pdf(wo, wi), samples, n_cos, n_phi, seed)
}

/// [`chi2_tables`] for any sampler (uc, u) → wi and density wi → pdf on the upper hemisphere.
pub fn chi2_tables_of(
    sample: impl Fn(f32, Vec2) -> Option<Vec3>,
    pdf: impl Fn(Vec3) -> f32,
    samples: u32,
    n_cos: usize,
    n_phi: usize,
    seed: u64,
) -> Chi2Tables {
    let two_pi = 2.0 * PI;
    let mut observed = vec![0.0; n_cos * n_phi];
    let mut points: Vec<Vec<(f64, f64)>> = vec![Vec::new(); n_cos * n_phi];
    let mut failed = 0.0;
    for i in 0..u64::from(samples) {
        let (uc, u) = random_triple(seed, i);
        match sample(uc, u) {
            Some(wi) if wi.z > 0.0 => {
                let z = wi.z as f64;
                let mut p = (wi.y as f64).atan2(wi.x as f64);
                if p < 0.0 {
                    p += two_pi;
                }
                let zi = ((z * n_cos as f64) as usize).min(n_cos - 1);
                let pi = ((p / two_pi * n_phi as f64) as usize).min(n_phi - 1);
                observed[zi * n_phi + pi] += 1.0;
                points[zi * n_phi + pi].push((z, p));
            }
            _ => failed += 1.0,
        }
    }
    let density = |z: f64, p: f64| -> f64 {
        let r = (1.0 - z * z).max(0.0).sqrt();
        pdf(Vec3::new((r * p.cos()) as f32, (r * p.sin()) as f32, z as f32)) as f64
    };
    let n = f64::from(samples);
    let tol = 0.02 / n;
    let expected: Vec<f64> = points
        .into_iter()
        .enumerate()
        .map(|(k, pts)| {
            let (zi, pi) = (k / n_phi, k % n_phi);
            let r = Rect {
                z0: zi as f64 / n_cos as f64,
                z1: (zi + 1) as f64 / n_cos as f64,
                p0: pi as f64 / n_phi as f64 * two_pi,
                p1: (pi + 1) as f64 / n_phi as f64 * two_pi,
            };
            n * integrate(&density, r, pts, 0, 0, tol, n)
        })
        .collect();
    let total: f64 = expected.iter().sum();
    Chi2Tables { n_cos, n_phi, observed, expected, failed: (failed, (n - total).max(0.0)) }
}

/// The χ² statistic, degrees of freedom and p-value of tables, with Mitsuba's pooling of cells that
/// expect fewer than 5 samples. Err when a cell expecting nothing received samples.
pub fn chi2_statistic(t: &Chi2Tables) -> Result<(f64, usize, f64), String> {
    let mut cells: Vec<(f64, f64)> = t.observed.iter().copied().zip(t.expected.iter().copied()).collect();
    if let Some(&(obs, _)) = cells.iter().find(|&&(obs, exp)| exp <= 0.0 && obs > 0.0) {
        return Err(format!("{obs} samples fell in a cell whose pdf integrates to 0"));
    }
    // The failed-sample cell's expectation N (1 − ∫pdf) is a difference of integrals, zero up to
    // quadrature error: it is pooled like any small cell, never a hard failure.
    cells.push(t.failed);
    cells.sort_by(|a, b| a.1.total_cmp(&b.1));
    let (mut chi2, mut dof) = (0.0, 0usize);
    let (mut pool_obs, mut pool_exp) = (0.0, 0.0);
    for &(obs, exp) in &cells {
        if exp < 5.0 || (pool_exp > 0.0 && pool_exp < 5.0) {
            pool_obs += obs;
            pool_exp += exp;
        } else {
            chi2 += (obs - exp) * (obs - exp) / exp;
            dof += 1;
        }
    }
    if pool_exp > 0.0 {
        chi2 += (pool_obs - pool_exp) * (pool_obs - pool_exp) / pool_exp;
        dof += 1;
    }
    if dof <= 1 {
        return Ok((chi2, 0, 1.0));
    }
    let dof = dof - 1;
    let p = statrs::function::gamma::gamma_ur(dof as f64 / 2.0, chi2 / 2.0);
    Ok((chi2, dof, p))
}

/// The χ² test of a model with delta lobes only: its samples fall on a few directions, each drawn with
/// the probability that `sample` reports as its pdf (glass: F for the reflection, 1 − F for the
/// refraction), the rest failing; observed counts against N × those probabilities.
fn chi2_delta(c: &Case, wo: Vec3, seed: u64, config: &Config, per_test: f64) -> CheckResult {
    let n = config.chi2_samples;
    // (direction, probability, count)
    let mut lobes: Vec<(Vec3, f64, f64)> = Vec::new();
    let mut failed = 0.0;
    let mut problem = None;
    for i in 0..u64::from(n) {
        let (uc, u) = random_triple(seed, i);
        let Some(s) = c.bsdf.sample(wo, uc, u) else {
            failed += 1.0;
            continue;
        };
        let full = lobes.len() == 8;
        match lobes.iter_mut().find(|l| (l.0 - s.wi).length() < 1e-5) {
            Some(l) if (l.1 - f64::from(s.pdf)).abs() > 1e-6 => {
                problem.get_or_insert(format!("the direction {:?} is drawn with pdfs {} and {}", s.wi, l.1, s.pdf));
            }
            Some(l) => l.2 += 1.0,
            None if full => {
                problem.get_or_insert(format!("more than 8 directions drawn for a delta model, e.g. {:?}", s.wi));
            }
            None => lobes.push((s.wi, f64::from(s.pdf), 1.0)),
        }
    }
    let n = f64::from(n);
    let total: f64 = lobes.iter().map(|l| l.1).sum();
    if total > 1.0 + 1e-6 {
        problem.get_or_insert(format!("the lobes' probabilities add up to {total} > 1"));
    }
    let mut cells: Vec<(f64, f64)> = lobes.iter().map(|l| (l.2, n * l.1)).collect();
    cells.push((failed, n * (1.0 - total).max(0.0)));
    if let Some(&(obs, _)) = cells.iter().find(|&&(obs, exp)| exp <= 0.0 && obs > 0.0) {
        problem.get_or_insert(format!("{obs} samples where none are expected"));
    }
    let used: Vec<&(f64, f64)> = cells.iter().filter(|c| c.1 > 0.0).collect();
    let stat: f64 = used.iter().map(|&&(o, e)| (o - e) * (o - e) / e).sum();
    let dof = used.len().saturating_sub(1);
    let p = if dof == 0 { 1.0 } else { statrs::function::gamma::gamma_ur(dof as f64 / 2.0, stat / 2.0) };
    let (verdict, detail) = match problem {
        Some(e) => (Verdict::Fail, e),
        None => (
            pass_or_fail(p >= per_test),
            format!("{} delta directions, χ² = {stat:.2}, {dof} dof, p = {p:.3e}", lobes.len()),
        ),
    };
    result(c, Check::Chi2, Some(wo), verdict, p, per_test, detail)
}

fn chi2(c: &Case, wo: Vec3, seed: u64, config: &Config, per_test: f64) -> CheckResult {
    if c.bsdf.is_delta() {
        return chi2_delta(c, wo, seed ^ 0xc412, config, per_test);
    }
    let t = chi2_tables(&c.bsdf, wo, config.chi2_samples, config.chi2_cos_cells, config.chi2_phi_cells, seed ^ 0xc412);
    let (verdict, value, detail) = match chi2_statistic(&t) {
        Ok((stat, dof, p)) => (pass_or_fail(p >= per_test), p, format!("χ² = {stat:.1}, {dof} dof, p = {p:.3e}")),
        Err(e) => (Verdict::Fail, 0.0, e),
    };
    let mut detail = detail;
    if verdict == Verdict::Fail
        && let Some(dir) = &config.dump_dir
    {
        let file = dir.join(format!("{}-theta{:.0}.txt", sanitize(&c.name), theta_deg(wo)));
        if std::fs::create_dir_all(dir).is_ok() && std::fs::write(&file, dump(&c.name, wo, &t)).is_ok() {
            detail += &format!("; tables in {}", file.display());
        }
    }
    result(c, Check::Chi2, Some(wo), verdict, value, per_test, detail)
}

fn sanitize(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '.' || c == '-' { c } else { '_' }).collect()
}

/// The tables as text: observed, expected and (obs − exp)/√exp per cell, rows from cos θ = 0 up.
pub fn dump(name: &str, wo: Vec3, t: &Chi2Tables) -> String {
    let mut s = format!("χ² tables for {name}, wo = {wo:?}; rows: cos θ from 0 to 1; columns: φ from 0 to 2π\n");
    s += &format!("failed samples: observed {}, expected {:.2}\n", t.failed.0, t.failed.1);
    type Cell = fn(f64, f64) -> f64;
    let sections: [(&str, Cell); 3] = [
        ("observed", |o, _| o),
        ("expected", |_, e| e),
        ("(observed - expected) / sqrt(expected)", |o, e| if e > 0.0 { (o - e) / e.sqrt() } else { 0.0 }),
    ];
    for (title, f) in sections {
        s += &format!("\n{title}\n");
        for zi in 0..t.n_cos {
            let row: Vec<String> = (0..t.n_phi)
                .map(|pi| format!("{:9.2}", f(t.observed[zi * t.n_phi + pi], t.expected[zi * t.n_phi + pi])))
                .collect();
            s += &row.join(" ");
            s += "\n";
        }
    }
    s
}

/// The battery's standard cases: every model over a grid of parameters (roughness 0.05 … 1, white and
/// coloured, metalness 0 / 0.5 / 1), plus degenerate parameters (roughness 0, F0 = 0 and 1) checked
/// for finiteness and consistency only.
pub fn standard_cases() -> Vec<Case> {
    use super::*;
    let gold = Rgb::new(1.0, 0.85, 0.57);
    let colour = Rgb::new(0.9, 0.5, 0.2);
    let mut v = vec![
        Case::new("lambert white", Bsdf::Lambert(Lambert { reflectance: Rgb::ONE })).white(),
        Case::new("lambert colour", Bsdf::Lambert(Lambert { reflectance: colour })),
        Case::new("oren-nayar qualitative s=0.3", Bsdf::OrenNayar(OrenNayar::new(Rgb::ONE, 0.3))).white(),
        Case::new("oren-nayar qualitative s=1.0 colour", Bsdf::OrenNayar(OrenNayar::new(colour, 1.0))),
    ];
    for r in [0.05, 0.5, 1.0] {
        v.push(
            Case::new(format!("oren-nayar fujii r={r}"), Bsdf::Fujii(Fujii { reflectance: Rgb::ONE, roughness: r }))
                .white(),
        );
        v.push(
            Case::new(format!("oren-nayar eon r={r}"), Bsdf::Eon(Eon { reflectance: Rgb::ONE, roughness: r })).white(),
        );
    }
    v.push(Case::new("oren-nayar eon r=0.5 colour", Bsdf::Eon(Eon { reflectance: colour, roughness: 0.5 })));
    v.push(Case::new("oren-nayar eon r=0", Bsdf::Eon(Eon { reflectance: Rgb::ONE, roughness: 0.0 })).white());
    for form in [SpecularForm::Normalized, SpecularForm::Classic] {
        for s in [8.0, 64.0] {
            let p = Plastic { diffuse: Rgb::splat(0.5), specular: Rgb::splat(0.5), shininess: s, form };
            v.push(Case::new(format!("{} s={s}", Bsdf::Plastic(p).name()), Bsdf::Plastic(p)));
        }
    }
    for r in [0.05, 0.3, 1.0] {
        for m in [0.0, 0.5, 1.0] {
            let ct = CookTorrance::new(gold, r, gold, r, m, Geometry::Smith).with_multiscatter(true);
            v.push(Case::new(format!("cook-torrance gold r={r} m={m}"), Bsdf::CookTorrance(ct)));
        }
        let white = CookTorrance::new(Rgb::ONE, r, Rgb::ONE, r, 1.0, Geometry::Smith).with_multiscatter(true);
        v.push(Case::new(format!("cook-torrance F0=1 r={r} m=1"), Bsdf::CookTorrance(white)).white());
    }
    let seed = CookTorrance::new(gold, 0.3, gold, 0.3, 0.5, Geometry::Smith);
    v.push(Case::new("cook-torrance seed (single scattering) m=0.5", Bsdf::CookTorrance(seed)));
    let schlick = CookTorrance::new(Rgb::ONE, 0.3, Rgb::ONE, 0.6, 1.0, Geometry::SchlickGgx);
    v.push(Case::new("cook-torrance schlick-ggx F0=1 r=0.6", Bsdf::CookTorrance(schlick)).white());
    let au = fresnel::metal("gold").expect("gold is in the table");
    let au = Fresnel::Conductor { eta: au.eta, k: au.k };
    for r in [0.05, 0.5, 1.0] {
        v.push(Case::new(
            format!("conductor gold r={r}"),
            Bsdf::Conductor(Conductor::new(microfacet::Ggx::from_roughness(r), au, true)),
        ));
    }
    for r in [0.2, 1.0] {
        let c = Conductor::new(microfacet::Ggx::from_roughness(r), Fresnel::Schlick(Rgb::ONE), true);
        v.push(Case::new(format!("conductor F=1 r={r}"), Bsdf::Conductor(c)).white());
        let c = Conductor::new(microfacet::Ggx::from_roughness(r), Fresnel::Schlick(Rgb::ONE), false);
        v.push(Case::new(format!("conductor F=1 r={r} single scattering"), Bsdf::Conductor(c)).white());
    }
    let aniso = Conductor::new(microfacet::Ggx::from_roughness_xy(0.2, 0.7), au, true);
    v.push(Case::new("conductor gold anisotropic r=(0.2, 0.7)", Bsdf::Conductor(aniso)));
    let f82 =
        Conductor::new(microfacet::Ggx::from_roughness(0.4), Fresnel::f82_tint(colour, Rgb::new(1.0, 0.8, 0.6)), true);
    v.push(Case::new("conductor f82-tint r=0.4", Bsdf::Conductor(f82)));
    for r in [0.05, 0.5, 1.0] {
        for m in [0.0, 0.5, 1.0] {
            v.push(Case::new(
                format!("metal-rough colour r={r} m={m}"),
                Bsdf::MetalRough(MetalRough::new(colour, m, r, true)),
            ));
        }
        v.push(
            Case::new(
                format!("metal-rough white metal r={r}"),
                Bsdf::MetalRough(MetalRough::new(Rgb::ONE, 1.0, r, true)),
            )
            .white(),
        );
    }
    v.push(Case::new("metal-rough white r=0.5 m=0", Bsdf::MetalRough(MetalRough::new(Rgb::ONE, 0.0, 0.5, true))));
    v.push(Case::new(
        "metal-rough white metal r=1 single scattering",
        Bsdf::MetalRough(MetalRough::new(Rgb::ONE, 1.0, 1.0, false)),
    ));
    for r in [0.05, 0.5, 1.0] {
        v.push(
            Case::new(format!("rough-plastic white r={r}"), Bsdf::RoughPlastic(RoughPlastic::new(Rgb::ONE, r, 1.5)))
                .white(),
        );
    }
    v.push(Case::new("rough-plastic colour r=0.3", Bsdf::RoughPlastic(RoughPlastic::new(colour, 0.3, 1.5))));
    v.push(
        Case::new("rough-plastic white r=0.5 ior=2.5", Bsdf::RoughPlastic(RoughPlastic::new(Rgb::ONE, 0.5, 2.5)))
            .white(),
    );

    // Delta lobes: the mirror, and glass from both sides (ior 1.5: critical angle 41.8°).
    v.push(Case::new("mirror white", Bsdf::Mirror(Mirror { reflectance: Rgb::ONE })).white());
    v.push(Case::new("mirror colour", Bsdf::Mirror(Mirror { reflectance: colour })));
    for ior in [1.5, 1.33, 2.4] {
        let glass = Dielectric { ior, transmittance: Rgb::ONE };
        v.push(Case::new(format!("glass ior={ior}"), Bsdf::Dielectric(glass)).white());
    }
    let tinted = Dielectric { ior: 1.5, transmittance: Rgb::new(0.9, 0.6, 0.3) };
    v.push(Case::new("glass ior=1.5 tinted", Bsdf::Dielectric(tinted)));

    // Degenerate parameters: only the deterministic checks.
    let edge = [
        (
            "cook-torrance r=0 m=1",
            Bsdf::CookTorrance(CookTorrance::new(gold, 0.0, gold, 0.0, 1.0, Geometry::Smith).with_multiscatter(true)),
        ),
        (
            "cook-torrance F0=0 r=1 m=1",
            Bsdf::CookTorrance(
                CookTorrance::new(Rgb::ZERO, 1.0, Rgb::ZERO, 1.0, 1.0, Geometry::Smith).with_multiscatter(true),
            ),
        ),
        ("conductor gold r=0", Bsdf::Conductor(Conductor::new(microfacet::Ggx::from_roughness(0.0), au, true))),
        (
            "conductor F0=0 r=0.5",
            Bsdf::Conductor(Conductor::new(microfacet::Ggx::from_roughness(0.5), Fresnel::Schlick(Rgb::ZERO), true)),
        ),
        (
            "conductor F0=1 r=0",
            Bsdf::Conductor(Conductor::new(microfacet::Ggx::from_roughness(0.0), Fresnel::Schlick(Rgb::ONE), true)),
        ),
        ("metal-rough r=0 m=0.5", Bsdf::MetalRough(MetalRough::new(colour, 0.5, 0.0, true))),
        ("metal-rough black r=1 m=1", Bsdf::MetalRough(MetalRough::new(Rgb::ZERO, 1.0, 1.0, true))),
        ("rough-plastic r=0", Bsdf::RoughPlastic(RoughPlastic::new(colour, 0.0, 1.5))),
        ("rough-plastic ior=1 (no coat)", Bsdf::RoughPlastic(RoughPlastic::new(colour, 0.5, 1.0))),
        ("oren-nayar qualitative s=0 black", Bsdf::OrenNayar(OrenNayar::new(Rgb::ZERO, 0.0))),
        (
            "plastic classic s=1000",
            Bsdf::Plastic(Plastic {
                diffuse: Rgb::splat(0.5),
                specular: Rgb::splat(0.5),
                shininess: 1000.0,
                form: SpecularForm::Classic,
            }),
        ),
    ];
    v.extend(edge.into_iter().map(|(n, b)| Case::new(n, b).edge()));
    v
}

/// The white-parameter models of the albedo table in `docs/materials.md`.
pub fn albedo_table_cases() -> Vec<(String, Bsdf)> {
    use super::*;
    let w = Rgb::ONE;
    let ggx = microfacet::Ggx::from_roughness;
    let mut v: Vec<(String, Bsdf)> = vec![("lambert ρ=1".into(), Bsdf::Lambert(Lambert { reflectance: w }))];
    for s in [0.3, 1.0] {
        v.push((format!("oren-nayar qualitative σ={s}"), Bsdf::OrenNayar(OrenNayar::new(w, s))));
    }
    for r in [0.5, 1.0] {
        v.push((format!("oren-nayar fujii r={r}"), Bsdf::Fujii(Fujii { reflectance: w, roughness: r })));
        v.push((format!("oren-nayar eon r={r}"), Bsdf::Eon(Eon { reflectance: w, roughness: r })));
    }
    for form in [SpecularForm::Normalized, SpecularForm::Classic] {
        let p = Plastic { diffuse: Rgb::splat(0.5), specular: Rgb::splat(0.5), shininess: 32.0, form };
        v.push((format!("{} kd=ks=0.5 s=32", Bsdf::Plastic(p).name()), Bsdf::Plastic(p)));
    }
    v.push((
        "cook-torrance seed ρ=F0=1 σ=0.3 m=0.5".into(),
        Bsdf::CookTorrance(CookTorrance::new(w, 0.3, w, 0.3, 0.5, Geometry::Smith)),
    ));
    for r in [0.3, 1.0] {
        let ct = CookTorrance::new(w, r, w, r, 1.0, Geometry::Smith);
        v.push((format!("cook-torrance F0=1 r={r} m=1"), Bsdf::CookTorrance(ct)));
        v.push((format!("cook-torrance F0=1 r={r} m=1 multiscatter"), Bsdf::CookTorrance(ct.with_multiscatter(true))));
    }
    v.push((
        "cook-torrance schlick-ggx F0=1 r=1 m=1".into(),
        Bsdf::CookTorrance(CookTorrance::new(w, 1.0, w, 1.0, 1.0, Geometry::SchlickGgx)),
    ));
    for r in [0.3, 0.6, 1.0] {
        v.push((format!("conductor F=1 r={r}"), Bsdf::Conductor(Conductor::new(ggx(r), Fresnel::Schlick(w), false))));
        v.push((
            format!("conductor F=1 r={r} multiscatter"),
            Bsdf::Conductor(Conductor::new(ggx(r), Fresnel::Schlick(w), true)),
        ));
    }
    let aniso = microfacet::Ggx::from_roughness_xy(0.3, 1.0);
    v.push((
        "conductor F=1 r=(0.3, 1) multiscatter".into(),
        Bsdf::Conductor(Conductor::new(aniso, Fresnel::Schlick(w), true)),
    ));
    v.push(("metal-rough white metal r=1".into(), Bsdf::MetalRough(MetalRough::new(w, 1.0, 1.0, false))));
    v.push(("metal-rough white metal r=1 multiscatter".into(), Bsdf::MetalRough(MetalRough::new(w, 1.0, 1.0, true))));
    v.push(("metal-rough white dielectric r=0.5".into(), Bsdf::MetalRough(MetalRough::new(w, 0.0, 0.5, true))));
    for r in [0.3, 1.0] {
        v.push((format!("rough-plastic ρ=1 r={r}"), Bsdf::RoughPlastic(RoughPlastic::new(w, r, 1.5))));
    }
    v
}

/// A Markdown table of directional albedos (red channel, Monte Carlo with `samples` draws, ± one
/// standard error) of `cases` at θo = 0°, 30°, 60°, 75°, 85°, 89°.
pub fn albedo_table(cases: &[(String, Bsdf)], samples: u32, seed: u64) -> String {
    let thetas = [0.0f32, 30.0, 60.0, 75.0, 85.0, 89.0];
    let mut s = String::from("| model (white parameters) |");
    for t in thetas {
        s += &format!(" θo = {t}° |");
    }
    s += "\n|---|";
    s += &"---:|".repeat(thetas.len());
    s += "\n";
    let rows: Vec<String> = cases
        .par_iter()
        .map(|(name, b)| {
            let mut row = format!("| {name} |");
            for t in thetas {
                let wo = Vec3::new(t.to_radians().sin(), 0.0, t.to_radians().cos());
                let a = b.albedo(wo, samples, seed);
                row += &format!(" {:.4} ± {:.4} |", a.mean.x, a.std_error.x);
            }
            row
        })
        .collect();
    for r in rows {
        s += &r;
        s += "\n";
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{cosine_hemisphere_pdf, square_to_cosine_hemisphere};

    fn dump_dir() -> PathBuf {
        PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../target/bsdf-chi2"))
    }

    /// The battery's size in the test suite: `reflet brdf check`'s default for χ² (at 30 000 samples the
    /// adaptive quadrature misses the narrowest lobes, r = 0.05, and fails a correct model), a third of it
    /// for the albedo; `battery_of_the_test_size_fails_wrong_models` shows it still fails wrong models.
    fn test_config() -> Config {
        Config { chi2_samples: 100_000, albedo_samples: 30_000, ..Config::default() }
    }

    /// The per-test χ² threshold of the standard battery (Šidák over its χ² tests).
    fn standard_chi2_threshold() -> f64 {
        let tests: usize = standard_cases()
            .iter()
            .filter(|c| c.statistical)
            .map(|c| case_directions(c).iter().filter(|d| d.1 == Scope::All).count())
            .sum();
        1.0 - (1.0 - Config::default().significance).powf(1.0 / tests as f64)
    }

    /// The whole battery over every model. On failure the report's failures are printed and the χ²
    /// tables are in target/bsdf-chi2/.
    #[test]
    fn battery_passes_for_every_model() {
        let config = Config { dump_dir: Some(dump_dir()), ..test_config() };
        let start = std::time::Instant::now();
        let report = run(&standard_cases(), &config);
        let table = report.table();
        let _ = std::fs::create_dir_all(dump_dir());
        let _ = std::fs::write(dump_dir().join("report.txt"), &table);
        let failures: Vec<_> =
            report.failures().map(|r| format!("{} {:?} θo={:?}: {}", r.case, r.check, r.theta_o, r.detail)).collect();
        assert!(failures.is_empty(), "{} failures in {:?}:\n{}", failures.len(), start.elapsed(), failures.join("\n"));
        // The report hides nothing: the seed's non-conserving and non-reciprocal models are reported.
        assert!(report.results.iter().any(|r| r.verdict == Verdict::Reported && r.check == Check::Reciprocity));
        assert!(report.results.iter().any(|r| r.verdict == Verdict::Reported && r.check == Check::Albedo));
    }

    /// At the test suite's size the battery still fails models with the bugs microfacet code has: a pdf
    /// for the wrong roughness (0.33 where sampling used 0.3), a mixture pdf with the wrong lobe
    /// probabilities (½, ½ instead of the lobes' albedos), and energy compensation 0.3 % too bright.
    #[test]
    fn battery_of_the_test_size_fails_wrong_models() {
        use super::super::{CookTorrance, Fresnel, Geometry, microfacet::Ggx};
        let config = test_config();
        let threshold = standard_chi2_threshold();
        let p_of = |sample: &dyn Fn(f32, Vec2) -> Option<Vec3>, pdf: &dyn Fn(Vec3) -> f32| {
            let t = chi2_tables_of(sample, pdf, config.chi2_samples, config.chi2_cos_cells, config.chi2_phi_cells, 5);
            chi2_statistic(&t).map_or(0.0, |(_, _, p)| p)
        };
        for wo in [directions()[1], directions()[3]] {
            // Roughness: samples from r = 0.3, densities of r = 0.33.
            let right = Bsdf::Conductor(super::super::Conductor::new(
                Ggx::from_roughness(0.3),
                Fresnel::Schlick(Rgb::ONE),
                false,
            ));
            let wrong = Bsdf::Conductor(super::super::Conductor::new(
                Ggx::from_roughness(0.33),
                Fresnel::Schlick(Rgb::ONE),
                false,
            ));
            let sample = |uc: f32, u: Vec2| right.sample(wo, uc, u).map(|s| s.wi);
            assert!(
                p_of(&sample, &|wi: Vec3| right.pdf(wo, wi)) > threshold,
                "the right pdf fails at θo = {}",
                theta_deg(wo)
            );
            let p = p_of(&sample, &|wi: Vec3| wrong.pdf(wo, wi));
            assert!(p < threshold, "a 10 % roughness error passes at θo = {}: p = {p:.2e}", theta_deg(wo));
            // Lobe probabilities: Cook-Torrance at metalness 0.9 picks the GGX lobe 9 times in 10.
            let gold = Rgb::new(1.0, 0.85, 0.57);
            let ct = Bsdf::CookTorrance(CookTorrance::new(gold, 0.3, gold, 0.3, 0.9, Geometry::Smith));
            let ggx = Ggx::from_roughness(0.3);
            let half = |wi: Vec3| 0.5 * cosine_hemisphere_pdf(wi.z) + 0.5 * ggx.pdf_reflect(wo, wi);
            let p = p_of(&|uc: f32, u: Vec2| ct.sample(wo, uc, u).map(|s| s.wi), &half);
            assert!(p < threshold, "½-½ lobe probabilities pass at θo = {}: p = {p:.2e}", theta_deg(wo));
        }
        // Compensation 0.3 % too bright at F = 1 (F0 = 1.003 in Schlick's form), judged as white.
        let bright = Bsdf::Conductor(super::super::Conductor::new(
            Ggx::from_roughness(0.5),
            Fresnel::Schlick(Rgb::splat(1.003)),
            true,
        ));
        let report = run(&[Case::new("bright", bright).white()], &config);
        assert!(
            report.results.iter().any(|r| r.check == Check::Albedo && r.verdict == Verdict::Fail),
            "{}",
            report.table()
        );
    }

    /// The χ² test must reject a sampler whose pdf is wrong: cosine samples against a uniform pdf, and
    /// against a cosine pdf 3 % off in one half.
    #[test]
    fn chi2_rejects_a_wrong_pdf() {
        let sample = |_uc: f32, u: Vec2| Some(square_to_cosine_hemisphere(u));
        let ok = chi2_tables_of(sample, |wi| cosine_hemisphere_pdf(wi.z), 50_000, 15, 31, 3);
        let (_, _, p) = chi2_statistic(&ok).unwrap();
        assert!(p > 1e-3, "the right pdf was rejected: p = {p}");
        let uniform = chi2_tables_of(sample, |_| 1.0 / (2.0 * std::f32::consts::PI), 50_000, 15, 31, 3);
        let (_, _, p) = chi2_statistic(&uniform).unwrap();
        assert!(p < 1e-10, "a uniform pdf was accepted: p = {p}");
        let skewed = |wi: Vec3| cosine_hemisphere_pdf(wi.z) * if wi.y > 0.0 { 1.03 } else { 0.97 };
        let bad = chi2_tables_of(sample, skewed, 200_000, 15, 31, 3);
        let (_, _, p) = chi2_statistic(&bad).unwrap();
        assert!(p < 1e-4, "a 3 % error was accepted: p = {p}");
    }

    /// A narrow lobe (GGX at α = 0.0025 seen at normal incidence) is integrated to its full mass.
    #[test]
    fn narrow_lobes_are_integrated() {
        let b = Bsdf::Conductor(super::super::Conductor::new(
            super::super::microfacet::Ggx::from_roughness(0.05),
            super::super::Fresnel::Schlick(Rgb::ONE),
            false,
        ));
        let t = chi2_tables(&b, Vec3::Z, 20_000, 15, 31, 1);
        let total: f64 = t.expected.iter().sum::<f64>() / 20_000.0;
        assert!((total - 1.0).abs() < 1e-3, "∫pdf = {total}");
    }

    #[test]
    fn pooling_and_p_value_by_hand() {
        // Two cells of 50 / 50 observed against 40 / 60 expected, and one empty cell expecting 1 that is
        // pooled with the failed-sample cell (0 / 0) and then with the next (pool needs ≥ 5): χ² =
        // 100/40 + 100/60 + ... computed below by the same rule.
        let t = Chi2Tables {
            n_cos: 1,
            n_phi: 3,
            observed: vec![50.0, 50.0, 0.0],
            expected: vec![40.0, 59.0, 1.0],
            failed: (0.0, 0.0),
        };
        let (chi2, dof, p) = chi2_statistic(&t).unwrap();
        // Sorted by expectation: failed (0, 0), (0, 1) pooled; pool < 5 so (50, 40) joins it: pool (50, 41);
        // then (50, 59) alone. χ² = 81/41 + 81/59, 2 cells → 1 dof.
        let expected = 81.0 / 41.0 + 81.0 / 59.0;
        assert!((chi2 - expected).abs() < 1e-9 && dof == 1, "{chi2} {dof}");
        // Q(1/2, x/2) = erfc(√(x/2)).
        let q = statrs::function::erf::erfc((expected / 2.0).sqrt());
        assert!((p - q).abs() < 1e-9);
        // A sample in a cell of zero expectation is an error.
        let t = Chi2Tables { n_cos: 1, n_phi: 1, observed: vec![3.0], expected: vec![0.0], failed: (0.0, 0.0) };
        assert!(chi2_statistic(&t).is_err());
    }

    /// Prints the albedo table of `docs/materials.md` (and writes it to target/bsdf-albedo.md).
    #[test]
    #[ignore]
    fn albedo_table_for_the_docs() {
        let t = albedo_table(&albedo_table_cases(), 400_000, 11);
        println!("{t}");
        let _ = std::fs::write(concat!(env!("CARGO_MANIFEST_DIR"), "/../../target/bsdf-albedo.md"), &t);
    }

    /// The battery is not a rubber stamp: a normalised Phong plastic with kd + ks = 2 (outside its
    /// energy-conserving range) fails the albedo check, and the classic form's non-reciprocity and
    /// excess energy are reported.
    #[test]
    fn battery_flags_what_is_wrong() {
        let hot = super::super::Plastic {
            diffuse: Rgb::ONE,
            specular: Rgb::ONE,
            shininess: 16.0,
            form: super::super::SpecularForm::Normalized,
        };
        let classic = super::super::Plastic { form: super::super::SpecularForm::Classic, ..hot };
        let config = Config { chi2_samples: 20_000, albedo_samples: 20_000, ..Config::default() };
        let report =
            run(&[Case::new("hot", Bsdf::Plastic(hot)), Case::new("classic", Bsdf::Plastic(classic))], &config);
        let verdict = |case: &str, check: Check| -> Vec<Verdict> {
            report.results.iter().filter(|r| r.case == case && r.check == check).map(|r| r.verdict).collect()
        };
        assert!(verdict("hot", Check::Albedo).contains(&Verdict::Fail));
        assert_eq!(verdict("hot", Check::Reciprocity), vec![Verdict::Pass]);
        assert_eq!(verdict("classic", Check::Reciprocity), vec![Verdict::Reported]);
        assert!(verdict("classic", Check::Albedo).iter().all(|v| *v == Verdict::Reported));
        assert!(verdict("hot", Check::Chi2).iter().all(|v| *v == Verdict::Pass));
        assert!(!report.passed());
        // The report is JSON for a command-line tool.
        let json = serde_json::to_string(&report).unwrap();
        assert!(json.contains("\"check\":\"albedo\"") && json.contains("\"verdict\":\"reported\""));
    }

    #[test]
    fn albedo_sigmas_are_the_normal_quantiles() {
        // One test at α = 0.0027 two-sided is 3 σ; 300 tests at α = 0.01: per test 3.35e-5, z = 4.15.
        assert!((albedo_sigmas(1, 0.0027) - 3.0).abs() < 1e-3);
        assert!((albedo_sigmas(300, 0.01) - 4.148).abs() < 5e-3, "{}", albedo_sigmas(300, 0.01));
        assert_eq!(albedo_sigmas(1, 0.5), 3.0);
    }

    #[test]
    fn lambert_albedo_is_rho_exactly() {
        let rho = Rgb::new(0.8, 0.5, 0.2);
        let b = Bsdf::Lambert(super::super::Lambert { reflectance: rho });
        let a = b.albedo(directions()[2], 10_000, 1);
        assert!((a.mean - rho).abs().max_element() < 1e-5, "{:?}", a);
    }

    #[test]
    fn eon_monte_carlo_albedo_matches_the_closed_form() {
        for (rho, r) in [(Rgb::ONE, 1.0), (Rgb::new(0.9, 0.5, 0.2), 0.5)] {
            let eon = super::super::Eon { reflectance: rho, roughness: r };
            for wo in directions() {
                let a = Bsdf::Eon(eon).albedo(wo, 100_000, 5);
                let closed = eon.albedo(wo.z);
                for k in 0..3 {
                    assert!((a.mean[k] - closed[k]).abs() <= 3.0 * a.std_error[k] + 1e-5, "{:?} vs {closed}", a);
                }
            }
        }
    }
}
