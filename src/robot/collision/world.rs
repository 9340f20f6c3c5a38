//! The collision world: obstacles (scene collision geometry, the table as a
//! half-space, point clouds) and the object attached to the hand.
//!
//! [`World::from_scene`] builds it from a [`Scene`]: the table becomes the
//! half-space below its plane, every object's [`CollisionGeometry`] an
//! obstacle, and the held object (if any) moves with the TCP instead.
//! Obstacles can be switched off by name for one motion (e.g. the object
//! being grasped during the final approach).

use super::solid::{PointGrid, Solid};
use crate::robot::geometry::{bounding_sphere, sphere_cover, PlacedShape, Shape, Sphere};
use crate::robot::Robot;
use crate::scene::model::{CollisionGeometry, Plane, Scene};
use nalgebra::{Isometry3, Translation3, Vector3};
use std::sync::Arc;

/// One obstacle.
#[derive(Clone, Debug)]
pub struct Obstacle {
    /// The scene object (or `table`) it belongs to.
    pub name: String,
    /// The scene geometry it came from (None for the table plane).
    pub geometry: Option<CollisionGeometry>,
    pub(crate) solid: Solid,
    /// Axis-aligned bounds for a quick reject (None: unbounded).
    pub(crate) aabb: Option<(Vector3<f64>, Vector3<f64>)>,
    /// Disabled obstacles are skipped by every check.
    pub enabled: bool,
}

/// An object carried by the hand, in the TCP frame.
#[derive(Clone, Debug)]
pub struct Attached {
    pub name: String,
    /// Geometry in the TCP frame.
    pub geometry: Vec<CollisionGeometry>,
    /// The object each piece of `geometry` belongs to: `name`, or an object
    /// resting on it and carried along.
    pub owners: Vec<String>,
    /// Covering spheres, sorted by group.
    pub(crate) spheres: Vec<Sphere>,
    /// Coarse groups of nearby spheres: a bound and its range in `spheres`.
    pub(crate) groups: Vec<(Sphere, std::ops::Range<usize>)>,
    pub(crate) bound: Sphere,
    /// Whether it is checked against the obstacles (off for contact moves
    /// such as an insertion, where touching the target is the point).
    pub check_environment: bool,
}

/// Everything the robot must not touch.
#[derive(Clone, Debug, Default)]
pub struct World {
    /// Clearance required between the robot (and the attached object) and
    /// every obstacle, metres. Self-collision uses no margin.
    pub margin: f64,
    pub(crate) obstacles: Vec<Obstacle>,
    pub(crate) attached: Option<Attached>,
}

impl World {
    /// An empty world with a safety margin (metres).
    pub fn new(margin: f64) -> World {
        World {
            margin: margin.max(0.0),
            ..Default::default()
        }
    }

    /// The world of a scene: table half-space, objects, the held object
    /// attached to the hand at its holding pose.
    pub fn from_scene(scene: &Scene, margin: f64) -> World {
        let mut world = World::new(margin);
        world.add_plane("table", &scene.table);
        let held = scene.held.as_ref();
        for object in &scene.objects {
            if held.is_some_and(|h| h.object == object.name) {
                continue;
            }
            for g in &object.collision {
                world.add(&object.name, g);
            }
        }
        if let Some(h) = held {
            if let Some(object) = scene.object(&h.object) {
                for g in &object.collision {
                    world.add(&object.name, g);
                }
                world.pick_up(&h.object, &h.tcp);
            }
        }
        world
    }

    /// Adds the solid half-space below `plane` (its normal points to free space).
    pub fn add_plane(&mut self, name: &str, plane: &Plane) {
        let normal = plane.normal.into_inner();
        let solid = Solid::HalfSpace {
            normal,
            offset: normal.dot(&plane.point.coords),
        };
        self.obstacles.push(Obstacle {
            name: name.to_string(),
            geometry: None,
            aabb: None,
            solid,
            enabled: true,
        });
    }

