//! A calibration recording in memory (time, accelerometer, gyro, temperature), read from a log
//! or made from arrays, the static-interval options of the pose-based calibrations, and the
//! report formatting they share.

use crate::options::{flag, opt, opt_val};
use anyhow::{Context, Result, bail};
use orient_calib::static_detect::StaticDetectConfig;
use orient_core::Vector3;
use orient_core::models::ImuModel;
use orient_io::log::units::ColumnUnit;
use orient_io::log::{LogReader, LogUnits};
use std::path::{Path, PathBuf};

/// The sensors a calibration needs from a recording.
#[derive(Clone, Copy, Debug, Default)]
pub struct Needs {
    /// Accelerometer columns (acc_x, acc_y, acc_z).
    pub acc: bool,
    /// Gyro columns (gyr_x, gyr_y, gyr_z).
    pub gyr: bool,
    /// A temperature column (temp_c) with a value on every row.
    pub temp: bool,
}

/// A recording in memory, in the units the log reader delivers (SI for physical units, raw
/// for `counts`).
#[derive(Clone, Debug)]
pub struct Recording {
    /// The file (or the name given to arrays).
    pub path: PathBuf,
    /// Sample times, s.
    pub t_s: Vec<f64>,
    /// Accelerometer samples (zeros when the log has none).
    pub acc: Vec<Vector3<f64>>,
    /// Gyro samples (zeros when the log has none).
    pub gyr: Vec<Vector3<f64>>,
    /// Temperature, °C, one per sample (NaN where the log has none).
    pub temp_c: Vec<f64>,
    /// Whether the log has a temperature column.
    pub has_temp: bool,
    /// Units of the columns as read.
    pub units: LogUnits,
    /// Whether the log has accelerometer columns.
    pub has_acc: bool,
    /// Whether the log has gyro columns.
    pub has_gyr: bool,
    /// Sampling rate, Hz (the reader's, else from the time stamps).
    pub rate_hz: f64,
    /// Warnings about the time stamps (gaps, an implausible rate), one line each.
    pub warnings: Vec<String>,
    /// The IMU topic of a robot recording (for an exported noise file).
    pub imu_topic: Option<String>,
}

fn rate_from_times(name: &str, t_s: &[f64]) -> Result<f64> {
    let n = t_s.len();
    let span = if n >= 2 { t_s[n - 1] - t_s[0] } else { 0.0 };
    if !(span.is_finite() && span > 0.0) {
        bail!(
            "{name}: cannot tell the sampling rate ({n} rows, no increasing time column); pass \
             {}",
            opt_val("rate", "HZ")
        );
    }
    Ok((n - 1) as f64 / span)
}

impl Recording {
    /// Reads the rest of `reader` (opened on `path`), refusing a log without the columns
    /// `needs` names (with the column names to provide and how to map them); `tick` is called
    /// once per row (a progress bar).
    pub fn from_reader(
        path: &Path,
        mut reader: LogReader,
        needs: Needs,
        tick: &mut dyn FnMut(),
    ) -> Result<Self> {
        let cols = reader.columns().clone();
        let name = path.display();
        if needs.acc && cols.acc.is_none() {
            bail!(
                "{name}: no accelerometer columns (acc_x, acc_y, acc_z): this calibration needs \
                 the accelerometer recorded with the gyro; map differently named columns with \
                 {}",
                opt_val("columns", "acc=PREFIX")
            );
        }
        if needs.gyr && cols.gyr.is_none() {
            bail!(
                "{name}: no gyro columns (gyr_x, gyr_y, gyr_z); record the gyro too, map its \
                 columns with {}, or calibrate the accelerometer alone with {} where offered",
                opt_val("columns", "gyr=PREFIX"),
                flag("no-gyro")
            );
        }
        if needs.temp && cols.temp.is_none() {
            bail!(
                "{name}: no temperature column (temp_c): record the sensor's temperature with \
                 the data (map it with {})",
                opt_val("columns", "temp_c=HEADER")
            );
        }
        let (mut t_s, mut acc, mut gyr, mut temp_c) = (vec![], vec![], vec![], vec![]);
        for rec in reader.by_ref() {
            let rec = rec?;
            tick();
            match rec.sample.temp_c {
                Some(t) if t.is_finite() => temp_c.push(t),
                _ if needs.temp => bail!(
                    "{name}: line {}: no temperature value; every row needs temp_c",
                    rec.line
                ),
                _ => temp_c.push(f64::NAN),
            }
            t_s.push(rec.sample.t_s);
            acc.push(rec.sample.acc);
            gyr.push(rec.sample.gyr);
        }
        if t_s.is_empty() {
            bail!("{name}: no data rows (only a header)");
        }
        let rate_hz = match reader.rate_hz() {
            Some(r) => r,
            None => rate_from_times(&name.to_string(), &t_s)?,
        };
        Ok(Self {
            path: path.to_path_buf(),
            t_s,
            acc,
            gyr,
            temp_c,
            units: reader.units(),
            has_acc: cols.acc.is_some(),
            has_gyr: cols.gyr.is_some(),
            has_temp: cols.temp.is_some(),
            rate_hz,
            warnings: crate::input::gap_warnings(&reader),
            imu_topic: reader.bag().map(|b| b.imu.clone()),
        })
    }

