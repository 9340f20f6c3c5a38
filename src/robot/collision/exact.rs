//! The exact check with parry: every link's shapes (capsules, boxes,
//! cylinders, spheres, convex hulls) against every obstacle, the
//! self-collision pairs and the attached object, reporting each contact.
//!
//! Slower than the sphere fast path; used to validate planner output and by
//! `copac robot check`. A pair counts as a contact when the distance is below
//! the world's margin (environment) or zero (self-collision).

use super::bridge;
use super::solid::Solid;
use super::world::{placed_shape, plane_invariant, World};
use crate::robot::geometry::{PlacedShape, Shape};
use crate::robot::kinematics::Frames;
use crate::robot::Robot;
use crate::scene::model::CollisionGeometry;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::math::Pose3;
use parry3d_f64::shape::{ConvexPolyhedron, SharedShape};

/// Two things that touch (or come closer than the margin).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Contact {
    pub a: String,
    pub b: String,
    /// Separation in metres (0 when overlapping).
    pub distance: f64,
}

struct Part {
    /// Link index, or usize::MAX for the attached object.
    owner: usize,
    frame: usize,
    /// Shape pose in the chain frame (parry convention applied).
    local: Isometry3<f64>,
    shape: SharedShape,
}

/// Parry shapes of a robot and a world, built once.
pub struct ExactChecker<'a> {
    robot: &'a Robot,
    world: &'a World,
    parts: Vec<Part>,
    env: Vec<(usize, Pose3, SharedShape)>,
}

/// A shape for parry and the local correction of its pose.
fn parry_shape(shape: &Shape) -> (SharedShape, Isometry3<f64>) {
    let z_to_y = Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
    );
    match shape {
        Shape::Sphere { radius } => (SharedShape::ball(*radius), Isometry3::identity()),
        Shape::Capsule { a, b, radius } => (
            SharedShape::capsule(bridge::point3(a), bridge::point3(b), *radius),
            Isometry3::identity(),
        ),
        Shape::Box { half_extents: h } => {
            (SharedShape::cuboid(h.x, h.y, h.z), Isometry3::identity())
        }
        Shape::Cylinder {
            radius,
            half_height,
        } => (SharedShape::cylinder(*half_height, *radius), z_to_y),
        Shape::Hull { points } => {
            let pts: Vec<_> = points.iter().map(bridge::point3).collect();
            match ConvexPolyhedron::from_convex_hull(&pts) {
                Some(hull) => (SharedShape::new(hull), Isometry3::identity()),
                None => {
                    // Degenerate (flat) hull: its bounding box.
                    let mut lo = Point3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY);
                    let mut hi = -lo;
                    for p in points {
                        lo = lo.inf(p);
                        hi = hi.sup(p);
                    }
                    let h = ((hi - lo) * 0.5).map(|v| v.max(1e-4));
                    let c = nalgebra::center(&lo, &hi);
                    (
                        SharedShape::cuboid(h.x, h.y, h.z),
                        Isometry3::translation(c.x, c.y, c.z),
                    )
                }
            }
        }
    }
}

