//! The simulation: trajectory + earth + temperature + disturbances → true sensor values →
//! orient-core's sensor model + noise + output stage → raw samples.
//!
//! Per sample `k` at `t_k = k / rate_hz` ([`Simulation::samples`]):
//!
//! 1. the trajectory gives `q`, `ω`, `a_earth`; the earth model the specific force
//!    `f = q⁻¹ (a_earth − g_earth)` and the field `h = q⁻¹ h_earth` plus any active
//!    [disturbance](crate::disturbance); the temperature profile `T(t_k)` — this is the
//!    [`Truth`];
//! 2. the stochastic errors of [`crate::noise`] (input-referred, physical units) are added to
//!    `ω`, `f` and `h` (the latter only on magnetometer samples, and taken at `t_k − d` for a
//!    magnetometer delay `d`, [`MagErrors::delay_s`](crate::imu_errors::MagErrors::delay_s));
//! 3. [`ImuModel::distort`] applies misalignment, temperature-dependent scale and bias,
//!    g-sensitivity and hard/soft iron (its g-sensitivity term therefore sees the specific
//!    force including the accelerometer noise, a negligible second-order effect);
//! 4. the output stage rounds to the LSB and clips at the range
//!    ([`crate::noise::quantize_saturate`]), and the time stamp gets its jitter.
//!
//! The earth is treated as non-rotating: the body rate is relative to the earth frame (earth
//! rate, 7.3·10⁻⁵ rad/s, and transport rate are not simulated).

use crate::config::SimConfig;
use crate::earth::EarthModel;
use crate::error::SimError;
use crate::noise::{ChannelNoise, NoiseProcess, quantize_saturate};
use crate::trajectory::Trajectory;
use nalgebra::{UnitQuaternion, Vector3};
use orient_core::ImuSample;
use orient_core::models::ImuModel;
use rand::SeedableRng;
use rand::rngs::ChaCha12Rng;
use rand_distr::{Distribution, StandardNormal};

/// The true state of the sensor at one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Truth {
    /// True sampling instant, s.
    pub t_s: f64,
    /// Attitude, sensor-to-earth.
    pub q: UnitQuaternion<f64>,
    /// Body angular rate, sensor frame, rad/s.
    pub rate_rad_s: Vector3<f64>,
    /// Specific force, sensor frame, m/s².
    pub specific_force_m_s2: Vector3<f64>,
    /// Magnetic field at the sensor (earth field plus disturbances, before hard/soft iron),
    /// sensor frame, µT.
    pub field_ut: Vector3<f64>,
    /// Sensor temperature, °C.
    pub temp_c: f64,
    /// Kinematic acceleration, earth frame, m/s².
    pub accel_m_s2: Vector3<f64>,
    /// Velocity, earth frame, m/s.
    pub vel_m_s: Vector3<f64>,
    /// Position relative to the start, earth frame, m.
    pub pos_m: Vector3<f64>,
    /// True when a magnetic disturbance is active.
    pub disturbed: bool,
}

impl Truth {
    /// The true values as an [`ImuSample`] (with the field, so a filter can be run on truth).
    pub fn as_sample(&self) -> ImuSample<f64> {
        ImuSample::new(self.t_s, self.rate_rad_s, self.specific_force_m_s2)
            .with_mag(self.field_ut)
            .with_temp(self.temp_c)
    }
}

/// One simulated sample: the truth and the raw reading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimSample {
    /// The true state.
    pub truth: Truth,
    /// What the sensor outputs (raw units, magnetometer `None` between magnetometer samples).
    pub raw: ImuSample<f64>,
}

#[derive(Clone, Copy, Debug)]
struct Resolved {
    gyro: ChannelNoise,
    accel: ChannelNoise,
    mag: ChannelNoise,
}

/// A configured simulation; iterate it with [`Simulation::samples`].
pub struct Simulation {
    cfg: SimConfig,
    trajectory: Box<dyn Trajectory>,
    model: ImuModel<f64>,
    noise: Resolved,
    duration_s: f64,
}

