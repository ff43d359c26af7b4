//! Validation: each estimate against what the estimator should converge to given the
//! injected truth, within a tolerance derived from the estimator's predicted error.
//!
//! The prediction starts from the manifest's `truth`: for every segment the expected
//! converter output `E[Q(y + r + n)]` (exact quantized-Gaussian moments, so it holds for
//! noise far below the LSB too), where `y` is the deterministic error chain at the
//! segment's true input, `n` the white noise and `r` the per-segment random offset from
//! the arm (repeatability, the settling oscillation's mean over the window) and from drift,
//! averaged by 7-point Gauss-Hermite quadrature. From those:
//!
//! - **misalignment** (Horn): the rotation Horn converges to is Horn on the predicted
//!   means (it absorbs whatever part of the bias, bias field and non-orthogonality looks
//!   like a rotation on this grid); the estimate's small-angle error has covariance
//!   `C = H^-1 (sum_i sum_k A_i^T S_ik A_k) H^-1`, `A_i = -[v_i]x`, `H = sum A_i^T A_i`,
//!   `S_ik` the covariance of segment i's and k's means per axis (diagonal in i without
//!   drift; drift shared by the poses makes it full). Tolerance:
//!   `sqrt(chi2_3(p) lambda_max(C))`.
//! - **noise_std** (Eq. 3.1): predicted `sqrt(sum (n_i - 1) Var_i / N)`; the sampling sd of
//!   the pooled variance from the fourth moments; tolerance `z(p)` times the sd of the std.
//! - **bias_rms.after_mean_removal**: predicted from the re-aligned predicted means plus
//!   the noise of each mean; tolerance `z(p)` times its delta-method sd over the means,
//!   Horn's rotation (estimated from the same means) linearised into it.
//!
//! Each check's confidence is corrected for the number of checks (Sidak): with `m` checks
//! and run confidence `c`, each uses `p = c^(1/m)`, so a correct estimator passes a whole
//! run with probability at least `c`.

pub mod allan;
pub mod calibration;
pub mod check;
pub mod dead_reckoning;
pub mod hand;
pub mod orientation;
pub mod quantized;
pub mod reference;
pub mod rotating;
pub mod shake;
pub mod spectrum;
pub mod terms;

pub use check::{
    Angle, Axis, Check, CheckId, Estimator, Item, Measured, Measurement, Part, PoseAngle, Quantity,
    Sidak, Status, Tolerance,
};

use crate::dataset::read::SensorData;
use crate::estimate::benchmark::Benchmark;
use crate::estimate::horn;
use crate::frames::{Arm, Vec3, quat_from_wxyz, quat_to_wxyz};
use crate::scenario::{Scenario, SensorKind};
use crate::sensor::{Inputs, SensorModel, SensorTruth};
use nalgebra::{Complex, Matrix3, UnitQuaternion, Vector3};
use quantized::{HERMITE7, moments};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;

/// Default confidence of a whole run.
pub const DEFAULT_CONFIDENCE: f64 = 0.99;

/// All checks of a run.
#[derive(Debug, Clone, Serialize)]
pub struct Validation {
    /// Confidence of the whole run.
    pub confidence: f64,
    /// Confidence of each check (Sidak).
    pub per_check_confidence: f64,
    /// The checks (`{check, estimate, truth, tolerance, pass, note}` each).
    #[serde(serialize_with = "check::serialize_validation_checks")]
    pub checks: Vec<Check>,
    /// Injected terms these data cannot check, each with the reason (`{check, reason}`).
    #[serde(serialize_with = "terms::serialize_not_applicable")]
    pub not_applicable: Vec<Check>,
}

impl Validation {
    /// True if every check passed.
    pub fn passed(&self) -> bool {
        self.checks.iter().all(Check::passed)
    }
}

fn normal_cdf(x: f64) -> f64 {
    0.5 * libm::erfc(-x / std::f64::consts::SQRT_2)
}

fn bisect(f: impl Fn(f64) -> f64, target: f64, mut lo: f64, mut hi: f64) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        let before = (lo, hi);
        if f(mid) < target {
            lo = mid
        } else {
            hi = mid
        }
        // A fixed point of the halving (see `estimate::allan::chi2_quantile`): the
        // remaining halvings would not move the bracket.
        if (lo.to_bits(), hi.to_bits()) == (before.0.to_bits(), before.1.to_bits()) {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// Two-sided normal quantile: `P(|Z| <= z) = p`.
pub fn z_two_sided(p: f64) -> f64 {
    bisect(|z| 2.0 * normal_cdf(z) - 1.0, p, 0.0, 40.0)
}

/// Quantile of the chi-square distribution with 3 degrees of freedom.
pub fn chi2_3_quantile(p: f64) -> f64 {
    let cdf = |x: f64| {
        libm::erf((x / 2.0).sqrt()) - (2.0 * x / std::f64::consts::PI).sqrt() * (-x / 2.0).exp()
    };
    bisect(cdf, p, 0.0, 1e4)
}

/// The arm's imperfections as the validation sees them (from the dataset's validated
/// scenario): repeatability, and the settling oscillation at each window's start.
struct ArmErrors<'a> {
    repeatability_rad: f64,
    settling: Option<crate::scenario::Settling>,
    segments: &'a [crate::scenario::Segment],
    /// Each segment's start, ns from the run's start (for the window's first sample).
    bounds: Vec<i64>,
}

