//! The project's own filter: an error-state (multiplicative) quaternion extended Kalman filter
//! with gyro-bias states.
//!
//! ## Model
//! Nominal state: the sensor-to-earth attitude `q` and the gyro bias `b` (rad/s, sensor frame).
//! Error state (6): a small rotation `δθ` **in the earth frame** (`q_true = Exp(δθ) ⊗ q`) and
//! the bias error `δb`. The gyro `ω_m = ω + b + n_g` propagates
//! `q ← q ⊗ Exp((ω_m − b) Δt)` at each sample's own time step; the error dynamics are
//! `δθ̇ = −R(q) δb − R(q) n_g`, `δḃ = n_b` (J. Solà, "Quaternion kinematics for the error-state
//! Kalman filter", arXiv:1711.02508, Sec. 7, with the global-error variant of Sec. 7.3), so the
//! transition matrix is `Φ = [[I, −R Δt], [0, I]]`.
//!
//! ## Measurements (ideas of VQF within the EKF)
//! D. Laidig and T. Seel, "VQF: Highly accurate IMU orientation estimation with bias estimation
//! and magnetic disturbance rejection", Information Fusion 91 (2023) 187–204:
//! * **Accelerometer**: the specific force is rotated into the earth frame with the current
//!   estimate and low-pass filtered there. Because every correction of the attitude also
//!   rotates this filter state, the filtering happens in the almost-inertial frame of the gyro
//!   strapdown integration, where linear accelerations average out (they integrate to a
//!   bounded velocity) while gravity stays. The filtered direction measures the two tilt
//!   components of `δθ`, **plus the lag of the low-pass**: each stored sample was rotated
//!   into the earth frame with the attitude of its own time, so it lacks the attitude drift
//!   `−∫R dt δb` caused by the bias error since then. The filtered vector therefore measures
//!   `δθ + J δb`, where `J` is the same low-pass applied to that integral
//!   (`J ← (1−α)(J + R Δt)`, steady state `≈ τ R̄`, the role of VQF's low-passed rotation matrix
//!   in its motion bias estimation). This makes the bias observable from the tilt with the
//!   correct sensitivity in any motion, so the bias gain needs no ad-hoc fade in fast rotation.
//!   A bias correction `Δb` also rotates the stored low-pass by `J Δb` (as if it had been
//!   integrated with the corrected bias). Its noise is a density (°/√Hz) scaled by `1 + (dev/scale)²` with
//!   `dev = | |a| − g |`, and the update is skipped beyond a gate, but only for a limited time.
//! * **Magnetometer**: measures the heading only. The innovation is the angle of the field's
//!   horizontal projection; its Jacobian contains the tilt terms (so the innovation covariance
//!   is honest), but the gain is projected onto the heading component of `δθ` alone, and the
//!   covariance is updated with the Joseph form valid for any gain. A magnetic disturbance can
//!   therefore never tilt roll and pitch. Disturbances are detected from the field norm and dip
//!   against a tracked reference (module `mag_reference`) and by innovation gating; both rejections
//!   end after a maximum time. In a start window after initialisation
//!   ([`EkfSettings::mag_start_window_s`]) the detector's verdict is not used: its reference
//!   comes from the same start and may itself be a disturbed field, so every field of the
//!   window is averaged into the heading.
//! * **Consistency weighting** (one default for every sensor): the accelerometer's noise
//!   density is raised by its measured inconsistency with the gyro — the wander of the τ
//!   strapdown low-pass about a 3τ one, which corrections rotate alike, so that an attitude
//!   error does not count ([`EkfSettings::acc_consistency_gain`]) — and the magnetometer's by
//!   the wander of the field heading about its own strapdown low-pass
//!   ([`EkfSettings::mag_consistency_gain`]): gait, pockets, running and indoor fields are
//!   weighted down by what the data show, not by a preset (covariance matching in the sense of
//!   R. K. Mehra, IEEE TAC 15(2), 1970, on state-independent residuals).
//! * **Magnetometer delay**: estimated online by a scalar Kalman filter on the heading
//!   innovations during rotation (`Ekf::mag_delay_s`), unless fixed by
//!   [`EkfSettings::mag_delay_s`].
//! * **Glitches**: a specific force beyond [`EkfSettings::acc_outlier_g`] or a field four times
//!   off the tracked norm enters no state. A field that stays that far off for half a second is
//!   no glitch: the disturbance detector sees it (never the heading), so that it can become the
//!   new reference. When a new reference replaces the old one, the field's low-pass restarts,
//!   and an innovation beyond the gate of the heading's own uncertainty (without the wander
//!   measured on the old field) starts the innovation recovery at once: after a start at a
//!   magnet the heading may be anything.
//! * **Rest**: when the sensor is detected at rest (module `rest`), the gyro reading is a direct
//!   measurement of the bias, which sharpens the bias estimate. In motion the bias is estimated
//!   through the cross-covariance with the accelerometer-observed tilt.
//! * **Gyro scale factors** (the `S_g` of the gyro model `p_m = M_g S_g p + β_g` in CH
//!   Robotics' AN-1008): with [`EkfSettings::gyro_scale_init`] > 0 (the default, causal filter
//!   only) three more states `s` (`ω_m = (1 + s)∘ω + b`) are estimated, carried as covariance
//!   blocks beside the 6×6 (`P_xs`, `P_ss`; the 6×6 code is unchanged). Their dynamics add
//!   `−N δs`, `N = R Δt diag(ω)`, to `δθ` (a scale error is a bias proportional to the rate);
//!   the low-pass lags behind them as behind the bias (`δθ + J δb + J_s δs`, `J_s ← (1−α)(J_s +
//!   N)`), which is what makes their sign observable: without the lag term the estimate
//!   converges to the wrong sign. The tilt and rest updates correct them with the full gain;
//!   the heading update, whose gain is the heading's alone, does not. A steady rotation makes
//!   them indistinguishable from the bias; rotations that change direction separate them.
//! * **Corrections at most every 10 ms**: the low-passed direction carries nothing above
//!   `1/(2πτ)` (0.08 Hz), so the tilt update runs at the sample nearest each 10-ms boundary,
//!   with the measurement variance of the interval; the causal filter's heading update likewise
//!   uses the field at most every 10 ms (its errors are not white at a few hundred Hz), and at
//!   rest the bias is measured by the mean gyro reading of each 100-ms interval (for white gyro
//!   noise the same information as every sample). The causal filter propagates the covariance
//!   once per interval too: the transitions of the steps in between compose exactly (`Φ =
//!   [[I, −M, −N], [0, I, 0], [0, 0, I]]` multiplies by adding `M` and `N`), see
//!   `DeferredTransition`. Neither the sensors' weights nor the cost grow with the sampling
//!   rate (BROAD's 286 Hz).
//! * **Reported heading σ**: the filter's own heading variance plus a floor for what it cannot
//!   observe, the field's deflection from north: the fixed
//!   [`EkfSettings::heading_sigma_floor_deg`], or, when larger, the mean square of the heading
//!   innovation's persistent part over [`EkfSettings::heading_floor_window_s`] (how much the
//!   fields it followed disagreed with each other). The gains do not use it.
//!
//! ## Robustness
//! Non-finite samples are skipped ([`FilterFlags::sample_rejected`]); zero or negative time
//! steps skip the propagation; gaps longer than [`EkfSettings::max_dt_s`] inflate the attitude
//! covariance (re-initialising the attitude from the sensors when it becomes too uncertain); a
//! gyro at its range inflates the process noise. The covariance is symmetrised after every
//! update and its diagonal kept positive.

// `!(x > y)` is deliberate throughout: it is true for NaN, which must take the safe branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod mag_reference;
mod rest;
mod settings;

pub use settings::EkfSettings;

use mag_reference::{MagReference, MagVerdict};
use nalgebra::{Matrix3, SMatrix, SVector, UnitQuaternion, Vector2, Vector3};
use orient_core::filter::{Estimate, FilterFlags, OrientationFilter};
use orient_core::frame::EarthFrame;
use orient_core::{ImuSample, Real};
use rest::RestDetector;

/// 6×6 error-state matrix.
pub type Mat6<T> = SMatrix<T, 6, 6>;
/// 6-element error-state vector: `[δθ (earth frame, rad), δb (sensor frame, rad/s)]`.
pub type Vec6<T> = SVector<T, 6>;

/// The settings converted to SI units and the filter's scalar type.
#[derive(Clone, Copy, Debug)]
struct Params<T: Real> {
    g: T,
    up: Vector3<T>,
    up_s: T,
    psi_ref: T,
    /// cos and sin of `psi_ref` (the heading innovation rotates the field by −ψ_ref).
    psi_cs: (T, T),
    gyro_var_density: T,
    bias_var_density: T,
    bias_init_var: T,
    scale_var: T,
    bias_motion_rate: T,
    gyro_range: T,
    sat_excess: T,
    acc_tau: T,
    acc_var_density: T,
    acc_outlier: T,
    /// `acc_outlier²`.
    acc_outlier2: T,
    /// `0.1 g`: below it the filtered specific force has no direction worth a tilt update.
    tilt_min_f: T,
    /// `g up` and `g s`, the gravity vector in the earth frame and its signed z component.
    g_up: Vector3<T>,
    g_s: T,
    /// 1 / [`EkfSettings::acc_consistency_window_s`].
    acc_cons_rate: T,
    inv_g: T,
    inv_acc_tau: T,
    /// The time constant of one low-pass stage (τ, or τ/2 with two stages; 0: no low-pass)
    /// and its inverse.
    stage_tau: T,
    inv_stage_tau: T,
    inv_acc_adapt_scale: T,
    inv_rest_tau: T,
    /// Reported-covariance floors: tilt variance per axis and heading variance, rad².
    floor_tilt_var: T,
    floor_heading_var: T,
    /// 1 / EkfSettings::heading_floor_window_s (0: no measured floor).
    inv_floor_window: T,
    acc_cons_gain: T,
    mag_cons_gain: T,
    acc_gate: T,
    acc_max_reject: T,
    mag_var_density: T,
    mag_delay_window: T,
    mag_delay_max: T,
    mag_delay_min: T,
    mag_norm_th: T,
    mag_dip_th: T,
    mag_ref_tau: T,
    mag_new_time: T,
    mag_new_first_time: T,
    mag_new_min_gyr: T,
    mag_max_reject: T,
    mag_start_window: T,
    mag_reject_factor2: T,
    mag_gate2: T,
    mag_innov_max_reject: T,
    rest_gyr_th: T,
    rest_acc_th: T,
    rest_min: T,
    rest_var_density: T,
    max_dt: T,
    gap_rate_var: T,
    init_tilt_var: T,
    init_heading_var: T,
    settle_factor: T,
    settle_s: T,
    /// Prior variance of the gyro scale errors (0: not estimated).
    scale_init_var: T,
}

impl<T: Real> Params<T> {
    fn new(s: &EkfSettings) -> Self {
        let d2r = core::f64::consts::PI / 180.0;
        let c = T::c;
        let up = s.frame.up::<T>();
        let mref = s
            .frame
            .magnetic_field::<f64>(1.0, 0.0, s.mag_declination_deg * d2r);
        let sq = |x: f64| x * x;
        let stage_tau = if s.acc_lpf_order >= 2 {
            s.acc_lpf_tau_s.max(0.0) * 0.5
        } else {
            s.acc_lpf_tau_s.max(0.0)
        };
        let g: T = c(s.gravity_m_s2);
        let acc_outlier: T = c(s.acc_outlier_g * s.gravity_m_s2);
        Self {
            g,
            up,
            up_s: up.z,
            psi_ref: c(libm_atan2(mref.y, mref.x)),
            psi_cs: {
                let h = <f64 as nalgebra::ComplexField>::sqrt(mref.x * mref.x + mref.y * mref.y);
                (c(mref.x / h), c(mref.y / h))
            },
            gyro_var_density: c(sq(s.gyro_noise_dps_rt_hz * d2r)),
            bias_var_density: c(sq(s.gyro_bias_rw_dps_rt_s * d2r)),
            bias_init_var: c(sq(s.gyro_bias_init_dps * d2r)),
            scale_var: c(sq(s.gyro_scale_noise_rt_s)),
            bias_motion_rate: c(s.bias_motion_rate_dps.max(1e-9) * d2r),
            gyro_range: c(s.gyro_range_dps * d2r),
            sat_excess: c(s.gyro_saturation_excess),
            acc_tau: c(s.acc_lpf_tau_s.max(0.0)),
            acc_var_density: c(sq(s.acc_noise_deg_rt_hz * d2r)),
            acc_outlier,
            acc_outlier2: acc_outlier * acc_outlier,
            tilt_min_f: T::c(0.1) * g,
            g_up: up * g,
            g_s: g * up.z,
            acc_cons_rate: c(1.0 / s.acc_consistency_window_s.max(1e-6)),
            inv_g: c(1.0 / s.gravity_m_s2),
            inv_acc_tau: c(1.0 / s.acc_lpf_tau_s.max(1e-9)),
            stage_tau: c(stage_tau),
            inv_stage_tau: c(1.0 / stage_tau.max(1e-9)),
            inv_acc_adapt_scale: c(1.0 / (s.acc_adapt_scale_g * s.gravity_m_s2).max(1e-9)),
            inv_rest_tau: c(1.0 / s.rest_lpf_tau_s.max(1e-9)),
            floor_tilt_var: c(floors(s).0),
            floor_heading_var: c(floors(s).1),
            inv_floor_window: c(if s.heading_floor_window_s > 0.0 {
                1.0 / s.heading_floor_window_s.max(1.0)
            } else {
                0.0
            }),
            acc_cons_gain: c(2.0 * s.acc_consistency_gain * s.acc_lpf_tau_s.max(0.0)),
            mag_cons_gain: c(2.0 * s.mag_consistency_gain * s.acc_lpf_tau_s.max(0.0)),
            acc_gate: c(s.acc_gate_g * s.gravity_m_s2),
            acc_max_reject: c(s.acc_max_reject_s),
            mag_var_density: c(sq(s.mag_heading_noise_deg_rt_hz * d2r)),
            mag_delay_window: c(s.mag_delay_window_s.max(1e-3)),
            mag_delay_max: c(s.mag_delay_max_s),
            mag_delay_min: c(s.mag_delay_min_s.min(s.mag_delay_max_s)),
            mag_norm_th: c(s.mag_norm_threshold),
            mag_dip_th: c(s.mag_dip_threshold_deg * d2r),
            mag_ref_tau: c(s.mag_ref_tau_s.max(1e-9)),
            mag_new_time: c(s.mag_new_time_s),
            mag_new_first_time: c(s.mag_new_first_time_s),
            mag_new_min_gyr: c(s.mag_new_min_gyr_dps * d2r),
            mag_max_reject: c(s.mag_max_reject_s),
            mag_start_window: c(s.mag_start_window_s),
            mag_reject_factor2: c(sq(s.mag_reject_noise_factor)),
            mag_gate2: c(sq(s.mag_innovation_gate_sigma)),
            mag_innov_max_reject: c(s.mag_innovation_max_reject_s),
            rest_gyr_th: c(s.rest_gyr_threshold_dps * d2r),
            rest_acc_th: c(s.rest_acc_threshold_m_s2),
            rest_min: c(s.rest_min_s),
            rest_var_density: c(sq(s.rest_bias_noise_dps_rt_hz * d2r)),
            max_dt: c(s.max_dt_s.max(1e-6)),
            gap_rate_var: c(sq(s.gap_rate_sigma_dps * d2r)),
            init_tilt_var: c(sq(s.init_tilt_sigma_deg * d2r)),
            init_heading_var: c(sq(s.init_heading_sigma_deg * d2r)),
            settle_factor: c(1.0 / sq(s.settle_gain.max(1.0))),
            settle_s: c(s.settle_s),
            scale_init_var: c(sq(s.gyro_scale_init.clamp(0.0, MAX_SCALE_ERROR))),
        }
    }
}

