//! Objects: Euclidean clustering of what stands on the table.
//!
//! Touching voxels (26-neighbourhood) of one colour form pieces; a voxel
//! holding two materials (its points' colours spread), or of the table's
//! colour at the table's height, joins the neighbouring piece closest in
//! colour and links none. A piece that is two masses of different colour
//! on the table joined by a narrow neck (blurred colour chained them) is
//! cut in two, kept apart ([`super::necks`]). Touching pieces of different
//! colour are one object, unless their boundary looks like one object set
//! on another (most contacts fold inwards with the normals turning by more
//! than `object_split_angle`, onto a face of the lower piece turned up: a
//! nail standing on a block) or both stand on the table `standing_height`
//! tall (a can beside a bowl); a piece `tall_span` tall stands although its
//! foot is hidden (a bottle behind a mug). Each test signs the pair's
//! contacts, for or (times `apart_weight`) against, and the pieces join by
//! greedy additive contraction ([`super::contraction`]): a third piece
//! touching two pieces kept apart joins them only if its contacts outweigh
//! theirs. A fragment, a piece under `fragment_area` of
//! surface, joins only the one large cluster it touches most, so a sliver
//! of halo or label between two objects glues neither to the other; a
//! cluster of fragments standing inside another ([`super::held`]: a
//! printed can in a bowl) joins it neither by touching nor across a gap.
//! Clusters closer than `object_gap` across empty space then join, closest
//! first (a
//! handle the sensor sees apart from its blade, a rim cut off by a depth
//! hole), unless they touch somewhere (then the split above was
//! deliberate) or both stand alone on the table: on a real camera,
//! neighbouring objects are often closer than that gap. Clusters with
//! fewer than `min_object_voxels` are depth noise and dropped.

use super::contraction::contract;
use super::disjoint::DisjointSets;
use super::held::hold_apart;
use super::joins::{attach_fragments, fragment_voxels, Bridge, Extent};
use super::necks::cut_at_necks;
use super::voxels::{colour_difference, is_concave, normal_angle, Voxel, VoxelGrid};
use super::SegmentOptions;
use std::collections::{HashMap, HashSet};

/// Marks a voxel that belongs to no object.
pub const NO_OBJECT: u32 = u32::MAX;

/// The voxels of each region id below `count` (`region` per voxel), leaving
/// out voxels of no object.
pub fn region_members(object_of: &[u32], region: &[u32], count: usize) -> Vec<Vec<usize>> {
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); count];
    for (a, &r) in region.iter().enumerate() {
        if object_of[a] != NO_OBJECT {
            members[r as usize].push(a);
        }
    }
    members
}

/// True when the fold between `a` and `b` looks like one object set on
/// another: the normals turn sharply and the surface folds inwards.
fn folds_in(a: &Voxel, b: &Voxel, opts: &SegmentOptions) -> bool {
    normal_angle(a, b) > opts.object_split_angle && is_concave(a, b, opts.concave_tolerance)
}

/// True when `a` and `b` are of one colour for the object stage.
fn one_colour(a: &Voxel, b: &Voxel, opts: &SegmentOptions) -> bool {
    let (chroma, brightness) = colour_difference(a, b);
    chroma <= opts.object_chroma && brightness <= opts.object_brightness
}

