//! orient as one library: the dependency a Rust program adds to reach everything the `orient`
//! command does.
//!
//! - **Fusion** — [`fuse_log`] (a CSV log, calibrated or raw with a calibration file, into an
//!   [`EstimateSink`]), [`Fuser`] (a stream of samples, one [`Fuser::push`] each),
//!   [`fuse_samples`] (samples in memory); the filter by name with [`FilterChoice`] or
//!   [`FuseOptions::filter`], EKF settings by their `--set` names ([`FuseOptions::settings`]).
//! - **Scoring** — [`Score`]: the BROAD metrics against a reference orientation.
//! - **Calibration** — [`calibrate`]: `orient calibrate mag|imu|allan|timing` as functions
//!   ([`calibrate::calibrate_mag`], [`calibrate::calibrate_imu`], [`calibrate::allan`],
//!   [`calibrate::mag_delay`]) with the report the command prints and the file it writes;
//!   the fits themselves in [`calib`] (mag ellipsoid, multi-position sessions, Allan
//!   deviation, the magnetometer delay); the calibration file [`CalFile`] and its model
//!   [`ImuModel`].
//! - **Input** — [`InputSpec`] and [`LogReader`]; the device protocol decoder is [`protocol`].
//!
//! Conventions: quaternions (w, x, y, z), Hamilton, sensor-to-earth; Euler angles Z-Y-X (yaw,
//! pitch, roll); earth frame NED unless chosen otherwise; SI units (rad/s, m/s², µT, s).
//!
//! ```no_run
//! use orient::{FuseOptions, InputSpec, sink::CsvEstimateWriter};
//! use std::path::Path;
//! // `orient fuse trial.csv -o fused.csv --frame enu --ref-frame enu`
//! let opts = FuseOptions { frame: orient::EarthFrame::Enu, ..Default::default() };
//! let sink = Box::new(CsvEstimateWriter::create(Path::new("fused.csv"), opts.frame)?);
//! let report = orient::fuse_log(Path::new("trial.csv"), &InputSpec::default(), None, &opts, sink)?;
//! if let Some([total, heading, inclination]) = report.score.rmse_deg() {
//!     println!("{total:.2}° {heading:.2}° {inclination:.2}°");
//! }
//! # Ok::<(), anyhow::Error>(())
//! ```

pub mod calibrate;
pub mod filters;
pub mod fuse;
pub mod input;
pub mod options;
pub mod score;
pub mod sink;
mod smooth_disk;
pub mod velocity;

pub use filters::{FILTERS, FilterChoice};

/// The text of an error and its causes, each once (a cause whose text the message already
/// contains, as many error types print their source, is not repeated): what `orient` prints
/// after `error: `.
///
/// ```
/// let e = anyhow::anyhow!("disk full").context("cannot write out.csv");
/// assert_eq!(orient::error_text(&e), "cannot write out.csv: disk full");
/// ```
pub fn error_text(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let c = cause.to_string();
        if text.contains(&c) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&c);
    }
    text
}
pub use fuse::{FuseOptions, FuseReport, Fuser, LogFuse, fuse_log, fuse_samples};
pub use input::InputSpec;
pub use score::{Score, UnitCheck};
pub use sink::{CsvEstimateWriter, EstimateSink, EstimateVec};

pub use orient_core::attitude::Euler;
pub use orient_core::filter::{Estimate, FilterFlags, OrientationFilter};
pub use orient_core::frame::EarthFrame;
pub use orient_core::models::ImuModel;
pub use orient_core::{ImuSample, UnitQuaternion, Vector3};
pub use orient_filters::ekf::{Ekf, EkfSettings};
pub use orient_filters::smoother::RtsSmoother;
pub use orient_io::calfile::CalFile;
pub use orient_io::log::{LogReader, ReadOptions, Record};

/// The EKF settings by their `--set` names: `apply_setting(&mut s, "gyro_noise_dps_rt_hz=0.007")`.
pub use orient_bench::overrides::settings_override as apply_setting;

/// Calibration: fits, sessions and their reports (the `orient-calib` crate).
pub use orient_calib as calib;
/// The sensor models, attitude conventions and filter trait.
pub use orient_core;
/// Every filter with its settings.
pub use orient_filters;
/// The CSV log and the calibration file.
pub use orient_io;
/// The UM6/UM7/GP9 binary protocol decoder (the `orient-protocol` crate).
pub use orient_protocol as protocol;
