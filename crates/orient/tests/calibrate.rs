//! The calibration sessions of the facade on synthetic data: the Allan analysis of white noise
//! of a known density, the refusals of data that cannot determine the parameters, and the
//! checks of arrays.

use orient::Vector3;
use orient::calibrate::{
    AllanOptions, ImuOptions, MagOptions, MagRecording, Needs, Recording, StaticOptions, allan,
    calibrate_imu, calibrate_mag,
};
use orient::orient_io::log::{AccUnit, GyrUnit, LogUnits};

/// Standard normal samples from a fixed xorshift stream (Box–Muller).
fn normals(seed: u64, n: usize) -> Vec<f64> {
    let mut s = seed.max(1);
    let mut uniform = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        ((s >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            let (u, v) = (uniform(), uniform());
            (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        })
        .collect()
}

fn noisy(seed: u64, n: usize, mean: Vector3<f64>, sigma: f64) -> Vec<Vector3<f64>> {
    let z = normals(seed, 3 * n);
    (0..n)
        .map(|i| mean + sigma * Vector3::new(z[3 * i], z[3 * i + 1], z[3 * i + 2]))
        .collect()
}

/// A recording of SI arrays at `rate` Hz.
fn arrays(
    name: &str,
    rate: f64,
    acc: Option<&[Vector3<f64>]>,
    gyr: Option<&[Vector3<f64>]>,
    needs: Needs,
) -> Recording {
    Recording::from_arrays(
        name,
        None,
        Some(rate),
        acc,
        gyr,
        None,
        LogUnits::default(),
        needs,
    )
    .unwrap()
}

#[test]
fn allan_finds_the_white_noise_density_of_a_still_sensor() {
    // 20 minutes at 100 Hz; gyro white noise of density 0.01 °/s/√Hz: σ per sample = N √f.
    let (n, rate) = (120_000, 100.0f64);
    let density = 0.01f64.to_radians();
    let gyr = noisy(
        7,
        n,
        Vector3::new(0.001, -0.002, 0.0005),
        density * rate.sqrt(),
    );
    let acc = noisy(11, n, Vector3::new(0.0, 0.0, 9.81), 0.002 * rate.sqrt());
    let rec = arrays("still", rate, Some(&acc), Some(&gyr), Needs::default());
    let opts = AllanOptions {
        accel: true,
        ..Default::default()
    };
    let r = allan(&rec, &opts).unwrap();
    let g = r.gyro.as_ref().unwrap();
    let got = r.gyro_noise_dps_rt_hz().unwrap();
    assert!((got - 0.01).abs() < 0.0005, "gyro density {got} °/s/√Hz");
    let a = r.accel.as_ref().unwrap().mean_white_noise().unwrap();
    assert!((a - 0.002).abs() < 1e-4, "accel density {a}");
    assert!(g.physical && g.unit == "rad/s");
    assert!(
        r.report
            .iter()
            .any(|l| l.contains("--set gyro_noise_dps_rt_hz=")),
        "{:?}",
        r.report
    );
    // An export holds both sensors' densities.
    let yaml = r.export("kalibr", None).unwrap();
    assert!(yaml.contains("gyroscope_noise_density"), "{yaml}");
    assert!(r.export("nonsense", None).is_err());
    // Without the accelerometer the export is refused, saying which sensor is missing.
    let only_gyro = allan(&rec, &AllanOptions::default()).unwrap();
    let e = only_gyro.export("kalibr", None).unwrap_err().to_string();
    assert!(e.contains("accelerometer"), "{e}");
}

#[test]
fn allan_refuses_a_moving_sensor_and_a_short_log() {
    let rate = 100.0;
    let n = 60_000;
    let gyr = noisy(3, n, Vector3::zeros(), 0.001);
    // Tilted by 10° half-way through.
    let acc: Vec<Vector3<f64>> = (0..n)
        .map(|i| {
            let a = if i < n / 2 { 0.0 } else { 10f64.to_radians() };
            Vector3::new(0.0, 9.81 * a.sin(), 9.81 * a.cos())
        })
        .collect();
    let rec = arrays("tilted", rate, Some(&acc), Some(&gyr), Needs::default());
    let e = orient::error_text(&allan(&rec, &AllanOptions::default()).unwrap_err());
    assert!(e.contains("moved or tilted near t = 300.0 s"), "{e}");
    let r = allan(
        &rec,
        &AllanOptions {
            allow_motion: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(r.moved_at_s, Some(300.0));
    let short = arrays("short", rate, None, Some(&gyr[..20]), Needs::default());
    let e = orient::error_text(&allan(&short, &AllanOptions::default()).unwrap_err());
    assert!(e.contains("too few for an Allan deviation"), "{e}");
}

#[test]
fn imu_refuses_too_few_orientations_and_an_initial_rest_that_moves() {
    // 30 s at rest, then three poses about one axis: too few distinct orientations.
    let rate = 100.0;
    let mut acc = Vec::new();
    for (k, secs) in [(0.0f64, 30.0), (90.0, 5.0), (180.0, 5.0), (270.0, 5.0)] {
        let a = k.to_radians();
        let g = Vector3::new(0.0, 9.81 * a.sin(), 9.81 * a.cos());
        acc.extend(noisy(k as u64 + 1, (secs * rate) as usize, g, 0.01));
    }
    let gyr = noisy(5, acc.len(), Vector3::zeros(), 0.001);
    let needs = Needs {
        acc: true,
        gyr: true,
        temp: false,
    };
    let rec = arrays("poses", rate, Some(&acc), Some(&gyr), needs);
    let e = orient::error_text(&calibrate_imu(&rec, &ImuOptions::default()).unwrap_err());
    assert!(e.contains("orientations"), "{e}");
    let opts = ImuOptions {
        statics: StaticOptions {
            init_rest_s: 40.0,
            ..Default::default()
        },
        ..Default::default()
    };
    let e = orient::error_text(&calibrate_imu(&rec, &opts).unwrap_err());
    assert!(e.contains("the sensor moves at t = 30.0 s"), "{e}");
    let opts = ImuOptions {
        gravity_m_s2: -1.0,
        ..Default::default()
    };
    assert!(calibrate_imu(&rec, &opts).is_err());
}

#[test]
fn arrays_are_checked_and_converted() {
    let acc = vec![Vector3::new(0.0, 0.0, 1.0); 10];
    let mut gyr = vec![Vector3::new(90.0, 0.0, 0.0); 10];
    let units = LogUnits {
        acc: AccUnit::G,
        gyr: GyrUnit::DegPerSec,
        ..Default::default()
    };
    let needs = Needs::default();
    let rec = Recording::from_arrays(
        "x",
        None,
        Some(10.0),
        Some(&acc),
        Some(&gyr),
        None,
        units,
        needs,
    )
    .unwrap();
    // Physical units become SI, as the log reader delivers them.
    assert!((rec.acc[0].z - 9.80665).abs() < 1e-12);
    assert!((rec.gyr[0].x - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    assert_eq!(rec.units.acc, AccUnit::MetersPerSec2);
    gyr[4].y = f64::NAN;
    let e = Recording::from_arrays(
        "x",
        None,
        Some(10.0),
        Some(&acc),
        Some(&gyr),
        None,
        units,
        needs,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("gyr[4]"), "{e}");
    let t: Vec<f64> = (0..10)
        .map(|i| if i == 6 { 0.1 } else { i as f64 })
        .collect();
    let e = Recording::from_arrays("x", Some(&t), None, Some(&acc), None, None, units, needs)
        .unwrap_err()
        .to_string();
    assert!(e.contains("t_s[6]"), "{e}");
    // A magnetometer row that is NaN in one axis only is an error; all-NaN rows have no
    // sample.
    let mut mag = vec![Vector3::new(20.0, 0.0, 40.0); 10];
    mag[2] = Vector3::repeat(f64::NAN);
    let m = MagRecording::from_arrays("m", &mag, Default::default(), None, None, None).unwrap();
    assert_eq!(m.mag.iter().flatten().count(), 9);
    mag[3].x = f64::NAN;
    let e = MagRecording::from_arrays("m", &mag, Default::default(), None, None, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("mag[3]"), "{e}");
    // Too few samples for a fit, said so.
    mag[3].x = 20.0;
    let m = MagRecording::from_arrays("m", &mag, Default::default(), None, None, None).unwrap();
    let e = orient::error_text(&calibrate_mag(&m, &MagOptions::default()).unwrap_err());
    assert!(e.contains("usable samples"), "{e}");
}
