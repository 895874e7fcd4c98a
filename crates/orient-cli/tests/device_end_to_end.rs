//! End to end through the binary: `orient device emulate --pty` as a child process, then
//! `orient device read / decode / info / set-rates / write-cal / …` against its pseudo-terminal.
//! Every child is killed on failure (guards) and every wait has a timeout.

use std::io::{BufRead, BufReader, Read};
use std::path::Path;
use std::process::{Child, ChildStdin, Command, Output, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_orient");

mod live_support;

/// A running emulator; killed when dropped.
struct Emulator {
    child: Child,
    stdin: Option<ChildStdin>,
    path: String,
}

impl Emulator {
    fn start(extra: &[&str]) -> Self {
        let mut child = Command::new(BIN)
            .args(["device", "emulate", "--pty", "--duration", "60"])
            .args(extra)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn the emulator");
        let stdin = child.stdin.take();
        let stdout = child.stdout.take().expect("stdout");
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            let mut line = String::new();
            let _ = BufReader::new(stdout).read_line(&mut line);
            let _ = tx.send(line);
        });
        let mut emu = Emulator {
            child,
            stdin,
            path: String::new(),
        };
        let line = rx
            .recv_timeout(Duration::from_secs(30))
            .expect("the emulator printed no pty path within 30 s");
        emu.path = line.trim().to_string();
        assert!(
            emu.path.starts_with("/dev/"),
            "first line should be the pty path, got {line:?}"
        );
        emu
    }

    /// Closes stdin (the emulator stops) and returns its stderr.
    fn finish(mut self) -> String {
        drop(self.stdin.take());
        let end = Instant::now() + Duration::from_secs(15);
        loop {
            match self.child.try_wait().expect("wait") {
                Some(status) => {
                    assert!(status.success(), "emulator exited with {status}");
                    break;
                }
                None if Instant::now() > end => panic!("the emulator did not stop on stdin EOF"),
                None => std::thread::sleep(Duration::from_millis(20)),
            }
        }
        let mut err = String::new();
        if let Some(mut e) = self.child.stderr.take() {
            let _ = e.read_to_string(&mut err);
        }
        err
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// Runs `orient ARGS` with stdin closed, killing it after `timeout`.
fn orient(args: &[&str], timeout: Duration) -> Output {
    live_support::run(args, timeout)
}

fn ok(out: &Output) -> String {
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "failed: {}\nstdout: {stdout}\nstderr: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// The number after `key: ` in the summary.
fn count(text: &str, key: &str) -> u64 {
    let line = text
        .lines()
        .find(|l| l.starts_with(&format!("{key}: ")))
        .unwrap_or_else(|| panic!("no `{key}:` line in\n{text}"));
    line[key.len() + 2..]
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap()
}

/// Header and rows of a CSV file.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).expect("csv");
    let mut lines = text.lines();
    let header = lines
        .next()
        .expect("header")
        .split(',')
        .map(String::from)
        .collect::<Vec<_>>();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect::<Vec<_>>())
        .collect::<Vec<_>>();
    for r in &rows {
        assert_eq!(r.len(), header.len(), "ragged row {r:?}");
    }
    (header, rows)
}

fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

fn num(s: &str) -> Option<f64> {
    (!s.is_empty()).then(|| s.parse::<f64>().expect("a number"))
}

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().expect("temp dir")
}

