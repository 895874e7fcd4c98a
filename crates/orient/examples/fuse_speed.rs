//! Rows per second of `orient fuse`'s pipeline on one log, and of its parts.
//!
//! ```text
//! cargo run --release -p orient --example fuse_speed -- LOG.csv [--smooth] [--runs N]
//! ```
//!
//! Each stage runs `--runs` times (default 3) and the fastest run counts (wall time, one
//! thread): reading the log (parsing every row into one reused record), reading and
//! filtering into memory (no output), writing those estimates as the CSV of `orient fuse`, and
//! the whole of `orient fuse` (`orient::fuse_log` into the CSV writer, the output's `fsync`
//! included). The output goes to a temporary directory. A long log is made by
//! `crates/orient-bench/scripts/concat_trials.py` (see `crates/orient-bench/results/README.md`,
//! "End-to-end fuse speed").

use orient::sink::{CsvEstimateWriter, EstimateSink, EstimateVec};
use orient::{EarthFrame, FuseOptions, Fuser, InputSpec, LogFuse, LogReader, Record};
use std::path::{Path, PathBuf};
use std::time::Instant;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let mut input = None;
    let mut smooth = false;
    let mut runs = 3usize;
    while let Some(a) = args.next() {
        match a.as_str() {
            "--smooth" => smooth = true,
            "--runs" => {
                runs = args
                    .next()
                    .and_then(|n| n.parse().ok())
                    .filter(|n| *n > 0)
                    .ok_or_else(|| anyhow::anyhow!("--runs needs a positive count"))?
            }
            _ if input.is_none() => input = Some(PathBuf::from(a)),
            _ => anyhow::bail!("usage: fuse_speed LOG.csv [--smooth] [--runs N]"),
        }
    }
    let input = input.ok_or_else(|| anyhow::anyhow!("usage: fuse_speed LOG.csv [--smooth]"))?;
    let opts = FuseOptions {
        frame: EarthFrame::Enu,
        smooth,
        ..Default::default()
    };
    let dir = tempfile::tempdir()?;
    let out = dir.path().join("fused.csv");

    let best = |f: &mut dyn FnMut() -> anyhow::Result<usize>| -> anyhow::Result<(usize, f64)> {
        let mut best = f64::INFINITY;
        let mut rows = 0;
        for _ in 0..runs {
            let t = Instant::now();
            rows = f()?;
            best = best.min(t.elapsed().as_secs_f64());
        }
        Ok((rows, best))
    };
    let spec = InputSpec::default();
    let read = best(&mut || {
        let mut r = LogReader::open(&input, &spec.read_options()?)?;
        let mut rec = Record::default();
        let mut n = 0;
        while let Some(row) = r.read_into(&mut rec) {
            row?;
            n += 1;
        }
        Ok(n)
    })?;
    let mut est = EstimateVec::default();
    let filter = best(&mut || {
        est = EstimateVec::default();
        let job = LogFuse::open(&input, &spec, None, Fuser::new(&opts)?)?;
        job.run(&mut est, &mut || {})?;
        Ok(est.t_s.len())
    })?;
    let write = best(&mut || write_all(&est, &out, opts.frame))?;
    let whole = best(&mut || {
        let sink = Box::new(CsvEstimateWriter::create(&out, opts.frame)?);
        let report = orient::fuse_log(&input, &spec, None, &opts, sink)?;
        Ok(report.score.rows as usize)
    })?;

    println!(
        "{} ({} rows, ekf{}, ENU), best of {runs}, wall time on one thread:",
        input.display(),
        whole.0,
        if smooth { ", smoothed" } else { "" }
    );
    let line = |what: &str, (rows, s): (usize, f64)| {
        println!(
            "  {what:<34} {:>8.3} s  {:>10.0} rows/s  {:>6.0} ns/row",
            s,
            rows as f64 / s,
            1e9 * s / rows.max(1) as f64
        )
    };
    line("read the log", read);
    line("read + filter (estimates in memory)", filter);
    line("write the CSV (from memory)", write);
    line("orient fuse (fuse_log to the CSV)", whole);
    Ok(())
}

/// Writes every estimate of `est` as `orient fuse` does; returns the rows.
fn write_all(est: &EstimateVec, out: &Path, frame: EarthFrame) -> anyhow::Result<usize> {
    let mut w = CsvEstimateWriter::create(out, frame)?;
    // The CSV writer does not read the sample (an MCAP sink would).
    let sample = orient::ImuSample::new(0.0, orient::Vector3::zeros(), orient::Vector3::zeros());
    for (t, e) in est.t_s.iter().zip(&est.estimates) {
        w.write(*t, e, &sample)?;
    }
    w.finish()?;
    Ok(est.t_s.len())
}
