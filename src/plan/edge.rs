//! Straight joint-space motions checked for collisions at a fixed
//! resolution, in batches.
//!
//! An edge from `a` to `b` is checked at `n = ⌈Δ / resolution⌉` evenly
//! spaced configurations, Δ the largest joint change. They go to the
//! checker [`LANES`] at a time ([`Checker::first_blocked`]), as a rake:
//! batch k holds the configurations k+1, k+1+m, k+1+2m, … (m batches), so
//! the first batch already spans the whole edge and a blocked edge is
//! usually found in it (VAMP's order). The end points are assumed checked
//! by the caller, except by [`step_free`], which checks the far end too.

use crate::robot::collision::{Checker, LANES};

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

/// Whether `b` and the straight motion `a → b` are free: the far end is
/// checked in the same batches as the motion.
pub fn step_free(
    checker: &mut Checker,
    a: &[f64],
    b: &[f64],
    resolution: f64,
    scratch: &mut Vec<f64>,
) -> bool {
    !rake_blocked(checker, a, b, resolution, true, scratch)
}

/// Like [`edge_free`], but true when blocked, leaving a blocked
/// configuration in `scratch` (so a caller can say what collides).
pub fn edge_blocked(
    checker: &mut Checker,
    a: &[f64],
    b: &[f64],
    resolution: f64,
    scratch: &mut Vec<f64>,
) -> bool {
    rake_blocked(checker, a, b, resolution, false, scratch)
}

fn rake_blocked(
    checker: &mut Checker,
    a: &[f64],
    b: &[f64],
    resolution: f64,
    with_end: bool,
    scratch: &mut Vec<f64>,
) -> bool {
    let span = a
        .iter()
        .zip(b)
        .map(|(x, y)| (y - x).abs())
        .fold(0.0, f64::max);
    let n = (span / resolution).ceil() as usize;
    // Configurations 1..=last of n (n itself is b).
    let last = if with_end {
        n.max(1)
    } else {
        n.saturating_sub(1)
    };
    if last == 0 {
        return false;
    }
    let dof = a.len();
    let batches = last.div_ceil(LANES);
    let mut batch = [0.0; LANES * crate::robot::MAX_JOINTS];
    for k in 0..batches {
        let mut count = 0;
        for i in (k + 1..=last).step_by(batches) {
            let t = i as f64 / n.max(1) as f64;
            let row = &mut batch[count * dof..(count + 1) * dof];
            for (j, v) in row.iter_mut().enumerate() {
                *v = a[j] + (b[j] - a[j]) * t;
            }
            count += 1;
        }
        if let Some(lane) = checker.first_blocked(&batch[..count * dof]) {
            scratch.clear();
            scratch.extend_from_slice(&batch[lane * dof..(lane + 1) * dof]);
            return true;
        }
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
