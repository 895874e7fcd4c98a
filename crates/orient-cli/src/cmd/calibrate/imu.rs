//! `orient calibrate imu`: multi-position accelerometer calibration and gyro calibration from
//! the rotations between the poses (Tedaldi, Pretto, Menegatti, ICRA 2014).

use super::output::CalOutput;
use super::recording::{Needs, Recording, StaticOpts, fmt_matrix, fmt_vec, print_report};
use crate::cmd::common::InputOpts;
use anyhow::{Context, Result};
use orient_calib::accel_multipos::{
    AccelCalibConfig, AccelCalibration, AccelLogCalibration, calibrate_accel_from_log,
};
use orient_calib::gyro::{GyroCalibConfig, GyroCalibration};
use orient_calib::joint::JointConfig;
use orient_calib::session::{SessionConfig, calibrate_session};
use orient_core::Vector3;
use orient_core::models::ImuModel;
use orient_io::calfile::CalFile;
use orient_io::log::LogUnits;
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

/// Prints the threshold search of the accelerometer stage.
fn print_trials(res: &AccelLogCalibration) {
    let mg = 1000.0 / orient_core::STANDARD_GRAVITY;
    say!(
        "threshold search (× the initial rest's variance: poses, distinct orientations, \
         per-pose residual σ̂): {}",
        res.trials
            .iter()
            .map(|t| if t.sigma_per_pose.is_finite() {
                format!(
                    "{}×: {} ({}), {:.3} mg",
                    t.multiple,
                    t.poses,
                    t.distinct,
                    t.sigma_per_pose * mg
                )
            } else {
                format!("{}×: {} ({}), no fit", t.multiple, t.poses, t.distinct)
            })
            .collect::<Vec<_>>()
            .join("; ")
    );
}

/// Prints an accelerometer calibration.
fn print_accel(c: &AccelCalibration, unit: &str) {
    let s = c.model.intrinsic.sensitivity().eval(None);
    say!("  sensitivity {} {unit} per m/s²", fmt_vec(&s));
    say!("  bias        {} {unit}", fmt_vec(&c.bias));
    say!(
        "  misalignment α_yz {:+.4}°, α_zy {:+.4}°, α_zx {:+.4}°",
        c.misalignment_rad[0].to_degrees(),
        c.misalignment_rad[1].to_degrees(),
        c.misalignment_rad[2].to_degrees()
    );
}

/// Prints a gyro calibration.
fn print_gyro(g: &GyroCalibration, bias: &Vector3<f64>, unit: &str) {
    say!(
        "  sensitivity {} {unit} per rad/s",
        fmt_vec(&g.model.intrinsic.sensitivity().eval(None))
    );
    say!("  bias        {} {unit}", fmt_vec(bias));
    say!(
        "  misalignment M_g {}",
        fmt_matrix(g.model.intrinsic.misalignment())
    );
}

