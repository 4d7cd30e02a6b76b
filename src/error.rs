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
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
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
            file: file.into(),
            key: key.into(),
            message: message.into(),
        }
    }

    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}

/// Result with the library's error.
pub type Result<T, E = Error> = std::result::Result<T, E>;
