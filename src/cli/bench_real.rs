//! `copac bench real DIR`: the geometric segmenter on a folder of real
//! RGB-D frames, scored against drawn object boxes ([`crate::bench::real`]).
//! Prints per-frame and total figures and writes each frame's annotated
//! object image (and its part image) into `--images`.

use super::{write_atomic, CliError, CliResult, Failure};
use crate::bench::real::{self, FrameResult};
use crate::perception::annotate;
use crate::perception::segment::{self, SegmentOptions};
use crate::perception::PerceptionOptions;
use crate::sensor::observation::RgbImage;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct BenchRealArgs {
    /// Folder of NAME-color.png + NAME-depth.png frames, an intrinsics
    /// file and boxes.json (e.g. ../shared/real-rgbd/ucn-demo).
    pub dir: PathBuf,
    /// Where the annotated images go (default: DIR/copac-bench-real).
    #[arg(long)]
    pub images: Option<PathBuf>,
    /// A segmenter threshold NAME=VALUE; repeatable.
    #[arg(long = "segment-option", value_name = "NAME=VALUE")]
    pub options: Vec<String>,
}

fn write_png(path: &std::path::Path, img: &RgbImage) -> CliResult {
    let png = annotate::encode_png(img)
        .map_err(|e| CliError::new(Failure::Internal, format!("error: {e}")))?;
    write_atomic(path, &png)
}

/// The colour image with what stood on the table tinted red.
fn foreground_image(r: &FrameResult, opts: &SegmentOptions) -> Result<RgbImage, CliError> {
    let obs = &r.observation;
    let fg = segment::foreground::foreground(obs, &[], opts, &PerceptionOptions::default())
        .map_err(|e| CliError::new(Failure::Internal, format!("error: {e}")))?;
    let Some(mut img) = obs.views[0].rgb.clone() else {
        return Err(CliError::input("error: the frame has no colour image"));
    };
    for s in fg.samples.iter().filter(|s| s.view == 0) {
        let i = 3 * s.pixel as usize;
        let px = &mut img.data[i..i + 3];
        px[0] = (px[0] as f32 * 0.3 + 178.0) as u8;
        px[1] = (px[1] as f32 * 0.3) as u8;
        px[2] = (px[2] as f32 * 0.3) as u8;
    }
    Ok(img)
}

fn images(r: &FrameResult, dir: &std::path::Path, opts: &SegmentOptions) -> CliResult {
    write_png(
        &dir.join(format!("{}-foreground.png", r.name)),
        &foreground_image(r, opts)?,
    )?;
    let obs = &r.observation;
    let scene = &r.perceived.scene;
    let objects = annotate::objects_image(&obs.views, &obs.labels, scene, 0)
        .map_err(|e| CliError::new(Failure::Internal, format!("error: {e}")))?;
    write_png(&dir.join(format!("{}-objects.png", r.name)), &objects)?;
    let parts = annotate::parts_image(&obs.views, &obs.labels, scene, 0, None, 0.0)
        .map_err(|e| CliError::new(Failure::Internal, format!("error: {e}")))?;
    write_png(&dir.join(format!("{}-parts.png", r.name)), &parts)
}

