//! Atomic file output: everything orient writes goes to a temporary file in the target's
//! directory and is renamed over the target only when complete, so a failure (bad input row,
//! full disk, a crash) never leaves a truncated file or destroys the previous one.

use std::fs::{File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard};

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// The temporary files of this process not yet committed or dropped, for
/// [`discard_temporaries`].
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn live() -> MutexGuard<'static, Vec<PathBuf>> {
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

/// Removes every temporary file of this process (for a signal handler that is about to end
/// the process: SIGINT, SIGTERM). The returned guard keeps any other thread from creating a
/// new one until it is dropped, so end the process while holding it.
pub fn discard_temporaries() -> TemporariesDiscarded {
    let mut g = live();
    for p in g.drain(..) {
        let _ = std::fs::remove_file(p);
    }
    TemporariesDiscarded(g)
}

/// See [`discard_temporaries`].
pub struct TemporariesDiscarded(#[allow(dead_code)] MutexGuard<'static, Vec<PathBuf>>);

impl std::fmt::Debug for TemporariesDiscarded {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("TemporariesDiscarded")
    }
}

/// The process id in a temporary file name `.<name>.<pid>.<n>.tmp`.
fn temporary_pid(file_name: &str) -> Option<u32> {
    let rest = file_name.strip_prefix('.')?.strip_suffix(".tmp")?;
    let mut parts = rest.rsplitn(3, '.');
    let n = parts.next()?;
    let pid = parts.next()?;
    let name = parts.next()?;
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    (!name.is_empty() && digits(n) && digits(pid))
        .then(|| pid.parse().ok())
        .flatten()
}

/// Whether process `pid` runs (or may: when in doubt, yes).
#[cfg(unix)]
fn process_alive(pid: u32) -> bool {
    let Ok(pid) = libc::pid_t::try_from(pid) else {
        return true;
    };
    if pid <= 0 {
        return true;
    }
    // SAFETY: signal 0 only checks whether the process exists; nothing is sent.
    let r = unsafe { libc::kill(pid, 0) };
    r == 0 || std::io::Error::last_os_error().raw_os_error() != Some(libc::ESRCH)
}

#[cfg(not(unix))]
fn process_alive(_pid: u32) -> bool {
    true
}

/// Removes the temporary files (`.<name>.<pid>.<n>.tmp`, regular files) that processes no
/// longer running left in `dir` (killed with SIGKILL, a power cut). Returns how many.
pub fn remove_stale_temporaries(dir: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let me = std::process::id();
    let mut removed = 0;
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(pid) = name.to_str().and_then(temporary_pid) else {
            continue;
        };
        if pid == me || process_alive(pid) {
            continue;
        }
        if e.file_type().is_ok_and(|t| t.is_file()) && std::fs::remove_file(e.path()).is_ok() {
            removed += 1;
        }
    }
    removed
}

/// A file being written; [`AtomicFile::commit`] makes it appear at its target path. Dropped
/// without `commit`, the temporary file is removed and the target is untouched.
#[derive(Debug)]
pub struct AtomicFile {
    target: PathBuf,
    tmp: Option<PathBuf>,
    file: Option<File>,
    /// Bytes written, and how many of them were handed to the disk early ([`WRITEBACK`]).
    written: u64,
    handed: u64,
}

