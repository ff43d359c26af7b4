//! The Allan deviation and the dead-reckoning drift validated against the injected model
//! (`validate::allan`, `validate::dead_reckoning`): size (the correct truth passes over
//! seeds), power (a wrong noise density or random walk fails), and the white-noise-only
//! curve inside its band at every tau. Simulated in memory with the reader's own
//! accumulator, so a run takes a fraction of a second.

use crate::common::*;
use imubench::dataset::read;
use imubench::pipeline;
use imubench::report::Report;
use imubench::scenario::SensorKind;
use imubench::validate::{Check, CheckId, Estimator, Quantity};

fn any_allan(id: &CheckId) -> bool {
    id.estimator == Estimator::Allan
}

fn accelerometer_allan(id: &CheckId) -> bool {
    any_allan(id) && id.sensor == SensorKind::Accelerometer
}

fn adev(id: &CheckId) -> bool {
    any_allan(id) && id.quantity == Quantity::Adev
}

fn allan_random_walk(id: &CheckId) -> bool {
    any_allan(id) && id.quantity == Quantity::RandomWalk
}

fn gyroscope_allan_random_walk(id: &CheckId) -> bool {
    allan_random_walk(id) && id.sensor == SensorKind::Gyroscope
}

fn white_noise_density(id: &CheckId) -> bool {
    any_allan(id) && id.quantity == Quantity::WhiteNoiseDensity
}

fn dead_reckoning(id: &CheckId) -> bool {
    id.estimator == Estimator::DeadReckoning
}

/// static-6h's error model on a shorter hold at a lower rate.
fn short_static(minutes: f64, rate: f64, seed: u64) -> String {
    format!(
        "[scenario]\nname = \"short-static\"\nseed = {seed}\n[arm]\nprotocol = \"segments\"\n\
         [[arm.segments]]\nkind = \"hold\"\nduration_s = {}\nphi_deg = 0.0\ntheta_deg = 0.0\n\
         [accelerometer]\nrange_g = 4.0\nbits = 16\nrate_hz = {rate}\n\
         noise_density_ug_rthz = [120.0, 120.0, 150.0]\nrandom_walk_ug_rths = [3.0, 3.0, 4.0]\n\
         bias_instability = {{ std_mg = 0.02, correlation_time_s = 300.0 }}\n\
         [gyroscope]\nrange_dps = 2000.0\nbits = 16\nrate_hz = {rate}\n\
         noise_density_mdps_rthz = [5.0, 5.0, 6.0]\nrandom_walk_dps_rths = [2e-4, 2e-4, 3e-4]\n\
         bias_instability = {{ std_dps = 0.002, correlation_time_s = 300.0 }}\n",
        minutes * 60.0
    )
}

/// The dataset as `read_dataset` would see it (long records kept), in memory.
fn dataset(text: &str) -> read::Dataset {
    pipeline::simulate_in_memory(&load(text, &[]))
}

fn build(ds: &read::Dataset) -> Report {
    imubench::analysis::analyze(ds, 0.99).unwrap()
}

fn checks(r: &Report, which: fn(&CheckId) -> bool) -> Vec<&Check> {
    r.validation
        .as_ref()
        .unwrap()
        .checks
        .iter()
        .filter(|c| which(&c.check))
        .collect()
}

fn failed(r: &Report, which: fn(&CheckId) -> bool) -> Vec<String> {
    checks(r, which)
        .into_iter()
        .filter(|c| !c.passed())
        .map(|c| {
            let m = c.numbers();
            format!(
                "{} {} vs {} tol {}",
                c.check, m.estimate, m.truth, m.tolerance
            )
        })
        .collect()
}

#[test]
fn the_injected_model_passes_over_seeds() {
    // 15 minutes at 40 Hz of static-6h's model: per-tau bands, identified terms and the
    // drift integral all pass, for each of 5 seeds (run confidence 0.99 each, so the
    // chance that a correct model fails one of the 5 is below 5%; these seeds are fixed).
    for seed in 1..=5 {
        let r = build(&dataset(&short_static(15.0, 40.0, seed)));
        let allan = checks(&r, any_allan);
        // Both sensors, 3 axes, >= 14 taus each; white noise identified on every axis.
        assert!(
            allan.len() >= 2 * 3 * 14,
            "seed {seed}: {} checks",
            allan.len()
        );
        assert_eq!(checks(&r, white_noise_density).len(), 6, "seed {seed}");
        assert_eq!(checks(&r, dead_reckoning).len(), 3, "seed {seed}");
        let bad = [failed(&r, any_allan), failed(&r, dead_reckoning)].concat();
        assert!(bad.is_empty(), "seed {seed}: {bad:?}");
        let dr = r
            .gyroscope
            .as_ref()
            .unwrap()
            .dead_reckoning
            .as_ref()
            .unwrap();
        assert_eq!(dr.horizons.len(), 3);
        assert!(dr.horizons.iter().all(|h| h.accel_tilt_deg.is_some()));
    }
}

