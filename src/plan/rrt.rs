//! Bidirectional RRT-Connect (Kuffner & LaValle 2000) in joint space.
//!
//! Two trees grow from the start and the goal. Each iteration samples a
//! configuration uniformly within the joint limits, extends one tree by at
//! most [`RrtOptions::range`] towards it, then greedily connects the other
//! tree to the new node; the trees swap roles every iteration. A search
//! still going after [`RETREAT_AFTER`] iterations seeds each tree with its
//! root's retreat ([`retreat`]): the hand backed out along its approach
//! axis, which is how a hand inside a cage, a shelf or a drawer gets out,
//! and which uniform samples almost never find. Every new node is checked
//! with its edge, in batches of configurations ([`super::edge::step_free`]). The straight start→goal motion is
//! tried first. Sampling uses [`crate::robot::rng::Rng`] from the seed, so a
//! run that ends by success or by the iteration cap is deterministic; the
//! search also stops at [`RrtOptions::time_budget`], whichever comes first.

use super::edge::{distance, edge_free, step_free};
use crate::robot::collision::Checker;
use crate::robot::rng::Rng;
use crate::robot::IkOptions;

/// RRT-Connect settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RrtOptions {
    /// Longest extension step, radians (joint-space Euclidean).
    pub range: f64,
    /// Edge check resolution: metres of robot motion between checks.
    pub resolution: f64,
    /// Iterations before giving up.
    pub max_iterations: usize,
    /// Seconds of search before giving up.
    pub time_budget: f64,
    pub seed: u64,
}

impl Default for RrtOptions {
    fn default() -> Self {
        RrtOptions {
            range: 0.5,
            resolution: super::edge::PLANNING_RESOLUTION,
            max_iterations: 1_000_000,
            time_budget: 2.0,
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
    /// Seconds searched.
    pub elapsed: f64,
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
    let started = std::time::Instant::now();
    let limits = checker.robot().limits().to_vec();
    let mut rng = Rng::new(options.seed);
    let mut trees = [Tree::new(start), Tree::new(goal)];
    let mut sample = vec![0.0; start.len()];
    let mut step = vec![0.0; start.len()];
    let mut iterations = 0;
    for iteration in 0..options.max_iterations {
        iterations = iteration + 1;
        // The clock is read every 64 iterations: cheap next to the checks.
        if iteration % 64 == 63 && started.elapsed().as_secs_f64() > options.time_budget {
            break;
        }
        if iteration == RETREAT_AFTER {
            for tree in &mut trees {
                let mut parent = 0;
                for q in retreat(checker, &tree.node(0).to_vec(), options, &mut scratch) {
                    parent = tree.push(&q, parent);
                }
            }
        }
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
        iterations,
        nodes: trees[0].len() + trees[1].len(),
        elapsed: started.elapsed().as_secs_f64(),
    })
}

/// Iterations of plain search before the trees get their retreats: most
/// problems are solved by then, and a retreat costs some thirty IK solves.
const RETREAT_AFTER: usize = 64;
/// How far [`retreat`] backs the hand out, and in what steps, metres.
const RETREAT_LENGTH: f64 = 0.3;
const RETREAT_STEP: f64 = 0.02;
/// The retreat only seeds the tree (its edges are checked like any other),
/// so 1 mm and 0.5° will do; a goal at a joint limit often allows no better.
const RETREAT_IK: IkOptions = IkOptions {
    position_tolerance: 1e-3,
    orientation_tolerance: 0.5 * std::f64::consts::PI / 180.0,
    restarts: 0,
    iterations: 60,
    q7_step: 0.02,
};

/// The configurations that back the TCP of `root` straight out along its
/// approach axis (−z of the TCP frame), in [`RETREAT_STEP`]s up to
/// [`RETREAT_LENGTH`], each solved by IK from the one before; the chain
/// stops at the first step that IK misses, that jumps in joint space or
/// whose edge is not free.
fn retreat(
    checker: &mut Checker,
    root: &[f64],
    options: &RrtOptions,
    scratch: &mut Vec<f64>,
) -> Vec<Vec<f64>> {
    let robot = checker.robot();
    let tcp = robot.fk_tcp(root);
    let back = tcp.rotation * -nalgebra::Vector3::z();
    let mut chain: Vec<Vec<f64>> = Vec::new();
    let steps = (RETREAT_LENGTH / RETREAT_STEP).round() as usize;
    for k in 1..=steps {
        let previous = chain.last().map_or(root, |q| q.as_slice()).to_vec();
        let mut target = tcp;
        target.translation.vector += back * (k as f64 * RETREAT_STEP);
        // Local IK first: continuous with the step before even where the
        // analytic solver's branches meet (q2 ≈ 0 makes q1 and q3 one axis,
        // and the nearest analytic branch can be radians away).
        let Ok(q) = robot
            .ik_tcp_local(&target, &previous)
            .or_else(|_| robot.ik_tcp_with(&target, &previous, &RETREAT_IK))
        else {
            break;
        };
        // A step of 2 cm moves no joint far; more means IK flipped branch.
        if distance(&previous, &q) > options.range
            || !step_free(checker, &previous, &q, options.resolution, scratch)
        {
            break;
        }
        chain.push(q);
    }
    chain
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
    if !step_free(checker, &from, step, options.resolution, scratch) {
        return Extend::Trapped;
    }
    let i = tree.push(step, near);
    if reached {
        Extend::Reached(i)
    } else {
        Extend::Advanced(i)
    }
}
