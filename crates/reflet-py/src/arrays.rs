//! numpy arrays in: float32 or float64 of any strides and shape `(..., k)`, read without a copy when
//! they are contiguous float32, converted otherwise; anything else is refused with a `TypeError` or
//! `ValueError` that names the argument. And `write_image`.

use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use reflet::film::{Display, write_pixels};
use std::borrow::Cow;
use std::path::PathBuf;

/// An array of `n` vectors of `k` floats each, flat, with the shape of the leading axes.
pub struct Vectors<'a> {
    pub lead: Vec<usize>,
    pub data: Cow<'a, [f32]>,
}

impl Vectors<'_> {
    /// The number of vectors.
    pub fn len(&self) -> usize {
        self.lead.iter().product()
    }
}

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

impl Guard<'_> {
    /// The vectors: the array's own memory when it is contiguous float32, else a converted copy.
    pub fn vectors(&self) -> Vectors<'_> {
        match self {
            Guard::F32(a) => {
                let lead = a.shape()[..a.shape().len() - 1].to_vec();
                // A Fortran-ordered array is contiguous too, but its memory is column by column.
                let data = match a.as_slice() {
                    Ok(s) if a.is_c_contiguous() => Cow::Borrowed(s),
                    _ => Cow::Owned(a.as_array().iter().copied().collect()),
                };
                Vectors { lead, data }
            }
            Guard::F64(a) => {
                let lead = a.shape()[..a.shape().len() - 1].to_vec();
                Vectors { lead, data: Cow::Owned(a.as_array().iter().map(|&x| x as f32).collect()) }
            }
        }
    }
}

/// Refuses directions that are not unit vectors (NaN included), naming the first.
pub fn check_unit(name: &str, v: &Vectors) -> PyResult<()> {
    let bad = v.data.chunks_exact(3).position(|w| {
        let l2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
        l2.is_nan() || (l2 - 1.0).abs() > 2e-3
    });
    match bad {
        None => Ok(()),
        Some(i) => {
            let w = &v.data[3 * i..3 * i + 3];
            Err(PyValueError::new_err(format!(
                "{name}[{i}] = ({}, {}, {}) has length {}: directions are unit vectors in the local frame (z = normal); normalise them",
                w[0],
                w[1],
                w[2],
                (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt()
            )))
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
    let data = &v.data;
    py.detach(|| write_pixels(&path, w as u32, h as u32, data, display))
        .map_err(|e| pyo3::exceptions::PyOSError::new_err(e.to_string()))
}
