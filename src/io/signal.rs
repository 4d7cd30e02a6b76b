//! SIGINT, SIGTERM and SIGHUP (Ctrl-C, a batch scheduler's time limit, a
//! closed terminal): the handler only raises a flag. The `gkdem` binary
//! installs it first thing, so a signal at any moment — parsing, packing,
//! tessellation, upload, stepping, writing — is seen: the step loops poll
//! it, write a checkpoint and every output and stop with exit code 130;
//! the set-up stages poll it through [`check`] and stop at once (a
//! specimen in progress is discarded, nothing half-written is kept).
//!
//! It lives on the ground floor so that every stage (specimen generation
//! included) can look at it without importing the driver.

use std::sync::atomic::{AtomicBool, Ordering};

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Install the handler once (ctrlc's `termination` feature covers SIGINT,
/// SIGTERM and SIGHUP). Installing again is a no-op and never clears a
/// signal already received.
pub fn install() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // A second handler (an embedding program) only loses the saving.
        let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst));
    });
}

/// Forget a signal already received. Only for an embedding program (a
/// test harness, the Python package) that runs several jobs in one process
/// and has handled the signal itself; the command line never calls it, so
/// a signal that arrived during parsing still stops the run that follows.
pub fn reset() {
    INTERRUPTED.store(false, Ordering::SeqCst);
}

/// Whether a signal arrived (since [`reset`], if it was called).
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::Relaxed)
}

/// `Err(Interrupted)` naming `stage` once a signal has arrived: for the
/// set-up stages, which keep nothing (exit 130).
pub fn check(stage: &str) -> crate::error::Result<()> {
    if interrupted() {
        Err(crate::error::Error::Interrupted(format!(
            "interrupted by a signal during {stage}; nothing of this run was kept (run it again)"
        )))
    } else {
        Ok(())
    }
}

/// Raise the flag as the handler does: for an embedding program that
/// receives the signal itself (the Python package's KeyboardInterrupt), so
/// that the run stops as after Ctrl-C, with its checkpoint.
pub fn raise() {
    INTERRUPTED.store(true, Ordering::SeqCst);
}

/// Raise the flag as the handler does (tests of the set-up stages).
#[doc(hidden)]
pub fn raise_for_test() {
    INTERRUPTED.store(true, Ordering::SeqCst);
}
