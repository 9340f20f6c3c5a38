//! Scalar time laws u(t) along a path: what turns a geometric path into a
//! trajectory.
//!
//! - [`Piecewise`]: the TOPP result, constant ü on each grid interval (u̇
//!   continuous, ü steps).
//! - [`BoxFiltered`]: that law averaged over a sliding window of width W.
//!   Averaging commutes with differentiation, so the filtered ü is
//!   (u̇(t) − u̇(t − W)) / W: continuous, with a third derivative bounded by
//!   the largest ü step over W. This is what makes the joint jerk finite; the
//!   trajectory gets W longer and stays on the path exactly (only the timing
//!   changes).
//! - [`Stretched`]: a law played k ≥ 1 times slower: velocity ÷ k,
//!   acceleration ÷ k², jerk ÷ k³ exactly, so it restores any limit.
//! - [`Ruckig`]: a jerk-limited rest-to-rest law from the ruckig crate.

use super::topp::ToppSolution;

/// u, u̇, ü at a time.
pub type State = (f64, f64, f64);

/// A scalar time law from rest at u = 0 to rest at u = [`Law::end`].
pub trait Law {
    /// Seconds.
    fn duration(&self) -> f64;
    /// u, u̇, ü at `t` (held at rest outside [0, duration]).
    fn at(&self, t: f64) -> State;
}

/// Constant acceleration on each interval of the TOPP grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Piecewise {
    /// Interval start times (s), positions, speeds and accelerations.
    t: Vec<f64>,
    u: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    /// ∫₀^{t_i} u dt, for the box filter.
    integral: Vec<f64>,
    end_time: f64,
    end: f64,
}

impl Piecewise {
    /// The law that a TOPP solution describes.
    pub fn from_topp(sol: &ToppSolution) -> Piecewise {
        let n = sol.b.len() - 1;
        let (mut t, mut u, mut v, mut a, mut integral) = (
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        );
        let (mut time, mut area) = (0.0, 0.0);
        for i in 0..n {
            let (v0, v1) = (sol.b[i].sqrt(), sol.b[i + 1].sqrt());
            let dt = 2.0 * sol.du / (v0 + v1);
            let acc = (v1 - v0) / dt;
            let u0 = i as f64 * sol.du;
            t.push(time);
            u.push(u0);
            v.push(v0);
            a.push(acc);
            integral.push(area);
            area += u0 * dt + v0 * dt * dt / 2.0 + acc * dt * dt * dt / 6.0;
            time += dt;
        }
        Piecewise {
            t,
            u,
            v,
            a,
            integral,
            end_time: time,
            end: n as f64 * sol.du,
        }
    }

    /// Interval index holding `t` (t within [0, end_time)).
    fn interval(&self, t: f64) -> usize {
        self.t.partition_point(|&s| s <= t).saturating_sub(1)
    }

    /// ∫₀^t u dt, with u = 0 before the start and the end value after it.
    fn integral(&self, t: f64) -> f64 {
        if t <= 0.0 {
            return 0.0;
        }
        if t >= self.end_time {
            let last = self.t.len() - 1;
            let dt = self.end_time - self.t[last];
            let full = self.integral[last]
                + self.u[last] * dt
                + self.v[last] * dt * dt / 2.0
                + self.a[last] * dt * dt * dt / 6.0;
            return full + self.end * (t - self.end_time);
        }
        let i = self.interval(t);
        let s = t - self.t[i];
        self.integral[i] + self.u[i] * s + self.v[i] * s * s / 2.0 + self.a[i] * s * s * s / 6.0
    }
}

impl Law for Piecewise {
    fn duration(&self) -> f64 {
        self.end_time
    }

    fn at(&self, t: f64) -> State {
        if t <= 0.0 {
            return (0.0, 0.0, 0.0);
        }
        if t >= self.end_time {
            return (self.end, 0.0, 0.0);
        }
        let i = self.interval(t);
        let s = t - self.t[i];
        let u = self.u[i] + self.v[i] * s + self.a[i] * s * s / 2.0;
        (u.min(self.end), self.v[i] + self.a[i] * s, self.a[i])
    }
}

/// A [`Piecewise`] law averaged over the trailing window `width` (s).
#[derive(Clone, Debug, PartialEq)]
pub struct BoxFiltered {
    pub inner: Piecewise,
    pub width: f64,
}

