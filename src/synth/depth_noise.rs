//! The depth error of a synthetic camera: `realistic` (the default), a
//! model of an Intel RealSense D435 measured on real frames of lab tables,
//! or `ideal`, the older kinder model kept for tests that need it.
//!
//! `realistic`, pixel by pixel, from the exact depth z of the rendered
//! surface (all constants below, calibrated so that `copac scene
//! depth-stats` of synthetic frames with the table at 0.55–0.85 m falls in
//! the range of the real frames, docs/recordings.md):
//! - error along the ray of standard deviation σ(z) = 2.2 mm + 1.4 mm·z²
//!   (z in m), a sum of smooth Gaussian fields ([`super::fields`]) of
//!   3, 7 and 16 px along rows (0.6 of that along columns: stereo matches
//!   along rows), a 45 px plane wobble and a trace of white noise, in the
//!   shares of variance that reproduce the real residuals' correlation at
//!   1–100 px (0.98 / 0.88 / 0.43 at 1 / 5 / 20 px);
//! - holes where the second imager, [`BASELINE`] to the right, does not
//!   see the surface: the occlusion shadow on the left of every object
//!   (the projector sits between the imagers, so its shadow falls inside
//!   that band), widened by the [`EDGE_REACH`] of the matching window.
//!   The band a raw depth image lacks at its left border lies
//!   outside the narrower colour image the depth is aligned to (a D435's
//!   depth sees 87° across, its colour camera 69°), so it is not modelled;
//! - holes at steep surfaces (none above |cos| = 0.5 between ray and
//!   normal, all below 0.15), at dark ones (albedo under 0.1) and a few
//!   speckles, in blobs of about 2 px rather than single pixels;
//! - at depth edges (a jump over 1 cm to a pixel up to 2 px away along the
//!   row or the column: the reach of the matching window) a hole or a
//!   flying pixel, a mixture of the fore- and the background depth;
//! - quantisation in disparity, a step of 1.0 mm·z² (the real frames'
//!   depth histograms show it), then 1 mm by the 16UC1 encoding, so the
//!   larger of the two steps shows.
//!
//! `ideal` (render.rs): i.i.d. Gaussian σ = 0.5 mm + 1.5 mm·z², 1 mm
//! quantisation, 60% of edge pixels, grazing pixels (|cos| < 0.15) and
//! 0.3% at random missing.

use super::fields::{normal_cdf, smooth_field};
use crate::perception::rng::Rng;

/// The depth model a synthetic camera renders with.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DepthNoise {
    /// Correlated, z²-growing error, shadows, flying pixels (a D435).
    #[default]
    Realistic,
    /// I.i.d. per-pixel error (the model before issue 20).
    Ideal,
}

impl DepthNoise {
    /// The names `--depth-noise` takes.
    pub const NAMES: [&'static str; 2] = ["realistic", "ideal"];

    pub fn from_name(name: &str) -> Option<DepthNoise> {
        match name {
            "realistic" => Some(DepthNoise::Realistic),
            "ideal" => Some(DepthNoise::Ideal),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            DepthNoise::Realistic => "realistic",
            DepthNoise::Ideal => "ideal",
        }
    }
}

/// σ(z) = SIGMA_AT_ZERO + SIGMA_PER_Z2·z² (m, z in m).
pub const SIGMA_AT_ZERO: f64 = 0.0022;
pub const SIGMA_PER_Z2: f64 = 0.0014;
/// The error fields: (σ along rows in px, share of the error variance).
/// Columns get [`COLUMN_SCALE`] of the σ; the last field, isotropic, is
/// the plane wobble.
pub const BLOB_FIELDS: [(f64, f64); 3] = [(3.0, 0.09), (7.0, 0.36), (16.0, 0.34)];
pub const WOBBLE_FIELD: (f64, f64) = (45.0, 0.20);
/// Share of the variance that is independent per pixel.
pub const WHITE_SHARE: f64 = 0.005;
/// Blob σ along columns relative to along rows (real: 0.6).
pub const COLUMN_SCALE: f64 = 0.6;
/// Distance from the depth imager to the second imager, to its right (m).
pub const BASELINE: f64 = 0.050;
/// A pixel the second imager does not see is missing with this chance.
pub const SHADOW_HOLE: f64 = 0.95;
/// A jump over this to a pixel up to [`EDGE_REACH`] px away along the row
/// or the column is a depth edge (m).
pub const EDGE_JUMP: f64 = 0.01;
pub const EDGE_REACH: i64 = 2;
/// An edge pixel is missing with this chance, and else a flying pixel
/// with the next.
pub const EDGE_HOLE: f64 = 0.5;
pub const EDGE_FLYING: f64 = 0.3;
/// Steep surfaces: no holes above this |cos|, all missing below the next.
pub const STEEP_COS: f64 = 0.5;
pub const GRAZING_COS: f64 = 0.15;
/// Dark surfaces: below this albedo (mean colour, 0–1) holes appear,
/// up to [`DARK_HOLE_MAX`] of the pixels at albedo 0.
pub const DARK_ALBEDO: f64 = 0.10;
pub const DARK_HOLE_MAX: f64 = 0.6;
/// Speckle holes anywhere.
pub const SPECKLE_HOLE: f64 = 0.003;
/// σ of the field that makes holes come in blobs (px).
pub const HOLE_BLOB: f64 = 2.0;
/// Disparity quantisation: the depth step is this times z² (1/m).
pub const DISPARITY_STEP_AT_1M: f64 = 1.0e-3;

/// One camera's exact surface, pixel by pixel (row-major).
pub struct Surface<'a> {
    pub width: usize,
    pub height: usize,
    /// Focal length along rows (px).
    pub fx: f64,
    /// Exact depth (camera z, m); NaN where nothing was hit.
    pub depth: &'a [f64],
    /// |cos| of the angle between the ray and the surface normal.
    pub cos: &'a [f64],
    /// Mean colour of the surface (0–1).
    pub albedo: &'a [f64],
}

