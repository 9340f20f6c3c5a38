//! Analytic inverse kinematics of the Franka Panda (He & Liu 2021), with the
//! seventh joint angle as the free parameter.
//!
//! Given the TCP pose and q7: the wrist point p7 = p_TCP − 0.2104·z_TCP; the
//! x axis of frame 6 follows from q7, so p6 = p7 − 0.088·x6; q4 from the law
//! of cosines in the triangle (shoulder, elbow, p6); two branches for q6, two
//! for (q1, q2); then q3 and q5. Up to four solutions; each is checked
//! against the robot's own joint limits. The geometry constants are those of
//! REFERENCE §2; [`matches_panda`] confirms a loaded model has exactly that
//! geometry (by round trips) before copac uses this solver for it.

use super::model::Robot;
use nalgebra::{Isometry3, Matrix3, Vector3};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

const D1: f64 = 0.333;
const D3: f64 = 0.316;
const D5: f64 = 0.384;
const D7E: f64 = 0.2104;
const A4: f64 = 0.0825;
const A7: f64 = 0.088;

/// Joint limits handed to the solver.
#[derive(Clone, Copy, Debug)]
pub struct Bounds {
    pub lower: [f64; 7],
    pub upper: [f64; 7],
}

impl Bounds {
    fn inside(&self, i: usize, v: f64) -> bool {
        v >= self.lower[i] && v <= self.upper[i]
    }
}

/// Up to four solutions for the TCP pose `target` at `q7`. `q1_singular` is
/// used for q1 when the elbow point lies on the base axis (q1 is free there).
pub fn solve(
    target: &Isometry3<f64>,
    q7: f64,
    bounds: &Bounds,
    q1_singular: f64,
) -> [Option<[f64; 7]>; 4] {
    let mut out = [None; 4];
    if !bounds.inside(6, q7) {
        return out;
    }
    let ll24 = A4 * A4 + D3 * D3;
    let ll46 = A4 * A4 + D5 * D5;
    let l24 = ll24.sqrt();
    let l46 = ll46.sqrt();
    let theta_h46 = (D5 / A4).atan();
    let theta342 = (D3 / A4).atan();
    let theta46h = (A4 / D5).atan();

    let r_ee: Matrix3<f64> = *target.rotation.to_rotation_matrix().matrix();
    let z_ee: Vector3<f64> = r_ee.column(2).into();
    let p_ee = target.translation.vector;
    let p7 = p_ee - D7E * z_ee;
    let x_ee_6 = Vector3::new((q7 - FRAC_PI_4).cos(), -(q7 - FRAC_PI_4).sin(), 0.0);
    let x6 = (r_ee * x_ee_6).normalize();
    let p6 = p7 - A7 * x6;

    let p2 = Vector3::new(0.0, 0.0, D1);
    let v26 = p6 - p2;
    let ll26 = v26.norm_squared();
    let l26 = ll26.sqrt();
    if l24 + l46 < l26 || l24 + l26 < l46 || l26 + l46 < l24 {
        return out;
    }
    let theta246 = ((ll24 + ll46 - ll26) / (2.0 * l24 * l46))
        .clamp(-1.0, 1.0)
        .acos();
    let q4 = theta246 + theta_h46 + theta342 - 2.0 * PI;
    if !bounds.inside(3, q4) {
        return out;
    }

    let theta462 = ((ll26 + ll46 - ll24) / (2.0 * l26 * l46))
        .clamp(-1.0, 1.0)
        .acos();
    let theta26h = theta46h + theta462;
    let d26 = -l26 * theta26h.cos();

    let z6 = z_ee.cross(&x6);
    let y6 = z6.cross(&x6);
    let r6 = Matrix3::from_columns(&[x6, y6.normalize(), z6.normalize()]);
    let v6_62 = r6.transpose() * (-v26);
    let phi6 = v6_62.y.atan2(v6_62.x);
    let planar = v6_62.x.hypot(v6_62.y);
    if planar < 1e-12 || (d26 / planar).abs() > 1.0 {
        return out;
    }
    let theta6 = (d26 / planar).asin();
    let mut q6 = [PI - theta6 - phi6, theta6 - phi6];
    let mut q6_ok = [false; 2];
    for i in 0..2 {
        if q6[i] < bounds.lower[5] {
            q6[i] += 2.0 * PI;
        } else if q6[i] > bounds.upper[5] {
            q6[i] -= 2.0 * PI;
        }
        q6_ok[i] = bounds.inside(5, q6[i]);
    }
    if !q6_ok[0] && !q6_ok[1] {
        return out;
    }

    let theta_p26 = 3.0 * FRAC_PI_2 - theta462 - theta246 - theta342;
    let theta_p = PI - theta_p26 - theta26h;
    let lp6 = l26 * theta_p26.sin() / theta_p.sin();

    for i in 0..2 {
        if !q6_ok[i] {
            continue;
        }
        let z6_5 = Vector3::new(q6[i].sin(), q6[i].cos(), 0.0);
        let z5 = r6 * z6_5;
        let v2p = p6 - lp6 * z5 - p2;
        let l2p = v2p.norm();
        let (q1a, q2a, q1b, q2b) = if (v2p.z / l2p).abs() > 0.999 {
            (q1_singular, 0.0, q1_singular, 0.0)
        } else {
            let q1 = v2p.y.atan2(v2p.x);
            let q2 = (v2p.z / l2p).clamp(-1.0, 1.0).acos();
            let q1b = if q1 < 0.0 { q1 + PI } else { q1 - PI };
            (q1, q2, q1b, -q2)
        };
        for (slot, (q1, q2)) in [(2 * i, (q1a, q2a)), (2 * i + 1, (q1b, q2b))] {
            if !bounds.inside(0, q1) || !bounds.inside(1, q2) {
                continue;
            }
            let z3 = v2p / l2p;
            let y3 = (-v26.cross(&v2p)).normalize();
            let x3 = y3.cross(&z3);
            let (s1, c1) = q1.sin_cos();
            let r1 = Matrix3::new(c1, -s1, 0.0, s1, c1, 0.0, 0.0, 0.0, 1.0);
            let (s2, c2) = q2.sin_cos();
            let r1_2 = Matrix3::new(c2, -s2, 0.0, 0.0, 0.0, 1.0, -s2, -c2, 0.0);
            let r2 = r1 * r1_2;
            let x2_3 = r2.transpose() * x3;
            let q3 = x2_3.z.atan2(x2_3.x);
            if !bounds.inside(2, q3) {
                continue;
            }
            let vh4 = p2 + D3 * z3 + A4 * x3 - p6 + D5 * z5;
            let (s6, c6) = q6[i].sin_cos();
            let r5_6 = Matrix3::new(c6, -s6, 0.0, 0.0, 0.0, -1.0, s6, c6, 0.0);
            let r5 = r6 * r5_6.transpose();
            let v5_h4 = r5.transpose() * vh4;
            let q5 = -v5_h4.y.atan2(v5_h4.x);
            if !bounds.inside(4, q5) {
                continue;
            }
            out[slot] = Some([q1, q2, q3, q4, q5, q6[i], q7]);
        }
    }
    out
}

