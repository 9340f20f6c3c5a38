//! The Panda hand as three boxes in the TCP frame, and its collision checks.
//!
//! All the hand's dimensions live here, in [`PandaHand::default`]. They come
//! from REFERENCE §2 (TCP 0.1034 m beyond the hand frame, finger base at hand
//! z = 0.0584, 0–0.04 m per finger) and the bounding boxes of the
//! franka_description hand and finger meshes (rounded up). In the TCP frame
//! (z = approach, y = closing) the palm spans z ∈ [−0.1034, −0.045] and each
//! finger z ∈ [−0.045, +0.0084]: fingertips end 8.4 mm beyond the TCP.
//! The wrist and arm are the motion planner's business, not checked here.

use super::cloud::{Voxel, VoxelCloud};
use crate::scene::model::Plane;
use nalgebra::{Isometry3, Point3, Vector3};
use serde::Serialize;

/// An axis-aligned box in the TCP frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalBox {
    pub min: Vector3<f64>,
    pub max: Vector3<f64>,
}

impl LocalBox {
    /// Signed distance from a TCP-frame point (negative inside).
    pub fn signed_distance(&self, p: &Vector3<f64>) -> f64 {
        let center = (self.min + self.max) * 0.5;
        let half = (self.max - self.min) * 0.5;
        let q = (p - center).abs() - half;
        let outside = q.map(|v| v.max(0.0)).norm();
        outside + q.max().min(0.0)
    }

    /// The 8 corners.
    pub fn corners(&self) -> [Vector3<f64>; 8] {
        let (a, b) = (self.min, self.max);
        [
            Vector3::new(a.x, a.y, a.z),
            Vector3::new(b.x, a.y, a.z),
            Vector3::new(a.x, b.y, a.z),
            Vector3::new(b.x, b.y, a.z),
            Vector3::new(a.x, a.y, b.z),
            Vector3::new(b.x, a.y, b.z),
            Vector3::new(a.x, b.y, b.z),
            Vector3::new(b.x, b.y, b.z),
        ]
    }

    /// The 12 edges, as pairs of [`LocalBox::corners`] indices: corners
    /// differ in one coordinate along an edge (bit 0: x, 1: y, 2: z).
    pub const EDGES: [(usize, usize); 12] = [
        (0, 1),
        (2, 3),
        (4, 5),
        (6, 7),
        (0, 2),
        (1, 3),
        (4, 6),
        (5, 7),
        (0, 4),
        (1, 5),
        (2, 6),
        (3, 7),
    ];
}

/// Which box of the hand hit something.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum HandPart {
    Palm,
    LeftFinger,
    RightFinger,
}

/// The Panda hand's geometry, metres, TCP frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PandaHand {
    /// Largest opening between the finger pads (2 × 0.04 m).
    pub max_opening: f64,
    /// Half the finger's extent along TCP x (pad width 21 mm).
    pub finger_half_width: f64,
    /// Finger extent along the closing axis, beyond the pad.
    pub finger_thickness: f64,
    /// TCP-frame z of the finger base (the palm face).
    pub finger_base_z: f64,
    /// TCP-frame z of the fingertips.
    pub fingertip_z: f64,
    /// Palm half extents along TCP x and y.
    pub palm_half_x: f64,
    pub palm_half_y: f64,
    /// TCP-frame z of the hand frame origin (the palm's back).
    pub palm_back_z: f64,
}

impl Default for PandaHand {
    fn default() -> Self {
        PandaHand {
            max_opening: 0.08,
            finger_half_width: 0.0105,
            finger_thickness: 0.012,
            finger_base_z: 0.0584 - 0.1034,
            fingertip_z: 0.0084,
            palm_half_x: 0.031,
            palm_half_y: 0.102,
            palm_back_z: -0.1034,
        }
    }
}

/// Result of checking the hand against the cloud.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HandCheck {
    /// The first box found penetrated, with the voxel index inside it.
    pub collision: Option<(HandPart, u32)>,
    /// Smallest distance from any box to a cloud voxel outside it, metres,
    /// capped at the query margin.
    pub clearance: f64,
}

