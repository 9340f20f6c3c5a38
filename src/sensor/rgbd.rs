//! RGB-D frames from image files, as datasets (GraspNet, OCID, YCB-Video)
//! and users who save their own camera's frames ship them: a colour image,
//! a depth image aligned to it, pinhole intrinsics and, optionally, the
//! camera's pose in the robot base frame.
//!
//! - Colour: 8-bit PNG or JPEG (RGB, RGBA or grey).
//! - Depth: a 16-bit PNG whose values times `depth_scale` are metres (0 =
//!   no return; 0.001 for millimetres, 0.0001 for YCB-Video), or a `.npy`
//!   of float32/float64 metres (0 or NaN = no return).
//! - Intrinsics ([`parse_intrinsics`]): JSON or YAML, as a ROS
//!   `CameraInfo` (`K`/`k`), a camera-calibration YAML (`camera_matrix`),
//!   or plain `fx, fy, cx, cy` (also `x_offset`/`y_offset`).
//! - Pose ([`parse_pose`]): a 4×4 matrix, or translation + quaternion.
//!
//! Everything is checked: sizes agree, intrinsics are positive and finite,
//! a pose is rigid. Each error names the file and what is wrong.

use crate::scene::error::SceneError;
use crate::sensor::camera::PinholeCamera;
use crate::sensor::observation::{CameraView, DepthImage, RgbImage};
use nalgebra::{Isometry3, Matrix3, Matrix4, Quaternion, Rotation3, Translation3, UnitQuaternion};
use serde_json::Value;
use std::path::Path;

/// Pinhole intrinsics of one camera (pixels).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Intrinsics {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    /// Image size, when the file gives it (checked against the images).
    pub size: Option<(u32, u32)>,
}

/// One camera's frame, decoded.
#[derive(Clone, Debug)]
pub struct RgbdFrame {
    pub rgb: RgbImage,
    /// Metres, NaN = no return.
    pub depth: DepthImage,
    pub intrinsics: Intrinsics,
}

impl RgbdFrame {
    /// The frame as a camera view at `base_from_camera`.
    pub fn view(&self, name: &str, base_from_camera: Isometry3<f64>) -> CameraView {
        let k = &self.intrinsics;
        CameraView {
            camera: PinholeCamera {
                name: name.into(),
                width: self.rgb.width,
                height: self.rgb.height,
                fx: k.fx,
                fy: k.fy,
                cx: k.cx,
                cy: k.cy,
                base_from_camera,
            },
            rgb: Some(self.rgb.clone()),
            depth: Some(self.depth.clone()),
            labels: None,
        }
    }
}

fn bad(path: &Path, what: impl std::fmt::Display) -> SceneError {
    SceneError::invalid(format!("{}: {what}", path.display()))
}

fn read(path: &Path) -> Result<Vec<u8>, SceneError> {
    std::fs::read(path).map_err(|e| bad(path, format!("cannot read: {e}")))
}

/// Decodes an 8-bit colour image (PNG or JPEG) to RGB.
pub fn read_color(path: &Path) -> Result<RgbImage, SceneError> {
    let bytes = read(path)?;
    let img = image::load_from_memory(&bytes)
        .map_err(|e| bad(path, format!("not a readable PNG or JPEG image: {e}")))?;
    if img.color().bytes_per_pixel() / img.color().channel_count() != 1 {
        return Err(bad(
            path,
            format!("colour must be 8 bits per channel, found {:?}", img.color()),
        ));
    }
    let rgb = img.to_rgb8();
    Ok(RgbImage {
        width: rgb.width(),
        height: rgb.height(),
        data: rgb.into_raw(),
    })
}

/// Decodes a depth image to metres: a 16-bit single-channel PNG times
/// `scale` (m per unit), or a `.npy` of float metres.
pub fn read_depth(path: &Path, scale: f64) -> Result<DepthImage, SceneError> {
    if !(scale.is_finite() && scale > 0.0) {
        return Err(bad(
            path,
            format!("depth scale {scale} m per unit must be positive"),
        ));
    }
    let bytes = read(path)?;
    let is_npy = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("npy"));
    let (width, height, data) = if is_npy {
        let m = crate::sensor::npy::read_npy(&bytes).map_err(|e| bad(path, e))?;
        let metres = |v: f64| {
            if v.is_finite() && v > 0.0 {
                v as f32
            } else {
                f32::NAN
            }
        };
        (
            m.cols as u32,
            m.rows as u32,
            m.data.iter().map(|&v| metres(v)).collect::<Vec<f32>>(),
        )
    } else {
        let img = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
            .map_err(|e| bad(path, format!("not a readable PNG: {e}")))?;
        let image::DynamicImage::ImageLuma16(d) = img else {
            return Err(bad(
                path,
                format!(
                    "depth must be a 16-bit single-channel PNG (or a .npy of metres), found {:?}",
                    img.color()
                ),
            ));
        };
        let metres = |v: u16| {
            if v == 0 {
                f32::NAN
            } else {
                (v as f64 * scale) as f32
            }
        };
        (
            d.width(),
            d.height(),
            d.as_raw().iter().map(|&v| metres(v)).collect::<Vec<f32>>(),
        )
    };
    if data.iter().all(|d: &f32| d.is_nan()) {
        return Err(bad(path, "the depth image has no valid pixel"));
    }
    Ok(DepthImage {
        width,
        height,
        data,
    })
}

