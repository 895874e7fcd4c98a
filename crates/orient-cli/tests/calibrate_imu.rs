//! `orient calibrate imu` (Tedaldi multi-position accelerometer + gyro) on simulated sessions
//! against the simulator's true calibration, its refusals of unusable sessions, and the imu_tk
//! Xsens session when ../shared/data is present.

mod calibrate_support;

use calibrate_support::{assert_png, fails, max_diff, model, ok, shared_data, simulate};

/// 20 poses over the sphere, 3 s holds, typical MEMS errors at a constant 25 °C.
const MULTIPOSE: &str = r#"
seed = 3
rate_hz = 100.0
[trajectory]
kind = "multipose"
poses = 20
hold_s = 3.0
slew_s = 2.0
[imu]
preset = "typical_mems"
"#;

#[test]
fn imu_recovers_the_simulated_calibration_and_keeps_other_sections() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    simulate(d, "mp", MULTIPOSE);
    let out = ok(
        &[
            "calibrate",
            "imu",
            "mp.csv",
            "-o",
            "cal.toml",
            "--base",
            "mp_true.toml",
            "--init-rest",
            "2.5",
            "--plot",
            "res.png",
        ],
        d,
    );
    assert!(out.contains("condition number"), "{out}");
    assert!(out.contains("identifiable"), "{out}");
    assert!(
        out.contains("static interval edges refined with the gyro"),
        "{out}"
    );
    assert!(out.contains("joint maximum likelihood"), "{out}");
    assert_png(&d.join("res.png"));
    assert_png(&d.join("res-gyro.png"));

    let truth = model(&d.join("mp_true.toml"));
    let got = model(&d.join("cal.toml"));
    let t = Some(25.0);
    let sa = got.accel.intrinsic.sensitivity().eval(t);
    let sa_true = truth.accel.intrinsic.sensitivity().eval(t);
    let ba = got.accel.intrinsic.bias().eval(t);
    let ba_true = truth.accel.intrinsic.bias().eval(t);
    let sg = got.gyro.intrinsic.sensitivity().eval(t);
    let sg_true = truth.gyro.intrinsic.sensitivity().eval(t);
    let bg = got.gyro.intrinsic.bias().eval(t);
    let bg_true = truth.gyro.intrinsic.bias().eval(t);
    println!(
        "accel sensitivity {sa:?} (true {sa_true:?}), bias {ba:?} (true {ba_true:?})\n\
         gyro sensitivity {sg:?} (true {sg_true:?}), bias {bg:?} (true {bg_true:?})"
    );
    assert!(max_diff(&sa, &sa_true) < 1.5e-3, "accel sensitivity");
    assert!(max_diff(&ba, &ba_true) < 0.01, "accel bias, m/s²");
    assert!(max_diff(&sg, &sg_true) < 5e-3, "gyro sensitivity");
    // The joint refinement estimates C_ag (typical_mems: up to 0.05 °/s per g), so the bias is
    // the g-free one.
    assert!(max_diff(&bg, &bg_true) < 3e-4, "gyro bias, rad/s");
    let cag_err = (got.gyro.g_sensitivity - truth.gyro.g_sensitivity).amax();
    println!(
        "C_ag {} (true {}), max error {cag_err:.3e} rad/s per m/s²",
        got.gyro.g_sensitivity, truth.gyro.g_sensitivity
    );
    assert!(cag_err < 1.5e-5, "C_ag error {cag_err}");
    // Corrected specific force of a tilted sample of gravity has |a| = g.
    let raw = truth.accel.intrinsic.gain(t)
        * orient_core::Vector3::new(3.0, -4.0, 8.0).normalize()
        * orient_core::STANDARD_GRAVITY
        + ba_true;
    let a = got.accel.correct(&raw, t);
    assert!(
        (a.norm() - orient_core::STANDARD_GRAVITY).abs() < 0.005,
        "{a:?}"
    );
    // The magnetometer section of the base file is kept as it was.
    let base = orient_io::calfile::CalFile::load(d.join("mp_true.toml")).unwrap();
    let cal = orient_io::calfile::CalFile::load(d.join("cal.toml")).unwrap();
    assert_eq!(cal.magnetometer, base.magnetometer);

    // --no-joint: Tedaldi's two stages only, C_ag zero, the bias at rest (which holds C_ag·a
    // of the first pose).
    let out = ok(
        &[
            "calibrate",
            "imu",
            "mp.csv",
            "-o",
            "tedaldi.toml",
            "--init-rest",
            "2.5",
            "--no-joint",
        ],
        d,
    );
    assert!(!out.contains("joint maximum likelihood"), "{out}");
    assert!(
        out.contains("`orient calibrate gsens` separates them"),
        "{out}"
    );
    let ted = model(&d.join("tedaldi.toml"));
    assert_eq!(ted.gyro.g_sensitivity, orient_core::Matrix3::zeros());
    assert!(max_diff(&ted.gyro.intrinsic.bias().eval(t), &bg_true) < 1.5e-3);
    assert!(max_diff(&ted.accel.intrinsic.sensitivity().eval(t), &sa_true) < 1.5e-3);

    // --no-gyro leaves the gyroscope section of the (now existing) output untouched.
    ok(
        &[
            "calibrate",
            "imu",
            "mp.csv",
            "-o",
            "cal.toml",
            "--init-rest",
            "2.5",
            "--no-gyro",
        ],
        d,
    );
    let again = orient_io::calfile::CalFile::load(d.join("cal.toml")).unwrap();
    assert_eq!(again.gyroscope, cal.gyroscope);
}

