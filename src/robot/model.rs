//! The robot model built from a URDF: a serial chain from the root link to
//! the TCP link, the limits of its joints, every link's collision geometry
//! mounted on a chain frame, and the allowed-collision pairs.
//!
//! Frames: frame 0 is the root link; frame k is the child link of the k-th
//! movable joint on the root→TCP path. Fixed joints fold into the next
//! joint's origin. Links off the chain (fingers) ride on the chain frame of
//! their nearest chain ancestor; movable joints off the chain are *passive*:
//! held at a set value ([`Robot::set_passive_joint`]), with `<mimic>` honoured.

use super::chain::{motion, ChainJoint, JointKind, JointRt, MAX_JOINTS};
use super::error::RobotError;
use super::geometry::{pose, PlacedShape};
use super::limits::{JointLimits, LimitSidecar};
use super::link_geometry::link_shapes;
use super::mesh::MeshGeometry;
use nalgebra::{Isometry3, Unit, Vector3};
use std::path::Path;
use std::sync::OnceLock;

/// A link with collision geometry, mounted on a chain frame.
#[derive(Clone, Debug)]
pub struct Link {
    pub name: String,
    /// Chain frame index the link rides on (0 = root, fixed).
    pub frame: usize,
    /// The link frame in the chain frame.
    pub offset: Isometry3<f64>,
    /// Collision shapes in the link frame.
    pub shapes: Vec<PlacedShape>,
    /// What the mesh judge checks: the collision meshes as triangles (their
    /// hulls are among `shapes`) and the link's other collision elements.
    pub judged: MeshGeometry,
}

/// Any URDF joint, kept to recompute link mounts when a passive joint moves.
#[derive(Clone, Debug)]
struct TreeJoint {
    name: String,
    parent: usize,
    child: usize,
    origin: Isometry3<f64>,
    /// None for fixed joints.
    moving: Option<(JointKind, Unit<Vector3<f64>>)>,
    /// Index into the chain's movable joints, if on the chain.
    chain_index: Option<usize>,
    limits: (f64, f64),
    mimic: Option<(String, f64, f64)>,
}

/// A robot: kinematic chain, limits, collision geometry, allowed pairs.
#[derive(Clone, Debug)]
pub struct Robot {
    pub(crate) name: String,
    pub(crate) base_link: String,
    pub(crate) tip_link: String,
    pub(crate) joint_names: Vec<String>,
    pub(crate) joints: Vec<ChainJoint>,
    pub(crate) limits: Vec<JointLimits>,
    pub(crate) tip_offset: Isometry3<f64>,
    pub(crate) links: Vec<Link>,
    /// `allowed[i * links.len() + j]`: the pair is never checked.
    pub(crate) allowed: Vec<bool>,
    tree: Vec<TreeJoint>,
    pub(crate) tree_links: Vec<(String, Vec<PlacedShape>)>,
    /// Per tree link, as `tree_links`: its collision meshes.
    pub(crate) tree_meshes: Vec<MeshGeometry>,
    /// Which geometry the exact check uses.
    pub(crate) judge: super::mesh::Judge,
    passive: Vec<(String, f64)>,
    pub(crate) spheres: super::collision::RobotSpheres,
    /// Whether the analytic Panda IK applies: decided by the IK on first use.
    pub(crate) analytic_panda: OnceLock<bool>,
    /// The chain joints in matrix form for the fast checker.
    pub(crate) joint_rt: Vec<JointRt>,
}

/// Text inputs of a model, with names for error messages.
pub struct ModelSources<'a> {
    pub urdf: &'a str,
    pub urdf_name: &'a str,
    /// Folder for relative mesh paths.
    pub base_dir: Option<&'a Path>,
    pub srdf: Option<(&'a str, &'a str)>,
    pub limits: Option<(&'a str, &'a str)>,
}

