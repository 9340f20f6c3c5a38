//! Over-split parts joined again where their boundary is no real edge.
//!
//! Region growing judges one pair of neighbouring voxels at a time, so
//! blob-shaped depth error (a real camera's, 5–20 px across) tilts single
//! normals past `smooth_angle` and cuts a smooth face into pieces. Here a
//! boundary is judged as a whole, on normals that do not straddle it:
//!
//! - each voxel on a boundary gets a *one-sided* normal, fitted to the
//!   voxels of its own region within `boundary_support` (a crease is not
//!   blurred, as the grid's normals blur it over their 3×3×3 fit, and the
//!   larger support averages the noise down);
//! - two touching regions of one object are one part when the median turn
//!   of those normals across their contacts is under `boundary_angle`, the
//!   median step off the tangent planes is under `step_offset` or
//!   `boundary_noise_sigmas` times the local fit residual, if larger, under
//!   half the contacts fold in concavely by more than `concave_angle`, and
//!   the voxels along each side agree in colour (`part_chroma`,
//!   `part_brightness`), averaged so colour noise cannot cut either;
//! - the colour test is waived when one of the two holds less surface than
//!   `texture_area` and at most half the other's: a patch of print
//!   or texture on a smooth face (a can's label) is no part of its own,
//!   unless it is a line one voxel wide (a thin rod of another colour);
//! - a line one voxel wide whose support spans no plane (a sliver along a
//!   crease, its normals blurred half-way round) may turn by 1.5 times
//!   `boundary_angle` and is not tested for a step.
//!
//! The weakest boundaries go first, each region joins at most once per
//! pass, and the normals are fitted again before the next pass, so a
//! sliver along a crease cannot chain the faces on either side. Joins
//! within one colour run to the end first, and print patches are judged
//! after, by their whole size rather than the pieces noise cut them into.

use super::disjoint::DisjointSets;
use super::objects::NO_OBJECT;
use super::voxels::{is_concave, rgb_difference, BuildKeyHasher, Voxel, VoxelGrid};
use super::SegmentOptions;
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use rayon::prelude::*;
use std::collections::HashMap;

/// Passes of merging; each re-fits the normals along the new boundaries.
const PASSES: usize = 6;
/// A one-sided fit needs this many voxels; fewer keep the grid's normal.
const MIN_SUPPORT: usize = 5;
/// A patch of texture is at most this share of the face it lies on
/// (inverse): two halves of a rod, lit and shaded, are no print.
const TEXTURE_SHARE: usize = 2;
/// A sliver one voxel wide may turn this many times `boundary_angle`
/// against a face: a crease's blur splits its turn in two.
const SLIVER_TURN: f64 = 1.5;

/// A voxel's normal fitted on its own side of a boundary.
#[derive(Clone, Copy)]
struct Side {
    normal: Vector3<f64>,
    /// RMS distance of the support's voxels from the fitted plane, m.
    residual: f64,
    /// False when the support spans no plane and the grid's normal stands in.
    fitted: bool,
}

/// The support of voxel `a` into `out`: voxels of its region within
/// `rings` steps (`seen` marks visits with `stamp`).
fn support(
    grid: &VoxelGrid,
    region: &[u32],
    (a, rings): (usize, usize),
    (seen, stamp): (&mut [u32], u32),
    out: &mut Vec<usize>,
) {
    out.clear();
    out.push(a);
    seen[a] = stamp;
    let mut start = 0;
    for _ in 0..rings {
        let end = out.len();
        for k in start..end {
            for &b in grid.neighbours(out[k]) {
                let b = b as usize;
                if seen[b] != stamp && region[b] == region[a] {
                    seen[b] = stamp;
                    out.push(b);
                }
            }
        }
        start = end;
    }
}

