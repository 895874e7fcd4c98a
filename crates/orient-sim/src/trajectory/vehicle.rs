//! A road vehicle: rest, straight acceleration, cruise, a long turn at constant lateral
//! acceleration, cruise, braking, rest.
//!
//! Speed `v(t)` and heading `ψ(t)` are smooth [`Profile`]s; the velocity is
//! `v (cos ψ, sin ψ, 0)` in the earth frame (heading about the earth z axis, measured from the
//! earth x axis: from north towards east in NED, from east towards north in ENU), so the
//! acceleration is exactly `v̇ f + v ψ̇ f⊥` (tangential plus centripetal) and the position is
//! the integral of the velocity (5-point Gauss–Legendre quadrature between
//! checkpoints 0.1 s apart, exact to rounding for these smooth profiles).
//!
//! The attitude is `q = R_z(ψ) R_x(φ)` with pitch zero. In a **coordinated** turn the sensor
//! banks so that the specific force has no lateral component (as an aircraft does):
//! `tan φ = −a_lat / (g u_z)` with `a_lat = v ψ̇` and `u_z = ±1` the z component of the up
//! direction; a car that does not bank (`coordinated = false`) keeps `φ = 0` and feels the
//! centripetal acceleration sideways. The body rate is the analytic
//! `ω = R_x(φ)ᵀ ẑ ψ̇ + x̂ φ̇`.

use super::{MotionState, PathIntegral, Trajectory};
use crate::earth::EarthModel;
use crate::error::SimError;
use crate::profile::Profile;
use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Parameters of [`Vehicle`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VehicleConfig {
    /// Rest at the start and at the end, s. Default 5.
    pub rest_s: f64,
    /// Mean forward acceleration while speeding up, m/s². Default 2.
    pub accel_m_s2: f64,
    /// Cruise speed, m/s. Default 20.
    pub speed_m_s: f64,
    /// Straight cruise before and after the turn, s. Default 5.
    pub straight_s: f64,
    /// Lateral (centripetal) acceleration in the turn, in units of g. Default 0.3.
    pub turn_g: f64,
    /// Time at constant turn rate, s. Default 30.
    pub turn_s: f64,
    /// Time to roll into and out of the turn, s. Default 2.
    pub turn_entry_s: f64,
    /// Mean deceleration while braking, m/s². Default 3.
    pub brake_m_s2: f64,
    /// Initial heading, degrees. Default 0.
    pub heading_deg: f64,
    /// Bank into the turn so that the lateral specific force vanishes. Default true.
    pub coordinated: bool,
}

impl Default for VehicleConfig {
    fn default() -> Self {
        Self {
            rest_s: 5.0,
            accel_m_s2: 2.0,
            speed_m_s: 20.0,
            straight_s: 5.0,
            turn_g: 0.3,
            turn_s: 30.0,
            turn_entry_s: 2.0,
            brake_m_s2: 3.0,
            heading_deg: 0.0,
            coordinated: true,
        }
    }
}

/// The vehicle trajectory (see the [module documentation](self)).
#[derive(Clone, Debug)]
pub struct Vehicle {
    speed: Profile,
    heading: Profile,
    /// `k` in `φ = atan(k a_lat)`, 0 when not coordinated.
    bank_gain: f64,
    duration_s: f64,
    path: PathIntegral,
}

impl Vehicle {
    /// Builds the trajectory for the given earth model (gravity and up direction).
    pub fn new(cfg: &VehicleConfig, earth: &EarthModel) -> Result<Self, SimError> {
        for (name, v) in [
            ("rest_s", cfg.rest_s),
            ("straight_s", cfg.straight_s),
            ("turn_s", cfg.turn_s),
            ("turn_entry_s", cfg.turn_entry_s),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SimError::invalid(name, "must be finite and ≥ 0"));
            }
        }
        for (name, v) in [
            ("accel_m_s2", cfg.accel_m_s2),
            ("speed_m_s", cfg.speed_m_s),
            ("brake_m_s2", cfg.brake_m_s2),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(SimError::invalid(name, "must be finite and > 0"));
            }
        }
        if !(cfg.turn_g.is_finite() && cfg.heading_deg.is_finite()) {
            return Err(SimError::invalid("turn_g", "must be finite"));
        }
        let v = cfg.speed_m_s;
        let t_acc = v / cfg.accel_m_s2;
        let t_brake = v / cfg.brake_m_s2;
        let t_turn = 2.0 * cfg.turn_entry_s + cfg.turn_s;
        let t_move = 2.0 * cfg.straight_s + t_turn;
        let speed = Profile::new(0.0)
            .cruise(cfg.rest_s)
            .blend_to(v, t_acc)
            .cruise(t_move)
            .blend_to(0.0, t_brake)
            .cruise(cfg.rest_s);
        let g = earth.gravity_m_s2;
        let psi_dot = cfg.turn_g * g / v;
        let heading = Profile::new(cfg.heading_deg.to_radians())
            .cruise(cfg.rest_s + t_acc + cfg.straight_s)
            .blend_to(psi_dot, cfg.turn_entry_s)
            .cruise(cfg.turn_s)
            .blend_to(0.0, cfg.turn_entry_s)
            .cruise(cfg.straight_s + t_brake + cfg.rest_s);
        let up_z = earth.frame.up::<f64>().z;
        let bank_gain = if cfg.coordinated {
            -1.0 / (g * up_z)
        } else {
            0.0
        };
        let mut me = Self {
            duration_s: speed.duration_s(),
            speed,
            heading,
            bank_gain,
            path: PathIntegral::default(),
        };
        me.path = PathIntegral::new(me.duration_s, |t| me.velocity(t));
        Ok(me)
    }

    fn velocity(&self, t: f64) -> Vector3<f64> {
        let v = self.speed.eval(t).vel;
        let (s, c) = self.heading.eval(t).pos.sin_cos();
        Vector3::new(v * c, v * s, 0.0)
    }
}

