//! A calibrated pinhole camera and per-pixel label images.
//!
//! Shared by perception (back-projection), annotation (drawing marks) and
//! grasping (projecting grasp points into a part mask). Distortion is not
//! modeled: rectified streams (`plumb_bob` with zero D, or `aligned_depth`)
//! are what RealSense publishes.

use nalgebra::{Isometry3, Point2, Point3};
use serde::{Deserialize, Serialize};

/// Pinhole intrinsics plus extrinsics. Camera frame is the optical frame:
/// z forward, x right, y down.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PinholeCamera {
    pub name: String,
    pub width: u32,
    pub height: u32,
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    /// Pose of the optical frame in the robot base frame.
    pub base_from_camera: Isometry3<f64>,
}

impl PinholeCamera {
    /// Pixel coordinates (u right, v down) of a base-frame point, with its
    /// depth in metres; None if behind the camera.
    pub fn project(&self, p_base: &Point3<f64>) -> Option<(Point2<f64>, f64)> {
        let p = self.base_from_camera.inverse_transform_point(p_base);
        if p.z <= 1e-9 {
            return None;
        }
        Some((
            Point2::new(self.fx * p.x / p.z + self.cx, self.fy * p.y / p.z + self.cy),
            p.z,
        ))
    }

    /// The base-frame point seen at pixel (u, v) at `depth` metres.
    pub fn back_project(&self, u: f64, v: f64, depth: f64) -> Point3<f64> {
        let p = Point3::new(
            (u - self.cx) / self.fx * depth,
            (v - self.cy) / self.fy * depth,
            depth,
        );
        self.base_from_camera * p
    }

    /// True if the pixel lies inside the image.
    pub fn contains(&self, px: &Point2<f64>) -> bool {
        px.x >= 0.0 && px.y >= 0.0 && px.x < self.width as f64 && px.y < self.height as f64
    }
}

/// A label image: one u16 per pixel, row-major, 0 = no label.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LabelImage {
    pub width: u32,
    pub height: u32,
    pub data: Vec<u16>,
}

impl LabelImage {
    pub fn new(width: u32, height: u32) -> Self {
        LabelImage {
            width,
            height,
            data: vec![0; (width * height) as usize],
        }
    }

    /// Label at integer pixel (x, y); 0 outside the image.
    pub fn get(&self, x: i64, y: i64) -> u16 {
        if x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 {
            return 0;
        }
        self.data[(y as usize) * self.width as usize + x as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    #[test]
    fn project_inverts_back_project() {
        let cam = PinholeCamera {
            name: "c".into(),
            width: 640,
            height: 480,
            fx: 600.0,
            fy: 600.0,
            cx: 320.0,
            cy: 240.0,
            base_from_camera: Isometry3::from_parts(
                Translation3::new(0.5, 0.1, 0.8),
                UnitQuaternion::from_euler_angles(3.0, 0.1, 0.2),
            ),
        };
        let p = cam.back_project(100.0, 200.0, 0.7);
        let (px, d) = cam.project(&p).unwrap();
        assert!(
            (px.x - 100.0).abs() < 1e-9 && (px.y - 200.0).abs() < 1e-9 && (d - 0.7).abs() < 1e-12
        );
    }
}
