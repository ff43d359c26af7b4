"""imubench from Python: simulated phone accelerometer and gyroscope datasets (An, 2012)
as numpy arrays, and the same validation and scoring as the ``imubench`` command line.

Everything runs in the Rust library (``imubench._imubench``); this module only shapes
its results. Units are those of the dataset files: accelerometer values in g (at rest
it reads the gravity direction, +1 g on Z at the home pose), gyroscope values in deg/s,
times in integer nanoseconds, angles in degrees.

    >>> import imubench
    >>> ds = imubench.generate("thesis-iphone4-accel", seed=1)
    >>> ds.accelerometer.meas.shape          # (rows, 3), g
    >>> imubench.analyze(ds).passed          # imubench's own estimators recover the truth
    >>> imubench.score(ds, {"accelerometer": {"bias": [0.01, -0.02, 0.0]}}).passed

Bad input (a scenario field out of range, a malformed dataset or estimate) raises
:class:`BadInput`, a :class:`ValueError` carrying the message the CLI prints, which names
the file, line or field.
"""

from __future__ import annotations

import json
import math
import os
from functools import cached_property
from typing import Any, Dict, Iterator, List, Mapping, Optional, Sequence, Union

import numpy as np

from . import _imubench
from ._imubench import BadInput

__all__ = [
    "BadInput",
    "DEFAULT_CONFIDENCE",
    "Dataset",
    "Report",
    "Scenario",
    "Scorecard",
    "Sensor",
    "analyze",
    "generate",
    "load_scenario",
    "read_dataset",
    "scenarios",
    "score",
    "testing",
]

#: Confidence of a whole run (Sidak-corrected per check), as the CLI's default.
DEFAULT_CONFIDENCE: float = _imubench.DEFAULT_CONFIDENCE
#: Sample budget (over all sensors) above which ``allow_large=True`` is needed.
DEFAULT_MAX_SAMPLES: int = _imubench.DEFAULT_MAX_SAMPLES
__version__: str = _imubench.VERSION

Overrides = Union[Mapping[str, Any], Sequence[str], None]


def scenarios() -> List[str]:
    """The preset scenario names (as ``imubench scenarios`` lists them)."""
    return list(_imubench.scenarios())


def _toml_value(value: Any, path: str) -> str:
    """One override value as TOML text (what follows ``=`` in ``--set PATH=VALUE``)."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        # A JSON string is a TOML basic string (same escapes).
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v, path) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k} = {_toml_value(v, path)}" for k, v in value.items()) + "}"
    raise BadInput(f"--set {path}: a {type(value).__name__} is not a TOML value")


def _set_strings(overrides: Overrides) -> List[str]:
    if overrides is None:
        return []
    if isinstance(overrides, str):
        return [overrides]
    if isinstance(overrides, Mapping):
        return [f"{path}={_toml_value(v, path)}" for path, v in overrides.items()]
    return [str(s) for s in overrides]


class Scenario:
    """A validated scenario: a preset or file with its overrides applied.

    ``str(scenario)`` is the resolved scenario as TOML (the overrides and the defaults
    validation chose written in), as the dataset's manifest records it.
    """

    def __init__(self, source: str, sets: List[str], seed: Optional[int], ideal: bool,
                 allow_large: bool, native: Any) -> None:
        self._source = source
        self._sets = sets
        self._seed = seed
        self._ideal = ideal
        self._allow_large = allow_large
        self._native = native

    @property
    def name(self) -> str:
        """The scenario's name."""
        return self._native.name

    @property
    def seed(self) -> int:
        """The scenario's seed (after any override)."""
        return self._native.seed

    @property
    def total_samples(self) -> int:
        """Samples the scenario produces over all sensors."""
        return self._native.total_samples

    def to_toml(self) -> str:
        """The resolved scenario as TOML."""
        return self._native.to_toml()

    def __str__(self) -> str:
        return self.to_toml()

    def __repr__(self) -> str:
        return f"<imubench.Scenario {self.name!r} seed={self.seed} samples={self.total_samples}>"


