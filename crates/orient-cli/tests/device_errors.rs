//! Bad input to `orient device …` gives a clear error and a non-zero exit; `decode` on byte
//! strings from the protocol crate's test data (UM7 datasheet rev 1.6 packet format).

use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::Duration;

mod live_support;

fn orient(args: &[&str]) -> Output {
    live_support::run(args, Duration::from_secs(30))
}

/// Asserts failure and returns stderr.
fn fails(args: &[&str]) -> String {
    let out = orient(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        !out.status.success(),
        "orient {args:?} should fail; stdout: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(!err.trim().is_empty(), "no error message for {args:?}");
    err
}

/// Hex strings of packets in crates/orient-protocol/tests/data/binary_packets.csv.
fn packets(ids: &[&str]) -> Vec<u8> {
    let csv = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../orient-protocol/tests/data/binary_packets.csv");
    let text = std::fs::read_to_string(&csv).expect("protocol test data");
    let mut out = Vec::new();
    for id in ids {
        let line = text
            .lines()
            .find(|l| l.starts_with(&format!("{id},")))
            .unwrap_or_else(|| panic!("no row {id}"));
        let hex = line.split(',').nth(3).unwrap();
        for i in (0..hex.len()).step_by(2) {
            out.push(u8::from_str_radix(&hex[i..i + 2], 16).unwrap());
        }
    }
    out
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

#[test]
fn decode_the_protocol_test_packets() {
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = b"\x00garbage".to_vec();
    bytes.extend(packets(&[
        "um7_bcast_quat",
        "um7_bcast_euler",
        "um7_bcast_all_proc",
        "neg_bad_checksum",
        "um7_resp_command_complete_zero_gyros",
        "um7_bcast_health",
    ]));
    let cap = write(dir.path(), "um7.bin", &bytes);
    let csv = dir.path().join("um7.csv");
    let out = orient(&[
        "device",
        "decode",
        cap.to_str().unwrap(),
        "-o",
        csv.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("samples: 1"), "{text}");
    assert!(text.contains("checksum failures: 1"), "{text}");
    assert!(text.contains("command complete 1"), "{text}");
    let recs = orient_io::log::LogReader::open(&csv, &orient_io::log::ReadOptions::default())
        .unwrap()
        .read_all()
        .unwrap();
    assert_eq!(recs.len(), 1);
    let r = &recs[0];
    // gyro (0.5, -0.25, 1.0) °/s, accel (0.01, -0.02, 0.98) g at t = 100 s.
    assert!((r.sample.t_s - 100.0).abs() < 1e-9);
    assert!((r.sample.gyr.x - 0.5f64.to_radians()).abs() < 1e-6);
    assert!((r.sample.acc.z - 0.98 * 9.80665).abs() < 1e-4);
    // The Euler packet (yaw 179.49°) came after the quaternion: both are in the row.
    let yaw = r.get_f64("dev_yaw_deg").unwrap().unwrap();
    assert!((yaw - 179.4946).abs() < 0.01, "yaw {yaw}");
    let qz = r.get_f64("dev_qz").unwrap().unwrap();
    assert!((qz - 0.25882).abs() < 1e-3, "qz {qz}");

    // The UM6 answers make one UM6 sample (no time stamps: t = n / 100 Hz).
    let cap6 = write(
        dir.path(),
        "um6.bin",
        &packets(&["um6_gyro_proc_answer", "um6_accel_proc_answer"]),
    );
    let csv6 = dir.path().join("um6.csv");
    let out = orient(&[
        "device",
        "decode",
        cap6.to_str().unwrap(),
        "--device",
        "um6",
        "-o",
        csv6.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let recs = orient_io::log::LogReader::open(&csv6, &orient_io::log::ReadOptions::default())
        .unwrap()
        .read_all()
        .unwrap();
    assert_eq!(recs.len(), 1);
    assert!((recs[0].sample.gyr.x - 10f64.to_radians()).abs() < 1e-3);
    // Decoded with the wrong map, nothing is a sample: a clear error.
    let err = fails(&[
        "device",
        "decode",
        cap6.to_str().unwrap(),
        "-o",
        dir.path().join("x.csv").to_str().unwrap(),
    ]);
    assert!(err.contains("no UM7 sample"), "{err}");
}

#[test]
fn truncated_and_missing_captures_fail_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let all_proc = packets(&["um7_bcast_all_proc"]);
    let cut = write(dir.path(), "cut.bin", &all_proc[..30]);
    let out_csv = dir.path().join("out.csv");
    let err = fails(&[
        "device",
        "decode",
        cut.to_str().unwrap(),
        "-o",
        out_csv.to_str().unwrap(),
    ]);
    assert!(err.contains("no UM7 sample"), "{err}");
    assert!(err.contains("ends inside a packet"), "{err}");
    assert!(!out_csv.exists(), "no output on failure");

    let empty = write(dir.path(), "empty.bin", &[]);
    let err = fails(&[
        "device",
        "decode",
        empty.to_str().unwrap(),
        "-o",
        out_csv.to_str().unwrap(),
    ]);
    assert!(err.contains("0 bytes"), "{err}");

    let err = fails(&[
        "device",
        "decode",
        dir.path().join("missing.bin").to_str().unwrap(),
        "-o",
        out_csv.to_str().unwrap(),
    ]);
    assert!(err.contains("missing.bin"), "{err}");
}

#[test]
fn bad_arguments_fail_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let cap = write(dir.path(), "c.bin", &packets(&["um7_bcast_all_proc"]));
    let out = dir.path().join("o.csv");
    let err = fails(&[
        "device",
        "decode",
        cap.to_str().unwrap(),
        "--device",
        "um9",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(err.contains("um9") && err.contains("um7"), "{err}");

    let port = "/dev/orient-no-such-port";
    let err = fails(&[
        "device",
        "read",
        "--port",
        port,
        "--packets",
        "10",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(err.contains(port), "{err}");
    assert!(!out.exists());
    let err = fails(&["device", "info", "--port", port]);
    assert!(err.contains(port), "{err}");
    let err = fails(&[
        "device",
        "read",
        "--port",
        port,
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(err.contains("--packets"), "{err}");
    let err = fails(&[
        "device",
        "read",
        "--port",
        port,
        "--packets",
        "1",
        "--raw",
        "--fuse",
        "ekf",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(err.contains("--raw"), "{err}");

    // Destructive commands refuse before touching the port when nobody can confirm.
    for sub in ["flash-commit", "factory-reset"] {
        let err = fails(&["device", sub, "--port", port]);
        assert!(err.contains("refusing") && err.contains("--yes"), "{err}");
    }
    let err = fails(&[
        "device",
        "emulate",
        "--pty",
        "--scenario",
        "nowhere",
        "--duration",
        "1",
    ]);
    assert!(err.contains("unknown scenario"), "{err}");
    let err = fails(&[
        "device",
        "emulate",
        "--pty",
        "--rate",
        "300",
        "--duration",
        "1",
    ]);
    assert!(err.contains("--rate"), "{err}");
}