    /// Adds one piece of collision geometry (base frame) under `name`.
    pub fn add(&mut self, name: &str, geometry: &CollisionGeometry) {
        let solid = match geometry {
            CollisionGeometry::Box { pose, half_extents } => {
                let (rt, t) = Solid::frame(pose);
                Solid::Box {
                    rt,
                    t,
                    half: *half_extents,
                }
            }
            CollisionGeometry::Cylinder {
                pose,
                radius,
                half_height,
            } => {
                let (rt, t) = Solid::frame(pose);
                Solid::Cylinder {
                    rt,
                    t,
                    radius: *radius,
                    half_height: *half_height,
                }
            }
            CollisionGeometry::Sphere { center, radius } => Solid::Ball {
                center: *center,
                radius: *radius,
            },
            CollisionGeometry::Points { points, radius } => {
                Solid::Points(Arc::new(PointGrid::new(points, *radius)))
            }
        };
        self.obstacles.push(Obstacle {
            name: name.to_string(),
            geometry: Some(geometry.clone()),
            aabb: solid.aabb(),
            solid,
            enabled: true,
        });
    }

    /// Attaches an object to the hand; `geometry` is in the TCP frame.
    pub fn attach(&mut self, name: &str, geometry: Vec<CollisionGeometry>) {
        let mut spheres = Vec::new();
        for g in &geometry {
            match g {
                CollisionGeometry::Points { points, radius } => {
                    spheres.extend(points.iter().map(|p| Sphere {
                        center: *p,
                        radius: *radius,
                    }))
                }
                other => {
                    if let Some(placed) = placed_shape(other) {
                        spheres.extend(sphere_cover(&placed));
                    }
                }
            }
        }
        let (spheres, groups) = group_spheres(spheres, ATTACHED_GROUP_CELL);
        let bound = bounding_sphere(&spheres);
        self.attached = Some(Attached {
            name: name.to_string(),
            owners: vec![name.to_string(); geometry.len()],
            geometry,
            spheres,
            groups,
            bound,
            check_environment: true,
        });
    }

    /// Removes the attached object.
    pub fn detach(&mut self) -> Option<Attached> {
        self.attached.take()
    }

    pub fn attached(&self) -> Option<&Attached> {
        self.attached.as_ref()
    }

    pub fn attached_mut(&mut self) -> Option<&mut Attached> {
        self.attached.as_mut()
    }

    /// Enables or disables every obstacle named `name`; returns how many.
    pub fn set_enabled(&mut self, name: &str, enabled: bool) -> usize {
        let mut n = 0;
        for o in self.obstacles.iter_mut().filter(|o| o.name == name) {
            o.enabled = enabled;
            n += 1;
        }
        n
    }

    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }
}

/// Cell size of the attached object's coarse sphere groups, metres.
pub(crate) const ATTACHED_GROUP_CELL: f64 = 0.04;

/// Sorts spheres into groups by the cubic cell (side `cell`) of their
/// centres, each group with its bounding sphere: the coarse level of a
/// coarse-to-fine check of a many-sphere object (a carried point cloud).
pub(crate) fn group_spheres(
    spheres: Vec<Sphere>,
    cell: f64,
) -> (Vec<Sphere>, Vec<(Sphere, std::ops::Range<usize>)>) {
    let key = |s: &Sphere| {
        [0, 1, 2].map(|k| {
            let v = (s.center[k] / cell).floor();
            if v.is_finite() {
                v as i64
            } else {
                i64::MAX
            }
        })
    };
    let mut sorted = spheres;
    sorted.sort_by_key(key);
    let mut groups = Vec::new();
    let mut first = 0;
    for i in 1..=sorted.len() {
        if i == sorted.len() || key(&sorted[i]) != key(&sorted[first]) {
            groups.push((bounding_sphere(&sorted[first..i]), first..i));
            first = i;
        }
    }
    (sorted, groups)
}

/// A scene geometry (not points) as a placed robot-geometry shape.
pub(crate) fn placed_shape(g: &CollisionGeometry) -> Option<PlacedShape> {
    Some(match g {
        CollisionGeometry::Box { pose, half_extents } => PlacedShape {
            pose: *pose,
            shape: Shape::Box {
                half_extents: *half_extents,
            },
        },
        CollisionGeometry::Cylinder {
            pose,
            radius,
            half_height,
        } => PlacedShape {
            pose: *pose,
            shape: Shape::Cylinder {
                radius: *radius,
                half_height: *half_height,
            },
        },
        CollisionGeometry::Sphere { center, radius } => PlacedShape {
            pose: Isometry3::from_parts(Translation3::from(center.coords), Default::default()),
            shape: Shape::Sphere { radius: *radius },
        },
        CollisionGeometry::Points { .. } => return None,
    })
}