impl PandaHand {
    /// Palm box.
    pub fn palm(&self) -> LocalBox {
        LocalBox {
            min: Vector3::new(-self.palm_half_x, -self.palm_half_y, self.palm_back_z),
            max: Vector3::new(self.palm_half_x, self.palm_half_y, self.finger_base_z),
        }
    }

    /// The two finger boxes at `opening` metres between the pads.
    pub fn fingers(&self, opening: f64) -> [LocalBox; 2] {
        let h = opening * 0.5;
        let (x, t) = (self.finger_half_width, self.finger_thickness);
        [
            LocalBox {
                min: Vector3::new(-x, -h - t, self.finger_base_z),
                max: Vector3::new(x, -h, self.fingertip_z),
            },
            LocalBox {
                min: Vector3::new(-x, h, self.finger_base_z),
                max: Vector3::new(x, h + t, self.fingertip_z),
            },
        ]
    }

    /// The region between the pads at `opening`: what the fingers close on.
    pub fn closing_region(&self, opening: f64) -> LocalBox {
        LocalBox {
            min: Vector3::new(-self.finger_half_width, -opening * 0.5, self.finger_base_z),
            max: Vector3::new(self.finger_half_width, opening * 0.5, self.fingertip_z),
        }
    }

    /// The edges of the palm and finger boxes at `opening`, carried to the
    /// base frame by `tcp`: the hand's outline for pictures.
    pub fn outline(&self, tcp: &Isometry3<f64>, opening: f64) -> Vec<(Point3<f64>, Point3<f64>)> {
        self.boxes(opening)
            .iter()
            .flat_map(|(_, b)| {
                let c = b.corners().map(|v| tcp * Point3::from(v));
                LocalBox::EDGES.map(|(i, k)| (c[i], c[k]))
            })
            .collect()
    }

    /// Palm, left and right finger boxes at `opening`.
    pub fn boxes(&self, opening: f64) -> [(HandPart, LocalBox); 3] {
        let [l, r] = self.fingers(opening);
        [
            (HandPart::Palm, self.palm()),
            (HandPart::LeftFinger, l),
            (HandPart::RightFinger, r),
        ]
    }

    /// Checks the open hand at `tcp` against the cloud. A voxel centroid more
    /// than `tolerance` inside a box is a collision (the tolerance absorbs
    /// depth noise and voxel quantisation); `margin` bounds the clearance.
    /// `floor` = (table, band): unlabelled voxels less than `band` above the
    /// table are its noisy samples and skipped; check the plane itself with
    /// [`Self::height_above`].
    pub fn check_cloud(
        &self,
        cloud: &VoxelCloud,
        tcp: &Isometry3<f64>,
        opening: f64,
        tolerance: f64,
        margin: f64,
        floor: Option<(&Plane, f64)>,
    ) -> HandCheck {
        let mut result = HandCheck {
            collision: None,
            clearance: margin,
        };
        let inverse = tcp.inverse();
        // One query per box: their separate AABBs are far smaller than the
        // AABB of the whole (rotated) hand.
        for (part, b) in self.boxes(opening) {
            let (min, max) = world_aabb(tcp, std::iter::once(&b), margin);
            cloud.for_each_in_aabb(&min, &max, |i, v| {
                if result.collision.is_some() || near_floor(floor, v) {
                    return;
                }
                let local = (inverse * v.centroid).coords;
                if (0..3).any(|k| local[k] < b.min[k] - margin || local[k] > b.max[k] + margin) {
                    return;
                }
                let d = b.signed_distance(&local);
                if d < -tolerance {
                    result.collision = Some((part, i));
                } else {
                    result.clearance = result.clearance.min(d.max(0.0));
                }
            });
            if result.collision.is_some() {
                break;
            }
        }
        result
    }

