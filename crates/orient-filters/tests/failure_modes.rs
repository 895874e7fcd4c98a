//! Issue 9, item 8: the default EKF on orient-sim's phone failure modes — walking with the
//! phone in a pocket or a swinging hand, running with a clipping ±2 g accelerometer, and a
//! magnet attached to the phone — with the phone preset's errors (residual gyro and
//! accelerometer biases, 3 % soft iron, a magnetometer 35 ms behind the gyro). The raw output
//! is fed as it is, as a phone app would.
//!
//! The bounds are regression guards set from the measured values (about 1.5 × the worst of
//! three seeds, rounded up; shares: the worst seed minus a margin), and every run prints what
//! the filter reaches. Where the reported σ cover less than 90 % of the samples the covariance
//! is overconfident there; the comments at the bounds say where.

use orient_core::filter::OrientationFilter;
use orient_filters::ekf::{Ekf, EkfSettings};
use orient_sim::{SimConfig, Simulation};

const SEEDS: [u64; 3] = [1, 2, 3];

/// What one run reaches, scored from `from_s` on.
#[derive(Clone, Copy, Debug)]
struct Stats {
    incl_rms_deg: f64,
    heading_rms_deg: f64,
    /// Share of samples with the inclination error ≤ 3 σ_tilt.
    tilt_in: f64,
    /// Share of samples with |heading error| ≤ 3 σ_heading.
    heading_in: f64,
    /// Share of samples with both.
    both_in: f64,
    /// The online magnetometer delay at the end, ms.
    delay_ms: f64,
}

/// (heading, inclination) error, rad, of an estimate against the truth (both sensor → NED):
/// `e = q q_ref⁻¹`, heading `2 atan|e_z / e_w|`, inclination `2 acos √(e_w² + e_z²)` (the
/// BROAD metrics, Laidig et al. 2021).
fn errors(q: &nalgebra::UnitQuaternion<f64>, q_ref: &nalgebra::UnitQuaternion<f64>) -> (f64, f64) {
    let e = (q * q_ref.inverse()).into_inner();
    let (w, z) = (e.w, e.k);
    (
        2.0 * (z / w).abs().atan(),
        2.0 * (w * w + z * z).sqrt().min(1.0).acos(),
    )
}

/// One scored sample: heading and inclination error (rad), whether it carries a magnetometer
/// reading and whether the filter flagged the field as disturbed.
#[derive(Clone, Copy, Debug)]
struct Scored {
    heading: f64,
    incl: f64,
    has_mag: bool,
    mag_disturbed: bool,
}

/// Runs the default EKF over the scenario; also returns the scored samples (from `from_s`
/// on). Panics on any non-finite output.
fn run(cfg: &SimConfig, from_s: f64) -> (Stats, Vec<Scored>) {
    let sim = Simulation::new(cfg.clone()).expect("scenario builds");
    let mut f = Ekf::<f64>::new(EkfSettings::default());
    let (mut si, mut sh, mut n) = (0.0, 0.0, 0usize);
    let (mut tilt_in, mut heading_in, mut both_in) = (0usize, 0usize, 0usize);
    let mut scored = Vec::new();
    for s in sim.samples() {
        let e = f.update(&s.raw);
        let c = e.q.quaternion().coords;
        assert!(c.iter().all(|x| x.is_finite()), "NaN at {}", s.truth.t_s);
        let sig = e.sigma_tilt_heading.expect("the EKF reports σ");
        assert!(
            sig.iter().all(|x| x.is_finite()),
            "σ NaN at {}",
            s.truth.t_s
        );
        assert!(f.mag_delay_s().is_finite());
        if s.truth.t_s < from_s {
            continue;
        }
        let (h, i) = errors(&e.q, &s.truth.q);
        si += i * i;
        sh += h * h;
        n += 1;
        let (ti, hi) = (i <= 3.0 * sig.x, h <= 3.0 * sig.y);
        tilt_in += usize::from(ti);
        heading_in += usize::from(hi);
        both_in += usize::from(ti && hi);
        scored.push(Scored {
            heading: h,
            incl: i,
            has_mag: s.raw.mag.is_some(),
            mag_disturbed: e.flags.mag_disturbed,
        });
    }
    let m = n as f64;
    let stats = Stats {
        incl_rms_deg: (si / m).sqrt().to_degrees(),
        heading_rms_deg: (sh / m).sqrt().to_degrees(),
        tilt_in: tilt_in as f64 / m,
        heading_in: heading_in as f64 / m,
        both_in: both_in as f64 / m,
        delay_ms: f.mag_delay_s() * 1e3,
    };
    (stats, scored)
}

