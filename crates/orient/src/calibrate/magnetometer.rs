//! `orient calibrate mag`: hard and soft iron (AN-1008 eq. 11, `b_c = D_s (b − b_h)`) by the
//! ellipsoid fit of [`orient_calib::mag::fit`], optionally aligned to the accelerometer axes
//! ([`orient_calib::mag::align_to_accel`]), with the report the command prints and the
//! calibration file it writes.

use crate::options::{flag, opt};
use anyhow::{Context, Result, bail};
use orient_calib::mag::{
    self, AlignOptions, FieldStrength, FitKind, MagAccelAlignment, MagFit, MagFitOptions,
};
use orient_core::Vector3;
use orient_core::models::{ImuModel, IntrinsicModel, MagModel};
use orient_io::calfile::CalFile;
use orient_io::log::units::ColumnUnit;
use orient_io::log::{LogReader, LogUnits, MagUnit};
use std::path::{Path, PathBuf};

/// A magnetometer recording in memory: every row's time, magnetometer sample (`None` on rows
/// without one) and, for the alignment, accelerometer and gyro.
#[derive(Clone, Debug)]
pub struct MagRecording {
    /// The file (or the name given to arrays).
    pub path: PathBuf,
    /// The magnetometer's unit as read (`counts` kept raw, physical units in µT).
    pub unit: MagUnit,
    /// Sample times, s.
    pub t_s: Vec<f64>,
    /// Magnetometer samples.
    pub mag: Vec<Option<Vector3<f64>>>,
    /// Accelerometer samples, when the log has them (SI or raw as read).
    pub acc: Option<Vec<Vector3<f64>>>,
    /// Gyro samples, when the log has them.
    pub gyr: Option<Vec<Vector3<f64>>>,
    /// Warnings about the time stamps (gaps, an implausible rate), one line each.
    pub warnings: Vec<String>,
}

impl MagRecording {
    /// Reads the rest of `reader` (opened on `path`); `tick` is called once per row. A log
    /// without magnetometer columns is refused.
    pub fn from_reader(path: &Path, mut reader: LogReader, tick: &mut dyn FnMut()) -> Result<Self> {
        if reader.columns().mag.is_none() {
            bail!(
                "{}: no magnetometer columns (mag_x, mag_y, mag_z); map them with {}",
                path.display(),
                opt("columns")
            );
        }
        let has_acc = reader.columns().acc.is_some();
        let has_gyr = reader.columns().gyr.is_some();
        let (mut t_s, mut mags, mut acc, mut gyr) = (vec![], vec![], vec![], vec![]);
        for rec in reader.by_ref() {
            let rec = rec?;
            tick();
            t_s.push(rec.sample.t_s);
            mags.push(rec.sample.mag);
            acc.push(rec.sample.acc);
            gyr.push(rec.sample.gyr);
        }
        Ok(Self {
            path: path.to_path_buf(),
            unit: reader.units().mag,
            t_s,
            mag: mags,
            acc: has_acc.then_some(acc),
            gyr: has_gyr.then_some(gyr),
            warnings: crate::input::gap_warnings(&reader),
        })
    }

    /// Reads `path` as `spec` says; with `align` the log needs accelerometer and gyro columns
    /// too.
    pub fn read(
        path: &Path,
        spec: &crate::InputSpec,
        align: bool,
        tick: &mut dyn FnMut(),
    ) -> Result<Self> {
        let mut ro = spec.read_options()?;
        if !align {
            ro = ro.sensors_optional();
        }
        Self::from_reader(path, spec.open_log(path, &ro)?, tick)
    }

