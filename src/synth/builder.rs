//! Building blocks of the procedural objects: the object spec, label
//! allocation, and placed primitives (rods, boxes, discs, tubes).

use super::shapes::{Primitive, Solid};
use crate::scene::model::PartGeometry;
use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};

/// An object before placement.
#[derive(Clone, Debug)]
pub struct ObjectSpec {
    pub name: String,
    /// Label of the object's pixels outside its parts.
    pub body_label: u16,
    /// (part name, label, ground-truth geometry in the object frame).
    pub parts: Vec<(String, u16, PartGeometry)>,
    pub prims: Vec<Primitive>,
    /// Footprint radius for non-overlapping placement, m.
    pub footprint: f64,
    /// Yaw rule: Some((min, max)) turns local +x between min and max rad
    /// (either side) off the radial direction away from the robot, so
    /// heads point away from it; None = free yaw.
    pub head_yaw: Option<(f64, f64)>,
    /// Fixed yaw (rad) and minimum |y| (m), e.g. a drawer facing the robot.
    pub fixed_yaw: Option<f64>,
    pub min_abs_y: f64,
    /// Minimum x (m): keeps a robot-facing front far enough from the
    /// cameras to be seen at a usable angle.
    pub min_x: f64,
}

/// Hands out label ids in order.
pub struct Labels(pub u16);

impl Labels {
    pub fn next(&mut self) -> u16 {
        self.0 += 1;
        self.0
    }
}

pub fn at(x: f64, y: f64, z: f64) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::identity())
}

pub fn rotated(x: f64, y: f64, z: f64, axis: Vector3<f64>, angle: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_axis_angle(&Unit::new_normalize(axis), angle),
    )
}

/// A cylinder whose axis runs from `a` to `b`.
pub fn rod(a: Point3<f64>, b: Point3<f64>, radius: f64, color: [f64; 3], label: u16) -> Primitive {
    let axis = b - a;
    let rot = UnitQuaternion::rotation_between(&Vector3::z(), &axis).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    });
    let c = nalgebra::center(&a, &b);
    Primitive::new(
        Isometry3::from_parts(Translation3::from(c.coords), rot),
        Solid::Cylinder {
            radius,
            half_height: axis.norm() / 2.0,
        },
        color,
        label,
    )
}

pub fn cuboid(pose: Isometry3<f64>, size: [f64; 3], color: [f64; 3], label: u16) -> Primitive {
    Primitive::new(
        pose,
        Solid::Box {
            half: Vector3::new(size[0], size[1], size[2]) / 2.0,
        },
        color,
        label,
    )
}

pub fn disc(
    pose: Isometry3<f64>,
    radius: f64,
    height: f64,
    color: [f64; 3],
    label: u16,
) -> Primitive {
    Primitive::new(
        pose,
        Solid::Cylinder {
            radius,
            half_height: height / 2.0,
        },
        color,
        label,
    )
}

pub fn tube(
    x: f64,
    y: f64,
    z0: f64,
    outer: f64,
    inner: f64,
    height: f64,
    color: [f64; 3],
    label: u16,
) -> Primitive {
    Primitive::new(
        at(x, y, z0 + height / 2.0),
        Solid::Tube {
            outer,
            inner,
            half_height: height / 2.0,
            floor: 0.005,
        },
        color,
        label,
    )
}

pub fn up_surface(x: f64, y: f64, z: f64) -> PartGeometry {
    PartGeometry::Surface {
        center: Point3::new(x, y, z),
        normal: Vector3::z_axis(),
    }
}

pub fn vector(tail: [f64; 3], head: [f64; 3]) -> PartGeometry {
    PartGeometry::Vector {
        tail: Point3::from(tail),
        head: Point3::from(head),
    }
}

/// An object being built.
pub struct Spec(pub ObjectSpec);

impl Spec {
    pub fn new(name: &str, labels: &mut Labels, footprint: f64) -> Self {
        Spec(ObjectSpec {
            name: name.into(),
            body_label: labels.next(),
            parts: Vec::new(),
            prims: Vec::new(),
            footprint,
            head_yaw: Some((0.0, 45f64.to_radians())),
            fixed_yaw: None,
            min_abs_y: 0.0,
            min_x: 0.0,
        })
    }
    pub fn part(&mut self, name: &str, labels: &mut Labels, g: PartGeometry) -> u16 {
        let id = labels.next();
        self.0.parts.push((name.into(), id, g));
        id
    }
    pub fn body(&self) -> u16 {
        self.0.body_label
    }
    pub fn add(&mut self, p: Primitive) {
        self.0.prims.push(p);
    }
    pub fn free_yaw(mut self) -> Self {
        self.0.head_yaw = None;
        self
    }
    pub fn done(self) -> ObjectSpec {
        self.0
    }
}

pub const WOOD: [f64; 3] = [0.55, 0.38, 0.2];
pub const STEEL: [f64; 3] = [0.62, 0.64, 0.68];
pub const DARK: [f64; 3] = [0.2, 0.2, 0.22];
