//! The supporting plane: which of the large planes in view is the table.
//!
//! The largest plane is not always the table: a small table seen from
//! above shows more floor than table top, and a floor, a table behind or a
//! chair's seat are planes too. The table is the plane the workspace
//! stands on, so among the *large* planes (sequential RANSAC) it is:
//! - with a known base frame, the roughly horizontal one nearest z = 0
//!   ([`fit_table`]);
//! - with only a camera, the one nearest the camera among those whose
//!   normal points up in the image, as a camera looking down at a table
//!   sees it ([`table_under_camera`]); `copac scene from-rgbd` makes the
//!   base frame from it.

use super::plane::{ransac_plane, PlaneFit};
use super::PerceptionOptions;
use crate::scene::error::SceneError;
use crate::scene::model::Plane;
use crate::sensor::rgbd::RgbdFrame;
use nalgebra::{
    Isometry3, Matrix3, Point3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3,
};

/// Largest number of planes peeled off by sequential RANSAC.
const MAX_PLANES: usize = 5;
/// A plane is large when it holds this share of all points …
const MIN_SHARE: f64 = 0.08;
/// … and this share of the largest plane's points.
const MIN_SHARE_OF_LARGEST: f64 = 0.25;
/// Fewest inliers of a table plane.
const MIN_TABLE_POINTS: usize = 50;

/// Planes found one after another, each fitted on the points the earlier
/// ones left, largest first; `accept` filters candidate normals. The
/// inlier indices refer to `points`.
pub fn plane_candidates(
    points: &[Point3<f64>],
    opts: &PerceptionOptions,
    accept: impl Fn(&Unit<Vector3<f64>>) -> bool + Copy,
) -> Vec<PlaneFit> {
    let mut left: Vec<usize> = (0..points.len()).collect();
    let mut found = Vec::new();
    for k in 0..MAX_PLANES {
        if left.len() < MIN_TABLE_POINTS {
            break;
        }
        let subset: Vec<Point3<f64>> = left.iter().map(|&i| points[i]).collect();
        let seed = opts.seed.wrapping_add(k as u64 * 7919);
        let Some(fit) = ransac_plane(
            &subset,
            opts.table_threshold,
            opts.ransac_iterations,
            seed,
            accept,
        ) else {
            break;
        };
        if fit.inliers.len() < MIN_TABLE_POINTS {
            break;
        }
        let mut taken = vec![false; subset.len()];
        for &i in &fit.inliers {
            taken[i] = true;
        }
        let inliers: Vec<usize> = fit.inliers.iter().map(|&i| left[i]).collect();
        left = left
            .iter()
            .zip(&taken)
            .filter(|(_, t)| !**t)
            .map(|(&i, _)| i)
            .collect();
        found.push(PlaneFit { inliers, ..fit });
    }
    found.sort_by(|a, b| b.inliers.len().cmp(&a.inliers.len()));
    found
}

/// The large planes among `candidates` (see the module docs).
fn large(candidates: Vec<PlaneFit>, total: usize) -> Vec<PlaneFit> {
    let largest = candidates.first().map_or(0, |c| c.inliers.len()) as f64;
    let floor = (MIN_SHARE * total as f64).max(MIN_SHARE_OF_LARGEST * largest);
    candidates
        .into_iter()
        .filter(|c| c.inliers.len() >= MIN_TABLE_POINTS && c.inliers.len() as f64 >= floor)
        .collect()
}

/// The table in the base frame: the large plane within
/// `table_max_tilt_deg` of horizontal nearest z = 0 (measured at its
/// inliers' centroid), normal up.
pub fn fit_table(points: &[Point3<f64>], opts: &PerceptionOptions) -> Result<Plane, SceneError> {
    let cos_tilt = opts.table_max_tilt_deg.to_radians().cos();
    let candidates = plane_candidates(points, opts, |n| n.z.abs() >= cos_tilt);
    let best = large(candidates, points.len())
        .into_iter()
        .min_by(|a, b| a.point.z.abs().total_cmp(&b.point.z.abs()))
        .ok_or_else(|| {
            SceneError::invalid(format!(
                "no table plane: none of {} background points lie on a plane within {}° of horizontal with at least {MIN_TABLE_POINTS} points",
                points.len(),
                opts.table_max_tilt_deg
            ))
        })?;
    let normal = if best.normal.z < 0.0 {
        -best.normal
    } else {
        best.normal
    };
    Ok(Plane {
        point: best.point,
        normal,
    })
}

/// The table in a camera's optical frame (z forward, y down): the large
/// plane nearest the camera among those whose normal, turned towards the
/// camera, points up in the image (y < −0.2: the camera looks down at it).
/// The normal returned points towards the camera.
pub fn table_under_camera(
    points: &[Point3<f64>],
    opts: &PerceptionOptions,
) -> Result<Plane, SceneError> {
    let towards_camera = |p: &Point3<f64>, n: &Unit<Vector3<f64>>| {
        if p.coords.dot(n) > 0.0 {
            -*n
        } else {
            *n
        }
    };
    let candidates = plane_candidates(points, opts, |_| true);
    let best = large(candidates, points.len())
        .into_iter()
        .map(|c| {
            let n = towards_camera(&c.point, &c.normal);
            let distance = -c.point.coords.dot(&n);
            (c.point, n, distance)
        })
        .filter(|(_, n, _)| n.y < -0.2)
        .min_by(|a, b| a.2.total_cmp(&b.2))
        .ok_or_else(|| {
            SceneError::invalid(format!(
                "no table plane under the camera: none of the large planes among {} depth points faces the camera from below (is the camera looking down at a table?); give the camera's pose instead",
                points.len()
            ))
        })?;
    Ok(Plane {
        point: best.0,
        normal: best.1,
    })
}

