//! Smooth Gaussian random fields over an image, deterministic from a seed:
//! white noise on a grid, blurred by a separable Gaussian kernel and read
//! back at every pixel by bilinear interpolation. The depth model of
//! [`super::depth_noise`] sums a few of them at different scales to get
//! error that comes in blobs, as a stereo camera's does.
//!
//! A kernel of σ pixels is run on a grid of spacing σ / 3 pixels (at least
//! one pixel), so a wide field costs no more than a narrow one; the field
//! is smooth over a grid cell, which keeps the interpolation error small.

use crate::perception::rng::Rng;

/// Grid cells per kernel σ: the field barely changes across one cell.
const CELLS_PER_SIGMA: f64 = 3.0;
/// The kernel is cut off at this many σ.
const KERNEL_RADIUS_SIGMAS: f64 = 3.0;

/// A field of unit variance over a `width` × `height` image whose
/// correlation falls with distance like a Gaussian kernel of `sigma_x`
/// (along rows) and `sigma_y` (along columns) pixels blurring white noise
/// (so the correlation at a lag of k pixels along a row is
/// exp(−k² / (4 σx²))). Row-major, one value per pixel.
pub fn smooth_field(
    width: usize,
    height: usize,
    sigma_x: f64,
    sigma_y: f64,
    seed: u64,
) -> Vec<f64> {
    let (gx, gy) = (grid_step(sigma_x), grid_step(sigma_y));
    let (kx, ky) = (kernel(sigma_x / gx), kernel(sigma_y / gy));
    let (rx, ry) = (kx.len() / 2, ky.len() / 2);
    // Grid nodes covering the image, one more for interpolation, plus the
    // kernel's reach on each side so no edge is ever padded with zeros.
    let nx = (width as f64 / gx).ceil() as usize + 2;
    let ny = (height as f64 / gy).ceil() as usize + 2;
    let (px, py) = (nx + 2 * rx, ny + 2 * ry);
    let mut rng = Rng::new(seed);
    let white: Vec<f64> = (0..px * py).map(|_| rng.normal()).collect();
    // Rows first (px × py → nx × py), then columns (→ nx × ny).
    let mut rows = vec![0.0; nx * py];
    for y in 0..py {
        let line = &white[y * px..(y + 1) * px];
        for x in 0..nx {
            rows[y * nx + x] = dot(&kx, &line[x..x + kx.len()]);
        }
    }
    let mut grid = vec![0.0; nx * ny];
    let mut column = vec![0.0; ky.len()];
    for x in 0..nx {
        for y in 0..ny {
            for (k, c) in column.iter_mut().enumerate() {
                *c = rows[(y + k) * nx + x];
            }
            grid[y * nx + x] = dot(&ky, &column);
        }
    }
    // Unit variance: white noise through a kernel has variance Σk².
    let scale = 1.0 / (sum_squares(&kx) * sum_squares(&ky)).sqrt();
    let mut out = Vec::with_capacity(width * height);
    for v in 0..height {
        let fy = v as f64 / gy;
        let (y0, ty) = (fy.floor() as usize, fy.fract());
        for u in 0..width {
            let fx = u as f64 / gx;
            let (x0, tx) = (fx.floor() as usize, fx.fract());
            let at = |x: usize, y: usize| grid[y * nx + x];
            let top = at(x0, y0) * (1.0 - tx) + at(x0 + 1, y0) * tx;
            let bottom = at(x0, y0 + 1) * (1.0 - tx) + at(x0 + 1, y0 + 1) * tx;
            out.push(scale * (top * (1.0 - ty) + bottom * ty));
        }
    }
    out
}

fn grid_step(sigma: f64) -> f64 {
    (sigma / CELLS_PER_SIGMA).max(1.0)
}

/// A normalised Gaussian kernel of `sigma` grid cells (one tap when the
/// kernel is narrower than a cell: white noise).
fn kernel(sigma: f64) -> Vec<f64> {
    if sigma < 0.3 {
        return vec![1.0];
    }
    let r = (KERNEL_RADIUS_SIGMAS * sigma).ceil() as i64;
    let k: Vec<f64> = (-r..=r)
        .map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp())
        .collect();
    let sum: f64 = k.iter().sum();
    k.into_iter().map(|v| v / sum).collect()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn sum_squares(k: &[f64]) -> f64 {
    k.iter().map(|v| v * v).sum()
}

/// Φ(x): the standard normal distribution function (Abramowitz–Stegun
/// 7.1.26, error below 1.5e-7), to turn a unit field into a uniform one.
pub fn normal_cdf(x: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.327_591_1 * x.abs() / std::f64::consts::SQRT_2);
    let poly = t
        * (0.254_829_592
            + t * (-0.284_496_736
                + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let erf = 1.0 - poly * (-(x * x) / 2.0).exp();
    if x >= 0.0 {
        0.5 * (1.0 + erf)
    } else {
        0.5 * (1.0 - erf)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lag_correlation(f: &[f64], w: usize, h: usize, k: usize) -> f64 {
        let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
        for y in 0..h {
            for x in 0..w - k {
                let (a, b) = (f[y * w + x], f[y * w + x + k]);
                sab += a * b;
                saa += a * a;
                sbb += b * b;
            }
        }
        sab / (saa * sbb).sqrt()
    }

    #[test]
    fn unit_variance_and_gaussian_correlation() {
        for sigma in [3.0, 7.0, 16.0] {
            let (w, h) = (640, 480);
            let f = smooth_field(w, h, sigma, sigma, 5);
            let var = f.iter().map(|v| v * v).sum::<f64>() / f.len() as f64;
            assert!((var - 1.0).abs() < 0.15, "σ {sigma}: variance {var}");
            for k in [1usize, 5, 20] {
                let want = (-((k * k) as f64) / (4.0 * sigma * sigma)).exp();
                let got = lag_correlation(&f, w, h, k);
                assert!(
                    (got - want).abs() < 0.08,
                    "σ {sigma} lag {k}: {got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn same_seed_same_field() {
        assert_eq!(
            smooth_field(64, 48, 4.0, 2.0, 9),
            smooth_field(64, 48, 4.0, 2.0, 9)
        );
        assert_ne!(
            smooth_field(64, 48, 4.0, 2.0, 9),
            smooth_field(64, 48, 4.0, 2.0, 10)
        );
    }

    #[test]
    fn normal_cdf_known_values() {
        assert!((normal_cdf(0.0) - 0.5).abs() < 1e-7);
        assert!((normal_cdf(1.0) - 0.841_344_7).abs() < 1e-6);
        assert!((normal_cdf(-1.96) - 0.024_997_9).abs() < 1e-6);
    }
}