    /// Reads `path` as `spec` says (`--units`, `--columns`, `--rate`), see
    /// [`Self::from_reader`].
    pub fn read(
        path: &Path,
        spec: &crate::InputSpec,
        needs: Needs,
        tick: &mut dyn FnMut(),
    ) -> Result<Self> {
        let ro = spec.read_options()?.sensors_optional();
        Self::from_reader(path, spec.open_log(path, &ro)?, needs, tick)
    }

    /// Reads `path` in the raw units of the calibration file `cal` (unless `spec` says
    /// otherwise; a header unit that contradicts them is refused, see
    /// [`crate::input::open_log_with_cal`]) and applies it ([`Self::apply`]): the accelerometer
    /// and gyro are then in SI units.
    pub fn read_calibrated(
        path: &Path,
        spec: &crate::InputSpec,
        needs: Needs,
        cal: &orient_io::calfile::CalFile,
        tick: &mut dyn FnMut(),
    ) -> Result<Self> {
        let model = cal
            .to_model()
            .with_context(|| format!("calibration {}", cal.path().display()))?;
        let ro = spec.read_options()?.sensors_optional();
        let reader = crate::input::open_log_with_cal(path, spec, ro, cal, cal.path())?;
        let mut rec = Self::from_reader(path, reader, needs, tick)?;
        rec.apply(&model);
        Ok(rec)
    }

    /// A recording of arrays (one row per sample) in `units` (a physical unit is converted to
    /// SI as the log reader would; `counts` are kept): the time stamps `t_s`, or `rate_hz`
    /// (t = i / rate). `name` names the data in messages. Non-finite values and time that
    /// does not increase are refused, naming the row.
    #[allow(clippy::too_many_arguments)]
    pub fn from_arrays(
        name: &str,
        t_s: Option<&[f64]>,
        rate_hz: Option<f64>,
        acc: Option<&[Vector3<f64>]>,
        gyr: Option<&[Vector3<f64>]>,
        temp_c: Option<&[f64]>,
        units: LogUnits,
        needs: Needs,
    ) -> Result<Self> {
        let n = acc.or(gyr).map_or(0, <[_]>::len);
        if acc.is_none() && gyr.is_none() {
            bail!("{name}: no accelerometer or gyro samples");
        }
        for (what, v, need) in [("acc", acc, needs.acc), ("gyr", gyr, needs.gyr)] {
            match v {
                None if need => bail!(
                    "{name}: no {what} samples: this calibration needs the {}",
                    if what == "acc" {
                        "accelerometer"
                    } else {
                        "gyro"
                    }
                ),
                Some(v) if v.len() != n => {
                    bail!("{name}: {what} has {} rows, not {n}", v.len())
                }
                Some(v) => {
                    if let Some(i) = v.iter().position(|x| !x.iter().all(|c| c.is_finite())) {
                        bail!(
                            "{name}: {what}[{i}] is ({}, {}, {}): every sample must be finite \
                             (remove or interpolate gaps before calibrating)",
                            v[i].x,
                            v[i].y,
                            v[i].z
                        );
                    }
                }
                None => {}
            }
        }
        if needs.temp && temp_c.is_none() {
            bail!("{name}: no temperature: this calibration needs temp_c on every row");
        }
        if let Some(t) = temp_c
            && t.len() != n
        {
            bail!("{name}: temp_c has {} values, not {n}", t.len());
        }
        let t: Vec<f64> = match (t_s, rate_hz) {
            (Some(_), Some(_)) => bail!("{name}: give t_s or rate_hz, not both"),
            (None, None) => bail!("{name}: give t_s (time stamps, s) or rate_hz"),
            (None, Some(r)) => {
                if !(r.is_finite() && r > 0.0) {
                    bail!("{name}: rate_hz must be a positive number of Hz, not {r}");
                }
                (0..n).map(|i| i as f64 / r).collect()
            }
            (Some(t), None) => {
                if t.len() != n {
                    bail!("{name}: t_s has {} values, not {n}", t.len());
                }
                for i in 0..n {
                    if !t[i].is_finite() || (i > 0 && t[i] <= t[i - 1]) {
                        bail!(
                            "{name}: t_s[{i}] = {} {}: time stamps must be finite and increase \
                             strictly",
                            t[i],
                            if t[i].is_finite() {
                                "does not increase"
                            } else {
                                "is not finite"
                            }
                        );
                    }
                }
                t.to_vec()
            }
        };
        if n == 0 {
            bail!("{name}: no samples");
        }
        let rate = match rate_hz {
            Some(r) => r,
            None => rate_from_times(name, &t)?,
        };
        let si = |v: Option<&[Vector3<f64>]>, k: f64| {
            v.map_or_else(
                || vec![Vector3::zeros(); n],
                |v| v.iter().map(|x| x * k).collect(),
            )
        };
        Ok(Self {
            path: PathBuf::from(name),
            t_s: t,
            acc: si(acc, units.acc.to_si()),
            gyr: si(gyr, units.gyr.to_si()),
            temp_c: temp_c.map_or_else(|| vec![f64::NAN; n], <[f64]>::to_vec),
            has_temp: temp_c.is_some(),
            units: LogUnits {
                acc: if units.acc.is_raw() {
                    units.acc
                } else {
                    Default::default()
                },
                gyr: if units.gyr.is_raw() {
                    units.gyr
                } else {
                    Default::default()
                },
                ..units
            },
            has_acc: acc.is_some(),
            has_gyr: gyr.is_some(),
            rate_hz: rate,
            warnings: Vec::new(),
            imu_topic: None,
        })
    }

