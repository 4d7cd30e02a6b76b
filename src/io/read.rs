//! Bounded reads: every file gkdem reads back is a regular file of at
//! most a stated size, checked before a byte is read, and read with the
//! bound enforced (a file that grows while it is read, a FIFO, a device
//! such as `/dev/zero` or a folder is refused, never read without end).

use std::io::Read;
use std::path::Path;

use crate::error::{Error, Result};

/// Text files gkdem reads (scenes, studies, sweeps, summaries, calibration
/// and material files): 4 MiB is a thousand times the largest scene in
/// scenarios/, and small enough to hold in memory at once.
pub const MAX_TEXT_BYTES: u64 = 4 << 20;

/// Binary files gkdem reads back (checkpoints, specimen files): 64 GiB is
/// a state of ~3e8 contacts, beyond any specimen this machine kind can
/// hold; the bound is there to refuse devices and runaway files.
pub const MAX_BINARY_BYTES: u64 = 64 << 30;

/// The bytes of the regular file at `path`, at most `max` of them;
/// anything else is refused with exit 2 naming the path and what it is.
pub fn read_bounded(path: &Path, max: u64) -> Result<Vec<u8>> {
    let refuse = |why: String| Error::Usage(format!("{}: {why}", path.display()));
    // Looked at before it is opened: opening a FIFO blocks until a writer
    // comes, and a signal would not end that wait.
    if let Ok(meta) = std::fs::metadata(path) {
        if !meta.is_file() && !meta.is_dir() {
            return Err(refuse(
                "is not a regular file (a device, FIFO or socket); give a file".into(),
            ));
        }
    }
    let file = std::fs::File::open(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => refuse("no such file".into()),
        _ => refuse(format!("cannot read it: {}", crate::error::describe_io(&e))),
    })?;
    let meta = file
        .metadata()
        .map_err(|e| refuse(format!("cannot read it: {}", crate::error::describe_io(&e))))?;
    if meta.is_dir() {
        return Err(refuse("is a folder, not a file".into()));
    }
    if !meta.is_file() {
        return Err(refuse(
            "is not a regular file (a device, FIFO or socket); give a file".into(),
        ));
    }
    if meta.len() > max {
        return Err(refuse(format!(
            "{} bytes is too large for this kind of file (at most {max})",
            meta.len()
        )));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(max + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| refuse(format!("cannot read it: {}", crate::error::describe_io(&e))))?;
    if bytes.len() as u64 > max {
        return Err(refuse(format!(
            "grew past {max} bytes while it was read; give a file that is not being written"
        )));
    }
    Ok(bytes)
}

/// [`read_bounded`] as UTF-8 text (at most [`MAX_TEXT_BYTES`]).
pub fn read_text_bounded(path: &Path) -> Result<String> {
    let bytes = read_bounded(path, MAX_TEXT_BYTES)?;
    String::from_utf8(bytes).map_err(|e| {
        Error::Usage(format!(
            "{}: not UTF-8 text at byte {}",
            path.display(),
            e.utf8_error().valid_up_to()
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_folders_and_large_files_are_refused_unread() {
        let dir = tempfile::tempdir().unwrap();
        let e = read_bounded(dir.path(), 10).unwrap_err();
        assert!(e.to_string().contains("is a folder"), "{e}");
        let e = read_bounded(Path::new("/dev/zero"), 10).unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
        assert_eq!(e.exit_code(), 2);
        let p = dir.path().join("f");
        std::fs::write(&p, b"0123456789a").unwrap();
        let e = read_bounded(&p, 10).unwrap_err();
        assert!(e.to_string().contains("11 bytes is too large"), "{e}");
        assert_eq!(read_bounded(&p, 11).unwrap(), b"0123456789a");
    }
}
