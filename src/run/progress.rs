//! Progress of long work: on a terminal a bar (80 columns) with steps/s and
//! ETA; otherwise — a batch job, a Slurm task — one line every
//! `GKDEM_LOG_EVERY` seconds (default 60) with the step, strain, gross
//! stress, damage, steps/s and ETA. Nothing with `--quiet`, nothing for
//! work shorter than a second. A run folder's `progress.json` (written
//! with `--quiet` too, removed when the run ends) holds the same figures
//! for `gkdem reproduce --list` and for a look from another terminal.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Shown only after this long, so quick runs print nothing.
const SHOW_AFTER: Duration = Duration::from_secs(1);

/// Seconds between two log lines when standard error is not a terminal:
/// often enough to see a stuck job within a minute, rarely enough that a
/// day-long run logs ~1,400 lines.
const DEFAULT_LOG_EVERY_S: f64 = 60.0;

/// Seconds between two writes of the progress file: a fresh figure for a
/// reader, and a negligible cost beside the stepping (one small file).
const STATUS_EVERY: Duration = Duration::from_secs(10);

/// The progress file of a run folder.
pub const PROGRESS_FILE: &str = "progress.json";

/// The latest state of the run, for the log lines.
#[derive(Clone, Copy, Debug, Default)]
struct Status {
    strain: f64,
    stress_pa: f64,
    damage: f64,
    known: bool,
    /// A lab run's: `strain` holds the load-line displacement (m) and
    /// `stress_pa` the load (N).
    lab: bool,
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
    /// The progress file, its interval and the time of its last write.
    file: Option<(PathBuf, Duration, Instant)>,
    /// An embedding program's hook ([`super::embed`]) and its last call.
    hook: Option<(super::embed::ProgressHook, Instant)>,
}

/// Seconds between two calls of an embedding program's hook: a smooth bar
/// in a notebook, and a Ctrl-C seen within a tenth of a second.
const HOOK_EVERY: Duration = Duration::from_millis(100);

/// The log interval from `GKDEM_LOG_EVERY` (seconds), if it is a positive number.
fn log_interval() -> Duration {
    let s = std::env::var("GKDEM_LOG_EVERY")
        .ok()
        .and_then(|v| v.trim().parse::<f64>().ok())
        .filter(|s| *s > 0.0 && s.is_finite())
        .unwrap_or(DEFAULT_LOG_EVERY_S);
    Duration::from_secs_f64(s)
}

