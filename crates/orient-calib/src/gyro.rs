//! Rate-gyro calibration: bias at rest, scale and misalignment from the rotations between
//! static poses, and acceleration sensitivity `C_ag`.
//!
//! * Scale and misalignment: Tedaldi, Pretto, Menegatti, "A robust and easy to implement
//!   method for IMU calibration without external equipments", ICRA 2014, Sec. III-B / IV-C.
//!   Between two consecutive static intervals the corrected rate `ω = C (ω_raw − b)` is
//!   integrated (quaternion kinematics `q̇ = ½ q ⊗ (0, ω)`, fourth-order Runge–Kutta with the
//!   rate interpolated linearly between samples); the rotation must carry the gravity direction
//!   measured by the calibrated accelerometer in the first interval onto the one measured in
//!   the next. `C` (nine entries: three scales and six misalignments, expressed in the
//!   accelerometer frame) minimises the squared direction differences (Levenberg–Marquardt).
//!   The bias comes from the initial rest, as in the paper.
//! * `C_ag` (AN-1008 eq. 6): at rest `ω_raw = β + C_ag a` (earth rate neglected), so the gyro
//!   means of static poses regressed on the calibrated specific force give `β` and `C_ag` by
//!   linear least squares.

use crate::accel_multipos::split_gain;
use crate::error::CalibError;
use crate::lm;
use crate::report::QualityReport;
use crate::static_detect::StaticInterval;
use nalgebra::{DMatrix, DVector, Matrix3, Quaternion, UnitQuaternion, Vector3};
use orient_core::models::{GyroModel, IntrinsicModel, ThermalVec3};

/// Gyro bias as the mean of a rest period (raw units).
pub fn gyro_bias_at_rest(gyr_raw: &[Vector3<f64>]) -> Result<Vector3<f64>, CalibError> {
    if gyr_raw.is_empty() {
        return Err(CalibError::insufficient(
            "no gyro samples at rest",
            "record the sensor at rest (e.g. the initial 30–50 s of a calibration session)",
        ));
    }
    crate::error::check_finite("gyro", gyr_raw.iter().flat_map(|v| v.iter()))?;
    Ok(gyr_raw.iter().sum::<Vector3<f64>>() / gyr_raw.len() as f64)
}

/// `q̇ = ½ q ⊗ (0, ω)`.
fn qdot(q: &Quaternion<f64>, w: &Vector3<f64>) -> Quaternion<f64> {
    q * Quaternion::new(0.0, w.x, w.y, w.z) * 0.5
}

/// Integrates body rates from sample `from` to sample `to` (`to > from`) with RK4, the rate
/// linear between samples. Returns `q` with `v_from = q ⊗ v_to` (the attitude at `to`
/// relative to `from`).
pub fn integrate_rk4(
    rate: impl Fn(usize) -> Vector3<f64>,
    t_s: &[f64],
    from: usize,
    to: usize,
) -> UnitQuaternion<f64> {
    let mut q = Quaternion::identity();
    let mut w0 = rate(from);
    for k in from..to {
        let w1 = rate(k + 1);
        let h = t_s[k + 1] - t_s[k];
        let wm = (w0 + w1) * 0.5;
        let k1 = qdot(&q, &w0);
        let k2 = qdot(&(q + k1 * (h / 2.0)), &wm);
        let k3 = qdot(&(q + k2 * (h / 2.0)), &wm);
        let k4 = qdot(&(q + k3 * h), &w1);
        q += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        q = q.normalize();
        w0 = w1;
    }
    UnitQuaternion::new_normalize(q)
}

/// Options of [`calibrate_gyro_rotations`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GyroCalibConfig {
    /// Nominal scale, rad/s per raw unit (from the data sheet). `None`: found by a
    /// one-dimensional search before the full fit.
    pub nominal_rad_s_per_raw: Option<f64>,
    /// Levenberg–Marquardt iteration limit.
    pub max_iterations: usize,
}

impl Default for GyroCalibConfig {
    fn default() -> Self {
        Self {
            nominal_rad_s_per_raw: None,
            max_iterations: 100,
        }
    }
}

/// Result of a gyro calibration from rotations.
#[derive(Clone, Debug, PartialEq)]
pub struct GyroCalibration {
    /// The AN-1008 gyro model (sensitivity in raw units per rad/s, bias raw; `C_ag` zero).
    pub model: GyroModel<f64>,
    /// `C`: maps `raw − bias` to rad/s in the accelerometer frame.
    pub correction: Matrix3<f64>,
    /// Fit quality; residuals are the angles between predicted and measured gravity
    /// directions after each rotation, degrees.
    pub report: QualityReport,
}

