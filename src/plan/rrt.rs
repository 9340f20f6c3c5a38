//! Bidirectional RRT-Connect (Kuffner & LaValle 2000) in joint space.
//!
//! Two trees grow from the start and the goal. Each iteration samples a
//! configuration uniformly within the joint limits, extends one tree by at
//! most [`RrtOptions::range`] towards it, then greedily connects the other
//! tree to the new node; the trees swap roles every iteration. Every edge is
//! checked with [`super::edge::edge_free`]. The straight start→goal motion is
//! tried first. Sampling uses [`crate::robot::rng::Rng`] from the seed, so a
//! run is deterministic.

use super::edge::{distance, edge_free};
use crate::robot::collision::Checker;
use crate::robot::rng::Rng;

/// RRT-Connect settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RrtOptions {
    /// Longest extension step, radians (joint-space Euclidean).
    pub range: f64,
    /// Edge check resolution: metres of robot motion between checks.
    pub resolution: f64,
    /// Iterations before giving up.
    pub max_iterations: usize,
    pub seed: u64,
}

impl Default for RrtOptions {
    fn default() -> Self {
        RrtOptions {
            range: 0.5,
            resolution: super::edge::PLANNING_RESOLUTION,
            max_iterations: 20_000,
            seed: 1,
        }
    }
}

struct Tree {
    dof: usize,
    nodes: Vec<f64>,
    parent: Vec<usize>,
}

impl Tree {
    fn new(root: &[f64]) -> Tree {
        Tree {
            dof: root.len(),
            nodes: root.to_vec(),
            parent: vec![usize::MAX],
        }
    }
    fn len(&self) -> usize {
        self.parent.len()
    }
    fn node(&self, i: usize) -> &[f64] {
        &self.nodes[i * self.dof..(i + 1) * self.dof]
    }
    fn push(&mut self, q: &[f64], parent: usize) -> usize {
        self.nodes.extend_from_slice(q);
        self.parent.push(parent);
        self.parent.len() - 1
    }
    fn nearest(&self, q: &[f64]) -> usize {
        let mut best = (f64::INFINITY, 0);
        for i in 0..self.len() {
            let d: f64 = self
                .node(i)
                .iter()
                .zip(q)
                .map(|(a, b)| (a - b) * (a - b))
                .sum();
            if d < best.0 {
                best = (d, i);
            }
        }
        best.1
    }
    /// Root-to-node path.
    fn path_to(&self, mut i: usize) -> Vec<Vec<f64>> {
        let mut out = Vec::new();
        while i != usize::MAX {
            out.push(self.node(i).to_vec());
            i = self.parent[i];
        }
        out.reverse();
        out
    }
}

enum Extend {
    Reached(usize),
    Advanced(usize),
    Trapped,
}

/// Outcome of a failed search.
#[derive(Clone, Debug, PartialEq)]
pub struct SearchFailure {
    pub iterations: usize,
    pub nodes: usize,
}

/// A collision-free piecewise-linear path from `start` to `goal` (both
/// included), or the effort spent. Both ends must be free.
pub fn rrt_connect(
    checker: &mut Checker,
    start: &[f64],
    goal: &[f64],
    options: &RrtOptions,
) -> Result<Vec<Vec<f64>>, SearchFailure> {
    let mut scratch = Vec::with_capacity(start.len());
    if edge_free(checker, start, goal, options.resolution, &mut scratch) {
        return Ok(vec![start.to_vec(), goal.to_vec()]);
    }
    let limits = checker.robot().limits().to_vec();
    let mut rng = Rng::new(options.seed);
    let mut trees = [Tree::new(start), Tree::new(goal)];
    let mut sample = vec![0.0; start.len()];
    let mut step = vec![0.0; start.len()];
    for iteration in 0..options.max_iterations {
        for (v, l) in sample.iter_mut().zip(&limits) {
            *v = rng.range(l.lower, l.upper);
        }
        let (a, b) = if iteration % 2 == 0 { (0, 1) } else { (1, 0) };
        let [t0, t1] = &mut trees;
        let (ta, tb) = if a == 0 { (t0, t1) } else { (t1, t0) };
        let new = match extend(checker, ta, &sample, options, &mut step, &mut scratch) {
            Extend::Trapped => continue,
            Extend::Reached(i) | Extend::Advanced(i) => i,
        };
        let target = ta.node(new).to_vec();
        // Connect: extend tb towards the new node until reached or trapped.
        loop {
            match extend(checker, tb, &target, options, &mut step, &mut scratch) {
                Extend::Advanced(_) => continue,
                Extend::Trapped => break,
                Extend::Reached(j) => {
                    let mut from_a = ta.path_to(new);
                    let mut from_b = tb.path_to(j);
                    from_b.pop(); // same configuration as the new node
                    from_b.reverse();
                    from_a.extend(from_b);
                    if a == 1 {
                        from_a.reverse();
                    }
                    let _ = b;
                    return Ok(from_a);
                }
            }
        }
    }
    Err(SearchFailure {
        iterations: options.max_iterations,
        nodes: trees[0].len() + trees[1].len(),
    })
}

fn extend(
    checker: &mut Checker,
    tree: &mut Tree,
    target: &[f64],
    options: &RrtOptions,
    step: &mut [f64],
    scratch: &mut Vec<f64>,
) -> Extend {
    let near = tree.nearest(target);
    let from = tree.node(near).to_vec();
    let d = distance(&from, target);
    let reached = d <= options.range;
    let t = if reached { 1.0 } else { options.range / d };
    for (k, v) in step.iter_mut().enumerate() {
        *v = from[k] + (target[k] - from[k]) * t;
    }
    if !checker.is_free(step) || !edge_free(checker, &from, step, options.resolution, scratch) {
        return Extend::Trapped;
    }
    let i = tree.push(step, near);
    if reached {
        Extend::Reached(i)
    } else {
        Extend::Advanced(i)
    }
}
