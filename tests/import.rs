//! `imubench import`: each source format on small files the tests write in the tool's
//! documented layout, the conversion to imubench's units and sign on hand values, every
//! refusal (exit 2, the file and line named, nothing written), determinism, and `analyze`
//! on an imported static recording giving the Allan numbers of the original.

use crate::common::*;
use imubench::dataset::import::{AccelConvention, STANDARD_GRAVITY_MPS2, SourceUnit, to_imubench};
use std::path::{Path, PathBuf};

/// phyphox "Acceleration with g" Raw Data.csv header, as phyphox exports it (comma
/// separated, decimal point; e.g. github.com/phyphox exports read by many analysis scripts).
const PHYPHOX_ACCEL: &str = "\"Time (s)\",\"Acceleration x (m/s^2)\",\"Acceleration y (m/s^2)\",\"Acceleration z (m/s^2)\",\"Absolute acceleration (m/s^2)\"";
/// phyphox "Gyroscope" Raw Data.csv header.
const PHYPHOX_GYRO: &str = "\"Time (s)\",\"Gyroscope x (rad/s)\",\"Gyroscope y (rad/s)\",\"Gyroscope z (rad/s)\",\"Absolute (rad/s)\"";
/// phyphox "Acceleration (without g)" header: refused (gravity removed).
const PHYPHOX_LINEAR: &str = "\"Time (s)\",\"Linear Acceleration x (m/s^2)\",\"Linear Acceleration y (m/s^2)\",\"Linear Acceleration z (m/s^2)\",\"Absolute acceleration (m/s^2)\"";
/// Sensor Logger's TotalAcceleration.csv / Gyroscope.csv header (awesome-sensor-logger
/// UNITS.md: `time` ns since the epoch, `seconds_elapsed` s; axes written z, y, x).
const SENSOR_LOGGER: &str = "time,seconds_elapsed,z,y,x";

/// A sensor CSV's `(t_ns, meas)` rows.
fn meas_rows(path: &Path) -> Vec<(i64, [f64; 3])> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[0].parse().unwrap(),
                std::array::from_fn(|i| f[10 + i].parse().unwrap()),
            )
        })
        .collect()
}

/// A static recording of both sensors, 200 Hz, at the home pose (accelerometer +1 g on
/// z, imubench's sign), `seconds` long, written by `imubench generate static-6h`.
fn static_dataset(dir: &Path, seconds: f64) -> PathBuf {
    let out = dir.join("original");
    generate_cli(
        &preset_path("static-6h"),
        &out,
        &["--set", &format!("arm.segments.0.duration_s={seconds}")],
        dir,
    );
    out
}

/// Writes the original's rows as a phyphox pair (specific force m/s^2 = -g * meas, rad/s),
/// with `gravity_mps2` as the exporter's constant.
fn export_phyphox(original: &Path, dir: &Path, gravity_mps2: f64) -> (PathBuf, PathBuf) {
    let (acc, gyr) = (dir.join("acc-raw.csv"), dir.join("gyr-raw.csv"));
    let mut a = format!("{PHYPHOX_ACCEL}\n");
    for (t, m) in meas_rows(&original.join("accel.csv")) {
        let f = m.map(|v| -gravity_mps2 * v);
        let abs = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
        a.push_str(&format!(
            "{:?},{:?},{:?},{:?},{abs:?}\n",
            t as f64 / 1e9,
            f[0],
            f[1],
            f[2]
        ));
    }
    let mut g = format!("{PHYPHOX_GYRO}\n");
    for (t, m) in meas_rows(&original.join("gyro.csv")) {
        let w = m.map(f64::to_radians);
        g.push_str(&format!(
            "{:?},{:?},{:?},{:?},0.0\n",
            t as f64 / 1e9,
            w[0],
            w[1],
            w[2]
        ));
    }
    std::fs::write(&acc, a).unwrap();
    std::fs::write(&gyr, g).unwrap();
    (acc, gyr)
}

