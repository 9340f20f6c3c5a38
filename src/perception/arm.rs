//! Robot-arm filtering: render the arm's collision capsules into a camera
//! and drop the pixels they cover from masks and clouds.
//!
//! The capsule list comes from a robot model ([`ArmModel`], implemented by
//! the robot module above the scene) when available, or from the Panda link frames recorded on /tf with the
//! franka_description capsule table (REFERENCE §2), see
//! [`panda_capsules_from_frames`].

use crate::sensor::camera::PinholeCamera;
use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};

/// A capsule in the base frame: segment end points and radius (m).
pub type Capsule = (Point3<f64>, Point3<f64>, f64);

/// What arm masking needs from a robot model: its joint names (the order
/// of a configuration), the TCP pose and the collision capsules at a
/// configuration, all in the base frame. The robot implements it; the scene
/// only calls it, so the arrow points from robot down to scene.
pub trait ArmModel: std::fmt::Debug + Send + Sync {
    fn joint_names(&self) -> &[String];
    fn tcp(&self, q: &[f64]) -> Isometry3<f64>;
    fn capsules(&self, q: &[f64]) -> Vec<Capsule>;
}

/// A pixel whose measured point lies within this distance (m) in front of
/// the capsule surface still counts as arm (depth noise).
pub const ARM_DEPTH_MARGIN: f64 = 0.02;

/// Distance along the unit ray `dir` from `origin` to the capsule surface,
/// if the ray hits it (Quilez's capsule intersection).
pub fn ray_capsule(origin: &Point3<f64>, dir: &Vector3<f64>, cap: &Capsule) -> Option<f64> {
    let (a, b, r) = cap;
    let ba = b - a;
    let oa = origin - a;
    let baba = ba.dot(&ba);
    let bard = ba.dot(dir);
    let baoa = ba.dot(&oa);
    let rdoa = dir.dot(&oa);
    let oaoa = oa.dot(&oa);
    let qa = baba - bard * bard;
    let qb = baba * rdoa - baoa * bard;
    let qc = baba * oaoa - baoa * baoa - r * r * baba;
    if qa.abs() > 1e-12 {
        let h = qb * qb - qa * qc;
        if h >= 0.0 {
            let t = (-qb - h.sqrt()) / qa;
            let y = baoa + t * bard;
            if y > 0.0 && y < baba && t > 0.0 {
                return Some(t);
            }
        }
    }
    // End caps: spheres at a and b.
    let mut best: Option<f64> = None;
    for c in [a, b] {
        let oc = origin - c;
        let bq = oc.dot(dir);
        let cq = oc.dot(&oc) - r * r;
        let h = bq * bq - cq;
        if h >= 0.0 {
            let t = -bq - h.sqrt();
            if t > 0.0 && best.is_none_or(|b| t < b) {
                best = Some(t);
            }
        }
    }
    best
}

/// Per-pixel arm mask for one camera: true where a capsule is the first
/// surface (measured depth at or behind the capsule, or no depth).
pub fn render_arm_mask(
    camera: &PinholeCamera,
    capsules: &[Capsule],
    depth: Option<&[f32]>,
) -> Vec<bool> {
    let (w, h) = (camera.width as usize, camera.height as usize);
    let mut mask = vec![false; w * h];
    let origin = Point3::from(camera.base_from_camera.translation.vector);
    for cap in capsules {
        let Some((x0, y0, x1, y1)) = pixel_bounds(camera, cap) else {
            continue;
        };
        for y in y0..y1 {
            for x in x0..x1 {
                let ray_cam = Vector3::new(
                    (x as f64 + 0.5 - camera.cx) / camera.fx,
                    (y as f64 + 0.5 - camera.cy) / camera.fy,
                    1.0,
                );
                let dir = (camera.base_from_camera.rotation * ray_cam).normalize();
                let Some(t) = ray_capsule(&origin, &dir, cap) else {
                    continue;
                };
                let i = y * w + x;
                let measured = depth.and_then(|d| d.get(i)).copied().unwrap_or(f32::NAN);
                let arm_first = if measured.is_finite() && measured > 0.0 {
                    // depth is along the optical axis; t along the ray.
                    let along_ray = measured as f64 * ray_cam.norm();
                    along_ray >= t - ARM_DEPTH_MARGIN
                } else {
                    true
                };
                if arm_first {
                    mask[i] = true;
                }
            }
        }
    }
    mask
}

/// Conservative pixel box of a capsule: the boxes of its two end spheres
/// (each projects inside a circle of radius f·r/(z − r) around its
/// center); none when the whole capsule lies behind the camera (no ray
/// reaches it), the whole image when a sphere reaches the camera plane.
fn pixel_bounds(camera: &PinholeCamera, cap: &Capsule) -> Option<(usize, usize, usize, usize)> {
    let (a, b, r) = cap;
    let (w, h) = (camera.width as f64, camera.height as f64);
    let ends = [a, b].map(|c| camera.base_from_camera.inverse_transform_point(c));
    if ends.iter().all(|pc| pc.z + r < 0.0) {
        return None;
    }
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for pc in ends {
        if pc.z - r < 0.01 {
            return Some((0, 0, w as usize, h as usize));
        }
        let (u, v) = (
            camera.fx * pc.x / pc.z + camera.cx,
            camera.fy * pc.y / pc.z + camera.cy,
        );
        let rad = camera.fx.max(camera.fy) * r / (pc.z - r) + 2.0;
        x0 = x0.min(u - rad);
        y0 = y0.min(v - rad);
        x1 = x1.max(u + rad);
        y1 = y1.max(v + rad);
    }
    let clamp = |v: f64, m: f64| v.floor().clamp(0.0, m) as usize;
    let (x0, y0, x1, y1) = (
        clamp(x0, w),
        clamp(y0, h),
        clamp(x1 + 1.0, w),
        clamp(y1 + 1.0, h),
    );
    (x0 < x1 && y0 < y1).then_some((x0, y0, x1, y1))
}

