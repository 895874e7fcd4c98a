//! `orient fuse` on ROS 2 MCAP recordings written by an independent writer (the Python
//! `mcap-ros2-support` package, `crates/orient-io/tests/bags/make_fixtures.py`): the same
//! attitude as from the CSV rows the recording was made from, and the MCAP output (one
//! `sensor_msgs/msg/Imu` per row with the orientation, x y z w, and its covariance; the flags;
//! the `foxglove.FrameTransform`).
//!
//! `broad_trial_mcap_matches_csv` is opt-in: it writes a whole BROAD trial to MCAP with the
//! Python tooling, and runs when `crates/orient-io/scripts/.venv` (with the packages of
//! `requirements-bags.txt`) and `../shared/data/broad` exist; it says why it skipped otherwise.

mod fuse_support;

use fuse_support::{EXCERPT, ok, orient};
use std::path::{Path, PathBuf};

fn bags() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../orient-io/tests/bags")
}

/// The first `n` data rows of the excerpt as a CSV.
fn head_csv(dir: &Path, n: usize) -> PathBuf {
    let text = std::fs::read_to_string(EXCERPT).unwrap();
    let head: Vec<&str> = text.lines().take(n + 1).collect();
    let p = dir.join("head.csv");
    std::fs::write(&p, head.join("\n") + "\n").unwrap();
    p
}

/// The quaternions (w, x, y, z) and times of a fuse CSV.
fn csv_quats(p: &Path) -> Vec<(f64, [f64; 4])> {
    let mut r = csv::Reader::from_path(p).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    let (t, w, x, y, z) = (col("t_s"), col("qw"), col("qx"), col("qy"), col("qz"));
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            let f = |i: usize| rec[i].parse::<f64>().unwrap();
            (f(t), [f(w), f(x), f(y), f(z)])
        })
        .collect()
}

/// One decoded output Imu: stamp (ns), orientation (w, x, y, z), orientation covariance.
struct OutImu {
    stamp_ns: i64,
    q_wxyz: [f64; 4],
    cov: [f64; 9],
}

fn f64_at(b: &[u8], at: usize) -> f64 {
    f64::from_le_bytes(b[at..at + 8].try_into().unwrap())
}

/// Reads the fuse MCAP with the `mcap` crate and decodes the Imu messages by their CDR
/// layout (header: sec, nanosec, frame_id; then the float64 fields aligned to 8 from byte 4).
fn mcap_output(p: &Path) -> (Vec<OutImu>, Vec<String>, usize) {
    let bytes = std::fs::read(p).unwrap();
    let mut imu = Vec::new();
    let mut tf = Vec::new();
    let mut diag = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let schema = m.channel.schema.as_ref().unwrap().name.clone();
        match schema.as_str() {
            "sensor_msgs/msg/Imu" => {
                let b = &m.data;
                assert_eq!(&b[..2], &[0, 1], "little-endian CDR");
                let sec = i32::from_le_bytes(b[4..8].try_into().unwrap());
                let nsec = u32::from_le_bytes(b[8..12].try_into().unwrap());
                let len = u32::from_le_bytes(b[12..16].try_into().unwrap()) as usize;
                assert_eq!(&b[16..16 + len], b"imu_link\0");
                let end = 16 + len;
                let start = 4 + (end - 4).div_ceil(8) * 8;
                let v: Vec<f64> = (0..13).map(|k| f64_at(b, start + 8 * k)).collect();
                imu.push(OutImu {
                    stamp_ns: i64::from(sec) * 1_000_000_000 + i64::from(nsec),
                    // The message's order is x, y, z, w.
                    q_wxyz: [v[3], v[0], v[1], v[2]],
                    cov: v[4..13].try_into().unwrap(),
                });
            }
            "foxglove.FrameTransform" => tf.push(String::from_utf8(m.data.to_vec()).unwrap()),
            "diagnostic_msgs/msg/DiagnosticArray" => diag += 1,
            s => panic!("unexpected schema {s}"),
        }
    }
    (imu, tf, diag)
}

/// The angle between two unit quaternions, degrees.
fn angle_deg(a: [f64; 4], b: [f64; 4]) -> f64 {
    let d: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
    2.0 * d.abs().min(1.0).acos().to_degrees()
}

/// `orient fuse IN -o OUT --frame enu` in `d`.
fn fuse_enu(input: &Path, out: &str, d: &Path) -> String {
    ok(&orient(
        &["fuse", input.to_str().unwrap(), "-o", out, "--frame", "enu"],
        d,
    ))
}

/// Fuses `csv` and `bag` (to CSV) and says which share of rows agree within 0.01°, and the
/// largest difference; returns the bag's attitudes.
fn compare(csv: &Path, bag: &Path, d: &Path, what: &str) -> Vec<(f64, [f64; 4])> {
    fuse_enu(csv, "from_csv.csv", d);
    fuse_enu(bag, "from_bag.csv", d);
    let a = csv_quats(&d.join("from_csv.csv"));
    let b = csv_quats(&d.join("from_bag.csv"));
    let (within, max) = agreement(&a, &b);
    println!(
        "{what} ({} rows): MCAP vs CSV {:.3} % of rows within 0.01°, max {max:.2e}°",
        a.len(),
        within * 100.0
    );
    assert!(within >= 0.99, "{within} (max {max}°)");
    b
}

/// Fraction of rows whose attitudes agree within 0.01°, and the largest difference.
fn agreement(a: &[(f64, [f64; 4])], b: &[(f64, [f64; 4])]) -> (f64, f64) {
    assert_eq!(a.len(), b.len());
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| angle_deg(x.1, y.1)).collect();
    let within = d.iter().filter(|&&v| v <= 0.01).count() as f64 / d.len() as f64;
    (within, d.iter().copied().fold(0.0, f64::max))
}

