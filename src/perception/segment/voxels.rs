//! The fused cloud as a voxel grid: what every later stage reasons on.
//!
//! Points of all cameras, expressed in the table frame (z = height above
//! the table), fall into cubic voxels. Each voxel keeps its point count,
//! centroid, mean colour and a normal from a principal-component fit over
//! the voxels of its colour in its 3×3×3 neighbourhood (one voxel alone
//! holds too few points for a stable plane under D435 depth noise; voxels
//! of another colour or shade would blur the fold between two surfaces),
//! oriented towards the cameras that saw it. Neighbours are the 26 surrounding occupied voxels, kept in a
//! compressed adjacency list so the clustering stages never hash.

use nalgebra::{Matrix3, Point3, SymmetricEigen, Vector3};
use rayon::prelude::*;
use std::collections::HashMap;

/// Marks a sample whose voxel was dropped (too few points).
pub const NO_VOXEL: u32 = u32::MAX;

/// One occupied voxel.
#[derive(Clone, Debug, PartialEq)]
pub struct Voxel {
    pub count: u32,
    /// Mean position, table frame, m.
    pub centroid: Point3<f64>,
    /// Mean colour, each channel in [0, 1].
    pub rgb: [f64; 3],
    /// Unit normal facing the cameras.
    pub normal: Vector3<f64>,
    /// Surface variation λ₀ / (λ₀ + λ₁ + λ₂) of the neighbourhood: 0 on a
    /// plane, up to 1/3 on a crease or a thin rod.
    pub curvature: f64,
    /// RMS spread of its points' chromaticity: high where two materials
    /// meet inside the voxel.
    pub colour_spread: f64,
}

/// What one sample contributes: position in the table frame, colour, and
/// the unit direction from the point to the camera that saw it.
#[derive(Clone, Copy, Debug)]
pub struct VoxelInput {
    pub position: Point3<f64>,
    pub rgb: [f32; 3],
    pub to_camera: Vector3<f64>,
}

/// The occupied voxels and their 26-neighbourhoods.
#[derive(Clone, Debug)]
pub struct VoxelGrid {
    /// Edge length, m.
    pub size: f64,
    pub voxels: Vec<Voxel>,
    starts: Vec<u32>,
    neighbours: Vec<u32>,
}

/// Running sums of one voxel while it is built.
#[derive(Clone, Copy)]
struct Sums {
    n: f64,
    p: Vector3<f64>,
    pp: Matrix3<f64>,
    rgb: [f64; 3],
    chroma: Vector3<f64>,
    chroma_sq: f64,
    view: Vector3<f64>,
}

