//! The BRDF laboratory over numpy arrays: one material with constant parameters, evaluated, sampled and
//! measured on arrays of directions in the local frame (z = normal), in parallel, the GIL released.

use crate::arrays::{Float, Vectors, guard, is_unit, not_unit, vec3, with_floats};
use crate::{parse_json, scene_error};
use glam::{Vec2, Vec3};
use numpy::{PyArray, PyArrayDyn, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rayon::prelude::*;
use reflet::bsdf::{Energy, random_triple};
use reflet::lab::{self, LabMaterial};
use reflet::scene::desc::MaterialDesc;

/// Vectors per parallel task.
const CHUNK: usize = 4096;

/// A material of the laboratory: `reflet.Material` wraps it.
#[pyclass(module = "reflet._reflet", frozen)]
pub struct Material {
    lab: LabMaterial,
}

impl Material {
    pub fn from_lab(lab: LabMaterial) -> Self {
        Material { lab }
    }
}

/// A material from the body of a TOML inline table, as `reflet brdf -m` reads it.
#[pyfunction]
pub fn material_from_toml(py: Python<'_>, text: &str, name: &str) -> PyResult<Material> {
    LabMaterial::inline(name, text).map(Material::from_lab).map_err(|e| scene_error(py, &e))
}

/// A material from its description as JSON text, labelled `label`.
#[pyfunction]
pub fn material_from_value(py: Python<'_>, json: &str, label: String, name: &str) -> PyResult<Material> {
    let value = parse_json("the material", json)?;
    let desc: MaterialDesc = serde_path_to_json(name, &value).map_err(|e| scene_error(py, &e))?;
    LabMaterial::from_desc(name, label, desc).map(Material::from_lab).map_err(|e| scene_error(py, &e))
}

/// serde's reading of a material description, its errors as the loader words them.
fn serde_path_to_json(name: &str, value: &serde_json::Value) -> Result<MaterialDesc, reflet::scene::SceneError> {
    serde_json::from_value(value.clone()).map_err(|e| {
        let message = format!("material: {e}");
        reflet::scene::SceneError {
            file: name.to_owned(),
            location: None,
            help: reflet::scene::params::help_for(&message),
            message,
        }
    })
}

/// The first pair of each argument that failed its check, if any.
#[derive(Clone, Copy, Default)]
struct Refused {
    first: Option<usize>,
    second: Option<usize>,
}

impl Refused {
    fn min(self, other: Refused) -> Refused {
        let min = |a: Option<usize>, b: Option<usize>| match (a, b) {
            (Some(x), Some(y)) => Some(x.min(y)),
            (x, y) => x.or(y),
        };
        Refused { first: min(self.first, other.first), second: min(self.second, other.second) }
    }
}

/// `each(a_k, b_k, out_k)` for every pair of 3-vectors of `a` and `b`, `width` floats of `out` per pair,
/// in parallel. The checks ride in the same pass over the inputs (one sweep through memory, not three):
/// a pair is evaluated only when `a_ok(a_k)` and `b_ok(b_k)`, else its output stays zero, and the
/// first failure of each argument is returned (rare: only then is a chunk scanned again, to find it).
fn for_pairs<A: Float, B: Float>(
    a: &[A],
    b: &[B],
    out: &mut [f32],
    width: usize,
    a_ok: impl Fn(Vec3) -> bool + Sync,
    b_ok: impl Fn(Vec3) -> bool + Sync,
    each: impl Fn(Vec3, Vec3, &mut [f32]) + Sync,
) -> Refused {
    out.par_chunks_mut(width * CHUNK)
        .enumerate()
        .map(|(c, out)| {
            let first = c * CHUNK;
            let n = out.len() / width;
            let (a, b) = (&a[3 * first..3 * (first + n)], &b[3 * first..3 * (first + n)]);
            let mut all = true;
            for ((x, y), o) in a.chunks_exact(3).zip(b.chunks_exact(3)).zip(out.chunks_exact_mut(width)) {
                let (x, y) = (vec3(x), vec3(y));
                let ok = a_ok(x) & b_ok(y);
                all &= ok;
                if ok {
                    each(x, y, o);
                }
            }
            if all {
                return Refused::default();
            }
            Refused {
                first: a.chunks_exact(3).position(|x| !a_ok(vec3(x))).map(|k| first + k),
                second: b.chunks_exact(3).position(|y| !b_ok(vec3(y))).map(|k| first + k),
            }
        })
        .reduce(Refused::default, Refused::min)
}

/// Whether the three numbers of `u` are in [0, 1) (NaN is not).
#[inline(always)]
fn in_unit_cube(u: Vec3) -> bool {
    u.cmpge(Vec3::ZERO).all() && u.cmplt(Vec3::ONE).all()
}

/// The error for the first refused direction pair: `wo`'s first bad direction, else `wi`'s.
fn refused_pair(refused: Refused, wo: &Vectors, wi: &Vectors) -> PyResult<()> {
    match (refused.first, refused.second) {
        (Some(i), _) => Err(not_unit("wo", i, wo.get(i))),
        (None, Some(i)) => Err(not_unit("wi", i, wi.get(i))),
        (None, None) => Ok(()),
    }
}

/// A float32 array of `width` values per pair of unit directions (wo, wi) (width 1: one value, no
/// trailing axis), `each` writing a pair's values, in parallel with the GIL released; arrays of other
/// shapes, and the first direction of either that is not of unit length, are refused.
fn per_pair<'py>(
    py: Python<'py>,
    wo: &Bound<'py, PyAny>,
    wi: &Bound<'py, PyAny>,
    width: usize,
    each: impl Fn(Vec3, Vec3, &mut [f32]) + Sync,
) -> PyResult<Bound<'py, PyAny>> {
    let (go, gi) = (guard("wo", wo, 3)?, guard("wi", wi, 3)?);
    let (vo, vi) = (go.vectors(), gi.vectors());
    same_shape(&vo, &vi)?;
    let out = new_array(py, &vo.lead, if width == 1 { &[] } else { std::slice::from_ref(&width) });
    let refused = {
        let mut rw = out.readwrite();
        let slice = rw.as_slice_mut().expect("a new array is contiguous");
        py.detach(|| with_floats!(&vo.data, &vi.data, |a, b| for_pairs(a, b, slice, width, is_unit, is_unit, &each)))
    };
    refused_pair(refused, &vo, &vi)?;
    Ok(out.into_any())
}

