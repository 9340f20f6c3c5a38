//! The whole job: a checked program and a scene → grasp, poses, trajectory.
//!
//! This is the paper's loop made explicit. For every step (one `grasp` and
//! its pose blocks) of the program:
//! 1. if the scene holds nothing, the grasp stage picks a grasp on the
//!    step's grasping part ([`crate::grasp::grasp_stage`]) and yields the
//!    post-lift scene (the paper's O1) plus pre-grasp, grasp and lift;
//! 2. the pose solver solves the step's pose blocks against that scene;
//! 3. the scene is advanced: the held object ends where the last waypoint
//!    leaves it and is released if the step opened the gripper.
//!
//! The concatenated waypoints then go to the motion planner once, from the
//! robot's recorded (or IK-derived) configuration. A step that ends with the
//! gripper closed while a later step grasps something else is an error.

pub mod picture;
pub mod report;

use crate::check::hir::{self, PartRef};
use crate::diag::{Diagnostic, Span};
use crate::grasp::reach::RobotReach;
use crate::grasp::{self, GraspCandidate, GraspConfig, GraspOutcome};
use crate::plan::{self, DryRun, PlanError, PlanOptions, PlanOutput};
use crate::robot::collision::Checker;
use crate::robot::collision::World;
use crate::robot::Robot;
use crate::scene::model::{GripperState, Scene};
use crate::sensor::observation::Observation;
use crate::solve::targets::{Motion, TargetSequence, Waypoint};
use crate::solve::{self, SolveOptions, SolveOutcome};
use nalgebra::Isometry3;

/// Everything the job can be told.
#[derive(Clone, Debug)]
pub struct JobOptions {
    pub solve: SolveOptions,
    pub grasp: GraspConfig,
    pub plan: PlanOptions,
    /// Clearance between robot and obstacles, metres.
    pub margin: f64,
    /// Stop after the poses: no trajectory.
    pub skip_motion: bool,
    /// Told the start of each stage (`"step 1/2: grasp"`), for progress.
    pub progress: Option<fn(&str)>,
}

impl Default for JobOptions {
    fn default() -> Self {
        JobOptions {
            solve: SolveOptions::default(),
            grasp: GraspConfig::default(),
            plan: PlanOptions::default(),
            margin: 0.0,
            skip_motion: false,
            progress: None,
        }
    }
}

/// One step's results.
#[derive(Clone, Debug)]
pub struct StepResult {
    /// The grasp stage, when this step had to grasp.
    pub grasp: Option<GraspOutcome>,
    pub solve: SolveOutcome,
}

/// The job's results. `motion` is None when skipped or when a pose was not
/// solved (the planner only runs on a fully solved sequence).
#[derive(Clone, Debug)]
pub struct JobResult {
    pub task: String,
    pub steps: Vec<StepResult>,
    /// All waypoints: grasp stages and solved poses, in order.
    pub targets: TargetSequence,
    pub start: Vec<f64>,
    pub motion: Option<Result<PlanOutput, PlanError>>,
    pub times: JobTimes,
}

/// Seconds spent per stage of the job, summed over steps and grasp tries.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct JobTimes {
    /// Grasp sampling, the mask filter and reachability.
    pub grasp: f64,
    /// Pose solving, including the arm's acceptance test.
    pub solve: f64,
    /// Motion planning (IK, RRT-Connect, shortcuts, lines, timing).
    pub plan: f64,
    /// The dense re-check of every planned piece with the exact shapes.
    pub recheck: f64,
}

impl JobResult {
    /// True when every pose of every step is solved.
    pub fn all_solved(&self) -> bool {
        self.steps.iter().all(|s| s.solve.all_solved())
    }
}

/// Why the job could not run to the end (an unmet pose is not an error:
/// it is reported in the result).
#[derive(Debug)]
pub enum JobError {
    /// Diagnostics pointing into the program.
    Program(Vec<Diagnostic>),
    /// The grasp stage found no feasible grasp for a step.
    Grasp {
        step: usize,
        span: Span,
        error: grasp::GraspError,
    },
    /// No start configuration for the planner.
    Start(String),
}

/// Grasp candidates a user supplied (GraspNet/AnyGrasp); they replace the
/// sampler for the program's first grasp stage.
pub type Candidates = Option<Vec<GraspCandidate>>;

