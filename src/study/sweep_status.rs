//! Where a sweep's variant stands (finished, resumable, fresh), read from
//! its folder, and the Markdown escaping of the sweep tables.

use std::path::Path;

/// Where a variant stands in its folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Status {
    /// Not run (or a failed run: run again from the start).
    Fresh,
    /// A checkpoint of an unfinished run: resume it.
    Resumable,
    /// Finished: skip it.
    Finished,
}

pub(super) fn status(dir: &Path) -> Status {
    // The tension test's and a lab run's summaries both say why they ended.
    let finished = crate::io::read_text_bounded(&dir.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|j| j.get("end_reason")?.as_str().map(str::to_string))
        .is_some_and(|end| {
            !end.starts_with("interrupted")
                && !end.starts_with("unstable")
                && !end.starts_with("stopped after")
        });
    if finished {
        Status::Finished
    } else if dir.join("checkpoint.bin").is_file() {
        Status::Resumable
    } else {
        Status::Fresh
    }
}

/// The summary of a variant folder whose run finished ([`status`]).
pub(super) fn finished_summary(dir: &Path) -> Option<serde_json::Value> {
    if status(dir) != Status::Finished {
        return None;
    }
    let text = crate::io::read_text_bounded(&dir.join("summary.json")).ok()?;
    serde_json::from_str(&text).ok()
}

/// One Markdown table row of `cells`, each escaped.
pub(super) fn md_row(cells: &[String]) -> String {
    let cells: Vec<String> = cells.iter().map(|c| md_escape(c)).collect();
    format!("| {} |", cells.join(" | "))
}

pub(super) fn md_escape(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}
