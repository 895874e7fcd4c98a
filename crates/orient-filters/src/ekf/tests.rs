//! Tests of the EKF on simulated truth (signals written from the sensor models directly).

extern crate std;

use super::*;
use orient_core::attitude::angle_between;
use std::vec::Vec;

/// Deterministic normal random numbers (xorshift64* and Box–Muller), so tests are repeatable.
pub(crate) struct Rng(u64);

impl Rng {
    pub(crate) fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        ((x >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    pub(crate) fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (core::f64::consts::TAU * v).cos()
    }
    pub(crate) fn vec3(&mut self, sigma: f64) -> Vector3<f64> {
        Vector3::new(self.normal(), self.normal(), self.normal()) * sigma
    }
}

/// Simulated truth and sensor noise, NED, gravity 9.80665, field 48 µT with 60° dip.
pub(crate) struct Sim {
    pub(crate) dt: f64,
    pub(crate) q: UnitQuaternion<f64>,
    pub(crate) bias: Vector3<f64>,
    /// Gyro scale-factor error per axis: the gyro reads `(1 + scale) ∘ ω`.
    pub(crate) scale: Vector3<f64>,
    pub(crate) gyr_noise: f64,
    pub(crate) acc_noise: f64,
    pub(crate) mag_noise: f64,
    pub(crate) heading_noise: f64,
    pub(crate) bias_rw: f64,
    pub(crate) field: Vector3<f64>,
    pub(crate) rng: Rng,
    pub(crate) t: f64,
}

pub(crate) const G: f64 = orient_core::STANDARD_GRAVITY;

impl Sim {
    pub(crate) fn new(seed: u64, dt: f64) -> Self {
        Self {
            dt,
            q: UnitQuaternion::identity(),
            bias: Vector3::zeros(),
            scale: Vector3::zeros(),
            gyr_noise: 0.0,
            acc_noise: 0.0,
            mag_noise: 0.0,
            heading_noise: 0.0,
            bias_rw: 0.0,
            field: EarthFrame::Ned.magnetic_field(48.0, 60f64.to_radians(), 0.0),
            rng: Rng::new(seed),
            t: 0.0,
        }
    }

