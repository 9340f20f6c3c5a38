//! The fused point cloud the sampler and the collision checks work on.
//!
//! Every valid depth pixel of every view is back-projected into the base
//! frame with the label id at that pixel ([`fuse_views`]). The points are
//! then binned into a voxel hash ([`VoxelCloud`]): one voxel keeps the
//! centroid, the majority label and second moments of its points, so a
//! normal is the mean of its points' depth-image normals (central
//! differences on the organised depth image, exact on flat faces up to a
//! pixel from an edge) or, where those disagree or are missing, a local PCA
//! over the same-label 3×3×3 voxel neighbourhood (smallest eigenvector of
//! the pooled covariance), flipped towards the camera that saw the voxel. A coarser bucket grid answers box queries.

use crate::scene::model::Plane;
use crate::sensor::observation::{CloudPoint, Observation};
use nalgebra::{Matrix3, Point3, SymmetricEigen, Unit, Vector3};
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// Back-projects all valid depth pixels (every `stride`-th row and column)
/// of all views into base-frame points with their labels and per-pixel
/// normals (see [`pixel_normal`]).
pub fn fuse_views(observation: &Observation, stride: usize) -> Vec<CloudPoint> {
    fuse_views_within(observation, stride, Crop::default())
}

/// Which points fusion keeps.
#[derive(Clone, Copy, Debug, Default)]
pub struct Crop<'a> {
    /// Only points inside this box `(lower, upper)`; only the pixels whose
    /// rays can reach it are visited.
    pub within: Option<&'a (Point3<f64>, Point3<f64>)>,
    /// `(table, band)`: drop unlabelled points less than `band` above the
    /// table (or below it), the noisy samples of the table that
    /// [`super::hand::near_floor`] skips anyway; the plane stands in for them.
    pub floor: Option<(&'a Plane, f64)>,
}

/// [`fuse_views`] keeping only the points `crop` keeps; normals are
/// computed only for those, which is most of the cost.
pub fn fuse_views_within(observation: &Observation, stride: usize, crop: Crop) -> Vec<CloudPoint> {
    let stride = stride.max(1);
    // One thread per view; the views are joined in order, so the result is
    // the same as a sequential pass.
    std::thread::scope(|scope| {
        let workers: Vec<_> = observation
            .views
            .iter()
            .enumerate()
            .map(|(i, view)| scope.spawn(move || fuse_view(view, i as u16, stride, crop)))
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().unwrap_or_default())
            .collect()
    })
}

fn fuse_view(
    view: &crate::sensor::observation::CameraView,
    view_index: u16,
    stride: usize,
    crop: Crop,
) -> Vec<CloudPoint> {
    let mut points = Vec::new();
    let Some(depth) = &view.depth else {
        return points;
    };
    let cam = &view.camera;
    if depth.data.len() != (depth.width as usize) * (depth.height as usize) {
        return points;
    }
    // Normals are computed in the camera frame (a rotation preserves
    // the cross product) and turned once: a quarter of the transforms.
    let rotation = cam.base_from_camera.rotation.to_rotation_matrix();
    let translation = cam.base_from_camera.translation.vector;
    let (columns, rows) = crop
        .within
        .and_then(|(lo, hi)| pixels_seeing(cam, (depth.width, depth.height), lo, hi))
        .unwrap_or((0..depth.width as i64, 0..depth.height as i64));
    // Snapped to the stride grid, so a crop visits the pixels a full pass
    // would.
    let on_grid =
        |r: std::ops::Range<i64>| r.start.div_euclid(stride as i64) * stride as i64..r.end;
    let (columns, rows) = (on_grid(columns), on_grid(rows));
    for y in rows.step_by(stride) {
        for x in columns.clone().step_by(stride) {
            let Some(d) = depth.get(x, y) else { continue };
            let local = camera_point(cam, x, y, d);
            let position = Point3::from(rotation * local.coords + translation);
            if crop
                .within
                .is_some_and(|(lo, hi)| !in_box(&position, lo, hi))
            {
                continue;
            }
            let label = view.labels.as_ref().map_or(0, |l| l.get(x, y));
            let on_table =
                |(table, band): (&Plane, f64)| (position - table.point).dot(&table.normal) < band;
            if label == 0 && crop.floor.is_some_and(on_table) {
                continue;
            }
            points.push(CloudPoint {
                position,
                normal: camera_normal(cam, depth, x, y, d).map(|n| {
                    let towards_camera = if n.dot(&local.coords) > 0.0 { -n } else { n };
                    rotation * towards_camera
                }),
                label,
                view: view_index,
            });
        }
    }
    points
}