impl Law for BoxFiltered {
    fn duration(&self) -> f64 {
        self.inner.duration() + self.width
    }

    fn at(&self, t: f64) -> State {
        let w = self.width;
        let (t0, t1) = (t - w, t);
        let u = (self.inner.integral(t1) - self.inner.integral(t0)) / w;
        let (u1, v1, _) = self.inner.at(t1);
        let (u0, v0, _) = self.inner.at(t0);
        (u.clamp(0.0, self.inner.end), (u1 - u0) / w, (v1 - v0) / w)
    }
}

/// A law played `factor` ≥ 1 times slower.
pub struct Stretched<'a> {
    pub inner: &'a dyn Law,
    pub factor: f64,
}

impl Law for Stretched<'_> {
    fn duration(&self) -> f64 {
        self.inner.duration() * self.factor
    }

    fn at(&self, t: f64) -> State {
        let k = self.factor;
        let (u, v, a) = self.inner.at(t / k);
        (u, v / k, a / (k * k))
    }
}

/// A one-dimensional ruckig profile (see [`super::jerk`]).
pub struct Ruckig {
    pub trajectory: ruckig::Trajectory,
    pub end: f64,
}

impl Law for Ruckig {
    fn duration(&self) -> f64 {
        self.trajectory.get_duration()
    }

    fn at(&self, t: f64) -> State {
        let d = self.duration();
        if t >= d {
            return (self.end, 0.0, 0.0);
        }
        let (p, v, a) = self.trajectory.at_time(t.max(0.0));
        (
            p.first().copied().unwrap_or(0.0).clamp(0.0, self.end),
            v.first().copied().unwrap_or(0.0),
            a.first().copied().unwrap_or(0.0),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn topp_like() -> ToppSolution {
        // u̇² rising then falling on ten intervals of 0.1.
        let b: Vec<f64> = (0..=10)
            .map(|i| (i.min(10 - i) as f64 * 0.2).max(0.0))
            .collect();
        ToppSolution {
            du: 0.1,
            b,
            solve_time: 0.0,
        }
    }

    #[test]
    fn piecewise_law_is_consistent_and_ends_at_rest() {
        let law = Piecewise::from_topp(&topp_like());
        let sol = topp_like();
        assert!((law.duration() - sol.duration()).abs() < 1e-12);
        assert_eq!(law.at(law.duration() + 1.0), (1.0, 0.0, 0.0));
        // Speed is continuous and integrates to the position.
        let h = 1e-5;
        for k in 1..50 {
            let t = law.duration() * k as f64 / 50.0;
            let (u0, _, _) = law.at(t - h);
            let (u1, _, _) = law.at(t + h);
            let (_, v, _) = law.at(t);
            assert!(((u1 - u0) / (2.0 * h) - v).abs() < 1e-4, "t {t}");
        }
    }

    #[test]
    fn box_filter_keeps_the_ends_and_bounds_the_jerk() {
        let law = BoxFiltered {
            inner: Piecewise::from_topp(&topp_like()),
            width: 0.05,
        };
        assert_eq!(law.at(0.0).1, 0.0);
        let end = law.at(law.duration());
        assert!((end.0 - 1.0).abs() < 1e-12 && end.1.abs() < 1e-12 && end.2.abs() < 1e-12);
        // ü is continuous: its steps at 1 kHz are bounded by the inner law's
        // largest ü step over W times dt / W.
        let amax = law.inner.a.iter().fold(0.0f64, |m, a| m.max(a.abs()));
        let dt = 1e-3;
        let mut prev = law.at(0.0).2;
        let mut t = dt;
        while t <= law.duration() {
            let a = law.at(t).2;
            assert!(
                (a - prev).abs() <= 2.0 * amax * dt / law.width + 1e-9,
                "t {t}"
            );
            prev = a;
            t += dt;
        }
    }

    #[test]
    fn stretching_scales_each_derivative() {
        let inner = Piecewise::from_topp(&topp_like());
        let s = Stretched {
            inner: &inner,
            factor: 2.0,
        };
        assert!((s.duration() - 2.0 * inner.duration()).abs() < 1e-12);
        let (u, v, a) = inner.at(0.3);
        let (us, vs, as_) = s.at(0.6);
        assert!(
            (u - us).abs() < 1e-12 && (v / 2.0 - vs).abs() < 1e-12 && (a / 4.0 - as_).abs() < 1e-12
        );
    }
}
