//! `orient calibrate allan`: the overlapping Allan deviation of each axis of a static recording
//! and the noise terms an orientation filter needs (IEEE Std 952-1997 Annex C; El-Sheimy, Hou,
//! Niu 2008), with the report the command prints and the estimator files it exports.

use super::recording::{Recording, moved_at};
use crate::options::{self, flag, opt_val};
use anyhow::{Context, Result, bail};
use orient_calib::allan::{
    AllanPoint, NoiseIdentification, allan_deviation, identify_noise, log_spaced_taus,
};
use orient_calib::noise_export::{ExportFormat, ImuNoiseParams, SensorNoise, render};
use orient_io::log::units::ColumnUnit;

/// Options of [`allan`] (the flags of `orient calibrate allan`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AllanOptions {
    /// Analyse the gyro.
    pub gyro: bool,
    /// Analyse the accelerometer.
    pub accel: bool,
    /// τ values per decade.
    pub points_per_decade: usize,
    /// Analyse the log even though the sensor moved or tilted in it (the result then includes
    /// the motion); else such a log is refused.
    pub allow_motion: bool,
}

impl Default for AllanOptions {
    fn default() -> Self {
        Self {
            gyro: true,
            accel: false,
            points_per_decade: 10,
            allow_motion: false,
        }
    }
}

/// One axis' curve and noise terms.
#[derive(Clone, Debug, PartialEq)]
pub struct AllanAxis {
    /// The Allan deviation curve, in the unit of the samples.
    pub points: Vec<AllanPoint>,
    /// The noise terms identified on it.
    pub noise: NoiseIdentification,
}

/// One sensor's three axes.
#[derive(Clone, Debug, PartialEq)]
pub struct AllanSensor {
    /// x, y, z.
    pub axes: Vec<AllanAxis>,
    /// The unit of the samples (`rad/s`, `m/s²`, or the raw unit).
    pub unit: String,
    /// Whether the unit is physical (SI), so the terms convert to °/h, µg, ….
    pub physical: bool,
}

impl AllanSensor {
    /// The mean white-noise coefficient over the axes that have one, unit/√Hz.
    pub fn mean_white_noise(&self) -> Option<f64> {
        let n: Vec<f64> = self
            .axes
            .iter()
            .filter_map(|r| r.noise.white.map(|f| f.coefficient))
            .collect();
        (!n.is_empty()).then(|| n.iter().sum::<f64>() / n.len() as f64)
    }

    /// The mean terms of the axes for an estimator's file (physical units only).
    pub fn export_terms(&self) -> Option<SensorNoise> {
        if !self.physical {
            return None;
        }
        let axes: Vec<_> = self
            .axes
            .iter()
            .map(|r| (&r.noise, r.points.as_slice()))
            .collect();
        SensorNoise::from_axes(&axes)
    }
}

/// An Allan analysis with the report of `orient calibrate allan`.
#[derive(Clone, Debug)]
pub struct AllanResult {
    /// The gyro's curves and terms, when analysed.
    pub gyro: Option<AllanSensor>,
    /// The accelerometer's, when analysed.
    pub accel: Option<AllanSensor>,
    /// Sampling rate, Hz.
    pub rate_hz: f64,
    /// Samples analysed.
    pub samples: usize,
    /// Duration, s.
    pub duration_s: f64,
    /// When the sensor moved or tilted (with `allow_motion`), s.
    pub moved_at_s: Option<f64>,
    /// The recording's name.
    pub name: String,
    /// The IMU topic of a robot recording.
    pub imu_topic: Option<String>,
    /// The lines `orient calibrate allan` prints.
    pub report: Vec<String>,
}