/// The pixel columns and rows whose rays can meet the box: the bounds of its
/// projected corners (a pinhole image of a convex body lies in the hull of
/// its corners' images), one pixel wider. None if a corner is behind the
/// camera, where that bound fails.
fn pixels_seeing(
    cam: &crate::sensor::camera::PinholeCamera,
    (width, height): (u32, u32),
    lo: &Point3<f64>,
    hi: &Point3<f64>,
) -> Option<(std::ops::Range<i64>, std::ops::Range<i64>)> {
    let (mut u0, mut u1, mut v0, mut v1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for k in 0..8 {
        let corner = Point3::new(
            if k & 1 == 0 { lo.x } else { hi.x },
            if k & 2 == 0 { lo.y } else { hi.y },
            if k & 4 == 0 { lo.z } else { hi.z },
        );
        let (px, _) = cam.project(&corner)?;
        (u0, u1, v0, v1) = (u0.min(px.x), u1.max(px.x), v0.min(px.y), v1.max(px.y));
    }
    let clamp = |a: f64, b: f64, size: u32| {
        let start = (a.floor() as i64 - 1).clamp(0, size as i64);
        let end = (b.ceil() as i64 + 2).clamp(0, size as i64);
        start..end.max(start)
    };
    Some((clamp(u0, u1, width), clamp(v0, v1, height)))
}

fn in_box(q: &Point3<f64>, lo: &Point3<f64>, hi: &Point3<f64>) -> bool {
    q.x >= lo.x && q.y >= lo.y && q.z >= lo.z && q.x <= hi.x && q.y <= hi.y && q.z <= hi.z
}

/// The axis-aligned box around the depth pixels (every `stride`-th) labelled
/// with one of `labels`, inflated by `margin` metres; None when no pixel
/// carries them.
pub fn labelled_box(
    observation: &Observation,
    stride: usize,
    labels: &[u16],
    margin: f64,
) -> Option<(Point3<f64>, Point3<f64>)> {
    let stride = stride.max(1);
    let mut min = Point3::from(Vector3::repeat(f64::INFINITY));
    let mut max = Point3::from(Vector3::repeat(f64::NEG_INFINITY));
    for view in &observation.views {
        let (Some(depth), Some(ids)) = (&view.depth, &view.labels) else {
            continue;
        };
        for y in (0..depth.height as i64).step_by(stride) {
            for x in (0..depth.width as i64).step_by(stride) {
                if !labels.contains(&ids.get(x, y)) {
                    continue;
                }
                let Some(d) = depth.get(x, y) else { continue };
                let p = view.camera.back_project(x as f64, y as f64, d as f64);
                min = min.inf(&p);
                max = max.sup(&p);
            }
        }
    }
    let m = Vector3::repeat(margin);
    (min.x <= max.x).then(|| (min - m, max + m))
}

/// The points around the object labelled with one of `labels`: the box of
/// its points inflated by `margin` metres (all points when none carries
/// the labels), without the table's own samples when `floor` is given (see
/// [`Crop::floor`]). The same as cropping [`fuse_views`], at a fraction of
/// the cost. Only the neighbourhood of the object matters for grasping it;
/// the rest of the scene is the planner's.
pub fn fuse_around(
    observation: &Observation,
    stride: usize,
    labels: &[u16],
    margin: f64,
    floor: Option<(&Plane, f64)>,
) -> Vec<CloudPoint> {
    let bounds = labelled_box(observation, stride, labels, margin);
    let crop = Crop {
        within: bounds.as_ref(),
        floor,
    };
    fuse_views_within(observation, stride, crop)
}

/// The surface normal at a depth pixel from central differences of its
/// back-projected neighbours, `NORMAL_BASELINE` (3 mm) to each side (in
/// pixels at this depth, at least 1), which keeps depth noise of ~1 mm from
/// swamping the difference. None at a depth discontinuity (a neighbour
/// missing or more than 5 mm + 2 % of the depth away): there the surface
/// is not seen well enough to tell.
pub fn pixel_normal(
    cam: &crate::sensor::camera::PinholeCamera,
    depth: &crate::sensor::observation::DepthImage,
    x: i64,
    y: i64,
    d: f32,
) -> Option<Unit<Vector3<f64>>> {
    camera_normal(cam, depth, x, y, d).map(|n| cam.base_from_camera.rotation * n)
}

/// A depth pixel back-projected in the camera frame.
#[inline(always)]
fn camera_point(cam: &crate::sensor::camera::PinholeCamera, x: i64, y: i64, d: f32) -> Point3<f64> {
    let d = d as f64;
    Point3::new(
        (x as f64 - cam.cx) / cam.fx * d,
        (y as f64 - cam.cy) / cam.fy * d,
        d,
    )
}

/// [`pixel_normal`] in the camera frame.
fn camera_normal(
    cam: &crate::sensor::camera::PinholeCamera,
    depth: &crate::sensor::observation::DepthImage,
    x: i64,
    y: i64,
    d: f32,
) -> Option<Unit<Vector3<f64>>> {
    let step = ((NORMAL_BASELINE * cam.fx / d as f64).round() as i64).max(1);
    let jump = 0.005 + 0.02 * d as f64;
    let at = |xx: i64, yy: i64| -> Option<Point3<f64>> {
        let dd = depth.get(xx, yy)?;
        ((dd - d).abs() as f64 <= jump).then(|| camera_point(cam, xx, yy, dd))
    };
    let dx = at(x + step, y)? - at(x - step, y)?;
    let dy = at(x, y + step)? - at(x, y - step)?;
    let n = dx.cross(&dy);
    (n.norm() > 1e-12).then(|| Unit::new_normalize(n))
}

/// Half the baseline of a pixel normal's central differences, metres.
pub const NORMAL_BASELINE: f64 = 0.003;

/// Camera centres of the observation's views, base frame, by view index.
pub fn view_origins(observation: &Observation) -> Vec<Point3<f64>> {
    observation
        .views
        .iter()
        .map(|v| Point3::from(v.camera.base_from_camera.translation.vector))
        .collect()
}

/// A multiplicative hash for packed voxel keys (std's SipHash is 5× slower
/// here and DoS resistance is not needed for geometry).
#[derive(Default, Clone, Copy)]
pub struct KeyHasher(u64);

impl Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 = (self.0 ^ *b as u64).wrapping_mul(0x100_0000_01b3);
        }
    }
    fn write_u64(&mut self, v: u64) {
        // murmur3's fmix64: every input bit reaches the low bits the table indexes by.
        let mut h = v;
        h ^= h >> 33;
        h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
        h ^= h >> 33;
        h = h.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
        self.0 = h ^ (h >> 33);
    }
}

