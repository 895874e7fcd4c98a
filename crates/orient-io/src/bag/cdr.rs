//! A minimal OMG CDR (XCDR1, "plain CDR") reader and writer for the ROS 2 message types orient
//! reads and writes.
//!
//! From the OMG *DDS-XTypes* 1.3 specification, §7.4.3 (CDR stream) and §10.2 (encapsulation),
//! as ROS 2 (rmw / Fast CDR) uses it:
//! * a 4-byte encapsulation header: `0x00 0x00` = CDR big endian, `0x00 0x01` = CDR little
//!   endian, then two option bytes (ignored on read, zero on write);
//! * primitives aligned to their own size (1, 2, 4, 8), the alignment counted from the first
//!   byte *after* the header;
//! * a string is a `uint32` length including the terminating NUL, the bytes, and the NUL;
//! * a sequence is a `uint32` element count followed by the elements; a fixed array has no
//!   count.

/// Why a CDR payload could not be decoded: what was being read and at which byte.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CdrError {
    /// Byte offset in the payload (header included).
    pub offset: usize,
    /// What went wrong.
    pub message: String,
}

impl std::fmt::Display for CdrError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "byte {}: {}", self.offset, self.message)
    }
}

/// Reads primitives from a CDR payload.
pub struct CdrReader<'a> {
    buf: &'a [u8],
    /// Position in `buf`.
    pos: usize,
    little: bool,
}

/// Offset of the first byte after the encapsulation header.
const ORIGIN: usize = 4;

impl<'a> CdrReader<'a> {
    /// Reads the encapsulation header of `buf`.
    pub fn new(buf: &'a [u8]) -> Result<Self, CdrError> {
        if buf.len() < ORIGIN {
            return Err(CdrError {
                offset: 0,
                message: format!(
                    "{} bytes: shorter than the 4-byte CDR encapsulation header",
                    buf.len()
                ),
            });
        }
        let little = match (buf[0], buf[1]) {
            (0, 0) => false,
            (0, 1) => true,
            (a, b) => {
                return Err(CdrError {
                    offset: 0,
                    message: format!(
                        "encapsulation {a:#04x} {b:#04x} is not plain CDR (00 00 big endian or 00 01 little endian)"
                    ),
                });
            }
        };
        Ok(Self {
            buf,
            pos: ORIGIN,
            little,
        })
    }

    /// `n` bytes aligned to `align` (a primitive's own size; 1 for the bytes of a string).
    fn take(&mut self, n: usize, align: usize, what: &str) -> Result<&'a [u8], CdrError> {
        // Alignment is relative to the end of the header.
        if align > 1 {
            let rel = self.pos - ORIGIN;
            self.pos += (align - rel % align) % align;
        }
        let end = self.pos.checked_add(n).filter(|&e| e <= self.buf.len());
        match end {
            Some(end) => {
                let s = &self.buf[self.pos..end];
                self.pos = end;
                Ok(s)
            }
            None => Err(CdrError {
                offset: self.pos.min(self.buf.len()),
                message: format!("the message ends ({} bytes) before {what}", self.buf.len()),
            }),
        }
    }

    fn array<const N: usize>(&mut self, what: &str) -> Result<[u8; N], CdrError> {
        let s = self.take(N, N, what)?;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        if self.little != cfg!(target_endian = "little") {
            a.reverse();
        }
        Ok(a)
    }

    /// A `uint32`.
    pub fn u32(&mut self, what: &str) -> Result<u32, CdrError> {
        self.array::<4>(what).map(u32::from_ne_bytes)
    }

    /// An `int32`.
    pub fn i32(&mut self, what: &str) -> Result<i32, CdrError> {
        self.array::<4>(what).map(i32::from_ne_bytes)
    }

    /// A `float64`.
    pub fn f64(&mut self, what: &str) -> Result<f64, CdrError> {
        self.array::<8>(what).map(f64::from_ne_bytes)
    }

    /// `N` consecutive `float64` (a fixed array).
    pub fn f64s<const N: usize>(&mut self, what: &str) -> Result<[f64; N], CdrError> {
        let mut out = [0.0; N];
        for v in &mut out {
            *v = self.f64(what)?;
        }
        Ok(out)
    }

    /// A string (length with NUL, bytes, NUL); invalid UTF-8 is replaced.
    pub fn string(&mut self, what: &str) -> Result<String, CdrError> {
        let at = self.pos;
        let n = self.u32(what)? as usize;
        if n > self.buf.len() {
            return Err(CdrError {
                offset: at,
                message: format!(
                    "{what}: string length {n} exceeds the message ({} bytes)",
                    self.buf.len()
                ),
            });
        }
        let s = self.take(n, 1, what)?;
        let s = s.strip_suffix(&[0]).unwrap_or(s);
        Ok(String::from_utf8_lossy(s).into_owned())
    }

    /// Bytes left after the position.
    pub fn remaining(&self) -> usize {
        self.buf.len().saturating_sub(self.pos)
    }
}

/// Writes a little-endian CDR payload.
pub struct CdrWriter {
    buf: Vec<u8>,
}

impl Default for CdrWriter {
    fn default() -> Self {
        Self::new()
    }
}

impl CdrWriter {
    /// A payload with the little-endian encapsulation header.
    pub fn new() -> Self {
        let mut buf = Vec::with_capacity(512);
        buf.extend_from_slice(&[0, 1, 0, 0]);
        Self { buf }
    }

    fn align(&mut self, n: usize) {
        let rel = self.buf.len() - ORIGIN;
        let pad = (n - rel % n) % n;
        self.buf.resize(self.buf.len() + pad, 0);
    }

    /// A `uint8` (an `octet`, a ROS `byte`).
    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }

    /// A `uint32`.
    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// An `int32`.
    pub fn i32(&mut self, v: i32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// A `float64`.
    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// A string.
    pub fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }

    /// The payload.
    pub fn into_bytes(self) -> Vec<u8> {
        self.buf
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alignment_counts_from_after_the_header() {
        let mut w = CdrWriter::new();
        w.u8(7);
        w.f64(1.5);
        w.string("ab");
        w.u32(9);
        let b = w.into_bytes();
        // header 4, u8 at 4, pad to 12 (8-aligned relative to 4), f64 12..20, len 20..24,
        // "ab\0" 24..27, pad to 28, u32 28..32.
        assert_eq!(b.len(), 32);
        assert_eq!(&b[12..20], &1.5f64.to_le_bytes());
        let mut r = CdrReader::new(&b).unwrap();
        assert_eq!(r.take(1, 1, "u8").unwrap(), &[7]);
        assert_eq!(r.f64("x").unwrap(), 1.5);
        assert_eq!(r.string("s").unwrap(), "ab");
        assert_eq!(r.u32("n").unwrap(), 9);
        assert_eq!(r.remaining(), 0);
    }

    #[test]
    fn big_endian_and_errors() {
        let mut b = vec![0, 0, 0, 0];
        b.extend_from_slice(&5u32.to_be_bytes());
        b.extend_from_slice(&[0; 4]);
        b.extend_from_slice(&2.0f64.to_be_bytes());
        let mut r = CdrReader::new(&b).unwrap();
        assert_eq!(r.u32("a").unwrap(), 5);
        assert_eq!(r.f64("b").unwrap(), 2.0);
        let e = r.f64("c").unwrap_err();
        assert!(e.message.contains("before c"), "{e}");
        assert!(CdrReader::new(&[0, 1]).is_err());
        assert!(CdrReader::new(&[3, 1, 0, 0]).is_err());
    }
}