fn import(args: &[&str], cwd: &Path) -> (i32, String, String) {
    let mut all = vec!["import"];
    all.extend_from_slice(args);
    imubench(&all, cwd)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn report(dir: &Path) -> serde_json::Value {
    read_json(dir, "report.json")
}

/// The Allan points of one sensor axis: `(tau_s, adev)`.
fn allan(report: &serde_json::Value, sensor: &str, axis: &str) -> Vec<(f64, f64)> {
    let a = &report[sensor]["allan"][axis];
    let tau = a["tau_s"].as_array().unwrap();
    let adev = a["adev"].as_array().unwrap();
    tau.iter()
        .zip(adev)
        .map(|(t, d)| (t.as_f64().unwrap(), d.as_f64().unwrap()))
        .collect()
}

/// The largest difference any Allan point of the copy may show against the original:
/// the import's round trip (a multiplication by the exporter, a division by the importer,
/// each rounded once) moves each sample by at most `delta = 2 eps max|y|`; the deviation
/// is an RMS of differences of cluster means, so by the triangle inequality it moves by
/// at most `sqrt(2) delta`; the computation's own floor is that of its cumulative sums
/// (`n` additions of deviations up to `spread` each, error `<= n eps spread` per sum,
/// four sums per term, divided by `m` samples per cluster), for each of the two runs.
fn allan_tolerance(delta: f64, n: usize, spread: f64, m: f64) -> f64 {
    2f64.sqrt() * delta + 2.0 * 4.0 * n as f64 * f64::EPSILON * spread / m
}

/// Checks every Allan point of `copy` against `original` (both sensors, three axes)
/// within [`allan_tolerance`]; returns the first violation.
fn compare_allan(original: &Path, copy: &Path) -> Result<(), String> {
    let (ro, rc) = (report(original), report(copy));
    for (sensor, file) in [("accelerometer", "accel.csv"), ("gyroscope", "gyro.csv")] {
        let a = meas_rows(&original.join(file));
        let rate = ro[sensor]["allan"]["rate_hz"].as_f64().unwrap();
        for (axis_i, axis) in ["x", "y", "z"].into_iter().enumerate() {
            let largest = a.iter().map(|p| p.1[axis_i].abs()).fold(0.0, f64::max);
            let delta = 2.0 * f64::EPSILON * largest;
            let mean = a.iter().map(|p| p.1[axis_i]).sum::<f64>() / a.len() as f64;
            let spread = a
                .iter()
                .map(|p| (p.1[axis_i] - mean).abs())
                .fold(0.0, f64::max);
            let (po, pc) = (allan(&ro, sensor, axis), allan(&rc, sensor, axis));
            if po.len() != pc.len() {
                return Err(format!(
                    "{sensor}.{axis}: {} against {} points",
                    po.len(),
                    pc.len()
                ));
            }
            for ((tau, d0), (tau_c, d1)) in po.iter().zip(&pc) {
                let tol = allan_tolerance(delta, a.len(), spread, tau * rate);
                if tau != tau_c || (d0 - d1).abs() > tol {
                    return Err(format!(
                        "{sensor}.{axis} at tau {tau} s: {d0:e} against {d1:e} (tolerance {tol:e})"
                    ));
                }
            }
        }
    }
    Ok(())
}

#[test]
fn conversions_to_imubench_units_and_sign_are_exact_on_hand_values() {
    use AccelConvention::*;
    use SourceUnit::*;
    // Specific force +g up at rest is imubench's -1 g; the gravity direction keeps its sign.
    assert_eq!(
        to_imubench(
            STANDARD_GRAVITY_MPS2,
            MetresPerSecondSquared,
            Some(SpecificForce)
        ),
        -1.0
    );
    assert_eq!(
        to_imubench(
            -STANDARD_GRAVITY_MPS2,
            MetresPerSecondSquared,
            Some(SpecificForce)
        ),
        1.0
    );
    assert_eq!(
        to_imubench(
            -STANDARD_GRAVITY_MPS2,
            MetresPerSecondSquared,
            Some(Gravity)
        ),
        -1.0
    );
    assert_eq!(to_imubench(0.25, StandardGravity, Some(Gravity)), 0.25);
    assert_eq!(
        to_imubench(0.25, StandardGravity, Some(SpecificForce)),
        -0.25
    );
    assert_eq!(
        to_imubench(0.0, MetresPerSecondSquared, Some(SpecificForce)),
        0.0
    );
    // rad/s -> deg/s is one multiplication by 180/pi: exact to the last bit on pi and pi/2
    // (the product rounds once; checked against the literal).
    assert_eq!(
        to_imubench(std::f64::consts::PI, RadiansPerSecond, None),
        180.0
    );
    assert_eq!(
        to_imubench(std::f64::consts::FRAC_PI_2, RadiansPerSecond, None),
        90.0
    );
    assert_eq!(to_imubench(-1.5, DegreesPerSecond, None), -1.5);
    // Power: a wrong convention or unit does not pass for the right one.
    assert_ne!(
        to_imubench(STANDARD_GRAVITY_MPS2, MetresPerSecondSquared, Some(Gravity)),
        -1.0
    );
    assert_ne!(to_imubench(1.0, StandardGravity, Some(SpecificForce)), 1.0);
    assert_ne!(
        to_imubench(std::f64::consts::PI, DegreesPerSecond, None),
        180.0
    );
}

#[test]
fn an_imported_phyphox_static_recording_gives_the_original_allan_numbers() {
    let tmp = tempfile::tempdir().unwrap();
    // Ten minutes is the shortest static stretch the Allan deviation takes; 700 s of both
    // sensors at 200 Hz.
    let original = static_dataset(tmp.path(), 700.0);
    let (acc, gyr) = export_phyphox(&original, tmp.path(), STANDARD_GRAVITY_MPS2);
    let copy = tmp.path().join("imported");
    let (code, stdout, stderr) = import(
        &[
            "phyphox",
            s(&acc),
            "--gyro-file",
            s(&gyr),
            "--out",
            s(&copy),
        ],
        tmp.path(),
    );
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("wrote"), "{stdout}");
    // The assumptions, on stderr: unit, sign, conversion, time base, rate.
    for needle in [
        "unit m/s^2 (from the header)",
        "sign specific-force",
        "meas = -(value / 9.80665)",
        "unit rad/s",
        "rate 200.000000 Hz",
        "taken as at rest",
    ] {
        assert!(stderr.contains(needle), "{needle}: {stderr}");
    }
    // Each sample back to imubench's units and sign within the two roundings of the
    // round trip (multiply, divide): 2 eps of the largest value.
    for file in ["accel.csv", "gyro.csv"] {
        let (a, b) = (meas_rows(&original.join(file)), meas_rows(&copy.join(file)));
        assert_eq!(a.len(), 140_000);
        assert_eq!(a.len(), b.len());
        for (p, q) in a.iter().zip(&b) {
            assert_eq!(p.0, q.0, "{file}: stamps");
            for i in 0..3 {
                assert!(
                    (p.1[i] - q.1[i]).abs() <= 2.0 * f64::EPSILON * p.1[i].abs(),
                    "{file}: {:?} against {:?}",
                    p.1,
                    q.1
                );
            }
        }
    }
    let m = read_manifest(&copy);
    assert!(m.get("truth").is_none());
    assert_eq!(m["import"]["format"], "phyphox");
    assert_eq!(
        m["import"]["sensors"]["accelerometer"]["convention"],
        "specific-force"
    );
    assert_eq!(m["import"]["sensors"]["gyroscope"]["unit"], "rad/s");
    assert_eq!(m["scenario"]["arm"]["segments"][0]["kind"], "hold");
    for dir in [&original, &copy] {
        let (code, stdout, stderr) = imubench(&["analyze", s(dir), "--quiet"], tmp.path());
        assert_eq!(code, 0, "{stdout}{stderr}");
        assert!(dir.join("imu.yaml").is_file());
    }
    compare_allan(&original, &copy).unwrap();
    let r = report(&copy);
    assert!(r["validation"].is_null());
    // The thesis tables: noise per axis equal to the original's (the same samples).
    let ro = report(&original);
    for sensor in ["accelerometer", "gyroscope"] {
        let (a, b) = (&ro[sensor]["noise_std"], &r[sensor]["noise_std"]);
        for i in 0..3 {
            let (x, y) = (a[i].as_f64().unwrap(), b[i].as_f64().unwrap());
            assert!((x - y).abs() <= 1e-12 * x, "{sensor} noise {x} against {y}");
        }
    }
    let md = std::fs::read_to_string(copy.join("report.md")).unwrap();
    assert!(
        md.contains("A recording (no truth in the manifest)"),
        "{md}"
    );
    assert!(
        md.contains("recorded"),
        "the tables say where the values come from"
    );
    // imu.yaml of the copy: the same noise figures as the original's.
    assert_eq!(
        std::fs::read_to_string(copy.join("imu.yaml")).unwrap(),
        std::fs::read_to_string(original.join("imu.yaml")).unwrap()
    );
    // Power: an exporter that used 9.81 for g gives a copy 3.5e-4 off in scale, which the
    // comparison catches.
    let (acc2, gyr2) = export_phyphox(&original, tmp.path(), 9.81);
    let wrong = tmp.path().join("wrong-g");
    let (code, _, stderr) = import(
        &[
            "phyphox",
            s(&acc2),
            "--gyro-file",
            s(&gyr2),
            "--out",
            s(&wrong),
            "--quiet",
        ],
        tmp.path(),
    );
    assert_eq!(code, 0, "{stderr}");
    let (code, _, stderr) = imubench(&["analyze", s(&wrong), "--quiet"], tmp.path());
    assert_eq!(code, 0, "{stderr}");
    let e = compare_allan(&original, &wrong).unwrap_err();
    assert!(e.starts_with("accelerometer"), "{e}");
}