/// RMS in degrees of a series in rad.
fn rms_deg(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    (s / n as f64).sqrt().to_degrees()
}

/// Upper bounds on the RMS errors and lower bounds on the 3σ shares.
struct Bounds {
    incl_rms_deg: f64,
    heading_rms_deg: f64,
    tilt_in: f64,
    heading_in: f64,
    /// Range the final online delay must end in, ms.
    delay_ms: (f64, f64),
}

fn scenario_seeds(name: &str, from_s: f64, b: &Bounds) -> Vec<Stats> {
    println!(
        "{name} (scored from {from_s} s): seed | incl RMS ° | heading RMS ° | 3σ tilt / heading \
         / both % | final delay ms"
    );
    let mut out = Vec::new();
    for seed in SEEDS {
        let mut cfg = SimConfig::scenario(name).expect("scenario");
        cfg.seed = seed;
        let (s, _) = run(&cfg, from_s);
        println!(
            "{name} | {seed} | {:.3} | {:.3} | {:.1} / {:.1} / {:.1} | {:.1}",
            s.incl_rms_deg,
            s.heading_rms_deg,
            100.0 * s.tilt_in,
            100.0 * s.heading_in,
            100.0 * s.both_in,
            s.delay_ms
        );
        out.push(s);
    }
    for s in &out {
        assert!(s.incl_rms_deg < b.incl_rms_deg, "{name}: {s:?}");
        assert!(s.heading_rms_deg < b.heading_rms_deg, "{name}: {s:?}");
        assert!(s.tilt_in >= b.tilt_in, "{name}: {s:?}");
        assert!(s.heading_in >= b.heading_in, "{name}: {s:?}");
        assert!(
            s.delay_ms >= b.delay_ms.0 && s.delay_ms <= b.delay_ms.1,
            "{name}: {s:?}"
        );
    }
    out
}

/// The simulated magnetometer delay, ms.
fn true_delay_ms(name: &str) -> f64 {
    SimConfig::scenario(name).unwrap().imu.mag.delay_s * 1e3
}

#[test]
fn walking_with_the_phone_in_a_pocket() {
    let d = true_delay_ms("gait-pocket");
    scenario_seeds(
        "gait-pocket",
        2.0,
        &Bounds {
            // Measured (seeds 1–3): inclination 2.43 / 2.44 / 2.42° (the residual accelerometer
            // bias across gravity, ≈ 0.46 m/s² in this mounting, is up to 2.7° of tilt no filter
            // can tell from a real one), heading 3.38 / 3.33 / 3.40°, 3σ tilt 99.5 / 99.5 / 99.6 %,
            // heading 100 %, delay 41.4–42.7 ms (true 35).
            incl_rms_deg: 3.7,
            heading_rms_deg: 5.2,
            tilt_in: 0.96,
            heading_in: 0.97,
            delay_ms: (d - 10.0, d + 10.0),
        },
    );
}

#[test]
fn walking_with_the_phone_in_a_swinging_hand() {
    let d = true_delay_ms("gait-swinging");
    scenario_seeds(
        "gait-swinging",
        2.0,
        &Bounds {
            // Measured (seeds 1–3): inclination 2.10 / 2.10 / 2.18°, heading 3.72 / 3.78 /
            // 3.91°, 3σ tilt 100 %, heading 95.8 / 95.5 / 94.9 %, delay 39.8–41.3 ms (true 35).
            incl_rms_deg: 3.3,
            heading_rms_deg: 5.9,
            tilt_in: 0.97,
            heading_in: 0.92,
            delay_ms: (d - 10.0, d + 10.0),
        },
    );
}

