//! Multi-position accelerometer calibration: bias, scale and misalignment from static poses by
//! nonlinear least squares on the norm of gravity.
//!
//! Tedaldi, Pretto, Menegatti, "A robust and easy to implement method for IMU calibration
//! without external equipments", ICRA 2014, Sec. III-A / IV-B: with the static means `a_i`
//! (raw) the calibrated specific force is `T K (a_i − b)` with
//!
//! ```text
//!     ⎡1  −α_yz   α_zy⎤
//! T = ⎢0    1    −α_zx⎥ ,   K = diag(k_x, k_y, k_z)
//!     ⎣0    0      1  ⎦
//! ```
//!
//! (the accelerometer frame fixes the body frame, so only three misalignments are observable),
//! and the nine parameters minimise `Σ_i (‖T K (a_i − b)‖ − g)²` (Levenberg–Marquardt).
//!
//! In AN-1008 terms (`a_m = M_a S_a a + β_a`): `M_a S_a = (T K)⁻¹`, `S_a` = its diagonal (raw
//! unit per m/s²), `M_a` upper triangular with unit diagonal, `β_a = b`.
//!
//! Identifiability: the Jacobian of the solution is compared with the Jacobian of an evenly
//! spread reference set of 26 poses (faces, edges and corners of a cube); the ratio of the
//! per-parameter dilutions of precision says how well the collected poses determine each
//! parameter. Misalignments the poses cannot determine are held at zero and reported; a bias or
//! scale they cannot determine is an error.

use crate::error::CalibError;
use crate::lm;
use crate::report::{ParameterQuality, QualityReport};
use crate::static_detect::{StaticDetectConfig, StaticInterval, detect_static};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use orient_core::models::{AccelModel, IntrinsicModel, ThermalVec3};

/// Options of [`calibrate_accel`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccelCalibConfig {
    /// Local magnitude of gravity, m/s².
    pub gravity_m_s2: f64,
    /// Levenberg–Marquardt iteration limit.
    pub max_iterations: usize,
    /// Fewest distinct orientations accepted.
    pub min_poses: usize,
    /// Two poses closer than this angle count as one orientation, degrees.
    pub distinct_angle_deg: f64,
    /// A parameter whose dilution of precision exceeds this multiple of the reference design's
    /// is declared unidentifiable.
    pub dilution_limit: f64,
}

impl Default for AccelCalibConfig {
    fn default() -> Self {
        Self {
            gravity_m_s2: orient_core::STANDARD_GRAVITY,
            max_iterations: 200,
            min_poses: 9,
            distinct_angle_deg: 10.0,
            dilution_limit: 10.0,
        }
    }
}

/// The result of a multi-position accelerometer calibration.
#[derive(Clone, Debug, PartialEq)]
pub struct AccelCalibration {
    /// The AN-1008 accelerometer model (sensitivity in raw units per m/s², bias in raw units).
    pub model: AccelModel<f64>,
    /// `T K`: maps `raw − bias` to m/s².
    pub correction: Matrix3<f64>,
    /// Bias, raw units.
    pub bias: Vector3<f64>,
    /// The three misalignments `[α_yz, α_zy, α_zx]`, rad.
    pub misalignment_rad: [f64; 3],
    /// Fit quality; residuals are `‖a_i‖ − g` in m/s².
    pub report: QualityReport,
}

const PARAM_NAMES: [&str; 9] = [
    "misalignment α_yz (x–y)",
    "misalignment α_zy (x–z)",
    "misalignment α_zx (y–z)",
    "scale x",
    "scale y",
    "scale z",
    "bias x",
    "bias y",
    "bias z",
];

/// `T K` from the parameter vector `[α_yz, α_zy, α_zx, k_x, k_y, k_z, b_x, b_y, b_z]`.
pub(crate) fn correction_matrix(p: &[f64]) -> Matrix3<f64> {
    let t = Matrix3::new(1.0, -p[0], p[1], 0.0, 1.0, -p[2], 0.0, 0.0, 1.0);
    t * Matrix3::from_diagonal(&Vector3::new(p[3], p[4], p[5]))
}

