//! Re-validation of planner output with the exact (parry) model.
//!
//! Every vertex is checked against the joint limits, and every straight
//! piece between consecutive configurations is proved collision-free by
//! conservative advancement on the exact link shapes
//! ([`ExactChecker::sweep`]): the whole motion, not samples of it. Where
//! the clearance falls below [`VALIDATION_RESOLUTION`], the piece is checked
//! at configurations that far apart in robot motion.

use crate::robot::collision::ExactChecker;
use crate::robot::Robot;

/// Finest validation step, metres of robot motion (used only where the
/// clearance is smaller than this).
pub const VALIDATION_RESOLUTION: f64 = 1e-5;

/// The first problem found on a path: a configuration outside the limits or
/// a contact, with the fraction of the piece where it happens.
pub fn check_path(
    robot: &Robot,
    exact: &ExactChecker,
    path: &[Vec<f64>],
    resolution: f64,
) -> Result<(), String> {
    for (i, q) in path.iter().enumerate() {
        robot
            .check_configuration(q, 1e-9)
            .map_err(|e| format!("vertex {i}: {e}"))?;
    }
    if let [only] = path {
        return sweep_piece(exact, 0, only, only, resolution);
    }
    for (i, w) in path.windows(2).enumerate() {
        sweep_piece(exact, i, &w[0], &w[1], resolution)?;
    }
    Ok(())
}

fn sweep_piece(
    exact: &ExactChecker,
    i: usize,
    a: &[f64],
    b: &[f64],
    resolution: f64,
) -> Result<(), String> {
    exact.sweep(a, b, resolution).map(|_| ()).map_err(|s| {
        format!(
            "piece {i} at {:.0}%: {} touches {} (distance {:.1} mm)",
            100.0 * s.fraction,
            s.contact.a,
            s.contact.b,
            s.contact.distance * 1e3
        )
    })
}
