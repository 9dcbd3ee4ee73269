//! numpy arrays in: float32 or float64 of any strides and shape `(..., k)`, read in place when they are
//! C-contiguous (either type: the kernels convert float64 element by element, no converted copy), copied
//! in their own type otherwise; anything else is refused with a `TypeError` or `ValueError` that names
//! the argument. Unit length is checked inside the kernels' own pass over the data (`is_unit`), not in
//! a pass of its own. And `write_image`.

use glam::Vec3;
use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use reflet::film::{Display, write_pixels};
use std::borrow::Cow;
use std::path::PathBuf;

/// An array element the kernels read: float32 as it is, float64 rounded to float32 (the library's type).
pub trait Float: Copy + Send + Sync + 'static {
    fn to_f32(self) -> f32;

    /// `v` (3 floats per vector) as float32 vectors: float32 in place, float64 converted into `scratch`.
    fn vectors<'a>(v: &'a [Self], scratch: &'a mut Vec<Vec3>) -> &'a [Vec3];
}

impl Float for f32 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        self
    }

    fn vectors<'a>(v: &'a [f32], _: &'a mut Vec<Vec3>) -> &'a [Vec3] {
        bytemuck::cast_slice(v)
    }
}

impl Float for f64 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        self as f32
    }

    fn vectors<'a>(v: &'a [f64], scratch: &'a mut Vec<Vec3>) -> &'a [Vec3] {
        scratch.clear();
        scratch.extend(v.chunks_exact(3).map(vec3));
        scratch
    }
}

/// The three floats of `v` (a chunk of 3) as a vector.
#[inline(always)]
pub fn vec3<T: Float>(v: &[T]) -> Vec3 {
    Vec3::new(v[0].to_f32(), v[1].to_f32(), v[2].to_f32())
}

/// Whether `v` is a unit vector, to the tolerance a float32 direction normalised in float32 meets
/// (NaN and infinities are not).
#[inline(always)]
pub fn is_unit(v: Vec3) -> bool {
    (v.length_squared() - 1.0).abs() <= 2e-3
}

/// The error for `name[i]` = `v`, a direction that is not of unit length.
pub fn not_unit(name: &str, i: usize, v: Vec3) -> PyErr {
    PyValueError::new_err(format!(
        "{name}[{i}] = ({}, {}, {}) has length {}: directions are unit vectors in the local frame (z = normal); normalise them",
        v.x,
        v.y,
        v.z,
        v.length()
    ))
}

/// The flat floats of an array, in C order.
pub enum Floats<'a> {
    F32(Cow<'a, [f32]>),
    F64(Cow<'a, [f64]>),
}

/// An array of `n` vectors of `k` floats each, flat, with the shape of the leading axes.
pub struct Vectors<'a> {
    pub lead: Vec<usize>,
    pub data: Floats<'a>,
}

impl Vectors<'_> {
    /// The number of vectors.
    pub fn len(&self) -> usize {
        self.lead.iter().product()
    }

    /// The `i`th vector (of three floats).
    pub fn get(&self, i: usize) -> Vec3 {
        match &self.data {
            Floats::F32(d) => vec3(&d[3 * i..3 * i + 3]),
            Floats::F64(d) => vec3(&d[3 * i..3 * i + 3]),
        }
    }

    /// The floats as float32 (a converted copy for float64).
    pub fn to_f32(&self) -> Cow<'_, [f32]> {
        match &self.data {
            Floats::F32(d) => Cow::Borrowed(d),
            Floats::F64(d) => Cow::Owned(d.iter().map(|&x| x as f32).collect()),
        }
    }
}

/// Calls `$body` with `$a` and `$b` bound to the `&[f32]` or `&[f64]` of two [`Floats`], one
/// monomorphised kernel per pair of element types.
macro_rules! with_floats {
    ($x:expr, $y:expr, |$a:ident, $b:ident| $body:expr) => {
        match ($x, $y) {
            ($crate::arrays::Floats::F32($a), $crate::arrays::Floats::F32($b)) => {
                let ($a, $b): (&[f32], &[f32]) = (&$a[..], &$b[..]);
                $body
            }
            ($crate::arrays::Floats::F32($a), $crate::arrays::Floats::F64($b)) => {
                let ($a, $b): (&[f32], &[f64]) = (&$a[..], &$b[..]);
                $body
            }
            ($crate::arrays::Floats::F64($a), $crate::arrays::Floats::F32($b)) => {
                let ($a, $b): (&[f64], &[f32]) = (&$a[..], &$b[..]);
                $body
            }
            ($crate::arrays::Floats::F64($a), $crate::arrays::Floats::F64($b)) => {
                let ($a, $b): (&[f64], &[f64]) = (&$a[..], &$b[..]);
                $body
            }
        }
    };
}
pub(crate) use with_floats;