/// The plane through `members`, its normal turned like voxel `a`'s; the
/// grid's own normal when the support is too small or a line (a rim one
/// voxel wide spans no plane).
fn one_sided(grid: &VoxelGrid, a: usize, members: &[usize]) -> Side {
    let own = Side {
        normal: grid.voxels[a].normal,
        residual: 0.0,
        fitted: false,
    };
    if members.len() < MIN_SUPPORT {
        return own;
    }
    let (mut sum, mut outer) = (Vector3::zeros(), Matrix3::zeros());
    for &b in members {
        let c = grid.voxels[b].centroid.coords - grid.voxels[a].centroid.coords;
        sum += c;
        outer += c * c.transpose();
    }
    let n = members.len() as f64;
    let mean = sum / n;
    let e = SymmetricEigen::new(outer / n - mean * mean.transpose());
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| e.eigenvalues[i].total_cmp(&e.eigenvalues[j]));
    let (low, mid) = (
        e.eigenvalues[order[0]].max(0.0),
        e.eigenvalues[order[1]].max(0.0),
    );
    // Across a line the spread is no wider than the noise along it.
    if mid < 4.0 * low || mid.sqrt() < 0.25 * grid.size {
        return own;
    }
    let mut normal: Vector3<f64> = e.eigenvectors.column(order[0]).into_owned();
    if normal.dot(&grid.voxels[a].normal) < 0.0 {
        normal = -normal;
    }
    Side {
        normal,
        residual: low.sqrt(),
        fitted: true,
    }
}

/// The middle value by `total_cmp` (which orders every bit pattern, so the
/// element found is the sorted one's bit for bit).
fn median(values: &mut [f64]) -> f64 {
    let middle = values.len() / 2;
    *values.select_nth_unstable_by(middle, f64::total_cmp).1
}

/// How strong the boundary of contacts `pairs` is: `None` when it is a
/// real edge (crease, step, concave fold, or a colour change unless
/// `texture`), else the median normal turn (rad) to order the merges by.
fn weak_boundary(
    grid: &VoxelGrid,
    sides: &[Option<Side>],
    pairs: &[(usize, usize)],
    texture: bool,
    opts: &SegmentOptions,
) -> Option<f64> {
    let v = &grid.voxels;
    let (mut turns, mut steps, mut residuals) = (Vec::new(), Vec::new(), Vec::new());
    let (mut concave, mut lines) = (0, [0, 0]);
    for &(a, b) in pairs {
        let (Some(sa), Some(sb)) = (sides[a], sides[b]) else {
            continue;
        };
        let turn = sa.normal.dot(&sb.normal).clamp(-1.0, 1.0).acos();
        lines[0] += !sa.fitted as usize;
        lines[1] += !sb.fitted as usize;
        let d = v[b].centroid - v[a].centroid;
        steps.push(sa.normal.dot(&d).abs().max(sb.normal.dot(&d).abs()));
        residuals.push(sa.residual.max(sb.residual));
        let folds = turn > opts.concave_angle
            && is_concave(
                &Voxel {
                    normal: sa.normal,
                    ..v[a].clone()
                },
                &Voxel {
                    normal: sb.normal,
                    ..v[b].clone()
                },
                opts.concave_tolerance,
            );
        concave += folds as usize;
        turns.push(turn);
    }
    let turn = median(&mut turns);
    // A sliver along a crease (a line of voxels whose normals the grid
    // blurred half-way round) turns by about half the crease to either
    // side, and its tilted normal makes a step of every neighbour.
    let sliver = lines.iter().any(|&k| 2 * k > pairs.len());
    let limit = if sliver {
        SLIVER_TURN * opts.boundary_angle
    } else {
        opts.boundary_angle
    };
    let step_limit = opts
        .step_offset
        .max(opts.boundary_noise_sigmas * median(&mut residuals));
    let ours: Vec<usize> = pairs.iter().map(|p| p.0).collect();
    let theirs: Vec<usize> = pairs.iter().map(|p| p.1).collect();
    let (chroma, brightness) = rgb_difference(&grid.mean_rgb(&ours), &grid.mean_rgb(&theirs));
    let weak = turn < limit
        && (sliver || median(&mut steps) < step_limit)
        && 2 * concave < pairs.len()
        && ((texture && !sliver)
            || (chroma <= opts.part_chroma && brightness <= opts.part_brightness));
    weak.then_some(turn)
}

/// Contacts between regions of one object, each pair of voxels once, by
/// (lower, higher) region id; within a pair in voxel order. Nothing depends
/// on the order of the pairs (the joins are sorted by strength and ids),
/// so a hash map with a multiply per word serves.
type Contacts = HashMap<(u32, u32), Vec<(usize, usize)>, BuildKeyHasher>;

