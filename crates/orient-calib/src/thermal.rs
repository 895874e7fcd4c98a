//! Temperature models: bias(T) and scale(T) as polynomials in `(T − T_ref)` whose order is
//! chosen by the data.
//!
//! AN-1008 (eq. 3–9) makes sensitivity and bias functions of temperature and recommends
//! calibrating the temperature-induced bias first, then the scale. Each axis is fitted by
//! least squares for every order `0 … max_order` (in the normalised variable
//! `x = (T − T_ref)/h`, `h` the half span, for conditioning), and the order is picked by an
//! information criterion — Schwarz's BIC (default), Hurvich & Tsai's small-sample AICc (best
//! for a few sessions, e.g. scales at 4–6 temperatures) — or by k-fold cross-validation.
//! Outside the calibrated range the resulting [`ThermalPoly`] clamps the temperature.
//!
//! BIC assumes independent residuals; a log whose bias also wanders in time (rate random walk)
//! should be averaged into temperature bins first, or fitted with cross-validation.

use crate::error::CalibError;
use nalgebra::{DMatrix, DVector, Vector3};
use orient_core::models::{ThermalPoly, ThermalVec3, thermal::MAX_TERMS};

/// How the polynomial order is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OrderSelection {
    /// Bayesian information criterion `n ln(RSS/n) + p ln n`.
    Bic,
    /// Corrected Akaike criterion `n ln(RSS/n) + 2p + 2p(p+1)/(n−p−1)`.
    Aicc,
    /// k-fold cross-validation (interleaved folds), smallest mean squared prediction error.
    CrossValidation {
        /// Number of folds (≥ 2).
        folds: usize,
    },
    /// Exactly this order (at most 5), no selection. The data must still determine it: the
    /// span must reach [`ThermalFitConfig::min_span_c`] and hold at least `order + 2` distinct
    /// temperatures (one degree of freedom beyond the coefficients), else the fit is refused.
    Fixed {
        /// The polynomial order.
        order: usize,
    },
}

/// Options of [`fit_thermal_poly`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThermalFitConfig {
    /// Reference temperature, °C; `None`: the middle of the measured range.
    pub t_ref_c: Option<f64>,
    /// Highest order tried (at most 5, the limit of [`ThermalPoly`]).
    pub max_order: usize,
    /// Smallest temperature span accepted, °C.
    pub min_span_c: f64,
    /// Order selection rule.
    pub selection: OrderSelection,
    /// Two temperatures closer than this count as one when the distinct temperatures are
    /// counted (an order `p` needs `p + 2` of them), °C.
    pub resolution_c: f64,
}

impl Default for ThermalFitConfig {
    fn default() -> Self {
        Self {
            t_ref_c: None,
            max_order: 5,
            min_span_c: 5.0,
            selection: OrderSelection::Bic,
            resolution_c: 0.1,
        }
    }
}

/// Number of temperatures that differ from each other by more than `resolution` (greedy
/// over the sorted values).
fn distinct_temperatures(temps: &[f64], resolution: f64) -> usize {
    let mut t = temps.to_vec();
    t.sort_by(f64::total_cmp);
    let mut count = 0;
    let mut last = f64::NEG_INFINITY;
    for v in t {
        if v - last > resolution {
            count += 1;
            last = v;
        }
    }
    count
}

/// One fitted axis.
#[derive(Clone, Debug, PartialEq)]
pub struct ThermalFit {
    /// The polynomial (clamped to the measured range).
    pub poly: ThermalPoly<f64>,
    /// The chosen order.
    pub order: usize,
    /// RMS residual of the chosen fit, in the unit of the values.
    pub rms_residual: f64,
    /// The selection score of every order tried (lower is better), from the lowest order
    /// tried (order 0, or the fixed order).
    pub scores: Vec<f64>,
}

fn lsq(x: &[f64], y: &[f64], order: usize) -> Option<DVector<f64>> {
    let a = DMatrix::from_fn(x.len(), order + 1, |r, c| x[r].powi(c as i32));
    let b = DVector::from_column_slice(y);
    a.svd(true, true).solve(&b, 1e-13).ok()
}