/// A base frame made from the table under a camera, as the camera's pose
/// in it: z along the table normal (up), origin on the table under the
/// camera, x along the camera's view projected on the table (the robot
/// stands where the camera does and faces what it sees).
pub fn base_from_camera_by_table(table: &Plane) -> Isometry3<f64> {
    let up = table.normal.into_inner();
    let eye = Point3::origin();
    let foot = eye - up * (eye - table.point).dot(&up);
    let view = Vector3::z();
    let ahead = view - up * view.dot(&up);
    let x = if ahead.norm() > 1e-6 {
        ahead.normalize()
    } else {
        // Looking straight down: image up is ahead.
        let image_up = -Vector3::y();
        (image_up - up * image_up.dot(&up)).normalize()
    };
    let y = up.cross(&x);
    let camera_from_base_rotation =
        Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, up]));
    let camera_from_base = Isometry3::from_parts(
        Translation3::from(foot.coords),
        UnitQuaternion::from_rotation_matrix(&camera_from_base_rotation),
    );
    camera_from_base.inverse()
}

/// The pose of a camera that looks down at a table, in a base frame made
/// from that table ([`table_under_camera`], [`base_from_camera_by_table`]),
/// from every 4th depth pixel of its frame.
pub fn camera_pose_from_table(frame: &RgbdFrame) -> Result<Isometry3<f64>, SceneError> {
    let k = &frame.intrinsics;
    let w = frame.depth.width as usize;
    let points: Vec<Point3<f64>> = frame
        .depth
        .data
        .iter()
        .enumerate()
        .filter(|(i, d)| d.is_finite() && (i % w) % 4 == 0 && (i / w) % 4 == 0)
        .map(|(i, &d)| {
            let (u, v) = ((i % w) as f64 + 0.5, (i / w) as f64 + 0.5);
            let z = d as f64;
            Point3::new((u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z)
        })
        .collect();
    let plane = table_under_camera(&points, &PerceptionOptions::default())?;
    Ok(base_from_camera_by_table(&plane))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::rng::Rng;

    /// A floor larger than a table above it: the table is nearest z = 0 and
    /// nearest the camera, not the largest.
    fn floor_and_table(rng: &mut Rng) -> Vec<Point3<f64>> {
        let mut pts = Vec::new();
        for _ in 0..3000 {
            let (x, y) = (rng.range(-1.5, 1.5), rng.range(-1.5, 1.5));
            pts.push(Point3::new(x, y, -0.7 + 0.002 * rng.normal()));
        }
        for _ in 0..1200 {
            let (x, y) = (rng.range(0.2, 0.8), rng.range(-0.4, 0.4));
            pts.push(Point3::new(x, y, 0.002 * rng.normal()));
        }
        pts
    }

    #[test]
    fn the_table_is_the_large_plane_nearest_base_z_zero_not_the_largest() {
        let mut rng = Rng::new(4);
        let pts = floor_and_table(&mut rng);
        let table = fit_table(&pts, &PerceptionOptions::default()).unwrap();
        assert!(table.point.z.abs() < 0.005, "{:?}", table.point);
        assert!(table.normal.z > 0.99);
    }

    #[test]
    fn the_table_under_a_camera_is_the_nearest_plane_facing_it() {
        let mut rng = Rng::new(5);
        // Camera 1 m above the table, looking down at 45°: base → camera.
        let eye = Point3::new(-0.2, 0.0, 1.0);
        let forward = Vector3::new(1.0, 0.0, -1.0).normalize();
        let down = Vector3::new(-1.0, 0.0, -1.0).normalize();
        let right = down.cross(&forward);
        let to_camera = |p: &Point3<f64>| {
            let d = p - eye;
            Point3::new(d.dot(&right), d.dot(&down), d.dot(&forward))
        };
        let pts: Vec<Point3<f64>> = floor_and_table(&mut rng).iter().map(to_camera).collect();
        let table = table_under_camera(&pts, &PerceptionOptions::default()).unwrap();
        let distance = -table.point.coords.dot(&table.normal);
        assert!((distance - 1.0).abs() < 0.01, "{distance}");
        assert!(table.normal.y < -0.5, "{:?}", table.normal);
        // The made base frame: camera 1 m above the table, looking ahead (+x).
        let base_from_camera = base_from_camera_by_table(&table);
        let eye_in_base = base_from_camera.translation.vector;
        assert!(
            eye_in_base.x.abs() < 1e-9 && eye_in_base.y.abs() < 1e-9,
            "{eye_in_base:?}"
        );
        assert!((eye_in_base.z - 1.0).abs() < 0.01, "{eye_in_base:?}");
        let view = base_from_camera.rotation * Vector3::z();
        assert!(
            view.x > 0.6 && view.z < -0.6 && view.y.abs() < 0.02,
            "{view:?}"
        );
    }

    #[test]
    fn no_plane_facing_the_camera_is_a_clear_error() {
        let mut rng = Rng::new(6);
        // A wall straight ahead, its normal along −z: not under the camera.
        let pts: Vec<Point3<f64>> = (0..2000)
            .map(|_| Point3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), 1.0))
            .collect();
        let e = table_under_camera(&pts, &PerceptionOptions::default()).unwrap_err();
        assert!(
            e.to_string().contains("no table plane under the camera"),
            "{e}"
        );
    }
}
