"""A user's CI test: a small numpy accelerometer calibration, checked against the truth
of a simulated dataset with imubench.testing.assert_recovers.

Needs the Python package (pip install ./python). Run: pytest examples/python.

The calibration is the classic six-parameter-per-axis least squares: per steady segment
(true input constant over its used rows) the mean reading is modelled as
meas = M true + b, with M = D T R_SA (docs/score.md), solved for M and b, then split by
Gram-Schmidt into scale D = diag(1 + s), non-orthogonality T and the rotation R_SA.
White noise is Eq. 3.1: deviations from each segment's mean, pooled, divided by N.
"""
import numpy as np
import pytest

# The CLI-only example job runs this folder without the package; the package's job runs it.
imubench = pytest.importorskip("imubench", reason="the Python package: pip install ./python")
from imubench.testing import assert_recovers  # noqa: E402


def steady_segments(sensor):
    """Per steady segment with used rows: counts, mean true (k x 3), mean meas (k x 3),
    and the pooled squared deviations of meas from the segment means (3,)."""
    used = sensor.used
    true, meas = sensor.true[used], sensor.meas[used]
    _, inv, counts = np.unique(sensor.segment[used], return_inverse=True, return_counts=True)
    k = len(counts)
    hi = np.full((k, 3), -np.inf)
    lo = np.full((k, 3), np.inf)
    np.maximum.at(hi, inv, true)
    np.minimum.at(lo, inv, true)
    steady = np.all(hi - lo <= 1e-9 * (1 + np.abs(lo).max(axis=1, keepdims=True)), axis=1)
    sums = lambda v: np.stack([np.bincount(inv, v[:, j], minlength=k) for j in range(3)], 1)
    mean_t, mean_m = sums(true) / counts[:, None], sums(meas) / counts[:, None]
    rows = steady[inv]
    ss = ((meas - mean_m[inv])[rows] ** 2).sum(axis=0)
    return counts[steady], mean_t[steady], mean_m[steady], ss


def quat_wxyz(r):
    """Unit quaternion [w, x, y, z], w >= 0, of a rotation matrix (Shepperd's method)."""
    t = np.trace(r)
    if t > 0:
        w = np.sqrt(1 + t) / 2
        q = [w, (r[2, 1] - r[1, 2]) / (4 * w), (r[0, 2] - r[2, 0]) / (4 * w),
             (r[1, 0] - r[0, 1]) / (4 * w)]
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = np.sqrt(1 + r[i, i] - r[j, j] - r[k, k]) * 2
        q = np.zeros(4)
        q[0] = (r[k, j] - r[j, k]) / s
        q[1 + i] = s / 4
        q[1 + j] = (r[j, i] + r[i, j]) / s
        q[1 + k] = (r[k, i] + r[i, k]) / s
    q = np.asarray(q)
    return q if q[0] >= 0 else -q


def calibrate(sensor):
    """The estimate dict of one sensor (imubench's estimate file, docs/score.md)."""
    n, mean_t, mean_m, ss = steady_segments(sensor)
    x = np.hstack([mean_t, np.ones((len(n), 1))])
    coef, *_ = np.linalg.lstsq(x, mean_m, rcond=None)
    m, bias = coef[:3].T, coef[3]
    d = np.linalg.norm(m, axis=1)
    u = m / d[:, None]  # rows of T R_SA
    r0 = u[0]
    r1 = u[1] - (u[1] @ r0) * r0
    r1 /= np.linalg.norm(r1)
    r2 = np.cross(r0, r1)
    rot = np.vstack([r0, r1, r2])  # R_SA
    return {
        "misalignment_quat": quat_wxyz(rot),
        "misalignment_kind": "full_calibration",
        "scale": d - 1,
        "nonorthogonality_rad": np.arcsin([u[1] @ r0, u[2] @ r0, u[2] @ r1]),
        "bias": bias,
        "noise_std": np.sqrt(ss / n.sum()),
    }


@pytest.mark.parametrize("preset", ["thesis-iphone4-accel", "thesis-n97-accel"])
def test_my_calibration_recovers_the_injected_errors(preset):
    ds = imubench.generate(preset, seed=42)
    card = assert_recovers(ds, {"accelerometer": calibrate(ds.accelerometer)})
    made = {c["check"].split(".")[1] for c in card.checks if c["status"] == "pass"}
    assert made >= {"misalignment", "scale", "nonorthogonality_rad", "bias", "noise_std"}


def test_a_calibration_with_a_sign_mistake_is_caught():
    ds = imubench.generate("thesis-n97-accel", seed=42)
    est = calibrate(ds.accelerometer)
    est["bias"] = -est["bias"]
    with pytest.raises(AssertionError, match=r"FAIL accelerometer\.bias\.\w: estimate"):
        assert_recovers(ds, {"accelerometer": est})