/// The solver's bounds from a 7-joint robot's limits.
pub fn bounds_of(robot: &Robot) -> Option<Bounds> {
    if robot.dof() != 7 {
        return None;
    }
    let mut b = Bounds {
        lower: [0.0; 7],
        upper: [0.0; 7],
    };
    for (i, l) in robot.limits.iter().enumerate() {
        b.lower[i] = l.lower;
        b.upper[i] = l.upper;
    }
    Some(b)
}

/// Whether `robot` has the Panda's kinematics (checked by round trips through
/// this solver at fixed configurations), so the analytic solver applies.
pub fn matches_panda(robot: &Robot) -> bool {
    if robot.dof() != 7 {
        return false;
    }
    if robot
        .joints
        .iter()
        .any(|j| j.kind != super::chain::JointKind::Revolute)
    {
        return false;
    }
    // Wide bounds: this checks geometry only, not the limits.
    let wide = Bounds {
        lower: [-2.0 * PI; 7],
        upper: [2.0 * PI; 7],
    };
    const PROBES: [[f64; 7]; 3] = [
        [0.1, -0.5, 0.2, -2.0, 0.3, 1.5, 0.4],
        [-0.7, 0.4, -0.3, -1.2, -0.5, 2.2, -1.0],
        [1.2, 0.8, 0.5, -0.8, 1.0, 1.0, 0.3],
    ];
    PROBES.iter().all(|q| {
        let tcp = robot.fk_tcp(q);
        solve(&tcp, q[6], &wide, q[0]).iter().flatten().any(|s| {
            s.iter()
                .zip(q)
                .all(|(a, b)| ((a - b + PI).rem_euclid(2.0 * PI) - PI).abs() < 1e-6)
        })
    })
}
