//! Time offset of the magnetometer behind the gyro, from ordinary motion data.
//!
//! Many IMUs sample the magnetometer later than the gyro (a slower internal output data rate
//! with sample-and-hold, a longer digital filter, a separate chip read later in the cycle).
//! A delay `d` turns into a heading error of `|ω|·d` while the sensor turns (15 ms at 300 °/s
//! is 4.5°), which no filter setting can remove. The delay can be estimated without any
//! reference: the earth's field is fixed in the inertial frame, so with the attitude `R(t)`
//! integrated from the gyro alone (body to inertial, unknown start) the vectors
//! `e_i = R(t_i − d)·m_i` of the magnetometer samples `m_i` taken at `t_i` must be constant
//! when `d` is the true delay. Over short horizons (tens of milliseconds) the gyro bias and
//! scale errors are negligible, and only pairs of samples between which the sensor turned
//! carry information. The cost
//!
//! ```text
//! J(d) = mean over pairs (i, j = i + horizon) of |R(t_i − d) m_i − R(t_j − d) m_j|² / |m|²
//! ```
//!
//! is evaluated on a coarse grid, then on a finer one around its minimum, and the minimum is
//! refined by a parabola through the three lowest points.
//! This is the time-offset term of the temporal calibration of J. Rehder, R. Siegwart,
//! P. Furgale, "A general approach to spatiotemporal calibration in multisensor systems",
//! IEEE Trans. Robotics 32(2), 2016, reduced to one vector sensor against the gyro, with the
//! field-constancy residual of magnetometer calibration with inertial sensors (M. Kok,
//! T. B. Schön, "Magnetometer calibration using inertial sensors", IEEE Sensors J. 16(14),
//! 2016) as the measurement.
//!
//! Sample-and-hold magnetometers repeat their last value between their own samples; only the
//! first appearance of each value is used, at the time of the row it first appears in, which
//! is also what the orientation filter does (so the estimate includes the hold time).

use crate::error::CalibError;
use nalgebra::{UnitQuaternion, Vector3};

/// Settings of [`estimate_mag_delay`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DelayConfig {
    /// Time between the two magnetometer samples of a pair, s. Default 0.07.
    pub horizon_s: f64,
    /// Largest delay searched, either sign, s. Default 0.1.
    pub max_delay_s: f64,
    /// Grid step of the coarse search, s (refined 4× finer around the minimum).
    /// Default 0.002.
    pub step_s: f64,
    /// Smallest rotation between the two samples of a pair for it to count, °. Default 2.
    pub min_rotation_deg: f64,
    /// Fewest informative pairs accepted. Default 500.
    pub min_pairs: usize,
}

impl Default for DelayConfig {
    fn default() -> Self {
        Self {
            horizon_s: 0.07,
            max_delay_s: 0.1,
            step_s: 0.002,
            min_rotation_deg: 2.0,
            min_pairs: 500,
        }
    }
}

/// Result of [`estimate_mag_delay`].
#[derive(Clone, Debug, PartialEq)]
pub struct DelayEstimate {
    /// Delay of the magnetometer behind the gyro, s (positive: the magnetometer is late).
    pub delay_s: f64,
    /// 1-σ of the delay from the spread of the estimates over 8 consecutive parts of the
    /// log, s.
    pub sigma_s: f64,
    /// RMS field-constancy residual at the estimated delay, relative to the field norm.
    pub residual_rel: f64,
    /// The same residual without any delay compensation.
    pub residual_rel_at_zero: f64,
    /// Informative pairs used.
    pub pairs: usize,
    /// The cost curve: (delay s, RMS relative residual).
    pub curve: Vec<(f64, f64)>,
}

/// Attitude (body to an arbitrary inertial frame) at every sample, from the gyro alone.
fn strapdown(t_s: &[f64], gyr: &[Vector3<f64>]) -> Vec<UnitQuaternion<f64>> {
    let mut q = UnitQuaternion::identity();
    let mut out = Vec::with_capacity(t_s.len());
    out.push(q);
    for k in 1..t_s.len() {
        let dt = t_s[k] - t_s[k - 1];
        // Trapezoidal rate over the step.
        let w = (gyr[k - 1] + gyr[k]) * 0.5;
        q *= UnitQuaternion::from_scaled_axis(w * dt);
        out.push(q);
    }
    out
}

