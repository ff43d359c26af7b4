//! Dead reckoning on a static stretch: attitude from the gyroscope alone by quaternion
//! integration, and tilt (roll/pitch) from the accelerometer, against the commanded pose.
//!
//! Integration scheme: Hamilton quaternions `[w, x, y, z]` (w >= 0 when written), body
//! (right) multiplication, one exact rotation-vector exponential per sample interval with
//! the mean of the two consecutive rates: `q_{k+1} = q_k exp(dt (w_k + w_{k+1}) / 2)`,
//! renormalised every 1024 steps. The attitude starts at the truth, so `q` is the attitude
//! error `R_true^T R_est` in the body frame (the true rate is zero on a static stretch).
//! The gyroscope's axes are taken as the arm's (a dead-reckoning user does not know
//! `R_SA`; at rest it only rotates the error vector).
//!
//! Reported per horizon (1 min, 10 min, end of the stretch, those inside it): the error
//! angle `|q|`, its split into heading (the twist of `q` about the vertical, swing-twist
//! decomposition) and tilt (the angle between the estimated and the true gravity direction
//! in the body, `angle(q^-1 g, g)`), the per-axis integral of the rate (the error's
//! rotation vector to first order) and the accelerometer's tilt error over the second
//! before the horizon (angle between the mean reading and the true gravity direction).

use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;

/// The attitude error at one time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Horizon {
    /// Time since the stretch's first sample, seconds.
    pub t_s: f64,
    /// Angle of the attitude error rotation, degrees.
    pub angle_deg: f64,
    /// Its heading part (twist about the vertical), degrees.
    pub heading_deg: f64,
    /// Its tilt part (gravity direction error), degrees.
    pub tilt_deg: f64,
    /// Per-axis integral of the gyroscope output (trapezoid), degrees.
    pub integrated_deg: [f64; 3],
    /// Tilt error of the accelerometer's mean over the second before `t_s`, degrees
    /// (where the accelerometer holds the same stretch).
    pub accel_tilt_deg: Option<f64>,
}

/// The error angle over time, at about 200 log-spaced times.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct Series {
    /// Times, seconds.
    pub t_s: Vec<f64>,
    /// Attitude error angle, degrees.
    pub angle_deg: Vec<f64>,
    /// Heading part, degrees.
    pub heading_deg: Vec<f64>,
    /// Tilt part, degrees.
    pub tilt_deg: Vec<f64>,
}

/// `gyroscope.dead_reckoning` in `report.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DeadReckoning {
    /// The segment of the stretch.
    pub segment: u64,
    /// Row index of its first sample in the file.
    pub first_row: u64,
    /// Samples.
    pub samples: usize,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Length, seconds (`(samples - 1) / rate_hz`).
    pub duration_s: f64,
    /// The integration scheme, in words.
    pub scheme: String,
    /// Attitude error at 60 s, 600 s and the end (those inside the stretch).
    pub horizons: Vec<Horizon>,
    /// Error angle over time (for the figure).
    pub series: Series,
}

/// An accelerometer record of the stretch: samples, rate (Hz) and true reading.
pub type AccelRecord<'a> = (&'a [[f64; 3]], f64, Vector3<f64>);

