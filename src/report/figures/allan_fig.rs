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

fn log_tick(v: f64) -> String {
    if v <= 0.0 || !v.is_finite() {
        return String::new();
    }
    let e = v.log10();
    if (e - e.round()).abs() < 1e-6 {
        format!("1e{}", e.round() as i32)
    } else {
        String::new()
    }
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
    let yspan = log_span(
        curves
            .iter()
            .flat_map(|c| c.adev_lo.iter().chain(&c.adev_hi).map(|v| v * u.k))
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
                let label = format!("slope -1/2: N = {:.3e}", n * u.k);
                labelled_line(&mut chart, line, SLOPE_COLOUR, label)?;
            }
            if let Some(k) = c.random_walk {
                let line = inside(xspan, yspan, |t| k * u.k * (t / 3.0).sqrt());
                let label = format!("slope +1/2: K = {:.3e}", k * u.k);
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
                let (lo, hi) = (c.adev_lo[i] * u.k, c.adev_hi[i] * u.k);
                if lo > 0.0 && hi > 0.0 {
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
        "Overlapping Allan deviation of the longest static stretch, per axis, in {} (log-log), at octave averaging times, with 95% bounds (white-noise degrees of freedom); orange: the slope -1/2 line of the identified white-noise density N (N / sqrt(tau)); red: the slope +1/2 line of the identified random walk K (K sqrt(tau / 3)); green (with truth): the closed-form curve of the injected white noise (quantized), random walk and Gauss-Markov terms that the validation checks against.",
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