#[test]
fn mcap_input_fuses_like_its_csv_and_writes_ros_messages() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let csv_in = head_csv(d, 1500);
    let bag = bags().join("broad01_head.mcap");
    let b = compare(&csv_in, &bag, d, "BROAD excerpt head");

    let out = fuse_enu(&bag, "out.mcap", d);
    assert!(out.contains("out.mcap"), "{out}");
    let (imu, tf, diag) = mcap_output(&d.join("out.mcap"));
    assert_eq!(imu.len(), 1500, "one Imu per input row");
    assert_eq!(tf.len(), 1500);
    assert_eq!(diag, 1500);
    let mut filled = 0;
    for (m, (t, q)) in imu.iter().zip(&b) {
        assert!((m.stamp_ns as f64 * 1e-9 - t).abs() < 1e-6);
        assert!(angle_deg(m.q_wxyz, *q) < 1e-3, "x, y, z, w order");
        if m.cov[0] > 0.0 && m.cov[4] > 0.0 && m.cov[8] > 0.0 {
            filled += 1;
        }
        assert_eq!([m.cov[1], m.cov[2], m.cov[3]], [0.0; 3]);
    }
    assert_eq!(filled, 1500, "the EKF's σ fill the orientation covariance");
    assert!(
        tf[0].contains(r#""parent_frame_id":"map""#)
            && tf[0].contains(r#""child_frame_id":"imu_link""#),
        "{}",
        tf[0]
    );
}

#[test]
fn ned_output_names_its_parent_frame_and_converts_by_the_documented_rotation() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let bag = bags().join("lowrate_mag.mcap");
    ok(&orient(
        &["fuse", bag.to_str().unwrap(), "-o", "ned.mcap"],
        d,
    ));
    ok(&orient(
        &[
            "fuse",
            bag.to_str().unwrap(),
            "-o",
            "enu.mcap",
            "--frame",
            "enu",
        ],
        d,
    ));
    let (ned, tf, _) = mcap_output(&d.join("ned.mcap"));
    let (enu, _, _) = mcap_output(&d.join("enu.mcap"));
    assert!(
        tf[0].contains(r#""parent_frame_id":"map_ned""#),
        "{}",
        tf[0]
    );
    // q_enu = q(ENU←NED) ⊗ q_ned with q(ENU←NED) = (0, √½, √½, 0).
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let mul = |a: [f64; 4], b: [f64; 4]| {
        [
            a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
            a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
            a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
            a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
        ]
    };
    let last = ned.len() - 1;
    let conv = mul([0.0, h, h, 0.0], ned[last].q_wxyz);
    let diff = angle_deg(conv, enu[last].q_wxyz);
    assert!(diff < 0.5, "NED→ENU by the rotation: {diff}°");
}

#[test]
fn bag_errors_reach_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let two = bags().join("two_imus.mcap");
    let out = orient(&["fuse", two.to_str().unwrap(), "-o", "x.csv"], d);
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains("two_imus.mcap") && e.contains("--imu-topic"),
        "{e}"
    );
    ok(&orient(
        &[
            "fuse",
            two.to_str().unwrap(),
            "-o",
            "x.csv",
            "--imu-topic",
            "/imu2/data_raw",
            "--no-mag",
        ],
        d,
    ));
}

/// The opt-in check of the issue: a whole BROAD trial written to MCAP by the Python `mcap`
/// library fuses to the attitude of its CSV (99 % of rows within 0.01°).
#[test]
fn broad_trial_mcap_matches_csv() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let py = root.join("crates/orient-io/scripts/.venv/bin/python");
    let trial = [
        "../shared/data/broad",
        "../../shared/data/broad",
        "/work/shared/data/broad",
    ]
    .iter()
    .map(|p| root.join(p).join("06_undisturbed_fast_rotation_A.csv"))
    .find(|p| p.exists());
    // The venv must have the writer (a half-made venv skips too).
    let has_mcap = py.exists()
        && std::process::Command::new(&py)
            .args(["-c", "import mcap, mcap_ros2"])
            .status()
            .is_ok_and(|s| s.success());
    let (true, Some(trial)) = (has_mcap, trial) else {
        println!(
            "SKIPPED broad_trial_mcap_matches_csv: needs {} (python3 -m venv …; pip install -r \
             crates/orient-io/scripts/requirements-bags.txt) and shared/data/broad",
            py.display()
        );
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let bag = d.join("trial.mcap");
    let st = std::process::Command::new(&py)
        .arg(root.join("crates/orient-io/tests/bags/make_fixtures.py"))
        .args(["--full", trial.to_str().unwrap(), bag.to_str().unwrap()])
        .status()
        .unwrap();
    assert!(st.success());
    let b = compare(&trial, &bag, d, "BROAD trial 06");
    fuse_enu(&bag, "bag.mcap", d);
    let (imu, _, _) = mcap_output(&d.join("bag.mcap"));
    assert_eq!(imu.len(), b.len(), "one Imu per input row");
    assert!(imu.iter().all(|m| m.cov[0] > 0.0));
    // And read by the independent decoder (mcap-ros2-support parses orient's schemas).
    let out = std::process::Command::new(&py)
        .arg(root.join("crates/orient-io/tests/bags/make_fixtures.py"))
        .args(["--check-output", d.join("bag.mcap").to_str().unwrap()])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    let n = b.len();
    assert_eq!(
        text.trim(),
        format!("imu {n} diag {n} transform {n} cov_filled {n}"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
