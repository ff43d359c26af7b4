//! The thesis' statistics over segments (a segment is one pose or one rotation):
//! noise (Eq. 3.1), bias (Eq. 3.2) and its RMS (Tables 3.2 and 3.4), the expected
//! quantization noise, and the Pearson correlations behind Figs. 3.3 and 3.4.
//!
//! Values are per axis, in whatever unit the samples carry (g or deg/s). Every average
//! here divides by the count `N`, not `N - 1`, exactly as the thesis does.

use nalgebra::Vector3;

/// Mean of the samples of one segment (the thesis' `a-bar`), or `None` if it is empty.
pub fn segment_mean(samples: &[Vector3<f64>]) -> Option<Vector3<f64>> {
    if samples.is_empty() {
        return None;
    }
    let sum: Vector3<f64> = samples.iter().sum();
    Some(sum / samples.len() as f64)
}

/// Pooled noise standard deviation per axis, thesis Eq. 3.1: the deviation of every
/// sample from its own segment's mean, squared, summed over all samples of all segments,
/// divided by the total number of samples `N`, square-rooted.
///
/// Dividing by `N` rather than `N - (number of segments)` makes this biased low: with
/// `n` samples per segment its expectation is `sigma^2 (n - 1) / n` (for the thesis' 56
/// samples per pose, the std reads 0.9% low). Empty segments contribute nothing;
/// returns `None` when there are no samples at all.
pub fn pooled_noise_std<S: AsRef<[Vector3<f64>]>>(segments: &[S]) -> Option<Vector3<f64>> {
    let mut sum_sq = Vector3::zeros();
    let mut count = 0usize;
    for samples in segments.iter().map(AsRef::as_ref) {
        // Two passes per segment: deviations from the segment's own mean.
        let Some(mean) = segment_mean(samples) else {
            continue;
        };
        for s in samples {
            let d = s - mean;
            sum_sq += d.component_mul(&d);
        }
        count += samples.len();
    }
    (count > 0).then(|| (sum_sq / count as f64).map(f64::sqrt))
}

/// Bias per segment, thesis Eq. 3.2: `e-bar = a-bar - a_true`.
///
/// Pass re-aligned means (`R_SA^T a-bar`) for the thesis' table; raw means give the
/// "before re-alignment" figure. Returns `None` if the slices differ in length.
pub fn segment_biases(
    means: &[Vector3<f64>],
    truths: &[Vector3<f64>],
) -> Option<Vec<Vector3<f64>>> {
    (means.len() == truths.len()).then(|| means.iter().zip(truths).map(|(m, t)| m - t).collect())
}

/// Summary of the biases over all segments (thesis Tables 3.2 and 3.4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BiasSummary {
    /// Mean bias per axis (the thesis' "average bias").
    pub mean: Vector3<f64>,
    /// RMS per axis before mean removal: `sqrt(mean(e^2))`.
    pub rms: Vector3<f64>,
    /// RMS per axis after mean removal: `sqrt(mean((e - mean e)^2))`.
    pub rms_mean_removed: Vector3<f64>,
    /// Number of segments.
    pub count: usize,
}

/// Mean and RMS (before and after mean removal) of per-segment biases, or `None` if
/// there are none.
pub fn bias_summary(biases: &[Vector3<f64>]) -> Option<BiasSummary> {
    let mean = segment_mean(biases)?;
    let n = biases.len() as f64;
    let mean_sq = |f: &dyn Fn(&Vector3<f64>) -> Vector3<f64>| {
        let sum: Vector3<f64> = biases.iter().map(|e| f(e).map(|v| v * v)).sum();
        (sum / n).map(f64::sqrt)
    };
    Some(BiasSummary {
        mean,
        rms: mean_sq(&|e| *e),
        // Computed from deviations, not as rms^2 - mean^2, to avoid cancellation.
        rms_mean_removed: mean_sq(&|e| e - mean),
        count: biases.len(),
    })
}

/// Expected standard deviation of uniform quantization noise, `LSB / sqrt(12)`
/// (thesis Sec. 3.1.1; e.g. 1 mg LSB gives 0.289 mg).
pub fn quantization_noise_std(lsb: f64) -> f64 {
    lsb / 12f64.sqrt()
}