/// One sensor's analysis (its samples `samples` in `unit`, as read), its lines added to
/// `report`.
fn sensor(
    rec: &Recording,
    samples: &[orient_core::Vector3<f64>],
    rep: &Report,
    unit: impl ColumnUnit + std::fmt::Display,
    opts: &AllanOptions,
    progress: &mut dyn FnMut(&str, usize),
    report: &mut Vec<String>,
) -> Result<AllanSensor> {
    let axes = analyse(
        rec,
        |i, k| samples[i][k],
        rep.what,
        opts.points_per_decade,
        progress,
    )?;
    let physical = !unit.is_raw();
    let s = AllanSensor {
        axes,
        // The reader delivers physical units in SI.
        unit: if physical {
            rep.si_unit.to_string()
        } else {
            unit.to_string()
        },
        physical,
    };
    noise_lines(report, rep, &s, rec.rate_hz);
    Ok(s)
}

fn analyse(
    rec: &Recording,
    pick: impl Fn(usize, usize) -> f64,
    what: &str,
    points_per_decade: usize,
    progress: &mut dyn FnMut(&str, usize),
) -> Result<Vec<AllanAxis>> {
    let n = rec.len();
    // 9 clusters at the longest τ: the last, nearly single-cluster points are too noisy.
    let taus = log_spaced_taus(rec.rate_hz, n, points_per_decade, 9);
    if taus.len() < 3 {
        bail!(
            "{}: {n} samples at {:.2} Hz are too few for an Allan deviation; record the sensor \
             at rest for at least several minutes (hours to see the bias instability)",
            rec.path.display(),
            rec.rate_hz
        );
    }
    let mut out = Vec::new();
    for axis in 0..3 {
        progress(what, axis);
        let samples: Vec<f64> = (0..n).map(|i| pick(i, axis)).collect();
        let points = allan_deviation(&samples, rec.rate_hz, &taus)
            .with_context(|| format!("{what} axis {axis}"))?;
        let noise = identify_noise(&points).with_context(|| format!("{what} axis {axis}"))?;
        out.push(AllanAxis { points, noise });
    }
    progress(what, 3);
    Ok(out)
}

fn opt(v: Option<f64>, prec: usize) -> String {
    v.map_or_else(|| "—".to_string(), |v| format!("{v:.prec$}"))
}

/// What differs between the gyro and the accelerometer reports.
struct Report {
    /// The sensor in progress and error messages.
    what: &'static str,
    /// The SI unit the reader delivers physical values in.
    si_unit: &'static str,
    /// Heading of the block.
    sensor: &'static str,
    /// Name of the filter setting on the last line.
    setting: &'static str,
    /// Label of the random-walk term in raw units.
    random_walk: &'static str,
    /// The per-axis line in physical units, after `axis: ` (the bias-instability τ and the
    /// upper-bound remark are passed in).
    physical: fn(&AllanAxis, f64, &str) -> String,
}

const GYRO: Report = Report {
    what: "gyro",
    si_unit: "rad/s",
    sensor: "gyroscope",
    setting: "gyro",
    random_walk: "rate random walk",
    physical: |r, tau, ub| {
        let g = r.noise.gyro();
        format!(
            "white noise {} °/s/√Hz = ARW {} °/√h; bias instability {:.3} °/h at τ {}{ub}; rate random walk {} °/h/√h",
            opt(g.arw_rad_s_sqrt_hz.map(f64::to_degrees), 5),
            opt(g.arw_deg_sqrt_h, 4),
            g.bias_instability_deg_h,
            fmt_tau(tau),
            opt(g.rrw_deg_h_sqrt_h, 2)
        )
    },
};

const ACCEL: Report = Report {
    what: "accelerometer",
    si_unit: "m/s²",
    sensor: "accelerometer",
    setting: "accelerometer",
    random_walk: "random walk",
    physical: |r, tau, ub| {
        let a = r.noise.accel();
        format!(
            "white noise {} µg/√Hz = VRW {} m/s/√h; bias instability {:.1} µg at τ {}{ub}; acceleration random walk {} m/s³/√Hz",
            opt(a.vrw_ug_sqrt_hz, 1),
            opt(a.vrw_m_s_sqrt_h, 5),
            a.bias_instability_ug,
            fmt_tau(tau),
            opt(a.arw_m_s3_sqrt_hz, 7)
        )
    },
};

