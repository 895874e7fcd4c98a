//! Automatic detection of static intervals in a multi-position recording.
//!
//! Tedaldi, Pretto, Menegatti, "A robust and easy to implement method for IMU calibration
//! without external equipments", ICRA 2014, Sec. IV-A: the magnitude of the per-axis variance
//! of the accelerometer over a sliding window `t_w`,
//! `ς(t) = ‖(var_{t_w}(a_x), var_{t_w}(a_y), var_{t_w}(a_z))‖`, is compared with a threshold
//! that is a multiple of `ς_init`, the same magnitude over the initial rest period `T_init`;
//! runs of static samples shorter than a minimum length are dropped.

use crate::error::CalibError;
use nalgebra::Vector3;

/// One static interval `[start, end)` in sample indices.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StaticInterval {
    /// First sample.
    pub start: usize,
    /// One past the last sample.
    pub end: usize,
}

impl StaticInterval {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.end - self.start
    }
    /// True when the interval holds no sample.
    pub fn is_empty(&self) -> bool {
        self.end <= self.start
    }
    /// Mean of `v` over the interval.
    pub fn mean(&self, v: &[Vector3<f64>]) -> Vector3<f64> {
        let s: Vector3<f64> = v[self.start..self.end].iter().sum();
        s / self.len().max(1) as f64
    }
}

/// Options of [`detect_static`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticDetectConfig {
    /// Length of the sliding variance window `t_w`, s.
    pub window_s: f64,
    /// Duration of the initial rest period `T_init` at the start of the log, s.
    pub init_s: f64,
    /// Threshold as a multiple of `ς_init`.
    pub threshold_multiple: f64,
    /// Shortest static interval kept, s.
    pub min_interval_s: f64,
}

impl Default for StaticDetectConfig {
    fn default() -> Self {
        Self {
            window_s: 1.0,
            init_s: 30.0,
            threshold_multiple: 4.0,
            min_interval_s: 1.0,
        }
    }
}

/// The detected intervals and the numbers behind them.
#[derive(Clone, Debug, PartialEq)]
pub struct StaticDetection {
    /// Static intervals in time order (the initial rest is the first one when it is static).
    pub intervals: Vec<StaticInterval>,
    /// `ς_init`, the variance magnitude of the initial rest period (input unit²).
    pub init_variance: f64,
    /// The threshold used (input unit²).
    pub threshold: f64,
}

/// Sliding-window variance magnitude `ς` of every sample (window centred, shortened at the ends).
pub fn variance_magnitude(acc: &[Vector3<f64>], window: usize) -> Vec<f64> {
    let n = acc.len();
    if n == 0 {
        return Vec::new();
    }
    // Remove the mean first so that the prefix sums of squares stay well conditioned.
    let mean: Vector3<f64> = acc.iter().sum::<Vector3<f64>>() / n as f64;
    let mut s1 = Vec::with_capacity(n + 1);
    let mut s2 = Vec::with_capacity(n + 1);
    s1.push(Vector3::zeros());
    s2.push(Vector3::zeros());
    for a in acc {
        let d = a - mean;
        let l1 = *s1.last().unwrap() + d;
        let l2 = *s2.last().unwrap() + d.component_mul(&d);
        s1.push(l1);
        s2.push(l2);
    }
    let half = window.max(1) / 2;
    (0..n)
        .map(|i| {
            let lo = i.saturating_sub(half);
            let hi = (i + half + 1).min(n);
            let m = (hi - lo) as f64;
            let mu = (s1[hi] - s1[lo]) / m;
            let var = ((s2[hi] - s2[lo]) / m - mu.component_mul(&mu)).map(|v| v.max(0.0));
            var.norm()
        })
        .collect()
}

