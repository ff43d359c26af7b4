//! The converter: clamp to the rails, quantize, keep the integer count.

use crate::scenario::Rounding;

/// A validated converter (`2 <= bits <= 32`, `range > 0`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Adc {
    /// Full scale: outputs span `[-range, range - lsb]`.
    pub range: f64,
    /// Quantization step `2 range / 2^bits`.
    pub lsb: f64,
    /// Rounding mode.
    pub rounding: Rounding,
    /// `1 / lsb` when that is exact (lsb a power of two): `y * inv_lsb` then equals
    /// `y / lsb` bit for bit (both are the correctly rounded same real number), and a
    /// multiplication is several times cheaper than a division.
    inv_lsb: Option<f64>,
}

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

impl Adc {
    /// A converter of `bits` bits over `+-range`.
    pub fn new(range: f64, bits: u32, rounding: Rounding) -> Self {
        let lsb = 2.0 * range / 2f64.powi(bits as i32);
        let inv = 1.0 / lsb;
        let power_of_two = lsb.is_normal() && lsb.to_bits() & ((1 << 52) - 1) == 0;
        let exact = power_of_two && inv.is_normal();
        Adc {
            range,
            lsb,
            rounding,
            inv_lsb: exact.then_some(inv),
        }
    }

    /// The integer count of `y`: saturates at the rails, never wraps.
    #[inline]
    pub fn count(&self, y: f64) -> i64 {
        // `f64::clamp` without its per-call `min <= max` assertion (NaN stays NaN).
        let (lo, hi) = (-self.range, self.range - self.lsb);
        let clamped = if y < lo {
            lo
        } else if y > hi {
            hi
        } else {
            y
        };
        let q = match self.inv_lsb {
            Some(inv) => clamped * inv,
            None => clamped / self.lsb,
        };
        // |q| <= 2^31: as in `round_ties_away`, truncation and the exact remainder give
        // `q.round()` and `q.floor()` bit for bit without libm calls. NaN gives 0.
        match self.rounding {
            Rounding::Nearest => round_ties_away(q),
            Rounding::Truncate => {
                let t = q as i64;
                t - (q - (t as f64) < 0.0) as i64
            }
        }
    }

    /// The physical value of a count.
    #[inline]
    pub fn value(&self, count: i64) -> f64 {
        count as f64 * self.lsb
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_rounding_equals_round_and_floor_bit_for_bit() {
        // Range 2: lsb a power of two (the reciprocal path); 2000: a plain division.
        for (range, bits) in [2.0, 2000.0]
            .into_iter()
            .flat_map(|r| [2u32, 8, 12, 16, 32].map(|b| (r, b)))
        {
            for rounding in [Rounding::Nearest, Rounding::Truncate] {
                let adc = Adc::new(range, bits, rounding);
                assert_eq!(adc.inv_lsb.is_some(), range == 2.0);
                let mut values: Vec<f64> =
                    (-4000..4000).map(|k| k as f64 * adc.lsb * 0.25).collect();
                // Exact halves, their neighbours, and awkward fractions.
                for k in -50..50 {
                    let h = (k as f64 + 0.5) * adc.lsb;
                    values.extend([
                        h,
                        h.next_up(),
                        h.next_down(),
                        (k as f64 + 0.49999999999999994) * adc.lsb,
                    ]);
                }
                values.extend([0.0, -0.0, 1.999, -2.0, 3.0, -3.0, 1e-310, -5e-324]);
                values.extend([0.1, 0.7, 1.3].map(|f| f * range));
                for y in values {
                    let q = y.clamp(-adc.range, adc.range - adc.lsb) / adc.lsb;
                    let want = match rounding {
                        Rounding::Nearest => q.round(),
                        Rounding::Truncate => q.floor(),
                    } as i64;
                    assert_eq!(adc.count(y), want, "bits {bits} {rounding:?} y {y}");
                    if rounding == Rounding::Nearest {
                        assert_eq!(round_ties_away(q), q.round() as i64, "{q}");
                        assert_eq!(round_ties_away(q * 1e9), (q * 1e9).round() as i64);
                    }
                }
            }
        }
    }

    #[test]
    fn saturates_at_the_rails_and_never_wraps() {
        let adc = Adc::new(2.0, 12, Rounding::Nearest);
        assert_eq!(adc.lsb, 4.0 / 4096.0);
        assert_eq!(adc.count(100.0), 2047);
        assert_eq!(adc.count(-100.0), -2048);
        assert_eq!(adc.count(f64::INFINITY), 2047);
        assert_eq!(adc.count(0.4 * adc.lsb), 0);
        assert_eq!(adc.count(0.6 * adc.lsb), 1);
        let t = Adc::new(2.0, 12, Rounding::Truncate);
        assert_eq!(t.count(0.9 * t.lsb), 0);
        assert_eq!(t.count(-0.1 * t.lsb), -1);
    }
}