#[test]
fn sensor_logger_folders_import_by_column_name_in_ns_since_the_epoch() {
    let tmp = tempfile::tempdir().unwrap();
    let folder = tmp.path().join("Recording 2026-12-16");
    std::fs::create_dir(&folder).unwrap();
    // 50 Hz, stamps in ns since the epoch (too large for f64 to carry exactly).
    let t0: i64 = 1_765_000_000_123_456_789;
    let (mut acc, mut gyr) = (format!("{SENSOR_LOGGER}\n"), format!("{SENSOR_LOGGER}\n"));
    for k in 0..200i64 {
        let t = t0 + k * 20_000_000;
        let el = (k * 20_000_000) as f64 / 1e9;
        // Phone flat, screen up, Android: +9.80665 on z; small x, y. Written z, y, x.
        acc.push_str(&format!("{t},{el},9.80665,-0.0980665,0.196133\n"));
        // The gyroscope starts 5 ms later.
        gyr.push_str(&format!("{},{el},0.5,0.25,-1.0\n", t + 5_000_000));
    }
    std::fs::write(folder.join("TotalAcceleration.csv"), &acc).unwrap();
    std::fs::write(folder.join("Gyroscope.csv"), &gyr).unwrap();
    // Without a convention: refused, naming both platforms' conventions.
    let out = tmp.path().join("out");
    let (code, _, stderr) = import(&["sensor-logger", s(&folder), "--out", s(&out)], tmp.path());
    assert_eq!(code, 2);
    assert!(
        stderr.contains("TotalAcceleration.csv") && stderr.contains("iOS"),
        "{stderr}"
    );
    assert!(!out.exists());
    let (code, _, stderr) = import(
        &[
            "sensor-logger",
            s(&folder),
            "--out",
            s(&out),
            "--accel-convention",
            "specific-force",
        ],
        tmp.path(),
    );
    assert_eq!(code, 0, "{stderr}");
    let a = meas_rows(&out.join("accel.csv"));
    let g = meas_rows(&out.join("gyro.csv"));
    // x, y, z by name (the file's order is z, y, x), sign flipped, m/s^2 -> g.
    assert_eq!(a[0], (0, [-0.02, 0.01, -1.0]));
    assert_eq!(a[199].0, 199 * 20_000_000);
    // The gyroscope shares the accelerometer's origin: 5 ms later, exactly.
    assert_eq!(g[0].0, 5_000_000);
    assert_eq!(
        g[0].1,
        [
            (-1.0f64).to_degrees(),
            0.25f64.to_degrees(),
            0.5f64.to_degrees()
        ]
    );
    let m = read_manifest(&out);
    assert_eq!(m["import"]["time_origin_ns"], t0);
    assert_eq!(m["scenario"]["accelerometer"]["rate_hz"], 50.0);
    assert_eq!(
        m["import"]["sensors"]["accelerometer"]["columns"],
        serde_json::json!(["x", "y", "z"])
    );
    // iOS default (the opposite sign): the same file read as the gravity direction.
    let ios = tmp.path().join("ios");
    let (code, _, stderr) = import(
        &[
            "sensor-logger",
            s(&folder),
            "--out",
            s(&ios),
            "--accel-convention",
            "gravity",
        ],
        tmp.path(),
    );
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(meas_rows(&ios.join("accel.csv"))[0].1, [0.02, -0.01, 1.0]);
    // Only the gravity-free Accelerometer.csv: refused, saying why.
    let linear = tmp.path().join("linear");
    std::fs::create_dir(&linear).unwrap();
    std::fs::write(linear.join("Accelerometer.csv"), &acc).unwrap();
    let (code, _, stderr) = import(
        &[
            "sensor-logger",
            s(&linear),
            "--out",
            s(&tmp.path().join("o2")),
            "--accel-convention",
            "gravity",
        ],
        tmp.path(),
    );
    assert_eq!(code, 2);
    assert!(
        stderr.contains("gravity removed") && stderr.contains("TotalAcceleration"),
        "{stderr}"
    );
    // A zip: refused with what to do instead.
    let zip = tmp.path().join("rec.zip");
    std::fs::write(&zip, b"PK\x03\x04").unwrap();
    let (code, _, stderr) = import(
        &["sensor-logger", s(&zip), "--out", s(&tmp.path().join("o3"))],
        tmp.path(),
    );
    assert_eq!(code, 2);
    assert!(stderr.contains("unzip"), "{stderr}");
    // --trim-s leaves out each sensor's first and last second (both ends of the window
    // kept): 50 rows at each end of 200 at 50 Hz.
    let trimmed = tmp.path().join("trimmed");
    let (code, _, stderr) = import(
        &[
            "sensor-logger",
            s(&folder),
            "--out",
            s(&trimmed),
            "--accel-convention",
            "specific-force",
            "--trim-s",
            "1",
        ],
        tmp.path(),
    );
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stderr.contains("left out 50 rows at the start, 50 at the end"),
        "{stderr}"
    );
    let a = meas_rows(&trimmed.join("accel.csv"));
    let g = meas_rows(&trimmed.join("gyro.csv"));
    assert_eq!(
        (a.len(), a[0].0, a[99].0),
        (100, 1_000_000_000, 2_980_000_000)
    );
    assert_eq!((g.len(), g[0].0), (100, 1_005_000_000));
    let m = read_manifest(&trimmed);
    assert_eq!(
        m["import"]["sensors"]["gyroscope"]["rows_trimmed"],
        serde_json::json!([50, 50])
    );
    // Trimming everything away: refused, saying so.
    let (code, _, stderr) = import(
        &[
            "sensor-logger",
            s(&folder),
            "--out",
            s(&tmp.path().join("nothing")),
            "--accel-convention",
            "specific-force",
            "--trim-s",
            "2",
        ],
        tmp.path(),
    );
    assert_eq!(code, 2);
    assert!(stderr.contains("left after --trim-s"), "{stderr}");
    // A short recording is still analysed: tables, no Allan (under ten minutes).
    let (code, stdout, stderr) = imubench(&["analyze", s(&out)], tmp.path());
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(
        stdout.contains("A recording (no truth in the manifest)"),
        "{stdout}"
    );
}

#[test]
fn generic_csv_tables_take_units_time_and_convention_from_flags_or_headers() {
    let tmp = tempfile::tempdir().unwrap();
    // One table, both sensors, g and deg/s, the gravity convention, time in ms; CRLF line
    // ends, a byte-order mark, quoted headers, a last line without its newline.
    let mut t = String::from("\u{feff}\"t\",\"ax\",\"ay\",\"az\",\"gx\",\"gy\",\"gz\"\r\n");
    for k in 0..100 {
        t.push_str(&format!("{},0.0,0.5,-0.875,1.5,-2.0,0.25\r\n", 10 * k));
    }
    t.truncate(t.len() - 2);
    let table = tmp.path().join("imu.csv");
    std::fs::write(&table, &t).unwrap();
    let out = tmp.path().join("csv");
    let args = |out: &Path| {
        vec![
            "csv".to_string(),
            s(&table).to_string(),
            "--out".into(),
            s(out).to_string(),
            "--accel".into(),
            "ax,ay,az".into(),
            "--accel-unit".into(),
            "g".into(),
            "--accel-convention".into(),
            "gravity".into(),
            "--gyro".into(),
            "gx,gy,gz".into(),
            "--gyro-unit".into(),
            "deg/s".into(),
            "--time".into(),
            "t".into(),
            "--time-unit".into(),
            "ms".into(),
        ]
    };
    let a = args(&out);
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    let (code, _, stderr) = import(&a, tmp.path());
    assert_eq!(code, 0, "{stderr}");
    let acc = meas_rows(&out.join("accel.csv"));
    assert_eq!(acc.len(), 100);
    assert_eq!(acc[1], (10_000_000, [0.0, 0.5, -0.875]));
    assert_eq!(
        meas_rows(&out.join("gyro.csv"))[99],
        (990_000_000, [1.5, -2.0, 0.25])
    );
    assert_eq!(
        read_manifest(&out)["scenario"]["gyroscope"]["rate_hz"],
        100.0
    );
    // Determinism: the same import gives the same bytes.
    let again = tmp.path().join("again");
    let b = args(&again);
    let b: Vec<&str> = b.iter().map(String::as_str).collect();
    let (code, _, stderr) = import(&b, tmp.path());
    assert_eq!(code, 0, "{stderr}");
    for f in ["accel.csv", "gyro.csv", "manifest.json"] {
        assert_eq!(
            std::fs::read(out.join(f)).unwrap(),
            std::fs::read(again.join(f)).unwrap(),
            "{f}"
        );
    }
    // The replaced output needs --force; with it, the same bytes again.
    let (code, _, stderr) = import(&b, tmp.path());
    assert_eq!(code, 2);
    assert!(stderr.contains("--force"), "{stderr}");
    let mut c = b.clone();
    c.push("--force");
    let (code, _, stderr) = import(&c, tmp.path());
    assert_eq!(code, 0, "{stderr}");
    // Units from the headers, a constant rate, the gyroscope in a file of its own.
    let acc_t = tmp.path().join("acc.csv");
    let gyr_t = tmp.path().join("gyr.csv");
    let mut a = String::from("acc_x (m/s^2);acc_y (m/s^2);acc_z (m/s^2)\n");
    let mut g = String::from("w_x [rad/s];w_y [rad/s];w_z [rad/s]\n");
    for _ in 0..10 {
        a.push_str("0;0;9.80665\n");
        g.push_str("0;3.141592653589793;0\n");
    }
    std::fs::write(&acc_t, a).unwrap();
    std::fs::write(&gyr_t, g).unwrap();
    let out2 = tmp.path().join("split");
    let (code, _, stderr) = import(
        &[
            "csv",
            s(&acc_t),
            "--out",
            s(&out2),
            "--accel",
            "acc_x (m/s^2),acc_y (m/s^2),acc_z (m/s^2)",
            "--accel-convention",
            "specific-force",
            "--gyro",
            "w_x [rad/s],w_y [rad/s],w_z [rad/s]",
            "--gyro-file",
            s(&gyr_t),
            "--rate-hz",
            "400",
        ],
        tmp.path(),
    );
    assert_eq!(code, 0, "{stderr}");
    assert!(stderr.contains("unit m/s^2 (from the header)"), "{stderr}");
    assert_eq!(
        meas_rows(&out2.join("accel.csv"))[9],
        (22_500_000, [-0.0, -0.0, -1.0])
    );
    assert_eq!(meas_rows(&out2.join("gyro.csv"))[0].1, [0.0, 180.0, 0.0]);
    // --trim-s on a constant rate: 5 ms at each end of 10 samples 2.5 ms apart keeps the
    // samples at 5.0 ms ..= 17.5 ms.
    let out3 = tmp.path().join("split-trimmed");
    let (code, _, stderr) = import(
        &[
            "csv",
            s(&acc_t),
            "--out",
            s(&out3),
            "--accel",
            "acc_x (m/s^2),acc_y (m/s^2),acc_z (m/s^2)",
            "--accel-convention",
            "specific-force",
            "--rate-hz",
            "400",
            "--trim-s",
            "0.005",
        ],
        tmp.path(),
    );
    assert_eq!(code, 0, "{stderr}");
    let kept: Vec<i64> = meas_rows(&out3.join("accel.csv"))
        .iter()
        .map(|r| r.0)
        .collect();
    assert_eq!(
        kept,
        [
            5_000_000, 7_500_000, 10_000_000, 12_500_000, 15_000_000, 17_500_000
        ]
    );
}

