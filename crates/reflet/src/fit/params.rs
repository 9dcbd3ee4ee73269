//! The parameters a fit varies: which fields of a material description are free, their ranges and
//! default starts, and the map between the optimiser's unbounded variables and the fields' values.
//!
//! A bounded value x ∈ [lo, hi] is the image of an unbounded y by x = lo + (hi − lo)(1 + sin y)/2 (the
//! transform of MINUIT, James & Roos 1975: Levenberg-Marquardt stays unconstrained and never leaves the
//! range); a value that spans decades (a Phong exponent) is mapped the same way in its logarithm.
//! Values are written into the description as JSON and read back by the scene's own parser, so a fitted
//! model is validated like any other.

use crate::scene::desc::{MaterialDesc, OrenNayarModelDesc};
use serde_json::Value;

/// One free field: a number, or a colour of three.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// The field's name in the material description (`roughness`, `base_color`).
    pub name: String,
    /// 1 for a number, 3 for a colour.
    pub len: usize,
    /// The smallest value.
    pub lo: f64,
    /// The largest value.
    pub hi: f64,
    /// Whether the value is mapped in its logarithm.
    pub log: bool,
    /// The start: the description's value where it has one, else a default; kept 2 % of the range
    /// away from the bounds (where the transform's slope vanishes).
    pub start: Vec<f64>,
}

impl Param {
    fn new(name: &str, len: usize, lo: f64, hi: f64, start: f64) -> Self {
        Param { name: name.to_owned(), len, lo, hi, log: false, start: vec![start; len] }
    }

    fn logarithmic(mut self) -> Self {
        self.log = true;
        self
    }

    /// The value of unbounded `y`.
    pub fn value(&self, y: f64) -> f64 {
        let s = 0.5 * (1.0 + y.sin());
        if self.log {
            (self.lo.ln() + (self.hi.ln() - self.lo.ln()) * s).exp()
        } else {
            self.lo + (self.hi - self.lo) * s
        }
    }

    /// An unbounded y whose value is `x` (clamped 2 % of the range inside the bounds).
    pub fn unbounded(&self, x: f64) -> f64 {
        let (lo, hi, x) =
            if self.log { (self.lo.ln(), self.hi.ln(), x.max(1e-30).ln()) } else { (self.lo, self.hi, x) };
        let s = ((x - lo) / (hi - lo)).clamp(0.02, 0.98);
        (2.0 * s - 1.0).asin()
    }
}

/// Why a model cannot be fitted as asked.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamError {
    /// What is wrong.
    pub message: String,
    /// What to do.
    pub help: String,
}

fn refuse(message: String, help: &str) -> ParamError {
    ParamError { message, help: help.to_owned() }
}

/// The fields of `model` that a fit varies, less those named in `fixed`.
pub fn free_params(model: &MaterialDesc, fixed: &[String]) -> Result<Vec<Param>, ParamError> {
    let json = serde_json::to_value(model).map_err(|e| refuse(format!("the model: {e}"), "check the model"))?;
    let has = |k: &str| json.get(k).is_some_and(|v| !v.is_null());
    let unit = |name: &str, start: f64| Param::new(name, 1, 0.0, 1.0, start);
    let colour = |name: &str, start: f64| Param::new(name, 3, 0.0, 1.0, start);
    // Roughness 0 is a delta lobe: a fit stays above it.
    let rough = |name: &str, start: f64| Param::new(name, 1, 0.01, 1.0, start);
    let mut params = match model {
        MaterialDesc::Lambert { .. } => vec![colour("reflectance", 0.5)],
        MaterialDesc::OrenNayar { model, .. } => match model {
            OrenNayarModelDesc::Qualitative => vec![colour("reflectance", 0.5), Param::new("sigma", 1, 0.0, 1.5, 0.3)],
            OrenNayarModelDesc::Fujii | OrenNayarModelDesc::Eon => {
                vec![colour("reflectance", 0.5), unit("roughness", 0.5)]
            }
        },
        MaterialDesc::Plastic { .. } => vec![
            colour("diffuse", 0.5),
            colour("specular", 0.04),
            Param::new("shininess", 1, 1.0, 10_000.0, 32.0).logarithmic(),
        ],
        MaterialDesc::CookTorrance { diffuse_sigma, .. } => {
            let mut v = vec![colour("diffuse", 0.5), colour("specular", 0.04), rough("roughness", 0.5)];
            v.push(unit("metalness", 0.5));
            if diffuse_sigma.is_some() {
                v.push(Param::new("diffuse_sigma", 1, 0.0, 1.5, 0.3));
            }
            v
        }
        MaterialDesc::Conductor { metal, eta, roughness_u, roughness_v, .. } => {
            let mut v = if metal.is_some() {
                vec![]
            } else if eta.is_some() {
                vec![Param::new("eta", 3, 0.01, 10.0, 1.0), Param::new("k", 3, 0.0, 20.0, 3.0)]
            } else {
                vec![colour("base_color", 0.5), colour("specular_color", 0.8)]
            };
            if roughness_u.is_some() || roughness_v.is_some() {
                v.push(rough("roughness_u", 0.3));
                v.push(rough("roughness_v", 0.3));
            } else {
                v.push(rough("roughness", 0.3));
            }
            v
        }
        MaterialDesc::MetalRough { .. } => {
            vec![colour("base_color", 0.5), unit("metallic", 0.5), rough("roughness", 0.5)]
        }
        MaterialDesc::RoughPlastic { .. } => {
            vec![colour("diffuse", 0.5), rough("roughness", 0.3), Param::new("ior", 1, 1.0, 3.0, 1.5)]
        }
        MaterialDesc::Mirror { .. } | MaterialDesc::Glass { .. } | MaterialDesc::Measured { .. } => {
            let kind = json.get("type").and_then(Value::as_str).unwrap_or("?").to_owned();
            return Err(refuse(
                format!("a `{kind}` model has no parameters to fit"),
                "fit a model with roughness: lambert, oren-nayar, plastic, cook-torrance, conductor, metal-rough or rough-plastic",
            ));
        }
    };
    for name in fixed {
        if !params.iter().any(|p| &p.name == name) {
            let free: Vec<&str> = params.iter().map(|p| p.name.as_str()).collect();
            return Err(refuse(
                format!("--fix {name}: the model has no free parameter `{name}`"),
                &format!("its free parameters are: {}", free.join(", ")),
            ));
        }
    }
    params.retain(|p| !fixed.contains(&p.name));
    // Start from the description's own values where it has them.
    for p in &mut params {
        if has(&p.name) {
            let given: Vec<f64> = match &json[&p.name] {
                Value::Number(n) => vec![n.as_f64().unwrap_or(0.0); p.len],
                Value::Array(a) if a.len() == p.len => a.iter().map(|x| x.as_f64().unwrap_or(0.0)).collect(),
                _ => continue,
            };
            p.start = given;
        }
    }
    if params.is_empty() {
        return Err(refuse("every parameter is fixed: nothing to fit".into(), "remove a --fix"));
    }
    Ok(params)
}

