//! `orient bench broad DIR`: the BROAD benchmark over a folder of trials.

use crate::progress;
use anyhow::{Context, Result, bail};
use orient::{FILTERS, FilterChoice};
use orient_bench::broad::{self, Report};
use orient_bench::trial::{Trial, trial_files};
use orient_core::UnitQuaternion;
use orient_core::frame::EarthFrame;
use std::path::PathBuf;

/// The benchmarks.
#[derive(clap::Subcommand)]
pub enum Bench {
    /// Score filters on BROAD-format trials (Laidig et al., Data 6(7), 2021).
    #[command(long_about = LONG_ABOUT)]
    Broad(BroadArgs),
}

/// The long help of the command (set on the subcommand, where clap reads it).
pub const LONG_ABOUT: &str = "Score filters on a folder of BROAD-format trials.

Each CSV of the folder is one trial (t_s, gyr_*, acc_*, mag_*, ref_qw..qz sensor-to-ENU, movement). \
Every filter runs with one parameter set for all trials. Per sample, with e = q ⊗ q_ref⁻¹ in the \
earth frame: total error 2·acos|e_w|, heading error 2·atan|e_z/e_w|, inclination error \
2·acos√(e_w²+e_z²); each trial reports the RMSE in degrees over its movement = 1 samples (samples \
without reference skipped), groups and the whole folder the mean over trials.";

/// Arguments of `orient bench broad`.
#[derive(clap::Args)]
pub struct BroadArgs {
    /// Folders of trial CSVs (one or more): one table per folder, then the mean over every
    /// trial of all folders.
    #[arg(required = true, num_args = 1.., value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Filters, comma-separated, or `all`.
    #[arg(long, default_value = "ekf")]
    pub filters: String,
    /// 9d (with magnetometer), 6d (without) or both.
    #[arg(long, default_value = "9d", value_parser = ["9d", "6d", "both"])]
    pub mode: String,
    /// Also run the EKF's offline smoother.
    #[arg(long)]
    pub smooth: bool,
    /// EKF setting override FIELD=VALUE (repeatable).
    #[arg(long = "set", value_name = "FIELD=VALUE")]
    pub set: Vec<String>,
    /// Write all reports as JSON.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Write all reports as CSV.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Plot error over time of one trial (see --plot-trial) for the chosen filters (.png/.svg).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// The trial to plot: a file-name prefix such as `01` (default: the first trial).
    #[arg(long, value_name = "NAME")]
    pub plot_trial: Option<String>,
}

/// Runs `orient bench …`.
pub fn run(b: Bench) -> Result<()> {
    match b {
        Bench::Broad(a) => broad_run(a),
    }
}

struct Estimator {
    label: String,
    choice: FilterChoice,
    smooth: bool,
}

impl Estimator {
    /// The attitudes (sensor → ENU) and, where the filter reports them, `(σ_tilt, σ_heading)`.
    fn run(&self, trial: &Trial) -> Result<broad::Attitudes> {
        if self.smooth {
            let mut s =
                orient_filters::smoother::RtsSmoother::<f64>::new(self.choice.smoother_settings()?);
            for x in &trial.samples {
                s.push(x);
            }
            return Ok(s
                .finish()
                .iter()
                .map(|e| (EarthFrame::Enu.convert(e.frame, &e.q), e.sigma_tilt_heading))
                .unzip());
        }
        let mut f = self.choice.build()?;
        Ok(broad::run_filter_with_sigma(f.as_mut(), trial))
    }
}

