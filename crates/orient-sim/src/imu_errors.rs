//! Deterministic sensor errors (the "true calibration") and noise parameters of the simulated
//! IMU, with physical units in the field names, and two presets.
//!
//! The deterministic part is turned into orient-core's [`ImuModel`] (AN-1008 eq. 3, 6, 10–12)
//! by [`ImuErrors::model`]; the simulator applies it with [`ImuModel::distort`]. "Raw" units
//! are the output units of that model: with unit sensitivities (both presets) they are the
//! physical units (rad/s, m/s², µT); give sensitivities in counts per unit to simulate counts.
//!
//! | preset | meaning |
//! |---|---|
//! | [`ImuErrors::ideal`] | no error of any kind, no noise, no quantization, no saturation |
//! | [`ImuErrors::typical_mems`] | a consumer MEMS IMU (MPU-9250 / BMI160 / LSM9DS1 class), values below |
//! | [`ImuErrors::phone`] | what a smartphone's *calibrated* sensor outputs still carry: residual biases, ±2 g accelerometer, 35 ms late magnetometer |

use crate::error::SimError;
use crate::noise::ChannelNoise;
use nalgebra::{Matrix3, Vector3};
use orient_core::models::{
    AccelModel, GyroModel, ImuModel, IntrinsicModel, MagModel, ThermalPoly, ThermalVec3,
};
use serde::{Deserialize, Serialize};

const DEG: f64 = std::f64::consts::PI / 180.0;
/// 1 µg in m/s².
const MICRO_G: f64 = 1e-6 * orient_core::STANDARD_GRAVITY;
const IDENTITY: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// Misalignment, sensitivity and bias with their temperature dependence (AN-1008 eq. 3–4):
/// `raw = M S(T) x + β(T)`, `S_i(T) = s_i + s′_i ΔT + s″_i ΔT²`, `β_i(T) = b_i + b′_i ΔT + b″_i ΔT²`,
/// `ΔT = T − t_ref_c`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IntrinsicErrors {
    /// Misalignment (cross-axis) matrix `M`, rows. Default identity.
    pub misalignment: [[f64; 3]; 3],
    /// Sensitivity at the reference temperature, raw unit per physical unit. Default 1.
    pub scale: [f64; 3],
    /// First-order temperature coefficient of the sensitivity, per °C. Default 0.
    pub scale_tc_per_c: [f64; 3],
    /// Second-order temperature coefficient of the sensitivity, per °C². Default 0.
    pub scale_tc2_per_c2: [f64; 3],
    /// Bias at the reference temperature, raw units. Default 0.
    pub bias_raw: [f64; 3],
    /// First-order temperature coefficient of the bias, raw units per °C. Default 0.
    pub bias_tc_raw_per_c: [f64; 3],
    /// Second-order temperature coefficient of the bias, raw units per °C². Default 0.
    pub bias_tc2_raw_per_c2: [f64; 3],
    /// Reference temperature of the polynomials, °C. Default 25.
    pub t_ref_c: f64,
}

impl Default for IntrinsicErrors {
    fn default() -> Self {
        Self {
            misalignment: IDENTITY,
            scale: [1.0; 3],
            scale_tc_per_c: [0.0; 3],
            scale_tc2_per_c2: [0.0; 3],
            bias_raw: [0.0; 3],
            bias_tc_raw_per_c: [0.0; 3],
            bias_tc2_raw_per_c2: [0.0; 3],
            t_ref_c: 25.0,
        }
    }
}

fn matrix(rows: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|r, c| rows[r][c])
}

fn model_err(sensor: &'static str) -> impl Fn(orient_core::models::ModelError) -> SimError {
    move |e| SimError::Model {
        sensor,
        reason: e.to_string(),
    }
}

