//! The grasp picture: where the chosen grasp holds the grasping part, over
//! one camera's image, so a person can see at a glance whether the fingers
//! close on the part the program named (the handle, not the mug's body).
//!
//! The part's mask is painted as in [`super::parts_image`]; the hand is
//! drawn as the outline of its boxes (palm and both fingers, given as 3-D
//! edges in the base frame), the approach as an arrow from the pre-grasp
//! to the grasp, the finger contacts as dots, and a caption names the part
//! and the grasp's figures. Nothing here knows the robot: the caller gives
//! the edges.

use super::draw::Canvas;
use super::{base_image, mark_label, paint_mask, view_of, Mask};
use crate::scene::error::SceneError;
use crate::sensor::observation::{CameraView, LabelMap, RgbImage};
use nalgebra::Point3;

/// What to draw for one grasp, base frame.
#[derive(Clone, Debug)]
pub struct GraspDrawing {
    /// The grasping part, `object`, `part`.
    pub object: String,
    pub part: String,
    /// Edges of the hand at the grasp.
    pub hand: Vec<(Point3<f64>, Point3<f64>)>,
    /// TCP at the pre-grasp and at the grasp.
    pub approach: (Point3<f64>, Point3<f64>),
    /// Finger contact points, when known.
    pub contacts: Option<[Point3<f64>; 2]>,
    /// Lines at the picture's top left (figures with units).
    pub caption: Vec<String>,
}

const PART_COLOUR: [u8; 3] = [60, 200, 90];
const HAND_COLOUR: [u8; 3] = [255, 140, 0];
const APPROACH_COLOUR: [u8; 3] = [80, 160, 255];

/// The grasp picture over camera `view`; an error when that view does not
/// exist. A part with no mask in this view is drawn without it (the hand
/// still shows where the grasp is).
pub fn grasp_image(
    views: &[CameraView],
    labels: &LabelMap,
    view: usize,
    drawing: &GraspDrawing,
) -> Result<RgbImage, SceneError> {
    let v = view_of(views, view)?;
    let mut canvas = Canvas::new(base_image(v));
    if let Some(id) = labels.id_of(&drawing.object, &drawing.part) {
        if let Some(mask) = Mask::of_ids(v, &[id]) {
            paint_mask(&mut canvas, &mask, PART_COLOUR);
        }
    }
    let project = |q: &Point3<f64>| v.camera.project(q).map(|(px, _)| (px.x, px.y));
    let (pre, at) = drawing.approach;
    if let (Some(a), Some(b)) = (project(&pre), project(&at)) {
        canvas.arrow(a, b, 2.0, APPROACH_COLOUR);
    }
    // A dark line under each edge keeps the hand visible on any image.
    for width_colour in [(4.0, [0, 0, 0]), (2.0, HAND_COLOUR)] {
        for (a, b) in &drawing.hand {
            if let (Some(a), Some(b)) = (project(a), project(b)) {
                canvas.line(a, b, width_colour.0, width_colour.1);
            }
        }
    }
    for c in drawing.contacts.iter().flatten() {
        if let Some((x, y)) = project(c) {
            canvas.dot(x, y, 5.0, [255, 255, 255]);
            canvas.dot(x, y, 3.5, [220, 30, 30]);
        }
    }
    for (k, line) in drawing.caption.iter().enumerate() {
        let (w, h) = super::font::text_size(line, 2);
        let y = 14.0 + k as f64 * (h as f64 + 8.0);
        mark_label(&mut canvas, w as f64 / 2.0 + 8.0, y, line, PART_COLOUR);
    }
    Ok(canvas.img)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensor::camera::{LabelImage, PinholeCamera};
    use crate::sensor::observation::LabelEntry;
    use nalgebra::{Isometry3, Vector3};

    /// A 64×48 camera 1 m above the origin looking down, and a label image
    /// whose left half is label 1.
    fn view() -> (Vec<CameraView>, LabelMap) {
        let camera = PinholeCamera {
            name: "top".into(),
            width: 64,
            height: 48,
            fx: 50.0,
            fy: 50.0,
            cx: 32.0,
            cy: 24.0,
            base_from_camera: Isometry3::translation(0.0, 0.0, 1.0)
                * Isometry3::rotation(Vector3::x() * std::f64::consts::PI),
        };
        let v = CameraView {
            camera,
            rgb: Some(RgbImage {
                width: 64,
                height: 48,
                data: vec![0; 64 * 48 * 3],
            }),
            depth: None,
            labels: Some(LabelImage {
                width: 64,
                height: 48,
                data: (0..64 * 48).map(|i| u16::from(i % 64 < 32)).collect(),
            }),
        };
        let labels = LabelMap {
            entries: vec![LabelEntry {
                id: 1,
                object: "mug".into(),
                part: Some("handle".into()),
            }],
        };
        (vec![v], labels)
    }

    #[test]
    fn the_part_the_hand_and_the_approach_are_drawn_where_they_project() {
        let (views, labels) = view();
        let drawing = GraspDrawing {
            object: "mug".into(),
            part: "handle".into(),
            hand: vec![(Point3::new(0.1, -0.1, 0.0), Point3::new(0.1, 0.1, 0.0))],
            approach: (Point3::new(-0.2, 0.0, 0.1), Point3::new(-0.2, 0.15, 0.0)),
            contacts: None,
            caption: vec!["mug.handle".into()],
        };
        let img = grasp_image(&views, &labels, 0, &drawing).unwrap();
        let px = |x: u32, y: u32| {
            let i = 3 * (y * img.width + x) as usize;
            [img.data[i], img.data[i + 1], img.data[i + 2]]
        };
        // The hand's edge: x = 0.1 m projects to column 32 + 50·0.1 = 37.
        let on_edge = (18..30).any(|y| px(37, y) == HAND_COLOUR);
        assert!(on_edge, "the hand edge is drawn at column 37");
        // The part's mask tints the left half green, the right half not.
        let (l, r) = (px(5, 40), px(60, 40));
        assert!(l[1] > l[0] && l[1] > l[2], "left half is tinted: {l:?}");
        assert_eq!(r, [0, 0, 0], "right half is untouched: {r:?}");
        assert!(grasp_image(&views, &labels, 1, &drawing).is_err());
    }
}