pub(crate) fn hms(s: f64) -> String {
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
            file: None,
            hook: super::embed::progress_hook().map(|h| (h, Instant::now())),
        }
    }

    /// Also keep `path` (a run folder's [`PROGRESS_FILE`]) up to date,
    /// every [`STATUS_EVERY`], whatever `quiet` says; it is removed when
    /// the progress is finished.
    pub fn with_file(mut self, path: PathBuf) -> Self {
        self.file = Some((path, STATUS_EVERY, Instant::now()));
        self
    }

    #[cfg(test)]
    fn with_file_every(mut self, path: PathBuf, every: Duration) -> Self {
        self.file = Some((path, every, Instant::now()));
        self
    }

    /// The figures of the progress file: step, total, share done, steps/s
    /// since this process started, seconds left at that rate (absent
    /// until a step has been timed), the latest sample and the log line.
    fn figures(&self) -> serde_json::Value {
        let rate = self.rate();
        let left = self.total.saturating_sub(self.done) as f64 / rate;
        let mut v = serde_json::json!({
            "step": self.done,
            "total_steps": self.total,
            "fraction_done": self.done as f64 / self.total.max(1) as f64,
            "steps_per_s": if rate.is_finite() { rate } else { 0.0 },
            "line": self.line(),
        });
        if rate > 0.0 && left.is_finite() {
            v["seconds_left"] = serde_json::json!(left);
        }
        if self.status.known && self.status.lab {
            v["displacement_m"] = serde_json::json!(self.status.strain);
            v["load_n"] = serde_json::json!(self.status.stress_pa);
        } else if self.status.known {
            v["strain"] = serde_json::json!(self.status.strain);
            v["stress_gross_pa"] = serde_json::json!(self.status.stress_pa);
        }
        v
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
            lab: false,
        };
    }

    /// A lab run's latest sample: load-line displacement (m), load (N).
    pub fn lab_status(&mut self, displacement_m: f64, load_n: f64, damage: f64) {
        self.status = Status {
            strain: displacement_m,
            stress_pa: load_n,
            damage,
            known: true,
            lab: true,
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
        if let Some((_, last)) = &self.hook {
            if last.elapsed() >= HOOK_EVERY {
                self.call_hook(false);
            }
        }
        if let Some((path, every, last)) = &self.file {
            if last.elapsed() >= *every {
                // A reader's convenience: a failed write costs the run nothing.
                let text = self.figures().to_string();
                let _ = crate::io::write_atomic(path, text.as_bytes());
                let (path, every) = (path.clone(), *every);
                self.file = Some((path, every, Instant::now()));
            }
        }
    }

    /// One log line: step, strain, stress, damage, steps/s, ETA.
    pub fn line(&self) -> String {
        let rate = self.rate();
        let left = self.total.saturating_sub(self.done) as f64 / rate.max(1e-9);
        let pct = 100.0 * self.done as f64 / self.total.max(1) as f64;
        let state = if self.status.known && self.status.lab {
            format!(
                ", displacement {:.4} mm, load {:.4} kN, damage {:.4}",
                self.status.strain * 1e3,
                self.status.stress_pa * 1e-3,
                self.status.damage
            )
        } else if self.status.known {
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

    /// Tell the embedding program's hook, if there is one.
    fn call_hook(&mut self, finished: bool) {
        let Some((hook, _)) = self.hook.take() else {
            return;
        };
        let rate = self.rate();
        let left = self.total.saturating_sub(self.done) as f64 / rate;
        let st = self.status;
        let pick = |lab: bool, v: f64| (st.known && st.lab == lab).then_some(v);
        hook(&super::embed::ProgressReport {
            label: self.label.clone(),
            step: self.done,
            total_steps: self.total,
            steps_per_s: if rate.is_finite() { rate } else { 0.0 },
            seconds_left: (rate > 0.0 && left.is_finite()).then_some(left),
            strain: pick(false, st.strain),
            stress_gross_pa: pick(false, st.stress_pa),
            displacement_m: pick(true, st.strain),
            load_n: pick(true, st.stress_pa),
            damage: st.known.then_some(st.damage),
            finished,
        });
        if !finished {
            self.hook = Some((hook, Instant::now()));
        }
    }

    /// Remove the bar and the progress file (and tell the hook: the last call).
    pub fn finish(&mut self) {
        self.call_hook(true);
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
        if let Some((path, ..)) = self.file.take() {
            let _ = std::fs::remove_file(path);
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_progress_file_is_kept_while_running_and_removed_at_the_end() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(PROGRESS_FILE);
        let mut p = Progress::new(400, "case", true).with_file_every(path.clone(), Duration::ZERO);
        p.start_at(100);
        std::thread::sleep(Duration::from_millis(20));
        p.status(0.0125, 2.0e6, 0.1);
        p.set(300);
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        assert_eq!(v["step"], 300);
        assert_eq!(v["total_steps"], 400);
        assert_eq!(v["fraction_done"], 0.75);
        assert_eq!(v["strain"], 0.0125);
        // 200 steps in this process, 100 left: half the time it has run.
        let (rate, left) = (
            v["steps_per_s"].as_f64().unwrap(),
            v["seconds_left"].as_f64().unwrap(),
        );
        assert!(rate > 0.0 && (left * rate - 100.0).abs() < 1e-6, "{v}");
        assert!(v["line"].as_str().unwrap().contains("step 300/400"), "{v}");
        p.finish();
        assert!(!path.exists());
    }
}
