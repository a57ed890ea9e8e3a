//! Writing results: the voxel-map CSV, JSON summaries, and output files that appear
//! only when complete (written to a temporary file beside the target, then renamed).
//! Outputs that are not regular files (`/dev/null`, `/dev/stdout`, a named pipe, a
//! shell's `>(...)`) are written in place: renaming over them would replace a device
//! or a pipe by a file. The outputs of one run are opened before its work and
//! committed together ([`commit_all`]); [`check_distinct`] refuses a run whose paths
//! name one file twice.

pub mod csv;
pub mod meta;
pub mod paths;
pub mod vtk;

pub use paths::{check_distinct, read_limited, resolve_output, RunPath, MAX_CONFIG_BYTES};

use crate::error::{Error, Result};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The temporary files of outputs not yet committed, for [`remove_unfinished`].
static UNFINISHED: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Directories created for outputs not yet committed (removed if still empty).
static CREATED_DIRS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Removes the temporary files of every output not yet committed, then the directories
/// created for them that are left empty. For a process that is interrupted (a signal
/// handler), where no destructor will run; the outputs themselves are left as they
/// were. NB: [`commit_all`] holds the list while it renames, so a signal during the
/// renames waits for them: a run's outputs are then all in place, never some.
pub fn remove_unfinished() {
    let paths = UNFINISHED.lock().unwrap_or_else(|e| e.into_inner());
    for p in paths.iter() {
        let _ = std::fs::remove_file(p);
    }
    let dirs = CREATED_DIRS.lock().unwrap_or_else(|e| e.into_inner());
    for d in dirs.iter().rev() {
        let _ = std::fs::remove_dir(d);
    }
}

/// A directory created for a run's outputs: removed on drop if it is still empty,
/// unless [`CreatedDir::keep`] was called.
#[derive(Debug)]
pub struct CreatedDir(Option<PathBuf>);

impl CreatedDir {
    /// Creates `dir` (and its missing parents); the guard removes `dir` itself again
    /// if the run ends without committing. An existing directory is left alone.
    pub fn create(dir: &Path) -> std::io::Result<CreatedDir> {
        if dir.is_dir() {
            return Ok(CreatedDir(None));
        }
        std::fs::create_dir_all(dir)?;
        CREATED_DIRS
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(dir.to_path_buf());
        Ok(CreatedDir(Some(dir.to_path_buf())))
    }

    /// Keeps the directory: the run's outputs in it were committed.
    pub fn keep(mut self) {
        if let Some(d) = self.0.take() {
            forget_dir(&d);
        }
    }
}

fn forget_dir(d: &Path) {
    let mut dirs = CREATED_DIRS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(i) = dirs.iter().position(|p| p == d) {
        dirs.swap_remove(i);
    }
}

impl Drop for CreatedDir {
    fn drop(&mut self) {
        if let Some(d) = self.0.take() {
            forget_dir(&d);
            let _ = std::fs::remove_dir(&d);
        }
    }
}

/// Keeps a temporary file's path on the list of [`remove_unfinished`] while it lives.
#[derive(Debug)]
pub struct UnfinishedFile(PathBuf);

impl UnfinishedFile {
    fn new(path: &Path) -> Self {
        let mut paths = UNFINISHED.lock().unwrap_or_else(|e| e.into_inner());
        paths.push(path.to_path_buf());
        UnfinishedFile(path.to_path_buf())
    }
}

impl Drop for UnfinishedFile {
    fn drop(&mut self) {
        let mut paths = UNFINISHED.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(i) = paths.iter().position(|p| *p == self.0) {
            paths.swap_remove(i);
        }
    }
}

/// An output that is either standard output or a file that appears only on
/// [`Output::commit`]; dropped uncommitted, the temporary file is removed.
pub enum Output {
    /// Standard output.
    Stdout(BufWriter<std::io::Stdout>),
    /// A temporary file, renamed to `target` on commit.
    File {
        /// The temporary file.
        writer: BufWriter<tempfile::NamedTempFile>,
        /// Where it goes on commit.
        target: PathBuf,
        /// Keeps the temporary file on the list of [`remove_unfinished`].
        unfinished: UnfinishedFile,
    },
    /// An existing output that is not a regular file (a device, a pipe), written in
    /// place.
    Stream {
        /// The opened output.
        writer: BufWriter<std::fs::File>,
        /// Its path, for messages.
        target: PathBuf,
    },
}

