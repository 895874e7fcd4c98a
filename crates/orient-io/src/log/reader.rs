//! The streaming log reader.

use super::columns::{Columns, looks_like_header, resolve};
use super::error::LogError;
use super::gaps::{Gap, GapDetector};
use super::options::ReadOptions;
use super::record::Record;
use super::rows::{Fields, RowError, Rows};
use super::units::{ColumnUnit, LogUnits};
use crate::bag::{BagFormat, BagLog, BagRow};
use orient_core::nalgebra::Quaternion;
use orient_core::{ImuSample, UnitQuaternion, Vector3};
use std::fs::File;
use std::io::{BufRead, BufReader, Cursor, Read};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The header is searched for in at most this many lines when [`ReadOptions::skip_lines`] is
/// `None`.
pub const HEADER_SEARCH_LINES: usize = 64;

/// Reads a CSV IMU log row by row; see the [module documentation](super).
///
/// Iterating yields one `Result<Record, LogError>` per data row. Errors confined to a row
/// ([`LogError::is_row_error`]) leave the reader usable, so a caller may skip bad rows; after
/// any other error the iterator ends.
///
/// ```
/// use orient_io::log::{LogReader, ReadOptions};
/// let csv = "t_s,gyr_x_deg_s,gyr_y_deg_s,gyr_z_deg_s,acc_x_g,acc_y_g,acc_z_g\n\
///            0.00,180,0,0,0,0,1\n\
///            0.01,0,0,0,0,0,1\n";
/// let mut r = LogReader::from_reader(csv.as_bytes(), "mem.csv", &ReadOptions::default())?;
/// let first = r.next().unwrap()?;
/// assert!((first.sample.gyr.x - std::f64::consts::PI).abs() < 1e-15);
/// assert_eq!(first.sample.acc.z, 9.80665);
/// assert_eq!(first.line, 2);
/// # Ok::<(), orient_io::log::LogError>(())
/// ```
pub struct LogReader {
    path: PathBuf,
    source: Source,
    /// For a robot recording: its format and the topics read.
    bag: Option<BagTopics>,
    columns: Arc<Columns>,
    preamble: Vec<String>,
    /// Lines before the header.
    offset: u64,
    rate_hz: Option<f64>,
    scale: Scales,
    rows: u64,
    prev_t: Option<f64>,
    gaps: GapDetector,
    done: bool,
}

/// Where the rows come from.
enum Source {
    /// A CSV stream.
    Csv(Box<Rows>),
    /// The rows of a robot recording, decoded on open ([`crate::bag`]).
    Bag(std::vec::IntoIter<BagRow>),
}

/// What [`LogReader::bag`] tells about a robot recording.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BagTopics {
    /// The container format.
    pub format: BagFormat,
    /// The `sensor_msgs/msg/Imu` topic read.
    pub imu: String,
    /// The `MagneticField` topic read, if any.
    pub mag: Option<String>,
    /// The `Temperature` topic read, if any.
    pub temp: Option<String>,
    /// Every topic of the file with its type.
    pub all: Vec<crate::bag::Topic>,
}

/// The header a bag's rows are given: explicit SI units, as the ROS messages define them.
fn bag_header(log: &BagLog) -> Vec<String> {
    let mut h: Vec<String> = [
        "t_s",
        "gyr_x_rad_s",
        "gyr_y_rad_s",
        "gyr_z_rad_s",
        "acc_x_m_s2",
        "acc_y_m_s2",
        "acc_z_m_s2",
    ]
    .map(String::from)
    .to_vec();
    if log.mag_topic.is_some() {
        h.extend(["mag_x_ut", "mag_y_ut", "mag_z_ut"].map(String::from));
    }
    if log.temp_topic.is_some() {
        h.push("temp_c".into());
    }
    h
}

/// A stamp in ns as seconds: one correctly rounded division while the ns are exact in an
/// `f64` (below 2⁵³ ns, 104 days: a CSV's `25.0005` and a stamp of 25 000 500 000 ns give the
/// same number), else whole seconds plus the fraction (epoch stamps, to about 0.2 µs).
fn ns_to_s(ns: i64) -> f64 {
    if ns.unsigned_abs() < 1 << 53 {
        ns as f64 / 1e9
    } else {
        ns.div_euclid(1_000_000_000) as f64 + ns.rem_euclid(1_000_000_000) as f64 / 1e9
    }
}