#[test]
fn running_with_a_clipping_accelerometer() {
    let d = true_delay_ms("running");
    let clipped = scenario_seeds(
        "running",
        2.0,
        &Bounds {
            // Measured (seeds 1–3): inclination 4.11 / 4.07 / 4.04°, heading 4.30 / 4.29 /
            // 4.34°, 3σ tilt 98.7 / 98.9 / 99.1 %, heading 92.2 / 92.2 / 91.5 %, delay
            // 37.6–39.7 ms (true 35). The accelerometer clips at 2 g on about a quarter of the
            // samples; the clipping costs inclination (the ±16 g run is printed below). With the
            // EKF of the branch point (before the consistency-weighted heading and the Kalman
            // delay estimate) inclination was 3.5–3.6° but σ_tilt covered only 73–75 %.
            incl_rms_deg: 6.2,
            heading_rms_deg: 6.5,
            tilt_in: 0.96,
            heading_in: 0.89,
            delay_ms: (d - 10.0, d + 10.0),
        },
    );
    // The same run with an unclipped (±16 g) accelerometer, to show what the clipping costs.
    let mut cfg = SimConfig::scenario("running").unwrap();
    cfg.imu.accel.noise.output.saturation_raw = Some(16.0 * orient_core::STANDARD_GRAVITY);
    let (s, _) = run(&cfg, 2.0);
    println!(
        "running | 1, ±16 g accelerometer: inclination RMS {:.3}° (clipped {:.3}°), heading RMS \
         {:.3}°, 3σ tilt / heading {:.1} / {:.1} %",
        s.incl_rms_deg,
        clipped[0].incl_rms_deg,
        s.heading_rms_deg,
        100.0 * s.tilt_in,
        100.0 * s.heading_in
    );
}

#[test]
fn a_magnet_attached_to_the_phone() {
    let name = "attached-magnet";
    let from_s = 5.0;
    let start = SimConfig::scenario(name).unwrap().disturbances[0].start_s;
    let with = scenario_seeds(
        name,
        from_s,
        &Bounds {
            // Measured (seeds 1–3): inclination 2.34 / 2.71 / 2.18°, heading 3.72 / 6.57 /
            // 2.96°, 3σ tilt 99.8 / 98.5 / 100 %, heading 100 %.
            incl_rms_deg: 3.8,
            heading_rms_deg: 9.2,
            tilt_in: 0.95,
            heading_in: 0.97,
            // The field is rejected while the magnet is on, so the delay keeps what it learnt
            // in the first 40 s (41–49 ms measured); no claim beyond the estimator's bounds.
            delay_ms: (-20.0, 100.0),
        },
    );
    for (seed, w) in SEEDS.into_iter().zip(&with) {
        let mut cfg = SimConfig::scenario(name).unwrap();
        cfg.seed = seed;
        let (_, with_magnet) = run(&cfg, from_s);
        cfg.disturbances.clear();
        let (without, no_magnet) = run(&cfg, from_s);
        // Over the magnet's time only.
        let skip = ((start - from_s) * cfg.rate_hz).round() as usize;
        let (wm, nm) = (&with_magnet[skip..], &no_magnet[skip..]);
        let (rw, ro) = (
            rms_deg(wm.iter().map(|s| s.incl)),
            rms_deg(nm.iter().map(|s| s.incl)),
        );
        let worst = wm
            .iter()
            .zip(nm)
            .map(|(a, b)| (a.incl - b.incl).abs())
            .fold(0.0f64, f64::max)
            .to_degrees();
        let last_20 = wm.len() - (20.0 * cfg.rate_hz) as usize;
        let with_mag = wm.iter().filter(|s| s.has_mag);
        let flagged =
            with_mag.clone().filter(|s| s.mag_disturbed).count() as f64 / with_mag.count() as f64;
        println!(
            "{name} | {seed}: from {start} s on, inclination RMS {rw:.3}° with the magnet, \
             {ro:.3}° without (largest per-sample difference {worst:.3}°); heading RMS {:.2}° \
             with ({:.2}° over the last 20 s), {:.2}° without ({:.2}°); field flagged disturbed \
             on {:.1} % of the magnetometer samples; whole-run heading RMS {:.2}° with, {:.2}° \
             without",
            rms_deg(wm.iter().map(|s| s.heading)),
            rms_deg(wm[last_20..].iter().map(|s| s.heading)),
            rms_deg(nm.iter().map(|s| s.heading)),
            rms_deg(nm[last_20..].iter().map(|s| s.heading)),
            100.0 * flagged,
            w.heading_rms_deg,
            without.heading_rms_deg
        );
        assert!((rw - ro).abs() < 0.5, "{name} seed {seed}: {rw} vs {ro}");
    }
}
