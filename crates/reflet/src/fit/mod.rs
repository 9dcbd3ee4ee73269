//! Fitting an analytic model's parameters to a target BRDF — measured data or another model.
//!
//! The fit minimises, by Levenberg-Marquardt (Moré 1978's MINPACK algorithm, the `levenberg-marquardt`
//! crate), the sum over stratified direction pairs ([`pairs`]) and the three channels of
//!
//! r = g(f_target cos θi) − g(f_model cos θi),  g(x) = ln(1 + x) (the default, [`Loss::Log`]) or x.
//!
//! The cosine weighs each configuration by the light it carries onto the surface (Ngan et al. 2005 fit
//! the MERL set with f cos θi); the logarithm compresses the highlight, whose values run four decades
//! above the diffuse body's, so that a squared error does not spend the whole fit on the peak (Löw et
//! al. 2012's log-compressed metric). The parameters live in their ranges by [`params`]' transform;
//! the Jacobian is by central differences. The direction pairs and every step are deterministic.
//!
//! A run ends converged (the relative reduction of the loss, the step or the gradient fell below the
//! tolerances) or not (the evaluation budget ran out, the model gave non-finite values, or the run was
//! cancelled): [`FitOutcome::converged`] and [`FitOutcome::stopped`] say which, and why.

pub mod pairs;
pub mod params;

use crate::bsdf::Bsdf;
use crate::color::Rgb;
use crate::scene::build;
use crate::scene::desc::MaterialDesc;
use crate::scene::error::FieldPath;
use glam::Vec3;
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt, TerminationReason};
use nalgebra::{DMatrix, DVector, Dyn, Owned};
use pairs::Pair;
use params::Param;
use rayon::prelude::*;
use std::cell::{Cell, RefCell};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// How residuals compare values.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Loss {
    /// ln(1 + f cos θi): the highlight compressed (default).
    #[default]
    Log,
    /// f cos θi: Ngan et al.'s cosine-weighted L2, dominated by the highlight.
    Linear,
}

impl Loss {
    #[inline]
    fn compress(self, x: f64) -> f64 {
        match self {
            Loss::Log => x.ln_1p(),
            Loss::Linear => x,
        }
    }
}

/// Settings of a fit.
#[derive(Clone, Debug, PartialEq)]
pub struct FitSettings {
    /// The residual.
    pub loss: Loss,
    /// The stratification grid (u, θd, φd) of the direction pairs.
    pub grid: [usize; 3],
    /// Directions farther than this from the normal are left out, degrees (Ngan et al. left out 80°+).
    pub max_theta_deg: f32,
    /// The seed of the pairs' jitter.
    pub seed: u64,
    /// The largest number of loss evaluations (each Jacobian costs 2 per variable).
    pub max_evaluations: usize,
    /// Relative tolerance on the loss's reduction and on the step.
    pub tolerance: f64,
}

impl Default for FitSettings {
    fn default() -> Self {
        FitSettings {
            loss: Loss::Log,
            grid: [48, 32, 32],
            max_theta_deg: 80.0,
            seed: 1,
            max_evaluations: 3000,
            tolerance: 1e-10,
        }
    }
}

/// Progress of a fit: evaluations so far and the loss at the latest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitProgress {
    /// Loss evaluations so far.
    pub evaluations: usize,
    /// The loss (mean squared residual) of the latest evaluation.
    pub loss: f64,
}

/// A fitted parameter.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FittedParam {
    /// The field's name.
    pub name: String,
    /// The start (one value, or three for a colour).
    pub start: Vec<f64>,
    /// The fitted value.
    pub value: Vec<f64>,
    /// Whether the fitted value sits within 0.1 % of the range at a bound (the model wanted beyond it).
    pub at_bound: bool,
}

/// The directional albedo of the fit and the target at one θo.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct AlbedoComparison {
    /// θo, degrees.
    pub theta_o_deg: f32,
    /// The target's albedo, RGB.
    pub target: [f32; 3],
    /// The fitted model's, RGB.
    pub model: [f32; 3],
    /// (model − target)/target per channel.
    pub relative_error: [f32; 3],
}