impl VoxelGrid {
    /// Voxelises `inputs`; voxels with fewer than `min_points` are dropped.
    /// Returns the grid and, per input, its voxel index (or [`NO_VOXEL`]).
    /// Neighbours differing by more than `colour_limit` (chromaticity, |ln
    /// brightness ratio|) stay out of a voxel's normal fit.
    pub fn build(
        inputs: &[VoxelInput],
        size: f64,
        min_points: u32,
        colour_limit: (f64, f64),
    ) -> (VoxelGrid, Vec<u32>) {
        let key = |p: &Point3<f64>| {
            [
                floor_i32(p.x / size),
                floor_i32(p.y / size),
                floor_i32(p.z / size),
            ]
        };
        // By key, then input: one integer each, so the sort compares
        // integers, not arrays.
        let mut packed: Vec<u128> = inputs
            .iter()
            .enumerate()
            .map(|(i, s)| pack(key(&s.position), i as u32))
            .collect();
        packed.par_sort_unstable();
        let order: Vec<([i32; 3], u32)> = packed.into_iter().map(unpack).collect();
        // The runs of one key that hold enough points, in key order.
        let mut runs = Vec::new();
        let mut i = 0;
        while i < order.len() {
            let mut j = i;
            while j < order.len() && order[j].0 == order[i].0 {
                j += 1;
            }
            if (j - i) as u32 >= min_points {
                runs.push(i..j);
            }
            i = j;
        }
        // Each voxel sums its own points, in input order: in parallel (the
        // inputs are read out of order, so the loads' waits overlap too).
        let sums: Vec<Sums> = runs
            .par_iter()
            .map(|run| sums_of(&order[run.clone()], inputs))
            .collect();
        let keys: Vec<[i32; 3]> = runs.iter().map(|run| order[run.start].0).collect();
        let mut of_input = vec![NO_VOXEL; inputs.len()];
        for (v, run) in runs.iter().enumerate() {
            for &(_, k) in &order[run.clone()] {
                of_input[k as usize] = v as u32;
            }
        }
        let index: HashMap<[i32; 3], u32, BuildKeyHasher> = keys
            .iter()
            .enumerate()
            .map(|(i, k)| (*k, i as u32))
            .collect();
        // Each voxel's neighbours and normal are its own: in parallel.
        let found: Vec<([u32; 26], u8)> = keys
            .par_iter()
            .map(|k| {
                let mut found = ([0u32; 26], 0u8);
                for dx in -1..=1 {
                    for dy in -1..=1 {
                        for dz in -1..=1 {
                            if (dx, dy, dz) == (0, 0, 0) {
                                continue;
                            }
                            if let Some(&n) = index.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) {
                                found.0[found.1 as usize] = n;
                                found.1 += 1;
                            }
                        }
                    }
                }
                found
            })
            .collect();
        let mut starts = Vec::with_capacity(keys.len() + 1);
        let mut neighbours = Vec::new();
        for (list, len) in &found {
            starts.push(neighbours.len() as u32);
            neighbours.extend_from_slice(&list[..*len as usize]);
        }
        starts.push(neighbours.len() as u32);
        let mut grid = VoxelGrid {
            size,
            voxels: Vec::new(),
            starts,
            neighbours,
        };
        grid.voxels = (0..sums.len())
            .into_par_iter()
            .map(|v| {
                let s = &sums[v];
                let mut hood = *s;
                let mean_rgb = |x: &Sums| x.rgb.map(|c| c / x.n);
                for &n in grid.neighbours(v) {
                    let o = &sums[n as usize];
                    let (chroma, brightness) = rgb_difference(&mean_rgb(s), &mean_rgb(o));
                    if chroma > colour_limit.0 || brightness > colour_limit.1 {
                        continue;
                    }
                    hood.n += o.n;
                    hood.p += o.p;
                    hood.pp += o.pp;
                }
                let (normal, curvature) = normal_of(&hood, &s.view);
                Voxel {
                    count: s.n as u32,
                    centroid: Point3::from(s.p / s.n),
                    rgb: s.rgb.map(|c| c / s.n),
                    normal,
                    curvature,
                    colour_spread: (s.chroma_sq / s.n - (s.chroma / s.n).norm_squared())
                        .max(0.0)
                        .sqrt(),
                }
            })
            .collect();
        (grid, of_input)
    }

    /// The occupied voxels adjacent to voxel `v`.
    pub fn neighbours(&self, v: usize) -> &[u32] {
        &self.neighbours[self.starts[v] as usize..self.starts[v + 1] as usize]
    }

    /// Mean colour of the voxels `voxels` (black for none).
    pub fn mean_rgb(&self, voxels: &[usize]) -> [f64; 3] {
        let mut sum = [0.0; 3];
        for &v in voxels {
            for (s, c) in sum.iter_mut().zip(self.voxels[v].rgb) {
                *s += c;
            }
        }
        sum.map(|s| s / voxels.len().max(1) as f64)
    }

    /// Gives the points of dropped voxels (see [`NO_VOXEL`]) the kept voxel
    /// whose centroid is nearest, among the 27 around theirs and within
    /// `reach` m. They add nothing to that voxel's statistics; they only
    /// keep a thinly sampled rim or limb in the masks (a sparse voxel is
    /// mostly a surface's edge, seen by few pixels). Returns how many were
    /// adopted.
    pub fn adopt_sparse(&self, inputs: &[VoxelInput], of_input: &mut [u32], reach: f64) -> usize {
        let key = |p: &Point3<f64>| {
            [
                floor_i32(p.x / self.size),
                floor_i32(p.y / self.size),
                floor_i32(p.z / self.size),
            ]
        };
        let index: HashMap<[i32; 3], u32, BuildKeyHasher> = self
            .voxels
            .iter()
            .enumerate()
            .map(|(i, v)| (key(&v.centroid), i as u32))
            .collect();
        let mut adopted = 0;
        for (input, voxel) in inputs.iter().zip(of_input.iter_mut()) {
            if *voxel != NO_VOXEL {
                continue;
            }
            let k = key(&input.position);
            let mut best = (reach * reach, NO_VOXEL);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        if let Some(&n) = index.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) {
                            let d =
                                (self.voxels[n as usize].centroid - input.position).norm_squared();
                            if d < best.0 {
                                best = (d, n);
                            }
                        }
                    }
                }
            }
            if best.1 != NO_VOXEL {
                *voxel = best.1;
                adopted += 1;
            }
        }
        adopted
    }
}

