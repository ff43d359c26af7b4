//! The estimate file (`docs/score.md`, `docs/estimate.schema.json`): per sensor, any subset
//! of the manifest's `truth` quantities, with the same names, units and frames, plus
//! per-pose orientation estimates. Unknown keys inside a sensor are errors (typo
//! protection); unknown top-level keys (`source`, ...) are allowed, and `format_version`, if given, must be 1.

use crate::analysis::Analysis;
use crate::estimate::benchmark::Benchmark;
use crate::sensor::bias_field::{MAX_DEGREE, harmonic_count};
use crate::sensor::{BiasFieldTruth, BiasInstabilityTruth};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;

/// How a misalignment estimate was obtained, which decides what it is compared with.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MisalignmentKind {
    /// A rotation fitted alone to the segment means (Horn, SVD / Kabsch, Wahba): judged
    /// against the rotation such a fit converges to on this dataset.
    #[default]
    Horn,
    /// The rotation part of a full affine calibration `meas = D T R_SA true + b0`: judged
    /// against what that least-squares fit converges to (the injected `R_SA` when the
    /// error chain is affine).
    FullCalibration,
}

/// One pose's orientation estimate: `(phi, theta)` in degrees, with psi as commanded.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrientationEstimate {
    /// The `segment` column of the pose in `accel.csv`.
    pub segment: u64,
    /// Estimated elevation of the rotation axis, degrees.
    pub phi_deg: f64,
    /// Estimated rotation angle, degrees.
    pub theta_deg: f64,
}

/// One sensor's estimates; every key optional (absent or null: not estimated).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorEstimate {
    /// `"g"` or `"deg/s"`; when given, must equal the manifest's unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    /// `R_SA` (A -> S), `[w, x, y, z]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub misalignment_quat: Option<[f64; 4]>,
    /// How `misalignment_quat` was obtained (default `horn`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub misalignment_kind: Option<MisalignmentKind>,
    /// Scale-factor errors `s` per axis (dimensionless).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<[f64; 3]>,
    /// Non-orthogonality `[a, b, c]`, radians.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nonorthogonality_rad: Option<[f64; 3]>,
    /// Constant bias `b0` per axis, in `unit`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias: Option<[f64; 3]>,
    /// White-noise std per sample, per axis, as Eq. 3.1 measures it (see docs/score.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_std: Option<[f64; 3]>,
    /// Random walk K per axis, `unit` per sqrt(s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub random_walk: Option<[f64; 3]>,
    /// Gauss-Markov bias instability.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_instability: Option<BiasInstabilityTruth>,
    /// Orientation-dependent bias.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_field: Option<BiasFieldTruth>,
    /// g-sensitivity, `unit` per g.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub g_sensitivity: Option<[[f64; 3]; 3]>,
    /// Per-pose orientation from gravity (accelerometer on static poses).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation: Option<Vec<OrientationEstimate>>,
}

/// One sensor's sds under the top-level `uncertainty` key.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorUncertainty {
    /// Sd of each component of the misalignment's rotation error (largest), radians.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub misalignment_rad: Option<f64>,
    /// Sd per scale factor.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<[f64; 3]>,
    /// Sd per non-orthogonality angle, radians.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nonorthogonality_rad: Option<[f64; 3]>,
    /// Sd per bias, in the sensor's unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias: Option<[f64; 3]>,
}

/// The top-level `uncertainty` key.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EstimateUncertainty {
    /// The accelerometer's sds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accelerometer: Option<SensorUncertainty>,
    /// The gyroscope's sds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gyroscope: Option<SensorUncertainty>,
}

/// The reference comparison's estimates of one sensor kind.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceSensorEstimate {
    /// `R_(R<-D)`, the device sensor's vectors into the reference sensor's frame, as a
    /// rotation vector, degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation_deg: Option<[f64; 3]>,
    /// The mean over the holds of the device's bias per pose against the reference, the
    /// sensor's unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias: Option<[f64; 3]>,
}

/// The reference comparison's estimates (docs/score.md).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceEstimate {
    /// The reference's sample stamped `t` reads the device's instant `t + offset`, ns.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_offset_ns: Option<f64>,
    /// The accelerometers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accelerometer: Option<ReferenceSensorEstimate>,
    /// The gyroscopes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gyroscope: Option<ReferenceSensorEstimate>,
}

