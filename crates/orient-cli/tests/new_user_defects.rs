//! Defects a new user found by following the README (issue 10), each tried the way the user
//! did: pipes, FIFOs, signals, outputs that are inputs, stdout as the output.
//!
//! No test depends on timing: a test that needs the command mid-run waits (with a generous
//! deadline) for a state it can see, such as the temporary output file appearing.

mod fuse_support;

use fuse_support::{EXCERPT, ok, orient};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_orient");

/// The data rows of a CSV file (lines after the header).
fn data_rows(path: &Path) -> usize {
    std::fs::read_to_string(path).unwrap().lines().count() - 1
}

/// The bundled log cut to its header and `n` rows, written to `dir/name`.
fn small_log(dir: &Path, name: &str, n: usize) -> PathBuf {
    let text = std::fs::read_to_string(EXCERPT).unwrap();
    let lines: Vec<&str> = text.lines().take(n + 1).collect();
    let p = dir.join(name);
    std::fs::write(&p, lines.join("\n") + "\n").unwrap();
    p
}

/// Waits (at most 60 s) until `cond` holds.
fn wait_for(what: &str, mut cond: impl FnMut() -> bool) {
    let end = Instant::now() + Duration::from_secs(60);
    while !cond() {
        assert!(Instant::now() < end, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The hidden temporary files (`.NAME.PID.N.tmp`) in `dir`.
fn temporaries(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            let n = p.file_name().unwrap().to_string_lossy().into_owned();
            n.starts_with('.') && n.ends_with(".tmp")
        })
        .collect()
}

/// A FIFO `dir/fifo`.
fn mkfifo(dir: &Path) -> PathBuf {
    let fifo = dir.join("fifo");
    let st = Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(st.success());
    fifo
}

fn kill(child: &Child, signal: &str) {
    let st = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
}

/// Runs `orient ARGS` in `dir` with `input` piped to its stdin (written by another thread,
/// in bursts of `burst` bytes, flushing each).
fn orient_piped(args: &[&str], dir: &Path, input: Vec<u8>, burst: usize) -> std::process::Output {
    let mut child = Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || {
        for chunk in input.chunks(burst) {
            if stdin.write_all(chunk).is_err() || stdin.flush().is_err() {
                break;
            }
        }
    });
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap();
    out
}

// ---------------------------------------------------------------------------------------------
// 1. A log read from a pipe, FIFO or /dev/stdin keeps every row.
// ---------------------------------------------------------------------------------------------

#[test]
fn fuse_from_a_pipe_keeps_every_row() {
    let dir = tempfile::tempdir().unwrap();
    let bytes = std::fs::read(EXCERPT).unwrap();
    let n = bytes.iter().filter(|&&b| b == b'\n').count() - 1;
    for burst in [bytes.len(), 4096] {
        let out = orient_piped(
            &["fuse", "/dev/stdin", "-o", "x.csv"],
            dir.path(),
            bytes.clone(),
            burst,
        );
        ok(&out);
        assert_eq!(data_rows(&dir.path().join("x.csv")), n, "burst {burst}");
    }
}

#[test]
fn apply_with_a_calibration_from_a_fifo_keeps_every_row() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let log = small_log(d, "in.csv", 1000);
    std::fs::write(d.join("cal.toml"), "schema_version = 1\n").unwrap();
    let fifo = mkfifo(d);
    let bytes = std::fs::read(&log).unwrap();
    let fifo2 = fifo.clone();
    // The producer writes in bursts of 100 rows.
    let writer = std::thread::spawn(move || {
        let mut f = std::fs::OpenOptions::new().write(true).open(fifo2).unwrap();
        let text = String::from_utf8(bytes).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        for chunk in lines.chunks(100) {
            f.write_all((chunk.join("\n") + "\n").as_bytes()).unwrap();
            f.flush().unwrap();
        }
    });
    let out = orient(&["apply", "--cal", "cal.toml", "fifo", "-o", "out.csv"], d);
    writer.join().unwrap();
    ok(&out);
    assert_eq!(data_rows(&d.join("out.csv")), 1000);
}

