//! The EKF's settings, in physical units, with documented defaults.

use orient_core::frame::EarthFrame;

/// Settings of [`super::Ekf`]. Every field has a physical unit in its name; [`Default`] gives
/// the defaults used for all benchmark results (one parameter set for every trial).
///
/// ## How the noise densities set the filter's time constants
/// The accelerometer and magnetometer errors that matter for an attitude filter are not white:
/// they are slow (a hand moving for a second, a steel table leg). The filter therefore models
/// them by a noise **density** (unit/√Hz); the per-sample variance is `density² / Δt`, so the
/// filter behaves the same at every sampling rate. With a gyro noise density `σ_g` and a
/// measurement density `N`, a steady-state Kalman filter corrects with a time constant of
/// about `N / σ_g`: the defaults give ≈ 2.5 s for inclination and ≈ 15 s for heading (VQF, Laidig &
/// Seel 2023, found 3 s and 9 s best on real data with its complementary gains).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EkfSettings {
    /// Earth frame of the output attitude. Default NED.
    pub frame: EarthFrame,
    /// Magnitude of gravity, m/s². Default 9.80665 (standard gravity).
    pub gravity_m_s2: f64,
    /// Use the magnetometer (9D). `false` runs the filter in 6D: heading is gyro-only.
    /// Default `true`.
    pub use_mag: bool,

    /// Gyro white-noise density (angle random walk), °/s/√Hz. Default 0.01 (= 0.6 °/√h),
    /// a typical consumer MEMS gyro; it is the process noise of the attitude.
    pub gyro_noise_dps_rt_hz: f64,
    /// Gyro bias random walk, °/s/√s (how fast the bias may wander). Default 0.002.
    pub gyro_bias_rw_dps_rt_s: f64,
    /// Rate-proportional gyro noise (scale-factor and misalignment errors, which grow with the
    /// rotation rate), √s: the attitude process noise grows by `(k·|ω|)²·Δt`. Default 3e-3
    /// (a 0.3 % scale-factor or misalignment error that persists for about a second): at
    /// 300 °/s the attitude then becomes uncertain by about 0.9° per second. It is what keeps
    /// the tilt honest in fast rotation now that the accelerometer is weighted by its
    /// consistency (which falls in fast rotation, from the centripetal accelerations): with the
    /// earlier 3e-5 the tilt drifted by 10° on BROAD's fast rotation trials. Chosen with the
    /// consistency weight, leave-one-folder-out (crates/orient-bench/results/README.md).
    pub gyro_scale_noise_rt_s: f64,
    /// 1-σ of the gyro's per-axis scale-factor error at start, a fraction (the gyro reads
    /// `(1 + s)·ω`); the causal filter then estimates `s` online (see the module documentation).
    /// At most 0.1 (larger values are taken as 0.1, the bound of the estimate).
    /// 0 switches the estimate off (1619 instead of 1976 instructions per update on BROAD trial
    /// 06). Default 0.003, the residual the rate-proportional
    /// noise [`Self::gyro_scale_noise_rt_s`] already assumes. Held out
    /// (`crates/orient-bench/results/logo_scale.md`): every held-out folder, motion and phone
    /// picks 0.003 from the rest, except BROAD held out, which the smartphones would give
    /// 0.0015 (BROAD 1.88 against 1.84 at 0.003 and 1.98 without the estimate). BROAD's gyro
    /// reads about 0.2–0.6 % off per axis; on the smartphones the estimate moves the mean by
    /// less than 0.01°.
    pub gyro_scale_init: f64,
    /// A gyro scale-factor error known before the log (x, y, z, fractions; the gyro reads
    /// `(1 + s)·ω`): the filter divides the rate by `1 + s` from the first sample, and the
    /// causal filter's estimate starts from it. The smoother sets it to what its first, causal
    /// pass learnt over the whole log ([`Self::smoother_learns_from_log`],
    /// [`super::Ekf::learnt_settings`]), since its own forward pass does not estimate the
    /// scale. Clamped to ±[`Self::GYRO_SCALE_INIT_MAX`].
    /// Default zero.
    pub gyro_scale_known: [f64; 3],
    /// Rotation rate at which the accelerometer's gain on the bias is halved, °/s. The bias
    /// gain is faded out with `1 / (1 + (|ω|/rate)²)` (the covariance update uses the Joseph
    /// form, valid for this non-optimal gain). Default ∞ (no fade, the optimal gain). Without
    /// the lag model ([`Self::acc_lag_model`]) the filter mistook the low-pass lag for a bias
    /// in fast motion and needed a fade (20 °/s); with it, the fade only costs inclination
    /// accuracy on BROAD (mean 0.771° without, 0.820° at 100 °/s, 0.84° at 20 °/s).
    pub bias_motion_rate_dps: f64,
    /// 1-σ of the gyro bias at start, °/s: the turn-on residual of a consumer MEMS gyro after
    /// its factory (or the OS's) calibration, typically 0.1–0.3 °/s. It matters beyond the
    /// start: the bias about the vertical is observable from neither the accelerometer nor the
    /// heading-only magnetometer update, so its variance stays near this prior and sets how
    /// fast the heading uncertainty grows (and the magnetometer's weight with it). Chosen by
    /// leave-one-folder-out and leave-one-group-out over BROAD and the smartphone set
    /// (`crates/orient-bench/results/logo.md`: every held-out part picks 0.125 or 0.25 from
    /// 0.125–2). Default 0.25.
    pub gyro_bias_init_dps: f64,
    /// Gyro measurement range, °/s; samples at or beyond it are flagged as saturated and the
    /// attitude covariance is inflated. Default 2000.
    pub gyro_range_dps: f64,
    /// Extra attitude uncertainty rate while the gyro is saturated, as a fraction of the range
    /// (the true rate may exceed the clipped reading by that much). Default 0.2.
    pub gyro_saturation_excess: f64,

    /// Time constant of the low-pass filter applied to the accelerometer in the almost-inertial
    /// frame of the gyro strapdown integration (VQF's key idea: linear accelerations average
    /// out in that frame), s. Zero uses the raw accelerometer. Default 2.0.
    pub acc_lpf_tau_s: f64,
    /// Order of the accelerometer low-pass: 1 (one first-order stage of τ) or 2 (two cascaded
    /// stages of τ/2: same mean delay, −40 dB/decade). Default 1 (on BROAD both orders are
    /// within 0.02° of each other).
    pub acc_lpf_order: u8,
    /// Model the lag of the accelerometer low-pass in the tilt measurement: each stored sample
    /// was rotated into the earth frame with the attitude of its time, so the filtered vector
    /// lacks the drift `∫R dt δb` of the bias error since then and measures `δθ + J δb`
    /// (`J` the low-pass of that integral, ≈ τ R̄). Default true.
    pub acc_lag_model: bool,
    /// Density of the remaining (low-frequency) error of the filtered gravity direction, °/√Hz.
    /// Default 0.025.
    pub acc_noise_deg_rt_hz: f64,
    /// A specific force above this norm, in g, is a glitch (beyond the range of any
    /// motion-tracking accelerometer, ±16 g and less) and enters no state. Default 50.
    pub acc_outlier_g: f64,
    /// Window of the accelerometer consistency estimate, s: the filter tracks the mean square
    /// of the tilt innovation beyond what its own covariance explains (covariance matching,
    /// R. K. Mehra, "On the identification of variances and adaptive Kalman filtering", IEEE
    /// TAC 15(2), 1970), i.e. how far the low-passed gravity direction wanders from the
    /// gyro-propagated attitude. Default 10.
    pub acc_consistency_window_s: f64,
    /// Weight `k` of the accelerometer consistency in its noise density. The filter keeps a
    /// second, slower low-pass (3 τ) of the same strapdown-frame specific force; corrections
    /// rotate both with the attitude, so with gravity alone they agree whatever the tilt
    /// error, and the wander of the τ low-pass about the slower one, `σ_e²` per horizontal axis
    /// (mean over [`Self::acc_consistency_window_s`]), is the error the τ low-pass still
    /// carries. The density² becomes `acc_noise² + k·2τ·σ_e²` (a coloured error of variance `σ²`
    /// and correlation time `τ` has the low-frequency density `2σ²τ`, so `k = 1` is the
    /// physical value). The accelerometer is trusted as much as it agrees with the gyro: gait,
    /// pockets, running and vibration are weighted down without a preset, slow motions keep
    /// the nominal trust. Default 1 (the physical value; the range 0.3–3 is good on both
    /// BROAD and the smartphone set, see crates/orient-bench/results/README.md).
    pub acc_consistency_gain: f64,
    /// Deviation of the accelerometer norm from gravity at which its noise doubles, in g.
    /// The variance grows as `1 + (dev / scale)²`. The deviation is that of the *filtered*
    /// specific force (in the almost-inertial frame), so only sustained accelerations count.
    /// Default 0.2.
    pub acc_adapt_scale_g: f64,
    /// Deviation of the accelerometer norm from gravity beyond which the accelerometer update
    /// is skipped, in g. Default 0.5.
    pub acc_gate_g: f64,
    /// After this long of continuous rejection the accelerometer is used again (with the noise
    /// at the gate), so that a long acceleration cannot leave the filter on the gyro for ever,
    /// s. Default 3.0.
    pub acc_max_reject_s: f64,

    /// External aid ([`super::Ekf::aid_velocity`]): longest interval between two velocity
    /// fixes whose difference is used as the linear acceleration, s. Default 1.0 (GPS at
    /// ≥ 1 Hz).
    pub aid_max_interval_s: f64,
    /// External aid: how long a linear acceleration from the aid holds after its fix, s; after
    /// that the filter is unaided again. Default 1.0.
    pub aid_timeout_s: f64,

    /// Weight of the magnetometer heading's consistency with the gyro in its noise density,
    /// as [`Self::acc_consistency_gain`] for the accelerometer: the field is low-passed (τ =
    /// [`Self::acc_lpf_tau_s`]) in the strapdown frame and the wander of its heading about the
    /// low-pass, `σ_ψ²`, adds `k·2τ·σ_ψ²` to the heading noise density². Indoors the field
    /// direction wanders by ±10–15° as a phone walks through a building (measured on the
    /// smartphone set with the optical reference), and this wander is mostly that of the field
    /// along the path, which the low-pass at one place cannot separate from heading noise:
    /// the weight is therefore well below the physical 1. Default 0.1, chosen
    /// leave-one-folder-out (good range 0.05–0.2 on both folders).
    pub mag_consistency_gain: f64,
    /// Density of the low-frequency error of the magnetometer heading, °/√Hz. Default 0.15.
    pub mag_heading_noise_deg_rt_hz: f64,
    /// Delay of the magnetometer behind the gyro, s: each magnetometer sample is brought to
    /// the time of the gyro sample it arrives with before it is used (`m − d·ω × m`, the
    /// body-frame kinematics of an earth-fixed vector). NaN (the default) estimates it online
    /// from the heading innovations during rotation (see `Ekf::mag_delay_s`), within
    /// ±[`Self::mag_delay_max_s`]; a finite value fixes it (measure it from motion data with
    /// `orient calibrate timing`; the BROAD sensor's is 10.3 ms).
    pub mag_delay_s: f64,
    /// Memory of the online delay estimate, s of magnetometer time; learning starts after the
    /// filter has run this long. Default 15 (BROAD and the smartphones change by < 0.01° between
    /// 10 and 30).
    pub mag_delay_window_s: f64,
    /// Upper bound of the online delay estimate, s. Default 0.1 (a magnetometer sampled at
    /// 10 Hz behind a 100 Hz gyro).
    pub mag_delay_max_s: f64,
    /// Lower bound of the online delay estimate, s: a magnetometer can lead the gyro only by
    /// the gyro's own filter delay, a few ms. Default −0.02. (A field that turns with the
    /// sensor, a magnet on the device, correlates with the rotation like a negative delay.)
    pub mag_delay_min_s: f64,
    /// Magnetic declination (east of true north), °. The heading is referred to true north
    /// with it; 0 refers to magnetic north. Default 0.
    pub mag_declination_deg: f64,
    /// Relative deviation of the field norm from the tracked reference norm beyond which the
    /// field counts as disturbed. Default 0.1.
    pub mag_norm_threshold: f64,
    /// Deviation of the dip angle from the tracked reference dip beyond which the field counts
    /// as disturbed, °. Default 10.
    pub mag_dip_threshold_deg: f64,
    /// Time constant with which the reference norm and dip follow an undisturbed field, s.
    /// Default 20.
    pub mag_ref_tau_s: f64,
    /// A new field (norm and dip) that stays stable for this long while the sensor moves is
    /// accepted as the new reference, s. Default 20.
    pub mag_new_time_s: f64,
    /// The same for the first reference after start, s: the first field sample is taken as
    /// the reference, but it counts as confirmed only once it has been seen for this long
    /// while the sensor turned (a start inside a disturbance would otherwise lock the real
    /// field out for [`Self::mag_new_time_s`]). Until then a new field stable for this long
    /// replaces it. Default 5.
    pub mag_new_first_time_s: f64,
    /// Rotation rate the sensor must exceed for the time above to count, °/s (a field that is
    /// constant while the sensor turns is a real, homogeneous field). Default 20.
    pub mag_new_min_gyr_dps: f64,
    /// After this long of continuous rejection the magnetometer is used again, with its noise
    /// density multiplied by [`Self::mag_reject_noise_factor`], s. Default 60.
    pub mag_max_reject_s: f64,
    /// Noise-density factor used while recovering from a long rejection. Default 2.
    pub mag_reject_noise_factor: f64,
    /// Start window, s: for this long after the attitude is initialised, every field sample
    /// corrects the heading, whatever the disturbance detector says. The detector can only
    /// compare fields with a reference taken from the same start (a first sample, confirmed
    /// after [`Self::mag_new_first_time_s`]), which may itself be a disturbed field: rejecting
    /// by it ties the heading to the first field seen. Averaging every field of the window
    /// instead (each weighted by its measured wander, like any other) is what VQF does in its
    /// first heading time constant (its 1/N start gain; D. Laidig and T. Seel, Information
    /// Fusion 91, 2023, Sec. 3.4). The innovation gate still applies. Chosen
    /// leave-one-folder-out and leave-one-group-out (`crates/orient-bench/results/README.md`,
    /// session 12, and `logo_start.md`): 9–17 s is the good range on the smartphones (BROAD
    /// is flat), 18 s and more lets a disturbance early in a smartphone walk take over the
    /// heading; 12 is its middle. 0 switches it off. Default 12.
    pub mag_start_window_s: f64,
    /// Innovation gate of the heading update, in σ of the innovation. Default 5.
    pub mag_innovation_gate_sigma: f64,
    /// Longest rejection by the innovation gate alone (norm and dip fine), s: after it the
    /// heading is corrected again. Default 3.
    pub mag_innovation_max_reject_s: f64,

    /// Rest detection: largest deviation of the gyro from its low-pass, °/s. Default 2.
    pub rest_gyr_threshold_dps: f64,
    /// Rest detection: largest deviation of the accelerometer from its low-pass, m/s².
    /// Default 0.5.
    pub rest_acc_threshold_m_s2: f64,
    /// Rest detection: low-pass time constant, s. Default 0.5.
    pub rest_lpf_tau_s: f64,
    /// Rest detection: minimum duration before rest is declared, s. Default 1.5.
    pub rest_min_s: f64,
    /// Noise density of the gyro read as a bias measurement at rest, °/s/√Hz. Default 0.03.
    pub rest_bias_noise_dps_rt_hz: f64,

    /// A time step longer than this is a gap, s: the attitude covariance is inflated and the
    /// accelerometer low-pass restarts. Default 0.1.
    pub max_dt_s: f64,
    /// Rate uncertainty assumed across a gap (the sensor may have turned), °/s. Default 30.
    pub gap_rate_sigma_dps: f64,
    /// 1-σ of roll and pitch right after the accelerometer initialisation, °. Default 3.
    pub init_tilt_sigma_deg: f64,
    /// 1-σ of heading right after the magnetometer initialisation, °. One unverified field
    /// sample indoors can be off by tens of degrees (a start next to a magnet or steel), so the
    /// first heading is held loosely until later samples agree. Default 30 (was 10: a log cut
    /// to start inside BROAD's stationary-magnet disturbance scored 8.8° with 10 and 7.1° with
    /// 30; full trials change by less than 0.002°).
    pub init_heading_sigma_deg: f64,
    /// 1-σ of the inclination error the filter cannot observe, added to the reported tilt
    /// covariance (not to the one its gains use), °: an accelerometer offset of `b` tilts the
    /// gravity direction by `b/g`, and no motion-free filter can tell it from a tilt. The
    /// default 1° is an offset of 17 mg, typical of a consumer MEMS accelerometer after its
    /// factory calibration (data sheets give ±40–60 mg before it). Default 1.
    pub tilt_sigma_floor_deg: f64,
    /// 1-σ of the heading error the filter cannot observe, added to the reported heading
    /// covariance, °: the local field's deviation from magnetic north (indoors several degrees
    /// near steel) and the residual of the hard/soft-iron calibration. Default 2.
    pub heading_sigma_floor_deg: f64,
    /// Window of the measured heading floor, s: the reported heading variance has at least the
    /// mean square, over this window, of the heading innovation's persistent part (low-passed
    /// with [`Self::acc_lpf_tau_s`], accepted updates only). The filter follows each field, so
    /// that part is how much the fields it followed disagreed with each other: the spread of
    /// the field's deflection in this environment, which the filter cannot observe but which
    /// its heading inherits. [`Self::heading_sigma_floor_deg`] stays the least floor. Only the
    /// causal filter's reported σ use it (not its gains; the smoother keeps the fixed floor).
    /// 0 switches it off. Default 60; on the smartphones 10 / 30 / 60 s give 99.0 / 98.9 /
    /// 98.7 % of the samples within 3 σ of the heading (96.7 % without) and a mean σ_yaw of
    /// 6.2 / 5.5 / 4.8° (3.6° without) against a heading RMSE of 4.5°; on BROAD 2.71 / 2.66 /
    /// 2.61° (2.45° without), 100 % throughout.
    pub heading_floor_window_s: f64,
    /// Gain of the fast settling phase: for the first `settle_s` seconds the measurement
    /// densities are divided by this factor, so the filter settles within them from any start.
    /// Default 4.
    pub settle_gain: f64,
    /// Duration of the fast settling phase, s. Default 1.0.
    pub settle_s: f64,
}

