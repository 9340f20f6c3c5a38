//! Scenes from sensors: an MCAP recording (ROS 2 bag or Foxglove JSON) to
//! an [`Observation`] and a perceived [`Scene`].
//!
//! Cameras are found by the RealSense `realsense2_camera` default topic
//! names with no flags: every `<prefix>/color/image_raw` is a camera with
//! `<prefix>/color/camera_info`, depth on
//! `<prefix>/aligned_depth_to_color/image_raw` (or
//! `<prefix>/depth/image_rect_raw` when it has the colour resolution) and
//! labels on `<prefix>/segmentation/image_raw` (see
//! [`crate::sensor::segmentation`]). Other names are set with
//! [`CameraTopics`]. Every camera's pose comes from /tf and /tf_static
//! (`base_frame` ← image `frame_id`), so clouds fuse in the base frame.
//! A recording without a label topic is segmented geometrically
//! ([`crate::perception::segment`]) unless [`Segmenter::Recorded`] is asked for;
//! [`Segmenter::Learned`] takes the masks from a user's model instead
//! ([`crate::perception::learned`]).

use crate::perception::arm::{self, ArmModel};
use crate::perception::learned::LearnedOptions;
use crate::perception::segment::{self as auto, SegmentOptions};
pub use crate::perception::segmenter::Segmenter;
use crate::perception::{self, Perceived, PerceptionOptions};
use crate::scene::error::SceneError;
use crate::scene::model::Scene;
use crate::sensor::camera::PinholeCamera;
use crate::sensor::mcap::images::{decode_depth, decode_labels, decode_rgb};
use crate::sensor::mcap::messages::{Calibration, RawImage};
use crate::sensor::mcap::reader::Recording;
use crate::sensor::mcap::tf::TfTree;
use crate::sensor::observation::{CameraView, LabelMap, Observation};
use crate::sensor::segmentation::{self, SegmentationTable};
use nalgebra::{Isometry3, Translation3};
use std::path::Path;
use std::sync::Arc;

/// Topics of one camera.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CameraTopics {
    pub color: String,
    pub info: String,
    pub depth: String,
    /// Label image topic; None = no segmentation for this camera.
    pub labels: Option<String>,
}

impl CameraTopics {
    /// The RealSense default names under `prefix` (e.g. `/camera/camera`).
    pub fn realsense(prefix: &str) -> Self {
        CameraTopics {
            color: format!("{prefix}/color/image_raw"),
            info: format!("{prefix}/color/camera_info"),
            depth: format!("{prefix}/aligned_depth_to_color/image_raw"),
            labels: Some(format!("{prefix}{}", segmentation::IMAGE_SUFFIX)),
        }
    }
}

/// How to read a recording.
#[derive(Clone, Debug)]
pub struct SensorOptions {
    /// Empty: discover RealSense-style cameras.
    pub cameras: Vec<CameraTopics>,
    /// The robot base frame everything is expressed in.
    pub base_frame: String,
    pub labels_topic: String,
    pub joint_state_topic: String,
    /// Frame of the TCP on /tf, if the robot publishes it.
    pub tcp_frame: String,
    /// A robot model, used with the recorded joint state for the arm's
    /// collision capsules and, when /tf has no TCP frame, the TCP pose.
    /// None: the arm is masked from the link frames on /tf only. The model
    /// comes from above (`robot` implements [`ArmModel`]), so the scene never
    /// imports the robot.
    pub arm_model: Option<Arc<dyn ArmModel>>,
    pub perception: PerceptionOptions,
    pub segmenter: Segmenter,
    pub segment: SegmentOptions,
    pub learned: LearnedOptions,
}

impl SensorOptions {
    /// These options with a robot model for arm masking and the TCP pose.
    pub fn with_arm(mut self, model: Arc<dyn ArmModel>) -> Self {
        self.arm_model = Some(model);
        self
    }
}

impl Default for SensorOptions {
    fn default() -> Self {
        SensorOptions {
            cameras: Vec::new(),
            base_frame: "panda_link0".into(),
            labels_topic: segmentation::LABELS_TOPIC.into(),
            joint_state_topic: "/joint_states".into(),
            tcp_frame: "panda_hand_tcp".into(),
            arm_model: None,
            perception: PerceptionOptions::default(),
            segmenter: Segmenter::Auto,
            segment: SegmentOptions::default(),
            learned: LearnedOptions::default(),
        }
    }
}

