#!/usr/bin/env python3
# The figures of docs/performance.md's "variance swing across one level" table (fifth pass):
# exact values (mpmath, 40 digits), not the f64 level sum. Run: python3 benches/compare/sheppard_swing.py
# Variance of round(y + n), n ~ N(0, s^2), in LSB, across one level (y in [0, 1)),
# against Sheppard's s^2 + 1/12: the largest relative deviation, per s.
from mpmath import mp, mpf, ncdf
mp.dps = 40
def var(y, s):
    ps = []
    for c in range(-int(12 * s) - 2, int(12 * s) + 3):
        p = ncdf((c + mpf(1) / 2 - y) / s) - ncdf((c - mpf(1) / 2 - y) / s)
        ps.append((c, p))
    tot = sum(p for _, p in ps)
    m = sum(c * p for c, p in ps) / tot
    return sum((c - m) ** 2 * p for c, p in ps) / tot
for s in [mpf('0.5'), mpf(1), mpf('1.5')]:
    she = s * s + mpf(1) / 12
    dev = max(abs(var(mpf(k) / 64, s) / she - 1) for k in range(64))
    print(f"sigma {float(s)} LSB: variance swing +-{float(dev):.2e} of sigma^2 + lsb^2/12")
