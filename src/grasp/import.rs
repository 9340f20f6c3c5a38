//! Importing GraspNet-baseline / AnyGrasp output as grasp candidates.
//!
//! Two layouts are accepted.
//!
//! **`.npy`** — what graspnetAPI's `GraspGroup.save_npy` writes: a C-order
//! float64 (or float32) array of shape N×17, one grasp per row:
//! `score, width, height, depth, rotation_matrix[9] (row-major),
//! translation[3], object_id`, SI units. The file does not say its frame; the
//! caller does ([`CandidateFrame`], default: the first camera's optical frame,
//! which is what GraspNet-baseline's demo produces).
//!
//! **JSON** — the same fields by name, mirroring `GraspGroup`:
//! ```json
//! { "frame": "camera", "camera": "front",
//!   "grasps": [ { "score": 0.81, "width": 0.032, "height": 0.02, "depth": 0.02,
//!                 "rotation_matrix": [[0,1,0],[0,0,1],[1,0,0]],
//!                 "translation": [0.01, -0.02, 0.55], "object_id": -1 } ] }
//! ```
//! `frame` is `"camera"` (the optical frame of the view named `camera`, or of
//! the first view when omitted) or `"base"`; `rotation_matrix` may also be
//! 9 numbers row-major; `height`, `depth` and `object_id` default to 0.02,
//! 0.02 and −1. A bare top-level array of grasps is read as camera-frame.
//! Frame conventions are converted as described in [`super::candidate`].

use super::candidate::{GraspCandidate, GraspNetGrasp};
use crate::sensor::npy::read_npy;
use crate::sensor::observation::Observation;
use nalgebra::Isometry3;
use serde::Deserialize;
use std::path::Path;

/// The frame imported grasps are expressed in.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CandidateFrame {
    /// The robot base frame.
    Base,
    /// A camera's optical frame; `None` = the observation's first view.
    Camera(Option<String>),
}

/// Grasps read from a file, before frame conversion.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportedGrasps {
    /// The frame the file declares (JSON), if it declares one.
    pub frame: Option<CandidateFrame>,
    pub grasps: Vec<GraspNetGrasp>,
}

