//! Mahony filter: convergence, tracking and sign in NED and ENU, bias learning, f32 and f64,
//! bad input.

#[macro_use]
mod ref_signals;

use orient_core::Real;
use orient_core::filter::OrientationFilter;
use orient_core::frame::EarthFrame;
use orient_core::nalgebra::Vector3;
use orient_filters::mahony::{Mahony, MahonySettings};
use ref_signals::*;

fn make<T: Real>(frame: EarthFrame) -> Mahony<T> {
    Mahony::new(MahonySettings::default().with_frame(frame))
}

// The bias the integral term picks up during the transient bleeds off with the loop's slow
// time constant (≈ k_P/k_I = 20 s), and the heading gain at 60° dip is only ≈ k_P/4.
reference_filter_tests!(
    make: make,
    set: Mahony::set_attitude,
    converge_s: 100.0,
    converge_deg: 0.3,
    track_deg: 0.2,
    gaps: f32,
);

fn learns_bias<T: Real>(frame: EarthFrame) {
    // k_P = 2 rad/s, k_I = 0.2 rad/s²: the slowest loop (heading, whose gain at 60° dip is
    // about k/4) has a time constant of about 7 s; the tilt loop's slow mode about 10 s.
    let settings = MahonySettings::<T> {
        k_p: T::c(2.0),
        k_i: T::c(0.2),
        ..MahonySettings::default().with_frame(frame)
    };
    let mut f = Mahony::new(settings);
    let truth = static_truth(frame);
    let bias = Vector3::new(0.02, -0.03, 0.015);
    let mut e = None;
    for k in 0..(150.0 * RATE_HZ) as usize {
        let t = k as f64 / RATE_HZ;
        e = Some(f.update(&sample::<T>(
            frame,
            t,
            &truth,
            &Vector3::zeros(),
            &bias,
            true,
        )));
    }
    let e = e.unwrap();
    let b = e.gyro_bias.unwrap().map(|v| v.f64());
    assert!((b - bias).norm() < 1e-4, "{frame}: bias {b:?}");
    assert!((f.gyro_bias().map(|v| v.f64()) - b).norm() == 0.0);
    // With the bias learnt, the attitude is the truth, not offset by the bias.
    let err = orient_core::attitude::angle_between(&q64(&e.q), &truth).to_degrees();
    assert!(err < 0.05, "{frame}: attitude error {err}°");
}

#[test]
fn integral_term_learns_constant_gyro_bias() {
    learns_bias::<f64>(EarthFrame::Ned);
    learns_bias::<f64>(EarthFrame::Enu);
    learns_bias::<f32>(EarthFrame::Ned);
}

#[test]
fn without_integral_a_bias_leaves_a_steady_offset() {
    // The proportional term alone cannot remove a bias: the error settles at a constant offset
    // of the order of |b| / k_P instead of going to zero.
    let frame = EarthFrame::Ned;
    let settings = MahonySettings::<f64> {
        k_i: 0.0,
        ..MahonySettings::default()
    };
    let mut f = Mahony::new(settings);
    let truth = static_truth(frame);
    let bias = Vector3::new(0.02, 0.0, 0.0);
    let err_at = |t_end: f64, f: &mut Mahony<f64>, t0: f64| {
        let mut e = None;
        for k in 0..((t_end - t0) * RATE_HZ) as usize {
            let t = t0 + k as f64 / RATE_HZ;
            e = Some(f.update(&sample::<f64>(
                frame,
                t,
                &truth,
                &Vector3::zeros(),
                &bias,
                true,
            )));
        }
        orient_core::attitude::angle_between(&e.unwrap().q, &truth)
    };
    let e30 = err_at(30.0, &mut f, 0.0);
    let e60 = err_at(60.0, &mut f, 30.0);
    assert!(e30 > 0.2 * 0.02 && e30 < 2.0 * 0.02, "offset {e30} rad");
    assert!((e60 - e30).abs() < 0.01 * e30, "not steady: {e30} → {e60}");
}

#[test]
fn broad_preset() {
    let s = MahonySettings::<f64>::broad_tuned(EarthFrame::Enu);
    assert_eq!((s.k_p, s.k_i), (0.7, 0.0016));
}

#[test]
fn reset_reinitialises() {
    check_reset(make::<f64>);
    check_reset(make::<f32>);
}
