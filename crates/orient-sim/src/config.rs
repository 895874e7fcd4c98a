//! The simulation configuration (serde, TOML) and the ready-made scenarios.
//!
//! A configuration file for `orient simulate --config sim.toml` looks like
//!
//! ```toml
//! seed = 42
//! rate_hz = 100.0
//! mag_rate_hz = 50.0
//! # duration_s = 30.0          # default: the trajectory's own length
//!
//! [earth]
//! frame = "ned"
//! mag_strength_ut = 48.0
//! mag_inclination_deg = 65.0
//!
//! [trajectory]
//! kind = "multipose"
//! poses = 36
//! hold_s = 3.0
//! slew_s = 2.0
//!
//! [temperature]
//! kind = "warm_up"
//! start_c = 5.0
//! end_c = 60.0
//! tau_s = 300.0
//!
//! [imu]
//! preset = "typical_mems"      # start from a preset, override below
//! [imu.gyro.noise]
//! white_deg_s_sqrt_hz = 0.005
//!
//! [[disturbances]]
//! start_s = 20.0
//! end_s = 30.0
//! field = { kind = "dipole", moment_a_m2 = [0.0, 0.0, 0.5], position_m = [0.15, 0.0, 0.0] }
//! ```
//!
//! `preset` in `[imu]` is understood by [`SimConfig::from_toml_str`] only: the preset is
//! written out and the given tables are merged into it key by key. Without `[imu]` the sensor
//! is [ideal](ImuErrors::ideal).

use crate::disturbance::{DisturbanceField, MagDisturbance};
use crate::earth::EarthModel;
use crate::error::SimError;
use crate::imu_errors::{ImuErrors, ImuPreset};
use crate::temperature::TemperatureProfile;
use crate::trajectory::Trajectory;
use crate::trajectory::gait::{Carry, Gait, GaitConfig, StepShape, Turn};
use crate::trajectory::multipose::{ferraris, multipose};
use crate::trajectory::poses::{Pose, PoseSequence};
use crate::trajectory::random::{RandomMotion, RandomMotionConfig};
use crate::trajectory::rotations::{AxisRotations, AxisRotationsConfig};
use crate::trajectory::vehicle::{Vehicle, VehicleConfig};
use nalgebra::UnitQuaternion;
use serde::{Deserialize, Serialize};

/// The names accepted by [`SimConfig::scenario`].
pub const SCENARIOS: [&str; 11] = [
    "static",
    "multipose",
    "ferraris",
    "rotations",
    "random",
    "vehicle",
    "magnet",
    "gait-pocket",
    "gait-swinging",
    "running",
    "attached-magnet",
];

/// Which trajectory to simulate, with its parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TrajectoryConfig {
    /// [`PoseSequence`]: poses with hold times, rest-to-rest rotations of `slew_s` between.
    Static {
        /// The poses, in order.
        poses: Vec<Pose>,
        /// Rotation time between poses, s.
        #[serde(default = "default_slew_s")]
        slew_s: f64,
    },
    /// [`multipose`]: `poses` attitudes over the sphere.
    Multipose {
        /// Number of poses. Default 36.
        #[serde(default = "default_poses")]
        poses: usize,
        /// Hold time per pose, s. Default 3.
        #[serde(default = "default_hold_s")]
        hold_s: f64,
        /// Rotation time between poses, s. Default 2.
        #[serde(default = "default_slew_s")]
        slew_s: f64,
    },
    /// [`ferraris`]: six positions and three turns.
    Ferraris {
        /// Hold time per position, s. Default 3.
        #[serde(default = "default_hold_s")]
        hold_s: f64,
        /// Rotation time between positions, s. Default 2.
        #[serde(default = "default_slew_s")]
        slew_s: f64,
        /// Duration of each 360° turn, s. Default 8.
        #[serde(default = "default_turn_s")]
        turn_s: f64,
    },
    /// [`AxisRotations`] from the level attitude.
    Rotations(AxisRotationsConfig),
    /// [`RandomMotion`] from the level attitude (drawn from the simulation seed).
    Random(RandomMotionConfig),
    /// [`Vehicle`].
    Vehicle(VehicleConfig),
    /// [`Gait`]: a pedestrian walking or running, the sensor on a swinging limb.
    Gait(GaitConfig),
}

fn default_slew_s() -> f64 {
    2.0
}
fn default_hold_s() -> f64 {
    3.0
}
fn default_poses() -> usize {
    36
}
fn default_turn_s() -> f64 {
    8.0
}

impl Default for TrajectoryConfig {
    /// A level sensor at rest for 60 s.
    fn default() -> Self {
        TrajectoryConfig::Static {
            poses: vec![Pose::new(0.0, 0.0, 0.0, 60.0)],
            slew_s: default_slew_s(),
        }
    }
}

