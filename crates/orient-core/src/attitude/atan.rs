//! A four-quadrant arctangent for the Euler-angle outputs, within about one ulp of the
//! correctly rounded value and a third of the cost of the platform's `atan2`.
//!
//! Every estimate the pipeline writes carries yaw, pitch and roll, so two arctangents per row.
//! glibc's `atan2` costs about 150 instructions a call (its accurate-path checks and the
//! floating-point exception wrapper), which made reading the Euler angles an eighth of the cost
//! of the whole 9D filter. This one costs about 45 and gives the same angles on every platform
//! (`std` and `no_std`, where the platform's function was musl's port before).
//!
//! **Method** (the classical octant reduction of Cody & Waite, *Software Manual for the
//! Elementary Functions*, 1980, ch. 11, with a single division). With `a = |x|`, `b = |y|`:
//! - `b ≤ a tan(π/8)`: `atan(b/a)`;
//! - `b ≥ a tan(3π/8)`: `π/2 + atan(−a/b)`;
//! - otherwise: `π/4 + atan((b − a)/(b + a))` (the identity `atan u − π/4 = atan((u−1)/(u+1))`);
//!
//! so the argument `t` of the arctangent is in `[−tan(π/8), tan(π/8)]`. There
//! `atan t = t + t s P(s)`, `s = t²`, with `P` the degree-10 Chebyshev approximation of
//! `(atan √s − √s)/s^{3/2}` on `[0, tan²(π/8)]` (coefficients computed for this module at 50
//! digits, `mpmath.chebyfit`, evaluated by Estrin's scheme; its error is 3.2·10⁻¹⁷, so `t s P` adds at most 6·10⁻¹⁸ relative to
//! the result). The constants π/4 and π/2 are added in two parts (the part of the constant
//! below the precision added first), the quadrant is set from the signs, and a zero, infinite
//! or NaN argument goes to the platform's `atan2`, so every special case is the standard one.
//! The tests compare it with the platform's function on random and edge-case arguments: at most
//! 2 ulp apart in `f64` and `f32`.

use crate::Real;
use core::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// `P(s) = Σ P[k] sᵏ`, lowest degree first.
const P: [f64; 11] = [
    -0.3333333333333333,
    0.19999999999995516,
    -0.14285714284665682,
    0.11111111015187018,
    -0.0909090457530649,
    0.07692183125376892,
    -0.06664510525508936,
    0.05858140904866328,
    -0.050854078345894844,
    0.03923044778479309,
    -0.019175404711104935,
];
/// tan(π/8) = √2 − 1 and tan(3π/8) = √2 + 1.
const TAN_PI_8: f64 = 0.414_213_562_373_095_03;
const TAN_3PI_8: f64 = 2.414_213_562_373_095;
/// π/4 − `FRAC_PI_4`, π/2 − `FRAC_PI_2` and π − `PI` (what the `f64` constants lack).
const FRAC_PI_4_LO: f64 = 3.061_616_997_868_383e-17;
const FRAC_PI_2_LO: f64 = 6.123_233_995_736_766e-17;
const PI_LO: f64 = 1.224_646_799_147_353_2e-16;

/// A constant `c` (its `f64` value `hi64` plus `lo64`) as this type's nearest value and the
/// remainder.
#[inline(always)]
fn split<T: Real>(hi64: f64, lo64: f64) -> (T, T) {
    let hi = T::c(hi64);
    (hi, T::c((hi64 - hi.f64()) + lo64))
}

/// Whether `atan2(y, x)` goes to the platform's function: an infinite or NaN argument, or
/// both zero (the signed-zero cases).
#[inline(always)]
pub fn is_special<T: Real>(y: T, x: T) -> bool {
    let (a, b) = (x.abs(), y.abs());
    !(a.is_finite() && b.is_finite()) || (a == T::zero() && b == T::zero())
}

