//! The Slurm backend of `gkdem sweep` (`--slurm`): one job array, one task
//! per unfinished variant, each task a plain `gkdem run` of its base scene
//! with the variant's `--set` values into the variant's folder (or `gkdem
//! resume` of that folder when it holds a checkpoint). The array is
//! submitted with `--signal=TERM@120`, so a task at its time limit writes a
//! checkpoint (SIGTERM always does) and the next submission of the same
//! sweep resumes it; finished variants are never submitted again.
//!
//! The generated script (`<sweep>/slurm/array.sh`) is kept, and every
//! submission is recorded in `<sweep>/slurm/submissions.json`, so what ran
//! where can be read back; task logs are `<sweep>/slurm/logs/<job>_<task>.log`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use serde::{Deserialize, Serialize};

use super::sweep::{self, Status, Sweep, SweepOptions};
use crate::error::{Error, Result};
use crate::output;

pub use super::slurm_settings::SlurmSettings;

/// One submission of a sweep's array.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Submission {
    /// Slurm's job id of the array.
    pub job_id: String,
    /// The variant indices submitted (the array's task ids).
    pub tasks: Vec<usize>,
    /// The variants resumed from a checkpoint.
    pub resumed: Vec<usize>,
    /// When it was submitted (UTC, RFC 3339).
    pub submitted_utc: String,
    /// The settings used.
    pub settings: SlurmSettings,
}

/// Quote `s` for bash (single quotes; a quote inside as `'\''`).
pub fn sh_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// The array's index list, ranges folded: `0-3,5,7-8`.
fn array_spec(tasks: &[usize]) -> String {
    let mut parts = Vec::new();
    let mut i = 0;
    while i < tasks.len() {
        let start = tasks[i];
        let mut end = start;
        while i + 1 < tasks.len() && tasks[i + 1] == end + 1 {
            i += 1;
            end = tasks[i];
        }
        parts.push(if end > start {
            format!("{start}-{end}")
        } else {
            start.to_string()
        });
        i += 1;
    }
    parts.join(",")
}

/// The batch script of the array over `tasks` (variant indices) of `sweep`
/// in `dir` (absolute), running `exe`.
pub fn script(
    sweep: &Sweep,
    dir: &Path,
    tasks: &[usize],
    opts: &SweepOptions,
    settings: &SlurmSettings,
    exe: &Path,
) -> String {
    let q = |p: &Path| sh_quote(&p.display().to_string());
    let mut s = String::from("#!/bin/bash\n");
    let _ = writeln!(
        s,
        "#SBATCH --job-name={}",
        sh_quote(&format!("gkdem-{}", sweep.name))
    );
    let _ = writeln!(s, "#SBATCH --array={}", array_spec(tasks));
    let _ = writeln!(
        s,
        "#SBATCH --output={}",
        q(&dir.join("slurm").join("logs").join("%A_%a.log"))
    );
    let _ = writeln!(s, "#SBATCH --open-mode=append");
    // A task at its limit gets SIGTERM two minutes early: gkdem writes a
    // checkpoint and stops; the next submission resumes it.
    let _ = writeln!(s, "#SBATCH --signal=TERM@120");
    let _ = writeln!(
        s,
        "#SBATCH --cpus-per-task={}",
        settings.cpus_per_task.unwrap_or(1)
    );
    if let Some(p) = &settings.partition {
        let _ = writeln!(s, "#SBATCH --partition={}", sh_quote(p));
    }
    if let Some(t) = &settings.time {
        let _ = writeln!(s, "#SBATCH --time={}", sh_quote(t));
    }
    if let Some(g) = settings.gpus_per_task {
        let _ = writeln!(s, "#SBATCH --gpus-per-task={g}");
    }
    if let Some(m) = &settings.mem {
        let _ = writeln!(s, "#SBATCH --mem={}", sh_quote(m));
    }
    s.push_str(
        "# Written by `gkdem sweep --slurm`: one task per variant; a task whose\n\
         # folder holds a checkpoint resumes it, any other runs the base scene\n\
         # with the variant's values.\n\
         set -u\n",
    );
    let _ = writeln!(s, "GKDEM={}", q(exe));
    let _ = writeln!(s, "SWEEP={}", q(dir));
    s.push_str("case \"${SLURM_ARRAY_TASK_ID:-}\" in\n");
    for &t in tasks {
        let (v, _) = &sweep.variants[t];
        let sets: Vec<String> = v
            .assignments
            .iter()
            .map(|a| format!("--set {}", sh_quote(a)))
            .collect();
        let _ = writeln!(
            s,
            "  {t}) NAME={}; BASE={}; SET=({});;",
            sh_quote(&v.name),
            q(&v.scene_file),
            sets.join(" ")
        );
    }
    s.push_str(
        "  *) echo \"gkdem sweep: no variant ${SLURM_ARRAY_TASK_ID:-(unset)} in this array\" >&2; exit 2;;\n\
         esac\n\
         export RAYON_NUM_THREADS=\"${SLURM_CPUS_PER_TASK:-1}\"\n\
         D=\"$SWEEP/$NAME\"\n",
    );
    let backend = format!(
        "--backend {} --precision {}",
        opts.backend.name(),
        opts.precision.name()
    );
    let every = settings
        .checkpoint_every
        .map(|n| format!(" --checkpoint-every {n}"))
        .unwrap_or_default();
    let _ = writeln!(
        s,
        "if [ -f \"$D/checkpoint.bin\" ]; then\n  exec \"$GKDEM\" resume \"$D\" {backend}\nfi"
    );
    let _ = writeln!(
        s,
        "exec \"$GKDEM\" run \"$BASE\" --out \"$D\" {backend}{every} \"${{SET[@]}}\""
    );
    s
}

