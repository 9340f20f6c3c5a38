//! `copac grasp`: choose the grasp of one part and print the filter's counts.
//!
//! Inputs: a scene (any format of [`super::inputs`]; an `.mcap` recording
//! also gives the observation), optionally an observation (`.json`:
//! a serialized [`Observation`]; JSON has no NaN, so write invalid depth as
//! 0) for the sampler and the part masks, and
//! optionally GraspNet candidates (`.npy` / `.json`, see
//! [`crate::grasp::import`]).

use super::inputs::extension;
use super::{read_text, CliError, CliResult, Failure};
use crate::grasp::import::{load_candidates, CandidateFrame};
use crate::grasp::summary::{counts_text, json_summary, text_summary};
use crate::grasp::{
    grasp_stage, GraspConfig, GraspError, Reachability, RobotReach, WorkspaceReach,
};
use crate::robot::Robot;
use crate::scene::model::Scene;
use crate::sensor::observation::Observation;
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct GraspArgs {
    /// Scene: an .mcap recording (RealSense topics, see `copac scene`), or a .json scene model.
    #[arg(long)]
    pub scene: PathBuf,
    /// The grasping part, `object.part`.
    #[arg(long)]
    pub part: String,
    /// RGB-D observation (.json) for the sampler and the part masks; replaces
    /// the one recorded in an .mcap scene.
    #[arg(long)]
    pub observation: Option<PathBuf>,
    /// GraspNet / AnyGrasp candidates (.npy N×17 or .json) instead of the sampler.
    #[arg(long)]
    pub candidates: Option<PathBuf>,
    /// Frame of the candidates: `base`, or `camera` (optical frame of --camera,
    /// default the first view). Overrides what a JSON file declares.
    #[arg(long, value_parser = ["base", "camera"])]
    pub candidates_frame: Option<String>,
    /// Camera whose optical frame camera-frame candidates are in.
    #[arg(long)]
    pub camera: Option<String>,
    /// Reachability test: `ik` (Panda inverse kinematics) or `workspace`
    /// (the arm's reach shell only).
    #[arg(long, default_value = "ik", value_parser = ["ik", "workspace"])]
    pub reach: String,
    /// Sampler RNG seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: GraspArgs) -> CliResult {
    let (object, part) = args
        .part
        .split_once('.')
        .filter(|(o, p)| !o.is_empty() && !p.is_empty() && !p.contains('.'))
        .ok_or_else(|| {
            CliError::new(
                Failure::Usage,
                format!("error: --part must be `object.part`, got {:?}", args.part),
            )
        })?;
    let (scene, recorded) = load_scene(&args.scene)?;
    let observation = match &args.observation {
        Some(path) => Some(load_observation(path)?),
        None => recorded,
    };
    let frame = match (args.candidates_frame.as_deref(), &args.camera) {
        (Some("base"), _) => Some(CandidateFrame::Base),
        (Some(_), camera) | (None, camera @ Some(_)) => {
            Some(CandidateFrame::Camera(camera.clone()))
        }
        (None, None) => None,
    };
    let candidates = match &args.candidates {
        Some(path) => Some(
            load_candidates(path, frame, observation.as_ref())
                .map_err(|e| CliError::input(format!("error: {}: {e}", path.display())))?,
        ),
        None => None,
    };
    let robot;
    let reach: Box<dyn Reachability> = if args.reach == "ik" {
        robot = Robot::panda();
        Box::new(RobotReach::new(
            &robot,
            scene.robot.joints.as_deref().filter(|j| j.len() == 7),
        ))
    } else {
        Box::new(WorkspaceReach::default())
    };
    let mut config = GraspConfig::default();
    config.sampler.seed = args.seed;
    let outcome = grasp_stage(
        &scene,
        observation.as_ref(),
        object,
        part,
        candidates,
        reach.as_ref(),
        &config,
    )
    .map_err(|e| grasp_failure(&e))?;
    if args.json {
        let text = serde_json::to_string_pretty(&json_summary(&args.part, &outcome))
            .map_err(|e| CliError::new(Failure::Internal, format!("error: {e}")))?;
        println!("{text}");
    } else {
        print!("{}", text_summary(&args.part, &outcome));
    }
    Ok(())
}

/// The scene, and the observation when the file records one.
fn load_scene(path: &Path) -> Result<(Scene, Option<Observation>), CliError> {
    let loaded = super::inputs::load_scene_file(path)?;
    for w in &loaded.warnings {
        eprintln!("warning: {}: {w}", path.display());
    }
    Ok((loaded.scene, loaded.observation))
}

fn load_observation(path: &Path) -> Result<Observation, CliError> {
    if extension(path) != "json" {
        return Err(CliError::input(format!(
            "error: {}: an observation must be a .json file",
            path.display()
        )));
    }
    serde_json::from_str(&read_text(path)?).map_err(|e| {
        CliError::input(format!(
            "error: {}:{}:{}: not an observation: {e}",
            path.display(),
            e.line(),
            e.column()
        ))
    })
}

pub(super) fn grasp_failure(e: &GraspError) -> CliError {
    let failure = match e {
        GraspError::UnknownObject { .. } | GraspError::UnknownPart { .. } => Failure::Usage,
        GraspError::AlreadyHolding { .. } | GraspError::NoLabel { .. } => Failure::Input,
        _ => Failure::NoMotion,
    };
    let mut message = format!("error: {e}");
    if let Some(report) = e.report() {
        message.push('\n');
        message.push_str(&counts_text(report));
    }
    CliError::new(failure, message)
}
