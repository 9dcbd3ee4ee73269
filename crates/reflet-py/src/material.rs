//! The BRDF laboratory over numpy arrays: one material with constant parameters, evaluated, sampled and
//! measured on arrays of directions in the local frame (z = normal), in parallel, the GIL released.

use crate::arrays::{Float, Vectors, guard, is_unit, not_unit, with_floats};
use crate::{parse_json, scene_error};
use glam::{Vec2, Vec3};
use numpy::{PyArray, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rayon::prelude::*;
use reflet::bsdf::{Bsdf, BsdfSample, Energy, random_triple};
use reflet::color::Rgb;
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
/// in parallel, chunk by chunk. The checks ride in the same pass over the inputs (one sweep through
/// memory): a pair is evaluated only when `a_ok(a_k)` and `b_ok(b_k)`, else its output is set to zero,
/// and the first failure of each argument is returned. `each` writes all `width` values of its pair, so
/// every value of `out` is written and `out` may start uninitialised.
///
/// `each` gets the vectors by reference, where they lie (in the array, or converted from float64): see
/// [`eval_at`] for why.
fn for_pairs<A: Float, B: Float>(
    a: &[A],
    b: &[B],
    out: &mut [f32],
    width: usize,
    a_ok: impl Fn(Vec3) -> bool + Sync,
    b_ok: impl Fn(Vec3) -> bool + Sync,
    each: impl Fn(&Vec3, &Vec3, &mut [f32]) + Sync,
) -> Refused {
    out.par_chunks_mut(width * CHUNK)
        .enumerate()
        .map_init(
            || (Vec::new(), Vec::new()),
            |(scratch_a, scratch_b), (c, out)| {
                let first = c * CHUNK;
                let n = out.len() / width;
                let xs = A::vectors(&a[3 * first..3 * (first + n)], scratch_a);
                let ys = B::vectors(&b[3 * first..3 * (first + n)], scratch_b);
                let mut refused = Refused::default();
                for (k, ((x, y), o)) in xs.iter().zip(ys).zip(out.chunks_exact_mut(width)).enumerate() {
                    let (x_ok, y_ok) = (a_ok(*x), b_ok(*y));
                    if x_ok & y_ok {
                        each(x, y, o);
                    } else {
                        o.fill(0.0);
                        refused = refused
                            .min(Refused { first: (!x_ok).then_some(first + k), second: (!y_ok).then_some(first + k) });
                    }
                }
                refused
            },
        )
        .reduce(Refused::default, Refused::min)
}

/// `bsdf.eval(wo, wi)` on directions read from memory, out of line.
///
/// `Bsdf::eval` is too large for LLVM to inline here, so its arguments go through the stack. Built from
/// registers in the caller's loop, LLVM stored `wo.yz` and `wi.xy` in one 16-byte store, and every 8-byte
/// load of `wo.xy` in `eval` then straddled two stores: a store-forwarding stall that made `Material.eval`
/// on the seed's Cook-Torrance 1.6 times slower than the same calls in a Rust loop (docs/benchmarks.md).
/// Copied from memory here, each vector is one 8-byte and one 4-byte move, as `eval` loads it.
#[inline(never)]
fn eval_at(bsdf: &Bsdf, wo: &Vec3, wi: &Vec3) -> Rgb {
    bsdf.eval(*wo, *wi)
}

/// `bsdf.sample(wo, …)` with the three random numbers `u`, out of line, for the reason [`eval_at`] gives.
#[inline(never)]
fn sample_at(bsdf: &Bsdf, wo: &Vec3, u: &Vec3) -> Option<BsdfSample> {
    bsdf.sample(*wo, u.x, Vec2::new(u.y, u.z))
}

/// `bsdf.pdf(wo, wi)` out of line, for the reason [`eval_at`] gives.
#[inline(never)]
fn pdf_at(bsdf: &Bsdf, wo: &Vec3, wi: &Vec3) -> f32 {
    bsdf.pdf(*wo, *wi)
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
/// shapes, and the first direction of either that is not of unit length, are refused. Written into `out`
/// when given, else into a new array; `each` writes all `width` values of its pair.
fn per_pair<'py>(
    py: Python<'py>,
    wo: &Bound<'py, PyAny>,
    wi: &Bound<'py, PyAny>,
    out: Option<&Bound<'py, PyAny>>,
    width: usize,
    each: impl Fn(&Vec3, &Vec3, &mut [f32]) + Sync,
) -> PyResult<Bound<'py, PyAny>> {
    let (go, gi) = (guard("wo", wo, 3)?, guard("wi", wi, 3)?);
    let (vo, vi) = (go.vectors(), gi.vectors());
    same_shape(&vo, &vi)?;
    let tail = if width == 1 { &[][..] } else { std::slice::from_ref(&width) };
    let out = output_array(py, out, &vo.lead, tail)?;
    let refused = {
        let mut rw = out.try_readwrite().map_err(|e| PyValueError::new_err(format!("out: {e}")))?;
        let slice = rw.as_slice_mut().map_err(|_| PyValueError::new_err("out must be C-contiguous"))?;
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

/// `numpy.empty(lead + tail, float32)`: every value is written before the array is returned. Called
/// through numpy rather than zeroed: a zeroed array of 10⁶ pairs is 12 MB of fresh pages that the
/// system zeroes on first touch, every call, where `empty` reuses the memory freed by the last call
/// (Lambert's `eval` on 10⁶ pairs 7.4 → 5.4 ns per pair, docs/benchmarks.md).
fn empty_array<'py>(py: Python<'py>, lead: &[usize], tail: &[usize]) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
    let shape: Vec<usize> = lead.iter().chain(tail).copied().collect();
    let array = py.import("numpy")?.getattr("empty")?.call1((shape, "float32"))?;
    Ok(array.cast_into::<PyArrayDyn<f32>>()?)
}

