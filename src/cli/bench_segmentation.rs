//! `copac bench segmentation`: the geometric segmenter against the
//! synthetic ground truth.
//!
//! For every task and seed the synthetic recording is written as a ROS 2
//! bag and read back with its label topic ignored, as a plain RGB-D
//! recording would be; the segmenter runs on it (timed alone), and its
//! masks are scored against the renderer's exact label images
//! ([`crate::perception::segment::score`]). Per task it prints how many objects
//! reach IoU 0.8 and how many parts are matched by a proposal with IoU
//! 0.6, with the medians, then the totals, the time medians per stage, and
//! every object and part that missed.

use super::{CliError, CliResult, Failure};
use crate::perception::recording::{read_observation, Segmenter, SensorOptions};
use crate::perception::segment::{self, score, SegmentOptions};
use crate::plan::bench::distribution;
use crate::sensor::mcap::reader::Recording;
use crate::synth;
use std::path::Path;

/// IoU an object mask must reach (issue 14).
const OBJECT_IOU: f64 = 0.8;
/// IoU a part proposal must reach to match a ground-truth part.
const PART_IOU: f64 = 0.6;

#[derive(clap::Args, Debug)]
pub struct BenchSegmentationArgs {
    #[command(flatten)]
    pub cases: super::task_seeds::TaskSeeds,
    /// A segmenter threshold NAME=VALUE (see `copac scene inspect --help`); repeatable.
    #[arg(long = "segment-option", value_name = "NAME=VALUE")]
    pub options: Vec<String>,
}

/// One recording's result.
struct Trial {
    task: String,
    seed: u64,
    score: score::Score,
    stages: Vec<(&'static str, f64)>,
}

fn run_one(
    task: &str,
    seed: u64,
    noise: synth::DepthNoise,
    opts: &SegmentOptions,
) -> Result<Trial, String> {
    let synth = synth::generate_with(task, seed, noise).map_err(|e| e.to_string())?;
    let bytes = synth.to_ros2_bag().map_err(|e| e.to_string())?;
    let rec = Recording::from_bytes(&bytes, Path::new("synth.mcap")).map_err(|e| e.to_string())?;
    let sensors = SensorOptions {
        segmenter: Segmenter::Geometric,
        ..SensorOptions::default()
    };
    let (obs, capsules, _) = read_observation(&rec, &sensors).map_err(|e| e.to_string())?;
    if obs.views.iter().any(|v| v.labels.is_some()) || !obs.labels.entries.is_empty() {
        return Err("the recording's labels were not ignored".into());
    }
    let seg =
        segment::segment(&obs, &capsules, opts, &sensors.perception).map_err(|e| e.to_string())?;
    let truth: Vec<_> = synth
        .observation
        .views
        .iter()
        .filter_map(|v| v.labels.as_ref())
        .collect();
    if truth.len() != seg.images.len() {
        return Err("ground truth has a different number of cameras".into());
    }
    let found: Vec<_> = seg.images.iter().collect();
    let score = score::score(
        &truth,
        &synth.observation.labels,
        &found,
        &seg.table.label_map(),
        sensors.perception.min_mask_pixels,
    );
    Ok(Trial {
        task: task.into(),
        seed,
        score,
        stages: seg.stages,
    })
}

/// Why a part missed: mostly unlabelled (lost), split over several
/// proposals, merged with a neighbour, or both.
fn miss_kind(m: &score::Match) -> &'static str {
    if m.labelled < 0.75 && m.covered > 0.75 * m.labelled {
        return "lost";
    }
    match (m.covered < 0.75, m.inside < 0.75) {
        (true, true) => "split and merged",
        (true, false) => "split",
        (false, true) => "merged",
        (false, false) => "shifted",
    }
}

fn median(values: &[f64]) -> f64 {
    distribution(values).map_or(0.0, |d| d[1])
}

fn percent(k: usize, n: usize) -> String {
    if n == 0 {
        "-".into()
    } else {
        format!("{:.1}%", 100.0 * k as f64 / n as f64)
    }
}

