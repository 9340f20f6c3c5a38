//! `copac plan` (the default command) and `copac ir`.
//!
//! `copac plan FILE --scene S [--json] [-o OUT]` runs the whole job
//! ([`crate::pipeline`]): it checks the program (copa, a fenced answer or a
//! CoPa-format response) against the scene (YAML, JSON or an MCAP
//! recording), runs the grasp stage when nothing is held yet, solves every
//! pose block and plans the Panda trajectory. It prints the waypoint table,
//! the grasp and pose reports and the trajectory summary (or the JSON result
//! of `docs/result-format.md`). `-o` writes the result to a file atomically
//! instead of printing it; `--trajectory` and `--mcap` write the trajectory
//! JSON and a Foxglove results file, also atomically, and only on success.
//!
//! Exit codes: 1 program errors, 3 a pose unmet/infeasible/unreachable,
//! 4 bad input, 5 no grasp or no motion.
//! `copac ir FILE --scene S` prints the loss graph of every pose block.

use super::{read_text, write_atomic, CliError, CliResult, Failure};
use crate::check::hir;
use crate::diag::render_text;
use crate::pipeline::{self, JobError, JobOptions, JobResult};
use crate::robot::Robot;
use crate::scene::model::Scene;
use crate::solve::{self, SolveError, SolveOptions};
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct PlanArgs {
    /// The program: a .copa file, a chatty answer with a ```copa fence, or a CoPa-format response.
    pub file: PathBuf,
    /// The scene: .yaml (docs/scene-format.md), .json (scene model) or .mcap recording (docs/recordings.md).
    #[arg(long)]
    pub scene: PathBuf,
    /// Print the JSON result instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Write the result to this file (atomically) instead of stdout.
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    /// Try every deterministic start and keep the best solution.
    #[arg(long)]
    pub all_starts: bool,
    /// Robot model (URDF); default: the built-in Panda.
    #[arg(long)]
    pub robot: Option<PathBuf>,
    /// GraspNet / AnyGrasp candidates (.npy N×17 or .json, base frame or the first camera's) for the grasp stage.
    #[arg(long)]
    pub candidates: Option<PathBuf>,
    /// Solve the poses only; plan no trajectory.
    #[arg(long)]
    pub no_motion: bool,
    /// Clearance between the robot and obstacles in free motions, metres.
    #[arg(long, default_value_t = 0.0)]
    pub margin: f64,
    /// Also write the joint trajectory as JSON to this file (waypoints and
    /// 1 kHz samples; docs/trajectory-format.md).
    #[arg(long)]
    pub trajectory: Option<PathBuf>,
    /// Also write the 1 kHz samples as CSV, for a libfranka joint-position
    /// motion generator (docs/trajectory-format.md).
    #[arg(long, value_name = "FILE")]
    pub franka_csv: Option<PathBuf>,
    /// Also write a Foxglove results MCAP (cloud, parts, poses, robot motion, trajectory).
    #[arg(long)]
    pub mcap: Option<PathBuf>,
    /// Add the time of every stage (decode, perception, check, grasp, solve, plan, re-check) to the output.
    #[arg(long)]
    pub timings: bool,
    /// Also draw the first grasp stage's chosen grasp on its part over a camera image, as PNG
    /// (needs an .mcap recording).
    #[arg(long, value_name = "PNG")]
    pub grasp_image: Option<PathBuf>,
    /// Camera view index of --grasp-image.
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub grasp_view: usize,
    /// How a recording is read and segmented (--segmenter, --segment-option, cameras).
    #[command(flatten)]
    pub sensors: super::scene::SensorArgs,
}

#[derive(clap::Args, Debug)]
pub struct IrArgs {
    pub file: PathBuf,
    #[arg(long)]
    pub scene: PathBuf,
}

fn display(path: &Path) -> String {
    path.display().to_string()
}

