//! Round rims: the opening of a cup, a bowl, a vase or a funnel as a part
//! of its own.
//!
//! A rim is the top face of a thin wall: a band one or two voxels wide.
//! Its normals lean into the walls on both sides, so region growing hands
//! its voxels to the inner and the outer wall, or leaves it in pieces.
//! The rule therefore looks at shape, not normals: the top layer of an
//! object (within `rim_band` of its highest voxels) is a rim when it lies
//! on a circle in the table's plane, around an opening. A fitted circle of
//! radius `rim_radius` or more, with nearly every top voxel within
//! `rim_width` of it and the circle's inside free of them, makes those
//! voxels one part; a lid, a box's top or a pile fills the inside and
//! stays as it is.
//!
//! A voxel is 5 mm, as wide as the rim, so the part is then carved point
//! by point. Depth noise moves a point along its line of sight, never
//! off it, so a point is on the face when it lies near the face's height
//! and its line of sight meets the face's plane inside the ring: a
//! wall's point lifted to that height by noise meets the plane off the
//! ring, outside it for the outer wall and in the opening for the inner.

use super::objects::{region_members, NO_OBJECT};
use super::parts::Regions;
use super::voxels::{VoxelGrid, VoxelInput, NO_VOXEL};
use super::SegmentOptions;
use nalgebra::{Matrix3, Point3, Vector3};

/// Share of the top layer's voxels that must lie on the circle.
const ON_CIRCLE_SHARE: f64 = 0.9;
/// Largest share of the top layer inside the circle (in the opening).
const INSIDE_SHARE: f64 = 0.05;
/// Angular sectors of the circle, and the share of them the rim must
/// reach (5 of 12): one camera may see only the far half of a mug's top
/// at its height (the near half sinks into noise), a lone arc of a
/// handle or a banana's ridge reaches fewer.
const SECTORS: usize = 12;
const SECTOR_SHARE: f64 = 0.4;
/// Quantile of voxel height taken as the object's top, so a few flying
/// voxels above it do not set it.
const TOP_QUANTILE: f64 = 0.99;

/// A circle in the table's plane (table frame: z up), m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Circle {
    pub centre: [f64; 2],
    pub radius: f64,
}

impl Circle {
    /// Signed distance of (x, y) from the circle: positive outside, m.
    pub fn offset(&self, x: f64, y: f64) -> f64 {
        (x - self.centre[0]).hypot(y - self.centre[1]) - self.radius
    }
}

