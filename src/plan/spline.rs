//! Uniform cubic B-splines in joint space: the smooth geometric paths that
//! the time parameterisation follows.
//!
//! A spline with control points C₀…C_M has M − 2 unit segments; segment j
//! (u ∈ [j, j+1]) is the usual uniform cubic blend of C_j…C_{j+3}. The curve
//! is C² everywhere (its third derivative is piecewise constant), so joint
//! accelerations along it are continuous and jerks bounded. Two builders:
//! [`BSpline::through`] interpolates points at uniform parameters (a
//! tridiagonal solve per joint, natural ends), and [`BSpline::from_controls`]
//! takes control points as they are, with a phantom point added at each end
//! so the curve starts and ends exactly at the first and last control point
//! with zero curvature.

/// A uniform cubic B-spline q(u), u ∈ [0, [`BSpline::end`]].
#[derive(Clone, Debug, PartialEq)]
pub struct BSpline {
    /// Control points including the two phantoms, one `Vec` per point.
    controls: Vec<Vec<f64>>,
}

/// q, dq/du, d²q/du² at one parameter.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PathPoint {
    pub q: Vec<f64>,
    pub dq: Vec<f64>,
    pub ddq: Vec<f64>,
}

impl BSpline {
    /// The spline whose curve starts at `inner[0]`, ends at the last point
    /// and is shaped by the points between (at least two points).
    pub fn from_controls(inner: &[Vec<f64>]) -> Option<BSpline> {
        if inner.len() < 2 {
            return None;
        }
        let n = inner.len();
        let phantom = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| 2.0 * x - y).collect();
        let mut controls = Vec::with_capacity(n + 2);
        controls.push(phantom(&inner[0], &inner[1]));
        controls.extend(inner.iter().cloned());
        controls.push(phantom(&inner[n - 1], &inner[n - 2]));
        Some(BSpline { controls })
    }

    /// Clamps every control point into per-coordinate bounds `(lower,
    /// upper)`. The curve is a convex combination of its control points, so
    /// it then stays within them too (an interpolating fit can overshoot a
    /// knot that sits on a bound).
    pub fn clamp_controls(&mut self, bounds: &[(f64, f64)]) {
        for c in &mut self.controls {
            for (v, (lo, hi)) in c.iter_mut().zip(bounds) {
                *v = v.clamp(*lo, *hi);
            }
        }
    }

    /// The natural cubic spline through `points` at u = 0, 1, …, n − 1
    /// (at least two points).
    pub fn through(points: &[Vec<f64>]) -> Option<BSpline> {
        let n = points.len();
        if n < 2 {
            return None;
        }
        let dof = points[0].len();
        // Interior rows: (C_{k−1} + 4 C_k + C_{k+1}) / 6 = p_k with C_0, C_{n−1}
        // fixed to the end points (the phantoms make the ends natural).
        let mut inner = points.to_vec();
        let m = n.saturating_sub(2);
        if m > 0 {
            for j in 0..dof {
                let mut rhs: Vec<f64> = (1..n - 1).map(|k| 6.0 * points[k][j]).collect();
                rhs[0] -= points[0][j];
                rhs[m - 1] -= points[n - 1][j];
                for (k, v) in solve_tridiagonal(m, &rhs).into_iter().enumerate() {
                    inner[k + 1][j] = v;
                }
            }
        }
        BSpline::from_controls(&inner)
    }

    /// The last parameter value (number of segments).
    pub fn end(&self) -> f64 {
        (self.controls.len() - 3) as f64
    }

    /// Joint count.
    pub fn dof(&self) -> usize {
        self.controls[0].len()
    }

    /// Position only, into `out`.
    pub fn position_into(&self, u: f64, out: &mut Vec<f64>) {
        let (j, t) = self.locate(u);
        let w = basis(t);
        out.clear();
        out.extend((0..self.dof()).map(|k| {
            (0..4)
                .map(|i| w[0][i] * self.controls[j + i][k])
                .sum::<f64>()
        }));
    }

    /// q, q′, q″ at `u` (clamped into the domain).
    pub fn eval(&self, u: f64) -> PathPoint {
        let (j, t) = self.locate(u);
        let w = basis(t);
        let dof = self.dof();
        let comb = |d: usize| -> Vec<f64> {
            (0..dof)
                .map(|k| (0..4).map(|i| w[d][i] * self.controls[j + i][k]).sum())
                .collect()
        };
        PathPoint {
            q: comb(0),
            dq: comb(1),
            ddq: comb(2),
        }
    }

    /// Segment index and local parameter in [0, 1].
    fn locate(&self, u: f64) -> (usize, f64) {
        let segments = self.controls.len() - 3;
        let u = if u.is_finite() {
            u.clamp(0.0, segments as f64)
        } else {
            0.0
        };
        let j = (u.floor() as usize).min(segments - 1);
        (j, u - j as f64)
    }
}

