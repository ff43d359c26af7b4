//! Scale and non-linearity beyond 1 g from a shaker (protocol `shake`): a pure function
//! of the accelerometer's samples and the commanded strokes, as the lab knows them.
//!
//! On a stroke along device axis j the axis reads `y = b + (1 + s) a + k a^2` with `a`
//! the applied specific force on j at the sample's instant (g): gravity's share of j at
//! the held orientation (zero for the protocol's horizontal axes) minus the commanded
//! acceleration over g ([`crate::arm::translation_accel_a_mps2`]: `X w^2 cos(w tau)` for
//! a sine, the tapered multisine's for a band-limited random stroke, its phases drawn
//! from the seed as the generator drew them); `b`
//! holds the bias and the cross-axis share of gravity (constant while the orientation is
//! held). Per axis, ordinary least squares of every acquired sample of the strokes along
//! j on `[1, a, a^2]`: the rotating arm's fit ([`crate::estimate::rotating::fit_operator`])
//! with one point per sample and unit weights, giving `c = (b, 1 + s, k)`:
//!
//! - scale: `s = c_1 - 1`;
//! - non-linearity: `pct_fs = 100 k range` (% of full scale, the scenario's definition).
//!
//! Each comes with its linearised sd `sigma (X^T X)^-1/2` with `sigma` the fit's residual
//! sd (`n - 3` degrees of freedom). Samples where the applied force on any axis exceeds
//! [`SATURATION_MARGIN`] of full scale are left out: the selection is on the commanded
//! trajectory, never on the noisy reading, so it cannot bias the fit.
//!
//! Not identifiable on a shaker: a radius (there is none), the cross-axis sensitivity
//! (only the shaken axis is fitted; a cross term moves the other axes' readings, not
//! this one's curve), and the gyroscope's scale (the orientation is held).

use crate::dataset::series::Series;
use crate::estimate::rotating::{apply, fit_operator};
use crate::scenario::{ArmSpec, Motion, SensorKind, Stroke};
use nalgebra::Vector3;
use serde::Serialize;

/// The fraction of full scale the applied force may reach on any axis and the sample
/// still be fitted (the rotating arm's margin: room for a few % of scale error and bias
/// before the converter clips).
pub const SATURATION_MARGIN: f64 = crate::estimate::rotating::SATURATION_MARGIN;

/// Bins of the figure's summary of one axis (odd, so one bin is centred on zero).
pub const FIGURE_BINS: usize = 25;

/// One axis' fit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShakeAxisFit {
    /// The strokes fitted (segment indices).
    pub segments: Vec<u64>,
    /// Samples fitted.
    pub samples: u64,
    /// The largest |applied| force fitted, g.
    pub peak_applied_g: f64,
    /// `(b, 1 + s, k)`: offset (g), slope, second-order coefficient (1/g).
    pub coefficients: [f64; 3],
    /// Linearised sd of each coefficient.
    pub coefficient_sd: [f64; 3],
    /// Scale-factor error `s = c_1 - 1`.
    pub scale: f64,
    /// Its sd.
    pub scale_sd: f64,
    /// Non-linearity, % of full scale.
    pub nonlinearity_pct_fs: f64,
    /// Its sd.
    pub nonlinearity_pct_fs_sd: f64,
    /// The fit's residual sd, g.
    pub noise_sd_g: f64,
    /// For the figure: per bin of applied force, the mean applied force (g) ...
    pub applied_g: Vec<f64>,
    /// ... and the mean reading there (g).
    pub mean_g: Vec<f64>,
    /// The fitted samples' time stamps, ns (for the validation; not written).
    #[serde(skip)]
    pub t_ns: Vec<i64>,
    /// Their applied force on this axis, g (for the validation; not written).
    #[serde(skip)]
    pub applied_each_g: Vec<f64>,
}

/// The shaker estimate of one accelerometer: per axis a fit, or why not.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShakeEstimate {
    /// The stroke frequency, Hz (a sinusoidal stroke).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frequency_hz: Option<f64>,
    /// The commanded acceleration amplitude, g (a sinusoidal stroke).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub amplitude_g: Option<f64>,
    /// The band-limited random stroke, if it is one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub random: Option<RandomStrokeSummary>,
    /// The full scale the non-linearity is stated against, g.
    pub range_g: f64,
    /// Per axis x, y, z.
    pub axes: [Result<ShakeAxisFit, String>; 3],
}

impl ShakeEstimate {
    /// The stroke in words for the report: `"9.7 Hz, +-4.000 g"` for a sine (the figure
    /// title's wording), `"random 5-45 Hz, 2.000 g rms, 128 tones"` for a random stroke.
    pub fn stroke_words(&self) -> String {
        match (&self.random, self.frequency_hz, self.amplitude_g) {
            (Some(r), _, _) => format!(
                "random {}-{} Hz, {:.3} g rms, {} tones",
                r.band_hz[0], r.band_hz[1], r.rms_g, r.tones
            ),
            (None, Some(f), Some(a)) => format!("{f} Hz, +-{a:.3} g"),
            _ => "no stroke".into(),
        }
    }
}

