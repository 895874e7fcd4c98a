//! Calibration sessions as the command line runs them, with the quality report it prints:
//! `orient calibrate mag` is [`calibrate_mag`], `imu` is [`calibrate_imu`], `allan` is
//! [`allan`], `timing` is [`mag_delay`]. The command line and the Python package call these,
//! so both print and return the same.
//!
//! ```
//! use orient::calibrate::{MagOptions, MagRecording, calibrate_mag};
//! use orient::Vector3;
//! // Readings on a sphere of radius 40 µT around (10, −5, 3) µT, over all directions.
//! let mag: Vec<Vector3<f64>> = (0..400)
//!     .map(|i| {
//!         let z = 1.0 - 2.0 * (i as f64 + 0.5) / 400.0;
//!         let (r, phi) = ((1.0 - z * z).sqrt(), 2.399963 * i as f64);
//!         Vector3::new(10.0, -5.0, 3.0) + 40.0 * Vector3::new(r * phi.cos(), r * phi.sin(), z)
//!     })
//!     .collect();
//! let rec = MagRecording::from_arrays("sphere", &mag, Default::default(), None, None, None)?;
//! let cal = calibrate_mag(&rec, &MagOptions::default())?;
//! assert!((cal.fit.hard_iron - Vector3::new(10.0, -5.0, 3.0)).norm() < 1e-6);
//! assert!(cal.report[0].starts_with("magnetometer calibration"));
//! // Turned about one axis only: refused, saying what to record.
//! let flat: Vec<Vector3<f64>> = mag.iter().map(|m| Vector3::new(m.x, m.y, 3.0)).collect();
//! let rec = MagRecording::from_arrays("flat", &flat, Default::default(), None, None, None)?;
//! let e = calibrate_mag(&rec, &MagOptions::default()).unwrap_err();
//! assert!(orient::error_text(&e).contains("upside down"));
//! # Ok::<(), anyhow::Error>(())
//! ```

mod magnetometer;
mod multipos;
mod noise;
mod recording;

pub use magnetometer::{MagCalibration, MagOptions, MagRecording, calibrate_mag, parse_fit_kind};
pub use multipos::{ImuCalibration, ImuOptions, ImuStages, calibrate_imu};
pub use noise::{AllanAxis, AllanOptions, AllanResult, AllanSensor, allan, allan_with_progress};
pub use recording::{
    Needs, Recording, StaticOptions, fmt_matrix, fmt_num, fmt_vec, moved_at, report_lines,
    value_unit,
};

use orient_calib::timing::{DelayConfig, DelayEstimate, estimate_mag_delay};
use orient_core::Vector3;
use orient_io::calfile::{CalFile, Metadata};

/// Sets the file's creation time to now and its method.
fn stamp(cal: &mut CalFile, method: String) {
    let created = Metadata::now(method);
    cal.metadata.created = created.created;
    cal.metadata.method = created.method;
}

/// The mean sampling rate of time stamps, Hz (NaN for fewer than two).
pub fn mean_rate_hz(t_s: &[f64]) -> f64 {
    if t_s.len() >= 2 {
        (t_s.len() - 1) as f64 / (t_s[t_s.len() - 1] - t_s[0])
    } else {
        f64::NAN
    }
}

/// The magnetometer's delay behind the gyro ([`estimate_mag_delay`]) with the report of
/// `orient calibrate timing` (`name` names the recording in the suggested command).
///
/// ```
/// let t: Vec<f64> = (0..10).map(|i| i as f64 * 0.01).collect();
/// let g = vec![orient::Vector3::zeros(); 10];
/// let m = vec![Some(orient::Vector3::new(20.0, 0.0, 40.0)); 10];
/// // Far too short and without motion: an error saying so, not a panic.
/// assert!(orient::calibrate::mag_delay(&t, &g, &m, &Default::default(), "x.csv").is_err());
/// ```
pub fn mag_delay(
    t_s: &[f64],
    gyr: &[Vector3<f64>],
    mag: &[Option<Vector3<f64>>],
    cfg: &DelayConfig,
    name: &str,
) -> Result<(DelayEstimate, Vec<String>), orient_calib::error::CalibError> {
    let e = estimate_mag_delay(t_s, gyr, mag, cfg)?;
    let lines = mag_delay_report(&e, mean_rate_hz(t_s), cfg.horizon_s, name);
    Ok((e, lines))
}

/// The report of `orient calibrate timing`, one line each.
pub fn mag_delay_report(e: &DelayEstimate, rate: f64, horizon_s: f64, name: &str) -> Vec<String> {
    let mut lines = vec![
        format!(
            "magnetometer delay behind the gyro: {:.2} ± {:.2} ms (1σ; {:.2} samples at {:.1} Hz)",
            e.delay_s * 1e3,
            e.sigma_s * 1e3,
            e.delay_s * rate,
            rate
        ),
        format!(
            "  field-constancy residual {:.2} % of the field at that delay, {:.2} % without \
             compensation ({} sample pairs {:.0} ms apart)",
            e.residual_rel * 100.0,
            e.residual_rel_at_zero * 100.0,
            e.pairs,
            horizon_s * 1e3
        ),
    ];
    // Within 2σ of zero (no evidence of a delay), or under a tenth of a sample (nothing a
    // filter would gain): no change to suggest.
    let within = e.delay_s.abs() <= 2.0 * e.sigma_s;
    if within || (e.delay_s * rate).abs() < 0.1 {
        lines.push(format!(
            "the delay is consistent with zero ({:.2} ms is {}): no compensation needed, keep \
             mag_delay_s at 0",
            e.delay_s * 1e3,
            if within {
                format!("within 2σ = {:.2} ms of zero", 2.0 * e.sigma_s * 1e3)
            } else {
                format!("{:.2} of a sample", (e.delay_s * rate).abs())
            }
        ));
    } else {
        lines.push(format!(
            "use it with: orient fuse {name} -o OUT.csv --set mag_delay_s={:.4}",
            e.delay_s
        ));
    }
    lines
}