    /// One sample after rotating with body rate `w` and with earth-frame linear acceleration
    /// `a_lin`; `mag_dist` is added to the field in the sensor frame.
    pub(crate) fn step<T: Real>(
        &mut self,
        w: Vector3<f64>,
        a_lin: Vector3<f64>,
        mag_dist: Vector3<f64>,
    ) -> ImuSample<T> {
        self.t += self.dt;
        self.q *= UnitQuaternion::from_scaled_axis(w * self.dt);
        self.bias += self.rng.vec3(self.bias_rw * self.dt.sqrt());
        let sq = self.dt.sqrt();
        let gyr = w + w.component_mul(&self.scale) + self.bias + self.rng.vec3(self.gyr_noise / sq);
        let f_e = Vector3::new(0.0, 0.0, -G) + a_lin;
        let acc = self.q.inverse() * f_e + self.rng.vec3(self.acc_noise / sq);
        let rz = UnitQuaternion::from_axis_angle(
            &Vector3::z_axis(),
            self.rng.normal() * self.heading_noise / sq,
        );
        let mag = self.q.inverse() * (rz * self.field) + mag_dist + self.rng.vec3(self.mag_noise);
        let c = |v: Vector3<f64>| v.map(T::c);
        ImuSample::new(self.t, c(gyr), c(acc)).with_mag(c(mag))
    }
}

fn to64<T: Real>(q: &UnitQuaternion<T>) -> UnitQuaternion<f64> {
    let c = q.into_inner();
    UnitQuaternion::new_normalize(nalgebra::Quaternion::new(
        c.w.f64(),
        c.i.f64(),
        c.j.f64(),
        c.k.f64(),
    ))
}

/// (heading, inclination) error in rad of an NED estimate against the truth.
pub(crate) fn errors<T: Real>(est: &UnitQuaternion<T>, truth: &UnitQuaternion<f64>) -> (f64, f64) {
    let e = (to64(est) * truth.inverse()).into_inner();
    let (w, z) = (e.w, e.k);
    (
        2.0 * (z / w).abs().atan(),
        2.0 * (w * w + z * z).sqrt().min(1.0).acos(),
    )
}

/// Returns the worst heading and inclination drift (°) after the first minute.
fn static_bias_hour<T: Real>(seed: u64) -> (f64, f64) {
    let dt = 0.01;
    let mut sim = Sim::new(seed, dt);
    sim.q = UnitQuaternion::from_euler_angles(0.2, -0.1, 1.0);
    sim.bias = Vector3::new(1.0, -1.0, 1.0).normalize() * 1f64.to_radians();
    sim.gyr_noise = 0.01f64.to_radians();
    sim.acc_noise = 0.002;
    sim.mag_noise = 0.1;
    let mut f = Ekf::<T>::new(EkfSettings::default());
    let mut worst = (0.0f64, 0.0f64);
    let mut last = None;
    for k in 0..(3600.0 / dt) as usize {
        let s = sim.step::<T>(Vector3::zeros(), Vector3::zeros(), Vector3::zeros());
        let e = f.update(&s);
        // The drift over the hour, after the first minute (rest detected, bias learnt).
        if k as f64 * dt > 60.0 {
            let (h, i) = errors(&e.q, &sim.q);
            worst = (worst.0.max(h), worst.1.max(i));
        }
        last = Some(e);
    }
    let e = last.unwrap();
    assert!(e.flags.rest, "rest detected");
    let b = e.gyro_bias.unwrap().map(|x| x.f64());
    assert!((b - sim.bias).norm() < 0.02f64.to_radians(), "bias {b:?}");
    assert!(
        worst.0.to_degrees() < 0.5,
        "heading drift {}",
        worst.0.to_degrees()
    );
    assert!(
        worst.1.to_degrees() < 0.2,
        "inclination {}",
        worst.1.to_degrees()
    );
    (worst.0.to_degrees(), worst.1.to_degrees())
}

fn static_hour_seeds<T: Real>(name: &str) {
    let r: std::vec::Vec<(f64, f64)> = (1..=3).map(static_bias_hour::<T>).collect();
    std::println!(
        "1 h static, 1 °/s bias, {name}, seeds 1-3: worst heading drift {:.3}° / {:.3}° / \
         {:.3}°, inclination {:.3}° / {:.3}° / {:.3}°",
        r[0].0,
        r[1].0,
        r[2].0,
        r[0].1,
        r[1].1,
        r[2].1
    );
}

#[test]
fn static_hour_with_bias_f64() {
    static_hour_seeds::<f64>("f64");
}

#[test]
fn static_hour_with_bias_f32() {
    static_hour_seeds::<f32>("f32");
}

/// Slow rotation with a strong magnet brought next to the sensor for 10 s. Returns the
/// inclination error before and during/after the magnet, °.
fn magnet_event<T: Real>(seed: u64, magnet: Vector3<f64>) -> (f64, f64) {
    let dt = 0.01;
    let mut sim = Sim::new(seed, dt);
    sim.gyr_noise = 0.01f64.to_radians();
    sim.acc_noise = 0.002;
    sim.mag_noise = 0.1;
    let mut f = Ekf::<T>::new(EkfSettings::default());
    let mut base_incl = 0.0f64;
    let mut worst_incl = 0.0f64;
    let mut seen_disturbed = false;
    for k in 0..6000 {
        let t = k as f64 * dt;
        let w = Vector3::new(0.3 * (0.5 * t).sin(), 0.2 * (0.3 * t).cos(), 0.4);
        let dist = if (30.0..40.0).contains(&t) {
            magnet
        } else {
            Vector3::zeros()
        };
        let s = sim.step::<T>(w, Vector3::zeros(), dist);
        let e = f.update(&s);
        let (_, i) = errors(&e.q, &sim.q);
        if (20.0..30.0).contains(&t) {
            base_incl = base_incl.max(i);
        }
        if t >= 30.0 {
            worst_incl = worst_incl.max(i);
        }
        seen_disturbed |= e.flags.mag_disturbed;
    }
    assert!(seen_disturbed, "the magnet must be detected");
    assert!(
        (worst_incl - base_incl).to_degrees() < 0.2,
        "inclination rose from {} to {} °",
        base_incl.to_degrees(),
        worst_incl.to_degrees()
    );
    (base_incl.to_degrees(), worst_incl.to_degrees())
}

fn magnet_seeds<T: Real>(name: &str) {
    let magnets = [
        Vector3::new(80.0, -40.0, 120.0),
        Vector3::new(-150.0, 60.0, 20.0),
        Vector3::new(10.0, 200.0, -90.0),
    ];
    for (k, m) in magnets.iter().enumerate() {
        let (before, during) = magnet_event::<T>(2 + k as u64, *m);
        std::println!(
            "magnet event {name}, seed {}: worst inclination {before:.3}° before, \
             {during:.3}° during and after (rise {:.3}°)",
            2 + k,
            during - before
        );
    }
}

#[test]
fn magnet_event_does_not_tilt_f64() {
    magnet_seeds::<f64>("f64");
}

#[test]
fn magnet_event_does_not_tilt_f32() {
    magnet_seeds::<f32>("f32");
}

/// A heading update alone cannot change roll and pitch, even with a wildly wrong field.
#[test]
fn heading_update_never_tilts() {
    let dt = 0.01;
    let mut sim = Sim::new(3, dt);
    sim.q = UnitQuaternion::from_euler_angles(0.4, 0.3, 0.0);
    let mut f = Ekf::<f64>::new(EkfSettings::default());
    for _ in 0..500 {
        f.update(&sim.step(Vector3::zeros(), Vector3::zeros(), Vector3::zeros()));
    }
    let before = f.attitude();
    let up = Vector3::new(0.0, 0.0, -1.0);
    let tilt_before = before.inverse() * up;
    f.heading_initialised = true;
    f.mag_reject_s = 1e9; // force the use of the (disturbed) field
    f.p.mag_gate2 = 1e12;
    let m = Vector3::new(10.0, 30.0, -20.0);
    for _ in 0..100 {
        let _ = f.update_heading(&m, &Vector3::zeros(), 0.0, 0.01, 1.0, false);
        f.flush();
    }
    let tilt_after = f.attitude().inverse() * up;
    assert!((tilt_after - tilt_before).norm() < 1e-9);
    assert!(
        angle_between(&before, &f.attitude()) > 0.01,
        "heading moved"
    );
}

/// 30 s coordinated turn with 0.3 g centripetal acceleration, unaided by anything but the
/// sensors. Reports what the filter does; asserts only that it stays usable.
/// With `gps`, a velocity fix every 0.2 s (5 Hz) with 0.05 m/s noise per axis aids the filter.
/// Returns the worst inclination error during the turn and the error 30 s after it, °.
fn turn<T: Real>(gps: bool) -> (f64, f64) {
    let (w, a, _) = turn_rms::<T>(gps);
    (w, a)
}

/// [`turn`] plus the RMS inclination error over the last 20 s of the turn, °.
fn turn_rms<T: Real>(gps: bool) -> (f64, f64, f64) {
    let dt = 0.01;
    let mut sim = Sim::new(4, dt);
    sim.gyr_noise = 0.01f64.to_radians();
    sim.acc_noise = 0.002;
    sim.mag_noise = 0.1;
    // Unaided the magnetometer does not matter for the tilt (6D); the aid needs the heading
    // to turn the earth-frame acceleration into the sensor frame (9D).
    let settings = if gps {
        EkfSettings::default()
    } else {
        EkfSettings::default().without_mag()
    };
    let mut f = Ekf::<T>::new(settings);
    let rate = 0.2; // rad/s: a 31 s full circle
    let mut worst = 0.0f64;
    let mut after = 0.0f64;
    let mut vel = Vector3::new(0.3 * G / rate, 0.0, 0.0); // 14.7 m/s along body x
    let mut fix_rng = Rng::new(77);
    let (mut sum2, mut n) = (0.0, 0);
    for k in 0..7000 {
        let t = k as f64 * dt;
        let turning = (5.0..35.0).contains(&t);
        let (w, a) = if turning {
            // Centripetal acceleration points to the centre: +90° from the velocity (x axis).
            let dir = sim.q * Vector3::y();
            (Vector3::new(0.0, 0.0, rate), dir * 0.3 * G)
        } else {
            (Vector3::zeros(), Vector3::zeros())
        };
        let sample = sim.step::<T>(w, a, Vector3::zeros());
        vel += a * dt;
        if gps && k % 20 == 0 {
            f.aid_velocity(sample.t_s, (vel + fix_rng.vec3(0.05)).map(T::c));
        }
        let e = f.update(&sample);
        if turning {
            let i = errors(&e.q, &sim.q).1;
            worst = worst.max(i);
            if t >= 15.0 {
                sum2 += i * i;
                n += 1;
            }
        }
        after = errors(&e.q, &sim.q).1;
    }
    (
        worst.to_degrees(),
        after.to_degrees(),
        (sum2 / n as f64).sqrt().to_degrees(),
    )
}

#[test]
fn sustained_turn_at_0_3_g() {
    let (w64, a64) = turn::<f64>(false);
    let (w32, a32) = turn::<f32>(false);
    std::println!(
        "30 s turn at 0.3 g (0.2 rad/s), 6D: worst inclination error f64 {w64:.2}°, f32 \
         {w32:.2}°; 30 s after the turn {a64:.2}° / {a32:.2}°"
    );
    // Unaided, a slow turn's centripetal acceleration is hard to tell from tilt for the
    // accelerometer low-pass (it rotates at the turn rate only): without the consistency
    // weighting the filter tilted by about the apparent-gravity angle atan(0.3) = 16.7° plus
    // lag (19.9° worst); with it the disagreement of the two strapdown low-passes de-weights
    // the accelerometer and the gyro holds the tilt. It must recover afterwards either way.
    assert!(w64 < 30.0 && w32 < 30.0, "{w64} {w32}");
    assert!(a64 < 1.5 && a32 < 1.5, "{a64} {a32}");
}

/// The same turn with a 5 Hz GPS velocity as external aid (the GP9's solution): the
/// centripetal acceleration is removed from the specific force and the tilt stays right.
#[test]
fn sustained_turn_with_velocity_aid() {
    let (w64, _, r64) = turn_rms::<f64>(true);
    let (w32, _, r32) = turn_rms::<f32>(true);
    let (_, _, r_unaided) = turn_rms::<f64>(false);
    std::println!(
        "30 s turn at 0.3 g with a 5 Hz velocity aid (0.05 m/s noise, 9D): inclination error \
         RMS over the last 20 s {r64:.3}° (f32 {r32:.3}°, unaided {r_unaided:.2}°), worst \
         {w64:.2}° (f32 {w32:.2}°)"
    );
    // The worst case follows the instant the 0.3 g step starts: the difference of two
    // fixes lags the true acceleration by up to one fix interval, and the low-pass keeps
    // that error for a few seconds (a real vehicle does not reach 0.3 g in one step).
    assert!(w64 < 1.5 && w32 < 1.5, "{w64} {w32}");
    assert!(r64 < 0.2 && r32 < 0.2, "{r64} {r32}");
    // Unaided, the accelerometer consistency weighting (the two strapdown low-passes disagree
    // while the centripetal acceleration turns with the vehicle) already holds the tilt on the
    // gyro of this simulation; the aid must not be worse than that.
    assert!(r64 <= r_unaided + 0.02, "{r64} {r_unaided}");
}

/// Settles within 2 s from arbitrary starting attitudes while moving.
fn settles<T: Real>(seed: u64) {
    let dt = 1.0 / 285.7;
    let mut sim = Sim::new(seed, dt);
    let mut rng = Rng::new(seed + 100);
    sim.q = UnitQuaternion::from_scaled_axis(rng.vec3(2.0));
    sim.gyr_noise = 0.01f64.to_radians();
    sim.acc_noise = 0.002;
    sim.mag_noise = 0.1;
    sim.bias = rng.vec3(0.3f64.to_radians());
    let mut f = Ekf::<T>::new(EkfSettings::default());
    let mut worst = (0.0f64, 0.0f64);
    for k in 0..(4.0 / dt) as usize {
        let t = k as f64 * dt;
        let w = Vector3::new((1.3 * t).sin(), 0.5 * (0.7 * t).cos(), 0.3);
        let e = f.update(&sim.step::<T>(w, Vector3::zeros(), Vector3::zeros()));
        if t >= 2.0 {
            let (h, i) = errors(&e.q, &sim.q);
            worst = (worst.0.max(h), worst.1.max(i));
        }
    }
    std::println!(
        "seed {seed}: worst after 2 s heading {:.3}°, inclination {:.3}°",
        worst.0.to_degrees(),
        worst.1.to_degrees()
    );
    assert!(
        worst.0.to_degrees() < 2.0 && worst.1.to_degrees() < 1.0,
        "seed {seed}: after 2 s heading {}°, inclination {}°",
        worst.0.to_degrees(),
        worst.1.to_degrees()
    );
}

#[test]
fn settles_from_any_start() {
    for seed in 10..20 {
        settles::<f64>(seed);
        settles::<f32>(seed);
    }
}

/// Normalised estimation error squared, averaged over Monte-Carlo runs with a simulation
/// matched to the filter's model, lies inside its two-sided 95 % χ² bounds.
#[test]
fn nees_is_consistent() {
    let runs = 60;
    let dt = 0.01;
    let settings = EkfSettings {
        acc_lpf_tau_s: 0.0,
        acc_adapt_scale_g: 1e9,
        acc_gate_g: 1e9,
        rest_gyr_threshold_dps: 0.0,
        bias_motion_rate_dps: 1e12,
        settle_gain: 1.0,
        mag_innovation_gate_sigma: 1e6,
        gyro_noise_dps_rt_hz: 0.05,
        gyro_bias_rw_dps_rt_s: 0.01,
        acc_noise_deg_rt_hz: 0.2,
        mag_heading_noise_deg_rt_hz: 0.5,
        // The simulated gyro has no scale error and the magnetometer no delay: the model must
        // match the simulation (an online delay estimate would add its own error).
        gyro_scale_noise_rt_s: 0.0,
        mag_delay_s: 0.0,
        ..EkfSettings::default()
    };
    let mut sum = [0.0f64; 3];
    let checkpoints = [1000usize, 2000, 3000];
    for run in 0..runs {
        let mut sim = Sim::new(1000 + run, dt);
        let mut rng = Rng::new(5000 + run);
        sim.q = UnitQuaternion::from_scaled_axis(rng.vec3(1.0));
        sim.bias = rng.vec3(settings.gyro_bias_init_dps.to_radians());
        sim.gyr_noise = settings.gyro_noise_dps_rt_hz.to_radians();
        sim.bias_rw = settings.gyro_bias_rw_dps_rt_s.to_radians();
        sim.acc_noise = settings.acc_noise_deg_rt_hz.to_radians() * G;
        sim.heading_noise = settings.mag_heading_noise_deg_rt_hz.to_radians();
        let mut f = Ekf::<f64>::new(settings);
        for k in 1..=3000 {
            let t = k as f64 * dt;
            let w = Vector3::new(
                0.8 * (0.9 * t).sin(),
                0.6 * (0.4 * t).cos(),
                0.5 * (0.2 * t).sin(),
            );
            f.update(&sim.step::<f64>(w, Vector3::zeros(), Vector3::zeros()));
            if let Some(c) = checkpoints.iter().position(|&c| c == k) {
                let dth = (sim.q * f.attitude().inverse()).scaled_axis();
                let db = sim.bias - f.gyro_bias();
                let x = Vec6::new(dth.x, dth.y, dth.z, db.x, db.y, db.z);
                let pinv = f.covariance().cholesky().expect("SPD").inverse();
                sum[c] += (x.transpose() * pinv * x)[0];
            }
        }
    }
    // Bounds of the mean of `runs` χ²(6) variables (Wilson–Hilferty approximation), 95 % for
    // the three checkpoints together (Bonferroni: 98.3 % each, z = 2.394).
    let dof = 6.0 * runs as f64;
    let wh = |z: f64| dof * (1.0 - 2.0 / (9.0 * dof) + z * (2.0 / (9.0 * dof)).sqrt()).powi(3);
    let z = 2.394;
    let (lo, hi) = (wh(-z) / runs as f64, wh(z) / runs as f64);
    std::println!(
        "mean NEES over {runs} runs at 10/20/30 s: {:.2} / {:.2} / {:.2} (joint 95 % bounds [{lo:.2}, {hi:.2}], 6 states)",
        sum[0] / runs as f64,
        sum[1] / runs as f64,
        sum[2] / runs as f64
    );
    for s in sum {
        let nees = s / runs as f64;
        assert!(
            nees > lo && nees < hi,
            "mean NEES {nees:.2} outside [{lo:.2}, {hi:.2}]"
        );
    }
}

fn garbage<T: Real>() {
    let mut f = Ekf::<T>::new(EkfSettings::default());
    let mut sim = Sim::new(6, 0.01);
    let nan = T::c(f64::NAN);
    let inf = T::c(f64::INFINITY);
    let mut k = 0;
    let check = |e: Estimate<T>| {
        assert!(e.q.coords.iter().all(|x| x.is_finite()));
        assert!(e.lin_acc_body.iter().all(|x| x.is_finite()));
        assert!(e.lin_acc_earth.iter().all(|x| x.is_finite()));
        assert!(e.sigma_rpy.is_none_or(|v| v.iter().all(|x| x.is_finite())));
        assert!(e.gyro_bias.is_none_or(|v| v.iter().all(|x| x.is_finite())));
    };
    // NaN before initialisation.
    let mut s = sim.step::<T>(Vector3::zeros(), Vector3::zeros(), Vector3::zeros());
    s.gyr.x = nan;
    let e = f.update(&s);
    assert!(e.flags.sample_rejected && !e.flags.initialised);
    check(e);
    for i in 0..2000 {
        let mut s = sim.step::<T>(
            Vector3::new(0.1, 0.2, 0.3),
            Vector3::zeros(),
            Vector3::zeros(),
        );
        match i % 9 {
            1 => s.acc.y = nan,
            2 => s.gyr.z = inf,
            3 => s.mag = Some(Vector3::new(nan, T::zero(), T::zero())),
            4 => s.t_s = f64::NAN,
            5 => s.t_s -= 0.5, // backwards
            6 => s.acc = Vector3::zeros(),
            7 => s.mag = Some(Vector3::zeros()),
            _ => {}
        }
        let e = f.update(&s);
        if i % 9 == 1 || i % 9 == 2 || i % 9 == 4 {
            assert!(e.flags.sample_rejected);
        }
        if i % 9 == 5 {
            assert!(e.flags.time_gap);
        }
        check(e);
        // Same time stamp again: zero dt.
        let e = f.update(&s);
        check(e);
        k += 1;
    }
    assert_eq!(k, 2000);
    assert!(f.covariance().cholesky().is_some(), "covariance SPD");
}

#[test]
fn no_nan_ever_leaves_f64() {
    garbage::<f64>();
}

#[test]
fn no_nan_ever_leaves_f32() {
    garbage::<f32>();
}

#[test]
fn gaps_and_saturation_are_flagged_and_handled() {
    let mut f = Ekf::<f64>::new(EkfSettings::default());
    let mut sim = Sim::new(7, 0.01);
    for _ in 0..500 {
        f.update(&sim.step(
            Vector3::new(0.0, 0.0, 0.2),
            Vector3::zeros(),
            Vector3::zeros(),
        ));
    }
    // A 2 s gap during which the sensor turned by 90° about x.
    sim.q =
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), core::f64::consts::FRAC_PI_2) * sim.q;
    sim.t += 2.0;
    let e = f.update(&sim.step(Vector3::zeros(), Vector3::zeros(), Vector3::zeros()));
    assert!(e.flags.time_gap);
    let mut last = e;
    for _ in 0..300 {
        last = f.update(&sim.step(Vector3::zeros(), Vector3::zeros(), Vector3::zeros()));
    }
    let (h, i) = errors(&last.q, &sim.q);
    assert!(
        i.to_degrees() < 1.0 && h.to_degrees() < 3.0,
        "after gap {h} {i}"
    );
    // Saturation.
    let settings = EkfSettings {
        gyro_range_dps: 100.0,
        ..EkfSettings::default()
    };
    let mut f = Ekf::<f64>::new(settings);
    let mut f_ok = Ekf::<f64>::new(EkfSettings::default());
    let s0 = sim.step(Vector3::zeros(), Vector3::zeros(), Vector3::zeros());
    f.update(&s0);
    f_ok.update(&s0);
    let s1 = sim.step(
        Vector3::new(3.0, 0.0, 0.0),
        Vector3::zeros(),
        Vector3::zeros(),
    );
    let (mut r, mut r_ok) = (StepRecord::default(), StepRecord::default());
    let e = f.update_recorded(&s1, &mut r);
    let e_ok = f_ok.update_recorded(&s1, &mut r_ok);
    assert!(e.flags.gyro_saturated && !e_ok.flags.gyro_saturated);
    let extra = (0.2 * 100f64.to_radians() * 0.01).powi(2);
    assert!(r.q_theta - r_ok.q_theta > 0.9 * extra);
}

