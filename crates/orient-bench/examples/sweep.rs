//! Scores the EKF (or its smoother) on several folders of BROAD-format trials at once, for
//! tuning studies: per folder the mean RMSE, the worst trial and the share of scored samples
//! inside 3 σ (heading against the earth-frame yaw σ, inclination against the tilt σ), with
//! optional grids over settings.
//!
//! ```text
//! cargo run --release -p orient-bench --example sweep -- FOLDER... [--set k=v]... [--smooth]
//!     [--trials] [--grid k=v1,v2,...]...
//! ```
//! Every combination of the `--grid` values is run (on top of the `--set` overrides); trials
//! run on all cores. `--trials` prints the per-trial rows of every combination.

use nalgebra::UnitQuaternion;
use nalgebra::Vector2;
use orient_bench::broad::evaluate_with_sigma;
use orient_bench::settings_override;
use orient_bench::trial::{Trial, trial_files};
use orient_core::filter::OrientationFilter;
use orient_core::frame::EarthFrame;
use orient_filters::ekf::{Ekf, EkfSettings};
use orient_filters::smoother::smooth;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

#[derive(Clone, Copy, Default)]
struct Score {
    total: f64,
    heading: f64,
    incl: f64,
    /// Share of scored samples with |heading error| ≤ 3 σ_heading.
    cons_h: f64,
    /// Share of scored samples with inclination error ≤ 3 σ_tilt.
    cons_t: f64,
    /// Magnetometer delay in use at the end, ms.
    delay_ms: f64,
}

fn score(trial: &Trial, q: &[UnitQuaternion<f64>], sig: &[Option<Vector2<f64>>]) -> Score {
    let e = evaluate_with_sigma(trial, q, sig).expect("one estimate per sample");
    Score {
        total: e.total_deg,
        heading: e.heading_deg,
        incl: e.inclination_deg,
        cons_h: e.heading_within_3sigma.unwrap_or(f64::NAN),
        cons_t: e.tilt_within_3sigma.unwrap_or(f64::NAN),
        delay_ms: f64::NAN,
    }
}

fn run(trial: &Trial, s: EkfSettings, smoothed: bool) -> Score {
    let mut q = Vec::with_capacity(trial.samples.len());
    let mut sig = Vec::with_capacity(trial.samples.len());
    let push = |e: &orient_core::filter::Estimate<f64>, q: &mut Vec<_>, sig: &mut Vec<_>| {
        q.push(EarthFrame::Enu.convert(e.frame, &e.q));
        sig.push(e.sigma_tilt_heading);
    };
    if smoothed {
        for e in smooth(s, &trial.samples) {
            push(&e, &mut q, &mut sig);
        }
    } else {
        let mut f = Ekf::<f64>::new(s);
        for smp in &trial.samples {
            let e = f.update(smp);
            push(&e, &mut q, &mut sig);
        }
        let mut sc = score(trial, &q, &sig);
        sc.delay_ms = f.mag_delay_s() * 1e3;
        return sc;
    }
    score(trial, &q, &sig)
}

fn main() {
    let mut folders: Vec<PathBuf> = Vec::new();
    let mut sets: Vec<String> = Vec::new();
    let mut grids: Vec<(String, Vec<String>)> = Vec::new();
    let mut smoothed = false;
    let mut per_trial = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--set" => sets.push(args.next().unwrap_or_default()),
            "--grid" => {
                let g = args.next().unwrap_or_default();
                let (k, v) = g.split_once('=').expect("--grid k=v1,v2");
                grids.push((k.into(), v.split(',').map(String::from).collect()));
            }
            "--smooth" => smoothed = true,
            "--trials" => per_trial = true,
            _ => folders.push(PathBuf::from(a)),
        }
    }
    let mut data: Vec<(String, Vec<Trial>)> = Vec::new();
    for f in &folders {
        let Ok(files) = trial_files(f) else {
            eprintln!("skipping: {} not found", f.display());
            continue;
        };
        let trials: Vec<Trial> = files
            .iter()
            .map(|p| Trial::load(p).expect("trial"))
            .collect();
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        data.push((name, trials));
    }
    // Every grid combination.
    let mut combos: Vec<Vec<String>> = vec![Vec::new()];
    for (k, vs) in &grids {
        let mut next = Vec::new();
        for c in &combos {
            for v in vs {
                let mut c2 = c.clone();
                c2.push(format!("{k}={v}"));
                next.push(c2);
            }
        }
        combos = next;
    }
    let all: Vec<(usize, usize)> = data
        .iter()
        .enumerate()
        .flat_map(|(i, (_, t))| (0..t.len()).map(move |j| (i, j)))
        .collect();
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
    println!(
        "{:<40} {:>12} {:>22} {:>6} {:>6} {:>30}",
        "combination", "folder", "total/head/incl", "cH%", "cT%", "worst"
    );
    for combo in combos {
        let mut s = if smoothed {
            EkfSettings::offline_with_frame(EarthFrame::Enu)
        } else {
            EkfSettings::with_frame(EarthFrame::Enu)
        };
        for kv in sets.iter().chain(combo.iter()) {
            settings_override(&mut s, kv).expect("setting");
        }
        let results: Vec<std::sync::Mutex<Score>> =
            all.iter().map(|_| Default::default()).collect();
        let next = AtomicUsize::new(0);
        std::thread::scope(|sc| {
            for _ in 0..threads {
                sc.spawn(|| {
                    loop {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        if k >= all.len() {
                            break;
                        }
                        let (i, j) = all[k];
                        *results[k].lock().unwrap() = run(&data[i].1[j], s, smoothed);
                    }
                });
            }
        });
        let label = combo.join(" ");
        for (i, (fname, trials)) in data.iter().enumerate() {
            let rs: Vec<Score> = all
                .iter()
                .zip(&results)
                .filter(|((fi, _), _)| *fi == i)
                .map(|(_, r)| *r.lock().unwrap())
                .collect();
            let n = rs.len() as f64;
            let m = |f: fn(&Score) -> f64| rs.iter().map(f).sum::<f64>() / n;
            let (wi, w) = rs
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.total.total_cmp(&b.1.total))
                .unwrap();
            println!(
                "{:<40} {:>12} {:>7.3}/{:>6.3}/{:>6.3} {:>6.1} {:>6.1} {:>7.2} {}",
                label,
                fname,
                m(|r| r.total),
                m(|r| r.heading),
                m(|r| r.incl),
                100.0 * m(|r| r.cons_h),
                100.0 * m(|r| r.cons_t),
                w.total,
                trials[wi].name
            );
            if per_trial {
                for (t, r) in trials.iter().zip(&rs) {
                    println!(
                        "    {:<44} {:>7.3} {:>7.3} {:>6.3} {:>6.1} {:>6.1} {:>6.1}",
                        t.name,
                        r.total,
                        r.heading,
                        r.incl,
                        100.0 * r.cons_h,
                        100.0 * r.cons_t,
                        r.delay_ms
                    );
                }
            }
        }
    }
}
