#!/usr/bin/env python3
"""Paired comparison of `imubench analyze DIR` with the plain-Python script
(allan_script.py: pandas + pyarrow reading, allantools.oadev; numpy.loadtxt as a
secondary row): N rounds, the three commands in turn within each round (alternating, so
load changes hit all of them alike), wall time of each; prints every time, the medians
and the ratios.

    python compare.py IMUBENCH DIR [-n 5]

IMUBENCH is the imubench binary, DIR a dataset it wrote, e.g.
    imubench generate static-6h --set arm.segments.0.duration_s=5000 --out /tmp/s5k
"""
import argparse
import os
import pathlib
import statistics
import subprocess
import sys
import time

HERE = pathlib.Path(__file__).resolve().parent


def wall(cmd):
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def rows_of(d):
    import json
    files = json.loads((d / "manifest.json").read_text())["files"].values()
    # Data rows: lines minus the header.
    return sum(sum(1 for _ in open(d / f, "rb")) - 1 for f in files)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("imubench")
    ap.add_argument("dir", type=pathlib.Path)
    ap.add_argument("-n", type=int, default=5)
    args = ap.parse_args()
    py = sys.executable
    script = str(HERE / "allan_script.py")
    cmds = {
        "imubench analyze": [args.imubench, "analyze", str(args.dir), "--quiet"],
        "pandas(pyarrow) + allantools": [py, script, str(args.dir), "--reader", "pyarrow"],
        "numpy.loadtxt + allantools": [py, script, str(args.dir), "--reader", "loadtxt"],
    }
    rows = rows_of(args.dir)
    print(f"dataset {args.dir}: {rows} rows; {args.n} alternating rounds; "
          f"load average before {os.getloadavg()[0]:.2f}")
    times = {k: [] for k in cmds}
    for _ in range(args.n):
        for k, c in cmds.items():
            times[k].append(wall(c))
    med = {k: statistics.median(v) for k, v in times.items()}
    base = med["imubench analyze"]
    for k, v in times.items():
        print(f"{k:32s} median {med[k]:7.3f} s  ({rows / med[k] / 1e6:5.2f} M rows/s)  "
              f"runs {' '.join(f'{t:.3f}' for t in v)}")
    for k in cmds:
        if k != "imubench analyze":
            print(f"imubench analyze is {med[k] / base:.2f}x faster than {k}")
    print(f"load average after {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
