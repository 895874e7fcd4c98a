//! Shared helpers of the integration tests: locating ../shared/data and reading its CSV files.
#![allow(dead_code)]

pub mod synth;

use nalgebra::Vector3;
use std::path::PathBuf;

/// `<repo>/../shared/data/<name>`, or `None` (after printing a skip notice) when absent.
pub fn shared_data(name: &str) -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data")
        .join(name);
    if p.exists() {
        Some(p)
    } else {
        println!("skipping: {} not found", p.display());
        None
    }
}

/// Reads a numeric CSV after `skip` leading lines and a header line; returns the rows.
pub fn read_numeric_csv(path: &std::path::Path, skip: usize) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).expect("readable data file");
    text.lines()
        .skip(skip + 1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            l.split(',')
                .map(|v| v.trim().parse::<f64>().expect("numeric field"))
                .collect()
        })
        .collect()
}

/// Columns `c0..c0+3` of the rows as vectors.
pub fn vec3s(rows: &[Vec<f64>], c0: usize) -> Vec<Vector3<f64>> {
    rows.iter()
        .map(|r| Vector3::new(r[c0], r[c0 + 1], r[c0 + 2]))
        .collect()
}

/// Mean and maximum.
pub fn mean_max(v: &[f64]) -> (f64, f64) {
    (
        v.iter().sum::<f64>() / v.len() as f64,
        v.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
    )
}

/// A recording in memory: time stamps (s), accelerometer and gyro rows, sampling rate (Hz).
pub struct Recording {
    pub t: Vec<f64>,
    pub acc: Vec<Vector3<f64>>,
    pub gyr: Vec<Vector3<f64>>,
    pub rate: f64,
}

/// The imu_tk Xsens session (`t, acc xyz, gyr xyz` in raw counts, time stamps in s).
pub fn xsens_session(dir: &std::path::Path) -> Recording {
    let rows = read_numeric_csv(&dir.join("xsens_imu.csv"), 0);
    let t: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    let rate = (t.len() - 1) as f64 / (t[t.len() - 1] - t[0]);
    Recording {
        acc: vec3s(&rows, 1),
        gyr: vec3s(&rows, 4),
        t,
        rate,
    }
}

/// The 10-pose MPU-6050 session (`acc xyz, gyr xyz` at 100 Hz, no time column).
pub fn mpu6050_session(dir: &std::path::Path) -> Recording {
    let rows = read_numeric_csv(&dir.join("multipose_calibration.csv"), 4);
    let rate = 100.0;
    Recording {
        t: (0..rows.len()).map(|i| i as f64 / rate).collect(),
        acc: vec3s(&rows, 0),
        gyr: vec3s(&rows, 3),
        rate,
    }
}
