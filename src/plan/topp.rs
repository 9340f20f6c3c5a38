//! Time-optimal path parameterisation (TOPP) as a second-order cone program
//! solved by clarabel: the convex formulation of Verscheure et al. (2009).
//!
//! Along a path q(u), u ∈ [0, U], the unknowns are b(u) = u̇² and a(u) = ü
//! on a uniform grid u₀…u_N. Joint velocity and acceleration are then linear
//! in them: q̇ = q′u̇ (so |q̇ₖ| ≤ vₖ ⇔ q′ₖ² b ≤ vₖ²) and q̈ = q′a + q″b. With a
//! constant on each interval, b is linear there (b_{i+1} − b_i = 2Δu·a_i), and
//! the traversal time Σ 2Δu / (√b_i + √b_{i+1}) is convex. It is written with
//! c_i ≤ √b_i (a rotated cone: c_i² ≤ b_i) and d_i ≥ 1 / (c_i + c_{i+1}) (a
//! hyperbolic cone), minimising Σ 2Δu·d_i. The acceleration bound is imposed
//! at both ends of every interval, which keeps the discretisation error small
//! (the sampled trajectory is checked afterwards anyway). The motion starts
//! and ends at rest (b₀ = b_N = 0).

use super::spline::BSpline;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

/// A solved parameterisation on a uniform grid.
#[derive(Clone, Debug, PartialEq)]
pub struct ToppSolution {
    /// Grid spacing in path parameter units.
    pub du: f64,
    /// b = u̇² at the N + 1 grid points, (1/s)².
    pub b: Vec<f64>,
    /// Seconds clarabel spent.
    pub solve_time: f64,
    /// Interior-point iterations.
    pub iterations: u32,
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

/// Sparse matrix rows gathered as triplets, with their right-hand sides.
#[derive(Default)]
struct Rows {
    i: Vec<usize>,
    j: Vec<usize>,
    v: Vec<f64>,
    rhs: Vec<f64>,
}

impl Rows {
    /// Adds the row Σ coef·x_col + s = rhs.
    fn push(&mut self, entries: &[(usize, f64)], rhs: f64) {
        let row = self.rhs.len();
        for &(col, val) in entries {
            if val != 0.0 {
                self.i.push(row);
                self.j.push(col);
                self.v.push(val);
            }
        }
        self.rhs.push(rhs);
    }
}

/// Solves the TOPP of `path` on `grid` intervals under per-joint velocity
/// and acceleration limits (already scaled by the caller).
pub fn solve(
    path: &BSpline,
    velocity: &[f64],
    acceleration: &[f64],
    grid: usize,
) -> Result<ToppSolution, String> {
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
    // Solved in σ = u / U ∈ [0, 1], so b stays near the squared inverse
    // duration whatever the path's parameter range: dq/dσ = U·dq/du.
    let ds = 1.0 / n as f64;
    let points: Vec<_> = (0..=n)
        .map(|i| {
            let mut p = path.eval(i as f64 * ds * end);
            p.dq.iter_mut().for_each(|d| *d *= end);
            p.ddq.iter_mut().for_each(|d| *d *= end * end);
            p
        })
        .collect();
    // Variable layout: b_0..b_N, a_0..a_{N−1}, c_0..c_N, d_0..d_{N−1}.
    let ib = |i: usize| i;
    let ia = |i: usize| n + 1 + i;
    let ic = |i: usize| 2 * n + 1 + i;
    let id = |i: usize| 3 * n + 2 + i;
    let nvar = 4 * n + 2;

    let mut rows = Rows::default();
    // Zero cone: b_{i+1} − b_i − 2Δu·a_i = 0 and rest at both ends.
    for i in 0..n {
        rows.push(&[(ib(i + 1), 1.0), (ib(i), -1.0), (ia(i), -2.0 * ds)], 0.0);
    }
    rows.push(&[(ib(0), 1.0)], 0.0);
    rows.push(&[(ib(n), 1.0)], 0.0);
    let zero_rows = rows.rhs.len();
    // Nonnegative cone: b ≥ 0, the velocity bound, the acceleration bounds.
    for (i, p) in points.iter().enumerate() {
        rows.push(&[(ib(i), -1.0)], 0.0);
        // max_k (q′_k / v_k)² · b ≤ 1.
        let w =
            p.dq.iter()
                .zip(velocity)
                .map(|(d, v)| (d / v) * (d / v))
                .fold(0.0, f64::max);
        if w > 1e-12 {
            rows.push(&[(ib(i), w)], 1.0);
        }
    }
    for i in 0..n {
        for e in [i, i + 1] {
            let p = &points[e];
            for k in 0..dof {
                // Rows normalised by the limit: |q′a + q″b| / a_max ≤ 1.
                let (alpha, beta) = (p.dq[k] / acceleration[k], p.ddq[k] / acceleration[k]);
                if alpha.abs() < 1e-12 && beta.abs() < 1e-12 {
                    continue; // a joint that does not move here cannot bind
                }
                rows.push(&[(ia(i), alpha), (ib(e), beta)], 1.0);
                rows.push(&[(ia(i), -alpha), (ib(e), -beta)], 1.0);
            }
        }
    }
    let nonneg_rows = rows.rhs.len() - zero_rows;
    // Second-order cones. c_i² ≤ b_i ⇔ ‖(2c_i, b_i − 1)‖ ≤ b_i + 1.
    for i in 0..=n {
        rows.push(&[(ib(i), -1.0)], 1.0);
        rows.push(&[(ic(i), -2.0)], 0.0);
        rows.push(&[(ib(i), -1.0)], -1.0);
    }
    // d_i·(c_i + c_{i+1}) ≥ 1 ⇔ ‖(2, c_i + c_{i+1} − d_i)‖ ≤ c_i + c_{i+1} + d_i.
    for i in 0..n {
        rows.push(&[(ic(i), -1.0), (ic(i + 1), -1.0), (id(i), -1.0)], 0.0);
        rows.push(&[], 2.0);
        rows.push(&[(ic(i), -1.0), (ic(i + 1), -1.0), (id(i), 1.0)], 0.0);
    }
    let mut cones = vec![
        SupportedConeT::ZeroConeT(zero_rows),
        SupportedConeT::NonnegativeConeT(nonneg_rows),
    ];
    cones.extend((0..2 * n + 1).map(|_| SupportedConeT::SecondOrderConeT(3)));

    let m = rows.rhs.len();
    let a = CscMatrix::new_from_triplets(m, nvar, rows.i, rows.j, rows.v);
    let p = CscMatrix::zeros((nvar, nvar));
    let mut q = vec![0.0; nvar];
    for i in 0..n {
        q[id(i)] = 2.0 * ds;
    }
    // 1e-6 on b (in 1/s², b ≈ 1/T²) is far below what the 1 kHz sampling
    // resolves; tighter tolerances only cost iterations.
    let settings = DefaultSettings {
        verbose: false,
        max_iter: 200,
        tol_gap_abs: 1e-6,
        tol_gap_rel: 1e-6,
        tol_feas: 1e-6,
        max_threads: 1,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p, &q, &a, &rows.rhs, &cones, settings)
        .map_err(|e| format!("clarabel rejected the TOPP problem: {e:?}"))?;
    solver.solve();
    let sol = &solver.solution;
    match sol.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {}
        other => {
            return Err(format!(
                "clarabel could not solve the TOPP problem: {other:?}"
            ))
        }
    }
    let mut b: Vec<f64> = (0..=n).map(|i| sol.x[ib(i)].max(0.0)).collect();
    b[0] = 0.0;
    b[n] = 0.0;
    if b.windows(2).any(|w| w[0].sqrt() + w[1].sqrt() < 1e-12) {
        return Err("the TOPP solution stops inside the path".into());
    }
    // Back to the path parameter: u̇ = U·σ̇.
    let b = b.into_iter().map(|x| x * end * end).collect();
    Ok(ToppSolution {
        du: ds * end,
        b,
        solve_time: sol.solve_time,
        iterations: sol.iterations,
    })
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
    fn bad_limits_are_an_error_not_a_panic() {
        assert!(solve(&line(1.0), &[1.0], &[1.0, 1.0], 10).is_err());
        assert!(solve(&line(1.0), &[0.0, 1.0], &[1.0, 1.0], 10).is_err());
        assert!(solve(&line(1.0), &[f64::NAN, 1.0], &[1.0, 1.0], 10).is_err());
    }
}
