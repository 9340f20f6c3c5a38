//! The table as a map, learned from the pixels on it: its extent, its local
//! height, its local colour and its depth noise.
//!
//! A real depth camera's error on a flat table is not independent per
//! pixel: it comes in blobs of 5–20 px, about twice as large as a D435's
//! data sheet says, and the table itself bows by a few millimetres. One
//! global height threshold lets whole blobs of table through. So the table
//! is described locally, from the pixels within `band` of the fitted plane:
//! - **extent**: the convex hull of the largest connected patch of table
//!   cells (2 cm). Nothing outside it (floor, walls, a chair, a robot's
//!   mount, a table behind) can stand on the table;
//! - **height**: a low quantile of the band pixels' heights per 6 cm cell,
//!   smoothed, so a bow or a tilt of the fit is not read as an object;
//! - **colour**: per cell, the median chromaticity of the table and its spread
//!   (wood grain), so "a flat patch at table height with the table's
//!   colour is table"; learned from the pixels no higher than 1σ over the
//!   local height, so a blade lying flat inside the band does not make its
//!   own colour the table's;
//! - **noise**: the scale of the depth error relative to the D435 model,
//!   measured on the table's own residuals (a robust MAD estimate).

use crate::perception::parts::quantile;
use crate::perception::rect::convex_hull;
use nalgebra::Point3;
use rayon::prelude::*;

/// Edge of an extent cell, m.
const EXTENT_CELL: f64 = 0.02;
/// Edge of a height and colour cell, m.
const MAP_CELL: f64 = 0.06;
/// Fewest band pixels that make an extent cell table.
const MIN_EXTENT_PIXELS: u32 = 2;
/// Fewest band pixels behind a cell's height and colour.
const MIN_MAP_PIXELS: usize = 6;
/// Quantile of a cell's band heights taken as its table height: below the
/// median, so a low object over part of a cell does not lift the table.
const HEIGHT_QUANTILE: f64 = 0.4;
/// Smallest chromaticity distance from the table's median colour that
/// excludes an extent cell.
const EXTENT_CHROMA: f64 = 0.04;
/// Highest residual over the local height, in σ, of a pixel whose colour
/// the table's colour is learned from: one σ keeps eight in ten table
/// pixels and about one in ten of a blade lying 2.5σ high (half a σ
/// kept fewer still, but cost the real frames of `copac bench real` one
/// more merge and one more spurious object).
const SURE_ABOVE: f64 = 1.0;
/// Largest half-width of the map, m (a table is not larger).
const MAX_HALF_WIDTH: f64 = 3.0;

/// Fewest pixels a whole-table statistic (the median position, the
/// table's colour and its spread, the noise scale) is taken over: a
/// quantile of 30 000 is within a few tenths of a percent of that of all,
/// and each selection over all 100 000–140 000 band pixels of two cameras
/// cost a millisecond.
const STATISTICS_SAMPLE: usize = 30_000;

/// Every how many pixels a whole-table statistic reads.
fn statistics_stride(pixels: usize) -> usize {
    (pixels / STATISTICS_SAMPLE).max(1)
}

/// One table pixel for the map: table-frame position, colour, depth.
#[derive(Clone, Copy, Debug)]
pub struct TablePixel {
    pub x: f64,
    pub y: f64,
    pub height: f64,
    pub chroma: [f64; 2],
    pub depth: f64,
}

/// Chromaticity (r, g share of r + g + b) of an RGB colour in 0–1.
pub fn chromaticity(rgb: [f32; 3]) -> [f64; 2] {
    let s = (rgb[0] + rgb[1] + rgb[2]) as f64 + 1e-3;
    [rgb[0] as f64 / s, rgb[1] as f64 / s]
}

/// A regular grid over the map's bounds.
#[derive(Clone, Debug)]
pub(super) struct Grid {
    pub(super) x0: f64,
    pub(super) y0: f64,
    pub(super) cell: f64,
    pub(super) nx: usize,
    pub(super) ny: usize,
}

