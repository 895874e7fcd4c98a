//! Tedaldi accelerometer + gyro calibration on the imu_tk Xsens example session
//! (../shared/data/imutk_xsens, BSD, Copyright (c) 2014 Alberto Pretto).

mod common;

use nalgebra::Vector3;
use orient_calib::accel_multipos::{AccelCalibConfig, calibrate_accel_from_log};
use orient_calib::gyro::{GyroCalibConfig, calibrate_gyro_rotations, gyro_bias_at_rest};
use orient_calib::static_detect::StaticDetectConfig;

#[test]
fn xsens_accel_and_gyro_match_the_reference() {
    let Some(dir) = common::shared_data("imutk_xsens") else {
        return;
    };
    let common::Recording { t, acc, gyr, rate } = common::xsens_session(&dir);
    let detect = StaticDetectConfig {
        init_s: 40.0,
        window_s: 1.0,
        min_interval_s: 1.0,
        ..Default::default()
    };
    let multiples: Vec<f64> = (1..=10).map(f64::from).collect();
    let cfg = AccelCalibConfig {
        gravity_m_s2: 9.81744,
        ..Default::default()
    };
    let res = calibrate_accel_from_log(&acc, rate, &detect, &multiples, &cfg).unwrap();
    let c = &res.calibration;
    for t in &res.trials {
        println!("  threshold {t:?}");
    }
    let s = c.model.intrinsic.sensitivity().eval(None);
    println!(
        "accel: {} intervals (threshold ×{}), gravity-norm RMS {:.5} m/s², max {:.5}, sensitivity {:.2} {:.2} {:.2} counts/(m/s²), bias {:.1} {:.1} {:.1}, misalignment {:?} rad, cond {:.1}, warnings {:?}",
        res.intervals.len(),
        res.threshold_multiple,
        c.report.rms_residual,
        c.report.max_residual,
        s.x,
        s.y,
        s.z,
        c.bias.x,
        c.bias.y,
        c.bias.z,
        c.misalignment_rad,
        c.report.condition_number,
        c.report.warnings
    );
    assert!(c.report.rms_residual <= 0.0011, "{}", c.report.rms_residual);
    for (got, want) in s.iter().zip([414.4, 412.0, 414.6]) {
        assert!((got / want - 1.0).abs() <= 0.005, "{got} vs {want}");
    }

    // Gyro: bias from the initial rest, then the rotations between the static intervals.
    let n_init = (detect.init_s * rate) as usize;
    let bias = gyro_bias_at_rest(&gyr[..n_init]).unwrap();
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
    let sg = g.model.intrinsic.sensitivity().eval(None);
    println!(
        "gyro: sensitivity {:.1} {:.1} {:.1} counts/(rad/s), gravity-direction RMS {:.3}° over {} rotations (max {:.3}°), cond {:.1}, misalignment M = {:.5}",
        sg.x,
        sg.y,
        sg.z,
        g.report.rms_residual,
        g.report.per_pose.len(),
        g.report.max_residual,
        g.report.condition_number,
        g.model.intrinsic.misalignment()
    );
    for v in sg.iter() {
        assert!((v / 4770.0 - 1.0).abs() <= 0.01, "{v}");
    }
    assert!(g.report.rms_residual <= 0.65, "{}", g.report.rms_residual);
}

/// The whole session (`session::calibrate_session`: detection, both Tedaldi stages, the
/// gyro's edge refinement and the joint refinement) on the Xsens session: the same reference
/// scales, and what the joint fit says about the session.
#[test]
fn xsens_session_with_joint_refinement() {
    use orient_calib::session::{SessionConfig, calibrate_session};
    let Some(dir) = common::shared_data("imutk_xsens") else {
        return;
    };
    let common::Recording { t, acc, gyr, rate } = common::xsens_session(&dir);
    let mut cfg = SessionConfig {
        detect: StaticDetectConfig {
            init_s: 40.0,
            window_s: 1.0,
            min_interval_s: 1.0,
            ..Default::default()
        },
        ..Default::default()
    };
    cfg.accel.gravity_m_s2 = 9.81744;
    if let Some(j) = cfg.joint.as_mut() {
        j.gravity_m_s2 = 9.81744;
    }
    let res = calibrate_session(&acc, &gyr, &t, rate, &cfg).unwrap();
    println!("notes: {:?}; joint error: {:?}", res.notes, res.joint_error);
    let j = res.joint.as_ref().expect("joint refinement");
    let sa = j.accel.model.intrinsic.sensitivity().eval(None);
    let sg = j.gyro.model.intrinsic.sensitivity().eval(None);
    println!(
        "joint: χ²/dof {:.2}, {} iterations, accel {:.2} {:.2} {:.2} counts/(m/s²), 3-D gravity residual RMS {:.5} m/s², gyro {:.1} {:.1} {:.1} counts/(rad/s), rotation residual RMS {:.3}°, C_ag {:.3e}",
        j.chi2_per_dof,
        j.accel.report.iterations,
        sa.x,
        sa.y,
        sa.z,
        j.accel.report.rms_residual,
        sg.x,
        sg.y,
        sg.z,
        j.gyro.report.rms_residual,
        j.gyro.model.g_sensitivity
    );
    for (got, want) in sa.iter().zip([414.4, 412.0, 414.6]) {
        assert!((got / want - 1.0).abs() <= 0.005, "{got} vs {want}");
    }
    for v in sg.iter() {
        assert!((v / 4770.0 - 1.0).abs() <= 0.01, "{v}");
    }
    assert!(j.gyro.report.rms_residual <= 0.65);
}
