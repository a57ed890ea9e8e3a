//! The paths of one run: refusing a run that would write over its own input or write
//! two outputs into one file, resolving where an output really goes, and reading
//! inputs with a size limit.
//!
//! Two paths are the same file when they name the same device and inode (so hard
//! links, `./a` against `a` and symbolic links all count); an output that does not
//! exist yet is compared by its canonical parent directory and file name. Character
//! devices (`/dev/null`, a terminal) are exempt: writing to one destroys nothing and
//! two outputs on a terminal are both shown, so two outputs on `/dev/null` are
//! fine. Standard output (`-`) is the file it is connected to: two outputs on `-` are
//! refused when it is a file or a pipe (one would end in the middle of the other) and
//! allowed on a terminal or `/dev/null`. Two inputs may be one file (`compare A A`).

use crate::error::{Error, Result};
use std::io::Read;
use std::path::{Path, PathBuf};

/// The largest config file read (16 MiB): a config is a few kilobytes of TOML, and
/// reading without a limit lets `/dev/zero` or a wrong path fill the memory.
pub const MAX_CONFIG_BYTES: u64 = 16 << 20;

/// Symbolic links followed at most when resolving an output (as the kernel's 40).
const MAX_LINKS: usize = 40;

/// What a path is to a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Read by the run.
    Input,
    /// Written by the run (`-` is standard output).
    Output,
}

/// How the user gave a path: as a positional argument, by an option (its name, which
/// the caller writes as it likes, see [`Error::render`]), or as the sidecar of one.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Given {
    /// A positional argument, by its label: `CONFIG`, `PART`.
    Argument(String),
    /// An option, by its name: `output`, `summary`.
    Option(&'static str),
    /// The sidecar written beside the file of an option.
    SidecarOf(&'static str),
}

impl Given {
    /// How the path was given, with option names written by `option`.
    pub fn render(&self, option: &dyn Fn(&str) -> String) -> String {
        match self {
            Given::Argument(label) => label.clone(),
            Given::Option(name) => option(name),
            Given::SidecarOf(name) => format!("the sidecar of {}", option(name)),
        }
    }
}

/// One path of a run and the option or argument it came from, for messages.
#[derive(Debug, Clone)]
pub struct RunPath {
    /// How the user gave it.
    pub given: Given,
    /// The path.
    pub path: PathBuf,
    /// Read or written.
    pub role: Role,
}

impl RunPath {
    /// An input given as the positional argument `label`.
    pub fn input(label: impl Into<String>, path: &Path) -> RunPath {
        RunPath {
            given: Given::Argument(label.into()),
            path: path.to_path_buf(),
            role: Role::Input,
        }
    }

    /// An input given by the option `name`.
    pub fn input_option(name: &'static str, path: &Path) -> RunPath {
        RunPath {
            given: Given::Option(name),
            path: path.to_path_buf(),
            role: Role::Input,
        }
    }

    /// An output given by the option `name`.
    pub fn output(name: &'static str, path: &Path) -> RunPath {
        RunPath {
            given: Given::Option(name),
            path: path.to_path_buf(),
            role: Role::Output,
        }
    }

    /// The sidecar `path` written beside the output of the option `name`.
    pub fn sidecar_of(name: &'static str, path: &Path) -> RunPath {
        RunPath {
            given: Given::SidecarOf(name),
            path: path.to_path_buf(),
            role: Role::Output,
        }
    }
}

/// Refuses (a usage error, exit 2) a run in which an output is the same file as an
/// input or as another output, naming both paths and the options they came from.
/// Call it before anything is opened for writing. See the module doc for what counts
/// as the same file and what is exempt.
pub fn check_distinct(paths: &[RunPath]) -> Result<()> {
    let ids: Vec<Option<Identity>> = paths.iter().map(identify).collect();
    for i in 0..paths.len() {
        for j in i + 1..paths.len() {
            let (a, b) = (&paths[i], &paths[j]);
            if a.role == Role::Input && b.role == Role::Input {
                continue;
            }
            let (Some(ia), Some(ib)) = (&ids[i], &ids[j]) else {
                continue;
            };
            if ia.key != ib.key || ia.char_device {
                continue;
            }
            // Name the input first: it is the one that would be lost.
            let (first, second) = if b.role == Role::Input {
                (b, a)
            } else {
                (a, b)
            };
            let why = if first.role == Role::Input {
                "writing the output would destroy the input"
            } else {
                "one output would overwrite the other"
            };
            return Err(Error::SameFile {
                first: first.given.clone(),
                first_path: shown(&first.path),
                second: second.given.clone(),
                second_path: shown(&second.path),
                why,
            });
        }
    }
    Ok(())
}

fn shown(p: &Path) -> String {
    if p == Path::new("-") {
        "- (standard output)".into()
    } else {
        p.display().to_string()
    }
}

/// Where writing `path` lands: symbolic links are followed, also a dangling one (to the
/// file it names, which writing creates). A path that is not a link is returned as is.
pub fn resolve_output(path: &Path) -> PathBuf {
    let mut p = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        match std::fs::read_link(&p) {
            Ok(target) => {
                p = match p.parent() {
                    Some(dir) if target.is_relative() => dir.join(target),
                    _ => target,
                }
            }
            Err(_) => return p,
        }
    }
    p
}

/// A file's identity for [`check_distinct`].
#[derive(Debug, PartialEq)]
struct Identity {
    key: Key,
    char_device: bool,
}

#[derive(Debug, PartialEq)]
enum Key {
    /// An existing file: device and inode (the canonical path off Unix).
    Node(u64, u64),
    Path(PathBuf),
}