    /// Applies a calibration to the accelerometer and gyro (the gyro's g-sensitivity with the
    /// corrected accelerometer); the units are then SI.
    pub fn apply(&mut self, model: &ImuModel<f64>) {
        for i in 0..self.len() {
            let t = self.temp_c[i];
            let t = t.is_finite().then_some(t);
            let a_c = model.accel.correct(&self.acc[i], t);
            self.gyr[i] = model.gyro.correct(&self.gyr[i], &a_c, t);
            self.acc[i] = a_c;
        }
        self.units.acc = orient_io::log::AccUnit::default();
        self.units.gyr = orient_io::log::GyrUnit::default();
    }

    /// Mean temperature over `range`, °C; `None` when a sample there has none.
    pub fn mean_temp(&self, range: std::ops::Range<usize>) -> Option<f64> {
        let t = &self.temp_c[range];
        let m = t.iter().sum::<f64>() / t.len().max(1) as f64;
        (self.has_temp && m.is_finite()).then_some(m)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    /// True without samples (a recording is never empty once made).
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    /// Duration, s (samples over the rate).
    pub fn duration_s(&self) -> f64 {
        self.len() as f64 / self.rate_hz
    }
}

/// How the static poses of a multi-position session are found (Tedaldi, Pretto, Menegatti,
/// ICRA 2014): the rest the recording starts with, the variance window, the shortest pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticOptions {
    /// Length of the rest at the start of the recording, s: its accelerometer variance sets
    /// the static-detection threshold and its gyro mean is the gyro bias (Tedaldi: ~50 s).
    pub init_rest_s: f64,
    /// Sliding variance window, s.
    pub window_s: f64,
    /// Shortest static pose kept, s.
    pub min_pose_s: f64,
}

impl Default for StaticOptions {
    fn default() -> Self {
        Self {
            init_rest_s: 30.0,
            window_s: 1.0,
            min_pose_s: 1.0,
        }
    }
}

