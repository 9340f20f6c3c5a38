//! Colour pieces cut at narrow necks: two objects side by side that one
//! colour piece holds because a real camera blurs the colour between them
//! (a red lid, an orange seam and a yellow brick beside it, in steps under
//! the colour limit) and smears depth across the gap between them.
//!
//! A piece's voxels are gathered into cells twice the voxel's size, and the
//! cells' graph is cut where it is narrowest: the sweep over the Fiedler
//! vector of its normalized Laplacian, keeping the cut of lowest
//! conductance (the normalized cut of Shi and Malik, found the Cheeger
//! way). The cut is taken only when it is narrow (conductance under
//! `neck_conductance`), the two sides' mean colours differ by more than
//! `object_chroma`, and both sides stand on the table or lie on it, one at
//! least standing: a piece of a mug's rim or a box's top never qualifies,
//! since it does not reach the table. Each side may be cut once more.

use super::joins::Extent;
use super::voxels::{rgb_difference, VoxelGrid};
use super::SegmentOptions;
use nalgebra::{DMatrix, SymmetricEigen};
use std::collections::HashMap;

/// Lanczos steps for the Fiedler vector of a piece's cell graph. On the
/// real frames 40 and 60 steps cut the same necks and 25 miss them.
const LANCZOS_STEPS: usize = 50;

/// How many times a piece may be cut in turn (a side cut again).
const CUT_DEPTH: usize = 2;

/// Cuts the colour pieces of `grid` (`piece` per voxel, `count` of them)
/// at necks and returns the new count and the pairs of pieces each cut
/// keeps apart (the side cut off has a new number; pairs kept apart from a
/// piece before it was cut are kept apart from both its sides).
pub(super) fn cut_at_necks(
    grid: &VoxelGrid,
    piece: &mut [u32],
    count: usize,
    opts: &SegmentOptions,
    fragment_voxels: usize,
) -> (usize, Vec<(u32, u32)>) {
    if opts.neck_conductance <= 0.0 {
        return (count, Vec::new());
    }
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); count];
    for (v, &p) in piece.iter().enumerate() {
        members[p as usize].push(v);
    }
    let mut apart: Vec<(u32, u32)> = Vec::new();
    let mut next = count as u32;
    let mut queue: Vec<(u32, Vec<usize>, usize)> = members
        .into_iter()
        .enumerate()
        .filter(|(_, m)| m.len() >= 2 * fragment_voxels)
        .map(|(p, m)| (p as u32, m, 0))
        .collect();
    while let Some((p, voxels, depth)) = queue.pop() {
        if depth >= CUT_DEPTH || voxels.len() < 2 * fragment_voxels {
            continue;
        }
        let Some((kept, cut)) = neck_cut(grid, &voxels, opts, fragment_voxels) else {
            continue;
        };
        let q = next;
        next += 1;
        for &v in &cut {
            piece[v] = q;
        }
        let inherited: Vec<(u32, u32)> = apart
            .iter()
            .filter_map(|&(a, b)| (a == p).then_some(b).or((b == p).then_some(a)))
            .map(|other| (q, other))
            .collect();
        apart.extend(inherited);
        apart.push((p, q));
        queue.push((p, kept, depth + 1));
        queue.push((q, cut, depth + 1));
    }
    (next as usize, apart)
}

/// The cut of `voxels` (one piece) at its narrowest neck, as the voxels
/// kept and the voxels cut off, when it passes the tests of the module
/// doc.
fn neck_cut(
    grid: &VoxelGrid,
    voxels: &[usize],
    opts: &SegmentOptions,
    fragment_voxels: usize,
) -> Option<(Vec<usize>, Vec<usize>)> {
    let whole = Extent::of_voxels(grid, voxels);
    if !whole.stands(opts) || !may_differ(grid, voxels, fragment_voxels, opts.object_chroma) {
        return None;
    }
    let cells = CellGraph::new(grid, voxels);
    let fiedler = cells.fiedler()?;
    let side = cells.sweep(&fiedler, fragment_voxels, opts.neck_conductance)?;
    let (mut kept, mut cut) = (Vec::new(), Vec::new());
    for (&v, &c) in voxels.iter().zip(&cells.cell_of) {
        if side[c] {
            cut.push(v);
        } else {
            kept.push(v);
        }
    }
    let (a, b) = (
        Extent::of_voxels(grid, &kept),
        Extent::of_voxels(grid, &cut),
    );
    let grounded = |e: &Extent| e.on_table(opts) || e.stands(opts);
    let colours_differ =
        rgb_difference(&grid.mean_rgb(&kept), &grid.mean_rgb(&cut)).0 > opts.object_chroma;
    (grounded(&a) && grounded(&b) && (a.stands(opts) || b.stands(opts)) && colours_differ)
        .then_some((kept, cut))
}

