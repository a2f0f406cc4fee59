//! File output below every room that writes (study stores, reports, Q tables): result files are
//! written atomically: a temporary file beside the target is created *before* the
//! work starts (so an unwritable path fails fast, with exit code 2, before any compute), filled, and
//! renamed over the target only when complete. A failed or interrupted run never leaves a partial file
//! under the target name.

use crate::Error;
use std::io::Write;
use std::path::{Path, PathBuf};
use tempfile::NamedTempFile;

pub struct AtomicFile {
    target: PathBuf,
    tmp: NamedTempFile,
}

impl AtomicFile {
    pub fn create(target: &Path) -> Result<Self, Error> {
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
        let tmp = builder.tempfile_in(&dir).map_err(|source| Error::Write {
            path: target.display().to_string(),
            source,
        })?;
        Ok(AtomicFile {
            target: target.to_path_buf(),
            tmp,
        })
    }

    pub fn writer(&mut self) -> &mut impl Write {
        self.tmp.as_file_mut()
    }

    pub fn commit(mut self) -> Result<(), Error> {
        let err = |source| Error::Write {
            path: self.target.display().to_string(),
            source,
        };
        self.tmp.as_file_mut().flush().map_err(err)?;
        self.tmp.as_file().sync_all().map_err(err)?;
        let target = self.target.clone();
        self.tmp.persist(&target).map_err(|e| Error::Write {
            path: target.display().to_string(),
            source: e.error,
        })?;
        Ok(())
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