/// The options that apply to a bag: units and column names are fixed by the message types.
fn bag_options(opts: &ReadOptions) -> ReadOptions {
    ReadOptions {
        gap_factor: opts.gap_factor,
        require_gyr: opts.require_gyr,
        require_acc: opts.require_acc,
        ..ReadOptions::default()
    }
}

#[derive(Clone, Copy, Debug)]
struct Scales {
    time: f64,
    gyr: f64,
    acc: f64,
    mag: f64,
}

impl Scales {
    fn of(u: &LogUnits) -> Self {
        Self {
            time: u.time.to_si(),
            gyr: u.gyr.to_si(),
            acc: u.acc.to_si(),
            mag: u.mag.to_si(),
        }
    }
}

impl std::fmt::Debug for LogReader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LogReader")
            .field("path", &self.path)
            .field("columns", &self.columns)
            .field("rows", &self.rows)
            .finish_non_exhaustive()
    }
}

impl LogReader {
    /// Opens `path` and reads its header. A robot recording (MCAP, ROS 2 `.db3`, ROS 1
    /// `.bag`, by content or extension: [`crate::bag::detect`]) is read through
    /// [`crate::bag`], with the columns `t_s`, `gyr_*_rad_s`, `acc_*_m_s2`, and `mag_*_ut` /
    /// `temp_c` where it has those topics.
    pub fn open(path: impl AsRef<Path>, opts: &ReadOptions) -> Result<Self, LogError> {
        let path = path.as_ref();
        // Hook: robot recordings (crate::bag).
        if let Some(format) = crate::bag::detect(path) {
            return Self::open_bag(path, format, opts);
        }
        let file = File::open(path).map_err(|source| LogError::Io {
            path: path.to_path_buf(),
            action: "open".into(),
            source,
        })?;
        Self::from_reader(file, path, opts)
    }

    fn open_bag(path: &Path, format: BagFormat, opts: &ReadOptions) -> Result<Self, LogError> {
        let choice = crate::bag::TopicChoice {
            imu: opts.imu_topic.as_deref(),
            mag: opts.mag_topic.as_deref(),
        };
        let log = crate::bag::read(path, format, &choice)?;
        let bo = bag_options(opts);
        let columns = resolve(path, 1, bag_header(&log), &bo, None)?;
        let bag = BagTopics {
            format,
            imu: log.imu_topic,
            mag: log.mag_topic,
            temp: log.temp_topic,
            all: log.topics,
        };
        Ok(Self {
            scale: Scales::of(&columns.units),
            columns: Arc::new(columns),
            path: path.to_path_buf(),
            source: Source::Bag(log.rows.into_iter()),
            bag: Some(bag),
            preamble: Vec::new(),
            offset: 0,
            rate_hz: None,
            rows: 0,
            prev_t: None,
            gaps: GapDetector::new(bo.gap_factor, None),
            done: false,
        })
    }

    /// For a robot recording, its format and the topics read; `None` for CSV.
    pub fn bag(&self) -> Option<&BagTopics> {
        self.bag.as_ref()
    }

