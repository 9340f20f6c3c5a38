//! The robot: a model loaded from URDF (kinematic chain, limits, collision
//! geometry, allowed pairs), forward kinematics and Jacobians, inverse
//! kinematics, and collision checking.
//!
//! The Franka Panda ships embedded ([`Robot::panda`], from `robots/`), so the
//! binary works from any folder; [`Robot::from_urdf_file`] loads any serial
//! robot. Sidecars next to the URDF are picked up by name: `<stem>.srdf` (or
//! `<robot name>.srdf`) for the allowed collision pairs and
//! `<stem>.limits.yaml` (or `<robot name>.limits.yaml`) for acceleration and
//! jerk limits (see [`limits`]).

mod arm_model;
mod chain;
mod collada;
pub mod collision;
mod error;
pub mod geometry;
mod ik;
pub mod judge;
pub mod kinematics;
pub mod limits;
mod link_geometry;
pub mod mesh;
mod model;
pub mod panda_ik;
pub mod rng;
mod srdf;

pub use arm_model::panda_sensor_options;
pub use chain::{ChainJoint, JointKind, MAX_JOINTS};
pub use error::{IkError, IkFailure, RobotError};
pub use ik::IkOptions;
pub use judge::{Judge, MeshFit, MeshGeometry};
pub use kinematics::{pose_error, Frames};
pub use limits::JointLimits;
pub use model::{Link, ModelSources, Robot};

use nalgebra::Point3;
use std::path::Path;

const PANDA_URDF: &str = include_str!("../../robots/panda.urdf");
const PANDA_MBM_URDF: &str = include_str!("../../robots/panda_mbm.urdf");
const PANDA_SRDF: &str = include_str!("../../robots/panda.srdf");
const PANDA_LIMITS: &str = include_str!("../../robots/panda.limits.yaml");

/// Finger opening (each finger, metres) of the embedded Panda models: fully open.
pub const PANDA_FINGER_OPENING: f64 = 0.04;

impl Robot {
    /// The embedded Franka Panda with the current Franka limits.
    pub fn panda() -> Robot {
        Self::embedded_panda(PANDA_URDF, "robots/panda.urdf")
    }

    /// The embedded Panda with the older, wider limits the MotionBenchMaker
    /// problems assume (REFERENCE §2).
    pub fn panda_mbm() -> Robot {
        Self::embedded_panda(PANDA_MBM_URDF, "robots/panda_mbm.urdf")
    }

    fn embedded_panda(urdf: &str, name: &str) -> Robot {
        let mut robot = Robot::from_sources(&ModelSources {
            urdf,
            urdf_name: name,
            base_dir: None,
            srdf: Some((PANDA_SRDF, "robots/panda.srdf")),
            limits: Some((PANDA_LIMITS, "robots/panda.limits.yaml")),
        })
        // The embedded files are fixed and covered by tests.
        .expect("embedded Panda model is valid");
        robot
            .set_passive_joint("panda_finger_joint1", PANDA_FINGER_OPENING)
            .expect("embedded Panda has finger joints");
        robot
    }

    /// Loads a URDF file and its sidecars (see the module docs).
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Robot, RobotError> {
        let path = path.as_ref();
        let read = |p: &Path| {
            std::fs::read_to_string(p).map_err(|source| RobotError::Read {
                path: p.to_path_buf(),
                source,
            })
        };
        let urdf = read(path)?;
        let dir = path
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        let robot_name = robot_name(&urdf);
        let sidecar = |ext: &str| -> Result<Option<(String, String)>, RobotError> {
            for base in [Some(stem.clone()), robot_name.clone()]
                .into_iter()
                .flatten()
            {
                let p = dir.join(format!("{base}.{ext}"));
                if p.is_file() {
                    return Ok(Some((read(&p)?, p.display().to_string())));
                }
            }
            Ok(None)
        };
        let srdf = sidecar("srdf")?;
        let limits = sidecar("limits.yaml")?;
        let name = path.display().to_string();
        Robot::from_sources(&ModelSources {
            urdf: &urdf,
            urdf_name: &name,
            base_dir: Some(dir),
            srdf: srdf.as_ref().map(|(t, n)| (t.as_str(), n.as_str())),
            limits: limits.as_ref().map(|(t, n)| (t.as_str(), n.as_str())),
        })
    }