#[test]
fn euroc_files_written_by_imubench_import_back_to_its_own_samples() {
    let tmp = tempfile::tempdir().unwrap();
    let original = tmp.path().join("orig");
    generate_cli(
        &preset_path("static-6h"),
        &original,
        &["--set", "arm.segments.0.duration_s=5", "--euroc"],
        tmp.path(),
    );
    let out = tmp.path().join("back");
    let (code, _, stderr) = import(
        &["euroc", s(&original.join("euroc")), "--out", s(&out)],
        tmp.path(),
    );
    assert_eq!(code, 0, "{stderr}");
    for file in ["accel.csv", "gyro.csv"] {
        let (a, b) = (meas_rows(&original.join(file)), meas_rows(&out.join(file)));
        assert_eq!(a.len(), 1000);
        assert_eq!(a.len(), b.len());
        for (p, q) in a.iter().zip(&b) {
            assert_eq!(p.0, q.0);
            for i in 0..3 {
                // Two roundings (export, import), 2 eps of the value.
                assert!(
                    (p.1[i] - q.1[i]).abs() <= 2.0 * f64::EPSILON * p.1[i].abs(),
                    "{p:?} {q:?}"
                );
            }
        }
    }
}

/// Expects `import ARGS` to fail with exit 2, stderr holding every `needle`, and no
/// output directory.
fn refused(args: &[&str], out: &Path, needles: &[&str], cwd: &Path) {
    let (code, stdout, stderr) = import(args, cwd);
    assert_eq!(code, 2, "{args:?}: {stdout}{stderr}");
    for n in needles {
        assert!(stderr.contains(n), "{args:?}: expected {n:?} in: {stderr}");
    }
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(!out.exists(), "{args:?} left {}", out.display());
}

#[test]
fn ambiguous_or_malformed_input_is_refused_naming_file_line_and_column() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let write = |name: &str, text: &str| {
        let p = tmp.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let rows = |n: usize, az: &str| {
        let mut t = format!("{PHYPHOX_ACCEL}\n");
        for k in 0..n {
            t.push_str(&format!("{},0.0,0.0,{az},9.8\n", k as f64 * 0.01));
        }
        t
    };
    let phyphox = |p: &Path| {
        vec![
            "phyphox".to_string(),
            s(p).to_string(),
            "--out".into(),
            s(&out).to_string(),
        ]
    };
    let check = |p: &Path, needles: &[&str]| {
        let a = phyphox(p);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        refused(&a, &out, needles, tmp.path());
    };
    check(&write("empty.csv", ""), &["empty.csv:1", "empty file"]);
    check(
        &write("header.csv", &format!("{PHYPHOX_ACCEL}\n")),
        &["header.csv:2", "no data rows"],
    );
    let mut t = rows(5, "9.80665");
    t.push_str("0.05,0.0,NaN,9.8,9.8\n");
    check(
        &write("nan.csv", &t),
        &["nan.csv:7", "Acceleration y (m/s^2)", "not a finite"],
    );
    let mut t = rows(5, "9.80665");
    t.push_str("0.05,0.0,1e300,9.8,9.8\n");
    check(
        &write("huge.csv", &t),
        &["huge.csv:7", "Acceleration y (m/s^2)", "full scale"],
    );
    let mut t = rows(5, "9.80665");
    t.push_str("0.05,0.0,0.0");
    check(
        &write("truncated.csv", &t),
        &["truncated.csv:7", "3 fields, expected 5"],
    );
    let mut t = rows(5, "9.80665");
    t.push_str("0.04,0.0,0.0,9.8,9.8\n");
    check(
        &write("dup.csv", &t),
        &["dup.csv:7", "Time (s)", "duplicate time"],
    );
    let mut t = rows(5, "9.80665");
    t.push_str("0.01,0.0,0.0,9.8,9.8\n");
    check(&write("back.csv", &t), &["back.csv:7", "time goes back"]);
    let semi = format!(
        "{}\n0;0,1;0,2;9,8;9,8\n0,01;0,1;0,2;9,8;9,8\n",
        PHYPHOX_ACCEL.replace(',', ";")
    );
    check(
        &write("comma.csv", &semi),
        &["comma.csv:2", "decimal comma"],
    );
    check(
        &write("linear.csv", &format!("{PHYPHOX_LINEAR}\n0,0,0,0,0\n")),
        &["linear.csv:1", "without g"],
    );
    check(
        &write("other.csv", "a,b\n1,2\n"),
        &["other.csv:1", "not a phyphox"],
    );
    // A magnitude at rest near 9.8 read as g, near 0.1 read as m/s^2 (csv with the units
    // declared), and a gravity-free record.
    let g_table = |az: &str| {
        let mut t = String::from("t,ax,ay,az\n");
        for k in 0..10 {
            t.push_str(&format!("{k},0,0,{az}\n"));
        }
        t
    };
    let csv = |p: &Path, unit: &str| {
        vec![
            "csv",
            s(p),
            "--out",
            s(&out),
            "--accel",
            "ax,ay,az",
            "--accel-unit",
            unit,
            "--accel-convention",
            "specific-force",
            "--time",
            "t",
            "--time-unit",
            "s",
        ]
        .into_iter()
        .map(String::from)
        .collect::<Vec<_>>()
    };
    let run_csv = |p: &Path, unit: &str, needles: &[&str]| {
        let a = csv(p, unit);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        refused(&a, &out, needles, tmp.path());
    };
    let mps2 = write("mps2.csv", &g_table("9.81"));
    run_csv(&mps2, "g", &["mps2.csv", "9.81", "m/s^2 read as g"]);
    let g = write("g.csv", &g_table("1.0"));
    run_csv(&g, "m/s^2", &["g.csv", "g read as m/s^2"]);
    let zero = write("zero.csv", &g_table("0.0"));
    run_csv(&zero, "g", &["zero.csv", "gravity-free"]);
    // Power of the window: the right declarations pass.
    for (p, unit) in [(&mps2, "m/s^2"), (&g, "g")] {
        let mut a = csv(p, unit);
        a.push("--force".into());
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        let (code, _, stderr) = import(&a, tmp.path());
        assert_eq!(code, 0, "{stderr}");
        std::fs::remove_dir_all(&out).unwrap();
    }
    // A unit no one states; a unit the header contradicts; a missing column; no time base;
    // no convention.
    let base = [
        "csv",
        s(&g),
        "--out",
        s(&out),
        "--accel",
        "ax,ay,az",
        "--accel-convention",
        "gravity",
    ];
    let mut a = base.to_vec();
    a.extend(["--time", "t", "--time-unit", "s"]);
    refused(
        &a,
        &out,
        &["g.csv:1", "not given", "--accel-unit"],
        tmp.path(),
    );
    let mut a = base.to_vec();
    a.extend(["--accel-unit", "g", "--rate-hz", "100"]);
    a[5] = "ax,ay,aq";
    refused(&a, &out, &["g.csv:1", "no column \"aq\""], tmp.path());
    let mut a = base.to_vec();
    a.extend(["--accel-unit", "g"]);
    refused(&a, &out, &["no time base"], tmp.path());
    let mut a = base.to_vec();
    a.extend(["--accel-unit", "g", "--time", "t"]);
    refused(&a, &out, &["g.csv:1", "--time-unit"], tmp.path());
    let a = [
        "csv",
        s(&mps2),
        "--out",
        s(&out),
        "--accel",
        "ax,ay,az",
        "--accel-unit",
        "g",
        "--rate-hz",
        "100",
    ];
    refused(&a, &out, &["--accel-convention is required"], tmp.path());
    let stated = write(
        "stated.csv",
        "t,ax (m/s^2),ay (m/s^2),az (m/s^2)\n0,0,0,9.8\n1,0,0,9.8\n",
    );
    let a = [
        "csv",
        s(&stated),
        "--out",
        s(&out),
        "--accel",
        "ax (m/s^2),ay (m/s^2),az (m/s^2)",
        "--accel-unit",
        "g",
        "--accel-convention",
        "gravity",
        "--rate-hz",
        "100",
    ];
    refused(
        &a,
        &out,
        &["stated.csv:1", "header states m/s^2"],
        tmp.path(),
    );
    // Mixed sample rates: 1000 samples at 100 Hz, then 1000 at 200 Hz (a slower second
    // rate is a run of gaps, refused at its first step: the gap test below).
    let mut t = String::from("t,ax,ay,az\n");
    let mut time = 0.0;
    for k in 0..2001 {
        t.push_str(&format!("{time:.3},0,0,1\n"));
        time += if k < 1000 { 0.01 } else { 0.005 };
    }
    let mixed = write("mixed.csv", &t);
    let a = [
        "csv",
        s(&mixed),
        "--out",
        s(&out),
        "--accel",
        "ax,ay,az",
        "--accel-unit",
        "g",
        "--accel-convention",
        "gravity",
        "--time",
        "t",
        "--time-unit",
        "s",
    ];
    refused(
        &a,
        &out,
        &["mixed.csv:2002", "the sample rate changes"],
        tmp.path(),
    );
    // A FIFO, a directory without the file, a line that never ends.
    let fifo = tmp.path().join("fifo.csv");
    if std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success())
    {
        check(&fifo, &["fifo.csv", "FIFO"]);
    }
    check(tmp.path(), &["Raw Data.csv", "cannot open"]);
    let long = write(
        "long.csv",
        &format!("{PHYPHOX_ACCEL}\n{}", "1".repeat(70_000)),
    );
    check(&long, &["long.csv", "longer than"]);
    // Flags that do not apply.
    let a = ["phyphox", s(&g), "--out", s(&out), "--rate-hz", "100"];
    refused(
        &a,
        &out,
        &["--rate-hz applies to the csv format only"],
        tmp.path(),
    );
    let a = [
        "csv",
        s(&g),
        "--out",
        s(&out),
        "--accel",
        "ax,ay",
        "--rate-hz",
        "100",
    ];
    refused(&a, &out, &["three column names"], tmp.path());
    for bad in ["-5", "0", "NaN", "inf"] {
        let flag = format!("--rate-hz={bad}");
        let a = ["csv", s(&g), "--out", s(&out), "--accel", "ax,ay,az", &flag];
        refused(&a, &out, &[&format!("--rate-hz {bad}")], tmp.path());
    }
}

