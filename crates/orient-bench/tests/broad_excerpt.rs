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

/// Real logs that start in motion: BROAD trials cut so that the filter starts mid-movement.
/// Before the start-up fix (honest initial tilt covariance in motion, kept as a floor while
/// the accelerometer low-pass fills, no bias learning from it), trial 06 cut at 60 s gave 16.7°
/// total and trial 30 cut at 40 s gave 117°; from t = 0 (at rest) they give 4.1° and 2.3°.
#[test]
fn broad_mid_motion_start() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/broad");
    let cases = [
        ("06_undisturbed_fast_rotation_A.csv", 60.0, 120.0, 6.0),
        (
            "30_disturbed_stationary_magnet_C.csv",
            40.0,
            f64::INFINITY,
            10.0,
        ),
        (
            "01_undisturbed_slow_rotation_A.csv",
            40.0,
            f64::INFINITY,
            4.0,
        ),
    ];
    for (name, t0, t1, limit) in cases {
        let path = dir.join(name);
        if !path.exists() {
            eprintln!("skipping: BROAD trial {} not found", path.display());
            continue;
        }
        let full = Trial::load(&path).expect("trial loads");
        let keep: Vec<usize> = (0..full.samples.len())
            .filter(|&i| (t0..t1).contains(&full.samples[i].t_s))
            .collect();
        let trial = Trial {
            name: full.name.clone(),
            samples: keep.iter().map(|&i| full.samples[i]).collect(),
            q_ref: keep.iter().map(|&i| full.q_ref[i]).collect(),
            movement: keep.iter().map(|&i| full.movement[i]).collect(),
        };
        let mut ekf = Ekf::<f64>::new(EkfSettings::with_frame(EarthFrame::Enu));
        let e = evaluate(&trial, &run_filter(&mut ekf, &trial)).unwrap();
        println!("{name} from {t0} s: {e:?}");
        assert!(e.total_deg < limit, "{name} from {t0} s: {e:?}");
    }
}
