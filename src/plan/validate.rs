//! Dense re-validation of planner output with the exact (parry) model.
//!
//! Every straight piece between consecutive configurations is sampled so no
//! joint moves more than [`VALIDATION_RESOLUTION`] between checks (ten times
//! finer than planning), and each sample is checked with
//! [`ExactChecker`] on the exact link shapes. Limits are checked too.

use crate::robot::collision::{Contact, ExactChecker};
use crate::robot::Robot;

/// Validation resolution, radians of the fastest joint.
pub const VALIDATION_RESOLUTION: f64 = 0.002;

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
    let mut q = Vec::new();
    for (i, w) in path.windows(2).enumerate() {
        let span = w[0]
            .iter()
            .zip(&w[1])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let n = (span / resolution).ceil().max(1.0) as usize;
        for k in 0..=n {
            if k == 0 && i > 0 {
                continue;
            }
            super::edge::lerp_into(&w[0], &w[1], k as f64 / n as f64, &mut q);
            let contacts: Vec<Contact> = exact.contacts(&q, 3);
            if let Some(c) = contacts.first() {
                return Err(format!(
                    "piece {i} at {:.0}%: {} touches {} (distance {:.1} mm)",
                    100.0 * k as f64 / n as f64,
                    c.a,
                    c.b,
                    c.distance * 1e3
                ));
            }
        }
    }
    Ok(())
}
