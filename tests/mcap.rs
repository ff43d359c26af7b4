//! The ROS 2 bag (`--mcap`): the CDR bytes against a layout derived by hand from the CDR
//! rules, and a generated bag read back with the `mcap` crate's reader, every message
//! decoded and compared with `euroc/imu0/data.csv` value for value.

use crate::common::*;
use imubench::dataset::cdr::{CdrError, CdrReader};
use imubench::dataset::mcap::{self as bag, ImuMessage};
use std::path::Path;

fn message(frame_id: &str) -> ImuMessage {
    ImuMessage {
        stamp_sec: 7,
        stamp_nanosec: 250_000_000,
        frame_id: frame_id.into(),
        orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
        orientation_covariance: [-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        angular_velocity_radps: [0.1, -0.2, 0.3],
        angular_velocity_covariance: [1e-6, 0.0, 0.0, 0.0, 2e-6, 0.0, 0.0, 0.0, 3e-6],
        linear_acceleration_mps2: [0.5, -9.80665, 1.25],
        linear_acceleration_covariance: [4e-4, 0.0, 0.0, 0.0, 5e-4, 0.0, 0.0, 0.0, 6e-4],
    }
}

/// The bytes the CDR rules give for `message(frame_id)`, written out field by field:
/// header `00 01 00 00`; at body offset 0 `sec` (i32), 4 `nanosec` (u32), 8 the string
/// length (u32, NUL counted), 12 its bytes and NUL; then zero padding up to the next
/// multiple of 8 (body offsets), and the 37 float64 of the message with no gaps.
fn expected_bytes(frame_id: &str) -> Vec<u8> {
    let m = message(frame_id);
    let mut b = vec![0x00, 0x01, 0x00, 0x00];
    b.extend_from_slice(&7i32.to_le_bytes());
    b.extend_from_slice(&250_000_000u32.to_le_bytes());
    b.extend_from_slice(&((frame_id.len() + 1) as u32).to_le_bytes());
    b.extend_from_slice(frame_id.as_bytes());
    b.push(0);
    let body_end = 12 + frame_id.len() + 1;
    b.extend(std::iter::repeat_n(
        0u8,
        body_end.next_multiple_of(8) - body_end,
    ));
    for v in m
        .orientation_xyzw
        .iter()
        .chain(&m.orientation_covariance)
        .chain(&m.angular_velocity_radps)
        .chain(&m.angular_velocity_covariance)
        .chain(&m.linear_acceleration_mps2)
        .chain(&m.linear_acceleration_covariance)
    {
        b.extend_from_slice(&v.to_le_bytes());
    }
    b
}

#[test]
fn imu_cdr_bytes_follow_the_layout_derived_from_the_cdr_rules() {
    // "imu": the string ends at body offset 16, already 8-aligned: 4 + 16 + 37 * 8 bytes.
    let mut buf = Vec::new();
    message("imu").encode(&mut buf).unwrap();
    assert_eq!(buf.len(), 316);
    assert_eq!(buf, expected_bytes("imu"));
    assert_eq!(&buf[4..24], {
        let mut h = vec![7, 0, 0, 0, 0x80, 0xb2, 0xe6, 0x0e, 4, 0, 0, 0];
        h.extend_from_slice(b"imu\0");
        h.extend_from_slice(&0.0f64.to_le_bytes()[..4]);
        h
    });
    // Padding after shorter and longer ids: 15 -> 16 (1 byte), 18 -> 24 (6 bytes), 20 -> 24.
    for id in ["ab", "abcde", "sensor!"] {
        message(id).encode(&mut buf).unwrap();
        assert_eq!(buf, expected_bytes(id), "frame_id {id:?}");
        assert_eq!(ImuMessage::decode(&buf).unwrap(), message(id));
    }
}

#[test]
fn cdr_reader_refuses_damaged_messages() {
    let mut buf = Vec::new();
    message("imu").encode(&mut buf).unwrap();
    assert_eq!(
        ImuMessage::decode(&buf[..buf.len() - 1]),
        Err(CdrError::Truncated(304))
    );
    let mut big_endian = buf.clone();
    big_endian[1] = 0x00;
    assert!(matches!(
        ImuMessage::decode(&big_endian),
        Err(CdrError::Encapsulation(_))
    ));
    let mut longer = buf.clone();
    longer.extend_from_slice(&[0; 8]);
    assert_eq!(ImuMessage::decode(&longer), Err(CdrError::Trailing(8)));
    // A string length that runs past its NUL.
    let mut bad_len = buf.clone();
    bad_len[12] = 5;
    assert!(ImuMessage::decode(&bad_len).is_err());
    assert!(CdrReader::new(&[0, 1]).is_err());
    assert!(message("a\0b").encode(&mut buf).is_err());
}

#[test]
fn stamps_split_into_whole_seconds_and_nanoseconds() {
    assert_eq!(bag::stamp(0), Some((0, 0)));
    assert_eq!(bag::stamp(1_999_999_999), Some((1, 999_999_999)));
    assert_eq!(bag::stamp(21_600_000_000_000), Some((21_600, 0)));
    assert_eq!(bag::stamp(-1), Some((-1, 999_999_999)));
    assert_eq!(
        bag::stamp(i64::from(i32::MAX) * 1_000_000_000 + 5),
        Some((i32::MAX, 5))
    );
    assert_eq!(bag::stamp((i64::from(i32::MAX) + 1) * 1_000_000_000), None);
}

#[test]
fn topic_and_frame_id_rules() {
    for ok in ["/imu0", "/robot/imu_data", "/a"] {
        assert_eq!(bag::topic_problem(ok), None, "{ok}");
    }
    for bad in [
        "imu0", "/", "/imu/", "//imu", "/imu 0", "/0imu", "/imu/9x", "",
    ] {
        assert!(bag::topic_problem(bad).is_some(), "{bad:?} passed");
    }
    assert_eq!(bag::frame_id_problem("imu_link"), None);
    assert!(bag::frame_id_problem("").is_some());
    assert!(bag::frame_id_problem("a\nb").is_some());
}

/// The CSV's rows as numbers.
fn euroc_rows(dir: &Path) -> Vec<[f64; 7]> {
    std::fs::read_to_string(dir.join("euroc/imu0/data.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            std::array::from_fn(|i| v[i])
        })
        .collect()
}

/// Every message of the bag with its log time, through the `mcap` crate's reader; checks
/// the channel and schema of each.
fn read_bag(path: &Path, topic: &str) -> Vec<(u64, ImuMessage)> {
    let bytes = std::fs::read(path).unwrap();
    let mut out = Vec::new();
    for m in ::mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        assert_eq!(m.channel.topic, topic);
        assert_eq!(m.channel.message_encoding, "cdr");
        let schema = m.channel.schema.as_ref().expect("a schema");
        assert_eq!(schema.name, "sensor_msgs/msg/Imu");
        assert_eq!(schema.encoding, "ros2msg");
        assert_eq!(m.log_time, m.publish_time);
        out.push((m.log_time, ImuMessage::decode(&m.data).unwrap()));
    }
    out
}

