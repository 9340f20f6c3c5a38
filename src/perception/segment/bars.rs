//! Bars cut into pieces: the pieces of one rod joined back into one part.
//!
//! Region growing links a rod's curved voxels with a bounded normal turn
//! and brightness change, so a bar of small radius (a drawer's handle) can
//! fall apart along its own axis: its lit top and its shaded front become
//! two strips lying side by side; blob-shaped depth error cuts it across
//! as well. Two touching regions of one object and one chromaticity are
//! one bar when together they are still a thin limb (elongated, aspect
//! above `thin_aspect`, and no wider than the disc of the thin-limb rule,
//! 2 · `thin_radius`) and either
//! - each is that narrow and they share a brightness too (pieces end to
//!   end; a lit and a shaded half of a rod stay two parts), or
//! - both are elongated, their axes parallel (within `bar_angle`) and they
//!   lie side by side (each covers at least `bar_overlap` of the shorter
//!   one's length along the axis); brightness is not compared, as shading
//!   changes it.
//!
//! A limb next to a face stays apart: together they are too wide.

use super::disjoint::DisjointSets;
use super::objects::{region_members, NO_OBJECT};
use super::voxels::{rgb_difference, VoxelGrid};
use super::SegmentOptions;
use crate::perception::plane::principal_axes;
use nalgebra::{Point3, Vector3};
use std::collections::BTreeMap;

/// The shape of a set of voxels: centroid, main axis, spreads (m, largest
/// first) and mean colour.
struct Shape {
    centroid: Point3<f64>,
    axis: Vector3<f64>,
    sigma: [f64; 3],
    rgb: [f64; 3],
}

fn shape(grid: &VoxelGrid, members: &[usize]) -> Option<Shape> {
    let points: Vec<Point3<f64>> = members.iter().map(|&a| grid.voxels[a].centroid).collect();
    let idx: Vec<usize> = (0..points.len()).collect();
    let (centroid, e) = principal_axes(&points, &idx)?;
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| e.eigenvalues[j].total_cmp(&e.eigenvalues[i]));
    let mut rgb = [0.0; 3];
    for &a in members {
        for (acc, c) in rgb.iter_mut().zip(grid.voxels[a].rgb) {
            *acc += c / members.len() as f64;
        }
    }
    Some(Shape {
        centroid,
        axis: e.eigenvectors.column(order[0]).into_owned(),
        sigma: order.map(|k| e.eigenvalues[k].max(0.0).sqrt()),
        rgb,
    })
}

/// Length over width of the footprint, as the thin-limb rule measures it.
fn aspect(s: &Shape) -> f64 {
    s.sigma[0] / s.sigma[1].max(1e-9)
}

/// The interval `members` cover along `axis` through `origin`, m.
fn span(
    grid: &VoxelGrid,
    members: &[usize],
    origin: &Point3<f64>,
    axis: &Vector3<f64>,
) -> (f64, f64) {
    members
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &a| {
            let t = (grid.voxels[a].centroid - origin).dot(axis);
            (lo.min(t), hi.max(t))
        })
}

/// Width across the main axis: a uniform strip of width w spreads w / √12.
fn width(s: &Shape) -> f64 {
    s.sigma[1] * 12f64.sqrt()
}

/// True when the regions `a` and `b` (voxel lists) are two pieces of one
/// bar: strips side by side, or pieces end to end of one brightness.
fn one_bar(grid: &VoxelGrid, a: &[usize], b: &[usize], opts: &SegmentOptions) -> bool {
    let (Some(sa), Some(sb)) = (shape(grid, a), shape(grid, b)) else {
        return false;
    };
    let (chroma, brightness) = rgb_difference(&sa.rgb, &sb.rgb);
    let both: Vec<usize> = a.iter().chain(b).copied().collect();
    let narrow = |s: &Shape| width(s) <= 2.0 * opts.thin_radius;
    let limb = shape(grid, &both).is_some_and(|s| aspect(&s) > opts.thin_aspect && narrow(&s));
    if chroma > opts.part_chroma || !limb {
        return false;
    }
    // End to end: depth noise cuts a rod across as well; a lit and a
    // shaded half differ in brightness and stay apart.
    if brightness <= opts.part_brightness && narrow(&sa) && narrow(&sb) {
        return true;
    }
    // Side by side, brightness not compared: shading darkens the strip
    // facing away from the light, the material's chromaticity stays.
    if aspect(&sa) <= opts.thin_aspect
        || aspect(&sb) <= opts.thin_aspect
        || sa.axis.dot(&sb.axis).abs() < opts.bar_angle.cos()
    {
        return false;
    }
    let (ia, ib) = (
        span(grid, a, &sa.centroid, &sa.axis),
        span(grid, b, &sa.centroid, &sa.axis),
    );
    let overlap = ia.1.min(ib.1) - ia.0.max(ib.0);
    let shorter = (ia.1 - ia.0).min(ib.1 - ib.0);
    shorter > 0.0 && overlap >= opts.bar_overlap * shorter
}

/// Joins the lengthwise strips of bars among the regions of `region` (ids
/// below `count`), most voxel contacts first; a joined bar can take a third
/// strip only if the three are still one bar.
pub fn merge_bars(
    grid: &VoxelGrid,
    object_of: &[u32],
    region: &mut [u32],
    count: usize,
    opts: &SegmentOptions,
) {
    let mut members = region_members(object_of, region, count);
    let big = |r: u32, members: &[Vec<usize>]| {
        members[r as usize].len() >= opts.min_part_voxels(grid.size)
    };
    let mut contacts: BTreeMap<(u32, u32), usize> = BTreeMap::new();
    for a in (0..region.len()).filter(|&a| object_of[a] != NO_OBJECT) {
        for &b in grid.neighbours(a) {
            let (ra, rb) = (region[a], region[b as usize]);
            if ra < rb && object_of[b as usize] == object_of[a] {
                *contacts.entry((ra, rb)).or_default() += 1;
            }
        }
    }
    let mut pairs: Vec<((u32, u32), usize)> = contacts
        .into_iter()
        .filter(|((p, q), _)| big(*p, &members) && big(*q, &members))
        .collect();
    pairs.sort_by_key(|&((p, q), c)| (std::cmp::Reverse(c), p, q));
    let mut sets = DisjointSets::new(count);
    for ((p, q), _) in pairs {
        let (rp, rq) = (sets.find(p), sets.find(q));
        if rp == rq || !one_bar(grid, &members[rp as usize], &members[rq as usize], opts) {
            continue;
        }
        sets.union(rp, rq);
        let root = sets.find(rp);
        let other = if root == rp { rq } else { rp };
        let moved = std::mem::take(&mut members[other as usize]);
        members[root as usize].extend(moved);
    }
    for r in region.iter_mut() {
        if (*r as usize) < count {
            *r = sets.find(*r);
        }
    }
}
