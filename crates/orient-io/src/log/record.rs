//! One row of a log, converted.

use super::columns::Columns;
use super::rows::Fields;
use orient_core::{ImuSample, UnitQuaternion, Vector3};
use std::sync::Arc;

/// One data row: the IMU sample in SI units (or raw units for `counts`/`norm` columns), the
/// optional reference orientation and movement flag, and access to every field by header name.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// 1-based line number in the file (the header is line 1 unless a preamble precedes it); for
    /// a row whose quoted field spans lines, the line it ends on.
    pub line: u64,
    /// The sample: time in s, gyro rad/s, accelerometer m/s², magnetometer µT, temperature °C.
    /// `mag` is `None` on rows without a magnetometer value, `temp_c` likewise.
    pub sample: ImuSample<f64>,
    /// Reference orientation, sensor to earth (`None` where the reference was lost or the log
    /// has none).
    pub ref_q: Option<UnitQuaternion<f64>>,
    /// Movement flag (BROAD: 1 = the sample counts in the error metrics).
    pub movement: Option<bool>,
    fields: Option<(Arc<Columns>, Fields)>,
}

/// An empty record (time 0, zero rates and acceleration, line 0) for
/// [`super::LogReader::read_into`] to fill.
impl Default for Record {
    fn default() -> Self {
        Self::new(0, ImuSample::new(0.0, Vector3::zeros(), Vector3::zeros()))
    }
}

impl Record {
    /// A record without reference, flag or raw fields (e.g. for [`super::LogWriter::write`]).
    pub fn new(line: u64, sample: ImuSample<f64>) -> Self {
        Self {
            line,
            sample,
            ref_q: None,
            movement: None,
            fields: None,
        }
    }

    pub(crate) fn set_fields(&mut self, columns: Arc<Columns>, fields: Fields) {
        self.fields = Some((columns, fields));
    }

    /// The raw fields, taken out for [`super::LogReader::read_into`] to reuse their buffers.
    pub(crate) fn take_fields(&mut self) -> Option<(Arc<Columns>, Fields)> {
        self.fields.take()
    }

    /// The raw text of the field under header `name` (exact after trimming, else
    /// case-insensitive), trimmed; `None` when there is no such column or the record was not
    /// read from a file.
    pub fn get(&self, name: &str) -> Option<&str> {
        let (cols, rec) = self.fields.as_ref()?;
        rec.get(cols.index_of(name)?).map(str::trim)
    }

    /// The field under header `name` as a number: `None` when the column is absent or the field
    /// empty, `Some(Err)` when it is not a number.
    pub fn get_f64(&self, name: &str) -> Option<Result<f64, std::num::ParseFloatError>> {
        let s = self.get(name)?;
        if s.is_empty() { None } else { Some(s.parse()) }
    }
}