impl IntrinsicErrors {
    /// The orient-core model.
    pub fn model(&self, sensor: &'static str) -> Result<IntrinsicModel<f64>, SimError> {
        let err = model_err(sensor);
        if !self.t_ref_c.is_finite() {
            return Err(SimError::invalid("t_ref_c", "must be finite"));
        }
        let poly = |c: [f64; 3]| -> Result<ThermalPoly<f64>, SimError> {
            if c.iter().any(|x| !x.is_finite()) {
                return Err(SimError::Model {
                    sensor,
                    reason: "a scale or bias coefficient is not finite".into(),
                });
            }
            ThermalPoly::new(&c, self.t_ref_c, f64::NEG_INFINITY, f64::INFINITY).map_err(&err)
        };
        let vec3 = |a: [f64; 3], b: [f64; 3], c: [f64; 3]| -> Result<ThermalVec3<f64>, SimError> {
            Ok(ThermalVec3 {
                x: poly([a[0], b[0], c[0]])?,
                y: poly([a[1], b[1], c[1]])?,
                z: poly([a[2], b[2], c[2]])?,
            })
        };
        let s = vec3(self.scale, self.scale_tc_per_c, self.scale_tc2_per_c2)?;
        let b = vec3(
            self.bias_raw,
            self.bias_tc_raw_per_c,
            self.bias_tc2_raw_per_c2,
        )?;
        IntrinsicModel::new(matrix(&self.misalignment), s, b).map_err(err)
    }
}

/// Output stage common to all sensors.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OutputStage {
    /// Quantization step, raw units; none by default.
    pub lsb_raw: Option<f64>,
    /// Full-scale range: outputs are clipped to ±this, raw units; none by default.
    pub saturation_raw: Option<f64>,
}

impl OutputStage {
    /// A signed converter of `bits` bits over ±`range_raw`: LSB `range / 2^(bits−1)`, clipped at
    /// the range; `bits` in 1..=32.
    pub fn full_scale(range_raw: f64, bits: u32) -> Self {
        Self {
            lsb_raw: Some(range_raw / f64::from(1u32 << (bits - 1))),
            saturation_raw: Some(range_raw),
        }
    }

    fn validate(&self) -> Result<(), SimError> {
        if let Some(l) = self.lsb_raw
            && !(l.is_finite() && l >= 0.0)
        {
            return Err(SimError::invalid("lsb_raw", "must be finite and ≥ 0"));
        }
        if let Some(s) = self.saturation_raw
            && (s.is_nan() || s <= 0.0)
        {
            return Err(SimError::invalid("saturation_raw", "must be > 0"));
        }
        Ok(())
    }
}

/// Picks the value given in one of two units; both given is an error; none gives 0.
fn one_of(
    field: &'static str,
    si: Option<f64>,
    other: Option<f64>,
    other_to_si: f64,
) -> Result<f64, SimError> {
    let v = match (si, other) {
        (Some(_), Some(_)) => {
            return Err(SimError::invalid(
                field,
                "given in two units; give only one",
            ));
        }
        (Some(v), None) => v,
        (None, Some(v)) => v * other_to_si,
        (None, None) => 0.0,
    };
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(SimError::invalid(field, "must be finite and ≥ 0"))
    }
}

fn check_tau(tau: f64) -> Result<f64, SimError> {
    if tau > 0.0 && !tau.is_nan() {
        Ok(tau)
    } else {
        Err(SimError::invalid(
            "bias_correlation_s",
            "must be > 0 (∞ allowed)",
        ))
    }
}

/// Gyro noise. Each density may be given in one of two units.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GyroNoise {
    /// White-noise density (angle random walk), rad/s/√Hz.
    pub white_rad_s_sqrt_hz: Option<f64>,
    /// White-noise density, °/s/√Hz (alternative unit).
    pub white_deg_s_sqrt_hz: Option<f64>,
    /// Gauss–Markov bias standard deviation, rad/s.
    pub bias_instability_rad_s: Option<f64>,
    /// Gauss–Markov bias standard deviation, °/h (alternative unit).
    pub bias_instability_deg_h: Option<f64>,
    /// Gauss–Markov correlation time, s. Default 100.
    pub bias_correlation_s: f64,
    /// Rate random walk, rad/s/√s.
    pub rate_random_walk_rad_s_sqrt_s: Option<f64>,
    /// Rate random walk, °/h/√h (alternative unit).
    pub rate_random_walk_deg_h_sqrt_h: Option<f64>,
    /// Quantization and saturation.
    pub output: OutputStage,
}

