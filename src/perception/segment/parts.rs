//! Part proposals inside each object: region growing on normals and
//! colour, split at concavities.
//!
//! 1. Seeds: flat voxels (surface variation under `flat_curvature`) join
//!    their flat neighbours of the same colour whose normal turns by less
//!    than `smooth_angle`: planar faces and gently curved walls.
//! 2. Growth: curved voxels (creases, rims) join the adjacent region with
//!    the closest normal, in waves from the seeds (at most `grow_waves`),
//!    if the colour matches and the normal turns by less than
//!    `smooth_angle`.
//! 3. What is left (thin rods, handles: curved everywhere) links up among
//!    itself by colour with up to `curved_angle` of turn, never across a
//!    concave fold sharper than `concave_angle`.
//!
//! Steps 1–3 join neighbours only when each lies within `step_offset` of
//! the other's tangent plane, so a step between parallel faces stays a
//! boundary.
//! 4. Regions under `min_part_area` merge into the neighbour region they
//!    share most voxel contacts with, within the same object; then regions
//!    join across boundaries that are no real edge ([`super::boundaries`]).
//! 5. Planar regions of one object, colour and plane merge into one
//!    surface even when apart (two lenses, the loops of scissors).
//! 6. Thin limbs split off as parts of their own ([`super::thin`]).
//! 7. Pieces of one bar join again ([`super::bars`]):
//!    `curved_angle` is low enough to stop at a convex crease (a box's
//!    edge, a hammer head's end face: 90° blurred over two voxels), so a
//!    rod thinner than a voxel's reach can break along its length.

use super::disjoint::DisjointSets;
use super::objects::{region_members, NO_OBJECT};
use super::voxels::{
    colour_difference, is_concave, normal_angle, rgb_difference, Voxel, VoxelGrid,
};
use super::SegmentOptions;
use crate::perception::plane::principal_axes;
use nalgebra::{Point3, Vector3};

/// Marks a voxel outside every object.
pub const NO_PART: u32 = u32::MAX;

/// Part regions: the region of every voxel and the object of every region.
#[derive(Clone, Debug, PartialEq)]
pub struct Regions {
    pub of_voxel: Vec<u32>,
    pub object_of_region: Vec<u32>,
}

/// True when each voxel's centroid lies within `step_offset` of the
/// other's tangent plane: a step between two parallel faces (a handle
/// lying on a flat bowl) is no smooth continuation.
fn in_plane(a: &Voxel, b: &Voxel, opts: &SegmentOptions) -> bool {
    let d = b.centroid - a.centroid;
    a.normal.dot(&d).abs() < opts.step_offset && b.normal.dot(&d).abs() < opts.step_offset
}

fn same_colour(a: &Voxel, b: &Voxel, opts: &SegmentOptions) -> bool {
    let (chroma, brightness) = colour_difference(a, b);
    chroma <= opts.part_chroma && brightness <= opts.part_brightness
}

/// True when voxels `a` and `b` lie in one object.
fn same_object(object_of: &[u32], a: usize, b: usize) -> bool {
    object_of[a] != NO_OBJECT && object_of[a] == object_of[b]
}

/// Grows the part regions of every object.
pub fn grow_parts(grid: &VoxelGrid, object_of: &[u32], opts: &SegmentOptions) -> Regions {
    let (mut region, count) = grown_regions(grid, object_of, opts);
    if opts.merge_boundaries {
        super::boundaries::merge_weak_boundaries(grid, object_of, &mut region, count, opts);
    }
    if opts.merge_coplanar {
        merge_coplanar(grid, object_of, &mut region, count, opts);
    }
    let count = super::thin::split_thin(grid, object_of, &mut region, count, opts);
    if opts.merge_bars {
        super::bars::merge_bars(grid, object_of, &mut region, count, opts);
    }
    compact(object_of, region)
}

