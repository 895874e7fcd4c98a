//! Quaternion ↔ Euler ↔ matrix conventions, checked against hand-worked cases.

use approx::assert_relative_eq;
use core::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
use orient_core::attitude::{
    Euler, angle_between, integrate_body_rate, quat_from_wxyz, quat_to_wxyz,
};
use orient_core::{UnitQuaternion, Vector3};
use proptest::prelude::*;

const D: f64 = PI / 180.0;

#[test]
fn yaw_90_maps_body_x_to_east_in_ned() {
    // Hand-worked: yaw 90° (heading east). Body x (forward) points east = NED (0, 1, 0).
    let q = Euler::new(FRAC_PI_2, 0.0, 0.0).to_quaternion();
    let wxyz = quat_to_wxyz(&q);
    let h = 0.5f64.sqrt();
    assert_relative_eq!(wxyz[0], h, epsilon = 1e-12);
    assert_relative_eq!(wxyz[3], h, epsilon = 1e-12);
    assert_relative_eq!(
        q * Vector3::x(),
        Vector3::new(0.0, 1.0, 0.0),
        epsilon = 1e-12
    );
    // Body y (right wing) points south.
    assert_relative_eq!(
        q * Vector3::y(),
        Vector3::new(-1.0, 0.0, 0.0),
        epsilon = 1e-12
    );
}

#[test]
fn pitch_up_30_points_nose_up_in_ned() {
    // Pitch +30°: nose up, so body x has a negative down component: (cos30, 0, -sin30).
    let q = Euler::new(0.0, 30.0 * D, 0.0).to_quaternion();
    let x = q * Vector3::x();
    assert_relative_eq!(
        x,
        Vector3::new((30.0 * D).cos(), 0.0, -(30.0 * D).sin()),
        epsilon = 1e-12
    );
    // Quaternion (cos15°, 0, sin15°, 0).
    let w = quat_to_wxyz(&q);
    assert_relative_eq!(w[0], (15.0 * D).cos(), epsilon = 1e-12);
    assert_relative_eq!(w[2], (15.0 * D).sin(), epsilon = 1e-12);
}

#[test]
fn roll_right_45_drops_right_wing() {
    // Roll +45°: right wing (body y) goes down: (0, cos45, sin45) in NED.
    let q = Euler::new(0.0, 0.0, FRAC_PI_4).to_quaternion();
    let y = q * Vector3::y();
    assert_relative_eq!(
        y,
        Vector3::new(0.0, FRAC_PI_4.cos(), FRAC_PI_4.sin()),
        epsilon = 1e-12
    );
}

#[test]
fn euler_matrix_hand_checked() {
    // yaw 90, pitch 90 is gimbal lock; use yaw 90, pitch 0, roll 90:
    // R = Rz(90) Rx(90) = [[0,-1,0],[1,0,0],[0,0,1]] * [[1,0,0],[0,0,-1],[0,1,0]] = [[0,0,1],[1,0,0],[0,1,0]].
    let r = Euler::new(FRAC_PI_2, 0.0, FRAC_PI_2).to_matrix();
    let expected = orient_core::Matrix3::new(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0);
    assert_relative_eq!(r, expected, epsilon = 1e-12);
    let q = Euler::new(FRAC_PI_2, 0.0, FRAC_PI_2).to_quaternion();
    assert_relative_eq!(
        q.to_rotation_matrix().into_inner(),
        expected,
        epsilon = 1e-12
    );
    // And back.
    let e = Euler::from_matrix(&expected);
    assert_relative_eq!(e.yaw, FRAC_PI_2, epsilon = 1e-9);
    assert_relative_eq!(e.pitch, 0.0, epsilon = 1e-9);
    assert_relative_eq!(e.roll, FRAC_PI_2, epsilon = 1e-9);
}

