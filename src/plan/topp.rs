//! Time-optimal path parameterisation (TOPP) by reachability analysis, the
//! TOPP-RA method of Pham & Pham (2018).
//!
//! Along a path q(u), the unknowns are b = u̇² and a = ü on a uniform grid
//! σ₀…σ_N of σ = u / U ∈ [0, 1]. Joint velocity and acceleration are linear
//! in them: q̇ = q′u̇ (so |q̇ₖ| ≤ vₖ ⇔ q′ₖ² b ≤ vₖ²) and q̈ = q′a + q″b. With a
//! constant on each interval, b_{i+1} = b_i + 2Δσ·a_i. The velocity bound
//! holds at every grid point and the acceleration bound at both ends of
//! every interval, which keeps the discretisation error small (the sampled
//! trajectory is checked afterwards anyway). The motion starts and ends at
//! rest.
//!
//! So stage i is a polygon of feasible (b_i, a_i). A backward pass computes
//! the controllable sets K_i = [0, k_i], the b_i from which the path can
//! still be brought to rest at its end; each k_i is a two-variable linear
//! program, solved exactly by [`largest_feasible`]. A forward pass from rest
//! then takes the largest acceleration that stays controllable.
//!
//! With the acceleration bound at both ends of an interval, this greedy law
//! can fall short of the optimum of the same discretisation (the convex
//! cone program of Verscheure et al., 2009) by a fraction that shrinks with
//! the grid; the tests solve that program with clarabel and hold the gap at
//! [`default_grid`] under 0.5%. Reachability is O(N·joints) arithmetic, so
//! the grid can be fine: the cone program's interior-point solve took tens
//! of ms on a grid four times coarser.

use super::spline::BSpline;
use std::time::Instant;

/// A solved parameterisation on a uniform grid.
#[derive(Clone, Debug, PartialEq)]
pub struct ToppSolution {
    /// Grid spacing in path parameter units.
    pub du: f64,
    /// b = u̇² at the N + 1 grid points, (1/s)².
    pub b: Vec<f64>,
    /// Seconds the two passes took.
    pub solve_time: f64,
}

impl ToppSolution {
    /// Traversal time, seconds.
    pub fn duration(&self) -> f64 {
        self.b
            .windows(2)
            .map(|w| 2.0 * self.du / (w[0].sqrt() + w[1].sqrt()))
            .sum()
    }
}

/// The grid for `path`: twenty intervals per spline segment, so the limits
/// checked at grid points hold closely between them too (the samples are
/// checked anyway), within [120, 1000].
pub fn default_grid(path: &BSpline) -> usize {
    ((path.end() * 20.0).ceil() as usize).clamp(120, 1000)
}

/// One linear constraint `cb·b + ca·a ≤ rhs` on a stage's (b, a).
#[derive(Clone, Copy, Debug)]
struct Row {
    cb: f64,
    ca: f64,
    rhs: f64,
}

/// The interval of accelerations `a` that satisfy `rows` at speed² `b`,
/// as (lowest, highest) with the rows that set them; empty when lowest >
/// highest. A row without `a` that `b` violates empties it.
fn accelerations(rows: &[Row], b: f64) -> (f64, f64, usize, usize) {
    let (mut lo, mut hi, mut lo_row, mut hi_row) = (f64::NEG_INFINITY, f64::INFINITY, 0, 0);
    for (j, r) in rows.iter().enumerate() {
        let room = r.rhs - r.cb * b;
        if r.ca > 0.0 {
            let bound = room / r.ca;
            if bound < hi {
                (hi, hi_row) = (bound, j);
            }
        } else if r.ca < 0.0 {
            let bound = room / r.ca;
            if bound > lo {
                (lo, lo_row) = (bound, j);
            }
        } else if room < -1e-12 * (1.0 + r.rhs.abs()) {
            return (f64::INFINITY, f64::NEG_INFINITY, j, j);
        }
    }
    (lo, hi, lo_row, hi_row)
}

