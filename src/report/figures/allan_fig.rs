//! The Allan-deviation figure (per sensor) and the dead-reckoning figure (gyroscope).

use super::*;
use crate::validate::allan::{Stretch, axis_noise, predicted_curve};
use crate::validate::dead_reckoning::predicted_growth;

const PRED_COLOUR: RGBColor = RGBColor(40, 140, 70);
const SLOPE_COLOUR: RGBColor = RGBColor(220, 130, 20);

/// Log-axis span of positive values, widened by `pad` decades' fraction on each side.
fn log_span(values: impl IntoIterator<Item = f64>) -> Option<Span> {
    let s = Span::of(values.into_iter().filter(|v| *v > 0.0 && v.is_finite()))?;
    let (lo, hi) = (s.lo.log10(), s.hi.log10().max(s.lo.log10() + 0.5));
    let pad = 0.05 * (hi - lo);
    Some(Span {
        lo: 10f64.powf(lo - pad),
        hi: 10f64.powf(hi + pad),
    })
}

/// A power law `f` sampled at 60 log-spaced points of `x`, kept inside `y` (plotters
/// clamps points outside the chart, which would bend a line).
fn inside(x: Span, y: Span, f: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
    (0..60)
        .map(|i| x.lo * (x.hi / x.lo).powf(i as f64 / 59.0))
        .map(|t| (t, f(t)))
        .filter(|p| p.1 >= y.lo && p.1 <= y.hi)
        .collect()
}

/// A decade's tick label: plain decimals from 0.001 to 1000, `10⁻⁴`-style powers beyond
/// (never the `1e-4` notation of code); other ticks unlabelled.
fn log_tick(v: f64) -> String {
    if v <= 0.0 || !v.is_finite() {
        return String::new();
    }
    let e = v.log10();
    if (e - e.round()).abs() >= 1e-6 {
        return String::new();
    }
    let e = e.round() as i32;
    if (-3..=3).contains(&e) {
        return format!("{:.*}", (-e).max(0) as usize, 10f64.powi(e));
    }
    let sup = |c: char| match c {
        '-' => '\u{207b}',
        '1' => '\u{00b9}',
        '2' => '\u{00b2}',
        '3' => '\u{00b3}',
        d => char::from_u32(0x2070 + d.to_digit(10).unwrap_or(0)).unwrap_or(d),
    };
    format!("10{}", e.to_string().chars().map(sup).collect::<String>())
}

/// Three significant digits, in plain decimals where that is short, else as `1.23×10⁻⁵`.
fn sig3(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let e = v.abs().log10().floor() as i32;
    if (-3..=3).contains(&e) {
        format!("{:.*}", (2 - e).max(0) as usize, v)
    } else {
        format!("{:.2}×{}", v / 10f64.powi(e), log_tick(10f64.powi(e)))
    }
}

/// Fewest averaging times an Allan figure is drawn from: below three points no slope
/// can be seen.
pub const MIN_ALLAN_TAUS: usize = 3;

/// The y range of an Allan figure: the measured deviations and the predicted curve, never
/// the confidence bounds (at the longest taus kept, edf >= 3, the upper bound is up to
/// 3.7x the estimate and would stretch the axis; bounds are drawn clipped to this range).
fn allan_y_span(adev: impl IntoIterator<Item = f64>) -> Option<Span> {
    let s = log_span(adev)?;
    // Half a decade of room above and below for the bounds' whiskers.
    Some(Span {
        lo: s.lo / 10f64.sqrt(),
        hi: s.hi * 10f64.sqrt(),
    })
}

/// The plotting context of a log-log chart.
type LogLog<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<LogCoord<f64>, LogCoord<f64>>>;