/// What a fit found.
#[derive(Clone, Debug)]
pub struct FitOutcome {
    /// The fitted model's description.
    pub desc: MaterialDesc,
    /// The fitted model.
    pub bsdf: Bsdf,
    /// The free parameters, start and end.
    pub params: Vec<FittedParam>,
    /// Whether the run met its tolerances.
    pub converged: bool,
    /// Why it stopped, in a sentence.
    pub stopped: String,
    /// The loss at the start and at the end (mean squared residual).
    pub loss_start: f64,
    /// The loss at the fitted parameters.
    pub loss: f64,
    /// √(mean over pairs and channels of (f_target cos θi − f_model cos θi)²), sr⁻¹.
    pub rmse_cosine: f64,
    /// Directional albedo of both at θo = 0°, 30°, 60°, 75°.
    pub albedo: Vec<AlbedoComparison>,
    /// The direction pairs used.
    pub pairs: usize,
    /// Loss evaluations made.
    pub evaluations: usize,
    /// Wall time, seconds.
    pub seconds: f64,
}

/// Why a fit could not start.
#[derive(Clone, Debug, PartialEq)]
pub struct FitError {
    /// What is wrong.
    pub message: String,
    /// What to do.
    pub help: String,
}

impl std::fmt::Display for FitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} (help: {})", self.message, self.help)
    }
}

/// The model of `desc` with the variables `y`.
fn model_at(desc: &MaterialDesc, params: &[Param], y: &[f64]) -> Result<(MaterialDesc, Bsdf), String> {
    let fitted = params::apply(desc, params, &params::values(params, y))?;
    let bsdf = build::material(&FieldPath::key("model"), &fitted).map_err(|e| format!("{}: {}", e.path, e.message))?;
    Ok((fitted, bsdf))
}

/// The Levenberg-Marquardt problem: residuals of the model at the variables `y` against the target.
struct Problem<'a> {
    desc: &'a MaterialDesc,
    params: &'a [Param],
    pairs: &'a [Pair],
    /// g(f_target cos θi) per pair and channel.
    target: &'a [f64],
    loss: Loss,
    y: DVector<f64>,
    cancel: &'a AtomicBool,
    evaluations: Cell<usize>,
    last_loss: Cell<f64>,
    progress: &'a (dyn Fn(FitProgress) + Sync),
    failure: RefCell<Option<String>>,
    /// The evaluation budget.
    budget: usize,
    /// The lowest loss met at the optimiser's own points (not the Jacobian's), and where.
    best: RefCell<(f64, Vec<f64>)>,
}

impl Problem<'_> {
    fn residuals_at(&self, y: &[f64]) -> Option<Vec<f64>> {
        if self.cancel.load(Ordering::Relaxed) {
            *self.failure.borrow_mut() = Some("cancelled".into());
            return None;
        }
        if self.evaluations.get() >= self.budget {
            *self.failure.borrow_mut() = Some("budget".into());
            return None;
        }
        let (_, bsdf) = match model_at(self.desc, self.params, y) {
            Ok(m) => m,
            Err(e) => {
                *self.failure.borrow_mut() = Some(format!("the model does not build: {e}"));
                return None;
            }
        };
        let scale = 1.0 / (self.target.len() as f64).sqrt();
        let model = model_values(&bsdf, self.pairs, self.loss);
        let r: Vec<f64> = self.target.iter().zip(&model).map(|(t, m)| (t - m) * scale).collect();
        let n = self.evaluations.get() + 1;
        self.evaluations.set(n);
        let loss = r.iter().map(|x| x * x).sum::<f64>();
        self.last_loss.set(loss);
        (self.progress)(FitProgress { evaluations: n, loss });
        Some(r)
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, y: &DVector<f64>) {
        self.y.copy_from(y);
    }

    fn params(&self) -> DVector<f64> {
        self.y.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        let r = self.residuals_at(self.y.as_slice())?;
        let loss = self.last_loss.get();
        let mut best = self.best.borrow_mut();
        if loss < best.0 {
            *best = (loss, self.y.as_slice().to_vec());
        }
        Some(DVector::from_vec(r))
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        // Central differences in the unbounded variables.
        const STEP: f64 = 1e-3;
        let (m, n) = (self.target.len(), self.y.len());
        let mut j = DMatrix::zeros(m, n);
        for k in 0..n {
            let mut plus = self.y.as_slice().to_vec();
            let mut minus = plus.clone();
            plus[k] += STEP;
            minus[k] -= STEP;
            let (rp, rm) = (self.residuals_at(&plus)?, self.residuals_at(&minus)?);
            for (row, (a, b)) in rp.iter().zip(&rm).enumerate() {
                j[(row, k)] = (a - b) / (2.0 * STEP);
            }
        }
        Some(j)
    }
}