fn residuals(p: &[f64], means: &[Vector3<f64>], g: f64) -> DVector<f64> {
    let c = correction_matrix(p);
    let b = Vector3::new(p[6], p[7], p[8]);
    DVector::from_iterator(means.len(), means.iter().map(|a| (c * (a - b)).norm() - g))
}

/// Residuals multiplied by the per-pose weights `√(N_i / N̄)`.
fn weighted_residuals(p: &[f64], means: &[Vector3<f64>], w: &[f64], g: f64) -> DVector<f64> {
    let mut r = residuals(p, means, g);
    for (v, w) in r.iter_mut().zip(w) {
        *v *= w;
    }
    r
}

/// Per-pose weights `√(N_i / N̄)` from the sample counts of the spans (all 1 without spans).
/// With white noise of the same density in every pose the mean of pose `i` has variance
/// `σ²/N_i`, so these weights make the least-squares fit the maximum-likelihood one (a long
/// initial rest then counts for what it is worth instead of as one short pose).
fn pose_weights(spans: &[StaticInterval], n: usize) -> Vec<f64> {
    if spans.len() != n || spans.iter().any(|s| s.is_empty()) {
        return vec![1.0; n];
    }
    let mean = spans.iter().map(|s| s.len() as f64).sum::<f64>() / n as f64;
    spans
        .iter()
        .map(|s| (s.len() as f64 / mean).sqrt())
        .collect()
}

/// Number of orientations that differ by more than `angle_deg`.
pub fn distinct_orientations(means: &[Vector3<f64>], angle_deg: f64) -> usize {
    let cos_lim = angle_deg.to_radians().cos();
    let mut reps: Vec<Vector3<f64>> = Vec::new();
    // Directions relative to the centroid of the readings (the bias may be large in raw units).
    let centre = means.iter().sum::<Vector3<f64>>() / means.len().max(1) as f64;
    for m in means {
        let Some(u) = (m - centre).try_normalize(1e-300) else {
            continue;
        };
        if reps.iter().all(|r| r.dot(&u) < cos_lim) {
            reps.push(u);
        }
    }
    reps.len()
}

/// Initial guess: axis-aligned ellipsoid `A x² + B y² + C z² + D x + E y + F z = 1` through the
/// pose means by linear least squares (after centring and scaling the data).
fn initial_guess(means: &[Vector3<f64>], g: f64) -> Option<[f64; 9]> {
    let n = means.len();
    let centre = means.iter().sum::<Vector3<f64>>() / n as f64;
    let spread = means
        .iter()
        .map(|m| (m - centre).amax())
        .fold(0.0, f64::max);
    if spread <= 0.0 {
        return None;
    }
    let mut a = DMatrix::zeros(n, 6);
    for (i, m) in means.iter().enumerate() {
        let d = (m - centre) / spread;
        for k in 0..3 {
            a[(i, k)] = d[k] * d[k];
            a[(i, 3 + k)] = d[k];
        }
    }
    let rhs = DVector::from_element(n, 1.0);
    let x = a.svd(true, true).solve(&rhs, 1e-12).ok()?;
    let mut p = [0.0; 9];
    let mut gsum = 1.0;
    for k in 0..3 {
        if x[k] <= 0.0 {
            return None;
        }
        gsum += x[3 + k] * x[3 + k] / (4.0 * x[k]);
    }
    for k in 0..3 {
        let c = -x[3 + k] / (2.0 * x[k]);
        let r = (gsum / x[k]).sqrt();
        p[6 + k] = centre[k] + c * spread;
        p[3 + k] = g / (r * spread);
    }
    p.iter().all(|v| v.is_finite()).then_some(p)
}

/// The 26 reference directions: faces, edges and corners of a cube.
fn reference_directions() -> Vec<Vector3<f64>> {
    let mut v = Vec::new();
    for x in -1..=1 {
        for y in -1..=1 {
            for z in -1..=1 {
                if (x, y, z) != (0, 0, 0) {
                    v.push(Vector3::new(x as f64, y as f64, z as f64).normalize());
                }
            }
        }
    }
    v
}