/// A τ for a report line: milliseconds below a second, else seconds.
fn fmt_tau(tau: f64) -> String {
    if tau < 1.0 {
        format!("{:.0} ms", tau * 1e3)
    } else {
        format!("{tau:.0} s")
    }
}

fn noise_lines(out: &mut Vec<String>, rep: &Report, s: &AllanSensor, rate: f64) {
    let res = &s.axes;
    let unit = &s.unit;
    out.push(format!(
        "{} (τ from {:.3} s to {:.1} s):",
        rep.sensor,
        res[0].points[0].tau_s,
        res[0].points.last().map_or(0.0, |p| p.tau_s)
    ));
    for (axis, r) in ["x", "y", "z"].iter().zip(res) {
        let b = &r.noise.bias_instability;
        let ub = if b.upper_bound {
            " (upper bound: still falling)"
        } else if b.tau_s <= r.points[0].tau_s {
            " (not identified: the curve rises from the shortest τ)"
        } else {
            ""
        };
        let line = if s.physical {
            (rep.physical)(r, b.tau_s, ub)
        } else {
            format!(
                "white noise {} {unit}/√Hz; bias instability {:.4e} {unit} at τ {}{ub}; {} {} {unit}/√s",
                opt(r.noise.white.map(|f| f.coefficient), 5),
                b.value,
                fmt_tau(b.tau_s),
                rep.random_walk,
                opt(r.noise.rate_random_walk.map(|f| f.coefficient), 6)
            )
        };
        out.push(format!("  {axis}: {line}"));
    }
    if let Some(mean) = s.mean_white_noise() {
        if rep.setting == "gyro" && unit == "rad/s" {
            // The EKF's setting is in °/s/√Hz: give the value and the line to pass.
            let dps = mean.to_degrees();
            out.push(format!(
                "  filter settings: gyro noise density {dps:.3e} °/s/√Hz (mean of the axes; \
                 {mean:.3e} rad/s/√Hz = {:.3e} °/s per sample at {rate:.1} Hz): \
                 orient fuse … --set gyro_noise_dps_rt_hz={dps:.4e}",
                dps * rate.sqrt()
            ));
            return;
        }
        out.push(format!(
            "  filter settings: {} noise density {:.3e} {unit}/√Hz (mean of the axes) = {:.3e} {unit} per sample at {rate:.1} Hz",
            rep.setting,
            mean,
            mean * rate.sqrt()
        ));
    }
}