impl Output {
    /// Opens `path` for writing (`-` is standard output). The temporary file is created in
    /// the target's directory so the final rename does not cross file systems; a
    /// symbolic link is followed, so the file it points to is replaced (or created, for
    /// a link whose target does not exist yet), never the link.
    /// An existing path that is not a regular file is opened and written in place.
    pub fn create(path: &Path) -> Result<Output> {
        if path == Path::new("-") {
            return Ok(Output::Stdout(BufWriter::new(std::io::stdout())));
        }
        // NB: metadata follows links: a link to a device is a device.
        let existing = std::fs::metadata(path).ok();
        if existing.as_ref().is_some_and(|m| m.is_dir()) {
            return Err(Error::io(
                "cannot write output",
                path,
                std::io::Error::new(std::io::ErrorKind::IsADirectory, "is a directory"),
            ));
        }
        let is_link = std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink());
        let target = match existing {
            Some(m) if !m.is_file() => return Self::in_place(path),
            // NB: a link to an existing file that cannot be named (`/dev/stdout` on a
            // deleted file) is written through, never replaced.
            Some(_) if is_link => match std::fs::canonicalize(path) {
                Ok(real) => real,
                Err(_) => return Self::in_place(path),
            },
            // A dangling link: write its target, so the link stays and points to it.
            None if is_link => resolve_output(path),
            _ => path.to_path_buf(),
        };
        let dir = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let mut builder = tempfile::Builder::new();
        builder.prefix(".cdpr-wfw-").suffix(".tmp");
        // NB: tempfile creates 0600 files; ask for 0666 so the umask decides, as for
        // any other file the user creates.
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            builder.permissions(std::fs::Permissions::from_mode(0o666));
        }
        let tmp = builder
            .tempfile_in(&dir)
            .map_err(|e| Error::io("cannot write output", path, e))?;
        let unfinished = UnfinishedFile::new(tmp.path());
        Ok(Output::File {
            writer: BufWriter::with_capacity(1 << 16, tmp),
            target,
            unfinished,
        })
    }

    /// Opens an existing output for writing in place.
    fn in_place(path: &Path) -> Result<Output> {
        let file = std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(|e| Error::io("cannot write output", path, e))?;
        Ok(Output::Stream {
            writer: BufWriter::with_capacity(1 << 16, file),
            target: path.to_path_buf(),
        })
    }

    /// Flushes what is written so far and, for an output still being staged in a
    /// temporary file, returns that file's path (to read back what was written before
    /// the output is committed). `None` for standard output and outputs written in place.
    pub fn staged_path(&mut self) -> Result<Option<PathBuf>> {
        let name = self.name();
        self.flush()
            .map_err(|e| Error::io("cannot write output", Path::new(&name), e))?;
        Ok(match self {
            Output::File { writer, .. } => Some(writer.get_ref().path().to_path_buf()),
            _ => None,
        })
    }

    /// Flushes and, for a file, renames it into place.
    pub fn commit(self) -> Result<()> {
        match self {
            Output::Stdout(mut w) => w
                .flush()
                .or_else(ignore_broken_pipe)
                .map_err(|e| Error::io("cannot write", Path::new("standard output"), e)),
            // NB: one file is a run of one output: the same staging and rename under
            // the signal handler's lock.
            file @ Output::File { .. } => commit_all(vec![file]),
            Output::Stream { mut writer, target } => writer
                .flush()
                .or_else(ignore_broken_pipe)
                .map_err(|e| Error::io("cannot write output", &target, e)),
        }
    }

    /// The path written to, for messages.
    pub fn name(&self) -> String {
        match self {
            Output::Stdout(_) => "standard output".into(),
            Output::File { target, .. } | Output::Stream { target, .. } => {
                target.display().to_string()
            }
        }
    }
}

/// Commits every output of a run together: first each is flushed (so a full disk or
/// any other write error stops the run before any output is replaced), then the files
/// are renamed into place one after the other while a signal handler's
/// [`remove_unfinished`] waits. On an error, the outputs not yet renamed are left as
/// they were and their temporary files removed.
pub fn commit_all(outputs: Vec<Output>) -> Result<()> {
    let mut staged = Vec::new();
    let mut guards = Vec::new();
    for out in outputs {
        match out {
            Output::File {
                writer,
                target,
                unfinished,
            } => {
                let tmp = writer
                    .into_inner()
                    .map_err(|e| Error::io("cannot write output", &target, e.into_error()))?;
                staged.push((tmp, target));
                guards.push(unfinished);
            }
            other => other.commit()?,
        }
    }
    // NB: the guards outlive the lock: their drop takes it too.
    let mut result = Ok(());
    {
        let mut list = UNFINISHED.lock().unwrap_or_else(|e| e.into_inner());
        for (tmp, target) in staged {
            let tmp_path = tmp.path().to_path_buf();
            if let Err(e) = tmp.persist(&target) {
                result = Err(Error::io("cannot write output", &target, e.error));
                break;
            }
            if let Some(i) = list.iter().position(|p| *p == tmp_path) {
                list.swap_remove(i);
            }
        }
    }
    drop(guards);
    result
}

fn ignore_broken_pipe(e: std::io::Error) -> std::io::Result<()> {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        Ok(())
    } else {
        Err(e)
    }
}

impl Write for Output {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self {
            Output::Stdout(w) => w.write(buf),
            Output::File { writer, .. } => writer.write(buf),
            Output::Stream { writer, .. } => writer.write(buf),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match self {
            Output::Stdout(w) => w.flush(),
            Output::File { writer, .. } => writer.flush(),
            Output::Stream { writer, .. } => writer.flush(),
        }
    }
}

/// Writes `value` as pretty JSON to `path` (atomically, like every output).
pub fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<()> {
    let out = Output::create(path)?;
    write_json_to(out, path, value)
}

/// Writes `value` as pretty JSON into an already opened output and commits it.
pub fn write_json_to(mut out: Output, path: &Path, value: &impl serde::Serialize) -> Result<()> {
    write_json_into(&mut out, path, value)?;
    out.commit()
}

/// Writes `value` as pretty JSON into an already opened output, not committing it.
pub fn write_json_into(out: &mut Output, path: &Path, value: &impl serde::Serialize) -> Result<()> {
    serde_json::to_writer_pretty(&mut *out, value)
        .map_err(|e| Error::io("cannot write", path, e.into()))?;
    out.write_all(b"\n")
        .map_err(|e| Error::io("cannot write", path, e))
}
