//! numpy RGB-D frames → an [`Observation`], with every input checked.
//!
//! Per camera: colour `H×W×3 uint8`; depth `H×W`, `uint16` in millimetres
//! or `float32` in metres, 0 = no measurement (NaN, infinities and
//! negative values are refused, naming the first bad pixel); `K` the 3×3
//! intrinsics (no skew, last row `0 0 1`); `T_base_camera` the 4×4 rigid
//! pose of the optical frame (z forward, x right, y down) in the robot
//! base frame. Labels, when given, are boolean `H×W` masks keyed by
//! `object.part` (or `object` for pixels of no named part). An error names
//! the argument, the camera index and what was expected.

use copac::sensor::camera::{LabelImage, PinholeCamera};
use copac::sensor::observation::{
    CameraView, DepthImage, LabelEntry, LabelMap, Observation, RgbImage,
};
use nalgebra::{Isometry3, Matrix3};
use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// Why frames were refused: the text of the `copac.SceneError`.
pub type Refused = String;

/// The arrays of one camera, not yet checked.
pub struct Frame<'py> {
    pub color: Bound<'py, PyAny>,
    pub depth: Bound<'py, PyAny>,
    pub k: Bound<'py, PyAny>,
    pub t: Bound<'py, PyAny>,
    pub labels: Option<Bound<'py, PyAny>>,
}

/// One argument: a list (one item per camera) or a single item.
pub fn per_camera<'py>(
    name: &str,
    value: &Bound<'py, PyAny>,
    cameras: Option<usize>,
) -> Result<Vec<Bound<'py, PyAny>>, Refused> {
    let items: Vec<Bound<'py, PyAny>> = match value.cast::<PyList>() {
        Ok(list) => list.iter().collect(),
        Err(_) => vec![value.clone()],
    };
    if let Some(n) = cameras {
        if items.len() != n {
            return Err(format!(
                "{name}: {} item(s) for {n} camera(s) (give one per colour image, in the same order)",
                items.len()
            ));
        }
    }
    if items.is_empty() {
        return Err(format!("{name}: an empty list (give at least one camera)"));
    }
    Ok(items)
}

fn array<'py>(
    what: &str,
    value: &Bound<'py, PyAny>,
) -> Result<Bound<'py, PyUntypedArray>, Refused> {
    value
        .cast::<PyUntypedArray>()
        .map(|a| a.clone())
        .map_err(|_| {
            let type_name = value
                .get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_else(|_| "?".into());
            format!("{what}: expected a numpy array, got {type_name}")
        })
}

fn dtype_name(a: &Bound<'_, PyUntypedArray>) -> String {
    a.dtype().to_string()
}

fn shape_text(shape: &[usize]) -> String {
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    format!("({})", dims.join(", "))
}

/// The array's elements in row-major order, if it has dtype `T`.
fn elements<T: numpy::Element + Copy>(a: &Bound<'_, PyUntypedArray>) -> Option<Vec<T>> {
    let typed = a.cast::<PyArrayDyn<T>>().ok()?;
    let view = typed.readonly();
    Some(view.as_array().iter().copied().collect())
}

/// A matrix of shape (r, c) as f64, any float or integer dtype, finite.
fn matrix(what: &str, value: &Bound<'_, PyAny>, r: usize, c: usize) -> Result<Vec<f64>, Refused> {
    let a = array(what, value)?;
    if a.shape() != [r, c] {
        return Err(format!(
            "{what}: expected shape ({r}, {c}), got {}",
            shape_text(a.shape())
        ));
    }
    let values: Vec<f64> = elements::<f64>(&a)
        .or_else(|| elements::<f32>(&a).map(|v| v.into_iter().map(f64::from).collect()))
        .or_else(|| elements::<i64>(&a).map(|v| v.into_iter().map(|x| x as f64).collect()))
        .or_else(|| elements::<i32>(&a).map(|v| v.into_iter().map(f64::from).collect()))
        .ok_or_else(|| {
            format!(
                "{what}: expected a float array, got dtype {}",
                dtype_name(&a)
            )
        })?;
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(format!(
            "{what}: element [{}, {}] is {}",
            i / c,
            i % c,
            values[i]
        ));
    }
    Ok(values)
}

