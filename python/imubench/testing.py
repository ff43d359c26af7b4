"""Assertions for pytest: an estimator's output against a dataset's truth.

    def test_my_calibration():
        ds = imubench.generate("thesis-iphone4-accel", seed=3)
        imubench.testing.assert_recovers(ds, {"accelerometer": my_calibration(ds)})
"""

from __future__ import annotations

from typing import Any, Mapping, Union

import imubench


def _number(v: Any) -> str:
    return "-" if v is None else f"{v:.6g}"


def assert_recovers(ds: "imubench.Dataset", estimate: Union[Mapping[str, Any], str],
                    confidence: float = imubench.DEFAULT_CONFIDENCE) -> "imubench.Scorecard":
    """Scores ``estimate`` on ``ds`` (:func:`imubench.score`) and raises an
    ``AssertionError`` unless ``imubench score`` would exit 0: one line per failed check
    with its estimate, truth and tolerance (and the diagnosis hints), and each reason
    the gate refuses (no check made, an unknown top-level key). Returns the scorecard.
    """
    card = imubench.score(ds, estimate, confidence)
    if card.passed:
        return card
    lines = []
    for c in card.failures:
        unit = f" {c['unit']}" if c.get("unit") else ""
        lines.append(
            f"FAIL {c['check']}: estimate {_number(c['estimate'])}{unit}, "
            f"truth {_number(c['truth'])}{unit}, tolerance {_number(c['tolerance'])}{unit}"
        )
        lines.extend(f"  hint: {h}" for h in c.get("hints") or [])
    lines.extend(f"FAIL {p}" for p in card.problems)
    made = sum(1 for c in card.checks if c["status"] != "skipped")
    head = (f"estimate does not recover the truth of {ds.scenario_name} (seed {ds.seed}): "
            f"{len(card.failures)} of {made} checks failed")
    raise AssertionError("\n".join([head, *lines]))
