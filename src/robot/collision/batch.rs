//! The batched check: eight configurations at once, as in VAMP (Thomason,
//! Kingston & Kavraki, ICRA 2024), one configuration per f32 lane
//! ([`F8<A>`]).
//!
//! Forward kinematics runs on the lanes (structure of arrays: every matrix
//! entry is eight values), then the sphere model is tested against the
//! obstacles, itself and the carried object in the same lanes, coarse to
//! fine as in the scalar [`super::Checker`]: a link's bound, its groups'
//! bounds, its spheres. A level is entered when any lane touches, and the
//! check ends at the first sphere that touches in any lane.
//!
//! Conservative: every radius is grown by [`PAD`], which covers the f32
//! rounding of the kinematics and of the obstacles (a few µm at most over
//! the Panda's reach; `tests` measures it), so a lane called free is free
//! for the f64 spheres and so for the exact shapes. A point cloud is asked
//! in lanes too: its bounding box and its distance field decide most
//! lanes; the lanes left in the field's band scan their points in f64.
//!
//! The kernel [`blocked`] is compiled twice: for AVX2 (chosen at run time
//! when the CPU has it) and portably.

use super::lane_fk::{forward_kinematics, lane_joint, LaneJoint};
use super::lanes::{axpy3, v3, F8};
use super::solid::{PointGrid, Solid};
use super::world::World;
use crate::robot::geometry::Sphere;
use crate::robot::Robot;
use std::ops::Range;
use std::sync::Arc;

/// Metres added to every sphere's radius in lanes: covers f32 rounding.
pub const PAD: f32 = 1e-4;

/// A sphere in its frame, f32.
#[derive(Clone, Copy, Debug)]
struct Local {
    c: [f32; 3],
    r: f32,
}

impl Local {
    fn of(s: &Sphere) -> Local {
        Local {
            c: [s.center.x as f32, s.center.y as f32, s.center.z as f32],
            r: s.radius as f32,
        }
    }
}

/// The spheres of one link set (or the carried object) in lanes form.
struct LaneSet {
    frame: usize,
    spheres: Vec<Local>,
    groups: Vec<(Local, Range<usize>)>,
    bound: Local,
    /// Indices into [`BatchModel::obstacles`].
    candidates: Vec<usize>,
}

enum LaneSolid {
    Box {
        rt: [[f32; 3]; 3],
        t: [f32; 3],
        half: [f32; 3],
    },
    Cylinder {
        rt: [[f32; 3]; 3],
        t: [f32; 3],
        radius: f32,
        half_height: f32,
    },
    Ball {
        c: [f32; 3],
        r: f32,
    },
    HalfSpace {
        normal: [f32; 3],
        offset: f32,
    },
    Points(Arc<PointGrid>),
}

struct LaneObstacle {
    solid: LaneSolid,
    lo: [f32; 3],
    hi: [f32; 3],
}

/// Everything the lanes kernel reads: the chain, the spheres, the
/// obstacles, in f32.
pub(super) struct BatchModel {
    joints: Vec<LaneJoint>,
    /// The robot's link sets, then the carried object (if any) on the last
    /// chain frame.
    sets: Vec<LaneSet>,
    /// Pairs of `sets` tested against each other without margin.
    pairs: Vec<(usize, usize)>,
    obstacles: Vec<LaneObstacle>,
    margin: f32,
}

/// Per-batch scratch: frames and placed bounds, group bounds and spheres.
pub(super) struct LaneScratch<const A: bool> {
    rot: Vec<[[F8<A>; 3]; 3]>,
    trans: Vec<[F8<A>; 3]>,
    bounds: Vec<[F8<A>; 3]>,
    groups: Vec<Vec<[F8<A>; 3]>>,
    centres: Vec<Vec<[F8<A>; 3]>>,
    placed: Vec<bool>,
}