#[test]
fn a_dataset_with_truth_must_carry_true_values_on_every_row() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("d");
    generate_cli(
        &preset_path("static-6h"),
        &dir,
        &["--set", "arm.segments.0.duration_s=1"],
        tmp.path(),
    );
    let path = dir.join("accel.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    let blank_true = |l: &str, keep: usize| {
        let mut f: Vec<String> = l.split(',').map(String::from).collect();
        for i in 7..10 {
            if i - 7 >= keep {
                f[i].clear();
            }
        }
        f.join(",")
    };
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    lines[5] = blank_true(&lines[5], 0);
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    let (code, _, stderr) = imubench(&["analyze", s(&dir)], tmp.path());
    assert_eq!(code, 2);
    assert!(stderr.contains("has rows with empty true_*"), "{stderr}");
    // One of three empty: refused whatever the manifest.
    lines[5] = blank_true(text.lines().nth(5).unwrap(), 2);
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    let (code, _, stderr) = imubench(&["analyze", s(&dir)], tmp.path());
    assert_eq!(code, 2);
    assert!(
        stderr.contains("accel.csv:6") && stderr.contains("true_z"),
        "{stderr}"
    );
}

#[test]
fn one_column_for_two_axes_or_a_header_naming_a_column_twice_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let mut table = String::from("t,ax,ay,az,gx,gy,gz\n");
    for k in 0..50 {
        table.push_str(&format!("{},0.001,-0.002,1.0,0.1,0.2,0.3\n", k * 10));
    }
    std::fs::write(tmp.path().join("imu.csv"), &table).unwrap();
    std::fs::write(
        tmp.path().join("twice.csv"),
        table.replacen("t,ax,ay,az,gx,gy,gz", "t,ax,ax,az,gx,gy,gz", 1),
    )
    .unwrap();
    let import = |file: &str, accel: &str| {
        let out = tmp.path().join(format!("out-{file}-{accel}"));
        let r = imubench(
            &[
                "import",
                "csv",
                file,
                "--accel",
                accel,
                "--accel-unit",
                "g",
                "--accel-convention",
                "specific-force",
                "--gyro",
                "gx,gy,gz",
                "--gyro-unit",
                "deg/s",
                "--time",
                "t",
                "--time-unit",
                "ms",
                "--out",
                out.to_str().unwrap(),
            ],
            tmp.path(),
        );
        (r, out)
    };
    let ((code, _, err), out) = import("imu.csv", "ax,ax,az");
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("imu.csv:1:") && err.contains("both axis x and axis y"),
        "{err}"
    );
    assert!(!out.exists(), "no partial output");
    let ((code, _, err), _) = import("twice.csv", "ax,ay,az");
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("more than one column \"ax\""), "{err}");
    // The same table with distinct columns imports (the refusals are the columns' fault).
    let ((code, _, err), out) = import("imu.csv", "ax,ay,az");
    assert_eq!(code, 0, "{err}");
    assert!(out.join("manifest.json").exists());
}

#[test]
fn a_constant_rate_or_trim_out_of_range_is_refused_before_any_stamp_is_made() {
    let tmp = tempfile::tempdir().unwrap();
    let mut table = String::from("ax,ay,az,gx,gy,gz\n");
    for _ in 0..50 {
        table.push_str("0.001,-0.002,1.0,0.1,0.2,0.3\n");
    }
    std::fs::write(tmp.path().join("imu.csv"), &table).unwrap();
    let import = |extra: &[&str]| {
        let out = tmp.path().join(format!("out{}", extra.join("_")));
        let mut args = vec![
            "import",
            "csv",
            "imu.csv",
            "--accel",
            "ax,ay,az",
            "--accel-unit",
            "g",
            "--accel-convention",
            "specific-force",
            "--gyro",
            "gx,gy,gz",
            "--gyro-unit",
            "deg/s",
        ];
        args.extend_from_slice(extra);
        let o = out.to_str().unwrap().to_string();
        args.extend_from_slice(&["--out", &o]);
        (imubench(&args, tmp.path()), out)
    };
    for (extra, needle) in [
        (&["--rate-hz", "1e300"][..], "--rate-hz 1e300: outside"),
        (&["--rate-hz", "1e-300"][..], "--rate-hz 1e-300: outside"),
        (
            &["--rate-hz", "200", "--trim-s", "1e300"][..],
            "--trim-s 1e300: must be",
        ),
    ] {
        let ((code, _, err), out) = import(extra);
        assert_eq!(code, 2, "{extra:?}: {err}");
        assert!(err.contains(needle), "{extra:?}: {err}");
        assert!(!out.exists(), "no partial output");
    }
    let ((code, _, err), _) = import(&["--rate-hz", "200"]);
    assert_eq!(code, 0, "{err}");
}

