//! `copac scene from-rgbd`: colour + depth image files and intrinsics (and,
//! optionally, each camera's pose) into a ROS 2 bag every other command
//! reads.

use super::{write_atomic, CliError, CliResult, Failure};
use crate::perception::table;
use crate::sensor::observation::{LabelMap, Observation};
use crate::sensor::rgbd::{self, Intrinsics};
use crate::synth::bag::{self, Extras, Flavor};
use nalgebra::Isometry3;
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct FromRgbdArgs {
    /// Colour image (8-bit PNG or JPEG); one per camera, repeatable.
    #[arg(long = "color", value_name = "PNG", required = true)]
    pub colors: Vec<PathBuf>,
    /// Depth image aligned to the colour image: 16-bit PNG (times
    /// --depth-scale) or .npy of float metres; one per camera, in order.
    #[arg(long = "depth", value_name = "PNG|NPY", required = true)]
    pub depths: Vec<PathBuf>,
    /// Metres per unit of a 16-bit depth PNG (0.001: millimetres).
    #[arg(long, default_value_t = 0.001)]
    pub depth_scale: f64,
    /// Intrinsics file (JSON or YAML: CameraInfo K, camera_matrix, or fx,
    /// fy, cx, cy); one for all cameras or one per camera.
    #[arg(long = "intrinsics", value_name = "FILE")]
    pub intrinsics: Vec<PathBuf>,
    /// Focal length x, px (instead of --intrinsics; all cameras).
    #[arg(long, requires_all = ["fy", "cx", "cy"], conflicts_with = "intrinsics")]
    pub fx: Option<f64>,
    /// Focal length y, px.
    #[arg(long)]
    pub fy: Option<f64>,
    /// Principal point x, px.
    #[arg(long)]
    pub cx: Option<f64>,
    /// Principal point y, px.
    #[arg(long)]
    pub cy: Option<f64>,
    /// Camera pose in the robot base frame: a JSON/YAML file or inline
    /// numbers (4×4 row-major, or x y z qx qy qz qw; m); one per camera.
    /// Without it (one camera only) the base frame is made from the table.
    #[arg(long = "pose", value_name = "FILE|NUMBERS")]
    pub poses: Vec<String>,
    /// The robot's joint positions at capture time, rad (comma separated).
    #[arg(long, value_delimiter = ',', value_name = "Q1,…")]
    pub joints: Option<Vec<f64>>,
    /// Robot base frame name.
    #[arg(long, default_value = "panda_link0")]
    pub base_frame: String,
    /// Output bag (MCAP).
    #[arg(short, long)]
    pub output: PathBuf,
}

fn input(what: impl std::fmt::Display) -> CliError {
    CliError::input(format!("error: {what}"))
}

fn usage(what: impl std::fmt::Display) -> CliError {
    CliError::new(Failure::Usage, format!("error: {what}"))
}

/// The intrinsics of camera `i`.
fn intrinsics_of(a: &FromRgbdArgs, i: usize) -> Result<Intrinsics, CliError> {
    if let (Some(fx), Some(fy), Some(cx), Some(cy)) = (a.fx, a.fy, a.cx, a.cy) {
        return rgbd::checked(Intrinsics {
            fx,
            fy,
            cx,
            cy,
            size: None,
        })
        .map_err(usage);
    }
    let path = match a.intrinsics.len() {
        0 => return Err(usage("give --intrinsics FILE or --fx, --fy, --cx and --cy")),
        1 => &a.intrinsics[0],
        _ => &a.intrinsics[i],
    };
    let text = super::read_text(path)?;
    rgbd::parse_intrinsics(&text).map_err(|e| input(format!("{}: {e}", path.display())))
}

fn pose_of(text: &str) -> Result<Isometry3<f64>, CliError> {
    let path = Path::new(text);
    if path.is_file() {
        let body = super::read_text(path)?;
        return rgbd::parse_pose(&body).map_err(|e| input(format!("{}: {e}", path.display())));
    }
    rgbd::parse_pose(text).map_err(|e| usage(format!("--pose `{text}`: {e}")))
}

pub fn run(a: FromRgbdArgs) -> CliResult {
    let n = a.colors.len();
    if a.depths.len() != n {
        return Err(usage(format!(
            "{n} --color image(s) but {} --depth image(s): give one depth per colour image",
            a.depths.len()
        )));
    }
    if a.intrinsics.len() > 1 && a.intrinsics.len() != n {
        return Err(usage(format!(
            "{} --intrinsics for {n} cameras: give one for all, or one per camera",
            a.intrinsics.len()
        )));
    }
    if !a.poses.is_empty() && a.poses.len() != n {
        return Err(usage(format!(
            "{} --pose for {n} cameras: give one per camera, or none (one camera only)",
            a.poses.len()
        )));
    }
    if a.poses.is_empty() && n > 1 {
        return Err(usage(
            "several cameras need a --pose each: a shared base frame cannot be made from each camera's view of the table",
        ));
    }
    let mut views = Vec::with_capacity(n);
    for i in 0..n {
        let frame = rgbd::read_frame(
            &a.colors[i],
            &a.depths[i],
            a.depth_scale,
            intrinsics_of(&a, i)?,
        )
        .map_err(|e| input(e))?;
        let pose = match a.poses.get(i) {
            Some(text) => pose_of(text)?,
            None => {
                let pose = table::camera_pose_from_table(&frame)
                    .map_err(|e| input(format!("{}: {e}", a.colors[i].display())))?;
                let eye = pose.translation.vector;
                eprintln!(
                    "warning: no camera pose given: the base frame is made from the table plane (z up, origin on the table under the camera, x along the view); the camera is {:.3} m above the table",
                    eye.z
                );
                pose
            }
        };
        views.push(frame.view(&format!("{}/color/image_raw", bag::camera_prefix(i)), pose));
    }
    if let Some(q) = &a.joints {
        if q.iter().any(|v| !v.is_finite()) {
            return Err(usage(
                "--joints: every joint position must be a finite number",
            ));
        }
    }
    let obs = Observation {
        frame: a.base_frame.clone(),
        views,
        labels: LabelMap::default(),
        joints: a.joints.clone(),
        tcp: None,
    };
    let bytes = bag::write_observation(&obs, &Extras::default(), Flavor::Ros2)
        .map_err(|e| CliError::new(Failure::Internal, format!("error: {e}")))?;
    write_atomic(&a.output, &bytes)?;
    println!(
        "wrote {} ({} KiB): {n} camera(s), base frame {}",
        a.output.display(),
        bytes.len() / 1024,
        a.base_frame
    );
    Ok(())
}
