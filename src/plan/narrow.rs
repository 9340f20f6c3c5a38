//! Narrow-passage planning problems in the MotionBenchMaker format: the
//! goal inside a cage reached through a window, or between two shelf boards
//! a hand's height apart.
//!
//! Each problem is drawn from its index alone (a seeded [`Rng`]), so a set
//! is reproducible. The cage or shelf is placed at random in front of the
//! arm, a goal TCP pose inside it (approach pointing in through the
//! opening, a random roll within ±10° and tilt within ±5°) is solved by IK
//! from several seeds, and the draw is kept only if the goal is free on the
//! exact shapes and the straight joint-space motion from the start is not:
//! every kept problem needs a real search. The start is the ready pose
//! MotionBenchMaker uses.
//!
//! The problems are written as `sceneNNNN.yaml` and `requestNNNN.yaml`
//! ([`write_problem`]), read back by [`super::moveit`] like any
//! MotionBenchMaker problem, and solved by `copac bench motion`.

use crate::robot::collision::{Checker, ExactChecker, World};
use crate::robot::rng::Rng;
use crate::robot::Robot;
use crate::scene::model::CollisionGeometry;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::fmt::Write;

/// The kinds of narrow passage.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NarrowKind {
    /// A closed box around the goal with a window in the wall facing the arm.
    Cage,
    /// A bookcase whose middle slot is barely taller than the hand.
    Slot,
}

impl NarrowKind {
    /// The folder name of the set, MotionBenchMaker style.
    pub fn set_name(self) -> &'static str {
        match self {
            NarrowKind::Cage => "cage_window_panda",
            NarrowKind::Slot => "shelf_slot_panda",
        }
    }
}

/// A generated problem: obstacles as boxes (pose, half extents), start and
/// goal configurations.
#[derive(Clone, Debug, PartialEq)]
pub struct NarrowProblem {
    pub boxes: Vec<(Isometry3<f64>, Vector3<f64>)>,
    pub start: Vec<f64>,
    pub goal: Vec<f64>,
}

/// MotionBenchMaker's start: the Panda's ready pose.
pub const READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];

/// Wall and board thickness, metres.
const WALL: f64 = 0.01;

/// Draws problem `index` of `kind`; None if no feasible draw was found in
/// the attempts allowed (rare; the caller moves on to the next index).
pub fn generate(robot: &Robot, kind: NarrowKind, index: u64) -> Option<NarrowProblem> {
    let mut rng = Rng::new(0x6e61_7272_6f77 ^ (index << 8) ^ kind as u64);
    for _ in 0..200 {
        let (boxes, goal_tcp) = match kind {
            NarrowKind::Cage => cage(&mut rng),
            NarrowKind::Slot => slot(&mut rng),
        };
        let mut world = World::new(0.0);
        for (k, (pose, half_extents)) in boxes.iter().enumerate() {
            let geometry = CollisionGeometry::Box {
                pose: *pose,
                half_extents: *half_extents,
            };
            world.add(&format!("wall{k}"), &geometry);
        }
        let exact = ExactChecker::new(robot, &world);
        let mut checker = Checker::new(robot, &world);
        let Some(goal) = free_ik(robot, &goal_tcp, &exact, &mut checker, &mut rng) else {
            continue;
        };
        let start = READY.to_vec();
        let mut scratch = Vec::new();
        let straight = super::edge::edge_free(
            &mut checker,
            &start,
            &goal,
            super::edge::PLANNING_RESOLUTION,
            &mut scratch,
        );
        if !straight && checker.is_free(&start) {
            return Some(NarrowProblem { boxes, start, goal });
        }
    }
    None
}

/// A goal configuration for `tcp` that both checkers find free, from the
/// ready pose or random seeds.
fn free_ik(
    robot: &Robot,
    tcp: &Isometry3<f64>,
    exact: &ExactChecker,
    checker: &mut Checker,
    rng: &mut Rng,
) -> Option<Vec<f64>> {
    for attempt in 0..8 {
        let seed: Vec<f64> = if attempt == 0 {
            READY.to_vec()
        } else {
            robot.random_configuration(rng)
        };
        if let Ok(q) = robot.ik_tcp(tcp, &seed) {
            if checker.is_free(&q) && exact.is_free(&q) {
                return Some(q);
            }
        }
    }
    None
}

