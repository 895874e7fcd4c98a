//! Euler angles: yaw ψ, pitch θ, roll φ in the Z-Y-X order of CH Robotics AN-1005.
//!
//! The body-to-earth rotation is `R = R_z(ψ) R_y(θ) R_x(φ)`: starting from the earth frame, yaw
//! about z gives the "vehicle-1" frame, pitch about its y gives "vehicle-2", roll about its x
//! gives the body frame. Angles are in radians; yaw and roll in `(-π, π]`, pitch in `[-π/2, π/2]`.
//!
//! **Gimbal lock.** At θ = ±90° only ψ − φ (θ = +90°) or ψ + φ (θ = −90°) is defined. There
//! [`Euler::from_quaternion`] returns φ = 0 and puts the whole rotation into ψ, so the returned
//! angles always reproduce the attitude exactly.

use super::atan::{atan2, atan2_slice};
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

    /// Euler angles of a sensor-to-earth quaternion. The three angles are arctangents
    /// ([`atan2`], within about one ulp of the platform's): yaw and roll of the rotation
    /// matrix's rows, pitch of `sin θ = −R₂₀` against `cos θ = √(R₀₀² + R₁₀²)` (as accurate
    /// near ±90° as elsewhere, where `asin` is not).
    pub fn from_quaternion(q: &UnitQuaternion<T>) -> Self {
        let q = q.quaternion();
        let a = Arguments::of(q.w, q.i, q.j, q.k);
        if a.gimbal_lock() {
            return a.at_gimbal_lock();
        }
        Self::new(
            atan2(a.yaw.0, a.yaw.1),
            atan2(a.pitch.0, a.pitch.1),
            atan2(a.roll.0, a.roll.1),
        )
    }

    /// Yaw, pitch and roll in degrees (the rows of `out`, 3 per row) of the quaternions in
    /// the rows `(w, x, y, z)` of `wxyz`, over the rows both have. Bit for bit
    /// `from_quaternion(q).to_degrees()` of each row: a row of unit norm
    /// (`|‖q‖² − 1| < 2·10⁻¹²`) taken as it is, another normalised first; a row that is not
    /// finite or of norm at most 10⁻⁹ gives NaN. The arctangents of a block of rows go
    /// through [`atan2_slice`], which the compiler vectorises.
    pub fn degrees_of_wxyz_rows(wxyz: &[T], out: &mut [T]) {
        const BLOCK: usize = 32;
        let rows = (wxyz.len() / 4).min(out.len() / 3);
        let (wxyz, out) = (&wxyz[..4 * rows], &mut out[..3 * rows]);
        for (qs, os) in wxyz.chunks(4 * BLOCK).zip(out.chunks_mut(3 * BLOCK)) {
            let n = qs.len() / 4;
            let z = T::zero();
            let (mut ys, mut xs) = ([[z; BLOCK]; 3], [[z; BLOCK]; 3]);
            let mut scalar = [false; BLOCK];
            for (i, q) in qs.chunks_exact(4).enumerate() {
                let (v, unit) = unit_row(q);
                let a = Arguments::of(v.w, v.i, v.j, v.k);
                scalar[i] = !unit || a.gimbal_lock();
                for (k, (y, x)) in [a.yaw, a.pitch, a.roll].into_iter().enumerate() {
                    (ys[k][i], xs[k][i]) = (y, x);
                }
            }
            let mut angles = [[z; BLOCK]; 3];
            for k in 0..3 {
                atan2_slice(&ys[k][..n], &xs[k][..n], &mut angles[k][..n]);
            }
            for (i, o) in os.chunks_exact_mut(3).enumerate() {
                let e = if scalar[i] {
                    match unit_row(&qs[4 * i..4 * i + 4]) {
                        (v, true) => Self::from_quaternion(&UnitQuaternion::new_unchecked(v)),
                        _ => Self::new(T::c(f64::NAN), T::c(f64::NAN), T::c(f64::NAN)),
                    }
                } else {
                    Self::new(angles[0][i], angles[1][i], angles[2][i])
                };
                o.copy_from_slice(&e.to_degrees());
            }
        }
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

/// The row `(w, x, y, z)` as a unit quaternion: as it is when `|‖q‖² − 1| < 2·10⁻¹²`,
/// normalised otherwise; `false` when it is not finite or of norm at most 10⁻⁹.
#[inline(always)]
fn unit_row<T: Real>(q: &[T]) -> (nalgebra::Quaternion<T>, bool) {
    let v = nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]);
    let n2 = v.norm_squared();
    if (n2 - T::one()).abs() < T::c(2e-12) {
        (v, true)
    } else if n2.is_finite() && n2 > T::c(1e-18) {
        (v / n2.sqrt(), true)
    } else {
        (v, false)
    }
}

/// The arguments `(y, x)` of the three arctangents of [`Euler::from_quaternion`] for the
/// quaternion `(w, x, y, z)`, from the rotation matrix: yaw `(R₁₀, R₀₀)`, pitch
/// `(−R₂₀, √(R₀₀² + R₁₀²))`, roll `(R₂₁, R₂₂)`.
struct Arguments<T> {
    yaw: (T, T),
    pitch: (T, T),
    roll: (T, T),
    /// `R₀₁`, `R₁₁` for the yaw at gimbal lock.
    r01: T,
    r11: T,
}

impl<T: Real> Arguments<T> {
    #[inline(always)]
    fn of(w: T, x: T, y: T, z: T) -> Self {
        let (one, two) = (T::one(), T::c(2.0));
        let r10 = two * (w * z + x * y);
        let r00 = one - two * (y * y + z * z);
        Self {
            yaw: (r10, r00),
            pitch: (two * (w * y - z * x), (r10 * r10 + r00 * r00).sqrt()),
            roll: (two * (w * x + y * z), one - two * (x * x + y * y)),
            r01: two * (x * y - w * z),
            r11: one - two * (x * x + z * z),
        }
    }

    /// Within `√ε` of ±90° pitch, where roll and yaw are not separable.
    #[inline(always)]
    fn gimbal_lock(&self) -> bool {
        self.pitch.0.abs() >= T::one() - T::default_epsilon().sqrt()
    }

    /// Gimbal lock: roll is set to zero and yaw carries the combined angle.
    fn at_gimbal_lock(&self) -> Euler<T> {
        let pitch = if self.pitch.0 > T::zero() {
            T::frac_pi_2()
        } else {
            -T::frac_pi_2()
        };
        Euler::new(atan2(-self.r01, self.r11), pitch, T::zero())
    }
}
