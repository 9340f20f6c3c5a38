//! Certified straight motions: conservative advancement on the exact
//! shapes.
//!
//! On the straight joint motion `a → b`, no point of the robot or of the
//! carried object moves more than `D = Σⱼ |Δqⱼ|·Rⱼ` (see
//! [`super::Checker::displacement_bound`]). If the exact clearance at `q(t)`
//! is `c` to the environment and `s` between the robot's own parts, then
//! nothing can touch before the motion has advanced `min(c, s/2) / D` (two
//! parts of the robot may move towards each other). Stepping by that much
//! proves the whole motion free, not only sampled configurations. Where the
//! clearance is smaller than `resolution`, the step is `resolution / D`: the
//! motion is then checked at configurations no more than `resolution`
//! metres of robot motion apart.

use super::exact::{Contact, ExactChecker};

/// Exact distances are computed for pairs closer than this, metres; farther
/// pairs count with their bounding-box distance.
const SWEEP_CAP: f64 = 0.05;

/// Where a straight motion is blocked.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepContact {
    /// Fraction of the motion, 0 to 1.
    pub fraction: f64,
    pub contact: Contact,
}

impl ExactChecker<'_> {
    /// Bound on how far any checked point moves on `a → b`, metres.
    pub fn displacement_bound(&self, a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .zip(&self.reach)
            .map(|((x, y), r)| (y - x).abs() * r)
            .sum()
    }

    /// Proves the straight motion `a → b` (both ends included) free, or
    /// names the first contact found; `resolution` (metres) is the finest
    /// step where the clearance is smaller. Returns the number of
    /// configurations checked.
    pub fn sweep(&self, a: &[f64], b: &[f64], resolution: f64) -> Result<usize, SweepContact> {
        let total = self.displacement_bound(a, b);
        let floor = resolution.max(1e-9);
        let mut q = a.to_vec();
        let mut t = 0.0;
        let mut checks = 0;
        loop {
            for (k, v) in q.iter_mut().enumerate() {
                *v = a[k] + (b[k] - a[k]) * t;
            }
            checks += 1;
            let (env, own) = self
                .clearance(&q, SWEEP_CAP)
                .map_err(|contact| SweepContact {
                    fraction: t,
                    contact,
                })?;
            if t >= 1.0 || total <= 0.0 {
                return Ok(checks);
            }
            let safe = env.min(own * 0.5).max(floor);
            t = (t + safe / total).min(1.0);
        }
    }
}
