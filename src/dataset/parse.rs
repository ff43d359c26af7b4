//! Parsing sensor CSV rows from bytes, for the reader ([`super::read`]): blocks of whole
//! lines are cut into chunks, each chunk parsed on its own (in parallel), and the parsed
//! rows fed to the per-segment reduction in file order.
//!
//! The field parsers give exactly what `str::parse` gives, value and acceptance: each has a
//! fast path for the plain form the writer emits, proven exact, and hands anything else to
//! the standard library.

use super::csv::HEADER;

/// Number of comma-separated fields of a row.
pub const FIELDS: usize = 16;

/// The column names, in order (the header's).
pub fn column_names() -> [&'static str; FIELDS] {
    let mut names = [""; FIELDS];
    for (slot, name) in names.iter_mut().zip(HEADER.split(',')) {
        *slot = name;
    }
    names
}

/// 10^k for k = 0..=22: every one is exactly representable as an f64 (5^22 < 2^53).
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// `s` parsed as `str::parse::<f64>` would parse it (`None` where it refuses).
///
/// Fast path (Clinger 1990): `[-]digits[.digits][e[+-]digits]` with a decimal mantissa
/// `m <= 2^53` and a net power of ten `|p| <= 22`. Then `m` and `10^|p|` are both exact
/// f64s and one IEEE multiplication or division rounds `m * 10^p` correctly, which is
/// the value the (correctly rounding) standard parser returns. Everything else (more
/// digits, `+`, `inf`, `nan`, malformed text) goes to the standard parser.
#[inline]
pub fn parse_f64(s: &[u8]) -> Option<f64> {
    fast_f64(s).or_else(|| std_parse::<f64>(s))
}

#[inline]
fn fast_f64(s: &[u8]) -> Option<f64> {
    fast_f64_prefix(s).and_then(|(v, len)| (len == s.len()).then_some(v))
}

/// The fast path on the longest prefix of `s` in its form: the value and the prefix's
/// length. The caller checks what follows (the value is right only if the field ends there).
#[inline]
fn fast_f64_prefix(s: &[u8]) -> Option<(f64, usize)> {
    let (negative, digits) = match s.first() {
        Some(b'-') => (true, &s[1..]),
        _ => (false, s),
    };
    let mut mantissa: u64 = 0;
    let mut n_digits = 0usize;
    let mut frac_digits = 0i32;
    let mut i = 0;
    while i < digits.len() && digits[i].is_ascii_digit() {
        mantissa = mantissa * 10 + (digits[i] - b'0') as u64;
        n_digits += 1;
        i += 1;
        if n_digits > 19 {
            return None; // could overflow u64
        }
    }
    if i < digits.len() && digits[i] == b'.' {
        i += 1;
        while i < digits.len() && digits[i].is_ascii_digit() {
            mantissa = mantissa * 10 + (digits[i] - b'0') as u64;
            n_digits += 1;
            frac_digits += 1;
            i += 1;
            if n_digits > 19 {
                return None;
            }
        }
    }
    if n_digits == 0 {
        return None; // "", "-", ".", "e5": the standard parser decides
    }
    let mut power = -frac_digits;
    if i < digits.len() && (digits[i] == b'e' || digits[i] == b'E') {
        i += 1;
        let exp_negative = match digits.get(i) {
            Some(b'-') => {
                i += 1;
                true
            }
            Some(b'+') => {
                i += 1;
                false
            }
            _ => false,
        };
        let start = i;
        let mut exp: i32 = 0;
        while i < digits.len() && digits[i].is_ascii_digit() {
            exp = exp * 10 + (digits[i] - b'0') as i32;
            i += 1;
            if i - start > 4 {
                return None; // far outside the fast range (and no overflow)
            }
        }
        if i == start {
            return None;
        }
        power += if exp_negative { -exp } else { exp };
    }
    if mantissa > 1 << 53 || !(-22..=22).contains(&power) {
        return None;
    }
    let m = mantissa as f64;
    let v = if power >= 0 {
        m * POW10[power as usize]
    } else {
        m / POW10[(-power) as usize]
    };
    Some((if negative { -v } else { v }, i + negative as usize))
}

