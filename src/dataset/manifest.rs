//! `manifest.json`: what a dataset is, how it was made, and (for a synthetic dataset) the
//! exact truth of every injected error.

use crate::sensor::SensorTruth;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The dataset format version. Bumped whenever the same scenario and seed would give
/// different bytes (RNG, stream derivation, error chain, file layout).
pub const FORMAT_VERSION: u32 = 1;

/// The manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`FORMAT_VERSION`] of the writer.
    pub format_version: u32,
    /// The imubench version that wrote it (or the recorder's name for a recording).
    pub imubench_version: String,
    /// The fully resolved scenario.
    pub scenario: serde_json::Value,
    /// The seed of every random stream.
    pub seed: u64,
    /// True when every error term was switched off (`--ideal`).
    #[serde(default)]
    pub ideal: bool,
    /// Sensor -> file name (`accelerometer` -> `accel.csv`, `gyroscope` -> `gyro.csv`).
    #[serde(default)]
    pub files: BTreeMap<String, String>,
    /// Sensor -> number of rows in its file.
    #[serde(default)]
    pub samples: BTreeMap<String, u64>,
    /// Sensor -> injected parameters; absent for a recording.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub truth: Option<BTreeMap<String, SensorTruth>>,
}
