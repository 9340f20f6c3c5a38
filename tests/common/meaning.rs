//! Independent checks of what a solved task means, recomputed from the
//! target TCPs and the scene geometry alone (never from the solver's loss):
//! the held object is where `waypoint.tcp · held.tcp⁻¹` puts it.

use copac::scene::model::{GripperState, PartGeometry, Scene};
use copac::solve::targets::{Origin, Waypoint};
use copac::solve::SolveOutcome;
use nalgebra::{Point3, Vector3};

const MM: f64 = 1e-3;

struct View<'a> {
    scene: &'a Scene,
    waypoints: &'a [Waypoint],
}

impl View<'_> {
    fn geometry(&self, object: &str, part: &str, waypoint: usize) -> PartGeometry {
        let g = &self
            .scene
            .part(object, part)
            .unwrap_or_else(|| panic!("{object}.{part}"))
            .part
            .geometry;
        let held = self.scene.held.as_ref().expect("held");
        if held.object == object {
            g.transformed(&(self.waypoints[waypoint].tcp * held.tcp.inverse()))
        } else {
            g.clone()
        }
    }
    fn point(&self, object: &str, part: &str, head: bool, w: usize) -> Point3<f64> {
        match self.geometry(object, part, w) {
            PartGeometry::Vector { head: h, tail } => {
                if head {
                    h
                } else {
                    nalgebra::center(&h, &tail)
                }
            }
            PartGeometry::Surface { center, .. } => center,
        }
    }
    fn dir(&self, object: &str, part: &str, w: usize) -> Vector3<f64> {
        self.geometry(object, part, w).direction().into_inner()
    }
}

fn near(what: &str, got: f64, want: f64, tol: f64) -> Result<(), String> {
    if (got - want).abs() <= tol {
        Ok(())
    } else {
        Err(format!("{what}: {got:.5} but want {want:.5} ± {tol}"))
    }
}

fn degrees(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.angle(b).to_degrees()
}

fn horizontal(v: &Vector3<f64>) -> f64 {
    (90.0 - degrees(v, &Vector3::z())).abs()
}