fn identify(p: &RunPath) -> Option<Identity> {
    if p.role == Role::Output && p.path == Path::new("-") {
        return stdout_metadata().map(|m| of_metadata(&m, &p.path));
    }
    let path = match p.role {
        Role::Output => resolve_output(&p.path),
        Role::Input => p.path.clone(),
    };
    match std::fs::metadata(&path) {
        Ok(m) => Some(of_metadata(&m, &path)),
        // A missing input fails when it is read, with its own message.
        Err(_) if p.role == Role::Input => None,
        Err(_) => Some(Identity {
            key: Key::Path(would_be(&path)),
            char_device: false,
        }),
    }
}

/// The canonical path a file not yet created would have.
fn would_be(path: &Path) -> PathBuf {
    let name = path.file_name().map(PathBuf::from);
    let parent = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    match (std::fs::canonicalize(&parent), name) {
        (Ok(dir), Some(name)) => dir.join(name),
        _ => std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf()),
    }
}

#[cfg(unix)]
fn of_metadata(m: &std::fs::Metadata, _path: &Path) -> Identity {
    use std::os::unix::fs::{FileTypeExt, MetadataExt};
    Identity {
        key: Key::Node(m.dev(), m.ino()),
        char_device: m.file_type().is_char_device(),
    }
}

#[cfg(not(unix))]
fn of_metadata(_m: &std::fs::Metadata, path: &Path) -> Identity {
    Identity {
        key: Key::Path(std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())),
        char_device: false,
    }
}

/// What standard output is connected to (`None` if it is closed or unknown).
fn stdout_metadata() -> Option<std::fs::Metadata> {
    #[cfg(unix)]
    {
        use std::os::fd::AsFd;
        let fd = std::io::stdout().as_fd().try_clone_to_owned().ok()?;
        std::fs::File::from(fd).metadata().ok()
    }
    #[cfg(not(unix))]
    {
        None
    }
}

/// Reads `path` as UTF-8 text of at most `limit` bytes (through a bounded reader, so a
/// device that never ends is refused after `limit` bytes). `what` names the file in
/// messages, e.g. "config".
pub fn read_limited(path: &Path, limit: u64, what: &str) -> Result<String> {
    let file = std::fs::File::open(path).map_err(|e| Error::io("cannot read", path, e))?;
    let mut bytes = Vec::new();
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io("cannot read", path, e))?;
    if bytes.len() as u64 > limit {
        return Err(Error::data(
            path.display().to_string(),
            None,
            None,
            format!(
                "the {what} is larger than {}, the limit for a {what}; is it the right file?",
                if limit >= 1 << 20 {
                    format!("{} MiB", limit >> 20)
                } else {
                    format!("{limit} bytes")
                }
            ),
            "",
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        Error::data(
            path.display().to_string(),
            None,
            None,
            format!(
                "the {what} is not UTF-8 text (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ),
            "",
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_output_on_an_input_or_another_output_is_refused_naming_both() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.toml");
        std::fs::write(&a, "x").unwrap();
        let e = check_distinct(&[
            RunPath::input("CONFIG", &a),
            RunPath::output("output", &dir.path().join(".").join("a.toml")),
        ])
        .unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("CONFIG") && msg.contains("`output`"), "{msg}");
        assert!(msg.contains("destroy the input"), "{msg}");
        // Two outputs not created yet, one through `..`.
        let sub = dir.path().join("sub");
        std::fs::create_dir(&sub).unwrap();
        let e = check_distinct(&[
            RunPath::output("output", &dir.path().join("x.csv")),
            RunPath::output("summary", &sub.join("..").join("x.csv")),
        ])
        .unwrap_err();
        assert!(e.to_string().contains("overwrite the other"), "{e}");
        // Distinct files, two reads of one input, and /dev/null twice are fine.
        check_distinct(&[
            RunPath::input("REFERENCE", &a),
            RunPath::input("NEW", &a),
            RunPath::output("report", &dir.path().join("r.json")),
        ])
        .unwrap();
        if Path::new("/dev/null").exists() {
            check_distinct(&[
                RunPath::output("output", Path::new("/dev/null")),
                RunPath::output("summary", Path::new("/dev/null")),
            ])
            .unwrap();
        }
    }

    #[cfg(unix)]
    #[test]
    fn links_to_an_input_are_the_input() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.csv");
        std::fs::write(&a, "x").unwrap();
        let hard = dir.path().join("hard.csv");
        std::fs::hard_link(&a, &hard).unwrap();
        let soft = dir.path().join("soft.csv");
        std::os::unix::fs::symlink("a.csv", &soft).unwrap();
        for out in [&hard, &soft] {
            assert!(
                check_distinct(&[RunPath::input("A", &a), RunPath::output("output", out)]).is_err()
            );
        }
        // A dangling link resolves to the file it names.
        let dangling = dir.path().join("dangling.csv");
        std::os::unix::fs::symlink("target.csv", &dangling).unwrap();
        assert_eq!(resolve_output(&dangling), dir.path().join("target.csv"));
        assert!(check_distinct(&[
            RunPath::output("output", &dangling),
            RunPath::output("summary", &dir.path().join("target.csv")),
        ])
        .is_err());
    }

    #[test]
    fn a_read_stops_at_the_limit() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("c.toml");
        std::fs::write(&p, "a = 1\n").unwrap();
        assert_eq!(read_limited(&p, 6, "config").unwrap(), "a = 1\n");
        let e = read_limited(&p, 5, "config").unwrap_err();
        assert!(e.to_string().contains("larger than"), "{e}");
    }
}
