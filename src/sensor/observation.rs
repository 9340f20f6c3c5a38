//! Raw sensor data of one scene: calibrated RGB-D views with label images.
//!
//! Perception turns an [`Observation`] into a [`crate::scene::model::Scene`];
//! grasping uses it directly (the fused cloud, and each camera's label image
//! to keep grasps inside the grasping part's mask). Depth is in metres with
//! NaN for an invalid pixel, whatever the recorded encoding was.

use crate::sensor::camera::{LabelImage, PinholeCamera};
use nalgebra::{Isometry3, Point3, Unit, Vector3};
use serde::{Deserialize, Serialize};

/// An 8-bit RGB image, row-major, 3 bytes a pixel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RgbImage {
    pub width: u32,
    pub height: u32,
    pub data: Vec<u8>,
}

/// A depth image in metres, row-major; NaN = no measurement.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DepthImage {
    pub width: u32,
    pub height: u32,
    pub data: Vec<f32>,
}

impl DepthImage {
    /// Depth at integer pixel (x, y), None if outside or invalid.
    pub fn get(&self, x: i64, y: i64) -> Option<f32> {
        if x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 {
            return None;
        }
        let d = self.data[(y as usize) * self.width as usize + x as usize];
        (d.is_finite() && d > 0.0).then_some(d)
    }
}

/// One calibrated camera's frame. Colour, depth and labels share the
/// camera's resolution (depth aligned to colour).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CameraView {
    pub camera: PinholeCamera,
    pub rgb: Option<RgbImage>,
    pub depth: Option<DepthImage>,
    /// Part-level labels (0 = none); see [`LabelMap`].
    pub labels: Option<LabelImage>,
}

impl CameraView {
    /// Label at row-major pixel index `i` (0 without labels or outside).
    pub fn label_at(&self, i: usize) -> u16 {
        self.labels
            .as_ref()
            .and_then(|l| l.data.get(i))
            .copied()
            .unwrap_or(0)
    }
}

/// What a label id means: a part of an object, or a whole object.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct LabelEntry {
    pub id: u16,
    pub object: String,
    /// None: the label covers the whole object (no part split).
    pub part: Option<String>,
}

/// The label-id table that comes with the label images.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LabelMap {
    pub entries: Vec<LabelEntry>,
}

impl LabelMap {
    pub fn get(&self, id: u16) -> Option<&LabelEntry> {
        self.entries.iter().find(|e| e.id == id)
    }

    /// The label id of `object.part`.
    pub fn id_of(&self, object: &str, part: &str) -> Option<u16> {
        self.entries
            .iter()
            .find(|e| e.object == object && e.part.as_deref() == Some(part))
            .map(|e| e.id)
    }

    /// All label ids belonging to `object` (its parts and any whole-object label).
    pub fn ids_of_object<'a>(&'a self, object: &'a str) -> impl Iterator<Item = u16> + 'a {
        self.entries
            .iter()
            .filter(move |e| e.object == object)
            .map(|e| e.id)
    }
}

/// A point of the fused cloud, with where it came from.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CloudPoint {
    /// Base-frame position, metres.
    pub position: Point3<f64>,
    /// Estimated unit normal, facing the camera that saw it (if estimated).
    pub normal: Option<Unit<Vector3<f64>>>,
    /// Label id at the pixel it came from (0 = none).
    pub label: u16,
    /// Index into [`Observation::views`].
    pub view: u16,
}

/// Everything recorded for one scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    /// Name of the base frame, e.g. `panda_link0`.
    pub frame: String,
    pub views: Vec<CameraView>,
    pub labels: LabelMap,
    /// Arm joint positions (radians) at capture time, if recorded.
    pub joints: Option<Vec<f64>>,
    /// TCP pose at capture time, if known.
    pub tcp: Option<Isometry3<f64>>,
}
