//! The smoother for logs that do not fit in memory: the samples go to a temporary file as they
//! arrive (while the delay-learning forward pass runs), the backward pass is
//! [`orient_filters::smoother::smooth_segmented`] over that file (a checkpoint of the filter
//! per segment, one segment of step records in memory), and its estimates go to a second
//! temporary file at their rows' places, read back in order for the sink. Memory stays bounded
//! whatever the length (a few tens of bytes per sample for the checkpoints); the estimates are
//! bit for bit those of the in-memory [`RtsSmoother`].

use crate::score::Score;
use crate::sink::EstimateSink;
use anyhow::{Context, Result};
use orient_core::filter::{Estimate, FilterFlags, OrientationFilter};
use orient_core::frame::EarthFrame;
use orient_core::{ImuSample, UnitQuaternion, Vector3};
use orient_filters::ekf::{Ekf, EkfSettings};
use orient_filters::smoother::{RtsSmoother, SampleSource, VelocityFix, smooth_segmented};
use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Seek, SeekFrom, Write};

/// Samples the in-memory smoother holds before the pipeline moves to files (about 1.5 KB
/// each at the peak of its backward pass: 2¹⁸ samples, some 400 MB).
pub(crate) const SPILL_SAMPLES: usize = 1 << 18;

/// Samples per segment of the backward pass (their step records, about 0.8 KB each, are the
/// backward pass's memory).
const SEGMENT: usize = 4096;

/// Bytes of a stored sample: time, gyro, accelerometer, field, temperature, reference
/// quaternion (f64 each), then the presence of the field, the temperature and the reference,
/// and the movement flag.
const SAMPLE_BYTES: usize = 8 * 15 + 4;
/// Bytes of a stored estimate: quaternion, σ roll/pitch/yaw, σ tilt/heading, bias, the two
/// linear accelerations (f64 each), then the presence of the σ and the bias, and the flags
/// (initialised, then those of [`crate::sink::flag_values`], in its order).
const ESTIMATE_BYTES: usize = 8 * 18 + 3 + 7;

/// A sample with what the score needs: the reference attitude and the movement flag.
pub(crate) type Meta = (
    f64,
    Option<UnitQuaternion<f64>>,
    Option<bool>,
    ImuSample<f64>,
);

/// The smoother on files. See the [module documentation](self).
pub(crate) struct DiskSmoother {
    /// The forward filter of the first pass (it learns the magnetometer delay).
    ekf: Ekf<f64>,
    samples: BufWriter<File>,
    n: usize,
    aids: Vec<VelocityFix<f64>>,
}

fn io_context(what: &str) -> String {
    format!("smoothing a long log: cannot {what} its temporary file")
}

impl DiskSmoother {
    /// Takes over from the in-memory smoother: its forward filter goes on, the samples it
    /// held go to the file.
    pub(crate) fn spill(
        smoother: RtsSmoother<f64>,
        held: &[Meta],
        aids: Vec<VelocityFix<f64>>,
    ) -> Result<Self> {
        let file = tempfile::tempfile().with_context(|| io_context("create"))?;
        let mut me = Self {
            ekf: smoother.into_filter(),
            samples: BufWriter::with_capacity(1 << 20, file),
            n: 0,
            aids,
        };
        for (_, r, m, x) in held {
            me.store(x, *r, *m)?;
        }
        Ok(me)
    }

    fn store(
        &mut self,
        x: &ImuSample<f64>,
        r: Option<UnitQuaternion<f64>>,
        m: Option<bool>,
    ) -> Result<()> {
        let mut b = [0u8; SAMPLE_BYTES];
        encode_sample(x, r, m, &mut b);
        self.samples
            .write_all(&b)
            .with_context(|| io_context("write"))?;
        self.n += 1;
        Ok(())
    }

    /// A velocity fix before the next sample.
    pub(crate) fn aid_velocity(&mut self, t_s: f64, v: Vector3<f64>) {
        self.ekf.aid_velocity(t_s, v);
        self.aids.push((self.n, t_s, v));
    }