/// The realistic measured depth (m, NaN = missing) of `surface`,
/// deterministic from `seed`.
pub fn realistic_depth(surface: &Surface, seed: u64) -> Vec<f64> {
    let (w, h) = (surface.width, surface.height);
    let error = error_field(w, h, seed);
    let holes = smooth_field(w, h, HOLE_BLOB, HOLE_BLOB, seed ^ 0x5EED_4015);
    let unseen = unseen_by_second_imager(surface);
    let mut rng = Rng::new(seed ^ 0xF1E5_D1CE);
    let z = surface.depth;
    let mut out = vec![f64::NAN; w * h];
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            if z[i].is_nan() {
                continue;
            }
            // One draw per pixel in every case keeps the stream aligned.
            let r = rng.f64();
            let t = rng.range(0.2, 0.8);
            if unseen[i] && r < SHADOW_HOLE {
                continue;
            }
            let mut depth = z[i];
            if let Some(other) = edge_neighbour(z, w, h, x, y) {
                if r < EDGE_HOLE || other.is_nan() {
                    continue;
                }
                if r < EDGE_HOLE + EDGE_FLYING {
                    depth += t * (other - depth);
                }
            }
            if normal_cdf(holes[i]) < hole_chance(surface.cos[i], surface.albedo[i]) {
                continue;
            }
            let noisy = depth + (SIGMA_AT_ZERO + SIGMA_PER_Z2 * depth * depth) * error[i];
            out[i] = quantise_disparity(noisy);
        }
    }
    out
}

/// The unit-variance error field: blobs, wobble and white noise.
fn error_field(w: usize, h: usize, seed: u64) -> Vec<f64> {
    let mut sum = vec![0.0; w * h];
    let mut fields: Vec<(f64, f64, f64)> = BLOB_FIELDS
        .iter()
        .map(|&(s, share)| (s, s * COLUMN_SCALE, share))
        .collect();
    fields.push((WOBBLE_FIELD.0, WOBBLE_FIELD.0, WOBBLE_FIELD.1));
    let total: f64 = fields.iter().map(|f| f.2).sum::<f64>() + WHITE_SHARE;
    for (k, (sx, sy, share)) in fields.into_iter().enumerate() {
        let f = smooth_field(w, h, sx, sy, seed.wrapping_add(0x9E37 * (k as u64 + 1)));
        let a = (share / total).sqrt();
        for (s, v) in sum.iter_mut().zip(f) {
            *s += a * v;
        }
    }
    let mut rng = Rng::new(seed ^ 0x0DD_BA11);
    let a = (WHITE_SHARE / total).sqrt();
    for s in &mut sum {
        *s += a * rng.normal();
    }
    sum
}

/// The chance that a pixel of this surface returns nothing.
fn hole_chance(cos: f64, albedo: f64) -> f64 {
    let steep = ((STEEP_COS - cos) / (STEEP_COS - GRAZING_COS)).clamp(0.0, 1.0);
    let dark = DARK_HOLE_MAX * ((DARK_ALBEDO - albedo) / DARK_ALBEDO).clamp(0.0, 1.0);
    steep.max(dark).max(SPECKLE_HOLE)
}

/// The depth across the largest jump over [`EDGE_JUMP`] within
/// [`EDGE_REACH`] along the row or the column (NaN if that pixel is
/// empty), or None off edges.
fn edge_neighbour(z: &[f64], w: usize, h: usize, x: usize, y: usize) -> Option<f64> {
    let here = z[y * w + x];
    let mut best: Option<(f64, f64)> = None;
    let steps = (1..=EDGE_REACH).flat_map(|k| [(k, 0), (-k, 0), (0, k), (0, -k)]);
    for (dx, dy) in steps {
        let (nx, ny) = (x as i64 + dx, y as i64 + dy);
        if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
            continue;
        }
        let there = z[ny as usize * w + nx as usize];
        let jump = if there.is_nan() {
            f64::INFINITY
        } else {
            (there - here).abs()
        };
        if jump > EDGE_JUMP && best.is_none_or(|b| jump > b.0) {
            best = Some((jump, there));
        }
    }
    best.map(|b| b.1)
}

