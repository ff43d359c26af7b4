//! Reports: `report.json` (stable keys, full precision, values in the manifest's unit),
//! `report.md` (tables laid out like the thesis' Tables 3.1-3.4), the thesis' figures as
//! SVG ([`figures`]) and one self-contained `report.html` ([`html`]), all rendered from one
//! [`crate::analysis::Analysis`] (this module runs no estimator). Writers return bytes or
//! text; the caller writes the files.

pub mod figures;
pub mod html;
pub mod markdown;
pub mod sections;
pub mod table;
pub mod thesis;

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

/// `report.json` bytes.
pub fn to_json(report: &Report) -> Vec<u8> {
    let mut v = serde_json::to_vec_pretty(report).expect("a report always serialises");
    v.push(b'\n');
    v
}