impl Grid {
    // Cell coordinates are truncated, not floored: the same for the
    // non-negative ones kept (a cast saturates, NaN casts to 0), and no
    // call into libm's `floor` per pixel.
    pub(super) fn cell_of(&self, x: f64, y: f64) -> Option<usize> {
        let (i, j) = self.coords(x, y);
        self.cell_at(i, j)
    }
    /// The cell at grid coordinates ([`Grid::coords`]), if inside.
    fn cell_at(&self, i: f64, j: f64) -> Option<usize> {
        (i >= 0.0 && j >= 0.0 && (i as usize) < self.nx && (j as usize) < self.ny)
            .then(|| j as usize * self.nx + i as usize)
    }
    /// (x, y) in cells from the grid's corner.
    pub(super) fn coords(&self, x: f64, y: f64) -> (f64, f64) {
        ((x - self.x0) / self.cell, (y - self.y0) / self.cell)
    }
    /// The cell at finite grid coordinates, or the nearest edge cell.
    fn clamped_cell(&self, u: f64, v: f64) -> usize {
        let i = (u.max(0.0) as i32 as usize).min(self.nx - 1);
        let j = (v.max(0.0) as i32 as usize).min(self.ny - 1);
        j * self.nx + i
    }
    /// The cell of (x, y), or the nearest edge cell when it is outside.
    fn nearest_cell(&self, x: f64, y: f64) -> usize {
        let i = (((x - self.x0) / self.cell) as usize).min(self.nx - 1);
        let j = (((y - self.y0) / self.cell) as usize).min(self.ny - 1);
        j * self.nx + i
    }
    pub(super) fn centre(&self, c: usize) -> (f64, f64) {
        (
            self.x0 + ((c % self.nx) as f64 + 0.5) * self.cell,
            self.y0 + ((c / self.nx) as f64 + 0.5) * self.cell,
        )
    }
    /// 8-neighbours of cell `c`.
    fn neighbours(&self, c: usize) -> impl Iterator<Item = usize> + '_ {
        let (i, j) = ((c % self.nx) as i64, (c / self.nx) as i64);
        (-1i64..=1)
            .flat_map(move |dj| (-1i64..=1).map(move |di| (i + di, j + dj)))
            .filter(move |&(a, b)| {
                (a, b) != (i, j) && a >= 0 && b >= 0 && a < self.nx as i64 && b < self.ny as i64
            })
            .map(move |(a, b)| b as usize * self.nx + a as usize)
    }
}

/// The learned table (see the module docs).
#[derive(Clone, Debug)]
pub struct TableMap {
    /// Edges of the convex hull of the table's extent (counter-clockwise,
    /// table frame): a point on it and the unit inward normal.
    hull: Vec<((f64, f64), (f64, f64))>,
    grid: Grid,
    /// Table height per map cell, m.
    height: Vec<f64>,
    /// The lowest of `height`, m, over all cells and per cell over its
    /// 3×3 neighbourhood.
    lowest: f64,
    lowest_near: Vec<f64>,
    /// Mean chromaticity and its spread (RMS distance) per map cell.
    chroma: Vec<([f64; 2], f64)>,
    /// Depth error relative to the D435 model (≥ 1).
    pub noise_scale: f64,
}

impl TableMap {
    /// Learns the map from the pixels within the band of the plane. None
    /// when there are too few to say anything (then the plane is all).
    pub fn learn(pixels: &[TablePixel], sigma: impl Fn(f64) -> f64 + Sync) -> Option<TableMap> {
        Self::learn_with(pixels, sigma, SURE_ABOVE)
    }

