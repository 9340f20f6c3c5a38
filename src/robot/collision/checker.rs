//! The fast configuration check: the robot's sphere model against the
//! world's solids, the self-collision pairs, and the attached object.
//!
//! Spheres are conservative (they contain the exact link shapes), so a
//! configuration this accepts is free for the exact shapes too. Per link a
//! bounding sphere is tested first, then the bounds of its groups of up to
//! four spheres; a group's spheres are moved into the world only when its
//! bound touches something. No allocation per call.
//!
//! Spheres bulge beyond boxes and thin fingers by up to a centimetre, which
//! rejects a hand placed 5 mm from a cup's rim. Where that matters (goals,
//! straight contact motions, paths that start or end close to something),
//! [`Checker::set_exact_fallback`] lets [`ExactChecker`] decide every
//! configuration the spheres reject: still never free where the exact
//! shapes touch, and the exact cost is paid only near obstacles.

use super::batch::{avx2_available, to_lanes, BatchModel, LaneScratch};
use super::exact::ExactChecker;
use super::lanes::{F8, LANES};
use super::reach::reach;
use super::solid::Solid;
use super::world::{plane_invariant, Attached, World};
use crate::robot::geometry::Sphere;
use crate::robot::Robot;
use nalgebra::{Matrix3, Point3, Vector3};

/// A reusable checker for one robot and world.
pub struct Checker<'a> {
    robot: &'a Robot,
    world: &'a World,
    rot: Vec<(Matrix3<f64>, Vector3<f64>)>,
    /// World group bounds per link set, valid when `moved[i]`; a group's
    /// world spheres, valid when also `group_moved[i][g]`.
    world_spheres: Vec<Vec<Sphere>>,
    world_groups: Vec<Vec<Sphere>>,
    group_moved: Vec<Vec<bool>>,
    moved: Vec<bool>,
    bounds: Vec<Sphere>,
    /// Per link set, the obstacles it can reach (enabled, within its
    /// reach, not a half-space it can neither approach nor leave), with
    /// their bounds side by side.
    candidates: Vec<Candidates>,
    attached_world: Vec<Sphere>,
    /// The attached object's group bounds at the current configuration.
    group_bounds: Vec<Sphere>,
    group_placed: Vec<bool>,
    /// Per joint: a bound on the distance from its axis to any sphere point
    /// it moves (revolute), or 1 (prismatic).
    reach: Vec<f64>,
    /// Whether the exact shapes judge what the spheres reject.
    fallback: bool,
    /// The exact checker, built the first time the fallback is needed (its
    /// parry shapes, and a carried cloud's groups, cost more than most
    /// segments' checks).
    exact: Option<Box<ExactChecker<'a>>>,
    /// The sphere model and obstacles in f32 lanes, for batches.
    batch: BatchModel,
    portable: (Vec<F8>, LaneScratch<false>),
    /// The AVX2 kernel's lanes, when batches run it.
    avx2: Option<(Vec<F8<true>>, LaneScratch<true>)>,
    /// Configurations checked so far.
    pub checks: u64,
}

