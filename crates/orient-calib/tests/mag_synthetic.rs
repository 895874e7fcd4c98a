//! Magnetometer calibration on synthetic data generated from orient-core's `MagModel`.

mod mag_common;

use mag_common::{Gen, generate, heading_rms_deg, mean_max, rng};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use orient_calib::mag::{FieldStrength, FitKind, MagCalError, MagCalErrorKind, MagFitOptions, fit};
use rand::RngExt;

const SEEDS: [u64; 6] = [1, 2, 3, 4, 5, 6];

fn plain_li_griffiths() -> MagFitOptions {
    MagFitOptions {
        kind: FitKind::FullSymmetric,
        refine: false,
        outliers: None,
        ..MagFitOptions::default()
    }
}

#[test]
fn full_coverage_meets_accuracy_targets() {
    let g = Gen::default();
    let (mut hard, mut head, mut head_lg, mut hard_lg) = (vec![], vec![], vec![], vec![]);
    for seed in SEEDS {
        let s = generate(seed, &g);
        let cal = fit(&s.raw, &MagFitOptions::default()).unwrap();
        assert_eq!(
            cal.kind,
            FitKind::FullSymmetric,
            "seed {seed}: {:?}",
            cal.candidates
        );
        let e_h = (cal.hard_iron - s.truth.hard_iron()).norm() / g.field_ut * 100.0;
        let e_psi = heading_rms_deg(&s, |b| cal.correct(b));
        let lg = fit(&s.raw, &plain_li_griffiths()).unwrap();
        hard_lg.push((lg.hard_iron - s.truth.hard_iron()).norm() / g.field_ut * 100.0);
        head_lg.push(heading_rms_deg(&s, |b| lg.correct(b)));
        println!(
            "seed {seed}: hard-iron error {e_h:.4} % of F, heading {e_psi:.4}° RMS, residual \
             {:.3} % RMS, F {:.3}, coverage {:.1} %, outliers {}, LM iterations {}",
            100.0 * cal.residual.rms_relative,
            cal.field_strength,
            100.0 * cal.coverage.fraction,
            cal.outliers.len(),
            cal.iterations
        );
        assert!(cal.coverage.fraction > 0.97, "{:?}", cal.coverage);
        assert!(cal.coverage.missing.is_empty());
        assert!((cal.residual.rms_relative - 0.005).abs() < 0.001);
        hard.push(e_h);
        head.push(e_psi);
    }
    let (hm, hw) = mean_max(&hard);
    let (pm, pw) = mean_max(&head);
    println!("hard-iron error: mean {hm:.4} %, worst {hw:.4} % of F");
    println!("heading error:   mean {pm:.4}°, worst {pw:.4}° RMS");
    let (lm, lw) = mean_max(&hard_lg);
    let (lpm, lpw) = mean_max(&head_lg);
    println!(
        "plain Li-Griffiths: hard iron mean {lm:.4} % worst {lw:.4} %, heading mean {lpm:.4}° worst {lpw:.4}°"
    );
    assert!(hw <= 0.06, "worst hard-iron error {hw} % of F");
    assert!(pw <= 0.06, "worst heading error {pw}°");
}

#[test]
fn limited_tilt_is_no_worse_than_li_griffiths_and_reported() {
    let g = Gen {
        tilt_limit_deg: Some(30.0),
        ..Gen::default()
    };
    let (mut ours_h, mut lg_h, mut ours_p, mut lg_p) = (vec![], vec![], vec![], vec![]);
    for seed in SEEDS {
        let s = generate(100 + seed, &g);
        let opts = MagFitOptions {
            kind: FitKind::FullSymmetric,
            ..MagFitOptions::default()
        };
        let cal = fit(&s.raw, &opts).unwrap();
        let lg = fit(&s.raw, &plain_li_griffiths()).unwrap();
        let eh = (cal.hard_iron - s.truth.hard_iron()).norm() / g.field_ut * 100.0;
        let el = (lg.hard_iron - s.truth.hard_iron()).norm() / g.field_ut * 100.0;
        let ph = heading_rms_deg(&s, |b| cal.correct(b));
        let pl = heading_rms_deg(&s, |b| lg.correct(b));
        println!(
            "seed {seed}: ours hard {eh:.3} % heading {ph:.3}°, plain LG hard {el:.3} % heading \
             {pl:.3}°, coverage {:.1} %, condition {:.2e}",
            100.0 * cal.coverage.fraction,
            cal.condition
        );
        assert!(cal.coverage.fraction < 0.6, "{}", cal.coverage.fraction);
        assert!(!cal.coverage.missing.is_empty());
        assert!(
            cal.notes
                .iter()
                .any(|n| n.contains("limited orientation coverage"))
        );
        ours_h.push(eh);
        lg_h.push(el);
        ours_p.push(ph);
        lg_p.push(pl);
    }
    let (oh, ohw) = mean_max(&ours_h);
    let (lh, lhw) = mean_max(&lg_h);
    let (op, opw) = mean_max(&ours_p);
    let (lp, lpw) = mean_max(&lg_p);
    println!("±30°: hard-iron mean/worst ours {oh:.3}/{ohw:.3} %, LG {lh:.3}/{lhw:.3} %");
    println!("±30°: heading mean/worst ours {op:.3}/{opw:.3}°, LG {lp:.3}/{lpw:.3}°");
    assert!(
        oh <= lh * 1.02 && op <= lp * 1.02,
        "worse than plain Li & Griffiths"
    );
    let cal = fit(&generate(7, &g).raw, &MagFitOptions::default()).unwrap();
    let text = cal.to_string();
    println!("{text}");
    assert!(
        !cal.refined,
        "refinement should be skipped at this coverage"
    );
    assert!(text.contains("coverage: ") && text.contains("note: geometric refinement skipped"));
    assert!(text.contains("−z axis"), "{text}");
}