impl<'a> ArmErrors<'a> {
    fn of(scenario: &'a Scenario) -> ArmErrors<'a> {
        ArmErrors {
            repeatability_rad: scenario.arm.repeatability_rad,
            settling: scenario.arm.settling,
            segments: &scenario.arm.segments,
            bounds: scenario.arm.boundaries_ns(),
        }
    }

    /// Amplitude of the settling rate (deg/s) at the start of segment `index`'s window: a
    /// bound of what is left of the oscillation's rate inside the window.
    fn settling_rate_bound_dps(&self, index: u64) -> f64 {
        let Some(s) = self.settling else {
            return 0.0;
        };
        let start_s = self
            .segments
            .get(index as usize)
            .map_or(0.0, |seg| seg.acquire_ns[0] as f64 / 1e9);
        let env = s.amplitude_rad * (-start_s / s.decay_s).exp();
        let w = 2.0 * std::f64::consts::PI * s.frequency_hz;
        (env * (w + 1.0 / s.decay_s)).to_degrees()
    }

    /// The settling angle `a(t) = A e^(-t/tau) sin(2 pi f t)` averaged over the `count`
    /// samples of segment `index`'s window (spaced `1/rate_hz` from the window's start):
    /// what the window's MEAN sees of it. The oscillation is deterministic in time (only
    /// its axis is drawn), so this is an exact sum, not a bound: the amplitude at the
    /// window's start is a bound on the angle inside the window, far above its mean
    /// (an oscillation averages out over its periods).
    fn settling_window(&self, index: u64, count: f64, rate_hz: f64) -> SettlingWindow {
        let Some(s) = self.settling else {
            return SettlingWindow::default();
        };
        if count < 1.0 || rate_hz.is_nan() || rate_hz <= 0.0 {
            return SettlingWindow::default();
        }
        // The first sample of the window on the run's sample grid, from the segment's
        // start (the oscillation's time origin), as the generator times it.
        let i = index as usize;
        let (Some(seg), Some(&start_ns)) = (self.segments.get(i), self.bounds.get(i)) else {
            return SettlingWindow::default();
        };
        let k = first_sample_at(start_ns + seg.acquire_ns[0], rate_hz);
        let t0 = (crate::time::sample_time_ns(k, rate_hz) - start_ns) as f64 * 1e-9;
        let dt = 1.0 / rate_hz;
        let w = 2.0 * std::f64::consts::PI * s.frequency_hz;
        // a(t) = A Im(e^(c t)), c = -1/tau + i w; its derivatives are A Im(c^k e^(c t)).
        let c = Complex::new(-1.0 / s.decay_s, w);
        let sum1 = geometric_sum(c, t0, dt, count);
        let sum2 = geometric_sum(c * 2.0, t0, dt, count);
        let decay_sum = geometric_sum(Complex::new(-2.0 / s.decay_s, 0.0), t0, dt, count).re;
        let a = s.amplitude_rad;
        // Im(u)^2 = (|u|^2 - Re(u^2)) / 2 for u = c^k e^(c t).
        let mean_sq = |ck: Complex<f64>| {
            (a * a * (ck.norm_sqr() * decay_sum - (ck * ck * sum2).re) / (2.0 * count)).max(0.0)
        };
        let one = Complex::new(1.0, 0.0);
        SettlingWindow {
            mean_angle_rad: a * sum1.im / count,
            mean_rate_rad_s: a * (c * sum1).im / count,
            mean_accel_rad_s2: a * (c * c * sum1).im / count,
            mean_sq_angle_rad2: mean_sq(one),
            mean_sq_rate_rad2_s2: mean_sq(c),
        }
    }
}

/// The index of the first sample at or after `t_ns` on the sample grid of `rate_hz`
/// ([`crate::time::sample_time_ns`], as the generator times samples).
fn first_sample_at(t_ns: i64, rate_hz: f64) -> u64 {
    let mut k = ((t_ns as f64 * rate_hz / 1e9).floor() as u64).saturating_sub(1);
    while crate::time::sample_time_ns(k, rate_hz) < t_ns {
        k += 1;
    }
    k
}

/// `sum_(k < n) e^(c (t0 + k dt))`, in closed form (`n` may be millions).
fn geometric_sum(c: Complex<f64>, t0: f64, dt: f64, n: f64) -> Complex<f64> {
    // e^u - 1 without cancellation for small u.
    let exp_m1 = |u: Complex<f64>| {
        let half = (u.im / 2.0).sin();
        Complex::new(
            u.re.exp_m1() * u.im.cos() - 2.0 * half * half,
            u.re.exp() * u.im.sin(),
        )
    };
    let den = exp_m1(c * dt);
    let ratio = if den.norm() > 0.0 {
        exp_m1(c * (dt * n)) / den
    } else {
        Complex::new(n, 0.0)
    };
    (c * t0).exp() * ratio
}

/// The settling oscillation as a window's samples see it (means over the window).
#[derive(Debug, Default, Clone, Copy)]
struct SettlingWindow {
    /// Mean of the angle, rad.
    mean_angle_rad: f64,
    /// Mean of its rate, rad/s.
    mean_rate_rad_s: f64,
    /// Mean of its angular acceleration, rad/s^2.
    mean_accel_rad_s2: f64,
    /// Mean of the angle squared, rad^2.
    mean_sq_angle_rad2: f64,
    /// Mean of the rate squared, rad^2/s^2.
    mean_sq_rate_rad2_s2: f64,
}

/// A segment's predicted mean per axis and the variance of its observed mean, and the
/// expected within-segment variance, its variance across offsets and fourth moment.
#[derive(Clone)]
pub(crate) struct Predicted {
    /// Bound on the variance the settling residual adds inside the window.
    pub(crate) settling_var: Vector3<f64>,
    pub(crate) mean: Vector3<f64>,
    /// Variance of the observed mean, its arithmetic floor (`floor_var`) included.
    pub(crate) var_of_mean: Vector3<f64>,
    /// The arithmetic floor's share of `var_of_mean` ([`check::ArithmeticFloor`]): a
    /// bound taken as a variance, part of every spread and of nothing predicted.
    pub(crate) floor_var: Vector3<f64>,
    pub(crate) var: Vector3<f64>,
    pub(crate) var_of_var: Vector3<f64>,
    pub(crate) m4: Vector3<f64>,
    /// Variance of the per-segment rotation of the arm (repeatability plus the settling
    /// bound's half), rad^2 per axis of A: for consumers that need the full covariance
    /// `rot_var (|x|^2 I - x x^T)` of a rotated input rather than its per-axis part.
    pub(crate) rot_var: f64,
    /// Variance of the drift per segment, per sensor axis.
    pub(crate) drift_var: Vector3<f64>,
    /// The random walk's spread inside the window, its first Karhunen-Loeve term: that
    /// weight times a chi-square with one degree of freedom, per axis.
    pub(crate) rw_chi1: Vector3<f64>,
    /// Variance of the per-segment input offset `r` per sensor axis, as the quadrature
    /// above used it.
    pub(crate) r_var: Vector3<f64>,
    /// Output low-pass filter (physics): variance of the filtered white noise per axis,
    /// and `D - 1` with `D = 1 + 2 sum_(k<n) (1 - k/n) r_k` the variance inflation of a
    /// window mean of it (0 without a filter: white noise).
    pub(crate) corr_var: Vector3<f64>,
    pub(crate) corr_excess: f64,
    /// `1 + 2 sum r_k^2`: inflation of the variance of a sum of squares (1 without a filter).
    pub(crate) square_sum_factor: f64,
    /// The deterministic chain's own variance over the window's samples (physics terms,
    /// a rate that changes), per axis: part of `var` (the spread about the mean), not of
    /// the mean's error; `var_of_mean` holds it divided by the count.
    pub(crate) det_var: Vector3<f64>,
}

/// The optional physics terms as the prediction needs them: the resolved scenario (for
/// the commanded motion and time of every used sample) and the stage of the generator.
pub(crate) struct PhysicsContext<'a> {
    scenario: &'a Scenario,
    bounds: Vec<i64>,
    stage: crate::sensor::physics::Stage,
    lever_arm_norm_m: f64,
}

impl<'a> PhysicsContext<'a> {
    /// `None` when every physics term is off and nothing else needs the window's own
    /// samples.
    ///
    /// A gyroscope with g-sensitivity or a bias field needs them too: during a rotation
    /// the gravity both act on turns, so the segment's mean is the chain averaged over the
    /// window (linear in the acceleration for g-sensitivity, not for the field), not the
    /// chain at one pose.
    fn of(
        kind: SensorKind,
        truth: &SensorTruth,
        scenario: &'a Scenario,
    ) -> Option<PhysicsContext<'a>> {
        let gravity_dependent = kind == SensorKind::Gyroscope
            && (truth.bias_field.degree >= 2
                || truth.g_sensitivity.iter().flatten().any(|v| *v != 0.0));
        if !crate::sensor::physics::any_on(truth) && !gravity_dependent {
            return None;
        }
        let stage =
            crate::sensor::physics::Stage::including_off(kind, truth, scenario.gravity_mps2);
        Some(PhysicsContext {
            bounds: scenario.arm.boundaries_ns(),
            scenario,
            stage,
            lever_arm_norm_m: Vector3::from(truth.lever_arm_m).norm(),
        })
    }

    /// Mean and variance over segment `index`'s used samples of the deterministic chain
    /// with the physics terms, at the commanded motion and each sample's own time.
    fn window(
        &self,
        model: &SensorModel,
        index: u64,
        scratch: &mut Vec<f64>,
    ) -> Option<(Vector3<f64>, Vector3<f64>)> {
        let i = index as usize;
        let seg = self.scenario.arm.segments.get(i)?;
        let t0 = self.bounds[i];
        let (a0, a1) = (t0 + seg.acquire_ns[0], t0 + seg.acquire_ns[1]);
        let rate = model.rate_hz;
        let mut k = first_sample_at(a0, rate);
        let (mut n, mut mean, mut m2) = (0.0, Vector3::zeros(), Vector3::zeros());
        loop {
            let t = crate::time::sample_time_ns(k, rate);
            if t >= a1 {
                break;
            }
            let y = crate::sensor::physics::commanded_chain(
                &self.stage,
                model,
                &self.scenario.arm,
                &self.bounds,
                i,
                t,
                scratch,
            );
            n += 1.0;
            let d = y - mean;
            mean += d / n;
            m2 += d.component_mul(&(y - mean));
            k += 1;
        }
        (n > 0.0).then(|| (mean, m2 / n))
    }

    /// Samples from the start of segment `index` to its window's start.
    fn samples_before_window(&self, index: u64, rate_hz: f64) -> f64 {
        self.scenario
            .arm
            .segments
            .get(index as usize)
            .map(|s| (s.acquire_ns[0] as f64 * 1e-9 * rate_hz).floor())
            .unwrap_or(0.0)
    }
}

