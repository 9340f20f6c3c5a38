//! `copac bench recordings`: the main job from recordings, timed.
//!
//! For every task of examples/TASKS.md and every seed, the synthetic
//! recording is rendered to ROS 2 bag bytes first (not timed); then the
//! timed part is what `copac examples/<task>.copa --scene rec.mcap` does:
//! MCAP decode, perception, check, grasp stage, solve, plan and the exact
//! re-check. It prints per task how many runs planned and the median and
//! largest wall time, then the overall median and maximum and the median of
//! every stage. Wall time on a shared machine includes waiting for a core:
//! run it on an idle one, and compare ratios.

use super::{CliError, CliResult};
use crate::perception::recording::{from_recording, Segmenter, SensorOptions};
use crate::pipeline::{run_job, JobOptions, JobTimes};
use crate::plan::bench::distribution;
use crate::robot::Robot;
use crate::sensor::mcap::reader::Recording;
use crate::synth;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub struct BenchRecordingsArgs {
    #[command(flatten)]
    pub cases: super::task_seeds::TaskSeeds,
    /// Folder of the example programs.
    #[arg(long, default_value = "examples")]
    pub examples: PathBuf,
    /// Ignore the recorded labels, segment geometrically, and run each
    /// program rewritten to name parts by mark (`#3`).
    #[arg(long)]
    pub geometric: bool,
}

/// One timed run.
struct Run {
    task: String,
    seed: u64,
    planned: bool,
    wall: f64,
    decode: f64,
    perception: f64,
    job: JobTimes,
    failure: Option<String>,
}

fn run_one(
    task: &str,
    seed: u64,
    program_text: &str,
    robot: &Robot,
    geometric: bool,
    noise: synth::DepthNoise,
) -> Result<Run, String> {
    let synth = synth::generate_with(task, seed, noise).map_err(|e| e.to_string())?;
    let bytes = synth.to_ros2_bag().map_err(|e| e.to_string())?;
    let t0 = Instant::now();
    let recording =
        Recording::from_bytes(&bytes, Path::new("synth.mcap")).map_err(|e| e.to_string())?;
    let read = t0.elapsed().as_secs_f64();
    let sensors = SensorOptions {
        segmenter: if geometric {
            Segmenter::Geometric
        } else {
            Segmenter::Auto
        },
        ..crate::robot::panda_sensor_options()
    };
    let sensed = from_recording(&recording, &sensors).map_err(|e| e.to_string())?;
    let by_mark;
    let program_text = if geometric {
        by_mark = super::bench_marks::with_marks(
            program_text,
            &synth.observation,
            &sensed.observation,
            &sensed.scene,
            sensors.perception.min_mask_pixels,
        )?;
        by_mark.as_str()
    } else {
        program_text
    };
    let program = crate::bench::case::checked_program(task, program_text, &sensed.scene)?;
    let result = run_job(
        &program,
        &sensed.scene,
        Some(&sensed.observation),
        None,
        robot,
        &JobOptions::default(),
    );
    let wall = t0.elapsed().as_secs_f64();
    let (planned, job, failure) = match result {
        Ok(r) => {
            let failure = match &r.motion {
                Some(Ok(_)) if r.all_solved() => None,
                Some(Err(e)) => Some(format!("no motion: {e}")),
                _ => Some(unsolved(&r)),
            };
            (failure.is_none(), r.times, failure)
        }
        Err(e) => (false, JobTimes::default(), Some(job_failure(&e))),
    };
    Ok(Run {
        task: task.to_string(),
        seed,
        planned,
        wall,
        decode: read + sensed.decode_time,
        perception: sensed.perception_time,
        job,
        failure,
    })
}

/// One line for a job whose poses were not all solved: the first such
/// pose, its status, and the first reason the arm rejected a solution.
fn unsolved(r: &crate::pipeline::JobResult) -> String {
    let pose = r
        .steps
        .iter()
        .flat_map(|s| s.solve.poses.iter())
        .find(|p| p.status != crate::solve::PoseStatus::Solved);
    let Some(p) = pose else {
        return "a step was not carried out".to_string();
    };
    let status = format!("{:?}", p.status).to_lowercase();
    match p.rejections.first() {
        Some(first) => format!(
            "pose {} {status}: the arm rejected all {} solutions, e.g. {first}",
            p.name,
            p.rejections.len()
        ),
        None => format!("pose {} {status}", p.name),
    }
}