pub fn run(a: BenchRealArgs) -> CliResult {
    if !a.dir.is_dir() {
        return Err(CliError::input(format!(
            "error: {} is not a folder: the real frames are read from ../shared/real-rgbd/ucn-demo (never from the project); they are absent on this machine",
            a.dir.display()
        )));
    }
    let mut opts = SegmentOptions::default();
    for o in &a.options {
        opts.set(o)
            .map_err(|e| CliError::new(Failure::Usage, format!("error: --segment-option {e}")))?;
    }
    let folder = real::read_folder(&a.dir).map_err(|e| CliError::input(format!("error: {e}")))?;
    let out = a
        .images
        .clone()
        .unwrap_or_else(|| a.dir.join("copac-bench-real"));
    std::fs::create_dir_all(&out)
        .map_err(|e| CliError::input(format!("error: cannot create {}: {e}", out.display())))?;
    println!(
        "{:<10} {:>6} {:>6} {:>10} {:>7} {:>9} {:>10} {:>13}",
        "frame", "drawn", "found", "predicted", "merges", "spurious", "segment", "parts/object"
    );
    println!("{:>78}", "median max");
    let (mut drawn, mut found, mut merges, mut spurious) = (0, 0, 0, 0);
    let mut times = Vec::new();
    let mut notes = Vec::new();
    let mut all_parts = Vec::new();
    for frame in &folder.frames {
        let r = real::run_frame(&folder, frame, &opts)
            .map_err(|e| CliError::input(format!("error: frame {}: {e}", frame.name)))?;
        let ms = r.segmented.seconds() * 1000.0;
        times.push(ms);
        images(&r, &out, &opts)?;
        let Some(s) = &r.score else {
            println!(
                "{:<10} {:>6} {:>6} {:>10} {:>7} {:>9} {:>7.1} ms",
                r.name,
                "-",
                "-",
                r.segmented.table.objects.len(),
                "-",
                "-",
                ms
            );
            continue;
        };
        drawn += s.drawn;
        found += s.found.len();
        merges += s.merges.len();
        spurious += s.spurious.len();
        // Parts of each found object, as a person would count them.
        let parts_of = |object: &str| {
            let table = &r.segmented.table.objects;
            table
                .iter()
                .find(|o| o.name == object)
                .map_or(0, |o| o.parts.len())
        };
        let mut counts: Vec<usize> = s.found.iter().map(|(_, p, _)| parts_of(p)).collect();
        let listed: Vec<String> = s
            .found
            .iter()
            .zip(&counts)
            .map(|((d, _, _), n)| format!("{d} {n}"))
            .collect();
        notes.push(format!(
            "  {}: parts of found objects: {}",
            r.name,
            listed.join(", ")
        ));
        all_parts.extend(&counts);
        counts.sort_unstable();
        println!(
            "{:<10} {:>6} {:>6} {:>10} {:>7} {:>9} {:>7.1} ms {:>6} {:>5}",
            r.name,
            s.drawn,
            s.found.len(),
            s.predicted,
            s.merges.len(),
            s.spurious.len(),
            ms,
            counts
                .get(counts.len() / 2)
                .map_or("-".into(), |c| c.to_string()),
            counts.last().map_or("-".into(), |c| c.to_string()),
        );
        for (p, held) in &s.merges {
            notes.push(format!("  {}: {p} merges {}", r.name, held.join(" + ")));
        }
        if !s.missed.is_empty() {
            notes.push(format!("  {}: missed {}", r.name, s.missed.join(", ")));
        }
        if !s.spurious.is_empty() {
            notes.push(format!("  {}: spurious {}", r.name, s.spurious.join(", ")));
        }
    }
    times.sort_by(f64::total_cmp);
    let median = times.get(times.len() / 2).copied().unwrap_or(0.0);
    all_parts.sort_unstable();
    if let (Some(mid), Some(max)) = (all_parts.get(all_parts.len() / 2), all_parts.last()) {
        println!(
            "parts per found object: median {mid}, max {max}, mean {:.1} over {} objects",
            all_parts.iter().sum::<usize>() as f64 / all_parts.len() as f64,
            all_parts.len()
        );
    }
    if drawn > 0 {
        println!(
            "total: {found}/{drawn} drawn objects found ({:.0}%), {merges} merge(s), {spurious} spurious object(s); segmentation median {median:.1} ms, max {:.1} ms per frame",
            100.0 * found as f64 / drawn as f64,
            times.last().copied().unwrap_or(0.0)
        );
    }
    for n in notes {
        println!("{n}");
    }
    println!("annotated images in {}", out.display());
    Ok(())
}
