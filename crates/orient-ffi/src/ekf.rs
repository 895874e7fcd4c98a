//! The orientation EKF (`orient_filters::ekf::Ekf`) in caller memory, `f64` and `f32`.
//!
//! ```c
//! OrientEkfSettings s;
//! orient_ekf_settings_default(ORIENT_FRAME_NED, &s);
//! static _Alignas(ORIENT_MEM_ALIGN) unsigned char mem[ORIENT_EKF_F32_MEM_MAX];
//! if (orient_ekf_f32_init(mem, sizeof mem, &s) != ORIENT_STATUS_OK) { /* … */ }
//! OrientSampleF32 x = { t, {gx, gy, gz}, {ax, ay, az}, {mx, my, mz}, NAN };
//! OrientEstimateF32 e;
//! orient_ekf_f32_update(mem, &x, &e);     /* e.q_wxyz, e.euler_deg, e.sigma_rpy_deg, … */
//! ```
//!
//! The time step of each update is the difference of the samples' `t_s` (as
//! `OrientationFilter::update` in orient-core); the first sample initialises the attitude from
//! the accelerometer (and magnetometer).

use crate::{OrientStatus, frame_code, frame_from_code, guard, slot_init, slot_mut, slot_ref};
use core::ffi::c_void;
use orient_core::attitude::{Euler, quat_to_wxyz};
use orient_core::filter::{Estimate, FilterFlags, OrientationFilter};
use orient_core::{ImuSample, Real, Vector3};
use orient_filters::ekf::{Ekf, EkfSettings};

/// Settings of the EKF in physical units; the field names, units and defaults are those of the
/// Rust `EkfSettings` (its documentation explains each). Fill with
/// [`orient_ekf_settings_default`], then change fields.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
#[allow(missing_docs)]
pub struct OrientEkfSettings {
    /// Earth frame of the output, `ORIENT_FRAME_*`.
    pub frame: u32,
    /// Use the magnetometer (9D) when non-zero, else 6D.
    pub use_mag: u8,
    /// Model the accelerometer low-pass lag when non-zero.
    pub acc_lag_model: u8,
    /// Accelerometer low-pass order, 1 or 2.
    pub acc_lpf_order: u8,
    pub gravity_m_s2: f64,
    pub gyro_noise_dps_rt_hz: f64,
    pub gyro_bias_rw_dps_rt_s: f64,
    pub gyro_scale_noise_rt_s: f64,
    /// 1-σ of the gyro scale-factor errors at start (0: no online scale estimate).
    pub gyro_scale_init: f64,
    pub bias_motion_rate_dps: f64,
    pub gyro_bias_init_dps: f64,
    pub gyro_range_dps: f64,
    pub gyro_saturation_excess: f64,
    pub acc_lpf_tau_s: f64,
    pub acc_noise_deg_rt_hz: f64,
    pub acc_outlier_g: f64,
    pub acc_consistency_window_s: f64,
    pub acc_consistency_gain: f64,
    pub acc_adapt_scale_g: f64,
    pub acc_gate_g: f64,
    pub acc_max_reject_s: f64,
    pub aid_max_interval_s: f64,
    pub aid_timeout_s: f64,
    pub mag_consistency_gain: f64,
    pub mag_heading_noise_deg_rt_hz: f64,
    /// Magnetometer delay behind the gyro, s; NaN (the default) estimates it online.
    pub mag_delay_s: f64,
    pub mag_delay_window_s: f64,
    pub mag_delay_max_s: f64,
    pub mag_delay_min_s: f64,
    pub mag_declination_deg: f64,
    pub mag_norm_threshold: f64,
    pub mag_dip_threshold_deg: f64,
    pub mag_ref_tau_s: f64,
    pub mag_new_time_s: f64,
    pub mag_new_first_time_s: f64,
    pub mag_new_min_gyr_dps: f64,
    pub mag_max_reject_s: f64,
    pub mag_reject_noise_factor: f64,
    pub mag_start_window_s: f64,
    pub mag_innovation_gate_sigma: f64,
    pub mag_innovation_max_reject_s: f64,
    pub rest_gyr_threshold_dps: f64,
    pub rest_acc_threshold_m_s2: f64,
    pub rest_lpf_tau_s: f64,
    pub rest_min_s: f64,
    pub rest_bias_noise_dps_rt_hz: f64,
    pub max_dt_s: f64,
    pub gap_rate_sigma_dps: f64,
    pub init_tilt_sigma_deg: f64,
    pub init_heading_sigma_deg: f64,
    pub tilt_sigma_floor_deg: f64,
    pub heading_sigma_floor_deg: f64,
    pub heading_floor_window_s: f64,
    pub settle_gain: f64,
    pub settle_s: f64,
    /// A gyro scale-factor error known before the log (x, y, z, fractions): the rate is
    /// divided by `1 + s` from the first sample and the online estimate starts from it (for
    /// instance the estimate of the previous run, kept in flash; see
    /// `orient_ekf_f64_gyro_scale`). Zeros by default.
    pub gyro_scale_known: [f64; 3],
}