fn estimators(a: &BroadArgs) -> Result<Vec<Estimator>> {
    let names: Vec<&str> = if a.filters == "all" {
        FILTERS.to_vec()
    } else {
        a.filters.split(',').map(str::trim).collect()
    };
    for n in &names {
        if !FILTERS.contains(n) {
            bail!("unknown filter `{n}` (known: {})", FILTERS.join(", "));
        }
    }
    let modes: &[bool] = match a.mode.as_str() {
        "9d" => &[true],
        "6d" => &[false],
        _ => &[true, false],
    };
    let mut out = Vec::new();
    for &use_mag in modes {
        let d = if use_mag { "9D" } else { "6D" };
        for n in &names {
            let set = if *n == "ekf" { a.set.clone() } else { vec![] };
            let choice = FilterChoice {
                name: n.to_string(),
                frame: EarthFrame::Enu,
                use_mag,
                ekf_overrides: set,
            };
            choice.build()?; // refuse bad settings before the long run
            out.push(Estimator {
                label: format!("{n} {d}"),
                choice: choice.clone(),
                smooth: false,
            });
            if *n == "ekf" && a.smooth {
                out.push(Estimator {
                    label: format!("ekf smoothed {d}"),
                    choice,
                    smooth: true,
                });
            }
        }
    }
    Ok(out)
}

