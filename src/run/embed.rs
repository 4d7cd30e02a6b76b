//! What a program that embeds gkdem (the Python package) sets for the runs
//! of its process: a progress hook, called as the bar would be drawn, and
//! the command line its summaries record instead of the process's own
//! arguments (a Python interpreter's arguments say nothing of the run).
//!
//! Both are process-wide, as the signal flag is: one run at a time per
//! process (the Python package serialises its calls).

use std::sync::{Arc, Mutex};

/// A run's progress as an embedding program sees it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ProgressReport {
    /// The scene's name.
    pub label: String,
    /// Steps done (a resumed run counts from 0, not from its checkpoint).
    pub step: u64,
    /// Steps to the end (an upper bound where the run stops after its peak).
    pub total_steps: u64,
    /// Steps per second since this process started the run.
    pub steps_per_s: f64,
    /// Seconds left at that rate, once a step has been timed.
    pub seconds_left: Option<f64>,
    /// Specimen and two-particle runs: the latest sample's strain.
    pub strain: Option<f64>,
    /// Specimen runs: the latest gross stress, Pa.
    pub stress_gross_pa: Option<f64>,
    /// Lab runs: the latest load-line displacement, m.
    pub displacement_m: Option<f64>,
    /// Lab runs: the latest load, N.
    pub load_n: Option<f64>,
    /// The latest damage measure (ΣD / damage-capable contacts).
    pub damage: Option<f64>,
    /// Whether this is the last report of the run.
    pub finished: bool,
}

/// Called with each report; cheap calls only (it runs on the stepping thread).
pub type ProgressHook = Arc<dyn Fn(&ProgressReport) + Send + Sync>;

static HOOK: Mutex<Option<ProgressHook>> = Mutex::new(None);
static COMMAND_LINE: Mutex<Option<Vec<String>>> = Mutex::new(None);

/// Set (or with `None` clear) the progress hook of every later run.
pub fn set_progress_hook(hook: Option<ProgressHook>) {
    *HOOK.lock().unwrap_or_else(|e| e.into_inner()) = hook;
}

/// The progress hook, if one is set.
pub fn progress_hook() -> Option<ProgressHook> {
    HOOK.lock().unwrap_or_else(|e| e.into_inner()).clone()
}

/// Set (or with `None` clear) the command line that summaries record.
pub fn set_command_line(line: Option<Vec<String>>) {
    *COMMAND_LINE.lock().unwrap_or_else(|e| e.into_inner()) = line;
}

/// The command line a summary records: the embedding program's, else the
/// process's arguments.
pub fn command_line() -> Vec<String> {
    COMMAND_LINE
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .clone()
        .unwrap_or_else(|| std::env::args().collect())
}
