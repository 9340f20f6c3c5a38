//! One seed's share of the sampler's work (steps 2–5 of the parent
//! module's docs), independent of every other seed's, so that seeds can be
//! evaluated on several threads and joined in order.

use super::{
    basis, contact_pair, near_floor, skim_depth, GraspCandidate, GraspSource, Local, PandaHand,
    Plane, SamplerConfig, SamplerStats, VoxelCloud,
};
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// The random draws of one seed: its voxel, and per approach the direction
/// and the roll jitter.
pub(super) struct SeedPlan {
    pub(super) seed_index: u32,
    pub(super) approaches: Vec<(Vector3<f64>, f64)>,
}

/// Buffers reused across seeds by one thread.
#[derive(Default)]
pub(super) struct Scratch {
    neighbours: Vec<u32>,
    slab: Vec<Local>,
    between: Vec<(f64, f64, f64, u32)>,
    strip: Vec<(f64, f64, f64, u32)>,
    depths: Vec<f64>,
    phis: Vec<f64>,
}

/// What every seed's evaluation reads.
pub(super) struct Context<'a> {
    pub(super) cloud: &'a VoxelCloud,
    pub(super) table: Option<&'a Plane>,
    pub(super) hand: &'a PandaHand,
    pub(super) config: &'a SamplerConfig,
    pub(super) floor: Option<(&'a Plane, f64)>,
    pub(super) axes: Vec<(u16, [Vector3<f64>; 2])>,
    pub(super) centroid: Point3<f64>,
    pub(super) radius: f64,
}

impl SamplerStats {
    pub(super) fn add(&mut self, o: &SamplerStats) {
        self.seeds += o.seeds;
        self.poses += o.poses;
        self.empty += o.empty;
        self.too_wide += o.too_wide;
        self.not_antipodal += o.not_antipodal;
        self.colliding += o.colliding;
        self.accepted += o.accepted;
    }
}