/// `atan2` for the f64 constants of [`Params::new`] (no_std: via nalgebra's `RealField`).
fn libm_atan2(y: f64, x: f64) -> f64 {
    <f64 as nalgebra::RealField>::atan2(y, x)
}

/// `Exp(v)`, the unit quaternion of the rotation vector `v`; a Taylor series of
/// `cos(θ/2)` and `sin(θ/2)/θ` below 0.1 rad (error < 1e-10, no trigonometric call: this runs
/// several times per sample).
#[inline]
pub(crate) fn exp_small<T: Real>(v: &Vector3<T>) -> UnitQuaternion<T> {
    let t2 = v.norm_squared();
    if t2 < T::c(0.01) {
        // (Products with the reciprocals: no division on the hot path.)
        let c = T::one() - t2 * T::c(1.0 / 8.0) + t2 * t2 * T::c(1.0 / 384.0);
        let sc = T::c(0.5) - t2 * T::c(1.0 / 48.0) + t2 * t2 * T::c(1.0 / 3840.0);
        UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(c, v.x * sc, v.y * sc, v.z * sc))
    } else {
        UnitQuaternion::from_scaled_axis(*v)
    }
}

/// A magnetometer sample whose norm is this factor above (or below) the tracked reference is
/// a glitch and is dropped (no real disturbance near a sensor changes the field that much
/// without the sensor itself being at a magnet, where heading is lost anyway).
const MAG_OUTLIER_FACTOR: f64 = 4.0;

/// A field that stays beyond [`MAG_OUTLIER_FACTOR`] for this long is no glitch but a field of
/// its own, s: it then reaches the disturbance detector (never the heading), which can take
/// it as the new reference. Without this, a reference taken inside a strong disturbance (a
/// start at a magnet) would make the real field a "glitch" for ever.
const MAG_GLITCH_MAX_S: f64 = 0.5;

/// Prior 1-σ of the magnetometer delay behind the gyro, s (delays of real sensors: 10 ms on
/// BROAD's, 30–40 ms on a Nexus 5).
pub(crate) const MAG_DELAY_PRIOR_S: f64 = 0.02;

/// Length of the start-up phase after a start in motion, in accelerometer low-pass time
/// constants: the tilt covariance floor fades over it and the bias is not learnt from the tilt.
const START_WINDOWS: f64 = 1.0;

/// Shortest interval between two tilt corrections, and between two heading corrections of the
/// causal filter, s (see `step`): 100 Hz, the smartphones' rate, far above the accelerometer
/// low-pass's bandwidth, so that neither the weight of a sensor nor the cost of a step grows
/// with the sampling rate.
const CORRECTION_PERIOD_S: f64 = 0.01;

/// Interval of the rest update's mean gyro reading, s (at the first correction tick after
/// it). The bias it measures changes over minutes, and for white gyro noise the mean of an
/// interval carries the same information as its samples: the interval is a cost, not a
/// tuning (BROAD and the smartphones score the same to the third decimal at 10 ms, 30 ms and
/// 100 ms); it is short against the rest detector's minimum rest time (1.5 s).
const REST_PERIOD_S: f64 = 0.1;

/// Bound of the gyro scale estimate (a fraction), see `flush`.
const MAX_SCALE_ERROR: f64 = EkfSettings::GYRO_SCALE_INIT_MAX;

/// The covariance transitions of the steps since the covariance was last propagated. The
/// causal filter propagates the covariance only when an update needs it, and at least every
/// [`CORRECTION_PERIOD_S`] (about one step in three at 286 Hz): `Φ_k = [[I, −M_k, −N_k], [0,
/// I, 0], [0, 0, I]]` (`M_k = R_k Δt_k`, `N_k = M_k diag(ω_k)`) compose exactly into the same
/// form with `ΣM_k` and `ΣN_k`. The process noise of the interval is added at its end: the
/// terms this drops (the bias noise of step k carried through the later steps, `−q_b,k S_k`
/// and `q_b,k S_k S_kᵀ` with `S_k` the sum of the later `M`) are smaller than the exact ones of
/// the same interval (`−ΣM C`) by the ratio of the bias variance's growth over 10 ms to the
/// bias variance itself, far below the rounding of any output. The attitude variance reported
/// between two propagations adds the gyro noise accumulated since the last one (`q_θ`), not
/// the bias and scale terms: its σ is within 0.1 % of the exact one (the test
/// `reported_sigma_between_propagations_is_the_exact_one`); [`Ekf::covariance`] is exact.
#[derive(Clone, Copy, Debug)]
struct DeferredTransition<T: Real> {
    m: Matrix3<T>,
    n: Matrix3<T>,
    q_theta: T,
    q_bias: T,
    /// Whether any step is pending (without, the other fields are stale).
    any: bool,
}

impl<T: Real> DeferredTransition<T> {
    fn new() -> Self {
        Self {
            m: Matrix3::zeros(),
            n: Matrix3::zeros(),
            q_theta: T::zero(),
            q_bias: T::zero(),
            any: false,
        }
    }
}

/// `|atan2(y, x)|` within 0.005 rad, without a trigonometric call (for variance estimates on
/// the hot path): `atan t ≈ t / (1 + 0.28 t²)` on `[0, 1]`, extended by the octant symmetries.
fn abs_angle<T: Real>(y: T, x: T) -> T {
    let (a, b) = (y.abs(), x.abs());
    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
    if !(hi > T::zero()) {
        return T::zero();
    }
    let t = lo / hi;
    let mut w = t / (T::one() + T::c(0.28) * t * t);
    if a > b {
        w = T::frac_pi_2() - w;
    }
    if x < T::zero() {
        w = T::pi() - w;
    }
    w
}

/// True when every element is finite, with one comparison: `x − x` is 0 for a finite `x` and
/// NaN for an infinite or NaN one, and NaN propagates through the sum.
/// Two interleaved sums (each term is exactly 0 or NaN, so the order does not matter), which
/// the compiler can evaluate two lanes at a time.
#[inline]
#[allow(clippy::eq_op)] // `x − x` is the test, not a mistake
fn all_finite<T: Real>(v: &[T]) -> bool {
    let mut acc = [T::zero(); 2];
    for (i, &x) in v.iter().enumerate() {
        acc[i & 1] += x - x;
    }
    acc[0] + acc[1] == T::zero()
}

/// `x.min(bound)` for a bound that is never NaN, as one comparison (a NaN `x` gives the
/// bound, as `min` does; `min` of two run-time values also handles a NaN bound).
#[inline(always)]
fn at_most<T: Real>(x: T, bound: T) -> T {
    if x < bound { x } else { bound }
}

/// `x.max(bound)` for a bound that is never NaN (see [`at_most`]).
#[inline(always)]
fn at_least<T: Real>(x: T, bound: T) -> T {
    if x > bound { x } else { bound }
}

/// Wraps an angle into `(-π, π]`.
fn wrap_pi<T: Real>(a: T) -> T {
    let pi = T::pi();
    let two_pi = T::two_pi();
    let mut r = a % two_pi;
    if r > pi {
        r -= two_pi;
    } else if r <= -pi {
        r += two_pi;
    }
    r
}

/// `asin(x)` for `x ∈ [−1, 1]` within 5e-8 rad, from one square root and a polynomial
/// (M. Abramowitz and I. A. Stegun, *Handbook of Mathematical Functions*, 1964, 4.4.46:
/// `asin x = π/2 − √(1 − x) (a₀ + a₁x + … + a₇x⁷)`, |ε| ≤ 2·10⁻⁸ on `[0, 1]`, extended by
/// oddness). Used for the field's dip angle, which only the disturbance detector compares.
fn asin_poly<T: Real>(x: T) -> T {
    let a = x.abs().min(T::one());
    let mut p = T::c(-0.001_262_491_1);
    for k in [
        0.006_670_090_1,
        -0.017_088_125_6,
        0.030_891_881_0,
        -0.050_174_304_6,
        0.088_978_987_4,
        -0.214_598_801_6,
        1.570_796_305_0,
    ] {
        p = p * a + T::c(k);
    }
    let r = T::frac_pi_2() - (T::one() - a).sqrt() * p;
    if x < T::zero() { -r } else { r }
}

/// `atan2(y, x)` with a fast path for the small angles of a heading innovation: for
/// `|y| ≤ 0.1 x` the Taylor series `t − t³/3 + … + t⁹/9` of `atan t`, `t = y/x`
/// (truncation below `t¹¹/11 < 10⁻¹¹`), otherwise the library `atan2`.
fn atan2_small<T: Real>(y: T, x: T) -> T {
    if x > T::zero() && y.abs() <= T::c(0.1) * x {
        let t = y / x;
        let t2 = t * t;
        let p = T::one()
            - t2 * (T::c(1.0 / 3.0)
                - t2 * (T::c(0.2) - t2 * (T::c(1.0 / 7.0) - t2 * T::c(1.0 / 9.0))));
        t * p
    } else {
        T::atan2(y, x)
    }
}

/// `v` rotated by the rotation vector `th`: exact (`Exp(th) v`) for `|th| > 10⁻³` rad,
/// otherwise the second-order series `v + th × v + ½ th × (th × v)` (error below
/// `|th|³/6 < 2·10⁻¹⁰` of `|v|`, a third of the work; the corrections of one sample are
/// that small).
#[inline(always)]
fn rotate_small<T: Real>(th: &Vector3<T>, v: &Vector3<T>) -> Vector3<T> {
    if th.norm_squared() > T::c(1e-6) {
        return exp_small(th) * v;
    }
    let c1 = th.cross(v);
    let c2 = th.cross(&c1);
    v + c1 + c2 * T::c(0.5)
}

/// A symmetric 6×6 matrix stored as its lower triangle, column by column: the 21 values
/// `(0, 0), (1, 0), …, (5, 0), (1, 1), …, (5, 1), …, (5, 5)` (`data[Self::index(i, j)]` for
/// `i ≥ j`). The filter's covariance is exactly symmetric (every update writes both
/// triangles from one value), so nothing is lost; [`Self::to_mat`] rebuilds the full matrix.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SymMat6<T: Real> {
    /// The lower triangle, column by column.
    pub data: [T; 21],
}

impl<T: Real> SymMat6<T> {
    /// The position of element `(i, j)`, `i ≥ j`, in [`Self::data`].
    #[inline(always)]
    pub const fn index(i: usize, j: usize) -> usize {
        // Columns 0..j hold 6 + 5 + … + (6 − j + 1) = j (13 − j) / 2 values.
        j * (13 - j) / 2 + (i - j)
    }

    /// The lower triangle of `m` (the upper one is not read).
    #[inline(always)]
    pub fn from_lower(m: &Mat6<T>) -> Self {
        let src = &m.data.0; // column-major: src[j][i] = M(i, j)
        let mut data = [T::zero(); 21];
        let mut n = 0;
        for (j, col) in src.iter().enumerate() {
            for &v in &col[j..] {
                data[n] = v;
                n += 1;
            }
        }
        Self { data }
    }

    /// The full symmetric matrix.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // each value goes to both triangles
    pub fn to_mat(&self) -> Mat6<T> {
        let mut m = Mat6::zeros();
        let dst = &mut m.data.0;
        let mut n = 0;
        for j in 0..6 {
            for i in j..6 {
                let v = self.data[n];
                dst[j][i] = v;
                dst[i][j] = v;
                n += 1;
            }
        }
        m
    }
}

impl<T: Real> core::ops::Index<(usize, usize)> for SymMat6<T> {
    type Output = T;
    /// Element `(i, j)` of the symmetric matrix (either triangle).
    #[inline]
    fn index(&self, (i, j): (usize, usize)) -> &T {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        &self.data[Self::index(i, j)]
    }
}

/// One forward step of the filter as the Rauch–Tung–Striebel smoother needs it. The updated
/// covariance is stored as its lower triangle ([`SymMat6`]), and what the previous step's
/// record already determines is not stored: the predicted bias is the previous updated one
/// (the propagation does not change it), the transition `Φ = [[I, −R Δt], [0, I]]` is rebuilt
/// from the previous updated attitude (`R` its rotation matrix, computed as the filter
/// computes it) and [`Self::dt`], and the predicted covariance from the previous updated one,
/// `R Δt` and the two process-noise terms ([`Self::q_theta`], [`Self::q_bias`]) by the
/// filter's own propagation, bit for bit (for the records of [`Ekf::for_smoothing`], and of the
/// causal filter without its gyro scale estimate, whose covariance blocks are not recorded).
/// 288 bytes per step in `f64` (528 with the
/// predicted bias, covariance and transition stored, 768 with full matrices), which matters
/// for the smoother over long logs, whose records do not stay in the cache.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepRecord<T: Real> {
    /// Attitude after the propagation, before the measurement updates.
    pub q_pred: UnitQuaternion<T>,
    /// Attitude after the measurement updates.
    pub q_upd: UnitQuaternion<T>,
    /// Bias after the measurement updates.
    pub b_upd: Vector3<T>,
    /// Error-state covariance after the measurement updates (lower triangle).
    pub p_upd: SymMat6<T>,
    /// The time step of the propagation, s (with [`Self::propagated`]): the transition from
    /// the previous step's updated error state to this step's predicted one has
    /// `Φ_θb = −R Δt`, `R` the rotation matrix of the previous updated attitude.
    pub dt: T,
    /// The attitude process noise added by the propagation (with [`Self::propagated`]), rad²
    /// per axis.
    pub q_theta: T,
    /// The bias process noise added by the propagation (with [`Self::propagated`]), (rad/s)²
    /// per axis.
    pub q_bias: T,
    /// The filter has a state at this step.
    pub valid: bool,
    /// The state was (re-)initialised at this step: there is no transition from the previous
    /// step.
    pub starts_here: bool,
    /// The step propagated the previous state over [`Self::dt`]; otherwise (a step that left
    /// the state unchanged) the transition is the identity and the predicted state is the
    /// previous updated one.
    pub propagated: bool,
    /// The predicted covariance as the filter had it (in the crate's tests only: they check
    /// that the smoother rebuilds it bit for bit).
    #[cfg(test)]
    pub p_pred_check: SymMat6<T>,
}

