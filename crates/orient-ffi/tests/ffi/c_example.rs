//! Builds `examples/fuse.c` with the system C compiler against `include/orient.h` and the
//! static library cargo built for this test, runs it on real logs and compares its quaternions
//! with `orient fuse` (the CLI binary where one is built, else the same pipeline through the
//! Rust library: `LogReader` → `Ekf::<f64>` with the default settings, as
//! `crates/orient-cli/src/cmd/fuse.rs` runs it).
//!
//! The static library is the `liborient_ffi.a` that cargo writes into the test's own `deps/`
//! folder when it builds this crate for the test (the crate's `staticlib` type; no nested
//! cargo, so no lock on the target directory is taken twice). The C program is written to
//! `<target>/<profile>/c_example/`.

use orient_core::UnitQuaternion;
use orient_core::filter::OrientationFilter;
use orient_core::frame::EarthFrame;
use orient_filters::ekf::{Ekf, EkfSettings};
use orient_io::log::{LogReader, ReadOptions};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// `<target>/<profile>/`, from the path of this test executable (`<target>/<profile>/deps/…`).
fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("current_exe");
    exe.parent()
        .and_then(Path::parent)
        .expect("test executable outside <target>/<profile>/deps")
        .to_path_buf()
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The compiled example, built once for all tests (they run in parallel); `None` (with a
/// message) when there is no C compiler.
fn build_example() -> Option<PathBuf> {
    static EXE: std::sync::OnceLock<Option<PathBuf>> = std::sync::OnceLock::new();
    EXE.get_or_init(compile_example).clone()
}

fn compile_example() -> Option<PathBuf> {
    let lib = profile_dir().join("deps/liborient_ffi.a");
    assert!(
        lib.exists(),
        "{} not found: cargo should have built the staticlib for this test",
        lib.display()
    );
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    if Command::new(&cc).arg("--version").output().is_err() {
        eprintln!("skipping: no C compiler `{cc}` found (set CC)");
        return None;
    }
    let out_dir = profile_dir().join("c_example");
    std::fs::create_dir_all(&out_dir).expect("create the output folder");
    let exe = out_dir.join("orient_fuse");
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let status = Command::new(&cc)
        .args(["-std=c11", "-D_POSIX_C_SOURCE=200809L", "-O2"])
        .args(["-Wall", "-Wextra", "-Wpedantic", "-Werror"])
        .arg("-I")
        .arg(dir.join("include"))
        .arg(dir.join("examples/fuse.c"))
        .arg(&lib)
        // What a Rust std static library needs on Linux (`rustc --print native-static-libs`).
        .args([
            "-lgcc_s",
            "-lutil",
            "-lrt",
            "-lpthread",
            "-lm",
            "-ldl",
            "-lc",
        ])
        .arg("-o")
        .arg(&exe)
        .status()
        .expect("run the C compiler");
    assert!(status.success(), "the C example did not compile");
    Some(exe)
}

/// Rows `t_s, qw, qx, qy, qz` of a CSV with a header (extra columns ignored).
fn parse_quats(csv: &str) -> Vec<(f64, [f64; 4])> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let idx = |n: &str| header.iter().position(|h| *h == n).expect(n);
    let cols = [idx("t_s"), idx("qw"), idx("qx"), idx("qy"), idx("qz")];
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let v = cols.map(|c| f[c].parse::<f64>().expect("number"));
            (v[0], [v[1], v[2], v[3], v[4]])
        })
        .collect()
}

fn run_example(exe: &Path, log: &Path, frame: &str) -> Vec<(f64, [f64; 4])> {
    let out = Command::new(exe)
        .args(["--frame", frame])
        .stdin(std::fs::File::open(log).expect("open the log"))
        .stderr(Stdio::inherit())
        .output()
        .expect("run the C example");
    assert!(
        out.status.success(),
        "the C example failed on {}",
        log.display()
    );
    parse_quats(&String::from_utf8(out.stdout).expect("utf-8"))
}

/// `orient fuse`'s pipeline through the library (default EKF, no calibration).
fn library_fuse(log: &Path, frame: EarthFrame) -> Vec<(f64, [f64; 4])> {
    let mut ekf = Ekf::<f64>::new(EkfSettings::with_frame(frame));
    LogReader::open(log, &ReadOptions::default())
        .expect("open the log")
        .map(|r| {
            let r = r.expect("read a row");
            let e = ekf.update(&r.sample);
            (r.sample.t_s, orient_core::attitude::quat_to_wxyz(&e.q))
        })
        .collect()
}

/// The `orient` binary: `ORIENT_BIN`, else `<target>/<profile>/orient` when it exists and is
/// newer than every source file of the crates it is built from (`cargo test --workspace`
/// builds it before any test runs; `cargo test -p orient-ffi` alone may leave an old one).
fn orient_bin() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("ORIENT_BIN") {
        return Some(PathBuf::from(p));
    }
    let bin = profile_dir().join("orient");
    let built = std::fs::metadata(&bin).and_then(|m| m.modified()).ok()?;
    let crates = workspace_root().join("crates");
    let newest = newest_mtime(&crates);
    if newest.is_some_and(|n| n > built) {
        eprintln!(
            "note: {} is older than the sources (run `cargo build --bin orient` or `cargo test \
             --workspace`, or set ORIENT_BIN): not compared with it",
            bin.display()
        );
        return None;
    }
    Some(bin)
}

