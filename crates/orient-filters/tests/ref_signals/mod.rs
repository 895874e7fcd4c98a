//! Test signals for the CH Robotics modes and the reference filters, generated directly from
//! orient-core: a truth quaternion `q(t)`, gyro = body rate (+ bias), specific force
//! `Rᵀ·(−g_earth)` = `q⁻¹ (g · up)`, field `Rᵀ·m_earth`.
#![allow(dead_code)]

use orient_core::attitude::{Euler, angle_between};
use orient_core::filter::{Estimate, OrientationFilter};
use orient_core::frame::EarthFrame;
use orient_core::nalgebra::{UnitQuaternion, Vector3};
use orient_core::{ImuSample, Real};

/// Gravity used by the signals, m/s².
pub const G: f64 = 9.80665;

/// The earth magnetic field used by the signals: 50 µT, 60° dip, no declination.
pub fn m_earth(frame: EarthFrame) -> Vector3<f64> {
    frame.magnetic_field(50.0, 60f64.to_radians(), 0.0)
}

/// Converts an f64 vector to `T`.
pub fn vt<T: Real>(v: &Vector3<f64>) -> Vector3<T> {
    v.map(T::c)
}

/// Converts an f64 quaternion to `T`.
pub fn qt<T: Real>(q: &UnitQuaternion<f64>) -> UnitQuaternion<T> {
    UnitQuaternion::new_normalize(orient_core::nalgebra::Quaternion::from(
        q.quaternion().coords.map(T::c),
    ))
}

/// Converts a `T` quaternion to f64.
pub fn q64<T: Real>(q: &UnitQuaternion<T>) -> UnitQuaternion<f64> {
    UnitQuaternion::new_normalize(orient_core::nalgebra::Quaternion::from(
        q.quaternion().coords.map(|c| c.f64()),
    ))
}

/// The sample a perfect sensor at attitude `q` (sensor → `frame`) with body rate `omega`
/// produces at time `t`, with a gyro bias added.
pub fn sample<T: Real>(
    frame: EarthFrame,
    t: f64,
    q: &UnitQuaternion<f64>,
    omega: &Vector3<f64>,
    gyro_bias: &Vector3<f64>,
    with_mag: bool,
) -> ImuSample<T> {
    let acc = q.inverse() * frame.specific_force_at_rest(G);
    let mag = q.inverse() * m_earth(frame);
    let s = ImuSample::new(t, vt(&(omega + gyro_bias)), vt(&acc));
    if with_mag { s.with_mag(vt(&mag)) } else { s }
}

/// A constant body-rate motion from `q0`: `(sample, truth)` pairs at `rate_hz` for `duration_s`.
pub fn constant_rate<T: Real>(
    frame: EarthFrame,
    q0: &UnitQuaternion<f64>,
    omega: &Vector3<f64>,
    rate_hz: f64,
    duration_s: f64,
    with_mag: bool,
) -> Vec<(ImuSample<T>, UnitQuaternion<f64>)> {
    let n = (duration_s * rate_hz).round() as usize;
    (0..=n)
        .map(|k| {
            let t = k as f64 / rate_hz;
            let q = q0 * UnitQuaternion::from_scaled_axis(omega * t);
            (sample(frame, t, &q, omega, &Vector3::zeros(), with_mag), q)
        })
        .collect()
}

/// Runs `f` over `samples` and returns the last estimate and the largest attitude error (deg)
/// over the samples after `skip_s`.
pub fn run<T: Real, F: OrientationFilter<T>>(
    f: &mut F,
    samples: &[(ImuSample<T>, UnitQuaternion<f64>)],
    skip_s: f64,
) -> (Estimate<T>, f64) {
    let mut worst = 0.0_f64;
    let mut last = None;
    for (s, truth) in samples {
        let e = f.update(s);
        assert!(e.q.quaternion().coords.iter().all(|c| c.is_finite()));
        if s.t_s >= skip_s {
            worst = worst.max(angle_between(&q64(&e.q), truth).to_degrees());
        }
        last = Some(e);
    }
    (last.expect("no samples"), worst)
}

/// A static attitude used by the convergence tests, in `frame`: yaw 30°, pitch 15°, roll −20°
/// (Z-Y-X angles of the attitude in that frame).
pub fn static_truth(frame: EarthFrame) -> UnitQuaternion<f64> {
    let _ = frame;
    Euler::from_degrees(30.0, 15.0, -20.0).to_quaternion()
}