/// The Allan analysis of `orient calibrate allan` on a static recording (calibrated first, if
/// it is to be analysed in physical units: [`Recording::apply`]). A log that is too short, or
/// in which the sensor moved (unless `allow_motion`), is refused with what to record instead.
/// `progress(sensor, axis)` is called before each axis and with axis 3 after the last.
pub fn allan_with_progress(
    rec: &Recording,
    opts: &AllanOptions,
    progress: &mut dyn FnMut(&str, usize),
) -> Result<AllanResult> {
    anyhow::ensure!(
        opts.points_per_decade > 0,
        "{} must be at least 1",
        options::opt("points-per-decade")
    );
    anyhow::ensure!(
        opts.gyro || opts.accel,
        "nothing to analyse: choose the gyro, the accelerometer or both"
    );
    for (want, has, what) in [
        (opts.gyro, rec.has_gyr, "gyro"),
        (opts.accel, rec.has_acc, "accelerometer"),
    ] {
        if want && !has {
            bail!("{}: no {what} samples to analyse", rec.path.display());
        }
    }
    let name = rec.path.display().to_string();
    let dur = rec.duration_s();
    let mut report = vec![format!(
        "{name}: {} samples, {dur:.1} s at {:.2} Hz",
        rec.len(),
        rec.rate_hz
    )];
    let moved = if rec.has_acc {
        moved_at(&rec.acc, &rec.t_s, rec.rate_hz)
    } else {
        None
    };
    if let Some(t) = moved {
        if !opts.allow_motion {
            bail!(
                "{name}: the sensor moved or tilted near t = {t:.1} s: the Allan deviation of a \
                 moving sensor measures the motion, not the noise. Record it still (on a solid \
                 surface) or cut the log to the still part; {} analyses it anyway",
                flag("allow-motion")
            );
        }
        report.push(format!(
            "warning: the sensor moved or tilted near t = {t:.1} s: the Allan deviation assumes \
             rest; record it still (on a solid surface) or cut the log to the still part"
        ));
    }
    let gyro = opts
        .gyro
        .then(|| {
            sensor(
                rec,
                &rec.gyr,
                &GYRO,
                rec.units.gyr,
                opts,
                progress,
                &mut report,
            )
        })
        .transpose()?;
    let accel = opts
        .accel
        .then(|| {
            sensor(
                rec,
                &rec.acc,
                &ACCEL,
                rec.units.acc,
                opts,
                progress,
                &mut report,
            )
        })
        .transpose()?;
    if dur < 600.0 {
        report.push(format!(
            "note: {dur:.0} s is short for noise identification: the bias instability needs hours \
             of rest to show; treat it as an upper bound"
        ));
    }
    Ok(AllanResult {
        gyro,
        accel,
        rate_hz: rec.rate_hz,
        samples: rec.len(),
        duration_s: dur,
        moved_at_s: moved,
        name,
        imu_topic: rec.imu_topic.clone(),
        report,
    })
}

/// [`allan_with_progress`] without progress.
pub fn allan(rec: &Recording, opts: &AllanOptions) -> Result<AllanResult> {
    allan_with_progress(rec, opts, &mut |_, _| {})
}

impl AllanResult {
    /// The gyro noise density for the EKF, °/s/√Hz (`orient fuse --set
    /// gyro_noise_dps_rt_hz=…`): the mean white noise of the axes, when the gyro was analysed
    /// in physical units.
    pub fn gyro_noise_dps_rt_hz(&self) -> Option<f64> {
        let g = self.gyro.as_ref().filter(|g| g.physical)?;
        g.mean_white_noise().map(f64::to_degrees)
    }

    /// The noise densities and random walks in the file `format` (one of
    /// [`ExportFormat::NAMES`]) describes, naming `topic` (default: the recording's IMU
    /// topic, else `/imu0`). Needs both sensors analysed in physical units.
    pub fn export(&self, format: &str, topic: Option<&str>) -> Result<String> {
        let fmt = ExportFormat::parse(format).ok_or_else(|| {
            anyhow::anyhow!(
                "{}: unknown format `{format}` (known: {})",
                options::opt("export"),
                ExportFormat::NAMES.join(", ")
            )
        })?;
        let g = self.gyro.as_ref().and_then(AllanSensor::export_terms);
        let a = self.accel.as_ref().and_then(AllanSensor::export_terms);
        let (Some(gyro), Some(accel)) = (g, a) else {
            bail!(
                "{}: the log gives no white-noise term for the {} in physical units (raw counts \
                 need {}; a white noise needs the -1/2 slope at short τ)",
                opt_val("export", format),
                if g.is_none() { "gyro" } else { "accelerometer" },
                options::opt("cal")
            );
        };
        let p = ImuNoiseParams {
            gyro,
            accel,
            rate_hz: self.rate_hz,
            topic: topic
                .map(String::from)
                .or_else(|| self.imu_topic.clone())
                .unwrap_or_else(|| "/imu0".into()),
            source: self.name.clone(),
        };
        Ok(render(fmt, &p))
    }
}
