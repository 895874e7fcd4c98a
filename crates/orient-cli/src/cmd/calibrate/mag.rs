//! `orient calibrate mag`: hard and soft iron from a recording over many orientations.

use super::output::CalOutput;
use crate::cmd::common::InputOpts;
use crate::progress;
use anyhow::Result;
use orient::calibrate::{MagOptions, MagRecording, calibrate_mag, parse_fit_kind};
use orient_calib::mag::{self, Um7ExportOptions};
use orient_core::Vector3;
use orient_io::log::units::ColumnUnit;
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

/// Runs `orient calibrate mag` ([`orient::calibrate::calibrate_mag`]).
pub fn run(a: Args) -> Result<()> {
    super::recording::check_plot_paths([&a.plot, &a.coverage_plot])?;
    a.out.check(
        &[Some(("input log", a.input.as_path()))],
        &[
            a.plot.as_deref().map(|p| ("--plot", p)),
            a.coverage_plot.as_deref().map(|p| ("--coverage-plot", p)),
        ],
    )?;
    let opts = MagOptions {
        kind: parse_fit_kind(&a.kind)?,
        field_ut: a.field_ut,
        refine: !a.no_refine,
        outliers: !a.no_outliers,
        align: a.align,
    };
    let mut rows = progress::RowProgress::for_input(&a.input, "reading");
    let rec = MagRecording::read(&a.input, &a.input_opts.spec(), a.align, &mut || rows.tick());
    rows.finish();
    let rec = rec?;
    for w in &rec.warnings {
        eprintln!("{w}");
    }
    let res = calibrate_mag(&rec, &opts)?;
    for line in &res.report {
        say!("{line}");
    }
    let (fit, model) = (&res.fit, &res.model);
    if a.um7 {
        let regs = mag::um7_registers(
            model,
            None,
            &Um7ExportOptions::unit_norm_mag(fit.field_strength),
        )?;
        say!("{}", mag::um7_listing(&regs));
    }
    let mags = || rec.mag.iter().flatten();
    if let Some(p) = &a.plot {
        let corrected: Vec<Vector3<f64>> = mags().map(|b| res.correct(b)).collect();
        let mut plot = orient_plot::MagCalibrationPlot::new(mags().copied().collect(), corrected);
        plot.title = format!("Magnetometer calibration: {}", a.input.display());
        plot.fit = Some(orient_plot::Ellipsoid::from_soft_iron(
            fit.hard_iron,
            fit.soft_iron,
            fit.field_strength,
        )?);
        plot.field = Some(fit.field_strength);
        if rec.unit.is_raw() {
            // Raw counts in, normalised field out: neither is µT.
            plot.unit = "a.u.".into();
        }
        orient_plot::save(&plot, p)?;
        eprintln!("plot written to {}", p.display());
    }
    if let Some(p) = &a.coverage_plot {
        let dirs: Vec<Vector3<f64>> = mags().map(|b| fit.correct(b).normalize()).collect();
        orient_plot::save(&orient_plot::CoverageSpherePlot::new(dirs), p)?;
        eprintln!("coverage plot written to {}", p.display());
    }
    // The file: the magnetometer section of this model, the other sections from the base.
    let cal = res.cal_file(a.out.base_file()?);
    a.out.save(cal, res.method())
}
