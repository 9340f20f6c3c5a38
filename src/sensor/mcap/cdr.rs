//! A small hand-written CDR (XCDR1, ROS 2) reader and writer.
//!
//! ROS 2 bags store each message as a 4-byte encapsulation header
//! (`00 01 00 00` little-endian, `00 00 00 00` big-endian) followed by the
//! fields in declaration order. Every primitive is aligned to its own size,
//! counted from the end of the header; strings are a u32 length (including
//! the terminating NUL) and the bytes; sequences are a u32 count and the
//! elements; fixed arrays have no count. Every read is bounds-checked and
//! names the field it was reading, so a truncated message says where.

/// A decode failure: the field being read and what went wrong.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CdrError {
    pub field: String,
    pub detail: String,
}

/// Reads CDR fields in order from one message payload.
pub struct CdrReader<'a> {
    buf: &'a [u8],
    pos: usize,
    little_endian: bool,
}

impl<'a> CdrReader<'a> {
    /// Checks the encapsulation header and positions at the first field.
    pub fn new(buf: &'a [u8]) -> Result<Self, CdrError> {
        let header = buf.get(..4).ok_or_else(|| CdrError {
            field: "encapsulation header".into(),
            detail: format!("payload is {} bytes, need at least 4", buf.len()),
        })?;
        let little_endian = match header[1] {
            0 => false,
            1 => true,
            other => {
                return Err(CdrError {
                    field: "encapsulation header".into(),
                    detail: format!("unsupported representation id 0x00{other:02x} (want CDR_LE 0x0001 or CDR_BE 0x0000)"),
                })
            }
        };
        if header[0] != 0 {
            return Err(CdrError {
                field: "encapsulation header".into(),
                detail: format!(
                    "unsupported representation id 0x{:02x}{:02x}",
                    header[0], header[1]
                ),
            });
        }
        Ok(CdrReader {
            buf: &buf[4..],
            pos: 0,
            little_endian,
        })
    }

    fn take(&mut self, field: &str, align: usize, n: usize) -> Result<&'a [u8], CdrError> {
        let start = self.pos.div_ceil(align) * align;
        let end = start.checked_add(n).filter(|&e| e <= self.buf.len());
        match end {
            Some(end) => {
                self.pos = end;
                Ok(&self.buf[start..end])
            }
            None => Err(CdrError {
                field: field.into(),
                detail: format!(
                    "message truncated: need {n} bytes at offset {start}, payload has {}",
                    self.buf.len()
                ),
            }),
        }
    }

    fn bytes<const N: usize>(&mut self, field: &str) -> Result<[u8; N], CdrError> {
        let s = self.take(field, N, N)?;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        if !self.little_endian {
            a.reverse();
        }
        Ok(a)
    }

    pub fn u8(&mut self, field: &str) -> Result<u8, CdrError> {
        Ok(self.take(field, 1, 1)?[0])
    }
    pub fn u32(&mut self, field: &str) -> Result<u32, CdrError> {
        Ok(u32::from_le_bytes(self.bytes::<4>(field)?))
    }
    pub fn i32(&mut self, field: &str) -> Result<i32, CdrError> {
        Ok(i32::from_le_bytes(self.bytes::<4>(field)?))
    }
    pub fn f64(&mut self, field: &str) -> Result<f64, CdrError> {
        Ok(f64::from_le_bytes(self.bytes::<8>(field)?))
    }

    /// A CDR string (u32 length with the NUL, bytes, NUL).
    pub fn string(&mut self, field: &str) -> Result<String, CdrError> {
        let n = self.u32(field)? as usize;
        let raw = self.take(field, 1, n)?;
        let text = raw.strip_suffix(&[0]).unwrap_or(raw);
        String::from_utf8(text.to_vec()).map_err(|e| CdrError {
            field: field.into(),
            detail: format!("string is not UTF-8: {e}"),
        })
    }

    /// A `uint8[]` sequence, borrowed.
    pub fn byte_seq(&mut self, field: &str) -> Result<&'a [u8], CdrError> {
        let n = self.u32(field)? as usize;
        self.take(field, 1, n)
    }

    /// A `float64[]` sequence.
    pub fn f64_seq(&mut self, field: &str) -> Result<Vec<f64>, CdrError> {
        let n = self.seq_len(field, 8)?;
        (0..n).map(|_| self.f64(field)).collect()
    }

    /// A fixed `float64[N]` array.
    pub fn f64_array<const N: usize>(&mut self, field: &str) -> Result<[f64; N], CdrError> {
        let mut a = [0.0; N];
        for v in a.iter_mut() {
            *v = self.f64(field)?;
        }
        Ok(a)
    }

    /// A `string[]` sequence.
    pub fn string_seq(&mut self, field: &str) -> Result<Vec<String>, CdrError> {
        let n = self.seq_len(field, 5)?;
        (0..n).map(|_| self.string(field)).collect()
    }

    /// A sequence count, rejected if the remaining bytes cannot hold it
    /// (so a corrupt count cannot make us allocate gigabytes).
    pub fn seq_len(&mut self, field: &str, min_elem_bytes: usize) -> Result<usize, CdrError> {
        let n = self.u32(field)? as usize;
        let left = self.buf.len().saturating_sub(self.pos);
        if n.saturating_mul(min_elem_bytes.max(1)) > left + 8 {
            return Err(CdrError {
                field: field.into(),
                detail: format!("sequence claims {n} elements but only {left} bytes remain"),
            });
        }
        Ok(n)
    }
}

