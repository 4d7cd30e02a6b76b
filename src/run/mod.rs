//! The driver: backend choice, the run itself, warnings, and its outputs.

pub mod backend;
pub mod bench;
mod book;
pub use book::post_peak_stop;
pub mod budget;
pub mod check;
mod checkpoint_meta;
pub mod embed;
pub mod engine;
pub mod info;
pub mod lab;
mod lab_checkpoint;
pub mod lab_resume;
mod options;
pub mod packing_report;
mod progress;
mod resume;
mod scene_run;
pub mod signal;
pub mod specimen;
mod summary;
pub use summary::rfc3339;
mod two_particle;
mod warnings;

pub use crate::record::{Sample, Summary};
pub use options::{Backend, RunOptions, RunReport, TwoParticleResult};
pub use progress::{Progress, PROGRESS_FILE};
pub use resume::{load_checkpoint, resume, resume_with, RESUME_KEYS};
pub use scene_run::{default_out_dir, run_lab_scene, run_scene};
pub use warnings::scene_warnings;
