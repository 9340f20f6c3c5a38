//! The MotionBenchMaker benchmark: solve folders of `sceneNNNN.yaml` +
//! `requestNNNN.yaml` problems, re-validate every path densely with the
//! exact model and the timed trajectory against the limits, and summarise
//! the time distribution.

use super::motion::plan_motion_certified;
use super::moveit::{request_problem, scene_world};
use super::timing::{limit_violations, time_free};
use super::trajectory::JointTrajectory;
use super::validate::{check_path, VALIDATION_RESOLUTION};
use super::PlanOptions;
use crate::robot::collision::{Checker, ExactChecker};
use crate::robot::Robot;
use std::path::{Path, PathBuf};

/// One problem's outcome. Times in seconds.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ProblemResult {
    pub name: String,
    pub solved: bool,
    pub planning_time: f64,
    pub simplify_time: f64,
    pub vertices: usize,
    pub checks: u64,
    /// Trajectory duration, seconds.
    pub duration: f64,
    /// Seconds spent on the time-optimal parameterisation, and
    /// seconds of the whole timing (TOPP, filtering, 1 kHz sampling and
    /// limit checks; not the blend collision checks).
    pub topp_time: f64,
    pub timing_time: f64,
    /// Seconds to build the world's collision geometry and the checker
    /// (with `--as-cloud`: sampling the surfaces, the grid and its
    /// distance field); not part of the planning time.
    pub build_time: f64,
    pub error: Option<String>,
}

impl ProblemResult {
    pub fn total_time(&self) -> f64 {
        self.planning_time + self.simplify_time
    }
}

/// The (scene, request) pairs of a folder, sorted by name.
pub fn problems_in(dir: &Path) -> Result<Vec<(PathBuf, PathBuf)>, String> {
    let entries =
        std::fs::read_dir(dir).map_err(|e| format!("cannot read folder {}: {e}", dir.display()))?;
    let mut out = Vec::new();
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().to_string();
        if let Some(id) = name
            .strip_prefix("scene")
            .and_then(|r| r.strip_suffix(".yaml"))
        {
            let request = dir.join(format!("request{id}.yaml"));
            if request.is_file() {
                out.push((entry.path(), request));
            }
        }
    }
    out.sort();
    if out.is_empty() {
        return Err(format!(
            "{}: no sceneNNNN.yaml with a matching requestNNNN.yaml",
            dir.display()
        ));
    }
    Ok(out)
}

/// Obstacles given only as a point cloud sampled from their surfaces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AsCloud {
    /// Distance between samples, metres.
    pub spacing: f64,
    /// Radius of every sample, metres.
    pub radius: f64,
}

/// Solves one problem and validates the result.
pub fn run_problem(
    robot: &Robot,
    scene: &Path,
    request: &Path,
    options: &PlanOptions,
) -> ProblemResult {
    run_problem_with(robot, scene, request, options, None)
}

/// [`run_problem`], optionally with the obstacles turned into clouds.
pub fn run_problem_with(
    robot: &Robot,
    scene: &Path,
    request: &Path,
    options: &PlanOptions,
    as_cloud: Option<AsCloud>,
) -> ProblemResult {
    let name = scene.display().to_string();
    let fail = |error: String| ProblemResult {
        name: name.clone(),
        solved: false,
        planning_time: 0.0,
        simplify_time: 0.0,
        vertices: 0,
        checks: 0,
        duration: 0.0,
        topp_time: 0.0,
        timing_time: 0.0,
        build_time: 0.0,
        error: Some(error),
    };
    let read = |p: &Path| {
        std::fs::read_to_string(p).map_err(|e| format!("cannot read {}: {e}", p.display()))
    };
    let (scene_text, request_text) = match (read(scene), read(request)) {
        (Ok(s), Ok(r)) => (s, r),
        (Err(e), _) | (_, Err(e)) => return fail(e),
    };
    let built = std::time::Instant::now();
    let world = match scene_world(&scene_text, 0.0) {
        Ok(w) => match as_cloud {
            Some(c) => w.as_point_clouds(c.spacing, c.radius),
            None => w,
        },
        Err(e) => return fail(format!("{}: {e}", scene.display())),
    };
    let problem = match request_problem(&request_text, robot) {
        Ok(p) => p,
        Err(e) => return fail(format!("{}: {e}", request.display())),
    };
    for (what, q) in [("start", &problem.start), ("goal", &problem.goal)] {
        if let Err(e) = robot.check_configuration(q, 1e-9) {
            return fail(format!("{what}: {e}"));
        }
    }
    let mut checker = Checker::new(robot, &world);
    let build_time = built.elapsed().as_secs_f64();
    // As in the pipeline: where the spheres reject an end, the judge decides.
    let close = !checker.spheres_free(&problem.start) || !checker.spheres_free(&problem.goal);
    checker.set_exact_fallback(close);
    let exact = ExactChecker::new(robot, &world);
    // The dense re-check with the exact shapes; a path it rejects is planned
    // again. Planning times count the search and simplification only.
    let certify = |path: &[Vec<f64>]| {
        check_path(robot, &exact, path, VALIDATION_RESOLUTION)
            .map_err(|e| format!("dense re-check: {e}"))
    };
    let plan = match plan_motion_certified(
        &mut checker,
        &problem.start,
        &problem.goal,
        &options.rrt,
        &options.simplify,
        certify,
    ) {
        Ok(p) => p,
        Err(e) => return fail(format!("{e:?}")),
    };
    let mut result = ProblemResult {
        name: name.clone(),
        solved: true,
        planning_time: plan.planning_time,
        simplify_time: plan.simplify_time,
        vertices: plan.path.len(),
        checks: plan.checks,
        duration: 0.0,
        topp_time: 0.0,
        timing_time: 0.0,
        build_time,
        error: None,
    };
    let mut traj = JointTrajectory::new(robot.joint_names());
    match time_free(robot, &exact, &plan.path, &options.timing, &mut traj) {
        Ok(t) => {
            result.duration = t.end_time;
            result.topp_time = t.topp_time;
            result.timing_time = t.timing_time;
        }
        Err(e) => {
            result.solved = false;
            result.error = Some(format!("timing: {e}"));
            return result;
        }
    }
    if let Some(v) = limit_violations(&traj, robot.limits()).first() {
        result.solved = false;
        result.error = Some(format!("limits: {v}"));
    }
    result
}

/// min, median, p95, max of `values` (nearest-rank percentiles).
pub fn distribution(values: &[f64]) -> Option<[f64; 4]> {
    if values.is_empty() {
        return None;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let rank = |p: f64| v[((p * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1];
    Some([v[0], rank(0.5), rank(0.95), v[v.len() - 1]])
}