impl<'a> Checker<'a> {
    pub fn new(robot: &'a Robot, world: &'a World) -> Checker<'a> {
        let sets = &robot.spheres.links;
        let lists = reachable_obstacles(robot, world);
        let candidates = lists
            .iter()
            .map(|list| {
                let mut c = Candidates::default();
                for &j in list {
                    c.push(j, world.obstacles[j].aabb);
                }
                c
            })
            .collect();
        let batch = BatchModel::new(robot, world, &lists);
        let reach = reach(robot, world);
        Checker {
            reach,
            robot,
            world,
            rot: vec![(Matrix3::identity(), Vector3::zeros()); robot.dof() + 1],
            world_spheres: sets.iter().map(|s| s.spheres.clone()).collect(),
            world_groups: sets
                .iter()
                .map(|s| s.groups.iter().map(|g| g.0).collect())
                .collect(),
            group_moved: sets.iter().map(|s| vec![false; s.groups.len()]).collect(),
            moved: vec![false; sets.len()],
            bounds: sets.iter().map(|s| s.bound).collect(),
            candidates,
            attached_world: world
                .attached
                .as_ref()
                .map(|a| a.spheres.clone())
                .unwrap_or_default(),
            group_bounds: world
                .attached
                .as_ref()
                .map(|a| a.groups.iter().map(|g| g.0).collect())
                .unwrap_or_default(),
            group_placed: vec![false; world.attached.as_ref().map_or(0, |a| a.groups.len())],
            fallback: false,
            exact: None,
            avx2: avx2_available().then(|| (Vec::new(), batch.scratch())),
            portable: (Vec::new(), batch.scratch()),
            batch,
            checks: 0,
        }
    }

    /// This checker with [`Checker::set_exact_fallback`] on.
    pub fn with_exact_fallback(mut self) -> Checker<'a> {
        self.set_exact_fallback(true);
        self
    }

    /// Whether configurations the spheres reject go to the exact shapes
    /// (built on first use). Off by default: in open space the spheres
    /// answer alone, and a planner searching clutter would pay the exact
    /// price on every rejected sample.
    pub fn set_exact_fallback(&mut self, on: bool) {
        self.fallback = on;
    }

    /// A bound on how far any point of the robot (or the attached object)
    /// moves on the straight joint motion `a → b`, metres: Σⱼ |Δqⱼ|·Rⱼ with
    /// Rⱼ bounding the distance from joint j's axis to the geometry it moves.
    pub fn displacement_bound(&self, a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .zip(&self.reach)
            .map(|((x, y), r)| (y - x).abs() * r)
            .sum()
    }

    pub fn robot(&self) -> &'a Robot {
        self.robot
    }

    pub fn world(&self) -> &'a World {
        self.world
    }

    #[inline]
    fn place(&self, frame: usize, p: &Point3<f64>) -> Point3<f64> {
        let (r, t) = &self.rot[frame];
        Point3::from(r * p.coords + t)
    }

    /// Places link set `i`'s group bounds, once per configuration.
    fn move_set(&mut self, i: usize) {
        if self.moved[i] {
            return;
        }
        let set = &self.robot.spheres.links[i];
        let (r, t) = self.rot[set.frame];
        for (dst, src) in self.world_groups[i].iter_mut().zip(&set.groups) {
            dst.center = Point3::from(r * src.0.center.coords + t);
        }
        self.group_moved[i].iter_mut().for_each(|m| *m = false);
        self.moved[i] = true;
    }

    /// Places the spheres of group `g` of link set `i` (after
    /// [`Checker::move_set`]), once per configuration; their range.
    #[inline]
    fn move_group(&mut self, i: usize, g: usize) -> std::ops::Range<usize> {
        let set = &self.robot.spheres.links[i];
        let range = set.groups[g].1.clone();
        if !self.group_moved[i][g] {
            let (r, t) = self.rot[set.frame];
            for k in range.clone() {
                self.world_spheres[i][k].center =
                    Point3::from(r * set.spheres[k].center.coords + t);
            }
            self.group_moved[i][g] = true;
        }
        range
    }

    /// Places every sphere of link set `i`.
    fn move_all(&mut self, i: usize) {
        self.move_set(i);
        for g in 0..self.group_moved[i].len() {
            self.move_group(i, g);
        }
    }

    /// Whether `q` is free of collisions (environment with margin, self,
    /// attached object). `q` must have [`Robot::dof`] entries. With the
    /// exact fallback on, a configuration the spheres reject is free when
    /// the exact shapes are.
    pub fn is_free(&mut self, q: &[f64]) -> bool {
        if self.spheres_free(q) {
            return true;
        }
        if !self.fallback {
            return false;
        }
        let (robot, world) = (self.robot, self.world);
        self.exact
            .get_or_insert_with(|| Box::new(ExactChecker::new(robot, world)))
            .is_free(q)
    }

    /// The index of a configuration in collision among `configs`
    /// (row-major, [`Robot::dof`] values each), or None when all are free:
    /// batches of [`LANES`] in f32 lanes ([`super::batch`]), each of which
    /// stops at the first sphere that touches in any lane. The index is the
    /// first of the lanes found touching in the first blocked batch; with
    /// the exact fallback on, that batch's configurations are judged in
    /// order as by [`Checker::is_free`] and it is the first one not free.
    pub fn first_blocked(&mut self, configs: &[f64]) -> Option<usize> {
        let dof = self.robot.dof();
        let batch = LANES * dof;
        (0..configs.len().div_ceil(batch)).find_map(|k| {
            let chunk = &configs[k * batch..((k + 1) * batch).min(configs.len())];
            self.batch_blocked(chunk).map(|i| k * LANES + i)
        })
    }

    /// [`Checker::first_blocked`] for one batch of at most [`LANES`].
    fn batch_blocked(&mut self, configs: &[f64]) -> Option<usize> {
        let dof = self.robot.dof();
        let count = configs.len() / dof;
        if count == 0 {
            return None;
        }
        let scalar =
            |c: &mut Self| (0..count).find(|&i| !c.is_free(&configs[i * dof..(i + 1) * dof]));
        let mask = match &mut self.avx2 {
            Some((q, scratch)) => {
                to_lanes(configs, dof, q).and_then(|_| self.batch.blocked_avx2(q, scratch))
            }
            None => {
                let (q, scratch) = &mut self.portable;
                to_lanes(configs, dof, q).map(|_| self.batch.blocked_portable(q, scratch))
            }
        };
        let Some(mask) = mask else {
            return scalar(self);
        };
        if mask != 0 && self.fallback {
            return scalar(self);
        }
        self.checks += count as u64;
        // Lanes past `count` repeat the last configuration.
        (mask != 0).then(|| (mask.trailing_zeros() as usize).min(count - 1))
    }

    /// Whether batches use the AVX2 kernel (only where the CPU has it; on
    /// by default there) or the portable one; what is now in use. Both
    /// give the same answers.
    pub fn set_avx2(&mut self, on: bool) -> bool {
        self.avx2 = (on && avx2_available()).then(|| (Vec::new(), self.batch.scratch()));
        self.avx2.is_some()
    }

    /// [`Checker::is_free`] by the sphere model alone.
    pub fn spheres_free(&mut self, q: &[f64]) -> bool {
        self.checks += 1;
        self.robot.fk_rt_into(q, &mut self.rot);
        let sets = &self.robot.spheres.links;
        for i in 0..sets.len() {
            self.moved[i] = false;
            self.bounds[i].center = self.place(sets[i].frame, &sets[i].bound.center);
        }
        let margin = self.world.margin;
        let world: &'a World = self.world;
        // Environment, distal links first: they collide most often.
        for i in (0..sets.len()).rev() {
            let b = self.bounds[i];
            let reach = b.radius + margin;
            let (x, y, z) = (b.center.x, b.center.y, b.center.z);
            for k in 0..self.candidates[i].index.len() {
                let list = &self.candidates[i];
                let gap = |lo: &[f64], hi: &[f64], v: f64| (lo[k] - v).max(v - hi[k]).max(0.0);
                let dx = gap(&list.lo[0], &list.hi[0], x);
                let dy = gap(&list.lo[1], &list.hi[1], y);
                let dz = gap(&list.lo[2], &list.hi[2], z);
                if dx * dx + dy * dy + dz * dz >= reach * reach {
                    continue;
                }
                let o = &world.obstacles[list.index[k]];
                if !o.solid.hits(&b.center, reach) {
                    continue;
                }
                self.move_set(i);
                // A point grid answers a big ball slowly: clouds skip the
                // group level.
                let grouped = !matches!(o.solid, Solid::Points(_));
                for g in 0..sets[i].groups.len() {
                    let bound = self.world_groups[i][g];
                    if grouped && !o.solid.hits(&bound.center, bound.radius + margin) {
                        continue;
                    }
                    let range = self.move_group(i, g);
                    if self.world_spheres[i][range]
                        .iter()
                        .any(|s| o.solid.hits(&s.center, s.radius + margin))
                    {
                        return false;
                    }
                }
            }
        }
        // Self-collision.
        for &(a, b) in &self.robot.spheres.pairs {
            let (ba, bb) = (self.bounds[a], self.bounds[b]);
            if (ba.center - bb.center).norm_squared() >= (ba.radius + bb.radius).powi(2) {
                continue;
            }
            self.move_set(a);
            self.move_set(b);
            // Group bound against the other link's bound, then group
            // against group, then sphere against sphere.
            for x in 0..sets[a].groups.len() {
                let ga = self.world_groups[a][x];
                if !overlap(&ga, &bb) {
                    continue;
                }
                for y in 0..sets[b].groups.len() {
                    if !overlap(&ga, &self.world_groups[b][y]) {
                        continue;
                    }
                    let (ra, rb) = (self.move_group(a, x), self.move_group(b, y));
                    for sa in &self.world_spheres[a][ra] {
                        if self.world_spheres[b][rb.clone()]
                            .iter()
                            .any(|sb| overlap(sa, sb))
                        {
                            return false;
                        }
                    }
                }
            }
        }
        self.attached_free()
    }

    /// The attached object, coarse to fine: its bound, then each group's
    /// bound, then the group's spheres (placed once per configuration).
    fn attached_free(&mut self) -> bool {
        let world: &'a World = self.world;
        let Some(att) = &world.attached else {
            return true;
        };
        let n = self.robot.dof();
        let (rf, tf) = self.rot[n];
        let tip = &self.robot.tip_offset;
        let (r, t) = (
            rf * tip.rotation.to_rotation_matrix().matrix(),
            rf * tip.translation.vector + tf,
        );
        let place = |s: &Sphere| Sphere {
            center: Point3::from(r * s.center.coords + t),
            radius: s.radius,
        };
        let bound = place(&att.bound);
        for (g, (b, _)) in self.group_bounds.iter_mut().zip(&att.groups) {
            *g = place(b);
        }
        self.group_placed.iter_mut().for_each(|p| *p = false);
        let margin = self.world.margin;
        if att.check_environment {
            for o in self.world.obstacles.iter().filter(|o| o.enabled) {
                if !o.near(&bound.center, bound.radius + margin) {
                    continue;
                }
                for (gi, (_, range)) in att.groups.iter().enumerate() {
                    let gb = self.group_bounds[gi];
                    if !o.near(&gb.center, gb.radius + margin) {
                        continue;
                    }
                    self.place_group(att, gi, &r, &t);
                    if self.attached_world[range.clone()]
                        .iter()
                        .any(|s| o.solid.hits(&s.center, s.radius + margin))
                    {
                        return false;
                    }
                }
            }
        }
        // Against arm links not rigidly attached to the hand.
        let sets = &self.robot.spheres.links;
        for i in 0..sets.len() {
            if sets[i].frame == n {
                continue;
            }
            let b = self.bounds[i];
            if !overlap(&b, &bound) {
                continue;
            }
            for (gi, (_, range)) in att.groups.iter().enumerate() {
                if !overlap(&b, &self.group_bounds[gi]) {
                    continue;
                }
                self.place_group(att, gi, &r, &t);
                self.move_all(i);
                for sa in &self.attached_world[range.clone()] {
                    if self.world_spheres[i].iter().any(|sb| overlap(sa, sb)) {
                        return false;
                    }
                }
            }
        }
        true
    }
}

