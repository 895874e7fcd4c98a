//! `orient calibrate allan --export`: the Kalibr file of a simulated static log holds the
//! simulator's noise densities (typical MEMS: gyro 0.01 °/s/√Hz, accelerometer 200 µg/√Hz)
//! within 5 %; every format has its keys and states the discrete-time conversion.

mod calibrate_support;

use calibrate_support::{fails, ok, simulate};
use std::collections::BTreeMap;

const STILL: &str = r#"
seed = 5
rate_hz = 100.0
[trajectory]
kind = "static"
slew_s = 1.0
[[trajectory.poses]]
yaw_deg = 0.0
pitch_deg = 0.0
roll_deg = 0.0
hold_s = 1800.0
[imu]
preset = "typical_mems"
"#;

/// `key: value` lines of a flat YAML file (comments dropped).
fn yaml(text: &str) -> BTreeMap<String, String> {
    text.lines()
        .map(|l| l.split('#').next().unwrap().trim())
        .filter_map(|l| l.split_once(':'))
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .collect()
}

#[test]
fn kalibr_export_holds_the_simulated_densities() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    simulate(d, "still", STILL);
    let out = ok(
        &[
            "calibrate",
            "allan",
            "still.csv",
            "--export",
            "kalibr",
            "-o",
            "imu.yaml",
        ],
        d,
    );
    assert!(
        out.contains("kalibr noise parameters written to imu.yaml"),
        "{out}"
    );
    let text = std::fs::read_to_string(d.join("imu.yaml")).unwrap();
    let y = yaml(&text);
    let num = |k: &str| -> f64 { y[k].parse().unwrap_or_else(|e| panic!("{k}: {e}\n{text}")) };
    let gyro_true = 0.01f64.to_radians();
    let acc_true = 200e-6 * orient_core::STANDARD_GRAVITY;
    let g = num("gyroscope_noise_density");
    let a = num("accelerometer_noise_density");
    println!(
        "Kalibr export: gyro {g:.4e} rad/s/√Hz (simulated {gyro_true:.4e}, {:+.2} %), accel \
         {a:.4e} m/s²/√Hz (simulated {acc_true:.4e}, {:+.2} %)",
        (g / gyro_true - 1.0) * 100.0,
        (a / acc_true - 1.0) * 100.0
    );
    assert!(
        (g / gyro_true - 1.0).abs() < 0.05,
        "{g} vs {gyro_true}\n{text}"
    );
    assert!(
        (a / acc_true - 1.0).abs() < 0.05,
        "{a} vs {acc_true}\n{text}"
    );
    assert!(num("gyroscope_random_walk") > 0.0 && num("accelerometer_random_walk") > 0.0);
    assert_eq!(num("update_rate"), 100.0);
    assert_eq!(y["rostopic"], "/imu0");
    assert!(text.contains("sigma_d = density * sqrt(f)"), "{text}");

    for (format, keys) in [
        (
            "openvins",
            &["imu0", "T_i_b", "gyroscope_noise_density", "model"][..],
        ),
        ("vins", &["acc_n", "gyr_n", "acc_w", "gyr_w", "g_norm"][..]),
        (
            "robot-localization",
            &[
                "angular_velocity_covariance",
                "linear_acceleration_covariance",
            ][..],
        ),
    ] {
        let file = format!("{format}.yaml");
        ok(
            &[
                "calibrate",
                "allan",
                "still.csv",
                "--export",
                format,
                "-o",
                &file,
                "--export-topic",
                "/imu/data_raw",
            ],
            d,
        );
        let t = std::fs::read_to_string(d.join(&file)).unwrap();
        let y = yaml(&t);
        for k in keys {
            assert!(y.contains_key(*k), "{format}: {k}\n{t}");
        }
        if format == "robot-localization" {
            // The discrete variance of one sample: density² · rate.
            let v: f64 = y["angular_velocity_covariance"]
                .trim_start_matches('[')
                .split(',')
                .next()
                .unwrap()
                .trim()
                .parse()
                .unwrap();
            assert!((v / (g * g * 100.0) - 1.0).abs() < 1e-5, "{v}\n{t}");
        } else {
            assert!(t.contains("/imu/data_raw"), "{t}");
        }
    }
    let e = fails(
        &["calibrate", "allan", "still.csv", "--export", "kalibr"],
        d,
    );
    assert!(e.contains("-o") || e.contains("--output"), "{e}");
}
