//! Synthetic tabletop fixtures for the grasp tests and bench: objects built
//! from boxes, cylinders and spheres on the table z = 0, rendered to depth
//! (metres) and part-label images by ray casting from calibrated pinhole
//! cameras. The scene model (parts, collision) is derived from the same
//! primitives, so ground truth is exact.
#![allow(dead_code)]

use copac::scene::model::{
    CollisionGeometry, GripperState, Object, Part, PartGeometry, Plane, RobotState, Scene,
};
use copac::sensor::camera::{LabelImage, PinholeCamera};
use copac::sensor::observation::{CameraView, DepthImage, LabelEntry, LabelMap, Observation};
use nalgebra::{
    Isometry3, Matrix3, Point3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3,
};

/// A solid primitive, base frame.
#[derive(Clone, Debug)]
pub enum Shape {
    /// Box with half extents along its pose's axes.
    Box {
        pose: Isometry3<f64>,
        half: Vector3<f64>,
    },
    /// Cylinder along its pose's z axis.
    Cylinder {
        pose: Isometry3<f64>,
        radius: f64,
        half_height: f64,
    },
    Sphere {
        center: Point3<f64>,
        radius: f64,
    },
}

impl Shape {
    /// Ray parameter of the first hit of origin + t·dir (t > 0), if any.
    pub fn ray(&self, origin: &Point3<f64>, dir: &Vector3<f64>) -> Option<f64> {
        match self {
            Shape::Box { pose, half } => {
                let o = pose.inverse_transform_point(origin);
                let d = pose.inverse_transform_vector(dir);
                let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
                for k in 0..3 {
                    if d[k].abs() < 1e-12 {
                        if o[k].abs() > half[k] {
                            return None;
                        }
                        continue;
                    }
                    let a = (-half[k] - o[k]) / d[k];
                    let b = (half[k] - o[k]) / d[k];
                    t0 = t0.max(a.min(b));
                    t1 = t1.min(a.max(b));
                }
                (t0 <= t1 && t1 > 0.0).then_some(if t0 > 0.0 { t0 } else { t1 })
            }
            Shape::Cylinder {
                pose,
                radius,
                half_height,
            } => {
                let o = pose.inverse_transform_point(origin);
                let d = pose.inverse_transform_vector(dir);
                let mut best: Option<f64> = None;
                let mut take = |t: f64| {
                    if t > 1e-9 && best.is_none_or(|b| t < b) {
                        best = Some(t);
                    }
                };
                let a = d.x * d.x + d.y * d.y;
                if a > 1e-12 {
                    let b = 2.0 * (o.x * d.x + o.y * d.y);
                    let c = o.x * o.x + o.y * o.y - radius * radius;
                    let disc = b * b - 4.0 * a * c;
                    if disc >= 0.0 {
                        for t in [
                            (-b - disc.sqrt()) / (2.0 * a),
                            (-b + disc.sqrt()) / (2.0 * a),
                        ] {
                            if (o.z + t * d.z).abs() <= *half_height {
                                take(t);
                            }
                        }
                    }
                }
                if d.z.abs() > 1e-12 {
                    for cap in [-half_height, *half_height] {
                        let t = (cap - o.z) / d.z;
                        let (x, y) = (o.x + t * d.x, o.y + t * d.y);
                        if x * x + y * y <= radius * radius {
                            take(t);
                        }
                    }
                }
                best
            }
            Shape::Sphere { center, radius } => {
                let oc = origin - center;
                let b = oc.dot(dir);
                let c = oc.norm_squared() - radius * radius;
                let disc = b * b - c;
                if disc < 0.0 {
                    return None;
                }
                let (t0, t1) = (-b - disc.sqrt(), -b + disc.sqrt());
                if t0 > 1e-9 {
                    Some(t0)
                } else if t1 > 1e-9 {
                    Some(t1)
                } else {
                    None
                }
            }
        }
    }

    /// Signed distance from `p` (negative inside).
    pub fn distance(&self, p: &Point3<f64>) -> f64 {
        match self {
            Shape::Box { pose, half } => {
                let q = pose.inverse_transform_point(p).coords.abs() - half;
                q.map(|v| v.max(0.0)).norm() + q.max().min(0.0)
            }
            Shape::Cylinder {
                pose,
                radius,
                half_height,
            } => {
                let l = pose.inverse_transform_point(p);
                let radial = (l.x * l.x + l.y * l.y).sqrt() - radius;
                let axial = l.z.abs() - half_height;
                let outside = (radial.max(0.0).powi(2) + axial.max(0.0).powi(2)).sqrt();
                outside + radial.max(axial).min(0.0)
            }
            Shape::Sphere { center, radius } => (p - center).norm() - radius,
        }
    }

