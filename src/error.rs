//! The library's one error type. Config errors carry the file, the dotted key and, where
//! the parser gives it, the line; every variant knows the process exit code it maps to.

use std::fmt;
use std::path::Path;

/// One problem found in a configuration: which key, where, and what was wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigIssue {
    /// Dotted key path, for example `grid.step` or `cables[2].axis`.
    pub key: String,
    /// 1-based line in the config file, when known.
    pub line: Option<usize>,
    /// What was wrong and what is expected.
    pub message: String,
}

/// All problems found in one configuration file, reported together.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigError {
    /// The file the configuration came from.
    pub file: String,
    /// Every issue found: unknown keys first (by line), then the values in the order
    /// their keys appear in the schema.
    pub issues: Vec<ConfigIssue>,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.issues.len();
        write!(
            f,
            "invalid config {}: {} problem{}",
            self.file,
            n,
            if n == 1 { "" } else { "s" }
        )?;
        for issue in &self.issues {
            write!(f, "\n  {}", self.file)?;
            if let Some(line) = issue.line {
                write!(f, ":{line}")?;
            }
            if issue.key.is_empty() {
                write!(f, ": {}", issue.message)?;
            } else {
                write!(f, ": `{}`: {}", issue.key, issue.message)?;
            }
        }
        Ok(())
    }
}

/// Errors of the library. A grid point that is infeasible is data, never an error.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The configuration is unreadable or invalid (exit code 2).
    #[error("{0}")]
    Config(ConfigError),
    /// A file could not be read or written (exit code 2: it names the user's path).
    #[error("{action} {path}: {source}")]
    Io {
        /// What was being done, for example "cannot read".
        action: &'static str,
        /// The path involved.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A command-line argument is invalid (exit code 2).
    #[error("{0}")]
    Usage(String),
    /// Something that should not happen did (exit code 1).
    #[error("internal error: {0}")]
    Internal(String),
}

impl Error {
    /// The process exit code for this error: 2 for bad input, 1 for internal failures.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Internal(_) => 1,
            _ => 2,
        }
    }

    /// An I/O error on `path`.
    pub fn io(action: &'static str, path: &Path, source: std::io::Error) -> Self {
        Error::Io {
            action,
            path: path.display().to_string(),
            source,
        }
    }
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
