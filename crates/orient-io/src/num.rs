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

/// Appends `v` to `out` exactly as `format!("{v:?}")` writes it, without allocating: the
/// shortest decimal that parses back to the same `f64`, with at least one fractional digit
/// (`1.0`, `0.001`, `123.25`) for magnitudes in [1e-4, 1e16) and zero, in scientific notation
/// otherwise (`1e-7`, `1.5e16`, `-2.5e-300`); `-0.0` keeps its sign; `NaN`, `inf`, `-inf`.
///
/// The digits come from Żmij (V. Zverovich, 2025; the `zmij` crate, which serde_json uses), a
/// shortest round-trip conversion in the line of Ryū (Adams, PLDI 2018) and Schubfach
/// (Giulietti, 2020): it finds the shortest digit string in the rounding interval
/// of `v` that is closest to it, as the standard library's formatter (Grisu with the Dragon4
/// fallback) does; only the layout around the digits follows `{:?}` here. The tests compare
/// both over the edge cases and millions of values.
///
/// ```
/// let mut b = Vec::new();
/// for v in [1.0, 0.1, 1e-7, 1e16, -0.0, f64::NAN, 123.456] {
///     b.clear();
///     orient_io::num::push_f64(&mut b, v);
///     assert_eq!(b, format!("{v:?}").as_bytes());
/// }
/// ```
pub fn push_f64(out: &mut Vec<u8>, v: f64) {
    if !v.is_finite() {
        out.extend_from_slice(if v.is_nan() {
            b"NaN"
        } else if v > 0.0 {
            b"inf"
        } else {
            b"-inf"
        });
        return;
    }
    if v == 0.0 {
        out.extend_from_slice(if v.is_sign_negative() {
            b"-0.0"
        } else {
            b"0.0"
        });
        return;
    }
    let mut zmij = zmij::Buffer::new();
    let text = zmij.format_finite(v).as_bytes();
    // In [1e-4, 1e16) Żmij lays its digits out as `{:?}` does (`123.45`, `1000.0`, `0.0012`);
    // outside it writes `0.0000123` or `1.5e-7`, `1e+16` where `{:?}` writes `1.23e-5`,
    // `1.5e-7`, `1e16`; and its digits differ on a tie, which only a value with a short exact
    // expansion can be.
    if (1e-4..1e16).contains(&v.abs()) && !may_tie(v) {
        out.extend_from_slice(text);
        return;
    }
    relayout(out, text, v);
}

/// Writes Żmij's text of `v` (`text`, sign included) as `{:?}` lays it out, the digits of a
/// tie rounded up as the standard library rounds them.
fn relayout(out: &mut Vec<u8>, text: &[u8], v: f64) {
    let text = match text.split_first() {
        Some((b'-', rest)) => {
            out.push(b'-');
            rest
        }
        _ => text,
    };
    // Read the text back as the digits d₁…dₙ (no leading or trailing zero) and the exponent
    // k of the value 0.d₁…dₙ × 10^k, whatever the layout (`0.0000123`, `1.5e-7`, `1e+16`).
    let (mantissa, exp) = match text.iter().position(|&c| c == b'e') {
        Some(i) => (&text[..i], parse_exponent(&text[i + 1..])),
        None => (text, 0),
    };
    let mut all = [0u8; 32];
    let mut m = 0usize;
    let mut point = None;
    for &c in mantissa.iter().take(all.len()) {
        if c == b'.' {
            point = Some(m);
        } else {
            all[m] = c;
            m += 1;
        }
    }
    let lead = all[..m].iter().take_while(|&&c| c == b'0').count();
    let mut end = m;
    while end > lead + 1 && all[end - 1] == b'0' {
        end -= 1;
    }
    let mut k = point.unwrap_or(m) as i32 + exp - lead as i32;
    let digits = &mut all[lead..end];
    if is_tie(v, digits, k) {
        // The standard library rounds a tie up, Żmij to the even digit.
        k += round_up(digits);
    }
    let mut n = digits.len();
    while n > 1 && digits[n - 1] == b'0' {
        n -= 1;
    }
    let digits = &digits[..n];
    if (-3..=16).contains(&k) {
        // Decimal: 1e-4 <= |v| < 1e16.
        if k <= 0 {
            out.extend_from_slice(b"0.");
            out.extend(std::iter::repeat_n(b'0', (-k) as usize));
            out.extend_from_slice(digits);
        } else if (k as usize) < n {
            out.extend_from_slice(&digits[..k as usize]);
            out.push(b'.');
            out.extend_from_slice(&digits[k as usize..]);
        } else {
            out.extend_from_slice(digits);
            out.extend(std::iter::repeat_n(b'0', k as usize - n));
            out.extend_from_slice(b".0");
        }
    } else {
        out.push(digits[0]);
        if n > 1 {
            out.push(b'.');
            out.extend_from_slice(&digits[1..]);
        }
        out.push(b'e');
        push_i32(out, k - 1);
    }
}

