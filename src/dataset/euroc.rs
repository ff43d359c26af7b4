//! `euroc/imu0/data.csv`: the EuRoC MAV layout that Kalibr, OpenVINS, VINS-Mono and
//! ORB-SLAM read. Rate in rad/s and specific force in m/s^2: imubench's accelerometer
//! reading is the gravity direction in g (thesis Eq. 2.1), the opposite sign of specific
//! force, so `a = -gravity_mps2 * meas`. It needs both sensors at one rate; row k pairs
//! sample k of each, stamped with the accelerometer's time. [`pairs`] is that pairing, which
//! the ROS 2 bag ([`super::mcap`]) reuses.

use super::atomic::DestinationError;
use super::{Compression, read};
use crate::scenario::SensorKind;
use crate::sensor::Row;
use rayon::prelude::*;
use std::io::{BufRead, Read, Write};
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

type Lines = std::io::Lines<std::io::BufReader<read::SensorFile>>;

/// The stored file of sensor `kind` in `dir`: `accel.csv.zst` if it is there, else
/// `accel.csv` (a directory with both is refused when the file is opened).
pub fn stored_sensor_path(dir: &Path, kind: SensorKind) -> PathBuf {
    let zst = dir.join(Compression::Zstd.file_name(kind));
    if std::fs::symlink_metadata(&zst).is_ok() {
        zst
    } else {
        dir.join(kind.file_name())
    }
}

fn open_stored(path: &Path) -> Result<read::SensorFile, DestinationError> {
    read::open_sensor_file(path).map_err(|e| DestinationError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::other(e.message),
    })
}

/// The paired rows of `dir/accel.csv` and `dir/gyro.csv`, in order ([`pairs`]).
pub struct Pairs {
    accel: Lines,
    gyro: Lines,
    accel_path: PathBuf,
    gyro_path: PathBuf,
    gravity_mps2: f64,
    done: bool,
}

/// Opens `dir/accel.csv` and `dir/gyro.csv` (or their `.zst` forms) for pairing, their
/// headers skipped.
pub fn pairs(dir: &Path, gravity_mps2: f64) -> Result<Pairs, DestinationError> {
    let accel_path = stored_sensor_path(dir, SensorKind::Accelerometer);
    let gyro_path = stored_sensor_path(dir, SensorKind::Gyroscope);
    let open =
        |p: &Path| open_stored(p).map(|f| std::io::BufReader::with_capacity(1 << 20, f).lines());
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
        let (t_ns, acc) = fields(a).ok_or_else(|| unreadable(&self.accel_path))?;
        let (_, rate) = fields(g).ok_or_else(|| unreadable(&self.gyro_path))?;
        Ok(PairedSample {
            t_ns,
            angular_velocity_radps: rate.map(|r| r * DEG),
            specific_force_mps2: acc.map(|x| -self.gravity_mps2 * x),
        })
    }
}

const DEG: f64 = std::f64::consts::PI / 180.0;

fn unreadable(p: &Path) -> DestinationError {
    DestinationError::Io {
        path: p.to_path_buf(),
        source: std::io::Error::other("unreadable row while pairing the sensors' rows"),
    }
}

fn count_mismatch(gyro_path: &Path) -> DestinationError {
    DestinationError::Io {
        path: gyro_path.to_path_buf(),
        source: std::io::Error::other("accel.csv and gyro.csv have different row counts"),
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
            _ => Err(count_mismatch(&self.gyro_path)),
        };
        // One error ends the pairing: the rows after it would be misaligned.
        self.done = item.is_err();
        Some(item)
    }
}

/// Lines paired per block: one block is converted while the next is read.
const BLOCK_LINES: usize = 1 << 16;
/// Lines per part of a block, the unit of parallel conversion.
const PART_LINES: usize = 1 << 12;