/// A start that is wrong by 60° in heading and 30° in tilt relative to `truth`.
pub fn wrong_start(frame: EarthFrame, truth: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    let up = frame.up::<f64>();
    let yaw = UnitQuaternion::from_scaled_axis(up * 60f64.to_radians());
    let tilt = UnitQuaternion::from_scaled_axis(
        Vector3::new(1.0, 1.0, 0.0).normalize() * 30f64.to_radians(),
    );
    tilt * yaw * truth
}

/// The three body axes, for "rotation about each axis" tests.
pub fn axes() -> [Vector3<f64>; 3] {
    [Vector3::x(), Vector3::y(), Vector3::z()]
}

/// A level start: sensor z axis down in NED (identity), sensor z axis up in ENU (identity),
/// i.e. the identity attitude in either frame.
pub fn level() -> UnitQuaternion<f64> {
    UnitQuaternion::identity()
}

/// Euler angles (deg) of `q` in its own frame.
pub fn euler_deg<T: Real>(q: &UnitQuaternion<T>) -> [f64; 3] {
    let e = Euler::from_quaternion(&q64(q));
    [
        e.yaw.to_degrees(),
        e.pitch.to_degrees(),
        e.roll.to_degrees(),
    ]
}

/// Copies of `good` (time stamp moved by `dt`) with NaN in the gyro, infinite acceleration,
/// NaN time, and a NaN magnetometer only.
pub fn bad_samples<T: Real>(good: &ImuSample<T>, dt: f64) -> [ImuSample<T>; 4] {
    let nan = T::c(f64::NAN);
    let mut s = *good;
    s.t_s += dt;
    let mut a = s;
    a.gyr.x = nan;
    let mut b = s;
    b.acc.y = T::c(f64::INFINITY);
    let mut c = s;
    c.t_s = f64::NAN;
    let mut d = s;
    d.mag = Some(Vector3::new(nan, T::one(), T::one()));
    [a, b, c, d]
}

/// Rate of the test signals, Hz.
pub const RATE_HZ: f64 = 100.0;

/// From a wrong start (60° heading, 30° tilt), a static sensor's attitude must be reached within
/// `tol_deg` after `settle_s` (run for `settle_s + 5` s).
pub fn check_converges<T: Real, F: OrientationFilter<T>>(
    mut make: impl FnMut(EarthFrame) -> F,
    set: impl Fn(&mut F, UnitQuaternion<T>),
    settle_s: f64,
    tol_deg: f64,
) {
    for frame in [EarthFrame::Ned, EarthFrame::Enu] {
        let truth = static_truth(frame);
        let mut f = make(frame);
        set(&mut f, qt(&wrong_start(frame, &truth)));
        let sig = constant_rate::<T>(
            frame,
            &truth,
            &Vector3::zeros(),
            RATE_HZ,
            settle_s + 5.0,
            true,
        );
        let first = angle_between(&q64(&f.update(&sig[0].0).q), &truth).to_degrees();
        assert!(
            first > 20.0,
            "{frame}: the start must be wrong, error {first:.1}°"
        );
        let (e, worst) = run(&mut f, &sig[1..], settle_s);
        assert!(e.flags.initialised);
        assert_eq!(e.frame, frame);
        assert!(
            worst < tol_deg,
            "{} {frame}: error {worst:.3}° after {settle_s} s",
            f.name()
        );
    }
}

/// Rotation at 10 °/s about each body axis for 9 s, from a tilted attitude, with magnetometer:
/// the estimate follows the truth within `tol_deg` throughout.
pub fn check_tracks_axes<T: Real, F: OrientationFilter<T>>(
    mut make: impl FnMut(EarthFrame) -> F,
    tol_deg: f64,
) {
    for frame in [EarthFrame::Ned, EarthFrame::Enu] {
        for axis in axes() {
            let omega = axis * 10f64.to_radians();
            let q0 = Euler::from_degrees(-40.0, 10.0, 5.0).to_quaternion();
            let sig = constant_rate::<T>(frame, &q0, &omega, RATE_HZ, 9.0, true);
            let mut f = make(frame);
            let (e, worst) = run(&mut f, &sig, 0.0);
            let end = angle_between(&q64(&e.q), &sig.last().unwrap().1).to_degrees();
            assert!(
                worst < tol_deg,
                "{} {frame} axis {axis:?}: worst {worst:.3}°",
                f.name()
            );
            assert!(end < tol_deg, "{} {frame}: end error {end:.3}°", f.name());
        }
    }
}

