//! The convex second-order cone formulation of time-optimal path
//! parameterisation (Verscheure et al., 2009), solved by clarabel: an
//! independent oracle for `copac::plan::topp`, which solves the same
//! discretisation by reachability analysis.
//!
//! Same grid and constraints as the product: b = u̇² and a = ü on a uniform
//! grid of σ = u / U ∈ [0, 1], b linear on each interval, the velocity bound
//! at every grid point and the acceleration bound at both ends of every
//! interval, at rest at both ends. The traversal time Σ 2Δσ / (√b_i + √b_{i+1})
//! is written with c_i ≤ √b_i (a rotated cone) and d_i ≥ 1 / (c_i + c_{i+1})
//! (a hyperbolic cone).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use copac::plan::spline::BSpline;

/// Sparse rows gathered as triplets, with their right-hand sides.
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

/// The optimal traversal time in seconds of `path` on `grid` intervals.
pub fn optimal_duration(
    path: &BSpline,
    velocity: &[f64],
    acceleration: &[f64],
    grid: usize,
) -> Result<f64, String> {
    let (dof, n, end) = (path.dof(), grid.max(2), path.end());
    let ds = 1.0 / n as f64;
    let points: Vec<_> = (0..=n)
        .map(|i| {
            let mut p = path.eval(i as f64 * ds * end);
            p.dq.iter_mut().for_each(|d| *d *= end);
            p.ddq.iter_mut().for_each(|d| *d *= end * end);
            p
        })
        .collect();
    // Variables: b_0..b_N, a_0..a_{N−1}, c_0..c_N, d_0..d_{N−1}.
    let ib = |i: usize| i;
    let ia = |i: usize| n + 1 + i;
    let ic = |i: usize| 2 * n + 1 + i;
    let id = |i: usize| 3 * n + 2 + i;
    let nvar = 4 * n + 2;
    let mut rows = Rows::default();
    for i in 0..n {
        rows.push(&[(ib(i + 1), 1.0), (ib(i), -1.0), (ia(i), -2.0 * ds)], 0.0);
    }
    rows.push(&[(ib(0), 1.0)], 0.0);
    rows.push(&[(ib(n), 1.0)], 0.0);
    let zero_rows = rows.rhs.len();
    for (i, p) in points.iter().enumerate() {
        rows.push(&[(ib(i), -1.0)], 0.0);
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
                let (alpha, beta) = (p.dq[k] / acceleration[k], p.ddq[k] / acceleration[k]);
                rows.push(&[(ia(i), alpha), (ib(e), beta)], 1.0);
                rows.push(&[(ia(i), -alpha), (ib(e), -beta)], 1.0);
            }
        }
    }
    let nonneg_rows = rows.rhs.len() - zero_rows;
    for i in 0..=n {
        rows.push(&[(ib(i), -1.0)], 1.0);
        rows.push(&[(ic(i), -2.0)], 0.0);
        rows.push(&[(ib(i), -1.0)], -1.0);
    }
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
    let a = CscMatrix::new_from_triplets(rows.rhs.len(), nvar, rows.i, rows.j, rows.v);
    let p = CscMatrix::zeros((nvar, nvar));
    let mut q = vec![0.0; nvar];
    for i in 0..n {
        q[id(i)] = 2.0 * ds;
    }
    let settings = DefaultSettings {
        verbose: false,
        max_iter: 200,
        tol_gap_abs: 1e-9,
        tol_gap_rel: 1e-9,
        tol_feas: 1e-9,
        max_threads: 1,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p, &q, &a, &rows.rhs, &cones, settings)
        .map_err(|e| format!("clarabel rejected the problem: {e:?}"))?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {}
        other => return Err(format!("clarabel: {other:?}")),
    }
    // The objective is in σ-time; σ̇ = u̇ / U leaves time unchanged.
    Ok(solver.solution.obj_val)
}
