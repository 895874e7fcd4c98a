//! Reading a calibration recording into memory (time, accelerometer, gyro, temperature), with a
//! progress bar, and the static-interval options shared by the pose-based calibrations.

use crate::cmd::common::{InputOpts, report_gaps};
use crate::progress;
use anyhow::{Result, bail};
use orient_calib::static_detect::StaticDetectConfig;
use orient_core::Vector3;
use orient_io::log::LogUnits;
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
pub struct Recording {
    /// The file.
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
    /// Sampling rate, Hz (the reader's, else from the time stamps).
    pub rate_hz: f64,
}

impl Recording {
    /// Reads `path`, refusing a log without the columns `needs` names (with the column names
    /// to provide and how to map them).
    pub fn read(path: &Path, opts: &InputOpts, needs: Needs) -> Result<Self> {
        let ro = opts.read_options()?.sensors_optional();
        Self::from_reader(path, opts.open_log(path, &ro)?, needs)
    }

    /// Reads the rest of `reader` (opened on `path`), see [`Self::read`].
    pub fn from_reader(
        path: &Path,
        mut reader: orient_io::log::LogReader,
        needs: Needs,
    ) -> Result<Self> {
        let cols = reader.columns().clone();
        let name = path.display();
        if needs.acc && cols.acc.is_none() {
            bail!(
                "{name}: no accelerometer columns (acc_x, acc_y, acc_z): this calibration needs \
                 the accelerometer recorded with the gyro; map differently named columns with \
                 --columns acc=PREFIX"
            );
        }
        if needs.gyr && cols.gyr.is_none() {
            bail!(
                "{name}: no gyro columns (gyr_x, gyr_y, gyr_z); record the gyro too, map its \
                 columns with --columns gyr=PREFIX, or calibrate the accelerometer alone with \
                 --no-gyro where offered"
            );
        }
        if needs.temp && cols.temp.is_none() {
            bail!(
                "{name}: no temperature column (temp_c): record the sensor's temperature with \
                 the data (map it with --columns temp_c=HEADER)"
            );
        }
        let mut rows = progress::RowProgress::for_input(path, "reading");
        let (mut t_s, mut acc, mut gyr, mut temp_c) = (vec![], vec![], vec![], vec![]);
        for rec in reader.by_ref() {
            let rec = rec?;
            rows.tick();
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
        rows.finish();
        if t_s.is_empty() {
            bail!("{name}: no data rows (only a header)");
        }
        report_gaps(&reader);
        let rate_hz = match reader.rate_hz() {
            Some(r) => r,
            None => {
                let n = t_s.len();
                let span = if n >= 2 { t_s[n - 1] - t_s[0] } else { 0.0 };
                if !(span.is_finite() && span > 0.0) {
                    bail!(
                        "{name}: cannot tell the sampling rate ({n} rows, no increasing time \
                         column); pass --rate HZ"
                    );
                }
                (n - 1) as f64 / span
            }
        };
        Ok(Self {
            path: path.to_path_buf(),
            t_s,
            acc,
            gyr,
            temp_c,
            units: reader.units(),
            has_acc: cols.acc.is_some(),
            has_temp: cols.temp.is_some(),
            rate_hz,
        })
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
}

/// Static-interval detection options on the command line (Tedaldi et al., ICRA 2014).
#[derive(clap::Args, Clone, Debug)]
pub struct StaticOpts {
    /// Length of the rest at the start of the recording, s: its accelerometer variance sets
    /// the static-detection threshold and its gyro mean is the gyro bias (Tedaldi: ~50 s).
    #[arg(long, value_name = "S", default_value_t = 30.0)]
    pub init_rest: f64,
    /// Sliding variance window, s.
    #[arg(long, value_name = "S", default_value_t = 1.0)]
    pub window: f64,
    /// Shortest static pose kept, s.
    #[arg(long, value_name = "S", default_value_t = 1.0)]
    pub min_pose: f64,
}

impl StaticOpts {
    /// The detector configuration (the threshold multiple is searched by the caller).
    pub fn config(&self, rec: &Recording) -> Result<StaticDetectConfig> {
        let dur = rec.len() as f64 / rec.rate_hz;
        if self.init_rest > dur {
            bail!(
                "--init-rest {} s is longer than the recording ({dur:.1} s); start the recording \
                 with the sensor at rest and pass that duration",
                self.init_rest
            );
        }
        let n_init = ((self.init_rest * rec.rate_hz) as usize).min(rec.len());
        if let Some(t) = moved_at(&rec.acc[..n_init], &rec.t_s[..n_init], rec.rate_hz) {
            bail!(
                "{}: the sensor moves at t = {t:.1} s, within the initial rest of --init-rest {} s: \
                 pass the length of the rest the recording starts with (at least a few seconds; \
                 Tedaldi recommends ~50 s)",
                rec.path.display(),
                self.init_rest
            );
        }
        Ok(StaticDetectConfig {
            window_s: self.window,
            init_s: self.init_rest,
            min_interval_s: self.min_pose,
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

/// Prints the common parts of a library quality report: residuals, condition number, the
/// parameters with their dilution of precision, and every warning.
pub fn print_report(r: &orient_calib::QualityReport, what: &str, unit_scale: (f64, &str)) {
    let (k, unit) = unit_scale;
    say!(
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
    );
    if !r.parameters.is_empty() {
        say!("  parameter                       value          dilution  identifiable");
        for p in &r.parameters {
            say!(
                "    {:28} {:+.6e}  {:8.2}  {}",
                p.name,
                p.value,
                p.dilution,
                if p.identifiable {
                    "yes"
                } else {
                    "NO (held / unreliable)"
                }
            );
        }
    }
    for w in &r.warnings {
        say!("  warning: {w}");
    }
}

/// Four decimals, or four significant digits in scientific notation for small values.
pub fn fmt_num(v: f64) -> String {
    if v != 0.0 && v.abs() < 0.01 {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}

/// Formats a 3×3 matrix on one line, row by row.
pub fn fmt_matrix(m: &orient_core::Matrix3<f64>) -> String {
    let row = |r: usize| format!("[{:+.6}, {:+.6}, {:+.6}]", m[(r, 0)], m[(r, 1)], m[(r, 2)]);
    format!("[{}, {}, {}]", row(0), row(1), row(2))
}

/// Formats a vector on one line.
pub fn fmt_vec(v: &Vector3<f64>) -> String {
    format!("({:+.6}, {:+.6}, {:+.6})", v.x, v.y, v.z)
}

/// The unit the values of a calibration report are in: the raw unit for counts, else the SI
/// unit the log reader converted to (a log in deg/s is reported in rad/s).
pub fn value_unit<U: orient_io::log::units::ColumnUnit + Default + std::fmt::Display>(
    u: U,
) -> String {
    if u.is_raw() {
        u.to_string()
    } else {
        U::default().to_string()
    }
}

/// Refuses a plot path that cannot be written, before any work is done (a failing plot at
/// the end would otherwise lose the calibration): the format from the extension (.png or
/// .svg) and an existing directory.
pub fn check_plot_paths<'a>(paths: impl IntoIterator<Item = &'a Option<PathBuf>>) -> Result<()> {
    for p in paths.into_iter().flatten() {
        let ext = p
            .extension()
            .map(|e| e.to_string_lossy().to_lowercase())
            .unwrap_or_default();
        if ext != "png" && ext != "svg" {
            bail!(
                "plot {}: the format comes from the extension, which must be .png or .svg",
                p.display()
            );
        }
        if let Some(dir) = p.parent().filter(|d| !d.as_os_str().is_empty())
            && !dir.is_dir()
        {
            bail!(
                "plot {}: the directory {} does not exist",
                p.display(),
                dir.display()
            );
        }
    }
    Ok(())
}