def load_scenario(preset_or_path: Union[str, os.PathLike], set: Overrides = None, *,
                  seed: Optional[int] = None, ideal: bool = False,
                  allow_large: bool = False) -> Scenario:
    """Loads a preset (see :func:`scenarios`) or a scenario TOML file, as
    ``imubench generate SCENARIO --set PATH=VALUE ... [--seed N] [--ideal]`` does.

    ``set`` maps dotted field paths (numbers index arrays) to values, e.g.
    ``{"accelerometer.bits": 8, "arm.segments.0.duration_s": 5000}``; a list of
    ``"PATH=VALUE"`` strings (TOML values) is accepted too. ``seed`` is any u64;
    ``ideal`` switches every error term and arm imperfection off (quantization and range
    stay). A scenario of more than :data:`DEFAULT_MAX_SAMPLES` samples needs
    ``allow_large``. Raises :class:`BadInput` naming the field.
    """
    source = os.fspath(preset_or_path)
    sets = _set_strings(set)
    if seed is not None and not (isinstance(seed, int) and 0 <= seed < 2**64):
        raise BadInput(f"seed {seed!r}: must be an integer in 0..=18446744073709551615 (a u64)")
    native = _imubench.load_scenario(source, sets, seed, ideal, DEFAULT_MAX_SAMPLES, allow_large)
    return Scenario(source, sets, seed, ideal, allow_large, native)


