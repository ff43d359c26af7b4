"""The package against the CLI: the same rows bit for bit, the same manifest, the same
report, the same verdicts and the same error messages."""
import csv
import json
import re
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import imubench
from conftest import REPO, run_cli

SEED = 7


def read_csv_columns(path):
    """The CSV's columns parsed by Python (float() rounds correctly, as Rust's parser)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    cols = {name: [r[i] for r in body] for i, name in enumerate(header)}
    ints = lambda *names: np.array([[int(v) for v in cols[n]] for n in names]).T
    floats = lambda *names: np.array([[float(v) for v in cols[n]] for n in names]).T
    return {
        "t_ns": ints("t_ns")[:, 0],
        "segment": ints("segment")[:, 0],
        "used": np.array([v == "1" for v in cols["used"]]),
        "pose": floats("phi_deg", "psi_deg", "theta_deg", "rate_dps"),
        "true": floats("true_x", "true_y", "true_z"),
        "meas": floats("meas_x", "meas_y", "meas_z"),
        "raw": ints("raw_x", "raw_y", "raw_z"),
    }


def assert_bits_equal(a, b, what):
    assert a.shape == b.shape, what
    if a.dtype.kind == "f":
        # Bit patterns, so that -0.0 against 0.0 or one ulp would fail.
        assert np.array_equal(a.view(np.uint64), b.astype(np.float64).view(np.uint64)), what
    else:
        assert np.array_equal(a, b), what


@pytest.fixture(scope="module", params=["thesis-iphone4-accel", "thesis-iphone4-gyro"])
def pair(request, tmp_path_factory):
    """(preset, CLI dataset dir, the package's dataset) for one preset and seed."""
    preset = request.param
    out = tmp_path_factory.mktemp("cli") / preset
    run_cli("generate", preset, "--seed", SEED, "--out", out, "--quiet")
    return preset, out, imubench.generate(preset, seed=SEED)


def test_arrays_equal_the_cli_csv_bit_for_bit(pair):
    _, out, ds = pair
    manifest = json.loads((out / "manifest.json").read_text())
    assert sorted(ds.sensors) == sorted(manifest["files"])
    for key, name in manifest["files"].items():
        want = read_csv_columns(out / name)
        sensor = ds.sensors[key]
        assert len(sensor) == len(want["t_ns"]) == manifest["samples"][key]
        assert sensor.t_ns.dtype == np.int64 and sensor.raw.dtype == np.int64
        assert sensor.meas.shape == (len(sensor), 3) and sensor.used.dtype == np.bool_
        for col, values in want.items():
            assert_bits_equal(getattr(sensor, col), values, f"{key}.{col}")


def test_manifest_and_truth_equal_the_cli(pair):
    _, out, ds = pair
    manifest = json.loads((out / "manifest.json").read_text())
    assert ds.manifest == manifest
    assert ds.truth == manifest["truth"]
    assert ds.seed == SEED
    for key, sensor in ds.sensors.items():
        assert sensor.truth == manifest["truth"][key]


def test_write_gives_the_cli_bytes_and_reads_back(pair, tmp_path):
    _, out, ds = pair
    ds.write(tmp_path / "ds")
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(p.name for p in (tmp_path / "ds").iterdir())
    for name in names:
        assert (tmp_path / "ds" / name).read_bytes() == (out / name).read_bytes(), name
    back = imubench.read_dataset(out)
    assert back.manifest == ds.manifest
    for key, sensor in ds.sensors.items():
        for col in ["t_ns", "segment", "used", "pose", "true", "meas", "raw"]:
            assert_bits_equal(getattr(back.sensors[key], col), getattr(sensor, col), col)
    # An existing directory is replaced only with force, as the CLI's --force.
    with pytest.raises(imubench.BadInput):
        ds.write(tmp_path / "ds")
    ds.write(tmp_path / "ds", force=True)


def test_analyze_equals_the_cli_report(pair, tmp_path):
    preset, _, ds = pair
    run_cli("run", preset, "--seed", SEED, "--out", tmp_path / "run", "--quiet")
    report = json.loads((tmp_path / "run" / "report.json").read_text())
    got = imubench.analyze(ds)
    assert got.to_dict() == report
    # The same numbers from the files as from memory.
    assert imubench.analyze(imubench.read_dataset(tmp_path / "run")).to_dict() == report


@pytest.mark.parametrize("preset", ["thesis-iphone4-accel", "thesis-n97-accel",
                                    "thesis-iphone4-gyro"])
def test_analyze_passes_on_presets(preset):
    report = imubench.analyze(imubench.generate(preset))
    assert report.passed, report.failures
    assert len(report.checks) >= 10
    assert set(report.checks[0]) >= {"check", "estimate", "truth", "tolerance", "pass", "note"}


def test_analyze_fails_on_a_wrong_truth(pair, tmp_path):
    """Power: the manifest's bias truth moved by 50 mg (or 5 deg/s) fails validation."""
    preset, out, ds = pair
    bad = tmp_path / "bad"
    ds.write(bad)
    manifest = json.loads((bad / "manifest.json").read_text())
    key = next(iter(manifest["truth"]))
    manifest["truth"][key]["bias"][0] += 0.05 if key == "accelerometer" else 5.0
    (bad / "manifest.json").write_text(json.dumps(manifest, indent=2))
    report = imubench.analyze(imubench.read_dataset(bad))
    assert not report.passed
    assert any(".bias." in c["check"] for c in report.failures), report.failures


def steady_stats(sensor):
    """Per steady segment (true input constant over the used rows): count, mean true,
    mean meas; and the pooled sum of squared deviations per axis."""
    used = sensor.used
    seg = sensor.segment[used]
    true, meas = sensor.true[used], sensor.meas[used]
    ids, inv, counts = np.unique(seg, return_inverse=True, return_counts=True)
    hi = np.full((len(ids), 3), -np.inf)
    np.maximum.at(hi, inv, true)
    lo = np.full((len(ids), 3), np.inf)
    np.minimum.at(lo, inv, true)
    steady = np.all(hi - lo <= 1e-9 * (1 + np.abs(lo).max(axis=1, keepdims=True)), axis=1)
    mean_t = np.stack([np.bincount(inv, true[:, j]) for j in range(3)], axis=1) / counts[:, None]
    mean_m = np.stack([np.bincount(inv, meas[:, j]) for j in range(3)], axis=1) / counts[:, None]
    keep = steady[inv]
    ss = ((meas - mean_m[inv]) ** 2)[keep].sum(axis=0)
    return counts[steady], mean_t[steady], mean_m[steady], ss


def bias_and_noise(sensor):
    """A small estimator: bias from the affine fit meas = M true + b, noise by Eq. 3.1."""
    n, mean_t, mean_m, ss = steady_stats(sensor)
    x = np.hstack([mean_t, np.ones((len(n), 1))])
    coef, *_ = np.linalg.lstsq(x, mean_m, rcond=None)
    return {"bias": coef[3], "noise_std": np.sqrt(ss / n.sum())}


@pytest.fixture(scope="module")
def n97():
    return imubench.generate("thesis-n97-accel", seed=3)


def test_score_passes_a_good_estimate(n97):
    card = imubench.score(n97, {"accelerometer": bias_and_noise(n97.accelerometer)})
    assert card.passed, card.to_text()
    made = [c for c in card.checks if c["status"] == "pass"]
    assert {c["check"].rsplit(".", 1)[0] for c in made} == {"accelerometer.bias",
                                                          "accelerometer.noise_std"}
    junit = card.to_junit()
    assert junit.startswith("<?xml") and "<testsuite" in junit and "<failure" not in junit
    imubench.testing.assert_recovers(n97, {"accelerometer": bias_and_noise(n97.accelerometer)})


def test_score_fails_a_wrong_estimate(n97):
    est = bias_and_noise(n97.accelerometer)
    est["bias"] = -est["bias"]  # the specific-force sign mistake
    card = imubench.score(n97, {"accelerometer": est})
    assert not card.passed
    assert {c["check"] for c in card.failures} >= {"accelerometer.bias.x"}
    assert any("opposite sign" in h for c in card.failures for h in c["hints"])
    assert "<failure" in card.to_junit()
    with pytest.raises(AssertionError) as e:
        imubench.testing.assert_recovers(n97, {"accelerometer": est})
    text = str(e.value)
    assert "FAIL accelerometer.bias.x: estimate" in text and "tolerance" in text
    assert "opposite sign" in text


def test_score_gate_refuses_a_misspelt_sensor(n97):
    card = imubench.score(n97, {"accelerometers": bias_and_noise(n97.accelerometer)})
    assert not card.passed and not card.failures
    assert any("accelerometers" in p for p in card.problems)
    with pytest.raises(AssertionError, match="unknown top-level key `accelerometers`"):
        imubench.testing.assert_recovers(n97, {"accelerometers": {"bias": [0, 0, 0]}})


def cli_error(*args):
    r = run_cli(*args, check=False)
    assert r.returncode == 2, r
    assert r.stderr.startswith("error: ")
    return r.stderr[len("error: "):].rstrip("\n")


def test_bad_input_on_a_bad_set_names_the_field():
    with pytest.raises(imubench.BadInput) as e:
        imubench.load_scenario("thesis-iphone4-accel", set={"accelerometer.bits": 99})
    assert isinstance(e.value, ValueError)
    assert "accelerometer.bits" in str(e.value)
    want = cli_error("generate", "thesis-iphone4-accel", "--set", "accelerometer.bits=99",
                     "--out", "/nonexistent/never-written")
    assert str(e.value) == want


def test_bad_input_on_a_bad_scenario_file_names_file_line_and_field(tmp_path):
    text = (REPO / "scenarios" / "thesis-iphone4-accel.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("bits = 12", "bits = 40"))
    assert bad.read_text() != text
    with pytest.raises(imubench.BadInput) as e:
        imubench.generate(bad)
    msg = str(e.value)
    assert re.match(rf"{re.escape(str(bad))}:\d+: accelerometer\.bits: 40 ", msg), msg
    assert msg == cli_error("generate", bad, "--out", tmp_path / "never")


def test_bad_input_on_a_corrupt_dataset_names_file_and_line(pair, tmp_path):
    _, out, ds = pair
    ds.write(tmp_path / "ds")
    name = next(iter(ds.manifest["files"].values()))
    path = tmp_path / "ds" / name
    lines = path.read_text().splitlines(keepends=True)
    lines[5] = lines[5].replace(",", ",x", 1)
    path.write_text("".join(lines))
    with pytest.raises(imubench.BadInput) as e:
        imubench.read_dataset(tmp_path / "ds")
    assert f"{path}:6" in str(e.value) or (str(path) in str(e.value) and "6" in str(e.value))
    assert str(e.value) == cli_error("analyze", tmp_path / "ds")


def test_bad_input_on_a_malformed_estimate_names_the_field(n97):
    with pytest.raises(imubench.BadInput, match=r"accelerometer\.bias"):
        imubench.score(n97, {"accelerometer": {"bias": [0.0, "x", 0.0]}})
    with pytest.raises(imubench.BadInput, match=r"accelerometer\.noise_std\[1\]"):
        imubench.score(n97, {"accelerometer": {"noise_std": [0.01, float("nan"), 0.01]}})
    with pytest.raises(imubench.BadInput, match="confidence"):
        imubench.score(n97, {"accelerometer": {"bias": [0, 0, 0]}}, confidence=1.5)


def test_scenario_prints_as_toml_and_overrides_apply():
    s = imubench.load_scenario("thesis-iphone4-accel", set={"accelerometer.bits": 8}, seed=11)
    text = str(s)
    assert "[accelerometer]" in text and "bits = 8" in text and "seed = 11" in text
    ds = imubench.generate(s)
    assert ds.manifest["scenario"]["accelerometer"]["bits"] == 8 and ds.seed == 11
    # 8 bits over +-2 g: every reading is a multiple of 4/256 g.
    step = 4.0 / 256
    assert np.allclose(ds.accelerometer.meas / step, np.round(ds.accelerometer.meas / step))
    assert imubench.generate(s, seed=12).seed == 12
    assert not np.array_equal(imubench.generate(s, seed=12).accelerometer.meas,
                              ds.accelerometer.meas)
    with pytest.raises(imubench.BadInput, match="seed -1"):
        imubench.generate(s, seed=-1)
    ideal = imubench.generate("thesis-iphone4-accel", ideal=True)
    assert ideal.manifest["ideal"] is True
    assert "thesis-iphone4-accel" in imubench.scenarios() and "static-6h" in imubench.scenarios()


def test_arrays_are_read_only_views():
    ds = imubench.generate("thesis-iphone4-accel")
    with pytest.raises(ValueError):
        ds.accelerometer.meas[0, 0] = 1.0
    with pytest.raises(ValueError):
        ds.accelerometer.meas.flags.writeable = True
    assert ds.accelerometer.meas is ds.accelerometer.meas
    with pytest.raises(AttributeError, match="no gyroscope"):
        ds.gyroscope


def test_generate_releases_the_gil():
    """Another Python thread runs while generate is inside Rust."""
    # 2 x 1 M rows: long enough (about 0.1 s on an idle machine) for the main thread to
    # tick many times in 1 ms sleeps; with the GIL held it could not tick at all.
    scenario = imubench.load_scenario("static-6h", set={"arm.segments.0.duration_s": 5000})
    window = {}

    def work():
        window["start"] = time.perf_counter()
        imubench.generate(scenario)
        window["end"] = time.perf_counter()

    t = threading.Thread(target=work)
    ticks = []
    t.start()
    while t.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0.001)
    t.join()
    inside = [x for x in ticks if window["start"] + 0.005 < x < window["end"] - 0.005]
    assert len(inside) >= 3, (len(ticks), window)


def test_to_pandas():
    pd = pytest.importorskip("pandas")
    ds = imubench.generate("thesis-iphone4-accel")
    df = ds.to_pandas()["accelerometer"]
    assert isinstance(df, pd.DataFrame) and len(df) == len(ds.accelerometer)
    assert list(df.columns[:2]) == ["t_ns", "segment"]
    assert np.array_equal(df["meas_y"].to_numpy(), ds.accelerometer.meas[:, 1])