/// Detects the static intervals of an accelerometer log sampled at `rate_hz`; the log must
/// start with `config.init_s` seconds at rest.
pub fn detect_static(
    acc: &[Vector3<f64>],
    rate_hz: f64,
    config: &StaticDetectConfig,
) -> Result<StaticDetection, CalibError> {
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return Err(CalibError::invalid(
            format!("sample rate {rate_hz} Hz is not positive"),
            "pass the logging rate in Hz",
        ));
    }
    let cfg = config;
    if ![
        cfg.window_s,
        cfg.init_s,
        cfg.threshold_multiple,
        cfg.min_interval_s,
    ]
    .iter()
    .all(|v| v.is_finite() && *v > 0.0)
    {
        return Err(CalibError::invalid(
            "static detection options must be finite and positive",
            "use StaticDetectConfig::default() as a starting point",
        ));
    }
    crate::error::check_finite("accelerometer", acc.iter().flat_map(|a| a.iter()))?;
    let window = ((cfg.window_s * rate_hz).round() as usize).max(3);
    let n_init = (cfg.init_s * rate_hz).round() as usize;
    if n_init < window || n_init > acc.len() {
        return Err(CalibError::insufficient(
            format!(
                "the log ({} samples) is shorter than the initial rest of {} s plus one window",
                acc.len(),
                cfg.init_s
            ),
            "start the recording with the sensor at rest for T_init seconds (Tedaldi: ~50 s), \
             or lower StaticDetectConfig::init_s to the rest actually recorded",
        ));
    }
    let init_variance = {
        let seg = &acc[..n_init];
        let mu: Vector3<f64> = seg.iter().sum::<Vector3<f64>>() / n_init as f64;
        let var: Vector3<f64> = seg
            .iter()
            .map(|a| (a - mu).component_mul(&(a - mu)))
            .sum::<Vector3<f64>>()
            / n_init as f64;
        var.norm()
    };
    let threshold = cfg.threshold_multiple * init_variance.max(f64::MIN_POSITIVE);
    let sigma = variance_magnitude(acc, window);
    let min_len = ((cfg.min_interval_s * rate_hz).round() as usize).max(1);
    let mut intervals = Vec::new();
    let mut start = None;
    for (i, &s) in sigma
        .iter()
        .chain(core::iter::once(&f64::INFINITY))
        .enumerate()
    {
        let is_static = s < threshold;
        match (is_static, start) {
            (true, None) => start = Some(i),
            (false, Some(s0)) => {
                if i - s0 >= min_len {
                    intervals.push(StaticInterval { start: s0, end: i });
                }
                start = None;
            }
            _ => {}
        }
    }
    Ok(StaticDetection {
        intervals,
        init_variance,
        threshold,
    })
}

/// χ² (3 degrees of freedom) above which a gyro sample counts as moving: 16.27, exceeded by
/// a static sample with probability 0.001.
pub const GYRO_MOTION_CHI2: f64 = 16.27;

