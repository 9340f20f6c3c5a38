//! Adds segmentation to an existing recording: the writer behind
//! `copac scene label`, for a user whose SAM/SEEM script saved one label
//! PNG per camera and a label-table JSON (see [`crate::sensor::segmentation`]).
//!
//! Every message of the input is copied unchanged (old segmentation topics
//! are replaced); each camera's label image is written next to its colour
//! image, in the same flavour (ROS 2 CDR or Foxglove JSON) and with the
//! colour image's `frame_id` and time.

use crate::scene::error::SceneError;
use crate::sensor::camera::LabelImage;
use crate::sensor::mcap::messages::RawImage;
use crate::sensor::mcap::reader::Recording;
use crate::sensor::mcap::writer::McapOut;
use crate::sensor::mcap::{foxglove, ros2};
use crate::sensor::segmentation::{self, SegmentationTable};
use std::collections::BTreeMap;
use std::path::Path;

/// A label image from a PNG: 8- or 16-bit grayscale, value = label id.
pub fn label_image_from_png(bytes: &[u8], what: &str) -> Result<LabelImage, SceneError> {
    let img = image::load_from_memory_with_format(bytes, image::ImageFormat::Png).map_err(|e| {
        SceneError::Segmentation {
            detail: format!("{what}: not a readable PNG: {e}"),
        }
    })?;
    let (width, height) = (img.width(), img.height());
    let data: Vec<u16> = match img {
        image::DynamicImage::ImageLuma8(g) => g.into_raw().into_iter().map(u16::from).collect(),
        image::DynamicImage::ImageLuma16(g) => g.into_raw(),
        other => {
            return Err(SceneError::Segmentation {
                detail: format!("{what}: label PNG must be 8- or 16-bit grayscale (one label id per pixel), found {:?}", other.color()),
            })
        }
    };
    Ok(LabelImage {
        width,
        height,
        data,
    })
}

/// The recording `input` with `table` and one label image per camera
/// prefix (e.g. `/camera/camera`) added.
pub fn add_segmentation(
    input: &[u8],
    path: &Path,
    table: &SegmentationTable,
    masks: &[(String, LabelImage)],
) -> Result<Vec<u8>, SceneError> {
    let rec = Recording::from_bytes(input, path)?;
    let known: std::collections::HashSet<u16> =
        table.label_map().entries.iter().map(|e| e.id).collect();
    let replaced = |topic: &str| {
        topic == segmentation::LABELS_TOPIC || topic.ends_with(segmentation::IMAGE_SUFFIX)
    };
    let profile = if rec.topics.values().any(|t| t.encoding == "cdr") {
        "ros2"
    } else {
        ""
    };
    let mut out = McapOut::new(profile)?;
    let mut channels: BTreeMap<u16, u16> = BTreeMap::new();
    let stream = mcap::MessageStream::new(input).map_err(|e| SceneError::Mcap {
        path: path.into(),
        detail: e.to_string(),
        messages_read: 0,
    })?;
    for (n, m) in stream.enumerate() {
        let m = m.map_err(|e| SceneError::Mcap {
            path: path.into(),
            detail: e.to_string(),
            messages_read: n,
        })?;
        if replaced(&m.channel.topic) {
            continue;
        }
        let id = match channels.get(&m.channel.id) {
            Some(&id) => id,
            None => {
                let id = out.copy_channel(&m.channel)?;
                channels.insert(m.channel.id, id);
                id
            }
        };
        out.write(id, m.log_time, &m.data)?;
    }
    for (prefix, labels) in masks {
        let color_topic = format!("{prefix}/color/image_raw");
        let color = rec
            .topics
            .get(&color_topic)
            .ok_or_else(|| SceneError::NoCameras {
                detail: format!("no colour topic {color_topic} for the mask of camera {prefix}"),
            })?;
        let (img, _) = rec
            .image(&color_topic)?
            .ok_or_else(|| SceneError::NoCameras {
                detail: format!("no colour image on {color_topic}"),
            })?;
        if (img.width, img.height) != (labels.width, labels.height) {
            return Err(SceneError::Segmentation {
                detail: format!(
                    "mask for {prefix} is {}×{} but {color_topic} is {}×{}",
                    labels.width, labels.height, img.width, img.height
                ),
            });
        }
        if let Some(bad) = labels.data.iter().find(|l| **l != 0 && !known.contains(l)) {
            return Err(SceneError::Segmentation {
                detail: format!(
                    "mask for {prefix} uses label {bad}, which the label table does not name"
                ),
            });
        }
        let raw = RawImage {
            frame_id: img.frame_id.clone(),
            width: labels.width,
            height: labels.height,
            encoding: "mono16".into(),
            big_endian: false,
            step: labels.width * 2,
            data: labels.data.iter().flat_map(|l| l.to_le_bytes()).collect(),
        };
        let topic = format!("{prefix}{}", segmentation::IMAGE_SUFFIX);
        let (ch, data) = if color.encoding == "cdr" {
            (
                out.ros2_channel(&topic, "sensor_msgs/msg/Image")?,
                ros2::encode_image(&raw, color.log_time),
            )
        } else {
            (
                out.json_channel(&topic, "foxglove.RawImage", foxglove::RAW_IMAGE_FIELDS)?,
                foxglove::encode_raw_image(&raw, color.log_time),
            )
        };
        out.write(ch, color.log_time, &data)?;
    }
    let t = rec.topics.values().map(|r| r.log_time).max().unwrap_or(0);
    let text = table.to_json();
    if profile == "ros2" {
        let ch = out.ros2_channel(segmentation::LABELS_TOPIC, "std_msgs/msg/String")?;
        out.write(ch, t, &ros2::encode_string(&text))?;
    } else {
        let ch = out.json_channel(
            segmentation::LABELS_TOPIC,
            "copac.Segmentation",
            &["format", "objects"],
        )?;
        out.write(ch, t, text.as_bytes())?;
    }
    out.finish()
}