/// A sensor file read in blocks of whole lines.
struct LineBlocks {
    reader: read::SensorFile,
    path: PathBuf,
    /// Bytes read and not yet handed out; `buf[..start]` was handed out last time.
    buf: Vec<u8>,
    start: usize,
    eof: bool,
    /// The starts of the lines of the current block (and its end), offsets in `buf`.
    line_starts: Vec<usize>,
}

impl LineBlocks {
    fn open(path: PathBuf) -> Result<Self, DestinationError> {
        Ok(LineBlocks {
            reader: open_stored(&path)?,
            path,
            buf: Vec::with_capacity(BLOCK_LINES * 200),
            start: 0,
            eof: false,
            line_starts: Vec::with_capacity(BLOCK_LINES + 1),
        })
    }

    /// Reads the next block of at most `max_lines` lines (a last line without a newline
    /// counts); its line starts are in `line_starts` (one more entry: the block's end).
    /// Returns the number of lines, 0 at the end.
    fn next_block(&mut self, max_lines: usize) -> Result<usize, DestinationError> {
        self.buf.drain(..self.start);
        self.start = 0;
        self.line_starts.clear();
        self.line_starts.push(0);
        let mut scanned = 0;
        loop {
            for nl in memchr::memchr_iter(b'\n', &self.buf[scanned..]) {
                self.line_starts.push(scanned + nl + 1);
                if self.line_starts.len() > max_lines {
                    break;
                }
            }
            if self.line_starts.len() > max_lines {
                break;
            }
            scanned = self.buf.len();
            if self.eof {
                if *self.line_starts.last().unwrap() < self.buf.len() {
                    self.line_starts.push(self.buf.len());
                }
                break;
            }
            let old = self.buf.len();
            let want = (1 << 20).max(self.buf.capacity() - old);
            self.buf.resize(old + want, 0);
            let n = self
                .reader
                .read(&mut self.buf[old..])
                .map_err(io(&self.path));
            let n = match n {
                Ok(n) => n,
                Err(e) => {
                    self.buf.truncate(old);
                    return Err(e);
                }
            };
            self.buf.truncate(old + n);
            self.eof = n == 0;
        }
        self.start = *self.line_starts.last().unwrap();
        Ok(self.line_starts.len() - 1)
    }

    /// Line `i` of the current block, without its line ending.
    fn line(&self, i: usize) -> &[u8] {
        let l = &self.buf[self.line_starts[i]..self.line_starts[i + 1]];
        let l = l.strip_suffix(b"\n").unwrap_or(l);
        l.strip_suffix(b"\r").unwrap_or(l)
    }
}

/// `t_ns` and the text of `meas_*` of one line of an imubench sensor CSV: the same rows
/// [`fields`] accepts (an integer first field, then at least 12 more fields: meas_* are
/// fields 10 to 12, between the 10th and 13th comma or the line's end).
fn field_slices(line: &[u8]) -> Option<(i64, [&[u8]; 3])> {
    let mut commas = [0usize; 13];
    let found = first_commas(line, &mut commas);
    if found < 12 {
        return None;
    }
    let end = if found == 13 { commas[12] } else { line.len() };
    let t = parse_i64(&line[..commas[0]])?;
    Some((
        t,
        [
            &line[commas[9] + 1..commas[10]],
            &line[commas[10] + 1..commas[11]],
            &line[commas[11] + 1..end],
        ],
    ))
}

