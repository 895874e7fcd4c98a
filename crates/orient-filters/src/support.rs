//! Plumbing shared by the CH Robotics modes and the reference filters: sample validation, the
//! time step from the samples' own time stamps, initial attitude from accelerometer and
//! magnetometer (TRIAD), the magnetic reference computed from the measured field, the
//! earth-to-body rotation of a reference vector with its Jacobian, and the [`Estimate`] builder.

use nalgebra::{Matrix3x4, Quaternion, UnitQuaternion, Vector3};
use orient_core::attitude::Euler;
use orient_core::filter::{Estimate, FilterFlags};
use orient_core::frame::EarthFrame;
use orient_core::{ImuSample, Real};

/// The inputs of one sample after validation.
pub(crate) struct Inputs<T: Real> {
    /// Body rate, rad/s.
    pub gyr: Vector3<T>,
    /// Specific force, m/s².
    pub acc: Vector3<T>,
    /// Magnetic field, any unit; `None` if absent or non-finite.
    pub mag: Option<Vector3<T>>,
}

impl<T: Real> Inputs<T> {
    /// Validates a sample. Returns `None` (and sets `sample_rejected`) when the time stamp, the
    /// gyro or the accelerometer is not finite. A non-finite magnetometer alone drops the
    /// magnetometer for this sample and sets `mag_disturbed`.
    pub fn check(s: &ImuSample<T>, flags: &mut FilterFlags) -> Option<Self> {
        let fin = |v: &Vector3<T>| v.iter().all(|x| x.is_finite());
        if !(s.t_s.is_finite() && fin(&s.gyr) && fin(&s.acc)) {
            flags.sample_rejected = true;
            return None;
        }
        let mag = match s.mag {
            Some(m) if fin(&m) => Some(m),
            Some(_) => {
                flags.mag_disturbed = true;
                None
            }
            None => None,
        };
        Some(Self {
            gyr: s.gyr,
            acc: s.acc,
            mag,
        })
    }
}

/// The outcome of one time step.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Step {
    /// Time over which the gyro is integrated, s (zero on a gap).
    pub dt_gyro: f64,
    /// Time step that scales the corrections, s: the sample's own step, or on a gap the last
    /// regular step (zero before there was one).
    pub dt_corr: f64,
    /// The step was a gap (zero, negative or longer than the limit).
    pub gap: bool,
}

/// Derives the time step from the samples' own time stamps.
///
/// A zero or negative step (repeated or backwards time stamp) and a step longer than `max_dt_s`
/// are gaps: the gyro is not integrated over them (what happened during the gap is unknown), the
/// corrections run with the last regular step, and the new time stamp becomes the reference.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct SampleClock {
    last_t_s: Option<f64>,
    last_dt_s: f64,
}

impl SampleClock {
    /// Forgets the time reference.
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// The step to the sample at `t_s`. The very first sample is not a gap but has no step.
    pub fn step(&mut self, t_s: f64, max_dt_s: f64) -> Step {
        let prev = self.last_t_s.replace(t_s);
        let Some(prev) = prev else {
            return Step {
                dt_gyro: 0.0,
                dt_corr: 0.0,
                gap: false,
            };
        };
        let dt = t_s - prev;
        if dt > 0.0 && dt <= max_dt_s {
            self.last_dt_s = dt;
            Step {
                dt_gyro: dt,
                dt_corr: dt,
                gap: false,
            }
        } else {
            Step {
                dt_gyro: 0.0,
                dt_corr: self.last_dt_s,
                gap: true,
            }
        }
    }
}

/// A validated sample with its time step, ready for a filter step.
pub(crate) struct Prepared<T: Real> {
    /// The validated inputs.
    pub inp: Inputs<T>,
    /// The magnetometer, if present and enabled.
    pub mag: Option<Vector3<T>>,
    /// The time step.
    pub step: Step,
    /// The flags so far (rejections of this sample, time gap).
    pub flags: FilterFlags,
}

/// The common start of every step of the reference filters and CH Robotics modes: validate the
/// sample, take its time step from `clock`, drop the magnetometer when `use_mag` is off. An
/// unusable sample returns `Err` with the previous estimate flagged `sample_rejected`.
pub(crate) fn prepare<T: Real>(
    sample: &ImuSample<T>,
    clock: &mut SampleClock,
    last: &Option<Estimate<T>>,
    frame: EarthFrame,
    max_dt_s: f64,
    use_mag: bool,
) -> Result<Prepared<T>, Estimate<T>> {
    let mut flags = FilterFlags::default();
    let Some(inp) = Inputs::check(sample, &mut flags) else {
        return Err(rejected(last, frame));
    };
    let step = clock.step(sample.t_s, max_dt_s);
    flags.time_gap = step.gap;
    let mag = inp.mag.filter(|_| use_mag);
    Ok(Prepared {
        inp,
        mag,
        step,
        flags,
    })
}