/// The contacts between the regions of `candidates` (ascending voxel
/// indices) and, in the same order, those of them on a boundary. Joins only
/// remove boundaries, so a pass need look only at the last pass's boundary
/// voxels: the others contribute no contact.
fn contacts_between_regions(
    grid: &VoxelGrid,
    object_of: &[u32],
    region: &[u32],
    candidates: &[usize],
) -> (Contacts, Vec<usize>) {
    let mut contacts = Contacts::default();
    let mut boundary = Vec::new();
    for &a in candidates {
        let mut on_boundary = false;
        for &b in grid.neighbours(a) {
            let b = b as usize;
            let (ra, rb) = (region[a], region[b]);
            if ra != rb && object_of[b] == object_of[a] {
                on_boundary = true;
                if ra < rb {
                    contacts.entry((ra, rb)).or_default().push((a, b));
                }
            }
        }
        if on_boundary {
            boundary.push(a);
        }
    }
    (contacts, boundary)
}

/// Fits the one-sided normal of every voxel on a boundary that has none.
/// Each fit depends only on the regions, not on the order of the fits, so
/// they run in parallel, a chunk per thread, each with its own marks.
fn fit_missing_sides(
    grid: &VoxelGrid,
    region: &[u32],
    rings: usize,
    contacts: &Contacts,
    sides: &mut [Option<Side>],
) {
    let mut wanted: Vec<usize> = contacts
        .values()
        .flatten()
        .flat_map(|&(a, b)| [a, b])
        .filter(|&x| sides[x].is_none())
        .collect();
    wanted.sort_unstable();
    wanted.dedup();
    // Two chunks per thread even out the chunks' uneven supports.
    let chunk = wanted
        .len()
        .div_ceil(2 * rayon::current_num_threads())
        .max(1);
    let fitted: Vec<Vec<Side>> = wanted
        .par_chunks(chunk)
        .map(|xs| {
            let mut seen = vec![0u32; region.len()];
            let mut buffer = Vec::new();
            xs.iter()
                .zip(1u32..)
                .map(|(&x, stamp)| {
                    support(grid, region, (x, rings), (&mut seen, stamp), &mut buffer);
                    one_sided(grid, x, &buffer)
                })
                .collect()
        })
        .collect();
    for (&x, side) in wanted.iter().zip(fitted.into_iter().flatten()) {
        sides[x] = Some(side);
    }
}

/// Forgets the one-sided normals that joining regions `p` and `q` (their
/// contacts `pairs`) changes, before the regions are relabelled. A
/// voxel's support walks `rings` steps inside its region, so its fit can
/// see the other region only if it lies within `rings − 1` steps of a
/// contact; every other fit of either region stays exactly as it was.
fn forget_sides_near(
    grid: &VoxelGrid,
    region: &[u32],
    (pairs, rings): (&[(usize, usize)], usize),
    (seen, stamp): (&mut [u32], &mut u32),
    buffer: &mut Vec<usize>,
    sides: &mut [Option<Side>],
) {
    for &(a, b) in pairs {
        for x in [a, b] {
            *stamp += 1;
            support(
                grid,
                region,
                (x, rings.saturating_sub(1)),
                (seen, *stamp),
                buffer,
            );
            for &y in buffer.iter() {
                sides[y] = None;
            }
        }
    }
}

/// Voxels of each region below `count` that belong to an object.
fn region_sizes(object_of: &[u32], region: &[u32], count: usize) -> Vec<usize> {
    let mut size = vec![0usize; count];
    for (a, &r) in region.iter().enumerate() {
        size[r as usize] += (object_of[a] != NO_OBJECT) as usize;
    }
    size
}

/// True when the smaller of regions `p` and `q` is a patch of print on
/// the other: under `texture` voxels and at most its `TEXTURE_SHARE`th.
fn is_print(size: &[usize], (p, q): (u32, u32), texture: usize) -> bool {
    let (a, b) = (size[p as usize], size[q as usize]);
    a.min(b) < texture && a.min(b) * TEXTURE_SHARE <= a.max(b)
}