/// The positions of the first (up to) 13 commas of `line`; returns how many were found.
/// Eight bytes at a time: a byte is a comma where `word ^ ",,,,,,,,"` has a zero byte,
/// found exactly (no false positives) by `!(((x & 0x7f..) + 0x7f..) | x | 0x7f..)`.
fn first_commas(line: &[u8], out: &mut [usize; 13]) -> usize {
    const LOW7: u64 = 0x7f7f_7f7f_7f7f_7f7f;
    let mut found = 0;
    let chunks = line.chunks_exact(8);
    let tail = chunks.remainder();
    for (c, chunk) in chunks.enumerate() {
        let x = u64::from_le_bytes(chunk.try_into().expect("8 bytes")) ^ 0x2c2c_2c2c_2c2c_2c2c;
        let mut zero_bytes = !(((x & LOW7).wrapping_add(LOW7)) | x | LOW7);
        while zero_bytes != 0 {
            out[found] = 8 * c + zero_bytes.trailing_zeros() as usize / 8;
            found += 1;
            if found == out.len() {
                return found;
            }
            zero_bytes &= zero_bytes - 1;
        }
    }
    let base = line.len() - tail.len();
    for (i, b) in tail.iter().enumerate() {
        if *b == b',' {
            out[found] = base + i;
            found += 1;
            if found == out.len() {
                return found;
            }
        }
    }
    found
}

/// `str::parse::<i64>` of the bytes: an optional sign, then at least one ASCII digit, no
/// overflow (accumulated toward the sign, so `i64::MIN` reads).
fn parse_i64(b: &[u8]) -> Option<i64> {
    let (negative, digits) = match b.first()? {
        b'-' => (true, &b[1..]),
        b'+' => (false, &b[1..]),
        _ => (false, b),
    };
    if digits.is_empty() {
        return None;
    }
    let mut v: i64 = 0;
    for d in digits {
        let d = d.wrapping_sub(b'0');
        if d > 9 {
            return None;
        }
        v = v.checked_mul(10)?;
        v = if negative {
            v.checked_sub(i64::from(d))?
        } else {
            v.checked_add(i64::from(d))?
        };
    }
    Some(v)
}

const CACHE_SLOTS: usize = 4096;

/// A converted value remembered by the text it was read from (at most 24 bytes).
#[derive(Clone, Copy)]
struct Slot {
    /// The scale's bits: a cache outlives one export, and the gravity may differ.
    scale: u64,
    key: [u64; 3],
    key_len: u8,
    len: u8,
    text: [u8; 24],
}

/// Converts the text of a reading to the text of its SI value, remembering the values
/// seen: a sensor's reading takes one of at most 2^bits values per axis, so most rows
/// repeat a text already converted. The bytes are those of parsing and formatting afresh.
struct ValueCache {
    /// One column per output value: gyroscope x y z, then accelerometer x y z (each
    /// column converts with one fixed scale, so the text alone is the key).
    slots: Vec<[Slot; 6]>,
    ryu: ryu::Buffer,
}

impl ValueCache {
    fn new() -> Self {
        let empty = Slot {
            scale: 0,
            key: [0; 3],
            key_len: u8::MAX,
            len: 0,
            text: [0; 24],
        };
        ValueCache {
            slots: vec![[empty; 6]; CACHE_SLOTS],
            ryu: ryu::Buffer::new(),
        }
    }

    /// Appends `,` and the text of `scale * value(field)` to `out`; `None` if the field
    /// is not a number.
    fn push(&mut self, out: &mut Vec<u8>, column: usize, field: &[u8], scale: f64) -> Option<()> {
        out.push(b',');
        if field.len() > 24 {
            let v = parse_f64(field)?;
            out.extend_from_slice(self.ryu.format(scale * v).as_bytes());
            return Some(());
        }
        let mut padded = [0u8; 24];
        padded[..field.len()].copy_from_slice(field);
        let key: [u64; 3] = std::array::from_fn(|i| {
            u64::from_le_bytes(padded[8 * i..8 * i + 8].try_into().unwrap())
        });
        // Fibonacci hashing of the three words; any hash gives the same bytes.
        let h = (key[0] ^ key[1].rotate_left(21) ^ key[2].rotate_left(42))
            .wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let slot = &mut self.slots[(h >> 52) as usize % CACHE_SLOTS][column];
        if slot.key != key || slot.key_len as usize != field.len() || slot.scale != scale.to_bits()
        {
            let v = parse_f64(field)?;
            let s = self.ryu.format(scale * v).as_bytes();
            *slot = Slot {
                scale: scale.to_bits(),
                key,
                key_len: field.len() as u8,
                len: s.len() as u8,
                text: [0; 24],
            };
            slot.text[..s.len()].copy_from_slice(s);
        }
        // A fixed 24-byte copy and a truncation: cheaper than a copy of variable length.
        let end = out.len() + slot.len as usize;
        out.extend_from_slice(&slot.text);
        out.truncate(end);
        Some(())
    }
}