/// The same data in NED and in ENU gives the same attitude, converted.
#[test]
fn enu_and_ned_agree() {
    let run = |frame: EarthFrame| {
        let mut sim = Sim::new(8, 0.01);
        let mut f = Ekf::<f64>::new(EkfSettings::with_frame(frame));
        let mut e = None;
        for k in 0..1500 {
            let t = k as f64 * 0.01;
            e = Some(f.update(&sim.step(
                Vector3::new(0.5 * t.sin(), 0.3, -0.2),
                Vector3::zeros(),
                Vector3::zeros(),
            )));
        }
        (e.unwrap(), sim.q)
    };
    let (ned, truth) = run(EarthFrame::Ned);
    let (enu, _) = run(EarthFrame::Enu);
    assert_eq!(enu.frame, EarthFrame::Enu);
    let enu_as_ned = EarthFrame::Ned.convert(EarthFrame::Enu, &enu.q);
    assert!(angle_between(&enu_as_ned, &ned.q) < 1e-6);
    assert!(angle_between(&ned.q, &truth) < 0.5f64.to_radians());
    // Linear acceleration is near zero without motion acceleration.
    assert!(ned.lin_acc_earth.norm() < 0.3 && enu.lin_acc_earth.norm() < 0.3);
}

/// A magnetometer at a tenth of the rate, or missing, is fine; 6D gives no heading sigma
/// shrinkage.
#[test]
fn slow_or_missing_magnetometer() {
    let mut sim = Sim::new(9, 0.01);
    sim.q = UnitQuaternion::from_euler_angles(0.1, 0.2, 2.0);
    let mut f = Ekf::<f64>::new(EkfSettings::default());
    let mut f6 = Ekf::<f64>::new(EkfSettings::default().without_mag());
    let (mut e, mut e6) = (None, None);
    for k in 0..3000 {
        let mut s = sim.step(
            Vector3::new(0.0, 0.1, 0.2),
            Vector3::zeros(),
            Vector3::zeros(),
        );
        if k % 10 != 0 || k < 50 {
            s.mag = None; // first magnetometer sample arrives late
        }
        e = Some(f.update(&s));
        e6 = Some(f6.update(&s));
    }
    let (e, e6) = (e.unwrap(), e6.unwrap());
    let (h, i) = errors(&e.q, &sim.q);
    assert!(h.to_degrees() < 1.0 && i.to_degrees() < 0.5, "{h} {i}");
    let s9 = e.sigma_rpy.unwrap();
    let s6 = e6.sigma_rpy.unwrap();
    assert!(s6.z > s9.z, "6D yaw sigma {} must exceed 9D {}", s6.z, s9.z);
    assert!(s9.x < 1f64.to_radians() && s9.y < 1f64.to_radians());
}

