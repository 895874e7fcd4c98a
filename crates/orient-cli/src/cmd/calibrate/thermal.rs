//! `orient calibrate thermal`: bias(T) polynomials from a static warm-up (AN-1008 eq. 3–9).

use super::output::CalOutput;
use super::recording::Needs;
use crate::cmd::common::InputOpts;
use anyhow::{Context, Result, bail};
use orient_calib::thermal::{OrderSelection, ThermalFitConfig, fit_thermal_vec3};
use orient_core::Vector3;
use orient_core::models::{ImuModel, IntrinsicModel, ThermalVec3};
use orient_io::calfile::CalFile;
use orient_io::log::LogUnits;
use orient_io::log::units::ColumnUnit;
use std::path::PathBuf;

/// The long help of the subcommand (set on the subcommand, where the short help is too).
pub const LONG_ABOUT: &str =
    "Bias versus temperature (AN-1008 eq. 3-9) from a static warm-up recording with a \
temperature column.

Record: the sensor still (any one orientation) from a cold start until it is warm, or in a \
climate chamber over the operating range: at least 5 °C of span, ideally 30 °C or more. The \
samples are averaged into 100 temperature bins; each axis gets a polynomial in (T - T_ref), \
T_ref the middle of the range, whose order is chosen by BIC up to --max-order, or forced with \
--order N (refused when the data hold fewer than N + 2 distinct temperatures). Outside the \
recorded range the bias is held at its edge value.