// ---------------------------------------------------------------------------------------------
// 3. A calibration that turns samples into inf/NaN is refused at the first such row.
// ---------------------------------------------------------------------------------------------

#[test]
fn a_calibration_that_overflows_is_refused_with_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    small_log(d, "in.csv", 50);
    std::fs::write(
        d.join("huge.toml"),
        "schema_version = 1\n[gyroscope]\ng_sensitivity = [[1e308, 0, 0], [0, 1e308, 0], [0, 0, 1e308]]\n",
    )
    .unwrap();
    for args in [
        &["apply", "--cal", "huge.toml", "in.csv", "-o", "out.csv"][..],
        &["fuse", "--cal", "huge.toml", "in.csv", "-o", "out.csv"][..],
    ] {
        let out = orient(args, d);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?}: {err}");
        assert!(
            err.contains("in.csv line 2") && err.contains("huge.toml") && err.contains("gyro"),
            "{args:?}: {err}"
        );
        assert!(!d.join("out.csv").exists(), "{args:?}");
    }
}

// ---------------------------------------------------------------------------------------------
// 4. An output that is an input is refused.
// ---------------------------------------------------------------------------------------------

#[test]
fn an_output_that_is_an_input_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let log = small_log(d, "in.csv", 50);
    let before = std::fs::read(&log).unwrap();
    std::fs::write(d.join("c.toml"), "schema_version = 1\n").unwrap();
    std::os::unix::fs::symlink("in.csv", d.join("link.csv")).unwrap();
    std::fs::hard_link(&log, d.join("hard.csv")).unwrap();
    for (args, victim) in [
        (&["fuse", "in.csv", "-o", "in.csv"][..], "in.csv"),
        (&["fuse", "in.csv", "-o", "link.csv"][..], "in.csv"),
        (&["fuse", "in.csv", "-o", "hard.csv"][..], "in.csv"),
        (&["fuse", "in.csv", "-o", "./in.csv"][..], "in.csv"),
        (
            &["apply", "--cal", "c.toml", "in.csv", "-o", "c.toml"][..],
            "c.toml",
        ),
        (
            &["apply", "--cal", "c.toml", "in.csv", "-o", "in.csv"][..],
            "in.csv",
        ),
        (
            &["calibrate", "mag", "in.csv", "-o", "in.csv"][..],
            "in.csv",
        ),
    ] {
        let out = orient(args, d);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(err.contains("same file"), "{args:?}: {err}");
        assert!(err.contains(victim), "{args:?}: {err}");
    }
    assert_eq!(std::fs::read(&log).unwrap(), before);
    assert_eq!(
        std::fs::read_to_string(d.join("c.toml")).unwrap(),
        "schema_version = 1\n"
    );
    // Two outputs that are one file.
    let out = orient(
        &[
            "simulate",
            "--scenario",
            "static",
            "--duration",
            "1",
            "-o",
            "a.csv",
            "--truth",
            "a.csv",
        ],
        d,
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("same file"));
}

// ---------------------------------------------------------------------------------------------
// 5. `-o -`: the CSV alone on stdout, every message on stderr.
// ---------------------------------------------------------------------------------------------

#[test]
fn output_to_stdout_is_only_the_csv() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    small_log(d, "in.csv", 200);
    for out_arg in ["-", "/dev/stdout"] {
        let out = orient(&["fuse", "in.csv", "-o", out_arg], d);
        let stdout = ok(&out);
        let lines: Vec<&str> = stdout.lines().collect();
        assert_eq!(lines.len(), 201, "{out_arg}: {stdout}");
        let fields = lines[0].split(',').count();
        assert!(lines[0].starts_with("t_s,qw"), "{out_arg}: {}", lines[0]);
        assert!(lines.iter().all(|l| l.split(',').count() == fields));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("rows fused: 200"), "{out_arg}: {err}");
    }
}

