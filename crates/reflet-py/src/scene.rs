//! Scenes: loading (every format the library reads), parameters, saving, and rendering (see
//! [`crate::render`]).

use crate::material::Material;
use crate::{parse_json, render, scene_error};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use reflet::film::write_atomically;
use reflet::lab::LabMaterial;
use reflet::scene::params::{self, EditableScene};
use reflet::scene::{LoadOptions, SceneError, SceneFormat};
use std::io::Write;
use std::path::PathBuf;
use std::sync::Mutex;

/// A scene with its description: `reflet.Scene` wraps it.
#[pyclass(module = "reflet._reflet")]
pub struct Scene {
    pub(crate) inner: EditableScene,
    /// The file it was read from, which `save` refuses to overwrite.
    source: Option<PathBuf>,
    /// The last image rendered, complete or interrupted.
    pub(crate) last_image: Mutex<Option<Py<PyAny>>>,
}

impl Scene {
    fn new(inner: EditableScene, source: Option<PathBuf>) -> Self {
        Scene { inner, source, last_image: Mutex::new(None) }
    }
}

/// Reads, parses and builds the scene file at `path` (its files outside its folder if `allow_outside`).
#[pyfunction]
#[pyo3(signature = (path, allow_outside=false))]
pub fn load(py: Python<'_>, path: PathBuf, allow_outside: bool) -> PyResult<Scene> {
    let options = LoadOptions { allow_outside, ..Default::default() };
    let loaded = py.detach(|| EditableScene::load_file_with(&path, &options));
    let inner = loaded.map_err(|e| scene_error(py, &e))?;
    Ok(Scene::new(inner, path.canonicalize().ok()))
}

/// Parses and builds a scene from its text.
#[pyfunction]
#[pyo3(signature = (text, format, name, base_dir, allow_outside=false))]
pub fn loads(
    py: Python<'_>,
    text: &str,
    format: &str,
    name: &str,
    base_dir: PathBuf,
    allow_outside: bool,
) -> PyResult<Scene> {
    let format = match format.to_ascii_lowercase().as_str() {
        "toml" => SceneFormat::Toml,
        "json" => SceneFormat::Json,
        other => {
            return Err(PyValueError::new_err(format!("format={other:?}: give \"toml\" or \"json\"")));
        }
    };
    let options = LoadOptions { allow_outside, ..Default::default() };
    let built = py.detach(|| EditableScene::from_text_with(name, text, format, &options, &base_dir));
    Ok(Scene::new(built.map_err(|e| scene_error(py, &e))?, None))
}

/// Builds a scene from its description as JSON text (a dict of the file's schema).
#[pyfunction]
pub fn load_value(py: Python<'_>, json: &str, name: &str, base_dir: PathBuf) -> PyResult<Scene> {
    let value = parse_json("the scene", json)?;
    let built = py.detach(|| {
        let desc = params::from_value(name, &value)?;
        EditableScene::from_desc(name, desc, &base_dir)
    });
    Ok(Scene::new(built.map_err(|e| scene_error(py, &e))?, None))
}

#[pymethods]
impl Scene {
    /// The name errors give for the file.
    #[getter]
    fn name(&self) -> &str {
        self.inner.name()
    }

    /// The description as JSON text.
    fn to_json(&self) -> String {
        params::to_value(self.inner.desc()).to_string()
    }

    /// Every parameter as JSON text: a list of `[key, value]`.
    fn parameters(&self) -> String {
        serde_json::Value::from(
            self.inner.parameters().into_iter().map(|(k, v)| serde_json::json!([k, v])).collect::<Vec<_>>(),
        )
        .to_string()
    }

    /// One parameter's value as JSON text.
    fn get(&self, py: Python<'_>, key: &str) -> PyResult<String> {
        Ok(self.inner.get(key).map_err(|e| scene_error(py, &e))?.to_string())
    }

    /// Sets parameters given as JSON text (a list of `[key, value]`); returns what was rebuilt.
    fn update(&mut self, py: Python<'_>, changes: &str) -> PyResult<Vec<String>> {
        let value = parse_json("the changes", changes)?;
        let pairs: Vec<(String, serde_json::Value)> = serde_json::from_value(value)
            .map_err(|e| PyValueError::new_err(format!("changes are [key, value] pairs: {e}")))?;
        let inner = &mut self.inner;
        let rebuilt = py.detach(|| inner.update(&pairs)).map_err(|e| scene_error(py, &e))?;
        Ok(rebuilt.parts())
    }