/// Whether a link on chain frame `frame` keeps a constant distance to any
/// plane with normal `normal`: the root's links, and the first joint's links
/// when that joint turns about the normal (a base on its table).
pub(crate) fn plane_invariant(robot: &Robot, frame: usize, normal: &Vector3<f64>) -> bool {
    match frame {
        0 => true,
        1 => robot.joints.first().is_some_and(|j| {
            j.kind == crate::robot::JointKind::Revolute
                && (j.origin.rotation * j.axis.into_inner()).dot(normal).abs() > 0.999
        }),
        _ => false,
    }
}

impl World {
    /// Picks up obstacle `name`: disables it and attaches its geometry to the
    /// hand, given the TCP pose at the grasp. Returns false if no such object.
    /// Objects resting on it (`scene::support`) are picked up with it.
    pub fn pick_up(&mut self, name: &str, tcp: &Isometry3<f64>) -> bool {
        let to_tcp = tcp.inverse();
        let geometry_of = |n: &str| -> Vec<CollisionGeometry> {
            self.obstacles
                .iter()
                .filter(|o| o.name == n && o.enabled)
                .filter_map(|o| o.geometry.clone())
                .collect()
        };
        let names: Vec<&str> = {
            let mut v: Vec<&str> = Vec::new();
            for o in self.obstacles.iter().filter(|o| o.geometry.is_some()) {
                if !v.contains(&o.name.as_str()) {
                    v.push(&o.name);
                }
            }
            v
        };
        let mut owners_of = vec![name.to_string()];
        owners_of.extend(crate::scene::support::load_of(
            name,
            geometry_of,
            names.iter().copied(),
        ));
        let mut local = Vec::new();
        let mut owners = Vec::new();
        for owner in &owners_of {
            for g in geometry_of(owner) {
                local.push(g.transformed(&to_tcp));
                owners.push(owner.clone());
            }
        }
        if owners.first().is_none_or(|o| o != name) {
            return false;
        }
        self.obstacles.retain(|o| !owners_of.contains(&o.name));
        self.attach(name, local);
        if let Some(att) = self.attached.as_mut() {
            att.owners = owners;
        }
        true
    }

    /// Releases the attached object (and its load) where the TCP is now:
    /// they become obstacles again.
    pub fn put_down(&mut self, tcp: &Isometry3<f64>) {
        if let Some(att) = self.attached.take() {
            for (g, owner) in att.geometry.iter().zip(&att.owners) {
                self.add(owner, &g.transformed(tcp));
            }
        }
    }
}

impl Obstacle {
    /// Whether the ball (c, r) may touch the obstacle: its bounds first,
    /// then the exact solid test.
    #[inline(always)]
    pub(crate) fn near(&self, c: &nalgebra::Point3<f64>, r: f64) -> bool {
        if let Some((lo, hi)) = &self.aabb {
            let mut d2 = 0.0;
            for k in 0..3 {
                let d = (lo[k] - c[k]).max(c[k] - hi[k]).max(0.0);
                d2 += d * d;
            }
            if d2 >= r * r {
                return false;
            }
        }
        self.solid.hits(c, r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cylinder(z: f64, radius: f64, half_height: f64) -> CollisionGeometry {
        CollisionGeometry::Cylinder {
            pose: Isometry3::translation(0.5, 0.0, z),
            radius,
            half_height,
        }
    }

    #[test]
    fn picking_up_a_cup_carries_the_spoon_in_it_and_putting_it_down_keeps_names() {
        let mut w = World::new(0.0);
        w.add("cup", &cylinder(0.05, 0.04, 0.05));
        w.add("spoon", &cylinder(0.1, 0.007, 0.07));
        w.add(
            "block",
            &CollisionGeometry::Sphere {
                center: nalgebra::Point3::new(0.2, 0.3, 0.02),
                radius: 0.02,
            },
        );
        let tcp = Isometry3::translation(0.5, 0.0, 0.12);
        assert!(w.pick_up("cup", &tcp));
        let att = w.attached().unwrap();
        assert_eq!(att.owners, vec!["cup".to_string(), "spoon".to_string()]);
        assert!(w.obstacles().iter().all(|o| o.name == "block"));
        w.put_down(&Isometry3::translation(0.3, 0.1, 0.12));
        let mut names: Vec<&str> = w.obstacles().iter().map(|o| o.name.as_str()).collect();
        names.sort();
        assert_eq!(names, vec!["block", "cup", "spoon"]);
        assert!(!w.pick_up("nothing", &tcp));
    }
}
