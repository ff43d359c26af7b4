//! `euroc/imu0/data.csv`: the EuRoC MAV layout that Kalibr, OpenVINS, VINS-Mono and
//! ORB-SLAM read. Rate in rad/s and specific force in m/s^2: imubench's accelerometer
//! reading is the gravity direction in g (thesis Eq. 2.1), the opposite sign of specific
//! force, so `a = -gravity_mps2 * meas`. It needs both sensors at one rate; row k pairs
//! sample k of each, stamped with the accelerometer's time. [`pairs`] is that pairing, which
//! the ROS 2 bag ([`super::mcap`]) reuses.

use super::atomic::DestinationError;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

/// The header, exactly as EuRoC writes it.
pub const HEADER: &str = "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]";

fn io(path: &Path) -> impl Fn(std::io::Error) -> DestinationError + '_ {
    move |source| DestinationError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// `t_ns` and `meas_*` of one line of an imubench sensor CSV.
fn fields(line: &str) -> Option<(i64, [f64; 3])> {
    let mut it = line.split(',');
    let t = it.next()?.parse::<i64>().ok()?;
    let rest: Vec<&str> = it.collect();
    // After t_ns: segment, 4 pose columns, used, 3 true, then meas_x (index 9 of `rest`).
    let m = |i: usize| rest.get(i).and_then(|v| v.parse::<f64>().ok());
    Some((t, [m(9)?, m(10)?, m(11)?]))
}

/// Sample k of the accelerometer and of the gyroscope, in SI units and the specific-force
/// sign, stamped with the accelerometer's time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairedSample {
    /// The accelerometer's stamp, ns.
    pub t_ns: i64,
    /// The gyroscope's reading, rad/s.
    pub angular_velocity_radps: [f64; 3],
    /// The accelerometer's reading as specific force, m/s^2.
    pub specific_force_mps2: [f64; 3],
}

type Lines = std::io::Lines<std::io::BufReader<std::fs::File>>;

/// The paired rows of `dir/accel.csv` and `dir/gyro.csv`, in order ([`pairs`]).
pub struct Pairs {
    accel: Lines,
    gyro: Lines,
    accel_path: PathBuf,
    gyro_path: PathBuf,
    gravity_mps2: f64,
    done: bool,
}

/// Opens `dir/accel.csv` and `dir/gyro.csv` for pairing, their headers skipped.
pub fn pairs(dir: &Path, gravity_mps2: f64) -> Result<Pairs, DestinationError> {
    let (accel_path, gyro_path) = (dir.join("accel.csv"), dir.join("gyro.csv"));
    let open = |p: &Path| {
        std::fs::File::open(p)
            .map(|f| std::io::BufReader::with_capacity(1 << 20, f).lines())
            .map_err(io(p))
    };
    let (mut accel, mut gyro) = (open(&accel_path)?, open(&gyro_path)?);
    accel.next();
    gyro.next();
    Ok(Pairs {
        accel,
        gyro,
        accel_path,
        gyro_path,
        gravity_mps2,
        done: false,
    })
}

impl Pairs {
    fn pair(&self, a: &str, g: &str) -> Result<PairedSample, DestinationError> {
        let bad = |p: &Path| DestinationError::Io {
            path: p.to_path_buf(),
            source: std::io::Error::other("unreadable row while pairing the sensors' rows"),
        };
        let (t_ns, acc) = fields(a).ok_or_else(|| bad(&self.accel_path))?;
        let (_, rate) = fields(g).ok_or_else(|| bad(&self.gyro_path))?;
        let deg = std::f64::consts::PI / 180.0;
        Ok(PairedSample {
            t_ns,
            angular_velocity_radps: rate.map(|r| r * deg),
            specific_force_mps2: acc.map(|x| -self.gravity_mps2 * x),
        })
    }
}

impl Iterator for Pairs {
    type Item = Result<PairedSample, DestinationError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let item = match (self.accel.next(), self.gyro.next()) {
            (Some(a), Some(g)) => match (a, g) {
                (Ok(a), Ok(g)) => self.pair(&a, &g),
                (Err(e), _) => Err(io(&self.accel_path)(e)),
                (_, Err(e)) => Err(io(&self.gyro_path)(e)),
            },
            (None, None) => {
                self.done = true;
                return None;
            }
            _ => Err(DestinationError::Io {
                path: self.gyro_path.clone(),
                source: std::io::Error::other("accel.csv and gyro.csv have different row counts"),
            }),
        };
        // One error ends the pairing: the rows after it would be misaligned.
        self.done = item.is_err();
        Some(item)
    }
}

/// Writes `dir/euroc/imu0/data.csv` from `dir/accel.csv` and `dir/gyro.csv`.
pub fn write(dir: &Path, gravity_mps2: f64) -> Result<(), DestinationError> {
    let out_dir = dir.join("euroc").join("imu0");
    std::fs::create_dir_all(&out_dir).map_err(io(&out_dir))?;
    let opath = out_dir.join("data.csv");
    let rows = pairs(dir, gravity_mps2)?;
    let mut w = std::io::BufWriter::with_capacity(
        1 << 20,
        std::fs::File::create(&opath).map_err(io(&opath))?,
    );
    writeln!(w, "{HEADER}").map_err(io(&opath))?;
    let (mut buf, mut int) = (ryu::Buffer::new(), itoa::Buffer::new());
    for row in rows {
        let row = row?;
        let mut line = String::with_capacity(160);
        line.push_str(int.format(row.t_ns));
        for v in row
            .angular_velocity_radps
            .into_iter()
            .chain(row.specific_force_mps2)
        {
            line.push(',');
            line.push_str(buf.format(v));
        }
        line.push('\n');
        w.write_all(line.as_bytes()).map_err(io(&opath))?;
    }
    w.flush().map_err(io(&opath))
}
