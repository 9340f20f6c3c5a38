//! The running result of one exact scan: every pair's distance goes in,
//! contacts come out (up to a limit), and, given the approach rates of a
//! straight motion, the earliest fraction of it at which any pair could
//! touch (see [`super::sweep`]).

/// Two things that touch (or come closer than the margin).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Contact {
    pub a: String,
    pub b: String,
    /// Separation in metres (0 when overlapping).
    pub distance: f64,
}

/// Where a pair's distance goes: the contacts, and with motion rates the
/// earliest time any pair could touch.
pub(crate) struct Tally<'r> {
    pub(crate) cap: f64,
    limit: usize,
    pub(crate) rates: Option<&'r Rates>,
    /// The smallest `clearance / rate` over all pairs, in motion fractions.
    pub(crate) horizon: f64,
    pub(crate) contacts: Vec<Contact>,
}

/// How fast the distances of a straight motion can change, metres per unit
/// of the motion: `pair[fa][fb]` bounds the relative motion of geometry on
/// chain frames fa and fb (the base counts as frame 0, so `pair[0][f]` is
/// frame f against the environment).
pub(crate) struct Rates {
    pub(crate) pair: Vec<Vec<f64>>,
}

impl<'r> Tally<'r> {
    pub(crate) fn new(cap: f64, limit: usize) -> Tally<'r> {
        Tally {
            cap,
            limit,
            rates: None,
            horizon: f64::INFINITY,
            contacts: Vec::new(),
        }
    }

    fn advance(&mut self, clearance: f64, fa: usize, fb: usize) {
        if let Some(rates) = self.rates {
            let rate = rates.pair[fa][fb];
            if rate > 0.0 {
                self.horizon = self.horizon.min(clearance.max(0.0) / rate);
            }
        }
    }

    /// Records the distance from geometry on chain frame `frame` to the
    /// environment; false once the tally is full.
    pub(crate) fn env(
        &mut self,
        d: f64,
        margin: f64,
        frame: usize,
        names: impl FnOnce() -> (String, String),
    ) -> bool {
        self.advance(d - margin, 0, frame);
        if d < margin || d <= 0.0 {
            self.push(d, names)
        } else {
            true
        }
    }

    /// Records a self-collision distance between geometry on chain frames
    /// `frames`; false once the tally is full.
    pub(crate) fn self_pair(
        &mut self,
        d: f64,
        frames: (usize, usize),
        names: impl FnOnce() -> (String, String),
    ) -> bool {
        self.advance(d, frames.0, frames.1);
        if d <= 0.0 {
            self.push(d, names)
        } else {
            true
        }
    }

    fn push(&mut self, d: f64, names: impl FnOnce() -> (String, String)) -> bool {
        let (a, b) = names();
        self.contacts.push(Contact {
            a,
            b,
            distance: d.max(0.0),
        });
        self.contacts.len() < self.limit
    }
}
