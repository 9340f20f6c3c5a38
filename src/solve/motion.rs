//! The unknown: a rigid motion of the gripper (and the object it holds)
//! parameterised about a pivot, and its twist update.
//!
//! A point `p` of the gripper moves to `pivot + t + R·(p − pivot)`. A step is
//! a twist `(ω, v)` applied on the left about the *moved* pivot:
//! `R ← exp(ω)·R`, `t ← t + v`. Rotating about the held object's centroid
//! (not the world origin, as CoPa's code does) keeps rotation and translation
//! decoupled and the problem well conditioned.

use crate::ir::LeafPose;
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

/// A rigid motion about `pivot`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PivotMotion {
    pub pivot: Vector3<f64>,
    pub rotation: UnitQuaternion<f64>,
    pub translation: Vector3<f64>,
}

impl PivotMotion {
    pub fn identity(pivot: [f64; 3]) -> Self {
        PivotMotion {
            pivot: Vector3::from(pivot),
            rotation: UnitQuaternion::identity(),
            translation: Vector3::zeros(),
        }
    }

    /// The motion that applies `world` (a base-frame isometry).
    pub fn from_world(pivot: [f64; 3], world: &Isometry3<f64>) -> Self {
        let c = Vector3::from(pivot);
        let rotation = world.rotation;
        // world·c = c + t  ⇒  t = world·c − c
        let translation = world.transform_point(&c.into()).coords - c;
        PivotMotion {
            pivot: c,
            rotation,
            translation,
        }
    }

    /// The same motion as a base-frame isometry.
    pub fn to_world(&self) -> Isometry3<f64> {
        let t = self.pivot + self.translation - self.rotation * self.pivot;
        Isometry3::from_parts(Translation3::from(t), self.rotation)
    }

    /// Applies the twist `(ω, v)`.
    pub fn step(&self, twist: &[f64; 6]) -> Self {
        let w = Vector3::new(twist[0], twist[1], twist[2]);
        let v = Vector3::new(twist[3], twist[4], twist[5]);
        let mut rotation = UnitQuaternion::new(w) * self.rotation;
        rotation.renormalize_fast();
        PivotMotion {
            pivot: self.pivot,
            rotation,
            translation: self.translation + v,
        }
    }

    /// Where the moving leaves are evaluated.
    pub fn leaf_pose(&self) -> LeafPose {
        let m = self.rotation.to_rotation_matrix().into_inner();
        let c = self.pivot + self.translation;
        LeafPose {
            rotation: [
                [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
                [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
                [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
            ],
            pivot: [c.x, c.y, c.z],
        }
    }

    /// The rotation vector `log(R)` (axis · angle, radians).
    pub fn rotation_vector(&self) -> Vector3<f64> {
        self.rotation.scaled_axis()
    }
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The inverse left Jacobian of SO(3) at rotation vector `phi`: the
/// derivative of `log(exp(ω)·exp(φ))` with respect to `ω` at 0.
pub fn inverse_left_jacobian(phi: &Vector3<f64>) -> Matrix3<f64> {
    let theta = phi.norm();
    let k = skew(phi);
    let coefficient = if theta < 1e-4 {
        1.0 / 12.0 + theta * theta / 720.0
    } else {
        1.0 / (theta * theta) - (1.0 + theta.cos()) / (2.0 * theta * theta.sin())
    };
    Matrix3::identity() - 0.5 * k + coefficient * k * k
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    #[test]
    fn world_round_trip() {
        let world = Isometry3::new(Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.4, 0.5, -0.6));
        let m = PivotMotion::from_world([0.5, 0.1, 0.2], &world);
        let back = m.to_world();
        assert!((back.translation.vector - world.translation.vector).norm() < 1e-12);
        assert!(back.rotation.angle_to(&world.rotation) < 1e-12);
    }

    #[test]
    fn inverse_left_jacobian_matches_finite_differences() {
        for phi in [
            Vector3::new(0.3, -0.2, 0.9),
            Vector3::new(1e-6, 0.0, 2e-6),
            Vector3::new(0.0, 2.5, 0.5),
        ] {
            let j = inverse_left_jacobian(&phi);
            let r = Rotation3::new(phi);
            let h = 1e-5;
            for i in 0..3 {
                let mut w = Vector3::zeros();
                w[i] = h;
                let plus = (Rotation3::new(w) * r).scaled_axis();
                let minus = (Rotation3::new(-w) * r).scaled_axis();
                let fd = (plus - minus) / (2.0 * h);
                assert!((fd - j.column(i)).norm() < 1e-6, "phi {phi:?} column {i}");
            }
        }
    }

    #[test]
    fn small_angle_series_is_continuous() {
        let below = inverse_left_jacobian(&Vector3::new(0.0, 0.99e-4, 0.0));
        let above = inverse_left_jacobian(&Vector3::new(0.0, 1.01e-4, 0.0));
        assert!((below - above).norm() < 1e-5);
        assert!((below - Matrix3::identity()).norm() < 1e-4);
    }
}
