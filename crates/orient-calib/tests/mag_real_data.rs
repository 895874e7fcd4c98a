//! Magnetometer calibration on the real recordings in `../shared/data` (skipped when absent).

use nalgebra::{Matrix3, Vector3};
use orient_calib::mag::{
    AlignOptions, FitKind, MagCalErrorKind, MagFitOptions, ResidualStats, Um7ExportOptions,
    align_to_accel, fit, um7_listing, um7_registers,
};
use orient_core::models::IntrinsicModel;
use std::path::PathBuf;

fn data_dir() -> Option<PathBuf> {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data");
    if d.is_dir() {
        Some(d)
    } else {
        eprintln!("skipping: {} not found", d.display());
        None
    }
}

/// QMC5883L CSV: two metadata lines, a header `mx,my,mz`, then raw counts.
fn read_qmc(path: &std::path::Path) -> Vec<Vector3<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .skip(3)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.trim().parse().unwrap()).collect();
            Vector3::new(v[0], v[1], v[2])
        })
        .collect()
}

fn upstream_correction(dir: &std::path::Path) -> (Matrix3<f64>, Vector3<f64>) {
    let text =
        std::fs::read_to_string(dir.join("qmc5883l_mag/upstream_results/parameters_mag.csv"))
            .unwrap();
    let v: Vec<f64> = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.trim().parse().unwrap())
        .collect();
    assert_eq!(v.len(), 12);
    (
        Matrix3::from_row_slice(&v[..9]),
        Vector3::new(v[9], v[10], v[11]),
    )
}

#[test]
fn qmc5883l_recordings() {
    let Some(dir) = data_dir() else { return };
    let (a_up, b_up) = upstream_correction(&dir);
    // (file, limit for our std/mean, published raw std/mean)
    let cases = [
        ("filtered_raw_data.csv", 0.0285, 0.0952),
        ("noisy_raw_data.csv", 0.062, 0.0905),
    ];
    for (file, limit, raw_ref) in cases {
        let samples = read_qmc(&dir.join("qmc5883l_mag").join(file));
        let t0 = std::time::Instant::now();
        let cal = fit(&samples, &MagFitOptions::default()).unwrap();
        let dt = t0.elapsed();
        let upstream = ResidualStats::from_fields(
            samples
                .iter()
                .map(|m| a_up * m + b_up)
                .collect::<Vec<_>>()
                .iter(),
            1.0,
        );
        println!(
            "{file}: {} samples, kind {:?}, std/mean all {:.3} % (inliers {:.3} %), RMS rel {:.3} %, \
             raw {:.3} %, authors' correction {:.3} %, outliers {} ({:.1} %), refined {}, \
             coverage {:.1} %, F {:.1} counts, hard iron [{:.1}, {:.1}, {:.1}], {:?}, {} LM iterations",
            samples.len(),
            cal.kind,
            100.0 * cal.residual_all.std_over_mean,
            100.0 * cal.residual.std_over_mean,
            100.0 * cal.residual_all.rms_relative,
            100.0 * cal.uncalibrated.std_over_mean,
            100.0 * upstream.std_over_mean,
            cal.outliers.len(),
            100.0 * cal.outliers.len() as f64 / samples.len() as f64,
            cal.refined,
            100.0 * cal.coverage.fraction,
            cal.field_strength,
            cal.hard_iron.x,
            cal.hard_iron.y,
            cal.hard_iron.z,
            dt,
            cal.iterations
        );
        println!("  D_s = {}", cal.soft_iron);
        for n in &cal.notes {
            println!("  note: {n}");
        }
        assert!((cal.uncalibrated.std_over_mean - raw_ref).abs() < 0.001);
        assert!(
            cal.residual_all.std_over_mean <= limit,
            "{file}: {} > {limit}",
            cal.residual_all.std_over_mean
        );
        // no outlier rejection at all: the plain fit on every sample
        let plain = fit(
            &samples,
            &MagFitOptions {
                outliers: None,
                ..MagFitOptions::default()
            },
        )
        .unwrap();
        let lg = fit(
            &samples,
            &MagFitOptions {
                outliers: None,
                refine: false,
                kind: FitKind::FullSymmetric,
                ..MagFitOptions::default()
            },
        )
        .unwrap();
        println!(
            "  without rejection: {:.3} %; plain Li & Griffiths: {:.3} %",
            100.0 * plain.residual_all.std_over_mean,
            100.0 * lg.residual_all.std_over_mean
        );
        assert!(plain.residual_all.std_over_mean <= limit);
    }
    if file_exists(&dir) {
        let samples = read_qmc(&dir.join("qmc5883l_mag/noisy_raw_data.csv"));
        let cal = fit(&samples, &MagFitOptions::default()).unwrap();
        let model = cal.model(IntrinsicModel::identity()).unwrap();
        let regs = um7_registers(
            &model,
            None,
            &Um7ExportOptions::unit_norm_mag(cal.field_strength),
        )
        .unwrap();
        println!("{}", um7_listing(&regs));
    }
}

fn file_exists(dir: &std::path::Path) -> bool {
    dir.join("qmc5883l_mag/noisy_raw_data.csv").is_file()
}

