//! Robot recordings through `LogReader::open`, on fixtures written by independent writers
//! (the Python `mcap`/`mcap-ros2-support` and `rosbags` packages: `tests/bags/make_fixtures.py`)
//! from the bundled BROAD excerpt: the same samples as the CSV rows, the magnetometer merged
//! by stamp, topic choice, and located errors for bad bags.

use orient_io::bag::{BagFormat, detect};
use orient_io::log::{LogError, LogReader, ReadOptions, Record};
use std::path::{Path, PathBuf};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/bags")
        .join(name)
}

fn excerpt(n: usize) -> Vec<Record> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/broad_excerpt/01_undisturbed_slow_rotation_A_25-85s.csv");
    LogReader::open(p, &ReadOptions::default())
        .unwrap()
        .take(n)
        .map(Result::unwrap)
        .collect()
}

fn read(name: &str, opts: &ReadOptions) -> Result<Vec<Record>, LogError> {
    LogReader::open(fixture(name), opts)?.collect()
}

fn err(name: &str, opts: &ReadOptions) -> String {
    match LogReader::open(fixture(name), opts).and_then(|mut r| r.read_all()) {
        Ok(_) => panic!("{name}: no error"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn mcap_rows_are_the_csv_rows() {
    let csv = excerpt(1500);
    let r = LogReader::open(fixture("broad01_head.mcap"), &ReadOptions::default()).unwrap();
    let b = r.bag().unwrap();
    assert_eq!(b.format, BagFormat::Mcap);
    assert_eq!(b.imu, "/imu/data_raw");
    assert_eq!(b.mag.as_deref(), Some("/imu/mag"));
    assert!(b.all.iter().any(|t| t.name == "/chatter"), "{:?}", b.all);
    assert_eq!(r.header()[1], "gyr_x_rad_s");
    let rows: Vec<Record> = r.map(Result::unwrap).collect();
    assert_eq!(rows.len(), csv.len());
    for (i, (m, c)) in rows.iter().zip(&csv).enumerate() {
        assert_eq!(m.line, i as u64 + 1, "the line is the message number");
        assert_eq!(
            m.sample.t_s, c.sample.t_s,
            "row {i}: the stamp's seconds as the CSV's"
        );
        assert_eq!(m.sample.gyr, c.sample.gyr, "row {i}");
        assert_eq!(m.sample.acc, c.sample.acc, "row {i}");
        let (mm, cm) = (m.sample.mag.unwrap(), c.sample.mag.unwrap());
        assert!((mm - cm).norm() < 1e-9 * cm.norm(), "row {i}: tesla → µT");
        assert_eq!(m.sample.temp_c, None);
    }
}

#[test]
fn lower_rate_magnetometer_and_temperature_merge_by_stamp() {
    let csv = excerpt(300);
    let rows = read("lowrate_mag.mcap", &ReadOptions::default()).unwrap();
    assert_eq!(rows.len(), 300);
    for (i, r) in rows.iter().enumerate() {
        // Every 4th row's magnetometer, stamped 1 ms before the row, lands on that row.
        match r.sample.mag {
            Some(m) => {
                assert_eq!(i % 4, 0, "row {i}");
                assert!((m - csv[i].sample.mag.unwrap()).norm() < 1e-9);
            }
            None => assert_ne!(i % 4, 0, "row {i}"),
        }
        assert_eq!(r.sample.temp_c.is_some(), i % 10 == 0, "row {i}");
    }
    assert_eq!(rows[10].sample.temp_c, Some(25.01));
}

#[test]
fn topics_are_chosen_or_the_choice_is_asked_for() {
    let e = err("two_imus.mcap", &ReadOptions::default());
    assert!(
        e.contains("2 topics of type sensor_msgs/msg/Imu")
            && e.contains("--imu-topic")
            && e.contains("/imu2/data_raw"),
        "{e}"
    );
    let opts = ReadOptions {
        imu_topic: Some("/imu2/data_raw".into()),
        ..ReadOptions::default()
    };
    let r = LogReader::open(fixture("two_imus.mcap"), &opts).unwrap();
    assert_eq!(r.bag().unwrap().imu, "/imu2/data_raw");
    assert!(
        r.columns().mag.is_none(),
        "no magnetometer topic: no mag columns"
    );
    let missing = ReadOptions {
        mag_topic: Some("/mag".into()),
        ..ReadOptions::default()
    };
    let e = err("broad01_head.mcap", &missing);
    assert!(
        e.contains("--mag-topic /mag: no such topic")
            && e.contains("/imu/mag (sensor_msgs/msg/MagneticField)"),
        "{e}"
    );
}

#[test]
fn bad_bags_give_located_errors() {
    let e = err("wrong_type.mcap", &ReadOptions::default());
    assert!(
        e.contains("no sensor_msgs/msg/Imu topic")
            && e.contains("/imu/data_raw (sensor_msgs/msg/MagneticField)"),
        "{e}"
    );
    let opts = ReadOptions {
        imu_topic: Some("/imu/data_raw".into()),
        ..ReadOptions::default()
    };
    let e = err("wrong_type.mcap", &opts);
    assert!(
        e.contains("has type sensor_msgs/msg/MagneticField, not sensor_msgs/msg/Imu"),
        "{e}"
    );
    let e = err("nonmonotonic.mcap", &ReadOptions::default());
    assert!(
        e.contains("message 60 on /imu/data_raw")
            && e.contains("does not increase")
            && e.contains("(message 59:"),
        "{e}"
    );
    let e = err("bad_payload.mcap", &ReadOptions::default());
    assert!(
        e.contains("message 5 on /imu/data_raw")
            && e.contains("does not decode as sensor_msgs/msg/Imu"),
        "{e}"
    );
    // Truncated: the file cut in the middle of its data.
    let dir = tempfile::tempdir().unwrap();
    let bytes = std::fs::read(fixture("broad01_head.mcap")).unwrap();
    for cut in [bytes.len() / 2, bytes.len() - 10, 20] {
        let p = dir.path().join("cut.mcap");
        std::fs::write(&p, &bytes[..cut]).unwrap();
        let e = match LogReader::open(&p, &ReadOptions::default()).and_then(|mut r| r.read_all()) {
            Ok(_) => panic!("cut at {cut}: no error"),
            Err(e) => e.to_string(),
        };
        assert!(
            e.contains("cut.mcap") && (e.contains("truncated") || e.contains("not an MCAP file")),
            "cut at {cut}: {e}"
        );
    }
    // Not a bag at all, but named .mcap.
    let p = dir.path().join("text.mcap");
    std::fs::write(&p, "t_s,gyr_x\n").unwrap();
    assert_eq!(detect(&p), Some(BagFormat::Mcap));
    let e = LogReader::open(&p, &ReadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("not an MCAP file"), "{e}");
}

#[test]
fn detection_by_content_and_extension() {
    assert_eq!(detect(&fixture("broad01_head.mcap")), Some(BagFormat::Mcap));
    assert_eq!(
        detect(&fixture("broad01_head.db3")),
        Some(BagFormat::Sqlite)
    );
    assert_eq!(detect(&fixture("broad01_head.bag")), Some(BagFormat::Ros1));
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("renamed.csv");
    std::fs::copy(fixture("broad01_head.mcap"), &p).unwrap();
    assert_eq!(
        detect(&p),
        Some(BagFormat::Mcap),
        "by content whatever the name"
    );
    assert_eq!(detect(&fixture("make_fixtures.py")), None);
}

#[test]
fn sqlite3_and_ros1_bags_by_rosbags_read_as_the_csv() {
    let csv = excerpt(300);
    for name in ["broad01_head.db3", "broad01_head.bag"] {
        let r = LogReader::open(fixture(name), &ReadOptions::default()).unwrap();
        assert_eq!(r.bag().unwrap().imu, "/imu/data_raw", "{name}");
        let rows: Vec<Record> = r.map(Result::unwrap).collect();
        assert_eq!(rows.len(), 300, "{name}");
        for (i, (m, c)) in rows.iter().zip(&csv).enumerate() {
            assert!((m.sample.t_s - c.sample.t_s).abs() < 1e-9, "{name} row {i}");
            assert_eq!(m.sample.gyr, c.sample.gyr, "{name} row {i}");
            assert_eq!(m.sample.acc, c.sample.acc, "{name} row {i}");
            // The magnetometer on every 2nd row.
            match m.sample.mag {
                Some(v) => {
                    assert_eq!(i % 2, 0, "{name} row {i}");
                    assert!((v - c.sample.mag.unwrap()).norm() < 1e-9);
                }
                None => assert_eq!(i % 2, 1, "{name} row {i}"),
            }
        }
    }
    // A truncated ROS 1 bag and a damaged sqlite file are located errors.
    let dir = tempfile::tempdir().unwrap();
    let bytes = std::fs::read(fixture("broad01_head.bag")).unwrap();
    let p = dir.path().join("cut.bag");
    std::fs::write(&p, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let e = LogReader::open(&p, &ReadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("cut.bag: record at byte") && e.contains("truncated"),
        "{e}"
    );
    let bytes = std::fs::read(fixture("broad01_head.db3")).unwrap();
    let p = dir.path().join("cut.db3");
    std::fs::write(&p, &bytes[..4096]).unwrap();
    let e = LogReader::open(&p, &ReadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("cut.db3") && e.contains("sqlite3"), "{e}");
}

/// Reading speed, MCAP against CSV, on files named by `ORIENT_SPEED_CSV` and
/// `ORIENT_SPEED_MCAP` (e.g. a BROAD trial and its MCAP from `make_fixtures.py --full`);
/// without them it says so and passes. Run it optimized: `cargo test --workspace --test
/// bag_reader read_speed -- --nocapture`.
#[test]
fn read_speed_mcap_against_csv() {
    let (Ok(csv), Ok(bag)) = (
        std::env::var("ORIENT_SPEED_CSV"),
        std::env::var("ORIENT_SPEED_MCAP"),
    ) else {
        println!("read speed: set ORIENT_SPEED_CSV and ORIENT_SPEED_MCAP to measure");
        return;
    };
    for path in [csv, bag] {
        // The best of three runs.
        let mut best = f64::INFINITY;
        let mut rows = 0;
        for _ in 0..3 {
            let t = std::time::Instant::now();
            rows = LogReader::open(&path, &ReadOptions::default())
                .unwrap()
                .map(Result::unwrap)
                .count();
            best = best.min(t.elapsed().as_secs_f64());
        }
        println!(
            "read speed: {path}: {rows} rows in {best:.3} s = {:.0} rows/s",
            rows as f64 / best
        );
    }
}

#[test]
fn a_rosbag2_folder_reads_as_its_bag_file() {
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("run_2026");
    std::fs::create_dir(&bag).unwrap();
    std::fs::write(
        bag.join("metadata.yaml"),
        "rosbag2_bagfile_information: {}\n",
    )
    .unwrap();
    std::fs::copy(fixture("lowrate_mag.mcap"), bag.join("run_2026_0.mcap")).unwrap();
    assert_eq!(detect(&bag), Some(BagFormat::Mcap));
    assert_eq!(
        LogReader::open(&bag, &ReadOptions::default())
            .unwrap()
            .count(),
        300
    );
    std::fs::copy(fixture("lowrate_mag.mcap"), bag.join("run_2026_1.mcap")).unwrap();
    let e = LogReader::open(&bag, &ReadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("split into 2 files") && e.contains("run_2026_1.mcap"),
        "{e}"
    );
}

/// Damaged bags are errors, never panics: the fixtures cut at and flipped at 150 pseudo-random
/// places each (a fixed linear congruential sequence).
#[test]
fn damaged_bags_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    let mut x: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = |n: usize| {
        x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
        ((x >> 33) as usize) % n.max(1)
    };
    for name in [
        "lowrate_mag.mcap",
        "nonmonotonic.mcap",
        "broad01_head.bag",
        "broad01_head.db3",
    ] {
        let bytes = std::fs::read(fixture(name)).unwrap();
        let ext = name.rsplit('.').next().unwrap();
        let p = dir.path().join(format!("damaged.{ext}"));
        let mut errors = 0;
        for k in 0..300 {
            let mut b = bytes.clone();
            if k % 2 == 0 {
                b.truncate(next(bytes.len()));
            } else {
                for _ in 0..4 {
                    let i = next(b.len());
                    b[i] ^= 1 << next(8);
                }
            }
            std::fs::write(&p, &b).unwrap();
            if LogReader::open(&p, &ReadOptions::default())
                .and_then(|mut r| r.read_all())
                .is_err()
            {
                errors += 1;
            }
        }
        println!("{name}: {errors} of 300 damaged copies refused, none panicked");
        assert!(errors > 100, "{name}: {errors}");
    }
}
