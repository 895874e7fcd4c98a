//! Efficiency study of the 36-pose multi-position calibration (issue scenario: 3 s static,
//! 100 Hz, 300 µg/√Hz, 0.01 °/s/√Hz, biases ≤ 50 mg / 1 °/s, scales ±3 %, misalignments ±1°).
//!
//! `cargo run -p orient-calib --example multipos_crb -- [seeds] [first_seed]`
//!
//! For every seed `session::calibrate_session`: the Tedaldi norm fit on the detected intervals
//! and on the gyro-refined ones, and the joint maximum-likelihood refinement; errors in the
//! accelerometer-defined (QR-canonical) frame. Printed: the empirical RMS error of every
//! accelerometer term over the seeds next to the Cramér–Rao bound of the accelerometer-only
//! problem (Fisher information of the norm measurements computed numerically at the truth,
//! with the detected and with the full static intervals) and the joint problem's bound
//! (`JointCalibration::std_dev`, at the estimate); and how many samples static detection
//! keeps of each true static span.

#[path = "../tests/common/synth.rs"]
mod synth;

use nalgebra::{DMatrix, Matrix3, Vector3};
use orient_calib::session::{SessionConfig, calibrate_session};
use orient_calib::static_detect::StaticDetectConfig;
use orient_core::models::GyroModel;
use synth::{DEG, G, Scenario, qr_canonical};

/// Bias (mg), scale (ppm), misalignment (mrad) of a correction `C` and bias `b` (raw ≈ m/s²).
fn metrics(c: &Matrix3<f64>, b: &Vector3<f64>) -> [f64; 9] {
    let g = c.try_inverse().unwrap();
    let s = g.diagonal();
    let m = g * Matrix3::from_diagonal(&s.map(|v| 1.0 / v));
    [
        b.x / G * 1e3,
        b.y / G * 1e3,
        b.z / G * 1e3,
        s.x * 1e6,
        s.y * 1e6,
        s.z * 1e6,
        m[(0, 1)] * 1e3,
        m[(0, 2)] * 1e3,
        m[(1, 2)] * 1e3,
    ]
}

fn correction_from(p: &[f64]) -> Matrix3<f64> {
    let t = Matrix3::new(1.0, -p[0], p[1], 0.0, 1.0, -p[2], 0.0, 0.0, 1.0);
    t * Matrix3::from_diagonal(&Vector3::new(p[3], p[4], p[5]))
}

fn metrics_p(p: &[f64]) -> [f64; 9] {
    metrics(&correction_from(p), &Vector3::new(p[6], p[7], p[8]))
}

/// CRB (σ of the nine metrics) of the norm problem with true means `a` (raw, noise free),
/// per-sample raw noise `sd`, `n[i]` samples per pose, at the truth `p`.
fn crb_norm(p: &[f64], a: &[Vector3<f64>], n: &[usize], sd: f64) -> [f64; 9] {
    let h = |p: &[f64], a: &Vector3<f64>| {
        let c = correction_from(p);
        (c * (a - Vector3::new(p[6], p[7], p[8]))).norm()
    };
    let mut f = DMatrix::<f64>::zeros(9, 9);
    let c = correction_from(p);
    for (ai, &ni) in a.iter().zip(n) {
        let u = (c * (ai - Vector3::new(p[6], p[7], p[8]))).normalize();
        let var = (c.transpose() * u).norm_squared() * sd * sd / ni as f64;
        let grad: Vec<f64> = (0..9)
            .map(|j| {
                let step = 1e-7 * p[j].abs().max(1e-3);
                let (mut pp, mut pm) = (p.to_vec(), p.to_vec());
                pp[j] += step;
                pm[j] -= step;
                (h(&pp, ai) - h(&pm, ai)) / (2.0 * step)
            })
            .collect();
        for r in 0..9 {
            for s in 0..9 {
                f[(r, s)] += grad[r] * grad[s] / var;
            }
        }
    }
    let cov = f.try_inverse().unwrap();
    let mut jm = DMatrix::<f64>::zeros(9, 9);
    for j in 0..9 {
        let step = 1e-7 * p[j].abs().max(1e-3);
        let (mut pp, mut pm) = (p.to_vec(), p.to_vec());
        pp[j] += step;
        pm[j] -= step;
        let (fp, fm) = (metrics_p(&pp), metrics_p(&pm));
        for r in 0..9 {
            jm[(r, j)] = (fp[r] - fm[r]) / (2.0 * step);
        }
    }
    let cm = &jm * cov * jm.transpose();
    std::array::from_fn(|k| cm[(k, k)].sqrt())
}