/// Moves the edges of accelerometer-detected static intervals to where the gyro says the
/// motion starts and stops.
///
/// The sliding variance window of [`detect_static`] cuts about half a window off each end of
/// every pose (samples lost), and a generous threshold lets an interval reach a few samples
/// into the slow start of the next move (samples that bias the pose mean). The gyro sees
/// rotation from its first sample: a sample is static when
/// `Σ_k ((ω_k − b_k)/σ_k)² < GYRO_MOTION_CHI2` (`b`, `σ` the gyro bias and per-sample noise at
/// rest, raw units). Each edge is first pulled in past moving samples, then pushed out over
/// static ones, by at most `max_shift` samples either way (so a hand-held session whose gyro
/// shows tremor keeps the accelerometer's intervals), never across a neighbouring interval.
pub fn refine_with_gyro(
    intervals: &[StaticInterval],
    gyr_raw: &[Vector3<f64>],
    bias: &Vector3<f64>,
    noise_sd: &Vector3<f64>,
    max_shift: usize,
) -> Result<Vec<StaticInterval>, CalibError> {
    if noise_sd.iter().any(|v| !(v.is_finite() && *v > 0.0)) || bias.iter().any(|v| !v.is_finite())
    {
        return Err(CalibError::invalid(
            "gyro bias and noise for edge refinement must be finite, noise positive",
            "estimate them from the initial rest (mean and standard deviation)",
        ));
    }
    if intervals
        .iter()
        .any(|iv| iv.is_empty() || iv.end > gyr_raw.len())
        || intervals.windows(2).any(|w| w[1].start < w[0].end)
    {
        return Err(CalibError::invalid(
            "static intervals must be non-empty, ordered, disjoint and inside the gyro log",
            "pass the intervals found by detect_static on the same log",
        ));
    }
    let still =
        |k: usize| (gyr_raw[k] - bias).component_div(noise_sd).norm_squared() < GYRO_MOTION_CHI2;
    let mut out: Vec<StaticInterval> = Vec::with_capacity(intervals.len());
    for (i, iv) in intervals.iter().enumerate() {
        let lower = out.last().map_or(0, |p| p.end);
        let upper = intervals.get(i + 1).map_or(gyr_raw.len(), |n| n.start);
        let (mut s, mut e) = (iv.start, iv.end);
        // Pull in past moving samples, keeping at least one sample.
        while s + 1 < e && iv.start + max_shift > s && !still(s) {
            s += 1;
        }
        while e > s + 1 && e + max_shift > iv.end && !still(e - 1) {
            e -= 1;
        }
        // Push out over static samples, if the edge did not move in.
        if s == iv.start {
            while s > lower && s + max_shift > iv.start && still(s - 1) {
                s -= 1;
            }
        }
        if e == iv.end {
            while e < upper && e < iv.end + max_shift && still(e) {
                e += 1;
            }
        }
        out.push(StaticInterval { start: s, end: e });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_rest_between_moves() {
        let rate = 100.0;
        let mut acc = Vec::new();
        let mut s = 7u64;
        let mut noise = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.02
        };
        // 10 s rest, 2 s motion, 4 s rest, 2 s motion, 5 s rest.
        for i in 0..2300 {
            let t = i as f64 / rate;
            let moving = (10.0..12.0).contains(&t) || (16.0..18.0).contains(&t);
            let a = if moving { (t * 7.0).sin() * 3.0 } else { 0.0 };
            acc.push(Vector3::new(a + noise(), noise(), 9.8 + noise()));
        }
        let cfg = StaticDetectConfig {
            init_s: 8.0,
            ..Default::default()
        };
        let d = detect_static(&acc, rate, &cfg).unwrap();
        assert_eq!(d.intervals.len(), 3, "{:?}", d.intervals);
        assert!(d.intervals[1].start >= 1200 && d.intervals[1].end <= 1600);
        assert!(d.intervals[1].len() > 250, "{:?}", d.intervals);
        let short = detect_static(&acc[..500], rate, &cfg).unwrap_err();
        assert_eq!(short.kind(), crate::error::ErrorKind::InsufficientData);
    }

    #[test]
    fn gyro_moves_the_edges_to_the_motion() {
        // Gyro noise σ = 1 per axis around a bias of 5; rest 0..100, rotation 100..130 (rate
        // 40), rest 130..250.
        let mut s = 11u64;
        let mut noise = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            // Uniform on ±√3: unit variance, never beyond the χ² gate on its own.
            ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0 * 3f64.sqrt() * 0.9
        };
        let bias = Vector3::repeat(5.0);
        let gyr: Vec<Vector3<f64>> = (0..250)
            .map(|k| {
                let w = if (100..130).contains(&k) { 40.0 } else { 0.0 };
                bias + Vector3::new(w + noise(), noise(), noise())
            })
            .collect();
        // The accelerometer's intervals: the first one trimmed short, the second reaching 3
        // samples into the motion.
        let ivs = [
            StaticInterval { start: 0, end: 90 },
            StaticInterval {
                start: 127,
                end: 240,
            },
        ];
        let sd = Vector3::repeat(1.0);
        let r = refine_with_gyro(&ivs, &gyr, &bias, &sd, 20).unwrap();
        assert_eq!(r[0], StaticInterval { start: 0, end: 100 });
        assert_eq!(
            r[1],
            StaticInterval {
                start: 130,
                end: 250
            }
        );
        // At most `max_shift` samples either way.
        let r = refine_with_gyro(&ivs, &gyr, &bias, &sd, 4).unwrap();
        assert_eq!(r[0].end, 94);
        assert_eq!(r[1].start, 130);
        assert_eq!(r[1].end, 244);
        // Bad inputs are refused.
        let e = refine_with_gyro(&ivs, &gyr, &bias, &Vector3::zeros(), 4).unwrap_err();
        assert_eq!(e.kind(), crate::error::ErrorKind::InvalidInput);
        let e = refine_with_gyro(&ivs, &gyr[..200], &bias, &sd, 4).unwrap_err();
        assert_eq!(e.kind(), crate::error::ErrorKind::InvalidInput);
    }
}
