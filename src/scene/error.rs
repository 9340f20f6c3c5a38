//! Errors of scene input: what went wrong and where (file, topic, message
//! index, field), never a panic.

use std::path::PathBuf;

/// A scene-input failure. The display text is a complete sentence that
/// names the file, topic, message index and field where known.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("cannot read {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The MCAP container itself is corrupt or truncated.
    #[error("{path} is not a readable MCAP file ({detail}); {messages_read} messages were read before the failure")]
    Mcap {
        path: PathBuf,
        detail: String,
        messages_read: usize,
    },
    /// One message could not be decoded.
    #[error("topic {topic}, message #{index} ({type_name}): field `{field}`: {detail}")]
    Message {
        topic: String,
        index: usize,
        type_name: String,
        field: String,
        detail: String,
    },
    #[error("camera `{camera}`: no calibration: {detail}")]
    MissingCalibration { camera: String, detail: String },
    #[error("no transform from `{from}` to `{to}`: {detail}")]
    MissingTransform {
        from: String,
        to: String,
        detail: String,
    },
    #[error("no camera found: {detail}")]
    NoCameras { detail: String },
    #[error(
        "topic {topic}, message #{index}: the depth image has no valid pixel (all zero or NaN)"
    )]
    AllZeroDepth { topic: String, index: usize },
    #[error("segmentation: label {id} ({what}) covers no pixel in any camera")]
    EmptyMask { id: u16, what: String },
    #[error("segmentation: {detail}")]
    Segmentation { detail: String },
    #[error("{detail}")]
    Invalid { detail: String },
}

impl SceneError {
    pub fn invalid(detail: impl Into<String>) -> Self {
        SceneError::Invalid {
            detail: detail.into(),
        }
    }
}