/// Per-parameter dilution of precision `√(n [(JᵀJ)⁻¹]_pp)` for parameters measured in units of
/// `scale` (the Jacobian columns are multiplied by it).
fn dilution(j: &DMatrix<f64>, scale: &[f64]) -> Vec<f64> {
    let mut js = j.clone();
    for (c, s) in scale.iter().enumerate() {
        js.column_mut(c).scale_mut(*s);
    }
    let n = j.nrows() as f64;
    let svd = js.svd(false, true);
    let vt = svd.v_t.expect("v_t requested");
    let smax = svd.singular_values.max();
    (0..j.ncols())
        .map(|p| {
            let mut acc = 0.0;
            for (k, &s) in svd.singular_values.iter().enumerate() {
                let s = if s <= 1e-12 * smax { 0.0 } else { s };
                let v = vt[(k, p)];
                if v * v > 1e-24 {
                    acc += if s == 0.0 {
                        f64::INFINITY
                    } else {
                        v * v / (s * s)
                    };
                }
            }
            (n * acc).sqrt()
        })
        .collect()
}

/// Calibrates the accelerometer from the raw means of static poses (at least
/// `config.min_poses` distinct orientations). `spans` (optional, same length) are the sample
/// ranges of the poses: they are copied into the report and weight each pose by its number of
/// samples (`√(N_i/N̄)`, the maximum-likelihood weighting of means of white noise); without
/// them every pose counts the same.
pub fn calibrate_accel(
    means: &[Vector3<f64>],
    spans: &[StaticInterval],
    config: &AccelCalibConfig,
) -> Result<AccelCalibration, CalibError> {
    crate::error::check_finite(
        "static accelerometer means",
        means.iter().flat_map(|m| m.iter()),
    )?;
    let g = config.gravity_m_s2;
    if !(g.is_finite() && g > 0.0) {
        return Err(CalibError::invalid(
            format!("gravity {g} m/s² is not positive"),
            "pass the local gravity magnitude (≈ 9.81 m/s²)",
        ));
    }
    let distinct = distinct_orientations(means, config.distinct_angle_deg);
    if distinct < config.min_poses.max(9) || means.len() < 9 {
        return Err(CalibError::insufficient(
            format!(
                "only {distinct} distinct orientations (of {} static intervals)",
                means.len()
            ),
            format!(
                "collect at least {} well-spread poses: every axis up and down, plus poses \
                 tilted between axes",
                config.min_poses.max(9)
            ),
        ));
    }
    let p0 = initial_guess(means, g).ok_or_else(|| {
        CalibError::degenerate(
            "the static means do not span an ellipsoid (an axis never sees gravity in both directions)",
            "collect poses with every axis pointing up and down",
        )
    })?;
    let typical: Vec<f64> = vec![
        1e-2,
        1e-2,
        1e-2,
        p0[3],
        p0[4],
        p0[5],
        1.0 / p0[3],
        1.0 / p0[4],
        1.0 / p0[5],
    ];
    // Natural scales of the parameters for the dilution comparison: rad, relative, raw per g.
    let nat: Vec<f64> = vec![
        1.0,
        1.0,
        1.0,
        p0[3],
        p0[4],
        p0[5],
        g / p0[3],
        g / p0[4],
        g / p0[5],
    ];

    let w = pose_weights(spans, means.len());
    let mut free = [true; 9];
    let mut report = QualityReport {
        residual_unit: "m/s²",
        ..Default::default()
    };
    let mut iterations = 0;
    let (params, jac) = loop {
        let idx: Vec<usize> = (0..9).filter(|&i| free[i]).collect();
        let expand = |x: &DVector<f64>| {
            let mut p = [0.0; 9];
            for (k, &i) in idx.iter().enumerate() {
                p[i] = x[k];
            }
            p
        };
        let x0 = DVector::from_iterator(idx.len(), idx.iter().map(|&i| p0[i]));
        let tx = DVector::from_iterator(idx.len(), idx.iter().map(|&i| typical[i]));
        let sol = lm::minimize(
            |x| Some(weighted_residuals(&expand(x), means, &w, g)),
            x0,
            &tx,
            config.max_iterations,
            "accelerometer multi-position fit",
        )?;
        iterations += sol.iterations;
        let p = expand(&sol.params);
        // Full Jacobian (all nine parameters) at the solution, and at the reference design.
        let f_all = |x: &DVector<f64>| Some(weighted_residuals(x.as_slice(), means, &w, g));
        let px = DVector::from_column_slice(&p);
        let step = DVector::from_iterator(9, typical.iter().map(|t| 1e-6 * t));
        let j = lm::numeric_jacobian(&f_all, &px, &step, means.len()).expect("finite");
        let c = correction_matrix(&p);
        let ginv = c.try_inverse().ok_or_else(|| {
            CalibError::degenerate(
                "the fitted correction matrix is singular",
                "collect well-spread poses",
            )
        })?;
        let b = Vector3::new(p[6], p[7], p[8]);
        let refs: Vec<Vector3<f64>> = reference_directions()
            .iter()
            .map(|u| ginv * (u * g) + b)
            .collect();
        let f_ref = |x: &DVector<f64>| Some(residuals(x.as_slice(), &refs, g));
        let j_ref = lm::numeric_jacobian(&f_ref, &px, &step, refs.len()).expect("finite");
        // Dilutions of the free parameters (conditional on the ones held fixed); a held
        // parameter keeps the value it had when it was dropped.
        let cols: Vec<usize> = (0..9).filter(|&i| free[i]).collect();
        let sub =
            |m: &DMatrix<f64>| DMatrix::from_fn(m.nrows(), cols.len(), |r, c| m[(r, cols[c])]);
        let nat_free: Vec<f64> = cols.iter().map(|&i| nat[i]).collect();
        let (df, dfr) = (
            dilution(&sub(&j), &nat_free),
            dilution(&sub(&j_ref), &nat_free),
        );
        let mut d = [f64::INFINITY; 9];
        let mut d_ref = [1.0; 9];
        for (k, &i) in cols.iter().enumerate() {
            d[i] = df[k];
            d_ref[i] = dfr[k];
        }
        let ratio: Vec<f64> = d
            .iter()
            .zip(&d_ref)
            .map(|(a, b)| if a.is_finite() { a / b } else { f64::INFINITY })
            .collect();
        // Misalignments first: a nearly unobservable misalignment also inflates the dilution of
        // the scales it is correlated with, so hold the worst one at zero and look again.
        let flagged = |range: core::ops::Range<usize>| {
            range
                .filter(|&i| free[i] && (!ratio[i].is_finite() || ratio[i] > config.dilution_limit))
                .max_by(|&a, &b| ratio[a].total_cmp(&ratio[b]))
        };
        let newly: Vec<usize> = flagged(0..3).into_iter().collect();
        if newly.is_empty()
            && let Some(bad) = flagged(3..9)
        {
            return Err(CalibError::degenerate(
                format!(
                    "the poses do not determine the {} (dilution {:.0}× that of well-spread poses)",
                    PARAM_NAMES[bad], ratio[bad]
                ),
                "collect at least 9 well-spread poses: every axis up and down, plus tilted poses",
            ));
        }
        let previous: Vec<f64> = report.parameters.iter().map(|q| q.dilution).collect();
        report.parameters = (0..9)
            .map(|i| ParameterQuality {
                name: PARAM_NAMES[i].to_string(),
                value: p[i],
                dilution: if free[i] { ratio[i] } else { previous[i] },
                identifiable: free[i] && !newly.contains(&i),
            })
            .collect();
        if newly.is_empty() {
            break (p, j);
        }
        for &i in &newly {
            free[i] = false;
            report.warnings.push(format!(
                "{} cannot be identified from these poses (dilution {:.0}× that of well-spread \
                 poses); held at 0 — add poses tilted between the two axes",
                PARAM_NAMES[i], ratio[i]
            ));
        }
    };
    // Keep the marks of parameters fixed in earlier rounds.
    for (i, q) in report.parameters.iter_mut().enumerate() {
        q.identifiable = free[i];
    }
    let free_cols: Vec<usize> = (0..9).filter(|&i| free[i]).collect();
    let jf = DMatrix::from_fn(jac.nrows(), free_cols.len(), |r, c| jac[(r, free_cols[c])]);
    report.condition_number = lm::scaled_condition_number(&jf);
    if report.condition_number > 1e4 {
        report.warnings.push(format!(
            "poorly conditioned pose set (condition number {:.3e}); spread the poses more evenly",
            report.condition_number
        ));
    }
    report.iterations = iterations;
    let res = residuals(&params, means, g);
    let spans_v: Vec<(usize, usize)> = if spans.len() == means.len() {
        spans.iter().map(|s| (s.start, s.end)).collect()
    } else {
        (0..means.len()).map(|i| (i, i + 1)).collect()
    };
    report.set_residuals(&spans_v, res.as_slice());
    let correction = correction_matrix(&params);
    let bias = Vector3::new(params[6], params[7], params[8]);
    let model = accel_model_from_correction(&correction, &bias)?;
    Ok(AccelCalibration {
        model,
        correction,
        bias,
        misalignment_rad: [params[0], params[1], params[2]],
        report,
    })
}

