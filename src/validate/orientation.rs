//! A pose's orientation from gravity, `(phi, theta)` with psi as commanded, against the
//! pose's predicted mean re-aligned by the rotation Horn converges to; the tolerance is
//! `z(p)` times the sd of the mean's noise and Horn's error through the tilt Jacobian.

use super::{CheckId, Estimator, Measurement, Part, PoseAngle, Prediction, Quantity, Tolerance};
use crate::dataset::read::SegmentStats;
use crate::estimate::tilt;
use nalgebra::{Matrix3, Vector3};

/// Largest linearised sd of phi or theta (degrees) for which an orientation check is made:
/// beyond it the tilt map is too curved over the spread of the mean.
pub const MAX_LINEAR_SD_DEG: f64 = 1.0;

/// Why a pose gets no orientation check (the note of both of its angles).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct NotApplicable(pub String);

fn not_applicable(why: impl Into<String>) -> NotApplicable {
    NotApplicable(why.into())
}

/// `(phi, theta)` of a gravity reading with psi fixed, the equivalent pair nearest `near`.
fn tilt_near(g: &Vector3<f64>, psi_deg: f64, near: (f64, f64)) -> Option<(f64, f64)> {
    let t = tilt::tilt_from_gravity(g, psi_deg)?;
    t.observable
        .then(|| tilt::nearest_equivalent(t.phi_deg, t.theta_deg, near.0, near.1))
}

impl Prediction {
    /// The orientation checks `[phi, theta]` of the static pose at position `index` of
    /// the prediction's segments (`seg`), against the estimate `(phi_deg, theta_deg)`.
    ///
    /// # Errors
    /// [`NotApplicable`] where no linear tolerance holds (Horn's rotation not determined,
    /// gravity along +z_A, the mean's noise not small against its tilt).
    pub fn orientation(
        &self,
        index: usize,
        seg: &SegmentStats,
        estimate_deg: (f64, f64),
    ) -> Result<[Measurement; 2], NotApplicable> {
        let pred = self;
        let Some(r_conv) = pred.converged else {
            return Err(not_applicable(
                "not applicable: Horn's rotation is not determined by these segments",
            ));
        };
        let cmd = (seg.phi_deg, seg.theta_deg);
        let cmd_g = tilt::gravity_in_arm(seg.phi_deg, seg.psi_deg, seg.theta_deg);
        if cmd_g.x.hypot(cmd_g.y) < 1e-6 {
            return Err(not_applicable(
                "not applicable: the commanded gravity is along +z_A (theta = 0 or phi = +-90), where (phi, theta) is not determined",
            ));
        }
        let inv = r_conv.inverse();
        let m = pred.pred_means[index];
        let g = inv * m;
        let Some(conv) = tilt_near(&g, seg.psi_deg, cmd) else {
            return Err(not_applicable(
                "not applicable: the re-aligned mean is along +z_A",
            ));
        };
        // Covariance of the re-aligned mean, in A. Per sensor axis j the converter passes
        // an input offset with an effective gain k_j (k_j^2 = the offset part of the
        // mean's variance in the quadrature over the offset's variance; about 1 unless
        // the noise is far below one LSB). The offsets: the arm's per-pose rotation of the
        // input (repeatability, settling) with its full covariance
        // rot_var (|t|^2 I - t t^T) in A, turned into S by R_SA, and the drift. Plus the
        // white (quantized) noise of the mean, var / n, and Horn's error (left
        // perturbation delta: g_hat = R^-1 m + R^-1 [m]x delta).
        let p = &pred.pred[index];
        let r_inv = inv.to_rotation_matrix().into_inner();
        let n = pred.counts[index];
        let gain = Matrix3::from_diagonal(&Vector3::from_fn(|j, _| {
            let offset_var = (p.var_of_mean[j] - p.var[j] / n).max(0.0);
            if p.r_var[j] > 0.0 {
                (offset_var / p.r_var[j]).sqrt().max(1.0)
            } else {
                1.0
            }
        }));
        let r_sa = pred.injected.to_rotation_matrix().into_inner();
        let t = pred.truths[index];
        let rot_a = p.rot_var * (Matrix3::identity() * t.norm_squared() - t * t.transpose());
        let offset_s =
            gain * (r_sa * rot_a * r_sa.transpose() + Matrix3::from_diagonal(&p.drift_var)) * gain;
        let s = Matrix3::from_diagonal(&(p.var / n)) + offset_s;
        let a = r_inv * super::skew(&m);
        let cov_g = r_inv * s * r_inv.transpose() + a * pred.horn_cov * a.transpose();
        // Linearisation only holds well away from the unobservable point.
        let tilt_rad = g.x.hypot(g.y).atan2(g.z);
        if cov_g.trace().sqrt() > 0.1 * tilt_rad {
            return Err(not_applicable(
                "not applicable: the noise of the mean is not small against its tilt from +z_A, so no linear tolerance holds",
            ));
        }
        let mut jac = [[0.0; 3]; 2];
        let h = 1e-7;
        for k in 0..3 {
            let mut e = Vector3::zeros();
            e[k] = h;
            match (
                tilt_near(&(g + e), seg.psi_deg, conv),
                tilt_near(&(g - e), seg.psi_deg, conv),
            ) {
                (Some(u), Some(d)) => {
                    jac[0][k] = (u.0 - d.0) / (2.0 * h);
                    jac[1][k] = (u.1 - d.1) / (2.0 * h);
                }
                _ => {
                    return Err(not_applicable(
                        "not applicable: tilt not differentiable here",
                    ));
                }
            }
        }
        let sds: [f64; 2] = std::array::from_fn(|row| {
            let jv = Vector3::from(jac[row]);
            (jv.transpose() * cov_g * jv)[(0, 0)].max(0.0).sqrt()
        });
        if sds[0].max(sds[1]) > MAX_LINEAR_SD_DEG {
            return Err(not_applicable(format!(
                "not applicable: near the unobservable point (sd through the tilt Jacobian {:.3} / {:.3} deg, above {MAX_LINEAR_SD_DEG} deg), where (phi, theta) is too nonlinear in the mean for a linear tolerance",
                sds[0], sds[1]
            )));
        }
        let (est_phi, est_theta) =
            tilt::nearest_equivalent(estimate_deg.0, estimate_deg.1, conv.0, conv.1);
        let check = |angle: PoseAngle, e: f64, c: f64, row: usize| {
            let commanded = if row == 0 { cmd.0 } else { cmd.1 };
            Measurement {
                injected: None,
                id: CheckId::new(
                    pred.kind,
                    Estimator::Thesis,
                    Quantity::Orientation,
                    Part::Pose {
                        segment: seg.segment,
                        angle,
                    },
                ),
                estimate: e,
                truth: c,
                tolerance: Tolerance::normal(sds[row]),
                note: format!(
                    "from the pose's predicted mean re-aligned by the rotation Horn converges to, psi as commanded (of the equivalent pairs the nearest); commanded {commanded}, so the bias moves it by {:.4} deg; tolerance z(p) * sd of the mean's noise and Horn's error through the tilt Jacobian",
                    c - commanded
                ),
            }
        };
        Ok([
            check(PoseAngle::Phi, est_phi, conv.0, 0),
            check(PoseAngle::Theta, est_theta, conv.1, 1),
        ])
    }
}
