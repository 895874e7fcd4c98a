//! Checks on a command's input and output paths, made before any work:
//!
//! * an output that is one of the inputs (the same file, found by device and inode, so
//!   through symbolic and hard links too), or another output, is refused: writing it would
//!   destroy the input (`fuse in.csv -o in.csv`, `apply --cal c.toml in.csv -o c.toml`);
//! * an output that cannot be created (missing folder, read-only place) is reported now, not
//!   after a long fit or benchmark;
//! * an output that is standard output sends the messages to stderr ([`crate::report`]).

use anyhow::{Result, bail};
use std::path::{Path, PathBuf};

/// One path a command reads or writes, with the option that named it (for messages).
pub type Named<'a> = (&'a str, &'a Path);

/// The identity of a path: device and inode of what it leads to (links followed), or for a
/// file that does not exist yet, its folder's canonical path and its name.
#[derive(PartialEq, Eq, Debug)]
enum Identity {
    Inode(u64, u64),
    New(PathBuf, std::ffi::OsString),
}

fn identity(p: &Path) -> Option<Identity> {
    use std::os::unix::fs::MetadataExt;
    if p.as_os_str() == "-" {
        return identity(Path::new("/dev/stdout"));
    }
    if let Ok(m) = std::fs::metadata(p) {
        return Some(Identity::Inode(m.dev(), m.ino()));
    }
    let name = p.file_name()?.to_os_string();
    let dir = match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    Some(Identity::New(std::fs::canonicalize(dir).ok()?, name))
}

/// Whether `p` is where standard output goes.
fn is_stdout(p: &Path) -> bool {
    use std::os::fd::AsFd;
    use std::os::unix::fs::MetadataExt;
    if p.as_os_str() == "-" {
        return true;
    }
    let Ok(out) = std::io::stdout().as_fd().try_clone_to_owned() else {
        return false;
    };
    let Ok(out) = std::fs::File::from(out).metadata() else {
        return false;
    };
    std::fs::metadata(p).is_ok_and(|m| m.dev() == out.dev() && m.ino() == out.ino())
}

/// A terminal or `/dev/null` may well be named twice (read from and written to): only other
/// files count as the same file.
fn shareable(p: &Path) -> bool {
    use std::os::unix::fs::FileTypeExt;
    std::fs::metadata(p).is_ok_and(|m| m.file_type().is_char_device())
}

/// Refuses outputs that are inputs or each other, checks each output can be created, and
/// sends messages to stderr when an output is stdout. `None` entries are options not given.
pub fn check(inputs: &[Option<Named>], outputs: &[Option<Named>]) -> Result<()> {
    let inputs: Vec<Named> = inputs.iter().flatten().copied().collect();
    let outputs: Vec<Named> = outputs.iter().flatten().copied().collect();
    for (i, &(what, out)) in outputs.iter().enumerate() {
        let Some(id) = identity(out).filter(|_| !shareable(out)) else {
            continue;
        };
        for &(in_what, input) in &inputs {
            if identity(input).as_ref() == Some(&id) {
                bail!(
                    "{what} {} is the same file as the {in_what} {}: writing it would replace \
                     the {in_what}; choose another output file",
                    out.display(),
                    input.display()
                );
            }
        }
        for &(other_what, other) in &outputs[..i] {
            if identity(other).as_ref() == Some(&id) {
                bail!(
                    "{what} {} and {other_what} {} are the same file: give each output its own",
                    out.display(),
                    other.display()
                );
            }
        }
    }
    for &(_, out) in &outputs {
        if is_stdout(out) {
            crate::report::messages_to_stderr();
        }
    }
    for &(what, out) in &outputs {
        writable(what, out)?;
    }
    Ok(())
}

/// Whether `out` can be written: a temporary file is created beside it and removed (an
/// existing stream — stdout, a FIFO, a terminal — is not opened: that could block).
fn writable(what: &str, out: &Path) -> Result<()> {
    if out.as_os_str() == "-" {
        return Ok(());
    }
    match std::fs::metadata(out) {
        Ok(m) if m.is_dir() => bail!("{what} {} is a directory, not a file", out.display()),
        Ok(m) if !m.is_file() => return Ok(()),
        _ => {}
    }
    if let Err(e) = orient_io::atomic::AtomicFile::create(out) {
        let dir = out.parent().filter(|d| !d.as_os_str().is_empty());
        match dir {
            Some(d) if !d.is_dir() => bail!(
                "{what} {}: the folder {} does not exist",
                out.display(),
                d.display()
            ),
            _ => bail!("{what} {}: cannot be written: {e}", out.display()),
        }
    }
    Ok(())
}
