//! gkdem's errors as the Python exceptions of `gkdem/_errors.py`: the
//! classes live in Python (so that `SceneError` can be a `ValueError` and
//! `RunInterrupted` a `KeyboardInterrupt`); this builds their instances.

use pyo3::prelude::*;
use pyo3::types::PyTuple;

/// The Python exception for a library error: the class named after the
/// variant, constructed with the message and the variant's fields.
pub fn to_py(py: Python<'_>, e: gkdem::Error) -> PyErr {
    use gkdem::Error as E;
    let text = e.to_string();
    let code = e.exit_code().to_string();
    let (class, fields): (&str, Vec<String>) = match e {
        E::Scene { file, key, message } => ("SceneError", vec![file, key, message]),
        E::Io { path, .. } => ("GkdemIOError", vec![path.display().to_string()]),
        E::Usage(_) => ("UsageError", vec![]),
        E::Run(_) => ("RunError", vec![]),
        E::Interrupted(_) => ("RunInterrupted", vec![]),
        E::Output { path, .. } => ("OutputError", vec![path.display().to_string()]),
    };
    build(py, class, text, code, fields)
}

/// A `UsageError` with `message`.
pub fn usage(py: Python<'_>, message: &str) -> PyErr {
    build(py, "UsageError", message.to_string(), "2".into(), vec![])
}

fn build(py: Python<'_>, class: &str, text: String, code: String, fields: Vec<String>) -> PyErr {
    let made = (|| -> PyResult<PyErr> {
        let cls = py.import("gkdem._errors")?.getattr(class)?;
        let mut args = vec![text.clone(), code.clone()];
        args.extend(fields.iter().cloned());
        let obj = cls.call1(PyTuple::new(py, args)?)?;
        Ok(PyErr::from_value(obj))
    })();
    // The package is broken if its error module cannot be imported: say
    // so, with the original message.
    made.unwrap_or_else(|err| {
        pyo3::exceptions::PyRuntimeError::new_err(format!(
            "{text} (and gkdem._errors failed: {err})"
        ))
    })
}