impl Default for GyroNoise {
    fn default() -> Self {
        Self {
            white_rad_s_sqrt_hz: None,
            white_deg_s_sqrt_hz: None,
            bias_instability_rad_s: None,
            bias_instability_deg_h: None,
            bias_correlation_s: 100.0,
            rate_random_walk_rad_s_sqrt_s: None,
            rate_random_walk_deg_h_sqrt_h: None,
            output: OutputStage::default(),
        }
    }
}

impl GyroNoise {
    /// The parameters in rad/s.
    pub fn resolve(&self) -> Result<ChannelNoise, SimError> {
        self.output.validate()?;
        Ok(ChannelNoise {
            white_density: one_of(
                "gyro white noise",
                self.white_rad_s_sqrt_hz,
                self.white_deg_s_sqrt_hz,
                DEG,
            )?,
            bias_gm_sigma: one_of(
                "gyro bias instability",
                self.bias_instability_rad_s,
                self.bias_instability_deg_h,
                DEG / 3600.0,
            )?,
            bias_gm_tau_s: check_tau(self.bias_correlation_s)?,
            bias_random_walk: one_of(
                "gyro rate random walk",
                self.rate_random_walk_rad_s_sqrt_s,
                self.rate_random_walk_deg_h_sqrt_h,
                DEG / 3600.0 / 60.0,
            )?,
        })
    }
}

/// Accelerometer noise. Each density may be given in one of two units.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AccelNoise {
    /// White-noise density (velocity random walk), m/s²/√Hz.
    pub white_m_s2_sqrt_hz: Option<f64>,
    /// White-noise density, µg/√Hz (alternative unit; 1 g = 9.80665 m/s²).
    pub white_ug_sqrt_hz: Option<f64>,
    /// Gauss–Markov bias standard deviation, m/s².
    pub bias_instability_m_s2: Option<f64>,
    /// Gauss–Markov bias standard deviation, µg (alternative unit).
    pub bias_instability_ug: Option<f64>,
    /// Gauss–Markov correlation time, s. Default 100.
    pub bias_correlation_s: f64,
    /// Bias random walk, m/s²/√s.
    pub bias_random_walk_m_s2_sqrt_s: Option<f64>,
    /// Quantization and saturation.
    pub output: OutputStage,
}

impl Default for AccelNoise {
    fn default() -> Self {
        Self {
            white_m_s2_sqrt_hz: None,
            white_ug_sqrt_hz: None,
            bias_instability_m_s2: None,
            bias_instability_ug: None,
            bias_correlation_s: 100.0,
            bias_random_walk_m_s2_sqrt_s: None,
            output: OutputStage::default(),
        }
    }
}

impl AccelNoise {
    /// The parameters in m/s².
    pub fn resolve(&self) -> Result<ChannelNoise, SimError> {
        self.output.validate()?;
        Ok(ChannelNoise {
            white_density: one_of(
                "accel white noise",
                self.white_m_s2_sqrt_hz,
                self.white_ug_sqrt_hz,
                MICRO_G,
            )?,
            bias_gm_sigma: one_of(
                "accel bias instability",
                self.bias_instability_m_s2,
                self.bias_instability_ug,
                MICRO_G,
            )?,
            bias_gm_tau_s: check_tau(self.bias_correlation_s)?,
            bias_random_walk: one_of(
                "accel bias random walk",
                self.bias_random_walk_m_s2_sqrt_s,
                None,
                1.0,
            )?,
        })
    }
}

/// Magnetometer noise.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MagNoise {
    /// White-noise density, µT/√Hz.
    pub white_ut_sqrt_hz: f64,
    /// Gauss–Markov bias standard deviation, µT.
    pub bias_instability_ut: f64,
    /// Gauss–Markov correlation time, s. Default 100.
    pub bias_correlation_s: f64,
    /// Bias random walk, µT/√s.
    pub bias_random_walk_ut_sqrt_s: f64,
    /// Quantization and saturation.
    pub output: OutputStage,
}

