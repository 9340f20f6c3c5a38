//! Plane and line fitting: RANSAC planes with a least-squares refit, and
//! principal-axis lines.

use super::rng::Rng;
use nalgebra::{Matrix3, Point3, SymmetricEigen, Unit, Vector3};

/// Fewest RANSAC draws even when the first ones look perfect.
const MIN_RANSAC_DRAWS: usize = 20;

/// A fitted plane and how well it explains the points.
#[derive(Clone, Debug)]
pub struct PlaneFit {
    pub point: Point3<f64>,
    pub normal: Unit<Vector3<f64>>,
    /// Indices of the points within the threshold of the refitted plane.
    pub inliers: Vec<usize>,
}

/// Centroid and covariance eigen-decomposition of a point set.
pub fn principal_axes(
    points: &[Point3<f64>],
    idx: &[usize],
) -> Option<(Point3<f64>, SymmetricEigen<f64, nalgebra::U3>)> {
    if idx.len() < 3 {
        return None;
    }
    let n = idx.len() as f64;
    let mean = idx
        .iter()
        .fold(Vector3::zeros(), |a, &i| a + points[i].coords)
        / n;
    let mut cov = Matrix3::zeros();
    for &i in idx {
        let d = points[i].coords - mean;
        cov += d * d.transpose();
    }
    Some((Point3::from(mean), SymmetricEigen::new(cov / n)))
}

fn eigen_extreme(e: &SymmetricEigen<f64, nalgebra::U3>, largest: bool) -> Vector3<f64> {
    let mut k = 0;
    for i in 1..3 {
        let better = if largest {
            e.eigenvalues[i] > e.eigenvalues[k]
        } else {
            e.eigenvalues[i] < e.eigenvalues[k]
        };
        if better {
            k = i;
        }
    }
    e.eigenvectors.column(k).into_owned()
}

/// Least-squares plane through the indexed points (smallest principal axis).
pub fn fit_plane(
    points: &[Point3<f64>],
    idx: &[usize],
) -> Option<(Point3<f64>, Unit<Vector3<f64>>)> {
    let (c, e) = principal_axes(points, idx)?;
    Unit::try_new(eigen_extreme(&e, false), 1e-12).map(|n| (c, n))
}

/// Principal line through the indexed points: centroid and direction.
pub fn fit_line(
    points: &[Point3<f64>],
    idx: &[usize],
) -> Option<(Point3<f64>, Unit<Vector3<f64>>)> {
    let (c, e) = principal_axes(points, idx)?;
    Unit::try_new(eigen_extreme(&e, true), 1e-12).map(|d| (c, d))
}

/// RANSAC plane: up to `iterations` random triples (fewer once the best
/// consensus makes a better one unlikely), the largest consensus set
/// within `threshold` metres wins, then a least-squares refit on it and a
/// final inlier pass. `accept` can reject candidate normals (e.g. the
/// table must be roughly horizontal). Deterministic for a given `seed`.
pub fn ransac_plane(
    points: &[Point3<f64>],
    threshold: f64,
    iterations: usize,
    seed: u64,
    accept: impl Fn(&Unit<Vector3<f64>>) -> bool,
) -> Option<PlaneFit> {
    let n = points.len();
    if n < 3 {
        return None;
    }
    // Score on a subsample: counts are what matter, not every point.
    let stride = (n / 1500).max(1);
    let sample: Vec<usize> = (0..n).step_by(stride).collect();
    let mut rng = Rng::new(seed);
    let mut best: Option<(usize, Point3<f64>, Unit<Vector3<f64>>)> = None;
    // Adaptive stop: enough draws that an all-inlier triple was drawn with
    // 99.9% probability at the best inlier fraction seen so far.
    let mut needed = iterations;
    let mut k = 0;
    while k < needed.min(iterations) {
        k += 1;
        let (a, b, c) = (
            points[rng.below(n)],
            points[rng.below(n)],
            points[rng.below(n)],
        );
        let Some(normal) = Unit::try_new((b - a).cross(&(c - a)), 1e-12) else {
            continue;
        };
        if !accept(&normal) {
            continue;
        }
        let count = sample
            .iter()
            .filter(|&&i| (points[i] - a).dot(&normal).abs() <= threshold)
            .count();
        if best.as_ref().is_none_or(|b| count > b.0) {
            best = Some((count, a, normal));
            let w = count as f64 / sample.len() as f64;
            let miss = 1.0 - w * w * w;
            if miss <= 1e-12 {
                needed = MIN_RANSAC_DRAWS;
            } else if miss < 1.0 {
                needed = ((0.001f64.ln() / miss.ln()).ceil() as usize).max(MIN_RANSAC_DRAWS);
            }
        }
    }
    let (_, p0, n0) = best?;
    let first: Vec<usize> = (0..n)
        .filter(|&i| (points[i] - p0).dot(&n0).abs() <= threshold)
        .collect();
    let (mut point, mut normal) = fit_plane(points, &first).unwrap_or((p0, n0));
    // Tighten once: points at the edge of the band (e.g. a strip of a side
    // face next to the top face) tilt a least-squares fit.
    let tight: Vec<usize> = (0..n)
        .filter(|&i| (points[i] - point).dot(&normal).abs() <= threshold * 0.5)
        .collect();
    if tight.len() >= 3 && tight.len() * 2 >= first.len() {
        if let Some((p, nn)) = fit_plane(points, &tight) {
            point = p;
            normal = nn;
        }
    }
    if normal.dot(&n0) < 0.0 {
        normal = -normal;
    }
    let inliers: Vec<usize> = (0..n)
        .filter(|&i| (points[i] - point).dot(&normal).abs() <= threshold)
        .collect();
    Some(PlaneFit {
        point,
        normal,
        inliers,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ransac_finds_plane_among_outliers() {
        let mut rng = Rng::new(1);
        let mut pts = Vec::new();
        for _ in 0..800 {
            pts.push(Point3::new(
                rng.range(0.0, 1.0),
                rng.range(0.0, 1.0),
                0.1 + 0.001 * rng.normal(),
            ));
        }
        for _ in 0..400 {
            pts.push(Point3::new(
                rng.range(0.0, 1.0),
                rng.range(0.0, 1.0),
                rng.range(0.2, 0.6),
            ));
        }
        let fit = ransac_plane(&pts, 0.005, 200, 3, |_| true).unwrap();
        assert!(fit.normal.z.abs() > 0.999, "{:?}", fit.normal);
        assert!((fit.point.z - 0.1).abs() < 0.002);
        assert!(fit.inliers.len() >= 790 && fit.inliers.len() < 900);
    }
}
