//! Annotated images: the pictures the model sees (paper §Grounding and
//! appendix), as PNG.
//!
//! - [`objects_image`]: Set-of-Mark over whole objects — each mask
//!   translucent (α = 0.35) with a darker outline, numbered by the
//!   object's mark (area order, largest first), the number placed at the
//!   maximum of the mask's distance transform, white on a dark box (dark on
//!   a light box when the mask colour is dark).
//! - [`parts_image`]: the fine stage — part masks, each vector as an arrow
//!   tail→head with its mark at the head, each surface with its center, its
//!   projected normal (6 cm long) and its mark; optionally cropped to one
//!   object with the paper's margin ([`GRASP_MARGIN`] 10% for the grasp
//!   stage, [`TASK_MARGIN`] 20% for task parts).
//! - [`grasp::grasp_image`]: the chosen grasp on its part, for people
//!   checking a plan (not shown to the model).

pub mod draw;
pub mod font;
pub mod grasp;

use crate::scene::error::SceneError;
use crate::scene::model::{PartGeometry, Scene};
use crate::sensor::observation::{CameraView, LabelMap, RgbImage};
use draw::{luma, palette, Canvas, Color};

/// Crop margin of the fine stage for the grasping part (paper: 10%).
pub const GRASP_MARGIN: f64 = 0.10;
/// Crop margin of the fine stage for task parts (paper: 20%).
pub const TASK_MARGIN: f64 = 0.20;
const MASK_ALPHA: f64 = 0.35;
const NORMAL_LENGTH_M: f64 = 0.06;

/// A binary mask over one view.
struct Mask {
    w: usize,
    h: usize,
    on: Vec<bool>,
}

impl Mask {
    fn of_ids(view: &CameraView, ids: &[u16]) -> Option<Mask> {
        let labels = view.labels.as_ref()?;
        let on: Vec<bool> = labels
            .data
            .iter()
            .map(|l| *l != 0 && ids.contains(l))
            .collect();
        Some(Mask {
            w: labels.width as usize,
            h: labels.height as usize,
            on,
        })
    }
    fn area(&self) -> usize {
        self.on.iter().filter(|b| **b).count()
    }
    fn at(&self, x: i64, y: i64) -> bool {
        x >= 0
            && y >= 0
            && (x as usize) < self.w
            && (y as usize) < self.h
            && self.on[y as usize * self.w + x as usize]
    }
    /// Pixel deepest inside the mask (chamfer 3-4 distance transform).
    fn deepest(&self) -> Option<(f64, f64)> {
        let (w, h) = (self.w, self.h);
        let big = u32::MAX / 2;
        let mut d: Vec<u32> = self.on.iter().map(|&b| if b { big } else { 0 }).collect();
        let get = |d: &Vec<u32>, x: i64, y: i64| {
            if x < 0 || y < 0 || x >= w as i64 || y >= h as i64 {
                0
            } else {
                d[y as usize * w + x as usize]
            }
        };
        for y in 0..h as i64 {
            for x in 0..w as i64 {
                let i = y as usize * w + x as usize;
                if d[i] == 0 {
                    continue;
                }
                let m = [
                    get(&d, x - 1, y) + 3,
                    get(&d, x, y - 1) + 3,
                    get(&d, x - 1, y - 1) + 4,
                    get(&d, x + 1, y - 1) + 4,
                ];
                d[i] = d[i].min(m.into_iter().min().unwrap_or(big));
            }
        }
        for y in (0..h as i64).rev() {
            for x in (0..w as i64).rev() {
                let i = y as usize * w + x as usize;
                if d[i] == 0 {
                    continue;
                }
                let m = [
                    get(&d, x + 1, y) + 3,
                    get(&d, x, y + 1) + 3,
                    get(&d, x + 1, y + 1) + 4,
                    get(&d, x - 1, y + 1) + 4,
                ];
                d[i] = d[i].min(m.into_iter().min().unwrap_or(big));
            }
        }
        let (i, &best) = d
            .iter()
            .enumerate()
            .max_by_key(|(i, v)| (**v, std::cmp::Reverse(*i)))?;
        (best > 0).then(|| ((i % w) as f64, (i / w) as f64))
    }
    fn bbox(&self) -> Option<(usize, usize, usize, usize)> {
        let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
        for (i, _) in self.on.iter().enumerate().filter(|(_, b)| **b) {
            let (x, y) = (i % self.w, i / self.w);
            x0 = x0.min(x);
            y0 = y0.min(y);
            x1 = x1.max(x);
            y1 = y1.max(y);
        }
        (x0 <= x1).then_some((x0, y0, x1, y1))
    }
}