/// The hand-checked sign: a sensor lying level with its z axis down, rotating about body z at
/// +10 °/s for 9 s, turns clockwise seen from above, so its heading (north → east) grows by 90°:
/// NED yaw 0° → 90°. In ENU the same motion takes the ENU yaw (east → north) from 90° to 0°.
/// Also gyro-only (no magnetometer), where only the gyro can move the heading.
pub fn check_yaw_sign<T: Real, F: OrientationFilter<T>>(mut make: impl FnMut(EarthFrame) -> F) {
    for with_mag in [false, true] {
        for frame in [EarthFrame::Ned, EarthFrame::Enu] {
            let q0 = frame.convert(EarthFrame::Ned, &UnitQuaternion::identity());
            let omega = Vector3::z() * 10f64.to_radians();
            let n = (9.0 * RATE_HZ) as usize;
            let sig: Vec<_> = (0..=n)
                .map(|k| {
                    let t = k as f64 / RATE_HZ;
                    let q = q0 * UnitQuaternion::from_scaled_axis(omega * t);
                    (
                        sample::<T>(frame, t, &q, &omega, &Vector3::zeros(), with_mag),
                        q,
                    )
                })
                .collect();
            let mut f = make(frame);
            let e0 = f.update(&sig[0].0);
            let mut e = e0;
            for (s, _) in &sig[1..] {
                e = f.update(s);
            }
            let h0 = orient_core::frame::heading(frame, &q64(&e0.q)).to_degrees();
            let h1 = orient_core::frame::heading(frame, &q64(&e.q)).to_degrees();
            assert!(
                (h0 - 0.0).abs() < 0.5,
                "{} {frame}: start heading {h0}",
                f.name()
            );
            assert!(
                (h1 - 90.0).abs() < 0.5,
                "{} {frame} mag {with_mag}: heading {h1}",
                f.name()
            );
            let [yaw, _, _] = euler_deg(&e.q);
            let expect_yaw = if frame == EarthFrame::Ned { 90.0 } else { 0.0 };
            let d = (yaw - expect_yaw + 540.0) % 360.0 - 180.0;
            assert!(d.abs() < 0.5, "{} {frame}: yaw {yaw}", f.name());
        }
    }
}

/// Unusable samples are rejected with the flag, and neither they nor any later sample produce a
/// NaN; a NaN magnetometer alone only drops the magnetometer.
pub fn check_nan<T: Real, F: OrientationFilter<T>>(mut make: impl FnMut(EarthFrame) -> F) {
    for frame in [EarthFrame::Ned, EarthFrame::Enu] {
        let mut f = make(frame);
        // Before initialisation too.
        let good = sample::<T>(
            frame,
            0.0,
            &static_truth(frame),
            &Vector3::zeros(),
            &Vector3::zeros(),
            true,
        );
        for b in bad_samples(&good, 0.0).into_iter().take(3) {
            let e = f.update(&b);
            assert!(e.flags.sample_rejected && !e.flags.initialised);
            assert!(e.q.quaternion().coords.iter().all(|c| c.is_finite()));
        }
        let truth = static_truth(frame);
        let sig = constant_rate::<T>(frame, &truth, &Vector3::z(), RATE_HZ, 2.0, true);
        let mut prev = None;
        for (k, (s, _)) in sig.iter().enumerate() {
            let e = f.update(s);
            assert!(!e.flags.sample_rejected);
            if k % 50 == 25 {
                for (i, b) in bad_samples(s, 0.001).into_iter().enumerate() {
                    let eb = f.update(&b);
                    let fin = eb.q.quaternion().coords.iter().all(|c| c.is_finite())
                        && eb.lin_acc_body.iter().all(|c| c.is_finite());
                    assert!(fin, "{}: NaN out", f.name());
                    if i < 3 {
                        assert!(
                            eb.flags.sample_rejected,
                            "{}: bad sample {i} accepted",
                            f.name()
                        );
                        assert_eq!(
                            eb.q,
                            e.q,
                            "{}: a rejected sample changed the state",
                            f.name()
                        );
                    } else {
                        assert!(eb.flags.mag_disturbed && !eb.flags.sample_rejected);
                    }
                }
            }
            prev = Some(e);
        }
        let e = prev.unwrap();
        let end = angle_between(&q64(&e.q), &sig.last().unwrap().1).to_degrees();
        assert!(end < 2.0, "{}: error {end}° after bad samples", f.name());
    }
}

