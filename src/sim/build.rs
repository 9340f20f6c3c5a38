//! The physics world of one synthetic scene: table, objects, arm.
//!
//! Every object of the scene becomes rapier bodies built from its render
//! primitives (boxes, cylinders, open tubes as a floor and a ring of wall
//! boxes). What is fixed and what is free comes from a small catalogue by
//! object name ([`kind_of`]): furniture (drawer cabinet, shelf, the nail's
//! block, the button's base) is fixed; everything else is a free body with a
//! density. A drawer's tray slides on a prismatic joint; a button's cap is a
//! spring-loaded prismatic joint; the nuts of a pile are separate free
//! bodies. The arm's links are kinematic bodies with the robot model's
//! collision shapes.

use super::bridge::{cylinder_pose, point3, pose, vec3};
use crate::robot::geometry::Shape;
use crate::robot::Robot;
use crate::synth::shapes::{Primitive, Solid};
use crate::synth::SynthBody;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::prelude::*;

/// Sliding friction of every contact (wood, plastic and steel on wood).
pub const FRICTION: f64 = 0.6;
/// How far a button's cap travels before it bottoms out, metres.
pub const BUTTON_STROKE: f64 = 0.012;
/// The button's return spring (force-based), N/m and N·s/m.
pub const BUTTON_STIFFNESS: f64 = 300.0;
pub const BUTTON_DAMPING: f64 = 4.0;
/// How far a closed drawer's tray can be pulled out, metres.
pub const DRAWER_TRAVEL: f64 = 0.2;
/// How far an open drawer's tray is already out (matches the generator).
pub const DRAWER_OPEN_OUT: f64 = 0.14;
/// Wall boxes around an open tube.
const TUBE_SEGMENTS: usize = 16;

/// How an object takes part in the simulation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// Does not move (furniture); contacts still recorded.
    Fixed,
    /// A free body of this density, kg/m³.
    Free(f64),
    /// Every primitive its own free body of this density (a pile of nuts).
    Pieces(f64),
}

/// The catalogue: how each object of the ten tasks behaves. Distractors
/// and unknown names are free wooden bodies.
pub fn kind_of(name: &str) -> Kind {
    let base = name.split('_').next().unwrap_or(name);
    match name {
        "wood_block" => return Kind::Fixed,
        _ if base == "drawer" || base == "shelf" || base == "nail" || base == "button" => {
            return Kind::Fixed
        }
        _ => {}
    }
    match base {
        "nuts" => Kind::Pieces(7800.0),
        // Ceramic and glass: heavy walls.
        "vase" | "cup" => Kind::Free(2400.0),
        "funnel" => Kind::Free(1200.0),
        "spoon" | "scissors" | "hammer" | "rasp" => Kind::Free(3000.0),
        _ => Kind::Free(700.0),
    }
}

/// Who owns a collider (kept in the collider's user data).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Owner {
    Table,
    /// Index into [`SimWorld::arm`].
    Arm(usize),
    /// Index into [`SimWorld::objects`].
    Object(usize),
}

impl Owner {
    fn encode(self) -> u128 {
        match self {
            Owner::Table => 0,
            Owner::Arm(i) => 1 + ((i as u128) << 8),
            Owner::Object(i) => 2 + ((i as u128) << 8),
        }
    }

    pub fn decode(data: u128) -> Owner {
        let index = (data >> 8) as usize;
        match data & 0xff {
            1 => Owner::Arm(index),
            2 => Owner::Object(index),
            _ => Owner::Table,
        }
    }
}

/// The joint an object's moving link rides on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Joint {
    /// A drawer's tray: opens along `axis` (base frame), within `[min, max]`
    /// metres of where it started.
    Drawer {
        axis: Vector3<f64>,
        min: f64,
        max: f64,
    },
    /// A button's cap: pressed down along −z, `stroke` metres at most.
    Button { stroke: f64 },
}

/// One simulated object (or one piece of a pile).
#[derive(Clone, Debug)]
pub struct SimObject {
    /// The scene's object name (a piece keeps its pile's name).
    pub name: String,
    /// Which piece of a pile, if it is one.
    pub piece: Option<usize>,
    pub body: RigidBodyHandle,
    /// Pose of `body` at the start (the object's placement pose).
    pub initial: Isometry3<f64>,
    /// The moving link and its joint, if the object has one.
    pub link: Option<(RigidBodyHandle, Joint)>,
    pub fixed: bool,
}

/// One arm link as a kinematic body.
#[derive(Clone, Debug)]
pub struct ArmLink {
    pub name: String,
    /// Chain frame and the link's offset in it (as in `robot::Link`).
    pub frame: usize,
    pub offset: Isometry3<f64>,
    pub body: RigidBodyHandle,
}

/// The whole physics world.
pub struct SimWorld {
    pub physics: PhysicsWorld,
    pub objects: Vec<SimObject>,
    pub arm: Vec<ArmLink>,
    /// Free bodies not yet touched: held still (kinematic) where the cameras
    /// saw them until something touches them, so that a shape of the
    /// generator that would not balance alone (glasses standing on their
    /// temples) does not move before the robot acts.
    pub frozen: Vec<RigidBodyHandle>,
}

