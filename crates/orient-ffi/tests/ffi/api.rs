//! The C API called from Rust: results equal to the Rust crates', and error codes (not
//! crashes) for every misuse the interface can detect.

use core::ffi::c_void;
use orient_core::filter::OrientationFilter;
use orient_core::models::ImuModel;
use orient_core::{ImuSample, Vector3};
use orient_ffi::OrientStatus as S;
use orient_ffi::calibration::*;
use orient_ffi::decoder::*;
use orient_ffi::ekf::*;
use orient_ffi::*;
use orient_filters::ekf::{Ekf, EkfSettings};
use orient_io::log::{LogReader, ReadOptions};

/// Memory aligned to 16 bytes (more than any object needs: checked below).
fn buffer(bytes: usize) -> Vec<u128> {
    vec![0; bytes.div_ceil(16) + 1]
}

fn bundled_log() -> Vec<ImuSample<f64>> {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/broad_excerpt/01_undisturbed_slow_rotation_A_25-85s.csv"
    );
    LogReader::open(p, &ReadOptions::default())
        .unwrap()
        .take(3000)
        .map(|r| r.unwrap().sample)
        .collect()
}

fn default_settings(frame: u32) -> OrientEkfSettings {
    let mut s = std::mem::MaybeUninit::uninit();
    assert_eq!(
        unsafe { orient_ekf_settings_default(frame, s.as_mut_ptr()) },
        S::Ok
    );
    unsafe { s.assume_init() }
}

#[test]
fn sizes_and_alignments_fit_a_16_byte_buffer() {
    for a in [
        orient_ekf_f64_align(),
        orient_ekf_f32_align(),
        orient_calibration_align(),
        orient_decoder_align(),
    ] {
        assert!(a <= 16 && a.is_power_of_two(), "{a}");
    }
    assert!(orient_ekf_f32_size() < orient_ekf_f64_size());
    assert!(orient_ekf_f64_size() <= ORIENT_EKF_F64_MEM_MAX);
    assert!(orient_ekf_f32_size() <= ORIENT_EKF_F32_MEM_MAX);
    assert!(orient_ekf_f64_align() <= ORIENT_MEM_ALIGN);
    println!(
        "sizes: ekf f64 {} B, ekf f32 {} B, calibration {} B, decoder {} B",
        orient_ekf_f64_size(),
        orient_ekf_f32_size(),
        orient_calibration_size(),
        orient_decoder_size()
    );
}

#[test]
fn settings_round_trip_and_validation() {
    let c = default_settings(ORIENT_FRAME_ENU);
    // (Debug text, because the NaN of mag_delay_s is unequal to itself.)
    assert_eq!(
        format!("{:?}", c.to_settings().unwrap()),
        format!(
            "{:?}",
            EkfSettings::with_frame(orient_core::frame::EarthFrame::Enu)
        )
    );
    assert!(c.mag_delay_s.is_nan(), "NaN: estimated online");
    let known = OrientEkfSettings {
        gyro_scale_known: [0.01, -0.02, 0.0],
        ..c
    };
    assert_eq!(
        known.to_settings().unwrap().gyro_scale_known,
        [0.01, -0.02, 0.0]
    );
    assert_eq!(
        OrientEkfSettings::from(&known.to_settings().unwrap()).gyro_scale_known,
        known.gyro_scale_known
    );
    let mut out = std::mem::MaybeUninit::uninit();
    assert_eq!(
        unsafe { orient_ekf_settings_default(7, out.as_mut_ptr()) },
        S::ErrInvalidArgument
    );
    assert_eq!(
        unsafe { orient_ekf_settings_default(0, std::ptr::null_mut()) },
        S::ErrNull
    );
    let mut mem = buffer(orient_ekf_f64_size());
    let m = mem.as_mut_ptr().cast::<c_void>();
    let len = orient_ekf_f64_size();
    for bad in [
        OrientEkfSettings { frame: 3, ..c },
        OrientEkfSettings {
            acc_lpf_order: 0,
            ..c
        },
        OrientEkfSettings {
            gyro_noise_dps_rt_hz: f64::NAN,
            ..c
        },
        OrientEkfSettings {
            gyro_scale_known: [0.0, f64::NAN, 0.0],
            ..c
        },
    ] {
        assert_eq!(
            unsafe { orient_ekf_f64_init(m, len, &bad) },
            S::ErrInvalidArgument
        );
    }
}