/// A table of `n` rows at 100 Hz with the stamps of `skip` left out (a gap), each stamp
/// moved by `jitter(k)` seconds.
fn stamped_table(n: usize, skip: &[usize], jitter: impl Fn(usize) -> f64) -> String {
    let mut t = String::from("t,ax,ay,az,gx,gy,gz\n");
    for k in (0..n).filter(|k| !skip.contains(k)) {
        t.push_str(&format!(
            "{:.6},0,0,1,0.1,0.2,0.3\n",
            k as f64 * 0.01 + jitter(k)
        ));
    }
    t
}

/// A gap in the stamps, down to one missing sample at a steady rate, is refused naming the
/// file and line, wherever it lies (a whole block, the last partial block, a record
/// shorter than the reference), while a jittery clock passes (size: a normal jitter of
/// 0.5 ms sd at 100 Hz, and a phone-like one of uniform +-2 ms); `--allow-gaps` keeps the
/// record and lists the gap, with the rate counting the missing sample.
#[test]
fn a_gap_of_one_sample_is_refused_wherever_it_lies_and_jitter_is_not_a_gap() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let args = |p: &Path| -> Vec<String> {
        [
            "csv",
            s(p),
            "--out",
            s(&out),
            "--accel",
            "ax,ay,az",
            "--accel-unit",
            "g",
            "--accel-convention",
            "gravity",
            "--gyro",
            "gx,gy,gz",
            "--gyro-unit",
            "deg/s",
            "--time",
            "t",
            "--time-unit",
            "s",
        ]
        .iter()
        .map(|a| a.to_string())
        .collect()
    };
    // (file, rows, the row k left out): the row after the gap is on line k + 2 (the
    // header, then the k rows before it).
    for (name, n, skip) in [
        ("whole-block.csv", 3000, 1500),
        ("last-partial-block.csv", 2500, 2300),
        ("short.csv", 500, 300),
        ("first-step.csv", 1500, 1),
    ] {
        let p = tmp.path().join(name);
        std::fs::write(&p, stamped_table(n, &[skip], |_| 0.0)).unwrap();
        let a = args(&p);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        let line = format!("{name}:{}", skip + 2);
        refused(
            &a,
            &out,
            &[
                &line,
                "a gap in the stamps",
                "about 1 sample(s) missing",
                "--allow-gaps",
            ],
            tmp.path(),
        );
    }
    // Jitter is not a gap: a deterministic pseudo-random normal-ish jitter (sum of
    // uniforms) of sd 0.5 ms, and a uniform +-2 ms.
    let unif = |k: usize| ((k as u64).wrapping_mul(2654435761) % 10007) as f64 / 10007.0 - 0.5;
    for (name, jitter) in [
        (
            "normal-jitter.csv",
            Box::new(move |k: usize| {
                0.0005 * (12f64).sqrt() * (unif(k) + unif(k + 7919) + unif(k + 104729))
                    / 3f64.sqrt()
            }) as Box<dyn Fn(usize) -> f64>,
        ),
        (
            "uniform-jitter.csv",
            Box::new(move |k: usize| 0.004 * unif(k)),
        ),
    ] {
        let p = tmp.path().join(name);
        std::fs::write(&p, stamped_table(3000, &[], jitter)).unwrap();
        let a = args(&p);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        let (code, _, err) = import(&a, tmp.path());
        assert_eq!(code, 0, "{name}: {err}");
        std::fs::remove_dir_all(&out).unwrap();
    }
    // --allow-gaps keeps it and says so.
    let p = tmp.path().join("kept.csv");
    std::fs::write(&p, stamped_table(1500, &[700], |_| 0.0)).unwrap();
    let mut a = args(&p);
    a.push("--allow-gaps".into());
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    let (code, _, err) = import(&a, tmp.path());
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("1 gap(s) kept (--allow-gaps), 1 sample(s) missing; first at line 702"),
        "{err}"
    );
    let m: serde_json::Value = read_manifest(&out);
    let acc = &m["import"]["sensors"]["accelerometer"];
    assert_eq!(acc["gaps"][0]["line"], 702);
    assert_eq!(acc["gaps"][0]["missing"], 1);
    assert_eq!(acc["step_median_ns"], 10_000_000);
    assert_eq!(acc["gap_threshold_ns"], 15_000_000);
    assert_eq!(acc["rate_hz"], 100.0);
}

/// Red-team leftovers: a blank line inside a table and a line over 64 KiB are refused
/// naming their line (a blank end of file is not an error); `--out -` is refused for
/// import and generate alike, and no directory `-` is made.
#[test]
fn a_blank_line_a_long_line_and_out_dash_are_refused_with_the_line() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let rows: Vec<String> = std::iter::once("t,ax,ay,az".to_string())
        .chain((0..300).map(|k| format!("{:.2},0,0,1", k as f64 * 0.01)))
        .collect();
    let write = |name: &str, lines: &[String], end: &str| {
        let p = tmp.path().join(name);
        std::fs::write(&p, lines.join("\n") + end).unwrap();
        p
    };
    let mut blank = rows.clone();
    blank.insert(101, String::new());
    let long_row = "1".repeat(70_000);
    let mut long = rows.clone();
    long.insert(51, long_row);
    let flags = |p: &Path, o: &Path| -> Vec<String> {
        [
            "csv",
            s(p),
            "--out",
            s(o),
            "--accel",
            "ax,ay,az",
            "--accel-unit",
            "g",
            "--accel-convention",
            "gravity",
            "--time",
            "t",
            "--time-unit",
            "s",
        ]
        .iter()
        .map(|a| a.to_string())
        .collect()
    };
    for (p, needles) in [
        (
            write("blank.csv", &blank, "\n"),
            ["blank.csv:102", "a blank line inside the table"],
        ),
        (
            write("long.csv", &long, "\n"),
            ["long.csv:52", "longer than 65536 bytes"],
        ),
    ] {
        let a = flags(&p, &out);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        refused(&a, &out, &needles, tmp.path());
    }
    let fine = write("blank-end.csv", &rows, "\n\n\n");
    let a = flags(&fine, &out);
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    let (code, _, err) = import(&a, tmp.path());
    assert_eq!(code, 0, "a blank end of file is fine: {err}");
    let a = flags(&fine, Path::new("-"));
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    let (code, _, err) = import(&a, tmp.path());
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("standard output"), "{err}");
    let (code, _, err) = imubench(&["generate", "ferraris", "--out", "-", "-q"], tmp.path());
    assert_eq!(code, 2, "{err}");
    assert!(!tmp.path().join("-").exists());
}

/// `n` rows of a still phone at 100 Hz from `t0_s` (time in s, accelerometer in g).
fn timed_table(t0_s: f64, n: usize, cols: &str, row: &str) -> String {
    let mut t = format!("t,{cols}\n");
    for k in 0..n {
        t.push_str(&format!("{:.6},{row}\n", t0_s + k as f64 * 0.01));
    }
    t
}