/// Steps 1–4: the grown regions, small ones absorbed, before any join
/// across boundaries. Returns each voxel's region (every id below the
/// count, voxels outside objects alone in theirs) and the count.
fn grown_regions(grid: &VoxelGrid, object_of: &[u32], opts: &SegmentOptions) -> (Vec<u32>, usize) {
    let n = grid.voxels.len();
    let v = &grid.voxels;
    let smooth = opts.smooth_angle;
    let flat: Vec<bool> = v
        .iter()
        .map(|x| x.curvature < opts.flat_curvature)
        .collect();
    // 1. Seeds.
    let mut sets = DisjointSets::new(n);
    for a in 0..n {
        for &b in grid.neighbours(a) {
            let b = b as usize;
            if b > a
                && flat[a]
                && flat[b]
                && same_object(object_of, a, b)
                && same_colour(&v[a], &v[b], opts)
                && normal_angle(&v[a], &v[b]) < smooth
                && in_plane(&v[a], &v[b], opts)
            {
                sets.union(a as u32, b as u32);
            }
        }
    }
    // 2. Growth in waves: a curved voxel joins the best adjacent assigned one.
    let mut assigned: Vec<bool> = (0..n)
        .map(|a| flat[a] && object_of[a] != NO_OBJECT)
        .collect();
    grow_in_waves(grid, object_of, &mut assigned, &mut sets, opts);
    // 3. The rest links among itself.
    let curved = opts.curved_angle;
    let concave = opts.concave_angle;
    for a in (0..n).filter(|&a| !assigned[a]) {
        for &b in grid.neighbours(a) {
            let b = b as usize;
            if b <= a
                || assigned[b]
                || !same_object(object_of, a, b)
                || !same_colour(&v[a], &v[b], opts)
            {
                continue;
            }
            let angle = normal_angle(&v[a], &v[b]);
            let folds = angle > concave && is_concave(&v[a], &v[b], opts.concave_tolerance);
            if angle < curved && !folds && in_plane(&v[a], &v[b], opts) {
                sets.union(a as u32, b as u32);
            }
        }
    }
    let (mut region, count) = sets.components();
    absorb_small(
        grid,
        object_of,
        &mut region,
        count,
        opts.min_part_voxels(grid.size),
    );
    (region, count)
}

/// The best assigned neighbour a curved voxel `a` may join (same object
/// and colour, in plane, the least normal turn under `smooth_angle`).
fn best_assigned(
    grid: &VoxelGrid,
    object_of: &[u32],
    assigned: &[bool],
    a: usize,
    opts: &SegmentOptions,
) -> Option<usize> {
    let v = &grid.voxels;
    grid.neighbours(a)
        .iter()
        .map(|&b| b as usize)
        .filter(|&b| {
            assigned[b]
                && same_object(object_of, a, b)
                && same_colour(&v[a], &v[b], opts)
                && in_plane(&v[a], &v[b], opts)
        })
        .map(|b| (normal_angle(&v[a], &v[b]), b))
        .filter(|(angle, _)| *angle < opts.smooth_angle)
        .min_by(|x, y| x.0.total_cmp(&y.0))
        .map(|(_, b)| b)
}

/// 2. Growth: in each wave every waiting voxel of an object joins its
/// [`best_assigned`] neighbour, and is assigned from the next wave on.
/// The first wave asks every waiting voxel, in index order; a later one
/// only those next to a voxel the last wave assigned, as the others'
/// answer (none) cannot have changed.
fn grow_in_waves(
    grid: &VoxelGrid,
    object_of: &[u32],
    assigned: &mut [bool],
    sets: &mut DisjointSets,
    opts: &SegmentOptions,
) {
    let n = grid.voxels.len();
    let mut asked: Vec<usize> = (0..n)
        .filter(|&a| !assigned[a] && object_of[a] != NO_OBJECT)
        .collect();
    let mut queued = vec![false; n];
    for _ in 0..opts.grow_waves {
        let joins: Vec<(usize, usize)> = asked
            .iter()
            .filter_map(|&a| Some((a, best_assigned(grid, object_of, assigned, a, opts)?)))
            .collect();
        if joins.is_empty() {
            break;
        }
        for &(a, b) in &joins {
            sets.union(a as u32, b as u32);
            assigned[a] = true;
        }
        asked.clear();
        for &(a, _) in &joins {
            for &b in grid.neighbours(a) {
                let b = b as usize;
                if !assigned[b] && object_of[b] != NO_OBJECT && !queued[b] {
                    queued[b] = true;
                    asked.push(b);
                }
            }
        }
        asked.sort_unstable();
        for &b in &asked {
            queued[b] = false;
        }
    }
}