struct SeedResult {
    tedaldi: [f64; 9],
    tedaldi_full: [f64; 9],
    joint: [f64; 9],
    crb_detected: [f64; 9],
    crb_full: [f64; 9],
    crb_joint: [f64; 9],
    kept: f64,
    chi2: f64,
}

fn run(seed: u64) -> SeedResult {
    let mut rng = synth::seeded(seed);
    let sc = Scenario::default();
    let accel = orient_core::models::AccelModel {
        intrinsic: synth::random_intrinsic(&mut rng, 0.03, 0.050 * G),
    };
    let gyro = GyroModel {
        intrinsic: synth::random_intrinsic(&mut rng, 0.03, 1.0 * DEG),
        g_sensitivity: Matrix3::zeros(),
    };
    let dirs = synth::sphere_directions(36);
    let poses: Vec<_> = dirs
        .iter()
        .map(|u| synth::pose_for(u, synth::uniform(&mut rng, std::f64::consts::PI)))
        .collect();
    let s = synth::session(&sc, &poses, accel, gyro, &mut rng);
    let config = SessionConfig {
        detect: StaticDetectConfig {
            init_s: 25.0,
            window_s: 0.5,
            min_interval_s: 1.0,
            ..Default::default()
        },
        ..Default::default()
    };
    let session = calibrate_session(&s.acc, &s.gyr, &s.t_s, sc.rate_hz, &config).unwrap();
    let res = &session.detection;
    let c = &res.calibration;
    let c_true = s.accel.intrinsic.gain(None).try_inverse().unwrap();
    let (_, u_true) = qr_canonical(&c_true);
    let b_true = s.accel.intrinsic.bias().eval(None);
    let mt = metrics(&u_true, &b_true);
    let err = |m: [f64; 9]| -> [f64; 9] {
        std::array::from_fn(|k| {
            if (3..6).contains(&k) {
                (m[k] - mt[k]) / mt[k] * 1e6
            } else {
                m[k] - mt[k]
            }
        })
    };
    let tedaldi = err(metrics(&c.correction, &c.bias));

    // CRB of the accelerometer-only problem at the truth.
    let k = u_true.diagonal();
    let t = u_true * Matrix3::from_diagonal(&k.map(|v| 1.0 / v));
    let p_true = [
        -t[(0, 1)],
        t[(0, 2)],
        -t[(1, 2)],
        k.x,
        k.y,
        k.z,
        b_true.x,
        b_true.y,
        b_true.z,
    ];
    let sd = sc.acc_noise * sc.rate_hz.sqrt();
    let true_means: Vec<Vector3<f64>> = res
        .intervals
        .iter()
        .map(|iv| {
            // The noise-free raw mean of the pose the interval belongs to.
            let overlap = |&(a, b): &(usize, usize)| iv.end.min(b).saturating_sub(iv.start.max(a));
            let q = (0..s.static_spans.len())
                .max_by_key(|&q| overlap(&s.static_spans[q]))
                .unwrap();
            let f = poses[q].inverse_transform_vector(&Vector3::new(0.0, 0.0, -G));
            s.accel.distort(&f, None)
        })
        .collect();
    let n_det: Vec<usize> = res.intervals.iter().map(|iv| iv.len()).collect();
    let n_full: Vec<usize> = s.static_spans.iter().map(|(a, b)| b - a).collect();
    let crb_detected = crb_norm(&p_true, &true_means, &n_det, sd);
    let crb_full = crb_norm(&p_true, &true_means, &n_full, sd);
    let outside: usize = res
        .intervals
        .iter()
        .map(|iv| {
            let inside: usize = s
                .static_spans
                .iter()
                .map(|&(a, b)| iv.end.min(b).saturating_sub(iv.start.max(a)))
                .sum();
            iv.len() - inside
        })
        .sum();
    {
        let e = err(metrics(&c.correction, &c.bias));
        println!(
            "seed {seed}: {} intervals, threshold {}×, {} samples outside, Tedaldi worst bias {:.3} mg",
            res.intervals.len(),
            res.threshold_multiple,
            outside,
            e[..3].iter().fold(0.0f64, |m, v| m.max(v.abs()))
        );
    }
    if res.intervals.len() != 36 {
        println!("seed {seed} trials: {:?}", res.trials);
    }
    if seed == 100 {
        let ivs: Vec<String> = res
            .intervals
            .iter()
            .zip(&s.static_spans)
            .take(5)
            .map(|(iv, sp)| format!("[{},{}) vs true [{},{})", iv.start, iv.end, sp.0, sp.1))
            .collect();
        println!(
            "seed 100: threshold {}×, {} samples outside true spans; {}",
            res.threshold_multiple,
            outside,
            ivs.join("; ")
        );
    }
    let kept = n_det.iter().sum::<usize>() as f64 / n_full.iter().sum::<usize>() as f64;

    // Edges refined by the gyro, Tedaldi on them, and the joint refinement.
    let refined = &session.intervals;
    let outside_ref: usize = refined
        .iter()
        .map(|iv| {
            let inside: usize = s
                .static_spans
                .iter()
                .map(|&(a, b)| iv.end.min(b).saturating_sub(iv.start.max(a)))
                .sum();
            iv.len() - inside
        })
        .sum();
    let kept_ref = refined.iter().map(|iv| iv.len()).sum::<usize>() as f64
        / n_full.iter().sum::<usize>() as f64;
    println!(
        "seed {seed}: gyro-refined intervals: {outside_ref} samples outside, {:.1} % kept",
        kept_ref * 100.0
    );
    let t = &session.accel_tedaldi;
    let tedaldi_full = err(metrics(&t.correction, &t.bias));
    let j = session.joint.as_ref().unwrap();
    let joint = err(metrics(&j.accel.correction, &j.accel.bias));
    let sdv = &j.std_dev;
    let crb_joint = [
        sdv.accel_bias.x / G * 1e3,
        sdv.accel_bias.y / G * 1e3,
        sdv.accel_bias.z / G * 1e3,
        sdv.accel_scale_rel.x * 1e6,
        sdv.accel_scale_rel.y * 1e6,
        sdv.accel_scale_rel.z * 1e6,
        sdv.accel_misalignment_rad[0] * 1e3,
        sdv.accel_misalignment_rad[1] * 1e3,
        sdv.accel_misalignment_rad[2] * 1e3,
    ];
    SeedResult {
        tedaldi,
        tedaldi_full,
        joint,
        crb_detected,
        crb_full,
        crb_joint,
        kept,
        chi2: j.chi2_per_dof,
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: u64 = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(50);
    let first: u64 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(100);
    let t0 = std::time::Instant::now();
    let rs: Vec<SeedResult> = (first..first + n).map(run).collect();
    let names = [
        "bias x mg",
        "bias y mg",
        "bias z mg",
        "scale x ppm",
        "scale y ppm",
        "scale z ppm",
        "mis xy mrad",
        "mis xz mrad",
        "mis yz mrad",
    ];
    let rms = |f: &dyn Fn(&SeedResult) -> f64| {
        (rs.iter().map(|r| f(r).powi(2)).sum::<f64>() / rs.len() as f64).sqrt()
    };
    let mean = |f: &dyn Fn(&SeedResult) -> f64| rs.iter().map(f).sum::<f64>() / rs.len() as f64;
    println!(
        "{n} seeds from {first}; static detection keeps {:.1} % of the true static samples; joint χ²/dof mean {:.3}",
        100.0 * mean(&|r| r.kept),
        mean(&|r| r.chi2)
    );
    println!(
        "{:<12} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10}",
        "term", "Tedaldi", "CRB det", "Ted. full", "CRB full", "joint", "CRB joint"
    );
    for (k, name) in names.iter().enumerate() {
        println!(
            "{:<12} {:>10.4} {:>10.4} {:>10.4} {:>10.4} {:>10.4} {:>10.4}",
            name,
            rms(&|r| r.tedaldi[k]),
            mean(&|r| r.crb_detected[k]),
            rms(&|r| r.tedaldi_full[k]),
            mean(&|r| r.crb_full[k]),
            rms(&|r| r.joint[k]),
            mean(&|r| r.crb_joint[k]),
        );
    }
    let worst = |f: &dyn Fn(&SeedResult) -> [f64; 9], r: std::ops::Range<usize>| {
        rs.iter()
            .flat_map(|s| f(s)[r.clone()].iter().map(|v| v.abs()).collect::<Vec<_>>())
            .fold(0.0, f64::max)
    };
    for (label, f) in [
        (
            "Tedaldi",
            &(|s: &SeedResult| s.tedaldi) as &dyn Fn(&SeedResult) -> [f64; 9],
        ),
        ("Tedaldi, gyro-refined intervals", &|s: &SeedResult| {
            s.tedaldi_full
        }),
        ("joint", &|s: &SeedResult| s.joint),
    ] {
        println!(
            "{label}: worst over seeds and axes: bias {:.4} mg, scale {:.1} ppm, misalignment {:.4} mrad",
            worst(f, 0..3),
            worst(f, 3..6),
            worst(f, 6..9)
        );
    }
    println!("elapsed {:.2} s", t0.elapsed().as_secs_f64());
}
