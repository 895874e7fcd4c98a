//! Magnetometer-to-accelerometer alignment: the rotation a symmetric soft-iron matrix leaves
//! free.
//!
//! The ellipsoid fit determines `D_sᵀ D_s` only, so `R D_s` fits the readings equally well
//! for every rotation `R`; the symmetric `D_s` of [`super::fit()`] is the one with no rotation,
//! which leaves the magnetometer axes wherever the sensor (and the soft iron) put them. Any
//! residual rotation between the calibrated magnetic axes and the inertial axes is a heading
//! (and tilt) error.
//!
//! The fix uses the fact that, in a constant field, the angle between gravity and the field
//! (90° plus the dip) is the same in every orientation. With `ĝ_i` the accelerometer
//! direction and `m̂_i` the calibrated field direction of a sample at rest, `R` and
//! `c = −sin(dip)` minimise `Σ (ĝ_i · R m̂_i − c)²` — the variance of the dip cosine. Gauss–
//! Newton on a rotation vector: with `R = exp([δ]×) R₀` and `w_i = R₀ m̂_i`,
//! `∂(ĝ_i · R m̂_i)/∂δ = w_i × ĝ_i` at `δ = 0`, and `∂/∂c = −1`.
//!
//! `R` is observable only when the orientations vary about at least two axes: turning the
//! sensor about the vertical alone leaves the rotation about the vertical undetermined,
//! which is detected from the eigenvalues of the rotation block of the normal matrix.
//!
//! This is the "dot product invariance" idea of e.g. X. Li and Z. Li, "A new calibration
//! method for tri-axial field sensors in strap-down navigation systems", Meas. Sci. Technol.
//! 23 (2012), here solved for a rotation only because the scale and shape are already known.

use super::error::MagCalError;
use nalgebra::{Matrix3, Matrix4, Rotation3, Vector3, Vector4};
use orient_core::models::MagModel;

/// Options of [`align_to_accel`]; `Default` gives the documented defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AlignOptions {
    /// Samples whose accelerometer magnitude differs from the median magnitude by more than
    /// this fraction are treated as moving and skipped. Default 0.05.
    pub accel_norm_tolerance: f64,
    /// Samples whose calibrated field magnitude differs from the median by more than this
    /// fraction are treated as disturbed and skipped. Default 0.1.
    pub mag_norm_tolerance: f64,
    /// Gauss–Newton iteration limit. Default 200 (data with large residuals, such as a sensor
    /// moving fast, converge only linearly).
    pub max_iterations: usize,
    /// Fewest usable samples. Default 20.
    pub min_samples: usize,
    /// Refuse when the smallest eigenvalue of the rotation normal matrix is below this
    /// fraction of the largest. Default 1e-3.
    pub min_observability: f64,
}

impl Default for AlignOptions {
    fn default() -> Self {
        Self {
            accel_norm_tolerance: 0.05,
            mag_norm_tolerance: 0.1,
            max_iterations: 200,
            min_samples: 20,
            min_observability: 1e-3,
        }
    }
}

/// Result of [`align_to_accel`].
#[derive(Clone, Debug, PartialEq)]
pub struct MagAccelAlignment {
    /// `R`: calibrated magnetometer axes → accelerometer axes.
    pub rotation: Rotation3<f64>,
    /// Magnetic dip (inclination) in rad, positive when the field points below the
    /// horizon (northern hemisphere).
    pub dip_rad: f64,
    /// `D = R D_s`, the soft-iron matrix to put in the [`MagModel`].
    pub soft_iron: Matrix3<f64>,
    /// The input model with its soft iron replaced by `R D_s`.
    pub model: MagModel<f64>,
    /// RMS of `ĝ·m̂ − c` before alignment (with its own best `c`).
    pub residual_before: f64,
    /// RMS of `ĝ·R m̂ − c` after alignment.
    pub residual_after: f64,
    /// Samples used (at rest and undisturbed).
    pub samples_used: usize,
    /// Gauss–Newton iterations.
    pub iterations: usize,
}

impl MagAccelAlignment {
    /// Rotation angle of `R` in rad.
    pub fn angle_rad(&self) -> f64 {
        self.rotation.angle()
    }
}

