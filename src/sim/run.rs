//! Steps the physics along a trajectory and records what happens.
//!
//! One physics step per trajectory sample (1 ms), then a settling time with
//! the arm still. Every step: the arm's kinematic links go to the sample's
//! forward kinematics; the held object follows the TCP rigidly (a drawer's
//! tray only along its rail, and it slips out of the hand if the hand leaves
//! the rail); contacts are scanned for the held object's first touches and
//! for the arm penetrating anything it may not touch. The gripper closes
//! only on an object whose surface is within reach of the TCP; a released
//! object becomes a free body again with zero velocity (the arm is at rest
//! at every gripper action). No randomness: the same inputs give the same
//! outcome.

use super::bridge::{isometry, point3, pose, vector};
use super::build::{build, Joint, Owner, SimWorld};
use super::outcome::*;
use super::schedule::Schedule;
use crate::robot::kinematics::Frames;
use crate::robot::Robot;
use crate::synth::SynthBody;
use nalgebra::{Isometry3, Translation3};
use rapier3d_f64::prelude::*;

/// Everything [`simulate`] can be told.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimOptions {
    /// Seconds simulated after the last sample, the arm still.
    pub settle: f64,
    /// Seconds between trace frames.
    pub trace_period: f64,
    /// The gripper holds an object only if its surface is this close to the
    /// TCP when closing, metres (fingers 4 cm long, closing at the TCP).
    pub grasp_reach: f64,
    /// A drawer slips out of the hand when the hand is this far off its
    /// rail, metres.
    pub slip_distance: f64,
    /// An arm link this deep in something counts as a collision, metres
    /// (0: any contact; a free body pushed by the arm yields, so its
    /// penetration stays small).
    pub penetration: f64,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            settle: 1.5,
            trace_period: 0.01,
            grasp_reach: 0.015,
            slip_distance: 0.02,
            penetration: 0.0,
        }
    }
}

/// The arm is checked for collisions every this many steps (4 ms: the TCP
/// moves at most 1 mm in that time, below the penetration threshold).
const ARM_SCAN_EVERY: usize = 4;

/// The object in the hand.
struct Hold {
    object: usize,
    body: RigidBodyHandle,
    /// The body's pose in the TCP frame.
    offset: Isometry3<f64>,
    /// Set for a drawer: the rail's axis and limits, and the tray's start.
    rail: Option<(Joint, Isometry3<f64>)>,
    previous: Isometry3<f64>,
}

fn link_travel(joint: &Joint, start: &Isometry3<f64>, now: &Isometry3<f64>) -> f64 {
    let d = now.translation.vector - start.translation.vector;
    match joint {
        Joint::Drawer { axis, .. } => d.dot(axis),
        Joint::Button { .. } => -d.z,
    }
}

/// Distance from a point to the nearest collider of a body, metres.
fn body_distance(w: &SimWorld, body: RigidBodyHandle, p: &nalgebra::Point3<f64>) -> f64 {
    let Some(b) = w.physics.bodies.get(body) else {
        return f64::INFINITY;
    };
    b.colliders()
        .iter()
        .filter_map(|h| w.physics.colliders.get(*h))
        .map(|c| c.shape().distance_to_point(c.position(), point3(p), true))
        .fold(f64::INFINITY, f64::min)
}

fn body_pose(w: &SimWorld, body: RigidBodyHandle) -> Isometry3<f64> {
    w.physics
        .bodies
        .get(body)
        .map_or(Isometry3::identity(), |b| isometry(b.position()))
}

fn set_type(w: &mut SimWorld, body: RigidBodyHandle, kind: RigidBodyType) {
    if let Some(b) = w.physics.bodies.get_mut(body) {
        b.set_body_type(kind, true);
        b.set_linvel(Vector::ZERO, true);
        b.set_angvel(AngVector::ZERO, true);
    }
}