/// AN-1008 model from a correction `x = C (raw − b)`: `M S = C⁻¹`, `S = diag(C⁻¹)`.
pub fn accel_model_from_correction(
    correction: &Matrix3<f64>,
    bias: &Vector3<f64>,
) -> Result<AccelModel<f64>, CalibError> {
    let (m, s) = split_gain(correction)?;
    Ok(AccelModel {
        intrinsic: IntrinsicModel::new(m, ThermalVec3::constant(s), ThermalVec3::constant(*bias))?,
    })
}

/// Splits the gain `G = C⁻¹` into a unit-diagonal misalignment `M` and the sensitivity
/// `S = diag(G)`, so that `G = M S`.
pub(crate) fn split_gain(
    correction: &Matrix3<f64>,
) -> Result<(Matrix3<f64>, Vector3<f64>), CalibError> {
    let g = correction.try_inverse().ok_or_else(|| {
        CalibError::degenerate(
            "the correction matrix is singular",
            "collect well-spread poses",
        )
    })?;
    let s = g.diagonal();
    if s.iter().any(|v| v.abs() < 1e-300 || !v.is_finite()) {
        return Err(CalibError::degenerate(
            "a sensitivity is zero",
            "check that no axis is dead",
        ));
    }
    let m = g * Matrix3::from_diagonal(&s.map(|v| 1.0 / v));
    Ok((m, s))
}