/// Loads a scene of any supported format (see [`super::inputs`]).
pub fn load_scene(path: &Path) -> Result<Scene, CliError> {
    Ok(super::inputs::load_scene_file(path)?.scene)
}

/// Reads and checks the program (copa, a fenced answer or a CoPa-format
/// response) against the scene. Returns the program and the text its spans
/// point into.
fn load_program(path: &Path, scene: &Scene) -> Result<(hir::Program, String), CliError> {
    let text = read_text(path)?;
    let name = display(path);
    let loaded = crate::check::load(&name, &text, Some(scene));
    let rendered = render_text(&name, &loaded.source, &loaded.diagnostics);
    match loaded.program {
        Some(program) if !crate::diag::has_errors(&loaded.diagnostics) => {
            if !loaded.diagnostics.is_empty() {
                eprint!("{rendered}");
            }
            Ok((program, loaded.source))
        }
        _ => Err(CliError::new(Failure::Diagnostics, rendered)),
    }
}

fn solve_error(name: &str, text: &str, e: SolveError) -> CliError {
    match e {
        SolveError::Program(diags) => {
            CliError::new(Failure::Diagnostics, render_text(name, text, &diags))
        }
    }
}

fn job_error(name: &str, text: &str, e: JobError) -> CliError {
    match e {
        JobError::Program(diags) => {
            CliError::new(Failure::Diagnostics, render_text(name, text, &diags))
        }
        JobError::Grasp { span, error, .. } => {
            let mut cli = super::grasp::grasp_failure(&error);
            let d = crate::diag::Diagnostic::error(
                "copac::no-grasp",
                error.to_string(),
                span,
                "this grasp",
            );
            cli.message = format!("{}{}", render_text(name, text, &[d]), cli.message);
            cli
        }
        JobError::Start(why) => CliError::new(Failure::NoMotion, format!("error: {why}")),
    }
}

fn encode(value: &serde_json::Value) -> Result<String, CliError> {
    let mut s = serde_json::to_string_pretty(value).map_err(|e| {
        CliError::new(
            Failure::Internal,
            format!("error: cannot encode the result: {e}"),
        )
    })?;
    s.push('\n');
    Ok(s)
}

pub(super) fn results_mcap(
    robot: &Robot,
    loaded: &super::inputs::LoadedScene,
    result: &JobResult,
    trajectory: &crate::plan::trajectory::JointTrajectory,
) -> Result<Vec<u8>, CliError> {
    use crate::output::results_mcap::{coloured_cloud, write_results, Results};
    let cloud = loaded
        .observation
        .as_ref()
        .map(|o| coloured_cloud(o, 4))
        .unwrap_or_default();
    let solved = result
        .targets
        .waypoints
        .iter()
        .enumerate()
        .map(|(i, w)| {
            (
                format!("{i:02}_{}", crate::plan::describe(&w.origin)),
                w.tcp,
            )
        })
        .collect();
    let stride = (trajectory.points.len() / 400).max(1);
    let links = trajectory
        .points
        .iter()
        .step_by(stride)
        .map(|p| (p.time, pipeline::link_poses(robot, &p.positions)))
        .collect();
    let results = Results {
        scene: Some(&loaded.scene),
        cloud,
        solved,
        links,
        trajectory: Some(trajectory),
    };
    write_results(&loaded.scene.frame, &results).map_err(|e| {
        CliError::new(
            Failure::Internal,
            format!("error: cannot write the results MCAP: {e}"),
        )
    })
}

