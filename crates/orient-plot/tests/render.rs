//! Every plot renders to PNG and SVG; bad paths, bad extensions and degenerate input give
//! errors, never panics or partial files.
//!
//! Set `ORIENT_PLOT_KEEP=<dir>` to also keep full-size copies of the images for inspection.

use nalgebra::{Matrix3, Vector3};
use orient_core::models::ThermalPoly;
use orient_plot::*;
use std::path::Path;

/// Deterministic pseudo-noise in [-1, 1] (a hash of k; no RNG dependency needed).
fn noise(k: usize) -> f64 {
    let x = (k as f64 * 12.9898 + 78.233).sin() * 43_758.545_3;
    2.0 * (x - x.floor()) - 1.0
}

/// `n` directions spread evenly over the sphere (Fibonacci lattice).
fn fibonacci(n: usize) -> Vec<Vector3<f64>> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|k| {
            let z = 1.0 - 2.0 * (k as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let a = golden * k as f64;
            Vector3::new(r * a.cos(), r * a.sin(), z)
        })
        .collect()
}

fn mag_plot() -> MagCalibrationPlot {
    let field = 50.0;
    let hard = Vector3::new(12.0, -7.0, 20.0);
    let soft = Matrix3::new(1.15, 0.08, -0.03, 0.08, 0.92, 0.05, -0.03, 0.05, 1.05);
    let inv = soft.try_inverse().unwrap();
    let raw: Vec<Vector3<f64>> = fibonacci(400)
        .iter()
        .enumerate()
        .map(|(k, u)| {
            inv * (u * field) + hard + Vector3::new(noise(k), noise(k + 1), noise(k + 2)) * 0.4
        })
        .collect();
    let corrected = raw.iter().map(|b| soft * (b - hard)).collect();
    let mut p = MagCalibrationPlot::new(raw, corrected);
    p.fit = Some(Ellipsoid::from_soft_iron(hard, soft, field).unwrap());
    p.field = Some(field);
    p
}

fn coverage_plot() -> CoverageSpherePlot {
    // Six-position poses plus a partial sweep of the upper hemisphere.
    let mut d = vec![
        Vector3::x(),
        -Vector3::x(),
        Vector3::y(),
        -Vector3::y(),
        Vector3::z(),
        -Vector3::z(),
    ];
    d.extend(
        fibonacci(300)
            .into_iter()
            .filter(|u| u.z > 0.2 && u.x > -0.3),
    );
    CoverageSpherePlot::new(d)
}

fn allan_plot() -> AllanDeviationPlot {
    let (n, b, k) = (2.0e-3, 4.0e-4, 3.0e-5);
    let total_s = 3600.0;
    let curves = ["x", "y", "z"]
        .iter()
        .enumerate()
        .map(|(a, &label)| {
            let s = 1.0 + 0.3 * a as f64;
            let tau: Vec<f64> = (0..40)
                .map(|i| 0.01 * 10f64.powf(i as f64 * 0.125))
                .collect();
            let adev = tau
                .iter()
                .map(|&t| {
                    ((n * s).powi(2) / t + (0.664 * b * s).powi(2) + (k * s).powi(2) * t / 3.0)
                        .sqrt()
                })
                .collect();
            let clusters = tau.iter().map(|t| (total_s / t).floor()).collect();
            AllanCurve {
                label: label.into(),
                tau_s: tau,
                adev,
                clusters,
                fit: AllanNoiseFit {
                    white_noise: Some(n * s),
                    bias_instability: Some(b * s),
                    rate_random_walk: Some(k * s),
                },
            }
        })
        .collect();
    AllanDeviationPlot {
        title: "Gyro Allan deviation".into(),
        unit: "rad/s".into(),
        curves,
    }
}

