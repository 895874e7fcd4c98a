//! The BROAD benchmark's error metrics and a runner over a folder of trials.
//!
//! Metrics (Laidig et al., Data 6(7), 2021, Sec. 4): with the estimate `q` and the reference
//! `q_ref` (both sensor → ENU) the error quaternion in the earth frame is
//! `e = q ⊗ q_ref⁻¹`; per sample
//! * total error `2·acos|e_w|`,
//! * heading error `2·atan|e_z / e_w|`,
//! * inclination error `2·acos √(e_w² + e_z²)`,
//!
//! each reported as the RMSE in degrees over the samples with `movement = 1`, ignoring samples
//! without reference. Trials are averaged per group, and all trials together.

use crate::BenchError;
use crate::trial::{Trial, trial_files};
use nalgebra::{UnitQuaternion, Vector2};
use orient_core::filter::OrientationFilter;
use orient_core::frame::EarthFrame;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// Per-sample errors (rad) of an estimate against the reference, both sensor → ENU:
/// `(total, heading, inclination)`.
pub fn sample_errors(q: &UnitQuaternion<f64>, q_ref: &UnitQuaternion<f64>) -> (f64, f64, f64) {
    let e = (q * q_ref.inverse()).into_inner();
    let (w, z) = (e.w, e.k);
    let total = 2.0 * w.abs().min(1.0).acos();
    let heading = 2.0 * (z / w).abs().atan();
    let incl = 2.0 * (w * w + z * z).sqrt().min(1.0).acos();
    (total, heading, incl)
}

/// RMSE of the three errors, degrees, and (for filters that report a covariance) how often
/// the reported 1-σ covers the error.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Errors {
    /// Total attitude error, °.
    pub total_deg: f64,
    /// Heading error, °.
    pub heading_deg: f64,
    /// Inclination error, °.
    pub inclination_deg: f64,
    /// Share (0–1) of the scored samples whose |heading error| ≤ 3 σ_heading, where the
    /// filter reports σ ([`orient_core::filter::Estimate::sigma_tilt_heading`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub heading_within_3sigma: Option<f64>,
    /// Share (0–1) of the scored samples whose inclination error ≤ 3 σ_tilt.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tilt_within_3sigma: Option<f64>,
}

impl Errors {
    /// Mean of several results.
    pub fn mean<'a>(it: impl IntoIterator<Item = &'a Errors>) -> Errors {
        let mut n = 0.0;
        let mut m = Errors::default();
        let (mut ch, mut ct, mut nc) = (0.0, 0.0, 0.0);
        for e in it {
            m.total_deg += e.total_deg;
            m.heading_deg += e.heading_deg;
            m.inclination_deg += e.inclination_deg;
            n += 1.0;
            if let (Some(h), Some(t)) = (e.heading_within_3sigma, e.tilt_within_3sigma) {
                ch += h;
                ct += t;
                nc += 1.0;
            }
        }
        if n > 0.0 {
            m.total_deg /= n;
            m.heading_deg /= n;
            m.inclination_deg /= n;
        }
        if nc > 0.0 {
            m.heading_within_3sigma = Some(ch / nc);
            m.tilt_within_3sigma = Some(ct / nc);
        }
        m
    }
}

/// The benchmark's RMSEs of estimates (sensor → ENU, one per sample) against a trial.
pub fn evaluate(trial: &Trial, estimates: &[UnitQuaternion<f64>]) -> Result<Errors, BenchError> {
    evaluate_with_sigma(trial, estimates, &[])
}