/// A log-log chart on `area` over `(x, y)` with the figures' mesh and tick style;
/// `(margin, y_label_area)` in pixels, `(x_desc, y_desc)` the axis descriptions.
fn log_log_chart<'a, 'b>(
    area: &'a Area<'b>,
    caption: &str,
    (margin, y_label_area): (u32, u32),
    (x, y): (Span, Span),
    (x_desc, y_desc): (&str, &str),
) -> Result<LogLog<'a, 'b>, Box<dyn std::error::Error>> {
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, CAPTION_SIZE))
        .margin(margin)
        .x_label_area_size(56)
        .y_label_area_size(y_label_area)
        .build_cartesian_2d(
            drawable_log(x.lo, x.hi)?.log_scale(),
            drawable_log(y.lo, y.hi)?.log_scale(),
        )?;
    let fmt = |v: &f64| log_tick(*v);
    grid_mesh(&mut chart)
        .max_light_lines(3)
        .x_label_formatter(&fmt)
        .y_label_formatter(&fmt)
        .x_desc(x_desc)
        .y_desc(y_desc)
        .draw()?;
    Ok(chart)
}

/// A thin line labelled in the legend (an identified slope, a predicted term).
fn labelled_line(
    chart: &mut LogLog<'_, '_>,
    line: Vec<(f64, f64)>,
    colour: RGBColor,
    label: String,
) -> Res {
    chart
        .draw_series(std::iter::once(PathElement::new(
            line,
            colour.stroke_width(1),
        )))?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(1)));
    Ok(())
}

/// `<sensor>-allan-deviation.svg`: the overlapping ADEV per axis on log-log axes with its
/// bounds, the curve predicted from the injected model (with truth), and the identified
/// slope -1/2 (white noise) and +1/2 (random walk) lines.
pub fn allan_deviation(
    scenario: &str,
    kind: SensorKind,
    b: &Benchmark,
    truth: Option<&SensorTruth>,
) -> Option<Figure> {
    let a = b.allan.as_ref()?;
    let u = units(kind, b);
    let curves = [&a.x, &a.y, &a.z];
    let predicted: Option<Vec<Vec<f64>>> = truth.and_then(|t| {
        let st = Stretch::of(b, a.segment, a.samples as f64 / a.rate_hz)?;
        let noise = axis_noise(kind, t, &st);
        Some(
            curves
                .iter()
                .enumerate()
                .map(|(j, c)| {
                    if noise[j].linear {
                        predicted_curve(&noise[j], c, a.samples)
                            .into_iter()
                            .map(|p| p.0 * u.k)
                            .collect()
                    } else {
                        Vec::new()
                    }
                })
                .collect(),
        )
    });
    let xspan = log_span(curves.iter().flat_map(|c| c.tau_s.iter().copied()))?;
    if curves.iter().any(|c| c.tau_s.len() < MIN_ALLAN_TAUS) {
        return None;
    }
    let yspan = allan_y_span(
        curves
            .iter()
            .flat_map(|c| c.adev.iter().map(|v| v * u.k))
            .chain(predicted.iter().flatten().flatten().copied()),
    )?;
    let title = format!(
        "{scenario}: {} Allan deviation of segment {} ({:.0} s at {} Hz)",
        u.sensor,
        a.segment,
        a.samples as f64 / a.rate_hz,
        a.rate_hz
    );
    let svg = render((WIDTH, 520), &title, |body| {
        for (j, area) in body.split_evenly((1, 3)).iter().enumerate() {
            let c = curves[j];
            let mut chart = log_log_chart(
                area,
                &format!("{} axis", AXES[j]),
                (10, 72),
                (xspan, yspan),
                ("tau, s", &format!("ADEV, {}", u.bias)),
            )?;
            if let Some(n) = c.white_noise_density {
                let line = inside(xspan, yspan, |t| n * u.k / t.sqrt());
                let label = format!("slope -1/2: N = {} {}/√Hz", sig3(n * u.k), u.bias);
                labelled_line(&mut chart, line, SLOPE_COLOUR, label)?;
            }
            if let Some(k) = c.random_walk {
                let line = inside(xspan, yspan, |t| k * u.k * (t / 3.0).sqrt());
                let label = format!("slope +1/2: K = {} {}/√s", sig3(k * u.k), u.bias);
                labelled_line(&mut chart, line, MARK_COLOUR, label)?;
            }
            if let Some(p) = predicted.as_ref().map(|p| &p[j]).filter(|p| !p.is_empty()) {
                let line: Vec<(f64, f64)> =
                    c.tau_s.iter().copied().zip(p.iter().copied()).collect();
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        line,
                        PRED_COLOUR.stroke_width(2),
                    )))?
                    .label("predicted from the injected model")
                    .legend(|(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], PRED_COLOUR.stroke_width(2))
                    });
            }
            for i in 0..c.tau_s.len() {
                let (lo, hi) = (
                    (c.adev_lo[i] * u.k).max(yspan.lo),
                    (c.adev_hi[i] * u.k).min(yspan.hi),
                );
                if lo > 0.0 && hi > lo {
                    chart.draw_series(std::iter::once(PathElement::new(
                        vec![(c.tau_s[i], lo), (c.tau_s[i], hi)],
                        POINT_COLOUR.stroke_width(2),
                    )))?;
                }
            }
            chart
                .draw_series(
                    c.tau_s
                        .iter()
                        .zip(&c.adev)
                        .filter(|(_, v)| **v > 0.0)
                        .map(|(t, v)| Circle::new((*t, v * u.k), 4, POINT_COLOUR.filled())),
                )?
                .label("measured (95% bounds)")
                .legend(|(x, y)| Circle::new((x + 10, y), 4, POINT_COLOUR.filled()));
            draw_legend(&mut chart, LABEL_SIZE - 4, SeriesLabelPosition::UpperRight)?;
        }
        Ok(())
    });
    let caption = format!(
        "Overlapping Allan deviation of the longest static stretch, per axis, in {0} (log-log), at octave averaging times, with 95% bounds (white-noise degrees of freedom, exact chi-square quantiles; drawn clipped to the plotted range, which follows the deviations themselves); orange: the slope -1/2 line of the identified white-noise density N (N / sqrt(tau), N in {0}/√Hz); red: the slope +1/2 line of the identified random walk K (K sqrt(tau / 3), K in {0}/√s); green (with truth): the closed-form curve of the injected white noise (quantized), random walk and Gauss-Markov terms that the validation checks against.",
        u.bias
    );
    let name = format!("{}-allan-deviation", u.sensor);
    Some(figure(name, title, caption, svg))
}

