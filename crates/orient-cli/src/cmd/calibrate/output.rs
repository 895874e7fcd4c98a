//! Writing a calibration result into a calibration file, keeping the other sensors' sections of
//! an existing file.

use anyhow::{Context, Result};
use orient_io::calfile::{CalFile, Metadata};
use std::path::{Path, PathBuf};

/// Where a calibration goes.
#[derive(clap::Args, Clone, Debug)]
pub struct CalOutput {
    /// The calibration file to write (TOML).
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
    /// Start from this calibration file: its other sensors' sections are kept, the calibrated
    /// sensor's section is replaced. Default: the output file itself if it exists.
    #[arg(long, value_name = "FILE")]
    pub base: Option<PathBuf>,
}

impl CalOutput {
    /// Checks the paths before any work (see [`crate::cmd::paths::check`]): the calibration
    /// file and the `plots` (each with its option name) against the `inputs`. (`--base` may be
    /// the output: it is read before the output is written.)
    pub fn check(
        &self,
        inputs: &[Option<crate::cmd::paths::Named>],
        plots: &[Option<crate::cmd::paths::Named>],
    ) -> Result<()> {
        let mut outputs = vec![Some(("-o", self.output.as_path()))];
        outputs.extend_from_slice(plots);
        crate::cmd::paths::check(inputs, &outputs)
    }

    /// The file to start from: `--base`, else the existing output, else an empty file.
    pub fn base_file(&self) -> Result<CalFile> {
        let p: &Path = self.base.as_deref().unwrap_or(&self.output);
        if self.base.is_some() || p.exists() {
            return CalFile::load(p).with_context(|| format!("base calibration {}", p.display()));
        }
        Ok(CalFile::new())
    }

    /// Saves `cal` with metadata naming `method`.
    pub fn save(&self, mut cal: CalFile, method: String) -> Result<()> {
        let created = Metadata::now(method);
        cal.metadata.created = created.created;
        cal.metadata.method = created.method;
        cal.save(&self.output)?;
        eprintln!("calibration written to {}", self.output.display());
        Ok(())
    }
}
