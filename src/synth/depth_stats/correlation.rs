//! Spatial correlation of an image with gaps: how alike two values k
//! pixels apart along a row are.

/// Pearson correlation of `image[x, y]` and `image[x + k, y]` over every
/// pair where both are finite (NaN is a gap); NaN if fewer than two pairs
/// or no spread.
pub fn row_lag_correlation(image: &[f64], width: usize, k: usize) -> f64 {
    let (mut n, mut sa, mut sb, mut saa, mut sbb, mut sab) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    if width > k {
        for row in image.chunks_exact(width) {
            for (a, b) in row.iter().zip(&row[k..]) {
                if a.is_finite() && b.is_finite() {
                    n += 1.0;
                    sa += a;
                    sb += b;
                    saa += a * a;
                    sbb += b * b;
                    sab += a * b;
                }
            }
        }
    }
    if n < 2.0 {
        return f64::NAN;
    }
    let cov = sab / n - (sa / n) * (sb / n);
    let va = saa / n - (sa / n).powi(2);
    let vb = sbb / n - (sb / n).powi(2);
    if va <= 0.0 || vb <= 0.0 {
        return f64::NAN;
    }
    cov / (va * vb).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_ramp_is_fully_correlated_and_gaps_are_skipped() {
        let w = 50;
        let mut img: Vec<f64> = (0..w * 10).map(|i| (i % w) as f64).collect();
        img[3] = f64::NAN;
        assert!((row_lag_correlation(&img, w, 5) - 1.0).abs() < 1e-9);
    }

    #[test]
    fn alternating_rows_anticorrelate_and_degenerate_cases_are_nan() {
        let w = 40;
        let img: Vec<f64> = (0..w * 4)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        assert!((row_lag_correlation(&img, w, 1) + 1.0).abs() < 1e-9);
        assert!(row_lag_correlation(&img, w, 40).is_nan());
        assert!(row_lag_correlation(&vec![2.0; 80], w, 1).is_nan());
    }
}
