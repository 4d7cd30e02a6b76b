//! Progress of long work: on a terminal a bar (80 columns) with steps/s and
//! ETA; otherwise — a batch job, a Slurm task — one line every
//! `GKDEM_LOG_EVERY` seconds (default 60) with the step, strain, gross
//! stress, damage, steps/s and ETA. Nothing with `--quiet`, nothing for
//! work shorter than a second.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Shown only after this long, so quick runs print nothing.
const SHOW_AFTER: Duration = Duration::from_secs(1);

/// Seconds between two log lines when standard error is not a terminal:
/// often enough to see a stuck job within a minute, rarely enough that a
/// day-long run logs ~1,400 lines.
const DEFAULT_LOG_EVERY_S: f64 = 60.0;

/// The latest state of the run, for the log lines.
#[derive(Clone, Copy, Debug, Default)]
struct Status {
    strain: f64,
    stress_pa: f64,
    damage: f64,
    known: bool,
}

/// Progress of a run, in steps.
pub struct Progress {
    bar: Option<ProgressBar>,
    /// Batch log: the interval, the time of the last line.
    log: Option<(Duration, Instant)>,
    label: String,
    total: u64,
    first: u64,
    done: u64,
    status: Status,
    start: Instant,
    shown: bool,
}

/// The log interval from `GKDEM_LOG_EVERY` (seconds), if it is a positive number.
fn log_interval() -> Duration {
    let s = std::env::var("GKDEM_LOG_EVERY")
        .ok()
        .and_then(|v| v.trim().parse::<f64>().ok())
        .filter(|s| *s > 0.0 && s.is_finite())
        .unwrap_or(DEFAULT_LOG_EVERY_S);
    Duration::from_secs_f64(s)
}

fn hms(s: f64) -> String {
    if !s.is_finite() || s < 0.0 {
        return "?".into();
    }
    let s = s.round() as u64;
    format!("{}:{:02}:{:02}", s / 3600, (s / 60) % 60, s % 60)
}

impl Progress {
    /// Progress of `total` steps labelled `label`.
    pub fn new(total: u64, label: &str, quiet: bool) -> Self {
        let terminal = std::io::stderr().is_terminal();
        let bar = (!quiet && terminal).then(|| {
            let b = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::hidden());
            b.set_style(
                // At most ~75 columns: a 12-character label, the bar,
                // the percentage, the step, whole steps/s and the ETA
                // (the total is in the percentage).
                ProgressStyle::with_template(
                    "{prefix:.12} [{bar:16}] {percent:>3}% step {human_pos} {msg} ETA {eta}",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            b.set_prefix(label.to_string());
            b
        });
        Self {
            bar,
            log: (!quiet && !terminal).then(|| (log_interval(), Instant::now())),
            label: label.to_string(),
            total,
            first: 0,
            done: 0,
            status: Status::default(),
            start: Instant::now(),
            shown: false,
        }
    }

    /// Where the work starts (a resumed run): rates count from here.
    pub fn start_at(&mut self, done: u64) {
        self.first = done;
        self.set(done);
    }

    /// The latest sample, shown in the log lines.
    pub fn status(&mut self, strain: f64, stress_pa: f64, damage: f64) {
        self.status = Status {
            strain,
            stress_pa,
            damage,
            known: true,
        };
    }

    fn rate(&self) -> f64 {
        (self.done - self.first) as f64 / self.start.elapsed().as_secs_f64().max(1e-9)
    }

    /// Report that `done` steps are complete. Cheap; call every few thousand steps.
    pub fn set(&mut self, done: u64) {
        self.done = done;
        if let Some(b) = &self.bar {
            if !self.shown && self.start.elapsed() >= SHOW_AFTER {
                b.set_draw_target(ProgressDrawTarget::stderr());
                self.shown = true;
            }
            b.set_message(format!("{:.0} steps/s", self.rate()));
            b.set_position(done);
        }
        if let Some((every, last)) = self.log {
            if last.elapsed() >= every && self.start.elapsed() >= SHOW_AFTER {
                eprintln!("{}", self.line());
                self.log = Some((every, Instant::now()));
            }
        }
    }

    /// One log line: step, strain, stress, damage, steps/s, ETA.
    pub fn line(&self) -> String {
        let rate = self.rate();
        let left = self.total.saturating_sub(self.done) as f64 / rate.max(1e-9);
        let pct = 100.0 * self.done as f64 / self.total.max(1) as f64;
        let state = if self.status.known {
            format!(
                ", strain {:.5}, stress {:.4} MPa, damage {:.4}",
                self.status.strain,
                self.status.stress_pa / 1e6,
                self.status.damage
            )
        } else {
            String::new()
        };
        format!(
            "{}: step {}/{} ({pct:.1} %){state}, {rate:.0} steps/s, ETA {}",
            self.label,
            self.done,
            self.total,
            hms(left)
        )
    }

    /// Remove the bar.
    pub fn finish(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.finish();
    }
}
