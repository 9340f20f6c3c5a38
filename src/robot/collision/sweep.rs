//! Certified straight motions: conservative advancement on the exact
//! shapes.
//!
//! On the straight joint motion `a → b`, a unit of joint j's motion moves no
//! point on chain frame f more than `R[j][f]` (the chain offsets plus the
//! farthest geometry; see `reach_by_frame`). Two pieces of geometry on
//! frames fa < fb therefore approach each other at no more than
//! `Σ_{fa ≤ j < fb} |Δqⱼ|·R[j][fb]` per unit of the motion (the joints below
//! fa move both rigidly), and geometry on frame f approaches the
//! environment at no more than `Σ_{j < f} |Δqⱼ|·R[j][f]`. If every pair's
//! exact clearance divided by its rate exceeds τ, nothing can touch before
//! the motion has advanced τ: stepping by that much proves the whole motion
//! free, not only sampled configurations. Where the clearance is smaller
//! than `resolution`, the step is that many metres of the fastest motion:
//! the motion is then checked at configurations that close together.

use super::exact::{Contact, ExactChecker};
use super::tally::Rates;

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
    /// The approach rates of the straight motion `a → b` (see the module
    /// docs), metres per unit of the motion.
    fn rates(&self, a: &[f64], b: &[f64]) -> Rates {
        let frames = self.reach.first().map_or(1, |row| row.len());
        let delta: Vec<f64> = a.iter().zip(b).map(|(x, y)| (y - x).abs()).collect();
        let pair = (0..frames)
            .map(|fa| {
                (0..frames)
                    .map(|fb| {
                        let (lo, hi) = (fa.min(fb), fa.max(fb));
                        (lo..hi).map(|j| delta[j] * self.reach[j][hi]).sum()
                    })
                    .collect()
            })
            .collect();
        Rates { pair }
    }

    /// Bound on how far any checked point moves on `a → b`, metres.
    pub fn displacement_bound(&self, a: &[f64], b: &[f64]) -> f64 {
        let rates = self.rates(a, b);
        rates.pair[0].iter().copied().fold(0.0, f64::max)
    }

    /// Proves the straight motion `a → b` (both ends included) free, or
    /// names the first contact found; `resolution` (metres) is the finest
    /// step where the clearance is smaller. Returns the number of
    /// configurations checked.
    pub fn sweep(&self, a: &[f64], b: &[f64], resolution: f64) -> Result<usize, SweepContact> {
        let rates = self.rates(a, b);
        let total = rates.pair[0].iter().copied().fold(0.0, f64::max);
        let floor = if total > 0.0 {
            resolution.max(1e-9) / total
        } else {
            1.0
        };
        let mut q = a.to_vec();
        let mut t = 0.0;
        let mut checks = 0;
        loop {
            for (k, v) in q.iter_mut().enumerate() {
                *v = a[k] + (b[k] - a[k]) * t;
            }
            checks += 1;
            let horizon = self
                .horizon(&q, &rates, SWEEP_CAP)
                .map_err(|contact| SweepContact {
                    fraction: t,
                    contact,
                })?;
            if t >= 1.0 {
                return Ok(checks);
            }
            t = (t + horizon.max(floor)).min(1.0);
        }
    }
}
