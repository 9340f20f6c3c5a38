//! A grasp candidate and the conversion from GraspNet's grasp frame.
//!
//! copac's TCP frame (the Panda's `panda_hand_tcp`): origin between the
//! fingertips, **+z = approach** (from the palm towards the object), **+y =
//! closing direction** (the line the fingers move on), +x = y × z (normal to
//! the finger plane).
//!
//! GraspNet (graspnetAPI `Grasp`/`GraspGroup`) uses a different grasp frame:
//! column 0 of its rotation matrix is the approach direction, column 1 the
//! closing (width) direction, column 2 the finger height direction. Its
//! translation is the grasp point; the fingertips reach `depth` metres beyond
//! it along the approach (graspnetAPI `plot_gripper_pro_max`). So
//!
//! - copac z = GraspNet x, copac y = GraspNet y, copac x = −GraspNet z;
//! - TCP position = translation + depth · approach.

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::Serialize;

/// Where a candidate came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GraspSource {
    /// copac's antipodal sampler over the fused cloud.
    Sampler,
    /// Imported GraspNet-baseline / AnyGrasp output.
    Imported,
    /// The rule computed from the part model when there is no observation.
    PartModel,
}

/// A 6-DoF grasp for the Panda hand, in the robot base frame.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GraspCandidate {
    /// TCP pose at the grasp (z = approach, y = closing), base frame.
    pub tcp: Isometry3<f64>,
    /// The grasp point projected into the part masks: the contact midpoint
    /// for sampled grasps, GraspNet's translation for imported ones.
    pub point: Point3<f64>,
    /// Score in [0, 1] for sampled grasps; GraspNet's score as given otherwise.
    pub score: f64,
    /// Gripper opening needed at the grasp, metres (both fingers together).
    pub width: f64,
    /// Finger height (extent along TCP x) GraspNet assumed, metres.
    pub height: f64,
    /// How far the fingertips reach beyond the grasp point, metres.
    pub depth: f64,
    /// The two finger contact points (base frame), when known.
    pub contacts: Option<[Point3<f64>; 2]>,
    /// The label id under each contact (majority of its voxels), when known.
    pub contact_labels: Option<[u16; 2]>,
    pub source: GraspSource,
}

impl GraspCandidate {
    /// Unit approach direction (TCP +z) in the base frame.
    pub fn approach(&self) -> Vector3<f64> {
        self.tcp.rotation * Vector3::z()
    }

    /// Unit closing direction (TCP +y) in the base frame.
    pub fn closing(&self) -> Vector3<f64> {
        self.tcp.rotation * Vector3::y()
    }

    /// The same grasp with the hand turned 180° about the approach: the
    /// Panda's fingers are symmetric, so it holds the object the same way,
    /// but the arm reaches it in another configuration (joint 7 half a turn
    /// round, the wrist on the other side), which may clear an obstacle or
    /// a joint limit the first one meets. The contacts swap fingers.
    pub fn twin(&self) -> GraspCandidate {
        let turn =
            nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI);
        GraspCandidate {
            tcp: Isometry3::from_parts(self.tcp.translation, self.tcp.rotation * turn),
            contacts: self.contacts.map(|[a, b]| [b, a]),
            contact_labels: self.contact_labels.map(|[a, b]| [b, a]),
            ..self.clone()
        }
    }
}

/// One grasp exactly as GraspNet writes it (graspnetAPI `GraspGroup` row).
#[derive(Clone, Debug, PartialEq)]
pub struct GraspNetGrasp {
    pub score: f64,
    pub width: f64,
    pub height: f64,
    pub depth: f64,
    /// Row-major 3×3 rotation; columns = approach, closing, height axes.
    pub rotation: [f64; 9],
    pub translation: [f64; 3],
    pub object_id: i64,
}

impl GraspNetGrasp {
    /// Converts to a copac candidate. `base_from_frame` maps the frame the
    /// grasp is expressed in (a camera's optical frame, or identity for the
    /// base frame) to the base frame. Fails on a non-finite value, a
    /// non-positive width, or a matrix that is not a rotation (tolerance 1e-3).
    pub fn to_candidate(&self, base_from_frame: &Isometry3<f64>) -> Result<GraspCandidate, String> {
        let scalars = [self.score, self.width, self.height, self.depth];
        let mut all = self
            .rotation
            .iter()
            .chain(self.translation.iter())
            .chain(scalars.iter());
        if all.any(|v| !v.is_finite()) {
            return Err("a value is not finite".into());
        }
        if self.width < 0.0 || self.depth < 0.0 || self.height < 0.0 {
            return Err(format!(
                "width {} m, height {} m and depth {} m must not be negative",
                self.width, self.height, self.depth
            ));
        }
        let m = Matrix3::from_row_slice(&self.rotation);
        let orthogonality = (m.transpose() * m - Matrix3::identity()).abs().max();
        if orthogonality > 1e-3 || (m.determinant() - 1.0).abs() > 1e-3 {
            return Err(format!(
                "rotation_matrix is not a rotation (|RᵀR − I| = {orthogonality:.2e}, det = {:.4})",
                m.determinant()
            ));
        }
        // Re-orthonormalise (inputs are float32-rounded): keep the approach
        // exact, make the closing axis orthogonal to it.
        let approach = m.column(0).normalize();
        let closing = (m.column(1) - approach * approach.dot(&m.column(1))).normalize();
        let tcp_x = closing.cross(&approach);
        let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
            Matrix3::from_columns(&[tcp_x, closing, approach]),
        ));
        let point = Point3::from(Vector3::from(self.translation));
        let tcp_in_frame = Isometry3::from_parts(
            Translation3::from(point.coords + approach * self.depth),
            rotation,
        );
        let tcp = base_from_frame * tcp_in_frame;
        Ok(GraspCandidate {
            tcp,
            point: base_from_frame * point,
            score: self.score,
            width: self.width,
            height: self.height,
            depth: self.depth,
            contacts: None,
            contact_labels: None,
            source: GraspSource::Imported,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn graspnet_axes_map_to_tcp_axes() {
        // Approach straight down (−z), closing along +y world.
        let approach = Vector3::new(0.0, 0.0, -1.0);
        let closing = Vector3::new(0.0, 1.0, 0.0);
        let height = approach.cross(&closing);
        let m = Matrix3::from_columns(&[approach, closing, height]);
        let mut rotation = [0.0; 9];
        for r in 0..3 {
            for c in 0..3 {
                rotation[r * 3 + c] = m[(r, c)];
            }
        }
        let g = GraspNetGrasp {
            score: 0.7,
            width: 0.03,
            height: 0.02,
            depth: 0.02,
            rotation,
            translation: [0.5, 0.0, 0.1],
            object_id: -1,
        };
        let c = g.to_candidate(&Isometry3::identity()).unwrap();
        assert!((c.approach() - approach).norm() < 1e-12);
        assert!((c.closing() - closing).norm() < 1e-12);
        assert!((c.tcp.translation.vector - Vector3::new(0.5, 0.0, 0.08)).norm() < 1e-12);
    }

    #[test]
    fn rejects_non_rotation() {
        let g = GraspNetGrasp {
            score: 1.0,
            width: 0.03,
            height: 0.02,
            depth: 0.02,
            rotation: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0],
            translation: [0.0; 3],
            object_id: 0,
        };
        assert!(g
            .to_candidate(&Isometry3::identity())
            .unwrap_err()
            .contains("not a rotation"));
    }
}