/// Pieces of one colour: voxels linked to touching voxels of their colour.
/// A voxel unsure of its colour joins only the neighbour closest in colour,
/// so it can never link two pieces: one holding two materials (its points'
/// colours spread), or one of the table's colour at the table's height
/// (lower than `table_level`; `over_table` per voxel, or empty). The
/// colour camera sees the table at an object's foot where depth sees the
/// object, and such voxels linked a white bowl to the white label of the
/// can beside it.
fn colour_pieces(
    grid: &VoxelGrid,
    opts: &SegmentOptions,
    over_table: &[OverTable],
) -> (Vec<u32>, usize) {
    let n = grid.voxels.len();
    let v = &grid.voxels;
    let unsure: Vec<bool> = (0..n)
        .map(|a| {
            v[a].colour_spread > opts.object_chroma / 2.0
                || over_table
                    .get(a)
                    .is_some_and(|o| o.table_colour && o.height < opts.table_level)
        })
        .collect();
    let mut sets = DisjointSets::new(n);
    for a in (0..n).filter(|&a| !unsure[a]) {
        for &b in grid.neighbours(a) {
            let b = b as usize;
            if b > a && !unsure[b] && one_colour(&v[a], &v[b], opts) {
                sets.union(a as u32, b as u32);
            }
        }
    }
    for a in (0..n).filter(|&a| unsure[a]) {
        let closest = grid
            .neighbours(a)
            .iter()
            .filter(|&&b| !unsure[b as usize])
            .map(|&b| (colour_difference(&v[a], &v[b as usize]).0, b))
            .min_by(|x, y| x.0.total_cmp(&y.0));
        if let Some((_, b)) = closest {
            sets.union(a as u32, b);
        }
    }
    sets.components()
}

/// Object of every voxel (or [`NO_OBJECT`]) and the number of objects,
/// numbered by first voxel (deterministic; marks are assigned later).
///
/// Touching pieces of different colour stay apart when one rests on the
/// other: at least `object_split_share` of the voxel contacts between them
/// fold in ([`folds_in`]) where the lower piece's face is turned up (within
/// `support_angle` of vertical) under the upper one; a vote over the whole
/// boundary, so that one blurred normal at a corner does not decide it.
/// The upper piece must not reach down to the table (lower than
/// `support_height`): two pieces on the table lie side by side, like the
/// head and handle of a hammer, and a piece fixed to a vertical face (a
/// drawer's handle on its front) rests on nothing, so it stays with it.
/// They also stay apart when both stand on the table `standing_height`
/// tall (with `standing_crease_share` of their contacts a concave crease).
pub fn cluster_objects(grid: &VoxelGrid, opts: &SegmentOptions) -> (Vec<u32>, usize) {
    cluster_objects_on(grid, opts, &[])
}

/// Normal turn at the concave crease between two objects standing side by
/// side, rad (20°).
const STANDING_CREASE: f64 = 20.0 * std::f64::consts::PI / 180.0;

/// Share of a piece's voxels that must have the table's colour for the
/// piece to be table.
const TABLE_PIECE_SHARE: f64 = 0.7;

/// The contacts between two touching pieces, the lower-numbered first.
#[derive(Clone, Copy, Debug, Default)]
struct Contact {
    /// Touching voxel pairs.
    all: usize,
    /// Pairs where the lower-numbered piece rests on the higher, and back.
    low_on_high: usize,
    high_on_low: usize,
    /// Pairs meeting in a concave crease.
    creased: usize,
}

/// What the table says about each voxel (see [`cluster_objects_on`]).
#[derive(Clone, Copy, Debug)]
pub struct OverTable {
    /// Of the table's colour where it lies.
    pub table_colour: bool,
    /// Height over the table's local height, m.
    pub height: f64,
}

