//! The table plane of one depth image and every pixel's distance to it.

use crate::perception::plane::ransac_plane;
use crate::scene::SceneError;
use crate::sensor::camera::PinholeCamera;
use crate::sensor::observation::DepthImage;
use nalgebra::Point3;

/// RANSAC draws for the table plane, and the seed (deterministic).
const RANSAC_DRAWS: usize = 1000;
const RANSAC_SEED: u64 = 20;

/// The table plane's residuals.
pub struct TableResiduals {
    /// Per pixel (row-major): signed distance to the plane (m) of a table
    /// pixel, NaN elsewhere.
    pub residual: Vec<f64>,
    /// Depth (camera z, m) of every table pixel.
    pub table_depths: Vec<f64>,
}

/// Back-projects every pixel with depth, fits the table plane (RANSAC in a
/// `band`, least-squares refit) and measures each pixel within `band` of it.
pub fn table_residuals(
    camera: &PinholeCamera,
    depth: &DepthImage,
    band: f64,
) -> Result<TableResiduals, SceneError> {
    let w = depth.width as usize;
    let mut pixels = Vec::new();
    let mut points = Vec::new();
    for (i, &d) in depth.data.iter().enumerate() {
        if d.is_finite() && d > 0.0 {
            let z = d as f64;
            let (u, v) = ((i % w) as f64, (i / w) as f64);
            pixels.push(i);
            points.push(Point3::new(
                (u - camera.cx) / camera.fx * z,
                (v - camera.cy) / camera.fy * z,
                z,
            ));
        }
    }
    let fit =
        ransac_plane(&points, band, RANSAC_DRAWS, RANSAC_SEED, |_| true).ok_or_else(|| {
            SceneError::invalid(format!(
                "no plane in the {} pixels with depth",
                points.len()
            ))
        })?;
    let mut residual = vec![f64::NAN; depth.data.len()];
    let mut table_depths = Vec::with_capacity(fit.inliers.len());
    for &k in &fit.inliers {
        residual[pixels[k]] = (points[k] - fit.point).dot(&fit.normal);
        table_depths.push(points[k].z);
    }
    Ok(TableResiduals {
        residual,
        table_depths,
    })
}