/// The variables of `params` laid end to end: each number one variable, each colour three.
pub fn variable_count(params: &[Param]) -> usize {
    params.iter().map(|p| p.len).sum()
}

/// The unbounded start of every variable.
pub fn start(params: &[Param]) -> Vec<f64> {
    params.iter().flat_map(|p| p.start.iter().map(|&x| p.unbounded(x))).collect()
}

/// The values of the variables `y`, per parameter.
pub fn values(params: &[Param], y: &[f64]) -> Vec<Vec<f64>> {
    let mut at = 0;
    params
        .iter()
        .map(|p| {
            let v = y[at..at + p.len].iter().map(|&y| p.value(y)).collect();
            at += p.len;
            v
        })
        .collect()
}

/// `model` with the parameters set to `values` (as [`values`] gives them).
pub fn apply(model: &MaterialDesc, params: &[Param], values: &[Vec<f64>]) -> Result<MaterialDesc, String> {
    let mut json = serde_json::to_value(model).map_err(|e| e.to_string())?;
    let object = json.as_object_mut().ok_or("a material is a table")?;
    for (p, v) in params.iter().zip(values) {
        // f32 in the model: clamp after rounding so that the builder's range checks pass.
        let clamp = |x: f64| Value::from((x as f32).clamp(p.lo as f32, p.hi as f32));
        let value = if p.len == 1 { clamp(v[0]) } else { Value::Array(v.iter().map(|&x| clamp(x)).collect()) };
        object.insert(p.name.clone(), value);
    }
    serde_json::from_value(json).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn desc(body: &str) -> MaterialDesc {
        crate::scene::load::inline_material("m", body).unwrap().0
    }

    #[test]
    fn the_transform_stays_in_range_and_inverts() {
        let p = Param::new("r", 1, 0.01, 1.0, 0.3);
        for y in [-10.0, -1.0, 0.0, 0.7, 3.0, 100.0] {
            let x = p.value(y);
            assert!((0.01..=1.0).contains(&x));
        }
        assert!((p.value(p.unbounded(0.3)) - 0.3).abs() < 1e-12);
        let s = Param::new("s", 1, 1.0, 10_000.0, 32.0).logarithmic();
        assert!((s.value(s.unbounded(64.0)) - 64.0).abs() < 1e-9);
        // Bounds are kept at 2 % of the range.
        assert!((p.value(p.unbounded(1.0)) - (0.01 + 0.98 * 0.99)).abs() < 1e-12);
    }

    #[test]
    fn free_parameters_follow_the_model_and_the_fixes() {
        let names = |b: &str, fixed: &[&str]| -> Vec<String> {
            let fixed: Vec<String> = fixed.iter().map(|s| s.to_string()).collect();
            free_params(&desc(b), &fixed).unwrap().into_iter().map(|p| p.name).collect()
        };
        assert_eq!(
            names(r#"type = "conductor", base_color = 0.5"#, &[]),
            ["base_color", "specular_color", "roughness"]
        );
        assert_eq!(names(r#"type = "conductor", metal = "gold""#, &[]), ["roughness"]);
        assert_eq!(
            names(r#"type = "conductor", metal = "gold", roughness_u = 0.2, roughness_v = 0.4"#, &[]),
            ["roughness_u", "roughness_v"]
        );
        assert_eq!(names(r#"type = "cook-torrance""#, &["metalness"]), ["diffuse", "specular", "roughness"]);
        let e = free_params(&desc(r#"type = "lambert""#), &["roughness".into()]).unwrap_err();
        assert!(e.message.contains("no free parameter `roughness`") && e.help.contains("reflectance"), "{e:?}");
        assert!(free_params(&desc(r#"type = "mirror""#), &[]).is_err());
    }

    #[test]
    fn applied_values_build() {
        let m = desc(r#"type = "metal-rough""#);
        let params = free_params(&m, &[]).unwrap();
        let v = values(&params, &[0.1, 0.2, 0.3, -0.5, 1.0]);
        let fitted = apply(&m, &params, &v).unwrap();
        let bsdf = crate::scene::build::material(&crate::scene::error::FieldPath::key("m"), &fitted).unwrap();
        let crate::bsdf::Bsdf::MetalRough(mr) = bsdf else { panic!("{bsdf:?}") };
        assert!((f64::from(mr.base_color.x) - params[0].value(0.1)).abs() < 1e-6);
        assert!((f64::from(mr.metallic) - params[1].value(-0.5)).abs() < 1e-6);
    }
}