/// A recording read and perceived.
#[derive(Clone, Debug)]
pub struct SensorScene {
    /// Pre-grasp scene: `held` is None.
    pub scene: Scene,
    pub observation: Observation,
    /// Per-part modeling results.
    pub parts: Vec<perception::PartReport>,
    pub warnings: Vec<String>,
    /// Topic name → (schema, message count), for `scene inspect`.
    pub channels: Vec<(String, String, usize)>,
    /// Seconds spent reading and decoding the recording.
    pub decode_time: f64,
    /// Seconds spent on perception (segmentation when geometric, table,
    /// parts, collision clouds).
    pub perception_time: f64,
    /// True when the masks come from geometric segmentation or a model.
    pub auto_segmented: bool,
}

/// Reads `path` and perceives the scene. See the module docs for topics.
pub fn load_mcap(path: &Path, options: &SensorOptions) -> Result<SensorScene, SceneError> {
    let t0 = std::time::Instant::now();
    let rec = Recording::read(path)?;
    let read = t0.elapsed().as_secs_f64();
    let mut sensed = from_recording(&rec, options)?;
    sensed.decode_time += read;
    Ok(sensed)
}

/// [`load_mcap`] on an already-indexed recording.
pub fn from_recording(rec: &Recording, options: &SensorOptions) -> Result<SensorScene, SceneError> {
    let t0 = std::time::Instant::now();
    let (observation, capsules, warnings) = read_observation(rec, options)?;
    let channels = rec
        .topics
        .iter()
        .map(|(t, r)| (t.clone(), r.schema.clone(), r.count))
        .collect();
    let missing = format!("no label topic {}", options.labels_topic);
    let mut sensed = perceive(observation, capsules, warnings, &missing, options)?;
    sensed.decode_time = t0.elapsed().as_secs_f64() - sensed.perception_time;
    sensed.channels = channels;
    Ok(sensed)
}

/// Perceives frames that never were a recording (a camera API's arrays):
/// the arm's capsules and, if missing, the TCP come from the observation's
/// joints and `options.arm_model`; then segmentation when it has no labels,
/// and part modeling, as for a recording.
pub fn from_observation(
    mut observation: Observation,
    options: &SensorOptions,
) -> Result<SensorScene, SceneError> {
    let mut warnings = Vec::new();
    let model_q = options
        .arm_model
        .as_deref()
        .zip(observation.joints.as_ref())
        .filter(|(r, q)| q.len() == r.joint_names().len());
    if observation.tcp.is_none() {
        observation.tcp = model_q.map(|(r, q)| r.tcp(q));
    }
    let capsules = model_q.map(|(r, q)| r.capsules(q)).unwrap_or_default();
    if capsules.is_empty() {
        warnings.push(
            "no joint positions for the robot model: robot-arm pixels are not filtered".into(),
        );
    }
    perceive(observation, capsules, warnings, "no labels", options)
}

/// Segmentation (when the observation has no labels; `missing` says so in
/// the warning) and part modeling.
fn perceive(
    mut observation: Observation,
    capsules: Vec<arm::Capsule>,
    mut warnings: Vec<String>,
    missing: &str,
    options: &SensorOptions,
) -> Result<SensorScene, SceneError> {
    let t0 = std::time::Instant::now();
    let mut popts = options.perception.clone();
    if popts.arm_capsules.is_empty() {
        popts.arm_capsules = capsules;
    }
    let auto_segmented =
        options.segmenter != Segmenter::Recorded && observation.labels.entries.is_empty();
    if auto_segmented {
        let (seg, how) = options.segmenter.segment(
            &observation,
            &popts.arm_capsules,
            &options.segment,
            &options.learned,
            &popts,
        )?;
        auto::apply(&mut observation, &seg);
        let parts: usize = seg.table.objects.iter().map(|o| o.parts.len()).sum();
        warnings.push(format!(
            "{missing}: {how} ({} objects, {parts} part proposals, {:.1} ms)",
            seg.table.objects.len(),
            seg.seconds() * 1000.0
        ));
    }
    let Perceived {
        scene,
        parts,
        warnings: w,
        ..
    } = perception::model_scene(&observation, &popts)?;
    warnings.extend(w);
    Ok(SensorScene {
        scene,
        observation,
        parts,
        warnings,
        channels: Vec::new(),
        decode_time: 0.0,
        perception_time: t0.elapsed().as_secs_f64(),
        auto_segmented,
    })
}

