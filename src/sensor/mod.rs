//! The MEMS error chain, one sensor kind or the other (SPEC "Sensor error model"):
//!
//! ```text
//! x_S = R_SA x_A                      mounting misalignment
//! y   = D T x_S + b0 + f(g_S)         scale / non-orthogonality, bias, bias field
//!     + G acc_S + b(t) + n_k          g-sensitivity, drift, white noise
//! out = LSB * round(clamp(y, -range, range - LSB) / LSB)
//! ```
//!
//! [`SensorTruth`] is the resolved parameter set (the manifest's `truth` entry);
//! [`SensorModel`] is built from it once and applied per sample without failing.

pub mod adc;
pub mod bias_field;
pub mod drift;

use crate::frames::{Arm, Rot, Sensor, Vec3, quat_to_wxyz};
use crate::rng::{self, Source, Term};
use crate::scenario::{BiasFieldSource, SensorKind, SensorSpec};
use adc::Adc;
use nalgebra::{Matrix3, Vector3};
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// Gauss-Markov parameters as the manifest writes them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BiasInstabilityTruth {
    /// Stationary std per axis, in `unit`.
    pub std: [f64; 3],
    /// Correlation time per axis, seconds (0 where the std is 0).
    pub correlation_time_s: [f64; 3],
}

/// The bias field as the manifest writes it: degree 0 and empty lists when off.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BiasFieldTruth {
    /// Highest degree L (0 when there is no field).
    pub degree: usize,
    /// Coefficients per axis x, y, z, in `unit`, `(L+1)^2 - 4` each.
    pub coefficients: [Vec<f64>; 3],
}

/// Every injected parameter of one sensor: the manifest's `truth.<sensor>` entry.
/// Terms that are off are zeros.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorTruth {
    /// `"g"` or `"deg/s"`: the unit of every value here and of the CSV values.
    pub unit: String,
    /// `R_SA` (A -> S) as `[w, x, y, z]`.
    pub misalignment_quat: [f64; 4],
    /// Scale-factor errors `s` (dimensionless; `D = diag(1 + s)`).
    pub scale: [f64; 3],
    /// Non-orthogonality `[a, b, c]`, radians.
    pub nonorthogonality_rad: [f64; 3],
    /// Constant bias `b0`.
    pub bias: [f64; 3],
    /// Orientation-dependent bias.
    pub bias_field: BiasFieldTruth,
    /// g-sensitivity, `unit` per g (rows: sensor axes; columns: acceleration in S).
    pub g_sensitivity: [[f64; 3]; 3],
    /// White-noise std per sample, before quantization.
    pub noise_std: [f64; 3],
    /// Random walk K, `unit` per sqrt(s).
    pub random_walk: [f64; 3],
    /// Gauss-Markov bias instability.
    pub bias_instability: BiasInstabilityTruth,
    /// Std of the time-stamp jitter, nanoseconds.
    pub time_jitter_ns: f64,
    /// Quantization step.
    pub lsb: f64,
    /// Full scale.
    pub range: f64,
    /// Converter bits.
    pub bits: u32,
    /// Output data rate, Hz.
    pub rate_hz: f64,
    /// `"nearest"` or `"truncate"`.
    pub rounding: String,
    /// Lever arm `r` of the accelerometer from the centre of rotation, in A, metres
    /// (an optional physics term). Written only when on; a manifest without it reads as zeros.
    #[serde(default, skip_serializing_if = "is_zero3")]
    pub lever_arm_m: [f64; 3],
    /// Earth rotation rate `Omega_W` in W (X north, Y east, Z down), `unit` (gyroscope).
    /// Written only when on.
    #[serde(default, skip_serializing_if = "is_zero3")]
    pub earth_rate_w: [f64; 3],
    /// Temperature dependence of bias and scale with the run's profile. Written only when on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature: Option<crate::physics::TemperatureTruth>,
    /// Output low-pass filter. Written only when on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lowpass: Option<crate::physics::LowpassTruth>,
    /// The sample stamped `t_k` measures the motion at `t_k + time_offset_ns`, ns.
    /// Written only when on.
    #[serde(default, skip_serializing_if = "is_zero_i64")]
    pub time_offset_ns: i64,
}

fn is_zero_i64(v: &i64) -> bool {
    *v == 0
}

fn is_zero3(v: &[f64; 3]) -> bool {
    v.iter().all(|x| *x == 0.0)
}

