//! The sphere model of a robot: every link's shapes covered by spheres
//! ([`crate::robot::geometry::sphere_cover`]), expressed in the link's chain
//! frame, with one bounding sphere per link for early rejection, and the
//! list of link pairs the self-collision check visits.

use crate::robot::geometry::{bounding_sphere, sphere_cover, Sphere};
use crate::robot::model::Link;

/// The spheres of one link, in its chain frame.
#[derive(Clone, Debug)]
pub struct LinkSpheres {
    /// Index into [`crate::robot::Robot`]'s links.
    pub link: usize,
    pub frame: usize,
    pub spheres: Vec<Sphere>,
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
            out.push(LinkSpheres {
                link: i,
                frame: link.frame,
                spheres,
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