fn parse_f64(field: &[u8]) -> Option<f64> {
    std::str::from_utf8(field).ok()?.parse::<f64>().ok()
}

thread_local! {
    static CACHE: std::cell::RefCell<ValueCache> = std::cell::RefCell::new(ValueCache::new());
}

/// Which file a row could not be read from.
enum Unreadable {
    Accel,
    Gyro,
}

/// Converts lines `range` of the two blocks into EuRoC rows appended to `out`.
fn convert_part(
    accel: &LineBlocks,
    gyro: &LineBlocks,
    range: std::ops::Range<usize>,
    gravity_mps2: f64,
    out: &mut Vec<u8>,
) -> Result<(), Unreadable> {
    out.clear();
    CACHE.with_borrow_mut(|cache| {
        let mut int = itoa::Buffer::new();
        for i in range {
            let (t_ns, acc) = field_slices(accel.line(i)).ok_or(Unreadable::Accel)?;
            let (_, rate) = field_slices(gyro.line(i)).ok_or(Unreadable::Gyro)?;
            out.extend_from_slice(int.format(t_ns).as_bytes());
            for (axis, f) in rate.iter().enumerate() {
                cache.push(out, axis, f, DEG).ok_or(Unreadable::Gyro)?;
            }
            // Columns 3..6 of the cache: each column converts with one fixed scale.
            for (axis, f) in acc.iter().enumerate() {
                cache
                    .push(out, 3 + axis, f, -gravity_mps2)
                    .ok_or(Unreadable::Accel)?;
            }
            out.push(b'\n');
        }
        Ok(())
    })
}

/// Writes `dir/euroc/imu0/data.csv` from `dir/accel.csv` and `dir/gyro.csv` (or their
/// `.zst` forms).
///
/// The bytes are those of [`pairs`] formatted row by row (`rate * pi/180` and
/// `-gravity * meas`, shortest round-trip floats), produced faster: the two files are
/// read in blocks of whole lines, the next block read while the current one is converted
/// in parts in parallel (rayon), and each part's values come from a cache of the texts
/// already converted. The parts are written in order, so the bytes do not depend on the
/// thread count.
pub fn write(dir: &Path, gravity_mps2: f64) -> Result<(), DestinationError> {
    let out_dir = dir.join("euroc").join("imu0");
    std::fs::create_dir_all(&out_dir).map_err(io(&out_dir))?;
    let opath = out_dir.join("data.csv");
    let mut accel = LineBlocks::open(stored_sensor_path(dir, SensorKind::Accelerometer))?;
    let mut gyro = LineBlocks::open(stored_sensor_path(dir, SensorKind::Gyroscope))?;
    let mut file = std::fs::File::create(&opath).map_err(io(&opath))?;
    file.write_all(HEADER.as_bytes())
        .and_then(|()| file.write_all(b"\n"))
        .map_err(io(&opath))?;
    // The headers: the first line of each file, skipped unread as `pairs` does.
    accel.next_block(1)?;
    gyro.next_block(1)?;
    let read_pair = |a: &mut LineBlocks, g: &mut LineBlocks| -> Result<usize, DestinationError> {
        let (na, ng) = (a.next_block(BLOCK_LINES)?, g.next_block(BLOCK_LINES)?);
        if na != ng {
            return Err(count_mismatch(&g.path));
        }
        Ok(na)
    };
    let mut n = read_pair(&mut accel, &mut gyro)?;
    let mut parts: Vec<Vec<u8>> = Vec::new();
    while n > 0 {
        let n_parts = n.div_ceil(PART_LINES);
        if parts.len() < n_parts {
            parts.resize_with(n_parts, Vec::new);
        }
        let converted: Result<(), (usize, Unreadable)> = parts[..n_parts]
            .par_iter_mut()
            .enumerate()
            .try_for_each(|(p, out)| {
                let range = p * PART_LINES..((p + 1) * PART_LINES).min(n);
                convert_part(&accel, &gyro, range, gravity_mps2, out).map_err(|e| (p, e))
            });
        if let Err((_, which)) = converted {
            return Err(unreadable(match which {
                Unreadable::Accel => &accel.path,
                Unreadable::Gyro => &gyro.path,
            }));
        }
        for text in &parts[..n_parts] {
            file.write_all(text).map_err(io(&opath))?;
        }
        n = read_pair(&mut accel, &mut gyro)?;
    }
    Ok(())
}

