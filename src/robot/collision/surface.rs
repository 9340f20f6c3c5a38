//! Surface samples of primitive obstacles: the point cloud a depth sensor
//! would return for them, used to plan against clouds instead of shapes
//! (`copac bench motion --as-cloud`).
//!
//! Points lie on a grid of about `spacing` metres over every face of a box,
//! the caps and side of a cylinder, and a sphere's latitude rings. A
//! half-space (the table) stays a half-space.

use super::world::World;
use crate::scene::model::CollisionGeometry;
use nalgebra::{Isometry3, Point3, Vector3};

/// Points on the surface of `g`, about `spacing` metres apart (None for a
/// cloud, which is already points).
pub fn surface_points(g: &CollisionGeometry, spacing: f64) -> Option<Vec<Point3<f64>>> {
    let spacing = spacing.max(1e-3);
    let steps = |length: f64| ((length / spacing).ceil() as usize).max(1);
    let mut out = Vec::new();
    match g {
        CollisionGeometry::Box {
            pose,
            half_extents: h,
        } => {
            for axis in 0..3 {
                let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
                let (na, nb) = (steps(2.0 * h[a]), steps(2.0 * h[b]));
                for side in [-1.0, 1.0] {
                    for i in 0..=na {
                        for j in 0..=nb {
                            let mut p = Vector3::zeros();
                            p[axis] = side * h[axis];
                            p[a] = -h[a] + 2.0 * h[a] * i as f64 / na as f64;
                            p[b] = -h[b] + 2.0 * h[b] * j as f64 / nb as f64;
                            out.push(pose * Point3::from(p));
                        }
                    }
                }
            }
        }
        CollisionGeometry::Cylinder {
            pose,
            radius,
            half_height,
        } => {
            let along = steps(2.0 * half_height);
            let ring = |r: f64, z: f64, out: &mut Vec<Point3<f64>>, pose: &Isometry3<f64>| {
                let n = steps(std::f64::consts::TAU * r).max(1);
                for k in 0..n {
                    let phi = std::f64::consts::TAU * k as f64 / n as f64;
                    out.push(pose * Point3::new(r * phi.cos(), r * phi.sin(), z));
                }
            };
            for i in 0..=along {
                let z = -half_height + 2.0 * half_height * i as f64 / along as f64;
                ring(*radius, z, &mut out, pose);
            }
            let rings = steps(*radius);
            for z in [-half_height, *half_height] {
                out.push(pose * Point3::new(0.0, 0.0, z));
                for i in 1..rings {
                    ring(radius * i as f64 / rings as f64, z, &mut out, pose);
                }
            }
        }
        CollisionGeometry::Sphere { center, radius } => {
            let rings = steps(std::f64::consts::PI * radius).max(2);
            for i in 0..=rings {
                let theta = std::f64::consts::PI * i as f64 / rings as f64;
                let r = radius * theta.sin();
                let n = steps(std::f64::consts::TAU * r).max(1);
                for k in 0..n {
                    let phi = std::f64::consts::TAU * k as f64 / n as f64;
                    out.push(
                        center + Vector3::new(r * phi.cos(), r * phi.sin(), radius * theta.cos()),
                    );
                }
            }
        }
        CollisionGeometry::Points { .. } => return None,
    }
    Some(out)
}

impl World {
    /// The same world with every bounded obstacle replaced by its surface
    /// samples (`spacing` apart, each a ball of `radius`), all in one cloud
    /// per obstacle name; half-spaces and clouds are kept.
    pub fn as_point_clouds(&self, spacing: f64, radius: f64) -> World {
        let mut out = World::new(self.margin);
        out.attached = self.attached.clone();
        for o in &self.obstacles {
            match o.geometry.as_ref().and_then(|g| surface_points(g, spacing)) {
                Some(points) => out.add(&o.name, &CollisionGeometry::Points { points, radius }),
                None => out.obstacles.push(o.clone()),
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    #[test]
    fn samples_lie_on_the_surface_and_cover_it() {
        let pose = Isometry3::from_parts(
            Translation3::new(0.5, 0.1, 0.2),
            UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0),
        );
        let h = Vector3::new(0.1, 0.05, 0.02);
        let g = CollisionGeometry::Box {
            pose,
            half_extents: h,
        };
        let pts = surface_points(&g, 0.01).expect("points");
        for p in &pts {
            let l = pose.inverse_transform_point(p);
            let on_face = (0..3).any(|k| (l[k].abs() - h[k]).abs() < 1e-9);
            let inside = (0..3).all(|k| l[k].abs() <= h[k] + 1e-9);
            assert!(on_face && inside, "{l:?} off the box surface");
        }
        // A 1 cm grid over the 0.2 × 0.1 top face alone has 21 × 11 points.
        assert!(pts.len() >= 2 * 21 * 11);
        let c = CollisionGeometry::Cylinder {
            pose,
            radius: 0.03,
            half_height: 0.05,
        };
        for p in surface_points(&c, 0.01).expect("points") {
            let l = pose.inverse_transform_point(&p);
            let radial = l.x.hypot(l.y);
            let on_side = (radial - 0.03).abs() < 1e-9 && l.z.abs() <= 0.05 + 1e-9;
            let on_cap = (l.z.abs() - 0.05).abs() < 1e-9 && radial <= 0.03 + 1e-9;
            assert!(on_side || on_cap, "{l:?} off the cylinder");
        }
    }
}