#[test]
fn a_wrong_noise_density_or_random_walk_fails() {
    // White noise 5 mdps/sqrt(Hz) and a strong random walk 5e-3 deg/s/sqrt(s) (the
    // curves cross near 3 N^2 / K^2 = 3 s), no Gauss-Markov, 20 min at 50 Hz. The correct
    // truth passes; the truth with N 20% high, or with K doubled, fails.
    let text = "[scenario]\nname = \"p\"\nseed = 4\n[arm]\nprotocol = \"segments\"\n\
         [[arm.segments]]\nkind = \"hold\"\nduration_s = 1200.0\nphi_deg = 0.0\ntheta_deg = 0.0\n\
         [gyroscope]\nrange_dps = 250.0\nbits = 16\nrate_hz = 50.0\n\
         noise_density_mdps_rthz = 5.0\nrandom_walk_dps_rths = 5e-3\n";
    let ds = dataset(text);
    let good = build(&ds);
    assert!(
        failed(&good, any_allan).is_empty(),
        "{:?}",
        failed(&good, any_allan)
    );
    assert!(!checks(&good, gyroscope_allan_random_walk).is_empty());
    let perturbed = |f: &dyn Fn(&mut imubench::sensor::SensorTruth)| {
        let mut d = ds.clone();
        let t = d.manifest.truth.as_mut().unwrap();
        f(t.get_mut(&SensorKind::Gyroscope).unwrap());
        build(&d)
    };
    let nd = perturbed(&|t| t.noise_std = t.noise_std.map(|s| 1.2 * s));
    assert!(!failed(&nd, white_noise_density).is_empty());
    assert!(failed(&nd, adev).len() >= 3);
    let k = perturbed(&|t| t.random_walk = t.random_walk.map(|k| 2.0 * k));
    assert!(!failed(&k, allan_random_walk).is_empty());
    assert!(!failed(&k, adev).is_empty());
    // The drift integral of the correct truth passes as well.
    assert!(failed(&good, dead_reckoning).is_empty());
}

#[test]
fn white_noise_only_lies_in_its_band_at_every_tau() {
    // 12 minutes at 100 Hz of white noise only, 16-bit converters (sigma >> LSB): every
    // tau of every axis of both sensors inside its band, and no random walk or bias
    // instability identified (so none checked).
    let text = "[scenario]\nname = \"w\"\nseed = 8\n[arm]\nprotocol = \"segments\"\n\
         [[arm.segments]]\nkind = \"hold\"\nduration_s = 720.0\nphi_deg = 0.0\ntheta_deg = 0.0\n\
         [accelerometer]\nrange_g = 4.0\nbits = 16\nrate_hz = 100.0\nnoise_density_ug_rthz = 150.0\n\
         [gyroscope]\nrange_dps = 250.0\nbits = 16\nrate_hz = 100.0\nnoise_density_mdps_rthz = 8.0\n";
    let r = build(&dataset(text));
    let per_tau = checks(&r, adev);
    let taus = r
        .accelerometer
        .as_ref()
        .unwrap()
        .allan
        .as_ref()
        .unwrap()
        .x
        .tau_s
        .len();
    assert_eq!(per_tau.len(), 2 * 3 * taus);
    assert!(
        failed(&r, any_allan).is_empty(),
        "{:?}",
        failed(&r, any_allan)
    );
    assert_eq!(checks(&r, allan_random_walk).len(), 0);
}