/// Continuous rotation (57 °/s about a tilted axis) with a constant gyro bias and no rest:
/// the bias is observable only through the accelerometer tilt. Returns (bias error °/s,
/// RMS inclination error ° over the last 60 s).
fn bias_in_rotation(lag_model: bool) -> (f64, f64) {
    let dt = 0.01;
    let mut sim = Sim::new(11, dt);
    sim.gyr_noise = 0.01f64.to_radians();
    sim.acc_noise = 0.002;
    sim.bias = Vector3::new(0.4, -0.3, 0.2).map(f64::to_radians);
    sim.q = UnitQuaternion::from_euler_angles(0.5, -0.3, 0.0);
    // A steady rotation makes a scale error a constant body rate, which no measurement can
    // tell from a bias: the scale estimate is off here (see `learns_the_gyro_scale`).
    let settings = EkfSettings {
        acc_lag_model: lag_model,
        rest_min_s: 1e9,
        gyro_scale_init: 0.0,
        ..EkfSettings::default().without_mag()
    };
    let mut f = Ekf::<f64>::new(settings);
    let w = Vector3::new(0.3, -0.2, 0.9);
    let (mut sum2, mut n) = (0.0, 0);
    for k in 0..18_000 {
        let e = f.update(&sim.step::<f64>(w, Vector3::zeros(), Vector3::zeros()));
        if k >= 12_000 {
            sum2 += errors(&e.q, &sim.q).1.powi(2);
            n += 1;
        }
    }
    let db = (f.gyro_bias() - sim.bias).norm().to_degrees();
    (db, (sum2 / n as f64).sqrt().to_degrees())
}

#[test]
fn lag_model_learns_the_bias_in_rotation() {
    let (db_lag, inc_lag) = bias_in_rotation(true);
    let (db_old, inc_old) = bias_in_rotation(false);
    std::println!(
        "rotation with bias, no rest: bias error {db_lag:.4} °/s, inclination RMS \
         {inc_lag:.4}° with the lag model; {db_old:.4} °/s, {inc_old:.4}° without"
    );
    assert!(db_lag < 0.05, "{db_lag}");
    assert!(inc_lag < 0.1, "{inc_lag}");
    assert!(inc_lag <= inc_old, "{inc_lag} {inc_old}");
}

/// Five minutes at 100 Hz of a gyro with scale-factor errors `truth` and a bias, turning back
/// and forth about all three axes (up to ≈ 100 °/s), 9D: the samples and the true attitudes.
pub(crate) fn scale_log<T: Real>(
    truth: Vector3<f64>,
) -> (Vec<ImuSample<T>>, Vec<UnitQuaternion<f64>>) {
    let dt = 0.01;
    let mut sim = Sim::new(5, dt);
    sim.gyr_noise = 0.01f64.to_radians();
    sim.acc_noise = 0.002;
    sim.mag_noise = 0.2;
    sim.scale = truth;
    sim.bias = Vector3::new(0.2, -0.1, 0.15).map(f64::to_radians);
    sim.q = UnitQuaternion::from_euler_angles(0.2, -0.1, 0.3);
    let (mut samples, mut q) = (Vec::new(), Vec::new());
    for k in 0..30_000 {
        let t = k as f64 * dt;
        let w = Vector3::new(
            1.5 * (0.9 * t).sin(),
            1.2 * (0.6 * t + 1.0).cos(),
            1.8 * (0.4 * t).sin(),
        );
        samples.push(sim.step::<T>(w, Vector3::zeros(), Vector3::zeros()));
        q.push(sim.q);
    }
    (samples, q)
}

/// [`scale_log`] with scale errors `truth` through the causal filter. Returns the scale
/// estimate at the end and the inclination and heading RMS (°) over the last 100 s.
fn scale_in_rotation<T: Real>(scale_init: f64, truth: Vector3<f64>) -> (Vector3<f64>, f64, f64) {
    let (samples, q) = scale_log::<T>(truth);
    let settings = EkfSettings {
        gyro_scale_init: scale_init,
        ..EkfSettings::default()
    };
    let mut f = Ekf::<T>::new(settings);
    let (mut si, mut sh, mut n) = (0.0, 0.0, 0);
    for (k, (x, qt)) in samples.iter().zip(&q).enumerate() {
        let e = f.update(x);
        if k >= 20_000 {
            let (h, i) = errors(&to64(&e.q), qt);
            sh += h * h;
            si += i * i;
            n += 1;
        }
    }
    let sc = f.gyro_scale().map(|x| x.f64());
    (
        sc,
        (si / n as f64).sqrt().to_degrees(),
        (sh / n as f64).sqrt().to_degrees(),
    )
}

#[test]
fn learns_the_gyro_scale() {
    let truth = Vector3::new(0.008, -0.005, 0.004);
    for (name, (sc, incl, head), (_, incl0, head0)) in [
        (
            "f64",
            scale_in_rotation::<f64>(0.003, truth),
            scale_in_rotation::<f64>(0.0, truth),
        ),
        (
            "f32",
            scale_in_rotation::<f32>(0.003, truth),
            scale_in_rotation::<f32>(0.0, truth),
        ),
    ] {
        std::println!(
            "{name}: scale estimate {:.3} / {:.3} / {:.3} % (true 0.8 / -0.5 / 0.4), \
             inclination {incl:.3}° heading {head:.3}° (without the estimate {incl0:.3}°, \
             {head0:.3}°)",
            sc.x * 100.0,
            sc.y * 100.0,
            sc.z * 100.0
        );
        let err = sc - truth;
        assert!(err.amax() < 1e-3, "{name}: scale error {err:?}");
        assert!(incl < 0.5 * incl0, "{name}: {incl} {incl0}");
        assert!(head < 0.5 * head0, "{name}: {head} {head0}");
    }
}

