//! Joint maximum-likelihood refinement of the accelerometer and gyro calibration of a
//! multi-position session.
//!
//! Tedaldi, Pretto, Menegatti ("A robust and easy to implement method for IMU calibration
//! without external equipments", ICRA 2014) calibrate in two stages: the accelerometer from the
//! *norm* of each static mean (Sec. III-A), then the gyro from the rotations between poses with
//! the accelerometer held fixed (Sec. III-B). The norm uses one of the three components of each
//! static mean; the two tangential components (the direction of gravity) are thrown away,
//! because without an orientation reference they carry no information on the accelerometer.
//! The gyro integration between consecutive poses *is* such a reference: it ties each pose's
//! orientation to its neighbours', so the directions then also constrain the accelerometer.
//!
//! This module solves the joint problem as one weighted nonlinear least-squares problem — the
//! maximum-likelihood estimate under white Gaussian noise (the formulation of batch
//! IMU calibration, e.g. Rohac et al., "Calibration of low-cost triaxial inertial sensors",
//! IEEE I&M Magazine 2015, and the bundle-adjustment view of Furgale et al., IROS 2013):
//!
//! * unknowns: the nine accelerometer terms of [`crate::accel_multipos`] (`T K` upper
//!   triangular, bias `b_a`), the gyro correction `C_g` (nine entries, expressed in the
//!   accelerometer frame as in [`crate::gyro`]), the gyro bias `b_g`, and the orientation
//!   `R_i` (sensor → earth) of every static pose (yaw of the first one fixed: only relative
//!   headings are observable);
//! * measurements, each whitened by its own standard deviation:
//!   - the raw accelerometer mean of pose `i`: `ā_i = (T K)⁻¹ R_iᵀ g_e + b_a + n`, with
//!     `σ = σ_a / √N_i` per axis (`σ_a` the per-sample noise pooled over all static intervals,
//!     `N_i` the samples of the pose, so the long initial rest counts for what it is worth);
//!   - the rotation between consecutive poses: `Log((ΔR_i)ᵀ R_iᵀ R_{i+1}) = n`, `ΔR_i` the
//!     integral of `C_g (ω_raw − b_g)` over the move (RK4, [`crate::gyro::integrate_rk4`]),
//!     `σ = σ_ω √(Δt·T_i)` per axis (angle random walk over the integration time `T_i`;
//!     `σ_ω` the per-sample gyro noise, pooled over the static intervals and mapped through
//!     `C_g`);
//!   - the gyro bias at rest: `b̄_rest = b_g + n`, `σ = σ_g,raw / √N_rest`, so the bias
//!     uncertainty enters every rotation through the parameters rather than through inflated
//!     weights.
//! * with [`JointConfig::estimate_g_sensitivity`] (the default) the gyro's acceleration
//!   sensitivity `C_ag` (AN-1008 eq. 6, nine more unknowns) joins them: the rate integrated
//!   over a move is `C_g (ω_raw − b_g − C_ag f(t))` (`f(t)` the accelerometer corrected by the
//!   starting calibration, held fixed: `C_ag` is small, so its product with an accelerometer
//!   correction is second order), and instead of the rest alone, the gyro mean of *every*
//!   static pose measures `ω̄_i = b_g + C_ag R_iᵀ g_e` (`σ = σ_g,raw/√N_i`) — the linear
//!   model of [`crate::gyro::fit_g_sensitivity`], here with the fitted orientations.
//!
//! Earth rate is neglected (as in Tedaldi's stage 2; 15 °/h, so a static gyro mean is off by
//! up to 7·10⁻⁵ rad/s, and a C_ag estimate by up to ≈ 0.04 °/s per g). The covariance
//! `(JᵀJ)⁻¹` of the whitened problem at the solution is the Cramér–Rao bound of the estimate
//! (evaluated at the estimate) and is reported as standard deviations.