/// Calls `$m!(field, …)` with every `f64` field of the settings except `mag_delay_s` (the one
/// that may be NaN).
macro_rules! f64_fields {
    ($m:ident) => {
        $m!(
            gravity_m_s2,
            gyro_noise_dps_rt_hz,
            gyro_bias_rw_dps_rt_s,
            gyro_scale_noise_rt_s,
            gyro_scale_init,
            bias_motion_rate_dps,
            gyro_bias_init_dps,
            gyro_range_dps,
            gyro_saturation_excess,
            acc_lpf_tau_s,
            acc_noise_deg_rt_hz,
            acc_outlier_g,
            acc_consistency_window_s,
            acc_consistency_gain,
            acc_adapt_scale_g,
            acc_gate_g,
            acc_max_reject_s,
            aid_max_interval_s,
            aid_timeout_s,
            mag_consistency_gain,
            mag_heading_noise_deg_rt_hz,
            mag_delay_window_s,
            mag_delay_max_s,
            mag_delay_min_s,
            mag_declination_deg,
            mag_norm_threshold,
            mag_dip_threshold_deg,
            mag_ref_tau_s,
            mag_new_time_s,
            mag_new_first_time_s,
            mag_new_min_gyr_dps,
            mag_max_reject_s,
            mag_reject_noise_factor,
            mag_start_window_s,
            mag_innovation_gate_sigma,
            mag_innovation_max_reject_s,
            rest_gyr_threshold_dps,
            rest_acc_threshold_m_s2,
            rest_lpf_tau_s,
            rest_min_s,
            rest_bias_noise_dps_rt_hz,
            max_dt_s,
            gap_rate_sigma_dps,
            init_tilt_sigma_deg,
            init_heading_sigma_deg,
            tilt_sigma_floor_deg,
            heading_sigma_floor_deg,
            heading_floor_window_s,
            settle_gain,
            settle_s
        )
    };
}

impl From<&EkfSettings> for OrientEkfSettings {
    fn from(s: &EkfSettings) -> Self {
        macro_rules! build {
            ($($f:ident),*) => {
                OrientEkfSettings {
                    frame: frame_code(s.frame),
                    use_mag: s.use_mag.into(),
                    acc_lag_model: s.acc_lag_model.into(),
                    acc_lpf_order: s.acc_lpf_order,
                    mag_delay_s: s.mag_delay_s,
                    gyro_scale_known: s.gyro_scale_known,
                    $($f: s.$f,)*
                }
            };
        }
        f64_fields!(build)
    }
}

impl OrientEkfSettings {
    /// The Rust settings, or why they are refused: an unknown frame, a low-pass order other
    /// than 1 or 2, or a NaN in any field but `mag_delay_s`.
    pub fn to_settings(&self) -> Result<EkfSettings, OrientStatus> {
        let frame = frame_from_code(self.frame).ok_or(OrientStatus::ErrInvalidArgument)?;
        if !matches!(self.acc_lpf_order, 1 | 2) {
            return Err(OrientStatus::ErrInvalidArgument);
        }
        macro_rules! build {
            ($($f:ident),*) => {{
                if [$(self.$f),*].iter().chain(&self.gyro_scale_known).any(|v| v.is_nan()) {
                    return Err(OrientStatus::ErrInvalidArgument);
                }
                EkfSettings {
                    frame,
                    use_mag: self.use_mag != 0,
                    acc_lag_model: self.acc_lag_model != 0,
                    acc_lpf_order: self.acc_lpf_order,
                    mag_delay_s: self.mag_delay_s,
                    gyro_scale_known: self.gyro_scale_known,
                    $($f: self.$f,)*
                }
            }};
        }
        Ok(f64_fields!(build))
    }
}