/// Makes the round rim of every object a part of its own, down to the
/// points: a rim voxel's points below the rim's face (the top of a wall)
/// move to the wall voxel beside them, and a neighbour's points at the
/// face's height move into the rim. Returns how many rims were found.
pub fn carve_rims(
    grid: &VoxelGrid,
    object_of: &[u32],
    regions: &mut Regions,
    inputs: &[VoxelInput],
    voxel_of: &mut [u32],
    opts: &SegmentOptions,
) -> usize {
    let objects = object_of
        .iter()
        .filter(|&&o| o != NO_OBJECT)
        .map(|&o| o as usize + 1)
        .max()
        .unwrap_or(0);
    // Each object's voxels: an object's id is its voxels' region here.
    let members = region_members(object_of, object_of, objects);
    let rims: Vec<(usize, Vec<usize>, Circle)> = members
        .iter()
        .enumerate()
        .filter_map(|(o, m)| rim_of(grid, m, opts).map(|(rim, circle)| (o, rim, circle)))
        .collect();
    if rims.is_empty() {
        return 0;
    }
    let points_of = points_by_voxel(grid.voxels.len(), voxel_of);
    for (object, rim, circle) in &rims {
        let part = regions.object_of_region.len() as u32;
        regions.object_of_region.push(*object as u32);
        for &a in rim {
            regions.of_voxel[a] = part;
        }
        let in_rim = |a: usize| regions.of_voxel[a] == part;
        let same = |a: usize| object_of[a] == *object as u32;
        let mut moves = Vec::new();
        let mut candidates: Vec<usize> = rim.clone();
        for &a in rim {
            candidates.extend(grid.neighbours(a).iter().map(|&b| b as usize));
        }
        candidates.sort_unstable();
        candidates.dedup();
        candidates.retain(|&a| same(a));
        let face = Face::measure(rim, circle, &points_of, inputs, opts);
        for &a in &candidates {
            for &i in &points_of[a] {
                let input = &inputs[i as usize];
                let p = input.position;
                let on_face = face.holds(input, opts);
                if on_face == in_rim(a) {
                    continue;
                }
                // A wall's point in a rim voxel whose neighbours are all rim
                // looks one ring further out.
                let target =
                    nearest(grid, a, &p, |b| same(b) && in_rim(b) == on_face).or_else(|| {
                        if on_face {
                            return None;
                        }
                        grid.neighbours(a)
                            .iter()
                            .filter_map(|&b| {
                                nearest(grid, b as usize, &p, |c| same(c) && !in_rim(c))
                            })
                            .min_by(|&b, &c| {
                                distance(grid, b, &p).total_cmp(&distance(grid, c, &p))
                            })
                    });
                if let Some(b) = target {
                    moves.push((i, b as u32));
                }
            }
        }
        for (i, b) in moves {
            voxel_of[i as usize] = b;
        }
    }
    rims.len()
}

/// Squared distance from voxel `v`'s centroid to `p`, m².
fn distance(grid: &VoxelGrid, v: usize, p: &Point3<f64>) -> f64 {
    (grid.voxels[v].centroid - p).norm_squared()
}

/// The neighbour of voxel `a` nearest to `p` among those that `take`.
fn nearest(
    grid: &VoxelGrid,
    a: usize,
    p: &Point3<f64>,
    take: impl Fn(usize) -> bool,
) -> Option<usize> {
    grid.neighbours(a)
        .iter()
        .map(|&b| b as usize)
        .filter(|&b| take(b))
        .min_by(|&b, &c| distance(grid, b, p).total_cmp(&distance(grid, c, p)))
}

/// Each voxel's points (indices into the samples).
fn points_by_voxel(voxels: usize, voxel_of: &[u32]) -> Vec<Vec<u32>> {
    let mut out: Vec<Vec<u32>> = vec![Vec::new(); voxels];
    for (i, &v) in voxel_of.iter().enumerate() {
        if v != NO_VOXEL {
            out[v as usize].push(i as u32);
        }
    }
    out
}

/// A rim's face: a flat ring at one height.
struct Face {
    height: f64,
    circle: Circle,
    /// The ring's inner and outer edge as offsets from the circle, m.
    inner: f64,
    outer: f64,
}

