//! A whole multi-position session in one call: static detection with the threshold search,
//! Tedaldi's accelerometer stage, the gyro's edge refinement of the static intervals, Tedaldi's
//! gyro stage, and the joint maximum-likelihood refinement.
//!
//! Tedaldi, Pretto, Menegatti, "A robust and easy to implement method for IMU calibration
//! without external equipments", ICRA 2014 (stages 1 and 2); the joint refinement is
//! [`crate::joint`]. This is what `orient calibrate imu` runs, so a library user gets the same
//! result as the command line.

use crate::accel_multipos::{
    AccelCalibConfig, AccelCalibration, AccelLogCalibration, calibrate_accel,
    calibrate_accel_from_log,
};
use crate::error::CalibError;
use crate::gyro::{GyroCalibConfig, GyroCalibration, calibrate_gyro_rotations, gyro_bias_at_rest};
use crate::joint::{JointCalibration, JointConfig, JointInput, refine_joint};
use crate::static_detect::{StaticDetectConfig, StaticInterval, refine_with_gyro};
use nalgebra::Vector3;

/// Options of [`calibrate_session`].
#[derive(Clone, Debug, PartialEq)]
pub struct SessionConfig {
    /// Static detection (its `threshold_multiple` is replaced by each of `multiples`;
    /// `init_s` is also the rest period of the gyro bias).
    pub detect: StaticDetectConfig,
    /// Threshold multiples searched ([`calibrate_accel_from_log`]).
    pub multiples: Vec<f64>,
    /// Accelerometer stage.
    pub accel: AccelCalibConfig,
    /// Gyro stage.
    pub gyro: GyroCalibConfig,
    /// Move the interval edges to where the gyro sees the motion start and stop
    /// ([`refine_with_gyro`], by at most one detection window).
    pub refine_edges: bool,
    /// The joint refinement; `None`: Tedaldi's two stages only.
    pub joint: Option<JointConfig>,
}

impl Default for SessionConfig {
    fn default() -> Self {
        Self {
            detect: StaticDetectConfig::default(),
            multiples: (1..=10).map(f64::from).collect(),
            accel: AccelCalibConfig::default(),
            gyro: GyroCalibConfig::default(),
            refine_edges: true,
            joint: Some(JointConfig::default()),
        }
    }
}

/// Result of [`calibrate_session`].
#[derive(Clone, Debug, PartialEq)]
pub struct SessionCalibration {
    /// Tedaldi's accelerometer stage on the accelerometer-detected intervals, with the
    /// threshold search.
    pub detection: AccelLogCalibration,
    /// The static intervals the later stages use (the detected ones with the gyro-refined
    /// edges when `refine_edges`).
    pub intervals: Vec<StaticInterval>,
    /// Tedaldi's accelerometer stage on [`SessionCalibration::intervals`].
    pub accel_tedaldi: AccelCalibration,
    /// Gyro bias (mean of the initial rest), raw.
    pub gyro_bias_rest: Vector3<f64>,
    /// Gyro per-sample noise at rest, raw.
    pub gyro_noise_rest: Vector3<f64>,
    /// Tedaldi's gyro stage (bias from the initial rest).
    pub gyro_tedaldi: GyroCalibration,
    /// The joint refinement, when asked for and successful.
    pub joint: Option<JointCalibration>,
    /// Why the joint refinement failed, if it did (the Tedaldi results stand).
    pub joint_error: Option<CalibError>,
    /// Notes on what was done (edge refinement skipped, …).
    pub notes: Vec<String>,
}

impl SessionCalibration {
    /// The final accelerometer calibration: joint when available, else Tedaldi's.
    pub fn accel(&self) -> &AccelCalibration {
        self.joint
            .as_ref()
            .map_or(&self.accel_tedaldi, |j| &j.accel)
    }
    /// The final gyro calibration: joint when available, else Tedaldi's.
    pub fn gyro(&self) -> &GyroCalibration {
        self.joint.as_ref().map_or(&self.gyro_tedaldi, |j| &j.gyro)
    }
}

