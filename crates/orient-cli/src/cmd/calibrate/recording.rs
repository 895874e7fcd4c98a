//! Reading a calibration recording into memory (time, accelerometer, gyro, temperature) with a
//! progress bar ([`orient::calibrate::Recording`]), and the static-interval options shared by
//! the pose-based calibrations.

use crate::cmd::common::InputOpts;
use crate::progress;
use anyhow::{Result, bail};
use orient_calib::static_detect::StaticDetectConfig;
use std::path::{Path, PathBuf};

pub use orient::calibrate::{Needs, Recording, fmt_matrix, fmt_vec, value_unit};

/// Reads `path` as the flags say, refusing a log without the columns `needs` names (with the
/// column names to provide and how to map them), with a progress bar; the time gaps are
/// printed.
pub fn read(path: &Path, opts: &InputOpts, needs: Needs) -> Result<Recording> {
    with_progress(path, |tick| {
        Recording::read(path, &opts.spec(), needs, tick)
    })
}

/// Reads `path` with the calibration file `cal` applied (see
/// [`Recording::read_calibrated`]), as [`read`].
pub fn read_calibrated(
    path: &Path,
    opts: &InputOpts,
    needs: Needs,
    cal: &orient_io::calfile::CalFile,
) -> Result<Recording> {
    with_progress(path, |tick| {
        Recording::read_calibrated(path, &opts.spec(), needs, cal, tick)
    })
}

/// `read(tick)` with a progress bar over `path`, then the time gaps printed.
fn with_progress(
    path: &Path,
    read: impl FnOnce(&mut dyn FnMut()) -> Result<Recording>,
) -> Result<Recording> {
    let mut rows = progress::RowProgress::for_input(path, "reading");
    let rec = read(&mut || rows.tick());
    rows.finish();
    let rec = rec?;
    for w in &rec.warnings {
        eprintln!("{w}");
    }
    Ok(rec)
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
    /// The options for the library.
    pub fn options(&self) -> orient::calibrate::StaticOptions {
        orient::calibrate::StaticOptions {
            init_rest_s: self.init_rest,
            window_s: self.window,
            min_pose_s: self.min_pose,
        }
    }

    /// The detector configuration (the threshold multiple is searched by the caller), see
    /// [`orient::calibrate::StaticOptions::config`].
    pub fn config(&self, rec: &Recording) -> Result<StaticDetectConfig> {
        self.options().config(rec)
    }
}

/// Prints the common parts of a library quality report: residuals, condition number, the
/// parameters with their dilution of precision, and every warning.
pub fn print_report(r: &orient_calib::QualityReport, what: &str, unit_scale: (f64, &str)) {
    for line in orient::calibrate::report_lines(r, what, unit_scale) {
        say!("{line}");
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