fn predict(
    data: &SensorData,
    truth: &SensorTruth,
    kind: SensorKind,
    arm: &ArmErrors,
    duration_s: f64,
    phys: Option<&PhysicsContext>,
) -> Vec<Predicted> {
    let model = SensorModel::new(kind, truth);
    let r_sa = truth.r_sa();
    let drift_var: [f64; 3] = std::array::from_fn(|j| {
        truth.bias_instability.std[j].powi(2) + truth.random_walk[j].powi(2) * duration_s / 2.0
    });
    // Each segment's prediction depends on that segment alone (the scratch buffer is
    // working space): in parallel, collected in order.
    data.segments
        .par_iter()
        .map_init(Vec::new, |scratch, s| {
            let x = s.mean_true;
            let gravity = match kind {
                SensorKind::Accelerometer => x.normalize(),
                SensorKind::Gyroscope => {
                    crate::estimate::tilt::gravity_in_arm(s.phi_deg, s.psi_deg, s.theta_deg)
                }
            };
            let inp = Inputs {
                x_a: Vec3::<Arm>::from_raw(x),
                gravity_dir_a: Vec3::from_raw(gravity),
                accel_a: Vec3::from_raw(gravity),
            };
            // With physics terms on, the chain is averaged over the window's own samples
            // (lever arm, Earth rate and temperature vary with motion and time); its spread
            // inside the window is extra within-segment variance.
            let (y, det_var) = match phys.and_then(|c| c.window(&model, s.segment, scratch)) {
                Some(w) => w,
                None => (model.deterministic(&inp, scratch), Vector3::zeros()),
            };
            let n = s.count as f64;
            // The output filter: white noise of variance sigma^2 comes out with
            // sigma^2 rho (closed form), correlated; a window of n of its samples has the
            // dof and mean inflation of `LowpassTruth`. Its step response after a move
            // is bounded at the window start by 2 range (1 + n0) p^n0.
            let lpf = truth.lowpass.as_ref();
            let rho = lpf.map(|l| l.noise_variance_ratio()).unwrap_or(1.0);
            let corr_excess = lpf
                .map(|l| (n - l.effective_dof(s.count)) - 1.0)
                .unwrap_or(0.0);
            let square_sum_factor = lpf.map(|l| l.square_sum_factor()).unwrap_or(1.0);
            let transient = match (lpf, phys) {
                (Some(l), Some(c)) => {
                    let n0 = c.samples_before_window(s.segment, truth.rate_hz);
                    2.0 * truth.range * (1.0 + n0) * l.pole.powf(n0)
                }
                _ => 0.0,
            };
            // Drift moves inside a long window too: a random walk K spreads about its mean
            // by K^2 T / 6 over T seconds, a Gauss-Markov term (std q, time tau) by
            // q^2 (1 - 2 tau/T + 2 (tau/T)^2 (1 - e^(-T/tau))). Taken as extra noise.
            // One realisation of that spread is itself uncertain. For a random walk it is
            // K^2 T sum_k lambda_k chi2_1 with lambda_k = 1/(k pi)^2 (Karhunen-Loeve of a
            // Brownian path about its mean: E = 1/6, Var = 1/45), heavily skewed: the
            // first term (61% of the mean) is kept as a chi-square with one degree of
            // freedom (`rw_chi1`), the rest (mean 1/6 - 1/pi^2, sd 0.041) as normal, sd
            // 0.247 of the mean. For Gauss-Markov about sqrt(2 tau/T) of it, normal.
            let window_s = n / truth.rate_hz;
            let mut drift_within_sd = [0.0f64; 3];
            let mut rw_chi1 = [0.0f64; 3];
            let sigma_eff: [f64; 3] = std::array::from_fn(|j| {
                let (q, tau) = (
                    truth.bias_instability.std[j],
                    truth.bias_instability.correlation_time_s[j],
                );
                let gm = if q > 0.0 && tau > 0.0 {
                    let r = tau / window_s;
                    q * q * (1.0 - 2.0 * r + 2.0 * r * r * (1.0 - (-1.0 / r).exp())).max(0.0)
                } else {
                    0.0
                };
                let rw = truth.random_walk[j].powi(2) * window_s / 6.0;
                let gm_sd = if tau > 0.0 {
                    gm * (2.0 * tau / window_s).sqrt().min(1.0)
                } else {
                    0.0
                };
                drift_within_sd[j] = (0.041 * rw * 6.0).hypot(gm_sd);
                rw_chi1[j] = truth.random_walk[j].powi(2) * window_s / std::f64::consts::PI.powi(2);
                if phys.is_some() {
                    (truth.noise_std[j].powi(2) * rho + rw + gm + det_var[j]).sqrt()
                } else {
                    (truth.noise_std[j].powi(2) + rw + gm).sqrt()
                }
            });
            let mut p = Predicted {
                mean: Vector3::zeros(),
                var_of_mean: Vector3::zeros(),
                floor_var: Vector3::zeros(),
                var: Vector3::zeros(),
                var_of_var: Vector3::zeros(),
                m4: Vector3::zeros(),
                settling_var: Vector3::zeros(),
                rot_var: 0.0,
                drift_var: Vector3::from(drift_var),
                rw_chi1: Vector3::from(rw_chi1),
                r_var: Vector3::zeros(),
                corr_var: Vector3::from(truth.noise_std.map(|v| v * v * rho)),
                corr_excess,
                square_sum_factor,
                det_var,
            };
            let settle_dps = arm.settling_rate_bound_dps(s.segment);
            // What the window's mean sees of the oscillation (exact sums over its samples;
            // the amplitude above bounds the rate inside the window, not its mean).
            let sw = arm.settling_window(s.segment, n, truth.rate_hz);
            // A lever arm turns the settling oscillation into acceleration: at most
            // (alpha_s + omega_s^2 + 2 |omega| omega_s) |r| / g with the oscillation's rate
            // and angular-acceleration bounds omega_s, alpha_s = omega_s (2 pi f + 1/tau).
            let lever_settle_g = match (phys, arm.settling) {
                (Some(c), Some(settling)) if c.lever_arm_norm_m > 0.0 => {
                    let ws = settle_dps.to_radians();
                    let alpha = ws
                        * (2.0 * std::f64::consts::PI * settling.frequency_hz
                            + 1.0 / settling.decay_s);
                    let w = s.rate_dps.to_radians().abs();
                    (alpha + ws * ws + 2.0 * w * ws) * c.lever_arm_norm_m / c.scenario.gravity_mps2
                }
                _ => 0.0,
            };
            // Its window mean: (a''_mean e) x r + a'^2_mean (e (e.r) - r) + the cross term
            // with the commanded rate, 2 |omega| a'_mean, over g. The axis e is uniform on
            // the sphere: E[(e x r)_j^2] <= |r|^2 / 3; the second term's mean
            // -2/3 a'^2_mean r is the same in every segment of one window layout (a shared
            // offset, the fit's bias), its part that varies, (e e^T - I/3) r, has
            // E[_j^2] = (r_j^2 + 3 |r|^2) / 45 <= 4/45 |r|^2 (r's direction in S is not
            // at hand: the upper values); the cross term of the two is odd in e (0).
            let lever_mean_var_g2 = match (phys, arm.settling) {
                (Some(c), Some(_)) if c.lever_arm_norm_m > 0.0 => {
                    let w = s.rate_dps.to_radians().abs();
                    let r_g = c.lever_arm_norm_m / c.scenario.gravity_mps2;
                    ((sw.mean_accel_rad_s2.abs() + 2.0 * w * sw.mean_rate_rad_s.abs()).powi(2)
                        / 3.0
                        + sw.mean_sq_rate_rad2_s2.powi(2) * 4.0 / 45.0)
                        * r_g
                        * r_g
                }
                _ => 0.0,
            };
            // The segment's rotation error per axis of A: repeatability plus the window's
            // mean settling angle along a uniform axis (E[e_j^2] = 1/3).
            p.rot_var = arm.repeatability_rad.powi(2) + sw.mean_angle_rad.powi(2) / 3.0;
            for j in 0..3 {
                // A small rotation of the input moves sensor axis j by its angle times the
                // input's part perpendicular to that axis: the component along axis j is
                // that of R_SA x_A, not of x_A (they differ for a large mount rotation).
                let xj = (r_sa * x)[j];
                let perp = (x.norm_squared() - xj * xj).max(0.0);
                // A gyroscope sees the oscillation's rate a'(t) e: inside the window it
                // spreads by at most the rate's own spread (|e_j| <= 1); the window's mean
                // of it is the exact mean rate along a uniform axis (E[e_j^2] = 1/3).
                let (rate_within, rate_of_mean) = if kind == SensorKind::Gyroscope {
                    let spread = (sw.mean_sq_rate_rad2_s2 - sw.mean_rate_rad_s.powi(2)).max(0.0);
                    (
                        spread * 1f64.to_degrees().powi(2),
                        sw.mean_rate_rad_s.to_degrees().powi(2) / 3.0,
                    )
                } else {
                    (0.0, 0.0)
                };
                // Inside the window the angle spreads about its mean by at most its own
                // spread times perp (|e x x|_j^2 <= perp): the bound the noise check uses.
                let angle_within =
                    (sw.mean_sq_angle_rad2 - sw.mean_angle_rad.powi(2)).max(0.0) * perp;
                p.settling_var[j] = angle_within + rate_within;
                // The window's mean rotated the input by the mean angle about e (first
                // order, E[(e x x)_j^2] = perp / 3) and by the second-order
                // -(mean a^2 / 2) (I - e e^T) x: its mean -(mean a^2 / 3) x scales every
                // input alike (the fit's scale takes it), its varying part
                // (mean a^2 / 2) (e e^T - I/3) x has E[_j^2] <= 4/45 |x|^2 (odd cross
                // term): the second moment of both, taken as the segment's offset variance.
                let mut offset_var = sw.mean_angle_rad.powi(2) / 3.0 * perp
                    + (sw.mean_sq_angle_rad2 / 2.0).powi(2) * 4.0 / 45.0 * x.norm_squared()
                    + rate_of_mean;
                if phys.is_some() {
                    p.settling_var[j] += lever_settle_g.powi(2) / 2.0;
                    offset_var += lever_mean_var_g2 + transient.powi(2);
                }
                let r_std =
                    (arm.repeatability_rad.powi(2) * perp + offset_var + drift_var[j]).sqrt();
                p.r_var[j] = r_std * r_std;
                let ms: Vec<(f64, quantized::Moments)> = HERMITE7
                    .iter()
                    .map(|(z, w)| (*w, moments(&model.adc, y[j] + r_std * z, sigma_eff[j])))
                    .collect();
                let mean = ms.iter().map(|(w, m)| w * m.mean).sum::<f64>();
                let var = ms.iter().map(|(w, m)| w * m.var).sum::<f64>();
                p.mean[j] = mean;
                p.var[j] = var;
                p.var_of_mean[j] = ms
                    .iter()
                    .map(|(w, m)| w * (m.mean - mean).powi(2))
                    .sum::<f64>()
                    + var / n
                    + p.corr_excess * p.corr_var[j] / n;
                let magnitude = x.amax().max(y.amax()).max(mean.abs());
                let reach = check::ArithmeticFloor::chain_reach(magnitude, s.true_span.amax());
                p.floor_var[j] = check::ArithmeticFloor::mean_roundoff(n, magnitude).powi(2)
                    + check::ArithmeticFloor::quantization_var(
                        &model.adc,
                        y[j],
                        sigma_eff[j] + r_std,
                        reach,
                    );
                p.var_of_mean[j] += p.floor_var[j];
                p.var_of_var[j] = ms
                    .iter()
                    .map(|(w, m)| w * (m.var - var).powi(2))
                    .sum::<f64>()
                    + drift_within_sd[j].powi(2);
                p.m4[j] = ms.iter().map(|(w, m)| w * m.m4).sum::<f64>();
            }
            p
        })
        .collect()
}

