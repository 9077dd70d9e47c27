//! The library's error type.
//!
//! Every error that comes from input says which file (when there is one), what was wrong and where
//! (byte offset, line, record or pipeline stage). The binary maps [`Error::is_input`] errors to exit
//! code 2 and everything else to 1.

use std::fmt;
use std::path::PathBuf;

/// Where in an input something was wrong.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Position {
    /// Nothing more precise than the file.
    None,
    /// A byte offset from the start of the file.
    Byte(u64),
    /// A 1-based line number of a text file.
    Line(u64),
    /// A 0-based record (point) index.
    Record(u64),
}

impl fmt::Display for Position {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Position::None => Ok(()),
            Position::Byte(b) => write!(f, " at byte {b}"),
            Position::Line(l) => write!(f, " at line {l}"),
            Position::Record(r) => write!(f, " at point {r}"),
        }
    }
}

/// Shows a path for messages, or `<input>` for in-memory data.
pub fn show_path(path: &Option<PathBuf>) -> String {
    match path {
        Some(p) => p.display().to_string(),
        None => "<input>".to_string(),
    }
}

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The file could not be opened, read or written.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    /// The file's content is not what its format requires.
    #[error("{}: {msg}{pos}", show_path(path))]
    Format {
        path: Option<PathBuf>,
        pos: Position,
        msg: String,
    },

    /// A pipeline stage could not proceed on this input (no floor found, too few points, ...).
    #[error("{}stage `{stage}` cannot proceed: {msg}", path.as_ref().map(|p| format!("{}: ", p.display())).unwrap_or_default())]
    Stage {
        path: Option<PathBuf>,
        stage: &'static str,
        msg: String,
    },

    /// An argument or option value is invalid (unknown EPSG code, bad control points, ...).
    #[error("{0}")]
    Invalid(String),

    /// The asset database rejected an operation or is not a wellbim GeoPackage.
    #[error("{}: {msg}", path.display())]
    Database { path: PathBuf, msg: String },

    /// A bug or an environment failure that is not the input's fault.
    #[error("internal error: {0}")]
    Internal(String),
}

impl Error {
    /// True when the error is the input's or the user's fault (exit code 2), false for internal ones.
    pub fn is_input(&self) -> bool {
        !matches!(self, Error::Internal(_))
    }

    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    pub fn format(path: Option<PathBuf>, pos: Position, msg: impl Into<String>) -> Self {
        Error::Format {
            path,
            pos,
            msg: msg.into(),
        }
    }

    pub fn stage(stage: &'static str, msg: impl Into<String>) -> Self {
        Error::Stage {
            path: None,
            stage,
            msg: msg.into(),
        }
    }

    /// Attaches a file path to a stage or format error that has none yet.
    pub fn with_path(self, p: impl Into<PathBuf>) -> Self {
        match self {
            Error::Stage {
                path: None,
                stage,
                msg,
            } => Error::Stage {
                path: Some(p.into()),
                stage,
                msg,
            },
            Error::Format { path: None, pos, msg } => Error::Format {
                path: Some(p.into()),
                pos,
                msg,
            },
            other => other,
        }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