/// The attitude at time `t` by interpolation between samples (`None` outside the log).
fn attitude_at(t_s: &[f64], q: &[UnitQuaternion<f64>], t: f64) -> Option<UnitQuaternion<f64>> {
    if !(t >= t_s[0] && t <= t_s[t_s.len() - 1]) {
        return None;
    }
    let k = t_s.partition_point(|&x| x <= t).clamp(1, t_s.len() - 1);
    let (t0, t1) = (t_s[k - 1], t_s[k]);
    let f = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
    Some(q[k - 1].nlerp(&q[k], f))
}

/// Estimates the delay of the magnetometer behind the gyro from a log with rotation (see the
/// module documentation). `mag[k]` is `None` (or repeats the previous value) in rows without
/// a new magnetometer sample. The field should be homogeneous while the sensor turns; pairs
/// with an outlying residual (a passing disturbance) are dropped.
pub fn estimate_mag_delay(
    t_s: &[f64],
    gyr: &[Vector3<f64>],
    mag: &[Option<Vector3<f64>>],
    cfg: &DelayConfig,
) -> Result<DelayEstimate, CalibError> {
    let n = t_s.len();
    if gyr.len() != n || mag.len() != n {
        return Err(CalibError::invalid(
            format!(
                "{} time stamps, {} gyro and {} magnetometer rows",
                n,
                gyr.len(),
                mag.len()
            ),
            "pass one gyro and one (possibly empty) magnetometer entry per time stamp",
        ));
    }
    let positive = cfg.horizon_s > 0.0 && cfg.max_delay_s > 0.0 && cfg.step_s > 0.0;
    if !positive {
        return Err(CalibError::invalid(
            "horizon, largest delay and step must be positive",
            "use the defaults of DelayConfig",
        ));
    }
    crate::error::check_finite("time stamps", t_s.iter())?;
    crate::error::check_finite("gyro", gyr.iter().flat_map(|v| v.iter()))?;
    if t_s.windows(2).any(|w| w[1] <= w[0]) {
        return Err(CalibError::invalid(
            "time stamps do not increase",
            "sort the log by time and remove repeated rows",
        ));
    }
    let q = strapdown(t_s, gyr);
    // First appearance of every magnetometer value.
    let mut samples: Vec<(f64, Vector3<f64>)> = Vec::new();
    let mut last: Option<Vector3<f64>> = None;
    for (k, m) in mag.iter().enumerate() {
        if let Some(m) = m.filter(|m| m.iter().all(|x| x.is_finite()) && m.norm() > 0.0) {
            if last != Some(m) {
                samples.push((t_s[k], m));
            }
            last = Some(m);
        }
    }
    // Pairs separated by the horizon, with enough rotation between them.
    let min_rot = cfg.min_rotation_deg.to_radians();
    let mut pairs: Vec<(usize, usize)> = Vec::new();
    let mut j = 0;
    for i in 0..samples.len() {
        let target = samples[i].0 + cfg.horizon_s;
        j = j.max(i + 1);
        while j < samples.len() && samples[j].0 < target {
            j += 1;
        }
        if j >= samples.len() {
            break;
        }
        let (qi, qj) = (
            attitude_at(t_s, &q, samples[i].0),
            attitude_at(t_s, &q, samples[j].0),
        );
        if let (Some(qi), Some(qj)) = (qi, qj)
            && qi.angle_to(&qj) >= min_rot
            && samples[i].0 - cfg.max_delay_s >= t_s[0]
            && samples[j].0 + cfg.max_delay_s <= t_s[n - 1]
        {
            pairs.push((i, j));
        }
    }
    let advice = "record at least a minute of turning the sensor about all axes (≥ 30 °/s) in \
                  a clean magnetic field, with the magnetometer fixed to the gyro";
    if pairs.len() < cfg.min_pairs {
        return Err(CalibError::insufficient(
            format!(
                "only {} magnetometer sample pairs {:.0} ms apart with a rotation ≥ {}° between them (need {})",
                pairs.len(),
                cfg.horizon_s * 1e3,
                cfg.min_rotation_deg,
                cfg.min_pairs
            ),
            advice,
        ));
    }
    let residual = |d: f64, &(i, j): &(usize, usize)| -> f64 {
        let (ti, mi) = samples[i];
        let (tj, mj) = samples[j];
        // Inside the log by construction of the pairs.
        let nan = Vector3::repeat(f64::NAN);
        let ei = attitude_at(t_s, &q, ti - d).map_or(nan, |r| r * mi);
        let ej = attitude_at(t_s, &q, tj - d).map_or(nan, |r| r * mj);
        let norm2 = 0.5 * (mi.norm_squared() + mj.norm_squared());
        (ei - ej).norm_squared() / norm2
    };
    // Drop pairs disturbed at zero delay (a residual far beyond the typical one).
    let r0: Vec<f64> = pairs.iter().map(|p| residual(0.0, p)).collect();
    let mut sorted = r0.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    let keep: Vec<(usize, usize)> = pairs
        .iter()
        .zip(&r0)
        .filter(|(_, r)| **r <= 9.0 * median)
        .map(|(p, _)| *p)
        .collect();
    let cost_over = |set: &[(usize, usize)], d: f64| -> f64 {
        (set.iter().map(|p| residual(d, p)).sum::<f64>() / set.len() as f64).sqrt()
    };
    let cost = |d: f64| cost_over(&keep, d);
    let steps = (cfg.max_delay_s / cfg.step_s).round() as i64;
    let curve: Vec<(f64, f64)> = (-steps..=steps)
        .map(|k| {
            let d = k as f64 * cfg.step_s;
            (d, cost(d))
        })
        .collect();
    let (kmin, _) = curve
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.1.total_cmp(&b.1.1))
        .ok_or_else(|| CalibError::insufficient("empty search grid", advice))?;
    if kmin == 0 || kmin == curve.len() - 1 {
        return Err(CalibError::degenerate(
            format!(
                "the field-constancy residual is smallest at the edge of the search (±{:.0} ms)",
                cfg.max_delay_s * 1e3
            ),
            "the magnetometer may not be rigidly fixed to the gyro (or a magnet moves with \
             the sensor); check the data, or search a wider range",
        ));
    }
    // Refinement on a grid 4× finer around a start value, then a parabola through the lowest
    // point and its neighbours.
    let refine = |set: &[(usize, usize)], centre: f64| -> f64 {
        let h = cfg.step_s / 4.0;
        let ys: Vec<f64> = (-6..=6)
            .map(|k| cost_over(set, centre + k as f64 * h))
            .collect();
        let k = (1..ys.len() - 1)
            .min_by(|&a, &b| ys[a].total_cmp(&ys[b]))
            .unwrap_or(6);
        let (y0, y1, y2) = (ys[k - 1], ys[k], ys[k + 1]);
        let denom = y0 - 2.0 * y1 + y2;
        let offset = if denom > 0.0 {
            (0.5 * (y0 - y2) / denom).clamp(-0.5, 0.5)
        } else {
            0.0
        };
        centre + (k as f64 - 6.0 + offset) * h
    };
    let delay_s = refine(&keep, curve[kmin].0);
    // Uncertainty from the spread of the estimates of 8 consecutive blocks of pairs (pairs
    // close in time share their errors, so a formula for independent pairs would be far too
    // optimistic): σ = std(block estimates) / √8.
    let blocks = 8;
    let size = keep.len() / blocks;
    let est: Vec<f64> = (0..blocks)
        .map(|b| refine(&keep[b * size..(b + 1) * size], delay_s))
        .collect();
    let mean_b = est.iter().sum::<f64>() / blocks as f64;
    let var_b = est.iter().map(|e| (e - mean_b).powi(2)).sum::<f64>() / (blocks - 1) as f64;
    let sigma_s = (var_b / blocks as f64).sqrt();
    // The residual must actually depend on the delay: 20 ms away it must have grown clearly.
    let rise = (cost(delay_s + 0.02).min(cost(delay_s - 0.02)) - cost(delay_s)) / cost(delay_s);
    let determined = rise > 1e-3 && sigma_s < 0.25 * cfg.max_delay_s; // false for NaN
    if !determined {
        return Err(CalibError::degenerate(
            "the field-constancy residual hardly changes with the delay (the rotation is too \
             slow or too small to tell the timing)",
            advice,
        ));
    }
    Ok(DelayEstimate {
        delay_s,
        sigma_s,
        residual_rel: cost(delay_s),
        residual_rel_at_zero: cost(0.0),
        pairs: keep.len(),
        curve,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sensor turning about a wandering axis in a fixed field; the magnetometer rows carry
    /// the field of `delay` earlier, held for `hold` rows.
    fn log(delay: f64, hold: usize, noise: f64) -> DelayData {
        let rate = 200.0;
        let n = (60.0 * rate) as usize;
        let t: Vec<f64> = (0..n).map(|k| k as f64 / rate).collect();
        let w = |t: f64| {
            Vector3::new(
                2.0 * (0.7 * t).sin(),
                1.5 * (1.1 * t + 1.0).sin(),
                2.5 * (0.4 * t + 2.0).cos(),
            )
        };
        let gyr: Vec<Vector3<f64>> = t.iter().map(|&t| w(t)).collect();
        // True attitude on a fine grid (the analytic rate integrated finely).
        let fine = 20;
        let mut q = UnitQuaternion::identity();
        let mut qs = vec![q];
        let h = 1.0 / rate / fine as f64;
        for k in 0..(n - 1) * fine {
            let tm = (k as f64 + 0.5) * h;
            q *= UnitQuaternion::from_scaled_axis(w(tm) * h);
            if (k + 1) % fine == 0 {
                qs.push(q);
            }
        }
        let field = Vector3::new(20.0, 0.0, -45.0);
        let mut state = 12345u64;
        let mut gauss = || {
            // Sum of uniforms: adequate test noise.
            let mut s = 0.0;
            for _ in 0..12 {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                s += (state >> 11) as f64 / (1u64 << 53) as f64;
            }
            s - 6.0
        };
        let mut mag = vec![None; n];
        let mut held = None;
        for k in 0..n {
            if k % hold == 0 {
                let td = t[k] - delay;
                held = attitude_at(&t, &qs, td)
                    .map(|r| r.inverse() * field + Vector3::from_fn(|_, _| noise * gauss()));
            }
            mag[k] = held;
        }
        DelayData { t, gyr, mag }
    }

    struct DelayData {
        t: Vec<f64>,
        gyr: Vec<Vector3<f64>>,
        mag: Vec<Option<Vector3<f64>>>,
    }

    #[test]
    fn recovers_a_known_delay() {
        for (delay, hold) in [(0.0, 1), (0.012, 1), (0.02, 2), (-0.008, 1)] {
            let d = log(delay, hold, 0.2);
            let e = estimate_mag_delay(&d.t, &d.gyr, &d.mag, &DelayConfig::default()).unwrap();
            // With a hold, the first appearance of each value is used, which is `delay` late.
            assert!(
                (e.delay_s - delay).abs() < 0.001,
                "delay {delay}: estimated {} ± {}",
                e.delay_s,
                e.sigma_s
            );
            assert!(e.sigma_s < 0.002, "σ {}", e.sigma_s);
            if delay != 0.0 {
                assert!(e.residual_rel < e.residual_rel_at_zero);
            }
        }
    }

    #[test]
    fn refuses_a_still_sensor_and_bad_input() {
        let mut d = log(0.01, 1, 0.2);
        for g in &mut d.gyr {
            *g = Vector3::zeros();
        }
        let e = estimate_mag_delay(&d.t, &d.gyr, &d.mag, &DelayConfig::default()).unwrap_err();
        assert_eq!(e.kind(), crate::ErrorKind::InsufficientData);
        assert!(e.to_string().contains("record at least a minute"), "{e}");
        let e = estimate_mag_delay(&d.t[1..], &d.gyr, &d.mag, &DelayConfig::default()).unwrap_err();
        assert_eq!(e.kind(), crate::ErrorKind::InvalidInput);
    }
}
