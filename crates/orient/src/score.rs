//! Scoring estimates against a reference (the BROAD metrics) and the run's flag counts.

use crate::options::{flag, opt, opt_val};
use crate::sink::flag_values;
use orient_core::UnitQuaternion;
use orient_core::filter::Estimate;
use orient_core::frame::EarthFrame;

/// Accumulates the run's statistics and, where there is a reference, the BROAD errors
/// (total, heading and inclination, over rows with movement = 1, or all rows without a
/// movement flag).
///
/// ```
/// use orient::{EarthFrame, FilterChoice, Score};
/// let mut f = FilterChoice::new("ekf", EarthFrame::Enu).build().unwrap();
/// let mut score = Score::default();
/// let s = orient::ImuSample::new(0.0, orient::Vector3::zeros(), orient::Vector3::new(0.0, 0.0, 9.81));
/// let e = f.update(&s);
/// score.add(&e, Some(&e.q), None, EarthFrame::Enu);
/// assert!(score.rmse_deg().unwrap()[0] < 1e-6);
/// ```
#[derive(Clone, Debug, Default)]
pub struct Score {
    /// Rows fused.
    pub rows: u64,
    /// Rows counted in the error metrics.
    pub scored: u64,
    sq: [f64; 3],
    /// Flag counts: rest, acc_rejected, mag_disturbed, time_gap, gyro_saturated, sample_rejected.
    pub flags: [u64; 6],
    /// Whether any row had a movement flag.
    pub has_movement: bool,
}

impl Score {
    /// Adds one estimate (in its own frame) with its reference (in `ref_frame`).
    pub fn add(
        &mut self,
        e: &Estimate<f64>,
        ref_q: Option<&UnitQuaternion<f64>>,
        movement: Option<bool>,
        ref_frame: EarthFrame,
    ) {
        self.rows += 1;
        for (i, b) in flag_values(e).into_iter().enumerate() {
            self.flags[i] += b as u64;
        }
        self.has_movement |= movement.is_some();
        if let Some(r) = ref_q
            && movement.unwrap_or(true)
        {
            let [t, h, i] = errors_rad(&e.q, e.frame, r, ref_frame);
            self.sq[0] += t * t;
            self.sq[1] += h * h;
            self.sq[2] += i * i;
            self.scored += 1;
        }
    }

    /// RMSE in degrees: total, heading, inclination; `None` without a scored row.
    pub fn rmse_deg(&self) -> Option<[f64; 3]> {
        (self.scored > 0).then(|| {
            self.sq
                .map(|s| (s / self.scored as f64).sqrt().to_degrees())
        })
    }
}

/// The BROAD errors of one attitude `q` (in `frame`) against the reference `r` (in
/// `ref_frame`), rad: total, heading, inclination.
///
/// ```
/// use orient::{EarthFrame, UnitQuaternion};
/// let q = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.1);
/// let [t, h, i] = orient::score::errors_rad(&q, EarthFrame::Enu, &UnitQuaternion::identity(), EarthFrame::Enu);
/// assert!((t - 0.1).abs() < 1e-9 && (h - 0.1).abs() < 1e-9 && i.abs() < 1e-9);
/// ```
pub fn errors_rad(
    q: &UnitQuaternion<f64>,
    frame: EarthFrame,
    r: &UnitQuaternion<f64>,
    ref_frame: EarthFrame,
) -> [f64; 3] {
    let q = ref_frame.convert(frame, q);
    let (t, h, i) = orient_bench::broad::sample_errors(&q, r);
    [t, h, i]
}

/// Plausibility of the units: the median accelerometer norm over the first rows should be
/// near gravity and the field between 10 and 100 µT; otherwise a warning names the likely
/// cause (the filter's results would be meaningless).
#[derive(Clone, Debug, Default)]
pub struct UnitCheck {
    acc: Vec<f64>,
    mag: Vec<f64>,
}

impl UnitCheck {
    const ROWS: usize = 2000;

    /// Adds one (calibrated) sample; only the first rows are kept.
    pub fn add(&mut self, s: &orient_core::ImuSample<f64>) {
        if self.acc.len() < Self::ROWS {
            self.acc.push(s.acc.norm());
            if let Some(m) = s.mag {
                self.mag.push(m.norm());
            }
        }
    }

    /// The warnings (`warning: NAME: …`), none when the units look right; `name` is the
    /// input's name (its path).
    pub fn warnings(mut self, name: &str, use_mag: bool) -> Vec<String> {
        if !use_mag {
            self.mag.clear();
        }
        let median = |v: &mut Vec<f64>| {
            v.retain(|x| x.is_finite());
            v.sort_by(f64::total_cmp);
            v.get(v.len() / 2).copied()
        };
        let mut w = Vec::new();
        if let Some(a) = median(&mut self.acc)
            && !(4.0..20.0).contains(&a)
        {
            w.push(format!(
                "warning: {name}: the accelerometer's median magnitude is {a:.3} m/s², not about \
                 9.8: check its unit ({}, or {})",
                opt_val("units", "acc=g|mg|m_s2"),
                opt("cal")
            ));
        }
        if let Some(m) = median(&mut self.mag)
            && !(10.0..100.0).contains(&m)
        {
            w.push(format!(
                "warning: {name}: the magnetometer's median magnitude is {m:.3} µT, outside the \
                 earth's 25-65 µT: check its unit ({}, or {}), or run with {}",
                opt_val("units", "mag=gauss|mgauss|nt|ut"),
                opt("cal"),
                flag("no-mag")
            ));
        }
        w
    }
}
