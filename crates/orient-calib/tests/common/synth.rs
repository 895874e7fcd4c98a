//! A small synthetic multi-position session generator built on the orient_core models
//! (truth → raw with `distort`) and seeded Gaussian noise.
#![allow(dead_code)]

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use orient_core::models::{AccelModel, GyroModel, IntrinsicModel, ThermalVec3};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, StandardNormal};

pub const G: f64 = 9.80665;
pub const DEG: f64 = std::f64::consts::PI / 180.0;

/// Noise and error magnitudes of the scenario.
pub struct Scenario {
    pub rate_hz: f64,
    /// Accelerometer white noise, m/s²/√Hz (300 µg/√Hz).
    pub acc_noise: f64,
    /// Gyro white noise, rad/s/√Hz (0.01 °/s/√Hz).
    pub gyr_noise: f64,
    pub init_s: f64,
    pub static_s: f64,
    pub move_s: f64,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            rate_hz: 100.0,
            acc_noise: 300e-6 * G,
            gyr_noise: 0.01 * DEG,
            init_s: 30.0,
            static_s: 3.0,
            move_s: 1.5,
        }
    }
}

pub struct Session {
    pub t_s: Vec<f64>,
    pub acc: Vec<Vector3<f64>>,
    pub gyr: Vec<Vector3<f64>>,
    /// True static spans `[start, end)` (including the initial rest).
    pub static_spans: Vec<(usize, usize)>,
    pub accel: AccelModel<f64>,
    pub gyro: GyroModel<f64>,
}

pub fn uniform(rng: &mut StdRng, a: f64) -> f64 {
    rng.random_range(-a..a)
}

pub fn gauss(rng: &mut StdRng) -> f64 {
    StandardNormal.sample(rng)
}

/// Misalignment with unit diagonal and off-diagonals within ±`max_rad`.
pub fn random_misalignment(rng: &mut StdRng, max_rad: f64) -> Matrix3<f64> {
    Matrix3::from_fn(|r, c| if r == c { 1.0 } else { uniform(rng, max_rad) })
}

pub fn random_intrinsic(rng: &mut StdRng, scale: f64, bias: f64) -> IntrinsicModel<f64> {
    let m = random_misalignment(rng, 1.0 * DEG);
    let s = Vector3::from_fn(|_, _| 1.0 + uniform(rng, scale));
    let b = Vector3::from_fn(|_, _| uniform(rng, bias));
    IntrinsicModel::new(m, ThermalVec3::constant(s), ThermalVec3::constant(b)).unwrap()
}

/// `n` gravity directions spread evenly on the sphere (Fibonacci lattice).
pub fn sphere_directions(n: usize) -> Vec<Vector3<f64>> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = golden * i as f64;
            Vector3::new(r * phi.cos(), r * phi.sin(), z)
        })
        .collect()
}

/// Orientation (sensor → NED earth) at which the accelerometer's specific force points along
/// the body direction `u` (at rest the specific force is `(0, 0, −g)` in NED).
pub fn pose_for(u: &Vector3<f64>, yaw: f64) -> UnitQuaternion<f64> {
    let up = -Vector3::z();
    let q = UnitQuaternion::rotation_between(u, &up).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    });
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw) * q
}

/// A session: initial rest at the first pose, then a smooth move and a static hold for every
/// further pose.
pub fn session(
    sc: &Scenario,
    poses: &[UnitQuaternion<f64>],
    accel: AccelModel<f64>,
    gyro: GyroModel<f64>,
    rng: &mut StdRng,
) -> Session {
    let dt = 1.0 / sc.rate_hz;
    let sd_a = sc.acc_noise * sc.rate_hz.sqrt();
    let sd_g = sc.gyr_noise * sc.rate_hz.sqrt();
    let mut out = Session {
        t_s: Vec::new(),
        acc: Vec::new(),
        gyr: Vec::new(),
        static_spans: Vec::new(),
        accel,
        gyro,
    };
    let push = |out: &mut Session, q: &UnitQuaternion<f64>, w: Vector3<f64>, rng: &mut StdRng| {
        let f = q.inverse_transform_vector(&Vector3::new(0.0, 0.0, -G));
        let a = out.accel.distort(&f, None) + Vector3::from_fn(|_, _| sd_a * gauss(rng));
        let g = out.gyro.distort(&w, &f, None) + Vector3::from_fn(|_, _| sd_g * gauss(rng));
        out.t_s.push(out.t_s.len() as f64 * dt);
        out.acc.push(a);
        out.gyr.push(g);
    };
    let n_init = (sc.init_s * sc.rate_hz) as usize;
    let n_static = (sc.static_s * sc.rate_hz) as usize;
    let n_move = (sc.move_s * sc.rate_hz) as usize;
    for _ in 0..n_init {
        push(&mut out, &poses[0], Vector3::zeros(), rng);
    }
    out.static_spans.push((0, n_init));
    for w in poses.windows(2) {
        let phi = (w[0].inverse() * w[1]).scaled_axis();
        for k in 0..n_move {
            let tau = (k as f64 + 0.5) / n_move as f64;
            let s = (1.0 - (std::f64::consts::PI * tau).cos()) / 2.0;
            let sdot = std::f64::consts::PI / 2.0 * (std::f64::consts::PI * tau).sin() / sc.move_s;
            let q = w[0] * UnitQuaternion::from_scaled_axis(phi * s);
            push(&mut out, &q, phi * sdot, rng);
        }
        let start = out.acc.len();
        for _ in 0..n_static {
            push(&mut out, &w[1], Vector3::zeros(), rng);
        }
        out.static_spans.push((start, out.acc.len()));
    }
    out
}

pub fn seeded(seed: u64) -> StdRng {
    StdRng::seed_from_u64(seed)
}

/// Upper-triangular `U` (positive diagonal) and rotation `Q` with `C = Q U` (QR).
pub fn qr_canonical(c: &Matrix3<f64>) -> (Matrix3<f64>, Matrix3<f64>) {
    let qr = c.qr();
    let (mut q, mut u) = (qr.q(), qr.r());
    for i in 0..3 {
        if u[(i, i)] < 0.0 {
            u.row_mut(i).neg_mut();
            q.column_mut(i).neg_mut();
        }
    }
    (q, u)
}

/// Scales (diagonal of the gain) and unit-diagonal misalignment of a correction matrix.
pub fn split(c: &Matrix3<f64>) -> (Vector3<f64>, Matrix3<f64>) {
    let g = c.try_inverse().unwrap();
    let s = g.diagonal();
    (s, g * Matrix3::from_diagonal(&s.map(|v| 1.0 / v)))
}