/// Pixels the second imager ([`BASELINE`] along +x) cannot see: a nearer
/// surface to their right lands on or left of them in its image (an
/// inversion of order along the row is an occlusion). Its field of view is
/// taken as wide enough for the whole colour image.
fn unseen_by_second_imager(s: &Surface) -> Vec<bool> {
    let mut unseen = vec![false; s.width * s.height];
    for y in 0..s.height {
        let mut nearest_left = f64::INFINITY;
        for x in (0..s.width).rev() {
            let i = y * s.width + x;
            let z = s.depth[i];
            if z.is_nan() {
                continue;
            }
            let there = x as f64 - s.fx * BASELINE / z;
            unseen[i] = nearest_left < there - 0.5;
            nearest_left = nearest_left.min(there);
        }
        // The matching window reaches into the shadow from its left.
        let row = &mut unseen[y * s.width..(y + 1) * s.width];
        let mut left = 0;
        for x in (0..s.width).rev() {
            if row[x] {
                left = EDGE_REACH;
            } else if left > 0 && !s.depth[y * s.width + x].is_nan() {
                row[x] = true;
                left -= 1;
            }
        }
    }
    unseen
}

/// The depth a stereo matcher with a disparity step of
/// [`DISPARITY_STEP_AT_1M`]·z² reports for `z` (m).
fn quantise_disparity(z: f64) -> f64 {
    if z <= 0.0 {
        return f64::NAN;
    }
    let steps = (1.0 / (DISPARITY_STEP_AT_1M * z)).round().max(1.0);
    1.0 / (DISPARITY_STEP_AT_1M * steps)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat(w: usize, h: usize, z: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        (vec![z; w * h], vec![1.0; w * h], vec![0.6; w * h])
    }

    #[test]
    fn disparity_step_grows_with_z_squared() {
        let step = |z: f64| {
            let q = quantise_disparity(z);
            let mut next = z;
            while quantise_disparity(next) == q {
                next += 1e-5;
            }
            let mut prev = z;
            while quantise_disparity(prev) == q {
                prev -= 1e-5;
            }
            next - prev
        };
        assert!((step(0.5) - 0.25e-3).abs() < 0.03e-3, "{}", step(0.5));
        assert!((step(1.0) - 1.0e-3).abs() < 0.03e-3, "{}", step(1.0));
        assert!((step(2.0) - 4.0e-3).abs() < 0.05e-3, "{}", step(2.0));
    }

    #[test]
    fn a_box_shadows_the_table_on_its_left() {
        let (w, h) = (200, 50);
        let (mut depth, cos, albedo) = flat(w, h, 0.8);
        for y in 10..40 {
            for x in 100..140 {
                depth[y * w + x] = 0.7;
            }
        }
        let s = Surface {
            width: w,
            height: h,
            fx: 615.0,
            depth: &depth,
            cos: &cos,
            albedo: &albedo,
        };
        let unseen = unseen_by_second_imager(&s);
        // No band at the left border (the colour image is narrower).
        assert!(!unseen[25 * w] && !unseen[25 * w + 37]);
        // The shadow: f·B·(1/0.7 − 1/0.8) = 5.5 px left of the box, 4 px
        // inside the table (96..=99), and 2 px more of the matching window.
        assert!(unseen[25 * w + 94] && !unseen[25 * w + 93]);
        assert!(!unseen[25 * w + 99 + 41] && !unseen[5 * w + 96]);
    }

    #[test]
    fn realistic_flat_table_is_correlated_and_deterministic() {
        let (w, h) = (320, 240);
        let (depth, cos, albedo) = flat(w, h, 0.8);
        let s = Surface {
            width: w,
            height: h,
            fx: 615.0,
            depth: &depth,
            cos: &cos,
            albedo: &albedo,
        };
        let a = realistic_depth(&s, 3);
        assert_eq!(
            a.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            realistic_depth(&s, 3)
                .iter()
                .map(|v| v.to_bits())
                .collect::<Vec<_>>()
        );
        let valid: Vec<f64> = a.iter().copied().filter(|v| v.is_finite()).collect();
        let mean = valid.iter().sum::<f64>() / valid.len() as f64;
        let sd =
            (valid.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / valid.len() as f64).sqrt();
        let want = SIGMA_AT_ZERO + SIGMA_PER_Z2 * 0.64;
        assert!((sd - want).abs() < 0.35 * want, "σ {sd} vs {want}");
        // Only speckles are missing.
        let missing = 1.0 - valid.len() as f64 / a.len() as f64;
        assert!(missing > 0.0005 && missing < 0.01, "{missing}");
    }
}
