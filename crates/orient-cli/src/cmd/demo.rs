//! `orient demo`: the README's main job — fuse the bundled real IMU log and score every filter
//! against its optical reference.

use anyhow::{Context, Result};
use orient::{CsvEstimateWriter as EstimateWriter, EstimateSink, Score};
use orient::{FILTERS, FilterChoice};
use orient_core::filter::OrientationFilter;
use orient_core::frame::EarthFrame;
use orient_io::log::{LogReader, ReadOptions};
use std::path::PathBuf;
use std::time::Instant;

/// The bundled excerpt of BROAD trial 01 (CC BY 4.0, Laidig et al. 2021; see its README).
const BUNDLED: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../data/broad_excerpt/01_undisturbed_slow_rotation_A_25-85s.csv"
);

/// The long help of the command (set on the subcommand, where clap reads it).
pub const LONG_ABOUT: &str =
    "Fuse the bundled real IMU log and score it against its optical reference.

The log is 60 s of trial 01 of the BROAD data set (D. Laidig, M. Caruso, A. Cereatti, T. Seel, \
\"BROAD - A Benchmark for Robust Inertial Orientation Estimation\", Data 6(7), 2021, CC BY 4.0): \
a myon aktos-t IMU at 285.7 Hz with OptiTrack ground truth, sensor-to-ENU. Every filter runs with \
its default settings, in 9D (gyro + accelerometer + magnetometer), and is scored with the BROAD \
metrics over the movement phase. The default filter's output is written to --output.";

/// Arguments of `orient demo`.
#[derive(clap::Args)]
pub struct Args {
    /// The log to use instead of the bundled excerpt (BROAD layout, reference in ENU).
    #[arg(long, value_name = "FILE")]
    pub input: Option<PathBuf>,
    /// Where to write the default filter's fused output (CSV).
    #[arg(short, long, value_name = "FILE", default_value = "out/demo_fused.csv")]
    pub output: PathBuf,
}

/// Runs `orient demo`.
pub fn run(a: Args) -> Result<()> {
    let input = a.input.clone().unwrap_or_else(|| {
        let p = PathBuf::from(BUNDLED);
        p.canonicalize().unwrap_or(p)
    });
    let records = LogReader::open(&input, &ReadOptions::default())
        .with_context(|| "the bundled log should be in data/broad_excerpt/ of the repository; pass --input FILE otherwise")?
        .read_all()?;
    let span = match (records.first(), records.last()) {
        (Some(f), Some(l)) => l.sample.t_s - f.sample.t_s,
        _ => anyhow::bail!("{}: no data rows", input.display()),
    };
    say!(
        "orient demo: {} ({} rows, {:.1} s)",
        input.display(),
        records.len(),
        span
    );
    if a.input.is_none() {
        say!(
            "data: BROAD trial 01 (Laidig et al., Data 6(7), 2021, CC BY 4.0); reference sensor-to-ENU\n"
        );
    } else {
        say!("reference read as sensor-to-ENU (the BROAD layout)\n");
    }
    say!(
        "{:<16} {:>9} {:>10} {:>13} {:>12}",
        "filter (9D)",
        "total °",
        "heading °",
        "inclination °",
        "ns/sample*"
    );
    if let Some(dir) = a.output.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    for name in FILTERS {
        let choice = FilterChoice {
            name: name.into(),
            frame: EarthFrame::Enu,
            use_mag: true,
            ekf_overrides: vec![],
        };
        let mut f = choice.build()?;
        let mut score = Score::default();
        let mut writer = if name == "ekf" {
            Some(EstimateWriter::create(&a.output, EarthFrame::Enu)?)
        } else {
            None
        };
        let mut ests = Vec::with_capacity(records.len());
        let start = Instant::now();
        for r in &records {
            ests.push(f.update(&r.sample));
        }
        let ns = start.elapsed().as_secs_f64() * 1e9 / records.len() as f64;
        for (e, r) in ests.iter().zip(&records) {
            score.add(e, r.ref_q.as_ref(), r.movement, EarthFrame::Enu);
            if let Some(w) = writer.as_mut() {
                w.write(r.sample.t_s, e, &r.sample)?;
            }
        }
        if let Some(w) = writer {
            w.finish()?;
        }
        let [t, h, i] = score.rmse_deg().unwrap_or([f64::NAN; 3]);
        say!("{name:<16} {t:>9.2} {h:>10.2} {i:>13.2} {ns:>12.0}");
    }
    // The project's full pipeline on the same log: the magnetometer's delay behind the gyro
    // estimated from the log itself (no reference used), then the EKF and its smoother.
    let t_s: Vec<f64> = records.iter().map(|r| r.sample.t_s).collect();
    let gyr: Vec<_> = records.iter().map(|r| r.sample.gyr).collect();
    let mag: Vec<_> = records.iter().map(|r| r.sample.mag).collect();
    match orient_calib::timing::estimate_mag_delay(&t_s, &gyr, &mag, &Default::default()) {
        Ok(d) => {
            let set = vec![format!("mag_delay_s={}", d.delay_s)];
            let choice = FilterChoice {
                name: "ekf".into(),
                frame: EarthFrame::Enu,
                use_mag: true,
                ekf_overrides: set,
            };
            let samples: Vec<_> = records.iter().map(|r| r.sample).collect();
            let mut ekf = orient_filters::ekf::Ekf::<f64>::new(choice.ekf_settings()?);
            let forward: Vec<_> = samples.iter().map(|x| ekf.update(x)).collect();
            let smoothed = orient_filters::smoother::smooth(choice.smoother_settings()?, &samples);
            say!(
                "\nwith the magnetometer delay estimated from this log ({:.1} ± {:.1} ms, \
                 `orient calibrate timing`):",
                d.delay_s * 1e3,
                d.sigma_s * 1e3
            );
            for (name, ests) in [("ekf", &forward), ("ekf smoothed", &smoothed)] {
                let mut score = Score::default();
                for (e, r) in ests.iter().zip(&records) {
                    score.add(e, r.ref_q.as_ref(), r.movement, EarthFrame::Enu);
                }
                let [t, h, i] = score.rmse_deg().unwrap_or([f64::NAN; 3]);
                say!("{name:<16} {t:>9.2} {h:>10.2} {i:>13.2}");
            }
            say!(
                "(on this excerpt the magnetometer's heading is off by ≈ 3° while the sensor \
                 moves, and the smoother follows it.)"
            );
        }
        Err(e) => say!("\n(magnetometer delay not estimated: {e})"),
    }
    say!(
        "\nOne excerpt of one trial: single trials vary a lot, and on this slow rotation several \
         simple filters do well.\nMean over whole benchmarks (RMSE ° total, one parameter set; \
         crates/orient-bench/results):\n  \
         BROAD, 14 trials:        ekf 1.84, ekf smoothed 1.66, VQF 2.76, offline VQF 2.41, \
         madgwick 5.34, mahony 7.71\n  \
         smartphones, 41 trials:  ekf 4.78, ekf smoothed 3.26, VQF 6.94, offline VQF 4.85"
    );
    let moving: Vec<f64> = records
        .iter()
        .filter(|r| r.movement == Some(true))
        .map(|r| r.sample.t_s)
        .collect();
    if let (Some(a0), Some(a1)) = (moving.first(), moving.last()) {
        say!(
            "\nRMSE over the movement phase ({a0:.1}–{a1:.1} s); the full benchmark is `orient bench broad DIR`."
        );
    }
    say!(
        "* wall time of this one short run, cold caches included; `cargo bench -p orient-bench` measures the cost."
    );
    say!(
        "ekf output (t_s, qw..qz sensor-to-ENU, Euler, 1-sigma, bias, flags): {}",
        a.output.display()
    );
    Ok(())
}