    /// Reads a log from any byte stream; `name` is used in error messages.
    pub fn from_reader(
        input: impl Read + Send + 'static,
        name: impl AsRef<Path>,
        opts: &ReadOptions,
    ) -> Result<Self, LogError> {
        let path = name.as_ref().to_path_buf();
        let mut input = BufReader::with_capacity(1 << 16, LineEnds::new(input));
        // Read the lines up to the header ourselves: a preamble (`Fs,100`) is not CSV with
        // the header's field count.
        let mut lines: Vec<Vec<u8>> = Vec::new();
        let limit = opts.skip_lines.map_or(HEADER_SEARCH_LINES, |n| n + 1);
        let mut header_at = None;
        while lines.len() < limit {
            let mut buf = Vec::new();
            let n = input
                .read_until(b'\n', &mut buf)
                .map_err(|source| read_error(&path, source))?;
            if n == 0 {
                break;
            }
            lines.push(buf);
            let k = lines.len() - 1;
            match opts.skip_lines {
                Some(s) if k == s => {
                    header_at = Some(k);
                    break;
                }
                Some(_) => {}
                None => {
                    if looks_like_header(&split_line(&lines[k]), opts) {
                        header_at = Some(k);
                        break;
                    }
                }
            }
        }
        if lines.is_empty() || lines.iter().all(|l| l.trim_ascii().is_empty()) {
            return Err(LogError::Empty { path });
        }
        let header_at = match header_at {
            Some(k) => k,
            None if opts.skip_lines.is_some() => return Err(LogError::Empty { path }),
            None => 0,
        };
        let preamble: Vec<String> = lines[..header_at]
            .iter()
            .map(|l| String::from_utf8_lossy(l).trim_end().to_string())
            .collect();
        let rest: Vec<u8> = lines[header_at..].concat();
        let chained: Box<dyn BufRead + Send> = Box::new(Cursor::new(rest).chain(input));
        let mut csv = Box::new(Rows::new(chained));
        let offset = header_at as u64;
        let mut head = Fields::default();
        let got = csv
            .read(&mut head)
            .map_err(|e| row_error(&path, e, offset, &[]))?;
        if !got {
            return Err(LogError::Empty { path });
        }
        let header: Vec<String> = head
            .iter()
            .enumerate()
            .map(|(i, h)| {
                let h = if i == 0 {
                    h.trim_start_matches('\u{feff}')
                } else {
                    h
                };
                h.trim().to_string()
            })
            .collect();
        let columns = resolve(&path, offset + 1, header, opts, preamble_rate(&preamble))?;
        let mut reader = Self {
            scale: Scales::of(&columns.units),
            columns: Arc::new(columns),
            path,
            source: Source::Csv(csv),
            bag: None,
            preamble,
            offset,
            rate_hz: None,
            rows: 0,
            prev_t: None,
            gaps: GapDetector::new(opts.gap_factor, None),
            done: false,
        };
        reader.set_rate(opts);
        Ok(reader)
    }

    /// The rate and gap detector of `opts` for the resolved columns.
    fn set_rate(&mut self, opts: &ReadOptions) {
        let has_time = self.columns.idx.time.is_some();
        self.rate_hz = opts
            .rate_hz
            .or_else(|| (!has_time).then(|| preamble_rate(&self.preamble)).flatten());
        let nominal = if has_time {
            self.rate_hz.map(|r| 1.0 / r)
        } else {
            None
        };
        self.gaps = GapDetector::new(opts.gap_factor, nominal);
    }

    /// Interprets the header again with other options (units, column map, required sensors,
    /// rate), before any row is read: a caller that needs to see the header to choose its
    /// options (e.g. the units a calibration file implies) reads the input once, which a pipe
    /// or FIFO requires.
    pub fn reconfigure(&mut self, opts: &ReadOptions) -> Result<(), LogError> {
        if self.rows > 0 {
            return Err(LogError::BadOption {
                path: self.path.clone(),
                message: "the options cannot change after rows were read".into(),
            });
        }
        let bag_opts;
        let opts = if self.bag.is_some() {
            bag_opts = bag_options(opts);
            &bag_opts
        } else {
            opts
        };
        let columns = resolve(
            &self.path,
            self.offset + 1,
            self.columns.header.clone(),
            opts,
            preamble_rate(&self.preamble),
        )?;
        self.scale = Scales::of(&columns.units);
        self.columns = Arc::new(columns);
        self.set_rate(opts);
        Ok(())
    }

    /// The file name given to [`Self::open`] / [`Self::from_reader`].
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The header as read (trimmed).
    pub fn header(&self) -> &[String] {
        &self.columns.header
    }

    /// Which columns were recognised, and their units.
    pub fn columns(&self) -> &Columns {
        &self.columns
    }

    /// The units the values were converted from.
    pub fn units(&self) -> LogUnits {
        self.columns.units
    }

    /// The lines before the header (e.g. `Fs,100`), without line ends.
    pub fn preamble(&self) -> &[String] {
        &self.preamble
    }

    /// The sampling rate in use, Hz: the caller's, or for a log without a time column the one
    /// from a preamble line `Fs,<rate>`.
    pub fn rate_hz(&self) -> Option<f64> {
        self.rate_hz
    }

    /// Line number of the header (1 unless a preamble precedes it).
    pub fn header_line(&self) -> u64 {
        self.offset + 1
    }