#[test]
#[ignore = "Monte Carlo over 200 seeds: about a minute"]
fn monte_carlo_pass_rate_of_the_allan_checks() {
    // Size: with the run confidence 0.99 over ~140 checks, the fraction of seeds where any
    // Allan or drift check fails must stay near or below 1% (Sidak is conservative here:
    // adjacent taus are correlated). Power: the N + 20% truth fails nearly always.
    let seeds = 200;
    let (mut any_fail, mut power) = (0, 0);
    for seed in 0..seeds {
        let ds = dataset(&short_static(15.0, 40.0, 1000 + seed));
        let r = build(&ds);
        if !(failed(&r, any_allan).is_empty() && failed(&r, dead_reckoning).is_empty()) {
            any_fail += 1;
            eprintln!("seed {seed}: {:?}", failed(&r, any_allan));
        }
        let mut d = ds.clone();
        let t = d.manifest.truth.as_mut().unwrap();
        let a = t.get_mut(&SensorKind::Accelerometer).unwrap();
        a.noise_std = a.noise_std.map(|s| 1.2 * s);
        if !failed(&build(&d), accelerometer_allan).is_empty() {
            power += 1;
        }
    }
    eprintln!("size: {any_fail}/{seeds} runs with a failed check; power: {power}/{seeds}");
    assert!(any_fail as f64 / seeds as f64 <= 0.03, "{any_fail}/{seeds}");
    assert!(power as f64 / seeds as f64 >= 0.95, "{power}/{seeds}");
}

/// Over `seeds` seeds of static-6h's model cut to `minutes` at `rate` Hz: the number of
/// curve points (taus x axes x sensors) and how many of them have the injected
/// (predicted) ADEV outside the report's 95% band, with the Greenhall edf the report uses
/// and with the white-FM edf at every tau (the bands before).
/// `scale` multiplies the predicted curve (1: the injected model; else a wrong one, for
/// power).
fn band_coverage(
    minutes: f64,
    rate: f64,
    seeds: std::ops::Range<u64>,
    scale: f64,
) -> (usize, usize, usize) {
    use imubench::estimate::allan::chi2_quantile;
    use imubench::validate::allan::{Stretch, axis_noise, edf_white, predicted_curve};
    let (mut points, mut outside, mut outside_white) = (0, 0, 0);
    for seed in seeds {
        let ds = dataset(&short_static(minutes, rate, seed));
        let r = build(&ds);
        for kind in [SensorKind::Accelerometer, SensorKind::Gyroscope] {
            let bench = r.benchmark(kind).unwrap();
            let a = bench.allan.as_ref().unwrap();
            let truth = &ds.manifest.truth.as_ref().unwrap()[&kind];
            let st = Stretch::of(bench, a.segment, a.samples as f64 / a.rate_hz).unwrap();
            let noise = axis_noise(kind, truth, &st);
            for (j, c) in [&a.x, &a.y, &a.z].into_iter().enumerate() {
                let pred = predicted_curve(&noise[j], c, a.samples);
                for i in 0..c.tau_s.len() {
                    let p = scale * pred[i].0;
                    points += 1;
                    if p < c.adev_lo[i] || p > c.adev_hi[i] {
                        outside += 1;
                    }
                    let m = (c.tau_s[i] * a.rate_hz).round();
                    let e = edf_white(a.samples as f64 + 1.0, m);
                    let lo = c.adev[i] * (e / chi2_quantile(0.975, e)).sqrt();
                    let hi = c.adev[i] * (e / chi2_quantile(0.025, e)).sqrt();
                    if p < lo || p > hi {
                        outside_white += 1;
                    }
                }
            }
        }
    }
    (points, outside, outside_white)
}

#[test]
#[ignore = "Monte Carlo over 100 seeds of 60-minute records: about two minutes"]
fn monte_carlo_band_coverage() {
    let (n, out, white) = band_coverage(60.0, 50.0, 2000..2100, 1.0);
    eprintln!(
        "points {n}: predicted curve outside the 95% band at {out} ({:.2}%), with white-FM edf at {white} ({:.2}%)",
        100.0 * out as f64 / n as f64,
        100.0 * white as f64 / n as f64
    );
}

#[test]
fn the_injected_curve_lies_outside_the_95_percent_band_at_about_5_percent_of_taus() {
    // 12 seeds of 15 minutes at 40 Hz: about 1000 points, 5% of them ~ 50 with a binomial
    // sd of 7 were they independent; adjacent taus share data (positively correlated), so
    // the count spreads wider: 2.5% to 8% is a 3-sd window for twice the binomial sd.
    let (n, out, white) = band_coverage(15.0, 40.0, 300..312, 1.0);
    let f = out as f64 / n as f64;
    assert!(n >= 900, "{n} points");
    assert!(
        (0.025..=0.08).contains(&f),
        "{out} of {n} outside, white-FM edf {white}"
    );
    // Power: a curve 1.5x the injected one is outside the band at most taus.
    let (n, out, _) = band_coverage(15.0, 40.0, 300..304, 1.5);
    assert!(out as f64 > 0.5 * n as f64, "{out} of {n}");
}