/// Parses `s` exactly as `s.parse::<f64>()` does (the same value, bit for bit, and an error
/// for the same texts), faster for the plain decimals logs hold (`-0.001064651`, `9.919315`).
///
/// A text of at most 19 digits with an optional `-` and decimal point whose digits form an
/// integer `w ≤ 2⁵³` with at most 22 of them after the point is `±w / 10^f`: both operands are
/// exact in an `f64`, and IEEE 754 division rounds their quotient correctly, which is the
/// correctly rounded value the standard parser returns (Clinger, "How to read floating point
/// numbers accurately", PLDI 1990, the fast path). Anything else (exponents, more digits,
/// `+`, `nan`, `inf`, an error) goes to the standard parser.
///
/// ```
/// for s in ["-0.001064651", "9.919315", "0", "-0", "1e3", "nan", ".5", "5.", "x", ""] {
///     let (a, b) = (orient_io::num::parse_f64(s), s.parse::<f64>());
///     assert_eq!(a.map(f64::to_bits).ok(), b.map(f64::to_bits).ok(), "{s}");
/// }
/// ```
#[inline]
pub fn parse_f64(s: &str) -> Result<f64, std::num::ParseFloatError> {
    match parse_decimal(s) {
        Some(v) => Ok(v),
        None => s.parse(),
    }
}

/// The fast path of [`parse_f64`] alone: the value of a plain decimal (always finite), `None`
/// for any other text, which `str::parse` may still read (`1e-3`, `nan`, `+1`).
#[inline]
pub fn parse_decimal(s: &str) -> Option<f64> {
    parse_plain(s.as_bytes())
}

#[inline]
fn parse_plain(b: &[u8]) -> Option<f64> {
    /// The powers of ten exact in an `f64`.
    const POW10: [f64; 23] = [
        1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
        1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
    ];
    let (neg, b) = match b.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, b),
    };
    // (The digits may wrap a u64 past 19 of them; such a text is refused below.)
    let mut w = 0u64;
    let int = take_digits(b, 0, &mut w);
    let (after, end) = match b.get(int) {
        Some(b'.') => {
            let n = take_digits(b, int + 1, &mut w);
            (n, int + 1 + n)
        }
        _ => (0, int),
    };
    let digits = int + after;
    if end != b.len() || digits == 0 || digits > 19 || w > 1 << 53 || after >= POW10.len() {
        return None;
    }
    let v = w as f64 / POW10[after];
    Some(if neg { -v } else { v })
}

/// Appends the decimal digits of `b` from `from` on to `w` (wrapping); returns their count.
fn take_digits(b: &[u8], from: usize, w: &mut u64) -> usize {
    let mut n = 0;
    for &c in b.get(from..).unwrap_or_default() {
        let d = c.wrapping_sub(b'0');
        if d >= 10 {
            break;
        }
        *w = w.wrapping_mul(10).wrapping_add(u64::from(d));
        n += 1;
    }
    n
}

/// False where [`is_tie`] is false whatever the digits: `|v| = m × 2^e` (`m` odd) is a tie of
/// n ≤ 17 digits only for `e = E`, where `m × 5^−e = 10·D + 5 < 10¹⁸` (so `e ≥ −25`) or
/// `m = (10·D + 5) × 5^e < 2⁵³` with `D ≥ 1` (so `e ≤ 21`).
fn may_tie(v: f64) -> bool {
    (-25..=21).contains(&odd_mantissa(v).1)
}

/// `|v| = m × 2^e` with `m` odd, for a finite, non-zero `v`.
fn odd_mantissa(v: f64) -> (u64, i32) {
    let bits = v.to_bits();
    let frac = bits & ((1 << 52) - 1);
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let (m, e) = if biased == 0 {
        (frac, -1074)
    } else {
        (frac | (1 << 52), biased - 1075)
    };
    let tz = m.trailing_zeros();
    (m >> tz, e + tz as i32)
}