    /// Gaps found so far (all of them once the iterator has ended), at most
    /// [`super::gaps::MAX_STORED_GAPS`].
    pub fn gaps(&self) -> &[Gap] {
        self.gaps.gaps()
    }

    /// Number of gaps found so far, including any not stored.
    pub fn gap_count(&self) -> u64 {
        self.gaps.count()
    }

    /// The nominal sampling step used for gap detection, s.
    pub fn nominal_dt(&self) -> Option<f64> {
        self.gaps.nominal_dt()
    }

    /// Number of data rows read so far (bad rows included).
    pub fn rows_read(&self) -> u64 {
        self.rows
    }

    /// Reads the remaining rows, stopping at the first error.
    pub fn read_all(&mut self) -> Result<Vec<Record>, LogError> {
        self.collect()
    }

    /// Reads the next data row into `rec`, reusing its buffers: the same rows and the same
    /// errors as the iterator ([`Iterator::next`]), without allocating per row. `None` at the
    /// end (and after an error that is not a [row error](LogError::is_row_error)); after an
    /// error `rec` holds no valid row.
    ///
    /// ```
    /// use orient_io::log::{LogReader, ReadOptions, Record};
    /// let csv = "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,label\n0,0,0,0,0,0,9.8,a\n0.01,0,0,0,0,0,9.8,b\n";
    /// let mut r = LogReader::from_reader(csv.as_bytes(), "mem.csv", &ReadOptions::default())?;
    /// let mut rec = Record::default();
    /// let mut labels = Vec::new();
    /// while let Some(row) = r.read_into(&mut rec) {
    ///     row?;
    ///     labels.push(rec.get("label").unwrap().to_string());
    /// }
    /// assert_eq!(labels, ["a", "b"]);
    /// assert_eq!(rec.line, 3);
    /// # Ok::<(), orient_io::log::LogError>(())
    /// ```
    pub fn read_into(&mut self, rec: &mut Record) -> Option<Result<(), LogError>> {
        if self.done {
            return None;
        }
        match self.next_record(rec) {
            Ok(true) => Some(Ok(())),
            Ok(false) => {
                self.done = true;
                None
            }
            Err(e) => {
                if !e.is_row_error() {
                    self.done = true;
                }
                Some(Err(e))
            }
        }
    }

    fn next_record(&mut self, rec: &mut Record) -> Result<bool, LogError> {
        let csv = match &mut self.source {
            Source::Csv(csv) => csv,
            Source::Bag(rows) => {
                let Some(r) = rows.next() else {
                    return Ok(false);
                };
                *rec = self.bag_record(r);
                return Ok(true);
            }
        };
        // The field buffers of the previous row, if `rec` has them, else new ones.
        let (columns, mut fields) = match rec.take_fields() {
            Some((c, f)) if Arc::ptr_eq(&c, &self.columns) => (c, f),
            _ => (
                self.columns.clone(),
                Fields::with_capacity(160, self.columns.header.len()),
            ),
        };
        let got = csv
            .read(&mut fields)
            .map_err(|e| row_error(&self.path, e, self.offset, &self.columns.header))?;
        if !got {
            return Ok(false);
        }
        // Every row ends with exactly one LF (see `LineEnds`), so the reader's
        // position after a row is the start of the next line. (The row's own start position
        // would count blank lines skipped before it.)
        let line = csv.line().saturating_sub(1) + self.offset;
        let index = self.rows;
        self.rows += 1;
        *rec = self.parse(line, index, &fields)?;
        rec.set_fields(columns, fields);
        Ok(true)
    }

    /// A row of a bag (its stamps were checked to increase by [`crate::bag`]).
    fn bag_record(&mut self, r: BagRow) -> Record {
        self.rows += 1;
        let t_s = ns_to_s(r.stamp_ns);
        if let Some(prev) = self.prev_t {
            self.gaps.push(r.index, prev, t_s);
        }
        self.prev_t = Some(t_s);
        let v = |a: [f64; 3]| Vector3::new(a[0], a[1], a[2]);
        Record::new(
            r.index,
            ImuSample {
                t_s,
                gyr: v(r.gyr),
                acc: v(r.acc),
                mag: r.mag.map(v),
                temp_c: r.temp_c,
            },
        )
    }