/// Calibrates accelerometer and gyro from a multi-position session that starts with
/// `config.detect.init_s` seconds at rest: raw samples, their times and the sampling rate.
pub fn calibrate_session(
    acc_raw: &[Vector3<f64>],
    gyr_raw: &[Vector3<f64>],
    t_s: &[f64],
    rate_hz: f64,
    config: &SessionConfig,
) -> Result<SessionCalibration, CalibError> {
    if gyr_raw.len() != acc_raw.len() || t_s.len() != acc_raw.len() {
        return Err(CalibError::invalid(
            format!(
                "{} accelerometer samples, {} gyro samples and {} time stamps",
                acc_raw.len(),
                gyr_raw.len(),
                t_s.len()
            ),
            "pass one accelerometer sample, gyro sample and time stamp per row",
        ));
    }
    let detection = calibrate_accel_from_log(
        acc_raw,
        rate_hz,
        &config.detect,
        &config.multiples,
        &config.accel,
    )?;
    let n_rest = ((config.detect.init_s * rate_hz).round() as usize).min(acc_raw.len());
    let rest = StaticInterval {
        start: 0,
        end: n_rest,
    };
    let gyro_bias_rest = gyro_bias_at_rest(&gyr_raw[..n_rest])?;
    let gyro_noise_rest = (gyr_raw[..n_rest]
        .iter()
        .map(|w| (w - gyro_bias_rest).component_mul(&(w - gyro_bias_rest)))
        .sum::<Vector3<f64>>()
        / (n_rest.max(2) - 1) as f64)
        .map(f64::sqrt);
    let mut notes = Vec::new();
    let mut intervals = detection.intervals.clone();
    let mut accel_tedaldi = detection.calibration.clone();
    if config.refine_edges {
        if gyro_noise_rest.iter().all(|v| *v > 0.0) {
            let window = ((config.detect.window_s * rate_hz).round() as usize).max(1);
            let refined = refine_with_gyro(
                &intervals,
                gyr_raw,
                &gyro_bias_rest,
                &gyro_noise_rest,
                window,
            )?;
            let before: usize = intervals.iter().map(|iv| iv.len()).sum();
            let after: usize = refined.iter().map(|iv| iv.len()).sum();
            let means: Vec<Vector3<f64>> = refined.iter().map(|iv| iv.mean(acc_raw)).collect();
            match calibrate_accel(&means, &refined, &config.accel) {
                Ok(c) => {
                    notes.push(format!(
                        "static interval edges refined with the gyro: {before} → {after} samples"
                    ));
                    intervals = refined;
                    accel_tedaldi = c;
                }
                Err(e) => notes.push(format!(
                    "gyro-refined intervals not used (the accelerometer fit failed on them: {e})"
                )),
            }
        } else {
            notes.push(
                "static interval edges not refined: a gyro axis shows no noise at rest".into(),
            );
        }
    }
    let dirs: Vec<Vector3<f64>> = intervals
        .iter()
        .map(|iv| accel_tedaldi.correction * (iv.mean(acc_raw) - accel_tedaldi.bias))
        .collect();
    let gyro_tedaldi = calibrate_gyro_rotations(
        gyr_raw,
        t_s,
        &dirs,
        &intervals,
        &gyro_bias_rest,
        &config.gyro,
    )?;
    let (joint, joint_error) = match &config.joint {
        None => (None, None),
        Some(jc) => {
            let input = JointInput {
                acc_raw,
                gyr_raw,
                t_s,
                intervals: &intervals,
                rest,
            };
            match refine_joint(&input, &accel_tedaldi, &gyro_tedaldi, jc) {
                Ok(j) => (Some(j), None),
                Err(e) => (None, Some(e)),
            }
        }
    };
    Ok(SessionCalibration {
        detection,
        intervals,
        accel_tedaldi,
        gyro_bias_rest,
        gyro_noise_rest,
        gyro_tedaldi,
        joint,
        joint_error,
        notes,
    })
}