#[test]
fn a_gyro_file_whose_time_base_does_not_overlap_the_accelerometers_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let acc = tmp.path().join("acc.csv");
    std::fs::write(&acc, timed_table(0.0, 50, "ax,ay,az", "0,0,1")).unwrap();
    let run = |gyro_t0_s: f64, name: &str| {
        let gyr = tmp.path().join(format!("gyr-{name}.csv"));
        std::fs::write(&gyr, timed_table(gyro_t0_s, 50, "gx,gy,gz", "0.1,0.2,0.3")).unwrap();
        let out = tmp.path().join(format!("out-{name}"));
        let o = out.to_str().unwrap().to_string();
        let g = gyr.to_str().unwrap().to_string();
        let args = [
            "csv",
            "acc.csv",
            "--out",
            &o,
            "--time",
            "t",
            "--time-unit",
            "s",
            "--accel",
            "ax,ay,az",
            "--accel-unit",
            "g",
            "--accel-convention",
            "specific-force",
            "--gyro",
            "gx,gy,gz",
            "--gyro-unit",
            "deg/s",
            "--gyro-file",
            &g,
        ];
        (import(&args, tmp.path()), out)
    };
    // Size: records that share 0.29 s are one recording.
    let ((code, _, err), out) = run(0.2, "overlap");
    assert_eq!(code, 0, "{err}");
    assert!(out.join("gyro.csv").exists());
    // Power: 10 s apart, and just apart (the gyroscope starts 10 ms after the last
    // accelerometer stamp).
    for (t0, name, gyro_range) in [
        (10.0, "far", "10.000000 s .. 10.490000 s"),
        (0.5, "near", "0.500000 s .. 0.990000 s"),
    ] {
        let gyr = tmp.path().join(format!("gyr-{name}.csv"));
        let ((code, _, err), out) = run(t0, name);
        assert_eq!(code, 2, "{name}: {err}");
        for needle in [
            "acc.csv",
            gyr.to_str().unwrap(),
            "0.000000 s .. 0.490000 s",
            gyro_range,
            "do not overlap",
        ] {
            assert!(err.contains(needle), "{name}: expected {needle:?} in {err}");
        }
        assert!(!err.contains("panicked"), "{err}");
        assert!(!out.exists(), "{name}: partial output left");
    }
}

#[test]
fn euroc_refuses_a_gravity_convention_its_documentation_rules_out() {
    let tmp = tempfile::tempdir().unwrap();
    let mut t = String::from(
        "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],\
         a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n",
    );
    for k in 0..50u64 {
        t.push_str(&format!(
            "{},0.001,0.002,0.003,0,0,9.80665\n",
            1_403_636_579_763_555_584 + k * 5_000_000
        ));
    }
    std::fs::write(tmp.path().join("data.csv"), t).unwrap();
    fixed_specific_force_refuses_gravity(tmp.path(), "euroc", "data.csv", "EuRoC");
}

/// True if `text` holds a run of more than 20 digits (a number written out in full).
fn has_long_digit_run(text: &str) -> bool {
    text.split(|c: char| !c.is_ascii_digit())
        .any(|run| run.len() > 20)
}

#[test]
fn messages_echo_huge_and_tiny_numbers_in_short_form() {
    let tmp = tempfile::tempdir().unwrap();
    // The check itself can fail: a number written out in full has 301 digits.
    assert!(has_long_digit_run(&format!("{}", 1e300)));
    assert!(!has_long_digit_run("--confidence 1e300: must lie"));
    let out = tmp.path().join("o");
    let o = out.to_str().unwrap();
    let preset = preset_path("thesis-iphone4-accel");
    for (args, needle) in [
        (
            vec!["run", preset.as_str(), "--out", o, "--confidence", "1e300"],
            "--confidence 1e300:",
        ),
        (
            vec!["validate", preset.as_str(), "--confidence=-1e-300"],
            "--confidence -1e-300:",
        ),
        (
            vec![
                "sweep",
                preset.as_str(),
                "--out",
                o,
                "--confidence",
                "1e300",
            ],
            "--confidence 1e300:",
        ),
        (
            vec!["selftest", preset.as_str(), "--confidence", "1e300"],
            "--confidence 1e300:",
        ),
        (
            vec![
                "generate",
                preset.as_str(),
                "--out",
                o,
                "--set",
                "accelerometer.time_jitter_ns=-1e300",
            ],
            "-1e300 is out of range: must be >= 0",
        ),
    ] {
        let (code, stdout, stderr) = imubench(&args, tmp.path());
        assert_eq!(code, 2, "{args:?}: {stdout}{stderr}");
        assert!(
            stderr.contains(needle),
            "{args:?}: expected {needle:?} in {stderr}"
        );
        assert!(!has_long_digit_run(&stderr), "{args:?}: {stderr}");
        assert!(!out.exists(), "{args:?}: partial output");
    }
}

#[test]
fn phyphox_refuses_a_gravity_convention_its_documentation_rules_out() {
    let tmp = tempfile::tempdir().unwrap();
    let mut a = format!("{PHYPHOX_ACCEL}\n");
    for k in 0..50u32 {
        a.push_str(&format!(
            "{:?},0.0,0.0,9.80665,9.80665\n",
            f64::from(k) * 0.01
        ));
    }
    std::fs::write(tmp.path().join("Raw Data.csv"), a).unwrap();
    fixed_specific_force_refuses_gravity(tmp.path(), "phyphox", "Raw Data.csv", "phyphox");
}

/// An import of `file` in `format` (in `dir`, at rest with z up), whose documentation fixes
/// the accelerometer as specific force: power, `--accel-convention gravity` is refused
/// naming the file, the flag and `shown`'s fixed convention; size, the documented
/// convention, given or not, imports (z up reads -1 g).
fn fixed_specific_force_refuses_gravity(dir: &Path, format: &str, file: &str, shown: &str) {
    let out = dir.join("g");
    refused(
        &[
            format,
            file,
            "--out",
            s(&out),
            "--accel-convention",
            "gravity",
        ],
        &out,
        &[
            file,
            "--accel-convention gravity",
            &format!("{shown}'s convention is fixed"),
        ],
        dir,
    );
    for (name, extra) in [
        ("none", &[][..]),
        ("sf", &["--accel-convention", "specific-force"][..]),
    ] {
        let out = dir.join(name);
        let mut args = vec![format, file, "--out", s(&out)];
        args.extend_from_slice(extra);
        let (code, _, err) = import(&args, dir);
        assert_eq!(code, 0, "{format} {name}: {err}");
        assert_eq!(meas_rows(&out.join("accel.csv"))[0].1, [-0.0, -0.0, -1.0]);
    }
}