#[test]
fn memory_misuse_is_an_error_code() {
    let s = default_settings(ORIENT_FRAME_NED);
    let len = orient_ekf_f64_size();
    let mut mem = buffer(len);
    let m = mem.as_mut_ptr().cast::<c_void>();
    unsafe {
        assert_eq!(
            orient_ekf_f64_init(std::ptr::null_mut(), len, &s),
            S::ErrNull
        );
        assert_eq!(orient_ekf_f64_init(m, len, std::ptr::null()), S::ErrNull);
        assert_eq!(orient_ekf_f64_init(m, len - 1, &s), S::ErrBufferTooSmall);
        assert_eq!(
            orient_ekf_f64_init(m.cast::<u8>().add(1).cast(), len, &s),
            S::ErrMisaligned
        );
        // Zeroed memory was never initialised.
        let x = OrientSampleF64::from_sample(&bundled_log()[0]);
        assert_eq!(
            orient_ekf_f64_update(m, &x, std::ptr::null_mut()),
            S::ErrNotInitialised
        );
        assert_eq!(orient_ekf_f64_init(m, len, &s), S::Ok);
        // An f64 filter is not an f32 one.
        let x32 = OrientSampleF32 {
            t_s: 0.0,
            gyr_rad_s: [0.0; 3],
            acc_m_s2: [0.0, 0.0, -9.8],
            mag_ut: [f32::NAN; 3],
            temp_c: f32::NAN,
        };
        assert_eq!(
            orient_ekf_f32_update(m, &x32, std::ptr::null_mut()),
            S::ErrNotInitialised
        );
        let mut e = std::mem::MaybeUninit::uninit();
        assert_eq!(
            orient_ekf_f64_estimate(m, ORIENT_FRAME_NED, e.as_mut_ptr()),
            S::NoEstimate
        );
        assert_eq!(
            orient_ekf_f64_update(m, std::ptr::null(), e.as_mut_ptr()),
            S::ErrNull
        );
        assert_eq!(orient_ekf_f64_update(m, &x, e.as_mut_ptr()), S::Ok);
        assert_eq!(
            orient_ekf_f64_estimate(m, 9, e.as_mut_ptr()),
            S::ErrInvalidArgument
        );
        assert_eq!(orient_ekf_f64_reset(m), S::Ok);
        assert_eq!(
            orient_ekf_f64_estimate(m, ORIENT_FRAME_NED, e.as_mut_ptr()),
            S::NoEstimate
        );
    }
}

