//! `orient calibrate allan` on a simulated 20-minute rest: the identified white noise against the
//! simulator's noise densities (typical MEMS: 0.01 °/s/√Hz, 200 µg/√Hz), the JSON and the plots;
//! refusal of a log too short and the warning on a log that moves.

mod calibrate_support;

use calibrate_support::{assert_png, fails, ok, simulate};

const STILL: &str = r#"
seed = 11
rate_hz = 50.0
[trajectory]
kind = "static"
slew_s = 1.0
[[trajectory.poses]]
yaw_deg = 0.0
pitch_deg = 0.0
roll_deg = 0.0
hold_s = 1200.0
[imu]
preset = "typical_mems"
"#;

#[test]
fn allan_identifies_the_simulated_noise() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    simulate(d, "still", STILL);
    let out = ok(
        &[
            "calibrate",
            "allan",
            "still.csv",
            "--sensor",
            "both",
            "--plot",
            "adev.png",
            "--json",
            "adev.json",
        ],
        d,
    );
    assert!(out.contains("°/√h") && out.contains("µg/√Hz"), "{out}");
    assert!(out.contains("filter settings"), "{out}");
    // The EKF setting in the unit `--set` takes (°/s/√Hz), with the line to pass.
    let key = "--set gyro_noise_dps_rt_hz=";
    let at = out.find(key).unwrap_or_else(|| panic!("{out}"));
    let v: f64 = out[at + key.len()..]
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((v / 0.01 - 1.0).abs() < 0.1, "{v} °/s/√Hz\n{out}");
    assert!(!out.contains("moved"), "{out}");
    assert_png(&d.join("adev.png"));
    assert_png(&d.join("adev-accel.png"));
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("adev.json")).unwrap()).unwrap();
    let n_gyro = 0.01f64.to_radians();
    let n_acc = 200e-6 * orient_core::STANDARD_GRAVITY;
    for (sensor, truth) in [("gyro", n_gyro), ("accel", n_acc)] {
        for axis in j[sensor]["axes"].as_array().unwrap() {
            let n = axis["white_noise_per_sqrt_hz"].as_f64().unwrap();
            println!(
                "{sensor} {}: white noise {n:.4e} (true {truth:.4e})",
                axis["axis"]
            );
            assert!((n / truth - 1.0).abs() < 0.1, "{sensor}: {n} vs {truth}");
            assert!(axis["bias_instability"].as_f64().unwrap() > 0.0);
            assert!(axis["tau_s"].as_array().unwrap().len() > 20);
        }
    }
}

#[test]
fn allan_refuses_a_short_log_and_a_moving_one() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    simulate(d, "tiny", &STILL.replace("hold_s = 1200.0", "hold_s = 0.2"));
    let e = fails(&["calibrate", "allan", "tiny.csv"], d);
    assert!(e.contains("at rest"), "{e}");
    let moving = STILL.replace(
        "hold_s = 1200.0",
        "hold_s = 60.0\n[[trajectory.poses]]\nyaw_deg = 0.0\npitch_deg = 30.0\nroll_deg = 0.0\nhold_s = 60.0",
    );
    simulate(d, "moving", &moving);
    let e = fails(&["calibrate", "allan", "moving.csv"], d);
    assert!(
        e.contains("moved or tilted") && e.contains("--allow-motion"),
        "{e}"
    );
    let out = ok(&["calibrate", "allan", "moving.csv", "--allow-motion"], d);
    assert!(out.contains("warning: the sensor moved"), "{out}");
}

/// The MPU-6050 logs (../shared/data/mpu6050_multipose, MIT, Copyright (c) 2025 tomisuarez2):
/// `calibrate imu` on the 10-pose session (raw counts), then `calibrate allan --cal` on the
/// 449 s rest, so the noise comes out in °/s and µg; the same log in counts gives the same
/// white noise over the fitted scale.
#[test]
fn allan_on_the_mpu6050_rest_log_through_its_calibration() {
    let Some(data) = calibrate_support::shared_data("mpu6050_multipose") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cols = "acc_x=ax,acc_y=ay,acc_z=az,gyr_x=gx,gyr_y=gy,gyr_z=gz";
    let session = data.join("multipose_calibration.csv");
    let out = ok(
        &[
            "calibrate",
            "imu",
            session.to_str().unwrap(),
            "--columns",
            cols,
            "--units",
            "acc=counts,gyr=counts",
            "--init-rest",
            "30",
            "-o",
            "mpu.toml",
        ],
        d,
    );
    // Ten poses cannot determine every misalignment; the report says which.
    assert!(out.contains("cannot be identified"), "{out}");
    let rest = data.join("static_449s.csv");
    ok(
        &[
            "calibrate",
            "allan",
            rest.to_str().unwrap(),
            "--columns",
            cols,
            "--cal",
            "mpu.toml",
            "--sensor",
            "both",
            "--json",
            "si.json",
        ],
        d,
    );
    ok(
        &[
            "calibrate",
            "allan",
            rest.to_str().unwrap(),
            "--columns",
            cols,
            "--units",
            "acc=counts,gyr=counts",
            "--sensor",
            "both",
            "--json",
            "counts.json",
        ],
        d,
    );
    let read = |f: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(d.join(f)).unwrap()).unwrap()
    };
    let (si, counts) = (read("si.json"), read("counts.json"));
    let m = calibrate_support::model(&d.join("mpu.toml"));
    let sg = m.gyro.intrinsic.sensitivity().eval(None);
    let sa = m.accel.intrinsic.sensitivity().eval(None);
    for k in 0..3 {
        let white = |j: &serde_json::Value, s: &str| {
            j[s]["axes"][k]["white_noise_per_sqrt_hz"].as_f64().unwrap()
        };
        let g = white(&si, "gyro").to_degrees();
        let a = white(&si, "accel") / orient_core::STANDARD_GRAVITY * 1e6;
        println!("mpu6050 axis {k}: gyro {g:.5} °/s/√Hz, accel {a:.1} µg/√Hz");
        assert!((0.002..0.05).contains(&g), "gyro {g}");
        assert!((100.0..1000.0).contains(&a), "accel {a}");
        // Counts over the fitted sensitivity: equal to a few % (misalignment mixes the axes).
        let gc = white(&counts, "gyro") / sg[k];
        let ac = white(&counts, "accel") / sa[k];
        assert!(
            (gc / white(&si, "gyro") - 1.0).abs() < 0.05,
            "gyro counts {gc}"
        );
        assert!(
            (ac / white(&si, "accel") - 1.0).abs() < 0.05,
            "accel counts {ac}"
        );
    }
}
