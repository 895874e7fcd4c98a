//! `orient calibrate mag` on the QMC5883L hand-rotation log (../shared/data/qmc5883l_mag, MIT,
//! Copyright (c) 2025 Tomás Suárez) when present: the written file, applied to the raw counts,
//! must reach the residual of the independent reference fits (std of |b_c| / mean 6.16 % with a
//! nonlinear symmetric fit, 6.19 % with the authors' correction; 9.05 % uncalibrated).

mod calibrate_support;

use calibrate_support::{model, ok, run, shared_data};
use orient_core::Vector3;

#[test]
fn mag_on_the_qmc5883l_log() {
    let Some(data) = shared_data("qmc5883l_mag") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let input = data.join("noisy_raw_data.csv");
    let out = ok(
        &[
            "calibrate",
            "mag",
            input.to_str().unwrap(),
            "--columns",
            "mag_x=mx,mag_y=my,mag_z=mz",
            "--units",
            "mag=counts",
            "-o",
            "mag.toml",
        ],
        d,
    );
    assert!(out.contains("coverage"), "{out}");
    // Two preamble lines and the header, then raw counts.
    let raw: Vec<Vector3<f64>> = std::fs::read_to_string(&input)
        .unwrap()
        .lines()
        .skip(3)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|f| f.trim().parse().unwrap()).collect();
            Vector3::new(v[0], v[1], v[2])
        })
        .collect();
    let m = model(&d.join("mag.toml"));
    let norms: Vec<f64> = raw.iter().map(|b| m.mag.correct(b, None).norm()).collect();
    let mean = norms.iter().sum::<f64>() / norms.len() as f64;
    let std = (norms.iter().map(|n| (n - mean).powi(2)).sum::<f64>() / norms.len() as f64).sqrt();
    let h = m.mag.hard_iron();
    println!(
        "qmc5883l: {} samples, |b_c| mean {mean:.4}, std/mean {:.3} %, hard iron {h:?}",
        raw.len(),
        100.0 * std / mean
    );
    assert!((mean - 1.0).abs() < 0.01, "normalised field, mean {mean}");
    assert!(std / mean < 0.063, "std/mean {}", std / mean);
    assert!(
        (h - Vector3::new(6160.0, 250.0, 3447.0)).amax() < 30.0,
        "{h:?}"
    );
}

/// `--align` uses only still samples: a multi-position session aligns (the simulated
/// magnetometer is misaligned by about 1°, dip 60°), a log in continuous motion is refused
/// (its accelerometer is not gravity: it once "found" a 23° rotation and a 74° dip).
#[test]
fn align_uses_still_samples_and_refuses_motion() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sim = |scenario: &str, out: &str| {
        let r = run(&["simulate", "--scenario", scenario, "-o", out], d);
        assert!(r.ok, "{}", r.stderr);
    };
    sim("multipose", "poses.csv");
    let r = run(
        &["calibrate", "mag", "poses.csv", "--align", "-o", "a.toml"],
        d,
    );
    assert!(r.ok, "{}{}", r.stdout, r.stderr);
    let line = r
        .stdout
        .lines()
        .find(|l| l.starts_with("alignment to the accelerometer: rotation "))
        .expect("an alignment line");
    let deg: f64 = line["alignment to the accelerometer: rotation ".len()..]
        .split('°')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let dip: f64 = line[line.find("dip ").unwrap() + 4..]
        .split('°')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(deg < 3.0 && (dip - 60.0).abs() < 0.5, "{line}");
    sim("random", "moving.csv");
    let r = run(
        &["calibrate", "mag", "moving.csv", "--align", "-o", "b.toml"],
        d,
    );
    assert!(!r.ok);
    assert!(
        r.stderr.contains("--align needs the sensor held still"),
        "{}",
        r.stderr
    );
    assert!(!d.join("b.toml").exists());
}
