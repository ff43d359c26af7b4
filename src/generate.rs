//! The simulation loop: arm -> truth -> sensor chain -> rows, one sensor at a time.
//!
//! Sample `k` of a sensor is taken at `t_k = round(k * 1e9 / rate_hz)` ns (computed from
//! k, so the clock never drifts); it belongs to the segment whose `[start, end)` holds
//! `t_k` and is `used` when `t_k - start` lies in the segment's acquisition window. Time
//! stamp jitter perturbs the written stamp only, never which segment or window a sample
//! is in; a jittered stamp below 0 is written as 0, so every stamp is >= 0.
//!
//! [`SensorRun`] is the loop made resumable: it hands out the rows in batches, so that a
//! writer can format one batch while the next is simulated ([`crate::pipeline`]); the rows
//! and their order are those of one uninterrupted [`simulate`].

use crate::arm::{self, ArmState, Imperfection};
use crate::rng::{self, Term};
use crate::scenario::{Pose, Scenario, SensorKind};
use crate::sensor::drift::DriftState;
use crate::sensor::physics::Stage;
use crate::sensor::{Row, SensorModel, SensorTruth};
use crate::time::{round_ties_away, sample_time_ns};
use crate::truth;
use nalgebra::Vector3;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Simulates one sensor over the whole trajectory, handing each row to `sink` in time
/// order. Returns the number of rows.
pub fn simulate<E>(
    scenario: &Scenario,
    kind: SensorKind,
    truth_params: &SensorTruth,
    sink: impl FnMut(&Row) -> Result<(), E>,
) -> Result<u64, E> {
    let mut run = SensorRun::new(scenario, kind, truth_params);
    run.run(u64::MAX, sink)?;
    Ok(run.rows())
}

/// What stays fixed over one segment: its streams, arm imperfection and commanded pose.
struct SegmentState {
    index: usize,
    t0: i64,
    t1: i64,
    noise_rng: ChaCha8Rng,
    rw_rng: ChaCha8Rng,
    gm_rng: ChaCha8Rng,
    jitter_rng: ChaCha8Rng,
    imp: Imperfection,
    pose: Pose,
    rate_dps: f64,
    /// A hold's commanded state (the same at every instant).
    hold: Option<ArmState>,
    /// In a hold without settling or physics stage: the chain's deterministic output and
    /// the truth, the same bits at every sample.
    fixed: Option<(Vector3<f64>, [f64; 3])>,
}

/// One sensor's simulation, resumable between rows: [`SensorRun::run`] hands out up to a
/// given number of rows and returns, the next call continues with the next row.
pub struct SensorRun<'a> {
    scenario: &'a Scenario,
    /// The arm as simulated: a hand-held protocol's placements drawn from the seed
    /// ([`arm::realise`]); any other arm as validated.
    arm: std::borrow::Cow<'a, crate::scenario::ArmSpec>,
    kind: SensorKind,
    model: SensorModel,
    bounds: Vec<i64>,
    half_period_ns: f64,
    drift: DriftState,
    has_rw: bool,
    has_gm: bool,
    has_noise: bool,
    scratch: Vec<f64>,
    // Optional physics stage: `None` unless a lever arm, Earth rate, temperature,
    // low-pass or time-offset term is on, so the default path is unchanged (with a
    // stage, the fixed-hold shortcut is off and every sample goes through the stage).
    phys: Option<Stage>,
    /// The next sample's index.
    k: u64,
    /// The segment being simulated, `None` before the first and after the last.
    segment: Option<SegmentState>,
    /// The index of the next segment to open.
    next_segment: usize,
}

impl<'a> SensorRun<'a> {
    /// The simulation of sensor `kind` of `scenario`, before its first row.
    pub fn new(scenario: &'a Scenario, kind: SensorKind, truth_params: &SensorTruth) -> Self {
        SensorRun::with_model(
            scenario,
            kind,
            truth_params,
            SensorModel::new(kind, truth_params),
        )
    }

    /// The simulation of the reference's sensor `kind` with its effective truth
    /// ([`crate::sensor::reference::ReferencePose::effective_truth`]), drawing from the
    /// reference's own streams ([`crate::sensor::reference::source`]).
    pub fn new_reference(
        scenario: &'a Scenario,
        kind: SensorKind,
        effective_truth: &SensorTruth,
    ) -> Self {
        let source = crate::sensor::reference::source(kind);
        let model = SensorModel::with_source(kind, effective_truth, source);
        SensorRun::with_model(scenario, kind, effective_truth, model)
    }

    fn with_model(
        scenario: &'a Scenario,
        kind: SensorKind,
        truth_params: &SensorTruth,
        model: SensorModel,
    ) -> Self {
        let drift = DriftState::initial(
            &model.drift,
            &mut rng::stream(scenario.seed, model.source, Term::BiasInstabilityInit, 0),
        );
        let arm = arm::realise(&scenario.arm, scenario.seed);
        SensorRun {
            scenario,
            kind,
            bounds: arm.boundaries_ns(),
            arm,
            half_period_ns: (0.5e9 / model.rate_hz).floor() - 1.0,
            drift,
            has_rw: model.drift.has_random_walk(),
            has_gm: model.drift.has_gauss_markov(),
            has_noise: model.has_noise(),
            scratch: Vec::new(),
            phys: Stage::new(kind, truth_params, scenario.gravity_mps2).or_else(|| {
                (kind == SensorKind::Accelerometer
                    && crate::sensor::physics::arm_needs_stage(&scenario.arm))
                .then(|| Stage::including_off(kind, truth_params, scenario.gravity_mps2))
            }),
            model,
            k: 0,
            segment: None,
            next_segment: 0,
        }
    }