/// How many of the grasp stage's ranked candidates a step tries before it
/// gives up on carrying out its poses (the best first), each also as its
/// twin ([`GraspCandidate::twin`]): up to twice this many attempts.
pub const GRASP_TRIES: usize = 6;

/// How many ranked grasps (twins counted) a step screens with a
/// [`DryRun`] before it gives up looking for ones the planner can carry out.
pub const GRASP_SCREENED: usize = 48;

/// One way to carry out a step: a grasp (if the step grasps) and the poses
/// solved from it, with the motion of everything up to the step's end.
struct Attempt {
    result: StepResult,
    targets: TargetSequence,
    after: Scene,
    motion: Option<Result<PlanOutput, PlanError>>,
}

impl Attempt {
    fn succeeded(&self) -> bool {
        self.result.solve.all_solved() && self.motion.as_ref().is_none_or(|m| m.is_ok())
    }
}

/// Runs the whole job; see the module docs.
///
/// When the grasp stage ran for a step and the best grasp cannot carry the
/// step out (a pose unsolved or unreachable, or no motion), the next-ranked
/// surviving grasps are tried, up to [`GRASP_TRIES`]; the first that works
/// is kept, else the best grasp's results (with their failure) are reported.
pub fn run_job(
    program: &hir::Program,
    scene: &Scene,
    observation: Option<&Observation>,
    candidates: Candidates,
    robot: &Robot,
    options: &JobOptions,
) -> Result<JobResult, JobError> {
    let start = start_configuration(robot, scene)?;
    let reach = RobotReach::new(robot, Some(&start));
    let world0 = World::from_scene(scene, options.margin);
    let mut current = scene.clone();
    let mut moved: Vec<String> = Vec::new();
    let mut steps = Vec::new();
    let mut targets = TargetSequence::default();
    let mut motion = None;
    let mut candidates = candidates;
    let mut times = JobTimes::default();
    let n_steps = program.steps.len();
    let tell = |what: String| {
        if let Some(progress) = options.progress {
            progress(&what);
        }
    };
    for (si, step) in program.steps.iter().enumerate() {
        tell(format!("step {}/{n_steps}: grasp `{}`", si + 1, step.grasp));
        let (object, part) = resolve_grasp(&current, &step.grasp)
            .ok_or_else(|| JobError::Program(vec![unknown_grasp(step)]))?;
        let t_grasp = std::time::Instant::now();
        let grasps: Vec<Option<GraspOutcome>> = if current.held.is_none() {
            // A recording only shows objects where they were recorded.
            let obs = observation.filter(|_| !moved.contains(&object));
            let best = grasp::grasp_stage(
                &current,
                obs,
                &object,
                &part,
                candidates.take(),
                &reach,
                &options.grasp,
            )
            .map_err(|error| JobError::Grasp {
                step: si,
                span: step.grasp_span.clone(),
                error,
            })?;
            screened_grasps(best, &current, robot, &world0, &start, &targets, options)
                .into_iter()
                .map(Some)
                .collect()
        } else {
            vec![None]
        };
        times.grasp += t_grasp.elapsed().as_secs_f64();
        let mut chosen: Option<Attempt> = None;
        for (gi, grasp_outcome) in grasps.into_iter().enumerate() {
            if gi > 0 {
                tell(format!(
                    "step {}/{n_steps}: trying grasp {}",
                    si + 1,
                    gi + 1
                ));
            } else {
                tell(format!("step {}/{n_steps}: solve and plan", si + 1));
            }
            let attempt = attempt_step(
                program,
                si,
                &current,
                grasp_outcome,
                &targets,
                robot,
                &world0,
                &start,
                options,
                &mut times,
            )?;
            let done = attempt.succeeded();
            if done || chosen.is_none() {
                chosen = Some(attempt);
            }
            if done {
                break;
            }
        }
        let Some(attempt) = chosen else { break };
        let solved = attempt.result.solve.all_solved();
        targets = attempt.targets;
        current = attempt.after;
        motion = attempt.motion;
        steps.push(attempt.result);
        if !moved.contains(&object) {
            moved.push(object.clone());
        }
        if !solved || motion.as_ref().is_some_and(|m| m.is_err()) {
            break;
        }
        if let (Some(held), Some(next)) = (&current.held, program.steps.get(si + 1)) {
            return Err(JobError::Program(vec![Diagnostic::error(
                "copac::still-holding",
                format!(
                    "step {} ends still holding `{}`, so step {} cannot grasp",
                    si + 1,
                    held.object,
                    si + 2
                ),
                next.grasp_span.clone(),
                "this grasp needs an empty hand",
            )
            .with_help("end the previous step with `then open gripper`")]));
        }
    }
    let all_solved =
        steps.iter().all(|s| s.solve.all_solved()) && steps.len() == program.steps.len();
    if !all_solved {
        motion = None;
    }
    Ok(JobResult {
        task: program.task.clone(),
        steps,
        targets,
        start,
        motion,
        times,
    })
}