/// g(f cos θi) of `bsdf` at every pair, three channels each.
fn model_values(bsdf: &Bsdf, pairs: &[Pair], loss: Loss) -> Vec<f64> {
    pairs
        .par_chunks(1024)
        .flat_map_iter(|chunk| {
            chunk.iter().flat_map(|p| {
                let f = bsdf.eval(p.wo, p.wi) * p.wi.z;
                [f.x, f.y, f.z].map(|c| loss.compress(f64::from(c)))
            })
        })
        .collect()
}

/// Fits the free parameters of `model` (its type, its settings and its start; `fixed` names the fields
/// kept at their given values) to `target`. `progress` hears of every loss evaluation; setting `cancel`
/// stops the run at the next, which then reports the best parameters so far.
pub fn fit(
    target: &Bsdf,
    model: &MaterialDesc,
    fixed: &[String],
    settings: &FitSettings,
    progress: &(dyn Fn(FitProgress) + Sync),
    cancel: &AtomicBool,
) -> Result<FitOutcome, FitError> {
    let started = Instant::now();
    let params = params::free_params(model, fixed).map_err(|e| FitError { message: e.message, help: e.help })?;
    if target.is_delta() {
        return Err(FitError {
            message: format!("the target `{}` is a delta BSDF: it has no values to fit", target.name()),
            help: "fit to a measured material or a model with roughness".into(),
        });
    }
    let [nh, nd, np] = settings.grid;
    let pairs = pairs::stratified(nh, nd, np, settings.max_theta_deg.to_radians(), settings.seed);
    if pairs.is_empty() {
        return Err(FitError {
            message: "no direction pair within the angle".into(),
            help: "raise --max-theta or the grid".into(),
        });
    }
    let target_values = model_values(target, &pairs, settings.loss);
    if target_values.iter().all(|&v| v == 0.0) {
        return Err(FitError {
            message: "the target reflects nothing at the fit's directions".into(),
            help: "check the target material (a measured file without data?)".into(),
        });
    }
    let y0 = params::start(&params);
    model_at(model, &params, &y0).map_err(|e| FitError {
        message: format!("the start does not build: {e}"),
        help: "give a start within the parameters' ranges".into(),
    })?;
    let problem = Problem {
        desc: model,
        params: &params,
        pairs: &pairs,
        target: &target_values,
        loss: settings.loss,
        y: DVector::from_vec(y0.clone()),
        cancel,
        evaluations: Cell::new(0),
        last_loss: Cell::new(f64::NAN),
        progress,
        failure: RefCell::new(None),
        budget: settings.max_evaluations.max(1),
        best: RefCell::new((f64::INFINITY, y0.clone())),
    };
    let loss_start = problem.residuals_at(&y0).map_or(f64::NAN, |r| r.iter().map(|x| x * x).sum());
    // The budget is counted here, in every evaluation, the Jacobian's included; the crate's own
    // limit (patience × (n + 1) of its evaluations) is set above it.
    let lm = LevenbergMarquardt::new()
        .with_ftol(settings.tolerance)
        .with_xtol(settings.tolerance)
        .with_gtol(settings.tolerance)
        .with_patience(settings.max_evaluations.max(1));
    let (problem, report) = lm.minimize(problem);
    let evaluations = problem.evaluations.get();
    let failure = problem.failure.borrow().clone();
    let y: Vec<f64> = problem.best.borrow().1.clone();
    let (desc, bsdf) = model_at(model, &params, &y)
        .or_else(|_| model_at(model, &params, &y0))
        .map_err(|e| FitError { message: format!("the fitted model does not build: {e}"), help: String::new() })?;
    let (converged, stopped) = termination(&report.termination, failure, evaluations);
    let fitted = params::values(&params, &y);
    let params_out = params
        .iter()
        .zip(&fitted)
        .map(|(p, v)| {
            let tol = 1e-3 * (p.hi - p.lo);
            FittedParam {
                name: p.name.clone(),
                start: p.start.clone(),
                value: v.clone(),
                at_bound: v.iter().any(|&x| x - p.lo < tol || p.hi - x < tol),
            }
        })
        .collect();
    let loss = {
        let m = model_values(&bsdf, &pairs, settings.loss);
        target_values.iter().zip(&m).map(|(t, m)| (t - m) * (t - m)).sum::<f64>() / target_values.len() as f64
    };
    Ok(FitOutcome {
        desc,
        params: params_out,
        converged,
        stopped,
        loss_start,
        loss,
        rmse_cosine: rmse_cosine(target, &bsdf, &pairs),
        albedo: albedo_comparison(target, &bsdf),
        pairs: pairs.len(),
        evaluations,
        seconds: started.elapsed().as_secs_f64(),
        bsdf,
    })
}