/// The first attitude of a filter from the prepared sample (accelerometer and, if present,
/// magnetometer). `Err` is the estimate to return while no attitude can be had (the
/// accelerometer was unusable).
pub(crate) fn initial_attitude<T: Real>(
    frame: EarthFrame,
    p: &mut Prepared<T>,
) -> Result<UnitQuaternion<T>, Estimate<T>> {
    match attitude_from_acc_mag(frame, &p.inp.acc, p.mag.as_ref()) {
        Some(q) => {
            p.flags.initialised = true;
            Ok(q)
        }
        None => {
            p.flags.acc_rejected = true;
            Err(uninitialised(frame, p.flags))
        }
    }
}

/// The unit "north" axis of `frame` (magnetic north for the filters here).
pub(crate) fn north<T: Real>(frame: EarthFrame) -> Vector3<T> {
    frame.convert_vector(EarthFrame::Ned, &Vector3::x())
}

/// Normalises `v`, or `None` if its norm is below `min` or not finite.
pub(crate) fn unit<T: Real>(v: &Vector3<T>, min: T) -> Option<Vector3<T>> {
    let n = v.norm();
    if n.is_finite() && n > min {
        Some(v / n)
    } else {
        None
    }
}

/// The smallest norm a vector may have to give a direction.
pub(crate) fn tiny<T: Real>() -> T {
    T::default_epsilon().sqrt()
}

/// The attitude (sensor to `frame`) from one accelerometer reading and, if given and not
/// parallel to gravity, one magnetometer reading (TRIAD: up from the specific force, east from
/// `down × field`, north completing the triad). Without a usable magnetometer the heading is
/// set to zero in NED (sensor x axis towards north). `None` if the accelerometer reads
/// (almost) nothing, e.g. in free fall.
pub(crate) fn attitude_from_acc_mag<T: Real>(
    frame: EarthFrame,
    acc: &Vector3<T>,
    mag: Option<&Vector3<T>>,
) -> Option<UnitQuaternion<T>> {
    let up_b = unit(acc, tiny())?;
    let down_b = -up_b;
    let from_mag = mag.and_then(|m| {
        let east_b = unit(&down_b.cross(m), tiny::<T>() * m.norm())?;
        let north_b = east_b.cross(&down_b);
        // Rows of the body-to-NED matrix are the NED axes expressed in the body frame.
        let r = nalgebra::Matrix3::from_rows(&[
            north_b.transpose(),
            east_b.transpose(),
            down_b.transpose(),
        ]);
        let rot = nalgebra::Rotation3::from_matrix_unchecked(r);
        Some(UnitQuaternion::from_rotation_matrix(&rot))
    });
    let q_ned = from_mag.unwrap_or_else(|| {
        // Level sensor in NED reads (0, 0, -g): roll = atan2(-a_y, -a_z),
        // pitch = atan2(a_x, sqrt(a_y² + a_z²)).
        let roll = T::atan2(-up_b.y, -up_b.z);
        let pitch = T::atan2(up_b.x, (up_b.y * up_b.y + up_b.z * up_b.z).sqrt());
        Euler::new(T::zero(), pitch, roll).to_quaternion()
    });
    Some(frame.convert(EarthFrame::Ned, &q_ned))
}

/// The earth-frame magnetic reference computed from the measured field (Madgwick 2010, magnetic
/// distortion compensation, generalised to any frame): `h = q ⊗ m ⊗ q*`, then `b` keeps the
/// vertical component of `h` and puts its whole horizontal magnitude on the frame's north axis. In NED this is
/// `b = [√(h_x² + h_y²), 0, h_z]`; in ENU `b = [0, √(h_x² + h_y²), h_z]`.
pub(crate) fn magnetic_reference<T: Real>(
    frame: EarthFrame,
    q: &UnitQuaternion<T>,
    mag: &Vector3<T>,
) -> Vector3<T> {
    let h = q * mag;
    let up = frame.up::<T>();
    let v = h.dot(&up);
    let horiz = (h - up * v).norm();
    north::<T>(frame) * horiz + up * v
}

/// `Rᵀ(q) d` — the earth vector `d` seen in the sensor frame (`q* ⊗ d ⊗ q`) — and its Jacobian
/// with respect to the quaternion components `(w, x, y, z)` (not constrained to unit norm).
///
/// For `d = (0, 0, 1)` this is the gravity objective and its Jacobian `J_g` of Madgwick (2010).
pub(crate) fn to_body_with_jacobian<T: Real>(
    q: &Quaternion<T>,
    d: &Vector3<T>,
) -> (Vector3<T>, Matrix3x4<T>) {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    let (dx, dy, dz) = (d.x, d.y, d.z);
    let one = T::one();
    let two = T::c(2.0);
    let four = T::c(4.0);
    let f = Vector3::new(
        (one - two * (y * y + z * z)) * dx
            + two * (x * y + w * z) * dy
            + two * (x * z - w * y) * dz,
        two * (x * y - w * z) * dx
            + (one - two * (x * x + z * z)) * dy
            + two * (y * z + w * x) * dz,
        two * (x * z + w * y) * dx
            + two * (y * z - w * x) * dy
            + (one - two * (x * x + y * y)) * dz,
    );
    #[rustfmt::skip]
    let j = Matrix3x4::new(
        two * (z * dy - y * dz),
        two * (y * dy + z * dz),
        -four * y * dx + two * x * dy - two * w * dz,
        -four * z * dx + two * w * dy + two * x * dz,

        two * (x * dz - z * dx),
        two * y * dx - four * x * dy + two * w * dz,
        two * (x * dx + z * dz),
        -two * w * dx - four * z * dy + two * y * dz,

        two * (y * dx - x * dy),
        two * z * dx - two * w * dy - four * x * dz,
        two * w * dx + two * z * dy - four * y * dz,
        two * (x * dx + y * dy),
    );
    (f, j)
}