#[test]
fn planar_rotation_is_refused() {
    let g = Gen::default();
    let s = generate(11, &g);
    let mut r = rng(12);
    // Turn about the vertical only (yaw), level; then about the sensor x axis only.
    for axis in [Vector3::z_axis(), Vector3::x_axis()] {
        let raw: Vec<Vector3<f64>> = (0..2000)
            .map(|_| {
                let q = UnitQuaternion::from_axis_angle(
                    &axis,
                    r.random::<f64>() * std::f64::consts::TAU,
                );
                let b = q.inverse_transform_vector(&s.field_ned);
                s.truth.distort(&b, None)
                    + Vector3::from_fn(|_, _| mag_common::normal(&mut r) * 0.25)
            })
            .collect();
        let err = fit(&raw, &MagFitOptions::default()).unwrap_err();
        println!("{err}");
        assert_eq!(err.kind(), MagCalErrorKind::InsufficientCoverage);
        assert!(matches!(err, MagCalError::PlanarRotation { .. }), "{err:?}");
        assert!(err.to_string().contains("tilting"));
    }
    let err = fit(&s.raw[..10], &MagFitOptions::default()).unwrap_err();
    assert!(
        matches!(err, MagCalError::TooFewSamples { got: 10, need: 18 }),
        "{err:?}"
    );
    assert_eq!(err.kind(), MagCalErrorKind::InsufficientCoverage);
    let mut bad = s.raw.clone();
    bad[5].y = f64::NAN;
    let err = fit(&bad, &MagFitOptions::default()).unwrap_err();
    assert_eq!(err, MagCalError::NotFinite { index: 5 });
    assert_eq!(err.kind(), MagCalErrorKind::Degenerate);
}

/// A sensor hardly turned (tilts of at most 10° about a random axis, like a slowly carried
/// device): the readings cover a small cap of the sphere, a tiny ellipsoid through the cap fits
/// as well as the true one, and the fit must be refused rather than returned.
#[test]
fn a_small_cap_of_the_sphere_is_refused() {
    let g = Gen::default();
    let s = generate(13, &g);
    let mut r = rng(14);
    let raw: Vec<Vector3<f64>> = (0..3000)
        .map(|_| {
            let axis = Vector3::from_fn(|_, _| mag_common::normal(&mut r));
            let q = UnitQuaternion::from_scaled_axis(
                axis.normalize() * 10f64.to_radians() * r.random::<f64>(),
            );
            let b = q.inverse_transform_vector(&s.field_ned);
            s.truth.distort(&b, None) + Vector3::from_fn(|_, _| mag_common::normal(&mut r) * 0.25)
        })
        .collect();
    let err = fit(&raw, &MagFitOptions::default()).unwrap_err();
    println!("{err}");
    assert_eq!(err.kind(), MagCalErrorKind::InsufficientCoverage, "{err:?}");
    assert!(err.to_string().contains("all orientations"), "{err}");
}

