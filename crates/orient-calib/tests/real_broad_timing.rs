//! Magnetometer delay behind the gyro on the BROAD trials (`../shared/data/broad`, skipped
//! when absent): the same sensor must give the same delay on every trial in which the field
//! is fixed in the room, and the attached-magnet trial (a field that turns with the sensor)
//! must not produce a confident wrong value.

use nalgebra::Vector3;
use orient_calib::timing::{DelayConfig, estimate_mag_delay};
use std::path::PathBuf;

struct Log {
    t: Vec<f64>,
    gyr: Vec<Vector3<f64>>,
    mag: Vec<Option<Vector3<f64>>>,
}

fn read(path: &std::path::Path) -> Log {
    let mut r = csv::Reader::from_path(path).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    let (ct, cg, cm) = (col("t_s"), col("gyr_x"), col("mag_x"));
    let mut log = Log {
        t: Vec::new(),
        gyr: Vec::new(),
        mag: Vec::new(),
    };
    for rec in r.records() {
        let rec = rec.unwrap();
        let f = |i: usize| rec[i].parse::<f64>().unwrap_or(f64::NAN);
        log.t.push(f(ct));
        log.gyr.push(Vector3::new(f(cg), f(cg + 1), f(cg + 2)));
        let m = Vector3::new(f(cm), f(cm + 1), f(cm + 2));
        log.mag.push(m.iter().all(|x| x.is_finite()).then_some(m));
    }
    log
}

#[test]
fn broad_magnetometer_delay_is_one_sensor_constant() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/broad");
    if !dir.is_dir() {
        eprintln!("skipping: BROAD data folder {} not found", dir.display());
        return;
    }
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "csv"))
        .collect();
    files.sort();
    let mut delays = Vec::new();
    for f in &files {
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        let log = read(f);
        let r = estimate_mag_delay(&log.t, &log.gyr, &log.mag, &DelayConfig::default());
        match r {
            Ok(e) => {
                println!(
                    "{name}: {:.2} ± {:.2} ms, residual {:.2} % (at zero {:.2} %), {} pairs",
                    e.delay_s * 1e3,
                    e.sigma_s * 1e3,
                    e.residual_rel * 100.0,
                    e.residual_rel_at_zero * 100.0,
                    e.pairs
                );
                if !name.contains("attached_magnet_1cm") {
                    delays.push(e.delay_s);
                }
            }
            Err(e) => {
                println!("{name}: {e}");
                assert!(
                    name.contains("attached_magnet"),
                    "{name}: unexpected refusal: {e}"
                );
            }
        }
    }
    assert!(delays.len() >= 12, "{} trials gave a delay", delays.len());
    delays.sort_by(f64::total_cmp);
    let median = delays[delays.len() / 2];
    println!(
        "median delay {:.2} ms over {} trials",
        median * 1e3,
        delays.len()
    );
    assert!((0.007..0.012).contains(&median), "median delay {median} s");
    for d in &delays {
        assert!(
            (d - median).abs() < 0.002,
            "delay {d} s vs median {median} s"
        );
    }
}
