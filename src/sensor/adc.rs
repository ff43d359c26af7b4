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
}

impl Adc {
    /// A converter of `bits` bits over `+-range`.
    pub fn new(range: f64, bits: u32, rounding: Rounding) -> Self {
        Adc {
            range,
            lsb: 2.0 * range / 2f64.powi(bits as i32),
            rounding,
        }
    }

    /// The integer count of `y`: saturates at the rails, never wraps.
    pub fn count(&self, y: f64) -> i64 {
        let clamped = y.clamp(-self.range, self.range - self.lsb);
        let q = clamped / self.lsb;
        // |q| <= 2^31, so `q as i64` (truncation toward zero, one instruction) and the
        // remainder `q - t` are exact: these equal `q.round()` (ties away from zero) and
        // `q.floor()` bit for bit, without the libm calls those make on baseline x86-64.
        // NaN clamps to NaN and converts to 0.
        let t = q as i64;
        let rest = q - t as f64;
        match self.rounding {
            Rounding::Nearest if rest >= 0.5 => t + 1,
            Rounding::Nearest if rest <= -0.5 => t - 1,
            Rounding::Nearest => t,
            Rounding::Truncate if rest < 0.0 => t - 1,
            Rounding::Truncate => t,
        }
    }

    /// The physical value of a count.
    pub fn value(&self, count: i64) -> f64 {
        count as f64 * self.lsb
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_rounding_equals_round_and_floor_bit_for_bit() {
        for bits in [2u32, 8, 12, 16, 32] {
            for rounding in [Rounding::Nearest, Rounding::Truncate] {
                let adc = Adc::new(2.0, bits, rounding);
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
                values.extend([0.0, -0.0, 1.999, -2.0, 3.0, -3.0]);
                for y in values {
                    let q = y.clamp(-adc.range, adc.range - adc.lsb) / adc.lsb;
                    let want = match rounding {
                        Rounding::Nearest => q.round(),
                        Rounding::Truncate => q.floor(),
                    } as i64;
                    assert_eq!(adc.count(y), want, "bits {bits} {rounding:?} y {y}");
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