/// Panda collision capsules (franka_description table, REFERENCE §2):
/// link name, center, axis (0 = x, 1 = y, 2 = z), radius, length between
/// the sphere centers, in the link frame.
const PANDA_CAPSULES: &[(&str, [f64; 3], usize, f64, f64)] = &[
    ("panda_link0", [-0.075, 0.0, 0.06], 0, 0.06, 0.03),
    ("panda_link1", [0.0, 0.0, -0.1915], 2, 0.06, 0.283),
    ("panda_link2", [0.0, 0.0, 0.0], 2, 0.06, 0.12),
    ("panda_link3", [0.0, 0.0, -0.145], 2, 0.06, 0.15),
    ("panda_link4", [0.0, 0.0, 0.0], 2, 0.06, 0.12),
    ("panda_link5", [0.0, 0.0, -0.26], 2, 0.06, 0.10),
    ("panda_link5", [0.0, 0.08, -0.13], 2, 0.025, 0.14),
    ("panda_link6", [0.0, 0.0, -0.03], 2, 0.05, 0.08),
    ("panda_link7", [0.0, 0.0, 0.01], 2, 0.04, 0.14),
    ("panda_link7", [0.06, 0.0, 0.082], 0, 0.03, 0.01),
    ("panda_hand", [0.0, 0.0, 0.04], 1, 0.04, 0.1),
    ("panda_hand", [0.0, 0.0, 0.10], 1, 0.02, 0.1),
];

/// Panda link names the capsule table uses.
pub const PANDA_LINKS: &[&str] = &[
    "panda_link0",
    "panda_link1",
    "panda_link2",
    "panda_link3",
    "panda_link4",
    "panda_link5",
    "panda_link6",
    "panda_link7",
    "panda_hand",
];

/// Capsules of the links whose base-frame pose `base_from_link` knows.
pub fn panda_capsules_from_frames(
    base_from_link: impl Fn(&str) -> Option<Isometry3<f64>>,
) -> Vec<Capsule> {
    let mut out = Vec::new();
    for &(link, center, axis, radius, length) in PANDA_CAPSULES {
        let Some(mut pose) = base_from_link(link) else {
            continue;
        };
        if link == "panda_link7" {
            pose *=
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_4);
        }
        let c = Vector3::from(center);
        let mut u = Vector3::zeros();
        u[axis] = length / 2.0;
        out.push((
            pose * Point3::from(c - u),
            pose * Point3::from(c + u),
            radius,
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Translation3;

    #[test]
    fn capsule_hit_distance() {
        let cap = (Point3::new(-1.0, 0.0, 5.0), Point3::new(1.0, 0.0, 5.0), 0.5);
        let t = ray_capsule(&Point3::origin(), &Vector3::z(), &cap).unwrap();
        assert!((t - 4.5).abs() < 1e-9);
        assert!(ray_capsule(&Point3::origin(), &Vector3::x(), &cap).is_none());
        let t = ray_capsule(&Point3::new(1.0, 0.0, 0.0), &Vector3::z(), &cap).unwrap();
        assert!((t - 4.5).abs() < 1e-9, "cap sphere {t}");
    }

    /// A 40 × 30 px camera at the origin looking along +z.
    fn small_camera() -> PinholeCamera {
        PinholeCamera {
            name: "c".into(),
            width: 40,
            height: 30,
            fx: 40.0,
            fy: 40.0,
            cx: 20.0,
            cy: 15.0,
            base_from_camera: Isometry3::from_parts(Translation3::identity(), Default::default()),
        }
    }

    #[test]
    fn mask_respects_objects_in_front() {
        let camera = small_camera();
        let cap = (
            Point3::new(-0.2, 0.0, 1.0),
            Point3::new(0.2, 0.0, 1.0),
            0.05,
        );
        let far = vec![2.0f32; 40 * 30];
        let m = render_arm_mask(&camera, &[cap], Some(&far));
        assert!(m[15 * 40 + 20] && !m[0]);
        let near = vec![0.5f32; 40 * 30];
        let m = render_arm_mask(&camera, &[cap], Some(&near));
        assert!(
            m.iter().all(|&b| !b),
            "an object in front of the arm is kept"
        );
    }

    #[test]
    fn a_capsule_behind_the_camera_is_not_searched_but_one_through_its_plane_is() {
        let camera = small_camera();
        let behind = (
            Point3::new(-0.2, 0.0, -1.0),
            Point3::new(0.2, 0.0, -0.5),
            0.05,
        );
        assert_eq!(pixel_bounds(&camera, &behind), None);
        assert!(render_arm_mask(&camera, &[behind], None)
            .iter()
            .all(|&b| !b));
        // From behind the camera to 1 m in front of it: seen.
        let through = (
            Point3::new(0.0, 0.0, -0.5),
            Point3::new(0.0, 0.0, 1.0),
            0.05,
        );
        assert_eq!(pixel_bounds(&camera, &through), Some((0, 0, 40, 30)));
        assert!(render_arm_mask(&camera, &[through], None)[15 * 40 + 20]);
    }
}