/// Fills `out` with the default settings (those of every benchmark result) in `frame`
/// (`ORIENT_FRAME_*`).
///
/// # Safety
/// `out` is null or valid for a write of an [`OrientEkfSettings`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn orient_ekf_settings_default(
    frame: u32,
    out: *mut OrientEkfSettings,
) -> OrientStatus {
    guard(|| {
        let Some(f) = frame_from_code(frame) else {
            return OrientStatus::ErrInvalidArgument;
        };
        if out.is_null() {
            return OrientStatus::ErrNull;
        }
        // SAFETY: non-null, valid (caller).
        unsafe { out.write(OrientEkfSettings::from(&EkfSettings::with_frame(f))) };
        OrientStatus::Ok
    })
}

/// One IMU sample. `T` is `float` or `double` (`OrientSampleF32`, `OrientSampleF64`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrientSample<T> {
    /// Time stamp, s (always `double`).
    pub t_s: f64,
    /// Angular rate, sensor frame, rad/s.
    pub gyr_rad_s: [T; 3],
    /// Specific force, sensor frame, m/s².
    pub acc_m_s2: [T; 3],
    /// Magnetic field, sensor frame, µT; any NaN component means "no magnetometer sample".
    pub mag_ut: [T; 3],
    /// Temperature, °C; NaN when unknown.
    pub temp_c: T,
}

/// A sample in `double`.
pub type OrientSampleF64 = OrientSample<f64>;
/// A sample in `float` (time stamp in `double`).
pub type OrientSampleF32 = OrientSample<f32>;

impl<T: Real> OrientSample<T> {
    /// The Rust sample (NaN magnetometer or temperature → absent).
    pub fn to_sample(&self) -> ImuSample<T> {
        let v = |a: [T; 3]| Vector3::new(a[0], a[1], a[2]);
        ImuSample {
            t_s: self.t_s,
            gyr: v(self.gyr_rad_s),
            acc: v(self.acc_m_s2),
            mag: (!self.mag_ut.iter().any(|x| x.f64().is_nan())).then(|| v(self.mag_ut)),
            temp_c: (!self.temp_c.f64().is_nan()).then_some(self.temp_c),
        }
    }

    /// The C sample of a Rust one (absent → NaN).
    pub fn from_sample(s: &ImuSample<T>) -> Self {
        let a = |v: &Vector3<T>| [v.x, v.y, v.z];
        let nan = T::c(f64::NAN);
        Self {
            t_s: s.t_s,
            gyr_rad_s: a(&s.gyr),
            acc_m_s2: a(&s.acc),
            mag_ut: s.mag.as_ref().map_or([nan; 3], a),
            temp_c: s.temp_c.unwrap_or(nan),
        }
    }
}

/// Flag bit: the filter has an attitude.
pub const ORIENT_FLAG_INITIALISED: u32 = 1 << 0;
/// Flag bit: the sensor was detected at rest.
pub const ORIENT_FLAG_REST: u32 = 1 << 1;
/// Flag bit: the accelerometer update was skipped or de-weighted.
pub const ORIENT_FLAG_ACC_REJECTED: u32 = 1 << 2;
/// Flag bit: the magnetometer update was skipped (disturbed field).
pub const ORIENT_FLAG_MAG_DISTURBED: u32 = 1 << 3;
/// Flag bit: the time step was a gap (too long, zero or negative).
pub const ORIENT_FLAG_TIME_GAP: u32 = 1 << 4;
/// Flag bit: a gyro axis was at or beyond its range.
pub const ORIENT_FLAG_GYRO_SATURATED: u32 = 1 << 5;
/// Flag bit: the sample was unusable (NaN, infinite) and skipped.
pub const ORIENT_FLAG_SAMPLE_REJECTED: u32 = 1 << 6;