#[test]
fn generated_bag_reads_back_with_the_mcap_crate_and_equals_the_euroc_file() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("b");
    generate_cli(
        &preset_path("golden-small"),
        &out,
        &["--euroc", "--mcap"],
        tmp.path(),
    );
    let rows = euroc_rows(&out);
    let msgs = read_bag(&out.join("imu.mcap"), "/imu0");
    assert_eq!(rows.len(), 600);
    assert_eq!(msgs.len(), rows.len());
    // The covariances from the scenario's noise densities, computed here independently:
    // per-sample std = density * sqrt(rate) (100 Hz), in SI units, squared.
    let g = 9.80665;
    let accel_var = [120.0, 150.0, 200.0].map(|d: f64| (d * 1e-6 * 10.0 * g).powi(2));
    let gyro_var = (5e-3 * 10.0 * std::f64::consts::PI / 180.0f64).powi(2);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
    for (k, ((log_time, m), row)) in msgs.iter().zip(&rows).enumerate() {
        let t_ns = row[0] as i64;
        assert_eq!(*log_time as i64, t_ns, "message {k}");
        assert_eq!(
            i64::from(m.stamp_sec) * 1_000_000_000 + i64::from(m.stamp_nanosec),
            t_ns,
            "message {k}"
        );
        assert_eq!(m.frame_id, "imu");
        assert_eq!(m.orientation_covariance[0], -1.0);
        assert_eq!(m.orientation_xyzw, [0.0, 0.0, 0.0, 1.0]);
        assert_eq!(
            m.angular_velocity_radps,
            [row[1], row[2], row[3]],
            "message {k}"
        );
        assert_eq!(
            m.linear_acceleration_mps2,
            [row[4], row[5], row[6]],
            "message {k}"
        );
        for i in 0..3 {
            for j in 0..3 {
                let (a, w) = (
                    m.linear_acceleration_covariance[3 * i + j],
                    m.angular_velocity_covariance[3 * i + j],
                );
                if i == j {
                    assert!(
                        close(a, accel_var[i]),
                        "accel var {i}: {a} vs {}",
                        accel_var[i]
                    );
                    assert!(close(w, gyro_var), "gyro var {i}: {w} vs {gyro_var}");
                } else {
                    assert_eq!((a, w), (0.0, 0.0));
                }
            }
        }
    }
    // The header, the profile and the zstd chunks, through the summary section.
    let bytes = std::fs::read(out.join("imu.mcap")).unwrap();
    let summary = ::mcap::Summary::read(&bytes).unwrap().expect("a summary");
    assert!(!summary.chunk_indexes.is_empty());
    assert!(
        summary
            .chunk_indexes
            .iter()
            .all(|c| c.compression == "zstd")
    );
    assert_eq!(summary.stats.unwrap().message_count, rows.len() as u64);
    let header = ::mcap::read::LinearReader::new(&bytes)
        .unwrap()
        .find_map(|r| match r.unwrap() {
            ::mcap::records::Record::Header(h) => Some(h),
            _ => None,
        })
        .unwrap();
    assert_eq!(header.profile, "ros2");
    // The same bytes again with --force over the first directory (its imu.mcap is one of
    // imubench's own names, so it may be replaced).
    generate_cli(
        &preset_path("golden-small"),
        &out,
        &["--euroc", "--mcap", "--force"],
        tmp.path(),
    );
    assert_eq!(std::fs::read(out.join("imu.mcap")).unwrap(), bytes);
}