/// A wrong manifest truth of one sensor of `ds`.
type Perturbation = fn(&mut imubench::sensor::SensorTruth);

fn gm_half(t: &mut imubench::sensor::SensorTruth) {
    t.bias_instability.std = t.bias_instability.std.map(|q| 0.5 * q);
}

fn gm_one_and_a_half(t: &mut imubench::sensor::SensorTruth) {
    t.bias_instability.std = t.bias_instability.std.map(|q| 1.5 * q);
}

fn rw_one_and_a_half(t: &mut imubench::sensor::SensorTruth) {
    t.random_walk = t.random_walk.map(|k| 1.5 * k);
}

const PERTURBATIONS: [(&str, Perturbation); 3] = [
    ("Gauss-Markov std 0.5x", gm_half),
    ("Gauss-Markov std 1.5x", gm_one_and_a_half),
    ("random walk 1.5x", rw_one_and_a_half),
];

/// The failed checks of `ds` analysed with sensor `kind`'s truth perturbed by `f`.
fn failed_with(ds: &read::Dataset, kind: SensorKind, f: Perturbation) -> Vec<String> {
    let mut d = ds.clone();
    f(d.manifest.truth.as_mut().unwrap().get_mut(&kind).unwrap());
    let r = build(&d);
    r.validation
        .as_ref()
        .unwrap()
        .checks
        .iter()
        .filter(|c| !c.passed())
        .map(|c| c.check.to_string())
        .collect()
}

/// static-6h with `sets` (e.g. a shorter hold): the correct truth must pass; returns the
/// perturbations (sensor, what) whose wrong truth fails no check.
fn static_6h_passing_wrong_truths(sets: &[&str]) -> Vec<(SensorKind, &'static str)> {
    let ds = pipeline::simulate_in_memory(&load(&preset("static-6h"), sets));
    let good = build(&ds);
    let bad: Vec<_> = good
        .validation
        .as_ref()
        .unwrap()
        .checks
        .iter()
        .filter(|c| !c.passed())
        .map(|c| c.check.to_string())
        .collect();
    assert!(bad.is_empty(), "correct truth fails {bad:?}");
    // Every tau's upper bound finite and within the edf-3 factor of the estimate (at 95%,
    // sqrt(3 / chi2_3(0.025)) = 3.73), the lower one above 0.58 x.
    for kind in [SensorKind::Accelerometer, SensorKind::Gyroscope] {
        let a = good.benchmark(kind).unwrap().allan.as_ref().unwrap();
        for c in [&a.x, &a.y, &a.z] {
            assert!(c.tau_s.len() >= 15, "{kind:?}: {} taus", c.tau_s.len());
            for i in 0..c.tau_s.len() {
                let (hi, lo) = (c.adev_hi[i] / c.adev[i], c.adev_lo[i] / c.adev[i]);
                assert!(
                    hi.is_finite() && hi <= 3.74 && lo >= 0.577,
                    "{kind:?} tau {}: [{lo}, {hi}] x, edf {}",
                    c.tau_s[i],
                    c.edf[i]
                );
            }
        }
    }
    let mut passing = Vec::new();
    for kind in [SensorKind::Accelerometer, SensorKind::Gyroscope] {
        for (what, f) in PERTURBATIONS {
            let failed = failed_with(&ds, kind, f);
            eprintln!("{kind:?} {what}: {} failed {failed:?}", failed.len());
            if failed.is_empty() {
                passing.push((kind, what));
            }
        }
    }
    passing
}

#[test]
fn static_6h_at_50_hz_passes_and_fails_a_wrong_random_walk() {
    // 3 h at 50 Hz (about 6 s in release): the correct truth passes, a random walk 1.5x
    // too large fails on both sensors (the per-tau checks at 20-160 s, where it dominates
    // and the edf is still ~100). A Gauss-Markov std 0.5x or 1.5x is not caught on a
    // record this short (module docs of validate::allan: below the record's information).
    let passing = static_6h_passing_wrong_truths(&[
        "arm.segments.0.duration_s=10800",
        "accelerometer.rate_hz=50.0",
        "gyroscope.rate_hz=50.0",
    ]);
    assert!(
        passing
            .iter()
            .all(|(_, what)| what.starts_with("Gauss-Markov")),
        "{passing:?}"
    );
}