fn f3(v: &nalgebra::Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn rows(m: &nalgebra::Matrix3<f64>) -> [[f32; 3]; 3] {
    [0, 1, 2].map(|i| [0, 1, 2].map(|k| m[(i, k)] as f32))
}

impl BatchModel {
    /// The model of `robot` in `world`; `candidates[i]` are the obstacles
    /// link set i is checked against (the scalar checker's lists).
    pub(super) fn new(robot: &Robot, world: &World, candidates: &[Vec<usize>]) -> BatchModel {
        let joints = robot.joint_rt.iter().map(lane_joint).collect();
        let mut sets: Vec<LaneSet> = robot
            .spheres
            .links
            .iter()
            .zip(candidates)
            .map(|(s, c)| LaneSet {
                frame: s.frame,
                spheres: s.spheres.iter().map(Local::of).collect(),
                groups: s
                    .groups
                    .iter()
                    .map(|(b, r)| (Local::of(b), r.clone()))
                    .collect(),
                bound: Local::of(&s.bound),
                candidates: c.clone(),
            })
            .collect();
        let mut pairs = robot.spheres.pairs.clone();
        if let Some(att) = &world.attached {
            // The carried object's spheres, moved from the TCP frame into
            // the last chain frame.
            let n = robot.dof();
            let tip = robot.tip_offset;
            let to_frame = |s: &Sphere| {
                Local::of(&Sphere {
                    center: tip * s.center,
                    radius: s.radius,
                })
            };
            let index = sets.len();
            for (i, set) in robot.spheres.links.iter().enumerate() {
                if set.frame != n {
                    pairs.push((i, index));
                }
            }
            sets.push(LaneSet {
                frame: n,
                spheres: att.spheres.iter().map(to_frame).collect(),
                groups: att
                    .groups
                    .iter()
                    .map(|(b, r)| (to_frame(b), r.clone()))
                    .collect(),
                bound: to_frame(&att.bound),
                candidates: match att.check_environment {
                    true => (0..world.obstacles.len())
                        .filter(|&j| world.obstacles[j].enabled)
                        .collect(),
                    false => Vec::new(),
                },
            });
        }
        let obstacles = world
            .obstacles
            .iter()
            .map(|o| {
                let (lo, hi) = match o.aabb {
                    Some((lo, hi)) => (f3(&lo), f3(&hi)),
                    None => ([f32::NEG_INFINITY; 3], [f32::INFINITY; 3]),
                };
                LaneObstacle {
                    solid: lane_solid(&o.solid),
                    lo,
                    hi,
                }
            })
            .collect();
        BatchModel {
            joints,
            sets,
            pairs,
            obstacles,
            margin: world.margin as f32,
        }
    }

    pub(super) fn scratch<const A: bool>(&self) -> LaneScratch<A> {
        let frames = self.joints.len() + 1;
        LaneScratch {
            rot: vec![[[F8::<A>::ZERO; 3]; 3]; frames],
            trans: vec![[F8::<A>::ZERO; 3]; frames],
            bounds: vec![[F8::<A>::ZERO; 3]; self.sets.len()],
            groups: self
                .sets
                .iter()
                .map(|s| vec![[F8::<A>::ZERO; 3]; s.groups.len()])
                .collect(),
            centres: self
                .sets
                .iter()
                .map(|s| vec![[F8::<A>::ZERO; 3]; s.spheres.len()])
                .collect(),
            placed: vec![false; self.sets.len()],
        }
    }

    /// The lanes in collision (a non-empty subset when any is), for joint
    /// values `q[j]` per lane, by the portable kernel.
    pub(super) fn blocked_portable(&self, q: &[F8], scratch: &mut LaneScratch<false>) -> u8 {
        blocked(self, q, scratch)
    }

    /// [`BatchModel::blocked_portable`] by the AVX2 kernel, or None where
    /// the CPU has no AVX2.
    pub(super) fn blocked_avx2(
        &self,
        q: &[F8<true>],
        scratch: &mut LaneScratch<true>,
    ) -> Option<u8> {
        #[cfg(target_arch = "x86_64")]
        if avx2_available() {
            // SAFETY: the CPU has AVX2.
            return Some(unsafe { blocked_avx2(self, q, scratch) });
        }
        let _ = (q, scratch);
        None
    }
}

/// Whether this CPU runs the AVX2 kernel.
pub(super) fn avx2_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    return std::arch::is_x86_feature_detected!("avx2");
    #[cfg(not(target_arch = "x86_64"))]
    false
}

