//! The exact check with parry: every link's shapes (capsules, boxes,
//! cylinders, spheres, convex hulls) against every obstacle, the
//! self-collision pairs and the attached object, reporting each contact or
//! the smallest clearance.
//!
//! A broad phase keeps it cheap: every shape's world box is compared first,
//! and the exact distance is computed only for pairs whose boxes are closer
//! than a cap. A point cloud (obstacle or carried) is never a list of balls
//! to test one by one: obstacle clouds are queried through their
//! [`PointGrid`] with point-to-shape distances for the points near a shape's
//! box, and a carried cloud goes coarse to fine through its sphere groups.
//!
//! A link judged by its meshes ([`crate::robot::judge`]) is checked on its
//! triangles, with an inside test where surfaces are apart (an obstacle
//! wholly inside a mesh, [`super::mesh_solid`]).
//!
//! A pair counts as a contact when its distance is at most the world's
//! margin (environment) or zero (self-collision). [`super::sweep`] uses the
//! clearance to certify whole straight motions.

use super::bridge;
use super::mesh_solid::{mesh_solid, point_distance, side_distance, MeshSolid};
use super::points::PointGrid;
use super::solid::Solid;
pub use super::tally::Contact;
use super::tally::Rates;
use super::tally::Tally;
use super::world::{placed_shape, plane_invariant, World};
use crate::robot::geometry::{Shape, Sphere};
use crate::robot::judge::judged_geometry;
use crate::robot::kinematics::Frames;
use crate::robot::Robot;
use crate::scene::model::CollisionGeometry;
use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::math::Pose3;
use parry3d_f64::shape::{ConvexPolyhedron, SharedShape};
use std::sync::Arc;

/// Owner of the attached object's shapes.
const ATTACHED: usize = usize::MAX;

struct Part {
    /// Link index, or [`ATTACHED`].
    owner: usize,
    frame: usize,
    /// Shape pose in the chain frame (parry convention applied).
    local: Isometry3<f64>,
    shape: SharedShape,
    /// The shape's own box: centre and half extents in its frame.
    box_centre: Vector3<f64>,
    box_half: Vector3<f64>,
    /// A mesh's inside test (None: a convex shape, solid already).
    solid: Option<Arc<MeshSolid>>,
}

/// A carried point cloud, in the chain frame of the hand.
struct HeldCloud {
    points: Vec<Point3<f64>>,
    radius: f64,
    groups: Vec<(Sphere, std::ops::Range<usize>)>,
}

enum Env {
    /// A bounded shape with its world box.
    Shape {
        pose: Pose3,
        shape: SharedShape,
        lo: Vector3<f64>,
        hi: Vector3<f64>,
    },
    /// `normal · x > offset` is free.
    Plane {
        normal: Vector3<f64>,
        offset: f64,
        pose: Pose3,
        shape: SharedShape,
    },
    Points(Arc<PointGrid>),
}

/// Parry shapes of a robot and a world, built once.
pub struct ExactChecker<'a> {
    robot: &'a Robot,
    world: &'a World,
    parts: Vec<Part>,
    held_cloud: Option<HeldCloud>,
    /// Per obstacle (same index as the world's).
    env: Vec<Env>,
    /// Part pairs checked for self-collision (and attached against arm).
    self_pairs: Vec<(usize, usize)>,
    /// `R[j][f]`: how far a unit of joint j's motion can move any checked
    /// point on chain frame f.
    pub(crate) reach: Vec<Vec<f64>>,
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

fn part(owner: usize, frame: usize, local: Isometry3<f64>, shape: SharedShape) -> Part {
    let aabb = shape.compute_local_aabb();
    let (lo, hi) = (aabb.mins, aabb.maxs);
    Part {
        owner,
        frame,
        local,
        shape,
        box_centre: Vector3::new(lo.x + hi.x, lo.y + hi.y, lo.z + hi.z) * 0.5,
        box_half: Vector3::new(hi.x - lo.x, hi.y - lo.y, hi.z - lo.z) * 0.5,
        solid: None,
    }
}

/// The exact parts of one link: its judged meshes and other elements, or
/// its planning shapes.
fn link_parts(robot: &Robot, i: usize, parts: &mut Vec<Part>) {
    let link = &robot.links[i];
    let convex = |s: &crate::robot::geometry::PlacedShape| {
        let (shape, fix) = parry_shape(&s.shape);
        part(i, link.frame, link.offset * s.pose * fix, shape)
    };
    let Some(judged) = judged_geometry(robot, link) else {
        parts.extend(link.shapes.iter().map(convex));
        return;
    };
    parts.extend(judged.primitives.iter().map(convex));
    for m in &judged.meshes {
        parts.push(match mesh_solid(&m.mesh) {
            Ok((shape, solid)) => {
                let mut p = part(i, link.frame, link.offset * m.pose, shape);
                p.solid = Some(Arc::new(solid));
                p
            }
            // A mesh parry cannot index: its hull.
            Err(_) => convex(&crate::robot::geometry::PlacedShape {
                pose: m.pose,
                shape: Shape::Hull {
                    points: m.mesh.vertices.clone(),
                },
            }),
        });
    }
}

