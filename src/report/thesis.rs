//! The published figures of An (2012) that the thesis presets reproduce (copied from the
//! thesis' Tables 3.1-3.4 and Secs. 3.1.2-3.2.2; units as there: milli-g and deg/s).

use crate::scenario::SensorKind;

/// The thesis' numbers for one preset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThesisFigures {
    /// The sensor the tables are of: accelerometer values in milli-g, gyroscope in deg/s.
    pub sensor: SensorKind,
    /// Device label as in the tables.
    pub device: &'static str,
    /// Noise std per axis (Table 3.1 in mg / Table 3.3 in deg/s).
    pub noise_std: [f64; 3],
    /// Bias RMS before mean removal (Table 3.2 / 3.4).
    pub bias_rms_before_mean_removal: [f64; 3],
    /// Bias RMS after mean removal (Table 3.2 / 3.4).
    pub bias_rms_after_mean_removal: [f64; 3],
    /// Orientation error ranges (elevation, rotation), degrees, over |theta| >= 30 (Fig. 3.5).
    pub orientation_error_deg: Option<([f64; 2], [f64; 2])>,
}

type Ranges = Option<([f64; 2], [f64; 2])>;

/// One preset's row of published numbers, in the order of [`ThesisFigures`]' fields.
type Published = (
    &'static str,
    SensorKind,
    &'static str,
    [f64; 3],
    [f64; 3],
    [f64; 3],
    Ranges,
);

use SensorKind::{Accelerometer as A, Gyroscope as G};

/// Scenario name, sensor, device, noise std, bias RMS before and after mean removal,
/// orientation error ranges.
#[rustfmt::skip]
const PUBLISHED: [Published; 3] = [
    ("thesis-iphone4-accel", A, "iPhone 4", [0.4, 0.5, 0.3], [22.5, 21.1, 9.7], [18.8, 20.1, 9.5], Some(([-1.8, 3.4], [-11.5, 8.7]))),
    ("thesis-n97-accel", A, "N97", [9.6, 10.5, 6.8], [17.4, 25.9, 21.9], [17.3, 20.2, 21.2], Some(([-1.5, 5.2], [-14.9, 15.2]))),
    ("thesis-iphone4-gyro", G, "iPhone 4", [0.3, 0.3, 0.4], [0.15, 0.13, 0.17], [0.14, 0.12, 0.17], None),
];

/// The figures of a thesis preset, by scenario name.
pub fn figures(scenario_name: &str) -> Option<ThesisFigures> {
    PUBLISHED.iter().find(|p| p.0 == scenario_name).map(
        |&(_, sensor, device, noise, before, after, ranges)| ThesisFigures {
            sensor,
            device,
            noise_std: noise,
            bias_rms_before_mean_removal: before,
            bias_rms_after_mean_removal: after,
            orientation_error_deg: ranges,
        },
    )
}
