//! The project's one CSV IMU log format: a streaming, header-driven reader and an atomic writer.
//!
//! ## The format
//! A header line names the columns; every following line is one sample. Columns are found by
//! name, in any order, ignoring case:
//!
//! | quantity | header names | unit suffixes (default first) | empty / NaN |
//! |---|---|---|---|
//! | time | `t`, `time` + suffix, e.g. `t_s`, `t_ms` | `s`, `ms`, `us`, `ns` | error |
//! | gyroscope | `gyr_x`, `gyr_y`, `gyr_z` | `rad_s`, `deg_s`/`dps`, `counts` | error |
//! | accelerometer | `acc_x`, `acc_y`, `acc_z` | `m_s2`, `g`, `mg`, `counts` | error |
//! | magnetometer | `mag_x`, `mag_y`, `mag_z` (optional) | `ut`, `nt`, `gauss`, `mgauss`, `counts`, `norm` | no sample on that row |
//! | temperature | `temp`, `temp_c`, `temperature` (optional) | °C | no value |
//! | reference | `ref_qw`, `ref_qx`, `ref_qy`, `ref_qz` (optional) | – | reference lost |
//! | movement | `movement` (optional, 0/1) | – | no value |
//!
//! A unit suffix follows the name after `_` (`gyr_x_deg_s`, `acc_z_g`); without one the default
//! applies, which is that of the BROAD data set (s, rad/s, m/s², µT), so BROAD files read as they
//! are. The caller may declare units ([`UnitOverrides`], overriding suffixes), rename columns
//! ([`ReadOptions::column_map`], e.g. `acc_x` → `AccX`), give a sampling rate instead of a time
//! column, and let the gyro or accelerometer be absent (calibration input). Values are converted
//! on read to rad/s, m/s² (1 g = 9.80665 m/s²), µT and s; `counts` and `norm` pass through
//! unchanged. Any other column is kept: [`Record::get`] returns it by header name.
//!
//! Lines before the header (a preamble like `Fs,100` in the MPU-6050 and QMC5883L logs) are
//! skipped: the header is the first line that names a time or sensor column, and `Fs,<rate>` in
//! the preamble gives the rate of a log without time column.
//!
//! ## Checks
//! Every error names the file, the 1-based line (header = line 1) and the column: missing
//! required column (listing the headers found), wrong field count, empty or non-numeric field,
//! NaN/inf in time, gyro or accelerometer, time not strictly increasing. Gaps — a step longer than
//! [`ReadOptions::gap_factor`] (5) times the nominal step — are not errors but collected in
//! [`LogReader::gaps`].
//!
//! ## Writing
//! [`LogWriter`] writes the same format, see [`writer`] for the header it chooses.

pub mod columns;
pub mod error;
pub mod gaps;
pub mod options;
pub mod reader;
pub mod record;
mod rows;
pub mod summary;
pub mod units;
pub mod writer;

pub use columns::Columns;
pub use error::LogError;
pub use gaps::Gap;
pub use options::{CANONICAL_COLUMNS, ReadOptions};
pub use reader::{BagTopics, LogReader};
pub use record::Record;
pub use summary::LogSummary;
pub use units::{AccUnit, GyrUnit, LogUnits, MagUnit, TimeUnit, UnitOverrides};
pub use writer::{HeaderStyle, LogWriter, WriteOptions};
