//! A pedestrian walking or running, with the sensor carried on a swinging limb (a thigh for a
//! trouser pocket, an arm for a hand).
//!
//! **The walker.** Its centre of mass moves along a path with heading `ψ(t)` (a [`Profile`]
//! with the configured [`Turn`]s) and forward speed `u(t) = ū(t) + Δu cos(2π f τ + φ_u)`
//! (`ū` rises from rest and falls back at the end, `f` the step frequency, `τ = t − rest_s`),
//! sways sideways by `S sin(π f τ)` (once per stride, over the stance leg) and moves vertically
//! by a periodic `z(τ)` whose second derivative, per step of phase `s = f τ mod 1`, is
//!
//! * walking ([`StepShape::Walk`]): `A cos(2π s)` — the inverted-pendulum bounce, highest at
//!   mid-stance, lowest (accelerating upwards) at heel strike (Zijlstra & Hof, "Assessment of
//!   spatio-temporal gait parameters from trunk accelerations during human walking", Gait &
//!   Posture 18(2), 2003);
//! * running ([`StepShape::Run`]): the ground reaction force of the stance (`s < d`) is a
//!   half-sine `F sin(π s / d)` (per unit mass) and the flight is free fall, so the vertical
//!   acceleration is `F sin(π s / d) − g` in stance and `−g` in flight, with `F = g π / (2 d)`
//!   so that the mean force carries the weight (the spring-mass model of running, Blickhan,
//!   "The spring-mass model for running and hopping", J. Biomech. 22(11/12), 1989);
//!
//! plus a heel-strike impact, a Gaussian pulse of peak `impact_g` and width `impact_s` at
//! `s = 0`. The vertical waveform is used as its Fourier series up to 25 Hz (below the Nyquist
//! frequency of a 100 Hz log; the mean, the 0th term, is dropped), so `z`, `ż` and `z̈` are
//! exact sums of sinusoids. Every oscillation is multiplied by a start/stop envelope `w(t)`
//! (the quintic step of [`smoothstep5`] over `startup_s`), and derivatives use the product
//! rule. The horizontal velocity is `u f̂ + l f̂⊥` (`f̂ = (cos ψ, sin ψ, 0)`, `l` the sway
//! velocity), so the acceleration is `(u̇ − l ψ̇) f̂ + (u ψ̇ + l̇) f̂⊥`; the position is its
//! integral (Gauss–Legendre, as for the vehicle) plus `z` along the up direction.
//!
//! **The limb.** It swings about the walker's lateral (earth-horizontal, body y) axis at the
//! stride frequency `f/2`: `θ(t) = w(t) (θ̄ + Θ cos(π f τ + φ))`. The sensor sits at `r` on the
//! limb (`arm_m` below the pivot and `reach_m` in front of it at `θ = 0`) with a fixed mounting
//! attitude `q_m`, so its attitude is `q = R_z(ψ) R_y(θ) q_m`, its body rate
//! `ω = q_mᵀ (R_y(θ)ᵀ ẑ ψ̇ + ŷ θ̇)`, and its position `p_c + R_z(ψ) y` with `y = R_y(θ) r`,
//! whose second derivative is `R_z(ψ) (ÿ + 2 ψ̇ ẑ × ẏ + ψ̈ ẑ × y + ψ̇² ẑ × (ẑ × y))`,
//! `ẏ = θ̇ ŷ × y`, `ÿ = θ̈ ŷ × y + θ̇² ŷ × (ŷ × y)`: the tangential and centripetal
//! accelerations of the pendulum and of the turns.

use super::{MotionState, PathIntegral, Trajectory};
use crate::earth::EarthModel;
use crate::error::SimError;
use crate::profile::{Profile, smoothstep5};
use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// The vertical motion of the centre of mass over one step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum StepShape {
    /// Walking: vertical acceleration `bounce_g · g · cos(2π s)`.
    Walk {
        /// Amplitude of the vertical acceleration, g.
        bounce_g: f64,
    },
    /// Running: a half-sine ground force for `stance_fraction` of the step, free fall for the
    /// rest.
    Run {
        /// Share of the step with a foot on the ground, in (0, 1).
        stance_fraction: f64,
    },
}

