//! Jerk-limited state-to-state profiles from the ruckig crate, and the one
//! guard every ruckig call in copac goes through.
//!
//! The ruckig crate is built with its cloud client: an input with
//! `intermediate_positions` is sent over HTTP to the vendor's server. copac
//! works offline and never sends robot data anywhere, so [`calculate`]
//! refuses any input with intermediate positions before ruckig sees it, and
//! no other code calls `Ruckig::calculate` (a test scans the sources for
//! both). Only state-to-state profiles are computed, locally.

use super::profile::Ruckig as RuckigLaw;
use ruckig::{InputParameter, Result as RuckigResult, Ruckig, Synchronization, Trajectory};

/// Limits of a one-dimensional profile: speed, acceleration and jerk.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits1 {
    pub velocity: f64,
    pub acceleration: f64,
    pub jerk: f64,
}

/// The only call into `Ruckig::calculate`: offline, state to state.
///
/// Refuses (with an error, before ruckig runs) an input that carries
/// intermediate positions, because ruckig would send it to a cloud server.
pub fn calculate(input: &mut InputParameter) -> Result<Trajectory, String> {
    if !input.intermediate_positions.is_empty() {
        return Err(
            "refusing a ruckig input with intermediate positions: ruckig would send it to a cloud server"
                .into(),
        );
    }
    let dofs = input.degrees_of_freedom;
    let mut otg = Ruckig::new_direct_and_offline(dofs);
    let mut trajectory = Trajectory::new_direct(dofs);
    match otg.calculate(input, &mut trajectory) {
        RuckigResult::Working | RuckigResult::Finished => Ok(trajectory),
        other => Err(format!("ruckig could not compute the profile: {other:?}")),
    }
}

/// The time-optimal jerk-limited motion of one coordinate from rest at 0 to
/// rest at `end`.
pub fn rest_to_rest(end: f64, limits: &Limits1) -> Result<RuckigLaw, String> {
    let ok = |x: f64| x.is_finite() && x > 0.0;
    if !(ok(end) && ok(limits.velocity) && ok(limits.acceleration) && ok(limits.jerk)) {
        return Err(format!(
            "a rest-to-rest profile needs a positive distance and limits (distance {end}, limits {limits:?})"
        ));
    }
    let mut input = InputParameter::new(1);
    input.synchronization = Synchronization::Time;
    input.current_position = vec![0.0];
    input.target_position = vec![end];
    input.max_velocity = vec![limits.velocity];
    input.max_acceleration = vec![limits.acceleration];
    input.max_jerk = vec![limits.jerk];
    let trajectory = calculate(&mut input)?;
    Ok(RuckigLaw { trajectory, end })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::profile::Law;

    #[test]
    fn intermediate_positions_are_refused_before_ruckig_runs() {
        let mut input = InputParameter::new(1);
        input.target_position = vec![1.0];
        input.max_velocity = vec![1.0];
        input.max_acceleration = vec![1.0];
        input.max_jerk = vec![1.0];
        input.intermediate_positions = vec![vec![0.5]];
        let err = calculate(&mut input).err().expect("refused");
        assert!(err.contains("cloud"), "{err}");
        input.intermediate_positions.clear();
        assert!(calculate(&mut input).is_ok());
    }

    /// Every use of ruckig in the sources goes through [`calculate`]: no
    /// other file may name `intermediate_positions` or call `calculate` on a
    /// `Ruckig`, so nothing can ever reach the cloud client.
    #[test]
    fn no_source_sets_intermediate_positions() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut stack = vec![root.join("src"), root.join("tests"), root.join("benches")];
        let mut offenders = Vec::new();
        while let Some(dir) = stack.pop() {
            let Ok(entries) = std::fs::read_dir(&dir) else {
                continue;
            };
            for entry in entries.flatten() {
                let path = entry.path();
                if path.is_dir() {
                    stack.push(path);
                    continue;
                }
                if path.extension().is_none_or(|e| e != "rs") || path.ends_with("plan/jerk.rs") {
                    continue;
                }
                let text = std::fs::read_to_string(&path).unwrap_or_default();
                if text.contains("intermediate_positions")
                    || text.contains("Ruckig::new")
                    || text.contains("ruckig::Ruckig")
                {
                    offenders.push(path.display().to_string());
                }
            }
        }
        assert!(
            offenders.is_empty(),
            "ruckig used outside plan/jerk.rs: {offenders:?}"
        );
        // And in this file, the only assignment is in the refusal test above.
        let own = include_str!("jerk.rs");
        let assignments = own
            .matches(concat!("intermediate_positions", " = "))
            .count();
        assert_eq!(
            assignments, 1,
            "intermediate positions set outside the refusal test"
        );
    }

    #[test]
    fn rest_to_rest_respects_its_limits() {
        let limits = Limits1 {
            velocity: 0.5,
            acceleration: 2.0,
            jerk: 40.0,
        };
        let law = rest_to_rest(0.3, &limits).unwrap();
        let dt = 1e-3;
        let (mut prev_a, mut t) = (0.0, 0.0);
        while t <= law.duration() + dt {
            let (u, v, a) = law.at(t);
            assert!((-1e-9..=0.3 + 1e-9).contains(&u));
            assert!(v.abs() <= 0.5 + 1e-9 && a.abs() <= 2.0 + 1e-9, "t {t}");
            assert!((a - prev_a).abs() <= 40.0 * dt + 1e-9, "jerk at t {t}");
            prev_a = a;
            t += dt;
        }
        assert_eq!(law.at(law.duration()).0, 0.3);
        assert!(rest_to_rest(0.0, &limits).is_err());
        assert!(rest_to_rest(
            1.0,
            &Limits1 {
                jerk: f64::NAN,
                ..limits
            }
        )
        .is_err());
    }
}
