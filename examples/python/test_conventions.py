"""docs/score.md's convention table, one test per line: each library's result, passed
as the table says, scores clean with `imubench score`, and the mistake the table warns
about fails with its hint. Run: IMUBENCH=path/to/imubench pytest examples/python.

numpy and scipy are required; ahrs's and imucal's tests are skipped where those are not
installed.
"""
import csv
import json
import os
import subprocess
import sys

import numpy as np
import pytest
# scipy is optional for a user who runs only the package's tests; CI installs it.
Rotation = pytest.importorskip("scipy.spatial.transform").Rotation

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from conventions import pose_from_gravity, rotate_back  # noqa: E402
from estimate import decompose, horn, segment_stats  # noqa: E402

IMUBENCH = os.environ.get("IMUBENCH", "imubench")
HERE = os.path.dirname(os.path.abspath(__file__))
STANDARD_G = 9.80665  # m/s^2, the manifest's g


def generate(tmp_path_factory, scenario, *extra):
    out = tmp_path_factory.mktemp("ds") / "dataset"
    subprocess.run(
        [IMUBENCH, "generate", scenario, "--out", str(out), "--force", "--quiet", *extra],
        check=True,
    )
    return out


@pytest.fixture(scope="module")
def accel(tmp_path_factory):
    """The thesis N97 accelerometer: its dataset and its steady segments."""
    ds = generate(tmp_path_factory, "thesis-n97-accel")
    return ds, segment_stats(os.path.join(ds, "accel.csv"))


def score(ds, estimate, tmp_path, *flags):
    """`imubench score` of `estimate` (a dict): (exit code, stdout, stderr)."""
    path = tmp_path / "estimate.json"
    path.write_text(json.dumps({"format_version": 1, "source": "test", **estimate}))
    r = subprocess.run(
        [IMUBENCH, "score", str(ds), str(path), *flags], capture_output=True, text=True
    )
    return r.returncode, r.stdout, r.stderr


def fail_lines(stdout):
    return [line for line in stdout.splitlines() if line.startswith("FAIL ")]


def static_poses(stats):
    """(segment, psi_deg, mean reading) of each static segment."""
    return [(pose[0], pose[1], mean) for _, _, mean, _, pose in stats if pose[2] == 0.0]


def test_scipy_align_vectors_is_r_sa_with_the_scalar_last(accel, tmp_path):
    ds, stats = accel
    truths = np.array([s[1] for s in stats])
    means = np.array([s[2] for s in stats])
    # align_vectors(a, b) finds R with a ~ R b: a = the readings, b = the true inputs.
    rot, _ = Rotation.align_vectors(means, truths)
    q = rot.as_quat(scalar_first=True)  # scipy's default is [x, y, z, w]
    q = -q if q[0] < 0 else q
    est = {"accelerometer": {"misalignment_quat": list(q)}}
    code, out, err = score(ds, est, tmp_path, "--require", "accelerometer.misalignment")
    assert code == 0, out + err
    # The same rotation, scalar last as scipy writes it by default: fails, with the hint.
    est["accelerometer"]["misalignment_quat"] = list(rot.as_quat())
    code, out, _ = score(ds, est, tmp_path)
    assert code == 1
    assert any("read as [x, y, z, w]" in line for line in fail_lines(out)), out


def ahrs_gravity(acc):
    """The gravity direction ahrs's Tilt reads from `acc` (its own quaternion, turned back)."""
    ahrs = pytest.importorskip("ahrs")
    q = ahrs.filters.Tilt().estimate(acc=np.asarray(acc, dtype=float))  # [w, x, y, z]
    return Rotation.from_quat(q, scalar_first=True).inv().apply([0.0, 0.0, 1.0])


def test_ahrs_tilt_takes_imubench_readings_as_they_are(accel, tmp_path):
    ds, stats = accel
    pytest.importorskip("ahrs")
    q = horn([s[1] for s in stats], [s[2] for s in stats])
    right = []
    for segment, psi, mean in static_poses(stats):
        g_a = rotate_back(q, mean)
        # ahrs wants m/s^2 and (0, 0, +g) lying flat: imubench's reading times g, no flip.
        g = ahrs_gravity(np.array(g_a) * STANDARD_G)
        assert np.allclose(g, np.array(g_a) / np.linalg.norm(g_a), atol=1e-9)
        pose = pose_from_gravity(list(g), psi)
        if pose is not None:
            right.append({"segment": segment, "phi_deg": pose[0], "theta_deg": pose[1]})
    est = {"accelerometer": {"orientation": right}}
    code, out, err = score(ds, est, tmp_path, "--require", "accelerometer.orientation")
    assert code == 0, out + err
    # Flipping the sign for ahrs (the specific-force habit): every pose fails, with the hint.
    wrong = []
    for segment, psi, mean in static_poses(stats):
        g = ahrs_gravity(-np.array(rotate_back(q, mean)) * STANDARD_G)
        pose = pose_from_gravity(list(g), psi)
        if pose is not None:
            wrong.append({"segment": segment, "phi_deg": pose[0], "theta_deg": pose[1]})
    code, out, _ = score(ds, {"accelerometer": {"orientation": wrong}}, tmp_path)
    assert code == 1
    fails = fail_lines(out)
    assert fails and all("opposite sign" in line for line in fails), out