/// Grasps a step tries, best first, each followed by its twin (the hand
/// turned 180° about the approach: the same hold, another arm branch):
/// of the stage's grasp and its alternatives, those whose pre-grasp, grasp
/// and lift the planner would carry out after `before` ([`DryRun`]), up to
/// 2 × [`GRASP_TRIES`] of the first [`GRASP_SCREENED`]. When none would,
/// the best [`GRASP_TRIES`] and their twins as ranked, so that the failure
/// reported is the planner's own.
fn screened_grasps(
    best: GraspOutcome,
    scene: &Scene,
    robot: &Robot,
    world0: &World,
    start: &[f64],
    before: &TargetSequence,
    options: &JobOptions,
) -> Vec<GraspOutcome> {
    let ranked: Vec<GraspCandidate> = std::iter::once(&best.grasp)
        .chain(&best.alternatives)
        .flat_map(|c| [c.clone(), c.twin()])
        .collect();
    let outcome = |c: &GraspCandidate| best.with_grasp(scene, c, &options.grasp);
    let mut prefix = DryRun::new(robot, world0, start, &options.plan);
    let mut passed = Vec::new();
    if prefix.run(&before.waypoints).is_ok() {
        for c in ranked.iter().take(GRASP_SCREENED) {
            let g = outcome(c);
            if prefix.clone().run(&g.targets.waypoints).is_ok() {
                passed.push(g);
                if passed.len() == 2 * GRASP_TRIES {
                    break;
                }
            }
        }
    }
    if !passed.is_empty() {
        return passed;
    }
    let mut tries = vec![best.clone()];
    tries.extend(ranked.iter().skip(1).take(2 * GRASP_TRIES - 1).map(outcome));
    tries
}

/// Solves step `si` from `current` (after `grasp`, when the step grasps)
/// and plans everything up to its end, unless motion is skipped.
#[allow(clippy::too_many_arguments)]
fn attempt_step(
    program: &hir::Program,
    si: usize,
    current: &Scene,
    grasp: Option<GraspOutcome>,
    before: &TargetSequence,
    robot: &Robot,
    world0: &World,
    start: &[f64],
    options: &JobOptions,
    times: &mut JobTimes,
) -> Result<Attempt, JobError> {
    let mut targets = before.clone();
    let holding = match &grasp {
        Some(g) => {
            targets
                .waypoints
                .extend(g.targets.waypoints.iter().cloned());
            g.scene.clone()
        }
        None => current.clone(),
    };
    let single = single_step(program, si);
    let world = World::from_scene(&holding, options.margin);
    let seed = robot
        .ik_tcp(&holding.robot.tcp, start)
        .unwrap_or_else(|_| start.to_vec());
    // The planner's view of everything before the poses, when it gets
    // through: then a solver start is accepted only if the planner's goals
    // and lines would take it too.
    let mut prefix = DryRun::new(robot, world0, start, &options.plan);
    let prefix = prefix.run(&targets.waypoints).is_ok().then_some(prefix);
    // An anchored object in the hand (a drawer) moves along straight lines only.
    let anchored = holding
        .held
        .as_ref()
        .filter(|h| holding.is_anchored(&h.object))
        .map(|h| h.object.clone());
    let t_solve = std::time::Instant::now();
    let accept = |wps: &[Waypoint]| {
        let mut wps = wps.to_vec();
        straighten(&mut wps, anchored.as_deref());
        match &prefix {
            Some(prefix) => {
                let mut run = prefix.clone();
                run.run(&wps).map_err(|e| e.to_string())
            }
            None => arm_can_reach(robot, &world, &seed, &wps),
        }
    };
    let mut outcome = solve::solve_program_with(&single, &holding, &options.solve, &accept)
        .map_err(|e| match e {
            solve::SolveError::Program(d) => JobError::Program(d),
        })?;
    straighten(&mut outcome.targets.waypoints, anchored.as_deref());
    times.solve += t_solve.elapsed().as_secs_f64();
    targets
        .waypoints
        .extend(outcome.targets.waypoints.iter().cloned());
    let after = advance(&holding, &outcome.targets);
    let t_plan = std::time::Instant::now();
    let motion = (outcome.all_solved() && !options.skip_motion)
        .then(|| plan::plan_targets(robot, world0, start, &targets, &options.plan));
    let recheck: f64 = match &motion {
        Some(Ok(out)) => out.segments.iter().map(|s| s.recheck_time).sum(),
        _ => 0.0,
    };
    times.recheck += recheck;
    times.plan += t_plan.elapsed().as_secs_f64() - recheck;
    Ok(Attempt {
        result: StepResult {
            grasp,
            solve: outcome,
        },
        targets,
        after,
        motion,
    })
}