impl ReferenceEstimate {
    /// imubench's own estimates from a run's comparison.
    pub fn from_benchmark(b: &crate::estimate::reference::ReferenceBenchmark) -> Self {
        let side = |s: Option<&crate::estimate::reference::SensorVsReference>| {
            s.map(|s| ReferenceSensorEstimate {
                rotation_deg: Some(s.rotation_deg),
                bias: Some(s.bias_mean),
            })
        };
        ReferenceEstimate {
            time_offset_ns: b.time_offset.map(|o| o.offset_ns),
            accelerometer: side(b.accelerometer.as_ref()),
            gyroscope: side(b.gyroscope.as_ref()),
        }
    }
}

impl SensorUncertainty {
    /// Checks that every sd under `field` (`uncertainty.<sensor>`) is one: not negative.
    ///
    /// # Errors
    /// The first negative sd, by field.
    pub fn check(&self, field: &str) -> Result<(), EstimateError> {
        if let Some(sd) = self.misalignment_rad
            && sd < 0.0
        {
            return Err(invalid(
                format!("{field}.misalignment_rad"),
                format!("{} is negative", crate::scenario::validate::number(sd)),
            ));
        }
        for (key, v) in [
            ("scale", &self.scale),
            ("nonorthogonality_rad", &self.nonorthogonality_rad),
            ("bias", &self.bias),
        ] {
            if let Some(v) = v {
                check_nonnegative(format!("{field}.{key}"), v)?;
            }
        }
        Ok(())
    }
}

