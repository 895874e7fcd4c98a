//! Trajectories: the true motion of the sensor.
//!
//! A [`Trajectory`] gives, at any time `t`, the true attitude (sensor-to-earth), the body
//! angular rate and the earth-frame kinematic acceleration (plus velocity and position). Every
//! trajectory here derives its rate and acceleration analytically from the attitude and position
//! (or, for [`random::RandomMotion`], integrates an analytic rate with a high-order scheme), so
//! that the attitude is the integral of the rate and the acceleration the second derivative of
//! the position.
//!
//! Attitudes are relative to the configured earth frame: the identity is "level" in that frame
//! (sensor axes along the earth axes). Only the [`vehicle`] needs to know which way is up.
//!
//! | module | motion |
//! |---|---|
//! | [`poses`] | static poses with hold times and smooth rotations between them |
//! | [`multipose`] | calibration sequences: N poses over the sphere, Ferraris 6-position + 3 turns |
//! | [`rotations`] | constant-rate rotations about each body axis |
//! | [`random`] | random smooth 3-D motion with band-limited angular rate and acceleration |
//! | [`vehicle`] | a car that accelerates, cruises and makes coordinated turns |
//! | [`gait`] | a pedestrian walking or running, the sensor in a pocket or a swinging hand |
//! | [`segmented`] | the piecewise single-axis rotations the first three are made of |

pub mod gait;
pub mod multipose;
pub mod poses;
pub mod random;
pub mod rotations;
pub mod segmented;
pub mod vehicle;

use nalgebra::{UnitQuaternion, Vector3};

/// The true kinematic state of the sensor at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionState {
    /// Attitude, sensor-to-earth (`v_earth = q * v_sensor`).
    pub q: UnitQuaternion<f64>,
    /// Angular rate of the sensor relative to the earth frame, in the sensor frame, rad/s.
    pub rate_rad_s: Vector3<f64>,
    /// Kinematic acceleration in the earth frame (second derivative of the position), m/s².
    pub accel_m_s2: Vector3<f64>,
    /// Velocity in the earth frame, m/s.
    pub vel_m_s: Vector3<f64>,
    /// Position in the earth frame relative to the start, m.
    pub pos_m: Vector3<f64>,
}

impl MotionState {
    /// A sensor at rest at the origin with attitude `q`.
    pub fn at_rest(q: UnitQuaternion<f64>) -> Self {
        Self {
            q,
            rate_rad_s: Vector3::zeros(),
            accel_m_s2: Vector3::zeros(),
            vel_m_s: Vector3::zeros(),
            pos_m: Vector3::zeros(),
        }
    }
}

/// A true motion of the sensor, defined for `t ∈ [0, duration_s]` (and extended beyond by
/// continuing the final motion).
///
/// Implement it for custom motions and pass them to
/// [`Simulation::with_trajectory`](crate::simulation::Simulation::with_trajectory).
pub trait Trajectory: Send + Sync {
    /// Natural length of the motion, s.
    fn duration_s(&self) -> f64;
    /// The true state at time `t_s`.
    fn state(&self, t_s: f64) -> MotionState;
}

/// The position as the integral of a smooth velocity `v(t)`: 5-point Gauss–Legendre quadrature
/// (exact for polynomials of degree 9; Abramowitz & Stegun 25.4.30) between checkpoints
/// 0.1 s apart, so a query integrates at most 0.1 s from the nearest stored position.
#[derive(Clone, Debug, Default)]
pub(crate) struct PathIntegral {
    checkpoints: Vec<Vector3<f64>>,
}

/// Gauss–Legendre nodes and weights on [−1, 1] (Abramowitz & Stegun 25.4.30).
const GL5: [(f64, f64); 5] = [
    (0.0, 0.568_888_888_888_888_9),
    (-0.538_469_310_105_683, 0.478_628_670_499_366_5),
    (0.538_469_310_105_683, 0.478_628_670_499_366_5),
    (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
    (0.906_179_845_938_664, 0.236_926_885_056_189_1),
];

impl PathIntegral {
    const STEP_S: f64 = 0.1;

    /// Stores the positions (from the origin at t = 0) every 0.1 s up to `duration_s`.
    pub(crate) fn new(duration_s: f64, vel: impl Fn(f64) -> Vector3<f64>) -> Self {
        let n = (duration_s / Self::STEP_S).ceil() as usize + 1;
        let mut p = Vector3::zeros();
        let mut checkpoints = Vec::with_capacity(n + 1);
        checkpoints.push(p);
        for i in 0..n {
            let t0 = i as f64 * Self::STEP_S;
            p += Self::integral(t0, t0 + Self::STEP_S, &vel);
            checkpoints.push(p);
        }
        Self { checkpoints }
    }

    fn integral(a: f64, b: f64, vel: &impl Fn(f64) -> Vector3<f64>) -> Vector3<f64> {
        let (m, h) = (0.5 * (a + b), 0.5 * (b - a));
        GL5.iter()
            .map(|&(x, w)| vel(m + h * x) * w)
            .sum::<Vector3<f64>>()
            * h
    }

    /// The position at `t_s ≥ 0` for the same velocity the checkpoints were built with.
    pub(crate) fn position(&self, t_s: f64, vel: impl Fn(f64) -> Vector3<f64>) -> Vector3<f64> {
        let i = ((t_s / Self::STEP_S).floor() as usize).min(self.checkpoints.len() - 1);
        self.checkpoints[i] + Self::integral(i as f64 * Self::STEP_S, t_s, &vel)
    }
}

impl<T: Trajectory + ?Sized> Trajectory for Box<T> {
    fn duration_s(&self) -> f64 {
        (**self).duration_s()
    }
    fn state(&self, t_s: f64) -> MotionState {
        (**self).state(t_s)
    }
}

#[cfg(test)]
pub(crate) mod test_util {
    use super::*;
    use orient_core::attitude::{angle_between, integrate_body_rate};

    /// Integrates the trajectory's body rate (midpoint rate, exact exponential per step) and
    /// returns the largest angle between the integrated and the true attitude, rad.
    pub fn max_integration_error(tr: &dyn Trajectory, dt: f64) -> f64 {
        let n = (tr.duration_s() / dt).ceil() as usize;
        let mut q = tr.state(0.0).q;
        let mut worst: f64 = 0.0;
        for k in 0..n {
            let t = k as f64 * dt;
            let w = tr.state(t + 0.5 * dt).rate_rad_s;
            q = integrate_body_rate(&q, &w, dt);
            worst = worst.max(angle_between(&q, &tr.state(t + dt).q));
        }
        worst
    }

    /// Largest mismatch between central differences of position/velocity and the reported
    /// velocity/acceleration.
    pub fn max_translation_mismatch(tr: &dyn Trajectory) -> (f64, f64) {
        let h = 1e-4;
        let (mut ev, mut ea): (f64, f64) = (0.0, 0.0);
        let mut t = 0.0123;
        while t < tr.duration_s() {
            let a = tr.state(t - h);
            let b = tr.state(t + h);
            let m = tr.state(t);
            ev = ev.max(((b.pos_m - a.pos_m) / (2.0 * h) - m.vel_m_s).norm());
            ea = ea.max(((b.vel_m_s - a.vel_m_s) / (2.0 * h) - m.accel_m_s2).norm());
            t += 0.0917;
        }
        (ev, ea)
    }
}
