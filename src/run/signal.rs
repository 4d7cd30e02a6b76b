//! SIGINT, SIGTERM and SIGHUP (Ctrl-C, a batch scheduler's time limit, a
//! closed terminal): the handler only raises a flag; the step loops poll it,
//! write a checkpoint and every output, and stop with exit code 130.

use std::sync::atomic::{AtomicBool, Ordering};

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Install the handler once (ctrlc's `termination` feature covers SIGINT,
/// SIGTERM and SIGHUP).
pub fn install() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // A second handler (an embedding program) only loses the saving.
        let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst));
    });
}

/// Clear the flag at the start of a run.
pub fn reset() {
    INTERRUPTED.store(false, Ordering::SeqCst);
}

/// Whether a signal arrived since [`reset`].
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::Relaxed)
}