impl Default for MagNoise {
    fn default() -> Self {
        Self {
            white_ut_sqrt_hz: 0.0,
            bias_instability_ut: 0.0,
            bias_correlation_s: 100.0,
            bias_random_walk_ut_sqrt_s: 0.0,
            output: OutputStage::default(),
        }
    }
}

impl MagNoise {
    /// The parameters in µT.
    pub fn resolve(&self) -> Result<ChannelNoise, SimError> {
        self.output.validate()?;
        Ok(ChannelNoise {
            white_density: one_of("mag white noise", Some(self.white_ut_sqrt_hz), None, 1.0)?,
            bias_gm_sigma: one_of(
                "mag bias instability",
                Some(self.bias_instability_ut),
                None,
                1.0,
            )?,
            bias_gm_tau_s: check_tau(self.bias_correlation_s)?,
            bias_random_walk: one_of(
                "mag bias random walk",
                Some(self.bias_random_walk_ut_sqrt_s),
                None,
                1.0,
            )?,
        })
    }
}

/// Accelerometer errors.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AccelErrors {
    /// Misalignment, sensitivity, bias (raw per m/s², raw units).
    pub intrinsic: IntrinsicErrors,
    /// Noise and output stage.
    pub noise: AccelNoise,
}

/// Gyro errors.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GyroErrors {
    /// Misalignment, sensitivity, bias (raw per rad/s, raw units).
    pub intrinsic: IntrinsicErrors,
    /// Acceleration sensitivity `C_ag`, rows, raw units per m/s². Default zero.
    pub g_sensitivity_raw_per_m_s2: [[f64; 3]; 3],
    /// Noise and output stage.
    pub noise: GyroNoise,
}

impl Default for GyroErrors {
    fn default() -> Self {
        Self {
            intrinsic: IntrinsicErrors::default(),
            g_sensitivity_raw_per_m_s2: [[0.0; 3]; 3],
            noise: GyroNoise::default(),
        }
    }
}

/// Magnetometer errors.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MagErrors {
    /// Misalignment, sensitivity, bias of the sensor itself (raw per µT, raw units).
    pub intrinsic: IntrinsicErrors,
    /// Hard-iron offset `b_h`, µT (sensor frame). Default zero.
    pub hard_iron_ut: [f64; 3],
    /// Soft-iron **correction** matrix `D_s` of AN-1008 eq. 11, rows; the field is distorted by
    /// its inverse. Default identity.
    pub soft_iron: [[f64; 3]; 3],
    /// Noise and output stage.
    pub noise: MagNoise,
    /// Delay of the magnetometer behind the gyro and accelerometer, s: the reading logged at
    /// `t` is the field of `t − delay_s` (a magnetometer sampled and filtered on its own clock
    /// and delivered late, as on smartphones). Default 0.
    pub delay_s: f64,
}

impl Default for MagErrors {
    fn default() -> Self {
        Self {
            intrinsic: IntrinsicErrors::default(),
            hard_iron_ut: [0.0; 3],
            soft_iron: IDENTITY,
            noise: MagNoise::default(),
            delay_s: 0.0,
        }
    }
}

impl MagErrors {
    /// Checks the delay (finite, ≥ 0: the simulator cannot read the future).
    pub fn validate(&self) -> Result<(), SimError> {
        if self.delay_s.is_finite() && self.delay_s >= 0.0 {
            Ok(())
        } else {
            Err(SimError::invalid("mag.delay_s", "must be finite and ≥ 0"))
        }
    }
}

/// Every error of the simulated IMU. The default is [`ImuErrors::ideal`].
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImuErrors {
    /// Accelerometer.
    pub accel: AccelErrors,
    /// Rate gyro.
    pub gyro: GyroErrors,
    /// Magnetometer.
    pub mag: MagErrors,
}

/// The named presets of [`ImuErrors`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ImuPreset {
    /// [`ImuErrors::ideal`].
    Ideal,
    /// [`ImuErrors::typical_mems`].
    TypicalMems,
    /// [`ImuErrors::phone`].
    Phone,
}