/// A read guard of a float array, kept alive while its data is borrowed.
pub enum Guard<'py> {
    F32(numpy::PyReadonlyArrayDyn<'py, f32>),
    F64(numpy::PyReadonlyArrayDyn<'py, f64>),
}

/// Borrows `obj` as an array of `k`-vectors (`name` for messages).
pub fn guard<'py>(name: &str, obj: &Bound<'py, PyAny>, k: usize) -> PyResult<Guard<'py>> {
    let Ok(untyped) = obj.cast::<PyUntypedArray>() else {
        let kind = obj.get_type().name().map(|n| n.to_string()).unwrap_or_default();
        return Err(PyTypeError::new_err(format!("{name} must be a numpy array of floats, not {kind}")));
    };
    let shape = untyped.shape();
    if shape.last() != Some(&k) {
        return Err(PyValueError::new_err(format!(
            "{name} has shape {shape:?}: give an array of shape (N, {k}) (or ({k},) for one vector)"
        )));
    }
    if let Ok(a) = obj.cast::<PyArrayDyn<f32>>() {
        return Ok(Guard::F32(a.try_readonly().map_err(|e| PyValueError::new_err(format!("{name}: {e}")))?));
    }
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        return Ok(Guard::F64(a.try_readonly().map_err(|e| PyValueError::new_err(format!("{name}: {e}")))?));
    }
    let dtype = untyped.dtype().to_string();
    Err(PyTypeError::new_err(format!("{name} has dtype {dtype}: give float32 or float64 values")))
}

/// The array's own memory when it is C-contiguous, else a copy in C order.
fn c_order<'a, T: numpy::Element + Copy>(a: &'a numpy::PyReadonlyArrayDyn<'_, T>) -> Cow<'a, [T]> {
    // A Fortran-ordered array is contiguous too, but its memory is column by column.
    match a.as_slice() {
        Ok(s) if a.is_c_contiguous() => Cow::Borrowed(s),
        _ => Cow::Owned(a.as_array().iter().copied().collect()),
    }
}

impl Guard<'_> {
    /// The vectors, in place when the array is C-contiguous.
    pub fn vectors(&self) -> Vectors<'_> {
        match self {
            Guard::F32(a) => Vectors { lead: a.shape()[..a.shape().len() - 1].to_vec(), data: Floats::F32(c_order(a)) },
            Guard::F64(a) => Vectors { lead: a.shape()[..a.shape().len() - 1].to_vec(), data: Floats::F64(c_order(a)) },
        }
    }
}

/// Writes a float (H, W, 3) linear image to `path`: PNG encoded for `display`, or EXR.
#[pyfunction]
pub fn write_image(py: Python<'_>, path: PathBuf, image: &Bound<'_, PyAny>, display: &str) -> PyResult<()> {
    let display = match display {
        "srgb" => Display::Srgb,
        "linear" => Display::Linear,
        other => return Err(PyValueError::new_err(format!("display={other:?}: give \"srgb\" or \"linear\""))),
    };
    let g = guard("image", image, 3)?;
    let v = g.vectors();
    let &[h, w] = v.lead.as_slice() else {
        return Err(PyValueError::new_err(format!(
            "image has shape {:?}: give an (H, W, 3) array of linear RGB",
            [v.lead.clone(), vec![3]].concat()
        )));
    };
    if h == 0 || w == 0 || h > 65_536 || w > 65_536 {
        return Err(PyValueError::new_err(format!("image is {w}×{h} pixels: give between 1 and 65536 on each side")));
    }
    let data = v.to_f32();
    let data = &*data;
    py.detach(|| write_pixels(&path, w as u32, h as u32, data, display))
        .map_err(|e| pyo3::exceptions::PyOSError::new_err(e.to_string()))
}
