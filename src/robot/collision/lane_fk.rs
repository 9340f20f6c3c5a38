//! Forward kinematics on eight f32 lanes, for the batched check
//! ([`super::batch`]): every rotation entry and translation is one [`F8`],
//! the chain walked once for all lanes. Revolute joints about ±z (every
//! Panda joint) turn two columns by the lanes' sine and cosine; other axes
//! use Rodrigues' formula; fixed rotations that are signed permutations
//! only reorder columns.

use super::lanes::{axpy3, v3, F8};
use crate::robot::chain::{JointRt, RtMotion};

fn f3(v: &nalgebra::Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

enum LaneMotion {
    AboutZ(f32),
    Revolute([f32; 3]),
    Prismatic([f32; 3]),
}

/// One joint of the chain in f32.
pub(super) struct LaneJoint {
    /// Columns of the fixed rotation, or their signed permutation.
    r: [[f32; 3]; 3],
    permutation: Option<[(usize, f32); 3]>,
    t: [f32; 3],
    motion: LaneMotion,
}

/// A joint of the chain in f32.
pub(super) fn lane_joint(j: &JointRt) -> LaneJoint {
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

/// The chain frames at the lanes' joint values `q`: rotations (columns)
/// into `rot`, translations into `trans`, root first.
#[inline(always)]
pub(super) fn forward_kinematics<const A: bool>(
    joints: &[LaneJoint],
    q: &[F8<A>],
    rot: &mut [[[F8<A>; 3]; 3]],
    trans: &mut [[F8<A>; 3]],
) {
    let one = F8::<A>::splat(1.0);
    let mut r = [
        [one, F8::<A>::ZERO, F8::<A>::ZERO],
        [F8::<A>::ZERO, one, F8::<A>::ZERO],
        [F8::<A>::ZERO, F8::<A>::ZERO, one],
    ];
    let mut t = [F8::<A>::ZERO; 3];
    rot[0] = r;
    trans[0] = t;
    for (k, j) in joints.iter().enumerate() {
        for (col, jt) in r.iter().zip(j.t) {
            t = axpy3(t, *col, F8::<A>::splat(jt));
        }
        let ro: [[F8<A>; 3]; 3] = match &j.permutation {
            Some(p) => v3!(|k| {
                let (i, sign) = p[k];
                let c = r[i];
                match sign < 0.0 {
                    true => [-c[0], -c[1], -c[2]],
                    false => c,
                }
            }),
            None => v3!(|k| {
                let c = j.r[k];
                let out = axpy3([F8::<A>::ZERO; 3], r[0], F8::<A>::splat(c[0]));
                let out = axpy3(out, r[1], F8::<A>::splat(c[1]));
                axpy3(out, r[2], F8::<A>::splat(c[2]))
            }),
        };
        let v = q[k];
        r = match &j.motion {
            LaneMotion::AboutZ(sign) => {
                let (sn, cs) = (v * F8::<A>::splat(*sign)).sin_cos();
                let [c0, c1, c2] = ro;
                [
                    v3!(|i| c0[i] * cs + c1[i] * sn),
                    v3!(|i| c1[i] * cs - c0[i] * sn),
                    c2,
                ]
            }
            LaneMotion::Revolute(a) => {
                let (sn, cs) = v.sin_cos();
                let vers = F8::<A>::splat(1.0) - cs;
                v3!(|k| {
                    let out = axpy3([F8::<A>::ZERO; 3], ro[0], rodrigues(a, sn, cs, vers, 0, k));
                    let out = axpy3(out, ro[1], rodrigues(a, sn, cs, vers, 1, k));
                    axpy3(out, ro[2], rodrigues(a, sn, cs, vers, 2, k))
                })
            }
            LaneMotion::Prismatic(a) => {
                for (col, w) in ro.iter().zip(a) {
                    t = axpy3(t, *col, v * F8::<A>::splat(*w));
                }
                ro
            }
        };
        rot[k + 1] = r;
        trans[k + 1] = t;
    }
}

/// Entry (i, k) of the rotation by the angles (sin, cos; versine 1 − cos)
/// about the unit axis `a` (Rodrigues).
#[inline(always)]
fn rodrigues<const A: bool>(
    a: &[f32; 3],
    sn: F8<A>,
    cs: F8<A>,
    vers: F8<A>,
    i: usize,
    k: usize,
) -> F8<A> {
    let cross = match (i, k) {
        (0, 1) => -a[2],
        (0, 2) => a[1],
        (1, 0) => a[2],
        (1, 2) => -a[0],
        (2, 0) => -a[1],
        (2, 1) => a[0],
        _ => 0.0,
    };
    let diagonal = if i == k { cs } else { F8::<A>::ZERO };
    diagonal + sn * F8::<A>::splat(cross) + vers * F8::<A>::splat(a[i] * a[k])
}