/// An axis-aligned box from its centre and full size.
fn block(center: [f64; 3], size: [f64; 3]) -> (Isometry3<f64>, Vector3<f64>) {
    (
        Isometry3::translation(center[0], center[1], center[2]),
        Vector3::new(size[0], size[1], size[2]) * 0.5,
    )
}

/// The TCP pointing along +x (into the structure), fingers closing along
/// y, with a small random roll and tilt.
fn inward_tcp(rng: &mut Rng, at: [f64; 3]) -> Isometry3<f64> {
    // TCP z = approach = +x; TCP y (closing) = ±y.
    let base = UnitQuaternion::from_basis_unchecked(&[
        Vector3::new(0.0, 0.0, -1.0),
        Vector3::new(0.0, 1.0, 0.0),
        Vector3::new(1.0, 0.0, 0.0),
    ]);
    let roll =
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), rng.range(-10.0, 10.0).to_radians());
    let tilt =
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), rng.range(-5.0, 5.0).to_radians());
    Isometry3::from_parts(Translation3::new(at[0], at[1], at[2]), tilt * roll * base)
}

/// A cage of inner size 24 × 30 × 22 cm with a window of 22–26 cm × 12–15
/// cm (hand width × hand height) in the wall facing the arm.
fn cage(rng: &mut Rng) -> (Vec<(Isometry3<f64>, Vector3<f64>)>, Isometry3<f64>) {
    let c = [
        rng.range(0.5, 0.65),
        rng.range(-0.3, 0.3),
        rng.range(0.25, 0.55),
    ];
    let (hx, hy, hz) = (0.12, 0.15, 0.11);
    let (wy, wz) = (rng.range(0.22, 0.26) / 2.0, rng.range(0.12, 0.15) / 2.0);
    let front = c[0] - hx - WALL / 2.0;
    let mut boxes = vec![
        block(
            [c[0] + hx + WALL / 2.0, c[1], c[2]],
            [WALL, 2.0 * hy, 2.0 * hz],
        ),
        block(
            [c[0], c[1], c[2] + hz + WALL / 2.0],
            [2.0 * hx + 2.0 * WALL, 2.0 * hy, WALL],
        ),
        block(
            [c[0], c[1], c[2] - hz - WALL / 2.0],
            [2.0 * hx + 2.0 * WALL, 2.0 * hy, WALL],
        ),
        block(
            [c[0], c[1] + hy + WALL / 2.0, c[2]],
            [2.0 * hx + 2.0 * WALL, WALL, 2.0 * hz + 2.0 * WALL],
        ),
        block(
            [c[0], c[1] - hy - WALL / 2.0, c[2]],
            [2.0 * hx + 2.0 * WALL, WALL, 2.0 * hz + 2.0 * WALL],
        ),
    ];
    // The front wall around the window: above, below, left, right.
    boxes.push(block(
        [front, c[1], (c[2] + wz + c[2] + hz) / 2.0],
        [WALL, 2.0 * hy, hz - wz],
    ));
    boxes.push(block(
        [front, c[1], (c[2] - wz + c[2] - hz) / 2.0],
        [WALL, 2.0 * hy, hz - wz],
    ));
    boxes.push(block(
        [front, (c[1] + wy + c[1] + hy) / 2.0, c[2]],
        [WALL, hy - wy, 2.0 * wz],
    ));
    boxes.push(block(
        [front, (c[1] - wy + c[1] - hy) / 2.0, c[2]],
        [WALL, hy - wy, 2.0 * wz],
    ));
    // A table under the cage.
    boxes.push(block(
        [c[0], c[1], c[2] - hz - WALL - 0.01],
        [0.6, 0.8, 0.02],
    ));
    let depth = rng.range(-0.01, 0.03);
    let goal = inward_tcp(rng, [c[0] + depth, c[1], c[2]]);
    (boxes, goal)
}

