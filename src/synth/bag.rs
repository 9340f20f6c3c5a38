//! Writes an [`Observation`] as a recording: a ROS 2 bag (rosbag2 MCAP,
//! CDR) with RealSense default topic names, or the same content as a
//! Foxglove JSON MCAP. This is also copac's reference writer of the
//! segmentation format ([`crate::sensor::segmentation`]).

use crate::scene::error::SceneError;
use crate::sensor::mcap::foxglove;
use crate::sensor::mcap::messages::{Calibration, FrameTransform, JointStateMsg, RawImage};
use crate::sensor::mcap::ros2;
use crate::sensor::mcap::writer::McapOut;
use crate::sensor::observation::{CameraView, Observation};
use crate::sensor::segmentation::{self, SegmentationTable};
use nalgebra::Isometry3;

/// Which flavour of MCAP to write.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flavor {
    Ros2,
    Foxglove,
}

/// Topic prefix of camera `i`: `/camera/camera`, `/camera2/camera2`, ...
pub fn camera_prefix(i: usize) -> String {
    if i == 0 {
        "/camera/camera".into()
    } else {
        format!("/camera{0}/camera{0}", i + 1)
    }
}

/// Optical frame name of camera `i`.
pub fn optical_frame(i: usize) -> String {
    if i == 0 {
        "camera_color_optical_frame".into()
    } else {
        format!("camera{}_color_optical_frame", i + 1)
    }
}

/// Extra content of a synthetic recording.
#[derive(Clone, Debug, Default)]
pub struct Extras {
    /// Robot link poses in the base frame (published on /tf as a chain).
    pub links: Vec<(String, Isometry3<f64>)>,
    /// Text published on `/copac/ground_truth` (JSON of the true scene).
    pub ground_truth: Option<String>,
}

struct Out {
    mcap: McapOut,
    flavor: Flavor,
}

impl Out {
    fn channel(
        &mut self,
        topic: &str,
        ros: &str,
        fox: &str,
        fields: &[&str],
    ) -> Result<u16, SceneError> {
        match self.flavor {
            Flavor::Ros2 => self.mcap.ros2_channel(topic, ros),
            Flavor::Foxglove => self.mcap.json_channel(topic, fox, fields),
        }
    }
    fn image(&mut self, topic: &str, img: &RawImage, t: u64) -> Result<(), SceneError> {
        let ch = self.channel(
            topic,
            "sensor_msgs/msg/Image",
            "foxglove.RawImage",
            foxglove::RAW_IMAGE_FIELDS,
        )?;
        let data = match self.flavor {
            Flavor::Ros2 => ros2::encode_image(img, t),
            Flavor::Foxglove => foxglove::encode_raw_image(img, t),
        };
        self.mcap.write(ch, t, &data)
    }
    fn calibration(&mut self, topic: &str, c: &Calibration, t: u64) -> Result<(), SceneError> {
        let ch = self.channel(
            topic,
            "sensor_msgs/msg/CameraInfo",
            "foxglove.CameraCalibration",
            &[
                "timestamp",
                "frame_id",
                "width",
                "height",
                "distortion_model",
                "D",
                "K",
                "R",
                "P",
            ],
        )?;
        let data = match self.flavor {
            Flavor::Ros2 => ros2::encode_camera_info(c, t),
            Flavor::Foxglove => foxglove::encode_calibration(c, t),
        };
        self.mcap.write(ch, t, &data)
    }
    fn transforms(
        &mut self,
        topic: &str,
        tfs: &[FrameTransform],
        t: u64,
    ) -> Result<(), SceneError> {
        let ch = self.channel(
            topic,
            "tf2_msgs/msg/TFMessage",
            "foxglove.FrameTransforms",
            &["transforms"],
        )?;
        let data = match self.flavor {
            Flavor::Ros2 => ros2::encode_tf(tfs, t),
            Flavor::Foxglove => foxglove::encode_frame_transforms(tfs, t),
        };
        self.mcap.write(ch, t, &data)
    }
    fn text(&mut self, topic: &str, schema: &str, text: &str, t: u64) -> Result<(), SceneError> {
        let ch = self.channel(topic, "std_msgs/msg/String", schema, &[])?;
        let data = match self.flavor {
            Flavor::Ros2 => ros2::encode_string(text),
            Flavor::Foxglove => text.as_bytes().to_vec(),
        };
        self.mcap.write(ch, t, &data)
    }
}

