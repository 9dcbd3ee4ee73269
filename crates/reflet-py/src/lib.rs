//! `reflet._reflet`: the extension module behind the `reflet` Python package (python/reflet), a thin
//! layer over the library's public API. Values cross as JSON text (scene descriptions, parameters,
//! reports: the schema of a JSON scene file) and as numpy arrays (images, directions); every error of
//! the library becomes `reflet.SceneError` with the CLI's one-line message.
//!
//! The Python package wraps these classes with docstrings, keyword defaults and progress bars.

mod arrays;
mod distributed;
mod material;
mod render;
mod scene;

use pyo3::prelude::*;
use reflet::scene::SceneError;

/// `reflet.SceneError(message, path, line, column, reason, help)`, defined in `reflet/_errors.py`.
pub(crate) fn scene_error(py: Python<'_>, e: &SceneError) -> PyErr {
    let (line, column) = e.location.map_or((None, None), |(l, c)| (Some(l), Some(c)));
    let made = py.import("reflet._errors").and_then(|m| m.getattr("SceneError")).and_then(|class| {
        class.call1((e.to_string(), e.file.clone(), line, column, e.message.clone(), e.help.clone()))
    });
    match made {
        Ok(instance) => PyErr::from_value(instance),
        Err(err) => err,
    }
}

/// A JSON text from Python (the package's wrappers write it with `json.dumps`).
pub(crate) fn parse_json(what: &str, text: &str) -> PyResult<serde_json::Value> {
    serde_json::from_str(text).map_err(|e| pyo3::exceptions::PyValueError::new_err(format!("{what}: not JSON: {e}")))
}

#[pymodule]
fn _reflet(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<scene::Scene>()?;
    m.add_class::<material::Material>()?;
    m.add_function(wrap_pyfunction!(scene::load, m)?)?;
    m.add_function(wrap_pyfunction!(scene::loads, m)?)?;
    m.add_function(wrap_pyfunction!(scene::load_value, m)?)?;
    m.add_function(wrap_pyfunction!(material::material_from_toml, m)?)?;
    m.add_function(wrap_pyfunction!(material::material_from_value, m)?)?;
    m.add_function(wrap_pyfunction!(arrays::write_image, m)?)?;
    m.add_function(wrap_pyfunction!(distributed::pass_layout, m)?)?;
    m.add_function(wrap_pyfunction!(distributed::pass_range, m)?)?;
    m.add_function(wrap_pyfunction!(distributed::render_pass_films, m)?)?;
    m.add_function(wrap_pyfunction!(distributed::develop, m)?)?;
    m.add_function(wrap_pyfunction!(distributed::write_checkpoint, m)?)?;
    m.add_function(wrap_pyfunction!(distributed::checkpoint_header, m)?)?;
    m.add_function(wrap_pyfunction!(distributed::read_checkpoint, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
