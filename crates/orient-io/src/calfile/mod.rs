//! The calibration file: a versioned TOML description of an IMU's sensor models (CH Robotics
//! AN-1008 eq. 3–12), converted to and from [`orient_core::models::ImuModel`].
//!
//! ## Example (schema version 1)
//! The file `crates/orient-io/examples/calibration.toml` is a complete, commented example;
//! in short:
//!
//! ```toml
//! schema_version = 1
//!
//! [metadata]
//! device = "MPU-6050"
//! serial = "A1"
//! created = 2026-12-13T14:00:00Z
//! method = "tedaldi multi-position"
//!
//! [accelerometer]
//! raw_unit = "counts"             # what the model's input is in
//! unit = "m_s2"                   # what its output is in
//! misalignment = [[1.0, 0.0, 0.0], [0.002, 1.0, 0.0], [-0.001, 0.003, 1.0]]  # rows
//! sensitivity = [1671.1, 1669.8, 1650.2]   # counts per m/s², temperature-independent
//! bias = [-310.0, 25.5, 402.0]             # counts
//!
//! [gyroscope]
//! raw_unit = "counts"
//! unit = "rad_s"
//! g_sensitivity = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]  # counts per m/s²
//! [gyroscope.sensitivity]          # temperature polynomials in (T − t_ref_c)
//! t_ref_c = 25.0
//! range_c = [-10.0, 60.0]
//! x = [7505.7, 0.8]                # c0 + c1 (T − 25)
//! y = [7505.7]
//! z = [7505.7, 0.5, -0.01]
//!
//! [magnetometer]
//! raw_unit = "counts"
//! unit = "ut"
//! hard_iron = [12.0, -3.5, 40.1]   # µT
//! soft_iron = [[1.02, 0.01, 0.0], [0.01, 0.98, 0.0], [0.0, 0.0, 1.0]]
//! ```
//!
//! Meaning of each key: see [`schema`]. Missing sections and keys are the ideal sensor.
//! Unknown keys are an error (a typo must not silently fall back to identity), except in
//! `[metadata]`, which keeps any extra key.
//!
//! ## Versions
//! `schema_version` is required. This build writes [`SCHEMA_VERSION`] and reads versions up to
//! it; a newer file is refused with a message saying so rather than half-read.

pub mod convert;
pub mod error;
pub mod schema;
pub mod timestamp;

pub use error::CalError;
pub use schema::{
    AccelSection, AxisPoly, GyroSection, MagSection, Metadata, Rows3, Thermal, ThermalTable,
};

use crate::log::{LogUnits, UnitOverrides};
use convert::{Ctx, check_output, rows, thermal_to_file};
use orient_core::models::{AccelModel, GyroModel, ImuModel, IntrinsicModel, MagModel, ThermalVec3};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The schema version this build writes and the newest it reads.
pub const SCHEMA_VERSION: u32 = 1;

/// A calibration file. Build one with [`CalFile::from_model`] or [`CalFile::new`], or
/// [`CalFile::load`] it.
///
/// ```
/// use orient_io::calfile::CalFile;
/// use orient_io::log::LogUnits;
/// use orient_core::models::ImuModel;
/// let model = ImuModel::<f64>::identity();
/// let text = CalFile::from_model(&model, &LogUnits::default()).to_toml_string()?;
/// let back = CalFile::from_toml_str(&text, "mem.toml")?.to_model()?;
/// assert_eq!(back, model);
/// # Ok::<(), orient_io::calfile::CalError>(())
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalFile {
    /// Schema version, [`SCHEMA_VERSION`] when written by this build.
    pub schema_version: u32,
    /// Where the calibration comes from.
    #[serde(default)]
    pub metadata: Metadata,
    /// Accelerometer (absent: ideal).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accelerometer: Option<AccelSection>,
    /// Gyroscope (absent: ideal).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gyroscope: Option<GyroSection>,
    /// Magnetometer (absent: ideal).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub magnetometer: Option<MagSection>,
    /// The file it was loaded from, for error messages.
    #[serde(skip)]
    origin: Option<PathBuf>,
}

impl Default for CalFile {
    fn default() -> Self {
        Self::new()
    }
}