/// False when no two sides of `voxels`, each of `min_voxels` or more, can
/// have mean colours more than `limit` apart in chromaticity, so the piece
/// need not be cut at all.
///
/// A side's mean colour has the brightness-weighted mean of its voxels'
/// chromaticities `x` (weights `w`, total `W`, mean `μ`, spread
/// `σ² = Σ w |x − μ|² / W`). For the lighter side `A`, by Cauchy–Schwarz,
/// `|m_A − μ| ≤ σ √(W / W_A)`, and `|m_A − m_B| = |m_A − μ| W / W_B ≤
/// 2σ √(W / W_A)`; `W_A` is at least the weight of the `min_voxels`
/// darkest voxels.
fn may_differ(grid: &VoxelGrid, voxels: &[usize], min_voxels: usize, limit: f64) -> bool {
    let weighted: Vec<(f64, [f64; 3])> = voxels
        .iter()
        .map(|&v| {
            let c = grid.voxels[v].rgb;
            let w = c[0] + c[1] + c[2] + 1e-3;
            (w, c.map(|x| x / w))
        })
        .collect();
    let total: f64 = weighted.iter().map(|e| e.0).sum();
    let mut mean = [0.0; 3];
    for (w, x) in &weighted {
        for k in 0..3 {
            mean[k] += w * x[k] / total;
        }
    }
    let spread = (weighted
        .iter()
        .map(|(w, x)| w * (0..3).map(|k| (x[k] - mean[k]).powi(2)).sum::<f64>())
        .sum::<f64>()
        / total)
        .sqrt();
    let mut weights: Vec<f64> = weighted.iter().map(|e| e.0).collect();
    let k = min_voxels.min(weights.len()).saturating_sub(1);
    weights.select_nth_unstable_by(k, f64::total_cmp);
    let lightest: f64 = weights[..=k].iter().sum();
    // The bound is exact (the 1e-3 above is the one `rgb_difference` adds);
    // a 10 % margin keeps rounding from deciding.
    2.0 * spread * (total / lightest.max(1e-12)).sqrt() > 0.9 * limit
}

/// A piece's voxels gathered into cells of twice the voxel's edge: the
/// weight between two cells is the number of touching voxel pairs across
/// them, and each cell's volume counts all its voxels' contacts (those
/// inside the cell too), as on the voxel graph itself.
struct CellGraph {
    /// Cell of each of the piece's voxels, in the order given.
    cell_of: Vec<usize>,
    /// Voxels per cell.
    size: Vec<usize>,
    /// Per cell: (other cell, weight, weight over √(both volumes)).
    edges: Vec<Vec<(usize, f64, f64)>>,
    /// Per cell: the share of its volume inside it (`S / D`).
    inside: Vec<f64>,
    volume: Vec<f64>,
}

impl CellGraph {
    fn new(grid: &VoxelGrid, voxels: &[usize]) -> CellGraph {
        let edge = 2.0 * grid.size;
        let key = |v: usize| {
            let c = grid.voxels[v].centroid;
            [c.x, c.y, c.z].map(|x| (x / edge).floor() as i32)
        };
        let mut index: HashMap<[i32; 3], usize> = HashMap::new();
        let cell_of: Vec<usize> = voxels
            .iter()
            .map(|&v| {
                let n = index.len();
                *index.entry(key(v)).or_insert(n)
            })
            .collect();
        let cells = index.len();
        // `voxels` is in ascending order (members are gathered by index,
        // and a cut keeps their order), so membership is a binary search.
        debug_assert!(voxels.windows(2).all(|w| w[0] < w[1]));
        let mut pairs: Vec<(usize, usize)> = Vec::new();
        let mut volume = vec![0.0; cells];
        let mut size = vec![0usize; cells];
        for (i, &v) in voxels.iter().enumerate() {
            size[cell_of[i]] += 1;
            for &u in grid.neighbours(v) {
                let Ok(j) = voxels.binary_search(&(u as usize)) else {
                    continue;
                };
                volume[cell_of[i]] += 1.0;
                let (a, b) = (cell_of[i], cell_of[j]);
                if a < b {
                    pairs.push((a, b));
                }
            }
        }
        pairs.sort_unstable();
        let mut edges = vec![Vec::new(); cells];
        let mut inside: Vec<f64> = volume.clone();
        for run in pairs.chunk_by(|x, y| x == y) {
            let ((a, b), w) = (run[0], run.len() as f64);
            let scale = (volume[a] * volume[b]).max(1e-12).sqrt();
            edges[a].push((b, w, w / scale));
            edges[b].push((a, w, w / scale));
            inside[a] -= w;
            inside[b] -= w;
        }
        let inside = inside
            .iter()
            .zip(&volume)
            .map(|(s, d)| s / d.max(1e-12))
            .collect();
        CellGraph {
            cell_of,
            size,
            edges,
            inside,
            volume,
        }
    }