fn eval(c: &DVector<f64>, x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &k| acc * x + k)
}

/// Fits one quantity (bias or scale of one axis) against temperature.
pub fn fit_thermal_poly(
    temps_c: &[f64],
    values: &[f64],
    config: &ThermalFitConfig,
) -> Result<ThermalFit, CalibError> {
    let n = temps_c.len();
    if n != values.len() {
        return Err(CalibError::invalid(
            format!("{n} temperatures but {} values", values.len()),
            "pass one temperature per value",
        ));
    }
    crate::error::check_finite("temperatures", temps_c)?;
    crate::error::check_finite("values", values)?;
    if n < 2 {
        return Err(CalibError::insufficient(
            format!("only {n} points for a temperature fit"),
            "record the quantity at several temperatures (a warm-up from a cold start)",
        ));
    }
    let t_min = temps_c.iter().cloned().fold(f64::INFINITY, f64::min);
    let t_max = temps_c.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let span = t_max - t_min;
    if span.is_nan() || span < config.min_span_c {
        return Err(CalibError::insufficient(
            format!(
                "temperature span {span:.2} °C ({t_min:.2} … {t_max:.2} °C) is below the {:.1} °C needed for a fit",
                config.min_span_c
            ),
            "record over a wider temperature range (cold start and warm-up, or sessions in a \
             climate chamber); until then use a constant",
        ));
    }
    let t_ref = config.t_ref_c.unwrap_or((t_min + t_max) / 2.0);
    if !t_ref.is_finite() {
        return Err(CalibError::invalid(
            "reference temperature is not finite",
            "pass °C",
        ));
    }
    let h = span / 2.0;
    let x: Vec<f64> = temps_c.iter().map(|t| (t - t_ref) / h).collect();
    if !(config.resolution_c.is_finite() && config.resolution_c >= 0.0) {
        return Err(CalibError::invalid(
            format!(
                "temperature resolution {} °C is not usable",
                config.resolution_c
            ),
            "pass a resolution ≥ 0 °C (e.g. 0.1)",
        ));
    }
    let distinct = distinct_temperatures(temps_c, config.resolution_c);
    let orders = match config.selection {
        OrderSelection::Fixed { order } => {
            if order >= MAX_TERMS {
                return Err(CalibError::invalid(
                    format!(
                        "polynomial order {order} is above the {} supported",
                        MAX_TERMS - 1
                    ),
                    format!("ask for an order 0 … {}", MAX_TERMS - 1),
                ));
            }
            if distinct < order + 2 {
                return Err(CalibError::insufficient(
                    format!(
                        "an order-{order} fit needs {} distinct temperatures (at {:.2} °C \
                         resolution) but the data hold {distinct} over {span:.2} °C",
                        order + 2,
                        config.resolution_c
                    ),
                    "record over a wider temperature range, or ask for a lower order",
                ));
            }
            order..=order
        }
        _ => {
            let max_order = config
                .max_order
                .min(MAX_TERMS - 1)
                .min(n.saturating_sub(2))
                .min(distinct.saturating_sub(2));
            0..=max_order
        }
    };
    let first_order = *orders.start();
    let mut scores = Vec::new();
    let mut fits = Vec::new();
    for order in orders {
        let Some(c) = lsq(&x, values, order) else {
            break;
        };
        let rss: f64 = x
            .iter()
            .zip(values)
            .map(|(x, y)| (y - eval(&c, *x)).powi(2))
            .sum();
        let p = (order + 1) as f64;
        let nf = n as f64;
        let ll = nf * (rss.max(1e-300) / nf).ln();
        let score = match config.selection {
            OrderSelection::Fixed { .. } => 0.0,
            OrderSelection::Bic => ll + p * nf.ln(),
            OrderSelection::Aicc => {
                if nf - p - 1.0 <= 0.0 {
                    f64::INFINITY
                } else {
                    ll + 2.0 * p + 2.0 * p * (p + 1.0) / (nf - p - 1.0)
                }
            }
            OrderSelection::CrossValidation { folds } => {
                let k = folds.max(2).min(n);
                let mut sse = 0.0;
                for f in 0..k {
                    let (tr_x, tr_y): (Vec<f64>, Vec<f64>) = x
                        .iter()
                        .zip(values)
                        .enumerate()
                        .filter(|(i, _)| i % k != f)
                        .map(|(_, (x, y))| (*x, *y))
                        .unzip();
                    if tr_x.len() <= order + 1 {
                        sse = f64::INFINITY;
                        break;
                    }
                    let Some(cf) = lsq(&tr_x, &tr_y, order) else {
                        sse = f64::INFINITY;
                        break;
                    };
                    sse += x
                        .iter()
                        .zip(values)
                        .enumerate()
                        .filter(|(i, _)| i % k == f)
                        .map(|(_, (x, y))| (y - eval(&cf, *x)).powi(2))
                        .sum::<f64>();
                }
                sse / nf
            }
        };
        scores.push(score);
        fits.push((c, rss));
    }
    let (index, _) = scores
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .ok_or_else(|| CalibError::degenerate("no polynomial could be fitted", "check the data"))?;
    let order = first_order + index;
    let (c, rss) = &fits[index];
    let coeffs: Vec<f64> = c
        .iter()
        .enumerate()
        .map(|(k, v)| v / h.powi(k as i32))
        .collect();
    let poly = ThermalPoly::new(&coeffs, t_ref, t_min, t_max)?;
    Ok(ThermalFit {
        poly,
        order,
        rms_residual: (rss / n as f64).sqrt(),
        scores,
    })
}