/// A scale error ten times the prior (3 % on every axis, a gyro without factory trim): in five
/// minutes the estimate moves 80 % of the way on x and z, half of it on y (measured 2.43 /
/// −1.44 / 2.53 %), stays bounded, and the attitude is far better than without it (inclination
/// 1.4° against 13°, heading 1.1° against 6.9°).
#[test]
fn a_large_gyro_scale_error_is_tracked_not_diverged() {
    let truth = Vector3::new(0.03, -0.03, 0.03);
    let (sc, incl, head) = scale_in_rotation::<f64>(0.003, truth);
    let (_, incl0, head0) = scale_in_rotation::<f64>(0.0, truth);
    std::println!(
        "3 % scale errors: estimate {:.2} / {:.2} / {:.2} %, inclination {incl:.3}° heading \
         {head:.3}° (without the estimate {incl0:.3}°, {head0:.3}°)",
        sc.x * 100.0,
        sc.y * 100.0,
        sc.z * 100.0
    );
    for k in 0..3 {
        assert!(
            sc[k] * truth[k] > 0.0 && sc[k].abs() > 0.4 * truth[k].abs(),
            "{sc:?}"
        );
        assert!(sc[k].abs() < 0.1, "{sc:?}");
    }
    assert!(incl.is_finite() && incl < 0.25 * incl0, "{incl} {incl0}");
    assert!(head.is_finite() && head < 0.25 * head0, "{head} {head0}");
}

/// Fast rotation about the vertical (200 °/s) with a magnetometer that is 12 ms late: the
/// heading is off by up to ≈ 2.8° without compensation; `mag_delay_s` removes the offset.
/// Returns the RMS heading error (°) over the last 20 s of 100 s.
/// `delay`: `Some(d)` fixes the compensation at `d`, `None` estimates it online (the default).
/// Also returns the delay in use at the end, s.
fn delayed_magnetometer(delay: Option<f64>) -> (f64, f64) {
    let dt = 0.004;
    let delay_steps = 3; // 12 ms
    let mut sim = Sim::new(21, dt);
    sim.gyr_noise = 0.01f64.to_radians();
    sim.acc_noise = 0.002;
    sim.mag_noise = 0.2;
    sim.q = UnitQuaternion::from_euler_angles(0.2, -0.1, 0.3);
    let settings = EkfSettings {
        mag_delay_s: delay.unwrap_or(f64::NAN),
        ..EkfSettings::default()
    };
    let mut f = Ekf::<f64>::new(settings);
    let mut past_mag = std::collections::VecDeque::new();
    let (mut sum2, mut n) = (0.0, 0);
    for k in 0..25_000 {
        // Body rate with a large vertical component that turns back and forth (a steady rate
        // would make the delay a constant heading offset, indistinguishable from a heading
        // error) and a slow wobble.
        let t = k as f64 * dt;
        let w = Vector3::new(
            0.3 * (0.5 * t).sin(),
            0.3 * (0.7 * t).cos(),
            4.0 * (0.25 * t).sin(),
        );
        let mut s = sim.step::<f64>(w, Vector3::zeros(), Vector3::zeros());
        past_mag.push_back(s.mag);
        s.mag = if past_mag.len() > delay_steps {
            past_mag.pop_front().flatten()
        } else {
            None
        };
        let e = f.update(&s);
        if k >= 20_000 {
            sum2 += errors(&e.q, &sim.q).0.powi(2);
            n += 1;
        }
    }
    ((sum2 / n as f64).sqrt().to_degrees(), f.mag_delay_s())
}

#[test]
fn magnetometer_delay_is_compensated() {
    let (late, _) = delayed_magnetometer(Some(0.0));
    let (fixed, _) = delayed_magnetometer(Some(0.012));
    let (online, d) = delayed_magnetometer(None);
    std::println!(
        "up to 230 °/s with a 12 ms late magnetometer: heading RMS {late:.3}° uncompensated, \
         {fixed:.3}° with the true delay, {online:.3}° with the online estimate ({:.2} ms)",
        d * 1e3
    );
    assert!(late > 1.0, "{late}");
    assert!(fixed < 0.3, "{fixed}");
    // The online estimate starts after one window (15 s) and has converged by 80 s, where
    // the score starts.
    assert!((d - 0.012).abs() < 0.002, "online delay {d}");
    assert!(online < 0.5, "{online}");
}

/// Issue 9, item 4: one absurd accelerometer sample (1e6 m/s²) and one absurd magnetometer
/// sample (1e4 × the field) in a minute of slow rotation must not reach any state.
#[test]
fn single_sample_glitches_are_gated() {
    let dt = 0.01;
    let run = |glitch: bool| {
        let mut sim = Sim::new(5, dt);
        sim.gyr_noise = 0.01f64.to_radians();
        sim.acc_noise = 0.002;
        sim.mag_noise = 0.2;
        let mut f = Ekf::<f64>::new(EkfSettings::default());
        let mut worst: f64 = 0.0;
        for k in 0..6000 {
            let t = k as f64 * dt;
            let w = Vector3::new(0.2 * (0.3 * t).sin(), 0.1, 0.2 * (0.2 * t).cos());
            let mut s = sim.step::<f64>(w, Vector3::zeros(), Vector3::zeros());
            if glitch && k == 2000 {
                s.acc = Vector3::new(1e6, 0.0, 0.0);
            }
            if glitch && k == 3000 {
                s.mag = s.mag.map(|m| m * 1e4);
            }
            let e = f.update(&s);
            if k > 1000 {
                let (h, i) = errors(&e.q, &sim.q);
                worst = worst.max(h.max(i));
            }
        }
        worst.to_degrees()
    };
    let clean = run(false);
    let glitched = run(true);
    std::println!(
        "worst error after the first 10 s: clean {clean:.3}°, with glitches {glitched:.3}°"
    );
    assert!(glitched < clean + 0.2, "{glitched} vs {clean}");
}

/// A log that starts in fast motion (up to 300 °/s about a wandering axis, linear
/// acceleration): the first accelerometer sample is not gravity, so the initial tilt is wrong
/// by degrees. The start-up must correct the attitude without teaching the bias tens of °/s
/// (which once cost a BROAD trial cut mid-motion 17° and a simulated one 64°; see also the
/// orient-bench test `broad_mid_motion_start`).
const ACC: f64 = 0.5;

#[test]
fn starts_in_fast_motion() {
    for seed in 0..4u64 {
        let dt = 1.0 / 285.7;
        let mut sim = Sim::new(40 + seed, dt);
        let mut rng = Rng::new(60 + seed);
        sim.q = UnitQuaternion::from_scaled_axis(rng.vec3(1.5));
        sim.gyr_noise = 0.01f64.to_radians();
        sim.acc_noise = 0.002;
        sim.mag_noise = 0.1;
        let mut f = Ekf::<f64>::new(EkfSettings::default());
        let (mut worst_bias, mut sum2, mut n) = (0.0f64, 0.0, 0);
        for k in 0..(20.0 / dt) as usize {
            let t = k as f64 * dt;
            let w = Vector3::new(
                3.0 * (1.1 * t + seed as f64).sin(),
                2.5 * (0.7 * t).cos(),
                4.0 * (0.5 * t + 1.0).sin(),
            );
            let a = Vector3::new((2.0 * t).sin(), (1.3 * t).cos(), 0.5 * (3.0 * t).sin()) * ACC;
            let e = f.update(&sim.step::<f64>(w, a, Vector3::zeros()));
            worst_bias = worst_bias.max(f.gyro_bias().norm().to_degrees());
            if t >= 10.0 {
                let (h, i) = errors(&e.q, &sim.q);
                sum2 += h * h + i * i;
                n += 1;
            }
        }
        let rms = (sum2 / n as f64).sqrt().to_degrees();
        std::println!(
            "seed {seed}: start at up to 300 °/s with {ACC} m/s²: attitude RMS over 10-20 s \
             {rms:.2}°, largest bias estimate {worst_bias:.2} °/s"
        );
        // The bias transient is not removed (a start in motion leaves it unobservable for
        // a while; it decays once the tilt has converged): bounded, and the attitude right.
        assert!(worst_bias < 10.0, "seed {seed}: bias {worst_bias} °/s");
        assert!(rms < 3.0, "seed {seed}: attitude RMS {rms}°");
    }
}

