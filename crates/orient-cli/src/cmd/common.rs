//! Options shared by several subcommands: how to read an input log.

use anyhow::Result;
use orient_io::log::{ReadOptions, UnitOverrides};

/// How to read an input log.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct InputOpts {
    /// Units of the input columns, overriding header suffixes, e.g. `gyr=deg_s,acc=g,mag=gauss`
    /// (gyr: rad_s|deg_s|counts; acc: m_s2|g|mg|counts; mag: ut|gauss|mgauss|nt|norm|counts;
    /// t: s|ms|us).
    #[arg(long, value_name = "SPEC")]
    pub units: Option<String>,
    /// Map the canonical column names to the file's headers, e.g. `acc_x=AccX,gyr=gyro_`
    /// (a group prefix maps all three axes).
    #[arg(long, value_name = "SPEC")]
    pub columns: Option<String>,
    /// Sampling rate, Hz, for files without a time column (time = row index / rate).
    #[arg(long, value_name = "HZ")]
    pub rate: Option<f64>,
    /// Robot recordings (.mcap, .db3, .bag): the sensor_msgs/Imu topic to read (default: the
    /// only one).
    #[arg(long, value_name = "TOPIC")]
    pub imu_topic: Option<String>,
    /// Robot recordings: the sensor_msgs/MagneticField topic (default: the only one, if any).
    #[arg(long, value_name = "TOPIC")]
    pub mag_topic: Option<String>,
}

impl InputOpts {
    /// Opens `input` with the reader options `ro` (built from these flags). `--rate` is for
    /// logs without a time column; with one, the time stamps say the rate and a different
    /// `--rate` would only mislead (gap detection, reported rate), so it is refused.
    pub fn open_log(
        &self,
        input: &std::path::Path,
        ro: &ReadOptions,
    ) -> Result<orient_io::log::LogReader> {
        let reader = orient_io::log::LogReader::open(input, ro)?;
        if let (Some(r), Some(t)) = (self.rate, reader.columns().time.as_ref()) {
            anyhow::bail!(
                "{}: --rate {r} is for logs without a time column, but this one has `{t}`: drop \
                 --rate (the time stamps give the rate)",
                input.display()
            );
        }
        Ok(reader)
    }

    /// The reader options these flags describe.
    pub fn read_options(&self) -> Result<ReadOptions> {
        let mut o = ReadOptions::default();
        if let Some(u) = &self.units {
            o.units = UnitOverrides::parse(u).map_err(|e| anyhow::anyhow!("--units: {e}"))?;
        }
        if let Some(c) = &self.columns {
            o = o
                .parse_column_map(c)
                .map_err(|e| anyhow::anyhow!("--columns: {e}"))?;
        }
        if let Some(r) = self.rate {
            anyhow::ensure!(
                r.is_finite() && r > 0.0,
                "--rate must be a positive number of Hz, not {r}"
            );
            o = o.rate_hz(r);
        }
        o.imu_topic = self.imu_topic.clone();
        o.mag_topic = self.mag_topic.clone();
        Ok(o)
    }
}

/// Prints the time gaps a reader found (never hidden), at most a few in full, and warns when
/// the time stamps give an implausible rate (below 1 Hz or above 100 kHz: a time column in
/// milliseconds or microseconds read as seconds, or the reverse).
pub fn report_gaps(reader: &orient_io::log::LogReader) {
    use orient_io::num::Compact;
    if let (Some(t), Some(dt)) = (reader.columns().time.as_ref(), reader.nominal_dt())
        && dt > 0.0
        && !(1.0..=1e5).contains(&(1.0 / dt))
    {
        let hint = if dt > 1.0 {
            "if it is in milliseconds, name it t_ms or pass --units t=ms"
        } else {
            "if it is in seconds, name it t_s or pass --units t=s"
        };
        eprintln!(
            "warning: {}: the median step of the time column `{t}` is {} s, a rate of {} Hz: \
             check its unit ({hint})",
            reader.path().display(),
            Compact(dt),
            Compact(1.0 / dt)
        );
    }
    let n = reader.gap_count();
    if n == 0 {
        return;
    }
    eprintln!("warning: {}: {n} gap(s) in time", reader.path().display());
    for g in reader.gaps().iter().take(5) {
        eprintln!(
            "  line {}: {:.6} s -> {:.6} s ({:.3} s)",
            g.line,
            g.t_before,
            g.t_after,
            g.dt()
        );
    }
    if n > 5 {
        eprintln!("  … and {} more", n - 5);
    }
}

/// Opens a raw log to be read with a calibration file, once (a pipe or FIFO cannot be read
/// twice): `ro` are the flags' options; the calibration's raw units fill in what `--units`
/// leaves open, but a unit the log's header states explicitly (a suffix such as `_rad_s` or
/// `_counts`) that disagrees with the calibration is an error: a log in m/s² corrected by a
/// calibration made for counts is garbage.
pub fn open_log_with_cal(
    input: &std::path::Path,
    opts: &InputOpts,
    mut ro: ReadOptions,
    cal: &orient_io::calfile::CalFile,
    cal_path: &std::path::Path,
) -> Result<orient_io::log::LogReader> {
    use orient_io::log::units::ColumnUnit;
    let raw = cal.raw_units();
    // The header's own units (user overrides applied, calibration not yet).
    let mut reader = opts.open_log(input, &ro.clone().sensors_optional())?;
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
        input: &std::path::Path,
        cal_path: &std::path::Path,
    ) -> Result<()> {
        let (None, Some(c)) = (*over, cal_unit) else {
            return Ok(());
        };
        let explicit = names.as_ref().is_some_and(|n| {
            header != U::default() || n[0].to_lowercase().ends_with(&format!("_{header}"))
        });
        if explicit && header != c {
            anyhow::bail!(
                "{}: column {} says {group} is in {header}, but the calibration {} expects raw \
                 {group} in {c}: use the calibration made for this unit, or pass \
                 --units {group}={c} if the header is wrong",
                input.display(),
                names.as_ref().map_or("?", |n| n[0].as_str()),
                cal_path.display()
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
    model: &orient_core::models::ImuModel<f64>,
    rec: &orient_io::log::Record,
    input: &std::path::Path,
    cal_path: &std::path::Path,
) -> Result<orient_core::ImuSample<f64>> {
    use orient_io::num::Compact;
    let s = model.correct(&rec.sample);
    let bad = |v: &orient_core::Vector3<f64>| v.iter().any(|x| !x.is_finite());
    let raw = &rec.sample;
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
        anyhow::bail!(
            "{} line {}: the calibration {} turns the {sensor} sample into ({}, {}, {}) {temp}: \
             check its {terms} (a sensitivity of zero or near it at this temperature, or a \
             term so large the result overflows)",
            input.display(),
            rec.line,
            cal_path.display(),
            Compact(v.x),
            Compact(v.y),
            Compact(v.z)
        );
    }
    Ok(s)
}