fn paint_mask(c: &mut Canvas, m: &Mask, color: Color) {
    let dark = [color[0] / 2, color[1] / 2, color[2] / 2];
    for y in 0..m.h as i64 {
        for x in 0..m.w as i64 {
            if !m.at(x, y) {
                continue;
            }
            let edge = !(m.at(x - 1, y) && m.at(x + 1, y) && m.at(x, y - 1) && m.at(x, y + 1));
            if edge {
                c.set(x, y, dark);
            } else {
                c.blend(x, y, color, MASK_ALPHA);
            }
        }
    }
}

fn mark_label(c: &mut Canvas, x: f64, y: f64, text: &str, mask_color: Color) {
    let (fg, bg) = if luma(mask_color) < 90.0 {
        ([0, 0, 0], [235, 235, 235])
    } else {
        ([255, 255, 255], [20, 20, 20])
    };
    c.boxed_text(x, y, text, 2, fg, bg);
}

fn view_of<'a>(scene_views: &'a [CameraView], view: usize) -> Result<&'a CameraView, SceneError> {
    let v = scene_views.get(view).ok_or_else(|| {
        SceneError::invalid(format!(
            "no camera view #{view} (the recording has {})",
            scene_views.len()
        ))
    })?;
    if v.labels.is_none() {
        return Err(SceneError::Segmentation {
            detail: format!("camera `{}` has no label image to annotate", v.camera.name),
        });
    }
    Ok(v)
}

fn base_image(v: &CameraView) -> RgbImage {
    v.rgb.clone().unwrap_or_else(|| RgbImage {
        width: v.camera.width,
        height: v.camera.height,
        data: vec![128; (v.camera.width * v.camera.height * 3) as usize],
    })
}

/// The coarse-stage Set-of-Mark image of view `view`.
pub fn objects_image(
    views: &[CameraView],
    labels: &LabelMap,
    scene: &Scene,
    view: usize,
) -> Result<RgbImage, SceneError> {
    let v = view_of(views, view)?;
    let mut canvas = Canvas::new(base_image(v));
    let mut marks = Vec::new();
    for (k, o) in scene.objects.iter().enumerate() {
        let ids: Vec<u16> = labels.ids_of_object(&o.name).collect();
        let Some(mask) = Mask::of_ids(v, &ids) else {
            continue;
        };
        if mask.area() == 0 {
            continue;
        }
        let color = palette(k);
        paint_mask(&mut canvas, &mask, color);
        if let (Some(mark), Some(at)) = (o.mark, mask.deepest()) {
            marks.push((mark, at, color));
        }
    }
    for (mark, (x, y), color) in marks {
        mark_label(&mut canvas, x, y, &mark.to_string(), color);
    }
    Ok(canvas.img)
}

