//! Which geometry judges the exact check: the planning shapes, or the
//! URDF's collision meshes.
//!
//! The planner's fast check always covers the planning shapes (capsules,
//! primitives, mesh hulls) with spheres. The exact check, which certifies
//! every path and decides what the spheres reject near contact, uses the
//! judge: with [`Judge::Meshes`] each link that has collision meshes is
//! checked on their triangles (as MoveIt does with FCL), so a goal is refused
//! only where the meshes really touch. A URDF with meshes is judged by them
//! by default; [`Robot::attach_judge_meshes`] takes the meshes of a second
//! URDF of the same robot (for example the embedded capsule Panda judged by
//! the Panda's collision meshes).
//!
//! The sphere model covers the planning shapes, not the meshes: where a mesh
//! reaches outside its link's shapes ([`MeshFit`]), the spheres can pass a
//! configuration the meshes reject. The judge still has the last word (every
//! path is certified on it and planned again when it fails), so that costs
//! time, never correctness. A URDF judged by its own meshes plans on their
//! hulls, which contain them.

use super::geometry::{PlacedShape, Shape};
use super::mesh::PlacedMesh;
pub use super::mesh::{Judge, MeshGeometry};
use super::{Link, Robot};
use nalgebra::{Isometry3, Point3};

/// How far a link's meshes reach beyond the planning shapes of the link and
/// of the links rigidly attached to it.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshFit {
    pub link: String,
    /// Largest distance of a mesh point outside those shapes, metres.
    pub protrusion: f64,
}

/// Mounts agree within this, metres (and radians).
const MOUNT_TOLERANCE: f64 = 1e-6;

impl Robot {
    /// The geometry of the exact check.
    pub fn judge(&self) -> Judge {
        self.judge
    }

    /// Whether any link has collision meshes.
    pub fn has_meshes(&self) -> bool {
        self.links.iter().any(|l| !l.judged.meshes.is_empty())
    }

    /// Chooses the judge; meshes need a link with meshes.
    pub fn set_judge(&mut self, judge: Judge) -> Result<(), String> {
        if judge == Judge::Meshes && !self.has_meshes() {
            return Err(format!(
                "{} has no collision meshes to judge by (give a URDF whose links have <mesh> collision geometry)",
                self.name
            ));
        }
        self.judge = judge;
        Ok(())
    }

    /// Takes the collision meshes of `other` (a model of the same robot: same
    /// link names, joints and mounts) as this robot's judge, and says how well
    /// the planning shapes cover them.
    pub fn attach_judge_meshes(&mut self, other: &Robot) -> Result<Vec<MeshFit>, String> {
        if !other.has_meshes() {
            return Err(format!("{} has no collision meshes", other.name));
        }
        // The fingers (passive joints) stand where this robot holds them.
        let mut other = other.clone();
        for (name, value) in self.passive_joints().to_vec() {
            other.set_passive_joint(&name, value)?;
        }
        let other = &other;
        if other.joint_names != self.joint_names {
            return Err(format!(
                "{} has joints {:?}, {} has {:?}",
                other.name, other.joint_names, self.name, self.joint_names
            ));
        }
        for (a, b) in self.joints.iter().zip(&other.joints) {
            if !same_pose(&a.origin, &b.origin)
                || (a.axis.into_inner() - b.axis.into_inner()).norm() > MOUNT_TOLERANCE
            {
                return Err(format!(
                    "joint {} is placed differently in {}",
                    a.name, other.name
                ));
            }
        }
        let mut fits = Vec::new();
        for theirs in other.links.iter().filter(|l| !l.judged.meshes.is_empty()) {
            let i = self
                .links
                .iter()
                .position(|l| l.name == theirs.name)
                .ok_or_else(|| {
                    format!(
                        "link {} of {} is not in {}",
                        theirs.name, other.name, self.name
                    )
                })?;
            let ours = &self.links[i];
            if ours.frame != theirs.frame || !same_pose(&ours.offset, &theirs.offset) {
                return Err(format!(
                    "link {} is mounted differently in {}",
                    theirs.name, other.name
                ));
            }
            // Shapes of links on the same chain frame never move against it.
            let rigid: Vec<PlacedShape> = self
                .links
                .iter()
                .filter(|l| l.frame == ours.frame)
                .flat_map(|l| {
                    let to_ours = ours.offset.inverse() * l.offset;
                    l.shapes.iter().map(move |s| PlacedShape {
                        pose: to_ours * s.pose,
                        shape: s.shape.clone(),
                    })
                })
                .collect();
            let protrusion = theirs
                .judged
                .meshes
                .iter()
                .map(|m| protrusion(m, &rigid))
                .fold(0.0, f64::max);
            let tree = self
                .tree_links
                .iter()
                .position(|(n, _)| *n == theirs.name)
                .ok_or("internal: link not in the tree")?;
            self.tree_meshes[tree] = theirs.judged.clone();
            self.links[i].judged = theirs.judged.clone();
            fits.push(MeshFit {
                link: theirs.name.clone(),
                protrusion,
            });
        }
        self.judge = Judge::Meshes;
        Ok(fits)
    }
}