#[test]
#[ignore = "static-6h in memory: 4.3 M samples per sensor, about a minute"]
fn static_6h_fails_a_wrong_gauss_markov_or_random_walk() {
    // The full record: a random walk 1.5x fails on both sensors, a Gauss-Markov std 1.5x
    // on the gyroscope (the spectral check). The accelerometer's Gauss-Markov (0.5x,
    // 1.5x) and the gyroscope's 0.5x (caught on 8 of seeds 1-10) may pass: below or near
    // the record's information (validate::spectrum; static_6h_power_table).
    let passing = static_6h_passing_wrong_truths(&[]);
    let known = [
        (SensorKind::Accelerometer, "Gauss-Markov std 0.5x"),
        (SensorKind::Accelerometer, "Gauss-Markov std 1.5x"),
        (SensorKind::Gyroscope, "Gauss-Markov std 0.5x"),
    ];
    assert!(passing.iter().all(|p| known.contains(p)), "{passing:?}");
}

#[test]
#[ignore = "static-6h in memory over 5 seeds: about two minutes"]
fn static_6h_correct_truth_passes_over_seeds() {
    // Size on the full record: the Allan and drift checks of the correct truth pass at run
    // confidence 0.99, so two or more of 5 seeds fail with probability under 0.1%. Seed
    // 65 fails one check: the gyroscope's y AVAR at tau = 0.01 s is 0.27% below the
    // prediction, 4.5 sd at edf 2.1e6 (not explained: a rare draw or a 0.3% error of the
    // white variance model at sigma = 1.16 LSB).
    let mut failing = Vec::new();
    for seed in 61..66 {
        let set = format!("scenario.seed={seed}");
        let ds = pipeline::simulate_in_memory(&load(&preset("static-6h"), &[&set]));
        let r = build(&ds);
        let bad = [failed(&r, any_allan), failed(&r, dead_reckoning)].concat();
        eprintln!("seed {seed}: {bad:?}");
        if !bad.is_empty() {
            failing.push(seed);
        }
    }
    assert!(failing.len() <= 1, "{failing:?}");
}

/// The white-noise stream behind static-6h's seed-65 outlier (gyroscope y, AVAR at
/// tau 0.01 s 0.27 % low): the sample variance of that stream's y draws over the record's
/// 4.32 M samples, against the spread of the same statistic over seeds 1-200 (`sqrt(2/n)`
/// for a standard normal sampler). Measured: seed 65's y draws have a variance -4.30 sd
/// off (x -0.22, z -0.77), and over seeds 1-200 the 600 standardised deviations have mean
/// -0.054 and sd 1.037, a standard normal's: the sampler is sound and seed 65 is a 4-sd
/// draw of the noise itself, not an error of the Allan estimator or its prediction (the
/// run's per-check quantile at 0.99 over 158 checks is about 4.1 sd: a false alarm the
/// run's 1 % allows).
#[test]
#[ignore = "draws 200 x 13 million normals (about a minute)"]
fn static_6h_seed_65_outlier_is_the_white_noise_draw_itself() {
    use imubench::rng::{Source, Term, stream};
    use rand_distr::{Distribution, StandardNormal};
    let n = 21_600 * 200;
    let deviation = |seed: u64| -> [f64; 3] {
        let mut r = stream(seed, Source::Gyroscope, Term::WhiteNoise, 0);
        let mut s2 = [0.0f64; 3];
        for _ in 0..n {
            for v in &mut s2 {
                let x: f64 = StandardNormal.sample(&mut r);
                *v += x * x;
            }
        }
        s2.map(|v| (v / n as f64 - 1.0) / (2.0 / n as f64).sqrt())
    };
    let z65 = deviation(65);
    eprintln!("seed 65: standardised variance deviations {z65:?}");
    assert!(z65[1] < -3.5, "{z65:?}");
    let zs: Vec<f64> = (1..=200u64).flat_map(deviation).collect();
    let m = zs.iter().sum::<f64>() / zs.len() as f64;
    let sd = (zs.iter().map(|z| (z - m).powi(2)).sum::<f64>() / (zs.len() - 1) as f64).sqrt();
    eprintln!(
        "seeds 1-200: mean {m:.3}, sd {sd:.3} over {} axes",
        zs.len()
    );
    // 600 values: the mean's sd is 0.041, the sd's about 0.029.
    assert!(
        m.abs() < 0.2 && (sd - 1.0).abs() < 0.15,
        "mean {m}, sd {sd}"
    );
}

