//! Hard- and soft-iron calibration: the ellipsoid fit of AN-1008 eq. 11, `b_c = D_s (b − b_h)`,
//! with robust outlier rejection, geometric refinement, model selection and a quality report.
//!
//! ## Pipeline of [`fit`]
//! 1. **Checks.** Non-finite samples and too few samples are refused. The directions of the
//!    readings around their mean are eigen-analysed; if the smallest eigenvalue holds less
//!    than [`MagFitOptions::min_planar_share`] of the trace, the sensor was turned about one
//!    axis only (the readings lie on a circle) and the fit is refused with
//!    [`MagCalError::PlanarRotation`].
//! 2. **Algebraic fit** (Li & Griffiths 2004, see [`super::ellipsoid`]) of the most general
//!    shape requested, iterated with **outlier rejection**: samples whose relative radial
//!    residual `|L (b − b_h)| − 1` lies more than [`OutlierRejection::threshold`] robust
//!    standard deviations (1.4826 × MAD) from the median are set aside and the fit is
//!    repeated until the set stops changing. Readings taken in a disturbed field therefore
//!    do not drag the fit.
//! 3. **Geometric refinement** (Levenberg–Marquardt on `|D_s (b − b_h)| − F`, see
//!    [`super::geometric`]) on the inliers, followed by another rejection pass.
//! 4. **Model selection** for [`FitKind::Auto`]: offset-only, diagonal and full symmetric
//!    fits on the same inliers are compared with the Bayesian information criterion
//!    `n ln(RSS/n) + p ln n` (p = 4, 6, 9): a richer model must lower the residual by more
//!    than its extra parameters are expected to — the same choice MATLAB's `magcal` offers
//!    as "auto", made with an explicit criterion.
//! 5. **Scale.** The fit determines `L` with `|L (b − b_h)| ≈ 1`; `D_s = F L`. With a given
//!    field strength `F` (µT, e.g. from a world magnetic model) the calibrated output is in
//!    that unit; otherwise `F = det(L)^{-1/3}`, so that `det D_s = 1` (the volume-preserving
//!    convention of MATLAB's `magcal`) and `F` is the geometric-mean radius in input units.
//!    The fitted shape never depends on `F`.
//!
//! A symmetric `D_s` leaves the rotation between the magnetometer axes and any other
//! frame free; [`super::alignment::align_to_accel`] determines it.

use super::coverage::{Coverage, coverage};
use super::ellipsoid::{Normalization, Scatter, Shape, SphereMap, algebraic_fit};
use super::error::MagCalError;
use super::geometric::{COARSE_SAMPLES, condition_at, refine, strided_subset};
use super::residual::ResidualStats;
use nalgebra::{Matrix3, Vector3};
use orient_core::models::{IntrinsicModel, MagModel};

/// Which soft-iron model to fit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FitKind {
    /// Hard iron only: `D_s` is a multiple of the identity (a sphere).
    OffsetOnly,
    /// Hard iron and per-axis scale: diagonal `D_s` (an axis-aligned ellipsoid).
    Diagonal,
    /// Hard iron and a full symmetric `D_s` (any ellipsoid).
    FullSymmetric,
    /// Fit all three and keep the one the information criterion prefers.
    Auto,
}

impl FitKind {
    fn shape(self) -> Shape {
        match self {
            FitKind::OffsetOnly => Shape::Sphere,
            FitKind::Diagonal => Shape::Diagonal,
            FitKind::FullSymmetric | FitKind::Auto => Shape::Full,
        }
    }
    fn from_shape(shape: Shape) -> Self {
        match shape {
            Shape::Sphere => FitKind::OffsetOnly,
            Shape::Diagonal => FitKind::Diagonal,
            Shape::Full => FitKind::FullSymmetric,
        }
    }
}

/// The magnitude the calibrated field should have.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FieldStrength {
    /// Estimate it (`det D_s = 1`; the result is in input units).
    Estimate,
    /// Use this value, e.g. the local total intensity in µT from a world magnetic model;
    /// `D_s` then also converts input units into its unit.
    Given(f64),
}

/// Iterative outlier rejection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutlierRejection {
    /// Samples whose relative radial residual lies more than this many robust standard
    /// deviations (1.4826 × median absolute deviation) from the median are rejected.
    /// Default 4.
    pub threshold: f64,
    /// Maximum rejection/refit rounds. Default 10.
    pub max_rounds: usize,
    /// The fit is refused ([`MagCalError::TooManyOutliers`]) when more than this fraction of
    /// the samples is rejected. Default 0.3.
    pub max_fraction: f64,
}

