//! Synthetic multi-position sessions (36 poses, 3 s static, 100 Hz, accelerometer
//! 300 µg/√Hz, gyro 0.01 °/s/√Hz, biases up to 50 mg and 1 °/s, scales ±3 %, misalignments
//! ±1°), generated from orient_core models with seeded noise: the Tedaldi accelerometer and
//! gyro calibrations and their joint maximum-likelihood refinement must recover the truth.

mod common;

use common::synth::{self, DEG, G, Scenario, qr_canonical, split};
use nalgebra::{Matrix3, Vector3};
use orient_calib::ErrorKind;
use orient_calib::accel_multipos::{AccelCalibConfig, calibrate_accel, calibrate_accel_from_log};
use orient_calib::joint::{JointConfig, JointInput, refine_joint};
use orient_calib::session::{SessionConfig, calibrate_session};
use orient_calib::static_detect::{StaticDetectConfig, StaticInterval};
use orient_core::models::{GyroModel, IntrinsicModel};

/// Errors of one calibration against the truth.
#[derive(Clone, Copy)]
struct Errors {
    bias_mg: f64,
    scale_ppm: f64,
    mis_mrad: f64,
    bias_rms_mg: f64,
    scale_rms_ppm: f64,
    mis_rms_mrad: f64,
    gyro_scale_ppm: f64,
    gyro_mis_mrad: f64,
    gyro_dir_rms_deg: f64,
}

struct Run {
    tedaldi: Errors,
    joint: Errors,
}

fn errors(
    s: &synth::Session,
    acc_correction: &Matrix3<f64>,
    acc_bias: &Vector3<f64>,
    gyro_correction: &Matrix3<f64>,
    gyro_dir_rms_deg: f64,
) -> Errors {
    // Truth in the accelerometer-defined (upper-triangular) frame.
    let c_true = s.accel.intrinsic.gain(None).try_inverse().unwrap();
    let (q_true, u_true) = qr_canonical(&c_true);
    let (s_t, m_t) = split(&u_true);
    let (s_e, m_e) = split(acc_correction);
    let b_true = s.accel.intrinsic.bias().eval(None);
    let db = (acc_bias - b_true) / G * 1e3;
    let ds = (s_e - s_t).component_div(&s_t) * 1e6;
    let dm = (m_e - m_t) * 1e3;
    let mis = [dm[(0, 1)], dm[(0, 2)], dm[(1, 2)]];
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    // True gyro correction expressed in the same accelerometer frame: Qᵀ (M_g S_g)⁻¹.
    let cg_true = q_true.transpose() * s.gyro.intrinsic.gain(None).try_inverse().unwrap();
    let (sg_t, mg_t) = split(&cg_true);
    let (sg_e, mg_e) = split(gyro_correction);
    Errors {
        bias_mg: db.amax(),
        scale_ppm: ds.amax(),
        mis_mrad: dm.amax(),
        bias_rms_mg: rms(db.as_slice()),
        scale_rms_ppm: rms(ds.as_slice()),
        mis_rms_mrad: rms(&mis),
        gyro_scale_ppm: (sg_e - sg_t).component_div(&sg_t).amax() * 1e6,
        gyro_mis_mrad: (mg_e - mg_t).amax() * 1e3,
        gyro_dir_rms_deg,
    }
}

/// The 36-pose session for `seed`.
fn make_session(seed: u64) -> (Scenario, synth::Session) {
    make_session_with(seed, Matrix3::zeros())
}

/// The 36-pose session with the gyro acceleration sensitivity `c_ag` (raw per m/s²).
fn make_session_with(seed: u64, c_ag: Matrix3<f64>) -> (Scenario, synth::Session) {
    let mut rng = synth::seeded(seed);
    let sc = Scenario::default();
    let accel = orient_core::models::AccelModel {
        intrinsic: synth::random_intrinsic(&mut rng, 0.03, 0.050 * G),
    };
    let gyro = GyroModel {
        intrinsic: synth::random_intrinsic(&mut rng, 0.03, 1.0 * DEG),
        g_sensitivity: c_ag,
    };
    let poses: Vec<_> = synth::sphere_directions(36)
        .iter()
        .map(|u| synth::pose_for(u, synth::uniform(&mut rng, std::f64::consts::PI)))
        .collect();
    let s = synth::session(&sc, &poses, accel, gyro, &mut rng);
    (sc, s)
}