#[test]
fn run_writes_the_bag_with_topic_and_frame_id_beside_its_reports() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let (code, _, stderr) = imubench(
        &[
            "run",
            &preset_path("golden-small"),
            "--quiet",
            "--out",
            out.to_str().unwrap(),
            "--mcap",
            "--topic",
            "/phone/imu",
            "--frame-id",
            "phone_imu",
        ],
        tmp.path(),
    );
    assert!(code == 0 || code == 1, "{stderr}");
    assert!(out.join("report.json").exists());
    let msgs = read_bag(&out.join("imu.mcap"), "/phone/imu");
    assert_eq!(msgs.len(), 600);
    assert!(msgs.iter().all(|(_, m)| m.frame_id == "phone_imu"));
    // Paired without --euroc: no EuRoC file was asked for, none is written.
    assert!(!out.join("euroc").exists());
}

#[test]
fn bad_bag_requests_exit_2_naming_the_cause_with_nothing_written() {
    let tmp = tempfile::tempdir().unwrap();
    let golden = preset_path("golden-small");
    let cases: &[(&[&str], &str)] = &[
        (&["thesis-n97-accel", "--mcap"], "gyroscope"),
        (
            &[golden.as_str(), "--mcap", "--set", "gyroscope.rate_hz=200"],
            "one rate_hz",
        ),
        (&[golden.as_str(), "--mcap", "--topic", "imu"], "--topic"),
        (&[golden.as_str(), "--mcap", "--topic", "/a//b"], "--topic"),
        (&[golden.as_str(), "--mcap", "--frame-id", ""], "--frame-id"),
        // --topic means nothing without --mcap: clap refuses it.
        (&[golden.as_str(), "--topic", "/x"], "--mcap"),
    ];
    for (k, (args, needle)) in cases.iter().enumerate() {
        let out = tmp.path().join(format!("o{k}"));
        let mut full = vec!["generate", "--quiet", "--out", out.to_str().unwrap()];
        full.extend_from_slice(args);
        let (code, _, stderr) = imubench(&full, tmp.path());
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
}

#[test]
fn a_bag_that_fails_midway_leaves_no_dataset_behind() {
    // A frame id with a NUL passes no CLI check but cannot be CDR-encoded: the bag fails
    // at its first message, after the CSV files were written into the staging directory.
    let tmp = tempfile::tempdir().unwrap();
    let dest = tmp.path().join("d");
    let loaded = load(
        &std::fs::read_to_string(preset_path("golden-small")).unwrap(),
        &[],
    );
    let exports = imubench::pipeline::Exports {
        mcap: Some(bag::McapOptions {
            topic: "/imu0".into(),
            frame_id: "a\0b".into(),
        }),
        ..Default::default()
    };
    let err = imubench::pipeline::write_dataset_with_exports(&loaded, &dest, &exports, &|_, _| {})
        .unwrap_err();
    assert!(err.to_string().contains("imu.mcap"), "{err}");
    assert!(!dest.exists());
    let left: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().flatten().collect();
    assert!(left.is_empty(), "staging left behind: {left:?}");
    // The same request with a valid id writes the whole directory.
    let exports = imubench::pipeline::Exports {
        mcap: Some(bag::McapOptions::default()),
        ..Default::default()
    };
    imubench::pipeline::write_dataset_with_exports(&loaded, &dest, &exports, &|_, _| {}).unwrap();
    assert!(dest.join("imu.mcap").exists() && dest.join("manifest.json").exists());
}