    /// One sample through the first pass, stored.
    pub(crate) fn push(
        &mut self,
        x: &ImuSample<f64>,
        r: Option<UnitQuaternion<f64>>,
        m: Option<bool>,
    ) -> Result<()> {
        OrientationFilter::update(&mut self.ekf, x);
        self.store(x, r, m)
    }

    /// The gyro scale-factor errors the smoothed pass applies (the first pass's estimate,
    /// weighted, see `Ekf::learnt_settings`; `None` without the estimate).
    pub(crate) fn gyro_scale(&self) -> Option<[f64; 3]> {
        self.ekf
            .gyro_scale_estimated()
            .then(|| self.ekf.learnt_settings().gyro_scale_known)
    }

    /// The magnetometer delay the first pass uses now, s.
    pub(crate) fn mag_delay_s(&self) -> f64 {
        self.ekf.mag_delay_s()
    }

    /// The backward pass; every smoothed estimate goes to `sink` in order and into `score`.
    /// Returns the last estimate.
    pub(crate) fn finish(
        self,
        sink: &mut dyn EstimateSink,
        score: &mut Score,
        ref_frame: EarthFrame,
    ) -> Result<Option<Estimate<f64>>> {
        let Self {
            ekf,
            samples,
            n,
            aids,
        } = self;
        let settings: EkfSettings = ekf.learnt_settings();
        let frame = settings.frame;
        let file = samples
            .into_inner()
            .map_err(|e| e.into_error())
            .with_context(|| io_context("write"))?;
        let mut src = FileSource {
            file,
            n,
            bytes: Vec::new(),
        };
        let mut est = tempfile::tempfile().with_context(|| io_context("create"))?;
        let mut bytes = Vec::new();
        smooth_segmented(settings, &aids, &mut src, SEGMENT, |a, out| {
            bytes.clear();
            for e in out {
                let mut b = [0u8; ESTIMATE_BYTES];
                encode_estimate(e, &mut b);
                bytes.extend_from_slice(&b);
            }
            est.seek(SeekFrom::Start((a * ESTIMATE_BYTES) as u64))
                .and_then(|_| est.write_all(&bytes))
                .with_context(|| io_context("write"))
        })?;
        // Both files from the start, in order.
        let mut file = src.file;
        file.seek(SeekFrom::Start(0))
            .with_context(|| io_context("read"))?;
        est.seek(SeekFrom::Start(0))
            .with_context(|| io_context("read"))?;
        let mut xs = BufReader::with_capacity(1 << 20, file);
        let mut es = BufReader::with_capacity(1 << 20, est);
        let mut last = None;
        let (mut sb, mut eb) = ([0u8; SAMPLE_BYTES], [0u8; ESTIMATE_BYTES]);
        for _ in 0..n {
            xs.read_exact(&mut sb).with_context(|| io_context("read"))?;
            es.read_exact(&mut eb).with_context(|| io_context("read"))?;
            let (x, r, m) = decode_sample(&sb);
            let e = decode_estimate(&eb, frame);
            sink.write(x.t_s, &e, &x)?;
            score.add(&e, r.as_ref(), m, ref_frame);
            last = Some(e);
        }
        Ok(last)
    }
}

/// The samples' file, read a segment at a time.
struct FileSource {
    file: File,
    n: usize,
    bytes: Vec<u8>,
}

impl SampleSource<f64> for FileSource {
    type Error = anyhow::Error;

    fn len(&self) -> usize {
        self.n
    }

    fn read(&mut self, start: usize, n: usize, out: &mut Vec<ImuSample<f64>>) -> Result<()> {
        self.bytes.resize(n * SAMPLE_BYTES, 0);
        self.file
            .seek(SeekFrom::Start((start * SAMPLE_BYTES) as u64))
            .and_then(|_| self.file.read_exact(&mut self.bytes))
            .with_context(|| io_context("read"))?;
        out.clear();
        out.extend(
            self.bytes
                .chunks_exact(SAMPLE_BYTES)
                .map(|b| decode_sample(b).0),
        );
        Ok(())
    }
}

