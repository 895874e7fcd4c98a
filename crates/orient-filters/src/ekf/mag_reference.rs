//! Magnetic disturbance detection against a tracked reference field norm and dip angle.
//!
//! After D. Laidig and T. Seel, "VQF: Highly accurate IMU orientation estimation with bias
//! estimation and magnetic disturbance rejection", Information Fusion 91 (2023), Sec. 3.4: a
//! homogeneous earth field has a constant norm and a constant dip (angle below the horizon);
//! a field whose norm or dip leaves the tracked reference is disturbed. A new field that
//! stays stable while the sensor turns becomes the new reference, so that moving to another
//! room, or a start inside a disturbance, cannot disable the magnetometer for ever.

use orient_core::Real;

/// What the detector concluded for one magnetometer sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum MagVerdict {
    /// No reference yet (the first sample sets it): use the sample.
    Undisturbed,
    /// Norm or dip away from the reference.
    Disturbed,
    /// A new field, stable long enough, replaced the reference with this sample: use it (the
    /// heading may be far off after the disturbance, and the field's own low-pass is stale).
    NewReference,
}

/// Tracked reference norm/dip and the candidate for a new reference.
#[derive(Clone, Copy, Debug)]
pub(crate) struct MagReference<T: Real> {
    /// Reference field norm (unit of the magnetometer); `None` before the first sample.
    ref_norm: Option<T>,
    /// Reference dip, rad.
    ref_dip: T,
    /// Whether the reference was confirmed (accepted after a stable period or found
    /// undisturbed), as opposed to just taken from the first sample.
    confirmed: bool,
    /// Time the unconfirmed reference has been seen while the sensor turned, s.
    ref_time_s: T,
    cand_norm: T,
    cand_dip: T,
    cand_time_s: T,
}

impl<T: Real> MagReference<T> {
    pub(crate) fn new() -> Self {
        Self {
            ref_norm: None,
            ref_dip: T::zero(),
            confirmed: false,
            ref_time_s: T::zero(),
            cand_norm: T::zero(),
            cand_dip: T::zero(),
            cand_time_s: T::zero(),
        }
    }

    /// The tracked reference norm, once there is one.
    pub(crate) fn norm(&self) -> Option<T> {
        self.ref_norm
    }

    /// Classifies one sample of field `norm` and `dip` (rad) and updates the tracked
    /// reference. `gyr_norm_rad_s` is the bias-corrected rotation rate, `dt_s` the time since
    /// the previous magnetometer sample.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(crate) fn classify(
        &mut self,
        norm: T,
        dip: T,
        gyr_norm_rad_s: T,
        dt_s: T,
        norm_th: T,
        dip_th: T,
        ref_tau_s: T,
        new_time_s: T,
        new_first_time_s: T,
        new_min_gyr_rad_s: T,
    ) -> MagVerdict {
        let Some(ref_norm) = self.ref_norm else {
            self.ref_norm = Some(norm);
            self.ref_dip = dip;
            self.cand_norm = norm;
            self.cand_dip = dip;
            self.cand_time_s = T::zero();
            return MagVerdict::Undisturbed;
        };
        let disturbed =
            (norm - ref_norm).abs() > norm_th * ref_norm || (dip - self.ref_dip).abs() > dip_th;
        if !disturbed {
            // Follow slow changes of the undisturbed field.
            let a = (dt_s / ref_tau_s).min(T::one());
            self.ref_norm = Some(ref_norm + a * (norm - ref_norm));
            self.ref_dip += a * (dip - self.ref_dip);
            // The first reference is only a sample: it is confirmed (and a new field then has
            // to be stable for the longer time to replace it) once it has been seen for the
            // first-reference time while the sensor turned, like any new field.
            if !self.confirmed && gyr_norm_rad_s >= new_min_gyr_rad_s {
                self.ref_time_s += dt_s;
            }
            if self.ref_time_s >= new_first_time_s {
                self.confirmed = true;
            }
            self.cand_norm = norm;
            self.cand_dip = dip;
            self.cand_time_s = T::zero();
            return MagVerdict::Undisturbed;
        }
        // Disturbed: track a candidate for a new homogeneous field.
        let cand_far = (norm - self.cand_norm).abs() > norm_th * self.cand_norm
            || (dip - self.cand_dip).abs() > dip_th;
        if cand_far {
            self.cand_norm = norm;
            self.cand_dip = dip;
            self.cand_time_s = T::zero();
        } else {
            let a = (dt_s / T::one()).min(T::one());
            self.cand_norm += a * (norm - self.cand_norm);
            self.cand_dip += a * (dip - self.cand_dip);
            if gyr_norm_rad_s >= new_min_gyr_rad_s {
                self.cand_time_s += dt_s;
            }
        }
        let needed = if self.confirmed {
            new_time_s
        } else {
            new_first_time_s
        };
        if self.cand_time_s >= needed {
            self.ref_norm = Some(self.cand_norm);
            self.ref_dip = self.cand_dip;
            self.confirmed = true;
            self.cand_time_s = T::zero();
            return MagVerdict::NewReference;
        }
        MagVerdict::Disturbed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Feeds `secs` of a field (norm, dip 60°) at 100 Hz while the sensor turns at 30 °/s and
    /// returns the time of the first `Undisturbed` verdict (if any).
    fn feed(r: &mut MagReference<f64>, norm: f64, secs: f64) -> Option<f64> {
        let dt = 0.01;
        let dip = 60f64.to_radians();
        let mut first = None;
        for k in 0..(secs / dt).round() as usize {
            let v = r.classify(
                norm,
                dip,
                30f64.to_radians(),
                dt,
                0.1,
                10f64.to_radians(),
                20.0,
                20.0,
                5.0,
                20f64.to_radians(),
            );
            if v != MagVerdict::Disturbed && first.is_none() {
                first = Some(k as f64 * dt);
            }
        }
        first
    }

    #[test]
    fn a_start_inside_a_disturbance_is_replaced_after_the_first_reference_time() {
        // 2 s of a disturbed 36 µT field at the start, then the homogeneous 44 µT one: the
        // first reference was never seen for 5 s while turning, so the new field replaces it
        // after the first-reference time (5 s), not after the 20 s a confirmed one needs.
        let mut r = MagReference::new();
        assert_eq!(feed(&mut r, 36.0, 2.0), Some(0.0));
        let t = feed(&mut r, 44.0, 30.0).expect("the new field is accepted");
        assert!((4.9..5.2).contains(&t), "accepted after {t} s");
        assert!((r.norm().unwrap() - 44.0).abs() < 0.5);
    }

    #[test]
    fn a_confirmed_reference_needs_the_long_time_to_be_replaced() {
        // The start field seen for 6 s while turning is confirmed: another field must then be
        // stable for 20 s.
        let mut r = MagReference::new();
        feed(&mut r, 44.0, 6.0);
        let t = feed(&mut r, 30.0, 30.0).expect("the new field is accepted");
        assert!((19.9..20.2).contains(&t), "accepted after {t} s");
    }
}
