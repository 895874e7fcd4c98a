//! `orient calibrate imu`: multi-position accelerometer calibration and gyro calibration from
//! the rotations between the poses (Tedaldi, Pretto, Menegatti, ICRA 2014; AN-1008 eq. 2 and
//! 5), refined jointly by maximum likelihood ([`orient_calib::session`]), with the report the
//! command prints and the calibration file it writes.

use super::recording::{Recording, StaticOptions, fmt_matrix, fmt_vec, report_lines, value_unit};
use anyhow::{Context, Result};
use orient_calib::QualityReport;
use orient_calib::accel_multipos::{
    AccelCalibConfig, AccelCalibration, AccelLogCalibration, calibrate_accel_from_log,
};
use orient_calib::gyro::{GyroCalibConfig, GyroCalibration};
use orient_calib::joint::JointConfig;
use orient_calib::session::{SessionCalibration, SessionConfig, calibrate_session};
use orient_core::Vector3;
use orient_core::models::ImuModel;
use orient_io::calfile::CalFile;
use orient_io::log::LogUnits;

/// Options of [`calibrate_imu`] (the flags of `orient calibrate imu`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuOptions {
    /// How the static poses are found.
    pub statics: StaticOptions,
    /// Local magnitude of gravity, m/s².
    pub gravity_m_s2: f64,
    /// Calibrate the gyro too (else the accelerometer only).
    pub gyro: bool,
    /// The joint accelerometer + gyro maximum-likelihood refinement after Tedaldi's stages.
    pub joint: bool,
    /// Estimate the gyro's g-sensitivity `C_ag` in the joint refinement (else held at zero).
    pub g_sensitivity: bool,
    /// Move the pose edges to where the gyro sees the motion start and stop.
    pub refine_edges: bool,
    /// Nominal gyro scale, rad/s per raw unit (data sheet); searched when `None`.
    pub gyro_nominal: Option<f64>,
}

impl Default for ImuOptions {
    fn default() -> Self {
        Self {
            statics: StaticOptions::default(),
            gravity_m_s2: orient_core::STANDARD_GRAVITY,
            gyro: true,
            joint: true,
            g_sensitivity: true,
            refine_edges: true,
            gyro_nominal: None,
        }
    }
}

/// The stages that ran.
#[derive(Clone, Debug)]
pub enum ImuStages {
    /// The accelerometer alone (Tedaldi's first stage with the threshold search).
    AccelOnly(Box<AccelLogCalibration>),
    /// The whole session: both Tedaldi stages and, when asked and successful, the joint fit.
    Session(Box<SessionCalibration>),
}

/// An accelerometer (and gyro) calibration with the report of `orient calibrate imu`.
#[derive(Clone, Debug)]
pub struct ImuCalibration {
    /// What ran, with every intermediate result.
    pub stages: ImuStages,
    /// The model written to the file (the joint fit's where it ran, else Tedaldi's).
    pub model: ImuModel<f64>,
    /// Whether the gyro was calibrated (its section is written).
    pub gyro: bool,
    /// Static poses used.
    pub poses: usize,
    /// The raw units of the recording (the file's `raw_unit`s).
    pub units: LogUnits,
    /// The recording's name.
    pub name: String,
    /// The method the file's metadata names.
    pub method_name: &'static str,
    /// Labels of the accelerometer and gyro residuals (for plots).
    pub labels: (&'static str, &'static str),
    /// The lines `orient calibrate imu` prints.
    pub report: Vec<String>,
}

/// The threshold-search line of the accelerometer stage.
fn trials_line(res: &AccelLogCalibration) -> String {
    let mg = 1000.0 / orient_core::STANDARD_GRAVITY;
    format!(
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
    )
}

fn accel_lines(out: &mut Vec<String>, c: &AccelCalibration, unit: &str) {
    let s = c.model.intrinsic.sensitivity().eval(None);
    out.push(format!("  sensitivity {} {unit} per m/s²", fmt_vec(&s)));
    out.push(format!("  bias        {} {unit}", fmt_vec(&c.bias)));
    out.push(format!(
        "  misalignment α_yz {:+.4}°, α_zy {:+.4}°, α_zx {:+.4}°",
        c.misalignment_rad[0].to_degrees(),
        c.misalignment_rad[1].to_degrees(),
        c.misalignment_rad[2].to_degrees()
    ));
}

