//! The noise matches its parameters; quantization, saturation, mag rate and jitter behave.

use orient_calib::allan::allan_deviation;
use orient_sim::imu_errors::OutputStage;
use orient_sim::trajectory::rotations::AxisRotationsConfig;
use orient_sim::{ImuErrors, SimConfig, Simulation, TrajectoryConfig};

fn static_config(duration_s: f64) -> SimConfig {
    SimConfig {
        duration_s: Some(duration_s),
        seed: 11,
        ..SimConfig::default()
    }
}

/// IEEE 952: white rate noise of density N gives an Allan deviation σ(τ) = N/√τ (angle random
/// walk). One hour at 100 Hz, τ = 1 s, all three axes within 5 %.
#[test]
fn gyro_allan_deviation_matches_the_angle_random_walk() {
    let arw_deg_s_sqrt_hz = 0.007;
    let mut cfg = static_config(3600.0);
    cfg.imu.gyro.noise.white_deg_s_sqrt_hz = Some(arw_deg_s_sqrt_hz);
    let sim = Simulation::new(cfg).unwrap();
    let samples = sim.run();
    assert_eq!(samples.len(), 360_001);
    let n = arw_deg_s_sqrt_hz.to_radians();
    for axis in 0..3 {
        let x: Vec<f64> = samples.iter().map(|s| s.raw.gyr[axis]).collect();
        let pts = allan_deviation(&x, 100.0, &[1.0, 10.0]).unwrap();
        for p in &pts {
            let want = n / p.tau_s.sqrt();
            let rel = (p.adev - want).abs() / want;
            let tol = if p.tau_s == 1.0 { 0.05 } else { 0.15 };
            println!(
                "axis {axis}: τ = {} s, ADEV {:.4e} rad/s, N/√τ {want:.4e} ({:+.2} %)",
                p.tau_s,
                p.adev,
                100.0 * (p.adev / want - 1.0)
            );
            assert!(
                rel < tol,
                "axis {axis} τ {}: adev {} want {want} ({:.1} %)",
                p.tau_s,
                p.adev,
                100.0 * rel
            );
        }
    }
}

/// Rate random walk K: σ(τ) = K √(τ/3) at long τ (IEEE 952 Annex C).
#[test]
fn gyro_rate_random_walk_allan_slope() {
    let k_rad_s_sqrt_s = 2e-4;
    let mut cfg = static_config(3600.0);
    cfg.rate_hz = 10.0;
    cfg.imu.gyro.noise.rate_random_walk_rad_s_sqrt_s = Some(k_rad_s_sqrt_s);
    let sim = Simulation::new(cfg).unwrap();
    let x: Vec<f64> = sim.samples().map(|s| s.raw.gyr.x).collect();
    let p = &allan_deviation(&x, 10.0, &[100.0]).unwrap()[0];
    let want = k_rad_s_sqrt_s * (p.tau_s / 3.0).sqrt();
    // Few independent clusters at τ = 100 s in one hour: a loose bound.
    assert!(
        (p.adev / want - 1.0).abs() < 0.35,
        "adev {} want {want}",
        p.adev
    );
}

#[test]
fn per_sample_sigma_is_density_times_sqrt_rate() {
    let mut cfg = static_config(200.0);
    cfg.rate_hz = 400.0;
    cfg.mag_rate_hz = Some(100.0);
    cfg.imu.accel.noise.white_ug_sqrt_hz = Some(150.0);
    cfg.imu.mag.noise.white_ut_sqrt_hz = 0.2;
    let sim = Simulation::new(cfg).unwrap();
    let g0 = sim.earth().gravity_m_s2;
    let (mut sa, mut na, mut sm, mut nm) = (0.0, 0usize, 0.0, 0usize);
    let b0 = sim.truth_at(0.0).field_ut;
    for s in sim.samples() {
        sa += (s.raw.acc.x).powi(2) + (s.raw.acc.y).powi(2) + (s.raw.acc.z + g0).powi(2);
        na += 3;
        if let Some(m) = s.raw.mag {
            sm += (m - b0).norm_squared();
            nm += 3;
        }
    }
    let want_a = 150e-6 * 9.80665 * 400f64.sqrt();
    let got_a = (sa / na as f64).sqrt();
    assert!(
        (got_a / want_a - 1.0).abs() < 0.01,
        "accel σ {got_a} want {want_a}"
    );
    let want_m = 0.2 * 100f64.sqrt();
    let got_m = (sm / nm as f64).sqrt();
    assert!(
        (got_m / want_m - 1.0).abs() < 0.02,
        "mag σ {got_m} want {want_m}"
    );
    assert_eq!(nm / 3, 20_001);
}

fn run_typical(seed: u64) -> Vec<orient_sim::SimSample> {
    let mut cfg = SimConfig::scenario("random").unwrap();
    cfg.seed = seed;
    cfg.duration_s = Some(5.0);
    cfg.timestamp_jitter_s = 1e-4;
    Simulation::new(cfg).unwrap().run()
}

