//! Many runs at once: parameter sweeps (`gkdem sweep`, local or one Slurm
//! job array), the paper's figure studies (sweep files whose variants name
//! their scenes and panels, `gkdem study`), the error-vs-run-time study,
//! and the paper's cases run to their ends (`gkdem reproduce`).

pub mod case_state;
pub mod cases;
pub mod error_vs_time;
pub mod errors;
pub mod publish_guard;
pub mod report;
pub mod reproduce;
pub mod shared_state;
pub mod slurm;
pub mod slurm_settings;
pub mod sweep;
mod sweep_lab;
mod sweep_status;

/// A folder-name fragment of `text`: lowercase ASCII letters and digits
/// (and the characters in `keep`), every other run of characters one `_`,
/// at most `max` characters.
pub(crate) fn slug(text: &str, keep: &[char], max: usize) -> String {
    let mut s: String = text
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || keep.contains(&c) {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    while s.contains("__") {
        s = s.replace("__", "_");
    }
    s.trim_matches('_').chars().take(max).collect()
}