impl<T: Real> Default for StepRecord<T> {
    #[inline]
    fn default() -> Self {
        Self {
            q_pred: UnitQuaternion::identity(),
            q_upd: UnitQuaternion::identity(),
            b_upd: Vector3::zeros(),
            p_upd: SymMat6::from_lower(&Mat6::identity()),
            dt: T::zero(),
            q_theta: T::zero(),
            q_bias: T::zero(),
            valid: false,
            starts_here: false,
            propagated: false,
            #[cfg(test)]
            p_pred_check: SymMat6::from_lower(&Mat6::identity()),
        }
    }
}

/// The error-state quaternion EKF. See the [module documentation](self).
#[derive(Clone, Debug)]
pub struct Ekf<T: Real> {
    settings: EkfSettings,
    /// The heading update corrects every state with the Kalman gain (the Bayesian update the
    /// RTS smoother needs, [`Self::for_smoothing`]) instead of the heading alone.
    full_heading_gain: bool,
    /// With [`Self::full_heading_gain`]: the start of the attitude had a floor on its tilt
    /// variance, so the heading variance is reset when that start ends (see
    /// [`Self::for_smoothing`]).
    heading_reset_after_start: bool,
    p: Params<T>,
    q: UnitQuaternion<T>,
    /// `R(q)` of the last returned estimate (computed for the output anyway): the transition
    /// of the next step uses it. Every path that changes `q` ends in `finish`, which sets it.
    rot: Matrix3<T>,
    bias: Vector3<T>,
    /// The error-state covariance as of the last propagation (see `deferred`).
    cov: Mat6<T>,
    /// The transitions since `cov` (and `cov_xs`, `cov_ss`) were last propagated.
    deferred: DeferredTransition<T>,
    /// The covariance changed in this step (it is kept positive and bounded then).
    cov_dirty: bool,
    /// At rest: the sum of `ω_m Δt` and of `Δt` over the samples of the current interval
    /// ([`REST_PERIOD_S`]; the rest update measures the bias with their mean).
    rest_gyr_sum: Vector3<T>,
    rest_dt: T,
    /// Low-pass filtered specific force in the earth frame of the current estimate (output of
    /// the second of two cascaded first-order stages).
    f_lpf: Vector3<T>,
    /// First stage of the accelerometer low-pass.
    f_lpf1: Vector3<T>,
    /// Sensitivity of the filtered gravity direction to the bias error (lag model): the
    /// filtered vector measures `δθ + J δb` (output stage), see the module documentation.
    lag_j: Matrix3<T>,
    /// The same for the first stage of the low-pass.
    lag_j1: Matrix3<T>,
    /// The same for the scale error.
    lag_js: Matrix3<T>,
    lag_js1: Matrix3<T>,
    lpf_age_s: T,
    /// Mean square wander per horizontal axis of the τ low-pass direction about the 3τ one
    /// (rad², exponential average over [`EkfSettings::acc_consistency_window_s`]).
    acc_wander_var: T,
    /// A slower low-pass (3 τ) of the same strapdown-frame specific force: the wander of the
    /// τ low-pass about it is the error the τ low-pass still carries (see `acc_wander_var`).
    f_slow: Vector3<T>,
    /// Low-pass of the earth-frame field in the strapdown frame (the heading consistency).
    m_lpf: Vector3<T>,
    m_lpf_ok: bool,
    /// Mean square wander of the field heading about its low-pass, rad².
    mag_wander_var: T,
    /// The heading innovation low-passed with the field's time constant (its persistent
    /// part), rad, and the mean of its square over `EkfSettings::heading_floor_window_s`,
    /// rad²: the spread of the field's deflection here, a floor of the reported heading σ.
    innov_lpf: T,
    deflection_var: T,
    /// Time since the last tilt correction, s.
    tilt_dt: T,
    /// Time since the last correction tick, s: the tilt, rest and (causal) heading corrections
    /// and the covariance propagation run together at the ticks, about every
    /// [`CORRECTION_PERIOD_S`] (see `step`), so that one propagation serves them all.
    tick_dt: T,
    /// Estimated per-axis gyro scale-factor error `s` (`gyr = (1 + s)·ω + b`).
    scale: Vector3<T>,
    /// `1 / (1 + s)`, per axis (updated with `scale`).
    scale_inv: Vector3<T>,
    /// Covariance of the error state with the scale error (6×3) and of the scale error.
    cov_xs: SMatrix<T, 6, 3>,
    cov_ss: Matrix3<T>,
    /// Pending scale correction of this step.
    pending_s: Vector3<T>,
    /// Magnetometer delay behind the gyro in use, s (fixed or estimated online).
    mag_delay: T,
    /// Variance of the online delay estimate, s².
    mag_delay_var: T,
    /// Error-state correction of this sample's updates, applied once at the end (the
    /// measurements of one sample are processed sequentially with the same linearisation
    /// point, each residual corrected by `H · pending`: the same as one stacked update).
    pending: Vec6<T>,
    /// Whether an update of this step added to `pending` or `pending_s` (otherwise `flush`
    /// has nothing to apply).
    pending_any: bool,
    /// Whether the attitude changed after `rot` was computed from it (set wherever `q` is
    /// assigned other than by the propagation between ticks): `finish` recomputes `rot` only
    /// then.
    rot_stale: bool,
    t_prev: f64,
    t_last_mag: f64,
    last_mag: Option<Vector3<T>>,
    /// Time of the first of the current run of fields beyond the glitch bound (NaN: none).
    mag_far_since_s: f64,
    initialised: bool,
    heading_initialised: bool,
    time_since_init_s: T,
    acc_reject_s: T,
    mag_reject_s: T,
    mag_innov_reject_s: T,
    mag_innov_recovering: bool,
    mag_ref: MagReference<T>,
    rest: RestDetector<T>,
    /// External aid: the last velocity fix (time, earth-frame velocity m/s).
    aid_fix: Option<(f64, Vector3<T>)>,
    /// External aid: the linear acceleration in the **sensor** frame, m/s², and until when it
    /// holds (see [`Ekf::aid_velocity`]).
    aid_acc: Option<(f64, Vector3<T>)>,
    /// Body rate of the last step (bias removed), rad/s.
    last_omega: Vector3<T>,
    /// Extra tilt variance of a start in motion (zero at rest), see [`Ekf::start_tilt_var`].
    start_motion_var: T,
    /// Specific force of the sample of the last estimate (`None` before the first): the
    /// estimate of a rejected sample is rebuilt from it and the unchanged state, instead of
    /// keeping a copy of every estimate.
    last_acc: Option<Vector3<T>>,
}

impl<T: Real> Ekf<T> {
    /// A filter with the given settings.
    pub fn new(settings: EkfSettings) -> Self {
        let p = Params::new(&settings);
        Self {
            settings,
            full_heading_gain: false,
            heading_reset_after_start: false,
            p,
            q: UnitQuaternion::identity(),
            rot: Matrix3::identity(),
            bias: Vector3::zeros(),
            cov: Mat6::identity(),
            deferred: DeferredTransition::new(),
            cov_dirty: false,
            rest_gyr_sum: Vector3::zeros(),
            rest_dt: T::zero(),
            f_lpf: Vector3::zeros(),
            f_lpf1: Vector3::zeros(),
            lag_j: Matrix3::zeros(),
            lag_j1: Matrix3::zeros(),
            lag_js: Matrix3::zeros(),
            lag_js1: Matrix3::zeros(),
            lpf_age_s: T::zero(),
            acc_wander_var: T::zero(),
            f_slow: Vector3::zeros(),
            mag_delay: if settings.mag_delay_s.is_nan() {
                T::zero()
            } else {
                T::c(settings.mag_delay_s)
            },
            mag_delay_var: T::c(MAG_DELAY_PRIOR_S * MAG_DELAY_PRIOR_S),
            m_lpf: Vector3::zeros(),
            m_lpf_ok: false,
            mag_wander_var: T::zero(),
            innov_lpf: T::zero(),
            deflection_var: T::zero(),
            tilt_dt: T::zero(),
            tick_dt: T::zero(),
            scale: Vector3::zeros(),
            scale_inv: Vector3::repeat(T::one()),
            cov_xs: SMatrix::zeros(),
            cov_ss: Matrix3::zeros(),
            pending_s: Vector3::zeros(),
            pending: Vec6::zeros(),
            pending_any: false,
            rot_stale: false,
            t_prev: 0.0,
            t_last_mag: 0.0,
            last_mag: None,
            mag_far_since_s: f64::NAN,
            initialised: false,
            heading_initialised: false,
            time_since_init_s: T::zero(),
            acc_reject_s: T::zero(),
            mag_reject_s: T::zero(),
            mag_innov_reject_s: T::zero(),
            mag_innov_recovering: false,
            mag_ref: MagReference::new(),
            rest: RestDetector::new(),
            aid_fix: None,
            aid_acc: None,
            last_omega: Vector3::zeros(),
            start_motion_var: T::zero(),
            last_acc: None,
        }
    }

    /// The estimated gyro scale-factor errors (zero when not estimated).
    pub fn gyro_scale(&self) -> Vector3<T> {
        self.scale
    }

    /// The settings with what this filter learnt from the log so far: the magnetometer delay it
    /// uses now (fixed, [`EkfSettings::mag_delay_s`]) and its gyro scale estimate, when it
    /// estimates one ([`EkfSettings::gyro_scale_known`]). The smoother's pass that is smoothed
    /// runs with them.
    ///
    /// That pass takes the scale as exact, so each axis's estimate is applied in proportion to
    /// what the log determined of it: the fraction of the prior variance the data removed,
    /// `1 − P_ss / σ₀²`. On the smartphones the posterior σ stays at 0.28–0.29 % of the prior
    /// 0.3 % while the estimates wander up to 0.45 % (what moves them is not the scale, and the
    /// full estimate made the worst smoothed trial 6 % worse); on BROAD σ falls to 0.15–0.23 %.
    /// Smoothed means (BROAD / smartphones): without the scale 1.701 / 3.399, with the full
    /// estimate 1.641 / 3.398 (worst trial 1.88× offline VQF), weighted 1.659 / 3.393 (1.79×).
    pub fn learnt_settings(&self) -> EkfSettings {
        let mut s = self.settings;
        s.mag_delay_s = self.mag_delay_s().f64();
        if self.gyro_scale_estimated() {
            let g = self.gyro_scale();
            let prior = self.p.scale_init_var.f64();
            let w = |k: usize| (1.0 - self.cov_ss[(k, k)].f64() / prior).clamp(0.0, 1.0);
            s.gyro_scale_known = [g.x.f64() * w(0), g.y.f64() * w(1), g.z.f64() * w(2)];
        }
        s
    }

    /// Whether this filter estimates the gyro scale factors (see
    /// [`EkfSettings::gyro_scale_init`]; never in the smoother's forward pass, nor without the
    /// low-pass lag model).
    pub fn gyro_scale_estimated(&self) -> bool {
        self.scale_on()
    }

    /// The settings the filter runs with.
    pub fn settings(&self) -> &EkfSettings {
        &self.settings
    }

    /// The current attitude (sensor to earth).
    pub fn attitude(&self) -> UnitQuaternion<T> {
        self.q
    }

    /// The magnetometer delay behind the gyro in use, s: the fixed
    /// [`EkfSettings::mag_delay_s`], or the online estimate when that is NaN (the default).
    pub fn mag_delay_s(&self) -> T {
        self.mag_delay
    }

    /// The current gyro-bias estimate, rad/s.
    pub fn gyro_bias(&self) -> Vector3<T> {
        self.bias
    }

    /// The current error-state covariance `[δθ (earth frame), δb]` (propagated to the last
    /// sample: a copy, the filter itself propagates only when it needs to).
    pub fn covariance(&self) -> Mat6<T> {
        let mut cov = self.cov;
        let mut xs = self.cov_xs;
        Self::apply_transition(
            &mut cov,
            &mut xs,
            &self.cov_ss,
            &self.deferred,
            self.scale_on(),
        );
        cov
    }

    /// True once the attitude has been initialised.
    pub fn is_initialised(&self) -> bool {
        self.initialised
    }

    /// External aid for sustained accelerations (the GP9's GPS aiding): a velocity fix in the
    /// filter's earth frame (`settings.frame`), m/s, at time `t_s` (the IMU's clock), e.g.
    /// from a GPS receiver or wheel odometry. Without fixes the filter is unaided; a
    /// non-finite or out-of-order fix is ignored. Call it before [`OrientationFilter::update`]
    /// of the first IMU sample at or after the fix. The aid is used in 9D only: turning the
    /// earth-frame acceleration into the sensor frame needs the heading, which in 6D is
    /// arbitrary.
    ///
    /// The linear acceleration is removed from the specific force before it corrects the tilt
    /// (`f − a = −g`). The difference of two fixes at most
    /// [`EkfSettings::aid_max_interval_s`] apart is the mean acceleration over their interval,
    /// i.e. the acceleration half an interval ago. It is held **in the sensor frame** (rotated
    /// back to the middle of the interval with the gyro) until the next fix: a vehicle's
    /// acceleration is nearly constant in its own frame (a steady turn's centripetal
    /// acceleration, braking), while in the earth frame it turns with the vehicle, so an
    /// earth-frame hold would lag by the turn rate times the interval. It holds until
    /// [`EkfSettings::aid_timeout_s`] after the fix.
    pub fn aid_velocity(&mut self, t_s: f64, v_earth_m_s: Vector3<T>) {
        if !(t_s.is_finite() && v_earth_m_s.iter().all(|x| x.is_finite())) {
            return;
        }
        if let Some((t0, v0)) = self.aid_fix {
            let dt = t_s - t0;
            if dt <= 0.0 {
                return; // out of order: keep the newer fix
            }
            if dt <= self.settings.aid_max_interval_s && self.initialised {
                let a_earth = (v_earth_m_s - v0) / T::c(dt);
                let q_mid = self.q * exp_small(&(self.last_omega * T::c(-0.5 * dt)));
                self.aid_acc = Some((
                    t_s + self.settings.aid_timeout_s,
                    q_mid.inverse_transform_vector(&a_earth),
                ));
            }
        }
        self.aid_fix = Some((t_s, v_earth_m_s));
    }