    /// [`TableMap::learn`], the table's colour learned from the pixels at
    /// most `sure_above`·σ over the local height.
    fn learn_with(
        pixels: &[TablePixel],
        sigma: impl Fn(f64) -> f64 + Sync,
        sure_above: f64,
    ) -> Option<TableMap> {
        if pixels.len() < 100 {
            return None;
        }
        let median = |mut v: Vec<f64>| quantile(&mut v, 0.5);
        let stride = statistics_stride(pixels.len());
        let (mx, my) = rayon::join(
            || median(pixels.iter().step_by(stride).map(|p| p.x).collect()),
            || median(pixels.iter().step_by(stride).map(|p| p.y).collect()),
        );
        let within = |p: &&TablePixel| {
            (p.x - mx).abs() < MAX_HALF_WIDTH && (p.y - my).abs() < MAX_HALF_WIDTH
        };
        let (mut lo, mut hi) = ((f64::MAX, f64::MAX), (f64::MIN, f64::MIN));
        for p in pixels.iter().filter(within) {
            lo = (lo.0.min(p.x), lo.1.min(p.y));
            hi = (hi.0.max(p.x), hi.1.max(p.y));
        }
        let grid_over = |cell: f64| Grid {
            x0: lo.0 - cell,
            y0: lo.1 - cell,
            cell,
            nx: ((hi.0 - lo.0) / cell).ceil() as usize + 2,
            ny: ((hi.1 - lo.1) / cell).ceil() as usize + 2,
        };
        let grid = grid_over(MAP_CELL);
        // Every pixel's map coordinates, once: the heights, the residuals
        // and the colours all ask for them (two divisions each).
        let coords: Vec<(f64, f64)> = pixels.par_iter().map(|p| grid.coords(p.x, p.y)).collect();
        // Extent and heights are independent: one thread each.
        let (corners, height) = rayon::join(
            || extent_hull(pixels, &grid_over(EXTENT_CELL)),
            || cell_heights(pixels, &coords, &grid),
        );
        let corners = corners?;
        let hull = (0..corners.len())
            .map(|k| {
                let (a, b) = (corners[k], corners[(k + 1) % corners.len()]);
                let (ex, ey) = (b.0 - a.0, b.1 - a.1);
                let len = (ex * ex + ey * ey).sqrt().max(1e-12);
                // Counter-clockwise: inside is on the left of every edge.
                (a, (-ey / len, ex / len))
            })
            .collect();
        let n = grid.nx * grid.ny;
        let lowest_near = (0..n)
            .map(|c| grid.neighbours(c).fold(height[c], |m, d| m.min(height[d])))
            .collect();
        let mut map = TableMap {
            hull,
            grid,
            lowest: height.iter().copied().fold(f64::INFINITY, f64::min),
            lowest_near,
            height,
            chroma: Vec::new(),
            noise_scale: 1.0,
        };
        // Noise relative to the model, from residuals to the local height.
        let residuals: Vec<(f64, f64)> = pixels
            .par_iter()
            .zip(&coords)
            .map(|(p, &(u, v))| (p.height - map.height_at_coords(u, v), sigma(p.depth)))
            .collect();
        let ratios: Vec<f64> = residuals
            .iter()
            .step_by(stride)
            .map(|(r, s)| r.abs() / s)
            .collect();
        map.noise_scale = (median(ratios) / 0.6745).clamp(1.0, 4.0);
        // Colour from the pixels that are surely table: within 2σ below
        // and `sure_above`·σ above the local height. A thin object lying
        // flat (a blade 6 mm high, 2–3σ at a metre) is inside the band;
        // taken in, it would shift the cell's colour towards its own and
        // widen the spread until it looked like table itself.
        let sure_cells: Vec<(usize, [f64; 2])> = pixels
            .par_iter()
            .zip(&coords)
            .zip(&residuals)
            .filter(|(_, (r, s))| {
                let sigma = map.noise_scale * s;
                *r > -2.0 * sigma && *r < sure_above * sigma
            })
            .filter_map(|((p, &(u, v)), _)| Some((map.grid.cell_at(u, v)?, p.chroma)))
            .collect();
        let (mut mean, mut spread) = cell_colours(&sure_cells, n);
        fill(
            &map.grid,
            &mut mean,
            |a, b| [a[0] + b[0], a[1] + b[1]],
            |s, k| [s[0] / k as f64, s[1] / k as f64],
        );
        fill(&map.grid, &mut spread, |a, b| a + b, |s, k| s / k as f64);
        map.chroma = mean
            .into_iter()
            .zip(spread)
            .map(|(m, s)| (m.unwrap_or([1.0 / 3.0; 2]), s.unwrap_or(0.0)))
            .collect();
        Some(map)
    }

