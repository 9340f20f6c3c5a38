//! The in-memory scene every phase shares.
//!
//! A scene is what copac knows about the world at the moment it plans: the
//! table plane, the objects with their modeled parts (vectors and surfaces,
//! paper §Part Modeling), collision geometry, the robot's TCP and gripper,
//! and which object is in the hand. It comes from a hand-written YAML file
//! ([`crate::scene::file`]) or from sensors (MCAP + perception); both produce
//! this same value. Everything is in the robot base frame, in SI units.

use nalgebra::{Isometry3, Point3, Unit, Vector3};
use serde::{Deserialize, Serialize};

/// A plane through `point` with unit `normal`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plane {
    pub point: Point3<f64>,
    pub normal: Unit<Vector3<f64>>,
}

/// The geometric model of a part (paper appendix, Part Modeling).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum PartGeometry {
    /// A slender part. `head` is the labelled end, farther from the robot.
    Vector {
        tail: Point3<f64>,
        head: Point3<f64>,
    },
    /// Any other part: a fitted plane patch.
    Surface {
        center: Point3<f64>,
        normal: Unit<Vector3<f64>>,
    },
}

impl PartGeometry {
    /// The part's representative point: a vector's head, a surface's center
    /// (the paper's "Point A" for a part).
    pub fn point(&self) -> Point3<f64> {
        match self {
            PartGeometry::Vector { head, .. } => *head,
            PartGeometry::Surface { center, .. } => *center,
        }
    }

    /// The part's representative direction: tail→head or the normal.
    pub fn direction(&self) -> Unit<Vector3<f64>> {
        match self {
            PartGeometry::Vector { tail, head } => Unit::new_normalize(head - tail),
            PartGeometry::Surface { normal, .. } => *normal,
        }
    }

    /// Midpoint of a vector, center of a surface.
    pub fn center(&self) -> Point3<f64> {
        match self {
            PartGeometry::Vector { tail, head } => nalgebra::center(tail, head),
            PartGeometry::Surface { center, .. } => *center,
        }
    }

    /// This geometry moved by a rigid motion.
    pub fn transformed(&self, motion: &Isometry3<f64>) -> PartGeometry {
        match self {
            PartGeometry::Vector { tail, head } => PartGeometry::Vector {
                tail: motion * tail,
                head: motion * head,
            },
            PartGeometry::Surface { center, normal } => PartGeometry::Surface {
                center: motion * center,
                normal: Unit::new_unchecked(motion * normal.as_ref()),
            },
        }
    }
}

/// A named part of an object.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Part {
    pub name: String,
    /// The Set-of-Mark number shown to the model in the part-level image.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mark: Option<u32>,
    pub geometry: PartGeometry,
}

/// Collision geometry, in the base frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "shape")]
pub enum CollisionGeometry {
    /// A box with half extents along its own axes.
    Box {
        pose: Isometry3<f64>,
        half_extents: Vector3<f64>,
    },
    /// A cylinder along its own z axis.
    Cylinder {
        pose: Isometry3<f64>,
        radius: f64,
        half_height: f64,
    },
    Sphere {
        center: Point3<f64>,
        radius: f64,
    },
    /// Measured points (from a depth camera), each inflated by `radius`.
    Points {
        points: Vec<Point3<f64>>,
        radius: f64,
    },
}

impl CollisionGeometry {
    /// This geometry moved by a rigid motion.
    pub fn transformed(&self, motion: &Isometry3<f64>) -> CollisionGeometry {
        match self {
            CollisionGeometry::Box { pose, half_extents } => CollisionGeometry::Box {
                pose: motion * pose,
                half_extents: *half_extents,
            },
            CollisionGeometry::Cylinder {
                pose,
                radius,
                half_height,
            } => CollisionGeometry::Cylinder {
                pose: motion * pose,
                radius: *radius,
                half_height: *half_height,
            },
            CollisionGeometry::Sphere { center, radius } => CollisionGeometry::Sphere {
                center: motion * center,
                radius: *radius,
            },
            CollisionGeometry::Points { points, radius } => CollisionGeometry::Points {
                points: points.iter().map(|p| motion * p).collect(),
                radius: *radius,
            },
        }
    }
}

/// An object in the scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Object {
    pub name: String,
    /// The Set-of-Mark number shown to the model in the object-level image.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mark: Option<u32>,
    #[serde(default)]
    pub parts: Vec<Part>,
    /// What the planner must not hit (and, once grasped, carries).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub collision: Vec<CollisionGeometry>,
}

impl Object {
    pub fn part(&self, name: &str) -> Option<&Part> {
        self.parts.iter().find(|p| p.name == name)
    }
}

/// Gripper opening.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GripperState {
    Open,
    Closed,
}

/// The robot as observed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotState {
    /// TCP pose in the base frame (z = approach, y = closing direction).
    pub tcp: Isometry3<f64>,
    pub gripper: GripperState,
    /// Arm joint positions, radians, if recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joints: Option<Vec<f64>>,
}

/// What is in the hand: the paper's observation O1 after the grasp. The
/// object's parts in [`Scene::objects`] are where they are *while held* at
/// `tcp`, so they move rigidly with the TCP from there.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Held {
    pub object: String,
    pub part: String,
    /// TCP pose while holding (normally equal to `RobotState::tcp`).
    pub tcp: Isometry3<f64>,
}

/// A whole scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    /// Name of the base frame, e.g. `panda_link0`.
    pub frame: String,
    pub table: Plane,
    pub objects: Vec<Object>,
    pub robot: RobotState,
    /// None before the grasp: the grasp stage decides it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub held: Option<Held>,
}

/// Result of looking up a part.
#[derive(Clone, Copy, Debug)]
pub struct PartLookup<'a> {
    pub object: &'a Object,
    pub part: &'a Part,
}

impl Scene {
    pub fn object(&self, name: &str) -> Option<&Object> {
        self.objects.iter().find(|o| o.name == name)
    }

    /// Finds `object.part`.
    pub fn part(&self, object: &str, part: &str) -> Option<PartLookup<'_>> {
        let o = self.object(object)?;
        Some(PartLookup {
            object: o,
            part: o.part(part)?,
        })
    }

    /// Finds a part by its Set-of-Mark number.
    pub fn part_by_mark(&self, mark: u32) -> Option<PartLookup<'_>> {
        self.objects
            .iter()
            .flat_map(|o| {
                o.parts
                    .iter()
                    .map(move |p| PartLookup { object: o, part: p })
            })
            .find(|l| l.part.mark == Some(mark))
    }

    /// Finds an object by its Set-of-Mark number.
    pub fn object_by_mark(&self, mark: u32) -> Option<&Object> {
        self.objects.iter().find(|o| o.mark == Some(mark))
    }
}