/// [`cluster_objects`] with what the table says about each voxel (empty:
/// nothing). A colour piece mostly of the table's colour whose median
/// height over the table is under `flat_height` is table, not an object:
/// a patch of depth noise, a rim, or the halo a stereo camera smears from
/// a tall object onto the table beside it. It is dropped before pieces
/// join, so it neither becomes an object nor glues two objects together.
pub fn cluster_objects_on(
    grid: &VoxelGrid,
    opts: &SegmentOptions,
    over_table: &[OverTable],
) -> (Vec<u32>, usize) {
    let n = grid.voxels.len();
    let (mut piece, pieces) = colour_pieces(grid, opts, over_table);
    let fragment_voxels = fragment_voxels(grid, opts);
    let (pieces, necks) = cut_at_necks(grid, &mut piece, pieces, opts, fragment_voxels);
    let neck_pairs: HashSet<(u32, u32)> =
        necks.iter().map(|&(a, b)| (a.min(b), a.max(b))).collect();
    let mut members: Vec<Vec<OverTable>> = vec![Vec::new(); pieces];
    if !over_table.is_empty() {
        for (a, &p) in piece.iter().enumerate() {
            members[p as usize].push(over_table[a]);
        }
    }
    let is_table: Vec<bool> = members
        .iter_mut()
        .map(|m| {
            if m.is_empty() {
                return false;
            }
            let coloured = m.iter().filter(|o| o.table_colour).count();
            let k = m.len() / 2;
            m.select_nth_unstable_by(k, |a, b| a.height.total_cmp(&b.height));
            coloured as f64 >= TABLE_PIECE_SHARE * m.len() as f64 && m[k].height < opts.flat_height
        })
        .collect();
    let extent = Extent::of_pieces(grid, &piece, pieces);
    let on_table = |p: u32| extent[p as usize].on_table(opts);
    let standing = |p: u32| extent[p as usize].stands(opts);
    let up = opts.support_angle.cos();
    // `a` rests on `b` at this contact: the fold is `b`'s face turned up
    // meeting `a` above it.
    let rests_on = |a: &Voxel, b: &Voxel| {
        b.normal.z >= up && a.centroid.z > b.centroid.z && folds_in(a, b, opts)
    };
    // Two objects standing side by side meet in a concave crease.
    let creased = |a: &Voxel, b: &Voxel| {
        normal_angle(a, b) > STANDING_CREASE && is_concave(a, b, opts.concave_tolerance)
    };
    let mut contacts: HashMap<(u32, u32), Contact> = HashMap::new();
    for a in 0..n {
        for &b in grid.neighbours(a) {
            let (pa, pb) = (piece[a], piece[b as usize]);
            if pa < pb && !is_table[pa as usize] && !is_table[pb as usize] {
                let (va, vb) = (&grid.voxels[a], &grid.voxels[b as usize]);
                let tally = contacts.entry((pa, pb)).or_default();
                tally.all += 1;
                tally.low_on_high += rests_on(va, vb) as usize;
                tally.high_on_low += rests_on(vb, va) as usize;
                tally.creased += creased(va, vb) as usize;
            }
        }
    }
    let big = |p: u32| extent[p as usize].voxels >= fragment_voxels;
    let mut joined = DisjointSets::new(pieces);
    let mut touching = HashSet::new();
    let mut fragment_links = Vec::new();
    let mut signed = Vec::new();
    let mut pairs: Vec<_> = contacts.into_iter().collect();
    pairs.sort_unstable_by_key(|&(key, _)| key);
    for ((p, q), c) in pairs {
        let all = c.all;
        let share = |k: usize| k as f64 >= opts.object_split_share * all as f64;
        let apart = opts.split_touching
            && (neck_pairs.contains(&(p, q))
                || (!on_table(p) && share(c.low_on_high))
                || (!on_table(q) && share(c.high_on_low))
                || (standing(p)
                    && standing(q)
                    && c.creased as f64 >= opts.standing_crease_share * all as f64));
        if apart {
            touching.extend([(p, q), (q, p)]);
        }
        if big(p) == big(q) {
            let weight = if apart { -opts.apart_weight } else { 1.0 };
            signed.push((p, q, weight * all as f64));
        } else if !apart && big(p) {
            fragment_links.push((q, p, all));
        } else if !apart {
            fragment_links.push((p, q, all));
        }
    }
    contract(&mut joined, pieces, &signed);
    let mut never = hold_apart(
        grid,
        &piece,
        &extent,
        &mut joined,
        fragment_voxels,
        &mut fragment_links,
    );
    never.extend(necks);
    attach_fragments(
        &mut joined,
        &extent,
        fragment_voxels,
        &fragment_links,
        &never,
    );
    Bridge::new(
        grid,
        &piece,
        &extent,
        &touching,
        &never,
        &is_table,
        &mut joined,
        opts,
    )
    .gaps(grid, opts.object_gap);
    let (component, count) = joined.components();
    let component: Vec<u32> = piece.iter().map(|&p| component[p as usize]).collect();
    let mut size = vec![0usize; count];
    for &c in &component {
        size[c as usize] += 1;
    }
    for (a, &c) in component.iter().enumerate() {
        if is_table[piece[a] as usize] {
            size[c as usize] = 0;
        }
    }
    let mut renumber = vec![NO_OBJECT; count];
    let mut objects = 0u32;
    for (c, &s) in size.iter().enumerate() {
        if s >= opts.min_object_voxels {
            renumber[c] = objects;
            objects += 1;
        }
    }
    let of_voxel = component.iter().map(|&c| renumber[c as usize]).collect();
    (of_voxel, objects as usize)
}

