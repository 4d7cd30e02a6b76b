//! Progress of a long specimen generation and its signal checks: the long
//! loops (aggregate placement, mastic addition, relaxation sweeps,
//! tessellation, contact assembly) call [`Progress::tick`] every few
//! thousand items or every sweep. A tick is an atomic load and a clock read;
//! once the generation has run for [`FIRST_LINE_AFTER_S`] it prints a line
//! to stderr at most every [`LINE_EVERY_S`] (unless quiet), and once SIGINT
//! or SIGTERM has arrived it returns `Err(Interrupted)`, so the generation
//! stops without writing anything (no cache entry is written: the cache is
//! written only after a generation that returned `Ok`).

use std::cell::Cell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use crate::error::Result;

/// No progress line before a generation has run this long, s.
pub const FIRST_LINE_AFTER_S: f64 = 2.0;
/// At most one progress line this often, s.
pub const LINE_EVERY_S: f64 = 5.0;

/// The process-wide default of [`super::generate`] and
/// [`super::load_or_generate`]: progress lines unless set quiet.
static QUIET: AtomicBool = AtomicBool::new(false);

/// Print no progress lines in [`super::generate`] and
/// [`super::load_or_generate`] for the rest of the process (`--quiet`).
pub fn set_quiet(quiet: bool) {
    QUIET.store(quiet, Ordering::Relaxed);
}

/// Whether [`set_quiet`] made generation quiet.
pub fn quiet() -> bool {
    QUIET.load(Ordering::Relaxed)
}

/// The progress of one generation (used from one thread: the loops tick
/// between their parallel blocks).
#[derive(Debug)]
pub struct Progress {
    quiet: bool,
    start: Instant,
    /// Seconds after `start` before which no line is printed.
    next_line_s: Cell<f64>,
}

impl Progress {
    /// Progress lines on stderr unless `quiet`.
    pub fn new(quiet: bool) -> Self {
        Self {
            quiet,
            start: Instant::now(),
            next_line_s: Cell::new(FIRST_LINE_AFTER_S),
        }
    }

    /// No lines; the signal is still checked.
    pub fn silent() -> Self {
        Self::new(true)
    }

    /// Seconds since the generation started.
    pub fn elapsed_s(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    /// `Err(Interrupted)` once a signal has arrived, naming `stage`;
    /// otherwise a line `specimen: {stage}: {done} of {total}` when one is due.
    pub fn tick(&self, stage: &str, done: usize, total: usize) -> Result<()> {
        if crate::io::signal::interrupted() {
            return crate::io::signal::check(&format!("specimen generation ({stage})"));
        }
        if !self.quiet {
            let t = self.elapsed_s();
            if t >= self.next_line_s.get() {
                self.next_line_s.set(t + LINE_EVERY_S);
                eprintln!(
                    "specimen: {stage}: {} of {} ({t:.0} s)",
                    thousands(done),
                    thousands(total)
                );
            }
        }
        Ok(())
    }
}

/// `12345` as `12,345`.
pub fn thousands(n: usize) -> String {
    let s = n.to_string();
    let mut out = String::with_capacity(s.len() + s.len() / 3);
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thousands_groups_digits() {
        assert_eq!(thousands(0), "0");
        assert_eq!(thousands(999), "999");
        assert_eq!(thousands(1000), "1,000");
        assert_eq!(thousands(20_000), "20,000");
        assert_eq!(thousands(1_234_567), "1,234,567");
    }
}
