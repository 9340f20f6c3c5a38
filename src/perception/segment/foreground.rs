//! What stands on the table: every depth pixel of every camera, minus the
//! robot arm and the table plane.
//!
//! The table is the RANSAC plane of perception, fitted on a sparse grid of
//! all pixels (objects cover a small share of the view). A pixel is kept
//! when its point lies higher above that plane than depth noise explains:
//! `max(min_height, k·σ(z))` with the D435 noise model σ(z) = 0.5 mm +
//! 1.5 mm·z² (z = depth in m), and lower than `max_height`. Heights are
//! measured in the table frame (origin on the plane, z along its normal),
//! which is also the frame of the voxel grid.

use super::extent::Extent;
use super::halo;
use super::neighbourhood::{box_count, flying_pixels, four_neighbours};
use super::table_map::{chromaticity, TableMap, TablePixel};
use super::voxels::VoxelInput;
use super::SegmentOptions;
use crate::perception::{self, arm::Capsule, PerceptionOptions};
use crate::scene::error::SceneError;
use crate::scene::model::Plane;
use crate::sensor::observation::{CameraView, Observation};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rayon::prelude::*;

/// A kept pixel: where it is in which image, and what it contributes.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    pub view: u16,
    /// Row-major pixel index in its view.
    pub pixel: u32,
    pub input: VoxelInput,
}

/// The table and the pixels above it.
#[derive(Clone, Debug)]
pub struct Foreground {
    pub table: Plane,
    /// Base frame ← table frame.
    pub base_from_table: Isometry3<f64>,
    pub samples: Vec<Sample>,
    /// Per view: pixels with no depth that are not the arm (edge dropout).
    pub holes: Vec<Vec<bool>>,
}

/// Smallest chromaticity distance that counts as a colour unlike the
/// table's, however uniform the table.
pub const COLOUR_FLOOR: f64 = 0.03;

/// Depth noise of a D435 at `z` m, m (σ of a single pixel).
pub fn depth_sigma(z: f64) -> f64 {
    0.0005 + 0.0015 * z * z
}

/// Fits the table and keeps the pixels above it.
pub fn foreground(
    obs: &Observation,
    capsules: &[Capsule],
    opts: &SegmentOptions,
    perception: &PerceptionOptions,
) -> Result<Foreground, SceneError> {
    foreground_and_map(obs, capsules, opts, perception).map(|(fg, _)| fg)
}