/// Whether `program` is on the PATH.
fn on_path(program: &str) -> bool {
    std::env::var_os("PATH")
        .is_some_and(|paths| std::env::split_paths(&paths).any(|d| d.join(program).is_file()))
}

/// What [`submit`] did.
#[derive(Debug)]
pub struct Submitted {
    /// The sweep folder.
    pub dir: PathBuf,
    /// The submission (none when every variant was already finished).
    pub submission: Option<Submission>,
}

impl Submitted {
    /// What `gkdem sweep --slurm` prints after submitting sweep `name`
    /// (`wait`: it waited for the array and collected it).
    pub fn describe(&self, name: &str, wait: bool) -> String {
        let dir = self.dir.display();
        match &self.submission {
            None => format!("{name}: every variant is finished; collected in {dir}\n"),
            Some(s) => {
                let mut out = format!(
                    "submitted Slurm array {} ({} tasks, {} resumed) for {dir}\n",
                    s.job_id,
                    s.tasks.len(),
                    s.resumed.len()
                );
                if wait {
                    out.push_str(&format!("finished; collected in {dir}\n"));
                } else {
                    out.push_str(&format!(
                        "watch it with `squeue -j {}`; when it ends: gkdem collect {dir}\n",
                        s.job_id
                    ));
                }
                out
            }
        }
    }
}

/// What `gkdem sweep --dry-run` prints: the variants and their folders
/// under `dir`, and with `slurm` (backend, precision, settings) the array
/// script that `--slurm` would submit.
pub fn dry_run(
    sw: &Sweep,
    dir: &Path,
    slurm: Option<(crate::run::Backend, crate::gpu::Precision, &SlurmSettings)>,
) -> String {
    let mut out = format!(
        "{}: {} variants into {}\n",
        sw.name,
        sw.variants.len(),
        dir.display()
    );
    for (v, _) in &sw.variants {
        out.push_str(&format!("  {}  {}\n", v.name, v.label));
    }
    if let Some((backend, precision, settings)) = slurm {
        let all: Vec<usize> = (0..sw.variants.len()).collect();
        let abs = std::path::absolute(dir).unwrap_or(dir.to_path_buf());
        let exe = std::env::current_exe().unwrap_or_else(|_| "gkdem".into());
        let opts = SweepOptions {
            backend,
            precision,
            ..Default::default()
        };
        out.push_str("\nthe Slurm array script (nothing submitted):\n\n");
        out.push_str(&script(sw, &abs, &all, &opts, settings, &exe));
    }
    out
}