impl Default for EkfSettings {
    fn default() -> Self {
        Self {
            frame: EarthFrame::Ned,
            gravity_m_s2: orient_core::STANDARD_GRAVITY,
            use_mag: true,
            gyro_noise_dps_rt_hz: 0.01,
            gyro_bias_rw_dps_rt_s: 0.002,
            gyro_scale_noise_rt_s: 3e-3,
            gyro_scale_init: 0.003,
            gyro_scale_known: [0.0; 3],
            bias_motion_rate_dps: f64::INFINITY,
            gyro_bias_init_dps: 0.25,
            gyro_range_dps: 2000.0,
            gyro_saturation_excess: 0.2,
            acc_lpf_tau_s: 2.0,
            acc_lpf_order: 1,
            acc_lag_model: true,
            acc_noise_deg_rt_hz: 0.025,
            acc_outlier_g: 50.0,
            acc_consistency_window_s: 10.0,
            acc_consistency_gain: 1.0,
            acc_adapt_scale_g: 0.2,
            acc_gate_g: 0.5,
            acc_max_reject_s: 3.0,
            aid_max_interval_s: 1.0,
            aid_timeout_s: 1.0,
            mag_consistency_gain: 0.1,
            mag_heading_noise_deg_rt_hz: 0.15,
            mag_delay_s: f64::NAN,
            mag_delay_window_s: 15.0,
            mag_delay_max_s: 0.1,
            mag_delay_min_s: -0.02,
            mag_declination_deg: 0.0,
            mag_norm_threshold: 0.1,
            mag_dip_threshold_deg: 10.0,
            mag_ref_tau_s: 20.0,
            mag_new_time_s: 20.0,
            mag_new_first_time_s: 5.0,
            mag_new_min_gyr_dps: 20.0,
            mag_max_reject_s: 60.0,
            mag_reject_noise_factor: 2.0,
            mag_start_window_s: 12.0,
            mag_innovation_gate_sigma: 5.0,
            mag_innovation_max_reject_s: 3.0,
            rest_gyr_threshold_dps: 2.0,
            rest_acc_threshold_m_s2: 0.5,
            rest_lpf_tau_s: 0.5,
            rest_min_s: 1.5,
            rest_bias_noise_dps_rt_hz: 0.03,
            max_dt_s: 0.1,
            gap_rate_sigma_dps: 30.0,
            init_tilt_sigma_deg: 3.0,
            init_heading_sigma_deg: 30.0,
            tilt_sigma_floor_deg: 1.0,
            heading_sigma_floor_deg: 2.0,
            heading_floor_window_s: 60.0,
            settle_gain: 4.0,
            settle_s: 1.0,
        }
    }
}

