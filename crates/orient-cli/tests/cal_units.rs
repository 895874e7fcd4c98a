//! A calibration file's raw units against the units a log's header states: filling in an
//! unstated unit is right, silently overriding a stated one is not (a log in rad/s corrected
//! by a calibration made for counts is garbage).

mod fuse_support;

use fuse_support::{ok, orient};

#[test]
fn header_units_that_contradict_the_calibration_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(&orient(
        &[
            "simulate",
            "--scenario",
            "ferraris",
            "-o",
            "raw.csv",
            "--cal-out",
            "true.toml",
        ],
        d,
    ));
    // The same calibration, declared for a gyro in raw counts.
    let text = std::fs::read_to_string(d.join("true.toml")).unwrap();
    std::fs::write(
        d.join("counts.toml"),
        text.replace("raw_unit = \"rad_s\"", "raw_unit = \"counts\""),
    )
    .unwrap();
    for cmd in [
        vec!["apply", "--cal", "counts.toml", "raw.csv", "-o", "a.csv"],
        vec!["fuse", "--cal", "counts.toml", "raw.csv", "-o", "f.csv"],
        vec!["calibrate", "allan", "raw.csv", "--cal", "counts.toml"],
    ] {
        let out = orient(&cmd, d);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{cmd:?} must fail");
        assert!(
            err.contains("column gyr_x_rad_s says gyr is in rad_s")
                && err.contains("expects raw gyr in counts")
                && err.contains("--units gyr=counts"),
            "{cmd:?}: {err}"
        );
    }
    assert!(!d.join("a.csv").exists() && !d.join("f.csv").exists());
    // The matching calibration, and an explicit --units, are accepted.
    ok(&orient(
        &["apply", "--cal", "true.toml", "raw.csv", "-o", "a.csv"],
        d,
    ));
    ok(&orient(
        &[
            "apply",
            "--cal",
            "counts.toml",
            "raw.csv",
            "-o",
            "b.csv",
            "--units",
            "gyr=counts",
        ],
        d,
    ));
}
