//! `orient apply`: raw log + calibration file → corrected log.

use super::common::{InputOpts, report_gaps};
use crate::progress;
use anyhow::{Context, Result, bail};
use orient_io::calfile::CalFile;
use orient_io::log::{LogWriter, WriteOptions};
use std::path::PathBuf;

/// The long help of the command (set on the subcommand, where clap reads it).
pub const LONG_ABOUT: &str = "Apply a calibration file to a raw log.

Each row is corrected with the AN-1008 models: accelerometer first (eq. 5), then the gyro with its \
acceleration sensitivity (eq. 9), then the magnetometer with hard and soft iron (eq. 12), at the \
row's temperature when the log has a temperature column (else at each polynomial's reference \
temperature). The output has the input's rows and optional columns (temperature, reference, \
movement) with unit-suffixed headers in SI units: t_s, gyr_*_rad_s, acc_*_m_s2, mag_*_ut.";

/// Arguments of `orient apply`.
#[derive(clap::Args)]
pub struct Args {
    /// The calibration file (TOML, written by `orient calibrate` or by hand).
    #[arg(long, value_name = "FILE")]
    pub cal: PathBuf,
    /// The raw input log (CSV).
    pub input: PathBuf,
    /// The corrected output log (CSV). Written atomically: on any error it is left untouched.
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
    #[command(flatten)]
    pub input_opts: InputOpts,
}

/// Runs `orient apply`.
pub fn run(a: Args) -> Result<()> {
    super::paths::check(
        &[Some(("input log", &a.input)), Some(("calibration", &a.cal))],
        &[Some(("output", &a.output))],
    )?;
    let cal = CalFile::load(&a.cal)?;
    let model = cal
        .to_model()
        .with_context(|| format!("calibration file {}", a.cal.display()))?;
    // The calibration says what raw units it expects; explicit --units win over it.
    let ro = a.input_opts.read_options()?;
    let mut reader = super::common::open_log_with_cal(&a.input, &a.input_opts, ro, &cal, &a.cal)?;
    let opts = WriteOptions::like(reader.columns());
    let mut writer = LogWriter::create(&a.output, &opts)?;
    let mut prog = progress::RowProgress::for_input(&a.input, "apply");
    let mut n = 0u64;
    for rec in reader.by_ref() {
        let mut rec = rec?;
        rec.sample = super::common::correct_checked(&model, &rec, &a.input, &a.cal)?;
        writer.write(&rec, &[])?;
        n += 1;
        prog.tick();
    }
    prog.finish();
    if n == 0 {
        bail!("{}: no data rows (only a header)", a.input.display());
    }
    writer.finish()?;
    report_gaps(&reader);
    eprintln!(
        "apply: {n} rows corrected with {} -> {}",
        a.cal.display(),
        a.output.display()
    );
    Ok(())
}
