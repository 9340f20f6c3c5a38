//! `copac scene synth|inspect` and `copac annotate`.

use super::{write_atomic, CliError, CliResult, Failure};
use crate::output::results_mcap as export;
use crate::perception::annotate::{self, GRASP_MARGIN, TASK_MARGIN};
use crate::perception::learned::{self, LearnedOptions};
use crate::perception::recording::{
    load_mcap, CameraTopics, Segmenter, SensorOptions, SensorScene,
};
use crate::scene::model::PartGeometry;
use crate::scene::SceneError;
use crate::sensor::segmentation::SegmentationTable;
use crate::synth::{self, bag::Flavor};
use std::path::PathBuf;
use std::sync::Arc;

/// How to find cameras and frames in a recording (RealSense defaults
/// need no flag).
#[derive(clap::Args, Debug, Clone, Default)]
pub struct SensorArgs {
    /// Robot base frame the scene is expressed in.
    #[arg(long, default_value = "panda_link0")]
    pub base_frame: String,
    /// A camera with RealSense topic names under PREFIX (e.g.
    /// /wrist/camera); repeatable. Default: every */color/image_raw.
    #[arg(long = "camera", value_name = "PREFIX")]
    pub cameras: Vec<String>,
    /// A camera with arbitrary topics COLOR,INFO,DEPTH[,LABELS]; repeatable.
    #[arg(long = "camera-topics", value_name = "COLOR,INFO,DEPTH[,LABELS]")]
    pub camera_topics: Vec<String>,
    /// Topic of the segmentation label table.
    #[arg(long, default_value = crate::sensor::segmentation::LABELS_TOPIC)]
    pub labels_topic: String,
    /// Masks from: auto (the label topic, else geometric segmentation),
    /// geometric (ignore recorded labels), recorded (label topic only),
    /// onnx:MODEL.onnx (a YOLOv8-seg / FastSAM export or a mask model),
    /// sam:ENCODER.onnx,DECODER.onnx (SAM's automatic masks); the last two
    /// in builds with the `onnx` feature.
    #[arg(
        long,
        default_value = "auto",
        value_name = "auto|geometric|recorded|onnx:MODEL|sam:ENC,DEC"
    )]
    pub segmenter: String,
    /// A segmenter threshold NAME=VALUE, unit in the name: geometric
    /// (voxel_mm, smooth_angle_deg, split_touching, ...) or learned
    /// (points_per_side, pred_iou_thresh, conf_thresh, image_size, ...);
    /// repeatable (docs/recordings.md).
    #[arg(long = "segment-option", value_name = "NAME=VALUE")]
    pub segment_options: Vec<String>,
}

impl SensorArgs {
    /// The loader options these flags describe.
    pub fn options(&self) -> Result<SensorOptions, CliError> {
        let mut o = SensorOptions {
            base_frame: self.base_frame.clone(),
            labels_topic: self.labels_topic.clone(),
            segmenter: match Segmenter::parse(&self.segmenter) {
                Ok(Segmenter::Learned(model)) => Segmenter::Learned(
                    model.with_progress(Arc::new(|line| eprintln!("copac: {line}"))),
                ),
                Ok(other) => other,
                Err(e) => {
                    return Err(CliError::new(
                        Failure::Usage,
                        format!("error: --segmenter {e}"),
                    ))
                }
            },
            ..crate::robot::panda_sensor_options()
        };
        for assignment in &self.segment_options {
            let name = assignment.split_once('=').map_or("", |(n, _)| n.trim());
            let set = if LearnedOptions::knows(name) {
                o.learned.set(assignment)
            } else {
                o.segment.set(assignment).map_err(|e| {
                    format!(
                        "{e}; the learned segmenter's: {}",
                        learned::OPTION_NAMES.join(", ")
                    )
                })
            };
            set.map_err(|e| CliError::new(Failure::Usage, format!("error: --segment-option {e}")))?;
        }
        o.cameras.extend(
            self.cameras
                .iter()
                .map(|p| CameraTopics::realsense(p.trim_end_matches('/'))),
        );
        for spec in &self.camera_topics {
            let parts: Vec<&str> = spec.split(',').map(str::trim).collect();
            match parts.as_slice() {
                [c, i, d] | [c, i, d, _] => o.cameras.push(CameraTopics {
                    color: c.to_string(),
                    info: i.to_string(),
                    depth: d.to_string(),
                    labels: parts.get(3).map(|s| s.to_string()),
                }),
                _ => {
                    return Err(CliError::new(
                        Failure::Usage,
                        format!(
                            "error: --camera-topics `{spec}`: expected COLOR,INFO,DEPTH[,LABELS]"
                        ),
                    ))
                }
            }
        }
        Ok(o)
    }
}