def test_euroc_specific_force_is_flipped_back(tmp_path_factory, tmp_path):
    scenario = os.path.join(HERE, "..", "..", "scenarios", "golden-small.toml")
    ds = generate(tmp_path_factory, scenario, "--euroc")
    with open(os.path.join(ds, "euroc", "imu0", "data.csv")) as f:
        euroc = [[float(v) for v in row[4:7]] for row in csv.reader(f) if not row[0].startswith("#")]
    with open(os.path.join(ds, "accel.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(euroc)
    # EuRoC/Kalibr/ROS: specific force in m/s^2, a = -g meas. Back: meas = -a / g.
    for row, a in zip(rows, euroc):
        for j, axis in enumerate("xyz"):
            assert abs(-a[j] / STANDARD_G - float(row["meas_" + axis])) < 1e-9
    stats = segment_stats(os.path.join(ds, "accel.csv"))
    q = horn([s[1] for s in stats], [s[2] for s in stats])
    est = {"accelerometer": {"misalignment_quat": q}}
    code, out, err = score(ds, est, tmp_path, "--require", "accelerometer.misalignment")
    assert code == 0, out + err
    # Horn on the unflipped specific force: fails.
    flipped = horn([s[1] for s in stats], [[-STANDARD_G * v for v in s[2]] for s in stats])
    est = {"accelerometer": {"misalignment_quat": flipped}}
    code, out, _ = score(ds, est, tmp_path)
    assert code == 1, out


def test_the_example_estimator_writes_orientation_and_scores_clean(accel, tmp_path):
    ds, _ = accel
    r = subprocess.run(
        [sys.executable, os.path.join(HERE, "estimate.py"), str(ds), "accelerometer"],
        capture_output=True, text=True, check=True,
    )
    est = json.loads(r.stdout)
    assert len(est["accelerometer"]["orientation"]) > 100
    path = tmp_path / "e.json"
    path.write_text(r.stdout)
    req = "accelerometer.misalignment,accelerometer.noise_std,accelerometer.orientation"
    r = subprocess.run(
        [IMUBENCH, "score", str(ds), str(path), "--require", req],
        capture_output=True, text=True,
    )
    assert r.returncode == 0, r.stdout + r.stderr


def imucal_accelerometer(ds, grav):
    """imucal's Ferraris accelerometer calibration of the six holds of `ds`, in m/s^2."""
    imucal = pytest.importorskip("imucal")
    with open(os.path.join(ds, "accel.csv"), newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["used"] == "1"]
    holds = {}
    for r in rows:
        holds.setdefault(int(r["segment"]), []).append(
            [float(r["meas_" + a]) * STANDARD_G for a in "xyz"]
        )
    regions = {}
    for samples in holds.values():
        a = np.array(samples)
        axis = int(np.argmax(np.abs(a.mean(axis=0))))
        # Labelled by the sign imubench reads on the axis: no flip.
        sign = "p" if a.mean(axis=0)[axis] > 0 else "a"
        regions[f"acc_{'xyz'[axis]}_{sign}"] = a
    assert sorted(regions) == sorted(f"acc_{x}_{s}" for x in "xyz" for s in "pa")
    # An accelerometer-only dataset: the gyroscope regions are placeholders (unit rates
    # about each axis, zero at rest) so that compute runs; its gyroscope outputs are unused.
    n = len(next(iter(regions.values())))
    for x in "xyz":
        for s in "pa":
            regions[f"gyr_{x}_{s}"] = np.zeros((n, 3))
        regions[f"acc_{x}_rot"] = regions[f"acc_{x}_p"]
        regions[f"gyr_{x}_rot"] = np.tile(np.eye(3)["xyz".index(x)], (n, 1))
    cal = imucal.FerrarisCalibration(grav=grav).compute(
        imucal.FerrarisSignalRegions(**regions),
        sampling_rate_hz=100.0,
        from_acc_unit="m/s^2",
        from_gyr_unit="deg/s",
    )
    m = cal.K_a @ cal.R_a  # meas = K_a R_a true + b_a
    scale, nonorth = decompose([list(r) for r in m])
    # R_SA: M's rows made orthonormal (Gram-Schmidt), as decompose splits them.
    q0 = m[0] / np.linalg.norm(m[0])
    q1 = m[1] - (m[1] @ q0) * q0
    q1 /= np.linalg.norm(q1)
    r = np.array([q0, q1, np.cross(q0, q1)])
    q = Rotation.from_matrix(r).as_quat(scalar_first=True)
    q = -q if q[0] < 0 else q
    return {
        "accelerometer": {
            "misalignment_quat": list(q),
            "misalignment_kind": "full_calibration",
            "scale": scale,
            "nonorthogonality_rad": nonorth,
            # Not written: imucal's b_a averages two holds per axis, the score's bias
            # tolerance is that of the least-squares fit on all six (sqrt(3) tighter).
        }
    }


def test_imucal_ferraris_labelled_by_the_reading_with_standard_gravity(tmp_path_factory, tmp_path):
    pytest.importorskip("imucal")
    ds = generate(tmp_path_factory, os.path.join(HERE, "ferraris-accel.toml"))
    req = "accelerometer.misalignment,accelerometer.scale,accelerometer.nonorthogonality_rad"
    code, out, err = score(ds, imucal_accelerometer(ds, STANDARD_G), tmp_path, "--require", req)
    assert code == 0, out + err
    # imucal's default grav is 9.81: the scale is off by 9.80665/9.81, with the hint.
    code, out, _ = score(ds, imucal_accelerometer(ds, 9.81), tmp_path)
    assert code == 1, out
    scale_fails = [line for line in fail_lines(out) if ".scale." in line]
    assert scale_fails and all("9.81/9.80665" in line for line in scale_fails), out
