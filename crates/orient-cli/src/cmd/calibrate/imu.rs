//! `orient calibrate imu`: multi-position accelerometer calibration and gyro calibration from
//! the rotations between the poses (Tedaldi, Pretto, Menegatti, ICRA 2014).

use super::output::CalOutput;
use super::recording::{Needs, Recording, StaticOpts};
use crate::cmd::common::InputOpts;
use anyhow::Result;
use orient::calibrate::{ImuOptions, calibrate_imu};
use std::path::PathBuf;

/// The long help of the subcommand (set on the subcommand, where the short help is too).
pub const LONG_ABOUT: &str =
    "Accelerometer and gyro bias, scale and misalignment from a multi-position session \
(Tedaldi, Pretto, Menegatti, ICRA 2014; AN-1008 eq. 2 and 5).

Record: the sensor at rest for --init-rest seconds (30-50 s), then 12 or more static poses of \
2-5 s each (every axis up, down and tilted; hand-held is fine if it stays still), turning the \
sensor by hand from pose to pose. Static poses are found by the accelerometer variance (the \
threshold is searched over 1-10× the initial rest's variance); the accelerometer terms minimise \
the deviation of |a| from gravity over the poses (each pose weighted by its samples); the gyro \
bias is the mean of the initial rest, and its scale and misalignment make the integrated rotation \
between consecutive poses carry the measured gravity direction onto the next one. Of the \
thresholds tried, the fits whose per-pose residual per degree of freedom (sigma) is within 1.5x \
the median are kept (the others reach into the motion), then those with the most distinct \
orientations (a low threshold drops poses), then the smallest sigma.

With the gyro, the pose edges are then moved to where the gyro sees the motion start and stop \
(--no-refine-edges to keep the accelerometer's), and both sensors are refined jointly by \
maximum likelihood (--no-joint to skip): accelerometer terms, gyro terms, gyro bias and \
g-sensitivity C_ag (--no-g-sensitivity holds it at zero), and every pose's orientation, fitted \
to each pose's mean specific force (3-D, not only its norm), each pose's gyro mean and the \
gyro-integrated rotation between consecutive poses, each weighted by its noise. On a 36-pose \
session this narrows the accelerometer errors by 15-25 % (simulated).

The report gives the residuals (|a| - g per pose in mg, gravity-direction error per rotation in \
degrees), the condition number, the dilution of precision of every parameter (a parameter the \
poses do not determine is held at zero and reported), and warnings. Raw units are those of the \
log (e.g. counts with --units acc=counts,gyr=counts); the calibrated output is m/s² and rad/s, the \
gyro expressed in the accelerometer's axes.";

/// Arguments of `orient calibrate imu`.
#[derive(clap::Args)]
pub struct Args {
    /// The recording (CSV with acc_* and gyr_* columns and a time column, or --rate).
    pub input: PathBuf,
    #[command(flatten)]
    pub input_opts: InputOpts,
    #[command(flatten)]
    pub out: CalOutput,
    #[command(flatten)]
    pub statics: StaticOpts,
    /// Local magnitude of gravity, m/s² (9.80665 by default; a gravity model gives ±0.03).
    #[arg(long, value_name = "M_S2", default_value_t = orient_core::STANDARD_GRAVITY)]
    pub gravity: f64,
    /// Calibrate the accelerometer only (the gyroscope section of the file is kept).
    #[arg(long)]
    pub no_gyro: bool,
    /// Skip the joint accelerometer + gyro maximum-likelihood refinement (keep Tedaldi's two
    /// stages).
    #[arg(long)]
    pub no_joint: bool,
    /// In the joint refinement, hold the gyro's g-sensitivity C_ag at zero (by default it is
    /// estimated from the static gyro means and the rotations and written to the file).
    #[arg(long)]
    pub no_g_sensitivity: bool,
    /// Keep the accelerometer-detected pose edges (do not move them with the gyro).
    #[arg(long)]
    pub no_refine_edges: bool,
    /// Nominal gyro scale, rad/s per raw unit (data sheet); searched when absent.
    #[arg(long, value_name = "RAD_S")]
    pub gyro_nominal: Option<f64>,
    /// Plot the per-pose accelerometer residuals (and per-rotation gyro residuals) (.png/.svg).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
}

/// Runs `orient calibrate imu` ([`orient::calibrate::calibrate_imu`]).
pub fn run(a: Args) -> Result<()> {
    super::recording::check_plot_paths([&a.plot])?;
    a.out.check(
        &[Some(("input log", a.input.as_path()))],
        &[a.plot.as_deref().map(|p| ("--plot", p))],
    )?;
    let rec = super::recording::read(
        &a.input,
        &a.input_opts,
        Needs {
            acc: true,
            gyr: !a.no_gyro,
            temp: false,
        },
    )?;
    let opts = ImuOptions {
        statics: a.statics.options(),
        gravity_m_s2: a.gravity,
        gyro: !a.no_gyro,
        joint: !a.no_joint,
        g_sensitivity: !a.no_g_sensitivity,
        refine_edges: !a.no_refine_edges,
        gyro_nominal: a.gyro_nominal,
    };
    let res = calibrate_imu(&rec, &opts)?;
    for line in &res.report {
        say!("{line}");
    }
    if let Some(p) = &a.plot {
        let gyro_residuals = res
            .gyro_calibration()
            .map(|g| g.report.per_pose.iter().map(|p| p.residual).collect());
        save_plot(p, &rec, res.accel_report(), gyro_residuals, res.labels)?;
    }
    let cal = res.cal_file(a.out.base_file()?);
    a.out.save(cal, res.method())
}

fn save_plot(
    path: &std::path::Path,
    rec: &Recording,
    acc_report: &orient_calib::QualityReport,
    gyro_residuals: Option<Vec<f64>>,
    (acc_label, gyro_label): (&str, &str),
) -> Result<()> {
    let mg = 1000.0 / orient_core::STANDARD_GRAVITY;
    let label = |start: usize| format!("{:.0}s", rec.t_s.get(start).copied().unwrap_or(0.0));
    let acc_plot = orient_plot::PoseResidualPlot {
        title: format!("Accelerometer {acc_label} per pose: {}", rec.path.display()),
        y_label: format!("{acc_label} [mg]"),
        pose_labels: acc_report.per_pose.iter().map(|p| label(p.start)).collect(),
        series: vec![orient_plot::ResidualSeries {
            name: "after calibration".into(),
            values: acc_report
                .per_pose
                .iter()
                .map(|p| p.residual * mg)
                .collect(),
        }],
        threshold: Some(acc_report.rms_residual * mg * 3.0),
    };
    orient_plot::save(&acc_plot, path)?;
    eprintln!("plot written to {}", path.display());
    if let Some(res) = gyro_residuals {
        let gp = sibling(path, "gyro");
        let n = res.len();
        let plot = orient_plot::PoseResidualPlot {
            title: format!("Gyro: {gyro_label}: {}", rec.path.display()),
            y_label: format!("{gyro_label} [°]"),
            pose_labels: (1..=n).map(|i| format!("{i}->{}", i + 1)).collect(),
            series: vec![orient_plot::ResidualSeries {
                name: "after calibration".into(),
                values: res,
            }],
            threshold: None,
        };
        orient_plot::save(&plot, &gp)?;
        eprintln!("gyro plot written to {}", gp.display());
    }
    Ok(())
}

/// `dir/name-suffix.ext` beside `path`.
pub fn sibling(path: &std::path::Path, suffix: &str) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = path
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    path.with_file_name(format!("{stem}-{suffix}{ext}"))
}