/// The PNG of `--grasp-image`: the first grasp stage's grasp on its part.
fn grasp_picture(
    args: &PlanArgs,
    loaded: &super::inputs::LoadedScene,
    program: &crate::check::hir::Program,
    result: &JobResult,
    options: &JobOptions,
) -> Result<Vec<u8>, CliError> {
    use crate::perception::annotate;
    let obs = loaded.observation.as_ref().ok_or_else(|| {
        CliError::input(format!(
            "error: --grasp-image needs camera images: {} is not an .mcap recording",
            args.scene.display()
        ))
    })?;
    let drawing =
        pipeline::picture::first_grasp_drawing(program, &loaded.scene, result, &options.grasp)
            .ok_or_else(|| {
                CliError::input(
                    "error: --grasp-image: no step ran the grasp stage (the program's first \
                     step starts with the object already held)",
                )
            })?;
    let image = annotate::grasp::grasp_image(&obs.views, &obs.labels, args.grasp_view, &drawing)
        .map_err(|e| CliError::input(format!("error: --grasp-image: {e}")))?;
    annotate::encode_png(&image).map_err(|e| CliError::input(format!("error: --grasp-image: {e}")))
}

/// Seconds per stage of one `copac plan` run.
#[derive(Clone, Copy, Debug, Default)]
struct StageTimes {
    decode: f64,
    perception: f64,
    check: f64,
    job: pipeline::JobTimes,
    total: f64,
}

