//! Bilinear resampling between a camera's resolution and a model's: the
//! colour image into the model's fixed input size, the mask logits back to
//! the camera. Pixel centres are aligned (`align_corners = false`, as in
//! PyTorch's `interpolate` and SAM's post-processing); edges are clamped.

use crate::sensor::observation::RgbImage;

/// Source coordinate of destination pixel `i` (centre-aligned), clamped.
fn source(i: usize, from: usize, to: usize) -> (usize, usize, f32) {
    let s = ((i as f32 + 0.5) * from as f32 / to as f32 - 0.5).max(0.0);
    let i0 = (s.floor() as usize).min(from - 1);
    let i1 = (i0 + 1).min(from - 1);
    (i0, i1, s - i0 as f32)
}

/// `src` (`sw`×`sh`, row-major) sampled bilinearly at `dw`×`dh`. Empty
/// sizes give an empty image.
pub fn bilinear(src: &[f32], sw: usize, sh: usize, dw: usize, dh: usize) -> Vec<f32> {
    if sw == 0 || sh == 0 || src.len() < sw * sh {
        return Vec::new();
    }
    if (sw, sh) == (dw, dh) {
        return src[..sw * sh].to_vec();
    }
    let xs: Vec<(usize, usize, f32)> = (0..dw).map(|x| source(x, sw, dw)).collect();
    let mut out = Vec::with_capacity(dw * dh);
    for y in 0..dh {
        let (y0, y1, fy) = source(y, sh, dh);
        let (r0, r1) = (&src[y0 * sw..(y0 + 1) * sw], &src[y1 * sw..(y1 + 1) * sw]);
        for &(x0, x1, fx) in &xs {
            let top = r0[x0] + (r0[x1] - r0[x0]) * fx;
            let bottom = r1[x0] + (r1[x1] - r1[x0]) * fx;
            out.push(top + (bottom - top) * fy);
        }
    }
    out
}

/// One destination index's source indices and weights along one axis.
pub type Taps = Vec<(usize, f32)>;

/// Bilinear taps (centre-aligned, clamped) from `from` samples to `to`.
pub fn axis(from: usize, to: usize) -> Vec<Taps> {
    (0..to)
        .map(|i| {
            let (i0, i1, f) = source(i, from, to);
            if i0 == i1 || f == 0.0 {
                vec![(i0, 1.0)]
            } else {
                vec![(i0, 1.0 - f), (i1, f)]
            }
        })
        .collect()
}

/// `outer` after `inner`: taps from `inner`'s source straight to
/// `outer`'s destination (the two resamplings in one).
pub fn compose(inner: &[Taps], outer: &[Taps]) -> Vec<Taps> {
    outer
        .iter()
        .map(|taps| {
            let mut out: Taps = Vec::new();
            for &(j, w) in taps {
                for &(k, v) in &inner[j] {
                    match out.iter_mut().find(|t| t.0 == k) {
                        Some(t) => t.1 += w * v,
                        None => out.push((k, w * v)),
                    }
                }
            }
            out
        })
        .collect()
}

/// `src` (`sw` wide, `ys`-source rows) resampled by separable taps: `xs`
/// per destination column, `ys` per destination row.
pub fn separable(src: &[f32], sw: usize, xs: &[Taps], ys: &[Taps]) -> Vec<f32> {
    let rows = src.len() / sw.max(1);
    let mut needed = vec![false; rows];
    for taps in ys {
        for &(r, _) in taps {
            if r < rows {
                needed[r] = true;
            }
        }
    }
    let mut across: Vec<Vec<f32>> = vec![Vec::new(); rows];
    for (r, row) in across.iter_mut().enumerate().filter(|(r, _)| needed[*r]) {
        let line = &src[r * sw..(r + 1) * sw];
        *row = xs
            .iter()
            .map(|t| t.iter().map(|&(x, w)| line[x] * w).sum())
            .collect();
    }
    let mut out = Vec::with_capacity(xs.len() * ys.len());
    for taps in ys {
        for x in 0..xs.len() {
            out.push(taps.iter().map(|&(r, w)| across[r][x] * w).sum());
        }
    }
    out
}

/// The model input: `rgb` as f32 planes R, G, B (value / 255) at `w`×`h`.
pub fn rgb_planes(rgb: &RgbImage, w: usize, h: usize) -> Vec<f32> {
    let (sw, sh) = (rgb.width as usize, rgb.height as usize);
    let mut out = Vec::with_capacity(3 * w * h);
    for c in 0..3 {
        let plane: Vec<f32> = rgb
            .data
            .chunks_exact(3)
            .map(|px| px[c] as f32 / 255.0)
            .collect();
        out.extend(bilinear(&plane, sw, sh, w, h));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn upsampling_keeps_the_values_at_the_borders_and_interpolates_inside() {
        // 2×1 → 4×1: centres at 0.25 and 0.75 of a source pixel.
        let up = bilinear(&[0.0, 4.0], 2, 1, 4, 1);
        assert_eq!(up, vec![0.0, 1.0, 3.0, 4.0]);
        // A sign change stays where it was: logit > 0 on the right half.
        let up = bilinear(&[-1.0, 1.0], 2, 1, 8, 1);
        let positive: Vec<bool> = up.iter().map(|v| *v > 0.0).collect();
        assert_eq!(
            positive,
            [false, false, false, false, true, true, true, true]
        );
    }

    #[test]
    fn the_rgb_planes_are_channel_first_and_scaled_to_one() {
        let rgb = RgbImage {
            width: 2,
            height: 1,
            data: vec![255, 0, 51, 0, 255, 102],
        };
        let close = |a: Vec<f32>, b: &[f32]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-6)
        };
        assert!(close(
            rgb_planes(&rgb, 2, 1),
            &[1.0, 0.0, 0.0, 1.0, 0.2, 0.4]
        ));
        // Downsampled to one pixel: the mean of the two.
        assert!(close(rgb_planes(&rgb, 1, 1), &[0.5, 0.5, 0.3]));
        assert!(bilinear(&[], 0, 0, 3, 3).is_empty());
    }

    #[test]
    fn composed_taps_are_the_two_resamplings_in_one() {
        // 2 → 4 → 3 along x: the same as resampling twice.
        let src = [0.0, 4.0, 8.0, 2.0];
        let twice = bilinear(&bilinear(&src, 2, 2, 4, 2), 4, 2, 3, 2);
        let xs = compose(&axis(2, 4), &axis(4, 3));
        let ys = axis(2, 2);
        let once = separable(&src, 2, &xs, &ys);
        assert_eq!(once.len(), 6);
        for (a, b) in once.iter().zip(&twice) {
            assert!((a - b).abs() < 1e-6, "{once:?} {twice:?}");
        }
        // Rows averaged (2 → 1), then 2 → 4 by hand: [4, 3] becomes
        // 4, 3.75, 3.25, 3.
        let up = separable(&src, 2, &axis(2, 4), &axis(2, 1));
        assert_eq!(up, vec![4.0, 3.75, 3.25, 3.0]);
    }
}