/// [`foreground`], and the table map it was judged by (None when too few
/// pixels lie on the table to learn one).
pub fn foreground_and_map(
    obs: &Observation,
    capsules: &[Capsule],
    opts: &SegmentOptions,
    perception: &PerceptionOptions,
) -> Result<(Foreground, Option<TableMap>), SceneError> {
    let arm = perception::arm_masks(obs, capsules);
    // Views are independent up to the table fit: one thread each.
    let per_view: Vec<(Vec<bool>, Vec<bool>, Vec<Point3<f64>>)> = obs
        .views
        .par_iter()
        .enumerate()
        .map(|(vi, v)| measured_pixels(v, arm[vi].as_deref(), opts))
        .collect();
    let mut valid: Vec<Vec<bool>> = Vec::with_capacity(obs.views.len());
    let mut holes: Vec<Vec<bool>> = Vec::with_capacity(obs.views.len());
    let mut sparse = Vec::new();
    for (ok, hole, points) in per_view {
        valid.push(ok);
        holes.push(hole);
        sparse.extend(points);
    }
    if sparse.is_empty() {
        return Err(SceneError::invalid(
            "no camera has a valid depth pixel off the robot arm: nothing to segment",
        ));
    }
    let table = perception::fit_table(&sparse, perception)?;
    let rotation =
        UnitQuaternion::rotation_between(&Vector3::z(), &table.normal).unwrap_or_else(|| {
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        });
    let base_from_table = Isometry3::from_parts(Translation3::from(table.point.coords), rotation);
    let table_from_base = base_from_table.inverse();
    let frames: Vec<Option<ViewFrame>> = obs
        .views
        .par_iter()
        .zip(valid)
        .map(|(v, valid)| {
            let depth = v.depth.as_ref()?;
            Some(ViewFrame::new(
                v,
                &depth.data,
                valid,
                &(table_from_base * v.camera.base_from_camera),
            ))
        })
        .collect();
    let band = perception.table_threshold;
    let per_view_band: Vec<Vec<TablePixel>> = frames
        .par_iter()
        .flatten()
        .map(|f| {
            // Room for every pixel read, so the vector never moves.
            let mut band_pixels = Vec::with_capacity(f.width.div_ceil(2) * f.height.div_ceil(2));
            f.band_pixels(band, &mut band_pixels);
            band_pixels
        })
        .collect();
    let on_band: Vec<TablePixel> = per_view_band.concat();
    let map = TableMap::learn(&on_band, depth_sigma);
    let extent = map.as_ref().map(|m| Extent::new(m, EXTENT_MARGIN));
    let samples: Vec<Sample> = obs
        .views
        .par_iter()
        .enumerate()
        .filter_map(|(vi, v)| Some((vi, v, frames[vi].as_ref()?)))
        .flat_map_iter(|(vi, v, frame)| {
            let eye = Point3::from(
                (table_from_base * v.camera.base_from_camera)
                    .translation
                    .vector,
            );
            kept_pixels(frame, map.as_ref(), extent.as_ref(), opts)
                .into_iter()
                .enumerate()
                .filter(|&(_, k)| k)
                .map(move |(i, _)| {
                    let p = frame.points[i];
                    Sample {
                        view: vi as u16,
                        pixel: i as u32,
                        input: VoxelInput {
                            position: p,
                            rgb: frame.rgb(i),
                            to_camera: (eye - p).normalize(),
                        },
                    }
                })
        })
        .collect();
    Ok((
        Foreground {
            table,
            base_from_table,
            samples,
            holes,
        },
        map,
    ))
}

/// One view's measured pixels (finite depth, not flying, off the arm), its
/// holes (no depth or flying, off the arm), and every 4th measured pixel in
/// both directions back-projected, for the table fit.
fn measured_pixels(
    v: &CameraView,
    arm: Option<&[bool]>,
    opts: &SegmentOptions,
) -> (Vec<bool>, Vec<bool>, Vec<Point3<f64>>) {
    let n = v.camera.width as usize * v.camera.height as usize;
    let Some(depth) = &v.depth else {
        return (vec![false; n], vec![false; n], Vec::new());
    };
    let w = v.camera.width as usize;
    let on_arm = |i: usize| arm.is_some_and(|m| m[i]);
    let flying = flying_pixels(&depth.data, w, opts.flying_jump);
    // One pass for both masks.
    let (mut ok, mut holes) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for (i, (&d, &flying)) in depth.data.iter().zip(&flying).enumerate() {
        let measured = d.is_finite() && d > 0.0 && !flying;
        let off_arm = !on_arm(i);
        ok.push(measured && off_arm);
        holes.push(!measured && off_arm);
    }
    let h = n / w.max(1);
    let sparse = (0..h)
        .step_by(4)
        .flat_map(|y| (0..w).step_by(4).map(move |x| (x, y)))
        .filter(|&(x, y)| ok[y * w + x])
        .map(|(x, y)| {
            v.camera
                .back_project(x as f64 + 0.5, y as f64 + 0.5, depth.data[y * w + x] as f64)
        })
        .collect();
    (ok, holes, sparse)
}

/// `b / 255` of every byte: a pixel's colour is asked for several times
/// per pixel, three divisions each.
const UNIT: [f32; 256] = {
    let mut unit = [0.0; 256];
    let mut b = 0;
    while b < 256 {
        unit[b] = b as f32 / 255.0;
        b += 1;
    }
    unit
};

