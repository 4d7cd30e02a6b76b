//! Scenes from Python: loading with overrides (the `--set` grammar),
//! validation, estimates and checks, runs and resumes — each the library
//! call the command line makes.

use std::path::{Path, PathBuf};

use clap::ValueEnum;
use gkdem::gpu::Precision;
use gkdem::run::{Backend, RunOptions};
use gkdem::scene::{Scene, SceneKind};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::drive::drive;
use crate::errors::{to_py, usage};

/// A validated scene, with the TOML document it was made from (after the
/// overrides): what a run's checkpoint stores.
#[pyclass(module = "gkdem._gkdem", name = "_Scene")]
pub struct PyScene {
    scene: Scene,
    toml: String,
    overrides: Vec<String>,
}

fn made(
    py: Python<'_>,
    r: gkdem::Result<(Scene, String)>,
    overrides: Vec<String>,
) -> PyResult<PyScene> {
    let (scene, toml) = r.map_err(|e| to_py(py, e))?;
    Ok(PyScene {
        scene,
        toml,
        overrides,
    })
}

/// Read, override and validate the scene file `path`.
#[pyfunction]
pub fn load_scene(py: Python<'_>, path: PathBuf, overrides: Vec<String>) -> PyResult<PyScene> {
    let r = gkdem::scene::load_with_toml(&path, &overrides);
    made(py, r, overrides)
}

/// The embedded default scene (`gkdem run` without a file), with overrides.
#[pyfunction]
pub fn default_scene(py: Python<'_>, overrides: Vec<String>) -> PyResult<PyScene> {
    let r = gkdem::scene::load_default_with_toml(&overrides);
    made(py, r, overrides)
}

/// A scene from TOML text; `path` names it in errors and is where its
/// relative paths (material files) are read from.
#[pyfunction]
pub fn scene_from_toml(
    py: Python<'_>,
    text: &str,
    path: PathBuf,
    overrides: Vec<String>,
) -> PyResult<PyScene> {
    let file = path.display().to_string();
    let r = (|| {
        let mut value = gkdem::scene::parse_toml(&file, text)?;
        for o in &overrides {
            gkdem::scene::apply_override(&file, &mut value, o)?;
        }
        let scene = gkdem::scene::from_value(&path, value)?;
        let toml = gkdem::scene::to_document(&file, &scene.document)?;
        Ok((scene, toml))
    })();
    made(py, r, overrides)
}

fn backend(py: Python<'_>, name: &str) -> PyResult<Backend> {
    Backend::from_str(name, true).map_err(|_| {
        usage(
            py,
            &format!("backend `{name}`: expected one of `auto`, `cpu`, `gpu`"),
        )
    })
}

fn precision(py: Python<'_>, name: &str) -> PyResult<Precision> {
    Precision::from_str(name, true).map_err(|_| {
        usage(
            py,
            &format!("precision `{name}`: expected one of `auto`, `f32`, `f64`, `mixed`"),
        )
    })
}

pub(crate) fn backend_precision(
    py: Python<'_>,
    b: &str,
    p: &str,
) -> PyResult<(Backend, Precision)> {
    Ok((backend(py, b)?, precision(py, p)?))
}

/// A positive, finite number of GiB (as `--max-memory`).
pub(crate) fn memory(py: Python<'_>, gib: Option<f64>) -> PyResult<Option<f64>> {
    match gib {
        Some(g) if !(g > 0.0 && g.is_finite()) => Err(usage(
            py,
            &format!("max_memory_gib `{g}`: must be a positive number of GiB"),
        )),
        other => Ok(other),
    }
}

#[pymethods]
impl PyScene {
    /// The scene's name (`scene.name`).
    #[getter]
    fn name(&self) -> String {
        self.scene.name.clone()
    }

    /// `"two_particle"`, `"specimen"` or `"lab"`.
    #[getter]
    fn kind(&self) -> &'static str {
        match (&self.scene.kind, self.scene.lab.is_some()) {
            (SceneKind::TwoParticle(_), _) => "two_particle",
            (SceneKind::Specimen(_), true) => "lab",
            (SceneKind::Specimen(_), false) => "specimen",
        }
    }

    /// The scene as TOML, after the overrides (what a checkpoint stores).
    #[getter]
    fn toml(&self) -> String {
        self.toml.clone()
    }

    /// The file the scene was read from (as given).
    #[getter]
    fn source(&self) -> String {
        self.scene.source.display().to_string()
    }

    /// The overrides applied, in the `--set` grammar.
    #[getter]
    fn overrides(&self) -> Vec<String> {
        self.overrides.clone()
    }

    /// The estimate a run is judged on before it starts (no specimen is
    /// generated): particles (an upper estimate for random packings),
    /// contacts, steps, samples, snapshots, memory and snapshot bytes,
    /// seconds to generate the specimen. Refuses (like `gkdem run`) a
    /// scene whose estimate exceeds `max_memory_gib` (default: the
    /// machine's available memory).
    #[pyo3(signature = (max_memory_gib=None))]
    fn estimate<'py>(
        &self,
        py: Python<'py>,
        max_memory_gib: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let limit = gkdem::run::budget::memory_limit(memory(py, max_memory_gib)?);
        let e = gkdem::run::budget::preflight(&self.scene, limit).map_err(|e| to_py(py, e))?;
        estimate_dict(py, &e)
    }

    /// `gkdem check`: the estimate, the specimen built (from the cache, or
    /// generated and cached), the Δt bound, the GPU adapter with
    /// `backend="gpu"`, and half a second of stepping timed for the
    /// expected wall time. Raises what `gkdem run` would raise.
    #[pyo3(signature = (backend="auto", precision="auto", max_memory_gib=None))]
    fn check<'py>(
        &self,
        py: Python<'py>,
        backend: &str,
        precision: &str,
        max_memory_gib: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (b, p) = backend_precision(py, backend, precision)?;
        let mem = memory(py, max_memory_gib)?;
        let scene = self.scene.clone();
        let line = vec!["gkdem (Python)".into(), "check".into(), self.source()];
        let c = drive(py, None, line, move || {
            gkdem::run::check::check(&scene, mem, b, p, |_| {})
        })?;
        let d = estimate_dict(py, &c.estimate)?;
        if let Some((particles, contacts, ratio)) = c.specimen {
            d.set_item("particles_built", particles)?;
            d.set_item("contacts_built", contacts)?;
            d.set_item("dt_over_dt_critical", ratio)?;
        }
        if let Some(r) = &c.rate {
            d.set_item("steps_per_s", r.steps_per_s)?;
            d.set_item("rate_backend", r.backend)?;
            d.set_item("expected_wall_s", c.estimate.steps / r.steps_per_s)?;
        }
        d.set_item("gpu", c.gpu.clone())?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "gkdem.Scene(name={:?}, kind={:?}, source={:?}, overrides={:?})",
            self.scene.name,
            self.kind(),
            self.source(),
            self.overrides
        )
    }
}

