//! How clusters join after the touching test: fragments attach to one
//! neighbour, and clusters bridge gaps across empty space (see
//! [`super::objects`] for the whole object stage).

use super::disjoint::DisjointSets;
use super::voxels::{Voxel, VoxelGrid};
use super::SegmentOptions;
use std::collections::{HashMap, HashSet};

/// Joins each cluster of fragments (pieces under `fragment_voxels`, joined
/// among themselves) to the one large cluster it touches most, given the
/// `(fragment piece, large piece, contacts)` links: a small piece of table
/// halo or label between two objects then glues neither to the other. A
/// cluster of fragments that is itself as large as a fragment limit is an
/// object's surface broken up by noise (a drill of many colours) and joins
/// every large cluster it touches, as touching pieces do, most contacts
/// first, but never two clusters holding the two pieces of a pair in
/// `never` (the sides of a neck cut), so a marker's cap and label do not
/// join the marker to the box it was cut from.
pub(super) fn attach_fragments(
    joined: &mut DisjointSets,
    pieces: &[Extent],
    fragment_voxels: usize,
    links: &[(u32, u32, usize)],
    never: &[(u32, u32)],
) {
    let group_voxels = fragment_groups(joined, pieces, fragment_voxels);
    let mut contacts: HashMap<(u32, u32), usize> = HashMap::new();
    for &(fragment, large, all) in links {
        let key = (joined.find(fragment), joined.find(large));
        *contacts.entry(key).or_default() += all;
    }
    let mut contacts: Vec<_> = contacts.into_iter().collect();
    contacts.sort_unstable();
    let mut best: HashMap<u32, (usize, u32)> = HashMap::new();
    let mut every = Vec::new();
    for ((group, large), n) in contacts {
        if group_voxels.get(&group).copied().unwrap_or(0) >= fragment_voxels {
            every.push((group, large, n));
        } else {
            let entry = best.entry(group).or_insert((n, large));
            if n > entry.0 {
                *entry = (n, large);
            }
        }
    }
    let mut best: Vec<_> = best.into_iter().map(|(g, (_, l))| (g, l)).collect();
    best.sort_unstable();
    for (group, large) in best {
        joined.union(group, large);
    }
    every.sort_unstable_by(|a, b| b.2.cmp(&a.2).then((a.0, a.1).cmp(&(b.0, b.1))));
    for (group, large, _) in every {
        let (g, l) = (joined.find(group), joined.find(large));
        if !holds_a_pair(joined, never, g, l) {
            joined.union(g, l);
        }
    }
}

/// True when the clusters of roots `a` and `b` in `joined` hold the two
/// pieces of a pair in `pairs`, one each.
fn holds_a_pair(joined: &mut DisjointSets, pairs: &[(u32, u32)], a: u32, b: u32) -> bool {
    pairs.iter().any(|&(p, q)| {
        let (p, q) = (joined.find(p), joined.find(q));
        (p, q) == (a, b) || (p, q) == (b, a)
    })
}

/// Voxels per cluster of fragments (pieces under `fragment_voxels`), by
/// the cluster's root in `joined`.
pub(super) fn fragment_groups(
    joined: &mut DisjointSets,
    pieces: &[Extent],
    fragment_voxels: usize,
) -> HashMap<u32, usize> {
    let mut group_voxels: HashMap<u32, usize> = HashMap::new();
    for (p, n) in pieces.iter().map(|e| e.voxels).enumerate() {
        if n < fragment_voxels {
            *group_voxels.entry(joined.find(p as u32)).or_default() += n;
        }
    }
    group_voxels
}

/// Voxels of `grid` in `fragment_area` of surface: fewer make a fragment.
pub(super) fn fragment_voxels(grid: &VoxelGrid, opts: &SegmentOptions) -> usize {
    (opts.fragment_area / (grid.size * grid.size)).ceil() as usize
}

/// A piece's or a cluster's size and height range.
#[derive(Clone, Copy, Debug)]
pub(super) struct Extent {
    pub(super) voxels: usize,
    /// Lowest and highest voxel centroid over the table, m.
    pub(super) lowest: f64,
    pub(super) highest: f64,
}

impl Extent {
    const EMPTY: Extent = Extent {
        voxels: 0,
        lowest: f64::INFINITY,
        highest: f64::NEG_INFINITY,
    };

    fn add(self, other: Extent) -> Extent {
        Extent {
            voxels: self.voxels + other.voxels,
            lowest: self.lowest.min(other.lowest),
            highest: self.highest.max(other.highest),
        }
    }

    /// The extent of one voxel.
    fn of_voxel(v: &Voxel) -> Extent {
        let z = v.centroid.z;
        Extent {
            voxels: 1,
            lowest: z,
            highest: z,
        }
    }

    /// Extent of each of the `count` pieces (`piece` per voxel of `grid`).
    pub(super) fn of_pieces(grid: &VoxelGrid, piece: &[u32], count: usize) -> Vec<Extent> {
        let mut out = vec![Extent::EMPTY; count];
        for (v, &p) in grid.voxels.iter().zip(piece) {
            out[p as usize] = out[p as usize].add(Extent::of_voxel(v));
        }
        out
    }

    /// Extent of the voxels `voxels` of `grid`.
    pub(super) fn of_voxels(grid: &VoxelGrid, voxels: &[usize]) -> Extent {
        voxels.iter().fold(Extent::EMPTY, |e, &v| {
            e.add(Extent::of_voxel(&grid.voxels[v]))
        })
    }

    /// Reaches down to the table (lower than `support_height`).
    pub(super) fn on_table(&self, opts: &SegmentOptions) -> bool {
        self.lowest < opts.support_height
    }