fn session_config() -> SessionConfig {
    SessionConfig {
        detect: StaticDetectConfig {
            init_s: 25.0,
            window_s: 0.5,
            min_interval_s: 1.0,
            ..Default::default()
        },
        ..Default::default()
    }
}

fn run(seed: u64) -> Run {
    let (sc, s) = make_session(seed);
    let res = calibrate_session(&s.acc, &s.gyr, &s.t_s, sc.rate_hz, &session_config()).unwrap();
    assert_eq!(res.detection.intervals.len(), 36, "static intervals found");
    assert_eq!(res.intervals.len(), 36);
    assert!(res.accel_tedaldi.report.unidentifiable().is_empty());
    // The gyro-refined intervals hold (almost) every static sample and (almost) no moving one.
    let inside: usize = res
        .intervals
        .iter()
        .map(|iv| {
            s.static_spans
                .iter()
                .map(|&(a, b)| iv.end.min(b).saturating_sub(iv.start.max(a)))
                .sum::<usize>()
        })
        .sum();
    let total: usize = res.intervals.iter().map(|iv| iv.len()).sum();
    let truth: usize = s.static_spans.iter().map(|(a, b)| b - a).sum();
    assert!(
        total - inside <= 10,
        "{} moving samples kept",
        total - inside
    );
    assert!(
        inside as f64 >= 0.99 * truth as f64,
        "{inside} of {truth} static samples kept"
    );

    let t = &res.accel_tedaldi;
    let tedaldi = errors(
        &s,
        &t.correction,
        &t.bias,
        &res.gyro_tedaldi.correction,
        res.gyro_tedaldi.report.rms_residual,
    );
    let j = res.joint.as_ref().expect("joint refinement");
    // χ²/dof with 88 degrees of freedom: inside its 99.9 % interval when the noise model fits.
    assert!(
        (0.55..1.6).contains(&j.chi2_per_dof),
        "joint χ²/dof {} (noise model)",
        j.chi2_per_dof
    );
    // The reported uncertainty matches the scenario (CRB ≈ 0.035 mg, 60 ppm, 0.09 mrad).
    assert!(
        j.std_dev.accel_bias.amax() / G * 1e3 < 0.05,
        "{:?}",
        j.std_dev
    );
    let joint = errors(
        &s,
        &j.accel.correction,
        &j.accel.bias,
        &j.gyro.correction,
        res.gyro_tedaldi.report.rms_residual,
    );
    Run { tedaldi, joint }
}