/// The array to write: `out` if it is a writeable, C-contiguous float32 array of shape `lead + tail`
/// (else a `TypeError` or `ValueError` that says what to give), or a new one.
fn output_array<'py>(
    py: Python<'py>,
    out: Option<&Bound<'py, PyAny>>,
    lead: &[usize],
    tail: &[usize],
) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
    let Some(out) = out else {
        return empty_array(py, lead, tail);
    };
    let shape: Vec<usize> = lead.iter().chain(tail).copied().collect();
    let Ok(array) = out.cast::<PyArrayDyn<f32>>() else {
        let kind = match out.cast::<numpy::PyUntypedArray>() {
            Ok(a) => format!("an array of dtype {}", a.dtype()),
            Err(_) => out.get_type().name().map(|n| n.to_string()).unwrap_or_default(),
        };
        return Err(pyo3::exceptions::PyTypeError::new_err(format!(
            "out must be a float32 numpy array of shape {shape:?}, not {kind}: e.g. numpy.empty({shape:?}, numpy.float32)"
        )));
    };
    if array.shape() != shape.as_slice() {
        return Err(PyValueError::new_err(format!(
            "out has shape {:?}: give an array of shape {shape:?}, one row per direction pair",
            array.shape()
        )));
    }
    if !array.is_c_contiguous() {
        return Err(PyValueError::new_err(format!(
            "out is not C-contiguous: give numpy.empty({shape:?}, numpy.float32) (or numpy.ascontiguousarray)"
        )));
    }
    Ok(array.clone())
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

    /// f(wo, wi) per pair, sr⁻¹, without the cosine: float32 (N, 3), written into `out` if given.
    #[pyo3(signature = (wo, wi, out=None))]
    fn eval<'py>(
        &self,
        py: Python<'py>,
        wo: &Bound<'py, PyAny>,
        wi: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let bsdf = &self.lab.bsdf;
        per_pair(py, wo, wi, out, 3, |wo, wi, o| o.copy_from_slice(&eval_at(bsdf, wo, wi).to_array()))
    }

    /// The density of `sample`'s wi, sr⁻¹: float32 (N,), written into `out` if given.
    #[pyo3(signature = (wo, wi, out=None))]
    fn pdf<'py>(
        &self,
        py: Python<'py>,
        wo: &Bound<'py, PyAny>,
        wi: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let bsdf = &self.lab.bsdf;
        per_pair(py, wo, wi, out, 1, |wo, wi, o| o[0] = pdf_at(bsdf, wo, wi))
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
                |wo, u, o| match sample_at(bsdf, wo, u) {
                    Some(s) => {
                        o[..3].copy_from_slice(&s.wi.to_array());
                        o[3..6].copy_from_slice(&s.weight.to_array());
                        o[6] = s.pdf;
                    }
                    None => o.fill(0.0),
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