impl CalFile {
    /// An empty file of the current version: every sensor ideal.
    pub fn new() -> Self {
        Self {
            schema_version: SCHEMA_VERSION,
            metadata: Metadata::default(),
            accelerometer: None,
            gyroscope: None,
            magnetometer: None,
            origin: None,
        }
    }

    /// Reads and checks a calibration file (version, syntax, key names and types).
    pub fn load(path: impl AsRef<Path>) -> Result<Self, CalError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| CalError::Io {
            path: path.to_path_buf(),
            action: "read".into(),
            source,
        })?;
        Self::from_toml_str(&text, path)
    }

    /// Loads a file and builds its model in one step.
    pub fn load_model(path: impl AsRef<Path>) -> Result<ImuModel<f64>, CalError> {
        Self::load(path)?.to_model()
    }

    /// Parses TOML text; `name` is used in error messages.
    pub fn from_toml_str(text: &str, name: impl AsRef<Path>) -> Result<Self, CalError> {
        let path = name.as_ref().to_path_buf();
        let parse_err = |e: toml::de::Error| CalError::Parse {
            path: path.clone(),
            message: e.to_string().trim_end().to_string(),
        };
        // The version first: a newer file may have keys this build does not know, and the
        // version is the message the user needs then.
        let table: toml::Table = toml::from_str(text).map_err(parse_err)?;
        match table
            .get("schema_version")
            .and_then(toml::Value::as_integer)
        {
            None => {
                return Err(CalError::MissingVersion {
                    path,
                    supported: SCHEMA_VERSION,
                });
            }
            Some(v) if v > SCHEMA_VERSION as i64 => {
                return Err(CalError::UnsupportedVersion {
                    path,
                    found: v,
                    supported: SCHEMA_VERSION,
                    hint: "; the file was written by a newer orient — update orient to read it",
                });
            }
            Some(v) if v < 1 => {
                return Err(CalError::UnsupportedVersion {
                    path,
                    found: v,
                    supported: SCHEMA_VERSION,
                    hint: "",
                });
            }
            Some(_) => {}
        }
        let mut cal: CalFile = toml::from_str(text).map_err(parse_err)?;
        cal.origin = Some(path);
        Ok(cal)
    }

    /// The TOML text.
    pub fn to_toml_string(&self) -> Result<String, CalError> {
        toml::to_string(self).map_err(|e| CalError::Serialize {
            path: self.path().to_path_buf(),
            message: e.to_string(),
        })
    }

    /// Writes the file atomically (temporary file in the same directory, then rename).
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), CalError> {
        let path = path.as_ref();
        let text = self.to_toml_string()?;
        let io = |action: String, source| CalError::Io {
            path: path.to_path_buf(),
            action,
            source,
        };
        let mut f = crate::atomic::AtomicFile::create(path).map_err(|e| io("create".into(), e))?;
        use std::io::Write;
        f.write_all(text.as_bytes())
            .map_err(|e| io("write".into(), e))?;
        f.commit().map_err(|e| io("commit".into(), e))
    }

    /// The path the file was loaded from (`<memory>` if none).
    pub fn path(&self) -> &Path {
        self.origin
            .as_deref()
            .unwrap_or_else(|| Path::new("<memory>"))
    }

    /// The raw units, to tell [`crate::log::LogReader`] how to read the raw input of this
    /// calibration (see [`crate::log::ReadOptions::units`]).
    pub fn raw_units(&self) -> UnitOverrides {
        UnitOverrides {
            time: None,
            gyr: self.gyroscope.as_ref().map(|s| s.raw_unit),
            acc: self.accelerometer.as_ref().map(|s| s.raw_unit),
            mag: self.magnetometer.as_ref().map(|s| s.raw_unit),
        }
    }

    /// The sensor models, mapping raw values as the log reader delivers them (raw unit, SI
    /// where physical) to SI output; see [`convert`] for the unit factors.
    pub fn to_model(&self) -> Result<ImuModel<f64>, CalError> {
        let ctx = Ctx { path: self.path() };

        let acc_s = self.accelerometer.clone().unwrap_or_default();
        check_output(&ctx, "accelerometer.unit", acc_s.unit, false)?;
        let (kr, ko) = (
            crate::log::units::ColumnUnit::to_si(acc_s.raw_unit),
            crate::log::units::ColumnUnit::to_si(acc_s.unit),
        );
        let acc_out_k = ko;
        let accel = AccelModel {
            intrinsic: intrinsic(
                &ctx,
                "accelerometer",
                acc_s.misalignment.as_ref(),
                acc_s.sensitivity.as_ref(),
                acc_s.bias.as_ref(),
                kr,
                ko,
            )?,
        };

        let gyr_s = self.gyroscope.clone().unwrap_or_default();
        check_output(&ctx, "gyroscope.unit", gyr_s.unit, false)?;
        let (kr, ko) = (
            crate::log::units::ColumnUnit::to_si(gyr_s.raw_unit),
            crate::log::units::ColumnUnit::to_si(gyr_s.unit),
        );
        let gyro = GyroModel {
            intrinsic: intrinsic(
                &ctx,
                "gyroscope",
                gyr_s.misalignment.as_ref(),
                gyr_s.sensitivity.as_ref(),
                gyr_s.bias.as_ref(),
                kr,
                ko,
            )?,
            g_sensitivity: ctx
                .matrix_or_zero("gyroscope.g_sensitivity", gyr_s.g_sensitivity.as_ref())?
                * (kr / acc_out_k),
        };

        let mag_s = self.magnetometer.clone().unwrap_or_default();
        check_output(&ctx, "magnetometer.unit", mag_s.unit, true)?;
        let (kr, ko) = (
            crate::log::units::ColumnUnit::to_si(mag_s.raw_unit),
            crate::log::units::ColumnUnit::to_si(mag_s.unit),
        );
        let mag_intr = intrinsic(
            &ctx,
            "magnetometer",
            mag_s.misalignment.as_ref(),
            mag_s.sensitivity.as_ref(),
            mag_s.bias.as_ref(),
            kr,
            ko,
        )?;
        let hard = ctx.vector("magnetometer.hard_iron", mag_s.hard_iron.as_ref())? * ko;
        let soft = ctx.matrix("magnetometer.soft_iron", mag_s.soft_iron.as_ref())?;
        let mag =
            MagModel::new(mag_intr, hard, soft).map_err(|e| ctx.model_error("magnetometer", e))?;

        Ok(ImuModel { accel, gyro, mag })
    }

    /// A file holding `model`, whose raw inputs are in `raw` units (as the log reader
    /// delivers them: `counts` as they are, physical units in SI). Outputs are written in SI
    /// units (`m_s2`, `rad_s`, `ut`); every section is written in full. Metadata is empty —
    /// fill it in before saving.
    pub fn from_model(model: &ImuModel<f64>, raw: &LogUnits) -> Self {
        use crate::log::units::ColumnUnit;
        let write_intr = |m: &IntrinsicModel<f64>, kr: f64, ko: f64| {
            (
                Some(rows(m.misalignment())),
                Some(thermal_to_file(m.sensitivity(), kr / ko)),
                Some(thermal_to_file(m.bias(), kr)),
            )
        };
        let acc_out = crate::log::AccUnit::default();
        let (m, s, b) = write_intr(&model.accel.intrinsic, raw.acc.to_si(), acc_out.to_si());
        let accelerometer = AccelSection {
            raw_unit: raw.acc,
            unit: acc_out,
            misalignment: m,
            sensitivity: s,
            bias: b,
        };
        let gyr_out = crate::log::GyrUnit::default();
        let kr = raw.gyr.to_si();
        let (m, s, b) = write_intr(&model.gyro.intrinsic, kr, gyr_out.to_si());
        let gyroscope = GyroSection {
            raw_unit: raw.gyr,
            unit: gyr_out,
            misalignment: m,
            sensitivity: s,
            bias: b,
            g_sensitivity: Some(rows(&(model.gyro.g_sensitivity * (acc_out.to_si() / kr)))),
        };
        let mag_out = crate::log::MagUnit::default();
        let (m, s, b) = write_intr(&model.mag.intrinsic, raw.mag.to_si(), mag_out.to_si());
        let h = model.mag.hard_iron() / mag_out.to_si();
        let magnetometer = MagSection {
            raw_unit: raw.mag,
            unit: mag_out,
            misalignment: m,
            sensitivity: s,
            bias: b,
            hard_iron: Some([h.x, h.y, h.z]),
            soft_iron: Some(rows(model.mag.soft_iron())),
        };
        Self {
            accelerometer: Some(accelerometer),
            gyroscope: Some(gyroscope),
            magnetometer: Some(magnetometer),
            ..Self::new()
        }
    }

    /// The same file with this metadata.
    pub fn with_metadata(mut self, metadata: Metadata) -> Self {
        self.metadata = metadata;
        self
    }
}