// ---------------------------------------------------------------------------------------------
// 6. Interrupted runs leave no temporary files; stale ones of dead processes are cleaned.
// ---------------------------------------------------------------------------------------------

#[test]
fn sigint_and_sigterm_remove_the_temporary_output() {
    for signal in ["-INT", "-TERM"] {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::write(d.join("out.csv"), "previous\n").unwrap();
        let fifo = mkfifo(d);
        let child = Command::new(BIN)
            .args(["fuse", "fifo", "-o", "out.csv"])
            .current_dir(d)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // The producer sends the header and some rows and keeps the FIFO open: fuse waits
        // for more, its output half written.
        let mut f = std::fs::OpenOptions::new().write(true).open(&fifo).unwrap();
        let text = std::fs::read_to_string(EXCERPT).unwrap();
        let head: Vec<&str> = text.lines().take(101).collect();
        f.write_all((head.join("\n") + "\n").as_bytes()).unwrap();
        f.flush().unwrap();
        wait_for("the temporary output", || !temporaries(d).is_empty());
        kill(&child, signal);
        let out = child.wait_with_output().unwrap();
        drop(f);
        assert!(!out.status.success(), "{signal}");
        assert_eq!(temporaries(d), Vec::<PathBuf>::new(), "{signal}");
        assert_eq!(
            std::fs::read_to_string(d.join("out.csv")).unwrap(),
            "previous\n"
        );
    }
}

#[test]
fn stale_temporaries_of_dead_processes_are_removed_on_the_next_run() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    small_log(d, "in.csv", 20);
    let mut child = Command::new("true").spawn().unwrap();
    let dead = child.id();
    child.wait().unwrap();
    let stale = d.join(format!(".x.csv.{dead}.0.tmp"));
    std::fs::write(&stale, "half a run").unwrap();
    ok(&orient(&["fuse", "in.csv", "-o", "x.csv"], d));
    assert!(!stale.exists());
    assert_eq!(temporaries(d), Vec::<PathBuf>::new());
}

// ---------------------------------------------------------------------------------------------
// 7. A line longer than the cap is an error naming file and line.
// ---------------------------------------------------------------------------------------------

#[test]
fn an_endless_line_is_an_error_with_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut text = std::fs::read_to_string(small_log(d, "in.csv", 3)).unwrap();
    text.push_str(&"1".repeat(3 << 20));
    text.push('\n');
    std::fs::write(d.join("long.csv"), text).unwrap();
    let out = orient(&["fuse", "long.csv", "-o", "x.csv"], d);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("long.csv line 5") && err.contains("longer than"),
        "{err}"
    );
}

// ---------------------------------------------------------------------------------------------
// 8. A log with a unit-norm magnetometer (`device decode`) fuses with --no-mag, and the error
//    without it names the flags.
// ---------------------------------------------------------------------------------------------

#[test]
fn unit_norm_magnetometer_logs_fuse_with_no_mag() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut text = String::from(
        "t_s,gyr_x_rad_s,gyr_y_rad_s,gyr_z_rad_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,mag_x_norm,mag_y_norm,mag_z_norm,temp_c\n",
    );
    for k in 0..200 {
        text.push_str(&format!(
            "{},0,0,0,0,0,-9.81,0.4,0,0.9,25\n",
            k as f64 * 0.01
        ));
    }
    std::fs::write(d.join("dec.csv"), text).unwrap();
    let out = orient(&["fuse", "dec.csv", "-o", "x.csv"], d);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("unit-norm") && err.contains("--no-mag") && err.contains("--mag-field-ut"),
        "{err}"
    );
    ok(&orient(&["fuse", "dec.csv", "-o", "x.csv", "--no-mag"], d));
    assert_eq!(data_rows(&d.join("x.csv")), 200);
}

// ---------------------------------------------------------------------------------------------
// 9. Smaller ones.
// ---------------------------------------------------------------------------------------------