/// A change of the walking direction.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Turn {
    /// Start of the turn, s from the start of the trajectory.
    pub at_s: f64,
    /// Heading change, degrees (positive about the earth z axis).
    pub angle_deg: f64,
    /// Duration of the turn (rest-to-rest in the turn rate), s.
    pub duration_s: f64,
}

/// How the sensor is carried: on a limb swinging about the walker's lateral axis.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Carry {
    /// Amplitude of the swing, degrees. Default 30.
    pub swing_deg: f64,
    /// Mean angle of the limb during the swing, degrees. Default 0.
    pub mean_deg: f64,
    /// Phase of the swing at the first step, degrees (0: largest angle at that heel strike).
    /// Default 0.
    pub phase_deg: f64,
    /// Distance of the sensor below the pivot (hip or shoulder) at `θ = 0`, m. Default 0.2.
    pub arm_m: f64,
    /// Distance of the sensor in front of the pivot at `θ = 0`, m. Default 0.
    pub reach_m: f64,
    /// Mounting attitude of the sensor on the limb, yaw-pitch-roll (Z-Y-X), degrees.
    /// Default (−90, 0, −90): in NED, the sensor's y axis up along the limb, z forward.
    pub mount_ypr_deg: [f64; 3],
}

impl Default for Carry {
    fn default() -> Self {
        Self::pocket()
    }
}

impl Carry {
    /// A phone upright in a front trouser pocket: on the thigh 0.2 m below the hip, which swings
    /// ±30° about 5° of flexion once per stride (the thigh's sagittal angle spans about 40–50°
    /// in normal walking, Perry & Burnfield, *Gait Analysis*, 2nd ed., 2010; issue 9 asks
    /// ±30–40°), largest flexion at the heel strike of its own leg.
    pub fn pocket() -> Self {
        Self {
            swing_deg: 30.0,
            mean_deg: 5.0,
            phase_deg: 0.0,
            arm_m: 0.2,
            reach_m: 0.0,
            mount_ypr_deg: [-90.0, 0.0, -90.0],
        }
    }

    /// A phone in a hand hanging from a straight arm that swings like a pendulum, 0.6 m below
    /// the shoulder (shoulder-to-grip length of an adult, about 0.35 of the body height),
    /// ±`swing_deg`, in antiphase with the leg on the same side (Meyns, Bruijn & Duysens,
    /// "The how and why of arm swing during human walking", Gait & Posture 38(4), 2013);
    /// the long axis of the phone points down the arm, the screen outwards.
    pub fn swinging_hand(swing_deg: f64) -> Self {
        Self {
            swing_deg,
            mean_deg: 0.0,
            phase_deg: 180.0,
            arm_m: 0.6,
            reach_m: 0.0,
            mount_ypr_deg: [180.0, 0.0, 90.0],
        }
    }
}

/// Parameters of [`Gait`]. The defaults are a 2-minute walk with the sensor in a pocket.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GaitConfig {
    /// Standing still at the start and at the end, s. Default 5.
    pub rest_s: f64,
    /// Time to reach the full gait from rest, and to stop, s. Default 2.
    pub startup_s: f64,
    /// Time in motion, start-up and stop included, s. Default 110.
    pub walk_s: f64,
    /// Steps per second (twice the stride frequency), Hz. Default 1.9.
    pub step_hz: f64,
    /// Mean forward speed, m/s. Default 1.35.
    pub speed_m_s: f64,
    /// Amplitude of the forward-speed oscillation at the step frequency, m/s. Default 0.15.
    pub speed_swing_m_s: f64,
    /// Phase of the speed oscillation, degrees (0: fastest at heel strike). Default 0.
    pub speed_phase_deg: f64,
    /// Amplitude of the sideways sway at the stride frequency, m. Default 0.025.
    pub sway_m: f64,
    /// Vertical motion per step. Default walking with 0.35 g.
    pub shape: StepShape,
    /// Peak of the heel-strike impact, g. Default 0.5.
    pub impact_g: f64,
    /// Width (standard deviation) of the impact pulse, s. Default 0.015.
    pub impact_s: f64,
    /// Initial heading, degrees. Default 0.
    pub heading_deg: f64,
    /// Turns, in time order, not overlapping. Default none.
    pub turns: Vec<Turn>,
    /// How the sensor is carried. Default [`Carry::pocket`].
    pub carry: Carry,
}