Gyro: the bias is the raw reading at rest (less the g-sensitivity C_ag·a of the base \
calibration; earth rate neglected). Accelerometer: the bias is the raw reading minus the gravity \
vector that the base calibration's misalignment and scale map to g along the pose's direction \
(the vertical axis' scale drift is folded into its bias). The misalignment, scale (and C_ag) \
of the base file's section are kept; without a base section they are identity. Run it after \
`orient calibrate imu` or `ferraris` with the same --output (or --base).";

/// Arguments of `orient calibrate thermal`.
#[derive(clap::Args)]
pub struct Args {
    /// The warm-up recording (CSV with temp_c and the sensor's columns).
    pub input: PathBuf,
    #[command(flatten)]
    pub input_opts: InputOpts,
    #[command(flatten)]
    pub out: CalOutput,
    /// The sensor: gyro or accel.
    #[arg(long, default_value = "gyro")]
    pub sensor: String,
    /// Polynomial order: auto (chosen by BIC up to --max-order) or an order 0-5, fitted as
    /// asked (refused when the span or the number of distinct temperatures cannot carry it).
    #[arg(long, default_value = "auto")]
    pub order: String,
    /// Highest order BIC may choose with --order auto (0-5).
    #[arg(long, value_name = "N", default_value_t = 5)]
    pub max_order: usize,
    /// Smallest temperature span accepted, °C.
    #[arg(long, value_name = "C", default_value_t = 5.0)]
    pub min_span: f64,
    /// Plot the binned bias against temperature with the fitted polynomials (.png/.svg).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
}

/// Number of temperature bins the samples are averaged into.
const BINS: usize = 100;

/// Averages `values` into `BINS` equal temperature bins (empty bins dropped). A span below
/// `min_span` is passed through unbinned, for the fit to refuse with its own message.
fn bin_by_temperature(
    temps: &[f64],
    values: Vec<Vector3<f64>>,
    min_span: f64,
) -> (Vec<f64>, Vec<Vector3<f64>>) {
    let lo = temps.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = temps.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let span = hi - lo;
    if span.is_nan() || span < min_span {
        return (temps.to_vec(), values);
    }
    let w = ((hi - lo) / BINS as f64).max(1e-9);
    let mut sum_t = vec![0.0; BINS];
    let mut sum_v = vec![Vector3::zeros(); BINS];
    let mut count = vec![0usize; BINS];
    for (t, v) in temps.iter().zip(&values) {
        let k = (((t - lo) / w) as usize).min(BINS - 1);
        sum_t[k] += t;
        sum_v[k] += v;
        count[k] += 1;
    }
    (0..BINS)
        .filter(|&k| count[k] > 0)
        .map(|k| (sum_t[k] / count[k] as f64, sum_v[k] / count[k] as f64))
        .unzip()
}

/// Runs `orient calibrate thermal`.
pub fn run(a: Args) -> Result<()> {
    super::recording::check_plot_paths([&a.plot])?;
    a.out.check(
        &[Some(("input log", a.input.as_path()))],
        &[a.plot.as_deref().map(|p| ("--plot", p))],
    )?;
    let gyro = match a.sensor.as_str() {
        "gyro" => true,
        "accel" => false,
        s => bail!("--sensor must be gyro or accel, not `{s}`"),
    };
    anyhow::ensure!(
        a.max_order <= 5,
        "--max-order must be 0-5, not {}",
        a.max_order
    );
    let selection = match a.order.as_str() {
        "auto" => OrderSelection::Bic,
        s => match s.parse::<usize>() {
            Ok(order) if order <= 5 => OrderSelection::Fixed { order },
            _ => bail!("--order must be auto or an order 0-5, not `{s}`"),
        },
    };
    let max_order = a.max_order;
    let rec = super::recording::read(
        &a.input,
        &a.input_opts,
        Needs {
            acc: !gyro,
            gyr: gyro,
            temp: true,
        },
    )?;
    let mut cal = a.out.base_file()?;
    let base = cal.to_model().context("base calibration")?;
    // The log must be in the raw unit of the base section it is merged into.
    if gyro {
        if let Some(s) = &cal.gyroscope
            && s.raw_unit != rec.units.gyr
        {
            bail!(
                "the log's gyro unit is {} but the base calibration's gyroscope raw unit is {}: \
                 pass --units gyr={}",
                rec.units.gyr,
                s.raw_unit,
                s.raw_unit
            );
        }
    } else if cal.accelerometer.is_none() {
        // The accelerometer's bias(T) is what remains of a static reading after its scale and
        // misalignment are removed; without them the tilt of the sensor (gravity times the
        // scale errors) is read as bias.
        bail!(
            "the accelerometer's bias(T) needs its scale and misalignment first: the base \
             calibration has no accelerometer section. Run `orient calibrate imu` first (same \
             --output, or --base FILE)"
        );
    } else if let Some(s) = &cal.accelerometer
        && s.raw_unit != rec.units.acc
    {
        bail!(
            "the log's accelerometer unit is {} but the base calibration's raw unit is {}: \
             pass --units acc={}",
            rec.units.acc,
            s.raw_unit,
            s.raw_unit
        );
    }
    let (temps, values) = if gyro {
        // At rest: raw = β(T) + C_ag a.
        let values: Vec<Vector3<f64>> = rec
            .gyr
            .iter()
            .zip(&rec.acc)
            .zip(&rec.temp_c)
            .map(|((w, acc), &t)| {
                let a_c = if rec.has_acc {
                    base.accel.correct(acc, Some(t))
                } else {
                    Vector3::zeros()
                };
                w - base.gyro.g_sensitivity * a_c
            })
            .collect();
        bin_by_temperature(&rec.temp_c, values, a.min_span)
    } else {
        // At rest: raw = M S a + β(T), a the (fixed) gravity reaction of the pose.
        let mean_c = rec
            .acc
            .iter()
            .zip(&rec.temp_c)
            .map(|(v, &t)| base.accel.correct(v, Some(t)))
            .sum::<Vector3<f64>>()
            / rec.len() as f64;
        let a_true = mean_c.normalize() * orient_core::STANDARD_GRAVITY;
        let values: Vec<Vector3<f64>> = rec
            .acc
            .iter()
            .zip(&rec.temp_c)
            .map(|(v, &t)| v - base.accel.intrinsic.gain(Some(t)) * a_true)
            .collect();
        bin_by_temperature(&rec.temp_c, values, a.min_span)
    };
    let cfg = ThermalFitConfig {
        max_order,
        min_span_c: a.min_span,
        selection,
        ..ThermalFitConfig::default()
    };
    let (bias, fits) = fit_thermal_vec3(&temps, &values, &cfg)
        .with_context(|| format!("bias-versus-temperature fit of {}", rec.path.display()))?;
    let unit = if gyro {
        rec.units.gyr.to_string()
    } else {
        rec.units.acc.to_string()
    };
    let (t_min, t_max) = bias.x.range();
    say!(
        "{} bias versus temperature: {} samples over {t_min:.2} … {t_max:.2} °C ({} bins), T_ref {:.2} °C",
        if gyro { "gyroscope" } else { "accelerometer" },
        rec.len(),
        temps.len(),
        bias.x.t_ref()
    );
    for (axis, f) in ["x", "y", "z"].iter().zip(&fits) {
        let c = f.poly.coeffs();
        say!(
            "  {axis}: order {}{}, coefficients {:?} {unit}/°C^k, residual RMS {:.3e} {unit}, \
             change over the range {:+.3e} {unit}",
            f.order,
            match selection {
                OrderSelection::Fixed { .. } => " (forced by --order)".to_string(),
                _ if f.order < max_order => format!(" (chosen by BIC, at most {max_order})"),
                _ => " (chosen by BIC)".to_string(),
            },
            c,
            f.rms_residual,
            f.poly.eval(Some(t_max)) - f.poly.eval(Some(t_min))
        );
    }
    if gyro && rec.units.gyr.to_si() == 1.0 && !rec.units.gyr.is_raw() {
        let d = (bias.eval(Some(t_max)) - bias.eval(Some(t_min))).map(f64::to_degrees);
        say!(
            "  in °/s: the bias changes by ({:+.4}, {:+.4}, {:+.4}) °/s over the range",
            d.x,
            d.y,
            d.z
        );
    }

    if let Some(p) = &a.plot {
        let axes = ["x", "y", "z"]
            .iter()
            .enumerate()
            .map(|(k, l)| orient_plot::ThermalAxis {
                label: l.to_string(),
                samples: temps.iter().zip(&values).map(|(t, v)| (*t, v[k])).collect(),
                fit: Some([bias.x, bias.y, bias.z][k]),
            })
            .collect();
        let plot = orient_plot::BiasTemperaturePlot {
            title: format!(
                "{} bias versus temperature: {}",
                if gyro { "Gyro" } else { "Accelerometer" },
                rec.path.display()
            ),
            y_label: format!("bias [{unit}]"),
            axes,
            calibrated_range_c: Some((t_min, t_max)),
            max_points_per_axis: 2000,
        };
        orient_plot::save(&plot, p)?;
        eprintln!("plot written to {}", p.display());
    }

    let merge = |i: &IntrinsicModel<f64>, b: ThermalVec3<f64>| {
        IntrinsicModel::new(*i.misalignment(), *i.sensitivity(), b)
            .map_err(orient_calib::CalibError::from)
    };
    let mut model: ImuModel<f64> = base;
    let units = LogUnits {
        acc: rec.units.acc,
        gyr: rec.units.gyr,
        ..LogUnits::default()
    };
    if gyro {
        model.gyro.intrinsic = merge(&model.gyro.intrinsic, bias)?;
        // Keep the accelerometer's raw unit for C_ag's conversion.
        let units = LogUnits {
            acc: cal.accelerometer.as_ref().map_or(units.acc, |s| s.raw_unit),
            ..units
        };
        cal.gyroscope = CalFile::from_model(&model, &units).gyroscope;
    } else {
        model.accel.intrinsic = merge(&model.accel.intrinsic, bias)?;
        cal.accelerometer = CalFile::from_model(&model, &units).accelerometer;
    }
    a.out.save(
        cal,
        format!(
            "orient calibrate thermal ({} bias(T), {t_min:.1}…{t_max:.1} °C, {})",
            a.sensor,
            rec.path.display()
        ),
    )
}