use crate::accel_multipos::{AccelCalibration, accel_model_from_correction, correction_matrix};
use crate::error::CalibError;
use crate::gyro::{GyroCalibration, integrate_rk4};
use crate::lm;
use crate::report::QualityReport;
use crate::static_detect::StaticInterval;
use nalgebra::{DMatrix, DVector, Matrix3, UnitQuaternion, Vector3};
use orient_core::models::{GyroModel, IntrinsicModel, ThermalVec3};

/// Options of [`refine_joint`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointConfig {
    /// Local magnitude of gravity, m/s².
    pub gravity_m_s2: f64,
    /// Levenberg–Marquardt iteration limit.
    pub max_iterations: usize,
    /// Also estimate the gyro's acceleration sensitivity `C_ag` (AN-1008 eq. 6). The gyro
    /// mean of every static pose then measures `b_g + C_ag f_i` (instead of the initial rest
    /// alone measuring `b_g`), and the rate integrated over each move is
    /// `C_g (ω_raw − b_g − C_ag f(t))`, `f(t)` the accelerometer corrected by the starting
    /// calibration. Off: `C_ag = 0`, Tedaldi's model.
    pub estimate_g_sensitivity: bool,
}

impl Default for JointConfig {
    fn default() -> Self {
        Self {
            gravity_m_s2: orient_core::STANDARD_GRAVITY,
            max_iterations: 50,
            estimate_g_sensitivity: true,
        }
    }
}

/// The recording a joint refinement works on.
#[derive(Clone, Copy, Debug)]
pub struct JointInput<'a> {
    /// Raw accelerometer samples.
    pub acc_raw: &'a [Vector3<f64>],
    /// Raw gyro samples (same length).
    pub gyr_raw: &'a [Vector3<f64>],
    /// Sample times, s (same length, strictly increasing).
    pub t_s: &'a [f64],
    /// The static intervals, in time order (at least 4).
    pub intervals: &'a [StaticInterval],
    /// The rest period whose gyro mean is the bias measurement (usually the initial rest);
    /// with [`JointConfig::estimate_g_sensitivity`] the static intervals' gyro means take its
    /// place (it must still lie inside the log).
    pub rest: StaticInterval,
}

/// 1-σ uncertainties of the refined terms (Cramér–Rao bound at the estimate).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointStdDev {
    /// Accelerometer bias, raw units.
    pub accel_bias: Vector3<f64>,
    /// Accelerometer sensitivities (diagonal of `M_a S_a`), relative.
    pub accel_scale_rel: Vector3<f64>,
    /// Accelerometer misalignments `[M_xy, M_xz, M_yz]` of the unit-diagonal `M_a`, rad.
    pub accel_misalignment_rad: [f64; 3],
    /// Gyro sensitivities (diagonal of `M_g S_g`), relative.
    pub gyro_scale_rel: Vector3<f64>,
    /// Gyro bias, raw units.
    pub gyro_bias: Vector3<f64>,
    /// Largest 1-σ of the nine `C_ag` terms, raw gyro units per m/s² (0 when not estimated).
    pub g_sensitivity_max: f64,
}

/// Result of [`refine_joint`].
#[derive(Clone, Debug, PartialEq)]
pub struct JointCalibration {
    /// The refined accelerometer calibration; its report's residuals are the norms of the 3-D
    /// differences between each pose's calibrated mean and the gravity of its estimated
    /// orientation, m/s².
    pub accel: AccelCalibration,
    /// The refined gyro calibration (bias, and `C_ag` when estimated, included in the model);
    /// residuals are the angles between the integrated and the estimated rotation of each
    /// move, degrees.
    pub gyro: GyroCalibration,
    /// The refined gyro bias, raw units.
    pub gyro_bias: Vector3<f64>,
    /// Estimated orientation (sensor → NED earth) of every static interval; the heading is
    /// relative to the first pose.
    pub orientations: Vec<UnitQuaternion<f64>>,
    /// 1-σ uncertainties.
    pub std_dev: JointStdDev,
    /// Sum of squared whitened residuals divided by the degrees of freedom (≈ 1 when the
    /// noise model fits; much larger: the poses were not static or the model misses a term).
    pub chi2_per_dof: f64,
    /// Per-sample accelerometer noise, raw units (pooled over the static intervals).
    pub accel_noise_raw: Vector3<f64>,
    /// Per-sample gyro noise, raw units (pooled over the static intervals).
    pub gyro_noise_raw: Vector3<f64>,
}

