//! Part proposals on generated noisy surfaces (tests only): blob-shaped
//! depth error like a real camera's on a box, a mug with a handle and a
//! printed plate, through object clustering and the whole part stage.

use super::objects::cluster_objects;
use super::parts::{grow_parts, Regions};
use super::test_surfaces::sample;
use super::voxels::{VoxelGrid, VoxelInput};
use super::SegmentOptions;
use nalgebra::{Point3, Vector3};

fn regions(pts: &[VoxelInput], opts: &SegmentOptions) -> (usize, Regions, Vec<u32>) {
    let (grid, of_input) =
        VoxelGrid::build(pts, opts.voxel, opts.min_voxel_points, opts.colour_limit());
    let (objects, n) = cluster_objects(&grid, opts);
    (n, grow_parts(&grid, &objects, opts), of_input)
}

fn without_merging() -> SegmentOptions {
    SegmentOptions {
        merge_boundaries: false,
        ..SegmentOptions::default()
    }
}

/// A 12 × 8 × 6 cm box of one colour seen from a corner: its three
/// visible faces stay apart and the noise's pieces join them again, all
/// but at most one sliver along a crease.
#[test]
fn a_noisy_box_has_one_part_per_face() {
    let mut pts = Vec::new();
    let (sx, sy, sz) = (0.12, 0.08, 0.06);
    let steps = |l: f64| (l / 0.001) as usize;
    for i in 0..=steps(sx) {
        let x = i as f64 * 0.001;
        for j in 0..=steps(sy) {
            sample(Point3::new(x, j as f64 * 0.001, sz), Vector3::z(), &mut pts);
        }
        for j in 0..steps(sz) {
            sample(
                Point3::new(x, 0.0, j as f64 * 0.001),
                -Vector3::y(),
                &mut pts,
            );
        }
    }
    for j in 1..=steps(sy) {
        for h in 0..steps(sz) {
            let p = Point3::new(0.0, j as f64 * 0.001, h as f64 * 0.001);
            sample(p, -Vector3::x(), &mut pts);
        }
    }
    let (objects, merged, of_input) = regions(&pts, &SegmentOptions::default());
    let parts = merged.object_of_region.len();
    assert!(
        objects == 1 && (3..=4).contains(&parts),
        "{objects} objects, {parts} parts"
    );
    let at = |p: [f64; 3]| {
        let i = pts
            .iter()
            .position(|s| (s.position - Point3::from(p)).norm() < 0.006)
            .unwrap();
        merged.of_voxel[of_input[i] as usize]
    };
    let (top, front, side) = (
        at([0.06, 0.04, sz]),
        at([0.06, 0.0, 0.03]),
        at([0.0, 0.04, 0.03]),
    );
    assert!(top != front && front != side && top != side);
    // The faces' centres are most of the box.
    let face = |r: u32| merged.of_voxel.iter().filter(|&&x| x == r).count();
    let voxels = merged.of_voxel.len();
    assert!(face(top) + face(front) + face(side) > voxels * 9 / 10);
    let (_, split, _) = regions(&pts, &without_merging());
    assert!(
        split.object_of_region.len() > parts,
        "{} vs {parts}",
        split.object_of_region.len()
    );
}

/// A mug of one colour, 4 cm in radius, with a C-shaped handle (a half
/// torus of 2.5 cm radius, 6 mm thick) towards the camera: joining
/// across weak boundaries never takes the handle into the body (its
/// junction folds in). The body still comes out in a few pieces.
#[test]
fn a_noisy_mugs_handle_stays_its_own_part() {
    use std::f64::consts::PI;
    let mut pts = Vec::new();
    let (r, top) = (0.04, 0.09);
    for a in 0..=(PI * r / 0.001) as usize {
        let phi = PI / 2.0 + a as f64 * 0.001 / r;
        let n = Vector3::new(phi.cos(), phi.sin(), 0.0);
        for h in 0..(top / 0.001) as usize {
            sample(Point3::new(0.0, 0.0, h as f64 * 0.001) + n * r, n, &mut pts);
        }
    }
    let (big, small, centre) = (0.025, 0.006, Point3::new(-r, 0.0, 0.045));
    for t in 0..=(PI * big / 0.001) as usize {
        let theta = PI / 2.0 + t as f64 * 0.001 / big;
        let radial = Vector3::new(theta.cos(), 0.0, theta.sin());
        for s in 0..(2.0 * PI * small / 0.001) as usize {
            let psi = s as f64 * 0.001 / small;
            let n = radial * psi.cos() + Vector3::y() * psi.sin();
            let p = centre + radial * big + n * small;
            if p.x < -r - 0.002 && n.x < 0.3 {
                sample(p, n, &mut pts);
            }
        }
    }
    let (objects, merged, of_input) = regions(&pts, &SegmentOptions::default());
    let parts = merged.object_of_region.len();
    assert_eq!(objects, 1);
    let at = |p: [f64; 3]| {
        let i = pts
            .iter()
            .position(|s| (s.position - Point3::from(p)).norm() < 0.004)
            .unwrap();
        merged.of_voxel[of_input[i] as usize]
    };
    let handle = at([-r - big - small, 0.0, 0.045]);
    assert_ne!(handle, at([-r, 0.0, 0.015]));
    assert_ne!(handle, at([0.0, -r, 0.02]));
    assert_ne!(handle, at([0.0, r, 0.07]));
    assert!(parts <= 5, "{parts} parts");
}

/// A patch of print (2.5 × 2.5 cm) on a smooth face joins the face; a
/// patch of 6 × 5 cm, beyond `texture_area`, stays a part of its own.
#[test]
fn print_on_a_face_is_no_part_of_its_own() {
    let plate = |(w, h): (f64, f64)| {
        let mut pts = Vec::new();
        for i in 0..=120 {
            for j in 0..=80 {
                let p = Point3::new(i as f64 * 0.001, j as f64 * 0.001, 0.03);
                sample(p, Vector3::z(), &mut pts);
                if p.x > 0.03 && p.x < 0.03 + w && p.y > 0.02 && p.y < 0.02 + h {
                    pts.last_mut().unwrap().rgb = [0.2, 0.3, 0.8];
                }
            }
        }
        let (_, r, of_input) = regions(&pts, &SegmentOptions::default());
        let at = |x: f64, y: f64| {
            let i = pts
                .iter()
                .position(|s| (s.position.x - x).abs() < 6e-4 && (s.position.y - y).abs() < 6e-4)
                .unwrap();
            r.of_voxel[of_input[i] as usize]
        };
        (
            r.object_of_region.len(),
            at(0.03 + w / 2.0, 0.02 + h / 2.0) == at(0.11, 0.075),
        )
    };
    // The patch joins the face (a fringe of mixed colour may stay apart).
    let (parts, same) = plate((0.025, 0.025));
    assert!(parts <= 2 && same, "{parts} parts");
    let (parts, same) = plate((0.06, 0.05));
    assert!(parts >= 2 && !same, "{parts} parts");
}
