//! Madgwick filter: convergence, tracking and sign in NED and ENU, f32 and f64, bad input.

#[macro_use]
mod ref_signals;

use orient_core::Real;
use orient_core::filter::OrientationFilter;
use orient_core::frame::EarthFrame;
use orient_core::nalgebra::Vector3;
use orient_filters::madgwick::{Madgwick, MadgwickSettings};
use ref_signals::*;

fn make<T: Real>(frame: EarthFrame) -> Madgwick<T> {
    Madgwick::new(MadgwickSettings::default().with_frame(frame))
}

// β ≈ 0.076 rad/s ≈ 4.3 °/s: a 70° error needs about 20 s.
reference_filter_tests!(
    make: make,
    set: Madgwick::set_attitude,
    converge_s: 30.0,
    converge_deg: 0.5,
    track_deg: 0.5,
    gaps: f64,
);

#[test]
fn imu_form_converges_in_tilt() {
    // Without magnetometer only the tilt is observable: the inclination must converge.
    for frame in [EarthFrame::Ned, EarthFrame::Enu] {
        let truth = static_truth(frame);
        let mut f = make::<f64>(frame);
        f.set_attitude(wrong_start(frame, &truth));
        let sig = constant_rate::<f64>(frame, &truth, &Vector3::zeros(), RATE_HZ, 30.0, false);
        let mut e = f.update(&sig[0].0);
        for (s, _) in &sig[1..] {
            e = f.update(s);
        }
        let up_est = e.q.inverse() * frame.up::<f64>();
        let up_true = truth.inverse() * frame.up::<f64>();
        assert!(up_est.angle(&up_true).to_degrees() < 0.5);
    }
}

#[test]
fn paper_reference_is_not_halved() {
    // The magnetic reference b = [√(hx²+hy²), 0, hz] has the measured field's norm, so at the
    // true attitude the magnetometer objective is zero and the filter stays put exactly.
    let frame = EarthFrame::Enu;
    let truth = static_truth(frame);
    let mut f = make::<f64>(frame);
    f.set_attitude(truth);
    let sig = constant_rate::<f64>(frame, &truth, &Vector3::zeros(), RATE_HZ, 5.0, true);
    let (_, worst) = run(&mut f, &sig, 0.0);
    assert!(worst < 1e-6, "drifted {worst}° from the true attitude");
}

#[test]
fn bias_drift_compensation_learns_bias() {
    let frame = EarthFrame::Ned;
    let truth = static_truth(frame);
    let bias = Vector3::new(0.01, -0.02, 0.015);
    let settings = MadgwickSettings::<f64> {
        zeta: 0.01,
        ..MadgwickSettings::default()
    };
    let mut f = Madgwick::new(settings);
    let mut e = None;
    for k in 0..(120.0 * RATE_HZ) as usize {
        let t = k as f64 / RATE_HZ;
        e = Some(f.update(&sample::<f64>(
            frame,
            t,
            &truth,
            &Vector3::zeros(),
            &bias,
            true,
        )));
    }
    let e = e.unwrap();
    let b = e.gyro_bias.expect("bias reported when ζ > 0");
    assert!((b - bias).norm() < 0.003, "bias {b:?}");
}

#[test]
fn broad_preset() {
    let s = MadgwickSettings::<f32>::broad_tuned(EarthFrame::Enu);
    assert_eq!(s.beta, 0.08);
    assert_eq!(s.frame, EarthFrame::Enu);
}

#[test]
fn reset_reinitialises() {
    check_reset(make::<f64>);
    check_reset(make::<f32>);
}