/// As [`evaluate`], and with one `(σ_tilt, σ_heading)` (rad) per sample in `sigma` (empty: no
/// covariance) the share of scored samples inside 3 σ.
pub fn evaluate_with_sigma(
    trial: &Trial,
    estimates: &[UnitQuaternion<f64>],
    sigma: &[Option<Vector2<f64>>],
) -> Result<Errors, BenchError> {
    if estimates.len() != trial.samples.len() {
        return Err(BenchError::Length {
            trial: trial.name.clone(),
            got: estimates.len(),
            expected: trial.samples.len(),
        });
    }
    let (mut st, mut sh, mut si, mut n) = (0.0, 0.0, 0.0, 0usize);
    let (mut ch, mut ct, mut nc) = (0usize, 0usize, 0usize);
    for (k, ((q, r), &mv)) in estimates
        .iter()
        .zip(&trial.q_ref)
        .zip(&trial.movement)
        .enumerate()
    {
        let Some(r) = r else { continue };
        if !mv {
            continue;
        }
        let (t, h, i) = sample_errors(q, r);
        if !(t.is_finite() && h.is_finite() && i.is_finite()) {
            continue;
        }
        st += t * t;
        sh += h * h;
        si += i * i;
        n += 1;
        if let Some(Some(sg)) = sigma.get(k) {
            nc += 1;
            ch += usize::from(h <= 3.0 * sg.y);
            ct += usize::from(i <= 3.0 * sg.x);
        }
    }
    let share = |c: usize| (nc > 0).then(|| c as f64 / nc as f64);
    let rmse = |s: f64| {
        if n == 0 {
            f64::NAN
        } else {
            (s / n as f64).sqrt().to_degrees()
        }
    };
    Ok(Errors {
        total_deg: rmse(st),
        heading_deg: rmse(sh),
        inclination_deg: rmse(si),
        heading_within_3sigma: share(ch),
        tilt_within_3sigma: share(ct),
    })
}

/// The BROAD trial group of a trial name (the original paper's grouping).
pub fn group_of(name: &str) -> &'static str {
    let n = name.to_ascii_lowercase();
    if n.contains("rotation") {
        "rotation"
    } else if n.contains("translation") {
        "translation"
    } else if n.contains("combined") {
        "combined"
    } else if n.contains("tapping") {
        "tapping"
    } else if n.contains("vibration") {
        "vibration"
    } else if n.contains("stationary_magnet") {
        "stationary magnet"
    } else if n.contains("attached_magnet") {
        "attached magnet"
    } else if n.contains("office") {
        "office"
    } else if n.contains("mixed") {
        "mixed"
    } else {
        "other"
    }
}

/// Result of one trial.
#[derive(Clone, Debug, Serialize)]
pub struct TrialResult {
    /// Trial name.
    pub trial: String,
    /// Its group.
    pub group: String,
    /// Its RMSEs.
    pub errors: Errors,
}

/// Mean of a group.
#[derive(Clone, Debug, Serialize)]
pub struct GroupResult {
    /// Group name.
    pub group: String,
    /// Number of trials in it.
    pub trials: usize,
    /// Mean RMSEs over its trials.
    pub errors: Errors,
}

/// The results of one estimator over a folder.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// Name of the estimator.
    pub estimator: String,
    /// Per trial.
    pub trials: Vec<TrialResult>,
    /// Per group, in order of first appearance.
    pub groups: Vec<GroupResult>,
    /// Mean over all trials.
    pub mean: Errors,
    /// The trial with the largest total error.
    pub worst_trial: String,
    /// Its total error over the median trial's (how much worse the worst motion is than a
    /// typical one).
    pub worst_over_median: f64,
}

impl Report {
    /// Builds the report from per-trial results.
    pub fn new(estimator: &str, trials: Vec<TrialResult>) -> Self {
        let mut groups: Vec<GroupResult> = Vec::new();
        for t in &trials {
            if !groups.iter().any(|g| g.group == t.group) {
                let members: Vec<&Errors> = trials
                    .iter()
                    .filter(|u| u.group == t.group)
                    .map(|u| &u.errors)
                    .collect();
                groups.push(GroupResult {
                    group: t.group.clone(),
                    trials: members.len(),
                    errors: Errors::mean(members),
                });
            }
        }
        let mean = Errors::mean(trials.iter().map(|t| &t.errors));
        let mut totals: Vec<f64> = trials.iter().map(|t| t.errors.total_deg).collect();
        totals.sort_by(f64::total_cmp);
        let median = match totals.len() {
            0 => f64::NAN,
            n if n % 2 == 1 => totals[n / 2],
            n => 0.5 * (totals[n / 2 - 1] + totals[n / 2]),
        };
        let worst = trials
            .iter()
            .max_by(|a, b| a.errors.total_deg.total_cmp(&b.errors.total_deg));
        Self {
            estimator: estimator.to_string(),
            worst_trial: worst.map(|t| t.trial.clone()).unwrap_or_default(),
            worst_over_median: worst.map_or(f64::NAN, |t| t.errors.total_deg / median),
            trials,
            groups,
            mean,
        }
    }