/// Index layout of the parameter vector.
const ACC: usize = 0; // 9: α_yz, α_zy, α_zx, k_x, k_y, k_z, b_x, b_y, b_z
const GC: usize = 9; // 9: C_g column-major
const GB: usize = 18; // 3: b_g
const CAG: usize = 21; // 9: C_ag column-major, when estimated
// Then the poses: 2 for pose 0 (tilt), 3 for each further pose.

struct Problem<'a> {
    input: JointInput<'a>,
    g_e: Vector3<f64>,
    acc_means: Vec<Vector3<f64>>,
    /// 1/σ per axis of each pose mean.
    acc_w: Vec<Vector3<f64>>,
    /// 1/σ of each rotation (isotropic).
    rot_w: Vec<f64>,
    bias_rest: Vector3<f64>,
    bias_w: Vector3<f64>,
    /// With `C_ag`: the gyro mean of every pose and its 1/σ per axis.
    gyr_means: Vec<Vector3<f64>>,
    gyr_w: Vec<Vector3<f64>>,
    /// With `C_ag`: the calibrated specific force of every sample (starting calibration).
    f_samples: Vec<Vector3<f64>>,
    cag: bool,
    pose0: usize,
    r0: Vec<UnitQuaternion<f64>>,
}

impl Problem<'_> {
    fn n_poses(&self) -> usize {
        self.input.intervals.len()
    }
    fn pose_delta(&self, x: &DVector<f64>, i: usize) -> Vector3<f64> {
        if i == 0 {
            Vector3::new(x[self.pose0], x[self.pose0 + 1], 0.0)
        } else {
            let o = self.pose0 + 2 + 3 * (i - 1);
            Vector3::new(x[o], x[o + 1], x[o + 2])
        }
    }
    fn orientation(&self, x: &DVector<f64>, i: usize) -> UnitQuaternion<f64> {
        UnitQuaternion::from_scaled_axis(self.pose_delta(x, i)) * self.r0[i]
    }
    fn gyro_terms(&self, x: &DVector<f64>) -> (Matrix3<f64>, Vector3<f64>, Matrix3<f64>) {
        (
            Matrix3::from_column_slice(&x.as_slice()[GC..GC + 9]),
            Vector3::new(x[GB], x[GB + 1], x[GB + 2]),
            if self.cag {
                Matrix3::from_column_slice(&x.as_slice()[CAG..CAG + 9])
            } else {
                Matrix3::zeros()
            },
        )
    }
    /// Whether parameter `j` changes the integrated rotations.
    fn moves_depend_on(&self, j: usize) -> bool {
        (GC..GB + 3).contains(&j) || (self.cag && (CAG..CAG + 9).contains(&j))
    }
    /// The integrated rotation `R_iᵀ R_{i+1}` of every move.
    fn integrate(&self, x: &DVector<f64>) -> Vec<UnitQuaternion<f64>> {
        let (c, b, cag) = self.gyro_terms(x);
        let iv = self.input.intervals;
        let f = &self.f_samples;
        (0..iv.len() - 1)
            .map(|i| {
                integrate_rk4(
                    |k| {
                        if self.cag {
                            c * (self.input.gyr_raw[k] - b - cag * f[k])
                        } else {
                            c * (self.input.gyr_raw[k] - b)
                        }
                    },
                    self.input.t_s,
                    iv[i].end - 1,
                    iv[i + 1].start,
                )
            })
            .collect()
    }
    fn n_residuals(&self) -> usize {
        let gyro_static = if self.cag { 3 * self.n_poses() } else { 3 };
        3 * self.n_poses() + 3 * (self.n_poses() - 1) + gyro_static
    }
    /// Whitened residuals given the integrated rotations.
    fn residuals_with(&self, x: &DVector<f64>, moves: &[UnitQuaternion<f64>]) -> DVector<f64> {
        let n = self.n_poses();
        let mut r = DVector::zeros(self.n_residuals());
        let p = &x.as_slice()[ACC..ACC + 9];
        let Some(gain) = correction_matrix(p).try_inverse() else {
            return DVector::from_element(r.len(), f64::NAN);
        };
        let b = Vector3::new(p[6], p[7], p[8]);
        let rs: Vec<UnitQuaternion<f64>> = (0..n).map(|i| self.orientation(x, i)).collect();
        for (i, ri) in rs.iter().enumerate() {
            let pred = gain * ri.inverse_transform_vector(&self.g_e) + b;
            let e = (self.acc_means[i] - pred).component_mul(&self.acc_w[i]);
            r.fixed_rows_mut::<3>(3 * i).copy_from(&e);
        }
        let o = 3 * n;
        for i in 0..n - 1 {
            let rel = rs[i].inverse() * rs[i + 1];
            let e = (moves[i].inverse() * rel).scaled_axis() * self.rot_w[i];
            r.fixed_rows_mut::<3>(o + 3 * i).copy_from(&e);
        }
        let (_, bg, cag) = self.gyro_terms(x);
        let o = o + 3 * (n - 1);
        if self.cag {
            for (i, ri) in rs.iter().enumerate() {
                let f = ri.inverse_transform_vector(&self.g_e);
                let e = (self.gyr_means[i] - bg - cag * f).component_mul(&self.gyr_w[i]);
                r.fixed_rows_mut::<3>(o + 3 * i).copy_from(&e);
            }
        } else {
            let e = (bg - self.bias_rest).component_mul(&self.bias_w);
            r.fixed_rows_mut::<3>(o).copy_from(&e);
        }
        r
    }
    fn residuals(&self, x: &DVector<f64>) -> DVector<f64> {
        self.residuals_with(x, &self.integrate(x))
    }
    /// Central-difference Jacobian; only the twelve gyro columns re-integrate the moves.
    fn jacobian(&self, x: &DVector<f64>, typical: &DVector<f64>, free: &[usize]) -> DMatrix<f64> {
        let moves = self.integrate(x);
        let m = self.n_residuals();
        let mut jac = DMatrix::zeros(m, free.len());
        let mut xp = x.clone();
        for (col, &j) in free.iter().enumerate() {
            let h = 1e-6 * x[j].abs().max(typical[j]);
            let gyro_col = self.moves_depend_on(j);
            xp[j] = x[j] + h;
            let fp = if gyro_col {
                self.residuals(&xp)
            } else {
                self.residuals_with(&xp, &moves)
            };
            xp[j] = x[j] - h;
            let fm = if gyro_col {
                self.residuals(&xp)
            } else {
                self.residuals_with(&xp, &moves)
            };
            xp[j] = x[j];
            jac.set_column(col, &((fp - fm) / (2.0 * h)));
        }
        jac
    }
}

