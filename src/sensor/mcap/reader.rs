//! Reads an MCAP file into per-topic records: the newest message of each
//! topic (a scene is static while it is observed), and every transform.
//!
//! Decoding is dispatched on the schema name and the channel's message
//! encoding, so ROS 2 (`cdr`) and Foxglove (`json`) recordings read the
//! same way. Errors name the topic, the message index within the topic and
//! the field.

use super::cdr::CdrError;
use super::messages::{Calibration, FrameTransform, JointStateMsg, RawImage};
use super::{foxglove, ros2};
use crate::scene::error::SceneError;
use std::collections::BTreeMap;
use std::path::Path;

/// The newest message of one topic.
#[derive(Clone, Debug)]
pub struct TopicRecord {
    pub schema: String,
    pub encoding: String,
    /// How many messages the topic has.
    pub count: usize,
    /// Index (within the topic) of the message kept.
    pub index: usize,
    pub log_time: u64,
    pub data: Vec<u8>,
}

/// Every topic of a recording, plus all transforms in log order.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    pub topics: BTreeMap<String, TopicRecord>,
    pub transforms: Vec<FrameTransform>,
}

const TF_SCHEMAS: &[&str] = &[
    "tf2_msgs/msg/TFMessage",
    "foxglove.FrameTransform",
    "foxglove.FrameTransforms",
];

impl Recording {
    /// Reads and indexes the file.
    pub fn read(path: &Path) -> Result<Self, SceneError> {
        let bytes = std::fs::read(path).map_err(|source| SceneError::Io {
            path: path.into(),
            source,
        })?;
        Self::from_bytes(&bytes, path)
    }

