//! A short check on one real BROAD trial (skipped when the shared data is absent). The full
//! evaluation over all trials is the `broad` example.

use orient_bench::broad::{evaluate, run_filter};
use orient_bench::trial::Trial;
use orient_core::frame::EarthFrame;
use orient_filters::ekf::{Ekf, EkfSettings};
use orient_filters::smoother::smooth;
use std::path::PathBuf;

#[test]
fn ekf_and_smoother_on_one_broad_trial() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/broad/14_undisturbed_slow_translation_with_breaks_B.csv");
    if !path.exists() {
        eprintln!("skipping: BROAD trial {} not found", path.display());
        return;
    }
    let trial = Trial::load(&path).expect("trial loads");
    assert!(trial.samples.len() > 10_000);
    let settings = EkfSettings::with_frame(EarthFrame::Enu);
    let mut ekf = Ekf::<f64>::new(settings);
    let est = run_filter(&mut ekf, &trial);
    let fwd = evaluate(&trial, &est).unwrap();
    assert!(
        fwd.inclination_deg < 1.0 && fwd.heading_deg < 3.0,
        "{fwd:?}"
    );
    let sm: Vec<_> = smooth(
        EkfSettings::offline_with_frame(EarthFrame::Enu),
        &trial.samples,
    )
    .iter()
    .map(|e| EarthFrame::Enu.convert(e.frame, &e.q))
    .collect();
    let s = evaluate(&trial, &sm).unwrap();
    assert!(
        s.total_deg < fwd.total_deg,
        "smoothed {s:?} vs forward {fwd:?}"
    );
    // 6D: the inclination does not depend on the magnetometer at all.
    let mut ekf6 = Ekf::<f64>::new(settings.without_mag());
    let e6 = evaluate(&trial, &run_filter(&mut ekf6, &trial)).unwrap();
    assert!(
        (e6.inclination_deg - fwd.inclination_deg).abs() < 0.05,
        "{e6:?}"
    );
}
