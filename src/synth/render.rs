//! Ray-cast rendering of a synthetic scene into one camera: shaded colour,
//! D435-like depth and exact label images.
//!
//! The depth model is chosen by [`DepthNoise`] ([`super::depth_noise`]
//! documents both). The `ideal` one is written out here, unchanged since
//! before issue 20 (the same random stream, so old recordings are
//! reproduced bit for bit):
//! - Gaussian noise with σ(z) = 0.5 mm + 1.5 mm·(z / 1 m)², growing with
//!   distance as a stereo camera's does;
//! - quantisation to 1 mm (the 16UC1 encoding);
//! - missing pixels: at depth discontinuities over 1 cm (60% of edge
//!   pixels, as stereo matching fails at occlusion edges), at grazing
//!   angles (|cos| < 0.15), and 0.3% at random.

use super::depth_noise::{realistic_depth, DepthNoise, Surface};
use super::shapes::Primitive;
use crate::perception::rng::Rng;
use crate::sensor::camera::{LabelImage, PinholeCamera};
use crate::sensor::observation::{DepthImage, RgbImage};
use nalgebra::{Point3, Vector3};

/// The table's extent in the base frame (x, y ranges, m); z = 0.
pub const TABLE_X: (f64, f64) = (-0.3, 1.3);
pub const TABLE_Y: (f64, f64) = (-0.9, 0.9);

/// One rendered camera.
#[derive(Clone, Debug)]
pub struct Rendered {
    pub rgb: RgbImage,
    /// Noisy depth in metres (NaN = missing).
    pub depth: DepthImage,
    /// Noisy depth as 16UC1 millimetres (0 = missing).
    pub depth_mm: Vec<u16>,
    pub labels: LabelImage,
    /// Ground truth: pixels showing robot geometry.
    pub arm: Vec<bool>,
}

#[derive(Clone, Copy)]
struct Sample {
    t: f64,
    normal: Vector3<f64>,
    color: [f64; 3],
    label: u16,
    arm: bool,
}

/// Pixel box a bounding sphere covers (whole image if it reaches the camera).
fn pixel_box(
    camera: &PinholeCamera,
    center: &Point3<f64>,
    radius: f64,
) -> (usize, usize, usize, usize) {
    let (w, h) = (camera.width as usize, camera.height as usize);
    let pc = camera.base_from_camera.inverse_transform_point(center);
    if pc.z - radius < 0.02 {
        return (0, 0, w, h);
    }
    let (u, v) = (
        camera.fx * pc.x / pc.z + camera.cx,
        camera.fy * pc.y / pc.z + camera.cy,
    );
    let r = camera.fx.max(camera.fy) * radius / (pc.z - radius) + 2.0;
    let clamp = |x: f64, m: usize| x.floor().clamp(0.0, m as f64) as usize;
    (
        clamp(u - r, w),
        clamp(v - r, h),
        clamp(u + r + 1.0, w),
        clamp(v + r + 1.0, h),
    )
}

/// Renders `prims` (and the table plane z = 0) into `camera`.
pub fn render(
    camera: &PinholeCamera,
    prims: &[Primitive],
    seed: u64,
    noise: DepthNoise,
) -> Rendered {
    let (w, h) = (camera.width as usize, camera.height as usize);
    let origin = Point3::from(camera.base_from_camera.translation.vector);
    let rays: Vec<(Vector3<f64>, f64)> = (0..w * h)
        .map(|i| {
            let cam = Vector3::new(
                ((i % w) as f64 + 0.5 - camera.cx) / camera.fx,
                ((i / w) as f64 + 0.5 - camera.cy) / camera.fy,
                1.0,
            );
            let n = cam.norm();
            ((camera.base_from_camera.rotation * cam) / n, n)
        })
        .collect();
    let mut buf: Vec<Option<Sample>> = rays
        .iter()
        .map(|(dir, _)| {
            if dir.z >= -1e-9 {
                return None;
            }
            let t = -origin.z / dir.z;
            let p = origin + dir * t;
            let inside = p.x > TABLE_X.0 && p.x < TABLE_X.1 && p.y > TABLE_Y.0 && p.y < TABLE_Y.1;
            inside.then(|| {
                let checker = ((p.x * 10.0).floor() + (p.y * 10.0).floor()) as i64 % 2 == 0;
                let c = if checker {
                    [0.72, 0.62, 0.5]
                } else {
                    [0.68, 0.58, 0.47]
                };
                Sample {
                    t,
                    normal: Vector3::z(),
                    color: c,
                    label: 0,
                    arm: false,
                }
            })
        })
        .collect();
    for prim in prims {
        let (c, r) = prim.bounds();
        let (x0, y0, x1, y1) = pixel_box(camera, &c, r);
        for y in y0..y1 {
            for x in x0..x1 {
                let i = y * w + x;
                let Some((t, normal, face)) = prim.intersect(&origin, &rays[i].0) else {
                    continue;
                };
                if buf[i].is_none_or(|s| t < s.t) {
                    buf[i] = Some(Sample {
                        t,
                        normal,
                        color: prim.color,
                        label: prim.label_of(face),
                        arm: prim.arm,
                    });
                }
            }
        }
    }
    shade(camera, &buf, &rays, seed, noise)
}

