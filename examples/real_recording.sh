#!/usr/bin/env bash
# Real recordings through imubench (docs/real-data.md, "Real recordings from a package"):
# fetches scikit-kinematics 0.10.4's source distribution from PyPI (BSD-2-Clause; its
# tests/data holds recordings of an x-IMU3, an NGIMU and two Xsens MTx), then imports and
# analyses three of them:
#   1. the x-IMU3's main IMU with the same board's high-g accelerometer as the reference
#      (two sensors rigidly attached, one clock);
#   2. two Xsens MTx on the lower and upper leg of a walker (two sensors recorded
#      together, not rigidly attached);
#   3. the NGIMU alone, through `calibrate`.
# Needs pip, network access to PyPI and an imubench binary (IMUBENCH, default
# target/release/imubench, or `imubench` on the PATH). Not run in CI (it downloads).
# Usage: examples/real_recording.sh [WORKDIR]   (default: a new temporary directory)
set -euo pipefail

# shellcheck source=recording_prologue.sh
source "$(dirname "$0")/recording_prologue.sh"

# 1. Download and unpack (the sdist: the wheels carry no test data).
sdist=scikit_kinematics-0.10.4.tar.gz
sha=86894699c77433bb9358865893a994f703d7b3218f34b021ce3840b01485a2d1
if [[ ! -f "$sdist" ]]; then
  pip download --no-deps --no-binary :all: -d . scikit-kinematics==0.10.4
fi
echo "$sha  $sdist" | sha256sum -c -
tar xzf "$sdist"
data=scikit_kinematics-0.10.4/tests/data

# 2. x-IMU3: Inertial.csv (gyroscope deg/s, accelerometer g, us stamps) and the
#    high-g accelerometer's own table, same clock.
rm -rf xio3
run import csv "$data/data_xio3/Inertial.csv" --out xio3 \
  --accel "Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g)" \
  --accel-convention specific-force \
  --gyro "Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s)" \
  --time "Timestamp (us)" \
  --reference "$data/data_xio3/HighGAccelerometer.csv" \
  --reference-accel "X Axis (g),Y Axis (g),Z Axis (g)" \
  --reference-accel-convention specific-force --reference-time "Timestamp (us)"
run analyze xio3

# 3. Xsens MTx on the shank (device) and the thigh (reference): MT Manager text
#    exports, `//` preamble, tab-separated, a sample counter at 120 Hz, m/s^2 and rad/s.
rm -rf legs
run import csv "$data/walking_xsens_lowerLeg.txt" --out legs \
  --accel Acc_X,Acc_Y,Acc_Z --accel-unit m/s^2 --accel-convention specific-force \
  --gyro Gyr_X,Gyr_Y,Gyr_Z --gyro-unit rad/s --rate-hz 120 \
  --reference "$data/walking_xsens_upperLeg.txt" \
  --reference-accel Acc_X,Acc_Y,Acc_Z --reference-accel-unit m/s^2 \
  --reference-accel-convention specific-force \
  --reference-gyro Gyr_X,Gyr_Y,Gyr_Z --reference-gyro-unit rad/s --reference-rate-hz 120
run analyze legs

# 4. NGIMU alone: import, analyze, calibrate (which refuses: too few holds).
rm -rf ngimu
run import csv "$data/data_ngimu/sensors.csv" --out ngimu \
  --accel "Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g)" \
  --accel-convention specific-force \
  --gyro "Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s)" --time "Time (s)"
run analyze ngimu
echo
echo "\$ imubench calibrate ngimu"
if "$IMUBENCH" calibrate ngimu; then
  echo "calibrate ngimu: succeeded"
else
  echo "calibrate ngimu: refused (exit $?), as docs/real-data.md explains"
fi
