#!/usr/bin/env python3
"""What a user would otherwise write instead of `imubench analyze DIR`: read the two
sensor CSV files of an imubench dataset, then the overlapping Allan deviation of each
measured axis at octave taus (allantools.oadev).

    python allan_script.py DIR [--reader pyarrow|loadtxt]

--reader pyarrow (default): pandas.read_csv(..., engine="pyarrow"), the fastest plain
reader; --reader loadtxt: numpy.loadtxt, the one the issue first timed. Prints one line
per axis (the ADEV at the first and last tau) so the work cannot be skipped.
"""
import argparse
import json
import pathlib

import allantools
import numpy as np
import pandas as pd


def read(path, reader):
    if reader == "pyarrow":
        return pd.read_csv(path, engine="pyarrow").to_numpy(dtype=np.float64)
    return np.loadtxt(path, delimiter=",", skiprows=1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dir", type=pathlib.Path)
    ap.add_argument("--reader", choices=["pyarrow", "loadtxt"], default="pyarrow")
    args = ap.parse_args()
    manifest = json.loads((args.dir / "manifest.json").read_text())
    meas = [10, 11, 12]  # meas_x, meas_y, meas_z (the header's order)
    for kind, name in manifest["files"].items():
        rate = manifest["truth"][kind]["rate_hz"]
        table = read(args.dir / name, args.reader)
        for axis, col in zip("xyz", meas):
            taus, adev, _, _ = allantools.oadev(
                table[:, col], rate=rate, data_type="freq", taus="octave"
            )
            print(f"{kind} {axis}: {len(table)} rows, adev({taus[0]:g} s) = {adev[0]:.6e}, "
                  f"adev({taus[-1]:g} s) = {adev[-1]:.6e}")


if __name__ == "__main__":
    main()
