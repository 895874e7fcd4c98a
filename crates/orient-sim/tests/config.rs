//! TOML configuration, presets and named scenarios.

use orient_core::frame::EarthFrame;
use orient_sim::temperature::TemperatureProfile;
use orient_sim::{ImuErrors, SCENARIOS, SimConfig, SimError, Simulation, TrajectoryConfig};

const EXAMPLE: &str = include_str!("../sim.example.toml");

#[test]
fn example_config_parses_with_preset_and_overrides() {
    let cfg = SimConfig::from_toml_str(EXAMPLE).unwrap();
    assert_eq!(cfg.seed, 42);
    assert_eq!(cfg.earth.frame, EarthFrame::Enu);
    assert_eq!(cfg.earth.gravity_m_s2, 9.80665);
    assert!(matches!(
        cfg.trajectory,
        TrajectoryConfig::Multipose { poses: 12, .. }
    ));
    assert!(matches!(cfg.temperature, TemperatureProfile::WarmUp { .. }));
    let typical = ImuErrors::typical_mems();
    assert_eq!(cfg.imu.gyro.noise.white_deg_s_sqrt_hz, Some(0.005));
    assert_eq!(
        cfg.imu.gyro.noise.bias_instability_deg_h,
        typical.gyro.noise.bias_instability_deg_h
    );
    assert_eq!(cfg.imu.accel, typical.accel);
    assert_eq!(cfg.imu.mag, typical.mag);
    assert_eq!(cfg.disturbances.len(), 1);
    let sim = Simulation::new(cfg.clone()).unwrap();
    assert_eq!(sim.len(), (sim.duration_s() * 100.0).round() as usize + 1);
    // Round trip through TOML.
    let text = cfg.to_toml_string().unwrap();
    assert_eq!(SimConfig::from_toml_str(&text).unwrap(), cfg);
}

#[test]
fn defaults_and_errors() {
    let cfg = SimConfig::from_toml_str("").unwrap();
    assert_eq!(cfg, SimConfig::default());
    assert_eq!(Simulation::new(cfg).unwrap().len(), 6001);
    assert!(matches!(
        SimConfig::from_toml_str("rate_hz = 100.0\nbogus = 1"),
        Err(SimError::Toml(_))
    ));
    assert!(matches!(
        SimConfig::from_toml_str("rate_hz = -1.0"),
        Err(SimError::Invalid {
            field: "rate_hz",
            ..
        })
    ));
    assert!(SimConfig::from_toml_str("[imu]\npreset = \"nonsense\"").is_err());
    assert!(SimConfig::from_toml_str("[trajectory]\nkind = \"static\"\nposes = []").is_ok());
    assert!(
        Simulation::new(
            SimConfig::from_toml_str("[trajectory]\nkind = \"static\"\nposes = []").unwrap()
        )
        .is_err()
    );
    let vehicle = "[trajectory]\nkind = \"vehicle\"\nturn_g = 0.2\nspeed_m_s = 15.0";
    let cfg = SimConfig::from_toml_str(vehicle).unwrap();
    assert!(
        matches!(cfg.trajectory, TrajectoryConfig::Vehicle(v) if v.turn_g == 0.2 && v.rest_s == 5.0)
    );
    assert!(SimConfig::from_toml_str("[trajectory]\nkind = \"vehicle\"\nturn_gee = 0.2").is_err());
    assert!(SimConfig::from_toml_str("[trajectory]\nkind = \"multipose\"\npose = 3").is_err());
    assert!(SimConfig::from_toml_str("[trajectory]\nkind = \"multipose\"\nposes = 3").is_ok());
    assert!(SimConfig::from_toml_str("[trajectory]\nkind = \"loop\"").is_err());
    assert!(matches!(
        SimConfig::scenario("nope"),
        Err(SimError::UnknownScenario(_))
    ));
}

#[test]
fn every_scenario_builds_and_runs() {
    for name in SCENARIOS {
        let mut cfg = SimConfig::scenario(name).unwrap();
        cfg.duration_s = Some(2.0);
        let sim = Simulation::new(cfg).unwrap();
        let v = sim.run();
        assert_eq!(v.len(), 201, "{name}");
        assert!(v.iter().all(|s| s.raw.is_finite()), "{name}");
        // The full scenario has a sensible length.
        let full = Simulation::scenario(name).unwrap();
        assert!(
            full.duration_s() > 30.0 && full.duration_s() < 400.0,
            "{name}: {}",
            full.duration_s()
        );
    }
}

#[test]
fn every_scenario_round_trips_through_toml() {
    for name in SCENARIOS {
        let cfg = SimConfig::scenario(name).unwrap();
        let text = cfg.to_toml_string().unwrap();
        assert_eq!(SimConfig::from_toml_str(&text).unwrap(), cfg, "{name}");
    }
}

/// The phone scenarios of issue 9 have the motion they are named for (measured on the truth
/// and the raw output of the first 60 s).
#[test]
fn phone_scenarios_have_their_physics() {
    let g = 9.80665;
    for name in ["gait-pocket", "gait-swinging", "running", "attached-magnet"] {
        let mut cfg = SimConfig::scenario(name).unwrap();
        cfg.duration_s = Some(60.0);
        let sim = Simulation::new(cfg).unwrap();
        let (mut f_max, mut w_max, mut clipped, mut n) = (0.0f64, 0.0f64, 0usize, 0usize);
        for s in sim.samples() {
            f_max = f_max.max(s.truth.specific_force_m_s2.norm());
            w_max = w_max.max(s.truth.rate_rad_s.norm());
            clipped += usize::from(s.raw.acc.amax() >= 19.6);
            n += 1;
        }
        let share = clipped as f64 / n as f64;
        println!(
            "{name}: peak specific force {:.2} g, peak rate {:.0} °/s, accelerometer clipped on \
             {:.1} % of the samples",
            f_max / g,
            w_max.to_degrees(),
            100.0 * share
        );
        match name {
            "running" => assert!(f_max > 3.0 * g && share > 0.05, "{name}"),
            "gait-swinging" => assert!(f_max > 1.5 * g && f_max < 3.0 * g, "{name}"),
            "gait-pocket" => assert!(f_max > 1.2 * g && f_max < 2.5 * g, "{name}"),
            _ => assert!(share == 0.0, "{name}"),
        }
    }
}
