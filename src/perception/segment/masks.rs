//! From voxel regions back to images: label images per camera and the
//! label table, numbered the Set-of-Mark way.
//!
//! Every kept pixel takes its voxel's part label. Objects are ordered by
//! mask area in the first camera, then by total area (largest first), and
//! named `object1`, `object2`, …; the parts of each object likewise by total
//! area, `part1`, `part2`, …. A region too small to be a mask on its own
//! (under `min_part_pixels` in its best camera, the perception threshold)
//! keeps the object's own label instead of becoming a part. Pixels without
//! depth (edge dropout) take the label of the majority of their
//! neighbours, so masks are not frayed where the sensor lost the border.

use super::foreground::{Foreground, Sample};
use super::parts::{Regions, NO_PART};
use super::voxels::NO_VOXEL;
use crate::sensor::camera::LabelImage;
use crate::sensor::segmentation::{ObjectLabel, PartLabel, SegmentationTable, FORMAT};
use rayon::prelude::*;

/// Pixel counts of one region per view.
fn region_areas(
    samples: &[Sample],
    voxel_of: &[u32],
    regions: &Regions,
    views: usize,
) -> Vec<Vec<usize>> {
    let mut area = vec![vec![0usize; views]; regions.object_of_region.len()];
    for (s, &vx) in samples.iter().zip(voxel_of) {
        if vx == NO_VOXEL {
            continue;
        }
        let r = regions.of_voxel[vx as usize];
        if r != NO_PART {
            area[r as usize][s.view as usize] += 1;
        }
    }
    area
}

/// The label of every region (0: none) and the table naming them.
pub fn number(
    samples: &[Sample],
    voxel_of: &[u32],
    regions: &Regions,
    views: usize,
    min_part_pixels: usize,
) -> (Vec<u16>, SegmentationTable) {
    let area = region_areas(samples, voxel_of, regions, views);
    let objects = regions
        .object_of_region
        .iter()
        .map(|&o| o as usize + 1)
        .max()
        .unwrap_or(0);
    let mut object_area = vec![(0usize, 0usize); objects];
    for (r, &o) in regions.object_of_region.iter().enumerate() {
        let first = area[r].first().copied().unwrap_or(0);
        let total: usize = area[r].iter().sum();
        object_area[o as usize].0 += first;
        object_area[o as usize].1 += total;
    }
    let mut object_order: Vec<usize> = (0..objects).filter(|&o| object_area[o].1 > 0).collect();
    object_order.sort_by_key(|&o| (std::cmp::Reverse(object_area[o]), o));
    let mut label_of_region = vec![0u16; regions.object_of_region.len()];
    let mut table = SegmentationTable {
        format: Some(FORMAT.into()),
        objects: Vec::new(),
    };
    let mut next = 1u16;
    for (k, &o) in object_order.iter().enumerate() {
        let mut mine: Vec<usize> = (0..regions.object_of_region.len())
            .filter(|&r| regions.object_of_region[r] as usize == o)
            .collect();
        mine.sort_by_key(|&r| (std::cmp::Reverse(area[r].iter().sum::<usize>()), r));
        let mut entry = ObjectLabel {
            name: format!("object{}", k + 1),
            label: None,
            parts: Vec::new(),
        };
        for r in mine {
            // Label ids are u16; a scene with that many masks is noise.
            if next == u16::MAX {
                break;
            }
            let best = area[r].iter().copied().max().unwrap_or(0);
            if best == 0 {
                continue;
            }
            if best >= min_part_pixels {
                entry.parts.push(PartLabel {
                    name: format!("part{}", entry.parts.len() + 1),
                    label: next,
                });
                label_of_region[r] = next;
                next += 1;
            } else {
                let body = *entry.label.get_or_insert_with(|| {
                    next += 1;
                    next - 1
                });
                label_of_region[r] = body;
            }
        }
        table.objects.push(entry);
    }
    (label_of_region, table)
}

/// One label image per view: kept pixels by region, then depth holes
/// filled from their neighbours in `fill_passes` passes.
pub fn paint(
    samples: &[Sample],
    voxel_of: &[u32],
    regions: &Regions,
    label_of_region: &[u16],
    sizes: &[(u32, u32)],
    holes: &[Vec<bool>],
    fill_passes: usize,
) -> Vec<LabelImage> {
    let mut images: Vec<LabelImage> = sizes.iter().map(|&(w, h)| LabelImage::new(w, h)).collect();
    for (s, &vx) in samples.iter().zip(voxel_of) {
        if vx == NO_VOXEL {
            continue;
        }
        let r = regions.of_voxel[vx as usize];
        if r != NO_PART {
            images[s.view as usize].data[s.pixel as usize] = label_of_region[r as usize];
        }
    }
    // Each image fills its own holes: one thread each.
    images.par_iter_mut().zip(holes).for_each(|(img, hole)| {
        for _ in 0..fill_passes {
            fill_holes(img, hole);
        }
    });
    images
}