    /// External aid as a known earth-frame linear acceleration (m/s², in `settings.frame`) at
    /// `t_s`, e.g. from a navigation solution; held in the sensor frame until
    /// [`EkfSettings::aid_timeout_s`] after `t_s`. See [`Self::aid_velocity`].
    pub fn aid_acceleration(&mut self, t_s: f64, a_earth_m_s2: Vector3<T>) {
        if t_s.is_finite() && a_earth_m_s2.iter().all(|x| x.is_finite()) && self.initialised {
            self.aid_acc = Some((
                t_s + self.settings.aid_timeout_s,
                self.q.inverse_transform_vector(&a_earth_m_s2),
            ));
        }
    }

    /// The linear acceleration of the external aid valid at `t_s`, if any. The aid needs the
    /// heading (to turn the earth-frame acceleration into the sensor frame), so it is used
    /// only with the magnetometer and once the heading has been initialised.
    fn aid_at(&self, t_s: f64) -> Option<Vector3<T>> {
        if !(self.settings.use_mag && self.heading_initialised) {
            return None;
        }
        self.aid_acc
            .and_then(|(until, a)| (t_s <= until).then_some(a))
    }

    /// The forward filter of the RTS smoother ([`crate::smoother`]): as [`Self::new`], but the
    /// magnetometer's heading update corrects every state with the Kalman gain `P h / S` (tilt
    /// and gyro bias too) and shrinks the covariance by `P h hᵀ P / S`.
    ///
    /// The causal filter keeps the gain on the heading alone, so that a field error can
    /// neither tilt the attitude nor teach the bias; its Joseph-form covariance is then that of
    /// a suboptimal estimator, which *grows* in some directions at every heading update
    /// (`P − P⁺ = k (e₂ vᵀ + v e₂ᵀ) − S k² e₂ e₂ᵀ` is indefinite when the heading is correlated
    /// with the tilt or the bias). The RTS recursion assumes every update is Bayesian
    /// (`P⁺ ≤ P⁻`, H. E. Rauch, F. Tung, C. T. Striebel, AIAA J. 3(8), 1965): on the projected
    /// updates its backward pass widened the heading covariance far beyond the forward one
    /// (14° against 3° on a smartphone held flat) and never carried the field's heading into
    /// the vertical gyro bias, which the accelerometer cannot see when that axis is vertical.
    ///
    /// A start in motion is the exception. There the tilt variance is held at a floor for one
    /// low-pass time constant (the low-pass has not averaged the motion yet), and the heading
    /// came from one field sample taken with that wrong tilt. Every re-inflation of the floor
    /// drops the tilt–heading correlation, so each heading update would again read the
    /// heading's share of the tilt error as fresh information. In a simulation with 1 m/s² of
    /// hand-like acceleration, the heading ended the start 7° off with σ 0.6°, and the full
    /// gain then moved the tilt by 4°. So during that start the heading update keeps the
    /// heading-only gain. When the start ends, the heading variance goes back to its initial
    /// value without correlations, and the smoother's chain starts again there
    /// ([`StepRecord::starts_here`]): the first pass after the start is Bayesian.
    pub fn for_smoothing(settings: EkfSettings) -> Self {
        Self {
            full_heading_gain: true,
            ..Self::new(settings)
        }
    }

    /// Processes one sample and also fills `record` with what the smoother needs.
    pub fn update_recorded(
        &mut self,
        sample: &ImuSample<T>,
        record: &mut StepRecord<T>,
    ) -> Estimate<T> {
        let flags = self.step(sample, Some(record));
        self.report(flags)
    }

    /// [`Self::update_recorded`] without building the estimate: the flags it would have
    /// ([`Self::report`] builds it from the state afterwards).
    #[cfg(feature = "alloc")]
    pub(crate) fn step_recorded(
        &mut self,
        sample: &ImuSample<T>,
        record: &mut StepRecord<T>,
    ) -> FilterFlags {
        self.step(sample, Some(record))
    }

    /// Processes one sample like [`OrientationFilter::update`] without building its estimate,
    /// for passes whose estimates are not used (the smoother's pass that learns the
    /// magnetometer delay, its checkpointing pass): the state afterwards is the same.
    pub fn update_state(&mut self, sample: &ImuSample<T>) {
        self.step(sample, None);
    }

    /// The estimate of the last step with its `flags`: that of the current state and the
    /// sample it was built from, or the uninitialised one before the first (the state an
    /// ignored or rejected sample leaves unchanged).
    pub(crate) fn report(&self, flags: FilterFlags) -> Estimate<T> {
        match self.last_acc {
            Some(acc) => self.estimate(&acc, flags),
            None => crate::support::uninitialised(self.settings.frame, flags),
        }
    }

    /// Records the current state as the updated one (and as the predicted one with `pred`).
    /// Not inlined: the copies out of line keep the step's code for the causal filter
    /// (without a record) as compact as without them.
    #[inline(never)]
    fn record_now(&self, rec: &mut StepRecord<T>, pred: bool) {
        if pred {
            rec.q_pred = self.q;
            #[cfg(test)]
            copy_cov(&mut rec.p_pred_check, &self.cov);
        }
        rec.q_upd = self.q;
        rec.b_upd = self.bias;
        copy_cov(&mut rec.p_upd, &self.cov);
        rec.valid = self.initialised;
    }

    /// Records the predicted state alone (its attitude: the rest is rebuilt from the
    /// previous record, see [`StepRecord`]). Inlined: four values, fewer than a call.
    #[inline(always)]
    fn record_pred(&self, rec: &mut StepRecord<T>) {
        rec.q_pred = self.q;
        #[cfg(test)]
        copy_cov(&mut rec.p_pred_check, &self.cov);
    }

