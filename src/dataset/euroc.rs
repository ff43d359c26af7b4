//! `euroc/imu0/data.csv`: the EuRoC MAV layout that Kalibr, OpenVINS, VINS-Mono and
//! ORB-SLAM read. Rate in rad/s and specific force in m/s^2: imubench's accelerometer
//! reading is the gravity direction in g (thesis Eq. 2.1), the opposite sign of specific
//! force, so `a = -gravity_mps2 * meas`. It needs both sensors at one rate; row k pairs
//! sample k of each, stamped with the accelerometer's time.

use super::atomic::DestinationError;
use std::io::{BufRead, Write};
use std::path::Path;

/// The header, exactly as EuRoC writes it.
pub const HEADER: &str = "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]";

fn io(path: &Path) -> impl Fn(std::io::Error) -> DestinationError + '_ {
    move |source| DestinationError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// `t_ns` and `meas_*` of one line of an imubench sensor CSV.
fn fields(line: &str) -> Option<(&str, [f64; 3])> {
    let mut it = line.split(',');
    let t = it.next()?;
    let rest: Vec<&str> = it.collect();
    // After t_ns: segment, 4 pose columns, used, 3 true, then meas_x (index 9 of `rest`).
    let m = |i: usize| rest.get(i).and_then(|v| v.parse::<f64>().ok());
    Some((t, [m(9)?, m(10)?, m(11)?]))
}

/// Writes `dir/euroc/imu0/data.csv` from `dir/accel.csv` and `dir/gyro.csv`.
pub fn write(dir: &Path, gravity_mps2: f64) -> Result<(), DestinationError> {
    let out_dir = dir.join("euroc").join("imu0");
    std::fs::create_dir_all(&out_dir).map_err(io(&out_dir))?;
    let (apath, gpath, opath) = (
        dir.join("accel.csv"),
        dir.join("gyro.csv"),
        out_dir.join("data.csv"),
    );
    let open = |p: &Path| {
        std::fs::File::open(p).map(|f| std::io::BufReader::with_capacity(1 << 20, f).lines())
    };
    let (mut accel, mut gyro) = (
        open(&apath).map_err(io(&apath))?,
        open(&gpath).map_err(io(&gpath))?,
    );
    // Skip the headers.
    accel.next();
    gyro.next();
    let mut w = std::io::BufWriter::with_capacity(
        1 << 20,
        std::fs::File::create(&opath).map_err(io(&opath))?,
    );
    writeln!(w, "{HEADER}").map_err(io(&opath))?;
    let mut buf = ryu::Buffer::new();
    let deg = std::f64::consts::PI / 180.0;
    loop {
        match (accel.next(), gyro.next()) {
            (Some(a), Some(g)) => {
                let (a, g) = (a.map_err(io(&apath))?, g.map_err(io(&gpath))?);
                let bad = |p: &Path| DestinationError::Io {
                    path: p.to_path_buf(),
                    source: std::io::Error::other("unreadable row while writing the EuRoC file"),
                };
                let (t, acc) = fields(&a).ok_or_else(|| bad(&apath))?;
                let (_, rate) = fields(&g).ok_or_else(|| bad(&gpath))?;
                let mut line = String::with_capacity(160);
                line.push_str(t);
                for v in rate
                    .map(|r| r * deg)
                    .into_iter()
                    .chain(acc.map(|x| -gravity_mps2 * x))
                {
                    line.push(',');
                    line.push_str(buf.format(v));
                }
                line.push('\n');
                w.write_all(line.as_bytes()).map_err(io(&opath))?;
            }
            (None, None) => break,
            _ => {
                return Err(DestinationError::Io {
                    path: opath.clone(),
                    source: std::io::Error::other(
                        "accel.csv and gyro.csv have different row counts",
                    ),
                });
            }
        }
    }
    w.flush().map_err(io(&opath))
}
