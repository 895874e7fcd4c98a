//! `orient calibrate timing` as a user runs it: the bundled real log (BROAD trial 01, whose
//! magnetometer is ≈ 10 ms late on all 14 trials, see orient-calib's `real_broad_timing`
//! test), and wrong input.

mod calibrate_support;

use calibrate_support::run;

const EXCERPT: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../data/broad_excerpt/01_undisturbed_slow_rotation_A_25-85s.csv"
);

#[test]
fn finds_the_magnetometer_delay_of_the_bundled_log() {
    let dir = tempfile::tempdir().unwrap();
    let out = run(&["calibrate", "timing", EXCERPT], dir.path());
    let stdout = &out.stdout;
    assert!(out.ok, "{stdout}{}", out.stderr);
    let line = stdout
        .lines()
        .find(|l| l.starts_with("magnetometer delay behind the gyro: "))
        .expect(stdout);
    let ms: f64 = line["magnetometer delay behind the gyro: ".len()..]
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((8.0..13.0).contains(&ms), "{stdout}");
    assert!(stdout.contains("--set mag_delay_s=0.0"), "{stdout}");
}

#[test]
fn refuses_logs_that_cannot_tell_the_timing() {
    let dir = tempfile::tempdir().unwrap();
    // No magnetometer columns.
    std::fs::write(
        dir.path().join("nomag.csv"),
        "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n0,0,0,0,0,0,9.8\n0.01,0,0,0,0,0,9.8\n",
    )
    .unwrap();
    let out = run(&["calibrate", "timing", "nomag.csv"], dir.path());
    let err = &out.stderr;
    assert!(!out.ok);
    assert!(
        err.contains("nomag.csv") && err.contains("no magnetometer columns"),
        "{err}"
    );
    // A sensor at rest: nothing to time.
    let mut text = String::from("t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n");
    for k in 0..6000 {
        let n = (k % 7) as f64 * 0.01;
        text.push_str(&format!(
            "{},0,0,0,0,0,9.8,{},0,-40\n",
            k as f64 * 0.01,
            20.0 + n
        ));
    }
    std::fs::write(dir.path().join("still.csv"), text).unwrap();
    let out = run(&["calibrate", "timing", "still.csv"], dir.path());
    let err = &out.stderr;
    assert!(!out.ok);
    assert!(
        err.contains("still.csv") && err.contains("record at least a minute of turning"),
        "{err}"
    );
    // A bad option.
    let out = run(
        &["calibrate", "timing", EXCERPT, "--max-delay-ms", "0"],
        dir.path(),
    );
    assert!(!out.ok);
    assert!(out.stderr.contains("--max-delay-ms must be a positive"));
}

/// A simulated log has no magnetometer delay: the estimate lies within its 1σ of zero, and the
/// command says so instead of suggesting a tiny `mag_delay_s`.
#[test]
fn a_delay_within_its_sigma_of_zero_suggests_no_change() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sim = run(
        &[
            "simulate",
            "--scenario",
            "random",
            "-o",
            "r.csv",
            "--cal-out",
            "true.toml",
        ],
        d,
    );
    assert!(sim.ok, "{}", sim.stderr);
    let out = run(&["calibrate", "timing", "r.csv", "--cal", "true.toml"], d);
    assert!(out.ok, "{}{}", out.stdout, out.stderr);
    assert!(
        out.stdout.contains("consistent with zero"),
        "{}",
        out.stdout
    );
    assert!(!out.stdout.contains("--set mag_delay_s"), "{}", out.stdout);
}