/// static-6h's accelerometer model (per-sample white std, random walk K, Gauss-Markov q,
/// T_c = 300 s) at `rate` Hz, unquantized: the noise of each axis.
fn spectral_model(
    rate: f64,
    k_scale: f64,
    q_scale: f64,
) -> [imubench::validate::allan::AxisNoise; 3] {
    let nd = [120e-6, 120e-6, 150e-6];
    let k = [3e-6, 3e-6, 4e-6];
    std::array::from_fn(|j| {
        let sigma = nd[j] * rate.sqrt();
        imubench::validate::allan::AxisNoise {
            rate_hz: rate,
            sigma,
            white_var: sigma * sigma,
            mean_error: 0.0,
            random_walk: k_scale * k[j],
            gm_std: q_scale * 2e-5,
            gm_tau_s: 300.0,
            gain: 1.0,
            linear: true,
            lsb: 0.0,
            filter: None,
        }
    })
}

/// 1-s block means of `seconds` of the process `noise` describes (white, random walk
/// starting at 0, stationary AR(1) Gauss-Markov), drawn directly.
fn simulated_blocks(
    noise: &[imubench::validate::allan::AxisNoise; 3],
    seconds: usize,
    seed: u64,
) -> imubench::estimate::allan::BlockMeans {
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let b = noise[0].rate_hz.round() as usize;
    let axes = std::array::from_fn(|j| {
        let n = &noise[j];
        let a = (-1.0 / (n.gm_tau_s * n.rate_hz)).exp();
        let innovation = (1.0 - a * a).sqrt() * n.gm_std;
        let step = n.random_walk / n.rate_hz.sqrt();
        let mut normal = || -> f64 { StandardNormal.sample(&mut rng) };
        let (mut gm, mut rw) = (n.gm_std * normal(), 0.0);
        (0..seconds)
            .map(|_| {
                let mut s = 0.0;
                for _ in 0..b {
                    s += n.sigma * normal() + rw + gm;
                    rw += step * normal();
                    gm = a * gm + innovation * normal();
                }
                s / b as f64
            })
            .collect()
    });
    imubench::estimate::allan::BlockMeans {
        block_samples: b,
        axes,
    }
}

/// The standardised spectral statistics `(estimate - truth) / sd` of the simulated
/// record against `manifest`: `[random walk, Gauss-Markov]`.
fn spectral_z(
    manifest: &[imubench::validate::allan::AxisNoise; 3],
    blocks: &imubench::estimate::allan::BlockMeans,
) -> [f64; 2] {
    use imubench::validate::Tolerance;
    let m = imubench::validate::spectrum::spectral_checks(
        SensorKind::Accelerometer,
        manifest,
        blocks,
        false,
    );
    assert_eq!(m.len(), 2, "{m:?}");
    let z = |i: usize| match m[i].tolerance {
        Tolerance::Gaussian { normal_sd, .. } => (m[i].estimate - m[i].truth) / normal_sd,
        _ => panic!("{:?}", m[i].tolerance),
    };
    [z(0), z(1)]
}

/// Over `seeds`, the standardised spectral statistics of records simulated with
/// static-6h's accelerometer model at `rate` Hz for `seconds`: `size` against the correct
/// manifest (`[random walk, Gauss-Markov]`), `power` against wrong ones (the statistic
/// in the perturbed term's direction) for Gauss-Markov std 0.5x, 1.5x, 2x and random walk
/// 1.5x, 0.5x. The block means' white part is `N^2` per 1-s block at any rate, so a low
/// rate gives static-6h's statistic at a fraction of the draws.
fn spectral_size_and_power(
    rate: f64,
    seconds: usize,
    seeds: std::ops::Range<u64>,
) -> ([Vec<f64>; 2], Vec<[f64; 5]>) {
    let truth = spectral_model(rate, 1.0, 1.0);
    let wrong = [
        (spectral_model(rate, 1.0, 0.5), 1),
        (spectral_model(rate, 1.0, 1.5), 1),
        (spectral_model(rate, 1.0, 2.0), 1),
        (spectral_model(rate, 1.5, 1.0), 0),
        (spectral_model(rate, 0.5, 1.0), 0),
    ];
    let mut size = [Vec::new(), Vec::new()];
    let mut power = Vec::new();
    for seed in seeds {
        let blocks = simulated_blocks(&truth, seconds, seed);
        let z = spectral_z(&truth, &blocks);
        size[0].push(z[0]);
        size[1].push(z[1]);
        power.push(
            wrong
                .each_ref()
                .map(|(m, term)| spectral_z(m, &blocks)[*term]),
        );
    }
    (size, power)
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let s = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt();
    (m, s)
}

