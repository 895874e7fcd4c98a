//! Numbers in messages: compact, whatever their magnitude.

use std::fmt;

/// Displays a float compactly: the shortest exact form for ordinary magnitudes (`0.01`,
/// `123.5`), scientific notation with at most 7 significant digits for tiny or huge ones
/// (`1e308` would otherwise print as 309 digits, `5e-324` as 324).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Compact(pub f64);

impl fmt::Display for Compact {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        let a = v.abs();
        if !v.is_finite() || v == 0.0 || (1e-4..1e9).contains(&a) {
            let s = v.to_string();
            if s.len() <= 12 {
                return f.write_str(&s);
            }
            if (1e-4..1e9).contains(&a) {
                return write!(f, "{}", format!("{v:.7}").trim_end_matches('0'));
            }
        }
        let s = format!("{v:.6e}");
        // Trailing zeros of the mantissa go: 1.000000e308 -> 1e308.
        match s.split_once('e') {
            Some((m, e)) if m.contains('.') => {
                write!(f, "{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => f.write_str(&s),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Compact;

    #[test]
    fn compact_numbers() {
        let c = |v: f64| Compact(v).to_string();
        assert_eq!(c(0.0), "0");
        assert_eq!(c(0.01), "0.01");
        assert_eq!(c(123.5), "123.5");
        assert_eq!(c(-2.0), "-2");
        assert_eq!(c(1e308), "1e308");
        assert_eq!(c(f64::MIN_POSITIVE / 4.0), "5.562685e-309");
        assert_eq!(c(5e-324), "4.940656e-324");
        assert_eq!(c(1.0 / 3.0), "0.3333333");
        assert_eq!(c(f64::INFINITY), "inf");
        assert_eq!(c(f64::NAN), "NaN");
        assert!(c(1.234567891e10).len() <= 13, "{}", c(1.234567891e10));
    }
}
