//! `imubench._imubench`: the native half of the Python package. It holds no simulation,
//! estimation or validation logic of its own: scenarios load through the CLI's own
//! loader (presets, `--set`, the sample cap), datasets come from [`imubench::generate`]
//! and [`imubench::dataset::read`], and the verdicts from [`imubench::analysis`] and
//! [`imubench::score`]. What it adds is the rows kept as columns, handed to numpy as
//! whole arrays. Structured results cross as the JSON the CLI writes, which the
//! pure-Python layer (`imubench/__init__.py`) parses.

mod columns;

use columns::Columns;
use imubench::cli::analyze::require_usable;
use imubench::cli::generate::{DEFAULT_MAX_SAMPLES, SimArgs, load};
use imubench::cli::presets::PRESETS;
use imubench::dataset::atomic::{self, StagedDir};
use imubench::dataset::manifest::Manifest;
use imubench::dataset::{self, euroc, manifest_of, read};
use imubench::scenario::{Loaded, Scenario};
use imubench::{pipeline, score};
use numpy::ndarray::{Array2, ArrayView1, ArrayView2};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::OnceLock;

create_exception!(
    imubench,
    BadInput,
    PyValueError,
    "Bad input (a scenario, dataset or estimate imubench refuses): the CLI's exit-2 message, naming the file, line or field."
);

/// The CLI's error text: the error, then each cause, as `imubench` prints them.
fn bad_input(e: impl Into<anyhow::Error>) -> PyErr {
    let e: anyhow::Error = e.into();
    let mut msg = e.to_string();
    for cause in e.chain().skip(1) {
        msg.push_str("\n  caused by: ");
        msg.push_str(&cause.to_string());
    }
    BadInput::new_err(msg)
}

/// The preset names, as `imubench scenarios` lists them.
#[pyfunction]
fn scenarios() -> Vec<&'static str> {
    PRESETS.iter().map(|(name, _)| *name).collect()
}

/// A validated scenario (with its overrides applied).
#[pyclass(module = "imubench._imubench", frozen)]
struct NativeScenario {
    loaded: Loaded,
}

#[pymethods]
impl NativeScenario {
    /// The scenario's name.
    #[getter]
    fn name(&self) -> String {
        self.loaded.scenario.name.clone()
    }

    /// The scenario's seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.loaded.scenario.seed
    }

    /// Samples over all sensors.
    #[getter]
    fn total_samples(&self) -> u64 {
        self.loaded.scenario.total_samples()
    }

    /// The resolved scenario (overrides and chosen defaults in) as TOML, as the manifest
    /// records it.
    fn to_toml(&self) -> PyResult<String> {
        let mut resolved = self.loaded.resolved.clone();
        resolved.scenario.seed = self.loaded.scenario.seed;
        toml::to_string(&resolved).map_err(bad_input)
    }
}

/// Loads a preset or scenario file with `PATH=VALUE` overrides, exactly as
/// `imubench generate SCENARIO --set ... [--seed N] [--ideal]` does.
#[pyfunction]
#[pyo3(signature = (scenario, sets, seed=None, ideal=false, max_samples=DEFAULT_MAX_SAMPLES, allow_large=false))]
fn load_scenario(
    py: Python<'_>,
    scenario: String,
    sets: Vec<String>,
    seed: Option<u64>,
    ideal: bool,
    max_samples: u64,
    allow_large: bool,
) -> PyResult<NativeScenario> {
    let args = SimArgs {
        scenario,
        out: None,
        seed,
        sets,
        ideal,
        force: false,
        allow_large,
        max_samples,
        quiet: true,
        euroc: false,
        mcap: Default::default(),
        compress: None,
    };
    let loaded = py.detach(|| load(&args)).map_err(bad_input)?;
    Ok(NativeScenario { loaded })
}

/// A dataset in memory: its manifest, its rows as columns, and the per-segment
/// statistics the estimators read (made from the columns on first use, so that
/// `generate` does only the simulation).
#[pyclass(module = "imubench._imubench", frozen)]
struct NativeDataset {
    manifest: Manifest,
    scenario: Scenario,
    columns: Vec<Columns>,
    stats: OnceLock<read::Dataset>,
    /// Where it was read from; `None` for a generated one.
    dir: Option<PathBuf>,
}

impl NativeDataset {
    fn stats(&self) -> &read::Dataset {
        self.stats.get_or_init(|| {
            let truth = self.manifest.truth.as_ref();
            read::Dataset {
                dir: PathBuf::new(),
                manifest: self.manifest.clone(),
                scenario: self.scenario.clone(),
                sensors: self
                    .columns
                    .iter()
                    .map(|c| {
                        let rate = truth.and_then(|t| t.get(&c.kind)).map(|t| t.rate_hz);
                        c.statistics(rate)
                    })
                    .collect(),
                // The samples the hand-held calibrations read (protocols `ferraris`,
                // `multi_position`), as the CLI's reader keeps them.
                series: if self.scenario.arm.hand_held.is_some() {
                    self.columns.iter().map(Columns::series).collect()
                } else {
                    Vec::new()
                },
                // The package reads the device's files only: a `[reference]` dataset's
                // analysis from Python has no reference comparison (docs/reference.md).
                reference: None,
            }
        })
    }

