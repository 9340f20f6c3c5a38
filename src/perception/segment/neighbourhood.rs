//! Passes over a depth or mask image that look at each pixel's 3×3
//! neighbourhood: flying pixels at depth edges and 3×3 box counts, each
//! taken separably (rows, then columns) so the passes vectorise.

/// Pixels caught between the two sides of a depth edge ("flying pixels"):
/// a stereo camera mixes the near and the far depth there, which puts
/// points in the empty space between two objects and glues them. A pixel
/// is flying when its 3×3 neighbourhood holds both a pixel nearer and a
/// pixel farther than it by more than `jump`·z. It then counts as a hole,
/// which masks fill from the colour image.
pub fn flying_pixels(depth: &[f32], w: usize, jump: f64) -> Vec<bool> {
    let n = depth.len();
    let h = n / w.max(1);
    let mut out = vec![false; n];
    if jump <= 0.0 || w < 3 || h < 3 {
        return out;
    }
    // "Some neighbour nearer than z − t" is "the nearest measured
    // neighbour is": a 3×3 min and max of the measured depths, taken
    // separably (rows, then columns, the columns fused into the test).
    // The centre may join them, as it is neither nearer nor farther than
    // itself.
    let measured = |d: f32| d.is_finite() && d > 0.0;
    let (row_min, row_max) = row_extremes(depth, w);
    let jump = jump as f32;
    for y in 1..h - 1 {
        let r = y * w;
        let (min_up, min_mid, min_down) = three_rows(&row_min, r, w);
        let (max_up, max_mid, max_down) = three_rows(&row_max, r, w);
        let (z_row, out_row) = (&depth[r..r + w], &mut out[r..r + w]);
        for x in 1..w - 1 {
            let z = z_row[x];
            let nearest = least(least(min_up[x], min_mid[x]), min_down[x]);
            let farthest = greatest(greatest(max_up[x], max_mid[x]), max_down[x]);
            let t = jump * z;
            out_row[x] = measured(z) && nearest < z - t && farthest > z + t;
        }
    }
    out
}

/// The row above the one starting at `r`, that row, and the row below.
fn three_rows(v: &[f32], r: usize, w: usize) -> (&[f32], &[f32], &[f32]) {
    (&v[r - w..r], &v[r..r + w], &v[r + w..r + 2 * w])
}

/// The lesser of two depths that are never NaN.
fn least(a: f32, b: f32) -> f32 {
    if a < b {
        a
    } else {
        b
    }
}

/// The greater of two depths that are never NaN.
fn greatest(a: f32, b: f32) -> f32 {
    if a > b {
        a
    } else {
        b
    }
}

/// Per pixel, the least and the greatest measured depth of it and its
/// left and right neighbours (±∞ where none is measured, and in the first
/// and last column). Unmeasured depths become ±∞ so they never win; with
/// no NaN left, `<` is min and `>` is max (in any order), and the pass
/// vectorises.
fn row_extremes(depth: &[f32], w: usize) -> (Vec<f32>, Vec<f32>) {
    let measured = |d: f32| d.is_finite() && d > 0.0;
    let lo = |d: f32| if measured(d) { d } else { f32::INFINITY };
    let hi = |d: f32| if measured(d) { d } else { f32::NEG_INFINITY };
    let mut row_min = vec![f32::INFINITY; depth.len()];
    let mut row_max = vec![f32::NEG_INFINITY; depth.len()];
    let rows = row_min
        .chunks_exact_mut(w)
        .zip(row_max.chunks_exact_mut(w))
        .zip(depth.chunks_exact(w));
    for ((mins, maxs), d) in rows {
        let inner = mins[1..w - 1].iter_mut().zip(&mut maxs[1..w - 1]);
        for ((lo_out, hi_out), win) in inner.zip(d.windows(3)) {
            *lo_out = least(least(lo(win[0]), lo(win[1])), lo(win[2]));
            *hi_out = greatest(greatest(hi(win[0]), hi(win[1])), hi(win[2]));
        }
    }
    (row_min, row_max)
}

/// `f` of each pixel's left neighbour, itself and its right neighbour, in
/// a row-major image `w` wide (`edge` in the first and last column).
fn rows_of_three<T: Copy>(v: &[T], w: usize, edge: T, f: impl Fn(T, T, T) -> T) -> Vec<T> {
    let mut out = vec![edge; v.len()];
    for (o, r) in out.chunks_exact_mut(w).zip(v.chunks_exact(w)) {
        let (left, mid, right) = (&r[..w - 2], &r[1..w - 1], &r[2..]);
        for (((o, &a), &b), &c) in o[1..w - 1].iter_mut().zip(left).zip(mid).zip(right) {
            *o = f(a, b, c);
        }
    }
    out
}

