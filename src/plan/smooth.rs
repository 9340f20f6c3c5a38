//! Corner blending of a free-space joint path into C² B-spline pieces.
//!
//! A shortcut path is a polyline: following it exactly means stopping at
//! every vertex. Here each edge gets control points along it, and each
//! interior vertex (a corner) has its two neighbours at distance r (the
//! blend radius) on the edges beside it. A cubic B-spline over these points
//! is exactly on the edge wherever four consecutive control points lie on
//! it, so the curve leaves the collision-checked polyline only for u within
//! one unit of a corner (inside the triangle of the corner and its two
//! neighbours). Each such blend is re-checked densely with the exact model;
//! a blend that collides is retried with a third of the radius, and if that
//! collides too the path is split there: the arm stops at the unblended
//! corner, and only there.

use super::spline::BSpline;
use super::validate::{check_path, VALIDATION_RESOLUTION};
use crate::robot::collision::ExactChecker;
use crate::robot::Robot;

/// How corners are blended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmoothOptions {
    /// Largest blend radius (joint-space distance from a corner to its
    /// neighbouring control points), radians; also the spacing of control
    /// points along an edge. 0 disables blending (stop at every corner).
    pub blend_radius: f64,
}

impl Default for SmoothOptions {
    fn default() -> Self {
        SmoothOptions { blend_radius: 0.15 }
    }
}

/// The smoothed path: pieces the arm traverses from rest to rest.
#[derive(Clone, Debug, PartialEq)]
pub struct Smoothed {
    pub pieces: Vec<BSpline>,
    /// Corners blended, and corners where the arm stops instead.
    pub blended: usize,
    pub stops: usize,
}

/// Joint-space distance.
fn dist(a: &[f64], b: &[f64]) -> f64 {
    super::edge::distance(a, b)
}

/// A polyline's control points, with the control index of each interior
/// vertex; `radius[i]` is the blend radius at vertex i (ends ignored).
fn controls(vertices: &[Vec<f64>], radius: &[f64], spacing: f64) -> (Vec<Vec<f64>>, Vec<usize>) {
    let m = vertices.len() - 1;
    let mut out = vec![vertices[0].clone()];
    let mut corner_index = Vec::new();
    for i in 0..m {
        let (a, b) = (&vertices[i], &vertices[i + 1]);
        let len = dist(a, b);
        let start = if i == 0 { 0.0 } else { radius[i] };
        let end = if i + 1 == m { 0.0 } else { radius[i + 1] };
        let span = (len - start - end).max(0.0);
        let count = ((span / spacing.max(1e-6)).ceil() as usize).max(2);
        let at = |d: f64| -> Vec<f64> {
            a.iter()
                .zip(b)
                .map(|(x, y)| x + (y - x) * d / len)
                .collect()
        };
        for k in 0..=count {
            let d = start + span * k as f64 / count as f64;
            if d > 1e-12 && d < len - 1e-12 {
                out.push(at(d));
            }
        }
        if i + 1 < m {
            corner_index.push(out.len());
        }
        out.push(b.clone());
    }
    (out, corner_index)
}

/// Whether the blend at control index `c` of `spline` is collision-free
/// (the curve for u ∈ [c − 1, c + 1], densely, with the exact model).
fn blend_free(robot: &Robot, exact: &ExactChecker, spline: &BSpline, c: usize) -> bool {
    const SAMPLES: usize = 32;
    let (lo, hi) = (
        (c as f64 - 1.0).max(0.0),
        (c as f64 + 1.0).min(spline.end()),
    );
    let mut q = Vec::new();
    let samples: Vec<Vec<f64>> = (0..=SAMPLES)
        .map(|k| {
            spline.position_into(lo + (hi - lo) * k as f64 / SAMPLES as f64, &mut q);
            q.clone()
        })
        .collect();
    check_path(robot, exact, &samples, VALIDATION_RESOLUTION).is_ok()
}

/// Blends `path` (a collision-checked polyline) into rest-to-rest pieces;
/// see the module docs. Duplicate vertices are dropped first.
pub fn smooth(
    robot: &Robot,
    exact: &ExactChecker,
    path: &[Vec<f64>],
    options: &SmoothOptions,
) -> Smoothed {
    let mut vertices: Vec<Vec<f64>> = Vec::with_capacity(path.len());
    for q in path {
        if vertices.last().is_none_or(|l| dist(l, q) > 1e-9) {
            vertices.push(q.clone());
        }
    }
    let mut result = Smoothed {
        pieces: Vec::new(),
        blended: 0,
        stops: 0,
    };
    if vertices.len() < 2 {
        return result;
    }
    let spacing = if options.blend_radius > 0.0 {
        options.blend_radius
    } else {
        0.15
    };
    // Radius per vertex: at most 40% of either neighbouring edge, so the
    // two control points on an edge never cross.
    let n = vertices.len();
    let mut radius = vec![0.0; n];
    for i in 1..n - 1 {
        let shorter =
            dist(&vertices[i - 1], &vertices[i]).min(dist(&vertices[i], &vertices[i + 1]));
        radius[i] = options.blend_radius.min(0.4 * shorter);
    }
    let mut stop = vec![options.blend_radius <= 0.0; n];
    let mut shrunk = vec![false; n];
    // Rounds: check every blend, shrink or split the failing ones, rebuild.
    loop {
        let mut changed = false;
        let mut pieces = Vec::new();
        let mut first = 0;
        for last in 1..n {
            if last < n - 1 && !stop[last] {
                continue;
            }
            let (ctrl, corners) = controls(&vertices[first..=last], &radius[first..=last], spacing);
            let Some(spline) = BSpline::from_controls(&ctrl) else {
                continue;
            };
            for (k, &c) in corners.iter().enumerate() {
                let v = first + 1 + k;
                if !blend_free(robot, exact, &spline, c) {
                    if shrunk[v] {
                        stop[v] = true;
                    } else {
                        shrunk[v] = true;
                        radius[v] /= 3.0;
                    }
                    changed = true;
                }
            }
            pieces.push(spline);
            first = last;
        }
        if !changed {
            result.pieces = pieces;
            break;
        }
    }
    result.stops = (1..n - 1).filter(|&i| stop[i]).count();
    result.blended = n - 2 - result.stops;
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corners_get_neighbours_at_the_blend_radius() {
        let v = vec![vec![0.0, 0.0], vec![1.0, 0.0], vec![1.0, 1.0]];
        let (ctrl, corners) = controls(&v, &[0.0, 0.2, 0.0], 0.3);
        assert_eq!(corners.len(), 1);
        let c = corners[0];
        assert_eq!(ctrl[c], vec![1.0, 0.0]);
        assert!((dist(&ctrl[c - 1], &ctrl[c]) - 0.2).abs() < 1e-12);
        assert!((dist(&ctrl[c + 1], &ctrl[c]) - 0.2).abs() < 1e-12);
        // Spacing along an edge never exceeds the requested one.
        assert!(ctrl.windows(2).all(|w| dist(&w[0], &w[1]) <= 0.3 + 1e-12));
        // Far from the corner the curve is on the edge; near it, off it.
        let s = BSpline::from_controls(&ctrl).unwrap();
        let on_edge = s.eval(c as f64 - 1.5).q;
        assert!(on_edge[1].abs() < 1e-12);
        let apex = s.eval(c as f64).q;
        assert!(apex[1] > 1e-3 && apex[0] < 1.0 - 1e-3);
    }
}
