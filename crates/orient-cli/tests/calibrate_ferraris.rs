//! `orient calibrate ferraris` (6 positions + 3 turns) on a simulated session against the
//! simulator's true calibration, its refusal of a bad sections file, and the imucal example
//! session when ../shared/data is present (the published method's output, imucal 2.6.0).

mod calibrate_support;

use calibrate_support::{fails, max_diff, model, ok, shared_data, simulate};
use orient_core::Matrix3;

/// The simulator's Ferraris sequence: holds of 3 s, slews of 2 s, turns of 8 s, at 25 °C.
const FERRARIS: &str = r#"
seed = 4
rate_hz = 100.0
[trajectory]
kind = "ferraris"
hold_s = 3.0
slew_s = 2.0
turn_s = 8.0
[imu]
preset = "typical_mems"
"#;

/// The sections of that sequence, seconds: six holds 5 s apart (+x, −x, +y, −y, +z, −z along
/// the earth's z axis), then per axis a slew, a hold, the turn and a hold (16 s per axis).
const SECTIONS: &str = r#"{
  "x_p": {"start_s": 0.5, "end_s": 2.5}, "x_a": {"start_s": 5.5, "end_s": 7.5},
  "y_p": {"start_s": 10.5, "end_s": 12.5}, "y_a": {"start_s": 15.5, "end_s": 17.5},
  "z_p": {"start_s": 20.5, "end_s": 22.5}, "z_a": {"start_s": 25.5, "end_s": 27.5},
  "x_rot": {"start_s": 32.0, "end_s": 42.0}, "y_rot": {"start_s": 48.0, "end_s": 58.0},
  "z_rot": {"start_s": 64.0, "end_s": 74.0}
}"#;

#[test]
fn ferraris_recovers_the_simulated_calibration() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    simulate(d, "fe", FERRARIS);
    std::fs::write(d.join("sections.json"), SECTIONS).unwrap();
    let out = ok(
        &[
            "calibrate",
            "ferraris",
            "fe.csv",
            "--sections",
            "sections.json",
            "-o",
            "cal.toml",
        ],
        d,
    );
    // NED: +x down reads −g, so the sim's "p" holds are read with the −g convention.
    assert!(out.contains("-g"), "{out}");
    let truth = model(&d.join("fe_true.toml"));
    let got = model(&d.join("cal.toml"));
    let t = Some(25.0);
    let gain_err = |a: Matrix3<f64>, b: Matrix3<f64>| (a - b).amax();
    let ea = gain_err(got.accel.intrinsic.gain(t), truth.accel.intrinsic.gain(t));
    let eg = gain_err(got.gyro.intrinsic.gain(t), truth.gyro.intrinsic.gain(t));
    let ba = max_diff(
        &got.accel.intrinsic.bias().eval(t),
        &truth.accel.intrinsic.bias().eval(t),
    );
    let bg = max_diff(
        &got.gyro.intrinsic.bias().eval(t),
        &truth.gyro.intrinsic.bias().eval(t),
    );
    let ek = (got.gyro.g_sensitivity - truth.gyro.g_sensitivity).amax();
    println!(
        "Ferraris vs truth: accel gain {ea:.2e}, bias {ba:.2e} m/s²; gyro gain {eg:.2e}, \
         bias {bg:.2e} rad/s, C_ag {ek:.2e} rad/s per m/s² (true diagonal {:.2e})",
        truth.gyro.g_sensitivity[(0, 0)]
    );
    assert!(ea < 1e-3, "accelerometer M S");
    assert!(ba < 5e-3, "accelerometer bias");
    assert!(eg < 3e-3, "gyro M S");
    assert!(bg < 5e-4, "gyro bias");
    assert!(ek < 3e-5, "gyro g-sensitivity");
}

/// Runs `calibrate ferraris fe.csv` with a sections file that must be refused; its error.
fn ferraris_fails(d: &std::path::Path, sections: &str) -> String {
    fails(
        &[
            "calibrate",
            "ferraris",
            "fe.csv",
            "--sections",
            sections,
            "-o",
            "x.toml",
        ],
        d,
    )
}