    /// `D^-1/2 (W + S) D^-1/2 x`, with `S` the contacts inside each cell
    /// (the volume not spent on edges to other cells).
    fn apply(&self, x: &[f64], out: &mut [f64]) {
        for (c, o) in out.iter_mut().enumerate() {
            let mut acc = self.inside[c] * x[c];
            for &(k, _, normalized) in &self.edges[c] {
                acc += normalized * x[k];
            }
            *o = acc;
        }
    }

    /// The Fiedler vector of the normalized Laplacian, scaled back by
    /// `D^-1/2` for the sweep: Lanczos with full reorthogonalization on
    /// the normalized adjacency, orthogonal to its top eigenvector.
    fn fiedler(&self) -> Option<Vec<f64>> {
        let n = self.volume.len();
        if n < 3 {
            return None;
        }
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let top: Vec<f64> = self.volume.iter().map(|d| d.sqrt()).collect();
        let norm = dot(&top, &top).sqrt();
        if norm < 1e-12 {
            return None;
        }
        let top: Vec<f64> = top.iter().map(|x| x / norm).collect();
        let orthogonalize = |w: &mut Vec<f64>, basis: &[Vec<f64>]| {
            for q in std::iter::once(&top).chain(basis) {
                let k = dot(w, q);
                w.iter_mut().zip(q).for_each(|(x, y)| *x -= k * y);
            }
        };
        // A fixed, irregular start (no symmetry of the piece to align with).
        let mut q: Vec<f64> = (0..n)
            .map(|i| ((i as u64).wrapping_mul(2_654_435_761) % 1000) as f64 / 1000.0 - 0.5)
            .collect();
        orthogonalize(&mut q, &[]);
        let norm = dot(&q, &q).sqrt();
        if norm < 1e-12 {
            return None;
        }
        q.iter_mut().for_each(|x| *x /= norm);
        let steps = LANCZOS_STEPS.min(n - 1);
        let (mut basis, mut alpha, mut beta) = (vec![q], Vec::new(), Vec::new());
        let mut w = vec![0.0; n];
        for j in 0..steps {
            self.apply(&basis[j], &mut w);
            alpha.push(dot(&w, &basis[j]));
            let mut next = w.clone();
            orthogonalize(&mut next, &basis);
            let b = dot(&next, &next).sqrt();
            if b < 1e-10 || j + 1 == steps {
                break;
            }
            beta.push(b);
            basis.push(next.iter().map(|x| x / b).collect());
        }
        let k = alpha.len();
        let t = DMatrix::from_fn(k, k, |i, j| match i.abs_diff(j) {
            0 => alpha[i],
            1 => beta[i.min(j)],
            _ => 0.0,
        });
        let eigen = SymmetricEigen::new(t);
        let best = (0..k).max_by(|&a, &b| eigen.eigenvalues[a].total_cmp(&eigen.eigenvalues[b]))?;
        let y = eigen.eigenvectors.column(best);
        let mut u = vec![0.0; n];
        for (i, q) in basis.iter().take(k).enumerate() {
            u.iter_mut().zip(q).for_each(|(x, v)| *x += y[i] * v);
        }
        Some(
            u.iter()
                .zip(&self.volume)
                .map(|(x, d)| x / d.max(1e-12).sqrt())
                .collect(),
        )
    }

    /// The side (per cell) of the sweep cut of lowest conductance along
    /// `order_by`, both sides holding `min_voxels` or more, if it is under
    /// `limit`.
    fn sweep(&self, order_by: &[f64], min_voxels: usize, limit: f64) -> Option<Vec<bool>> {
        let n = order_by.len();
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| order_by[a].total_cmp(&order_by[b]).then(a.cmp(&b)));
        let total_volume: f64 = self.volume.iter().sum();
        let total_voxels: usize = self.size.iter().sum();
        let mut inside = vec![false; n];
        let (mut cut, mut volume, mut voxels) = (0.0, 0.0, 0usize);
        let mut best: Option<(f64, usize)> = None;
        for (k, &c) in order.iter().enumerate().take(n - 1) {
            for &(other, w, _) in &self.edges[c] {
                cut += if inside[other] { -w } else { w };
            }
            inside[c] = true;
            volume += self.volume[c];
            voxels += self.size[c];
            if voxels < min_voxels || total_voxels - voxels < min_voxels {
                continue;
            }
            let conductance = cut / volume.min(total_volume - volume).max(1e-12);
            if best.is_none_or(|(b, _)| conductance < b) {
                best = Some((conductance, k));
            }
        }
        let (conductance, k) = best?;
        if conductance >= limit {
            return None;
        }
        let mut side = vec![false; n];
        for &c in &order[..=k] {
            side[c] = true;
        }
        Some(side)
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_surfaces::box_points;
    use super::super::voxels::VoxelInput;
    use super::*;
    use nalgebra::{Point3, Vector3};