/// The largest b ∈ [0, `cap`] for which some `a` satisfies `rows`, given
/// that b = 0 does (a = 0 always works here).
///
/// The width g(b) = highest(b) − lowest(b) of the acceleration interval is
/// concave and piecewise linear, so Newton's method from the right, along
/// the active rows' slopes, lands on its last root from above in at most as
/// many steps as there are rows.
fn largest_feasible(rows: &[Row], cap: f64) -> f64 {
    let mut b = rows
        .iter()
        .filter(|r| r.ca == 0.0 && r.cb > 0.0)
        .map(|r| r.rhs / r.cb)
        .fold(cap, f64::min);
    for _ in 0..=rows.len() {
        let (lo, hi, lo_row, hi_row) = accelerations(rows, b);
        let width = hi - lo;
        if width >= -1e-12 * (1.0 + lo.abs().max(hi.abs())) {
            return b;
        }
        if !width.is_finite() {
            return 0.0;
        }
        // d/db of (rhs − cb·b)/ca for each active row.
        let slope = -rows[hi_row].cb / rows[hi_row].ca + rows[lo_row].cb / rows[lo_row].ca;
        if !(slope < 0.0) {
            return 0.0; // only rounding makes b = 0 look infeasible
        }
        let next = b - width / slope;
        if !(next < b) || next <= 0.0 {
            return next.clamp(0.0, b);
        }
        b = next;
    }
    b
}

/// Solves the TOPP of `path` on `grid` intervals under per-joint velocity
/// and acceleration limits (already scaled by the caller).
pub fn solve(
    path: &BSpline,
    velocity: &[f64],
    acceleration: &[f64],
    grid: usize,
) -> Result<ToppSolution, String> {
    let started = Instant::now();
    let dof = path.dof();
    if velocity.len() != dof || acceleration.len() != dof {
        return Err(format!(
            "{dof} joints but {} velocity and {} acceleration limits",
            velocity.len(),
            acceleration.len()
        ));
    }
    if velocity
        .iter()
        .chain(acceleration)
        .any(|l| !(l.is_finite() && *l > 0.0))
    {
        return Err("every velocity and acceleration limit must be finite and positive".into());
    }
    let n = grid.max(2);
    let end = path.end();
    if !(end > 0.0) {
        return Err("the path has no length".into());
    }
    let mut stages = stage_rows(path, velocity, acceleration, n);
    let ds = 1.0 / n as f64;
    // Backward: k[i] is the largest b_i from which rest at σ = 1 is reachable.
    // Stage i gains the row b_{i+1} = b_i + 2Δσ·a_i ≤ k[i+1], which the
    // forward pass keeps. Solved in σ, b stays near the squared inverse
    // duration, so 1e12 (1 µs paths) caps only a path no joint limit binds.
    let mut k = vec![0.0; n + 1];
    for i in (0..n).rev() {
        stages[i].push(Row {
            cb: 1.0,
            ca: 2.0 * ds,
            rhs: k[i + 1],
        });
        k[i] = largest_feasible(&stages[i], 1e12);
    }
    if k[1..n].iter().any(|&x| !(x > 0.0)) {
        return Err("the TOPP solution stops inside the path".into());
    }
    // Forward: from rest, the largest acceleration that stays controllable.
    let mut b = vec![0.0; n + 1];
    for i in 0..n {
        let (lo, hi, _, _) = accelerations(&stages[i], b[i]);
        // Rounding can leave b_i a hair outside K_i; the mid-point then
        // errs by as little.
        let a = if hi >= lo { hi } else { 0.5 * (lo + hi) };
        b[i + 1] = (b[i] + 2.0 * ds * a).clamp(0.0, k[i + 1]);
    }
    b[n] = 0.0;
    if b.windows(2).any(|w| !(w[0].sqrt() + w[1].sqrt() > 1e-12)) {
        return Err("the TOPP solution stops inside the path".into());
    }
    // Back to the path parameter: u̇ = U·σ̇.
    let b = b.into_iter().map(|x| x * end * end).collect();
    Ok(ToppSolution {
        du: ds * end,
        b,
        solve_time: started.elapsed().as_secs_f64(),
    })
}

