#!/usr/bin/env python3
"""A small independent estimator for an imubench dataset, standard library only.

Reads DIR/manifest.json and the sensor's CSV (accel.csv or gyro.csv), averages
meas_* and true_* over the used rows of each segment whose true input is constant
(a steady segment), and writes an estimate file for `imubench score` (docs/score.md):

- misalignment_quat: Horn's closed-form rotation (unit quaternions, uncentred), the
  eigenvector of the largest eigenvalue of his 4x4 matrix N, by a Jacobi eigen solver;
  it estimates R_SA (meas = R_SA true), [w, x, y, z] with w >= 0;
- noise_std: Eq. 3.1, deviations from each segment's mean pooled over all used samples,
  divided by N (not N - 1);
- bias, scale, nonorthogonality_rad: an affine least-squares calibration
  meas_mean = M true_mean + b per axis, M = D T R_SA split by Gram-Schmidt on its rows;
- orientation (accelerometer): per static pose, the mean reading turned back by Horn's
  R_SA is the gravity direction in A; (phi, theta) follow with psi as commanded
  (conventions.pose_from_gravity, docs/score.md).

Usage: estimate.py DIR [accelerometer|gyroscope] > estimate.json
"""
import csv
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from conventions import pose_from_gravity, rotate_back  # noqa: E402


def segment_stats(path):
    """Per steady segment with used rows: (count, mean true, mean meas, sum sq dev meas,
    (segment, psi_deg, rate_dps))."""
    segs = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            if row["used"] != "1":
                continue
            s = segs.setdefault(int(row["segment"]), {"rows": [], "true": []})
            s["pose"] = (int(row["segment"]), float(row["psi_deg"]), float(row["rate_dps"]))
            s["rows"].append([float(row["meas_" + a]) for a in "xyz"])
            s["true"].append(tuple(float(row["true_" + a]) for a in "xyz"))
    out = []
    for seg in sorted(segs):
        s = segs[seg]
        trues = s["true"]
        span = max(max(t[j] for t in trues) - min(t[j] for t in trues) for j in range(3))
        if span > 1e-9 * (1.0 + max(abs(v) for v in trues[0])):
            continue  # the true input moves inside the window: not a steady segment
        n = len(s["rows"])
        mean = [sum(r[j] for r in s["rows"]) / n for j in range(3)]
        ss = [sum((r[j] - mean[j]) ** 2 for r in s["rows"]) for j in range(3)]
        tmean = [sum(t[j] for t in trues) / n for j in range(3)]
        out.append((n, tmean, mean, ss, s["pose"]))
    return out


def jacobi_eigen(a, sweeps=100):
    """Eigenvalues and eigenvectors (columns of v) of a symmetric matrix."""
    n = len(a)
    a = [row[:] for row in a]
    v = [[float(i == j) for j in range(n)] for i in range(n)]
    for _ in range(sweeps):
        off = sum(a[i][j] ** 2 for i in range(n) for j in range(n) if i != j)
        if off < 1e-30:
            break
        for p in range(n):
            for q in range(p + 1, n):
                if abs(a[p][q]) < 1e-300:
                    continue
                theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q])
                t = math.copysign(1.0, theta) / (abs(theta) + math.sqrt(theta * theta + 1.0))
                c = 1.0 / math.sqrt(t * t + 1.0)
                s = t * c
                for k in range(n):
                    akp, akq = a[k][p], a[k][q]
                    a[k][p], a[k][q] = c * akp - s * akq, s * akp + c * akq
                for k in range(n):
                    apk, aqk = a[p][k], a[q][k]
                    a[p][k], a[q][k] = c * apk - s * aqk, s * apk + c * aqk
                for k in range(n):
                    vkp, vkq = v[k][p], v[k][q]
                    v[k][p], v[k][q] = c * vkp - s * vkq, s * vkp + c * vkq
    return [a[i][i] for i in range(n)], v


