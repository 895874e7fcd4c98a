//! Peak memory of `--smooth` on a long log: fuses HOURS hours of a synthetic 1 kHz log (a
//! turning sensor with noise, field and gravity in NED) through the pipeline's smoother into
//! a sink that only counts, and prints the rows and the RMSE against the truth. Run it under
//! `/usr/bin/time -v` for the peak RSS:
//! `cargo run --release -p orient --example long_smooth -- 10` (`-- 0.25 --in-memory`: the
//! smoother kept in memory, for comparison).
use orient::sink::EstimateSink;
use orient::{Estimate, FuseOptions, Fuser, ImuSample, UnitQuaternion, Vector3};

struct Count(usize);

impl EstimateSink for Count {
    fn write(&mut self, _t: f64, _e: &Estimate<f64>, _s: &ImuSample<f64>) -> anyhow::Result<()> {
        self.0 += 1;
        Ok(())
    }
    fn finish(self: Box<Self>) -> anyhow::Result<()> {
        Ok(())
    }
}

fn main() -> anyhow::Result<()> {
    let hours: f64 = std::env::args()
        .nth(1)
        .map(|a| a.parse())
        .transpose()?
        .unwrap_or(1.0);
    let (rate, dt) = (1000.0, 1e-3);
    let n = (hours * 3600.0 * rate) as usize;
    let opts = FuseOptions {
        smooth: true,
        ..Default::default()
    };
    // `--in-memory`: the smoother never moves to files (as before bounded memory existed).
    let in_memory = std::env::args().any(|a| a == "--in-memory");
    let mut fuser = Fuser::new(&opts)?;
    if in_memory {
        fuser = fuser.spill_after(usize::MAX);
    }
    let mut sink = Count(0);
    let mut q = UnitQuaternion::identity();
    // A small deterministic noise (a linear congruential generator), enough to keep the
    // filter from a trivial state.
    let mut seed: u64 = 1;
    let mut noise = |s: f64| {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0 * s
    };
    for k in 0..n {
        let t = k as f64 * dt;
        let w = Vector3::new(
            0.5 * (0.31 * t).sin(),
            0.4 * (0.17 * t).cos(),
            0.2 * (0.05 * t).sin(),
        );
        q *= UnitQuaternion::from_scaled_axis(w * dt);
        let acc = q.inverse() * Vector3::new(0.0, 0.0, -9.81);
        let mut s = ImuSample::new(
            t,
            w + Vector3::new(noise(0.002), noise(0.002), noise(0.002)),
            acc + Vector3::new(noise(0.05), noise(0.05), noise(0.05)),
        );
        if k % 10 == 0 {
            s = s.with_mag(q.inverse() * Vector3::new(20.0, 0.0, 40.0));
        }
        fuser.push(&s, None, Some(q), Some(true), &mut sink)?;
    }
    let report = fuser.finish(&mut sink, "synthetic")?;
    println!(
        "{} rows smoothed ({hours} h at {rate} Hz), RMSE total/heading/inclination {:?}°",
        sink.0,
        report.score.rmse_deg()
    );
    Ok(())
}
