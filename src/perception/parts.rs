//! The paper's part model (appendix, Part Modeling) for one part's mask.
//!
//! Thresholds (all in [`super::PerceptionOptions`]):
//! - a mask under `min_mask_pixels` (200 px, the paper's) in its best view
//!   is dropped with a warning; so is a part with fewer than
//!   `min_depth_points` valid depth measurements (holes);
//! - the minimum-area rectangle decides the kind: aspect ratio >
//!   `vector_aspect` (3) makes a **vector**, anything else a **surface**.
//!   The paper measures it on the image mask, so an obliquely seen drawer
//!   front or pair of lenses turns "slender"; copac measures it on the
//!   part's fused points in their own best-fit plane (an orthographic view
//!   facing the part, 2%/98% quantile extents against stray depth), which
//!   gives the same answer for a camera facing the part and does not
//!   depend on where the cameras stand;
//! - a part that fails the aspect rule is a vector all the same when
//!   `vector_line_share` (60%) of its points lie within
//!   `surface_threshold` of one line and pass the rule by themselves (a
//!   proposal of a slender rod that took in a piece of its neighbour); it
//!   is modeled on those points, with a warning;
//! - vector: a principal-axis line through the part's base-frame points
//!   (fused over cameras), refitted after dropping points more than
//!   max(3 × median residual, 5 mm) off the line; the end points are the
//!   1st/99th percentiles along the line, each pulled in by
//!   `endpoint_pull` (5%) of the length; the head is the end farther from
//!   the robot (horizontal distance from the base z axis);
//! - surface: RANSAC plane with `surface_threshold` (5 mm), center = mean
//!   of the inliers, normal flipped to face the best view's camera; under
//!   `surface_min_inlier_ratio` (50%) of points on the plane the part is
//!   dropped as non-planar, under 70% it is kept with a warning.

use super::plane::{fit_line, principal_axes, ransac_plane};
use super::rect::min_area_rect_points;
use super::PerceptionOptions;
use crate::scene::model::PartGeometry;
use nalgebra::{Point3, Unit, Vector3};

/// The inputs for one part: its mask in the best view, and its points.
pub struct PartInput<'a> {
    pub name: &'a str,
    /// Pixel coordinates of the mask in the best view.
    pub pixels: &'a [(u32, u32)],
    /// Base-frame points of the mask over all views.
    pub points: &'a [Point3<f64>],
    /// Index of the view each point came from.
    pub point_views: &'a [u16],
    /// Optical centers of all views' cameras (base frame).
    pub camera_centers: &'a [Point3<f64>],
    /// The best view (most mask pixels).
    pub best_view: usize,
}

/// What modeling decided for one part.
#[derive(Clone, Debug, PartialEq)]
pub struct PartModel {
    pub geometry: Option<PartGeometry>,
    /// Min-area rectangle aspect ratio in the best view.
    pub aspect: f64,
    /// Fraction of points on the fitted plane (surfaces) or line (vectors).
    pub inlier_ratio: f64,
    pub warnings: Vec<String>,
}

fn dropped(aspect: f64, warning: String) -> PartModel {
    PartModel {
        geometry: None,
        aspect,
        inlier_ratio: 0.0,
        warnings: vec![warning],
    }
}

/// Models one part; a bad part gives `geometry: None` and a warning.
pub fn model_part(input: &PartInput, opts: &PerceptionOptions) -> PartModel {
    let name = input.name;
    if input.pixels.len() < opts.min_mask_pixels {
        return dropped(
            0.0,
            format!(
                "part {name}: mask has {} px in its best view, under the {} px minimum; dropped",
                input.pixels.len(),
                opts.min_mask_pixels
            ),
        );
    }
    let aspect = shape_aspect(input.points);
    if input.points.len() < opts.min_depth_points {
        return dropped(
            aspect,
            format!(
                "part {name}: only {} valid depth points under its {} px mask (depth holes); dropped",
                input.points.len(),
                input.pixels.len()
            ),
        );
    }
    if aspect > opts.vector_aspect {
        return model_vector(input, aspect, opts);
    }
    if let Some(line) = dominant_line(input.points, opts) {
        let (share, line_aspect) = (line.share, line.aspect);
        let points: Vec<Point3<f64>> = line.inliers.iter().map(|&i| input.points[i]).collect();
        let views: Vec<u16> = line
            .inliers
            .iter()
            .filter_map(|&i| input.point_views.get(i).copied())
            .collect();
        let on_line = PartInput {
            points: &points,
            point_views: &views,
            ..*input
        };
        let mut model = model_vector(&on_line, line_aspect, opts);
        if model.geometry.is_some() {
            model.inlier_ratio *= share;
            model.warnings.push(format!(
                "part {name}: aspect {aspect:.1} as a whole, but {:.0}% of its points lie along one line (aspect {line_aspect:.1}); modeled as a vector on them",
                share * 100.0
            ));
            return model;
        }
    }
    model_surface(input, aspect, opts)
}