    /// Writes the description to `path`, TOML or JSON by its extension, atomically.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let fail = |message: String, help: &str| {
            scene_error(
                py,
                &SceneError { file: path.display().to_string(), location: None, message, help: Some(help.to_owned()) },
            )
        };
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        let text = match ext.as_deref() {
            Some("toml") => toml_text(self.inner.desc()).map_err(|e| fail(e, "report this as a bug"))?,
            Some("json") => {
                let mut t = serde_json::to_string_pretty(&params::to_value(self.inner.desc()))
                    .map_err(|e| fail(e.to_string(), "report this as a bug"))?;
                t.push('\n');
                t
            }
            _ => return Err(fail("unknown scene format".into(), "use a file name ending in .toml or .json")),
        };
        let target = path.canonicalize().ok();
        if target.is_some() && target == self.source {
            return Err(fail(
                "this is the file the scene was read from, which reflet does not overwrite".into(),
                "save under another name",
            ));
        }
        write_atomically(&path, |out| out.write_all(text.as_bytes()))
            .map_err(|e| fail(format!("cannot write the scene: {e}"), "check that the folder exists and is writable"))
    }

    /// The laboratory material `name` of the scene (constant parameters only).
    fn material(&self, py: Python<'_>, name: &str) -> PyResult<Material> {
        let fail = |message: String, help: String| {
            scene_error(
                py,
                &SceneError { file: self.inner.name().to_owned(), location: None, message, help: Some(help) },
            )
        };
        let desc = self.inner.desc();
        let Some(m) = desc.materials.get(name) else {
            let names: Vec<&str> = desc.materials.keys().map(String::as_str).collect();
            let help = match reflet::scene::error::closest(name, names.iter().copied()) {
                Some(near) => format!("did you mean `{near}`?"),
                None => format!("the scene defines: {}", names.join(", ")),
            };
            return Err(fail(format!("no material `{name}`"), help));
        };
        let built = self.inner.scene().materials.iter().find(|s| s.name == name);
        if built.is_none_or(|b| b.textures.is_some()) {
            return Err(fail(
                format!("material `{name}` has textures or a normal map"),
                "the laboratory evaluates one BSDF with constant parameters; make a reflet.Material with the constants to study".into(),
            ));
        }
        let bsdf = built.expect("checked above").bsdf.clone();
        let lab = LabMaterial::new(name.to_owned(), m.model.clone(), bsdf)
            .map_err(|message| fail(message, "report this as a bug".into()))?;
        Ok(Material::from_lab(lab))
    }

    /// The names of the scene's materials.
    #[getter]
    fn material_names(&self) -> Vec<String> {
        self.inner.desc().materials.keys().cloned().collect()
    }

    /// (width, height) in pixels.
    #[getter]
    fn size(&self) -> (u32, u32) {
        let s = self.inner.settings();
        (s.width, s.height)
    }

    /// Samples per pixel.
    #[getter]
    fn spp(&self) -> u32 {
        self.inner.settings().spp
    }

    /// The seed of the random numbers.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.settings().seed
    }

    /// `"srgb"` or `"linear"`: how a PNG of the scene encodes its values.
    #[getter]
    fn display(&self) -> &'static str {
        match self.inner.settings().display {
            reflet::film::Display::Srgb => "srgb",
            reflet::film::Display::Linear => "linear",
        }
    }

    /// What the build noticed without stopping (an absent MTL file, say).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.inner.scene().warnings.clone()
    }

    /// The folder the scene's files (meshes, textures) are read from.
    #[getter]
    fn base_dir(&self) -> PathBuf {
        self.inner.base_dir().to_owned()
    }

    /// The hash a checkpoint of the scene stores.
    #[getter]
    fn content_hash(&self) -> u64 {
        self.inner.scene().content_hash
    }

    /// The last image rendered (complete, or the passes done when interrupted), or None.
    #[getter]
    fn last_image(&self, py: Python<'_>) -> Option<Py<PyAny>> {
        self.last_image.lock().ok()?.as_ref().map(|i| i.clone_ref(py))
    }

    /// Renders the scene; see `reflet.Scene.render`. Returns (image, {aov: array}, report as JSON).
    #[pyo3(signature = (spp=None, seed=None, threads=None, time_limit=None, progress=None, aovs=Vec::new()))]
    #[allow(clippy::too_many_arguments)]
    fn render<'py>(
        &self,
        py: Python<'py>,
        spp: Option<u32>,
        seed: Option<u64>,
        threads: Option<usize>,
        time_limit: Option<f64>,
        progress: Option<Py<PyAny>>,
        aovs: Vec<String>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let settings = self.inner.settings_with(spp, seed).map_err(|e| scene_error(py, &e))?;
        let job = render::Job { settings, threads, time_limit, progress, aovs };
        render::render(py, self, job)
    }
}

/// The description as TOML text.
fn toml_text(desc: &reflet::scene::desc::SceneDesc) -> Result<String, String> {
    toml::to_string(desc).map_err(|e| e.to_string())
}
