//! `orient calibrate thermal` on a simulated static warm-up (5 → 60 °C): the fitted bias(T)
//! against the simulator's true polynomials, merged into the base file's sections; refusals of
//! a too small span and of a log without temperature.

mod calibrate_support;

use calibrate_support::{assert_png, fails, model, ok, simulate};

/// One tilted pose for 15 min at 10 Hz while the sensor warms from 5 to 60 °C (τ = 200 s).
const WARM_UP: &str = r#"
seed = 7
rate_hz = 10.0
[trajectory]
kind = "static"
slew_s = 1.0
[[trajectory.poses]]
yaw_deg = 20.0
pitch_deg = 10.0
roll_deg = 5.0
hold_s = 900.0
[temperature]
kind = "warm_up"
start_c = 5.0
end_c = 60.0
tau_s = 200.0
[imu]
preset = "typical_mems"
"#;

#[test]
fn thermal_fits_the_simulated_bias_polynomials() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    simulate(d, "warm", WARM_UP);
    // Start from the true calibration, as after `calibrate imu`: its misalignment, scale and
    // C_ag are kept, only the bias is replaced.
    std::fs::copy(d.join("warm_true.toml"), d.join("cal.toml")).unwrap();
    let out = ok(
        &[
            "calibrate",
            "thermal",
            "warm.csv",
            "-o",
            "cal.toml",
            "--plot",
            "gyro_t.png",
        ],
        d,
    );
    assert!(out.contains("order"), "{out}");
    assert_png(&d.join("gyro_t.png"));
    ok(
        &[
            "calibrate",
            "thermal",
            "warm.csv",
            "-o",
            "cal.toml",
            "--sensor",
            "accel",
        ],
        d,
    );
    let truth = model(&d.join("warm_true.toml"));
    let got = model(&d.join("cal.toml"));
    let (lo, hi) = got.gyro.intrinsic.bias().x.range();
    assert!(lo < 7.0 && hi > 55.0, "range {lo}…{hi}");
    let (mut eg, mut ea) = (0.0f64, 0.0f64);
    let mut t = lo;
    while t <= hi {
        let g = got.gyro.intrinsic.bias().eval(Some(t)) - truth.gyro.intrinsic.bias().eval(Some(t));
        let a =
            got.accel.intrinsic.bias().eval(Some(t)) - truth.accel.intrinsic.bias().eval(Some(t));
        eg = eg.max(g.amax());
        ea = ea.max(a.amax());
        t += 0.5;
    }
    println!(
        "bias(T) fitted - true over {lo:.1}…{hi:.1} °C: gyro max {:.4} °/s, accel max {:.2} mg",
        eg.to_degrees(),
        ea / orient_core::STANDARD_GRAVITY * 1000.0
    );
    assert!(
        eg.to_degrees() < 0.01,
        "gyro bias(T) error {} °/s",
        eg.to_degrees()
    );
    assert!(ea < 0.01, "accel bias(T) error {ea} m/s²");
    assert_eq!(
        got.gyro.intrinsic.misalignment(),
        truth.gyro.intrinsic.misalignment()
    );
    assert_eq!(got.gyro.g_sensitivity, truth.gyro.g_sensitivity);
    assert_eq!(
        got.accel.intrinsic.sensitivity(),
        truth.accel.intrinsic.sensitivity()
    );
}

#[test]
fn thermal_refuses_a_small_span_and_a_log_without_temperature() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cold = WARM_UP
        .replace("hold_s = 900.0", "hold_s = 60.0")
        .replace("end_c = 60.0", "end_c = 6.0");
    simulate(d, "cold", &cold);
    let e = fails(&["calibrate", "thermal", "cold.csv", "-o", "x.toml"], d);
    assert!(e.contains("wider temperature range"), "{e}");
    // Drop the temp_c column.
    let text = std::fs::read_to_string(d.join("cold.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let k = header.iter().position(|h| *h == "temp_c").unwrap();
    let stripped: String = text
        .lines()
        .map(|l| {
            let mut f: Vec<&str> = l.split(',').collect();
            f.remove(k);
            f.join(",") + "\n"
        })
        .collect();
    std::fs::write(d.join("no_temp.csv"), stripped).unwrap();
    let e = fails(&["calibrate", "thermal", "no_temp.csv", "-o", "x.toml"], d);
    assert!(e.contains("temp_c"), "{e}");
    assert!(!d.join("x.toml").exists());
    // The accelerometer's bias(T) without its scale and misalignment would absorb the tilt.
    simulate(d, "warm", WARM_UP);
    let e = fails(
        &[
            "calibrate",
            "thermal",
            "warm.csv",
            "-o",
            "x.toml",
            "--sensor",
            "accel",
        ],
        d,
    );
    assert!(e.contains("Run `orient calibrate imu` first"), "{e}");
    assert!(!d.join("x.toml").exists());
}

/// `--order N` forces the polynomial order (a cubic truth fitted as a line and as a quintic);
/// a span too small for a fit is still refused, and so is an order above 5.
#[test]
fn thermal_order_can_be_forced() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    simulate(d, "warm", WARM_UP);
    for order in ["1", "5"] {
        let out = ok(
            &[
                "calibrate",
                "thermal",
                "warm.csv",
                "-o",
                &format!("o{order}.toml"),
                "--order",
                order,
            ],
            d,
        );
        let forced = format!("order {order} (forced by --order)");
        assert_eq!(out.matches(&forced).count(), 3, "{out}");
        let m = model(&d.join(format!("o{order}.toml")));
        for p in m.gyro.intrinsic.bias().axes() {
            assert_eq!(p.order().to_string(), order);
        }
    }
    let cold = WARM_UP
        .replace("hold_s = 900.0", "hold_s = 60.0")
        .replace("end_c = 60.0", "end_c = 6.0");
    simulate(d, "cold", &cold);
    let e = fails(
        &[
            "calibrate",
            "thermal",
            "cold.csv",
            "-o",
            "x.toml",
            "--order",
            "2",
        ],
        d,
    );
    assert!(e.contains("wider temperature range"), "{e}");
    let e = fails(
        &[
            "calibrate",
            "thermal",
            "warm.csv",
            "-o",
            "x.toml",
            "--order",
            "6",
        ],
        d,
    );
    assert!(e.contains("--order must be auto or an order 0-5"), "{e}");
    assert!(!d.join("x.toml").exists());
}