fn bias_plot() -> BiasTemperaturePlot {
    let axes = ["x", "y", "z"]
        .iter()
        .enumerate()
        .map(|(a, &label)| {
            let coeffs = [
                0.01 * (a as f64 - 1.0),
                1.5e-3,
                -2.0e-5 * (a as f64 + 1.0),
                1.0e-6,
            ];
            let poly = ThermalPoly::new(&coeffs, 25.0, 10.0, 45.0).unwrap();
            let samples = (0..500)
                .map(|i| {
                    let t = 5.0 + 45.0 * i as f64 / 499.0;
                    let dt = t - 25.0;
                    let v =
                        coeffs[0] + coeffs[1] * dt + coeffs[2] * dt * dt + coeffs[3] * dt.powi(3);
                    (t, v + 2e-3 * noise(i + 100 * a))
                })
                .collect();
            ThermalAxis {
                label: label.into(),
                samples,
                fit: Some(poly),
            }
        })
        .collect();
    BiasTemperaturePlot {
        title: "Gyro bias vs temperature".into(),
        y_label: "bias [°/s]".into(),
        axes,
        calibrated_range_c: None,
        max_points_per_axis: 300,
    }
}

fn residual_plot() -> PoseResidualPlot {
    let n = 12;
    PoseResidualPlot {
        title: "Accelerometer calibration residuals".into(),
        y_label: "|g| residual [mg]".into(),
        pose_labels: (1..=n).map(|k| format!("P{k}")).collect(),
        series: vec![
            ResidualSeries {
                name: "before".into(),
                values: (0..n).map(|k| 25.0 * noise(k)).collect(),
            },
            ResidualSeries {
                name: "after".into(),
                values: (0..n).map(|k| 1.5 * noise(k + 50)).collect(),
            },
        ],
        threshold: Some(5.0),
    }
}

fn error_plot() -> OrientationErrorPlot {
    let t: Vec<f64> = (0..800).map(|k| k as f64 * 0.1).collect();
    let trace = |name: &str, scale: f64, seed: usize| {
        let moving = |x: f64| (20.0..35.0).contains(&x) || (50.0..65.0).contains(&x);
        let inc: Vec<f64> = t
            .iter()
            .enumerate()
            .map(|(k, &x)| {
                scale * (0.5 + 0.2 * noise(k + seed) + if moving(x) { 1.5 } else { 0.0 })
            })
            .collect();
        let head: Vec<f64> = t
            .iter()
            .enumerate()
            .map(|(k, &x)| scale * (0.02 * x + 0.3 * noise(k + seed + 7)))
            .collect();
        let total = inc
            .iter()
            .zip(&head)
            .map(|(a, b)| (a * a + b * b).sqrt())
            .collect();
        ErrorTrace {
            filter: name.into(),
            time_s: t.clone(),
            total_deg: total,
            heading_deg: head,
            inclination_deg: inc,
            rms_deg: None,
        }
    };
    OrientationErrorPlot {
        title: "Trial 07 orientation error".into(),
        traces: vec![trace("EKF", 1.0, 0), trace("complementary", 1.6, 1000)],
        movement: vec![
            TimeInterval {
                start_s: 20.0,
                end_s: 35.0,
            },
            TimeInterval {
                start_s: 50.0,
                end_s: 65.0,
            },
        ],
    }
}

fn euler_plot() -> TimeSeriesPlot {
    let t: Vec<f64> = (0..500).map(|k| k as f64 * 0.02).collect();
    let f = |a: f64, w: f64| t.iter().map(|x| a * (w * x).sin()).collect::<Vec<_>>();
    TimeSeriesPlot::single(
        "Fused log: Euler angles",
        "angle [°]",
        vec![
            Series::new("roll", t.clone(), f(30.0, 1.0)),
            Series::new("pitch", t.clone(), f(15.0, 0.5)),
            Series::new("yaw", t.clone(), f(90.0, 0.2)),
        ],
    )
}

/// Width and height from a PNG's IHDR chunk, after checking the signature.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    (w, h)
}