/// 4. Merges every region smaller than `min_voxels` into the neighbour
/// region of its object it touches most, smallest regions first.
fn absorb_small(
    grid: &VoxelGrid,
    object_of: &[u32],
    region: &mut [u32],
    count: usize,
    min_voxels: usize,
) {
    let mut size = vec![0usize; count];
    for (a, &r) in region.iter().enumerate() {
        if object_of[a] != NO_OBJECT {
            size[r as usize] += 1;
        }
    }
    let mut members = region_members(object_of, region, count);
    let mut small: Vec<usize> = (0..count)
        .filter(|&r| size[r] > 0 && size[r] < min_voxels)
        .collect();
    small.sort_by_key(|&r| (size[r], r));
    for r in small {
        if size[r] == 0 || size[r] >= min_voxels {
            continue;
        }
        let mut contacts: std::collections::BTreeMap<u32, usize> = Default::default();
        for &a in &members[r] {
            for &b in grid.neighbours(a) {
                let rb = region[b as usize];
                if rb as usize != r && object_of[b as usize] == object_of[a] {
                    *contacts.entry(rb).or_default() += 1;
                }
            }
        }
        let Some((&target, _)) = contacts
            .iter()
            .max_by_key(|(r, c)| (**c, std::cmp::Reverse(**r)))
        else {
            continue;
        };
        let moved = std::mem::take(&mut members[r]);
        for &a in &moved {
            region[a] = target;
        }
        size[target as usize] += moved.len();
        size[r] = 0;
        members[target as usize].extend(moved);
    }
}

/// A region's plane: centroid, unit normal, thickness (m), mean colour.
struct RegionPlane {
    object: u32,
    centroid: Point3<f64>,
    normal: Vector3<f64>,
    thickness: f64,
    rgb: [f64; 3],
}

/// 5. Unions regions of one object that lie in one plane (normals within
/// `coplanar_angle`, centroids within `coplanar_distance` of each other
/// along the mean normal, both thinner than that) and share a colour.
fn merge_coplanar(
    grid: &VoxelGrid,
    object_of: &[u32],
    region: &mut [u32],
    count: usize,
    opts: &SegmentOptions,
) {
    let members = region_members(object_of, region, count);
    let planes: Vec<Option<RegionPlane>> = members
        .iter()
        .map(|m| {
            let first = *m.first()?;
            let points: Vec<Point3<f64>> = m.iter().map(|&a| grid.voxels[a].centroid).collect();
            let idx: Vec<usize> = (0..points.len()).collect();
            let (centroid, e) = principal_axes(&points, &idx)?;
            let k = (0..3).min_by(|&i, &j| e.eigenvalues[i].total_cmp(&e.eigenvalues[j]))?;
            let mut rgb = [0.0; 3];
            for &a in m {
                for (acc, c) in rgb.iter_mut().zip(grid.voxels[a].rgb) {
                    *acc += c / m.len() as f64;
                }
            }
            Some(RegionPlane {
                object: object_of[first],
                centroid,
                normal: e.eigenvectors.column(k).into_owned(),
                thickness: e.eigenvalues[k].max(0.0).sqrt(),
                rgb,
            })
        })
        .collect();
    let flat: Vec<usize> = (0..count)
        .filter(|&r| {
            planes[r].as_ref().is_some_and(|p| {
                p.thickness < opts.coplanar_distance
                    && members[r].len() >= opts.min_part_voxels(grid.size)
            })
        })
        .collect();
    let mut sets = DisjointSets::new(count);
    for (i, &r) in flat.iter().enumerate() {
        for &q in &flat[i + 1..] {
            let (Some(a), Some(b)) = (&planes[r], &planes[q]) else {
                continue;
            };
            let (chroma, brightness) = rgb_difference(&a.rgb, &b.rgb);
            let offset = b.centroid - a.centroid;
            // The offset along the mean normal: each region's own plane
            // tilts by a few degrees under depth noise, which two lenses
            // 7 cm apart turn into a false step.
            let mean = (a.normal + a.normal.dot(&b.normal).signum() * b.normal).normalize();
            if a.object == b.object
                && a.normal.dot(&b.normal).abs() > opts.coplanar_angle.cos()
                && mean.dot(&offset).abs() < opts.coplanar_distance
                && chroma <= opts.part_chroma
                && brightness <= opts.part_brightness
            {
                sets.union(r as u32, q as u32);
            }
        }
    }
    for r in region.iter_mut() {
        *r = sets.find(*r);
    }
}