impl EkfSettings {
    /// The default settings in another earth frame.
    pub fn with_frame(frame: EarthFrame) -> Self {
        Self {
            frame,
            ..Self::default()
        }
    }

    /// The defaults for offline smoothing ([`crate::smoother`]) in an earth frame: as
    /// [`Self::with_frame`] but with the magnetometer's consistency weighted more
    /// ([`Self::mag_consistency_gain`] = [`Self::OFFLINE_MAG_CONSISTENCY_GAIN`]), the heading
    /// noise density of session 2's smoother ([`Self::OFFLINE_MAG_HEADING_NOISE_DEG_RT_HZ`]; with
    /// the consistency term it no longer matters: 0.07 and 0.3 give the same means within
    /// 0.01°) and a larger gyro bias random walk ([`Self::OFFLINE_GYRO_BIAS_RW_DPS_RT_S`]).
    pub fn offline_with_frame(frame: EarthFrame) -> Self {
        Self {
            mag_heading_noise_deg_rt_hz: Self::OFFLINE_MAG_HEADING_NOISE_DEG_RT_HZ,
            gyro_bias_rw_dps_rt_s: Self::OFFLINE_GYRO_BIAS_RW_DPS_RT_S,
            mag_consistency_gain: Self::OFFLINE_MAG_CONSISTENCY_GAIN,
            ..Self::with_frame(frame)
        }
    }

