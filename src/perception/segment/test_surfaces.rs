//! Generated surfaces for the segmenter's tests (tests only): one sample
//! with blob-shaped depth error like a real camera's, a scene of a box, a
//! plate and a can for the old-against-new tests of the part stage, and a
//! printed can in a bowl beside a printed box face for the object stage.
//! It imports only the voxel input, so any stage's tests may use it.

use super::voxels::VoxelInput;
use nalgebra::{Point3, Vector3};

/// Blob-shaped depth error: three plane waves 6–12 cm long (a
/// correlation length of about 2 cm, 15–20 px at 0.8 m) plus a little
/// grain, RMS about `sigma` (m), as measured on real frames (issue 20).
fn noise(p: &Point3<f64>, sigma: f64, k: usize) -> f64 {
    let waves = [
        (Vector3::new(0.8, 0.6, 0.3), 0.06, 0.3),
        (Vector3::new(-0.3, 0.9, 0.5), 0.09, 1.7),
        (Vector3::new(0.5, -0.2, 0.9), 0.12, 4.1),
    ];
    let smooth: f64 = waves
        .iter()
        .map(|(d, l, phase)| {
            (d.normalize().dot(&p.coords) * std::f64::consts::TAU / l + phase).sin()
        })
        .sum();
    let grain = ((k as f64 * 12.9898).sin() * 43758.5453).fract() - 0.5;
    sigma * (smooth / 1.5f64.sqrt() + 0.3 * grain)
}

pub(super) fn sample(p: Point3<f64>, n: Vector3<f64>, out: &mut Vec<VoxelInput>) {
    let k = out.len();
    out.push(VoxelInput {
        position: p + n * noise(&p, 0.002, k),
        rgb: [0.6, 0.5, 0.4],
        to_camera: Vector3::new(-0.5, -0.5, 0.7).normalize(),
    });
}

/// Noisy surfaces for the old-against-new tests of the part stage: a
/// box seen from a corner with print on its top, a plate beside it with
/// a patch of another colour, and a can (a half cylinder) standing apart.
pub(super) fn box_plate_and_can() -> Vec<VoxelInput> {
    let mut pts = Vec::new();
    let sz = 0.06;
    let print = |p: &Point3<f64>| p.z > sz - 0.001 && (0.03..0.055).contains(&p.x) && p.y < 0.03;
    for i in 0..=120 {
        let x = i as f64 * 0.001;
        for j in 0..=80 {
            sample(Point3::new(x, j as f64 * 0.001, sz), Vector3::z(), &mut pts);
        }
        for j in 0..60 {
            sample(
                Point3::new(x, 0.0, j as f64 * 0.001),
                -Vector3::y(),
                &mut pts,
            );
        }
    }
    for j in 1..=80 {
        for h in 0..60 {
            let p = Point3::new(0.0, j as f64 * 0.001, h as f64 * 0.001);
            sample(p, -Vector3::x(), &mut pts);
        }
    }
    for i in 0..=100 {
        for j in 0..=70 {
            let p = Point3::new(0.2 + i as f64 * 0.001, j as f64 * 0.001, 0.02);
            sample(p, Vector3::z(), &mut pts);
            if (0.23..0.26).contains(&p.x) && (0.02..0.045).contains(&p.y) {
                pts.last_mut().unwrap().rgb = [0.2, 0.3, 0.8];
            }
        }
    }
    let r = 0.035;
    for a in 0..=(std::f64::consts::PI * r / 0.001) as usize {
        let phi = std::f64::consts::FRAC_PI_2 + a as f64 * 0.001 / r;
        let n = Vector3::new(phi.cos(), phi.sin(), 0.0);
        for h in 0..80 {
            let p = Point3::new(0.1, 0.2, h as f64 * 0.001) + n * r;
            sample(p, n, &mut pts);
        }
    }
    for s in pts.iter_mut().filter(|s| print(&s.position)) {
        s.rgb = [0.7, 0.2, 0.2];
    }
    pts
}

/// Points 1 mm apart on a vertical cylinder's wall about (0, 0), radius
/// `r`, from `z0` to `z1`, coloured by `rgb(angle, z)`.
fn cylinder(
    r: f64,
    (z0, z1): (f64, f64),
    rgb: impl Fn(f64, f64) -> [f32; 3],
    out: &mut Vec<VoxelInput>,
) {
    let around = (std::f64::consts::TAU * r / 0.001) as usize;
    let up = ((z1 - z0) / 0.001) as usize;
    for i in 0..around {
        let t = i as f64 / around as f64 * std::f64::consts::TAU;
        for k in 0..=up {
            out.push(VoxelInput {
                position: Point3::new(r * t.cos(), r * t.sin(), z0 + k as f64 * 0.001),
                rgb: rgb(t, z0 + k as f64 * 0.001),
                to_camera: Vector3::new(-0.3, -0.3, 1.0).normalize(),
            });
        }
    }
}

