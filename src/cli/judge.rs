//! `--judge` and `--judge-meshes`: which geometry the exact check of
//! `copac robot check|plan` and `copac bench motion` uses.

use super::{CliError, CliResult};
use crate::robot::{Judge, Robot};
use std::path::PathBuf;

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum JudgeChoice {
    /// The URDF's collision meshes (MoveIt's geometry).
    Meshes,
    /// The planning shapes: capsules, primitives, mesh hulls.
    Shapes,
}

#[derive(clap::Args, Debug, Clone, Default)]
pub struct JudgeArgs {
    /// Geometry of the exact check, which certifies every path and decides the goals the sphere model rejects. Default: `meshes` when the URDF has collision meshes, else `shapes`.
    #[arg(long, value_enum)]
    pub judge: Option<JudgeChoice>,
    /// Judge by the collision meshes of this URDF of the same robot (same links and joints), e.g. a franka_description Panda while planning with the embedded capsule model.
    #[arg(long, value_name = "URDF")]
    pub judge_meshes: Option<PathBuf>,
}

/// Mesh protrusions below this go unmentioned, metres.
const MESH_FIT_NOTE: f64 = 0.0005;

/// Applies the judge options to `robot`, telling on stderr what they did.
pub fn apply(robot: &mut Robot, args: &JudgeArgs) -> CliResult {
    if let Some(path) = &args.judge_meshes {
        if args.judge == Some(JudgeChoice::Shapes) {
            return Err(CliError::input(
                "error: --judge shapes and --judge-meshes contradict each other",
            ));
        }
        let meshes = Robot::from_urdf_file(path)
            .map_err(|e| CliError::input(format!("error: --judge-meshes: {e}")))?;
        let fits = robot.attach_judge_meshes(&meshes).map_err(|e| {
            CliError::input(format!("error: --judge-meshes {}: {e}", path.display()))
        })?;
        eprintln!(
            "judge: the collision meshes of {} ({} links)",
            path.display(),
            fits.len()
        );
        let outside: Vec<String> = fits
            .iter()
            .filter(|f| f.protrusion > MESH_FIT_NOTE)
            .map(|f| format!("{} {:.1} mm", f.link, f.protrusion * 1e3))
            .collect();
        if !outside.is_empty() {
            eprintln!(
                "  meshes reaching outside their link's planning shapes (the sphere model may pass what they touch; such a path fails the judge and is planned again): {}",
                outside.join(", ")
            );
        }
        return Ok(());
    }
    let judge = match args.judge {
        Some(JudgeChoice::Meshes) => Judge::Meshes,
        Some(JudgeChoice::Shapes) => Judge::Shapes,
        None => return Ok(()),
    };
    robot
        .set_judge(judge)
        .map_err(|e| CliError::input(format!("error: --judge: {e}")))
}