/// Whether a run converged, and why it stopped, for a person.
fn termination(t: &TerminationReason, failure: Option<String>, evaluations: usize) -> (bool, String) {
    match t {
        TerminationReason::Converged { ftol, xtol } => (
            true,
            match (ftol, xtol) {
                (true, true) => "converged: the loss and the parameters stopped changing",
                (true, false) => "converged: the loss stopped falling",
                _ => "converged: the parameters stopped changing",
            }
            .to_owned(),
        ),
        TerminationReason::Orthogonal => (true, "converged: the gradient vanished".into()),
        TerminationReason::ResidualsZero => (true, "converged: the model matches the target exactly".into()),
        // The tolerance is finer than floating point resolves at this point: as good as it gets.
        TerminationReason::NoImprovementPossible(what) => {
            (true, format!("converged: no further improvement is possible in floating point ({what})"))
        }
        TerminationReason::LostPatience => (
            false,
            format!(
                "did not converge: stopped after {evaluations} evaluations with the loss still falling \
                 (raise --max-evaluations, start nearer, or --fix parameters the target does not determine)"
            ),
        ),
        TerminationReason::User(_) => match failure.as_deref() {
            Some("cancelled") => (false, "did not converge: cancelled".into()),
            Some("budget") => (
                false,
                format!(
                    "did not converge: stopped after {evaluations} evaluations, the budget, with the loss still \
                     falling (raise --max-evaluations, start nearer, or --fix parameters the target does not determine)"
                ),
            ),
            Some(f) => (false, format!("did not converge: {f}")),
            None => (false, "did not converge: stopped".into()),
        },
        TerminationReason::Numerical(what) => {
            (false, format!("did not converge: the model gave non-finite values ({what}); try another start"))
        }
        other => (false, format!("did not converge: {other:?}")),
    }
}

/// Ngan et al.'s metric: the root mean square of f cos θi's difference.
fn rmse_cosine(target: &Bsdf, model: &Bsdf, pairs: &[Pair]) -> f64 {
    // Sums of fixed chunks, added in order: the same bits whatever the number of threads.
    let sums: Vec<f64> = pairs
        .par_chunks(1024)
        .map(|chunk| {
            chunk
                .iter()
                .map(|p| {
                    let d = (target.eval(p.wo, p.wi) - model.eval(p.wo, p.wi)) * p.wi.z;
                    f64::from(d.length_squared())
                })
                .sum::<f64>()
        })
        .collect();
    let sum: f64 = sums.iter().sum();
    (sum / (3 * pairs.len()) as f64).sqrt()
}