/// The per-check z of static-6h's validation at run confidence 0.99 over its ~160
/// checks: `Phi^-1(1 - (1 - 0.99^(1/160)) / 2)`.
const RUN_Z: f64 = 3.9;

#[test]
fn spectral_checks_are_centred_and_fail_a_wrong_random_walk() {
    // 30 simulated 6-h records at 5 Hz (about 2 s in release). Size: the 60 standardised
    // statistics have mean 0 (sd of the mean 1/sqrt(30) = 0.18 per term: 3.5 sd = 0.64)
    // and sd 1 (29 df: 99.9% of sample sds in [0.62, 1.42]), none beyond RUN_Z (about
    // 60 x 1e-4 of a chance). Power: a random walk 1.5x or 0.5x fails every record
    // (measured mean z -9.8 and +17, sd under 2); a Gauss-Markov std 2x too (the
    // statistic's noncentrality from the Fisher information, module docs of
    // validate::spectrum: over 8 on the three axes); 0.5x and 1.5x move z by 2-3 sd
    // (noncentrality 2.0 and 3.4): the mean over 30 records is beyond 1 on the right side.
    let (size, power) = spectral_size_and_power(5.0, 21_600, 1..31);
    for (i, z) in size.iter().enumerate() {
        let (m, s) = mean_sd(z);
        assert!(
            m.abs() < 0.64 && (0.62..1.42).contains(&s),
            "term {i}: mean {m} sd {s}"
        );
        assert!(z.iter().all(|z| z.abs() < RUN_Z), "term {i}: {z:?}");
    }
    let column = |i: usize| power.iter().map(|p| p[i]).collect::<Vec<_>>();
    assert!(
        column(2).iter().all(|z| *z < -RUN_Z),
        "GM 2x {:?}",
        column(2)
    );
    assert!(
        column(3).iter().all(|z| *z < -RUN_Z),
        "RW 1.5x {:?}",
        column(3)
    );
    assert!(
        column(4).iter().all(|z| *z > RUN_Z),
        "RW 0.5x {:?}",
        column(4)
    );
    assert!(mean_sd(&column(0)).0 > 1.0, "GM 0.5x {:?}", column(0));
    assert!(mean_sd(&column(1)).0 < -1.0, "GM 1.5x {:?}", column(1));
}

#[test]
#[ignore = "400 simulated 6-h records at 20 Hz: several minutes"]
fn monte_carlo_size_and_power_of_the_spectral_checks() {
    // Size: the rate of |z| > 2.576 (a per-check 99% check) over 400 records per term,
    // against 1%: a binomial 99.9% interval for 400 trials at p = 0.01 reaches 11; the
    // mean within 3.5 sd (0.18) of 0, the sd within 10% of 1.
    let (size, power) = spectral_size_and_power(20.0, 21_600, 1..401);
    for (i, z) in size.iter().enumerate() {
        let (m, s) = mean_sd(z);
        let beyond = z.iter().filter(|z| z.abs() > 2.576).count();
        eprintln!("term {i}: mean {m:.3} sd {s:.3}, |z| > 2.576 in {beyond} of 400");
        assert!(
            m.abs() < 0.18 && (0.9..1.1).contains(&s) && beyond <= 11,
            "term {i}"
        );
    }
    for (i, what) in ["GM 0.5x", "GM 1.5x", "GM 2x", "RW 1.5x", "RW 0.5x"]
        .iter()
        .enumerate()
    {
        let z: Vec<f64> = power.iter().map(|p| p[i]).collect();
        let (m, s) = mean_sd(&z);
        let caught = z.iter().filter(|z| z.abs() > RUN_Z).count();
        eprintln!("{what}: z mean {m:.2} sd {s:.2}, beyond {RUN_Z} in {caught} of 400");
    }
}

/// The checks that fail when static-6h's data are validated against `truth` (the
/// benchmark computed once, with the correct manifest).
fn revalidate_failed(
    ds: &read::Dataset,
    report: &Report,
    truth: &std::collections::BTreeMap<SensorKind, imubench::sensor::SensorTruth>,
) -> Vec<CheckId> {
    let benches: Vec<_> = ds
        .sensors
        .iter()
        .map(|d| (d.steady().0, report.benchmark(d.kind).unwrap().clone()))
        .collect();
    imubench::validate::validate(truth, &ds.scenario, &benches, 0.99)
        .checks
        .iter()
        .filter(|c| !c.passed())
        .map(|c| c.check)
        .collect()
}

