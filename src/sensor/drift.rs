//! Slow bias processes: a random walk (integrated white noise) and a first-order
//! Gauss-Markov bias instability. Their state runs across segment boundaries; the
//! increments of each segment come from that segment's own stream.

use rand_distr::{Distribution, StandardNormal};

/// Per-sample parameters of the drift processes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriftParams {
    /// Std of a random-walk increment per sample: `K / sqrt(rate_hz)`.
    pub random_walk_step: [f64; 3],
    /// Stationary std of the Gauss-Markov bias.
    pub gm_std: [f64; 3],
    /// `exp(-1 / (rate_hz tau))` per axis.
    pub gm_decay: [f64; 3],
    /// Std of a Gauss-Markov innovation, `sqrt(1 - decay^2) std`: fixed, so computed
    /// once rather than a square root per sample and axis.
    pub gm_innovation: [f64; 3],
}

impl DriftParams {
    /// The parameters of a random-walk step and a Gauss-Markov process (`gm_decay` per
    /// sample), with the innovation std derived from them.
    pub fn new(random_walk_step: [f64; 3], gm_std: [f64; 3], gm_decay: [f64; 3]) -> Self {
        DriftParams {
            random_walk_step,
            gm_std,
            gm_decay,
            gm_innovation: std::array::from_fn(|i| {
                (1.0 - gm_decay[i] * gm_decay[i]).sqrt() * gm_std[i]
            }),
        }
    }

    /// True if the random walk is on for some axis.
    pub fn has_random_walk(&self) -> bool {
        self.random_walk_step.iter().any(|s| *s > 0.0)
    }
    /// True if the Gauss-Markov term is on for some axis.
    pub fn has_gauss_markov(&self) -> bool {
        self.gm_std.iter().any(|s| *s > 0.0)
    }
}

/// The drift state carried from sample to sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DriftState {
    /// Random-walk bias.
    pub random_walk: [f64; 3],
    /// Gauss-Markov bias.
    pub gauss_markov: [f64; 3],
}

impl DriftState {
    /// The initial state: random walk at zero, Gauss-Markov drawn from its stationary law.
    pub fn initial<R: rand::Rng>(p: &DriftParams, rng: &mut R) -> Self {
        let mut s = DriftState::default();
        if p.has_gauss_markov() {
            for i in 0..3 {
                let w: f64 = StandardNormal.sample(rng);
                s.gauss_markov[i] = p.gm_std[i] * w;
            }
        }
        s
    }

    /// The bias this state adds to the current sample.
    #[inline]
    pub fn bias(&self) -> [f64; 3] {
        let (r, g) = (&self.random_walk, &self.gauss_markov);
        [r[0] + g[0], r[1] + g[1], r[2] + g[2]]
    }

    /// Advances the random walk by one sample.
    #[inline]
    pub fn step_random_walk<R: rand::Rng>(&mut self, p: &DriftParams, rng: &mut R) {
        for i in 0..3 {
            let w: f64 = StandardNormal.sample(rng);
            self.random_walk[i] += p.random_walk_step[i] * w;
        }
    }

    /// Advances the Gauss-Markov process by one sample (exact discretisation).
    #[inline]
    pub fn step_gauss_markov<R: rand::Rng>(&mut self, p: &DriftParams, rng: &mut R) {
        for i in 0..3 {
            let w: f64 = StandardNormal.sample(rng);
            // `a x + (sqrt(1 - a^2) std) w`, the same operations in the same order as
            // the closed form, so the same bits.
            self.gauss_markov[i] = p.gm_decay[i] * self.gauss_markov[i] + p.gm_innovation[i] * w;
        }
    }
}
