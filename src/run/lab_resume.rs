//! `gkdem resume` of a lab run (issue 37; its checkpoints are written by
//! `lab_checkpoint.rs`): the
//! state with its fixtures (candidates, shear histories, energy books:
//! checkpoint version 4) and the record so far, in the tension test's
//! checkpoint file and binding (the resolved scene's SHA-256), so that a
//! run stopped and resumed on the CPU equals the run straight through, bit
//! for bit.

use std::path::Path;

use super::lab::{drive, LabReport, Segment};
use super::options::RunOptions;
use crate::dem::{checkpoint, CpuStepper};
use crate::error::{Error, Result};
use crate::io::DirLock;

/// Whether `dir` holds a lab run's checkpoint (else `gkdem resume` takes
/// it as the tension test's, which reports a missing or damaged file).
pub fn is_lab_run(dir: &Path) -> bool {
    checkpoint::read(&dir.join("checkpoint.bin"))
        .is_ok_and(|(meta, _)| meta.get("lab").is_some_and(|l| !l.is_null()))
}

/// What a lab resume did.
pub enum LabResume {
    /// It ran on to the end (or to the next signal).
    Ran(Box<LabReport>),
    /// The run had finished (why): nothing to do.
    Finished(String),
}

/// Continue the lab run checkpointed in `dir` on the backend `opts` asks
/// for. A lab run resumes as it was: `--set` is refused (exit 2).
pub fn resume(dir: &Path, opts: &RunOptions) -> Result<LabResume> {
    if !opts.overrides.is_empty() {
        return Err(Error::Usage(format!(
            "--set {}: a lab run resumes as it was checkpointed (run the scene again into a new folder to change it)",
            opts.overrides.join(" ")
        )));
    }
    super::backend::check_request(opts)?;
    let lock = DirLock::acquire(dir)?;
    let r = super::resume::open_checkpoint(dir, &[], opts)?;
    let (meta, state, scene) = (r.meta, r.state, r.scene);
    let book = meta
        .lab
        .clone()
        .ok_or_else(|| Error::Usage(format!("{}: not a lab run's checkpoint", dir.display())))?;
    if let Some(why) = &meta.finished {
        return Ok(LabResume::Finished(why.clone()));
    }
    let Some(lab) = scene.lab.as_deref() else {
        return Err(Error::Usage(format!(
            "{}: the checkpoint's scene has no [test]",
            dir.display()
        )));
    };
    let (specimen, model) =
        super::resume::checkpoint_model(dir, &meta, &state, &scene, opts.quiet)?;
    let held = state.fixtures.force_on_specimen.len();
    if held != model.fixtures.len() {
        return Err(Error::Usage(format!(
            "{}: the checkpoint holds {held} fixtures, its scene {}",
            dir.join("checkpoint.bin").display(),
            model.fixtures.len()
        )));
    }
    super::signal::check("the resume's set-up (the specimen was ready)")?;
    // As the tension test's resume: the summary of where it stopped no
    // longer holds once it goes on.
    crate::io::remove_if_present(&dir.join("summary.json"))?;
    let mut cpu = CpuStepper::new(model);
    cpu.set_state(state);
    let (gpu, note) = super::backend::choose(opts, super::backend::Workload::Specimen)?;
    if let (Some(note), false) = (&note, opts.quiet) {
        eprintln!("note: {note}");
    }
    super::signal::check("the resume's set-up (opening the backend)")?;
    let stepper = super::engine::engine(gpu.as_ref(), cpu, opts.precision)?;
    let run_opts = RunOptions {
        checkpoint_every: meta.checkpoint_every,
        scene_toml: r.scene_toml,
        overrides: meta.overrides.clone(),
        ..opts.clone()
    };
    let seg = Segment {
        book,
        resolved_sha256: meta.resolved_sha256.clone(),
        gauge: super::lab::gauge_particles(lab, stepper.model())?,
    };
    let contacts = specimen.contacts.len();
    let report = drive(
        &scene,
        lab,
        stepper,
        contacts,
        &run_opts,
        dir.to_path_buf(),
        seg,
    );
    drop(lock);
    report.map(|r| LabResume::Ran(Box::new(r)))
}