/// Colours of a print: bands 15 mm high and 60° (or 15 mm) wide of three
/// colours far apart, each band a fragment of its own.
fn print(t: f64, z: f64) -> [f32; 3] {
    let band = (t / (std::f64::consts::PI / 3.0)) as usize + (z / 0.015) as usize;
    [[0.8, 0.2, 0.2], [0.2, 0.7, 0.2], [0.2, 0.2, 0.8]][band % 3]
}

/// A teal bowl (a wall of radius 70 mm, 90 mm high, and a floor 10 mm up)
/// with a printed can (radius 25 mm) standing in its middle, and the index
/// of the can's first point (the can's points follow the bowl's).
pub(super) fn can_in_bowl() -> (Vec<VoxelInput>, usize) {
    let teal = [0.2, 0.55, 0.6];
    let mut pts = Vec::new();
    cylinder(0.07, (0.0, 0.09), |_, _| teal, &mut pts);
    for i in -70i32..=70 {
        for k in -70i32..=70 {
            let (x, y) = (i as f64 * 0.001, k as f64 * 0.001);
            if x.hypot(y) <= 0.07 {
                pts.push(VoxelInput {
                    position: Point3::new(x, y, 0.01),
                    rgb: teal,
                    to_camera: Vector3::z(),
                });
            }
        }
    }
    let can = pts.len();
    cylinder(0.025, (0.012, 0.1), print, &mut pts);
    (pts, can)
}

/// The front (y = −40 mm) and top of a card box 200 mm wide and 200 mm
/// tall, seen from −y, with a printed square 60 mm wide in the middle of
/// the front; and the test that says which points are the print.
pub(super) fn box_front_with_print() -> (Vec<VoxelInput>, fn(&Point3<f64>) -> bool) {
    let card = [0.85, 0.8, 0.7];
    let to_camera = Vector3::new(0.0, -0.6, 0.8).normalize();
    let is_print = |p: &Point3<f64>| p.y < -0.039 && p.x.abs() < 0.03 && (p.z - 0.1).abs() < 0.03;
    let mut pts = Vec::new();
    for i in 0..=200 {
        let x = -0.1 + i as f64 * 0.001;
        for k in 0..=200 {
            let position = Point3::new(x, -0.04, k as f64 * 0.001);
            let rgb = if is_print(&position) {
                print(x * 40.0, position.z)
            } else {
                card
            };
            pts.push(VoxelInput {
                position,
                rgb,
                to_camera,
            });
        }
        for k in 0..=80 {
            let position = Point3::new(x, -0.04 + k as f64 * 0.001, 0.2);
            pts.push(VoxelInput {
                position,
                rgb: card,
                to_camera,
            });
        }
    }
    (pts, is_print)
}

/// Points on the top and the −x, −y faces of an axis-aligned box (what
/// a camera at −x, −y sees), 1 mm apart.
pub(super) fn box_points(min: [f64; 3], max: [f64; 3], rgb: [f32; 3], out: &mut Vec<VoxelInput>) {
    box_faces(min, max, rgb, false, out)
}

/// [`box_points`], with the +x and +y faces too when `all_sides` (two
/// cameras on opposite sides).
pub(super) fn box_faces(
    min: [f64; 3],
    max: [f64; 3],
    rgb: [f32; 3],
    all_sides: bool,
    out: &mut Vec<VoxelInput>,
) {
    let step = 0.001;
    let count = |a: f64, b: f64| ((b - a) / step).round() as usize + 1;
    let (nx, ny, nz) = (
        count(min[0], max[0]),
        count(min[1], max[1]),
        count(min[2], max[2]),
    );
    // A face spanned by `u` and `v` (n_u × n_v samples 1 mm apart) from
    // `origin`, all seen along `to_camera`.
    let mut face = |origin: Point3<f64>,
                    (u, n_u): (Vector3<f64>, usize),
                    (v, n_v): (Vector3<f64>, usize),
                    to_camera: Vector3<f64>| {
        for i in 0..n_u {
            for k in 0..n_v {
                out.push(VoxelInput {
                    position: origin + u * (i as f64 * step) + v * (k as f64 * step),
                    rgb,
                    to_camera,
                });
            }
        }
    };
    let (x, y, z) = (Vector3::x(), Vector3::y(), Vector3::z());
    let up = Vector3::new(-0.3, -0.3, 1.0).normalize();
    let corner = Point3::from(min);
    face(Point3::new(min[0], min[1], max[2]), (x, nx), (y, ny), up);
    face(corner, (x, nx), (z, nz), up);
    face(corner, (y, ny), (z, nz), up);
    if !all_sides {
        return;
    }
    let back = Vector3::new(0.3, 0.3, 1.0).normalize();
    face(Point3::new(min[0], max[1], min[2]), (x, nx), (z, nz), back);
    face(Point3::new(max[0], min[1], min[2]), (y, ny), (z, nz), back);
}