#[derive(clap::Args, Debug)]
pub struct SceneArgs {
    #[command(subcommand)]
    pub command: SceneCommand,
}

#[derive(clap::Subcommand, Debug)]
pub enum SceneCommand {
    /// Generate a synthetic RGB-D recording of a paper task.
    Synth(SynthArgs),
    /// Show a recording's channels, cameras, parts and warnings.
    Inspect(InspectArgs),
    /// Write the perceived scene (fused cloud, modeled parts) as a
    /// Foxglove MCAP.
    Export(ExportArgs),
    /// Add segmentation (label PNGs + label table) to a recording.
    Label(LabelArgs),
    /// Write a recording from colour + depth image files and intrinsics.
    FromRgbd(super::scene_rgbd::FromRgbdArgs),
    /// Table statistics of each camera's depth: plane residual std, share
    /// off the plane, residual correlation, missing depth.
    DepthStats(DepthStatsArgs),
}

#[derive(clap::Args, Debug)]
pub struct LabelArgs {
    /// The recording to copy.
    pub mcap: PathBuf,
    /// Label table JSON (copac.segmentation/1).
    #[arg(long, required_unless_present = "auto")]
    pub table: Option<PathBuf>,
    /// PREFIX=mask.png: 8/16-bit grayscale label PNG for the camera under
    /// PREFIX (e.g. /camera/camera=mask.png); repeatable.
    #[arg(
        long = "mask",
        value_name = "PREFIX=PNG",
        required_unless_present = "auto"
    )]
    pub masks: Vec<String>,
    /// Segment geometrically (or with --segmenter onnx:MODEL, by the
    /// model) and write those masks (no --table, --mask).
    #[arg(long, conflicts_with_all = ["table", "masks"])]
    pub auto: bool,
    #[arg(short, long)]
    pub output: PathBuf,
    #[command(flatten)]
    pub sensors: SensorArgs,
}

#[derive(clap::Args, Debug)]
pub struct DepthStatsArgs {
    /// Recordings (MCAP); every camera of each is measured.
    #[arg(required = true)]
    pub mcaps: Vec<PathBuf>,
    #[command(flatten)]
    pub sensors: SensorArgs,
}

#[derive(clap::Args, Debug)]
pub struct ExportArgs {
    pub mcap: PathBuf,
    /// Output MCAP file (Foxglove JSON channels).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Keep every Nth depth pixel in the cloud.
    #[arg(long, default_value_t = 2)]
    pub stride: usize,
    #[command(flatten)]
    pub sensors: SensorArgs,
}

#[derive(clap::Args, Debug)]
pub struct SynthArgs {
    /// Task stem from examples/TASKS.md (e.g. hammer_nail).
    pub task: String,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output MCAP file.
    #[arg(short, long)]
    pub output: PathBuf,
    /// ros2 (rosbag2, CDR) or foxglove (JSON).
    #[arg(long, default_value = "ros2", value_parser = ["ros2", "foxglove"])]
    pub format: String,
    #[command(flatten)]
    pub depth: DepthNoiseArg,
}