impl Default for OutlierRejection {
    fn default() -> Self {
        Self {
            threshold: 4.0,
            max_rounds: 10,
            max_fraction: 0.3,
        }
    }
}

/// Options of [`fit`]; `Default` gives the documented defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MagFitOptions {
    /// Model to fit. Default [`FitKind::Auto`].
    pub kind: FitKind,
    /// Field strength. Default [`FieldStrength::Estimate`].
    pub field_strength: FieldStrength,
    /// Refine the algebraic fit geometrically (Levenberg–Marquardt). Default `true`.
    pub refine: bool,
    /// Outlier rejection; `None` keeps every sample. Default `Some(OutlierRejection::default())`.
    pub outliers: Option<OutlierRejection>,
    /// Skip the geometric refinement (keep the algebraic Li & Griffiths fit) when the
    /// algebraic fit's calibrated directions cover less than this fraction of the sphere.
    /// With partial coverage the geometric fit is poorly conditioned and follows the noise,
    /// while the ellipsoid-specific constraint keeps the algebraic fit close to a sphere.
    /// Measured in this crate (1500 samples, 0.5 % noise, soft-iron eigenvalues 0.85–1.15,
    /// mean heading error of the calibration, geometric vs algebraic): roll/pitch within ±30°
    /// (33 % coverage) 2.26° vs 0.56°; ±60° (58 %) 0.13° vs 0.05°; ±90° (77 %) 0.049° vs
    /// 0.037°; full coverage 0.042° vs 0.042°. The geometric fit does minimise the magnitude
    /// residual, which is what the real QMC5883L recordings (96–99 % coverage) need.
    /// Default 0.9.
    pub refine_min_coverage: f64,
    /// Iteration limit of the geometric refinement. Default 100.
    pub max_iterations: usize,
    /// Refuse as planar when the smallest eigenvalue of the direction scatter matrix holds
    /// less than this share of its trace (a uniform sphere gives 1/3). Default 0.005.
    pub min_planar_share: f64,
    /// Refuse as poorly determined when the (column-scaled) condition number of the
    /// parameter normal matrix exceeds this. Default 1e10.
    pub max_condition: f64,
}

impl Default for MagFitOptions {
    fn default() -> Self {
        Self {
            kind: FitKind::Auto,
            field_strength: FieldStrength::Estimate,
            refine: true,
            outliers: Some(OutlierRejection::default()),
            refine_min_coverage: 0.9,
            max_iterations: 100,
            min_planar_share: 0.005,
            max_condition: 1e10,
        }
    }
}

impl MagFitOptions {
    fn validate(&self) -> Result<(), MagCalError> {
        if let FieldStrength::Given(f) = self.field_strength
            && !(f.is_finite() && f > 0.0)
        {
            return Err(MagCalError::InvalidOption {
                name: "field_strength",
                reason: "must be positive and finite",
            });
        }
        if let Some(o) = self.outliers {
            if !(o.threshold.is_finite() && o.threshold > 0.0) {
                return Err(MagCalError::InvalidOption {
                    name: "outliers.threshold",
                    reason: "must be positive and finite",
                });
            }
            if !(0.0..1.0).contains(&o.max_fraction) {
                return Err(MagCalError::InvalidOption {
                    name: "outliers.max_fraction",
                    reason: "must lie in [0, 1)",
                });
            }
        }
        if !(0.0..=1.0).contains(&self.refine_min_coverage) {
            return Err(MagCalError::InvalidOption {
                name: "refine_min_coverage",
                reason: "must lie in [0, 1]",
            });
        }
        if self.max_iterations == 0 {
            return Err(MagCalError::InvalidOption {
                name: "max_iterations",
                reason: "must be at least 1",
            });
        }
        if !(self.min_planar_share.is_finite() && (0.0..1.0 / 3.0).contains(&self.min_planar_share))
        {
            return Err(MagCalError::InvalidOption {
                name: "min_planar_share",
                reason: "must lie in [0, 1/3)",
            });
        }
        if self.max_condition.is_nan() || self.max_condition <= 1.0 {
            return Err(MagCalError::InvalidOption {
                name: "max_condition",
                reason: "must exceed 1",
            });
        }
        Ok(())
    }
}

