//! `copac robot fk|ik|check` and `copac bench motion`.
//!
//! `--robot` takes a URDF file or one of the embedded models `panda` (the
//! default, current Franka limits) and `panda_mbm` (older, wider limits).

use super::{CliError, CliResult, Failure};
use crate::plan::bench::{distribution, problems_in, run_problem_with, ProblemResult};
use crate::plan::moveit::scene_world;
use crate::plan::PlanOptions;
use crate::robot::collision::{Checker, ExactChecker, World};
use crate::robot::Robot;
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct RobotArgs {
    #[command(subcommand)]
    pub command: RobotCommand,
}

#[derive(clap::Subcommand, Debug)]
pub enum RobotCommand {
    /// TCP pose at a joint configuration.
    Fk(FkArgs),
    /// Joint configuration for a TCP pose, nearest to a seed.
    Ik(IkArgs),
    /// Collisions at a configuration (self, and a MoveIt scene if given).
    Check(CheckArgs),
    /// Plan a MoveIt problem (scene + request YAML) and write the trajectory.
    Plan(PlanProblemArgs),
}

#[derive(clap::Args, Debug)]
pub struct PlanProblemArgs {
    /// URDF file or embedded model.
    #[arg(long, default_value = "panda_mbm")]
    pub robot: String,
    /// MoveIt planning scene YAML.
    #[arg(long)]
    pub scene: PathBuf,
    /// MoveIt motion plan request YAML.
    #[arg(long)]
    pub request: PathBuf,
    /// Write the joint trajectory JSON here (default: print it).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write a ROS 2 MCAP with a trajectory_msgs/JointTrajectory.
    #[arg(long)]
    pub mcap: Option<PathBuf>,
    /// Safety margin to obstacles, metres.
    #[arg(long, default_value_t = 0.0)]
    pub margin: f64,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    #[command(flatten)]
    pub judge: super::judge::JudgeArgs,
}

#[derive(clap::Args, Debug)]
pub struct RobotChoice {
    /// URDF file, or `panda` / `panda_mbm` for an embedded model.
    #[arg(long, default_value = "panda")]
    pub robot: String,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args, Debug)]
pub struct FkArgs {
    #[command(flatten)]
    pub robot: RobotChoice,
    /// Joint values in radians, comma or space separated.
    #[arg(long, allow_hyphen_values = true)]
    pub q: String,
}

#[derive(clap::Args, Debug)]
pub struct IkArgs {
    #[command(flatten)]
    pub robot: RobotChoice,
    /// TCP pose: x y z (m) qx qy qz qw.
    #[arg(long, allow_hyphen_values = true)]
    pub pose: String,
    /// Seed configuration (radians); default: the middle of the limits.
    #[arg(long, allow_hyphen_values = true)]
    pub seed: Option<String>,
}

#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    #[command(flatten)]
    pub robot: RobotChoice,
    #[arg(long, allow_hyphen_values = true)]
    pub q: String,
    /// A MoveIt planning-scene YAML with obstacles.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Safety margin to obstacles, metres.
    #[arg(long, default_value_t = 0.0)]
    pub margin: f64,
    #[command(flatten)]
    pub judge: super::judge::JudgeArgs,
}

#[derive(clap::Args, Debug)]
pub struct BenchMotionArgs {
    /// Folders of sceneNNNN.yaml + requestNNNN.yaml.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// URDF file or embedded model (default: panda_mbm, the limits the problems assume).
    #[arg(long, default_value = "panda_mbm")]
    pub robot: String,
    /// Planner seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print every problem's result as JSON lines.
    #[arg(long)]
    pub json: bool,
    /// RRT-Connect extension range, radians.
    #[arg(long)]
    pub range: Option<f64>,
    /// Edge check resolution, metres of robot motion.
    #[arg(long)]
    pub resolution: Option<f64>,
    /// Random shortcut attempts in simplification.
    #[arg(long)]
    pub shortcuts: Option<usize>,
    /// Give the obstacles only as a point cloud sampled from their surfaces, this many metres apart (each sample a 4 mm ball).
    #[arg(long, value_name = "SPACING")]
    pub as_cloud: Option<f64>,
    #[command(flatten)]
    pub judge: super::judge::JudgeArgs,
    /// Also run VAMP's planner (a Python with `vamp` importable: --python, or $COPAC_VAMP_PYTHON, or python3) on the same problems and print both rows; without one, print how to run it.
    #[arg(long)]
    pub compare_vamp: bool,
    /// Python interpreter for --compare-vamp.
    #[arg(long, value_name = "PATH", requires = "compare_vamp")]
    pub python: Option<PathBuf>,
}