    /// The robot's name (URDF `<robot name>`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Names of the arm joints, in chain order (the order of every `q`).
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// Limits of the arm joints, in chain order.
    pub fn limits(&self) -> &[JointLimits] {
        &self.limits
    }

    /// A configuration drawn uniformly within the joint limits, one draw
    /// of `rng` per joint in chain order.
    pub fn random_configuration(&self, rng: &mut rng::Rng) -> Vec<f64> {
        self.limits
            .iter()
            .map(|l| rng.range(l.lower, l.upper))
            .collect()
    }

    /// The root and TCP link names.
    pub fn base_and_tip(&self) -> (&str, &str) {
        (&self.base_link, &self.tip_link)
    }

    /// Links and their mounts.
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// Whether the analytic Panda IK is used for this model.
    pub fn has_analytic_ik(&self) -> bool {
        *self
            .analytic_panda
            .get_or_init(|| panda_ik::matches_panda(self))
    }

    /// The sphere model used by the fast checker.
    pub fn sphere_model(&self) -> &collision::RobotSpheres {
        &self.spheres
    }

    /// Whether `q` has one entry per arm joint, all within limits (tolerance
    /// `tol`); otherwise a message naming the first offending joint.
    pub fn check_configuration(&self, q: &[f64], tol: f64) -> Result<(), String> {
        if q.len() != self.dof() {
            return Err(format!(
                "expected {} joint values ({}), got {}",
                self.dof(),
                self.joint_names.join(", "),
                q.len()
            ));
        }
        for ((name, l), v) in self.joint_names.iter().zip(&self.limits).zip(q) {
            if !v.is_finite() || !l.contains(*v, tol) {
                return Err(format!(
                    "{name} = {v} rad is outside its limits [{}, {}]",
                    l.lower, l.upper
                ));
            }
        }
        Ok(())
    }

    /// World-frame capsules (segment end points, radius) of every link shape
    /// at `q`. Spheres are zero-length capsules; boxes, cylinders and hulls
    /// are given as the capsule along their longest axis that contains them.
    pub fn collision_capsules(&self, q: &[f64]) -> Vec<(Point3<f64>, Point3<f64>, f64)> {
        let mut frames = Frames::default();
        self.fk_frames_into(q, &mut frames);
        let mut out = Vec::new();
        for link in &self.links {
            let to_world = frames.as_slice()[link.frame] * link.offset;
            for s in &link.shapes {
                let pose = to_world * s.pose;
                if let Some((a, b, r)) = enclosing_capsule(&s.shape) {
                    out.push((pose * a, pose * b, r));
                }
            }
        }
        out
    }
}

/// A capsule (in the shape's frame) containing `shape`.
fn enclosing_capsule(shape: &geometry::Shape) -> Option<(Point3<f64>, Point3<f64>, f64)> {
    use geometry::Shape;
    let o = Point3::origin();
    Some(match shape {
        Shape::Sphere { radius } => (o, o, *radius),
        Shape::Capsule { a, b, radius } => (*a, *b, *radius),
        Shape::Cylinder {
            radius,
            half_height,
        } => (
            Point3::new(0.0, 0.0, -half_height),
            Point3::new(0.0, 0.0, *half_height),
            *radius * std::f64::consts::SQRT_2,
        ),
        Shape::Box { half_extents: h } => {
            let axis = h.imax();
            let mut a = Point3::origin();
            let mut b = Point3::origin();
            a[axis] = -h[axis];
            b[axis] = h[axis];
            let mut rest = *h;
            rest[axis] = 0.0;
            (a, b, rest.norm())
        }
        Shape::Hull { points } => {
            let c = points
                .iter()
                .fold(nalgebra::Vector3::zeros(), |acc, p| acc + p.coords)
                / points.len().max(1) as f64;
            let r = points
                .iter()
                .map(|p| (p.coords - c).norm())
                .fold(0.0, f64::max);
            (Point3::from(c), Point3::from(c), r)
        }
    })
}

/// The `name` attribute of the first `<robot` element, for sidecar lookup.
fn robot_name(urdf: &str) -> Option<String> {
    let start = urdf.find("<robot")?;
    let element = &urdf[start..start + urdf[start..].find('>')?];
    let i = element.find("name")?;
    let rest = element[i + 4..]
        .trim_start()
        .strip_prefix('=')?
        .trim_start();
    let quote = rest.chars().next()?;
    let body = &rest[1..];
    Some(body[..body.find(quote)?].to_string())
}
