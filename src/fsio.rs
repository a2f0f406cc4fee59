//! File output below every room that writes (study stores, reports, Q tables): result files are
//! written atomically: a temporary file beside the target is created *before* the
//! work starts (so an unwritable path fails fast, with exit code 2, before any compute), filled, and
//! renamed over the target only when complete. A failed or interrupted run never leaves a partial file
//! under the target name.
//!
//! Two targets are not files to replace: `-` is standard output, and a path that exists but is not
//! a regular file (`/dev/stdout`, a named pipe, a device) is written in place, as command-line
//! tools do; renaming over it would replace the device or the symlink with a file.

use crate::Error;
use std::io::Write;
use std::path::{Path, PathBuf};
use tempfile::NamedTempFile;

pub struct AtomicFile {
    target: PathBuf,
    sink: Sink,
}

enum Sink {
    /// A temporary file beside the target, renamed over it on commit.
    Atomic(NamedTempFile),
    /// Standard output or a non-regular file, written as the work goes.
    Direct(Box<dyn Write>),
}

/// `e` without the path `tempfile` adds to it (" at path ..."): its wrapper type is private, so
/// the text is cut.
fn without_path(e: std::io::Error) -> std::io::Error {
    match e.to_string().rsplit_once(" at path ") {
        Some((head, _)) => std::io::Error::new(e.kind(), head.to_string()),
        None => e,
    }
}

/// Whether `path` means standard output (`-`).
pub fn is_stdout(path: &Path) -> bool {
    path.as_os_str() == "-"
}

impl AtomicFile {
    pub fn create(target: &Path) -> Result<Self, Error> {
        let write_err = |source| Error::Write {
            path: target.display().to_string(),
            source,
        };
        if is_stdout(target) {
            return Ok(AtomicFile {
                target: target.to_path_buf(),
                sink: Sink::Direct(Box::new(std::io::stdout())),
            });
        }
        // `metadata` follows symlinks: /dev/stdout is a symlink to a pipe, a tty or a file.
        if let Ok(md) = std::fs::metadata(target)
            && !md.is_file()
            && !md.is_dir()
        {
            let f = std::fs::OpenOptions::new()
                .write(true)
                .open(target)
                .map_err(write_err)?;
            return Ok(AtomicFile {
                target: target.to_path_buf(),
                sink: Sink::Direct(Box::new(f)),
            });
        }
        let dir = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if target.is_dir() {
            return Err(Error::Write {
                path: target.display().to_string(),
                source: std::io::Error::other("is a directory"),
            });
        }
        let mut builder = tempfile::Builder::new();
        builder.prefix(".ftql-").suffix(".tmp");
        // A temporary file is private (0600); a result file is an ordinary one: 0644, as a plain
        // `File::create` gives under the usual umask.
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            builder.permissions(std::fs::Permissions::from_mode(0o644));
        }
        // Missing folders are made, as a study's --out folder is (`prepare_dir`): every output
        // path behaves alike. One that cannot be made (a file in its way) is named.
        if !dir.is_dir() {
            std::fs::create_dir_all(&dir).map_err(|e| Error::Write {
                path: target.display().to_string(),
                source: std::io::Error::new(
                    e.kind(),
                    format!("cannot make its folder {}: {e}", dir.display()),
                ),
            })?;
        }
        // The temporary file is ours, not the user's: its error is told of the target alone.
        let tmp = builder
            .tempfile_in(&dir)
            .map_err(|e| write_err(without_path(e)))?;
        Ok(AtomicFile {
            target: target.to_path_buf(),
            sink: Sink::Atomic(tmp),
        })
    }

    /// The path the file will have, as the user gave it.
    pub fn target(&self) -> &Path {
        &self.target
    }

    pub fn writer(&mut self) -> &mut dyn Write {
        match &mut self.sink {
            Sink::Atomic(tmp) => tmp.as_file_mut(),
            Sink::Direct(w) => w,
        }
    }

    pub fn commit(self) -> Result<(), Error> {
        let target = self.target;
        let err = |source| Error::Write {
            path: target.display().to_string(),
            source,
        };
        match self.sink {
            Sink::Direct(mut w) => w.flush().map_err(err),
            Sink::Atomic(mut tmp) => {
                tmp.as_file_mut().flush().map_err(err)?;
                tmp.as_file().sync_all().map_err(err)?;
                tmp.persist(&target).map_err(|e| Error::Write {
                    path: target.display().to_string(),
                    source: e.error,
                })?;
                Ok(())
            }
        }
    }
}

/// Write `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let mut f = AtomicFile::create(path)?;
    f.writer().write_all(bytes).map_err(|source| Error::Write {
        path: path.display().to_string(),
        source,
    })?;
    f.commit()
}

/// Make sure `dir` exists and is writable, before any work starts.
pub fn prepare_dir(dir: &Path) -> Result<(), Error> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Write {
        path: dir.display().to_string(),
        source,
    })?;
    let probe = dir.join(".ftql-write-test");
    write_atomic(&probe, b"")?;
    let _ = std::fs::remove_file(probe);
    Ok(())
}