#[derive(clap::Args, Debug)]
pub struct BenchNarrowArgs {
    /// Folder to write `cage_window_panda/` and `shelf_slot_panda/` into.
    pub out: PathBuf,
    /// Problems per set.
    #[arg(long, default_value_t = 100)]
    pub count: usize,
}

fn load_robot(choice: &str) -> Result<Robot, CliError> {
    match choice {
        "panda" => Ok(Robot::panda()),
        "panda_mbm" => Ok(Robot::panda_mbm()),
        path => Robot::from_urdf_file(path).map_err(|e| CliError::input(format!("error: {e}"))),
    }
}

fn parse_numbers(text: &str, what: &str) -> Result<Vec<f64>, CliError> {
    text.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    CliError::new(
                        Failure::Usage,
                        format!("error: {what}: `{s}` is not a number"),
                    )
                })
        })
        .collect()
}

fn parse_q(robot: &Robot, text: &str) -> Result<Vec<f64>, CliError> {
    let q = parse_numbers(text, "--q")?;
    robot
        .check_configuration(&q, 1e-9)
        .map_err(|e| CliError::new(Failure::Usage, format!("error: --q: {e}")))?;
    Ok(q)
}

fn pose_json(pose: &Isometry3<f64>) -> serde_json::Value {
    let t = pose.translation.vector;
    let q = pose.rotation.coords;
    serde_json::json!({ "position_m": [t.x, t.y, t.z], "orientation_xyzw": [q.x, q.y, q.z, q.w] })
}

fn pose_text(pose: &Isometry3<f64>) -> String {
    let t = pose.translation.vector;
    let (r, p, y) = pose.rotation.euler_angles();
    let q = pose.rotation.coords;
    format!(
        "position: {:.5} {:.5} {:.5} m\norientation (xyzw): {:.6} {:.6} {:.6} {:.6}\nroll pitch yaw: {:.3}° {:.3}° {:.3}°",
        t.x, t.y, t.z, q.x, q.y, q.z, q.w, r.to_degrees(), p.to_degrees(), y.to_degrees()
    )
}

pub fn run(args: RobotArgs) -> CliResult {
    match args.command {
        RobotCommand::Fk(a) => {
            let robot = load_robot(&a.robot.robot)?;
            let q = parse_q(&robot, &a.q)?;
            let tcp = robot.fk_tcp(&q);
            if a.robot.json {
                println!("{}", pose_json(&tcp));
            } else {
                println!("{}", pose_text(&tcp));
            }
            Ok(())
        }
        RobotCommand::Ik(a) => {
            let robot = load_robot(&a.robot.robot)?;
            let v = parse_numbers(&a.pose, "--pose")?;
            let &[x, y, z, qx, qy, qz, qw] = v.as_slice() else {
                return Err(CliError::new(
                    Failure::Usage,
                    "error: --pose needs 7 numbers: x y z qx qy qz qw",
                ));
            };
            let quat = Quaternion::new(qw, qx, qy, qz);
            if quat.norm() < 1e-9 {
                return Err(CliError::new(
                    Failure::Usage,
                    "error: --pose: the quaternion is zero",
                ));
            }
            let target = Isometry3::from_parts(
                Translation3::new(x, y, z),
                UnitQuaternion::from_quaternion(quat),
            );
            let seed = match &a.seed {
                Some(s) => parse_q(&robot, s)?,
                None => robot
                    .limits()
                    .iter()
                    .map(|l| 0.5 * (l.lower + l.upper))
                    .collect(),
            };
            match robot.ik_tcp(&target, &seed) {
                Ok(q) => {
                    if a.robot.json {
                        println!(
                            "{}",
                            serde_json::json!({ "joint_names": robot.joint_names(), "positions_rad": q })
                        );
                    } else {
                        for (n, v) in robot.joint_names().iter().zip(&q) {
                            println!("{n}: {v:.6} rad ({:.3}°)", v.to_degrees());
                        }
                    }
                    Ok(())
                }
                Err(e) => Err(CliError::new(Failure::NoMotion, format!("error: {e}"))),
            }
        }
        RobotCommand::Plan(a) => plan_problem(a),
        RobotCommand::Check(a) => {
            let mut robot = load_robot(&a.robot.robot)?;
            super::judge::apply(&mut robot, &a.judge)?;
            let q = parse_q(&robot, &a.q)?;
            let world = match &a.scene {
                Some(path) => {
                    let text = super::read_text(path)?;
                    scene_world(&text, a.margin)
                        .map_err(|e| CliError::input(format!("error: {}: {e}", path.display())))?
                }
                None => World::new(a.margin),
            };
            let contacts = ExactChecker::new(&robot, &world).contacts(&q, usize::MAX);
            let fast_free = Checker::new(&robot, &world).is_free(&q);
            if a.robot.json {
                println!(
                    "{}",
                    serde_json::json!({ "free": contacts.is_empty(), "sphere_model_free": fast_free, "contacts": contacts })
                );
            } else if contacts.is_empty() {
                println!(
                    "free (sphere model: {})",
                    if fast_free {
                        "free"
                    } else {
                        "in contact: within its conservative cover"
                    }
                );
            } else {
                for c in &contacts {
                    println!("contact: {} – {} ({:.1} mm)", c.a, c.b, c.distance * 1e3);
                }
            }
            if contacts.is_empty() {
                Ok(())
            } else {
                Err(CliError::new(
                    Failure::NoMotion,
                    format!("{} contacts", contacts.len()),
                ))
            }
        }
    }
}

