//! The time stamps of a sensor's rows, reduced: the differences between consecutive
//! stamps, streamed (Welford). Needs no rate, so the reader and the in-memory reduction
//! keep the same bits; the jitter estimator ([`crate::estimate::terms::jitter`]) takes
//! the nominal period out afterwards.

use serde::Serialize;

/// Mean and sum of squared deviations of `t_k - t_(k-1)` over the rows after the second
/// (the first stamp is clamped at 0, so the first difference is left out).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct StampStats {
    /// Differences accumulated.
    pub count: u64,
    /// Their mean, ns.
    pub mean_ns: f64,
    /// Their sum of squared deviations from the mean, ns^2.
    pub m2_ns2: f64,
    /// Rows seen.
    #[serde(skip)]
    rows: u64,
    /// The previous stamp.
    #[serde(skip)]
    last: i64,
}

impl StampStats {
    /// Adds the next row's stamp.
    pub fn push(&mut self, t_ns: i64) {
        self.rows += 1;
        if self.rows >= 3 {
            let d = (t_ns - self.last) as f64;
            self.count += 1;
            let delta = d - self.mean_ns;
            self.mean_ns += delta / self.count as f64;
            self.m2_ns2 += delta * (d - self.mean_ns);
        }
        self.last = t_ns;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_regular_grid_has_no_spread_and_the_first_difference_is_left_out() {
        let mut s = StampStats::default();
        for t in [5, 10, 20, 30, 40] {
            s.push(t);
        }
        assert_eq!((s.count, s.mean_ns, s.m2_ns2), (3, 10.0, 0.0));
    }
}
