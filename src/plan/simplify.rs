//! Path simplification: greedy vertex removal, then random shortcuts, then
//! vertex removal again.
//!
//! Vertex removal keeps, from each kept vertex, the farthest later vertex
//! reachable by a free straight motion. A random shortcut picks two points
//! on the path (anywhere along its segments) and replaces the stretch
//! between them with a straight motion when that is free and shorter. All
//! checks use the planner's edge resolution; the random source is seeded.

use super::edge::{distance, edge_free, lerp_into};
use crate::robot::collision::Checker;
use crate::robot::rng::Rng;

/// Simplification settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimplifyOptions {
    /// Random shortcut attempts.
    pub shortcuts: usize,
    pub resolution: f64,
    pub seed: u64,
}

impl Default for SimplifyOptions {
    fn default() -> Self {
        SimplifyOptions {
            shortcuts: 10,
            resolution: super::edge::PLANNING_RESOLUTION,
            seed: 2,
        }
    }
}

/// Total joint-space length of a path.
pub fn path_length(path: &[Vec<f64>]) -> f64 {
    path.windows(2).map(|w| distance(&w[0], &w[1])).sum()
}

/// A shorter free path with the same end points.
pub fn simplify(
    checker: &mut Checker,
    path: Vec<Vec<f64>>,
    options: &SimplifyOptions,
) -> Vec<Vec<f64>> {
    let mut scratch = Vec::new();
    let mut path = remove_vertices(checker, path, options.resolution, &mut scratch);
    if path.len() <= 2 {
        return path;
    }
    let mut rng = Rng::new(options.seed);
    let (mut pa, mut pb) = (Vec::new(), Vec::new());
    for _ in 0..options.shortcuts {
        if path.len() <= 2 {
            break;
        }
        let segments = path.len() - 1;
        let (mut i, mut j) = (rng.below(segments), rng.below(segments));
        if i == j {
            continue;
        }
        if i > j {
            std::mem::swap(&mut i, &mut j);
        }
        let (ti, tj) = (rng.unit(), rng.unit());
        lerp_into(&path[i], &path[i + 1], ti, &mut pa);
        lerp_into(&path[j], &path[j + 1], tj, &mut pb);
        let old =
            distance(&pa, &path[i + 1]) + path_length(&path[i + 1..=j]) + distance(&path[j], &pb);
        if distance(&pa, &pb) >= old - 1e-9 {
            continue;
        }
        if edge_free(checker, &pa, &pb, options.resolution, &mut scratch) {
            let mut next = path[..=i].to_vec();
            next.push(pa.clone());
            next.push(pb.clone());
            next.extend_from_slice(&path[j + 1..]);
            path = next;
        }
    }
    remove_vertices(checker, path, options.resolution, &mut scratch)
}

fn remove_vertices(
    checker: &mut Checker,
    path: Vec<Vec<f64>>,
    resolution: f64,
    scratch: &mut Vec<f64>,
) -> Vec<Vec<f64>> {
    if path.len() <= 2 {
        return path;
    }
    let mut out = vec![path[0].clone()];
    let mut i = 0;
    while i + 1 < path.len() {
        let mut j = path.len() - 1;
        while j > i + 1 && !edge_free(checker, &path[i], &path[j], resolution, scratch) {
            j -= 1;
        }
        out.push(path[j].clone());
        i = j;
    }
    out
}