/// Both precisions through the C API equal the Rust filter bit for bit, and the estimate in
/// another frame is the frame conversion of the quaternion.
fn same_as_rust<T: orient_core::Real>(
    init: unsafe extern "C" fn(*mut c_void, usize, *const OrientEkfSettings) -> S,
    update: unsafe extern "C" fn(*mut c_void, *const OrientSample<T>, *mut OrientEstimate<T>) -> S,
    estimate: unsafe extern "C" fn(*const c_void, u32, *mut OrientEstimate<T>) -> S,
    gyro_scale: unsafe extern "C" fn(*const c_void, *mut f64) -> S,
    size: usize,
) {
    // With a known gyro scale to start from (a previous run's estimate), as firmware would.
    let s = OrientEkfSettings {
        gyro_scale_known: [0.002, -0.001, 0.003],
        ..default_settings(ORIENT_FRAME_NED)
    };
    let mut mem = buffer(size);
    let m = mem.as_mut_ptr().cast::<c_void>();
    assert_eq!(unsafe { init(m, size, &s) }, S::Ok);
    let mut rust = Ekf::<T>::new(EkfSettings {
        gyro_scale_known: [0.002, -0.001, 0.003],
        ..EkfSettings::default()
    });
    let ned_to_enu = orient_core::frame::EarthFrame::Enu;
    for x in bundled_log() {
        let xt = ImuSample {
            t_s: x.t_s,
            gyr: x.gyr.map(|v| T::c(v)),
            acc: x.acc.map(|v| T::c(v)),
            mag: x.mag.map(|m| m.map(|v| T::c(v))),
            temp_c: None,
        };
        let mut e = std::mem::MaybeUninit::uninit();
        assert_eq!(
            unsafe { update(m, &OrientSample::from_sample(&xt), e.as_mut_ptr()) },
            S::Ok
        );
        let e = unsafe { e.assume_init() };
        let r = rust.update(&xt);
        assert_eq!(e, OrientEstimate::from_estimate(&r, r.frame));
        assert_eq!(e.flags & ORIENT_FLAG_INITIALISED, ORIENT_FLAG_INITIALISED);
        let mut enu = std::mem::MaybeUninit::uninit();
        assert_eq!(
            unsafe { estimate(m, ORIENT_FRAME_ENU, enu.as_mut_ptr()) },
            S::Ok
        );
        let enu = unsafe { enu.assume_init() };
        let q = ned_to_enu.convert(r.frame, &r.q);
        assert_eq!(enu.q_wxyz, orient_core::attitude::quat_to_wxyz(&q));
        assert_eq!(enu.frame, ORIENT_FRAME_ENU);
    }
    // The online gyro scale estimate, as the Rust filter's.
    let mut sc = [f64::NAN; 3];
    assert_eq!(unsafe { gyro_scale(m, sc.as_mut_ptr()) }, S::Ok);
    let want = rust.gyro_scale();
    assert_eq!(sc, [want.x.f64(), want.y.f64(), want.z.f64()]);
    assert!(
        sc.iter().any(|v| *v != 0.0),
        "the scale is estimated by default"
    );
    assert_eq!(unsafe { gyro_scale(m, std::ptr::null_mut()) }, S::ErrNull);
}

#[test]
fn f64_filter_equals_the_rust_filter() {
    same_as_rust::<f64>(
        orient_ekf_f64_init,
        orient_ekf_f64_update,
        orient_ekf_f64_estimate,
        orient_ekf_f64_gyro_scale,
        orient_ekf_f64_size(),
    );
}

#[test]
fn f32_filter_equals_the_rust_filter() {
    same_as_rust::<f32>(
        orient_ekf_f32_init,
        orient_ekf_f32_update,
        orient_ekf_f32_estimate,
        orient_ekf_f32_gyro_scale,
        orient_ekf_f32_size(),
    );
}

#[test]
fn calibration_applies_the_core_model() {
    let mut c = std::mem::MaybeUninit::uninit();
    assert_eq!(
        unsafe { orient_calibration_identity(c.as_mut_ptr()) },
        S::Ok
    );
    let mut c = unsafe { c.assume_init() };
    // A small misalignment, a scale and a bias on each sensor, iron on the magnetometer.
    for (k, s) in [&mut c.accel, &mut c.gyro, &mut c.mag]
        .into_iter()
        .enumerate()
    {
        s.misalignment[1] = 0.01 * (k as f64 + 1.0);
        s.sensitivity[0].coeffs[0] = 1.02;
        s.bias[2].coeffs[0] = 0.1 * (k as f64 + 1.0);
        s.bias[2].coeffs[1] = 0.001;
        s.bias[2].terms = 2;
        s.bias[2].t_min_c = -10.0;
        s.bias[2].t_max_c = 60.0;
    }
    c.gyro_g_sensitivity[4] = 1e-4;
    c.mag_hard_iron = [3.0, -2.0, 1.0];
    c.mag_soft_iron[0] = 1.05;
    let model: ImuModel<f64> = c.to_model().unwrap();
    assert_eq!(OrientCalibration::from(&model).to_model().unwrap(), model);

    let len = orient_calibration_size();
    let mut mem = buffer(len);
    let m = mem.as_mut_ptr().cast::<c_void>();
    assert_eq!(unsafe { orient_calibration_init(m, len, &c) }, S::Ok);
    let raw = ImuSample::new(
        1.5,
        Vector3::new(0.1, -0.2, 0.3),
        Vector3::new(0.2, 0.1, 9.7),
    )
    .with_mag(Vector3::new(20.0, 5.0, -40.0))
    .with_temp(31.0);
    let mut out = std::mem::MaybeUninit::uninit();
    assert_eq!(
        unsafe {
            orient_calibration_apply(m, &OrientSampleF64::from_sample(&raw), out.as_mut_ptr())
        },
        S::Ok
    );
    let out = unsafe { out.assume_init() };
    assert_eq!(out, OrientSampleF64::from_sample(&model.correct(&raw)));

    // A singular soft-iron matrix and a polynomial without terms are refused.
    let singular = OrientCalibration {
        mag_soft_iron: [0.0; 9],
        ..c
    };
    assert_eq!(
        unsafe { orient_calibration_init(m, len, &singular) },
        S::ErrSingular
    );
    let mut bad = c;
    bad.accel.bias[0].terms = 0;
    assert_eq!(
        unsafe { orient_calibration_init(m, len, &bad) },
        S::ErrInvalidArgument
    );
}