/// BROAD CSV columns: t_s, gyr×3, acc×3, mag×3, ref quaternion×4, movement.
fn read_broad(path: &std::path::Path) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>, Vec<usize>) {
    let mut rdr = csv::Reader::from_path(path).unwrap();
    let (mut acc, mut mag, mut rest) = (vec![], vec![], vec![]);
    for rec in rdr.records() {
        let rec = rec.unwrap();
        let f = |i: usize| rec[i].parse::<f64>().unwrap_or(f64::NAN);
        let a = Vector3::new(f(4), f(5), f(6));
        let m = Vector3::new(f(7), f(8), f(9));
        let w = Vector3::new(f(1), f(2), f(3));
        if a.iter().chain(m.iter()).all(|v| v.is_finite()) {
            if w.norm() < 0.05 {
                rest.push(acc.len());
            }
            acc.push(a);
            mag.push(m);
        }
    }
    (acc, mag, rest)
}

#[test]
fn broad_magnetometer_is_already_calibrated() {
    let Some(dir) = data_dir() else { return };
    for trial in [
        "01_undisturbed_slow_rotation_A.csv",
        "06_undisturbed_fast_rotation_A.csv",
    ] {
        let path = dir.join("broad").join(trial);
        if !path.is_file() {
            eprintln!("skipping: {} not found", path.display());
            continue;
        }
        let (acc, mag, rest) = read_broad(&path);
        let cal = fit(&mag, &MagFitOptions::default()).unwrap();
        let f = cal.field_strength;
        let d_rel = cal.soft_iron - Matrix3::identity() * (cal.soft_iron.trace() / 3.0);
        let eig = cal.soft_iron.symmetric_eigenvalues();
        println!(
            "{trial}: {} samples, kind {:?}, F {f:.2} µT, hard iron [{:.3}, {:.3}, {:.3}] µT \
             ({:.2} % of F), D_s eigenvalues [{:.4}, {:.4}, {:.4}], off-diagonal max {:.4}, \
             residual std/mean {:.3} % (raw {:.3} %), coverage {:.1} %, outliers {}",
            mag.len(),
            cal.kind,
            cal.hard_iron.x,
            cal.hard_iron.y,
            cal.hard_iron.z,
            100.0 * cal.hard_iron.norm() / f,
            eig[0],
            eig[1],
            eig[2],
            d_rel.abs().max(),
            100.0 * cal.residual_all.std_over_mean,
            100.0 * cal.uncalibrated.std_over_mean,
            100.0 * cal.coverage.fraction,
            cal.outliers.len()
        );
        for n in &cal.notes {
            println!("  note: {n}");
        }
        assert!(cal.hard_iron.norm() < 0.05 * f, "hard iron not small");
        assert!(
            eig.iter().all(|e| (e - 1.0).abs() < 0.06),
            "D_s not near identity: {eig}"
        );
        // The trial's samples at rest (gyro below 0.05 rad/s) are all in the same resting pose,
        // so the magnetometer-accelerometer rotation is not observable from them: refused.
        let model = cal.model(IntrinsicModel::identity()).unwrap();
        let (a_rest, m_rest): (Vec<_>, Vec<_>) = rest.iter().map(|&i| (acc[i], mag[i])).unzip();
        let err = align_to_accel(&a_rest, &m_rest, &model, &AlignOptions::default()).unwrap_err();
        println!("  alignment from {} samples at rest: {err}", rest.len());
        assert_eq!(err.kind(), MagCalErrorKind::InsufficientCoverage);
    }
}

/// BROAD trial 10 (slow translation, the sensor hardly turns) cannot determine an ellipsoid:
/// the fit is refused instead of returning a centre on the readings themselves (before the
/// check it "calibrated" a 4.1 % spread into a 38 % one). Trial 08 (fast rotation): the
/// magnetometer-accelerometer alignment converges (it converges only linearly there, and
/// used to stop at 50 iterations).
#[test]
fn broad_barely_turned_trial_is_refused_and_fast_alignment_converges() {
    let Some(dir) = data_dir() else { return };
    let p10 = dir
        .join("broad")
        .join("10_undisturbed_slow_translation_A.csv");
    let p08 = dir
        .join("broad")
        .join("08_undisturbed_fast_rotation_with_breaks_A.csv");
    if !(p10.is_file() && p08.is_file()) {
        eprintln!("skipping: BROAD trials 08/10 not found");
        return;
    }
    let (_, mag10, _) = read_broad(&p10);
    let err = fit(&mag10, &MagFitOptions::default()).unwrap_err();
    println!("trial 10: {err}");
    assert_eq!(err.kind(), MagCalErrorKind::InsufficientCoverage);
    let (acc08, mag08, _) = read_broad(&p08);
    let cal = fit(&mag08, &MagFitOptions::default()).unwrap();
    let model = cal.model(IntrinsicModel::identity()).unwrap();
    let al = align_to_accel(&acc08, &mag08, &model, &AlignOptions::default()).unwrap();
    println!(
        "trial 08: alignment {:.3}°, dip {:.2}°, residual {:.3e} -> {:.3e}",
        al.rotation.angle().to_degrees(),
        al.dip_rad.to_degrees(),
        al.residual_before,
        al.residual_after
    );
    assert!(al.residual_after <= al.residual_before);
}