    /// A yellow block (raised `lift` off the table) and a pink box
    /// standing 10 mm beside it, and between their tops a strip 5 mm wide
    /// whose colour steps from yellow to pink (a real camera's blur and
    /// flying pixels across the gap).
    fn block_and_box_bridged(lift: f64) -> Vec<VoxelInput> {
        let (yellow, pink) = ([0.8, 0.7, 0.2], [0.7, 0.35, 0.4]);
        let mut pts = Vec::new();
        box_points(
            [0.0, 0.0, lift],
            [0.04, 0.04, lift + 0.05],
            yellow,
            &mut pts,
        );
        box_points([0.05, 0.0, 0.0], [0.11, 0.06, 0.065], pink, &mut pts);
        let (from, to) = (lift + 0.05, 0.065);
        for i in 0..=10 {
            let t = i as f32 / 10.0;
            let rgb = [0, 1, 2].map(|c| yellow[c] * (1.0 - t) + pink[c] * t);
            for k in 0..=5 {
                pts.push(VoxelInput {
                    position: Point3::new(
                        0.04 + i as f64 * 0.001,
                        0.01 + k as f64 * 0.001,
                        from + (to - from) * t as f64,
                    ),
                    rgb,
                    to_camera: Vector3::z(),
                });
            }
        }
        pts
    }

    /// The pieces of `pts` after the neck cuts, with `neck_conductance`
    /// set: their number before and after the cuts, and whether the first
    /// point (the block's) and the box's last lie in pieces kept apart.
    fn cuts(pts: &[VoxelInput], neck_conductance: f64) -> (usize, usize, bool) {
        let opts = SegmentOptions {
            neck_conductance,
            ..SegmentOptions::default()
        };
        let (grid, of_input) =
            VoxelGrid::build(pts, opts.voxel, opts.min_voxel_points, opts.colour_limit());
        let mut sets = super::super::disjoint::DisjointSets::new(grid.voxels.len());
        for a in 0..grid.voxels.len() {
            for &b in grid.neighbours(a) {
                let (chroma, brightness) = super::super::voxels::colour_difference(
                    &grid.voxels[a],
                    &grid.voxels[b as usize],
                );
                if chroma <= opts.object_chroma && brightness <= opts.object_brightness {
                    sets.union(a as u32, b);
                }
            }
        }
        let (mut piece, count) = sets.components();
        let fragment = super::super::joins::fragment_voxels(&grid, &opts);
        let (after, apart) = cut_at_necks(&grid, &mut piece, count, &opts, fragment);
        // The strip's 66 points come last; the box's last point before them.
        let (first, last) = (
            piece[of_input[0] as usize],
            piece[of_input[pts.len() - 1 - 66] as usize],
        );
        let kept_apart = apart.contains(&(first, last)) || apart.contains(&(last, first));
        (count, after, kept_apart)
    }

    #[test]
    fn two_objects_bridged_by_blurred_colour_are_cut_apart() {
        let pts = block_and_box_bridged(0.0);
        let (count, after, apart) = cuts(&pts, SegmentOptions::default().neck_conductance);
        assert_eq!(count, 1, "one colour piece: the strip chains the colours");
        assert_eq!(after, 2);
        assert!(apart, "the block and the box are kept apart");
        assert_eq!(cuts(&pts, 0.0).1, 1, "no cut with the rule off");
    }

    #[test]
    fn a_side_that_does_not_reach_the_table_is_not_cut_off() {
        // The same, but the block hangs 60 mm over the table: a part of one
        // object (a lid, a rim), not an object standing beside another.
        let pts = block_and_box_bridged(0.06);
        let (count, after, _) = cuts(&pts, SegmentOptions::default().neck_conductance);
        assert_eq!((count, after), (1, 1));
    }

    #[test]
    fn the_colour_bound_rules_out_a_piece_of_one_colour_only() {
        let mut pts = Vec::new();
        box_points(
            [0.0, 0.0, 0.0],
            [0.06, 0.06, 0.06],
            [0.7, 0.35, 0.4],
            &mut pts,
        );
        let opts = SegmentOptions::default();
        // The bound over all voxels of `pts`, for sides of 80 voxels.
        let bound = |pts: &[VoxelInput]| {
            let (grid, _) =
                VoxelGrid::build(pts, opts.voxel, opts.min_voxel_points, opts.colour_limit());
            let all: Vec<usize> = (0..grid.voxels.len()).collect();
            may_differ(&grid, &all, 80, opts.object_chroma)
        };
        assert!(!bound(&pts));
        // The bridged block and box, two colours: a cut may part them.
        assert!(bound(&block_and_box_bridged(0.0)));
    }
}