fn gyro_lines(out: &mut Vec<String>, g: &GyroCalibration, bias: &Vector3<f64>, unit: &str) {
    out.push(format!(
        "  sensitivity {} {unit} per rad/s",
        fmt_vec(&g.model.intrinsic.sensitivity().eval(None))
    ));
    out.push(format!("  bias        {} {unit}", fmt_vec(bias)));
    out.push(format!(
        "  misalignment M_g {}",
        fmt_matrix(g.model.intrinsic.misalignment())
    ));
}

/// Calibrates the accelerometer (and gyro) of a multi-position session as `orient calibrate
/// imu` does. Sessions that cannot determine the parameters (too few distinct orientations,
/// no initial rest, the sensor moving in it) are refused with what to record instead.
pub fn calibrate_imu(rec: &Recording, opts: &ImuOptions) -> Result<ImuCalibration> {
    anyhow::ensure!(
        opts.gravity_m_s2.is_finite() && opts.gravity_m_s2 > 0.0,
        "{} must be positive m/s², not {}",
        crate::options::opt("gravity"),
        opts.gravity_m_s2
    );
    let name = rec.path.display().to_string();
    let detect = opts.statics.config(rec)?;
    let multiples: Vec<f64> = (1..=10).map(f64::from).collect();
    let cfg = AccelCalibConfig {
        gravity_m_s2: opts.gravity_m_s2,
        ..AccelCalibConfig::default()
    };
    let unit = value_unit(rec.units.acc);
    let mg = (1000.0 / orient_core::STANDARD_GRAVITY, "mg");
    let mut model = ImuModel::identity();
    let mut out = Vec::new();
    let mut labels = ("|a| - g", "gravity-direction error after each rotation");
    let mut method_name = "Tedaldi multi-position";
    let (stages, poses) = if !opts.gyro {
        let res = calibrate_accel_from_log(&rec.acc, rec.rate_hz, &detect, &multiples, &cfg)
            .with_context(|| format!("accelerometer calibration of {name}"))?;
        out.push(trials_line(&res));
        let c = &res.calibration;
        out.push(format!(
            "accelerometer: {} static poses (threshold {}× the initial rest's variance), {} samples at {:.2} Hz",
            res.intervals.len(),
            res.threshold_multiple,
            rec.len(),
            rec.rate_hz
        ));
        accel_lines(&mut out, c, &unit);
        out.extend(report_lines(&c.report, "|a| - g", mg));
        model.accel = c.model;
        let poses = res.intervals.len();
        (ImuStages::AccelOnly(Box::new(res)), poses)
    } else {
        let config = SessionConfig {
            detect,
            multiples,
            accel: cfg,
            gyro: GyroCalibConfig {
                nominal_rad_s_per_raw: opts.gyro_nominal,
                ..GyroCalibConfig::default()
            },
            refine_edges: opts.refine_edges,
            joint: opts.joint.then(|| JointConfig {
                gravity_m_s2: opts.gravity_m_s2,
                estimate_g_sensitivity: opts.g_sensitivity,
                ..JointConfig::default()
            }),
        };
        let res = calibrate_session(&rec.acc, &rec.gyr, &rec.t_s, rec.rate_hz, &config)
            .with_context(|| format!("accelerometer + gyro calibration of {name}"))?;
        out.push(trials_line(&res.detection));
        out.extend(res.notes.iter().cloned());
        let c = &res.accel_tedaldi;
        out.push(format!(
            "accelerometer (Tedaldi, |a| = g): {} static poses (threshold {}× the initial rest's variance), {} samples at {:.2} Hz",
            res.intervals.len(),
            res.detection.threshold_multiple,
            rec.len(),
            rec.rate_hz
        ));
        accel_lines(&mut out, c, &unit);
        out.extend(report_lines(&c.report, "|a| - g", mg));
        let gu = value_unit(rec.units.gyr);
        let g = &res.gyro_tedaldi;
        out.push(format!(
            "gyroscope (Tedaldi): bias from the first {:.1} s at rest, scale and misalignment from {} rotations",
            opts.statics.init_rest_s,
            g.report.per_pose.len()
        ));
        gyro_lines(&mut out, g, &res.gyro_bias_rest, &gu);
        out.extend(report_lines(
            &g.report,
            "gravity direction after rotation",
            (1.0, "°"),
        ));
        if let Some(e) = &res.joint_error {
            out.push(format!(
                "warning: joint refinement failed, Tedaldi's results are kept: {e}"
            ));
        }
        if let Some(j) = &res.joint {
            let sd = &j.std_dev;
            out.push(format!(
                "joint maximum likelihood (accelerometer means + gyro rotations): χ²/dof {:.3}, \
                 noise per sample: accelerometer {} {unit}, gyro {} {gu}",
                j.chi2_per_dof,
                fmt_vec(&j.accel_noise_raw),
                fmt_vec(&j.gyro_noise_raw)
            ));
            out.push("accelerometer (joint):".into());
            accel_lines(&mut out, &j.accel, &unit);
            out.push(format!(
                "  1σ: bias {} {unit}, scale {} ppm, misalignment ({:.4}, {:.4}, {:.4}) mrad",
                fmt_vec(&sd.accel_bias),
                fmt_vec(&(sd.accel_scale_rel * 1e6)),
                sd.accel_misalignment_rad[0] * 1e3,
                sd.accel_misalignment_rad[1] * 1e3,
                sd.accel_misalignment_rad[2] * 1e3
            ));
            out.extend(report_lines(&j.accel.report, "3-D gravity residual", mg));
            out.push("gyroscope (joint):".into());
            gyro_lines(&mut out, &j.gyro, &j.gyro_bias, &gu);
            out.push(format!(
                "  1σ: scale {} ppm, bias {} {gu}",
                fmt_vec(&(sd.gyro_scale_rel * 1e6)),
                fmt_vec(&sd.gyro_bias)
            ));
            if opts.g_sensitivity {
                out.push(format!(
                    "  C_ag {} {gu} per m/s² (1σ at most {:.3e})",
                    fmt_matrix(&j.gyro.model.g_sensitivity),
                    sd.g_sensitivity_max
                ));
            }
            out.extend(report_lines(
                &j.gyro.report,
                "rotation residual",
                (1.0, "°"),
            ));
        }
        if res.joint.is_none() || !opts.g_sensitivity {
            out.push(
                "  note: the gyro bias includes the gyro's g-sensitivity at the initial pose; \
                 `orient calibrate gsens` separates them"
                    .into(),
            );
        }
        if res.joint.is_some() {
            labels = (
                "3-D gravity residual",
                "rotation residual (integrated vs fitted)",
            );
            method_name = "Tedaldi multi-position + joint maximum likelihood";
        }
        model.accel = res.accel().model;
        model.gyro = res.gyro().model;
        let poses = res.intervals.len();
        (ImuStages::Session(Box::new(res)), poses)
    };
    Ok(ImuCalibration {
        stages,
        model,
        gyro: opts.gyro,
        poses,
        units: LogUnits {
            acc: rec.units.acc,
            gyr: rec.units.gyr,
            ..LogUnits::default()
        },
        name,
        method_name,
        labels,
        report: out,
    })
}