/// Cameras to read: explicit, or every RealSense-style colour topic.
fn camera_topics(
    rec: &Recording,
    options: &SensorOptions,
) -> Result<Vec<CameraTopics>, SceneError> {
    if !options.cameras.is_empty() {
        return Ok(options.cameras.clone());
    }
    let found: Vec<CameraTopics> = rec
        .topics
        .keys()
        .filter_map(|t| t.strip_suffix("/color/image_raw"))
        .map(|prefix| {
            let mut c = CameraTopics::realsense(prefix);
            let aligned = rec.topics.contains_key(&c.depth);
            let rect = format!("{prefix}/depth/image_rect_raw");
            if !aligned && rec.topics.contains_key(&rect) {
                c.depth = rect;
            }
            c
        })
        .collect();
    if found.is_empty() {
        let topics: Vec<&str> = rec.topics.keys().map(String::as_str).collect();
        return Err(SceneError::NoCameras {
            detail: format!(
                "no topic ends in /color/image_raw (RealSense default names); topics are: {}",
                topics.join(", ")
            ),
        });
    }
    Ok(found)
}

/// The observation, arm capsules from recorded link frames, and warnings.
pub fn read_observation(
    rec: &Recording,
    options: &SensorOptions,
) -> Result<(Observation, Vec<arm::Capsule>, Vec<String>), SceneError> {
    let (tf, mut warnings) = TfTree::new(&rec.transforms);
    let base = options.base_frame.as_str();
    let mut views = Vec::new();
    let ignored = options.segmenter.ignores_recorded();
    for mut topics in camera_topics(rec, options)? {
        if ignored {
            topics.labels = None;
        }
        views.push(read_view(rec, &topics, &tf, base, &mut warnings)?);
    }
    let table = if ignored {
        None
    } else {
        rec.text(&options.labels_topic)?
    };
    let labels = match table {
        Some(text) => SegmentationTable::from_json(&text)?.label_map(),
        None => {
            if views.iter().any(|v| v.labels.is_some()) {
                return Err(SceneError::Segmentation {
                    detail: format!(
                        "label images are recorded but the label table topic {} is missing",
                        options.labels_topic
                    ),
                });
            }
            if options.segmenter == Segmenter::Recorded {
                warnings.push(format!(
                    "no segmentation ({} missing): the scene has a table but no objects",
                    options.labels_topic
                ));
            }
            LabelMap::default()
        }
    };
    let robot = options.arm_model.as_deref();
    let joints = match rec.joint_state(&options.joint_state_topic)? {
        Some(js) => arm_joints(&js, robot, &options.joint_state_topic, &mut warnings),
        None => None,
    };
    let model_q = robot
        .zip(joints.as_ref())
        .filter(|(r, q)| q.len() == r.joint_names().len());
    let tcp = if tf.has(&options.tcp_frame) {
        Some(tf.lookup(base, &options.tcp_frame)?)
    } else if tf.has("panda_hand") {
        Some(tf.lookup(base, "panda_hand")? * Translation3::new(0.0, 0.0, 0.1034))
    } else {
        model_q.map(|(r, q)| r.tcp(q))
    };
    let capsules = if let Some((r, q)) = model_q {
        r.capsules(q)
    } else if tf.has("panda_link1") {
        arm::panda_capsules_from_frames(|link| {
            tf.has(link).then(|| tf.lookup(base, link).ok()).flatten()
        })
    } else {
        Vec::new()
    };
    if capsules.is_empty() {
        warnings.push("no joint state for the robot model and no robot link frames on /tf: robot-arm pixels are not filtered".into());
    }
    Ok((
        Observation {
            frame: base.into(),
            views,
            labels,
            joints,
            tcp,
        },
        capsules,
        warnings,
    ))
}