#[cfg(test)]
mod tests {
    use super::super::test_surfaces::{box_faces, box_points};
    use super::super::voxels::VoxelInput;
    use super::*;
    use nalgebra::{Point3, Vector3};

    #[test]
    fn two_boxes_apart_are_two_objects_and_noise_is_dropped() {
        let mut pts = Vec::new();
        box_points(
            [0.0, 0.0, 0.0],
            [0.05, 0.05, 0.04],
            [0.8, 0.2, 0.2],
            &mut pts,
        );
        box_points(
            [0.1, 0.0, 0.0],
            [0.15, 0.04, 0.03],
            [0.8, 0.2, 0.2],
            &mut pts,
        );
        // A speck of noise far from both.
        for k in 0..5 {
            pts.push(VoxelInput {
                position: Point3::new(0.3, 0.3, 0.01 + k as f64 * 1e-4),
                rgb: [0.5; 3],
                to_camera: Vector3::z(),
            });
        }
        let opts = SegmentOptions::default();
        let (grid, of_input) =
            VoxelGrid::build(&pts, opts.voxel, opts.min_voxel_points, opts.colour_limit());
        let (of_voxel, n) = cluster_objects(&grid, &opts);
        assert_eq!(n, 2);
        let first = of_voxel[of_input[0] as usize];
        let last_box = of_voxel[of_input[of_input.len() - 6] as usize];
        assert_ne!(first, last_box);
        assert_eq!(of_voxel[of_input[of_input.len() - 1] as usize], NO_OBJECT);
    }

    /// Objects of `pts` under the default options, and the object of the
    /// input points `at` (indices into `pts`).
    fn objects_of(pts: &[VoxelInput], at: &[usize]) -> (usize, Vec<u32>) {
        let opts = SegmentOptions::default();
        let (grid, of_input) =
            VoxelGrid::build(pts, opts.voxel, opts.min_voxel_points, opts.colour_limit());
        let (of_voxel, n) = cluster_objects(&grid, &opts);
        (
            n,
            at.iter().map(|&i| of_voxel[of_input[i] as usize]).collect(),
        )
    }

    #[test]
    fn two_standing_boxes_closer_than_the_gap_stay_two_objects_and_a_fragment_joins() {
        let mut pts = Vec::new();
        box_points(
            [0.0, 0.0, 0.0],
            [0.05, 0.05, 0.06],
            [0.8, 0.2, 0.2],
            &mut pts,
        );
        let first = pts.len() - 1;
        box_points(
            [0.062, 0.0, 0.0],
            [0.11, 0.05, 0.07],
            [0.2, 0.3, 0.8],
            &mut pts,
        );
        let second = pts.len() - 1;
        // A flat shard of the red box's colour 12 mm off its −y side, seen
        // apart (30 × 30 mm: an object's size, a fragment's surface).
        box_points(
            [0.01, -0.045, 0.03],
            [0.04, -0.015, 0.032],
            [0.8, 0.2, 0.2],
            &mut pts,
        );
        let shard = pts.len() - 1;
        let (n, of) = objects_of(&pts, &[first, second, shard]);
        assert_eq!(n, 2, "two boxes 12 mm apart, the shard with the red one");
        assert_ne!(of[0], of[1]);
        assert_eq!(of[2], of[0]);
    }

