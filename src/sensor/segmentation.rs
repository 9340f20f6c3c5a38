//! The copac segmentation format: how a user's SAM/SEEM script hands its
//! masks to copac inside an MCAP.
//!
//! Two things per recording:
//!
//! 1. **A label image per camera**, same size as that camera's colour image,
//!    one u16 per pixel, 0 = no label: a `sensor_msgs/msg/Image` (ROS 2) or
//!    `foxglove.RawImage` (JSON) with encoding `mono16` or `16UC1`, on
//!    `<camera prefix>/segmentation/image_raw` (e.g.
//!    `/camera/camera/segmentation/image_raw`), `frame_id` = the colour
//!    optical frame.
//! 2. **One label table**, JSON text, in a `std_msgs/msg/String` (ROS 2) or
//!    a `json` channel with schema `copac.Segmentation`, on
//!    `/segmentation/labels`:
//!
//! ```json
//! {"format": "copac.segmentation/1",
//!  "objects": [
//!    {"name": "hammer", "label": 1,
//!     "parts": [{"name": "handle", "label": 2}, {"name": "face", "label": 3}]},
//!    {"name": "nail", "parts": [{"name": "head", "label": 4}]}]}
//! ```
//!
//! Label ids are unique across the scene (all cameras share the table).
//! A part's pixels carry the part's label; an object's optional `label`
//! marks its pixels that belong to no named part. The object mask is the
//! union of both, so a SAM script writes the object mask first and then
//! paints each part mask over it. Names must be non-empty.
//!
//! Writers: `copac scene label REC.mcap --table labels.json --mask
//! /camera/camera=mask.png -o out.mcap` adds 8/16-bit grayscale label PNGs
//! and the table to an existing recording
//! ([`crate::sensor::label_writer`]); [`crate::synth::bag`] writes
//! whole recordings; `tests/scene/data/make_python_bag.py` shows a Python
//! script writing both messages with `mcap-ros2-support`.

use crate::scene::error::SceneError;
use crate::sensor::observation::{LabelEntry, LabelMap};
use serde::{Deserialize, Serialize};

/// The `format` value this version writes and accepts.
pub const FORMAT: &str = "copac.segmentation/1";
/// Default topic of the label table.
pub const LABELS_TOPIC: &str = "/segmentation/labels";
/// Suffix, after the camera prefix, of a camera's label image topic.
pub const IMAGE_SUFFIX: &str = "/segmentation/image_raw";

/// One part in the table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PartLabel {
    #[serde(default)]
    pub name: String,
    pub label: u16,
}

/// One object in the table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectLabel {
    #[serde(default)]
    pub name: String,
    /// Pixels of the object outside every named part.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<u16>,
    #[serde(default)]
    pub parts: Vec<PartLabel>,
}

/// The label table (the JSON document above).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SegmentationTable {
    #[serde(default)]
    pub format: Option<String>,
    pub objects: Vec<ObjectLabel>,
}

impl SegmentationTable {
    /// Parses and validates the JSON text.
    pub fn from_json(text: &str) -> Result<Self, SceneError> {
        let table: SegmentationTable =
            serde_json::from_str(text).map_err(|e| SceneError::Segmentation {
                detail: format!("label table is not valid copac.segmentation JSON: {e}"),
            })?;
        table.validate()?;
        Ok(table)
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }

    fn validate(&self) -> Result<(), SceneError> {
        let bad = |detail: String| Err(SceneError::Segmentation { detail });
        if let Some(f) = &self.format {
            if f != FORMAT {
                return bad(format!(
                    "unsupported format `{f}` (this copac reads `{FORMAT}`)"
                ));
            }
        }
        let mut seen = std::collections::HashMap::new();
        for (i, o) in self.objects.iter().enumerate() {
            let ids = o.label.into_iter().chain(o.parts.iter().map(|p| p.label));
            if o.name.trim().is_empty() {
                let ids: Vec<String> = ids.map(|i| i.to_string()).collect();
                return bad(format!(
                    "objects[{i}] (labels {}) has no name",
                    ids.join(", ")
                ));
            }
            for (j, p) in o.parts.iter().enumerate() {
                if p.name.trim().is_empty() {
                    return bad(format!(
                        "label {} (objects[{i}] `{}`, parts[{j}]) has no name",
                        p.label, o.name
                    ));
                }
            }
            for id in ids {
                if id == 0 {
                    return bad(format!(
                        "object `{}` uses label 0, which means no label",
                        o.name
                    ));
                }
                if let Some(prev) = seen.insert(id, o.name.clone()) {
                    return bad(format!(
                        "label {id} is used twice (objects `{prev}` and `{}`)",
                        o.name
                    ));
                }
            }
        }
        Ok(())
    }

    /// The flat id table perception uses.
    pub fn label_map(&self) -> LabelMap {
        let mut entries = Vec::new();
        for o in &self.objects {
            if let Some(id) = o.label {
                entries.push(LabelEntry {
                    id,
                    object: o.name.clone(),
                    part: None,
                });
            }
            for p in &o.parts {
                entries.push(LabelEntry {
                    id: p.label,
                    object: o.name.clone(),
                    part: Some(p.name.clone()),
                });
            }
        }
        LabelMap { entries }
    }

    /// The table of a flat label map (inverse of [`Self::label_map`]).
    pub fn from_label_map(map: &LabelMap) -> Self {
        let mut objects: Vec<ObjectLabel> = Vec::new();
        for e in &map.entries {
            let i = match objects.iter().position(|o| o.name == e.object) {
                Some(i) => i,
                None => {
                    objects.push(ObjectLabel {
                        name: e.object.clone(),
                        label: None,
                        parts: Vec::new(),
                    });
                    objects.len() - 1
                }
            };
            match &e.part {
                Some(p) => objects[i].parts.push(PartLabel {
                    name: p.clone(),
                    label: e.id,
                }),
                None => objects[i].label = Some(e.id),
            }
        }
        SegmentationTable {
            format: Some(FORMAT.into()),
            objects,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_flattens() {
        let t = SegmentationTable::from_json(
            r#"{"objects":[{"name":"hammer","label":1,"parts":[{"name":"handle","label":2}]}]}"#,
        )
        .unwrap();
        let m = t.label_map();
        assert_eq!(m.id_of("hammer", "handle"), Some(2));
        assert_eq!(m.get(1).unwrap().part, None);
        assert_eq!(SegmentationTable::from_label_map(&m).label_map(), m);
    }

    #[test]
    fn unnamed_label_is_an_error() {
        let e =
            SegmentationTable::from_json(r#"{"objects":[{"name":"cup","parts":[{"label":7}]}]}"#)
                .unwrap_err()
                .to_string();
        assert!(e.contains("label 7") && e.contains("has no name"), "{e}");
        let e = SegmentationTable::from_json(r#"{"objects":[{"name":"  ","label":3}]}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("labels 3") && e.contains("no name"), "{e}");
    }

    #[test]
    fn duplicate_label_is_an_error() {
        let e = SegmentationTable::from_json(
            r#"{"objects":[{"name":"a","label":1},{"name":"b","label":1}]}"#,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("used twice"), "{e}");
    }
}