    fn sensor(&self, key: &str) -> PyResult<&Columns> {
        self.columns
            .iter()
            .find(|c| c.kind.key() == key)
            .ok_or_else(|| BadInput::new_err(format!("the dataset has no {key}")))
    }

    /// How messages name this dataset: its directory, or the scenario it was generated
    /// from.
    fn label(&self) -> PathBuf {
        match &self.dir {
            Some(d) => d.clone(),
            None => PathBuf::from(format!(
                "generated dataset {}",
                self.manifest.scenario.scenario.name
            )),
        }
    }
}

/// A zero-copy numpy view of `flat` (row-major, `width` values per row), kept alive by
/// `owner`.
fn view<'py, T: numpy::Element>(
    owner: &Bound<'py, NativeDataset>,
    flat: &[T],
    width: usize,
) -> Bound<'py, PyAny> {
    let rows = flat.len() / width;
    let v = ArrayView2::from_shape((rows, width), flat).expect("whole rows");
    // SAFETY: the columns live in `owner` (a frozen class: never changed or reallocated
    // after construction), which numpy keeps alive as the array's base.
    unsafe { PyArray2::borrow_from_array(&v, owner.clone().into_any()) }.into_any()
}

fn view1<'py, T: numpy::Element>(
    owner: &Bound<'py, NativeDataset>,
    flat: &[T],
) -> Bound<'py, PyAny> {
    let v = ArrayView1::from(flat);
    // SAFETY: as in `view`.
    unsafe { PyArray1::borrow_from_array(&v, owner.clone().into_any()) }.into_any()
}

#[pymethods]
impl NativeDataset {
    /// The manifest as `manifest.json` holds it.
    fn manifest_json(&self) -> String {
        serde_json::to_string(&self.manifest).expect("a manifest always serialises")
    }

    /// The sensor keys present (`accelerometer`, `gyroscope`).
    fn sensors(&self) -> Vec<&'static str> {
        self.columns.iter().map(|c| c.kind.key()).collect()
    }

    /// Rows of sensor `key`.
    fn rows(&self, key: &str) -> PyResult<usize> {
        Ok(self.sensor(key)?.t_ns.len())
    }

    /// One column of sensor `key` as a numpy array: `t_ns` (int64), `used` (bool),
    /// `true`, `meas` (N x 3 float64), `raw` (N x 3 int64) are views of the dataset's
    /// memory (no copy); `segment` (uint64) and `pose` (N x 4: phi_deg, psi_deg,
    /// theta_deg, rate_dps) are expanded from one entry per segment.
    fn column<'py>(slf: &Bound<'py, Self>, key: &str, name: &str) -> PyResult<Bound<'py, PyAny>> {
        let py = slf.py();
        let c = slf.get().sensor(key)?;
        Ok(match name {
            "t_ns" => view1(slf, &c.t_ns),
            "used" => view1(slf, &c.used),
            "true" => view(slf, &c.true_a, 3),
            "meas" => view(slf, &c.meas, 3),
            "raw" => view(slf, &c.raw, 3),
            "segment" => py.detach(|| c.segment_rows()).into_pyarray(py).into_any(),
            "pose" => {
                let flat = py.detach(|| c.pose_rows());
                Array2::from_shape_vec((c.t_ns.len(), 4), flat)
                    .expect("four values per row")
                    .into_pyarray(py)
                    .into_any()
            }
            other => return Err(BadInput::new_err(format!("no column {other:?}"))),
        })
    }

    /// Writes the dataset into `dir` as `imubench generate --out DIR` would, the same
    /// bytes; an existing directory is replaced only with `force`.
    #[pyo3(signature = (dir, force=false))]
    fn write(&self, py: Python<'_>, dir: PathBuf, force: bool) -> PyResult<()> {
        py.detach(|| -> anyhow::Result<()> {
            atomic::check_destination(&dir, force, false)?;
            let staged = StagedDir::new(&dir)?;
            for c in &self.columns {
                let mut file = dataset::SensorFileWriter::create(
                    &staged.path().join(c.kind.file_name()),
                    dataset::Compression::None,
                    0,
                )?;
                // Rows in batches, as the CLI writes them (the same bytes).
                let mut batch = Vec::with_capacity(pipeline::BATCH_ROWS);
                c.for_each_row(|row| -> Result<(), atomic::DestinationError> {
                    batch.push(*row);
                    if batch.len() == pipeline::BATCH_ROWS {
                        file.push_batch(&batch)?;
                        batch.clear();
                    }
                    Ok(())
                })?;
                file.push_batch(&batch)?;
                file.finish()?;
            }
            if self.scenario.euroc {
                euroc::write(staged.path(), self.scenario.gravity_mps2)?;
            }
            dataset::write_manifest(staged.path(), &self.manifest)?;
            staged.commit()?;
            Ok(())
        })
        .map_err(bad_input)
    }

    /// `report.json` of `imubench analyze` on this dataset, as JSON text.
    fn analyze_json(&self, py: Python<'_>, confidence: f64) -> PyResult<String> {
        py.detach(|| -> anyhow::Result<String> {
            let report = imubench::analysis::analyze(self.stats(), confidence)?;
            require_usable(&self.label(), self.stats(), &report)?;
            Ok(String::from_utf8(imubench::report::to_json(&report))?)
        })
        .map_err(bad_input)
    }

    /// `imubench score` of an estimate (JSON text, docs/score.md) on this dataset:
    /// `(scorecard JSON, JUnit XML, text, gate problems, passed)`; `passed` is the CLI's
    /// exit 0 (no check failed, and the default gate holds).
    fn score(
        &self,
        py: Python<'_>,
        estimate_json: &str,
        confidence: f64,
        suite: &str,
    ) -> PyResult<(String, String, String, Vec<String>, bool)> {
        py.detach(|| -> anyhow::Result<_> {
            if !(confidence > 0.0 && confidence < 1.0) {
                anyhow::bail!("confidence {confidence}: must lie strictly between 0 and 1");
            }
            let estimate = score::parse_estimate(estimate_json)
                .map_err(|e| anyhow::anyhow!("estimate: not a valid estimate: {e}"))?;
            let card = score::score(self.stats(), &estimate, confidence)
                .map_err(|e| anyhow::anyhow!("{}: {e}", self.label().display()))?;
            let problems = score::Gate::default().problems(&card, &estimate);
            let passed = card.passed() && problems.is_empty();
            Ok((
                card.to_json(),
                card.to_junit(suite),
                card.to_text(),
                problems,
                passed,
            ))
        })
        .map_err(bad_input)
    }
}