impl ReferenceEstimate {
    /// Checks that each rotation vector is at most half a turn long: a longer one is the
    /// same rotation as a shorter one (its angle less a whole turn), which the run's
    /// principal-angle truth would not match component by component.
    ///
    /// # Errors
    /// The first rotation vector longer than 180 degrees, by field.
    pub fn check(&self) -> Result<(), EstimateError> {
        // The run's own vectors reach 180 degrees to their rounding: the angle's degrees
        // conversion and the norm, a few ulps (16 covers them).
        let longest_deg = 180.0 * (1.0 + 16.0 * f64::EPSILON);
        for (key, s) in [
            ("accelerometer", self.accelerometer.as_ref()),
            ("gyroscope", self.gyroscope.as_ref()),
        ] {
            let Some(v) = s.and_then(|s| s.rotation_deg) else {
                continue;
            };
            let norm_deg = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            // Finite components: the norm is finite or infinite, never NaN.
            if norm_deg > longest_deg {
                return Err(invalid(
                    format!("reference.{key}.rotation_deg"),
                    format!(
                        "a rotation vector of {} degrees: give the rotation by its angle of at most 180 degrees (the principal rotation vector)",
                        crate::scenario::validate::number(norm_deg)
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// The rotating arm's estimates of one sensor, per sensor axis (docs/score.md).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TurntableSensorEstimate {
    /// The scale-factor error `s` against the applied input (0 = none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<[f64; 3]>,
    /// Its second-order term, % of full scale.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nonlinearity: Option<[f64; 3]>,
    /// The radius as each axis measures it, metres (accelerometer).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_m: Option<[f64; 3]>,
    /// The accelerometer's lever arm from the spin rates, in A, metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lever_arm_m: Option<[f64; 3]>,
}

/// The rotating arm's estimates (a dataset of protocol `rotating_arm`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TurntableEstimate {
    /// The accelerometer's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accelerometer: Option<TurntableSensorEstimate>,
    /// The gyroscope's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gyroscope: Option<TurntableSensorEstimate>,
}

/// An estimate file.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// Accelerometer estimates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accelerometer: Option<SensorEstimate>,
    /// Gyroscope estimates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gyroscope: Option<SensorEstimate>,
    /// The estimates' sds (`imubench calibrate`), per sensor; read and checked, not used
    /// by the scoring (which derives its own tolerances).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncertainty: Option<EstimateUncertainty>,
    /// Which procedure wrote the estimate (`imubench calibrate`); free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub protocol: Option<String>,
    /// What the procedure could not estimate, one line each (`imubench calibrate`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub not_applicable: Option<Vec<String>>,
    /// The device against its reference IMU (a dataset with a `reference`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<ReferenceEstimate>,
    /// The rotating arm's fits (a dataset of protocol `rotating_arm`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotating_arm: Option<TurntableEstimate>,
    /// Top-level keys other than the sensors (allowed, not used), as read by
    /// [`parse_estimate`].
    #[serde(skip)]
    pub other_keys: Vec<String>,
}

/// A malformed estimate: the field (a path such as `accelerometer.scale[1]`) and what is
/// wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("field `{field}`: {message}")]
pub struct EstimateError {
    /// Path of the offending field (`.` when the whole file is wrong).
    pub field: String,
    /// What is wrong, with line and column where known.
    pub message: String,
}

fn invalid(field: impl Into<String>, message: impl Into<String>) -> EstimateError {
    EstimateError {
        field: field.into(),
        message: message.into(),
    }
}

/// Parses and checks an estimate file's text.
///
/// # Errors
/// A wrong shape or type (the path of the field and the line), or a value that cannot be
/// an estimate of its quantity (a zero quaternion, a negative std, a bias field whose
/// coefficient count does not match its degree, a pose listed twice).
pub fn parse_estimate(text: &str) -> Result<Estimate, EstimateError> {
    let de = &mut serde_json::Deserializer::from_str(text);
    let value: serde_json::Value = serde_path_to_error::deserialize(&mut *de).map_err(|e| {
        not_a_number(text).unwrap_or_else(|| invalid(".", format!("not JSON: {}", e.inner())))
    })?;
    // Text after the estimate means the file is not the one estimate it claims to be.
    de.end()
        .map_err(|e| invalid(".", format!("text after the estimate: {e}")))?;
    objects_where_objects_belong(&value)?;
    let de = &mut serde_json::Deserializer::from_str(text);
    let mut est: Estimate = serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        invalid(
            if path.is_empty() { ".".into() } else { path },
            e.inner().to_string(),
        )
    })?;
    if let serde_json::Value::Object(map) = &value {
        est.other_keys = map
            .keys()
            .filter(|k| !TOP_LEVEL_KEYS.contains(&k.as_str()))
            .cloned()
            .collect();
    }
    est.check()?;
    Ok(est)
}

/// The top-level keys the schema defines.
pub const TOP_LEVEL_KEYS: [&str; 9] = [
    "accelerometer",
    "gyroscope",
    "format_version",
    "source",
    "uncertainty",
    "protocol",
    "not_applicable",
    "reference",
    "rotating_arm",
];

/// The known top-level key nearest to `key` (Levenshtein distance, ASCII case folded).
pub fn nearest_top_level_key(key: &str) -> &'static str {
    let folded = key.to_ascii_lowercase();
    TOP_LEVEL_KEYS
        .into_iter()
        .min_by_key(|k| edit_distance(&folded, k))
        .unwrap_or("accelerometer")
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != *cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

/// Python's `json.dump` writes a float that is not a number as the bare token `NaN`
/// (or `Infinity`), which JSON does not have: name the field it stands in.
fn not_a_number(text: &str) -> Option<EstimateError> {
    const MARK: &str = "\\u0001imubench-non-finite:";
    let bytes = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let (mut i, mut in_string, mut found) = (0, false, false);
    while i < bytes.len() {
        let c = bytes[i];
        if in_string {
            if c == b'\\'
                && let Some(pair) = text.get(i..i + 2)
            {
                out.push_str(pair);
                i += 2;
                continue;
            }
            in_string = c != b'"';
        } else if c == b'"' {
            in_string = true;
        } else {
            let token = ["-Infinity", "Infinity", "NaN"]
                .into_iter()
                .find(|t| text[i..].starts_with(t));
            if let Some(t) = token {
                out.push_str(&format!("\"{MARK}{t}\""));
                i += t.len();
                found = true;
                continue;
            }
        }
        let ch = text[i..].chars().next()?;
        out.push(ch);
        i += ch.len_utf8();
    }
    if !found {
        return None;
    }
    let value: serde_json::Value = serde_json::from_str(&out).ok()?;
    fn find(v: &serde_json::Value, path: String) -> Option<(String, String)> {
        match v {
            serde_json::Value::String(s) => s
                .strip_prefix("\u{1}imubench-non-finite:")
                .map(|t| (path, t.to_string())),
            serde_json::Value::Array(a) => a
                .iter()
                .enumerate()
                .find_map(|(i, x)| find(x, format!("{path}[{i}]"))),
            serde_json::Value::Object(m) => m.iter().find_map(|(k, x)| {
                find(
                    x,
                    if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    },
                )
            }),
            _ => None,
        }
    }
    let (field, token) = find(&value, String::new())?;
    Some(invalid(
        if field.is_empty() { ".".into() } else { field },
        format!(
            "{token} is not a number JSON can hold (Python's json.dump writes it for a non-finite float): the estimator produced no value here; leave the key out, or fix the estimate"
        ),
    ))
}

/// serde would read a JSON array as a struct's fields in order; the format has objects
/// only, so an array where an object belongs is an error, not a positional record.
fn objects_where_objects_belong(v: &serde_json::Value) -> Result<(), EstimateError> {
    let need_object = |v: &serde_json::Value, field: String| {
        if v.is_object() || v.is_null() {
            Ok(())
        } else {
            Err(invalid(field, format!("expected an object, found {v}")))
        }
    };
    if !v.is_object() {
        return Err(invalid(
            ".",
            "the estimate must be a JSON object with `accelerometer` and/or `gyroscope`",
        ));
    }
    // The sections holding one object per sensor.
    for section in ["reference", "rotating_arm", "uncertainty"] {
        let Some(r) = v.get(section) else { continue };
        need_object(r, section.into())?;
        for key in ["accelerometer", "gyroscope"] {
            if let Some(s) = r.get(key) {
                need_object(s, format!("{section}.{key}"))?;
            }
        }
    }
    // The schema's `format_version` is the constant 1: a file of another version is
    // not read as if it were this one.
    if let Some(f) = v.get("format_version")
        && f.as_u64() != Some(1)
    {
        return Err(invalid(
            "format_version",
            format!("{f}: this imubench reads estimate format_version 1 only"),
        ));
    }
    for key in ["accelerometer", "gyroscope"] {
        let Some(s) = v.get(key) else { continue };
        need_object(s, key.into())?;
        for sub in ["bias_instability", "bias_field"] {
            if let Some(x) = s.get(sub) {
                need_object(x, format!("{key}.{sub}"))?;
            }
        }
        if let Some(serde_json::Value::Array(poses)) = s.get("orientation") {
            for (i, p) in poses.iter().enumerate() {
                if !p.is_object() {
                    return Err(invalid(
                        format!("{key}.orientation[{i}]"),
                        format!("expected an object {{segment, phi_deg, theta_deg}}, found {p}"),
                    ));
                }
            }
        }
    }
    Ok(())
}

impl Estimate {
    /// The sensors present, with their key.
    pub fn sensors(&self) -> impl Iterator<Item = (&'static str, &SensorEstimate)> {
        [
            ("accelerometer", self.accelerometer.as_ref()),
            ("gyroscope", self.gyroscope.as_ref()),
        ]
        .into_iter()
        .filter_map(|(k, s)| s.map(|s| (k, s)))
    }