    fn collision(&self) -> CollisionGeometry {
        match self {
            Shape::Box { pose, half } => CollisionGeometry::Box {
                pose: *pose,
                half_extents: *half,
            },
            Shape::Cylinder {
                pose,
                radius,
                half_height,
            } => CollisionGeometry::Cylinder {
                pose: *pose,
                radius: *radius,
                half_height: *half_height,
            },
            Shape::Sphere { center, radius } => CollisionGeometry::Sphere {
                center: *center,
                radius: *radius,
            },
        }
    }
}

/// A primitive of an object; `part: None` = labelled as the whole object.
#[derive(Clone, Debug)]
pub struct Prim {
    pub shape: Shape,
    pub object: &'static str,
    pub part: Option<&'static str>,
}

/// A rendered fixture.
pub struct Fixture {
    pub scene: Scene,
    pub observation: Observation,
    pub prims: Vec<Prim>,
}

impl Fixture {
    /// The part of the primitive nearest to `p` ("object.part" or "object").
    pub fn nearest_part(&self, p: &Point3<f64>) -> String {
        let mut best = (f64::INFINITY, String::from("table"));
        for prim in &self.prims {
            let d = prim.shape.distance(p);
            if d < best.0 {
                best = (
                    d,
                    match prim.part {
                        Some(part) => format!("{}.{part}", prim.object),
                        None => prim.object.to_string(),
                    },
                );
            }
        }
        if p.z < best.0 {
            return "table".into();
        }
        best.1
    }

    /// Distance from `p` to the nearest surface of `object.part`'s primitives.
    pub fn distance_to(&self, object: &str, part: &str, p: &Point3<f64>) -> f64 {
        self.prims
            .iter()
            .filter(|q| q.object == object && q.part == Some(part))
            .map(|q| q.shape.distance(p).abs())
            .fold(f64::INFINITY, f64::min)
    }
}

pub fn axis_box(center: [f64; 3], size: [f64; 3]) -> Shape {
    Shape::Box {
        pose: Isometry3::translation(center[0], center[1], center[2]),
        half: Vector3::new(size[0], size[1], size[2]) * 0.5,
    }
}

/// A cylinder from `a` to `b`.
pub fn rod(a: [f64; 3], b: [f64; 3], radius: f64) -> Shape {
    let (a, b) = (Point3::from(a), Point3::from(b));
    let axis = b - a;
    let rotation = UnitQuaternion::rotation_between(&Vector3::z(), &axis).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    });
    Shape::Cylinder {
        pose: Isometry3::from_parts(
            Translation3::from(nalgebra::center(&a, &b).coords),
            rotation,
        ),
        radius,
        half_height: axis.norm() * 0.5,
    }
}

/// A camera at `eye` looking at `target` (optical frame: z forward, y down).
pub fn look_at(
    name: &str,
    eye: Point3<f64>,
    target: Point3<f64>,
    width: u32,
    height: u32,
    f: f64,
) -> PinholeCamera {
    let z = (target - eye).normalize();
    let x = z.cross(&Vector3::z());
    // Looking straight down: image right = −y (the robot's right).
    let x = if x.norm() < 1e-6 {
        -Vector3::y()
    } else {
        x.normalize()
    };
    let y = z.cross(&x);
    PinholeCamera {
        name: name.into(),
        width,
        height,
        fx: f,
        fy: f,
        cx: width as f64 / 2.0,
        cy: height as f64 / 2.0,
        base_from_camera: Isometry3::from_parts(
            Translation3::from(eye.coords),
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
                Matrix3::from_columns(&[x, y, z]),
            )),
        ),
    }
}

