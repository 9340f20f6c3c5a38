//! The hand-written scene file (YAML), documented in `docs/scene-format.md`.
//!
//! [`load_scene_yaml`] parses the text with `serde_yaml_ng` into a
//! file-shaped description ([`SceneFile`]), validates it (unit normals,
//! non-degenerate vectors, unique names and marks, a `held` object that
//! exists), and builds the shared [`Scene`]. Every error is a
//! [`Diagnostic`] whose span points into the YAML text and whose message
//! names the field path, e.g. `objects[1].parts[0].surface.normal`.

use crate::diag::{Diagnostic, Span};
use crate::scene::model::{
    CollisionGeometry, GripperState, Held, Object, Part, PartGeometry, Plane, RobotState, Scene,
};
use nalgebra::{Isometry3, Point3, Quaternion, Translation3, Unit, UnitQuaternion, Vector3};
use serde::Deserialize;

/// A pose: position in metres and at most one orientation (identity if none).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseSpec {
    pub position: [f64; 3],
    /// Roll, pitch, yaw in degrees (extrinsic x, then y, then z).
    #[serde(default)]
    pub rpy_deg: Option<[f64; 3]>,
    /// A quaternion `[x, y, z, w]`; normalised on load.
    #[serde(default)]
    pub quaternion_xyzw: Option<[f64; 4]>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneSpec {
    pub point: [f64; 3],
    pub normal: [f64; 3],
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    pub tcp: PoseSpec,
    pub gripper: GripperState,
    #[serde(default)]
    pub joints: Option<Vec<f64>>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeldSpec {
    pub object: String,
    pub part: String,
    /// TCP while holding; defaults to `robot.tcp`.
    #[serde(default)]
    pub tcp: Option<PoseSpec>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VectorSpec {
    pub tail: [f64; 3],
    pub head: [f64; 3],
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceSpec {
    pub center: [f64; 3],
    pub normal: [f64; 3],
}

/// A part: exactly one of `vector` or `surface`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartSpec {
    pub name: String,
    #[serde(default)]
    pub mark: Option<u32>,
    #[serde(default)]
    pub vector: Option<VectorSpec>,
    #[serde(default)]
    pub surface: Option<SurfaceSpec>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    pub pose: PoseSpec,
    /// Full edge lengths in metres along the box's own axes.
    pub size: [f64; 3],
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderSpec {
    /// The cylinder's center; its axis is the pose's z axis.
    pub pose: PoseSpec,
    pub radius: f64,
    pub height: f64,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereSpec {
    pub center: [f64; 3],
    pub radius: f64,
}

/// A collision shape: exactly one of `box`, `cylinder`, `sphere`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CollisionSpec {
    #[serde(default, rename = "box")]
    pub cuboid: Option<BoxSpec>,
    #[serde(default)]
    pub cylinder: Option<CylinderSpec>,
    #[serde(default)]
    pub sphere: Option<SphereSpec>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    pub name: String,
    #[serde(default)]
    pub mark: Option<u32>,
    #[serde(default)]
    pub parts: Vec<PartSpec>,
    #[serde(default)]
    pub collision: Vec<CollisionSpec>,
}

/// The whole file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    #[serde(default = "default_frame")]
    pub frame: String,
    pub table: PlaneSpec,
    pub robot: RobotSpec,
    #[serde(default)]
    pub held: Option<HeldSpec>,
    #[serde(default)]
    pub objects: Vec<ObjectSpec>,
}

fn default_frame() -> String {
    "panda_link0".into()
}

/// Parses and validates a YAML scene. `name` is only used in messages.
pub fn load_scene_yaml(name: &str, text: &str) -> Result<Scene, Diagnostic> {
    let file: SceneFile = serde_yaml_ng::from_str(text).map_err(|e| {
        let span = e
            .location()
            .map(|l| l.index()..l.index() + 1)
            .unwrap_or(0..0);
        Diagnostic::error(
            "copac::scene-syntax",
            format!("{name}: invalid scene: {e}"),
            span,
            "here",
        )
    })?;
    Builder { name, text }.scene(&file)
}

struct Builder<'a> {
    name: &'a str,
    text: &'a str,
}

/// Where to point an error about a field: the first `key: value` line
/// mentioning `needle`, else the start of the file.
fn find_span(text: &str, needle: &str) -> Span {
    text.find(needle)
        .map(|i| i..i + needle.len())
        .unwrap_or(0..0)
}

impl Builder<'_> {
    fn error(&self, path: &str, near: &str, message: String) -> Diagnostic {
        Diagnostic::error(
            "copac::scene-invalid",
            format!("{}: {path}: {message}", self.name),
            find_span(self.text, near),
            "in this entry",
        )
    }

    fn finite(&self, path: &str, near: &str, v: &[f64]) -> Result<(), Diagnostic> {
        if v.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(self.error(path, near, "numbers must be finite".into()))
        }
    }

    fn unit(&self, path: &str, near: &str, v: [f64; 3]) -> Result<Unit<Vector3<f64>>, Diagnostic> {
        self.finite(path, near, &v)?;
        Unit::try_new(Vector3::from(v), 1e-9)
            .ok_or_else(|| self.error(path, near, "a direction must not be zero".into()))
    }

    fn point(&self, path: &str, near: &str, v: [f64; 3]) -> Result<Point3<f64>, Diagnostic> {
        self.finite(path, near, &v)?;
        Ok(Point3::from(v))
    }

    fn pose(&self, path: &str, near: &str, p: &PoseSpec) -> Result<Isometry3<f64>, Diagnostic> {
        let t = self.point(&format!("{path}.position"), near, p.position)?;
        let rotation = match (&p.rpy_deg, &p.quaternion_xyzw) {
            (Some(_), Some(_)) => {
                return Err(self.error(
                    path,
                    near,
                    "give `rpy_deg` or `quaternion_xyzw`, not both".into(),
                ))
            }
            (Some(r), None) => {
                self.finite(&format!("{path}.rpy_deg"), near, r)?;
                UnitQuaternion::from_euler_angles(
                    r[0].to_radians(),
                    r[1].to_radians(),
                    r[2].to_radians(),
                )
            }
            (None, Some(q)) => {
                self.finite(&format!("{path}.quaternion_xyzw"), near, q)?;
                let q = Quaternion::new(q[3], q[0], q[1], q[2]);
                UnitQuaternion::try_new(q, 1e-9).ok_or_else(|| {
                    self.error(
                        &format!("{path}.quaternion_xyzw"),
                        near,
                        "the quaternion must not be zero".into(),
                    )
                })?
            }
            (None, None) => UnitQuaternion::identity(),
        };
        Ok(Isometry3::from_parts(
            Translation3::from(t.coords),
            rotation,
        ))
    }

    fn positive(&self, path: &str, near: &str, v: f64) -> Result<f64, Diagnostic> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.error(
                path,
                near,
                format!("must be a positive length in metres (got {v})"),
            ))
        }
    }

    fn part(&self, path: &str, near: &str, p: &PartSpec) -> Result<Part, Diagnostic> {
        let geometry = match (&p.vector, &p.surface) {
            (Some(v), None) => {
                let tail = self.point(&format!("{path}.vector.tail"), near, v.tail)?;
                let head = self.point(&format!("{path}.vector.head"), near, v.head)?;
                if (head - tail).norm() < 1e-3 {
                    return Err(self.error(
                        path,
                        near,
                        "a vector part's head and tail must be at least 1 mm apart".into(),
                    ));
                }
                PartGeometry::Vector { tail, head }
            }
            (None, Some(s)) => PartGeometry::Surface {
                center: self.point(&format!("{path}.surface.center"), near, s.center)?,
                normal: self.unit(&format!("{path}.surface.normal"), near, s.normal)?,
            },
            _ => {
                return Err(self.error(
                    path,
                    near,
                    "a part needs exactly one of `vector` or `surface`".into(),
                ))
            }
        };
        Ok(Part {
            name: p.name.clone(),
            mark: p.mark,
            geometry,
        })
    }

    fn collision(
        &self,
        path: &str,
        near: &str,
        c: &CollisionSpec,
    ) -> Result<CollisionGeometry, Diagnostic> {
        match (&c.cuboid, &c.cylinder, &c.sphere) {
            (Some(b), None, None) => {
                let mut half = [0.0; 3];
                for (k, (h, s)) in half.iter_mut().zip(b.size).enumerate() {
                    *h = self.positive(&format!("{path}.box.size[{k}]"), near, s)? / 2.0;
                }
                Ok(CollisionGeometry::Box {
                    pose: self.pose(&format!("{path}.box.pose"), near, &b.pose)?,
                    half_extents: Vector3::from(half),
                })
            }
            (None, Some(c), None) => Ok(CollisionGeometry::Cylinder {
                pose: self.pose(&format!("{path}.cylinder.pose"), near, &c.pose)?,
                radius: self.positive(&format!("{path}.cylinder.radius"), near, c.radius)?,
                half_height: self.positive(&format!("{path}.cylinder.height"), near, c.height)?
                    / 2.0,
            }),
            (None, None, Some(s)) => Ok(CollisionGeometry::Sphere {
                center: self.point(&format!("{path}.sphere.center"), near, s.center)?,
                radius: self.positive(&format!("{path}.sphere.radius"), near, s.radius)?,
            }),
            _ => Err(self.error(
                path,
                near,
                "a collision entry needs exactly one of `box`, `cylinder`, `sphere`".into(),
            )),
        }
    }

    fn scene(&self, f: &SceneFile) -> Result<Scene, Diagnostic> {
        let table = Plane {
            point: self.point("table.point", "table:", f.table.point)?,
            normal: self.unit("table.normal", "table:", f.table.normal)?,
        };
        let tcp = self.pose("robot.tcp", "robot:", &f.robot.tcp)?;
        let mut objects: Vec<Object> = Vec::new();
        let mut part_marks: Vec<(u32, String)> = Vec::new();
        for (oi, o) in f.objects.iter().enumerate() {
            let near = format!("name: {}", o.name);
            let path = format!("objects[{oi}]");
            if objects.iter().any(|x| x.name == o.name) {
                return Err(self.error(&path, &near, format!("object `{}` appears twice", o.name)));
            }
            if let Some(m) = o.mark {
                if objects.iter().any(|x| x.mark == Some(m)) {
                    return Err(self.error(
                        &format!("{path}.mark"),
                        &near,
                        format!("object mark {m} is used twice"),
                    ));
                }
            }
            let mut parts: Vec<Part> = Vec::new();
            for (pi, p) in o.parts.iter().enumerate() {
                let ppath = format!("{path}.parts[{pi}]");
                let part = self.part(&ppath, &near, p)?;
                if parts.iter().any(|x| x.name == part.name) {
                    return Err(self.error(
                        &ppath,
                        &near,
                        format!("part `{}.{}` appears twice", o.name, p.name),
                    ));
                }
                if let Some(m) = part.mark {
                    if let Some((_, other)) = part_marks.iter().find(|(x, _)| *x == m) {
                        return Err(self.error(
                            &format!("{ppath}.mark"),
                            &near,
                            format!("part mark {m} is already used by `{other}`"),
                        ));
                    }
                    part_marks.push((m, format!("{}.{}", o.name, p.name)));
                }
                parts.push(part);
            }
            let collision = o
                .collision
                .iter()
                .enumerate()
                .map(|(ci, c)| self.collision(&format!("{path}.collision[{ci}]"), &near, c))
                .collect::<Result<Vec<_>, _>>()?;
            objects.push(Object {
                name: o.name.clone(),
                mark: o.mark,
                parts,
                collision,
            });
        }
        let held = match &f.held {
            None => None,
            Some(h) => {
                let Some(object) = objects.iter().find(|o| o.name == h.object) else {
                    return Err(self.error(
                        "held.object",
                        "held:",
                        format!("no object named `{}`", h.object),
                    ));
                };
                if object.part(&h.part).is_none() {
                    return Err(self.error(
                        "held.part",
                        "held:",
                        format!("object `{}` has no part `{}`", h.object, h.part),
                    ));
                }
                let held_tcp = match &h.tcp {
                    Some(p) => self.pose("held.tcp", "held:", p)?,
                    None => tcp,
                };
                Some(Held {
                    object: h.object.clone(),
                    part: h.part.clone(),
                    tcp: held_tcp,
                })
            }
        };
        Ok(Scene {
            frame: f.frame.clone(),
            table,
            objects,
            robot: RobotState {
                tcp,
                gripper: f.robot.gripper,
                joints: f.robot.joints.clone(),
            },
            held,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = "table: {point: [0.5, 0, 0], normal: [0, 0, 1]}
robot:
  tcp: {position: [0.4, 0, 0.3], rpy_deg: [180, 0, 0]}
  gripper: closed
held: {object: stick, part: shaft}
objects:
  - name: stick
    parts:
      - {name: shaft, mark: 1, vector: {tail: [0.4, 0, 0.3], head: [0.4, 0, 0.1]}}
";

    #[test]
    fn minimal_scene_loads() {
        let s = load_scene_yaml("t.yaml", MINIMAL).expect("valid");
        assert_eq!(s.frame, "panda_link0");
        assert_eq!(s.held.as_ref().map(|h| h.tcp), Some(s.robot.tcp));
        let approach = s.robot.tcp.rotation * Vector3::z();
        assert!((approach + Vector3::z()).norm() < 1e-12);
    }

    #[test]
    fn syntax_errors_have_a_location_and_path() {
        let bad = MINIMAL.replace("gripper: closed", "gripper: shut");
        let e = load_scene_yaml("t.yaml", &bad).expect_err("bad gripper");
        assert!(e.message.contains("robot.gripper"), "{}", e.message);
        assert!(e.message.contains("line 4"), "{}", e.message);
        assert_eq!(&bad[e.labels[0].span.clone()], "s");
        let unknown = MINIMAL.replace("mark: 1", "marks: 1");
        let e = load_scene_yaml("t.yaml", &unknown).expect_err("unknown field");
        assert!(e.message.contains("objects[0].parts[0]"), "{}", e.message);
    }

    #[test]
    fn semantic_errors_name_the_field() {
        let zero = MINIMAL.replace("head: [0.4, 0, 0.1]", "head: [0.4, 0, 0.3]");
        let e = load_scene_yaml("t.yaml", &zero).expect_err("degenerate");
        assert!(e.message.contains("objects[0].parts[0]"), "{}", e.message);
        let held = MINIMAL.replace("part: shaft}", "part: tip}");
        let e = load_scene_yaml("t.yaml", &held).expect_err("no such part");
        assert!(e.message.contains("held.part"), "{}", e.message);
        let both = MINIMAL.replace(
            "rpy_deg: [180, 0, 0]",
            "rpy_deg: [180, 0, 0], quaternion_xyzw: [0, 0, 0, 1]",
        );
        assert!(load_scene_yaml("t.yaml", &both).is_err());
    }
}