impl Robot {
    /// Builds a robot from URDF text and optional SRDF and limits sidecar.
    pub fn from_sources(src: &ModelSources) -> Result<Robot, RobotError> {
        let file = src.urdf_name.to_string();
        let model_err = |message: String| RobotError::Model {
            file: file.clone(),
            message,
        };
        let urdf = urdf_rs::read_from_string(src.urdf).map_err(|e| RobotError::Urdf {
            file: file.clone(),
            message: e.to_string(),
        })?;
        let sidecar = match src.limits {
            Some((text, name)) => LimitSidecar::parse(text, name)?,
            None => LimitSidecar::default(),
        };
        let link_index = |name: &str| urdf.links.iter().position(|l| l.name == name);
        let mut tree_links = Vec::with_capacity(urdf.links.len());
        let mut tree_meshes = Vec::with_capacity(urdf.links.len());
        for link in &urdf.links {
            let (shapes, meshes) = link_shapes(link, &file, src.base_dir)?;
            tree_links.push((link.name.clone(), shapes));
            tree_meshes.push(meshes);
        }
        let judge = super::mesh::Judge::default_for(&tree_meshes);
        let mut parent_joint: Vec<Option<usize>> = vec![None; urdf.links.len()];
        let mut tree = Vec::with_capacity(urdf.joints.len());
        for (ji, j) in urdf.joints.iter().enumerate() {
            let parent = link_index(&j.parent.link).ok_or_else(|| {
                model_err(format!(
                    "joint {}: parent link `{}` is not defined",
                    j.name, j.parent.link
                ))
            })?;
            let child = link_index(&j.child.link).ok_or_else(|| {
                model_err(format!(
                    "joint {}: child link `{}` is not defined",
                    j.name, j.child.link
                ))
            })?;
            if parent_joint[child].replace(ji).is_some() {
                return Err(model_err(format!(
                    "link `{}` has two parent joints",
                    j.child.link
                )));
            }
            let moving = match j.joint_type {
                urdf_rs::JointType::Fixed => None,
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                    Some((JointKind::Revolute, unit_axis(&j.axis.xyz.0, &j.name, &file)?))
                }
                urdf_rs::JointType::Prismatic => {
                    Some((JointKind::Prismatic, unit_axis(&j.axis.xyz.0, &j.name, &file)?))
                }
                ref other => {
                    return Err(model_err(format!(
                        "joint {}: type {other:?} is not supported (fixed, revolute, continuous, prismatic)",
                        j.name
                    )))
                }
            };
            let limits = if matches!(j.joint_type, urdf_rs::JointType::Continuous) {
                (-std::f64::consts::PI, std::f64::consts::PI)
            } else {
                (j.limit.lower, j.limit.upper)
            };
            if moving.is_some() && !(limits.0 <= limits.1) {
                return Err(model_err(format!(
                    "joint {}: lower limit {} exceeds upper limit {}",
                    j.name, limits.0, limits.1
                )));
            }
            tree.push(TreeJoint {
                name: j.name.clone(),
                parent,
                child,
                origin: pose(&j.origin),
                moving,
                chain_index: None,
                limits,
                mimic: j.mimic.as_ref().map(|m| {
                    (
                        m.joint.clone(),
                        m.multiplier.unwrap_or(1.0),
                        m.offset.unwrap_or(0.0),
                    )
                }),
            });
        }
        let roots: Vec<usize> = (0..urdf.links.len())
            .filter(|&l| parent_joint[l].is_none())
            .collect();
        let root = match roots.as_slice() {
            [r] => *r,
            [] => {
                return Err(model_err(
                    "no root link (the joints form a cycle or there are no links)".into(),
                ))
            }
            many => {
                return Err(model_err(format!(
                    "{} root links ({}); a robot has one",
                    many.len(),
                    many.iter()
                        .map(|&l| urdf.links[l].name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )))
            }
        };
        let depth = |mut l: usize| {
            let (mut movable, mut steps) = (0usize, 0usize);
            while let Some(j) = parent_joint[l] {
                movable += tree[j].moving.is_some() as usize;
                l = tree[j].parent;
                steps += 1;
                if steps > tree.len() {
                    return None;
                }
            }
            Some(movable)
        };
        let tip = match urdf.links.iter().position(|l| l.name.ends_with("tcp")) {
            Some(t) => t,
            None => {
                let mut best = (0usize, root);
                for l in 0..urdf.links.len() {
                    let d = depth(l).ok_or_else(|| model_err("the joints form a cycle".into()))?;
                    if d > best.0 {
                        best = (d, l);
                    }
                }
                best.1
            }
        };
        let mut chain = Vec::new();
        let mut l = tip;
        while let Some(j) = parent_joint[l] {
            chain.push(j);
            l = tree[j].parent;
        }
        chain.reverse();
        let mut joint_names = Vec::new();
        let mut limits = Vec::new();
        for &j in &chain {
            if tree[j].moving.is_some() {
                if tree[j].mimic.is_some() {
                    return Err(model_err(format!(
                        "joint {}: a mimic joint on the arm chain is not supported",
                        tree[j].name
                    )));
                }
                tree[j].chain_index = Some(joint_names.len());
                joint_names.push(tree[j].name.clone());
                let uj = &urdf.joints[j];
                let velocity = uj.limit.velocity;
                if !(velocity.is_finite() && velocity > 0.0) {
                    return Err(model_err(format!(
                        "joint {}: the velocity limit must be positive, got {velocity}",
                        uj.name
                    )));
                }
                let (lower, upper) = tree[j].limits;
                limits.push(sidecar.complete(
                    &uj.name,
                    lower,
                    upper,
                    velocity,
                    uj.limit.acceleration,
                    uj.limit.jerk,
                ));
            }
        }
        if joint_names.is_empty() {
            return Err(model_err(if root == tip {
                "no movable (revolute, continuous or prismatic) joint".to_string()
            } else {
                format!(
                    "no movable joint between `{}` and `{}`",
                    urdf.links[root].name, urdf.links[tip].name
                )
            }));
        }
        if joint_names.len() > MAX_JOINTS {
            return Err(model_err(format!(
                "{} movable joints on the chain; copac supports up to {MAX_JOINTS}",
                joint_names.len()
            )));
        }
        for name in sidecar.names() {
            if !urdf.joints.iter().any(|j| j.name == name) {
                return Err(RobotError::Sidecar {
                    file: src.limits.map(|l| l.1).unwrap_or("limits").to_string(),
                    message: format!("joint `{name}` is not in {file}"),
                });
            }
        }
        let passive = tree
            .iter()
            .filter(|t| t.moving.is_some() && t.chain_index.is_none() && t.mimic.is_none())
            .map(|t| (t.name.clone(), 0.0f64.clamp(t.limits.0, t.limits.1)))
            .collect();
        let mut robot = Robot {
            name: urdf.name.clone(),
            base_link: urdf.links[root].name.clone(),
            tip_link: urdf.links[tip].name.clone(),
            joint_names,
            joints: Vec::new(),
            limits,
            tip_offset: Isometry3::identity(),
            links: Vec::new(),
            allowed: Vec::new(),
            tree,
            tree_links,
            tree_meshes,
            judge,
            passive,
            spheres: Default::default(),
            analytic_panda: OnceLock::new(),
            joint_rt: Vec::new(),
        };
        robot.rebuild(root, &parent_joint, tip).map_err(model_err)?;
        let pairs = match src.srdf {
            Some((text, name)) => {
                let pairs = super::srdf::parse_disabled_pairs(text, name)?;
                for (a, b) in &pairs {
                    for n in [a, b] {
                        if !robot.tree_links.iter().any(|(l, _)| l == n) {
                            return Err(RobotError::Sidecar {
                                file: name.to_string(),
                                message: format!("link `{n}` is not in {file}"),
                            });
                        }
                    }
                }
                pairs
            }
            None => Vec::new(),
        };
        robot.set_allowed(&pairs);
        Ok(robot)
    }

