//! The lag between two uniformly sampled signals from their cross-correlation, to a
//! fraction of a sample: for two streams of one motion (two sensors' rates during rate
//! changes, a stream against a commanded profile), the time offset between them.
//!
//! `r(tau)`, the Pearson correlation of `a_k` with `b_(k+tau)` over the samples that
//! overlap (each about its own mean over the overlap, so an offset or a gain between the
//! streams does not move it), for integer `tau` in `[-max_lag, max_lag]`; the integer peak
//! is refined by the vertex of the parabola through `r` at the peak and its two
//! neighbours. `b` delayed behind `a` by `L` samples (`b_k = a_(k - L)`) peaks at
//! `tau = L` with `r = 1`. The parabola is exact for a correlation that is quadratic
//! about its peak (smooth signals sampled well above their bandwidth); elsewhere the
//! vertex stays within half a sample of the integer peak.

/// The lag of `b` behind `a`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lag {
    /// Integer lag of the largest correlation, samples.
    pub integer_lag: i64,
    /// The lag refined by the parabola's vertex, samples.
    pub lag_samples: f64,
    /// The correlation at the integer peak (1 for a clean whole-sample shift, lower with
    /// noise, a fractional shift or a poor overlap).
    pub peak_correlation: f64,
}

/// The Pearson correlation of `a_k` and `b_(k+tau)` over their overlap; `None` with fewer
/// than 3 overlapping samples or a constant overlap.
fn overlap_correlation(a: &[f64], b: &[f64], tau: i64) -> Option<f64> {
    let (a0, b0) = if tau >= 0 {
        (0usize, usize::try_from(tau).ok()?)
    } else {
        (usize::try_from(-tau).ok()?, 0usize)
    };
    let n = a.len().saturating_sub(a0).min(b.len().saturating_sub(b0));
    if n < 3 {
        return None;
    }
    let (x, y) = (&a[a0..a0 + n], &b[b0..b0 + n]);
    let mx = x.iter().sum::<f64>() / n as f64;
    let my = y.iter().sum::<f64>() / n as f64;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (u, v) in x.iter().zip(y) {
        let (du, dv) = (u - mx, v - my);
        sxy += du * dv;
        sxx += du * du;
        syy += dv * dv;
    }
    (sxx > 0.0 && syy > 0.0).then(|| sxy / (sxx * syy).sqrt())
}

/// The lag of `b` behind `a` within `max_lag` samples either way. `None` when either
/// signal is constant or not finite, the signals have fewer than 3 samples, or the peak
/// lies at `+-max_lag` (the search range does not hold it).
pub fn subsample_lag(a: &[f64], b: &[f64], max_lag: usize) -> Option<Lag> {
    if a.len() < 3 || b.len() < 3 || a.iter().chain(b).any(|v| !v.is_finite()) {
        return None;
    }
    let max_lag = i64::try_from(max_lag.min(a.len().max(b.len()))).ok()?;
    let mut best: Option<(i64, f64)> = None;
    for tau in -max_lag..=max_lag {
        if let Some(r) = overlap_correlation(a, b, tau)
            && best.is_none_or(|(_, m)| r > m)
        {
            best = Some((tau, r));
        }
    }
    let (tau, peak) = best?;
    if tau.abs() == max_lag {
        return None;
    }
    let left = overlap_correlation(a, b, tau - 1)?;
    let right = overlap_correlation(a, b, tau + 1)?;
    let curvature = left - 2.0 * peak + right;
    let shift = if curvature < 0.0 {
        (0.5 * (left - right) / curvature).clamp(-0.5, 0.5)
    } else {
        0.0
    };
    Some(Lag {
        integer_lag: tau,
        lag_samples: tau as f64 + shift,
        peak_correlation: peak,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smooth pulse (Gaussian, width `w` samples) centred at `c`.
    fn pulse(n: usize, c: f64, w: f64) -> Vec<f64> {
        (0..n)
            .map(|k| (-0.5 * ((k as f64 - c) / w).powi(2)).exp())
            .collect()
    }

    #[test]
    fn a_smooth_pulse_shifted_by_a_fraction_of_a_sample_is_recovered() {
        let a = pulse(400, 150.0, 12.0);
        for lag in [0.0, 0.25, 3.3, -7.6, 20.4] {
            let b = pulse(400, 150.0 + lag, 12.0);
            let l = subsample_lag(&a, &b, 40).unwrap();
            assert!((l.lag_samples - lag).abs() < 0.01, "{lag}: {l:?}");
            assert_eq!(l.integer_lag, lag.round() as i64, "{lag}");
            assert!(l.peak_correlation > 0.99);
        }
    }

    #[test]
    fn identical_signals_have_exactly_zero_lag_and_the_sign_follows_the_delay() {
        let a = pulse(200, 90.0, 8.0);
        let l = subsample_lag(&a, &a, 10).unwrap();
        assert_eq!((l.integer_lag, l.lag_samples), (0, 0.0));
        // b is a delayed by 5 whole samples: b_k = a_(k-5).
        let b: Vec<f64> = (0..200)
            .map(|k| if k >= 5 { a[k - 5] } else { 0.0 })
            .collect();
        let l = subsample_lag(&a, &b, 10).unwrap();
        assert_eq!(l.integer_lag, 5);
        assert!((l.lag_samples - 5.0).abs() < 1e-3, "{l:?}");
        assert!((l.peak_correlation - 1.0).abs() < 1e-12);
        let l = subsample_lag(&b, &a, 10).unwrap();
        assert!((l.lag_samples + 5.0).abs() < 1e-3, "{l:?}");
        // An offset and a gain between the streams do not move it.
        let c: Vec<f64> = b.iter().map(|v| 3.0 * v - 7.0).collect();
        let l = subsample_lag(&a, &c, 10).unwrap();
        assert!((l.lag_samples - 5.0).abs() < 1e-3, "{l:?}");
    }

    #[test]
    fn degenerate_inputs_give_none() {
        let a = pulse(100, 50.0, 5.0);
        assert!(subsample_lag(&a, &[1.0; 100], 10).is_none(), "constant");
        assert!(subsample_lag(&a[..2], &a[..2], 1).is_none(), "too short");
        let mut nan = a.clone();
        nan[3] = f64::NAN;
        assert!(subsample_lag(&a, &nan, 10).is_none(), "NaN");
        // The true lag (30) outside a search range of 10: the peak sits at its edge.
        let (a, b) = (pulse(300, 120.0, 15.0), pulse(300, 150.0, 15.0));
        assert!(subsample_lag(&a, &b, 10).is_none(), "out of range");
        let l = subsample_lag(&a, &b, 40).unwrap();
        assert!((l.lag_samples - 30.0).abs() < 0.01, "{l:?}");
    }
}