/// `s` parsed as `str::parse::<i64>` would parse it.
///
/// Fast path: `[-]d{1,18}` cannot overflow (10^18 - 1 < 2^63) and is accumulated
/// exactly; everything else (`+`, 19 digits and more, malformed text) goes to the
/// standard parser.
#[inline]
pub fn parse_i64(s: &[u8]) -> Option<i64> {
    let (negative, digits) = match s.first() {
        Some(b'-') => (true, &s[1..]),
        _ => (false, s),
    };
    if (1..=18).contains(&digits.len()) && digits.iter().all(u8::is_ascii_digit) {
        let v = digits
            .iter()
            .fold(0i64, |acc, &d| acc * 10 + (d - b'0') as i64);
        return Some(if negative { -v } else { v });
    }
    std_parse::<i64>(s)
}

fn std_parse<T: std::str::FromStr>(s: &[u8]) -> Option<T> {
    std::str::from_utf8(s).ok()?.parse().ok()
}

/// One data row, parsed and checked on its own (the checks against the previous row are
/// the reader's).
#[derive(Debug, Clone, Copy, Default)]
pub struct ParsedRow {
    /// `t_ns`.
    pub t_ns: i64,
    /// `segment` (checked non-negative).
    pub segment: u64,
    /// `phi_deg, psi_deg, theta_deg, rate_dps`.
    pub pose: [f64; 4],
    /// `used`.
    pub used: bool,
    /// `true_*`.
    pub true_xyz: [f64; 3],
    /// `meas_*`.
    pub meas_xyz: [f64; 3],
}

/// Where, among the checks of one line, a line's own fault falls: the reader makes the
/// checks against the previous row that come before it, in the order of the row's
/// columns, so the first fault in the file is the one reported.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultStage {
    /// Before `t_ns` is compared with the previous row's (a line fault, or `t_ns` itself).
    BeforeStampOrder,
    /// After the time-stamp order check, before the segment order and pose checks
    /// (`segment`, or a pose column).
    BeforeSegmentOrder,
    /// After those, before the segment cap (`used`, `true_*`, `meas_*`, `raw_*`).
    BeforeSegmentCap,
}

/// The first line of a chunk that cannot be a row: what is wrong, and the fields read
/// before the fault (for the order checks that precede it).
#[derive(Debug, Clone)]
pub struct LineFault {
    /// Where the fault falls among the checks.
    pub stage: FaultStage,
    /// `t_ns`, when the stage is past it.
    pub t_ns: i64,
    /// `segment`, when the stage is past the pose columns.
    pub segment: u64,
    /// The pose columns, when the stage is past them.
    pub pose: [f64; 4],
    /// The message (without file and line).
    pub message: String,
}

/// A chunk of whole lines, parsed: its rows up to the first faulty line, and that fault.
#[derive(Debug, Default)]
pub struct ParsedChunk {
    /// The rows before the first fault, in order.
    pub rows: Vec<ParsedRow>,
    /// The first faulty line (its index in the chunk is `rows.len()`).
    pub fault: Option<LineFault>,
}

/// The bytes of one line before its terminator: `content` with a `\n` after it when
/// `terminated`.
pub struct Line<'a> {
    /// The line without its `\n`.
    pub content: &'a [u8],
    /// True if a `\n` ended it (false only for a last line at the end of the file).
    pub terminated: bool,
}