/// Fits the three axes of a vector quantity (e.g. the gyro bias of a static warm-up log,
/// one row per sample) against temperature.
pub fn fit_thermal_vec3(
    temps_c: &[f64],
    values: &[Vector3<f64>],
    config: &ThermalFitConfig,
) -> Result<(ThermalVec3<f64>, [ThermalFit; 3]), CalibError> {
    let axis = |k: usize| {
        let v: Vec<f64> = values.iter().map(|v| v[k]).collect();
        fit_thermal_poly(temps_c, &v, config)
    };
    let fits = [axis(0)?, axis(1)?, axis(2)?];
    let vec3 = ThermalVec3 {
        x: fits[0].poly,
        y: fits[1].poly,
        z: fits[2].poly,
    };
    Ok((vec3, fits))
}

/// Sensitivity versus temperature from calibration sessions at several temperatures:
/// `session_temps_c[i]` and `scales[i]` (e.g. the sensitivity of a multi-position calibration
/// at that temperature). Uses AICc, the criterion for few points, unless `config` says
/// otherwise; at least 3 sessions are needed.
pub fn fit_scale_vs_temperature(
    session_temps_c: &[f64],
    scales: &[Vector3<f64>],
    config: &ThermalFitConfig,
) -> Result<(ThermalVec3<f64>, [ThermalFit; 3]), CalibError> {
    if session_temps_c.len() < 3 {
        return Err(CalibError::insufficient(
            format!("only {} calibration sessions", session_temps_c.len()),
            "calibrate at 3 or more temperatures spread over the operating range",
        ));
    }
    fit_thermal_vec3(session_temps_c, scales, config)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picks_the_true_order_and_refuses_small_spans() {
        let t: Vec<f64> = (0..400).map(|i| 10.0 + i as f64 * 0.1).collect();
        let mut s = 99u64;
        let y: Vec<f64> = t
            .iter()
            .map(|t| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let e = ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.01;
                0.5 + 0.02 * (t - 30.0) - 0.001 * (t - 30.0).powi(2) + e
            })
            .collect();
        for sel in [
            OrderSelection::Bic,
            OrderSelection::Aicc,
            OrderSelection::CrossValidation { folds: 5 },
        ] {
            let cfg = ThermalFitConfig {
                t_ref_c: Some(30.0),
                selection: sel,
                ..Default::default()
            };
            let f = fit_thermal_poly(&t, &y, &cfg).unwrap();
            assert_eq!(f.order, 2, "{sel:?}: {:?}", f.scores);
            assert!((f.poly.coeffs()[1] - 0.02).abs() < 1e-3);
            // Clamped outside the calibrated range.
            assert_eq!(
                f.poly.eval(Some(100.0)),
                f.poly.eval(Some(f.poly.range().1))
            );
        }
        // Scale from six sessions (quadratic truth, 50 ppm noise): AICc does not over-fit.
        let temps = [-10.0, 5.0, 20.0, 35.0, 50.0, 65.0];
        let noise = [3e-5, -5e-5, 2e-5, 4e-5, -3e-5, 1e-5];
        let scales: Vec<Vector3<f64>> = temps
            .iter()
            .zip(noise)
            .map(|(t, e)| {
                let d = t - 25.0;
                Vector3::repeat(1.0 + 2e-4 * d - 3e-6 * d * d + e)
            })
            .collect();
        let cfg = ThermalFitConfig {
            t_ref_c: Some(25.0),
            selection: OrderSelection::Aicc,
            ..Default::default()
        };
        let (sv, fits) = fit_scale_vs_temperature(&temps, &scales, &cfg).unwrap();
        assert!(fits.iter().all(|f| f.order <= 2), "{:?}", fits[0].scores);
        for t in [0.0, 25.0, 60.0] {
            let d: f64 = t - 25.0;
            assert!((sv.eval(Some(t)).x - (1.0 + 2e-4 * d - 3e-6 * d * d)).abs() < 2e-4);
        }
        assert!(fit_scale_vs_temperature(&temps[..2], &scales[..2], &cfg).is_err());
        let e = fit_thermal_poly(&t[..20], &y[..20], &ThermalFitConfig::default()).unwrap_err();
        assert_eq!(e.kind(), crate::error::ErrorKind::InsufficientData);
    }

    #[test]
    fn a_forced_order_is_fitted_and_refused_without_enough_temperatures() {
        let t: Vec<f64> = (0..200).map(|i| 5.0 + i as f64 * 0.25).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|t| {
                let d = t - 30.0;
                0.1 + 1e-3 * d - 2e-5 * d * d + 3e-7 * d * d * d
            })
            .collect();
        for order in [0, 1, 3, 5] {
            let cfg = ThermalFitConfig {
                selection: OrderSelection::Fixed { order },
                ..Default::default()
            };
            let f = fit_thermal_poly(&t, &y, &cfg).unwrap();
            assert_eq!(f.order, order);
            assert_eq!(f.scores.len(), 1);
            if order >= 3 {
                assert!(f.rms_residual < 1e-12, "{}", f.rms_residual);
            } else {
                assert!(f.rms_residual > 1e-6, "order {order} cannot fit a cubic");
            }
        }
        // Three distinct temperatures (a 20 °C span) carry an order-1 fit, not an order-2 one.
        let t3: Vec<f64> = (0..30).map(|i| [10.0, 20.0, 30.0][i % 3]).collect();
        let y3: Vec<f64> = t3.iter().map(|t| 0.5 + 0.01 * t).collect();
        let fixed = |order| ThermalFitConfig {
            selection: OrderSelection::Fixed { order },
            ..Default::default()
        };
        assert_eq!(fit_thermal_poly(&t3, &y3, &fixed(1)).unwrap().order, 1);
        let e = fit_thermal_poly(&t3, &y3, &fixed(2)).unwrap_err();
        assert_eq!(e.kind(), crate::error::ErrorKind::InsufficientData);
        assert!(
            e.to_string().contains("needs 4 distinct temperatures"),
            "{e}"
        );
        // Automatic selection stays within what the temperatures support.
        let auto = fit_thermal_poly(&t3, &y3, &ThermalFitConfig::default()).unwrap();
        assert!(auto.order <= 1 && auto.scores.len() == 2);
        // A span below the minimum is refused whatever the order; order 6 is out of range.
        let e = fit_thermal_poly(&t[..10], &y[..10], &fixed(1)).unwrap_err();
        assert_eq!(e.kind(), crate::error::ErrorKind::InsufficientData);
        let e = fit_thermal_poly(&t, &y, &fixed(6)).unwrap_err();
        assert_eq!(e.kind(), crate::error::ErrorKind::InvalidInput);
    }
}