/// One corrupted gyro sample (1000 rad/s on one axis, far beyond the 2000 °/s range) in slow
/// motion: it is a glitch, not a saturation, so the axis keeps its previous rate. It once
/// turned the attitude by 200° and took 45 s to recover.
#[test]
fn a_gyro_glitch_does_not_turn_the_attitude() {
    let dt = 1.0 / 285.7;
    let mut sim = Sim::new(77, dt);
    sim.gyr_noise = 0.01f64.to_radians();
    sim.acc_noise = 0.002;
    sim.mag_noise = 0.1;
    let mut f = Ekf::<f64>::new(EkfSettings::default());
    let mut worst = 0.0f64;
    let mut flagged = false;
    for k in 0..(20.0 / dt) as usize {
        let t = k as f64 * dt;
        let w = Vector3::new(0.3 * (0.7 * t).sin(), 0.2, 0.5 * (0.3 * t).cos());
        let mut s = sim.step::<f64>(w, Vector3::zeros(), Vector3::zeros());
        if k == 2000 {
            s.gyr.x = 1000.0;
        }
        let e = f.update(&s);
        flagged |= e.flags.gyro_saturated;
        if k > 2000 {
            let (h, i) = errors(&e.q, &sim.q);
            worst = worst.max((h * h + i * i).sqrt().to_degrees());
        }
    }
    std::println!("one 1000 rad/s gyro glitch: worst attitude error afterwards {worst:.3}°");
    assert!(flagged);
    assert!(worst < 1.0, "{worst}");
}

#[test]
fn abs_angle_matches_atan2() {
    let mut worst: f64 = 0.0;
    for k in 0..3600 {
        let a = (k as f64 * 0.1 - 180.0).to_radians();
        for r in [1e-3, 1.0, 47.0] {
            let (y, x) = (r * a.sin(), r * a.cos());
            worst = worst.max((abs_angle(y, x) - y.atan2(x).abs()).abs());
        }
    }
    assert!(worst < 0.005, "{worst}");
    assert_eq!(abs_angle(0.0f64, 0.0), 0.0);
}

#[test]
fn asin_poly_matches_asin() {
    let mut worst: f64 = 0.0;
    for k in -10_000..=10_000 {
        let x = k as f64 / 10_000.0;
        worst = worst.max((asin_poly(x) - x.asin()).abs());
    }
    assert!(worst < 5e-8, "{worst}");
    // Out of range (rounding) clamps to ±π/2 like the clamped library call did.
    assert!((asin_poly(1.0 + 1e-12) - core::f64::consts::FRAC_PI_2).abs() < 5e-8);
}

#[test]
fn atan2_small_matches_atan2_everywhere() {
    let mut worst: f64 = 0.0;
    for k in 0..36_000 {
        let a = (k as f64 * 0.01 - 180.0).to_radians();
        for r in [1e-6, 1.0, 47.0] {
            let (y, x) = (r * a.sin(), r * a.cos());
            worst = worst.max((atan2_small(y, x) - y.atan2(x)).abs());
        }
    }
    assert!(worst < 1e-11, "{worst}");
    assert_eq!(atan2_small(0.0f64, -1.0), core::f64::consts::PI);
}

#[test]
fn rotate_small_matches_the_exact_rotation() {
    let mut rng = Rng::new(7);
    for scale in [1e-7, 1e-4, 9e-4, 2e-3, 0.5] {
        for _ in 0..200 {
            let th = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * scale;
            let v = Vector3::new(rng.normal(), rng.normal(), rng.normal());
            let exact = UnitQuaternion::from_scaled_axis(th) * v;
            let err = (rotate_small(&th, &v) - exact).norm() / v.norm();
            assert!(err < 2e-10, "scale {scale}: {err}");
        }
    }
}

/// A random symmetric positive definite 6×6 matrix (`L Lᵀ`, `L` lower triangular with a
/// dominant diagonal).
fn random_spd(rng: &mut Rng) -> Mat6<f64> {
    let mut l = Mat6::zeros();
    for i in 0..6 {
        for j in 0..=i {
            l[(i, j)] = rng.normal() * 0.1;
        }
        l[(i, i)] += 0.5;
    }
    l * l.transpose()
}

/// The closed-form tilt update (`P − c ∘ A`, see `update_tilt`) against the textbook Joseph
/// form with the explicit gain `K' = D K`, for optimal and reduced bias gains.
#[test]
fn tilt_update_equals_the_joseph_form() {
    let mut rng = Rng::new(11);
    for beta in [1.0, 0.3, 0.0] {
        let mut f = Ekf::<f64>::new(EkfSettings::default());
        f.cov = random_spd(&mut rng);
        f.lag_j = Matrix3::from_fn(|_, _| rng.normal() * 0.3);
        let p0 = f.cov;
        let s = f.p.up_s;
        let j = f.lag_j;
        let mut h = SMatrix::<f64, 2, 6>::zeros();
        h[(0, 1)] = -s;
        h[(1, 0)] = s;
        for c in 0..3 {
            h[(0, 3 + c)] = -s * j[(1, c)];
            h[(1, 3 + c)] = s * j[(0, c)];
        }
        let var = 0.01;
        let sm = h * p0 * h.transpose() + SMatrix::<f64, 2, 2>::identity() * var;
        let mut k = p0 * h.transpose() * sm.try_inverse().unwrap();
        for i in 3..6 {
            k[(i, 0)] *= beta;
            k[(i, 1)] *= beta;
        }
        let ikh = Mat6::identity() - k * h;
        let joseph = ikh * p0 * ikh.transpose() + k * k.transpose() * var;
        let r = Vector2::new(0.02, -0.01);
        let dx_ref = k * r;
        f.update_tilt(&r, var, beta);
        assert!((f.cov - joseph).norm() < 1e-12, "beta {beta}");
        assert!((f.pending - dx_ref).norm() < 1e-12, "beta {beta}");
        assert_eq!(f.cov, f.cov.transpose());
    }
}

/// The sequential scalar form of the rest update against `K = P Hᵀ S⁻¹`, `P − K H P`.
#[test]
fn rest_update_equals_the_textbook_form() {
    let mut rng = Rng::new(5);
    let mut f = Ekf::<f64>::new(EkfSettings::default());
    f.cov = random_spd(&mut rng);
    let p0 = f.cov;
    let mut h = SMatrix::<f64, 3, 6>::zeros();
    for i in 0..3 {
        h[(i, 3 + i)] = 1.0;
    }
    let var = 0.02;
    let sm = h * p0 * h.transpose() + Matrix3::identity() * var;
    let k = p0 * h.transpose() * sm.try_inverse().unwrap();
    let r = Vector3::new(0.01, -0.02, 0.005);
    f.update_bias_at_rest(&r, var);
    assert!((f.cov - (p0 - k * h * p0)).norm() < 1e-12);
    assert!((f.pending - k * r).norm() < 1e-12);
    assert_eq!(f.cov, f.cov.transpose());
}

/// The deferred propagation (the transitions of several steps composed, see
/// `DeferredTransition`) against the dense 9×9 `Φ_k P Φ_kᵀ + Q_k` step by step, with and
/// without the scale states: exact (to rounding) without bias noise; with it, off by no more
/// than the dropped `q_b`-terms, a tiny fraction of what the steps added.
#[test]
fn deferred_propagation_equals_the_steps() {
    type M9 = SMatrix<f64, 9, 9>;
    let mut rng = Rng::new(23);
    for (scale_on, q_bias) in [(true, 0.0), (false, 0.0), (true, 1e-9), (false, 1e-9)] {
        let mut l = M9::zeros();
        for i in 0..9 {
            for j in 0..=i {
                l[(i, j)] = rng.normal() * 0.1;
            }
            l[(i, i)] += 0.5;
        }
        let mut p9 = l * l.transpose() * 1e-3;
        if !scale_on {
            for i in 0..9 {
                for j in 6..9 {
                    if i != j {
                        p9[(i, j)] = 0.0;
                        p9[(j, i)] = 0.0;
                    }
                }
            }
        }
        let mut cov: Mat6<f64> = p9.fixed_view::<6, 6>(0, 0).into_owned();
        let mut xs: SMatrix<f64, 6, 3> = p9.fixed_view::<6, 3>(0, 6).into_owned();
        let ss: Matrix3<f64> = p9.fixed_view::<3, 3>(6, 6).into_owned();
        let p_start = p9;
        let mut d = DeferredTransition::<f64>::new();
        let dt = 0.0035;
        let mut q = UnitQuaternion::from_scaled_axis(Vector3::new(0.3, -0.2, 1.0));
        for _ in 0..3 {
            let w = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 3.0;
            let m = q.to_rotation_matrix().into_inner() * dt;
            let n = if scale_on {
                m * Matrix3::from_diagonal(&w)
            } else {
                Matrix3::zeros()
            };
            let q_theta = 1e-7 * (1.0 + w.norm_squared());
            let mut phi = M9::identity();
            phi.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-m));
            phi.fixed_view_mut::<3, 3>(0, 6).copy_from(&(-n));
            let mut qk = M9::zeros();
            for i in 0..3 {
                qk[(i, i)] = q_theta;
                qk[(3 + i, 3 + i)] = q_bias;
            }
            p9 = phi * p9 * phi.transpose() + qk;
            d.m += m;
            d.n += n;
            d.q_theta += q_theta;
            d.q_bias += q_bias;
            d.any = true;
            q *= UnitQuaternion::from_scaled_axis(w * dt);
        }
        Ekf::<f64>::apply_transition(&mut cov, &mut xs, &ss, &d, scale_on);
        let added = (p9 - p_start).norm();
        let mut err = (cov - p9.fixed_view::<6, 6>(0, 0)).norm();
        if scale_on {
            err = err.max((xs - p9.fixed_view::<6, 3>(0, 6)).norm());
        }
        // The dropped terms: `−q_b S_k` in both triangles of P_θb (and `q_b S_k S_kᵀ`, of
        // second order), `‖S_k‖ ≤ √3 Δt (steps after k)`: 0 + 1 + 2 steps.
        let dropped = 2.0 * 3f64.sqrt() * q_bias * dt * 3.0 * 1.01;
        let bound = 1e-15 + dropped;
        assert!(dropped < 1e-5 * added);
        assert!(
            err <= bound,
            "scale {scale_on}, q_b {q_bias}: {err:e} (added {added:e})"
        );
        assert_eq!(cov, cov.transpose());
    }
}