fn groups_arm() -> InteractionGroups {
    // Arm links never collide with each other.
    InteractionGroups::new(Group::GROUP_1, !Group::GROUP_1, InteractionTestMode::And)
}

fn types() -> ActiveCollisionTypes {
    // Kinematic against fixed is reported too: a held hammer on the fixed
    // nail, the arm on the cabinet.
    ActiveCollisionTypes::all() - ActiveCollisionTypes::FIXED_FIXED
}

/// Collider shapes of one primitive, each with its pose (base frame).
fn primitive_shapes(p: &Primitive) -> Vec<(Isometry3<f64>, ColliderBuilder)> {
    match &p.solid {
        Solid::Box { half } => vec![(p.pose, ColliderBuilder::cuboid(half.x, half.y, half.z))],
        Solid::Cylinder {
            radius,
            half_height,
        } => vec![(p.pose, ColliderBuilder::cylinder(*half_height, *radius))],
        Solid::Tube {
            outer,
            inner,
            half_height,
            floor,
        } => {
            let mut out = vec![(
                p.pose * Translation3::new(0.0, 0.0, -half_height + floor / 2.0),
                ColliderBuilder::cylinder(floor / 2.0, *outer),
            )];
            let step = std::f64::consts::TAU / TUBE_SEGMENTS as f64;
            let thickness = outer - inner;
            // Wide enough that neighbouring wall boxes overlap: no gaps.
            let half_width = outer * (step / 2.0).tan() * 1.05;
            for k in 0..TUBE_SEGMENTS {
                let a = k as f64 * step;
                let r = (outer + inner) / 2.0;
                let at = Isometry3::from_parts(
                    Translation3::new(r * a.cos(), r * a.sin(), 0.0),
                    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a),
                );
                out.push((
                    p.pose * at,
                    ColliderBuilder::cuboid(thickness / 2.0, half_width, *half_height),
                ));
            }
            out
        }
        Solid::Capsule { a, b, radius } => vec![(
            Isometry3::identity(),
            ColliderBuilder::capsule_from_endpoints(point3(a), point3(b), *radius),
        )],
    }
}

fn is_cylinder(p: &Primitive, index: usize) -> bool {
    // The tube's first shape is its floor disc; cylinders are z-axis in
    // copac and y-axis in rapier.
    matches!(p.solid, Solid::Cylinder { .. })
        || (matches!(p.solid, Solid::Tube { .. }) && index == 0)
}

/// Adds the primitives as colliders of `body`, which sits at `body_pose`.
fn add_primitives(
    world: &mut PhysicsWorld,
    body: RigidBodyHandle,
    body_pose: &Isometry3<f64>,
    prims: &[&Primitive],
    density: f64,
    owner: Owner,
) {
    for p in prims {
        for (i, (at, builder)) in primitive_shapes(p).into_iter().enumerate() {
            let local = body_pose.inverse() * at;
            let placed = if is_cylinder(p, i) {
                cylinder_pose(&local)
            } else {
                pose(&local)
            };
            let collider = builder
                .position(placed)
                .density(density)
                .friction(FRICTION)
                .restitution(0.0)
                .active_collision_types(types())
                .user_data(owner.encode());
            world.insert_collider(collider, Some(body));
        }
    }
}

fn body_builder(fixed: bool, at: &Isometry3<f64>) -> RigidBodyBuilder {
    let b = if fixed {
        RigidBodyBuilder::fixed()
    } else {
        RigidBodyBuilder::dynamic()
            .linear_damping(0.2)
            .angular_damping(0.5)
    };
    b.pose(pose(at))
}