/// `K` → (fx, fy, cx, cy).
fn intrinsics(what: &str, value: &Bound<'_, PyAny>) -> Result<(f64, f64, f64, f64), Refused> {
    let k = matrix(what, value, 3, 3)?;
    let m = Matrix3::from_row_slice(&k);
    let (fx, fy, cx, cy) = (m[(0, 0)], m[(1, 1)], m[(0, 2)], m[(1, 2)]);
    if !(fx > 0.0 && fy > 0.0) {
        return Err(format!(
            "{what}: fx = {fx} and fy = {fy} must be positive (pixels)"
        ));
    }
    let zeros = [m[(0, 1)], m[(1, 0)], m[(2, 0)], m[(2, 1)]];
    if zeros.iter().any(|z| z.abs() > 1e-9) || (m[(2, 2)] - 1.0).abs() > 1e-9 {
        return Err(format!(
            "{what}: expected [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] (no skew), got {:?}",
            k
        ));
    }
    Ok((fx, fy, cx, cy))
}

/// A 4×4 rigid transform (rotation orthonormal with det +1, last row
/// `0 0 0 1`), checked as `copac scene from-rgbd` checks a pose file.
pub fn rigid(what: &str, value: &Bound<'_, PyAny>) -> Result<Isometry3<f64>, Refused> {
    let t = matrix(what, value, 4, 4)?;
    copac::sensor::rgbd::pose_from_numbers(&t).map_err(|e| format!("{what}: {e}"))
}

fn color_image(what: &str, value: &Bound<'_, PyAny>) -> Result<RgbImage, Refused> {
    let a = array(what, value)?;
    let shape = a.shape().to_vec();
    if shape.len() != 3 || shape[2] != 3 || shape[0] == 0 || shape[1] == 0 {
        return Err(format!(
            "{what}: expected shape (H, W, 3) (RGB), got {}",
            shape_text(&shape)
        ));
    }
    let data = elements::<u8>(&a)
        .ok_or_else(|| format!("{what}: expected dtype uint8, got {}", dtype_name(&a)))?;
    Ok(RgbImage {
        width: shape[1] as u32,
        height: shape[0] as u32,
        data,
    })
}

fn depth_image(
    what: &str,
    value: &Bound<'_, PyAny>,
    w: usize,
    h: usize,
) -> Result<DepthImage, Refused> {
    let a = array(what, value)?;
    if a.shape() != [h, w] {
        return Err(format!(
            "{what}: expected shape ({h}, {w}) (the colour image's), got {}",
            shape_text(a.shape())
        ));
    }
    let data: Vec<f32> = if let Some(mm) = elements::<u16>(&a) {
        mm.into_iter()
            .map(|d| {
                if d == 0 {
                    f32::NAN
                } else {
                    f32::from(d) * 1e-3
                }
            })
            .collect()
    } else if let Some(m) = elements::<f32>(&a) {
        if let Some(i) = m.iter().position(|d| !d.is_finite() || *d < 0.0) {
            let bad = m.iter().filter(|d| !d.is_finite() || **d < 0.0).count();
            return Err(format!(
                "{what}: pixel (row {}, column {}) is {} ({bad} such pixel(s)); write a missing measurement as 0 (e.g. np.nan_to_num(depth, nan=0.0))",
                i / w,
                i % w,
                m[i]
            ));
        }
        m.into_iter()
            .map(|d| if d == 0.0 { f32::NAN } else { d })
            .collect()
    } else {
        return Err(format!(
            "{what}: expected dtype uint16 (millimetres) or float32 (metres), got {}",
            dtype_name(&a)
        ));
    };
    Ok(DepthImage {
        width: w as u32,
        height: h as u32,
        data,
    })
}

/// `object.part` or `object` → (object, part).
fn label_name(what: &str, name: &str) -> Result<(String, Option<String>), Refused> {
    let ok = |s: &str| !s.is_empty() && s.chars().all(|c| c.is_alphanumeric() || c == '_');
    match name.split_once('.') {
        Some((o, p)) if ok(o) && ok(p) => Ok((o.to_string(), Some(p.to_string()))),
        None if ok(name) => Ok((name.to_string(), None)),
        _ => Err(format!(
            "{what}: `{name}` is not `object.part` or `object` (letters, digits, _)"
        )),
    }
}