    /// Arrays in `unit` (counts or µT; another physical unit is converted to µT as the log
    /// reader would): `mag` rows of NaN are rows without a sample; `t_s`
    /// (or none: rows 0.01 s apart) and `acc`, `gyr` (SI) for the alignment.
    pub fn from_arrays(
        name: &str,
        mag: &[Vector3<f64>],
        unit: MagUnit,
        t_s: Option<&[f64]>,
        acc: Option<&[Vector3<f64>]>,
        gyr: Option<&[Vector3<f64>]>,
    ) -> Result<Self> {
        let n = mag.len();
        for (what, v) in [("acc", acc), ("gyr", gyr)] {
            if let Some(v) = v {
                if v.len() != n {
                    bail!("{name}: {what} has {} rows, mag has {n}", v.len());
                }
                if let Some(i) = v.iter().position(|x| !x.iter().all(|c| c.is_finite())) {
                    bail!("{name}: {what}[{i}] is not finite");
                }
            }
        }
        let t = match t_s {
            Some(t) => {
                if t.len() != n {
                    bail!("{name}: t_s has {} values, mag has {n}", t.len());
                }
                if let Some(i) = (0..n).find(|&i| !t[i].is_finite() || (i > 0 && t[i] <= t[i - 1]))
                {
                    bail!(
                        "{name}: t_s[{i}] = {}: time stamps must be finite and increase strictly",
                        t[i]
                    );
                }
                t.to_vec()
            }
            None => (0..n).map(|i| i as f64 * 0.01).collect(),
        };
        // A row without a sample is NaN in all three; anything else non-finite is an error.
        if let Some(i) = mag
            .iter()
            .position(|m| !m.iter().all(|c| c.is_finite()) && !m.iter().all(|c| c.is_nan()))
        {
            bail!(
                "{name}: mag[{i}] is ({}, {}, {}): a row without a magnetometer sample is NaN in \
                 all three axes, every other value must be finite",
                mag[i].x,
                mag[i].y,
                mag[i].z
            );
        }
        let k = unit.to_si();
        Ok(Self {
            path: PathBuf::from(name),
            unit: if unit.is_raw() {
                unit
            } else {
                MagUnit::default()
            },
            t_s: t,
            mag: mag
                .iter()
                .map(|m| m.iter().all(|c| c.is_finite()).then(|| m * k))
                .collect(),
            acc: acc.map(<[_]>::to_vec),
            gyr: gyr.map(<[_]>::to_vec),
            warnings: Vec::new(),
        })
    }
}

/// Options of [`calibrate_mag`] (the flags of `orient calibrate mag`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MagOptions {
    /// The model: auto (chosen by the data), offset, diagonal, full.
    pub kind: FitKind,
    /// Local total field intensity, µT (from a world magnetic model); estimated when `None`
    /// (raw counts are then normalised to 1).
    pub field_ut: Option<f64>,
    /// Refine the algebraic fit geometrically.
    pub refine: bool,
    /// Reject outliers.
    pub outliers: bool,
    /// Align the magnetometer axes to the accelerometer's (needs still poses).
    pub align: bool,
}

impl Default for MagOptions {
    fn default() -> Self {
        Self {
            kind: FitKind::Auto,
            field_ut: None,
            refine: true,
            outliers: true,
            align: false,
        }
    }
}

/// The fit kind by its name on the command line: auto, offset, diagonal, full.
pub fn parse_fit_kind(s: &str) -> Result<FitKind> {
    Ok(match s {
        "auto" => FitKind::Auto,
        "offset" => FitKind::OffsetOnly,
        "diagonal" => FitKind::Diagonal,
        "full" => FitKind::FullSymmetric,
        _ => bail!(
            "{} must be auto, offset, diagonal or full, not `{s}`",
            opt("kind")
        ),
    })
}

/// A magnetometer calibration with the report of `orient calibrate mag`.
#[derive(Clone, Debug)]
pub struct MagCalibration {
    /// The ellipsoid fit and its quality (hard and soft iron, field strength, residuals,
    /// coverage, outliers, the models compared).
    pub fit: MagFit,
    /// The rotation to the accelerometer axes, with `align`.
    pub alignment: Option<MagAccelAlignment>,
    /// The model written to the file: `D = R D_s` with the alignment, else `D_s`.
    pub model: MagModel<f64>,
    /// The raw unit of the samples (the file's `raw_unit`).
    pub unit: MagUnit,
    /// Whether the field strength was given (else counts are normalised to 1).
    pub field_given: bool,
    /// The magnetometer samples fitted.
    pub samples: usize,
    /// The recording's name.
    pub name: String,
    /// The lines `orient calibrate mag` prints.
    pub report: Vec<String>,
}

/// Rows where the sensor is still: the accelerometer within 2 % of g of its values 0.1 s
/// before and after, and (with a gyro) the rate below 3 °/s.
fn still_rows(t: &[f64], acc: &[Vector3<f64>], gyr: Option<&[Vector3<f64>]>) -> Vec<bool> {
    let n = t.len();
    let tol = 0.02 * orient_core::STANDARD_GRAVITY;
    let (mut lo, mut hi) = (0usize, 0usize);
    (0..n)
        .map(|i| {
            while lo < i && t[i] - t[lo] > 0.1 {
                lo += 1;
            }
            while hi + 1 < n && t[hi + 1] - t[i] <= 0.1 {
                hi += 1;
            }
            let steady = (acc[i] - acc[lo]).norm() < tol && (acc[i] - acc[hi]).norm() < tol;
            let slow = gyr.is_none_or(|g| g[i].norm() < 3f64.to_radians());
            steady && slow && i > 0 && i + 1 < n
        })
        .collect()
}