pub(crate) fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// What a correct estimator converges to on one sensor's (steady) segments, given the
/// manifest's truth, and the spread of what it sees: the shared ground of every check,
/// whoever made the estimate (imubench's own [`validate`] and [`crate::score`]).
#[derive(Clone)]
pub struct Prediction {
    pub(crate) kind: SensorKind,
    pub(crate) pred: Vec<Predicted>,
    pub(crate) truths: Vec<Vector3<f64>>,
    pub(crate) pred_means: Vec<Vector3<f64>>,
    pub(crate) injected: UnitQuaternion<f64>,
    /// The rotation Horn converges to (Horn on the predicted means), if determined.
    pub(crate) converged: Option<UnitQuaternion<f64>>,
    /// Horn's small-angle error covariance (left perturbation in S), radians^2.
    pub(crate) horn_cov: Matrix3<f64>,
    /// `sqrt(lambda_max(horn_cov))`, radians.
    pub(crate) horn_sd_rad: f64,
    pub(crate) truth_quat: [f64; 4],
    /// Used samples per segment.
    pub(crate) counts: Vec<f64>,
    /// True when a physics term is on (the prediction then includes it: a dataset's
    /// scenario always validates, so its motion and times are known).
    pub(crate) physics: bool,
    /// The drift's covariance across segments, where there is drift and the scenario
    /// gives the segments' times.
    pub(crate) drift_across: Option<DriftAcross>,
}

/// The drift shared by segments: a random walk started at zero and a stationary
/// Gauss-Markov process, seen at each segment's window middle. The per-segment variance
/// in [`Predicted`] treats drift as independent between segments; a fit over segments
/// (the full calibration's bias, above all) sees its common part, which does not average
/// out: `Cov(d_i, d_k) = K^2 min(t_i, t_k) + q^2 e^(-|t_i - t_k| / tau)` per axis.
#[derive(Clone)]
pub(crate) struct DriftAcross {
    /// Window middle of each segment, seconds from the start.
    pub(crate) t_s: Vec<f64>,
    /// Per axis `(K, q, tau)`.
    pub(crate) terms: [(f64, f64, f64); 3],
}

impl DriftAcross {
    fn of(truth: &SensorTruth, data: &SensorData, scn: &Scenario) -> Option<Self> {
        let terms: [(f64, f64, f64); 3] = std::array::from_fn(|j| {
            (
                truth.random_walk[j],
                truth.bias_instability.std[j],
                truth.bias_instability.correlation_time_s[j],
            )
        });
        if terms.iter().all(|(k, q, _)| *k == 0.0 && *q == 0.0) {
            return None;
        }
        let bounds = scn.arm.boundaries_ns();
        let t_s = data
            .segments
            .iter()
            .map(|s| {
                let i = s.segment as usize;
                let seg = scn.arm.segments.get(i)?;
                let mid = bounds[i] + (seg.acquire_ns[0] + seg.acquire_ns[1]) / 2;
                Some(mid as f64 * 1e-9)
            })
            .collect::<Option<Vec<f64>>>()?;
        Some(DriftAcross { t_s, terms })
    }

    /// `Cov(d_i, d_k)` on axis `j`.
    pub(crate) fn cov(&self, j: usize, i: usize, k: usize) -> f64 {
        let (kk, q, tau) = self.terms[j];
        let (a, b) = (self.t_s[i], self.t_s[k]);
        let gm = if q > 0.0 && tau > 0.0 {
            q * q * (-(a - b).abs() / tau).exp()
        } else {
            0.0
        };
        kk * kk * a.min(b) + gm
    }
}

impl Prediction {
    /// What a correct estimator converges to on `data`'s segments (steady ones) of sensor
    /// `kind`, given its injected `truth` and the manifest's scenario.
    pub fn new(
        kind: SensorKind,
        data: &SensorData,
        truth: &SensorTruth,
        scenario: &Scenario,
    ) -> Prediction {
        let duration_s = data.rows as f64 / truth.rate_hz;
        let phys = PhysicsContext::of(kind, truth, scenario);
        let physics = crate::sensor::physics::any_on(truth);
        let pred = predict(
            data,
            truth,
            kind,
            &ArmErrors::of(scenario),
            duration_s,
            phys.as_ref(),
        );
        let truths: Vec<Vector3<f64>> = data.segments.iter().map(|s| s.mean_true).collect();
        let pred_means: Vec<Vector3<f64>> = pred.iter().map(|p| p.mean).collect();
        let injected = truth.r_sa();
        let converged = horn::horn(&truths, &pred_means).ok();
        let mut prediction = Prediction {
            kind,
            pred,
            truths,
            pred_means,
            injected,
            converged,
            horn_cov: Matrix3::zeros(),
            horn_sd_rad: 0.0,
            truth_quat: truth.misalignment_quat,
            counts: data.segments.iter().map(|s| s.count as f64).collect(),
            physics,
            drift_across: DriftAcross::of(truth, data, scenario),
        };
        if let Some(r_conv) = converged {
            prediction.horn_cov = prediction.horn_covariance(&r_conv);
            let lambda_max = prediction.horn_cov.symmetric_eigenvalues().max().max(0.0);
            prediction.horn_sd_rad = lambda_max.sqrt();
        }
        prediction
    }

