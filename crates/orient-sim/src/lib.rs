//! # orient-sim
//!
//! A seeded, deterministic IMU simulator for tests and users of **orient**: true motion, an
//! earth model, and the sensor errors of CH Robotics AN-1008 applied through orient-core's
//! models, plus the usual MEMS noise terms.
//!
//! * [`trajectory`] — the true motion ([`trajectory::Trajectory`]): static poses, multi-pose
//!   calibration sequences (sphere, Ferraris), constant-rate rotations, random smooth motion,
//!   a vehicle with a coordinated turn, a pedestrian walking or running with the sensor in a
//!   pocket or a swinging hand. Rates and accelerations are analytic (or integrated
//!   to rounding), so the attitude is the integral of the rate.
//! * [`profile`] — the smooth one-dimensional profiles trajectories are built from.
//! * [`earth`] — gravity, geomagnetic field, specific force `f_b = Rᵀ (a − g)`, NED/ENU/NWU.
//! * [`temperature`] — constant, ramp, exponential warm-up.
//! * [`disturbance`] — magnets near the sensor for an interval (offset or dipole).
//! * [`imu_errors`] — the deterministic errors (→ [`orient_core::models::ImuModel`]) and noise
//!   parameters with units in their names; presets `ideal`, `typical_mems` and `phone`.
//! * [`noise`] — white noise from a density, Gauss–Markov bias, random walk, quantization,
//!   saturation.
//! * [`config`] — [`config::SimConfig`], serde/TOML, and the named scenarios `static`,
//!   `multipose`, `ferraris`, `rotations`, `random`, `vehicle`, `magnet`, and the phone failure
//!   modes `gait-pocket`, `gait-swinging`, `running`, `attached-magnet`.
//! * [`simulation`] — [`Simulation`]: yields `(truth, raw)` per sample and exposes the true
//!   calibration.
//!
//! ```
//! use orient_sim::Simulation;
//! let sim = Simulation::scenario("static").unwrap();
//! let first = sim.samples().next().unwrap();
//! // A level sensor at rest in NED feels −g along z.
//! assert!((first.truth.specific_force_m_s2.z + 9.80665).abs() < 1e-12);
//! let _calibration = sim.model(); // the ImuModel<f64> that produced the raw data
//! ```
//!
//! Randomness: every random draw comes from ChaCha12 generators (`rand::rngs::ChaCha12Rng`,
//! a portable, specified algorithm) seeded from [`config::SimConfig::seed`], one independent
//! stream per sensor, so the same configuration always gives the same samples.
#![deny(missing_docs)]

pub mod config;
pub mod disturbance;
pub mod earth;
pub mod error;
pub mod imu_errors;
pub mod noise;
pub mod profile;
pub mod simulation;
pub mod temperature;
pub mod trajectory;

pub use config::{SCENARIOS, SimConfig, TrajectoryConfig};
pub use earth::EarthModel;
pub use error::SimError;
pub use imu_errors::{ImuErrors, ImuPreset};
pub use simulation::{SimSample, Simulation, Truth};
pub use trajectory::{MotionState, Trajectory};
