//! The sensor CSV files (`accel.csv`, `gyro.csv`): one row per sample, floats in their
//! shortest round-trip form (ryu), so a reader gets back bit-identical values.

use crate::generate::Row;

/// The header, exactly as the dataset contract states it.
pub const HEADER: &str = "t_ns,segment,phi_deg,psi_deg,theta_deg,rate_dps,used,true_x,true_y,true_z,meas_x,meas_y,meas_z,raw_x,raw_y,raw_z";

fn push_f64(out: &mut Vec<u8>, buf: &mut ryu::Buffer, v: f64) {
    out.extend_from_slice(buf.format(v).as_bytes());
}

fn push_int(out: &mut Vec<u8>, v: i64) {
    use std::io::Write;
    let _ = write!(out, "{v}");
}

/// Appends one row (with its newline) to `out`.
pub fn push_row(out: &mut Vec<u8>, row: &Row) {
    let mut buf = ryu::Buffer::new();
    push_int(out, row.t_ns);
    out.push(b',');
    push_int(out, row.segment as i64);
    for v in [row.phi_deg, row.psi_deg, row.theta_deg, row.rate_dps] {
        out.push(b',');
        push_f64(out, &mut buf, v);
    }
    out.extend_from_slice(if row.used { b",1" } else { b",0" });
    for v in row.true_a.iter().chain(row.meas.iter()) {
        out.push(b',');
        push_f64(out, &mut buf, *v);
    }
    for v in row.raw {
        out.push(b',');
        push_int(out, v);
    }
    out.push(b'\n');
}
