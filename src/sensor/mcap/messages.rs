//! Encoding-neutral sensor messages: what both the ROS 2 (CDR) and the
//! Foxglove (JSON) decoders produce, and what the writers take.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

/// An image as recorded: encoding name and raw row-major bytes.
#[derive(Clone, Debug, PartialEq)]
pub struct RawImage {
    pub frame_id: String,
    pub width: u32,
    pub height: u32,
    /// `rgb8`, `bgr8`, `rgba8`, `bgra8`, `mono16`, `16UC1`, `32FC1`, `mono8`.
    pub encoding: String,
    pub big_endian: bool,
    /// Bytes per row.
    pub step: u32,
    pub data: Vec<u8>,
}

/// Camera intrinsics as recorded (CameraInfo / CameraCalibration).
#[derive(Clone, Debug, PartialEq)]
pub struct Calibration {
    pub frame_id: String,
    pub width: u32,
    pub height: u32,
    pub distortion_model: String,
    pub d: Vec<f64>,
    /// Row-major 3×3 intrinsic matrix.
    pub k: [f64; 9],
    /// Row-major 3×4 projection matrix.
    pub p: [f64; 12],
}

/// One rigid transform: pose of `child` in `parent`.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameTransform {
    pub parent: String,
    pub child: String,
    pub translation: [f64; 3],
    /// Quaternion x, y, z, w.
    pub rotation: [f64; 4],
}

impl FrameTransform {
    /// The transform as an isometry (parent_from_child); None if the
    /// quaternion is zero or not finite.
    pub fn isometry(&self) -> Option<Isometry3<f64>> {
        let [x, y, z, w] = self.rotation;
        let q = Quaternion::new(w, x, y, z);
        let n = q.norm();
        if !(n.is_finite() && n > 1e-9) || self.translation.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let [tx, ty, tz] = self.translation;
        Some(Isometry3::from_parts(
            Translation3::new(tx, ty, tz),
            UnitQuaternion::from_quaternion(q),
        ))
    }

    /// A transform record from an isometry.
    pub fn from_isometry(parent: &str, child: &str, iso: &Isometry3<f64>) -> Self {
        let q = iso.rotation.quaternion();
        FrameTransform {
            parent: parent.into(),
            child: child.into(),
            translation: [iso.translation.x, iso.translation.y, iso.translation.z],
            rotation: [q.i, q.j, q.k, q.w],
        }
    }
}

/// Joint names and positions (radians).
#[derive(Clone, Debug, PartialEq)]
pub struct JointStateMsg {
    pub names: Vec<String>,
    pub positions: Vec<f64>,
}