/// The tolerances (bias 0.1 mg, scale 200 ppm, misalignment 0.3 mrad) on the worst
/// axis of every seed, met by the joint maximum-likelihood refinement (accelerometer means
/// plus gyro rotations). Its Cramér–Rao bound here is σ ≈ 0.036 mg / 60 ppm / 0.09 mrad per
/// axis, so the worst of 24 axis errors sits near 2.4σ. Tedaldi's norm fit alone is efficient
/// too (its errors match the bound of the norm problem, ≈ 0.05 mg / 70 ppm / 0.115 mrad),
/// but that bound is too wide for the worst axis of 8 seeds; it is held to the limits on the
/// RMS of the axes and on the mean of the worst axis, and to 1.5× on the worst axis.
/// (`cargo run --example multipos_crb` prints both bounds against 50 seeds.)
#[test]
fn thirty_six_poses_recover_accel_and_gyro() {
    let runs: Vec<Run> = (0..8).map(|seed| run(100 + seed)).collect();
    let report = |name: &str, f: &dyn Fn(&Run) -> f64| {
        let v: Vec<f64> = runs.iter().map(f).collect();
        let (m, w) = common::mean_max(&v);
        println!("{name}: mean {m:.4}, worst {w:.4} over {} seeds", v.len());
        (m, w)
    };
    let limits = [0.1, 200.0, 0.3];
    type Get = fn(&Errors) -> f64;
    let terms: [(&str, Get, Get); 3] = [
        ("bias, mg", |e| e.bias_mg, |e| e.bias_rms_mg),
        ("scale, ppm", |e| e.scale_ppm, |e| e.scale_rms_ppm),
        ("misalignment, mrad", |e| e.mis_mrad, |e| e.mis_rms_mrad),
    ];
    for ((name, max_axis, rms_axes), lim) in terms.iter().zip(limits) {
        let (tm, tw) = report(&format!("Tedaldi accel {name} (max axis)"), &|r| {
            max_axis(&r.tedaldi)
        });
        let (_, trw) = report(&format!("Tedaldi accel {name} (RMS of axes)"), &|r| {
            rms_axes(&r.tedaldi)
        });
        let (_, jw) = report(&format!("joint accel {name} (max axis)"), &|r| {
            max_axis(&r.joint)
        });
        report(&format!("joint accel {name} (RMS of axes)"), &|r| {
            rms_axes(&r.joint)
        });
        assert!(jw <= lim, "joint {name}: worst axis {jw} > {lim}");
        assert!(trw <= lim, "Tedaldi {name}: RMS of axes {trw} > {lim}");
        assert!(tm <= lim, "Tedaldi {name}: mean of worst axis {tm} > {lim}");
        assert!(
            tw <= 1.5 * lim,
            "Tedaldi {name}: worst axis {tw} > 1.5 × {lim}"
        );
    }
    for (label, pick) in [
        ("Tedaldi", (|r: &Run| r.tedaldi) as fn(&Run) -> Errors),
        ("joint", |r: &Run| r.joint),
    ] {
        let (_, gs) = report(&format!("{label} gyro scale error, ppm (max axis)"), &|r| {
            pick(r).gyro_scale_ppm
        });
        let (_, gm) = report(
            &format!("{label} gyro misalignment error, mrad (max term)"),
            &|r| pick(r).gyro_mis_mrad,
        );
        assert!(gs <= 500.0, "{label} gyro scale {gs} ppm");
        assert!(gm <= 0.5, "{label} gyro misalignment {gm} mrad");
    }
    let (_, gd) = report("Tedaldi gyro gravity-direction RMS, deg", &|r| {
        r.tedaldi.gyro_dir_rms_deg
    });
    assert!(gd <= 0.05, "gyro direction RMS {gd}°");
}

#[test]
fn too_few_orientations_are_refused_with_advice() {
    let dirs = [Vector3::x(), -Vector3::x(), Vector3::y(), Vector3::z()];
    let means: Vec<Vector3<f64>> = (0..12).map(|i| dirs[i % 4] * G).collect();
    let e = calibrate_accel(&means, &[], &AccelCalibConfig::default()).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::InsufficientData);
    assert!(
        e.to_string().contains("only 4 distinct orientations"),
        "{e}"
    );
    assert!(
        e.to_string()
            .contains("collect at least 9 well-spread poses"),
        "{e}"
    );
    let _ = IntrinsicModel::<f64>::identity();
}

/// Seeds 108 and 113 are sessions where Tedaldi's choice (smallest residual) and the choice by
/// the residual per degree of freedom both took the lowest threshold, which splits the poses
/// and keeps 11–12 of the 36 (their quiet stretches give a small residual). The search keeps
/// every pose: it prefers the most distinct orientations among the fits not spoilt by motion.
#[test]
fn threshold_search_keeps_every_pose() {
    for seed in [108, 113] {
        let (sc, s) = make_session(seed);
        let cfg = session_config();
        let res = calibrate_accel_from_log(
            &s.acc,
            sc.rate_hz,
            &cfg.detect,
            &cfg.multiples,
            &AccelCalibConfig::default(),
        )
        .unwrap();
        let low = &res.trials[0];
        println!(
            "seed {seed}: chosen {}×; trials {:?}",
            res.threshold_multiple, res.trials
        );
        assert!(low.poses < 20, "the 1× threshold splits the poses: {low:?}");
        let best_sigma = res
            .trials
            .iter()
            .map(|t| t.sigma_per_pose)
            .fold(f64::INFINITY, f64::min);
        assert_eq!(
            low.sigma_per_pose, best_sigma,
            "the trap: 1× has the smallest σ̂"
        );
        assert_eq!(res.intervals.len(), 36);
        assert!(res.threshold_multiple > 1.0);
    }
}