/// Makes every free motion that carries the anchored object `anchored` a
/// straight TCP line: the hand holding a drawer can only pull it along its
/// rail, and a free path would wander off it. Nothing changes without one.
pub fn straighten(waypoints: &mut [Waypoint], anchored: Option<&str>) {
    let Some(object) = anchored else { return };
    for wp in waypoints {
        if wp.motion == Motion::Free && wp.holding.as_deref() == Some(object) {
            wp.motion = Motion::Linear;
        }
    }
}

/// The planner's start: the recorded joints, else IK of the recorded TCP
/// near the Panda's ready pose.
pub fn start_configuration(robot: &Robot, scene: &Scene) -> Result<Vec<f64>, JobError> {
    if let Some(q) = &scene.robot.joints {
        robot
            .check_configuration(q, 1e-6)
            .map_err(|e| JobError::Start(format!("the recorded joints are invalid: {e}")))?;
        return Ok(q.clone());
    }
    // The IK solution nearest the ready pose may put the elbow through the
    // table; then take the nearest collision-free one from other seeds.
    let ready = grasp::reach::PANDA_READY;
    let first = robot
        .ik_tcp(&scene.robot.tcp, &ready)
        .map_err(|e| JobError::Start(format!("the scene's TCP pose is not reachable: {e}")))?;
    let world = World::from_scene(scene, 0.0);
    let mut checker = Checker::new(robot, &world).with_exact_fallback();
    if checker.is_free(&first) {
        return Ok(first);
    }
    let mut rng = crate::robot::rng::Rng::new(0x5eed);
    let mut best: Option<(f64, Vec<f64>)> = None;
    for _ in 0..64 {
        let seed = robot.random_configuration(&mut rng);
        if let Ok(q) = robot.ik_tcp(&scene.robot.tcp, &seed) {
            let d: f64 = q.iter().zip(&ready).map(|(a, b)| (a - b).powi(2)).sum();
            if checker.is_free(&q) && best.as_ref().is_none_or(|(bd, _)| d < *bd) {
                best = Some((d, q));
            }
        }
    }
    best.map(|(_, q)| q).ok_or_else(|| {
        let contacts = plan::contacts_text(robot, &world, &first);
        JobError::Start(format!(
            "every IK solution found for the scene's TCP pose is in collision ({contacts})"
        ))
    })
}