/// A temporary file hands what it holds to the disk every this many bytes (Linux
/// `sync_file_range(2)` with `SYNC_FILE_RANGE_WRITE`: the writeback starts and the call
/// returns; nothing waits for it). The disk then writes while the program computes, and the
/// `fsync` of [`AtomicFile::commit`] waits only for the last piece instead of the whole file
/// (for the 400 MB of `orient fuse` on a million rows, most of a second on this machine).
pub const WRITEBACK: u64 = 8 << 20;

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
                    written: 0,
                    handed: 0,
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
        remove_stale_temporaries(&dir);
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let tmp = dir.join(format!(".{name}.{}.{n}.tmp", std::process::id()));
        // Registered while it is created: a signal handler's `discard_temporaries` sees it.
        let mut registry = live();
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
        registry.push(tmp.clone());
        drop(registry);
        Ok(Self {
            target,
            tmp: Some(tmp),
            file: Some(file),
            written: 0,
            handed: 0,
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
        if let Err(e) = file.sync_all() {
            self.tmp = Some(tmp);
            return Err(e);
        }
        drop(file);
        let mut registry = live();
        registry.retain(|p| p != &tmp);
        let renamed = std::fs::rename(&tmp, &self.target);
        drop(registry);
        if let Err(e) = renamed {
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

impl AtomicFile {
    /// Starts the writeback of what was written since the last time, once that is at least
    /// [`WRITEBACK`] bytes (a temporary file on Linux; elsewhere, and for a stream, nothing).
    fn hand_to_disk(&mut self) {
        if self.written - self.handed < WRITEBACK || self.tmp.is_none() {
            return;
        }
        #[cfg(target_os = "linux")]
        if let Some(f) = &self.file {
            use std::os::fd::AsRawFd;
            let (from, len) = (self.handed, self.written - self.handed);
            if let (Ok(from), Ok(len)) = (i64::try_from(from), i64::try_from(len)) {
                // SAFETY: the descriptor is open (owned by `f`); the call only starts the
                // writeback of that byte range. Its result is a hint's: ignored (the
                // `fsync` of `commit` reports any error).
                unsafe {
                    libc::sync_file_range(f.as_raw_fd(), from, len, libc::SYNC_FILE_RANGE_WRITE);
                }
            }
        }
        self.handed = self.written;
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        // (`file` is `None` only after `commit`.)
        let n = self
            .file
            .as_mut()
            .ok_or_else(|| io::Error::other("already committed"))?
            .write(buf)?;
        self.written += n as u64;
        self.hand_to_disk();
        Ok(n)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.file.as_mut().map_or(Ok(()), |f| f.flush())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        self.file = None;
        if let Some(tmp) = self.tmp.take() {
            let mut registry = live();
            registry.retain(|p| p != &tmp);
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

    /// A file of several [`WRITEBACK`] pieces (handed to the disk early on Linux) commits
    /// whole, and an abandoned one still leaves nothing.
    #[test]
    fn large_files_commit_whole() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("big.bin");
        let piece: Vec<u8> = (0..=255u8).cycle().take(1 << 20).collect();
        let pieces = (2 * WRITEBACK as usize).div_ceil(piece.len()) + 1;
        let mut f = AtomicFile::create(&p).unwrap();
        for _ in 0..pieces {
            f.write_all(&piece).unwrap();
        }
        drop(f);
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
        let mut f = AtomicFile::create(&p).unwrap();
        for _ in 0..pieces {
            f.write_all(&piece).unwrap();
        }
        f.commit().unwrap();
        let back = std::fs::read(&p).unwrap();
        assert_eq!(back.len(), pieces * piece.len());
        assert!(back.chunks(piece.len()).all(|c| c == piece));
    }

    #[test]
    fn temporary_names() {
        assert_eq!(temporary_pid(".out.csv.1234.0.tmp"), Some(1234));
        assert_eq!(temporary_pid(".a.b.c.99.17.tmp"), Some(99));
        for not in [
            "out.csv.1234.0.tmp",
            ".out.csv.x.0.tmp",
            "..1.2.tmp",
            ".out.csv.tmp",
        ] {
            assert_eq!(temporary_pid(not), None, "{not}");
        }
    }

    /// A temporary file of a process that no longer runs goes at the next `create` into its
    /// folder; one of a live process (this one's parent) and other files stay.
    #[cfg(unix)]
    #[test]
    fn stale_temporaries_of_dead_processes_are_removed() {
        let dir = tempfile::tempdir().unwrap();
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        let stale = dir.path().join(format!(".log.csv.{dead}.3.tmp"));
        let parent = dir.path().join(format!(
            ".log.csv.{}.0.tmp",
            std::os::unix::process::parent_id()
        ));
        let other = dir.path().join("notes.txt");
        for p in [&stale, &parent, &other] {
            std::fs::write(p, "x").unwrap();
        }
        let mut f = AtomicFile::create(dir.path().join("out.csv")).unwrap();
        f.write_all(b"new").unwrap();
        f.commit().unwrap();
        assert!(!stale.exists());
        assert!(parent.exists() && other.exists());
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
