//! What a simulation recorded: every object's start and end, a trace of
//! poses, the grasps, the held object's contacts, and the arm's collisions.
//! Plain data; the task predicates ([`super::judge`]) read it.

use crate::scene::model::PartGeometry;
use crate::synth::SynthBody;
use nalgebra::{Isometry3, Vector3};

/// One object (or one piece of a pile) at the start and at the end.
#[derive(Clone, Debug)]
pub struct ObjectRecord {
    pub name: String,
    pub piece: Option<usize>,
    pub initial: Isometry3<f64>,
    pub last: Isometry3<f64>,
    /// The moving link (drawer tray, button cap): where it ended, and how
    /// far along its joint it went at most and at the end, metres (a
    /// button's travel is counted downwards).
    pub link_last: Option<Isometry3<f64>>,
    pub link_travel_max: f64,
    pub link_travel_last: f64,
    /// Linear speed at the end, m/s (the larger of body and link).
    pub speed: f64,
}

impl ObjectRecord {
    /// The rigid motion of the body from start to end.
    pub fn motion(&self) -> Isometry3<f64> {
        self.last * self.initial.inverse()
    }

    /// The motion of the moving link (the body's if it has none).
    pub fn link_motion(&self) -> Isometry3<f64> {
        self.link_last.unwrap_or(self.last) * self.initial.inverse()
    }
}

/// Poses of every object's body (and link) at one instant.
#[derive(Clone, Debug)]
pub struct TraceFrame {
    /// Seconds from the start.
    pub time: f64,
    /// Index-aligned with [`SimOutcome::objects`].
    pub poses: Vec<Isometry3<f64>>,
    pub links: Vec<Option<Isometry3<f64>>>,
    /// What the hand held then.
    pub held: Option<String>,
}

/// The gripper closed on an object (or missed it).
#[derive(Clone, Debug)]
pub struct GraspEvent {
    pub time: f64,
    pub object: String,
    /// Distance from the TCP to the object's surface when closing, metres.
    pub gap: f64,
    pub attached: bool,
}

/// The held object lost: a drawer pulled off its rail's axis.
#[derive(Clone, Debug)]
pub struct Slip {
    pub time: f64,
    pub object: String,
    /// How far the hand was off the joint's axis, metres.
    pub off_axis: f64,
}

/// The first contact of the held object with another one.
#[derive(Clone, Debug)]
pub struct Touch {
    pub time: f64,
    pub held: String,
    /// The other object's name (or `table`).
    pub other: String,
    /// The held object's velocity then, m/s.
    pub velocity: Vector3<f64>,
    /// The held object's pose then.
    pub held_pose: Isometry3<f64>,
}

/// An arm link penetrating something it may not touch.
#[derive(Clone, Debug)]
pub struct ArmCollision {
    pub time: f64,
    pub link: String,
    pub other: String,
    /// Penetration depth, metres.
    pub depth: f64,
}

/// Everything one simulation recorded.
#[derive(Clone, Debug, Default)]
pub struct SimOutcome {
    /// Seconds simulated (the trajectory and the settling time after it).
    pub duration: f64,
    pub objects: Vec<ObjectRecord>,
    pub trace: Vec<TraceFrame>,
    pub grasps: Vec<GraspEvent>,
    pub slips: Vec<Slip>,
    pub touches: Vec<Touch>,
    pub arm_collisions: Vec<ArmCollision>,
    /// What the hand still held at the end.
    pub held_at_end: Option<String>,
}

impl SimOutcome {
    /// The record of a whole object (not a piece).
    pub fn object(&self, name: &str) -> Option<&ObjectRecord> {
        self.objects.iter().find(|o| o.name == name)
    }

    /// Index of an object's record.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.objects.iter().position(|o| o.name == name)
    }

    /// The pieces of a pile.
    pub fn pieces<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a ObjectRecord> + 'a {
        self.objects
            .iter()
            .filter(move |o| o.name == name && o.piece.is_some())
    }
}

/// A part's geometry after a rigid motion of its object (or link).
pub fn part_moved(
    bodies: &[SynthBody],
    object: &str,
    part: &str,
    record: &ObjectRecord,
) -> Option<PartGeometry> {
    let body = bodies.iter().find(|b| b.name == object)?;
    let p = body.parts.iter().find(|p| p.name == part)?;
    let motion = if p.moving {
        record.link_motion()
    } else {
        record.motion()
    };
    Some(p.geometry.transformed(&motion))
}

/// A part's geometry at its start.
pub fn part_initial(bodies: &[SynthBody], object: &str, part: &str) -> Option<PartGeometry> {
    let body = bodies.iter().find(|b| b.name == object)?;
    body.parts
        .iter()
        .find(|p| p.name == part)
        .map(|p| p.geometry.clone())
}

fn pose_json(p: &Isometry3<f64>) -> serde_json::Value {
    let t = p.translation.vector;
    let (r, pi, y) = p.rotation.euler_angles();
    serde_json::json!({
        "xyz_m": [t.x, t.y, t.z],
        "rpy_deg": [r.to_degrees(), pi.to_degrees(), y.to_degrees()],
    })
}

impl SimOutcome {
    /// What happened, as JSON for a person debugging a case (SI units,
    /// angles in degrees); the trace is left out.
    pub fn summary(&self) -> serde_json::Value {
        use serde_json::json;
        json!({
            "duration_s": self.duration,
            "held_at_end": self.held_at_end,
            "grasps": self.grasps.iter().map(|g| json!({
                "time_s": g.time, "object": g.object, "gap_m": g.gap, "attached": g.attached,
            })).collect::<Vec<_>>(),
            "slips": self.slips.iter().map(|s| json!({
                "time_s": s.time, "object": s.object, "off_axis_m": s.off_axis,
            })).collect::<Vec<_>>(),
            "touches": self.touches.iter().map(|t| json!({
                "time_s": t.time, "held": t.held, "other": t.other,
                "velocity_m_s": [t.velocity.x, t.velocity.y, t.velocity.z],
                "held_pose": pose_json(&t.held_pose),
            })).collect::<Vec<_>>(),
            "arm_collisions": self.arm_collisions.iter().map(|c| json!({
                "time_s": c.time, "link": c.link, "other": c.other, "depth_m": c.depth,
            })).collect::<Vec<_>>(),
            // Every 0.25 s: each object's position (m) and tilt from its
            // start (degrees).
            "track": self.trace.iter().step_by(25).map(|f| json!({
                "time_s": f.time,
                "held": f.held,
                "objects": f.poses.iter().zip(&self.objects).map(|(p, o)| json!([
                    o.name,
                    [p.translation.x, p.translation.y, p.translation.z],
                    (p.rotation * o.initial.rotation.inverse()).angle().to_degrees(),
                ])).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
            "objects": self.objects.iter().map(|o| json!({
                "name": o.name, "piece": o.piece,
                "initial": pose_json(&o.initial), "last": pose_json(&o.last),
                "link_travel_max_m": o.link_travel_max, "link_travel_last_m": o.link_travel_last,
                "speed_m_s": o.speed,
            })).collect::<Vec<_>>(),
        })
    }
}