/// Builds the world: a table top at z = 0, the objects, and the arm.
pub fn build(bodies: &[SynthBody], robot: &Robot) -> SimWorld {
    let mut physics = PhysicsWorld::new();
    physics.gravity = vec3(&Vector3::new(0.0, 0.0, -9.81));
    physics.insert_collider(
        ColliderBuilder::cuboid(1.0, 1.0, 0.05)
            .position(pose(&Isometry3::translation(0.4, 0.0, -0.05)))
            .friction(FRICTION)
            .active_collision_types(types())
            .user_data(Owner::Table.encode()),
        None,
    );
    let mut objects = Vec::new();
    for b in bodies {
        let kind = kind_of(&b.name);
        let index = objects.len();
        match kind {
            Kind::Pieces(density) => {
                for (k, p) in b.primitives.iter().enumerate() {
                    let at = p.pose;
                    let body = physics.insert_body(body_builder(false, &at));
                    add_primitives(
                        &mut physics,
                        body,
                        &at,
                        &[p],
                        density,
                        Owner::Object(objects.len()),
                    );
                    objects.push(SimObject {
                        name: b.name.clone(),
                        piece: Some(k),
                        body,
                        initial: at,
                        link: None,
                        fixed: false,
                    });
                }
            }
            Kind::Fixed | Kind::Free(_) => {
                let fixed = kind == Kind::Fixed;
                let density = match kind {
                    Kind::Free(d) => d,
                    _ => 1000.0,
                };
                let (still, moving): (Vec<&Primitive>, Vec<&Primitive>) =
                    b.primitives.iter().partition(|p| !p.moving);
                let body = physics.insert_body(body_builder(fixed, &b.pose));
                add_primitives(
                    &mut physics,
                    body,
                    &b.pose,
                    &still,
                    density,
                    Owner::Object(index),
                );
                let link = (!moving.is_empty()).then(|| {
                    let joint = joint_of(b);
                    let link_body = physics.insert_body(body_builder(false, &b.pose));
                    add_primitives(
                        &mut physics,
                        link_body,
                        &b.pose,
                        &moving,
                        700.0,
                        Owner::Object(index),
                    );
                    physics.insert_impulse_joint(body, link_body, rapier_joint(&joint));
                    (link_body, joint)
                });
                objects.push(SimObject {
                    name: b.name.clone(),
                    piece: None,
                    body,
                    initial: b.pose,
                    link,
                    fixed,
                });
            }
        }
    }
    let mut arm = Vec::new();
    for link in robot.links() {
        if link.shapes.is_empty() {
            continue;
        }
        let body = physics.insert_body(RigidBodyBuilder::kinematic_position_based());
        for placed in &link.shapes {
            let builder =
                match &placed.shape {
                    Shape::Sphere { radius } => Some(ColliderBuilder::ball(*radius)),
                    Shape::Capsule { a, b, radius } => Some(
                        ColliderBuilder::capsule_from_endpoints(point3(a), point3(b), *radius),
                    ),
                    Shape::Box { half_extents: h } => Some(ColliderBuilder::cuboid(h.x, h.y, h.z)),
                    Shape::Cylinder {
                        radius,
                        half_height,
                    } => Some(ColliderBuilder::cylinder(*half_height, *radius)),
                    Shape::Hull { points } => {
                        let pts: Vec<_> = points.iter().map(point3).collect();
                        ColliderBuilder::convex_hull(&pts)
                    }
                };
            let Some(builder) = builder else { continue };
            let at = if matches!(placed.shape, Shape::Cylinder { .. }) {
                cylinder_pose(&placed.pose)
            } else {
                pose(&placed.pose)
            };
            physics.insert_collider(
                builder
                    .position(at)
                    .collision_groups(groups_arm())
                    .active_collision_types(types())
                    .user_data(Owner::Arm(arm.len()).encode()),
                Some(body),
            );
        }
        arm.push(ArmLink {
            name: link.name.clone(),
            frame: link.frame,
            offset: link.offset,
            body,
        });
    }
    let mut frozen = Vec::new();
    for o in &objects {
        let bodies = (!o.fixed)
            .then_some(o.body)
            .into_iter()
            .chain(o.link.map(|(h, _)| h));
        for h in bodies {
            if let Some(b) = physics.bodies.get_mut(h) {
                b.set_body_type(RigidBodyType::KinematicPositionBased, false);
                frozen.push(h);
            }
        }
    }
    SimWorld {
        physics,
        objects,
        arm,
        frozen,
    }
}

/// The joint of an object with moving primitives.
fn joint_of(b: &SynthBody) -> Joint {
    if b.name.starts_with("drawer") {
        let open = b.parts.iter().any(|p| p.name == "interior");
        Joint::Drawer {
            axis: b.pose.rotation * -Vector3::x(),
            min: if open { -DRAWER_OPEN_OUT } else { 0.0 },
            max: if open {
                DRAWER_TRAVEL - DRAWER_OPEN_OUT
            } else {
                DRAWER_TRAVEL
            },
        }
    } else {
        Joint::Button {
            stroke: BUTTON_STROKE,
        }
    }
}

fn rapier_joint(joint: &Joint) -> GenericJoint {
    match joint {
        Joint::Drawer { min, max, .. } => {
            // Both bodies start at the object's pose: the axis in that frame.
            let axis = vec3(&-Vector3::x());
            PrismaticJointBuilder::new(axis)
                .limits([*min, *max])
                .contacts_enabled(false)
                .build()
                .into()
        }
        Joint::Button { stroke } => PrismaticJointBuilder::new(vec3(&Vector3::z()))
            .limits([-stroke, 0.0])
            .motor_model(MotorModel::ForceBased)
            .motor_position(0.0, BUTTON_STIFFNESS, BUTTON_DAMPING)
            .contacts_enabled(false)
            .build()
            .into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn owners_round_trip_through_user_data() {
        for o in [Owner::Table, Owner::Arm(7), Owner::Object(12)] {
            assert_eq!(Owner::decode(o.encode()), o);
        }
    }

    #[test]
    fn the_catalogue_fixes_furniture_only() {
        assert_eq!(kind_of("drawer"), Kind::Fixed);
        assert_eq!(kind_of("wood_block"), Kind::Fixed);
        assert!(matches!(kind_of("spoon"), Kind::Free(_)));
        assert!(matches!(kind_of("block_2"), Kind::Free(_)));
        assert!(matches!(kind_of("nuts"), Kind::Pieces(_)));
    }
}