    /// A Markdown table: one row per trial, then per group, then the mean.
    pub fn to_table(&self) -> String {
        let mut s = String::new();
        let sig = self.mean.heading_within_3sigma.is_some();
        let _ = writeln!(
            s,
            "{}: RMSE ° total / heading / inclination{}\n\n| trial | total | heading | inclination |{}\n|---|---|---|---|{}",
            self.estimator,
            if sig {
                "; share of samples within 3 σ (heading, tilt)"
            } else {
                ""
            },
            if sig {
                " ≤3σ heading | ≤3σ tilt |"
            } else {
                ""
            },
            if sig { "---|---|" } else { "" },
        );
        let row = |s: &mut String, name: &str, e: &Errors| {
            let _ = write!(
                s,
                "| {name} | {:.2} | {:.2} | {:.2} |",
                e.total_deg, e.heading_deg, e.inclination_deg
            );
            if let (Some(h), Some(t)) = (e.heading_within_3sigma, e.tilt_within_3sigma) {
                let _ = write!(s, " {:.1} % | {:.1} % |", 100.0 * h, 100.0 * t);
            } else if sig {
                let _ = write!(s, " – | – |");
            }
            let _ = writeln!(s);
        };
        for t in &self.trials {
            row(&mut s, &t.trial, &t.errors);
        }
        for g in &self.groups {
            row(
                &mut s,
                &format!("group: {} ({})", g.group, g.trials),
                &g.errors,
            );
        }
        row(&mut s, "**mean**", &self.mean);
        let _ = writeln!(
            s,
            "\nworst trial: {} ({:.2}°, {:.1}× the median trial)",
            self.worst_trial,
            self.trials
                .iter()
                .find(|t| t.trial == self.worst_trial)
                .map_or(f64::NAN, |t| t.errors.total_deg),
            self.worst_over_median
        );
        s
    }

    /// CSV: `estimator,kind,name,total_deg,heading_deg,inclination_deg,heading_within_3sigma,
    /// tilt_within_3sigma` (the last two empty for filters without a covariance).
    pub fn to_csv(&self) -> String {
        let mut s = String::from(
            "estimator,kind,name,total_deg,heading_deg,inclination_deg,heading_within_3sigma,tilt_within_3sigma\n",
        );
        let share = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v:.4}"));
        let mut row = |kind: &str, name: &str, e: &Errors| {
            let _ = writeln!(
                s,
                "{},{kind},{name},{:.4},{:.4},{:.4},{},{}",
                self.estimator,
                e.total_deg,
                e.heading_deg,
                e.inclination_deg,
                share(e.heading_within_3sigma),
                share(e.tilt_within_3sigma)
            );
        };
        for t in &self.trials {
            row("trial", &t.trial, &t.errors);
        }
        for g in &self.groups {
            row("group", &g.group, &g.errors);
        }
        row("mean", "all", &self.mean);
        s
    }

    /// Pretty JSON of the whole report.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }
}

/// Runs `estimate` over every trial CSV of `folder`. `estimate` returns one sensor → ENU
/// attitude per sample of the trial.
pub fn run_folder(
    folder: &Path,
    estimator: &str,
    mut estimate: impl FnMut(&Trial) -> Vec<UnitQuaternion<f64>>,
) -> Result<Report, BenchError> {
    let mut results = Vec::new();
    for f in trial_files(folder)? {
        let trial = Trial::load(&f)?;
        let est = estimate(&trial);
        let errors = evaluate(&trial, &est)?;
        results.push(TrialResult {
            group: group_of(&trial.name).to_string(),
            trial: trial.name.clone(),
            errors,
        });
    }
    Ok(Report::new(estimator, results))
}