/// Zero, negative and huge time steps are flagged and do not integrate the gyro.
pub fn check_time_gaps<T: Real, F: OrientationFilter<T>>(mut make: impl FnMut(EarthFrame) -> F) {
    let frame = EarthFrame::Ned;
    let mut f = make(frame);
    let q = static_truth(frame);
    let w = Vector3::new(0.0, 0.0, 1.0);
    let s0 = sample::<T>(frame, 1.0, &q, &Vector3::zeros(), &Vector3::zeros(), true);
    f.update(&s0);
    let e1 = f.update(&sample::<T>(
        frame,
        1.01,
        &q,
        &Vector3::zeros(),
        &Vector3::zeros(),
        true,
    ));
    assert!(!e1.flags.time_gap);
    for t in [1.01, 0.5, 1000.0] {
        // A 1 rad/s gyro over a (repeated, backwards, 999 s) gap must not turn the estimate.
        let e = f.update(&sample::<T>(frame, t, &q, &w, &Vector3::zeros(), true));
        assert!(e.flags.time_gap, "{}: gap at t = {t} not flagged", f.name());
        let err = angle_between(&q64(&e.q), &q).to_degrees();
        assert!(
            err < 1.0,
            "{}: gap at t = {t} moved the estimate by {err}°",
            f.name()
        );
    }
    let e = f.update(&sample::<T>(
        frame,
        1000.01,
        &q,
        &Vector3::zeros(),
        &Vector3::zeros(),
        true,
    ));
    assert!(!e.flags.time_gap);
}

/// After `reset`, the next sample initialises the filter again from accelerometer and
/// magnetometer (TRIAD), whatever the state was.
pub fn check_reset<T: Real, F: OrientationFilter<T>>(mut make: impl FnMut(EarthFrame) -> F) {
    for frame in [EarthFrame::Ned, EarthFrame::Enu] {
        let mut f = make(frame);
        let sig = constant_rate::<T>(
            frame,
            &level(),
            &Vector3::new(0.5, 0.2, -0.3),
            RATE_HZ,
            3.0,
            true,
        );
        run(&mut f, &sig, 0.0);
        f.reset();
        let truth = static_truth(frame);
        let s = sample::<T>(
            frame,
            0.0,
            &truth,
            &Vector3::zeros(),
            &Vector3::zeros(),
            true,
        );
        let e = f.update(&s);
        assert!(
            e.flags.initialised && !e.flags.time_gap,
            "{}: not re-initialised",
            f.name()
        );
        let err = angle_between(&q64(&e.q), &truth).to_degrees();
        assert!(err < 1e-3, "{} {frame}: initial error {err}°", f.name());
    }
}

/// The tests every reference filter passes, with its own tolerances: convergence from a wrong
/// start (`converge_s` of simulated time, then within `converge_deg`) in f64 and f32, tracking
/// of rotations about each axis (within `track_deg`), the hand-checked yaw sign, NaN input and
/// time gaps (checked in the float type `gaps`). `make::<T>(frame)` builds the filter and
/// `set` is its `set_attitude`.
#[allow(unused_macros)] // chr_modes uses the helpers but not this set
macro_rules! reference_filter_tests {
    (make: $make:ident, set: $set:expr, converge_s: $cs:expr, converge_deg: $cd:expr,
     track_deg: $td:expr, gaps: $g:ty $(,)?) => {
        #[test]
        fn converges_from_wrong_start_f64() {
            check_converges($make::<f64>, $set, $cs, $cd);
        }

        #[test]
        fn converges_from_wrong_start_f32() {
            check_converges($make::<f32>, $set, $cs, $cd);
        }

        #[test]
        fn tracks_rotation_about_each_axis() {
            check_tracks_axes($make::<f64>, $td);
            check_tracks_axes($make::<f32>, $td);
        }

        #[test]
        fn yaw_sign_is_hand_checked() {
            check_yaw_sign($make::<f64>);
            check_yaw_sign($make::<f32>);
        }

        #[test]
        fn nan_input_never_gives_nan() {
            check_nan($make::<f64>);
            check_nan($make::<f32>);
        }

        #[test]
        fn time_gaps_are_flagged() {
            check_time_gaps($make::<$g>);
        }
    };
}