    /// Stands on the table, `standing_height` tall or taller; or spans
    /// `tall_span` from its lowest to its highest voxel, so it stands on the
    /// table with its foot hidden behind something nearer the camera.
    pub(super) fn stands(&self, opts: &SegmentOptions) -> bool {
        (self.on_table(opts) && self.highest >= opts.standing_height)
            || (opts.tall_span > 0.0 && self.highest - self.lowest >= opts.tall_span)
    }
}

/// The gap-bridging pass: clusters (sets of pieces) joined across empty
/// space, unless both are objects in their own right: larger than a
/// fragment and each standing on the table (two cans side by side).
pub(super) struct Bridge<'a> {
    piece: &'a [u32],
    touching: &'a HashSet<(u32, u32)>,
    /// Pairs of pieces whose clusters never join across a gap: one held
    /// inside the other, or the two sides of a neck cut.
    never: &'a [(u32, u32)],
    is_table: &'a [bool],
    joined: &'a mut DisjointSets,
    /// Extent per cluster root, kept up to date as clusters join.
    clusters: Vec<Extent>,
    /// Clusters with fewer voxels are fragments.
    fragment_voxels: usize,
    opts: &'a SegmentOptions,
}

impl<'a> Bridge<'a> {
    /// The pass over `piece` (colour piece per voxel) after the touching
    /// joins in `joined`; `touching` holds the pairs kept apart on purpose.
    pub(super) fn new(
        grid: &VoxelGrid,
        piece: &'a [u32],
        pieces: &[Extent],
        touching: &'a HashSet<(u32, u32)>,
        never: &'a [(u32, u32)],
        is_table: &'a [bool],
        joined: &'a mut DisjointSets,
        opts: &'a SegmentOptions,
    ) -> Self {
        let mut clusters = vec![Extent::EMPTY; pieces.len()];
        for (p, e) in pieces.iter().enumerate() {
            let root = joined.find(p as u32) as usize;
            clusters[root] = clusters[root].add(*e);
        }
        Bridge {
            piece,
            touching,
            never,
            is_table,
            clusters,
            joined,
            fragment_voxels: fragment_voxels(grid, opts),
            opts,
        }
    }

    /// True when the clusters of roots `a` and `b` hold the two pieces of
    /// a pair in `never`.
    fn never_join(&mut self, a: u32, b: u32) -> bool {
        holds_a_pair(self.joined, self.never, a, b)
    }

    /// True when the cluster of `root` is an object in its own right.
    fn stands_alone(&self, root: u32) -> bool {
        let e = self.clusters[root as usize];
        e.voxels >= self.fragment_voxels && e.stands(self.opts)
    }

    /// Joins clusters with voxel centroids closer than `gap` through empty
    /// space, not both standing alone, closest pairs of pieces first (so the
    /// order does not depend on where the voxels lie: a bowl's wall cut by
    /// a depth hole joins across the hole before a can inside it is weighed
    /// against the bowl). Voxels are bucketed in cells of edge `gap`; only
    /// pairs of pieces met in one cell or two adjacent cells are measured.
    pub(super) fn gaps(&mut self, grid: &VoxelGrid, gap: f64) {
        if gap <= 0.0 {
            return;
        }
        let mut closest = self.closest_pairs(grid, gap);
        closest.sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then((x.1, x.2).cmp(&(y.1, y.2))));
        for (_, p, q) in closest {
            let (rp, rq) = (self.joined.find(p), self.joined.find(q));
            if rp != rq
                && !(self.stands_alone(rp) && self.stands_alone(rq))
                && !self.touching.contains(&(p, q))
                && !self.never_join(rp, rq)
            {
                self.joined.union(rp, rq);
                let root = self.joined.find(rp) as usize;
                self.clusters[root] = self.clusters[rp as usize].add(self.clusters[rq as usize]);
            }
        }
    }

    /// The closest distance between each pair of pieces `(p, q)`, `p < q`,
    /// of different clusters and neither of them table, whose voxel
    /// centroids come closer than `gap`.
    fn closest_pairs(&mut self, grid: &VoxelGrid, gap: f64) -> Vec<(f64, u32, u32)> {
        let cell = |v: &Voxel| {
            let c = v.centroid;
            [
                (c.x / gap).floor() as i32,
                (c.y / gap).floor() as i32,
                (c.z / gap).floor() as i32,
            ]
        };
        let piece = self.piece;
        let mut cells: HashMap<[i32; 3], Vec<u32>> = HashMap::new();
        for (i, v) in grid.voxels.iter().enumerate() {
            if !self.is_table[piece[i] as usize] {
                cells.entry(cell(v)).or_default().push(i as u32);
            }
        }
        let root: Vec<u32> = (0..self.clusters.len() as u32)
            .map(|p| self.joined.find(p))
            .collect();
        let mut closest: HashMap<(u32, u32), f64> = HashMap::new();
        for (k, a) in &cells {
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let other = [k[0] + dx, k[1] + dy, k[2] + dz];
                        // Each unordered pair of cells once.
                        if other < *k {
                            continue;
                        }
                        let Some(b) = cells.get(&other) else {
                            continue;
                        };
                        for &u in a {
                            let pu = piece[u as usize];
                            for &w in b {
                                let pw = piece[w as usize];
                                if root[pu as usize] == root[pw as usize] {
                                    continue;
                                }
                                let d = (grid.voxels[u as usize].centroid
                                    - grid.voxels[w as usize].centroid)
                                    .norm();
                                if d < gap {
                                    let entry =
                                        closest.entry((pu.min(pw), pu.max(pw))).or_insert(d);
                                    *entry = entry.min(d);
                                }
                            }
                        }
                    }
                }
            }
        }
        closest.into_iter().map(|((p, q), d)| (d, p, q)).collect()
    }
}
