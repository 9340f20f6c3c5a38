//! The cameras' trees fused into one set of objects and parts, then
//! numbered and painted like the geometric path's.
//!
//! Every point of a camera's object is projected into each other camera;
//! where that camera measured the same depth (within `depth_tolerance` or
//! 3σ of depth noise) the point is seen there, and it votes for the object
//! at that pixel. Two cameras' objects are one when at least
//! `match_share` of the points one of them has seen by the other fall into
//! the other (and at least `min_match_points` were seen). Links are taken
//! strongest first, and never join two objects of one camera. Parts fuse
//! the same way, only inside one fused object; a part seen by one camera
//! only is a part of its own. The fused parts are regions for
//! [`masks::number`] and [`masks::paint`], so the names, marks, small
//! regions and depth-hole filling are exactly the geometric path's; a
//! depth hole inside a camera's mask then takes the mask's label.

use super::tree::{ViewTree, NONE};
use super::LearnedOptions;
use crate::perception::segment::disjoint::DisjointSets;
use crate::perception::segment::foreground::Foreground;
use crate::perception::segment::masks;
use crate::perception::segment::parts::Regions;
use crate::perception::segment::voxels::NO_VOXEL;
use crate::sensor::camera::LabelImage;
use crate::sensor::observation::Observation;
use crate::sensor::segmentation::SegmentationTable;
use std::collections::BTreeMap;

/// Votes between the elements (objects or regions) of different cameras.
#[derive(Default)]
struct Votes {
    /// (element, other element) → points of the first in the second.
    pairs: BTreeMap<(u32, u32), usize>,
    /// (element, other view) → points of the element that view sees.
    seen: BTreeMap<(u32, u16), usize>,
}

/// Global numbering of per-view elements: offset of each view.
fn offsets(counts: impl Iterator<Item = usize>) -> Vec<u32> {
    let mut acc = 0u32;
    counts
        .map(|c| {
            let o = acc;
            acc += c as u32;
            o
        })
        .collect()
}

/// The view of every element, given each view's count.
fn views_of(counts: impl Iterator<Item = usize>) -> Vec<u16> {
    let mut out = Vec::new();
    for (v, c) in counts.enumerate() {
        out.extend(std::iter::repeat_n(v as u16, c));
    }
    out
}

/// Depth tolerance at `z` m: the option, or 3σ of D435 noise if larger.
fn tolerance(z: f64, opts: &LearnedOptions) -> f64 {
    opts.depth_tolerance.max(3.0 * (0.0005 + 0.0015 * z * z))
}

/// Object and region votes of every sample seen by another camera.
fn vote(
    obs: &Observation,
    fg: &Foreground,
    trees: &[ViewTree],
    obj_off: &[u32],
    reg_off: &[u32],
    opts: &LearnedOptions,
) -> (Votes, Votes) {
    let (mut objects, mut regions) = (Votes::default(), Votes::default());
    if obs.views.len() < 2 {
        return (objects, regions);
    }
    for s in &fg.samples {
        let v = s.view as usize;
        let r = trees[v].region_at[s.pixel as usize];
        if r == NONE {
            continue;
        }
        let (gr, ga) = (
            reg_off[v] + r,
            obj_off[v] + trees[v].object_of_region[r as usize],
        );
        let p = fg.base_from_table * s.input.position;
        for (u, other) in obs.views.iter().enumerate().filter(|(u, _)| *u != v) {
            let Some(depth) = &other.depth else { continue };
            let Some((px, z)) = other.camera.project(&p) else {
                continue;
            };
            if !other.camera.contains(&px) {
                continue;
            }
            let j = px.y as usize * other.camera.width as usize + px.x as usize;
            let d = depth.data[j] as f64;
            if !(d.is_finite() && (d - z).abs() <= tolerance(z, opts)) {
                continue;
            }
            *objects.seen.entry((ga, u as u16)).or_default() += 1;
            *regions.seen.entry((gr, u as u16)).or_default() += 1;
            let b = trees[u].region_at[j];
            if b != NONE {
                let gb = obj_off[u] + trees[u].object_of_region[b as usize];
                *objects.pairs.entry((ga, gb)).or_default() += 1;
                *regions.pairs.entry((gr, reg_off[u] + b)).or_default() += 1;
            }
        }
    }
    (objects, regions)
}

