//! Point clouds as obstacles: a dense voxel grid built once per cloud, made
//! for sphere queries.
//!
//! The points (each inflated by a radius ρ) are sorted into the cells of a
//! dense grid over their bounding box, stored structure-of-arrays in cell
//! order (a compressed row layout: cell `i` owns `start[i]..start[i+1]`), so
//! that the cells of one z column are one contiguous run of points. Beside
//! them sits a distance field: per cell, the Euclidean distance from its
//! centre to the nearest occupied cell centre (Felzenszwalb & Huttenlocher's
//! exact transform). With cell size h, a query point in cell v is at least
//! `field[v] − h√3` and at most `field[v] + h√3` from the nearest point, so
//! most queries are answered in O(1); only those in the band between scan
//! the points near them. No hashing, no allocation per query.
//!
//! Every answer is exact for the inflated points: the field only decides
//! when its bound settles the question, and the scan tests the points
//! themselves. A free answer is never wrong.

use super::lanes::{v3, F8, LANES};
use nalgebra::{Point3, Vector3};

/// Cells along the longest side are capped so a grid stays small.
const MAX_CELLS_PER_AXIS: usize = 96;

/// Points inflated by a radius, in a dense voxel grid with a distance field.
#[derive(Debug)]
pub struct PointGrid {
    radius: f64,
    cell: f64,
    origin: Vector3<f64>,
    dims: [usize; 3],
    /// `start[i]..start[i + 1]` are the points of cell i (x-major, z fastest).
    start: Vec<u32>,
    xs: Vec<f64>,
    ys: Vec<f64>,
    zs: Vec<f64>,
    /// Distance from each cell centre to the nearest occupied cell centre, m.
    field: Vec<f32>,
    /// Bounds of the (uninflated) points.
    lo: Vector3<f64>,
    hi: Vector3<f64>,
}

