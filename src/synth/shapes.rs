//! Ray-traceable primitives of the synthetic scenes: boxes, capped
//! cylinders, open tubes (cups, vases, funnel mouths) and capsules (the
//! arm). Each primitive labels its faces, so a part can be one face (a
//! hammer's striking face, a cup's rim) of a larger solid.

use crate::perception::arm::ray_capsule;
use nalgebra::{Isometry3, Point3, Vector3};

/// Which face of a primitive a ray hit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Face {
    /// Box face by axis (0 x, 1 y, 2 z) and sign.
    Box(usize, bool),
    Side,
    Top,
    Bottom,
    /// Tube inside wall and inside floor.
    Inner,
    Floor,
}

/// A solid in its own frame (z up for cylinders and tubes).
#[derive(Clone, Debug)]
pub enum Solid {
    Box {
        half: Vector3<f64>,
    },
    Cylinder {
        radius: f64,
        half_height: f64,
    },
    /// Open-topped tube with a floor `floor` above its bottom.
    Tube {
        outer: f64,
        inner: f64,
        half_height: f64,
        floor: f64,
    },
    /// Segment a→b (base frame; `pose` ignored) with radius.
    Capsule {
        a: Point3<f64>,
        b: Point3<f64>,
        radius: f64,
    },
}

/// A placed, coloured, labelled primitive.
#[derive(Clone, Debug)]
pub struct Primitive {
    pub pose: Isometry3<f64>,
    pub solid: Solid,
    pub color: [f64; 3],
    /// Label of every face not in `face_labels` (0 = unlabelled).
    pub label: u16,
    pub face_labels: Vec<(Face, u16)>,
    /// True for robot geometry (for ground-truth arm masks).
    pub arm: bool,
    /// True for the part of an object that moves on the object's one joint
    /// (a drawer's tray, a button's cap); the simulator builds it as its own
    /// body.
    pub moving: bool,
}

impl Primitive {
    pub fn new(pose: Isometry3<f64>, solid: Solid, color: [f64; 3], label: u16) -> Self {
        Primitive {
            pose,
            solid,
            color,
            label,
            face_labels: Vec::new(),
            arm: false,
            moving: false,
        }
    }

    /// Marks the primitive as riding on the object's joint.
    pub fn moving(mut self) -> Self {
        self.moving = true;
        self
    }

    pub fn with_face(mut self, face: Face, label: u16) -> Self {
        self.face_labels.push((face, label));
        self
    }

    pub fn label_of(&self, face: Face) -> u16 {
        self.face_labels
            .iter()
            .find(|(f, _)| *f == face)
            .map_or(self.label, |(_, l)| *l)
    }

    /// Bounding sphere in the base frame.
    pub fn bounds(&self) -> (Point3<f64>, f64) {
        let c = Point3::from(self.pose.translation.vector);
        match &self.solid {
            Solid::Box { half } => (c, half.norm()),
            Solid::Cylinder {
                radius,
                half_height,
            } => (c, radius.hypot(*half_height)),
            Solid::Tube {
                outer, half_height, ..
            } => (c, outer.hypot(*half_height)),
            Solid::Capsule { a, b, radius } => {
                (nalgebra::center(a, b), (b - a).norm() / 2.0 + radius)
            }
        }
    }

    /// Nearest hit: distance along the unit ray, base-frame normal, face.
    pub fn intersect(
        &self,
        origin: &Point3<f64>,
        dir: &Vector3<f64>,
    ) -> Option<(f64, Vector3<f64>, Face)> {
        if let Solid::Capsule { a, b, radius } = &self.solid {
            let t = ray_capsule(origin, dir, &(*a, *b, *radius))?;
            let p = origin + dir * t;
            let ab = b - a;
            let s = ((p - a).dot(&ab) / ab.norm_squared().max(1e-12)).clamp(0.0, 1.0);
            return Some((t, (p - (a + ab * s)).normalize(), Face::Side));
        }
        let o = self.pose.inverse_transform_point(origin);
        let d = self.pose.inverse_transform_vector(dir);
        let hit = match &self.solid {
            Solid::Box { half } => ray_box(&o, &d, half),
            Solid::Cylinder {
                radius,
                half_height,
            } => {
                let mut best = None;
                side(
                    &o,
                    &d,
                    *radius,
                    -half_height,
                    *half_height,
                    false,
                    &mut best,
                );
                disk(&o, &d, *half_height, 0.0, *radius, Face::Top, &mut best);
                disk(&o, &d, -half_height, 0.0, *radius, Face::Bottom, &mut best);
                best
            }
            Solid::Tube {
                outer,
                inner,
                half_height,
                floor,
            } => {
                let mut best = None;
                let h = *half_height;
                side(&o, &d, *outer, -h, h, false, &mut best);
                side(&o, &d, *inner, -h + floor, h, true, &mut best);
                disk(&o, &d, h, *inner, *outer, Face::Top, &mut best);
                disk(&o, &d, -h + floor, 0.0, *inner, Face::Floor, &mut best);
                disk(&o, &d, -h, 0.0, *outer, Face::Bottom, &mut best);
                best
            }
            Solid::Capsule { .. } => None,
        }?;
        let (t, n, f) = hit;
        Some((t, self.pose.rotation * n, f))
    }
}