    /// Rows handed out so far.
    pub fn rows(&self) -> u64 {
        self.k
    }

    /// True once every row has been handed out.
    pub fn is_done(&mut self) -> bool {
        self.segment_with_rows_left().is_none()
    }

    /// The segment the next sample falls in, opening segments as needed; `None` at the end.
    fn segment_with_rows_left(&mut self) -> Option<&mut SegmentState> {
        loop {
            if let Some(seg) = &self.segment
                && sample_time_ns(self.k, self.model.rate_hz) < seg.t1
            {
                break;
            }
            let i = self.next_segment;
            if i >= self.arm.segments.len() {
                self.segment = None;
                return None;
            }
            self.next_segment += 1;
            self.segment = Some(self.open_segment(i));
        }
        self.segment.as_mut()
    }

    fn open_segment(&mut self, i: usize) -> SegmentState {
        let (seed, source, kind) = (self.scenario.seed, self.model.source, self.kind);
        let arm_spec = &*self.arm;
        let seg = &arm_spec.segments[i];
        let s = i as u64;
        let imp = arm::imperfection(arm_spec, seed, i);
        let (pose, rate_dps) = seg.pose_columns();
        let hold = matches!(seg.motion, crate::scenario::Motion::Hold(_))
            .then(|| arm::commanded(seg, 0.0));
        let fixed = match (hold, &arm_spec.settling) {
            (Some(cmd), None) if self.phys.is_none() && imp.tremor.is_none() => {
                let act = arm::actual(&cmd, &imp, None, 0.0);
                let y = self
                    .model
                    .deterministic(&truth::inputs(kind, &act), &mut self.scratch);
                Some((y, truth::ideal_reading(kind, &cmd).to_array()))
            }
            _ => None,
        };
        SegmentState {
            index: i,
            t0: self.bounds[i],
            t1: self.bounds[i + 1],
            noise_rng: rng::stream(seed, source, Term::WhiteNoise, s),
            rw_rng: rng::stream(seed, source, Term::RandomWalk, s),
            gm_rng: rng::stream(seed, source, Term::BiasInstability, s),
            jitter_rng: rng::stream(seed, source, Term::TimeJitter, s),
            imp,
            pose,
            rate_dps,
            hold,
            fixed,
        }
    }

    /// Appends up to `max_rows` further rows to `out`; returns how many.
    pub fn fill(&mut self, out: &mut Vec<Row>, max_rows: usize) -> usize {
        let before = out.len();
        self.run::<std::convert::Infallible>(max_rows as u64, |row| {
            out.push(*row);
            Ok(())
        })
        .unwrap_or_else(|never| match never {});
        out.len() - before
    }

    /// Hands up to `max_rows` further rows to `sink`, in time order.
    pub fn run<E>(
        &mut self,
        max_rows: u64,
        mut sink: impl FnMut(&Row) -> Result<(), E>,
    ) -> Result<(), E> {
        let mut left = max_rows;
        while left > 0 {
            if self.segment_with_rows_left().is_none() {
                break;
            }
            // Split borrows: the segment's state and the run's, each its own field.
            let SensorRun {
                scenario,
                arm: realised_arm,
                kind,
                model,
                bounds,
                half_period_ns,
                drift,
                has_rw,
                has_gm,
                has_noise,
                scratch,
                phys,
                k,
                segment,
                ..
            } = self;
            let seg_state = segment.as_mut().expect("opened above");
            let (kind, half_period_ns) = (*kind, *half_period_ns);
            let (has_rw, has_gm, has_noise) = (*has_rw, *has_gm, *has_noise);
            let arm_spec = &**realised_arm;
            let seed = scenario.seed;
            let i = seg_state.index;
            let seg = &arm_spec.segments[i];
            let (t0, t1) = (seg_state.t0, seg_state.t1);
            let s = i as u64;
            let (pose, rate_dps, hold, fixed) = (
                seg_state.pose,
                seg_state.rate_dps,
                seg_state.hold,
                seg_state.fixed,
            );
            while left > 0 {
                let t = sample_time_ns(*k, model.rate_hz);
                if t >= t1 {
                    break;
                }
                let tau_ns = t - t0;
                let tau_s = tau_ns as f64 * 1e-9;
                let (mut y, true_a) = match fixed {
                    Some(f) => f,
                    None => {
                        let cmd = hold.unwrap_or_else(|| arm::commanded(seg, tau_s));
                        let act =
                            arm::actual(&cmd, &seg_state.imp, arm_spec.settling.as_ref(), tau_s);
                        let mut inp = truth::inputs(kind, &act);
                        if let Some(p) = &*phys {
                            p.sample_inputs(
                                &mut inp,
                                arm_spec,
                                bounds,
                                seed,
                                i,
                                &seg_state.imp,
                                t,
                                &act,
                            );
                        }
                        let mut y = model.deterministic(&inp, scratch);
                        if let Some(p) = &*phys {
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
                    drift.step_random_walk(&model.drift, &mut seg_state.rw_rng);
                }
                if has_gm {
                    drift.step_gauss_markov(&model.drift, &mut seg_state.gm_rng);
                }
                if has_noise {
                    y += model.white_noise(&mut seg_state.noise_rng);
                }
                if let Some(p) = phys {
                    p.filter(&mut y);
                }
                let raw = [
                    model.adc.count(y.x),
                    model.adc.count(y.y),
                    model.adc.count(y.z),
                ];
                let stamp = if model.time_jitter_ns > 0.0 {
                    let j: f64 = StandardNormal.sample(&mut seg_state.jitter_rng);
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
                *k += 1;
                left -= 1;
            }
        }
        Ok(())
    }
}
