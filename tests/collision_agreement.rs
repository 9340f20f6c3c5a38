//! The fast checker never says free where the exact one finds contact, and
//! a swept motion the exact checker certifies has no contact anywhere on it.
//!
//! Scenes are perceived from synthetic recordings (point-cloud obstacles),
//! with and without a carried point cloud. Configurations are drawn two
//! ways: uniformly within the joint limits, and by IK for hand poses close
//! around the objects, so that many of them graze the clouds. Both kinds of
//! answer must occur, or the comparison would prove nothing. The batched
//! check (eight configurations in f32 lanes) is held to the same test.

use copac::perception::recording::from_recording;
use copac::robot::collision::{Checker, ExactChecker, World, LANES};
use copac::robot::rng::Rng;
use copac::robot::Robot;
use copac::scene::model::{CollisionGeometry, Scene};
use copac::sensor::mcap::reader::Recording;
use copac::synth;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use std::path::Path;

fn perceived(task: &str, seed: u64) -> Scene {
    let synth = synth::generate(task, seed).expect("synthetic scene");
    let bytes = synth.to_ros2_bag().expect("bag");
    let recording = Recording::from_bytes(&bytes, Path::new("synth.mcap")).expect("read bag");
    from_recording(&recording, &copac::robot::panda_sensor_options())
        .expect("perceive")
        .scene
}

/// The centre of every object's collision cloud.
fn cloud_centres(scene: &Scene) -> Vec<(String, Point3<f64>)> {
    let mut out = Vec::new();
    for o in &scene.objects {
        for g in &o.collision {
            if let CollisionGeometry::Points { points, .. } = g {
                if points.is_empty() {
                    continue;
                }
                let c =
                    points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / points.len() as f64;
                out.push((o.name.clone(), Point3::from(c)));
            }
        }
    }
    out
}

/// Configurations: half uniform, half reaching for a hand pose within 12 cm
/// of an object's cloud centre, pointing roughly down.
fn configurations(robot: &Robot, scene: &Scene, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = Rng::new(seed);
    let centres = cloud_centres(scene);
    let uniform = |rng: &mut Rng| -> Vec<f64> {
        robot
            .limits()
            .iter()
            .map(|l| rng.range(l.lower, l.upper))
            .collect()
    };
    let mut out = Vec::new();
    while out.len() < n {
        if out.len() % 2 == 0 || centres.is_empty() {
            out.push(uniform(&mut rng));
            continue;
        }
        let (_, c) = &centres[rng.below(centres.len())];
        let offset = Vector3::new(
            rng.range(-0.12, 0.12),
            rng.range(-0.12, 0.12),
            rng.range(-0.02, 0.15),
        );
        let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
        let tilt = UnitQuaternion::from_euler_angles(
            rng.range(-0.5, 0.5),
            rng.range(-0.5, 0.5),
            rng.range(-3.1, 3.1),
        );
        let target = Isometry3::from_parts(Translation3::from(c.coords + offset), down * tilt);
        if let Ok(q) = robot.ik_tcp(&target, &uniform(&mut rng)) {
            out.push(q);
        }
    }
    out
}

/// Fast ⊆ exact on `n` configurations; returns (free, in contact) counts
/// of the exact checker.
fn compare(robot: &Robot, world: &World, configurations: &[Vec<f64>]) -> (usize, usize) {
    let mut fast = Checker::new(robot, world);
    let exact = ExactChecker::new(robot, world);
    let (mut free, mut contact) = (0, 0);
    let mut exact_free = Vec::with_capacity(configurations.len());
    for q in configurations {
        let contacts = exact.contacts(q, 1);
        exact_free.push(contacts.is_empty());
        if contacts.is_empty() {
            free += 1;
        } else {
            contact += 1;
            assert!(
                !fast.is_free(q),
                "the fast checker says free at {q:?}, the exact one finds {contacts:?}"
            );
        }
    }
    batched_agreement(robot, world, configurations, exact_free);
    (free, contact)
}