/// The constraints of each of the `n` stages on (b_i, a_i), with the limits
/// normalised to 1 so that one tolerance fits every row.
fn stage_rows(path: &BSpline, velocity: &[f64], acceleration: &[f64], n: usize) -> Vec<Vec<Row>> {
    let (ds, end) = (1.0 / n as f64, path.end());
    // dq/dσ = U·dq/du, d²q/dσ² = U²·d²q/du².
    let points: Vec<_> = (0..=n)
        .map(|i| {
            let mut p = path.eval(i as f64 * ds * end);
            p.dq.iter_mut().for_each(|d| *d *= end);
            p.ddq.iter_mut().for_each(|d| *d *= end * end);
            p
        })
        .collect();
    let speed_weight = |i: usize| {
        points[i]
            .dq
            .iter()
            .zip(velocity)
            .map(|(d, v)| (d / v) * (d / v))
            .fold(0.0, f64::max)
    };
    (0..n)
        .map(|i| {
            let mut rows = Vec::with_capacity(4 * velocity.len() + 3);
            // max_k (q′_k / v_k)² · b_i ≤ 1; b_{i+1} is bounded at stage i + 1.
            let w = speed_weight(i);
            if w > 1e-12 {
                rows.push(Row {
                    cb: w,
                    ca: 0.0,
                    rhs: 1.0,
                });
            }
            // b_{i+1} = b_i + 2Δσ·a_i ≥ 0.
            rows.push(Row {
                cb: -1.0,
                ca: -2.0 * ds,
                rhs: 0.0,
            });
            for (e, p) in [(i, &points[i]), (i + 1, &points[i + 1])] {
                for j in 0..velocity.len() {
                    // |q′a + q″b_e| / a_max ≤ 1, with b_e in terms of b_i.
                    let (alpha, beta) = (p.dq[j] / acceleration[j], p.ddq[j] / acceleration[j]);
                    let (cb, ca) = if e == i {
                        (beta, alpha)
                    } else {
                        (beta, alpha + 2.0 * ds * beta)
                    };
                    if cb.abs() < 1e-12 && ca.abs() < 1e-12 {
                        continue; // a joint that does not move here cannot bind
                    }
                    rows.push(Row { cb, ca, rhs: 1.0 });
                    rows.push(Row {
                        cb: -cb,
                        ca: -ca,
                        rhs: 1.0,
                    });
                }
            }
            rows
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight joint-space line of length `len` along joint 0.
    fn line(len: f64) -> BSpline {
        let pts: Vec<Vec<f64>> = (0..=10).map(|k| vec![len * k as f64 / 10.0, 0.0]).collect();
        BSpline::from_controls(&pts).unwrap()
    }

    #[test]
    fn a_straight_line_is_bang_coast_bang() {
        // 2 rad at 1 rad/s and 2 rad/s²: 0.5 s up, 1.5 s cruise, 0.5 s down = 2.5 s.
        let sol = solve(&line(2.0), &[1.0, 1.0], &[2.0, 2.0], 200).unwrap();
        assert!((sol.duration() - 2.5).abs() < 0.01, "{}", sol.duration());
        // Short line: never reaches the speed limit, 2·√(0.2/2) = 0.632 s.
        let sol = solve(&line(0.2), &[1.0, 1.0], &[2.0, 2.0], 200).unwrap();
        assert!((sol.duration() - 0.632).abs() < 0.01, "{}", sol.duration());
    }

    #[test]
    fn the_tighter_joint_sets_the_pace() {
        let pts: Vec<Vec<f64>> = (0..=10)
            .map(|k| vec![k as f64 * 0.2, k as f64 * 0.1])
            .collect();
        let path = BSpline::from_controls(&pts).unwrap();
        // Joint 1 moves half as far but is four times slower: it binds.
        let slow = solve(&path, &[1.0, 0.25], &[2.0, 0.5], 200)
            .unwrap()
            .duration();
        let fast = solve(&path, &[1.0, 1.0], &[2.0, 2.0], 200)
            .unwrap()
            .duration();
        assert!(slow > fast * 1.5, "{slow} vs {fast}");
    }

    #[test]
    fn a_tight_speed_limit_mid_path_is_met_and_passed() {
        // Joint 0 moves 1 rad; joint 1 sweeps out and back in the middle.
        let pts: Vec<Vec<f64>> = (0..=20)
            .map(|k| {
                let s = k as f64 / 20.0;
                vec![s, (std::f64::consts::PI * s).sin() * 0.5]
            })
            .collect();
        let path = BSpline::from_controls(&pts).unwrap();
        let (vel, acc) = ([1.0, 0.3], [2.0, 1.0]);
        let sol = solve(&path, &vel, &acc, 200).unwrap();
        assert_eq!(sol.b[0], 0.0);
        assert_eq!(*sol.b.last().unwrap(), 0.0);
        for (i, &b) in sol.b.iter().enumerate() {
            let p = path.eval(i as f64 * sol.du);
            for (d, v) in p.dq.iter().zip(vel) {
                assert!(
                    d * d * b <= v * v * (1.0 + 1e-9),
                    "point {i}: {} > {v}",
                    d.abs() * b.sqrt()
                );
            }
        }
        assert!(sol.b.iter().skip(1).take(199).all(|&b| b > 0.0));
    }

    #[test]
    fn bad_limits_are_an_error_not_a_panic() {
        assert!(solve(&line(1.0), &[1.0], &[1.0, 1.0], 10).is_err());
        assert!(solve(&line(1.0), &[0.0, 1.0], &[1.0, 1.0], 10).is_err());
        assert!(solve(&line(1.0), &[f64::NAN, 1.0], &[1.0, 1.0], 10).is_err());
    }
}