/// Checks the rows of a device log: monotonic device time, finite values, unit quaternions.
fn check_device_log(header: &[String], rows: &[Vec<String>], quats: &[&str]) {
    for name in [
        "t_s",
        "gyr_x_rad_s",
        "acc_z_m_s2",
        "mag_x_norm",
        "dev_qw",
        "dev_qz",
        "dev_yaw_deg",
        "dev_pitch_deg",
        "dev_roll_deg",
    ] {
        col(header, name);
    }
    let t = col(header, "t_s");
    let mut last = f64::NEG_INFINITY;
    for r in rows {
        let ti = num(&r[t]).expect("time");
        assert!(ti > last, "time not increasing: {last} then {ti}");
        last = ti;
        for v in r.iter().filter_map(|s| num(s)) {
            assert!(v.is_finite(), "non-finite value in {r:?}");
        }
        let acc: f64 = ["acc_x_m_s2", "acc_y_m_s2", "acc_z_m_s2"]
            .iter()
            .map(|c| num(&r[col(header, c)]).unwrap().powi(2))
            .sum::<f64>()
            .sqrt();
        assert!((3.0..20.0).contains(&acc), "specific force {acc} m/s²");
        for prefix in quats {
            let q: Vec<Option<f64>> = ["qw", "qx", "qy", "qz"]
                .iter()
                .map(|c| num(&r[col(header, &format!("{prefix}_{c}"))]))
                .collect();
            if q.iter().all(Option::is_some) {
                let n: f64 = q.iter().map(|v| v.unwrap().powi(2)).sum::<f64>().sqrt();
                assert!((n - 1.0).abs() < 1e-3, "{prefix} quaternion norm {n}");
            } else {
                assert!(q.iter().all(Option::is_none), "partial quaternion {q:?}");
            }
        }
    }
    let with_att = rows
        .iter()
        .filter(|r| num(&r[col(header, "dev_qw")]).is_some())
        .count();
    assert!(
        with_att + 2 >= rows.len(),
        "{with_att} of {} rows carry the device attitude",
        rows.len()
    );
}

#[test]
fn read_logs_the_stream_and_counts_injected_faults() {
    let emu = Emulator::start(&["--garbage-every", "7", "--corrupt-every", "11"]);
    let dir = tmp();
    let log = dir.path().join("log.csv");
    let out = orient(
        &[
            "device",
            "read",
            "--port",
            &emu.path,
            "--packets",
            "300",
            "-o",
            log.to_str().unwrap(),
        ],
        Duration::from_secs(30),
    );
    let text = ok(&out);
    assert_eq!(count(&text, "packets decoded"), 300, "{text}");
    let samples = count(&text, "samples");
    // ALL_PROC, QUAT and EULER at 100 Hz each plus 1 Hz health: a third are samples.
    assert!((90..=101).contains(&samples), "{samples} samples\n{text}");
    assert!(count(&text, "checksum failures") > 0, "{text}");
    assert!(count(&text, "bytes skipped") > 0, "{text}");
    let (header, rows) = read_csv(&log);
    assert_eq!(rows.len() as u64, samples);
    check_device_log(&header, &rows, &["dev"]);
    // The project's reader reads it back, with the empty fields as absent values.
    let recs = orient_io::log::LogReader::open(&log, &orient_io::log::ReadOptions::default())
        .unwrap()
        .read_all()
        .unwrap();
    assert_eq!(recs.len(), rows.len());
    assert!(recs.iter().all(|r| r.sample.mag.is_some()));
    assert!(recs.last().unwrap().get_f64("dev_qw").is_some());

    let err = emu.finish();
    let corrupted: u64 = err
        .split(" corrupted")
        .next()
        .and_then(|s| s.rsplit('(').next())
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or_else(|| panic!("no corrupted count in {err}"));
    assert!(corrupted > 0, "{err}");
}

