//! Per-sample cost of the EKF on a BROAD trial, without criterion's statistics: runs the
//! filter over the samples several times and prints the mean wall time per update. Run under
//! `perf stat -e task-clock` on a loaded machine to get CPU time instead of wall time.
//!
//! `cargo run --release -p orient-bench --example update_cost -- [TRIAL.csv] [REPS] [WHICH]`
//!
//! WHICH: `all` (default), `f64`, `f32`, `6d`, `nolag`, `noscale` (`gyro_scale_init = 0`),
//! `smooth` (the offline smoother, f64, whole log per pass) or, built with `--features peers`,
//! `vqfrs` (the vqf-rs crate's port of VQF, f64, with the outputs VQF's C++ driver reads) — one
//! variant alone, e.g. for
//! `valgrind --tool=callgrind --toggle-collect='*update_cost::run*'`, whose instruction count
//! divided by `REPS · samples` is the load-independent cost per update.
//!
//! With `perf stat -e cycles:u,instructions:u`, the difference between a run with REPS and one
//! with `0` divided by `3 · REPS · samples` gives cycles per update independent of the load.

use orient_bench::trial::Trial;
use orient_core::filter::OrientationFilter;
use orient_core::frame::EarthFrame;
use orient_core::{ImuSample, Real};
use orient_filters::ekf::{Ekf, EkfSettings};
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

#[inline(never)]
fn run<T: Real>(samples: &[ImuSample<T>], settings: EkfSettings, reps: usize) -> f64 {
    let mut f = Ekf::<T>::new(settings);
    let t0 = Instant::now();
    for _ in 0..reps {
        f.reset();
        for s in samples {
            black_box(f.update(black_box(s)));
        }
    }
    t0.elapsed().as_secs_f64() / (reps * samples.len()) as f64
}

/// vqf-rs over the samples (9D, the log's mean sample time), reading after each update what
/// `vqf_cpp_driver.cpp` reads with `OUTPUTS=2`: the 9D and 6D quaternions, the bias and its σ,
/// δ, the rest and disturbance flags.
/// (`rows`: gyro, accelerometer, field as arrays, converted before the measured region.)
#[cfg(feature = "peers")]
#[inline(never)]
fn run_vqfrs(rows: &[VqfRow], ts: f64, reps: usize) -> f64 {
    let n = rows.len();
    let t0 = Instant::now();
    for _ in 0..reps {
        let mut v = vqf_rs::VQF::new(ts, None, None, None);
        for (g, a, m) in rows {
            v.update(*g, *a, *m);
            black_box((
                v.quat_9d(),
                v.quat_6d(),
                v.bias_estimate(),
                v.delta(),
                v.rest_detected(),
                v.mag_dist_detected(),
            ));
        }
    }
    t0.elapsed().as_secs_f64() / (reps * n) as f64
}

#[cfg(feature = "peers")]
type VqfRow = ([f64; 3], [f64; 3], Option<[f64; 3]>);

#[inline(never)]
fn run_smooth(samples: &[ImuSample<f64>], reps: usize) -> f64 {
    let st = EkfSettings::offline_with_frame(EarthFrame::Enu);
    let t0 = Instant::now();
    for _ in 0..reps {
        black_box(orient_filters::smoother::smooth(st, black_box(samples)));
    }
    t0.elapsed().as_secs_f64() / (reps * samples.len()) as f64
}

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args.next().map(PathBuf::from).unwrap_or_else(|| {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../../shared/data/broad/06_undisturbed_fast_rotation_A.csv")
    });
    if !path.exists() {
        eprintln!("skipping: {} not found", path.display());
        return;
    }
    let trial = Trial::load(&path).expect("trial");
    let s64 = trial.samples.clone();
    let s32: Vec<ImuSample<f32>> = s64
        .iter()
        .map(|s| ImuSample {
            t_s: s.t_s,
            gyr: s.gyr.map(|x| x as f32),
            acc: s.acc.map(|x| x as f32),
            mag: s.mag.map(|m| m.map(|x| x as f32)),
            temp_c: None,
        })
        .collect();
    let st = EkfSettings::with_frame(EarthFrame::Enu);
    let reps: usize = args.next().and_then(|r| r.parse().ok()).unwrap_or(20);
    if reps == 0 {
        println!("{} samples loaded", s64.len());
        return;
    }
    let which = args.next().unwrap_or_else(|| "all".into());
    let want = |w: &str| which == "all" || which == w;
    println!("{} samples, {reps} passes", s64.len());
    if want("f64") {
        println!("ekf 9D f64: {:.0} ns/sample", 1e9 * run(&s64, st, reps));
    }
    if want("f32") {
        println!("ekf 9D f32: {:.0} ns/sample", 1e9 * run(&s32, st, reps));
    }
    if want("6d") {
        println!(
            "ekf 6D f64: {:.0} ns/sample",
            1e9 * run(&s64, st.without_mag(), reps)
        );
    }
    #[cfg(feature = "peers")]
    if want("vqfrs") {
        let n = s64.len();
        let ts = (s64[n - 1].t_s - s64[0].t_s) / (n - 1) as f64;
        let rows: Vec<VqfRow> = s64
            .iter()
            .map(|s| (s.gyr.into(), s.acc.into(), s.mag.map(Into::into)))
            .collect();
        println!(
            "vqf-rs 9D f64: {:.0} ns/sample",
            1e9 * run_vqfrs(&rows, ts, reps)
        );
    }
    if want("smooth") {
        println!(
            "ekf smoother 9D f64: {:.0} ns/sample",
            1e9 * run_smooth(&s64, reps)
        );
    }
    if want("nolag") {
        let no_lag = EkfSettings {
            acc_lag_model: false,
            ..st
        };
        println!(
            "ekf 9D f64 without the lag model: {:.0} ns/sample",
            1e9 * run(&s64, no_lag, reps)
        );
    }
    if want("noscale") {
        let no_scale = EkfSettings {
            gyro_scale_init: 0.0,
            ..st
        };
        println!(
            "ekf 9D f64 without the scale estimate: {:.0} ns/sample",
            1e9 * run(&s64, no_scale, reps)
        );
    }
}
