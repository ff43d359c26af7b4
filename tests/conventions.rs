//! Signs, frames and the error-chain conventions at named poses, worked by hand.

use crate::common::*;
use imubench::frames::quat_from_wxyz;
use imubench::scenario::SensorKind;
use nalgebra::Vector3;

/// Named poses and the gravity direction an ideal accelerometer must read there:
/// theta = 0 is the home pose; -90 deg about +y (phi 0, psi 90) turns +x down; +90 deg
/// about +x (phi 0, psi 0) turns +y down.
const NAMED: [((f64, f64, f64), [f64; 3]); 3] = [
    ((0.0, 0.0, 0.0), [0.0, 0.0, 1.0]),
    ((0.0, 90.0, -90.0), [1.0, 0.0, 0.0]),
    ((0.0, 0.0, 90.0), [0.0, 1.0, 0.0]),
];

#[test]
fn ideal_accelerometer_reads_gravity_direction_at_named_poses() {
    let poses: Vec<_> = NAMED.iter().map(|(p, _)| *p).collect();
    // 16 bits over +-2 g: LSB = 61 micro-g, so "equal to the LSB" is 1e-4 g.
    let loaded = load(&holds_scenario(&poses, 16, ""), &[]);
    let (rows, truth) = simulate(&loaded, SensorKind::Accelerometer);
    for r in &rows {
        let expect = NAMED[r.segment as usize].1;
        for i in 0..3 {
            assert!(
                (r.true_a[i] - expect[i]).abs() < 1e-12,
                "true at segment {}: {:?}",
                r.segment,
                r.true_a
            );
            assert!(
                (r.meas[i] - expect[i]).abs() <= truth.lsb,
                "meas at segment {}: {:?}",
                r.segment,
                r.meas
            );
        }
    }
}

#[test]
fn gyroscope_reads_rate_about_the_commanded_axis() {
    // A rotation about the downward vertical (phi = 90) at +30 deg/s reads (0, 0, +30):
    // the right-hand rule about +z of W, which is +z of A at home.
    let text = "[scenario]\nname = \"g\"\nseed = 1\n[arm]\nprotocol = \"segments\"\n\
        [[arm.segments]]\nkind = \"rotation\"\nduration_s = 2.0\nphi_deg = 90.0\nrate_dps = 30.0\n\
        [[arm.segments]]\nkind = \"rotation\"\nduration_s = 2.0\nphi_deg = 0.0\npsi_deg = 90.0\nrate_dps = -20.0\n\
        [gyroscope]\nrange_dps = 250.0\nbits = 16\nrate_hz = 100.0\n";
    let (rows, truth) = simulate(&load(text, &[]), SensorKind::Gyroscope);
    for r in &rows {
        let expect = if r.segment == 0 {
            [0.0, 0.0, 30.0]
        } else {
            [0.0, -20.0, 0.0]
        };
        for i in 0..3 {
            assert!((r.true_a[i] - expect[i]).abs() < 1e-9);
            assert!((r.meas[i] - expect[i]).abs() <= truth.lsb);
        }
    }
}

#[test]
fn ideal_flag_gives_meas_equal_true_to_the_lsb() {
    let mut loaded = load(&preset("thesis-iphone4-accel"), &[]);
    loaded.scenario = loaded.scenario.ideal();
    let (rows, truth) = simulate(&loaded, SensorKind::Accelerometer);
    assert_eq!(truth.noise_std, [0.0; 3]);
    let worst = rows
        .iter()
        .flat_map(|r| (0..3).map(move |i| (r.meas[i] - r.true_a[i]).abs()))
        .fold(0.0, f64::max);
    // Nearest rounding: the error is at most half an LSB (plus float rounding).
    assert!(
        worst <= truth.lsb / 2.0 + 1e-12,
        "worst {worst}, LSB {}",
        truth.lsb
    );
    // And it is a real quantization, not zero: some sample must be off by > LSB/4.
    assert!(worst > truth.lsb / 4.0);
}

#[test]
fn misalignment_alone_gives_meas_equal_r_sa_true() {
    let grid: Vec<(f64, f64, f64)> = (0..12)
        .map(|i| (-60.0 + 10.0 * i as f64, 0.0, -150.0 + 27.0 * i as f64))
        .collect();
    let loaded = load(
        &holds_scenario(&grid, 32, "misalignment_deg = [3.0, -7.0, 25.0]"),
        &[],
    );
    let (rows, truth) = simulate(&loaded, SensorKind::Accelerometer);
    let r_sa = quat_from_wxyz(truth.misalignment_quat).unwrap();
    // The manifest's quaternion is the rotation vector given, 26.7 deg.
    assert!((r_sa.angle().to_degrees() - (9.0f64 + 49.0 + 625.0).sqrt()).abs() < 1e-9);
    for r in &rows {
        let expect = r_sa * Vector3::from(r.true_a);
        for i in 0..3 {
            assert!(
                (r.meas[i] - expect[i]).abs() <= truth.lsb,
                "segment {}",
                r.segment
            );
        }
    }
}

#[test]
fn nonorthogonality_follows_the_documented_rows() {
    // T's rows are the sensitive axes in S: x = (1,0,0), y = (sin a, cos a, 0),
    // z = (sin b, sin c, sqrt(1 - sin^2 b - sin^2 c)). With gravity along +x (pose 2 of
    // NAMED) the y axis reads sin a and z reads sin b; along +y z reads sin c.
    let (a, b, c) = (2.0f64, -3.0f64, 4.0f64);
    let poses: Vec<_> = NAMED.iter().map(|(p, _)| *p).collect();
    let extra = format!("nonorthogonality_deg = [{a}, {b}, {c}]");
    let loaded = load(&holds_scenario(&poses, 32, &extra), &[]);
    let (rows, truth) = simulate(&loaded, SensorKind::Accelerometer);
    let (sa, ca, sb, sc) = (
        a.to_radians().sin(),
        a.to_radians().cos(),
        b.to_radians().sin(),
        c.to_radians().sin(),
    );
    let expect = [
        [0.0, 0.0, (1.0 - sb * sb - sc * sc).sqrt()],
        [1.0, sa, sb],
        [0.0, ca, sc],
    ];
    for r in &rows {
        let e = expect[r.segment as usize];
        for i in 0..3 {
            assert!(
                (r.meas[i] - e[i]).abs() <= 2.0 * truth.lsb,
                "segment {} axis {i}: {} vs {}",
                r.segment,
                r.meas[i],
                e[i]
            );
        }
    }
}

#[test]
fn meas_is_raw_times_lsb_and_inside_the_range() {
    // The iPhone preset, and a +-0.5 g converter that gravity must saturate.
    for sets in [vec![], vec!["accelerometer.range_g=0.5"]] {
        let loaded = load(&preset("thesis-iphone4-accel"), &sets);
        let (rows, truth) = simulate(&loaded, SensorKind::Accelerometer);
        let (mut at_top, mut at_bottom) = (0, 0);
        for r in &rows {
            for i in 0..3 {
                assert_eq!(r.meas[i], r.raw[i] as f64 * truth.lsb);
                assert!(r.meas[i] >= -truth.range && r.meas[i] <= truth.range - truth.lsb);
                at_top += (r.meas[i] == truth.range - truth.lsb) as usize;
                at_bottom += (r.meas[i] == -truth.range) as usize;
            }
        }
        if !sets.is_empty() {
            assert!(
                at_top > 1000 && at_bottom > 1000,
                "saturation not reached: {at_top} {at_bottom}"
            );
        }
    }
}