#[test]
fn gimbal_lock_is_well_defined() {
    for &pitch in &[FRAC_PI_2, -FRAC_PI_2] {
        let q = Euler::new(40.0 * D, pitch, 25.0 * D).to_quaternion();
        let e = Euler::from_quaternion(&q);
        assert_eq!(e.roll, 0.0, "roll is zero at gimbal lock");
        assert_relative_eq!(e.pitch, pitch, epsilon = 1e-6);
        // Only yaw - roll (θ = +90°) or yaw + roll (θ = −90°) is defined.
        let expected_yaw = if pitch > 0.0 { 15.0 * D } else { 65.0 * D };
        assert_relative_eq!(e.yaw, expected_yaw, epsilon = 1e-6);
        // The returned angles reproduce the attitude.
        assert!(angle_between(&e.to_quaternion(), &q) < 1e-6);
        assert!(e.yaw.is_finite() && e.pitch.is_finite());
    }
}

#[test]
fn wxyz_order_and_sign() {
    let q = quat_from_wxyz(-1.0, 0.0, 0.0, 0.0).unwrap();
    assert_eq!(quat_to_wxyz(&q), [1.0, -0.0, -0.0, -0.0]);
    let q = quat_from_wxyz(0.0, 0.0, 0.0, 2.0).unwrap();
    assert_eq!(quat_to_wxyz(&q), [0.0, 0.0, 0.0, 1.0]);
    // 180° about z maps x to -x.
    assert_relative_eq!(q * Vector3::x(), -Vector3::x(), epsilon = 1e-12);
    assert!(quat_from_wxyz(0.0, 0.0, 0.0, 0.0).is_none());
    assert!(quat_from_wxyz(f64::NAN, 0.0, 0.0, 1.0).is_none());
}

#[test]
fn integration_of_body_rate() {
    // 10 °/s about body z for 9 s from level: yaw 90° in NED.
    let mut q = UnitQuaternion::identity();
    let w = Vector3::new(0.0, 0.0, 10.0 * D);
    for _ in 0..900 {
        q = integrate_body_rate(&q, &w, 0.01);
    }
    let e = Euler::from_quaternion(&q);
    assert_relative_eq!(e.yaw, FRAC_PI_2, epsilon = 1e-9);
    // Body rates are applied in the body frame: pitch 90° first, then a body-x rate rolls about
    // the (now vertical) body x axis, i.e. changes heading.
    let q0 = Euler::new(0.0, 0.0, 0.0).to_quaternion();
    let q1 = integrate_body_rate(&q0, &Vector3::new(0.0, FRAC_PI_2, 0.0), 1.0);
    assert_relative_eq!(Euler::from_quaternion(&q1).pitch, FRAC_PI_2, epsilon = 1e-6);
}

#[test]
fn euler_rates_hand_checked() {
    // Level: Euler rates equal body rates (yaw = r, pitch = q, roll = p).
    let e = Euler::new(0.3, 0.0, 0.0);
    let r = e
        .rates_from_body(&Vector3::new(0.1, 0.2, 0.3), 1e-6)
        .unwrap();
    assert_relative_eq!(r, Vector3::new(0.3, 0.2, 0.1), epsilon = 1e-12);
    // Rolled 90°: body y points down, so a body q rate turns the heading.
    let e = Euler::new(0.0, 0.0, FRAC_PI_2);
    let r = e
        .rates_from_body(&Vector3::new(0.0, 1.0, 0.0), 1e-6)
        .unwrap();
    assert_relative_eq!(r, Vector3::new(1.0, 0.0, 0.0), epsilon = 1e-12);
    assert!(
        Euler::new(0.0, FRAC_PI_2, 0.0)
            .rates_from_body(&Vector3::x(), 1e-6)
            .is_none()
    );
}

#[test]
fn f32_conversions_agree_with_f64() {
    let e64 = Euler::new(1.0f64, 0.4, -2.0);
    let e32 = Euler::new(1.0f32, 0.4, -2.0);
    let a = quat_to_wxyz(&e64.to_quaternion());
    let b = quat_to_wxyz(&e32.to_quaternion());
    for i in 0..4 {
        assert!((a[i] - b[i] as f64).abs() < 1e-6);
    }
    let back = Euler::from_quaternion(&e32.to_quaternion());
    assert!((back.yaw - 1.0).abs() < 1e-5 && (back.roll + 2.0).abs() < 1e-5);
}

