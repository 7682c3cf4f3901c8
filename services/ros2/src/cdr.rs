//! OMG CDR (XCDR1, "plain CDR"), the serialization ROS 2 messages have on the DDS wire and in
//! zenoh-plugin-ros2dds' zenoh payloads: a 4-byte encapsulation header (`00 01 00 00` for
//! little-endian CDR, `00 00 00 00` for big-endian), then the fields in declaration order,
//! each primitive aligned to its own size (1, 2, 4 or 8) counted from the first byte after the
//! header. A string is a `u32` length that counts the terminating NUL, the bytes, the NUL; a
//! sequence is a `u32` element count, then the elements. Nested structs add no alignment of
//! their own.
//!
//! [`Writer`] always writes little-endian (what ROS 2 on x86/ARM sends); [`Reader`] reads both
//! byte orders and never panics: a short, truncated or malformed payload is a [`CdrError`].

use crate::error::CdrError;

/// The encapsulation header of little-endian plain CDR (`CDR_LE`).
pub const CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];
/// The encapsulation header of big-endian plain CDR (`CDR_BE`).
pub const CDR_BE: [u8; 4] = [0x00, 0x00, 0x00, 0x00];

/// The most elements a decoded sequence may claim (a guard against a corrupt count that would
/// otherwise allocate gigabytes before the payload runs out).
pub const MAX_SEQUENCE: usize = 1 << 20;

/// A little-endian CDR encoder; [`Writer::finish`] returns the payload with its header.
#[derive(Debug, Clone)]
pub struct Writer {
    buf: Vec<u8>,
}

impl Default for Writer {
    fn default() -> Self {
        Self::new()
    }
}

impl Writer {
    /// An empty payload: the `CDR_LE` header only.
    pub fn new() -> Self {
        let mut buf = Vec::with_capacity(256);
        buf.extend_from_slice(&CDR_LE);
        Self { buf }
    }

    fn align(&mut self, n: usize) {
        let pos = self.buf.len() - CDR_LE.len();
        let pad = (n - pos % n) % n;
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

    /// A sequence or string length. ROS messages never come near `u32::MAX` elements; a longer
    /// one is written saturated (and would be refused by any reader).
    fn len(&mut self, n: usize) {
        self.u32(u32::try_from(n).unwrap_or(u32::MAX));
    }

    /// A `string`: length with the NUL, bytes, NUL.
    pub fn string(&mut self, s: &str) {
        self.len(s.len() + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }

    /// A `string[]`.
    pub fn strings<S: AsRef<str>>(&mut self, v: &[S]) {
        self.len(v.len());
        for s in v {
            self.string(s.as_ref());
        }
    }

    /// A `float64[]`.
    pub fn f64s(&mut self, v: &[f64]) {
        self.len(v.len());
        for &x in v {
            self.f64(x);
        }
    }

    /// A sequence count (of structs the caller then writes one by one).
    pub fn count(&mut self, n: usize) {
        self.len(n);
    }

    /// The payload, header included.
    pub fn finish(self) -> Vec<u8> {
        self.buf
    }
}

/// A CDR decoder over one payload (header included), either byte order.
#[derive(Debug, Clone)]
pub struct Reader<'a> {
    body: &'a [u8],
    pos: usize,
    big_endian: bool,
}

impl<'a> Reader<'a> {
    /// Checks the encapsulation header: plain CDR, either byte order. XCDR2 and parameter-list
    /// encodings (which ROS 2 does not use for its messages) are refused.
    pub fn new(payload: &'a [u8]) -> Result<Self, CdrError> {
        let Some((head, body)) = payload.split_first_chunk::<4>() else {
            return Err(CdrError::Truncated {
                what: "encapsulation header",
                at: 0,
            });
        };
        let big_endian = match [head[0], head[1]] {
            [0x00, 0x01] => false,
            [0x00, 0x00] => true,
            kind => return Err(CdrError::Encapsulation(kind)),
        };
        Ok(Self {
            body,
            pos: 0,
            big_endian,
        })
    }

    /// Bytes of the body not read yet (trailing alignment padding is allowed there).
    pub fn remaining(&self) -> usize {
        self.body.len().saturating_sub(self.pos)
    }

    fn take<const N: usize>(&mut self, what: &'static str) -> Result<[u8; N], CdrError> {
        let start = self.pos.next_multiple_of(N);
        let bytes = self
            .body
            .get(start..start + N)
            .and_then(|b| <[u8; N]>::try_from(b).ok())
            .ok_or(CdrError::Truncated { what, at: start })?;
        self.pos = start + N;
        Ok(bytes)
    }

    /// A `uint32`.
    pub fn u32(&mut self, what: &'static str) -> Result<u32, CdrError> {
        let b = self.take::<4>(what)?;
        Ok(if self.big_endian {
            u32::from_be_bytes(b)
        } else {
            u32::from_le_bytes(b)
        })
    }

    /// An `int32`.
    pub fn i32(&mut self, what: &'static str) -> Result<i32, CdrError> {
        let b = self.take::<4>(what)?;
        Ok(if self.big_endian {
            i32::from_be_bytes(b)
        } else {
            i32::from_le_bytes(b)
        })
    }

    /// A `float64`.
    pub fn f64(&mut self, what: &'static str) -> Result<f64, CdrError> {
        let b = self.take::<8>(what)?;
        Ok(if self.big_endian {
            f64::from_be_bytes(b)
        } else {
            f64::from_le_bytes(b)
        })
    }

    /// A sequence count, checked against what is left (each element takes at least
    /// `min_size` bytes) and [`MAX_SEQUENCE`].
    pub fn count(&mut self, what: &'static str, min_size: usize) -> Result<usize, CdrError> {
        let at = self.pos;
        let n = self.u32(what)? as usize;
        if n > MAX_SEQUENCE || n.saturating_mul(min_size.max(1)) > self.remaining() {
            return Err(CdrError::BadLength { what, len: n, at });
        }
        Ok(n)
    }

    /// A `string` (UTF-8, NUL-terminated as CDR requires).
    pub fn string(&mut self, what: &'static str) -> Result<String, CdrError> {
        let at = self.pos;
        let n = self.u32(what)? as usize;
        // n counts the NUL: 0 is tolerated (some writers send it for ""), otherwise ≥ 1.
        if n == 0 {
            return Ok(String::new());
        }
        let bytes = self
            .body
            .get(self.pos..self.pos + n)
            .ok_or(CdrError::BadLength { what, len: n, at })?;
        let (text, nul) = bytes.split_at(n - 1);
        if nul != [0] {
            return Err(CdrError::NotTerminated { what, at });
        }
        let s = std::str::from_utf8(text).map_err(|_| CdrError::NotUtf8 { what, at })?;
        self.pos += n;
        Ok(s.to_string())
    }

    /// A `string[]`.
    pub fn strings(&mut self, what: &'static str) -> Result<Vec<String>, CdrError> {
        let n = self.count(what, 4)?;
        (0..n).map(|_| self.string(what)).collect()
    }

    /// A `float64[]`.
    pub fn f64s(&mut self, what: &'static str) -> Result<Vec<f64>, CdrError> {
        let n = self.count(what, 8)?;
        (0..n).map(|_| self.f64(what)).collect()
    }

    /// Ends the decode: at most 3 bytes of trailing padding may be left (DDS pads a sample to
    /// a multiple of 4); more is a payload of another type.
    pub fn finish(self, what: &'static str) -> Result<(), CdrError> {
        match self.remaining() {
            0..=3 => Ok(()),
            extra => Err(CdrError::Trailing { what, extra }),
        }
    }
}
