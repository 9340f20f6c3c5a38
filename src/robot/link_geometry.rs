//! Collision geometry of a URDF link: `<collision>` elements as shapes.
//!
//! Boxes, cylinders, spheres and capsules map directly; meshes (`.stl`,
//! `.obj`, `.dae`, found relative to the URDF or through `package://`)
//! become their convex hull among the shapes, and are kept as triangles for
//! the mesh judge. A cylinder with a sphere of its radius on each end center is
//! fused into one capsule, the usual way URDFs without `<capsule>` write one.

use super::error::RobotError;
use super::geometry::{pose, PlacedShape, Shape};
use super::mesh::MeshGeometry;
use super::mesh::{read_mesh, PlacedMesh, TriangleMesh};
use nalgebra::{Isometry3, Point3, Vector3};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A link's collision elements as shapes (a cylinder with two spheres of its
/// radius on its end centers becomes one capsule), and its meshes.
pub(crate) fn link_shapes(
    link: &urdf_rs::Link,
    file: &str,
    base_dir: Option<&Path>,
) -> Result<(Vec<PlacedShape>, MeshGeometry), RobotError> {
    let bad = |message: String| RobotError::Model {
        file: file.to_string(),
        message: format!("link {}: {message}", link.name),
    };
    let mut shapes = Vec::new();
    let mut meshes = Vec::new();
    for c in &link.collision {
        let at = pose(&c.origin);
        let shape = match &c.geometry {
            urdf_rs::Geometry::Box { size } => Shape::Box {
                half_extents: Vector3::new(size.0[0], size.0[1], size.0[2]) * 0.5,
            },
            urdf_rs::Geometry::Cylinder { radius, length } => Shape::Cylinder {
                radius: *radius,
                half_height: length * 0.5,
            },
            urdf_rs::Geometry::Capsule { radius, length } => Shape::Capsule {
                a: Point3::new(0.0, 0.0, -length * 0.5),
                b: Point3::new(0.0, 0.0, length * 0.5),
                radius: *radius,
            },
            urdf_rs::Geometry::Sphere { radius } => Shape::Sphere { radius: *radius },
            urdf_rs::Geometry::Mesh { filename, scale } => {
                let path = resolve_mesh(filename, base_dir).ok_or_else(|| RobotError::Mesh {
                    file: file.to_string(),
                    mesh: filename.clone(),
                    message: "file not found".into(),
                })?;
                let bytes = std::fs::read(&path).map_err(|e| RobotError::Mesh {
                    file: file.to_string(),
                    mesh: filename.clone(),
                    message: e.to_string(),
                })?;
                let s = scale.as_ref().map(|s| s.0).unwrap_or([1.0; 3]);
                let mesh_err = |message: String| RobotError::Mesh {
                    file: file.to_string(),
                    mesh: filename.clone(),
                    message,
                };
                if s.iter().any(|v| !(v.is_finite() && *v != 0.0)) {
                    return Err(mesh_err(format!("scale {s:?} must be finite and non-zero")));
                }
                let mut mesh = read_mesh(filename, &bytes).map_err(mesh_err)?;
                for p in &mut mesh.vertices {
                    *p = Point3::new(p.x * s[0], p.y * s[1], p.z * s[2]);
                }
                if s[0] * s[1] * s[2] < 0.0 {
                    // A mirroring scale turns the triangles inside out.
                    mesh.triangles.iter_mut().for_each(|t| t.swap(1, 2));
                }
                let points = mesh.vertices.clone();
                meshes.push(PlacedMesh {
                    pose: at,
                    mesh: Arc::new(outward(mesh)),
                });
                Shape::Hull { points }
            }
        };
        let size_ok = match &shape {
            Shape::Box { half_extents } => half_extents.iter().all(|h| *h > 0.0),
            Shape::Cylinder {
                radius,
                half_height,
            } => *radius > 0.0 && *half_height > 0.0,
            Shape::Capsule { radius, .. } | Shape::Sphere { radius } => *radius > 0.0,
            Shape::Hull { .. } => true,
        };
        if !size_ok {
            return Err(bad(format!(
                "collision shape {shape:?} has a non-positive size"
            )));
        }
        shapes.push(PlacedShape { pose: at, shape });
    }
    let shapes = fuse_capsules(shapes);
    let primitives = shapes
        .iter()
        .filter(|s| !matches!(s.shape, Shape::Hull { .. }))
        .cloned()
        .collect();
    Ok((shapes, MeshGeometry { meshes, primitives }))
}

/// The mesh with its triangles facing outward (by the sign of its volume).
fn outward(mut mesh: TriangleMesh) -> TriangleMesh {
    if mesh.signed_volume() < 0.0 {
        mesh.triangles.iter_mut().for_each(|t| t.swap(1, 2));
    }
    mesh
}

fn fuse_capsules(mut shapes: Vec<PlacedShape>) -> Vec<PlacedShape> {
    let mut out = Vec::new();
    while let Some(pos) = shapes
        .iter()
        .position(|s| matches!(s.shape, Shape::Cylinder { .. }))
    {
        let cyl = shapes.remove(pos);
        let Shape::Cylinder {
            radius,
            half_height,
        } = cyl.shape
        else {
            unreachable!()
        };
        let a = cyl.pose * Point3::new(0.0, 0.0, -half_height);
        let b = cyl.pose * Point3::new(0.0, 0.0, half_height);
        let find = |shapes: &[PlacedShape], end: Point3<f64>| {
            shapes.iter().position(|s| {
                matches!(s.shape, Shape::Sphere { radius: r } if (r - radius).abs() < 1e-9)
                    && (s.pose.translation.vector - end.coords).norm() < 1e-5
            })
        };
        match find(&shapes, a) {
            Some(ia) => {
                let sa = shapes.remove(ia);
                match find(&shapes, b) {
                    Some(ib) => {
                        shapes.remove(ib);
                        out.push(PlacedShape {
                            pose: Isometry3::identity(),
                            shape: Shape::Capsule { a, b, radius },
                        });
                    }
                    None => {
                        out.push(PlacedShape {
                            pose: cyl.pose,
                            shape: Shape::Cylinder {
                                radius,
                                half_height,
                            },
                        });
                        out.push(sa);
                    }
                }
            }
            None => out.push(PlacedShape {
                pose: cyl.pose,
                shape: Shape::Cylinder {
                    radius,
                    half_height,
                },
            }),
        }
    }
    out.extend(shapes);
    out
}

fn resolve_mesh(filename: &str, base_dir: Option<&Path>) -> Option<PathBuf> {
    let base = base_dir.unwrap_or(Path::new("."));
    let mut candidates = Vec::new();
    if let Some(rest) = filename.strip_prefix("package://") {
        // package://pkg/sub/file: try the URDF folder and its ancestors, with
        // and without the package name.
        let without_pkg = rest.split_once('/').map(|x| x.1).unwrap_or(rest);
        for up in base.ancestors().take(4) {
            candidates.push(up.join(rest));
            candidates.push(up.join(without_pkg));
        }
    } else if let Some(abs) = filename.strip_prefix("file://") {
        candidates.push(PathBuf::from(abs));
    } else {
        candidates.push(base.join(filename));
    }
    candidates.into_iter().find(|p| p.is_file())
}