/// One line for a job that stopped early.
fn job_failure(e: &crate::pipeline::JobError) -> String {
    use crate::pipeline::JobError;
    match e {
        JobError::Program(d) => format!(
            "program: {}",
            d.first().map_or("errors", |d| d.message.as_str())
        ),
        JobError::Grasp { step, error, .. } => format!("step {}: no grasp: {error}", step + 1),
        JobError::Start(why) => format!("start: {why}"),
    }
}

fn ms(seconds: f64) -> String {
    format!("{:.1} ms", seconds * 1e3)
}

fn median(values: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = values.collect();
    distribution(&v).map_or(0.0, |d| d[1])
}

pub fn run(args: BenchRecordingsArgs) -> CliResult {
    let tasks: Vec<String> = args.cases.tasks();
    let robot = Robot::panda();
    let mut runs = Vec::new();
    println!("depth model: {}", args.cases.depth_noise().name());
    println!("task            planned  median      max");
    for task in &tasks {
        let path = args.examples.join(format!("{task}.copa"));
        let text = std::fs::read_to_string(&path)
            .map_err(|e| CliError::input(format!("error: {}: {e}", path.display())))?;
        let mut mine = Vec::new();
        for seed in args.cases.seed_range() {
            eprintln!("copac bench: {task} seed {seed}");
            // A recording the job cannot use is a failed run, not the end of the bench.
            let run = run_one(
                task,
                seed,
                &text,
                &robot,
                args.geometric,
                args.cases.depth_noise(),
            )
            .unwrap_or_else(|why| Run {
                task: task.clone(),
                seed,
                planned: false,
                wall: 0.0,
                decode: 0.0,
                perception: 0.0,
                job: JobTimes::default(),
                failure: Some(why),
            });
            mine.push(run);
        }
        let walls: Vec<f64> = mine
            .iter()
            .filter(|r| r.wall > 0.0)
            .map(|r| r.wall)
            .collect();
        // A task whose every run stopped before the job still gets its row.
        let (med, max) =
            distribution(&walls).map_or(("—".into(), "—".into()), |d| (ms(d[1]), ms(d[3])));
        let planned = mine.iter().filter(|r| r.planned).count();
        println!(
            "{task:<15} {planned:>3}/{:<3}  {med:>9}  {max:>9}",
            mine.len()
        );
        runs.extend(mine);
    }
    // Wall times of every run that got as far as the job (planned or not).
    let walls: Vec<f64> = runs
        .iter()
        .filter(|r| r.wall > 0.0)
        .map(|r| r.wall)
        .collect();
    if let Some([min, med, p95, max]) = distribution(&walls) {
        let planned = runs.iter().filter(|r| r.planned).count();
        println!(
            "all: {planned}/{} planned; wall time min {}, median {}, p95 {}, max {}",
            runs.len(),
            ms(min),
            ms(med),
            ms(p95),
            ms(max)
        );
        // Runs that stopped before the job have no stage times to count.
        let timed: Vec<&Run> = runs.iter().filter(|r| r.wall > 0.0).collect();
        println!(
            "stage medians: decode {}, perception {}, grasp {}, solve {}, plan {}, recheck {} (over the {} runs that reached the job)",
            ms(median(timed.iter().map(|r| r.decode))),
            ms(median(timed.iter().map(|r| r.perception))),
            ms(median(timed.iter().map(|r| r.job.grasp))),
            ms(median(timed.iter().map(|r| r.job.solve))),
            ms(median(timed.iter().map(|r| r.job.plan))),
            ms(median(timed.iter().map(|r| r.job.recheck))),
            timed.len(),
        );
    }
    for r in runs.iter().filter(|r| !r.planned) {
        println!(
            "failed: {} seed {}: {}",
            r.task,
            r.seed,
            r.failure.as_deref().unwrap_or("?")
        );
    }
    Ok(())
}
