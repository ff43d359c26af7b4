//! The rotating arm's figure: the accelerometer's error against the applied acceleration,
//! per axis, up to full scale (docs/rotating-arm.md).

use super::{Figure, Scatter, Span, figure, three_scatters};
use crate::estimate::rotating::RotatingArmEstimate;

/// Per axis, each rest or plateau segment's mean reading minus the commanded centripetal
/// force (mg) against that force (g), on an x axis spanning +-full scale: the offset,
/// the scale error's slope and the non-linearity's curvature read off directly.
pub fn error_vs_applied(scenario: &str, est: &RotatingArmEstimate) -> Option<Figure> {
    let fits: Vec<_> = est.axes.iter().map(|a| a.as_ref().ok()).collect();
    if fits.iter().all(|f| f.is_none()) {
        return None;
    }
    let errors_mg = |j: usize| -> Vec<(f64, f64)> {
        fits[j]
            .map(|f| {
                f.applied_g
                    .iter()
                    .zip(&f.mean_g)
                    .map(|(a, y)| (*a, (y - a) * 1e3))
                    .collect()
            })
            .unwrap_or_default()
    };
    let all: Vec<f64> = (0..3)
        .flat_map(|j| errors_mg(j).into_iter().map(|p| p.1))
        .collect();
    let yspan = Span::of(all)?.padded(0.08);
    let xspan = Span {
        lo: -est.range_g,
        hi: est.range_g,
    }
    .padded(0.02);
    let title = format!(
        "{scenario}: accelerometer error vs applied acceleration (rotating arm, radius {} mm)",
        est.radius_m * 1e3
    );
    let panels = std::array::from_fn(|j| {
        let name = ["X", "Y", "Z"][j];
        Scatter {
            title: match fits[j] {
                Some(f) => format!(
                    "{name} axis: s = {:.0} ppm, NL = {:.3} % FS",
                    f.scale * 1e6,
                    f.nonlinearity_pct_fs
                ),
                None => format!("{name} axis: not radial"),
            },
            points: errors_mg(j),
            xlabel: format!("applied {name} acceleration, g"),
            ylabel: format!("{name} reading - applied, mg"),
        }
    });
    let svg = three_scatters(&title, panels, xspan, yspan);
    let caption = format!(
        "Each point a segment at rest or at a plateau rate: the mean reading of the radial axis minus the commanded centripetal force omega^2 R / g (in mg) against that force (in g), over +-{} g full scale. An offset is the bias (and gravity's cross-axis share), a slope the scale error, a curvature the non-linearity (the fit's values in each panel's title, radius given).",
        est.range_g
    );
    Some(figure(
        "accelerometer-rotating-arm-error".into(),
        title,
        caption,
        svg,
    ))
}