/// Reads one camera's colour, depth and intrinsics, and checks they fit.
pub fn read_frame(
    color: &Path,
    depth: &Path,
    depth_scale: f64,
    intrinsics: Intrinsics,
) -> Result<RgbdFrame, SceneError> {
    let rgb = read_color(color)?;
    let depth_img = read_depth(depth, depth_scale)?;
    if (rgb.width, rgb.height) != (depth_img.width, depth_img.height) {
        return Err(bad(
            depth,
            format!(
                "depth is {}×{} px but the colour image {} is {}×{} px: depth must be aligned to colour",
                depth_img.width,
                depth_img.height,
                color.display(),
                rgb.width,
                rgb.height
            ),
        ));
    }
    if let Some((w, h)) = intrinsics.size {
        if (w, h) != (rgb.width, rgb.height) {
            return Err(bad(
                color,
                format!(
                    "the intrinsics are for {w}×{h} px but the image is {}×{} px",
                    rgb.width, rgb.height
                ),
            ));
        }
    }
    Ok(RgbdFrame {
        rgb,
        depth: depth_img,
        intrinsics,
    })
}

/// Parses JSON or YAML text (YAML is a superset, so one parser reads both).
fn parse_document(text: &str, what: &str) -> Result<Value, String> {
    serde_yaml_ng::from_str::<Value>(text).map_err(|e| format!("{what} is not JSON or YAML: {e}"))
}

fn number(v: &Value, key: &str) -> Option<f64> {
    v.get(key).and_then(Value::as_f64)
}

fn numbers(v: &Value) -> Option<Vec<f64>> {
    let list = v.as_array()?;
    let flat: Vec<&Value> = list
        .iter()
        .flat_map(|x| match x.as_array() {
            Some(row) => row.iter().collect::<Vec<_>>(),
            None => vec![x],
        })
        .collect();
    flat.iter().map(|x| x.as_f64()).collect()
}

/// Intrinsics from a `CameraInfo`-like document (see the module docs).
pub fn parse_intrinsics(text: &str) -> Result<Intrinsics, String> {
    let doc = parse_document(text, "the intrinsics")?;
    let k = ["K", "k", "camera_matrix", "intrinsic_matrix", "K_matrix"]
        .iter()
        .find_map(|key| {
            let v = doc.get(*key)?;
            numbers(v.get("data").unwrap_or(v))
        });
    let (fx, fy, cx, cy) = match k {
        Some(k) if k.len() == 9 => (k[0], k[4], k[2], k[5]),
        Some(k) => {
            return Err(format!(
                "the camera matrix has {} numbers, expected 9",
                k.len()
            ))
        }
        None => {
            let get = |names: &[&str]| names.iter().find_map(|n| number(&doc, n));
            match (
                get(&["fx"]),
                get(&["fy"]),
                get(&["cx", "x_offset", "ppx"]),
                get(&["cy", "y_offset", "ppy"]),
            ) {
                (Some(fx), Some(fy), Some(cx), Some(cy)) => (fx, fy, cx, cy),
                _ => {
                    return Err(
                        "no intrinsics found: expected K (9 numbers), camera_matrix.data, or fx, fy, cx, cy"
                            .into(),
                    )
                }
            }
        }
    };
    let size_of = |w: &[&str], h: &[&str]| {
        let w = w.iter().find_map(|n| number(&doc, n))?;
        let h = h.iter().find_map(|n| number(&doc, n))?;
        Some((w as u32, h as u32))
    };
    let size = size_of(
        &["width", "image_width", "img_width"],
        &["height", "image_height", "img_height"],
    );
    checked(Intrinsics {
        fx,
        fy,
        cx,
        cy,
        size,
    })
}

/// Checks intrinsics are finite and the focal lengths positive.
pub fn checked(k: Intrinsics) -> Result<Intrinsics, String> {
    let finite = [k.fx, k.fy, k.cx, k.cy].iter().all(|v| v.is_finite());
    if !finite || k.fx <= 0.0 || k.fy <= 0.0 {
        return Err(format!(
            "invalid intrinsics fx {} px, fy {} px, cx {} px, cy {} px: focal lengths must be positive and all finite",
            k.fx, k.fy, k.cx, k.cy
        ));
    }
    Ok(k)
}