/// Calibrates hard and soft iron from `rec` as `orient calibrate mag` does: the refusals of
/// data that cannot determine the parameters (too few samples, a planar rotation, too little
/// coverage, a disturbed field) say what to record instead.
pub fn calibrate_mag(rec: &MagRecording, opts: &MagOptions) -> Result<MagCalibration> {
    let name = rec.path.display().to_string();
    let (mut mags, mut mag_rows) = (Vec::new(), Vec::new());
    for (i, m) in rec.mag.iter().enumerate() {
        if let Some(m) = m {
            mags.push(*m);
            mag_rows.push(i);
        }
    }
    let counts = rec.unit.is_raw();
    let field = match opts.field_ut {
        Some(f) => {
            anyhow::ensure!(
                f.is_finite() && f > 0.0,
                "{} must be positive, not {f}",
                opt("field-ut")
            );
            FieldStrength::Given(f)
        }
        None if counts => FieldStrength::Given(1.0),
        None => FieldStrength::Estimate,
    };
    let fo = MagFitOptions {
        kind: opts.kind,
        field_strength: field,
        refine: opts.refine,
        outliers: if opts.outliers {
            MagFitOptions::default().outliers
        } else {
            None
        },
        ..MagFitOptions::default()
    };
    let fit =
        mag::fit(&mags, &fo).with_context(|| format!("magnetometer calibration of {name}"))?;
    let mut report: Vec<String> = fit.to_string().lines().map(String::from).collect();
    let mut model = fit.model(IntrinsicModel::identity())?;
    let mut alignment = None;
    if opts.align {
        let Some(acc) = rec.acc.as_deref() else {
            bail!(
                "{name}: {} needs the accelerometer (acc_x, acc_y, acc_z) recorded with the \
                 magnetometer",
                flag("align")
            );
        };
        // Only still samples measure gravity: the accelerometer steady over ±0.1 s (within
        // 2 % of g) and, when the log has a gyro, turning at less than 3 °/s.
        let still = still_rows(&rec.t_s, acc, rec.gyr.as_deref());
        let (s_acc, s_mag): (Vec<_>, Vec<_>) = mag_rows
            .iter()
            .zip(&mags)
            .filter(|(row, _)| still[**row])
            .map(|(row, m)| (acc[*row], *m))
            .unzip();
        if s_acc.len() < 200 {
            bail!(
                "{name}: {} needs the sensor held still in several orientations (it measures \
                 gravity against the field), but only {} magnetometer samples are still (of {}): \
                 record 10 or more static poses of a few seconds each, tilted in different \
                 directions, in the same log or a separate one",
                flag("align"),
                s_acc.len(),
                mags.len()
            );
        }
        let al = mag::align_to_accel(&s_acc, &s_mag, &model, &AlignOptions::default())
            .context("magnetometer-to-accelerometer alignment")?;
        let r = al.rotation.scaled_axis();
        report.push(format!(
            "alignment to the accelerometer: rotation {:.3}° about ({:.3}, {:.3}, {:.3}), dip {:.3}°, \
             RMS of g·m - cos(90°-dip) {:.2e} -> {:.2e} ({} samples)",
            r.norm().to_degrees(),
            r.x / r.norm().max(1e-300),
            r.y / r.norm().max(1e-300),
            r.z / r.norm().max(1e-300),
            al.dip_rad.to_degrees(),
            al.residual_before,
            al.residual_after,
            al.samples_used
        ));
        model = al.model;
        alignment = Some(al);
    }
    Ok(MagCalibration {
        fit,
        alignment,
        model,
        unit: rec.unit,
        field_given: opts.field_ut.is_some(),
        samples: mags.len(),
        name,
        report,
    })
}

impl MagCalibration {
    /// `b_c = D (b − b_h)` of one raw sample.
    pub fn correct(&self, b: &Vector3<f64>) -> Vector3<f64> {
        self.model.correct(b, None)
    }

    /// The calibration file: the magnetometer section of this model, the other sections from
    /// `base`, the metadata naming the method.
    pub fn cal_file(&self, base: CalFile) -> CalFile {
        let mut cal = base;
        let units = LogUnits {
            mag: self.unit,
            ..LogUnits::default()
        };
        let full = ImuModel {
            mag: self.model,
            ..ImuModel::identity()
        };
        cal.magnetometer = CalFile::from_model(&full, &units).magnetometer;
        if let Some(s) = cal.magnetometer.as_mut()
            && self.unit.is_raw()
            && !self.field_given
        {
            s.unit = MagUnit::Normalized;
        }
        super::stamp(&mut cal, self.method());
        cal
    }

    /// The method the file's metadata names.
    pub fn method(&self) -> String {
        format!(
            "orient calibrate mag ({} fit, {} samples of {})",
            self.fit.kind, self.samples, self.name
        )
    }
}