    /// One step of the filter; returns the flags of its estimate ([`Self::report`]).
    fn step(&mut self, s: &ImuSample<T>, mut rec: Option<&mut StepRecord<T>>) -> FilterFlags {
        let mut flags = FilterFlags::default();
        let fin = |v: &Vector3<T>| all_finite(v.as_slice());
        let imu = [s.gyr.x, s.gyr.y, s.gyr.z, s.acc.x, s.acc.y, s.acc.z];
        if !(s.t_s.is_finite() && all_finite(&imu)) {
            return self.unchanged(flags_rejected(flags), rec);
        }
        // A magnetometer sample counts when finite, wanted, and new (sample-and-hold
        // magnetometers repeat the previous value between their own samples).
        let mut mag = s.mag.filter(|m| self.settings.use_mag && fin(m));
        // A single absurd field (a glitch: a quarter or four times the tracked reference
        // norm) is dropped before it reaches any state, the disturbance detector included.
        // One that persists (MAG_GLITCH_MAX_S) is a field: the detector sees it, the heading
        // does not (`mag_far`).
        let mut mag_far = false;
        if let (Some(m), Some(rn)) = (mag, self.mag_ref.norm()) {
            let n2 = m.norm_squared();
            let (hi, lo) = (rn * T::c(MAG_OUTLIER_FACTOR), rn / T::c(MAG_OUTLIER_FACTOR));
            if !(n2 < hi * hi && n2 > lo * lo) {
                flags.mag_disturbed = true;
                // (The first of a run, or the clock went back: the run starts here.)
                if !(self.mag_far_since_s <= s.t_s) {
                    self.mag_far_since_s = s.t_s;
                }
                if s.t_s - self.mag_far_since_s >= MAG_GLITCH_MAX_S {
                    mag_far = true;
                } else {
                    mag = None;
                }
            } else {
                self.mag_far_since_s = f64::NAN;
            }
        }
        if mag.is_some() && mag == self.last_mag {
            mag = None;
        }
        if mag.is_some() {
            self.last_mag = mag;
        }

        if !self.initialised {
            if !self.initialise(s, mag.as_ref()) {
                return self.unchanged(flags_rejected(flags), rec);
            }
            if let Some(r) = rec.as_deref_mut() {
                self.record_now(r, true);
                r.propagated = false;
                r.starts_here = true;
            }
            flags.initialised = true;
            return self.finish(s, flags);
        }

        let dt_f64 = s.t_s - self.t_prev;
        if !(dt_f64 > 0.0) {
            flags.time_gap = true;
            if dt_f64 < 0.0 {
                // The clock went back: re-synchronise, keep the state.
                self.t_prev = s.t_s;
            }
            return self.unchanged(flags, rec);
        }
        self.t_prev = s.t_s;
        let dt = T::c(dt_f64);
        let gap = dt > self.p.max_dt;
        // Densities are converted to per-sample variances with the nominal step.
        let dt_r = at_most(dt, self.p.max_dt);
        flags.time_gap = gap;
        // A correction tick: the causal filter's heading is due (a new field sample at least
        // CORRECTION_PERIOD_S after the one it last used: regular spacing, the field's errors
        // being correlated at short lags), or the period has passed since the last tick.
        let half = dt_r * T::c(0.5);
        let period = T::c(CORRECTION_PERIOD_S);
        let heading_due = mag.is_some() && T::c(s.t_s - self.t_last_mag) + half >= period;
        self.tick_dt += dt_r;
        let tick = (heading_due && self.heading_initialised && !self.full_heading_gain)
            || self.tick_dt + half >= period;
        if tick {
            self.tick_dt = T::zero();
        }

        let range = self.p.gyro_range;
        let gyr_sat =
            (s.gyr.x.abs() >= range) | (s.gyr.y.abs() >= range) | (s.gyr.z.abs() >= range);
        flags.gyro_saturated = gyr_sat;

        // ---- propagation -------------------------------------------------------------
        // A saturated axis reads its range (the true rate is at least that): integrate the
        // range. A reading far beyond it (more than the saturation excess) is no saturation
        // but a glitch: that axis keeps the previous rate. Either way the covariance grows.
        let mut gyr = s.gyr;
        if gyr_sat {
            let range = self.p.gyro_range;
            let glitch = range * (T::one() + self.p.sat_excess);
            for k in 0..3 {
                let w = gyr[k];
                if w.abs() > glitch || !w.is_finite() {
                    gyr[k] = self.last_omega[k] + self.bias[k];
                } else if w.abs() > range {
                    gyr[k] = w.signum() * range;
                }
            }
        }
        let scale_on = self.scale_on();
        // (The scale estimate, or the known scale of EkfSettings::gyro_scale_known: 1 / (1 + s)
        // is exactly 1 without either.)
        let omega = (gyr - self.bias).component_mul(&self.scale_inv);
        self.last_omega = omega;
        let m = self.rot * dt;
        let mut q_theta = (self.p.gyro_var_density + self.p.scale_var * omega.norm_squared()) * dt;
        if gyr_sat {
            let e = self.p.sat_excess * self.p.gyro_range * dt;
            q_theta += e * e;
        }
        if gap {
            q_theta += self.p.gap_rate_var * dt * dt;
        }
        // `N = M diag(ω)`: the attitude error's sensitivity to the scale error.
        let n = if scale_on {
            let mut n = m;
            for c in 0..3 {
                for r in 0..3 {
                    n[(r, c)] *= omega[c];
                }
            }
            n
        } else {
            Matrix3::zeros()
        };
        let q_bias = self.p.bias_var_density * dt;
        let d = &mut self.deferred;
        if d.any {
            d.m += m;
            d.n += n;
            d.q_theta += q_theta;
            d.q_bias += q_bias;
        } else {
            // (The first step of an interval: its values, without adding them to zeros.)
            *d = DeferredTransition {
                m,
                n,
                q_theta,
                q_bias,
                any: true,
            };
        }
        // The smoother's records hold each step's transition; a gap is judged on the
        // propagated covariance.
        if rec.is_some() || self.full_heading_gain || gap {
            self.propagate_deferred();
        }
        self.q *= exp_small(&(omega * dt));
        self.q.renormalize_fast();
        // The rotation of the propagated attitude, for the low-pass input below, the next
        // step's transition and the estimate, unless this step is a correction tick: the
        // corrections change the attitude again, and the step's end computes it then.
        if tick {
            self.rot_stale = true;
        } else {
            self.rot = self.q.to_rotation_matrix().into_inner();
            self.rot_stale = false;
        }
        self.time_since_init_s += dt;
        if let Some(r) = rec.as_deref_mut() {
            r.dt = dt;
            r.q_theta = q_theta;
            r.q_bias = q_bias;
            r.propagated = true;
            r.starts_here = false;
        }

        if gap {
            self.lpf_age_s = T::zero();
            self.tilt_dt = T::zero();
            self.rest.restart();
            let tilt_var = self.cov[(0, 0)].max(self.cov[(1, 1)]);
            if tilt_var > self.p.init_tilt_var {
                // Too uncertain after the gap: start the attitude again from the sensors,
                // keeping the bias knowledge.
                if self.reinitialise_attitude(s, mag.as_ref()) {
                    if let Some(r) = rec.as_deref_mut() {
                        self.record_now(r, true);
                        r.starts_here = true;
                    }
                    flags.initialised = true;
                    return self.finish(s, flags);
                }
            }
        }
        if let Some(r) = rec.as_deref_mut() {
            // The updated state is recorded at the end of the step (every path from here
            // records it).
            self.record_pred(r);
        }

        let settle = if self.time_since_init_s < self.p.settle_s {
            self.p.settle_factor
        } else {
            T::one()
        };

        // ---- accelerometer low-pass in the almost-inertial frame --------------------------
        // With an external aid, its linear acceleration is removed: what is left is −g.
        // A specific force beyond any plausible range (EkfSettings::acc_outlier_g) is a glitch:
        // it enters no state (low-pass, rest detector, tilt), the gyro alone propagates.
        let acc_ok = s.acc.norm_squared() < self.p.acc_outlier2;
        if !acc_ok {
            flags.acc_rejected = true;
        }
        let f_inst = if acc_ok {
            let a = match self.aid_at(s.t_s) {
                Some(aid) => s.acc - aid,
                None => s.acc,
            };
            if self.rot_stale {
                self.q * a
            } else {
                self.rot * a
            }
        } else {
            self.f_lpf
        };
        self.lpf_age_s += dt;
        // One first-order stage of τ, or two cascaded stages of τ/2 each (a critically damped
        // second-order low-pass with the same mean delay and a −40 dB/decade roll-off). A
        // growing window at start (α ≥ Δt/age) lets the filter settle quickly.
        // (α = max(Δt/age, Δt/τ_stage): the first is the larger while age < τ_stage.)
        let two_stage = self.settings.acc_lpf_order >= 2;
        let alpha = if !(self.p.stage_tau > T::zero()) {
            T::one()
        } else if self.lpf_age_s < self.p.stage_tau {
            dt / self.lpf_age_s
        } else {
            dt * self.p.inv_stage_tau
        };
        let alpha = alpha.min(T::one());
        if two_stage {
            self.f_lpf1 += (f_inst - self.f_lpf1) * alpha;
            self.f_lpf += (self.f_lpf1 - self.f_lpf) * alpha;
        } else {
            self.f_lpf += (f_inst - self.f_lpf) * alpha;
        }
        {
            // Accelerometer consistency, independent of the attitude error: corrections rotate
            // both low-passes with the attitude, so with gravity alone they agree whatever the
            // tilt error. The wander of the τ low-pass about the 3τ one is the part of the
            // linear acceleration (and of the gyro error) the τ low-pass did not average out.
            let a3 = (alpha * T::c(1.0 / 3.0)).min(T::one());
            self.f_slow += (f_inst - self.f_slow) * a3;
            let d = (self.f_lpf - self.f_slow) * self.p.inv_g;
            let h2 = (d.x * d.x + d.y * d.y) * T::c(0.5);
            let a = (dt * self.p.acc_cons_rate).min(T::one());
            self.acc_wander_var += (h2 - self.acc_wander_var) * a;
        }
        if self.settings.acc_lag_model {
            // Every stored sample of the low-pass was rotated into the earth frame with the
            // attitude of its own time; the bias error integrated since then (`∫R dt δb`) is
            // in the current attitude error but not in the stored sample. The new sample
            // carries no such lag.
            let keep = T::one() - alpha;
            if two_stage {
                self.lag_j1 = (self.lag_j1 + m) * keep;
                self.lag_j = (self.lag_j + m) * keep + self.lag_j1 * alpha;
                if scale_on {
                    self.lag_js1 = (self.lag_js1 + n) * keep;
                    self.lag_js = (self.lag_js + n) * keep + self.lag_js1 * alpha;
                }
            } else {
                self.lag_j = (self.lag_j + m) * keep;
                if scale_on {
                    self.lag_js = (self.lag_js + n) * keep;
                }
            }
        }

        // ---- rest: the gyro measures the bias -------------------------------------------
        let at_rest = !gyr_sat
            && !gap
            && acc_ok
            && self.rest.update(
                &s.gyr,
                &self.bias,
                &s.acc,
                dt,
                self.p.inv_rest_tau,
                self.p.rest_gyr_th,
                self.p.rest_acc_th,
                self.p.rest_min,
            );
        if at_rest {
            flags.rest = true;
            // The mean reading of each REST_PERIOD_S interval measures the bias (white gyro
            // noise: the same information as every sample).
            self.rest_gyr_sum += s.gyr * dt_r;
            self.rest_dt += dt_r;
            if tick && self.rest_dt + half >= T::c(REST_PERIOD_S) {
                let mean = self.rest_gyr_sum / self.rest_dt;
                let r = self.p.rest_var_density / self.rest_dt;
                self.rest_gyr_sum = Vector3::zeros();
                self.rest_dt = T::zero();
                self.propagate_deferred();
                self.update_bias_at_rest(&(mean - self.bias), r);
            }
        } else {
            self.rest_gyr_sum = Vector3::zeros();
            self.rest_dt = T::zero();
        }

        // ---- accelerometer: tilt ----------------------------------------------------------
        // The deviation is judged on the filtered specific force: linear accelerations that
        // average out in the almost-inertial frame are harmless, only sustained ones (which
        // change the norm of the filtered vector) de-weight the update.
        let f_norm = self.f_lpf.norm();
        // |ω|, for the bias gain and the field's disturbance detector.
        let omega_norm = omega.norm();
        let dev = (f_norm - self.p.g).abs();
        let mut use_acc = true;
        let mut dev_eff = dev;
        if dev > self.p.acc_gate {
            self.acc_reject_s += dt;
            if self.acc_reject_s < self.p.acc_max_reject {
                use_acc = false;
            } else {
                dev_eff = self.p.acc_gate;
            }
            flags.acc_rejected = true;
        } else {
            self.acc_reject_s = T::zero();
        }
        let adapt = dev_eff * self.p.inv_acc_adapt_scale;
        if adapt > T::one() {
            flags.acc_rejected = true;
        }
        let acc_usable = use_acc && acc_ok && f_norm > self.p.tilt_min_f;
        // The low-passed direction carries nothing above 1/(2πτ) (0.08 Hz at τ = 2 s): it is
        // corrected at the correction ticks (the sample nearest each CORRECTION_PERIOD_S
        // boundary), over the time since the last correction, whatever the sensor rate.
        self.tilt_dt = if acc_usable {
            self.tilt_dt + dt_r
        } else {
            T::zero()
        };
        if acc_usable && tick && self.tilt_dt + half >= period {
            let dt_t = self.tilt_dt;
            self.tilt_dt = T::zero();
            // The nominal density plus the accelerometer's measured inconsistency with the
            // gyro (EkfSettings::acc_consistency_gain), over the interval, de-weighted in
            // sustained acceleration and sharpened while settling.
            let var = (self.p.acc_var_density + self.p.acc_cons_gain * self.acc_wander_var) / dt_t
                * (T::one() + adapt * adapt)
                * settle;
            let z = Vector2::new(self.f_lpf.x / f_norm, self.f_lpf.y / f_norm);
            let w = omega_norm / self.p.bias_motion_rate;
            let beta = T::one() / (T::one() + w * w);
            // A start in motion: until the low-pass has averaged a few windows, its direction
            // is still mostly the acceleration of the first samples. The tilt covariance is kept
            // at least at the start's motion bound (fading over one time constant), so the
            // updates keep correcting the tilt, and the bias is not learnt from them (the
            // same samples would otherwise be read as a bias of tens of °/s).
            let start_len = self.p.acc_tau * T::c(START_WINDOWS);
            let start_floor = if self.start_motion_var > T::zero() && self.lpf_age_s < start_len {
                let fade = T::one() - self.lpf_age_s / start_len;
                self.start_motion_var * fade * fade
            } else {
                self.start_motion_var = T::zero();
                T::zero()
            };
            let beta = if start_floor > T::zero() {
                T::zero()
            } else {
                beta
            };
            self.propagate_deferred();
            self.update_tilt(&z, var, beta);
            for i in 0..2 {
                if self.cov[(i, i)] < start_floor {
                    self.cov[(i, i)] = start_floor;
                }
            }
        }

        // ---- magnetometer: heading only -----------------------------------------------------
        // The causal filter corrects the heading at most every CORRECTION_PERIOD_S too (its
        // ticks), over the time since the field it last used (`dt_mag`): the field's errors
        // (inhomogeneity, calibration residual, the magnetometer's own filtering) are far from
        // white at a few hundred Hz, and counting every sample as new information overweights
        // the field. The smoother's forward pass keeps every sample (its recursion is
        // unchanged).
        let mag =
            mag.filter(|_| self.full_heading_gain || !self.heading_initialised || heading_due);
        if let Some(raw) = mag {
            // The field was sampled `d` before the gyro: bring it to the gyro's time with the
            // body-frame kinematics of a fixed earth vector, ṁ = −ω × m.
            let wxm = omega.cross(&raw);
            let mag = raw - wxm * self.mag_delay;
            let dt_mag = at_most(at_least(T::c(s.t_s - self.t_last_mag), dt_r), T::one());
            self.t_last_mag = s.t_s;
            self.propagate_deferred();
            if !self.heading_initialised {
                if !mag_far {
                    self.align_heading(&mag);
                }
            } else {
                if self.full_heading_gain
                    && self.heading_reset_after_start
                    && !(self.start_motion_var > T::zero())
                {
                    // The start is over (see `for_smoothing`): the heading keeps its value,
                    // its variance goes back to the initial one, without correlations, and
                    // the smoother's chain starts again here.
                    self.heading_reset_after_start = false;
                    for j in 0..6 {
                        self.cov[(2, j)] = T::zero();
                        self.cov[(j, 2)] = T::zero();
                    }
                    self.cov[(2, 2)] = self.p.init_heading_var;
                    if let Some(r) = rec.as_deref_mut() {
                        r.starts_here = true;
                    }
                }
                if !self.update_heading(&mag, &wxm, omega_norm, dt_mag, settle, mag_far) {
                    flags.mag_disturbed = true;
                }
            }
        }

        flags.initialised = true;
        if tick {
            self.propagate_deferred();
        }
        self.flush();
        if self.cov_dirty {
            self.cov_dirty = false;
            self.sanitise_cov();
        }
        // (Only a correction or a gap can make the state not finite: the propagation of a
        // finite attitude by a finite, bounded rate over a bounded step stays finite.)
        if (self.rot_stale || gap) && !(all_finite(self.q.coords.as_slice()) && fin(&self.bias)) {
            // Numerically lost (should not happen): start again from the next sample.
            self.reset();
            return self.unchanged(flags_rejected(FilterFlags::default()), rec);
        }
        if let Some(r) = rec {
            self.record_now(r, false);
        }
        self.finish(s, flags)
    }

    /// A step that leaves the state unchanged: the previous estimate is reported with `flags`
    /// (and a step without transition is recorded).
    fn unchanged(
        &mut self,
        mut flags: FilterFlags,
        rec: Option<&mut StepRecord<T>>,
    ) -> FilterFlags {
        flags.initialised = self.initialised;
        if let Some(r) = rec {
            self.record_now(r, true);
            r.propagated = false;
            r.starts_here = false;
        }
        flags
    }

