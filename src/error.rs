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
    /// True if the value came from an override (`set`) rather than from the file.
    pub from_set: bool,
}

impl ConfigIssue {
    /// An issue of `key` (empty for the whole file) at `line`, its value from the file.
    pub fn new(key: impl Into<String>, line: Option<usize>, message: impl Into<String>) -> Self {
        ConfigIssue {
            key: key.into(),
            line,
            message: message.into(),
            from_set: false,
        }
    }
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

impl ConfigError {
    /// The message, with the override option written by `option` (see [`Error::render`]).
    pub fn render(&self, option: &dyn Fn(&str) -> String) -> String {
        use std::fmt::Write;
        let n = self.issues.len();
        let mut f = format!(
            "invalid config {}: {} problem{}",
            self.file,
            n,
            if n == 1 { "" } else { "s" }
        );
        for issue in &self.issues {
            let _ = write!(f, "\n  {}", self.file);
            if let Some(line) = issue.line {
                let _ = write!(f, ":{line}");
            }
            if issue.key.is_empty() {
                let _ = write!(f, ": {}", issue.message);
            } else {
                let _ = write!(f, ": `{}`: {}", issue.key, issue.message);
            }
            if issue.from_set {
                let _ = write!(f, " (value from {})", option("set"));
            }
        }
        f
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.render(&|n| format!("`{n}`")))
    }
}

/// Errors of the library. A grid point that is infeasible is data, never an error.
///
/// Messages never spell a command-line flag: an option is reported by its *name*
/// (`threads`, `shard`), and [`Error::render`] lets the caller say how a name is
/// written (the binary writes `--threads`). `Display` writes names as `` `threads` ``.
#[derive(Debug)]
pub enum Error {
    /// The configuration is unreadable or invalid (exit code 2).
    Config(ConfigError),
    /// A data file (voxel map, measurements, sidecar, series) is malformed or unusable
    /// (exit code 2).
    Data {
        /// The file.
        file: String,
        /// 1-based line, when known.
        line: Option<u64>,
        /// The column (or columns, comma-separated), when one is to blame.
        column: Option<String>,
        /// What was found wrong.
        problem: String,
        /// What is expected instead (empty when the problem says it).
        expected: String,
    },
    /// An option has a value that is not allowed (exit code 2).
    Option {
        /// The option's name, without any prefix: `threads`, `set`, `accel-along`.
        name: &'static str,
        /// The value given, as the user wrote it (or as it reads).
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// Two options that cannot go together (exit code 2).
    Combination {
        /// The option that was refused.
        option: &'static str,
        /// The option it conflicts with, or needs.
        other: &'static str,
        /// Why, and what to do instead.
        reason: String,
    },
    /// Two inputs that are each valid but do not belong together (exit code 2): for
    /// example two voxel maps of robots with different cable counts.
    Mismatch(String),
    /// A run would write an output over one of its inputs or over another output
    /// (exit code 2).
    SameFile {
        /// How the first path was given (the input, when one is involved).
        first: crate::export::paths::Given,
        /// The first path, as shown.
        first_path: String,
        /// How the second path was given.
        second: crate::export::paths::Given,
        /// The second path, as shown.
        second_path: String,
        /// What would be lost.
        why: &'static str,
    },
    /// A file could not be read or written (exit code 2: it names the user's path).
    Io {
        /// What was being done, for example "cannot read".
        action: &'static str,
        /// The path involved.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A request the input makes that cannot be met, and that belongs to no file, key
    /// or option (exit code 2): for example a simulation that finds too few poses with
    /// positive tensions in its box. NB: free text because each case is a sentence of
    /// its own; a data file, a config key or an option is never reported here.
    Unmet(String),
    /// Something that should not happen did (exit code 1).
    Internal(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Config(c) => c.fmt(f),
            Error::Data {
                file,
                line,
                column,
                problem,
                expected,
            } => DataDisplay {
                file,
                line: *line,
                column: column.as_deref(),
                problem,
                expected,
            }
            .fmt(f),
            Error::Option { .. } | Error::Combination { .. } | Error::SameFile { .. } => {
                f.write_str(&self.render(&|n| format!("`{n}`")))
            }
            Error::Mismatch(m) | Error::Unmet(m) => f.write_str(m),
            Error::Io {
                action,
                path,
                source,
            } => write!(f, "{action} {path}: {source}"),
            Error::Internal(m) => write!(f, "internal error: {m}"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// How a [`Error::Data`] reads: `file:L: column `c`: problem: expected E`, as a
/// config issue does.
struct DataDisplay<'a> {
    file: &'a str,
    line: Option<u64>,
    column: Option<&'a str>,
    problem: &'a str,
    expected: &'a str,
}

impl fmt::Display for DataDisplay<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        match self.column {
            // NB: a position is three columns at once.
            Some(c) if c.contains(',') => write!(f, ": columns {c}")?,
            Some(c) => write!(f, ": column `{c}`")?,
            None => {}
        }
        write!(f, ": {}", self.problem)?;
        if !self.expected.is_empty() {
            write!(f, ": expected {}", self.expected)?;
        }
        Ok(())
    }
}

impl Error {
    /// The process exit code for this error: 2 for bad input, 1 for internal failures.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Config(_)
            | Error::Data { .. }
            | Error::Option { .. }
            | Error::Combination { .. }
            | Error::Mismatch(_)
            | Error::SameFile { .. }
            | Error::Io { .. }
            | Error::Unmet(_) => 2,
            Error::Internal(_) => 1,
        }
    }