/// Checks what every line must be before it is split (the length cap, UTF-8) and strips
/// its terminator and trailing `\r`s, as `read_until` + `trim_end_matches` did.
///
/// # Errors
/// The message, for a line too long or not UTF-8.
#[inline]
pub fn line_text<'a>(line: &Line<'a>, max_line_bytes: usize) -> Result<&'a str, String> {
    let n = line.content.len() + line.terminated as usize;
    if n > max_line_bytes {
        return Err(format!(
            "line longer than {max_line_bytes} bytes: not a sensor row"
        ));
    }
    let text = std::str::from_utf8(line.content).map_err(|_| "not UTF-8 text".to_string())?;
    Ok(text.trim_end_matches(['\n', '\r']))
}

/// The values of the previous row of the chunk, by the bytes they were parsed from:
/// the pose and truth repeat row after row, and equal bytes parse to equal values.
#[derive(Default)]
struct FieldMemo<'a> {
    pose: [(&'a [u8], f64); 4],
    true_xyz: [(&'a [u8], f64); 3],
}

/// Parses the lines of `chunk` (whole lines, the last one unterminated only at the end of
/// the file) into `out`, stopping at the first faulty line.
///
/// Each line is first tried by [`fast_line`], one pass that accepts only the plain form
/// the writer emits; any other line (a fault, or an unusual but valid form) is taken by
/// [`parse_line`], which checks it column by column and says what is wrong.
pub fn parse_chunk(chunk: &[u8], max_line_bytes: usize, out: &mut ParsedChunk) {
    out.rows.clear();
    out.fault = None;
    let names = column_names();
    let mut memo = FieldMemo::default();
    let mut readings = ReadingCache::new();
    let mut rest = chunk;
    while !rest.is_empty() {
        if let Some((row, len)) = fast_line(rest, max_line_bytes, &mut memo, &mut readings) {
            out.rows.push(row);
            rest = &rest[len..];
            continue;
        }
        let (line, next) = match memchr::memchr(b'\n', rest) {
            Some(i) => (
                Line {
                    content: &rest[..i],
                    terminated: true,
                },
                &rest[i + 1..],
            ),
            None => (
                Line {
                    content: rest,
                    terminated: false,
                },
                &rest[rest.len()..],
            ),
        };
        rest = next;
        match parse_line(&line, max_line_bytes, &names, &mut memo) {
            Ok(row) => out.rows.push(row),
            Err(fault) => {
                out.fault = Some(fault);
                return;
            }
        }
    }
}

/// The plain form of a row, in one pass: `[-]digits` integers, decimal floats whose
/// values are finite, `used` 0 or 1, 16 fields, `\n` or the end of the data after the
/// last. Such a line is ASCII (so UTF-8) and [`parse_line`] would accept it with the same
/// values (each float by [`parse_f64`]); `None` for anything else. Returns the row and
/// the bytes it took, its `\n` included.
#[inline]
fn fast_line<'a>(
    line: &'a [u8],
    max_line_bytes: usize,
    memo: &mut FieldMemo<'a>,
    readings: &mut ReadingCache,
) -> Option<(ParsedRow, usize)> {
    let mut p = 0usize;
    let t_ns = int_field(line, &mut p)?;
    expect(line, &mut p, b',')?;
    let segment = int_field(line, &mut p)?;
    expect(line, &mut p, b',')?;
    if segment < 0 {
        return None;
    }
    let mut pose = [0.0; 4];
    for (k, v) in pose.iter_mut().enumerate() {
        *v = memo_field(line, &mut p, &mut memo.pose[k])?;
        expect(line, &mut p, b',')?;
    }
    let used = match line.get(p..p + 2)? {
        b"1," => true,
        b"0," => false,
        _ => return None,
    };
    p += 2;
    let mut true_xyz = [0.0; 3];
    for (k, v) in true_xyz.iter_mut().enumerate() {
        *v = memo_field(line, &mut p, &mut memo.true_xyz[k])?;
        expect(line, &mut p, b',')?;
    }
    let mut meas_xyz = [0.0; 3];
    for (k, v) in meas_xyz.iter_mut().enumerate() {
        *v = readings.field(k, line, &mut p)?;
        expect(line, &mut p, b',')?;
    }
    for k in 0..3 {
        int_field(line, &mut p)?;
        if k < 2 {
            expect(line, &mut p, b',')?;
        }
    }
    // The line ends here: `\n`, or the end of the data (then with no terminator).
    let (content, taken) = match line.get(p) {
        Some(b'\n') => (p + 1, p + 1),
        None => (p, p),
        Some(_) => return None,
    };
    if content > max_line_bytes {
        return None;
    }
    Some((
        ParsedRow {
            t_ns,
            segment: segment as u64,
            pose,
            used,
            true_xyz,
            meas_xyz,
        },
        taken,
    ))
}

#[inline]
fn expect(line: &[u8], p: &mut usize, byte: u8) -> Option<()> {
    (line.get(*p) == Some(&byte)).then(|| *p += 1)
}

/// `[-]d{1,18}` at `p` (exact, no overflow), ending before a byte that is not a digit.
#[inline]
fn int_field(line: &[u8], p: &mut usize) -> Option<i64> {
    let negative = line.get(*p) == Some(&b'-');
    let start = *p + negative as usize;
    let mut i = start;
    let mut v: i64 = 0;
    while let Some(&d) = line.get(i) {
        if !d.is_ascii_digit() || i - start == 18 {
            break;
        }
        v = v * 10 + (d - b'0') as i64;
        i += 1;
    }
    if i == start || line.get(i).is_some_and(u8::is_ascii_digit) {
        return None;
    }
    *p = i;
    Some(if negative { -v } else { v })
}

/// A finite float at `p`, up to the next `,` or `\n`, by [`parse_f64`].
#[inline]
fn float_field(line: &[u8], p: &mut usize) -> Option<f64> {
    let rest = &line[*p..];
    // One pass where the field is in the fast form and ends where the form does.
    if let Some((v, len)) = fast_f64_prefix(rest)
        && matches!(rest.get(len), Some(b',' | b'\n'))
    {
        *p += len;
        return Some(v);
    }
    let len = memchr::memchr2(b',', b'\n', rest).unwrap_or(rest.len());
    let v = parse_f64(&rest[..len]).filter(|v| v.is_finite())?;
    *p += len;
    Some(v)
}

/// As [`float_field`], reusing the previous row's value where the bytes are the same.
#[inline]
fn memo_field<'a>(line: &'a [u8], p: &mut usize, memo: &mut (&'a [u8], f64)) -> Option<f64> {
    let (bytes, value) = *memo;
    let rest = &line[*p..];
    if !bytes.is_empty() && rest.starts_with(bytes) && rest.get(bytes.len()) == Some(&b',') {
        *p += bytes.len();
        return Some(value);
    }
    let start = *p;
    let v = float_field(line, p)?;
    *memo = (&line[start..*p], v);
    Some(v)
}

/// Slots per axis of [`ReadingCache`]: a quantized reading takes a few tens to a few
/// hundred distinct texts per axis in a record at rest (the noise spans some LSB), so 256
/// slots (of 40 bytes: 10 kB an axis, 30 kB in all, in L1/L2) hold most of them.
const READING_SLOTS: usize = 256;

/// Longest field the cache keys (three 8-byte words); longer ones are parsed each time.
const READING_KEY_BYTES: usize = 24;

/// A reading's value remembered by its exact text (bytes and length).
#[derive(Clone, Copy)]
struct ReadingSlot {
    key: [u64; 3],
    /// The text's length; `u8::MAX` in an empty slot (no text is that long here).
    len: u8,
    value: f64,
}

const _: () = assert!(
    std::mem::size_of::<ReadingSlot>() == 40,
    "READING_SLOTS' doc"
);

/// The measured readings' values by their text, per axis: a sensor's reading is one of
/// its 2^bits quantization levels, so the same texts come back row after row, and a text
/// found in the cache skips the digit-by-digit parse. A slot holds only what
/// [`float_field`] returned for exactly that text (a pure function of the bytes), so the
/// values are those of parsing afresh, whatever was cached before or evicted.
struct ReadingCache {
    slots: Vec<[ReadingSlot; 3]>,
}

impl ReadingCache {
    fn new() -> Self {
        let empty = ReadingSlot {
            key: [0; 3],
            len: u8::MAX,
            value: 0.0,
        };
        ReadingCache {
            slots: vec![[empty; 3]; READING_SLOTS],
        }
    }

    /// As [`float_field`] at `p` (axis `axis`'s column): the same value and advance.
    #[inline]
    fn field(&mut self, axis: usize, line: &[u8], p: &mut usize) -> Option<f64> {
        let rest = &line[*p..];
        let Some(window) = rest.get(..READING_KEY_BYTES) else {
            return float_field(line, p); // the chunk's last bytes
        };
        let words: [u64; 3] = std::array::from_fn(|i| {
            u64::from_le_bytes(window[8 * i..8 * i + 8].try_into().expect("8 bytes"))
        });
        // The field ends at the first `,` or `\n` (as in float_field); its bytes, zero
        // padded, and its length are the key.
        let Some(len) = first_delimiter(&words) else {
            return float_field(line, p); // longer than a key
        };
        if len == 0 {
            return float_field(line, p); // an empty field: float_field says no
        }
        let masked = |i: usize| {
            let kept = len.saturating_sub(8 * i).min(8);
            match kept {
                0 => 0,
                8 => words[i],
                k => words[i] & ((1u64 << (8 * k)) - 1),
            }
        };
        let (k0, k1, k2) = (masked(0), masked(1), masked(2));
        // Fibonacci hashing of the three words; any hash gives the same values.
        let h = (k0 ^ k1.rotate_left(21) ^ k2.rotate_left(42)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let slot = &mut self.slots[(h >> 56) as usize % READING_SLOTS][axis];
        // Word by word, in registers (one 16-byte compare of the words just stored on the
        // stack stalls on store forwarding).
        let differs = (slot.key[0] ^ k0) | (slot.key[1] ^ k1) | (slot.key[2] ^ k2);
        if slot.len as usize == len && differs == 0 {
            *p += len;
            return Some(slot.value);
        }
        let start = *p;
        let value = float_field(line, p)?;
        debug_assert_eq!(*p - start, len, "float_field stops at the first , or \\n");
        *slot = ReadingSlot {
            key: [k0, k1, k2],
            len: len as u8,
            value,
        };
        Some(value)
    }
}

/// The index of the first `,` or `\n` in the 24 bytes of `words` (little-endian), if any.
/// Per word, a byte equal to the delimiter becomes zero after the xor, and
/// `(x - 0x01..) & !x & 0x80..` flags the lowest zero byte exactly (a borrow only
/// reaches bytes above a zero, so the lowest flag is a true one).
#[inline]
fn first_delimiter(words: &[u64; 3]) -> Option<usize> {
    const ONES: u64 = 0x0101_0101_0101_0101;
    const HIGHS: u64 = 0x8080_8080_8080_8080;
    let zero_bytes = |x: u64| x.wrapping_sub(ONES) & !x & HIGHS;
    for (i, &w) in words.iter().enumerate() {
        let flags = zero_bytes(w ^ (ONES * b',' as u64)) | zero_bytes(w ^ (ONES * b'\n' as u64));
        if flags != 0 {
            return Some(8 * i + (flags.trailing_zeros() / 8) as usize);
        }
    }
    None
}

/// One line into a row, checking each column in order.
#[inline]
fn parse_line<'a>(
    line: &Line<'a>,
    max_line_bytes: usize,
    names: &[&str; FIELDS],
    memo: &mut FieldMemo<'a>,
) -> Result<ParsedRow, LineFault> {
    let mut row = ParsedRow::default();
    let mut stage = FaultStage::BeforeStampOrder;
    let fault = |stage, row: &ParsedRow, message: String| LineFault {
        stage,
        t_ns: row.t_ns,
        segment: row.segment,
        pose: row.pose,
        message,
    };
    let text = line_text(line, max_line_bytes).map_err(|m| fault(stage, &row, m))?;
    if text.is_empty() {
        return Err(fault(stage, &row, "empty line".into()));
    }
    let bytes = text.as_bytes();
    let mut fields: [&'a [u8]; FIELDS] = [&[]; FIELDS];
    let mut count = 0usize;
    let mut start = 0usize;
    for i in memchr::memchr_iter(b',', bytes) {
        if count < FIELDS {
            fields[count] = &line.content[start..i];
        }
        count += 1;
        start = i + 1;
    }
    if count < FIELDS {
        fields[count] = &line.content[start..bytes.len()];
    }
    count += 1;
    if count != FIELDS {
        return Err(fault(
            stage,
            &row,
            format!("{count} fields, expected {FIELDS}"),
        ));
    }
    // `line.content` is UTF-8 (checked), so every field, cut at an ASCII comma, is too.
    let as_str = |f: &[u8]| String::from_utf8_lossy(f).into_owned();
    let int = |i: usize, fields: &[&[u8]; FIELDS]| {
        parse_i64(fields[i]).ok_or_else(|| {
            format!(
                "column {}: {:?} is not an integer",
                names[i],
                as_str(fields[i])
            )
        })
    };
    let num = |i: usize, fields: &[&[u8]; FIELDS]| -> Result<f64, String> {
        let v = parse_f64(fields[i]).ok_or_else(|| {
            format!(
                "column {}: {:?} is not a number",
                names[i],
                as_str(fields[i])
            )
        })?;
        if v.is_finite() {
            Ok(v)
        } else {
            // The text as written: `1e400` reads as inf, which the user did not write.
            Err(format!(
                "column {}: {:?} is not finite",
                names[i],
                as_str(fields[i])
            ))
        }
    };
    row.t_ns = int(0, &fields).map_err(|m| fault(stage, &row, m))?;
    stage = FaultStage::BeforeSegmentOrder;
    let segment = int(1, &fields).map_err(|m| fault(stage, &row, m))?;
    if segment < 0 {
        return Err(fault(
            stage,
            &row,
            format!("column segment: {segment} is negative"),
        ));
    }
    let segment = segment as u64;
    for k in 0..4 {
        let (bytes, value) = memo.pose[k];
        row.pose[k] = if bytes == fields[2 + k] && !bytes.is_empty() {
            value
        } else {
            let v = num(2 + k, &fields).map_err(|m| fault(stage, &row, m))?;
            memo.pose[k] = (fields[2 + k], v);
            v
        };
    }
    row.segment = segment;
    stage = FaultStage::BeforeSegmentCap;
    row.used = match fields[6] {
        b"1" => true,
        b"0" => false,
        other => {
            return Err(fault(
                stage,
                &row,
                format!("column used: {:?} must be 0 or 1", as_str(other)),
            ));
        }
    };
    // `true_*` and `raw_*`: three values each, or all three empty where a recording does
    // not know them (an imported recording, docs/dataset.md); unknown truth reads as NaN.
    let all_empty = |r: std::ops::Range<usize>| fields[r].iter().all(|f| f.is_empty());
    let partly_empty = |i: usize, group: &str| {
        format!(
            "column {}: empty while another {group}_* column is not: all three or none",
            names[i]
        )
    };
    if all_empty(7..10) {
        row.true_xyz = [f64::NAN; 3];
    } else {
        for k in 0..3 {
            let (bytes, value) = memo.true_xyz[k];
            row.true_xyz[k] = if bytes == fields[7 + k] && !bytes.is_empty() {
                value
            } else if fields[7 + k].is_empty() {
                return Err(fault(stage, &row, partly_empty(7 + k, "true")));
            } else {
                let v = num(7 + k, &fields).map_err(|m| fault(stage, &row, m))?;
                memo.true_xyz[k] = (fields[7 + k], v);
                v
            };
        }
    }
    for k in 0..3 {
        row.meas_xyz[k] = num(10 + k, &fields).map_err(|m| fault(stage, &row, m))?;
    }
    if !all_empty(13..16) {
        for i in 13..16 {
            if fields[i].is_empty() {
                return Err(fault(stage, &row, partly_empty(i, "raw")));
            }
            int(i, &fields).map_err(|m| fault(stage, &row, m))?;
        }
    }
    Ok(row)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn std_f64(s: &str) -> Option<u64> {
        s.parse::<f64>().ok().map(f64::to_bits)
    }

    fn same_f64(s: &str) {
        assert_eq!(
            parse_f64(s.as_bytes()).map(f64::to_bits),
            std_f64(s),
            "{s:?}"
        );
    }

    #[test]
    fn float_edge_cases_match_the_standard_parser() {
        for s in [
            "",
            "-",
            ".",
            "-.",
            "+",
            "e5",
            "1e",
            "1e+",
            "1e-",
            "1.",
            ".5",
            "-.5",
            "+1.5",
            "0",
            "-0",
            "-0.0",
            "0.0",
            "00012.50",
            "1e22",
            "1e23",
            "9007199254740992",
            "9007199254740993",
            "9007199254740992e22",
            "1e-22",
            "1e-23",
            "0.1",
            "inf",
            "-inf",
            "Infinity",
            "NaN",
            "nan",
            "1e400",
            "-1e400",
            "1e-400",
            "1,5",
            " 1",
            "1 ",
            "1..2",
            "1e5.5",
            "0x10",
            "1_0",
            "1E5",
            "1e0005",
            "1e00005",
            "12345678901234567890",
            "1234567890123456789",
            "0.0000000000000000000001",
            "5e-324",
            "1.7976931348623157e308",
        ] {
            same_f64(s);
        }
    }

    /// A value too large for f64 is named as written, not as the inf it reads as (nor a
    /// NaN as `NaN`); the column is named too. Power: the valid row parses.
    #[test]
    fn a_non_finite_reading_is_named_as_written() {
        let row = |meas_x: &str| {
            format!(
                "0,0,-80.0,0.0,-170.0,0.0,0,-0.3,-0.03,0.94,{meas_x},-0.61,-0.09,-810,-625,-102\n"
            )
        };
        let mut out = ParsedChunk::default();
        parse_chunk(row("-0.791015625").as_bytes(), 1 << 10, &mut out);
        assert!(out.fault.is_none() && out.rows.len() == 1);
        for text in ["1e400", "-1E999", "nan", "+inf", "Infinity"] {
            parse_chunk(row(text).as_bytes(), 1 << 10, &mut out);
            let fault = out.fault.as_ref().expect(text);
            assert_eq!(
                fault.message,
                format!("column meas_x: {text:?} is not finite"),
                "{text}"
            );
        }
    }

    #[test]
    fn integer_edge_cases_match_the_standard_parser() {
        for s in [
            "",
            "-",
            "+",
            "+5",
            "-5",
            "0",
            "-0",
            "007",
            "9223372036854775807",
            "9223372036854775808",
            "-9223372036854775808",
            "-9223372036854775809",
            "999999999999999999",
            "1000000000000000000",
            "1.0",
            "1e3",
            " 1",
            "١",
        ] {
            assert_eq!(parse_i64(s.as_bytes()), s.parse::<i64>().ok(), "{s:?}");
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(20_000))]

        /// Every f64 the writer (ryu) can emit reads back to the same bits.
        #[test]
        fn every_ryu_output_round_trips(bits in any::<u64>()) {
            let v = f64::from_bits(bits);
            prop_assume!(v.is_finite());
            let mut buf = ryu::Buffer::new();
            let s = buf.format_finite(v);
            prop_assert_eq!(parse_f64(s.as_bytes()).map(f64::to_bits), Some(bits), "{}", s);
        }

        /// Quantised readings (a count times a power-of-two or decimal step), the values
        /// the writer emits most, round trip too.
        #[test]
        fn quantised_values_round_trip(count in -40_000i64..40_000, step in prop::sample::select(vec![
            2f64.powi(-11), 2f64.powi(-13), 0.06103515625, 0.001, 9.80665e-3, 1.0 / 3.0,
        ])) {
            let v = count as f64 * step;
            let mut buf = ryu::Buffer::new();
            let s = buf.format_finite(v);
            prop_assert_eq!(parse_f64(s.as_bytes()).map(f64::to_bits), Some(v.to_bits()), "{}", s);
        }

        /// Any short decimal text: same acceptance and value as the standard parser.
        #[test]
        fn decimal_text_matches_the_standard_parser(s in "[-+]?[0-9]{0,20}(\\.[0-9]{0,20})?([eE][-+]?[0-9]{0,5})?") {
            prop_assert_eq!(parse_f64(s.as_bytes()).map(f64::to_bits), std_f64(&s), "{}", s);
        }

        /// Any short text at all (malformed fields included).
        #[test]
        fn any_text_matches_the_standard_parser(s in "[-+0-9.eEinfatyINFATY, ]{0,12}") {
            prop_assert_eq!(parse_f64(s.as_bytes()).map(f64::to_bits), std_f64(&s), "{}", s);
            prop_assert_eq!(parse_i64(s.as_bytes()), s.parse::<i64>().ok(), "{}", s);
        }

        #[test]
        fn every_i64_round_trips(v in any::<i64>()) {
            let s = v.to_string();
            prop_assert_eq!(parse_i64(s.as_bytes()), Some(v));
        }

        #[test]
        fn integer_text_matches_the_standard_parser(s in "[-+]?[0-9]{0,21}") {
            prop_assert_eq!(parse_i64(s.as_bytes()), s.parse::<i64>().ok(), "{}", s);
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        /// The reading cache gives float_field's value and advance for every field, hit or
        /// miss: texts from a small pool (so they repeat and hit), malformed ones (empty,
        /// NUL bytes, a field longer than the key, no delimiter before the end) and, in the
        /// longer cases, more distinct texts per axis than slots (up to about 830
        /// quantized values over 3 axes against 256 slots: slots evicted and refilled).
        /// 256 cases (the 20 000 of the parser's tests above took a minute here).
        #[test]
        fn the_reading_cache_gives_float_field_values(
            fields in prop::collection::vec(prop_oneof![
                prop::sample::select(vec![
                    "0.0", "-0.06103515625", "1.000732421875", "-0.0008544921875", "",
                    "1.0\0", "1.0", "nan", "1e400", "0.123456789012345678901234", "-", "1,",
                ]).prop_map(str::to_string),
                "[-0-9.e\n]{0,26}",
                (-5000i64..5000).prop_map(|k| format!("{}", k as f64 * 0.00048828125)),
            ], 1..2500),
            line_end in prop::bool::ANY,
        ) {
            let mut text = fields.join(",");
            if line_end {
                text.push('\n');
            }
            let line = text.as_bytes();
            let mut cache = ReadingCache::new();
            let (mut p_cached, mut p_plain) = (0usize, 0usize);
            let mut axis = 0;
            while p_plain < line.len() {
                let plain = float_field(line, &mut p_plain);
                let cached = cache.field(axis, line, &mut p_cached);
                prop_assert_eq!(cached.map(f64::to_bits), plain.map(f64::to_bits), "at byte {}", p_plain);
                prop_assert_eq!(p_cached, p_plain);
                if plain.is_none() {
                    // Skip the refused field as a caller would not: to test the next one.
                    let skip = memchr::memchr2(b',', b'\n', &line[p_plain..]).unwrap_or(line.len() - p_plain);
                    p_plain += skip;
                }
                p_plain += 1;
                p_cached = p_plain;
                axis = (axis + 1) % 3;
            }
        }
    }
}