    /// Checks every value (see [`parse_estimate`]).
    ///
    /// # Errors
    /// The first value that cannot be an estimate of its quantity.
    pub fn check(&self) -> Result<(), EstimateError> {
        for (key, s) in self.sensors() {
            s.check(key)?;
        }
        if let Some(u) = &self.uncertainty {
            for (key, s) in [
                ("accelerometer", u.accelerometer.as_ref()),
                ("gyroscope", u.gyroscope.as_ref()),
            ] {
                if let Some(s) = s {
                    s.check(&format!("uncertainty.{key}"))?;
                }
            }
        }
        if let Some(r) = &self.reference {
            r.check()?;
        }
        Ok(())
    }

    /// imubench's own thesis estimates from a report, in this format: Horn's
    /// misalignment, the Eq. 3.1 noise and the per-pose orientation.
    pub fn from_report(report: &Analysis) -> Estimate {
        Estimate {
            accelerometer: report
                .accelerometer
                .as_ref()
                .map(SensorEstimate::from_benchmark),
            gyroscope: report
                .gyroscope
                .as_ref()
                .map(SensorEstimate::from_benchmark),
            other_keys: Vec::new(),
            ..Default::default()
        }
    }

    /// The file's text (pretty JSON, with `format_version` 1 and `source`).
    pub fn to_json(&self, source: &str) -> String {
        let mut v = serde_json::to_value(self).unwrap_or(serde_json::Value::Null);
        if let Some(map) = v.as_object_mut() {
            map.insert("format_version".into(), 1.into());
            map.insert("source".into(), source.into());
        }
        let mut s = serde_json::to_string_pretty(&v).unwrap_or_default();
        s.push('\n');
        s
    }
}

fn check_nonnegative(field: String, v: &[f64]) -> Result<(), EstimateError> {
    match v.iter().position(|x| *x < 0.0) {
        Some(i) => Err(invalid(
            format!("{field}[{i}]"),
            format!("{} is negative", crate::scenario::validate::number(v[i])),
        )),
        None => Ok(()),
    }
}

impl SensorEstimate {
    /// imubench's own thesis estimates of one sensor.
    pub fn from_benchmark(b: &Benchmark) -> SensorEstimate {
        SensorEstimate {
            unit: Some(b.kind.unit().to_string()),
            misalignment_quat: b.misalignment_quat,
            misalignment_kind: b.misalignment_quat.map(|_| MisalignmentKind::Horn),
            noise_std: Some(b.noise_std),
            orientation: b.orientation.as_ref().map(|o| {
                o.per_pose
                    .iter()
                    .map(|p| OrientationEstimate {
                        segment: p.segment,
                        phi_deg: p.phi_deg + p.phi_error_deg,
                        theta_deg: p.theta_deg + p.theta_error_deg,
                    })
                    .collect()
            }),
            ..SensorEstimate::default()
        }
    }

