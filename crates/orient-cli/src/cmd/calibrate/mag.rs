//! `orient calibrate mag`: hard and soft iron from a recording over many orientations.

use super::output::CalOutput;
use crate::cmd::common::InputOpts;
use anyhow::{Context, Result, bail};
use orient_calib::mag::{
    self, AlignOptions, FieldStrength, FitKind, MagFitOptions, Um7ExportOptions,
};
use orient_core::Vector3;
use orient_core::models::{ImuModel, IntrinsicModel};
use orient_io::calfile::CalFile;
use orient_io::log::units::ColumnUnit;
use orient_io::log::{LogUnits, MagUnit};
use std::path::PathBuf;

/// The long help of the subcommand (set on the subcommand, where the short help is too).
pub const LONG_ABOUT: &str =
    "Magnetometer hard and soft iron (AN-1008 eq. 11: b_c = D_s (b - b_h)).

Record the sensor, mounted where it will be used, while turning it through as many orientations \
as possible (every axis pointing up and down). The fit is ellipsoid-specific least squares \
(Li & Griffiths 2004) with outlier rejection and, when the samples cover most of the sphere, a \
geometric refinement. Planar rotations and too few samples are refused with what to record \
instead. The report gives the hard iron, the soft-iron matrix, the field strength, the residual \
(std of |b_c| / mean), the orientation coverage and the rejected samples.

Units: the hard iron is in the input unit; with --field-ut the corrected field is in µT, otherwise \
in the input unit (µT input) or normalised to 1 (counts input).";

/// Arguments of `orient calibrate mag`.
#[derive(clap::Args)]
pub struct Args {
    /// The recording (CSV with mag_x, mag_y, mag_z; acc_* too for --align).
    pub input: PathBuf,
    #[command(flatten)]
    pub input_opts: InputOpts,
    #[command(flatten)]
    pub out: CalOutput,
    /// Model: auto (chosen by the data), offset (hard iron only), diagonal, full.
    #[arg(long, default_value = "auto")]
    pub kind: String,
    /// Local total field intensity, µT (from a world magnetic model); estimated when absent.
    #[arg(long, value_name = "UT")]
    pub field_ut: Option<f64>,
    /// Keep the algebraic fit (no geometric refinement).
    #[arg(long)]
    pub no_refine: bool,
    /// Keep every sample (no outlier rejection).
    #[arg(long)]
    pub no_outliers: bool,
    /// Also align the magnetometer axes to the accelerometer's (needs acc_* columns and
    /// several static poses): keeps the dip angle constant, so heading is right.
    #[arg(long)]
    pub align: bool,
    /// Plot raw and corrected samples in three projections with the fitted ellipse (.png/.svg).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Plot the orientation coverage sphere (.png/.svg).
    #[arg(long, value_name = "FILE")]
    pub coverage_plot: Option<PathBuf>,
    /// Print the UM7 register values (CREG_MAG_CAL, CREG_MAG_BIAS) for this calibration.
    #[arg(long)]
    pub um7: bool,
}

/// Rows where the sensor is still: the accelerometer within 2 % of g of its values 0.1 s
/// before and after, and (with a gyro) the rate below 3 °/s.
fn still_rows(
    t: &[f64],
    acc: &[orient_core::Vector3<f64>],
    gyr: Option<&[orient_core::Vector3<f64>]>,
) -> Vec<bool> {
    let n = t.len();
    let tol = 0.02 * orient_core::STANDARD_GRAVITY;
    let (mut lo, mut hi) = (0usize, 0usize);
    (0..n)
        .map(|i| {
            while lo < i && t[i] - t[lo] > 0.1 {
                lo += 1;
            }
            while hi + 1 < n && t[hi + 1] - t[i] <= 0.1 {
                hi += 1;
            }
            let steady = (acc[i] - acc[lo]).norm() < tol && (acc[i] - acc[hi]).norm() < tol;
            let slow = gyr.is_none_or(|g| g[i].norm() < 3f64.to_radians());
            steady && slow && i > 0 && i + 1 < n
        })
        .collect()
}

fn kind(s: &str) -> Result<FitKind> {
    Ok(match s {
        "auto" => FitKind::Auto,
        "offset" => FitKind::OffsetOnly,
        "diagonal" => FitKind::Diagonal,
        "full" => FitKind::FullSymmetric,
        _ => bail!("--kind must be auto, offset, diagonal or full, not `{s}`"),
    })
}

