//! The batched check: eight configurations at once, as in VAMP (Thomason,
//! Kingston & Kavraki, ICRA 2024), one configuration per f32 lane
//! ([`F8`]).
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

use super::lanes::{axpy3, F8};
use super::solid::{PointGrid, Solid};
use super::world::World;
use crate::robot::chain::{JointRt, RtMotion};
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

enum LaneMotion {
    AboutZ(f32),
    Revolute([f32; 3]),
    Prismatic([f32; 3]),
}

struct LaneJoint {
    /// Columns of the fixed rotation, or their signed permutation.
    r: [[f32; 3]; 3],
    permutation: Option<[(usize, f32); 3]>,
    t: [f32; 3],
    motion: LaneMotion,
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
pub(super) struct LaneScratch {
    rot: Vec<[[F8; 3]; 3]>,
    trans: Vec<[F8; 3]>,
    bounds: Vec<[F8; 3]>,
    groups: Vec<Vec<[F8; 3]>>,
    centres: Vec<Vec<[F8; 3]>>,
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

    pub(super) fn scratch(&self) -> LaneScratch {
        let frames = self.joints.len() + 1;
        LaneScratch {
            rot: vec![[[F8::ZERO; 3]; 3]; frames],
            trans: vec![[F8::ZERO; 3]; frames],
            bounds: vec![[F8::ZERO; 3]; self.sets.len()],
            groups: self
                .sets
                .iter()
                .map(|s| vec![[F8::ZERO; 3]; s.groups.len()])
                .collect(),
            centres: self
                .sets
                .iter()
                .map(|s| vec![[F8::ZERO; 3]; s.spheres.len()])
                .collect(),
            placed: vec![false; self.sets.len()],
        }
    }

    /// The lanes in collision (a non-empty subset when any is), for joint
    /// values `q[j]` per lane; the best kernel this CPU runs.
    pub(super) fn blocked(&self, q: &[F8], scratch: &mut LaneScratch, avx2: bool) -> u8 {
        #[cfg(target_arch = "x86_64")]
        if avx2 {
            // SAFETY: `avx2` is only true when the CPU reports AVX2
            // (`avx2_available`).
            return unsafe { blocked_avx2(self, q, scratch) };
        }
        let _ = avx2;
        blocked(self, q, scratch)
    }
}

/// Whether this CPU runs the AVX2 kernel.
pub(super) fn avx2_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    return std::arch::is_x86_feature_detected!("avx2");
    #[cfg(not(target_arch = "x86_64"))]
    false
}