/// The flags as a bit mask of `ORIENT_FLAG_*`.
pub fn flag_bits(f: &FilterFlags) -> u32 {
    [
        (f.initialised, ORIENT_FLAG_INITIALISED),
        (f.rest, ORIENT_FLAG_REST),
        (f.acc_rejected, ORIENT_FLAG_ACC_REJECTED),
        (f.mag_disturbed, ORIENT_FLAG_MAG_DISTURBED),
        (f.time_gap, ORIENT_FLAG_TIME_GAP),
        (f.gyro_saturated, ORIENT_FLAG_GYRO_SATURATED),
        (f.sample_rejected, ORIENT_FLAG_SAMPLE_REJECTED),
    ]
    .iter()
    .filter(|(on, _)| *on)
    .fold(0, |m, (_, b)| m | b)
}

/// The estimate after an update, in the frame `frame`. `T` is `float` or `double`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrientEstimate<T> {
    /// Sensor-to-earth quaternion w, x, y, z (Hamilton).
    pub q_wxyz: [T; 4],
    /// Euler angles Z-Y-X of `q_wxyz`: yaw, pitch, roll, degrees.
    pub euler_deg: [T; 3],
    /// 1-σ of roll, pitch, yaw, degrees.
    pub sigma_rpy_deg: [T; 3],
    /// 1-σ of the inclination and of the heading, degrees.
    pub sigma_tilt_heading_deg: [T; 2],
    /// Gyro-bias estimate, sensor frame, °/s.
    pub gyro_bias_dps: [T; 3],
    /// Gravity-free acceleration, sensor frame, m/s².
    pub lin_acc_body_m_s2: [T; 3],
    /// Gravity-free acceleration, earth frame `frame`, m/s².
    pub lin_acc_earth_m_s2: [T; 3],
    /// `ORIENT_FLAG_*` bits.
    pub flags: u32,
    /// Earth frame of `q_wxyz` and `lin_acc_earth_m_s2`, `ORIENT_FRAME_*`.
    pub frame: u32,
}

/// An estimate in `double`.
pub type OrientEstimateF64 = OrientEstimate<f64>;
/// An estimate in `float`.
pub type OrientEstimateF32 = OrientEstimate<f32>;

impl<T: Real> OrientEstimate<T> {
    /// The C estimate of `e` in the earth frame `frame` (σ and bias NaN where the filter has
    /// none; the EKF always has them).
    pub fn from_estimate(e: &Estimate<T>, frame: orient_core::frame::EarthFrame) -> Self {
        // The filter's own frame is passed through bit for bit (`convert` multiplies by a
        // rotation that is the identity only to rounding for ENU and NWU).
        let q = if frame == e.frame {
            e.q
        } else {
            frame.convert(e.frame, &e.q)
        };
        let a = |v: &Vector3<T>| [v.x, v.y, v.z];
        let deg = |v: &Vector3<T>| [v.x.to_deg(), v.y.to_deg(), v.z.to_deg()];
        let nan = T::c(f64::NAN);
        Self {
            q_wxyz: quat_to_wxyz(&q),
            euler_deg: Euler::from_quaternion(&q).to_degrees(),
            sigma_rpy_deg: e.sigma_rpy.as_ref().map_or([nan; 3], deg),
            sigma_tilt_heading_deg: e
                .sigma_tilt_heading
                .map_or([nan; 2], |s| [s.x.to_deg(), s.y.to_deg()]),
            gyro_bias_dps: e.gyro_bias.as_ref().map_or([nan; 3], deg),
            lin_acc_body_m_s2: a(&e.lin_acc_body),
            lin_acc_earth_m_s2: a(&frame.convert_vector(e.frame, &e.lin_acc_earth)),
            flags: flag_bits(&e.flags),
            frame: frame_code(frame),
        }
    }
}

/// The filter and its last estimate, as stored in caller memory.
pub struct EkfState<T: Real> {
    ekf: Ekf<T>,
    last: Option<Estimate<T>>,
}

