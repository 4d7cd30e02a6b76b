//! Atomic file writes: a uniquely named temporary file beside the target,
//! then a rename, so a crash, a full disk or Ctrl-C never leaves a
//! half-written output, and two writers of the same file (two processes
//! filling one specimen cache) never write into each other's temporary.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::{Error, Result};

/// Marks gkdem's temporary files: `.<file name>.<pid>.<n>.gkdem-tmp`.
const TMP_SUFFIX: &str = ".gkdem-tmp";

fn temporary_beside(path: &Path) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "file".into());
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    path.with_file_name(format!(".{name}.{}.{n}{TMP_SUFFIX}", std::process::id()))
}

/// Write `bytes` to `path` atomically. A failed write removes its
/// temporary file and names the target.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = temporary_beside(path);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}

/// A temporary file beside `target` for writers that want a path (the PNG
/// encoder): [`TempFile::commit`] renames it into place; dropping it
/// uncommitted (an error on the way) removes it.
#[derive(Debug)]
pub struct TempFile {
    tmp: PathBuf,
    target: PathBuf,
    committed: bool,
}

impl TempFile {
    /// A unique temporary path beside `target`, with `target`'s extension
    /// last (encoders choose the format by it).
    pub fn beside(target: &Path) -> Self {
        let mut tmp = temporary_beside(target);
        if let Some(ext) = target.extension() {
            let mut name = tmp.file_name().unwrap_or_default().to_os_string();
            name.push(".");
            name.push(ext);
            tmp = tmp.with_file_name(name);
        }
        Self {
            tmp,
            target: target.to_path_buf(),
            committed: false,
        }
    }

    /// Where to write.
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// Move the written file into place.
    pub fn commit(mut self) -> Result<()> {
        std::fs::rename(&self.tmp, &self.target).map_err(|e| Error::io(&self.target, e))?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Write a value as pretty JSON, atomically.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(|e| Error::Output {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    write_atomic(path, text.as_bytes())
}

/// Create a directory and its parents.
pub fn create_dir(path: &Path) -> Result<()> {
    use std::io::ErrorKind as K;
    std::fs::create_dir_all(path).map_err(|e| {
        // A file where the folder should be, or a place no folder can be
        // made, is the user's path to fix (exit 2), not a failed run.
        let in_the_way = path
            .ancestors()
            .find(|a| a.exists())
            .filter(|a| !a.is_dir());
        match (in_the_way, e.kind()) {
            (Some(file), _) => Error::Usage(format!(
                "{}: cannot be a folder: {} is a file",
                path.display(),
                file.display()
            )),
            (None, K::PermissionDenied | K::ReadOnlyFilesystem | K::NotFound) => {
                Error::Usage(format!(
                    "{}: cannot create this folder: {}",
                    path.display(),
                    crate::error::describe_io(&e)
                ))
            }
            _ => Error::io(path, e),
        }
    })
}

/// Remove the temporary files a killed process left in `dir` (only call
/// while holding the folder's [`super::DirLock`]: no live writer owns them).
pub fn remove_stale_temporaries(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let name = name.to_string_lossy();
        // Also the `<file>.<ext>.tmp` names of builds before the unique
        // temporaries (only gkdem's own extensions: a user's `notes.tmp` stays).
        let old_style = [
            ".csv.tmp",
            ".json.tmp",
            ".png.tmp",
            ".bin.tmp",
            ".vtk.tmp",
            ".vtu.tmp",
            ".mcap.tmp",
        ]
        .iter()
        .any(|s| name.ends_with(s));
        if name.ends_with(TMP_SUFFIX) || name.contains(".gkdem-tmp.") || old_style {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_folder_in_place_of_a_file_is_the_users_path_to_fix() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("afile");
        std::fs::write(&file, b"x").unwrap();
        for want in [file.clone(), file.join("below")] {
            let e = create_dir(&want).unwrap_err();
            assert_eq!(e.exit_code(), 2, "{e}");
            let text = e.to_string();
            assert!(text.contains("afile is a file"), "{text}");
        }
        let fine = dir.path().join("a/b");
        create_dir(&fine).unwrap();
        assert!(fine.is_dir());
    }

    #[test]
    fn a_failed_write_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        // The target is a directory: the rename fails after the write.
        let target = dir.path().join("taken");
        std::fs::create_dir(&target).unwrap();
        std::fs::write(target.join("x"), b"x").unwrap();
        assert!(write_atomic(&target, b"data").is_err());
        let left: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert_eq!(left, vec![std::ffi::OsString::from("taken")]);
    }

    #[test]
    fn writes_replace_whole_files() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.txt");
        write_atomic(&p, b"first, longer").unwrap();
        write_atomic(&p, b"second").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"second");
    }
}