enum JsonFile {
    Group(JsonGroup),
    Bare(Vec<JsonGrasp>),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonGroup {
    #[serde(default)]
    frame: Option<String>,
    #[serde(default)]
    camera: Option<String>,
    grasps: Vec<JsonGrasp>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum JsonRotation {
    Nested([[f64; 3]; 3]),
    Flat([f64; 9]),
}

fn default_finger() -> f64 {
    0.02
}
fn default_object() -> i64 {
    -1
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonGrasp {
    score: f64,
    width: f64,
    #[serde(default = "default_finger")]
    height: f64,
    #[serde(default = "default_finger")]
    depth: f64,
    rotation_matrix: JsonRotation,
    translation: [f64; 3],
    #[serde(default = "default_object")]
    object_id: i64,
}

/// Parses the JSON layout documented above.
pub fn parse_json(text: &str) -> Result<ImportedGrasps, String> {
    let value: serde_json::Value = serde_json::from_str(text).map_err(|e| {
        format!(
            "invalid grasp JSON at line {} column {}: {e}",
            e.line(),
            e.column()
        )
    })?;
    let file = if value.is_array() {
        JsonFile::Bare(
            serde_json::from_value(value).map_err(|e| format!("invalid grasp list: {e}"))?,
        )
    } else {
        JsonFile::Group(
            serde_json::from_value(value).map_err(|e| format!("invalid grasp group: {e}"))?,
        )
    };
    let (frame, grasps) = match file {
        JsonFile::Bare(g) => (None, g),
        JsonFile::Group(g) => {
            let frame = match g.frame.as_deref() {
                None | Some("camera") => Some(CandidateFrame::Camera(g.camera)),
                Some("base") => Some(CandidateFrame::Base),
                Some(other) => {
                    return Err(format!(
                        "unknown grasp frame {other:?}: expected \"camera\" or \"base\""
                    ))
                }
            };
            (frame, g.grasps)
        }
    };
    let grasps = grasps
        .into_iter()
        .map(|g| GraspNetGrasp {
            score: g.score,
            width: g.width,
            height: g.height,
            depth: g.depth,
            rotation: match g.rotation_matrix {
                JsonRotation::Flat(f) => f,
                JsonRotation::Nested(n) => {
                    let mut f = [0.0; 9];
                    for (r, row) in n.iter().enumerate() {
                        f[r * 3..r * 3 + 3].copy_from_slice(row);
                    }
                    f
                }
            },
            translation: g.translation,
            object_id: g.object_id,
        })
        .collect();
    Ok(ImportedGrasps { frame, grasps })
}

/// Parses the N×17 `.npy` layout documented above.
pub fn parse_npy(bytes: &[u8]) -> Result<Vec<GraspNetGrasp>, String> {
    let m = read_npy(bytes)?;
    if m.rows > 0 && m.cols != 17 {
        return Err(format!(
            "expected a GraspGroup array of shape (N, 17), found ({}, {})",
            m.rows, m.cols
        ));
    }
    (0..m.rows)
        .map(|r| {
            let row = m.row(r).ok_or("row out of range")?;
            let mut rotation = [0.0; 9];
            rotation.copy_from_slice(&row[4..13]);
            Ok(GraspNetGrasp {
                score: row[0],
                width: row[1],
                height: row[2],
                depth: row[3],
                rotation,
                translation: [row[13], row[14], row[15]],
                object_id: row[16] as i64,
            })
        })
        .collect()
}

/// The base-from-frame transform for `frame`, from the observation's cameras.
pub fn resolve_frame(
    frame: &CandidateFrame,
    observation: Option<&Observation>,
) -> Result<Isometry3<f64>, String> {
    match frame {
        CandidateFrame::Base => Ok(Isometry3::identity()),
        CandidateFrame::Camera(name) => {
            let obs = observation.ok_or(
                "camera-frame grasps need the camera extrinsics of an observation (use frame \"base\" for a hand-written scene)",
            )?;
            let view = match name {
                None => obs.views.first(),
                Some(n) => obs.views.iter().find(|v| &v.camera.name == n),
            };
            let names: Vec<&str> = obs.views.iter().map(|v| v.camera.name.as_str()).collect();
            view.map(|v| v.camera.base_from_camera)
                .ok_or_else(|| match name {
                    Some(n) => {
                        format!("no camera named {n:?} in the observation (cameras: {names:?})")
                    }
                    None => "the observation has no camera views".to_string(),
                })
        }
    }
}

/// Converts imported grasps to base-frame candidates; an invalid grasp is an
/// error naming its index.
pub fn to_candidates(
    grasps: &[GraspNetGrasp],
    base_from_frame: &Isometry3<f64>,
) -> Result<Vec<GraspCandidate>, String> {
    grasps
        .iter()
        .enumerate()
        .map(|(i, g)| {
            g.to_candidate(base_from_frame)
                .map_err(|e| format!("grasp {i}: {e}"))
        })
        .collect()
}

/// Reads `.npy` or `.json` candidates from `path` (by extension) into base-frame
/// candidates. `frame` overrides what a JSON file declares; without either,
/// the first camera's optical frame is assumed.
pub fn load_candidates(
    path: &Path,
    frame: Option<CandidateFrame>,
    observation: Option<&Observation>,
) -> Result<Vec<GraspCandidate>, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let imported = match ext.as_str() {
        "npy" => ImportedGrasps {
            frame: None,
            grasps: parse_npy(&bytes)?,
        },
        "json" => {
            let text = std::str::from_utf8(&bytes)
                .map_err(|_| format!("{} is not UTF-8 text", path.display()))?;
            parse_json(text)?
        }
        _ => {
            return Err(format!(
                "{}: unknown candidate format (expected .npy or .json)",
                path.display()
            ))
        }
    };
    let frame = frame
        .or(imported.frame)
        .unwrap_or(CandidateFrame::Camera(None));
    let base_from_frame = resolve_frame(&frame, observation)?;
    to_candidates(&imported.grasps, &base_from_frame)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grasp::npy::write_npy_f64;

    const ROW: [f64; 17] = [
        0.9, 0.03, 0.02, 0.02, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.1, 0.2, 0.3, 4.0,
    ];

    #[test]
    fn npy_and_json_agree() {
        let from_npy = parse_npy(&write_npy_f64(1, 17, &ROW)).unwrap();
        let json = r#"{"frame":"base","grasps":[{"score":0.9,"width":0.03,"height":0.02,"depth":0.02,
            "rotation_matrix":[[0,1,0],[0,0,1],[1,0,0]],"translation":[0.1,0.2,0.3],"object_id":4}]}"#;
        let from_json = parse_json(json).unwrap();
        assert_eq!(from_json.frame, Some(CandidateFrame::Base));
        assert_eq!(from_json.grasps, from_npy);
    }

    #[test]
    fn wrong_shape_and_frame_are_errors() {
        let e = parse_npy(&write_npy_f64(2, 3, &[0.0; 6])).unwrap_err();
        assert!(e.contains("(N, 17)"), "{e}");
        let e = parse_json(r#"{"frame":"world","grasps":[]}"#).unwrap_err();
        assert!(e.contains("unknown grasp frame"), "{e}");
        let e = resolve_frame(&CandidateFrame::Camera(None), None).unwrap_err();
        assert!(e.contains("extrinsics"), "{e}");
    }
}
