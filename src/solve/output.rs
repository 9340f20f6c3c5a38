//! Presenting a [`SolveOutcome`]: the readable pose table and report, and the
//! JSON result documented in `docs/result-format.md`.
//!
//! Positions are printed in metres, orientations as a unit quaternion
//! `(x, y, z, w)` and as roll/pitch/yaw in degrees (the extrinsic x-y-z
//! convention of `nalgebra::UnitQuaternion::euler_angles`), residuals in mm
//! or degrees.

use super::{PoseResult, PoseStatus, SolveOutcome};
use crate::scene::model::GripperState;
use crate::solve::targets::{Motion, Origin};
use nalgebra::Isometry3;
use serde_json::{json, Value};
use std::fmt::Write;

fn status_name(s: PoseStatus) -> &'static str {
    match s {
        PoseStatus::Solved => "solved",
        PoseStatus::Unmet => "unmet",
        PoseStatus::Unreachable => "unreachable",
        PoseStatus::Infeasible => "infeasible",
    }
}

fn gripper_name(g: GripperState) -> &'static str {
    match g {
        GripperState::Open => "open",
        GripperState::Closed => "closed",
    }
}

/// How bad a status is: solved < unmet < unreachable < infeasible.
fn severity(s: PoseStatus) -> u8 {
    match s {
        PoseStatus::Solved => 0,
        PoseStatus::Unmet => 1,
        PoseStatus::Unreachable => 2,
        PoseStatus::Infeasible => 3,
    }
}

/// The worst status over all poses (`solved` for a program without poses).
pub fn overall_status(outcome: &SolveOutcome) -> PoseStatus {
    outcome
        .poses
        .iter()
        .map(|p| p.status)
        .fold(PoseStatus::Solved, |worst, s| {
            if severity(s) > severity(worst) {
                s
            } else {
                worst
            }
        })
}

/// Position (m), quaternion (x, y, z, w) and roll/pitch/yaw (degrees).
pub fn pose_parts(tcp: &Isometry3<f64>) -> ([f64; 3], [f64; 4], [f64; 3]) {
    let t = tcp.translation.vector;
    let q = tcp.rotation;
    let (roll, pitch, yaw) = q.euler_angles();
    (
        [t.x, t.y, t.z],
        [q.i, q.j, q.k, q.w],
        [roll.to_degrees(), pitch.to_degrees(), yaw.to_degrees()],
    )
}

fn pose_json(tcp: &Isometry3<f64>) -> Value {
    let (p, q, rpy) = pose_parts(tcp);
    json!({ "position_m": p, "quaternion_xyzw": q, "rpy_deg": rpy })
}

fn motion_name(m: Motion) -> &'static str {
    match m {
        Motion::Free => "free",
        Motion::Linear => "linear",
        Motion::InPlace => "in_place",
    }
}

fn origin_text(o: &Origin) -> String {
    match o {
        Origin::PreGrasp => "pre-grasp".into(),
        Origin::Grasp => "grasp".into(),
        Origin::Lift => "lift".into(),
        Origin::Pose { name } => format!("pose {name}"),
        Origin::Action { pose, text, .. } => format!("{pose}: {text}"),
    }
}

fn pose_result_json(p: &PoseResult) -> Value {
    let label = |i: &usize| {
        p.constraints
            .iter()
            .find(|c| c.index == *i)
            .map(|c| c.label.clone())
            .unwrap_or_default()
    };
    json!({
        "name": p.name,
        "step": p.step,
        "status": status_name(p.status),
        "tcp": pose_json(&p.tcp),
        "gripper": gripper_name(p.gripper),
        "constraints": p.constraints,
        "unmet": p.constraints.iter().filter(|c| c.hard && !c.met).map(|c| c.label.clone()).collect::<Vec<_>>(),
        "far_preferences": p.constraints.iter().filter(|c| c.far_from_target()).map(|c| c.label.clone()).collect::<Vec<_>>(),
        "conflict": p.conflict.iter().map(label).collect::<Vec<_>>(),
        "iterations": p.iterations,
        "start": p.start,
        "rejections": p.rejections,
        "time_us": p.time_us,
    })
}

/// The JSON result. `diagnostics` is the already-converted
/// [`crate::diag::to_json`] of the outcome's diagnostics.
pub fn to_json(outcome: &SolveOutcome, diagnostics: Value) -> Value {
    let waypoints: Vec<Value> = outcome
        .targets
        .waypoints
        .iter()
        .map(|w| {
            json!({
                "origin": w.origin,
                "tcp": pose_json(&w.tcp),
                "motion": motion_name(w.motion),
                "gripper": gripper_name(w.gripper),
                "holding": w.holding,
            })
        })
        .collect();
    json!({
        "format": "copac-result/1",
        "task": outcome.task,
        "status": status_name(overall_status(outcome)),
        "poses": outcome.poses.iter().map(pose_result_json).collect::<Vec<_>>(),
        "waypoints": waypoints,
        "diagnostics": diagnostics,
    })
}

/// The readable table of waypoints and the per-pose report.
pub fn to_text(outcome: &SolveOutcome) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "task: {}", outcome.task);
    let _ = writeln!(
        out,
        "\n{:<28} {:>8} {:>8} {:>8}   {:>7} {:>7} {:>7} {:>7}   {:>7} {:>7} {:>7}  {:<8} gripper",
        "waypoint",
        "x m",
        "y m",
        "z m",
        "qx",
        "qy",
        "qz",
        "qw",
        "roll°",
        "pitch°",
        "yaw°",
        "motion",
    );
    for w in &outcome.targets.waypoints {
        let (p, q, r) = pose_parts(&w.tcp);
        let _ = writeln!(
            out,
            "{:<28} {:>8.4} {:>8.4} {:>8.4}   {:>7.4} {:>7.4} {:>7.4} {:>7.4}   {:>7.1} {:>7.1} {:>7.1}  {:<8} {}",
            origin_text(&w.origin),
            p[0], p[1], p[2], q[0], q[1], q[2], q[3], r[0], r[1], r[2],
            motion_name(w.motion),
            gripper_name(w.gripper)
        );
    }
    for p in &outcome.poses {
        let _ = writeln!(
            out,
            "\npose {}: {} ({} iterations, start {}, {:.0} µs)",
            p.name,
            status_name(p.status),
            p.iterations,
            p.start,
            p.time_us
        );
        for r in &p.rejections {
            let _ = writeln!(out, "  rejected {r}");
        }
        for c in &p.constraints {
            let unit = c.unit_text();
            let strength = match c.weight {
                None => "require".to_string(),
                Some(w) => format!("prefer w={w}"),
            };
            // A preference out of tolerance gave way ("off"); only a hard one is UNMET.
            let verdict = match (c.met, c.hard) {
                (true, _) => "met  ",
                (false, true) => "UNMET",
                (false, false) => "off  ",
            };
            let _ = writeln!(
                out,
                "  {verdict} {:<14} {:>9.3} {unit:<2} (tol {:.1} {unit}) {}",
                strength, c.residual, c.tolerance, c.label
            );
        }
        for c in p.constraints.iter().filter(|c| c.far_from_target()) {
            let _ = writeln!(out, "  warning: {}", c.far_from_target_text());
        }
    }
    let status = overall_status(outcome);
    let _ = writeln!(out, "\nstatus: {}", status_name(status));
    out
}
