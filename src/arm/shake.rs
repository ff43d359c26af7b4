//! A shaker stroke's kinematics along its axis: the sinusoid and the band-limited random
//! multisine ([`Stroke`]), as displacement, velocity and acceleration in closed form.
//!
//! The random stroke is `x(t) = w(t) d(t)` on a segment of length `T`:
//!
//! - `d(t) = -sum_k (A / w_k^2) cos(w_k t + phi_k)`, so `d'' = m(t) = sum_k A cos(w_k t +
//!   phi_k)`, the multisine of acceleration amplitude `A` per tone (a flat acceleration
//!   spectrum over the band, rms `sqrt(tones / 2) A`);
//! - `w(t)` the taper: the minimum-jerk step `s(u) = u^3 (10 - 15 u + 6 u^2)` over the
//!   first and last [`TAPER_FRACTION`] of the segment, 1 between. `s`, `s'` and `s''`
//!   vanish at `u = 0`, so displacement, velocity and acceleration all start and end at
//!   zero, and the acceleration is continuous;
//! - velocity `w' d + w d'`, acceleration `w'' d + 2 w' d' + w m` (the product rule,
//!   exactly: the generator's specific force is the trajectory's second derivative).
//!
//! The stroke stays within `sum_k A / w_k^2` ([`RandomStroke::stroke_bound_m`]) since
//! `0 <= w <= 1`. The phases `phi_k` are uniform in `[0, 2 pi)`, drawn from a ChaCha8
//! generator keyed by the stroke's `phase_key` ([`phases`]), which [`super::realise`] draws
//! from the scenario seed (stream `Term::ShakeRandom` of the segment).

use crate::rng::{self, Source, Term};
use crate::scenario::{ArmSpec, Motion, RandomStroke, Segment, Stroke};
use rand::SeedableRng;
use std::borrow::Cow;

/// The share of a random stroke's length each taper takes (at its start and its end).
pub const TAPER_FRACTION: f64 = 0.1;

/// The phases of a random stroke's tones, radians in `[0, 2 pi)`, in tone order.
pub fn phases(r: &RandomStroke) -> impl Iterator<Item = f64> {
    let mut g = rand_chacha::ChaCha8Rng::seed_from_u64(r.phase_key);
    (0..r.tones).map(move |_| rand::RngExt::random::<f64>(&mut g) * std::f64::consts::TAU)
}

/// The phase key of segment `index`'s random stroke under `seed`.
pub fn phase_key(seed: u64, index: usize) -> u64 {
    rand::Rng::next_u64(&mut rng::stream(
        seed,
        Source::Arm,
        Term::ShakeRandom,
        index as u64,
    ))
}

/// `arm` with each band-limited random stroke's phase key drawn from `seed` ([`phase_key`]
/// of its segment), as [`super::realise`] gives a shake trajectory; borrowed when no
/// stroke is random (a sine has nothing to draw).
pub fn with_phase_keys(arm: &ArmSpec, seed: u64) -> Cow<'_, ArmSpec> {
    let random = |s: &Segment| {
        matches!(
            s.motion,
            Motion::Shake {
                stroke: Stroke::Random(_),
                ..
            }
        )
    };
    if !arm.segments.iter().any(random) {
        return Cow::Borrowed(arm);
    }
    let mut out = arm.clone();
    for (i, s) in out.segments.iter_mut().enumerate() {
        if let Motion::Shake {
            stroke: Stroke::Random(r),
            ..
        } = &mut s.motion
        {
            r.phase_key = phase_key(seed, i);
        }
    }
    Cow::Owned(out)
}

/// The taper `w` and its first two time derivatives at `tau_s` of a stroke of `length_s`.
fn taper(length_s: f64, tau_s: f64) -> (f64, f64, f64) {
    let r = TAPER_FRACTION * length_s;
    let (edge, sign) = if tau_s < length_s / 2.0 {
        (tau_s, 1.0)
    } else {
        (length_s - tau_s, -1.0)
    };
    if edge >= r {
        return (1.0, 0.0, 0.0);
    }
    let u = (edge / r).max(0.0);
    let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
    let ds = 30.0 * u * u * (1.0 - u) * (1.0 - u) / r;
    let dds = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / (r * r);
    // At the end the clock runs backwards: d/dt = -d/du, d^2/dt^2 = d^2/du^2.
    (s, sign * ds, dds)
}

/// Displacement (m), velocity (m/s) and acceleration (m/s^2) along the stroke axis
/// `tau_s` into a stroke of `length_s` (inside the segment; zero outside it).
pub fn kinematics(stroke: &Stroke, length_s: f64, tau_s: f64) -> [f64; 3] {
    if !(0.0..=length_s).contains(&tau_s) {
        return [0.0; 3];
    }
    match stroke {
        Stroke::Sine {
            amplitude_m,
            frequency_hz,
        } => {
            let w = 2.0 * std::f64::consts::PI * frequency_hz;
            let (s, c) = (w * tau_s).sin_cos();
            [
                amplitude_m * (1.0 - c),
                amplitude_m * w * s,
                amplitude_m * w * w * c,
            ]
        }
        Stroke::Random(r) => {
            let (mut d, mut dd, mut m) = (0.0, 0.0, 0.0);
            for (k, phi) in phases(r).enumerate() {
                let w = 2.0 * std::f64::consts::PI * r.tone_hz(k as u32);
                let (s, c) = (w * tau_s + phi).sin_cos();
                let a = r.tone_accel_mps2;
                d -= a / (w * w) * c;
                dd += a / w * s;
                m += a * c;
            }
            let (w, dw, ddw) = taper(length_s, tau_s);
            [w * d, dw * d + w * dd, ddw * d + 2.0 * dw * dd + w * m]
        }
    }
}

