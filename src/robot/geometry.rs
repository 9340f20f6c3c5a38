//! Collision geometry of robot links, in nalgebra types, and its sphere cover.
//!
//! A link carries primitives (sphere, capsule, box, cylinder) and convex
//! hulls of meshes. The exact checker hands them to parry through
//! [`crate::robot::collision::bridge`]; the fast path covers each with spheres
//! that contain it ([`sphere_cover`]), so a configuration free for the spheres
//! is free for the exact shapes.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

/// One collision shape in its own frame.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    Sphere {
        radius: f64,
    },
    /// Segment from `a` to `b`, inflated by `radius`.
    Capsule {
        a: Point3<f64>,
        b: Point3<f64>,
        radius: f64,
    },
    Box {
        half_extents: Vector3<f64>,
    },
    /// Along the local z axis.
    Cylinder {
        radius: f64,
        half_height: f64,
    },
    /// Convex hull of these points (a mesh's vertices).
    Hull {
        points: Vec<Point3<f64>>,
    },
}

/// A shape placed in a frame.
#[derive(Clone, Debug, PartialEq)]
pub struct PlacedShape {
    pub pose: Isometry3<f64>,
    pub shape: Shape,
}

/// A sphere: center and radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    pub center: Point3<f64>,
    pub radius: f64,
}

/// The most a cover sphere may bulge beyond the shape it covers, metres.
pub const COVER_TOLERANCE: f64 = 0.001;

/// Spheres whose union contains `shape` (placed by `pose`), each bulging at
/// most about [`COVER_TOLERANCE`] beyond a capsule or cylinder wall.
///
/// Capsule: centers along the segment spaced `d`, radius √(r² + d²/4), which
/// covers every cross-section disk. Box and cylinder: a grid of cells, one
/// sphere per cell with the cell's half diagonal (boxes bulge more: by up
/// to half the cell diagonal). Hull: its points' bounding box.
pub fn sphere_cover(placed: &PlacedShape) -> Vec<Sphere> {
    let at = |p: Point3<f64>, radius: f64| Sphere {
        center: placed.pose * p,
        radius,
    };
    match &placed.shape {
        Shape::Sphere { radius } => vec![at(Point3::origin(), *radius)],
        Shape::Capsule { a, b, radius } => capsule_cover(*a, *b, *radius)
            .into_iter()
            .map(|s| at(s.center, s.radius))
            .collect(),
        Shape::Box { half_extents } => box_cover(*half_extents, Point3::origin())
            .into_iter()
            .map(|s| at(s.center, s.radius))
            .collect(),
        Shape::Cylinder {
            radius,
            half_height,
        } => {
            // A stack of capsule-like slices: each slice is a disk column
            // covered by spheres on a square grid over the disk.
            let cell = (2.0 * radius).min(0.04).max(1e-3);
            let n = ((2.0 * radius) / cell).ceil().max(1.0) as usize;
            let step = 2.0 * radius / n as f64;
            let nz = ((2.0 * half_height) / cell).ceil().max(1.0) as usize;
            let dz = 2.0 * half_height / nz as f64;
            let sphere_radius = 0.5 * (2.0 * step * step + dz * dz).sqrt();
            let mut out = Vec::new();
            for i in 0..n {
                for j in 0..n {
                    let x = -radius + (i as f64 + 0.5) * step;
                    let y = -radius + (j as f64 + 0.5) * step;
                    // Skip cells entirely outside the disk.
                    let nearest = (x.abs() - 0.5 * step)
                        .max(0.0)
                        .hypot((y.abs() - 0.5 * step).max(0.0));
                    if nearest > *radius {
                        continue;
                    }
                    for k in 0..nz {
                        let z = -half_height + (k as f64 + 0.5) * dz;
                        out.push(at(Point3::new(x, y, z), sphere_radius));
                    }
                }
            }
            out
        }
        Shape::Hull { points } => {
            let (lo, hi) = bounds(points);
            let half = (hi - lo) * 0.5;
            box_cover(half, nalgebra::center(&lo, &hi))
                .into_iter()
                .map(|s| at(s.center, s.radius))
                .collect()
        }
    }
}