impl StaticOptions {
    /// The detector configuration (the threshold multiple is searched by the caller), after
    /// checking that the recording starts with the rest it is said to.
    pub fn config(&self, rec: &Recording) -> Result<StaticDetectConfig> {
        for (v, name) in [
            (self.init_rest_s, "init-rest"),
            (self.window_s, "window"),
            (self.min_pose_s, "min-pose"),
        ] {
            if !(v.is_finite() && v > 0.0) {
                bail!(
                    "{} must be a positive number of seconds, not {v}",
                    opt(name)
                );
            }
        }
        let dur = rec.duration_s();
        if self.init_rest_s > dur {
            bail!(
                "{} s is longer than the recording ({dur:.1} s); start the recording with the \
                 sensor at rest and pass that duration",
                opt_val("init-rest", self.init_rest_s)
            );
        }
        let n_init = ((self.init_rest_s * rec.rate_hz) as usize).min(rec.len());
        if let Some(t) = moved_at(&rec.acc[..n_init], &rec.t_s[..n_init], rec.rate_hz) {
            bail!(
                "{}: the sensor moves at t = {t:.1} s, within the initial rest of {} s: pass the \
                 length of the rest the recording starts with (at least a few seconds; Tedaldi \
                 recommends ~50 s)",
                rec.path.display(),
                opt_val("init-rest", self.init_rest_s)
            );
        }
        Ok(StaticDetectConfig {
            window_s: self.window_s,
            init_s: self.init_rest_s,
            min_interval_s: self.min_pose_s,
            ..StaticDetectConfig::default()
        })
    }
}

/// The time of the first one-second window whose mean specific force differs from the first
/// window's by more than 2 % of its magnitude (a tilt of about 1°), if any.
pub fn moved_at(acc: &[Vector3<f64>], t_s: &[f64], rate_hz: f64) -> Option<f64> {
    let n = acc.len();
    if n == 0 {
        return None;
    }
    let w = (rate_hz.round() as usize).clamp(1, n);
    let mean = acc[..w].iter().sum::<Vector3<f64>>() / w as f64;
    let tol = 0.02 * mean.norm();
    acc.chunks(w).enumerate().find_map(|(k, c)| {
        let m = c.iter().sum::<Vector3<f64>>() / c.len() as f64;
        ((m - mean).norm() > tol).then(|| t_s[k * w])
    })
}

/// The common lines of a library quality report: residuals, condition number, the
/// parameters with their dilution of precision, and every warning. The residuals are
/// multiplied by `unit_scale.0` and shown in `unit_scale.1`.
pub fn report_lines(
    r: &orient_calib::QualityReport,
    what: &str,
    unit_scale: (f64, &str),
) -> Vec<String> {
    let (k, unit) = unit_scale;
    let mut out = vec![format!(
        "  {what}: RMS {} {unit}, max {} {unit} over {} poses; condition number {:.1}{}",
        fmt_num(r.rms_residual * k),
        fmt_num(r.max_residual * k),
        r.per_pose.len(),
        r.condition_number,
        if r.iterations > 0 {
            format!(", {} iterations", r.iterations)
        } else {
            String::new()
        }
    )];
    if !r.parameters.is_empty() {
        out.push("  parameter                       value          dilution  identifiable".into());
        for p in &r.parameters {
            out.push(format!(
                "    {:28} {:+.6e}  {:8.2}  {}",
                p.name,
                p.value,
                p.dilution,
                if p.identifiable {
                    "yes"
                } else {
                    "NO (held / unreliable)"
                }
            ));
        }
    }
    for w in &r.warnings {
        out.push(format!("  warning: {w}"));
    }
    out
}

/// Four decimals, or four significant digits in scientific notation for small values.
pub fn fmt_num(v: f64) -> String {
    if v != 0.0 && v.abs() < 0.01 {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}

/// A 3×3 matrix on one line, row by row.
pub fn fmt_matrix(m: &orient_core::Matrix3<f64>) -> String {
    let row = |r: usize| format!("[{:+.6}, {:+.6}, {:+.6}]", m[(r, 0)], m[(r, 1)], m[(r, 2)]);
    format!("[{}, {}, {}]", row(0), row(1), row(2))
}

/// A vector on one line.
pub fn fmt_vec(v: &Vector3<f64>) -> String {
    format!("({:+.6}, {:+.6}, {:+.6})", v.x, v.y, v.z)
}

/// The unit the values of a calibration report are in: the raw unit for counts, else the SI
/// unit the log reader converted to (a log in deg/s is reported in rad/s).
pub fn value_unit<U: ColumnUnit + Default + std::fmt::Display>(u: U) -> String {
    if u.is_raw() {
        u.to_string()
    } else {
        U::default().to_string()
    }
}