/// Runs `orient calibrate imu`.
pub fn run(a: Args) -> Result<()> {
    super::recording::check_plot_paths([&a.plot])?;
    a.out.check(
        &[Some(("input log", a.input.as_path()))],
        &[a.plot.as_deref().map(|p| ("--plot", p))],
    )?;
    anyhow::ensure!(
        a.gravity.is_finite() && a.gravity > 0.0,
        "--gravity must be positive m/s², not {}",
        a.gravity
    );
    let rec = Recording::read(
        &a.input,
        &a.input_opts,
        Needs {
            acc: true,
            gyr: !a.no_gyro,
            temp: false,
        },
    )?;
    let detect = a.statics.config(&rec)?;
    let multiples: Vec<f64> = (1..=10).map(f64::from).collect();
    let cfg = AccelCalibConfig {
        gravity_m_s2: a.gravity,
        ..AccelCalibConfig::default()
    };
    let unit = super::recording::value_unit(rec.units.acc);
    let mg = (1000.0 / orient_core::STANDARD_GRAVITY, "mg");
    let mut model = ImuModel::identity();
    let mut gyro_residuals = None;
    let accel_report;
    let poses;
    // Plot labels and the file's comment: Tedaldi's residuals, or the joint fit's.
    let mut labels = ("|a| - g", "gravity-direction error after each rotation");
    let mut method = "Tedaldi multi-position";
    if a.no_gyro {
        let res = calibrate_accel_from_log(&rec.acc, rec.rate_hz, &detect, &multiples, &cfg)
            .with_context(|| format!("accelerometer calibration of {}", rec.path.display()))?;
        print_trials(&res);
        let c = &res.calibration;
        say!(
            "accelerometer: {} static poses (threshold {}× the initial rest's variance), {} samples at {:.2} Hz",
            res.intervals.len(),
            res.threshold_multiple,
            rec.len(),
            rec.rate_hz
        );
        print_accel(c, &unit);
        print_report(&c.report, "|a| - g", mg);
        model.accel = c.model;
        accel_report = c.report.clone();
        poses = res.intervals.len();
    } else {
        let config = SessionConfig {
            detect,
            multiples,
            accel: cfg,
            gyro: GyroCalibConfig {
                nominal_rad_s_per_raw: a.gyro_nominal,
                ..GyroCalibConfig::default()
            },
            refine_edges: !a.no_refine_edges,
            joint: (!a.no_joint).then(|| JointConfig {
                gravity_m_s2: a.gravity,
                estimate_g_sensitivity: !a.no_g_sensitivity,
                ..JointConfig::default()
            }),
        };
        let res = calibrate_session(&rec.acc, &rec.gyr, &rec.t_s, rec.rate_hz, &config)
            .with_context(|| {
                format!("accelerometer + gyro calibration of {}", rec.path.display())
            })?;
        print_trials(&res.detection);
        for n in &res.notes {
            say!("{n}");
        }
        let c = &res.accel_tedaldi;
        say!(
            "accelerometer (Tedaldi, |a| = g): {} static poses (threshold {}× the initial rest's variance), {} samples at {:.2} Hz",
            res.intervals.len(),
            res.detection.threshold_multiple,
            rec.len(),
            rec.rate_hz
        );
        print_accel(c, &unit);
        print_report(&c.report, "|a| - g", mg);
        let gu = super::recording::value_unit(rec.units.gyr);
        let g = &res.gyro_tedaldi;
        say!(
            "gyroscope (Tedaldi): bias from the first {:.1} s at rest, scale and misalignment from {} rotations",
            a.statics.init_rest,
            g.report.per_pose.len()
        );
        print_gyro(g, &res.gyro_bias_rest, &gu);
        print_report(&g.report, "gravity direction after rotation", (1.0, "°"));
        if let Some(e) = &res.joint_error {
            say!("warning: joint refinement failed, Tedaldi's results are kept: {e}");
        }
        if let Some(j) = &res.joint {
            let sd = &j.std_dev;
            say!(
                "joint maximum likelihood (accelerometer means + gyro rotations): χ²/dof {:.3}, \
                 noise per sample: accelerometer {} {unit}, gyro {} {gu}",
                j.chi2_per_dof,
                fmt_vec(&j.accel_noise_raw),
                fmt_vec(&j.gyro_noise_raw)
            );
            say!("accelerometer (joint):");
            print_accel(&j.accel, &unit);
            say!(
                "  1σ: bias {} {unit}, scale {} ppm, misalignment ({:.4}, {:.4}, {:.4}) mrad",
                fmt_vec(&sd.accel_bias),
                fmt_vec(&(sd.accel_scale_rel * 1e6)),
                sd.accel_misalignment_rad[0] * 1e3,
                sd.accel_misalignment_rad[1] * 1e3,
                sd.accel_misalignment_rad[2] * 1e3
            );
            print_report(&j.accel.report, "3-D gravity residual", mg);
            say!("gyroscope (joint):");
            print_gyro(&j.gyro, &j.gyro_bias, &gu);
            say!(
                "  1σ: scale {} ppm, bias {} {gu}",
                fmt_vec(&(sd.gyro_scale_rel * 1e6)),
                fmt_vec(&sd.gyro_bias)
            );
            if !a.no_g_sensitivity {
                say!(
                    "  C_ag {} {gu} per m/s² (1σ at most {:.3e})",
                    fmt_matrix(&j.gyro.model.g_sensitivity),
                    sd.g_sensitivity_max
                );
            }
            print_report(&j.gyro.report, "rotation residual", (1.0, "°"));
        }
        if res.joint.is_none() || a.no_g_sensitivity {
            say!(
                "  note: the gyro bias includes the gyro's g-sensitivity at the initial pose; \
                 `orient calibrate gsens` separates them"
            );
        }
        if res.joint.is_some() {
            labels = (
                "3-D gravity residual",
                "rotation residual (integrated vs fitted)",
            );
            method = "Tedaldi multi-position + joint maximum likelihood";
        }
        let (ac, gc) = (res.accel(), res.gyro());
        model.accel = ac.model;
        model.gyro = gc.model;
        gyro_residuals = Some(gc.report.per_pose.iter().map(|p| p.residual).collect());
        accel_report = ac.report.clone();
        poses = res.intervals.len();
    }

    if let Some(p) = &a.plot {
        save_plot(p, &rec, &accel_report, gyro_residuals, labels)?;
    }

    let mut cal = a.out.base_file()?;
    let units = LogUnits {
        acc: rec.units.acc,
        gyr: rec.units.gyr,
        ..LogUnits::default()
    };
    let full = CalFile::from_model(&model, &units);
    cal.accelerometer = full.accelerometer;
    if !a.no_gyro {
        cal.gyroscope = full.gyroscope;
    }
    a.out.save(
        cal,
        format!(
            "orient calibrate imu ({method}, {} poses of {})",
            poses,
            rec.path.display()
        ),
    )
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
