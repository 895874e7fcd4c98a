//! Applying a calibration: the sensor error models of CH Robotics AN-1008 (eq. 5, 9, 12;
//! `orient_core::models::ImuModel`) as a plain C struct, prepared once in caller memory
//! (the matrices are inverted there) and applied to raw samples.
//!
//! The terms are those of the TOML calibration file (`orient-io`): per sensor a misalignment
//! matrix `M` (row-major), per axis a sensitivity and a bias, each a temperature polynomial in
//! `(T − T_ref)` clamped to `[t_min, t_max]`; the gyro's g-sensitivity `C_ag`; the
//! magnetometer's hard iron `b_h` and soft iron `D_s`.

use crate::ekf::OrientSampleF64;
use crate::{OrientStatus, guard, slot_init, slot_ref};
use core::ffi::c_void;
use orient_core::models::thermal::MAX_TERMS;
use orient_core::models::{
    AccelModel, GyroModel, ImuModel, IntrinsicModel, MagModel, ModelError, ThermalPoly, ThermalVec3,
};
use orient_core::{Matrix3, Vector3};

/// The largest number of coefficients of a temperature polynomial (order + 1).
pub const ORIENT_THERMAL_MAX_TERMS: usize = 6;
const _: () = assert!(ORIENT_THERMAL_MAX_TERMS == MAX_TERMS);

/// A temperature polynomial `c(T) = Σ_k coeffs[k] (T − t_ref_c)^k`, T clamped to
/// `[t_min_c, t_max_c]` (±INFINITY for none).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrientThermalPoly {
    /// Coefficients, constant term first; the first `terms` are used.
    pub coeffs: [f64; ORIENT_THERMAL_MAX_TERMS],
    /// Number of coefficients used, 1 to `ORIENT_THERMAL_MAX_TERMS`.
    pub terms: u32,
    /// Reference temperature, °C.
    pub t_ref_c: f64,
    /// Lower end of the calibrated range, °C.
    pub t_min_c: f64,
    /// Upper end of the calibrated range, °C.
    pub t_max_c: f64,
}

/// Misalignment, sensitivity and bias of one sensor: `raw = M S(T) x + β(T)`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrientIntrinsic {
    /// Misalignment matrix `M`, row-major.
    pub misalignment: [f64; 9],
    /// Sensitivity per axis (raw unit per physical unit).
    pub sensitivity: [OrientThermalPoly; 3],
    /// Bias per axis (raw unit).
    pub bias: [OrientThermalPoly; 3],
}

/// The calibration of one IMU.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrientCalibration {
    /// Accelerometer (eq. 3/5).
    pub accel: OrientIntrinsic,
    /// Rate gyro (eq. 6/9).
    pub gyro: OrientIntrinsic,
    /// Gyro acceleration sensitivity `C_ag`, row-major (raw gyro unit per m/s²).
    pub gyro_g_sensitivity: [f64; 9],
    /// Magnetometer intrinsic terms (eq. 10).
    pub mag: OrientIntrinsic,
    /// Hard-iron offset `b_h` (calibrated unit).
    pub mag_hard_iron: [f64; 3],
    /// Soft-iron matrix `D_s`, row-major.
    pub mag_soft_iron: [f64; 9],
}

fn poly_to_c(p: &ThermalPoly<f64>) -> OrientThermalPoly {
    let mut coeffs = [0.0; ORIENT_THERMAL_MAX_TERMS];
    let c = p.coeffs();
    coeffs[..c.len()].copy_from_slice(c);
    let (t_min_c, t_max_c) = p.range();
    OrientThermalPoly {
        coeffs,
        terms: c.len() as u32,
        t_ref_c: p.t_ref(),
        t_min_c,
        t_max_c,
    }
}

fn poly_from_c(p: &OrientThermalPoly) -> Result<ThermalPoly<f64>, OrientStatus> {
    let n = p.terms as usize;
    if !(1..=ORIENT_THERMAL_MAX_TERMS).contains(&n) {
        return Err(OrientStatus::ErrInvalidArgument);
    }
    ThermalPoly::new(&p.coeffs[..n], p.t_ref_c, p.t_min_c, p.t_max_c).map_err(model_error)
}

fn model_error(e: ModelError) -> OrientStatus {
    match e {
        ModelError::OrderTooHigh => OrientStatus::ErrInvalidArgument,
        ModelError::Singular(_) | ModelError::ZeroSensitivity => OrientStatus::ErrSingular,
    }
}

fn mat_to_c(m: &Matrix3<f64>) -> [f64; 9] {
    let mut r = [0.0; 9];
    for i in 0..3 {
        for j in 0..3 {
            r[3 * i + j] = m[(i, j)];
        }
    }
    r
}

fn mat_from_c(r: &[f64; 9]) -> Matrix3<f64> {
    Matrix3::from_row_slice(r)
}

fn intrinsic_to_c(m: &IntrinsicModel<f64>) -> OrientIntrinsic {
    let axes = |v: &ThermalVec3<f64>| v.axes().map(poly_to_c);
    OrientIntrinsic {
        misalignment: mat_to_c(m.misalignment()),
        sensitivity: axes(m.sensitivity()),
        bias: axes(m.bias()),
    }
}

