//! Opening a log: units, column names and rate as a user states them, the calibration file's
//! raw units merged in, the calibration applied row by row with its result checked, and the
//! checks of what a log can be fused from.

use crate::options::{flag, opt, opt_val};
use anyhow::{Context, Result, bail};
use orient_core::ImuSample;
use orient_core::models::ImuModel;
use orient_io::calfile::CalFile;
use orient_io::log::units::ColumnUnit;
use orient_io::log::{LogReader, ReadOptions, Record, UnitOverrides};
use std::path::Path;

/// How to read an input log: what the command line's `--units`, `--columns` and `--rate` say.
///
/// ```
/// let spec = orient::InputSpec { units: Some("gyr=deg_s".into()), ..Default::default() };
/// assert!(spec.read_options().is_ok());
/// let bad = orient::InputSpec { rate: Some(-1.0), ..Default::default() };
/// assert!(bad.read_options().is_err());
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct InputSpec {
    /// Units of the input columns, overriding header suffixes, e.g. `gyr=deg_s,acc=g,mag=gauss`.
    pub units: Option<String>,
    /// The canonical column names mapped to the file's headers, e.g. `acc_x=AccX,gyr=gyro_`.
    pub columns: Option<String>,
    /// Sampling rate, Hz, for files without a time column.
    pub rate: Option<f64>,
    /// Robot recordings (.mcap, .db3, .bag): the `sensor_msgs/Imu` topic (default: the only one).
    pub imu_topic: Option<String>,
    /// Robot recordings: the `sensor_msgs/MagneticField` topic (default: the only one, if any).
    pub mag_topic: Option<String>,
}

impl InputSpec {
    /// Opens `input` with the reader options `ro` (built from this spec). `rate` is for logs
    /// without a time column; with one, the time stamps say the rate and a different rate
    /// would only mislead (gap detection, reported rate), so it is refused.
    pub fn open_log(&self, input: &Path, ro: &ReadOptions) -> Result<LogReader> {
        let reader = LogReader::open(input, ro)?;
        if let (Some(r), Some(t)) = (self.rate, reader.columns().time.as_ref()) {
            bail!(
                "{}: {} is for logs without a time column, but this one has `{t}`: drop {} (the \
                 time stamps give the rate)",
                input.display(),
                opt_val("rate", r),
                opt("rate")
            );
        }
        Ok(reader)
    }

    /// The reader options this spec describes.
    pub fn read_options(&self) -> Result<ReadOptions> {
        let mut o = ReadOptions::default();
        if let Some(u) = &self.units {
            o.units =
                UnitOverrides::parse(u).map_err(|e| anyhow::anyhow!("{}: {e}", opt("units")))?;
        }
        if let Some(c) = &self.columns {
            o = o
                .parse_column_map(c)
                .map_err(|e| anyhow::anyhow!("{}: {e}", opt("columns")))?;
        }
        if let Some(r) = self.rate {
            anyhow::ensure!(
                r.is_finite() && r > 0.0,
                "{} must be a positive number of Hz, not {r}",
                opt("rate")
            );
            o = o.rate_hz(r);
        }
        o.imu_topic = self.imu_topic.clone();
        o.mag_topic = self.mag_topic.clone();
        Ok(o)
    }

    /// Opens `input`, with the calibration file `cal` if given: the reader (its units merged
    /// with the calibration's, [`open_log_with_cal`]) and the calibration's sensor model.
    pub fn open(
        &self,
        input: &Path,
        cal: Option<&Path>,
    ) -> Result<(LogReader, Option<ImuModel<f64>>)> {
        self.open_with(input, cal, self.read_options()?)
    }

    /// As [`Self::open`], for a log that may lack the gyro or accelerometer columns (a
    /// magnetometer-only recording): the reader's [`LogReader::columns`] say which it has.
    pub fn open_sensors_optional(
        &self,
        input: &Path,
        cal: Option<&Path>,
    ) -> Result<(LogReader, Option<ImuModel<f64>>)> {
        self.open_with(input, cal, self.read_options()?.sensors_optional())
    }