fn plan_problem(a: PlanProblemArgs) -> CliResult {
    use crate::plan::moveit::request_problem;
    use crate::plan::timing::time_free;
    use crate::plan::trajectory::JointTrajectory;
    use crate::plan::validate::{check_path, VALIDATION_RESOLUTION};
    let mut robot = load_robot(&a.robot)?;
    super::judge::apply(&mut robot, &a.judge)?;
    let scene_text = super::read_text(&a.scene)?;
    let world = scene_world(&scene_text, a.margin)
        .map_err(|e| CliError::input(format!("error: {}: {e}", a.scene.display())))?;
    let request_text = super::read_text(&a.request)?;
    let problem = request_problem(&request_text, &robot)
        .map_err(|e| CliError::input(format!("error: {}: {e}", a.request.display())))?;
    for (what, q) in [("start", &problem.start), ("goal", &problem.goal)] {
        robot
            .check_configuration(q, 1e-9)
            .map_err(|e| CliError::input(format!("error: {}: {what}: {e}", a.request.display())))?;
    }
    let mut options = PlanOptions::default();
    options.rrt.seed = a.seed;
    let mut checker = Checker::new(&robot, &world);
    let plan = crate::plan::plan_motion(
        &mut checker,
        &problem.start,
        &problem.goal,
        &options.rrt,
        &options.simplify,
    )
    .map_err(|e| CliError::new(Failure::NoMotion, format!("error: no motion: {e:?}")))?;
    check_path(
        &robot,
        &ExactChecker::new(&robot, &world),
        &plan.path,
        VALIDATION_RESOLUTION,
    )
    .map_err(|e| {
        CliError::new(
            Failure::Internal,
            format!("error: the planned path fails the dense re-check: {e}"),
        )
    })?;
    let mut traj = JointTrajectory::new(robot.joint_names());
    let exact = ExactChecker::new(&robot, &world);
    let duration = time_free(&robot, &exact, &plan.path, &options.timing, &mut traj)
        .map_err(|e| CliError::new(Failure::Internal, format!("error: timing: {e}")))?
        .end_time;
    let json = crate::output::trajectory_files::json(&traj);
    if let Some(path) = &a.mcap {
        let bytes = crate::output::ros2::trajectory_mcap(&traj, robot.base_and_tip().0)
            .map_err(|e| CliError::new(Failure::Internal, format!("error: {e}")))?;
        super::write_atomic(path, &bytes)?;
    }
    match &a.out {
        Some(path) => super::write_atomic(path, json.as_bytes())?,
        None => println!("{json}"),
    }
    eprintln!(
        "planned in {} + simplified in {}: {} vertices, {:.2} s trajectory, {} points",
        micros(plan.planning_time),
        micros(plan.simplify_time),
        plan.path.len(),
        duration,
        traj.points.len()
    );
    Ok(())
}

fn micros(v: f64) -> String {
    format!("{:.1} µs", v * 1e6)
}

