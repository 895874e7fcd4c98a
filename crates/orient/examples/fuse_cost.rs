//! The cost per sample of the fusion pipeline on a log, without I/O, beside the filter alone
//! (the best of several rounds):
//! `cargo run --release -p orient --example fuse_cost -- [LOG.csv] [FILTER]`.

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
    let n = samples.len() as f64;
    let opts = FuseOptions {
        filter: filter.clone(),
        ..Default::default()
    };
    let mut alone = orient::FilterChoice::new(&filter, opts.frame).build()?;
    let (mut best_pipeline, mut best_alone, mut check) = (f64::INFINITY, f64::INFINITY, 0.0);
    for _ in 0..5 {
        let start = Instant::now();
        let (est, _) = fuse_samples(&samples, &opts)?;
        best_pipeline = best_pipeline.min(start.elapsed().as_secs_f64() * 1e9 / n);
        check += est.estimates.last().map_or(0.0, |e| e.q.w);
        alone.reset();
        let start = Instant::now();
        for s in &samples {
            check += alone.update(s).q.w;
        }
        best_alone = best_alone.min(start.elapsed().as_secs_f64() * 1e9 / n);
    }
    println!(
        "{filter} on {} samples: pipeline {best_pipeline:.0} ns per sample, the filter alone \
         {best_alone:.0} ns (checksum {check:.3})",
        samples.len()
    );
    Ok(())
}