    /// Tilt from the accelerometer, heading from the magnetometer (if any).
    fn tilt_and_heading(
        &self,
        acc: &Vector3<T>,
        mag: Option<&Vector3<T>>,
    ) -> Option<(UnitQuaternion<T>, bool)> {
        let n = acc.norm();
        if !(n > T::c(0.05) * self.p.g && n < self.p.acc_outlier) {
            return None;
        }
        let a = acc / n;
        let q_tilt = UnitQuaternion::rotation_between(&a, &self.p.up)
            .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), T::pi()));
        let mut q = q_tilt;
        let mut heading = false;
        if let Some(m) = mag {
            let me = q_tilt * m;
            let h2 = me.x * me.x + me.y * me.y;
            if h2 > T::c(1e-4) * m.norm_squared() {
                let psi = T::atan2(me.y, me.x);
                let d = wrap_pi(self.p.psi_ref - psi);
                q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), d) * q_tilt;
                heading = true;
            }
        }
        Some((q, heading))
    }

    fn initialise(&mut self, s: &ImuSample<T>, mag: Option<&Vector3<T>>) -> bool {
        let Some((q, heading)) = self.tilt_and_heading(&s.acc, mag) else {
            return false;
        };
        self.q = q;
        self.rot_stale = true;
        self.bias = Vector3::zeros();
        self.cov = Mat6::zeros();
        self.deferred = DeferredTransition::new();
        self.cov_dirty = true;
        let lim = MAX_SCALE_ERROR;
        self.set_scale(Vector3::from(self.settings.gyro_scale_known).map(|v| {
            T::c(if v.is_finite() {
                v.clamp(-lim, lim)
            } else {
                0.0
            })
        }));
        self.cov_xs = SMatrix::zeros();
        self.cov_ss = Matrix3::identity() * self.p.scale_init_var;
        self.start_motion_var = self.start_tilt_var(s) - self.p.init_tilt_var;
        self.heading_reset_after_start = self.start_motion_var > T::zero();
        self.cov[(0, 0)] = self.p.init_tilt_var + self.start_motion_var;
        self.cov[(1, 1)] = self.cov[(0, 0)];
        self.cov[(2, 2)] = if heading {
            self.p.init_heading_var
        } else {
            T::pi() * T::pi()
        };
        for i in 3..6 {
            self.cov[(i, i)] = self.p.bias_init_var;
        }
        self.heading_initialised = heading;
        if heading {
            self.t_last_mag = s.t_s;
            if let Some(m) = mag {
                self.feed_mag_reference(m);
            }
        }
        self.f_lpf = self.q * s.acc;
        self.f_lpf1 = self.f_lpf;
        self.f_slow = self.f_lpf;
        self.lag_j = Matrix3::zeros();
        self.lag_js = Matrix3::zeros();
        self.lag_js1 = Matrix3::zeros();
        self.lag_j1 = Matrix3::zeros();
        self.lpf_age_s = T::zero();
        self.tilt_dt = T::zero();
        self.t_prev = s.t_s;
        self.time_since_init_s = T::zero();
        self.initialised = true;
        true
    }

    /// Variance of the initial tilt from one accelerometer sample: the settled 1-σ
    /// ([`EkfSettings::init_tilt_sigma_deg`]) at rest, more when the sensor moves. A sample
    /// taken in motion is gravity plus an unknown acceleration: its deviation from `g` bounds
    /// the tilt error (`asin(|‖a‖ − g| / g)`), and a turning sensor may accelerate
    /// perpendicular to gravity without changing the norm (≈ 0.1 s × the rate, capped at 45°).
    /// An honest covariance lets the first updates correct the tilt instead of mistaking the
    /// wrong start for a gyro bias; it is kept as a floor while the low-pass fills (see the
    /// accelerometer update in `step`).
    fn start_tilt_var(&self, s: &ImuSample<T>) -> T {
        let dev = ((s.acc.norm() - self.p.g).abs() / self.p.g).min(T::one());
        let motion =
            (dev.asin() + s.gyr.norm() * T::c(0.1)).min(T::c(core::f64::consts::FRAC_PI_4));
        self.p.init_tilt_var + motion * motion
    }

    fn reinitialise_attitude(&mut self, s: &ImuSample<T>, mag: Option<&Vector3<T>>) -> bool {
        let Some((q, heading)) = self.tilt_and_heading(&s.acc, mag) else {
            return false;
        };
        let keep_heading_var = self.cov[(2, 2)];
        self.q = q;
        self.rot_stale = true;
        for i in 0..3 {
            for j in 0..3 {
                self.cov_xs[(i, j)] = T::zero();
            }
            for j in 0..6 {
                self.cov[(i, j)] = T::zero();
                self.cov[(j, i)] = T::zero();
            }
        }
        self.start_motion_var = self.start_tilt_var(s) - self.p.init_tilt_var;
        self.heading_reset_after_start = self.start_motion_var > T::zero();
        self.cov[(0, 0)] = self.p.init_tilt_var + self.start_motion_var;
        self.cov[(1, 1)] = self.cov[(0, 0)];
        self.cov[(2, 2)] = if heading {
            self.p.init_heading_var
        } else {
            keep_heading_var.min(T::pi() * T::pi())
        };
        self.heading_initialised = heading || self.heading_initialised;
        self.f_lpf = self.q * s.acc;
        self.f_lpf1 = self.f_lpf;
        self.f_slow = self.f_lpf;
        self.lag_j = Matrix3::zeros();
        self.lag_js = Matrix3::zeros();
        self.lag_js1 = Matrix3::zeros();
        self.lag_j1 = Matrix3::zeros();
        self.lpf_age_s = T::zero();
        self.tilt_dt = T::zero();
        self.time_since_init_s = T::zero();
        true
    }

    fn feed_mag_reference(&mut self, m: &Vector3<T>) {
        let me = self.q * m;
        let n = m.norm();
        if n > T::zero() {
            let dip = asin_poly(-self.p.up_s * me.z / n);
            let p = self.p;
            self.mag_ref.classify(
                n,
                dip,
                T::zero(),
                T::zero(),
                p.mag_norm_th,
                p.mag_dip_th,
                p.mag_ref_tau,
                p.mag_new_time,
                p.mag_new_first_time,
                p.mag_new_min_gyr,
            );
        }
    }

    /// Rotates the attitude about the vertical so the field points to magnetic north.
    fn align_heading(&mut self, m: &Vector3<T>) {
        self.flush();
        let me = self.q * m;
        let h2 = me.x * me.x + me.y * me.y;
        if !(h2 > T::c(1e-4) * m.norm_squared()) {
            return;
        }
        let d = wrap_pi(self.p.psi_ref - T::atan2(me.y, me.x));
        let rz = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), d);
        self.q = rz * self.q;
        self.rot_stale = true;
        self.f_lpf = rz * self.f_lpf;
        self.f_lpf1 = rz * self.f_lpf1;
        self.f_slow = rz * self.f_slow;
        let rzm = rz.to_rotation_matrix().into_inner();
        self.lag_j = rzm * self.lag_j;
        self.lag_js = rzm * self.lag_js;
        self.lag_js1 = rzm * self.lag_js1;
        self.lag_j1 = rzm * self.lag_j1;
        for j in 0..6 {
            self.cov[(2, j)] = T::zero();
            self.cov[(j, 2)] = T::zero();
        }
        for j in 0..3 {
            self.cov_xs[(2, j)] = T::zero();
        }
        self.cov[(2, 2)] = self.p.init_heading_var;
        self.heading_initialised = true;
        self.m_lpf_ok = false;
        self.feed_mag_reference(m);
    }

    /// `P ← Φ P Φᵀ + Q` with `Φ = [[I, −M], [0, I]]`, `M = R Δt`, in 3×3 blocks
    /// `P = [[A, B], [Bᵀ, C]]`: `B' = B − M C`, `A ← A − M Bᵀ − B Mᵀ + M C Mᵀ + q_θ I`, which is
    /// `A − (M B'ᵀ + B Mᵀ) + q_θ I` (`M C Mᵀ = M (M C)ᵀ`, C symmetric: one symmetric product
    /// instead of three), `C ← C + q_b I` (written out on the column arrays, the symmetric
    /// blocks once). An associated function on `cov` (exactly symmetric: both triangles are
    /// read), so that the smoother rebuilds a step's predicted covariance from its
    /// [`StepRecord`] with the same operations, bit for bit.
    #[inline(always)]
    pub(crate) fn propagate_cov(cov: &mut Mat6<T>, m: &Matrix3<T>, q_theta: T, q_bias: T) {
        let p = &mut cov.data.0; // column-major: p[j][i] = P(i, j)
        let m = &m.data.0; // m[j][i] = M(i, j)
        // The old B: b[k][i] = B(i, k) = P(i, 3 + k).
        let b = [
            [p[3][0], p[3][1], p[3][2]],
            [p[4][0], p[4][1], p[4][2]],
            [p[5][0], p[5][1], p[5][2]],
        ];
        for j in 0..3 {
            for i in 0..3 {
                // (M C)(i, j) = Σ_k M(i, k) C(k, j) (the sums start at their first term, not
                // at zero: `0 + x` is an addition the compiler may not drop)
                let n = m[0][i] * p[3 + j][3] + m[1][i] * p[3 + j][4] + m[2][i] * p[3 + j][5];
                let v = b[j][i] - n;
                p[3 + j][i] = v;
                p[i][3 + j] = v;
            }
        }
        for i in 0..3 {
            for j in i..3 {
                // (M B'ᵀ + B Mᵀ)(i, j) = Σ_k M(i, k) B'(j, k) + B(i, k) M(j, k)
                let mut g = m[0][i] * p[3][j] + b[0][i] * m[0][j];
                for k in 1..3 {
                    g += m[k][i] * p[3 + k][j] + b[k][i] * m[k][j];
                }
                let mut a = p[j][i] - g;
                if i == j {
                    a += q_theta;
                }
                p[j][i] = a;
                p[i][j] = a;
            }
        }
        for i in 0..3 {
            p[3 + i][3 + i] += q_bias;
        }
    }

    /// Whether the gyro scale is estimated (causal filter only).
    #[inline(always)]
    fn scale_on(&self) -> bool {
        // (Its sign is observable only through the low-pass lag, so it needs the lag model.)
        self.p.scale_init_var > T::zero() && !self.full_heading_gain && self.settings.acc_lag_model
    }

    /// Sets the gyro scale estimate and the reciprocal the propagation divides by.
    fn set_scale(&mut self, scale: Vector3<T>) {
        self.scale = scale;
        self.scale_inv = scale.map(|v| T::one() / (T::one() + v));
    }

    /// Propagates the covariance over the pending transitions (see [`DeferredTransition`]).
    fn propagate_deferred(&mut self) {
        if self.deferred.any {
            let scale_on = self.scale_on();
            Self::apply_transition(
                &mut self.cov,
                &mut self.cov_xs,
                &self.cov_ss,
                &self.deferred,
                scale_on,
            );
            self.deferred.any = false;
            self.cov_dirty = true;
        }
    }

    /// `P ← Φ P Φᵀ + Q` for the composed transition `d` (nothing when none is pending).
    #[inline(always)]
    fn apply_transition(
        cov: &mut Mat6<T>,
        xs: &mut SMatrix<T, 6, 3>,
        ss: &Matrix3<T>,
        d: &DeferredTransition<T>,
        scale_on: bool,
    ) {
        if d.any {
            if scale_on {
                Self::propagate_cov_scale(cov, xs, ss, d);
            } else {
                Self::propagate_cov(cov, &d.m, d.q_theta, d.q_bias);
            }
        }
    }

    /// [`Self::propagate_cov`] with the scale states: `Φ = [[I, −G], [0, I]]` with `G = [M N]`
    /// (one step: `N = M diag(ω)`, `δθ̇ = −R (δb + ω∘δs)`; several: the sums) acting on the six
    /// states `[δb, δs]` the way `M` acts on `δb` alone. With `B̄ = [P_θb P_θs]` and `C̄` their
    /// covariance (`[[C, Y], [Yᵀ, Z]]`, `Y = P_bs`, `Z = P_ss`): `B̄' = B̄ − G C̄` (`B − M C −
    /// N Yᵀ` and `X − M Y − N Z`), `A ← A − (G B̄'ᵀ + B̄ Gᵀ) + q_θ I` (the same symmetric
    /// product as for the bias alone), `C ← C + q_b I`, `Z` unchanged.
    #[inline(always)]
    fn propagate_cov_scale(
        cov: &mut Mat6<T>,
        cov_xs: &mut SMatrix<T, 6, 3>,
        cov_ss: &Matrix3<T>,
        d: &DeferredTransition<T>,
    ) {
        let p = &mut cov.data.0; // p[j][i] = P(i, j)
        let xs = &mut cov_xs.data.0; // xs[k][i] = P(i, s_k): rows 0..3 X, 3..6 Y
        let z = &cov_ss.data.0; // z[k][l] = Z(l, k)
        let m = &d.m.data.0; // m[c][r] = M(r, c)
        let n = &d.n.data.0;
        // The old B and X: b[c][i] = B(i, c), x[k][i] = X(i, k).
        let b = [
            [p[3][0], p[3][1], p[3][2]],
            [p[4][0], p[4][1], p[4][2]],
            [p[5][0], p[5][1], p[5][2]],
        ];
        let x = [
            [xs[0][0], xs[0][1], xs[0][2]],
            [xs[1][0], xs[1][1], xs[1][2]],
            [xs[2][0], xs[2][1], xs[2][2]],
        ];
        for c in 0..3 {
            for i in 0..3 {
                // B'(i, c) = B(i, c) − Σ_e M(i, e) C(e, c) − Σ_e N(i, e) Y(c, e)
                let mut g = m[0][i] * p[3 + c][3] + n[0][i] * xs[0][3 + c];
                for e in 1..3 {
                    g += m[e][i] * p[3 + c][3 + e] + n[e][i] * xs[e][3 + c];
                }
                let v = b[c][i] - g;
                p[3 + c][i] = v;
                p[i][3 + c] = v;
            }
        }
        for k in 0..3 {
            for i in 0..3 {
                // X'(i, k) = X(i, k) − Σ_e M(i, e) Y(e, k) − Σ_e N(i, e) Z(e, k)
                let mut g = m[0][i] * xs[k][3] + n[0][i] * z[k][0];
                for e in 1..3 {
                    g += m[e][i] * xs[k][3 + e] + n[e][i] * z[k][e];
                }
                xs[k][i] = x[k][i] - g;
            }
        }
        for i in 0..3 {
            for j in i..3 {
                // (G B̄'ᵀ + B̄ Gᵀ)(i, j)
                let mut g = m[0][i] * p[3][j] + b[0][i] * m[0][j];
                for e in 1..3 {
                    g += m[e][i] * p[3 + e][j] + b[e][i] * m[e][j];
                }
                for k in 0..3 {
                    g += n[k][i] * xs[k][j] + x[k][i] * n[k][j];
                }
                let mut a = p[j][i] - g;
                if i == j {
                    a += d.q_theta;
                }
                p[j][i] = a;
                p[i][j] = a;
            }
        }
        for i in 0..3 {
            p[3 + i][3 + i] += d.q_bias;
        }
    }

    /// Adds a correction to the pending one (unless it is not finite).
    fn inject(&mut self, dx: &Vec6<T>) {
        // (Also after a scale correction alone: every update that changes `pending_s` injects.)
        self.pending_any = true;
        if all_finite(dx.as_slice()) {
            self.pending += dx;
        }
    }

    /// Applies the pending error-state correction to the nominal state (and the low-pass
    /// state).
    fn flush(&mut self) {
        if !self.pending_any {
            return;
        }
        self.pending_any = false;
        let ds = core::mem::replace(&mut self.pending_s, Vector3::zeros());
        if !ds.iter().all(|x| x.is_zero()) && all_finite(ds.as_slice()) {
            // A MEMS gyro's scale error is a few percent at most: beyond ±10 % the estimate
            // is held (it would be a model failure, not a scale).
            let lim = T::c(MAX_SCALE_ERROR);
            self.set_scale((self.scale + ds).map(|v| v.max(-lim).min(lim)));
        }
        let dx = core::mem::replace(&mut self.pending, Vec6::zeros());
        if dx.iter().all(|x| x.is_zero()) {
            return;
        }
        let dth = Vector3::new(dx[0], dx[1], dx[2]);
        let db = Vector3::new(dx[3], dx[4], dx[5]);
        let dq = exp_small(&dth);
        self.q = dq * self.q;
        self.q.renormalize_fast();
        self.rot_stale = true;
        self.m_lpf = rotate_small(&dth, &self.m_lpf);
        self.f_slow = rotate_small(&dth, &self.f_slow);
        // (The first stage of the low-pass exists only with two stages.)
        let two_stage = self.settings.acc_lpf_order >= 2;
        if self.settings.acc_lag_model {
            // The stored samples would have been rotated with the corrected bias: their lag
            // `J δb` shrinks with the bias error as if they had been integrated with the new
            // bias (keeps the measurement model `δθ + J δb` exact for a constant bias).
            self.f_lpf = rotate_small(&(dth + self.lag_j * db + self.lag_js * ds), &self.f_lpf);
            if two_stage {
                self.f_lpf1 =
                    rotate_small(&(dth + self.lag_j1 * db + self.lag_js1 * ds), &self.f_lpf1);
            }
        } else {
            self.f_lpf = rotate_small(&dth, &self.f_lpf);
            if two_stage {
                self.f_lpf1 = rotate_small(&dth, &self.f_lpf1);
            }
        }
        self.bias += db;
    }

    /// Tilt update from the horizontal components `r` of the filtered gravity direction:
    /// `r = [−s ε_y, s ε_x] + v` with `ε = δθ + J δb` (the lag model, `J = 0` when it is off)
    /// and `s` the sign of the earth z axis pointing up. `beta` scales the gain on the bias
    /// (1: optimal); the Joseph form `P ← (I − KH) P (I − KH)ᵀ + K R Kᵀ` keeps the covariance
    /// right for any gain. `var` is the per-sample variance of each component.
    ///
    /// With `U = P Hᵀ`, `S = H U + R = L Lᵀ` (Cholesky) and `W = U L⁻ᵀ`, the optimal update is
    /// `P ← P − W Wᵀ`, `δx = W L⁻¹ r` (G. J. Bierman, *Factorization Methods for Discrete
    /// Sequential Estimation*, 1977, Ch. II): each element of `W Wᵀ` is the same two products
    /// whichever triangle it is in, so the whole matrix is updated column by column (the
    /// compiler vectorises the columns) and stays exactly symmetric.
    fn update_tilt(&mut self, r: &Vector2<T>, var: T, beta: T) {
        let s = self.p.up_s;
        let j = &self.lag_j.data.0; // j[c][r] = J(r, c)
        let p = &self.cov.data.0; // p[c][r] = P(r, c)
        // H = [[0, −s, 0, −s J₁ᵀ], [s, 0, 0, s J₀ᵀ]] (J₀, J₁ the rows of the lag matrix);
        // U = P Hᵀ from the columns of P, S = H U + R.
        let (a0, a1, a2) = (j[0][1], j[1][1], j[2][1]);
        let (b0, b1, b2) = (j[0][0], j[1][0], j[2][0]);
        let mut u0 = [T::zero(); 6];
        let mut u1 = [T::zero(); 6];
        for i in 0..6 {
            u0[i] = -s * (p[1][i] + p[3][i] * a0 + p[4][i] * a1 + p[5][i] * a2);
            u1[i] = s * (p[0][i] + p[3][i] * b0 + p[4][i] * b1 + p[5][i] * b2);
        }
        let h_dot = |v: &[T; 6]| {
            (
                -s * (v[1] + a0 * v[3] + a1 * v[4] + a2 * v[5]),
                s * (v[0] + b0 * v[3] + b1 * v[4] + b2 * v[5]),
            )
        };
        // With the scale estimate: H_s = [−s Js₁ᵀ; s Js₀ᵀ] (the lag of the scale error, as J
        // for the bias). U_x gains P_xs H_sᵀ; the scale rows U_s = P_sx H_xᵀ + P_ss H_sᵀ.
        let scale_on = self.scale_on();
        let js = &self.lag_js.data.0;
        let (c0, c1, c2) = (js[0][1], js[1][1], js[2][1]);
        let (d0, d1, d2) = (js[0][0], js[1][0], js[2][0]);
        let hs_dot = |v: &[T; 3]| {
            (
                -s * (c0 * v[0] + c1 * v[1] + c2 * v[2]),
                s * (d0 * v[0] + d1 * v[1] + d2 * v[2]),
            )
        };
        let mut us0 = [T::zero(); 3];
        let mut us1 = [T::zero(); 3];
        if scale_on {
            let xs = &self.cov_xs.data.0; // xs[k][i] = P(i, s_k)
            let z = &self.cov_ss.data.0;
            for i in 0..6 {
                let (x0, x1) = hs_dot(&[xs[0][i], xs[1][i], xs[2][i]]);
                u0[i] += x0;
                u1[i] += x1;
            }
            for k in 0..3 {
                let (x0, x1) = h_dot(&xs[k]);
                let (y0, y1) = hs_dot(&z[k]);
                us0[k] = x0 + y0;
                us1[k] = x1 + y1;
            }
        }
        let (mut s00, mut s01) = h_dot(&u0);
        let (_, mut s11) = h_dot(&u1);
        if scale_on {
            let (a, b) = hs_dot(&us0);
            let (_, c) = hs_dot(&us1);
            s00 += a;
            s01 += b;
            s11 += c;
        }
        let (s00, s11) = (s00 + var, s11 + var);
        if !(s00 > T::zero()) {
            return;
        }
        let l00 = s00.sqrt();
        let l10 = s01 / l00;
        let d11 = s11 - l10 * l10;
        if !(d11 > T::zero()) {
            return;
        }
        let (i00, i11) = (T::one() / l00, T::one() / d11.sqrt());
        let pend: [T; 6] = self.pending.into();
        let (mut hp0, mut hp1) = h_dot(&pend);
        if scale_on {
            let ps: [T; 3] = self.pending_s.into();
            let (a, b) = hs_dot(&ps);
            hp0 += a;
            hp1 += b;
        }
        // e = L⁻¹ (r − H δx_pending); W = U L⁻ᵀ: w₀ = u₀ / l₀₀, w₁ = (u₁ − l₁₀ w₀) / l₁₁.
        let e0 = (r.x - hp0) * i00;
        let e1 = (r.y - hp1 - l10 * e0) * i11;
        let mut w0 = [T::zero(); 6];
        let mut w1 = [T::zero(); 6];
        let mut dx = Vec6::zeros();
        for i in 0..6 {
            w0[i] = u0[i] * i00;
            w1[i] = (u1[i] - l10 * w0[i]) * i11;
            dx[i] = w0[i] * e0 + w1[i] * e1;
        }
        if scale_on {
            let mut ws0 = [T::zero(); 3];
            let mut ws1 = [T::zero(); 3];
            for k in 0..3 {
                ws0[k] = us0[k] * i00;
                ws1[k] = (us1[k] - l10 * ws0[k]) * i11;
                self.pending_s[k] += ws0[k] * e0 + ws1[k] * e1;
            }
            let xs = &mut self.cov_xs.data.0;
            let z = &mut self.cov_ss.data.0;
            for k in 0..3 {
                for i in 0..6 {
                    xs[k][i] -= w0[i] * ws0[k] + w1[i] * ws1[k];
                }
                for l in 0..3 {
                    z[k][l] -= ws0[l] * ws0[k] + ws1[l] * ws1[k];
                }
            }
        }
        let p = &mut self.cov.data.0;
        if beta == T::one() {
            for c in 0..6 {
                let (x0, x1) = (w0[c], w1[c]);
                for rr in 0..6 {
                    p[c][rr] -= w0[rr] * x0 + w1[rr] * x1;
                }
            }
        } else {
            // The bias rows of K = U S⁻¹ scaled by beta: for that gain K' = D K,
            // D = diag(1, 1, 1, β, β, β), the Joseph form P − K'Uᵀ − UK'ᵀ + K'SK'ᵀ is
            // P − (DA + AD − DAD) with A = W Wᵀ: every element loses A, the bias–bias block
            // β(2 − β) A.
            let cbb = beta * (T::c(2.0) - beta);
            for c in 0..6 {
                let (x0, x1) = (w0[c], w1[c]);
                for rr in 0..3 {
                    p[c][rr] -= w0[rr] * x0 + w1[rr] * x1;
                }
                // (The bias–bias block: the same product scaled, `a·b = b·a` keeps it
                // symmetric.)
                let f = if c >= 3 { cbb } else { T::one() };
                for rr in 3..6 {
                    p[c][rr] -= (w0[rr] * x0 + w1[rr] * x1) * f;
                }
            }
            for d in &mut dx.as_mut_slice()[3..] {
                *d *= beta;
            }
        }
        self.inject(&dx);
    }

    /// At rest the gyro reading minus the bias estimate, `r`, measures the bias error:
    /// `H = [0 I]`, `S = P[3.., 3..] + var I`, `P ← P − P Hᵀ S⁻¹ H P`. The noise `var I` is
    /// diagonal, so the three components are processed one after the other as scalar updates
    /// (the same posterior as the stacked update, G. J. Bierman, *Factorization Methods for
    /// Discrete Sequential Estimation*, 1977, Ch. II; each residual corrected by the pending
    /// correction and by the components already processed): about half the arithmetic of the
    /// stacked form.
    fn update_bias_at_rest(&mut self, r: &Vector3<T>, var: T) {
        let mut dx = [T::zero(); 6];
        self.rest_component::<3>(r.x, var, &mut dx);
        self.rest_component::<4>(r.y, var, &mut dx);
        self.rest_component::<5>(r.z, var, &mut dx);
        self.inject(&Vec6::from(dx));
    }

    /// One component of [`Self::update_bias_at_rest`], of error state `C`: `v = P[.., C]`,
    /// `s = v[C] + var`, `w = v / √s`, `P ← P − w wᵀ` (each element the same product whichever
    /// triangle it is in: the matrix stays exactly symmetric, and whole columns are updated,
    /// which the compiler vectorises), `δx += w (r − δx[C]) / √s`.
    #[inline(always)]
    fn rest_component<const C: usize>(&mut self, r: T, var: T, dx: &mut [T; 6]) {
        let scale_on = self.scale_on();
        let p = &mut self.cov.data.0; // column-major: p[j][i] = P(i, j)
        let s = p[C][C] + var;
        if !(s > T::zero()) {
            return;
        }
        let is = T::one() / s.sqrt();
        let e = (r - self.pending[C] - dx[C]) * is;
        let mut w = p[C];
        for i in 0..6 {
            w[i] *= is;
            dx[i] += w[i] * e;
        }
        if scale_on {
            let xs = &mut self.cov_xs.data.0; // xs[k][i] = P(i, s_k)
            let z = &mut self.cov_ss.data.0;
            let ws = [xs[0][C] * is, xs[1][C] * is, xs[2][C] * is];
            for k in 0..3 {
                self.pending_s[k] += ws[k] * e;
                for i in 0..6 {
                    xs[k][i] -= w[i] * ws[k];
                }
                for l in 0..3 {
                    z[k][l] -= ws[l] * ws[k];
                }
            }
        }
        for (col, &x) in p.iter_mut().zip(w.iter()) {
            for (pi, &wi) in col.iter_mut().zip(w.iter()) {
                *pi -= wi * x;
            }
        }
    }

    /// Heading update from the magnetometer. Returns false when the field was judged disturbed
    /// and the update skipped.
    /// `wxm` is `ω × m` of the raw field (for the online delay estimate).
    fn update_heading(
        &mut self,
        m: &Vector3<T>,
        wxm: &Vector3<T>,
        omega_norm: T,
        dt_mag: T,
        settle: T,
        far: bool,
    ) -> bool {
        let p = self.p;
        let me = self.q * m;
        let n = m.norm();
        if !(n > T::zero()) {
            return true;
        }
        let dip = asin_poly(-p.up_s * me.z / n);
        let verdict = self.mag_ref.classify(
            n,
            dip,
            omega_norm,
            dt_mag,
            p.mag_norm_th,
            p.mag_dip_th,
            p.mag_ref_tau,
            p.mag_new_time,
            p.mag_new_first_time,
            p.mag_new_min_gyr,
        );
        if far && verdict != MagVerdict::NewReference {
            // (A persistent field beyond the glitch bound: the detector's, not the heading's,
            // until the detector takes it as the new reference.)
            self.mag_innov_reject_s = T::zero();
            return false;
        }
        let mut var = p.mag_var_density / dt_mag * settle;
        let mut fresh = false;
        if verdict == MagVerdict::Disturbed {
            // The innovation-gate recovery needs a field that stays homogeneous throughout.
            self.mag_innov_reject_s = T::zero();
            self.mag_reject_s += dt_mag;
            // (In the start window every field is used: EkfSettings::mag_start_window_s.)
            if !(self.time_since_init_s < p.mag_start_window) {
                if self.mag_reject_s < p.mag_max_reject {
                    return false;
                }
                var *= p.mag_reject_factor2;
            }
        } else {
            self.mag_reject_s = T::zero();
            if verdict == MagVerdict::NewReference {
                // The field's low-pass holds the old field: the jump to the new one is no
                // wander of this field (it would inflate the heading noise and hide the
                // heading error from the innovation gate and its recovery). If the heading
                // disagrees with the new field, the gate below starts the recovery at once and
                // drops the wander measured on the old field.
                self.m_lpf_ok = false;
                fresh = true;
            }
        }
        let h2 = me.x * me.x + me.y * me.y;
        // (The field's low-pass coefficient, for its strapdown low-pass and the innovation's.)
        let a_lp = at_most(dt_mag * p.inv_acc_tau, T::one());
        // Consistency of the field heading with the gyro, as for the accelerometer: the field
        // is low-passed in the strapdown frame (corrections rotate it with the attitude), so
        // with a homogeneous field the two agree whatever the heading error; the wander of the
        // instantaneous heading about the low-passed one (inhomogeneity, calibration residual,
        // delay, gyro error) raises the heading noise density
        // (`EkfSettings::mag_consistency_gain`).
        if self.m_lpf_ok {
            self.m_lpf += (me - self.m_lpf) * a_lp;
        } else {
            self.m_lpf = me;
            self.m_lpf_ok = true;
        }
        let hl2 = self.m_lpf.x * self.m_lpf.x + self.m_lpf.y * self.m_lpf.y;
        if h2 > T::c(1e-2) * n * n && hl2 > T::zero() {
            // The angle between the two horizontal projections, from their cross and dot
            // products (not sin²: a field that turns with the sensor must count fully).
            let cr = me.x * self.m_lpf.y - me.y * self.m_lpf.x;
            let dot = me.x * self.m_lpf.x + me.y * self.m_lpf.y;
            let w = abs_angle(cr, dot);
            let w2 = w * w;
            let a = (dt_mag * p.acc_cons_rate).min(T::one());
            self.mag_wander_var += (w2 - self.mag_wander_var) * a;
        }
        // (The field's own noise, without the wander: see the recovery at a new reference.)
        let var_own = var;
        var += p.mag_cons_gain * self.mag_wander_var / dt_mag * settle;
        if !(h2 > T::c(1e-2) * n * n) {
            // Field almost vertical: no heading information.
            return true;
        }
        // atan2(m_y, m_x) − ψ_ref wrapped to (−π, π]: the angle of the field rotated by −ψ_ref.
        let (cr, sr) = p.psi_cs;
        let r = atan2_small(me.y * cr - me.x * sr, me.x * cr + me.y * sr);
        let h = Vec6::new(
            me.x * me.z / h2,
            me.y * me.z / h2,
            -T::one(),
            T::zero(),
            T::zero(),
            T::zero(),
        );
        // `h · x` written out for the zeros and the −1 of `h` (the same sums as the full dot
        // product: adding `0 · x` or multiplying by −1 is exact).
        let h_dot = |x: &Vec6<T>| h[0] * x[0] + h[1] * x[1] - x[2];
        let r = r - h_dot(&self.pending);
        let v = cov_times_heading_h(&self.cov, h[0], h[1]);
        let mut s = h_dot(&v) + var;
        // A new reference after a disturbance: the heading may be anything by now. An
        // innovation beyond the gate of the heading's own uncertainty and the field's own
        // noise (the wander was measured on the old field) starts the recovery at once.
        let gate_s = if fresh { s - var + var_own } else { s };
        if r * r > p.mag_gate2 * gate_s && !self.mag_innov_recovering {
            self.mag_innov_reject_s += dt_mag;
            if self.mag_innov_reject_s < p.mag_innov_max_reject && !fresh {
                return false;
            }
            // The field looked homogeneous (norm, dip) for the whole time but disagreed with
            // the heading: the heading drifted. Open the gate until the innovation is small
            // again, and widen the heading variance to the initial one (not to the innovation:
            // a snap onto a field that is disturbed after all would be worse than a drift).
            self.mag_innov_recovering = true;
            self.mag_innov_reject_s = T::zero();
            if self.cov[(2, 2)] < p.init_heading_var {
                let f = (p.init_heading_var / self.cov[(2, 2)]).sqrt();
                for j in 0..6 {
                    self.cov[(2, j)] *= f;
                    self.cov[(j, 2)] *= f;
                }
                for j in 0..3 {
                    self.cov_xs[(2, j)] *= f;
                }
            }
            let var = if fresh {
                // (The wander measured on the old field is not this one's.)
                self.mag_wander_var = T::zero();
                var_own
            } else {
                var
            };
            let v2 = cov_times_heading_h(&self.cov, h[0], h[1]);
            return self.apply_heading(&v2, h_dot(&v2) + var, r, (h[0], h[1]));
        } else if r * r <= p.mag_gate2 * gate_s {
            self.mag_innov_reject_s = T::zero();
            self.mag_innov_recovering = false;
            // The delay is learnt from an undisturbed field once the heading has had one
            // window to settle (a start inside a disturbance would teach it the disturbance).
            if self.mag_reject_s == T::zero() && self.time_since_init_s >= p.mag_delay_window {
                self.learn_mag_delay(&me, wxm, h2, r, s, dt_mag);
            }
        }
        if !(s > T::zero()) {
            s = var;
        }
        // The deflection the filter cannot see (see `deflection_var`): the innovation's
        // persistent part, from accepted updates only (a recovery's jump is the heading's
        // error, not the field's).
        // (`dt_mag` ≤ 1 s and the window ≥ 1 s: the coefficient needs no bound. `r` is finite:
        // the field passed the finiteness test, the state and the pending correction are
        // finite, and a NaN here would only fall back to the fixed floor.)
        self.innov_lpf += (r - self.innov_lpf) * a_lp;
        let b = dt_mag * p.inv_floor_window;
        self.deflection_var += (self.innov_lpf * self.innov_lpf - self.deflection_var) * b;
        self.apply_heading(&v, s, r, (h[0], h[1]))
    }

    /// Online estimate of the magnetometer's delay behind the gyro from an accepted heading
    /// innovation `r` (variance `s`) of the compensated field `me` (earth frame, horizontal
    /// norm² `h2`). With the true delay `d` and the estimate `d̂`, `r = e_ψ − (d − d̂)·g`,
    /// `g = ∂ψ/∂d` the heading change of the field along `−ω × m`: a scalar Kalman filter of
    /// `d` (prior σ [`MAG_DELAY_PRIOR_S`], a random walk that regains the prior over
    /// [`EkfSettings::mag_delay_window_s`]) on these innovations. It learns fast when the
    /// rotation rate changes a lot and holds at rest (`g = 0`); a steady rotation makes the
    /// delay a constant heading offset, which the heading state absorbs. The innovation is
    /// clipped at 3 σ (a Huber step), so that a disturbance the detector missed moves the
    /// estimate little.
    fn learn_mag_delay(&mut self, me: &Vector3<T>, wxm: &Vector3<T>, h2: T, r: T, s: T, dt_mag: T) {
        if !self.settings.mag_delay_s.is_nan() || !(s > T::zero()) {
            return;
        }
        let dme = self.q * (-wxm);
        let g = (me.x * dme.y - me.y * dme.x) / h2;
        let prior = T::c(MAG_DELAY_PRIOR_S * MAG_DELAY_PRIOR_S);
        let pd = self.mag_delay_var;
        let k = pd * g / (g * g * pd + s);
        let sd = T::c(3.0) * s.sqrt();
        let r = r.max(-sd).min(sd);
        if k.is_finite() {
            self.mag_delay = (self.mag_delay - k * r)
                .max(self.p.mag_delay_min)
                .min(self.p.mag_delay_max);
            self.mag_delay_var = ((T::one() - k * g) * pd).max(T::zero());
        }
        self.mag_delay_var =
            (self.mag_delay_var + prior * dt_mag / self.p.mag_delay_window).min(prior);
    }

    /// Rank-one heading update with `v = P h`. Causal filter: the gain projected on the heading
    /// component, `K = k e₂`, Joseph form `P ← P − K vᵀ − v Kᵀ + S K Kᵀ`. Smoother's forward
    /// pass ([`Self::for_smoothing`]): the Kalman gain `K = v / S`, `P ← P − v vᵀ / S`.
    fn apply_heading(&mut self, v: &Vec6<T>, s: T, r: T, h01: (T, T)) -> bool {
        if !(s > T::zero()) {
            return true;
        }
        let mut dx = Vec6::zeros();
        // During a start in motion (the tilt variance held at a floor) the smoother's pass
        // keeps the heading-only gain too (see `for_smoothing`).
        if self.full_heading_gain && !(self.start_motion_var > T::zero()) {
            let inv = T::one() / s;
            let p = &mut self.cov.data.0; // column-major: p[j][i] = P(i, j)
            for j in 0..6 {
                for i in 0..=j {
                    let x = p[j][i] - v[i] * v[j] * inv;
                    p[j][i] = x;
                    p[i][j] = x;
                }
            }
            for i in 0..6 {
                dx[i] = v[i] * inv * r;
            }
        } else {
            // Row and column 2 lose the same `k v[j]` (computed once, written to both
            // triangles); the diagonal element loses it twice and gains `S k²`.
            let k2 = v[2] / s;
            let p = &mut self.cov.data.0; // column-major: p[j][i] = P(i, j)
            for j in [0, 1, 3, 4, 5] {
                let x = p[j][2] - k2 * v[j];
                p[j][2] = x;
                p[2][j] = x;
            }
            let d = k2 * v[2];
            p[2][2] = p[2][2] - d - d + s * k2 * k2;
            dx[2] = k2 * r;
            if self.scale_on() {
                // K = k e₂, K_s = 0: row 2 of P_xs loses k (h · P_xs), P_ss unchanged.
                for j in 0..3 {
                    let hp = h01.0 * self.cov_xs[(0, j)] + h01.1 * self.cov_xs[(1, j)]
                        - self.cov_xs[(2, j)];
                    self.cov_xs[(2, j)] -= k2 * hp;
                }
            }
        }
        self.inject(&dx);
        true
    }

    /// Keeps the covariance's diagonal positive and bounded. (Every update writes both
    /// triangles from one value, so the matrix stays exactly symmetric.)
    fn sanitise_cov(&mut self) {
        let eps = T::c(1e-14);
        let cap = T::pi() * T::pi();
        if self.scale_on() {
            // The scale variances stay positive and within their prior (they only shrink).
            let z = &mut self.cov_ss.data.0;
            let prior = self.p.scale_init_var;
            let lo = eps * prior;
            for (i, col) in z.iter_mut().enumerate() {
                // (Comparisons rather than `min`: NaN is already replaced by `lo`.)
                let d = col[i];
                let d = if d > lo { d } else { lo };
                col[i] = if d < prior { d } else { prior };
            }
        }
        let p = &mut self.cov.data.0;
        for (i, col) in p.iter_mut().enumerate() {
            // Branch-free: NaN or at most eps becomes eps.
            let d = col[i];
            col[i] = if d > eps { d } else { eps };
        }
        if p[0][0] <= cap && p[1][1] <= cap && p[2][2] <= cap {
            return;
        }
        for i in 0..3 {
            let d = self.cov[(i, i)];
            if d > cap {
                // Congruence with a diagonal scaling keeps the matrix positive definite.
                let f = (cap / d).sqrt();
                for j in 0..6 {
                    self.cov[(i, j)] *= f;
                    self.cov[(j, i)] *= f;
                }
                for j in 0..3 {
                    self.cov_xs[(i, j)] *= f;
                }
            }
        }
    }

    /// Ends a step that changed the state: `R(q)` for the next transition and the output (if
    /// the attitude changed after it was last computed, `rot_stale`), and the sample the
    /// estimate is built from ([`Self::report`]).
    fn finish(&mut self, s: &ImuSample<T>, flags: FilterFlags) -> FilterFlags {
        if self.rot_stale {
            self.rot = self.q.to_rotation_matrix().into_inner();
            self.rot_stale = false;
        }
        self.last_acc = Some(s.acc);
        flags
    }

    /// The estimate of the current state (`rot` set by `finish`) for a sample of specific
    /// force `acc`.
    fn estimate(&self, acc: &Vector3<T>, flags: FilterFlags) -> Estimate<T> {
        let rot = self.rot;
        let lin_earth = rot * acc - self.p.g_up;
        // Rᵀ(R a − g u) = a − g Rᵀu, and Rᵀu is the earth z row of R times the sign of up.
        let gs = self.p.g_s;
        let lin_body = acc - Vector3::new(rot[(2, 0)], rot[(2, 1)], rot[(2, 2)]) * gs;
        // (Between two propagations: plus the gyro noise since the last, see
        // `DeferredTransition`.)
        let q = if self.deferred.any {
            self.deferred.q_theta
        } else {
            T::zero()
        };
        // The heading floor: the fixed one, or the deflection spread the field showed here.
        let floor_h = if self.deflection_var > self.p.floor_heading_var {
            self.deflection_var
        } else {
            self.p.floor_heading_var
        };
        let reported = reported_att_cov(&self.cov, self.p.floor_tilt_var + q, floor_h + q);
        Estimate {
            q: self.q,
            frame: self.settings.frame,
            sigma_rpy: Some(sigma_rpy(&rot, &reported)),
            sigma_tilt_heading: Some(sigma_tilt_heading(&reported)),
            gyro_bias: Some(self.bias),
            lin_acc_body: lin_body,
            lin_acc_earth: lin_earth,
            flags,
        }
    }
}