/// Pearson correlation coefficient of two equally long sequences, in `[-1, 1]`.
///
/// `None` when the lengths differ, fewer than two values are given, a value is not
/// finite, or either sequence is constant (zero variance: the coefficient is undefined).
pub fn pearson(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() != y.len() || x.len() < 2 || !x.iter().chain(y).all(|v| v.is_finite()) {
        return None;
    }
    // An exactly constant sequence can still show round-off deviations from its
    // computed mean; test constancy directly.
    let constant = |s: &[f64]| s.iter().all(|&v| v == s[0]);
    if constant(x) || constant(y) {
        return None;
    }
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        let (dx, dy) = (a - mx, b - my);
        sxy += dx * dy;
        sxx += dx * dx;
        syy += dy * dy;
    }
    let denom = (sxx * syy).sqrt();
    (denom > 0.0).then(|| (sxy / denom).clamp(-1.0, 1.0))
}

/// Correlations between the bias axes (thesis Fig. 3.4): entry `[i][j]` is
/// `pearson(e_i, e_j)` over segments (`None` where undefined; the diagonal is 1
/// unless the axis is constant).
pub fn bias_axis_correlations(biases: &[Vector3<f64>]) -> [[Option<f64>; 3]; 3] {
    let axes: [Vec<f64>; 3] = std::array::from_fn(|i| biases.iter().map(|e| e[i]).collect());
    std::array::from_fn(|i| std::array::from_fn(|j| pearson(&axes[i], &axes[j])))
}