    /// Edges of the extent's hull: a point on each and its inward normal.
    pub(super) fn hull(&self) -> &[((f64, f64), (f64, f64))] {
        &self.hull
    }

    /// True when (x, y) lies on the table's extent, within `margin` m.
    pub fn contains(&self, x: f64, y: f64, margin: f64) -> bool {
        self.hull
            .iter()
            .all(|(a, n)| n.0 * (x - a.0) + n.1 * (y - a.1) >= -margin)
    }

    /// The table's local height at (x, y), m, bilinear between cell centres.
    pub fn height_at(&self, x: f64, y: f64) -> f64 {
        let (u, v) = self.grid.coords(x, y);
        self.height_at_coords(u, v)
    }

    /// [`TableMap::height_at`] at grid coordinates ([`Grid::coords`]).
    fn height_at_coords(&self, u: f64, v: f64) -> f64 {
        let g = &self.grid;
        let fx = (u - 0.5).clamp(0.0, (g.nx - 1) as f64);
        let fy = (v - 0.5).clamp(0.0, (g.ny - 1) as f64);
        // 0 ≤ fx, fy < nx, ny (or NaN, cast to 0): truncating is flooring,
        // and an i32 cast is one instruction where a usize one is several.
        let (i, j) = (fx as i32, fy as i32);
        let (tx, ty) = (fx - i as f64, fy - j as f64);
        let (i, j) = (i as usize, j as usize);
        let (i1, j1) = ((i + 1).min(g.nx - 1), (j + 1).min(g.ny - 1));
        let h = |a: usize, b: usize| self.height[b * g.nx + a];
        (1.0 - ty) * ((1.0 - tx) * h(i, j) + tx * h(i1, j))
            + ty * ((1.0 - tx) * h(i, j1) + tx * h(i1, j1))
    }

    /// The height of `p` over the table, `p.z − height_at(p.x, p.y)`, or
    /// None when it is surely not higher than `low`: the interpolation
    /// never goes below the lowest cell of the map, nor below the lowest
    /// of the 3×3 cells around the one (x, y) falls in, up to rounding
    /// (heights are centimetres, the error a few 1e-18 m; the margin is
    /// 1e-9 m). Spares most table pixels the interpolation.
    pub fn height_over(&self, p: &Point3<f64>, low: f64) -> Option<f64> {
        const ROOM: f64 = 1e-9;
        if p.z - self.lowest + ROOM <= low {
            return None;
        }
        let (u, v) = self.grid.coords(p.x, p.y);
        if u.is_finite()
            && v.is_finite()
            && p.z - self.lowest_near[self.grid.clamped_cell(u, v)] + ROOM <= low
        {
            return None;
        }
        Some(p.z - self.height_at_coords(u, v))
    }

    /// How far the colour `chroma` at (x, y) is from the table's there, in
    /// units of the table's own spread (at least `floor` wide).
    pub fn colour_distance(&self, x: f64, y: f64, chroma: [f64; 2], floor: f64) -> f64 {
        let (mean, spread) = self.chroma[self.grid.nearest_cell(x, y)];
        let (a, b) = (chroma[0] - mean[0], chroma[1] - mean[1]);
        (a * a + b * b).sqrt() / (3.0 * spread).max(floor)
    }
}

