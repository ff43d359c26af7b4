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
        let c = match self.rounding {
            Rounding::Nearest => q.round(),
            Rounding::Truncate => q.floor(),
        };
        c as i64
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
