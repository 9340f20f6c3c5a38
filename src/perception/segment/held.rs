//! Objects held inside others: a can standing in a bowl.
//!
//! A can in a bowl touches the bowl's inside, and its print often breaks it
//! into fragments, which join whatever large cluster they touch. It is told
//! from a print patch by where it stands: inside the bowl's footprint, lower
//! than the bowl's rim, above the bowl's lowest voxel, ringed by the bowl's
//! wall at its own heights, and mostly away from that wall (a patch lies on
//! its object's surface, with the object only beside it; a can stands in
//! the open middle of its bowl). Such a cluster neither attaches to the
//! bowl nor bridges a gap to it.

use super::disjoint::DisjointSets;
use super::joins::{fragment_groups, Extent};
use super::voxels::VoxelGrid;
use std::collections::HashMap;

/// Horizontal distance from the bowl's surface, at the same height, that
/// makes a voxel stand in the open, m.
const OPEN_DISTANCE: f64 = 0.01;

/// Height band of "the same height", m.
const SAME_HEIGHT: f64 = 0.005;

/// Depth under the rim a held object's foot must reach, m.
const UNDER_RIM: f64 = 0.03;

/// Share of a held cluster's voxels that must stand in the open.
const OPEN_SHARE: f64 = 0.4;

/// Of the eight 45° sectors around a held object, how many the outer
/// object's wall must fill at the held object's heights. A bowl's wall rings
/// a can in it; a print patch on a box's face has the box only beside it,
/// in the face's plane and along one side face.
const SURROUND_SECTORS: usize = 6;

/// Where a cluster's voxels lie: its footprint on the table and its height.
#[derive(Clone, Debug)]
struct Footprint {
    centre: [f64; 2],
    /// 90th percentile of the voxels' horizontal distance from `centre`.
    radius: f64,
    lowest: f64,
    highest: f64,
}

impl Footprint {
    fn of(grid: &VoxelGrid, members: &[usize]) -> Footprint {
        let n = members.len().max(1) as f64;
        let (mut sx, mut sy) = (0.0, 0.0);
        let (mut lowest, mut highest) = (f64::INFINITY, f64::NEG_INFINITY);
        for &v in members {
            let c = grid.voxels[v].centroid;
            sx += c.x;
            sy += c.y;
            lowest = lowest.min(c.z);
            highest = highest.max(c.z);
        }
        let centre = [sx / n, sy / n];
        let mut distances: Vec<f64> = members
            .iter()
            .map(|&v| {
                let c = grid.voxels[v].centroid;
                (c.x - centre[0]).hypot(c.y - centre[1])
            })
            .collect();
        let k = (distances.len() * 9 / 10).min(distances.len().saturating_sub(1));
        let radius = if distances.is_empty() {
            0.0
        } else {
            *distances.select_nth_unstable_by(k, |a, b| a.total_cmp(b)).1
        };
        Footprint {
            centre,
            radius,
            lowest,
            highest,
        }
    }
}

/// The voxels of `outer`, bucketed in cells `OPEN_DISTANCE` wide and
/// `SAME_HEIGHT` high, to ask what lies near a point at its height.
struct Cells(HashMap<[i32; 3], Vec<usize>>);

impl Cells {
    fn key(p: &nalgebra::Point3<f64>) -> [i32; 3] {
        [
            (p.x / OPEN_DISTANCE).floor() as i32,
            (p.y / OPEN_DISTANCE).floor() as i32,
            (p.z / SAME_HEIGHT).floor() as i32,
        ]
    }

    fn new(grid: &VoxelGrid, members: &[usize]) -> Cells {
        let mut cells: HashMap<[i32; 3], Vec<usize>> = HashMap::new();
        for &v in members {
            cells
                .entry(Self::key(&grid.voxels[v].centroid))
                .or_default()
                .push(v);
        }
        Cells(cells)
    }

    /// True when a voxel lies within `OPEN_DISTANCE` horizontally and
    /// `SAME_HEIGHT` vertically of `p`.
    fn near(&self, grid: &VoxelGrid, p: &nalgebra::Point3<f64>) -> bool {
        let k = Self::key(p);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(list) = self.0.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) else {
                        continue;
                    };
                    if list.iter().any(|&v| {
                        let c = grid.voxels[v].centroid;
                        (c.x - p.x).hypot(c.y - p.y) < OPEN_DISTANCE
                            && (c.z - p.z).abs() < SAME_HEIGHT
                    }) {
                        return true;
                    }
                }
            }
        }
        false
    }
}

/// True when the cluster of voxels `inner` stands held inside the cluster
/// `outer`: its footprint lies within the outer one's, its foot is lower
/// than the outer rim by `UNDER_RIM` and higher than the outer cluster's
/// lowest voxel, the outer one rings it ([`surrounds`]), and most of its
/// voxels stand in the open, away from the outer surface at their own
/// height.
fn held_inside(grid: &VoxelGrid, inner: &[usize], outer: &[usize]) -> bool {
    if inner.is_empty() || outer.is_empty() {
        return false;
    }
    let (i, o) = (Footprint::of(grid, inner), Footprint::of(grid, outer));
    let offset = (i.centre[0] - o.centre[0]).hypot(i.centre[1] - o.centre[1]);
    if offset + i.radius > o.radius || i.lowest > o.highest - UNDER_RIM || i.lowest <= o.lowest {
        return false;
    }
    if !surrounds(grid, &i, outer) {
        return false;
    }
    let cells = Cells::new(grid, outer);
    let open = inner
        .iter()
        .filter(|&&v| !cells.near(grid, &grid.voxels[v].centroid))
        .count();
    open as f64 >= OPEN_SHARE * inner.len() as f64
}