/// Per cell of `n`, the table's colour from its sure pixels (`(cell,
/// chromaticity)`): the per-channel median, and the RMS distance to it
/// (wood grain; its tails are what a halo's colour falls in). The median
/// centre is robust: an object's foot inside the band, up to half a cell's
/// pixels, does not draw it towards the object's colour as a mean did.
/// None for cells with fewer than [`MIN_MAP_PIXELS`].
fn cell_colours(sure: &[(usize, [f64; 2])], n: usize) -> (Vec<Option<[f64; 2]>>, Vec<Option<f64>>) {
    let (start, by_cell) = by_cell(sure, n);
    (0..n)
        .into_par_iter()
        .map(|c| {
            let cell = &by_cell[start[c]..start[c + 1]];
            if cell.len() < MIN_MAP_PIXELS {
                return (None, None);
            }
            let mut channel: Vec<f64> = cell.iter().map(|x| x[0]).collect();
            let r = quantile(&mut channel, 0.5);
            channel.clear();
            channel.extend(cell.iter().map(|x| x[1]));
            let g = quantile(&mut channel, 0.5);
            let square: f64 = cell
                .iter()
                .map(|x| (x[0] - r).powi(2) + (x[1] - g).powi(2))
                .sum();
            (Some([r, g]), Some((square / cell.len() as f64).sqrt()))
        })
        .unzip()
}

/// The values of `(cell, value)` pairs grouped by cell of `n`, in their
/// order: cell `c`'s are `values[start[c]..start[c + 1]]`. A counting sort
/// (one pass to count, one to place), not a vector per cell.
fn by_cell<T: Copy + Default>(pairs: &[(usize, T)], n: usize) -> (Vec<usize>, Vec<T>) {
    let mut start = vec![0usize; n + 1];
    for &(c, _) in pairs {
        start[c + 1] += 1;
    }
    for c in 0..n {
        start[c + 1] += start[c];
    }
    let mut next = start.clone();
    let mut values = vec![T::default(); pairs.len()];
    for &(c, v) in pairs {
        values[next[c]] = v;
        next[c] += 1;
    }
    (start, values)
}

/// The table height of every cell of `grid` (`coords`: each pixel's grid
/// coordinates): a low quantile of its band pixels, empty cells filled
/// from their neighbours, then smoothed.
fn cell_heights(pixels: &[TablePixel], coords: &[(f64, f64)], grid: &Grid) -> Vec<f64> {
    let n = grid.nx * grid.ny;
    let in_cells: Vec<(usize, f64)> = pixels
        .par_iter()
        .zip(coords)
        .filter_map(|(p, &(u, v))| Some((grid.cell_at(u, v)?, p.height)))
        .collect();
    let (start, mut heights) = by_cell(&in_cells, n);
    let mut cells: Vec<&mut [f64]> = Vec::with_capacity(n);
    let mut rest = heights.as_mut_slice();
    for c in 0..n {
        let (cell, tail) = rest.split_at_mut(start[c + 1] - start[c]);
        cells.push(cell);
        rest = tail;
    }
    let mut height: Vec<Option<f64>> = cells
        .into_par_iter()
        .map(|h| {
            (h.len() >= MIN_MAP_PIXELS).then(|| {
                let k = ((h.len() - 1) as f64 * HEIGHT_QUANTILE) as usize;
                h.select_nth_unstable_by(k, f64::total_cmp);
                h[k]
            })
        })
        .collect();
    fill(grid, &mut height, |a, b| a + b, |s, k| s / k as f64);
    let filled: Vec<f64> = height.into_iter().map(|h| h.unwrap_or(0.0)).collect();
    smooth(grid, &filled)
}

/// Fills empty cells from their filled neighbours, wave by wave.
fn fill<T: Copy>(
    grid: &Grid,
    cells: &mut [Option<T>],
    add: impl Fn(T, T) -> T,
    divide: impl Fn(T, usize) -> T,
) {
    loop {
        let mut next = cells.to_vec();
        let mut changed = false;
        for c in 0..cells.len() {
            if cells[c].is_some() {
                continue;
            }
            let mut acc: Option<(T, usize)> = None;
            for d in grid.neighbours(c) {
                if let Some(v) = cells[d] {
                    acc = Some(match acc {
                        Some((s, k)) => (add(s, v), k + 1),
                        None => (v, 1),
                    });
                }
            }
            if let Some((s, k)) = acc {
                next[c] = Some(divide(s, k));
                changed = true;
            }
        }
        cells.copy_from_slice(&next);
        if !changed {
            return;
        }
    }
}