/// Runs `orient calibrate mag`.
pub fn run(a: Args) -> Result<()> {
    super::recording::check_plot_paths([&a.plot, &a.coverage_plot])?;
    a.out.check(
        &[Some(("input log", a.input.as_path()))],
        &[
            a.plot.as_deref().map(|p| ("--plot", p)),
            a.coverage_plot.as_deref().map(|p| ("--coverage-plot", p)),
        ],
    )?;
    let mut ro = a.input_opts.read_options()?;
    if !a.align {
        ro = ro.sensors_optional();
    }
    let mut reader = a.input_opts.open_log(&a.input, &ro)?;
    let raw_unit = reader.units().mag;
    if reader.columns().mag.is_none() {
        bail!(
            "{}: no magnetometer columns (mag_x, mag_y, mag_z); map them with --columns",
            a.input.display()
        );
    }
    let mut mags = Vec::new();
    let mut accs = Vec::new();
    // For the alignment: the accelerometer of every row (to judge stillness) and, per
    // magnetometer sample, its row.
    let has_gyr = reader.columns().gyr.is_some();
    let (mut all_acc, mut all_t, mut all_gyr, mut mag_rows) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for rec in reader.by_ref() {
        let rec = rec?;
        if a.align {
            all_acc.push(rec.sample.acc);
            all_t.push(rec.sample.t_s);
            all_gyr.push(rec.sample.gyr);
        }
        if let Some(m) = rec.sample.mag {
            mags.push(m);
            accs.push(rec.sample.acc);
            mag_rows.push(all_acc.len().saturating_sub(1));
        }
    }
    let counts = raw_unit.is_raw();
    let field = match a.field_ut {
        Some(f) => {
            anyhow::ensure!(
                f.is_finite() && f > 0.0,
                "--field-ut must be positive, not {f}"
            );
            FieldStrength::Given(f)
        }
        None if counts => FieldStrength::Given(1.0),
        None => FieldStrength::Estimate,
    };
    let opts = MagFitOptions {
        kind: kind(&a.kind)?,
        field_strength: field,
        refine: !a.no_refine,
        outliers: if a.no_outliers {
            None
        } else {
            MagFitOptions::default().outliers
        },
        ..MagFitOptions::default()
    };
    let fit = mag::fit(&mags, &opts)
        .with_context(|| format!("magnetometer calibration of {}", a.input.display()))?;
    say!("{fit}");
    let mut model = fit.model(IntrinsicModel::identity())?;
    if a.align {
        // Only still samples measure gravity: the accelerometer steady over ±0.1 s (within
        // 2 % of g) and, when the log has a gyro, turning at less than 3 °/s.
        let still = still_rows(&all_t, &all_acc, has_gyr.then_some(&all_gyr[..]));
        let (s_acc, s_mag): (Vec<_>, Vec<_>) = mag_rows
            .iter()
            .zip(accs.iter().zip(&mags))
            .filter(|(row, _)| still[**row])
            .map(|(_, (acc, m))| (*acc, *m))
            .unzip();
        if s_acc.len() < 200 {
            bail!(
                "{}: --align needs the sensor held still in several orientations (it measures \
                 gravity against the field), but only {} magnetometer samples are still (of {}): \
                 record 10 or more static poses of a few seconds each, tilted in different \
                 directions, in the same log or a separate one",
                a.input.display(),
                s_acc.len(),
                mags.len()
            );
        }
        let al = mag::align_to_accel(&s_acc, &s_mag, &model, &AlignOptions::default())
            .context("magnetometer-to-accelerometer alignment")?;
        let r = al.rotation.scaled_axis();
        say!(
            "alignment to the accelerometer: rotation {:.3}° about ({:.3}, {:.3}, {:.3}), dip {:.3}°, \
             RMS of g·m - cos(90°-dip) {:.2e} -> {:.2e} ({} samples)",
            r.norm().to_degrees(),
            r.x / r.norm().max(1e-300),
            r.y / r.norm().max(1e-300),
            r.z / r.norm().max(1e-300),
            al.dip_rad.to_degrees(),
            al.residual_before,
            al.residual_after,
            al.samples_used
        );
        model = al.model;
    }
    if a.um7 {
        let regs = mag::um7_registers(
            &model,
            None,
            &Um7ExportOptions::unit_norm_mag(fit.field_strength),
        )?;
        say!("{}", mag::um7_listing(&regs));
    }
    if let Some(p) = &a.plot {
        let corrected: Vec<Vector3<f64>> = mags.iter().map(|b| model.correct(b, None)).collect();
        let mut plot = orient_plot::MagCalibrationPlot::new(mags.clone(), corrected);
        plot.title = format!("Magnetometer calibration: {}", a.input.display());
        plot.fit = Some(orient_plot::Ellipsoid::from_soft_iron(
            fit.hard_iron,
            fit.soft_iron,
            fit.field_strength,
        )?);
        plot.field = Some(fit.field_strength);
        if counts {
            // Raw counts in, normalised field out: neither is µT.
            plot.unit = "a.u.".into();
        }
        orient_plot::save(&plot, p)?;
        eprintln!("plot written to {}", p.display());
    }
    if let Some(p) = &a.coverage_plot {
        let dirs: Vec<Vector3<f64>> = mags.iter().map(|b| fit.correct(b).normalize()).collect();
        orient_plot::save(&orient_plot::CoverageSpherePlot::new(dirs), p)?;
        eprintln!("coverage plot written to {}", p.display());
    }
    // The file: the magnetometer section of this model, the other sections from the base.
    let mut cal = a.out.base_file()?;
    let units = LogUnits {
        mag: raw_unit,
        ..LogUnits::default()
    };
    let full = ImuModel {
        mag: model,
        ..ImuModel::identity()
    };
    cal.magnetometer = CalFile::from_model(&full, &units).magnetometer;
    if let Some(s) = cal.magnetometer.as_mut()
        && counts
        && a.field_ut.is_none()
    {
        s.unit = MagUnit::Normalized;
    }
    a.out.save(
        cal,
        format!(
            "orient calibrate mag ({} fit, {} samples of {})",
            fit.kind,
            mags.len(),
            a.input.display()
        ),
    )
}