/// Per sample of a trial: the attitude (sensor → ENU) and, where the estimator reports them,
/// `(σ_tilt, σ_heading)` in rad.
pub type Attitudes = (Vec<UnitQuaternion<f64>>, Vec<Option<Vector2<f64>>>);

/// Runs a causal filter over a trial and returns its attitudes converted to ENU and, per
/// sample, its `(σ_tilt, σ_heading)` (rad) where it reports them.
pub fn run_filter_with_sigma(filter: &mut dyn OrientationFilter<f64>, trial: &Trial) -> Attitudes {
    filter.reset();
    trial
        .samples
        .iter()
        .map(|s| {
            let e = filter.update(s);
            (EarthFrame::Enu.convert(e.frame, &e.q), e.sigma_tilt_heading)
        })
        .unzip()
}

/// Runs a causal filter over a trial and returns its attitudes converted to ENU.
pub fn run_filter(
    filter: &mut dyn OrientationFilter<f64>,
    trial: &Trial,
) -> Vec<UnitQuaternion<f64>> {
    run_filter_with_sigma(filter, trial).0
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Vector3;

    #[test]
    fn heading_error_of_pure_yaw() {
        let r = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0);
        let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.1) * r;
        let (t, h, i) = sample_errors(&q, &r);
        assert_relative_eq!(t, 0.1, epsilon = 1e-12);
        assert_relative_eq!(h, 0.1, epsilon = 1e-12);
        assert_relative_eq!(i, 0.0, epsilon = 1e-7);
    }

    #[test]
    fn inclination_error_of_earth_tilt() {
        let r = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0);
        let q = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.05) * r;
        let (t, h, i) = sample_errors(&q, &r);
        assert_relative_eq!(t, 0.05, epsilon = 1e-12);
        assert_relative_eq!(h, 0.0, epsilon = 1e-12);
        assert_relative_eq!(i, 0.05, epsilon = 1e-12);
    }

    #[test]
    fn sign_of_quaternion_does_not_matter() {
        let r = UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3);
        let q = UnitQuaternion::new_unchecked(-r.into_inner());
        let (t, h, i) = sample_errors(&q, &r);
        assert!(t < 1e-7 && h < 1e-7 && i < 1e-7);
    }

    #[test]
    fn groups_are_recognised() {
        assert_eq!(group_of("01_undisturbed_slow_rotation_A"), "rotation");
        assert_eq!(
            group_of("32_disturbed_attached_magnet_1cm"),
            "attached magnet"
        );
        let t = vec![
            TrialResult {
                trial: "a".into(),
                group: "g".into(),
                errors: Errors {
                    total_deg: 1.0,
                    heading_deg: 2.0,
                    inclination_deg: 3.0,
                    ..Default::default()
                },
            },
            TrialResult {
                trial: "b".into(),
                group: "g".into(),
                errors: Errors {
                    total_deg: 3.0,
                    heading_deg: 4.0,
                    inclination_deg: 5.0,
                    heading_within_3sigma: Some(0.5),
                    tilt_within_3sigma: Some(1.0),
                },
            },
        ];
        let r = Report::new("x", t);
        assert_eq!(r.groups.len(), 1);
        assert_relative_eq!(r.mean.total_deg, 2.0);
        assert!(r.to_csv().contains("mean,all,2.0000"));
        // Consistency is averaged over the trials that report it.
        assert_eq!(r.mean.heading_within_3sigma, Some(0.5));
        assert_eq!(r.worst_trial, "b");
        assert_relative_eq!(r.worst_over_median, 1.5);
        let t = r.to_table();
        assert!(
            t.contains("| b | 3.00 | 4.00 | 5.00 | 50.0 % | 100.0 % |"),
            "{t}"
        );
        assert!(t.contains("| a | 1.00 | 2.00 | 3.00 | – | – |"), "{t}");
        assert!(
            t.contains("worst trial: b (3.00°, 1.5× the median trial)"),
            "{t}"
        );
    }
}