proptest! {
    #[test]
    fn euler_quaternion_matrix_consistent(
        yaw in -179.9f64..179.9, pitch in -89.0f64..89.0, roll in -179.9f64..179.9
    ) {
        let e = Euler::new(yaw * D, pitch * D, roll * D);
        let q = e.to_quaternion();
        // Quaternion and matrix describe the same rotation.
        let rq = q.to_rotation_matrix().into_inner();
        prop_assert!((rq - e.to_matrix()).amax() < 1e-12);
        // Round trips.
        let e2 = Euler::from_quaternion(&q);
        prop_assert!((e2.yaw - e.yaw).abs() < 1e-9);
        prop_assert!((e2.pitch - e.pitch).abs() < 1e-9);
        prop_assert!((e2.roll - e.roll).abs() < 1e-9);
        let e3 = Euler::from_matrix(&e.to_matrix());
        prop_assert!(angle_between(&e3.to_quaternion(), &q) < 1e-9);
        // Composition order: q = q_z(ψ) q_y(θ) q_x(φ).
        let qc = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), e.yaw)
            * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), e.pitch)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), e.roll);
        prop_assert!(angle_between(&qc, &q) < 1e-9);
    }
}

/// The batch conversion of quaternion rows is the scalar one, bit for bit, on random unit
/// quaternions, rows that need normalising, rows at and near gimbal lock, and invalid rows,
/// over a row count that is not a multiple of its block.
#[test]
fn euler_rows_equal_the_scalar_conversion_bit_for_bit() {
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut rows: Vec<[f64; 4]> = Vec::new();
    for _ in 0..1000 {
        let q = UnitQuaternion::from_quaternion(orient_core::nalgebra::Quaternion::new(
            next(),
            next(),
            next(),
            next(),
        ));
        rows.push(quat_to_wxyz(&q));
    }
    let lock = Euler::new(0.3, FRAC_PI_2, 0.2).to_quaternion();
    let near = Euler::new(0.3, FRAC_PI_2 - 1e-9, 0.2).to_quaternion();
    let extra: [[f64; 4]; 7] = [
        quat_to_wxyz(&lock),
        quat_to_wxyz(&near),
        [2.0, 0.0, 0.0, 0.0],
        [0.5, 0.5, -0.5, 1.0],
        [0.0; 4],
        [f64::NAN, 0.0, 0.0, 1.0],
        [f64::INFINITY, 0.0, 0.0, 0.0],
    ];
    for (k, r) in extra.into_iter().enumerate() {
        rows[37 * k + 5] = r;
    }
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    let mut out = vec![0.0; 3 * rows.len()];
    Euler::degrees_of_wxyz_rows(&flat, &mut out);
    for (i, r) in rows.iter().enumerate() {
        let v = orient_core::nalgebra::Quaternion::new(r[0], r[1], r[2], r[3]);
        let n2 = v.norm_squared();
        let want = if !(n2.is_finite() && v.norm() > 1e-9) {
            [f64::NAN; 3]
        } else if (n2 - 1.0).abs() < 2e-12 {
            Euler::from_quaternion(&UnitQuaternion::new_unchecked(v)).to_degrees()
        } else {
            Euler::from_quaternion(&UnitQuaternion::new_normalize(v)).to_degrees()
        };
        let got = &out[3 * i..3 * i + 3];
        for k in 0..3 {
            assert!(
                got[k].to_bits() == want[k].to_bits() || (got[k].is_nan() && want[k].is_nan()),
                "row {i} {r:?}: {got:?} against {want:?}"
            );
        }
    }
    // The gimbal-lock row: pitch +90°, roll 0, yaw the combined angle.
    let g = &out[3 * 5..3 * 5 + 3];
    assert_eq!((g[1], g[2]), (90.0, 0.0));
    assert!((g[0] - (0.3f64 - 0.2).to_degrees()).abs() < 1e-9, "{g:?}");
}