fn broad_run(a: BroadArgs) -> Result<()> {
    let mut folders = Vec::new();
    for d in &a.dirs {
        let files = trial_files(d)?;
        if files.is_empty() {
            bail!("{}: no trial CSV files", d.display());
        }
        let name = d.file_name().map_or_else(
            || d.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        folders.push((name, files));
    }
    let est = estimators(&a)?;
    // Every output is checked before the benchmark runs (a bad path would lose its results).
    let inputs: Vec<_> = folders
        .iter()
        .flat_map(|(_, fs)| fs.iter().map(|f| Some(("trial", f.as_path()))))
        .collect();
    super::paths::check(
        &inputs,
        &[
            a.json.as_deref().map(|p| ("--json", p)),
            a.csv.as_deref().map(|p| ("--csv", p)),
            a.plot.as_deref().map(|p| ("--plot", p)),
        ],
    )?;
    let multi = folders.len() > 1;
    let n_files: usize = folders.iter().map(|(_, f)| f.len()).sum();
    let mut plot_traces = Vec::new();
    let mut plot_trial = None;
    let bar = progress::for_count(n_files as u64, "bench broad");
    let mut reports: Vec<Report> = Vec::new();
    let mut all: Vec<Vec<broad::TrialResult>> = est.iter().map(|_| Vec::new()).collect();
    for (fi, (fname, files)) in folders.iter().enumerate() {
        let mut results: Vec<Vec<broad::TrialResult>> = est.iter().map(|_| Vec::new()).collect();
        for (i, f) in files.iter().enumerate() {
            let trial = Trial::load(f).with_context(|| format!("trial {}", f.display()))?;
            let want_plot = a.plot.is_some()
                && plot_trial.is_none()
                && match &a.plot_trial {
                    Some(p) => trial.name.starts_with(p.as_str()),
                    None => fi == 0 && i == 0,
                };
            for (k, e) in est.iter().enumerate() {
                let input = if e.choice.use_mag {
                    trial.clone()
                } else {
                    trial.without_mag()
                };
                let (q, sigma) = e.run(&input)?;
                let errors = broad::evaluate_with_sigma(&trial, &q, &sigma)?;
                if want_plot {
                    plot_traces.push(trace(&e.label, &trial, &q, &errors));
                }
                results[k].push(broad::TrialResult {
                    group: broad::group_of(&trial.name).to_string(),
                    trial: trial.name.clone(),
                    errors,
                });
            }
            if want_plot {
                plot_trial = Some(trial);
            }
            bar.inc(1);
        }
        for (k, (e, r)) in est.iter().zip(results).enumerate() {
            all[k].extend(r.iter().cloned());
            let label = if multi {
                format!("{} @ {fname}", e.label)
            } else {
                e.label.clone()
            };
            reports.push(Report::new(&label, r));
        }
    }
    bar.finish_and_clear();
    if multi {
        for (e, r) in est.iter().zip(all) {
            reports.push(Report::new(&format!("{} @ all", e.label), r));
        }
    }
    for r in &reports {
        say!("{}", r.to_table());
    }
    say!(
        "| estimator | total | heading | inclination | ≤3σ heading | ≤3σ tilt | worst trial (× median) |\n|---|---|---|---|---|---|---|"
    );
    let pct = |x: Option<f64>| x.map_or("–".to_string(), |v| format!("{:.1} %", 100.0 * v));
    for r in &reports {
        say!(
            "| {} | {:.2} | {:.2} | {:.2} | {} | {} | {} ({:.1}×) |",
            r.estimator,
            r.mean.total_deg,
            r.mean.heading_deg,
            r.mean.inclination_deg,
            pct(r.mean.heading_within_3sigma),
            pct(r.mean.tilt_within_3sigma),
            r.worst_trial,
            r.worst_over_median
        );
    }
    if let Some(p) = &a.json {
        let json = serde_json::to_string_pretty(&reports)?;
        write_atomic(p, json.as_bytes())?;
    }
    if let Some(p) = &a.csv {
        let mut text = String::new();
        for (i, r) in reports.iter().enumerate() {
            let c = r.to_csv();
            text.push_str(if i == 0 {
                &c
            } else {
                c.split_once('\n').map_or("", |x| x.1)
            });
        }
        write_atomic(p, text.as_bytes())?;
    }
    if let (Some(p), Some(trial)) = (&a.plot, plot_trial) {
        let plot = orient_plot::OrientationErrorPlot {
            title: format!("BROAD {}", trial.name),
            traces: plot_traces,
            movement: movement_intervals(&trial),
        };
        orient_plot::save(&plot, p)?;
        eprintln!("plot written to {}", p.display());
    } else if a.plot.is_some() {
        bail!("no trial matches --plot-trial {:?}", a.plot_trial);
    }
    Ok(())
}

fn write_atomic(p: &std::path::Path, bytes: &[u8]) -> Result<()> {
    use std::io::Write;
    let mut f = orient_io::atomic::AtomicFile::create(p)
        .with_context(|| format!("cannot create {}", p.display()))?;
    f.write_all(bytes)
        .and_then(|_| f.commit())
        .with_context(|| format!("cannot write {}", p.display()))?;
    eprintln!("written: {}", p.display());
    Ok(())
}

/// The error curves of one estimator on `trial`; the legend gives the trial's scored RMS
/// (`errors`, over the movement rows, as the tables do), not that of the whole curve.
fn trace(
    label: &str,
    trial: &Trial,
    q: &[UnitQuaternion<f64>],
    errors: &broad::Errors,
) -> orient_plot::ErrorTrace {
    let mut t = orient_plot::ErrorTrace {
        filter: label.into(),
        time_s: vec![],
        total_deg: vec![],
        heading_deg: vec![],
        inclination_deg: vec![],
        rms_deg: Some([errors.total_deg, errors.heading_deg, errors.inclination_deg]),
    };
    for ((s, est), r) in trial.samples.iter().zip(q).zip(&trial.q_ref) {
        let (a, h, i) = r.map_or((f64::NAN, f64::NAN, f64::NAN), |r| {
            broad::sample_errors(est, &r)
        });
        t.time_s.push(s.t_s);
        t.total_deg.push(a.to_degrees());
        t.heading_deg.push(h.to_degrees());
        t.inclination_deg.push(i.to_degrees());
    }
    t
}

fn movement_intervals(trial: &Trial) -> Vec<orient_plot::TimeInterval> {
    let mut out = Vec::new();
    let mut start = None;
    for (s, &m) in trial.samples.iter().zip(&trial.movement) {
        match (m, start) {
            (true, None) => start = Some(s.t_s),
            (false, Some(t0)) => {
                out.push(orient_plot::TimeInterval {
                    start_s: t0,
                    end_s: s.t_s,
                });
                start = None;
            }
            _ => {}
        }
    }
    if let (Some(t0), Some(last)) = (start, trial.samples.last()) {
        out.push(orient_plot::TimeInterval {
            start_s: t0,
            end_s: last.t_s,
        });
    }
    out
}