/// The angles of [`FitOutcome::albedo`], degrees.
pub const ALBEDO_ANGLES: [f32; 4] = [0.0, 30.0, 60.0, 75.0];

fn albedo_comparison(target: &Bsdf, model: &Bsdf) -> Vec<AlbedoComparison> {
    ALBEDO_ANGLES
        .iter()
        .map(|&t| {
            let wo = Vec3::new(t.to_radians().sin(), 0.0, t.to_radians().cos());
            let a = target.albedo(wo, 1 << 16, 17).mean;
            let b = model.albedo(wo, 1 << 16, 17).mean;
            let rel = |x: f32, y: f32| if y > 0.0 { (x - y) / y } else { 0.0 };
            AlbedoComparison {
                theta_o_deg: t,
                target: a.to_array(),
                model: b.to_array(),
                relative_error: [rel(b.x, a.x), rel(b.y, a.y), rel(b.z, a.z)],
            }
        })
        .collect()
}

/// The fitted material as the body of a TOML inline table, ready for `-m` or a scene's
/// `[materials.NAME]` (numbers to 4 significant digits).
pub fn toml_line(desc: &MaterialDesc) -> String {
    let json = serde_json::to_value(desc).unwrap_or_default();
    let Some(object) = json.as_object() else { return String::new() };
    let value = |v: &serde_json::Value| -> String {
        match v {
            serde_json::Value::Number(n) => short(n.as_f64().unwrap_or(0.0)),
            serde_json::Value::Array(a) => {
                format!("[{}]", a.iter().map(|x| short(x.as_f64().unwrap_or(0.0))).collect::<Vec<_>>().join(", "))
            }
            other => other.to_string(),
        }
    };
    // `type` first, then the fields in the description's order.
    let mut parts = vec![format!("type = {}", object.get("type").map_or("\"?\"".into(), |t| t.to_string()))];
    parts.extend(object.iter().filter(|(k, _)| *k != "type").map(|(k, v)| format!("{k} = {}", value(v))));
    parts.join(", ")
}

/// A number to 4 significant digits, without trailing zeros.
fn short(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let digits = (3 - x.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{x:.digits$}");
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_owned() } else { s }
}

