//! A collision mesh as a solid for the exact check: parry's triangle mesh
//! for distances, plus an inside test, since triangles alone are only a
//! surface (an obstacle wholly inside a link's mesh touches no triangle).
//!
//! A closed mesh (every edge shared by exactly two triangles, in opposite
//! directions) answers inside/outside through parry's pseudo-normals; any
//! other mesh through its generalized winding number (≥ ½ inside), which
//! tolerates small holes.

use crate::robot::mesh::TriangleMesh;
use parry3d_f64::math::{Pose3, Vec3};
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::{ConvexPolyhedron, SharedShape, TriMesh, TriMeshFlags};
use std::collections::HashMap;

/// The inside test of one mesh, in its own frame.
pub(crate) struct MeshSolid {
    trimesh: TriMesh,
    closed: bool,
    /// A point on the surface, for "is this mesh inside that shape".
    pub(crate) on_surface: Vec3,
    /// The convex hull: its distances bound the mesh's from below, cheaply.
    pub(crate) hull: Option<SharedShape>,
}

/// The parry shape of `mesh` and its inside test, or why it cannot be built.
pub(crate) fn mesh_solid(mesh: &TriangleMesh) -> Result<(SharedShape, MeshSolid), String> {
    let vertices: Vec<Vec3> = mesh
        .vertices
        .iter()
        .map(|p| Vec3::new(p.x, p.y, p.z))
        .collect();
    let closed = is_closed(&mesh.triangles);
    let flags = if closed {
        TriMeshFlags::ORIENTED
    } else {
        TriMeshFlags::empty()
    };
    let trimesh = TriMesh::with_flags(vertices.clone(), mesh.triangles.clone(), flags)
        .map_err(|e| format!("not a usable triangle mesh: {e:?}"))?;
    let shape = SharedShape::new(trimesh.clone());
    let hull = ConvexPolyhedron::from_convex_hull(&vertices).map(SharedShape::new);
    Ok((
        shape,
        MeshSolid {
            trimesh,
            closed,
            on_surface: vertices[mesh.triangles[0][0] as usize],
            hull,
        },
    ))
}

fn is_closed(triangles: &[[u32; 3]]) -> bool {
    let mut edges: HashMap<(u32, u32), i32> = HashMap::new();
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            // +1 for a→b, −1 for b→a, keyed by the unordered pair.
            let (key, sign) = if a < b { ((a, b), 1) } else { ((b, a), -1) };
            let e = edges.entry(key).or_insert(0);
            *e += sign * 16 + 1;
        }
    }
    // Each edge once each way: +16+1 −16+1 = 2.
    edges.values().all(|&v| v == 2)
}

impl MeshSolid {
    /// Whether `p` (in the mesh's frame) is inside the solid.
    pub(crate) fn contains_local(&self, p: Vec3) -> bool {
        if self.closed {
            return self.trimesh.project_local_point(p, true).is_inside;
        }
        let mut omega = 0.0;
        for t in self.trimesh.indices() {
            let [a, b, c] = t.map(|i| self.trimesh.vertices()[i as usize] - p);
            let (la, lb, lc) = (a.length(), b.length(), c.length());
            if la == 0.0 || lb == 0.0 || lc == 0.0 {
                return true; // on the surface
            }
            let num = a.dot(b.cross(c));
            let den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
            omega += 2.0 * num.atan2(den);
        }
        omega / (4.0 * std::f64::consts::PI) >= 0.5
    }

    /// Whether the world point `p` is inside the solid placed at `pose`.
    pub(crate) fn contains(&self, pose: &Pose3, p: Vec3) -> bool {
        self.contains_local(pose.inverse_transform_point(p))
    }

    /// Distance from the world point `p` to the solid at `pose` (0 inside).
    pub(crate) fn distance_to_point(&self, pose: &Pose3, p: Vec3) -> f64 {
        let local = pose.inverse_transform_point(p);
        let proj = self.trimesh.project_local_point(local, true);
        if proj.is_inside || self.contains_local(local) {
            0.0
        } else {
            (proj.point - local).length()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point3;

    fn cube(open: bool) -> TriangleMesh {
        let vertices = (0..8)
            .map(|i| Point3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64))
            .collect();
        // Outward faces of the unit cube.
        let mut triangles = vec![
            [0, 2, 1],
            [1, 2, 3],
            [4, 5, 6],
            [5, 7, 6],
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7],
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5],
        ];
        if open {
            triangles.pop();
        }
        TriangleMesh {
            vertices,
            triangles,
        }
    }

    #[test]
    fn inside_and_outside_of_closed_and_open_meshes() {
        for open in [false, true] {
            let mesh = cube(open);
            assert!(mesh.signed_volume() > 0.0 || open);
            let (_, solid) = mesh_solid(&mesh).unwrap();
            assert_eq!(solid.closed, !open);
            let pose = Pose3::translation(1.0, 0.0, 0.0);
            assert!(
                solid.contains(&pose, Vec3::new(1.5, 0.5, 0.5)),
                "open {open}"
            );
            assert!(
                solid.contains(&pose, Vec3::new(1.1, 0.9, 0.2)),
                "open {open}"
            );
            assert!(
                !solid.contains(&pose, Vec3::new(0.5, 0.5, 0.5)),
                "open {open}"
            );
            assert!(
                !solid.contains(&pose, Vec3::new(1.5, 0.5, 1.2)),
                "open {open}"
            );
            assert_eq!(
                solid.distance_to_point(&pose, Vec3::new(1.5, 0.5, 0.5)),
                0.0
            );
            let d = solid.distance_to_point(&pose, Vec3::new(1.5, 0.5, 1.25));
            assert!((d - 0.25).abs() < 1e-12, "{d}");
        }
    }
}