#[test]
fn non_utf8_input_names_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut bytes = std::fs::read(small_log(d, "in.csv", 3)).unwrap();
    bytes.extend_from_slice(b"25.1,\xff0.1,0,0,0,0,9.8,1,2,3,1,0,0,0,0\n");
    std::fs::write(d.join("bad.csv"), bytes).unwrap();
    let out = orient(&["fuse", "bad.csv", "-o", "x.csv"], d);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("bad.csv line 5, column `gyr_x`: not UTF-8"),
        "{err}"
    );
    assert!(!err.contains("Utf8Error"), "{err}");
}

#[test]
fn a_reference_quaternion_of_huge_norm_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut text = std::fs::read_to_string(small_log(d, "in.csv", 3)).unwrap();
    text.push_str("25.1,0,0,0,0,0,9.8,1,2,3,1e308,0,0,0,0\n");
    std::fs::write(d.join("q.csv"), text).unwrap();
    let out = orient(&["fuse", "q.csv", "-o", "x.csv"], d);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("q.csv line 5") && err.contains("norm inf"),
        "{err}"
    );
    assert!(!String::from_utf8_lossy(&out.stdout).contains("NaN"));
}

#[test]
fn bad_output_paths_are_found_before_the_work() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let excerpt_dir = Path::new(EXCERPT).parent().unwrap().to_str().unwrap();
    let out = orient(
        &["bench", "broad", excerpt_dir, "--json", "missing/r.json"],
        d,
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("missing") && err.contains("does not exist"),
        "{err}"
    );
    // Nothing was benchmarked: no result table on stdout.
    assert_eq!(String::from_utf8_lossy(&out.stdout), "");
}

#[test]
fn a_time_column_in_milliseconds_read_as_seconds_is_warned_about() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut text = String::from("t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n");
    for k in 0..100 {
        text.push_str(&format!("{},0,0,0,0,0,9.8\n", k * 10));
    }
    std::fs::write(d.join("ms.csv"), text).unwrap();
    let out = orient(&["fuse", "ms.csv", "-o", "x.csv"], d);
    let err = String::from_utf8_lossy(&out.stderr);
    ok(&out);
    assert!(
        err.contains("warning") && err.contains("0.1 Hz") && err.contains("--units t=ms"),
        "{err}"
    );
}

#[test]
fn error_messages_print_compact_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let text =
        "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n1e300,0,0,0,0,0,9.8\n1e299,0,0,0,0,0,9.8\n";
    std::fs::write(d.join("t.csv"), text).unwrap();
    let out = orient(&["fuse", "t.csv", "-o", "x.csv"], d);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("1e299") && err.contains("1e300"), "{err}");
    assert!(err.len() < 400, "{err}");
}

#[test]
fn the_bench_plot_legend_gives_the_table_rms() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let excerpt_dir = Path::new(EXCERPT).parent().unwrap().to_str().unwrap();
    let out = orient(&["bench", "broad", excerpt_dir, "--plot", "p.svg"], d);
    let stdout = ok(&out);
    // The summary table: `| ekf 9D | total | heading | inclination |`.
    let row = stdout
        .lines()
        .rev()
        .find(|l| l.starts_with("| ekf 9D |"))
        .unwrap_or_else(|| panic!("{stdout}"));
    let table: Vec<f64> = row
        .split('|')
        .filter_map(|c| c.trim().parse().ok())
        .collect();
    let svg = std::fs::read_to_string(d.join("p.svg")).unwrap();
    let legend: Vec<f64> = svg
        .match_indices("ekf 9D (RMS ")
        .map(|(i, m)| {
            let rest = &svg[i + m.len()..];
            rest[..rest.find('°').unwrap()].parse().unwrap()
        })
        .collect();
    assert_eq!(legend.len(), 3, "{legend:?}");
    for (l, t) in legend.iter().zip(&table) {
        assert!((l - t).abs() <= 0.006, "legend {legend:?}, table {table:?}");
    }
}
