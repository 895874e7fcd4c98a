//! Rest detection from the deviation of gyro and accelerometer from their low-pass values.
//!
//! After Laidig & Seel 2023 (VQF), Sec. 3.3: the sensor is at rest when, for a minimum time,
//! neither the gyro nor the accelerometer deviate from their low-pass filtered values by more
//! than a threshold.

use nalgebra::Vector3;
use orient_core::Real;

/// State of the rest detector.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RestDetector<T: Real> {
    gyr_lp: Vector3<T>,
    acc_lp: Vector3<T>,
    time_s: T,
    primed: bool,
}

impl<T: Real> RestDetector<T> {
    pub(crate) fn new() -> Self {
        Self {
            gyr_lp: Vector3::zeros(),
            acc_lp: Vector3::zeros(),
            time_s: T::zero(),
            primed: false,
        }
    }

    /// Restarts the detector (after a gap).
    pub(crate) fn restart(&mut self) {
        *self = Self::new();
    }

    /// Feeds one sample; returns true when the sensor is at rest. `bias` is the current
    /// gyro-bias estimate: a steady rotation about the vertical leaves both deviations small,
    /// so the bias-corrected low-pass rate must be small too.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(crate) fn update(
        &mut self,
        gyr: &Vector3<T>,
        bias: &Vector3<T>,
        acc: &Vector3<T>,
        dt_s: T,
        inv_tau_s: T,
        gyr_th: T,
        acc_th: T,
        min_s: T,
    ) -> bool {
        if !self.primed {
            self.gyr_lp = *gyr;
            self.acc_lp = *acc;
            self.primed = true;
            self.time_s = T::zero();
            return false;
        }
        let a = (dt_s * inv_tau_s).min(T::one());
        self.gyr_lp += (gyr - self.gyr_lp) * a;
        self.acc_lp += (acc - self.acc_lp) * a;
        let still = (gyr - self.gyr_lp).norm_squared() < gyr_th * gyr_th
            && (self.gyr_lp - bias).norm_squared() < gyr_th * gyr_th
            && (acc - self.acc_lp).norm_squared() < acc_th * acc_th;
        if still {
            self.time_s += dt_s;
        } else {
            self.time_s = T::zero();
        }
        self.time_s >= min_s
    }
}