    #[test]
    fn a_sliver_touching_two_objects_joins_only_one() {
        let mut pts = Vec::new();
        box_points(
            [0.0, 0.0, 0.0],
            [0.05, 0.05, 0.06],
            [0.8, 0.2, 0.2],
            &mut pts,
        );
        let first = pts.len() - 1;
        box_points(
            [0.06, 0.0, 0.0],
            [0.11, 0.05, 0.06],
            [0.2, 0.3, 0.8],
            &mut pts,
        );
        let second = pts.len() - 1;
        // A green sliver in the 10 mm between them, off the table: a halo.
        box_points(
            [0.05, 0.0, 0.02],
            [0.06, 0.012, 0.04],
            [0.2, 0.8, 0.2],
            &mut pts,
        );
        let (n, of) = objects_of(&pts, &[first, second]);
        assert_eq!(n, 2);
        assert_ne!(of[0], of[1]);
    }

    #[test]
    fn a_rod_standing_on_a_block_of_another_colour_is_its_own_object() {
        let mut pts = Vec::new();
        box_points(
            [0.0, 0.0, 0.0],
            [0.08, 0.08, 0.04],
            [0.55, 0.38, 0.2],
            &mut pts,
        );
        // The block's top under the rod is hidden.
        pts.retain(|p| {
            let q = p.position;
            !(q.z > 0.039 && (0.035..=0.045).contains(&q.x) && (0.035..=0.045).contains(&q.y))
        });
        box_faces(
            [0.035, 0.035, 0.04],
            [0.045, 0.045, 0.09],
            [0.62, 0.64, 0.68],
            true,
            &mut pts,
        );
        let opts = SegmentOptions::default();
        let (grid, of_input) =
            VoxelGrid::build(&pts, opts.voxel, opts.min_voxel_points, opts.colour_limit());
        let (of_voxel, n) = cluster_objects(&grid, &opts);
        assert_eq!(n, 2, "block and rod");
        let rod_top = pts.iter().position(|p| p.position.z > 0.089).unwrap();
        assert_ne!(
            of_voxel[of_input[0] as usize],
            of_voxel[of_input[rod_top] as usize]
        );
        let same = SegmentOptions {
            split_touching: false,
            ..SegmentOptions::default()
        };
        assert_eq!(cluster_objects(&grid, &same).1, 1);
    }

    /// Two white boxes 20 mm apart, each 60 mm tall, and between their
    /// feet a strip of white at the table's height that the table map calls
    /// the table's colour (the colour camera's blur at an object's foot):
    /// the number of objects, with `table_level` set.
    fn white_boxes_over_a_table_coloured_strip(table_level: f64) -> usize {
        let mut pts = Vec::new();
        let white = [0.9, 0.9, 0.88];
        box_points([0.0, 0.0, 0.0], [0.05, 0.05, 0.06], white, &mut pts);
        box_points([0.07, 0.0, 0.0], [0.12, 0.05, 0.06], white, &mut pts);
        box_points([0.045, 0.0, 0.0], [0.075, 0.02, 0.001], white, &mut pts);
        let opts = SegmentOptions {
            table_level,
            ..SegmentOptions::default()
        };
        let (grid, _) =
            VoxelGrid::build(&pts, opts.voxel, opts.min_voxel_points, opts.colour_limit());
        let over: Vec<OverTable> = grid
            .voxels
            .iter()
            .map(|v| OverTable {
                table_colour: v.centroid.x > 0.05 && v.centroid.x < 0.07,
                height: v.centroid.z,
            })
            .collect();
        cluster_objects_on(&grid, &opts, &over).1
    }