    fn open_with(
        &self,
        input: &Path,
        cal: Option<&Path>,
        ro: orient_io::log::ReadOptions,
    ) -> Result<(LogReader, Option<ImuModel<f64>>)> {
        match cal {
            Some(p) => {
                let cal = CalFile::load(p)?;
                let model = cal
                    .to_model()
                    .with_context(|| format!("calibration file {}", p.display()))?;
                let reader = open_log_with_cal(input, self, ro, &cal, p)?;
                Ok((reader, Some(model)))
            }
            None => Ok((self.open_log(input, &ro)?, None)),
        }
    }
}

/// The warnings about a reader's time stamps, one line each, as `orient` prints them: the
/// time gaps it found (never hidden; at most five in full) and an implausible rate (below
/// 1 Hz or above 100 kHz: a time column in milliseconds or microseconds read as seconds, or
/// the reverse). Call it after the rows were read.
pub fn gap_warnings(reader: &LogReader) -> Vec<String> {
    use orient_io::num::Compact;
    let mut w = Vec::new();
    if let (Some(t), Some(dt)) = (reader.columns().time.as_ref(), reader.nominal_dt())
        && dt > 0.0
        && !(1.0..=1e5).contains(&(1.0 / dt))
    {
        let hint = if dt > 1.0 {
            format!(
                "if it is in milliseconds, name it t_ms or pass {}",
                opt_val("units", "t=ms")
            )
        } else {
            format!(
                "if it is in seconds, name it t_s or pass {}",
                opt_val("units", "t=s")
            )
        };
        w.push(format!(
            "warning: {}: the median step of the time column `{t}` is {} s, a rate of {} Hz: \
             check its unit ({hint})",
            reader.path().display(),
            Compact(dt),
            Compact(1.0 / dt)
        ));
    }
    let n = reader.gap_count();
    if n == 0 {
        return w;
    }
    w.push(format!(
        "warning: {}: {n} gap(s) in time",
        reader.path().display()
    ));
    for g in reader.gaps().iter().take(5) {
        w.push(format!(
            "  line {}: {:.6} s -> {:.6} s ({:.3} s)",
            g.line,
            g.t_before,
            g.t_after,
            g.dt()
        ));
    }
    if n > 5 {
        w.push(format!("  … and {} more", n - 5));
    }
    w
}

/// Opens a raw log to be read with a calibration file, once (a pipe or FIFO cannot be read
/// twice): `ro` are the spec's options; the calibration's raw units fill in what the spec's
/// units leave open, but a unit the log's header states explicitly (a suffix such as `_rad_s`
/// or `_counts`) that disagrees with the calibration is an error: a log in m/s² corrected by a
/// calibration made for counts is garbage.
pub fn open_log_with_cal(
    input: &Path,
    spec: &InputSpec,
    mut ro: ReadOptions,
    cal: &CalFile,
    cal_path: &Path,
) -> Result<LogReader> {
    let raw = cal.raw_units();
    // The header's own units (user overrides applied, calibration not yet).
    let mut reader = spec.open_log(input, &ro.clone().sensors_optional())?;
    let cols = reader.columns().clone();
    let header_units = reader.units();
    /// Fills `over` with the calibration's unit, refusing one that contradicts a unit the
    /// header states (its first column ends in a unit suffix, or the unit is not the default).
    fn merge<U: ColumnUnit + Default + PartialEq + Copy + std::fmt::Display>(
        over: &mut Option<U>,
        cal_unit: Option<U>,
        names: &Option<[String; 3]>,
        header: U,
        group: &str,
        input: &Path,
        cal_path: &Path,
    ) -> Result<()> {
        let (None, Some(c)) = (*over, cal_unit) else {
            return Ok(());
        };
        let explicit = names.as_ref().is_some_and(|n| {
            header != U::default() || n[0].to_lowercase().ends_with(&format!("_{header}"))
        });
        if explicit && header != c {
            bail!(
                "{}: column {} says {group} is in {header}, but the calibration {} expects raw \
                 {group} in {c}: use the calibration made for this unit, or pass {} if the \
                 header is wrong",
                input.display(),
                names.as_ref().map_or("?", |n| n[0].as_str()),
                cal_path.display(),
                opt_val("units", format!("{group}={c}"))
            );
        }
        *over = Some(c);
        Ok(())
    }
    let u = &mut ro.units;
    merge(
        &mut u.gyr,
        raw.gyr,
        &cols.gyr,
        header_units.gyr,
        "gyr",
        input,
        cal_path,
    )?;
    merge(
        &mut u.acc,
        raw.acc,
        &cols.acc,
        header_units.acc,
        "acc",
        input,
        cal_path,
    )?;
    merge(
        &mut u.mag,
        raw.mag,
        &cols.mag,
        header_units.mag,
        "mag",
        input,
        cal_path,
    )?;
    reader.reconfigure(&ro)?;
    Ok(reader)
}