impl Metadata {
    /// Metadata with `created` set to now (UTC) and the given method.
    pub fn now(method: impl Into<String>) -> Self {
        Self {
            created: Some(timestamp::now()),
            method: Some(method.into()),
            ..Self::default()
        }
    }
}

fn intrinsic(
    ctx: &Ctx<'_>,
    section: &str,
    misalignment: Option<&Rows3>,
    sensitivity: Option<&Thermal>,
    bias: Option<&Thermal>,
    k_raw: f64,
    k_out: f64,
) -> Result<IntrinsicModel<f64>, CalError> {
    let m = ctx.matrix(&format!("{section}.misalignment"), misalignment)?;
    let s: ThermalVec3<f64> = ctx.thermal(
        &format!("{section}.sensitivity"),
        sensitivity,
        1.0,
        k_raw / k_out,
    )?;
    let b = ctx.thermal(&format!("{section}.bias"), bias, 0.0, k_raw)?;
    IntrinsicModel::new(m, s, b).map_err(|e| ctx.model_error(section, e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::log::{AccUnit, GyrUnit, MagUnit};
    use orient_core::Vector3;

    /// Whatever the raw units, `from_model` writes the outputs in SI (`m_s2`, `rad_s`, `ut`) and
    /// each raw-side number (sensitivity per SI output unit, bias) in the raw unit it names.
    #[test]
    fn from_model_writes_si_outputs_for_any_raw_unit() {
        let mut model = ImuModel::<f64>::identity();
        // A model on the reader's SI input: accelerometer bias 0.1 m/s², gyro bias 0.01 rad/s,
        // magnetometer bias 2 µT.
        let intr = |b: f64| {
            IntrinsicModel::new(
                orient_core::Matrix3::identity(),
                ThermalVec3::constant(Vector3::repeat(1.0)),
                ThermalVec3::constant(Vector3::repeat(b)),
            )
            .unwrap()
        };
        model.accel.intrinsic = intr(0.1);
        model.gyro.intrinsic = intr(0.01);
        model.mag = MagModel::new(
            intr(2.0),
            Vector3::zeros(),
            orient_core::Matrix3::identity(),
        )
        .unwrap();
        for raw in [
            LogUnits::default(),
            LogUnits {
                acc: AccUnit::G,
                gyr: GyrUnit::DegPerSec,
                mag: MagUnit::Gauss,
                ..LogUnits::default()
            },
        ] {
            let f = CalFile::from_model(&model, &raw);
            let (a, g, m) = (
                f.accelerometer.as_ref().unwrap(),
                f.gyroscope.as_ref().unwrap(),
                f.magnetometer.as_ref().unwrap(),
            );
            assert_eq!(
                (a.unit, g.unit, m.unit),
                (
                    AccUnit::MetersPerSec2,
                    GyrUnit::RadPerSec,
                    MagUnit::MicroTesla
                )
            );
            assert_eq!(
                (a.raw_unit, g.raw_unit, m.raw_unit),
                (raw.acc, raw.gyr, raw.mag)
            );
            use crate::log::units::ColumnUnit;
            let k = raw.acc.to_si();
            match (&a.bias, &a.sensitivity) {
                (Some(Thermal::Constant(b)), Some(Thermal::Constant(s))) => {
                    assert!((b[0] - 0.1 / k).abs() < 1e-15, "{b:?}");
                    assert!((s[0] - 1.0 / k).abs() < 1e-15, "{s:?}");
                }
                other => panic!("constant sections expected, got {other:?}"),
            }
            assert_eq!(f.to_model().unwrap(), model);
        }
    }
}