impl Default for GaitConfig {
    fn default() -> Self {
        Self {
            rest_s: 5.0,
            startup_s: 2.0,
            walk_s: 110.0,
            step_hz: 1.9,
            speed_m_s: 1.35,
            speed_swing_m_s: 0.15,
            speed_phase_deg: 0.0,
            sway_m: 0.025,
            shape: StepShape::Walk { bounce_g: 0.35 },
            impact_g: 0.5,
            impact_s: 0.015,
            heading_deg: 0.0,
            turns: Vec::new(),
            carry: Carry::pocket(),
        }
    }
}

/// Highest harmonic frequency of the vertical waveform, Hz.
const MAX_HARMONIC_HZ: f64 = 25.0;
/// Samples per step of the numerical Fourier analysis of the waveform.
const FOURIER_POINTS: usize = 4096;

/// The walk (see the [module documentation](self)).
#[derive(Clone, Debug)]
pub struct Gait {
    cfg: GaitConfig,
    /// `(cos, sin)` coefficients of the vertical acceleration's harmonics 1, 2, …, m/s².
    harmonics: Vec<(f64, f64)>,
    speed: Profile,
    heading: Profile,
    up: Vector3<f64>,
    mount: UnitQuaternion<f64>,
    /// Earth-frame lever of the sensor at t = 0, so that the position starts at the origin.
    start_lever: Vector3<f64>,
    duration_s: f64,
    path: PathIntegral,
}

/// A value with its first two time derivatives.
#[derive(Clone, Copy, Debug, Default)]
struct D2 {
    v: f64,
    d: f64,
    dd: f64,
}

impl D2 {
    /// `w · x` by the product rule.
    fn times(self, x: D2) -> D2 {
        D2 {
            v: self.v * x.v,
            d: self.d * x.v + self.v * x.d,
            dd: self.dd * x.v + 2.0 * self.d * x.d + self.v * x.dd,
        }
    }
}

/// `a cos(ω t + φ)` and its derivatives.
fn cosine(a: f64, omega: f64, phase: f64, t: f64) -> D2 {
    let (s, c) = (omega * t + phase).sin_cos();
    D2 {
        v: a * c,
        d: -a * omega * s,
        dd: -a * omega * omega * c,
    }
}

