//! An independent reader recovers the injected misalignment from `accel.csv` and
//! `manifest.json` alone: its own CSV parsing (the csv crate), its own per-pose means,
//! and an SVD (Kabsch) fit instead of imubench's Horn.

use crate::common::*;
use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion};
use std::collections::BTreeMap;

#[test]
fn misalignment_is_recovered_from_the_files_alone() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("d");
    // Every error but the mount rotation and noise off, so the fit's only error is noise.
    generate_cli(
        "thesis-iphone4-accel",
        &out,
        &[
            "--set",
            "accelerometer.bias_mg=0.0",
            "--set",
            "accelerometer.bias_field={ degree = 2, rms_mg = 0.0 }",
        ],
        tmp.path(),
    );
    let manifest = read_manifest(&out);
    let q = wxyz(&manifest["truth"]["accelerometer"]["misalignment_quat"]);
    let truth = UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]));

    let mut rdr =
        csv::Reader::from_path(out.join(manifest["files"]["accelerometer"].as_str().unwrap()))
            .unwrap();
    let headers = rdr.headers().unwrap().clone();
    let col = |name: &str| headers.iter().position(|h| h == name).unwrap();
    let (seg, used) = (col("segment"), col("used"));
    let tr = [col("true_x"), col("true_y"), col("true_z")];
    let me = [col("meas_x"), col("meas_y"), col("meas_z")];
    let mut sums: BTreeMap<u64, ([f64; 3], [f64; 3], f64)> = BTreeMap::new();
    for rec in rdr.records() {
        let rec = rec.unwrap();
        if &rec[used] != "1" {
            continue;
        }
        let e = sums
            .entry(rec[seg].parse().unwrap())
            .or_insert(([0.0; 3], [0.0; 3], 0.0));
        for i in 0..3 {
            e.0[i] += rec[tr[i]].parse::<f64>().unwrap();
            e.1[i] += rec[me[i]].parse::<f64>().unwrap();
        }
        e.2 += 1.0;
    }
    assert_eq!(sums.len(), 595);
    // Kabsch: H = sum meas mean * true mean^T; R = U diag(1, 1, det) V^T.
    let mut h = Matrix3::zeros();
    for (t, m, n) in sums.values() {
        let (t, m) = (
            nalgebra::Vector3::from(*t) / *n,
            nalgebra::Vector3::from(*m) / *n,
        );
        h += m * t.transpose();
    }
    let svd = h.svd(true, true);
    let (u, v_t) = (svd.u.unwrap(), svd.v_t.unwrap());
    let d = (u * v_t).determinant().signum();
    let r = u * Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 1.0, d)) * v_t;
    let estimate = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    // A non-trivial truth (80 deg) recovered to well within the noise-driven error: with
    // 0.5 mg per pose mean and 595 poses the angle error is of order 0.5e-3 / sqrt(595)
    // rad = 1e-3 deg; 0.02 deg leaves room for quantization.
    assert!(truth.angle().to_degrees() > 70.0);
    let err_deg = truth.angle_to(&estimate).to_degrees();
    assert!(err_deg < 0.02, "misalignment recovered to {err_deg} deg");
}