struct RotationProblem<'a> {
    gyr: &'a [Vector3<f64>],
    t_s: &'a [f64],
    dirs: Vec<Vector3<f64>>,
    intervals: &'a [StaticInterval],
    bias: Vector3<f64>,
}

impl RotationProblem<'_> {
    fn predicted(&self, c: &Matrix3<f64>) -> Vec<Vector3<f64>> {
        (0..self.intervals.len() - 1)
            .map(|i| {
                let from = self.intervals[i].end - 1;
                let to = self.intervals[i + 1].start;
                let q = integrate_rk4(|k| c * (self.gyr[k] - self.bias), self.t_s, from, to);
                q.inverse_transform_vector(&self.dirs[i])
            })
            .collect()
    }
    fn residuals(&self, c: &Matrix3<f64>) -> DVector<f64> {
        let p = self.predicted(c);
        let mut r = DVector::zeros(3 * p.len());
        for (i, u) in p.iter().enumerate() {
            let d = u - self.dirs[i + 1];
            r.fixed_rows_mut::<3>(3 * i).copy_from(&d);
        }
        r
    }
    fn angles_deg(&self, c: &Matrix3<f64>) -> Vec<f64> {
        self.predicted(c)
            .iter()
            .enumerate()
            .map(|(i, u)| {
                let v = self.dirs[i + 1];
                u.cross(&v).norm().atan2(u.dot(&v)).to_degrees()
            })
            .collect()
    }
}