    /// Recomputes the chain joints and link mounts from the tree and the
    /// passive joint values.
    fn rebuild(
        &mut self,
        root: usize,
        parent_joint: &[Option<usize>],
        tip: usize,
    ) -> Result<(), String> {
        let n_links = self.tree_links.len();
        let mut mount: Vec<Option<(usize, Isometry3<f64>)>> = vec![None; n_links];
        mount[root] = Some((0, Isometry3::identity()));
        let mut joints: Vec<Option<ChainJoint>> = vec![None; self.joint_names.len()];
        // Joints sorted so a parent is mounted before its children.
        let mut pending: Vec<usize> = (0..self.tree.len()).collect();
        while !pending.is_empty() {
            let before = pending.len();
            let mut rest = Vec::new();
            for j in pending {
                let t = &self.tree[j];
                let Some((frame, offset)) = mount[t.parent] else {
                    rest.push(j);
                    continue;
                };
                let placed = offset * t.origin;
                mount[t.child] = Some(match (t.chain_index, t.moving) {
                    (Some(k), Some((kind, axis))) => {
                        joints[k] = Some(ChainJoint {
                            name: t.name.clone(),
                            origin: placed,
                            axis,
                            kind,
                        });
                        (k + 1, Isometry3::identity())
                    }
                    (_, Some((kind, axis))) => {
                        (frame, placed * motion(kind, &axis, self.passive_value(t)))
                    }
                    (_, None) => (frame, placed),
                });
            }
            if rest.len() == before {
                return Err("some links are not connected to the root".into());
            }
            pending = rest;
        }
        self.joints = joints
            .into_iter()
            .collect::<Option<Vec<_>>>()
            .ok_or("a chain joint was not reached")?;
        self.joint_rt = self.joints.iter().map(JointRt::new).collect();
        let (tip_frame, tip_offset) = mount[tip].ok_or("the TCP link is not connected")?;
        if tip_frame != self.joints.len() {
            return Err("internal: the TCP link is not at the end of the chain".into());
        }
        self.tip_offset = tip_offset;
        let _ = parent_joint;
        self.links = self
            .tree_links
            .iter()
            .zip(&self.tree_meshes)
            .zip(&mount)
            .map(|(((name, shapes), meshes), m)| {
                let (frame, offset) = m.unwrap_or((0, Isometry3::identity()));
                Link {
                    name: name.clone(),
                    frame,
                    offset,
                    shapes: shapes.clone(),
                    judged: meshes.clone(),
                }
            })
            .collect();
        self.spheres = super::collision::RobotSpheres::build(&self.links);
        Ok(())
    }

