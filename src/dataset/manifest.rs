//! `manifest.json`: what a dataset is, how it was made, and (for a synthetic dataset) the
//! exact truth of every injected error.

use crate::scenario::validate::FieldError;
use crate::scenario::{RawScenario, Scenario, SensorKind};
use crate::sensor::SensorTruth;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The dataset format version. Bumped whenever the same scenario and seed would give
/// different bytes (RNG, stream derivation, error chain, file layout).
pub const FORMAT_VERSION: u32 = 2;

/// The manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`FORMAT_VERSION`] of the writer.
    pub format_version: u32,
    /// The imubench version that wrote it (or the recorder's name for a recording).
    pub imubench_version: String,
    /// The fully resolved scenario (a recording gives at least its protocol and sensors).
    #[serde(serialize_with = "keys_sorted")]
    pub scenario: RawScenario,
    /// The seed of every random stream.
    pub seed: u64,
    /// True when every error term was switched off (`--ideal`).
    #[serde(default)]
    pub ideal: bool,
    /// Sensor -> file name (`accelerometer` -> `accel.csv`, `gyroscope` -> `gyro.csv`).
    #[serde(default)]
    pub files: BTreeMap<SensorKind, String>,
    /// Sensor -> number of rows in its file.
    #[serde(default)]
    pub samples: BTreeMap<SensorKind, u64>,
    /// Sensor -> injected parameters; absent for a recording.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub truth: Option<BTreeMap<SensorKind, SensorTruth>>,
    /// For an imported recording: its source and everything the import assumed (units,
    /// sign convention, columns, time base, rate); absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub import: Option<super::import::ImportRecord>,
    /// The reference IMU's files, rows, truth and pose (`[reference]`); absent without one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<ReferenceManifest>,
}

/// `manifest.json`'s `reference`: the second IMU rigidly attached to the device.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceManifest {
    /// Sensor -> file name (`ref_accel.csv`, `ref_gyro.csv`).
    pub files: BTreeMap<SensorKind, String>,
    /// Sensor -> number of rows in its file.
    #[serde(default)]
    pub samples: BTreeMap<SensorKind, u64>,
    /// Sensor -> the reference's own injected parameters, in its own frame R; absent for
    /// a recording.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub truth: Option<BTreeMap<SensorKind, SensorTruth>>,
    /// Its rigid pose relative to the device; absent for a recording.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pose: Option<crate::sensor::reference::ReferencePose>,
}

impl Manifest {
    /// The scenario through the same validation a scenario file takes, made ideal when
    /// the dataset was generated with `--ideal` (as generation did before simulating).
    pub fn validated_scenario(&self) -> Result<Scenario, FieldError> {
        let mut raw = self.scenario.clone();
        let scenario = crate::scenario::validate::validate(&mut raw)?;
        Ok(if self.ideal {
            scenario.ideal()
        } else {
            scenario
        })
    }
}

/// Writes the scenario with every table's keys in alphabetical order, as format version 1
/// has always written it (through a JSON tree), not in the raw mirror's field order.
fn keys_sorted<S: serde::Serializer>(raw: &RawScenario, s: S) -> Result<S::Ok, S::Error> {
    serde_json::to_value(raw)
        .map_err(serde::ser::Error::custom)?
        .serialize(s)
}
