//! Collision meshes as triangle meshes: STL (binary or ASCII), Wavefront OBJ
//! and COLLADA (`.dae`, in [`super::collada`]).
//!
//! The planner's shapes take a mesh's convex hull (its vertices); the mesh
//! judge ([`super::judge`]) takes the triangles themselves, so vertices that
//! STL repeats per facet are merged (bit-identical coordinates) to give the
//! triangles shared edges.

use super::geometry::PlacedShape;
use nalgebra::{Isometry3, Point3};
use std::collections::HashMap;
use std::sync::Arc;

/// A collision mesh placed in its link's frame (the URDF `<origin>`, scale applied).
#[derive(Clone, Debug, PartialEq)]
pub struct PlacedMesh {
    pub pose: Isometry3<f64>,
    pub mesh: Arc<TriangleMesh>,
}

/// A link's geometry for the mesh judge, in the link frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshGeometry {
    pub meshes: Vec<PlacedMesh>,
    /// The link's collision elements that are not meshes (judged as they are).
    pub primitives: Vec<PlacedShape>,
}

/// The geometry of the exact check.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Judge {
    /// The planning shapes (capsules, primitives, mesh hulls).
    Shapes,
    /// Each link's collision meshes where it has them, else its shapes.
    Meshes,
}

impl Judge {
    /// Meshes where the URDF has any, else the shapes.
    pub(crate) fn default_for(tree_meshes: &[MeshGeometry]) -> Judge {
        if tree_meshes.iter().any(|m| !m.meshes.is_empty()) {
            Judge::Meshes
        } else {
            Judge::Shapes
        }
    }
}

/// A triangle mesh: vertices and counter-clockwise index triples.
#[derive(Clone, Debug, PartialEq)]
pub struct TriangleMesh {
    pub vertices: Vec<Point3<f64>>,
    pub triangles: Vec<[u32; 3]>,
}

impl TriangleMesh {
    /// Signed volume (positive when the triangles face outward), m³.
    pub fn signed_volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.vertices[i as usize].coords);
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum()
    }
}

/// Builds a mesh from triangle corners, merging identical vertices.
#[derive(Default)]
struct MeshBuilder {
    mesh: Option<TriangleMesh>,
    index: HashMap<[u64; 3], u32>,
}

impl MeshBuilder {
    fn vertex(&mut self, p: Point3<f64>) -> u32 {
        let mesh = self.mesh.get_or_insert_with(|| TriangleMesh {
            vertices: Vec::new(),
            triangles: Vec::new(),
        });
        // -0.0 and 0.0 are one vertex.
        let key = [p.x, p.y, p.z].map(|v| (v + 0.0).to_bits());
        *self.index.entry(key).or_insert_with(|| {
            mesh.vertices.push(p);
            (mesh.vertices.len() - 1) as u32
        })
    }

    /// A triangle; degenerate ones (two equal corners) are dropped.
    fn triangle(&mut self, a: Point3<f64>, b: Point3<f64>, c: Point3<f64>) {
        let t = [self.vertex(a), self.vertex(b), self.vertex(c)];
        if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
            if let Some(mesh) = &mut self.mesh {
                mesh.triangles.push(t);
            }
        }
    }

    fn finish(self) -> TriangleMesh {
        self.mesh.unwrap_or(TriangleMesh {
            vertices: Vec::new(),
            triangles: Vec::new(),
        })
    }
}

/// The triangle mesh in `bytes`; `name` picks the format by extension.
pub fn read_mesh(name: &str, bytes: &[u8]) -> Result<TriangleMesh, String> {
    let lower = name.to_ascii_lowercase();
    let mesh = if lower.ends_with(".stl") {
        stl_mesh(bytes)?
    } else if lower.ends_with(".obj") {
        obj_mesh(bytes)?
    } else if lower.ends_with(".dae") {
        let mut out = MeshBuilder::default();
        for [a, b, c] in super::collada::dae_triangles(bytes)? {
            out.triangle(a, b, c);
        }
        out.finish()
    } else {
        return Err("unsupported mesh format (copac reads .stl, .obj and .dae)".to_string());
    };
    if mesh.vertices.len() < 4 {
        return Err(format!(
            "only {} distinct vertices; a solid needs 4",
            mesh.vertices.len()
        ));
    }
    if mesh.triangles.is_empty() {
        return Err("no triangles".to_string());
    }
    if let Some(p) = mesh
        .vertices
        .iter()
        .find(|p| !p.coords.iter().all(|v| v.is_finite()))
    {
        return Err(format!("a vertex is not finite: {p:?}"));
    }
    Ok(mesh)
}

