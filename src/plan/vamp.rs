//! VAMP (Thomason, Kingston, Kavraki, ICRA 2024) on the same
//! MotionBenchMaker problems as `copac bench motion`, for
//! `--compare-vamp`: a child Python process with `vamp` importable runs
//! [`DRIVER`] (VAMP's own evaluator settings), copac sends it each problem
//! as read by copac (`moveit.rs`) and cross-checks every path VAMP returns
//! with its exact checker (the robot's judge), as it checks its own.

use super::moveit::{request_problem, scene_world};
use super::validate::{check_path, VALIDATION_RESOLUTION};
use crate::robot::collision::{ExactChecker, World};
use crate::robot::Robot;
use crate::scene::model::CollisionGeometry;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The Python side.
pub const DRIVER: &str = include_str!("vamp_driver.py");

/// Environment variable naming the Python to run VAMP with.
pub const PYTHON_ENV: &str = "COPAC_VAMP_PYTHON";

/// What VAMP did on one problem. Times in seconds.
#[derive(Clone, Debug, serde::Serialize)]
pub struct VampResult {
    pub name: String,
    pub solved: bool,
    pub planning_time: f64,
    pub simplify_time: f64,
    /// The simplified path.
    pub path: Vec<Vec<f64>>,
    /// copac's exact re-check of the path: None when it passes.
    pub cross_check: Option<String>,
}

impl VampResult {
    pub fn total_time(&self) -> f64 {
        self.planning_time + self.simplify_time
    }
}

/// One VAMP run over a set of problems.
#[derive(Clone, Debug)]
pub struct VampRun {
    pub python: PathBuf,
    pub version: String,
    pub results: Vec<VampResult>,
}

/// The Python to run VAMP with: `explicit`, else `$COPAC_VAMP_PYTHON`, else
/// `python3`; an error says why none can import `vamp`.
pub fn find_python(explicit: Option<&Path>) -> Result<PathBuf, String> {
    let python = match (explicit, std::env::var_os(PYTHON_ENV)) {
        (Some(p), _) => p.to_path_buf(),
        (None, Some(p)) => PathBuf::from(p),
        (None, None) => PathBuf::from("python3"),
    };
    let out = Command::new(&python)
        .args(["-c", "import vamp"])
        .stdin(Stdio::null())
        .output()
        .map_err(|e| format!("cannot run {}: {e}", python.display()))?;
    if !out.status.success() {
        let why = String::from_utf8_lossy(&out.stderr);
        let last = why.lines().last().unwrap_or("import failed");
        return Err(format!("{} cannot import vamp ({last})", python.display()));
    }
    Ok(python)
}

/// How to get a Python with VAMP and run the comparison (for when none is found).
pub fn setup_hint(args: &str) -> String {
    format!(
        "python3 -m venv ~/vamp-venv && ~/vamp-venv/bin/pip install vamp-planner   # builds VAMP from its sdist: a C++17 compiler, CMake and Eigen 3 needed\n\
         copac bench motion {args} --compare-vamp --python ~/vamp-venv/bin/python   # or set {PYTHON_ENV}"
    )
}

/// The problem as the driver reads it. `set` is the scenario name VAMP's
/// evaluator knows (`box`, `table_pick`, …).
fn problem_json(
    name: &str,
    set: &str,
    world: &World,
    start: &[f64],
    goal: &[f64],
) -> serde_json::Value {
    let (mut spheres, mut cylinders, mut boxes) = (Vec::new(), Vec::new(), Vec::new());
    let quat = |pose: &nalgebra::Isometry3<f64>| {
        let q = pose.rotation.coords;
        [q.x, q.y, q.z, q.w]
    };
    for (k, o) in world.obstacles.iter().enumerate() {
        let id = format!("{}#{k}", o.name);
        let t = |pose: &nalgebra::Isometry3<f64>| {
            let v = pose.translation.vector;
            [v.x, v.y, v.z]
        };
        match &o.geometry {
            Some(CollisionGeometry::Sphere { center, radius }) => spheres.push(serde_json::json!({
                "name": id, "position": [center.x, center.y, center.z], "radius": radius })),
            Some(CollisionGeometry::Cylinder { pose, radius, half_height }) => cylinders.push(serde_json::json!({
                "name": id, "position": t(pose), "quat_xyzw": quat(pose), "radius": radius, "length": 2.0 * half_height })),
            Some(CollisionGeometry::Box { pose, half_extents }) => boxes.push(serde_json::json!({
                "name": id, "position": t(pose), "quat_xyzw": quat(pose),
                "half_extents": [half_extents.x, half_extents.y, half_extents.z] })),
            // MotionBenchMaker scenes hold primitives only.
            Some(CollisionGeometry::Points { .. }) | None => {}
        }
    }
    serde_json::json!({ "name": name, "set": set, "start": start, "goal": goal,
        "sphere": spheres, "cylinder": cylinders, "box": boxes })
}