impl ImuPreset {
    /// The preset's errors.
    pub fn errors(self) -> ImuErrors {
        match self {
            ImuPreset::Ideal => ImuErrors::ideal(),
            ImuPreset::TypicalMems => ImuErrors::typical_mems(),
            ImuPreset::Phone => ImuErrors::phone(),
        }
    }
}

impl ImuErrors {
    /// No errors, no noise, no quantization or saturation.
    pub fn ideal() -> Self {
        Self::default()
    }

    /// A consumer MEMS IMU (values in the range of MPU-9250 / BMI160 / LSM9DS1 data sheets,
    /// raw units = physical units):
    ///
    /// * gyro: white 0.01 °/s/√Hz, bias instability (Gauss–Markov σ) 10 °/h with τ = 100 s, rate
    ///   random walk 20 °/h/√h; sensitivity errors up to 1 %, cross-axis up to 0.5 %, bias up to
    ///   0.5 °/s with 0.01 °/s/°C; scale temperature coefficient 0.02 %/°C; g-sensitivity
    ///   0.05 °/s/g; 16-bit at ±2000 °/s (LSB 1.07 mrad/s);
    /// * accel: white 200 µg/√Hz, bias instability 50 µg with τ = 100 s, bias random walk
    ///   5·10⁻⁵ m/s²/√s; sensitivity errors up to 1.5 %, cross-axis up to 0.5 %, bias up to
    ///   60 mg with 0.5 mg/°C; 16-bit at ±16 g (LSB 4.79 mm/s²);
    /// * mag: white 0.1 µT/√Hz; sensitivity errors up to 3 %, cross-axis up to 1 %; hard iron
    ///   (12, −7, 20) µT; mild soft iron; LSB 0.15 µT, range ±4900 µT.
    pub fn typical_mems() -> Self {
        let g = orient_core::STANDARD_GRAVITY;
        let gyro = GyroErrors {
            intrinsic: IntrinsicErrors {
                misalignment: [
                    [1.0, 0.004, -0.003],
                    [-0.002, 1.0, 0.005],
                    [0.003, -0.004, 1.0],
                ],
                scale: [1.008, 0.991, 1.004],
                scale_tc_per_c: [2e-4, -1.5e-4, 1e-4],
                bias_raw: [0.5 * DEG, -0.3 * DEG, 0.2 * DEG],
                bias_tc_raw_per_c: [0.01 * DEG, -0.008 * DEG, 0.005 * DEG],
                bias_tc2_raw_per_c2: [-1e-4 * DEG, 5e-5 * DEG, 0.0],
                ..IntrinsicErrors::default()
            },
            g_sensitivity_raw_per_m_s2: {
                let k = 0.05 * DEG / g;
                [[k, 0.0, 0.0], [0.0, -k, 0.0], [0.0, 0.0, 0.5 * k]]
            },
            noise: GyroNoise {
                white_deg_s_sqrt_hz: Some(0.01),
                bias_instability_deg_h: Some(10.0),
                bias_correlation_s: 100.0,
                rate_random_walk_deg_h_sqrt_h: Some(20.0),
                output: OutputStage::full_scale(2000.0 * DEG, 16),
                ..GyroNoise::default()
            },
        };
        let accel = AccelErrors {
            intrinsic: IntrinsicErrors {
                misalignment: [
                    [1.0, -0.003, 0.002],
                    [0.004, 1.0, -0.005],
                    [-0.002, 0.003, 1.0],
                ],
                scale: [0.988, 1.015, 1.006],
                scale_tc_per_c: [1e-4, 1e-4, -2e-4],
                bias_raw: [0.35, -0.2, 0.6],
                bias_tc_raw_per_c: [0.5e-3 * g, -0.3e-3 * g, 0.4e-3 * g],
                ..IntrinsicErrors::default()
            },
            noise: AccelNoise {
                white_ug_sqrt_hz: Some(200.0),
                bias_instability_ug: Some(50.0),
                bias_correlation_s: 100.0,
                bias_random_walk_m_s2_sqrt_s: Some(5e-5),
                output: OutputStage::full_scale(16.0 * g, 16),
                ..AccelNoise::default()
            },
        };
        let mag = MagErrors {
            intrinsic: IntrinsicErrors {
                misalignment: [
                    [1.0, 0.01, -0.006],
                    [-0.008, 1.0, 0.004],
                    [0.005, -0.009, 1.0],
                ],
                scale: [1.03, 0.975, 1.01],
                ..IntrinsicErrors::default()
            },
            hard_iron_ut: [12.0, -7.0, 20.0],
            soft_iron: [
                [1.02, 0.015, -0.01],
                [0.015, 0.97, 0.02],
                [-0.01, 0.02, 1.01],
            ],
            noise: MagNoise {
                white_ut_sqrt_hz: 0.1,
                output: OutputStage {
                    lsb_raw: Some(0.15),
                    saturation_raw: Some(4900.0),
                },
                ..MagNoise::default()
            },
            delay_s: 0.0,
        };
        Self { accel, gyro, mag }
    }