    /// Horn's small-angle error covariance about `r_conv` (left perturbation in S):
    /// `C = H^-1 B H^-1`, `H = sum A_i^T A_i`, `A_i = -[R t_i]x`, and
    /// `B = sum_i sum_k A_i^T Cov(eps_i, eps_k) A_k` over the segment means' errors.
    /// Drift shared by segments (a random walk, a Gauss-Markov term of a minute) makes
    /// `Cov(eps_i, eps_k)` non-zero off the diagonal: on a grid visited in order of
    /// elevation a slow drift looks like a rotation and does not average out over the
    /// poses, so the cross terms are taken in full (as the calibration's covariance does),
    /// up to [`calibration::MAX_SEGMENTS_DRIFT_ACROSS`] segments.
    fn horn_covariance(&self, r_conv: &UnitQuaternion<f64>) -> Matrix3<f64> {
        let a: Vec<Matrix3<f64>> = self.truths.iter().map(|t| -skew(&(r_conv * t))).collect();
        let h: Matrix3<f64> = a.iter().map(|a| a.transpose() * a).sum();
        let h_inv = h.try_inverse().unwrap_or_else(Matrix3::zeros);
        let across = self
            .drift_across
            .as_ref()
            .filter(|_| self.pred.len() <= calibration::MAX_SEGMENTS_DRIFT_ACROSS);
        let mut b = Matrix3::zeros();
        match across {
            None => {
                for (a, p) in a.iter().zip(&self.pred) {
                    b += a.transpose() * Matrix3::from_diagonal(&p.var_of_mean) * a;
                }
            }
            Some(d) => {
                let errors: [calibration::SegmentErrors; 3] =
                    std::array::from_fn(|j| calibration::SegmentErrors::of(self, j, Some(d)));
                for (i, ai) in a.iter().enumerate() {
                    let own = Vector3::from_fn(|j, _| errors[j].independent[i]);
                    // y_i = sum_k Cov(eps_i, eps_k) A_k, one sensor axis (row) at a time.
                    let mut y = Matrix3::from_diagonal(&own) * ai;
                    for (k, ak) in a.iter().enumerate() {
                        let c = Vector3::from_fn(|j, _| errors[j].common(d, j, i, k));
                        y += Matrix3::from_diagonal(&c) * ak;
                    }
                    b += ai.transpose() * y;
                }
            }
        }
        let c = h_inv * b * h_inv;
        // Symmetric up to rounding; the eigenvalues want it exactly so.
        0.5 * (c + c.transpose())
    }

    /// What the affine least-squares calibration (no bias field, no g-sensitivity)
    /// converges to on these segments, with its covariance: the reference of an external
    /// scale, non-orthogonality, bias or full-calibration rotation.
    ///
    /// # Errors
    /// [`calibration::CalibrationError`] when the segments do not determine it.
    pub fn affine_calibration(
        &self,
    ) -> Result<calibration::Converged, calibration::CalibrationError> {
        calibration::Converged::new(self, 0, None)
    }

    /// The bias as the count-weighted mean reading over the segments whose true input is
    /// zero (a gyroscope's holds), per axis: what that estimator converges to (the mean of
    /// the predicted means, which keeps whatever g-sensitivity or bias field the holds do
    /// not average out) and its tolerance; `None` without such a segment. The tolerance is
    /// z(p) times the sd of the weighted mean: from independent segment means, or where
    /// drift is shared across segments the bound `sum w_i sd_i`, which holds for any
    /// correlation between them.
    pub fn static_bias(&self, est: [f64; 3], injected: [f64; 3]) -> Option<Vec<Measurement>> {
        let holds: Vec<usize> = (0..self.truths.len())
            .filter(|&i| self.truths[i] == Vector3::zeros() && self.counts[i] > 0.0)
            .collect();
        let total: f64 = holds.iter().map(|&i| self.counts[i]).sum();
        if holds.is_empty() || total <= 0.0 {
            return None;
        }
        let shared_drift = self.drift_across.is_some();
        Some(
            (0..3)
                .map(|j| {
                    let w = |i: usize| self.counts[i] / total;
                    let truth: f64 = holds.iter().map(|&i| w(i) * self.pred_means[i][j]).sum();
                    let sd = if shared_drift {
                        holds
                            .iter()
                            .map(|&i| w(i) * self.pred[i].var_of_mean[j].max(0.0).sqrt())
                            .sum()
                    } else {
                        holds
                            .iter()
                            .map(|&i| w(i).powi(2) * self.pred[i].var_of_mean[j].max(0.0))
                            .sum::<f64>()
                            .sqrt()
                    };
                    Measurement {
                        injected: Some(injected[j]),
                        id: CheckId::new(self.kind, Estimator::Thesis, Quantity::Bias, Part::Whole)
                            .axis(j),
                        estimate: est[j],
                        truth,
                        tolerance: Tolerance::normal(sd),
                        note: format!(
                            "bias from the {} segments with zero true input alone (the other segments do not determine a calibration): the count-weighted mean of their predicted means; injected {:e} (the difference, {:.3e}, is what g-sensitivity, the bias field and quantization leave in the holds' mean); tolerance z(p) * sd of that mean{}",
                            holds.len(),
                            injected[j],
                            truth - injected[j],
                            if shared_drift {
                                " (bounded for drift shared across segments)"
                            } else {
                                ""
                            }
                        ),
                    }
                })
                .collect(),
        )
    }

    /// Used samples of each segment, in the prediction's order.
    pub fn segment_counts(&self) -> &[f64] {
        &self.counts
    }

    /// The same prediction restricted to the segments at positions `keep` (Horn's
    /// fields stay those of all segments).
    pub(crate) fn subset(&self, keep: &[usize]) -> Prediction {
        let pick = |v: &[Vector3<f64>]| keep.iter().map(|&i| v[i]).collect::<Vec<_>>();
        Prediction {
            pred: keep.iter().map(|&i| self.pred[i].clone()).collect(),
            truths: pick(&self.truths),
            pred_means: pick(&self.pred_means),
            counts: keep.iter().map(|&i| self.counts[i]).collect(),
            drift_across: self.drift_across.as_ref().map(|d| DriftAcross {
                t_s: keep.iter().map(|&i| d.t_s[i]).collect(),
                terms: d.terms,
            }),
            ..self.clone()
        }
    }

    /// A Horn-type misalignment estimate against the rotation Horn converges to; `None`
    /// when that rotation is not determined.
    pub fn horn_misalignment(&self, est: &UnitQuaternion<f64>) -> Option<Measurement> {
        let r_conv = self.converged?;
        Some(Measurement {
            injected: None,
            id: CheckId::new(
                self.kind,
                Estimator::Thesis,
                Quantity::Misalignment,
                Part::Whole,
            ),
            estimate: horn::angle_between(est, &r_conv).to_degrees(),
            truth: 0.0,
            tolerance: Tolerance::rotation(self.horn_sd_rad.to_degrees()),
            note: format!(
                "angle (deg) between Horn's estimate {:?} and the rotation it converges to {:?}; that rotation is {:.4} deg from the injected R_SA {:?} (Horn absorbs the rotation-like part of bias, bias field and non-orthogonality on this grid)",
                quat_to_wxyz(est),
                quat_to_wxyz(&r_conv),
                horn::angle_between(&r_conv, &self.injected).to_degrees(),
                self.truth_quat
            ),
        })
    }

