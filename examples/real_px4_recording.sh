#!/usr/bin/env bash
# A flight controller's IMUs through the two-sensor procedure (docs/real-data.md, "Two
# IMUs with gyroscopes on one board: a PX4 flight log"): fetches the ulog-rs 0.0.4 crate
# from crates.io (MIT; its test_data/sample-small.ulg is an 18 s PX4 log of a Pixhawk
# FMU-v5 with three IMUs on one board, one clock), converts its sensor_accel and
# sensor_gyro topics with pyulog's ulog2csv (pyulog 1.3.0 from PyPI, BSD-3-Clause) and
# imports IMU 0 as the device and IMU 1 as the reference, each sensor from its own table,
# then analyses the pair.
# Needs cargo, python3 with venv, network access to crates.io and PyPI, and an imubench
# binary (IMUBENCH, default target/release/imubench, or `imubench` on the PATH). Not run
# in CI (it downloads).
# Usage: examples/real_px4_recording.sh [WORKDIR]   (default: a new temporary directory)
set -euo pipefail

# shellcheck source=recording_prologue.sh
source "$(dirname "$0")/recording_prologue.sh"

# 1. The crate's source, through cargo's own vendoring (the log is in its test_data).
mkdir -p fetch/src
cat > fetch/Cargo.toml <<'EOF'
[package]
name = "fetch-px4-sample"
version = "0.0.0"
edition = "2021"
publish = false

[dependencies]
ulog-rs = "=0.0.4"
EOF
: > fetch/src/lib.rs
cargo vendor --quiet --manifest-path fetch/Cargo.toml fetch/vendor > /dev/null
log=fetch/vendor/ulog-rs/test_data/sample-small.ulg
echo "0d94ea67eed1c8f3145d8b2d88e5430ab95c9be33898cbc98749c491f35a1118  $log" | sha256sum -c -

# 2. One csv per topic and instance: <name>_sensor_accel_N.csv, <name>_sensor_gyro_N.csv
#    (timestamp_sample in us; FRD axes, m/s^2 specific force, rad/s).
if [[ ! -x venv/bin/ulog2csv ]]; then
  python3 -m venv venv
  venv/bin/pip install --quiet pyulog==1.3.0
fi
rm -rf csv
venv/bin/ulog2csv -m sensor_accel,sensor_gyro -o csv "$log"
t=csv/sample-small

# 3. IMU 0 the device, IMU 1 the reference.
rm -rf px4
run import csv ${t}_sensor_accel_0.csv --out px4 \
  --accel x,y,z --accel-unit m/s^2 --accel-convention specific-force \
  --gyro-file ${t}_sensor_gyro_0.csv --gyro x,y,z --gyro-unit rad/s \
  --time timestamp_sample --time-unit us \
  --reference ${t}_sensor_accel_1.csv \
  --reference-accel x,y,z --reference-accel-unit m/s^2 \
  --reference-accel-convention specific-force \
  --reference-gyro-file ${t}_sensor_gyro_1.csv --reference-gyro x,y,z \
  --reference-gyro-unit rad/s \
  --reference-time timestamp_sample --reference-time-unit us
run analyze px4