/// Runs the schedule in the scene; see the module docs.
pub fn simulate(
    bodies: &[SynthBody],
    robot: &Robot,
    schedule: &Schedule,
    options: &SimOptions,
) -> SimOutcome {
    let mut w = build(bodies, robot);
    let dt = schedule.period;
    w.physics.integration_parameters.dt = dt;
    let n = schedule.positions.len();
    let total = n + (options.settle / dt).round() as usize;
    let trace_every = ((options.trace_period / dt).round() as usize).max(1);
    let link_start: Vec<Option<Isometry3<f64>>> = w
        .objects
        .iter()
        .map(|o| o.link.map(|(h, _)| body_pose(&w, h)))
        .collect();
    let mut travel_max = vec![0.0f64; w.objects.len()];
    let mut out = SimOutcome::default();
    let mut frames = Frames::default();
    let mut hold: Option<Hold> = None;
    // The object the hand failed to take: not retried until the plan moves on.
    let mut refused: Option<String> = None;
    let mut touched: Vec<usize> = Vec::new();
    let mut collided: Vec<(usize, String)> = Vec::new();
    for k in 0..total {
        let t = k as f64 * dt;
        let Some(q) = schedule.positions.get(k.min(n.saturating_sub(1))) else {
            break;
        };
        robot.fk_frames_into(q, &mut frames);
        let f = frames.as_slice();
        for link in &w.arm {
            let at = f.get(link.frame).map_or(link.offset, |fr| fr * link.offset);
            if let Some(b) = w.physics.bodies.get_mut(link.body) {
                if k == 0 {
                    b.set_position(pose(&at), true);
                }
                b.set_next_kinematic_position(pose(&at));
            }
        }
        let tcp = robot.fk_tcp(q);
        let phase = schedule.phase_at(t);
        let want = phase.and_then(|p| p.holding.clone());
        let holding_name = hold.as_ref().map(|h| w.objects[h.object].name.clone());
        if holding_name != want {
            if let Some(h) = hold.take() {
                set_type(&mut w, h.body, RigidBodyType::Dynamic);
                touched.clear();
            }
            if want != refused {
                refused = None;
            }
            if let Some(name) = want.clone().filter(|n| Some(n) != refused.as_ref()) {
                match take(&mut w, &name, &tcp, options, t, &mut out) {
                    Some(h) => hold = Some(h),
                    None => refused = Some(name),
                }
            }
        }
        unfreeze_touched(
            &mut w,
            hold.as_ref().map(|h| h.body),
            k % ARM_SCAN_EVERY == 0,
            phase.map(|p| p.may_touch.as_slice()).unwrap_or(&[]),
        );
        let before = hold.as_ref().map(|h| h.previous);
        if let Some(h) = &mut hold {
            let mut target = tcp * h.offset;
            let mut slipped = None;
            if let Some((Joint::Drawer { axis, min, max }, start)) = &h.rail {
                let d = (target.translation.vector - start.translation.vector).dot(axis);
                let on_rail = Isometry3::from_parts(
                    Translation3::from(start.translation.vector + axis * d.clamp(*min, *max)),
                    start.rotation,
                );
                let off = (target.translation.vector - on_rail.translation.vector).norm();
                if off > options.slip_distance {
                    slipped = Some(off);
                }
                target = on_rail;
            }
            if let Some(off_axis) = slipped {
                let object = w.objects[h.object].name.clone();
                out.slips.push(Slip {
                    time: t,
                    object: object.clone(),
                    off_axis,
                });
                set_type(&mut w, h.body, RigidBodyType::Dynamic);
                refused = Some(object);
                hold = None;
            } else {
                if let Some(b) = w.physics.bodies.get_mut(h.body) {
                    b.set_next_kinematic_position(pose(&target));
                }
                h.previous = target;
            }
        }
        w.physics.step();
        let may_touch = phase.map(|p| p.may_touch.as_slice()).unwrap_or(&[]);
        scan_contacts(
            &w,
            hold.as_ref(),
            before,
            may_touch,
            options,
            t,
            dt,
            k % ARM_SCAN_EVERY == 0,
            &mut touched,
            &mut collided,
            &mut out,
        );
        for (i, o) in w.objects.iter().enumerate() {
            if let (Some((h, joint)), Some(start)) = (o.link, link_start[i]) {
                let travel = link_travel(&joint, &start, &body_pose(&w, h));
                travel_max[i] = travel_max[i].max(travel);
            }
        }
        if k % trace_every == 0 || k + 1 == total {
            out.trace.push(TraceFrame {
                time: t,
                poses: w.objects.iter().map(|o| body_pose(&w, o.body)).collect(),
                links: w
                    .objects
                    .iter()
                    .map(|o| o.link.map(|(h, _)| body_pose(&w, h)))
                    .collect(),
                held: hold.as_ref().map(|h| w.objects[h.object].name.clone()),
            });
        }
    }
    out.duration = total as f64 * dt;
    out.held_at_end = hold.as_ref().map(|h| w.objects[h.object].name.clone());
    let speed = |h: RigidBodyHandle| {
        w.physics
            .bodies
            .get(h)
            .map_or(0.0, |b| vector(b.linvel()).norm())
    };
    out.objects = w
        .objects
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let link_last = o.link.map(|(h, _)| body_pose(&w, h));
            let link_travel_last = match (o.link, link_start[i], link_last) {
                (Some((_, joint)), Some(start), Some(now)) => link_travel(&joint, &start, &now),
                _ => 0.0,
            };
            ObjectRecord {
                name: o.name.clone(),
                piece: o.piece,
                initial: o.initial,
                last: body_pose(&w, o.body),
                link_last,
                link_travel_max: travel_max[i],
                link_travel_last,
                speed: speed(o.body).max(o.link.map_or(0.0, |(h, _)| speed(h))),
            }
        })
        .collect();
    out
}