#[test]
fn imu_refuses_sessions_it_cannot_calibrate() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Too few poses: 6 orientations.
    simulate(d, "few", &MULTIPOSE.replace("poses = 20", "poses = 6"));
    let e = fails(
        &[
            "calibrate",
            "imu",
            "few.csv",
            "-o",
            "x.toml",
            "--init-rest",
            "2.5",
        ],
        d,
    );
    assert!(e.contains("at least 9") && e.contains("poses"), "{e}");
    // Planar: twelve poses rolled about x only, so x never sees gravity.
    let mut planar =
        String::from("seed = 5\nrate_hz = 50.0\n[trajectory]\nkind = \"static\"\nslew_s = 2.0\n");
    for i in 0..12 {
        planar.push_str(&format!(
            "[[trajectory.poses]]\nyaw_deg = 0.0\npitch_deg = 0.0\nroll_deg = {}\nhold_s = {}\n",
            30 * i,
            if i == 0 { 10.0 } else { 4.0 }
        ));
    }
    planar.push_str("[imu]\npreset = \"typical_mems\"\n");
    simulate(d, "planar", &planar);
    let e = fails(
        &[
            "calibrate",
            "imu",
            "planar.csv",
            "-o",
            "x.toml",
            "--init-rest",
            "8",
        ],
        d,
    );
    assert!(e.contains("up and down"), "{e}");
    // Missing columns: a gyro-only log.
    let text = std::fs::read_to_string(d.join("few.csv")).unwrap();
    let gyro_only: String = text
        .lines()
        .map(|l| l.split(',').take(4).collect::<Vec<_>>().join(",") + "\n")
        .collect();
    std::fs::write(d.join("gyro_only.csv"), gyro_only).unwrap();
    let e = fails(&["calibrate", "imu", "gyro_only.csv", "-o", "x.toml"], d);
    assert!(e.contains("acc_x"), "{e}");
    // An initial rest longer than the log.
    let e = fails(
        &[
            "calibrate",
            "imu",
            "few.csv",
            "-o",
            "x.toml",
            "--init-rest",
            "100",
        ],
        d,
    );
    assert!(e.contains("--init-rest"), "{e}");
    // An initial rest that is not at rest (the first pose is held 3 s).
    let e = fails(
        &[
            "calibrate",
            "imu",
            "few.csv",
            "-o",
            "x.toml",
            "--init-rest",
            "10",
        ],
        d,
    );
    assert!(e.contains("moves at t = 3.0 s"), "{e}");
    assert!(!d.join("x.toml").exists());
}

/// The imu_tk Xsens session (raw counts, ~50 s initial rest, 37 poses): the inverse scales of
/// the published reference, within 0.5 % (accelerometer) and 1 % (gyro).
#[test]
fn imu_on_the_imutk_xsens_session() {
    let Some(data) = shared_data("imutk_xsens") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let input = data.join("xsens_imu.csv");
    let out = ok(
        &[
            "calibrate",
            "imu",
            input.to_str().unwrap(),
            "-o",
            "xsens.toml",
            "--init-rest",
            "40",
            "--gravity",
            "9.81744",
        ],
        d,
    );
    assert!(out.contains("counts"), "{out}");
    let cal = orient_io::calfile::CalFile::load(d.join("xsens.toml")).unwrap();
    assert_eq!(
        cal.accelerometer.as_ref().unwrap().raw_unit,
        orient_io::log::AccUnit::Counts
    );
    let m = model(&d.join("xsens.toml"));
    let sa = m.accel.intrinsic.sensitivity().eval(None);
    let sg = m.gyro.intrinsic.sensitivity().eval(None);
    println!("xsens: accel {sa:?} counts per m/s², gyro {sg:?} counts per rad/s");
    for (got, want) in sa.iter().zip([414.4, 412.0, 414.6]) {
        assert!((got / want - 1.0).abs() < 0.005, "accel {got} vs {want}");
    }
    for (got, want) in sg.iter().zip([4778.0, 4765.0, 4775.0]) {
        assert!((got / want - 1.0).abs() < 0.01, "gyro {got} vs {want}");
    }
}