    /// Indexes an in-memory MCAP; `path` is only used in messages.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Self, SceneError> {
        let stream = mcap::MessageStream::new(bytes).map_err(|e| SceneError::Mcap {
            path: path.into(),
            detail: e.to_string(),
            messages_read: 0,
        })?;
        let mut rec = Recording::default();
        let mut read = 0usize;
        for msg in stream {
            let msg = msg.map_err(|e| SceneError::Mcap {
                path: path.into(),
                detail: e.to_string(),
                messages_read: read,
            })?;
            read += 1;
            let topic = msg.channel.topic.clone();
            let schema = msg
                .channel
                .schema
                .as_ref()
                .map(|s| s.name.clone())
                .unwrap_or_default();
            let encoding = msg.channel.message_encoding.clone();
            let entry = rec.topics.entry(topic.clone()).or_insert(TopicRecord {
                schema: schema.clone(),
                encoding: encoding.clone(),
                count: 0,
                index: 0,
                log_time: 0,
                data: Vec::new(),
            });
            let index = entry.count;
            entry.count += 1;
            if TF_SCHEMAS.contains(&schema.as_str()) {
                let tfs = decode_transforms(&schema, &encoding, &msg.data)
                    .map_err(|e| message_error(&topic, index, &schema, e))?;
                rec.transforms.extend(tfs);
            }
            if index == 0 || msg.log_time >= entry.log_time {
                entry.index = index;
                entry.log_time = msg.log_time;
                entry.data = msg.data.into_owned();
            }
        }
        if read == 0 {
            return Err(SceneError::Mcap {
                path: path.into(),
                detail: "the file holds no messages".into(),
                messages_read: 0,
            });
        }
        Ok(rec)
    }

    fn record(&self, topic: &str) -> Option<&TopicRecord> {
        self.topics.get(topic)
    }

    /// The newest image on `topic`, if the topic exists.
    pub fn image(&self, topic: &str) -> Result<Option<(RawImage, usize)>, SceneError> {
        let Some(r) = self.record(topic) else {
            return Ok(None);
        };
        let decoded = match (r.schema.as_str(), r.encoding.as_str()) {
            ("sensor_msgs/msg/Image", "cdr") => ros2::decode_image(&r.data),
            ("foxglove.RawImage", "json") => foxglove::decode_raw_image(&r.data),
            _ => {
                return Err(wrong_type(
                    topic,
                    r,
                    "sensor_msgs/msg/Image or foxglove.RawImage",
                ))
            }
        };
        decoded
            .map(|i| Some((i, r.index)))
            .map_err(|e| message_error(topic, r.index, &r.schema, e))
    }

    /// The newest calibration on `topic`, if the topic exists.
    pub fn calibration(&self, topic: &str) -> Result<Option<Calibration>, SceneError> {
        let Some(r) = self.record(topic) else {
            return Ok(None);
        };
        let decoded = match (r.schema.as_str(), r.encoding.as_str()) {
            ("sensor_msgs/msg/CameraInfo", "cdr") => ros2::decode_camera_info(&r.data),
            ("foxglove.CameraCalibration", "json") => foxglove::decode_calibration(&r.data),
            _ => {
                return Err(wrong_type(
                    topic,
                    r,
                    "sensor_msgs/msg/CameraInfo or foxglove.CameraCalibration",
                ))
            }
        };
        decoded
            .map(Some)
            .map_err(|e| message_error(topic, r.index, &r.schema, e))
    }

    /// The newest joint state on `topic`, if the topic exists.
    pub fn joint_state(&self, topic: &str) -> Result<Option<JointStateMsg>, SceneError> {
        let Some(r) = self.record(topic) else {
            return Ok(None);
        };
        if (r.schema.as_str(), r.encoding.as_str()) != ("sensor_msgs/msg/JointState", "cdr") {
            return Err(wrong_type(topic, r, "sensor_msgs/msg/JointState"));
        }
        ros2::decode_joint_state(&r.data)
            .map(Some)
            .map_err(|e| message_error(topic, r.index, &r.schema, e))
    }

    /// The newest text (std_msgs/String or a JSON channel) on `topic`.
    pub fn text(&self, topic: &str) -> Result<Option<String>, SceneError> {
        let Some(r) = self.record(topic) else {
            return Ok(None);
        };
        match r.encoding.as_str() {
            "cdr" if r.schema == "std_msgs/msg/String" => ros2::decode_string(&r.data)
                .map(Some)
                .map_err(|e| message_error(topic, r.index, &r.schema, e)),
            "json" => String::from_utf8(r.data.clone()).map(Some).map_err(|e| {
                message_error(
                    topic,
                    r.index,
                    &r.schema,
                    CdrError {
                        field: "(message)".into(),
                        detail: format!("not UTF-8: {e}"),
                    },
                )
            }),
            _ => Err(wrong_type(
                topic,
                r,
                "std_msgs/msg/String or a json channel",
            )),
        }
    }
}

fn decode_transforms(
    schema: &str,
    encoding: &str,
    data: &[u8],
) -> Result<Vec<FrameTransform>, CdrError> {
    match (schema, encoding) {
        ("tf2_msgs/msg/TFMessage", "cdr") => ros2::decode_tf(data),
        ("foxglove.FrameTransform", "json") => {
            foxglove::decode_frame_transform(data).map(|t| vec![t])
        }
        ("foxglove.FrameTransforms", "json") => foxglove::decode_frame_transforms(data),
        _ => Err(CdrError {
            field: "(channel)".into(),
            detail: format!("unsupported message encoding `{encoding}` for {schema}"),
        }),
    }
}

fn message_error(topic: &str, index: usize, schema: &str, e: CdrError) -> SceneError {
    SceneError::Message {
        topic: topic.into(),
        index,
        type_name: schema.into(),
        field: e.field,
        detail: e.detail,
    }
}

fn wrong_type(topic: &str, r: &TopicRecord, want: &str) -> SceneError {
    SceneError::Message {
        topic: topic.into(),
        index: r.index,
        type_name: r.schema.clone(),
        field: "(schema)".into(),
        detail: format!(
            "expected {want}, found schema `{}` with encoding `{}`",
            r.schema, r.encoding
        ),
    }
}