/// One model considered by [`FitKind::Auto`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CandidateFit {
    /// The model.
    pub kind: FitKind,
    /// RMS relative radial residual on the inliers.
    pub rms_relative: f64,
    /// Bayesian information criterion `n ln(RSS/n) + p ln n` (lower is better).
    pub bic: f64,
}

/// A magnetometer calibration and its quality report.
#[derive(Clone, Debug, PartialEq)]
pub struct MagFit {
    /// The model that was fitted (never `Auto`).
    pub kind: FitKind,
    /// Hard-iron offset `b_h`, in input units.
    pub hard_iron: Vector3<f64>,
    /// Symmetric soft-iron correction `D_s` (input units → output units).
    pub soft_iron: Matrix3<f64>,
    /// Field strength `F` the calibrated magnitude is scaled to (given or estimated).
    pub field_strength: f64,
    /// Whether `field_strength` was given by the caller.
    pub field_strength_given: bool,
    /// Residual on the samples kept (outliers excluded).
    pub residual: ResidualStats,
    /// Residual on all samples.
    pub residual_all: ResidualStats,
    /// Spread of the uncorrected magnitudes `|b|` (against their mean), for comparison.
    pub uncalibrated: ResidualStats,
    /// Orientation coverage, from the calibrated directions of the samples kept.
    pub coverage: Coverage,
    /// Indices of the samples rejected as outliers.
    pub outliers: Vec<usize>,
    /// Whether the geometric refinement ran (see [`MagFitOptions::refine_min_coverage`]).
    pub refined: bool,
    /// Levenberg–Marquardt iterations (all rounds).
    pub iterations: usize,
    /// Condition number of the scaled parameter normal matrix at the solution: how well the
    /// data determine the parameters (large for partial coverage).
    pub condition: f64,
    /// Models compared by [`FitKind::Auto`] (empty otherwise).
    pub candidates: Vec<CandidateFit>,
    /// Warnings worth showing a user (limited coverage, many outliers).
    pub notes: Vec<String>,
}

impl MagFit {
    /// `b_c = D_s (b − b_h)`.
    pub fn correct(&self, b: &Vector3<f64>) -> Vector3<f64> {
        self.soft_iron * (b - self.hard_iron)
    }

    /// The [`MagModel`] with this hard and soft iron and the given intrinsic model (the one
    /// the fitted samples were corrected with, identity for raw samples).
    pub fn model(&self, intrinsic: IntrinsicModel<f64>) -> Result<MagModel<f64>, MagCalError> {
        MagModel::new(intrinsic, self.hard_iron, self.soft_iron)
            .map_err(|_| MagCalError::Singular { what: "soft-iron" })
    }
}

impl std::fmt::Display for FitKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            FitKind::OffsetOnly => "offset-only",
            FitKind::Diagonal => "diagonal",
            FitKind::FullSymmetric => "full symmetric",
            FitKind::Auto => "automatic",
        })
    }
}

/// A multi-line human-readable report.
impl std::fmt::Display for MagFit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let h = &self.hard_iron;
        let d = &self.soft_iron;
        writeln!(
            f,
            "magnetometer calibration ({} fit{})",
            self.kind,
            if self.refined {
                ", geometrically refined"
            } else {
                ", algebraic"
            }
        )?;
        writeln!(f, "  hard iron b_h: [{:.6}, {:.6}, {:.6}]", h.x, h.y, h.z)?;
        for r in 0..3 {
            writeln!(
                f,
                "  {} [{:+.6}, {:+.6}, {:+.6}]",
                if r == 0 {
                    "soft iron D_s:"
                } else {
                    "              "
                },
                d[(r, 0)],
                d[(r, 1)],
                d[(r, 2)]
            )?;
        }
        writeln!(
            f,
            "  field strength F: {:.4} ({})",
            self.field_strength,
            if self.field_strength_given {
                "given"
            } else {
                "estimated, det D_s = 1"
            }
        )?;
        writeln!(
            f,
            "  residual: RMS (|b_c| − F)/F {:.3} %, std/mean {:.3} % on {} samples kept \
             ({:.3} % / {:.3} % on all; uncalibrated std/mean {:.3} %)",
            100.0 * self.residual.rms_relative,
            100.0 * self.residual.std_over_mean,
            self.residual.samples,
            100.0 * self.residual_all.rms_relative,
            100.0 * self.residual_all.std_over_mean,
            100.0 * self.uncalibrated.std_over_mean
        )?;
        writeln!(
            f,
            "  coverage: {:.1} % of the sphere of field directions ({} of {} cells)",
            100.0 * self.coverage.fraction,
            self.coverage.covered_cells,
            self.coverage.cells
        )?;
        writeln!(
            f,
            "  outliers rejected: {}; condition number {:.2e}",
            self.outliers.len(),
            self.condition
        )?;
        for c in &self.candidates {
            writeln!(
                f,
                "  candidate {}: RMS {:.3} %, BIC {:.1}",
                c.kind,
                100.0 * c.rms_relative,
                c.bic
            )?;
        }
        for n in &self.notes {
            writeln!(f, "  note: {n}")?;
        }
        Ok(())
    }
}

