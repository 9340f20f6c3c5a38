//! The trajectory file formats written by the CLI (documented in
//! docs/trajectory-format.md).
//!
//! - [`json`]: `joint_names`, `control_period`, `points` (waypoints) and
//!   `samples` (every control period), each point with `time` (s),
//!   `positions` (rad), `velocities` (rad/s), `accelerations` (rad/s²).
//!   Compact, because 1 kHz samples are many.
//! - [`franka_csv`]: one row per 1 kHz control cycle, for a libfranka
//!   joint-position motion generator to stream (cycle k returns row k's
//!   positions).

use crate::plan::trajectory::JointTrajectory;
use std::fmt::Write;

/// The trajectory as compact JSON.
pub fn json(trajectory: &JointTrajectory) -> String {
    serde_json::to_string(trajectory).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}

/// The 1 kHz samples as CSV: a header naming each column with its unit,
/// then `time_s`, the positions, velocities and accelerations of every
/// joint (`<joint>_rad`, `<joint>_rad_s`, `<joint>_rad_s2`). Numbers are
/// printed with Rust's shortest round-trip form, so they read back exactly.
pub fn franka_csv(trajectory: &JointTrajectory) -> String {
    let names = &trajectory.joint_names;
    let mut out = String::with_capacity(trajectory.samples.len() * 24 * (3 * names.len() + 1));
    out.push_str("time_s");
    for (suffix, _) in [("rad", 0), ("rad_s", 1), ("rad_s2", 2)] {
        for n in names {
            let _ = write!(out, ",{n}_{suffix}");
        }
    }
    out.push('\n');
    for s in &trajectory.samples {
        let _ = write!(out, "{}", s.time);
        for values in [&s.positions, &s.velocities, &s.accelerations] {
            for v in values {
                let _ = write!(out, ",{v}");
            }
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::timing::rest;

    #[test]
    fn csv_has_one_row_per_sample_and_reads_back() {
        let mut t = JointTrajectory::new(&["a".to_string(), "b".to_string()]);
        t.samples = vec![rest(0.0, &[0.1, -0.2]), rest(0.001, &[0.1 + 1e-7, -0.2])];
        let csv = franka_csv(&t);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(
            lines[0],
            "time_s,a_rad,b_rad,a_rad_s,b_rad_s,a_rad_s2,b_rad_s2"
        );
        assert_eq!(lines.len(), 3);
        let row: Vec<f64> = lines[2].split(',').map(|v| v.parse().unwrap()).collect();
        assert_eq!(row, vec![0.001, 0.1 + 1e-7, -0.2, 0.0, 0.0, 0.0, 0.0]);
        let back: JointTrajectory = serde_json::from_str(&json(&t)).unwrap();
        assert_eq!(back, t);
    }
}