    fn parse(&mut self, line: u64, index: u64, f: &Fields) -> Result<Record, LogError> {
        let cols = &*self.columns;
        if f.len() != cols.header.len() {
            return Err(LogError::FieldCount {
                path: self.path.clone(),
                line,
                expected: cols.header.len(),
                found: f.len(),
            });
        }
        let p = FieldParser {
            path: &self.path,
            line,
            header: &cols.header,
            f,
        };
        let idx = &cols.idx;
        let s = self.scale;
        let t_s = match idx.time {
            Some(i) => p.required(i)? * s.time,
            None => index as f64 / self.rate_hz.unwrap_or(f64::NAN),
        };
        let vec3 = |v: [f64; 3], k: f64| Vector3::new(v[0] * k, v[1] * k, v[2] * k);
        let gyr = match idx.gyr {
            Some(i) => vec3(
                [p.required(i[0])?, p.required(i[1])?, p.required(i[2])?],
                s.gyr,
            ),
            None => Vector3::repeat(f64::NAN),
        };
        let acc = match idx.acc {
            Some(i) => vec3(
                [p.required(i[0])?, p.required(i[1])?, p.required(i[2])?],
                s.acc,
            ),
            None => Vector3::repeat(f64::NAN),
        };
        let mag = match idx.mag {
            Some(i) => {
                let v = [p.optional(i[0])?, p.optional(i[1])?, p.optional(i[2])?];
                match v {
                    [Some(x), Some(y), Some(z)] => Some(vec3([x, y, z], s.mag)),
                    _ => None,
                }
            }
            None => None,
        };
        let temp_c = match idx.temp {
            Some(i) => p.optional(i)?,
            None => None,
        };
        let ref_q = match idx.ref_q {
            Some(i) => {
                let v = [
                    p.optional(i[0])?,
                    p.optional(i[1])?,
                    p.optional(i[2])?,
                    p.optional(i[3])?,
                ];
                match v {
                    [Some(w), Some(x), Some(y), Some(z)] => {
                        let q = Quaternion::new(w, x, y, z);
                        let n = q.norm();
                        // (An infinite norm: its squares overflow, the normalised
                        // quaternion would be NaN.)
                        if !n.is_finite() || n <= 1e-9 {
                            return Err(LogError::BadQuaternion {
                                path: self.path.clone(),
                                line,
                                column: i.map(|k| cols.header[k].as_str()).join(","),
                                norm: n,
                            });
                        }
                        // A quaternion already of unit norm is kept bit for bit, so that a
                        // written log reads back exactly.
                        if (n - 1.0).abs() <= 4.0 * f64::EPSILON {
                            Some(UnitQuaternion::new_unchecked(q))
                        } else {
                            Some(UnitQuaternion::from_quaternion(q))
                        }
                    }
                    _ => None,
                }
            }
            None => None,
        };
        let movement = match idx.movement {
            Some(i) => p.flag(i)?,
            None => None,
        };
        if let Some(prev) = self.prev_t {
            // Both are finite here: the time column rejects NaN/inf.
            if t_s <= prev {
                return Err(LogError::NonIncreasingTime {
                    path: self.path.clone(),
                    line,
                    column: cols.time.clone().unwrap_or_else(|| "t".into()),
                    prev_s: prev,
                    t_s,
                });
            }
            self.gaps.push(line, prev, t_s);
        }
        self.prev_t = Some(t_s);
        let mut rec = Record::new(
            line,
            ImuSample {
                t_s,
                gyr,
                acc,
                mag,
                temp_c,
            },
        );
        rec.ref_q = ref_q;
        rec.movement = movement;
        Ok(rec)
    }
}

impl Iterator for LogReader {
    type Item = Result<Record, LogError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let mut rec = Record::default();
        Some(self.read_into(&mut rec)?.map(|()| rec))
    }
}

/// Parses the fields of one row, with errors naming file, line and column.
struct FieldParser<'a> {
    path: &'a Path,
    line: u64,
    header: &'a [String],
    f: &'a Fields,
}

