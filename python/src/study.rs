//! Sweeps, `collect` and calibrations from Python: the library calls of
//! `gkdem sweep`, `gkdem collect` and `gkdem calibrate`. The Python layer
//! reads the folders they write (results.csv, calibration.json) into
//! DataFrames and dicts.

use std::path::PathBuf;

use gkdem::study::slurm_settings::SlurmSettings;
use gkdem::study::sweep::SweepOptions;
use pyo3::conversion::FromPyObjectOwned;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::drive::drive;
use crate::errors::{to_py, usage};
use crate::scene::{backend_precision, memory};

/// Slurm settings from a Python dict with the keys `partition`, `time`,
/// `cpus_per_task`, `gpus_per_task`, `mem`, `sbatch_args` (each optional;
/// another key is refused, so a typo is not silently ignored).
fn slurm_settings(
    py: Python<'_>,
    d: Option<Bound<'_, PyDict>>,
    checkpoint_every: Option<u64>,
) -> PyResult<Option<SlurmSettings>> {
    let Some(d) = d else { return Ok(None) };
    const KEYS: [&str; 6] = [
        "partition",
        "time",
        "cpus_per_task",
        "gpus_per_task",
        "mem",
        "sbatch_args",
    ];
    for k in d.keys() {
        let k: String = k.extract()?;
        if !KEYS.contains(&k.as_str()) {
            return Err(usage(
                py,
                &format!(
                    "slurm: unknown key `{k}` (expected one of {})",
                    KEYS.join(", ")
                ),
            ));
        }
    }
    fn get<'py, T: for<'a> FromPyObjectOwned<'py>>(
        d: &Bound<'py, PyDict>,
        k: &str,
    ) -> PyResult<Option<T>> {
        match d.get_item(k)? {
            Some(v) if !v.is_none() => Ok(Some(v.extract().map_err(Into::into)?)),
            _ => Ok(None),
        }
    }
    Ok(Some(SlurmSettings {
        partition: get(&d, "partition")?,
        time: get(&d, "time")?,
        cpus_per_task: get(&d, "cpus_per_task")?,
        gpus_per_task: get(&d, "gpus_per_task")?,
        mem: get(&d, "mem")?,
        checkpoint_every,
        sbatch_args: get(&d, "sbatch_args")?.unwrap_or_default(),
    }))
}

fn options(
    py: Python<'_>,
    backend: &str,
    precision: &str,
    max_memory_gib: Option<f64>,
    checkpoint_every: Option<u64>,
) -> PyResult<SweepOptions> {
    let (backend, precision) = backend_precision(py, backend, precision)?;
    if checkpoint_every == Some(0) {
        return Err(usage(py, "checkpoint_every `0`: must be at least 1 step"));
    }
    Ok(SweepOptions {
        backend,
        precision,
        quiet: true,
        max_memory_gib: memory(py, max_memory_gib)?,
        checkpoint_every,
    })
}

/// Run the sweep file `file` (every variant; finished ones are skipped),
/// here or as one Slurm job array (`slurm` a dict of settings, waited
/// for); returns the sweep folder. `dry_run` returns the plan's text
/// instead and runs nothing.
#[pyfunction]
#[pyo3(signature = (file, out=None, overrides=Vec::new(), backend="auto", precision="auto", max_memory_gib=None, checkpoint_every=None, slurm=None, dry_run=false, command_line=Vec::new()))]
#[allow(clippy::too_many_arguments)]
pub fn sweep(
    py: Python<'_>,
    file: PathBuf,
    out: Option<PathBuf>,
    overrides: Vec<String>,
    backend: &str,
    precision: &str,
    max_memory_gib: Option<f64>,
    checkpoint_every: Option<u64>,
    slurm: Option<Bound<'_, PyDict>>,
    dry_run: bool,
    command_line: Vec<String>,
) -> PyResult<String> {
    let opts = options(py, backend, precision, max_memory_gib, checkpoint_every)?;
    let sw = gkdem::study::sweep::load(&file, &overrides).map_err(|e| to_py(py, e))?;
    let settings = slurm_settings(py, slurm, checkpoint_every)?.map(|s| sw.slurm.overridden_by(&s));
    if dry_run {
        let dir = out
            .clone()
            .unwrap_or_else(|| std::path::Path::new("out").join(&sw.name));
        let script = settings.as_ref().map(|s| (opts.backend, opts.precision, s));
        return Ok(gkdem::study::slurm::dry_run(&sw, &dir, script));
    }
    let dir = drive(py, None, command_line, move || match &settings {
        Some(s) => gkdem::study::slurm::submit(&sw, out.as_deref(), &opts, s, true).map(|d| d.dir),
        None => gkdem::study::sweep::run_local(&sw, out.as_deref(), &opts),
    })?;
    Ok(dir.display().to_string())
}

/// `gkdem collect DIR`: rewrite results.csv, results.md and the overlay
/// from the finished variants; returns how many there are.
#[pyfunction]
pub fn collect(py: Python<'_>, dir: PathBuf) -> PyResult<usize> {
    py.detach(|| gkdem::study::sweep::collect(&dir))
        .map_err(|e| to_py(py, e))
}

/// `gkdem calibrate FILE`: returns the calibration folder (its
/// calibration.json holds the answer). `check` only checks the file and
/// returns its name.
#[pyfunction]
#[pyo3(signature = (file, out=None, backend="auto", precision="auto", max_memory_gib=None, checkpoint_every=None, slurm=None, check=false, command_line=Vec::new()))]
#[allow(clippy::too_many_arguments)]
pub fn calibrate(
    py: Python<'_>,
    file: PathBuf,
    out: Option<PathBuf>,
    backend: &str,
    precision: &str,
    max_memory_gib: Option<f64>,
    checkpoint_every: Option<u64>,
    slurm: Option<Bound<'_, PyDict>>,
    check: bool,
    command_line: Vec<String>,
) -> PyResult<String> {
    let sweep = options(py, backend, precision, max_memory_gib, checkpoint_every)?;
    let cal = gkdem::calibrate::load(&file).map_err(|e| to_py(py, e))?;
    if check {
        return Ok(cal.name.clone());
    }
    let opts = gkdem::calibrate::CalibrateOptions {
        sweep,
        out_dir: out,
        slurm: slurm_settings(py, slurm, checkpoint_every)?,
        verbose: false,
    };
    let done = drive(py, None, command_line, move || {
        gkdem::calibrate::run(&cal, &opts)
    })?;
    Ok(done.dir.display().to_string())
}
