//! Atomic file output: everything orient writes goes to a temporary file in the target's
//! directory and is renamed over the target only when complete, so a failure (bad input row,
//! full disk, a crash) never leaves a truncated file or destroys the previous one.

use std::fs::{File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// A file being written; [`AtomicFile::commit`] makes it appear at its target path. Dropped
/// without `commit`, the temporary file is removed and the target is untouched.
#[derive(Debug)]
pub struct AtomicFile {
    target: PathBuf,
    tmp: Option<PathBuf>,
    file: Option<File>,
}

impl AtomicFile {
    /// Creates the temporary file `.<name>.<pid>.<n>.tmp` beside `target`.
    ///
    /// A symbolic link is followed (the file it points to is replaced, the link kept). A target
    /// that exists but is no regular file (a FIFO, `/dev/null`, a terminal) is written to
    /// directly, as a stream, since it cannot be replaced; so is `-`, standard output. A
    /// directory is refused. Errors name what failed; the caller adds the target path to its
    /// own error type.
    pub fn create(target: impl AsRef<Path>) -> io::Result<Self> {
        let mut target = target.as_ref().to_path_buf();
        if target.as_os_str() == "-" {
            target = PathBuf::from("/dev/stdout");
        }
        if let Ok(meta) = std::fs::symlink_metadata(&target)
            && meta.file_type().is_symlink()
            && let Ok(real) = std::fs::canonicalize(&target)
        {
            target = real;
        }
        if let Ok(meta) = std::fs::metadata(&target) {
            if meta.is_dir() {
                return Err(io::Error::other("the output path is a directory"));
            }
            if !meta.is_file() {
                // A stream: write straight to it.
                let file = OpenOptions::new().write(true).open(&target)?;
                return Ok(Self {
                    target,
                    tmp: None,
                    file: Some(file),
                });
            }
        }
        let name = target
            .file_name()
            .ok_or_else(|| io::Error::other("the output path has no file name"))?
            .to_string_lossy()
            .into_owned();
        let dir = match target.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let tmp = dir.join(format!(".{name}.{}.{n}.tmp", std::process::id()));
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .map_err(|e| {
                io::Error::new(
                    e.kind(),
                    format!("create temporary file {}: {e}", tmp.display()),
                )
            })?;
        Ok(Self {
            target,
            tmp: Some(tmp),
            file: Some(file),
        })
    }

    /// The target path.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Flushes, syncs and renames the temporary file over the target.
    pub fn commit(mut self) -> io::Result<()> {
        let mut file = self
            .file
            .take()
            .ok_or_else(|| io::Error::other("already committed"))?;
        file.flush()?;
        let Some(tmp) = self.tmp.take() else {
            // A stream target (see `create`): nothing to rename.
            return Ok(());
        };
        file.sync_all()?;
        drop(file);
        if let Err(e) = std::fs::rename(&tmp, &self.target) {
            let _ = std::fs::remove_file(&tmp);
            return Err(io::Error::new(
                e.kind(),
                format!("rename {} to the target: {e}", tmp.display()),
            ));
        }
        // Make the rename itself durable (best effort; not every platform opens directories).
        if let Some(dir) = self.target.parent().filter(|d| !d.as_os_str().is_empty())
            && let Ok(d) = File::open(dir)
        {
            let _ = d.sync_all();
        }
        Ok(())
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        // (`file` is `None` only after `commit`.)
        self.file
            .as_mut()
            .ok_or_else(|| io::Error::other("already committed"))?
            .write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.file.as_mut().map_or(Ok(()), |f| f.flush())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        self.file = None;
        if let Some(tmp) = self.tmp.take() {
            let _ = std::fs::remove_file(tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commit_replaces_and_drop_discards() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.txt");
        std::fs::write(&p, "old").unwrap();
        let mut f = AtomicFile::create(&p).unwrap();
        f.write_all(b"new but abandoned").unwrap();
        drop(f);
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "old");
        let mut f = AtomicFile::create(&p).unwrap();
        f.write_all(b"new").unwrap();
        f.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "new");
        // No temporary files left behind.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        assert!(AtomicFile::create(dir.path().join("missing/x")).is_err());
    }

    #[cfg(unix)]
    #[test]
    fn links_streams_and_directories() {
        let dir = tempfile::tempdir().unwrap();
        // A symbolic link: the file it points to is replaced, the link stays a link.
        let real = dir.path().join("real.txt");
        std::fs::write(&real, "old").unwrap();
        let link = dir.path().join("link.txt");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        let mut f = AtomicFile::create(&link).unwrap();
        f.write_all(b"new").unwrap();
        f.commit().unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read_to_string(&real).unwrap(), "new");
        // /dev/null is written to, not replaced, and no temporary file goes into /dev.
        let mut f = AtomicFile::create("/dev/null").unwrap();
        f.write_all(b"discarded").unwrap();
        f.commit().unwrap();
        assert!(!std::fs::metadata("/dev/null").unwrap().is_file());
        // A directory is refused.
        let e = AtomicFile::create(dir.path()).unwrap_err();
        assert!(e.to_string().contains("directory"), "{e}");
    }
}