/// Correlation of the bias with the true input on the same axis (thesis Fig. 3.3):
/// entry `i` is `pearson(e_i, a_true_i)` over segments; `None` where undefined or if
/// the slices differ in length.
pub fn bias_vs_truth_correlations(
    biases: &[Vector3<f64>],
    truths: &[Vector3<f64>],
) -> [Option<f64>; 3] {
    std::array::from_fn(|i| {
        let e: Vec<f64> = biases.iter().map(|v| v[i]).collect();
        let a: Vec<f64> = truths.iter().map(|v| v[i]).collect();
        pearson(&e, &a)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
        Vector3::new(x, y, z)
    }

    fn close(a: Vector3<f64>, b: Vector3<f64>) -> bool {
        (a - b).amax() < 1e-12
    }

    #[test]
    fn segment_mean_by_hand() {
        let s = [v(1.0, -2.0, 0.5), v(2.0, 0.0, 0.5), v(6.0, 5.0, 0.5)];
        assert!(close(segment_mean(&s).unwrap(), v(3.0, 1.0, 0.5)));
        assert_eq!(segment_mean(&[]), None);
    }

    #[test]
    fn pooled_noise_by_hand() {
        // Segment 1, x: 1, 2, 3 (mean 2, squared deviations 1 + 0 + 1 = 2).
        // Segment 2, x: 10, 14 (mean 12, 4 + 4 = 8). Total 10 over N = 5: var 2.
        // y: segment 1 constant 7 (0), segment 2: -1, 1 (2). Total 2 / 5 = 0.4.
        // z: 0, 0, 3 (mean 1: 1 + 1 + 4 = 6), 5, 5 (0). Total 6 / 5 = 1.2.
        let seg1 = vec![v(1.0, 7.0, 0.0), v(2.0, 7.0, 0.0), v(3.0, 7.0, 3.0)];
        let seg2 = vec![v(10.0, -1.0, 5.0), v(14.0, 1.0, 5.0)];
        let empty = vec![];
        let got = pooled_noise_std(&[seg1, empty, seg2]).unwrap();
        assert!(
            close(got, v(2f64.sqrt(), 0.4f64.sqrt(), 1.2f64.sqrt())),
            "{got}"
        );
        // The segment means are removed: offsetting a segment changes nothing.
        let a = [v(0.0, 0.0, 0.0), v(1.0, 1.0, 1.0)];
        let b = [v(100.0, -50.0, 3.0), v(101.0, -49.0, 4.0)];
        let s = pooled_noise_std(&[&a[..], &b[..]]).unwrap();
        assert!(close(s, v(0.5, 0.5, 0.5)));
        assert_eq!(pooled_noise_std::<Vec<Vector3<f64>>>(&[]), None);
        assert_eq!(pooled_noise_std(&[Vec::new()]), None);
    }

    #[test]
    fn biases_and_summary_by_hand() {
        let means = [v(1.0, 0.0, 2.0), v(3.0, 0.0, -2.0), v(2.0, 1.0, 0.0)];
        let truths = [v(1.0, 0.0, 1.0), v(2.0, -1.0, -1.0), v(0.0, 0.0, 1.0)];
        let e = segment_biases(&means, &truths).unwrap();
        // e = (0, 0, 1), (1, 1, -1), (2, 1, -1)
        assert_eq!(
            e,
            vec![v(0.0, 0.0, 1.0), v(1.0, 1.0, -1.0), v(2.0, 1.0, -1.0)]
        );
        let s = bias_summary(&e).unwrap();
        assert_eq!(s.count, 3);
        // mean: (1, 2/3, -1/3)
        assert!(close(s.mean, v(1.0, 2.0 / 3.0, -1.0 / 3.0)));
        // rms: x sqrt(5/3), y sqrt(2/3), z 1
        assert!(close(
            s.rms,
            v((5.0f64 / 3.0).sqrt(), (2.0f64 / 3.0).sqrt(), 1.0)
        ));
        // after removal: x deviations -1, 0, 1 -> sqrt(2/3);
        // y -2/3, 1/3, 1/3 -> sqrt((4+1+1)/27) = sqrt(2/9); z 4/3, -2/3, -2/3 -> sqrt(8/9).
        let expected = v(
            (2.0f64 / 3.0).sqrt(),
            (2.0f64 / 9.0).sqrt(),
            (8.0f64 / 9.0).sqrt(),
        );
        assert!(close(s.rms_mean_removed, expected));
        // rms^2 = mean^2 + rms_removed^2, per axis.
        let check = s.mean.component_mul(&s.mean) + expected.component_mul(&expected);
        assert!(close(check, s.rms.component_mul(&s.rms)));
        assert_eq!(segment_biases(&means, &truths[..2]), None);
        assert_eq!(bias_summary(&[]), None);
    }

    #[test]
    fn quantization_noise_matches_thesis() {
        // iPhone 4: 4 g / 2^12 -> 0.28 mg ("0.3 milli-g"); N97: 4 g / 2^8 -> 4.5 mg;
        // gyroscope: 4000 dps / 2^16 -> 0.0176 dps.
        assert!((quantization_noise_std(4.0 / 4096.0) * 1e3 - 0.2819).abs() < 1e-4);
        assert!((quantization_noise_std(4.0 / 256.0) * 1e3 - 4.5105).abs() < 1e-4);
        assert!((quantization_noise_std(4000.0 / 65536.0) - 0.017619).abs() < 1e-6);
        assert!((quantization_noise_std(1.0) - 0.288_675_134_594_812_9).abs() < 1e-15);
    }

    #[test]
    fn pearson_by_hand() {
        // x = 1, 2, 3; y = 2, 1, 6: dx = -1, 0, 1; dy = -1, -2, 3.
        // sxy = 1 + 0 + 3 = 4, sxx = 2, syy = 14: r = 4 / sqrt(28).
        let r = pearson(&[1.0, 2.0, 3.0], &[2.0, 1.0, 6.0]).unwrap();
        assert!((r - 4.0 / 28f64.sqrt()).abs() < 1e-15);
        assert!((pearson(&[1.0, 2.0, 3.0], &[-5.0, -7.0, -9.0]).unwrap() + 1.0).abs() < 1e-15);
        assert_eq!(pearson(&[0.1, 0.1, 0.1], &[1.0, 2.0, 3.0]), None);
        assert_eq!(pearson(&[1.0, 2.0], &[1.0, 2.0, 3.0]), None);
        assert_eq!(pearson(&[1.0], &[1.0]), None);
        assert_eq!(pearson(&[1.0, f64::NAN], &[1.0, 2.0]), None);
    }

    #[test]
    fn correlation_helpers_by_hand() {
        // y = -z exactly; x unrelated; the truth on x rises with the bias on x.
        let e = [v(1.0, 2.0, -2.0), v(2.0, 1.0, -1.0), v(3.0, 6.0, -6.0)];
        let c = bias_axis_correlations(&e);
        assert!((c[1][2].unwrap() + 1.0).abs() < 1e-15);
        assert!((c[0][1].unwrap() - 4.0 / 28f64.sqrt()).abs() < 1e-15);
        assert_eq!(c[0][1], c[1][0]);
        assert!((c[2][2].unwrap() - 1.0).abs() < 1e-15);
        let truths = [v(0.1, 0.0, 1.0), v(0.2, 0.0, 1.0), v(0.3, 0.5, 1.0)];
        let t = bias_vs_truth_correlations(&e, &truths);
        assert!((t[0].unwrap() - 1.0).abs() < 1e-12);
        assert!(t[1].is_some());
        assert_eq!(t[2], None); // constant truth on z
    }
}