/// Renders depth and labels of `prims` plus the table (|x|,|y| ≤ 1 m, label 0).
pub fn render(prims: &[Prim], camera: &PinholeCamera, labels: &LabelMap) -> CameraView {
    let ids: Vec<u16> = prims
        .iter()
        .map(|p| {
            labels
                .entries
                .iter()
                .find(|e| e.object == p.object && e.part.as_deref() == p.part)
                .map_or(0, |e| e.id)
        })
        .collect();
    let (w, h) = (camera.width, camera.height);
    let mut depth = vec![f32::NAN; (w * h) as usize];
    let mut label = LabelImage::new(w, h);
    let origin = Point3::from(camera.base_from_camera.translation.vector);
    for v in 0..h {
        for u in 0..w {
            let through = camera.back_project(u as f64, v as f64, 1.0);
            let dir = (through - origin).normalize();
            let mut best: Option<(f64, u16)> = None;
            if dir.z < -1e-9 {
                let t = -origin.z / dir.z;
                let hit = origin + dir * t;
                if hit.x.abs() <= 1.0 && hit.y.abs() <= 1.0 {
                    best = Some((t, 0));
                }
            }
            for (prim, id) in prims.iter().zip(&ids) {
                if let Some(t) = prim.shape.ray(&origin, &dir) {
                    if best.is_none_or(|b| t < b.0) {
                        best = Some((t, *id));
                    }
                }
            }
            if let Some((t, id)) = best {
                let hit = origin + dir * t;
                let z = camera.base_from_camera.inverse_transform_point(&hit).z;
                let i = (v * w + u) as usize;
                depth[i] = z as f32;
                label.data[i] = id;
            }
        }
    }
    CameraView {
        camera: camera.clone(),
        rgb: None,
        depth: Some(DepthImage {
            width: w,
            height: h,
            data: depth,
        }),
        labels: Some(label),
    }
}

/// This fixture re-rendered from one camera `height` metres straight above
/// `look` (the other common tabletop setup).
pub fn overhead(fixture: &Fixture, look: Point3<f64>, height: f64) -> Fixture {
    let first = &fixture.observation.views[0].camera;
    let camera = look_at(
        "overhead",
        look + Vector3::new(0.0, 0.0, height),
        look,
        first.width,
        first.height,
        first.fx,
    );
    let mut observation = fixture.observation.clone();
    observation.views = vec![render(&fixture.prims, &camera, &observation.labels)];
    Fixture {
        scene: fixture.scene.clone(),
        observation,
        prims: fixture.prims.clone(),
    }
}

/// Builds scene + observation: `parts` are the scene-model parts per object.
pub fn fixture(
    prims: Vec<Prim>,
    parts: Vec<(&'static str, Vec<Part>)>,
    look: Point3<f64>,
    resolution: (u32, u32),
) -> Fixture {
    let mut entries = Vec::new();
    for p in &prims {
        let part = p.part.map(str::to_string);
        if !entries
            .iter()
            .any(|e: &LabelEntry| e.object == p.object && e.part == part)
        {
            entries.push(LabelEntry {
                id: entries.len() as u16 + 1,
                object: p.object.to_string(),
                part,
            });
        }
    }
    let labels = LabelMap { entries };
    let f = 300.0 * resolution.0 as f64 / 320.0;
    let cameras = [
        look_at(
            "left",
            look + Vector3::new(-0.3, 0.32, 0.42),
            look,
            resolution.0,
            resolution.1,
            f,
        ),
        look_at(
            "right",
            look + Vector3::new(-0.3, -0.32, 0.42),
            look,
            resolution.0,
            resolution.1,
            f,
        ),
    ];
    let views = cameras.iter().map(|c| render(&prims, c, &labels)).collect();
    let objects = parts
        .into_iter()
        .map(|(name, parts)| Object {
            name: name.to_string(),
            mark: None,
            parts,
            collision: prims
                .iter()
                .filter(|p| p.object == name)
                .map(|p| p.shape.collision())
                .collect(),
        })
        .collect();
    let scene = Scene {
        frame: "panda_link0".into(),
        table: Plane {
            point: Point3::origin(),
            normal: Unit::new_normalize(Vector3::z()),
        },
        objects,
        robot: RobotState {
            tcp: Isometry3::from_parts(
                Translation3::new(0.307, 0.0, 0.487),
                UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0),
            ),
            gripper: GripperState::Open,
            joints: None,
        },
        held: None,
    };
    Fixture {
        scene,
        observation: Observation {
            frame: "panda_link0".into(),
            views,
            labels,
            joints: None,
            tcp: None,
        },
        prims,
    }
}

fn vector(name: &str, tail: [f64; 3], head: [f64; 3]) -> Part {
    Part {
        name: name.into(),
        mark: None,
        geometry: PartGeometry::Vector {
            tail: Point3::from(tail),
            head: Point3::from(head),
        },
    }
}

fn surface(name: &str, center: [f64; 3], normal: [f64; 3]) -> Part {
    Part {
        name: name.into(),
        mark: None,
        geometry: PartGeometry::Surface {
            center: Point3::from(center),
            normal: Unit::new_normalize(Vector3::from(normal)),
        },
    }
}

const RES: (u32, u32) = (320, 240);

/// A hammer: a cylinder handle along +x, a box head across it at the far end.
pub fn hammer() -> Fixture {
    hammer_at(RES)
}

