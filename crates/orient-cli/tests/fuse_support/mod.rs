//! Helpers of the `fuse_*` tests: run the binary, read the score line of `orient fuse`.

#![allow(dead_code)] // each test file uses a part

use std::path::Path;
use std::process::{Command, Output};

/// The bundled excerpt of BROAD trial 01.
pub const EXCERPT: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../data/broad_excerpt/01_undisturbed_slow_rotation_A_25-85s.csv"
);

/// Runs `orient ARGS` in `dir`.
pub fn orient(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_orient"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// The standard output of a run that must succeed (else both streams in the panic).
pub fn ok(out: &Output) -> String {
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// `(total, heading, inclination)` from the summary line of `orient fuse`.
pub fn errors(stdout: &str) -> [f64; 3] {
    let line = stdout
        .lines()
        .find(|l| l.starts_with("error against the reference"))
        .expect("a reference line");
    let mut v = [0.0; 3];
    for (i, key) in ["total ", "heading ", "inclination "].iter().enumerate() {
        let rest = &line[line.find(key).unwrap() + key.len()..];
        v[i] = rest[..rest.find('°').unwrap()].parse().unwrap();
    }
    v
}