impl StageTimes {
    fn stages(&self) -> [(&'static str, f64); 8] {
        [
            ("decode", self.decode),
            ("perception", self.perception),
            ("check", self.check),
            ("grasp", self.job.grasp),
            ("solve", self.job.solve),
            ("plan", self.job.plan),
            ("recheck", self.job.recheck),
            ("total", self.total),
        ]
    }

    fn text(&self) -> String {
        let parts: Vec<String> = self
            .stages()
            .iter()
            .map(|(name, s)| format!("{name} {:.1} ms", s * 1e3))
            .collect();
        format!("timings: {}\n", parts.join(", "))
    }

    fn json(&self) -> serde_json::Value {
        let map: serde_json::Map<String, serde_json::Value> = self
            .stages()
            .iter()
            .map(|(name, s)| (format!("{name}_ms"), serde_json::json!(s * 1e3)))
            .collect();
        serde_json::Value::Object(map)
    }
}

/// When the run started, for progress lines.
static STARTED: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();

/// Progress on stderr, only once a run has taken longer than a second.
fn progress(stage: &str) {
    let elapsed = STARTED.get_or_init(std::time::Instant::now).elapsed();
    if elapsed.as_secs_f64() > 1.0 {
        eprintln!("copac: {:.1} s: {stage}", elapsed.as_secs_f64());
    }
}

pub fn run_plan(args: PlanArgs) -> CliResult {
    let t0 = *STARTED.get_or_init(std::time::Instant::now);
    let mut times = StageTimes::default();
    let loaded = super::inputs::load_scene_file_with(&args.scene, &args.sensors.options()?)?;
    times.decode = loaded.decode_time;
    times.perception = loaded.perception_time;
    for w in &loaded.warnings {
        eprintln!("warning: {}: {w}", args.scene.display());
    }
    let t_check = std::time::Instant::now();
    let (program, text) = load_program(&args.file, &loaded.scene)?;
    times.check = t_check.elapsed().as_secs_f64();
    let name = display(&args.file);
    let robot = match &args.robot {
        Some(path) => {
            Robot::from_urdf_file(path).map_err(|e| CliError::input(format!("error: {e}")))?
        }
        None => Robot::panda(),
    };
    let candidates = match &args.candidates {
        Some(path) => Some(
            crate::grasp::import::load_candidates(path, None, loaded.observation.as_ref())
                .map_err(|e| CliError::input(format!("error: {}: {e}", path.display())))?,
        ),
        None => None,
    };
    let options = JobOptions {
        solve: SolveOptions {
            exhaustive_starts: args.all_starts,
            ..SolveOptions::default()
        },
        margin: args.margin.max(0.0),
        skip_motion: args.no_motion,
        progress: Some(progress),
        ..JobOptions::default()
    };
    let result = pipeline::run_job(
        &program,
        &loaded.scene,
        loaded.observation.as_ref(),
        candidates,
        &robot,
        &options,
    )
    .map_err(|e| job_error(&name, &text, e))?;
    times.job = result.times;
    times.total = t0.elapsed().as_secs_f64();

    let merged = pipeline::merged_outcome(&result);
    let rendered = if args.json {
        let mut value = pipeline::report::result_json(&result, &merged, &name, &text);
        if let (true, Some(obj)) = (args.timings, value.as_object_mut()) {
            obj.insert("timings".into(), times.json());
        }
        encode(&value)?
    } else {
        let mut s = pipeline::report::text(&result, &merged);
        if args.timings {
            s.push_str(&times.text());
        }
        s
    };
    let trajectory = match &result.motion {
        Some(Ok(out)) => Some(&out.trajectory),
        _ => None,
    };
    let grasp_png = match &args.grasp_image {
        Some(_) => Some(grasp_picture(&args, &loaded, &program, &result, &options)?),
        None => None,
    };
    // Side files first, so a failure to write them leaves nothing half-done.
    if let (Some(path), Some(png)) = (&args.grasp_image, &grasp_png) {
        write_atomic(path, png)?;
    }
    if let Some(traj) = trajectory {
        if let Some(path) = &args.trajectory {
            write_atomic(path, crate::output::trajectory_files::json(traj).as_bytes())?;
        }
        if let Some(path) = &args.franka_csv {
            write_atomic(
                path,
                crate::output::trajectory_files::franka_csv(traj).as_bytes(),
            )?;
        }
        if let Some(path) = &args.mcap {
            write_atomic(path, &results_mcap(&robot, &loaded, &result, traj)?)?;
        }
    }
    match &args.output {
        Some(path) => write_atomic(path, rendered.as_bytes())?,
        None => print!("{rendered}"),
    }

    if !merged.all_solved() || result.steps.len() < program.steps.len() {
        return Err(unmet_error(&name, &text, &merged));
    }
    if !merged.diagnostics.is_empty() {
        // Warnings of a solved job, e.g. a preference left far from its target.
        eprint!("{}", render_text(&name, &text, &merged.diagnostics));
    }
    match &result.motion {
        Some(Err(e)) => Err(CliError::new(
            Failure::NoMotion,
            format!("error: no motion: {e}"),
        )),
        _ => Ok(()),
    }
}

/// One line per pose that is not solved, naming each unmet constraint.
fn unmet_error(name: &str, text: &str, outcome: &solve::SolveOutcome) -> CliError {
    let mut message = String::new();
    if !outcome.diagnostics.is_empty() {
        message.push_str(&render_text(name, text, &outcome.diagnostics));
    }
    for p in outcome
        .poses
        .iter()
        .filter(|p| p.status != solve::PoseStatus::Solved)
    {
        let unmet: Vec<String> = p
            .constraints
            .iter()
            .filter(|c| c.hard && !c.met)
            .map(|c| format!("`{}` off by {:.3} {}", c.label, c.residual, c.unit_text()))
            .collect();
        let status = match p.status {
            solve::PoseStatus::Infeasible => "infeasible",
            solve::PoseStatus::Unreachable => "unreachable",
            _ => "unmet",
        };
        let detail = if p.status == solve::PoseStatus::Unreachable {
            p.rejections.join("; ")
        } else {
            unmet.join(", ")
        };
        message.push_str(&format!("error: pose `{}` is {status}: {detail}\n", p.name));
    }
    CliError::new(Failure::Unmet, message)
}

pub fn run_ir(args: IrArgs) -> CliResult {
    let scene = load_scene(&args.scene)?;
    let (program, text) = load_program(&args.file, &scene)?;
    let name = display(&args.file);
    let dumps = solve::dump_ir(&program, &scene, &SolveOptions::default())
        .map_err(|e| solve_error(&name, &text, e))?;
    print!("{dumps}");
    Ok(())
}
