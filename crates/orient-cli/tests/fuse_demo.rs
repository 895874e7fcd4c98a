//! The main job and `orient fuse` as a user runs them: the bundled real log, the output columns,
//! frames, and wrong input.

mod fuse_support;

use fuse_support::{EXCERPT, errors, orient};

#[test]
fn demo_scores_every_filter_on_the_bundled_log() {
    let dir = tempfile::tempdir().unwrap();
    let out = orient(&["demo", "-o", "fused.csv"], dir.path());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [
        "ekf",
        "madgwick",
        "mahony",
        "complementary",
        "chr-euler",
        "chr-quaternion",
    ] {
        let line = stdout
            .lines()
            .find(|l| l.starts_with(f))
            .unwrap_or_else(|| panic!("no line for {f}:\n{stdout}"));
        let nums: Vec<f64> = line
            .split_whitespace()
            .skip(1)
            .map(|x| x.parse().unwrap())
            .collect();
        assert_eq!(nums.len(), 4, "{line}");
        assert!(
            nums[..3]
                .iter()
                .all(|x| x.is_finite() && *x >= 0.0 && *x < 20.0),
            "{line}"
        );
    }
    let fused = std::fs::read_to_string(dir.path().join("fused.csv")).unwrap();
    assert_eq!(fused.lines().count(), 17144);
}

#[test]
fn fuse_output_columns_frames_and_score() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let enu = orient(&["fuse", EXCERPT, "-o", "enu.csv", "--frame", "enu"], d);
    assert!(
        enu.status.success(),
        "{}",
        String::from_utf8_lossy(&enu.stderr)
    );
    let ned = orient(&["fuse", EXCERPT, "-o", "ned.csv", "--ref-frame", "enu"], d);
    assert!(ned.status.success());
    // The frame of the output does not change the error against the reference.
    let (e1, e2) = (
        errors(&String::from_utf8_lossy(&enu.stdout)),
        errors(&String::from_utf8_lossy(&ned.stdout)),
    );
    for k in 0..3 {
        assert!((e1[k] - e2[k]).abs() < 1e-6, "{e1:?} vs {e2:?}");
    }
    // The project's filter on this real excerpt: within a few degrees of the optical reference.
    assert!(e1[0] < 5.0 && e1[2] < 1.5, "{e1:?}");
    let text = std::fs::read_to_string(d.join("enu.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        &header[..8],
        &[
            "t_s",
            "qw",
            "qx",
            "qy",
            "qz",
            "yaw_deg",
            "pitch_deg",
            "roll_deg"
        ]
    );
    assert!(header.contains(&"lin_acc_u_m_s2") && header.contains(&"mag_disturbed"));
    let last: Vec<f64> = text
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    let n = (last[1].powi(2) + last[2].powi(2) + last[3].powi(2) + last[4].powi(2)).sqrt();
    assert!(
        (n - 1.0).abs() < 1e-9 && last[1] >= 0.0,
        "unit quaternion with w ≥ 0"
    );
    // NED and ENU outputs describe the same physical attitude: q_enu = (0, √½, √½, 0) ⊗ q_ned.
    let ned_text = std::fs::read_to_string(d.join("ned.csv")).unwrap();
    let q = |line: &str| -> Vec<f64> {
        line.split(',')
            .skip(1)
            .take(4)
            .map(|x| x.parse().unwrap())
            .collect()
    };
    let (a, b) = (
        q(text.lines().nth(5000).unwrap()),
        q(ned_text.lines().nth(5000).unwrap()),
    );
    let h = 0.5f64.sqrt();
    // (0, h, h, 0) ⊗ (w, x, y, z) = h·(−x − y, w + z, w − z, y − x)
    let c = [
        h * (-b[1] - b[2]),
        h * (b[0] + b[3]),
        h * (b[0] - b[3]),
        h * (b[2] - b[1]),
    ];
    let dot: f64 = a.iter().zip(&c).map(|(p, r)| p * r).sum();
    assert!(
        (dot.abs() - 1.0).abs() < 1e-9,
        "ENU {a:?} vs converted NED {c:?}"
    );
}

#[test]
fn fuse_smoothing_and_every_filter_run() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let s = orient(
        &[
            "fuse",
            EXCERPT,
            "-o",
            "s.csv",
            "--ref-frame",
            "enu",
            "--smooth",
        ],
        d,
    );
    assert!(s.status.success(), "{}", String::from_utf8_lossy(&s.stderr));
    for f in [
        "madgwick",
        "mahony",
        "complementary",
        "chr-euler",
        "chr-quaternion",
    ] {
        let o = orient(
            &["fuse", EXCERPT, "-o", "f.csv", "--filter", f, "--no-mag"],
            d,
        );
        assert!(
            o.status.success(),
            "{f}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

#[test]
fn fuse_refuses_wrong_input_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("bad.csv"),
        "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n0,0,0,0,0,0,9.8\n0.01,0,zz,0,0,0,9.8\n",
    )
    .unwrap();
    std::fs::write(d.join("out.csv"), "previous").unwrap();
    let o = orient(&["fuse", "bad.csv", "-o", "out.csv"], d);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("bad.csv line 3") && err.contains("gyr_y"),
        "{err}"
    );
    // The previous output survives a failed run.
    assert_eq!(
        std::fs::read_to_string(d.join("out.csv")).unwrap(),
        "previous"
    );
    let o = orient(&["fuse", "missing.csv", "-o", "x.csv"], d);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("missing.csv"));
    let o = orient(
        &[
            "fuse", EXCERPT, "-o", "x.csv", "--filter", "madgwick", "--smooth",
        ],
        d,
    );
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("--smooth"));
    let o = orient(
        &["fuse", EXCERPT, "-o", "x.csv", "--set", "no_such_setting=1"],
        d,
    );
    assert!(!o.status.success(), "an unknown setting is refused");
    let o = orient(&["fuse", EXCERPT, "-o", "x.csv", "--filter", "kalman"], d);
    assert!(!o.status.success());
}
