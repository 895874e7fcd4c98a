//! One BROAD trial: the IMU samples, the optical reference and the movement mask, read with
//! orient-io's [`orient_io::log::LogReader`].
//!
//! Columns (see the data set's README): `t_s, gyr_x..z (rad/s), acc_x..z (m/s²), mag_x..z (µT),
//! ref_qw, ref_qx, ref_qy, ref_qz (sensor to ENU, empty/NaN where markers were lost),
//! movement (0/1)`. Without a movement column every row counts.

use crate::BenchError;
use nalgebra::UnitQuaternion;
use orient_core::ImuSample;
use orient_io::log::{LogReader, ReadOptions};
use std::path::Path;

/// One recorded trial.
#[derive(Clone, Debug)]
pub struct Trial {
    /// File stem, e.g. `01_undisturbed_slow_rotation_A`.
    pub name: String,
    /// The IMU samples (calibrated), in file order.
    pub samples: Vec<ImuSample<f64>>,
    /// Reference attitude (sensor to ENU) per sample; `None` where markers were lost.
    pub q_ref: Vec<Option<UnitQuaternion<f64>>>,
    /// Whether each sample belongs to the movement phase the metrics are computed over.
    pub movement: Vec<bool>,
}

impl Trial {
    /// Loads a trial CSV.
    pub fn load(path: &Path) -> Result<Self, BenchError> {
        let mut rd = LogReader::open(path, &ReadOptions::default())?;
        let records = rd.read_all()?;
        let mut trial = Trial {
            name: path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            samples: Vec::with_capacity(records.len()),
            q_ref: Vec::with_capacity(records.len()),
            movement: Vec::with_capacity(records.len()),
        };
        // Without a movement column every row with a reference counts (as `orient fuse`).
        let has_movement = rd.columns().movement.is_some();
        for r in records {
            trial.samples.push(r.sample);
            trial.q_ref.push(r.ref_q);
            trial.movement.push(r.movement.unwrap_or(!has_movement));
        }
        Ok(trial)
    }

    /// The same trial without magnetometer readings (6D).
    pub fn without_mag(&self) -> Trial {
        let mut t = self.clone();
        for s in &mut t.samples {
            s.mag = None;
        }
        t
    }
}

/// The trial CSV files of a folder, sorted by name.
pub fn trial_files(folder: &Path) -> Result<Vec<std::path::PathBuf>, BenchError> {
    let rd = std::fs::read_dir(folder).map_err(|e| BenchError::Io {
        path: folder.display().to_string(),
        source: e,
    })?;
    let mut files: Vec<_> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "csv"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(BenchError::Empty(folder.display().to_string()));
    }
    Ok(files)
}
