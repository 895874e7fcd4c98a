//! Complementary filter: convergence, tracking and sign in NED and ENU, f32 and f64, bad input,
//! and its time constants.

#[macro_use]
mod ref_signals;

use orient_core::Real;
use orient_core::filter::OrientationFilter;
use orient_core::frame::EarthFrame;
use orient_core::nalgebra::{UnitQuaternion, Vector3};
use orient_filters::complementary::{Complementary, ComplementarySettings};
use ref_signals::*;

fn make<T: Real>(frame: EarthFrame) -> Complementary<T> {
    Complementary::new(ComplementarySettings::default().with_frame(frame))
}

// τ = 1 s (tilt) and 2 s (heading): 60° decays below 0.1° in ~13 s.
reference_filter_tests!(
    make: make,
    set: Complementary::set_attitude,
    converge_s: 20.0,
    converge_deg: 0.1,
    track_deg: 0.05,
    gaps: f64,
);

#[test]
fn tilt_error_decays_with_the_time_constant() {
    // A pure tilt error e0 decays as e0 · (1 − α)^n ≈ e0 · exp(−t/τ) with α = Δt/(τ + Δt).
    let frame = EarthFrame::Ned;
    let tau = 2.0;
    let settings = ComplementarySettings::<f64> {
        tau_acc_s: tau,
        use_mag: false,
        ..ComplementarySettings::default()
    };
    let mut f = Complementary::new(settings);
    let truth = UnitQuaternion::identity();
    let e0 = 10f64.to_radians();
    f.set_attitude(UnitQuaternion::from_scaled_axis(Vector3::x() * e0));
    let sig = constant_rate::<f64>(frame, &truth, &Vector3::zeros(), RATE_HZ, tau, false);
    for (s, _) in &sig {
        f.update(s);
    }
    let err = orient_core::attitude::angle_between(&f.attitude().unwrap(), &truth);
    let dt = 1.0 / RATE_HZ;
    // The first sample has no step; 200 corrections follow.
    let expect = e0 * (1.0 - dt / (tau + dt)).powi(sig.len() as i32 - 1);
    assert!((err - expect).abs() < 1e-3 * e0, "{err} vs {expect}");
    assert!((err / e0 - (-1.0f64).exp()).abs() < 0.01);
}

#[test]
fn accelerometer_gate_flags_and_skips() {
    let frame = EarthFrame::Enu;
    let settings = ComplementarySettings::<f64> {
        acc_gate_m_s2: Some(2.0),
        ..ComplementarySettings::default().with_frame(frame)
    };
    let mut f = Complementary::new(settings);
    let truth = static_truth(frame);
    let mut s = sample::<f64>(
        frame,
        0.0,
        &truth,
        &Vector3::zeros(),
        &Vector3::zeros(),
        true,
    );
    f.update(&s);
    s.t_s = 0.01;
    s.acc *= 1.5;
    assert!(f.update(&s).flags.acc_rejected);
    s.t_s = 0.02;
    s.acc /= 1.5;
    assert!(!f.update(&s).flags.acc_rejected);
}

#[test]
fn linear_acceleration_output() {
    for frame in [EarthFrame::Ned, EarthFrame::Enu] {
        let truth = static_truth(frame);
        let mut f = make::<f64>(frame);
        let lin_earth = Vector3::new(1.0, -2.0, 0.5);
        let mut s = sample::<f64>(
            frame,
            0.0,
            &truth,
            &Vector3::zeros(),
            &Vector3::zeros(),
            true,
        );
        f.update(&s);
        s.t_s = 0.01;
        s.acc += truth.inverse() * lin_earth;
        f.set_attitude(truth);
        let e = f.update(&s);
        // One correction step of α ≈ 1 % of the (acceleration-induced) tilt; the output is the
        // acceleration seen through the estimate.
        assert!(
            (e.lin_acc_earth - lin_earth).norm() < 0.1,
            "{frame}: {:?}",
            e.lin_acc_earth
        );
        assert!((e.q.inverse() * e.lin_acc_earth - e.lin_acc_body).norm() < 1e-9);
    }
}

#[test]
fn reset_reinitialises() {
    check_reset(make::<f64>);
    check_reset(make::<f32>);
}