/// A new float32 array of shape `lead + tail`.
fn new_array<'py>(py: Python<'py>, lead: &[usize], tail: &[usize]) -> Bound<'py, PyArrayDyn<f32>> {
    let shape: Vec<usize> = lead.iter().chain(tail).copied().collect();
    PyArray::<f32, _>::zeros(py, numpy::IxDyn(&shape), false)
}

/// The pair's common leading shape, or a `ValueError`.
fn same_shape(wo: &Vectors, wi: &Vectors) -> PyResult<()> {
    if wo.lead != wi.lead {
        return Err(PyValueError::new_err(format!(
            "wo has {} directions {:?} and wi {:?}: give arrays of the same shape (N, 3) (reflet.Material broadcasts one direction against many)",
            wo.len(),
            wo.lead,
            wi.lead
        )));
    }
    Ok(())
}

#[pymethods]
impl Material {
    /// The label used in tables (and in the validation battery's random numbers).
    #[getter]
    fn label(&self) -> &str {
        &self.lab.label
    }

    /// The model's name, e.g. "cook-torrance", "oren-nayar (eon)".
    #[getter]
    fn model(&self) -> &'static str {
        self.lab.bsdf.name()
    }

    /// "preserving", "conserving" or "not conserving".
    #[getter]
    fn energy(&self) -> &'static str {
        match self.lab.bsdf.energy() {
            Energy::Preserving => "preserving",
            Energy::Conserving => "conserving",
            Energy::NotConserving => "not conserving",
        }
    }

    /// Whether the model has only delta lobes (eval and pdf are zero).
    #[getter]
    fn is_delta(&self) -> bool {
        self.lab.bsdf.is_delta()
    }

    /// Whether f(wo, wi) = f(wi, wo).
    #[getter]
    fn is_reciprocal(&self) -> bool {
        self.lab.bsdf.is_reciprocal()
    }

    /// The description as JSON text.
    fn to_json(&self) -> String {
        serde_json::to_string(&self.lab.desc).expect("a description always serialises")
    }

    /// The furnace twin: the same model with white parameters.
    fn white(&self, py: Python<'_>) -> PyResult<Material> {
        let desc = lab::white_parameters(&self.lab.desc);
        let label = format!("{} [white]", self.lab.label);
        LabMaterial::from_desc("material", label, desc).map(Material::from_lab).map_err(|e| scene_error(py, &e))
    }

    /// f(wo, wi) per pair, sr⁻¹, without the cosine: float32 (N, 3).
    fn eval<'py>(
        &self,
        py: Python<'py>,
        wo: &Bound<'py, PyAny>,
        wi: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let bsdf = &self.lab.bsdf;
        per_pair(py, wo, wi, 3, |wo, wi, out| out.copy_from_slice(&bsdf.eval(wo, wi).to_array()))
    }

    /// The density of `sample`'s wi, sr⁻¹: float32 (N,).
    fn pdf<'py>(&self, py: Python<'py>, wo: &Bound<'py, PyAny>, wi: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let bsdf = &self.lab.bsdf;
        per_pair(py, wo, wi, 1, |wo, wi, out| out[0] = bsdf.pdf(wo, wi))
    }

    /// Draws wi for each wo from `u` (N, 3) in [0, 1): (wi, weight, pdf); a failed sample is zeros.
    fn sample<'py>(
        &self,
        py: Python<'py>,
        wo: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (go, gu) = (guard("wo", wo, 3)?, guard("u", u, 3)?);
        let (vo, vu) = (go.vectors(), gu.vectors());
        if vo.lead != vu.lead {
            return Err(PyValueError::new_err(format!(
                "wo has shape {:?} and u {:?}: give one row of three random numbers per direction",
                vo.lead, vu.lead
            )));
        }
        // wi, weight and pdf of each sample side by side (7 floats), then spread into the three arrays.
        let n = vo.len();
        let mut drawn = vec![0.0f32; 7 * n];
        let bsdf = &self.lab.bsdf;
        let refused = py.detach(|| {
            with_floats!(&vo.data, &vu.data, |a, b| for_pairs(
                a,
                b,
                &mut drawn,
                7,
                is_unit,
                in_unit_cube,
                |wo, u, o| {
                    if let Some(s) = bsdf.sample(wo, u.x, Vec2::new(u.y, u.z)) {
                        o[..3].copy_from_slice(&s.wi.to_array());
                        o[3..6].copy_from_slice(&s.weight.to_array());
                        o[6] = s.pdf;
                    }
                }
            ))
        });
        if let Some(i) = refused.first {
            return Err(not_unit("wo", i, vo.get(i)));
        }
        if let Some(i) = refused.second {
            let row = vu.get(i);
            let x = row.to_array().into_iter().find(|x| !(0.0..1.0).contains(x)).unwrap_or(row.x);
            return Err(PyValueError::new_err(format!(
                "u[{i}] = {x} is not in [0, 1): give uniform random numbers, e.g. numpy.random.default_rng().random((N, 3), dtype=numpy.float32)"
            )));
        }
        let (wi, weight, pdf) =
            (new_array(py, &vo.lead, &[3]), new_array(py, &vo.lead, &[3]), new_array(py, &vo.lead, &[]));
        {
            let (mut a, mut b, mut c) = (wi.readwrite(), weight.readwrite(), pdf.readwrite());
            let (wi_s, weight_s, pdf_s) = (
                a.as_slice_mut().expect("contiguous"),
                b.as_slice_mut().expect("contiguous"),
                c.as_slice_mut().expect("contiguous"),
            );
            for (k, d) in drawn.chunks_exact(7).enumerate() {
                wi_s[3 * k..3 * k + 3].copy_from_slice(&d[..3]);
                weight_s[3 * k..3 * k + 3].copy_from_slice(&d[3..6]);
                pdf_s[k] = d[6];
            }
        }
        Ok((wi, weight, pdf).into_pyobject(py)?.into_any())
    }

    /// The directional albedo at each θo (degrees, φ = 0): (mean (N, 3), standard error (N, 3)).
    fn albedo<'py>(&self, py: Python<'py>, theta_o: Vec<f64>, samples: u32, seed: u64) -> PyResult<Bound<'py, PyAny>> {
        if let Some(t) = theta_o.iter().find(|t| !(t.is_finite() && (0.0..=90.0).contains(*t))) {
            return Err(PyValueError::new_err(format!(
                "theta_o = {t}: give angles from the normal in [0, 90] degrees"
            )));
        }
        if samples < 2 {
            return Err(PyValueError::new_err("samples: give at least 2 samples per angle"));
        }
        let bsdf = self.lab.bsdf.clone();
        let estimates = py.detach(|| {
            theta_o.par_iter().map(|&t| bsdf.albedo(reflet_direction(t as f32), samples, seed)).collect::<Vec<_>>()
        });
        let n = estimates.len();
        let mean = PyArray::<f32, _>::zeros(py, [n, 3], false);
        let error = PyArray::<f32, _>::zeros(py, [n, 3], false);
        {
            let (mut m, mut e) = (mean.readwrite(), error.readwrite());
            let (m, e) = (m.as_slice_mut().expect("contiguous"), e.as_slice_mut().expect("contiguous"));
            for (k, a) in estimates.iter().enumerate() {
                m[3 * k..3 * k + 3].copy_from_slice(&a.mean.to_array());
                e[3 * k..3 * k + 3].copy_from_slice(&a.std_error.to_array());
            }
        }
        Ok((mean, error).into_pyobject(py)?.into_any())
    }

    /// The validation battery on the material and its furnace twin, as `reflet brdf check --json`
    /// writes it (JSON text), with the notes on skipped checks.
    fn check(&self, py: Python<'_>, samples: u32, seed: u64) -> PyResult<(String, Vec<String>)> {
        if !(1000..=100_000_000).contains(&samples) {
            return Err(PyValueError::new_err(format!("samples={samples}: give 1000 to 100000000 samples per test")));
        }
        let lab = std::slice::from_ref(&self.lab);
        let (report, notes) = py.detach(|| (lab::check(lab, samples, seed), lab::check_cases(lab).1));
        Ok((lab::report_json(&report).to_string(), notes))
    }

    /// Three uniform numbers per sample, as the albedo estimator draws them (for `sample` without `u`).
    #[staticmethod]
    fn random<'py>(py: Python<'py>, n: usize, seed: u64) -> Bound<'py, PyAny> {
        let out = PyArray::<f32, _>::zeros(py, [n, 3], false);
        {
            let mut rw = out.readwrite();
            let s = rw.as_slice_mut().expect("contiguous");
            for (i, o) in s.chunks_exact_mut(3).enumerate() {
                let (uc, u) = random_triple(seed, i as u64);
                o.copy_from_slice(&[uc, u.x, u.y]);
            }
        }
        out.into_any()
    }

    fn __repr__(&self) -> String {
        format!("reflet.Material({:?})", self.lab.label)
    }
}

/// A unit direction at θ degrees from the normal, in the plane φ = 0 (as `reflet brdf` measures).
fn reflet_direction(theta_deg: f32) -> Vec3 {
    let t = theta_deg.to_radians();
    Vec3::new(t.sin(), 0.0, t.cos())
}
