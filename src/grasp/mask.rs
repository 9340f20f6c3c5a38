//! Part masks from label images, their dilation, and the in-mask test.
//!
//! The paper's filter (REFERENCE §1.1) projects each grasp point into the
//! image and keeps it when it lands inside the grasping part's mask; a
//! point counts if it does so in at least one view.

use crate::sensor::camera::{LabelImage, PinholeCamera};
use crate::sensor::observation::Observation;
use nalgebra::Point3;

/// One view's binary mask of a part, with the camera that took it.
#[derive(Clone, Debug, PartialEq)]
pub struct PartMask {
    pub camera: PinholeCamera,
    pub width: u32,
    pub height: u32,
    /// Row-major, true inside the part.
    pub inside: Vec<bool>,
}

impl PartMask {
    /// The mask of label `id` in `labels`.
    pub fn from_labels(camera: &PinholeCamera, labels: &LabelImage, id: u16) -> Self {
        PartMask {
            camera: camera.clone(),
            width: labels.width,
            height: labels.height,
            inside: labels.data.iter().map(|&l| l == id).collect(),
        }
    }

    /// Pixels inside the mask.
    pub fn area(&self) -> usize {
        self.inside.iter().filter(|&&b| b).count()
    }

    /// True if `point` projects to a pixel inside the mask.
    pub fn contains(&self, point: &Point3<f64>) -> bool {
        let Some((px, _)) = self.camera.project(point) else {
            return false;
        };
        if px.x < 0.0 || px.y < 0.0 {
            return false;
        }
        let (x, y) = (px.x.floor() as usize, px.y.floor() as usize);
        x < self.width as usize
            && y < self.height as usize
            && self.inside[y * self.width as usize + x]
    }

    /// The mask dilated once with a `kernel`×`kernel` square (odd; 5 in the paper).
    pub fn dilated(&self, kernel: usize) -> PartMask {
        let r = (kernel / 2) as i64;
        let (w, h) = (self.width as i64, self.height as i64);
        let at = |v: &Vec<bool>, x: i64, y: i64| v[(y * w + x) as usize];
        let mut horizontal = vec![false; self.inside.len()];
        for y in 0..h {
            for x in 0..w {
                horizontal[(y * w + x) as usize] =
                    (x - r..=x + r).any(|xx| xx >= 0 && xx < w && at(&self.inside, xx, y));
            }
        }
        let mut both = vec![false; self.inside.len()];
        for y in 0..h {
            for x in 0..w {
                both[(y * w + x) as usize] =
                    (y - r..=y + r).any(|yy| yy >= 0 && yy < h && at(&horizontal, x, yy));
            }
        }
        PartMask {
            inside: both,
            ..self.clone()
        }
    }
}

/// The masks of label `id` in every view that has a label image of the
/// camera's size.
pub fn part_masks(observation: &Observation, id: u16) -> Vec<PartMask> {
    observation
        .views
        .iter()
        .filter_map(|v| {
            let labels = v.labels.as_ref()?;
            let consistent = labels.width == v.camera.width
                && labels.height == v.camera.height
                && labels.data.len() == (labels.width as usize) * (labels.height as usize);
            consistent.then(|| PartMask::from_labels(&v.camera, labels, id))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Isometry3;

    #[test]
    fn dilation_grows_by_two_pixels() {
        let camera = PinholeCamera {
            name: "c".into(),
            width: 9,
            height: 9,
            fx: 9.0,
            fy: 9.0,
            cx: 4.5,
            cy: 4.5,
            base_from_camera: Isometry3::identity(),
        };
        let mut labels = LabelImage::new(9, 9);
        labels.data[4 * 9 + 4] = 3;
        let mask = PartMask::from_labels(&camera, &labels, 3);
        assert_eq!(mask.area(), 1);
        assert!(mask.contains(&Point3::new(0.0, 0.0, 1.0)));
        assert!(!mask.contains(&Point3::new(0.25, 0.0, 1.0)));
        let grown = mask.dilated(5);
        assert_eq!(grown.area(), 25);
        assert!(grown.contains(&Point3::new(0.25, 0.0, 1.0)));
    }
}
