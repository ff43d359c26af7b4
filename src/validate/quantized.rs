//! Exact moments of a quantized Gaussian: the output of the converter for input
//! `y + n`, `n ~ N(0, sigma^2)`. Unlike Sheppard's `sigma^2 + LSB^2/12`, these hold for
//! any sigma, including sigma far below the LSB where the output sticks to one level.

use crate::scenario::Rounding;
use crate::sensor::adc::Adc;

fn normal_cdf(x: f64) -> f64 {
    0.5 * libm::erfc(-x / std::f64::consts::SQRT_2)
}

/// Mean, variance and fourth central moment of the converter's output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moments {
    /// E[out].
    pub mean: f64,
    /// Var[out].
    pub var: f64,
    /// E[(out - mean)^4].
    pub m4: f64,
}

/// The moments of `adc(y + n)`, `n ~ N(0, sigma^2)`, rails included.
pub fn moments(adc: &Adc, y: f64, sigma: f64) -> Moments {
    if sigma <= 0.0 {
        return Moments {
            mean: adc.value(adc.count(y)),
            var: 0.0,
            m4: 0.0,
        };
    }
    let lsb = adc.lsb;
    // Count c covers inputs [lo(c), lo(c) + lsb) with lo = (c - 0.5) lsb (nearest) or c lsb (truncate).
    let offset = match adc.rounding {
        Rounding::Nearest => 0.5,
        Rounding::Truncate => 0.0,
    };
    let c_min = adc.count(-adc.range);
    let c_max = adc.count(adc.range);
    let lo_c = adc.count(y - 8.0 * sigma).max(c_min);
    let hi_c = adc.count(y + 8.0 * sigma).min(c_max);
    let mut probs = Vec::with_capacity((hi_c - lo_c + 1) as usize);
    for c in lo_c..=hi_c {
        let lower = if c == c_min {
            f64::NEG_INFINITY
        } else {
            ((c as f64 - offset) * lsb - y) / sigma
        };
        let upper = if c == c_max {
            f64::INFINITY
        } else {
            ((c as f64 + 1.0 - offset) * lsb - y) / sigma
        };
        let p = (normal_cdf(upper) - normal_cdf(lower)).max(0.0);
        probs.push((adc.value(c), p));
    }
    let total: f64 = probs.iter().map(|(_, p)| p).sum();
    let mean = probs.iter().map(|(v, p)| v * p).sum::<f64>() / total;
    let var = probs
        .iter()
        .map(|(v, p)| (v - mean).powi(2) * p)
        .sum::<f64>()
        / total;
    let m4 = probs
        .iter()
        .map(|(v, p)| (v - mean).powi(4) * p)
        .sum::<f64>()
        / total;
    Moments { mean, var, m4 }
}

/// Gauss-Hermite nodes and weights (probabilists', normalised to sum 1) for averaging a
/// smooth function over `N(0, 1)`: 7 points integrate polynomials up to degree 13 exactly.
pub const HERMITE7: [(f64, f64); 7] = [
    (-3.750_439_717_725_742, 0.000_548_268_855_972_217_5),
    (-2.366_759_410_734_541, 0.030_757_123_967_586_5),
    (-1.154_405_394_739_968, 0.240_123_178_605_012_7),
    (0.0, 0.457_142_857_142_857_1),
    (1.154_405_394_739_968, 0.240_123_178_605_012_7),
    (2.366_759_410_734_541, 0.030_757_123_967_586_5),
    (3.750_439_717_725_742, 0.000_548_268_855_972_217_5),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn follows_sheppard_for_large_sigma_and_not_for_small() {
        let adc = Adc::new(2.0, 12, Rounding::Nearest);
        let lsb = adc.lsb;
        // Average over the position of y within one LSB.
        let avg_var = |sigma: f64| {
            (0..200)
                .map(|k| moments(&adc, 0.3 + lsb * k as f64 / 200.0, sigma).var)
                .sum::<f64>()
                / 200.0
        };
        let big = avg_var(lsb);
        assert!((big / (lsb * lsb + lsb * lsb / 12.0) - 1.0).abs() < 1e-3);
        let small = avg_var(0.05 * lsb);
        assert!(small < 0.5 * (0.0025 * lsb * lsb + lsb * lsb / 12.0));
        // With sigma -> 0 the output is the plain quantized value.
        let m = moments(&adc, 0.3 + 0.2 * lsb, 1e-9 * lsb);
        assert!((m.mean - adc.value(adc.count(0.3 + 0.2 * lsb))).abs() < 1e-12);
    }

    #[test]
    fn hermite_weights_integrate_the_normal_moments() {
        let m = |k: i32| HERMITE7.iter().map(|(x, w)| w * x.powi(k)).sum::<f64>();
        assert!((m(0) - 1.0).abs() < 1e-12);
        assert!((m(2) - 1.0).abs() < 1e-12);
        assert!((m(4) - 3.0).abs() < 1e-10);
        assert!((m(6) - 15.0).abs() < 1e-9);
    }
}