/// Whether the exact value of the finite, non-zero `v` lies halfway between the decimal
/// `0.d₁…dₙ × 10^k` (`digits`, the shortest in its rounding interval) and its neighbour one
/// unit of the last digit further from zero: `|v| = (10·D + 5) × 10^E` with `D` the integer
/// d₁…dₙ and `E = k − n − 1`. Writing `|v| = m × 2^e` with `m` odd, both sides have the same
/// power of two only for `E = e`; then `m × 2^e = (10·D + 5) × 10^e` for `e ≥ 0`, and
/// `m × 5^−e = 10·D + 5` for `e < 0`, checked exactly in 128 bits (a product that overflows
/// cannot equal the other side, which is below 2¹²⁸ whenever a tie is possible).
fn is_tie(v: f64, digits: &[u8], k: i32) -> bool {
    let (m, e) = odd_mantissa(v);
    let n = digits.len() as i32;
    if k - n - 1 != e || n > 18 {
        return false;
    }
    let d = digits
        .iter()
        .fold(0u128, |d, &c| d * 10 + u128::from(c - b'0'));
    let half = 10 * d + 5;
    let m = u128::from(m);
    let p = e.unsigned_abs();
    if e >= 0 {
        let lhs = (p < 64).then(|| m << p);
        let rhs = 10u128.checked_pow(p).and_then(|t| half.checked_mul(t));
        lhs.is_some() && lhs == rhs
    } else {
        5u128.checked_pow(p).and_then(|f| m.checked_mul(f)) == Some(half)
    }
}

/// Adds one unit of the last digit to the ASCII digits; on a carry out of the first digit
/// (9.99 → 10.0) they become `1` and zeros, and the exponent grows by one (returned).
fn round_up(digits: &mut [u8]) -> i32 {
    for c in digits.iter_mut().rev() {
        if *c == b'9' {
            *c = b'0';
        } else {
            *c += 1;
            return 0;
        }
    }
    digits[0] = b'1';
    1
}

/// The exponent after the `e` of Żmij's output (`-7`, `+16`).
fn parse_exponent(s: &[u8]) -> i32 {
    let (neg, digits) = match s.split_first() {
        Some((b'-', rest)) => (true, rest),
        Some((b'+', rest)) => (false, rest),
        _ => (false, s),
    };
    let e = digits
        .iter()
        .fold(0i32, |e, &c| e * 10 + i32::from(c.wrapping_sub(b'0')));
    if neg { -e } else { e }
}

/// Appends a decimal exponent (|e| < 400), with a `-` when negative.
fn push_i32(out: &mut Vec<u8>, e: i32) {
    if e < 0 {
        out.push(b'-');
    }
    let e = e.unsigned_abs();
    if e >= 100 {
        out.push(b'0' + (e / 100) as u8);
    }
    if e >= 10 {
        out.push(b'0' + (e / 10 % 10) as u8);
    }
    out.push(b'0' + (e % 10) as u8);
}

#[cfg(test)]
mod tests {
    use super::{Compact, parse_f64, push_f64};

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

    /// `parse_f64` against `str::parse`: the same bits, or an error for both.
    fn check_parse(s: &str) {
        let got = parse_f64(s).map(f64::to_bits).map_err(|e| e.to_string());
        let want = s
            .parse::<f64>()
            .map(f64::to_bits)
            .map_err(|e| e.to_string());
        assert_eq!(got, want, "`{s}`");
    }

    #[test]
    fn parse_f64_equals_std() {
        for s in [
            "",
            "-",
            ".",
            "-.",
            "0",
            "-0",
            "0.0",
            "-0.0",
            "00",
            "007.50",
            "1",
            "-1",
            "1.",
            ".5",
            "-.5",
            "5.",
            "1..2",
            "1.2.3",
            "+1",
            "+",
            "1e5",
            "1E-7",
            "-1e-7",
            "nan",
            "NaN",
            "-nan",
            "inf",
            "-inf",
            "infinity",
            " 1",
            "1 ",
            "1,5",
            "0x10",
            "1_000",
            "9.919315",
            "-0.001064651",
            "0.8992594",
            "25.0005",
            "9007199254740992",
            "9007199254740993",
            "9007199254740994",
            "18446744073709551615",
            "18446744073709551616",
            "1234567890123456789",
            "12345678901234567890",
            "0.1234567890123456789",
            "0.0000000000000000000001",
            "0.00000000000000000000001",
            "123456.78901234567",
            "4.9e-324",
            "1.7976931348623157e308",
            "١",
        ] {
            check_parse(s);
        }
        // The text of values as the logs hold them, and their shortest forms.
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut buf = Vec::new();
        for i in 0..300_000u64 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let u = (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
            let places = (i % 12) as usize;
            check_parse(&format!(
                "{:.*}",
                places,
                u * 10f64.powi((i % 7) as i32 - 3)
            ));
            buf.clear();
            push_f64(&mut buf, u * 100.0);
            check_parse(std::str::from_utf8(&buf).unwrap());
            // 1 to 20 digits with the point anywhere: the limits of the fast path.
            let digits = format!("{}", state % 10u64.pow((i % 19) as u32 + 1));
            let p = (state >> 40) as usize % (digits.len() + 1);
            check_parse(&format!("{}.{}", &digits[..p], &digits[p..]));
            check_parse(&format!("-{digits}{}", state % 10));
        }
    }

