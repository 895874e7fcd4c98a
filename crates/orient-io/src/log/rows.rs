//! The records of a CSV stream whose line ends are already LF ([`super::reader`]'s
//! `LineEnds`), read into reused [`Fields`].
//!
//! They are the records of RFC 4180 as the `csv` crate reads them with `flexible` and without
//! headers (comma, double quote, `""` inside quotes, blank lines skipped, a UTF-8 byte order
//! mark stripped before the first record): the first record and every line with a double
//! quote go through that crate's parser (`csv_core`, which also reads a quoted field over
//! several lines); any other line is split at its commas, which is what that parser makes of a
//! line without quotes, at a fraction of its cost. Positions are counted as the `csv` crate
//! counts them: the line where a read starts (blank lines before the record included) and the
//! line after the record.

use csv_core::ReadRecordResult;
use std::io::BufRead;

/// The fields of one record: their text one after the other, `sep` bytes apart (1: a line
/// split at its commas, kept as it is; 0: the unescaped fields of a quoted record), and where
/// each ends.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub(crate) struct Fields {
    text: String,
    ends: Vec<usize>,
    sep: usize,
}

impl Fields {
    /// Room for a record of `bytes` bytes and `fields` fields.
    pub(crate) fn with_capacity(bytes: usize, fields: usize) -> Self {
        Self {
            text: String::with_capacity(bytes),
            ends: Vec::with_capacity(fields),
            sep: 0,
        }
    }

    /// The number of fields.
    pub(crate) fn len(&self) -> usize {
        self.ends.len()
    }

    /// Field `i`, if there is one.
    pub(crate) fn get(&self, i: usize) -> Option<&str> {
        let end = *self.ends.get(i)?;
        let start = match i {
            0 => 0,
            _ => self.ends[i - 1] + self.sep,
        };
        self.text.get(start..end)
    }

    /// Every field in order.
    pub(crate) fn iter(&self) -> impl Iterator<Item = &str> {
        (0..self.len()).filter_map(|i| self.get(i))
    }

    /// Holds the fields of `line`, a line without quotes, split at its commas.
    fn set_line(&mut self, line: &str) {
        self.text.clear();
        self.text.push_str(line);
        self.ends.clear();
        self.sep = 1;
        // (A plain loop: the fields are short, a search per comma costs more.)
        for (i, &b) in line.as_bytes().iter().enumerate() {
            if b == b',' {
                self.ends.push(i);
            }
        }
        self.ends.push(line.len());
    }
}

/// What went wrong reading a record.
#[derive(Debug)]
pub(crate) enum RowError {
    /// The stream failed (a line past the length cap among others).
    Io(std::io::Error),
    /// Field `field` (0-based) of the record whose read started on line `line` is not UTF-8
    /// from its byte `valid_up_to` (0-based) on.
    Utf8 {
        line: u64,
        field: usize,
        valid_up_to: usize,
    },
}

/// A reader of records; see the [module documentation](self).
pub(crate) struct Rows {
    input: Box<dyn BufRead + Send>,
    core: csv_core::Reader,
    /// The 1-based line the next read starts on.
    line: u64,
    /// The current line (with its LF) and how much of it was consumed.
    buf: Vec<u8>,
    at: usize,
    /// The first record is read (it went through `csv_core`, which strips a BOM).
    started: bool,
    /// Field bytes and field ends of a record read by `csv_core`.
    out: Vec<u8>,
    ends: Vec<usize>,
}

impl Rows {
    pub(crate) fn new(input: Box<dyn BufRead + Send>) -> Self {
        Self {
            input,
            core: csv_core::Reader::new(),
            line: 1,
            buf: Vec::with_capacity(256),
            at: 0,
            started: false,
            out: vec![0; 256],
            ends: vec![0; 32],
        }
    }

    /// The 1-based line after the last record read (the line the next read starts on).
    pub(crate) fn line(&self) -> u64 {
        self.line
    }

    /// The next line into `buf` (`false` at the end of the stream).
    fn next_line(&mut self) -> Result<bool, RowError> {
        self.buf.clear();
        self.at = 0;
        let n = self
            .input
            .read_until(b'\n', &mut self.buf)
            .map_err(RowError::Io)?;
        Ok(n > 0)
    }

    /// Reads the next record into `rec` (`false` at the end of the stream).
    pub(crate) fn read(&mut self, rec: &mut Fields) -> Result<bool, RowError> {
        let start = self.line;
        loop {
            if self.at >= self.buf.len() && !self.next_line()? {
                return Ok(false);
            }
            let line = &self.buf[self.at..];
            if !self.started || self.at > 0 || memchr::memchr(b'"', line).is_some() {
                return self.read_quoted(rec, start);
            }
            // A whole line without quotes: its fields are what lies between its commas.
            let text = line.strip_suffix(b"\n").unwrap_or(line);
            self.line += u64::from(line.ends_with(b"\n"));
            self.at = self.buf.len();
            if text.is_empty() {
                continue; // a blank line
            }
            let Ok(text) = std::str::from_utf8(text) else {
                let fields = text.split(|&b| b == b',');
                return Err(utf8_error(fields, start));
            };
            rec.set_line(text);
            return Ok(true);
        }
    }

