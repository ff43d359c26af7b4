"""Decodes every message of DIR/imu.mcap with the reference readers (PyPI `mcap` and
`mcap-ros2-support`, which parses the embedded ros2msg schema itself) and compares them
with DIR/euroc/imu0/data.csv: the same count, the same stamps, and the same numbers bit
for bit (the CSV holds shortest round-trip floats, so float() gives back the very double).
Each message is also encoded again by the reference writer's CDR encoder, built from the
file's own schema text, and must give the very bytes imubench wrote (alignment, padding,
string layout).

Usage: python check_mcap_bag.py DIR [TOPIC] [FRAME_ID]; exit 0 when everything matches,
1 with the first difference named otherwise."""

import csv
import math
import sys
from pathlib import Path

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

# The encoder mcap_ros2.writer uses; not re-exported by the package.
from mcap_ros2._dynamic import serialize_dynamic


def fail(why: str) -> None:
    print(f"check_mcap_bag: FAIL: {why}", file=sys.stderr)
    sys.exit(1)


def main() -> None:
    if len(sys.argv) < 2:
        fail("usage: check_mcap_bag.py DIR [TOPIC] [FRAME_ID]")
    root = Path(sys.argv[1])
    topic = sys.argv[2] if len(sys.argv) > 2 else "/imu0"
    frame_id = sys.argv[3] if len(sys.argv) > 3 else "imu"
    with open(root / "euroc" / "imu0" / "data.csv", newline="") as f:
        rows = list(csv.reader(f))[1:]
    if not rows:
        fail("the EuRoC file has no rows")
    n = 0
    encode = None
    with open(root / "imu.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        if header.profile != "ros2":
            fail(f"profile {header.profile!r}, not 'ros2'")
        for schema, channel, message, imu in reader.iter_decoded_messages():
            if n >= len(rows):
                fail(f"more messages than the EuRoC file's {len(rows)} rows")
            if channel.topic != topic or channel.message_encoding != "cdr":
                fail(f"message {n}: channel {channel.topic!r} ({channel.message_encoding})")
            if schema.name != "sensor_msgs/msg/Imu" or schema.encoding != "ros2msg":
                fail(f"message {n}: schema {schema.name!r} ({schema.encoding})")
            if encode is None:
                encode = serialize_dynamic(schema.name, schema.data.decode())[schema.name]
            if bytes(encode(imu)) != message.data:
                fail(f"message {n}: the reference encoder gives other bytes than the file's")
            row = rows[n]
            t_ns = int(row[0])
            stamp = imu.header.stamp.sec * 1_000_000_000 + imu.header.stamp.nanosec
            if stamp != t_ns or message.log_time != t_ns:
                fail(f"message {n}: stamp {stamp} / log time {message.log_time}, row {t_ns}")
            if imu.header.frame_id != frame_id:
                fail(f"message {n}: frame_id {imu.header.frame_id!r}")
            if imu.orientation_covariance[0] != -1.0:
                fail(f"message {n}: orientation_covariance[0] {imu.orientation_covariance[0]}")
            got = [
                imu.angular_velocity.x,
                imu.angular_velocity.y,
                imu.angular_velocity.z,
                imu.linear_acceleration.x,
                imu.linear_acceleration.y,
                imu.linear_acceleration.z,
            ]
            want = [float(v) for v in row[1:7]]
            if got != want:
                fail(f"message {n}: {got} != row {want}")
            for name in ("angular_velocity_covariance", "linear_acceleration_covariance"):
                c = list(getattr(imu, name))
                off = [c[i] for i in range(9) if i not in (0, 4, 8)]
                if any(v != 0.0 for v in off) or not all(
                    math.isfinite(c[i]) and c[i] >= 0.0 for i in (0, 4, 8)
                ):
                    fail(f"message {n}: {name} {c} is not a diagonal of variances")
            n += 1
    if n != len(rows):
        fail(f"{n} messages, {len(rows)} EuRoC rows")
    print(f"check_mcap_bag: {n} messages decoded, equal to {root}/euroc/imu0/data.csv")


if __name__ == "__main__":
    main()