impl Face {
    /// The face of the rim voxels `rim` on `circle`. Its height is the mode
    /// of their points' heights in 1 mm bins (smoothed over three): the
    /// face's points crowd at one height, a wall's spread below it. The
    /// points within a bin of that height, traced along their lines of
    /// sight to the face's plane, fill the ring evenly, so the circle is
    /// fitted again to them (the voxels' circle leans towards the walls
    /// the cameras see). The ring's edges are those of a uniform band with
    /// the quartiles of their offsets from the circle (robust to a quarter
    /// of strays on either side), within `rim_width`.
    fn measure(
        rim: &[usize],
        circle: &Circle,
        points_of: &[Vec<u32>],
        inputs: &[VoxelInput],
        opts: &SegmentOptions,
    ) -> Face {
        const BIN: f64 = 0.001;
        let points = || {
            rim.iter()
                .flat_map(|&a| points_of[a].iter().map(|&i| &inputs[i as usize]))
        };
        let low = points().map(|p| p.position.z).fold(f64::INFINITY, f64::min);
        let bin = |z: f64| ((z - low) / BIN) as usize + 1;
        let mut counts = vec![0usize; points().map(|p| bin(p.position.z)).max().unwrap_or(0) + 2];
        for p in points() {
            counts[bin(p.position.z)] += 1;
        }
        let best = (1..counts.len() - 1)
            .max_by_key(|&b| counts[b - 1] + counts[b] + counts[b + 1])
            .unwrap_or(1);
        let mut face = Face {
            height: low + (best as f64 - 0.5) * BIN,
            circle: *circle,
            inner: -opts.rim_width,
            outer: opts.rim_width,
        };
        let level: Vec<&VoxelInput> = points()
            .filter(|p| (p.position.z - face.height).abs() <= 1.5 * BIN)
            .collect();
        for _ in 0..2 {
            let traced: Vec<Point3<f64>> = level
                .iter()
                .filter(|p| face.offset(p).abs() <= opts.rim_width)
                .map(|p| face.on_plane(p))
                .collect();
            match fit_circle(&traced) {
                Some(c) if (c.radius - face.circle.radius).abs() < opts.rim_width => {
                    face.circle = c
                }
                _ => break,
            }
        }
        let mut offsets: Vec<f64> = level.iter().map(|p| face.offset(p)).collect();
        if offsets.len() >= 8 {
            offsets.sort_unstable_by(f64::total_cmp);
            let quartile = |q: usize| offsets[q * (offsets.len() - 1) / 4];
            let (q1, q3) = (quartile(1), quartile(3));
            let half_spread = (q3 - q1) / 2.0;
            face.inner = (q1 - half_spread).max(-opts.rim_width);
            face.outer = (q3 + half_spread).min(opts.rim_width);
        }
        face
    }

    /// Distance from the circle of where the point's line of sight meets
    /// the face's plane: depth noise moves a point along that line, so a
    /// wall's point raised to the face's height by noise still meets the
    /// plane off the ring (outside it for the outer wall, in the opening
    /// for the inner).
    fn offset(&self, input: &VoxelInput) -> f64 {
        let q = self.on_plane(input);
        self.circle.offset(q.x, q.y)
    }

    /// Where the point's line of sight meets the face's plane (the point
    /// itself for a grazing line).
    fn on_plane(&self, input: &VoxelInput) -> Point3<f64> {
        let (p, up) = (input.position, input.to_camera.z);
        let along = if up > 0.1 {
            (self.height - p.z) / up
        } else {
            0.0
        };
        p + input.to_camera * along
    }

    /// True when the point lies on the face: near its height, and its line
    /// of sight meets the ring.
    fn holds(&self, input: &VoxelInput, opts: &SegmentOptions) -> bool {
        (input.position.z - self.height).abs() <= opts.rim_depth
            && (self.inner..=self.outer).contains(&self.offset(input))
    }
}

