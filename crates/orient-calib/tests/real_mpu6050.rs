//! MPU-6050 multi-pose session (../shared/data/mpu6050_multipose, MIT, Copyright (c) 2025
//! tomisuarez2): 10 static poses — scales must match the authors' published fit, and the pose
//! set must be reported as unable to identify (some of) the misalignments.

mod common;

use nalgebra::Vector3;
use orient_calib::accel_multipos::{AccelCalibConfig, calibrate_accel_from_log};
use orient_calib::gyro::{GyroCalibConfig, calibrate_gyro_rotations, gyro_bias_at_rest};
use orient_calib::static_detect::StaticDetectConfig;

fn column(path: &std::path::Path) -> Vec<f64> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.trim().parse().unwrap())
        .collect()
}

#[test]
fn mpu6050_ten_poses() {
    let Some(dir) = common::shared_data("mpu6050_multipose") else {
        return;
    };
    let common::Recording { t, acc, gyr, rate } = common::mpu6050_session(&dir);
    let detect = StaticDetectConfig {
        init_s: 30.0,
        window_s: 1.0,
        min_interval_s: 1.0,
        ..Default::default()
    };
    let multiples: Vec<f64> = (1..=10).map(f64::from).collect();
    let res = calibrate_accel_from_log(
        &acc,
        rate,
        &detect,
        &multiples,
        &AccelCalibConfig::default(),
    )
    .unwrap();
    let c = &res.calibration;
    let k = c.correction.diagonal();
    let published_acc = column(&dir.join("upstream_results/params_acc.csv"));
    println!(
        "accel: {} intervals {:?} (×{}), RMS {:.4} m/s², K {:.4e} {:.4e} {:.4e} (published {:.4e} {:.4e} {:.4e}), cond {:.1}",
        res.intervals.len(),
        res.intervals
            .iter()
            .map(|i| (i.start, i.end))
            .collect::<Vec<_>>(),
        res.threshold_multiple,
        c.report.rms_residual,
        k.x,
        k.y,
        k.z,
        published_acc[3],
        published_acc[4],
        published_acc[5],
        c.report.condition_number
    );
    for p in &c.report.parameters {
        println!(
            "  {:28} value {:+.4e} dilution {:8.2} identifiable {}",
            p.name, p.value, p.dilution, p.identifiable
        );
    }
    println!("  warnings: {:?}", c.report.warnings);
    for i in 0..3 {
        assert!(
            (k[i] / published_acc[3 + i] - 1.0).abs() <= 0.01,
            "accel scale {i}"
        );
    }
    let unident = c.report.unidentifiable();
    assert!(
        unident.iter().any(|n| n.starts_with("misalignment")),
        "the 10-pose set must be reported as unable to identify misalignments"
    );
    assert!(c.report.warnings.iter().any(|w| w.contains("misalignment")));

    let n_init = res.intervals[0].len().min((30.0 * rate) as usize);
    let bias =
        gyro_bias_at_rest(&gyr[res.intervals[0].start..res.intervals[0].start + n_init]).unwrap();
    let dirs: Vec<Vector3<f64>> = res
        .intervals
        .iter()
        .map(|iv| c.correction * (iv.mean(&acc) - c.bias))
        .collect();
    let g = calibrate_gyro_rotations(
        &gyr,
        &t,
        &dirs,
        &res.intervals,
        &bias,
        &GyroCalibConfig::default(),
    )
    .unwrap();
    let kg = g.correction.diagonal();
    let published_gyr = column(&dir.join("upstream_results/params_gyro.csv"));
    println!(
        "gyro: K {:.4e} {:.4e} {:.4e} (published {:.4e} {:.4e} {:.4e}), direction RMS {:.3}°, cond {:.1}, warnings {:?}",
        kg.x,
        kg.y,
        kg.z,
        published_gyr[6],
        published_gyr[7],
        published_gyr[8],
        g.report.rms_residual,
        g.report.condition_number,
        g.report.warnings
    );
    for i in 0..3 {
        assert!(
            (kg[i] / published_gyr[6 + i] - 1.0).abs() <= 0.01,
            "gyro scale {i}"
        );
    }
}

/// The whole session on the 10-pose MPU-6050 recording: the joint refinement must not claim
/// misalignments the poses cannot determine (Tedaldi's stage holds them at zero; the joint fit
/// keeps them there), and keeps the published scales.
#[test]
fn mpu6050_session_with_joint_refinement() {
    use orient_calib::session::{SessionConfig, calibrate_session};
    let Some(dir) = common::shared_data("mpu6050_multipose") else {
        return;
    };
    let common::Recording { t, acc, gyr, rate } = common::mpu6050_session(&dir);
    let cfg = SessionConfig {
        detect: StaticDetectConfig {
            init_s: 30.0,
            window_s: 1.0,
            min_interval_s: 1.0,
            ..Default::default()
        },
        ..Default::default()
    };
    let res = calibrate_session(&acc, &gyr, &t, rate, &cfg).unwrap();
    println!("notes {:?}, joint error {:?}", res.notes, res.joint_error);
    let j = res.joint.as_ref().expect("joint refinement");
    let k = j.accel.correction.diagonal();
    let published_acc = column(&dir.join("upstream_results/params_acc.csv"));
    println!(
        "joint: χ²/dof {:.2}, K {:.4e} {:.4e} {:.4e}, misalignment {:?}, 1σ {:?}, unidentifiable {:?}",
        j.chi2_per_dof,
        k.x,
        k.y,
        k.z,
        j.accel.misalignment_rad,
        j.std_dev.accel_misalignment_rad,
        j.accel.report.unidentifiable()
    );
    for i in 0..3 {
        assert!(
            (k[i] / published_acc[3 + i] - 1.0).abs() <= 0.01,
            "accel scale {i}"
        );
    }
    let held = j.accel.report.unidentifiable();
    assert!(
        held.iter().any(|n| n.starts_with("misalignment")),
        "{held:?}"
    );
    for (i, q) in j.accel.report.parameters.iter().take(3).enumerate() {
        if !q.identifiable {
            assert_eq!(j.accel.misalignment_rad[i], 0.0);
            assert_eq!(j.std_dev.accel_misalignment_rad[i], 0.0);
        }
    }
}
