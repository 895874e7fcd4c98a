//! `orient calibrate timing`: the magnetometer's delay behind the gyro, from motion data alone.

use crate::cmd::common::InputOpts;
use crate::progress;
use anyhow::{Context, Result, bail};
use orient_calib::timing::DelayConfig;
use orient_core::Vector3;
use orient_io::log::units::ColumnUnit;
use std::path::PathBuf;

/// The long help of the subcommand (set on the subcommand, where the short help is too).
pub const LONG_ABOUT: &str = "The magnetometer's delay behind the gyro, from motion data alone.

Many IMUs sample the magnetometer later than the gyro (a slower output rate with sample-and-hold,
a longer internal filter). While the sensor turns at ω, a delay d puts the magnetometer heading
off by ω·d (10 ms at 300 °/s is 3°), which no filter setting can remove. The delay is found
without any reference: the earth's field is fixed in the room, so the magnetometer samples
rotated with the gyro-integrated attitude of their own time must agree; the delay that makes
them agree best is the answer (a grid search with parabolic refinement; see orient-calib's
`timing` module for the method and references).

Record: a minute or more of turning the sensor by hand about all axes (≥ 30 °/s) in a clean
magnetic field (away from steel and magnets), with the magnetometer rigidly fixed to the gyro.
A log in calibrated units is used as read; raw counts need --cal FILE.

Use the result with the orientation filter: orient fuse IN.csv -o OUT.csv --set mag_delay_s=D";

/// Arguments of `orient calibrate timing`.
#[derive(clap::Args)]
pub struct Args {
    /// The recording (CSV with gyr_* and mag_* columns, in motion).
    pub input: PathBuf,
    #[command(flatten)]
    pub input_opts: InputOpts,
    /// Apply this calibration file to the raw log first.
    #[arg(long, value_name = "FILE")]
    pub cal: Option<PathBuf>,
    /// Largest delay searched, either sign, ms.
    #[arg(long, default_value_t = 100.0, value_name = "MS")]
    pub max_delay_ms: f64,
    /// Time between the two magnetometer samples compared, ms.
    #[arg(long, default_value_t = 70.0, value_name = "MS")]
    pub horizon_ms: f64,
}

/// Runs `orient calibrate timing`.
pub fn run(a: Args) -> Result<()> {
    for (v, name) in [
        (a.max_delay_ms, "--max-delay-ms"),
        (a.horizon_ms, "--horizon-ms"),
    ] {
        if !(v.is_finite() && v > 0.0) {
            bail!("{name} must be a positive number of milliseconds, not {v}");
        }
    }
    let (mut reader, model) = a.input_opts.spec().open(&a.input, a.cal.as_deref())?;
    let name = a.input.display().to_string();
    if reader.columns().mag.is_none() {
        bail!(
            "{name}: no magnetometer columns (mag_x, mag_y, mag_z); map differently named \
             columns with --columns mag=PREFIX"
        );
    }
    if reader.units().gyr.is_raw() && model.is_none() {
        bail!(
            "{name}: the gyro is in raw counts: pass --cal FILE with a gyroscope section (or \
             --units gyr=rad_s|deg_s if the values are physical)"
        );
    }
    let mut rows = progress::RowProgress::for_input(&a.input, "reading");
    let (mut t_s, mut gyr, mut mag) = (Vec::new(), Vec::new(), Vec::<Option<Vector3<f64>>>::new());
    for rec in reader.by_ref() {
        let rec = rec?;
        rows.tick();
        let s = match (&model, &a.cal) {
            (Some(m), Some(c)) => crate::cmd::common::correct_checked(m, &rec, &a.input, c)?,
            _ => rec.sample,
        };
        t_s.push(s.t_s);
        gyr.push(s.gyr);
        mag.push(s.mag);
    }
    rows.finish();
    crate::cmd::common::report_gaps(&reader);
    let cfg = DelayConfig {
        max_delay_s: a.max_delay_ms * 1e-3,
        horizon_s: a.horizon_ms * 1e-3,
        ..DelayConfig::default()
    };
    let (_, report) = orient::calibrate::mag_delay(&t_s, &gyr, &mag, &cfg, &name)
        .with_context(|| format!("magnetometer delay from {name}"))?;
    for line in report {
        say!("{line}");
    }
    Ok(())
}