/// The voxels of one object's round rim and its circle, if it has one.
pub fn rim_of(
    grid: &VoxelGrid,
    object: &[usize],
    opts: &SegmentOptions,
) -> Option<(Vec<usize>, Circle)> {
    let centroid = |a: usize| grid.voxels[a].centroid;
    let mut heights: Vec<f64> = object.iter().map(|&a| centroid(a).z).collect();
    if heights.is_empty() {
        return None;
    }
    let k = ((heights.len() - 1) as f64 * TOP_QUANTILE).round() as usize;
    let top = *heights.select_nth_unstable_by(k, f64::total_cmp).1;
    let layer: Vec<usize> = object
        .iter()
        .copied()
        .filter(|&a| centroid(a).z >= top - opts.rim_band)
        .collect();
    let min_voxels = (std::f64::consts::TAU * opts.rim_radius * SECTOR_SHARE / grid.size) as usize;
    if layer.len() < min_voxels.max(3) {
        return None;
    }
    let points: Vec<Point3<f64>> = layer.iter().map(|&a| centroid(a)).collect();
    let circle = fit_circle(&points)?;
    if circle.radius < opts.rim_radius {
        return None;
    }
    let offset = |p: &Point3<f64>| circle.offset(p.x, p.y);
    let on: Vec<usize> = layer
        .iter()
        .zip(&points)
        .filter(|(_, p)| offset(p).abs() <= opts.rim_width)
        .map(|(&a, _)| a)
        .collect();
    let inside = points
        .iter()
        .filter(|p| offset(p) < -opts.rim_width)
        .count();
    let n = layer.len() as f64;
    let mut sectors = [false; SECTORS];
    for &a in &on {
        let p = centroid(a);
        let angle = (p.y - circle.centre[1]).atan2(p.x - circle.centre[0]);
        let s = ((angle / std::f64::consts::TAU + 0.5) * SECTORS as f64) as usize;
        sectors[s.min(SECTORS - 1)] = true;
    }
    let reached = sectors.iter().filter(|&&s| s).count() as f64 / SECTORS as f64;
    let round = on.len() as f64 >= ON_CIRCLE_SHARE * n
        && inside as f64 <= INSIDE_SHARE * n
        && reached >= SECTOR_SHARE;
    round.then_some((on, circle))
}

