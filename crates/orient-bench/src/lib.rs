//! # orient-bench
//!
//! Benchmarks of orient's orientation filters.
//!
//! * [`broad`] — the metrics of the BROAD benchmark (Laidig, Caruso, Cereatti, Seel, "BROAD —
//!   A Benchmark for Robust Inertial Orientation Estimation", Data 6(7), 2021) and a runner that
//!   evaluates any filter over a folder of trials, with per-trial and per-group tables, JSON and
//!   CSV output.
//! * [`trial`] — loading one BROAD trial CSV.
//! * [`overrides`] — `field=value` overrides of the EKF settings.
//!
//! Entry points:
//! * `cargo run --release -p orient-bench --example broad -- [DATA] [--out DIR]` — the EKF in
//!   9D and 6D and the RTS smoother (and `--only ref` the reference filters) over BROAD, with
//!   per-trial and per-group tables; `--set field=value` overrides EKF settings
//!   ([`settings_override`]).
//! * `cargo bench -p orient-bench --bench filters` — per-sample update cost (criterion) of the
//!   EKF in f32/f64 and of the reference filters; `--example update_cost` the same on a real
//!   trial without criterion.
//! * `scripts/compare_peers.sh` — creates a venv, installs `vqf` and `imufusion` from PyPI and
//!   runs them on the same CSVs with the same metrics (`compare_peers.py`).
//! * `scripts/vqf_cpp_cost.sh` — cost per sample of orient's EKF and smoother and of the peers
//!   on one trial, like for like: instructions (callgrind) and CPU time (fastest of interleaved
//!   runs) of VQF's C++ (compiled from the sources in that package, `vqf_cpp_driver.cpp`),
//!   x-io Fusion's C (from the `imufusion` sdist, `fusion_driver.c`) and vqf-rs (`update_cost`'s
//!   `vqfrs` variant, feature `peers`); `ARCH=x86-64-v3` builds them for AVX2.
#![deny(missing_docs)]

pub mod broad;
pub mod overrides;
pub mod trial;

pub use overrides::settings_override;

/// What can go wrong while benchmarking.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// A file or folder could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// A log could not be read (orient-io's reader names file, line and cause).
    #[error(transparent)]
    Log(#[from] orient_io::log::LogError),
    /// A filter returned a different number of estimates than the trial has samples.
    #[error("trial {trial}: {got} estimates for {expected} samples")]
    Length {
        /// Trial name.
        trial: String,
        /// Estimates returned.
        got: usize,
        /// Samples in the trial.
        expected: usize,
    },
    /// A settings override was malformed.
    #[error("bad setting: {0}")]
    Setting(String),
    /// A folder holds no trial CSV.
    #[error("no trial CSV in {0}")]
    Empty(String),
}