fn min_samples(shape: Shape) -> usize {
    (2 * shape.params()).max(10)
}

/// Fits hard and soft iron to magnetometer samples `b` (AN-1008 eq. 11: intrinsically
/// corrected readings, or raw readings when the intrinsic model is the identity) taken in a
/// constant field while the sensor is turned through many orientations.
///
/// # Errors
/// [`MagCalError::NotFinite`], [`MagCalError::TooFewSamples`],
/// [`MagCalError::PlanarRotation`], [`MagCalError::PoorlyDetermined`],
/// [`MagCalError::NotEllipsoid`], [`MagCalError::TooManyOutliers`],
/// [`MagCalError::NotConverged`], [`MagCalError::InvalidOption`]; each says what to collect
/// instead when the data are at fault.
///
/// # Examples
/// ```
/// use orient_calib::mag::{fit, MagFitOptions};
/// use nalgebra::Vector3;
/// // Readings on a sphere of radius 40 around (10, −5, 3), on a spiral over all directions.
/// let n = 400;
/// let samples: Vec<Vector3<f64>> = (0..n)
///     .map(|i| {
///         let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
///         let r = (1.0 - z * z).sqrt();
///         let phi = 2.399963 * i as f64;
///         Vector3::new(10.0, -5.0, 3.0) + 40.0 * Vector3::new(r * phi.cos(), r * phi.sin(), z)
///     })
///     .collect();
/// let cal = fit(&samples, &MagFitOptions::default()).unwrap();
/// assert!((cal.hard_iron - Vector3::new(10.0, -5.0, 3.0)).norm() < 1e-6);
/// assert!((cal.field_strength - 40.0).abs() < 1e-6);
/// ```
pub fn fit(samples: &[Vector3<f64>], opts: &MagFitOptions) -> Result<MagFit, MagCalError> {
    opts.validate()?;
    if let Some(index) = samples
        .iter()
        .position(|b| !b.iter().all(|v| v.is_finite()))
    {
        return Err(MagCalError::NotFinite { index });
    }
    let shape = opts.kind.shape();
    let need = min_samples(shape);
    let n = samples.len();
    if n < need {
        return Err(MagCalError::TooFewSamples { got: n, need });
    }
    let norm = Normalization::from_samples(samples)?;
    let (shares, normal) = super::coverage::direction_scatter(samples, &norm.mean);
    if shares[0] < opts.min_planar_share {
        return Err(MagCalError::PlanarRotation {
            smallest_share: shares[0],
            normal: [normal.x, normal.y, normal.z],
        });
    }

    // 2. Robust algebraic fit.
    let mut mask = vec![true; n];
    let mut map = algebraic_fit(&Scatter::accumulate(samples, &norm, None), shape)?;
    if let Some(rej) = opts.outliers {
        for _ in 0..rej.max_rounds {
            let next = classify(&map, samples, &norm, &rej);
            if next == mask {
                break;
            }
            mask = next;
            check_kept(&mask, need, &rej)?;
            map = algebraic_fit(&Scatter::accumulate(samples, &norm, Some(&mask)), shape)?;
        }
    }

    // 3. Geometric refinement with rejection, when the coverage allows it.
    let mut iterations = 0;
    let mut refined = false;
    let mut condition = f64::NAN;
    let mut notes = Vec::new();
    let algebraic_coverage = {
        // Only decides whether to refine: ~10⁵ evenly strided samples are plenty.
        let stride = (n / COARSE_SAMPLES).max(1);
        let dirs: Vec<Vector3<f64>> = samples
            .iter()
            .zip(&mask)
            .step_by(stride)
            .filter(|(_, k)| **k)
            .map(|(b, _)| map.shape * (norm.apply(b) - map.center))
            .collect();
        coverage(&dirs).fraction
    };
    let refine_now = opts.refine && algebraic_coverage >= opts.refine_min_coverage;
    if opts.refine && !refine_now {
        notes.push(format!(
            "geometric refinement skipped: coverage {:.0} % is below {:.0} %, the algebraic \
             (Li & Griffiths) fit is kept",
            100.0 * algebraic_coverage,
            100.0 * opts.refine_min_coverage
        ));
    }
    if refine_now {
        for _ in 0..4 {
            // The refinement is optional: when it cannot converge (motion data whose
            // residuals are dominated by something else than the ellipsoid), the algebraic
            // fit stands, with a note.
            let r = match refine(shape, &map, samples, &norm, &mask, opts.max_iterations) {
                Ok(r) => r,
                Err(e) => {
                    notes.push(format!(
                        "geometric refinement stopped ({e}); the algebraic (Li & Griffiths) fit \
                         is kept"
                    ));
                    break;
                }
            };
            iterations += r.iterations;
            condition = r.condition;
            map = r.map;
            refined = true;
            let Some(rej) = opts.outliers else { break };
            let next = classify(&map, samples, &norm, &rej);
            let changed = next.iter().zip(&mask).filter(|(a, b)| a != b).count();
            mask = next;
            check_kept(&mask, need, &rej)?;
            // A handful of samples crossing the threshold (at most 1 in 10⁴) moves the
            // solution far less than its statistical uncertainty: not worth another pass.
            if changed == 0 || (changed as f64) < 1e-4 * n as f64 {
                break;
            }
        }
    }
    if !condition.is_finite() {
        condition = condition_at(shape, &map, samples, &norm, &mask);
    }
    if condition.is_nan() || condition > opts.max_condition {
        return Err(MagCalError::PoorlyDetermined {
            what: shape.name(),
            condition,
            advice: "record more orientations (turn the sensor so that each axis points up and \
                     down), or fit fewer parameters (offset-only)"
                .into(),
        });
    }

    // 4. Model selection.
    let mut chosen = shape;
    let mut candidates = Vec::new();
    if opts.kind == FitKind::Auto {
        // The comparison needs no more than ~10⁵ samples; large logs are compared on an
        // evenly strided subset, and only the winner is refined on all samples.
        let subset = strided_subset(samples, &mask, COARSE_SAMPLES);
        let sub_mask = subset.as_ref().map(|v| vec![true; v.len()]);
        let (eval_samples, eval_mask): (&[Vector3<f64>], &[bool]) = match (&subset, &sub_mask) {
            (Some(v), Some(m)) => (v, m),
            _ => (samples, &mask),
        };
        let kept = eval_mask.iter().filter(|&&m| m).count() as f64;
        let bic = |s: Shape, m: &SphereMap| {
            let rss: f64 = eval_samples
                .iter()
                .zip(eval_mask)
                .filter(|(_, k)| **k)
                .map(|(b, _)| m.residual(&norm.apply(b)).powi(2))
                .sum();
            (
                (rss / kept).sqrt(),
                kept * (rss / kept).max(1e-300).ln() + s.params() as f64 * kept.ln(),
            )
        };
        let (rms, b) = bic(Shape::Full, &map);
        candidates.push(CandidateFit {
            kind: FitKind::FullSymmetric,
            rms_relative: rms,
            bic: b,
        });
        let mut best = (b, Shape::Full, map);
        for s in [Shape::Diagonal, Shape::Sphere] {
            let Ok(mut m) = algebraic_fit(
                &Scatter::accumulate(eval_samples, &norm, Some(eval_mask)),
                s,
            ) else {
                continue;
            };
            if refine_now {
                match refine(s, &m, eval_samples, &norm, eval_mask, opts.max_iterations) {
                    Ok(r) => m = r.map,
                    Err(_) => continue,
                }
            }
            let (rms, b) = bic(s, &m);
            candidates.push(CandidateFit {
                kind: FitKind::from_shape(s),
                rms_relative: rms,
                bic: b,
            });
            if b < best.0 {
                best = (b, s, m);
            }
        }
        chosen = best.1;
        map = best.2;
        if chosen != Shape::Full {
            let refined_chosen = if refine_now {
                refine(chosen, &map, samples, &norm, &mask, opts.max_iterations).ok()
            } else {
                None
            };
            if let Some(r) = refined_chosen {
                map = r.map;
                iterations += r.iterations;
                condition = r.condition;
            } else {
                condition = condition_at(chosen, &map, samples, &norm, &mask);
            }
        }
    }

    // 5. Scale and report.
    let raw = norm.to_raw(&map);
    let (field_strength, given) = match opts.field_strength {
        FieldStrength::Given(f) => (f, true),
        FieldStrength::Estimate => (raw.shape.determinant().powf(-1.0 / 3.0), false),
    };
    if !(field_strength.is_finite() && field_strength > 0.0) {
        return Err(MagCalError::Singular { what: "soft-iron" });
    }
    let soft_iron = raw.shape * field_strength;
    let hard_iron = raw.center;
    let corrected: Vec<Vector3<f64>> = samples
        .iter()
        .map(|b| soft_iron * (b - hard_iron))
        .collect();
    let residual = ResidualStats::from_fields(
        corrected
            .iter()
            .zip(&mask)
            .filter(|(_, k)| **k)
            .map(|(b, _)| b),
        field_strength,
    );
    let residual_all = ResidualStats::from_fields(&corrected, field_strength);
    let mean_raw = samples.iter().map(|b| b.norm()).sum::<f64>() / n as f64;
    let uncalibrated = ResidualStats::from_fields(samples, mean_raw);
    // A fit that leaves the magnitudes more scattered than the raw readings describes
    // nothing (a small cap of the sphere, through which a small ellipsoid fits as well).
    // The ratio of the field strength to the readings is no test: real hard iron can be
    // several times the field (the QMC5883L recordings: 6 F).
    if residual.std_over_mean > uncalibrated.std_over_mean {
        return Err(MagCalError::WorseThanRaw {
            calibrated: 100.0 * residual.std_over_mean,
            raw: 100.0 * uncalibrated.std_over_mean,
        });
    }
    let kept_dirs: Vec<Vector3<f64>> = corrected
        .iter()
        .zip(&mask)
        .filter(|(_, k)| **k)
        .map(|(b, _)| *b)
        .collect();
    let coverage = coverage(&kept_dirs);
    let outliers: Vec<usize> = mask
        .iter()
        .enumerate()
        .filter(|(_, k)| !**k)
        .map(|(i, _)| i)
        .collect();
    if coverage.fraction < 0.6 || !coverage.missing.is_empty() {
        notes.push(format!(
            "limited orientation coverage: {:.0} % of the sphere of field directions; the \
             soft-iron estimate extrapolates into the missing part",
            100.0 * coverage.fraction
        ));
        notes.extend(coverage.missing.iter().cloned());
    }
    if !outliers.is_empty() {
        notes.push(format!(
            "{} of {} samples ({:.1} %) rejected as disturbed",
            outliers.len(),
            n,
            100.0 * outliers.len() as f64 / n as f64
        ));
    }
    if condition > 1e6 {
        notes.push(format!(
            "parameters poorly determined (condition number {condition:.1e}): more \
             orientations would improve the fit"
        ));
    }
    Ok(MagFit {
        kind: FitKind::from_shape(chosen),
        hard_iron,
        soft_iron,
        field_strength,
        field_strength_given: given,
        residual,
        residual_all,
        uncalibrated,
        coverage,
        outliers,
        refined,
        iterations,
        condition,
        candidates,
        notes,
    })
}