fn put(b: &mut [u8], i: usize, v: f64) {
    b[8 * i..8 * i + 8].copy_from_slice(&v.to_le_bytes());
}

fn get(b: &[u8], i: usize) -> f64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[8 * i..8 * i + 8]);
    f64::from_le_bytes(a)
}

fn put3(b: &mut [u8], i: usize, v: &Vector3<f64>) {
    for k in 0..3 {
        put(b, i + k, v[k]);
    }
}

fn get3(b: &[u8], i: usize) -> Vector3<f64> {
    Vector3::new(get(b, i), get(b, i + 1), get(b, i + 2))
}

fn put_q(b: &mut [u8], i: usize, q: &UnitQuaternion<f64>) {
    for (k, v) in [q.w, q.i, q.j, q.k].into_iter().enumerate() {
        put(b, i + k, v);
    }
}

fn get_q(b: &[u8], i: usize) -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(orient_core::nalgebra::Quaternion::new(
        get(b, i),
        get(b, i + 1),
        get(b, i + 2),
        get(b, i + 3),
    ))
}

fn encode_sample(
    x: &ImuSample<f64>,
    r: Option<UnitQuaternion<f64>>,
    m: Option<bool>,
    b: &mut [u8],
) {
    put(b, 0, x.t_s);
    put3(b, 1, &x.gyr);
    put3(b, 4, &x.acc);
    put3(b, 7, &x.mag.unwrap_or_default());
    put(b, 10, x.temp_c.unwrap_or_default());
    put_q(b, 11, &r.unwrap_or_else(UnitQuaternion::identity));
    b[120] = u8::from(x.mag.is_some());
    b[121] = u8::from(x.temp_c.is_some());
    b[122] = u8::from(r.is_some());
    b[123] = match m {
        None => 2,
        Some(m) => u8::from(m),
    };
}

fn decode_sample(b: &[u8]) -> (ImuSample<f64>, Option<UnitQuaternion<f64>>, Option<bool>) {
    let x = ImuSample {
        t_s: get(b, 0),
        gyr: get3(b, 1),
        acc: get3(b, 4),
        mag: (b[120] == 1).then(|| get3(b, 7)),
        temp_c: (b[121] == 1).then(|| get(b, 10)),
    };
    let r = (b[122] == 1).then(|| get_q(b, 11));
    let m = match b[123] {
        2 => None,
        v => Some(v == 1),
    };
    (x, r, m)
}

fn encode_estimate(e: &Estimate<f64>, b: &mut [u8]) {
    put_q(b, 0, &e.q);
    put3(b, 4, &e.sigma_rpy.unwrap_or_default());
    let th = e.sigma_tilt_heading.unwrap_or_default();
    put(b, 7, th.x);
    put(b, 8, th.y);
    put3(b, 9, &e.gyro_bias.unwrap_or_default());
    put3(b, 12, &e.lin_acc_body);
    put3(b, 15, &e.lin_acc_earth);
    b[144] = u8::from(e.sigma_rpy.is_some());
    b[145] = u8::from(e.sigma_tilt_heading.is_some());
    b[146] = u8::from(e.gyro_bias.is_some());
    b[147] = u8::from(e.flags.initialised);
    for (k, f) in crate::sink::flag_values(e).into_iter().enumerate() {
        b[148 + k] = u8::from(f);
    }
}