/// An input inside `--out` is refused, --force or not, naming the input and `--out`
/// (exit 2, the input untouched): the device's table, `--gyro-file`, `--reference` and a
/// Sensor Logger folder, and `--out` spelt through `..`; `--out` elsewhere imports.
#[test]
fn an_input_inside_out_is_refused_with_or_without_force() {
    let tmp = tempfile::tempdir().unwrap();
    let mut table = String::from("ax,ay,az,gx,gy,gz\n");
    for _ in 0..50 {
        table.push_str("0.001,-0.002,1.0,0.1,0.2,0.3\n");
    }
    let csv = |table_file: &str, out: &str, extra: &[&str], force: bool| {
        let mut args = vec![
            "import",
            "csv",
            table_file,
            "--out",
            out,
            "--accel",
            "ax,ay,az",
            "--accel-unit",
            "g",
            "--accel-convention",
            "specific-force",
            "--gyro",
            "gx,gy,gz",
            "--gyro-unit",
            "deg/s",
            "--rate-hz",
            "200",
        ];
        args.extend_from_slice(extra);
        if force {
            args.push("--force");
        }
        imubench(&args, tmp.path())
    };
    let check = |(code, _, err): (i32, String, String), input: &str, case: &str| {
        assert_eq!(code, 2, "{case}: {err}");
        assert!(
            err.contains(input) && err.contains("lies inside --out"),
            "{case}: {err}"
        );
    };
    std::fs::create_dir(tmp.path().join("u2")).unwrap();
    std::fs::write(tmp.path().join("u2/accel.csv"), &table).unwrap();
    for force in [false, true] {
        check(
            csv("u2/accel.csv", "u2", &[], force),
            "u2/accel.csv",
            "table",
        );
        check(
            csv("u2/accel.csv", "other/../u2", &[], force),
            "u2/accel.csv",
            "table, ..",
        );
    }
    assert_eq!(
        std::fs::read_to_string(tmp.path().join("u2/accel.csv")).unwrap(),
        table
    );

    std::fs::create_dir(tmp.path().join("u3")).unwrap();
    std::fs::write(tmp.path().join("imu.csv"), &table).unwrap();
    std::fs::write(tmp.path().join("u3/g.csv"), "gx,gy,gz\n0.1,0.2,0.3\n").unwrap();
    check(
        csv("imu.csv", "u3", &["--gyro-file", "u3/g.csv"], true),
        "u3/g.csv",
        "--gyro-file",
    );

    std::fs::write(tmp.path().join("u3/ref.csv"), &table).unwrap();
    let reference = [
        "--reference",
        "u3/ref.csv",
        "--reference-accel",
        "ax,ay,az",
        "--reference-accel-unit",
        "g",
        "--reference-accel-convention",
        "specific-force",
        "--reference-gyro",
        "gx,gy,gz",
        "--reference-gyro-unit",
        "deg/s",
        "--reference-rate-hz",
        "200",
    ];
    check(
        csv("imu.csv", "u3", &reference, true),
        "u3/ref.csv",
        "--reference",
    );

    let folder = tmp.path().join("Recording");
    std::fs::create_dir(&folder).unwrap();
    let mut acc = format!("{SENSOR_LOGGER}\n");
    for k in 0..100i64 {
        acc.push_str(&format!(
            "{},{},9.80665,0,0\n",
            k * 20_000_000,
            k as f64 * 0.02
        ));
    }
    std::fs::write(folder.join("TotalAcceleration.csv"), &acc).unwrap();
    std::fs::write(folder.join("Gyroscope.csv"), &acc).unwrap();
    for force in [false, true] {
        let mut args = vec![
            "import",
            "sensor-logger",
            "Recording",
            "--out",
            "Recording",
            "--accel-convention",
            "specific-force",
        ];
        if force {
            args.push("--force");
        }
        check(imubench(&args, tmp.path()), "Recording", "sensor-logger");
    }
    assert_eq!(
        std::fs::read_to_string(folder.join("TotalAcceleration.csv")).unwrap(),
        acc
    );

    // Elsewhere (and again with --force): imported.
    for force in [false, true] {
        let (code, _, err) = csv("u2/accel.csv", "elsewhere", &[], force);
        assert_eq!(code, 0, "{err}");
    }
}

/// A mistake in the `--reference` table's flags is reported under the reference's flag
/// names, not the device's (exit 2, nothing written): a gyroscope file or unit without
/// `--reference-gyro`, a time column and a rate, a time unit without a time column, an
/// accelerometer unit without `--reference-accel`, and, found only once the table's header
/// is read, a gyroscope or time unit neither given nor stated there (before the fix these
/// two said `--gyro-unit` and `--time-unit`). The same slips on the device's flags still
/// name the device's (power: the message follows the flag, not a fixed text).
#[test]
fn reference_flag_mistakes_name_the_reference_flags() {
    let tmp = tempfile::tempdir().unwrap();
    let mut table = String::from("t,ax,ay,az,gx,gy,gz\n");
    for k in 0..50 {
        table.push_str(&format!(
            "{},0.001,-0.002,1.0,0.1,0.2,0.3\n",
            k as f64 * 0.005
        ));
    }
    std::fs::write(tmp.path().join("imu.csv"), &table).unwrap();
    std::fs::write(tmp.path().join("ref.csv"), &table).unwrap();
    let device = [
        "import",
        "csv",
        "imu.csv",
        "--accel",
        "ax,ay,az",
        "--accel-unit",
        "g",
        "--accel-convention",
        "specific-force",
        "--rate-hz",
        "200",
        "--reference",
        "ref.csv",
    ];
    let cases: [(&[&str], &str, &[&str]); 6] = [
        (
            &[
                "--reference-gyro-file",
                "ref.csv",
                "--reference-rate-hz",
                "200",
                "--reference-accel",
                "ax,ay,az",
                "--reference-accel-convention",
                "specific-force",
                "--reference-accel-unit",
                "g",
            ],
            "--reference-gyro-unit / --reference-gyro-file without --reference-gyro COLS",
            &["--gyro-unit / --gyro-file without --gyro COLS"],
        ),
        (
            &[
                "--reference-gyro",
                "gx,gy,gz",
                "--reference-gyro-unit",
                "deg/s",
                "--reference-time",
                "t",
                "--reference-time-unit",
                "s",
                "--reference-rate-hz",
                "200",
            ],
            "--reference-time and --reference-rate-hz: give one time base",
            &[" --time and", "and --rate-hz"],
        ),
        (
            &[
                "--reference-gyro",
                "gx,gy,gz",
                "--reference-gyro-unit",
                "deg/s",
                "--reference-time-unit",
                "s",
                "--reference-rate-hz",
                "200",
            ],
            "--reference-time-unit without --reference-time",
            &[" --time-unit without"],
        ),
        (
            &[
                "--reference-gyro",
                "gx,gy,gz",
                "--reference-gyro-unit",
                "deg/s",
                "--reference-accel-unit",
                "g",
                "--reference-rate-hz",
                "200",
            ],
            "--reference-accel-unit / --reference-accel-convention without --reference-accel COLS",
            &[" --accel-unit /"],
        ),
        (
            &["--reference-gyro", "gx,gy,gz", "--reference-rate-hz", "200"],
            "ref.csv:1: the gyroscope unit is not given and the header does not state it \
             (columns \"gx\", \"gy\", \"gz\"): pass --reference-gyro-unit",
            &[" --gyro-unit"],
        ),
        (
            &[
                "--reference-gyro",
                "gx,gy,gz",
                "--reference-gyro-unit",
                "deg/s",
                "--reference-time",
                "t",
            ],
            "ref.csv:1: the unit of time column \"t\" is not given and the header does not \
             state it: pass --reference-time-unit s|ms|us|ns",
            &[" --time-unit"],
        ),
    ];
    for (i, (extra, want, not_wanted)) in cases.iter().enumerate() {
        let out = format!("out{i}");
        let mut args = device.to_vec();
        args.extend_from_slice(&["--out", &out]);
        args.extend_from_slice(extra);
        let (code, _, err) = imubench(&args, tmp.path());
        assert_eq!(code, 2, "case {i}: {err}");
        assert!(err.contains(want), "case {i}: {err}");
        for w in *not_wanted {
            assert!(
                !err.contains(w),
                "case {i} names the device's flag {w:?}: {err}"
            );
        }
        assert!(!tmp.path().join(&out).exists(), "case {i}: partial output");
    }
    // Power: the device's own slip still names the device's flags.
    let (code, _, err) = imubench(
        &[
            "import",
            "csv",
            "imu.csv",
            "--out",
            "dev",
            "--accel",
            "ax,ay,az",
            "--accel-unit",
            "g",
            "--accel-convention",
            "specific-force",
            "--time",
            "t",
            "--time-unit",
            "s",
            "--rate-hz",
            "200",
        ],
        tmp.path(),
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--time and --rate-hz: give one time base"),
        "{err}"
    );
    // Power, for the header's: the device's table without its time unit names --time-unit.
    let (code, _, err) = imubench(
        &[
            "import",
            "csv",
            "imu.csv",
            "--out",
            "dev",
            "--accel",
            "ax,ay,az",
            "--accel-unit",
            "g",
            "--accel-convention",
            "specific-force",
            "--time",
            "t",
        ],
        tmp.path(),
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("imu.csv:1: the unit of time column \"t\" is not given")
            && err.contains("pass --time-unit s|ms|us|ns")
            && !err.contains("--reference"),
        "{err}"
    );
    assert!(!tmp.path().join("dev").exists());
}