/// The fine-stage part image; with `object`, only its parts, cropped to
/// its mask with `margin` (fraction of the box size on each side).
pub fn parts_image(
    views: &[CameraView],
    labels: &LabelMap,
    scene: &Scene,
    view: usize,
    object: Option<&str>,
    margin: f64,
) -> Result<RgbImage, SceneError> {
    let v = view_of(views, view)?;
    if let Some(name) = object {
        if scene.object(name).is_none() {
            let names: Vec<&str> = scene.objects.iter().map(|o| o.name.as_str()).collect();
            return Err(SceneError::invalid(format!(
                "no object `{name}` in the scene (objects: {})",
                names.join(", ")
            )));
        }
    }
    let mut canvas = Canvas::new(base_image(v));
    let mut texts = Vec::new();
    let mut k = 0;
    for o in scene
        .objects
        .iter()
        .filter(|o| object.is_none_or(|n| n == o.name))
    {
        for p in &o.parts {
            let color = palette(k + 3);
            k += 1;
            if let Some(id) = labels.id_of(&o.name, &p.name) {
                if let Some(mask) = Mask::of_ids(v, &[id]) {
                    paint_mask(&mut canvas, &mask, color);
                }
            }
            let text = p.mark.map_or_else(|| p.name.clone(), |m| m.to_string());
            let project =
                |q: &nalgebra::Point3<f64>| v.camera.project(q).map(|(px, _)| (px.x, px.y));
            match &p.geometry {
                PartGeometry::Vector { tail, head } => {
                    if let (Some(a), Some(b)) = (project(tail), project(head)) {
                        canvas.arrow(a, b, 3.0, color);
                        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
                        let n = (dx * dx + dy * dy).sqrt().max(1e-9);
                        texts.push((b.0 + dx / n * 14.0, b.1 + dy / n * 14.0, text, color));
                    }
                }
                PartGeometry::Surface { center, normal } => {
                    if let (Some(a), Some(b)) = (
                        project(center),
                        project(&(center + normal.as_ref() * NORMAL_LENGTH_M)),
                    ) {
                        canvas.arrow(a, b, 2.0, color);
                        canvas.dot(a.0, a.1, 4.0, [255, 255, 255]);
                        canvas.dot(a.0, a.1, 2.5, color);
                        texts.push((a.0 + 14.0, a.1 + 12.0, text, color));
                    }
                }
            }
        }
    }
    for (x, y, t, color) in texts {
        mark_label(&mut canvas, x, y, &t, color);
    }
    let img = canvas.img;
    let Some(name) = object else { return Ok(img) };
    let ids: Vec<u16> = labels.ids_of_object(name).collect();
    let bbox = Mask::of_ids(v, &ids)
        .and_then(|m| m.bbox())
        .ok_or_else(|| SceneError::EmptyMask {
            id: ids.first().copied().unwrap_or(0),
            what: format!("{name} (in camera `{}`)", v.camera.name),
        })?;
    Ok(crop(&img, bbox, margin))
}

/// Crops to the box grown by `margin` of its size on each side.
pub fn crop(
    img: &RgbImage,
    (x0, y0, x1, y1): (usize, usize, usize, usize),
    margin: f64,
) -> RgbImage {
    let (w, h) = ((x1 - x0 + 1) as f64, (y1 - y0 + 1) as f64);
    let (mx, my) = ((w * margin).round() as usize, (h * margin).round() as usize);
    let cx0 = x0.saturating_sub(mx);
    let cy0 = y0.saturating_sub(my);
    let cx1 = (x1 + mx).min(img.width as usize - 1);
    let cy1 = (y1 + my).min(img.height as usize - 1);
    let mut data = Vec::with_capacity((cx1 - cx0 + 1) * (cy1 - cy0 + 1) * 3);
    for y in cy0..=cy1 {
        let row = (y * img.width as usize + cx0) * 3;
        data.extend_from_slice(&img.data[row..row + (cx1 - cx0 + 1) * 3]);
    }
    RgbImage {
        width: (cx1 - cx0 + 1) as u32,
        height: (cy1 - cy0 + 1) as u32,
        data,
    }
}

/// PNG bytes of an image.
pub fn encode_png(img: &RgbImage) -> Result<Vec<u8>, SceneError> {
    let buf = image::RgbImage::from_raw(img.width, img.height, img.data.clone())
        .ok_or_else(|| SceneError::invalid("image buffer size does not match its dimensions"))?;
    let mut out = std::io::Cursor::new(Vec::new());
    buf.write_to(&mut out, image::ImageFormat::Png)
        .map_err(|e| SceneError::invalid(format!("PNG encoding failed: {e}")))?;
    Ok(out.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deepest_point_is_the_disc_center() {
        let (w, h) = (40, 30);
        let on = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f64 - 12.0, (i / w) as f64 - 15.0);
                x * x + y * y <= 64.0
            })
            .collect();
        let m = Mask { w, h, on };
        let (x, y) = m.deepest().unwrap();
        assert!(
            (x - 12.0).abs() <= 1.0 && (y - 15.0).abs() <= 1.0,
            "{x} {y}"
        );
    }

    #[test]
    fn crop_margin() {
        let img = RgbImage {
            width: 100,
            height: 100,
            data: vec![0; 30000],
        };
        let c = crop(&img, (40, 40, 59, 49), 0.1);
        assert_eq!((c.width, c.height), (24, 12));
    }
}