/// The running sums of one voxel's points (`run`: their keys and input
/// indices, in order).
fn sums_of(run: &[([i32; 3], u32)], inputs: &[VoxelInput]) -> Sums {
    let mut s = Sums {
        n: 0.0,
        p: Vector3::zeros(),
        pp: Matrix3::zeros(),
        rgb: [0.0; 3],
        chroma: Vector3::zeros(),
        chroma_sq: 0.0,
        view: Vector3::zeros(),
    };
    for &(_, k) in run {
        let inp = &inputs[k as usize];
        let c = inp.position.coords;
        s.n += 1.0;
        s.p += c;
        s.pp += c * c.transpose();
        for (acc, v) in s.rgb.iter_mut().zip(inp.rgb) {
            *acc += v as f64;
        }
        let c = chromaticity(&inp.rgb.map(f64::from));
        s.chroma += c;
        s.chroma_sq += c.norm_squared();
        s.view += inp.to_camera;
    }
    s
}

/// `v.floor() as i32` without a call into libm (a cast truncates towards
/// zero, saturates, and takes NaN to 0, as the floored cast does).
fn floor_i32(v: f64) -> i32 {
    let t = v as i32;
    if (t as f64) > v {
        t.saturating_sub(1)
    } else {
        t
    }
}

/// A voxel key and an input index as one integer whose order is theirs
/// (key coordinates by lexicographic order, then the index): flipping the
/// sign bit maps i32 order onto u32 order.
fn pack(key: [i32; 3], input: u32) -> u128 {
    let u = |c: i32| (c as u32 ^ 0x8000_0000) as u128;
    u(key[0]) << 96 | u(key[1]) << 64 | u(key[2]) << 32 | input as u128
}

fn unpack(p: u128) -> ([i32; 3], u32) {
    let c = |shift: u32| ((p >> shift) as u32 ^ 0x8000_0000) as i32;
    ([c(96), c(64), c(32)], p as u32)
}

/// Hashes voxel keys with a multiply per word: std's SipHash, built
/// against adversarial keys, took a quarter of the voxel stage.
#[derive(Clone, Copy, Default)]
pub(super) struct BuildKeyHasher;

impl std::hash::BuildHasher for BuildKeyHasher {
    type Hasher = KeyHasher;
    fn build_hasher(&self) -> KeyHasher {
        KeyHasher(0)
    }
}

pub(super) struct KeyHasher(u64);

impl std::hash::Hasher for KeyHasher {
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(4) {
            let mut word = [0u8; 4];
            word[..chunk.len()].copy_from_slice(chunk);
            self.write_u32(u32::from_le_bytes(word));
        }
    }
    fn write_u32(&mut self, v: u32) {
        self.0 = (self.0.rotate_left(23) ^ v as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }
    fn write_usize(&mut self, v: usize) {
        self.write_u32(v as u32);
    }
    fn finish(&self) -> u64 {
        // Mix the high bits down: the table indexes by the low ones.
        let h = self.0 ^ (self.0 >> 29);
        h.wrapping_mul(0xbf58_476d_1ce4_e5b9) ^ (h >> 32)
    }
}

