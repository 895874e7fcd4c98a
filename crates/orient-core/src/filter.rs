//! The interface every orientation filter implements, and what it reports per sample.

use crate::frame::EarthFrame;
use crate::{ImuSample, Real};
use nalgebra::{UnitQuaternion, Vector2, Vector3};

/// Diagnostic flags of one filter step. A filter that does not detect a condition leaves its
/// flag `false`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FilterFlags {
    /// The filter has an attitude (after initialisation from the first usable samples).
    pub initialised: bool,
    /// The sensor was detected at rest.
    pub rest: bool,
    /// The accelerometer update was skipped or de-weighted because the measurement was too far
    /// from gravity (sustained acceleration, vibration, impact).
    pub acc_rejected: bool,
    /// The magnetometer update was skipped because the field was judged disturbed.
    pub mag_disturbed: bool,
    /// The time step was a gap (too long, zero or negative) and was handled specially.
    pub time_gap: bool,
    /// A gyro axis was at or beyond its measurement range.
    pub gyro_saturated: bool,
    /// The sample was unusable (NaN, infinite) and was skipped entirely.
    pub sample_rejected: bool,
}

/// The estimate after one filter step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate<T: Real> {
    /// Sensor-to-earth attitude in [`Estimate::frame`].
    pub q: UnitQuaternion<T>,
    /// Earth frame of `q`.
    pub frame: EarthFrame,
    /// 1-σ uncertainty of roll, pitch and yaw (rad), where the filter tracks a covariance.
    pub sigma_rpy: Option<Vector3<T>>,
    /// 1-σ of the inclination and of the heading (rad), where the filter tracks a covariance:
    /// `(√(P_xx + P_yy), √P_zz)` of the earth-frame attitude error. They are the σ of the
    /// BROAD benchmark's inclination and heading errors (rotations about horizontal axes, and
    /// about the vertical, of the earth frame), unlike the roll/pitch/yaw σ, which mix them.
    pub sigma_tilt_heading: Option<Vector2<T>>,
    /// Gyro-bias estimate (rad/s, sensor frame), where the filter estimates one.
    pub gyro_bias: Option<Vector3<T>>,
    /// Gravity-free acceleration in the sensor frame, m/s².
    pub lin_acc_body: Vector3<T>,
    /// Gravity-free acceleration in the earth frame, m/s².
    pub lin_acc_earth: Vector3<T>,
    /// Diagnostic flags.
    pub flags: FilterFlags,
}

/// An orientation filter fed with calibrated samples (rad/s, m/s², any consistent magnetic unit).
///
/// Filters never return NaN: an unusable sample is skipped with
/// [`FilterFlags::sample_rejected`] set and the previous estimate is returned.
pub trait OrientationFilter<T: Real> {
    /// A short name, e.g. `"ekf"`, `"madgwick"`.
    fn name(&self) -> &'static str;
    /// The earth frame the filter's attitude is expressed in.
    fn frame(&self) -> EarthFrame;
    /// Processes one sample and returns the estimate after it. The time step is taken from the
    /// samples' own time stamps (`sample.t_s` minus the previous one).
    fn update(&mut self, sample: &ImuSample<T>) -> Estimate<T>;
    /// Forgets all state; the next sample initialises the filter again.
    fn reset(&mut self);
}