#[test]
fn disturbed_samples_do_not_drag_the_fit() {
    let g = Gen::default();
    let (mut clean_err, mut robust_err, mut naive_err, mut found) =
        (vec![], vec![], vec![], vec![]);
    for seed in SEEDS {
        let s = generate(200 + seed, &g);
        let reference = fit(&s.raw, &MagFitOptions::default()).unwrap();
        let mut r = rng(300 + seed);
        let mut raw = s.raw.clone();
        let mut disturbed = vec![];
        for (i, b) in raw.iter_mut().enumerate() {
            if i % 20 == 7 {
                // a magnet nearby: 20–60 % of the field, random direction
                let dir = Vector3::from_fn(|_, _| mag_common::normal(&mut r)).normalize();
                *b += dir * g.field_ut * (0.2 + 0.4 * r.random::<f64>());
                disturbed.push(i);
            }
        }
        let robust = fit(&raw, &MagFitOptions::default()).unwrap();
        let naive = fit(
            &raw,
            &MagFitOptions {
                outliers: None,
                ..MagFitOptions::default()
            },
        )
        .unwrap();
        let truth = s.truth.hard_iron();
        let hit = disturbed
            .iter()
            .filter(|i| robust.outliers.contains(i))
            .count();
        clean_err.push((reference.hard_iron - truth).norm() / g.field_ut * 100.0);
        robust_err.push((robust.hard_iron - truth).norm() / g.field_ut * 100.0);
        naive_err.push((naive.hard_iron - truth).norm() / g.field_ut * 100.0);
        found.push(hit as f64 / disturbed.len() as f64);
        println!(
            "seed {seed}: {} disturbed, {} rejected ({hit} of them disturbed); hard-iron error \
             clean {:.3} %, robust {:.3} %, no rejection {:.3} %; heading robust {:.3}° vs \
             no rejection {:.3}°",
            disturbed.len(),
            robust.outliers.len(),
            clean_err.last().unwrap(),
            robust_err.last().unwrap(),
            naive_err.last().unwrap(),
            heading_rms_deg(&s, |b| robust.correct(b)),
            heading_rms_deg(&s, |b| naive.correct(b)),
        );
        assert!(hit as f64 >= 0.9 * disturbed.len() as f64);
        assert!(robust.outliers.len() <= disturbed.len() + 15);
    }
    let (rm, rw) = mean_max(&robust_err);
    let (nm, nw) = mean_max(&naive_err);
    let (cm, _) = mean_max(&clean_err);
    println!(
        "hard-iron error mean/worst: robust {rm:.4}/{rw:.4} %, no rejection {nm:.4}/{nw:.4} %, undisturbed {cm:.4} %"
    );
    assert!(rw <= 0.1, "robust fit dragged: {rw} %");
    assert!(
        nm > 3.0 * rm,
        "the disturbance was too weak to test anything"
    );
}

#[test]
fn automatic_model_choice_and_given_field_strength() {
    let cases = [
        ((1.0, 1.0), FitKind::OffsetOnly),
        ((0.85, 1.15), FitKind::FullSymmetric),
    ];
    for ((lo, hi), want) in cases {
        let s = generate(
            42,
            &Gen {
                eig_range: (lo, hi),
                ..Gen::default()
            },
        );
        let cal = fit(&s.raw, &MagFitOptions::default()).unwrap();
        println!("{want:?}: chose {:?} from {:?}", cal.kind, cal.candidates);
        assert_eq!(cal.kind, want);
    }
    // An axis-aligned truth: D_s diagonal.
    let mut r = rng(5);
    let d = Matrix3::from_diagonal(&Vector3::new(0.9, 1.1, 1.02));
    let h = Vector3::new(10.0, -20.0, 5.0);
    let truth =
        orient_core::models::MagModel::new(orient_core::models::IntrinsicModel::identity(), h, d)
            .unwrap();
    let raw: Vec<Vector3<f64>> = (0..1500)
        .map(|_| {
            let q = mag_common::random_rotation(&mut r);
            truth.distort(
                &q.inverse_transform_vector(&Vector3::new(25.0, 0.0, 43.3)),
                None,
            ) + Vector3::from_fn(|_, _| mag_common::normal(&mut r) * 0.25)
        })
        .collect();
    let cal = fit(&raw, &MagFitOptions::default()).unwrap();
    println!("Diagonal: chose {:?} from {:?}", cal.kind, cal.candidates);
    assert_eq!(cal.kind, FitKind::Diagonal);
    let given = fit(
        &raw,
        &MagFitOptions {
            field_strength: FieldStrength::Given(50.0),
            ..MagFitOptions::default()
        },
    )
    .unwrap();
    assert!(given.field_strength_given);
    assert!(
        (given.residual.mean_norm - 50.0).abs() < 0.05,
        "{:?}",
        given.residual
    );
    // truth: |b_c| = |(25, 0, 43.3)| = 50 with D = truth's D, so D_s matches it
    assert!(
        (given.soft_iron - d).abs().max() < 0.005,
        "{}",
        given.soft_iron
    );
    // estimated: det D_s = 1
    assert!((cal.soft_iron.determinant() - 1.0).abs() < 1e-9);
    let model = given
        .model(orient_core::models::IntrinsicModel::identity())
        .unwrap();
    assert_eq!(model.hard_iron(), &given.hard_iron);
}

#[test]
fn invalid_options_are_refused() {
    let s = generate(1, &Gen::default());
    let err = fit(
        &s.raw,
        &MagFitOptions {
            field_strength: FieldStrength::Given(-1.0),
            ..MagFitOptions::default()
        },
    )
    .unwrap_err();
    assert_eq!(err.kind(), MagCalErrorKind::InvalidInput);
}
