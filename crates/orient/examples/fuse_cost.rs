//! The cost per sample of the fusion pipeline on a log, without I/O:
//! `cargo run --release -p orient --example fuse_cost -- LOG.csv [FILTER]`.

use orient::{FuseOptions, LogReader, ReadOptions, fuse_samples};
use std::time::Instant;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let path = args.next().unwrap_or_else(|| {
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../data/broad_excerpt/01_undisturbed_slow_rotation_A_25-85s.csv"
        )
        .into()
    });
    let filter = args.next().unwrap_or_else(|| "ekf".into());
    let samples: Vec<_> = LogReader::open(&path, &ReadOptions::default())?
        .read_all()?
        .into_iter()
        .map(|r| r.sample)
        .collect();
    let opts = FuseOptions {
        filter: filter.clone(),
        ..Default::default()
    };
    let mut filt = orient::FilterChoice::new(&filter, opts.frame).build()?;
    for round in 0..8 {
        let start = Instant::now();
        let (est, _) = fuse_samples(&samples, &opts)?;
        let pipeline = start.elapsed().as_secs_f64() * 1e9 / samples.len() as f64;
        filt.reset();
        let start = Instant::now();
        let mut sink = 0.0;
        for s in &samples {
            sink += filt.update(s).q.w;
        }
        let bare = start.elapsed().as_secs_f64() * 1e9 / samples.len() as f64;
        let start = Instant::now();
        for e in &est.estimates {
            sink += orient::Euler::from_quaternion(&e.q).to_degrees()[0];
        }
        let euler = start.elapsed().as_secs_f64() * 1e9 / samples.len() as f64;
        println!("euler {euler:.0} ns/sample");
        println!(
            "round {round}: {filter} pipeline {pipeline:.0} ns/sample, filter alone {bare:.0} ns/sample ({} rows, {sink:.1})",
            est.estimates.len()
        );
    }
    Ok(())
}
