//! One camera's masks as a tree: objects, and the parts nested in them.
//!
//! Only a mask's pixels that stand on the table count (the geometric
//! path's foreground: no arm, no table, nothing too high), and its depth
//! holes (no depth, not arm) that lie between its table pixels both
//! across and down: the image shows them in the mask, so such a hole does
//! not cut it; only the pixels on the table are counted. A mask is
//! dropped when its score is too low, when it keeps under
//! `min_mask_pixels`, or when under `min_foreground_share` of its measured
//! pixels (depth, not arm) stand on the table: the table's, the wall's
//! and the arm's masks go. The rest, largest first: a mask with at least
//! `nested_share` of its pixels inside an object is a part candidate of
//! that object (dropped as a duplicate when its IoU with the object
//! reaches `duplicate_iou`); otherwise it is an object, which claims its
//! pixels that no larger object claimed. Inside each object its
//! candidates, largest first, become parts in the same way, except that a
//! candidate nested in a part already taken is dropped: the parts are the
//! object's direct children. What of an object no part claimed is one
//! more part (a hammer with a mask for its head has its handle too).

use super::{LearnedOptions, ViewMasks};
use crate::perception::segment::foreground::Foreground;
use crate::sensor::observation::Observation;

/// No region at this pixel.
pub const NONE: u32 = u32::MAX;

/// One camera's regions: each a part of one of its objects.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewTree {
    /// Per pixel, the region there or [`NONE`].
    pub region_at: Vec<u32>,
    /// The (this camera's) object of each region.
    pub object_of_region: Vec<u32>,
    pub objects: usize,
}

/// The masks of view `vi` that survive the filters, as pixel lists on the
/// table, largest first.
fn candidates(
    obs: &Observation,
    fg: &Foreground,
    arm: Option<&[bool]>,
    vi: usize,
    masks: &ViewMasks,
    opts: &LearnedOptions,
) -> Vec<Vec<u32>> {
    let view = &obs.views[vi];
    let n = view.camera.width as usize * view.camera.height as usize;
    let mut on_table = vec![false; n];
    for s in fg.samples.iter().filter(|s| s.view as usize == vi) {
        on_table[s.pixel as usize] = true;
    }
    let holes = fg.holes.get(vi).filter(|h| h.len() == n);
    let (w, h) = (view.camera.width as usize, view.camera.height as usize);
    let measured = |i: usize| {
        let d = view.depth.as_ref().map_or(f32::NAN, |d| d.data[i]);
        d.is_finite() && d > 0.0 && !arm.is_some_and(|a| a[i])
    };
    let mut out: Vec<(usize, Vec<u32>)> = Vec::new();
    for (k, mask) in masks.masks.iter().enumerate() {
        let score = masks.scores.as_ref().and_then(|s| s.get(k)).copied();
        if score.is_some_and(|s| s.is_nan() || s < opts.min_score) {
            continue;
        }
        let mut pixels = Vec::new();
        let mut raw = 0usize;
        // Per row and column, the span of the mask's pixels on the table.
        let mut rows = vec![(usize::MAX, 0usize); h];
        let mut cols = vec![(usize::MAX, 0usize); w];
        for (i, _) in mask.iter().enumerate().filter(|(_, m)| **m) {
            raw += measured(i) as usize;
            if on_table[i] {
                pixels.push(i as u32);
                let (x, y) = (i % w, i / w);
                rows[y] = (rows[y].0.min(x), rows[y].1.max(x));
                cols[x] = (cols[x].0.min(y), cols[x].1.max(y));
            }
        }
        let standing = pixels.len();
        // A hole in the mask between its table pixels, across and down,
        // is inside what the image shows; one outside them (a dark
        // background without depth) is not.
        let inside = |s: (usize, usize), v: usize| s.0 <= v && v <= s.1;
        for (i, _) in mask.iter().enumerate().filter(|(_, m)| **m) {
            let (x, y) = (i % w, i / w);
            if holes.is_some_and(|hl| hl[i]) && inside(rows[y], x) && inside(cols[x], y) {
                pixels.push(i as u32);
            }
        }
        let share = standing as f64 / raw.max(1) as f64;
        if standing >= opts.min_mask_pixels.max(1) && share >= opts.min_foreground_share {
            out.push((k, pixels));
        }
    }
    out.sort_by_key(|(k, p)| (std::cmp::Reverse(p.len()), *k));
    out.into_iter().map(|(_, p)| p).collect()
}

/// The label in `at` that covers most of `pixels`, and how many it covers.
fn most_covering(pixels: &[u32], at: &[u32], within: impl Fn(u32) -> bool) -> Option<(u32, usize)> {
    let mut counts: Vec<(u32, usize)> = Vec::new();
    for &i in pixels {
        let l = at[i as usize];
        if l == NONE || !within(l) {
            continue;
        }
        match counts.iter_mut().find(|(m, _)| *m == l) {
            Some(c) => c.1 += 1,
            None => counts.push((l, 1)),
        }
    }
    counts
        .into_iter()
        .max_by_key(|&(l, c)| (c, std::cmp::Reverse(l)))
}