impl PointGrid {
    /// A grid over the finite points of `points`, each inflated by `radius`
    /// metres. Cells are at least 1 cm and at least 2ρ wide.
    pub fn new(points: &[Point3<f64>], radius: f64) -> PointGrid {
        let finite: Vec<&Point3<f64>> = points
            .iter()
            .filter(|p| p.coords.iter().all(|v| v.is_finite()))
            .collect();
        let (mut lo, mut hi) = (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        );
        for p in &finite {
            lo = lo.inf(&p.coords);
            hi = hi.sup(&p.coords);
        }
        if finite.is_empty() {
            lo = Vector3::zeros();
            hi = Vector3::zeros();
        }
        let extent = (hi - lo).max();
        let cell = (2.0 * radius)
            .max(0.01)
            .max(extent / MAX_CELLS_PER_AXIS as f64);
        let dims = [0, 1, 2].map(|k| (((hi[k] - lo[k]) / cell).floor() as usize + 1).max(1));
        let n_cells = dims[0] * dims[1] * dims[2];
        let index_of = |p: &Point3<f64>| -> usize {
            let c = [0, 1, 2].map(|k| (((p[k] - lo[k]) / cell) as usize).min(dims[k] - 1));
            (c[0] * dims[1] + c[1]) * dims[2] + c[2]
        };
        // Counting sort of the points by cell.
        let mut start = vec![0u32; n_cells + 1];
        let cells: Vec<usize> = finite.iter().map(|p| index_of(p)).collect();
        for &c in &cells {
            start[c + 1] += 1;
        }
        for i in 0..n_cells {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let n = finite.len();
        let (mut xs, mut ys, mut zs) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for (p, &c) in finite.iter().zip(&cells) {
            let at = fill[c] as usize;
            fill[c] += 1;
            xs[at] = p.x;
            ys[at] = p.y;
            zs[at] = p.z;
        }
        let occupied: Vec<bool> = (0..n_cells).map(|i| start[i] != start[i + 1]).collect();
        let field = distance_field(&occupied, dims)
            .into_iter()
            .map(|d2| (d2.sqrt() * cell) as f32)
            .collect();
        PointGrid {
            radius,
            cell,
            origin: lo,
            dims,
            start,
            xs,
            ys,
            zs,
            field,
            lo,
            hi,
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.xs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.xs.is_empty()
    }

    /// The inflation radius ρ, metres.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// The points, in grid order.
    pub fn points(&self) -> impl Iterator<Item = Point3<f64>> + '_ {
        (0..self.len()).map(|i| Point3::new(self.xs[i], self.ys[i], self.zs[i]))
    }

    /// Bounds of the inflated points, or None when there are none.
    pub fn aabb(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        (!self.is_empty()).then(|| {
            let r = Vector3::repeat(self.radius);
            (self.lo - r, self.hi + r)
        })
    }

    /// Squared distance from `c` to the points' bounding box.
    #[inline(always)]
    fn box_distance2(&self, c: &Point3<f64>) -> f64 {
        let mut d2 = 0.0;
        for k in 0..3 {
            let d = (self.lo[k] - c[k]).max(c[k] - self.hi[k]).max(0.0);
            d2 += d * d;
        }
        d2
    }

    /// The field's bounds `(lower, upper)` on the distance from `c` to the
    /// nearest point, when `c` lies in the grid.
    #[inline(always)]
    fn field_bounds(&self, c: &Point3<f64>) -> Option<(f64, f64)> {
        let mut idx = [0usize; 3];
        for k in 0..3 {
            let f = (c[k] - self.origin[k]) / self.cell;
            if !(0.0..self.dims[k] as f64).contains(&f) {
                return None;
            }
            idx[k] = f as usize;
        }
        let d = self.field[(idx[0] * self.dims[1] + idx[1]) * self.dims[2] + idx[2]] as f64;
        // f32 storage: allow for its rounding (relative 6e-8) with 1 µm.
        let slack = self.cell * 3f64.sqrt() + 1e-6;
        Some((d - slack, d + slack))
    }

    /// The cell index range `[lo, hi]` per axis covering the box
    /// `[lo, hi]`, or None when it misses the grid.
    fn cell_range(&self, lo: &Vector3<f64>, hi: &Vector3<f64>) -> Option<[(usize, usize); 3]> {
        let mut out = [(0, 0); 3];
        for (k, range) in out.iter_mut().enumerate() {
            let a = ((lo[k] - self.origin[k]) / self.cell).floor();
            let b = ((hi[k] - self.origin[k]) / self.cell).floor();
            if b < 0.0 || a >= self.dims[k] as f64 {
                return None;
            }
            *range = (a.max(0.0) as usize, (b as usize).min(self.dims[k] - 1));
        }
        Some(out)
    }

    /// Calls `visit(start, end)` for each run of points whose cells meet
    /// the box `[lo, hi]` (one run per grid column); `visit` returns false
    /// to stop.
    #[inline(always)]
    fn runs_in(
        &self,
        lo: &Vector3<f64>,
        hi: &Vector3<f64>,
        mut visit: impl FnMut(usize, usize) -> bool,
    ) {
        let Some([(x0, x1), (y0, y1), (z0, z1)]) = self.cell_range(lo, hi) else {
            return;
        };
        for i in x0..=x1 {
            for j in y0..=y1 {
                let column = (i * self.dims[1] + j) * self.dims[2];
                let (a, b) = (
                    self.start[column + z0] as usize,
                    self.start[column + z1 + 1] as usize,
                );
                if a < b && !visit(a, b) {
                    return;
                }
            }
        }
    }

    /// [`Self::runs_in`] for the box c ± reach.
    #[inline(always)]
    fn runs(&self, c: &Point3<f64>, reach: f64, visit: impl FnMut(usize, usize) -> bool) {
        let r = Vector3::repeat(reach);
        self.runs_in(&(c.coords - r), &(c.coords + r), visit);
    }

    /// Whether the ball (c, r) overlaps an inflated point.
    #[inline]
    pub fn hits(&self, c: &Point3<f64>, r: f64) -> bool {
        let reach = r + self.radius;
        if self.is_empty() || self.box_distance2(c) >= reach * reach {
            return false;
        }
        if let Some((lower, upper)) = self.field_bounds(&Point3::from(c.coords)) {
            if lower - self.radius >= r {
                return false;
            }
            if upper - self.radius < r {
                return true;
            }
        }
        let reach2 = reach * reach;
        let mut hit = false;
        self.runs(c, reach, |a, b| {
            hit = (a..b).any(|i| {
                let (dx, dy, dz) = (self.xs[i] - c.x, self.ys[i] - c.y, self.zs[i] - c.z);
                dx * dx + dy * dy + dz * dz < reach2
            });
            !hit
        });
        hit
    }

    /// [`Self::hits`] for eight balls at once (centres and radii in f32
    /// lanes): the lanes that overlap, at least the first one found when
    /// any does. The bounding box and the distance field answer in lanes;
    /// a lane in the field's band scans its points in f64.
    #[inline(always)]
    pub(super) fn hits_lanes<const A: bool>(&self, c: &[F8<A>; 3], r: F8<A>) -> u8 {
        if self.is_empty() {
            return 0;
        }
        let rho = F8::<A>::splat(self.radius as f32);
        let reach = r + rho;
        let mut d2 = F8::<A>::ZERO;
        for k in 0..3 {
            let d = (F8::<A>::splat(self.lo[k] as f32) - c[k])
                .max(c[k] - F8::<A>::splat(self.hi[k] as f32))
                .max(F8::<A>::ZERO);
            d2 = d2 + d * d;
        }
        let near = d2.lt(reach * reach);
        if near == 0 {
            return 0;
        }
        let inv = 1.0 / self.cell as f32;
        let cells = v3!(|k| (c[k] - F8::<A>::splat(self.origin[k] as f32)) * F8::<A>::splat(inv));
        let mut field = F8::<A>::splat(f32::NAN);
        for lane in 0..LANES {
            if near & (1 << lane) == 0 {
                continue;
            }
            let mut index = 0;
            let inside = (0..3).all(|k| {
                let f = cells[k].0[lane];
                let ok = f >= 0.0 && f < self.dims[k] as f32;
                index = index * self.dims[k] + if ok { f as usize } else { 0 };
                ok
            });
            if inside {
                field.0[lane] = self.field[index];
            }
        }
        // Outside the grid (NaN) neither bound decides.
        let slack = F8::<A>::splat((self.cell * 3f64.sqrt() + 1e-6) as f32);
        let hit = near & (field + slack - rho).lt(r);
        if hit != 0 {
            return hit;
        }
        let free = r.lt(field - slack - rho);
        let open = near & !free;
        for lane in 0..LANES {
            if open & (1 << lane) != 0 {
                let p = Point3::new(
                    c[0].0[lane] as f64,
                    c[1].0[lane] as f64,
                    c[2].0[lane] as f64,
                );
                if self.hits(&p, r.0[lane] as f64) {
                    return 1 << lane;
                }
            }
        }
        0
    }

    /// The distance from `c` to the nearest inflated point's surface
    /// (negative inside), or a lower bound on it that is at least `cap`.
    pub fn clearance(&self, c: &Point3<f64>, cap: f64) -> f64 {
        if self.is_empty() {
            return cap;
        }
        let reach = cap + self.radius;
        let box_d = self.box_distance2(c).sqrt();
        if box_d >= reach {
            return box_d - self.radius;
        }
        if let Some((lower, _)) = self.field_bounds(c) {
            if lower >= reach {
                return lower - self.radius;
            }
        }
        let mut best2 = reach * reach;
        self.runs(c, reach, |a, b| {
            for i in a..b {
                let (dx, dy, dz) = (self.xs[i] - c.x, self.ys[i] - c.y, self.zs[i] - c.z);
                best2 = best2.min(dx * dx + dy * dy + dz * dz);
            }
            true
        });
        best2.sqrt() - self.radius
    }

    /// Calls `visit` for every point within the box `[lo, hi]` grown by ρ
    /// (a superset by whole cells); `visit` returns false to stop.
    pub fn for_points_near_box(
        &self,
        lo: &Vector3<f64>,
        hi: &Vector3<f64>,
        mut visit: impl FnMut(Point3<f64>) -> bool,
    ) {
        if self.is_empty() {
            return;
        }
        let grow = Vector3::repeat(self.radius);
        self.runs_in(&(lo - grow), &(hi + grow), |a, b| {
            (a..b).all(|p| visit(Point3::new(self.xs[p], self.ys[p], self.zs[p])))
        });
    }
}

/// Squared distance (in cells) from every cell centre to the nearest
/// occupied one: three passes of the 1-D lower-envelope transform.
fn distance_field(occupied: &[bool], dims: [usize; 3]) -> Vec<f64> {
    let [nx, ny, nz] = dims;
    let big = ((nx * nx + ny * ny + nz * nz) as f64 + 1.0) * 4.0;
    let mut d: Vec<f64> = occupied
        .iter()
        .map(|&o| if o { 0.0 } else { big })
        .collect();
    let longest = nx.max(ny).max(nz);
    let mut line = vec![0.0; longest];
    let mut out = vec![0.0; longest];
    let mut scratch = Envelope::with_capacity(longest);
    let stride = [ny * nz, nz, 1];
    for axis in 0..3 {
        let n = dims[axis];
        // Every line along `axis`: iterate the other two coordinates.
        let (a, b) = match axis {
            0 => (1, 2),
            1 => (0, 2),
            _ => (0, 1),
        };
        for u in 0..dims[a] {
            for v in 0..dims[b] {
                let base = u * stride[a] + v * stride[b];
                for (k, x) in line[..n].iter_mut().enumerate() {
                    *x = d[base + k * stride[axis]];
                }
                scratch.transform(&line[..n], &mut out[..n]);
                for (k, x) in out[..n].iter().enumerate() {
                    d[base + k * stride[axis]] = *x;
                }
            }
        }
    }
    d
}

/// Scratch for the 1-D squared distance transform (Felzenszwalb &
/// Huttenlocher 2012): the lower envelope of parabolas.
struct Envelope {
    vertex: Vec<usize>,
    bound: Vec<f64>,
}

impl Envelope {
    fn with_capacity(n: usize) -> Envelope {
        Envelope {
            vertex: vec![0; n],
            bound: vec![0.0; n + 1],
        }
    }