/// `Rgb` as `[f64; 3]`, for comparisons.
pub fn rgb64(c: Rgb) -> [f64; 3] {
    [f64::from(c.x), f64::from(c.y), f64::from(c.z)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bsdf::measured::{HalfDiffTable, Measured};
    use crate::scene::load::inline_material;

    fn quick() -> FitSettings {
        FitSettings { grid: [24, 16, 16], ..FitSettings::default() }
    }

    fn run(target: &Bsdf, model: &str, fixed: &[&str], settings: &FitSettings) -> FitOutcome {
        let (desc, _) = inline_material("model", model).unwrap();
        let fixed: Vec<String> = fixed.iter().map(|s| s.to_string()).collect();
        fit(target, &desc, &fixed, settings, &|_| {}, &AtomicBool::new(false)).unwrap()
    }

    /// The true values of each parameter of `truth`, by the names the fit gives them.
    fn check_recovered(o: &FitOutcome, truth: &MaterialDesc, what: &str) {
        let t = serde_json::to_value(truth).unwrap();
        assert!(o.converged, "{what}: {}", o.stopped);
        for p in &o.params {
            let want: Vec<f64> = match &t[&p.name] {
                serde_json::Value::Number(n) => vec![n.as_f64().unwrap()],
                serde_json::Value::Array(a) => a.iter().map(|x| x.as_f64().unwrap()).collect(),
                other => panic!("{what}: {} is {other}", p.name),
            };
            for (got, want) in p.value.iter().zip(&want) {
                assert!(
                    (got - want).abs() <= 0.02 * want.abs(),
                    "{what}: {} = {:?}, truth {want:?} ({})",
                    p.name,
                    p.value,
                    o.stopped
                );
            }
        }
    }

    /// Every model's parameters come back within 2 % from the default start, the target made from the
    /// same model with other values.
    #[test]
    fn synthetic_targets_are_recovered_from_the_default_start() {
        for (model, truth) in [
            (r#"type = "lambert""#, r#"type = "lambert", reflectance = [0.8, 0.4, 0.2]"#),
            (
                r#"type = "oren-nayar", model = "eon""#,
                r#"type = "oren-nayar", model = "eon", reflectance = [0.7, 0.5, 0.3], roughness = 0.8"#,
            ),
            (
                r#"type = "plastic""#,
                r#"type = "plastic", diffuse = [0.5, 0.3, 0.2], specular = [0.2, 0.2, 0.25], shininess = 90"#,
            ),
            (
                r#"type = "conductor", base_color = 0.5"#,
                r#"type = "conductor", base_color = [0.9, 0.6, 0.4], specular_color = [0.95, 0.85, 0.7], roughness = 0.35"#,
            ),
            (
                r#"type = "metal-rough""#,
                r#"type = "metal-rough", base_color = [0.7, 0.5, 0.3], metallic = 0.7, roughness = 0.45"#,
            ),
            (
                r#"type = "rough-plastic""#,
                r#"type = "rough-plastic", diffuse = [0.6, 0.3, 0.2], roughness = 0.25, ior = 1.6"#,
            ),
            (
                r#"type = "cook-torrance""#,
                r#"type = "cook-torrance", diffuse = [0.6, 0.4, 0.3], specular = [0.9, 0.7, 0.5], roughness = 0.4, metalness = 0.6"#,
            ),
        ] {
            let (truth_desc, target) = inline_material("truth", truth).unwrap();
            let o = run(&target, model, &[], &quick());
            check_recovered(&o, &truth_desc, truth);
        }
    }

    /// The other parameter sets the models offer (docs/measured.md's table): each variant's parameters
    /// come back within 2 % too, from the default start (the model strings name only the variant, with
    /// the default starts' values).
    #[test]
    fn every_variant_of_the_models_is_recovered_from_the_default_start() {
        for (model, truth) in [
            (r#"type = "oren-nayar""#, r#"type = "oren-nayar", reflectance = [0.6, 0.4, 0.3], sigma = 0.5"#),
            (
                r#"type = "oren-nayar", model = "fujii""#,
                r#"type = "oren-nayar", model = "fujii", reflectance = [0.5, 0.6, 0.3], roughness = 0.7"#,
            ),
            (
                r#"type = "plastic", specular_form = "classic""#,
                r#"type = "plastic", specular_form = "classic", diffuse = [0.4, 0.3, 0.2], specular = [0.1, 0.15, 0.2], shininess = 40"#,
            ),
            (
                r#"type = "cook-torrance", diffuse_sigma = 0.3"#,
                r#"type = "cook-torrance", diffuse = [0.6, 0.4, 0.3], specular = [0.9, 0.7, 0.5], roughness = 0.4, metalness = 0.4, diffuse_sigma = 0.8"#,
            ),
            (r#"type = "conductor", metal = "gold""#, r#"type = "conductor", metal = "gold", roughness = 0.27"#),
            (
                r#"type = "conductor", base_color = 0.5, roughness_u = 0.3, roughness_v = 0.3"#,
                r#"type = "conductor", base_color = [0.9, 0.6, 0.4], specular_color = [0.95, 0.85, 0.7], roughness_u = 0.2, roughness_v = 0.5"#,
            ),
            (
                r#"type = "conductor", eta = [1, 1, 1], k = [3, 3, 3]"#,
                r#"type = "conductor", eta = [0.2, 0.9, 1.1], k = [3.9, 2.5, 2.2], roughness = 0.35"#,
            ),
        ] {
            let (truth_desc, target) = inline_material("truth", truth).unwrap();
            let o = run(&target, model, &[], &quick());
            check_recovered(&o, &truth_desc, truth);
        }
    }

    /// A student's question: which GGX roughness matches Phong s = 64? The answer is deterministic.
    #[test]
    fn fits_are_deterministic_and_answer_across_models() {
        let (_, phong) = inline_material(
            "t",
            r#"type = "plastic", diffuse = 0, specular = 1, shininess = 64, specular_form = "normalized""#,
        )
        .unwrap();
        let a = run(&phong, r#"type = "conductor", base_color = 0.5"#, &["specular_color"], &quick());
        let b = run(&phong, r#"type = "conductor", base_color = 0.5"#, &["specular_color"], &quick());
        assert_eq!(a.params, b.params);
        assert!(a.converged, "{}", a.stopped);
        let r = a.params.iter().find(|p| p.name == "roughness").unwrap().value[0];
        // Blinn-Phong's s ≈ 2/α² − 2 relates to a half-vector lobe; a mirror-direction Phong lobe is
        // about 4 times narrower in the half vector: α ≈ √(2/(4s + 2)) ≈ 0.088, r = √α ≈ 0.3.
        assert!((0.2..0.4).contains(&r), "roughness {r}");
    }

    /// The same fit on one thread and on three gives the same bits: parameters, losses, metrics.
    #[test]
    fn fits_do_not_depend_on_the_number_of_threads() {
        let (_, target) = inline_material("t", r#"type = "conductor", metal = "gold", roughness = 0.2"#).unwrap();
        let on = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| run(&target, r#"type = "metal-rough""#, &[], &quick()))
        };
        let (a, b) = (on(1), on(3));
        assert_eq!(a.params, b.params);
        assert_eq!(
            (a.loss, a.loss_start, a.rmse_cosine, a.evaluations),
            (b.loss, b.loss_start, b.rmse_cosine, b.evaluations)
        );
        assert_eq!(a.albedo, b.albedo);
        assert_eq!(toml_line(&a.desc), toml_line(&b.desc));
    }

    #[test]
    fn a_fit_that_runs_out_of_evaluations_says_so() {
        let (_, target) = inline_material("t", r#"type = "conductor", metal = "gold", roughness = 0.2"#).unwrap();
        let o = run(&target, r#"type = "metal-rough""#, &[], &FitSettings { max_evaluations: 4, ..quick() });
        assert!(!o.converged);
        assert!(o.stopped.starts_with("did not converge: stopped after 4 evaluations"), "{}", o.stopped);
        assert!(o.loss <= o.loss_start);
    }

    /// A measured table of a model, fitted back: the table's interpolation error moves the answer little.
    #[test]
    fn a_measured_table_is_fitted_back_to_its_model() {
        let truth =
            r#"type = "conductor", base_color = [0.9, 0.6, 0.4], specular_color = [0.95, 0.85, 0.7], roughness = 0.35"#;
        let (truth_desc, model) = inline_material("truth", truth).unwrap();
        let target = Bsdf::Measured(Measured::new("table", HalfDiffTable::from_bsdf(&model)));
        let o = run(&target, r#"type = "conductor", base_color = 0.5"#, &[], &quick());
        check_recovered(&o, &truth_desc, "measured");
        assert!(o.albedo.iter().all(|a| a.relative_error.iter().all(|e| e.abs() < 0.02)), "{:?}", o.albedo);
    }

    #[test]
    fn the_toml_line_reads_back() {
        let (desc, _) =
            inline_material("m", r#"type = "conductor", base_color = [0.912345, 0.5, 0.25], roughness = 0.333333"#)
                .unwrap();
        let line = toml_line(&desc);
        assert!(line.starts_with("type = \"conductor\", ") && line.contains("roughness = 0.3333"), "{line}");
        let (back, _) = inline_material("line", &line).unwrap();
        assert!(matches!(back, MaterialDesc::Conductor { .. }));
        assert_eq!(short(0.000123456), "0.0001235");
        assert_eq!(short(64.0), "64");
    }
}
