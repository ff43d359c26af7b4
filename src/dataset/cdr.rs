//! The CDR encoding ROS 2 puts on the wire and into bags (OMG CDR, XCDR version 1, little
//! endian): a 4-byte encapsulation header `00 01 00 00`, then each primitive at an offset
//! (counted from the end of the header) that is a multiple of its size, zero padding
//! between; a string is a `u32` length that counts its terminating NUL, its bytes, the NUL;
//! a fixed-size array is its elements with no length. Only what `sensor_msgs/msg/Imu`
//! needs.

/// The encapsulation header of little-endian plain CDR (`CDR_LE`, representation id 1,
/// options 0).
pub const ENCAPSULATION_CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Why bytes do not decode.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CdrError {
    /// Fewer bytes than the message needs.
    #[error("truncated at byte {0} of the payload")]
    Truncated(usize),
    /// Not little-endian plain CDR.
    #[error("encapsulation {0:02x?} is not little-endian CDR (00 01)")]
    Encapsulation([u8; 2]),
    /// A string without its terminating NUL, or not UTF-8.
    #[error("string at byte {0} of the payload is not NUL-terminated UTF-8")]
    BadString(usize),
    /// Bytes left after the message (more than alignment padding could explain).
    #[error("{0} bytes after the end of the message")]
    Trailing(usize),
    /// A string that CDR cannot carry (an interior NUL) or too long for its u32 length.
    #[error("a string with a NUL byte or over 4 GiB cannot be encoded")]
    Unencodable,
}

/// Appends CDR to a buffer that starts with the encapsulation header.
#[derive(Debug)]
pub struct CdrWriter<'a> {
    buf: &'a mut Vec<u8>,
}

impl<'a> CdrWriter<'a> {
    /// Clears `buf` and writes the header; the buffer is reused across messages.
    pub fn new(buf: &'a mut Vec<u8>) -> Self {
        buf.clear();
        buf.extend_from_slice(&ENCAPSULATION_CDR_LE);
        CdrWriter { buf }
    }

    fn align(&mut self, size: usize) {
        let pos = self.buf.len() - ENCAPSULATION_CDR_LE.len();
        let pad = (size - pos % size) % size;
        self.buf.resize(self.buf.len() + pad, 0);
    }

    /// A `uint32`.
    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// An `int32`.
    pub fn i32(&mut self, v: i32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// A `float64`.
    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// Fixed-size `float64[N]`: the elements, no length.
    pub fn f64s(&mut self, v: &[f64]) {
        for x in v {
            self.f64(*x);
        }
    }

    /// A `string`.
    pub fn string(&mut self, s: &str) -> Result<(), CdrError> {
        let len = u32::try_from(s.len() + 1).map_err(|_| CdrError::Unencodable)?;
        if s.as_bytes().contains(&0) {
            return Err(CdrError::Unencodable);
        }
        self.u32(len);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
        Ok(())
    }
}

/// Reads CDR written as [`CdrWriter`] writes it.
#[derive(Debug)]
pub struct CdrReader<'a> {
    body: &'a [u8],
    pos: usize,
}

impl<'a> CdrReader<'a> {
    /// Checks the encapsulation header (little-endian plain CDR; the options are ignored).
    pub fn new(bytes: &'a [u8]) -> Result<Self, CdrError> {
        if bytes.len() < 4 {
            return Err(CdrError::Truncated(0));
        }
        if bytes[..2] != ENCAPSULATION_CDR_LE[..2] {
            return Err(CdrError::Encapsulation([bytes[0], bytes[1]]));
        }
        Ok(CdrReader {
            body: &bytes[4..],
            pos: 0,
        })
    }

    fn take(&mut self, size: usize, align: usize) -> Result<&'a [u8], CdrError> {
        let start = self.pos.next_multiple_of(align);
        let end = start + size;
        let out = self
            .body
            .get(start..end)
            .ok_or(CdrError::Truncated(start))?;
        self.pos = end;
        Ok(out)
    }

    /// A `uint32`.
    pub fn u32(&mut self) -> Result<u32, CdrError> {
        let b = self.take(4, 4)?;
        Ok(u32::from_le_bytes(b.try_into().expect("4 bytes")))
    }

    /// An `int32`.
    pub fn i32(&mut self) -> Result<i32, CdrError> {
        let b = self.take(4, 4)?;
        Ok(i32::from_le_bytes(b.try_into().expect("4 bytes")))
    }

    /// A `float64`.
    pub fn f64(&mut self) -> Result<f64, CdrError> {
        let b = self.take(8, 8)?;
        Ok(f64::from_le_bytes(b.try_into().expect("8 bytes")))
    }

    /// Fixed-size `float64[N]`.
    pub fn f64s<const N: usize>(&mut self) -> Result<[f64; N], CdrError> {
        let mut out = [0.0; N];
        for x in &mut out {
            *x = self.f64()?;
        }
        Ok(out)
    }

    /// A `string`.
    pub fn string(&mut self) -> Result<String, CdrError> {
        let len = self.u32()? as usize;
        let at = self.pos;
        let b = self.take(len, 1)?;
        match b.split_last() {
            Some((0, text)) if !text.contains(&0) => std::str::from_utf8(text)
                .map(str::to_owned)
                .map_err(|_| CdrError::BadString(at)),
            _ => Err(CdrError::BadString(at)),
        }
    }

    /// Succeeds if nothing but padding (at most 3 bytes, as serializers round the message
    /// up to a multiple of 4) follows.
    pub fn finish(self) -> Result<(), CdrError> {
        match self.body.len() - self.pos {
            n if n > 3 => Err(CdrError::Trailing(n)),
            _ => Ok(()),
        }
    }
}
