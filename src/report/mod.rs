//! Reports: `report.json` (stable keys, full precision, values in the manifest's unit),
//! `report.md` (tables laid out like the thesis' Tables 3.1-3.4), the thesis' figures as
//! SVG ([`figures`]) and one self-contained `report.html` ([`html`]), all rendered from one
//! [`crate::analysis::Analysis`] (this module runs no estimator). Writers return bytes or
//! text; the caller writes the files.

pub mod escape;
pub mod figures;
pub mod html;
pub mod markdown;
pub mod thesis;

use crate::estimate::benchmark::Benchmark;

/// The report of one dataset: the analysis it renders ([`crate::analysis::Analysis`], the
/// same value under the name the writers use).
pub type Report = crate::analysis::Analysis;

/// `imu.yaml` in the layout of Kalibr's IMU configuration (flat keys, SI units), where a
/// sensor has an Allan record: noise densities and random walks from its identified terms,
/// the root-mean-square over the three axes. `None` when no sensor has one.
pub fn imu_yaml(report: &Report, gravity_mps2: f64) -> Option<String> {
    use std::fmt::Write;
    let rms = |c: [Option<f64>; 3]| -> Option<f64> {
        let v: Vec<f64> = c.into_iter().collect::<Option<Vec<f64>>>()?;
        Some((v.iter().map(|x| x * x).sum::<f64>() / 3.0).sqrt())
    };
    let mut out = String::from(
        "# imubench: noise terms identified from the Allan deviation of the longest static stretch\n",
    );
    let mut rate = None;
    for (name, b, to_si, nd_unit, rw_unit) in [
        (
            "accelerometer",
            report.accelerometer.as_ref(),
            gravity_mps2,
            "m/s^2/sqrt(Hz)",
            "m/s^3/sqrt(Hz)",
        ),
        (
            "gyroscope",
            report.gyroscope.as_ref(),
            std::f64::consts::PI / 180.0,
            "rad/s/sqrt(Hz)",
            "rad/s^2/sqrt(Hz)",
        ),
    ] {
        let Some(a) = b.and_then(|b| b.allan.as_ref()) else {
            continue;
        };
        rate = Some(a.rate_hz);
        let axes =
            |f: fn(&crate::estimate::allan::AxisCurve) -> Option<f64>| [f(&a.x), f(&a.y), f(&a.z)];
        for (term, value, unit, why) in [
            (
                "noise_density",
                rms(axes(|c| c.white_noise_density)),
                nd_unit,
                "no slope -1/2 part on some axis",
            ),
            (
                "random_walk",
                rms(axes(|c| c.random_walk)),
                rw_unit,
                "no slope +1/2 part on some axis: record longer",
            ),
        ] {
            let _ = match value {
                Some(v) => writeln!(out, "{name}_{term}: {}  # [{unit}]", v * to_si),
                None => writeln!(out, "# {name}_{term}: not identified ({why})"),
            };
        }
    }
    let rate = rate?;
    let _ = writeln!(out, "rostopic: /imu0\nupdate_rate: {rate}  # [Hz]");
    Some(out)
}

/// The full calibration as a table for `report.md` and `report.html`: a heading, a
/// sentence, and rows of three values already in the table's unit with their digits.
pub(crate) struct CalibrationTable {
    pub(crate) heading: String,
    pub(crate) intro: String,
    pub(crate) columns: [&'static str; 3],
    pub(crate) rows: Vec<(String, [f64; 3], usize)>,
}

pub(crate) fn calibration_table(b: &Benchmark) -> Option<CalibrationTable> {
    let c = b.calibration.as_ref()?;
    let (unit, k, digits) = if b.kind == crate::scenario::SensorKind::Accelerometer {
        ("milli-g", 1e3, 3)
    } else {
        ("deg/s", 1.0, 4)
    };
    let q = c.misalignment_quat;
    let mut intro = format!(
        "Model: {}, over {} segments. R_SA: {:.4} deg, quaternion [w, x, y, z] = [{:.6}, {:.6}, {:.6}, {:.6}].",
        c.model, c.segments, c.misalignment_angle_deg, q[0], q[1], q[2], q[3]
    );
    if let Some(d) = c.horn_difference_deg {
        intro.push_str(&format!(
            " Horn's rotation differs from it by {d:.4} deg: what the thesis' Horn-only step absorbs of scale, non-orthogonality, bias and bias field on this grid."
        ));
    }
    if let Some(why) = &c.bias_field_not_fitted {
        intro.push_str(&format!(" Bias field: {why}."));
    }
    let mut rows = vec![
        (
            "scale error s, ppm".to_string(),
            c.scale.map(|v| v * 1e6),
            1,
        ),
        (
            "non-orthogonality [a, b, c], deg".to_string(),
            c.nonorthogonality_rad.map(f64::to_degrees),
            4,
        ),
        (format!("bias b0, {unit}"), c.bias.map(|v| v * k), digits),
    ];
    if let Some(f) = &c.bias_field {
        rows.push((
            format!("bias field RMS (degree 2..{}), {unit}", f.degree),
            f.rms.map(|v| v * k),
            digits,
        ));
    }
    rows.push((
        format!("bias RMS after full calibration, {unit}"),
        c.residual_bias_rms.map(|v| v * k),
        digits,
    ));
    rows.push((
        format!("bias RMS after Horn and bias average subtraction, {unit}"),
        b.bias_rms.after_mean_removal.map(|v| v * k),
        digits,
    ));
    Some(CalibrationTable {
        heading: "Full calibration (beyond the thesis)".into(),
        intro,
        columns: ["x", "y", "z"],
        rows,
    })
}

/// `report.json` bytes.
pub fn to_json(report: &Report) -> Vec<u8> {
    let mut v = serde_json::to_vec_pretty(report).expect("a report always serialises");
    v.push(b'\n');
    v
}
