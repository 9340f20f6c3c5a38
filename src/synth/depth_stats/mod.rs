//! Table statistics of a depth image: how a camera's depth error on the
//! flat table looks, the figures `copac scene depth-stats` prints and the
//! synthetic depth model ([`crate::synth::depth_noise`]) is
//! calibrated against (docs/recordings.md has the real frames' range).
//!
//! Definitions, per camera, all in the camera frame:
//! - the table is the RANSAC plane of every pixel with depth, with a 1 cm
//!   band, refitted by least squares ([`residuals`]); its pixels are those
//!   within 1 cm of the refitted plane;
//! - table depth: the median depth (camera z) of the table pixels;
//! - residual: a table pixel's signed distance to the plane; residual std
//!   is their standard deviation, and the share off the plane is the share
//!   of table pixels farther than 3.5 mm from it;
//! - residual correlation at k px: the Pearson correlation of the residuals
//!   of every pair of table pixels k pixels apart along a row
//!   ([`correlation`]);
//! - no depth: the share of all the image's pixels without depth.

pub mod correlation;
pub mod residuals;

use crate::scene::SceneError;
use crate::sensor::camera::PinholeCamera;
use crate::sensor::observation::DepthImage;

/// Table band of the RANSAC fit and the refit (m).
pub const TABLE_BAND: f64 = 0.01;
/// A table pixel farther than this from the plane is "off the plane" (m).
pub const OFF_PLANE: f64 = 0.0035;
/// The lags of the residual correlation (px, along rows).
pub const LAGS: [usize; 3] = [1, 5, 20];
/// Fewest table pixels for the statistics to mean anything.
pub const MIN_TABLE_PIXELS: usize = 1000;

/// The table statistics of one depth image (SI: metres, shares 0–1).
#[derive(Clone, Debug, PartialEq)]
pub struct TableStats {
    /// Median depth of the table pixels (m).
    pub table_depth: f64,
    /// Table pixels over all pixels.
    pub table_share: f64,
    /// Standard deviation of the residuals (m).
    pub residual_std: f64,
    /// Share of table pixels farther than [`OFF_PLANE`] from the plane.
    pub off_plane: f64,
    /// Correlation of the residuals at each of [`LAGS`].
    pub correlation: [f64; 3],
    /// Share of all pixels without depth.
    pub no_depth: f64,
}