/// One threshold multiple tried by [`calibrate_accel_from_log`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThresholdTrial {
    /// The multiple of the initial rest's variance.
    pub multiple: f64,
    /// Static intervals found.
    pub poses: usize,
    /// Distinct orientations among them ([`AccelCalibConfig::distinct_angle_deg`]).
    pub distinct: usize,
    /// The per-pose error estimate [`sigma_per_pose`] of the fit, m/s² (∞ when the fit failed
    /// or has no degree of freedom left).
    pub sigma_per_pose: f64,
}

/// Result of [`calibrate_accel_from_log`].
#[derive(Clone, Debug, PartialEq)]
pub struct AccelLogCalibration {
    /// The calibration.
    pub calibration: AccelCalibration,
    /// The static intervals used.
    pub intervals: Vec<StaticInterval>,
    /// The threshold multiple chosen.
    pub threshold_multiple: f64,
    /// Every multiple tried, in the order given.
    pub trials: Vec<ThresholdTrial>,
}

/// The per-pose error estimate of a fit, `σ̂ = RMS·√(n/(n − p))`: the RMS of the residuals
/// `‖a_i‖ − g` over the `n` poses per degree of freedom (`p` identifiable parameters; ∞
/// without a degree of freedom left).
pub fn sigma_per_pose(calibration: &AccelCalibration) -> f64 {
    let r = &calibration.report;
    let n = r.per_pose.len();
    let p = r
        .parameters
        .iter()
        .filter(|q| q.identifiable)
        .count()
        .max(1);
    if n <= p {
        return f64::INFINITY;
    }
    r.rms_residual * (n as f64 / (n - p) as f64).sqrt()
}

