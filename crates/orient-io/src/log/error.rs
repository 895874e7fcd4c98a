//! The error type of the log reader and writer.
//!
//! Every message names the file, and where it concerns a row, the 1-based line number (the
//! header is line 1 unless a preamble precedes it) and the column as spelled in the file.

use crate::num::Compact;
use std::path::PathBuf;

/// What went wrong reading or writing a CSV log.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LogError {
    /// The file could not be opened, read, written or renamed.
    #[error("{path}: {action}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What was being done (`open`, `read`, `write`, `rename to …`).
        action: String,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// The CSV layer failed on a row (e.g. invalid UTF-8, unterminated quote).
    #[error("{path} line {line}: malformed CSV: {message}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: u64,
        /// The CSV parser's description.
        message: String,
    },
    /// A line is longer than the reader accepts ([`super::reader::MAX_LINE_BYTES`]).
    #[error(
        "{path} line {line}: the line is longer than {limit} bytes: not a log row (a binary file, or a missing line end?)"
    )]
    LineTooLong {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: u64,
        /// The limit, bytes.
        limit: usize,
    },
    /// A field is not UTF-8 text.
    #[error(
        "{path} line {line}, column {column}: not UTF-8 (invalid byte at byte {byte} of the field); save the file as UTF-8 or ASCII"
    )]
    NotUtf8 {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: u64,
        /// The column: its header name in backquotes, or its 1-based number.
        column: String,
        /// 1-based position of the first invalid byte within the field.
        byte: usize,
    },
    /// The file has no header line.
    #[error("{path}: the file is empty (no header line)")]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// A required column is not in the header.
    #[error(
        "{path} line {line} (header): missing required column `{column}` (looked for {looked_for}); headers found: {found}"
    )]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// Line number of the header.
        line: u64,
        /// The canonical name of the missing column (e.g. `gyr_x`).
        column: String,
        /// The header names that would have been accepted.
        looked_for: String,
        /// The headers the file has, comma-separated.
        found: String,
    },
    /// Two header columns claim the same quantity (e.g. `gyr_x` and `gyr_x_deg_s`).
    #[error("{path} line {line} (header): columns `{first}` and `{second}` both give `{column}`")]
    DuplicateColumn {
        /// The file.
        path: PathBuf,
        /// Line number of the header.
        line: u64,
        /// The canonical name.
        column: String,
        /// The first header claiming it.
        first: String,
        /// The second header claiming it.
        second: String,
    },
    /// The three axes of one sensor declare different units.
    #[error(
        "{path} line {line} (header): columns of `{group}` declare different units ({units}); use one unit per sensor or override it"
    )]
    InconsistentUnits {
        /// The file.
        path: PathBuf,
        /// Line number of the header.
        line: u64,
        /// The group (`gyr`, `acc`, `mag`).
        group: &'static str,
        /// The columns and units found.
        units: String,
    },
    /// There is no time column and no sampling rate was given.
    #[error(
        "{path} line {line} (header): no time column (t_s, t_ms, t_us, t_ns) and no sampling rate given; headers found: {found}"
    )]
    NoTime {
        /// The file.
        path: PathBuf,
        /// Line number of the header.
        line: u64,
        /// The headers the file has.
        found: String,
    },
    /// A row has a different number of fields than the header.
    #[error("{path} line {line}: {found} fields, the header has {expected}")]
    FieldCount {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: u64,
        /// Number of header columns.
        expected: usize,
        /// Number of fields on the row.
        found: usize,
    },
    /// A required field is empty.
    #[error("{path} line {line}, column `{column}`: empty field where a value is required")]
    EmptyField {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: u64,
        /// The column as named in the header.
        column: String,
    },
    /// A field is not a number.
    #[error("{path} line {line}, column `{column}`: `{value}` is not a number")]
    NonNumeric {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: u64,
        /// The column as named in the header.
        column: String,
        /// The offending text.
        value: String,
    },
    /// A field is NaN or infinite where a finite value is required.
    #[error(
        "{path} line {line}, column `{column}`: `{value}` is not finite, a finite value is required"
    )]
    NotFinite {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: u64,
        /// The column as named in the header.
        column: String,
        /// The offending text.
        value: String,
    },
    /// Time does not increase strictly from one row to the next.
    #[error(
        "{path} line {line}, column `{column}`: time {} s does not increase (previous row: {} s)",
        Compact(*.t_s),
        Compact(*.prev_s)
    )]
    NonIncreasingTime {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: u64,
        /// The time column as named in the header.
        column: String,
        /// Previous time, s.
        prev_s: f64,
        /// This row's time, s.
        t_s: f64,
    },
    /// A flag column holds something other than 0/1/true/false.
    #[error("{path} line {line}, column `{column}`: `{value}` is not a flag (0, 1, true, false)")]
    BadFlag {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: u64,
        /// The column as named in the header.
        column: String,
        /// The offending text.
        value: String,
    },
    /// The reference quaternion has (near) zero norm.
    #[error(
        "{path} line {line}, columns `{column}`: reference quaternion has norm {}, cannot normalise",
        Compact(*.norm)
    )]
    BadQuaternion {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: u64,
        /// The four columns as named in the header.
        column: String,
        /// Its norm.
        norm: f64,
    },
    /// The caller's options are invalid (unknown canonical name in the column map, a
    /// non-positive rate, …).
    #[error("{path}: invalid option: {message}")]
    BadOption {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A robot recording (MCAP, ROS 2 `.db3`, ROS 1 `.bag`) is damaged, lacks the topic asked
    /// for, or holds a message that does not decode or a stamp that does not increase; the
    /// message names the topic, the message's number on it and its log time where there is one.
    #[error("{path}: {message}")]
    Bag {
        /// The file.
        path: PathBuf,
        /// What is wrong, and where.
        message: String,
    },
    /// The writer was given a row with the wrong number of extra values, or a sample lacking
    /// a value its header promises.
    #[error("{path} line {line}: {message}")]
    BadRow {
        /// The file being written (the final name).
        path: PathBuf,
        /// The line that would have been written.
        line: u64,
        /// What is wrong.
        message: String,
    },
}

impl LogError {
    /// The 1-based line the error concerns, where there is one.
    pub fn line(&self) -> Option<u64> {
        use LogError::*;
        match self {
            Io { .. } | Empty { .. } | BadOption { .. } | Bag { .. } => None,
            Csv { line, .. }
            | LineTooLong { line, .. }
            | NotUtf8 { line, .. }
            | MissingColumn { line, .. }
            | DuplicateColumn { line, .. }
            | InconsistentUnits { line, .. }
            | NoTime { line, .. }
            | FieldCount { line, .. }
            | EmptyField { line, .. }
            | NonNumeric { line, .. }
            | NotFinite { line, .. }
            | NonIncreasingTime { line, .. }
            | BadFlag { line, .. }
            | BadQuaternion { line, .. }
            | BadRow { line, .. } => Some(*line),
        }
    }

    /// True for errors confined to one data row; the reader can carry on after them.
    pub fn is_row_error(&self) -> bool {
        use LogError::*;
        matches!(
            self,
            FieldCount { .. }
                | EmptyField { .. }
                | NonNumeric { .. }
                | NotFinite { .. }
                | NonIncreasingTime { .. }
                | BadFlag { .. }
                | BadQuaternion { .. }
        )
    }
}