impl SensorTruth {
    /// Resolves a spec: draws a bias field given as an RMS from the seed.
    pub fn resolve(spec: &SensorSpec, seed: u64) -> SensorTruth {
        let source = match spec.kind {
            SensorKind::Accelerometer => Source::Accelerometer,
            SensorKind::Gyroscope => Source::Gyroscope,
        };
        let bias_field = match &spec.bias_field {
            None => BiasFieldTruth {
                degree: 0,
                coefficients: Default::default(),
            },
            Some(bf) => {
                let n = bias_field::harmonic_count(bf.degree);
                let coefficients = match &bf.source {
                    BiasFieldSource::Coefficients(c) => c.clone(),
                    BiasFieldSource::Rms(rms) => {
                        let mut out: [Vec<f64>; 3] = Default::default();
                        for axis in 0..3 {
                            // One stream per axis, so the draw of one axis does not depend on another's.
                            let mut r = rng::stream(seed, source, Term::BiasField, axis as u64);
                            let c: Vec<f64> =
                                (0..n).map(|_| StandardNormal.sample(&mut r)).collect();
                            let norm = c.iter().map(|v| v * v).sum::<f64>().sqrt();
                            out[axis] = c.iter().map(|v| v * rms[axis] / norm).collect();
                        }
                        out
                    }
                };
                BiasFieldTruth {
                    degree: bf.degree,
                    coefficients,
                }
            }
        };
        let r_sa: Rot<Sensor, Arm> =
            Rot::from_rotation_vector(Vector3::from(spec.misalignment_rotvec_rad));
        let tau = std::array::from_fn(|i| {
            if spec.bias_instability_std[i] > 0.0 {
                spec.bias_instability_tau_s[i]
            } else {
                0.0
            }
        });
        SensorTruth {
            unit: spec.kind.unit().to_string(),
            misalignment_quat: quat_to_wxyz(&r_sa.q),
            scale: spec.scale,
            nonorthogonality_rad: spec.nonorthogonality_rad,
            bias: spec.bias,
            bias_field,
            g_sensitivity: spec.g_sensitivity,
            noise_std: spec.noise_std,
            random_walk: spec.random_walk,
            bias_instability: BiasInstabilityTruth {
                std: spec.bias_instability_std,
                correlation_time_s: tau,
            },
            time_jitter_ns: spec.time_jitter_ns,
            lsb: spec.lsb(),
            range: spec.range,
            bits: spec.bits,
            rate_hz: spec.rate_hz,
            rounding: spec.rounding.name().to_string(),
            lever_arm_m: spec.physics.lever_arm_m,
            earth_rate_w: spec
                .physics
                .earth_latitude_deg
                .map(crate::physics::earth_rate_w_dps)
                .unwrap_or([0.0; 3]),
            temperature: spec.physics.temperature.as_ref().and_then(|t| {
                let on = spec
                    .physics
                    .temperature_bias_per_k
                    .iter()
                    .any(|v| *v != 0.0)
                    || spec
                        .physics
                        .temperature_scale_per_k
                        .iter()
                        .any(|v| *v != 0.0);
                on.then(|| crate::physics::TemperatureTruth {
                    reference_c: t.reference_c,
                    points: t.points.clone(),
                    bias_per_k: spec.physics.temperature_bias_per_k,
                    scale_per_k: spec.physics.temperature_scale_per_k,
                })
            }),
            time_offset_ns: spec.physics.time_offset_ns,
            lowpass: spec
                .physics
                .lowpass
                .map(|l| crate::physics::LowpassTruth::resolve(l.cutoff_hz, l.order, spec.rate_hz)),
        }
    }
}

/// The non-orthogonality matrix `T`: rows are the sensitive axes expressed in S.
pub fn nonorthogonality_matrix(abc: [f64; 3]) -> Matrix3<f64> {
    let [a, b, c] = abc;
    let (sa, ca, sb, sc) = (a.sin(), a.cos(), b.sin(), c.sin());
    Matrix3::new(
        1.0,
        0.0,
        0.0,
        sa,
        ca,
        0.0,
        sb,
        sc,
        (1.0 - sb * sb - sc * sc).max(0.0).sqrt(),
    )
}

/// One sample's physical inputs in the (actual) arm frame A.
#[derive(Debug, Clone, Copy)]
pub struct Inputs {
    /// What the sensor measures: gravity direction (accelerometer, g) or angular rate (gyroscope, deg/s).
    pub x_a: Vec3<Arm>,
    /// Gravity direction in A, unit vector (for the bias field).
    pub gravity_dir_a: Vec3<Arm>,
    /// Accelerometer input in g (for g-sensitivity).
    pub accel_a: Vec3<Arm>,
}

