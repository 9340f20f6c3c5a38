//! Scene input from a file, any supported format, for every caller that
//! takes a scene path (the `--scene` of the CLI, the Python package).
//!
//! The format follows the extension: `.yaml`/`.yml` is the hand-written
//! scene (docs/scene-format.md), `.json` a serialized scene model, and
//! `.mcap` a recording (ROS 2 bag or Foxglove JSON) that perception turns
//! into a scene and keeps as an observation for grasping and annotation.
//! Errors are data ([`LoadError`]); their text names the file and, for
//! YAML, renders the diagnostic with its span.

use crate::diag::{render_text, Diagnostic};
use crate::perception::recording::{load_mcap, SensorOptions};
use crate::scene::error::SceneError;
use crate::scene::model::Scene;
use crate::sensor::observation::Observation;
use std::path::Path;

/// A scene and, for recordings, what was observed.
pub struct LoadedScene {
    pub scene: Scene,
    pub observation: Option<Observation>,
    /// Perception warnings (bad parts, dropped masks), for the caller to show.
    pub warnings: Vec<String>,
    /// Seconds spent reading and decoding the file.
    pub decode_time: f64,
    /// Seconds spent on perception (recordings only).
    pub perception_time: f64,
}

/// Why a scene file could not be loaded.
#[derive(Debug)]
pub enum LoadError {
    /// The file cannot be read, or is not UTF-8 text where text is needed.
    Read { name: String, detail: String },
    /// The YAML scene is invalid; the diagnostic points into `text`.
    Yaml {
        name: String,
        text: String,
        diagnostic: Box<Diagnostic>,
    },
    /// The JSON is not a scene model.
    Json {
        name: String,
        line: usize,
        column: usize,
        detail: String,
    },
    /// The recording is unreadable or perception failed.
    Recording { name: String, error: SceneError },
    /// The extension is none of the supported ones.
    Format { name: String, extension: String },
}

impl std::fmt::Display for LoadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LoadError::Read { detail, .. } => write!(f, "error: {detail}"),
            LoadError::Yaml {
                name,
                text,
                diagnostic,
            } => f.write_str(&render_text(name, text, std::slice::from_ref(diagnostic))),
            LoadError::Json {
                name,
                line,
                column,
                detail,
            } => write!(f, "error: {name}:{line}:{column}: not a scene: {detail}"),
            LoadError::Recording { name, error } => write!(f, "error: {name}: {error}"),
            LoadError::Format { name, extension } => write!(
                f,
                "error: {name}: unknown scene format {extension:?} (expected .yaml, .json or .mcap)"
            ),
        }
    }
}

impl std::error::Error for LoadError {}

/// Lower-case extension of a path ("" if none).
pub fn extension(path: &Path) -> String {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default()
}

/// The file's text; the error names the file and the first bad byte.
pub fn read_text(path: &Path) -> Result<String, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    String::from_utf8(bytes).map_err(|e| {
        format!(
            "{} is not UTF-8 text (invalid byte at offset {})",
            path.display(),
            e.utf8_error().valid_up_to()
        )
    })
}

/// Loads a scene of any supported format; recordings are read with
/// `sensors` (the robot floor's `panda_sensor_options` for the Panda).
pub fn load_scene_file(path: &Path, sensors: &SensorOptions) -> Result<LoadedScene, LoadError> {
    let t0 = std::time::Instant::now();
    let name = path.display().to_string();
    let text = || {
        read_text(path).map_err(|detail| LoadError::Read {
            name: name.clone(),
            detail,
        })
    };
    let unsensed = |scene: Scene| LoadedScene {
        scene,
        observation: None,
        warnings: Vec::new(),
        decode_time: t0.elapsed().as_secs_f64(),
        perception_time: 0.0,
    };
    match extension(path).as_str() {
        "yaml" | "yml" => {
            let text = text()?;
            match crate::scene::file::load_scene_yaml(&name, &text) {
                Ok(scene) => Ok(unsensed(scene)),
                Err(d) => Err(LoadError::Yaml {
                    name,
                    text,
                    diagnostic: Box::new(d),
                }),
            }
        }
        "json" => {
            let text = text()?;
            let scene = serde_json::from_str(&text).map_err(|e| LoadError::Json {
                name: name.clone(),
                line: e.line(),
                column: e.column(),
                detail: e.to_string(),
            })?;
            Ok(unsensed(scene))
        }
        "mcap" => {
            let sensed = load_mcap(path, sensors).map_err(|error| LoadError::Recording {
                name: name.clone(),
                error,
            })?;
            Ok(LoadedScene {
                scene: sensed.scene,
                observation: Some(sensed.observation),
                warnings: sensed.warnings,
                decode_time: sensed.decode_time,
                perception_time: sensed.perception_time,
            })
        }
        other => Err(LoadError::Format {
            name,
            extension: other.to_string(),
        }),
    }
}