    /// The motion planner's model of the fully open hand (the collision
    /// capsules of robots/panda.urdf), TCP frame: each piece the points
    /// within the radius of a flat box (a capsule's segment). Fingers:
    /// radius 11 mm, along the approach from z = −33 mm to −3 mm, their
    /// axes 11 mm outside the pads at the 80 mm opening; palm: radius
    /// 40 mm, across the closing axis (y ±50 mm) at z = −63.4 mm.
    pub fn planner_pieces(&self) -> [(HandPart, LocalBox, f64); 3] {
        let (r, y) = (0.011, self.max_opening * 0.5 + 0.011);
        let finger = |y: f64| LocalBox {
            min: Vector3::new(0.0, y, -0.033),
            max: Vector3::new(0.0, y, -0.003),
        };
        let palm = LocalBox {
            min: Vector3::new(0.0, -0.05, -0.0634),
            max: Vector3::new(0.0, 0.05, -0.0634),
        };
        [
            (HandPart::Palm, palm, 0.04),
            (HandPart::LeftFinger, finger(-y), r),
            (HandPart::RightFinger, finger(y), r),
        ]
    }

    /// The lowest point of the planner's fully open hand ([`Self::planner_pieces`])
    /// at `tcp` above `table`, metres (negative = below).
    pub fn open_height_above(&self, table: &Plane, tcp: &Isometry3<f64>) -> f64 {
        self.planner_pieces()
            .iter()
            .flat_map(|(_, b, r)| b.corners().map(|c| (c, *r)))
            .map(|(c, r)| (tcp * Point3::from(c) - table.point).dot(&table.normal) - r)
            .fold(f64::INFINITY, f64::min)
    }

    /// The first piece of the planner's fully open hand that a ball of
    /// `balls` (center, radius; base frame) reaches on the straight
    /// approach of `travel` metres along TCP z that ends at `tcp`, if any.
    /// (A piece swept along z stays a flat box with its radius.)
    pub fn check_approach(
        &self,
        tcp: &Isometry3<f64>,
        travel: f64,
        balls: &[(Point3<f64>, f64)],
    ) -> Option<HandPart> {
        let inverse = tcp.inverse();
        for (part, mut b, r) in self.planner_pieces() {
            b.min.z -= travel.max(0.0);
            let (min, max) = world_aabb(tcp, std::iter::once(&b), r);
            let hit = balls.iter().any(|(c, rb)| {
                let near = (0..3).all(|k| c[k] >= min[k] - rb && c[k] <= max[k] + rb);
                near && b.signed_distance(&(inverse * c).coords) < r + rb
            });
            if hit {
                return Some(part);
            }
        }
        None
    }

    /// The lowest point of the open hand above `table`, metres (negative = below).
    pub fn height_above(&self, table: &Plane, tcp: &Isometry3<f64>, opening: f64) -> f64 {
        self.boxes(opening)
            .iter()
            .flat_map(|(_, b)| b.corners())
            .map(|c| (tcp * Point3::from(c) - table.point).dot(&table.normal))
            .fold(f64::INFINITY, f64::min)
    }
}

/// True if `voxel` is unlabelled and less than `band` above the table of
/// `floor`: a noisy sample of the table, which the plane stands in for.
pub fn near_floor(floor: Option<(&Plane, f64)>, voxel: &Voxel) -> bool {
    voxel.label == 0
        && floor
            .is_some_and(|(table, band)| (voxel.centroid - table.point).dot(&table.normal) < band)
}

