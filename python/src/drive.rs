//! Running long library calls from Python: the work runs on its own
//! thread, without the GIL; the calling thread waits in steps of 50 ms,
//! checking Python's signals (Ctrl-C is a `KeyboardInterrupt` that Python's
//! own handler noted) and delivering progress reports to the Python
//! callback — on the calling thread, as notebook widgets want. A Ctrl-C or
//! an exception in the callback raises gkdem's signal flag, so the run
//! stops as after Ctrl-C on the command line: checkpoint, outputs, and
//! `Interrupted`. Then the Python exception that stopped it is raised.

use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use gkdem::run::embed::{self, ProgressReport};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// How often the waiting thread looks at Python's signals and the reports.
const POLL: Duration = Duration::from_millis(50);

/// One run at a time per process: the signal flag, the progress hook and
/// the recorded command line are process-wide.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// Run `work` as described above; `callback(report: dict)` sees the
/// progress (at most every 0.1 s, and once at the end), `command_line` is
/// what the summaries record.
pub fn drive<T: Send>(
    py: Python<'_>,
    callback: Option<Py<PyAny>>,
    command_line: Vec<String>,
    work: impl FnOnce() -> gkdem::Result<T> + Send,
) -> PyResult<T> {
    let _one = loop {
        match ONE_AT_A_TIME.try_lock() {
            Ok(g) => break g,
            Err(std::sync::TryLockError::Poisoned(p)) => break p.into_inner(),
            // Another Python thread's run: wait without holding the GIL.
            Err(std::sync::TryLockError::WouldBlock) => {
                py.check_signals()?;
                py.detach(|| std::thread::sleep(POLL));
            }
        }
    };
    let (tx, rx) = mpsc::channel::<ProgressReport>();
    // Read only by this thread; the mutex makes it shareable with the
    // GIL-free closure.
    let rx = Mutex::new(rx);
    let tx = Arc::new(Mutex::new(tx));
    // Held here so the channel stays open without a hook: a disconnected
    // channel returns at once, and the wait below would spin on a core the
    // run needs (measured: 3 s of 13 on the default scene).
    let _sender = Arc::clone(&tx);
    let hook: embed::ProgressHook = Arc::new(move |r: &ProgressReport| {
        if let Ok(t) = tx.lock() {
            let _ = t.send(r.clone());
        }
    });
    // A signal taken by an earlier call must not stop this one.
    gkdem::io::signal::reset();
    embed::set_progress_hook(callback.is_some().then_some(hook));
    embed::set_command_line(Some(command_line));
    let mut stopped_by: Option<PyErr> = None;
    let outcome = std::thread::scope(|s| {
        let worker = s.spawn(work);
        loop {
            let finished = worker.is_finished();
            let reports: Vec<ProgressReport> = py.detach(|| {
                let mut got = Vec::new();
                let Ok(rx) = rx.lock() else { return got };
                if let Ok(r) = rx.recv_timeout(if finished { Duration::ZERO } else { POLL }) {
                    got.push(r);
                }
                got.extend(rx.try_iter());
                got
            });
            if stopped_by.is_none() {
                if let Err(e) = py.check_signals() {
                    stopped_by = Some(e);
                    gkdem::io::signal::raise();
                }
            }
            if let (Some(cb), None) = (&callback, &stopped_by) {
                if let Err(e) = deliver(py, cb, &reports) {
                    stopped_by = Some(e);
                    gkdem::io::signal::raise();
                }
            }
            if finished {
                break worker.join();
            }
        }
    });
    embed::set_progress_hook(None);
    embed::set_command_line(None);
    gkdem::io::signal::reset();
    let result = outcome.map_err(|_| {
        pyo3::exceptions::PyRuntimeError::new_err(
            "gkdem panicked (a bug: please report it with the scene); see the message above",
        )
    })?;
    match (result, stopped_by) {
        // Ctrl-C: `RunInterrupted` (a KeyboardInterrupt) saying where the
        // checkpoint is. A callback's exception: itself, with that message
        // as a note (Python 3.11 and later show notes).
        (Err(gkdem::Error::Interrupted(msg)), Some(e)) => {
            if e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) {
                return Err(crate::errors::to_py(py, gkdem::Error::Interrupted(msg)));
            }
            let _ = e.value(py).call_method1("add_note", (msg,));
            Err(e)
        }
        (Err(e), _) => Err(crate::errors::to_py(py, e)),
        // Stopped too late to matter: the outputs are complete, but the
        // user asked to stop, so the exception still propagates.
        (Ok(_), Some(e)) => Err(e),
        (Ok(v), None) => Ok(v),
    }
}

/// Give the callback the latest report (older ones are stale) and the
/// final one.
fn deliver(py: Python<'_>, cb: &Py<PyAny>, reports: &[ProgressReport]) -> PyResult<()> {
    let mut chosen: Vec<&ProgressReport> = reports.iter().filter(|r| r.finished).collect();
    if let Some(last) = reports.iter().rfind(|r| !r.finished) {
        chosen.insert(0, last);
    }
    for r in chosen {
        cb.call1(py, (report_dict(py, r)?,))?;
    }
    Ok(())
}

fn report_dict<'py>(py: Python<'py>, r: &ProgressReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("label", &r.label)?;
    d.set_item("step", r.step)?;
    d.set_item("total_steps", r.total_steps)?;
    d.set_item("steps_per_s", r.steps_per_s)?;
    d.set_item("seconds_left", r.seconds_left)?;
    d.set_item("strain", r.strain)?;
    d.set_item("stress_gross_pa", r.stress_gross_pa)?;
    d.set_item("displacement_m", r.displacement_m)?;
    d.set_item("load_n", r.load_n)?;
    d.set_item("damage", r.damage)?;
    d.set_item("finished", r.finished)?;
    Ok(d)
}