/// The joins of one pass: the weak boundaries `(turn, p, q)` weakest first
/// (ties by ids), each region joining at most once. The sets of the
/// joined regions, which regions joined, and the pairs joined in order.
fn weakest_joins(
    mut weak: Vec<(f64, u32, u32)>,
    count: usize,
) -> (DisjointSets, Vec<bool>, Vec<(u32, u32)>) {
    weak.sort_by(|x, y| x.0.total_cmp(&y.0).then((x.1, x.2).cmp(&(y.1, y.2))));
    let mut sets = DisjointSets::new(count);
    let mut joined = vec![false; count];
    let mut pairs = Vec::new();
    for (_, p, q) in weak {
        if joined[p as usize] || joined[q as usize] {
            continue;
        }
        joined[p as usize] = true;
        joined[q as usize] = true;
        sets.union(p, q);
        pairs.push((p, q));
    }
    (sets, joined, pairs)
}

/// Joins touching regions of one object across weak boundaries; region
/// ids stay below `count`.
pub fn merge_weak_boundaries(
    grid: &VoxelGrid,
    object_of: &[u32],
    region: &mut [u32],
    count: usize,
    opts: &SegmentOptions,
) {
    let rings = (opts.boundary_support / grid.size).round() as usize;
    let texture = SegmentOptions::voxels_for_area(opts.texture_area, grid.size);
    let mut seen = vec![0u32; region.len()];
    let mut stamp = 0u32;
    let mut buffer = Vec::new();
    // One-sided normals stay valid until a join reaches their support.
    let mut sides: Vec<Option<Side>> = vec![None; region.len()];
    // Pieces of one colour join first, so a patch of print is judged by
    // its whole size, not by the pieces the noise cut it into.
    let mut boundary: Vec<usize> = (0..region.len())
        .filter(|&a| object_of[a] != NO_OBJECT)
        .collect();
    for print in [false, true] {
        for _ in 0..PASSES {
            let (contacts, on_boundary) =
                contacts_between_regions(grid, object_of, region, &boundary);
            boundary = on_boundary;
            fit_missing_sides(grid, region, rings, &contacts, &mut sides);
            let size = region_sizes(object_of, region, count);
            let weak: Vec<(f64, u32, u32)> = contacts
                .par_iter()
                .filter(|(_, pairs)| pairs.len() >= 2)
                .filter_map(|(&(p, q), pairs)| {
                    let small = print && is_print(&size, (p, q), texture);
                    weak_boundary(grid, &sides, pairs, small, opts).map(|t| (t, p, q))
                })
                .collect();
            let (mut sets, joined, pairs) = weakest_joins(weak, count);
            if pairs.is_empty() {
                break;
            }
            // The fits see regions, not the sets, so all joins of a pass
            // may forget before the relabelling.
            for pq in &pairs {
                forget_sides_near(
                    grid,
                    region,
                    (&contacts[pq], rings),
                    (&mut seen, &mut stamp),
                    &mut buffer,
                    &mut sides,
                );
            }
            for r in region.iter_mut() {
                if (*r as usize) < count && joined[*r as usize] {
                    *r = sets.find(*r);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::objects::cluster_objects;
    use super::super::test_surfaces::box_plate_and_can;
    use super::*;
    use std::collections::BTreeMap;

    /// The direct form: every join forgets the normals of both regions
    /// and the fits run one after another.
    fn merge_direct(
        grid: &VoxelGrid,
        object_of: &[u32],
        region: &mut [u32],
        count: usize,
        opts: &SegmentOptions,
    ) -> usize {
        let mut joining_passes = 0;
        let rings = (opts.boundary_support / grid.size).round() as usize;
        let texture = SegmentOptions::voxels_for_area(opts.texture_area, grid.size);
        let mut seen = vec![0u32; region.len()];
        let mut stamp = 0u32;
        let mut buffer = Vec::new();
        // One-sided normals stay valid until their region joins another.
        let mut sides: Vec<Option<Side>> = vec![None; region.len()];
        // Pieces of one colour join first, so a patch of print is judged by
        // its whole size, not by the pieces the noise cut it into.
        for print in [false, true] {
            for _ in 0..PASSES {
                // Contacts between regions, each pair of voxels once.
                let mut contacts: BTreeMap<(u32, u32), Vec<(usize, usize)>> = BTreeMap::new();
                for a in (0..region.len()).filter(|&a| object_of[a] != NO_OBJECT) {
                    for &b in grid.neighbours(a) {
                        let b = b as usize;
                        let (ra, rb) = (region[a], region[b]);
                        if ra < rb && object_of[b] == object_of[a] {
                            contacts.entry((ra, rb)).or_default().push((a, b));
                        }
                    }
                }
                for &(a, b) in contacts.values().flatten() {
                    for x in [a, b] {
                        if sides[x].is_none() {
                            stamp += 1;
                            support(grid, region, (x, rings), (&mut seen, stamp), &mut buffer);
                            sides[x] = Some(one_sided(grid, x, &buffer));
                        }
                    }
                }
                let size = region_sizes(object_of, region, count);
                let weak: Vec<(f64, u32, u32)> = contacts
                    .iter()
                    .filter(|(_, pairs)| pairs.len() >= 2)
                    .filter_map(|(&(p, q), pairs)| {
                        let small = print && is_print(&size, (p, q), texture);
                        weak_boundary(grid, &sides, pairs, small, opts).map(|t| (t, p, q))
                    })
                    .collect();
                let (mut sets, joined, pairs) = weakest_joins(weak, count);
                if pairs.is_empty() {
                    break;
                }
                joining_passes += 1;
                for (a, r) in region.iter_mut().enumerate() {
                    if (*r as usize) < count && joined[*r as usize] {
                        sides[a] = None;
                        *r = sets.find(*r);
                    }
                }
            }
        }
        joining_passes
    }

    /// Regions cut from the objects by a grid of `cell` m: pieces of
    /// faces that the merge joins again over several passes. Voxels outside
    /// every object are alone in theirs; every id is below the count.
    fn blocks(grid: &VoxelGrid, objects: &[u32], cell: f64) -> (Vec<u32>, usize) {
        let mut ids: BTreeMap<(u32, [i64; 3]), u32> = BTreeMap::new();
        let mut count = 0u32;
        let region = grid
            .voxels
            .iter()
            .zip(objects)
            .map(|(v, &o)| {
                let key = v.centroid.coords.map(|c| (c / cell).floor() as i64);
                let key = if o == NO_OBJECT {
                    (o, [count as i64; 3])
                } else {
                    (o, key.into())
                };
                *ids.entry(key).or_insert_with(|| {
                    count += 1;
                    count - 1
                })
            })
            .collect();
        (region, count as usize)
    }

    #[test]
    fn forgetting_only_the_fits_a_join_reaches_merges_as_refitting_all() {
        let pts = box_plate_and_can();
        let mut most_passes = 0;
        for (voxel, support, smooth_deg) in [
            (0.005, 0.010, 15.0),
            (0.005, 0.010, 6.0),
            (0.004, 0.012, 8.0),
            (0.005, 0.005, 6.0),
            (0.006, 0.0, 10.0),
        ] {
            let opts = SegmentOptions {
                voxel,
                boundary_support: support,
                smooth_angle: f64::to_radians(smooth_deg),
                ..SegmentOptions::default()
            };
            let (grid, _) =
                VoxelGrid::build(&pts, opts.voxel, opts.min_voxel_points, opts.colour_limit());
            let (objects, n) = cluster_objects(&grid, &opts);
            assert!(n >= 2, "{n} objects");
            let (before, count) = blocks(&grid, &objects, 0.02);
            let mut direct = before.clone();
            let passes = merge_direct(&grid, &objects, &mut direct, count, &opts);
            let mut fast = before.clone();
            merge_weak_boundaries(&grid, &objects, &mut fast, count, &opts);
            assert_eq!(
                fast, direct,
                "voxel {voxel} m, support {support} m, {smooth_deg}°"
            );
            most_passes = most_passes.max(passes);
        }
        // Joins happened, and normals kept from one pass served the next.
        assert!(
            most_passes >= 3,
            "at most {most_passes} passes joined regions"
        );
    }
}