pub fn run_bench_motion(args: BenchMotionArgs) -> CliResult {
    let mut robot = load_robot(&args.robot)?;
    super::judge::apply(&mut robot, &args.judge)?;
    let mut options = PlanOptions::default();
    options.rrt.seed = args.seed;
    options.simplify.seed = args.seed.wrapping_add(1);
    if let Some(r) = args.range {
        options.rrt.range = r;
    }
    if let Some(r) = args.resolution {
        options.rrt.resolution = r;
        options.simplify.resolution = r;
    }
    if let Some(n) = args.shortcuts {
        options.simplify.shortcuts = n;
    }
    let as_cloud = args.as_cloud.map(|spacing| crate::plan::bench::AsCloud {
        spacing,
        radius: CLOUD_POINT_RADIUS,
    });
    if args.compare_vamp && as_cloud.is_some() {
        return Err(CliError::input(
            "error: --compare-vamp runs VAMP on the primitive obstacles; drop --as-cloud",
        ));
    }
    let mut all: Vec<ProblemResult> = Vec::new();
    let mut for_vamp = Vec::new();
    for dir in &args.dirs {
        let problems = problems_in(dir).map_err(|e| CliError::input(format!("error: {e}")))?;
        let set = crate::plan::vamp::scenario(dir);
        for_vamp.extend(
            problems
                .iter()
                .map(|(s, r)| (s.clone(), r.clone(), set.clone())),
        );
        let mut results = Vec::new();
        for (scene, request) in &problems {
            let r = run_problem_with(&robot, scene, request, &options, as_cloud);
            if args.json {
                println!("{}", serde_json::to_string(&r).unwrap_or_default());
            }
            results.push(r);
        }
        summarize(&dir.display().to_string(), &results);
        all.extend(results);
    }
    if args.dirs.len() > 1 {
        summarize("all", &all);
    }
    for r in all.iter().filter(|r| !r.solved) {
        eprintln!("failed: {}: {}", r.name, r.error.as_deref().unwrap_or("?"));
    }
    if args.compare_vamp {
        let dirs: Vec<String> = args.dirs.iter().map(|d| d.display().to_string()).collect();
        super::bench_vamp::compare(
            args.python.as_deref(),
            &robot,
            &all,
            &for_vamp,
            &dirs.join(" "),
        )?;
    }
    Ok(())
}

/// Writes the narrow-passage sets; solve them with `copac bench motion`.
pub fn run_bench_narrow(args: BenchNarrowArgs) -> CliResult {
    use crate::plan::narrow::{generate, write_problem, NarrowKind};
    let robot = Robot::panda_mbm();
    for kind in [NarrowKind::Cage, NarrowKind::Slot] {
        let dir = args.out.join(kind.set_name());
        std::fs::create_dir_all(&dir)
            .map_err(|e| CliError::input(format!("error: cannot create {}: {e}", dir.display())))?;
        let (mut written, mut index) = (0, 0u64);
        // A draw with no feasible goal is skipped; 10× the count bounds the search.
        while written < args.count && index < 10 * args.count as u64 {
            index += 1;
            let Some(problem) = generate(&robot, kind, index) else {
                continue;
            };
            written += 1;
            let name = format!("{}_{written:04}", kind.set_name());
            let (scene, request) = write_problem(&problem, &robot, &name);
            for (file, text) in [("scene", scene), ("request", request)] {
                let path = dir.join(format!("{file}{written:04}.yaml"));
                crate::cli::write_atomic(&path, text.as_bytes())?;
            }
        }
        println!("{}: {written} problems", dir.display());
        if written < args.count {
            return Err(CliError::input(format!(
                "error: {}: only {written} of {} draws were feasible",
                kind.set_name(),
                args.count
            )));
        }
    }
    Ok(())
}

/// Radius of a sampled obstacle point in `bench motion --as-cloud`, metres.
const CLOUD_POINT_RADIUS: f64 = 0.004;

fn summarize(label: &str, results: &[ProblemResult]) {
    let solved: Vec<&ProblemResult> = results.iter().filter(|r| r.solved).collect();
    println!(
        "{label}: {}/{} solved (every path certified collision-free on the exact shapes, trajectory limits checked)",
        solved.len(),
        results.len()
    );
    let rows: [(&str, Vec<f64>); 5] = [
        ("planning", solved.iter().map(|r| r.planning_time).collect()),
        (
            "simplification",
            solved.iter().map(|r| r.simplify_time).collect(),
        ),
        ("total", solved.iter().map(|r| r.total_time()).collect()),
        ("world build", solved.iter().map(|r| r.build_time).collect()),
        (
            "build + total",
            solved
                .iter()
                .map(|r| r.build_time + r.total_time())
                .collect(),
        ),
    ];
    for (name, values) in rows {
        if let Some([min, med, p95, max]) = distribution(&values) {
            println!(
                "  {name:<15} min {:>10}  median {:>10}  p95 {:>10}  max {:>10}",
                micros(min),
                micros(med),
                micros(p95),
                micros(max)
            );
        }
    }
    if let Some([_, med, _, _]) =
        distribution(&solved.iter().map(|r| r.checks as f64).collect::<Vec<_>>())
    {
        println!("  collision checks per problem: median {med:.0}");
    }
}
