//! Euler angles: yaw ψ, pitch θ, roll φ in the Z-Y-X order of CH Robotics AN-1005.
//!
//! The body-to-earth rotation is `R = R_z(ψ) R_y(θ) R_x(φ)`: starting from the earth frame, yaw
//! about z gives the "vehicle-1" frame, pitch about its y gives "vehicle-2", roll about its x
//! gives the body frame. Angles are in radians; yaw and roll in `(-π, π]`, pitch in `[-π/2, π/2]`.
//!
//! **Gimbal lock.** At θ = ±90° only ψ − φ (θ = +90°) or ψ + φ (θ = −90°) is defined. There
//! [`Euler::from_quaternion`] returns φ = 0 and puts the whole rotation into ψ, so the returned
//! angles always reproduce the attitude exactly.

use super::atan::atan2;
use crate::Real;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

/// Yaw-pitch-roll angles in radians (Z-Y-X, AN-1005).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Euler<T> {
    /// Rotation about the earth z axis (heading), rad.
    pub yaw: T,
    /// Rotation about the vehicle-1 y axis, rad.
    pub pitch: T,
    /// Rotation about the body x axis, rad.
    pub roll: T,
}

impl<T: Real> Euler<T> {
    /// Angles in radians.
    pub fn new(yaw: T, pitch: T, roll: T) -> Self {
        Self { yaw, pitch, roll }
    }

    /// Angles given in degrees.
    pub fn from_degrees(yaw_deg: T, pitch_deg: T, roll_deg: T) -> Self {
        Self::new(yaw_deg.to_rad(), pitch_deg.to_rad(), roll_deg.to_rad())
    }

    /// `[yaw, pitch, roll]` in degrees.
    pub fn to_degrees(&self) -> [T; 3] {
        [self.yaw.to_deg(), self.pitch.to_deg(), self.roll.to_deg()]
    }

    /// The sensor-to-earth quaternion `q = q_z(ψ) ⊗ q_y(θ) ⊗ q_x(φ)`.
    pub fn to_quaternion(&self) -> UnitQuaternion<T> {
        let h = T::c(0.5);
        let (sy, cy) = (self.yaw * h).sin_cos();
        let (sp, cp) = (self.pitch * h).sin_cos();
        let (sr, cr) = (self.roll * h).sin_cos();
        let q = nalgebra::Quaternion::new(
            cy * cp * cr + sy * sp * sr,
            cy * cp * sr - sy * sp * cr,
            cy * sp * cr + sy * cp * sr,
            sy * cp * cr - cy * sp * sr,
        );
        UnitQuaternion::new_normalize(q)
    }

    /// The body-to-earth rotation matrix `R_z(ψ) R_y(θ) R_x(φ)`.
    pub fn to_matrix(&self) -> Matrix3<T> {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        let (sr, cr) = self.roll.sin_cos();
        Matrix3::new(
            cp * cy,
            sr * sp * cy - cr * sy,
            cr * sp * cy + sr * sy,
            cp * sy,
            sr * sp * sy + cr * cy,
            cr * sp * sy - sr * cy,
            -sp,
            sr * cp,
            cr * cp,
        )
    }

    /// Euler angles of a sensor-to-earth quaternion (the arctangents by [`atan2`], within
    /// about one ulp of the platform's).
    pub fn from_quaternion(q: &UnitQuaternion<T>) -> Self {
        let q = q.quaternion();
        let (w, x, y, z) = (q.w, q.i, q.j, q.k);
        let one = T::one();
        let two = T::c(2.0);
        let sin_pitch = two * (w * y - z * x);
        if sin_pitch.abs() >= one - T::default_epsilon().sqrt() {
            // Gimbal lock: roll is set to zero and yaw carries the combined angle.
            let pitch = if sin_pitch > T::zero() {
                T::frac_pi_2()
            } else {
                -T::frac_pi_2()
            };
            let r01 = two * (x * y - w * z);
            let r11 = one - two * (x * x + z * z);
            return Self::new(atan2(-r01, r11), pitch, T::zero());
        }
        let roll = atan2(two * (w * x + y * z), one - two * (x * x + y * y));
        let pitch = sin_pitch.asin();
        let yaw = atan2(two * (w * z + x * y), one - two * (y * y + z * z));
        Self::new(yaw, pitch, roll)
    }

    /// Euler angles of a body-to-earth rotation matrix.
    pub fn from_matrix(r: &Matrix3<T>) -> Self {
        let rot = nalgebra::Rotation3::from_matrix_unchecked(*r);
        Self::from_quaternion(&UnitQuaternion::from_rotation_matrix(&rot))
    }

    /// The Euler-angle rates `(ψ̇, θ̇, φ̇)` that a body rate `(p, q, r)` (rad/s) produces
    /// (AN-1005, eq. for the Euler kinematics). `None` within `eps` of gimbal lock, where the
    /// mapping is singular.
    pub fn rates_from_body(&self, body_rate: &Vector3<T>, eps: T) -> Option<Vector3<T>> {
        let (sr, cr) = self.roll.sin_cos();
        let cp = self.pitch.cos();
        if cp.abs() < eps {
            return None;
        }
        let tp = self.pitch.tan();
        let (p, q, r) = (body_rate.x, body_rate.y, body_rate.z);
        let roll_dot = p + q * sr * tp + r * cr * tp;
        let pitch_dot = q * cr - r * sr;
        let yaw_dot = (q * sr + r * cr) / cp;
        Some(Vector3::new(yaw_dot, pitch_dot, roll_dot))
    }
}
