#!/bin/sh
# Instructions per sample of each error chain under callgrind (load-independent):
# (Ir at 100 s - Ir at 1 s) / (samples difference). Run from benches/ after
# `cargo build --release --bins`.
set -e
bin=${BIN:-target/release/count}
ir() { valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$1" "$2" 2>&1 | sed -n 's/.*Collected : //p'; }
for c in ${CHAINS:-accel_white_noise accel_every_term gyro_every_term six_axis_every_term}; do
  a=$(ir "$c" 1); b=$(ir "$c" 100)
  # 6-axis: one 6-axis sample is one accelerometer and one gyroscope sample.
  echo "$c: $(( (b - a) / 19800 )) instructions per (3- or 6-axis) sample"
done
