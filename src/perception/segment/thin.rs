//! Thin limbs of a part: the paper's aspect rule applied inside a region.
//!
//! Region growing joins a rod to a flat face of the same colour when the
//! normals turn gradually where they meet (a spoon's handle and its bowl).
//! Each region is therefore flattened onto its own best-fit plane as a
//! footprint of voxel-sized cells, and opened (eroded, then dilated) with
//! a disc of radius `thin_radius`: what the opening removes is narrower
//! than the disc. A removed piece becomes a part of its own when it is
//! long (aspect of its footprint above `thin_aspect`), holds at least
//! `min_part_area`, and touches the opened core along a short stretch
//! only, so the fringe an opening shaves off a round face stays put.

use super::disjoint::DisjointSets;
use super::objects::region_members;
use super::voxels::VoxelGrid;
use super::SegmentOptions;
use crate::perception::plane::principal_axes;
use nalgebra::Point3;

/// A footprint: a bitmap of cells over the region's plane.
struct Footprint {
    width: usize,
    height: usize,
    cells: Vec<bool>,
}

impl Footprint {
    fn at(&self, x: i64, y: i64) -> bool {
        x >= 0
            && y >= 0
            && (x as usize) < self.width
            && (y as usize) < self.height
            && self.cells[y as usize * self.width + x as usize]
    }

    /// Cells whose whole disc of `r` cells is set (`all`) or with any set
    /// cell within `r` (`!all`): erosion and dilation.
    fn morph(&self, r: i64, all: bool) -> Footprint {
        let mut cells = vec![false; self.cells.len()];
        for y in 0..self.height as i64 {
            for x in 0..self.width as i64 {
                let mut hit = all;
                'disc: for dy in -r..=r {
                    for dx in -r..=r {
                        if dx * dx + dy * dy > r * r {
                            continue;
                        }
                        if self.at(x + dx, y + dy) != all {
                            hit = !all;
                            break 'disc;
                        }
                    }
                }
                cells[y as usize * self.width + x as usize] = hit;
            }
        }
        Footprint {
            width: self.width,
            height: self.height,
            cells,
        }
    }
}

/// Splits the thin limbs off every region of `region` (ids below `count`);
/// new regions take ids from `count` up. Returns the new region count.
pub fn split_thin(
    grid: &VoxelGrid,
    object_of: &[u32],
    region: &mut [u32],
    count: usize,
    opts: &SegmentOptions,
) -> usize {
    let radius = (opts.thin_radius / grid.size).round() as i64;
    if radius < 1 {
        return count;
    }
    let members = region_members(object_of, region, count);
    let mut next = count as u32;
    for m in members
        .iter()
        .filter(|m| m.len() >= 3 * opts.min_part_voxels(grid.size))
    {
        for limb in limbs(grid, m, radius, opts) {
            for a in limb {
                region[a] = next;
            }
            next += 1;
        }
    }
    next as usize
}