#[test]
fn ferraris_refuses_a_bad_sections_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    simulate(d, "fe", &FERRARIS.replace("turn_s = 8.0", "turn_s = 4.0"));
    // A section missing.
    let v: serde_json::Value = serde_json::from_str(SECTIONS).unwrap();
    let mut m = v.as_object().unwrap().clone();
    m.remove("z_rot");
    std::fs::write(d.join("missing.json"), serde_json::to_string(&m).unwrap()).unwrap();
    let e = ferraris_fails(d, "missing.json");
    assert!(e.contains("z_rot"), "{e}");
    // Holds swapped between axes: y_p/y_a hold the x axis.
    let swapped = SECTIONS
        .replace(
            "\"y_p\": {\"start_s\": 10.5, \"end_s\": 12.5}",
            "\"y_p\": {\"start_s\": 0.5, \"end_s\": 2.5}",
        )
        .replace(
            "\"y_a\": {\"start_s\": 15.5, \"end_s\": 17.5}",
            "\"y_a\": {\"start_s\": 5.5, \"end_s\": 7.5}",
        );
    std::fs::write(d.join("swapped.json"), swapped).unwrap();
    let e = ferraris_fails(d, "swapped.json");
    assert!(e.contains("y_p") && e.contains("up and down"), "{e}");
    // Beyond the end of the log.
    std::fs::write(
        d.join("long.json"),
        SECTIONS
            .replace("\"end_s\": 74.0", "\"end_s\": 500.0")
            .replace("\"start_s\": 64.0", "\"start_s\": 400.0"),
    )
    .unwrap();
    let e = ferraris_fails(d, "long.json");
    assert!(e.contains("z_rot"), "{e}");
    // A turn section cut to a fraction of the turn: the integral is far from 360°.
    std::fs::write(
        d.join("short.json"),
        SECTIONS.replace("\"end_s\": 42.0", "\"end_s\": 33.0"),
    )
    .unwrap();
    let e = ferraris_fails(d, "short.json");
    assert!(e.contains("x_rot section is not one whole turn"), "{e}");
    assert!(!d.join("x.toml").exists());
}

/// imucal's example session (gyro in deg/s without a unit suffix, no time column, 102.4 Hz):
/// the written model must reproduce imucal 2.6.0's matrices.
#[test]
fn ferraris_on_the_imucal_example_session() {
    let Some(data) = shared_data("imucal_ferraris") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let input = data.join("example_ferraris_session.csv");
    let sections = data.join("example_ferraris_session_list.json");
    let out = ok(
        &[
            "calibrate",
            "ferraris",
            input.to_str().unwrap(),
            "--sections",
            sections.to_str().unwrap(),
            "--units",
            "gyr=deg_s",
            "--rate",
            "102.4",
            "--gravity",
            "9.81",
            "-o",
            "imucal.toml",
        ],
        d,
    );
    assert!(
        out.contains("-360.0°"),
        "imucal's turns are clockwise: {out}"
    );
    let reference: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(data.join("reference_imucal_2.6.0.json")).unwrap(),
    )
    .unwrap();
    let mat = |k: &str| Matrix3::from_fn(|r, c| reference[k][r][c].as_f64().unwrap());
    let vec = |k: &str| orient_core::Vector3::from_fn(|r, _| reference[k][r].as_f64().unwrap());
    let m = model(&d.join("imucal.toml"));
    let rel = |a: Matrix3<f64>, b: Matrix3<f64>| (a - b).amax() / b.amax();
    let deg = std::f64::consts::PI / 180.0;
    let checks = [
        (
            "K_a R_a",
            rel(m.accel.intrinsic.gain(None), mat("K_a") * mat("R_a")),
        ),
        (
            "K_g R_g",
            rel(m.gyro.intrinsic.gain(None), mat("K_g") * mat("R_g")),
        ),
        ("K_ga", rel(m.gyro.g_sensitivity / deg, mat("K_ga"))),
        (
            "b_a",
            (m.accel.intrinsic.bias().eval(None) - vec("b_a")).amax() / vec("b_a").amax(),
        ),
        (
            "b_g",
            (m.gyro.intrinsic.bias().eval(None) / deg - vec("b_g")).amax() / vec("b_g").amax(),
        ),
    ];
    for (name, r) in checks {
        println!("imucal {name}: relative difference {r:.2e}");
        assert!(r < 1e-6, "{name}: {r}");
    }
}
