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
//! sliver along a crease cannot chain the faces on either side.

use super::disjoint::DisjointSets;
use super::objects::NO_OBJECT;
use super::voxels::{is_concave, rgb_difference, Voxel, VoxelGrid};
use super::SegmentOptions;
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use std::collections::BTreeMap;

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

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

/// Mean colour of some voxels.
fn mean_rgb(grid: &VoxelGrid, voxels: &[usize]) -> [f64; 3] {
    let mut rgb = [0.0; 3];
    for &a in voxels {
        for (acc, c) in rgb.iter_mut().zip(grid.voxels[a].rgb) {
            *acc += c / voxels.len() as f64;
        }
    }
    rgb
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
    let (chroma, brightness) = rgb_difference(&mean_rgb(grid, &ours), &mean_rgb(grid, &theirs));
    let weak = turn < limit
        && (sliver || median(&mut steps) < step_limit)
        && 2 * concave < pairs.len()
        && ((texture && !sliver)
            || (chroma <= opts.part_chroma && brightness <= opts.part_brightness));
    weak.then_some(turn)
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
            let mut size = vec![0usize; count];
            for (a, &r) in region.iter().enumerate() {
                size[r as usize] += (object_of[a] != NO_OBJECT) as usize;
            }
            let mut weak: Vec<(f64, u32, u32)> = contacts
                .iter()
                .filter(|(_, pairs)| pairs.len() >= 2)
                .filter_map(|(&(p, q), pairs)| {
                    let (a, b) = (size[p as usize], size[q as usize]);
                    let small = print && a.min(b) < texture && a.min(b) * TEXTURE_SHARE <= a.max(b);
                    weak_boundary(grid, &sides, pairs, small, opts).map(|t| (t, p, q))
                })
                .collect();
            weak.sort_by(|x, y| x.0.total_cmp(&y.0).then((x.1, x.2).cmp(&(y.1, y.2))));
            let mut sets = DisjointSets::new(count);
            let mut joined = vec![false; count];
            let mut any = false;
            for (_, p, q) in weak {
                if joined[p as usize] || joined[q as usize] {
                    continue;
                }
                joined[p as usize] = true;
                joined[q as usize] = true;
                sets.union(p, q);
                any = true;
            }
            if !any {
                break;
            }
            for (a, r) in region.iter_mut().enumerate() {
                if (*r as usize) < count && joined[*r as usize] {
                    sides[a] = None;
                    *r = sets.find(*r);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::objects::cluster_objects;
    use super::super::parts::{grow_parts, Regions};
    use super::super::voxels::VoxelInput;
    use super::*;
    use nalgebra::Point3;

    /// Blob-shaped depth error: three plane waves 6–12 cm long (a
    /// correlation length of about 2 cm, 15–20 px at 0.8 m) plus a little
    /// grain, RMS about `sigma` (m), as measured on real frames (issue 20).
    fn noise(p: &Point3<f64>, sigma: f64, k: usize) -> f64 {
        let waves = [
            (Vector3::new(0.8, 0.6, 0.3), 0.06, 0.3),
            (Vector3::new(-0.3, 0.9, 0.5), 0.09, 1.7),
            (Vector3::new(0.5, -0.2, 0.9), 0.12, 4.1),
        ];
        let smooth: f64 = waves
            .iter()
            .map(|(d, l, phase)| {
                (d.normalize().dot(&p.coords) * std::f64::consts::TAU / l + phase).sin()
            })
            .sum();
        let grain = ((k as f64 * 12.9898).sin() * 43758.5453).fract() - 0.5;
        sigma * (smooth / 1.5f64.sqrt() + 0.3 * grain)
    }

    fn sample(p: Point3<f64>, n: Vector3<f64>, out: &mut Vec<VoxelInput>) {
        let k = out.len();
        out.push(VoxelInput {
            position: p + n * noise(&p, 0.002, k),
            rgb: [0.6, 0.5, 0.4],
            to_camera: Vector3::new(-0.5, -0.5, 0.7).normalize(),
        });
    }

    fn regions(pts: &[VoxelInput], opts: &SegmentOptions) -> (usize, Regions, Vec<u32>) {
        let (grid, of_input) =
            VoxelGrid::build(pts, opts.voxel, opts.min_voxel_points, opts.colour_limit());
        let (objects, n) = cluster_objects(&grid, opts);
        (n, grow_parts(&grid, &objects, opts), of_input)
    }

    fn without_merging() -> SegmentOptions {
        SegmentOptions {
            merge_boundaries: false,
            ..SegmentOptions::default()
        }
    }

    /// A 12 × 8 × 6 cm box of one colour seen from a corner: its three
    /// visible faces stay apart and the noise's pieces join them again, all
    /// but at most one sliver along a crease.
    #[test]
    fn a_noisy_box_has_one_part_per_face() {
        let mut pts = Vec::new();
        let (sx, sy, sz) = (0.12, 0.08, 0.06);
        let steps = |l: f64| (l / 0.001) as usize;
        for i in 0..=steps(sx) {
            let x = i as f64 * 0.001;
            for j in 0..=steps(sy) {
                sample(Point3::new(x, j as f64 * 0.001, sz), Vector3::z(), &mut pts);
            }
            for j in 0..steps(sz) {
                sample(
                    Point3::new(x, 0.0, j as f64 * 0.001),
                    -Vector3::y(),
                    &mut pts,
                );
            }
        }
        for j in 1..=steps(sy) {
            for h in 0..steps(sz) {
                let p = Point3::new(0.0, j as f64 * 0.001, h as f64 * 0.001);
                sample(p, -Vector3::x(), &mut pts);
            }
        }
        let (objects, merged, of_input) = regions(&pts, &SegmentOptions::default());
        let parts = merged.object_of_region.len();
        assert!(
            objects == 1 && (3..=4).contains(&parts),
            "{objects} objects, {parts} parts"
        );
        let at = |p: [f64; 3]| {
            let i = pts
                .iter()
                .position(|s| (s.position - Point3::from(p)).norm() < 0.006)
                .unwrap();
            merged.of_voxel[of_input[i] as usize]
        };
        let (top, front, side) = (
            at([0.06, 0.04, sz]),
            at([0.06, 0.0, 0.03]),
            at([0.0, 0.04, 0.03]),
        );
        assert!(top != front && front != side && top != side);
        // The faces' centres are most of the box.
        let face = |r: u32| merged.of_voxel.iter().filter(|&&x| x == r).count();
        let voxels = merged.of_voxel.len();
        assert!(face(top) + face(front) + face(side) > voxels * 9 / 10);
        let (_, split, _) = regions(&pts, &without_merging());
        assert!(
            split.object_of_region.len() > parts,
            "{} vs {parts}",
            split.object_of_region.len()
        );
    }

    /// A mug of one colour, 4 cm in radius, with a C-shaped handle (a half
    /// torus of 2.5 cm radius, 6 mm thick) towards the camera: joining
    /// across weak boundaries never takes the handle into the body (its
    /// junction folds in). The body still comes out in a few pieces.
    #[test]
    fn a_noisy_mugs_handle_stays_its_own_part() {
        use std::f64::consts::PI;
        let mut pts = Vec::new();
        let (r, top) = (0.04, 0.09);
        for a in 0..=(PI * r / 0.001) as usize {
            let phi = PI / 2.0 + a as f64 * 0.001 / r;
            let n = Vector3::new(phi.cos(), phi.sin(), 0.0);
            for h in 0..(top / 0.001) as usize {
                sample(Point3::new(0.0, 0.0, h as f64 * 0.001) + n * r, n, &mut pts);
            }
        }
        let (big, small, centre) = (0.025, 0.006, Point3::new(-r, 0.0, 0.045));
        for t in 0..=(PI * big / 0.001) as usize {
            let theta = PI / 2.0 + t as f64 * 0.001 / big;
            let radial = Vector3::new(theta.cos(), 0.0, theta.sin());
            for s in 0..(2.0 * PI * small / 0.001) as usize {
                let psi = s as f64 * 0.001 / small;
                let n = radial * psi.cos() + Vector3::y() * psi.sin();
                let p = centre + radial * big + n * small;
                if p.x < -r - 0.002 && n.x < 0.3 {
                    sample(p, n, &mut pts);
                }
            }
        }
        let (objects, merged, of_input) = regions(&pts, &SegmentOptions::default());
        let parts = merged.object_of_region.len();
        assert_eq!(objects, 1);
        let at = |p: [f64; 3]| {
            let i = pts
                .iter()
                .position(|s| (s.position - Point3::from(p)).norm() < 0.004)
                .unwrap();
            merged.of_voxel[of_input[i] as usize]
        };
        let handle = at([-r - big - small, 0.0, 0.045]);
        assert_ne!(handle, at([-r, 0.0, 0.015]));
        assert_ne!(handle, at([0.0, -r, 0.02]));
        assert_ne!(handle, at([0.0, r, 0.07]));
        assert!(parts <= 5, "{parts} parts");
    }

    /// A patch of print (4 × 3 cm) on a smooth face joins the face; a
    /// face of another colour beyond `texture_area` stays a part.
    #[test]
    fn print_on_a_face_is_no_part_of_its_own() {
        let plate = |patch: f64| {
            let mut pts = Vec::new();
            for i in 0..=120 {
                for j in 0..=80 {
                    let p = Point3::new(i as f64 * 0.001, j as f64 * 0.001, 0.03);
                    sample(p, Vector3::z(), &mut pts);
                    if p.x > 0.04 && p.x < 0.04 + patch && p.y > 0.02 && p.y < 0.05 {
                        pts.last_mut().unwrap().rgb = [0.2, 0.3, 0.8];
                    }
                }
            }
            let (_, r, _) = regions(&pts, &SegmentOptions::default());
            r.object_of_region.len()
        };
        assert_eq!(plate(0.04), 1);
        assert_eq!(plate(0.08), 2);
    }
}