/// The lower triangle of `src` into `dst`, value by value: short copies the compiler writes
/// out (a whole matrix, 288 bytes in f64, would be a call of `memcpy`, which costs about
/// twice the instructions).
#[inline(always)]
fn copy_cov<T: Real>(dst: &mut SymMat6<T>, src: &Mat6<T>) {
    *dst = SymMat6::from_lower(src);
}

/// `P h` for the heading Jacobian `h = [h₀, h₁, −1, 0, 0, 0]`.
#[inline]
fn cov_times_heading_h<T: Real>(cov: &Mat6<T>, h0: T, h1: T) -> Vec6<T> {
    let p = &cov.data.0;
    let mut v = Vec6::zeros();
    for i in 0..6 {
        v[i] = h0 * p[0][i] + h1 * p[1][i] - p[2][i];
    }
    v
}

fn flags_rejected(mut f: FilterFlags) -> FilterFlags {
    f.sample_rejected = true;
    f
}

/// The reported-covariance floors of the settings, rad²: (tilt variance per horizontal axis,
/// heading variance) from [`EkfSettings::tilt_sigma_floor_deg`] (split over the two axes) and
/// [`EkfSettings::heading_sigma_floor_deg`].
pub(crate) fn floors(s: &EkfSettings) -> (f64, f64) {
    let d2r = core::f64::consts::PI / 180.0;
    let t = s.tilt_sigma_floor_deg * d2r;
    let h = s.heading_sigma_floor_deg * d2r;
    (0.5 * t * t, h * h)
}

