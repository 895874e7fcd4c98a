//! `orient calibrate gsens`: the gyro's acceleration sensitivity `C_ag` (AN-1008 eq. 6) from
//! static poses.

use super::output::CalOutput;
use super::recording::{Needs, StaticOpts, fmt_matrix, fmt_vec, print_report};
use crate::cmd::common::InputOpts;
use anyhow::{Context, Result, bail};
use orient_calib::gyro::fit_g_sensitivity;
use orient_calib::static_detect::detect_static;
use orient_core::models::{IntrinsicModel, ThermalPoly, ThermalVec3};
use orient_io::calfile::CalFile;
use orient_io::log::LogUnits;
use orient_io::log::units::ColumnUnit;
use std::path::PathBuf;

/// The long help of the subcommand (set on the subcommand, where the short help is too).
pub const LONG_ABOUT: &str =
    "Gyro acceleration (g-) sensitivity C_ag (AN-1008 eq. 6: p = M S ω + β + C_ag a) \
from static poses.

Record: the sensor at rest for --init-rest seconds, then 12 or more static poses of 5-10 s with \
gravity along every axis in both senses and tilted in between (a multi-position session serves). \
At rest the gyro reads β + C_ag a, so the gyro means of the poses regressed on the calibrated \
accelerometer means give β and C_ag. The accelerometer section of the base file calibrates the \
accelerometer (run `orient calibrate imu` first; with a raw-count accelerometer it is required). \
The result is merged into the gyroscope section: C_ag is set and the bias' constant term \
shifted to the g-free bias; misalignment, scale and any bias(T) shape are kept.";

/// Arguments of `orient calibrate gsens`.
#[derive(clap::Args)]
pub struct Args {
    /// The recording (CSV with acc_* and gyr_* columns).
    pub input: PathBuf,
    #[command(flatten)]
    pub input_opts: InputOpts,
    #[command(flatten)]
    pub out: CalOutput,
    #[command(flatten)]
    pub statics: StaticOpts,
}

/// Runs `orient calibrate gsens`.
pub fn run(a: Args) -> Result<()> {
    a.out
        .check(&[Some(("input log", a.input.as_path()))], &[])?;
    let rec = super::recording::read(
        &a.input,
        &a.input_opts,
        Needs {
            acc: true,
            gyr: true,
            temp: false,
        },
    )?;
    let mut cal = a.out.base_file()?;
    match &cal.accelerometer {
        None if rec.units.acc.is_raw() => bail!(
            "the accelerometer is in raw counts and the base calibration has no accelerometer \
             section: run `orient calibrate imu` first (same --output, or --base FILE)"
        ),
        None => eprintln!(
            "warning: no accelerometer calibration in the base file: the accelerometer is taken \
             as read (run `orient calibrate imu` first for a better C_ag)"
        ),
        Some(s) if s.raw_unit != rec.units.acc => bail!(
            "the log's accelerometer unit is {} but the base calibration's raw unit is {}: pass \
             --units acc={}",
            rec.units.acc,
            s.raw_unit,
            s.raw_unit
        ),
        _ => {}
    }
    if let Some(s) = &cal.gyroscope
        && s.raw_unit != rec.units.gyr
    {
        bail!(
            "the log's gyro unit is {} but the base calibration's raw unit is {}: pass --units gyr={}",
            rec.units.gyr,
            s.raw_unit,
            s.raw_unit
        );
    }
    let mut model = cal.to_model().context("base calibration")?;
    let det = detect_static(&rec.acc, rec.rate_hz, &a.statics.config(&rec)?)
        .with_context(|| format!("static detection on {}", rec.path.display()))?;
    let mut gyr_means = Vec::new();
    let mut acc_means = Vec::new();
    for iv in &det.intervals {
        let t = rec.mean_temp(iv.start..iv.end);
        let acc_c = model.accel.correct(&iv.mean(&rec.acc), t);
        // The base bias (with any bias(T) shape) removed; the fit finds the remaining offset.
        let g = iv.mean(&rec.gyr) - model.gyro.intrinsic.bias().eval(t);
        gyr_means.push(g);
        acc_means.push(acc_c);
    }
    let fit = fit_g_sensitivity(&gyr_means, &acc_means).with_context(|| {
        format!(
            "g-sensitivity fit on the {} static poses of {}",
            det.intervals.len(),
            rec.path.display()
        )
    })?;
    let gu = super::recording::value_unit(rec.units.gyr);
    if det.intervals.len() < 12 {
        say!(
            "warning: only {} static poses: C_ag and the bias (12 terms) are barely \
             overdetermined; collect 12 or more poses spread over all orientations",
            det.intervals.len()
        );
    }
    say!(
        "gyro g-sensitivity: {} static poses, {} samples at {:.2} Hz",
        det.intervals.len(),
        rec.len(),
        rec.rate_hz
    );
    say!("  C_ag {} {gu} per m/s²", fmt_matrix(&fit.g_sensitivity));
    if !rec.units.gyr.is_raw() {
        let k = orient_core::STANDARD_GRAVITY * 180.0 / std::f64::consts::PI;
        say!("  C_ag {} °/s per g", fmt_matrix(&(fit.g_sensitivity * k)));
    }
    let base_bias = model.gyro.intrinsic.bias().eval(None);
    say!(
        "  g-free bias {} {gu} (base {})",
        fmt_vec(&(base_bias + fit.bias)),
        fmt_vec(&base_bias)
    );
    print_report(
        &fit.report,
        "gyro-mean residual",
        (1.0, gu.to_string().as_str()),
    );

    // Shift the constant term of each axis' bias polynomial by the fitted offset.
    let shift = |p: &ThermalPoly<f64>, d: f64| -> Result<ThermalPoly<f64>> {
        let mut c = p.coeffs().to_vec();
        if c.is_empty() {
            c.push(0.0);
        }
        c[0] += d;
        let (lo, hi) = p.range();
        Ok(ThermalPoly::new(&c, p.t_ref(), lo, hi).map_err(orient_calib::CalibError::from)?)
    };
    let b = model.gyro.intrinsic.bias();
    let bias = ThermalVec3 {
        x: shift(&b.x, fit.bias.x)?,
        y: shift(&b.y, fit.bias.y)?,
        z: shift(&b.z, fit.bias.z)?,
    };
    let i = &model.gyro.intrinsic;
    model.gyro.intrinsic = IntrinsicModel::new(*i.misalignment(), *i.sensitivity(), bias)
        .map_err(orient_calib::CalibError::from)?;
    model.gyro.g_sensitivity = fit.g_sensitivity;
    let units = LogUnits {
        acc: rec.units.acc,
        gyr: rec.units.gyr,
        ..LogUnits::default()
    };
    cal.gyroscope = CalFile::from_model(&model, &units).gyroscope;
    a.out.save(
        cal,
        format!(
            "orient calibrate gsens ({} static poses of {})",
            det.intervals.len(),
            rec.path.display()
        ),
    )
}
