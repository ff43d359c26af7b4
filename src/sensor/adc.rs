//! The converter: clamp to the rails, quantize, keep the integer count.

use crate::scenario::Rounding;
use crate::time::round_ties_away;

/// A validated converter (`2 <= bits <= 32`, `range > 0`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Adc {
    /// Full scale: outputs span `[-range, range - lsb]`.
    pub range: f64,
    /// Quantization step `2 range / 2^bits`.
    pub lsb: f64,
    /// Rounding mode.
    pub rounding: Rounding,
    quotient: Quotient,
}

/// How `y / lsb` is evaluated. A division costs several multiplications, and only the
/// rounded count of the quotient matters, so a multiplication by `1 / lsb` does when it
/// provably rounds to the same count.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Quotient {
    /// lsb is a power of two: `y * (1 / lsb)` is `y / lsb` bit for bit (both are the
    /// correctly rounded same real number).
    Exact(f64),
    /// `y * inv` is within `4 eps |q|` of `y / lsb` (three roundings of relative size
    /// `eps / 2`, `inv` included); it gives the same count unless it lies that close to
    /// a rounding boundary, where [`Adc::count`] divides instead.
    Checked(f64),
    /// `1 / lsb` is not a normal number: always divide.
    Divide,
}

impl Adc {
    /// A converter of `bits` bits over `+-range`.
    pub fn new(range: f64, bits: u32, rounding: Rounding) -> Self {
        let lsb = 2.0 * range / 2f64.powi(bits as i32);
        let inv = 1.0 / lsb;
        let power_of_two = lsb.is_normal() && lsb.to_bits() & ((1 << 52) - 1) == 0;
        let quotient = match (inv.is_normal(), power_of_two) {
            (false, _) => Quotient::Divide,
            (true, true) => Quotient::Exact(inv),
            (true, false) => Quotient::Checked(inv),
        };
        Adc {
            range,
            lsb,
            rounding,
            quotient,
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
        match self.quotient {
            Quotient::Exact(inv) => self.round(clamped * inv),
            Quotient::Checked(inv) => {
                let q = clamped * inv;
                if self.near_boundary(q) {
                    self.round(clamped / self.lsb)
                } else {
                    self.round(q)
                }
            }
            Quotient::Divide => self.round(clamped / self.lsb),
        }
    }

    /// The count of a quotient, `|q| <= 2^31`: as in [`round_ties_away`], truncation and
    /// the exact remainder give `q.round()` and `q.floor()` bit for bit without libm
    /// calls. NaN gives 0.
    #[inline]
    fn round(&self, q: f64) -> i64 {
        match self.rounding {
            Rounding::Nearest => round_ties_away(q),
            Rounding::Truncate => {
                let t = q as i64;
                t - (q - (t as f64) < 0.0) as i64
            }
        }
    }

    /// True unless `q` is farther than its error bound from every rounding boundary
    /// (half-integers when rounding to nearest, integers when truncating). The margin
    /// is `2^-50 |q|` (twice the bound) plus an absolute `1e-300` for subnormal
    /// quotients; NaN counts as near, so it takes the division.
    #[inline]
    fn near_boundary(&self, q: f64) -> bool {
        let rest = (q - (q as i64) as f64).abs(); // in [0, 1), exact
        let distance = match self.rounding {
            Rounding::Nearest => (rest - 0.5).abs(),
            Rounding::Truncate => rest.min(1.0 - rest),
        };
        distance.is_nan() || distance <= q.abs() * (1.0 / (1u64 << 50) as f64) + 1e-300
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
                assert_eq!(matches!(adc.quotient, Quotient::Exact(_)), range == 2.0);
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

    /// The checked reciprocal against the plain division, on ranges whose lsb is not a
    /// power of two: random inputs and inputs at (and one ulp around) every half count.
    #[test]
    fn checked_reciprocal_gives_the_counts_of_the_division() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for range in [2000.0, 250.0, 1.5, 6.0, 3.3, 1e-3] {
            for bits in [8u32, 12, 16, 24, 32] {
                for rounding in [Rounding::Nearest, Rounding::Truncate] {
                    let adc = Adc::new(range, bits, rounding);
                    assert!(matches!(adc.quotient, Quotient::Checked(_)));
                    let reference = |y: f64| {
                        let q = y.clamp(-range, range - adc.lsb) / adc.lsb;
                        let r = match rounding {
                            Rounding::Nearest => q.round(),
                            Rounding::Truncate => q.floor(),
                        };
                        r as i64
                    };
                    let mut values: Vec<f64> = (0..20_000)
                        .map(|_| rng.random_range(-1.1 * range..1.1 * range))
                        .collect();
                    for k in (-3000..3000).map(|k| k as f64 * 0.5) {
                        let scale = 2f64.powi(bits as i32 - 13).max(1.0);
                        let y = k * scale * adc.lsb;
                        values.extend([y, y.next_up(), y.next_down()]);
                    }
                    for y in values {
                        assert_eq!(
                            adc.count(y),
                            reference(y),
                            "{range} {bits} {rounding:?} {y}"
                        );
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