/// The attitude covariance the filter reports: its own (the earth-frame `δθ` block), plus the
/// floors of the errors it cannot observe ([`floors`]). Only the output uses it; the gains use
/// the filter's own.
pub(crate) fn reported_att_cov<T: Real>(cov: &Mat6<T>, tilt_var: T, heading_var: T) -> Matrix3<T> {
    let mut c: Matrix3<T> = cov.fixed_view::<3, 3>(0, 0).into_owned();
    c[(0, 0)] += tilt_var;
    c[(1, 1)] += tilt_var;
    c[(2, 2)] += heading_var;
    c
}

/// 1-σ of the inclination `√(P_xx + P_yy)` and of the heading `√P_zz` from the earth-frame
/// attitude covariance (see [`Estimate::sigma_tilt_heading`]).
pub(crate) fn sigma_tilt_heading<T: Real>(cov: &Matrix3<T>) -> Vector2<T> {
    Vector2::new(
        (cov[(0, 0)] + cov[(1, 1)]).max(T::zero()).sqrt(),
        cov[(2, 2)].max(T::zero()).sqrt(),
    )
}

/// 1-σ of roll, pitch and yaw from the earth-frame attitude covariance. With Z-Y-X angles,
/// `δθ = δφ R_z R_y e_x + δϑ R_z e_y + δψ e_z`; rotating by −ψ gives
/// `δφ = (cψ δθ_x + sψ δθ_y)/cϑ`, `δϑ = −sψ δθ_x + cψ δθ_y`, `δψ = δθ_z + tϑ (cψ δθ_x + sψ δθ_y)`
/// (no trigonometric call: `cϑ cψ = R₀₀`, `cϑ sψ = R₁₀`, `sϑ = −R₂₀`). Near ±90° pitch, where
/// roll and yaw are not separable, the earth-frame σ are returned.
pub(crate) fn sigma_rpy<T: Real>(rot: &Matrix3<T>, cov: &Matrix3<T>) -> Vector3<T> {
    // cos²ϑ, and the products with its reciprocal (no square root for cos ϑ itself):
    // `cψ/cϑ = R₀₀/cos²ϑ`, `tϑ cψ = −R₂₀ R₀₀/cos²ϑ`, and the pitch's `(−sψ, cψ)` is
    // `(−R₁₀, R₀₀)/cos ϑ` (its quadratic form divided by cos²ϑ).
    let c2 = rot[(0, 0)] * rot[(0, 0)] + rot[(1, 0)] * rot[(1, 0)];
    let (c00, c01, c02, c11, c12, c22) = (
        cov[(0, 0)],
        cov[(0, 1)],
        cov[(0, 2)],
        cov[(1, 1)],
        cov[(1, 2)],
        cov[(2, 2)],
    );
    // rᵀ C r for r = (a, b, 0), C symmetric.
    let c01x2 = c01 + c01;
    let var2 = |a: T, b: T| a * (a * c00 + b * c01x2) + b * b * c11;
    if c2 < T::c(1e-6) {
        return Vector3::new(c00, c11, c22).map(|d| d.max(T::zero()).sqrt());
    }
    let inv2 = T::one() / c2;
    let (r00, r10) = (rot[(0, 0)] * inv2, rot[(1, 0)] * inv2);
    let (ya, yb) = (-rot[(2, 0)] * r00, -rot[(2, 0)] * r10);
    let vyaw = var2(ya, yb) + c22 + (ya * c02 + yb * c12) * T::c(2.0);
    Vector3::new(
        var2(r00, r10).max(T::zero()).sqrt(),
        (var2(-rot[(1, 0)], rot[(0, 0)]) * inv2)
            .max(T::zero())
            .sqrt(),
        vyaw.max(T::zero()).sqrt(),
    )
}

impl<T: Real> OrientationFilter<T> for Ekf<T> {
    fn name(&self) -> &'static str {
        "ekf"
    }

    fn frame(&self) -> EarthFrame {
        self.settings.frame
    }

    fn update(&mut self, sample: &ImuSample<T>) -> Estimate<T> {
        let flags = self.step(sample, None);
        self.report(flags)
    }

    fn reset(&mut self) {
        let full = self.full_heading_gain;
        *self = Self::new(self.settings);
        self.full_heading_gain = full;
    }
}

impl<T: Real> Default for Ekf<T> {
    fn default() -> Self {
        Self::new(EkfSettings::default())
    }
}

#[cfg(test)]
pub(crate) mod tests;
