//! A small, strict reader for NumPy `.npy` files holding a float matrix.
//!
//! Supports format versions 1.0, 2.0 and 3.0, dtype `<f4` / `<f8` (also `=`
//! on this little-endian build, never `>`), C order, 1-D or 2-D shapes.
//! Anything else is refused with a message saying what was found. This is
//! what `np.save(path, grasp_group_array)` writes for a graspnetAPI
//! `GraspGroup` (float64, shape N×17).

/// A dense row-major matrix read from `.npy`, converted to f64.
#[derive(Clone, Debug, PartialEq)]
pub struct NpyMatrix {
    pub rows: usize,
    pub cols: usize,
    pub data: Vec<f64>,
}

impl NpyMatrix {
    /// Row `r` as a slice (`r < rows`).
    pub fn row(&self, r: usize) -> Option<&[f64]> {
        self.data.get(r * self.cols..(r + 1) * self.cols)
    }
}

const MAGIC: &[u8] = b"\x93NUMPY";

/// Parses `.npy` bytes. A 1-D array of length n reads as one row of n.
pub fn read_npy(bytes: &[u8]) -> Result<NpyMatrix, String> {
    if bytes.len() < 10 || &bytes[..6] != MAGIC {
        return Err("not a .npy file (missing the \\x93NUMPY magic)".into());
    }
    let major = bytes[6];
    let (header_len, header_start) = match major {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 => {
            let b = bytes.get(8..12).ok_or("truncated .npy header length")?;
            (u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize, 12)
        }
        v => return Err(format!("unsupported .npy format version {v}.{}", bytes[7])),
    };
    let header_bytes = bytes
        .get(header_start..header_start + header_len)
        .ok_or_else(|| format!("truncated .npy header (needs {header_len} bytes)"))?;
    let header = std::str::from_utf8(header_bytes).map_err(|_| "the .npy header is not text")?;
    let descr = dict_value(header, "descr")?;
    let fortran = dict_value(header, "fortran_order")?;
    let shape_text = dict_value(header, "shape")?;

    let item = match descr.trim_matches(|c| c == '\'' || c == '"') {
        "<f8" | "=f8" => 8,
        "<f4" | "=f4" => 4,
        other => {
            return Err(format!(
                "unsupported dtype {other:?}: expected little-endian float32 ('<f4') or float64 ('<f8')"
            ))
        }
    };
    match fortran.trim() {
        "False" => {}
        "True" => return Err("Fortran-order arrays are not supported; save with C order".into()),
        other => return Err(format!("bad fortran_order value {other:?}")),
    }
    let shape = parse_shape(shape_text)?;
    let (rows, cols) = match shape.as_slice() {
        [n] => (1, *n),
        [r, c] => (*r, *c),
        other => {
            return Err(format!(
                "expected a 1-D or 2-D array, found shape {other:?}"
            ))
        }
    };
    let count = rows.checked_mul(cols).ok_or("array shape overflows")?;
    let body = &bytes[header_start + header_len..];
    let needed = count.checked_mul(item).ok_or("array shape overflows")?;
    if body.len() < needed {
        return Err(format!(
            "truncated .npy data: shape ({rows}, {cols}) needs {needed} bytes, file has {}",
            body.len()
        ));
    }
    let data = if item == 8 {
        body[..needed]
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
            .collect()
    } else {
        body[..needed]
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f64)
            .collect()
    };
    Ok(NpyMatrix { rows, cols, data })
}

/// The raw text of `key`'s value in the header's Python dict literal.
fn dict_value<'a>(header: &'a str, key: &str) -> Result<&'a str, String> {
    let pattern_single = format!("'{key}'");
    let pattern_double = format!("\"{key}\"");
    let at = header
        .find(&pattern_single)
        .or_else(|| header.find(&pattern_double))
        .ok_or_else(|| format!("the .npy header has no '{key}'"))?;
    let rest = &header[at + key.len() + 2..];
    let rest = rest
        .trim_start()
        .strip_prefix(':')
        .ok_or_else(|| format!("malformed .npy header near '{key}'"))?
        .trim_start();
    let end = if rest.starts_with('(') {
        rest.find(')').map(|i| i + 1)
    } else {
        rest.find([',', '}'])
    }
    .ok_or_else(|| format!("malformed .npy header value for '{key}'"))?;
    Ok(&rest[..end])
}

/// Parses a Python tuple of integers such as `(12, 17)` or `(17,)`.
fn parse_shape(text: &str) -> Result<Vec<usize>, String> {
    let inner = text
        .trim()
        .strip_prefix('(')
        .and_then(|t| t.strip_suffix(')'))
        .ok_or_else(|| format!("bad shape {text:?}"))?;
    inner
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<usize>()
                .map_err(|_| format!("bad shape entry {s:?}"))
        })
        .collect()
}

/// Writes a C-order float64 `.npy` (version 1.0): used by tests and by
/// anyone producing candidate files from Rust.
pub fn write_npy_f64(rows: usize, cols: usize, data: &[f64]) -> Vec<u8> {
    let mut header =
        format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({rows}, {cols}), }}");
    // Pad so that magic + version + length + header is a multiple of 64, ending in '\n'.
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + data.len() * 8);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&[1, 0]);
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for v in data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_f64() {
        let data: Vec<f64> = (0..34).map(|i| i as f64 * 0.5).collect();
        let m = read_npy(&write_npy_f64(2, 17, &data)).unwrap();
        assert_eq!((m.rows, m.cols), (2, 17));
        assert_eq!(m.data, data);
        assert_eq!(m.row(1).unwrap()[0], 8.5);
    }

    #[test]
    fn reads_f32_version_2_and_1d() {
        let header = "{'descr': '<f4', 'fortran_order': False, 'shape': (3,), }\n";
        let mut b = MAGIC.to_vec();
        b.extend_from_slice(&[2, 0]);
        b.extend_from_slice(&(header.len() as u32).to_le_bytes());
        b.extend_from_slice(header.as_bytes());
        for v in [1.5f32, -2.0, 3.25] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        let m = read_npy(&b).unwrap();
        assert_eq!((m.rows, m.cols), (1, 3));
        assert_eq!(m.data, vec![1.5, -2.0, 3.25]);
    }

    #[test]
    fn clear_errors() {
        let good = write_npy_f64(1, 17, &[0.0; 17]);
        assert!(read_npy(b"hello").unwrap_err().contains("magic"));
        let mut fo = good.clone();
        let at = good.windows(5).position(|w| w == b"False").unwrap();
        fo[at..at + 5].copy_from_slice(b"True ");
        assert!(read_npy(&fo).unwrap_err().contains("Fortran"));
        let mut be2 = good.clone();
        let pos = good.windows(3).position(|w| w == b"<f8").unwrap();
        be2[pos] = b'>';
        assert!(read_npy(&be2).unwrap_err().contains("dtype"));
        assert!(read_npy(&good[..good.len() - 8])
            .unwrap_err()
            .contains("truncated"));
    }
}