/// A rigid transform from 16 numbers (a row-major 4×4 matrix) or 7
/// (x, y, z in m, then quaternion qx, qy, qz, qw).
pub fn pose_from_numbers(v: &[f64]) -> Result<Isometry3<f64>, String> {
    if v.iter().any(|x| !x.is_finite()) {
        return Err("the pose has a number that is not finite".into());
    }
    match v.len() {
        7 => {
            let q = Quaternion::new(v[6], v[3], v[4], v[5]);
            if (q.norm() - 1.0).abs() > 1e-3 {
                return Err(format!(
                    "the quaternion (qx, qy, qz, qw) has norm {:.4}, expected 1",
                    q.norm()
                ));
            }
            Ok(Isometry3::from_parts(
                Translation3::new(v[0], v[1], v[2]),
                UnitQuaternion::from_quaternion(q),
            ))
        }
        16 => {
            let m = Matrix4::from_row_slice(v);
            let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
            let off = (r.transpose() * r - Matrix3::identity()).abs().max();
            if off > 1e-3 || r.determinant() < 0.0 {
                return Err(format!(
                    "the 4×4 matrix's rotation is not a rotation (RᵀR is off identity by {off:.2e}, det {:.3})",
                    r.determinant()
                ));
            }
            let bottom = [m[(3, 0)], m[(3, 1)], m[(3, 2)], m[(3, 3)]];
            if bottom != [0.0, 0.0, 0.0, 1.0] {
                return Err(format!(
                    "the 4×4 matrix's last row is {bottom:?}, expected [0, 0, 0, 1]"
                ));
            }
            let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_eps(
                &r,
                1e-9,
                100,
                Rotation3::identity(),
            ));
            Ok(Isometry3::from_parts(
                Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]),
                rotation,
            ))
        }
        n => Err(format!(
            "a pose is 16 numbers (4×4, row-major) or 7 (x y z qx qy qz qw), found {n}"
        )),
    }
}

/// A camera pose in the base frame from inline numbers (comma or space
/// separated) or a JSON/YAML document: a 4×4 matrix (bare, or under
/// `T_base_camera`, `matrix` or `pose`), or `translation` + `rotation` /
/// `quaternion` (x, y, z, w).
pub fn parse_pose(text: &str) -> Result<Isometry3<f64>, String> {
    let inline: Option<Vec<f64>> = text
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().ok())
        .collect();
    if let Some(v) = inline {
        return pose_from_numbers(&v);
    }
    let doc = parse_document(text, "the pose")?;
    let matrix = ["T_base_camera", "matrix", "pose", "transform"]
        .iter()
        .find_map(|k| numbers(doc.get(*k)?))
        .or_else(|| numbers(&doc));
    if let Some(m) = matrix {
        return pose_from_numbers(&m);
    }
    let t = doc.get("translation").and_then(numbers);
    let q = ["rotation", "quaternion", "orientation"]
        .iter()
        .find_map(|k| doc.get(*k))
        .and_then(|q| {
            numbers(q).or_else(|| {
                ["x", "y", "z", "w"]
                    .iter()
                    .map(|c| number(q, c))
                    .collect::<Option<Vec<f64>>>()
            })
        });
    match (t, q) {
        (Some(t), Some(q)) if t.len() == 3 && q.len() == 4 => {
            pose_from_numbers(&[t[0], t[1], t[2], q[0], q[1], q[2], q[3]])
        }
        _ => Err("no pose found: expected a 4×4 matrix (under T_base_camera, matrix or pose) or translation [x, y, z] + rotation [qx, qy, qz, qw]".into()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intrinsics_in_the_formats_people_save() {
        let ros = "{\"width\": 640, \"height\": 480, \"K\": [600, 0, 320, 0, 601, 240, 0, 0, 1]}";
        let yaml = "image_width: 640\nimage_height: 480\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [600, 0, 320, 0, 601, 240, 0, 0, 1]\n";
        let plain = "{\"fx\": 600, \"fy\": 601, \"x_offset\": 320, \"y_offset\": 240, \"img_width\": 640, \"img_height\": 480}";
        for text in [ros, yaml, plain] {
            let k = parse_intrinsics(text).unwrap();
            assert_eq!(
                (k.fx, k.fy, k.cx, k.cy),
                (600.0, 601.0, 320.0, 240.0),
                "{text}"
            );
            assert_eq!(k.size, Some((640, 480)), "{text}");
        }
        let e = parse_intrinsics("{\"K\": [1, 2, 3]}").unwrap_err();
        assert!(e.contains("3 numbers"), "{e}");
        let e = parse_intrinsics("{\"fx\": -5, \"fy\": 1, \"cx\": 0, \"cy\": 0}").unwrap_err();
        assert!(e.contains("positive"), "{e}");
    }

    #[test]
    fn poses_as_matrix_or_translation_and_quaternion() {
        let m = parse_pose("1 0 0 0.5  0 1 0 0  0 0 1 0.7  0 0 0 1").unwrap();
        assert!((m.translation.vector.x - 0.5).abs() < 1e-12);
        let q = parse_pose("{\"translation\": [0.5, 0, 0.7], \"rotation\": [0, 0, 0, 1]}").unwrap();
        assert!((q.translation.vector.z - 0.7).abs() < 1e-12);
        let e = parse_pose("1 0 0 0  0 2 0 0  0 0 1 0  0 0 0 1").unwrap_err();
        assert!(e.contains("not a rotation"), "{e}");
        let e = parse_pose("0 0 0 0 0 0 2").unwrap_err();
        assert!(e.contains("norm"), "{e}");
    }
}