/// `--depth-noise`, shared by every command that renders recordings.
#[derive(clap::Args, Debug, Clone)]
pub struct DepthNoiseArg {
    /// Depth model of the synthetic cameras: realistic (a D435's
    /// correlated noise, shadows, flying pixels) or ideal (i.i.d. noise,
    /// the model before issue 20).
    #[arg(long = "depth-noise", default_value = "realistic", value_name = "realistic|ideal", value_parser = parse_depth_noise)]
    pub depth_noise: synth::DepthNoise,
}

fn parse_depth_noise(name: &str) -> Result<synth::DepthNoise, String> {
    synth::DepthNoise::from_name(name).ok_or_else(|| {
        format!(
            "`{name}`: expected {}",
            synth::DepthNoise::NAMES.join(" or ")
        )
    })
}

#[derive(clap::Args, Debug)]
pub struct InspectArgs {
    pub mcap: PathBuf,
    #[command(flatten)]
    pub sensors: SensorArgs,
    /// Print the perceived scene as JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args, Debug)]
pub struct AnnotateArgs {
    pub mcap: PathBuf,
    /// objects: coarse Set-of-Mark; parts: modeled parts.
    #[arg(long, value_parser = ["objects", "parts"])]
    pub stage: String,
    /// Crop to this object (fine stage).
    #[arg(long)]
    pub object: Option<String>,
    /// Crop margin: grasp (10%) or task (20%).
    #[arg(long = "for", default_value = "grasp", value_parser = ["grasp", "task"])]
    pub purpose: String,
    /// Camera view index.
    #[arg(long, default_value_t = 0)]
    pub view: usize,
    #[arg(short, long)]
    pub output: PathBuf,
    #[command(flatten)]
    pub sensors: SensorArgs,
}

fn input(e: SceneError) -> CliError {
    CliError::input(format!("error: {e}"))
}

pub fn run(args: SceneArgs) -> CliResult {
    match args.command {
        SceneCommand::Synth(a) => run_synth(a),
        SceneCommand::Inspect(a) => run_inspect(a),
        SceneCommand::Export(a) => run_export(a),
        SceneCommand::Label(a) => run_label(a),
        SceneCommand::FromRgbd(a) => super::scene_rgbd::run(a),
        SceneCommand::DepthStats(a) => super::depth_stats::run(&a.mcaps, a.sensors.options()?),
    }
}

/// The geometric segmentation of a recording: its label table and one
/// mask per camera prefix.
fn auto_masks(
    a: &LabelArgs,
) -> Result<
    (
        SegmentationTable,
        Vec<(String, crate::sensor::camera::LabelImage)>,
    ),
    CliError,
> {
    let mut sensors = a.sensors.clone();
    if !(sensors.segmenter.starts_with("onnx:") || sensors.segmenter.starts_with("sam:")) {
        sensors.segmenter = "geometric".into();
    }
    let s = load(&a.mcap, &sensors)?;
    let mut masks = Vec::new();
    for v in &s.observation.views {
        let Some(prefix) = v.camera.name.strip_suffix("/color/image_raw") else {
            return Err(CliError::input(format!(
                "error: camera {} does not follow the RealSense topic names (PREFIX/color/image_raw), so its label topic cannot be named",
                v.camera.name
            )));
        };
        let Some(labels) = &v.labels else { continue };
        masks.push((prefix.to_string(), labels.clone()));
    }
    Ok((
        SegmentationTable::from_label_map(&s.observation.labels),
        masks,
    ))
}

fn run_label(a: LabelArgs) -> CliResult {
    use crate::sensor::label_writer::label_image_from_png;
    if a.auto {
        let (table, masks) = auto_masks(&a)?;
        return write_labelled(&a, &table, &masks);
    }
    let Some(table_path) = &a.table else {
        return Err(CliError::new(
            Failure::Usage,
            "error: --table is required without --auto",
        ));
    };
    let table_text = super::read_text(table_path)?;
    let table = SegmentationTable::from_json(&table_text)
        .map_err(|e| CliError::input(format!("error: {}: {e}", table_path.display())))?;
    let mut masks = Vec::new();
    for spec in &a.masks {
        let Some((prefix, png)) = spec.split_once('=') else {
            return Err(CliError::new(
                Failure::Usage,
                format!("error: --mask `{spec}`: expected PREFIX=PNG"),
            ));
        };
        let bytes = std::fs::read(png)
            .map_err(|e| CliError::input(format!("error: cannot read {png}: {e}")))?;
        masks.push((
            prefix.trim_end_matches('/').to_string(),
            label_image_from_png(&bytes, png).map_err(input)?,
        ));
    }
    write_labelled(&a, &table, &masks)
}

/// Copies the recording with `table` and `masks` as its segmentation.
fn write_labelled(
    a: &LabelArgs,
    table: &SegmentationTable,
    masks: &[(String, crate::sensor::camera::LabelImage)],
) -> CliResult {
    let bytes = std::fs::read(&a.mcap)
        .map_err(|e| CliError::input(format!("error: cannot read {}: {e}", a.mcap.display())))?;
    let out = crate::sensor::label_writer::add_segmentation(&bytes, &a.mcap, table, masks)
        .map_err(input)?;
    write_atomic(&a.output, &out)?;
    println!(
        "wrote {} with {} label image(s) and {} labelled object(s)",
        a.output.display(),
        masks.len(),
        table.objects.len()
    );
    Ok(())
}

fn run_export(a: ExportArgs) -> CliResult {
    let s = load(&a.mcap, &a.sensors)?;
    let cloud = export::coloured_cloud(&s.observation, a.stride);
    let n = cloud.len();
    let results = export::Results {
        scene: Some(&s.scene),
        cloud,
        ..Default::default()
    };
    let bytes = export::write_results(&s.scene.frame, &results)
        .map_err(|e| CliError::new(Failure::Internal, format!("error: {e}")))?;
    write_atomic(&a.output, &bytes)?;
    let parts: usize = s.scene.objects.iter().map(|o| o.parts.len()).sum();
    println!(
        "wrote {} ({} KiB): {n} cloud points, {parts} parts",
        a.output.display(),
        bytes.len() / 1024
    );
    Ok(())
}

fn run_synth(a: SynthArgs) -> CliResult {
    let out = synth::generate_with(&a.task, a.seed, a.depth.depth_noise)
        .map_err(|e| CliError::new(Failure::Usage, format!("error: {e}")))?;
    let flavor = if a.format == "foxglove" {
        Flavor::Foxglove
    } else {
        Flavor::Ros2
    };
    let bytes = out
        .to_mcap(flavor)
        .map_err(|e| CliError::new(Failure::Internal, format!("error: {e}")))?;
    write_atomic(&a.output, &bytes)?;
    let parts: usize = out.ground_truth.objects.iter().map(|o| o.parts.len()).sum();
    println!(
        "wrote {} ({} KiB): task {}, seed {}, {} depth, {} cameras, {} objects, {} parts",
        a.output.display(),
        bytes.len() / 1024,
        a.task,
        a.seed,
        a.depth.depth_noise.name(),
        out.observation.views.len(),
        out.ground_truth.objects.len(),
        parts
    );
    Ok(())
}

fn load(path: &std::path::Path, sensors: &SensorArgs) -> Result<SensorScene, CliError> {
    load_mcap(path, &sensors.options()?).map_err(input)
}

/// `v` with `decimals`, never printing a negative zero.
fn num(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => s,
    }
}

