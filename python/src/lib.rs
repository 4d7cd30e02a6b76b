//! `gkdem._gkdem`: the extension module under the Python package `gkdem`.
//!
//! Thin on purpose: every function calls the gkdem library as the command
//! line does (the same scene loading, validation, runs, sweeps and
//! calibrations); the Python layer in `gkdem/` turns what it returns into
//! NumPy arrays, DataFrames and result objects. Nothing here re-implements
//! physics or file formats that the library already has, except the
//! readers of the run folder's own CSV and VTU files (the library writes
//! them and never needs to read them back).

use pyo3::prelude::*;

mod drive;
mod errors;
mod files;
mod scene;
mod study;

/// The extension module.
#[pymodule]
fn _gkdem(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("source_commit", gkdem_commit())?;
    m.add_class::<scene::PyScene>()?;
    m.add_function(wrap_pyfunction!(scene::load_scene, m)?)?;
    m.add_function(wrap_pyfunction!(scene::scene_from_toml, m)?)?;
    m.add_function(wrap_pyfunction!(scene::default_scene, m)?)?;
    m.add_function(wrap_pyfunction!(scene::run_scene, m)?)?;
    m.add_function(wrap_pyfunction!(scene::resume_run, m)?)?;
    m.add_function(wrap_pyfunction!(files::read_csv, m)?)?;
    m.add_function(wrap_pyfunction!(files::read_vtu, m)?)?;
    m.add_function(wrap_pyfunction!(study::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(study::collect, m)?)?;
    m.add_function(wrap_pyfunction!(study::calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(set_threads, m)?)?;
    m.add_function(wrap_pyfunction!(set_cache_dir, m)?)?;
    m.add_function(wrap_pyfunction!(threads, m)?)?;
    m.add_function(wrap_pyfunction!(machine, m)?)?;
    Ok(())
}

/// The commit the library was built from (`-dirty` for uncommitted code),
/// as every summary records it.
fn gkdem_commit() -> &'static str {
    gkdem::study::publish_guard::BUILD_COMMIT
}

/// Use `n` threads for every later run (0: one per core). Only before the
/// first run of the process: the pool is built once, as in the CLI (where
/// `RAYON_NUM_THREADS` sets it).
#[pyfunction]
fn set_threads(py: Python<'_>, n: usize) -> PyResult<usize> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build_global()
        .map_err(|e| {
            errors::usage(
                py,
                &format!(
                    "set_threads({n}): the thread pool is already running with {} threads ({e}); call it before the first run, or set RAYON_NUM_THREADS before Python starts",
                    rayon::current_num_threads()
                ),
            )
        })?;
    Ok(rayon::current_num_threads())
}

/// Threads the runs use.
#[pyfunction]
fn threads() -> usize {
    rayon::current_num_threads()
}

/// Keep generated specimens in `path` (the CLI's `--cache`; default
/// `out/cache`).
#[pyfunction]
fn set_cache_dir(path: std::path::PathBuf) {
    gkdem::specimen::set_cache_dir(path);
}

/// The machine as `gkdem info` describes it.
#[pyfunction]
fn machine() -> String {
    gkdem::run::info::describe_machine()
}