/// A bookcase 30 cm deep and 70 cm wide with three boards; the middle slot
/// is 13–17 cm tall and the goal is 10–14 cm deep inside it.
fn slot(rng: &mut Rng) -> (Vec<(Isometry3<f64>, Vector3<f64>)>, Isometry3<f64>) {
    let (x0, y, z0) = (
        rng.range(0.45, 0.6),
        rng.range(-0.2, 0.2),
        rng.range(0.2, 0.45),
    );
    let gap = rng.range(0.13, 0.17);
    let (depth, width) = (0.3, 0.7);
    let xc = x0 + depth / 2.0;
    let board = |z: f64| block([xc, y, z], [depth, width, WALL * 2.0]);
    let top = z0 + gap + 2.0 * WALL + 0.25;
    let height = top - (z0 - 0.25);
    let boxes = vec![
        board(z0 - 0.25),
        board(z0),
        board(z0 + gap + 2.0 * WALL),
        board(top),
        block(
            [x0 + depth + WALL / 2.0, y, (top + z0 - 0.25) / 2.0],
            [WALL, width, height],
        ),
        block(
            [xc, y + width / 2.0 + WALL / 2.0, (top + z0 - 0.25) / 2.0],
            [depth, WALL, height],
        ),
        block(
            [xc, y - width / 2.0 - WALL / 2.0, (top + z0 - 0.25) / 2.0],
            [depth, WALL, height],
        ),
    ];
    let inside = rng.range(0.10, 0.14);
    let aside = rng.range(-0.1, 0.1);
    let goal = inward_tcp(rng, [x0 + inside, y + aside, z0 + WALL + gap / 2.0]);
    (boxes, goal)
}

/// The problem as MotionBenchMaker YAML: (scene, request).
pub fn write_problem(problem: &NarrowProblem, robot: &Robot, name: &str) -> (String, String) {
    let mut scene = format!("name: {name}\nworld:\n  collision_objects:\n");
    for (k, (pose, half)) in problem.boxes.iter().enumerate() {
        let t = pose.translation.vector;
        let q = pose.rotation.coords;
        let _ = write!(
            scene,
            "    - id: wall{k}\n      primitives:\n        - type: box\n          dimensions: [{}, {}, {}]\n      primitive_poses:\n        - position: [{}, {}, {}]\n          orientation: [{}, {}, {}, {}]\n",
            2.0 * half.x, 2.0 * half.y, 2.0 * half.z, t.x, t.y, t.z, q.x, q.y, q.z, q.w
        );
    }
    let names = robot.joint_names();
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut request = format!(
        "group_name: panda_arm\nstart_state:\n  joint_state:\n    name: [{}]\n    position: [{}]\ngoal_constraints:\n  - joint_constraints:\n",
        names.join(", "),
        list(&problem.start)
    );
    for (joint, q) in names.iter().zip(&problem.goal) {
        let _ = writeln!(
            request,
            "      - joint_name: {joint}\n        position: {q}"
        );
    }
    (scene, request)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::moveit::{request_problem, scene_world};

    #[test]
    fn problems_round_trip_through_the_motionbenchmaker_reader() {
        let robot = Robot::panda_mbm();
        for kind in [NarrowKind::Cage, NarrowKind::Slot] {
            let p = generate(&robot, kind, 1).expect("a feasible draw");
            let (scene, request) = write_problem(&p, &robot, "test");
            let world = scene_world(&scene, 0.0).unwrap();
            assert_eq!(world.obstacles().len(), p.boxes.len());
            let read = request_problem(&request, &robot).unwrap();
            assert_eq!((read.start, read.goal), (p.start.clone(), p.goal.clone()));
            // The goal is inside: free, but not reachable in a straight line.
            let mut checker = Checker::new(&robot, &world);
            assert!(checker.is_free(&p.goal));
            let mut scratch = Vec::new();
            let resolution = crate::plan::edge::PLANNING_RESOLUTION;
            assert!(!crate::plan::edge::edge_free(
                &mut checker,
                &p.start,
                &p.goal,
                resolution,
                &mut scratch
            ));
        }
    }
}