impl core::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Simulation")
            .field("cfg", &self.cfg)
            .field("model", &self.model)
            .field("duration_s", &self.duration_s)
            .finish_non_exhaustive()
    }
}

/// Random stream ids, one per consumer, so that the streams are independent.
#[derive(Clone, Copy)]
enum Stream {
    Gyro = 1,
    Accel = 2,
    Mag = 3,
    Jitter = 4,
    Trajectory = 5,
}

/// An independent generator for `stream` derived from the user's seed (SplitMix64 finaliser,
/// Steele, Lea & Flood, "Fast splittable pseudorandom number generators", OOPSLA 2014).
fn stream_rng(seed: u64, stream: Stream) -> ChaCha12Rng {
    let mut z = seed ^ (stream as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ChaCha12Rng::seed_from_u64(z ^ (z >> 31))
}

impl Simulation {
    /// Builds the simulation described by `cfg`.
    pub fn new(cfg: SimConfig) -> Result<Self, SimError> {
        cfg.validate()?;
        let seed = {
            use rand::Rng;
            stream_rng(cfg.seed, Stream::Trajectory).next_u64()
        };
        let trajectory = cfg.trajectory.build(&cfg.earth, seed, cfg.duration_s)?;
        Self::with_trajectory(cfg, trajectory)
    }

    /// Parses a TOML configuration ([`SimConfig::from_toml_str`]) and builds it.
    pub fn from_toml_str(s: &str) -> Result<Self, SimError> {
        Self::new(SimConfig::from_toml_str(s)?)
    }

    /// Builds a named scenario ([`SimConfig::scenario`]).
    pub fn scenario(name: &str) -> Result<Self, SimError> {
        Self::new(SimConfig::scenario(name)?)
    }

    /// Uses `trajectory` instead of `cfg.trajectory` (a custom motion).
    pub fn with_trajectory(
        cfg: SimConfig,
        trajectory: Box<dyn Trajectory>,
    ) -> Result<Self, SimError> {
        cfg.validate()?;
        let model = cfg.imu.model()?;
        let noise = Resolved {
            gyro: cfg.imu.gyro.noise.resolve()?,
            accel: cfg.imu.accel.noise.resolve()?,
            mag: cfg.imu.mag.noise.resolve()?,
        };
        let duration_s = cfg.duration_s.unwrap_or_else(|| trajectory.duration_s());
        if !(duration_s.is_finite() && duration_s >= 0.0) {
            return Err(SimError::invalid(
                "duration_s",
                "the trajectory length is not finite",
            ));
        }
        Ok(Self {
            cfg,
            trajectory,
            model,
            noise,
            duration_s,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }

    /// The true calibration: the model that turned truth into raw readings.
    pub fn model(&self) -> &ImuModel<f64> {
        &self.model
    }

    /// The trajectory.
    pub fn trajectory(&self) -> &dyn Trajectory {
        self.trajectory.as_ref()
    }

    /// The earth model.
    pub fn earth(&self) -> &EarthModel {
        &self.cfg.earth
    }

    /// Simulated length, s.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// Number of samples: `t = 0, 1/rate, …` up to and including the duration.
    pub fn len(&self) -> usize {
        (self.duration_s * self.cfg.rate_hz + 1e-9).floor() as usize + 1
    }

    /// Always false: a simulation has at least the sample at t = 0.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The true state at time `t_s` (no noise involved).
    pub fn truth_at(&self, t_s: f64) -> Truth {
        let st = self.trajectory.state(t_s);
        let earth = &self.cfg.earth;
        let mut field = st.q.inverse_transform_vector(&earth.magnetic_field());
        let mut disturbed = false;
        for d in &self.cfg.disturbances {
            if t_s >= d.start_s && t_s < d.end_s {
                disturbed = true;
                field += d.field_at(t_s, &st.q, &st.pos_m);
            }
        }
        Truth {
            t_s,
            q: st.q,
            rate_rad_s: st.rate_rad_s,
            specific_force_m_s2: earth.specific_force(&st.q, &st.accel_m_s2),
            field_ut: field,
            temp_c: self.cfg.temperature.at(t_s),
            accel_m_s2: st.accel_m_s2,
            vel_m_s: st.vel_m_s,
            pos_m: st.pos_m,
            disturbed,
        }
    }

    /// Iterates over all samples, deterministically (same configuration → same samples).
    pub fn samples(&self) -> Samples<'_> {
        let dt = 1.0 / self.cfg.rate_hz;
        let mag_rate = self.cfg.mag_rate_hz.unwrap_or(self.cfg.rate_hz);
        let seed = self.cfg.seed;
        Samples {
            sim: self,
            k: 0,
            n: self.len(),
            mag_ratio: mag_rate / self.cfg.rate_hz,
            gyro: NoiseProcess::new(&self.noise.gyro, dt, stream_rng(seed, Stream::Gyro)),
            accel: NoiseProcess::new(&self.noise.accel, dt, stream_rng(seed, Stream::Accel)),
            mag: NoiseProcess::new(
                &self.noise.mag,
                1.0 / mag_rate,
                stream_rng(seed, Stream::Mag),
            ),
            jitter: stream_rng(seed, Stream::Jitter),
        }
    }

    /// All samples in a vector.
    pub fn run(&self) -> Vec<SimSample> {
        self.samples().collect()
    }
}

/// The iterator of [`Simulation::samples`].
#[derive(Debug)]
pub struct Samples<'a> {
    sim: &'a Simulation,
    k: usize,
    n: usize,
    mag_ratio: f64,
    gyro: NoiseProcess,
    accel: NoiseProcess,
    mag: NoiseProcess,
    jitter: ChaCha12Rng,
}

impl Samples<'_> {
    /// Whether sample `k` carries a magnetometer reading: the first sample does, then each
    /// sample at which `k · mag_rate / rate` crosses an integer.
    fn has_mag(&self, k: usize) -> bool {
        if k == 0 {
            return true;
        }
        let eps = 1e-9;
        (k as f64 * self.mag_ratio + eps).floor() > ((k - 1) as f64 * self.mag_ratio + eps).floor()
    }
}