#[test]
fn same_seed_same_output_different_seed_different_output() {
    let a = run_typical(5);
    let b = run_typical(5);
    assert_eq!(a, b);
    let c = run_typical(6);
    assert_eq!(a.len(), c.len());
    let differing = a
        .iter()
        .zip(&c)
        .filter(|(x, y)| x.raw.gyr != y.raw.gyr)
        .count();
    assert!(differing > a.len() * 9 / 10);
    // The random trajectory itself depends on the seed too.
    assert_ne!(a[300].truth.q, c[300].truth.q);
}

#[test]
fn quantization_puts_every_reading_on_the_lsb_grid() {
    let sim = Simulation::new({
        let mut c = SimConfig::scenario("random").unwrap();
        c.duration_s = Some(3.0);
        c
    })
    .unwrap();
    let imu = &sim.config().imu;
    let (lg, la, lm) = (
        imu.gyro.noise.output.lsb_raw.unwrap(),
        imu.accel.noise.output.lsb_raw.unwrap(),
        imu.mag.noise.output.lsb_raw.unwrap(),
    );
    let on_grid = |v: f64, l: f64| ((v / l) - (v / l).round()).abs() < 1e-6;
    for s in sim.samples() {
        assert!(s.raw.gyr.iter().all(|v| on_grid(*v, lg)));
        assert!(s.raw.acc.iter().all(|v| on_grid(*v, la)));
        if let Some(m) = s.raw.mag {
            assert!(m.iter().all(|v| on_grid(*v, lm)));
        }
    }
}

#[test]
fn saturation_clips_at_the_range() {
    let cfg = SimConfig {
        trajectory: TrajectoryConfig::Rotations(AxisRotationsConfig {
            rate_deg_s: 500.0,
            ..AxisRotationsConfig::default()
        }),
        imu: {
            let mut e = ImuErrors::ideal();
            e.gyro.noise.output = OutputStage {
                lsb_raw: Some(0.01),
                saturation_raw: Some(300f64.to_radians()),
            };
            e
        },
        ..SimConfig::default()
    };
    let sim = Simulation::new(cfg).unwrap();
    let limit = (300f64.to_radians() / 0.01).floor() * 0.01;
    let mut clipped = 0;
    let mut max: f64 = 0.0;
    for s in sim.samples() {
        let m = s.raw.gyr.amax();
        max = max.max(m);
        if s.truth.rate_rad_s.amax() > limit {
            clipped += 1;
            assert!((m - limit).abs() < 1e-12);
        } else {
            assert!((s.raw.gyr - s.truth.rate_rad_s).amax() <= 0.005 + 1e-12);
        }
    }
    assert!(clipped > 1000);
    assert!((max - limit).abs() < 1e-12);
}

#[test]
fn magnetometer_at_a_lower_rate_leaves_rows_without_mag() {
    for (mag_hz, want) in [(100.0, 1001), (50.0, 501), (30.0, 301), (7.0, 71)] {
        let mut cfg = static_config(10.0);
        cfg.mag_rate_hz = Some(mag_hz);
        let n = Simulation::new(cfg)
            .unwrap()
            .samples()
            .filter(|s| s.raw.mag.is_some())
            .count();
        assert_eq!(n, want, "{mag_hz} Hz");
    }
    let mut cfg = static_config(10.0);
    cfg.mag_rate_hz = Some(200.0);
    assert!(Simulation::new(cfg).is_err());
}

#[test]
fn timestamp_jitter_has_the_requested_spread() {
    let mut cfg = static_config(100.0);
    cfg.timestamp_jitter_s = 2e-4;
    let sim = Simulation::new(cfg).unwrap();
    let (mut s2, mut n) = (0.0, 0.0);
    for s in sim.samples() {
        s2 += (s.raw.t_s - s.truth.t_s).powi(2);
        n += 1.0;
        assert_eq!(s.truth.t_s, (n - 1.0) / 100.0);
    }
    let sd = (s2 / n).sqrt();
    assert!((sd / 2e-4 - 1.0).abs() < 0.05, "{sd}");
}

#[test]
fn magnetometer_delay_reads_the_field_of_an_earlier_instant() {
    let delay = 0.035;
    let mut imu = ImuErrors::ideal();
    imu.mag.delay_s = delay;
    let cfg = SimConfig {
        trajectory: TrajectoryConfig::Rotations(AxisRotationsConfig::default()),
        duration_s: Some(10.0),
        imu,
        ..SimConfig::default()
    };
    let sim = Simulation::new(cfg.clone()).unwrap();
    let mut moved = 0;
    for s in sim.samples().filter(|s| s.truth.t_s >= delay) {
        let m = s.raw.mag.unwrap();
        let earlier = sim.truth_at(s.truth.t_s - delay).field_ut;
        assert!((m - earlier).norm() < 1e-12, "t = {}", s.truth.t_s);
        if (m - s.truth.field_ut).norm() > 1.0 {
            moved += 1;
        }
    }
    // At 90 °/s a 35 ms delay turns a 50 µT field by 3.2°, 2.7 µT.
    assert!(moved > 500, "{moved}");
    let mut bad = cfg;
    bad.imu.mag.delay_s = -0.01;
    assert!(Simulation::new(bad).is_err());
}