/// Per-axis variance of `v` pooled over the intervals (each about its own mean).
fn pooled_variance(v: &[Vector3<f64>], intervals: &[StaticInterval]) -> Vector3<f64> {
    let mut ss = Vector3::zeros();
    let mut dof = 0usize;
    for iv in intervals {
        let mu = iv.mean(v);
        for s in &v[iv.start..iv.end] {
            let d = s - mu;
            ss += d.component_mul(&d);
        }
        dof += iv.len().saturating_sub(1);
    }
    ss / dof.max(1) as f64
}

/// Metric vector of the accelerometer terms: bias (raw), sensitivities `diag(M S)`,
/// misalignments `M_xy, M_xz, M_yz`.
fn accel_metrics(p: &[f64]) -> [f64; 9] {
    let c = correction_matrix(p);
    let g = c.try_inverse().unwrap_or_else(Matrix3::identity);
    let s = g.diagonal();
    let m = g * Matrix3::from_diagonal(&s.map(|v| 1.0 / v));
    [
        p[6],
        p[7],
        p[8],
        s.x,
        s.y,
        s.z,
        m[(0, 1)],
        m[(0, 2)],
        m[(1, 2)],
    ]
}

/// Refines a Tedaldi calibration (`accel` from [`crate::accel_multipos`], `gyro` from
/// [`crate::gyro::calibrate_gyro_rotations`] with its bias) by joint maximum likelihood over
/// the accelerometer means, the gyro rotations between the poses and the gyro bias at rest.
/// See the module documentation for the model and its weights.
pub fn refine_joint(
    input: &JointInput<'_>,
    accel: &AccelCalibration,
    gyro: &GyroCalibration,
    config: &JointConfig,
) -> Result<JointCalibration, CalibError> {
    let n_samples = input.acc_raw.len();
    if input.gyr_raw.len() != n_samples || input.t_s.len() != n_samples {
        return Err(CalibError::invalid(
            format!(
                "{} accelerometer samples, {} gyro samples and {} time stamps",
                n_samples,
                input.gyr_raw.len(),
                input.t_s.len()
            ),
            "pass one accelerometer sample, gyro sample and time stamp per row",
        ));
    }
    let g = config.gravity_m_s2;
    if !(g.is_finite() && g > 0.0) {
        return Err(CalibError::invalid(
            format!("gravity {g} m/s² is not positive"),
            "pass the local gravity magnitude (≈ 9.81 m/s²)",
        ));
    }
    let iv = input.intervals;
    if iv.len() < 4 {
        return Err(CalibError::insufficient(
            format!("only {} static intervals", iv.len()),
            "collect at least 9 well-spread static poses",
        ));
    }
    let inside = |s: &StaticInterval| !s.is_empty() && s.end <= n_samples;
    if !inside(&input.rest) || iv.iter().any(|s| !inside(s) || s.len() < 2) {
        return Err(CalibError::invalid(
            "a static interval or the rest period is empty or outside the log",
            "pass the intervals found by static_detect::detect_static",
        ));
    }
    if iv.windows(2).any(|w| w[1].start < w[0].end) {
        return Err(CalibError::invalid(
            "static intervals must be ordered and disjoint",
            "pass the intervals found by static_detect::detect_static",
        ));
    }
    crate::error::check_finite(
        "accelerometer and gyro",
        input
            .acc_raw
            .iter()
            .chain(input.gyr_raw)
            .flat_map(|v| v.iter()),
    )?;
    crate::error::check_finite("time stamps", input.t_s.iter())?;
    if input.t_s.windows(2).any(|w| w[1] <= w[0]) {
        return Err(CalibError::invalid(
            "time stamps are not strictly increasing",
            "fix or regenerate the time stamps",
        ));
    }

    // Noise, from the data.
    let var_a = pooled_variance(input.acc_raw, iv);
    let var_g = pooled_variance(input.gyr_raw, iv);
    let positive = |v: &Vector3<f64>| v.iter().all(|x| *x > 0.0);
    if !positive(&var_a) || !positive(&var_g) {
        return Err(CalibError::degenerate(
            "an accelerometer or gyro axis shows no noise in the static intervals (quantised \
             to a constant or dead)",
            "check the sensor's range and resolution settings",
        ));
    }
    let acc_means: Vec<Vector3<f64>> = iv.iter().map(|s| s.mean(input.acc_raw)).collect();
    let acc_w: Vec<Vector3<f64>> = iv
        .iter()
        .map(|s| var_a.map(|v| (s.len() as f64 / v).sqrt()))
        .collect();
    let c_g0 = gyro.correction;
    let var_rate = (c_g0 * Matrix3::from_diagonal(&var_g) * c_g0.transpose()).trace() / 3.0;
    let rot_w: Vec<f64> = iv
        .windows(2)
        .map(|w| {
            let (from, to) = (w[0].end - 1, w[1].start);
            let span = input.t_s[to] - input.t_s[from];
            let dt = span / (to - from) as f64;
            1.0 / (var_rate * dt * span).sqrt()
        })
        .collect();
    let rest = input.rest;
    let bias_rest = rest.mean(input.gyr_raw);
    let bias_w = var_g.map(|v| (rest.len() as f64 / v).sqrt());
    let cag = config.estimate_g_sensitivity;
    let (gyr_means, gyr_w, f_samples) = if cag {
        (
            iv.iter().map(|s| s.mean(input.gyr_raw)).collect(),
            iv.iter()
                .map(|s| var_g.map(|v| (s.len() as f64 / v).sqrt()))
                .collect(),
            input
                .acc_raw
                .iter()
                .map(|a| accel.correction * (a - accel.bias))
                .collect(),
        )
    } else {
        (Vec::new(), Vec::new(), Vec::new())
    };

    // Initial orientations: gravity direction of each pose, headings chained by the gyro.
    let g_e = Vector3::new(0.0, 0.0, -g);
    let up = g_e.normalize();
    let b_g0 = gyro.model.intrinsic.bias().eval(None);
    let tilt_to_up = |r: UnitQuaternion<f64>, f: &Vector3<f64>| {
        let u = r * f;
        UnitQuaternion::rotation_between(&u, &up).unwrap_or_else(UnitQuaternion::identity) * r
    };
    let f_body: Vec<Vector3<f64>> = acc_means
        .iter()
        .map(|a| accel.correction * (a - accel.bias))
        .collect();
    let mut r0 = vec![tilt_to_up(UnitQuaternion::identity(), &f_body[0])];
    for i in 0..iv.len() - 1 {
        let d = integrate_rk4(
            |k| c_g0 * (input.gyr_raw[k] - b_g0),
            input.t_s,
            iv[i].end - 1,
            iv[i + 1].start,
        );
        let pred = r0[i] * d;
        r0.push(tilt_to_up(pred, &f_body[i + 1]));
    }

    let n = iv.len();
    let pose0 = if cag { CAG + 9 } else { CAG };
    let n_params = pose0 + 2 + 3 * (n - 1);
    let prob = Problem {
        input: *input,
        g_e,
        acc_means,
        acc_w,
        rot_w,
        bias_rest,
        bias_w,
        gyr_means,
        gyr_w,
        f_samples,
        cag,
        pose0,
        r0,
    };
    // Initial parameters and their typical magnitudes (finite-difference steps).
    let k0 = Vector3::new(
        accel.correction[(0, 0)],
        accel.correction[(1, 1)],
        accel.correction[(2, 2)],
    );
    let t = accel.correction * Matrix3::from_diagonal(&k0.map(|v| 1.0 / v));
    let mut x0 = DVector::zeros(n_params);
    let mut typical = DVector::from_element(n_params, 1e-2);
    x0[ACC] = -t[(0, 1)];
    x0[ACC + 1] = t[(0, 2)];
    x0[ACC + 2] = -t[(1, 2)];
    for k in 0..3 {
        x0[ACC + 3 + k] = k0[k];
        typical[ACC + 3 + k] = k0[k].abs();
        x0[ACC + 6 + k] = accel.bias[k];
        typical[ACC + 6 + k] = 1.0 / k0[k].abs();
        x0[GB + k] = b_g0[k];
    }
    let s0 = c_g0.diagonal().abs().mean();
    for (j, v) in c_g0.as_slice().iter().enumerate() {
        x0[GC + j] = *v;
        typical[GC + j] = s0;
    }
    for k in 0..3 {
        typical[GB + k] = 1e-3 / s0;
    }
    if cag {
        // Starting from C_ag = 0; typical 1e-4 rad/s per m/s² (≈ 0.06 °/s per g).
        for j in CAG..CAG + 9 {
            typical[j] = 1e-4 / s0;
        }
    }
    for j in pose0..n_params {
        typical[j] = 1.0;
    }
    // Accelerometer terms the accelerometer stage could not identify (held at zero there)
    // stay held: the report keeps saying they are not determined.
    let held: Vec<usize> = accel
        .report
        .parameters
        .iter()
        .enumerate()
        .filter(|(_, q)| !q.identifiable)
        .map(|(i, _)| ACC + i)
        .filter(|&i| i < ACC + 9)
        .collect();
    let free: Vec<usize> = (0..n_params).filter(|j| !held.contains(j)).collect();
    let expand = |xf: &DVector<f64>| {
        let mut x = x0.clone();
        for (k, &j) in free.iter().enumerate() {
            x[j] = xf[k];
        }
        x
    };
    let xf0 = DVector::from_iterator(free.len(), free.iter().map(|&j| x0[j]));
    let sol = lm::minimize_with_jacobian(
        |xf| Some(prob.residuals(&expand(xf))),
        |xf, _| Some(prob.jacobian(&expand(xf), &typical, &free)),
        xf0,
        config.max_iterations,
        "joint accelerometer + gyro refinement",
    )?;
    let x = expand(&sol.params);
    let res = prob.residuals(&x);
    let dof = (res.len() as f64 - free.len() as f64).max(1.0);
    let chi2_per_dof = res.norm_squared() / dof;

    // Covariance of the whitened problem (zero for the held terms).
    let jtj = sol.jacobian.transpose() * &sol.jacobian;
    let cov_free = jtj.clone().try_inverse().ok_or_else(|| {
        CalibError::degenerate(
            "the joint problem is singular (poses or rotations do not determine every term)",
            "rotate about all three axes between well-spread poses",
        )
    })?;
    let mut cov = DMatrix::zeros(n_params, n_params);
    for (a, &ja) in free.iter().enumerate() {
        for (b, &jb) in free.iter().enumerate() {
            cov[(ja, jb)] = cov_free[(a, b)];
        }
    }
    let p: Vec<f64> = x.as_slice()[ACC..ACC + 9].to_vec();
    // Covariance of the accelerometer metrics through a numeric Jacobian of `accel_metrics`.
    let mut jm = DMatrix::zeros(9, 9);
    for j in 0..9 {
        let h = 1e-7 * p[j].abs().max(typical[ACC + j]);
        let (mut pp, mut pm) = (p.clone(), p.clone());
        pp[j] += h;
        pm[j] -= h;
        let (fp, fm) = (accel_metrics(&pp), accel_metrics(&pm));
        for r in 0..9 {
            jm[(r, j)] = (fp[r] - fm[r]) / (2.0 * h);
        }
    }
    let cov_a = cov.view((ACC, ACC), (9, 9)).clone_owned();
    let cov_m = &jm * cov_a * jm.transpose();
    let metrics = accel_metrics(&p);
    let sd = |k: usize| cov_m[(k, k)].max(0.0).sqrt();

    let correction = correction_matrix(&p);
    let bias_a = Vector3::new(p[6], p[7], p[8]);
    let (c_g, b_g, c_ag) = prob.gyro_terms(&x);
    let g_gain = c_g.try_inverse().ok_or_else(|| {
        CalibError::degenerate(
            "the refined gyro correction is singular",
            "rotate about all three axes between the poses",
        )
    })?;
    // Relative σ of the gyro sensitivities diag(C_g⁻¹) through d(C⁻¹) = −C⁻¹ dC C⁻¹.
    let cov_g = cov.view((GC, GC), (9, 9)).clone_owned();
    let gyro_scale_rel = Vector3::from_fn(|r, _| {
        // ∂(G_rr)/∂C_kl = −G_rk G_lr ; C column-major index = k + 3 l.
        let grad = DVector::from_fn(9, |idx, _| {
            let (k, l) = (idx % 3, idx / 3);
            -g_gain[(r, k)] * g_gain[(l, r)]
        });
        (grad.dot(&(&cov_g * &grad))).max(0.0).sqrt() / g_gain[(r, r)].abs()
    });
    let std_dev = JointStdDev {
        accel_bias: Vector3::new(sd(0), sd(1), sd(2)),
        accel_scale_rel: Vector3::new(
            sd(3) / metrics[3].abs(),
            sd(4) / metrics[4].abs(),
            sd(5) / metrics[5].abs(),
        ),
        accel_misalignment_rad: [sd(6), sd(7), sd(8)],
        gyro_scale_rel,
        gyro_bias: Vector3::from_fn(|k, _| cov[(GB + k, GB + k)].max(0.0).sqrt()),
        g_sensitivity_max: if cag {
            (CAG..CAG + 9)
                .map(|j| cov[(j, j)].max(0.0).sqrt())
                .fold(0.0, f64::max)
        } else {
            0.0
        },
    };

    // Reports.
    let orientations: Vec<UnitQuaternion<f64>> = (0..n).map(|i| prob.orientation(&x, i)).collect();
    let acc_res: Vec<f64> = (0..n)
        .map(|i| {
            let f = correction * (prob.acc_means[i] - bias_a);
            (f - orientations[i].inverse_transform_vector(&g_e)).norm()
        })
        .collect();
    let mut acc_report = QualityReport {
        residual_unit: "m/s²",
        iterations: sol.iterations,
        parameters: accel.report.parameters.clone(),
        condition_number: lm::scaled_condition_number(&sol.jacobian),
        warnings: accel.report.warnings.clone(),
        ..Default::default()
    };
    for (q, v) in acc_report.parameters.iter_mut().zip(&p) {
        q.value = *v;
    }
    let spans: Vec<(usize, usize)> = iv.iter().map(|s| (s.start, s.end)).collect();
    acc_report.set_residuals(&spans, &acc_res);
    if chi2_per_dof > 4.0 {
        acc_report.warnings.push(format!(
            "joint fit χ²/dof = {chi2_per_dof:.1}: the poses may not be static, or the gyro \
             has terms this model neglects (g-sensitivity, bias drift)"
        ));
    }
    let moves = prob.integrate(&x);
    let rot_res: Vec<f64> = (0..n - 1)
        .map(|i| {
            let rel = orientations[i].inverse() * orientations[i + 1];
            (moves[i].inverse() * rel).angle().to_degrees()
        })
        .collect();
    let mut gyro_report = QualityReport {
        residual_unit: "deg",
        iterations: sol.iterations,
        condition_number: acc_report.condition_number,
        warnings: gyro.report.warnings.clone(),
        ..Default::default()
    };
    let move_spans: Vec<(usize, usize)> =
        iv.windows(2).map(|w| (w[0].end - 1, w[1].start)).collect();
    gyro_report.set_residuals(&move_spans, &rot_res);

    let accel_model = accel_model_from_correction(&correction, &bias_a)?;
    let (m_g, s_g) = crate::accel_multipos::split_gain(&c_g)?;
    let gyro_model = GyroModel {
        intrinsic: IntrinsicModel::new(
            m_g,
            ThermalVec3::constant(s_g),
            ThermalVec3::constant(b_g),
        )?,
        g_sensitivity: c_ag,
    };
    Ok(JointCalibration {
        accel: AccelCalibration {
            model: accel_model,
            correction,
            bias: bias_a,
            misalignment_rad: [p[0], p[1], p[2]],
            report: acc_report,
        },
        gyro: GyroCalibration {
            model: gyro_model,
            correction: c_g,
            report: gyro_report,
        },
        gyro_bias: b_g,
        orientations,
        std_dev,
        chi2_per_dof,
        accel_noise_raw: var_a.map(f64::sqrt),
        gyro_noise_raw: var_g.map(f64::sqrt),
    })
}