    /// Noise (Eq. 3.1) per axis. The settling residual adds between 0 and its bound of
    /// variance inside the window: the truth is the middle, the half-width a fixed part of
    /// the tolerance. `injected` is the truth's (pre-quantization) noise std per axis.
    pub fn noise_std(&self, est: [f64; 3], injected: [f64; 3], note: &str) -> Vec<Measurement> {
        let total: f64 = self.counts.iter().sum();
        let mut checks = Vec::new();
        for j in 0..3 {
            let (mut v_lo, mut v_hi, mut var_v) = (0.0, 0.0, 0.0);
            // The random walk's first Karhunen-Loeve term, w_i chi2_1 per segment, is
            // independent between segments (disjoint windows, independent increments):
            // the largest stays a chi-square term, the others add 2 w_i^2 to the normal
            // variance (their sum is near normal; counting each as one chi2_1 of the
            // summed weight made the tolerance wide and the check blind to a 5% error).
            let chi1_weights: Vec<f64> = self
                .counts
                .iter()
                .zip(&self.pred)
                .map(|(n, p)| (n - 1.0) * p.rw_chi1[j])
                .collect();
            let chi1 = chi1_weights.iter().fold(0.0, |a: f64, w| a.max(*w));
            var_v += 2.0 * (chi1_weights.iter().map(|w| w * w).sum::<f64>() - chi1 * chi1).max(0.0);
            for (n, p) in self.counts.iter().zip(&self.pred) {
                let n = *n;
                // Filtered (correlated) noise loses D - 1 more degrees of freedom.
                let lost = p.corr_excess * p.corr_var[j];
                v_lo += (n - 1.0) * p.var[j] - lost;
                v_hi += (n - 1.0) * (p.var[j] + p.settling_var[j]) - lost;
                var_v += (n - 1.0) * (p.m4[j] - p.var[j].powi(2)).max(0.0) * p.square_sum_factor
                    + (n - 1.0).powi(2) * p.var_of_var[j];
            }
            let (lo, hi, sd_v) = (
                (v_lo / total).sqrt(),
                (v_hi / total).sqrt(),
                var_v.sqrt() / total,
            );
            let want = 0.5 * (lo + hi);
            checks.push(Measurement {
                injected: Some(injected[j]),
                id: CheckId::new(
                    self.kind,
                    Estimator::Thesis,
                    Quantity::NoiseStd,
                    Part::Whole,
                )
                .axis(j),
                estimate: est[j],
                truth: want,
                tolerance: Tolerance::Gaussian {
                    // The delta method: sd(sqrt V) = sd(V) / (2 sqrt V).
                    normal_sd: if want > 0.0 { sd_v / (2.0 * want) } else { 0.0 },
                    chi3_sd: 0.0,
                    bound: 0.5 * (hi - lo),
                    // The largest segment's chi2_1 term.
                    chi1_scale: if want > 0.0 {
                        chi1 / total / (2.0 * want)
                    } else {
                        0.0
                    },
                },
                note: note.to_string(),
            });
        }
        checks
    }

    /// Bias RMS after mean removal (Tables 3.2, 3.4) per axis; `horn_sd_rad` is the
    /// spread of the re-aligning rotation, 0 when the estimator has none (its Horn
    /// coupling then drops out).
    fn bias_rms_after_mean_removal(&self, est: [f64; 3], horn_sd_rad: f64) -> Vec<Measurement> {
        let mut checks = Vec::new();
        let Some(r_conv) = self.converged else {
            return checks;
        };
        let (pred, truths) = (&self.pred, &self.truths);
        let inv = r_conv.inverse().to_rotation_matrix().into_inner();
        let biases: Vec<Vector3<f64>> = self
            .pred_means
            .iter()
            .zip(truths)
            .map(|(m, t)| inv * m - t)
            .collect();
        let nseg = biases.len() as f64;
        // Horn's rotation comes from the same means: linearised (left perturbation in S,
        // as `horn_cov`), delta = H^-1 sum_i A_i^T eps_i with A_i = -[R t_i]x. The
        // re-aligned bias moves by R^T eps_i - R^T (delta x m_i), so axis j's sum of
        // squared deviations d_ij moves by 2 sum_i c_ij^T eps_i with
        // c_ij = d_ij R e_j - A_i H^-1 w_j, w_j = sum_i d_ij (m_i x R e_j): one delta
        // method over the means, Horn's share correlated with the rest, where a bound of
        // Horn's whole spread times the largest |t| stood before.
        let r = r_conv.to_rotation_matrix().into_inner();
        let a: Vec<Matrix3<f64>> = truths.iter().map(|t| -skew(&(r_conv * t))).collect();
        let h_inv = a
            .iter()
            .map(|a| a.transpose() * a)
            .sum::<Matrix3<f64>>()
            .try_inverse()
            .filter(|_| horn_sd_rad > 0.0);
        // Drift shared by segments (a random walk, a Gauss-Markov term of a minute) makes
        // the segment means' errors correlated: their full covariance per sensor axis,
        // as the calibration uses it. Mean removal takes out their common part, which
        // the prediction must not count; and fewer independent deviations spread the
        // RMS more.
        let across = self
            .drift_across
            .as_ref()
            .filter(|_| pred.len() <= calibration::MAX_SEGMENTS_DRIFT_ACROSS);
        let errors: [calibration::SegmentErrors; 3] =
            std::array::from_fn(|k| calibration::SegmentErrors::of(self, k, across));
        // Cov(eps_i, eps_l) on sensor axis k, and its floor-free part.
        let cov = |k: usize, i: usize, l: usize, with_floor: bool| {
            let e = &errors[k];
            let own = if i == l {
                e.independent[i] - if with_floor { 0.0 } else { e.floor[i] }
            } else {
                0.0
            };
            own + across.map_or(0.0, |d| e.common(d, k, i, l))
        };
        let n = pred.len();
        let pairs: Vec<(usize, usize)> = if across.is_some() {
            (0..n).flat_map(|i| (0..n).map(move |l| (i, l))).collect()
        } else {
            (0..n).map(|i| (i, i)).collect()
        };
        for j in 0..3 {
            let mean = biases.iter().map(|b| b[j]).sum::<f64>() / nseg;
            let r_ej: Vector3<f64> = r.column(j).into_owned();
            let d: Vec<f64> = biases.iter().map(|b| b[j] - mean).collect();
            let hw = h_inv.map(|h| {
                h * d
                    .iter()
                    .zip(&self.pred_means)
                    .map(|(d, m)| *d * m.cross(&r_ej))
                    .sum::<Vector3<f64>>()
            });
            let c: Vec<Vector3<f64>> = (0..n)
                .map(|i| d[i] * r_ej - hw.map_or(Vector3::zeros(), |hw| a[i] * hw))
                .collect();
            // The re-aligned bias on axis j: Cov_b(i, l) = sum_k R_kj^2 Cov_k(i, l) for
            // errors independent across sensor axes. The arm's rotation error is not: it
            // moves the input by theta x t, covariance rot_var (|t|^2 I - t t^T) in A, so
            // axis j of A carries rot_var (|t|^2 - t_j^2), where the per-sensor-axis
            // weights gave rot_var (|t|^2 - sum_k R_kj^2 (R t)_k^2): the same total over
            // the axes, split by the mount (1 deg repeatability on the iPhone 4 grid:
            // 188 mg^2 predicted on z against 130 observed, x the other way).
            let rot_fix: Vec<f64> = truths
                .iter()
                .zip(pred)
                .map(|(t, p)| {
                    let u = r * t;
                    let per_axis: f64 = (0..3).map(|k| r[(k, j)].powi(2) * u[k] * u[k]).sum();
                    p.rot_var * (per_axis - t[j] * t[j])
                })
                .collect();
            let cov_b = |i: usize, l: usize, with_floor: bool| {
                (0..3)
                    .map(|k| r[(k, j)].powi(2) * cov(k, i, l, with_floor))
                    .sum::<f64>()
                    + if i == l { rot_fix[i] } else { 0.0 }
            };
            // E sum (b_i - mean)^2 = sum d_i^2 + tr(C_b) - 1^T C_b 1 / n (floor-free C_b).
            let mut ms: f64 = d.iter().map(|d| d * d).sum();
            let mut var_ms = 0.0;
            for &(i, l) in &pairs {
                let cb = cov_b(i, l, false);
                ms += if i == l { cb } else { 0.0 } - cb / nseg;
                let lin: f64 = (0..3).map(|k| c[i][k] * c[l][k] * cov(k, i, l, true)).sum();
                var_ms += 4.0 * lin + 2.0 * cov_b(i, l, true).powi(2);
            }
            let ms = ms.max(0.0);
            let want = (ms / nseg).sqrt();
            let sd = rms_sd(want, var_ms.sqrt() / nseg);
            checks.push(Measurement {
                injected: None,
                id: CheckId::new(
                    self.kind,
                    Estimator::Thesis,
                    Quantity::BiasRmsAfterMeanRemoval,
                    Part::Whole,
                )
                .axis(j),
                estimate: est[j],
                truth: want,
                tolerance: Tolerance::normal(sd),
                note: "predicted from the re-aligned predicted means plus the noise of each mean; tolerance z(p) * delta-method sd over the means, Horn's re-alignment (from the same means) linearised into it".into(),
            });
        }
        checks
    }
}