impl TrajectoryConfig {
    /// Builds the trajectory; `seed` is used by the random motion only, which is also made at
    /// least `min_duration_s` long (so that a longer simulation does not run past its end).
    pub fn build(
        &self,
        earth: &EarthModel,
        seed: u64,
        min_duration_s: Option<f64>,
    ) -> Result<Box<dyn Trajectory>, SimError> {
        let level = UnitQuaternion::identity();
        Ok(match self {
            TrajectoryConfig::Static { poses, slew_s } => {
                Box::new(PoseSequence::from_poses(poses, *slew_s)?)
            }
            TrajectoryConfig::Multipose {
                poses,
                hold_s,
                slew_s,
            } => Box::new(multipose(*poses, *hold_s, *slew_s)?),
            TrajectoryConfig::Ferraris {
                hold_s,
                slew_s,
                turn_s,
            } => Box::new(ferraris(*hold_s, *slew_s, *turn_s)?),
            TrajectoryConfig::Rotations(c) => Box::new(AxisRotations::new(level, c)?),
            TrajectoryConfig::Random(c) => {
                let mut c = *c;
                if let Some(d) = min_duration_s.filter(|d| d.is_finite()) {
                    c.duration_s = c.duration_s.max(d);
                }
                Box::new(RandomMotion::new(level, &c, seed)?)
            }
            TrajectoryConfig::Vehicle(c) => Box::new(Vehicle::new(c, earth)?),
            TrajectoryConfig::Gait(c) => Box::new(Gait::new(c, earth)?),
        })
    }
}

/// Everything a simulation needs. All fields have defaults (`#[serde(default)]`): a level,
/// ideal sensor at rest for 60 s at 100 Hz in NED, seed 0.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimConfig {
    /// Seed of every random draw. Default 0.
    pub seed: u64,
    /// IMU (gyro and accelerometer) sample rate, Hz. Default 100.
    pub rate_hz: f64,
    /// Magnetometer rate, Hz, at most `rate_hz`; samples between have no magnetometer reading.
    /// Default: `rate_hz`.
    pub mag_rate_hz: Option<f64>,
    /// Length of the simulation, s. Default: the trajectory's length.
    pub duration_s: Option<f64>,
    /// Standard deviation of the time-stamp error added to the raw time stamps, s. The sensor
    /// samples at the exact nominal instants (the truth); only the logged stamps jitter.
    /// Default 0.
    pub timestamp_jitter_s: f64,
    /// Gravity and field.
    pub earth: EarthModel,
    /// The motion.
    pub trajectory: TrajectoryConfig,
    /// Sensor temperature over time. Default constant 25 °C.
    pub temperature: TemperatureProfile,
    /// Sensor errors and noise. Default ideal.
    pub imu: ImuErrors,
    /// Magnetic disturbances. Default none.
    pub disturbances: Vec<MagDisturbance>,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            seed: 0,
            rate_hz: 100.0,
            mag_rate_hz: None,
            duration_s: None,
            timestamp_jitter_s: 0.0,
            earth: EarthModel::default(),
            trajectory: TrajectoryConfig::default(),
            temperature: TemperatureProfile::default(),
            imu: ImuErrors::ideal(),
            disturbances: Vec::new(),
        }
    }
}