    /// Checks the values of the sensor `key`.
    ///
    /// # Errors
    /// See [`parse_estimate`].
    pub fn check(&self, key: &str) -> Result<(), EstimateError> {
        if let Some(q) = self.misalignment_quat {
            let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
            if (n - 1.0).abs() > 1e-3 {
                return Err(invalid(
                    format!("{key}.misalignment_quat"),
                    format!("norm {n}: must be a unit quaternion [w, x, y, z] (to 1e-3)"),
                ));
            }
        } else if self.misalignment_kind.is_some() {
            return Err(invalid(
                format!("{key}.misalignment_kind"),
                "given without misalignment_quat",
            ));
        }
        if let Some(v) = &self.noise_std {
            check_nonnegative(format!("{key}.noise_std"), v)?;
        }
        if let Some(v) = &self.random_walk {
            check_nonnegative(format!("{key}.random_walk"), v)?;
        }
        if let Some(b) = &self.bias_instability {
            check_nonnegative(format!("{key}.bias_instability.std"), &b.std)?;
            check_nonnegative(
                format!("{key}.bias_instability.correlation_time_s"),
                &b.correlation_time_s,
            )?;
        }
        if let Some(f) = &self.bias_field {
            if f.degree > MAX_DEGREE || f.degree == 1 {
                return Err(invalid(
                    format!("{key}.bias_field.degree"),
                    format!("{}: must be 0 (no field) or 2..={MAX_DEGREE}", f.degree),
                ));
            }
            let want = harmonic_count(f.degree);
            for (i, c) in f.coefficients.iter().enumerate() {
                if c.len() != want {
                    return Err(invalid(
                        format!("{key}.bias_field.coefficients[{i}]"),
                        format!("{} coefficients, degree {} needs {want}", c.len(), f.degree),
                    ));
                }
            }
        }
        if let Some(poses) = &self.orientation {
            let mut seen = BTreeSet::new();
            for (i, p) in poses.iter().enumerate() {
                if !seen.insert(p.segment) {
                    return Err(invalid(
                        format!("{key}.orientation[{i}].segment"),
                        format!("segment {} is listed twice", p.segment),
                    ));
                }
            }
        }
        Ok(())
    }
}