/// The tree of view `vi`; `arm` is its arm mask, if any.
pub fn build(
    obs: &Observation,
    fg: &Foreground,
    arm: Option<&[bool]>,
    vi: usize,
    masks: &ViewMasks,
    opts: &LearnedOptions,
) -> ViewTree {
    let cands = candidates(obs, fg, arm, vi, masks, opts);
    let n = masks.width as usize * masks.height as usize;
    let mut object_at = vec![NONE; n];
    let mut object_size: Vec<usize> = Vec::new();
    let mut parts_of: Vec<Vec<usize>> = Vec::new();
    for (c, pixels) in cands.iter().enumerate() {
        let a = pixels.len();
        if let Some((o, inside)) = most_covering(pixels, &object_at, |_| true) {
            if inside as f64 >= opts.nested_share * a as f64 {
                let union = a + object_size[o as usize] - inside;
                if (inside as f64) < opts.duplicate_iou * union as f64 {
                    parts_of[o as usize].push(c);
                }
                continue;
            }
        }
        let free = pixels
            .iter()
            .filter(|&&i| object_at[i as usize] == NONE)
            .count();
        if free < opts.min_mask_pixels.max(1) {
            continue;
        }
        let o = object_size.len() as u32;
        for &i in pixels {
            if object_at[i as usize] == NONE {
                object_at[i as usize] = o;
            }
        }
        object_size.push(free);
        parts_of.push(Vec::new());
    }
    let mut region_at = vec![NONE; n];
    let mut object_of_region = Vec::new();
    for (o, parts) in parts_of.iter().enumerate() {
        let o = o as u32;
        let first = object_of_region.len() as u32;
        for &c in parts {
            let mine: Vec<u32> = cands[c]
                .iter()
                .copied()
                .filter(|&i| object_at[i as usize] == o)
                .collect();
            let within = |r: u32| r >= first;
            if let Some((_, inside)) = most_covering(&mine, &region_at, within) {
                if inside as f64 >= opts.nested_share * mine.len() as f64 {
                    continue;
                }
            }
            let r = object_of_region.len() as u32;
            let mut claimed = 0;
            for &i in &mine {
                if region_at[i as usize] == NONE {
                    region_at[i as usize] = r;
                    claimed += 1;
                }
            }
            if claimed > 0 {
                object_of_region.push(o);
            }
        }
        // The rest of the object is one more part.
        let rest = object_of_region.len() as u32;
        let mut any = false;
        for i in 0..n {
            if object_at[i] == o && region_at[i] == NONE {
                region_at[i] = rest;
                any = true;
            }
        }
        if any {
            object_of_region.push(o);
        }
    }
    ViewTree {
        region_at,
        object_of_region,
        objects: object_size.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::segment::foreground::Sample;
    use crate::perception::segment::voxels::VoxelInput;
    use crate::scene::model::Plane;
    use crate::sensor::camera::PinholeCamera;
    use crate::sensor::observation::{CameraView, DepthImage};
    use nalgebra::{Isometry3, Point3, Vector3};

    /// One 20×1 camera whose first 8 pixels stand on the table.
    fn scene() -> (Observation, Foreground) {
        let camera = PinholeCamera {
            name: "c".into(),
            width: 20,
            height: 1,
            fx: 100.0,
            fy: 100.0,
            cx: 10.0,
            cy: 0.5,
            base_from_camera: Isometry3::identity(),
        };
        let depth = DepthImage {
            width: 20,
            height: 1,
            data: vec![1.0; 20],
        };
        let obs = Observation {
            frame: "base".into(),
            views: vec![CameraView {
                camera,
                rgb: None,
                depth: Some(depth),
                labels: None,
            }],
            labels: Default::default(),
            joints: None,
            tcp: None,
        };
        let samples = (0..8)
            .map(|i| Sample {
                view: 0,
                pixel: i,
                input: VoxelInput {
                    position: Point3::new(i as f64 * 0.01, 0.0, 0.05),
                    rgb: [0.5; 3],
                    to_camera: Vector3::z(),
                },
            })
            .collect();
        let fg = Foreground {
            table: Plane {
                point: Point3::origin(),
                normal: Vector3::z_axis(),
            },
            base_from_table: Isometry3::identity(),
            samples,
            holes: vec![vec![false; 20]],
        };
        (obs, fg)
    }

    fn mask(range: std::ops::Range<usize>) -> Vec<bool> {
        (0..20).map(|i| range.contains(&i)).collect()
    }

    #[test]
    fn objects_are_the_outermost_masks_and_parts_their_direct_children() {
        let (obs, fg) = scene();
        let masks = ViewMasks {
            width: 20,
            height: 1,
            // Table (mostly off the foreground), a subpart, an object,
            // its part, a second object, a low-score mask.
            masks: vec![
                mask(0..20),
                mask(0..1),
                mask(0..6),
                mask(0..2),
                mask(6..8),
                mask(3..8),
            ],
            scores: Some(vec![0.9, 0.9, 0.9, 0.9, 0.9, 0.1]),
        };
        let opts = LearnedOptions {
            min_mask_pixels: 1,
            ..LearnedOptions::default()
        };
        let t = build(&obs, &fg, None, 0, &masks, &opts);
        assert_eq!(t.objects, 2);
        // Part [0, 2) and the rest [2, 6) of the first object; the second
        // object is its own rest; the table pixels are nobody's.
        assert_eq!(t.object_of_region, vec![0, 0, 1]);
        let mut expected = vec![0, 0, 1, 1, 1, 1, 2, 2];
        expected.extend([NONE; 12]);
        assert_eq!(t.region_at, expected);
    }

    #[test]
    fn a_duplicate_of_its_object_is_no_part() {
        let (obs, fg) = scene();
        let masks = ViewMasks {
            width: 20,
            height: 1,
            masks: vec![mask(0..8), mask(0..8)],
            scores: None,
        };
        let t = build(&obs, &fg, None, 0, &masks, &LearnedOptions::default());
        assert_eq!((t.objects, t.object_of_region.len()), (0, 0));
        let opts = LearnedOptions {
            min_mask_pixels: 1,
            ..LearnedOptions::default()
        };
        let t = build(&obs, &fg, None, 0, &masks, &opts);
        assert_eq!((t.objects, t.object_of_region.clone()), (1, vec![0]));
    }
}
