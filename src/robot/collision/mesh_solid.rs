//! A collision mesh as a solid for the exact check: parry's triangle mesh
//! for distances, plus an inside test, since triangles alone are only a
//! surface (an obstacle wholly inside a link's mesh touches no triangle).
//!
//! A closed mesh (every edge shared by exactly two triangles, in opposite
//! directions) answers inside/outside through parry's pseudo-normals; any
//! other mesh through its generalized winding number (≥ ½ inside), which
//! tolerates small holes.
//!
//! Also the distance queries of the exact check that know meshes: a mesh's
//! hull bounds its distances from below first (cheap GJK), and a positive
//! distance between overlapping boxes asks whether one is nested in the other.

use crate::robot::mesh::TriangleMesh;
use parry3d_f64::math::{Pose3, Vec3};
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::{ConvexPolyhedron, SharedShape, TriMesh, TriMeshFlags};
use std::collections::HashMap;
use std::sync::Arc;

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

/// A point of `shape` at `pose` (on its surface), for containment tests.
fn surface_point(
    shape: &SharedShape,
    solid: &Option<Arc<MeshSolid>>,
    pose: &Pose3,
) -> Option<Vec3> {
    match solid {
        Some(s) => Some(pose.transform_point(s.on_surface)),
        None => shape
            .as_support_map()
            .map(|m| pose.transform_point(m.local_support_point(Vec3::X))),
    }
}

/// Whether one of two shapes whose surfaces are apart lies inside the
/// other; only meshes need asking, convex shapes are solid for parry.
fn nested((sa, ma, pa): Side, (sb, mb, pb): Side) -> bool {
    let inside = |m: &Option<Arc<MeshSolid>>, pose: &Pose3, p: Option<Vec3>| matches!((m, p), (Some(m), Some(p)) if m.contains(pose, p));
    inside(ma, pa, surface_point(sb, mb, pb)) || inside(mb, pb, surface_point(sa, ma, pa))
}

/// Distance from a world point to a part (0 inside); a mesh answers by its
/// hull when that is at least `enough`.
pub(crate) fn point_distance((shape, solid, pose): Side, p: Vec3, enough: f64) -> f64 {
    match solid {
        Some(solid) => {
            if let Some(hull) = &solid.hull {
                let bound = hull.distance_to_point(pose, p, true);
                if bound >= enough {
                    return bound;
                }
            }
            solid.distance_to_point(pose, p)
        }
        None => shape.distance_to_point(pose, p, true),
    }
}

/// One side of a distance query: shape, its mesh solid if a mesh, pose.
pub(crate) type Side<'s> = (&'s SharedShape, &'s Option<Arc<MeshSolid>>, &'s Pose3);

/// A side's convex shape: the shape, or a mesh's hull.
fn hull_of(s: Side<'_>) -> &SharedShape {
    s.1.as_ref().and_then(|m| m.hull.as_ref()).unwrap_or(s.0)
}

/// The distance of two sides whose boxes are `gap` apart: a lower bound of
/// at least `cap` when they are that far (the boxes, then a mesh's hull),
/// else exact, with one mesh inside the other counted as touching.
pub(crate) fn side_distance(a: Side, b: Side, gap: f64, cap: f64) -> f64 {
    refined(gap, cap, || {
        if a.1.is_some() || b.1.is_some() {
            let bound = distance(a.2, hull_of(a), b.2, hull_of(b));
            if bound >= cap {
                return bound;
            }
        }
        let d = distance(a.2, a.0, b.2, b.0);
        if d > 0.0 && gap <= 0.0 && (a.1.is_some() || b.1.is_some()) && nested(a, b) {
            0.0
        } else {
            d
        }
    })
}

/// The broad phase's lower bound `gap` when it reaches `cap`, else the
/// exact distance.
#[inline(always)]
pub(crate) fn refined(gap: f64, cap: f64, exact: impl FnOnce() -> f64) -> f64 {
    if gap >= cap {
        gap
    } else {
        exact()
    }
}

pub(crate) fn distance(pa: &Pose3, a: &SharedShape, pb: &Pose3, b: &SharedShape) -> f64 {
    parry3d_f64::query::distance(pa, a.0.as_ref(), pb, b.0.as_ref())
        .map(|d| d.distance)
        .unwrap_or(0.0)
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