/// Renders `fig` as PNG and SVG into a temp dir and checks both files.
fn check<F: Figure>(fig: &F, name: &str, expect_text: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let size = (640, 480);
    let png = dir.path().join(format!("{name}.png"));
    let svg = dir.path().join(format!("{name}.SVG"));
    save_with_size(fig, &png, size).unwrap();
    save_with_size(fig, &svg, size).unwrap();
    let bytes = std::fs::read(&png).unwrap();
    assert!(bytes.len() > 5_000, "{name}.png only {} bytes", bytes.len());
    assert_eq!(png_size(&bytes), size);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.len() > 5_000, "{name}.svg only {} bytes", text.len());
    assert!(text.starts_with("<svg"), "{name}: not an SVG document");
    for t in expect_text {
        assert!(text.contains(t), "{name}.svg lacks {t:?}");
    }
    // Nothing but the two images is left behind (no temporary files).
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    if let Ok(keep) = std::env::var("ORIENT_PLOT_KEEP") {
        let keep = Path::new(&keep);
        save(fig, keep.join(format!("{name}.png"))).unwrap();
        save(fig, keep.join(format!("{name}.svg"))).unwrap();
    }
}

#[test]
fn mag_calibration_renders() {
    check(
        &mag_plot(),
        "mag",
        &[
            "Magnetometer calibration",
            "XY projection",
            "ZX projection",
            "target F = 50.0 µT",
            "X [µT]",
        ],
    );
}

#[test]
fn coverage_renders() {
    check(
        &coverage_plot(),
        "coverage",
        &["Orientation coverage", "Upper hemisphere", "+X"],
    );
}

#[test]
fn allan_renders() {
    check(
        &allan_plot(),
        "allan",
        &[
            "Gyro Allan deviation",
            "cluster time τ [s]",
            "N (−1/2) = 0.00200 rad/s·√s",
            "B (0)",
            "K (+1/2)",
        ],
    );
}

#[test]
fn bias_temperature_renders() {
    check(
        &bias_plot(),
        "bias_temp",
        &[
            "Gyro bias vs temperature",
            "calibrated 10.0 … 45.0 °C",
            "temperature [°C]",
            "x samples (500)",
        ],
    );
}

#[test]
fn pose_residuals_render() {
    check(
        &residual_plot(),
        "residuals",
        &[
            "Accelerometer calibration residuals",
            "P12",
            "before (RMS",
            "threshold ±5.00",
        ],
    );
}

#[test]
fn orientation_error_renders() {
    check(
        &error_plot(),
        "orientation_error",
        &[
            "Trial 07 orientation error",
            "heading error [°]",
            "inclination error [°]",
            "EKF (RMS",
            "movement",
        ],
    );
}

#[test]
fn time_series_renders() {
    check(
        &euler_plot(),
        "euler",
        &["Fused log: Euler angles", "roll", "yaw", "time [s]"],
    );
}

#[test]
fn bad_extension_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["plot.jpg", "plot", "plot.png.txt"] {
        let err = save(&euler_plot(), dir.path().join(name)).unwrap_err();
        assert!(
            matches!(err, PlotError::UnsupportedExtension { .. }),
            "{name}: {err}"
        );
        assert!(err.to_string().contains(".png or .svg"));
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn unwritable_path_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no/such/dir/plot.png");
    let err = save(&euler_plot(), &missing).unwrap_err();
    assert!(matches!(err, PlotError::Io { .. }), "{err}");
    assert!(err.to_string().contains("plot.png"));
    // A directory named like an image is not overwritten.
    let as_dir = dir.path().join("d.svg");
    std::fs::create_dir(&as_dir).unwrap();
    assert!(matches!(
        save(&euler_plot(), &as_dir).unwrap_err(),
        PlotError::Io { .. }
    ));
}