    fn transform(&mut self, f: &[f64], out: &mut [f64]) {
        let n = f.len();
        let (v, z) = (&mut self.vertex, &mut self.bound);
        let mut k = 0;
        v[0] = 0;
        z[0] = f64::NEG_INFINITY;
        z[1] = f64::INFINITY;
        // z[0] = −∞ ends the pop loop, so k never goes below 0.
        for q in 1..n {
            let fq = f[q] + (q * q) as f64;
            let parabola_meet = |p: usize| (fq - (f[p] + (p * p) as f64)) / (2.0 * (q - p) as f64);
            let mut s = parabola_meet(v[k]);
            while s <= z[k] {
                k -= 1;
                s = parabola_meet(v[k]);
            }
            k += 1;
            v[k] = q;
            z[k] = s;
            z[k + 1] = f64::INFINITY;
        }
        k = 0;
        for (q, o) in out.iter_mut().enumerate() {
            while z[k + 1] < q as f64 {
                k += 1;
            }
            let p = v[k];
            let dq = q as f64 - p as f64;
            *o = dq * dq + f[p];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::rng::Rng;

    fn brute(points: &[Point3<f64>], c: &Point3<f64>) -> f64 {
        points
            .iter()
            .map(|p| (p - c).norm())
            .fold(f64::INFINITY, f64::min)
    }

    fn cloud(rng: &mut Rng, n: usize) -> Vec<Point3<f64>> {
        (0..n)
            .map(|_| {
                Point3::new(
                    rng.range(0.3, 0.6),
                    rng.range(-0.2, 0.1),
                    rng.range(0.0, 0.2),
                )
            })
            .collect()
    }

    #[test]
    fn hits_and_clearance_agree_with_brute_force() {
        let mut rng = Rng::new(7);
        let points = cloud(&mut rng, 400);
        let grid = PointGrid::new(&points, 0.004);
        assert_eq!(grid.len(), 400);
        for _ in 0..20_000 {
            let c = Point3::new(
                rng.range(0.1, 0.8),
                rng.range(-0.4, 0.3),
                rng.range(-0.2, 0.4),
            );
            let r = rng.range(0.0, 0.3);
            let d = brute(&points, &c) - 0.004;
            assert_eq!(
                grid.hits(&c, r),
                d < r,
                "at {c:?} r {r}: true clearance {d}"
            );
            let cap = 0.05;
            let got = grid.clearance(&c, cap);
            if d < cap {
                assert!((got - d).abs() < 1e-9, "clearance {got} vs {d}");
            } else {
                assert!(got >= cap.min(d) - 1e-9 && got <= d + 1e-9, "{got} vs {d}");
            }
        }
    }

    #[test]
    fn field_matches_brute_force_on_cell_centres() {
        let occupied: Vec<bool> = (0..5 * 4 * 3).map(|i| i % 17 == 3).collect();
        let dims = [5, 4, 3];
        let d = distance_field(&occupied, dims);
        let centre = |i: usize| {
            let (x, y, z) = (i / 12, (i / 3) % 4, i % 3);
            Vector3::new(x as f64, y as f64, z as f64)
        };
        for (i, di) in d.iter().enumerate() {
            let want = (0..60)
                .filter(|&j| occupied[j])
                .map(|j| (centre(i) - centre(j)).norm_squared())
                .fold(f64::INFINITY, f64::min);
            assert_eq!(*di, want, "cell {i}");
        }
    }

    #[test]
    fn empty_and_non_finite_clouds_never_hit() {
        let grid = PointGrid::new(&[Point3::new(f64::NAN, 0.0, 0.0)], 0.01);
        assert!(grid.is_empty());
        assert!(!grid.hits(&Point3::origin(), 10.0));
        assert!(grid.aabb().is_none());
    }

    #[test]
    fn points_near_a_box_are_a_superset_of_those_inside() {
        let mut rng = Rng::new(3);
        let points = cloud(&mut rng, 300);
        let grid = PointGrid::new(&points, 0.002);
        let (lo, hi) = (Vector3::new(0.4, -0.1, 0.05), Vector3::new(0.45, 0.0, 0.1));
        let mut seen = Vec::new();
        grid.for_points_near_box(&lo, &hi, |p| {
            seen.push(p);
            true
        });
        for p in &points {
            let inside = (0..3).all(|k| p[k] >= lo[k] - 0.002 && p[k] <= hi[k] + 0.002);
            if inside {
                assert!(seen.contains(p), "{p:?} missed");
            }
        }
        assert!(seen.len() < points.len());
    }
}