/// Between two propagations (286 Hz: two samples in three) the reported σ adds only the gyro
/// noise to the last propagated covariance: within 0.1 % of the σ of the exact covariance
/// (measured 0.09 % in the first 10 s, while the bias is still uncertain, 0.08 % after)
/// (`covariance()`, propagated to the sample), and the covariance the filter carries after a
/// correction tick is the exact one.
#[test]
fn reported_sigma_between_propagations_is_the_exact_one() {
    let dt = 0.0035;
    let mut sim = Sim::new(9, dt);
    sim.bias = Vector3::new(0.3, -0.2, 0.1).map(f64::to_radians);
    let settings = EkfSettings::default();
    let (ft, fh) = floors(&settings);
    let mut f = Ekf::<f64>::new(settings);
    let (mut worst_start, mut worst): (f64, f64) = (0.0, 0.0);
    let mut deferred = 0;
    for k in 0..20_000 {
        let t = k as f64 * dt;
        let w = Vector3::new(
            1.5 * (0.9 * t).sin(),
            1.2 * (0.6 * t).cos(),
            2.0 * (0.4 * t).sin(),
        );
        let e = f.update(&sim.step::<f64>(w, Vector3::zeros(), Vector3::zeros()));
        let p = f.covariance();
        if f.deferred.any {
            deferred += 1;
        } else {
            assert_eq!(
                p, f.cov,
                "sample {k}: propagated, yet not the carried covariance"
            );
        }
        let st = e.sigma_tilt_heading.unwrap();
        let exact_t = (p[(0, 0)] + p[(1, 1)] + 2.0 * ft).sqrt();
        let exact_h = (p[(2, 2)] + fh).sqrt();
        let dev = (st.x / exact_t - 1.0)
            .abs()
            .max((st.y / exact_h - 1.0).abs());
        if k < 3000 {
            worst_start = worst_start.max(dev);
        } else {
            worst = worst.max(dev);
        }
    }
    std::println!(
        "{deferred} deferred samples, worst relative σ difference {worst_start:e} in the first \
         10 s (the bias still uncertain), {worst:e} after"
    );
    assert!(deferred > 10_000, "{deferred}");
    assert!(worst_start.max(worst) < 2e-3, "{worst_start} {worst}");
}

/// `sigma_rpy` against the Euler angles' own Jacobian, taken numerically: for an earth-frame
/// attitude error `δθ` (`q' = Exp(δθ) q`, the filter's convention) the roll, pitch and yaw
/// move by `J δθ`, so their variances are the diagonal of `J C Jᵀ`. Hand-checked case first:
/// level and facing north, the angles are the earth-frame axes (σ = √diag C).
#[test]
fn sigma_rpy_is_the_euler_jacobian_of_the_earth_frame_covariance() {
    use orient_core::attitude::Euler;
    let c = Matrix3::new(4e-4, 1e-4, -5e-5, 1e-4, 9e-4, 2e-4, -5e-5, 2e-4, 2.5e-3);
    let level = sigma_rpy(&Matrix3::identity(), &c);
    for (k, v) in [4e-4f64, 9e-4, 2.5e-3].iter().enumerate() {
        assert!((level[k] - v.sqrt()).abs() < 1e-15, "level: {level:?}");
    }
    for (yaw, pitch, roll) in [
        (30.0, 40.0, -20.0),
        (-150.0, -75.0, 120.0),
        (95.0, 10.0, 170.0),
    ] {
        let e = Euler::from_degrees(yaw, pitch, roll);
        let q: UnitQuaternion<f64> = e.to_quaternion();
        let angles = |q: &UnitQuaternion<f64>| {
            let e = Euler::from_quaternion(q);
            Vector3::new(e.roll, e.pitch, e.yaw)
        };
        let h = 1e-6;
        let mut j = Matrix3::zeros();
        for a in 0..3 {
            let mut d = Vector3::zeros();
            d[a] = h;
            let plus = angles(&(UnitQuaternion::from_scaled_axis(d) * q));
            let minus = angles(&(UnitQuaternion::from_scaled_axis(-d) * q));
            j.set_column(a, &((plus - minus).map(wrap_pi) / (2.0 * h)));
        }
        let want = (j * c * j.transpose()).diagonal().map(f64::sqrt);
        let got = sigma_rpy(&q.to_rotation_matrix().into_inner(), &c);
        assert!(
            (got - want).abs().max() < 1e-8,
            "yaw {yaw} pitch {pitch} roll {roll}: {got:?} against {want:?}"
        );
    }
}

/// The rotation matrix the filter keeps (`rot`: the next step's transition, the low-pass
/// input, the estimate) is that of its attitude after every step, bit for bit, whichever path
/// the step took (ticks with corrections, steps between them, a rest, a time gap, a rejected
/// sample), at 286 Hz with the field every third sample and at 100 Hz, for the causal filter
/// and the smoother's forward pass (whose heading corrections fall between the ticks).
#[test]
fn kept_rotation_is_the_attitudes_after_every_step() {
    let runs = [(1.0 / 286.0, 3), (0.01, 1)];
    for ((dt, mag_every), smoothing) in runs.iter().flat_map(|r| [(*r, false), (*r, true)]) {
        let mut sim = Sim::new(11, dt);
        sim.gyr_noise = 0.01f64.to_radians();
        sim.acc_noise = 0.002;
        sim.mag_noise = 0.2;
        sim.bias = Vector3::new(0.2, -0.1, 0.15).map(f64::to_radians);
        let mut f = if smoothing {
            Ekf::<f32>::for_smoothing(EkfSettings::default())
        } else {
            Ekf::<f32>::new(EkfSettings::default())
        };
        let n = (40.0 / dt) as usize;
        for k in 0..n {
            let t = k as f64 * dt;
            // Turns, a rest from 15 to 25 s, a gap at 30 s.
            let w = if (15.0..25.0).contains(&t) {
                Vector3::zeros()
            } else {
                Vector3::new(
                    (0.9 * t).sin(),
                    0.8 * (0.6 * t).cos(),
                    1.2 * (0.4 * t).sin(),
                )
            };
            if (30.0..30.5).contains(&t) {
                sim.step::<f32>(w, Vector3::zeros(), Vector3::zeros());
                continue;
            }
            let mut s = sim.step::<f32>(w, Vector3::zeros(), Vector3::zeros());
            if k % mag_every != 0 {
                s.mag = None;
            }
            if k == n / 2 {
                s.gyr.x = f32::NAN;
            }
            f.update(&s);
            assert!(!f.rot_stale, "step {k}");
            assert_eq!(f.rot, f.q.to_rotation_matrix().into_inner(), "step {k}");
        }
        assert!(f.is_initialised());
    }
}

