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
best = lib = cpu = lib_cpu = float("inf")
# Alternated, so that a busy machine slows both alike; the best of each is reported, wall
# clock and CPU time of the process (all threads).
for _ in range(repeats):
    t, c = time.perf_counter(), time.process_time()
    ds = imubench.generate(scenario)
    arrays = [getattr(s, c) for s in ds for c in ("t_ns", "used", "true", "meas", "raw")]
    best, cpu = min(best, time.perf_counter() - t), min(cpu, time.process_time() - c)
    del ds, arrays
    c = time.process_time()
    lib = min(lib, _imubench._time_library_in_memory(scenario._native, 1))
    lib_cpu = min(lib_cpu, time.process_time() - c)
rows = scenario.total_samples
print(f"static-6h 5000 s, {rows} rows, best of {repeats}:")
print(f"  imubench.generate -> numpy arrays   {best:.3f} s wall, {cpu:.3f} s CPU")
print(f"  Rust pipeline::simulate_in_memory   {lib:.3f} s wall, {lib_cpu:.3f} s CPU")
print(f"  ratio                               {best / lib:.2f}x wall, {cpu / lib_cpu:.2f}x CPU")