/// Simulates every sensor of `scenario` in memory, the sensors in parallel, without the
/// GIL; the manifest is [`pipeline::write_into`]'s (the same `samples`).
#[pyfunction]
fn generate(py: Python<'_>, scenario: &NativeScenario) -> NativeDataset {
    let loaded = &scenario.loaded;
    py.detach(|| {
        let scn = &loaded.scenario;
        let (mut manifest, truths) = manifest_of(loaded);
        let columns: Vec<Columns> = std::thread::scope(|s| {
            let handles: Vec<_> = truths
                .iter()
                .map(|(kind, truth)| s.spawn(move || columns::simulate(scn, *kind, truth)))
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().expect("the simulation does not panic"))
                .collect()
        });
        for c in &columns {
            manifest.samples.insert(c.kind, c.t_ns.len() as u64);
        }
        NativeDataset {
            manifest,
            scenario: scn.clone(),
            columns,
            stats: OnceLock::new(),
            dir: None,
        }
    })
}

/// Reads a dataset directory as `imubench analyze` does (every line checked), then its
/// rows as columns.
#[pyfunction]
fn read_dataset(py: Python<'_>, dir: PathBuf) -> PyResult<NativeDataset> {
    py.detach(|| -> anyhow::Result<NativeDataset> {
        let stats = read::read_dataset(&dir)?;
        let mut columns = Vec::new();
        for (&kind, name) in &stats.manifest.files {
            columns.push(columns::read(&dir.join(name), kind)?);
        }
        Ok(NativeDataset {
            manifest: stats.manifest.clone(),
            scenario: stats.scenario.clone(),
            columns,
            stats: OnceLock::from(stats),
            dir: Some(dir.clone()),
        })
    })
    .map_err(bad_input)
}

/// Seconds the library's own in-memory path ([`pipeline::simulate_in_memory`]: the
/// per-segment statistics, no rows kept) takes on `scenario`, best of `repeats`: the
/// baseline `python/benches/time_generate.py` holds [`generate`] to, in the same process.
#[pyfunction]
fn _time_library_in_memory(py: Python<'_>, scenario: &NativeScenario, repeats: usize) -> f64 {
    py.detach(|| {
        (0..repeats.max(1))
            .map(|_| {
                let t = std::time::Instant::now();
                let ds = pipeline::simulate_in_memory(&scenario.loaded);
                let s = t.elapsed().as_secs_f64();
                drop(ds);
                s
            })
            .fold(f64::INFINITY, f64::min)
    })
}

#[pymodule]
fn _imubench(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("BadInput", m.py().get_type::<BadInput>())?;
    m.add("DEFAULT_MAX_SAMPLES", DEFAULT_MAX_SAMPLES)?;
    m.add("DEFAULT_CONFIDENCE", imubench::validate::DEFAULT_CONFIDENCE)?;
    m.add("VERSION", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<NativeScenario>()?;
    m.add_class::<NativeDataset>()?;
    m.add_function(wrap_pyfunction!(scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(load_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(generate, m)?)?;
    m.add_function(wrap_pyfunction!(_time_library_in_memory, m)?)?;
    m.add_function(wrap_pyfunction!(read_dataset, m)?)?;
    Ok(())
}