type KeyMap<V> = HashMap<u64, V, BuildHasherDefault<KeyHasher>>;

/// Packs integer cell coordinates (±2²⁰ cells) into one key.
fn pack(c: [i64; 3]) -> u64 {
    const OFFSET: i64 = 1 << 20;
    const MASK: u64 = (1 << 21) - 1;
    let f = |v: i64| ((v + OFFSET) as u64) & MASK;
    (f(c[0]) << 42) | (f(c[1]) << 21) | f(c[2])
}

fn cell_of(p: &Point3<f64>, size: f64) -> [i64; 3] {
    [
        (p.x / size).floor() as i64,
        (p.y / size).floor() as i64,
        (p.z / size).floor() as i64,
    ]
}

/// One occupied voxel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Voxel {
    pub centroid: Point3<f64>,
    /// Unit normal facing the camera that saw the voxel, once estimated.
    pub normal: Option<Unit<Vector3<f64>>>,
    /// Majority label of the voxel's points (0 = none).
    pub label: u16,
    pub count: u32,
    /// View index of the voxel's first point.
    pub view: u16,
}

#[derive(Clone, Copy, Default)]
struct Moments {
    sum: Vector3<f64>,
    normal_sum: Vector3<f64>,
    normals: u32,
    outer: [f64; 6],
    labels: [(u16, u32); 3],
}

/// A voxel-hashed cloud with per-voxel normals and a bucket grid for box queries.
pub struct VoxelCloud {
    /// Voxel edge, metres.
    pub voxel_size: f64,
    pub voxels: Vec<Voxel>,
    index: KeyMap<u32>,
    moments: Vec<Moments>,
    bucket_size: f64,
    buckets: KeyMap<Vec<u32>>,
    /// Camera centres by view index.
    pub origins: Vec<Point3<f64>>,
}