impl Context<'_> {
    /// Every pose of one seed: approaches × rolls × depths.
    pub(super) fn evaluate_seed(
        &self,
        plan: &SeedPlan,
        scratch: &mut Scratch,
        out: &mut Vec<GraspCandidate>,
        stats: &mut SamplerStats,
    ) {
        let Context {
            cloud,
            table,
            hand,
            config,
            floor,
            ref axes,
            centroid,
            radius,
        } = *self;
        let Scratch {
            neighbours,
            slab,
            between,
            strip,
            depths,
            phis,
        } = scratch;
        let half_open = hand.max_opening * 0.5;
        let reach_y = half_open + config.finger_clearance + hand.finger_thickness;
        let max_depth = config.depths.iter().cloned().fold(0.0, f64::max);
        // A table-skimming depth may put the TCP up to the fingertip length
        // above the seed (the seed then sits at the fingertips).
        let min_depth = -hand.fingertip_z;
        // The slab below spans lateral ≤ reach_y (plus the pad half-width) and
        // h ∈ [finger_base_z + min_depth, max_depth + fingertip_z] around the seed.
        let lateral2 = reach_y.powi(2) + hand.finger_half_width.powi(2);
        let reach_h = (hand.finger_base_z + min_depth)
            .abs()
            .max(max_depth + hand.fingertip_z);
        let radius_query = (lateral2 + reach_h * reach_h).sqrt();
        let cone = config.friction.atan();
        let seed_index = plan.seed_index;
        let seed = cloud.voxels[seed_index as usize].centroid;
        neighbours.clear();
        cloud.within_radius(&seed, radius_query, neighbours);
        for &(approach, roll_jitter) in &plan.approaches {
            let (e1, e2) = basis(&approach);
            slab.clear();
            for &i in neighbours.iter() {
                let voxel = &cloud.voxels[i as usize];
                if near_floor(floor, voxel) {
                    continue;
                }
                let d = voxel.centroid - seed;
                let (u, v, h) = (d.dot(&e1), d.dot(&e2), d.dot(&approach));
                if u * u + v * v <= lateral2
                    && h >= hand.finger_base_z + min_depth
                    && h <= max_depth + hand.fingertip_z
                {
                    slab.push(Local { u, v, h, index: i });
                }
            }
            phis.clear();
            let rolls = config.rolls.max(1);
            phis.extend(
                (0..rolls).map(|r| (r as f64 + roll_jitter) * std::f64::consts::PI / rolls as f64),
            );
            let seed_label = cloud.voxels[seed_index as usize].label;
            if let Some((_, part_axes)) = axes.iter().find(|(l, _)| *l == seed_label) {
                for axis in part_axes {
                    let (p, q) = (axis.dot(&e1), axis.dot(&e2));
                    if p.hypot(q) > 0.3 {
                        phis.push(q.atan2(p));
                    }
                }
            }
            for &phi in phis.iter() {
                let (cos, sin) = (phi.cos(), phi.sin());
                // The pad-width strip of this roll; depth only shifts z.
                strip.clear();
                for p in slab.iter() {
                    let x = p.u * sin - p.v * cos;
                    if x.abs() <= hand.finger_half_width {
                        strip.push((x, p.u * cos + p.v * sin, p.h, p.index));
                    }
                }
                let closing = e1 * cos + e2 * sin;
                let rotation =
                    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
                        Matrix3::from_columns(&[closing.cross(&approach), closing, approach]),
                    ));
                depths.clear();
                depths.extend_from_slice(&config.depths);
                if let Some(d) = table.and_then(|t| skim_depth(t, hand, &seed, &rotation, config)) {
                    if d >= min_depth && d < max_depth {
                        depths.push(d);
                    }
                }
                for &depth in depths.iter() {
                    stats.poses += 1;
                    between.clear();
                    for &(x, y, h, index) in strip.iter() {
                        let z = h - depth;
                        if z >= hand.finger_base_z && z <= hand.fingertip_z {
                            between.push((x, y, z, index));
                        }
                    }
                    let (mut y_min, mut y_max) = (f64::INFINITY, f64::NEG_INFINITY);
                    for b in between.iter().filter(|b| b.1.abs() <= half_open) {
                        y_min = y_min.min(b.1);
                        y_max = y_max.max(b.1);
                    }
                    if y_min > y_max {
                        stats.empty += 1;
                        continue;
                    }
                    let opening = y_max - y_min + 2.0 * config.finger_clearance;
                    if opening > hand.max_opening {
                        stats.too_wide += 1;
                        continue;
                    }
                    let fingers_hit = between.iter().any(|b| {
                        let outside_left = b.1
                            < y_min - config.finger_clearance + config.collision_tolerance
                            && b.1 > y_min - config.finger_clearance - hand.finger_thickness;
                        let outside_right = b.1
                            > y_max + config.finger_clearance - config.collision_tolerance
                            && b.1 < y_max + config.finger_clearance + hand.finger_thickness;
                        outside_left || outside_right
                    });
                    if fingers_hit {
                        stats.colliding += 1;
                        continue;
                    }
                    let Some(pair) = contact_pair(
                        cloud,
                        between,
                        y_min,
                        y_max,
                        &closing,
                        &approach,
                        table.map(|t| t.normal.into_inner()),
                        (hand.finger_base_z, hand.fingertip_z),
                        cone,
                    ) else {
                        stats.not_antipodal += 1;
                        continue;
                    };
                    let contacts = pair.contacts;
                    let y_center = 0.5 * (y_min + y_max);
                    let origin = seed + approach * depth + closing * y_center;
                    let tcp = Isometry3::from_parts(Translation3::from(origin.coords), rotation);
                    if table.is_some_and(|t| hand.height_above(t, &tcp, opening) < 0.0) {
                        stats.colliding += 1;
                        continue;
                    }
                    let check = hand.check_cloud(
                        cloud,
                        &tcp,
                        opening,
                        config.collision_tolerance,
                        config.clearance_margin,
                        floor,
                    );
                    if check.collision.is_some() {
                        stats.colliding += 1;
                        continue;
                    }
                    let point = nalgebra::center(&contacts[0], &contacts[1]);
                    // Unseen faces are trusted less: ½ for one, ¼ for both.
                    let antipodal = (1.0 - pair.worst_angle / cone) / f64::from(1u8 << pair.hidden);
                    let clearance = check.clearance / config.clearance_margin;
                    let centred = 1.0 - ((point - centroid).norm() / radius).min(1.0);
                    let downward = (-approach.z).max(0.0);
                    let stability = 0.5 * centred + 0.5 * downward;
                    stats.accepted += 1;
                    out.push(GraspCandidate {
                        tcp,
                        point,
                        score: 0.5 * antipodal + 0.25 * clearance + 0.25 * stability,
                        width: opening,
                        height: 2.0 * hand.finger_half_width,
                        depth: (origin - point).dot(&approach),
                        contacts: Some(contacts),
                        contact_labels: Some(pair.labels),
                        source: GraspSource::Sampler,
                    });
                }
            }
        }
    }
}
