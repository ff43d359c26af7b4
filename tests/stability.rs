//! Value stability per stage ("which stage moved"), not correctness: the first values of
//! each named random stream, of the arm's trajectory, of the error chain and of the ADC,
//! pinned bit-exactly (as rand_distr's `value_stability` tests do). When a whole-file hash
//! in tests/golden.rs changes, these say which stage moved it.
//!
//! The rule is the golden test's: a change that alters these values must be deliberate:
//! bump the dataset `format_version` (src/dataset/manifest.rs) and update the pins here
//! (and the hashes in tests/golden.rs) in the same commit. Each failure prints the values
//! now produced, `{:?}`-formatted so they paste back as exact f64 literals.
//!
//! The scenario is `scenarios/golden-small.toml`, the golden test's.

use crate::common::*;
use imubench::arm;
use imubench::rng::{self, Source, Term};
use imubench::scenario::{Loaded, Rounding, SensorKind};
use imubench::sensor::SensorTruth;
use imubench::sensor::adc::Adc;
use rand_distr::{Distribution, StandardNormal};

fn golden_small() -> Loaded {
    let text = std::fs::read_to_string(format!(
        "{}/scenarios/golden-small.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    load(&text, &[])
}

/// `got` must equal `pinned` to the bit.
fn assert_pinned(stage: &str, got: &[f64], pinned: &[f64]) {
    let same = got.len() == pinned.len()
        && got
            .iter()
            .zip(pinned)
            .all(|(a, b)| a.to_bits() == b.to_bits());
    assert!(
        same,
        "{stage} moved; its values are now (paste them here once the change is deliberate):\n{got:?}"
    );
}

/// The first three standard-normal draws of each named stream (seed 424242, segment 0
/// and segment 3): the ChaCha8 key and stream-id derivation and the ziggurat sampler.
#[test]
fn value_stability_of_the_named_streams() {
    let streams = [
        (Source::Arm, Term::Repeatability),
        (Source::Arm, Term::Settling),
        (Source::Accelerometer, Term::WhiteNoise),
        (Source::Accelerometer, Term::RandomWalk),
        (Source::Accelerometer, Term::BiasInstability),
        (Source::Accelerometer, Term::BiasInstabilityInit),
        (Source::Accelerometer, Term::TimeJitter),
        (Source::Accelerometer, Term::BiasField),
        (Source::Gyroscope, Term::WhiteNoise),
    ];
    let mut got = Vec::new();
    for (source, term) in streams {
        for segment in [0, 3] {
            let mut r = rng::stream(424242, source, term, segment);
            for _ in 0..3 {
                got.push(StandardNormal.sample(&mut r));
            }
        }
    }
    assert_pinned("the random streams", &got, STREAMS);
}

/// The arm's actual orientation `[w, x, y, z]` and body rate (deg/s) a quarter second
/// into each segment of golden-small, with its repeatability and settling draws.
#[test]
fn value_stability_of_the_arm() {
    let loaded = golden_small();
    let spec = &loaded.scenario.arm;
    let mut got = Vec::new();
    for (i, seg) in spec.segments.iter().enumerate() {
        let tau_s = 0.25;
        let cmd = arm::commanded(seg, tau_s);
        let imp = arm::imperfection(spec, loaded.scenario.seed, i);
        let act = arm::actual(&cmd, &imp, spec.settling.as_ref(), tau_s);
        let q = act.r_wa.q;
        got.extend([q.w, q.i, q.j, q.k]);
        got.extend(act.omega_a_dps.to_array());
    }
    assert_pinned("the arm", &got, ARM);
}

/// The error chain's parameters drawn from the seed (the bias field's first
/// coefficients, per sensor) and the first rows it writes: time stamp (with jitter), the
/// ideal reading, the output and the counts of samples 0, 1, 2 and 150.
#[test]
fn value_stability_of_the_error_chain() {
    let loaded = golden_small();
    for (kind, pinned) in [
        (SensorKind::Accelerometer, ACCEL_CHAIN),
        (SensorKind::Gyroscope, GYRO_CHAIN),
    ] {
        let spec = loaded.scenario.sensor(kind).unwrap();
        let truth = SensorTruth::resolve(spec, loaded.scenario.seed);
        let mut got: Vec<f64> = truth.bias_field.coefficients[0]
            .iter()
            .take(3)
            .copied()
            .collect();
        let (rows, _) = simulate(&loaded, kind);
        for r in [&rows[0], &rows[1], &rows[2], &rows[150]] {
            got.push(r.t_ns as f64);
            got.extend(r.true_a);
            got.extend(r.meas);
            got.extend(r.raw.map(|c| c as f64));
        }
        assert_pinned(&format!("the {} error chain", kind.key()), &got, pinned);
    }
}

/// The converter: counts and values of a few inputs (rails, a half-LSB tie, negative
/// values) for both roundings.
#[test]
fn value_stability_of_the_adc() {
    let mut got = Vec::new();
    for rounding in [Rounding::Nearest, Rounding::Truncate] {
        let adc = Adc::new(4.0, 12, rounding);
        for y in [
            0.0,
            1e-3,
            -1e-3,
            0.5 * 8.0 / 4096.0,
            1.2345,
            -3.9,
            5.0,
            -5.0,
        ] {
            let c = adc.count(y);
            got.push(c as f64);
            got.push(adc.value(c));
        }
    }
    assert_pinned("the ADC", &got, ADC);
}

const STREAMS: &[f64] = &[
    -1.20336319940939,
    -0.8471283509543202,
    1.873983170089417,
    0.2931412995749066,
    -0.7260371609019296,
    1.60054362561082,
    2.1125115767842573,
    -0.6550826011537089,
    -1.8343801688901895,
    -0.7572012979883574,
    0.08580273357568742,
    -1.0798299887034808,
    -0.8708498765450008,
    -0.6433098342501629,
    0.7371408768198067,
    0.25457908739087265,
    1.2428905976011533,
    0.9062098795531979,
    1.6780804621826386,
    0.21145902534113417,
    1.1701161510951086,
    -0.6395168120584933,
    0.18460818715576494,
    1.8502731346384722,
    -0.5966320691376948,
    -1.055523847453611,
    0.0690533199845633,
    0.3354627311275796,
    -1.1283746074686722,
    0.43888433686175526,
    -1.2875980915384069,
    0.8866587859001751,
    0.6277996420544645,
    -0.5361747881630328,
    0.11451948641765634,
    1.3672935360127685,
    -1.6305337607655768,
    -1.3204448758027547,
    -0.8682069865251847,
    0.355187212970689,
    -0.16417494222842302,
    -1.3575388449743624,
    -0.14769167087853885,
    1.2779427841943327,
    -1.063306171063066,
    -0.13692579844532538,
    -0.3318655005202734,
    -0.41691183937511195,
    0.9643002626557609,
    -1.6612836675901281,
    -0.005352897535772859,
    -0.8708925543756576,
    -0.8447747124811112,
    -0.6903410407914038,
];
const ARM: &[f64] = &[
    0.8663167844219966,
    0.4618632221257192,
    0.08115057304701316,
    0.17202377036480138,
    0.5265812743490191,
    -0.16329104877356093,
    -0.4572520489781977,
    0.9967795687302223,
    0.048915857782392776,
    -0.04858413967416074,
    0.04095499470792589,
    51.06220429497789,
    -51.51019113157903,
    41.35113828556279,
    0.9991791948998628,
    -0.004357972151037474,
    -0.020435438693971623,
    0.034703564707070624,
    -3.0569195959513435,
    -20.336935326606618,
    36.08451174363837,
    0.5736265260538109,
    -0.7089211905149249,
    0.001044645077075824,
    0.41034407874733825,
    -0.41036285183237486,
    0.0465005204543032,
    -0.5852104517460757,
    0.9940445047008988,
    0.07783967793037141,
    0.02866651359024344,
    -0.07067346186668198,
    91.1498254901514,
    33.28584168214118,
    -80.6034415659297,
];
const ACCEL_CHAIN: &[f64] = &[
    -0.0002480233644996683,
    0.0021460903454374116,
    -0.0017856441901670129,
    0.0,
    0.01694107103398021,
    0.829338990238459,
    0.5584888892202555,
    -0.0340576171875,
    0.807861328125,
    0.5859375,
    -279.0,
    6618.0,
    4800.0,
    9973591.0,
    0.01694107103398021,
    0.829338990238459,
    0.5584888892202555,
    -0.0330810546875,
    0.810791015625,
    0.582763671875,
    -271.0,
    6642.0,
    4774.0,
    19982636.0,
    0.01694107103398021,
    0.829338990238459,
    0.5584888892202555,
    -0.0321044921875,
    0.810791015625,
    0.5802001953125,
    -263.0,
    6642.0,
    4753.0,
    1499984777.0,
    0.36508326946177055,
    0.2748441679835541,
    0.8894801232655691,
    0.323974609375,
    0.276123046875,
    0.913818359375,
    2654.0,
    2262.0,
    7486.0,
];
const GYRO_CHAIN: &[f64] = &[
    -0.006636208309931277,
    -0.004319281596481977,
    -0.029078487406351064,
    0.0,
    0.0,
    0.0,
    0.0,
    7.2479248046875,
    -2.288818359375,
    -5.950927734375,
    475.0,
    -150.0,
    -390.0,
    10000000.0,
    0.0,
    0.0,
    0.0,
    6.3934326171875,
    -2.0294189453125,
    -5.3558349609375,
    419.0,
    -133.0,
    -351.0,
    20000000.0,
    0.0,
    0.0,
    0.0,
    5.43212890625,
    -1.708984375,
    -4.39453125,
    356.0,
    -112.0,
    -288.0,
    1500000000.0,
    55.11351921262151,
    -55.113519212621505,
    44.99999999999999,
    56.9915771484375,
    -54.0618896484375,
    46.08154296875,
    3735.0,
    -3543.0,
    3020.0,
];
const ADC: &[f64] = &[
    0.0,
    0.0,
    1.0,
    0.001953125,
    -1.0,
    -0.001953125,
    1.0,
    0.001953125,
    632.0,
    1.234375,
    -1997.0,
    -3.900390625,
    2047.0,
    3.998046875,
    -2048.0,
    -4.0,
    0.0,
    0.0,
    0.0,
    0.0,
    -1.0,
    -0.001953125,
    0.0,
    0.0,
    632.0,
    1.234375,
    -1997.0,
    -3.900390625,
    2047.0,
    3.998046875,
    -2048.0,
    -4.0,
];