impl VoxelCloud {
    /// Bins `points` into voxels of `voxel_size` metres; `origins` are the
    /// camera centres by view index (for orienting normals).
    pub fn build(points: &[CloudPoint], origins: &[Point3<f64>], voxel_size: f64) -> Self {
        let mut index: KeyMap<u32> = KeyMap::default();
        let mut moments: Vec<Moments> = Vec::new();
        let mut first_view: Vec<u16> = Vec::new();
        // Neighbouring pixels mostly share a voxel: remember the last one.
        let mut last: Option<(u64, usize)> = None;
        for p in points {
            let key = pack(cell_of(&p.position, voxel_size));
            let i = match last {
                Some((k, i)) if k == key => i,
                _ => {
                    let i = *index.entry(key).or_insert_with(|| {
                        moments.push(Moments::default());
                        first_view.push(p.view);
                        (moments.len() - 1) as u32
                    }) as usize;
                    last = Some((key, i));
                    i
                }
            };
            let m = &mut moments[i];
            let v = p.position.coords;
            m.sum += v;
            m.outer[0] += v.x * v.x;
            m.outer[1] += v.x * v.y;
            m.outer[2] += v.x * v.z;
            m.outer[3] += v.y * v.y;
            m.outer[4] += v.y * v.z;
            m.outer[5] += v.z * v.z;
            add_label(&mut m.labels, p.label);
            if let Some(n) = p.normal {
                m.normal_sum += n.into_inner();
                m.normals += 1;
            }
        }
        let voxels: Vec<Voxel> = moments
            .iter()
            .zip(&first_view)
            .map(|(m, view)| {
                let count: u32 = m.labels.iter().map(|l| l.1).sum();
                Voxel {
                    centroid: Point3::from(m.sum / count.max(1) as f64),
                    normal: agreeing_normal(m),
                    label: m.labels.iter().max_by_key(|l| l.1).map_or(0, |l| l.0),
                    count,
                    view: *view,
                }
            })
            .collect();
        let bucket_size = voxel_size * 5.0;
        let mut buckets: KeyMap<Vec<u32>> = KeyMap::default();
        for (i, v) in voxels.iter().enumerate() {
            buckets
                .entry(pack(cell_of(&v.centroid, bucket_size)))
                .or_default()
                .push(i as u32);
        }
        VoxelCloud {
            voxel_size,
            voxels,
            index,
            moments,
            bucket_size,
            buckets,
            origins: origins.to_vec(),
        }
    }

    /// Replaces the normals of the voxels `wanted` selects by local PCA
    /// (3×3×3 neighbourhood, same label only, so a thin part's normal does
    /// not lean into the table); a neighbourhood of fewer than 3 voxels'
    /// worth of points, or a degenerate one, leaves the normal `None`.
    pub fn estimate_normals(&mut self, wanted: impl Fn(&Voxel) -> bool) {
        for i in 0..self.voxels.len() {
            if !wanted(&self.voxels[i]) {
                continue;
            }
            self.voxels[i].normal = self.pca_normal(i);
        }
    }

    /// The normal of voxel `i`: the stored one (set at build from its points'
    /// pixel normals when they agree, resultant ≥ 0.8 of the count, or by
    /// [`Self::estimate_normals`]); else a fresh local PCA.
    pub fn normal_at(&self, i: usize) -> Option<Unit<Vector3<f64>>> {
        let voxel = self.voxels.get(i)?;
        if voxel.normal.is_some() {
            return voxel.normal;
        }
        self.pca_normal(i)
    }