/// Writes `euroc/imu0/data.csv` from the rows as they are simulated, batch by batch, with
/// the bytes [`write`] makes of the sensor files: a file's reading is the shortest
/// round-trip text of `meas` (`ryu`), which parses back to the same `f64`, so the SI value
/// `meas * pi/180` (`-gravity * meas`) and its text are the same; the stamp is the
/// accelerometer row's `t_ns`. No file is read back.
pub struct EurocWriter {
    path: PathBuf,
    file: std::io::BufWriter<std::fs::File>,
    gravity_mps2: f64,
    /// One text buffer per part of a batch, kept from batch to batch.
    parts: Vec<Vec<u8>>,
    rows: u64,
}

/// A converted value remembered by the bits of the reading (a sensor's reading takes one
/// of at most 2^bits values per axis) and of the scale it was converted with.
#[derive(Clone, Copy)]
struct BitsSlot {
    key: u64,
    scale: u64,
    len: u8,
    text: [u8; 24],
}

thread_local! {
    /// Per thread: gyroscope x y z, then accelerometer x y z; slot `count % CACHE_SLOTS`.
    static BITS_CACHE: std::cell::RefCell<Vec<[BitsSlot; 6]>> = std::cell::RefCell::new(
        vec![[BitsSlot { key: 0, scale: 0, len: 0, text: [0; 24] }; 6]; CACHE_SLOTS]
    );
}

impl EurocWriter {
    /// Creates `dir/euroc/imu0/data.csv` (and its directories) and writes the header.
    pub fn create(dir: &Path, gravity_mps2: f64) -> Result<Self, DestinationError> {
        let out_dir = dir.join("euroc").join("imu0");
        std::fs::create_dir_all(&out_dir).map_err(io(&out_dir))?;
        let path = out_dir.join("data.csv");
        let mut file = std::io::BufWriter::new(std::fs::File::create(&path).map_err(io(&path))?);
        file.write_all(HEADER.as_bytes())
            .and_then(|()| file.write_all(b"\n"))
            .map_err(io(&path))?;
        Ok(EurocWriter {
            path,
            file,
            gravity_mps2,
            parts: Vec::new(),
            rows: 0,
        })
    }