/// The start cases below: 100 Hz, a consumer gyro and accelerometer, a field heading that
/// wanders by 0.3 °/√Hz, and the default filter with the start window `window_s`.
fn start_case(window_s: f64, seed: u64) -> (f64, Sim, Ekf<f64>) {
    let dt = 0.01;
    let mut sim = Sim::new(seed, dt);
    sim.gyr_noise = 0.01f64.to_radians();
    sim.acc_noise = 0.002;
    sim.mag_noise = 0.1;
    sim.heading_noise = 0.3f64.to_radians();
    let f = Ekf::<f64>::new(EkfSettings {
        mag_start_window_s: window_s,
        ..EkfSettings::default()
    });
    (dt, sim, f)
}

/// A turning sensor whose first 6.5 s see a field rotated by 20° and 13 % weaker (within the
/// detector's bounds: it becomes the confirmed reference), followed by the true field, 15 %
/// stronger than that reference and therefore judged disturbed until it has been stable for
/// `mag_new_time_s`. Returns the mean heading error (°) over 12–25 s and the share of the
/// field samples of 7–12 s and of 13–25 s flagged as disturbed (skipped).
fn disturbed_start(window_s: f64, seed: u64) -> (f64, f64, f64) {
    let (dt, mut sim, mut f) = start_case(window_s, seed);
    let truth = sim.field;
    let rz = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 20f64.to_radians());
    let (mut err, mut n) = (0.0, 0);
    let (mut in_window, mut nw, mut after, mut na) = (0, 0, 0, 0);
    for k in 0..2500 {
        let t = k as f64 * dt;
        sim.field = if t < 6.5 { rz * truth * 0.87 } else { truth };
        let w = Vector3::new(0.3 * (0.5 * t).sin(), 0.2 * (0.3 * t).cos(), 0.4);
        let s = sim.step::<f64>(w, Vector3::zeros(), Vector3::zeros());
        let e = f.update(&s);
        let d = usize::from(e.flags.mag_disturbed);
        if (7.0..12.0).contains(&t) {
            in_window += d;
            nw += 1;
        }
        if (13.0..25.0).contains(&t) {
            after += d;
            na += 1;
        }
        if t >= 12.0 {
            err += errors(&e.q, &sim.q).0.to_degrees();
            n += 1;
        }
    }
    (
        err / n as f64,
        in_window as f64 / nw as f64,
        after as f64 / na as f64,
    )
}

#[test]
fn the_start_window_averages_a_wrong_start_field_with_the_later_ones() {
    for seed in 1..4 {
        let (off, off_w, off_a) = disturbed_start(0.0, seed);
        let (on, on_w, on_a) = disturbed_start(12.0, seed);
        std::println!(
            "seed {seed}: heading error {off:.2}° without the start window, {on:.2}° with it; \
             flagged disturbed in 7–12 s {off_w:.2} / {on_w:.2}, in 13–25 s {off_a:.2} / {on_a:.2}"
        );
        // Without the window the start field holds the heading 20° off; with it, the true
        // field of the window is averaged in (weighted down by the wander its jump causes).
        assert!(off > 18.5, "{off}");
        assert!(on < 0.9 * off, "{on} against {off}");
        // Inside the window every field is used; after it the detector rejects as before.
        assert!(off_w > 0.99 && on_w == 0.0, "{off_w} {on_w}");
        assert!(off_a > 0.99 && on_a > 0.99, "{off_a} {on_a}");
    }
}

/// Heading error (RMS and worst, °) over `until + 30 s` … 120 s of a turning sensor that
/// starts at a magnet (`magnet` µT in the sensor frame, so the field turns with the sensor)
/// which is taken away at `until`.
fn start_at_a_magnet(window_s: f64, seed: u64, until: f64, magnet: Vector3<f64>) -> (f64, f64) {
    let (dt, mut sim, mut f) = start_case(window_s, seed);
    let (mut sum, mut n, mut worst) = (0.0, 0, 0.0f64);
    for k in 0..12000 {
        let t = k as f64 * dt;
        let w = Vector3::new(0.3 * (0.5 * t).sin(), 0.2 * (0.3 * t).cos(), 0.4);
        let dist = if t < until { magnet } else { Vector3::zeros() };
        let s = sim.step::<f64>(w, Vector3::zeros(), dist);
        let e = f.update(&s);
        if t > until + 30.0 {
            let h = errors(&e.q, &sim.q).0.to_degrees();
            sum += h * h;
            n += 1;
            worst = worst.max(h);
        }
    }
    ((sum / n as f64).sqrt(), worst)
}

#[test]
fn a_start_at_a_magnet_does_not_lock_the_field_out() {
    // The start field becomes the reference. A strong one (the −150 µT magnet: more than
    // four times the earth field) used to make the real field a "glitch" for ever (heading
    // 160° off to the end); with a weaker one the new reference came, but the wander measured
    // on the magnet's turning field hid the heading error from the innovation gate (3–6° RMS,
    // 9–17° worst, half a minute later).
    let magnets = [
        (8.0, Vector3::new(30.0, -20.0, 10.0)),
        (8.0, Vector3::new(80.0, -40.0, 120.0)),
        (20.0, Vector3::new(-150.0, 60.0, 20.0)),
        (4.0, Vector3::new(10.0, 15.0, 0.0)),
    ];
    for (until, m) in magnets {
        for seed in 1..3 {
            for window in [0.0, EkfSettings::default().mag_start_window_s] {
                let (rms, worst) = start_at_a_magnet(window, seed, until, m);
                std::println!(
                    "magnet {:?} µT until {until} s, seed {seed}, start window {window} s: \
                     heading {rms:.2}° RMS, {worst:.2}° worst",
                    m.as_slice()
                );
                // Measured: 0.03–0.10° RMS (0.32° worst) without the window, 0.04–0.34°
                // (0.87° worst) with it.
                assert!(rms < 1.0 && worst < 3.0, "{rms} {worst}");
            }
        }
    }
}

/// Share of samples (after 30 s) whose heading error is within 3 reported σ, and the mean
/// reported heading σ (°), over 5 min of a turning sensor walking through places whose field
/// points a few degrees away from north (a new deflection, uniform in ±`spread_deg`, every
/// `place` samples; norm and dip unchanged, so every field is accepted).
fn deflected_places(window_s: f64, seed: u64, spread_deg: f64, place: usize) -> (f64, f64) {
    let (dt, mut sim, _) = start_case(12.0, seed);
    let mut f = Ekf::<f64>::new(EkfSettings {
        heading_floor_window_s: window_s,
        ..EkfSettings::default()
    });
    let truth = sim.field;
    let mut rng = Rng::new(seed + 100);
    let mut defl = 0.0;
    let (mut inside, mut n, mut sig) = (0, 0, 0.0);
    for k in 0..30000 {
        let t = k as f64 * dt;
        if k % place == 0 {
            defl = (2.0 * rng.uniform() - 1.0) * spread_deg.to_radians();
        }
        sim.field = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), defl) * truth;
        let w = Vector3::new(0.3 * (0.5 * t).sin(), 0.2 * (0.3 * t).cos(), 0.4);
        let s = sim.step::<f64>(w, Vector3::zeros(), Vector3::zeros());
        let e = f.update(&s);
        if t >= 30.0 {
            let h = errors(&e.q, &sim.q).0;
            let sh = e.sigma_tilt_heading.unwrap().y;
            inside += usize::from(h <= 3.0 * sh);
            sig += sh.to_degrees();
            n += 1;
        }
    }
    (inside as f64 / n as f64, sig / n as f64)
}

#[test]
fn the_heading_sigma_covers_the_deflection_of_the_fields_it_followed() {
    for seed in 1..4 {
        // A place every 20 s, deflected by up to ±15°.
        let (fixed, fixed_sig) = deflected_places(0.0, seed, 15.0, 2000);
        let (measured, measured_sig) = deflected_places(60.0, seed, 15.0, 2000);
        let (clean, clean_sig) = deflected_places(60.0, seed, 0.0, 2000);
        std::println!(
            "seed {seed}: deflections ±15°: within 3σ {:.1} % (σ {fixed_sig:.2}°) with the fixed \
             floor, {:.1} % (σ {measured_sig:.2}°) with the measured one; no deflection: \
             {:.1} % (σ {clean_sig:.2}°)",
            100.0 * fixed,
            100.0 * measured,
            100.0 * clean
        );
        // Measured (seeds 1–3): 75.5 / 55.0 / 38.1 % with the fixed floor, 100 / 100 / 87.3 %
        // with the measured one (its 60-s window has seen only a few places at first).
        assert!(measured > 0.85, "{measured}");
        assert!(measured > fixed + 0.2, "{measured} {fixed}");
        // Without deflections the measured floor stays near the fixed one (2°).
        assert!(clean > 0.99 && clean_sig < 2.5, "{clean} {clean_sig}");
    }
}