impl FieldParser<'_> {
    /// The trimmed text of field `i` (`str::trim`, at once for a field that begins and ends
    /// with a printable ASCII character, as numbers do).
    fn text(&self, i: usize) -> &str {
        let s = self.f.get(i).unwrap_or("");
        match (s.as_bytes().first(), s.as_bytes().last()) {
            (Some(a), Some(b)) if a.is_ascii_graphic() && b.is_ascii_graphic() => s,
            _ => s.trim(),
        }
    }

    fn number(&self, i: usize) -> Result<Option<f64>, LogError> {
        let s = self.text(i);
        if s.is_empty() {
            return Ok(None);
        }
        crate::num::parse_f64(s)
            .map(Some)
            .map_err(|_| LogError::NonNumeric {
                path: self.path.to_path_buf(),
                line: self.line,
                column: self.header[i].clone(),
                value: s.to_string(),
            })
    }

    /// A value that must be present and finite.
    fn required(&self, i: usize) -> Result<f64, LogError> {
        // A plain decimal (the usual field) is finite: no further check.
        match crate::num::parse_decimal(self.text(i)) {
            Some(v) => Ok(v),
            None => self.required_other(i),
        }
    }

    /// [`Self::required`] for any other text (empty, NaN, exponents, an error).
    #[cold]
    fn required_other(&self, i: usize) -> Result<f64, LogError> {
        match self.number(i)? {
            None => Err(LogError::EmptyField {
                path: self.path.to_path_buf(),
                line: self.line,
                column: self.header[i].clone(),
            }),
            Some(v) if !v.is_finite() => Err(self.not_finite(i)),
            Some(v) => Ok(v),
        }
    }

    /// A value that may be empty or NaN (→ `None`) but not infinite.
    fn optional(&self, i: usize) -> Result<Option<f64>, LogError> {
        match crate::num::parse_decimal(self.text(i)) {
            Some(v) => Ok(Some(v)),
            None => self.optional_other(i),
        }
    }

    /// [`Self::optional`] for any other text.
    #[cold]
    fn optional_other(&self, i: usize) -> Result<Option<f64>, LogError> {
        match self.number(i)? {
            Some(v) if v.is_nan() => Ok(None),
            Some(v) if v.is_infinite() => Err(self.not_finite(i)),
            v => Ok(v),
        }
    }

    fn flag(&self, i: usize) -> Result<Option<bool>, LogError> {
        let s = self.text(i);
        let is = |names: &[&str]| names.iter().any(|n| s.eq_ignore_ascii_case(n));
        if is(&["", "nan"]) {
            Ok(None)
        } else if is(&["0", "0.0", "false"]) {
            Ok(Some(false))
        } else if is(&["1", "1.0", "true"]) {
            Ok(Some(true))
        } else {
            Err(LogError::BadFlag {
                path: self.path.to_path_buf(),
                line: self.line,
                column: self.header[i].clone(),
                value: s.to_string(),
            })
        }
    }

    fn not_finite(&self, i: usize) -> LogError {
        LogError::NotFinite {
            path: self.path.to_path_buf(),
            line: self.line,
            column: self.header[i].clone(),
            value: self.text(i).to_string(),
        }
    }
}

/// Normalises line ends to LF (CRLF → LF, a lone CR → LF) and appends an LF to a stream that
/// does not end with one. Every CSV row is then terminated by exactly one LF, so the reader's
/// position after a row is the start of the next line, and line numbers are exact for LF,
/// CRLF and CR files alike. (A CR inside a quoted field becomes an LF, too.)
///
/// It also caps the length of a line at [`MAX_LINE_BYTES`]: a longer one is an error naming
/// its line ([`LineTooLong`] inside an [`std::io::Error`]) instead of a buffer that grows
/// with it.
struct LineEnds<R> {
    inner: R,
    /// The last byte emitted was a CR turned into LF: drop an LF that follows it.
    after_cr: bool,
    last: u8,
    done: bool,
    /// The 1-based line being emitted and the bytes emitted of it so far.
    line: u64,
    line_bytes: usize,
}

/// The longest line the reader accepts, bytes (a row of an IMU log is some 100-300 bytes).
pub const MAX_LINE_BYTES: usize = 1 << 20;

/// The payload of the I/O error [`LineEnds`] returns for a line longer than
/// [`MAX_LINE_BYTES`].
#[derive(Debug)]
struct LineTooLong {
    line: u64,
}

impl std::fmt::Display for LineTooLong {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "line {} is longer than {MAX_LINE_BYTES} bytes",
            self.line
        )
    }
}