/// Starts `orient device read --port PORT --duration 600 -o DIR/log.csv` and waits until its
/// temporary output holds rows (a recording under way).
// The child is returned to the caller, which waits for it (`wait_output`).
#[allow(clippy::zombie_processes)]
fn start_long_read(port: &str, dir: &Path) -> Child {
    let mut child = Command::new(BIN)
        .args(["device", "read", "--port", port, "--duration", "600", "-o"])
        .arg(dir.join("log.csv"))
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn orient device read");
    let end = Instant::now() + Duration::from_secs(60);
    loop {
        let growing = std::fs::read_dir(dir).unwrap().flatten().any(|e| {
            e.file_name().to_string_lossy().ends_with(".tmp")
                && e.metadata().is_ok_and(|m| m.len() > 0)
        });
        if growing {
            return child;
        }
        if Instant::now() > end {
            let _ = child.kill();
            let _ = child.wait();
            panic!("device read wrote nothing within 60 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Waits (at most 30 s) for `child` to end.
fn wait_output(mut child: Child) -> Output {
    let end = Instant::now() + Duration::from_secs(30);
    while child.try_wait().expect("wait").is_none() {
        if Instant::now() > end {
            let _ = child.kill();
            panic!("orient device read did not end");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    child.wait_with_output().expect("output")
}

/// The port closing mid-recording (the emulator stops: Linux reports EIO on the pty, as for an
/// unplugged USB adapter) ends the recording with every row kept.
#[test]
fn read_keeps_the_rows_when_the_port_closes() {
    let emu = Emulator::start(&[]);
    let dir = tmp();
    let child = start_long_read(&emu.path, dir.path());
    emu.finish();
    let out = wait_output(child);
    let text = ok(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("closed") && err.contains("rows kept"), "{err}");
    let (header, rows) = read_csv(&dir.path().join("log.csv"));
    assert!(!rows.is_empty());
    assert_eq!(rows.len() as u64, count(&text, "samples"));
    check_device_log(&header, &rows, &["dev"]);
}

/// Ctrl-C (SIGINT) or SIGTERM stops the recording cleanly, with every row kept.
#[test]
fn read_keeps_the_rows_on_sigint_and_sigterm() {
    for signal in ["-INT", "-TERM"] {
        let emu = Emulator::start(&[]);
        let dir = tmp();
        let child = start_long_read(&emu.path, dir.path());
        let st = Command::new("kill")
            .args([signal, &child.id().to_string()])
            .status()
            .unwrap();
        assert!(st.success());
        let out = wait_output(child);
        let text = ok(&out);
        assert!(
            text.contains(&format!("stopped: SIG{}", &signal[1..])),
            "{text}"
        );
        let (header, rows) = read_csv(&dir.path().join("log.csv"));
        assert!(!rows.is_empty());
        check_device_log(&header, &rows, &["dev"]);
        emu.finish();
    }
}

#[test]
fn read_with_fuse_logs_both_attitudes() {
    let emu = Emulator::start(&["--fast", "--scenario", "rotations"]);
    let dir = tmp();
    let log = dir.path().join("fused.csv");
    let out = orient(
        &[
            "device",
            "read",
            "--port",
            &emu.path,
            "--samples",
            "1500",
            "--fuse",
            "ekf",
            "-o",
            log.to_str().unwrap(),
        ],
        Duration::from_secs(60),
    );
    let text = ok(&out);
    assert_eq!(count(&text, "samples"), 1500, "{text}");
    let (header, rows) = read_csv(&log);
    assert_eq!(rows.len(), 1500);
    check_device_log(&header, &rows, &["dev", "fuse"]);
    let fq = col(&header, "fuse_qw");
    assert!(rows.iter().all(|r| num(&r[fq]).is_some()));
    // The emulated device reports the true attitude: the EKF must follow it.
    let line = text
        .lines()
        .find(|l| l.starts_with("ekf vs device attitude"))
        .unwrap_or_else(|| panic!("no comparison in {text}"));
    let rms: f64 = line
        .split("RMS ")
        .nth(1)
        .and_then(|s| s.split('°').next())
        .and_then(|s| s.parse().ok())
        .unwrap();
    assert!(rms < 3.0, "{line}");
    emu.finish();
}

/// Reads raw bytes straight from the emulator's pty (already in raw mode).
fn capture(path: &str, n: usize) -> Vec<u8> {
    use std::os::unix::fs::OpenOptionsExt;
    #[cfg(target_os = "linux")]
    const O_NOCTTY: i32 = 0o400;
    #[cfg(not(target_os = "linux"))]
    const O_NOCTTY: i32 = 0x20000;
    let mut f = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .custom_flags(O_NOCTTY)
        .open(path)
        .expect("open pty");
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let mut buf = vec![0u8; n];
        let mut got = 0;
        while got < n {
            match f.read(&mut buf[got..]) {
                Ok(0) | Err(_) => break,
                Ok(k) => got += k,
            }
        }
        buf.truncate(got);
        let _ = tx.send(buf);
    });
    let buf = rx
        .recv_timeout(Duration::from_secs(20))
        .expect("capture timed out");
    assert_eq!(buf.len(), n, "short capture");
    buf
}

#[test]
fn decode_a_capture_of_the_emulator() {
    let emu = Emulator::start(&["--fast", "--garbage-every", "5", "--corrupt-every", "13"]);
    let bytes = capture(&emu.path, 60_000);
    emu.finish();
    let dir = tmp();
    let cap = dir.path().join("capture.bin");
    std::fs::write(&cap, &bytes).unwrap();
    let log = dir.path().join("decoded.csv");
    let text = ok(&orient(
        &[
            "device",
            "decode",
            cap.to_str().unwrap(),
            "-o",
            log.to_str().unwrap(),
        ],
        Duration::from_secs(30),
    ));
    let samples = count(&text, "samples");
    let packets = count(&text, "packets decoded");
    assert_eq!(count(&text, "bytes received"), 60_000);
    assert!(count(&text, "checksum failures") > 0, "{text}");
    assert!(count(&text, "bytes skipped") > 0, "{text}");
    assert!(samples > 200 && samples * 3 <= packets + 3, "{text}");
    let (header, rows) = read_csv(&log);
    assert_eq!(rows.len() as u64, samples);
    check_device_log(&header, &rows, &["dev"]);

    // --raw writes the raw registers, which this configuration does not broadcast.
    let out = orient(
        &[
            "device",
            "decode",
            cap.to_str().unwrap(),
            "--raw",
            "-o",
            dir.path().join("raw.csv").to_str().unwrap(),
        ],
        Duration::from_secs(30),
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("raw data broadcasts"));

    // The same capture cut inside a packet still decodes, with a warning.
    let cut = dir.path().join("cut.bin");
    std::fs::write(&cut, &bytes[..bytes.len() - 7]).unwrap();
    let out = orient(
        &[
            "device",
            "decode",
            cut.to_str().unwrap(),
            "-o",
            dir.path().join("cut.csv").to_str().unwrap(),
        ],
        Duration::from_secs(30),
    );
    ok(&out);
    // --strict refuses a capture with skipped bytes, and leaves an existing output alone.
    std::fs::write(dir.path().join("strict.csv"), "keep").unwrap();
    let out = orient(
        &[
            "device",
            "decode",
            cap.to_str().unwrap(),
            "--strict",
            "-o",
            dir.path().join("strict.csv").to_str().unwrap(),
        ],
        Duration::from_secs(30),
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--strict"));
    assert_eq!(
        std::fs::read_to_string(dir.path().join("strict.csv")).unwrap(),
        "keep"
    );
}

fn port_cmd(sub: &str, port: &str, extra: &[&str]) -> Output {
    let mut args = vec!["device", sub, "--port", port, "--timeout", "1"];
    args.extend_from_slice(extra);
    orient(&args, Duration::from_secs(30))
}

#[test]
fn info_rates_calibration_and_commands() {
    let emu = Emulator::start(&["--rate", "50", "--fail-command", "SET_MAG_REFERENCE"]);
    let p = emu.path.clone();

    let text = ok(&port_cmd("info", &p, &[]));
    assert!(text.contains("firmware revision: U72B"), "{text}");
    assert!(text.contains("build id: 1.0.1"), "{text}");
    assert!(text.contains("all processed    50"), "{text}");
    assert!(text.contains("baud 115200"), "{text}");

    let text = ok(&port_cmd(
        "set-rates",
        &p,
        &[
            "--processed-hz",
            "20",
            "--quat-hz",
            "10",
            "--health-hz",
            "0.5",
        ],
    ));
    assert!(
        text.contains("now:    Health 0.5 Hz, AllProc 20 Hz, Quaternion 10 Hz, Euler 50 Hz"),
        "{text}"
    );
    let bad = port_cmd("set-rates", &p, &["--health-hz", "3"]);
    assert!(!bad.status.success());

    // A calibration file with a unit-norm magnetometer model and an accelerometer model.
    let dir = tmp();
    let cal = dir.path().join("cal.toml");
    std::fs::write(
        &cal,
        r#"schema_version = 1
[magnetometer]
raw_unit = "counts"
unit = "norm"
hard_iron = [0.1, -0.05, 0.2]
soft_iron = [[1.02, 0.01, 0.0], [0.01, 0.98, 0.0], [0.0, 0.0, 1.0]]
[accelerometer]
raw_unit = "counts"
unit = "m_s2"
sensitivity = [1000.0, 1000.0, 1000.0]
bias = [10.0, -20.0, 5.0]
"#,
    )
    .unwrap();
    let text = ok(&port_cmd("write-cal", &p, &[cal.to_str().unwrap()]));
    assert!(
        text.contains("CREG_MAG_CAL/CREG_MAG_BIAS: COMMAND_COMPLETE, read back equal"),
        "{text}"
    );
    assert!(
        text.contains("CREG_ACCEL_CAL/CREG_ACCEL_BIAS: COMMAND_COMPLETE, read back equal"),
        "{text}"
    );
    let text = ok(&port_cmd("info", &p, &[]));
    // C = D_s for an ideal intrinsic model; bias = hard iron (AN-1008 order).
    assert!(text.contains("  [1.020000, 0.010000, 0.000000]"), "{text}");
    assert!(
        text.contains("CREG_MAG_BIAS: [0.100000, -0.050000, 0.200000]"),
        "{text}"
    );
    assert!(
        text.contains("CREG_ACCEL_BIAS: [10.000000, -20.000000, 5.000000]"),
        "{text}"
    );

    // A µT model needs the field strength.
    let ut = dir.path().join("ut.toml");
    std::fs::write(
        &ut,
        "schema_version = 1\n[magnetometer]\nhard_iron = [1.0, 2.0, 3.0]\n",
    )
    .unwrap();
    let out = port_cmd("write-cal", &p, &[ut.to_str().unwrap(), "--dry-run"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--mag-field-ut"));
    let text = ok(&port_cmd(
        "write-cal",
        &p,
        &[ut.to_str().unwrap(), "--dry-run", "--mag-field-ut", "50"],
    ));
    assert!(text.contains("CREG_MAG_BIAS_Z"), "{text}");

    let text = ok(&port_cmd("zero-gyros", &p, &[]));
    assert!(text.contains("ZERO_GYROS: COMMAND_COMPLETE"), "{text}");
    let out = port_cmd("set-mag-ref", &p, &[]);
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("COMMAND_FAILED"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    // Destructive commands: refused without --yes when stdin is not a terminal.
    for sub in ["flash-commit", "factory-reset"] {
        let out = port_cmd(sub, &p, &[]);
        assert!(!out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("refusing") && err.contains("--yes"), "{err}");
    }
    let text = ok(&port_cmd("flash-commit", &p, &["--yes"]));
    assert!(text.contains("FLASH_COMMIT: COMMAND_COMPLETE"), "{text}");
    let text = ok(&port_cmd("factory-reset", &p, &["--yes"]));
    assert!(
        text.contains("RESET_TO_FACTORY: COMMAND_COMPLETE"),
        "{text}"
    );
    // Factory rates again.
    let text = ok(&port_cmd("info", &p, &[]));
    assert!(text.contains("all processed    50"), "{text}");
    assert!(
        text.contains("CREG_MAG_BIAS: [0.000000, 0.000000, 0.000000]"),
        "{text}"
    );
    let err = emu.finish();
    assert!(err.contains("requests answered"), "{err}");
}

#[test]
fn emulate_a_recorded_log() {
    let dir = tmp();
    let raw = dir.path().join("sim.csv");
    let truth = dir.path().join("truth.csv");
    ok(&orient(
        &[
            "simulate",
            "--scenario",
            "rotations",
            "--duration",
            "4",
            "-o",
            raw.to_str().unwrap(),
            "--truth",
            truth.to_str().unwrap(),
        ],
        Duration::from_secs(60),
    ));
    let truth_recs =
        orient_io::log::LogReader::open(&truth, &orient_io::log::ReadOptions::default())
            .unwrap()
            .read_all()
            .unwrap();
    let emu = Emulator::start(&["--log", truth.to_str().unwrap(), "--fast"]);
    let log = dir.path().join("log.csv");
    ok(&orient(
        &[
            "device",
            "read",
            "--port",
            &emu.path,
            "--samples",
            "300",
            "-o",
            log.to_str().unwrap(),
        ],
        Duration::from_secs(30),
    ));
    emu.finish();
    let recs = orient_io::log::LogReader::open(&log, &orient_io::log::ReadOptions::default())
        .unwrap()
        .read_all()
        .unwrap();
    assert_eq!(recs.len(), 300);
    let mut matched = 0;
    for r in &recs {
        let k = (r.sample.t_s * 100.0).round() as usize;
        let Some(t) = truth_recs.get(k) else { continue };
        if (t.sample.t_s - r.sample.t_s).abs() > 1e-4 {
            continue;
        }
        matched += 1;
        // Rates and specific force through float32 registers; the attitude through int16.
        assert!(
            (r.sample.gyr - t.sample.gyr).norm() < 1e-5,
            "{r:?} vs {t:?}"
        );
        assert!((r.sample.acc - t.sample.acc).norm() < 1e-4);
        // The first row precedes the first quaternion packet.
        let Some(Ok(qw)) = r.get_f64("dev_qw") else {
            continue;
        };
        let q = orient_core::attitude::quat_from_wxyz(
            qw,
            r.get_f64("dev_qx").unwrap().unwrap(),
            r.get_f64("dev_qy").unwrap().unwrap(),
            r.get_f64("dev_qz").unwrap().unwrap(),
        )
        .unwrap();
        let err = orient_core::attitude::angle_between(&q, t.ref_q.as_ref().unwrap());
        assert!(
            err < 1e-4,
            "device attitude {err} rad from the log's at t = {}",
            t.sample.t_s
        );
    }
    assert!(
        matched >= 250,
        "only {matched} rows matched the log's time stamps"
    );
}

/// `device read --fuse ekf --foxglove 127.0.0.1:0`: a viewer of the test suite connects while
/// the device streams, and every transform it receives is the `fuse_q*` of the logged row
/// with its time stamp; the samples carry the device's units in their field names.
#[test]
fn read_with_foxglove_publishes_what_it_logs() {
    use orient_live::viewer::{Viewer, rotation_wxyz};
    let emu = Emulator::start(&["--scenario", "rotations"]);
    let dir = tmp();
    let log = dir.path().join("live.csv");
    let mut child = live_support::Guard::spawn(&[
        "device",
        "read",
        "--port",
        &emu.path,
        "--duration",
        "3",
        "--fuse",
        "ekf",
        "--foxglove",
        "127.0.0.1:0",
        "-o",
        log.to_str().unwrap(),
    ]);
    let (addr, _stderr) = child.listening(Duration::from_secs(30));
    let mut viewer = Viewer::connect(addr, Duration::from_secs(30)).expect("connect");
    viewer.subscribe_all().unwrap();
    let got = viewer.collect(Duration::from_secs(60)).expect("the stream");
    let text = ok(&child.wait(Duration::from_secs(30)));
    assert!(text.contains("1 viewer(s)"), "{text}");
    let (header, rows) = read_csv(&log);
    let (t, qw) = (col(&header, "t_s"), col(&header, "fuse_qw"));
    let by_time: std::collections::HashMap<u64, [f64; 4]> = rows
        .iter()
        .map(|r| {
            let ns = (num(&r[t]).unwrap() * 1e9).round() as u64;
            (ns, [0, 1, 2, 3].map(|k| num(&r[qw + k]).unwrap()))
        })
        .collect();
    let tf = viewer.channel("/orient/transform").unwrap();
    let transforms: Vec<_> = got.iter().filter(|r| r.subscription == tf).collect();
    assert!(
        transforms.len() * 2 >= rows.len() && transforms.len() <= rows.len(),
        "{} transforms for {} rows",
        transforms.len(),
        rows.len()
    );
    for r in &transforms {
        let q = live_support::canonical(rotation_wxyz(&r.payload).unwrap());
        assert_eq!(Some(&q), by_time.get(&r.log_time_ns), "{}", r.payload);
    }
    let raw = viewer.channel("/imu/raw").unwrap();
    let samples: Vec<serde_json::Value> = got
        .iter()
        .filter(|r| r.subscription == raw)
        .map(|r| serde_json::from_str(&r.payload).unwrap())
        .collect();
    assert!(samples.len() * 2 >= rows.len(), "{} samples", samples.len());
    assert!(samples.iter().all(|v| v["gyr_x_rad_s"].is_number()));
    assert!(samples.iter().any(|v| v["mag_x_norm"].is_number()));
    emu.finish();
}