impl Gait {
    /// Builds the walk for the given earth model (gravity and the up direction).
    pub fn new(cfg: &GaitConfig, earth: &EarthModel) -> Result<Self, SimError> {
        let finite_nonneg = |name, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(SimError::invalid(name, "must be finite and ≥ 0"))
            }
        };
        finite_nonneg("rest_s", cfg.rest_s)?;
        finite_nonneg("speed_m_s", cfg.speed_m_s)?;
        finite_nonneg("speed_swing_m_s", cfg.speed_swing_m_s)?;
        finite_nonneg("sway_m", cfg.sway_m)?;
        finite_nonneg("impact_g", cfg.impact_g)?;
        finite_nonneg("carry.arm_m", cfg.carry.arm_m)?;
        if !(cfg.step_hz.is_finite() && cfg.step_hz > 0.0 && cfg.step_hz <= MAX_HARMONIC_HZ) {
            return Err(SimError::invalid("step_hz", "must be in (0, 25] Hz"));
        }
        if !(cfg.startup_s.is_finite() && cfg.startup_s > 0.0) {
            return Err(SimError::invalid("startup_s", "must be finite and > 0"));
        }
        if !(cfg.walk_s.is_finite() && cfg.walk_s >= 2.0 * cfg.startup_s) {
            return Err(SimError::invalid("walk_s", "must be ≥ 2 startup_s"));
        }
        if !(cfg.impact_s.is_finite() && cfg.impact_s > 0.0) {
            return Err(SimError::invalid("impact_s", "must be finite and > 0"));
        }
        let finite = [
            cfg.speed_phase_deg,
            cfg.heading_deg,
            cfg.carry.swing_deg,
            cfg.carry.mean_deg,
            cfg.carry.phase_deg,
            cfg.carry.reach_m,
        ];
        if finite
            .iter()
            .chain(&cfg.carry.mount_ypr_deg)
            .any(|x| !x.is_finite())
        {
            return Err(SimError::invalid("gait", "angles and reach must be finite"));
        }
        let g = earth.gravity_m_s2;
        let period = 1.0 / cfg.step_hz;
        let impact = |s: f64| {
            // Phase in [−½, ½) of a step, as time from the heel strike.
            let dt = (s - s.round()) * period;
            cfg.impact_g * g * (-0.5 * (dt / cfg.impact_s).powi(2)).exp()
        };
        let body: Box<dyn Fn(f64) -> f64> = match cfg.shape {
            StepShape::Walk { bounce_g } => {
                if !bounce_g.is_finite() {
                    return Err(SimError::invalid("bounce_g", "must be finite"));
                }
                Box::new(move |s: f64| bounce_g * g * (TAU * s).cos())
            }
            StepShape::Run { stance_fraction: d } => {
                if !(d > 0.0 && d < 1.0) {
                    return Err(SimError::invalid("stance_fraction", "must be in (0, 1)"));
                }
                let force = g * PI / (2.0 * d);
                Box::new(move |s: f64| {
                    if s < d {
                        force * (PI * s / d).sin() - g
                    } else {
                        -g
                    }
                })
            }
        };
        let n_harm = (MAX_HARMONIC_HZ / cfg.step_hz).floor() as usize;
        let samples: Vec<f64> = (0..FOURIER_POINTS)
            .map(|i| {
                let s = (i as f64 + 0.5) / FOURIER_POINTS as f64;
                body(s) + impact(s)
            })
            .collect();
        let harmonics = (1..=n_harm)
            .map(|k| {
                let (mut c, mut sn) = (0.0, 0.0);
                for (i, a) in samples.iter().enumerate() {
                    let x = TAU * k as f64 * (i as f64 + 0.5) / FOURIER_POINTS as f64;
                    c += a * x.cos();
                    sn += a * x.sin();
                }
                let scale = 2.0 / FOURIER_POINTS as f64;
                (c * scale, sn * scale)
            })
            .collect();

        let walk_end = cfg.rest_s + cfg.walk_s;
        let speed = Profile::new(0.0)
            .cruise(cfg.rest_s)
            .blend_to(cfg.speed_m_s, cfg.startup_s)
            .cruise(cfg.walk_s - 2.0 * cfg.startup_s)
            .blend_to(0.0, cfg.startup_s)
            .cruise(cfg.rest_s);
        let duration_s = speed.duration_s();
        let mut heading = Profile::new(cfg.heading_deg.to_radians());
        let mut t = 0.0;
        for turn in &cfg.turns {
            let ok = turn.at_s.is_finite()
                && turn.angle_deg.is_finite()
                && turn.duration_s.is_finite()
                && turn.duration_s > 0.0
                && turn.at_s >= t
                && turn.at_s + turn.duration_s <= walk_end;
            if !ok {
                return Err(SimError::invalid(
                    "turns",
                    "each turn must start after the previous one ends, last > 0 s and end \
                     before the walk does",
                ));
            }
            heading = heading
                .cruise(turn.at_s - t)
                .move_by(turn.angle_deg.to_radians(), turn.duration_s);
            t = turn.at_s + turn.duration_s;
        }
        heading = heading.cruise(duration_s - t);
        let [y, p, r] = cfg.carry.mount_ypr_deg.map(f64::to_radians);
        let up = earth.frame.up::<f64>();
        let lever = Vector3::x() * cfg.carry.reach_m - up * cfg.carry.arm_m;
        let mut me = Self {
            cfg: cfg.clone(),
            harmonics,
            speed,
            heading,
            up,
            mount: UnitQuaternion::from_euler_angles(r, p, y),
            start_lever: UnitQuaternion::from_axis_angle(
                &Vector3::z_axis(),
                cfg.heading_deg.to_radians(),
            ) * lever,
            duration_s,
            path: PathIntegral::default(),
        };
        me.path = PathIntegral::new(duration_s, |t| me.horizontal(t).0);
        Ok(me)
    }

    /// The start/stop envelope `w(t)`.
    fn envelope(&self, t: f64) -> D2 {
        let c = &self.cfg;
        let ramp = |t0: f64| {
            let (s, ds, dds) = smoothstep5((t - t0) / c.startup_s);
            D2 {
                v: s,
                d: ds / c.startup_s,
                dd: dds / (c.startup_s * c.startup_s),
            }
        };
        let up = ramp(c.rest_s);
        let down = ramp(c.rest_s + c.walk_s - c.startup_s);
        D2 {
            v: up.v - down.v,
            d: up.d - down.d,
            dd: up.dd - down.dd,
        }
    }

    /// Time since the start of the walk, s.
    fn tau(&self, t: f64) -> f64 {
        t - self.cfg.rest_s
    }

    /// Horizontal velocity and acceleration (earth frame).
    fn horizontal(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        let c = &self.cfg;
        let w = self.envelope(t);
        let tau = self.tau(t);
        let omega = TAU * c.step_hz;
        let osc = w.times(cosine(
            c.speed_swing_m_s,
            omega,
            c.speed_phase_deg.to_radians(),
            tau,
        ));
        let mean = self.speed.eval(t);
        let (u, du) = (mean.vel + osc.v, mean.acc + osc.d);
        // Sway position S sin(ω_s τ) = S cos(ω_s τ − π/2); l is its rate.
        let sway = w.times(cosine(c.sway_m, 0.5 * omega, -0.5 * PI, tau));
        let (l, dl) = (sway.d, sway.dd);
        let hd = self.heading.eval(t);
        let (s, co) = hd.pos.sin_cos();
        let f = Vector3::new(co, s, 0.0);
        let fp = Vector3::new(-s, co, 0.0);
        (
            f * u + fp * l,
            f * (du - l * hd.vel) + fp * (u * hd.vel + dl),
        )
    }

    /// Height of the centre of mass above its mean, with derivatives.
    fn vertical(&self, t: f64) -> D2 {
        let tau = self.tau(t);
        let omega = TAU * self.cfg.step_hz;
        let mut z = D2::default();
        for (k, &(a, b)) in self.harmonics.iter().enumerate() {
            let wk = omega * (k + 1) as f64;
            let (s, c) = (wk * tau).sin_cos();
            let acc = a * c + b * s;
            z.v -= acc / (wk * wk);
            z.d += (a * s - b * c) / wk;
            z.dd += acc;
        }
        self.envelope(t).times(z)
    }

    /// The limb angle θ with derivatives, rad.
    fn limb(&self, t: f64) -> D2 {
        let c = &self.cfg.carry;
        let omega = PI * self.cfg.step_hz;
        let mut swing = cosine(
            c.swing_deg.to_radians(),
            omega,
            c.phase_deg.to_radians(),
            self.tau(t),
        );
        swing.v += c.mean_deg.to_radians();
        self.envelope(t).times(swing)
    }
}