/// Tag words of the two precisions ("EKF8", "EKF4").
const TAG_F64: u32 = 0x3846_4B45;
const TAG_F32: u32 = 0x3446_4B45;

/// Generic bodies of the entry points.
mod imp {
    use super::*;

    pub unsafe fn init<T: Real>(
        mem: *mut c_void,
        len: usize,
        settings: *const OrientEkfSettings,
        tag: u32,
    ) -> OrientStatus {
        guard(|| {
            if settings.is_null() {
                return OrientStatus::ErrNull;
            }
            // SAFETY: non-null, valid (caller).
            let s = match unsafe { &*settings }.to_settings() {
                Ok(s) => s,
                Err(e) => return e,
            };
            let state = EkfState {
                ekf: Ekf::<T>::new(s),
                last: None,
            };
            // SAFETY: forwarded contract.
            unsafe { slot_init(mem, len, tag, state) }
        })
    }

    pub unsafe fn update<T: Real>(
        mem: *mut c_void,
        sample: *const OrientSample<T>,
        out: *mut OrientEstimate<T>,
        tag: u32,
    ) -> OrientStatus {
        guard(|| {
            if sample.is_null() {
                return OrientStatus::ErrNull;
            }
            // SAFETY: forwarded contract.
            let st = match unsafe { slot_mut::<EkfState<T>>(mem, tag) } {
                Ok(s) => s,
                Err(e) => return e,
            };
            // SAFETY: non-null, valid (caller).
            let x = unsafe { &*sample }.to_sample();
            let e = st.ekf.update(&x);
            st.last = Some(e);
            // SAFETY: null or valid (caller).
            unsafe { crate::write_opt(out, OrientEstimate::from_estimate(&e, e.frame)) };
            OrientStatus::Ok
        })
    }

    pub unsafe fn estimate<T: Real>(
        mem: *const c_void,
        frame: u32,
        out: *mut OrientEstimate<T>,
        tag: u32,
    ) -> OrientStatus {
        guard(|| {
            if out.is_null() {
                return OrientStatus::ErrNull;
            }
            let Some(f) = frame_from_code(frame) else {
                return OrientStatus::ErrInvalidArgument;
            };
            // SAFETY: forwarded contract.
            let st = match unsafe { slot_ref::<EkfState<T>>(mem, tag) } {
                Ok(s) => s,
                Err(e) => return e,
            };
            match &st.last {
                Some(e) => {
                    // SAFETY: non-null, valid (caller).
                    unsafe { out.write(OrientEstimate::from_estimate(e, f)) };
                    OrientStatus::Ok
                }
                None => OrientStatus::NoEstimate,
            }
        })
    }

    pub unsafe fn reset<T: Real>(mem: *mut c_void, tag: u32) -> OrientStatus {
        guard(|| {
            // SAFETY: forwarded contract.
            match unsafe { slot_mut::<EkfState<T>>(mem, tag) } {
                Ok(st) => {
                    st.ekf.reset();
                    st.last = None;
                    OrientStatus::Ok
                }
                Err(e) => e,
            }
        })
    }

    pub unsafe fn mag_delay_s<T: Real>(
        mem: *const c_void,
        out: *mut f64,
        tag: u32,
    ) -> OrientStatus {
        guard(|| {
            if out.is_null() {
                return OrientStatus::ErrNull;
            }
            // SAFETY: forwarded contract.
            match unsafe { slot_ref::<EkfState<T>>(mem, tag) } {
                Ok(st) => {
                    // SAFETY: non-null, valid (caller).
                    unsafe { out.write(st.ekf.mag_delay_s().f64()) };
                    OrientStatus::Ok
                }
                Err(e) => e,
            }
        })
    }

    pub unsafe fn gyro_scale<T: Real>(mem: *const c_void, out: *mut f64, tag: u32) -> OrientStatus {
        guard(|| {
            if out.is_null() {
                return OrientStatus::ErrNull;
            }
            // SAFETY: forwarded contract.
            match unsafe { slot_ref::<EkfState<T>>(mem, tag) } {
                Ok(st) => {
                    let s = st.ekf.gyro_scale();
                    for k in 0..3 {
                        // SAFETY: non-null, three writable values (caller).
                        unsafe { out.add(k).write(s[k].f64()) };
                    }
                    OrientStatus::Ok
                }
                Err(e) => e,
            }
        })
    }

