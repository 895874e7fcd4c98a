//! Synthetic checks of the gyro acceleration sensitivity (12 static poses of 10 s) and of the
//! bias-versus-temperature fit (5–60 °C warm-up, cubic truth).

mod common;

use common::synth::{self, DEG, G, Scenario};
use nalgebra::{Matrix3, Vector3};
use orient_calib::ErrorKind;
use orient_calib::gyro::{fit_g_sensitivity, with_g_sensitivity};
use orient_calib::thermal::{ThermalFitConfig, fit_thermal_vec3};
use orient_core::models::{AccelModel, GyroModel};

#[test]
fn g_sensitivity_from_twelve_static_poses() {
    let mut errs_rms = Vec::new();
    let mut errs_max = Vec::new();
    for seed in 0..8u64 {
        let mut rng = synth::seeded(500 + seed);
        let sc = Scenario {
            static_s: 10.0,
            init_s: 10.0,
            ..Default::default()
        };
        let accel = AccelModel {
            intrinsic: synth::random_intrinsic(&mut rng, 0.03, 0.05 * G),
        };
        // C_ag up to 0.05 °/s per g, in raw gyro units (≈ rad/s) per m/s².
        let c_true = Matrix3::from_fn(|_, _| synth::uniform(&mut rng, 0.05 * DEG / G));
        let gyro = GyroModel {
            intrinsic: synth::random_intrinsic(&mut rng, 0.03, 1.0 * DEG),
            g_sensitivity: c_true,
        };
        let poses: Vec<_> = synth::sphere_directions(12)
            .iter()
            .map(|u| synth::pose_for(u, synth::uniform(&mut rng, 3.0)))
            .collect();
        let s = synth::session(&sc, &poses, accel, gyro, &mut rng);
        let mean = |v: &[Vector3<f64>], (a, b): (usize, usize)| {
            v[a..b].iter().sum::<Vector3<f64>>() / (b - a) as f64
        };
        let gyr_means: Vec<_> = s.static_spans.iter().map(|&sp| mean(&s.gyr, sp)).collect();
        let acc_means: Vec<_> = s
            .static_spans
            .iter()
            .map(|&sp| s.accel.correct(&mean(&s.acc, sp), None))
            .collect();
        let fit = fit_g_sensitivity(&gyr_means, &acc_means).unwrap();
        // Error in physical units (rad/s per m/s² → °/s per g).
        let gain_inv = s.gyro.intrinsic.gain(None).try_inverse().unwrap();
        let d = gain_inv * (fit.g_sensitivity - c_true) / DEG * G;
        errs_rms.push(d.norm() / 3.0);
        errs_max.push(d.amax());
        assert!(fit.report.condition_number < 10.0);
        // The completed model reads zero rate on every static pose (within the noise of a
        // 10 s mean, 0.0032 °/s per axis).
        let model = with_g_sensitivity(&s.gyro, &fit, None).unwrap();
        for (g, a) in gyr_means.iter().zip(&acc_means) {
            assert!(model.correct(g, a, None).amax() < 0.015 * DEG);
        }
    }
    let (m, w) = common::mean_max(&errs_rms);
    let (mm, wm) = common::mean_max(&errs_max);
    println!(
        "C_ag error, °/s/g: RMS of the 9 terms mean {m:.5} worst {w:.5}; max term mean {mm:.5} worst {wm:.5}"
    );
    assert!(w <= 0.004, "C_ag RMS error {w} °/s/g");
    assert!(mm <= 0.004, "C_ag mean max-term error {mm} °/s/g");
    assert!(wm <= 0.004, "C_ag worst max-term error {wm} °/s/g");
    // Too few poses is refused.
    let e = fit_g_sensitivity(&[Vector3::zeros(); 3], &[Vector3::z(); 3]).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::InsufficientData);
    let e = fit_g_sensitivity(&[Vector3::zeros(); 8], &[Vector3::z() * G; 8]).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Degenerate);
}

