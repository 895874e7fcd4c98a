//! Progress bars on anything that can take more than a second, hidden when stderr is not a
//! terminal (indicatif's stderr target draws nothing then, so logs and pipes stay clean).

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::Path;

/// A bar over the bytes of an input file (a CSV reader reads rows of roughly equal size, so the
/// row count times the mean row size tracks the file position well enough).
pub fn for_file(path: &Path, what: &str) -> ProgressBar {
    let len = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {percent:>3}% {elapsed_precise} eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_message(what.to_string());
    bar
}

/// A bar over a known number of steps.
pub fn for_count(n: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(n), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_message(what.to_string());
    bar
}

/// Tracks the approximate byte position of a row-by-row reader for [`for_file`].
pub struct RowProgress {
    bar: ProgressBar,
    bytes_per_row: u64,
    rows: u64,
}

impl RowProgress {
    /// `header_bytes_per_row` estimates one row's size (a first row's length is a fine guess).
    pub fn new(bar: ProgressBar, bytes_per_row: u64) -> Self {
        Self {
            bar,
            bytes_per_row: bytes_per_row.max(1),
            rows: 0,
        }
    }
    /// One more row read.
    pub fn tick(&mut self) {
        self.rows += 1;
        if self.rows.is_multiple_of(4096) {
            self.bar.set_position(self.rows * self.bytes_per_row);
        }
    }
    /// A bar over the input file `path` (for a stream, whose size is unknown, a bar that
    /// counts nothing useful: it stays hidden off a terminal anyway).
    pub fn for_input(path: &Path, what: &str) -> Self {
        Self::new(for_file(path, what), estimate_row_bytes(path))
    }
    /// Done.
    pub fn finish(self) {
        self.bar.finish_and_clear();
    }
}

/// Mean size of a line in the first 64 KiB of a regular file (at least 1). Anything else (a
/// pipe, a FIFO, `/dev/stdin`) is never opened here: a second reader would take rows from the
/// command's own reader; its estimate is 1.
pub fn estimate_row_bytes(path: &Path) -> u64 {
    use std::io::Read;
    if !std::fs::metadata(path).is_ok_and(|m| m.is_file()) {
        return 1;
    }
    let mut buf = vec![0u8; 65536];
    let n = std::fs::File::open(path)
        .and_then(|mut f| f.read(&mut buf))
        .unwrap_or(0);
    let lines = buf[..n].iter().filter(|&&b| b == b'\n').count() as u64;
    (n as u64).checked_div(lines).unwrap_or(n as u64).max(1)
}
