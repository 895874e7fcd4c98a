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
        Ok(o)
    }
}

/// Prints the time gaps a reader found (never hidden), at most a few in full.
pub fn report_gaps(reader: &orient_io::log::LogReader) {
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

/// Reader options for a raw log read with a calibration file: the calibration's raw units
/// fill in what `--units` leaves open, but a unit the log's header states explicitly (a
/// suffix such as `_rad_s` or `_counts`) that disagrees with the calibration is an error: a
/// log in m/s² corrected by a calibration made for counts is garbage.
pub fn read_options_with_cal(
    input: &std::path::Path,
    opts: &InputOpts,
    cal: &orient_io::calfile::CalFile,
    cal_path: &std::path::Path,
) -> Result<ReadOptions> {
    use orient_io::log::units::ColumnUnit;
    let mut ro = opts.read_options()?;
    let raw = cal.raw_units();
    // The header's own units (user overrides applied, calibration not yet).
    let probe = orient_io::log::LogReader::open(input, &ro.clone().sensors_optional())?;
    let cols = probe.columns().clone();
    let header_units = probe.units();
    drop(probe);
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
    Ok(ro)
}
