//! Obstacles in the fast path's form: closed-form sphere tests against boxes,
//! cylinders, spheres, half-spaces and point clouds (hashed into voxels).
//!
//! Every test answers "does the ball (c, r) overlap the solid?" exactly for
//! the solid (a ball inside a box counts as overlapping).

use crate::robot::geometry::Sphere;
use nalgebra::{Isometry3, Matrix3, Point3, Vector3};
use std::collections::HashMap;
use std::sync::Arc;

/// A solid obstacle, world frame.
#[derive(Clone, Debug)]
pub enum Solid {
    /// `local = rt · (c − t)`.
    Box {
        rt: Matrix3<f64>,
        t: Vector3<f64>,
        half: Vector3<f64>,
    },
    /// Axis is the local z of the frame `rt`, `t`.
    Cylinder {
        rt: Matrix3<f64>,
        t: Vector3<f64>,
        radius: f64,
        half_height: f64,
    },
    Ball {
        center: Point3<f64>,
        radius: f64,
    },
    /// Points x with `normal · x > offset` are free.
    HalfSpace {
        normal: Vector3<f64>,
        offset: f64,
    },
    Points(Arc<PointGrid>),
}

impl Solid {
    /// A box, cylinder frame from an isometry.
    pub fn frame(pose: &Isometry3<f64>) -> (Matrix3<f64>, Vector3<f64>) {
        (
            pose.rotation.to_rotation_matrix().matrix().transpose(),
            pose.translation.vector,
        )
    }

    /// The axis-aligned bounds (lower, upper corner) of a bounded solid.
    pub fn aabb(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        match self {
            Solid::Box { rt, t, half } => {
                let extent = rt.transpose().abs() * half;
                Some((t - extent, t + extent))
            }
            Solid::Cylinder {
                rt,
                t,
                radius,
                half_height,
            } => {
                let axis = rt.row(2).transpose();
                let extent =
                    axis.map(|a| a.abs() * half_height + radius * (1.0 - a * a).max(0.0).sqrt());
                Some((t - extent, t + extent))
            }
            Solid::Ball { center, radius } => Some((
                center.coords - Vector3::repeat(*radius),
                center.coords + Vector3::repeat(*radius),
            )),
            Solid::HalfSpace { .. } => None,
            Solid::Points(grid) => grid.aabb(),
        }
    }

    /// Whether the ball (c, r) overlaps the solid.
    #[inline(always)]
    pub fn hits(&self, c: &Point3<f64>, r: f64) -> bool {
        match self {
            Solid::Box { rt, t, half } => {
                let l = rt * (c.coords - t);
                let dx = (l.x.abs() - half.x).max(0.0);
                let dy = (l.y.abs() - half.y).max(0.0);
                let dz = (l.z.abs() - half.z).max(0.0);
                dx * dx + dy * dy + dz * dz < r * r
            }
            Solid::Cylinder {
                rt,
                t,
                radius,
                half_height,
            } => {
                let l = rt * (c.coords - t);
                let radial = ((l.x * l.x + l.y * l.y).sqrt() - radius).max(0.0);
                let axial = (l.z.abs() - half_height).max(0.0);
                radial * radial + axial * axial < r * r
            }
            Solid::Ball { center, radius } => (c - center).norm_squared() < (r + radius).powi(2),
            Solid::HalfSpace { normal, offset } => normal.dot(&c.coords) - offset < r,
            Solid::Points(grid) => grid.hits(c, r),
        }
    }
}

/// Points inflated by a radius, hashed into cubic voxels.
#[derive(Debug)]
pub struct PointGrid {
    cell: f64,
    radius: f64,
    cells: HashMap<(i32, i32, i32), Vec<Point3<f64>>>,
    bound: Sphere,
}

impl PointGrid {
    pub fn new(points: &[Point3<f64>], radius: f64) -> PointGrid {
        let cell = (4.0 * radius).max(0.02);
        let mut cells: HashMap<(i32, i32, i32), Vec<Point3<f64>>> = HashMap::new();
        for p in points
            .iter()
            .filter(|p| p.coords.iter().all(|v| v.is_finite()))
        {
            cells.entry(Self::key(p, cell)).or_default().push(*p);
        }
        let spheres: Vec<Sphere> = points
            .iter()
            .map(|p| Sphere { center: *p, radius })
            .collect();
        let bound = crate::robot::geometry::bounding_sphere(&spheres);
        PointGrid {
            cell,
            radius,
            cells,
            bound,
        }
    }

    fn key(p: &Point3<f64>, cell: f64) -> (i32, i32, i32) {
        (
            (p.x / cell).floor() as i32,
            (p.y / cell).floor() as i32,
            (p.z / cell).floor() as i32,
        )
    }

    fn aabb(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        let mut points = self.points().peekable();
        points.peek()?;
        let (mut lo, mut hi) = (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        );
        for p in points {
            lo = lo.inf(&p.coords);
            hi = hi.sup(&p.coords);
        }
        Some((
            lo - Vector3::repeat(self.radius),
            hi + Vector3::repeat(self.radius),
        ))
    }

    /// The points (for the exact checker).
    pub fn points(&self) -> impl Iterator<Item = &Point3<f64>> {
        self.cells.values().flatten()
    }

    pub fn radius(&self) -> f64 {
        self.radius
    }

    fn hits(&self, c: &Point3<f64>, r: f64) -> bool {
        if (c - self.bound.center).norm() >= r + self.bound.radius {
            return false;
        }
        let reach = r + self.radius;
        let lo = Self::key(&(c - Vector3::repeat(reach)), self.cell);
        let hi = Self::key(&(c + Vector3::repeat(reach)), self.cell);
        for i in lo.0..=hi.0 {
            for j in lo.1..=hi.1 {
                for k in lo.2..=hi.2 {
                    if let Some(points) = self.cells.get(&(i, j, k)) {
                        if points
                            .iter()
                            .any(|p| (p - c).norm_squared() < reach * reach)
                        {
                            return true;
                        }
                    }
                }
            }
        }
        false
    }
}