/// One camera's masks painted into a label image; ids come from `map`,
/// which grows as new names appear. Whole-object masks are painted first,
/// so a part's pixels carry the part's label.
fn label_image(
    what: &str,
    value: &Bound<'_, PyAny>,
    w: usize,
    h: usize,
    map: &mut LabelMap,
) -> Result<LabelImage, Refused> {
    let dict = value
        .cast::<PyDict>()
        .map_err(|_| format!("{what}: expected a dict {{\"object.part\": bool mask (H, W)}}"))?;
    let mut masks = Vec::new();
    for (key, mask) in dict.iter() {
        let name: String = key
            .extract()
            .map_err(|_| format!("{what}: every key must be a str `object.part`"))?;
        let (object, part) = label_name(what, &name)?;
        let at = format!("{what}[{name:?}]");
        let a = array(&at, &mask)?;
        if a.shape() != [h, w] {
            return Err(format!(
                "{at}: expected shape ({h}, {w}) (the colour image's), got {}",
                shape_text(a.shape())
            ));
        }
        let pixels = elements::<bool>(&a)
            .ok_or_else(|| format!("{at}: expected dtype bool, got {}", dtype_name(&a)))?;
        masks.push((object, part, pixels));
    }
    masks.sort_by_key(|(_, part, _)| part.is_some());
    let mut image = LabelImage::new(w as u32, h as u32);
    for (object, part, pixels) in masks {
        let id = match map
            .entries
            .iter()
            .find(|e| e.object == object && e.part == part)
        {
            Some(e) => e.id,
            None => {
                let id = map.entries.len() as u16 + 1;
                map.entries.push(LabelEntry { id, object, part });
                id
            }
        };
        for (px, on) in image.data.iter_mut().zip(pixels) {
            if on {
                *px = id;
            }
        }
    }
    Ok(image)
}

/// The observation of all cameras, base frame `panda_link0`.
pub fn observation(frames: &[Frame<'_>], joints: Option<Vec<f64>>) -> Result<Observation, Refused> {
    let mut views = Vec::new();
    let mut labels = LabelMap::default();
    let labelled = frames.iter().filter(|f| f.labels.is_some()).count();
    if labelled != 0 && labelled != frames.len() {
        return Err(format!(
            "labels: given for {labelled} of {} cameras (give masks for every camera, or none)",
            frames.len()
        ));
    }
    for (i, f) in frames.iter().enumerate() {
        let at = |arg: &str| {
            if frames.len() == 1 {
                arg.to_string()
            } else {
                format!("{arg}[{i}]")
            }
        };
        let rgb = color_image(&at("color"), &f.color)?;
        let (w, h) = (rgb.width as usize, rgb.height as usize);
        let depth = depth_image(&at("depth"), &f.depth, w, h)?;
        let (fx, fy, cx, cy) = intrinsics(&at("K"), &f.k)?;
        let base_from_camera = rigid(&at("T_base_camera"), &f.t)?;
        let labels_image = match &f.labels {
            Some(l) => Some(label_image(&at("labels"), l, w, h, &mut labels)?),
            None => None,
        };
        views.push(CameraView {
            camera: PinholeCamera {
                name: format!("camera{i}"),
                width: w as u32,
                height: h as u32,
                fx,
                fy,
                cx,
                cy,
                base_from_camera,
            },
            rgb: Some(rgb),
            depth: Some(depth),
            labels: labels_image,
        });
    }
    if labelled != 0 && labels.entries.is_empty() {
        return Err("labels: no masks given (pass labels=None to segment geometrically)".into());
    }
    if let Some(q) = &joints {
        if let Some(i) = q.iter().position(|v| !v.is_finite()) {
            return Err(format!("joint_positions[{i}] is {}", q[i]));
        }
    }
    Ok(Observation {
        frame: "panda_link0".into(),
        views,
        labels,
        joints,
        tcp: None,
    })
}