/// The batched checker on the same configurations, eight at a time:
/// every configuration in exact contact goes into a batch of seven free
/// ones, at each lane in turn, and the batch must be blocked;
/// a batch of free ones called blocked names a lane that is blocked on its
/// own too; the AVX2 and portable kernels agree on every batch.
fn batched_agreement(robot: &Robot, world: &World, qs: &[Vec<f64>], exact_free: Vec<bool>) {
    let mut fast = Checker::new(robot, world);
    let mut portable = Checker::new(robot, world);
    portable.set_avx2(false);
    let mut batch = |flat: &[f64]| {
        let found = fast.first_blocked(flat);
        assert_eq!(found, portable.first_blocked(flat), "kernels differ");
        if let Some(lane) = found {
            let q = &flat[lane * robot.dof()..(lane + 1) * robot.dof()];
            assert_eq!(fast.first_blocked(q), Some(0), "lane {lane} alone");
        }
        found
    };
    // Free for the exact shapes and for the scalar spheres (which reject
    // many near the clouds): the batches a planner finds free.
    let mut scalar = Checker::new(robot, world);
    let free: Vec<&Vec<f64>> = qs
        .iter()
        .zip(&exact_free)
        .filter(|p| *p.1 && scalar.spheres_free(p.0))
        .map(|p| p.0)
        .collect();
    let mut free_batches = 0;
    for chunk in free.chunks(LANES) {
        let flat: Vec<f64> = chunk.iter().flat_map(|q| q.iter().copied()).collect();
        free_batches += batch(&flat).is_none() as usize;
    }
    let mut contacts = 0;
    for (k, q) in qs
        .iter()
        .zip(&exact_free)
        .filter(|p| !*p.1)
        .map(|p| p.0)
        .enumerate()
    {
        let lane = k % LANES;
        let mut rows: Vec<&Vec<f64>> = (0..LANES - 1).map(|i| free[(k + i) % free.len()]).collect();
        rows.insert(lane, q);
        let flat: Vec<f64> = rows.iter().flat_map(|q| q.iter().copied()).collect();
        assert!(
            batch(&flat).is_some(),
            "a batch with a contact at lane {lane} called free: {q:?}"
        );
        contacts += 1;
    }
    assert!(
        free_batches > 3 && contacts > 50,
        "{free_batches} free batches, {contacts} contacts in batches"
    );
}

fn agreement(task: &str) {
    let robot = Robot::panda();
    let scene = perceived(task, 1);
    let world = World::from_scene(&scene, 0.0);
    let qs = configurations(&robot, &scene, 1500, 11);
    let (free, contact) = compare(&robot, &world, &qs);
    assert!(
        free > 100 && contact > 100,
        "{task}: {free} free, {contact} in contact"
    );

    // The same with an object's cloud carried in the hand.
    let (name, centre) = cloud_centres(&scene).into_iter().next().expect("a cloud");
    let grasp = Isometry3::from_parts(
        Translation3::from(centre.coords + Vector3::new(0.0, 0.0, 0.02)),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    );
    let mut carrying = world.clone();
    assert!(carrying.pick_up(&name, &grasp), "{task}: pick up {name}");
    let qs = configurations(&robot, &scene, 1500, 12);
    let (free, contact) = compare(&robot, &carrying, &qs);
    assert!(
        free > 50 && contact > 100,
        "{task} carrying {name}: {free} free, {contact} in contact"
    );
}

#[test]
fn fast_is_conservative_spoon_cup() {
    agreement("spoon_cup");
}

#[test]
fn fast_is_conservative_eraser_drawer() {
    agreement("eraser_drawer");
}

#[test]
fn fast_is_conservative_sweep_nuts() {
    agreement("sweep_nuts");
}

/// Swept motions between free configurations: where the sweep certifies a
/// motion, 400 evenly spaced exact checks along it find no contact; where a
/// dense check finds contact, the sweep fails too.
#[test]
fn sweeps_are_certified() {
    let robot = Robot::panda();
    let scene = perceived("hammer_nail", 2);
    let world = World::from_scene(&scene, 0.0);
    let exact = ExactChecker::new(&robot, &world);
    let free: Vec<Vec<f64>> = configurations(&robot, &scene, 600, 5)
        .into_iter()
        .filter(|q| exact.is_free(q))
        .collect();
    assert!(free.len() > 100, "{} free configurations", free.len());
    let (mut certified, mut blocked) = (0, 0);
    let mut q = Vec::new();
    for pair in free.chunks(2).filter(|c| c.len() == 2) {
        let (a, b) = (&pair[0], &pair[1]);
        let dense_contact = (0..=400).any(|k| {
            let t = k as f64 / 400.0;
            q.clear();
            q.extend(a.iter().zip(b).map(|(x, y)| x + (y - x) * t));
            !exact.is_free(&q)
        });
        match exact.sweep(a, b, copac::plan::validate::VALIDATION_RESOLUTION) {
            Ok(_) => {
                certified += 1;
                assert!(!dense_contact, "certified {a:?} → {b:?} has a contact");
            }
            Err(_) => blocked += 1,
        }
    }
    assert!(
        certified > 5 && blocked > 5,
        "{certified} certified, {blocked} blocked"
    );
}