fn lane_joint(j: &JointRt) -> LaneJoint {
    LaneJoint {
        r: [0, 1, 2].map(|k| [0, 1, 2].map(|i| j.r[(i, k)] as f32)),
        permutation: j.permutation.map(|p| p.map(|(i, s)| (i, s as f32))),
        t: f3(&j.t),
        motion: match &j.motion {
            RtMotion::AboutZ(s) => LaneMotion::AboutZ(*s as f32),
            RtMotion::Revolute(a) => LaneMotion::Revolute(f3(&a.into_inner())),
            RtMotion::Prismatic(a) => LaneMotion::Prismatic(f3(a)),
        },
    }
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
unsafe fn blocked_avx2(model: &BatchModel, q: &[F8], scratch: &mut LaneScratch) -> u8 {
    blocked(model, q, scratch)
}

/// The kernel: FK on the lanes, then environment (distal sets first),
/// self-collision and the carried object.
#[inline(always)]
fn blocked(model: &BatchModel, q: &[F8], s: &mut LaneScratch) -> u8 {
    forward_kinematics(model, q, s);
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

#[inline(always)]
fn forward_kinematics(model: &BatchModel, q: &[F8], s: &mut LaneScratch) {
    let one = F8::splat(1.0);
    let mut r = [
        [one, F8::ZERO, F8::ZERO],
        [F8::ZERO, one, F8::ZERO],
        [F8::ZERO, F8::ZERO, one],
    ];
    let mut t = [F8::ZERO; 3];
    s.rot[0] = r;
    s.trans[0] = t;
    for (k, j) in model.joints.iter().enumerate() {
        for (col, jt) in r.iter().zip(j.t) {
            t = axpy3(t, *col, F8::splat(jt));
        }
        let ro: [[F8; 3]; 3] = match &j.permutation {
            Some(p) => v3(|k| {
                let (i, sign) = p[k];
                let c = r[i];
                match sign < 0.0 {
                    true => [-c[0], -c[1], -c[2]],
                    false => c,
                }
            }),
            None => v3(|k| {
                let c = j.r[k];
                let out = axpy3([F8::ZERO; 3], r[0], F8::splat(c[0]));
                let out = axpy3(out, r[1], F8::splat(c[1]));
                axpy3(out, r[2], F8::splat(c[2]))
            }),
        };
        let v = q[k];
        r = match &j.motion {
            LaneMotion::AboutZ(sign) => {
                let (sn, cs) = (v * F8::splat(*sign)).sin_cos();
                let [c0, c1, c2] = ro;
                [
                    v3(|i| c0[i] * cs + c1[i] * sn),
                    v3(|i| c1[i] * cs - c0[i] * sn),
                    c2,
                ]
            }
            LaneMotion::Revolute(a) => {
                let (sn, cs) = v.sin_cos();
                let vers = F8::splat(1.0) - cs;
                // Rodrigues: entry (i, k) of the joint's rotation.
                let entry = |i: usize, k: usize| {
                    let cross = match (i, k) {
                        (0, 1) => -a[2],
                        (0, 2) => a[1],
                        (1, 0) => a[2],
                        (1, 2) => -a[0],
                        (2, 0) => -a[1],
                        (2, 1) => a[0],
                        _ => 0.0,
                    };
                    let diagonal = if i == k { cs } else { F8::ZERO };
                    diagonal + sn * F8::splat(cross) + vers * F8::splat(a[i] * a[k])
                };
                v3(|k| {
                    let out = axpy3([F8::ZERO; 3], ro[0], entry(0, k));
                    let out = axpy3(out, ro[1], entry(1, k));
                    axpy3(out, ro[2], entry(2, k))
                })
            }
            LaneMotion::Prismatic(a) => {
                for (col, w) in ro.iter().zip(a) {
                    t = axpy3(t, *col, v * F8::splat(*w));
                }
                ro
            }
        };
        s.rot[k + 1] = r;
        s.trans[k + 1] = t;
    }
}

/// `[f(0), f(1), f(2)]`, inlined (`array::map` is not, in this kernel).
#[inline(always)]
pub(super) fn v3<T>(f: impl Fn(usize) -> T) -> [T; 3] {
    [f(0), f(1), f(2)]
}

/// A local point of chain frame `frame` in the world, per lane.
#[inline(always)]
fn place(s: &LaneScratch, frame: usize, p: &[f32; 3]) -> [F8; 3] {
    let (r, t) = (&s.rot[frame], &s.trans[frame]);
    let mut out = *t;
    for (col, w) in r.iter().zip(p) {
        out = axpy3(out, *col, F8::splat(*w));
    }
    out
}

/// Places every sphere and group bound of set `i`, once per batch.
#[inline(always)]
fn place_set(model: &BatchModel, i: usize, s: &mut LaneScratch) {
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
fn environment(model: &BatchModel, i: usize, margin: f32, s: &mut LaneScratch) -> u8 {
    let set = &model.sets[i];
    if set.candidates.is_empty() {
        return 0;
    }
    let bound = s.bounds[i];
    let reach = F8::splat(set.bound.r + margin);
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
                if solid_hits(&obstacle.solid, &c, F8::splat(gb.r + margin)) == 0 {
                    continue;
                }
            }
            for k in range.clone() {
                let r = F8::splat(set.spheres[k].r + margin);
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
fn box_gap2(lo: &[f32; 3], hi: &[f32; 3], c: &[F8; 3]) -> F8 {
    let mut d2 = F8::ZERO;
    for k in 0..3 {
        let d = (F8::splat(lo[k]) - c[k])
            .max(c[k] - F8::splat(hi[k]))
            .max(F8::ZERO);
        d2 = d2 + d * d;
    }
    d2
}

/// Lanes whose ball (c, r) overlaps the solid.
#[inline(always)]
fn solid_hits(solid: &LaneSolid, c: &[F8; 3], r: F8) -> u8 {
    let local = |rt: &[[f32; 3]; 3], t: &[f32; 3]| {
        let d = v3(|k| c[k] - F8::splat(t[k]));
        v3(|i| {
            let row = rt[i];
            d[0] * F8::splat(row[0]) + d[1] * F8::splat(row[1]) + d[2] * F8::splat(row[2])
        })
    };
    match solid {
        LaneSolid::Box { rt, t, half } => {
            let l = local(rt, t);
            let mut d2 = F8::ZERO;
            for k in 0..3 {
                let d = (l[k].abs() - F8::splat(half[k])).max(F8::ZERO);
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
            let l = local(rt, t);
            let radial = ((l[0] * l[0] + l[1] * l[1]).sqrt() - F8::splat(*radius)).max(F8::ZERO);
            let axial = (l[2].abs() - F8::splat(*half_height)).max(F8::ZERO);
            (radial * radial + axial * axial).lt(r * r)
        }
        LaneSolid::Ball { c: b, r: rb } => {
            let reach = r + F8::splat(*rb);
            let d = v3(|k| c[k] - F8::splat(b[k]));
            (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).lt(reach * reach)
        }
        LaneSolid::HalfSpace { normal, offset } => {
            let h = c[0] * F8::splat(normal[0])
                + c[1] * F8::splat(normal[1])
                + c[2] * F8::splat(normal[2])
                - F8::splat(*offset);
            h.lt(r)
        }
        LaneSolid::Points(grid) => grid.hits_lanes(c, r),
    }
}

/// Sets `a` and `b` against each other, bound, groups, spheres (no margin).
#[inline(always)]
fn pair(model: &BatchModel, a: usize, b: usize, s: &mut LaneScratch) -> u8 {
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
fn overlap(a: &[F8; 3], b: &[F8; 3], reach: f32) -> u8 {
    let d = v3(|k| a[k] - b[k]);
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).lt(F8::splat(reach * reach))
}

/// Joint values of up to [`LANES`] configurations (row-major, `dof` each)
/// as lanes; lanes past the last configuration repeat it. None when a
/// value is not finite or too large for the lanes' sine.
pub(super) fn to_lanes(configs: &[f64], dof: usize, out: &mut Vec<F8>) -> Option<()> {
    let count = configs.len() / dof;
    out.clear();
    for j in 0..dof {
        let mut lane = F8::ZERO;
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
        let mut scratch = model.scratch();
        let mut rng = Rng::new(5);
        let mut rt = vec![(nalgebra::Matrix3::identity(), nalgebra::Vector3::zeros()); 8];
        let mut worst = 0.0f64;
        let mut lanes = Vec::new();
        for _ in 0..500 {
            let configs: Vec<f64> = (0..LANES)
                .flat_map(|_| {
                    robot
                        .limits()
                        .iter()
                        .map(|l| rng.range(l.lower, l.upper))
                        .collect::<Vec<_>>()
                })
                .collect();
            to_lanes(&configs, robot.dof(), &mut lanes).unwrap();
            forward_kinematics(&model, &lanes, &mut scratch);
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
#[cfg(test)]
mod probe {
    #[test]
    fn probe_model() {
        let robot = crate::robot::Robot::panda_mbm();
        let s = &robot.spheres;
        for l in &s.links {
            eprintln!(
                "link {} frame {} spheres {} groups {} bound r {:.3}",
                l.link,
                l.frame,
                l.spheres.len(),
                l.groups.len(),
                l.bound.radius
            );
        }
        eprintln!("pairs {} {:?}", s.pairs.len(), s.pairs);
        let text = std::fs::read_to_string("tests/plan/mbm/box_panda_scene0003.yaml").unwrap();
        let w = crate::plan::moveit::scene_world(&text, 0.0).unwrap();
        let c = super::super::checker::reachable_obstacles(&robot, &w);
        eprintln!(
            "obstacles {} candidates {:?}",
            w.obstacles().len(),
            c.iter().map(|v| v.len()).collect::<Vec<_>>()
        );
    }
}