/// 3×3 mean of a full grid.
fn smooth(grid: &Grid, v: &[f64]) -> Vec<f64> {
    (0..v.len())
        .map(|c| {
            let (s, k) = grid
                .neighbours(c)
                .fold((v[c], 1usize), |(s, k), d| (s + v[d], k + 1));
            s / k as f64
        })
        .collect()
}

/// Convex hull (counter-clockwise) of the largest 8-connected patch of
/// extent cells; a one-cell closing first bridges thin gaps (a cable, a
/// pen's shadow).
fn extent_hull(pixels: &[TablePixel], grid: &Grid) -> Option<Vec<(f64, f64)>> {
    let n = grid.nx * grid.ny;
    let mut count = vec![0u32; n];
    let mut chroma = vec![[0.0f64; 2]; n];
    for p in pixels {
        if let Some(c) = grid.cell_of(p.x, p.y) {
            count[c] += 1;
            chroma[c][0] += p.chroma[0];
            chroma[c][1] += p.chroma[1];
        }
    }
    // A cell of table colour: within the table's own spread of its median
    // chromaticity (a chair's seat at table height is not table).
    let stride = statistics_stride(pixels.len());
    let median = |k: usize| {
        let mut v: Vec<f64> = pixels.iter().step_by(stride).map(|p| p.chroma[k]).collect();
        quantile(&mut v, 0.5)
    };
    let centre: [f64; 2] = rayon::join(|| median(0), || median(1)).into();
    let mut spread: Vec<f64> = pixels
        .iter()
        .step_by(stride)
        .map(|p| ((p.chroma[0] - centre[0]).powi(2) + (p.chroma[1] - centre[1]).powi(2)).sqrt())
        .collect();
    let m = spread.len() * 9 / 10;
    spread.select_nth_unstable_by(m, f64::total_cmp);
    let limit = (1.5 * spread[m]).max(EXTENT_CHROMA);
    let table: Vec<bool> = (0..n)
        .map(|c| {
            let k = count[c] as f64;
            let mean = [chroma[c][0] / k, chroma[c][1] / k];
            count[c] >= MIN_EXTENT_PIXELS
                && ((mean[0] - centre[0]).powi(2) + (mean[1] - centre[1]).powi(2)).sqrt() <= limit
        })
        .collect();
    let dilated: Vec<bool> = (0..n)
        .map(|c| table[c] || grid.neighbours(c).any(|d| table[d]))
        .collect();
    let closed: Vec<bool> = (0..n)
        .map(|c| dilated[c] && grid.neighbours(c).all(|d| dilated[d]))
        .collect();
    let mut component = vec![u32::MAX; n];
    let mut best = (0usize, u32::MAX);
    let mut id = 0u32;
    for start in 0..n {
        if !closed[start] || component[start] != u32::MAX {
            continue;
        }
        let mut stack = vec![start];
        component[start] = id;
        let mut size = 0;
        while let Some(c) = stack.pop() {
            size += table[c] as usize;
            for d in grid.neighbours(c) {
                if closed[d] && component[d] == u32::MAX {
                    component[d] = id;
                    stack.push(d);
                }
            }
        }
        if size > best.0 {
            best = (size, id);
        }
        id += 1;
    }
    // Only the first and last cell of each row can hold a hull corner.
    let cells: Vec<(f64, f64)> = (0..grid.ny)
        .flat_map(|j| {
            let row = j * grid.nx..(j + 1) * grid.nx;
            let mut kept = row.filter(|&c| component[c] == best.1 && table[c]);
            let first = kept.next();
            [first, kept.next_back().or(first)]
        })
        .flatten()
        .flat_map(|c| {
            // The cell's corners, so the hull covers whole cells.
            let (x, y) = grid.centre(c);
            let h = grid.cell / 2.0;
            [
                (x - h, y - h),
                (x + h, y - h),
                (x - h, y + h),
                (x + h, y + h),
            ]
        })
        .collect();
    let hull = convex_hull(cells);
    (hull.len() >= 3).then_some(hull)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::rng::Rng;

    fn flat(rng: &mut Rng, x: (f64, f64), y: (f64, f64), n: usize, bow: f64) -> Vec<TablePixel> {
        (0..n)
            .map(|_| {
                let (px, py) = (rng.range(x.0, x.1), rng.range(y.0, y.1));
                TablePixel {
                    x: px,
                    y: py,
                    height: bow * px * px + 0.002 * rng.normal(),
                    chroma: [0.4 + 0.01 * rng.normal(), 0.33],
                    depth: 0.7,
                }
            })
            .collect()
    }

    #[test]
    fn truncated_cell_coordinates_are_the_floored_ones() {
        let g = Grid {
            x0: -0.31,
            y0: 0.07,
            cell: 0.06,
            nx: 9,
            ny: 5,
        };
        let floored_cell = |x: f64, y: f64| {
            let i = ((x - g.x0) / g.cell).floor();
            let j = ((y - g.y0) / g.cell).floor();
            (i >= 0.0 && j >= 0.0 && (i as usize) < g.nx && (j as usize) < g.ny)
                .then(|| j as usize * g.nx + i as usize)
        };
        let floored_nearest = |x: f64, y: f64| {
            let i = (((x - g.x0) / g.cell).floor().max(0.0) as usize).min(g.nx - 1);
            let j = (((y - g.y0) / g.cell).floor().max(0.0) as usize).min(g.ny - 1);
            j * g.nx + i
        };
        let mut rng = Rng::new(4);
        let mut values: Vec<f64> = (0..2000).map(|_| rng.range(-1.0, 1.0)).collect();
        values.extend([
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -0.0,
            0.0,
            g.x0,
            g.y0,
            1e300,
        ]);
        values.extend((0..12).map(|k| g.x0 + k as f64 * g.cell));
        values.extend((0..12).map(|k| g.y0 + k as f64 * g.cell));
        for (k, &x) in values.iter().enumerate() {
            let y = values[(k * 7 + 3) % values.len()];
            for (x, y) in [(x, y), (x, x), (y, y)] {
                assert_eq!(g.cell_of(x, y), floored_cell(x, y), "({x}, {y})");
                assert_eq!(g.nearest_cell(x, y), floored_nearest(x, y), "({x}, {y})");
            }
        }
    }

    #[test]
    fn the_extent_is_the_largest_patch_and_a_far_patch_is_outside() {
        let mut rng = Rng::new(1);
        let mut px = flat(&mut rng, (0.2, 1.0), (-0.4, 0.4), 20000, 0.0);
        // A strip of another table far behind, not connected.
        px.extend(flat(&mut rng, (1.6, 1.9), (-0.4, 0.4), 3000, 0.0));
        let map = TableMap::learn(&px, |_| 0.002).unwrap();
        assert!(map.contains(0.6, 0.0, 0.0));
        assert!(map.contains(0.21, 0.39, 0.0));
        assert!(!map.contains(1.7, 0.0, 0.02));
        assert!(!map.contains(0.6, 0.5, 0.02));
    }

    #[test]
    fn a_bowed_table_is_followed_and_its_noise_measured() {
        let mut rng = Rng::new(2);
        // 8 mm of bow over 1 m: a plane would call the edges objects.
        let px = flat(&mut rng, (0.0, 1.0), (-0.4, 0.4), 30000, 0.008);
        let map = TableMap::learn(&px, |_| 0.001).unwrap();
        for x in [0.1, 0.5, 0.9] {
            let truth = 0.008 * x * x;
            assert!(
                (map.height_at(x, 0.0) - truth).abs() < 0.0015,
                "at {x}: {} vs {truth}",
                map.height_at(x, 0.0)
            );
        }
        // σ = 2 mm against a model of 1 mm.
        assert!((map.noise_scale - 2.0).abs() < 0.3, "{}", map.noise_scale);
    }

    #[test]
    fn the_height_over_the_table_is_skipped_only_where_surely_low() {
        let mut rng = Rng::new(5);
        // A tilted, bowed table: its cells differ by centimetres.
        let mut px = flat(&mut rng, (0.0, 1.0), (-0.4, 0.4), 30000, 0.02);
        for p in &mut px {
            p.height += 0.01 * p.y;
        }
        let map = TableMap::learn(&px, |_| 0.002).unwrap();
        assert!(map.lowest < map.height_at(1.0, 0.4) - 0.01);
        let mut skipped = 0;
        for _ in 0..200_000 {
            let (x, y) = (rng.range(-0.3, 1.3), rng.range(-0.7, 0.7));
            let h = map.height_at(x, y);
            // Right at the margin: points a few millimetres off the table.
            let p = Point3::new(x, y, h + rng.range(-0.004, 0.004));
            let low = rng.range(0.0, 0.004);
            match map.height_over(&p, low) {
                None => {
                    skipped += 1;
                    assert!(p.z - h <= low, "{p:?}: {} > {low}", p.z - h);
                }
                Some(over) => assert_eq!(over.to_bits(), (p.z - h).to_bits(), "{p:?}"),
            }
        }
        assert!(skipped > 50_000, "{skipped}");
    }

    /// A steel blade 6 mm high and 2.4 cm wide lying flat along a row of
    /// cells, 3σ of depth noise over the table: inside the band, so the
    /// table's colour would be learned from it too if every pixel within
    /// 2σ of the local height counted, and the blade would look like table.
    #[test]
    fn a_thin_blade_lying_flat_does_not_teach_the_table_its_colour() {
        let mut rng = Rng::new(6);
        let mut px = flat(&mut rng, (0.0, 1.0), (-0.4, 0.4), 60000, 0.0);
        // Cells run from the lowest y minus one cell: the blade lies along
        // the middle of the row of cells from −0.04 to 0.02 m.
        let (y0, y1) = (-0.022, 0.002);
        px.retain(|p| p.y < y0 || p.y > y1);
        let blade = [0.33, 0.33];
        for _ in 0..1800 {
            px.push(TablePixel {
                x: rng.range(0.2, 0.8),
                y: rng.range(y0, y1),
                height: 0.006 + 0.002 * rng.normal(),
                chroma: [blade[0] + 0.005 * rng.normal(), blade[1]],
                depth: 0.7,
            });
        }
        let at_blade = |sure_above: f64| {
            let map = TableMap::learn_with(&px, |_| 0.002, sure_above).unwrap();
            let mut d: Vec<f64> = (0..20)
                .map(|k| map.colour_distance(0.25 + 0.025 * k as f64, -0.01, blade, 0.03))
                .collect();
            d.sort_by(f64::total_cmp);
            (
                d[d.len() / 2],
                map.colour_distance(0.5, -0.01, [0.4, 0.33], 0.03),
            )
        };
        let (blade_now, table_now) = at_blade(SURE_ABOVE);
        assert!(blade_now > 1.0, "the blade reads as table: {blade_now}");
        assert!(
            table_now < 0.5,
            "the table reads as another colour: {table_now}"
        );
        let (blade_before, _) = at_blade(2.0);
        assert!(
            blade_before < 1.0,
            "2σ above: the blade reads as table ({blade_before})"
        );
    }

    #[test]
    fn colour_distance_is_in_units_of_the_tables_own_spread() {
        let mut rng = Rng::new(3);
        let px = flat(&mut rng, (0.0, 1.0), (-0.4, 0.4), 30000, 0.0);
        let map = TableMap::learn(&px, |_| 0.002).unwrap();
        assert!(map.colour_distance(0.5, 0.0, [0.4, 0.33], 0.02) < 0.2);
        assert!(map.colour_distance(0.5, 0.0, [0.3, 0.4], 0.02) > 2.0);
    }
}