fn estimate_dict<'py>(
    py: Python<'py>,
    e: &gkdem::run::budget::Estimate,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("particles", e.particles)?;
    d.set_item("contacts", e.contacts)?;
    d.set_item("steps", e.steps)?;
    d.set_item("samples", e.samples)?;
    d.set_item("snapshots", e.snapshots)?;
    d.set_item("memory_bytes", e.memory_bytes)?;
    d.set_item("snapshot_bytes", e.snapshot_bytes)?;
    d.set_item("aggregates", e.aggregates)?;
    d.set_item("specimen_seconds", e.specimen_seconds)?;
    Ok(d)
}

/// Run `scene` in this process as `gkdem run` would (same options, same
/// outputs); returns the run folder.
#[pyfunction]
#[pyo3(signature = (scene, out=None, backend="auto", precision="auto", checkpoint_every=None, max_memory_gib=None, progress=None, command_line=Vec::new()))]
#[allow(clippy::too_many_arguments)]
pub fn run_scene(
    py: Python<'_>,
    scene: &PyScene,
    out: Option<PathBuf>,
    backend: &str,
    precision: &str,
    checkpoint_every: Option<u64>,
    max_memory_gib: Option<f64>,
    progress: Option<Py<PyAny>>,
    command_line: Vec<String>,
) -> PyResult<String> {
    let (b, p) = backend_precision(py, backend, precision)?;
    if checkpoint_every == Some(0) {
        return Err(usage(py, "checkpoint_every `0`: must be at least 1 step"));
    }
    let opts = RunOptions {
        backend: b,
        precision: p,
        out_dir: out,
        quiet: true,
        checkpoint_every,
        scene_toml: scene.toml.clone(),
        max_memory_gib: memory(py, max_memory_gib)?,
        overrides: scene.overrides.clone(),
        stop_after: None,
    };
    let sc = scene.scene.clone();
    let dir = drive(py, progress, command_line, move || {
        if sc.lab.is_some() {
            gkdem::run::run_lab_scene(&sc, &opts).map(|r| r.out_dir)
        } else {
            gkdem::run::run_scene(&sc, &opts).map(|r| r.out_dir)
        }
    })?;
    Ok(dir.display().to_string())
}

/// Continue the run in `dir` from its checkpoint (`gkdem resume`); returns
/// `None` when it ran, or why there was nothing to do.
#[pyfunction]
#[pyo3(signature = (dir, backend="auto", precision="auto", overrides=Vec::new(), max_memory_gib=None, progress=None, command_line=Vec::new()))]
#[allow(clippy::too_many_arguments)]
pub fn resume_run(
    py: Python<'_>,
    dir: PathBuf,
    backend: &str,
    precision: &str,
    overrides: Vec<String>,
    max_memory_gib: Option<f64>,
    progress: Option<Py<PyAny>>,
    command_line: Vec<String>,
) -> PyResult<Option<String>> {
    let (b, p) = backend_precision(py, backend, precision)?;
    let opts = RunOptions {
        backend: b,
        precision: p,
        quiet: true,
        max_memory_gib: memory(py, max_memory_gib)?,
        overrides: overrides.clone(),
        ..Default::default()
    };
    drive(py, progress, command_line, move || {
        resume_in(&dir, &opts, &overrides)
    })
}

fn resume_in(dir: &Path, opts: &RunOptions, overrides: &[String]) -> gkdem::Result<Option<String>> {
    if gkdem::run::lab_resume::is_lab_run(dir) {
        use gkdem::run::lab_resume::{resume, LabResume};
        return Ok(match resume(dir, opts)? {
            LabResume::Ran(_) => None,
            LabResume::Finished(why) => Some(why),
        });
    }
    gkdem::run::resume_with(dir, opts, None, overrides).map(|_| None)
}