fn shade(
    camera: &PinholeCamera,
    buf: &[Option<Sample>],
    rays: &[(Vector3<f64>, f64)],
    seed: u64,
    noise: DepthNoise,
) -> Rendered {
    let (w, h) = (camera.width as usize, camera.height as usize);
    let light = Vector3::new(0.3, 0.2, 1.0).normalize();
    let mut rng = Rng::new(seed);
    let mut rgb = Vec::with_capacity(w * h * 3);
    let mut clean = vec![f64::NAN; w * h];
    let mut labels = vec![0u16; w * h];
    let mut arm = vec![false; w * h];
    // What the realistic model needs beyond the depth.
    let realistic = noise == DepthNoise::Realistic;
    let mut cos = vec![1.0; w * h];
    let mut albedo = vec![1.0; w * h];
    for (i, s) in buf.iter().enumerate() {
        let Some(s) = s else {
            rgb.extend([40, 40, 45]);
            continue;
        };
        let dir = rays[i].0;
        let n = if s.normal.dot(&dir) > 0.0 {
            -s.normal
        } else {
            s.normal
        };
        let lambert = 0.35 + 0.65 * n.dot(&light).max(0.0);
        for c in s.color {
            let jitter = 3.0 * rng.normal();
            rgb.push((c * lambert * 255.0 + jitter).clamp(0.0, 255.0) as u8);
        }
        labels[i] = s.label;
        arm[i] = s.arm;
        cos[i] = n.dot(&dir).abs();
        albedo[i] = s.color.iter().sum::<f64>() / 3.0;
        let grazing = cos[i] < 0.15;
        if realistic || !grazing {
            clean[i] = s.t / rays[i].1;
        }
    }
    let mut depth = clean.clone();
    if realistic {
        let surface = Surface {
            width: w,
            height: h,
            fx: camera.fx,
            depth: &clean,
            cos: &cos,
            albedo: &albedo,
        };
        depth = realistic_depth(&surface, seed);
    } else {
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                let z = clean[i];
                if z.is_nan() {
                    continue;
                }
                let edge = [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)]
                    .iter()
                    .any(|(dx, dy)| {
                        let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                        if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                            return false;
                        }
                        let zn = clean[ny as usize * w + nx as usize];
                        zn.is_nan() || (zn - z).abs() > 0.01
                    });
                if (edge && rng.f64() < 0.6) || rng.f64() < 0.003 {
                    depth[i] = f64::NAN;
                    continue;
                }
                let sigma = 0.0005 + 0.0015 * z * z;
                depth[i] = z + sigma * rng.normal();
            }
        }
    }
    let depth_mm: Vec<u16> = depth
        .iter()
        .map(|&z| {
            if z.is_finite() && z > 0.0 {
                (z * 1000.0).round().min(65535.0) as u16
            } else {
                0
            }
        })
        .collect();
    let depth_m: Vec<f32> = depth_mm
        .iter()
        .map(|&mm| {
            if mm == 0 {
                f32::NAN
            } else {
                mm as f32 / 1000.0
            }
        })
        .collect();
    Rendered {
        rgb: RgbImage {
            width: camera.width,
            height: camera.height,
            data: rgb,
        },
        depth: DepthImage {
            width: camera.width,
            height: camera.height,
            data: depth_m,
        },
        depth_mm,
        labels: LabelImage {
            width: camera.width,
            height: camera.height,
            data: labels,
        },
        arm,
    }
}