fn decode_estimate(b: &[u8], frame: EarthFrame) -> Estimate<f64> {
    let f = |k: usize| b[147 + k] == 1;
    Estimate {
        q: get_q(b, 0),
        frame,
        sigma_rpy: (b[144] == 1).then(|| get3(b, 4)),
        sigma_tilt_heading: (b[145] == 1)
            .then(|| orient_core::nalgebra::Vector2::new(get(b, 7), get(b, 8))),
        gyro_bias: (b[146] == 1).then(|| get3(b, 9)),
        lin_acc_body: get3(b, 12),
        lin_acc_earth: get3(b, 15),
        flags: FilterFlags {
            initialised: f(0),
            rest: f(1),
            acc_rejected: f(2),
            mag_disturbed: f(3),
            time_gap: f(4),
            gyro_saturated: f(5),
            sample_rejected: f(6),
        },
    }
}

#[cfg(test)]
mod tests {
    use crate::sink::EstimateVec;
    use crate::{FuseOptions, Fuser};
    use orient_core::{ImuSample, UnitQuaternion, Vector3};

    /// A turning, accelerating sensor (NED) with its true attitude, a magnetic disturbance,
    /// a time gap and a field every other sample.
    fn log() -> Vec<(ImuSample<f64>, UnitQuaternion<f64>)> {
        let dt = 0.01;
        let mut q = UnitQuaternion::identity();
        let mut out = Vec::new();
        for k in 0..5000 {
            let t = k as f64 * dt + if k >= 3500 { 2.0 } else { 0.0 };
            let w = Vector3::new(0.6 * (0.7 * t).sin(), 0.4 * (0.2 * t).cos(), 0.3);
            q *= UnitQuaternion::from_scaled_axis(w * dt);
            let a = Vector3::new((1.3 * t).sin(), 0.5 * (0.9 * t).cos(), 0.0);
            let acc = q.inverse() * (a + Vector3::new(0.0, 0.0, -9.81));
            let field = if (20.0..24.0).contains(&t) {
                Vector3::new(35.0, 10.0, 30.0)
            } else {
                Vector3::new(20.0, 0.0, 40.0)
            };
            let mut s = ImuSample::new(t, w, acc);
            if k % 2 == 0 {
                s = s.with_mag(q.inverse() * field);
            }
            out.push((s, q));
        }
        out
    }

    fn run(opts: &FuseOptions, spill: Option<usize>) -> (EstimateVec, crate::FuseReport) {
        let mut f = Fuser::new(opts).unwrap();
        if let Some(n) = spill {
            f = f.spill_after(n);
        }
        let mut out = EstimateVec::default();
        for (k, (s, q)) in log().iter().enumerate() {
            let v = (k % 50 == 0).then(|| Vector3::new((0.1 * s.t_s).sin(), 0.2, 0.0));
            f.push(s, v, Some(*q), Some(k % 7 != 0), &mut out).unwrap();
        }
        let report = f.finish(&mut out, "synthetic").unwrap();
        (out, report)
    }

    #[test]
    fn smoothing_on_files_gives_the_estimates_in_memory() {
        for settings in [vec![], vec!["mag_delay_s=0.005".to_string()]] {
            let opts = FuseOptions {
                smooth: true,
                settings,
                ..Default::default()
            };
            let (want, want_report) = run(&opts, None);
            assert_eq!(want.estimates.len(), 5000);
            for spill in [1, 999, 4999, 5000] {
                let (got, report) = run(&opts, Some(spill));
                assert_eq!(got.t_s, want.t_s, "spill after {spill}");
                assert_eq!(got.estimates, want.estimates, "spill after {spill}");
                assert_eq!(report.score.rows, want_report.score.rows);
                assert_eq!(report.score.rmse_deg(), want_report.score.rmse_deg());
                assert_eq!(report.mag_delay_s, want_report.mag_delay_s);
                assert_eq!(report.fixes, want_report.fixes);
                assert_eq!(report.last.map(|e| e.q), want_report.last.map(|e| e.q));
            }
            // The smoothing did something: the smoothed attitude is not the forward one.
            let fwd = run(
                &FuseOptions {
                    smooth: false,
                    ..opts.clone()
                },
                None,
            )
            .0;
            assert_ne!(fwd.estimates[100].q, want.estimates[100].q);
        }
    }
}
