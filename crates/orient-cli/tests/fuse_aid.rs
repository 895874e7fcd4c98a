//! The external aid end to end: `orient simulate --scenario vehicle --gps-rate 5` writes a raw
//! log with GPS-like velocity fixes (a 30 s coordinated turn at 0.3 g), `orient fuse` with the
//! true calibration uses them, and the tilt stays right. Without them (`--no-aid`) an AHRS
//! tilts towards the apparent gravity; the EKF's accelerometer consistency weighting (the
//! strapdown low-passes disagree while the centripetal acceleration turns with the vehicle)
//! now holds the tilt on the gyro through this 30 s turn too, but not through turns that
//! outlast the gyro's accuracy: the aid must never be worse than that.

mod fuse_support;

use fuse_support::{errors, ok, orient};

#[test]
fn velocity_fixes_keep_the_tilt_in_a_long_turn() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(&orient(
        &[
            "simulate",
            "--scenario",
            "vehicle",
            "--seed",
            "3",
            "--gps-rate",
            "5",
            "-o",
            "veh.csv",
            "--cal-out",
            "veh.toml",
        ],
        d,
    ));
    let aided = ok(&orient(
        &["fuse", "veh.csv", "-o", "a.csv", "--cal", "veh.toml"],
        d,
    ));
    assert!(
        aided.contains("external aid: 354 velocity fixes"),
        "{aided}"
    );
    let unaided = ok(&orient(
        &[
            "fuse", "veh.csv", "-o", "u.csv", "--cal", "veh.toml", "--no-aid",
        ],
        d,
    ));
    let (ea, eu) = (errors(&aided), errors(&unaided));
    println!(
        "vehicle, 30 s turn at 0.3 g: aided {ea:?}, unaided {eu:?} (total, heading, inclination RMSE °)"
    );
    assert!(ea[2] < 1.5 && ea[0] < 3.0, "aided {ea:?}");
    assert!(ea[2] <= eu[2] + 0.3, "aided {ea:?} unaided {eu:?}");
    // 6D: the aid needs the heading and is ignored, with a note.
    let out = orient(
        &[
            "fuse", "veh.csv", "-o", "n.csv", "--cal", "veh.toml", "--no-mag",
        ],
        d,
    );
    ok(&out);
    assert!(
        String::from_utf8_lossy(&out.stderr)
            .contains("velocity columns are ignored without the magnetometer")
    );
}

#[test]
fn a_bad_velocity_field_names_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut text = String::from(
        "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,vel_n_m_s,vel_e_m_s,vel_d_m_s\n",
    );
    for k in 0..50 {
        let v = if k == 30 { "fast" } else { "1.0" };
        text.push_str(&format!(
            "{},0,0,0,0,0,-9.8,20,0,45,{v},0,0\n",
            k as f64 * 0.01
        ));
    }
    std::fs::write(d.join("bad.csv"), text).unwrap();
    let out = orient(&["fuse", "bad.csv", "-o", "o.csv"], d);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.csv") && err.contains("line 32") && err.contains("vel_n_m_s"),
        "{err}"
    );
    assert!(!d.join("o.csv").exists(), "no partial output file");
}