/// Renumbers the regions of object voxels 0.. in first-seen order.
fn compact(object_of: &[u32], region: Vec<u32>) -> Regions {
    let mut renumber: std::collections::HashMap<u32, u32> = Default::default();
    let mut object_of_region = Vec::new();
    let of_voxel = region
        .iter()
        .zip(object_of)
        .map(|(&r, &o)| {
            if o == NO_OBJECT {
                return NO_PART;
            }
            *renumber.entry(r).or_insert_with(|| {
                object_of_region.push(o);
                object_of_region.len() as u32 - 1
            })
        })
        .collect();
    Regions {
        of_voxel,
        object_of_region,
    }
}

#[cfg(test)]
mod tests {
    use super::super::objects::cluster_objects;
    use super::super::voxels::VoxelInput;
    use super::*;

    fn part_count(pts: &[VoxelInput]) -> (usize, usize, Regions, Vec<u32>) {
        let opts = SegmentOptions::default();
        let (grid, of_input) =
            VoxelGrid::build(pts, opts.voxel, opts.min_voxel_points, opts.colour_limit());
        let (objects, n) = cluster_objects(&grid, &opts);
        let regions = grow_parts(&grid, &objects, &opts);
        (n, regions.object_of_region.len(), regions, of_input)
    }

    #[test]
    fn a_plate_is_one_flat_part() {
        let mut pts = Vec::new();
        for i in 0..80 {
            for j in 0..60 {
                pts.push(VoxelInput {
                    position: Point3::new(i as f64 * 0.001, j as f64 * 0.001, 0.02),
                    rgb: [0.3, 0.4, 0.5],
                    to_camera: Vector3::z(),
                });
            }
        }
        let (objects, parts, _, _) = part_count(&pts);
        assert_eq!((objects, parts), (1, 1));
    }

    #[test]
    fn a_two_coloured_plate_has_two_parts() {
        let mut pts = Vec::new();
        for i in 0..100 {
            for j in 0..40 {
                let rgb = if i < 50 {
                    [0.8, 0.2, 0.2]
                } else {
                    [0.2, 0.3, 0.8]
                };
                pts.push(VoxelInput {
                    position: Point3::new(i as f64 * 0.001 + 0.0005, j as f64 * 0.001, 0.01),
                    rgb,
                    to_camera: Vector3::z(),
                });
            }
        }
        let (objects, parts, regions, of_input) = part_count(&pts);
        assert_eq!((objects, parts), (1, 2));
        let left = regions.of_voxel[of_input[0] as usize];
        let right = regions.of_voxel[of_input[pts.len() - 1] as usize];
        assert_ne!(left, right);
    }

    /// The surface of a rod of radius `r` along y (`y0..y1`, axis at
    /// height `z`) from its front (−x) over the top to `back` rad round,
    /// 1 mm apart, coloured by `shade(normal, y)`.
    fn rod(
        r: f64,
        z: f64,
        (y0, y1): (f64, f64),
        back: f64,
        shade: impl Fn(&Vector3<f64>, f64) -> [f32; 3],
        out: &mut Vec<VoxelInput>,
    ) {
        let steps = (back * r / 0.001).round() as usize;
        let along = ((y1 - y0) / 0.001).round() as usize;
        for k in 0..=steps {
            let phi = back * k as f64 / steps as f64;
            let n = Vector3::new(-phi.cos(), 0.0, phi.sin());
            for j in 0..=along {
                let y = y0 + j as f64 * 0.001;
                out.push(VoxelInput {
                    position: Point3::new(0.0, y, z) + n * r,
                    rgb: shade(&n, y),
                    to_camera: Vector3::new(-0.6, 0.0, 0.8),
                });
            }
        }
    }

    fn regions(pts: &[VoxelInput], opts: &SegmentOptions) -> (usize, Regions, Vec<u32>) {
        let (grid, of_input) =
            VoxelGrid::build(pts, opts.voxel, opts.min_voxel_points, opts.colour_limit());
        let (objects, n) = cluster_objects(&grid, opts);
        (n, grow_parts(&grid, &objects, opts), of_input)
    }

    const LIT: [f32; 3] = [0.5, 0.5, 0.56];
    const SHADED: [f32; 3] = [0.22, 0.22, 0.246];