fn calibration_of(view: &CameraView, frame: &str) -> Calibration {
    let c = &view.camera;
    Calibration {
        frame_id: frame.into(),
        width: c.width,
        height: c.height,
        distortion_model: "plumb_bob".into(),
        d: vec![0.0; 5],
        k: [c.fx, 0.0, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0],
        p: [
            c.fx, 0.0, c.cx, 0.0, 0.0, c.fy, c.cy, 0.0, 0.0, 0.0, 1.0, 0.0,
        ],
    }
}

fn u16_image(
    frame: &str,
    w: u32,
    h: u32,
    encoding: &str,
    values: impl Iterator<Item = u16>,
) -> RawImage {
    RawImage {
        frame_id: frame.into(),
        width: w,
        height: h,
        encoding: encoding.into(),
        big_endian: false,
        step: w * 2,
        data: values.flat_map(u16::to_le_bytes).collect(),
    }
}

/// The recording's bytes. Depth is written as 16UC1 millimetres.
pub fn write_observation(
    obs: &Observation,
    extras: &Extras,
    flavor: Flavor,
) -> Result<Vec<u8>, SceneError> {
    let mut out = Out {
        mcap: McapOut::new(if flavor == Flavor::Ros2 { "ros2" } else { "" })?,
        flavor,
    };
    let t = 1_700_000_000_000_000_000u64;
    let base = obs.frame.as_str();
    let statics: Vec<FrameTransform> = obs
        .views
        .iter()
        .enumerate()
        .map(|(i, v)| {
            FrameTransform::from_isometry(base, &optical_frame(i), &v.camera.base_from_camera)
        })
        .collect();
    out.transforms("/tf_static", &statics, t)?;
    if !extras.links.is_empty() {
        let mut chain = Vec::new();
        let mut parent = (base.to_string(), Isometry3::identity());
        for (name, pose) in &extras.links {
            chain.push(FrameTransform::from_isometry(
                &parent.0,
                name,
                &(parent.1.inverse() * pose),
            ));
            parent = (name.clone(), *pose);
        }
        out.transforms("/tf", &chain, t)?;
    }
    for (i, v) in obs.views.iter().enumerate() {
        let prefix = camera_prefix(i);
        let frame = optical_frame(i);
        let (w, h) = (v.camera.width, v.camera.height);
        let calib = calibration_of(v, &frame);
        out.calibration(&format!("{prefix}/color/camera_info"), &calib, t)?;
        out.calibration(
            &format!("{prefix}/aligned_depth_to_color/camera_info"),
            &calib,
            t,
        )?;
        if let Some(rgb) = &v.rgb {
            let img = RawImage {
                frame_id: frame.clone(),
                width: w,
                height: h,
                encoding: "rgb8".into(),
                big_endian: false,
                step: w * 3,
                data: rgb.data.clone(),
            };
            out.image(&format!("{prefix}/color/image_raw"), &img, t)?;
        }
        if let Some(d) = &v.depth {
            let mm = d.data.iter().map(|&z| {
                if z.is_finite() && z > 0.0 {
                    (z * 1000.0).round().min(65535.0) as u16
                } else {
                    0
                }
            });
            out.image(
                &format!("{prefix}/aligned_depth_to_color/image_raw"),
                &u16_image(&frame, w, h, "16UC1", mm),
                t,
            )?;
        }
        if let Some(l) = &v.labels {
            out.image(
                &format!("{prefix}{}", segmentation::IMAGE_SUFFIX),
                &u16_image(&frame, w, h, "mono16", l.data.iter().copied()),
                t,
            )?;
        }
    }
    if !obs.labels.entries.is_empty() {
        let table = SegmentationTable::from_label_map(&obs.labels).to_json();
        out.text(segmentation::LABELS_TOPIC, "copac.Segmentation", &table, t)?;
    }
    if let (Some(q), Flavor::Ros2) = (&obs.joints, flavor) {
        let js = JointStateMsg {
            names: (1..=q.len()).map(|i| format!("panda_joint{i}")).collect(),
            positions: q.clone(),
        };
        let ch = out
            .mcap
            .ros2_channel("/joint_states", "sensor_msgs/msg/JointState")?;
        out.mcap.write(ch, t, &ros2::encode_joint_state(&js, t))?;
    }
    if let Some(gt) = &extras.ground_truth {
        out.text("/copac/ground_truth", "copac.Scene", gt, t)?;
    }
    out.mcap.finish()
}
