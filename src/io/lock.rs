//! An exclusive lock on an output folder, so two runs never write into the
//! same folder (their CSVs, checkpoints and VTK snapshots would mix).

use std::fs::{File, OpenOptions};
use std::io::{Read as _, Seek as _, Write as _};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// The lock file in a locked folder; it holds the owner's process id.
pub const LOCK_FILE: &str = ".gkdem.lock";

/// Held while a run writes into a folder; released when dropped (and by the
/// operating system when the process dies, so a killed run never leaves a
/// folder locked).
#[derive(Debug)]
pub struct DirLock {
    _file: File,
    path: PathBuf,
}

impl DirLock {
    /// Take the lock on `dir` (created if missing), or refuse with the
    /// process that holds it (exit code 2).
    pub fn acquire(dir: &Path) -> Result<Self> {
        super::create_dir(dir)?;
        let path = dir.join(LOCK_FILE);
        // A holder removes the file as it lets go: a lock taken on the file
        // it had just removed is no lock, so take it again on the new one.
        for _ in 0..8 {
            let lock = Self::try_acquire(dir, &path)?;
            if lock.still_linked() {
                return Ok(lock);
            }
            std::mem::forget(lock);
        }
        Err(Error::Usage(format!(
            "{}: the folder's lock file keeps being replaced; is another gkdem starting and stopping here?",
            dir.display()
        )))
    }

    /// Whether the lock file at the path is still the one this lock holds.
    fn still_linked(&self) -> bool {
        #[cfg(unix)]
        {
            use std::os::unix::fs::MetadataExt as _;
            match (self._file.metadata(), std::fs::metadata(&self.path)) {
                (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
                _ => false,
            }
        }
        #[cfg(not(unix))]
        {
            true
        }
    }

    fn try_acquire(dir: &Path, path: &Path) -> Result<Self> {
        let path = path.to_path_buf();
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(|e| Error::io(&path, e))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let mut owner = String::new();
                let _ = file.read_to_string(&mut owner);
                let owner = owner.trim();
                return Err(Error::Usage(format!(
                    "{}: another gkdem run is writing into this folder ({}); wait for it, stop it, or choose another --out",
                    dir.display(),
                    if owner.is_empty() {
                        "process unknown".to_string()
                    } else {
                        format!("process {owner}")
                    }
                )));
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(Error::io(&path, e)),
        }
        // Only the lock holder writes its id.
        let _ = file.set_len(0);
        let _ = file.rewind();
        let _ = write!(file, "{}", std::process::id());
        let _ = file.flush();
        Ok(Self { _file: file, path })
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// A finished or failed run leaves no lock file behind: it is removed
/// while still locked, then the lock goes with the handle.
impl Drop for DirLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// The process id written by the run that holds `dir`'s lock now, if one
/// does (`"unknown"` when it wrote none); `None` when the folder is free.
pub fn held_by(dir: &Path) -> Option<String> {
    let path = dir.join(LOCK_FILE);
    let mut file = OpenOptions::new().read(true).write(true).open(&path).ok()?;
    match file.try_lock() {
        // Free: the probe's lock goes with the handle.
        Ok(()) => None,
        Err(std::fs::TryLockError::WouldBlock) => {
            let mut owner = String::new();
            let _ = file.read_to_string(&mut owner);
            let owner = owner.trim();
            Some(if owner.is_empty() {
                "unknown".into()
            } else {
                owner.to_string()
            })
        }
        Err(std::fs::TryLockError::Error(_)) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_is_refused_with_the_owner() {
        let dir = tempfile::tempdir().unwrap();
        let first = DirLock::acquire(dir.path()).unwrap();
        let e = DirLock::acquire(dir.path()).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        let msg = e.to_string();
        assert!(msg.contains(&std::process::id().to_string()), "{msg}");
        assert_eq!(held_by(dir.path()), Some(std::process::id().to_string()));
        drop(first);
        assert_eq!(held_by(dir.path()), None);
        DirLock::acquire(dir.path()).unwrap();
    }
}