    /// A smartphone's sensors as an app reads them after the phone's own calibration: the
    /// errors that remain for an attitude filter, so feed the raw output to the filter directly
    /// (correcting it with [`Self::model`] would remove what this preset is for). Raw units are
    /// physical units.
    ///
    /// * gyro: white 0.015 °/s/√Hz (issue 9 asks 0.01–0.02; data sheets of phone gyros such as
    ///   the BMI160 and LSM6DS3 give 0.007–0.008 at rest, motion and the phone's filtering add to
    ///   it); residual bias (0.8, −0.6, 0.5) °/s (phones' online gyro calibration leaves
    ///   ±0.5–1 °/s while moving), bias instability 20 °/h (τ = 100 s) and a bias random walk of
    ///   0.001 °/s/√s (216 °/h/√h: 0.01 °/s in 100 s); scale errors 1–1.5 %, cross-axis up to
    ///   0.5 %; 16-bit at ±2000 °/s;
    /// * accel: white 200 µg/√Hz (BMI160 180, LSM6DS3 90–130 µg/√Hz, plus the case's
    ///   vibration); residual bias (0.30, −0.25, 0.35) m/s² (31, 25, 36 mg: phones are factory
    ///   trimmed to a few tens of mg); scale errors ≈ 1 %; range **±2 g** (19.6 m/s²: the
    ///   accelerometer of the real smartphone recordings, `tyrex_dev`, saturates there), 16-bit;
    /// * mag: no hard iron (the phone's calibration removes it) but a residual soft iron of
    ///   3 % (diagonal 1.03, 0.97, 1.0, off-diagonal 0.02: issue 9 asks 2–5 %); white
    ///   0.057 µT/√Hz, i.e. **0.4 µT RMS per sample at 50 Hz** (AK09918-class phone
    ///   magnetometers: 0.15 µT LSB, ≈ 0.4 µT noise); **35 ms behind the gyro**: the online
    ///   delay of the default EKF ends at 33–39 ms on every undisturbed Nexus 5 trial of the
    ///   smartphone set (crates/orient-bench/results/README.md).
    pub fn phone() -> Self {
        let g = orient_core::STANDARD_GRAVITY;
        let gyro = GyroErrors {
            intrinsic: IntrinsicErrors {
                misalignment: [
                    [1.0, 0.003, -0.004],
                    [-0.005, 1.0, 0.002],
                    [0.004, -0.003, 1.0],
                ],
                scale: [1.015, 0.988, 1.012],
                bias_raw: [0.8 * DEG, -0.6 * DEG, 0.5 * DEG],
                ..IntrinsicErrors::default()
            },
            g_sensitivity_raw_per_m_s2: [[0.0; 3]; 3],
            noise: GyroNoise {
                white_deg_s_sqrt_hz: Some(0.015),
                bias_instability_deg_h: Some(20.0),
                bias_correlation_s: 100.0,
                rate_random_walk_deg_h_sqrt_h: Some(0.001 * 3600.0 * 60.0),
                output: OutputStage::full_scale(2000.0 * DEG, 16),
                ..GyroNoise::default()
            },
        };
        let accel = AccelErrors {
            intrinsic: IntrinsicErrors {
                misalignment: [
                    [1.0, 0.004, -0.002],
                    [-0.003, 1.0, 0.004],
                    [0.002, -0.004, 1.0],
                ],
                scale: [1.010, 0.991, 1.008],
                bias_raw: [0.30, -0.25, 0.35],
                ..IntrinsicErrors::default()
            },
            noise: AccelNoise {
                white_ug_sqrt_hz: Some(200.0),
                output: OutputStage::full_scale(2.0 * g, 16),
                ..AccelNoise::default()
            },
        };
        let mag = MagErrors {
            soft_iron: [[1.03, 0.02, 0.0], [0.02, 0.97, -0.02], [0.0, -0.02, 1.0]],
            noise: MagNoise {
                white_ut_sqrt_hz: 0.4 / 50f64.sqrt(),
                output: OutputStage {
                    lsb_raw: Some(0.15),
                    saturation_raw: Some(4900.0),
                },
                ..MagNoise::default()
            },
            delay_s: 0.035,
            ..MagErrors::default()
        };
        Self { accel, gyro, mag }
    }