/// The solver's acceptance test for a pose block: the arm reaches every
/// waypoint by IK (each seeded by the one before), and the block's first,
/// free-motion goal has a collision-free configuration (the held object
/// attached). Cheap: a few analytic IK calls and sphere checks.
fn arm_can_reach(
    robot: &Robot,
    world: &World,
    seed: &[f64],
    waypoints: &[Waypoint],
) -> Result<(), String> {
    let mut q = seed.to_vec();
    let mut checker = Checker::new(robot, world).with_exact_fallback();
    // Straight lines are contact motions; the planner applies the contact
    // rules there. Here they are checked for reach, joint limits and
    // continuity against the robot alone (the first from the seed: a pull
    // on an anchored object starts where the grasp left the hand).
    let alone = World::new(0.0);
    let mut line_checker = Checker::new(robot, &alone);
    let lines = plan::PlanOptions::default();
    for (i, wp) in waypoints.iter().enumerate() {
        let what = plan::describe(&wp.origin);
        if wp.motion == Motion::Linear {
            let path = plan::cartesian::line_path(
                &mut line_checker,
                &q,
                &wp.tcp,
                &lines.cartesian,
                lines.rrt.resolution,
            )
            .map_err(|f| plan::line_error(f, i, &what, robot, &alone).to_string())?;
            q = path.last().cloned().unwrap_or(q);
            continue;
        }
        let mut solution = robot
            .ik_tcp(&wp.tcp, &q)
            .map_err(|e| format!("{what}: {e}"))?;
        if i == 0 && wp.motion == Motion::Free && !checker.is_free(&solution) {
            let seeds = [grasp::reach::PANDA_READY.to_vec(), q.clone()];
            solution = seeds
                .iter()
                .flat_map(|s| robot.ik_tcp(&wp.tcp, s).ok())
                .find(|sol| checker.is_free(sol))
                .ok_or_else(|| {
                    let contacts = plan::contacts_text(robot, world, &solution);
                    format!("{what}: every IK solution tried is in collision ({contacts})")
                })?;
        }
        q = solution;
    }
    Ok(())
}

/// `(object, part)` of a grasp reference in this scene.
fn resolve_grasp(scene: &Scene, grasp: &PartRef) -> Option<(String, String)> {
    let found = match grasp {
        PartRef::Named { object, part } => scene.part(object, part),
        PartRef::Mark(n) => scene.part_by_mark(*n),
    }?;
    Some((found.object.name.clone(), found.part.name.clone()))
}

fn unknown_grasp(step: &hir::Step) -> Diagnostic {
    Diagnostic::error(
        "copac::unknown-grasp",
        format!("the grasped part `{}` is not in the scene", step.grasp),
        step.grasp_span.clone(),
        "not in the scene",
    )
}

/// The program with only step `index` (constraint indices stay valid).
fn single_step(program: &hir::Program, index: usize) -> hir::Program {
    let mut single = program.clone();
    single.steps = vec![program.steps[index].clone()];
    single
}

/// The scene after a step's waypoints: the held object, and what rests on
/// it, moved rigidly with the TCP to the last waypoint, released if the
/// gripper ended open.
fn advance(scene: &Scene, targets: &TargetSequence) -> Scene {
    let mut next = scene.clone();
    let Some(last) = targets.waypoints.last() else {
        return next;
    };
    if let Some(held) = &scene.held {
        let motion: Isometry3<f64> = last.tcp * held.tcp.inverse();
        // What rests on the held object (a spoon put in the cup) goes too.
        next.move_with_load(&held.object, &motion);
        next.held = match last.gripper {
            GripperState::Closed => Some(crate::scene::model::Held {
                tcp: last.tcp,
                ..held.clone()
            }),
            GripperState::Open => None,
        };
    }
    next.robot.tcp = last.tcp;
    next.robot.gripper = last.gripper;
    next.robot.joints = None;
    next
}

/// All steps' pose results as one outcome (poses numbered by step, every
/// waypoint including the grasp stages), for printing and JSON.
pub fn merged_outcome(result: &JobResult) -> SolveOutcome {
    let mut merged = SolveOutcome {
        task: result.task.clone(),
        poses: Vec::new(),
        targets: result.targets.clone(),
        diagnostics: Vec::new(),
    };
    for (si, step) in result.steps.iter().enumerate() {
        merged
            .poses
            .extend(step.solve.poses.iter().cloned().map(|mut p| {
                p.step = si;
                p
            }));
        merged
            .diagnostics
            .extend(step.solve.diagnostics.iter().cloned());
    }
    merged
}

/// World poses of every robot link at `q`, for visualisation.
pub fn link_poses(robot: &Robot, q: &[f64]) -> Vec<(String, Isometry3<f64>)> {
    let mut frames = crate::robot::kinematics::Frames::default();
    robot.fk_frames_into(q, &mut frames);
    let frames = frames.as_slice();
    robot
        .links()
        .iter()
        .filter_map(|l| frames.get(l.frame).map(|f| (l.name.clone(), f * l.offset)))
        .collect()
}