#[test]
fn decoder_finds_packets_in_any_chunking() {
    // A UM7 packet without data (the decoder's doc example) and one with a register, with
    // garbage around them: "snp", PT, address, data, checksum high, low.
    let mut p2 = vec![b's', b'n', b'p', 0x80, 0x55, 0x12, 0x34, 0x56, 0x78];
    let ck: u16 = p2.iter().map(|&b| u16::from(b)).fold(0, u16::wrapping_add);
    p2.extend(ck.to_be_bytes());
    let mut stream = vec![0x00, 0x73, 0x6E, 0x70, 0x00, 0xAD, 0x01, 0xFE, 0xAA];
    stream.extend(&p2);
    let len = orient_decoder_size();
    let mut mem = buffer(len);
    let d = mem.as_mut_ptr().cast::<c_void>();
    assert_eq!(unsafe { orient_decoder_init(d, len) }, S::Ok);
    let mut got = Vec::new();
    for chunk in stream.chunks(3) {
        let mut rest = chunk;
        loop {
            let mut used = 0;
            let mut p = std::mem::MaybeUninit::uninit();
            let st = unsafe {
                orient_decoder_decode(d, rest.as_ptr(), rest.len(), &mut used, p.as_mut_ptr())
            };
            rest = &rest[used..];
            match st {
                S::Ok => got.push(unsafe { p.assume_init() }),
                S::NeedMore => break,
                e => panic!("{e:?}"),
            }
        }
    }
    assert_eq!(got.len(), 2);
    assert_eq!((got[0].address, got[0].data_len), (0xAD, 0));
    assert_eq!((got[1].address, got[1].data_len), (0x55, 4));
    let mut w = 0;
    assert_eq!(unsafe { orient_packet_word(&got[1], 0, &mut w) }, S::Ok);
    assert_eq!(w, 0x1234_5678);
    assert_eq!(
        unsafe { orient_packet_word(&got[1], 1, &mut w) },
        S::ErrInvalidArgument
    );
    let mut st = OrientDecoderStats::default();
    assert_eq!(unsafe { orient_decoder_stats(d, &mut st) }, S::Ok);
    assert_eq!(
        (st.packets, st.bytes_skipped, st.bytes_in),
        (2, 2, stream.len() as u64)
    );
    let mut p = std::mem::MaybeUninit::uninit();
    assert_eq!(
        unsafe { orient_decoder_finish(d, p.as_mut_ptr()) },
        S::NeedMore
    );
    // Null input with a length, and an uninitialised decoder.
    let mut used = 0;
    assert_eq!(
        unsafe { orient_decoder_decode(d, std::ptr::null(), 4, &mut used, p.as_mut_ptr()) },
        S::ErrNull
    );
    let mut zero = buffer(len);
    assert_eq!(
        unsafe {
            orient_decoder_decode(
                zero.as_mut_ptr().cast(),
                [1u8].as_ptr(),
                1,
                &mut used,
                p.as_mut_ptr(),
            )
        },
        S::ErrNotInitialised
    );
}