/// A part placed at one configuration.
#[derive(Clone, Copy)]
struct Placed {
    pose: Pose3,
    lo: Vector3<f64>,
    hi: Vector3<f64>,
}

/// Distance between two boxes (0 when they overlap).
fn box_gap(alo: &Vector3<f64>, ahi: &Vector3<f64>, blo: &Vector3<f64>, bhi: &Vector3<f64>) -> f64 {
    let mut d2 = 0.0;
    for k in 0..3 {
        let d = (alo[k] - bhi[k]).max(blo[k] - ahi[k]).max(0.0);
        d2 += d * d;
    }
    d2.sqrt()
}

/// Signed distance from the plane to the nearest corner of a box.
fn plane_gap(normal: &Vector3<f64>, offset: f64, lo: &Vector3<f64>, hi: &Vector3<f64>) -> f64 {
    let c = (lo + hi) * 0.5;
    let h = (hi - lo) * 0.5;
    normal.dot(&c) - normal.abs().dot(&h) - offset
}

impl<'a> ExactChecker<'a> {
    pub fn new(robot: &'a Robot, world: &'a World) -> ExactChecker<'a> {
        let mut parts = Vec::new();
        for i in 0..robot.links.len() {
            link_parts(robot, i, &mut parts);
        }
        let n = robot.dof();
        let mut held_cloud = None;
        if let Some(att) = &world.attached {
            for g in &att.geometry {
                if let CollisionGeometry::Points { points, radius } = g {
                    let spheres = points
                        .iter()
                        .map(|p| Sphere {
                            center: robot.tip_offset * p,
                            radius: *radius,
                        })
                        .collect();
                    let (sorted, groups) =
                        super::world::group_spheres(spheres, super::world::ATTACHED_GROUP_CELL);
                    held_cloud = Some(HeldCloud {
                        points: sorted.iter().map(|s| s.center).collect(),
                        radius: *radius,
                        groups,
                    });
                    continue;
                }
                if let Some(p) = placed_shape(g) {
                    let (shape, fix) = parry_shape(&p.shape);
                    parts.push(part(ATTACHED, n, robot.tip_offset * p.pose * fix, shape));
                }
            }
        }
        let env = world.obstacles.iter().map(env_of).collect();
        let n_links = robot.links.len();
        let mut self_pairs = Vec::new();
        for i in 0..parts.len() {
            for k in i + 1..parts.len() {
                let skip = match (parts[i].owner, parts[k].owner) {
                    (ATTACHED, ATTACHED) => true,
                    (ATTACHED, _) | (_, ATTACHED) => parts[i].frame == parts[k].frame,
                    (a, b) => a == b || robot.allowed[a * n_links + b],
                };
                if !skip {
                    self_pairs.push((i, k));
                }
            }
        }
        ExactChecker {
            reach: super::reach::reach_by_frame(robot, world),
            robot,
            world,
            parts,
            held_cloud,
            env,
            self_pairs,
        }
    }

    pub fn robot(&self) -> &'a Robot {
        self.robot
    }

    fn name(&self, owner: usize) -> String {
        match owner {
            ATTACHED => self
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
        let mut tally = Tally::new(CONTACT_CAP, limit.max(1));
        self.scan(q, &mut tally);
        tally.contacts
    }

    /// Whether `q` has no contact.
    pub fn is_free(&self, q: &[f64]) -> bool {
        self.contacts(q, 1).is_empty()
    }

    /// How long the motion with these `rates` is certainly free from `q`
    /// (in fractions of the motion), from distances exact below `cap`
    /// metres and bounding-box bounds beyond; or the first contact at `q`.
    pub(crate) fn horizon(&self, q: &[f64], rates: &Rates, cap: f64) -> Result<f64, Contact> {
        let mut tally = Tally::new(cap, 1);
        tally.rates = Some(rates);
        self.scan(q, &mut tally);
        match tally.contacts.pop() {
            Some(c) => Err(c),
            None => Ok(tally.horizon),
        }
    }

    fn placed(&self, frames: &[Isometry3<f64>]) -> Vec<Placed> {
        self.parts
            .iter()
            .map(|p| {
                let iso = frames[p.frame] * p.local;
                let r: Matrix3<f64> = *iso.rotation.to_rotation_matrix().matrix();
                let c = r * p.box_centre + iso.translation.vector;
                let h = r.abs() * p.box_half;
                Placed {
                    pose: bridge::pose(&iso),
                    lo: c - h,
                    hi: c + h,
                }
            })
            .collect()
    }

    /// Every pair once, into `tally`; stops when it is full.
    fn scan(&self, q: &[f64], tally: &mut Tally) {
        let mut frames = Frames::default();
        self.robot.fk_frames_into(q, &mut frames);
        let frames = frames.as_slice();
        let placed = self.placed(frames);
        let held_env = self
            .world
            .attached
            .as_ref()
            .is_some_and(|a| a.check_environment);
        let margin = self.world.margin;
        for (i, part) in self.parts.iter().enumerate() {
            let attached = part.owner == ATTACHED;
            if attached && !held_env {
                continue;
            }
            for (j, env) in self.env.iter().enumerate() {
                let o = &self.world.obstacles[j];
                if !o.enabled {
                    continue;
                }
                if let Env::Plane { normal, .. } = env {
                    if !attached && plane_invariant(self.robot, part.frame, normal) {
                        continue;
                    }
                }
                let d = self.part_env(part, &placed[i], env, tally.cap);
                let names = || (self.name(part.owner), o.name.clone());
                if !tally.env(d, margin, part.frame, names) {
                    return;
                }
            }
        }
        for &(i, k) in &self.self_pairs {
            let (a, b) = (&placed[i], &placed[k]);
            let gap = box_gap(&a.lo, &a.hi, &b.lo, &b.hi);
            let (pi, pk) = (&self.parts[i], &self.parts[k]);
            let d = side_distance(
                (&pi.shape, &pi.solid, &a.pose),
                (&pk.shape, &pk.solid, &b.pose),
                gap,
                tally.cap,
            );
            let names = || {
                (
                    self.name(self.parts[i].owner),
                    self.name(self.parts[k].owner),
                )
            };
            let frames = (self.parts[i].frame, self.parts[k].frame);
            if !tally.self_pair(d, frames, names) {
                return;
            }
        }
        if let Some(cloud) = &self.held_cloud {
            self.scan_held_cloud(cloud, &frames[self.robot.dof()], &placed, held_env, tally);
        }
    }

    /// Distance from one placed part to one obstacle (a lower bound of at
    /// least `cap` when they are farther apart).
    fn part_env(&self, part: &Part, at: &Placed, env: &Env, cap: f64) -> f64 {
        match env {
            Env::Shape {
                pose,
                shape,
                lo,
                hi,
            } => {
                let gap = box_gap(&at.lo, &at.hi, lo, hi);
                side_distance(
                    (&part.shape, &part.solid, &at.pose),
                    (shape, &None, pose),
                    gap,
                    cap,
                )
            }
            Env::Plane {
                normal,
                offset,
                pose,
                shape,
            } => {
                let gap = plane_gap(normal, *offset, &at.lo, &at.hi);
                side_distance(
                    (&part.shape, &part.solid, &at.pose),
                    (shape, &None, pose),
                    gap,
                    cap,
                )
            }
            Env::Points(grid) => {
                let Some((glo, ghi)) = grid.aabb() else {
                    return f64::INFINITY;
                };
                let gap = box_gap(&at.lo, &at.hi, &glo, &ghi);
                if gap >= cap {
                    return gap;
                }
                let grow = Vector3::repeat(cap);
                let mut best = cap;
                let rho = grid.radius();
                grid.for_points_near_box(&(at.lo - grow), &(at.hi + grow), |p| {
                    // The box bounds the shape: skip points it proves farther.
                    if ball_box_gap(&p, rho, &at.lo, &at.hi) < best {
                        let d = point_distance(
                            (&part.shape, &part.solid, &at.pose),
                            bridge::point3(&p),
                            best + rho,
                        );
                        best = best.min(d - rho);
                    }
                    best > 0.0
                });
                best
            }
        }
    }

    /// The carried cloud against the environment and the arm, group by
    /// group: a group is opened only when its bound comes within the cap.
    fn scan_held_cloud(
        &self,
        cloud: &HeldCloud,
        hand: &Isometry3<f64>,
        placed: &[Placed],
        held_env: bool,
        tally: &mut Tally,
    ) {
        let margin = self.world.margin;
        let hand_frame = self.robot.dof();
        let held = || self.name(ATTACHED);
        for (bound, range) in &cloud.groups {
            let c = hand * bound.center;
            let points = || range.clone().map(|k| hand * cloud.points[k]);
            if held_env {
                for (j, env) in self.env.iter().enumerate() {
                    let o = &self.world.obstacles[j];
                    if !o.enabled {
                        continue;
                    }
                    let d =
                        ball_env(&c, bound.radius, env, tally.cap, || {
                            Some(points().map(|p| {
                                ball_env(&p, cloud.radius, env, tally.cap, || None::<Single>)
                            }))
                        });
                    if !tally.env(d, margin, hand_frame, || (held(), o.name.clone())) {
                        return;
                    }
                }
            }
            for (i, part) in self.parts.iter().enumerate() {
                if part.owner == ATTACHED || part.frame == self.robot.dof() {
                    continue;
                }
                let at = &placed[i];
                let gap = ball_box_gap(&c, bound.radius, &at.lo, &at.hi);
                let d = if gap >= tally.cap {
                    gap
                } else {
                    points()
                        .map(|p| {
                            let near = ball_box_gap(&p, cloud.radius, &at.lo, &at.hi);
                            if near >= tally.cap {
                                near
                            } else {
                                point_distance(
                                    (&part.shape, &part.solid, &at.pose),
                                    bridge::point3(&p),
                                    tally.cap + cloud.radius,
                                ) - cloud.radius
                            }
                        })
                        .fold(f64::INFINITY, f64::min)
                };
                let frames = (hand_frame, part.frame);
                if !tally.self_pair(d, frames, || (held(), self.name(part.owner))) {
                    return;
                }
            }
        }
    }
}