#[test]
fn bias_versus_temperature_over_a_warm_up() {
    let rate = 10.0;
    let n = (3600.0 * rate) as usize;
    let sd = 0.01 * DEG * f64::sqrt(rate);
    let mut rms_all = Vec::new();
    for seed in 0..5u64 {
        let mut rng = synth::seeded(900 + seed);
        // Cubic truth per axis, rad/s, in (T − 30 °C).
        let coef: Vec<[f64; 4]> = (0..3)
            .map(|_| {
                [
                    synth::uniform(&mut rng, 1.0) * DEG,
                    synth::uniform(&mut rng, 0.01) * DEG,
                    synth::uniform(&mut rng, 2e-4) * DEG,
                    synth::uniform(&mut rng, 5e-6) * DEG,
                ]
            })
            .collect();
        let truth = |axis: usize, t: f64| {
            let d = t - 30.0;
            let c = coef[axis];
            c[0] + c[1] * d + c[2] * d * d + c[3] * d * d * d
        };
        let temps: Vec<f64> = (0..n)
            .map(|i| 60.0 - 55.0 * (-(i as f64 / rate) / 900.0).exp())
            .collect();
        let values: Vec<Vector3<f64>> = temps
            .iter()
            .map(|&t| Vector3::from_fn(|a, _| truth(a, t) + sd * synth::gauss(&mut rng)))
            .collect();
        let cfg = ThermalFitConfig {
            t_ref_c: Some(30.0),
            ..Default::default()
        };
        let (poly, fits) = fit_thermal_vec3(&temps, &values, &cfg).unwrap();
        let grid: Vec<f64> = (0..=110).map(|i| 5.0 + 0.5 * i as f64).collect();
        let (t_min, t_max) = poly.x.range();
        let mut sq = 0.0;
        let mut k = 0;
        for &t in grid.iter().filter(|&&t| t >= t_min && t <= t_max) {
            let fitted = poly.eval(Some(t));
            for a in 0..3 {
                sq += ((fitted[a] - truth(a, t)) / DEG).powi(2);
                k += 1;
            }
        }
        let rms = (sq / k as f64).sqrt();
        println!(
            "seed {seed}: orders {:?}, range {t_min:.2}…{t_max:.2} °C, fitted − true RMS {rms:.5} °/s",
            fits.iter().map(|f| f.order).collect::<Vec<_>>()
        );
        assert!(
            fits.iter()
                .all(|f| f.order >= 3 || coef.iter().any(|c| c[3].abs() < 1e-7))
        );
        // Clamped outside the calibrated range.
        assert_eq!(poly.eval(Some(100.0)), poly.eval(Some(t_max)));
        rms_all.push(rms);
    }
    let (m, w) = common::mean_max(&rms_all);
    println!("bias(T) fitted − true RMS: mean {m:.5} °/s, worst {w:.5} °/s");
    assert!(w <= 0.005);
    // A span too small to fit is refused.
    let temps: Vec<f64> = (0..100).map(|i| 25.0 + 0.01 * i as f64).collect();
    let e = fit_thermal_vec3(
        &temps,
        &vec![Vector3::zeros(); 100],
        &ThermalFitConfig::default(),
    )
    .unwrap_err();
    assert_eq!(e.kind(), ErrorKind::InsufficientData);
    assert!(e.to_string().contains("wider temperature range"), "{e}");
}

/// `with_g_sensitivity` keeps a thermal bias model: a warm-up fit at one pose gives
/// `β(T) + C_ag a₀`; a g-sensitivity session at 35 °C must leave the cubic shape and move its
/// offset so that the bias is the g-free `β(T)` at every temperature.
#[test]
fn g_sensitivity_keeps_the_thermal_bias_model() {
    use orient_core::models::{IntrinsicModel, ThermalPoly, ThermalVec3};
    let c_ag = Matrix3::new(
        2e-5, -1e-5, 3e-5, 0.5e-5, -2e-5, 1e-5, -3e-5, 1.5e-5, 2.5e-5,
    );
    let cubic = |b0: f64, k: f64| {
        ThermalPoly::new(&[b0, 1e-4 * k, -2e-6 * k, 3e-8 * k], 30.0, 5.0, 60.0).unwrap()
    };
    let beta = ThermalVec3 {
        x: cubic(0.01, 1.0),
        y: cubic(-0.02, -0.5),
        z: cubic(0.005, 2.0),
    };
    let a0 = Vector3::new(0.0, 0.0, -G);
    let shifted = |p: &ThermalPoly<f64>, d: f64| {
        let mut c = p.coeffs().to_vec();
        c[0] += d;
        ThermalPoly::new(&c, p.t_ref(), 5.0, 60.0).unwrap()
    };
    let off = c_ag * a0;
    let warm_up_bias = ThermalVec3 {
        x: shifted(&beta.x, off.x),
        y: shifted(&beta.y, off.y),
        z: shifted(&beta.z, off.z),
    };
    let m = IntrinsicModel::new(
        Matrix3::identity(),
        ThermalVec3::constant(Vector3::repeat(1.0)),
        warm_up_bias,
    )
    .unwrap();
    let thermal_model = GyroModel {
        intrinsic: m,
        g_sensitivity: Matrix3::zeros(),
    };
    // The session: 12 poses at 35 °C, noise free.
    let t_session = 35.0;
    let acc_means: Vec<Vector3<f64>> = synth::sphere_directions(12).iter().map(|u| u * G).collect();
    let gyr_means: Vec<Vector3<f64>> = acc_means
        .iter()
        .map(|a| beta.eval(Some(t_session)) + c_ag * a)
        .collect();
    let fit = fit_g_sensitivity(&gyr_means, &acc_means).unwrap();
    let model = with_g_sensitivity(&thermal_model, &fit, Some(t_session)).unwrap();
    assert!((model.g_sensitivity - c_ag).amax() < 1e-12);
    for (axis, p) in model.intrinsic.bias().axes().iter().enumerate() {
        assert_eq!(p.order(), 3, "axis {axis} keeps its cubic");
        assert_eq!(p.range(), (5.0, 60.0));
    }
    for t in [5.0, 20.0, 35.0, 47.5, 60.0] {
        let d = model.intrinsic.bias().eval(Some(t)) - beta.eval(Some(t));
        assert!(d.amax() < 1e-12, "bias at {t} °C off by {d:?}");
    }
    // A non-finite session temperature is refused.
    let e = with_g_sensitivity(&thermal_model, &fit, Some(f64::NAN)).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::InvalidInput);
}
