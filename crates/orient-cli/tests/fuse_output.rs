//! The CSV that `orient fuse` writes, byte for byte: pinned on the bundled excerpt, and equal to
//! the `{:?}` text of every estimate as the CSV writer of orient wrote it before it formatted
//! numbers itself (one `format!` per field into a `csv::Writer`).

mod fuse_support;

use fuse_support::{EXCERPT, ok, orient};
use orient::sink::{EstimateVec, flag_values, header};
use orient::{EarthFrame, Euler, FuseOptions, Fuser, InputSpec, LogFuse};
use std::path::Path;

/// FNV-1a, 64 bits (Fowler, Noll, Vo; the parameters of IETF draft-eastlake-fnv): a digest of
/// the output that needs no dependency.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Today's output of `orient fuse` on the bundled excerpt of BROAD trial 01 (17 143 rows),
/// written by the commit before the CSV writer and the log reader were made faster: the
/// default EKF in ENU, the smoother, and Madgwick in NED (a filter without a covariance or a
/// bias: empty fields). A change of the estimates that is meant (a filter change) updates
/// these three numbers; a change of the text of the same estimates is a bug.
#[test]
fn fuse_csv_on_the_bundled_excerpt_is_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases: [(&[&str], usize, u64); 3] = [
        // Session 7: the Euler angles' arctangent (orient_core::attitude::atan), and pitch
        // as an arctangent instead of an arcsine, move the last digits of some angle fields
        // (at most 3e-13°); the quaternions are unchanged.
        // Then the rest update as three scalar updates (the same posterior, rounding-level:
        // at most 3.4e-6° on BROAD).
        // Session 9: the online gyro scale estimate, tilt and heading corrections at most
        // every 10 ms (the excerpt: 2.73 / 2.69 / 0.45 → 2.54 / 2.49 / 0.51 total / heading /
        // incl).
        // Session 10: one covariance propagation per correction tick, rest updates on 100-ms
        // means (2.54 / 2.49 / 0.51 → 2.53 / 2.48 / 0.51).
        // Session 11: the low-pass input rotated with the rotation matrix instead of the
        // quaternion, the roll/pitch/yaw σ without the square root of cos²ϑ (rounding-level:
        // at most 1e-12° in the angles and σ).
        (&["--frame", "enu"], 6_720_464, 0xae0d_fec9_e3f6_bbcc),
        (
            &["--frame", "enu", "--smooth"],
            // Session 6: the smoother's forward pass has the Bayesian heading update.
            // Session 9: its tilt corrections at most every 10 ms.
            // Session 10: rest updates on 100-ms means (3.235 → 3.228 total); the first
            // pass causal, its delay and (weighted) gyro scale applied (3.228 → 3.217).
            // Session 11: the same rounding-level changes (at most 3.7e-12° in the angles).
            6_738_056,
            0x8894_ebbb_645a_6397,
        ),
        (&["--filter", "madgwick"], 4_814_669, 0x91cf_5b68_85e1_e29e),
    ];
    for (args, len, digest) in cases {
        let mut cmd = vec!["fuse", EXCERPT, "-o", "out.csv"];
        cmd.extend_from_slice(args);
        ok(&orient(&cmd, d));
        let bytes = std::fs::read(d.join("out.csv")).unwrap();
        assert_eq!(
            (bytes.len(), fnv1a(&bytes)),
            (len, digest),
            "orient fuse {args:?} on the bundled excerpt wrote other bytes than before (length, \
             FNV-1a digest {:#018x}); first line: {}",
            fnv1a(&bytes),
            String::from_utf8_lossy(&bytes[..bytes.len().min(600)])
                .lines()
                .nth(1)
                .unwrap_or("")
        );
    }
}

/// The CSV of the estimates as orient wrote it before: every number `format!("{v:?}")`, an
/// empty field for a quantity the filter lacks, the flags `0`/`1`, through `csv::Writer`.
fn reference_csv(est: &EstimateVec, frame: EarthFrame) -> Vec<u8> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header(frame)).unwrap();
    let num = |v: f64| format!("{v:?}");
    for (t, e) in est.t_s.iter().zip(&est.estimates) {
        let mut r = vec![num(*t)];
        r.extend(orient::orient_core::attitude::quat_to_wxyz(&e.q).map(num));
        r.extend(Euler::from_quaternion(&e.q).to_degrees().map(num));
        for v in [e.sigma_rpy, e.gyro_bias] {
            match v {
                Some(v) => r.extend(v.iter().map(|x| num(x.to_degrees()))),
                None => r.extend(std::iter::repeat_n(String::new(), 3)),
            }
        }
        r.extend(e.lin_acc_body.iter().map(|v| num(*v)));
        r.extend(e.lin_acc_earth.iter().map(|v| num(*v)));
        r.extend(flag_values(e).map(|b| if b { "1" } else { "0" }.to_string()));
        w.write_record(&r).unwrap();
    }
    w.into_inner().unwrap()
}

#[test]
fn fuse_csv_is_the_debug_text_of_every_estimate() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (filter, frame, args) in [
        ("ekf", EarthFrame::Enu, &["--frame", "enu"][..]),
        ("madgwick", EarthFrame::Ned, &[][..]),
    ] {
        let opts = FuseOptions {
            filter: filter.into(),
            frame,
            ..Default::default()
        };
        let mut est = EstimateVec::default();
        let job = LogFuse::open(
            Path::new(EXCERPT),
            &InputSpec::default(),
            None,
            Fuser::new(&opts).unwrap(),
        )
        .unwrap();
        job.run(&mut est, &mut || {}).unwrap();
        assert_eq!(est.estimates.len(), 17_143);
        let want = reference_csv(&est, frame);

        let mut cmd = vec!["fuse", EXCERPT, "-o", "out.csv", "--filter", filter];
        cmd.extend_from_slice(args);
        ok(&orient(&cmd, d));
        let got = std::fs::read(d.join("out.csv")).unwrap();
        if got != want {
            let (g, w) = (
                String::from_utf8_lossy(&got),
                String::from_utf8_lossy(&want),
            );
            let (n, (a, b)) = g
                .lines()
                .zip(w.lines())
                .enumerate()
                .find(|(_, (a, b))| a != b)
                .unwrap_or((0, ("(a line is missing)", "")));
            panic!(
                "{filter}: line {} differs:\n  written   {a}\n  reference {b}",
                n + 1
            );
        }
    }
}