/// [`hammer`] rendered at `resolution` (two views).
pub fn hammer_at(resolution: (u32, u32)) -> Fixture {
    let r = 0.014;
    let prims = vec![
        Prim {
            shape: rod([0.40, 0.0, r], [0.625, 0.0, r], r),
            object: "hammer",
            part: Some("handle"),
        },
        Prim {
            shape: axis_box([0.64, 0.0, 0.016], [0.032, 0.11, 0.032]),
            object: "hammer",
            part: Some("face"),
        },
    ];
    let parts = vec![(
        "hammer",
        vec![
            vector("handle", [0.40, 0.0, r], [0.625, 0.0, r]),
            surface("face", [0.64, 0.055, 0.016], [0.0, 1.0, 0.0]),
        ],
    )];
    fixture(prims, parts, Point3::new(0.54, 0.0, 0.0), resolution)
}

/// A flower: thin stem lying along +x, petals (a sphere) at the near end.
pub fn flower() -> Fixture {
    let r = 0.006;
    let prims = vec![
        Prim {
            shape: Shape::Sphere {
                center: Point3::new(0.40, 0.05, 0.03),
                radius: 0.03,
            },
            object: "flower",
            part: Some("petals"),
        },
        Prim {
            shape: rod([0.43, 0.05, r], [0.66, 0.05, r], r),
            object: "flower",
            part: Some("stem"),
        },
    ];
    let parts = vec![(
        "flower",
        vec![
            vector("stem", [0.43, 0.05, r], [0.66, 0.05, r]),
            surface("petals", [0.40, 0.05, 0.06], [0.0, 0.0, 1.0]),
        ],
    )];
    fixture(prims, parts, Point3::new(0.52, 0.05, 0.0), RES)
}

/// Glasses standing on their rims: a vertical lens panel facing the robot
/// and the frame's top bar above it.
pub fn glasses() -> Fixture {
    let prims = vec![
        Prim {
            shape: axis_box([0.55, -0.05, 0.02], [0.005, 0.12, 0.04]),
            object: "glasses",
            part: Some("lenses"),
        },
        Prim {
            shape: axis_box([0.55, -0.05, 0.047], [0.012, 0.14, 0.014]),
            object: "glasses",
            part: Some("frame"),
        },
        Prim {
            shape: axis_box([0.60, -0.115, 0.004], [0.09, 0.006, 0.008]),
            object: "glasses",
            part: None,
        },
        Prim {
            shape: axis_box([0.60, 0.015, 0.004], [0.09, 0.006, 0.008]),
            object: "glasses",
            part: None,
        },
    ];
    let parts = vec![(
        "glasses",
        vec![
            vector("frame", [0.55, -0.12, 0.047], [0.55, 0.02, 0.047]),
            surface("lenses", [0.545, -0.05, 0.02], [-1.0, 0.0, 0.0]),
        ],
    )];
    fixture(prims, parts, Point3::new(0.56, -0.05, 0.0), RES)
}

/// An eraser lying along +x: its body, and a protective cover sleeved over the far half.
pub fn eraser() -> Fixture {
    let prims = vec![
        Prim {
            shape: axis_box([0.48, 0.1, 0.011], [0.03, 0.022, 0.022]),
            object: "eraser",
            part: Some("body"),
        },
        Prim {
            shape: axis_box([0.515, 0.1, 0.013], [0.04, 0.026, 0.026]),
            object: "eraser",
            part: Some("cover"),
        },
    ];
    let parts = vec![(
        "eraser",
        vec![
            surface("cover", [0.515, 0.1, 0.026], [0.0, 0.0, 1.0]),
            surface("body", [0.475, 0.1, 0.022], [0.0, 0.0, 1.0]),
        ],
    )];
    fixture(prims, parts, Point3::new(0.5, 0.1, 0.0), RES)
}

/// A spoon lying along +x: a flat handle and a bowl at the far end.
pub fn spoon() -> Fixture {
    let prims = vec![
        Prim {
            shape: axis_box([0.47, -0.1, 0.005], [0.15, 0.014, 0.01]),
            object: "spoon",
            part: Some("handle"),
        },
        Prim {
            shape: axis_box([0.575, -0.1, 0.009], [0.06, 0.045, 0.018]),
            object: "spoon",
            part: Some("bowl"),
        },
    ];
    let parts = vec![(
        "spoon",
        vec![
            vector("handle", [0.395, -0.1, 0.005], [0.545, -0.1, 0.005]),
            surface("bowl", [0.575, -0.1, 0.018], [0.0, 0.0, 1.0]),
        ],
    )];
    fixture(prims, parts, Point3::new(0.5, -0.1, 0.0), RES)
}