fn same_pose(a: &Isometry3<f64>, b: &Isometry3<f64>) -> bool {
    (a.translation.vector - b.translation.vector).norm() <= MOUNT_TOLERANCE
        && a.rotation.angle_to(&b.rotation) <= MOUNT_TOLERANCE
}

/// Largest distance of the mesh's vertices, edge midpoints and triangle
/// centres outside the union of `shapes` (all in the link frame), metres.
fn protrusion(mesh: &PlacedMesh, shapes: &[PlacedShape]) -> f64 {
    let m = &mesh.mesh;
    let corners = |t: &[u32; 3]| t.map(|k| m.vertices[k as usize]);
    let samples = m
        .vertices
        .iter()
        .copied()
        .chain(m.triangles.iter().flat_map(|t| {
            let [a, b, c] = corners(t);
            [
                nalgebra::center(&a, &b),
                nalgebra::center(&b, &c),
                nalgebra::center(&c, &a),
                Point3::from((a.coords + b.coords + c.coords) / 3.0),
            ]
        }));
    samples
        .map(|p| {
            let p = mesh.pose * p;
            shapes
                .iter()
                .map(|s| outside(s, &p))
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

/// Distance of `p` outside a placed shape (0 inside; hulls by their box).
fn outside(placed: &PlacedShape, p: &Point3<f64>) -> f64 {
    let q = placed.pose.inverse_transform_point(p);
    match &placed.shape {
        Shape::Sphere { radius } => (q.coords.norm() - radius).max(0.0),
        Shape::Capsule { a, b, radius } => {
            let ab = b - a;
            let t = if ab.norm_squared() > 0.0 {
                ((q - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            ((q - (a + ab * t)).norm() - radius).max(0.0)
        }
        Shape::Box { half_extents } => (q.coords.abs() - half_extents).map(|v| v.max(0.0)).norm(),
        Shape::Cylinder {
            radius,
            half_height,
        } => {
            let radial = (q.x.hypot(q.y) - radius).max(0.0);
            let axial = (q.z.abs() - half_height).max(0.0);
            radial.hypot(axial)
        }
        Shape::Hull { points } if points.is_empty() => f64::INFINITY,
        Shape::Hull { points } => {
            // The spheres cover a hull's box, so the box is what counts.
            let (mut lo, mut hi) = (points[0], points[0]);
            for v in points {
                lo = lo.inf(v);
                hi = hi.sup(v);
            }
            let c = nalgebra::center(&lo, &hi);
            ((q - c).abs() - (hi - lo) * 0.5).map(|v| v.max(0.0)).norm()
        }
    }
}

/// What the exact check tests for `link`: its meshes and other elements
/// when the meshes judge it, else None (its planning shapes).
pub(crate) fn judged_geometry<'r>(robot: &'r Robot, link: &'r Link) -> Option<&'r MeshGeometry> {
    (robot.judge == Judge::Meshes && !link.judged.meshes.is_empty()).then_some(&link.judged)
}