/// The thin limbs of one region, as lists of its voxels.
fn limbs(grid: &VoxelGrid, m: &[usize], radius: i64, opts: &SegmentOptions) -> Vec<Vec<usize>> {
    let points: Vec<Point3<f64>> = m.iter().map(|&a| grid.voxels[a].centroid).collect();
    let idx: Vec<usize> = (0..points.len()).collect();
    let Some((centre, e)) = principal_axes(&points, &idx) else {
        return Vec::new();
    };
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| e.eigenvalues[j].total_cmp(&e.eigenvalues[i]));
    let (u, v) = (
        e.eigenvectors.column(order[0]),
        e.eigenvectors.column(order[1]),
    );
    let size = grid.size;
    let uv: Vec<(f64, f64)> = points
        .iter()
        .map(|p| ((p - centre).dot(&u) / size, (p - centre).dot(&v) / size))
        .collect();
    let pad = radius + 1;
    let x0 = uv.iter().map(|c| c.0.floor()).fold(f64::INFINITY, f64::min) as i64 - pad;
    let y0 = uv.iter().map(|c| c.1.floor()).fold(f64::INFINITY, f64::min) as i64 - pad;
    let x1 = uv
        .iter()
        .map(|c| c.0.floor())
        .fold(f64::NEG_INFINITY, f64::max) as i64
        + pad;
    let y1 = uv
        .iter()
        .map(|c| c.1.floor())
        .fold(f64::NEG_INFINITY, f64::max) as i64
        + pad;
    let (width, height) = ((x1 - x0 + 1) as usize, (y1 - y0 + 1) as usize);
    // A region far longer than any limb needs is not worth a bitmap.
    if width * height > 1 << 16 {
        return Vec::new();
    }
    let cell_of: Vec<usize> = uv
        .iter()
        .map(|c| (c.1.floor() as i64 - y0) as usize * width + (c.0.floor() as i64 - x0) as usize)
        .collect();
    let mut foot = Footprint {
        width,
        height,
        cells: vec![false; width * height],
    };
    for &c in &cell_of {
        foot.cells[c] = true;
    }
    // Close pinholes of missing depth first, so they do not eat the core.
    let foot = foot.morph(1, false).morph(1, true);
    let core = foot.morph(radius, true).morph(radius, false);
    // Connected pieces of what the opening removed (8-neighbourhood).
    let thin = |i: usize| foot.cells[i] && !core.cells[i];
    let mut sets = DisjointSets::new(width * height);
    for y in 0..height {
        for x in 0..width {
            let i = y * width + x;
            if !thin(i) {
                continue;
            }
            for (dx, dy) in [(1i64, 0i64), (-1, 1), (0, 1), (1, 1)] {
                let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                if nx >= 0 && (nx as usize) < width && (ny as usize) < height {
                    let j = ny as usize * width + nx as usize;
                    if thin(j) {
                        sets.union(i as u32, j as u32);
                    }
                }
            }
        }
    }
    let core_voxels = cell_of.iter().filter(|&&c| core.cells[c]).count();
    if core_voxels < opts.min_part_voxels(grid.size) {
        return Vec::new();
    }
    let mut pieces: std::collections::BTreeMap<u32, Vec<usize>> = Default::default();
    for (k, &c) in cell_of.iter().enumerate() {
        if thin(c) {
            pieces.entry(sets.find(c as u32)).or_default().push(k);
        }
    }
    let mut out = Vec::new();
    for (root, ks) in pieces {
        if ks.len() < opts.min_part_voxels(grid.size) {
            continue;
        }
        // Cells of the piece, and those of them next to the core.
        let (mut cells, mut contact) = (0usize, 0usize);
        for i in (0..width * height).filter(|&i| thin(i) && sets.find(i as u32) == root) {
            cells += 1;
            let (x, y) = ((i % width) as i64, (i / width) as i64);
            let touches = [(1, 0), (-1, 0), (0, 1), (0, -1)].iter().any(|(dx, dy)| {
                let (nx, ny) = (x + dx, y + dy);
                nx >= 0
                    && ny >= 0
                    && (nx as usize) < width
                    && (ny as usize) < height
                    && core.cells[ny as usize * width + nx as usize]
            });
            contact += touches as usize;
        }
        let piece: Vec<Point3<f64>> = ks.iter().map(|&k| points[k]).collect();
        let all: Vec<usize> = (0..piece.len()).collect();
        let Some((_, pe)) = principal_axes(&piece, &all) else {
            continue;
        };
        let mut l: Vec<f64> = pe.eigenvalues.iter().map(|x| x.max(0.0)).collect();
        l.sort_by(|a, b| b.total_cmp(a));
        let aspect = (l[0] / l[1].max(1e-12)).sqrt();
        if aspect > opts.thin_aspect && (contact as f64) < opts.thin_contact * cells as f64 {
            out.push(ks.iter().map(|&k| m[k]).collect());
        }
    }
    out
}