/// Points of a part that lie along one line, and how they pass the aspect rule.
struct Line {
    inliers: Vec<usize>,
    /// Their share of all the part's points.
    share: f64,
    aspect: f64,
}

/// The line most of a part's points lie along (within `surface_threshold`),
/// when at least `vector_line_share` of them do and they pass the aspect
/// rule by themselves: a slender rod with a stray piece of a neighbour in
/// its mask (a glasses bridge with the root of a temple) whose rectangle
/// as a whole is wide. RANSAC over point pairs, deterministic per seed.
fn dominant_line(points: &[Point3<f64>], opts: &PerceptionOptions) -> Option<Line> {
    if points.len() < 2 {
        return None;
    }
    // 300 points tell a 60% share within a few percent; the full set refits.
    let step = (points.len() / 300).max(1);
    let sample: Vec<usize> = (0..points.len()).step_by(step).collect();
    let band = opts.surface_threshold;
    let off_line = |p: &Point3<f64>, c: &Point3<f64>, d: &Unit<Vector3<f64>>| {
        let v = p - c;
        (v - d.as_ref() * v.dot(d)).norm()
    };
    let mut rng = super::rng::Rng::new(opts.seed);
    let mut best: Option<(usize, Point3<f64>, Unit<Vector3<f64>>)> = None;
    // A pair on a line holding 60% is drawn with odds 0.36: 64 draws miss
    // it with odds 3e-13.
    for _ in 0..opts.ransac_iterations.min(64) {
        let (a, b) = (
            points[sample[rng.below(sample.len())]],
            points[sample[rng.below(sample.len())]],
        );
        // Pairs closer than a rod's width say nothing about its direction.
        let Some(d) = Unit::try_new(b - a, 4.0 * band) else {
            continue;
        };
        let count = sample
            .iter()
            .filter(|&&i| off_line(&points[i], &a, &d) <= band)
            .count();
        if best.as_ref().is_none_or(|(n, _, _)| count > *n) {
            best = Some((count, a, d));
        }
    }
    let (count, a, d) = best?;
    if (count as f64) < opts.vector_line_share * sample.len() as f64 {
        return None;
    }
    let near: Vec<usize> = (0..points.len())
        .filter(|&i| off_line(&points[i], &a, &d) <= band)
        .collect();
    let (c, d) = fit_line(points, &near)?;
    let inliers: Vec<usize> = (0..points.len())
        .filter(|&i| off_line(&points[i], &c, &d) <= band)
        .collect();
    let share = inliers.len() as f64 / points.len() as f64;
    let on_line: Vec<Point3<f64>> = inliers.iter().map(|&i| points[i]).collect();
    let aspect = shape_aspect(&on_line);
    (share >= opts.vector_line_share && aspect > opts.vector_aspect).then_some(Line {
        inliers,
        share,
        aspect,
    })
}

/// Aspect ratio of the points' minimum-area rectangle in the plane of
/// their two major principal axes.
fn shape_aspect(all: &[Point3<f64>]) -> f64 {
    // A thousand points pin the shape down; more only cost time.
    let step = (all.len() / 1000).max(1);
    let points: Vec<Point3<f64>> = all.iter().step_by(step).copied().collect();
    let points = points.as_slice();
    let idx: Vec<usize> = (0..points.len()).collect();
    let Some((c, e)) = principal_axes(points, &idx) else {
        return 1.0;
    };
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| e.eigenvalues[b].total_cmp(&e.eigenvalues[a]));
    let (u, v) = (
        e.eigenvectors.column(order[0]).into_owned(),
        e.eigenvectors.column(order[1]).into_owned(),
    );
    let flat: Vec<(f64, f64)> = points
        .iter()
        .map(|p| ((p - c).dot(&u), (p - c).dot(&v)))
        .collect();
    min_area_rect_points(&flat, 0.02).map_or(1.0, |r| r.aspect())
}

/// The `q` quantile of `values` (reorders them; O(n) selection).
pub fn quantile(values: &mut [f64], q: f64) -> f64 {
    let i = (((values.len() - 1) as f64 * q).round() as usize).min(values.len() - 1);
    *values.select_nth_unstable_by(i, f64::total_cmp).1
}

