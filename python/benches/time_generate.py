"""Times imubench.generate of static-6h cut to 5000 s (2 sensors x 1 M rows) into numpy
arrays, against the Rust library's in-memory path (pipeline::simulate_in_memory, the
per-segment statistics only) run in the same process.

Run: python python/benches/time_generate.py [REPEATS]
"""
import sys
import time

import imubench
from imubench import _imubench

repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 5
scenario = imubench.load_scenario("static-6h", set={"arm.segments.0.duration_s": 5000})
best = lib = float("inf")
# Alternated, so that a busy machine slows both alike; the best of each is reported.
for _ in range(repeats):
    t = time.perf_counter()
    ds = imubench.generate(scenario)
    arrays = [getattr(s, c) for s in ds for c in ("t_ns", "used", "true", "meas", "raw")]
    best = min(best, time.perf_counter() - t)
    del ds, arrays
    lib = min(lib, _imubench._time_library_in_memory(scenario._native, 1))
rows = scenario.total_samples
print(f"static-6h 5000 s, {rows} rows, best of {repeats}:")
print(f"  imubench.generate -> numpy arrays   {best:.3f} s")
print(f"  Rust pipeline::simulate_in_memory   {lib:.3f} s")
print(f"  ratio                               {best / lib:.2f}x")