/// The newest modification time of a `.rs` or `Cargo.toml` file below `dir`.
fn newest_mtime(dir: &Path) -> Option<std::time::SystemTime> {
    let mut newest = None;
    for e in std::fs::read_dir(dir).ok()?.flatten() {
        let p = e.path();
        let t = if p.is_dir() {
            if p.file_name()
                .is_some_and(|n| n == "target" || n == "orient-ffi")
            {
                continue;
            }
            newest_mtime(&p)
        } else if p.extension().is_some_and(|x| x == "rs") || p.ends_with("Cargo.toml") {
            e.metadata().and_then(|m| m.modified()).ok()
        } else {
            None
        };
        newest = newest.max(t);
    }
    newest
}

fn cli_fuse(bin: &Path, log: &Path, frame: &str) -> Vec<(f64, [f64; 4])> {
    let out = profile_dir().join("c_example").join(format!(
        "cli_{}_{frame}.csv",
        log.file_stem().unwrap().to_string_lossy()
    ));
    let st = Command::new(bin)
        .arg("fuse")
        .arg(log)
        .arg("-o")
        .arg(&out)
        .args(["--frame", frame])
        .stdout(Stdio::null())
        .status()
        .expect("run orient fuse");
    assert!(st.success(), "orient fuse failed on {}", log.display());
    parse_quats(&std::fs::read_to_string(&out).expect("read the fuse output"))
}

/// The largest angle between the rows' attitudes, degrees (and that time stamps match); prints
/// how many rows are bit-identical (both sides print numbers that read back exactly).
fn max_angle_deg(a: &[(f64, [f64; 4])], b: &[(f64, [f64; 4])]) -> f64 {
    assert_eq!(a.len(), b.len(), "row counts differ");
    let same = a.iter().zip(b).filter(|(x, y)| x == y).count();
    println!("  bit-identical rows: {same} of {}", a.len());
    let q = |v: &[f64; 4]| {
        UnitQuaternion::new_normalize(orient_core::nalgebra::Quaternion::new(
            v[0], v[1], v[2], v[3],
        ))
    };
    a.iter()
        .zip(b)
        .map(|((ta, qa), (tb, qb))| {
            assert!((ta - tb).abs() <= 1e-9, "time stamps differ: {ta} vs {tb}");
            orient_core::attitude::angle_between(&q(qa), &q(qb)).to_degrees()
        })
        .fold(0.0, f64::max)
}

const TOLERANCE_DEG: f64 = 1e-6;

#[test]
fn c_example_equals_fuse_on_the_bundled_log() {
    let Some(exe) = build_example() else { return };
    let log = workspace_root().join("data/broad_excerpt/01_undisturbed_slow_rotation_A_25-85s.csv");
    for (name, frame) in [("ned", EarthFrame::Ned), ("enu", EarthFrame::Enu)] {
        let c = run_example(&exe, &log, name);
        let d = max_angle_deg(&c, &library_fuse(&log, frame));
        println!(
            "bundled log, {name}: C example vs the library pipeline: max {d:e}° over {} rows",
            c.len()
        );
        assert!(d <= TOLERANCE_DEG, "{name}: max difference {d}°");
        if let Some(bin) = orient_bin() {
            let d = max_angle_deg(&c, &cli_fuse(&bin, &log, name));
            println!(
                "bundled log, {name}: C example vs `{}` fuse: max {d:e}°",
                bin.display()
            );
            assert!(
                d <= TOLERANCE_DEG,
                "{name}: max difference to orient fuse {d}°"
            );
        }
    }
}

#[test]
fn c_example_equals_fuse_on_broad_trial_06() {
    let log = workspace_root().join("../shared/data/broad/06_undisturbed_fast_rotation_A.csv");
    if !log.exists() {
        eprintln!("skipping: {} not found (the shared data)", log.display());
        return;
    }
    let Some(exe) = build_example() else { return };
    let c = run_example(&exe, &log, "ned");
    match orient_bin() {
        Some(bin) => {
            let d = max_angle_deg(&c, &cli_fuse(&bin, &log, "ned"));
            println!(
                "BROAD 06: C example vs `{}` fuse: max {d:e}° over {} rows",
                bin.display(),
                c.len()
            );
            assert!(d <= TOLERANCE_DEG, "max difference to orient fuse {d}°");
        }
        None => {
            eprintln!(
                "note: no orient binary built (set ORIENT_BIN): comparing with the library pipeline"
            );
            let d = max_angle_deg(&c, &library_fuse(&log, EarthFrame::Ned));
            println!(
                "BROAD 06: C example vs the library pipeline: max {d:e}° over {} rows",
                c.len()
            );
            assert!(d <= TOLERANCE_DEG, "max difference {d}°");
        }
    }
}