fn stl_mesh(bytes: &[u8]) -> Result<TriangleMesh, String> {
    let binary_len = |count: usize| 84 + 50 * count;
    let mut out = MeshBuilder::default();
    if bytes.len() >= 84 {
        let count = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if bytes.len() == binary_len(count) {
            for t in 0..count {
                let base = 84 + 50 * t + 12;
                let corner = |v: usize| {
                    let at = |k: usize| {
                        let i = base + 12 * v + 4 * k;
                        f32::from_le_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]])
                            as f64
                    };
                    Point3::new(at(0), at(1), at(2))
                };
                out.triangle(corner(0), corner(1), corner(2));
            }
            return Ok(out.finish());
        }
    }
    let text = std::str::from_utf8(bytes)
        .map_err(|_| "neither a binary STL (size mismatch) nor ASCII STL".to_string())?;
    let mut facet = Vec::with_capacity(3);
    for (n, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("vertex") => facet.push(parse_xyz(words, n + 1)?),
            Some("endloop") => {
                if facet.len() < 3 {
                    return Err(format!("line {}: a facet needs 3 vertices", n + 1));
                }
                for k in 1..facet.len() - 1 {
                    out.triangle(facet[0], facet[k], facet[k + 1]);
                }
                facet.clear();
            }
            _ => {}
        }
    }
    Ok(out.finish())
}

fn obj_mesh(bytes: &[u8]) -> Result<TriangleMesh, String> {
    let text = std::str::from_utf8(bytes).map_err(|_| "OBJ file is not UTF-8".to_string())?;
    let mut vertices = Vec::new();
    let mut out = MeshBuilder::default();
    for (n, line) in text.lines().enumerate() {
        let line_no = n + 1;
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => vertices.push(parse_xyz(words, line_no)?),
            Some("f") => {
                // `f v`, `f v/vt`, `f v//vn`, `f v/vt/vn`; negative = from the end.
                let corners = words
                    .map(|w| {
                        let first = w.split('/').next().unwrap_or("");
                        let i: i64 = first
                            .parse()
                            .map_err(|_| format!("line {line_no}: `{w}` is not a vertex index"))?;
                        let k = if i < 0 {
                            vertices.len() as i64 + i
                        } else {
                            i - 1
                        };
                        vertices
                            .get(k as usize)
                            .copied()
                            .filter(|_| k >= 0)
                            .ok_or_else(|| {
                                format!("line {line_no}: vertex {i} is not defined above")
                            })
                    })
                    .collect::<Result<Vec<_>, String>>()?;
                if corners.len() < 3 {
                    return Err(format!("line {line_no}: a face needs 3 vertices"));
                }
                for k in 1..corners.len() - 1 {
                    out.triangle(corners[0], corners[k], corners[k + 1]);
                }
            }
            _ => {}
        }
    }
    Ok(out.finish())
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
    fn reads_obj_and_ascii_stl_and_rejects_others() {
        let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1/1 2/1 4/1\nf -4//1 -1//1 -2//1\nf 2 3 4\n";
        let m = read_mesh("a.obj", obj).unwrap();
        assert_eq!((m.vertices.len(), m.triangles.len()), (4, 4));
        assert!((m.signed_volume() - 1.0 / 6.0).abs() < 1e-12);
        let stl = b"solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nfacet normal 0 0 1\nouter loop\nvertex 0 0 1\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid\n";
        let m = read_mesh("a.STL", stl).unwrap();
        assert_eq!((m.vertices.len(), m.triangles.len()), (4, 2));
        assert!(read_mesh("a.ply", b"ply").unwrap_err().contains(".dae"));
        assert!(read_mesh("a.obj", b"v 0 x 0\n")
            .unwrap_err()
            .contains("line 1"));
        assert!(read_mesh("a.obj", b"v 0 0 0\nf 1 2 3\n")
            .unwrap_err()
            .contains("vertex 2 is not defined"));
    }

    #[test]
    fn reads_binary_stl_and_merges_shared_corners() {
        let tris = [
            [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        ];
        let mut bytes = vec![0u8; 80];
        bytes.extend((tris.len() as u32).to_le_bytes());
        for t in tris {
            bytes.extend([0u8; 12]);
            for v in t {
                for c in v {
                    bytes.extend(c.to_le_bytes());
                }
            }
            bytes.extend([0u8; 2]);
        }
        let m = read_mesh("b.stl", &bytes).unwrap();
        assert_eq!((m.vertices.len(), m.triangles.len()), (4, 2));
        assert_eq!(m.triangles[1][0], m.triangles[0][0]);
    }
}
