//! Reports: `report.json` (stable keys, full precision, values in the manifest's unit),
//! `report.md` (tables laid out like the thesis' Tables 3.1-3.4), the thesis' figures as
//! SVG ([`figures`]) and one self-contained `report.html` ([`html`]), all rendered from one
//! [`crate::analysis::Analysis`] (this module runs no estimator). Writers return bytes or
//! text; the caller writes the files.

pub mod figures;
pub mod html;
pub mod markdown;
pub mod sections;
pub mod table;
pub mod thesis;

/// The report of one dataset: the analysis it renders ([`crate::analysis::Analysis`], the
/// same value under the name the writers use).
pub type Report = crate::analysis::Analysis;

/// `imu.yaml` in the layout of Kalibr's IMU configuration (flat keys, SI units), where a
/// sensor has an Allan record: noise densities and random walks from its identified terms,
/// the root-mean-square over the three axes. Kalibr needs all four noise keys, so where an
/// axis shows no slope of a term the value written is the bound the record sets on it
/// (see [`noise_bound`]) and a comment says so. `None` when no sensor has a record.
pub fn imu_yaml(report: &Report, gravity_mps2: f64) -> Option<String> {
    use std::fmt::Write;
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    let mut out = String::from(
        "# imubench: noise terms identified from the Allan deviation of the longest static stretch\n",
    );
    let mut rate = None;
    for (name, b, to_si, nd_unit, rw_unit) in [
        (
            "accelerometer",
            report.accelerometer.as_ref(),
            gravity_mps2,
            "m/s^2/sqrt(Hz)",
            "m/s^3/sqrt(Hz)",
        ),
        (
            "gyroscope",
            report.gyroscope.as_ref(),
            std::f64::consts::PI / 180.0,
            "rad/s/sqrt(Hz)",
            "rad/s^2/sqrt(Hz)",
        ),
    ] {
        let Some(a) = b.and_then(|b| b.allan.as_ref()) else {
            continue;
        };
        rate = Some(a.rate_hz);
        for (term, unit) in [
            (NoiseTerm::WhiteNoise, nd_unit),
            (NoiseTerm::RandomWalk, rw_unit),
        ] {
            let mut values = Vec::new();
            let mut bounded = Vec::new();
            for (axis, c) in ["x", "y", "z"].into_iter().zip([&a.x, &a.y, &a.z]) {
                let identified = match term {
                    NoiseTerm::WhiteNoise => c.white_noise_density,
                    NoiseTerm::RandomWalk => c.random_walk,
                };
                match identified.or_else(|| noise_bound(term, c)) {
                    Some(v) => values.push(v),
                    None => break,
                }
                if identified.is_none() {
                    bounded.push(axis);
                }
            }
            let key = match term {
                NoiseTerm::WhiteNoise => "noise_density",
                NoiseTerm::RandomWalk => "random_walk",
            };
            if values.len() < 3 {
                let _ = writeln!(
                    out,
                    "# {name}_{key}: not identified (an axis has no Allan curve)"
                );
                continue;
            }
            if !bounded.is_empty() {
                let _ = writeln!(
                    out,
                    "# {name}_{key}: upper bound on axis {}: no slope {} part in this record, the value is the smallest {} over its averaging times (the upper end of its {:.0} % bounds)",
                    bounded.join(", "),
                    match term {
                        NoiseTerm::WhiteNoise => "-1/2",
                        NoiseTerm::RandomWalk => "+1/2",
                    },
                    match term {
                        NoiseTerm::WhiteNoise => "ADEV(tau) sqrt(tau)",
                        NoiseTerm::RandomWalk => "ADEV(tau) sqrt(3 / tau)",
                    },
                    100.0 * a.confidence
                );
            }
            let _ = writeln!(out, "{name}_{key}: {}  # [{unit}]", rms(&values) * to_si);
        }
    }
    let rate = rate?;
    let _ = writeln!(out, "rostopic: /imu0\nupdate_rate: {rate}  # [Hz]");
    Some(out)
}

/// A noise term of the Allan deviation with a power-law slope.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoiseTerm {
    /// White noise, slope -1/2: `ADEV = N / sqrt(tau)`.
    WhiteNoise,
    /// Random walk, slope +1/2: `ADEV = K sqrt(tau / 3)`.
    RandomWalk,
}

/// The largest value of `term` the record allows on one axis: each term alone adds to the
/// Allan variance, so at every tau `N <= ADEV(tau) sqrt(tau)` and
/// `K <= ADEV(tau) sqrt(3 / tau)`; the smallest of these over the curve's taus, taken at
/// its upper confidence bound. `None` for an empty curve.
pub fn noise_bound(term: NoiseTerm, c: &crate::estimate::allan::AxisCurve) -> Option<f64> {
    c.tau_s
        .iter()
        .zip(&c.adev_hi)
        .filter(|(t, v)| **t > 0.0 && v.is_finite())
        .map(|(t, v)| match term {
            NoiseTerm::WhiteNoise => v * t.sqrt(),
            NoiseTerm::RandomWalk => v * (3.0 / t).sqrt(),
        })
        .min_by(f64::total_cmp)
}

/// `report.json` bytes.
pub fn to_json(report: &Report) -> Vec<u8> {
    let mut v = serde_json::to_vec_pretty(report).expect("a report always serialises");
    v.push(b'\n');
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::allan::AxisCurve;

    fn curve(tau_s: Vec<f64>, adev_hi: Vec<f64>) -> AxisCurve {
        AxisCurve {
            adev: adev_hi.clone(),
            adev_lo: adev_hi.clone(),
            tau_s,
            edf: vec![10.0; adev_hi.len()],
            noise: vec![crate::estimate::allan::PowerLawNoise::WhiteFm; adev_hi.len()],
            adev_hi,
            white_noise_density: None,
            random_walk: None,
            bias_instability: None,
        }
    }

    #[test]
    fn noise_bounds_are_the_tightest_over_the_curve() {
        // Pure white noise N = 2: ADEV sqrt(tau) = 2 at every tau, and the random walk's
        // bound is tightest at the longest tau: 2 / sqrt(8) * sqrt(3 / 8).
        let taus = vec![0.5, 1.0, 2.0, 4.0, 8.0];
        let c = curve(taus.clone(), taus.iter().map(|t| 2.0 / t.sqrt()).collect());
        let n = noise_bound(NoiseTerm::WhiteNoise, &c).unwrap();
        assert!((n - 2.0).abs() < 1e-12, "{n}");
        let k = noise_bound(NoiseTerm::RandomWalk, &c).unwrap();
        assert!(
            (k - 2.0 / 8f64.sqrt() * (3.0f64 / 8.0).sqrt()).abs() < 1e-12,
            "{k}"
        );
        assert_eq!(
            noise_bound(NoiseTerm::RandomWalk, &curve(vec![], vec![])),
            None
        );
    }
}