fn intrinsic_from_c(c: &OrientIntrinsic) -> Result<IntrinsicModel<f64>, OrientStatus> {
    let vec = |p: &[OrientThermalPoly; 3]| -> Result<ThermalVec3<f64>, OrientStatus> {
        Ok(ThermalVec3 {
            x: poly_from_c(&p[0])?,
            y: poly_from_c(&p[1])?,
            z: poly_from_c(&p[2])?,
        })
    };
    IntrinsicModel::new(
        mat_from_c(&c.misalignment),
        vec(&c.sensitivity)?,
        vec(&c.bias)?,
    )
    .map_err(model_error)
}

impl From<&ImuModel<f64>> for OrientCalibration {
    fn from(m: &ImuModel<f64>) -> Self {
        let h = m.mag.hard_iron();
        Self {
            accel: intrinsic_to_c(&m.accel.intrinsic),
            gyro: intrinsic_to_c(&m.gyro.intrinsic),
            gyro_g_sensitivity: mat_to_c(&m.gyro.g_sensitivity),
            mag: intrinsic_to_c(&m.mag.intrinsic),
            mag_hard_iron: [h.x, h.y, h.z],
            mag_soft_iron: mat_to_c(m.mag.soft_iron()),
        }
    }
}

impl OrientCalibration {
    /// The Rust model, or why it cannot be built (singular matrix, zero sensitivity, bad
    /// polynomial).
    pub fn to_model(&self) -> Result<ImuModel<f64>, OrientStatus> {
        let g = mat_from_c(&self.gyro_g_sensitivity);
        if !g.iter().all(|v| v.is_finite()) {
            return Err(OrientStatus::ErrInvalidArgument);
        }
        let h = self.mag_hard_iron;
        Ok(ImuModel {
            accel: AccelModel {
                intrinsic: intrinsic_from_c(&self.accel)?,
            },
            gyro: GyroModel {
                intrinsic: intrinsic_from_c(&self.gyro)?,
                g_sensitivity: g,
            },
            mag: MagModel::new(
                intrinsic_from_c(&self.mag)?,
                Vector3::new(h[0], h[1], h[2]),
                mat_from_c(&self.mag_soft_iron),
            )
            .map_err(model_error)?,
        })
    }
}

/// Tag word of a prepared calibration ("CAL8").
const TAG_CAL: u32 = 0x384C_4143;

/// Fills `out` with the identity calibration (ideal sensors: no misalignment, unit
/// sensitivity, zero bias, no iron); change the terms from there.
///
/// # Safety
/// `out` is null or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn orient_calibration_identity(out: *mut OrientCalibration) -> OrientStatus {
    guard(|| {
        if out.is_null() {
            return OrientStatus::ErrNull;
        }
        // SAFETY: non-null, writable (caller).
        unsafe { out.write(OrientCalibration::from(&ImuModel::identity())) };
        OrientStatus::Ok
    })
}

/// Bytes of memory a prepared calibration needs.
#[unsafe(no_mangle)]
pub extern "C" fn orient_calibration_size() -> usize {
    crate::slot_size::<ImuModel<f64>>()
}

/// Alignment of a prepared calibration's memory, bytes.
#[unsafe(no_mangle)]
pub extern "C" fn orient_calibration_align() -> usize {
    crate::slot_align::<ImuModel<f64>>()
}

/// Checks `cal` and prepares it in `mem` (inverting its matrices):
/// `ORIENT_STATUS_ERR_SINGULAR` for a singular or non-finite matrix or a zero sensitivity,
/// `ORIENT_STATUS_ERR_INVALID_ARGUMENT` for a polynomial with 0 or too many terms.
///
/// # Safety
/// `mem` is null or writable for `len` bytes; `cal` is null or valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn orient_calibration_init(
    mem: *mut c_void,
    len: usize,
    cal: *const OrientCalibration,
) -> OrientStatus {
    guard(|| {
        if cal.is_null() {
            return OrientStatus::ErrNull;
        }
        // SAFETY: non-null, valid (caller).
        match unsafe { &*cal }.to_model() {
            // SAFETY: forwarded contract.
            Ok(m) => unsafe { slot_init(mem, len, TAG_CAL, m) },
            Err(e) => e,
        }
    })
}

/// Applies the prepared calibration to a raw sample: accelerometer first (eq. 5), then the
/// gyro with its g-sensitivity on the calibrated specific force (eq. 9), then the magnetometer
/// (eq. 12); the temperature (NaN: the reference temperature) selects the polynomial values.
/// `raw` and `out` may be the same.
///
/// # Safety
/// `model` is null or memory given to [`orient_calibration_init`]; `raw` null or valid; `out`
/// null or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn orient_calibration_apply(
    model: *const c_void,
    raw: *const OrientSampleF64,
    out: *mut OrientSampleF64,
) -> OrientStatus {
    guard(|| {
        if raw.is_null() || out.is_null() {
            return OrientStatus::ErrNull;
        }
        // SAFETY: forwarded contract.
        let m = match unsafe { slot_ref::<ImuModel<f64>>(model, TAG_CAL) } {
            Ok(m) => m,
            Err(e) => return e,
        };
        // SAFETY: non-null, valid (caller); read before the write, so they may alias.
        let x = unsafe { raw.read() }.to_sample();
        let c = m.correct(&x);
        // SAFETY: non-null, writable (caller).
        unsafe { out.write(OrientSampleF64::from_sample(&c)) };
        OrientStatus::Ok
    })
}