impl ImuCalibration {
    /// The final accelerometer calibration (the joint fit's where it ran).
    pub fn accel(&self) -> &AccelCalibration {
        match &self.stages {
            ImuStages::AccelOnly(r) => &r.calibration,
            ImuStages::Session(s) => s.accel(),
        }
    }

    /// The final gyro calibration, when the gyro was calibrated.
    pub fn gyro_calibration(&self) -> Option<&GyroCalibration> {
        match &self.stages {
            ImuStages::AccelOnly(_) => None,
            ImuStages::Session(s) => Some(s.gyro()),
        }
    }

    /// The final accelerometer quality report.
    pub fn accel_report(&self) -> &QualityReport {
        &self.accel().report
    }

    /// The static intervals used (sample index ranges).
    pub fn intervals(&self) -> &[orient_calib::static_detect::StaticInterval] {
        match &self.stages {
            ImuStages::AccelOnly(r) => &r.intervals,
            ImuStages::Session(s) => &s.intervals,
        }
    }

    /// The calibration file: the accelerometer section (and the gyroscope's when the gyro was
    /// calibrated) of this model, the other sections from `base`, the metadata naming the
    /// method.
    pub fn cal_file(&self, base: CalFile) -> CalFile {
        let mut cal = base;
        let full = CalFile::from_model(&self.model, &self.units);
        cal.accelerometer = full.accelerometer;
        if self.gyro {
            cal.gyroscope = full.gyroscope;
        }
        super::stamp(&mut cal, self.method());
        cal
    }

    /// The method the file's metadata names.
    pub fn method(&self) -> String {
        format!(
            "orient calibrate imu ({}, {} poses of {})",
            self.method_name, self.poses, self.name
        )
    }
}