/// Contacts are listed fully within this distance of the broad phase, m.
const CONTACT_CAP: f64 = 0.01;

/// Distance from a ball to an obstacle. For a group bound, `fine` yields the
/// members' distances when the bound is within `cap` (None: a single ball).
fn ball_env<I: Iterator<Item = f64>>(
    c: &Point3<f64>,
    r: f64,
    env: &Env,
    cap: f64,
    fine: impl FnOnce() -> Option<I>,
) -> f64 {
    let coarse = match env {
        Env::Shape { lo, hi, .. } => ball_box_gap(c, r, lo, hi),
        Env::Plane { normal, offset, .. } => normal.dot(&c.coords) - offset - r,
        Env::Points(grid) => {
            let Some((lo, hi)) = grid.aabb() else {
                return f64::INFINITY;
            };
            ball_box_gap(c, r, &lo, &hi)
        }
    };
    if coarse >= cap {
        return coarse;
    }
    if let Some(members) = fine() {
        return members.fold(f64::INFINITY, f64::min);
    }
    match env {
        Env::Shape { pose, shape, .. } => {
            shape.distance_to_point(pose, bridge::point3(c), true) - r
        }
        Env::Plane { .. } => coarse,
        Env::Points(grid) => grid.clearance(c, cap + r) - r,
    }
}

