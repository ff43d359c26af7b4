//! Sample timing: integer nanoseconds, sample `k` of a stream at `round(k * 1e9 / rate_hz)`.
//!
//! The simulator, validation and the dataset reader all place samples with these, so a
//! sample falls in the same segment and acquisition window wherever it is computed.

/// `x.round() as i64` (ties away from zero) for `|x| < 2^63`, without the libm call
/// `round` makes on baseline x86-64: `x as i64` truncates toward zero in one instruction
/// and the remainder `x - t` is exact (for `|x| >= 2^52`, `x` is an integer and it is 0).
/// NaN gives 0.
#[inline]
pub fn round_ties_away(x: f64) -> i64 {
    let t = x as i64;
    let rest = x - t as f64;
    t + (rest >= 0.5) as i64 - (rest <= -0.5) as i64
}

/// Time of sample `k` at `rate_hz`, ns (`round`, ties away from zero). Computed from `k`,
/// so the clock never drifts.
#[inline]
pub fn sample_time_ns(k: u64, rate_hz: f64) -> i64 {
    round_ties_away(k as f64 * 1e9 / rate_hz)
}