/// One view's pixels in the table frame (no depth: NaN), with its depth
/// and colour images.
pub struct ViewFrame<'a> {
    width: usize,
    height: usize,
    points: Vec<Point3<f64>>,
    depth: &'a [f32],
    /// RGB bytes, row-major.
    rgb: Option<&'a [u8]>,
    valid: Vec<bool>,
}

impl<'a> ViewFrame<'a> {
    fn new(
        v: &'a CameraView,
        depth: &'a [f32],
        valid: Vec<bool>,
        table_from_camera: &Isometry3<f64>,
    ) -> ViewFrame<'a> {
        let c = &v.camera;
        let (w, h) = (c.width as usize, c.height as usize);
        // Per column and row, the ray's slope (one division, not one per pixel).
        let slope_x: Vec<f64> = (0..w).map(|x| (x as f64 + 0.5 - c.cx) / c.fx).collect();
        let slope_y: Vec<f64> = (0..h).map(|y| (y as f64 + 0.5 - c.cy) / c.fy).collect();
        let mut points = Vec::with_capacity(w * h);
        for (y, &slope_y) in slope_y.iter().enumerate() {
            let r = y * w;
            points.extend(slope_x.iter().enumerate().map(|(x, &slope_x)| {
                if !valid[r + x] {
                    return Point3::new(f64::NAN, f64::NAN, f64::NAN);
                }
                let z = depth[r + x] as f64;
                table_from_camera * Point3::new(slope_x * z, slope_y * z, z)
            }));
        }
        ViewFrame {
            width: w,
            height: h,
            points,
            depth,
            rgb: v.rgb.as_ref().map(|c| c.data.as_slice()),
            valid,
        }
    }

    /// Depth of pixel `i`, m.
    fn depth(&self, i: usize) -> f64 {
        self.depth[i] as f64
    }

    /// Colour of pixel `i`, each channel in [0, 1]; without a colour image
    /// every pixel is mid grey (only geometry splits).
    fn rgb(&self, i: usize) -> [f32; 3] {
        match self.rgb {
            Some(rgb) => [rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2]].map(|b| UNIT[b as usize]),
            None => [0.5; 3],
        }
    }

    /// Every other row and column's valid pixels within `band` of the
    /// plane, for the table map (a quarter is plenty for its statistics).
    fn band_pixels(&self, band: f64, out: &mut Vec<TablePixel>) {
        for r in (0..self.height).step_by(2).map(|y| y * self.width) {
            for i in (r..r + self.width).step_by(2) {
                let p = &self.points[i];
                if self.valid[i] && p.z.abs() < band {
                    out.push(TablePixel {
                        x: p.x,
                        y: p.y,
                        height: p.z,
                        chroma: chromaticity(self.rgb(i)),
                        depth: self.depth(i),
                    });
                }
            }
        }
    }
}

/// Height classes of a pixel for [`kept_pixels`].
const BELOW: u8 = 0;
const VOTE: u8 = 1;
const ABOVE: u8 = 2;
/// At the table's height (on its extent or not).
const TABLE: u8 = 3;

/// Rows of pixels one parallel task of [`kept_pixels`] judges.
const ROWS_PER_TASK: usize = 16;

/// Off the table's extent by more than this, nothing stands on it, m.
const EXTENT_MARGIN: f64 = 0.02;