    pub unsafe fn aid_velocity<T: Real>(
        mem: *mut c_void,
        t_s: f64,
        v_earth_m_s: *const T,
        tag: u32,
    ) -> OrientStatus {
        guard(|| {
            if v_earth_m_s.is_null() {
                return OrientStatus::ErrNull;
            }
            // SAFETY: non-null, three readable values (caller).
            let v = unsafe { core::slice::from_raw_parts(v_earth_m_s, 3) };
            // SAFETY: forwarded contract.
            match unsafe { slot_mut::<EkfState<T>>(mem, tag) } {
                Ok(st) => {
                    st.ekf.aid_velocity(t_s, Vector3::new(v[0], v[1], v[2]));
                    OrientStatus::Ok
                }
                Err(e) => e,
            }
        })
    }
}

/// Bytes of memory a `double` filter needs.
#[unsafe(no_mangle)]
pub extern "C" fn orient_ekf_f64_size() -> usize {
    crate::slot_size::<EkfState<f64>>()
}

/// Alignment a `double` filter's memory needs, bytes.
#[unsafe(no_mangle)]
pub extern "C" fn orient_ekf_f64_align() -> usize {
    crate::slot_align::<EkfState<f64>>()
}

/// Creates a `double` filter with `settings` in `mem` (`len` bytes, at least
/// [`orient_ekf_f64_size`], aligned to [`orient_ekf_f64_align`]).
///
/// # Safety
/// `mem` is null or writable for `len` bytes; `settings` is null or valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn orient_ekf_f64_init(
    mem: *mut c_void,
    len: usize,
    settings: *const OrientEkfSettings,
) -> OrientStatus {
    // SAFETY: forwarded contract.
    unsafe { imp::init::<f64>(mem, len, settings, TAG_F64) }
}

/// Processes one sample; writes the estimate (in the settings' frame) to `out` unless `out`
/// is null.
///
/// # Safety
/// `state` is null or memory given to [`orient_ekf_f64_init`]; `sample` null or valid; `out`
/// null or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn orient_ekf_f64_update(
    state: *mut c_void,
    sample: *const OrientSampleF64,
    out: *mut OrientEstimateF64,
) -> OrientStatus {
    // SAFETY: forwarded contract.
    unsafe { imp::update(state, sample, out, TAG_F64) }
}

/// The estimate after the last update, in `frame` (`ORIENT_FRAME_*`);
/// `ORIENT_STATUS_NO_ESTIMATE` before the first update.
///
/// # Safety
/// As [`orient_ekf_f64_update`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn orient_ekf_f64_estimate(
    state: *const c_void,
    frame: u32,
    out: *mut OrientEstimateF64,
) -> OrientStatus {
    // SAFETY: forwarded contract.
    unsafe { imp::estimate(state, frame, out, TAG_F64) }
}

/// Forgets all state (the settings stay); the next sample initialises the filter again.
///
/// # Safety
/// As [`orient_ekf_f64_update`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn orient_ekf_f64_reset(state: *mut c_void) -> OrientStatus {
    // SAFETY: forwarded contract.
    unsafe { imp::reset::<f64>(state, TAG_F64) }
}

/// The magnetometer delay behind the gyro the filter uses (estimated online unless fixed), s.
///
/// # Safety
/// As [`orient_ekf_f64_update`]; `out_s` null or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn orient_ekf_f64_mag_delay_s(
    state: *const c_void,
    out_s: *mut f64,
) -> OrientStatus {
    // SAFETY: forwarded contract.
    unsafe { imp::mag_delay_s::<f64>(state, out_s, TAG_F64) }
}

/// The gyro's scale-factor errors the filter estimates online (3 values x, y, z, fractions: the
/// gyro reads `(1 + s)·ω`; zeros when `gyro_scale_init` is 0).
///
/// # Safety
/// As [`orient_ekf_f64_update`]; `out_scale` null or three writable values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn orient_ekf_f64_gyro_scale(
    state: *const c_void,
    out_scale: *mut f64,
) -> OrientStatus {
    // SAFETY: forwarded contract.
    unsafe { imp::gyro_scale::<f64>(state, out_scale, TAG_F64) }
}

