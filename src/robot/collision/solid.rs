//! Obstacles in the fast path's form: closed-form sphere tests against boxes,
//! cylinders, spheres, half-spaces and point clouds ([`PointGrid`]).
//!
//! Every test answers "does the ball (c, r) overlap the solid?" exactly for
//! the solid (a ball inside a box counts as overlapping).

pub use super::points::PointGrid;
use nalgebra::{Isometry3, Matrix3, Point3, Vector3};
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