/// Which valid pixels of one view stand on the table. Heights are taken
/// over the table's local height ([`TableMap`]) and σ is the D435 model
/// scaled by the noise measured on the table. A pixel is kept when it is
/// on the table's extent, lower than `max_height`, and
/// - higher than `max(min_height, noise_sigmas·σ)`, or
/// - higher than `max(vote_height, vote_sigmas·σ)` with a colour unlike
///   the table's there (colour carries what depth noise hides), or
/// - in a 3×3 neighbourhood that is mostly that high, itself of a colour
///   not quite the table's: a majority vote is a median, whose noise is far
///   lower than one pixel's, so thin objects lying flat (blades, piles)
///   are not lost; a blob of table noise has the table's colour.
fn kept_pixels(
    frame: &ViewFrame,
    map: Option<&TableMap>,
    extent: Option<&Extent>,
    opts: &SegmentOptions,
) -> Vec<bool> {
    let (w, h) = (frame.width, frame.height);
    let scale = map.map_or(1.0, |m| m.noise_scale);
    let mut class = vec![BELOW; w * h];
    let halos = opts.halo_pixels > 0 && frame.rgb.is_some();
    // Colour is asked only of the pixels whose height leaves it open.
    let distinct = |i: usize| {
        let p = &frame.points[i];
        map.map_or(1.0, |m| {
            m.colour_distance(p.x, p.y, chromaticity(frame.rgb(i)), COLOUR_FLOOR)
        })
    };
    let on_extent = |p: &Point3<f64>| extent.is_none_or(|e| e.contains(p.x, p.y));
    // Each pixel is judged alone: bands of rows in parallel, so one
    // camera (a real frame) has both cores too.
    let band = (ROWS_PER_TASK * w).max(1);
    class
        .par_chunks_mut(band)
        .enumerate()
        .for_each(|(b, classes)| {
            for (k, class) in classes.iter_mut().enumerate() {
                let i = b * band + k;
                if !frame.valid[i] {
                    continue;
                }
                let p = &frame.points[i];
                if p.z > opts.max_height {
                    continue;
                }
                let sigma = scale * depth_sigma(frame.depth(i));
                let low = opts.vote_height.max(opts.vote_sigmas * sigma);
                let height = match map.map(|m| m.height_over(p, low)) {
                    Some(None) => {
                        *class = TABLE;
                        continue;
                    }
                    Some(Some(height)) => height,
                    None => p.z,
                };
                if height <= low {
                    *class = TABLE;
                    continue;
                }
                if !on_extent(p) {
                    continue;
                }
                let sure = height > opts.min_height.max(opts.noise_sigmas * sigma);
                *class = if sure || distinct(i) > 1.0 {
                    ABOVE
                } else {
                    VOTE
                };
            }
        });
    let mut keep: Vec<bool> = class.iter().map(|&c| c == ABOVE).collect();
    if opts.vote_sigmas > 0.0 || opts.vote_height > 0.0 {
        vote(frame, &class, &mut keep, |i| {
            on_extent(&frame.points[i]) && distinct(i) >= 0.5
        });
    }
    if halos {
        // The table's brightness from pixels at its height on its extent.
        let on_table = |i: usize| class[i] == TABLE && on_extent(&frame.points[i]);
        drop_halos(frame, on_table, &mut keep, distinct, opts);
    }
    if opts.grow_colour > 0.0 {
        grow_kept(frame, &mut keep, |i| {
            let p = &frame.points[i];
            p.z <= opts.max_height
                && on_extent(p)
                && map.map_or(p.z, |m| p.z - m.height_at(p.x, p.y)) > 0.0
                && distinct(i) >= opts.grow_colour
        });
    }
    keep
}

/// Drops the kept pixels of the table's colour and brightness next to what
/// is not kept ([`halo`]); `on_table` marks the pixels on the table, whose
/// brightness is the reference.
fn drop_halos(
    frame: &ViewFrame,
    on_table: impl Fn(usize) -> bool,
    keep: &mut [bool],
    colour_distance: impl Fn(usize) -> f64,
    opts: &SegmentOptions,
) {
    let brightness = |i: usize| {
        let c = frame.rgb(i);
        (c[0] + c[1] + c[2]) as f64 / 3.0
    };
    let Some(reference) = halo::TableBrightness::of(
        (0..keep.len())
            .step_by(7)
            .filter(|&i| !keep[i] && on_table(i))
            .map(brightness),
    ) else {
        return;
    };
    let table_like = |i: usize| {
        colour_distance(i) < opts.halo_colour
            && reference.alike(brightness(i), opts.halo_sigmas, opts.halo_brightness_floor)
    };
    halo::drop_halos(
        frame.width,
        table_like,
        &frame.valid,
        keep,
        opts.halo_pixels,
    );
}