/// Smallest principal axis of the neighbourhood, turned towards `view`.
fn normal_of(hood: &Sums, view: &Vector3<f64>) -> (Vector3<f64>, f64) {
    let mean = hood.p / hood.n;
    let cov = hood.pp / hood.n - mean * mean.transpose();
    let e = SymmetricEigen::new(cov);
    let (mut k, mut total) = (0, 0.0);
    for i in 0..3 {
        total += e.eigenvalues[i].max(0.0);
        if e.eigenvalues[i] < e.eigenvalues[k] {
            k = i;
        }
    }
    let mut n: Vector3<f64> = e.eigenvectors.column(k).into_owned();
    if n.dot(view) < 0.0 {
        n = -n;
    }
    let curvature = if total > 0.0 {
        e.eigenvalues[k].max(0.0) / total
    } else {
        0.0
    };
    (n, curvature)
}

/// Angle between two voxels' normals, radians.
pub fn normal_angle(a: &Voxel, b: &Voxel) -> f64 {
    a.normal.dot(&b.normal).clamp(-1.0, 1.0).acos()
}

/// True when the surface folds inwards between `a` and `b` (the normals
/// converge: (n_a − n_b)·(x_a − x_b) < 0), the locally-convex test of LCCP.
/// `tolerance` (on the unit-length form) keeps near-flat pairs convex.
pub fn is_concave(a: &Voxel, b: &Voxel, tolerance: f64) -> bool {
    let d = a.centroid - b.centroid;
    let len = d.norm();
    len > 0.0 && (a.normal - b.normal).dot(&d) / len < -tolerance
}

/// Colour difference of two voxels: chromaticity distance (shading does
/// not change it) and the absolute log ratio of brightness.
pub fn colour_difference(a: &Voxel, b: &Voxel) -> (f64, f64) {
    rgb_difference(&a.rgb, &b.rgb)
}

/// Brightness of a colour (channel sum), kept off zero.
fn brightness(c: &[f64; 3]) -> f64 {
    c[0] + c[1] + c[2] + 1e-3
}

/// The colour with its brightness divided out.
fn chromaticity(c: &[f64; 3]) -> Vector3<f64> {
    Vector3::from(*c) / brightness(c)
}

