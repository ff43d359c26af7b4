//! The published figures of An (2012) that the thesis presets reproduce (copied from the
//! thesis' Tables 3.1-3.4 and Secs. 3.1.2-3.2.2; units as there: milli-g and deg/s).

/// The thesis' numbers for one preset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThesisFigures {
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
    /// Unit of the tables.
    pub table_unit: &'static str,
    /// Factor from the dataset unit to the table unit.
    pub to_table_unit: f64,
}

/// The figures of a thesis preset, by scenario name.
pub fn figures(scenario_name: &str) -> Option<ThesisFigures> {
    match scenario_name {
        "thesis-iphone4-accel" => Some(ThesisFigures {
            device: "iPhone 4",
            noise_std: [0.4, 0.5, 0.3],
            bias_rms_before_mean_removal: [22.5, 21.1, 9.7],
            bias_rms_after_mean_removal: [18.8, 20.1, 9.5],
            orientation_error_deg: Some(([-1.8, 3.4], [-11.5, 8.7])),
            table_unit: "milli-g",
            to_table_unit: 1e3,
        }),
        "thesis-n97-accel" => Some(ThesisFigures {
            device: "N97",
            noise_std: [9.6, 10.5, 6.8],
            bias_rms_before_mean_removal: [17.4, 25.9, 21.9],
            bias_rms_after_mean_removal: [17.3, 20.2, 21.2],
            orientation_error_deg: Some(([-1.5, 5.2], [-14.9, 15.2])),
            table_unit: "milli-g",
            to_table_unit: 1e3,
        }),
        "thesis-iphone4-gyro" => Some(ThesisFigures {
            device: "iPhone 4",
            noise_std: [0.3, 0.3, 0.4],
            bias_rms_before_mean_removal: [0.15, 0.13, 0.17],
            bias_rms_after_mean_removal: [0.14, 0.12, 0.17],
            orientation_error_deg: None,
            table_unit: "deg/s",
            to_table_unit: 1.0,
        }),
        _ => None,
    }
}