    /// Appends the rows pairing `accel[k]` with `gyro[k]`: formatted in parts in parallel
    /// (rayon), written in order. `gyro_path` is named when the batches' lengths differ
    /// (as [`write`] names it when the files' row counts do).
    pub fn push_batch(
        &mut self,
        accel: &[Row],
        gyro: &[Row],
        gyro_path: &Path,
    ) -> Result<(), DestinationError> {
        if accel.len() != gyro.len() {
            return Err(count_mismatch(gyro_path));
        }
        let n_parts = accel.len().div_ceil(PART_LINES);
        if self.parts.len() < n_parts {
            self.parts.resize_with(n_parts, Vec::new);
        }
        let scales = [
            DEG,
            DEG,
            DEG,
            -self.gravity_mps2,
            -self.gravity_mps2,
            -self.gravity_mps2,
        ];
        accel
            .par_chunks(PART_LINES)
            .zip(gyro.par_chunks(PART_LINES))
            .zip(self.parts[..n_parts].par_iter_mut())
            .for_each(|((a, g), out)| {
                out.clear();
                BITS_CACHE.with_borrow_mut(|cache| {
                    let mut int = itoa::Buffer::new();
                    let mut ryu = ryu::Buffer::new();
                    for (a, g) in a.iter().zip(g) {
                        out.extend_from_slice(int.format(a.t_ns).as_bytes());
                        for column in 0..6 {
                            let (v, count) = if column < 3 {
                                (g.meas[column], g.raw[column])
                            } else {
                                (a.meas[column - 3], a.raw[column - 3])
                            };
                            let scale = scales[column];
                            let slot = &mut cache[(count as usize) % CACHE_SLOTS][column];
                            if slot.key != v.to_bits() || slot.scale != scale.to_bits() {
                                // `rate * DEG` and `-gravity * x` as `pairs` computes
                                // them (an IEEE product does not depend on the order).
                                let si = v * scale;
                                let text = ryu.format(si).as_bytes();
                                *slot = BitsSlot {
                                    key: v.to_bits(),
                                    scale: scale.to_bits(),
                                    len: text.len() as u8,
                                    text: [0; 24],
                                };
                                slot.text[..text.len()].copy_from_slice(text);
                            }
                            out.push(b',');
                            out.extend_from_slice(&slot.text[..slot.len as usize]);
                        }
                        out.push(b'\n');
                    }
                });
            });
        for text in &self.parts[..n_parts] {
            self.file.write_all(text).map_err(io(&self.path))?;
        }
        self.rows += accel.len() as u64;
        Ok(())
    }

    /// Flushes the file; returns the rows written.
    pub fn finish(mut self) -> Result<u64, DestinationError> {
        self.file.flush().map_err(io(&self.path))?;
        Ok(self.rows)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_byte_parsers_accept_what_the_str_parsers_accept() {
        // Comma positions against a plain scan, at every offset within an 8-byte word.
        for n in 0..40 {
            let line: Vec<u8> = (0..n)
                .map(|i| if i % 3 == 1 { b',' } else { b'7' })
                .collect();
            let plain: Vec<usize> = (0..n).filter(|i| line[*i] == b',').take(13).collect();
            let mut out = [0; 13];
            let k = first_commas(&line, &mut out);
            assert_eq!(&out[..k], &plain[..], "{n}");
        }
        for t in [
            "0",
            "17",
            "-5",
            "+5",
            "007",
            "",
            "-",
            "+",
            "1a",
            " 1",
            "9223372036854775807",
            "9223372036854775808",
            "-9223372036854775808",
            "-9223372036854775809",
            "1.0",
        ] {
            assert_eq!(parse_i64(t.as_bytes()), t.parse::<i64>().ok(), "{t:?}");
        }
        let rows = [
            "5,0,0,0,0,0,1,0,0,1,0.5,-0.25,1e-3,1,2,3",
            "5,0,0,0,0,0,1,0,0,1,0.5,-0.25,1e-3",
            "5,0,0,0,0,0,1,0,0,1,0.5,-0.25",
            "5,0,0,0,0,0,1,0,0,1,,,",
            "5,0,0,0,0,0,1,0,0,1,0.125,-0.000244140625,1.0000000000000002,1,2,3,4,5",
            "123456789,0,0.5,-0.25,1,0,1,0.1,0.2,0.3,0.4,0.5,0.6",
            ",,,,,,,,,,,,,,,,",
            "x,0,0,0,0,0,1,0,0,1,1,2,3",
            "",
        ];
        for r in rows {
            let by_str = fields(r);
            let by_bytes = field_slices(r.as_bytes()).and_then(|(t, m)| {
                let v = m.map(parse_f64);
                Some((t, [v[0]?, v[1]?, v[2]?]))
            });
            assert_eq!(by_bytes, by_str, "{r:?}");
        }
    }
}