/// The table statistics of `depth` seen by `camera` (its intrinsics).
pub fn table_stats(camera: &PinholeCamera, depth: &DepthImage) -> Result<TableStats, SceneError> {
    let (w, h) = (depth.width as usize, depth.height as usize);
    if w * h == 0 || depth.data.len() != w * h {
        return Err(SceneError::invalid(format!(
            "depth image of {} values is not {w}×{h}",
            depth.data.len()
        )));
    }
    let fit = residuals::table_residuals(camera, depth, TABLE_BAND)?;
    let values: Vec<f64> = fit
        .residual
        .iter()
        .copied()
        .filter(|r| r.is_finite())
        .collect();
    if values.len() < MIN_TABLE_PIXELS {
        return Err(SceneError::invalid(format!(
            "only {} pixels on the table plane (need {MIN_TABLE_PIXELS})",
            values.len()
        )));
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let residual_std = (values.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / n).sqrt();
    let off = values.iter().filter(|r| r.abs() > OFF_PLANE).count();
    let mut depths = fit.table_depths;
    depths.sort_by(f64::total_cmp);
    let correlation = LAGS.map(|k| correlation::row_lag_correlation(&fit.residual, w, k));
    let missing = depth
        .data
        .iter()
        .filter(|d| !(d.is_finite() && **d > 0.0))
        .count();
    Ok(TableStats {
        table_depth: depths[depths.len() / 2],
        table_share: n / (w * h) as f64,
        residual_std,
        off_plane: off as f64 / n,
        correlation,
        no_depth: missing as f64 / (w * h) as f64,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::rng::Rng;
    use crate::synth::fields::smooth_field;
    use nalgebra::Isometry3;

    const W: usize = 320;
    const H: usize = 240;

    fn camera() -> PinholeCamera {
        PinholeCamera {
            name: "test".into(),
            width: W as u32,
            height: H as u32,
            fx: 300.0,
            fy: 300.0,
            cx: 160.0,
            cy: 120.0,
            base_from_camera: Isometry3::identity(),
        }
    }

    /// A wall facing the camera at `z` m plus `error` (m) per pixel; the
    /// first `holes` pixels have no depth, a 40×40 px box stands 10 cm out.
    fn wall(z: f64, error: &[f64], holes: usize) -> DepthImage {
        let mut data: Vec<f32> = error.iter().map(|e| (z + e) as f32).collect();
        for d in &mut data[..holes] {
            *d = f32::NAN;
        }
        for y in 100..140 {
            for x in 200..240 {
                data[y * W + x] = (z - 0.1) as f32;
            }
        }
        DepthImage {
            width: W as u32,
            height: H as u32,
            data,
        }
    }

    #[test]
    fn iid_noise_of_known_sigma() {
        let mut rng = Rng::new(4);
        let sigma = 0.002;
        let error: Vec<f64> = (0..W * H).map(|_| sigma * rng.normal()).collect();
        let s = table_stats(&camera(), &wall(0.7, &error, 3 * W)).unwrap();
        assert!((s.residual_std - sigma).abs() < 0.05 * sigma, "{s:?}");
        // P(|N| > 1.75σ) = 8.0%.
        assert!((s.off_plane - 0.080).abs() < 0.01, "{s:?}");
        for c in s.correlation {
            assert!(c.abs() < 0.03, "{s:?}");
        }
        assert!((s.table_depth - 0.7).abs() < 0.001, "{s:?}");
        assert!((s.no_depth - 3.0 / H as f64).abs() < 1e-9, "{s:?}");
        let table = (W * H - 3 * W - 1600) as f64 / (W * H) as f64;
        assert!((s.table_share - table).abs() < 0.002, "{s:?}");
    }

    #[test]
    fn a_smooth_field_is_correlated() {
        let sigma = 0.002;
        let field = smooth_field(W, H, 8.0, 8.0, 7);
        let error: Vec<f64> = field.iter().map(|f| sigma * f).collect();
        let s = table_stats(&camera(), &wall(0.7, &error, 0)).unwrap();
        // A Gaussian kernel of 8 px: exp(−k²/256).
        let want = [1.0f64, 25.0, 400.0].map(|k2| (-k2 / 256.0).exp());
        for (got, want) in s.correlation.iter().zip(want) {
            assert!((got - want).abs() < 0.08, "{s:?} vs {want}");
        }
        assert!(
            s.residual_std > 0.5 * sigma && s.residual_std < 1.3 * sigma,
            "{s:?}"
        );
    }

    #[test]
    fn a_tilted_exact_plane_has_no_residual() {
        // The plane z = 0.8 + 0.5·y: depth along each pixel's ray.
        let cam = camera();
        let data = (0..W * H)
            .map(|i| {
                let ry = ((i / W) as f64 - cam.cy) / cam.fy;
                (0.8 / (1.0 - 0.5 * ry)) as f32
            })
            .collect();
        let depth = DepthImage {
            width: W as u32,
            height: H as u32,
            data,
        };
        let s = table_stats(&cam, &depth).unwrap();
        assert!(s.residual_std < 1e-6 && s.off_plane == 0.0, "{s:?}");
        assert!((s.table_depth - 0.8).abs() < 0.002, "{s:?}");
        assert!((s.table_share - 1.0).abs() < 1e-9, "{s:?}");
    }

    #[test]
    fn no_plane_is_an_error() {
        let depth = DepthImage {
            width: W as u32,
            height: H as u32,
            data: vec![f32::NAN; W * H],
        };
        assert!(table_stats(&camera(), &depth).is_err());
        let short = DepthImage {
            width: W as u32,
            height: H as u32,
            data: vec![0.5; 10],
        };
        assert!(table_stats(&camera(), &short).is_err());
    }
}