/// Calibrates gyro scale and misalignment from the rotations between consecutive static
/// intervals. `gravity_dirs[i]` is the calibrated accelerometer mean of `intervals[i]` (any
/// length; normalised here), `t_s` the sample times, `bias` the gyro bias at rest (raw).
pub fn calibrate_gyro_rotations(
    gyr_raw: &[Vector3<f64>],
    t_s: &[f64],
    gravity_dirs: &[Vector3<f64>],
    intervals: &[StaticInterval],
    bias: &Vector3<f64>,
    config: &GyroCalibConfig,
) -> Result<GyroCalibration, CalibError> {
    if gyr_raw.len() != t_s.len() {
        return Err(CalibError::invalid(
            format!(
                "{} gyro samples but {} time stamps",
                gyr_raw.len(),
                t_s.len()
            ),
            "pass one time stamp per sample",
        ));
    }
    if intervals.len() != gravity_dirs.len() {
        return Err(CalibError::invalid(
            format!(
                "{} intervals but {} gravity directions",
                intervals.len(),
                gravity_dirs.len()
            ),
            "pass one calibrated accelerometer mean per static interval",
        ));
    }
    if intervals.len() < 4 {
        return Err(CalibError::insufficient(
            format!(
                "only {} rotations between static poses",
                intervals.len().saturating_sub(1)
            ),
            "collect at least 9 rotations between static poses, about all three axes",
        ));
    }
    crate::error::check_finite("gyro", gyr_raw.iter().flat_map(|v| v.iter()))?;
    crate::error::check_finite("time stamps", t_s.iter())?;
    for w in intervals.windows(2) {
        if w[0].is_empty()
            || w[1].start < w[0].end
            || w[1].start > gyr_raw.len()
            || w[1].end > gyr_raw.len()
        {
            return Err(CalibError::invalid(
                "static intervals must be non-empty, ordered, disjoint and inside the log",
                "pass the intervals found by static_detect::detect_static",
            ));
        }
    }
    if t_s.windows(2).any(|w| w[1] <= w[0]) {
        return Err(CalibError::invalid(
            "time stamps are not strictly increasing",
            "fix or regenerate the time stamps",
        ));
    }
    let dirs: Vec<Vector3<f64>> = gravity_dirs
        .iter()
        .map(|d| {
            d.try_normalize(1e-300).ok_or_else(|| {
                CalibError::invalid(
                    "a gravity direction is zero",
                    "pass calibrated accelerometer means",
                )
            })
        })
        .collect::<Result<_, _>>()?;
    let prob = RotationProblem {
        gyr: gyr_raw,
        t_s,
        dirs,
        intervals,
        bias: *bias,
    };
    let cost = |s: f64| prob.residuals(&(Matrix3::identity() * s)).norm_squared();
    let s0 = match config.nominal_rad_s_per_raw {
        Some(s) if s.is_finite() && s > 0.0 => s,
        Some(s) => {
            return Err(CalibError::invalid(
                format!("nominal gyro scale {s} is not positive"),
                "pass rad/s per raw unit, or None to search",
            ));
        }
        None => {
            // Coarse log-spaced search over 1e-7 … 10 rad/s per raw unit, then golden section.
            let grid: Vec<f64> = (0..=64)
                .map(|i| 10f64.powf(-7.0 + 8.0 * i as f64 / 64.0))
                .collect();
            let (ib, _) = grid
                .iter()
                .enumerate()
                .map(|(i, &s)| (i, cost(s)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .expect("grid not empty");
            let (mut lo, mut hi) = (grid[ib.saturating_sub(1)].ln(), grid[(ib + 1).min(64)].ln());
            let phi = (5f64.sqrt() - 1.0) / 2.0;
            for _ in 0..60 {
                let m1 = hi - phi * (hi - lo);
                let m2 = lo + phi * (hi - lo);
                if cost(m1.exp()) < cost(m2.exp()) {
                    hi = m2;
                } else {
                    lo = m1;
                }
            }
            ((lo + hi) / 2.0).exp()
        }
    };
    let x0 = DVector::from_column_slice(Matrix3::<f64>::identity().scale(s0).as_slice());
    let typical = DVector::from_element(9, s0);
    let sol = lm::minimize(
        |x| {
            let c = Matrix3::from_column_slice(x.as_slice());
            Some(prob.residuals(&c))
        },
        x0,
        &typical,
        config.max_iterations,
        "gyro rotation fit",
    )?;
    let c = Matrix3::from_column_slice(sol.params.as_slice());
    let mut report = QualityReport {
        residual_unit: "deg",
        iterations: sol.iterations,
        ..Default::default()
    };
    report.condition_number = lm::scaled_condition_number(&sol.jacobian);
    if report.condition_number > 1e4 {
        report.warnings.push(format!(
            "poorly conditioned rotation set (condition number {:.3e}); rotate about all three axes",
            report.condition_number
        ));
    }
    let spans: Vec<(usize, usize)> = intervals
        .windows(2)
        .map(|w| (w[0].end - 1, w[1].start))
        .collect();
    report.set_residuals(&spans, &prob.angles_deg(&c));
    let (m, s) = split_gain(&c)?;
    let model = GyroModel {
        intrinsic: IntrinsicModel::new(m, ThermalVec3::constant(s), ThermalVec3::constant(*bias))?,
        g_sensitivity: Matrix3::zeros(),
    };
    Ok(GyroCalibration {
        model,
        correction: c,
        report,
    })
}

/// Result of [`fit_g_sensitivity`].
#[derive(Clone, Debug, PartialEq)]
pub struct GSensitivityFit {
    /// `C_ag`, raw gyro units per m/s².
    pub g_sensitivity: Matrix3<f64>,
    /// Bias `β` (raw) with the g-dependent part removed.
    pub bias: Vector3<f64>,
    /// Residuals: norm of each pose's gyro-mean residual, raw units; condition number of the
    /// column-normalised design matrix.
    pub report: QualityReport,
}

/// Fits `ω_raw,i = β + C_ag a_i` over static poses by linear least squares; `gyr_means[i]` is
/// the raw gyro mean and `acc_means[i]` the calibrated accelerometer mean (m/s²) of pose `i`.
/// Needs at least 4 poses whose gravity directions span three dimensions (12 well-spread
/// poses give a good estimate).
pub fn fit_g_sensitivity(
    gyr_means: &[Vector3<f64>],
    acc_means: &[Vector3<f64>],
) -> Result<GSensitivityFit, CalibError> {
    let n = gyr_means.len();
    if n != acc_means.len() {
        return Err(CalibError::invalid(
            format!("{n} gyro means but {} accelerometer means", acc_means.len()),
            "pass one gyro and one accelerometer mean per static pose",
        ));
    }
    if n < 5 {
        return Err(CalibError::insufficient(
            format!("only {n} static poses for the 12 terms of β and C_ag"),
            "collect at least 12 static poses spread over all orientations",
        ));
    }
    crate::error::check_finite(
        "means",
        gyr_means.iter().chain(acc_means).flat_map(|v| v.iter()),
    )?;
    let a = DMatrix::from_fn(n, 4, |r, c| if c == 0 { 1.0 } else { acc_means[r][c - 1] });
    let mut report = QualityReport {
        residual_unit: "raw",
        ..Default::default()
    };
    report.condition_number = lm::scaled_condition_number(&a);
    if !report.condition_number.is_finite() || report.condition_number >= 1e6 {
        return Err(CalibError::degenerate(
            format!(
                "the gravity directions of the poses do not span 3-D (condition number {:.2e})",
                report.condition_number
            ),
            "collect static poses with every axis up, down and tilted (12 well-spread poses)",
        ));
    }
    if report.condition_number > 30.0 {
        report.warnings.push(format!(
            "poorly spread poses for C_ag (condition number {:.1})",
            report.condition_number
        ));
    }
    let svd = a.clone().svd(true, true);
    let mut x = DMatrix::zeros(4, 3);
    for axis in 0..3 {
        let b = DVector::from_iterator(n, gyr_means.iter().map(|g| g[axis]));
        let sol = svd.solve(&b, 1e-12).map_err(|e| {
            CalibError::degenerate(
                format!("least squares failed: {e}"),
                "collect well-spread poses",
            )
        })?;
        x.set_column(axis, &sol);
    }
    let bias = Vector3::new(x[(0, 0)], x[(0, 1)], x[(0, 2)]);
    // Row r of C_ag (gyro axis r) holds the coefficients of a_x, a_y, a_z.
    let g_sensitivity = Matrix3::from_fn(|r, c| x[(c + 1, r)]);
    let res: Vec<f64> = gyr_means
        .iter()
        .zip(acc_means)
        .map(|(g, acc)| (g - bias - g_sensitivity * acc).norm())
        .collect();
    let spans: Vec<(usize, usize)> = (0..n).map(|i| (i, i + 1)).collect();
    report.set_residuals(&spans, &res);
    Ok(GSensitivityFit {
        g_sensitivity,
        bias,
        report,
    })
}

/// `model` with the acceleration sensitivity of `fit`, whose poses were recorded at about
/// `temp_c` (`None`: the model's reference temperature), from the raw gyro means.
///
/// The fit determines two things: `C_ag`, and the g-free bias `β` *at the session's
/// temperature* (each pose's bias at rest contains `C_ag a` of that pose, which the fit
/// separates). It says nothing about how the bias changes with temperature, so a thermal
/// model `β(T)` of `model` (from `orient calibrate thermal`) keeps its shape: every axis'
/// polynomial is shifted by the constant `β_fit − β(temp_c)`, so that it passes through the
/// fitted bias at the session's temperature. (The shape itself was fitted at one pose and
/// so contains that pose's constant `C_ag a`; the shift removes exactly that.) Misalignment
/// and sensitivity are kept.
pub fn with_g_sensitivity(
    model: &GyroModel<f64>,
    fit: &GSensitivityFit,
    temp_c: Option<f64>,
) -> Result<GyroModel<f64>, CalibError> {
    if temp_c.is_some_and(|t| !t.is_finite()) {
        return Err(CalibError::invalid(
            "the session temperature is not finite",
            "pass the mean temperature of the poses in °C, or None",
        ));
    }
    let i = &model.intrinsic;
    let old = i.bias();
    let offset = fit.bias - old.eval(temp_c);
    let shift = |p: &orient_core::models::ThermalPoly<f64>, d: f64| {
        let mut c = p.coeffs().to_vec();
        c[0] += d;
        let (lo, hi) = p.range();
        orient_core::models::ThermalPoly::new(&c, p.t_ref(), lo, hi)
    };
    let bias = ThermalVec3 {
        x: shift(&old.x, offset.x)?,
        y: shift(&old.y, offset.y)?,
        z: shift(&old.z, offset.z)?,
    };
    Ok(GyroModel {
        intrinsic: IntrinsicModel::new(*i.misalignment(), *i.sensitivity(), bias)?,
        g_sensitivity: fit.g_sensitivity,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rk4_integrates_a_constant_rate_exactly() {
        let t: Vec<f64> = (0..=100).map(|i| i as f64 * 0.01).collect();
        let w = Vector3::new(0.3, -0.2, 1.1);
        let q = integrate_rk4(|_| w, &t, 0, 100);
        let truth = UnitQuaternion::from_scaled_axis(w * 1.0);
        assert!(q.angle_to(&truth) < 1e-9, "{}", q.angle_to(&truth));
    }
}