/// VAMP's name of a problem folder's scenario: `box_panda` → `box`.
pub fn scenario(dir: &Path) -> String {
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    name.strip_suffix("_panda").unwrap_or(&name).to_string()
}

/// Runs VAMP on `problems` (scene, request, scenario) and cross-checks its
/// paths on `robot`'s exact shapes.
pub fn run_vamp(
    python: &Path,
    robot: &Robot,
    problems: &[(PathBuf, PathBuf, String)],
) -> Result<VampRun, String> {
    let mut lines = Vec::new();
    let mut worlds = Vec::new();
    for (scene, request, set) in problems {
        let read = |p: &Path| {
            std::fs::read_to_string(p).map_err(|e| format!("cannot read {}: {e}", p.display()))
        };
        let world =
            scene_world(&read(scene)?, 0.0).map_err(|e| format!("{}: {e}", scene.display()))?;
        let p = request_problem(&read(request)?, robot)
            .map_err(|e| format!("{}: {e}", request.display()))?;
        let name = scene.display().to_string();
        lines.push(problem_json(&name, set, &world, &p.start, &p.goal).to_string());
        worlds.push(world);
    }
    let mut child = Command::new(python)
        .args(["-c", DRIVER])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("cannot run {}: {e}", python.display()))?;
    let mut stdin = child.stdin.take().ok_or("no stdin to the driver")?;
    // Written from a thread, so a full pipe on either side cannot deadlock.
    let writer = std::thread::spawn(move || -> std::io::Result<()> {
        for l in &lines {
            writeln!(stdin, "{l}")?;
        }
        Ok(())
    });
    let stdout = child.stdout.take().ok_or("no stdout from the driver")?;
    let mut replies = Vec::new();
    for line in BufReader::new(stdout).lines() {
        let line = line.map_err(|e| format!("reading the driver: {e}"))?;
        let v: serde_json::Value =
            serde_json::from_str(&line).map_err(|e| format!("the driver wrote `{line}`: {e}"))?;
        replies.push(v);
    }
    let output = child
        .wait_with_output()
        .map_err(|e| format!("the driver: {e}"))?;
    let _ = writer.join();
    if let Some(e) = replies
        .first()
        .and_then(|v| v.get("error"))
        .and_then(|e| e.as_str())
    {
        return Err(e.to_string());
    }
    if !output.status.success() {
        let err = String::from_utf8_lossy(&output.stderr);
        return Err(format!(
            "the VAMP driver failed ({}): {}",
            output.status,
            err.lines().last().unwrap_or("")
        ));
    }
    let version = replies
        .first()
        .and_then(|v| v.get("vamp_version"))
        .and_then(|v| v.as_str())
        .ok_or("the driver did not say VAMP's version")?
        .to_string();
    let results = replies.iter().skip(1).collect::<Vec<_>>();
    if results.len() != problems.len() {
        return Err(format!(
            "the driver answered {} of {} problems",
            results.len(),
            problems.len()
        ));
    }
    let limits = robot.limits();
    let results = results
        .into_iter()
        .zip(&worlds)
        .map(|(v, world)| {
            let seconds = |key: &str| v.get(key).and_then(|t| t.as_f64()).unwrap_or(0.0) * 1e-9;
            let path: Vec<Vec<f64>> =
                serde_json::from_value(v.get("path").cloned().unwrap_or_default())
                    .unwrap_or_default();
            // VAMP works in f32: a vertex on a limit may round just past it.
            let path: Vec<Vec<f64>> = path
                .into_iter()
                .map(|q| {
                    q.iter()
                        .zip(limits)
                        .map(|(&x, l)| snap_to_limit(x, l.lower, l.upper))
                        .collect()
                })
                .collect();
            let solved = v.get("solved").and_then(|s| s.as_bool()).unwrap_or(false);
            let cross_check = solved
                .then(|| {
                    check_path(
                        robot,
                        &ExactChecker::new(robot, world),
                        &path,
                        VALIDATION_RESOLUTION,
                    )
                    .err()
                })
                .flatten();
            VampResult {
                name: v
                    .get("name")
                    .and_then(|n| n.as_str())
                    .unwrap_or("?")
                    .to_string(),
                solved,
                planning_time: seconds("planning_ns"),
                simplify_time: seconds("simplify_ns"),
                path,
                cross_check,
            }
        })
        .collect();
    Ok(VampRun {
        python: python.to_path_buf(),
        version,
        results,
    })
}

/// `x` moved onto a limit it passes by no more than f32 rounding.
fn snap_to_limit(x: f64, lower: f64, upper: f64) -> f64 {
    const F32_ROUNDING: f64 = 1e-6;
    if x < lower && x > lower - F32_ROUNDING {
        lower
    } else if x > upper && x < upper + F32_ROUNDING {
        upper
    } else {
        x
    }
}