/// External aid: a velocity fix (3 values, the filter's earth frame, m/s) at time `t_s`; call
/// before the update of the first sample at or after the fix.
///
/// # Safety
/// As [`orient_ekf_f64_update`]; `v_earth_m_s` null or three readable values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn orient_ekf_f64_aid_velocity(
    state: *mut c_void,
    t_s: f64,
    v_earth_m_s: *const f64,
) -> OrientStatus {
    // SAFETY: forwarded contract.
    unsafe { imp::aid_velocity(state, t_s, v_earth_m_s, TAG_F64) }
}

/// Bytes of memory a `float` filter needs.
#[unsafe(no_mangle)]
pub extern "C" fn orient_ekf_f32_size() -> usize {
    crate::slot_size::<EkfState<f32>>()
}

/// Alignment a `float` filter's memory needs, bytes.
#[unsafe(no_mangle)]
pub extern "C" fn orient_ekf_f32_align() -> usize {
    crate::slot_align::<EkfState<f32>>()
}

/// As [`orient_ekf_f64_init`], for a `float` filter.
///
/// # Safety
/// As [`orient_ekf_f64_init`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn orient_ekf_f32_init(
    mem: *mut c_void,
    len: usize,
    settings: *const OrientEkfSettings,
) -> OrientStatus {
    // SAFETY: forwarded contract.
    unsafe { imp::init::<f32>(mem, len, settings, TAG_F32) }
}

/// As [`orient_ekf_f64_update`], for a `float` filter.
///
/// # Safety
/// As [`orient_ekf_f64_update`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn orient_ekf_f32_update(
    state: *mut c_void,
    sample: *const OrientSampleF32,
    out: *mut OrientEstimateF32,
) -> OrientStatus {
    // SAFETY: forwarded contract.
    unsafe { imp::update(state, sample, out, TAG_F32) }
}

/// As [`orient_ekf_f64_estimate`], for a `float` filter.
///
/// # Safety
/// As [`orient_ekf_f64_update`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn orient_ekf_f32_estimate(
    state: *const c_void,
    frame: u32,
    out: *mut OrientEstimateF32,
) -> OrientStatus {
    // SAFETY: forwarded contract.
    unsafe { imp::estimate(state, frame, out, TAG_F32) }
}

/// As [`orient_ekf_f64_reset`], for a `float` filter.
///
/// # Safety
/// As [`orient_ekf_f64_update`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn orient_ekf_f32_reset(state: *mut c_void) -> OrientStatus {
    // SAFETY: forwarded contract.
    unsafe { imp::reset::<f32>(state, TAG_F32) }
}

/// As [`orient_ekf_f64_mag_delay_s`], for a `float` filter.
///
/// # Safety
/// As [`orient_ekf_f64_mag_delay_s`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn orient_ekf_f32_mag_delay_s(
    state: *const c_void,
    out_s: *mut f64,
) -> OrientStatus {
    // SAFETY: forwarded contract.
    unsafe { imp::mag_delay_s::<f32>(state, out_s, TAG_F32) }
}

/// As [`orient_ekf_f64_gyro_scale`], for a `float` filter.
///
/// # Safety
/// As [`orient_ekf_f64_gyro_scale`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn orient_ekf_f32_gyro_scale(
    state: *const c_void,
    out_scale: *mut f64,
) -> OrientStatus {
    // SAFETY: forwarded contract.
    unsafe { imp::gyro_scale::<f32>(state, out_scale, TAG_F32) }
}

/// As [`orient_ekf_f64_aid_velocity`], for a `float` filter.
///
/// # Safety
/// As [`orient_ekf_f64_aid_velocity`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn orient_ekf_f32_aid_velocity(
    state: *mut c_void,
    t_s: f64,
    v_earth_m_s: *const f32,
) -> OrientStatus {
    // SAFETY: forwarded contract.
    unsafe { imp::aid_velocity(state, t_s, v_earth_m_s, TAG_F32) }
}