/// `f` of each pixel's upper neighbour, itself and its lower neighbour
/// (`edge` in the first and last row).
fn columns_of_three<T: Copy>(v: &[T], w: usize, edge: T, f: impl Fn(T, T, T) -> T) -> Vec<T> {
    let n = v.len();
    let mut out = vec![edge; n];
    if n < 3 * w {
        return out;
    }
    let (up, mid, down) = (&v[..n - 2 * w], &v[w..n - w], &v[2 * w..]);
    for (((o, &a), &b), &c) in out[w..n - w].iter_mut().zip(up).zip(mid).zip(down) {
        *o = f(a, b, c);
    }
    out
}

/// Sum of `ones` (0 or 1 per pixel) over each interior pixel's 3×3
/// neighbourhood in a row-major image `w` wide, rows then columns (the
/// border stays 0).
pub fn box_count(ones: &[u8], w: usize) -> Vec<u8> {
    if w < 3 || ones.len() < 3 * w {
        return vec![0; ones.len()];
    }
    let rows = rows_of_three(ones, w, 0, |a, b, c| a + b + c);
    let mut out = columns_of_three(&rows, w, 0, |a, b, c| a + b + c);
    for r in out.chunks_exact_mut(w) {
        r[0] = 0;
        r[w - 1] = 0;
    }
    out
}

/// The 4-neighbours of pixel `i` in a row-major image `w` × `h`.
pub fn four_neighbours(i: usize, w: usize, h: usize) -> impl Iterator<Item = usize> {
    let (x, y) = (i % w, i / w);
    [
        (x > 0).then(|| i - 1),
        (x + 1 < w).then(|| i + 1),
        (y > 0).then(|| i - w),
        (y + 1 < h).then(|| i + w),
    ]
    .into_iter()
    .flatten()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::rng::Rng;

    /// Depth with steps, holes (0, NaN, ∞) and noise: every case of the
    /// neighbourhood tests.
    fn rough_depth(rng: &mut Rng, w: usize, h: usize) -> Vec<f32> {
        (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                let u = rng.range(0.0, 1.0);
                if u < 0.05 {
                    [0.0, f32::NAN, f32::INFINITY, -1.0][(u * 80.0) as usize % 4]
                } else {
                    // Three levels: where they meet, a pixel has both.
                    let step = 0.3 * ((x / 7 + y / 5) % 3) as f64;
                    (0.7 + step + 0.01 * rng.normal()) as f32
                }
            })
            .collect()
    }

    /// The direct form: every pixel asks its 8 neighbours.
    fn flying_direct(depth: &[f32], w: usize, jump: f64) -> Vec<bool> {
        let h = depth.len() / w;
        let mut out = vec![false; depth.len()];
        for y in 1..h - 1 {
            for x in 1..w - 1 {
                let i = y * w + x;
                let z = depth[i];
                if !(z.is_finite() && z > 0.0) {
                    continue;
                }
                let t = jump as f32 * z;
                let (mut nearer, mut farther) = (false, false);
                for j in [
                    i - w - 1,
                    i - w,
                    i - w + 1,
                    i - 1,
                    i + 1,
                    i + w - 1,
                    i + w,
                    i + w + 1,
                ] {
                    let d = depth[j];
                    if d.is_finite() && d > 0.0 {
                        nearer |= d < z - t;
                        farther |= d > z + t;
                    }
                }
                out[i] = nearer && farther;
            }
        }
        out
    }

    #[test]
    fn flying_pixels_by_min_and_max_agree_with_asking_every_neighbour() {
        let mut rng = Rng::new(7);
        for (w, h, jump) in [
            (64, 48, 0.012),
            (3, 3, 0.012),
            (17, 5, 0.2),
            (40, 30, 0.0005),
        ] {
            let depth = rough_depth(&mut rng, w, h);
            let fast = flying_pixels(&depth, w, jump);
            assert_eq!(fast, flying_direct(&depth, w, jump), "{w}×{h}, jump {jump}");
            if w >= 40 {
                assert!(
                    fast.iter().any(|&f| f),
                    "{w}×{h}: the steps make flying pixels"
                );
            }
        }
    }

    #[test]
    fn box_count_is_the_3x3_sum() {
        let mut rng = Rng::new(8);
        for (w, h) in [(31, 23), (3, 3), (3, 8), (2, 5)] {
            let ones: Vec<u8> = (0..w * h)
                .map(|_| (rng.range(0.0, 1.0) < 0.4) as u8)
                .collect();
            let counts = box_count(&ones, w);
            for y in 1..h.saturating_sub(1) {
                for x in 1..w.saturating_sub(1) {
                    let direct: u8 = (y - 1..=y + 1)
                        .flat_map(|b| (x - 1..=x + 1).map(move |a| (a, b)))
                        .map(|(a, b)| ones[b * w + a])
                        .sum();
                    assert_eq!(counts[y * w + x], direct, "{w}×{h} at ({x}, {y})");
                }
            }
        }
    }
}