/// The `fine` of a single ball: no members.
type Single = std::iter::Empty<f64>;

fn ball_box_gap(c: &Point3<f64>, r: f64, lo: &Vector3<f64>, hi: &Vector3<f64>) -> f64 {
    box_gap(&c.coords, &c.coords, lo, hi) - r
}

fn env_of(o: &super::world::Obstacle) -> Env {
    let shape_env = |pose: Pose3, shape: SharedShape| {
        let aabb = shape.compute_aabb(&pose);
        Env::Shape {
            lo: Vector3::new(aabb.mins.x, aabb.mins.y, aabb.mins.z),
            hi: Vector3::new(aabb.maxs.x, aabb.maxs.y, aabb.maxs.z),
            pose,
            shape,
        }
    };
    match &o.solid {
        Solid::Box { rt, t, half } => shape_env(
            bridge::pose(&iso(rt, t)),
            SharedShape::cuboid(half.x, half.y, half.z),
        ),
        Solid::Cylinder {
            rt,
            t,
            radius,
            half_height,
        } => shape_env(
            bridge::cylinder_pose(&iso(rt, t)),
            SharedShape::cylinder(*half_height, *radius),
        ),
        Solid::Ball { center, radius } => shape_env(
            bridge::pose(&Isometry3::translation(center.x, center.y, center.z)),
            SharedShape::ball(*radius),
        ),
        Solid::HalfSpace { normal, offset } => {
            let at = normal * *offset;
            Env::Plane {
                normal: *normal,
                offset: *offset,
                pose: bridge::pose(&Isometry3::translation(at.x, at.y, at.z)),
                shape: SharedShape::halfspace(bridge::vec3(normal)),
            }
        }
        Solid::Points(grid) => Env::Points(grid.clone()),
    }
}

fn iso(rt: &nalgebra::Matrix3<f64>, t: &Vector3<f64>) -> Isometry3<f64> {
    let rotation = UnitQuaternion::from_matrix(&rt.transpose());
    Isometry3::from_parts(Translation3::from(*t), rotation)
}
