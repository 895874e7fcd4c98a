//! # orient-calib
//!
//! Determines the terms of the CH Robotics AN-1008 sensor models (`orient_core::models`) from
//! recorded data. Every routine returns `orient_core` model types plus a
//! [`report::QualityReport`], and fails with a [`error::CalibError`] that says what to collect
//! instead.
//!
//! * [`allan`] — overlapping Allan deviation (IEEE Std 952) and noise identification
//!   (angle / velocity random walk, bias instability, rate random walk).
//! * [`static_detect`] — static-interval detection (Tedaldi et al., ICRA 2014).
//! * [`accel_multipos`] — accelerometer bias, scale and misalignment from static poses
//!   (nonlinear least squares on the gravity norm, Tedaldi et al.).
//! * [`ferraris`] — the classic 6-position + 3-turn closed form (Ferraris et al., 1995).
//! * [`joint`] — joint maximum-likelihood refinement of accelerometer and gyro over the
//!   static means and the rotations between them.
//! * [`session`] — a whole multi-position session (detection, both Tedaldi stages, joint
//!   refinement) in one call, as `orient calibrate imu` runs it.
//! * [`gyro`] — gyro bias at rest, scale and misalignment from rotations between static poses
//!   (Tedaldi stage 2), acceleration sensitivity `C_ag`.
//! * [`thermal`] — bias(T) and scale(T) polynomials with the order chosen by the data.
//! * [`timing`] — the magnetometer's delay behind the gyro, from motion data alone.
//! * [`mag`] — magnetometer calibration (ellipsoid fit, magnetometer-accelerometer alignment).
//! * [`noise_export`] — Allan noise terms as Kalibr, OpenVINS, VINS-Fusion and
//!   robot_localization parameters.
#![deny(missing_docs)]

pub mod accel_multipos;
pub mod allan;
pub mod error;
pub mod ferraris;
pub mod gyro;
pub mod joint;
mod lm;
pub mod mag;
pub mod noise_export;
pub mod report;
pub mod session;
pub mod static_detect;
pub mod thermal;
pub mod timing;

pub use error::{CalibError, ErrorKind};
pub use report::QualityReport;