/// Estimates the rotation between the calibrated magnetometer axes of `model` and the
/// accelerometer axes, from paired samples `accel` (specific force, any unit, accelerometer
/// axes) and `mag` (the readings `model.correct` takes), and returns the model with
/// `D = R D_s`.
///
/// # Errors
/// [`MagCalError::LengthMismatch`], [`MagCalError::NotFinite`],
/// [`MagCalError::TooFewSamples`] (too few samples at rest),
/// [`MagCalError::PoorlyDetermined`] (the sensor was not tilted about two axes),
/// [`MagCalError::NotConverged`], [`MagCalError::InvalidOption`].
pub fn align_to_accel(
    accel: &[Vector3<f64>],
    mag: &[Vector3<f64>],
    model: &MagModel<f64>,
    opts: &AlignOptions,
) -> Result<MagAccelAlignment, MagCalError> {
    if accel.len() != mag.len() {
        return Err(MagCalError::LengthMismatch {
            accel: accel.len(),
            mag: mag.len(),
        });
    }
    for (name, tol) in [
        ("accel_norm_tolerance", opts.accel_norm_tolerance),
        ("mag_norm_tolerance", opts.mag_norm_tolerance),
    ] {
        if !(tol.is_finite() && tol > 0.0) {
            return Err(MagCalError::InvalidOption {
                name,
                reason: "must be positive and finite",
            });
        }
    }
    if opts.max_iterations == 0 {
        return Err(MagCalError::InvalidOption {
            name: "max_iterations",
            reason: "must be at least 1",
        });
    }
    if let Some(index) = accel
        .iter()
        .zip(mag)
        .position(|(a, m)| !(a.iter().chain(m.iter()).all(|v| v.is_finite())))
    {
        return Err(MagCalError::NotFinite { index });
    }
    let corrected: Vec<Vector3<f64>> = mag.iter().map(|m| model.correct(m, None)).collect();
    let a_med = median(accel.iter().map(|a| a.norm()).collect());
    let m_med = median(corrected.iter().map(|m| m.norm()).collect());
    let pairs: Vec<(Vector3<f64>, Vector3<f64>)> = accel
        .iter()
        .zip(&corrected)
        .filter(|(a, m)| {
            let (na, nm) = (a.norm(), m.norm());
            na > 0.0
                && nm > 0.0
                && (na / a_med - 1.0).abs() <= opts.accel_norm_tolerance
                && (nm / m_med - 1.0).abs() <= opts.mag_norm_tolerance
        })
        .map(|(a, m)| (a.normalize(), m.normalize()))
        .collect();
    let need = opts.min_samples.max(4);
    if pairs.len() < need {
        return Err(MagCalError::TooFewSamples {
            got: pairs.len(),
            need,
        });
    }
    let nf = pairs.len() as f64;
    let rms_about_mean = |r: &Rotation3<f64>| {
        let dots: Vec<f64> = pairs.iter().map(|(g, m)| g.dot(&(r * m))).collect();
        let c = dots.iter().sum::<f64>() / nf;
        let var = dots.iter().map(|d| (d - c).powi(2)).sum::<f64>() / nf;
        (c, var.sqrt())
    };
    let (mut c, residual_before) = rms_about_mean(&Rotation3::identity());
    let mut rot = Rotation3::identity();
    let mut iterations = 0;
    let mut converged = false;
    while iterations < opts.max_iterations {
        iterations += 1;
        let mut jtj = Matrix4::zeros();
        let mut jtr = Vector4::zeros();
        for (g, m) in &pairs {
            let w = rot * m;
            let r = g.dot(&w) - c;
            let jr = w.cross(g);
            let j = Vector4::new(jr.x, jr.y, jr.z, -1.0);
            jtj += j * j.transpose();
            jtr += j * r;
        }
        let rot_block = jtj.fixed_view::<3, 3>(0, 0).into_owned();
        let eig = ((rot_block + rot_block.transpose()) * 0.5).symmetric_eigenvalues();
        let (lo, hi) = (eig.min(), eig.max());
        if !(hi > 0.0 && lo / hi >= opts.min_observability) {
            return Err(not_observable(if lo > 0.0 {
                hi / lo
            } else {
                f64::INFINITY
            }));
        }
        let Some(chol) = jtj.cholesky() else {
            return Err(not_observable(f64::INFINITY));
        };
        let delta = -chol.solve(&jtr);
        let dv = Vector3::new(delta.x, delta.y, delta.z);
        rot = Rotation3::new(dv) * rot;
        c += delta.w;
        // Converged when the step is far below any meaningful angle (1e-10 rad): with tens of
        // thousands of noisy samples, rounding in the normal equations keeps the Gauss–Newton
        // step at ~1e-12 rather than zero, so a stricter test never ends.
        if dv.norm() < 1e-10 && delta.w.abs() < 1e-10 {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(MagCalError::NotConverged {
            what: "magnetometer-accelerometer alignment (Gauss–Newton)",
            iterations,
        });
    }
    let (c_final, residual_after) = rms_about_mean(&rot);
    let soft_iron = rot.matrix() * model.soft_iron();
    let aligned = MagModel::new(model.intrinsic, *model.hard_iron(), soft_iron)
        .map_err(|_| MagCalError::Singular { what: "soft-iron" })?;
    Ok(MagAccelAlignment {
        rotation: rot,
        dip_rad: (-c_final).clamp(-1.0, 1.0).asin(),
        soft_iron,
        model: aligned,
        residual_before,
        residual_after,
        samples_used: pairs.len(),
        iterations,
    })
}

fn not_observable(condition: f64) -> MagCalError {
    MagCalError::PoorlyDetermined {
        what: "magnetometer-accelerometer alignment",
        condition,
        advice: "the rotation about one axis is unobservable because the sensor was turned about \
                 a single axis: hold it still in several orientations tilted about two different \
                 axes (e.g. on each of its six faces)"
            .into(),
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mid = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
    *m
}