/// Submit every unfinished variant of `sweep` as one Slurm job array into
/// `out/<sweep>/` (or `out_dir`). With `wait`, block until the array ends
/// (`sbatch --wait`) and collect.
pub fn submit(
    sweep: &Sweep,
    out_dir: Option<&Path>,
    opts: &SweepOptions,
    settings: &SlurmSettings,
    wait: bool,
) -> Result<Submitted> {
    if !on_path("sbatch") {
        return Err(Error::Usage(
            "--slurm: `sbatch` is not on the PATH; install Slurm's client (Debian: \
             slurm-client; a one-node cluster for trying it: scripts/slurm-local.sh start), \
             or run the sweep on this machine without --slurm"
                .into(),
        ));
    }
    let dir = out_dir
        .map(Path::to_path_buf)
        .unwrap_or_else(|| Path::new("out").join(&sweep.name));
    output::create_dir(&dir.join("slurm").join("logs"))?;
    let dir = std::path::absolute(&dir).map_err(|e| Error::io(&dir, e))?;
    sweep::write_manifest(sweep, &dir)?;
    let mut tasks = Vec::new();
    let mut resumed = Vec::new();
    for (v, _) in &sweep.variants {
        match sweep::status(&dir.join(&v.name)) {
            Status::Finished => {}
            Status::Resumable => {
                tasks.push(v.index);
                resumed.push(v.index);
            }
            Status::Fresh => tasks.push(v.index),
        }
    }
    if tasks.is_empty() {
        sweep::collect(&dir)?;
        return Ok(Submitted {
            dir,
            submission: None,
        });
    }
    let exe = std::env::current_exe()
        .map_err(|e| Error::Run(format!("cannot find the gkdem executable: {e}")))?;
    let path = dir.join("slurm").join("array.sh");
    output::write_atomic(
        &path,
        script(sweep, &dir, &tasks, opts, settings, &exe).as_bytes(),
    )?;
    let (job_id, status) = sbatch(&path, settings, wait)?;
    let submission = Submission {
        job_id,
        tasks,
        resumed,
        submitted_utc: crate::run::rfc3339(std::time::SystemTime::now()),
        settings: settings.clone(),
    };
    record(&dir, &submission)?;
    if wait {
        sweep::collect(&dir)?;
        if !status.success() {
            return Err(Error::Run(format!(
                "Slurm array {} ended with a failed task ({}); the finished variants are \
                 collected in {}; task logs in {}",
                submission.job_id,
                status,
                dir.display(),
                dir.join("slurm").join("logs").display()
            )));
        }
    }
    Ok(Submitted {
        dir,
        submission: Some(submission),
    })
}

/// Submit the array script at `path` with `sbatch --parsable` (and
/// `--wait`): its job id and sbatch's exit status (with `--wait`, the
/// array's highest task exit code).
fn sbatch(
    path: &Path,
    settings: &SlurmSettings,
    wait: bool,
) -> Result<(String, std::process::ExitStatus)> {
    let mut cmd = Command::new("sbatch");
    cmd.arg("--parsable");
    if wait {
        cmd.arg("--wait");
    }
    cmd.args(&settings.sbatch_args).arg(path);
    let out = cmd
        .output()
        .map_err(|e| Error::Run(format!("cannot start sbatch: {e}")))?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    // `--parsable` prints `jobid[;cluster]` first; `--wait` adds nothing
    // to stdout but exits with the array's highest task exit code.
    let job_id = stdout
        .lines()
        .next()
        .and_then(|l| l.split(';').next())
        .map(str::trim)
        .filter(|j| !j.is_empty() && j.chars().all(|c| c.is_ascii_digit()))
        .map(str::to_string);
    let Some(job_id) = job_id else {
        // Refused at submission: the options or the cluster's limits (an
        // unknown partition, a bad --time), so exit 2 with sbatch's words.
        return Err(Error::Usage(format!(
            "sbatch refused the array ({}): {}\n  the script is {}; its #SBATCH lines come from \
             [sweep.slurm] and the --partition/--time/--cpus-per-task/--gpus-per-task/--mem/--sbatch-arg flags",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim(),
            path.display()
        )));
    };
    Ok((job_id, out.status))
}

/// Append `s` to `<dir>/slurm/submissions.json`.
fn record(dir: &Path, s: &Submission) -> Result<()> {
    let path = dir.join("slurm").join("submissions.json");
    let mut all: Vec<Submission> = std::fs::read_to_string(&path)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_default();
    all.push(s.clone());
    output::write_json(&path, &all)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_lists_fold_runs_into_ranges() {
        assert_eq!(array_spec(&[0, 1, 2, 3]), "0-3");
        assert_eq!(array_spec(&[0, 2, 3, 4, 7]), "0,2-4,7");
        assert_eq!(array_spec(&[5]), "5");
    }

    #[test]
    fn quoting_survives_quotes_and_spaces() {
        assert_eq!(sh_quote("a b"), "'a b'");
        assert_eq!(sh_quote("it's"), "'it'\\''s'");
    }

    #[test]
    fn flags_override_the_file_and_append_sbatch_args() {
        let file = SlurmSettings {
            partition: Some("gpu".into()),
            time: Some("01:00:00".into()),
            sbatch_args: vec!["--account=a".into()],
            ..Default::default()
        };
        let flags = SlurmSettings {
            time: Some("02:00:00".into()),
            sbatch_args: vec!["--qos=q".into()],
            ..Default::default()
        };
        let m = file.overridden_by(&flags);
        assert_eq!(m.partition.as_deref(), Some("gpu"));
        assert_eq!(m.time.as_deref(), Some("02:00:00"));
        assert_eq!(m.sbatch_args, vec!["--account=a", "--qos=q"]);
    }
}