/// Spheres along a capsule's segment (see [`sphere_cover`]).
pub fn capsule_cover(a: Point3<f64>, b: Point3<f64>, radius: f64) -> Vec<Sphere> {
    let length = (b - a).norm();
    // d = 2√((r+t)² − r²) keeps the bulge at t = COVER_TOLERANCE.
    let t = COVER_TOLERANCE;
    let max_spacing = 2.0 * ((radius + t).powi(2) - radius * radius).sqrt();
    let segments = (length / max_spacing).ceil().max(1.0) as usize;
    let spacing = length / segments as f64;
    let r = (radius * radius + 0.25 * spacing * spacing).sqrt();
    (0..=segments)
        .map(|i| Sphere {
            center: a + (b - a) * (i as f64 / segments as f64),
            radius: r,
        })
        .collect()
}

fn box_cover(half: Vector3<f64>, center: Point3<f64>) -> Vec<Sphere> {
    let cell = 0.03;
    let n = half.map(|h| ((2.0 * h) / cell).ceil().max(1.0));
    let step = Vector3::new(2.0 * half.x / n.x, 2.0 * half.y / n.y, 2.0 * half.z / n.z);
    let radius = 0.5 * step.norm();
    let mut out = Vec::new();
    for i in 0..n.x as usize {
        for j in 0..n.y as usize {
            for k in 0..n.z as usize {
                let offset = Vector3::new(
                    -half.x + (i as f64 + 0.5) * step.x,
                    -half.y + (j as f64 + 0.5) * step.y,
                    -half.z + (k as f64 + 0.5) * step.z,
                );
                out.push(Sphere {
                    center: center + offset,
                    radius,
                });
            }
        }
    }
    out
}

fn bounds(points: &[Point3<f64>]) -> (Point3<f64>, Point3<f64>) {
    let mut lo = Point3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let mut hi = -lo;
    for p in points {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    if points.is_empty() {
        (Point3::origin(), Point3::origin())
    } else {
        (lo, hi)
    }
}

/// The smallest sphere around `spheres` centered at their centers' mean (a
/// bound, not the minimal ball).
pub fn bounding_sphere(spheres: &[Sphere]) -> Sphere {
    if spheres.is_empty() {
        return Sphere {
            center: Point3::origin(),
            radius: 0.0,
        };
    }
    let mean = spheres
        .iter()
        .fold(Vector3::zeros(), |acc, s| acc + s.center.coords)
        / spheres.len() as f64;
    let center = Point3::from(mean);
    let radius = spheres
        .iter()
        .map(|s| (s.center - center).norm() + s.radius)
        .fold(0.0, f64::max);
    Sphere { center, radius }
}

/// A URDF `<origin>` (xyz, then roll-pitch-yaw about fixed axes) as an isometry.
pub(crate) fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let (t, r) = (p.xyz.0, p.rpy.0);
    Isometry3::from_parts(
        Translation3::new(t[0], t[1], t[2]),
        UnitQuaternion::from_euler_angles(r[0], r[1], r[2]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every point of the capsule surface lies in some cover sphere.
    #[test]
    fn capsule_cover_contains_capsule() {
        let (a, b, r) = (
            Point3::new(0.0, 0.0, -0.1),
            Point3::new(0.0, 0.0, 0.2),
            0.06,
        );
        let cover = capsule_cover(a, b, r);
        for i in 0..=100 {
            let z = -0.1 + 0.3 * i as f64 / 100.0;
            for k in 0..16 {
                let phi = k as f64 * std::f64::consts::TAU / 16.0;
                let p = Point3::new(r * phi.cos(), r * phi.sin(), z);
                assert!(cover
                    .iter()
                    .any(|s| (p - s.center).norm() <= s.radius + 1e-12));
            }
        }
        assert!(cover[0].radius <= r + COVER_TOLERANCE + 1e-12);
    }

    #[test]
    fn box_cover_contains_corners() {
        let placed = PlacedShape {
            pose: Isometry3::translation(1.0, 0.0, 0.0),
            shape: Shape::Box {
                half_extents: Vector3::new(0.1, 0.02, 0.05),
            },
        };
        let cover = sphere_cover(&placed);
        for sx in [-1.0, 1.0] {
            for sy in [-1.0, 1.0] {
                for sz in [-1.0, 1.0] {
                    let p = Point3::new(1.0 + 0.1 * sx, 0.02 * sy, 0.05 * sz);
                    assert!(cover
                        .iter()
                        .any(|s| (p - s.center).norm() <= s.radius + 1e-12));
                }
            }
        }
    }
}
