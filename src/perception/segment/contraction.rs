//! Greedy additive edge contraction: clustering by signed affinities, so
//! that a "these two are apart" cannot be undone behind its back by a third
//! piece that touches both (the pairwise rule's weakness on real frames: a
//! mug's dark rim between the mug and a bottle, an eraser between a robot
//! toy and a box).
//!
//! Every edge carries a weight: positive for "one object" (its contacts),
//! negative for "apart". The heaviest positive edge is contracted first;
//! the two clusters' edges to a third cluster then add up, so a strong
//! "apart" outweighs a weak join through a neighbour. It stops when no
//! positive edge is left. This is the GAEC heuristic for correlation
//! clustering (Keuper et al., ICCV 2015).

use super::disjoint::DisjointSets;
use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};

/// An undirected edge `(a, b, weight)` between two nodes.
pub type SignedEdge = (u32, u32, f64);

/// A candidate contraction in the heap: weight, then the lower and higher
/// node (for a deterministic order among equal weights), then the version of
/// the edge it was pushed at (stale entries are skipped).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Candidate {
    weight: f64,
    a: u32,
    b: u32,
    version: u32,
}

impl Eq for Candidate {}

impl Ord for Candidate {
    fn cmp(&self, other: &Self) -> Ordering {
        self.weight
            .total_cmp(&other.weight)
            .then_with(|| other.a.cmp(&self.a))
            .then_with(|| other.b.cmp(&self.b))
    }
}

impl PartialOrd for Candidate {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Unites in `sets` the clusters that greedy additive contraction of
/// `edges` forms over nodes `0..n`. Nodes `sets` already joins start as one
/// cluster, with their edges added up. Parallel edges add up too.
pub fn contract(sets: &mut DisjointSets, n: usize, edges: &[SignedEdge]) {
    // Edges of each cluster root: neighbour root → (weight, version).
    let mut adjacent: Vec<HashMap<u32, (f64, u32)>> = vec![HashMap::new(); n];
    for &(a, b, w) in edges {
        let (ra, rb) = (sets.find(a), sets.find(b));
        if ra != rb {
            adjacent[ra as usize].entry(rb).or_insert((0.0, 0)).0 += w;
            adjacent[rb as usize].entry(ra).or_insert((0.0, 0)).0 += w;
        }
    }
    let mut heap = BinaryHeap::new();
    for (a, edges) in adjacent.iter().enumerate() {
        for (&b, &(weight, version)) in edges {
            if (a as u32) < b && weight > 0.0 {
                heap.push(Candidate {
                    weight,
                    a: a as u32,
                    b,
                    version,
                });
            }
        }
    }
    while let Some(c) = heap.pop() {
        // Stale: one end has joined another cluster, or the edge changed.
        let current = adjacent[c.a as usize].get(&c.b);
        if sets.find(c.a) != c.a || sets.find(c.b) != c.b || current != Some(&(c.weight, c.version))
        {
            continue;
        }
        sets.union(c.a, c.b);
        let root = sets.find(c.a);
        let gone = if root == c.a { c.b } else { c.a };
        let moved = std::mem::take(&mut adjacent[gone as usize]);
        adjacent[root as usize].remove(&gone);
        for (other, (w, _)) in moved {
            if other == root {
                continue;
            }
            adjacent[other as usize].remove(&gone);
            let entry = adjacent[root as usize].entry(other).or_insert((0.0, 0));
            entry.0 += w;
            entry.1 += 1;
            let updated = *entry;
            adjacent[other as usize].insert(root, updated);
            if updated.0 > 0.0 {
                let (a, b) = (root.min(other), root.max(other));
                heap.push(Candidate {
                    weight: updated.0,
                    a,
                    b,
                    version: updated.1,
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn clusters(n: usize, edges: &[SignedEdge]) -> Vec<u32> {
        let mut sets = DisjointSets::new(n);
        contract(&mut sets, n, edges);
        (0..n as u32).map(|x| sets.find(x)).collect()
    }

    #[test]
    fn a_strong_apart_outweighs_a_weak_join_through_a_third_node() {
        // 0 and 1 apart by 10; 2 joins 0 by 8 and 1 by 3: {0, 2} and {1}.
        let c = clusters(3, &[(0, 1, -10.0), (0, 2, 8.0), (2, 1, 3.0)]);
        assert_eq!(c[0], c[2]);
        assert_ne!(c[0], c[1]);
    }

    #[test]
    fn a_weak_apart_is_overruled_by_strong_joins() {
        let c = clusters(3, &[(0, 1, -2.0), (0, 2, 8.0), (2, 1, 5.0)]);
        assert_eq!(c[0], c[1]);
        assert_eq!(c[1], c[2]);
    }

    #[test]
    fn positive_chains_join_and_negative_edges_alone_join_nothing() {
        let c = clusters(5, &[(0, 1, 1.0), (1, 2, 1.0), (3, 4, -1.0)]);
        assert_eq!((c[0], c[1]), (c[2], c[2]));
        assert_ne!(c[3], c[4]);
        assert_ne!(c[0], c[3]);
    }

    #[test]
    fn clusters_already_joined_add_their_edges() {
        // 0 and 1 start as one; their edges to 2 add up to −1: apart.
        let mut sets = DisjointSets::new(3);
        sets.union(0, 1);
        contract(&mut sets, 3, &[(0, 2, 4.0), (1, 2, -5.0)]);
        assert_ne!(sets.find(0), sets.find(2));
    }
}
