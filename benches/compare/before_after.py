#!/usr/bin/env python3
"""Two imubench binaries on the same dataset, back to back: `analyze DIR --quiet` with
OLD then NEW in each of N rounds (alternating), wall and CPU (user + sys) time of each;
prints every run, the medians and the ratios, and checks that both wrote the same
report.json.

    python before_after.py OLD NEW DIR [-n 5]
"""
import argparse
import hashlib
import os
import pathlib
import statistics
import subprocess
import time


def run(binary, d):
    before = os.times()
    t0 = time.perf_counter()
    subprocess.run([binary, "analyze", str(d), "--quiet"], check=True)
    wall = time.perf_counter() - t0
    after = os.times()
    cpu = (after.children_user - before.children_user) + (after.children_system - before.children_system)
    digest = hashlib.sha256((d / "report.json").read_bytes()).hexdigest()
    return wall, cpu, digest


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("dir", type=pathlib.Path)
    ap.add_argument("-n", type=int, default=5)
    a = ap.parse_args()
    print(f"{a.dir}: {a.n} alternating rounds; load average before {os.getloadavg()[0]:.2f}")
    res = {"old": [], "new": []}
    for _ in range(a.n):
        for k, b in (("old", a.old), ("new", a.new)):
            res[k].append(run(b, a.dir))
    for k, v in res.items():
        walls = [w for w, _, _ in v]
        cpus = [c for _, c, _ in v]
        print(f"{k}: wall median {statistics.median(walls):.3f} s (runs {' '.join(f'{w:.3f}' for w in walls)}), "
              f"cpu median {statistics.median(cpus):.3f} s")
    wo = statistics.median(w for w, _, _ in res["old"])
    wn = statistics.median(w for w, _, _ in res["new"])
    co = statistics.median(c for _, c, _ in res["old"])
    cn = statistics.median(c for _, c, _ in res["new"])
    print(f"new/old: wall {wo / wn:.2f}x faster, cpu {co / cn:.2f}x less")
    digests = {d for v in res.values() for _, _, d in v}
    print("report.json identical across all runs" if len(digests) == 1 else f"report.json DIFFERS: {digests}")
    print(f"load average after {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