/// Keeps, by 4-neighbour growth from the kept pixels, every measured pixel
/// not kept yet that passes `joins` and is reached through such pixels:
/// hysteresis, so a thin part lying flat (a blade, an object's foot), too
/// low for the height tests, stays with what it belongs to while its
/// colour is not the table's. Growth never starts on the table itself, as
/// it needs a kept neighbour.
fn grow_kept(frame: &ViewFrame, keep: &mut [bool], joins: impl Fn(usize) -> bool) {
    let open = |keep: &[bool], j: usize| !keep[j] && frame.valid[j];
    let next = |i: usize| four_neighbours(i, frame.width, frame.height);
    // Only kept pixels on the border of the kept set can grow.
    let mut queue: Vec<usize> = (0..keep.len())
        .filter(|&i| keep[i] && next(i).any(|j| open(keep, j)))
        .collect();
    while let Some(i) = queue.pop() {
        for j in next(i) {
            if open(keep, j) && joins(j) {
                keep[j] = true;
                queue.push(j);
            }
        }
    }
}

/// Keeps the pixels not kept yet whose 3×3 neighbourhood is mostly higher
/// than the vote height (`class` [`VOTE`] or [`ABOVE`]) and that pass `also`.
fn vote(frame: &ViewFrame, class: &[u8], keep: &mut [bool], also: impl Fn(usize) -> bool + Sync) {
    let (w, h) = (frame.width, frame.height);
    let high = box_count(
        &class
            .iter()
            .map(|&c| (c == VOTE || c == ABOVE) as u8)
            .collect::<Vec<_>>(),
        w,
    );
    let measured = box_count(&frame.valid.iter().map(|&v| v as u8).collect::<Vec<_>>(), w);
    if w < 3 || h < 3 {
        return;
    }
    // Rows in parallel, each pixel judged alone.
    keep.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        if y == 0 || y == h - 1 {
            return;
        }
        for (x, keep) in row.iter_mut().enumerate().take(w - 1).skip(1) {
            let i = y * w + x;
            if !frame.valid[i] || *keep || 2 * high[i] <= measured[i] {
                continue;
            }
            *keep = also(i);
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn growth_follows_joining_pixels_from_kept_ones_and_stops_at_holes() {
        // 12 × 5 px; row 2 is a blade: pixel 0 kept (the handle), 1–5 and
        // 7–9 pass the test, 6 has no depth. Rows 0 and 4 hold a patch that
        // passes the test but touches nothing kept.
        let (w, h) = (12, 5);
        let depth = vec![0.8f32; w * h];
        let mut valid = vec![true; w * h];
        valid[2 * w + 6] = false;
        let frame = ViewFrame {
            width: w,
            height: h,
            points: vec![Point3::origin(); w * h],
            depth: &depth,
            rgb: None,
            valid,
        };
        let joins = |i: usize| {
            let (x, y) = (i % w, i / w);
            (y == 2 && (1..=9).contains(&x)) || ((y == 0 || y == 4) && x >= 10)
        };
        let mut keep = vec![false; w * h];
        keep[2 * w] = true;
        grow_kept(&frame, &mut keep, joins);
        let kept: Vec<(usize, usize)> = (0..w * h)
            .filter(|&i| keep[i])
            .map(|i| (i % w, i / w))
            .collect();
        assert_eq!(kept, (0..=5).map(|x| (x, 2)).collect::<Vec<_>>());
        // Nothing kept, nothing grows.
        let mut none = vec![false; w * h];
        grow_kept(&frame, &mut none, joins);
        assert!(none.iter().all(|&k| !k));
    }
}
