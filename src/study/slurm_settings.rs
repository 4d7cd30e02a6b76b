//! `[sweep.slurm]`: how a sweep's job array is submitted. Plain data,
//! read with the sweep file and used by the Slurm backend.

use serde::{Deserialize, Serialize};

/// How the array is submitted: `[sweep.slurm]` in the sweep file, each
/// field overridden by the matching `gkdem sweep` flag.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlurmSettings {
    /// `--partition` (default: the cluster's default partition).
    pub partition: Option<String>,
    /// `--time`, the limit of each task in Slurm's syntax (`02:00:00`,
    /// `1-00:00:00`); default: the partition's.
    pub time: Option<String>,
    /// `--cpus-per-task`; also the task's rayon thread count. Default 1:
    /// Slurm gives a task one CPU unless asked, and a run that used every
    /// core of a shared node would slow its neighbours.
    pub cpus_per_task: Option<u32>,
    /// `--gpus-per-task` (for `--backend gpu`); default none.
    pub gpus_per_task: Option<u32>,
    /// `--mem` of each task (`4G`); default: the cluster's.
    pub mem: Option<String>,
    /// Write a checkpoint every N steps (besides the one SIGTERM writes).
    pub checkpoint_every: Option<u64>,
    /// Further `sbatch` options, passed as given (`--account=x`, `--qos=y`).
    #[serde(default)]
    pub sbatch_args: Vec<String>,
}

impl SlurmSettings {
    /// These settings with every field `over` gives replacing ours
    /// (`sbatch_args` are appended).
    pub fn overridden_by(&self, over: &SlurmSettings) -> SlurmSettings {
        SlurmSettings {
            partition: over.partition.clone().or_else(|| self.partition.clone()),
            time: over.time.clone().or_else(|| self.time.clone()),
            cpus_per_task: over.cpus_per_task.or(self.cpus_per_task),
            gpus_per_task: over.gpus_per_task.or(self.gpus_per_task),
            mem: over.mem.clone().or_else(|| self.mem.clone()),
            checkpoint_every: over.checkpoint_every.or(self.checkpoint_every),
            sbatch_args: self
                .sbatch_args
                .iter()
                .chain(&over.sbatch_args)
                .cloned()
                .collect(),
        }
    }
}