/// `gyroscope-dead-reckoning.svg`: the attitude error angle of the gyroscope-only
/// attitude over the static stretch (and its heading / tilt parts) on log-log axes, with
/// the predicted rms growth from the injected terms.
pub fn dead_reckoning(
    scenario: &str,
    b: &Benchmark,
    truth: Option<&SensorTruth>,
) -> Option<Figure> {
    let dr = b.dead_reckoning.as_ref()?;
    let s = &dr.series;
    if s.t_s.len() < 2 {
        return None;
    }
    let noise = truth.and_then(|t| {
        let st = Stretch::of(b, dr.segment, dr.duration_s)?;
        let n = axis_noise(SensorKind::Gyroscope, t, &st);
        n.iter().all(|a| a.linear).then_some(n)
    });
    let growth: Vec<(f64, [f64; 5])> = noise
        .map(|n| {
            s.t_s
                .iter()
                .map(|t| (*t, predicted_growth(&n, *t, dr.first_row)))
                .collect()
        })
        .unwrap_or_default();
    let xspan = log_span(s.t_s.iter().copied())?;
    // The range of the error angle and the predicted total; the parts and the single
    // terms are drawn where they fall inside it.
    let yspan = log_span(
        s.angle_deg
            .iter()
            .copied()
            .chain(growth.iter().map(|g| g.1[4])),
    )?;
    let within = |v: f64| v >= yspan.lo && v <= yspan.hi;
    let title = format!(
        "{scenario}: gyroscope dead reckoning, attitude error over segment {} ({:.0} s)",
        dr.segment, dr.duration_s
    );
    let svg = render((WIDTH, 600), &title, |body| {
        let mut chart = log_log_chart(
            body,
            "attitude from the gyroscope alone, started at the truth",
            (12, 80),
            (xspan, yspan),
            (
                "time since the start of the stretch, s",
                "attitude error, deg",
            ),
        )?;
        let terms: [(&str, usize, RGBColor); 5] = [
            ("predicted rms (all terms)", 4, PRED_COLOUR),
            ("bias |b| t", 0, RGBColor(90, 90, 90)),
            ("angle random walk N sqrt(t)", 1, SLOPE_COLOUR),
            ("rate random walk K t^1.5 / sqrt(3)", 2, MARK_COLOUR),
            ("Gauss-Markov", 3, RGBColor(150, 80, 170)),
        ];
        for (label, i, colour) in terms {
            let line: Vec<(f64, f64)> = growth
                .iter()
                .filter(|g| within(g.1[i]))
                .map(|g| (g.0, g.1[i]))
                .collect();
            if line.len() < 2 {
                continue;
            }
            let width = if i == 4 { 3 } else { 1 };
            chart
                .draw_series(std::iter::once(PathElement::new(
                    line,
                    colour.stroke_width(width),
                )))?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(width))
                });
        }
        for (label, v, colour) in [
            ("heading part", &s.heading_deg, RGBColor(120, 160, 210)),
            ("tilt part", &s.tilt_deg, RGBColor(230, 160, 160)),
        ] {
            let line: Vec<(f64, f64)> = s
                .t_s
                .iter()
                .copied()
                .zip(v.iter().copied())
                .filter(|p| within(p.1))
                .collect();
            labelled_line(&mut chart, line, colour, label.to_string())?;
        }
        chart
            .draw_series(
                s.t_s
                    .iter()
                    .zip(&s.angle_deg)
                    .filter(|(_, v)| within(**v))
                    .map(|(t, v)| Circle::new((*t, *v), 3, POINT_COLOUR.filled())),
            )?
            .label("error angle (measured)")
            .legend(|(x, y)| Circle::new((x + 10, y), 3, POINT_COLOUR.filled()));
        draw_legend(&mut chart, LABEL_SIZE, SeriesLabelPosition::UpperLeft)?;
        Ok(())
    });
    let end = dr.horizons.last()?;
    let caption = format!(
        "Angle of the attitude error of the gyroscope-only attitude (quaternion integration, exact exponential per sample with the mean of consecutive rates) over the {:.0} s static stretch, log-log, with its heading (twist about the vertical) and tilt parts; with truth, the predicted rms growth from the injected terms (bias b t, angle random walk N sqrt(t), rate random walk K t^1.5 / sqrt(3) including the walk's offset at the start, Gauss-Markov). At the end: {:.4} deg (heading {:.4}, tilt {:.4}); the accelerometer's tilt error there: {}.",
        dr.duration_s,
        end.angle_deg,
        end.heading_deg,
        end.tilt_deg,
        end.accel_tilt_deg
            .map_or("no accelerometer record".to_string(), |t| format!(
                "{t:.4} deg"
            ))
    );
    let name = "gyroscope-dead-reckoning".to_string();
    Some(figure(name, title, caption, svg))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_y_range_follows_the_deviations_not_a_wide_bound() {
        // The deviations span 0.01..1; whatever the bounds, the axis stays within half a
        // decade of them.
        let s = allan_y_span([1.0, 0.1, 0.01]).unwrap();
        assert!(s.lo > 0.01 / 4.0 && s.lo < 0.01, "{s:?}");
        assert!(s.hi > 1.0 && s.hi < 4.0, "{s:?}");
        assert!(allan_y_span([f64::INFINITY, f64::NAN, 0.0]).is_none());
    }

    #[test]
    fn decades_read_as_decimals_or_powers_of_ten() {
        assert_eq!(log_tick(0.01), "0.01");
        assert_eq!(log_tick(1.0), "1");
        assert_eq!(log_tick(1000.0), "1000");
        assert_eq!(log_tick(1e4), "10\u{2074}");
        assert_eq!(log_tick(1e-5), "10\u{207b}\u{2075}");
        assert_eq!(log_tick(1e-12), "10\u{207b}\u{00b9}\u{00b2}");
        assert_eq!(log_tick(3.0), "");
        assert_eq!(sig3(0.1204), "0.120");
        assert_eq!(sig3(2.71e-5), "2.71×10\u{207b}\u{2075}");
    }
}
