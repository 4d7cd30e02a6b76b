//! The ground floor: atomic file writing, directory creation and locking,
//! and the framed little-endian binary format (magic, version, length,
//! SHA-256) that every file gkdem reads back uses. Nothing here knows about
//! scenes, models or runs.

mod atomic;
pub mod binary;
mod lock;
mod read;
pub mod signal;

pub use atomic::{create_dir, remove_stale_temporaries, write_atomic, write_json, TempFile};
pub use lock::{held_by, DirLock};
pub use read::{read_bounded, read_text_bounded, MAX_BINARY_BYTES, MAX_TEXT_BYTES};

/// Remove the file at `path`; one that is not there is no error.
pub fn remove_if_present(path: &std::path::Path) -> crate::error::Result<()> {
    match std::fs::remove_file(path) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(crate::error::Error::io(path, e)),
    }
}