/// Without the joint refinement the session stops after Tedaldi's two stages, and the joint
/// refinement refuses inputs it cannot use.
#[test]
fn session_without_joint_and_joint_refusals() {
    let (sc, s) = make_session(100);
    let cfg = SessionConfig {
        joint: None,
        ..session_config()
    };
    let res = calibrate_session(&s.acc, &s.gyr, &s.t_s, sc.rate_hz, &cfg).unwrap();
    assert!(res.joint.is_none() && res.joint_error.is_none());
    assert_eq!(res.accel(), &res.accel_tedaldi);
    assert_eq!(res.gyro(), &res.gyro_tedaldi);
    let input = |intervals: &'static [StaticInterval]| JointInput {
        acc_raw: &s.acc,
        gyr_raw: &s.gyr,
        t_s: &s.t_s,
        intervals,
        rest: StaticInterval {
            start: 0,
            end: 2500,
        },
    };
    let cfg = JointConfig::default();
    let few: &'static [StaticInterval] = &[StaticInterval { start: 0, end: 10 }; 3];
    let e = refine_joint(&input(few), &res.accel_tedaldi, &res.gyro_tedaldi, &cfg).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::InsufficientData);
    let overlapping: &'static [StaticInterval] = &[
        StaticInterval { start: 0, end: 100 },
        StaticInterval {
            start: 50,
            end: 200,
        },
        StaticInterval {
            start: 300,
            end: 400,
        },
        StaticInterval {
            start: 500,
            end: 600,
        },
    ];
    let e = refine_joint(
        &input(overlapping),
        &res.accel_tedaldi,
        &res.gyro_tedaldi,
        &cfg,
    )
    .unwrap_err();
    assert_eq!(e.kind(), ErrorKind::InvalidInput);
    let short = JointInput {
        t_s: &s.t_s[..100],
        ..input(overlapping)
    };
    let e = refine_joint(&short, &res.accel_tedaldi, &res.gyro_tedaldi, &cfg).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::InvalidInput);
    let bad_g = JointConfig {
        gravity_m_s2: -1.0,
        ..cfg
    };
    let e = refine_joint(
        &input(overlapping),
        &res.accel_tedaldi,
        &res.gyro_tedaldi,
        &bad_g,
    )
    .unwrap_err();
    assert_eq!(e.kind(), ErrorKind::InvalidInput);
}

/// A gyro with g-sensitivity (up to 0.05 °/s per g): the joint refinement estimates `C_ag`
/// from the static gyro means and the rotations, and the accelerometer still meets the limits;
/// without `C_ag` in the model the joint fit's χ² shows the misfit.
#[test]
fn joint_estimates_the_g_sensitivity() {
    let mut rng = synth::seeded(77);
    let c_ag = Matrix3::from_fn(|_, _| synth::uniform(&mut rng, 0.05 * DEG / G));
    let (sc, s) = make_session_with(100, c_ag);
    let res = calibrate_session(&s.acc, &s.gyr, &s.t_s, sc.rate_hz, &session_config()).unwrap();
    let j = res.joint.as_ref().unwrap();
    let gain_inv = s.gyro.intrinsic.gain(None).try_inverse().unwrap();
    let d = gain_inv * (j.gyro.model.g_sensitivity - c_ag) / DEG * G;
    let e = errors(
        &s,
        &j.accel.correction,
        &j.accel.bias,
        &j.gyro.correction,
        0.0,
    );
    println!(
        "C_ag max error {:.5} °/s/g (σ {:.5}); χ²/dof {:.3}; accel bias {:.4} mg, scale {:.1} ppm, \
         misalignment {:.4} mrad",
        d.amax(),
        j.std_dev.g_sensitivity_max / DEG * G,
        j.chi2_per_dof,
        e.bias_mg,
        e.scale_ppm,
        e.mis_mrad
    );
    assert!(d.amax() <= 0.004, "C_ag error {} °/s/g", d.amax());
    assert!(e.bias_mg <= 0.1 && e.scale_ppm <= 200.0 && e.mis_mrad <= 0.3);
    assert!(j.chi2_per_dof < 1.6, "{}", j.chi2_per_dof);
    let without = SessionConfig {
        joint: Some(JointConfig {
            estimate_g_sensitivity: false,
            ..JointConfig::default()
        }),
        ..session_config()
    };
    let res0 = calibrate_session(&s.acc, &s.gyr, &s.t_s, sc.rate_hz, &without).unwrap();
    let j0 = res0.joint.as_ref().unwrap();
    println!("without C_ag: χ²/dof {:.3}", j0.chi2_per_dof);
    assert_eq!(j0.gyro.model.g_sensitivity, Matrix3::zeros());
    assert!(j0.chi2_per_dof > j.chi2_per_dof);
}