/// Inlier mask from the robust spread of the relative radial residuals.
fn classify(
    map: &SphereMap,
    samples: &[Vector3<f64>],
    norm: &Normalization,
    rej: &OutlierRejection,
) -> Vec<bool> {
    let e: Vec<f64> = samples
        .iter()
        .map(|b| map.residual(&norm.apply(b)))
        .collect();
    let med = median(e.clone());
    let mad = median(e.iter().map(|v| (v - med).abs()).collect());
    let sigma = (1.4826 * mad).max(1e-12);
    let limit = rej.threshold * sigma;
    e.iter().map(|v| (v - med).abs() <= limit).collect()
}

fn check_kept(mask: &[bool], need: usize, rej: &OutlierRejection) -> Result<(), MagCalError> {
    let kept = mask.iter().filter(|&&m| m).count();
    let rejected = mask.len() - kept;
    if rejected as f64 > rej.max_fraction * mask.len() as f64 {
        return Err(MagCalError::TooManyOutliers {
            rejected,
            total: mask.len(),
        });
    }
    if kept < need {
        return Err(MagCalError::TooFewSamples { got: kept, need });
    }
    Ok(())
}

fn median(mut v: Vec<f64>) -> f64 {
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    let mid = n / 2;
    let (_, m, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
    let hi = *m;
    if n % 2 == 1 {
        hi
    } else {
        let lo = v[..mid].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        0.5 * (lo + hi)
    }
}