fn model_vector(input: &PartInput, aspect: f64, opts: &PerceptionOptions) -> PartModel {
    let pts = input.points;
    let all: Vec<usize> = (0..pts.len()).collect();
    let Some((c0, d0)) = fit_line(pts, &all) else {
        return dropped(
            aspect,
            format!("part {}: points are degenerate; dropped", input.name),
        );
    };
    let residual = |i: usize, c: &Point3<f64>, d: &Unit<Vector3<f64>>| {
        let v = pts[i] - c;
        (v - d.as_ref() * v.dot(d)).norm()
    };
    let mut res: Vec<f64> = all.iter().map(|&i| residual(i, &c0, &d0)).collect();
    let cut = (3.0 * quantile(&mut res, 0.5)).max(0.005);
    let kept: Vec<usize> = all
        .iter()
        .copied()
        .filter(|&i| residual(i, &c0, &d0) <= cut)
        .collect();
    let (c, d) = fit_line(pts, &kept).unwrap_or((c0, d0));
    let mut t: Vec<f64> = kept.iter().map(|&i| (pts[i] - c).dot(&d)).collect();
    let (t0, t1) = (quantile(&mut t, 0.01), quantile(&mut t, 0.99));
    let pull = (t1 - t0) * opts.endpoint_pull;
    let (a, b) = (c + d.as_ref() * (t0 + pull), c + d.as_ref() * (t1 - pull));
    let mut warnings = Vec::new();
    let length = (b - a).norm();
    if length < 0.01 {
        return dropped(
            aspect,
            format!(
                "part {}: slender mask (aspect {aspect:.1}) but only {:.1} cm long in 3D; dropped",
                input.name,
                length * 100.0
            ),
        );
    }
    let inlier_ratio = kept.len() as f64 / pts.len() as f64;
    if inlier_ratio < 0.5 {
        warnings.push(format!(
            "part {}: only {:.0}% of its points lie on the fitted line; the vector may be unreliable",
            input.name,
            inlier_ratio * 100.0
        ));
    }
    let horizontal = |p: &Point3<f64>| p.x.hypot(p.y);
    let (tail, head) = if horizontal(&b) >= horizontal(&a) {
        (a, b)
    } else {
        (b, a)
    };
    PartModel {
        geometry: Some(PartGeometry::Vector { tail, head }),
        aspect,
        inlier_ratio,
        warnings,
    }
}

/// Mean of the inliers weighted by the surface area each pixel covers
/// (range² / |cos incidence|): an unweighted mean leans towards the camera,
/// where perspective packs more pixels into the same area.
fn area_weighted_center(
    input: &PartInput,
    inliers: &[usize],
    normal: &Unit<Vector3<f64>>,
) -> Point3<f64> {
    let (mut sum, mut total) = (Vector3::zeros(), 0.0);
    for &i in inliers {
        let p = input.points[i];
        let view = input.point_views.get(i).copied().unwrap_or(0) as usize;
        let w = match input.camera_centers.get(view) {
            Some(c) => {
                let ray = p - c;
                let range2 = ray.norm_squared();
                let cos = (ray.dot(normal) / range2.sqrt().max(1e-12)).abs().max(0.2);
                range2 / cos
            }
            None => 1.0,
        };
        sum += p.coords * w;
        total += w;
    }
    Point3::from(sum / total.max(1e-300))
}

fn model_surface(input: &PartInput, aspect: f64, opts: &PerceptionOptions) -> PartModel {
    let pts = input.points;
    let Some(fit) = ransac_plane(
        pts,
        opts.surface_threshold,
        opts.ransac_iterations,
        opts.seed,
        |_| true,
    ) else {
        return dropped(
            aspect,
            format!("part {}: no plane fits its points; dropped", input.name),
        );
    };
    let inlier_ratio = fit.inliers.len() as f64 / pts.len() as f64;
    if inlier_ratio < opts.surface_min_inlier_ratio || fit.inliers.len() < 3 {
        return dropped(
            aspect,
            format!(
                "part {}: not planar: only {:.0}% of {} points within {:.0} mm of the best plane; dropped",
                input.name,
                inlier_ratio * 100.0,
                pts.len(),
                opts.surface_threshold * 1000.0
            ),
        );
    }
    let center = area_weighted_center(input, &fit.inliers, &fit.normal);
    let mut normal = fit.normal;
    let camera = input
        .camera_centers
        .get(input.best_view)
        .copied()
        .unwrap_or(center);
    if normal.dot(&(camera - center)) < 0.0 {
        normal = -normal;
    }
    let mut warnings = Vec::new();
    if inlier_ratio < 0.7 {
        warnings.push(format!(
            "part {}: only {:.0}% of its points within {:.0} mm of the fitted plane; the surface may be unreliable",
            input.name,
            inlier_ratio * 100.0,
            opts.surface_threshold * 1000.0
        ));
    }
    PartModel {
        geometry: Some(PartGeometry::Surface { center, normal }),
        aspect,
        inlier_ratio,
        warnings,
    }
}
