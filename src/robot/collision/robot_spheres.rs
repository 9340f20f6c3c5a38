//! The sphere model of a robot: every link's shapes covered by spheres
//! ([`crate::robot::geometry::sphere_cover`]), expressed in the link's chain
//! frame, in three levels for early rejection: one bounding sphere per link,
//! groups of at most [`GROUP_SIZE`] neighbouring spheres with their own
//! bounds, then the spheres. Also the list of link pairs the self-collision
//! check visits.
//!
//! The groups matter most for self-collision: the forearm (17 spheres) is
//! always within the hand's and the flange's bounds, and testing every
//! sphere pair there cost most of a check.

use crate::robot::geometry::{bounding_sphere, sphere_cover, Sphere};
use crate::robot::model::Link;
use nalgebra::Vector3;
use std::ops::Range;

/// Most spheres in one group of a link.
pub const GROUP_SIZE: usize = 4;

/// The spheres of one link, in its chain frame.
#[derive(Clone, Debug)]
pub struct LinkSpheres {
    /// Index into [`crate::robot::Robot`]'s links.
    pub link: usize,
    pub frame: usize,
    /// Ordered so that each group's spheres are contiguous.
    pub spheres: Vec<Sphere>,
    /// Each group's bound and its range in `spheres`.
    pub groups: Vec<(Sphere, Range<usize>)>,
    pub bound: Sphere,
}

/// Sphere model of a whole robot.
#[derive(Clone, Debug, Default)]
pub struct RobotSpheres {
    pub links: Vec<LinkSpheres>,
    /// Pairs of indices into `links` checked for self-collision.
    pub pairs: Vec<(usize, usize)>,
}

impl RobotSpheres {
    /// Covers every link with geometry.
    pub fn build(links: &[Link]) -> RobotSpheres {
        let mut out = Vec::new();
        for (i, link) in links.iter().enumerate() {
            let mut spheres = Vec::new();
            for shape in &link.shapes {
                let mut placed = shape.clone();
                placed.pose = link.offset * shape.pose;
                spheres.extend(sphere_cover(&placed));
            }
            if spheres.is_empty() {
                continue;
            }
            let bound = bounding_sphere(&spheres);
            let (spheres, groups) = chunked(spheres);
            out.push(LinkSpheres {
                link: i,
                frame: link.frame,
                spheres,
                groups,
                bound,
            });
        }
        RobotSpheres {
            links: out,
            pairs: Vec::new(),
        }
    }

    /// Keeps the pairs not marked in `allowed` (row-major, links × links).
    pub fn set_pairs(&mut self, links: &[Link], allowed: &[bool]) {
        let n = links.len();
        self.pairs.clear();
        for a in 0..self.links.len() {
            for b in a + 1..self.links.len() {
                let (la, lb) = (self.links[a].link, self.links[b].link);
                if !allowed.get(la * n + lb).copied().unwrap_or(true) {
                    self.pairs.push((a, b));
                }
            }
        }
    }

    /// Total number of spheres.
    pub fn count(&self) -> usize {
        self.links.iter().map(|l| l.spheres.len()).sum()
    }
}

/// `spheres` sorted along the line through their two farthest-apart
/// centres (links are long and thin) and cut into runs of [`GROUP_SIZE`],
/// each with its bounding sphere.
fn chunked(mut spheres: Vec<Sphere>) -> (Vec<Sphere>, Vec<(Sphere, Range<usize>)>) {
    let mut axis = Vector3::x();
    let mut widest = -1.0;
    for a in &spheres {
        for b in &spheres {
            let d = b.center - a.center;
            if d.norm_squared() > widest {
                widest = d.norm_squared();
                axis = d;
            }
        }
    }
    spheres.sort_by(|a, b| {
        a.center
            .coords
            .dot(&axis)
            .total_cmp(&b.center.coords.dot(&axis))
    });
    let groups = (0..spheres.len())
        .step_by(GROUP_SIZE)
        .map(|start| {
            let range = start..(start + GROUP_SIZE).min(spheres.len());
            (bounding_sphere(&spheres[range.clone()]), range)
        })
        .collect();
    (spheres, groups)
}
