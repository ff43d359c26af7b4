//! The sensor CSV files (`accel.csv`, `gyro.csv`): one row per sample, floats in their
//! shortest round-trip form (ryu), so a reader gets back bit-identical values.
//!
//! Formatting floats is most of the cost of writing a dataset, and most values repeat:
//! the pose columns are constant in a segment, `true_*` is constant in a hold, and
//! `meas_*` takes one of at most 2^bits values. [`RowWriter`] therefore keeps the text of
//! the last pose and truth and a small direct-mapped cache of measured values per axis;
//! the bytes are exactly those of formatting every value afresh.

use crate::sensor::Row;

/// The header, exactly as the dataset contract states it.
pub const HEADER: &str = "t_ns,segment,phi_deg,psi_deg,theta_deg,rate_dps,used,true_x,true_y,true_z,meas_x,meas_y,meas_z,raw_x,raw_y,raw_z";

const CACHE_SLOTS: usize = 4096;

/// One cached formatted value: the key it was formatted from and its text.
#[derive(Clone, Copy)]
struct Slot {
    key: i64,
    len: u8,
    text: [u8; 24],
}

impl Slot {
    const EMPTY: Slot = Slot {
        key: i64::MIN,
        len: 0,
        text: [0; 24],
    };
}

/// Formats rows, remembering the text of values that repeat.
pub struct RowWriter {
    ryu: ryu::Buffer,
    pose_key: Option<[u64; 5]>,
    pose_text: Vec<u8>,
    true_key: Option<[u64; 3]>,
    true_text: Vec<u8>,
    meas: Vec<[Slot; 3]>,
}

impl Default for RowWriter {
    fn default() -> Self {
        RowWriter {
            ryu: ryu::Buffer::new(),
            pose_key: None,
            pose_text: Vec::with_capacity(64),
            true_key: None,
            true_text: Vec::with_capacity(72),
            meas: vec![[Slot::EMPTY; 3]; CACHE_SLOTS],
        }
    }
}

fn push_int(out: &mut Vec<u8>, v: i64) {
    out.extend_from_slice(itoa::Buffer::new().format(v).as_bytes());
}

impl RowWriter {
    /// Appends one row (with its newline) to `out`.
    pub fn push(&mut self, out: &mut Vec<u8>, row: &Row) {
        push_int(out, row.t_ns);
        out.push(b',');
        let pose = [
            row.segment,
            row.phi_deg.to_bits(),
            row.psi_deg.to_bits(),
            row.theta_deg.to_bits(),
            row.rate_dps.to_bits(),
        ];
        if self.pose_key != Some(pose) {
            self.pose_text.clear();
            push_int(&mut self.pose_text, row.segment as i64);
            for v in [row.phi_deg, row.psi_deg, row.theta_deg, row.rate_dps] {
                self.pose_text.push(b',');
                self.pose_text
                    .extend_from_slice(self.ryu.format(v).as_bytes());
            }
            self.pose_key = Some(pose);
        }
        out.extend_from_slice(&self.pose_text);
        out.extend_from_slice(if row.used { b",1" } else { b",0" });
        let truth = row.true_a.map(f64::to_bits);
        if self.true_key != Some(truth) {
            self.true_text.clear();
            for v in row.true_a {
                self.true_text.push(b',');
                self.true_text
                    .extend_from_slice(self.ryu.format(v).as_bytes());
            }
            self.true_key = Some(truth);
        }
        out.extend_from_slice(&self.true_text);
        for axis in 0..3 {
            // meas is raw * lsb, a function of the count for a given converter; the key
            // is the value's bits, so a cache hit is the same value, whatever the converter.
            let v = row.meas[axis];
            let key = v.to_bits() as i64;
            let slot = &mut self.meas[(row.raw[axis] as usize) % CACHE_SLOTS][axis];
            if slot.key != key {
                let s = self.ryu.format(v).as_bytes();
                slot.key = key;
                slot.len = s.len() as u8;
                slot.text[..s.len()].copy_from_slice(s);
            }
            out.push(b',');
            out.extend_from_slice(&slot.text[..slot.len as usize]);
        }
        for v in row.raw {
            out.push(b',');
            push_int(out, v);
        }
        out.push(b'\n');
    }
}

/// Appends one row (with its newline) to `out`, formatting every value afresh (the
/// reference [`RowWriter`] must agree with).
pub fn push_row(out: &mut Vec<u8>, row: &Row) {
    let mut buf = ryu::Buffer::new();
    push_int(out, row.t_ns);
    out.push(b',');
    push_int(out, row.segment as i64);
    for v in [row.phi_deg, row.psi_deg, row.theta_deg, row.rate_dps] {
        out.push(b',');
        out.extend_from_slice(buf.format(v).as_bytes());
    }
    out.extend_from_slice(if row.used { b",1" } else { b",0" });
    for v in row.true_a.iter().chain(row.meas.iter()) {
        out.push(b',');
        out.extend_from_slice(buf.format(*v).as_bytes());
    }
    for v in row.raw {
        out.push(b',');
        push_int(out, v);
    }
    out.push(b'\n');
}

/// Appends one row of an imported recording (with its newline) to `out`: segment 0 at a
/// pose of zeros (no pose is commanded), used, `true_*` and `raw_*` empty (unknown: the
/// reader accepts exactly three empty fields for each, docs/dataset.md), `meas_*` in
/// shortest round-trip form.
pub fn push_recording_row(out: &mut Vec<u8>, buf: &mut ryu::Buffer, t_ns: i64, meas: [f64; 3]) {
    push_int(out, t_ns);
    out.extend_from_slice(b",0,0,0,0,0,1,,,");
    for v in meas {
        out.push(b',');
        out.extend_from_slice(buf.format(v).as_bytes());
    }
    out.extend_from_slice(b",,,\n");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cached_writer_gives_the_bytes_of_the_plain_one() {
        let mut w = RowWriter::default();
        let (mut a, mut b) = (Vec::new(), Vec::new());
        // Repeats, changes, negative counts, counts that collide in the cache (k and k + 4096).
        for k in 0..20_000i64 {
            let raw = [k % 7 - 3, (k * 4096) % 50_000 - 25_000, -(k % 5000)];
            let row = Row {
                t_ns: k * 17_857_143,
                segment: (k / 56) as u64,
                phi_deg: -80.0 + (k / 560) as f64 * 10.0,
                psi_deg: 0.0,
                theta_deg: 1.0 / 3.0 + (k / 56) as f64,
                rate_dps: 0.0,
                used: k % 3 == 0,
                true_a: [(k / 112) as f64 * 0.1, -0.0, 1e-300],
                meas: raw.map(|c| c as f64 * (4.0 / 4096.0)),
                raw,
            };
            w.push(&mut a, &row);
            push_row(&mut b, &row);
        }
        assert_eq!(a, b);
    }
}
