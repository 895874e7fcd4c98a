//! A small dense Levenberg–Marquardt solver with a finite-difference Jacobian.
//!
//! Levenberg (1944), Marquardt (1963), with the damping update of H. B. Nielsen, "Damping
//! parameter in Marquardt's method", IMM-REP-1999-05, DTU (also in Madsen, Nielsen, Tingleff,
//! *Methods for Non-Linear Least Squares Problems*, 2004, Algorithm 3.16) and Marquardt's
//! diagonal scaling.

use crate::error::CalibError;
use nalgebra::{DMatrix, DVector};

/// Solver output.
#[derive(Clone, Debug)]
pub(crate) struct LmSolution {
    /// Parameters at the minimum.
    pub params: DVector<f64>,
    /// Jacobian at the minimum.
    pub jacobian: DMatrix<f64>,
    /// Iterations used.
    pub iterations: usize,
}

/// Central-difference Jacobian; `step[j]` is the perturbation of parameter `j`.
pub(crate) fn numeric_jacobian<F>(
    f: &F,
    x: &DVector<f64>,
    step: &DVector<f64>,
    m: usize,
) -> Option<DMatrix<f64>>
where
    F: Fn(&DVector<f64>) -> Option<DVector<f64>>,
{
    let mut jac = DMatrix::zeros(m, x.len());
    let mut xp = x.clone();
    for j in 0..x.len() {
        let h = step[j];
        xp[j] = x[j] + h;
        let fp = f(&xp)?;
        xp[j] = x[j] - h;
        let fm = f(&xp)?;
        xp[j] = x[j];
        if fp.len() != m || fm.len() != m {
            return None;
        }
        jac.set_column(j, &((fp - fm) / (2.0 * h)));
    }
    Some(jac)
}

/// Minimises `½‖f(x)‖²` from `x0`. `typical[j]` is the magnitude of parameter `j` (sets the
/// finite-difference step); `what` names the problem in errors.
pub(crate) fn minimize<F>(
    f: F,
    x0: DVector<f64>,
    typical: &DVector<f64>,
    max_iterations: usize,
    what: &str,
) -> Result<LmSolution, CalibError>
where
    F: Fn(&DVector<f64>) -> Option<DVector<f64>>,
{
    let step_of = |x: &DVector<f64>| {
        DVector::from_iterator(
            x.len(),
            x.iter()
                .zip(typical.iter())
                .map(|(v, t)| 1e-6 * v.abs().max(t.abs()).max(1e-12)),
        )
    };
    let jac = |x: &DVector<f64>, m: usize| numeric_jacobian(&f, x, &step_of(x), m);
    minimize_with_jacobian(&f, jac, x0, max_iterations, what)
}