fn spectral(c: &CheckId) -> bool {
    matches!(
        c.quantity,
        Quantity::SpectrumGaussMarkov | Quantity::SpectrumRandomWalk
    )
}

/// Random walk 0.5x.
fn rw_half(t: &mut imubench::sensor::SensorTruth) {
    t.random_walk = t.random_walk.map(|k| 0.5 * k);
}

/// Per seed of static-6h and per (sensor, perturbation of PERTURBATIONS and random walk
/// 0.5x): whether a check other than the spectral ones fails that did not fail with the
/// correct truth, and whether a spectral check of that sensor fails; and the correct
/// truth's failures.
type SeedRow = (Vec<CheckId>, Vec<[bool; 2]>);

fn static_6h_catches(seed: u64) -> SeedRow {
    let set = format!("scenario.seed={seed}");
    let ds = pipeline::simulate_in_memory(&load(&preset("static-6h"), &[&set]));
    let good = build(&ds);
    let truth = ds.manifest.truth.clone().unwrap();
    let base = revalidate_failed(&ds, &good, &truth);
    let mut row = Vec::new();
    for kind in [SensorKind::Accelerometer, SensorKind::Gyroscope] {
        for f in PERTURBATIONS
            .iter()
            .map(|p| p.1)
            .chain([rw_half as Perturbation])
        {
            let mut t = truth.clone();
            f(t.get_mut(&kind).unwrap());
            let failed = revalidate_failed(&ds, &good, &t);
            let old = failed.iter().any(|c| !spectral(c) && !base.contains(c));
            let new = failed.iter().any(|c| c.sensor == kind && spectral(c));
            row.push([old, new]);
        }
    }
    eprintln!(
        "seed {seed}: correct truth fails {:?}; caught (other checks, spectral) accelerometer [GM 0.5x, GM 1.5x, RW 1.5x, RW 0.5x], gyroscope [same]: {row:?}",
        base.iter().map(|c| c.to_string()).collect::<Vec<_>>()
    );
    (base, row)
}

#[test]
#[ignore = "static-6h in memory over seeds 1-10: about three minutes"]
fn static_6h_power_table() {
    // The table of docs/validation.md. The spectral checks catch a random walk 1.5x or
    // 0.5x on both sensors and the gyroscope's Gauss-Markov std 1.5x on every seed, its
    // 0.5x on most (noncentrality about 5 against the run's z of 3.9); the
    // accelerometer's Gauss-Markov std 0.5x and 1.5x are below what one 6-h record holds
    // (noncentrality 2.0 and 3.4 for the most powerful test: validate::spectrum).
    let rows: Vec<SeedRow> = (1..=10).map(static_6h_catches).collect();
    let count = |i: usize, j: usize| rows.iter().filter(|r| r.1[i][j]).count();
    let names = ["GM 0.5x", "GM 1.5x", "RW 1.5x", "RW 0.5x"];
    for (i, what) in names.iter().enumerate() {
        eprintln!(
            "{what}: accelerometer other checks {}/10, spectral {}/10; gyroscope other checks {}/10, spectral {}/10",
            count(i, 0),
            count(i, 1),
            count(i + 4, 0),
            count(i + 4, 1)
        );
    }
    for i in [2, 3, 5, 6, 7] {
        assert_eq!(count(i, 1), 10, "perturbation {i}");
    }
    assert!(count(4, 1) >= 6, "gyroscope GM 0.5x");
    assert!(rows.iter().all(|r| !r.0.iter().any(spectral)));
}

#[test]
#[ignore = "static-6h in memory over seeds 11-80: about ten minutes"]
fn static_6h_spectral_size() {
    // The correct manifest: the four spectral checks of a run (each at the run's
    // Sidak-corrected per-check confidence, 1 - 0.01 / ~160) fail in about 4 x 70 / 16000
    // = 0.02 of 70 runs: none may fail (Poisson: P(>= 1) = 2%).
    let mut failing = Vec::new();
    for seed in 11..=80 {
        let set = format!("scenario.seed={seed}");
        let ds = pipeline::simulate_in_memory(&load(&preset("static-6h"), &[&set]));
        let r = build(&ds);
        let bad = failed(&r, spectral);
        let all = failed(&r, |_| true);
        eprintln!("seed {seed}: spectral {bad:?}; any check {}", all.len());
        if !bad.is_empty() {
            failing.push(seed);
        }
    }
    assert!(failing.is_empty(), "{failing:?}");
}