/// Components of elements `0..n` (of views `view_of`) linked by `votes`
/// where `may_link` allows; one element per view in each component.
fn link(
    n: usize,
    view_of: &[u16],
    votes: &Votes,
    opts: &LearnedOptions,
    may_link: impl Fn(u32, u32) -> bool,
) -> Vec<u32> {
    let mut strength: BTreeMap<(u32, u32), f64> = BTreeMap::new();
    for (&(a, b), &count) in &votes.pairs {
        let seen = votes
            .seen
            .get(&(a, view_of[b as usize]))
            .copied()
            .unwrap_or(0);
        if seen < opts.min_match_points.max(1) || !may_link(a, b) {
            continue;
        }
        let share = count as f64 / seen as f64;
        if share >= opts.match_share {
            let key = (a.min(b), a.max(b));
            let s = strength.entry(key).or_insert(0.0);
            *s = s.max(share);
        }
    }
    let mut links: Vec<((u32, u32), f64)> = strength.into_iter().collect();
    links.sort_by(|x, y| y.1.total_cmp(&x.1).then(x.0.cmp(&y.0)));
    let mut sets = DisjointSets::new(n);
    let mut views: Vec<Vec<u16>> = view_of.iter().map(|&v| vec![v]).collect();
    for ((a, b), _) in links {
        let (ra, rb) = (sets.find(a), sets.find(b));
        if ra == rb
            || views[ra as usize]
                .iter()
                .any(|v| views[rb as usize].contains(v))
        {
            continue;
        }
        sets.union(a, b);
        let root = sets.find(a) as usize;
        let mut merged = std::mem::take(&mut views[ra as usize]);
        merged.append(&mut views[rb as usize]);
        views[root] = merged;
    }
    sets.components().0
}

/// The label image of every view and the label table.
pub fn fuse(
    obs: &Observation,
    fg: &Foreground,
    trees: &[ViewTree],
    opts: &LearnedOptions,
    min_part_pixels: usize,
    fill_passes: usize,
) -> (Vec<LabelImage>, SegmentationTable) {
    let obj_off = offsets(trees.iter().map(|t| t.objects));
    let reg_off = offsets(trees.iter().map(|t| t.object_of_region.len()));
    let objects: usize = trees.iter().map(|t| t.objects).sum();
    let regions: usize = trees.iter().map(|t| t.object_of_region.len()).sum();
    let object_view = views_of(trees.iter().map(|t| t.objects));
    let region_view = views_of(trees.iter().map(|t| t.object_of_region.len()));
    let object_of_global: Vec<u32> = trees
        .iter()
        .enumerate()
        .flat_map(|(v, t)| {
            let first = obj_off[v];
            t.object_of_region.iter().map(move |&o| first + o)
        })
        .collect();
    let (object_votes, region_votes) = vote(obs, fg, trees, &obj_off, &reg_off, opts);
    let fused_object = link(objects, &object_view, &object_votes, opts, |_, _| true);
    let same_object = |a: u32, b: u32| {
        fused_object[object_of_global[a as usize] as usize]
            == fused_object[object_of_global[b as usize] as usize]
    };
    let fused_region = link(regions, &region_view, &region_votes, opts, same_object);
    let fused_regions = fused_region
        .iter()
        .map(|&r| r as usize + 1)
        .max()
        .unwrap_or(0);
    let mut object_of_region = vec![0u32; fused_regions];
    for (g, &fr) in fused_region.iter().enumerate() {
        object_of_region[fr as usize] = fused_object[object_of_global[g] as usize];
    }
    let regions_table = Regions {
        of_voxel: (0..fused_regions as u32).collect(),
        object_of_region,
    };
    let voxel_of: Vec<u32> = fg
        .samples
        .iter()
        .map(|s| {
            let v = s.view as usize;
            match trees[v].region_at[s.pixel as usize] {
                NONE => NO_VOXEL,
                r => fused_region[(reg_off[v] + r) as usize],
            }
        })
        .collect();
    let (label_of_region, table) = masks::number(
        &fg.samples,
        &voxel_of,
        &regions_table,
        obs.views.len(),
        min_part_pixels,
    );
    let sizes: Vec<(u32, u32)> = obs
        .views
        .iter()
        .map(|v| (v.camera.width, v.camera.height))
        .collect();
    let mut images = masks::paint(
        &fg.samples,
        &voxel_of,
        &regions_table,
        &label_of_region,
        &sizes,
        &fg.holes,
        fill_passes,
    );
    // A depth hole inside a mask is the mask's: the image shows it whole.
    for (v, img) in images.iter_mut().enumerate() {
        let Some(holes) = fg.holes.get(v) else {
            continue;
        };
        for (i, px) in img.data.iter_mut().enumerate() {
            let r = trees[v].region_at.get(i).copied().unwrap_or(NONE);
            if *px == 0 && r != NONE && holes.get(i).copied().unwrap_or(false) {
                *px = label_of_region[fused_region[(reg_off[v] + r) as usize] as usize];
            }
        }
    }
    (images, table)
}
