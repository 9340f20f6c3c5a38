//! Straight joint-space motions checked for collisions at a fixed
//! workspace resolution.
//!
//! An edge from `a` to `b` is checked at `n = ⌈D / resolution⌉` evenly
//! spaced configurations, where D bounds how far any point of the robot
//! moves on the edge ([`Checker::displacement_bound`]): no point of the arm,
//! hand or carried object moves more than `resolution` metres between two
//! checks. They are visited in bisection order so a blocked edge is usually
//! found early. The end points are assumed checked by the caller.

use crate::robot::collision::Checker;

/// Default planning resolution: 1 cm of robot motion between checks.
pub const PLANNING_RESOLUTION: f64 = 0.01;

/// Whether the straight motion `a → b` is free at `resolution` (metres).
pub fn edge_free(
    checker: &mut Checker,
    a: &[f64],
    b: &[f64],
    resolution: f64,
    scratch: &mut Vec<f64>,
) -> bool {
    !edge_blocked(checker, a, b, resolution, scratch)
}

/// Like [`edge_free`], but true when blocked, leaving the first blocked
/// configuration found in `scratch` (so a caller can say what collides).
pub fn edge_blocked(
    checker: &mut Checker,
    a: &[f64],
    b: &[f64],
    resolution: f64,
    scratch: &mut Vec<f64>,
) -> bool {
    let span = a
        .iter()
        .zip(b)
        .map(|(x, y)| (y - x).abs())
        .fold(0.0, f64::max);
    let n = (span / resolution).ceil() as usize;
    if n <= 1 {
        return false;
    }
    scratch.clear();
    scratch.extend_from_slice(a);
    // Bisection order: level `step` visits the odd multiples of step/2,
    // none of which a coarser level visited; together they cover 1..n−1.
    let mut step = n.next_power_of_two();
    while step >= 2 {
        let mut i = step / 2;
        while i < n {
            let t = i as f64 / n as f64;
            for (k, v) in scratch.iter_mut().enumerate() {
                *v = a[k] + (b[k] - a[k]) * t;
            }
            if !checker.is_free(scratch) {
                return true;
            }
            i += step;
        }
        step /= 2;
    }
    false
}

/// `a + (b − a)·t` into `out`.
pub fn lerp_into(a: &[f64], b: &[f64], t: f64, out: &mut Vec<f64>) {
    out.clear();
    out.extend(a.iter().zip(b).map(|(x, y)| x + (y - x) * t));
}

/// Euclidean joint-space distance.
pub fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}