/// Checks the geometric meaning of `stem`'s result. The first waypoint is
/// the solved pose; later ones follow its actions.
pub fn check(stem: &str, scene: &Scene, outcome: &SolveOutcome) -> Result<(), String> {
    let w = &outcome.targets.waypoints;
    if !matches!(w.first().map(|w| &w.origin), Some(Origin::Pose { .. })) {
        return Err("the first waypoint is not a pose".into());
    }
    let v = View {
        scene,
        waypoints: w,
    };
    let last = w.len() - 1;
    let z = Vector3::z();
    match stem {
        "hammer_nail" => {
            let face = v.point("hammer", "face", false, 0);
            let nail = v.point("nail", "head", false, 0);
            near(
                "face normal vs nail normal (deg)",
                degrees(&v.dir("hammer", "face", 0), &v.dir("nail", "head", 0)),
                180.0,
                0.5,
            )?;
            near(
                "face off the nail axis (m)",
                (face - nail).xy().norm(),
                0.0,
                MM,
            )?;
            near("face above the nail head (m)", face.z - nail.z, 0.05, MM)?;
            near(
                "face after the stroke (m)",
                v.point("hammer", "face", false, 1).z - nail.z,
                -0.01,
                MM,
            )?;
        }
        "find_scissors" => {
            near(
                "blades vs table (deg)",
                horizontal(&v.dir("scissors", "blades", 0)),
                0.0,
                0.5,
            )?;
            near(
                "handle height (m)",
                v.point("scissors", "handle", false, 0).z,
                0.20,
                MM,
            )?;
        }
        "press_button" => {
            let head = v.point("stick", "shaft", true, 0);
            let top = v.point("button", "top", false, 0);
            near(
                "shaft vs down (deg)",
                degrees(&v.dir("stick", "shaft", 0), &-z),
                0.0,
                0.5,
            )?;
            near(
                "shaft head off the button axis (m)",
                (head - top).xy().norm(),
                0.0,
                MM,
            )?;
            near("shaft head above the button (m)", head.z - top.z, 0.05, MM)?;
            near(
                "shaft head after pressing (m)",
                v.point("stick", "shaft", true, 1).z - top.z,
                -0.01,
                MM,
            )?;
        }
        "open_drawer" => {
            let before = scene
                .part("drawer", "handle")
                .expect("handle")
                .part
                .geometry
                .center();
            let after = v.point("drawer", "handle", false, 0);
            near(
                "pull along −x (m)",
                (after - before - Vector3::new(-0.10, 0.0, 0.0)).norm(),
                0.0,
                MM,
            )?;
            let held = scene.held.as_ref().expect("held");
            near(
                "drawer turn (deg)",
                w[0].tcp.rotation.angle_to(&held.tcp.rotation).to_degrees(),
                0.0,
                0.5,
            )?;
        }
        "pour_water" => {
            let tip = v.point("kettle", "spout", true, 0);
            let mouth = v.point("funnel", "mouth", false, 0);
            near(
                "spout tip to 5 cm above the mouth (m)",
                (tip - mouth - 0.05 * z).norm(),
                0.0,
                MM,
            )?;
            if last > 0 {
                near(
                    "the pour keeps the TCP (m)",
                    (w[last].tcp.translation.vector - w[0].tcp.translation.vector).norm(),
                    0.0,
                    MM,
                )?;
                let spout_drop = v.point("kettle", "spout", true, last).z - tip.z;
                if spout_drop >= 0.0 {
                    return Err(format!(
                        "pouring should lower the spout tip, it moved {spout_drop:.3} m"
                    ));
                }
            }
        }
        "eraser_drawer" => {
            let body = v.point("eraser", "body", false, 0);
            let inside = v.point("drawer", "interior", false, 0);
            near(
                "eraser to 5 cm above the drawer bottom (m)",
                (body - inside - 0.05 * z).norm(),
                0.0,
                MM,
            )?;
            if w[last].gripper != GripperState::Open {
                return Err("the gripper should end open".into());
            }
        }
        "flower_vase" => {
            let head = v.point("flower", "stem", true, 0);
            let mouth = v.point("vase", "mouth", false, 0);
            near(
                "stem vs down (deg)",
                degrees(&v.dir("flower", "stem", 0), &-z),
                0.0,
                0.5,
            )?;
            near(
                "stem end to 5 cm above the mouth (m)",
                (head - mouth - 0.05 * z).norm(),
                0.0,
                MM,
            )?;
            near(
                "stem end inside the vase (m)",
                v.point("flower", "stem", true, 1).z - mouth.z,
                -0.02,
                MM,
            )?;
            if w[last].gripper != GripperState::Open {
                return Err("the gripper should end open".into());
            }
        }
        "glasses_shelf" => {
            let lenses = v.point("glasses", "lenses", false, 0);
            let top = v.point("shelf", "top", false, 0);
            near(
                "lenses to 5 cm above the shelf (m)",
                (lenses - top - 0.05 * z).norm(),
                0.0,
                MM,
            )?;
            near(
                "frame vs table (deg)",
                horizontal(&v.dir("glasses", "frame", 0)),
                0.0,
                0.5,
            )?;
        }
        "spoon_cup" => {
            let head = v.point("spoon", "handle", true, 0);
            let rim = v.point("cup", "rim", false, 0);
            let tilt = degrees(&v.dir("spoon", "handle", 0), &-z);
            // The solver enforces hard rows to 10⁻³ of their tolerance (0.0005°).
            if tilt > 3.0 + 1e-3 {
                return Err(format!("spoon tilted {tilt:.3}° from straight down"));
            }
            near(
                "bowl end to 5 cm above the rim (m)",
                (head - rim - 0.05 * z).norm(),
                0.0,
                MM,
            )?;
            near(
                "bowl end inside the cup (m)",
                v.point("spoon", "handle", true, 1).z - rim.z,
                -0.02,
                MM,
            )?;
        }
        "sweep_nuts" => {
            let blade = v.point("rasp", "blade", false, 0);
            let pile = v.point("nuts", "pile", false, 0);
            near(
                "blade vs table (deg)",
                horizontal(&v.dir("rasp", "blade", 0)),
                0.0,
                0.5,
            )?;
            near("blade height (m)", blade.z, 0.02, MM)?;
            if blade.y >= pile.y {
                return Err("the blade should start on the right (−y) of the pile".into());
            }
            if v.point("rasp", "blade", false, last).y <= pile.y {
                return Err("the sweep should carry the blade past the pile".into());
            }
        }
        other => return Err(format!("no check for {other}")),
    }
    Ok(())
}

/// Solves `program`, records every pose that is not solved and every
/// meaning check that fails in `failures`, and returns the outcome.
pub fn solve_and_check(
    stem: &str,
    program: &copac::check::hir::Program,
    scene: &Scene,
    failures: &mut Vec<String>,
) -> Option<SolveOutcome> {
    use copac::solve::{solve_program, PoseStatus, SolveOptions};
    let out = match solve_program(program, scene, &SolveOptions::default()) {
        Ok(out) => out,
        Err(e) => {
            failures.push(format!("{stem}: {e:?}"));
            return None;
        }
    };
    for p in out.poses.iter().filter(|p| p.status != PoseStatus::Solved) {
        failures.push(format!(
            "{stem}: pose {} is {:?}: {:?}",
            p.name, p.status, p.constraints
        ));
    }
    if let Err(e) = check(stem, scene, &out) {
        failures.push(format!("{stem}: {e}"));
    }
    Some(out)
}