fn cm(p: &nalgebra::Point3<f64>) -> String {
    format!(
        "({}, {}, {}) cm",
        num(p.x * 100.0, 1),
        num(p.y * 100.0, 1),
        num(p.z * 100.0, 1)
    )
}

fn unit(v: &nalgebra::Vector3<f64>) -> String {
    format!("({}, {}, {})", num(v.x, 3), num(v.y, 3), num(v.z, 3))
}

fn run_inspect(a: InspectArgs) -> CliResult {
    let s = load(&a.mcap, &a.sensors)?;
    if a.json {
        let text = serde_json::to_string_pretty(&s.scene)
            .map_err(|e| CliError::new(Failure::Internal, e.to_string()))?;
        println!("{text}");
        return Ok(());
    }
    println!("{}: {} channels", a.mcap.display(), s.channels.len());
    for (topic, schema, count) in &s.channels {
        println!("  {topic}  [{schema}]  {count} message(s)");
    }
    println!("cameras:");
    for v in &s.observation.views {
        let c = &v.camera;
        let p = c.base_from_camera.translation.vector;
        println!(
            "  {}: {}×{} px, fx {:.1} px, fy {:.1} px, at ({:.1}, {:.1}, {:.1}) cm in {}; depth {}, labels {}",
            c.name, c.width, c.height, c.fx, c.fy, p.x * 100.0, p.y * 100.0, p.z * 100.0, s.scene.frame,
            if v.depth.is_some() { "yes" } else { "no" },
            match (&v.labels, s.auto_segmented) {
                (None, _) => "no",
                (Some(_), true) => "geometric",
                (Some(_), false) => "yes",
            }
        );
    }
    let t = &s.scene.table;
    println!(
        "table: point {}, normal {}, tilt {}°",
        cm(&t.point),
        unit(&t.normal),
        num(t.normal.z.clamp(-1.0, 1.0).acos().to_degrees(), 2)
    );
    println!("parts:");
    for r in &s.parts {
        let what = match &r.geometry {
            Some(PartGeometry::Vector { tail, head }) => format!(
                "vector tail {} → head {}, {:.1} cm",
                cm(tail),
                cm(head),
                (head - tail).norm() * 100.0
            ),
            Some(PartGeometry::Surface { center, normal }) => {
                format!("surface center {}, normal {}", cm(center), unit(normal))
            }
            None => "not modeled".into(),
        };
        let mark = s
            .scene
            .part(&r.object, &r.part)
            .and_then(|l| l.part.mark)
            .map_or("-".into(), |m| format!("#{m}"));
        println!(
            "  {mark} {}.{} (label {}): {} px, {} points, aspect {:.1}, inliers {:.0}%: {what}",
            r.object,
            r.part,
            r.label,
            r.pixels,
            r.points,
            r.aspect,
            r.inlier_ratio * 100.0
        );
    }
    println!("objects:");
    for o in &s.scene.objects {
        let pts = o
            .collision
            .iter()
            .map(|c| match c {
                crate::scene::model::CollisionGeometry::Points { points, .. } => points.len(),
                _ => 0,
            })
            .sum::<usize>();
        println!(
            "  {} {}: {} parts, {} collision points",
            o.mark.map_or("-".into(), |m| format!("#{m}")),
            o.name,
            o.parts.len(),
            pts
        );
    }
    let tcp = nalgebra::Point3::from(s.scene.robot.tcp.translation.vector);
    println!(
        "robot: tcp at {}, joints {}",
        cm(&tcp),
        if s.scene.robot.joints.is_some() {
            "recorded"
        } else {
            "not recorded"
        }
    );
    println!("warnings: {}", s.warnings.len());
    for w in &s.warnings {
        println!("  warning: {w}");
    }
    Ok(())
}

pub fn run_annotate(a: AnnotateArgs) -> CliResult {
    let s = load(&a.mcap, &a.sensors)?;
    let obs = &s.observation;
    let img = match a.stage.as_str() {
        "objects" => annotate::objects_image(&obs.views, &obs.labels, &s.scene, a.view),
        _ => {
            let margin = if a.purpose == "task" {
                TASK_MARGIN
            } else {
                GRASP_MARGIN
            };
            annotate::parts_image(
                &obs.views,
                &obs.labels,
                &s.scene,
                a.view,
                a.object.as_deref(),
                margin,
            )
        }
    }
    .map_err(input)?;
    let png = annotate::encode_png(&img)
        .map_err(|e| CliError::new(Failure::Internal, format!("error: {e}")))?;
    write_atomic(&a.output, &png)?;
    println!(
        "wrote {} ({}×{} px)",
        a.output.display(),
        img.width,
        img.height
    );
    Ok(())
}
