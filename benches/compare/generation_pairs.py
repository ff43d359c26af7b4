#!/usr/bin/env python3
"""Two imubench binaries, back to back: the generation figures of issue 17, OLD then NEW
in each of N rounds (alternating), wall and CPU (user + sys) time of every run; prints
the medians, the load average before and after, and whether both wrote the same bytes.

    python generation_pairs.py OLD NEW one ONE_SENSOR.toml [-n 5]
        `generate ONE_SENSOR.toml` with RAYON_NUM_THREADS=1 and =2 (the 2-over-1 ratio)
    python generation_pairs.py OLD NEW euroc [-n 3]
        `generate static-6h --set arm.segments.0.duration_s=5000` without and with
        `--euroc` (the export's cost is the difference; 1 M paired rows)

Outputs go to /dev/shm (memory), so the disk does not time the runs.
"""
import argparse
import filecmp
import os
import statistics
import subprocess
import time


def run(cmd, env):
    before = os.times()
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env={**os.environ, **env})
    wall = time.perf_counter() - t0
    after = os.times()
    cpu = (after.children_user - before.children_user) + (
        after.children_system - before.children_system
    )
    return wall, cpu


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("what", choices=["one", "euroc"])
    ap.add_argument("scenario", nargs="?")
    ap.add_argument("-n", type=int, default=5)
    a = ap.parse_args()
    if a.what == "one":
        cases = [("1 thread", [a.scenario], {"RAYON_NUM_THREADS": "1"}),
                 ("2 threads", [a.scenario], {"RAYON_NUM_THREADS": "2"})]
        compare = ["accel.csv", "manifest.json"]
    else:
        cut = ["static-6h", "--set", "arm.segments.0.duration_s=5000"]
        cases = [("plain", cut, {}), ("with --euroc", cut + ["--euroc"], {})]
        compare = ["accel.csv", "gyro.csv", "manifest.json", "euroc/imu0/data.csv"]
    print(f"load average before {os.getloadavg()[0]:.2f}")
    times = {}
    for _ in range(a.n):
        for label, binary in (("old", a.old), ("new", a.new)):
            for name, args, env in cases:
                out = f"/dev/shm/pairs-{label}"
                cmd = [binary, "generate", *args, "--out", out, "--quiet", "--force"]
                times.setdefault((label, name), []).append(run(cmd, env))
    for (label, name), v in times.items():
        walls, cpus = [w for w, _ in v], [c for _, c in v]
        print(f"{label:3} {name:13} wall median {statistics.median(walls):.3f} s "
              f"(best {min(walls):.3f}), CPU median {statistics.median(cpus):.3f} s; "
              f"walls {' '.join(f'{w:.3f}' for w in walls)}")
    for f in compare:
        same = filecmp.cmp(f"/dev/shm/pairs-old/{f}", f"/dev/shm/pairs-new/{f}", shallow=False)
        print(f"{f}: {'same bytes' if same else 'DIFFERENT'}")
    print(f"load average after {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