    /// Local PCA normal over the same-label 3×3×3 neighbourhood.
    pub fn pca_normal(&self, i: usize) -> Option<Unit<Vector3<f64>>> {
        let voxel = self.voxels.get(i)?;
        let c = cell_of(&voxel.centroid, self.voxel_size);
        let mut sum = Vector3::zeros();
        let mut outer = [0.0; 6];
        let mut count = 0u32;
        let mut cells = 0;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let key = pack([c[0] + dx, c[1] + dy, c[2] + dz]);
                    if let Some(&j) = self.index.get(&key) {
                        if self.voxels[j as usize].label != voxel.label {
                            continue;
                        }
                        let m = &self.moments[j as usize];
                        sum += m.sum;
                        for (acc, v) in outer.iter_mut().zip(&m.outer) {
                            *acc += v;
                        }
                        count += self.voxels[j as usize].count;
                        cells += 1;
                    }
                }
            }
        }
        if cells < 3 || count < 3 {
            return None;
        }
        let n = count as f64;
        let mean = sum / n;
        let cov = Matrix3::new(
            outer[0] / n - mean.x * mean.x,
            outer[1] / n - mean.x * mean.y,
            outer[2] / n - mean.x * mean.z,
            outer[1] / n - mean.x * mean.y,
            outer[3] / n - mean.y * mean.y,
            outer[4] / n - mean.y * mean.z,
            outer[2] / n - mean.x * mean.z,
            outer[4] / n - mean.y * mean.z,
            outer[5] / n - mean.z * mean.z,
        );
        let eig = SymmetricEigen::new(cov);
        let (min_i, _) = eig
            .eigenvalues
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))?;
        let mut normal = eig.eigenvectors.column(min_i).into_owned();
        if !normal.iter().all(|v| v.is_finite()) || normal.norm() < 0.5 {
            return None;
        }
        if let Some(origin) = self.origins.get(voxel.view as usize) {
            if normal.dot(&(origin - voxel.centroid)) < 0.0 {
                normal = -normal;
            }
        }
        Some(Unit::new_normalize(normal))
    }

    /// Calls `visit` with every voxel index whose centroid lies in the
    /// axis-aligned box [min, max].
    pub fn for_each_in_aabb(
        &self,
        min: &Point3<f64>,
        max: &Point3<f64>,
        mut visit: impl FnMut(u32, &Voxel),
    ) {
        let lo = cell_of(min, self.bucket_size);
        let hi = cell_of(max, self.bucket_size);
        for x in lo[0]..=hi[0] {
            for y in lo[1]..=hi[1] {
                for z in lo[2]..=hi[2] {
                    let Some(bucket) = self.buckets.get(&pack([x, y, z])) else {
                        continue;
                    };
                    for &i in bucket {
                        let v = &self.voxels[i as usize];
                        let p = &v.centroid;
                        if p.x >= min.x
                            && p.y >= min.y
                            && p.z >= min.z
                            && p.x <= max.x
                            && p.y <= max.y
                            && p.z <= max.z
                        {
                            visit(i, v);
                        }
                    }
                }
            }
        }
    }

    /// Indices of voxels within `radius` of `center`, appended to `out`.
    pub fn within_radius(&self, center: &Point3<f64>, radius: f64, out: &mut Vec<u32>) {
        let r = Vector3::repeat(radius);
        let r2 = radius * radius;
        self.for_each_in_aabb(&(center - r), &(center + r), |i, v| {
            if (v.centroid - center).norm_squared() <= r2 {
                out.push(i);
            }
        });
    }
}

/// The mean pixel normal of a voxel when its points agree (resultant
/// ≥ 0.8 of their count), else None.
fn agreeing_normal(m: &Moments) -> Option<Unit<Vector3<f64>>> {
    (m.normals > 0 && m.normal_sum.norm() >= 0.8 * m.normals as f64)
        .then(|| Unit::new_normalize(m.normal_sum))
}

fn add_label(labels: &mut [(u16, u32); 3], label: u16) {
    if let Some(slot) = labels.iter_mut().find(|l| l.0 == label && l.1 > 0) {
        slot.1 += 1;
    } else if let Some(slot) = labels.iter_mut().find(|l| l.1 == 0) {
        *slot = (label, 1);
    } else if let Some(slot) = labels.iter_mut().min_by_key(|l| l.1) {
        // A fourth label in one voxel: replace the rarest (voxels are mm-sized).
        *slot = (label, 1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_normals_face_the_camera() {
        let mut points = Vec::new();
        for i in 0..40 {
            for j in 0..40 {
                points.push(CloudPoint {
                    position: Point3::new(i as f64 * 0.002, j as f64 * 0.002, 0.1),
                    normal: None,
                    label: 7,
                    view: 0,
                });
            }
        }
        let mut cloud = VoxelCloud::build(&points, &[Point3::new(0.0, 0.0, 1.0)], 0.004);
        cloud.estimate_normals(|v| v.label == 7);
        let mut seen = 0;
        for v in &cloud.voxels {
            let n = v.normal.expect("interior plane voxels get normals");
            assert!(n.z > 0.99, "{n:?}");
            assert_eq!(v.label, 7);
            seen += 1;
        }
        assert_eq!(seen, 400);
        let mut near = Vec::new();
        cloud.within_radius(&Point3::new(0.04, 0.04, 0.1), 0.01, &mut near);
        assert!(!near.is_empty() && near.len() < 40);
    }
}