impl Trajectory for Gait {
    fn duration_s(&self) -> f64 {
        self.duration_s
    }

    fn state(&self, t_s: f64) -> MotionState {
        let t = t_s.max(0.0);
        let (v_h, a_h) = self.horizontal(t);
        let z = self.vertical(t);
        let th = self.limb(t);
        let hd = self.heading.eval(t);
        let y_axis = Vector3::y_axis();
        let z_axis = Vector3::z_axis();
        let q_head = UnitQuaternion::from_axis_angle(&z_axis, hd.pos);
        let q_limb = UnitQuaternion::from_axis_angle(&y_axis, th.v);
        let q = q_head * q_limb * self.mount;
        let rate = self.mount.inverse()
            * (q_limb.inverse() * Vector3::new(0.0, 0.0, hd.vel) + Vector3::new(0.0, th.d, 0.0));
        let c = &self.cfg.carry;
        let r = Vector3::x() * c.reach_m - self.up * c.arm_m;
        let y = q_limb * r;
        let (yh, zh) = (y_axis.into_inner(), z_axis.into_inner());
        let dy = yh.cross(&y) * th.d;
        let ddy = yh.cross(&y) * th.dd + yh.cross(&yh.cross(&y)) * (th.d * th.d);
        let lever_vel = q_head * (dy + zh.cross(&y) * hd.vel);
        let lever_acc = q_head
            * (ddy
                + zh.cross(&dy) * (2.0 * hd.vel)
                + zh.cross(&y) * hd.acc
                + zh.cross(&zh.cross(&y)) * (hd.vel * hd.vel));
        let pos = self.path.position(t, |t| self.horizontal(t).0) + self.up * z.v + q_head * y
            - self.start_lever;
        MotionState {
            q,
            rate_rad_s: rate,
            accel_m_s2: a_h + self.up * z.dd + lever_acc,
            vel_m_s: v_h + self.up * z.d + lever_vel,
            pos_m: pos,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::{max_integration_error, max_translation_mismatch};
    use super::*;
    use orient_core::frame::EarthFrame;

    fn turns() -> Vec<Turn> {
        vec![
            Turn {
                at_s: 8.0,
                angle_deg: 90.0,
                duration_s: 2.0,
            },
            Turn {
                at_s: 12.0,
                angle_deg: -180.0,
                duration_s: 3.0,
            },
        ]
    }

    fn short(carry: Carry, shape: StepShape) -> GaitConfig {
        GaitConfig {
            rest_s: 1.0,
            walk_s: 18.0,
            turns: turns(),
            carry,
            shape,
            ..GaitConfig::default()
        }
    }

    #[test]
    fn gait_is_consistent_in_every_frame_and_carry() {
        for frame in EarthFrame::ALL {
            let earth = EarthModel {
                frame,
                ..EarthModel::default()
            };
            for cfg in [
                short(Carry::pocket(), StepShape::Walk { bounce_g: 0.35 }),
                short(
                    Carry::swinging_hand(35.0),
                    StepShape::Run {
                        stance_fraction: 0.5,
                    },
                ),
            ] {
                let g = Gait::new(&cfg, &earth).unwrap();
                // The midpoint integrator of the check is second order: 0.5 ms steps.
                let e = max_integration_error(&g, 5e-4);
                assert!(e < 1e-6, "{frame}: {e}");
                let (ev, ea) = max_translation_mismatch(&g);
                assert!(ev < 1e-5 && ea < 1e-3, "{frame}: {ev} {ea}");
                // Starts and ends at rest with the sensor where it started.
                let s0 = g.state(0.0);
                assert!(s0.pos_m.norm() < 1e-12 && s0.rate_rad_s.norm() < 1e-12);
                let end = g.state(g.duration_s());
                assert!(end.vel_m_s.norm() < 1e-9 && end.accel_m_s2.norm() < 1e-9);
                let dh = g.heading.eval(g.duration_s()).pos;
                assert!((dh + 0.5 * PI).abs() < 1e-12, "{dh}");
            }
        }
    }

    #[test]
    fn walking_has_the_requested_bounce_swing_and_pocket_attitude() {
        let earth = EarthModel::default();
        let cfg = GaitConfig {
            impact_g: 0.0,
            ..short(Carry::pocket(), StepShape::Walk { bounce_g: 0.4 })
        };
        let g = Gait::new(&cfg, &earth).unwrap();
        // Phone upright in the pocket at rest: its y axis points up (NED −z), z forward.
        let q0 = g.state(0.0).q;
        assert!((q0 * Vector3::y() - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
        assert!((q0 * Vector3::z() - Vector3::x()).norm() < 1e-12);
        let (mut z_max, mut th_max): (f64, f64) = (0.0, 0.0);
        let mut t = 4.0;
        while t < 7.9 {
            z_max = z_max.max(g.vertical(t).dd.abs());
            th_max = th_max.max(g.limb(t).v.abs());
            t += 0.001;
        }
        assert!((z_max / 9.80665 - 0.4).abs() < 1e-3, "{z_max}");
        assert!((th_max.to_degrees() - 35.0).abs() < 0.01, "{th_max}");
    }

    #[test]
    fn running_stance_peak_and_flight() {
        let earth = EarthModel::default();
        let cfg = GaitConfig {
            impact_g: 0.0,
            step_hz: 2.5,
            ..short(
                Carry::pocket(),
                StepShape::Run {
                    stance_fraction: 0.5,
                },
            )
        };
        let g = Gait::new(&cfg, &earth).unwrap();
        // The stance peak F − g = (π − 1) g for d = 0.5 (a step starts at τ = 4 s, after the
        // start-up).
        let t0 = cfg.rest_s + 4.0;
        let peak = g.vertical(t0 + 0.25 / 2.5).dd;
        let flight = g.vertical(t0 + 0.75 / 2.5).dd;
        assert!((peak / (9.80665 * (PI - 1.0)) - 1.0).abs() < 0.02, "{peak}");
        assert!((flight / -9.80665 - 1.0).abs() < 0.02, "{flight}");
        let bad = GaitConfig {
            shape: StepShape::Run {
                stance_fraction: 1.0,
            },
            ..GaitConfig::default()
        };
        assert!(Gait::new(&bad, &earth).is_err());
    }
}