/// True when the voxels `outer` ring the footprint `inner`: at its heights
/// and beyond its radius (by `OPEN_DISTANCE`), they fill at least
/// `SURROUND_SECTORS` of the eight sectors around its centre.
fn surrounds(grid: &VoxelGrid, inner: &Footprint, outer: &[usize]) -> bool {
    let mut filled = [false; 8];
    for &v in outer {
        let c = grid.voxels[v].centroid;
        let (dx, dy) = (c.x - inner.centre[0], c.y - inner.centre[1]);
        if c.z >= inner.lowest
            && c.z <= inner.highest
            && dx.hypot(dy) > inner.radius + OPEN_DISTANCE
        {
            let turn = dy.atan2(dx).rem_euclid(std::f64::consts::TAU);
            filled[((turn / std::f64::consts::FRAC_PI_4) as usize).min(7)] = true;
        }
    }
    filled.iter().filter(|&&f| f).count() >= SURROUND_SECTORS
}

/// The voxels of each cluster root of `joined` (`piece` per voxel).
fn cluster_voxels(piece: &[u32], joined: &mut DisjointSets) -> HashMap<u32, Vec<usize>> {
    let mut out: HashMap<u32, Vec<usize>> = HashMap::new();
    for (v, &p) in piece.iter().enumerate() {
        out.entry(joined.find(p)).or_default().push(v);
    }
    out
}

/// Takes out of `links` (fragment piece, large piece, contacts) the links
/// of each cluster of fragments that is itself as large as a fragment limit
/// and stands held inside the large cluster it touches ([`held_inside`]),
/// and returns those pairs as (a fragment piece, a large piece): the gap
/// pass must not join their clusters either. `pieces` holds each piece's
/// extent.
pub(super) fn hold_apart(
    grid: &VoxelGrid,
    piece: &[u32],
    pieces: &[Extent],
    joined: &mut DisjointSets,
    fragment_voxels: usize,
    links: &mut Vec<(u32, u32, usize)>,
) -> Vec<(u32, u32)> {
    let group_voxels = fragment_groups(joined, pieces, fragment_voxels);
    let mut group_of = |f: u32| group_voxels.get(&joined.find(f)).copied().unwrap_or(0);
    let large_groups = links
        .iter()
        .any(|&(f, _, _)| group_of(f) >= fragment_voxels);
    if !large_groups {
        return Vec::new();
    }
    let voxels_of = cluster_voxels(piece, joined);
    let mut held: HashMap<(u32, u32), (bool, u32, u32)> = HashMap::new();
    links.retain(|&(fragment, large, _)| {
        let key = (joined.find(fragment), joined.find(large));
        let entry = held.entry(key).or_insert_with(|| {
            let is_held = group_voxels.get(&key.0).copied().unwrap_or(0) >= fragment_voxels
                && match (voxels_of.get(&key.0), voxels_of.get(&key.1)) {
                    (Some(inner), Some(outer)) => held_inside(grid, inner, outer),
                    _ => false,
                };
            (is_held, fragment, large)
        });
        !entry.0
    });
    let mut pairs: Vec<(u32, u32)> = held
        .into_values()
        .filter(|e| e.0)
        .map(|e| (e.1, e.2))
        .collect();
    pairs.sort_unstable();
    pairs
}

#[cfg(test)]
mod tests {
    use super::super::test_surfaces::{box_front_with_print, can_in_bowl};
    use super::super::voxels::VoxelInput;
    use super::*;

    /// The voxels of `pts[..split]` and of `pts[split..]` under the
    /// default grid.
    fn two_sets(pts: &[VoxelInput], split: usize) -> (VoxelGrid, Vec<usize>, Vec<usize>) {
        let opts = super::super::SegmentOptions::default();
        let (grid, of_input) =
            VoxelGrid::build(pts, opts.voxel, opts.min_voxel_points, opts.colour_limit());
        let set = |r: std::ops::Range<usize>| {
            let mut v: Vec<usize> = of_input[r]
                .iter()
                .filter(|&&x| x != super::super::voxels::NO_VOXEL)
                .map(|&x| x as usize)
                .collect();
            v.sort_unstable();
            v.dedup();
            v
        };
        let (a, b) = (set(0..split), set(split..pts.len()));
        let b: Vec<usize> = b
            .into_iter()
            .filter(|x| a.binary_search(x).is_err())
            .collect();
        (grid, a, b)
    }

    #[test]
    fn a_can_in_the_middle_of_a_bowl_is_held_by_it() {
        let (pts, can) = can_in_bowl();
        let (grid, bowl, can) = two_sets(&pts, can);
        assert!(held_inside(&grid, &can, &bowl));
        assert!(!held_inside(&grid, &bowl, &can));
    }

    #[test]
    fn a_print_patch_on_a_wide_box_face_is_not_held_by_its_box() {
        let (pts, is_patch) = box_front_with_print();
        let (patch, rest): (Vec<VoxelInput>, Vec<VoxelInput>) =
            pts.iter().partition(|p| is_patch(&p.position));
        let split = rest.len();
        let all: Vec<VoxelInput> = rest.into_iter().chain(patch).collect();
        let (grid, card, patch) = two_sets(&all, split);
        assert!(!held_inside(&grid, &patch, &card));
        // The box's face lies beside the patch, not around it.
        let footprint = Footprint::of(&grid, &patch);
        assert!(!surrounds(&grid, &footprint, &card));
    }
}
