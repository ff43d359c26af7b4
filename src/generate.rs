//! The simulation loop: arm -> truth -> sensor chain -> rows, one sensor at a time.
//!
//! Sample `k` of a sensor is taken at `t_k = round(k * 1e9 / rate_hz)` ns (computed from
//! k, so the clock never drifts); it belongs to the segment whose `[start, end)` holds
//! `t_k` and is `used` when `t_k - start` lies in the segment's acquisition window. Time
//! stamp jitter perturbs the written stamp only, never which segment or window a sample
//! is in; a jittered stamp below 0 is written as 0, so every stamp is >= 0.

use crate::arm;
use crate::rng::{self, Term};
use crate::scenario::{Scenario, SensorKind};
use crate::sensor::drift::DriftState;
use crate::sensor::{Row, SensorModel, SensorTruth};
use crate::time::{round_ties_away, sample_time_ns};
use crate::truth;
use rand_distr::{Distribution, StandardNormal};

/// Simulates one sensor over the whole trajectory, handing each row to `sink` in time
/// order. Returns the number of rows.
pub fn simulate<E>(
    scenario: &Scenario,
    kind: SensorKind,
    truth_params: &SensorTruth,
    mut sink: impl FnMut(&Row) -> Result<(), E>,
) -> Result<u64, E> {
    let model = SensorModel::new(kind, truth_params);
    let seed = scenario.seed;
    // A hand-held protocol's placements come from the seed; the others are as validated.
    let realised = arm::realise(&scenario.arm, seed);
    let arm_spec: &crate::scenario::ArmSpec = &realised;
    let bounds = arm_spec.boundaries_ns();
    let half_period_ns = (0.5e9 / model.rate_hz).floor() - 1.0;
    let mut drift = DriftState::initial(
        &model.drift,
        &mut rng::stream(seed, model.source, Term::BiasInstabilityInit, 0),
    );
    let (has_rw, has_gm, has_noise) = (
        model.drift.has_random_walk(),
        model.drift.has_gauss_markov(),
        model.has_noise(),
    );
    let mut scratch = Vec::new();
    // Optional physics stage: `None` unless a lever arm, Earth rate, temperature,
    // low-pass or time-offset term is on, so the default path below is unchanged (with a
    // stage, the fixed-hold shortcut is off and every sample goes through the stage).
    let mut phys = crate::sensor::physics::Stage::new(kind, truth_params, scenario.gravity_mps2);
    let mut k: u64 = 0;
    for (i, seg) in arm_spec.segments.iter().enumerate() {
        let (t0, t1) = (bounds[i], bounds[i + 1]);
        let s = i as u64;
        let mut noise_rng = rng::stream(seed, model.source, Term::WhiteNoise, s);
        let mut rw_rng = rng::stream(seed, model.source, Term::RandomWalk, s);
        let mut gm_rng = rng::stream(seed, model.source, Term::BiasInstability, s);
        let mut jitter_rng = rng::stream(seed, model.source, Term::TimeJitter, s);
        let imp = arm::imperfection(arm_spec, seed, i);
        let (pose, rate_dps) = seg.pose_columns();
        // A hold's commanded state is the same at every instant: compute it once.
        let hold = matches!(seg.motion, crate::scenario::Motion::Hold(_))
            .then(|| arm::commanded(seg, 0.0));
        // In a hold without settling nothing deterministic changes inside the segment:
        // the chain's output and the truth are the same bits at every sample.
        let fixed = match (hold, &arm_spec.settling) {
            (Some(cmd), None) if phys.is_none() && imp.tremor.is_none() => {
                let act = arm::actual(&cmd, &imp, None, 0.0);
                let y = model.deterministic(&truth::inputs(kind, &act), &mut scratch);
                Some((y, truth::ideal_reading(kind, &cmd).to_array()))
            }
            _ => None,
        };
        loop {
            let t = sample_time_ns(k, model.rate_hz);
            if t >= t1 {
                break;
            }
            let tau_ns = t - t0;
            let tau_s = tau_ns as f64 * 1e-9;
            let (mut y, true_a) = match fixed {
                Some(f) => f,
                None => {
                    let cmd = hold.unwrap_or_else(|| arm::commanded(seg, tau_s));
                    let act = arm::actual(&cmd, &imp, arm_spec.settling.as_ref(), tau_s);
                    let mut inp = truth::inputs(kind, &act);
                    if let Some(p) = &phys {
                        p.sample_inputs(&mut inp, arm_spec, &bounds, seed, i, &imp, t, &act);
                    }
                    let mut y = model.deterministic(&inp, &mut scratch);
                    if let Some(p) = &phys {
                        y += p.temperature_term(&inp, t as f64 * 1e-9);
                    }
                    (y, truth::ideal_reading(kind, &cmd).to_array())
                }
            };
            let b = drift.bias();
            y.x += b[0];
            y.y += b[1];
            y.z += b[2];
            if has_rw {
                drift.step_random_walk(&model.drift, &mut rw_rng);
            }
            if has_gm {
                drift.step_gauss_markov(&model.drift, &mut gm_rng);
            }
            if has_noise {
                y += model.white_noise(&mut noise_rng);
            }
            if let Some(p) = &mut phys {
                p.filter(&mut y);
            }
            let raw = [
                model.adc.count(y.x),
                model.adc.count(y.y),
                model.adc.count(y.z),
            ];
            let stamp = if model.time_jitter_ns > 0.0 {
                let j: f64 = StandardNormal.sample(&mut jitter_rng);
                // Clamping to the whole number of ns first rounds to the same integer.
                // A stamp before the record's start is written as its start: readers of
                // EuRoC files expect unsigned stamps, and only sample 0 can reach below 0.
                (t + round_ties_away(
                    (j * model.time_jitter_ns).clamp(-half_period_ns, half_period_ns),
                ))
                .max(0)
            } else {
                t
            };
            let row = Row {
                t_ns: stamp,
                segment: s,
                phi_deg: pose.phi_deg,
                psi_deg: pose.psi_deg,
                theta_deg: pose.theta_deg,
                rate_dps,
                used: tau_ns >= seg.acquire_ns[0] && tau_ns < seg.acquire_ns[1],
                true_a,
                meas: raw.map(|c| model.adc.value(c)),
                raw,
            };
            sink(&row)?;
            k += 1;
        }
    }
    Ok(k)
}