    /// Gyro bias random walk of [`Self::offline_with_frame`], °/s/√s. The backward pass
    /// carries the bias of the end of the log back to its start; with the causal filter's
    /// small random walk that bias is one constant for the whole log, and a bias error learnt
    /// in motion (0.7 °/s on a smartphone in a pocket) became a heading drift of 60° at the
    /// start. A larger walk lets the smoothed bias follow the data. With
    /// [`Self::OFFLINE_MAG_CONSISTENCY_GAIN`] (smoothed means, BROAD / smartphones): 0.01 gives
    /// 1.77 / 6.31, 0.03 gives 1.90 / 5.22, 0.05 gives 1.99 / 5.21, 0.1 gives 2.08 / 5.66.
    /// BROAD alone would choose 0.01 (held-out smartphones 6.31), the smartphones 0.05
    /// (held-out BROAD 1.99); 0.03 lies between, where both are good. Rechecked with the
    /// smoother's Bayesian forward pass ([`super::Ekf::for_smoothing`]): 0.0075 / 0.015 / 0.03 /
    /// 0.06 / 0.12 give 1.66 / 1.68 / 1.70 / 1.75 / 1.83 and 3.54 / 3.46 / 3.50 / 3.74 / 4.00;
    /// 0.015 makes the worst smartphone trials worse (2.09× offline VQF, a heading consistency of
    /// 71 %). Default 0.03. Rechecked with the smoother applying the learnt gyro scale (results
    /// page, session 10): still in the middle of the good range, 0.015 again worse on the worst
    /// trial.
    pub const OFFLINE_GYRO_BIAS_RW_DPS_RT_S: f64 = 0.03;