impl std::error::Error for LineTooLong {}

impl<R: Read> LineEnds<R> {
    fn new(inner: R) -> Self {
        Self {
            inner,
            after_cr: false,
            last: b'\n',
            done: false,
            line: 1,
            line_bytes: 0,
        }
    }

    /// Turns CRLF and a lone CR into LF in place (the output is never longer than the
    /// input); returns the length of the output.
    fn normalise(&mut self, buf: &mut [u8]) -> usize {
        let mut w = 0;
        for r in 0..buf.len() {
            let b = buf[r];
            match b {
                b'\r' => {
                    buf[w] = b'\n';
                    w += 1;
                    self.after_cr = true;
                }
                b'\n' if self.after_cr => self.after_cr = false,
                _ => {
                    buf[w] = b;
                    w += 1;
                    self.after_cr = false;
                }
            }
        }
        w
    }

    /// Counts the emitted bytes `out` into the line lengths; an error past the cap.
    fn count(&mut self, out: &[u8]) -> std::io::Result<()> {
        let mut start = 0;
        for end in memchr::memchr_iter(b'\n', out).chain([out.len()]) {
            self.line_bytes += end - start;
            if self.line_bytes > MAX_LINE_BYTES {
                self.done = true;
                return Err(std::io::Error::new(
                    std::io::ErrorKind::InvalidData,
                    LineTooLong { line: self.line },
                ));
            }
            if end < out.len() {
                self.line += 1;
                self.line_bytes = 0;
            }
            start = end + 1;
        }
        Ok(())
    }
}

impl<R: Read> Read for LineEnds<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if buf.is_empty() {
            return Ok(0);
        }
        loop {
            if self.done {
                return Ok(0);
            }
            let n = self.inner.read(buf)?;
            if n == 0 {
                self.done = true;
                if self.last != b'\n' {
                    self.last = b'\n';
                    buf[0] = b'\n';
                    return Ok(1);
                }
                return Ok(0);
            }
            // Most files have no CR at all: their bytes pass as they are.
            let w = if !self.after_cr && memchr::memchr(b'\r', &buf[..n]).is_none() {
                n
            } else {
                self.normalise(&mut buf[..n])
            };
            if w > 0 {
                self.last = buf[w - 1];
                self.count(&buf[..w])?;
                return Ok(w);
            }
        }
    }
}

/// Splits a line on commas for header detection (quotes and white space stripped).
fn split_line(line: &[u8]) -> Vec<String> {
    String::from_utf8_lossy(line)
        .trim()
        .trim_start_matches('\u{feff}')
        .split(',')
        .map(|s| s.trim().trim_matches('"').trim().to_string())
        .collect()
}

/// A sampling rate from a preamble line `Fs,<rate>` (case-insensitive key).
fn preamble_rate(preamble: &[String]) -> Option<f64> {
    preamble.iter().find_map(|l| {
        let (k, v) = l.split_once(',')?;
        if k.trim().eq_ignore_ascii_case("fs") {
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|r| *r > 0.0 && r.is_finite())
        } else {
            None
        }
    })
}

/// A read error: a line past [`MAX_LINE_BYTES`] becomes [`LogError::LineTooLong`].
fn read_error(path: &Path, source: std::io::Error) -> LogError {
    if let Some(l) = source
        .get_ref()
        .and_then(|e| e.downcast_ref::<LineTooLong>())
    {
        return LogError::LineTooLong {
            path: path.to_path_buf(),
            line: l.line,
            limit: MAX_LINE_BYTES,
        };
    }
    LogError::Io {
        path: path.to_path_buf(),
        action: "read".into(),
        source,
    }
}

/// A record-layer error with its line (and for text that is not UTF-8, its column, named by
/// `header` where known).
fn row_error(path: &Path, e: RowError, offset: u64, header: &[String]) -> LogError {
    match e {
        RowError::Io(source) => read_error(path, source),
        RowError::Utf8 {
            line,
            field,
            valid_up_to,
        } => LogError::NotUtf8 {
            path: path.to_path_buf(),
            line: line + offset,
            column: match header.get(field) {
                Some(h) => format!("`{h}`"),
                None => format!("{}", field + 1),
            },
            byte: valid_up_to + 1,
        },
    }
}