/// One pass: an unlabelled hole pixel takes the most common label of its
/// 8 neighbours if labelled neighbours outnumber measured unlabelled ones.
fn fill_holes(img: &mut LabelImage, hole: &[bool]) {
    let (w, h) = (img.width as i64, img.height as i64);
    let before = img.data.clone();
    // Labelled pixels per 3×3 neighbourhood: a hole with none stays a
    // hole, and most holes lie on the table, far from every mask.
    let labelled_near = super::neighbourhood::box_count(
        &before.iter().map(|&l| (l != 0) as u8).collect::<Vec<_>>(),
        w as usize,
    );
    for y in 0..h {
        let inner_row = y > 0 && y < h - 1;
        for x in 0..w {
            let i = (y * w + x) as usize;
            if !hole[i] || before[i] != 0 {
                continue;
            }
            if inner_row && x > 0 && x < w - 1 && labelled_near[i] == 0 {
                continue;
            }
            let mut votes: [(u16, u8); 8] = [(0, 0); 8];
            let (mut labelled, mut background) = (0, 0);
            for (dx, dy) in [
                (-1, -1),
                (0, -1),
                (1, -1),
                (-1, 0),
                (1, 0),
                (-1, 1),
                (0, 1),
                (1, 1),
            ] {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx >= w || ny >= h {
                    continue;
                }
                let j = (ny * w + nx) as usize;
                match before[j] {
                    0 if !hole[j] => background += 1,
                    0 => {}
                    l => {
                        labelled += 1;
                        if let Some(v) = votes.iter_mut().find(|v| v.0 == l || v.1 == 0) {
                            *v = (l, v.1 + 1);
                        }
                    }
                }
            }
            if labelled > background {
                if let Some(best) = votes
                    .iter()
                    .filter(|v| v.1 > 0)
                    .max_by_key(|v| (v.1, std::cmp::Reverse(v.0)))
                {
                    img.data[i] = best.0;
                }
            }
        }
    }
}

/// [`number`] then [`paint`]: the label image of every view (sized from
/// `views`) and the label table, from each kept pixel's voxel.
pub fn label_images(
    fg: &Foreground,
    voxel_of: &[u32],
    regions: &Regions,
    views: &[crate::sensor::observation::CameraView],
    min_part_pixels: usize,
    fill_passes: usize,
) -> (Vec<LabelImage>, SegmentationTable) {
    let (label_of_region, table) =
        number(&fg.samples, voxel_of, regions, views.len(), min_part_pixels);
    let sizes: Vec<(u32, u32)> = views
        .iter()
        .map(|v| (v.camera.width, v.camera.height))
        .collect();
    let images = paint(
        &fg.samples,
        voxel_of,
        regions,
        &label_of_region,
        &sizes,
        &fg.holes,
        fill_passes,
    );
    (images, table)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hole_inside_a_mask_is_filled_and_one_on_the_table_is_not() {
        let mut img = LabelImage::new(5, 3);
        let mut hole = vec![false; 15];
        for x in 0..3 {
            for y in 0..3 {
                img.data[y * 5 + x] = 4;
            }
        }
        img.data[5 + 1] = 0;
        hole[5 + 1] = true;
        hole[5 + 4] = true;
        fill_holes(&mut img, &hole);
        assert_eq!(img.data[6], 4);
        assert_eq!(img.data[9], 0);
    }

    /// The plain pass: every hole asks its neighbours.
    fn fill_holes_direct(img: &mut LabelImage, hole: &[bool]) {
        let (w, h) = (img.width as i64, img.height as i64);
        let before = img.data.clone();
        for i in 0..(w * h) as usize {
            if !hole[i] || before[i] != 0 {
                continue;
            }
            let (x, y) = (i as i64 % w, i as i64 / w);
            let mut votes: Vec<(u16, u8)> = Vec::new();
            let (mut labelled, mut background) = (0, 0);
            for (dx, dy) in [
                (-1, -1),
                (0, -1),
                (1, -1),
                (-1, 0),
                (1, 0),
                (-1, 1),
                (0, 1),
                (1, 1),
            ] {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx >= w || ny >= h {
                    continue;
                }
                let j = (ny * w + nx) as usize;
                match before[j] {
                    0 if !hole[j] => background += 1,
                    0 => {}
                    l => {
                        labelled += 1;
                        match votes.iter_mut().find(|v| v.0 == l) {
                            Some(v) => v.1 += 1,
                            None => votes.push((l, 1)),
                        }
                    }
                }
            }
            if labelled > background {
                if let Some(best) = votes.iter().max_by_key(|v| (v.1, std::cmp::Reverse(v.0))) {
                    img.data[i] = best.0;
                }
            }
        }
    }

    #[test]
    fn filling_skips_only_holes_without_a_labelled_neighbour() {
        let mut rng = crate::perception::rng::Rng::new(9);
        for (w, h) in [(40u32, 30u32), (1, 7), (2, 2), (3, 3)] {
            let n = (w * h) as usize;
            let mut img = LabelImage::new(w, h);
            for (k, l) in img.data.iter_mut().enumerate() {
                // Blocks of labels, with background between them.
                let (x, y) = (k % w as usize, k / w as usize);
                if (x / 6 + y / 5) % 3 == 0 {
                    *l = 1 + ((x / 6) % 3) as u16;
                }
            }
            let hole: Vec<bool> = (0..n).map(|_| rng.range(0.0, 1.0) < 0.3).collect();
            for (k, l) in img.data.iter_mut().enumerate() {
                if hole[k] {
                    *l = 0;
                }
            }
            let mut direct = img.clone();
            for _ in 0..3 {
                fill_holes(&mut img, &hole);
                fill_holes_direct(&mut direct, &hole);
                assert_eq!(img.data, direct.data, "{w}×{h}");
            }
        }
    }
}