    /// The message, with every option name written by `option` (the binary passes
    /// `|n| format!("--{n}")`).
    pub fn render(&self, option: &dyn Fn(&str) -> String) -> String {
        match self {
            Error::Option {
                name,
                value,
                allowed,
            } => {
                if value.is_empty() {
                    format!("{}: {allowed}", option(name))
                } else {
                    format!("{} {value}: {allowed}", option(name))
                }
            }
            Error::Combination {
                option: a,
                other: b,
                reason,
            } => format!(
                "{} and {} cannot be combined: {reason}",
                option(a),
                option(b)
            ),
            Error::SameFile {
                first,
                first_path,
                second,
                second_path,
                why,
            } => {
                let (a, b) = (first.render(option), second.render(option));
                format!("{a} {first_path} and {b} {second_path} are the same file: {why}; give {b} another path")
            }
            Error::Config(c) => c.render(option),
            other => other.to_string(),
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

    /// A problem of the data file `file`, at `line` (when known) and `column` (when
    /// one is to blame).
    pub fn data(
        file: impl Into<String>,
        line: Option<u64>,
        column: Option<&str>,
        problem: impl Into<String>,
        expected: impl Into<String>,
    ) -> Self {
        Error::Data {
            file: file.into(),
            line,
            column: column.map(str::to_string),
            problem: problem.into(),
            expected: expected.into(),
        }
    }

    /// An option `name` whose `value` is not allowed; `allowed` says what is.
    pub fn option(
        name: &'static str,
        value: impl fmt::Display,
        allowed: impl Into<String>,
    ) -> Self {
        Error::Option {
            name,
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::paths::Given;

    fn dashes(n: &str) -> String {
        format!("--{n}")
    }

    #[test]
    fn exit_codes_follow_from_the_variant() {
        let io = || std::io::Error::other("x");
        for (e, code) in [
            (Error::data("m.csv", Some(3), Some("t1"), "p", "e"), 2),
            (Error::option("threads", 0, "must be at least 1"), 2),
            (Error::Mismatch("m".into()), 2),
            (Error::Unmet("u".into()), 2),
            (Error::io("cannot read", Path::new("a"), io()), 2),
            (Error::Internal("i".into()), 1),
        ] {
            assert_eq!(e.exit_code(), code, "{e}");
        }
    }

    #[test]
    fn data_errors_name_file_line_and_column() {
        let e = Error::data(
            "m.csv",
            Some(3),
            Some("t1"),
            "cannot parse \"x\"",
            "a number",
        );
        assert_eq!(
            e.to_string(),
            "m.csv:3: column `t1`: cannot parse \"x\": expected a number"
        );
        let e = Error::data("m.csv", None, Some("x,y,z"), "twice", "");
        assert_eq!(e.to_string(), "m.csv: columns x,y,z: twice");
    }

    #[test]
    fn option_names_are_written_by_the_caller() {
        let e = Error::option("threads", 0, "must be at least 1");
        assert_eq!(e.to_string(), "`threads` 0: must be at least 1");
        assert_eq!(e.render(&dashes), "--threads 0: must be at least 1");
        let e = Error::Combination {
            option: "refine",
            other: "shard",
            reason: "r".into(),
        };
        assert_eq!(
            e.render(&dashes),
            "--refine and --shard cannot be combined: r"
        );
        let e = Error::SameFile {
            first: Given::Argument("CONFIG".into()),
            first_path: "a".into(),
            second: Given::SidecarOf("output"),
            second_path: "a".into(),
            why: "w",
        };
        assert_eq!(
            e.render(&dashes),
            "CONFIG a and the sidecar of --output a are the same file: w; give the sidecar of --output another path"
        );
        let mut issue = ConfigIssue::new("grid.step", Some(4), "must be > 0, got 0");
        issue.from_set = true;
        let e = Error::Config(ConfigError {
            file: "c.toml".into(),
            issues: vec![issue],
        });
        assert!(!e.to_string().contains("--"), "{e}");
        assert!(
            e.render(&dashes)
                .ends_with("c.toml:4: `grid.step`: must be > 0, got 0 (value from --set)"),
            "{}",
            e.render(&dashes)
        );
    }
}