/// What a band-limited random stroke was, and how far it moved the device.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RandomStrokeSummary {
    /// The band, Hz.
    pub band_hz: [f64; 2],
    /// The untapered multisine's rms acceleration, g.
    pub rms_g: f64,
    /// Number of tones.
    pub tones: u32,
    /// Tone spacing, Hz.
    pub spacing_hz: f64,
    /// The bound on the displacement whatever the phases (`sum_k A / w_k^2`), mm.
    pub stroke_bound_mm: f64,
    /// The largest |displacement| at the accelerometer's sample instants, mm.
    pub peak_displacement_mm: f64,
}

/// The commanded specific force on every axis of A (g) `tau_s` into `seg`: gravity's
/// direction at the held orientation minus the translation's acceleration over g (the
/// accelerometer's sign convention, `g_A - a_A / g`).
pub fn applied_force_g(
    seg: &crate::scenario::Segment,
    tau_s: f64,
    gravity_mps2: f64,
) -> Vector3<f64> {
    let cmd = crate::arm::commanded(seg, tau_s);
    let g_a = crate::truth::ideal_reading(SensorKind::Accelerometer, &cmd).v;
    g_a - crate::arm::translation_accel_a_mps2(seg, tau_s) / gravity_mps2
}

/// The first stroke of a shake record, if it is one.
pub fn stroke(arm: &ArmSpec) -> Option<Stroke> {
    arm.segments.iter().find_map(|s| match s.motion {
        Motion::Shake { stroke, .. } => Some(stroke),
        _ => None,
    })
}

/// The samples of `series` inside `arm`'s trajectory: `(index into the series, segment,
/// nanoseconds into the segment)`, in order (the segment found from the previous one's).
fn samples_in_segments<'a>(
    arm: &'a ArmSpec,
    series: &'a Series,
) -> impl Iterator<Item = (usize, usize, i64)> + 'a {
    let bounds = arm.boundaries_ns();
    let end = *bounds.last().unwrap_or(&0);
    let mut hint = 0;
    series
        .t_ns
        .iter()
        .enumerate()
        .filter(move |&(_, &t)| (0..end).contains(&t))
        .map(move |(i, &t)| {
            hint = crate::sensor::physics::segment_at(&bounds, t, hint);
            (i, hint, t - bounds[hint])
        })
}

/// The largest |displacement| (m) of `arm`'s strokes at the series' sample instants.
fn peak_displacement_m(arm: &ArmSpec, series: &Series) -> f64 {
    let mut peak = 0.0f64;
    for (_, s, tau_ns) in samples_in_segments(arm, series) {
        let seg = &arm.segments[s];
        if let Motion::Shake { stroke, .. } = seg.motion {
            let length_s = seg.duration_ns as f64 * 1e-9;
            let x = crate::arm::shake::kinematics(&stroke, length_s, tau_ns as f64 * 1e-9)[0];
            peak = peak.max(x.abs());
        }
    }
    peak
}

/// The samples of axis `j` the fit uses: `(index into the series, segment, applied g)`,
/// every acquired sample of a stroke along j with every axis' applied force within the
/// margin. `arm` is the realised trajectory ([`crate::arm::realise`]).
pub fn axis_samples(
    arm: &ArmSpec,
    series: &Series,
    j: usize,
    gravity_mps2: f64,
    range_g: f64,
) -> Vec<(usize, u64, f64)> {
    let mut out = Vec::new();
    for (i, s, tau_ns) in samples_in_segments(arm, series) {
        let seg = &arm.segments[s];
        let Motion::Shake { axis_a, .. } = seg.motion else {
            continue;
        };
        if axis_a[j] == 0.0 || tau_ns < seg.acquire_ns[0] || tau_ns >= seg.acquire_ns[1] {
            continue;
        }
        let f = applied_force_g(seg, tau_ns as f64 * 1e-9, gravity_mps2);
        if f.amax() > SATURATION_MARGIN * range_g {
            continue;
        }
        out.push((i, s as u64, f[j]));
    }
    out
}