def horn(truths, meas):
    """R_SA as [w, x, y, z] minimising sum |meas_i - R truth_i|^2 (Horn 1987)."""
    m = [[sum(t[i] * s[j] for t, s in zip(truths, meas)) for j in range(3)] for i in range(3)]
    (sxx, sxy, sxz), (syx, syy, syz), (szx, szy, szz) = m
    n = [
        [sxx + syy + szz, syz - szy, szx - sxz, sxy - syx],
        [syz - szy, sxx - syy - szz, sxy + syx, szx + sxz],
        [szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy],
        [sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz],
    ]
    values, vectors = jacobi_eigen(n)
    k = max(range(4), key=lambda i: values[i])
    q = [vectors[r][k] for r in range(4)]
    norm = math.sqrt(sum(x * x for x in q))
    sign = -1.0 if q[0] < 0 else 1.0
    return [sign * x / norm for x in q]


def solve(a, b):
    """Solves a x = b (small dense system) by Gaussian elimination with pivoting."""
    n = len(a)
    m = [a[i][:] + [b[i]] for i in range(n)]
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(m[r][c]))
        m[c], m[p] = m[p], m[c]
        for r in range(n):
            if r != c:
                f = m[r][c] / m[c][c]
                m[r] = [x - f * y for x, y in zip(m[r], m[c])]
    return [m[i][n] / m[i][i] for i in range(n)]


def affine_calibration(truths, meas):
    """Ordinary least squares per axis of meas = M true + b; M = (D T) R split by rows."""
    xs = [list(t) + [1.0] for t in truths]
    xtx = [[sum(x[i] * x[j] for x in xs) for j in range(4)] for i in range(4)]
    rows, bias = [], []
    for j in range(3):
        beta = solve(xtx, [sum(x[i] * m[j] for x, m in zip(xs, meas)) for i in range(4)])
        rows.append(beta[:3])
        bias.append(beta[3])
    scale, nonorth = decompose(rows)
    return bias, scale, nonorth


def decompose(rows):
    """Scale s and non-orthogonality [a, b, c] of M = D T R_SA from M's rows (Gram-Schmidt)."""
    dot = lambda u, v: sum(a * b for a, b in zip(u, v))
    norms = [math.sqrt(dot(r, r)) for r in rows]
    q0 = [x / norms[0] for x in rows[0]]
    u1 = [a - dot(rows[1], q0) * b for a, b in zip(rows[1], q0)]
    q1 = [x / math.sqrt(dot(u1, u1)) for x in u1]
    scale = [v - 1.0 for v in norms]
    nonorth = [
        math.asin(dot(rows[1], q0) / norms[1]),
        math.asin(dot(rows[2], q0) / norms[2]),
        math.asin(dot(rows[2], q1) / norms[2]),
    ]
    return scale, nonorth


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    root = sys.argv[1]
    sensor = sys.argv[2] if len(sys.argv) > 2 else "accelerometer"
    with open(os.path.join(root, "manifest.json")) as f:
        manifest = json.load(f)
    stats = segment_stats(os.path.join(root, manifest["files"][sensor]))
    truths = [s[1] for s in stats]
    means = [s[2] for s in stats]
    total = sum(s[0] for s in stats)
    noise = [math.sqrt(sum(s[3][j] for s in stats) / total) for j in range(3)]
    bias, scale, nonorth = affine_calibration(truths, means)
    q = horn(truths, means)
    estimate = {
        "format_version": 1,
        "source": "examples/python/estimate.py",
        sensor: {
            "misalignment_quat": q,
            "misalignment_kind": "horn",
            "noise_std": noise,
            "bias": bias,
            "scale": scale,
            "nonorthogonality_rad": nonorth,
        },
    }
    if sensor == "accelerometer":
        poses = []
        for _, _, mean, _, (segment, psi, rate) in stats:
            if rate != 0.0:
                continue
            pose = pose_from_gravity(rotate_back(q, mean), psi)
            if pose is not None:
                poses.append({"segment": segment, "phi_deg": pose[0], "theta_deg": pose[1]})
        estimate[sensor]["orientation"] = poses
    json.dump(estimate, sys.stdout, indent=2)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
