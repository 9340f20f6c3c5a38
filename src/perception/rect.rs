//! The minimum-area bounding rectangle of a pixel mask (convex hull +
//! rotating edges), whose aspect ratio decides vector vs surface.

/// A rotated rectangle's side lengths, in pixels; `long >= short`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MinAreaRect {
    pub long: f64,
    pub short: f64,
}

impl MinAreaRect {
    /// long / short (∞-safe: a one-pixel-wide mask has short = 1).
    pub fn aspect(&self) -> f64 {
        self.long / self.short.max(1e-9)
    }
}

fn cross(o: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
}

/// Convex hull (Andrew's monotone chain), counter-clockwise.
pub fn convex_hull(mut pts: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    pts.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let mut hull: Vec<(f64, f64)> = Vec::with_capacity(pts.len() * 2);
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &(f64, f64)>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// Minimum-area rectangle around pixels given as (x, y) integer
/// coordinates. Each pixel is a unit square, so a side is the extent of
/// the pixel centers plus one.
pub fn min_area_rect(pixels: &[(u32, u32)]) -> Option<MinAreaRect> {
    if pixels.is_empty() {
        return None;
    }
    // Only boundary pixels can be on the hull: keep each row's extremes.
    let mut rows: std::collections::BTreeMap<u32, (u32, u32)> = Default::default();
    for &(x, y) in pixels {
        let e = rows.entry(y).or_insert((x, x));
        e.0 = e.0.min(x);
        e.1 = e.1.max(x);
    }
    let pts: Vec<(f64, f64)> = rows
        .iter()
        .flat_map(|(&y, &(a, b))| [(a as f64, y as f64), (b as f64, y as f64)])
        .collect();
    let hull = convex_hull(pts);
    if hull.len() < 3 {
        // Collinear pixels: the hull is the segment's two ends.
        let (a, b) = (hull[0], hull[hull.len() - 1]);
        let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt() + 1.0;
        return Some(MinAreaRect {
            long: len,
            short: 1.0,
        });
    }
    let mut best: Option<(f64, f64, f64)> = None;
    for i in 0..hull.len() {
        let (a, b) = (hull[i], hull[(i + 1) % hull.len()]);
        let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        if len < 1e-12 {
            continue;
        }
        let (ux, uy) = ((b.0 - a.0) / len, (b.1 - a.1) / len);
        let (mut s0, mut s1, mut t0, mut t1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for &p in &hull {
            let (dx, dy) = (p.0 - a.0, p.1 - a.1);
            let s = dx * ux + dy * uy;
            let t = -dx * uy + dy * ux;
            s0 = s0.min(s);
            s1 = s1.max(s);
            t0 = t0.min(t);
            t1 = t1.max(t);
        }
        let (w, h) = (s1 - s0 + 1.0, t1 - t0 + 1.0);
        if best.is_none_or(|b| w * h < b.0) {
            best = Some((w * h, w, h));
        }
    }
    best.map(|(_, w, h)| MinAreaRect {
        long: w.max(h),
        short: w.min(h),
    })
}

/// Extent of `values` between the `trim` and `1 − trim` quantiles.
fn trimmed_extent(values: &mut [f64], trim: f64) -> f64 {
    let n = values.len();
    let lo_i = ((n - 1) as f64 * trim).round() as usize;
    let hi_i = ((n - 1) as f64 * (1.0 - trim)).round() as usize;
    let lo = *values.select_nth_unstable_by(lo_i, f64::total_cmp).1;
    let hi = *values.select_nth_unstable_by(hi_i, f64::total_cmp).1;
    hi - lo
}

/// Minimum-area rectangle of 2D points (metres), robust to stray points:
/// two candidate orientations — the coordinate axes (callers pass points
/// in their principal axes) and the exact minimum-area orientation of the
/// convex hull — each measured between the `trim` and `1 − trim`
/// quantiles along its sides; the smaller area wins.
pub fn min_area_rect_points(pts: &[(f64, f64)], trim: f64) -> Option<MinAreaRect> {
    if pts.len() < 3 {
        return None;
    }
    let hull = convex_hull(pts.to_vec());
    let mut candidates = vec![(1.0, 0.0)];
    let mut best_hull: Option<(f64, (f64, f64))> = None;
    for i in 0..hull.len() {
        let (a, b) = (hull[i], hull[(i + 1) % hull.len()]);
        let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        if len < 1e-12 {
            continue;
        }
        let u = ((b.0 - a.0) / len, (b.1 - a.1) / len);
        let (mut s0, mut s1, mut t0, mut t1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for p in &hull {
            let (s, t) = (p.0 * u.0 + p.1 * u.1, -p.0 * u.1 + p.1 * u.0);
            s0 = s0.min(s);
            s1 = s1.max(s);
            t0 = t0.min(t);
            t1 = t1.max(t);
        }
        let area = (s1 - s0) * (t1 - t0);
        if best_hull.is_none_or(|b| area < b.0) {
            best_hull = Some((area, u));
        }
    }
    candidates.extend(best_hull.map(|b| b.1));
    let mut s = vec![0.0; pts.len()];
    let mut t = vec![0.0; pts.len()];
    let mut best: Option<(f64, f64, f64)> = None;
    for (ux, uy) in candidates {
        for (k, p) in pts.iter().enumerate() {
            s[k] = p.0 * ux + p.1 * uy;
            t[k] = -p.0 * uy + p.1 * ux;
        }
        let (w, h) = (trimmed_extent(&mut s, trim), trimmed_extent(&mut t, trim));
        if best.is_none_or(|b| w * h < b.0) {
            best = Some((w * h, w, h));
        }
    }
    best.map(|(_, w, h)| MinAreaRect {
        long: w.max(h),
        short: w.min(h).max(1e-6),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diagonal_bar_is_slender() {
        // A 60×6 bar rotated 45°: axis-aligned box would be square-ish.
        let mut px = Vec::new();
        for s in 0..60 {
            for t in 0..6 {
                let x = 100.0 + (s as f64 - t as f64) * std::f64::consts::FRAC_1_SQRT_2;
                let y = 100.0 + (s as f64 + t as f64) * std::f64::consts::FRAC_1_SQRT_2;
                px.push((x.round() as u32, y.round() as u32));
            }
        }
        let r = min_area_rect(&px).unwrap();
        assert!(r.aspect() > 6.0, "{r:?}");
        let square: Vec<(u32, u32)> = (0..20).flat_map(|x| (0..20).map(move |y| (x, y))).collect();
        let r = min_area_rect(&square).unwrap();
        assert!((r.aspect() - 1.0).abs() < 1e-9 && (r.long - 20.0).abs() < 1e-9);
    }
}
