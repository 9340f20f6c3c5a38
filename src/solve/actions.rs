//! Subsequent actions (paper appendix, table IV) as rigid motions of the TCP.
//!
//! "down x" is −x along world z; "forward x" is along the gripper's approach
//! axis (TCP z) as it is at that moment; a rotation turns the end effector
//! about its approach axis through the TCP; open and close only change the
//! gripper. Whatever is held moves with the TCP; after `open` it stays put.

use crate::check::hir::{Action, GripperAxis};
use crate::ir::StartState;
use crate::scene::model::GripperState;
use crate::solve::targets::Motion;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// What one action does.
#[derive(Clone, Debug, PartialEq)]
pub struct ActionEffect {
    /// The base-frame motion applied to the TCP (identity for gripper actions).
    pub motion: Isometry3<f64>,
    pub kind: Motion,
    pub text: String,
}

fn centimetres(distance: f64) -> String {
    let cm = distance * 100.0;
    if (cm - cm.round()).abs() < 1e-9 {
        format!("{cm:.0} cm")
    } else {
        format!("{cm:.2} cm")
    }
}

fn world_direction_name(d: &Vector3<f64>) -> Option<&'static str> {
    let names = [
        (Vector3::z(), "up"),
        (-Vector3::z(), "down"),
        (Vector3::y(), "left"),
        (-Vector3::y(), "right"),
        (Vector3::x(), "forward (world +x)"),
        (-Vector3::x(), "backward (world −x)"),
    ];
    names
        .iter()
        .find(|(v, _)| (v - d).norm() < 1e-9)
        .map(|(_, n)| *n)
}

/// The effect of `action` taken with the TCP at `tcp`. `None` if the action
/// has a non-finite or zero direction.
pub fn effect(action: &Action, tcp: &Isometry3<f64>) -> Option<ActionEffect> {
    let linear = |v: Vector3<f64>, text: String| {
        v.iter().all(|x| x.is_finite()).then(|| ActionEffect {
            motion: Isometry3::from_parts(Translation3::from(v), UnitQuaternion::identity()),
            kind: Motion::Linear,
            text,
        })
    };
    match action {
        Action::MoveWorld {
            direction,
            distance,
        } => {
            let d = Vector3::from(*direction);
            let unit = d.try_normalize(1e-12)?;
            let name = world_direction_name(&unit)
                .map(str::to_string)
                .unwrap_or_else(|| format!("along [{:.3}, {:.3}, {:.3}]", unit.x, unit.y, unit.z));
            linear(
                unit * *distance,
                format!("move {name} {}", centimetres(*distance)),
            )
        }
        Action::MoveGripper {
            axis,
            sign,
            distance,
        } => {
            let (local, name) = match (axis, *sign >= 0.0) {
                (GripperAxis::Approach, true) => (Vector3::z(), "forward"),
                (GripperAxis::Approach, false) => (-Vector3::z(), "back"),
                (GripperAxis::Closing, true) => (Vector3::y(), "along +closing"),
                (GripperAxis::Closing, false) => (-Vector3::y(), "along −closing"),
                (GripperAxis::Normal, true) => (Vector3::x(), "along +normal"),
                (GripperAxis::Normal, false) => (-Vector3::x(), "along −normal"),
            };
            linear(
                tcp.rotation * local * *distance,
                format!("move {name} {}", centimetres(*distance)),
            )
        }
        Action::Rotate { angle } => {
            if !angle.is_finite() {
                return None;
            }
            let turn = Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), *angle),
            );
            Some(ActionEffect {
                motion: tcp * turn * tcp.inverse(),
                kind: Motion::Linear,
                text: format!("rotate {:.0}°", angle.to_degrees()),
            })
        }
        Action::Open => Some(ActionEffect {
            motion: Isometry3::identity(),
            kind: Motion::InPlace,
            text: "open gripper".into(),
        }),
        Action::Close => Some(ActionEffect {
            motion: Isometry3::identity(),
            kind: Motion::InPlace,
            text: "close gripper".into(),
        }),
    }
}

/// Applies an effect to the state: the TCP (and what it holds) moves; the
/// gripper opens or closes.
pub fn apply(
    action: &Action,
    effect: &ActionEffect,
    state: &mut StartState,
    gripper: &mut GripperState,
) {
    state.tcp = effect.motion * state.tcp;
    if state.holding {
        state.object_motion = effect.motion * state.object_motion;
    }
    match action {
        Action::Open => {
            *gripper = GripperState::Open;
            state.holding = false;
        }
        Action::Close => *gripper = GripperState::Closed,
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forward_follows_the_approach_axis_and_rotate_keeps_the_tcp() {
        // TCP pointing down (approach = −z).
        let tcp = Isometry3::from_parts(
            Translation3::new(0.5, 0.0, 0.3),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
        );
        let forward = Action::MoveGripper {
            axis: GripperAxis::Approach,
            sign: 1.0,
            distance: 0.02,
        };
        let e = effect(&forward, &tcp).expect("finite");
        let moved = e.motion * tcp;
        assert!((moved.translation.vector - Vector3::new(0.5, 0.0, 0.28)).norm() < 1e-12);
        let rotate = Action::Rotate {
            angle: std::f64::consts::PI,
        };
        let e = effect(&rotate, &tcp).expect("finite");
        let turned = e.motion * tcp;
        assert!((turned.translation.vector - tcp.translation.vector).norm() < 1e-12);
        let approach = turned.rotation * Vector3::z();
        assert!((approach - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
        let closing = turned.rotation * Vector3::y();
        assert!((closing + tcp.rotation * Vector3::y()).norm() < 1e-12);
        let down = Action::MoveWorld {
            direction: [0.0, 0.0, -1.0],
            distance: 0.06,
        };
        assert_eq!(
            effect(&down, &tcp).map(|e| e.text),
            Some("move down 6 cm".to_string())
        );
    }
}