/// [`colour_difference`] of two mean colours.
pub fn rgb_difference(a: &[f64; 3], b: &[f64; 3]) -> (f64, f64) {
    let chroma = (chromaticity(a) - chromaticity(b)).norm();
    (chroma, (brightness(a) / brightness(b)).ln().abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane_inputs(z: f64, n: usize, step: f64) -> Vec<VoxelInput> {
        let mut v = Vec::new();
        for i in 0..n {
            for j in 0..n {
                v.push(VoxelInput {
                    position: Point3::new(i as f64 * step, j as f64 * step, z),
                    rgb: [0.5, 0.5, 0.5],
                    to_camera: Vector3::z(),
                });
            }
        }
        v
    }

    #[test]
    fn a_plane_has_flat_upward_voxels_and_full_neighbourhoods() {
        let (grid, of) = VoxelGrid::build(&plane_inputs(0.0021, 40, 0.001), 0.005, 3, (0.05, 0.25));
        assert_eq!(grid.voxels.len(), 64);
        assert!(of.iter().all(|&v| v != NO_VOXEL));
        for (i, v) in grid.voxels.iter().enumerate() {
            assert!(v.normal.z > 0.999, "voxel {i} normal {:?}", v.normal);
            assert!(v.curvature < 1e-6);
        }
        // An interior voxel of an 8 × 8 layer has 8 neighbours.
        assert_eq!(grid.neighbours(9).len(), 8);
    }

    #[test]
    fn sparse_points_beside_a_surface_are_adopted_and_far_ones_are_not() {
        let mut inputs = plane_inputs(0.0021, 40, 0.001);
        let lone = |x: f64| VoxelInput {
            position: Point3::new(x, 0.0201, 0.0021),
            rgb: [0.9, 0.1, 0.1],
            to_camera: Vector3::z(),
        };
        // One point just past the plane's edge (x = 39 mm), one 30 mm out.
        inputs.extend([lone(0.0412), lone(0.070)]);
        let (grid, mut of) = VoxelGrid::build(&inputs, 0.005, 3, (0.05, 0.25));
        let before = grid.voxels.clone();
        let near = inputs.len() - 2;
        assert_eq!((of[near], of[near + 1]), (NO_VOXEL, NO_VOXEL));
        assert_eq!(grid.adopt_sparse(&inputs, &mut of, 0.0075), 1);
        let host = of[near] as usize;
        assert!(host < grid.voxels.len());
        assert!((grid.voxels[host].centroid - inputs[near].position).norm() < 0.0075);
        assert_eq!(of[near + 1], NO_VOXEL);
        // Adopting changes no voxel, and a reach of 0 adopts nothing.
        assert_eq!(grid.voxels, before);
        of[near] = NO_VOXEL;
        assert_eq!(grid.adopt_sparse(&inputs, &mut of, 0.0), 0);
    }

    #[test]
    fn the_fast_floor_and_the_packed_order_are_the_plain_ones() {
        let mut values = vec![
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -0.0,
            0.0,
            -1.0,
            -0.5,
            2147483647.5,
            -2147483648.5,
            3e9,
            -3e9,
        ];
        values.extend((0..400).map(|k| (k as f64 - 200.0) * 0.37));
        for &v in &values {
            assert_eq!(floor_i32(v), v.floor() as i32, "{v}");
        }
        let keys: Vec<([i32; 3], u32)> = (0..300)
            .map(|k: i32| {
                let c = |m: i32| [i32::MIN, -3, -1, 0, 1, 2, i32::MAX][((k * m) % 7) as usize];
                ([c(3), c(5), c(11)], (k * 7919 % 300) as u32)
            })
            .collect();
        let mut plain = keys.clone();
        plain.sort_unstable();
        let mut packed: Vec<u128> = keys.iter().map(|&(k, i)| pack(k, i)).collect();
        packed.par_sort_unstable();
        assert_eq!(packed.into_iter().map(unpack).collect::<Vec<_>>(), plain);
    }

    #[test]
    fn sparse_voxels_are_dropped() {
        let mut inputs = plane_inputs(0.0, 10, 0.001);
        inputs.push(VoxelInput {
            position: Point3::new(0.5, 0.5, 0.5),
            rgb: [1.0, 0.0, 0.0],
            to_camera: Vector3::z(),
        });
        let (grid, of) = VoxelGrid::build(&inputs, 0.005, 3, (0.05, 0.25));
        assert_eq!(*of.last().unwrap(), NO_VOXEL);
        assert_eq!(grid.voxels.len(), 4);
    }

    #[test]
    fn a_box_edge_is_convex_and_a_step_is_concave() {
        let at = |p: [f64; 3], n: [f64; 3]| Voxel {
            count: 1,
            centroid: Point3::from(p),
            rgb: [0.5; 3],
            normal: Vector3::from(n),
            curvature: 0.0,
            colour_spread: 0.0,
        };
        // Top of a box (+z) next to its side (+x): convex.
        let top = at([0.0, 0.0, 0.01], [0.0, 0.0, 1.0]);
        let side = at([0.01, 0.0, 0.0], [1.0, 0.0, 0.0]);
        assert!(!is_concave(&top, &side, 0.1));
        // Table (+z) next to a wall rising from it (−x facing): concave.
        let floor = at([-0.01, 0.0, 0.0], [0.0, 0.0, 1.0]);
        let wall = at([0.0, 0.0, 0.01], [-1.0, 0.0, 0.0]);
        assert!(is_concave(&floor, &wall, 0.1));
        assert!((normal_angle(&top, &side) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn shading_changes_brightness_not_chromaticity() {
        let v = |rgb: [f64; 3]| Voxel {
            count: 1,
            centroid: Point3::origin(),
            rgb,
            normal: Vector3::z(),
            curvature: 0.0,
            colour_spread: 0.0,
        };
        let (c, b) = colour_difference(&v([0.5, 0.3, 0.1]), &v([0.25, 0.15, 0.05]));
        assert!(c < 1e-3 && (b - 2f64.ln()).abs() < 0.01, "{c} {b}");
    }
}