/// Uniform cubic B-spline basis weights at local t: value, first and second
/// derivative.
fn basis(t: f64) -> [[f64; 4]; 3] {
    let s = 1.0 - t;
    [
        [
            s * s * s / 6.0,
            (3.0 * t * t * t - 6.0 * t * t + 4.0) / 6.0,
            (-3.0 * t * t * t + 3.0 * t * t + 3.0 * t + 1.0) / 6.0,
            t * t * t / 6.0,
        ],
        [
            -s * s / 2.0,
            (3.0 * t * t - 4.0 * t) / 2.0,
            (-3.0 * t * t + 2.0 * t + 1.0) / 2.0,
            t * t / 2.0,
        ],
        [s, 3.0 * t - 2.0, 1.0 - 3.0 * t, t],
    ]
}

/// Solves the m×m system with 4 on the diagonal and 1 beside it (Thomas
/// algorithm; the matrix is strictly diagonally dominant, so it is stable).
/// A banded O(m) solve: no dense or sparse factorisation library is needed.
fn solve_tridiagonal(m: usize, rhs: &[f64]) -> Vec<f64> {
    let mut c = vec![0.0; m];
    let mut d = vec![0.0; m];
    let mut denom = 4.0;
    c[0] = 1.0 / denom;
    d[0] = rhs[0] / denom;
    for i in 1..m {
        denom = 4.0 - c[i - 1];
        c[i] = 1.0 / denom;
        d[i] = (rhs[i] - d[i - 1]) / denom;
    }
    let mut x = d;
    for i in (0..m.saturating_sub(1)).rev() {
        x[i] -= c[i] * x[i + 1];
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_its_points_with_natural_ends() {
        let pts: Vec<Vec<f64>> = (0..7)
            .map(|k| vec![(k as f64 * 0.4).sin(), k as f64 * k as f64 * 0.01])
            .collect();
        let s = BSpline::through(&pts).unwrap();
        assert_eq!(s.end(), 6.0);
        for (k, p) in pts.iter().enumerate() {
            let e = s.eval(k as f64);
            for j in 0..2 {
                assert!((e.q[j] - p[j]).abs() < 1e-12, "point {k} joint {j}");
            }
        }
        assert!(s.eval(0.0).ddq.iter().all(|v| v.abs() < 1e-12));
        assert!(s.eval(6.0).ddq.iter().all(|v| v.abs() < 1e-12));
    }

    #[test]
    fn derivatives_match_finite_differences_and_are_continuous() {
        let ctrl: Vec<Vec<f64>> = vec![
            vec![0.0, 0.0],
            vec![0.2, 0.1],
            vec![0.5, 0.6],
            vec![0.4, 1.0],
            vec![0.9, 1.2],
        ];
        let s = BSpline::from_controls(&ctrl).unwrap();
        assert_eq!(s.eval(0.0).q, ctrl[0]);
        let end = s.eval(s.end()).q;
        assert!((end[0] - 0.9).abs() < 1e-12 && (end[1] - 1.2).abs() < 1e-12);
        let h = 1e-6;
        for u in [0.3, 1.0, 1.7, 2.5, 3.9] {
            let (a, b, c) = (s.eval(u - h), s.eval(u), s.eval(u + h));
            for j in 0..2 {
                let fd1 = (c.q[j] - a.q[j]) / (2.0 * h);
                let fd2 = (c.dq[j] - a.dq[j]) / (2.0 * h);
                assert!((fd1 - b.dq[j]).abs() < 1e-6, "u {u}");
                assert!((fd2 - b.ddq[j]).abs() < 1e-5, "u {u}");
            }
        }
        // C² across a knot.
        let (l, r) = (s.eval(2.0 - 1e-9), s.eval(2.0 + 1e-9));
        for j in 0..2 {
            assert!((l.ddq[j] - r.ddq[j]).abs() < 1e-6);
        }
    }

    #[test]
    fn collinear_controls_stay_on_their_line() {
        let ctrl: Vec<Vec<f64>> = [0.0, 0.1, 0.5, 0.55, 1.0]
            .iter()
            .map(|&x| vec![x, 2.0 * x])
            .collect();
        let s = BSpline::from_controls(&ctrl).unwrap();
        let mut prev = -1.0;
        for k in 0..=100 {
            let q = s.eval(s.end() * k as f64 / 100.0).q;
            assert!((q[1] - 2.0 * q[0]).abs() < 1e-12);
            assert!(q[0] >= prev - 1e-12 && (-1e-12..=1.0 + 1e-12).contains(&q[0]));
            prev = q[0];
        }
    }
}
