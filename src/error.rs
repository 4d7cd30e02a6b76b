//! The library's error type. Every variant says what to fix: which file, which
//! key, which value.

use std::path::PathBuf;

/// Errors of the gkdem library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scene or study file is invalid: names the file, the key path and why.
    #[error("{file}: `{key}`: {message}")]
    Scene {
        /// The file being read.
        file: String,
        /// Dotted key path of the bad value (e.g. `contacts.mastic_mastic.kelvin[0].modulus`).
        key: String,
        /// What is wrong, with the bad value.
        message: String,
    },
    /// A file could not be read or written.
    #[error("{}: {}", path.display(), describe_io(cause))]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error (shown in the message, so not chained again).
        cause: std::io::Error,
    },
    /// A command-line argument is invalid.
    #[error("{0}")]
    Usage(String),
    /// A run failed (numerical blow-up, unsupported setting, ...).
    #[error("{0}")]
    Run(String),
    /// The run was interrupted (Ctrl-C) after writing a checkpoint and its outputs.
    #[error("{0}")]
    Interrupted(String),
    /// Writing an output (plot, JSON, ...) failed.
    #[error("output {}: {message}", path.display())]
    Output {
        /// The output file.
        path: PathBuf,
        /// Why.
        message: String,
    },
}

impl Error {
    /// Process exit code: 2 for bad input (scene, study, arguments), 130 after
    /// Ctrl-C, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Scene { .. } | Error::Usage(_) => 2,
            // A folder that cannot be written, a file where a folder should
            // be (or the reverse): the user's set-up, not a failed run.
            Error::Io { cause, .. } if is_setup_error(cause) => 2,
            // The shell's convention for SIGINT.
            Error::Interrupted(_) => 130,
            _ => 1,
        }
    }

    /// A scene error at `key` in `file`.
    pub fn scene(
        file: impl Into<String>,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Error::Scene {
            file: shorten_values(&file.into()),
            key: shorten_values(&key.into()),
            message: shorten_values(&message.into()),
        }
    }

    /// A scene error raised while reading `context` (a study's or a sweep's
    /// variant): the file names both; any other error is unchanged.
    pub fn in_context(self, context: impl FnOnce(&str) -> String) -> Self {
        match self {
            Error::Scene { file, key, message } => Error::Scene {
                file: context(&file),
                key,
                message,
            },
            other => other,
        }
    }

    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            cause: source,
        }
    }
}

/// Whether an I/O error is the user's set-up (permissions, a read-only
/// file system, a file or folder where the other is expected).
fn is_setup_error(e: &std::io::Error) -> bool {
    use std::io::ErrorKind as K;
    matches!(
        e.kind(),
        K::PermissionDenied | K::ReadOnlyFilesystem | K::IsADirectory | K::NotADirectory
    )
}

/// The OS error without Rust's `(os error N)` suffix.
pub(crate) fn describe_io(e: &std::io::Error) -> String {
    let s = e.to_string();
    match s.find(" (os error ") {
        Some(i) => s[..i].to_string(),
        None => s,
    }
}

/// Shorten every backquoted value longer than [`MAX_SHOWN`] characters in
/// `message` (a pasted megabyte must not flood the terminal).
pub fn shorten_values(message: &str) -> String {
    let parts: Vec<&str> = message.split('`').collect();
    let mut out = String::with_capacity(message.len().min(4096));
    for (k, p) in parts.iter().enumerate() {
        if k > 0 {
            out.push('`');
        }
        let n = p.chars().count();
        if k % 2 == 1 && n > MAX_SHOWN {
            let head: String = p.chars().take(MAX_SHOWN / 2).collect();
            let tail: String = p.chars().skip(n - 20).collect();
            out.push_str(&format!("{head}…{tail} ({n} characters)"));
        } else if n > 4 * MAX_SHOWN {
            let head: String = p.chars().take(2 * MAX_SHOWN).collect();
            out.push_str(&format!("{head}… ({n} characters)"));
        } else {
            out.push_str(p);
        }
    }
    out
}

/// Values longer than this are shown shortened in error messages.
pub const MAX_SHOWN: usize = 200;

/// Result with the library's error.
pub type Result<T, E = Error> = std::result::Result<T, E>;
