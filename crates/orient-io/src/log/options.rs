//! What the caller can tell the reader: unit overrides, a column map, a sampling rate, the gap
//! threshold, which sensors are required and how many preamble lines precede the header.

use super::units::UnitOverrides;
use std::collections::BTreeMap;

/// The canonical column names a [`ReadOptions::column_map`] may map, in file order of a BROAD
/// log. `t` is the time column (aliases `t_s`, `time`), `temp` the temperature (alias
/// `temp_c`).
pub const CANONICAL_COLUMNS: [&str; 16] = [
    "t", "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z", "mag_x", "mag_y", "mag_z", "temp",
    "ref_qw", "ref_qx", "ref_qy", "ref_qz", "movement",
];

/// Normalises a canonical name given by the caller (`t_s`/`time` → `t`, `temp_c` → `temp`);
/// `None` when it is not one.
pub(crate) fn canonical(name: &str) -> Option<&'static str> {
    let n = name.trim().to_ascii_lowercase();
    match n.as_str() {
        "t" | "t_s" | "time" => Some("t"),
        "temp" | "temp_c" => Some("temp"),
        _ => CANONICAL_COLUMNS.iter().copied().find(|c| *c == n),
    }
}

/// Options of [`super::LogReader::open`]. `ReadOptions::default()` reads a BROAD file as it is.
#[derive(Clone, Debug, PartialEq)]
pub struct ReadOptions {
    /// Units declared by the caller, overriding header suffixes.
    pub units: UnitOverrides,
    /// Canonical name → header name in the file, e.g. `acc_x` → `AccX` (see
    /// [`CANONICAL_COLUMNS`]). A mapped column must exist; its unit is taken from a unit suffix
    /// of the mapped name if it has one (`ax_g`), else from [`Self::units`] or the default.
    pub column_map: BTreeMap<String, String>,
    /// Sampling rate, Hz. Without a time column the time of data row `i` (0-based) is
    /// `i / rate_hz`; with one, the rate gives the nominal step for gap detection.
    pub rate_hz: Option<f64>,
    /// A step `dt > gap_factor × nominal dt` is reported as a gap; the nominal step is
    /// `1 / rate_hz` if given, else the running median of the last 64 steps (from the 4th
    /// step on). Default 5.
    pub gap_factor: f64,
    /// Fail when the gyroscope columns are missing (default true). When false and they are
    /// missing, `sample.gyr` is NaN on every record.
    pub require_gyr: bool,
    /// Fail when the accelerometer columns are missing (default true). When false and they
    /// are missing, `sample.acc` is NaN on every record.
    pub require_acc: bool,
    /// Lines before the header (a preamble such as `Fs,100`). `None` (default): the header is
    /// the first of the first 64 lines that names a time, gyro, accelerometer or magnetometer
    /// column, or line 1 if none does.
    pub skip_lines: Option<usize>,
    /// Robot recordings ([`crate::bag`]): the `sensor_msgs/msg/Imu` topic to read (`None`:
    /// the only one). Ignored for CSV.
    pub imu_topic: Option<String>,
    /// Robot recordings: the `sensor_msgs/msg/MagneticField` topic (`None`: the only one, or
    /// no magnetometer when there is none). Ignored for CSV.
    pub mag_topic: Option<String>,
}

impl Default for ReadOptions {
    fn default() -> Self {
        Self {
            units: UnitOverrides::default(),
            column_map: BTreeMap::new(),
            rate_hz: None,
            gap_factor: 5.0,
            require_gyr: true,
            require_acc: true,
            skip_lines: None,
            imu_topic: None,
            mag_topic: None,
        }
    }
}

impl ReadOptions {
    /// Maps canonical column `canonical` (e.g. `acc_x`) to header `header` (e.g. `AccX`).
    pub fn map(mut self, canonical: &str, header: &str) -> Self {
        self.column_map
            .insert(canonical.trim().to_string(), header.trim().to_string());
        self
    }

    /// Adds the mappings of a comma-separated `canonical=header` list, e.g.
    /// `acc_x=ax,acc_y=ay,acc_z=az`. A group prefix maps all axes at once: `acc=a` maps
    /// `acc_x=ax, acc_y=ay, acc_z=az` (`ref_q=q` maps `ref_qw=qw` …).
    pub fn parse_column_map(mut self, spec: &str) -> Result<Self, String> {
        for item in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (k, v) = item
                .split_once('=')
                .ok_or_else(|| format!("column mapping `{item}` is not canonical=header"))?;
            let (k, v) = (k.trim(), v.trim());
            match k {
                "gyr" | "acc" | "mag" => {
                    for ax in ["x", "y", "z"] {
                        self = self.map(&format!("{k}_{ax}"), &format!("{v}{ax}"));
                    }
                }
                "ref_q" => {
                    for ax in ["w", "x", "y", "z"] {
                        self = self.map(&format!("ref_q{ax}"), &format!("{v}{ax}"));
                    }
                }
                _ => {
                    if canonical(k).is_none() {
                        return Err(format!(
                            "`{k}` is not a canonical column name (known: {})",
                            CANONICAL_COLUMNS.join(", ")
                        ));
                    }
                    self = self.map(k, v);
                }
            }
        }
        Ok(self)
    }

    /// With a sampling rate, Hz.
    pub fn rate_hz(mut self, rate_hz: f64) -> Self {
        self.rate_hz = Some(rate_hz);
        self
    }

    /// Only the sensors a calibration needs: gyro and accelerometer columns become optional.
    pub fn sensors_optional(mut self) -> Self {
        self.require_gyr = false;
        self.require_acc = false;
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn column_map_spec() {
        let o = ReadOptions::default()
            .parse_column_map("acc=a, gyr_x=GX, t_s=time")
            .unwrap();
        assert_eq!(o.column_map["acc_y"], "ay");
        assert_eq!(o.column_map["gyr_x"], "GX");
        assert_eq!(o.column_map["t_s"], "time");
        assert!(ReadOptions::default().parse_column_map("foo=bar").is_err());
        assert!(ReadOptions::default().parse_column_map("acc_x").is_err());
        assert_eq!(canonical("T_S"), Some("t"));
        assert_eq!(canonical("temp_c"), Some("temp"));
        assert_eq!(canonical("ref_qz"), Some("ref_qz"));
        assert_eq!(canonical("gyr"), None);
    }
}