impl<'a> ExactChecker<'a> {
    pub fn new(robot: &'a Robot, world: &'a World) -> ExactChecker<'a> {
        let mut parts = Vec::new();
        for (i, link) in robot.links.iter().enumerate() {
            for s in &link.shapes {
                let (shape, fix) = parry_shape(&s.shape);
                parts.push(Part {
                    owner: i,
                    frame: link.frame,
                    local: link.offset * s.pose * fix,
                    shape,
                });
            }
        }
        if let Some(att) = &world.attached {
            let n = robot.dof();
            for g in &att.geometry {
                let placed: Vec<PlacedShape> = match g {
                    CollisionGeometry::Points { points, radius } => points
                        .iter()
                        .map(|p| PlacedShape {
                            pose: Isometry3::translation(p.x, p.y, p.z),
                            shape: Shape::Sphere { radius: *radius },
                        })
                        .collect(),
                    other => placed_shape(other).into_iter().collect(),
                };
                for p in placed {
                    let (shape, fix) = parry_shape(&p.shape);
                    parts.push(Part {
                        owner: usize::MAX,
                        frame: n,
                        local: robot.tip_offset * p.pose * fix,
                        shape,
                    });
                }
            }
        }
        let mut env = Vec::new();
        for (j, o) in world.obstacles.iter().enumerate() {
            match &o.solid {
                Solid::Box { rt, t, half } => env.push((
                    j,
                    bridge::pose(&iso(rt, t)),
                    SharedShape::cuboid(half.x, half.y, half.z),
                )),
                Solid::Cylinder {
                    rt,
                    t,
                    radius,
                    half_height,
                } => env.push((
                    j,
                    bridge::cylinder_pose(&iso(rt, t)),
                    SharedShape::cylinder(*half_height, *radius),
                )),
                Solid::Ball { center, radius } => env.push((
                    j,
                    bridge::pose(&Isometry3::translation(center.x, center.y, center.z)),
                    SharedShape::ball(*radius),
                )),
                Solid::HalfSpace { normal, offset } => {
                    let at = normal * *offset;
                    env.push((
                        j,
                        bridge::pose(&Isometry3::translation(at.x, at.y, at.z)),
                        SharedShape::halfspace(bridge::vec3(normal)),
                    ))
                }
                Solid::Points(grid) => {
                    for p in grid.points() {
                        env.push((
                            j,
                            bridge::pose(&Isometry3::translation(p.x, p.y, p.z)),
                            SharedShape::ball(grid.radius()),
                        ));
                    }
                }
            }
        }
        ExactChecker {
            robot,
            world,
            parts,
            env,
        }
    }

    fn name(&self, owner: usize) -> String {
        match owner {
            usize::MAX => self
                .world
                .attached
                .as_ref()
                .map(|a| a.name.clone())
                .unwrap_or_default(),
            i => self.robot.links[i].name.clone(),
        }
    }

    /// Every contact at `q` (empty when free). Stops after `limit` contacts.
    pub fn contacts(&self, q: &[f64], limit: usize) -> Vec<Contact> {
        let mut frames = Frames::default();
        self.robot.fk_frames_into(q, &mut frames);
        let poses: Vec<Pose3> = self
            .parts
            .iter()
            .map(|p| bridge::pose(&(frames.as_slice()[p.frame] * p.local)))
            .collect();
        let mut out = Vec::new();
        let margin = self.world.margin;
        let n_links = self.robot.links.len();
        let dist = |pa: &Pose3, a: &SharedShape, pb: &Pose3, b: &SharedShape| {
            parry3d_f64::query::distance(pa, a.0.as_ref(), pb, b.0.as_ref())
                .map(|d| d.distance)
                .unwrap_or(0.0)
        };
        for (i, part) in self.parts.iter().enumerate() {
            let attached = part.owner == usize::MAX;
            let check_env = !attached
                || self
                    .world
                    .attached
                    .as_ref()
                    .is_some_and(|a| a.check_environment);
            if check_env {
                for (j, pose, shape) in &self.env {
                    let o = &self.world.obstacles[*j];
                    if !o.enabled {
                        continue;
                    }
                    if let Solid::HalfSpace { normal, .. } = &o.solid {
                        if !attached && plane_invariant(self.robot, part.frame, normal) {
                            continue;
                        }
                    }
                    let d = dist(&poses[i], &part.shape, pose, shape);
                    if d < margin || d <= 0.0 {
                        out.push(Contact {
                            a: self.name(part.owner),
                            b: o.name.clone(),
                            distance: d.max(0.0),
                        });
                        if out.len() >= limit {
                            return out;
                        }
                    }
                }
            }
            for (k, other) in self.parts.iter().enumerate().skip(i + 1) {
                let skip = match (part.owner, other.owner) {
                    (usize::MAX, usize::MAX) => true,
                    (usize::MAX, _) | (_, usize::MAX) => part.frame == other.frame,
                    (a, b) => a == b || self.robot.allowed[a * n_links + b],
                };
                if skip {
                    continue;
                }
                let d = dist(&poses[i], &part.shape, &poses[k], &other.shape);
                if d <= 0.0 {
                    out.push(Contact {
                        a: self.name(part.owner),
                        b: self.name(other.owner),
                        distance: 0.0,
                    });
                    if out.len() >= limit {
                        return out;
                    }
                }
            }
        }
        out
    }

    /// Whether `q` has no contact.
    pub fn is_free(&self, q: &[f64]) -> bool {
        self.contacts(q, 1).is_empty()
    }
}

fn iso(rt: &nalgebra::Matrix3<f64>, t: &Vector3<f64>) -> Isometry3<f64> {
    let rotation = UnitQuaternion::from_matrix(&rt.transpose());
    Isometry3::from_parts(Translation3::from(*t), rotation)
}