/// A sensor's error chain, ready to apply.
#[derive(Debug, Clone)]
pub struct SensorModel {
    /// Which sensor.
    pub kind: SensorKind,
    r_sa: Rot<Sensor, Arm>,
    scale_nonorth: Matrix3<f64>,
    bias: Vector3<f64>,
    field_degree: usize,
    field: [Vec<f64>; 3],
    g_sens: Matrix3<f64>,
    has_g_sens: bool,
    /// The white-noise std per sample.
    pub noise_std: [f64; 3],
    /// The drift processes' parameters.
    pub drift: drift::DriftParams,
    /// The converter.
    pub adc: Adc,
    /// Output data rate, Hz.
    pub rate_hz: f64,
    /// Time-stamp jitter std, ns.
    pub time_jitter_ns: f64,
    /// The stream source id.
    pub source: Source,
}

impl SensorModel {
    /// Builds the chain from a resolved truth.
    pub fn new(kind: SensorKind, t: &SensorTruth) -> SensorModel {
        let q = crate::frames::quat_from_wxyz(t.misalignment_quat)
            .unwrap_or_else(nalgebra::UnitQuaternion::identity);
        let d = Matrix3::from_diagonal(&Vector3::new(
            1.0 + t.scale[0],
            1.0 + t.scale[1],
            1.0 + t.scale[2],
        ));
        let rounding = if t.rounding == "truncate" {
            crate::scenario::Rounding::Truncate
        } else {
            crate::scenario::Rounding::Nearest
        };
        SensorModel {
            kind,
            r_sa: Rot::from_quat(q),
            scale_nonorth: d * nonorthogonality_matrix(t.nonorthogonality_rad),
            bias: Vector3::from(t.bias),
            field_degree: t.bias_field.degree,
            field: t.bias_field.coefficients.clone(),
            g_sens: Matrix3::from_fn(|i, j| t.g_sensitivity[i][j]),
            has_g_sens: t.g_sensitivity.iter().flatten().any(|v| *v != 0.0),
            noise_std: t.noise_std,
            drift: drift::DriftParams::new(
                t.random_walk.map(|k| k / t.rate_hz.sqrt()),
                t.bias_instability.std,
                std::array::from_fn(|i| {
                    let tau = t.bias_instability.correlation_time_s[i];
                    if tau > 0.0 {
                        (-1.0 / (t.rate_hz * tau)).exp()
                    } else {
                        0.0
                    }
                }),
            ),
            adc: Adc::new(t.range, t.bits, rounding),
            rate_hz: t.rate_hz,
            time_jitter_ns: t.time_jitter_ns,
            source: match kind {
                SensorKind::Accelerometer => Source::Accelerometer,
                SensorKind::Gyroscope => Source::Gyroscope,
            },
        }
    }

    /// The deterministic part of the chain: everything but drift, noise and the converter.
    pub fn deterministic(&self, inp: &Inputs, scratch: &mut Vec<f64>) -> Vector3<f64> {
        let x_s = self.r_sa * inp.x_a;
        let mut y = self.scale_nonorth * x_s.v + self.bias;
        if self.field_degree >= 2 {
            let g_s = self.r_sa * inp.gravity_dir_a;
            let f = bias_field::evaluate(self.field_degree, &self.field, g_s.to_array(), scratch);
            y += Vector3::from(f);
        }
        if self.has_g_sens {
            y += self.g_sens * (self.r_sa * inp.accel_a).v;
        }
        y
    }

    /// True if white noise is on for some axis.
    pub fn has_noise(&self) -> bool {
        self.noise_std.iter().any(|s| *s > 0.0)
    }

    /// Draws the white noise of one sample (three draws, x y z).
    #[inline]
    pub fn white_noise<R: rand::Rng>(&self, rng: &mut R) -> Vector3<f64> {
        // Written out rather than `array::from_fn`, whose closure is not inlined here.
        let n: [f64; 3] = [
            StandardNormal.sample(rng),
            StandardNormal.sample(rng),
            StandardNormal.sample(rng),
        ];
        Vector3::new(
            n[0] * self.noise_std[0],
            n[1] * self.noise_std[1],
            n[2] * self.noise_std[2],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nonorthogonality_rows_are_unit_axes_in_s() {
        let t = nonorthogonality_matrix([0.01, -0.02, 0.03]);
        for r in 0..3 {
            assert!((t.row(r).norm() - 1.0).abs() < 1e-15);
        }
        // x is the reference and y lies in S's x-y plane.
        assert_eq!(t[(0, 1)], 0.0);
        assert_eq!(t[(0, 2)], 0.0);
        assert_eq!(t[(1, 2)], 0.0);
        // The angle between sensitive x and y is 90 deg - a.
        let cos_xy = t.row(0).dot(&t.row(1));
        assert!((cos_xy - 0.01f64.sin()).abs() < 1e-15);
    }
}