impl Iterator for Samples<'_> {
    type Item = SimSample;

    fn next(&mut self) -> Option<SimSample> {
        if self.k >= self.n {
            return None;
        }
        let k = self.k;
        self.k += 1;
        let sim = self.sim;
        let t = k as f64 / sim.cfg.rate_hz;
        let truth = sim.truth_at(t);
        let gyr = truth.rate_rad_s + self.gyro.step();
        let acc = truth.specific_force_m_s2 + self.accel.step();
        let delay = sim.cfg.imu.mag.delay_s;
        let mag = self.has_mag(k).then(|| {
            let field = if delay > 0.0 {
                sim.truth_at((t - delay).max(0.0)).field_ut
            } else {
                truth.field_ut
            };
            field + self.mag.step()
        });
        let jitter: f64 = StandardNormal.sample(&mut self.jitter);
        let input = ImuSample {
            t_s: t,
            gyr,
            acc,
            mag,
            temp_c: Some(truth.temp_c),
        };
        let mut raw = sim.model.distort(&input);
        let imu = &sim.cfg.imu;
        raw.gyr = quantize_saturate(
            &raw.gyr,
            imu.gyro.noise.output.lsb_raw,
            imu.gyro.noise.output.saturation_raw,
        );
        raw.acc = quantize_saturate(
            &raw.acc,
            imu.accel.noise.output.lsb_raw,
            imu.accel.noise.output.saturation_raw,
        );
        raw.mag = raw.mag.map(|m| {
            quantize_saturate(
                &m,
                imu.mag.noise.output.lsb_raw,
                imu.mag.noise.output.saturation_raw,
            )
        });
        raw.t_s = t + sim.cfg.timestamp_jitter_s * jitter;
        Some(SimSample { truth, raw })
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let r = self.n - self.k;
        (r, Some(r))
    }
}

impl ExactSizeIterator for Samples<'_> {}