/// Base-frame AABB of boxes placed at `tcp`, inflated by `margin`.
pub fn world_aabb<'a>(
    tcp: &Isometry3<f64>,
    boxes: impl Iterator<Item = &'a LocalBox>,
    margin: f64,
) -> (Point3<f64>, Point3<f64>) {
    let mut min = Point3::from(Vector3::repeat(f64::INFINITY));
    let mut max = Point3::from(Vector3::repeat(f64::NEG_INFINITY));
    for b in boxes {
        for c in b.corners() {
            let w = tcp * Point3::from(c);
            min = min.inf(&w);
            max = max.sup(&w);
        }
    }
    let m = Vector3::repeat(margin);
    (min - m, max + m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensor::observation::CloudPoint;

    #[test]
    fn signed_distance_inside_and_outside() {
        let b = LocalBox {
            min: Vector3::new(-1.0, -1.0, -1.0),
            max: Vector3::new(1.0, 1.0, 1.0),
        };
        assert!((b.signed_distance(&Vector3::zeros()) + 1.0).abs() < 1e-12);
        assert!((b.signed_distance(&Vector3::new(3.0, 0.0, 0.0)) - 2.0).abs() < 1e-12);
    }

    #[test]
    fn the_outline_is_the_three_boxes_edges_carried_by_the_tcp() {
        let hand = PandaHand::default();
        let tcp = Isometry3::translation(0.3, 0.0, 0.2);
        let edges = hand.outline(&tcp, 0.05);
        assert_eq!(edges.len(), 36);
        let palm = hand.palm();
        let size = palm.max - palm.min;
        for (a, b) in &edges[..12] {
            let d = (b - a).abs();
            // Along one axis by that axis's size, no other.
            let along: Vec<usize> = (0..3).filter(|&k| d[k] > 1e-12).collect();
            assert_eq!(along.len(), 1, "{a} {b}");
            assert!((d[along[0]] - size[along[0]]).abs() < 1e-12);
            assert!(a.x >= 0.3 + palm.min.x - 1e-12 && a.z <= 0.2 + palm.max.z + 1e-12);
        }
        // The fingers are 5 cm apart between the pads.
        let ys: Vec<f64> = edges[12..].iter().map(|(a, _)| a.y).collect();
        let inner = ys.iter().filter(|y| y.abs() < 0.025 + 1e-9).count();
        assert!(inner > 0 && ys.iter().all(|y| y.abs() >= 0.025 - 1e-9));
    }

    #[test]
    fn a_point_between_the_pads_is_not_a_collision_but_one_in_a_finger_is() {
        let hand = PandaHand::default();
        let point = |y: f64| CloudPoint {
            position: Point3::new(0.0, y, 0.0),
            normal: None,
            label: 1,
            view: 0,
        };
        let tcp = Isometry3::identity();
        let between = VoxelCloud::build(&[point(0.0)], &[], 0.004);
        let check = hand.check_cloud(&between, &tcp, 0.04, 0.001, 0.01, None);
        assert_eq!(check.collision, None);
        assert!((check.clearance - 0.01).abs() < 1e-12);
        let in_finger = VoxelCloud::build(&[point(0.026)], &[], 0.004);
        let hit = hand.check_cloud(&in_finger, &tcp, 0.04, 0.001, 0.01, None);
        assert_eq!(hit.collision.map(|c| c.0), Some(HandPart::RightFinger));
    }

    #[test]
    fn the_approach_sweeps_the_open_fingers_back_towards_the_pre_grasp() {
        let hand = PandaHand::default();
        let tcp = Isometry3::identity();
        // In line with a finger (51 mm across), 120 mm behind the TCP: where
        // the hand was 10 cm back on its approach (the palm sweeps it first).
        let behind = [(Point3::new(0.0, 0.051, -0.12), 0.001)];
        assert_eq!(hand.check_approach(&tcp, 0.0, &behind), None);
        assert_eq!(
            hand.check_approach(&tcp, 0.1, &behind),
            Some(HandPart::Palm)
        );
        // 15 mm off the other finger's axis: a 5 mm ball reaches its 11 mm radius.
        let beside = [(Point3::new(0.0, -0.066, -0.02), 0.005)];
        assert_eq!(
            hand.check_approach(&tcp, 0.0, &beside),
            Some(HandPart::LeftFinger)
        );
        let clear = [(Point3::new(0.0, -0.068, -0.02), 0.005)];
        assert_eq!(hand.check_approach(&tcp, 0.1, &clear), None);
    }

    #[test]
    fn a_tilted_open_hand_dips_a_finger_below_its_fingertips() {
        let hand = PandaHand::default();
        let table = Plane {
            point: Point3::origin(),
            normal: Vector3::z_axis(),
        };
        // Straight down: the fingertips (8 mm beyond the TCP) are lowest.
        let down = nalgebra::UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0);
        let level = Isometry3::from_parts(nalgebra::Translation3::new(0.0, 0.0, 0.02), down);
        assert!((hand.open_height_above(&table, &level) - 0.012).abs() < 1e-9);
        // Tilted 10° about the pads' normal: a finger 51 mm out drops 8.9 mm.
        let tilt = nalgebra::UnitQuaternion::from_euler_angles(10f64.to_radians(), 0.0, 0.0);
        let tilted = Isometry3::from_parts(level.translation, down * tilt);
        let h = hand.open_height_above(&table, &tilted);
        assert!(h < 0.012 - 0.008 && h > 0.0, "{h}");
    }
}