/// True when every component of the quaternion is finite and its norm is usable.
pub(crate) fn quat_ok<T: Real>(q: &Quaternion<T>) -> bool {
    q.coords.iter().all(|c| c.is_finite()) && q.norm() > tiny()
}

/// Builds the [`Estimate`] for attitude `q` and the sample's specific force `acc`.
pub(crate) fn estimate<T: Real>(
    frame: EarthFrame,
    q: &UnitQuaternion<T>,
    acc: &Vector3<T>,
    gravity_m_s2: T,
    flags: FilterFlags,
) -> Estimate<T> {
    let f_rest_earth = frame.specific_force_at_rest(gravity_m_s2);
    let lin_acc_earth = q * acc - f_rest_earth;
    let lin_acc_body = q.inverse() * lin_acc_earth;
    Estimate {
        q: *q,
        frame,
        sigma_rpy: None,
        sigma_tilt_heading: None,
        gyro_bias: None,
        lin_acc_body,
        lin_acc_earth,
        flags,
    }
}

/// The estimate before initialisation: identity attitude, zero linear acceleration.
pub(crate) fn uninitialised<T: Real>(frame: EarthFrame, flags: FilterFlags) -> Estimate<T> {
    Estimate {
        q: UnitQuaternion::identity(),
        frame,
        sigma_rpy: None,
        sigma_tilt_heading: None,
        gyro_bias: None,
        lin_acc_body: Vector3::zeros(),
        lin_acc_earth: Vector3::zeros(),
        flags,
    }
}

/// The previous estimate, returned for a rejected sample with only `sample_rejected` (and the
/// previous `initialised`) set.
pub(crate) fn rejected<T: Real>(last: &Option<Estimate<T>>, frame: EarthFrame) -> Estimate<T> {
    let mut e = last.unwrap_or_else(|| uninitialised(frame, FilterFlags::default()));
    e.flags = FilterFlags {
        initialised: e.flags.initialised,
        sample_rejected: true,
        ..FilterFlags::default()
    };
    e
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jacobian_matches_finite_differences() {
        let q = Quaternion::new(0.8_f64, 0.1, -0.4, 0.3);
        let d = Vector3::new(0.3, -0.5, 0.8);
        let (f, j) = to_body_with_jacobian(&q, &d);
        let uq = UnitQuaternion::from_quaternion(q);
        let f_ref = uq.inverse() * d;
        // f is the unnormalised form; compare at the unit quaternion.
        let (fu, _) = to_body_with_jacobian(uq.quaternion(), &d);
        assert!((fu - f_ref).norm() < 1e-12);
        let h = 1e-6;
        for k in 0..4 {
            let mut c = q.coords;
            c[(k + 3) % 4] += h; // coords are (i, j, k, w); column k is (w, x, y, z)[k]
            let (f2, _) = to_body_with_jacobian(&Quaternion::from(c), &d);
            let num = (f2 - f) / h;
            assert!((num - j.column(k)).norm() < 1e-5, "column {k}");
        }
    }

    #[test]
    fn triad_reproduces_attitude() {
        for frame in EarthFrame::ALL {
            let truth = frame.convert(
                EarthFrame::Ned,
                &Euler::from_degrees(40.0_f64, 20.0, -30.0).to_quaternion(),
            );
            let m_earth = frame.magnetic_field(50.0, 1.1, 0.0);
            let acc = truth.inverse() * frame.specific_force_at_rest(9.81);
            let mag = truth.inverse() * m_earth;
            let q = attitude_from_acc_mag(frame, &acc, Some(&mag)).unwrap();
            assert!(orient_core::attitude::angle_between(&q, &truth) < 1e-9);
        }
    }

    #[test]
    fn clock_flags_gaps() {
        let mut c = SampleClock::default();
        assert!(!c.step(0.0, 0.5).gap);
        let s = c.step(0.01, 0.5);
        assert!(!s.gap && (s.dt_gyro - 0.01).abs() < 1e-12);
        let s = c.step(0.01, 0.5);
        assert!(s.gap && s.dt_gyro == 0.0 && (s.dt_corr - 0.01).abs() < 1e-12);
        assert!(c.step(0.0, 0.5).gap);
        assert!(c.step(10.0, 0.5).gap);
        assert!(!c.step(10.01, 0.5).gap);
    }
}