impl Trajectory for Vehicle {
    fn duration_s(&self) -> f64 {
        self.duration_s
    }

    fn state(&self, t_s: f64) -> MotionState {
        let t = t_s.max(0.0);
        let sp = self.speed.eval(t);
        let hd = self.heading.eval(t);
        let (s, c) = hd.pos.sin_cos();
        let fwd = Vector3::new(c, s, 0.0);
        let left = Vector3::new(-s, c, 0.0);
        let a_lat = sp.vel * hd.vel;
        let a_lat_dot = sp.acc * hd.vel + sp.vel * hd.acc;
        let k = self.bank_gain;
        let phi = (k * a_lat).atan();
        let phi_dot = k * a_lat_dot / (1.0 + (k * a_lat).powi(2));
        let q_roll = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), phi);
        let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), hd.pos) * q_roll;
        let rate =
            q_roll.inverse() * Vector3::new(0.0, 0.0, hd.vel) + Vector3::new(phi_dot, 0.0, 0.0);
        let pos = self.path.position(t, |t| self.velocity(t));
        MotionState {
            q,
            rate_rad_s: rate,
            accel_m_s2: fwd * sp.acc + left * a_lat,
            vel_m_s: fwd * sp.vel,
            pos_m: pos,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::{max_integration_error, max_translation_mismatch};
    use super::*;
    use orient_core::frame::EarthFrame;

    #[test]
    fn coordinated_turn_has_no_lateral_specific_force() {
        for frame in EarthFrame::ALL {
            let earth = EarthModel {
                frame,
                ..EarthModel::default()
            };
            let cfg = VehicleConfig::default();
            let v = Vehicle::new(&cfg, &earth).unwrap();
            let t_mid = cfg.rest_s + 10.0 + cfg.straight_s + cfg.turn_entry_s + 15.0;
            let st = v.state(t_mid);
            let f = earth.specific_force(&st.q, &st.accel_m_s2);
            assert!(f.y.abs() < 1e-9 && f.x.abs() < 1e-9, "{frame}: {f}");
            let g = earth.gravity_m_s2;
            assert!((f.norm() - g * (1.0f64 + 0.09).sqrt()).abs() < 1e-9);
            assert!((st.accel_m_s2.norm() - 0.3 * g).abs() < 1e-9);
            assert!(max_integration_error(&v, 1e-3) < 1e-6);
            let (ev, ea) = max_translation_mismatch(&v);
            assert!(ev < 1e-5 && ea < 1e-4, "{ev} {ea}");
            // Ends at rest.
            let end = v.state(v.duration_s());
            assert!(end.vel_m_s.norm() < 1e-12);
        }
    }
}