/// Closes the hand on `name`: held if within reach, else recorded as missed.
fn take(
    w: &mut SimWorld,
    name: &str,
    tcp: &Isometry3<f64>,
    options: &SimOptions,
    t: f64,
    out: &mut SimOutcome,
) -> Option<Hold> {
    let index = w
        .objects
        .iter()
        .position(|o| o.name == name && o.piece.is_none());
    let Some(index) = index else {
        out.grasps.push(GraspEvent {
            time: t,
            object: name.to_string(),
            gap: f64::INFINITY,
            attached: false,
        });
        return None;
    };
    let o = w.objects[index].clone();
    let tcp_point = nalgebra::Point3::from(tcp.translation.vector);
    // A drawer is held by its tray (the handle rides on it).
    let (body, rail) = match o.link {
        Some((h, joint @ Joint::Drawer { .. })) => (h, Some((joint, body_pose(w, h)))),
        _ => (o.body, None),
    };
    let gap = body_distance(w, body, &tcp_point);
    let attached = gap <= options.grasp_reach && (!o.fixed || rail.is_some());
    out.grasps.push(GraspEvent {
        time: t,
        object: name.to_string(),
        gap,
        attached,
    });
    if !attached {
        return None;
    }
    let at = body_pose(w, body);
    w.frozen.retain(|f| *f != body);
    set_type(w, body, RigidBodyType::KinematicPositionBased);
    Some(Hold {
        object: index,
        body,
        offset: tcp.inverse() * at,
        rail,
        previous: at,
    })
}

/// Unfreezes every frozen body that something moving touches: the held
/// object, the arm (except on what the hand is about to take or let go,
/// which the fingers hold still), and free bodies in motion.
fn unfreeze_touched(
    w: &mut SimWorld,
    held: Option<RigidBodyHandle>,
    arm: bool,
    may_touch: &[String],
) {
    if w.frozen.is_empty() {
        return;
    }
    let mut movers: Vec<RigidBodyHandle> = held.into_iter().collect();
    if arm {
        movers.extend(w.arm.iter().map(|l| l.body));
    }
    movers.extend(
        w.physics
            .bodies
            .iter()
            .filter(|(_, b)| b.is_dynamic() && vector(b.linvel()).norm() > 1e-3)
            .map(|(h, _)| h),
    );
    let exempt: Vec<RigidBodyHandle> = w
        .objects
        .iter()
        .filter(|o| may_touch.contains(&o.name))
        .flat_map(|o| std::iter::once(o.body).chain(o.link.map(|(h, _)| h)))
        .collect();
    let arm_bodies: Vec<RigidBodyHandle> = w.arm.iter().map(|l| l.body).collect();
    let mut touched = Vec::new();
    for body in movers {
        let by_arm = arm_bodies.contains(&body);
        let hits = overlaps(w, body, |o| matches!(o, Owner::Object(_)));
        touched.extend(
            hits.into_iter()
                .map(|(_, parent, _)| parent)
                .filter(|p| w.frozen.contains(p) && !(by_arm && exempt.contains(p))),
        );
    }
    for h in touched {
        if w.frozen.contains(&h) {
            w.frozen.retain(|f| *f != h);
            set_type(w, h, RigidBodyType::Dynamic);
        }
    }
}

