//! Which objects rest on which, so that a load moves with its support.
//!
//! A released object lying on or in another one (a spoon in a cup, a funnel
//! on a cup) is carried along when its support is picked up: the pipeline
//! moves it with the support, and the planner attaches it to the hand with
//! the support instead of keeping it as an obstacle the support would hit.
//! The test works on axis-aligned bounds, so it applies to modelled shapes
//! and measured point clouds alike: the load's lowest point is within the
//! support's height range (up to [`SUPPORT_GAP`] above its top) and the
//! load's middle lies over the support's footprint.
//!
//! The other way round, an object can be too big to be carried at all: it is
//! *anchored* ([`anchored`]), furniture such as a cabinet with its drawer or a
//! shelf. A grasp on an anchored object does not lift it, and the hand that
//! holds it moves only along straight lines (a drawer out along its rail).

use super::model::{CollisionGeometry, Scene};
use nalgebra::{Isometry3, Point3, Vector3};

/// How far above a support's top its load's lowest point may be, metres.
pub const SUPPORT_GAP: f64 = 0.02;

/// An object whose axis-aligned bounds hold more than this is anchored,
/// m³ (12 L: the Panda's payload is 3 kg, so a carried object of that size
/// would have to be lighter than 250 kg/m³ on average). The ten tasks'
/// perceived objects are at most 9 L (the kettle with its spout and handle);
/// their drawer cabinet and shelf are 19–21 L.
pub const MAX_CARRIED_VOLUME: f64 = 0.012;

/// Volume of the axis-aligned bounds of some geometry, m³ (0 when empty).
pub fn bounds_volume(geometry: &[CollisionGeometry]) -> f64 {
    bounds(geometry).map_or(0.0, |(lo, hi)| (hi - lo).product())
}

/// Whether an object with this geometry is anchored (see the module docs):
/// its bounds exceed [`MAX_CARRIED_VOLUME`].
pub fn anchored(geometry: &[CollisionGeometry]) -> bool {
    bounds_volume(geometry) > MAX_CARRIED_VOLUME
}

/// Axis-aligned bounds of some geometry (None when empty).
pub fn bounds(geometry: &[CollisionGeometry]) -> Option<(Point3<f64>, Point3<f64>)> {
    let mut lo = Point3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let mut hi = -lo;
    let mut grow = |c: Point3<f64>, e: Vector3<f64>| {
        lo = lo.inf(&(c - e));
        hi = hi.sup(&(c + e));
    };
    for g in geometry {
        match g {
            CollisionGeometry::Box { pose, half_extents } => {
                let r = pose.rotation.to_rotation_matrix();
                let e = r.matrix().abs() * half_extents;
                grow(Point3::from(pose.translation.vector), e);
            }
            CollisionGeometry::Cylinder {
                pose,
                radius,
                half_height,
            } => {
                let a = pose.rotation * Vector3::z();
                let e =
                    a.abs() * *half_height + a.map(|ai| (1.0 - ai * ai).max(0.0).sqrt()) * *radius;
                grow(Point3::from(pose.translation.vector), e);
            }
            CollisionGeometry::Sphere { center, radius } => {
                grow(*center, Vector3::repeat(*radius));
            }
            CollisionGeometry::Points { points, radius } => {
                for p in points {
                    grow(*p, Vector3::repeat(*radius));
                }
            }
        }
    }
    (lo.x <= hi.x).then_some((lo, hi))
}

/// Whether `load` rests on or in `support` (see the module docs).
pub fn rests_on(load: &[CollisionGeometry], support: &[CollisionGeometry]) -> bool {
    let (Some((ll, lh)), Some((sl, sh))) = (bounds(load), bounds(support)) else {
        return false;
    };
    let mid = nalgebra::center(&ll, &lh);
    ll.z >= sl.z - 0.005
        && ll.z <= sh.z + SUPPORT_GAP
        && (sl.x..=sh.x).contains(&mid.x)
        && (sl.y..=sh.y).contains(&mid.y)
}

/// Names of the objects a set of named geometry carries, transitively: what
/// rests on `object`, what rests on that, and so on.
pub fn load_of<'a>(
    object: &str,
    geometry_of: impl Fn(&str) -> Vec<CollisionGeometry>,
    names: impl Iterator<Item = &'a str> + Clone,
) -> Vec<String> {
    let mut load: Vec<String> = Vec::new();
    let mut frontier = vec![object.to_string()];
    while let Some(support) = frontier.pop() {
        let below = geometry_of(&support);
        for name in names.clone() {
            if name == object || load.iter().any(|l| l == name) {
                continue;
            }
            if rests_on(&geometry_of(name), &below) {
                load.push(name.to_string());
                frontier.push(name.to_string());
            }
        }
    }
    load
}

impl Scene {
    /// Whether the object named `object` is anchored ([`anchored`]); false
    /// for an unknown name.
    pub fn is_anchored(&self, object: &str) -> bool {
        self.object(object).is_some_and(|o| anchored(&o.collision))
    }

    /// The objects resting on `object`, transitively.
    pub fn load_of(&self, object: &str) -> Vec<String> {
        let geometry_of = |n: &str| {
            self.object(n)
                .map(|o| o.collision.clone())
                .unwrap_or_default()
        };
        load_of(
            object,
            geometry_of,
            self.objects.iter().map(|o| o.name.as_str()),
        )
    }

    /// Moves `object` rigidly, and everything resting on it with it.
    pub fn move_with_load(&mut self, object: &str, motion: &Isometry3<f64>) {
        let mut moving = self.load_of(object);
        moving.push(object.to_string());
        for o in self.objects.iter_mut().filter(|o| moving.contains(&o.name)) {
            for p in &mut o.parts {
                p.geometry = p.geometry.transformed(motion);
            }
            for g in &mut o.collision {
                *g = g.transformed(motion);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Isometry3;

    fn cylinder(x: f64, z: f64, radius: f64, half_height: f64) -> CollisionGeometry {
        CollisionGeometry::Cylinder {
            pose: Isometry3::translation(x, 0.0, z),
            radius,
            half_height,
        }
    }

    #[test]
    fn a_spoon_in_a_cup_rests_on_it_and_one_beside_it_does_not() {
        let cup = [cylinder(0.5, 0.05, 0.04, 0.05)];
        let in_cup = [cylinder(0.5, 0.1, 0.007, 0.08)];
        let beside = [cylinder(0.6, 0.007, 0.007, 0.007)];
        let above = [cylinder(0.5, 0.2, 0.01, 0.01)];
        assert!(rests_on(&in_cup, &cup));
        assert!(!rests_on(&beside, &cup));
        assert!(!rests_on(&above, &cup), "5 cm above the rim is not resting");
        assert!(!rests_on(&cup, &in_cup));
    }

    #[test]
    fn a_load_is_found_transitively() {
        let geometry = |n: &str| match n {
            "tray" => vec![CollisionGeometry::Box {
                pose: Isometry3::translation(0.5, 0.0, 0.01),
                half_extents: Vector3::new(0.2, 0.2, 0.01),
            }],
            "cup" => vec![cylinder(0.5, 0.07, 0.04, 0.05)],
            "spoon" => vec![cylinder(0.5, 0.1, 0.007, 0.06)],
            _ => vec![cylinder(2.0, 0.05, 0.05, 0.05)],
        };
        let names = ["tray", "cup", "spoon", "far"];
        let load = load_of("tray", geometry, names.iter().copied());
        assert_eq!(load, vec!["cup".to_string(), "spoon".to_string()]);
    }
}