/// [`minimize`] with a caller-supplied Jacobian `jac(x, m)` (`m` residuals), for problems
/// whose structure makes a column-by-column finite difference wasteful.
pub(crate) fn minimize_with_jacobian<F, J>(
    f: F,
    jacobian: J,
    x0: DVector<f64>,
    max_iterations: usize,
    what: &str,
) -> Result<LmSolution, CalibError>
where
    F: Fn(&DVector<f64>) -> Option<DVector<f64>>,
    J: Fn(&DVector<f64>, usize) -> Option<DMatrix<f64>>,
{
    let bad_start = || {
        CalibError::invalid(
            format!("{what}: the residuals are not finite at the initial guess"),
            "check the nominal values (scale, bias) given to the calibration",
        )
    };
    let finite = |v: &DVector<f64>| v.iter().all(|x| x.is_finite());
    let mut x = x0;
    let mut r = f(&x).filter(finite).ok_or_else(bad_start)?;
    let m = r.len();
    let mut jac = jacobian(&x, m)
        .filter(|j| j.iter().all(|v| v.is_finite()))
        .ok_or_else(bad_start)?;
    let mut cost = 0.5 * r.norm_squared();
    let mut a = jac.transpose() * &jac;
    let mut g = jac.transpose() * &r;
    // The damping is Marquardt's, scaled by diag(JᵀJ), so its factor is dimensionless
    // (Nielsen's τ·max diag(JᵀJ) is for damping by the identity).
    let mut mu = 1e-3;
    let mut nu = 2.0;
    for it in 1..=max_iterations {
        if g.amax() <= 1e-14 * (1.0 + cost) {
            return Ok(LmSolution {
                params: x,
                jacobian: jac,
                iterations: it - 1,
            });
        }
        let dmax = a.diagonal().max().max(f64::MIN_POSITIVE);
        let mut damped = a.clone();
        for j in 0..x.len() {
            damped[(j, j)] += mu * a[(j, j)].max(1e-12 * dmax);
        }
        let h = match damped.clone().cholesky() {
            Some(ch) => ch.solve(&(-&g)),
            None => {
                mu *= nu;
                nu *= 2.0;
                continue;
            }
        };
        if h.norm() <= 1e-13 * (x.norm() + 1e-13) {
            return Ok(LmSolution {
                params: x,
                jacobian: jac,
                iterations: it,
            });
        }
        let x_new = &x + &h;
        let accepted = match f(&x_new).filter(finite) {
            Some(r_new) => {
                let cost_new = 0.5 * r_new.norm_squared();
                let predicted = 0.5 * h.dot(&((&damped - &a) * &h - &g));
                let rho = (cost - cost_new) / predicted.max(f64::MIN_POSITIVE);
                if rho > 0.0 {
                    let rel = (cost - cost_new) / cost.max(f64::MIN_POSITIVE);
                    x = x_new;
                    r = r_new;
                    cost = cost_new;
                    jac = jacobian(&x, m).ok_or_else(|| {
                        CalibError::not_converged(
                            format!("{what}: residuals became non-finite near the solution"),
                            "collect more static poses spread over all orientations",
                        )
                    })?;
                    a = jac.transpose() * &jac;
                    g = jac.transpose() * &r;
                    mu *= (1.0f64 / 3.0).max(1.0 - (2.0 * rho - 1.0).powi(3));
                    nu = 2.0;
                    if rel < 1e-14 {
                        return Ok(LmSolution {
                            params: x,
                            jacobian: jac,
                            iterations: it,
                        });
                    }
                    true
                } else {
                    false
                }
            }
            None => false,
        };
        if !accepted {
            mu *= nu;
            nu *= 2.0;
            if !mu.is_finite() || mu > 1e30 {
                break;
            }
        }
    }
    Err(CalibError::not_converged(
        format!("{what}: Levenberg–Marquardt did not converge in {max_iterations} iterations"),
        "check that the static intervals are really static and cover many orientations",
    ))
}

/// Condition number of `j` after scaling every column to unit norm (∞ when rank deficient).
pub(crate) fn scaled_condition_number(j: &DMatrix<f64>) -> f64 {
    let mut js = j.clone();
    for mut c in js.column_iter_mut() {
        let n = c.norm();
        if n > 0.0 {
            c /= n;
        }
    }
    let sv = js.singular_values();
    let max = sv.max();
    let min = sv.min();
    if min <= 0.0 || !min.is_finite() {
        f64::INFINITY
    } else {
        max / min
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_rosenbrock_and_exponential_fit() {
        let rosen = |x: &DVector<f64>| {
            Some(DVector::from_vec(vec![
                10.0 * (x[1] - x[0] * x[0]),
                1.0 - x[0],
            ]))
        };
        let s = minimize(
            rosen,
            DVector::from_vec(vec![-1.2, 1.0]),
            &DVector::from_vec(vec![1.0, 1.0]),
            200,
            "rosenbrock",
        )
        .unwrap();
        assert!((s.params[0] - 1.0).abs() < 1e-8 && (s.params[1] - 1.0).abs() < 1e-8);
        let t: Vec<f64> = (0..20).map(|i| i as f64 * 0.1).collect();
        let y: Vec<f64> = t.iter().map(|t| 3.0 * (-1.3 * t).exp()).collect();
        let fit = |p: &DVector<f64>| {
            Some(DVector::from_iterator(
                20,
                t.iter().zip(&y).map(|(t, y)| p[0] * (-p[1] * t).exp() - y),
            ))
        };
        let s = minimize(
            fit,
            DVector::from_vec(vec![1.0, 0.5]),
            &DVector::from_vec(vec![1.0, 1.0]),
            200,
            "exp",
        )
        .unwrap();
        assert!((s.params[0] - 3.0).abs() < 1e-8 && (s.params[1] - 1.3).abs() < 1e-8);
        assert!(scaled_condition_number(&s.jacobian).is_finite());
    }
}