/// Dead reckoning over a static gyroscope record. `gravity_a` is the true gravity
/// direction in the body (unit), `accel` the accelerometer's record of the same stretch
/// with its rate and true reading, if any. `None` for fewer than 2 samples.
pub fn dead_reckoning(
    segment: u64,
    first_row: u64,
    gyro: &[[f64; 3]],
    rate_hz: f64,
    gravity_a: Vector3<f64>,
    accel: Option<AccelRecord<'_>>,
) -> Option<DeadReckoning> {
    let n = gyro.len();
    if n < 2 || rate_hz.is_nan() || rate_hz <= 0.0 {
        return None;
    }
    let dt = 1.0 / rate_hz;
    let duration = (n - 1) as f64 * dt;
    let g = gravity_a.normalize();
    let mut horizon_t: Vec<f64> = [60.0, 600.0]
        .into_iter()
        .filter(|t| *t < duration)
        .collect();
    horizon_t.push(duration);
    // Log-spaced sample times for the series, from one step to the end.
    let points = 200usize;
    let (t_lo, t_hi) = (dt.max(duration * 1e-6), duration);
    let mut targets: Vec<usize> = (0..points)
        .map(|i| {
            let t = t_lo * (t_hi / t_lo).powf(i as f64 / (points - 1) as f64);
            ((t * rate_hz).round() as usize).clamp(1, n - 1)
        })
        .collect();
    targets.dedup();
    let split = |q: &UnitQuaternion<f64>| -> (f64, f64, f64) {
        let angle = q.angle().to_degrees();
        let tilt = (q.inverse() * g).angle(&g).to_degrees();
        let (w, v) = (q.w.abs(), q.imag());
        let heading = (2.0 * v.dot(&g).abs().atan2(w)).to_degrees();
        (angle, heading, tilt)
    };
    let accel_tilt = |t: f64| -> Option<f64> {
        let (s, rate, truth) = accel?;
        let end = ((t * rate).round() as usize + 1).min(s.len());
        let start = end.saturating_sub(rate.round().max(1.0) as usize);
        if end <= start {
            return None;
        }
        let mut m = Vector3::zeros();
        for v in &s[start..end] {
            m += Vector3::from(*v);
        }
        Some(m.angle(&truth).to_degrees())
    };
    let mut q = UnitQuaternion::identity();
    let mut integrated = Vector3::zeros();
    let mut series = Series::default();
    let mut horizons = Vec::new();
    let (mut next_target, mut next_h) = (0usize, 0usize);
    for k in 0..n - 1 {
        let w = 0.5 * (Vector3::from(gyro[k]) + Vector3::from(gyro[k + 1]));
        integrated += w * dt;
        q *= UnitQuaternion::from_scaled_axis(w.map(f64::to_radians) * dt);
        if k % 1024 == 1023 {
            q.renormalize();
        }
        let kk = k + 1;
        while next_target < targets.len() && targets[next_target] <= kk {
            if targets[next_target] == kk {
                let (a, h, t) = split(&q);
                series.t_s.push(kk as f64 * dt);
                series.angle_deg.push(a);
                series.heading_deg.push(h);
                series.tilt_deg.push(t);
            }
            next_target += 1;
        }
        while next_h < horizon_t.len()
            && (kk as f64 * dt >= horizon_t[next_h] - 0.5 * dt || kk == n - 1)
        {
            let (a, h, t) = split(&q);
            let t_s = kk as f64 * dt;
            horizons.push(Horizon {
                t_s,
                angle_deg: a,
                heading_deg: h,
                tilt_deg: t,
                integrated_deg: integrated.into(),
                accel_tilt_deg: accel_tilt(t_s),
            });
            next_h += 1;
        }
    }
    Some(DeadReckoning {
        segment,
        first_row,
        samples: n,
        rate_hz,
        duration_s: duration,
        scheme: "q_{k+1} = q_k exp(dt (w_k + w_{k+1}) / 2): exact rotation-vector exponential per sample interval with the mean of consecutive rates, Hamilton [w,x,y,z], body multiplication, starting at the true attitude".into(),
        horizons,
        series,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_constant_rate_integrates_to_its_angle_with_the_right_split() {
        // 0.01 deg/s about the body z axis with gravity along z: pure heading, 1 deg per
        // 100 s, exactly (the scheme is exact for a constant rate).
        let rate = 50.0;
        let gyro = vec![[0.0, 0.0, 0.01]; 5001];
        let d = dead_reckoning(0, 0, &gyro, rate, Vector3::z(), None).unwrap();
        let end = d.horizons.last().unwrap();
        assert!((d.duration_s - 100.0).abs() < 1e-12);
        assert!((end.angle_deg - 1.0).abs() < 1e-9, "{end:?}");
        assert!((end.heading_deg - 1.0).abs() < 1e-9 && end.tilt_deg < 1e-9);
        assert!((end.integrated_deg[2] - 1.0).abs() < 1e-9);
        assert_eq!(d.horizons.len(), 2);
        assert!((d.horizons[0].t_s - 60.0).abs() < 1e-9);
        // About x: pure tilt.
        let gyro = vec![[0.02, 0.0, 0.0]; 5001];
        let d = dead_reckoning(0, 0, &gyro, rate, Vector3::z(), None).unwrap();
        let end = d.horizons.last().unwrap();
        assert!((end.tilt_deg - 2.0).abs() < 1e-9 && end.heading_deg < 1e-9);
        assert!(d.series.t_s.len() > 100);
        assert!(d.series.t_s.windows(2).all(|w| w[1] > w[0]));
    }

    #[test]
    fn trapezoid_uses_the_mean_of_consecutive_rates() {
        // A rate ramp 0, 1, 2, ... deg/s at 1 Hz: the trapezoid integral is exact.
        let gyro: Vec<[f64; 3]> = (0..11).map(|k| [0.0, 0.0, k as f64 * 1e-3]).collect();
        let d = dead_reckoning(0, 0, &gyro, 1.0, Vector3::z(), None).unwrap();
        let end = d.horizons.last().unwrap();
        assert!((end.integrated_deg[2] - 0.05).abs() < 1e-12);
        assert!((end.angle_deg - 0.05).abs() < 1e-9);
    }
}