    /// Reads a record through `csv_core`, from the unconsumed part of `buf` on.
    fn read_quoted(&mut self, rec: &mut Fields, start: u64) -> Result<bool, RowError> {
        self.started = true;
        let (mut outlen, mut endlen) = (0, 0);
        let mut eof = false;
        loop {
            let input = if eof { &[][..] } else { &self.buf[self.at..] };
            let (res, nin, nout, nend) =
                self.core
                    .read_record(input, &mut self.out[outlen..], &mut self.ends[endlen..]);
            let consumed = &self.buf[self.at..self.at + nin];
            self.line += memchr::memchr_iter(b'\n', consumed).count() as u64;
            self.at += nin;
            outlen += nout;
            endlen += nend;
            match res {
                ReadRecordResult::InputEmpty => {
                    if self.at >= self.buf.len() && !self.next_line()? {
                        eof = true;
                    }
                }
                ReadRecordResult::OutputFull => {
                    let n = self.out.len() * 2;
                    self.out.resize(n, 0);
                }
                ReadRecordResult::OutputEndsFull => {
                    let n = self.ends.len() * 2;
                    self.ends.resize(n, 0);
                }
                ReadRecordResult::Record => {
                    let bytes = &self.out[..outlen];
                    let ends = &self.ends[..endlen];
                    // Each field must be UTF-8 on its own (two invalid halves may make a
                    // valid whole).
                    let starts = std::iter::once(0).chain(ends.iter().copied());
                    let fields = starts.zip(ends).map(|(a, &b)| &bytes[a..b]);
                    if fields.clone().any(|f| std::str::from_utf8(f).is_err()) {
                        return Err(utf8_error(fields, start));
                    }
                    rec.text.clear();
                    rec.text
                        .push_str(std::str::from_utf8(bytes).unwrap_or_default());
                    rec.ends.clear();
                    rec.ends.extend_from_slice(ends);
                    rec.sep = 0;
                    return Ok(true);
                }
                ReadRecordResult::End => return Ok(false),
            }
        }
    }
}

/// The error of the first field of `fields` that is not UTF-8, as the `csv` crate reports it.
fn utf8_error<'a>(fields: impl Iterator<Item = &'a [u8]>, line: u64) -> RowError {
    for (field, f) in fields.enumerate() {
        if let Err(e) = std::str::from_utf8(f) {
            return RowError::Utf8 {
                line,
                field,
                valid_up_to: e.valid_up_to(),
            };
        }
    }
    // (Unreachable: the caller found an invalid field.)
    RowError::Utf8 {
        line,
        field: 0,
        valid_up_to: 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What a reader gives for `data`: each record's fields and the line after it, up to the
    /// end or the first error (the line it names, the field, the valid bytes).
    type Read = Vec<Result<(Vec<String>, u64), (u64, usize, usize)>>;

    fn by_csv(data: &[u8]) -> Read {
        let mut r = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .from_reader(data);
        let mut rec = csv::StringRecord::new();
        let mut got = Vec::new();
        loop {
            match r.read_record(&mut rec) {
                Ok(true) => got.push(Ok((
                    rec.iter().map(String::from).collect(),
                    r.position().line(),
                ))),
                Ok(false) => return got,
                Err(e) => match e.into_kind() {
                    csv::ErrorKind::Utf8 { pos, err } => {
                        got.push(Err((pos.unwrap().line(), err.field(), err.valid_up_to())));
                        return got;
                    }
                    k => panic!("{k:?}"),
                },
            }
        }
    }

    fn by_rows(data: &[u8]) -> Read {
        let mut r = Rows::new(Box::new(std::io::Cursor::new(data.to_vec())));
        let mut rec = Fields::default();
        let mut got = Vec::new();
        loop {
            match r.read(&mut rec) {
                Ok(true) => got.push(Ok((rec.iter().map(String::from).collect(), r.line()))),
                Ok(false) => return got,
                Err(RowError::Utf8 {
                    line,
                    field,
                    valid_up_to,
                }) => {
                    got.push(Err((line, field, valid_up_to)));
                    return got;
                }
                Err(RowError::Io(e)) => panic!("{e}"),
            }
        }
    }

    #[test]
    fn rows_are_the_records_of_the_csv_crate() {
        let fixed: [&[u8]; 13] = [
            b"",
            b"\n\n",
            b"a,b\n1,2\n",
            b"\xef\xbb\xbf\"t\",x\n1,2\n",
            b"\xef\xbb\xbfa,b\n",
            b"a,\"b\nc\",d\n\n1,\"\"\"q\"\"\",3\n",
            b"a,b\n1,\"unterminated\n2,3\n",
            b"a\n,\n,,\n \n",
            b"a,b\nx\"y,z\n\"a\"b,c\n",
            b"a,b\n1,\xff\n",
            b"a,b\n\n\n1,caf\xc3\xa9,\xc3\n",
            b"h\n\"q\xff\",x\n",
            b"h\n\"\xc3\",\xa9\n",
        ];
        for data in fixed {
            assert_eq!(
                by_rows(data),
                by_csv(data),
                "{:?}",
                String::from_utf8_lossy(data)
            );
        }
        // Random texts of the bytes that matter: commas, quotes, line ends, blanks, letters,
        // a two-byte UTF-8 letter and bytes that are not UTF-8; some with a byte order mark.
        let alphabet: [&[u8]; 10] = [
            b"a",
            b"1",
            b",",
            b",",
            b"\"",
            b"\n",
            b" ",
            b"\xc3\xa9",
            b"\xff",
            b"\xc3",
        ];
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for case in 0..20_000 {
            let mut data = Vec::new();
            if case % 7 == 0 {
                data.extend_from_slice(b"\xef\xbb\xbf");
            }
            let len = next() % 40;
            for _ in 0..len {
                let r = next();
                // Mostly valid text: the invalid bytes are rare.
                let k = if r % 16 == 0 {
                    8 + (r / 16) % 2
                } else {
                    (r / 16) % 8
                };
                data.extend_from_slice(alphabet[k as usize]);
            }
            data.push(b'\n');
            assert_eq!(
                by_rows(&data),
                by_csv(&data),
                "{:?}",
                String::from_utf8_lossy(&data)
            );
        }
    }
}