/// The acceleration alone (m/s^2), as [`kinematics`] gives it.
pub fn acceleration_mps2(stroke: &Stroke, length_s: f64, tau_s: f64) -> f64 {
    match stroke {
        // The sine's acceleration without its displacement's trigonometry: the bits the
        // sinusoidal shaker has always produced.
        Stroke::Sine {
            amplitude_m,
            frequency_hz,
        } if (0.0..=length_s).contains(&tau_s) => {
            let w = 2.0 * std::f64::consts::PI * frequency_hz;
            amplitude_m * w * w * (w * tau_s).cos()
        }
        _ => kinematics(stroke, length_s, tau_s)[2],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn random() -> RandomStroke {
        RandomStroke {
            band_hz: [5.0, 20.0],
            rms_g: 2.0,
            tones: 16,
            spacing_hz: 1.0,
            tone_accel_mps2: 2.0 * 9.80665 * (2.0f64 / 16.0).sqrt(),
            phase_key: 12345,
        }
    }

    #[test]
    fn the_taper_is_smooth_and_its_derivatives_are_its_slopes() {
        let len = 4.0;
        let h = 1e-6;
        for t in [0.0, 0.1, 0.2, 0.39, 0.41, 2.0, 3.61, 3.9, 4.0] {
            let (w, dw, ddw) = taper(len, t);
            assert!((0.0..=1.0).contains(&w));
            let (wp, _, _) = taper(len, t + h);
            let (wm, _, _) = taper(len, t - h);
            if t > 0.0 && t < len {
                assert!((dw - (wp - wm) / (2.0 * h)).abs() < 1e-5, "t {t}");
                let (_, dwp, _) = taper(len, t + h);
                let (_, dwm, _) = taper(len, t - h);
                assert!((ddw - (dwp - dwm) / (2.0 * h)).abs() < 1e-3, "t {t}");
            }
        }
        assert_eq!(taper(len, 0.0), (0.0, 0.0, 0.0));
        assert_eq!(taper(len, len), (0.0, 0.0, 0.0));
    }

    #[test]
    fn the_random_strokes_velocity_and_acceleration_are_the_derivatives_of_its_displacement() {
        let s = Stroke::Random(random());
        let len = 6.0;
        // Central differences with h = 1e-5 s: truncation h^2 / 6 times the next
        // derivative (at most sum_k A w_k^2 ~ 1.2e6 m/s^4 for the acceleration's, about
        // 2e-5 m/s^2), round-off a few eps |x| / h^2 (stroke ~1e-2 m: ~1e-7 m/s^2).
        let h = 1e-5;
        let mut peak_x = 0.0f64;
        for i in 1..600 {
            let t = i as f64 * len / 600.0 + 1e-3;
            let [x, v, a] = kinematics(&s, len, t);
            let [xp, vp, _] = kinematics(&s, len, t + h);
            let [xm, vm, _] = kinematics(&s, len, t - h);
            assert!((v - (xp - xm) / (2.0 * h)).abs() < 1e-6, "t {t}");
            assert!((a - (vp - vm) / (2.0 * h)).abs() < 1e-4, "t {t}");
            assert!((a - (xp - 2.0 * x + xm) / (h * h)).abs() < 1e-4, "t {t}");
            peak_x = peak_x.max(x.abs());
        }
        assert!(peak_x <= random().stroke_bound_m());
        assert!(peak_x > 0.0);
        for t in [0.0, len] {
            assert_eq!(kinematics(&s, len, t).map(f64::abs), [0.0; 3], "t {t}");
        }
    }

    #[test]
    fn the_sine_acceleration_keeps_its_bits_and_the_phases_their_key() {
        let s = Stroke::Sine {
            amplitude_m: 0.0106,
            frequency_hz: 9.7,
        };
        for t in [0.0, 0.013, 1.7, 9.99] {
            assert_eq!(
                acceleration_mps2(&s, 10.0, t).to_bits(),
                kinematics(&s, 10.0, t)[2].to_bits()
            );
        }
        let a: Vec<f64> = phases(&random()).collect();
        let b: Vec<f64> = phases(&random()).collect();
        assert_eq!(a, b);
        let c: Vec<f64> = phases(&RandomStroke {
            phase_key: 1,
            ..random()
        })
        .collect();
        assert_ne!(a, c);
        assert_ne!(phase_key(1, 0), phase_key(1, 1));
        assert_ne!(phase_key(1, 0), phase_key(2, 0));
    }
}
