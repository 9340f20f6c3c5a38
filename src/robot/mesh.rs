//! Vertex readers for collision meshes (STL, binary or ASCII, and OBJ).
//!
//! Only vertices matter: copac takes a mesh's convex hull (parry), so faces,
//! normals and materials are skipped. Other formats (COLLADA .dae) are
//! rejected with a clear message; convert them to STL.

use nalgebra::Point3;

/// The vertices of the mesh in `bytes`; `name` picks the format by extension.
pub fn mesh_vertices(name: &str, bytes: &[u8]) -> Result<Vec<Point3<f64>>, String> {
    let lower = name.to_ascii_lowercase();
    let points = if lower.ends_with(".stl") {
        stl_vertices(bytes)?
    } else if lower.ends_with(".obj") {
        obj_vertices(bytes)?
    } else {
        return Err("unsupported mesh format (copac reads .stl and .obj)".to_string());
    };
    if points.len() < 4 {
        return Err(format!("only {} vertices; a hull needs 4", points.len()));
    }
    Ok(points)
}

fn stl_vertices(bytes: &[u8]) -> Result<Vec<Point3<f64>>, String> {
    let binary_len = |count: usize| 84 + 50 * count;
    if bytes.len() >= 84 {
        let count = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if bytes.len() == binary_len(count) {
            let mut out = Vec::with_capacity(3 * count);
            for t in 0..count {
                let base = 84 + 50 * t + 12;
                for v in 0..3 {
                    let at = |k: usize| {
                        let i = base + 12 * v + 4 * k;
                        f32::from_le_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]])
                            as f64
                    };
                    out.push(Point3::new(at(0), at(1), at(2)));
                }
            }
            return Ok(out);
        }
    }
    let text = std::str::from_utf8(bytes)
        .map_err(|_| "neither a binary STL (size mismatch) nor ASCII STL".to_string())?;
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        if words.next() == Some("vertex") {
            out.push(parse_xyz(words, n + 1)?);
        }
    }
    Ok(out)
}

fn obj_vertices(bytes: &[u8]) -> Result<Vec<Point3<f64>>, String> {
    let text = std::str::from_utf8(bytes).map_err(|_| "OBJ file is not UTF-8".to_string())?;
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        if words.next() == Some("v") {
            out.push(parse_xyz(words, n + 1)?);
        }
    }
    Ok(out)
}

fn parse_xyz<'a>(
    mut words: impl Iterator<Item = &'a str>,
    line: usize,
) -> Result<Point3<f64>, String> {
    let mut next = || -> Result<f64, String> {
        let w = words
            .next()
            .ok_or_else(|| format!("line {line}: a vertex needs 3 coordinates"))?;
        w.parse::<f64>()
            .map_err(|_| format!("line {line}: `{w}` is not a number"))
    };
    Ok(Point3::new(next()?, next()?, next()?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_obj_and_ascii_stl_and_rejects_dae() {
        let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\n";
        assert_eq!(mesh_vertices("a.obj", obj).unwrap().len(), 4);
        let stl = b"solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nfacet normal 0 0 1\nouter loop\nvertex 0 0 1\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid\n";
        assert_eq!(mesh_vertices("a.STL", stl).unwrap().len(), 6);
        assert!(mesh_vertices("a.dae", b"<xml/>")
            .unwrap_err()
            .contains(".stl"));
        assert!(mesh_vertices("a.obj", b"v 0 x 0\n")
            .unwrap_err()
            .contains("line 1"));
    }
}