impl Checker<'_> {
    /// Moves group `gi` of the attached spheres into the world by (r, t),
    /// once per configuration.
    #[inline]
    fn place_group(&mut self, att: &Attached, gi: usize, r: &Matrix3<f64>, t: &Vector3<f64>) {
        if self.group_placed[gi] {
            return;
        }
        for k in att.groups[gi].1.clone() {
            let s = &att.spheres[k];
            self.attached_world[k] = Sphere {
                center: Point3::from(r * s.center.coords + t),
                radius: s.radius,
            };
        }
        self.group_placed[gi] = true;
    }
}

/// Per link set, the obstacles it can reach: enabled, within its reach, and
/// not a half-space it can neither approach nor leave.
fn reachable_obstacles(robot: &Robot, world: &World) -> Vec<Vec<usize>> {
    let sets = &robot.spheres.links;
    let mut out = Vec::with_capacity(sets.len());
    // Frame 1's origin lies on the first joint's axis, so it never moves
    // when that joint is revolute: a link beyond it stays within a ball
    // around it, and obstacles outside that ball are never checked.
    let pivot = robot
        .joints
        .first()
        .filter(|j| j.kind == crate::robot::JointKind::Revolute)
        .map(|j| Point3::from(j.origin.translation.vector));
    let offsets: Vec<f64> = robot
        .joints
        .iter()
        .map(|j| j.origin.translation.vector.norm())
        .collect();
    for set in sets {
        let ball = pivot.filter(|_| set.frame >= 1).map(|p| {
            let inside = set
                .spheres
                .iter()
                .map(|s| s.center.coords.norm() + s.radius)
                .fold(0.0, f64::max);
            (p, offsets[1..set.frame].iter().sum::<f64>() + inside)
        });
        let mut list = Vec::new();
        for (j, o) in world.obstacles.iter().enumerate() {
            let out_of_reach = ball.is_some_and(|(p, r)| !o.solid.hits(&p, r + world.margin));
            let skip = !o.enabled
                || out_of_reach
                || match &o.solid {
                    Solid::HalfSpace { normal, .. } => plane_invariant(robot, set.frame, normal),
                    _ => false,
                };
            if !skip {
                list.push(j);
            }
        }
        out.push(list);
    }
    out
}

#[inline(always)]
fn overlap(a: &Sphere, b: &Sphere) -> bool {
    (a.center - b.center).norm_squared() < (a.radius + b.radius).powi(2)
}

/// Obstacles a link set is checked against, their boxes as columns
/// (unbounded ones as ±∞) for a tight first test.
#[derive(Default)]
struct Candidates {
    index: Vec<usize>,
    lo: [Vec<f64>; 3],
    hi: [Vec<f64>; 3],
}

impl Candidates {
    fn push(&mut self, index: usize, aabb: Option<(Vector3<f64>, Vector3<f64>)>) {
        let (lo, hi) = aabb.unwrap_or((
            Vector3::repeat(f64::NEG_INFINITY),
            Vector3::repeat(f64::INFINITY),
        ));
        self.index.push(index);
        for a in 0..3 {
            self.lo[a].push(lo[a]);
            self.hi[a].push(hi[a]);
        }
    }
}