#[test]
fn failed_render_leaves_existing_file_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("keep.png");
    std::fs::write(&path, b"old").unwrap();
    let empty = TimeSeriesPlot::single("empty", "v", vec![]);
    assert!(matches!(
        save(&empty, &path).unwrap_err(),
        PlotError::InvalidInput(_)
    ));
    assert_eq!(std::fs::read(&path).unwrap(), b"old");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn bad_size_is_an_error() {
    assert!(matches!(
        render_png(&euler_plot(), (10, 10)),
        Err(PlotError::InvalidSize { .. })
    ));
}

#[test]
fn degenerate_inputs_error_or_plot_without_panic() {
    let size = (320, 240);
    let nan = f64::NAN;
    // Empty / all-NaN data: errors.
    assert!(render_png(&MagCalibrationPlot::new(vec![], vec![]), size).is_err());
    let all_nan = MagCalibrationPlot::new(vec![Vector3::new(nan, 0.0, 0.0)], vec![]);
    assert!(render_svg(&all_nan, size).is_err());
    let ts = TimeSeriesPlot::single(
        "t",
        "v",
        vec![Series::new("a", vec![0.0, 1.0], vec![nan, nan])],
    );
    assert!(render_svg(&ts, size).is_err());
    let mismatched =
        TimeSeriesPlot::single("t", "v", vec![Series::new("a", vec![0.0, 1.0], vec![1.0])]);
    assert!(matches!(
        render_svg(&mismatched, size),
        Err(PlotError::InvalidInput(_))
    ));
    let allan = AllanDeviationPlot {
        title: "a".into(),
        unit: "u".into(),
        curves: vec![AllanCurve {
            label: "x".into(),
            tau_s: vec![0.0, -1.0],
            adev: vec![1.0, 1.0],
            clusters: vec![],
            fit: AllanNoiseFit::default(),
        }],
    };
    assert!(render_png(&allan, size).is_err());
    assert!(
        render_png(&CoverageSpherePlot::new(vec![]), size).is_ok(),
        "empty coverage is an empty sphere"
    );
    let residuals = PoseResidualPlot {
        title: "r".into(),
        y_label: "v".into(),
        pose_labels: vec!["a".into()],
        series: vec![ResidualSeries {
            name: "s".into(),
            values: vec![nan],
        }],
        threshold: None,
    };
    assert!(render_png(&residuals, size).is_err());
    assert!(
        render_png(
            &OrientationErrorPlot {
                title: "e".into(),
                traces: vec![],
                movement: vec![]
            },
            size
        )
        .is_err()
    );
    let bias = BiasTemperaturePlot {
        title: "b".into(),
        y_label: "v".into(),
        axes: vec![],
        calibrated_range_c: None,
        max_points_per_axis: 0,
    };
    assert!(render_png(&bias, size).is_err());
    assert!(Ellipsoid::from_quadric(Vector3::zeros(), -Matrix3::identity()).is_err());
    assert!(Ellipsoid::from_soft_iron(Vector3::zeros(), Matrix3::identity(), 0.0).is_err());

    // Partly-NaN or constant data: plots.
    let mut mag = mag_plot();
    mag.raw.push(Vector3::new(nan, 1.0, 2.0));
    mag.corrected = vec![];
    assert!(render_png(&mag, size).is_ok());
    let ts = TimeSeriesPlot::single(
        "t",
        "v",
        vec![
            Series::new("a", vec![0.0, 1.0, 2.0, 3.0], vec![1.0, nan, 1.0, 1.0]),
            Series::new("b", vec![], vec![]),
        ],
    );
    assert!(render_svg(&ts, size).is_ok());
    let single_point =
        TimeSeriesPlot::single("t", "v", vec![Series::new("a", vec![5.0], vec![2.0])]);
    assert!(render_png(&single_point, size).is_ok());
    let mut bias = bias_plot();
    bias.axes[0].samples.clear();
    bias.axes[1].fit = None;
    bias.axes[2].samples.push((nan, 1.0));
    assert!(render_png(&bias, size).is_ok());
}