/// Least-squares circle through the points' (x, y) (Kåsa's algebraic fit,
/// about their mean for conditioning); `None` when they are collinear.
pub fn fit_circle(points: &[Point3<f64>]) -> Option<Circle> {
    if points.len() < 3 {
        return None;
    }
    let n = points.len() as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |(x, y), p| (x + p.x / n, y + p.y / n));
    // x² + y² + D x + E y + F = 0 in centred coordinates.
    let mut normal = Matrix3::<f64>::zeros();
    let mut rhs = Vector3::<f64>::zeros();
    for p in points {
        let (x, y) = (p.x - mx, p.y - my);
        let row = Vector3::new(x, y, 1.0);
        normal += row * row.transpose();
        rhs -= row * (x * x + y * y);
    }
    let s = normal.cholesky()?.solve(&rhs);
    let (cx, cy) = (-s.x / 2.0, -s.y / 2.0);
    let r2 = cx * cx + cy * cy - s.z;
    (r2 > 0.0 && r2.is_finite()).then(|| Circle {
        centre: [cx + mx, cy + my],
        radius: r2.sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(x: f64, y: f64, z: f64, to_camera: Vector3<f64>) -> VoxelInput {
        VoxelInput {
            position: Point3::new(x, y, z),
            rgb: [0.8, 0.8, 0.7],
            to_camera,
        }
    }

    /// Samples of an open tube (radius `r`, wall to `r - wall`, `height`
    /// tall) with its top ring, every 1.5 mm, as two cameras 45° above the
    /// table at −y and +y see it (a wall's point by the camera it faces,
    /// not at grazing angles, where a depth camera returns nothing);
    /// `lid` closes the top.
    fn tube(r: f64, wall: f64, height: f64, lid: bool) -> Vec<VoxelInput> {
        let cameras =
            [Vector3::new(0.0, -1.0, 1.0), Vector3::new(0.0, 1.0, 1.0)].map(|c| c.normalize());
        let mut out = Vec::new();
        let step = 0.0015;
        let turns = (std::f64::consts::TAU * r / step) as usize;
        for i in 0..turns {
            let t = std::f64::consts::TAU * i as f64 / turns as f64;
            let outward = Vector3::new(t.cos(), t.sin(), 0.0);
            for k in 0..(height / step) as usize {
                let z = k as f64 * step;
                for (radius, normal) in [(r, outward), (r - wall, -outward)] {
                    if let Some(&c) = cameras.iter().find(|c| c.dot(&normal) > 0.3) {
                        out.push(input(radius * t.cos(), radius * t.sin(), z, c));
                    }
                }
            }
        }
        let inner = if lid { 0.0 } else { r - wall };
        let mut rr = inner;
        while rr <= r {
            let turns = ((std::f64::consts::TAU * rr / step) as usize).max(1);
            for i in 0..turns {
                let t = std::f64::consts::TAU * i as f64 / turns as f64;
                let (x, y) = (rr * t.cos(), rr * t.sin());
                out.push(input(x, y, height, cameras[(y > 0.0) as usize]));
            }
            rr += step;
        }
        out
    }

    fn rim(samples: &[VoxelInput]) -> Option<Vec<usize>> {
        let opts = SegmentOptions::default();
        let (grid, _) = VoxelGrid::build(samples, opts.voxel, 3, opts.colour_limit());
        let all: Vec<usize> = (0..grid.voxels.len()).collect();
        rim_of(&grid, &all, &opts).map(|(r, _)| {
            for &a in &r {
                assert!(
                    grid.voxels[a].centroid.z > 0.1 - 0.006,
                    "rim voxel below the top"
                );
            }
            r
        })
    }

    #[test]
    fn circle_fit_recovers_centre_and_radius() {
        let points: Vec<Point3<f64>> = (0..20)
            .map(|i| {
                let t = i as f64 * 0.3;
                Point3::new(0.5 + 0.04 * t.cos(), -0.2 + 0.04 * t.sin(), 0.1)
            })
            .collect();
        let c = fit_circle(&points).unwrap();
        assert!((c.centre[0] - 0.5).abs() < 1e-9 && (c.centre[1] + 0.2).abs() < 1e-9);
        assert!((c.radius - 0.04).abs() < 1e-9);
        let line: Vec<Point3<f64>> = (0..5).map(|i| Point3::new(i as f64, 0.0, 0.0)).collect();
        assert_eq!(fit_circle(&line), None);
    }

    #[test]
    fn an_open_cup_has_a_rim_and_a_closed_can_has_none() {
        let cup = rim(&tube(0.042, 0.008, 0.1, false)).expect("the cup's opening is a rim");
        // The ring's top layer: about its circumference in 5 mm voxels.
        assert!(cup.len() >= 40, "{} rim voxels", cup.len());
        assert_eq!(rim(&tube(0.042, 0.008, 0.1, true)), None, "a lid is no rim");
    }

    #[test]
    fn the_rim_part_holds_the_face_points_and_not_the_walls_below() {
        let opts = SegmentOptions::default();
        let samples = tube(0.042, 0.008, 0.1, false);
        let (grid, mut voxel_of) = VoxelGrid::build(&samples, opts.voxel, 3, opts.colour_limit());
        let object_of = vec![0; grid.voxels.len()];
        let mut regions = Regions {
            of_voxel: vec![0; grid.voxels.len()],
            object_of_region: vec![0],
        };
        let found = carve_rims(
            &grid,
            &object_of,
            &mut regions,
            &samples,
            &mut voxel_of,
            &opts,
        );
        assert_eq!((found, regions.object_of_region.len()), (1, 2));
        let in_rim =
            |i: usize| voxel_of[i] != NO_VOXEL && regions.of_voxel[voxel_of[i] as usize] == 1;
        let (mut face, mut face_in, mut wall_in) = (0, 0, 0);
        for (i, s) in samples.iter().enumerate() {
            if (s.position.z - 0.1).abs() < 1e-9 {
                face += 1;
                face_in += in_rim(i) as usize;
            } else if s.position.z < 0.1 - 0.003 {
                wall_in += in_rim(i) as usize;
            }
        }
        assert!(
            face_in as f64 >= 0.9 * face as f64,
            "{face_in} of {face} face points"
        );
        assert_eq!(wall_in, 0, "wall points 3 mm or more below the face");
    }

    #[test]
    fn a_small_ring_is_no_rim() {
        assert_eq!(rim(&tube(0.01, 0.004, 0.03, false)), None);
    }
}