/// Colliders of other bodies that `body`'s colliders overlap, each with
/// the penetration depth in metres (0 when only touching). An exact query
/// over every collider's bounds, not the contact graph: rapier keeps no
/// contacts between a kinematic body and a fixed one (the held hammer on the
/// nail, the arm on the cabinet).
fn overlaps(
    w: &SimWorld,
    body: RigidBodyHandle,
    wanted: impl Fn(Owner) -> bool,
) -> Vec<(Owner, RigidBodyHandle, f64)> {
    let Some(b) = w.physics.bodies.get(body) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for h in b.colliders() {
        let Some(c) = w.physics.colliders.get(*h) else {
            continue;
        };
        let aabb = c.compute_aabb();
        for (_, other) in w.physics.colliders.iter() {
            let parent = other.parent();
            if parent == Some(body) {
                continue;
            }
            let owner = Owner::decode(other.user_data);
            if !wanted(owner) || !aabb.intersects(&other.compute_aabb()) {
                continue;
            }
            let contact = rapier3d_f64::parry::query::contact(
                c.position(),
                c.shape(),
                other.position(),
                other.shape(),
                0.0,
            );
            if let Ok(Some(k)) = contact {
                out.push((owner, parent.unwrap_or(body), (-k.dist).max(0.0)));
            }
        }
    }
    out
}

/// Records the held object's first touches and the arm's collisions.
#[allow(clippy::too_many_arguments)]
fn scan_contacts(
    w: &SimWorld,
    hold: Option<&Hold>,
    before: Option<Isometry3<f64>>,
    may_touch: &[String],
    options: &SimOptions,
    t: f64,
    dt: f64,
    scan_arm: bool,
    touched: &mut Vec<usize>,
    collided: &mut Vec<(usize, String)>,
    out: &mut SimOutcome,
) {
    let held_object = hold.map(|h| h.object);
    let name_of = |o: Owner| match o {
        Owner::Table => "table".to_string(),
        Owner::Arm(i) => w.arm[i].name.clone(),
        Owner::Object(i) => w.objects[i].name.clone(),
    };
    for (li, link) in w.arm.iter().enumerate().filter(|_| scan_arm) {
        // The base stands on the table; the hand may touch what it holds or
        // is about to take.
        let wanted = |o: Owner| match o {
            Owner::Arm(_) => false,
            Owner::Table => li >= 2,
            Owner::Object(i) => Some(i) != held_object && !may_touch.contains(&w.objects[i].name),
        };
        for (other, _, depth) in overlaps(w, link.body, wanted) {
            let other_name = name_of(other);
            if depth < options.penetration || collided.contains(&(li, other_name.clone())) {
                continue;
            }
            collided.push((li, other_name.clone()));
            out.arm_collisions.push(ArmCollision {
                time: t,
                link: link.name.clone(),
                other: other_name,
                depth,
            });
        }
    }
    let (Some(h), Some(before)) = (hold, before) else {
        return;
    };
    let wanted = |o: Owner| match o {
        Owner::Arm(_) => false,
        Owner::Object(i) => i != h.object && !touched.contains(&i),
        Owner::Table => !touched.contains(&usize::MAX),
    };
    for (other, _, _) in overlaps(w, h.body, wanted) {
        let key = match other {
            Owner::Object(i) => i,
            _ => usize::MAX,
        };
        if touched.contains(&key) {
            continue;
        }
        touched.push(key);
        let now = body_pose(w, h.body);
        out.touches.push(Touch {
            time: t,
            held: w.objects[h.object].name.clone(),
            other: name_of(other),
            velocity: (now.translation.vector - before.translation.vector) / dt,
            held_pose: now,
        });
    }
}