    /// `push_f64` against `format!("{v:?}")`, which it must equal byte for byte.
    fn check(v: f64, buf: &mut Vec<u8>) {
        buf.clear();
        push_f64(buf, v);
        let want = format!("{v:?}");
        assert_eq!(
            std::str::from_utf8(buf).unwrap(),
            want,
            "bits {:#018x}",
            v.to_bits()
        );
    }

    /// The next representable value above (`up`) or below a finite non-zero `v`'s magnitude.
    fn step(v: f64, up: bool) -> f64 {
        let b = v.to_bits();
        f64::from_bits(if up { b + 1 } else { b - 1 })
    }

    #[test]
    fn push_f64_equals_debug_on_edge_cases() {
        let mut buf = Vec::new();
        let edge = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            2.0,
            10.0,
            100.0,
            0.1,
            0.2,
            0.3,
            1.0 / 3.0,
            2.0 / 3.0,
            1e-7,
            -1e-7,
            1.5e-7,
            1e-5,
            1.2345e-5,
            1e-4,
            0.00012,
            0.001,
            1e15,
            1e16,
            1.5e16,
            9007199254740992.0,
            9007199254740993.0,
            123456789012345680.0,
            1e21,
            1e22,
            1e23,
            1e100,
            1e-100,
            1e300,
            1e308,
            f64::MAX,
            f64::MIN,
            f64::MIN_POSITIVE,
            f64::MIN_POSITIVE / 4.0,
            5e-324,
            -5e-324,
            f64::EPSILON,
            std::f64::consts::PI,
            std::f64::consts::E,
            9.80665,
            57.29577951308232,
            f64::NAN,
            -f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for v in edge {
            check(v, &mut buf);
        }
        // Every power of ten, its neighbours and small multiples: the switches between the
        // decimal and the scientific layout (1e-4, 1e16) and every digit count.
        for e in -324..=308 {
            let p: f64 = format!("1e{e}").parse().unwrap();
            if p == 0.0 || !p.is_finite() {
                continue;
            }
            for v in [
                p,
                step(p, true),
                step(p, false),
                2.5 * p,
                9.999999999999999 * p,
            ] {
                if v.is_finite() && v != 0.0 {
                    check(v, &mut buf);
                    check(-v, &mut buf);
                }
            }
        }
        // Ties: the standard library rounds them up, Żmij to even.
        // 146510087534590.125 exactly.
        check(f64::from_bits(0x42e0_a801_3726_ffc4), &mut buf);
        check(0.5 + (1u64 << 52) as f64, &mut buf);
        // Integers (`1.0`, `12345.0`) and halves up to and past 2⁵³.
        for i in (0..2000).chain((1u64 << 53) - 1000..(1u64 << 53) + 1000) {
            check(i as f64, &mut buf);
            check(i as f64 + 0.5, &mut buf);
        }
    }

    #[test]
    fn push_f64_equals_debug_on_random_values() {
        // SplitMix64 (Steele, Lea, Flood, "Fast splittable pseudorandom number generators",
        // OOPSLA 2014): a fixed seed, so a failure repeats.
        let mut state = 0x0123_4567_89ab_cdefu64;
        let mut next = || {
            state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        };
        let mut buf = Vec::new();
        for _ in 0..1_000_000 {
            // Any bit pattern: every exponent, subnormals, NaNs with payloads.
            check(f64::from_bits(next()), &mut buf);
            // Values as the estimates hold them: uniform in ±1000 and in ±1e-3 (angles,
            // biases, accelerations, small rates), the degrees of a conversion.
            let u = (next() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
            check(u * 1000.0, &mut buf);
            check(u * 1e-3, &mut buf);
            check(u.to_degrees(), &mut buf);
            // Values with short exact decimal expansions, m × 2^e with m of 1 to 53 bits and
            // |e| ≤ 70: where the exact value can lie halfway between two shortest
            // candidates (146510087534590.125: `…590.13`, not Żmij's even `…590.12`).
            let r = next();
            let m = (next() >> (11 + r % 53)) as f64;
            let e = (r >> 8) % 141;
            check(m * 2f64.powi(e as i32 - 70), &mut buf);
        }
    }
}