/// One table row: objects and parts of some trials.
fn row(label: &str, trials: &[&Trial]) {
    let objects: Vec<f64> = trials
        .iter()
        .flat_map(|t| t.score.objects.iter().map(|m| m.iou))
        .collect();
    let parts: Vec<f64> = trials
        .iter()
        .flat_map(|t| t.score.parts.iter().map(|m| m.iou))
        .collect();
    let good = objects.iter().filter(|&&i| i >= OBJECT_IOU).count();
    let matched = parts.iter().filter(|&&i| i >= PART_IOU).count();
    // Parts of the objects that were found: the part stage judged apart
    // from the object stage's misses.
    let (mut inside, mut inside_matched) = (0, 0);
    for t in trials {
        for m in &t.score.parts {
            let found = t
                .score
                .objects
                .iter()
                .any(|o| o.object == m.object && o.iou >= OBJECT_IOU);
            if found {
                inside += 1;
                inside_matched += (m.iou >= PART_IOU) as usize;
            }
        }
    }
    let time: Vec<f64> = trials
        .iter()
        .map(|t| t.stages.iter().map(|s| s.1).sum::<f64>())
        .collect();
    println!(
        "{label:<15} {:>4} {:>7} {:>6.3}  {:>4} {:>7} {:>6.3}  {:>4} {:>7}  {:>8.1} ms",
        objects.len(),
        percent(good, objects.len()),
        median(&objects),
        parts.len(),
        percent(matched, parts.len()),
        median(&parts),
        inside,
        percent(inside_matched, inside),
        median(&time) * 1e3
    );
}

pub fn run(args: BenchSegmentationArgs) -> CliResult {
    let mut opts = SegmentOptions::default();
    for o in &args.options {
        opts.set(o)
            .map_err(|e| CliError::new(Failure::Usage, format!("error: --segment-option {e}")))?;
    }
    let tasks: Vec<String> = args.cases.tasks();
    let mut trials = Vec::new();
    let mut failed = Vec::new();
    for task in &tasks {
        for seed in args.cases.seed_range() {
            match run_one(task, seed, args.cases.depth_noise(), &opts) {
                Ok(t) => trials.push(t),
                Err(why) => failed.push(format!("{task} seed {seed}: {why}")),
            }
        }
    }
    println!("depth model: {}", args.cases.depth_noise().name());
    println!(
        "objects: n, share with IoU ≥ {OBJECT_IOU}, median IoU; parts: n, share matched with IoU ≥ {PART_IOU}, median best IoU; parts of the objects found (object IoU ≥ {OBJECT_IOU}): n, share matched; segmentation time median"
    );
    println!(
        "task               n  IoU≥0.8 median     n  matched median  in found objects      time"
    );
    println!("                                                          n  matched");
    for task in &tasks {
        let mine: Vec<&Trial> = trials.iter().filter(|t| &t.task == task).collect();
        row(task, &mine);
    }
    let all: Vec<&Trial> = trials.iter().collect();
    row("all", &all);
    if let Some(first) = trials.first() {
        let stages: Vec<String> = first
            .stages
            .iter()
            .enumerate()
            .map(|(k, (name, _))| {
                let v: Vec<f64> = trials
                    .iter()
                    .filter_map(|t| t.stages.get(k).map(|s| s.1))
                    .collect();
                format!("{name} {:.1} ms", median(&v) * 1e3)
            })
            .collect();
        let total: Vec<f64> = trials
            .iter()
            .map(|t| t.stages.iter().map(|s| s.1).sum::<f64>())
            .collect();
        let [_, med, _, max] = distribution(&total).unwrap_or([0.0; 4]);
        let cams = "2 cameras of 640×480 px";
        println!(
            "time ({cams}): median {:.1} ms, max {:.1} ms; stage medians: {}",
            med * 1e3,
            max * 1e3,
            stages.join(", ")
        );
    }
    for t in &trials {
        for m in t.score.objects.iter().filter(|m| m.iou < OBJECT_IOU) {
            println!(
                "object below {OBJECT_IOU}: {} seed {}: {} ({} px) IoU {:.3}, covers {:.0}% of it, {:.0}% of it inside",
                t.task,
                t.seed,
                m.name,
                m.pixels,
                m.iou,
                100.0 * m.covered,
                100.0 * m.inside
            );
        }
        for m in t.score.parts.iter().filter(|m| m.iou < PART_IOU) {
            println!(
                "part unmatched: {} seed {}: {} ({} px) best IoU {:.3}, covers {:.0}% of it, {:.0}% of it inside, {:.0}% of it labelled ({})",
                t.task,
                t.seed,
                m.name,
                m.pixels,
                m.iou,
                100.0 * m.covered,
                100.0 * m.inside,
                100.0 * m.labelled,
                miss_kind(m)
            );
        }
        for name in &t.score.unscored {
            println!(
                "not scored (under the minimum mask): {} seed {}: {name}",
                t.task, t.seed
            );
        }
    }
    for f in &failed {
        println!("failed: {f}");
    }
    if failed.is_empty() {
        Ok(())
    } else {
        Err(CliError::new(
            Failure::Input,
            format!("error: {} recording(s) failed", failed.len()),
        ))
    }
}