    #[test]
    fn voxels_of_the_table_colour_at_its_height_link_no_two_objects() {
        let level = SegmentOptions::default().table_level;
        assert_eq!(white_boxes_over_a_table_coloured_strip(level), 2);
        assert_eq!(white_boxes_over_a_table_coloured_strip(0.0), 1);
    }

    /// A short orange box on the table and, 5 mm beside it, a teal box
    /// 250 mm tall whose lowest 30 mm are hidden (a bottle behind a mug):
    /// the objects of the two boxes' first points, with `tall_span` set.
    fn bottle_behind_mug(tall_span: f64) -> (usize, Vec<u32>) {
        let mut pts = Vec::new();
        box_points(
            [0.0, 0.0, 0.0],
            [0.06, 0.06, 0.09],
            [0.8, 0.4, 0.2],
            &mut pts,
        );
        let bottle = pts.len();
        box_points(
            [0.065, 0.0, 0.03],
            [0.125, 0.06, 0.25],
            [0.1, 0.5, 0.6],
            &mut pts,
        );
        let opts = SegmentOptions {
            tall_span,
            ..SegmentOptions::default()
        };
        let (grid, of_input) =
            VoxelGrid::build(&pts, opts.voxel, opts.min_voxel_points, opts.colour_limit());
        let (of_voxel, n) = cluster_objects(&grid, &opts);
        (
            n,
            [0, bottle]
                .iter()
                .map(|&i| of_voxel[of_input[i] as usize])
                .collect(),
        )
    }

    #[test]
    fn a_tall_piece_stands_on_the_table_although_its_foot_is_hidden() {
        let (n, of) = bottle_behind_mug(SegmentOptions::default().tall_span);
        assert_eq!(n, 2);
        assert_ne!(of[0], of[1]);
        // Judged by its lowest visible voxel alone, the bottle floats, and
        // the gap pass joins it to the mug.
        let (n, of) = bottle_behind_mug(0.0);
        assert_eq!((n, of[0]), (1, of[1]));
    }

    /// A drawer's steel handle on two posts fixed to its wooden front: the
    /// posts meet the front in concave folds, but rest on nothing.
    #[test]
    fn a_handle_fixed_to_a_vertical_front_is_part_of_its_object() {
        let mut pts = Vec::new();
        box_points(
            [0.0, 0.0, 0.0],
            [0.1, 0.2, 0.2],
            [0.78, 0.7, 0.55],
            &mut pts,
        );
        let steel = [0.5, 0.52, 0.56];
        for y in [0.05, 0.14] {
            box_faces(
                [-0.018, y, 0.1],
                [0.0, y + 0.01, 0.11],
                steel,
                true,
                &mut pts,
            );
        }
        box_faces(
            [-0.03, 0.04, 0.1],
            [-0.018, 0.16, 0.112],
            steel,
            true,
            &mut pts,
        );
        let opts = SegmentOptions::default();
        let (grid, _) =
            VoxelGrid::build(&pts, opts.voxel, opts.min_voxel_points, opts.colour_limit());
        assert_eq!(cluster_objects(&grid, &opts).1, 1);
    }

    #[test]
    fn a_printed_can_standing_in_a_bowl_is_its_own_object() {
        let (pts, can) = super::super::test_surfaces::can_in_bowl();
        // The can's side halfway up (its foot shares voxels with the floor).
        let (n, of) = objects_of(&pts, &[0, can + 44]);
        assert_eq!(n, 2, "the bowl and the can");
        assert_ne!(of[0], of[1]);
    }

    #[test]
    fn a_print_patch_on_a_wide_box_face_stays_with_its_box() {
        let (pts, is_print) = super::super::test_surfaces::box_front_with_print();
        let patch = pts.iter().position(|p| is_print(&p.position)).unwrap();
        let (n, of) = objects_of(&pts, &[0, patch]);
        assert_eq!((n, of[0]), (1, of[1]), "one box");
    }
}