fn lane_solid(s: &Solid) -> LaneSolid {
    match s {
        Solid::Box { rt, t, half } => LaneSolid::Box {
            rt: rows(rt),
            t: f3(t),
            half: f3(half),
        },
        Solid::Cylinder {
            rt,
            t,
            radius,
            half_height,
        } => LaneSolid::Cylinder {
            rt: rows(rt),
            t: f3(t),
            radius: *radius as f32,
            half_height: *half_height as f32,
        },
        Solid::Ball { center, radius } => LaneSolid::Ball {
            c: f3(&center.coords),
            r: *radius as f32,
        },
        Solid::HalfSpace { normal, offset } => LaneSolid::HalfSpace {
            normal: f3(normal),
            offset: *offset as f32,
        },
        Solid::Points(grid) => LaneSolid::Points(grid.clone()),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn blocked_avx2(model: &BatchModel, q: &[F8<true>], scratch: &mut LaneScratch<true>) -> u8 {
    blocked(model, q, scratch)
}

/// The kernel: FK on the lanes, then environment (distal sets first),
/// self-collision and the carried object.
#[inline(always)]
fn blocked<const A: bool>(model: &BatchModel, q: &[F8<A>], s: &mut LaneScratch<A>) -> u8 {
    forward_kinematics(&model.joints, q, &mut s.rot, &mut s.trans);
    for (i, set) in model.sets.iter().enumerate() {
        s.bounds[i] = place(s, set.frame, &set.bound.c);
        s.placed[i] = false;
    }
    let margin = model.margin + PAD;
    for i in (0..model.sets.len()).rev() {
        let hit = environment(model, i, margin, s);
        if hit != 0 {
            return hit;
        }
    }
    for &(a, b) in &model.pairs {
        let hit = pair(model, a, b, s);
        if hit != 0 {
            return hit;
        }
    }
    0
}

/// A local point of chain frame `frame` in the world, per lane.
#[inline(always)]
fn place<const A: bool>(s: &LaneScratch<A>, frame: usize, p: &[f32; 3]) -> [F8<A>; 3] {
    let (r, t) = (&s.rot[frame], &s.trans[frame]);
    let mut out = *t;
    for (col, w) in r.iter().zip(p) {
        out = axpy3(out, *col, F8::<A>::splat(*w));
    }
    out
}

/// Places every sphere and group bound of set `i`, once per batch.
#[inline(always)]
fn place_set<const A: bool>(model: &BatchModel, i: usize, s: &mut LaneScratch<A>) {
    if s.placed[i] {
        return;
    }
    let set = &model.sets[i];
    for k in 0..set.spheres.len() {
        let c = place(s, set.frame, &set.spheres[k].c);
        s.centres[i][k] = c;
    }
    for g in 0..set.groups.len() {
        let c = place(s, set.frame, &set.groups[g].0.c);
        s.groups[i][g] = c;
    }
    s.placed[i] = true;
}

/// Set `i` against its candidate obstacles: the lanes of the first sphere
/// that touches one, or 0.
#[inline(always)]
fn environment<const A: bool>(
    model: &BatchModel,
    i: usize,
    margin: f32,
    s: &mut LaneScratch<A>,
) -> u8 {
    let set = &model.sets[i];
    if set.candidates.is_empty() {
        return 0;
    }
    let bound = s.bounds[i];
    let reach = F8::<A>::splat(set.bound.r + margin);
    for &o in &set.candidates {
        let obstacle = &model.obstacles[o];
        if box_gap2(&obstacle.lo, &obstacle.hi, &bound).lt(reach * reach) == 0
            || solid_hits(&obstacle.solid, &bound, reach) == 0
        {
            continue;
        }
        place_set(model, i, s);
        // A point grid answers a big ball slowly: clouds skip the groups.
        let grouped = !matches!(obstacle.solid, LaneSolid::Points(_));
        for (g, (gb, range)) in set.groups.iter().enumerate() {
            if grouped {
                let c = s.groups[i][g];
                if solid_hits(&obstacle.solid, &c, F8::<A>::splat(gb.r + margin)) == 0 {
                    continue;
                }
            }
            for k in range.clone() {
                let r = F8::<A>::splat(set.spheres[k].r + margin);
                let hit = solid_hits(&obstacle.solid, &s.centres[i][k], r);
                if hit != 0 {
                    return hit;
                }
            }
        }
    }
    0
}

/// Squared distance from each lane's point to the box `[lo, hi]`.
#[inline(always)]
fn box_gap2<const A: bool>(lo: &[f32; 3], hi: &[f32; 3], c: &[F8<A>; 3]) -> F8<A> {
    let mut d2 = F8::<A>::ZERO;
    for k in 0..3 {
        let d = (F8::<A>::splat(lo[k]) - c[k])
            .max(c[k] - F8::<A>::splat(hi[k]))
            .max(F8::<A>::ZERO);
        d2 = d2 + d * d;
    }
    d2
}

/// `rt · (c − t)` per lane.
#[inline(always)]
fn to_local<const A: bool>(rt: &[[f32; 3]; 3], t: &[f32; 3], c: &[F8<A>; 3]) -> [F8<A>; 3] {
    let d = v3!(|k| c[k] - F8::<A>::splat(t[k]));
    v3!(|i| {
        let row = rt[i];
        d[0] * F8::<A>::splat(row[0])
            + d[1] * F8::<A>::splat(row[1])
            + d[2] * F8::<A>::splat(row[2])
    })
}

/// Lanes whose ball (c, r) overlaps the solid.
#[inline(always)]
fn solid_hits<const A: bool>(solid: &LaneSolid, c: &[F8<A>; 3], r: F8<A>) -> u8 {
    match solid {
        LaneSolid::Box { rt, t, half } => {
            let l = to_local(rt, t, c);
            let mut d2 = F8::<A>::ZERO;
            for k in 0..3 {
                let d = (l[k].abs() - F8::<A>::splat(half[k])).max(F8::<A>::ZERO);
                d2 = d2 + d * d;
            }
            d2.lt(r * r)
        }
        LaneSolid::Cylinder {
            rt,
            t,
            radius,
            half_height,
        } => {
            let l = to_local(rt, t, c);
            let radial =
                ((l[0] * l[0] + l[1] * l[1]).sqrt() - F8::<A>::splat(*radius)).max(F8::<A>::ZERO);
            let axial = (l[2].abs() - F8::<A>::splat(*half_height)).max(F8::<A>::ZERO);
            (radial * radial + axial * axial).lt(r * r)
        }
        LaneSolid::Ball { c: b, r: rb } => {
            let reach = r + F8::<A>::splat(*rb);
            let d = v3!(|k| c[k] - F8::<A>::splat(b[k]));
            (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).lt(reach * reach)
        }
        LaneSolid::HalfSpace { normal, offset } => {
            let h = c[0] * F8::<A>::splat(normal[0])
                + c[1] * F8::<A>::splat(normal[1])
                + c[2] * F8::<A>::splat(normal[2])
                - F8::<A>::splat(*offset);
            h.lt(r)
        }
        LaneSolid::Points(grid) => grid.hits_lanes(c, r),
    }
}

/// Sets `a` and `b` against each other, bound, groups, spheres (no margin).
#[inline(always)]
fn pair<const A: bool>(model: &BatchModel, a: usize, b: usize, s: &mut LaneScratch<A>) -> u8 {
    let (sa, sb) = (&model.sets[a], &model.sets[b]);
    let bb = s.bounds[b];
    if overlap(&s.bounds[a], &bb, sa.bound.r + sb.bound.r + 2.0 * PAD) == 0 {
        return 0;
    }
    place_set(model, a, s);
    place_set(model, b, s);
    for (x, (ga, ra)) in sa.groups.iter().enumerate() {
        let ca = s.groups[a][x];
        if overlap(&ca, &bb, ga.r + sb.bound.r + 2.0 * PAD) == 0 {
            continue;
        }
        for (y, (gb, rb)) in sb.groups.iter().enumerate() {
            let cb = s.groups[b][y];
            if overlap(&ca, &cb, ga.r + gb.r + 2.0 * PAD) == 0 {
                continue;
            }
            for i in ra.clone() {
                let (ci, ri) = (s.centres[a][i], sa.spheres[i].r + 2.0 * PAD);
                if overlap(&ci, &cb, ri + gb.r) == 0 {
                    continue;
                }
                let mut hit = 0;
                for j in rb.clone() {
                    hit |= overlap(&ci, &s.centres[b][j], ri + sb.spheres[j].r);
                }
                if hit != 0 {
                    return hit;
                }
            }
        }
    }
    0
}

/// Lanes where the points are closer than `reach`.
#[inline(always)]
fn overlap<const A: bool>(a: &[F8<A>; 3], b: &[F8<A>; 3], reach: f32) -> u8 {
    let d = v3!(|k| a[k] - b[k]);
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).lt(F8::<A>::splat(reach * reach))
}

/// Joint values of up to [`LANES`] configurations (row-major, `dof` each)
/// as lanes; lanes past the last configuration repeat it. None when a
/// value is not finite or too large for the lanes' sine.
pub(super) fn to_lanes<const A: bool>(
    configs: &[f64],
    dof: usize,
    out: &mut Vec<F8<A>>,
) -> Option<()> {
    let count = configs.len() / dof;
    out.clear();
    for j in 0..dof {
        let mut lane = F8::<A>::ZERO;
        for (l, v) in lane.0.iter_mut().enumerate() {
            let x = configs[l.min(count - 1) * dof + j];
            if !(x.abs() < 1e4) {
                return None;
            }
            *v = x as f32;
        }
        out.push(lane);
    }
    Some(())
}

#[cfg(test)]
mod tests {
    use super::super::lanes::LANES;
    use super::*;
    use crate::robot::rng::Rng;

    /// The f32 lanes place every sphere within PAD / 10 of the f64
    /// kinematics: the padding covers the rounding ten times over.
    #[test]
    fn lane_kinematics_match_f64_within_a_tenth_of_the_padding() {
        let robot = Robot::panda();
        let world = World::new(0.0);
        let none = vec![Vec::new(); robot.spheres.links.len()];
        let model = BatchModel::new(&robot, &world, &none);
        let mut scratch: LaneScratch<false> = model.scratch();
        let mut rng = Rng::new(5);
        let mut rt = vec![(nalgebra::Matrix3::identity(), nalgebra::Vector3::zeros()); 8];
        let mut worst = 0.0f64;
        let mut lanes = Vec::new();
        for _ in 0..500 {
            let configs: Vec<f64> = (0..LANES)
                .flat_map(|_| robot.random_configuration(&mut rng))
                .collect();
            to_lanes(&configs, robot.dof(), &mut lanes).unwrap();
            forward_kinematics(&model.joints, &lanes, &mut scratch.rot, &mut scratch.trans);
            scratch.placed.iter_mut().for_each(|p| *p = false);
            for l in 0..LANES {
                robot.fk_rt_into(&configs[l * 7..(l + 1) * 7], &mut rt);
                for (i, set) in robot.spheres.links.iter().enumerate() {
                    place_set(&model, i, &mut scratch);
                    for (k, sphere) in set.spheres.iter().enumerate() {
                        let (r, t) = &rt[set.frame];
                        let want = r * sphere.center.coords + t;
                        let got = scratch.centres[i][k];
                        for a in 0..3 {
                            worst = worst.max((got[a].0[l] as f64 - want[a]).abs());
                        }
                    }
                }
            }
        }
        assert!(worst < PAD as f64 / 10.0, "worst lane error {worst} m");
    }
}