/// The arm's joint positions in the robot model's order, from a
/// JointState (matched by name; the first positions if names don't match).
fn arm_joints(
    js: &crate::sensor::mcap::messages::JointStateMsg,
    robot: Option<&dyn ArmModel>,
    topic: &str,
    warnings: &mut Vec<String>,
) -> Option<Vec<f64>> {
    let names: Vec<String> = match robot {
        Some(r) => r.joint_names().to_vec(),
        None => (1..=7).map(|i| format!("panda_joint{i}")).collect(),
    };
    let by_name: Option<Vec<f64>> = names
        .iter()
        .map(|n| {
            let k = js.names.iter().position(|m| m == n)?;
            js.positions.get(k).copied()
        })
        .collect();
    match by_name {
        Some(q) if q.iter().all(|v| v.is_finite()) => Some(q),
        _ if js.positions.len() >= names.len() && js.positions.iter().all(|v| v.is_finite()) => {
            warnings.push(format!(
                "{topic}: joint names {:?} do not match the robot's; taking the first {} positions in order",
                js.names,
                names.len()
            ));
            Some(js.positions[..names.len()].to_vec())
        }
        _ => {
            warnings.push(format!(
                "{topic}: joint state has {} positions for {} joints (or non-finite values); ignored",
                js.positions.len(),
                names.len()
            ));
            None
        }
    }
}

fn read_view(
    rec: &Recording,
    topics: &CameraTopics,
    tf: &TfTree,
    base: &str,
    warnings: &mut Vec<String>,
) -> Result<CameraView, SceneError> {
    let (color, color_index) = rec
        .image(&topics.color)?
        .ok_or_else(|| SceneError::NoCameras {
            detail: format!("colour topic {} is not in the recording", topics.color),
        })?;
    let calib = rec
        .calibration(&topics.info)?
        .ok_or_else(|| SceneError::MissingCalibration {
            camera: topics.color.clone(),
            detail: format!("topic {} is not in the recording", topics.info),
        })?;
    let camera = camera_from(&calib, &color, topics, tf, base)?;
    let rgb = decode_rgb(&color, &topics.color, color_index)?;
    let depth = match rec.image(&topics.depth)? {
        Some((img, index)) => Some(decode_depth(&img, &topics.depth, index, &camera)?),
        None => {
            warnings.push(format!(
                "camera {}: no depth topic {}",
                topics.color, topics.depth
            ));
            None
        }
    };
    let labels = match &topics.labels {
        Some(t) => match rec.image(t)? {
            Some((img, index)) => Some(decode_labels(&img, t, index, &camera)?),
            None => None,
        },
        None => None,
    };
    Ok(CameraView {
        camera,
        rgb: Some(rgb),
        depth,
        labels,
    })
}

fn camera_from(
    calib: &Calibration,
    color: &RawImage,
    topics: &CameraTopics,
    tf: &TfTree,
    base: &str,
) -> Result<PinholeCamera, SceneError> {
    let missing = |detail: String| SceneError::MissingCalibration {
        camera: topics.color.clone(),
        detail,
    };
    let [fx, _, cx, _, fy, cy, ..] = calib.k;
    if !(fx > 0.0 && fy > 0.0 && fx.is_finite() && fy.is_finite()) {
        return Err(missing(format!(
            "{}: k has fx = {fx}, fy = {fy} (an uncalibrated camera publishes zeros)",
            topics.info
        )));
    }
    if calib.width != color.width || calib.height != color.height {
        return Err(missing(format!(
            "{} is for {}×{} but the colour image is {}×{}",
            topics.info, calib.width, calib.height, color.width, color.height
        )));
    }
    let frame = if color.frame_id.is_empty() {
        &calib.frame_id
    } else {
        &color.frame_id
    };
    let base_from_camera: Isometry3<f64> = tf.lookup(base, frame)?;
    Ok(PinholeCamera {
        name: topics.color.clone(),
        width: color.width,
        height: color.height,
        fx,
        fy,
        cx,
        cy,
        base_from_camera,
    })
}