    /// The true calibration as an orient-core model.
    pub fn model(&self) -> Result<ImuModel<f64>, SimError> {
        let accel = AccelModel {
            intrinsic: self.accel.intrinsic.model("accel")?,
        };
        let c_ag = matrix(&self.gyro.g_sensitivity_raw_per_m_s2);
        if c_ag.iter().any(|x| !x.is_finite()) {
            return Err(SimError::invalid(
                "g_sensitivity_raw_per_m_s2",
                "must be finite",
            ));
        }
        let gyro = GyroModel {
            intrinsic: self.gyro.intrinsic.model("gyro")?,
            g_sensitivity: c_ag,
        };
        let mag = MagModel::new(
            self.mag.intrinsic.model("mag")?,
            Vector3::from(self.mag.hard_iron_ut),
            matrix(&self.mag.soft_iron),
        )
        .map_err(model_err("mag"))?;
        Ok(ImuModel { accel, gyro, mag })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use orient_core::ImuSample;

    #[test]
    fn presets_build_and_round_trip_through_the_model() {
        let truth = ImuSample::new(
            0.0,
            Vector3::new(0.1, -0.2, 0.3),
            Vector3::new(1.0, 2.0, -9.0),
        )
        .with_mag(Vector3::new(20.0, 3.0, 40.0))
        .with_temp(40.0);
        let ideal = ImuErrors::ideal().model().unwrap();
        assert_eq!(ideal.distort(&truth), truth);
        let m = ImuErrors::typical_mems().model().unwrap();
        let raw = m.distort(&truth);
        assert!((raw.acc - truth.acc).norm() > 0.01);
        let back = m.correct(&raw);
        assert!((back.gyr - truth.gyr).norm() < 1e-12);
        assert!((back.acc - truth.acc).norm() < 1e-12);
        assert!((back.mag.unwrap() - truth.mag.unwrap()).norm() < 1e-10);
        let phone = ImuPreset::Phone.errors();
        assert_eq!(phone, ImuErrors::phone());
        let raw = phone.model().unwrap().distort(&truth);
        assert!((raw.mag.unwrap() - truth.mag.unwrap()).norm() > 0.5);
        let out = phone.accel.noise.output;
        assert_eq!(
            out.saturation_raw,
            Some(2.0 * orient_core::STANDARD_GRAVITY)
        );
        assert!((out.lsb_raw.unwrap() * 32768.0 - out.saturation_raw.unwrap()).abs() < 1e-12);
        let n = ImuErrors::typical_mems().gyro.noise.resolve().unwrap();
        assert!((n.white_density - 0.01 * DEG).abs() < 1e-15);
    }

    #[test]
    fn two_units_for_one_value_is_an_error() {
        let mut e = ImuErrors::ideal();
        e.gyro.noise.white_rad_s_sqrt_hz = Some(1e-3);
        e.gyro.noise.white_deg_s_sqrt_hz = Some(0.1);
        assert!(e.gyro.noise.resolve().is_err());
        let mut e = ImuErrors::ideal();
        e.mag.soft_iron = [[0.0; 3]; 3];
        assert!(matches!(
            e.model(),
            Err(SimError::Model { sensor: "mag", .. })
        ));
    }
}