/// The shaker estimate on an accelerometer's samples, on the strokes `arm` and `seed`
/// make ([`crate::arm::realise`]: a random stroke's phases come from the seed).
///
/// # Errors
/// When no segment of `arm` is a stroke (not a shake record).
pub fn estimate(
    arm: &ArmSpec,
    seed: u64,
    series: &Series,
    gravity_mps2: f64,
    range_g: f64,
) -> Result<ShakeEstimate, String> {
    let arm = &*crate::arm::realise(arm, seed);
    let first = stroke(arm).ok_or("no segment is a shaker stroke: not a shake record")?;
    let (frequency_hz, amplitude_g, random) = match first {
        Stroke::Sine {
            amplitude_m,
            frequency_hz,
        } => {
            let w = 2.0 * std::f64::consts::PI * frequency_hz;
            (
                Some(frequency_hz),
                Some(amplitude_m * w * w / gravity_mps2),
                None,
            )
        }
        Stroke::Random(r) => (
            None,
            None,
            Some(RandomStrokeSummary {
                band_hz: r.band_hz,
                rms_g: r.rms_g,
                tones: r.tones,
                spacing_hz: r.spacing_hz,
                stroke_bound_mm: r.stroke_bound_m() * 1e3,
                peak_displacement_mm: peak_displacement_m(arm, series) * 1e3,
            }),
        ),
    };
    let axes = std::array::from_fn(|j| fit_axis(arm, series, j, gravity_mps2, range_g));
    Ok(ShakeEstimate {
        frequency_hz,
        amplitude_g,
        random,
        range_g,
        axes,
    })
}

fn fit_axis(
    arm: &ArmSpec,
    series: &Series,
    j: usize,
    gravity_mps2: f64,
    range_g: f64,
) -> Result<ShakeAxisFit, String> {
    let name = ["x", "y", "z"][j];
    let pts = axis_samples(arm, series, j, gravity_mps2, range_g);
    let a: Vec<f64> = pts.iter().map(|p| p.2).collect();
    let y: Vec<f64> = pts.iter().map(|p| series.meas[p.0][j]).collect();
    let n = pts.len();
    let (ops, inv) = fit_operator(&a, &vec![1.0; n])
        .filter(|_| n > 3)
        .ok_or_else(|| {
            format!(
                "axis {name} is not shaken at three or more distinct accelerations within {:.0} % of full scale (no stroke along it in shake_axes, or all beyond the margin): offset, scale and non-linearity are not determined",
                SATURATION_MARGIN * 100.0
            )
        })?;
    let c = apply(&ops, &y);
    let rss: f64 = a
        .iter()
        .zip(&y)
        .map(|(x, v)| (v - c[0] - c[1] * x - c[2] * x * x).powi(2))
        .sum();
    let noise_sd_g = (rss / (n - 3) as f64).sqrt();
    let sd: [f64; 3] = std::array::from_fn(|k| noise_sd_g * inv[(k, k)].sqrt());
    let peak = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let (applied_g, mean_g) = binned(&a, &y, peak);
    let mut segments: Vec<u64> = pts.iter().map(|p| p.1).collect();
    segments.dedup();
    Ok(ShakeAxisFit {
        segments,
        samples: n as u64,
        peak_applied_g: peak,
        coefficients: c,
        coefficient_sd: sd,
        scale: c[1] - 1.0,
        scale_sd: sd[1],
        nonlinearity_pct_fs: 100.0 * c[2] * range_g,
        nonlinearity_pct_fs_sd: 100.0 * sd[2] * range_g,
        noise_sd_g,
        applied_g,
        mean_g,
        t_ns: pts.iter().map(|p| series.t_ns[p.0]).collect(),
        applied_each_g: a,
    })
}

/// Per bin of `[-peak, peak]` ([`FIGURE_BINS`] equal bins), the mean applied force and
/// the mean reading of the samples in it (empty bins left out).
fn binned(a: &[f64], y: &[f64], peak: f64) -> (Vec<f64>, Vec<f64>) {
    let mut sums = vec![(0.0, 0.0, 0u64); FIGURE_BINS];
    for (x, v) in a.iter().zip(y) {
        let u = if peak > 0.0 {
            (x / peak + 1.0) / 2.0
        } else {
            0.5
        };
        let b = ((u * FIGURE_BINS as f64) as usize).min(FIGURE_BINS - 1);
        sums[b].0 += x;
        sums[b].1 += v;
        sums[b].2 += 1;
    }
    sums.iter()
        .filter(|s| s.2 > 0)
        .map(|s| (s.0 / s.2 as f64, s.1 / s.2 as f64))
        .unzip()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binning_keeps_each_bin_mean_and_drops_empty_bins() {
        let a = [-2.0, -1.9, 0.0, 2.0];
        let y = [-2.1, -1.9, 0.01, 2.2];
        let (ab, yb) = binned(&a, &y, 2.0);
        assert_eq!(ab.len(), 3);
        assert!((ab[0] + 1.95).abs() < 1e-12 && (yb[0] + 2.0).abs() < 1e-12);
        assert_eq!((ab[1], yb[1]), (0.0, 0.01));
        assert_eq!((ab[2], yb[2]), (2.0, 2.2));
    }
}