fn merge(base: &mut toml::Value, over: toml::Value) {
    match (base, over) {
        (toml::Value::Table(b), toml::Value::Table(o)) => {
            for (k, v) in o {
                match b.get_mut(&k) {
                    Some(slot) => merge(slot, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (slot, v) => *slot = v,
    }
}

impl SimConfig {
    /// Parses a TOML configuration (see the [module documentation](self)), resolving
    /// `imu.preset`, and validates the scalar fields.
    pub fn from_toml_str(s: &str) -> Result<Self, SimError> {
        let mut table: toml::Table = toml::from_str(s)?;
        if let Some(toml::Value::Table(imu)) = table.get_mut("imu")
            && let Some(p) = imu.remove("preset")
        {
            let preset: ImuPreset = p.try_into()?;
            let mut base = toml::Value::try_from(preset.errors())
                .map_err(|e| SimError::invalid("imu.preset", e.to_string()))?;
            merge(&mut base, toml::Value::Table(imu.clone()));
            table.insert("imu".into(), base);
        }
        let cfg: SimConfig = toml::Value::Table(table).try_into()?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// The configuration as TOML (presets written out).
    pub fn to_toml_string(&self) -> Result<String, SimError> {
        toml::to_string(self).map_err(|e| SimError::invalid("config", e.to_string()))
    }

    /// Checks rates, durations and the earth, temperature and disturbance parameters.
    pub fn validate(&self) -> Result<(), SimError> {
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0) {
            return Err(SimError::invalid("rate_hz", "must be finite and > 0"));
        }
        if let Some(m) = self.mag_rate_hz
            && !(m.is_finite() && m > 0.0 && m <= self.rate_hz)
        {
            return Err(SimError::invalid(
                "mag_rate_hz",
                "must be > 0 and ≤ rate_hz",
            ));
        }
        if let Some(d) = self.duration_s
            && !(d.is_finite() && d >= 0.0)
        {
            return Err(SimError::invalid("duration_s", "must be finite and ≥ 0"));
        }
        if !(self.timestamp_jitter_s.is_finite() && self.timestamp_jitter_s >= 0.0) {
            return Err(SimError::invalid(
                "timestamp_jitter_s",
                "must be finite and ≥ 0",
            ));
        }
        self.earth.validate()?;
        self.imu.mag.validate()?;
        self.temperature.validate()?;
        for d in &self.disturbances {
            d.validate()?;
        }
        Ok(())
    }

    /// A ready-made scenario (one of [`SCENARIOS`]); all at 100 Hz with the magnetometer at
    /// 50 Hz, NED, seed 1. The first seven use the typical MEMS preset:
    ///
    /// * `static` — level 20 s, rolled 30° 20 s, pitched −45° and yawed 90° 20 s (2 s slews);
    /// * `multipose` — 36 poses over the sphere, 3 s each, 2 s rotations between;
    /// * `ferraris` — six positions (3 s) and three 360° turns (8 s);
    /// * `rotations` — ±90 °/s for 8 s about each axis;
    /// * `random` — 60 s of random motion, 60 °/s and 1 m/s² RMS per axis, 2 Hz bandwidth;
    /// * `vehicle` — accelerate to 20 m/s, 30 s coordinated turn at 0.3 g, brake;
    /// * `magnet` — level at rest 60 s, a 0.5 A·m² magnet 15 cm away from 20 s to 40 s.
    ///
    /// The failure modes of phone data (issue 9) use the [phone](ImuErrors::phone) preset
    /// (feed their raw output to a filter as it is):
    ///
    /// * `gait-pocket` — [`Self::walk`] with the phone in a trouser pocket
    ///   ([`Carry::pocket`]: thigh ±30° at the stride frequency);
    /// * `gait-swinging` — the same walk with the phone in a hand swinging ±35° on a 0.6 m arm
    ///   ([`Carry::swinging_hand`]);
    /// * `running` — [`Self::run`], the phone in the hand of a bent arm; the ±2 g
    ///   accelerometer clips at every stance;
    /// * `attached-magnet` — 120 s of random rotation (45 °/s RMS per axis, 1 Hz bandwidth,
    ///   0.5 m/s² RMS, 5 s start-up) with a magnet fixed to the phone from 40 s on: a constant sensor-frame
    ///   field of (25, −30, 20) µT (44 µT, as strong as the 50 µT earth field; a magnetic case
    ///   or mount is an uncalibrated hard iron).
    pub fn scenario(name: &str) -> Result<Self, SimError> {
        let base = SimConfig {
            seed: 1,
            mag_rate_hz: Some(50.0),
            imu: ImuErrors::typical_mems(),
            ..SimConfig::default()
        };
        let phone = SimConfig {
            imu: ImuErrors::phone(),
            ..base.clone()
        };
        let trajectory = match name {
            "static" => TrajectoryConfig::Static {
                poses: vec![
                    Pose::new(0.0, 0.0, 0.0, 20.0),
                    Pose::new(0.0, 0.0, 30.0, 20.0),
                    Pose::new(90.0, -45.0, 0.0, 20.0),
                ],
                slew_s: 2.0,
            },
            "multipose" => TrajectoryConfig::Multipose {
                poses: 36,
                hold_s: 3.0,
                slew_s: 2.0,
            },
            "ferraris" => TrajectoryConfig::Ferraris {
                hold_s: 3.0,
                slew_s: 2.0,
                turn_s: 8.0,
            },
            "rotations" => TrajectoryConfig::Rotations(AxisRotationsConfig::default()),
            "random" => TrajectoryConfig::Random(RandomMotionConfig::default()),
            "vehicle" => TrajectoryConfig::Vehicle(VehicleConfig::default()),
            "magnet" => {
                return Ok(SimConfig {
                    disturbances: vec![MagDisturbance {
                        start_s: 20.0,
                        end_s: 40.0,
                        field: DisturbanceField::Dipole {
                            moment_a_m2: [0.0, 0.0, 0.5],
                            position_m: [0.15, 0.0, 0.0],
                        },
                    }],
                    ..base
                });
            }
            "gait-pocket" | "gait-swinging" | "running" => {
                let trajectory = TrajectoryConfig::Gait(match name {
                    "gait-pocket" => Self::walk(Carry::pocket()),
                    "gait-swinging" => Self::walk(Carry::swinging_hand(35.0)),
                    _ => Self::run(),
                });
                return Ok(SimConfig {
                    trajectory,
                    ..phone
                });
            }
            "attached-magnet" => {
                return Ok(SimConfig {
                    trajectory: TrajectoryConfig::Random(RandomMotionConfig {
                        duration_s: 120.0,
                        rate_rms_deg_s: 45.0,
                        accel_rms_m_s2: 0.5,
                        bandwidth_hz: 1.0,
                        // A slow start: the envelope's derivatives times the slowest position
                        // tones (metres at 0.05 Hz) would otherwise jolt the first second.
                        startup_s: 5.0,
                        ..RandomMotionConfig::default()
                    }),
                    disturbances: vec![MagDisturbance {
                        start_s: 40.0,
                        // Stays on the phone whatever --duration asks.
                        end_s: 1e9,
                        field: DisturbanceField::SensorOffset {
                            field_ut: [25.0, -30.0, 20.0],
                        },
                    }],
                    ..phone
                });
            }
            other => return Err(SimError::UnknownScenario(other.to_string())),
        };
        Ok(SimConfig { trajectory, ..base })
    }

    /// The walk of `gait-pocket` and `gait-swinging`: 5 s standing, 110 s of walking (2 s to
    /// start and to stop), 5 s standing; 1.9 steps/s at 1.35 m/s (the preferred cadence and
    /// speed of adults, about 1.8–2 steps/s and 1.3–1.4 m/s: Bohannon, "Comfortable and
    /// maximum walking speed of adults aged 20–79 years", Age and Ageing 26(1), 1997); a
    /// vertical bounce of ±0.35 g per step (trunk accelerometers read about ±0.3–0.5 g,
    /// Zijlstra & Hof 2003), with a 0.5 g heel-strike pulse of 15 ms; a forward-speed
    /// oscillation of ±0.15 m/s (±0.17 g at 1.9 Hz, the size of the measured fore-aft trunk
    /// acceleration); a sideways sway of ±2.5 cm per stride; turns of +90° (at 25 s, 2 s long),
    /// +180° (45 s, 3 s), −90° (70 s, 2 s) and −180° (90 s, 3 s).
    pub fn walk(carry: Carry) -> GaitConfig {
        GaitConfig {
            turns: Self::turns(2.0, 3.0),
            carry,
            ..GaitConfig::default()
        }
    }

    /// The run of `running`: the timing of [`Self::walk`] at 2.8 steps/s and 3 m/s (a jog:
    /// Cavanagh & Kram, "Stride length in distance running", Med. Sci. Sports Exerc. 21(4),
    /// 1989, report 1.4 strides/s near 3–4 m/s); stance for 60 % of each step (0.21 s of
    /// contact: Cavanagh & Lafortune, "Ground reaction forces in distance running",
    /// J. Biomech. 13(5), 1980, measured ≈ 0.2 s), so the ground force peaks at 2.6 body
    /// weights and the vertical acceleration swings from −1 g in flight to +1.6 g; a 1 g
    /// landing impact of 10 ms; speed ±0.3 m/s (braking, then propulsion, slowest at
    /// mid-stance); the phone in the hand of a bent arm (0.3 m below and 0.25 m in front of
    /// the shoulder) swinging ±30° per stride; the same turns, 3 s (90°) and 4 s (180°) long.
    pub fn run() -> GaitConfig {
        GaitConfig {
            step_hz: 2.8,
            speed_m_s: 3.0,
            speed_swing_m_s: 0.3,
            // Slowest (cos = −1) at mid-stance, 30 % into the step: 180° − 0.3 · 360°.
            speed_phase_deg: 72.0,
            sway_m: 0.02,
            shape: StepShape::Run {
                stance_fraction: 0.6,
            },
            impact_g: 1.0,
            impact_s: 0.01,
            turns: Self::turns(3.0, 4.0),
            carry: Carry {
                swing_deg: 30.0,
                arm_m: 0.3,
                reach_m: 0.25,
                ..Carry::swinging_hand(30.0)
            },
            ..GaitConfig::default()
        }
    }

    fn turns(quarter_s: f64, half_s: f64) -> Vec<Turn> {
        [
            (25.0, 90.0, quarter_s),
            (45.0, 180.0, half_s),
            (70.0, -90.0, quarter_s),
            (90.0, -180.0, half_s),
        ]
        .into_iter()
        .map(|(at_s, angle_deg, duration_s)| Turn {
            at_s,
            angle_deg,
            duration_s,
        })
        .collect()
    }
}
