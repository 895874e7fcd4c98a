//! Attitude representations and the conversions between them.
//!
//! The quaternion type is nalgebra's [`UnitQuaternion`](nalgebra::UnitQuaternion) (Hamilton
//! algebra). nalgebra stores its coordinates as `(i, j, k, w)` internally; never index its
//! `coords` directly — go through [`quat_from_wxyz`] and [`quat_to_wxyz`], which fix the order to
//! the project's `(w, x, y, z)`.
//!
//! Every attitude here maps **sensor → earth**: `v_earth = q * v_sensor`.
//!
//! * [`quaternion`] — construction from/to `(w, x, y, z)`, sign canonicalisation, angle between
//!   attitudes, integration of a body rate.
//! * [`atan`] — the four-quadrant arctangent of the Euler-angle outputs (about one ulp, a
//!   third of the platform's cost).
//! * [`euler`] — yaw-pitch-roll (Z-Y-X) angles per CH Robotics AN-1005, with defined behaviour at
//!   gimbal lock.

pub mod atan;
pub mod euler;
pub mod quaternion;

pub use euler::Euler;
pub use quaternion::{angle_between, integrate_body_rate, quat_from_wxyz, quat_to_wxyz};