    /// A drawer handle (8 mm radius) lit from above: its top and its
    /// shaded front differ in brightness, not chromaticity.
    #[test]
    fn a_shaded_bar_split_lengthwise_is_one_part() {
        let mut pts = Vec::new();
        let shade = |n: &Vector3<f64>, _: f64| if n.z > 0.7 { LIT } else { SHADED };
        rod(0.008, 0.1, (-0.06, 0.06), 2.4, shade, &mut pts);
        let opts = SegmentOptions::default();
        let (objects, merged, _) = regions(&pts, &opts);
        assert_eq!((objects, merged.object_of_region.len()), (1, 1));
        let apart = SegmentOptions {
            merge_bars: false,
            ..SegmentOptions::default()
        };
        let (_, split, _) = regions(&pts, &apart);
        assert!(split.object_of_region.len() >= 2, "{split:?}");
    }

    /// Two halves of a rod end to end, one lit and one shaded, are no
    /// strips of one bar.
    #[test]
    fn a_bar_split_across_stays_two_parts() {
        let mut pts = Vec::new();
        let shade = |_: &Vector3<f64>, y: f64| if y < 0.0 { LIT } else { SHADED };
        rod(0.008, 0.1, (-0.06, 0.06), 2.4, shade, &mut pts);
        let (_, r, of_input) = regions(&pts, &SegmentOptions::default());
        let at = |y: f64| {
            let i = pts
                .iter()
                .position(|p| (p.position.y - y).abs() < 5e-4 && p.position.z > 0.107)
                .unwrap();
            r.of_voxel[of_input[i] as usize]
        };
        assert_ne!(at(-0.05), at(0.05));
    }

    /// The direct form of step 2: every wave asks every waiting voxel.
    fn grow_in_waves_direct(
        grid: &VoxelGrid,
        object_of: &[u32],
        assigned: &mut [bool],
        sets: &mut DisjointSets,
        opts: &SegmentOptions,
    ) -> usize {
        let n = grid.voxels.len();
        let mut waves = 0;
        for _ in 0..opts.grow_waves {
            let mut joins = Vec::new();
            for a in (0..n).filter(|&a| !assigned[a] && object_of[a] != NO_OBJECT) {
                if let Some(b) = best_assigned(grid, object_of, assigned, a, opts) {
                    joins.push((a, b));
                }
            }
            if joins.is_empty() {
                break;
            }
            waves += 1;
            for (a, b) in joins {
                sets.union(a as u32, b as u32);
                assigned[a] = true;
            }
        }
        waves
    }

    #[test]
    fn growth_asking_only_next_to_the_last_wave_grows_as_asking_all() {
        // Noisy faces with creases and a can, and a shaded rod: curved
        // voxels that join over many waves, and some that never join.
        let mut pts = super::super::test_surfaces::box_plate_and_can();
        let shade = |n: &Vector3<f64>, _: f64| if n.z > 0.7 { LIT } else { SHADED };
        rod(0.008, 0.1, (0.3, 0.42), 2.4, shade, &mut pts);
        let mut most_waves = 0;
        for flat_curvature in [0.0075, 0.003, 0.015] {
            let opts = SegmentOptions {
                flat_curvature,
                ..SegmentOptions::default()
            };
            let (grid, _) =
                VoxelGrid::build(&pts, opts.voxel, opts.min_voxel_points, opts.colour_limit());
            let (objects, _) = cluster_objects(&grid, &opts);
            let start: Vec<bool> = grid
                .voxels
                .iter()
                .zip(&objects)
                .map(|(x, &o)| x.curvature < flat_curvature && o != NO_OBJECT)
                .collect();
            let n = grid.voxels.len();
            let (mut fast, mut direct) = (start.clone(), start.clone());
            let (mut fast_sets, mut direct_sets) = (DisjointSets::new(n), DisjointSets::new(n));
            grow_in_waves(&grid, &objects, &mut fast, &mut fast_sets, &opts);
            let waves = grow_in_waves_direct(&grid, &objects, &mut direct, &mut direct_sets, &opts);
            assert_eq!(fast, direct, "flat_curvature {flat_curvature}");
            assert_eq!(fast_sets.components(), direct_sets.components());
            let left = (0..n)
                .filter(|&a| !direct[a] && objects[a] != NO_OBJECT)
                .count();
            assert!(
                left > 0,
                "flat_curvature {flat_curvature}: every voxel grew"
            );
            most_waves = most_waves.max(waves);
        }
        assert!(most_waves >= 3, "at most {most_waves} waves");
    }
}