/// The sd of an RMS `sqrt(M)` whose mean square `M` is normal about `want^2` with sd
/// `square_sd`. The delta method, `square_sd / (2 want)`, while `want^2 >= square_sd`.
/// Below, it grows without bound (a zero bias RMS, as with `--ideal`, gave 1e287): there
/// `square_sd / (want + sqrt(square_sd))`, which is `sqrt(square_sd)` at `want = 0`, so
/// the width `z sqrt(square_sd)` holds the exact image of the normal interval,
/// `sqrt(want^2 + z square_sd) - want <= sqrt(z square_sd)`, for any `z >= 1`; and
/// `z square_sd / (2 sqrt(square_sd)) >= want` reaches the RMS's floor 0 for `z >= 2`.
/// Continuous at `want^2 = square_sd`; the delta method's region is unchanged.
fn rms_sd(want: f64, square_sd: f64) -> f64 {
    if want * want >= square_sd {
        square_sd / (2.0 * want)
    } else {
        square_sd / (want + square_sd.sqrt())
    }
}

/// The note of imubench's own Eq. 3.1 check.
pub(crate) const NOISE_NOTE: &str = "Eq. 3.1 predicted from exact quantized-Gaussian moments per segment (plus half the settling residual's bound); tolerance z(p) * sampling sd + half that bound";

/// The checks of one sensor's benchmark, their confidence still to be applied.
fn sensor_checks(
    kind: SensorKind,
    data: &SensorData,
    bench: &Benchmark,
    truth: &SensorTruth,
    scenario: &Scenario,
) -> Vec<Measurement> {
    let prediction = Prediction::new(kind, data, truth, scenario);
    let mut checks = Vec::new();
    let est = bench.misalignment_quat.and_then(quat_from_wxyz);
    if let Some(est) = &est {
        checks.extend(prediction.horn_misalignment(est));
    }
    checks.extend(prediction.noise_std(bench.noise_std, truth.noise_std, NOISE_NOTE));
    // Without a rotation estimate the bias RMS carries no rotation spread.
    let horn_sd = if est.is_some() && prediction.converged.is_some() {
        prediction.horn_sd_rad
    } else {
        0.0
    };
    checks
        .extend(prediction.bias_rms_after_mean_removal(bench.bias_rms.after_mean_removal, horn_sd));
    if let Some(cal) = &bench.calibration {
        checks.extend(calibration_checks(
            &prediction,
            cal,
            truth,
            cal.accel_regressors.as_deref(),
        ));
    }
    if prediction.physics {
        for c in &mut checks {
            c.note.push_str(PHYSICS_NOTE);
        }
    }
    checks
}

/// The full calibration's checks; none when its converged fit is not determined.
fn calibration_checks(
    prediction: &Prediction,
    cal: &crate::estimate::calibration::Calibration,
    truth: &SensorTruth,
    accel: Option<&[Vector3<f64>]>,
) -> Vec<Measurement> {
    let degree = cal.bias_field.as_ref().map_or(0, |f| f.degree);
    let sub;
    let prediction = if cal.used.len() == prediction.pred.len() {
        prediction
    } else {
        sub = prediction.subset(&cal.used);
        &sub
    };
    let Ok(conv) = calibration::Converged::new(prediction, degree, accel) else {
        return Vec::new();
    };
    let mut checks = Vec::new();
    if let Some(q) = quat_from_wxyz(cal.misalignment_quat) {
        checks.push(conv.misalignment(Estimator::Calibration, &q, prediction, "full calibration"));
    }
    checks.extend(conv.parameters(
        Estimator::Calibration,
        cal.scale,
        cal.nonorthogonality_rad,
        cal.bias,
        truth,
    ));
    if let Some(f) = &cal.bias_field {
        checks.extend(conv.bias_field(&f.coefficients, &truth.bias_field));
    }
    if let Some(g) = &cal.g_sensitivity {
        checks.extend(conv.g_sensitivity(g, &truth.g_sensitivity));
    }
    checks.extend(conv.residual_rms(cal.residual_bias_rms, prediction));
    checks
}

/// Appended to every check's note when a physics term is on.
pub(crate) const PHYSICS_NOTE: &str = "; physics terms on: the truth is the chain averaged over each window's own samples at the commanded motion and time (lever arm, Earth rate, temperature and a time offset reaching across a segment boundary are part of what the per-segment bias and Horn converge to: these estimators cannot separate them from the sensor's bias), and Eq. 3.1 measures the noise after the output low-pass filter (sigma^2 times its closed-form variance ratio, with the dof lost to its correlation), not the white noise before it";

/// Why `quantity`'s statistic is undefined on `data`'s used samples, if it is: a standard
/// deviation needs two samples in one segment (Eq. 3.1 pools `sum (n_i - 1)` degrees of
/// freedom), a spread over segments two segments. The estimators then report a number
/// (0) that tests nothing, so no check is made of it. (A rotation from fewer than two
/// directions and a calibration from fewer poses than unknowns are refused where they
/// are estimated, with their own reasons.)
fn undefined_reason(data: &SensorData, quantity: Quantity) -> Option<String> {
    let used: u64 = data.segments.iter().map(|s| s.count).sum();
    let dof: u64 = data
        .segments
        .iter()
        .map(|s| s.count.saturating_sub(1))
        .sum();
    let segments = data.segments.iter().filter(|s| s.count > 0).count();
    match quantity {
        Quantity::NoiseStd if dof == 0 => Some(format!(
            "undefined on these data: a standard deviation needs two samples in one segment, and the {segments} used segment(s) hold {used} sample(s) together (0 degrees of freedom)"
        )),
        Quantity::BiasRmsAfterMeanRemoval if segments < 2 => Some(format!(
            "undefined on these data: a spread over segments needs two segments, and {segments} holds used samples"
        )),
        _ => None,
    }
}

/// Splits a sensor's measurements into those whose statistic `data` determines and, for
/// the others, a not-applicable check of their family with the reason.
fn defined_checks(data: &SensorData, checks: Vec<Measurement>) -> (Vec<Measurement>, Vec<Check>) {
    let mut na: Vec<Check> = Vec::new();
    let mut defined = Vec::new();
    for m in checks {
        match undefined_reason(data, m.id.quantity) {
            None => defined.push(m),
            Some(reason) => {
                let family = m.id.with(Part::Whole);
                if !na.iter().any(|c| c.check == family) {
                    na.push(Check::not_made(family, Status::NotApplicable(reason)));
                }
            }
        }
    }
    (defined, na)
}

/// Validates each sensor's benchmark (with the steady segments it was computed on)
/// against the manifest's truth.
pub fn validate(
    truth: &BTreeMap<SensorKind, SensorTruth>,
    scenario: &Scenario,
    benches: &[(SensorData, Benchmark)],
    confidence: f64,
) -> Validation {
    validate_with(
        truth,
        scenario,
        benches,
        (Vec::new(), Vec::new()),
        confidence,
    )
}