def _frozen(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


class Sensor:
    """One sensor's rows, as the columns of its CSV file (``accel.csv`` / ``gyro.csv``).

    Every array is read-only (``.copy()`` one to change it) and built once, on first use.
    Values are in the sensor's unit: g for the accelerometer, deg/s for the gyroscope.
    """

    def __init__(self, dataset: "Dataset", key: str) -> None:
        self._dataset = dataset
        self.key: str = key
        """``"accelerometer"`` or ``"gyroscope"``."""

    def _column(self, name: str) -> np.ndarray:
        return _frozen(self._dataset._native.column(self.key, name))

    def __len__(self) -> int:
        return self._dataset._native.rows(self.key)

    @cached_property
    def t_ns(self) -> np.ndarray:
        """Sample times, ns from the start (int64, N)."""
        return self._column("t_ns")

    @cached_property
    def segment(self) -> np.ndarray:
        """Segment (pose or rotation) index of each row (uint64, N)."""
        return self._column("segment")

    @cached_property
    def used(self) -> np.ndarray:
        """True where the row is inside the acquisition window (bool, N)."""
        return self._column("used")

    @cached_property
    def pose(self) -> np.ndarray:
        """Commanded motion per row (float64, N x 4): phi_deg, psi_deg, theta_deg,
        rate_dps (0 for holds and slews)."""
        return self._column("pose")

    @cached_property
    def true(self) -> np.ndarray:
        """Ideal reading in the arm frame A at the commanded motion (float64, N x 3)."""
        return self._column("true")

    @cached_property
    def meas(self) -> np.ndarray:
        """Sensor output in its unit (float64, N x 3)."""
        return self._column("meas")

    @cached_property
    def raw(self) -> np.ndarray:
        """Integer counts (int64, N x 3)."""
        return self._column("raw")

    @property
    def truth(self) -> Optional[Dict[str, Any]]:
        """The manifest's truth for this sensor (injected errors), or None."""
        truth = self._dataset.truth
        return None if truth is None else truth.get(self.key)

    def to_pandas(self) -> "Any":
        """The rows as a ``pandas.DataFrame`` with the CSV's column names."""
        import pandas as pd

        columns: Dict[str, Any] = {"t_ns": self.t_ns, "segment": self.segment}
        for j, name in enumerate(["phi_deg", "psi_deg", "theta_deg", "rate_dps"]):
            columns[name] = self.pose[:, j]
        columns["used"] = self.used
        for prefix in ["true", "meas", "raw"]:
            values = getattr(self, prefix)
            for j, axis in enumerate("xyz"):
                columns[f"{prefix}_{axis}"] = values[:, j]
        return pd.DataFrame(columns)

    def __repr__(self) -> str:
        return f"<imubench.Sensor {self.key} rows={len(self)}>"


class Dataset:
    """A dataset in memory: generated by :func:`generate` or read by :func:`read_dataset`.

    ``ds.accelerometer`` / ``ds.gyroscope`` are its :class:`Sensor` s (AttributeError if
    absent); ``ds.manifest`` is ``manifest.json`` as a dict and ``ds.truth`` its ``truth``
    (None for a recording).
    """

    def __init__(self, native: Any) -> None:
        self._native = native

    @cached_property
    def manifest(self) -> Dict[str, Any]:
        """``manifest.json``'s content (scenario, seed, files, samples, truth)."""
        return json.loads(self._native.manifest_json())

    @property
    def truth(self) -> Optional[Dict[str, Any]]:
        """The injected errors per sensor key, as the manifest's ``truth``."""
        return self.manifest.get("truth")

    @property
    def seed(self) -> int:
        """The seed the dataset was generated with."""
        return self.manifest["seed"]

    @property
    def scenario_name(self) -> str:
        """The scenario's name."""
        return self.manifest["scenario"]["scenario"]["name"]

    @cached_property
    def sensors(self) -> Dict[str, Sensor]:
        """The sensors present, by key."""
        return {key: Sensor(self, key) for key in self._native.sensors()}

    def __getattr__(self, name: str) -> Sensor:
        if name in ("accelerometer", "gyroscope"):
            sensors = self.sensors
            if name in sensors:
                return sensors[name]
            raise AttributeError(f"this dataset has no {name} (it has {', '.join(sensors)})")
        raise AttributeError(name)

    def __iter__(self) -> Iterator[Sensor]:
        return iter(self.sensors.values())

    def to_pandas(self) -> Dict[str, Any]:
        """Each sensor's rows as a ``pandas.DataFrame``, by sensor key."""
        return {key: s.to_pandas() for key, s in self.sensors.items()}

    def write(self, dir: Union[str, os.PathLike], force: bool = False) -> None:
        """Writes the dataset as ``imubench generate --out DIR`` does (the same bytes),
        atomically; an existing directory is replaced only with ``force``."""
        self._native.write(os.fspath(dir), force)

    def __repr__(self) -> str:
        rows = ", ".join(f"{k}={len(s)}" for k, s in self.sensors.items())
        return f"<imubench.Dataset {self.scenario_name!r} seed={self.seed} {rows}>"


def generate(scenario_or_preset: Union[Scenario, str, os.PathLike], seed: Optional[int] = None,
             ideal: bool = False, *, set: Overrides = None,
             allow_large: bool = False) -> Dataset:
    """Simulates a scenario in memory (no files), the sensors in parallel without the GIL.

    ``scenario_or_preset`` is a :class:`Scenario` or what :func:`load_scenario` takes;
    ``seed``, ``ideal`` and ``set`` override as there. The rows equal, bit for bit, those
    ``imubench generate`` writes for the same scenario and seed.
    """
    if isinstance(scenario_or_preset, Scenario):
        s = scenario_or_preset
        if seed is not None or ideal or set is not None or allow_large:
            s = load_scenario(s._source, s._sets + _set_strings(set),
                              seed=s._seed if seed is None else seed,
                              ideal=s._ideal or ideal, allow_large=s._allow_large or allow_large)
    else:
        s = load_scenario(scenario_or_preset, set, seed=seed, ideal=ideal, allow_large=allow_large)
    return Dataset(_imubench.generate(s._native))


def read_dataset(dir: Union[str, os.PathLike]) -> Dataset:
    """Reads a dataset directory (``manifest.json``, ``accel.csv`` / ``gyro.csv``),
    checking every line as ``imubench analyze`` does; :class:`BadInput` names the file
    and line of the first problem."""
    return Dataset(_imubench.read_dataset(os.fspath(dir)))


class Report:
    """``imubench analyze`` of a dataset: the benchmark and, with truth, its validation."""

    def __init__(self, report: Dict[str, Any]) -> None:
        self._report = report

    @property
    def validation(self) -> Optional[Dict[str, Any]]:
        """The validation (confidence, per-check confidence, checks), or None for a
        recording without truth."""
        return self._report.get("validation")

    @property
    def checks(self) -> List[Dict[str, Any]]:
        """Every validation check: ``{check, estimate, truth, tolerance, pass, note}``
        (the numbers None for a check not made)."""
        v = self.validation
        return [] if v is None else list(v["checks"])

    @property
    def failures(self) -> List[Dict[str, Any]]:
        """The checks that did not pass."""
        return [c for c in self.checks if not c["pass"]]

    @property
    def passed(self) -> bool:
        """False when a validation check failed (the CLI's exit 1); a recording without
        truth has no checks and passes, as ``imubench analyze`` exits 0 on it."""
        return not self.failures

    def to_dict(self) -> Dict[str, Any]:
        """``report.json``'s content."""
        return self._report

    def __repr__(self) -> str:
        n = len(self.checks)
        return f"<imubench.Report {n - len(self.failures)}/{n} checks pass>"


def analyze(ds: Dataset, confidence: float = DEFAULT_CONFIDENCE) -> Report:
    """Runs every estimator of ``imubench analyze`` on ``ds`` and validates them against
    its truth at the run's ``confidence`` (Sidak-corrected per check). Raises
    :class:`BadInput` for a dataset without a used row or a confidence outside (0, 1)."""
    return Report(json.loads(ds._native.analyze_json(confidence)))


def _to_json_value(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"a {type(value).__name__} is not a JSON value")


class Scorecard:
    """``imubench score`` of one estimate: every check, made or skipped."""

    def __init__(self, card: Dict[str, Any], junit: str, text: str, problems: List[str],
                 passed: bool, suite: str) -> None:
        self._card = card
        self._junit = junit
        self._text = text
        self._suite = suite
        self.problems: List[str] = problems
        """Why the estimate fails the gate though no check failed (no check made, an
        unknown top-level key such as a misspelt sensor)."""
        self.passed: bool = passed
        """True when no check failed and the gate holds (``imubench score`` exits 0)."""

    @property
    def checks(self) -> List[Dict[str, Any]]:
        """Every check: ``{check, status ("pass", "fail", "skipped"), estimate,
        as_written, unit, truth, tolerance, note, hints, warning}``."""
        return list(self._card["checks"])

    @property
    def failures(self) -> List[Dict[str, Any]]:
        """The checks that failed."""
        return [c for c in self.checks if c["status"] == "fail"]

    def to_dict(self) -> Dict[str, Any]:
        """``imubench score --format json``'s content."""
        return self._card

    def to_junit(self) -> str:
        """JUnit XML, one test case per check (``imubench score --format junit``)."""
        return self._junit

    def to_text(self) -> str:
        """One line per check (``imubench score``'s default output)."""
        return self._text

    def __repr__(self) -> str:
        made = [c for c in self.checks if c["status"] != "skipped"]
        return (f"<imubench.Scorecard passed={self.passed} {len(made) - len(self.failures)}"
                f"/{len(made)} checks pass>")


def score(ds: Dataset, estimate: Union[Mapping[str, Any], str],
          confidence: float = DEFAULT_CONFIDENCE) -> Scorecard:
    """Scores an estimate against ``ds``'s truth with the tolerances of ``imubench
    validate`` (docs/score.md gives the estimate's keys and conventions).

    ``estimate`` is a dict as the estimate file holds it (numpy arrays and scalars are
    accepted as values) or its JSON text. Raises :class:`BadInput` for a malformed
    estimate (naming the field), a dataset without truth, a confidence outside (0, 1).
    """
    if isinstance(estimate, str):
        text = estimate
    else:
        text = json.dumps(estimate, default=_to_json_value)
    suite = f"imubench score {ds.scenario_name}"
    card, junit, txt, problems, passed = ds._native.score(text, confidence, suite)
    return Scorecard(json.loads(card), junit, txt, list(problems), passed, suite)


from . import testing  # noqa: E402  (needs the names above)