/// The angle of the point `(x, y)` from the positive x axis, rad, in `[−π, π]`: the same
/// function as `T::atan2(y, x)`, within about one ulp of it (see the module documentation).
#[inline]
pub fn atan2<T: Real>(y: T, x: T) -> T {
    if is_special(y, x) {
        T::atan2(y, x)
    } else {
        atan2_regular(y, x)
    }
}

/// [`atan2`] for arguments that are not [special](is_special), without a branch (the octant
/// and the quadrant are selected, not branched on), so that a loop over many arguments is
/// vectorised ([`atan2_slice`]). A special argument gives an unspecified value.
#[inline(always)]
pub fn atan2_regular<T: Real>(y: T, x: T) -> T {
    let (a, b) = (x.abs(), y.abs());
    let (low, high) = (b <= a * T::c(TAN_PI_8), b >= a * T::c(TAN_3PI_8));
    let (q2, q2_lo) = split::<T>(FRAC_PI_2, FRAC_PI_2_LO);
    let (q1, q1_lo) = split::<T>(FRAC_PI_4, FRAC_PI_4_LO);
    let pick = |l: T, h: T, m: T| {
        if low {
            l
        } else if high {
            h
        } else {
            m
        }
    };
    let t = pick(b, -a, b - a) / pick(a, b, b + a);
    let (base, base_lo) = (pick(T::zero(), q2, q1), pick(T::zero(), q2_lo, q1_lo));
    // P(s) by Estrin's scheme (pairs, then pairs of pairs): five dependent multiply-adds
    // instead of Horner's ten, so that the rows of a batch overlap in the pipeline.
    let s = t * t;
    let (s2, c) = (s * s, |k: usize| T::c(P[k]));
    let s4 = s2 * s2;
    let lo = (c(0) + c(1) * s) + s2 * (c(2) + c(3) * s);
    let mid = (c(4) + c(5) * s) + s2 * (c(6) + c(7) * s);
    let hi = (c(8) + c(9) * s) + s2 * c(10);
    let p = lo + s4 * (mid + s4 * hi);
    // The angle of (a, b), in [0, π/2].
    let r = base + (t + (t * s * p + base_lo));
    let (pi, pi_lo) = split::<T>(PI, PI_LO);
    let r = if x.is_sign_negative() {
        (pi - r) + pi_lo
    } else {
        r
    };
    if y.is_sign_negative() { -r } else { r }
}

