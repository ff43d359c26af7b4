//! Fixed, seeded inputs shared by the criterion benches (`benches/imubench.rs`) and the
//! instruction-count driver (`src/bin/count.rs`, run under callgrind).

use imubench::scenario::{self, Loaded};
use imubench::sensor::SensorTruth;
use std::hint::black_box;
use std::path::Path;

/// Loads a scenario from text.
pub fn load(text: &str) -> Loaded {
    scenario::load_str(text, Path::new("bench.toml"), &[]).unwrap()
}

/// One static hold of `seconds` at 200 Hz with the given sensor tables.
pub fn hold(seconds: f64, sensors: &str) -> Loaded {
    load(&format!(
        "[scenario]\nname = \"b\"\nseed = 1\n[arm]\nprotocol = \"segments\"\n[[arm.segments]]\nkind = \"hold\"\nduration_s = {seconds}\nphi_deg = 10.0\ntheta_deg = 20.0\n{sensors}"
    ))
}

/// Accelerometer with white noise only.
pub const ACCEL_WHITE: &str =
    "[accelerometer]\nrange_g = 4.0\nbits = 16\nrate_hz = 200.0\nnoise_density_ug_rthz = 100.0\n";
/// Accelerometer with every error term.
pub const ACCEL_ALL: &str = "[accelerometer]\nrange_g = 4.0\nbits = 16\nrate_hz = 200.0\nnoise_density_ug_rthz = 100.0\nbias_mg = [5.0, -3.0, 1.0]\nscale_ppm = [1000.0, -500.0, 200.0]\nmisalignment_deg = [1.0, -2.0, 0.5]\nnonorthogonality_deg = [0.1, 0.2, -0.1]\nbias_field = { degree = 3, rms_mg = 10.0 }\nrandom_walk_ug_rths = 20.0\nbias_instability = { std_mg = 0.1, correlation_time_s = 100.0 }\n";
/// Gyroscope with every error term.
pub const GYRO_ALL: &str = "[gyroscope]\nrange_dps = 2000.0\nbits = 16\nrate_hz = 200.0\nnoise_density_mdps_rthz = 5.0\nbias_dps = [0.1, -0.2, 0.05]\nscale_ppm = 1000.0\nmisalignment_deg = [0.5, 0.5, -0.5]\nnonorthogonality_deg = [0.1, 0.1, 0.1]\nbias_field = { degree = 2, rms_dps = 0.02 }\ng_sensitivity_dps_per_g = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.01]]\nrandom_walk_dps_rths = 0.001\nbias_instability = { std_dps = 0.01, correlation_time_s = 100.0 }\n";

/// The error-chain cases: name and sensor tables.
pub fn chains() -> Vec<(&'static str, String)> {
    vec![
        ("accel_white_noise", ACCEL_WHITE.to_string()),
        ("accel_every_term", ACCEL_ALL.to_string()),
        ("gyro_every_term", GYRO_ALL.to_string()),
        ("six_axis_every_term", format!("{ACCEL_ALL}{GYRO_ALL}")),
    ]
}

/// Simulates every sensor, discarding the rows: the error chain and arm, no I/O.
pub fn simulate_all(loaded: &Loaded) -> u64 {
    let mut n = 0;
    for spec in loaded.scenario.sensors() {
        let truth = SensorTruth::resolve(spec, loaded.scenario.seed);
        n += imubench::generate::simulate::<()>(&loaded.scenario, spec.kind, &truth, |r| {
            black_box(r);
            Ok(())
        })
        .unwrap();
    }
    n
}