    /// Magnetometer heading noise density of [`Self::offline_with_frame`], °/√Hz.
    pub const OFFLINE_MAG_HEADING_NOISE_DEG_RT_HZ: f64 = 0.07;

    /// Weight of the field-heading wander in the smoother ([`Self::mag_consistency_gain`] of
    /// [`Self::offline_with_frame`]). The smoother gains from weighting an inconsistent field
    /// down more than the causal filter does (0.1): smoothed means over 0.1 / 0.2 / 0.4 / 0.8 /
    /// 1.6 / 3.2 are 2.13 / 2.06 / 2.01 / 1.97 / 1.96 / 1.97 on BROAD and 5.39 / 5.26 / 5.20 /
    /// 5.23 / 5.35 / 5.57 on the smartphones; every held-out folder, BROAD kind, phone model
    /// and motion chooses 0.2–1.6 from the rest, 0.4 or 0.8 in 15 of 17 cases
    /// (`scripts/logo.py --smooth`). Rechecked with the smoother's Bayesian forward pass
    /// ([`super::Ekf::for_smoothing`]): 0.15 / 0.3 / 0.6 / 1.2 / 2.4 give 1.87 / 1.77 / 1.70 /
    /// 1.65 / 1.65 and 3.69 / 3.56 / 3.50 / 3.60 / 3.91. Default 0.6, between the two (so again
    /// with the learnt gyro scale, session 10: 0.3 / 0.6 / 1.2 give 1.72 / 1.64 / 1.58 and
    /// 3.44 / 3.40 / 3.52).
    pub const OFFLINE_MAG_CONSISTENCY_GAIN: f64 = 0.6;

    /// The largest [`Self::gyro_scale_init`] the filter uses (and the bound of its scale
    /// estimate): a MEMS gyro's scale error is a few percent at most.
    pub const GYRO_SCALE_INIT_MAX: f64 = 0.1;

    /// Whether the smoother runs a first, causal pass over the log to learn from it what its
    /// own forward pass cannot: the magnetometer's delay (when [`Self::mag_delay_s`] is NaN)
    /// and the gyro scale factors (when the causal filter estimates them, see
    /// [`Self::gyro_scale_init`]). The pass that is smoothed then uses what the first ended on
    /// ([`super::Ekf::learnt_settings`]).
    pub fn smoother_learns_from_log(&self) -> bool {
        self.mag_delay_s.is_nan() || (self.gyro_scale_init > 0.0 && self.acc_lag_model)
    }

    /// The default settings without magnetometer (6D).
    pub fn without_mag(mut self) -> Self {
        self.use_mag = false;
        self
    }
}