/// Writes CDR little-endian with the encapsulation header.
pub struct CdrWriter {
    buf: Vec<u8>,
}

impl Default for CdrWriter {
    fn default() -> Self {
        Self::new()
    }
}

impl CdrWriter {
    pub fn new() -> Self {
        CdrWriter {
            buf: vec![0, 1, 0, 0],
        }
    }
    fn align(&mut self, n: usize) {
        while (self.buf.len() - 4) % n != 0 {
            self.buf.push(0);
        }
    }
    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }
    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn i32(&mut self, v: i32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }
    pub fn byte_seq(&mut self, b: &[u8]) {
        self.u32(b.len() as u32);
        self.buf.extend_from_slice(b);
    }
    pub fn f64_seq(&mut self, v: &[f64]) {
        self.u32(v.len() as u32);
        for &x in v {
            self.f64(x);
        }
    }
    pub fn f64_array(&mut self, v: &[f64]) {
        for &x in v {
            self.f64(x);
        }
    }
    pub fn string_seq(&mut self, v: &[String]) {
        self.u32(v.len() as u32);
        for s in v {
            self.string(s);
        }
    }
    pub fn finish(self) -> Vec<u8> {
        self.buf
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_with_alignment() {
        let mut w = CdrWriter::new();
        w.u8(7);
        w.f64(1.5);
        w.string("abc");
        w.f64_seq(&[2.0, 3.0]);
        let bytes = w.finish();
        let mut r = CdrReader::new(&bytes).unwrap();
        assert_eq!(r.u8("a").unwrap(), 7);
        assert_eq!(r.f64("b").unwrap(), 1.5);
        assert_eq!(r.string("c").unwrap(), "abc");
        assert_eq!(r.f64_seq("d").unwrap(), vec![2.0, 3.0]);
        let e = r.u32("e").unwrap_err();
        assert_eq!(e.field, "e");
        assert!(e.detail.contains("truncated"));
    }

    #[test]
    fn huge_sequence_count_is_rejected() {
        let mut w = CdrWriter::new();
        w.u32(u32::MAX);
        let bytes = w.finish();
        let mut r = CdrReader::new(&bytes).unwrap();
        assert!(r.f64_seq("d").unwrap_err().detail.contains("claims"));
    }
}
