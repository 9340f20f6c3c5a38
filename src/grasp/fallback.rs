//! The grasp rule for a scene without sensor data: computed from the part
//! model alone.
//!
//! - A **vector** part that is not near vertical (|direction · z| < 0.9):
//!   top-down approach (TCP z = −z) at the part's center, closing across
//!   the vector (TCP y = approach × direction, horizontal).
//! - A near-vertical vector: horizontal approach from the robot's base
//!   towards the part, closing horizontally across it.
//! - A **surface**: approach against its normal (−normal) at its center,
//!   closing along the direction in the surface plane closest to the robot's
//!   left–right axis at the part (z × radial direction).
//!
//! The TCP is raised, if needed, so the open hand stays `table_clearance`
//! above the table. The opening is the full 8 cm: the part model carries no
//! thickness, so the gripper closes until contact. Both finger orderings
//! (a 180° turn about the approach) are offered, since joint 7's limits may
//! allow only one; the filter checks their reach.

use super::candidate::{GraspCandidate, GraspSource};
use super::hand::PandaHand;
use crate::scene::model::{PartGeometry, Plane};
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// Candidates from the part-model rule (two finger orderings), or why none.
pub fn part_model_grasps(
    geometry: &PartGeometry,
    table: &Plane,
    hand: &PandaHand,
    table_clearance: f64,
) -> Result<Vec<GraspCandidate>, String> {
    let center = geometry.center();
    let up = Vector3::z();
    let (approach, closing) = match geometry {
        PartGeometry::Vector { .. } => {
            let d = geometry.direction().into_inner();
            if d.z.abs() < 0.9 {
                let a = -up;
                (a, a.cross(&d).normalize())
            } else {
                let radial = Vector3::new(center.x, center.y, 0.0);
                if radial.norm() < 1e-6 {
                    return Err(
                        "a vertical part above the robot's base has no approach side".into(),
                    );
                }
                let a = radial.normalize();
                (a, a.cross(&up).normalize())
            }
        }
        PartGeometry::Surface { normal, .. } => {
            let a = -normal.into_inner();
            let radial = Vector3::new(center.x, center.y, 0.0);
            let lateral = if radial.norm() > 1e-6 {
                up.cross(&radial).normalize()
            } else {
                Vector3::y()
            };
            let mut c = lateral - a * lateral.dot(&a);
            if c.norm() < 1e-6 {
                c = a.cross(&Vector3::x());
            }
            (a, c.normalize())
        }
    };
    if !approach.iter().chain(closing.iter()).all(|v| v.is_finite()) {
        return Err("the part model is degenerate (zero-length vector or normal)".into());
    }
    let mut out = Vec::new();
    for (k, y) in [closing, -closing].into_iter().enumerate() {
        let x = y.cross(&approach);
        let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
            Matrix3::from_columns(&[x, y, approach]),
        ));
        let mut tcp = Isometry3::from_parts(Translation3::from(center.coords), rotation);
        let height = hand.height_above(table, &tcp, hand.max_opening);
        if height < table_clearance {
            tcp.translation.vector += table.normal.into_inner() * (table_clearance - height);
        }
        out.push(GraspCandidate {
            tcp,
            point: center,
            score: 1.0 - 0.01 * k as f64,
            width: hand.max_opening,
            height: 2.0 * hand.finger_half_width,
            depth: (Point3::from(tcp.translation.vector) - center).dot(&approach),
            contacts: None,
            contact_labels: None,
            source: GraspSource::PartModel,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Unit;

    #[test]
    fn lying_handle_is_grasped_top_down_across_its_axis() {
        let geometry = PartGeometry::Vector {
            tail: Point3::new(0.4, -0.1, 0.015),
            head: Point3::new(0.6, -0.1, 0.015),
        };
        let table = Plane {
            point: Point3::origin(),
            normal: Unit::new_normalize(Vector3::z()),
        };
        let hand = PandaHand::default();
        let grasps = part_model_grasps(&geometry, &table, &hand, 0.005).unwrap();
        let g = &grasps[0];
        assert!((g.approach() - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-9);
        assert!(
            g.closing().x.abs() < 1e-9,
            "closing across the x-axis handle"
        );
        assert!(hand.height_above(&table, &g.tcp, g.width) >= 0.005 - 1e-9);
    }
}