/// [`validate`] with further checks made elsewhere (the hand-held calibrations' of
/// [`hand::hand_checks`]) and their checks not made, under the same Sidak correction.
pub fn validate_with(
    truth: &BTreeMap<SensorKind, SensorTruth>,
    scenario: &Scenario,
    benches: &[(SensorData, Benchmark)],
    extra: (Vec<Measurement>, Vec<Check>),
    confidence: f64,
) -> Validation {
    let mut made = extra.0;
    let mut undefined = extra.1;
    for (data, bench) in benches {
        if let Some(t) = truth.get(&data.kind) {
            let (defined, not) =
                defined_checks(data, sensor_checks(data.kind, data, bench, t, scenario));
            made.extend(defined);
            undefined.extend(not);
        }
    }
    made.extend(long_stretch_checks(truth, scenario, benches));
    let (term_checks, terms_na) = terms::term_checks(truth, scenario, benches, &made);
    made.extend(term_checks);
    // A statistic left undefined is listed once, with the reason it is undefined.
    let listed: Vec<(SensorKind, Quantity)> = undefined
        .iter()
        .map(|c| (c.check.sensor, c.check.quantity))
        .collect();
    let mut not_applicable = undefined;
    not_applicable.extend(
        terms_na
            .into_iter()
            .filter(|c| !listed.contains(&(c.check.sensor, c.check.quantity))),
    );
    // Sidak over the checks actually made.
    let (sidak, checks) = check::finish(confidence, made.into_iter().map(Item::Made).collect());
    Validation {
        confidence,
        per_check_confidence: sidak.per_check_confidence,
        checks,
        not_applicable,
    }
}

/// The checks on a long static stretch ([`allan`], [`dead_reckoning`]), for every sensor
/// with truth and such a stretch.
fn long_stretch_checks(
    truth: &BTreeMap<SensorKind, SensorTruth>,
    scenario: &Scenario,
    benches: &[(SensorData, Benchmark)],
) -> Vec<Measurement> {
    let mut out = Vec::new();
    for (data, bench) in benches {
        let Some(t) = truth.get(&data.kind) else {
            continue;
        };
        // Physics terms move the stretch's level (Earth rate, temperature): the chain
        // averaged over the stretch's own samples, as for every other check.
        let phys = PhysicsContext::of(data.kind, t, scenario);
        let model = SensorModel::new(data.kind, t);
        let stretch = |segment: u64, duration: f64| {
            let mut st = allan::Stretch::of(bench, segment, duration)?;
            st.level = phys
                .as_ref()
                .and_then(|c| c.window(&model, segment, &mut Vec::new()))
                .map(|(mean, _)| mean);
            st.filter_time_s = t
                .lowpass
                .as_ref()
                .map_or(0.0, |l| l.order as f64 / (t.rate_hz * -l.pole.ln()));
            Some(st)
        };
        if let Some(a) = &bench.allan {
            let duration = a.samples as f64 / a.rate_hz;
            if let Some(st) = stretch(a.segment, duration) {
                out.extend(allan::allan_checks(data.kind, t, a, &st));
            }
        }
        if let Some(dr) = &bench.dead_reckoning
            && let Some(st) = stretch(dr.segment, dr.duration_s)
        {
            let noise = allan::axis_noise(data.kind, t, &st);
            out.extend(dead_reckoning::drift_checks(&noise, dr));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed-form sum equals the sum term by term, for the settling oscillation's
    /// exponents (the angle's, twice it, the envelope's squared), a tiny exponent (the
    /// `exp_m1` path) and zero (the count itself), from 1 to 5000 terms. Tolerance: each
    /// of the `n` terms and the closed form carry a few ulp, so 1e-12 of the sum of the
    /// terms' moduli. Power: the sum without its first term is far outside it.
    #[test]
    fn the_geometric_sum_equals_the_sum_of_its_terms() {
        let (decay_s, w) = (0.2, 2.0 * std::f64::consts::PI * 2.5);
        let c = Complex::new(-1.0 / decay_s, w);
        for exponent in [
            c,
            c * 2.0,
            Complex::new(-2.0 / decay_s, 0.0),
            Complex::new(1e-9, -3e-9),
            Complex::new(0.0, 0.0),
        ] {
            for (t0, dt) in [(0.1, 0.01), (0.0, 0.005), (0.35, 1.0 / 3.0)] {
                for n in [1usize, 2, 7, 100, 5000] {
                    let term = |k: usize| (exponent * (t0 + k as f64 * dt)).exp();
                    let direct: Complex<f64> = (0..n).map(term).sum();
                    let scale: f64 = (0..n).map(|k| term(k).norm()).sum();
                    let got = geometric_sum(exponent, t0, dt, n as f64);
                    let what = format!("{exponent} t0 {t0} dt {dt} n {n}");
                    assert!(
                        (got - direct).norm() <= 1e-12 * scale,
                        "{what}: {got} vs {direct}"
                    );
                    let first_left_out = direct - term(0);
                    assert!(
                        (got - first_left_out).norm() > 1e-12 * scale,
                        "{what}: power"
                    );
                }
            }
        }
    }

    /// The bisection as first written, all 200 halvings.
    fn all_200(f: impl Fn(f64) -> f64, target: f64, mut lo: f64, mut hi: f64) -> f64 {
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if f(mid) < target { lo = mid } else { hi = mid }
        }
        0.5 * (lo + hi)
    }

    #[test]
    fn an_rms_width_holds_the_exact_image_of_its_mean_square_interval_and_stays_finite_at_zero() {
        // Size: `[sqrt(max(w^2 - z s, 0)), sqrt(w^2 + z s)]` is what a normal M within z
        // sd of w^2 maps to; the width must reach it above (z >= 1, everywhere) and, in
        // the new region w^2 < s, below (z >= 2). (The delta method's lower side falls
        // short of the exact image by a second-order term, 1% at w^2 = 100 s, z = 4.5.)
        let square_sd: f64 = 1e-8;
        for ratio in [0.0_f64, 1e-6, 0.1, 0.5, 0.99, 1.0, 1.5, 4.0, 100.0] {
            let want = (ratio * square_sd).sqrt();
            let sd = rms_sd(want, square_sd);
            assert!(sd.is_finite() && sd > 0.0, "{ratio}: {sd}");
            for z in [1.0, 2.0, 3.0, 4.5] {
                let above = (want * want + z * square_sd).sqrt() - want;
                assert!(
                    z * sd >= above * (1.0 - 1e-12),
                    "{ratio} z={z}: {} < {above}",
                    z * sd
                );
                if z >= 2.0 && ratio < 1.0 {
                    let below = want - (want * want - z * square_sd).max(0.0).sqrt();
                    assert!(z * sd >= below * (1.0 - 1e-12), "{ratio} z={z} below");
                }
            }
        }
        // A zero RMS of a mean square with sd s: sqrt(s), no overflow (1e287 stood here).
        assert!((rms_sd(0.0, 1e-20) - 1e-10).abs() < 1e-24);
        // Power: a truth one width away from a zero estimate is outside it.
        assert!(4.5 * rms_sd(0.0, 1e-20) < 1e-9);
        // The delta method's region keeps its value (the presets' reports do not move).
        assert_eq!(rms_sd(1e-3, 1e-8), 1e-8 / 2e-3);
    }

    #[test]
    fn stopping_the_bisection_at_its_fixed_point_gives_the_bits_of_200_halvings() {
        let two_sided = |z: f64| 2.0 * normal_cdf(z) - 1.0;
        let chi2_3 = |x: f64| {
            libm::erf((x / 2.0).sqrt()) - (2.0 * x / std::f64::consts::PI).sqrt() * (-x / 2.0).exp()
        };
        for p in [
            0.0,
            1e-300,
            1e-9,
            0.01,
            0.5,
            0.9,
            0.99,
            0.999_999,
            1.0 - 1e-15,
            1.0,
            2.0,
        ] {
            assert_eq!(
                z_two_sided(p).to_bits(),
                all_200(two_sided, p, 0.0, 40.0).to_bits(),
                "{p}"
            );
            assert_eq!(
                chi2_3_quantile(p).to_bits(),
                all_200(chi2_3, p, 0.0, 1e4).to_bits(),
                "{p}"
            );
        }
        // A bracket about zero, whose halvings reach the subnormals: still the same bits.
        for target in [-1e-310, 0.0, 1e-310, 0.25] {
            let f = |x: f64| x;
            assert_eq!(
                bisect(f, target, -1.0, 1.0).to_bits(),
                all_200(f, target, -1.0, 1.0).to_bits()
            );
        }
    }
}