/// Tedaldi's full procedure on a raw log: static detection for each threshold multiple in
/// `multiples`, a calibration for each, and the choice among them.
///
/// Tedaldi keep the multiple with the smallest residual. But a low threshold splits short
/// poses below the minimum length and drops them, and a fit to few poses always has a small
/// residual (10 poses leave one degree of freedom for 9 parameters); the stretches it keeps
/// are also the quietest ones, so even the residual per degree of freedom,
/// [`sigma_per_pose`] (`σ̂ = RMS·√(n/(n − p))`), can come out lower than with every pose
/// found. A high threshold lets intervals reach into the motion, which raises `σ̂`. So:
/// 1. the fits whose `σ̂` exceeds 1.5× the median `σ̂` of all fits are set aside (spoilt by
///    motion);
/// 2. of the rest, those with the most distinct orientations
///    ([`AccelCalibConfig::distinct_angle_deg`]) are kept (no pose lost);
/// 3. of those, the smallest `σ̂` wins (longer intervals average more noise away), ties going
///    to more poses.
pub fn calibrate_accel_from_log(
    acc_raw: &[Vector3<f64>],
    rate_hz: f64,
    detect: &StaticDetectConfig,
    multiples: &[f64],
    config: &AccelCalibConfig,
) -> Result<AccelLogCalibration, CalibError> {
    let mut fits: Vec<(f64, usize, AccelLogCalibration)> = Vec::new();
    let mut last_err = None;
    let mut trials = Vec::new();
    for &k in multiples {
        let cfg = StaticDetectConfig {
            threshold_multiple: k,
            ..*detect
        };
        let det = detect_static(acc_raw, rate_hz, &cfg)?;
        let means: Vec<Vector3<f64>> = det.intervals.iter().map(|iv| iv.mean(acc_raw)).collect();
        let distinct = distinct_orientations(&means, config.distinct_angle_deg);
        let fit = calibrate_accel(&means, &det.intervals, config);
        let sigma = fit.as_ref().map_or(f64::INFINITY, sigma_per_pose);
        trials.push(ThresholdTrial {
            multiple: k,
            poses: det.intervals.len(),
            distinct,
            sigma_per_pose: sigma,
        });
        match fit {
            Ok(c) => fits.push((
                sigma,
                distinct,
                AccelLogCalibration {
                    calibration: c,
                    intervals: det.intervals,
                    threshold_multiple: k,
                    trials: Vec::new(),
                },
            )),
            Err(e) => last_err = Some(e),
        }
    }
    let mut finite: Vec<f64> = fits.iter().map(|f| f.0).filter(|s| s.is_finite()).collect();
    finite.sort_by(f64::total_cmp);
    let median = finite
        .get(finite.len() / 2)
        .copied()
        .unwrap_or(f64::INFINITY);
    let chosen = fits
        .into_iter()
        .filter(|f| !median.is_finite() || f.0 <= 1.5 * median)
        .min_by(|a, b| {
            b.1.cmp(&a.1)
                .then(a.0.total_cmp(&b.0))
                .then(b.2.intervals.len().cmp(&a.2.intervals.len()))
        });
    match chosen {
        Some((_, _, mut b)) => {
            b.trials = trials;
            Ok(b)
        }
        None => Err(last_err.unwrap_or_else(|| {
            CalibError::invalid("no threshold multiple given", "pass e.g. [1, 2, …, 10]")
        })),
    }
}