type Hit = Option<(f64, Vector3<f64>, Face)>;

fn keep(best: &mut Hit, t: f64, n: Vector3<f64>, f: Face) {
    if t > 1e-9 && best.is_none_or(|b| t < b.0) {
        *best = Some((t, n, f));
    }
}

fn ray_box(o: &Point3<f64>, d: &Vector3<f64>, half: &Vector3<f64>) -> Hit {
    let (mut t0, mut t1) = (f64::MIN, f64::MAX);
    let mut face = Face::Box(0, false);
    for k in 0..3 {
        if d[k].abs() < 1e-15 {
            if o[k].abs() > half[k] {
                return None;
            }
            continue;
        }
        let (a, b) = ((-half[k] - o[k]) / d[k], (half[k] - o[k]) / d[k]);
        let (near, far) = if a < b { (a, b) } else { (b, a) };
        if near > t0 {
            t0 = near;
            face = Face::Box(k, d[k] < 0.0);
        }
        t1 = t1.min(far);
    }
    if t0 > t1 || t0 <= 1e-9 {
        return None;
    }
    let Face::Box(k, positive) = face else {
        return None;
    };
    let mut n = Vector3::zeros();
    n[k] = if positive { 1.0 } else { -1.0 };
    Some((t0, n, face))
}

/// Lateral surface of radius r between z0 and z1 (both roots checked).
fn side(o: &Point3<f64>, d: &Vector3<f64>, r: f64, z0: f64, z1: f64, inner: bool, best: &mut Hit) {
    let a = d.x * d.x + d.y * d.y;
    if a < 1e-15 {
        return;
    }
    let b = o.x * d.x + o.y * d.y;
    let c = o.x * o.x + o.y * o.y - r * r;
    let h = b * b - a * c;
    if h < 0.0 {
        return;
    }
    for t in [(-b - h.sqrt()) / a, (-b + h.sqrt()) / a] {
        let p = o + d * t;
        if p.z >= z0 && p.z <= z1 {
            let radial = Vector3::new(p.x, p.y, 0.0) / r;
            let n = if inner { -radial } else { radial };
            keep(best, t, n, if inner { Face::Inner } else { Face::Side });
        }
    }
}

/// Annulus r0..r1 in the plane z (normal ±z towards the ray origin side).
fn disk(o: &Point3<f64>, d: &Vector3<f64>, z: f64, r0: f64, r1: f64, face: Face, best: &mut Hit) {
    if d.z.abs() < 1e-15 {
        return;
    }
    let t = (z - o.z) / d.z;
    let p = o + d * t;
    let rr = p.x * p.x + p.y * p.y;
    if rr >= r0 * r0 && rr <= r1 * r1 {
        let n = Vector3::new(0.0, 0.0, if face == Face::Bottom { -1.0 } else { 1.0 });
        keep(best, t, n, face);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Translation3;

    #[test]
    fn tube_shows_rim_wall_and_floor() {
        let tube = Primitive::new(
            Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.05), Default::default()),
            Solid::Tube {
                outer: 0.04,
                inner: 0.035,
                half_height: 0.05,
                floor: 0.005,
            },
            [1.0; 3],
            1,
        );
        let down = -Vector3::z();
        let (t, _, f) = tube
            .intersect(&Point3::new(0.0375, 0.0, 1.0), &down)
            .unwrap();
        assert_eq!(f, Face::Top);
        assert!((t - 0.9).abs() < 1e-9);
        let (t, _, f) = tube.intersect(&Point3::new(0.0, 0.0, 1.0), &down).unwrap();
        assert_eq!(f, Face::Floor);
        assert!((t - 0.995).abs() < 1e-9);
        let slanted = Vector3::new(1.0, 0.0, -1.0).normalize();
        let (_, n, f) = tube
            .intersect(&Point3::new(-0.1, 0.0, 0.2), &slanted)
            .unwrap();
        assert_eq!(f, Face::Inner);
        assert!(n.x < 0.0, "inner wall faces the axis");
    }

    #[test]
    fn box_face_labels() {
        let b = Primitive::new(
            Isometry3::identity(),
            Solid::Box {
                half: Vector3::new(0.1, 0.1, 0.1),
            },
            [1.0; 3],
            3,
        )
        .with_face(Face::Box(2, true), 9);
        let (t, n, f) = b
            .intersect(&Point3::new(0.0, 0.0, 1.0), &-Vector3::z())
            .unwrap();
        assert_eq!((b.label_of(f), n.z), (9, 1.0));
        assert!((t - 0.9).abs() < 1e-12);
        let (_, _, f) = b
            .intersect(&Point3::new(1.0, 0.0, 0.0), &-Vector3::x())
            .unwrap();
        assert_eq!(b.label_of(f), 3);
    }
}
