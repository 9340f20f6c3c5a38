//! The grasp stage on the scene phase's synthetic task scenes.

use copac::grasp::filter::distance_to_part;
use copac::grasp::{grasp_stage, GraspConfig, RobotReach};
use copac::scene::synth;

/// The grasping part of each task (examples/TASKS.md).
const GRASPS: [(&str, &str, &str); 10] = [
    ("hammer_nail", "hammer", "handle"),
    ("find_scissors", "scissors", "handle"),
    ("press_button", "stick", "shaft"),
    ("open_drawer", "drawer", "handle"),
    ("pour_water", "kettle", "handle"),
    ("eraser_drawer", "eraser", "cover"),
    ("flower_vase", "flower", "stem"),
    ("glasses_shelf", "glasses", "frame"),
    ("spoon_cup", "spoon", "handle"),
    ("sweep_nuts", "rasp", "handle"),
];

#[test]
fn zz_synth_report() {
    let robot = copac::robot::Robot::panda();
    for (task, object, part) in GRASPS {
        let t = std::time::Instant::now();
        let out = synth::generate(task, 1).unwrap();
        let gen = t.elapsed();
        let reach = RobotReach::new(&robot, None);
        let id = out.observation.labels.id_of(object, part);
        match grasp_stage(
            &out.ground_truth,
            Some(&out.observation),
            object,
            part,
            None,
            &reach,
            &GraspConfig::default(),
        ) {
            Ok(o) => {
                let geometry = &out.ground_truth.part(object, part).unwrap().part.geometry;
                let c = o.grasp.contacts.unwrap();
                eprintln!("{task}: OK id {id:?} labels {:?} dist {:.3} {:.3} cands {} mask {} reach {} free {} ({:?} gen {:?})", o.grasp.contact_labels, distance_to_part(geometry, &c[0]), distance_to_part(geometry, &c[1]), o.report.candidates, o.report.after_mask(), o.report.reachable, o.report.collision_free, t.elapsed() - gen, gen);
            }
            Err(e) => eprintln!("{task}: ERR {e}"),
        }
    }
}