/// The calibration applied to one record, refused at the first non-finite result (a
/// sensitivity that reaches zero at the row's temperature, a subnormal one, a g-sensitivity
/// so large that the product overflows): the error names the file, the line and the terms
/// to check, instead of rows of `inf`/`NaN` or a filter that rejects every sample.
pub fn correct_checked(
    model: &ImuModel<f64>,
    rec: &Record,
    input: &Path,
    cal_path: &Path,
) -> Result<ImuSample<f64>> {
    correct_sample_checked(
        model,
        &rec.sample,
        &format!("{} line {}", input.display(), rec.line),
        cal_path,
    )
}

/// [`correct_checked`] for a sample that did not come from a file: `place` names it in the
/// error (e.g. `input.csv line 12`, `row 11`).
pub fn correct_sample_checked(
    model: &ImuModel<f64>,
    raw: &ImuSample<f64>,
    place: &str,
    cal_path: &Path,
) -> Result<ImuSample<f64>> {
    use orient_io::num::Compact;
    let s = model.correct(raw);
    let bad = |v: &orient_core::Vector3<f64>| v.iter().any(|x| !x.is_finite());
    let which = if raw.acc.iter().all(|x| x.is_finite()) && bad(&s.acc) {
        Some(("accelerometer", s.acc, "accelerometer sensitivity and bias"))
    } else if raw.gyr.iter().all(|x| x.is_finite()) && bad(&s.gyr) {
        Some((
            "gyro",
            s.gyr,
            "gyroscope sensitivity, bias and g_sensitivity",
        ))
    } else {
        match (raw.mag, s.mag) {
            (Some(_), Some(m)) if bad(&m) => Some((
                "magnetometer",
                m,
                "magnetometer sensitivity, bias, hard and soft iron",
            )),
            _ => None,
        }
    };
    if let Some((sensor, v, terms)) = which {
        let temp = match raw.temp_c {
            Some(t) => format!("at {} °C", Compact(t)),
            None => "at the polynomials' reference temperature (no temp_c)".into(),
        };
        bail!(
            "{place}: the calibration {} turns the {sensor} sample into ({}, {}, {}) {temp}: \
             check its {terms} (a sensitivity of zero or near it at this temperature, or a \
             term so large the result overflows)",
            cal_path.display(),
            Compact(v.x),
            Compact(v.y),
            Compact(v.z)
        );
    }
    Ok(s)
}

/// Refuses a log whose sensor columns are raw counts when no calibration converts them
/// (without `use_mag`, the magnetometer's columns do not matter).
pub fn refuse_raw_units(reader: &LogReader, input: &Path, use_mag: bool) -> Result<()> {
    let u = reader.units();
    let cols = reader.columns();
    let mag = use_mag && cols.mag.is_some() && u.mag.is_raw();
    if mag && u.mag == orient_io::log::MagUnit::Normalized && !(u.gyr.is_raw() || u.acc.is_raw()) {
        bail!(
            "{}: the magnetometer columns ({}) are unit-norm, without a field strength (the \
             UM7's processed magnetometer, as `orient device decode` and `device read` write \
             it): pass {} to fuse without it, or write µT with `orient device decode \
             --mag-field-ut UT` (the local field, e.g. 50)",
            input.display(),
            flag("no-mag"),
            cols.mag.as_ref().map_or(String::new(), |m| m.join(", "))
        );
    }
    let raw: Vec<&str> = [
        (cols.gyr.is_some() && u.gyr.is_raw(), "gyro"),
        (cols.acc.is_some() && u.acc.is_raw(), "accelerometer"),
        (mag, "magnetometer"),
    ]
    .into_iter()
    .filter_map(|(r, n)| r.then_some(n))
    .collect();
    if !raw.is_empty() {
        bail!(
            "{}: the {} columns are raw counts: pass {} with their calibration (made by \
             `orient calibrate imu` / `orient calibrate mag`), or {} if they are physical",
            input.display(),
            raw.join(" and "),
            opt_val("cal", "FILE"),
            opt("units")
        );
    }
    Ok(())
}