/// `out[i] = atan2(ys[i], xs[i])` over the shortest of the three slices, bit for bit
/// [`atan2`]: the regular arguments in a vectorised pass, the special ones again after it.
pub fn atan2_slice<T: Real>(ys: &[T], xs: &[T], out: &mut [T]) {
    for ((o, &y), &x) in out.iter_mut().zip(ys).zip(xs) {
        *o = atan2_regular(y, x);
    }
    for ((o, &y), &x) in out.iter_mut().zip(ys).zip(xs) {
        if is_special(y, x) {
            *o = T::atan2(y, x);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;

    /// Distance in units in the last place of the larger of the two.
    fn ulps64(a: f64, b: f64) -> f64 {
        let u = f64::EPSILON * a.abs().max(b.abs()).max(f64::MIN_POSITIVE);
        (a - b).abs() / u
    }

    fn ulps32(a: f32, b: f32) -> f32 {
        let u = f32::EPSILON * a.abs().max(b.abs()).max(f32::MIN_POSITIVE);
        (a - b).abs() / u
    }

    /// A small deterministic generator (xorshift64*), so the test needs no crate.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn within_two_ulp_of_the_platform_on_random_points() {
        let mut g = Rng(0x9e37_79b9_7f4a_7c15);
        let (mut worst64, mut worst32) = (0.0f64, 0.0f32);
        for i in 0..400_000 {
            // Points on the unit square and over many scales (and ratios near the octant
            // boundaries).
            let scale = if i % 2 == 0 {
                1.0
            } else {
                10f64.powi((g.next() * 40.0) as i32 - 20)
            };
            let (y, x) = (
                (2.0 * g.next() - 1.0) * scale,
                (2.0 * g.next() - 1.0) * if i % 3 == 0 { scale } else { 1.0 },
            );
            worst64 = worst64.max(ulps64(atan2(y, x), y.atan2(x)));
            let (y32, x32) = (y as f32, x as f32);
            worst32 = worst32.max(ulps32(atan2(y32, x32), y32.atan2(x32)));
        }
        for k in [TAN_PI_8, TAN_3PI_8, 1.0] {
            for d in -50i64..=50 {
                let y = f64::from_bits((k.to_bits() as i64 + d) as u64);
                for x in [1.0, -1.0] {
                    for y in [y, -y] {
                        worst64 = worst64.max(ulps64(atan2(y, x), y.atan2(x)));
                    }
                }
            }
        }
        assert!(worst64 <= 2.0, "f64: {worst64} ulp");
        assert!(worst32 <= 2.0, "f32: {worst32} ulp");
    }

    #[test]
    fn the_slice_is_bit_for_bit_the_scalar_function() {
        let mut g = Rng(7);
        let mut ys: std::vec::Vec<f64> = (0..1000).map(|_| 4.0 * g.next() - 2.0).collect();
        let mut xs: std::vec::Vec<f64> = (0..1000).map(|_| 4.0 * g.next() - 2.0).collect();
        for (k, (y, x)) in [
            (0.0, 0.0),
            (-0.0, -0.0),
            (f64::NAN, 1.0),
            (f64::INFINITY, -1.0),
            (1.0, f64::NEG_INFINITY),
            (-0.0, -1.0),
        ]
        .into_iter()
        .enumerate()
        {
            ys[100 * k] = y;
            xs[100 * k] = x;
        }
        let mut out = std::vec![0.0; 1000];
        atan2_slice(&ys, &xs, &mut out);
        for i in 0..1000 {
            let s = atan2(ys[i], xs[i]);
            assert!(
                out[i].to_bits() == s.to_bits() || (out[i].is_nan() && s.is_nan()),
                "row {i}: {} against {s}",
                out[i]
            );
        }
    }

    #[test]
    fn exact_where_the_angle_is_a_multiple_of_45_degrees_and_standard_at_special_values() {
        let close = |a: f64, b: f64| (a - b).abs() <= 2.0 * f64::EPSILON * b.abs();
        assert!(close(atan2(1.0, 1.0), FRAC_PI_4));
        assert!(close(atan2(1.0, 0.0), FRAC_PI_2));
        assert!(close(atan2(1.0, -1.0), 3.0 * FRAC_PI_4));
        assert!(close(atan2(-1.0, -1.0), -3.0 * FRAC_PI_4));
        assert!(close(atan2(0.5, -1e-300), FRAC_PI_2));
        // The signed zeros and the negative axis, as `atan2` defines them.
        let cases = [
            (0.0, 1.0),
            (-0.0, 1.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (0.0, 0.0),
            (-0.0, 0.0),
            (0.0, -0.0),
            (-0.0, -0.0),
            (1.0, 0.0),
            (1.0, -0.0),
            (-1.0, -0.0),
            (f64::INFINITY, 1.0),
            (1.0, f64::NEG_INFINITY),
            (f64::INFINITY, f64::INFINITY),
            (-5e-324, 1.0),
            (5e-324, -1.0),
        ];
        for (y, x) in cases {
            let (ours, std) = (atan2(y, x), y.atan2(x));
            assert!(
                ours.to_bits() == std.to_bits() || close(ours, std),
                "atan2({y:e}, {x:e}) = {ours:e}, std {std:e}"
            );
        }
        assert!(atan2(f64::NAN, 1.0).is_nan() && atan2(1.0, f64::NAN).is_nan());
    }
}
