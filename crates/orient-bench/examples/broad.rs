//! Evaluates the EKF (9D, 6D) and its RTS smoother on a folder of BROAD trials.
//!
//! ```text
//! cargo run --release -p orient-bench --example broad -- [DATA_DIR] [--out DIR]
//!     [--only 9d,6d,smooth,ref] [--set field=value ...]
//! ```
//! `DATA_DIR` defaults to the shared data folder beside the repository
//! (`../shared/data/broad`). `--set` overrides an [`EkfSettings`] field (see
//! `orient_bench::settings_override`) of the forward filter and of the smoother (which starts
//! from `EkfSettings::offline_with_frame`); the defaults are the published parameter set. `ref`
//! adds the reference filters of orient-filters with their default settings.

use orient_bench::broad::{Report, run_filter, run_folder};
use orient_bench::settings_override;
use orient_core::frame::EarthFrame;
use orient_filters::ekf::{Ekf, EkfSettings};
use orient_filters::smoother::smooth;
use std::path::PathBuf;

fn main() {
    let mut args = std::env::args().skip(1);
    let mut data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/broad");
    let mut out: Option<PathBuf> = None;
    let mut only = String::from("9d,6d,smooth");
    let mut settings = EkfSettings::with_frame(EarthFrame::Enu);
    let mut offline = EkfSettings::offline_with_frame(EarthFrame::Enu);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--out" => out = args.next().map(PathBuf::from),
            "--only" => only = args.next().unwrap_or_default(),
            "--set" => {
                let kv = args.next().unwrap_or_default();
                if let Err(e) = settings_override(&mut settings, &kv)
                    .and_then(|_| settings_override(&mut offline, &kv))
                {
                    eprintln!("{e}");
                    std::process::exit(2);
                }
            }
            _ => data = PathBuf::from(a),
        }
    }
    if !data.is_dir() {
        eprintln!("skipping: BROAD data folder {} not found", data.display());
        return;
    }
    let mut reports: Vec<Report> = Vec::new();
    let run = |name: &str, f: &mut dyn FnMut(&orient_bench::trial::Trial) -> Vec<_>| {
        run_folder(&data, name, f).unwrap_or_else(|e| {
            eprintln!("{e}");
            std::process::exit(1)
        })
    };
    if only.contains("9d") {
        let mut ekf = Ekf::<f64>::new(settings);
        reports.push(run("ekf 9D", &mut |t| run_filter(&mut ekf, t)));
    }
    if only.contains("6d") {
        let mut ekf = Ekf::<f64>::new(settings.without_mag());
        reports.push(run("ekf 6D", &mut |t| run_filter(&mut ekf, t)));
    }
    if only.contains("smooth") {
        reports.push(run("ekf smoothed 9D", &mut |t| {
            smooth(offline, &t.samples)
                .iter()
                .map(|e| EarthFrame::Enu.convert(e.frame, &e.q))
                .collect()
        }));
    }
    if only.contains("ref") {
        use orient_core::filter::OrientationFilter;
        use orient_filters::{chr_euler, chr_quaternion, complementary, madgwick, mahony};
        let mut refs: Vec<Box<dyn OrientationFilter<f64>>> = vec![
            Box::new(madgwick::Madgwick::new(Default::default())),
            Box::new(mahony::Mahony::new(Default::default())),
            Box::new(complementary::Complementary::new(Default::default())),
            Box::new(chr_euler::ChrEuler::new(Default::default())),
            Box::new(chr_quaternion::ChrQuaternion::new(Default::default())),
        ];
        for f in &mut refs {
            let name = format!("{} 9D (defaults)", f.name());
            reports.push(run(&name, &mut |t| run_filter(f.as_mut(), t)));
        }
    }
    for r in &reports {
        println!("{}", r.to_table());
    }
    if let Some(dir) = out {
        let _ = std::fs::create_dir_all(&dir);
        for r in &reports {
            let stem: String = r
                .estimator
                .chars()
                .map(|c| if c.is_alphanumeric() { c } else { '_' })
                .collect();
            let _ = std::fs::write(dir.join(format!("{stem}.json")), r.to_json());
            let _ = std::fs::write(dir.join(format!("{stem}.csv")), r.to_csv());
        }
    }
}