    fn passive_value(&self, joint: &TreeJoint) -> f64 {
        let own = |name: &str| {
            self.passive
                .iter()
                .find(|(n, _)| n == name)
                .map(|(_, v)| *v)
        };
        match &joint.mimic {
            Some((master, multiplier, offset)) => (multiplier * own(master).unwrap_or(0.0)
                + offset)
                .clamp(joint.limits.0, joint.limits.1),
            None => own(&joint.name).unwrap_or(0.0),
        }
    }

    fn set_allowed(&mut self, pairs: &[(String, String)]) {
        let n = self.links.len();
        let mut allowed = vec![false; n * n];
        for i in 0..n {
            for j in 0..n {
                // Links on one frame never move relative to each other.
                allowed[i * n + j] = i == j || self.links[i].frame == self.links[j].frame;
            }
        }
        // Links joined by a joint touch at it by design (MoveIt's "Adjacent").
        for t in &self.tree {
            allowed[t.parent * n + t.child] = true;
            allowed[t.child * n + t.parent] = true;
        }
        for (a, b) in pairs {
            let ia = self.links.iter().position(|l| &l.name == a);
            let ib = self.links.iter().position(|l| &l.name == b);
            if let (Some(ia), Some(ib)) = (ia, ib) {
                allowed[ia * n + ib] = true;
                allowed[ib * n + ia] = true;
            }
        }
        self.allowed = allowed;
        self.spheres.set_pairs(&self.links, &self.allowed);
    }

    /// Sets a passive joint (one off the arm chain, e.g. a finger), clamped
    /// to its limits; mimic joints follow. Errors if there is no such joint.
    pub fn set_passive_joint(&mut self, name: &str, value: f64) -> Result<(), String> {
        let joint = self
            .tree
            .iter()
            .find(|t| {
                t.name == name && t.chain_index.is_none() && t.moving.is_some() && t.mimic.is_none()
            })
            .ok_or_else(|| {
                format!(
                    "`{name}` is not a passive (non-arm, non-mimic) joint of {}",
                    self.name
                )
            })?;
        let value = value.clamp(joint.limits.0, joint.limits.1);
        if let Some(entry) = self.passive.iter_mut().find(|(n, _)| n == name) {
            entry.1 = value;
        }
        let root = self
            .tree_links
            .iter()
            .position(|(n, _)| *n == self.base_link)
            .ok_or("no root")?;
        let tip = self
            .tree_links
            .iter()
            .position(|(n, _)| *n == self.tip_link)
            .ok_or("no tip")?;
        let mut parent_joint = vec![None; self.tree_links.len()];
        for (j, t) in self.tree.iter().enumerate() {
            parent_joint[t.child] = Some(j);
        }
        let allowed_names: Vec<(String, String)> = self.allowed_pairs();
        self.rebuild(root, &parent_joint, tip)?;
        self.set_allowed(&allowed_names);
        Ok(())
    }

    /// The allowed pairs by link name (both orders are equivalent).
    pub fn allowed_pairs(&self) -> Vec<(String, String)> {
        let n = self.links.len();
        let mut out = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                if self.allowed[i * n + j] {
                    out.push((self.links[i].name.clone(), self.links[j].name.clone()));
                }
            }
        }
        out
    }

    /// Passive joints and their current values.
    pub fn passive_joints(&self) -> &[(String, f64)] {
        &self.passive
    }
}

fn unit_axis(xyz: &[f64; 3], joint: &str, file: &str) -> Result<Unit<Vector3<f64>>, RobotError> {
    Unit::try_new(Vector3::new(xyz[0], xyz[1], xyz[2]), 1e-9).ok_or_else(|| RobotError::Model {
        file: file.to_string(),
        message: format!("joint {joint}: the axis is zero"),
    })
}
